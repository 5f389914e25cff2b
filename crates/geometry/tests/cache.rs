//! The cache of loaded meshes and built trees: a tree read back answers every ray as the fresh
//! build does, bit for bit; a mesh read back is the mesh loaded; a truncated, corrupted or
//! foreign file is detected (with a warning), rebuilt and rewritten; a changed MTL library or a
//! changed mesh is not answered from a stale entry.

mod common;

use common::{Rng, data};
use geometry::{
    BuildPreset, Bvh, Cache, Mesh, SceneGeometry, Transform, Vec3, load_mesh_for, load_obj,
    load_obj_cached,
};
use std::path::Path;

/// The bunny placed twice, once turned, as a scene would place it.
fn scene() -> SceneGeometry {
    let bunny = load_obj(data("bunny/stanford-bunny.obj.gz")).unwrap().mesh;
    let mut g = SceneGeometry::new();
    g.add("a", &bunny, 0);
    let t = Transform {
        translate: Vec3::new(0.2, 0.0, 0.0),
        rotate_degrees: Vec3::new(0.0, 40.0, 0.0),
        scale: Vec3::splat(0.7),
    };
    g.add("b", &bunny.transformed(&t), 1);
    g
}

/// Every answer of a tree to seeded rays: closest hits (all fields) and occlusion.
fn answers(bvh: &Bvh) -> Vec<String> {
    let (lo, hi) = bvh.geometry().positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let mut rng = Rng(7);
    (0..20_000)
        .map(|_| {
            let o = lo + (hi - lo) * Vec3::new(rng.f32(), rng.f32(), rng.f32());
            let d = rng.dir();
            let hit = bvh.closest_hit(&geometry::Ray::new(o, d), 0.0, f32::INFINITY);
            let blocked = bvh.occluded(o, d, 0.3 * (hi - lo).length());
            format!(
                "{:?} {blocked}",
                hit.map(|h| (
                    h.t.to_bits(),
                    h.triangle,
                    h.barycentrics.to_array().map(f32::to_bits)
                ))
            )
        })
        .collect()
}

#[test]
fn a_tree_read_back_answers_as_the_fresh_build() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::new(dir.path());
    for preset in [BuildPreset::Morton, BuildPreset::Fastest, BuildPreset::Fast] {
        let fresh = Bvh::build(scene(), preset).unwrap();
        let first = Bvh::build_cached(scene(), preset, Some(&cache)).unwrap();
        let again = Bvh::build_cached(scene(), preset, Some(&cache)).unwrap();
        assert!(!first.stats().cached && again.stats().cached, "{preset:?}");
        assert_eq!(cache.take_warnings(), Vec::<String>::new());
        assert_eq!(again.stats().sah_cost, fresh.stats().sah_cost);
        assert_eq!(
            (again.stats().nodes, again.stats().depth),
            (fresh.stats().nodes, fresh.stats().depth)
        );
        assert_eq!(answers(&again), answers(&fresh), "{preset:?}");
    }
    // Another preset or other positions are other entries.
    let mut moved = scene();
    moved.positions[0].x += 1e-3;
    assert!(
        !Bvh::build_cached(moved, BuildPreset::Fast, Some(&cache))
            .unwrap()
            .stats()
            .cached
    );
    assert!(
        !Bvh::build_cached(scene(), BuildPreset::Medium, Some(&cache))
            .unwrap()
            .stats()
            .cached
    );
}

/// The cache's one file whose name starts with `kind`.
fn file_of(dir: &Path, kind: &str) -> std::path::PathBuf {
    let found: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(kind))
        .collect();
    assert_eq!(found.len(), 1, "{found:?}");
    found[0].clone()
}

