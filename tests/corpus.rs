//! A corpus of malformed inputs, each run as a user would: scene keys with values of the wrong
//! type, length, range or finiteness; bad meshes; bad command lines. Every one must exit 2 with
//! a message naming the file and the line (and the key), write nothing, and leave an existing
//! output file byte for byte as it was.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn penumbra(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_penumbra"))
        .args(args)
        .output()
        .expect("run penumbra")
}

/// A scene with every table, `replace` swapped in for `key = value` lines it names.
fn scene(edit: &str) -> String {
    let base = "ambient = [0.1, 0.1, 0.1]\n\
[camera]\neye = [0, 1, 5]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov = 40\n\
[image]\nwidth = 8\nheight = 6\nspp = 1\nbackground = [0, 0, 0]\nexposure = 0\ntone = \"clamp\"\nseed = 0\n\
[materials.m]\nkd = [0.5, 0.5, 0.5]\nks = [0.2, 0.2, 0.2]\nns = 20\nspecular = \"phong\"\n\
[[objects]]\nshape = \"sphere\"\nradius = 1\nsubdivisions = 2\ntranslate = [0, 0, 0]\nscale = 1\nmaterial = \"m\"\n\
[[lights]]\ntype = \"spot\"\nposition = [0, 3, 0]\naxis = [0, -1, 0]\ncutoff = 30\nexponent = 2\ncolor = [1, 1, 1]\nattenuation = [1, 0, 0]\n";
    let (table, line) = edit.split_once('|').expect("table|line");
    let key = line.split('=').next().unwrap().trim();
    let mut out = String::new();
    let mut current = "";
    let mut done = false;
    for l in base.lines() {
        if l.starts_with('[') {
            if current == table && !done {
                out.push_str(line);
                out.push('\n');
                done = true;
            }
            current = l;
        }
        let same_key = l.split('=').next().map(str::trim) == Some(key);
        if current == table && same_key && !done {
            out.push_str(line);
            out.push('\n');
            done = true;
            continue;
        }
        out.push_str(l);
        out.push('\n');
    }
    if !done {
        if current != table && !table.is_empty() {
            out.push_str(table);
            out.push('\n');
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Scene edits, as "table|key = value", and the key the message must name.
const SCENES: &[(&str, &str)] = &[
    ("|ambient = [-1, 0, 0]", "ambient"),
    ("|ambient = [1, 2, 3, 4]", "ambient"),
    ("|ambient = [nan, 0, 0]", "ambient"),
    ("|ambient = \"dim\"", "ambient"),
    ("|fog = 1", "fog"),
    ("[camera]|eye = [nan, 0, 0]", "eye"),
    (
        "[camera]|eye = [0, 0, 0]",
        "camera.target: expected a target apart from the eye",
    ),
    ("[camera]|eye = [0, 1]", "eye"),
    (
        "[camera]|up = [0, -1, -5]",
        "camera.up: expected a direction not parallel",
    ),
    (
        "[camera]|up = [0, 0, 0]",
        "camera.up: expected a direction, found the zero",
    ),
    ("[camera]|fov = 0", "fov"),
    ("[camera]|fov = 180", "fov"),
    ("[camera]|fov = -5", "fov"),
    ("[camera]|fov = \"wide\"", "fov"),
    ("[camera]|fov = nan", "fov"),
    ("[camera]|lens = 35", "lens"),
    ("[image]|max_depth = 65", "max_depth"),
    ("[image]|max_depth = 2.5", "max_depth"),
    ("[image]|bailout = -0.1", "bailout"),
    ("[image]|bailout = nan", "bailout"),
    ("[[objects]]|materials = { x = \"m\" }", "materials"),
    ("[image]|width = 0", "width"),
    ("[image]|width = -1", "width"),
    ("[image]|width = 16385", "width"),
    ("[image]|width = 1.5", "width"),
    ("[image]|height = 0", "height"),
    ("[image]|height = 100000", "height"),
    ("[image]|spp = 0", "spp"),
    ("[image]|spp = 65537", "spp"),
    ("[image]|background = [-1, 0, 0]", "background"),
    ("[image]|background = [1, 1]", "background"),
    ("[image]|background = [inf, 0, 0]", "background"),
    ("[image]|exposure = nan", "exposure"),
    ("[image]|exposure = inf", "exposure"),
    (
        "[image]|exposure = 1e30",
        "image.exposure: expected a number of stops in [-64, 64]",
    ),
    ("[image]|tone = \"filmic\"", "tone"),
    ("[image]|seed = -1", "seed"),
    ("[image]|seed = \"x\"", "seed"),
    ("[materials.m]|kd = [-0.1, 0, 0]", "kd"),
    ("[materials.m]|kd = [0.5, 0.5]", "kd"),
    ("[materials.m]|kd = [0.5, 0.5, 0.5, 0.5]", "kd"),
    ("[materials.m]|ks = [nan, 0, 0]", "ks"),
    ("[materials.m]|ka = [inf, 0, 0]", "ka"),
    ("[materials.m]|ke = [-1, 0, 0]", "ke"),
    ("[materials.m]|ns = -1", "ns"),
    ("[materials.m]|ns = nan", "ns"),
    ("[materials.m]|specular = \"glossy\"", "specular"),
    ("[materials.m]|uv_scale = [1, 2, 3]", "uv_scale"),
    ("[materials.m]|uv_scale = 0", "uv_scale"),
    ("[materials.m]|wrap = \"mirror\"", "wrap"),
    ("[materials.m]|bump_scale = nan", "bump_scale"),
    ("[materials.m]|kd_map = 3", "kd_map"),
    (
        "[materials.m]|alpha_map = \" \"",
        "materials.m.alpha_map: expected an image file's path, found an empty string",
    ),
    ("[materials.m]|kd_map = \"junk.png\"", "materials.m.kd_map"),
    (
        "[materials.m]|bump_map = \"junk.png\"",
        "materials.m.bump_map",
    ),
    ("[image]|textures = \"fancy\"", "textures"),
    ("[materials.m]|ior = 0", "ior"),
    ("[materials.m]|ior = -1.5", "ior"),
    ("[materials.m]|kt = [2, 0, 0, 0]", "kt"),
    ("[materials.m]|kt = [0.5, 0.5, 1.5]", "kt"),
    ("[materials.m]|kr = [1.2, 0, 0]", "kr"),
    ("[materials.m]|kr = [nan, 0, 0]", "kr"),
    ("[materials.m]|ior = nan", "ior"),
    ("[materials.m]|fresnel = 1", "fresnel"),
    ("[materials.m]|emitter = true", "emitter"),
    ("[materials.m]|emitter = \"yes\"", "emitter"),
    ("[materials.m]|shine = 3", "shine"),
    ("[[objects]]|shape = \"cube\"", "shape"),
    ("[[objects]]|radius = -1", "radius"),
    ("[[objects]]|radius = 0", "radius"),
    ("[[objects]]|radius = nan", "radius"),
    ("[[objects]]|subdivisions = 9", "subdivisions"),
    ("[[objects]]|subdivisions = -1", "subdivisions"),
    ("[[objects]]|scale = 0", "scale"),
    ("[[objects]]|scale = -2", "scale"),
    ("[[objects]]|scale = [1, 0, 1]", "scale"),
    ("[[objects]]|scale = [1, 1]", "scale"),
    ("[[objects]]|translate = [nan, 0, 0]", "translate"),
    ("[[objects]]|translate = [0, 0]", "translate"),
    ("[[objects]]|rotate = [0, 0, 0, 0]", "rotate"),
    ("[[objects]]|rotate = [inf, 0, 0]", "rotate"),
    ("[[objects]]|material = \"missing\"", "material"),
    ("[[objects]]|shading = \"rough\"", "shading"),
    ("[[objects]]|mesh = \"nowhere.obj\"", "mesh"),
    ("[[objects]]|height = 2", "height"),
    ("[[objects]]|samples = 4", "samples"),
    ("[[objects]]|colour = 1", "colour"),
    ("[[lights]]|type = \"area\"", "type"),
    ("[[lights]]|type = 3", "type"),
    ("[[lights]]|position = [0, 3]", "position"),
    ("[[lights]]|position = [nan, 3, 0]", "position"),
    ("[[lights]]|color = [-1, 1, 1]", "color"),
    ("[[lights]]|color = [1, 1, 1, 1]", "color"),
    ("[[lights]]|attenuation = [0, 0, 0]", "attenuation"),
    ("[[lights]]|attenuation = [-1, 0, 0]", "attenuation"),
    ("[[lights]]|attenuation = [1, 0, 0, 5]", "attenuation"),
    ("[[lights]]|attenuation = [1, nan, 0]", "attenuation"),
    ("[[lights]]|axis = [0, 0, 0]", "axis"),
    ("[[lights]]|axis = [0, -1]", "axis"),
    ("[[lights]]|cutoff = 0", "cutoff"),
    ("[[lights]]|cutoff = 91", "cutoff"),
    ("[[lights]]|cutoff = nan", "cutoff"),
    ("[[lights]]|exponent = -1", "exponent"),
    ("[[lights]]|exponent = inf", "exponent"),
    ("[[lights]]|falloff = \"soft\"", "falloff"),
    ("[[lights]]|inner_cutoff = 10", "inner_cutoff"),
    ("[[lights]]|direction = [0, -1, 0]", "direction"),
    ("[[lights]]|shape = \"torus\"", "shape"),
    ("[[lights]]|radius = 1", "radius"),
    ("[[lights]]|samples = 4", "samples"),
    ("[[lights]]|illumination = \"shape\"", "illumination"),
    ("[[lights]]|shadows = \"no\"", "shadows"),
    ("[[lights]]|power = 100", "power"),
];

/// Scene edits on a shaped light (or the spot's falloff), appended to the spot.
const SHAPES: &[(&str, &str)] = &[
    ("falloff = \"smoothstep\"", "inner_cutoff"),
    (
        "falloff = \"smoothstep\"\ninner_cutoff = 30",
        "inner_cutoff",
    ),
    (
        "falloff = \"smoothstep\"\ninner_cutoff = -1",
        "inner_cutoff",
    ),
    ("falloff = \"smooth\"\ninner_cutoff = 10", "exponent"),
    (
        "shape = \"rect\"\nsize = [1, 1]\ngrid = [2, 2]\nillumination = \"average\"",
        "illumination",
    ),
    ("shape = \"sphere\"\nradius = 0", "radius"),
    ("shape = \"sphere\"\nradius = -0.5", "radius"),
    ("shape = \"sphere\"", "radius"),
    ("shape = \"sphere\"\nradius = 1\nsamples = 0", "samples"),
    ("shape = \"sphere\"\nradius = 1\nsamples = 5000", "samples"),
    (
        "shape = \"sphere\"\nradius = 1\nillumination = \"all\"",
        "illumination",
    ),
    (
        "shape = \"sphere\"\nradius = 1\nnormal = [0, 1, 0]",
        "normal",
    ),
    ("shape = \"disk\"\nradius = 1\nnormal = [0, 0, 0]", "normal"),
    ("shape = \"disk\"\nradius = nan", "radius"),
    ("shape = \"rect\"", "size"),
    ("shape = \"rect\"\nsize = [0, 1]", "size"),
    ("shape = \"rect\"\nsize = [1, 1, 1]", "size"),
    ("shape = \"rect\"\nsize = [1, 1]\nup = [0, -1, 0]", "up"),
    ("shape = \"rect\"\nedges = [[0, 0, 0], [0, 0, 1]]", "size"),
    ("shape = \"rect\"\nedges = [[1, 0, 0]]", "edges"),
    (
        "shape = \"rect\"\nedges = [[1, 0, 0], [0, 0, 1]]\nsize = [1, 1]",
        "size",
    ),
    ("shape = \"rect\"\nsize = [1, 1]\nradius = 1", "radius"),
    ("shape = \"rect\"\nsize = [1, 1]\ngrid = [0, 3]", "grid"),
    ("shape = \"rect\"\nsize = [1, 1]\ngrid = [100, 100]", "grid"),
    (
        "shape = \"rect\"\nsize = [1, 1]\ngrid = [2, 2]\nsamples = 4",
        "samples",
    ),
    ("shape = \"rect\"\nsize = [1, 1]\ngrid = [2]", "grid"),
    ("shape = \"sphere\"\nradius = 1\ngrid = [2, 2]", "grid"),
];

/// Broken OBJ files, the scene loading each, and the line the message must name.
const MESHES: &[(&str, &str)] = &[
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ":4"),
    ("v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n", ":2"),
    ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", ":2"),
    ("v 0 0 0\nv 1 0 0\nv 0 1e39 0\nf 1 2 3\n", ":3"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", ":4"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", ":4"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", ":4"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", ":4"),
    (
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//2 2//1 3//1\n",
        ":5",
    ),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2/1 3/1\n", ":5"),
    ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ":1"),
    ("# no faces\nv 0 0 0\n", ":2"),
    ("", ":1"),
];

/// Bad MTL map statements (each on line 3 of its MTL file, whose image is corrupt or whose
/// options are malformed), and what the message must name besides the file and line.
const MAPS: &[(&str, &str)] = &[
    ("map_Kd junk.png", "map_Kd"),
    ("map_Ka junk.png", "map_Ka"),
    ("bump -bm x junk.png", "-bm"),
    ("map_d -clamp maybe junk.png", "-clamp"),
    ("map_Ks -zz 1 junk.png", "-zz"),
    ("map_Ns -s", "-s"),
];

/// Bad command lines: the arguments after the scene, and what the message must name.
const COMMANDS: &[(&[&str], &str)] = &[
    (&["--width", "0"], "--width"),
    (&["--width", "20000"], "--width"),
    (&["--height", "0"], "--height"),
    (&["--spp", "0"], "--spp"),
    (&["--spp", "100000"], "--spp"),
    (&["--max-depth", "65"], "--max-depth"),
    (&["--max-depth", "x"], "--max-depth"),
    (&["--textures", "fancy"], "--textures"),
    (&["--threads", "2000"], "--threads"),
    (&["--threads", "-1"], "-1"),
    (&["--exposure", "nan"], "--exposure"),
    (&["--seed", "x"], "--seed"),
    (&["--exr-compression", "lzw"], "--exr-compression"),
    (&["--frobnicate"], "--frobnicate"),
];

struct Case {
    name: String,
    scene: PathBuf,
    extra: Vec<String>,
    want: Vec<String>,
}

fn check(case: &Case, dir: &Path) -> Result<(), String> {
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check_one(case, dir)));
    caught.map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .unwrap_or_else(|| format!("{}: failed", case.name))
    })
}

