//! Each group's triangle attributes in the tree's order ([`LaneInfo`], four words a triangle):
//! the hits of coherent rays read neighbouring entries (on huge pages), where the scene's
//! triangle order would scatter them over the array. Lane k of group g is entry first(g) + k,
//! first(g) the number of triangles in the groups before g, so empty lanes take no room. Plain
//! 32-bit words, so that sixteen hits' attributes are gathered at once ([`lanes::gather`]).

use crate::huge::HugeArray;
use crate::scene::{SceneGeometry, TriangleInfo};
use crate::wide::{Wide, prefetch};

/// A lane's [`TriangleInfo`] as four words: the vertices, and the material with the flags in
/// its top two bits (the mesh is read from the scene's triangle when a hit asks for it).
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub(crate) struct LaneInfo {
    /// [`TriangleInfo::vertices`].
    pub vertices: [u32; 3],
    /// [`TriangleInfo::material`] below [`LaneInfo::SMOOTH`] and [`LaneInfo::TEXTURED`].
    material_flags: u32,
}

impl LaneInfo {
    /// Words per lane.
    pub const WORDS: u32 = 4;
    /// The word of the material and the flags.
    pub const MATERIAL: u32 = 3;
    /// The bits of the material in its word: materials are numbered below 2³⁰.
    pub const MATERIAL_BITS: u32 = (1 << 30) - 1;
    /// The flag of [`TriangleInfo::smooth`].
    pub const SMOOTH: u32 = 1 << 30;
    /// The flag of [`TriangleInfo::textured`].
    pub const TEXTURED: u32 = 1 << 31;

    /// A triangle's attributes.
    fn of(t: &TriangleInfo) -> Self {
        debug_assert!(t.material <= Self::MATERIAL_BITS, "material {}", t.material);
        LaneInfo {
            vertices: t.vertices,
            material_flags: (t.material & Self::MATERIAL_BITS)
                | (u32::from(t.smooth) * Self::SMOOTH)
                | (u32::from(t.textured) * Self::TEXTURED),
        }
    }

    /// [`TriangleInfo::material`].
    pub fn material(&self) -> u32 {
        self.material_flags & Self::MATERIAL_BITS
    }

    /// [`TriangleInfo::smooth`].
    pub fn smooth(&self) -> bool {
        self.material_flags & Self::SMOOTH != 0
    }

    /// [`TriangleInfo::textured`].
    pub fn textured(&self) -> bool {
        self.material_flags & Self::TEXTURED != 0
    }
}

/// Groups ahead whose triangles' attributes are asked of the cache while one is copied.
const PREFETCH_AHEAD: usize = 8;

/// A group's triangles: its lanes up to the first empty one.
fn held(group: &[u32; 4]) -> impl Iterator<Item = u32> + '_ {
    group.iter().copied().take_while(|&t| t != u32::MAX)
}

/// Groups whose attributes one worker copies at a time.
const RUN_GROUPS: usize = 4096;

/// The attributes of each group's triangles in the tree's order, its lanes one after another
/// and the empty lanes left out (a third of all lanes on the scans): group g's lane k at
/// `first[g] + k`.
pub(crate) struct LaneInfos {
    /// Each group's first entry.
    first: HugeArray<u32>,
    info: HugeArray<LaneInfo>,
}

impl LaneInfos {
    /// The attributes of every triangle of `wide`'s groups.
    pub fn new(wide: &Wide, geometry: &SceneGeometry) -> Self {
        let groups = &wide.group_triangles;
        let mut first = Vec::with_capacity(groups.len());
        let mut at = 0u32;
        for g in groups.iter() {
            first.push(at);
            at += held(g).count() as u32;
        }
        let bounds: Vec<usize> = (0..groups.len().div_ceil(RUN_GROUPS))
            .map(|r| first[r * RUN_GROUPS] as usize)
            .chain([at as usize])
            .collect();
        let info = HugeArray::from_runs(&bounds, |r, out| {
            let mut out = out.iter_mut();
            let mut written = 0;
            for g in r * RUN_GROUPS..((r + 1) * RUN_GROUPS).min(groups.len()) {
                // Read in the scene's order, so each would miss the cache: ask well ahead.
                if let Some(ahead) = groups.get(g + PREFETCH_AHEAD) {
                    for t in held(ahead) {
                        prefetch(geometry.triangles.as_ptr().wrapping_add(t as usize));
                    }
                }
                for t in held(&groups[g]) {
                    if let Some(v) = out.next() {
                        v.write(LaneInfo::of(&geometry.triangles[t as usize]));
                        written += 1;
                    }
                }
            }
            written
        });
        LaneInfos {
            first: HugeArray::from_slice(&first),
            info,
        }
    }

    /// The entry of group `slot` / 4's lane `slot` % 4.
    #[inline(always)]
    pub fn index(&self, slot: usize) -> usize {
        self.first[slot / 4] as usize + slot % 4
    }

    /// The attributes of group `slot` / 4's lane `slot` % 4 (a lane holding a triangle).
    #[inline(always)]
    pub fn get(&self, slot: usize) -> &LaneInfo {
        &self.info[self.index(slot)]
    }

    /// Each group's first entry.
    pub fn firsts(&self) -> &[u32] {
        &self.first
    }

    /// The entries, in order.
    pub fn entries(&self) -> &[LaneInfo] {
        &self.info
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.first.len() * size_of::<u32>() + self.info.len() * size_of::<LaneInfo>()
    }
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
        assert_eq!(words[LaneInfo::MATERIAL as usize], 4 | LaneInfo::SMOOTH);
        assert_eq!(&words[..3], &[7, 8, 9]);
        assert!(info.smooth() && !info.textured() && info.material() == 4);
        let info = LaneInfo::of(&TriangleInfo {
            smooth: false,
            textured: true,
            ..t
        });
        assert!(!info.smooth() && info.textured() && info.material() == 4);
        let last = LaneInfo::MATERIAL_BITS;
        let info = LaneInfo::of(&TriangleInfo {
            material: last,
            ..t
        });
        assert!(info.smooth() && !info.textured() && info.material() == last);
    }
}
