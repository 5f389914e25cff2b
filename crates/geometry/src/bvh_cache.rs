//! A built hierarchy in the cache ([`crate::cache`]), keyed by what the build reads: the
//! builders' revision, the build preset, the scene's vertex positions and each triangle's three
//! vertex indices (so new materials, normals or texture coordinates keep it). Stored: the nodes
//! as they lie in memory (written with no copy, read with one), each group's count of full
//! lanes and their triangles, the depth, the coordinate bound and the SAH cost; the
//! four-triangle groups are packed again from the scene's triangles, as the build packs them (a
//! quarter of the file's size otherwise). Read back, every reference is checked to lie in
//! bounds and to point forward (no cycle), before the tree is trusted.

use crate::cache::{Cache, KeyHasher, Lookup, Sections, bytes_of};
use crate::collapse::pack_groups;
use crate::huge::HugeArray;
use crate::preset::BuildPreset;
use crate::scene::SceneGeometry;
use crate::wide::{Node8, WIDTH, Wide};
use rayon::prelude::*;

/// The kind of cache file.
const KIND: &str = "bvh";
/// The builders' revision: bump it when a build makes other trees from the same input (2: PLOC
/// over the exact scene box), so that trees cached by earlier builders are built again.
const BUILDERS: u32 = 2;

/// The key of a build.
pub(crate) fn key(geometry: &SceneGeometry, preset: BuildPreset) -> u128 {
    let corners: Vec<[u32; 3]> = geometry.triangles.par_iter().map(|t| t.vertices).collect();
    KeyHasher::new(KIND)
        .bytes(&BUILDERS.to_le_bytes())
        .bytes(preset.name().as_bytes())
        .bytes(bytes_of(&geometry.positions))
        .bytes(bytes_of(&corners))
        .finish()
}

/// Stores a built tree with its SAH cost.
pub(crate) fn write(cache: &Cache, key: u128, wide: &Wide, sah_cost: f32) {
    let b = wide.coordinate_bound;
    let meta = [
        wide.depth,
        b[0].to_bits(),
        b[1].to_bits(),
        b[2].to_bits(),
        sah_cost.to_bits(),
    ];
    let (lanes, triangles) = lanes_of(&wide.group_triangles);
    cache.write(
        KIND,
        key,
        &[
            bytes_of(&wide.nodes),
            bytes_of(&triangles),
            bytes_of(&meta),
            &lanes,
        ],
    );
}

/// Each group's count of full lanes, and the full lanes' triangles, group after group (a
/// group's empty lanes, `u32::MAX`, follow its full ones and are not stored: the full
/// dragon's 325,619 groups hold 2.7 triangles on average, and their four lanes were 5.2 MB).
fn lanes_of(groups: &[[u32; 4]]) -> (Vec<u8>, Vec<u32>) {
    let lanes: Vec<u8> = groups
        .iter()
        .map(|g| {
            let n = g.iter().take_while(|&&t| t != u32::MAX).count();
            debug_assert!(g[n..].iter().all(|&t| t == u32::MAX), "full lanes first");
            n as u8
        })
        .collect();
    let triangles = groups
        .iter()
        .zip(&lanes)
        .flat_map(|(g, &n)| g[..n as usize].iter().copied())
        .collect();
    (lanes, triangles)
}

/// The groups of [`lanes_of`]'s counts and triangles, or why they do not make groups: every
/// group has one to four full lanes, each a triangle below `triangles`.
fn groups_of(lanes: &[u8], full: &[u32], triangles: usize) -> Result<HugeArray<[u32; 4]>, String> {
    if lanes.iter().any(|&n| !(1..=4).contains(&n)) {
        return Err("a group has no lane or more than four".into());
    }
    let total: usize = lanes.iter().map(|&n| n as usize).sum();
    if total != full.len() {
        return Err("the groups' lanes are not their triangles' count".into());
    }
    if full.par_iter().any(|&t| t as usize >= triangles) {
        return Err("a group's triangle is out of range".into());
    }
    // Where each group's triangles start.
    let starts: Vec<usize> = lanes
        .iter()
        .scan(0, |at, &n| {
            let start = *at;
            *at += n as usize;
            Some(start)
        })
        .collect();
    Ok(HugeArray::from_fn(lanes.len(), |i| {
        let mut g = [u32::MAX; 4];
        let n = lanes[i] as usize;
        g[..n].copy_from_slice(&full[starts[i]..starts[i] + n]);
        g
    }))
}

