//! The picture's parts, by name. A pixel's colour is a sum of parts, each the mean over its
//! samples of one term of the lighting model:
//!
//! - shadowed (the picture) = ambient + emission + diffuse + specular
//! - unshadowed             = ambient + emission + unshadowed diffuse + unshadowed specular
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
    /// Σ diffuse_l, as if no light were blocked.
    UnshadowedDiffuse,
    /// Σ specular_l, as if no light were blocked.
    UnshadowedSpecular,
}

impl Part {
    /// Every part, in the order of their layers.
    pub const ALL: [Part; 6] = [
        Part::Ambient,
        Part::Emission,
        Part::Diffuse,
        Part::Specular,
        Part::UnshadowedDiffuse,
        Part::UnshadowedSpecular,
    ];
    /// How many parts there are.
    pub const COUNT: usize = Part::ALL.len();
    /// The parts whose sum is the shadowed picture, in the order they are added.
    pub const SHADOWED: [Part; 4] = [Part::Ambient, Part::Emission, Part::Diffuse, Part::Specular];
    /// The parts whose sum is the unshadowed picture, in the order they are added.
    pub const UNSHADOWED: [Part; 4] = [
        Part::Ambient,
        Part::Emission,
        Part::UnshadowedDiffuse,
        Part::UnshadowedSpecular,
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
            Part::UnshadowedDiffuse | Part::UnshadowedSpecular => None,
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
        assert_eq!(lit(&Part::SHADOWED), 2);
        assert_eq!(lit(&Part::UNSHADOWED), 2);
    }
}
