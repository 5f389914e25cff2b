//! Fuzzing on the stable toolchain: proptest mutates a seed corpus (the project's scenes, and
//! small OBJ files) with the edits that break parsers (random bytes, tokens such as `nan`,
//! `-1`, `1e39`, brackets and quotes, deleted and repeated spans, truncation) and checks that
//! the scene parser and the OBJ loader never panic, that every error names its file, and that a
//! scene that loads also renders. A fixed number of generated inputs runs with the tests (set
//! by `PROPTEST_CASES`, 192 by default per target; from a fixed seed, the same inputs every
//! run); failures proptest finds are kept in the `.proptest-regressions` file beside this one
//! and replayed first. It found tobj overflowing on a relative face index reaching before the
//! first vertex, which the loader now refuses at its line.

use geometry::{BuildPreset, load_obj_str};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use tracer::{RenderOptions, Scene};

/// Pieces an edit may insert.
const TOKENS: &[&str] = &[
    "=",
    "[",
    "]",
    "\"",
    "\n",
    ",",
    "nan",
    "inf",
    "-1",
    "0",
    "1e39",
    "-0",
    "1e-45",
    "999999999",
    "[[lights]]",
    "[[objects]]",
    "[materials.m]",
    "type = \"spot\"",
    "shape = \"rect\"",
    "shape = \"sphere\"",
    "radius = 0",
    "samples = 0",
    "emitter = true",
    "material = \"m\"",
    "f 1 2",
    "f 1 2 3",
    "v 1 2",
    "vn 0 0 0",
    "vt",
    "usemtl",
    "\\",
    "/",
    "//",
    "#",
    "\u{0}",
    "é",
    "size = [1, 2, 3, 4]",
    "kr = [1, 1, 1]",
    "kt = [1, 0, 0]",
    "ior = 0",
    "fresnel = true",
    "max_depth = 64",
    "bailout = 0",
    "Tf 1 1 1",
    "illum 7",
    "kd_map = \"missing.png\"",
    "uv_scale = [0, 1]",
    "bump_scale = -1e39",
    "textures = \"bilinear\"",
    "map_Kd -s 1e39 x.png",
    "bump -bm nan x.png",
    "map_d -clamp on",
    "vt 1e39 nan",
    "grid = [3, 5]",
    "grid = [0, 1e39]",
    "illumination = \"mean\"",
    "falloff = \"smoothstep\"",
    "inner_cutoff = 89.99",
];

/// One edit of a text: insert a token or a byte, delete or repeat a span, or cut the end.
#[derive(Clone, Debug)]
enum Edit {
    Token(usize, usize),
    Byte(usize, u8),
    Delete(usize, usize),
    Repeat(usize, usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, t)| Edit::Token(at, t)),
        (any::<usize>(), any::<u8>()).prop_map(|(at, b)| Edit::Byte(at, b)),
        (any::<usize>(), 1usize..40).prop_map(|(at, n)| Edit::Delete(at, n)),
        (any::<usize>(), 1usize..40).prop_map(|(at, n)| Edit::Repeat(at, n)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

/// The text with the edits applied, at positions taken modulo its length (on char bounds).
fn apply(text: &str, edits: &[Edit]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for e in edits {
        let n = bytes.len().max(1);
        match *e {
            Edit::Token(at, t) => {
                let at = at % n;
                bytes.splice(at.min(bytes.len())..at.min(bytes.len()), TOKENS[t].bytes());
            }
            Edit::Byte(at, b) => {
                let at = (at % n).min(bytes.len());
                bytes.insert(at, b);
            }
            Edit::Delete(at, k) => {
                let at = (at % n).min(bytes.len());
                bytes.drain(at..(at + k).min(bytes.len()));
            }
            Edit::Repeat(at, k) => {
                let at = (at % n).min(bytes.len());
                let span: Vec<u8> = bytes[at..(at + k).min(bytes.len())].to_vec();
                bytes.splice(at..at, span);
            }
            Edit::Truncate(at) => bytes.truncate(at % n),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// The seed corpus of scenes.
fn scene_corpus() -> Vec<String> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
}

const OBJ_CORPUS: &[&str] = &[
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n",
    "# a quad with normals and uvs\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nvt 1 0\n\
     vt 1 1\nvt 0 1\no quad\ng a\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    "mtllib none.mtl\nv -1 -1 -1\nv 1 -1 -1\nv 0 1 -1\nv 0 0 1\nusemtl x\nf 1 2 3\nf -4 -3 -1\n\
     f 2 3 4\n",
];

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(192)
}

proptest! {
    #![proptest_config(ProptestConfig {
        // The same inputs on every run, so that CI's count of them means something.
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
        ..ProptestConfig::with_cases(cases())
    })]

    #[test]
    fn mutated_scenes_load_or_fail_naming_the_file_and_render_when_they_load(
        pick in any::<usize>(),
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let corpus = scene_corpus();
        let text = apply(&corpus[pick % corpus.len()], &edits);
        // In the scenes' folder, so that the Cornell box's mesh is found.
        let path = scenes_dir().join("fuzz.toml");
        match Scene::from_text(&text, &path, BuildPreset::Fastest) {
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains("fuzz.toml") || msg.contains(".obj"), "{msg}");
            }
            Ok(mut scene) => {
                // A small frame, a sample or two: every path of the loop, quickly.
                (scene.settings.width, scene.settings.height) = (9, 7);
                scene.settings.spp = scene.settings.spp.min(2);
                for l in &mut scene.lights {
                    if let Some(a) = &mut l.light.area {
                        a.samples = a.samples.min(8);
                    }
                }
                let options = RenderOptions {
                    settings: &scene.settings,
                    threads: 1,
                    shadows: true,
                    layers: tracer::Layers::All,
                    progress: None,
                };
                let (film, _) = tracer::render(&scene, &options).expect("a loaded scene renders");
                prop_assert!(film.image.iter().all(|c| !c.is_nan()));
            }
        }
    }

    #[test]
    fn mutated_obj_files_load_or_fail_naming_the_file(
        pick in 0..OBJ_CORPUS.len(),
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let text = apply(OBJ_CORPUS[pick], &edits);
        if let Err(e) = load_obj_str(&text, Path::new("fuzz.obj"), Path::new("/nonexistent")) {
            let msg = e.to_string();
            prop_assert!(msg.contains("fuzz.obj"), "{msg}");
        }
    }
}