#[test]
fn a_damaged_or_foreign_tree_file_is_rebuilt_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::new(dir.path());
    let fresh = Bvh::build(scene(), BuildPreset::Fast).unwrap();
    Bvh::build_cached(scene(), BuildPreset::Fast, Some(&cache)).unwrap();
    let path = file_of(dir.path(), "bvh-");
    let good = std::fs::read(&path).unwrap();
    let mut flipped = good.clone();
    flipped[good.len() / 2] ^= 0x10;
    let mut foreign = good.clone();
    foreign[0] = b'X';
    let damages: [(&str, Vec<u8>); 4] = [
        ("truncated", good[..good.len() - 100].to_vec()),
        ("a flipped bit", flipped),
        ("not a cache file", foreign),
        ("empty", Vec::new()),
    ];
    for (what, bytes) in damages {
        std::fs::write(&path, &bytes).unwrap();
        let bvh = Bvh::build_cached(scene(), BuildPreset::Fast, Some(&cache)).unwrap();
        assert!(!bvh.stats().cached, "{what}: trusted");
        let warnings = cache.take_warnings();
        assert!(
            warnings.len() == 1 && warnings[0].contains("damaged or foreign"),
            "{what}: {warnings:?}"
        );
        assert_eq!(answers(&bvh), answers(&fresh), "{what}");
        assert_eq!(std::fs::read(&path).unwrap(), good, "{what}: not rewritten");
        assert!(
            Bvh::build_cached(scene(), BuildPreset::Fast, Some(&cache))
                .unwrap()
                .stats()
                .cached
        );
    }
    // A sound file of another kind under this name: refused for its kind.
    let mesh_file = {
        load_obj_cached(data("bunny/bunny-npm-lowres.obj"), Some(&cache)).unwrap();
        file_of(dir.path(), "obj-")
    };
    std::fs::copy(&mesh_file, &path).unwrap();
    assert!(
        !Bvh::build_cached(scene(), BuildPreset::Fast, Some(&cache))
            .unwrap()
            .stats()
            .cached
    );
    assert!(cache.take_warnings()[0].contains("not a `bvh` file"));
}

/// Asserts two meshes are the same, bit for bit.
/// Whether two meshes have the same triangles, groups and materials, and the same positions
/// and texture coordinates at every triangle's corners, to the bit.
fn same_corners(a: &Mesh, b: &Mesh) -> bool {
    let corners = |m: &Mesh| {
        m.triangles
            .iter()
            .flatten()
            .map(|&i| {
                let p = m.positions[i as usize].to_array().map(f32::to_bits);
                let uv = m
                    .uvs
                    .as_ref()
                    .map(|u| u[i as usize].to_array().map(f32::to_bits));
                (p, uv)
            })
            .collect::<Vec<_>>()
    };
    corners(a) == corners(b) && a.material_ids == b.material_ids && a.groups == b.groups
}

fn same_mesh(a: &Mesh, b: &Mesh) -> bool {
    let bits = |m: &Mesh| {
        (
            m.positions
                .iter()
                .map(|p| p.to_array().map(f32::to_bits))
                .collect::<Vec<_>>(),
            m.normals.as_ref().map(|n| {
                n.iter()
                    .map(|p| p.to_array().map(f32::to_bits))
                    .collect::<Vec<_>>()
            }),
            m.uvs.as_ref().map(|n| {
                n.iter()
                    .map(|p| p.to_array().map(f32::to_bits))
                    .collect::<Vec<_>>()
            }),
        )
    };
    bits(a) == bits(b)
        && a.triangles == b.triangles
        && a.material_ids == b.material_ids
        && a.groups == b.groups
}

#[test]
fn a_mesh_read_back_is_the_mesh_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::new(dir.path());
    for rel in [
        "cornell_box/CornellBox-Original.obj",
        "sibenik/sibenik.obj.gz",
        "spot/spot_triangulated.obj",
    ] {
        let fresh = load_obj(data(rel)).unwrap();
        load_obj_cached(data(rel), Some(&cache)).unwrap();
        let back = load_obj_cached(data(rel), Some(&cache)).unwrap();
        assert!(same_mesh(&back.mesh, &fresh.mesh), "{rel}");
        assert_eq!(back.materials, fresh.materials, "{rel}");
        assert_eq!(back.warnings, fresh.warnings, "{rel}");
    }
    assert_eq!(cache.take_warnings(), Vec::<String>::new());
}

