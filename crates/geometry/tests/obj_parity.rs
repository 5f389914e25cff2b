//! The parallel OBJ reader against tobj's line loop (`single_index`, `triangulate`) merged as
//! penumbra merged it before (with made normals' creases kept, [`geometry::keep_creases`]): the
//! same positions, normals, texture coordinates, triangles, materials and groups, bit for bit, on every mesh in `../shared/data` and on generated files
//! mixing polygons, relative indices, partial `vt`/`vn`, groups and material switches.

mod common;

use common::data;
use geometry::{
    Group, Mesh, Vec2, Vec3, angle_weighted_normals, keep_creases, load_obj, load_obj_str,
};
use proptest::prelude::*;
use std::io::Read;
use std::path::Path;

/// What the loader made before: tobj's models, concatenated.
fn reference(text: &str, dir: &Path) -> (Mesh, Vec<String>) {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, materials) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |p| {
        tobj::load_mtl(dir.join(p))
    })
    .expect("tobj reads it");
    let mut names: Vec<String> = materials
        .unwrap_or_default()
        .into_iter()
        .map(|m| m.name)
        .collect();
    let any_uvs = models.iter().any(|m| !m.mesh.texcoords.is_empty());
    let mut mesh = Mesh {
        normals: Some(Vec::new()),
        uvs: any_uvs.then(Vec::new),
        ..Mesh::default()
    };
    let mut fallback = None;
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let mut positions: Vec<Vec3> = m.positions.chunks_exact(3).map(Vec3::from_slice).collect();
        let mut triangles: Vec<[u32; 3]> = m
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        let mut uvs: Vec<Vec2> = if m.texcoords.len() / 2 == positions.len() {
            m.texcoords.chunks_exact(2).map(Vec2::from_slice).collect()
        } else {
            vec![Vec2::ZERO; positions.len()]
        };
        let normals = if m.normals.len() == m.positions.len() {
            m.normals
                .chunks_exact(3)
                .map(|n| Vec3::from_slice(n).normalize_or_zero())
                .collect()
        } else {
            // Made normals keep the model's creases (vertices split, appended).
            let mut n = angle_weighted_normals(&positions, &triangles);
            keep_creases(&mut positions, &mut n, Some(&mut uvs), &mut triangles, 0);
            n
        };
        if let Some(all) = &mut mesh.uvs {
            all.extend(uvs);
        }
        let material = match m.material_id.filter(|&i| i < names.len()) {
            Some(i) => i as u32,
            None => *fallback.get_or_insert_with(|| {
                names.push("default".into());
                names.len() as u32 - 1
            }),
        };
        let start = mesh.triangles.len();
        mesh.positions.extend(positions);
        mesh.normals.as_mut().unwrap().extend(normals);
        mesh.triangles
            .extend(triangles.iter().map(|t| t.map(|i| i + base)));
        mesh.material_ids
            .extend(std::iter::repeat_n(material, triangles.len()));
        let end = mesh.triangles.len();
        match mesh.groups.last_mut() {
            Some(g) if g.name == model.name && g.triangles.end == start => g.triangles.end = end,
            _ => mesh.groups.push(Group {
                name: model.name.clone(),
                triangles: start..end,
            }),
        }
    }
    (mesh, names)
}

