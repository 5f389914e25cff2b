//! OpenEXR files end to end: every layer, the same bytes for any thread count (but for the
//! render time), the compression, precision and header a compositing tool reads.

mod common;

use common::{SMALL, cornell, penumbra, stderr};
use std::path::Path;

fn exr_channels(path: &Path) -> Vec<(String, Vec<f32>)> {
    use exr::prelude::*;
    let image = read_all_flat_layers_from_file(path).unwrap();
    image.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect()
}

/// An EXR file's bytes with its `penumbra.renderTime` value (the one thing a render's timing
/// changes) set to zero.
fn without_render_time(mut bytes: Vec<u8>) -> Vec<u8> {
    let name = b"penumbra.renderTime\0float\0\x04\0\0\0";
    let at = bytes
        .windows(name.len())
        .position(|w| w == name)
        .expect("a render time attribute")
        + name.len();
    bytes[at..at + 4].fill(0);
    bytes
}

#[test]
fn exr_files_are_the_same_bytes_whatever_the_threads() {
    // Twenty tiles of 64², compressed in parallel: their order in the file must not vary. The
    // header's render time is the only field a render's timing changes.
    let dir = tempfile::tempdir().unwrap();
    let size = ["--width", "320", "--height", "256", "--spp", "1"];
    let scene = cornell();
    let files: Vec<Vec<u8>> = ["1", "2", "2"]
        .iter()
        .enumerate()
        .map(|(i, threads)| {
            let out = dir.path().join(format!("{i}.exr"));
            let args = [
                &["render", &scene, "-q", "--threads", threads][..],
                &["-o", out.to_str().unwrap()],
                &size,
            ]
            .concat();
            let o = penumbra(&args);
            assert!(o.status.success(), "{}", stderr(&o));
            without_render_time(std::fs::read(&out).unwrap())
        })
        .collect();
    assert!(files[0] == files[1] && files[1] == files[2]);
}

#[test]
fn exr_files_carry_their_compression_precision_and_render_attributes() {
    use exr::meta::MetaData;
    use exr::meta::attribute::{AttributeValue, SampleType, Text};
    let dir = tempfile::tempdir().unwrap();
    let scene = cornell();
    let write = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let args = [
            &["render", &scene, "-q", "-o", out.to_str().unwrap()][..],
            &SMALL,
            extra,
        ]
        .concat();
        let o = penumbra(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let zip = write("zip.exr", &[]);
    let half = write("half.exr", &["--half", "--exr-compression", "piz"]);
    let plain = write("none.exr", &["--exr-compression", "none"]);
    let meta = |p: &Path| MetaData::read_from_file(p, true).unwrap().headers.remove(0);
    let h = meta(&zip);
    assert_eq!(h.compression, exr::compression::Compression::ZIP16);
    assert_eq!(meta(&half).compression, exr::compression::Compression::PIZ);
    assert_eq!(
        meta(&plain).compression,
        exr::compression::Compression::Uncompressed
    );
    assert!(
        h.channels
            .list
            .iter()
            .all(|c| c.sample_type == SampleType::F32)
    );
    assert!(
        meta(&half)
            .channels
            .list
            .iter()
            .all(|c| c.sample_type == SampleType::F16)
    );
    let a = &h.own_attributes;
    assert!(
        a.software_name
            .as_ref()
            .is_some_and(|s| s.to_string().starts_with("penumbra"))
    );
    // The camera looks from its eye: the eye maps to the camera space's origin.
    let m = a.world_to_camera.expect("worldToCamera");
    let eye = [278.0f32, 273.0, -800.0];
    for col in 0..3 {
        let v: f32 = (0..3).map(|row| eye[row] * m[row * 4 + col]).sum::<f32>() + m[12 + col];
        assert!(v.abs() < 1e-3, "{v}");
    }
    assert!(a.world_to_normalized_device.is_some());
    let get = |k: &str| a.other.get(&Text::from(k)).cloned();
    // Written as the image's attribute; read back into either map.
    let spp = get("penumbra.spp").or_else(|| {
        let key = Text::from("penumbra.spp");
        h.shared_attributes.other.get(&key).cloned()
    });
    assert_eq!(spp, Some(AttributeValue::I32(2)));
    assert!(matches!(get("penumbra.renderTime"), Some(AttributeValue::F32(t)) if t > 0.0));
    let comments = a
        .comments
        .as_ref()
        .map(|c| c.to_string())
        .unwrap_or_default();
    assert!(
        comments.contains("cornell-box.toml") && comments.contains("seed 0"),
        "{comments}"
    );
    // The OpenEXR tools read every file (CI installs them; elsewhere, where they are).
    let tool = std::process::Command::new("exrheader").arg(&zip).output();
    match tool {
        Ok(o) => {
            for f in [&zip, &half, &plain] {
                let o = std::process::Command::new("exrheader")
                    .arg(f)
                    .output()
                    .unwrap();
                let text = String::from_utf8_lossy(&o.stdout);
                assert!(
                    o.status.success() && text.contains("worldToCamera"),
                    "{text}"
                );
            }
            let text = String::from_utf8_lossy(&o.stdout).into_owned();
            assert!(
                text.contains("compression (type compression): zip"),
                "{text}"
            );
        }
        Err(_) => assert!(
            std::env::var_os("CI").is_none(),
            "CI installs exrheader (openexr)"
        ),
    }
    // PNG output takes neither option.
    let png = dir.path().join("p.png");
    let o = penumbra(
        &[
            &[
                "render",
                &scene,
                "-q",
                "-o",
                png.to_str().unwrap(),
                "--half",
            ][..],
            &SMALL,
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn exr_has_every_layer_and_no_shadows_equals_the_unshadowed_layer() {
    let dir = tempfile::tempdir().unwrap();
    let (with, without) = (dir.path().join("with.exr"), dir.path().join("without.exr"));
    let scene = cornell();
    for (out, extra) in [(&with, None), (&without, Some("--no-shadows"))] {
        let mut args = vec!["render", &scene, "-q", "-o", out.to_str().unwrap()];
        args.extend(SMALL);
        args.extend(extra);
        let o = penumbra(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = exr_channels(&with);
    let names: Vec<&str> = a.iter().map(|(n, _)| n.as_str()).collect();
    for n in [
        "R",
        "G",
        "B",
        "unshadowed.R",
        "ambient.G",
        "emission.B",
        "diffuse.R",
        "specular.G",
        "shadow.ceiling",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let b = exr_channels(&without);
    let get =
        |ch: &[(String, Vec<f32>)], n: &str| ch.iter().find(|(m, _)| m == n).unwrap().1.clone();
    for c in ["R", "G", "B"] {
        assert_eq!(get(&b, c), get(&a, &format!("unshadowed.{c}")));
    }
    let shadow = get(&a, "shadow.ceiling");
    assert!(shadow.contains(&0.0) && shadow.contains(&1.0));
}
