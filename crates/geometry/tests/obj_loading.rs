//! OBJ/MTL loading: counts, bounds and materials of every shared mesh match `stats.json`, and bad
//! input gives an error (or, for a missing .mtl, a warning) naming the file and the line.

mod common;

use common::data;
use geometry::{ObjError, load_obj, load_obj_str};
use std::collections::BTreeSet;
use std::path::Path;

#[test]
fn every_shared_mesh_matches_its_recorded_counts_and_bounds() {
    let text = std::fs::read_to_string(data("stats.json")).expect("stats.json");
    let stats: serde_json::Value = serde_json::from_str(&text).unwrap();
    for entry in stats.as_array().unwrap() {
        let file = entry["file"].as_str().unwrap();
        let obj = load_obj(data(file)).unwrap_or_else(|e| panic!("{e}"));
        let mesh = &obj.mesh;
        assert_eq!(
            mesh.triangle_count() as u64,
            entry["triangles"].as_u64().unwrap(),
            "{file}"
        );
        // stats.json bounds cover every `v` line; tobj drops unreferenced vertices, so ours may
        // only be smaller, and by little.
        let (lo, hi) = mesh.bounds().unwrap();
        let vec = |k: &str| {
            let a: Vec<f32> = entry[k]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() as f32)
                .collect();
            geometry::Vec3::from_slice(&a)
        };
        let (slo, shi) = (vec("bbox_min"), vec("bbox_max"));
        let tol = (shi - slo).length() * 1e-5;
        assert!(
            lo.cmpge(slo - tol).all() && hi.cmple(shi + tol).all(),
            "{file}: {lo} {hi}"
        );
        assert!(
            (lo - slo).length() + (hi - shi).length() < (shi - slo).length() * 0.02,
            "{file}"
        );
        assert!(mesh.normals.as_ref().unwrap().iter().all(|n| n.is_finite()));
        let used: BTreeSet<&str> = mesh
            .material_ids
            .iter()
            .map(|&m| obj.materials[m as usize].name.as_str())
            .collect();
        let expected: BTreeSet<&str> = entry["materials_used"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_str().unwrap())
            .collect();
        if !expected.is_empty() {
            assert_eq!(used, expected, "{file}");
            assert!(obj.warnings.is_empty(), "{file}: {:?}", obj.warnings);
        }
    }
}

#[test]
fn cornell_box_has_36_triangles_8_materials_and_an_emissive_light() {
    let obj = load_obj(data("cornell_box/CornellBox-Original.obj")).unwrap();
    assert_eq!(obj.mesh.triangle_count(), 36);
    assert_eq!(obj.materials.len(), 8);
    let light = obj.materials.iter().find(|m| m.name == "light").unwrap();
    let ke = light.ke.expect("Ke");
    assert!(ke.iter().all(|&c| c > 0.0), "{ke:?}");
    // Eight `g` lines, but `g tallBox` comes after the tall box's faces and owns none (the
    // file puts each box's faces under the group line before it): seven groups have triangles.
    let names: Vec<&str> = obj.mesh.groups.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "floor",
            "ceiling",
            "backWall",
            "rightWall",
            "leftWall",
            "shortBox",
            "light"
        ]
    );
}

#[test]
fn sibenik_has_73564_triangles_14_used_materials_and_textures() {
    let obj = load_obj(data("sibenik/sibenik.obj.gz")).unwrap();
    assert_eq!(obj.mesh.triangle_count(), 73_564);
    let used: BTreeSet<u32> = obj.mesh.material_ids.iter().copied().collect();
    assert_eq!(used.len(), 14);
    assert!(obj.mesh.uvs.is_some());
    let textured = obj
        .materials
        .iter()
        .filter(|m| matches!(&m.maps.kd, Some(Ok(t)) if t.path.exists()))
        .count();
    assert_eq!(textured, 8);
}

#[test]
fn full_dragon_has_871414_triangles() {
    let obj = load_obj(data("dragon/dragon_vrip.obj.gz")).unwrap();
    assert_eq!(obj.mesh.triangle_count(), 871_414);
}