/// Asserts two meshes are the same, bit for bit, saying where they differ.
fn assert_same(ours: &Mesh, theirs: &Mesh, what: &str) {
    let bits3 = |v: &[Vec3]| {
        v.iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    let bits2 = |v: &[Vec2]| {
        v.iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(ours.triangles, theirs.triangles, "{what}: triangles");
    assert_eq!(
        bits3(&ours.positions),
        bits3(&theirs.positions),
        "{what}: positions"
    );
    assert_eq!(
        ours.normals.as_deref().map(bits3),
        theirs.normals.as_deref().map(bits3),
        "{what}: normals"
    );
    assert_eq!(
        ours.uvs.as_deref().map(bits2),
        theirs.uvs.as_deref().map(bits2),
        "{what}: texture coordinates"
    );
    assert_eq!(ours.material_ids, theirs.material_ids, "{what}: materials");
    assert_eq!(ours.groups, theirs.groups, "{what}: groups");
}

/// Every OBJ of the shared data, plain or compressed.
fn shared_meshes() -> Vec<std::path::PathBuf> {
    let mut found = Vec::new();
    for dir in std::fs::read_dir(data("")).expect("../shared/data") {
        let dir = dir.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).unwrap() {
            let f = f.unwrap().path();
            let name = f.file_name().unwrap().to_string_lossy().to_string();
            if name.ends_with(".obj") || name.ends_with(".obj.gz") {
                found.push(f);
            }
        }
    }
    found.sort();
    found
}

#[test]
fn every_shared_mesh_loads_as_tobj_read_it() {
    let meshes = shared_meshes();
    assert!(meshes.len() >= 12, "{meshes:?}");
    for path in meshes {
        let bytes = std::fs::read(&path).unwrap();
        let mut text = String::new();
        if bytes.starts_with(&[0x1f, 0x8b]) {
            flate2::read::GzDecoder::new(&bytes[..])
                .read_to_string(&mut text)
                .unwrap();
        } else {
            text = String::from_utf8(bytes).unwrap();
        }
        let (theirs, names) = reference(&text, path.parent().unwrap());
        let ours = load_obj(&path).unwrap_or_else(|e| panic!("{e}"));
        let what = path.display().to_string();
        assert_same(&ours.mesh, &theirs, &what);
        let ours_names: Vec<&str> = ours.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(ours_names, names, "{what}: material list");
    }
}

/// One generated statement of an OBJ file.
fn statement() -> impl Strategy<Value = String> {
    let index = prop_oneof![(1i64..=12).boxed(), (-6i64..=-1).boxed()];
    let corner = (
        index.clone(),
        proptest::option::of(index.clone()),
        proptest::option::of(index),
    )
        .prop_map(|(v, t, n)| match (t, n) {
            (None, None) => format!("{v}"),
            (Some(t), None) => format!("{v}/{t}"),
            (None, Some(n)) => format!("{v}//{n}"),
            (Some(t), Some(n)) => format!("{v}/{t}/{n}"),
        });
    let small = || -4i32..=4;
    prop_oneof![
        6 => (small(), small(), small()).prop_map(|(x, y, z)| format!("v {x} {y}.5 {z}")),
        3 => (0u8..10, small()).prop_map(|(u, v)| format!("vt 0.{u}5 {v}")),
        3 => (small(), small(), small()).prop_map(|(x, y, z)| format!("vn {x} {y} {z}.25")),
        6 => proptest::collection::vec(corner.clone(), 3..7).prop_map(|c| format!("f {}", c.join(" "))),
        1 => proptest::collection::vec(corner, 1..4).prop_map(|c| format!("l {}", c.join(" "))),
        1 => (0u8..3).prop_map(|k| format!("o part{k}")),
        1 => (0u8..3).prop_map(|k| format!("g group {k}")),
        1 => (0u8..3).prop_map(|k| format!("usemtl m{k}")),
        1 => Just("s 1".to_string()),
        1 => Just("# comment".to_string()),
    ]
}

/// The statements after twelve vertices, texture coordinates and normals, so that every index
/// the generator writes (1 to 12, or −1 to −6) is in range, and a first face.
fn file(statements: Vec<String>) -> String {
    let mut text = String::from("mtllib m.mtl\n");
    for k in 0..12 {
        text += &format!("v {k} {} {}\nvt 0.{k} 0.5\nvn 0 {k} 1\n", k * k % 7, k % 3);
    }
    text += "usemtl m1\nf 1 2 3\n";
    for s in statements {
        text += &s;
        text.push('\n');
    }
    text
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn generated_files_load_as_tobj_read_them(statements in proptest::collection::vec(statement(), 1..60)) {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.mtl"), "newmtl m0\nKd 1 0 0\nnewmtl m1\nKd 0 1 0\n").unwrap();
        let text = file(statements);
        let (theirs, names) = reference(&text, dir.path());
        let ours = load_obj_str(&text, Path::new("gen.obj"), dir.path()).unwrap();
        assert_same(&ours.mesh, &theirs, &text);
        let ours_names: Vec<&str> = ours.materials.iter().map(|m| m.name.as_str()).collect();
        prop_assert_eq!(ours_names, names);
    }
}

#[test]
fn runs_cut_anywhere_load_as_one() {
    // A file long enough to be cut into several runs, with continued lines across run edges.
    let mut text = String::new();
    let n = 150_000;
    for k in 0..n {
        text += &format!("v {k} {} \\\n{}\n", k % 17, k % 5);
    }
    for k in 0..n - 2 {
        text += &format!("f {} {} -1\n", k + 1, k + 2);
    }
    assert!(text.len() > 2 << 20);
    let (theirs, _) = reference(&text.replace(" \\\n", " "), Path::new("."));
    let ours = load_obj_str(&text, Path::new("long.obj"), Path::new(".")).unwrap();
    assert_same(&ours.mesh, &theirs, "long.obj");
    // An error far into the file still names its line.
    let bad = format!("{text}f 1 2 {}\n", n + 1);
    let err = load_obj_str(&bad, Path::new("long.obj"), Path::new(".")).unwrap_err();
    let line = 2 * n + (n - 2) + 1;
    assert!(
        err.to_string().starts_with(&format!("long.obj:{line}: ")),
        "{err}"
    );
}
