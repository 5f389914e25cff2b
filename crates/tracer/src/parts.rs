//! The picture's parts, by name. A pixel's colour is a sum of parts, each the mean over its
//! samples of one term of the lighting model:
//!
//! - shadowed (the picture) = ambient + emission + diffuse + specular + reflection +
//!   transmission
//! - unshadowed             = ambient + emission + unshadowed diffuse + unshadowed specular +
//!   unshadowed reflection + unshadowed transmission
//!
//! Ambient to specular are the local model at the camera ray's hit; reflection (transmission)
//! is everything seen along the mirror (refracted) ray from there, to any depth, already
//! weighted by the shares of light the bounces pass on; its unshadowed form is the same rays
//! with every light visible.
//!
//! The film's layers, a tile's sums, the EXR writer, the comparison picture and the memory
//! estimate all iterate over [`Part::ALL`]; a new part is one line here plus the code that
//! fills it.

/// One part of the picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// ka·Ia (never shadowed).
    Ambient,
    /// ke, and the background where a camera ray misses.
    Emission,
    /// Σ v_l·diffuse_l.
    Diffuse,
    /// Σ v_l·specular_l.
    Specular,
    /// The light seen along the mirror direction, weighted by kr (and what it meets in turn).
    Reflection,
    /// The light seen through the surface, weighted by kt (and what it meets in turn).
    Transmission,
    /// Σ diffuse_l, as if no light were blocked.
    UnshadowedDiffuse,
    /// Σ specular_l, as if no light were blocked.
    UnshadowedSpecular,
    /// The reflection, as if no light were blocked.
    UnshadowedReflection,
    /// The transmission, as if no light were blocked.
    UnshadowedTransmission,
}

impl Part {
    /// Every part, in the order of their layers.
    pub const ALL: [Part; 10] = [
        Part::Ambient,
        Part::Emission,
        Part::Diffuse,
        Part::Specular,
        Part::Reflection,
        Part::Transmission,
        Part::UnshadowedDiffuse,
        Part::UnshadowedSpecular,
        Part::UnshadowedReflection,
        Part::UnshadowedTransmission,
    ];
    /// How many parts there are.
    pub const COUNT: usize = Part::ALL.len();
    /// The parts whose sum is the shadowed picture, in the order they are added.
    pub const SHADOWED: [Part; 6] = [
        Part::Ambient,
        Part::Emission,
        Part::Diffuse,
        Part::Specular,
        Part::Reflection,
        Part::Transmission,
    ];
    /// The parts whose sum is the unshadowed picture, in the order they are added.
    pub const UNSHADOWED: [Part; 6] = [
        Part::Ambient,
        Part::Emission,
        Part::UnshadowedDiffuse,
        Part::UnshadowedSpecular,
        Part::UnshadowedReflection,
        Part::UnshadowedTransmission,
    ];
    /// The local model's parts of one hit, shadowed and unshadowed, each in the order the
    /// pictures add them: what a secondary ray's hit adds to its branch.
    pub const LOCAL: [[Part; 4]; 2] = [
        [Part::Ambient, Part::Emission, Part::Diffuse, Part::Specular],
        [
            Part::Ambient,
            Part::Emission,
            Part::UnshadowedDiffuse,
            Part::UnshadowedSpecular,
        ],
    ];

    /// The part's index in [`Part::ALL`].
    #[inline(always)]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The part's layer in an OpenEXR file, if it is written as one (the unshadowed terms are
    /// written summed, as the `unshadowed` layer).
    pub const fn exr_layer(self) -> Option<&'static str> {
        match self {
            Part::Ambient => Some("ambient"),
            Part::Emission => Some("emission"),
            Part::Diffuse => Some("diffuse"),
            Part::Specular => Some("specular"),
            Part::Reflection => Some("reflection"),
            Part::Transmission => Some("transmission"),
            Part::UnshadowedDiffuse
            | Part::UnshadowedSpecular
            | Part::UnshadowedReflection
            | Part::UnshadowedTransmission => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_part_is_listed_once_in_its_place_and_both_pictures_share_the_unlit_parts() {
        for (i, p) in Part::ALL.iter().enumerate() {
            assert_eq!(p.index(), i);
        }
        for p in [Part::Ambient, Part::Emission] {
            assert!(Part::SHADOWED.contains(&p) && Part::UNSHADOWED.contains(&p));
        }
        let lit = |list: &[Part]| list.iter().filter(|p| p.index() >= 2).count();
        assert_eq!(lit(&Part::SHADOWED), 4);
        assert_eq!(lit(&Part::UNSHADOWED), 4);
        // Each part is in exactly one picture or in both (the unlit ones).
        for p in Part::ALL {
            let n = [Part::SHADOWED, Part::UNSHADOWED]
                .iter()
                .filter(|l| l.contains(&p))
                .count();
            assert!(n >= 1);
        }
        assert_eq!(Part::LOCAL[0][..], Part::SHADOWED[..4]);
        assert_eq!(Part::LOCAL[1][..], Part::UNSHADOWED[..4]);
    }
}