#[test]
fn dissolve_falls_back_to_one_minus_tr() {
    let dir = std::env::temp_dir().join(format!("penumbra-mtl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl a\nKd 1 0 0\nTr 0.25\nnewmtl b\nd 0.5\nTr 0.9\n",
    )
    .unwrap();
    let obj = load_obj_str(
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n",
        Path::new("t.obj"),
        &dir,
    )
    .unwrap();
    let d: Vec<_> = obj.materials.iter().map(|m| m.d).collect();
    assert_eq!(d, vec![Some(0.75), Some(0.5)]);
    std::fs::remove_dir_all(dir).ok();
}

fn parse_error(text: &str) -> (usize, String) {
    match load_obj_str(text, Path::new("bad.obj"), Path::new(".")) {
        Err(e @ ObjError::Parse { line, .. }) => (line, e.to_string()),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn bad_input_names_the_file_and_the_line() {
    let (line, msg) = parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
    assert_eq!(line, 4, "{msg}");
    assert!(
        msg.starts_with("bad.obj:4:") && msg.contains("out of range"),
        "{msg}"
    );

    let (line, msg) = parse_error("v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n");
    assert_eq!(line, 2, "{msg}");
    assert!(msg.contains("`zero`"), "{msg}");

    // Numbers that parse but make no point or direction.
    for (text, at, bad) in [
        ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", 2, "`nan`"),
        ("v 0 0 0\nv 1 0 0\nv 0 1e39 0\nf 1 2 3\n", 3, "`1e39`"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 -inf 1\nvn 0 0 1\nf 1//1 2//2 3//3\n",
            5,
            "`-inf`",
        ),
    ] {
        let (line, msg) = parse_error(text);
        assert_eq!(line, at, "{msg}");
        assert!(msg.contains(bad) && msg.contains("finite"), "{msg}");
    }

    let (line, msg) = parse_error("# nothing here\n");
    assert_eq!(line, 1);
    assert!(msg.contains("no faces"), "{msg}");
    let (line, _) = parse_error("");
    assert_eq!(line, 1);

    let err = load_obj("/nonexistent/penumbra/missing.obj").unwrap_err();
    assert!(
        err.to_string()
            .contains("/nonexistent/penumbra/missing.obj"),
        "{err}"
    );
}

#[test]
fn a_missing_mtl_is_a_warning_with_the_default_material() {
    let obj = load_obj_str(
        "# a comment\nmtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
        Path::new("scene.obj"),
        Path::new("/nonexistent"),
    )
    .expect("loads with a warning");
    assert_eq!(obj.materials.len(), 1);
    assert_eq!(obj.materials[0].name, "default");
    assert_eq!(obj.warnings.len(), 1, "{:?}", obj.warnings);
    let w = &obj.warnings[0];
    assert!(
        w.starts_with("scene.obj:2:") && w.contains("nowhere.mtl"),
        "{w}"
    );
}

#[test]
fn short_faces_continued_lines_and_degenerate_meshes_are_caught() {
    // A face of two vertices is an error at its line, not dropped.
    let (line, msg) = parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n");
    assert_eq!(line, 5, "{msg}");
    assert!(msg.contains("at least 3 vertices, found 2"), "{msg}");
    // A relative index reaching before the first vertex so far (tobj overflowed on it).
    let (line, msg) = parse_error("v 0 0 0\nf -1 -2 -3\nv 1 0 0\nv 0 1 0\n");
    assert_eq!(line, 2, "{msg}");
    assert!(msg.contains("out of range"), "{msg}");
    let (line, _) = parse_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-2 2/1 3/1\n");
    assert_eq!(line, 5);
    // A `\` continues a line; the lines after it keep their numbers.
    let ok = load_obj_str(
        "v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 \\\n 3\n",
        Path::new("cont.obj"),
        Path::new("."),
    )
    .expect("a continued line loads");
    assert_eq!(ok.mesh.triangles.len(), 1);
    assert_eq!(ok.mesh.positions[1], glam::Vec3::X);
    let (line, msg) = parse_error("v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 9\n");
    assert_eq!(line, 5, "{msg}");
    // Every triangle without an area: it loads, with a warning naming the file.
    let flat = load_obj_str(
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
        Path::new("line.obj"),
        Path::new("."),
    )
    .expect("loads");
    assert!(
        flat.warnings
            .iter()
            .any(|w| w.starts_with("line.obj") && w.contains("degenerate")),
        "{:?}",
        flat.warnings
    );
}

#[test]
fn a_junk_or_faraway_material_library_is_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let inner = dir.path().join("mesh");
    std::fs::create_dir(&inner).unwrap();
    std::fs::write(inner.join("junk.mtl"), "\u{1}\u{2}garbage here\n").unwrap();
    std::fs::write(dir.path().join("up.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let obj_path = inner.join("m.obj");
    std::fs::write(&obj_path, format!("mtllib junk.mtl\n{tri}")).unwrap();
    let junk = load_obj(&obj_path).unwrap();
    assert!(
        junk.warnings
            .iter()
            .any(|w| w.contains("junk.mtl") && w.contains("no material")),
        "{:?}",
        junk.warnings
    );
    std::fs::write(&obj_path, format!("mtllib ../up.mtl\n{tri}")).unwrap();
    let up = load_obj(&obj_path).unwrap();
    assert_eq!(up.materials[0].name, "red");
    assert!(
        up.warnings
            .iter()
            .any(|w| w.contains("up.mtl") && w.contains("outside")),
        "{:?}",
        up.warnings
    );
}

#[test]
fn a_byte_order_mark_and_windows_line_ends_are_read_past() {
    let obj = load_obj_str(
        "\u{feff}v 0 0 0\r\nv 1 0 0\r\nv 0 1 \\\r\n0\r\nf 1 2 3\r\n",
        Path::new("bom.obj"),
        Path::new("."),
    )
    .unwrap();
    assert_eq!(obj.mesh.triangles.len(), 1);
    assert_eq!(obj.mesh.positions[0], geometry::Vec3::ZERO);
    assert_eq!(obj.mesh.positions[2], geometry::Vec3::Y);
}

#[test]
fn a_one_value_colour_is_grey_and_a_two_value_one_a_warning_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n";
    std::fs::write(
        dir.path().join("m.mtl"),
        "newmtl a\nKd 0.5\nKs 0.25 0.5 1\n",
    )
    .unwrap();
    let loaded = load_obj_str(obj, Path::new("g.obj"), dir.path()).expect("loads");
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let a = &loaded.materials[0];
    assert_eq!(a.name, "a");
    assert_eq!(a.kd, Some([0.5; 3]), "{a:?}");
    assert_eq!(a.ks, Some([0.25, 0.5, 1.0]), "{a:?}");
    // Two values (tobj panicked on them): the default material and a warning naming the line.
    std::fs::write(dir.path().join("m.mtl"), "newmtl a\nKs 1 1 1\nKd 1 2\n").unwrap();
    let loaded = load_obj_str(obj, Path::new("g.obj"), dir.path()).expect("loads");
    assert_eq!(loaded.materials[0].name, "default");
    let w = &loaded.warnings[0];
    assert!(w.contains("m.mtl: line 3: `Kd` expects 3 numbers"), "{w}");
}

#[test]
fn a_usemtl_naming_no_material_of_the_library_is_a_warning_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.mtl"), "newmtl a\nKd 1 0 0\n").unwrap();
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n\nusemtl zz\nf 1 3 2\n";
    let loaded = load_obj_str(obj, Path::new("g.obj"), dir.path()).expect("loads");
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    let w = &loaded.warnings[0];
    assert!(
        w.starts_with("g.obj:8: `usemtl zz`: no material of that name"),
        "{w}"
    );
    // The first face keeps its material, the second takes the default one.
    let names: Vec<&str> = loaded.materials.iter().map(|m| m.name.as_str()).collect();
    let ids = &loaded.mesh.material_ids;
    assert_eq!(names[ids[0] as usize], "a");
    assert_eq!(names[ids[1] as usize], "default");
}

#[test]
fn a_box_without_normals_is_shaded_flat_and_a_smooth_one_stays_smooth() {
    // A cube of 8 shared corners, as simple exporters write it (no `vn`).
    let cube = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
        f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    let mesh = load_obj_str(cube, Path::new("cube.obj"), Path::new(""))
        .unwrap()
        .mesh;
    let normals = mesh.normals.as_ref().unwrap();
    // Each corner shows its own face's normal: 3 vertices at each of the 8 corners.
    assert_eq!(mesh.positions.len(), 24);
    for t in &mesh.triangles {
        let p = t.map(|i| mesh.positions[i as usize]);
        let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for &i in t {
            assert!((normals[i as usize] - face).length() < 1e-6);
        }
    }
    // A sphere of 32 segments and 16 rings (neighbouring faces within about 11°) is not split.
    let sphere = geometry::primitives::uv_sphere(1.0, 3);
    let mut text = String::new();
    for p in &sphere.positions {
        text += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for t in &sphere.triangles {
        text += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let loaded = load_obj_str(&text, Path::new("sphere.obj"), Path::new(""))
        .unwrap()
        .mesh;
    assert_eq!(
        loaded.positions.len(),
        sphere.positions.len(),
        "no vertex split"
    );
}

#[test]
fn one_mtllib_may_name_several_libraries_or_one_with_spaces() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("a.mtl"), "newmtl g\nKd 0 1 0\n").unwrap();
    std::fs::write(d.join("b.mtl"), "newmtl b\nKd 0 0 1\n").unwrap();
    std::fs::write(d.join("my mats.mtl"), "newmtl r\nKd 1 0 0\n").unwrap();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    for (library, faces, want) in [
        (
            "a.mtl b.mtl",
            "usemtl g\nf 1 2 3\nusemtl b\nf 1 3 2\n",
            vec![("g", 1), ("b", 2)],
        ),
        ("my mats.mtl", "usemtl r\nf 1 2 3\n", vec![("r", 0)]),
    ] {
        std::fs::write(d.join("m.obj"), format!("mtllib {library}\n{tri}{faces}")).unwrap();
        let obj = load_obj(d.join("m.obj")).unwrap();
        assert!(obj.warnings.is_empty(), "{library}: {:?}", obj.warnings);
        for (t, (name, channel)) in want.iter().enumerate() {
            let m = &obj.materials[obj.mesh.material_ids[t] as usize];
            assert_eq!(&m.name, name, "{library}");
            assert_eq!(m.kd.map(|kd| kd[*channel]), Some(1.0), "{library}: {name}");
        }
    }
}

#[test]
fn smoothing_groups_decide_where_made_normals_are_shared() {
    // A low pyramid: its faces meet at about 24°, within the crease angle.
    let pyramid = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv 0 0.3 0\n";
    let faces = ["f 1 5 2\n", "f 2 5 3\n", "f 3 5 4\n", "f 4 5 1\n"];
    let load = |groups: [&str; 4]| {
        let mut text = pyramid.to_string();
        for (g, f) in groups.iter().zip(faces) {
            text += g;
            text += f;
        }
        let mesh = load_obj_str(&text, Path::new("p.obj"), Path::new(""))
            .unwrap()
            .mesh;
        // How many normals the apex has.
        let apex = geometry::Vec3::new(0.0, 0.3, 0.0);
        let normals = mesh.normals.as_ref().unwrap();
        let mut at_apex: Vec<_> = (0..mesh.positions.len())
            .filter(|&i| mesh.positions[i] == apex)
            .map(|i| normals[i].to_array().map(f32::to_bits))
            .collect();
        at_apex.sort();
        at_apex.dedup();
        at_apex.len()
    };
    // No `s` at all, or one group for all: one smooth normal at the apex.
    assert_eq!(load(["", "", "", ""]), 1);
    assert_eq!(load(["s 1\n", "", "", ""]), 1);
    // `s off`: each face its own (flat); two groups: one each.
    assert_eq!(load(["s off\n", "", "", ""]), 4);
    assert_eq!(load(["s 1\n", "", "s 2\n", ""]), 2);
    assert_eq!(load(["s 1\n", "s 0\n", "s 1\n", ""]), 2);
    assert_eq!(load(["s 1\n", "s 0\n", "s 2\n", ""]), 3);
}

/// A big OBJ (several of the loader's 1 MiB runs) with `bad` as its line `at`, plain and
/// gzipped, loaded on one worker and on two: the same error, naming that line, every way.
fn big_obj_error(bad: &str, at: usize) -> Vec<String> {
    use std::io::Write;
    let mut text = String::new();
    let grid = 400;
    for i in 0..grid * grid {
        text.push_str(&format!("v {} {} 0.25\n", i % grid, i / grid));
    }
    for i in 0..grid * (grid - 1) - 1 {
        text.push_str(&format!("f {} {} {}\n", i + 1, i + 2, i + grid + 1));
    }
    let mut lines: Vec<&str> = text.lines().collect();
    assert!(text.len() > 3 << 20 && at < lines.len());
    lines[at - 1] = bad;
    let text = lines.join("\n") + "\n";
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("big.obj");
    std::fs::write(&plain, &text).unwrap();
    let gz = dir.path().join("big.obj.gz");
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(text.as_bytes()).unwrap();
    std::fs::write(&gz, e.finish().unwrap()).unwrap();
    let mut messages = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for path in [&plain, &gz] {
            let err = pool.install(|| load_obj(path)).expect_err("a bad line");
            let name = path.file_name().unwrap().to_str().unwrap();
            messages.push(err.to_string().replace(name, "FILE"));
        }
    }
    messages
}

#[test]
fn errors_in_later_runs_of_big_files_name_their_line_plain_or_gzipped_on_any_workers() {
    // A malformed line (the run stops there) and an index beyond the file's vertices (found
    // when the runs are joined), both far past the first run.
    for (bad, at, says) in [
        ("v 1 zero 2", 150_000, "`v` expects numbers"),
        ("f 1 2 999999", 200_000, "out of range"),
    ] {
        let messages = big_obj_error(bad, at);
        for m in &messages {
            assert!(
                m.contains(&format!("FILE:{at}:")) && m.contains(says),
                "{m}"
            );
        }
        assert!(messages.iter().all(|m| *m == messages[0]), "{messages:?}");
    }
}
