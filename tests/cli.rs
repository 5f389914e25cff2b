//! The `penumbra` command end to end: each subcommand on a real scene, and bad input exiting 2
//! with a message naming the line and key, without writing (or clobbering) any output file.

mod common;

use common::{SMALL, cornell, penumbra, stderr};
use std::path::{Path, PathBuf};

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.png");
    let o = penumbra(
        &[
            &["render", &cornell(), "-o", out.to_str().unwrap()][..],
            &SMALL,
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("Mrays/s"),
        "summary expected: {}",
        stderr(&o)
    );
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (48, 40));
    let quiet = penumbra(
        &[
            &["render", &cornell(), "-q", "-o", out.to_str().unwrap()][..],
            &SMALL,
        ]
        .concat(),
    );
    assert!(
        quiet.status.success() && quiet.stderr.is_empty(),
        "{}",
        stderr(&quiet)
    );
}

#[test]
fn a_bad_mtl_value_names_the_mtl_file_its_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("m.mtl"),
        "newmtl good\nKd 1 1 1\n\nnewmtl bad\nKa 0 0 0\nKd -0.5 1 1\n",
    )
    .unwrap();
    let (o, out) = render_mesh(
        dir.path(),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl bad\nf 1 2 3\n",
        &[],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("m.mtl:6:") && err.contains("`Kd` of material `bad`"),
        "{err}"
    );
    assert!(!out.exists());
}

/// Renders a scene of one mesh (`obj` written as `mesh.obj` in `dir`) to a PNG beside it.
fn render_mesh(dir: &Path, obj: &str, extra: &[&str]) -> (std::process::Output, PathBuf) {
    std::fs::write(dir.join("mesh.obj"), obj).unwrap();
    let scene = scene_file(dir, "mesh.toml", "[[objects]]\nmesh = \"mesh.obj\"\n");
    let out = dir.join("mesh.png");
    let args = [
        &[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ][..],
        extra,
    ];
    (penumbra(&args.concat()), out)
}

#[test]
fn quiet_silences_the_summary_but_not_warnings() {
    // A mesh whose material library is missing: a warning, and the render goes on.
    let dir = tempfile::tempdir().unwrap();
    let (o, _) = render_mesh(
        dir.path(),
        "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        &["-q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning:") && err.contains("nowhere.mtl"),
        "{err}"
    );
    assert!(!err.contains("Mrays/s"), "{err}");
}