/// The tree and SAH cost stored under `key` for the scene, unless there is none or it is
/// damaged (a warning).
pub(crate) fn read(cache: &Cache, key: u128, geometry: &SceneGeometry) -> Option<(Wide, f32)> {
    let Lookup::Hit(sections) = cache.read(KIND, key) else {
        return None;
    };
    match decode(&sections, geometry) {
        Ok(found) => Some(found),
        Err(reason) => {
            cache.warn(format!(
                "cache file {} is damaged ({reason}); building the BVH again",
                cache.path_of(KIND, key).display()
            ));
            None
        }
    }
}

/// The tree of a sound file, or what is wrong with it.
fn decode(s: &Sections, geometry: &SceneGeometry) -> Result<(Wide, f32), String> {
    if s.len() != 4 {
        return Err(format!("{} sections, expected 4", s.len()));
    }
    let nodes = s.values::<Node8>(0)?;
    let meta = s.values::<u32>(2)?;
    let n = nodes.len();
    if n == 0 || meta.len() != 5 {
        return Err("no nodes, or its summary is not five words".into());
    }
    let group_triangles = groups_of(s.bytes(3), s.values::<u32>(1)?, geometry.triangles.len())?;
    let groups = group_triangles.len();
    if !nodes
        .par_iter()
        .enumerate()
        .all(|(i, node)| node.sound(i, n, groups))
    {
        return Err("a node's reference is out of bounds or points back".into());
    }
    // Children follow their parents, so one pass in order finds every inner node's depth.
    let mut depth = vec![0u32; n];
    for (i, node) in nodes.iter().enumerate() {
        let (used, child) = node.child_refs();
        for slot in (0..WIDTH).filter(|s| used & (1 << s) != 0) {
            if crate::wide::leaf(child[slot]).is_none() {
                let c = child[slot] as usize;
                depth[c] = depth[c].max(depth[i] + 1);
            }
        }
    }
    if depth.iter().max() != Some(&meta[0]) {
        return Err("its depth is not its tree's".into());
    }
    let wide = Wide {
        nodes: HugeArray::from_slice(nodes),
        groups: pack_groups(&group_triangles, geometry),
        group_triangles,
        depth: meta[0],
        coordinate_bound: [1, 2, 3].map(|k| f32::from_bits(meta[k])),
    };
    Ok((wide, f32::from_bits(meta[4])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_read_back_as_stored_and_unsound_ones_are_refused() {
        const E: u32 = u32::MAX;
        let groups = [[3, E, E, E], [0, 1, 2, 4], [5, 6, E, E], [7, 8, 9, E]];
        let (lanes, full) = lanes_of(&groups);
        assert_eq!(lanes, [1, 4, 2, 3]);
        assert_eq!(full, [3, 0, 1, 2, 4, 5, 6, 7, 8, 9]);
        assert_eq!(&groups_of(&lanes, &full, 10).unwrap()[..], &groups);
        assert!(
            groups_of(&lanes, &full, 9).is_err(),
            "a triangle out of range"
        );
        assert!(groups_of(&[1, 4, 2, 2], &full, 10).is_err(), "counts short");
        assert!(
            groups_of(&[0, 4, 2, 3, 1], &full, 10).is_err(),
            "an empty group"
        );
        assert!(groups_of(&[5, 4], &full[..9], 10).is_err(), "five lanes");
        assert!(groups_of(&[], &[], 10).unwrap().is_empty());
    }
}
