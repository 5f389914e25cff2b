//! Renders split across machines, as a render farm splits a still: four regions rendered by
//! four separate processes at once (`xargs -P 4`, as a scheduler would start them) and then
//! assembled equal one render of the whole image, byte for byte for PNG, and for EXR but for
//! the header's render time; gaps, overlaps and parts of other renders are refused.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_penumbra");

fn scene() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/soft-shadows.toml")
        .display()
        .to_string()
}

const SIZE: [&str; 6] = ["--width", "120", "--height", "72", "--spp", "2"];

fn render(out: &Path, extra: &[&str]) {
    let o = Command::new(BIN)
        .args(
            [
                &["render", &scene(), "-q", "-o", out.to_str().unwrap()][..],
                &SIZE,
                extra,
            ]
            .concat(),
        )
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn assemble(out: &Path, parts: &[&Path]) -> std::process::Output {
    let mut args = vec![
        "assemble".to_string(),
        "-o".into(),
        out.display().to_string(),
    ];
    args.extend(parts.iter().map(|p| p.display().to_string()));
    Command::new(BIN).args(&args).output().unwrap()
}

/// The file's bytes with its `penumbra.renderTime` value set to zero.
fn without_render_time(mut bytes: Vec<u8>) -> Vec<u8> {
    let name = b"penumbra.renderTime\0float\0\x04\0\0\0";
    let at = bytes.windows(name.len()).position(|w| w == name).unwrap() + name.len();
    bytes[at..at + 4].fill(0);
    bytes
}

#[test]
fn four_processes_four_regions_assemble_into_the_whole_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    render(&d.join("full.exr"), &[]);
    render(&d.join("full.png"), &[]);
    // Uneven regions (not multiples of the 4×4 tile), one process each, four at a time.
    let regions = ["0,0,53,29", "53,0,120,29", "0,29,53,72", "53,29,120,72"];
    let line = |r: &str| {
        let out = d.join(format!("part-{}.exr", r.replace(',', "_")));
        let mut args = vec![BIN.to_string(), "render".into(), scene(), "-q".into()];
        args.extend(SIZE.iter().map(|s| s.to_string()));
        args.extend([
            "--region".into(),
            r.to_string(),
            "-o".into(),
            out.display().to_string(),
        ]);
        args.join(" ")
    };
    let jobs: String = regions.iter().map(|r| format!("{}\n", line(r))).collect();
    let mut xargs = Command::new("xargs")
        .args(["-P", "4", "-I", "{}", "sh", "-c", "{}"])
        .stdin(std::process::Stdio::piped())
        .spawn()
        .expect("xargs");
    use std::io::Write;
    xargs
        .stdin
        .take()
        .unwrap()
        .write_all(jobs.as_bytes())
        .unwrap();
    assert!(xargs.wait().unwrap().success());
    let parts: Vec<_> = regions
        .iter()
        .map(|r| d.join(format!("part-{}.exr", r.replace(',', "_"))))
        .collect();
    let refs: Vec<&Path> = parts.iter().map(|p| p.as_path()).collect();
    for (name, full) in [("whole.png", "full.png"), ("whole.exr", "full.exr")] {
        let o = assemble(&d.join(name), &refs);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (a, b) = (
            std::fs::read(d.join(name)).unwrap(),
            std::fs::read(d.join(full)).unwrap(),
        );
        if name.ends_with(".png") {
            assert!(a == b, "the assembled PNG differs from the whole render's");
        } else {
            assert!(
                without_render_time(a) == without_render_time(b),
                "the assembled EXR differs from the whole render's"
            );
        }
    }
    // A gap, an overlap, a part of another seed: refused, and nothing written.
    let other = d.join("seed.exr");
    render(&other, &["--seed", "7", "--region", regions[0]]);
    for (case, set) in [
        ("uncovered", vec![refs[0], refs[1], refs[2]]),
        (
            "overlaps",
            vec![refs[0], refs[0], refs[1], refs[2], refs[3]],
        ),
        (
            "another scene",
            vec![other.as_path(), refs[1], refs[2], refs[3]],
        ),
    ] {
        let out = d.join("bad.exr");
        let o = assemble(&out, &set);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{case}: {err}");
        assert!(err.contains(case), "{case}: {err}");
        assert!(!out.exists(), "{case}");
    }
}
