//! Issue 24's speed goal, measured in one process: the same frame of a textured scene rendered
//! with its maps and with textures off, in alternation, round after round, so that a slow spell
//! of the machine weighs on both. Each round gives the ratio of the two frames' Mrays/s (the
//! summary's figure: camera, secondary and shadow rays over the render time); the median and
//! range of the rounds' ratios are printed, with each frame's best.
//!
//! `cargo bench --bench texture_speed -- [SCENE] [--side N] [--spp N] [--threads N] [--rounds N]`
//! (default: `scenes/sibenik.toml`, 1024², 1 sample, one thread, 15 rounds).

use std::path::PathBuf;
use tracer::{Layers, RenderOptions, Scene, TextureMode, render};

/// The command line's values.
struct Args {
    scene: PathBuf,
    side: u32,
    spp: u32,
    threads: usize,
    rounds: usize,
}

/// Reads the arguments after `--` (cargo's own, such as `--bench`, are skipped).
fn args() -> Result<Args, String> {
    let mut a = Args {
        scene: PathBuf::from("scenes/sibenik.toml"),
        side: 1024,
        spp: 1,
        threads: 1,
        rounds: 15,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .and_then(|v| v.parse::<u32>().ok())
                .filter(|&v| v > 0)
                .ok_or(format!("{name} takes a whole number above 0"))
        };
        match arg.as_str() {
            "--side" => a.side = value("--side")?,
            "--spp" => a.spp = value("--spp")?,
            "--threads" => a.threads = value("--threads")? as usize,
            "--rounds" => a.rounds = value("--rounds")? as usize,
            "--bench" => {}
            s if s.starts_with("--") => return Err(format!("unknown option {s}")),
            s => a.scene = PathBuf::from(s),
        }
    }
    Ok(a)
}

/// One frame of `scene` with `textures`: its Mrays/s.
fn frame(scene: &Scene, a: &Args, textures: TextureMode) -> Result<f64, String> {
    let mut settings = scene.settings.clone();
    (settings.width, settings.height, settings.spp) = (a.side, a.side, a.spp);
    settings.textures = textures;
    // The render's own limits on sides and samples (`--side` sets both width and height).
    settings
        .validate("--")
        .map_err(|e| format!("{e} (from --side or --spp)"))?;
    let options = RenderOptions {
        settings: &settings,
        threads: a.threads,
        shadows: true,
        layers: Layers::Image,
        progress: None,
    };
    let (_, stats) = render(scene, &options).map_err(|e| e.to_string())?;
    Ok(stats.mrays_per_second())
}

/// The median of `v` (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn main() {
    if let Err(e) = run() {
        eprintln!("texture_speed: {e}");
        std::process::exit(2);
    }
}

/// Loads the scene, warms up, then alternates the two frames.
fn run() -> Result<(), String> {
    let a = args()?;
    // The error names the file.
    let scene = Scene::load(&a.scene).map_err(|e| e.to_string())?;
    frame(&scene, &a, TextureMode::Mipmap)?;
    frame(&scene, &a, TextureMode::Off)?;
    let (mut ratios, mut best) = (Vec::new(), [0.0f64; 2]);
    for _ in 0..a.rounds {
        let off = frame(&scene, &a, TextureMode::Off)?;
        let on = frame(&scene, &a, TextureMode::Mipmap)?;
        ratios.push(on / off);
        best = [best[0].max(off), best[1].max(on)];
    }
    let (low, high) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
    println!(
        "{}, {}², {} spp, {} thread(s), {} rounds: textured / untextured Mrays/s, median {:.3} \
         ({:.3}–{:.3}); best untextured {:.2}, best textured {:.2} ({:.3})",
        a.scene.display(),
        a.side,
        a.spp,
        a.threads,
        a.rounds,
        median(&mut ratios),
        low,
        high,
        best[0],
        best[1],
        best[1] / best[0]
    );
    Ok(())
}
