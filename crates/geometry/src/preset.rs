//! The build presets, from the fastest build to the best tree: penumbra's Morton-code build
//! ([`crate::morton`]), then obvhs's, and the parameters each passes to obvhs's PLOC builder:
//! always one triangle per binary leaf, since the collapse to eight wide packs the leaves
//! itself ([`crate::collapse`]).

use obvhs::BvhBuildParams;
use std::str::FromStr;

/// The build presets, from fastest build to fastest traversal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BuildPreset {
    /// penumbra's linear BVH from sorted Morton codes (`morton.rs`) and the least-cost
    /// collapse: the quickest build and the least memory, for frames of few rays per triangle.
    Morton,
    /// PLOC with the nearest neighbour only, no reinsertion, the greedy collapse: the fastest
    /// build.
    Fastest,
    /// As fastest, plus a little reinsertion.
    VeryFast,
    /// PLOC search radius 6 (the default: on the scanned meshes, traversal within 1–2 % of
    /// `medium`'s in two thirds of its build time; 9 % behind it for Šibenik's incoherent rays).
    #[default]
    Fast,
    /// PLOC search radius 14: the best tree short of pre-splits.
    Medium,
    /// Spatial pre-splits and wide search.
    Slow,
    /// Full reinsertion.
    VerySlow,
}

impl BuildPreset {
    /// Every preset, in order.
    pub const ALL: [BuildPreset; 7] = [
        Self::Morton,
        Self::Fastest,
        Self::VeryFast,
        Self::Fast,
        Self::Medium,
        Self::Slow,
        Self::VerySlow,
    ];

    /// The preset whose build and traversal take least time together for a frame of `rays`
    /// rays over `triangles` triangles: `morton` below 32 rays per triangle, `fast` below 256,
    /// `medium` from there. Measured on one thread: `morton` builds the full dragon 250 ns per
    /// triangle quicker than `fast` and traces 4–9 % slower (2–3 ns more per coherent ray, 15
    /// per incoherent one), so it pays below 17–100 rays per triangle there; on Šibenik's
    /// interior (large walls, where Morton order serves worst) it builds 230–280 ns per
    /// triangle quicker and traces 8–10 ns slower per coherent ray: even at about 25–30.
    /// `medium` builds 218 ns per triangle slower than `fast` (two threads) and traces 1–2 %
    /// faster on the scans but 9 % faster for Šibenik's incoherent rays (6 ns a ray).
    pub fn for_rays(rays: f64, triangles: usize) -> Self {
        let per_triangle = rays / triangles.max(1) as f64;
        if per_triangle < 32.0 && triangles > 0 {
            Self::Morton
        } else if per_triangle < 256.0 {
            Self::Fast
        } else {
            Self::Medium
        }
    }

    /// The preset's name as written on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Morton => "morton",
            Self::Fastest => "fastest",
            Self::VeryFast => "very-fast",
            Self::Fast => "fast",
            Self::Medium => "medium",
            Self::Slow => "slow",
            Self::VerySlow => "very-slow",
        }
    }

    /// The beam width (a fraction of the root box's diagonal) that the least-cost plan of the
    /// collapse to eight wide assumes ([`crate::collapse_plan`]); `None` to collapse greedily.
    pub(crate) fn plan_beam(self) -> Option<f32> {
        (!matches!(self, Self::Fastest)).then_some(crate::collapse_plan::BEAM)
    }

    /// obvhs's parameters for this preset, with one triangle per binary leaf: the collapse packs
    /// leaves itself ([`crate::collapse`]), and packs them better than obvhs's leaf collapse (a
    /// lower SAH cost for every preset, in less time).
    pub(crate) fn params(self) -> BvhBuildParams {
        BvhBuildParams {
            max_prims_per_leaf: 1,
            ..self.obvhs_params()
        }
    }

    /// obvhs's own preset.
    fn obvhs_params(self) -> BvhBuildParams {
        match self {
            // Morton builds no PLOC tree; its parameters are never read.
            Self::Morton | Self::Fastest => BvhBuildParams::fastest_build(),
            Self::VeryFast => BvhBuildParams::very_fast_build(),
            Self::Fast => BvhBuildParams::fast_build(),
            Self::Medium => BvhBuildParams::medium_build(),
            Self::Slow => BvhBuildParams::slow_build(),
            Self::VerySlow => BvhBuildParams::very_slow_build(),
        }
    }
}

impl FromStr for BuildPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|p| p.name()).collect();
                format!(
                    "unknown BVH preset `{s}`: expected one of {}",
                    names.join(", ")
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::BuildPreset;

    #[test]
    fn a_frame_of_few_rays_per_triangle_takes_the_fastest_build() {
        // The full dragon at 1024², one sample, one shadowed light: 2.1 M rays, 2.4 per triangle.
        assert_eq!(BuildPreset::for_rays(2.1e6, 871_306), BuildPreset::Morton);
        // The bunny at the same: 30 per triangle; at four samples, 121.
        assert_eq!(BuildPreset::for_rays(2.1e6, 69_451), BuildPreset::Morton);
        assert_eq!(BuildPreset::for_rays(8.4e6, 69_451), BuildPreset::Fast);
        // Šibenik at 1024², 16 samples, two lights: 680 per triangle.
        assert_eq!(BuildPreset::for_rays(5.0e7, 73_556), BuildPreset::Medium);
        assert_eq!(
            BuildPreset::for_rays(32.0 * 1000.0, 1000),
            BuildPreset::Fast
        );
        assert_eq!(
            BuildPreset::for_rays(256.0 * 1000.0, 1000),
            BuildPreset::Medium
        );
        assert_eq!(BuildPreset::for_rays(0.0, 0), BuildPreset::Fast);
    }
}