#[test]
fn compare_and_info_run_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp.png");
    let o = penumbra(
        &[
            &["compare", &cornell(), "-q", "-o", out.to_str().unwrap()][..],
            &SMALL,
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("ceiling") && text.contains('%'), "{text}");
    let img = image::open(&out).unwrap();
    assert!(img.width() > 3 * 48 && img.height() > 40);
    let o = penumbra(&["info", &cornell()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("triangles   32") && text.contains("ceiling") && text.contains("bvh"),
        "{text}"
    );
    // The memory line's parts add up to its total (to its printed precision).
    let line = text
        .lines()
        .find(|l| l.starts_with("memory"))
        .expect("a memory line");
    let numbers: Vec<f64> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect();
    let (total, parts) = numbers.split_first().unwrap();
    assert_eq!(parts.len(), 6, "{line}");
    assert!((parts.iter().sum::<f64>() - total).abs() <= 0.3, "{line}");
    assert!(
        text.contains("peak") || !cfg!(target_os = "linux"),
        "{text}"
    );
}

/// Writes a scene next to a copy of nothing else; returns its path.
fn scene_file(dir: &Path, name: &str, body: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        "[camera]\neye = [0, 1, 5]\ntarget = [0, 0, 0]\n[image]\nwidth = 16\nheight = 16\nspp = 1\n{body}"
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn bad_scenes_exit_2_naming_line_and_key_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "unknown.toml",
            "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = 3\n",
            ":11:1:",
            "intensity",
        ),
        (
            "type.toml",
            "[[objects]]\nshape = \"sphere\"\nradius = \"big\"\n",
            ":10:10:",
            "radius",
        ),
        (
            "missing.toml",
            "[[objects]]\nmesh = \"nowhere.obj\"\n",
            ":9:1:",
            "objects[0].mesh",
        ),
        (
            "cutoff.toml",
            "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\naxis = [0, -1, 0]\ncutoff = 120\n",
            ":12:1:",
            "lights[0].cutoff",
        ),
        (
            "long.toml",
            "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nattenuation = [1, 0, 0, 5]\n",
            ":11:15:",
            "attenuation: invalid length 4, expected an array of 3 numbers",
        ),
        (
            "duplicate.toml",
            "[[lights]]\ntype = \"point\"\ntype = \"spot\"\nposition = [0, 1, 0]\n",
            ":10:1:",
            "duplicate key `type`",
        ),
        (
            "radius.toml",
            "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nshape = \"sphere\"\nradius = 0\n",
            ":12:1:",
            "lights[0].radius",
        ),
        (
            "negative.toml",
            "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nshape = \"disk\"\nradius = -1\nnormal = [0, -1, 0]\n",
            ":12:1:",
            "lights[0].radius",
        ),
        (
            "normal.toml",
            "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nshape = \"rect\"\nsize = [1, 1]\nnormal = [0, 0, 0]\n",
            ":13:1:",
            "lights[0].normal",
        ),
        (
            "samples.toml",
            "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nshape = \"sphere\"\nradius = 1\nsamples = 0\n",
            ":13:1:",
            "lights[0].samples",
        ),
        (
            "directional.toml",
            "[[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nshape = \"sphere\"\nradius = 1\n",
            ":11:1:",
            "lights[0].shape",
        ),
        (
            "emitter.toml",
            "[materials.lamp]\nemitter = true\n[[objects]]\nshape = \"sphere\"\nname = \"globe\"\nmaterial = \"lamp\"\n",
            ":9:1:",
            "materials.lamp.emitter",
        ),
    ];
    let existing = dir.path().join("existing.png");
    std::fs::write(&existing, b"keep me").unwrap();
    for (name, body, at, key) in cases {
        let scene = scene_file(dir.path(), name, body);
        for out in [dir.path().join("new.png"), existing.clone()] {
            let o = penumbra(&[
                "render",
                scene.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ]);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{name}: {err}");
            assert!(
                err.contains(&format!("{name}{at}")) && err.contains(key),
                "{name}: {err}"
            );
        }
        assert!(
            !dir.path().join("new.png").exists(),
            "{name} wrote an output file"
        );
        assert_eq!(
            std::fs::read(&existing).unwrap(),
            b"keep me",
            "{name} clobbered a file"
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            n.ends_with(".tmp").then_some(n)
        })
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn absurd_settings_and_usage_errors_exit_2() {
    for (flag, value) in [
        ("--width", "0"),
        ("--height", "100000"),
        ("--spp", "0"),
        ("--threads", "100000"),
        ("--threads", "many"),
    ] {
        let o = penumbra(&[
            "render",
            &cornell(),
            flag,
            value,
            "-o",
            "/tmp/penumbra-never.png",
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
    assert!(!Path::new("/tmp/penumbra-never.png").exists());
    assert_eq!(penumbra(&["render"]).status.code(), Some(2));
    assert_eq!(
        penumbra(&["render", &cornell(), "-o", "x.jpg"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(
        penumbra(&["info", "/nonexistent.toml"]).status.code(),
        Some(2)
    );
    for (flag, value) in [
        ("--width", "0"),
        ("--repeats", "0"),
        ("--threads", "1,5000"),
    ] {
        let o = penumbra(&["bench", &cornell(), flag, value]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "bench {flag} {value}: {}",
            stderr(&o)
        );
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
}

#[test]
fn bench_on_a_mesh_that_is_one_point_exits_2_naming_the_file() {
    // Every vertex in one place: the peer's camera would sit on the box centre.
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("point.obj");
    std::fs::write(&obj, "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n").unwrap();
    let o = penumbra(&["bench", obj.to_str().unwrap(), "--repeats", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("point.obj"), "{}", stderr(&o));
    assert!(stderr(&o).contains("single point"), "{}", stderr(&o));
}

#[test]
fn bench_measures_each_thread_count_on_the_same_rays_and_reports_their_scaling() {
    // The thread counts take turns in each round; every count must find the same hits.
    let o = penumbra(&[
        "bench",
        &cornell(),
        "--threads",
        "1,2",
        "--width",
        "64",
        "--height",
        "48",
        "--repeats",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    let of = |event: &str, kind: &str| -> Vec<&serde_json::Value> {
        lines
            .iter()
            .filter(|v| v["event"] == event && v["kind"] == kind)
            .collect()
    };
    for (kind, counted) in [
        ("primary", "hits"),
        ("shadow", "occluded"),
        ("random", "hit_fraction"),
        ("render", "rays"),
    ] {
        let rays = of("rays", kind);
        let threads: Vec<u64> = rays
            .iter()
            .map(|v| v["threads"].as_u64().unwrap())
            .collect();
        assert_eq!(threads, [1, 2], "{kind}: one line per thread count");
        assert_eq!(rays[0][counted], rays[1][counted], "{kind}: {counted}");
        assert!(rays.iter().all(|v| v["mrays_best"].as_f64().unwrap() > 0.0));
        let scaling = of("scaling", kind);
        assert_eq!(scaling.len(), 1, "{kind}: one scaling line, for 2 threads");
        assert_eq!(scaling[0]["threads"], 2);
        // Best one-thread time over best two-thread time, from the lines above.
        let best = |v: &serde_json::Value| v["best_s"].as_f64().unwrap();
        let x = scaling[0]["vs_one_thread"].as_f64().unwrap();
        assert!(
            (x - best(rays[0]) / best(rays[1])).abs() < 1e-9 * x,
            "{kind}: {x}"
        );
    }
}

#[test]
fn a_render_bigger_than_the_memory_available_exits_2_before_rendering() {
    // Every layer of the largest image allowed takes about 47 GiB: the kernel would kill it part-way.
    let available_gib = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            let line = m
                .lines()
                .find(|l| l.starts_with("MemAvailable:"))?
                .to_string();
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        })
        .map(|kib| kib >> 20);
    let Some(gib) = available_gib.filter(|&g| g < 40) else {
        eprintln!("skipped: this machine has {available_gib:?} GiB available, enough to render it");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("huge.exr");
    let o = penumbra(&[
        "render",
        &cornell(),
        "--width",
        "16384",
        "--height",
        "16384",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("16384×16384 EXR") && e.contains("GiB"),
        "{gib} GiB: {e}"
    );
    assert!(!out.exists());
}

#[test]
fn a_second_render_reads_the_cache_and_makes_the_same_picture() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let render = |out: &str, extra: &[&str]| {
        let out = dir.path().join(out);
        let o = penumbra(
            &[
                &["render", &cornell(), "-o", out.to_str().unwrap()][..],
                extra,
                &SMALL,
            ]
            .concat(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        (std::fs::read(&out).unwrap(), stderr(&o))
    };
    let c = cache.to_str().unwrap();
    // One preset for every run, so that `info` asks for the tree the renders built.
    let render =
        |out: &str, extra: &[&str]| render(out, &[extra, &["--bvh-preset", "fast"]].concat());
    let (first, said) = render("a.png", &["--cache", c]);
    assert!(!said.contains("from the cache"), "{said}");
    let files = std::fs::read_dir(&cache).unwrap().count();
    assert_eq!(files, 2, "a mesh and a tree");
    let (second, said) = render("b.png", &["--cache", c]);
    assert!(said.contains("(from the cache)"), "{said}");
    assert_eq!(first, second, "the same bytes from the cache");
    let (third, said) = render("c.png", &["--no-cache"]);
    assert!(!said.contains("from the cache"), "{said}");
    assert_eq!(first, third);
    let o = penumbra(&["info", &cornell(), "--cache", c, "--bvh-preset", "fast"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("read from the cache"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn bench_renders_a_bare_mesh_of_many_materials() {
    // The Cornell box's OBJ names eight MTL materials; a bare mesh is shaded with one.
    let obj = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.obj");
    let o = penumbra(&[
        "bench",
        obj.to_str().unwrap(),
        "--workload",
        "render",
        "--repeats",
        "1",
        "--width",
        "32",
        "--height",
        "32",
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_scene_renders_a_ply_mesh() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tet.ply"),
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
         property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n\
         0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
    )
    .unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(
        &scene,
        "[camera]\neye = [2, 2, 3]\ntarget = [0.3, 0.3, 0.3]\n[image]\nwidth = 24\nheight = 16\n\
         [[objects]]\nmesh = \"tet.ply\"\n[[lights]]\ntype = \"point\"\nposition = [3, 3, 3]\ncolor = [1, 1, 1]\n",
    )
    .unwrap();
    let out = dir.path().join("t.png");
    let o = penumbra(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--no-cache",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_luma8();
    // The tetrahedron covers the middle of the frame, lit; the corner is background.
    assert!(
        img.get_pixel(12, 8)[0] > img.get_pixel(0, 0)[0],
        "the mesh is seen"
    );
}