fn check_one(case: &Case, dir: &Path) {
    let existing = dir.join("existing.png");
    std::fs::write(&existing, b"keep me").unwrap();
    for out in [dir.join(format!("{}.png", case.name)), existing.clone()] {
        let mut args = vec![
            "render".to_string(),
            case.scene.display().to_string(),
            "-q".into(),
            "-o".into(),
            out.display().to_string(),
        ];
        args.extend(case.extra.iter().cloned());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = penumbra(&args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}: exit {:?}: {err}",
            case.name,
            o.status
        );
        for w in &case.want {
            assert!(
                err.contains(w.as_str()),
                "{}: expected `{w}` in: {err}",
                case.name
            );
        }
        assert!(!err.contains("panicked"), "{}: {err}", case.name);
    }
    assert!(
        !dir.join(format!("{}.png", case.name)).exists(),
        "{} wrote a file",
        case.name
    );
    assert_eq!(
        std::fs::read(&existing).unwrap(),
        b"keep me",
        "{} clobbered",
        case.name
    );
}

#[test]
fn every_malformed_input_exits_2_naming_where_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut cases = Vec::new();
    for (i, (edit, key)) in SCENES.iter().enumerate() {
        let name = format!("scene{i}");
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, scene(edit)).unwrap();
        let want = vec![format!("{name}.toml:"), key.to_string()];
        cases.push(Case {
            name,
            scene: path,
            extra: vec![],
            want,
        });
    }
    for (i, (lines, key)) in SHAPES.iter().enumerate() {
        let name = format!("shape{i}");
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &path,
            format!("{}{lines}\n", scene("[[lights]]|exponent = 2")),
        )
        .unwrap();
        let want = vec![format!("{name}.toml:"), format!("lights[0].{key}")];
        cases.push(Case {
            name,
            scene: path,
            extra: vec![],
            want,
        });
    }
    for (i, (obj, line)) in MESHES.iter().enumerate() {
        let name = format!("mesh{i}");
        std::fs::write(dir.path().join(format!("{name}.obj")), obj).unwrap();
        let path = dir.path().join(format!("{name}.toml"));
        let text = scene(&format!("[[objects]]|mesh = \"{name}.obj\""))
            .replace("shape = \"sphere\"\nradius = 1\nsubdivisions = 2\n", "");
        std::fs::write(&path, text).unwrap();
        let want = vec![format!("{name}.obj{line}"), "objects[0].mesh".into()];
        cases.push(Case {
            name,
            scene: path,
            extra: vec![],
            want,
        });
    }
    std::fs::write(
        dir.path().join("junk.png"),
        b"\x89PNG\r\n\x1a\nnot an image",
    )
    .unwrap();
    for (i, (statement, what)) in MAPS.iter().enumerate() {
        let name = format!("map{i}");
        let obj = format!(
            "mtllib {name}.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3\n"
        );
        std::fs::write(dir.path().join(format!("{name}.obj")), obj).unwrap();
        let mtl = format!("newmtl a\nKd 1 1 1\n{statement}\n");
        std::fs::write(dir.path().join(format!("{name}.mtl")), mtl).unwrap();
        let path = dir.path().join(format!("{name}.toml"));
        let text = scene(&format!("[[objects]]|mesh = \"{name}.obj\""))
            .replace("shape = \"sphere\"\nradius = 1\nsubdivisions = 2\n", "")
            .replace("material = \"m\"\n", "");
        std::fs::write(&path, text).unwrap();
        let want = vec![format!("{name}.mtl:3"), what.to_string()];
        cases.push(Case {
            name,
            scene: path,
            extra: vec![],
            want,
        });
    }
    let good = dir.path().join("good.toml");
    std::fs::write(&good, scene("[image]|spp = 1")).unwrap();
    for (i, (args, flag)) in COMMANDS.iter().enumerate() {
        cases.push(Case {
            name: format!("command{i}"),
            scene: good.clone(),
            extra: args.iter().map(|s| s.to_string()).collect(),
            want: vec![flag.to_string()],
        });
    }
    cases.push(Case {
        name: "missing".into(),
        scene: dir.path().join("missing.toml"),
        extra: vec![],
        want: vec!["missing.toml".into()],
    });
    assert!(cases.len() >= 100, "{} cases", cases.len());
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|c| check(c, dir.path()).err())
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    // And the good scene renders.
    let out = dir.path().join("good.png");
    let o = penumbra(&[
        "render",
        good.to_str().unwrap(),
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.success() && out.exists(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
