//! Each group lane's triangle attributes in the tree's order ([`LaneInfo`]): the hits of
//! coherent rays read neighbouring entries (on huge pages), where the scene's triangle order
//! would scatter them over the array. Plain 32-bit words, so that sixteen hits' attributes are
//! gathered at once ([`lanes::gather`]).

use crate::huge::HugeArray;
use crate::scene::{SceneGeometry, TriangleInfo};
use crate::wide::{Wide, prefetch};

/// A lane's [`TriangleInfo`] as six words: the vertices, the material, the mesh, the flags.
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(crate) struct LaneInfo {
    /// [`TriangleInfo::vertices`].
    pub vertices: [u32; 3],
    /// [`TriangleInfo::material`].
    pub material: u32,
    /// [`TriangleInfo::mesh`].
    pub mesh: u32,
    /// [`LaneInfo::SMOOTH`] and [`LaneInfo::TEXTURED`].
    flags: u32,
}

impl LaneInfo {
    /// Words per lane.
    pub const WORDS: u32 = 6;
    /// The material's word.
    pub const MATERIAL: u32 = 3;
    /// The flags' word.
    pub const FLAGS: u32 = 5;
    /// The flag of [`TriangleInfo::smooth`].
    pub const SMOOTH: u32 = 1;
    /// The flag of [`TriangleInfo::textured`].
    pub const TEXTURED: u32 = 2;

    /// A triangle's attributes.
    fn of(t: &TriangleInfo) -> Self {
        LaneInfo {
            vertices: t.vertices,
            material: t.material,
            mesh: t.mesh,
            flags: (u32::from(t.smooth) * Self::SMOOTH) | (u32::from(t.textured) * Self::TEXTURED),
        }
    }

    /// [`TriangleInfo::smooth`].
    pub fn smooth(&self) -> bool {
        self.flags & Self::SMOOTH != 0
    }

    /// [`TriangleInfo::textured`].
    pub fn textured(&self) -> bool {
        self.flags & Self::TEXTURED != 0
    }
}

/// Groups ahead whose triangles' attributes are asked of the cache while one is copied.
const PREFETCH_AHEAD: usize = 8;

/// The attributes of each group lane's triangle, in the tree's order. Empty lanes get their
/// group's first triangle's, never read.
pub(crate) fn lane_info(wide: &Wide, geometry: &SceneGeometry) -> HugeArray<LaneInfo> {
    HugeArray::from_fn(wide.group_triangles.len() * 4, |slot| {
        // Read in the scene's order, so each would miss the cache: ask for one well ahead.
        if let Some(&t) = wide
            .group_triangles
            .get(slot / 4 + PREFETCH_AHEAD)
            .map(|g| &g[slot % 4])
        {
            prefetch(geometry.triangles.as_ptr().wrapping_add(t as usize));
        }
        let group = &wide.group_triangles[slot / 4];
        let t = match group[slot % 4] {
            u32::MAX => group[0],
            t => t,
        };
        LaneInfo::of(&geometry.triangles[t as usize])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_words_are_where_the_gathers_read_them() {
        let t = TriangleInfo {
            vertices: [7, 8, 9],
            material: 4,
            mesh: 2,
            smooth: true,
            textured: false,
        };
        let info = LaneInfo::of(&t);
        let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&info));
        assert_eq!(words.len(), LaneInfo::WORDS as usize);
        assert_eq!(words[LaneInfo::MATERIAL as usize], 4);
        assert_eq!(&words[..3], &[7, 8, 9]);
        assert_eq!(words[LaneInfo::FLAGS as usize], LaneInfo::SMOOTH);
        assert!(info.smooth() && !info.textured());
        let info = LaneInfo::of(&TriangleInfo {
            smooth: false,
            textured: true,
            ..t
        });
        assert!(!info.smooth() && info.textured());
    }
}
