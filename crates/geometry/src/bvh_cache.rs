//! A built hierarchy in the cache ([`crate::cache`]), keyed by what the build reads: the
//! builders' revision, the build preset, the scene's vertex positions and each triangle's three
//! vertex indices (so new materials, normals or texture coordinates keep it). Stored: the nodes
//! as they lie in memory (written with no copy, read with one), each group lane's triangle, the
//! depth, the coordinate bound and the SAH cost; the four-triangle groups are packed again from
//! the scene's triangles, as the build packs them (a quarter of the file's size otherwise). Read
//! back, every reference is checked to lie in bounds and to point forward (no cycle), before the
//! tree is trusted.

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
    cache.write(
        KIND,
        key,
        &[
            bytes_of(&wide.nodes),
            bytes_of(&wide.group_triangles),
            bytes_of(&meta),
        ],
    );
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
    if s.len() != 3 {
        return Err(format!("{} sections, expected 3", s.len()));
    }
    let nodes = s.values::<Node8>(0)?;
    let group_triangles = s.values::<[u32; 4]>(1)?;
    let meta = s.values::<u32>(2)?;
    let n = nodes.len();
    if n == 0 || meta.len() != 5 {
        return Err("no nodes, or its summary is not five words".into());
    }
    let triangles = geometry.triangles.len();
    // Lanes fill from the first: an empty lane is never followed by a full one.
    let lanes_sound = group_triangles.par_iter().all(|g| {
        g[0] != u32::MAX
            && g.windows(2).all(|w| w[0] != u32::MAX || w[1] == u32::MAX)
            && g.iter().all(|&t| t == u32::MAX || (t as usize) < triangles)
    });
    if !lanes_sound {
        return Err("a group's triangle is out of range".into());
    }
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
        groups: pack_groups(group_triangles, geometry),
        group_triangles: HugeArray::from_slice(group_triangles),
        depth: meta[0],
        coordinate_bound: [1, 2, 3].map(|k| f32::from_bits(meta[k])),
    };
    Ok((wide, f32::from_bits(meta[4])))
}