#[test]
fn a_mesh_read_back_warns_of_its_unknown_usemtl_as_the_mesh_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("m.obj");
    std::fs::write(dir.path().join("m.mtl"), "newmtl a\nKd 1 0 0\n").unwrap();
    std::fs::write(
        &obj,
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl zz\nf 1 2 3\n",
    )
    .unwrap();
    let cache = Cache::new(dir.path().join("cache"));
    let fresh = load_obj(&obj).unwrap();
    load_obj_cached(&obj, Some(&cache)).unwrap();
    let back = load_obj_cached(&obj, Some(&cache)).unwrap();
    assert!(
        fresh.warnings[0].contains(":5: `usemtl zz`"),
        "{:?}",
        fresh.warnings
    );
    assert_eq!(back.warnings, fresh.warnings);
    assert_eq!(cache.take_warnings(), Vec::<String>::new());
}

#[test]
fn a_changed_library_or_mesh_is_loaded_again_and_damage_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::new(dir.path().join("cache"));
    let obj = dir.path().join("m.obj");
    let mtl = dir.path().join("m.mtl");
    std::fs::write(&mtl, "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n").unwrap();
    std::fs::write(
        &obj,
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl blue\nf 1 2 3\n",
    )
    .unwrap();
    let first = load_obj_cached(&obj, Some(&cache)).unwrap();
    assert_eq!(first.mesh.material_ids, vec![1]);
    // The library now defines blue first: the cached material indices would be wrong.
    std::fs::write(&mtl, "newmtl blue\nKd 0 0 1\nnewmtl red\nKd 1 0 0\n").unwrap();
    let second = load_obj_cached(&obj, Some(&cache)).unwrap();
    assert_eq!(second.mesh.material_ids, vec![0]);
    assert_eq!(second.materials[0].name, "blue");
    // A changed mesh is another entry.
    std::fs::write(
        &obj,
        "mtllib m.mtl\nv 0 0 0\nv 2 0 0\nv 0 1 0\nusemtl blue\nf 1 2 3\n",
    )
    .unwrap();
    assert_eq!(
        load_obj_cached(&obj, Some(&cache)).unwrap().mesh.positions[1],
        Vec3::new(2.0, 0.0, 0.0)
    );
    // Damage to a mesh file: a warning, the mesh loaded, the file rewritten.
    let cached = std::fs::read_dir(dir.path().join("cache"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect::<Vec<_>>();
    for f in &cached {
        let bytes = std::fs::read(f).unwrap();
        std::fs::write(f, &bytes[..bytes.len() - 1]).unwrap();
    }
    let again = load_obj_cached(&obj, Some(&cache)).unwrap();
    assert_eq!(again.mesh.positions[1], Vec3::new(2.0, 0.0, 0.0));
    let warnings = cache.take_warnings();
    assert!(
        warnings.iter().any(|w| w.contains("damaged or foreign")),
        "{warnings:?}"
    );
    let folder = dir.path().join("cache").display().to_string();
    assert!(warnings.iter().all(|w| w.contains(&folder)), "{warnings:?}");
    // An unwritable folder: a warning, the mesh still loaded.
    let blocked = Cache::new(obj.join("not-a-folder"));
    assert!(load_obj_cached(&obj, Some(&blocked)).is_ok());
    assert!(blocked.take_warnings()[0].contains("cannot write cache file"));
}

#[test]
fn a_mesh_loaded_for_flat_shading_is_the_mesh_without_normals_and_cached_apart() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::new(dir.path());
    // The Cornell box's file gives normals; the bunny's makes them.
    for rel in [
        "cornell_box/CornellBox-Original.obj",
        "bunny/stanford-bunny.obj.gz",
    ] {
        let smooth = load_obj(data(rel)).unwrap();
        assert!(smooth.mesh.normals.is_some(), "{rel}");
        for cached in [None, Some(&cache), Some(&cache)] {
            let flat = load_mesh_for(data(rel), cached, false).unwrap();
            assert!(flat.mesh.normals.is_none(), "{rel}");
            // The same triangles, corner by corner (a smooth mesh made its normals splits the
            // vertices at its creases, so its vertex arrays may be longer).
            assert!(same_corners(&flat.mesh, &smooth.mesh), "{rel}");
            assert_eq!(flat.materials, smooth.materials, "{rel}");
            // The flat entry does not answer a smooth load.
            let back = load_mesh_for(data(rel), cached, true).unwrap();
            assert!(same_mesh(&back.mesh, &smooth.mesh), "{rel}");
        }
    }
    assert_eq!(cache.take_warnings(), Vec::<String>::new());
}
