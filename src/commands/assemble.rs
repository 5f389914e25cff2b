//! `penumbra assemble`: EXR parts rendered with `--region` (on one machine or many) put
//! together into the whole image. The parts must be of the same scene, seed, sample count and
//! camera (their headers say), hold the same channels, and tile the image exactly once: a gap or
//! an overlap is an error naming a pixel. Pixels depend only on the scene, their coordinates,
//! their samples and the seed, so the whole is the same bits as one render of it; written as an
//! EXR (as the parts were: compression and precision) or as a PNG (tone-mapped with the
//! exposure and tone curve the parts' headers carry).

use crate::Failure;
use crate::cli::AssembleArgs;
use crate::commands::render::{check_output_dir, extension};
use glam::Vec3;
use tracer::{ExrChannels, ExrOptions, ExrPart};

/// Assembles the parts into `args.output`.
pub fn assemble(args: &AssembleArgs) -> Result<(), Failure> {
    let out = &args.output;
    let png = match extension(out).as_deref() {
        Some("png") => true,
        Some("exr") => false,
        _ => {
            return Err(Failure::input(format!(
                "{}: expected an output file ending in .png or .exr",
                out.display()
            )));
        }
    };
    check_output_dir(out)?;
    let parts: Vec<ExrPart> = args
        .parts
        .iter()
        .map(|p| tracer::read_exr(p).map_err(Failure::input))
        .collect::<Result<_, _>>()?;
    let whole = whole_image(&parts, args)?;
    let first = &parts[0].options;
    let mut metadata = first.metadata.clone();
    metadata.render_seconds = parts
        .iter()
        .map(|p| p.options.metadata.render_seconds)
        .sum();
    let [w, h] = whole.size;
    if png {
        let channel = |name: &str| {
            whole
                .channels
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| v)
                .ok_or_else(|| Failure::input(format!("the parts hold no `{name}` channel")))
        };
        let (r, g, b) = (channel("R")?, channel("G")?, channel("B")?);
        let rgb: Vec<Vec3> = (0..r.len()).map(|i| Vec3::new(r[i], g[i], b[i])).collect();
        let picture = tracer::Picture::from_linear(w, h, &rgb, metadata.exposure, metadata.tone);
        tracer::write_png(&picture, out)?;
    } else {
        let options = ExrOptions {
            metadata,
            ..first.clone()
        };
        tracer::write_exr_channels(whole, out, &options)?;
    }
    println!(
        "assembled {} parts into {} ({w}×{h})",
        parts.len(),
        out.display()
    );
    Ok(())
}

/// The whole image from the parts, once their agreement and tiling are checked.
fn whole_image(parts: &[ExrPart], args: &AssembleArgs) -> Result<ExrChannels, Failure> {
    let first = &parts[0];
    let [w, h] = first.channels.display;
    let names: Vec<&String> = first.channels.channels.iter().map(|(n, _)| n).collect();
    let mut covered = vec![0u8; w as usize * h as usize];
    let mut whole: Vec<(String, Vec<f32>)> = names
        .iter()
        .map(|n| (n.to_string(), vec![0.0; covered.len()]))
        .collect();
    let same_render = |a: &tracer::ExrMetadata, b: &tracer::ExrMetadata| {
        let mut b = b.clone();
        b.render_seconds = a.render_seconds;
        *a == b
    };
    for (part, path) in parts.iter().zip(&args.parts) {
        let bad = |m: String| Failure::input(format!("{}: {m}", path.display()));
        let c = &part.channels;
        if c.display != [w, h] {
            return Err(bad(format!(
                "an image of {}×{}, where the first part's is {w}×{h}",
                c.display[0], c.display[1]
            )));
        }
        if !same_render(&first.options.metadata, &part.options.metadata) {
            return Err(bad(
                "a render of another scene, seed, sample count or camera than the first part's"
                    .into(),
            ));
        }
        let these: Vec<&String> = c.channels.iter().map(|(n, _)| n).collect();
        if these != names {
            return Err(bad("other channels than the first part's".into()));
        }
        let [x0, y0] = c.origin;
        let [pw, ph] = c.size;
        if x0 + pw > w || y0 + ph > h {
            return Err(bad("a region outside the image".into()));
        }
        for y in 0..ph as usize {
            for x in 0..pw as usize {
                let at = (y0 as usize + y) * w as usize + x0 as usize + x;
                covered[at] += 1;
                if covered[at] > 1 {
                    return Err(bad(format!(
                        "overlaps another part at pixel ({}, {})",
                        x0 as usize + x,
                        y0 as usize + y
                    )));
                }
                let from = y * pw as usize + x;
                for ((_, dst), (_, src)) in whole.iter_mut().zip(&c.channels) {
                    dst[at] = src[from];
                }
            }
        }
    }
    if let Some(i) = covered.iter().position(|&c| c == 0) {
        let missing = covered.iter().filter(|&&c| c == 0).count();
        return Err(Failure::input(format!(
            "the parts leave {missing} pixels of the {w}×{h} image uncovered, the first at ({}, {})",
            i % w as usize,
            i / w as usize
        )));
    }
    Ok(ExrChannels {
        size: [w, h],
        origin: [0, 0],
        display: [w, h],
        channels: whole,
    })
}
