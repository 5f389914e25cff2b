//! PLY meshes: the bunny written as binary (both byte orders, plain and gzip) and ASCII PLY loads
//! as the same triangles, positions and normals as its OBJ, bit for bit; per-vertex normals and
//! texture coordinates are read; bad files are errors naming the file, never panics.

mod common;

use common::data;
use geometry::{Mesh, ObjError, Vec3, load_mesh_cached, load_mesh_for, load_obj, load_ply};
use std::io::Write;
use std::path::Path;

/// The mesh as a PLY file: `format` is `ascii`, `binary_little_endian` or `binary_big_endian`.
fn ply_bytes(mesh: &Mesh, format: &str) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat {format} 1.0\ncomment written by a penumbra test\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    )
    .into_bytes();
    let big = format == "binary_big_endian";
    let f32s = |out: &mut Vec<u8>, x: f32| {
        out.extend(if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        })
    };
    for p in &mesh.positions {
        if format == "ascii" {
            writeln!(out, "{:?} {:?} {:?}", p.x, p.y, p.z).unwrap();
        } else {
            p.to_array().iter().for_each(|&x| f32s(&mut out, x));
        }
    }
    for t in &mesh.triangles {
        if format == "ascii" {
            writeln!(out, "3 {} {} {}", t[0], t[1], t[2]).unwrap();
        } else {
            out.push(3);
            for &i in t {
                out.extend(if big {
                    (i as i32).to_be_bytes()
                } else {
                    (i as i32).to_le_bytes()
                });
            }
        }
    }
    out
}

fn bits(v: &[Vec3]) -> Vec<[u32; 3]> {
    v.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

#[test]
fn the_bunny_as_ply_is_the_bunny_as_obj() {
    let obj = load_obj(data("bunny/stanford-bunny.obj.gz")).unwrap().mesh;
    // The file's own vertices (a smooth load splits some at the creases it keeps).
    let file = load_mesh_for(data("bunny/stanford-bunny.obj.gz"), None, false)
        .unwrap()
        .mesh;
    let dir = tempfile::tempdir().unwrap();
    for format in ["binary_little_endian", "binary_big_endian", "ascii"] {
        let bytes = ply_bytes(&file, format);
        let path = dir.path().join(format!("bunny-{format}.ply"));
        std::fs::write(&path, &bytes).unwrap();
        let gz = dir.path().join(format!("bunny-{format}.ply.gz"));
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(&bytes).unwrap();
        std::fs::write(&gz, enc.finish().unwrap()).unwrap();
        for p in [&path, &gz] {
            let ply = load_mesh_cached(p, None).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(ply.mesh.triangles, obj.triangles, "{format}");
            assert_eq!(bits(&ply.mesh.positions), bits(&obj.positions), "{format}");
            assert_eq!(
                bits(ply.mesh.normals.as_ref().unwrap()),
                bits(obj.normals.as_ref().unwrap()),
                "{format}: the same angle-weighted normals"
            );
            assert_eq!(ply.materials.len(), 1);
            assert_eq!(ply.mesh.groups[0].triangles, 0..obj.triangles.len());
            // Loaded to be shaded flat: the same mesh, without normals.
            let flat = load_mesh_for(p, None, false).unwrap().mesh;
            assert_eq!(flat.normals, None, "{format}");
            assert_eq!(flat.triangles, file.triangles, "{format}");
            assert_eq!(bits(&flat.positions), bits(&file.positions), "{format}");
        }
    }
}

#[test]
fn normals_texture_coordinates_and_polygons_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("quad.ply");
    std::fs::write(
        &path,
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
         property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
         property float u\nproperty float v\nelement face 1\nproperty list uchar uint vertex_indices\n\
         element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n\
         0 0 0 0 0 2 0 0\n1 0 0 0 0 2 1 0\n1 1 0 0 0 2 1 1\n0 1 0 0 0 2 0 1\n4 0 1 2 3\n0 1\n",
    )
    .unwrap();
    let m = load_ply(&path).unwrap().mesh;
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.normals.unwrap()[2], Vec3::Z, "made unit");
    assert_eq!(m.uvs.unwrap()[2], geometry::Vec2::ONE);
}

#[test]
fn bad_ply_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let obj = load_obj(data("bunny/bunny-npm-lowres.obj")).unwrap().mesh;
    let good = ply_bytes(&obj, "binary_little_endian");
    let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("truncated", good[..good.len() - 7].to_vec()),
        ("not a ply", b"solid cube\nfacet normal 0 0 1\n".to_vec()),
        ("empty", Vec::new()),
        (
            "index out of range",
            format!("{header}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").into_bytes(),
        ),
        (
            "negative index",
            format!("{header}0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n").into_bytes(),
        ),
        (
            "a two-corner face",
            format!("{header}0 0 0\n1 0 0\n0 1 0\n2 0 1\n").into_bytes(),
        ),
        (
            "not finite",
            format!("{header}0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n").into_bytes(),
        ),
        (
            "a word for a number",
            format!("{header}0 zero 0\n1 0 0\n0 1 0\n3 0 1 2\n").into_bytes(),
        ),
        ("ends early", format!("{header}0 0 0\n1 0 0\n").into_bytes()),
    ];
    // What some of the messages must say besides the file: where, and what was expected.
    let says = |what: &str| match what {
        "truncated" => "the file ends inside the 3674 `face` entries its header declares",
        "a word for a number" => "line 10: `0 zero 0` is not a `vertex` entry",
        "ends early" => "line 12: the file ends after 2 of the 3 `vertex` entries",
        _ => "",
    };
    for (what, bytes) in cases {
        let path = dir.path().join("bad.ply");
        std::fs::write(&path, &bytes).unwrap();
        match load_ply(&path) {
            Err(e @ (ObjError::Format { .. } | ObjError::Io { .. })) => {
                let e = e.to_string();
                assert!(e.contains("bad.ply"), "{what}: {e}");
                assert!(e.contains(says(what)), "{what}: {e}");
            }
            other => panic!(
                "{what}: expected an error, got {:?}",
                other.map(|o| o.mesh.triangles.len())
            ),
        }
    }
    assert!(load_ply(Path::new("/nonexistent/x.ply")).is_err());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]

    /// Mutated files (bytes changed, cut short, headers edited) load or fail, never panic.
    #[test]
    fn mutated_ply_files_never_panic(
        flips in proptest::collection::vec((0usize..4000, proptest::prelude::any::<u8>()), 0..6),
        cut in 0usize..4000,
        ascii in proptest::prelude::any::<bool>(),
    ) {
        let obj = geometry::primitives::uv_sphere(1.0, 1);
        let mut bytes = ply_bytes(&obj, if ascii { "ascii" } else { "binary_little_endian" });
        for (at, b) in flips {
            let n = bytes.len();
            bytes[at % n] = b;
        }
        bytes.truncate(cut.max(1).min(bytes.len()));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.ply");
        std::fs::write(&path, &bytes).unwrap();
        if let Ok(loaded) = load_ply(&path) {
            let n = loaded.mesh.positions.len() as u32;
            proptest::prop_assert!(loaded.mesh.triangles.iter().flatten().all(|&i| i < n));
        }
    }
}
