//! Where the build splits its work across threads: only where each thread's share outweighs
//! what handing it over costs. Waking a worker and stealing its task take microseconds; a
//! small mesh's whole build (a thousand triangles: about 0.2 ms) is a few dozen such hand-overs,
//! so below [`SERIAL_BELOW`] triangles every step of the build runs on the calling thread. The
//! tree is the same either way: each step's output depends on its input alone.

/// Meshes of fewer triangles than this are built on one thread.
pub(crate) const SERIAL_BELOW: usize = 1 << 14;

/// The tests' own threshold in place of [`SERIAL_BELOW`] (0: none). Other tests' builds may see
/// it too, which only moves them to the other path, to the same tree.
#[cfg(test)]
static TEST_SERIAL_BELOW: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The shortest run of items a parallel step of a build over `triangles` triangles gives one
/// thread: all of them for a small mesh, else one.
pub(crate) fn min_len(triangles: usize) -> usize {
    if serial(triangles) { usize::MAX } else { 1 }
}

/// Whether a build over `triangles` triangles runs on the calling thread alone.
pub(crate) fn serial(triangles: usize) -> bool {
    #[cfg(test)]
    {
        let t = TEST_SERIAL_BELOW.load(std::sync::atomic::Ordering::Relaxed);
        if t != 0 {
            return triangles < t;
        }
    }
    triangles < SERIAL_BELOW
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BuildPreset, Bvh, SceneGeometry};
    use std::sync::atomic::Ordering;

    /// The tree's nodes, groups and lanes, as bytes.
    fn tree_bytes(bvh: &Bvh) -> Vec<u8> {
        let w = bvh.wide();
        [
            bytemuck::cast_slice::<_, u8>(&w.nodes),
            bytemuck::cast_slice::<_, u8>(&w.groups),
            bytemuck::cast_slice::<_, u8>(&w.group_triangles),
        ]
        .concat()
    }

    #[test]
    fn one_thread_and_split_work_build_the_same_tree() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        // 5,120 triangles (below the threshold) and 20,480 (above it).
        for level in [4, 5] {
            let mesh = crate::primitives::icosphere(1.0, level);
            for preset in [BuildPreset::Morton, BuildPreset::Medium] {
                let build = |below: usize| {
                    TEST_SERIAL_BELOW.store(below, Ordering::Relaxed);
                    let mut g = SceneGeometry::new();
                    g.add("s", &mesh, 0);
                    let bvh = pool.install(|| Bvh::build(g, preset).unwrap());
                    TEST_SERIAL_BELOW.store(0, Ordering::Relaxed);
                    tree_bytes(&bvh)
                };
                // 1: every step split; usize::MAX: every step on one thread.
                let (split, serial) = (build(1), build(usize::MAX));
                assert!(!split.is_empty());
                assert!(split == serial, "icosphere level {level}, {preset:?}");
            }
        }
    }
}
