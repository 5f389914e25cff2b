//! `penumbra render` and `penumbra compare`: load, render with a progress bar, write atomically,
//! summarise.

use super::memory::{self, Job};
use crate::Failure;
use crate::cli::{CompareArgs, RenderArgs, RenderSettings};
use crate::progress;
use std::path::{Path, PathBuf};
use tracer::{Film, Layers, RenderOptions, RenderStats, Scene, Settings};

/// The output formats, chosen by extension.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Png,
    Exr,
}

/// `render`: the scene to PNG or EXR.
pub fn render(args: &RenderArgs) -> Result<(), Failure> {
    let out = output_path(&args.common.scene, args.output.as_deref(), ".png");
    let format = match extension(&out).as_deref() {
        Some("png") => Format::Png,
        Some("exr") => Format::Exr,
        _ => {
            return Err(Failure::input(format!(
                "{}: expected an output file ending in .png or .exr",
                out.display()
            )));
        }
    };
    check_output_dir(&out)?;
    if format == Format::Png && (args.half || args.exr_compression != tracer::ExrCompression::Zip) {
        return Err(Failure::input(
            "--half and --exr-compression apply to an .exr output".to_string(),
        ));
    }
    // A PNG shows the picture only; an EXR keeps every layer.
    let layers = match format {
        Format::Png => Layers::Image,
        Format::Exr => Layers::All,
    };
    let job = match format {
        Format::Png => Job::Png,
        Format::Exr => Job::Exr,
    };
    let (scene, settings, film, stats) =
        load_and_render(&args.common, args.region, !args.no_shadows, layers, job)?;
    match format {
        Format::Png => {
            let picture = on_threads(args.common.threads, || {
                tracer::Picture::from_linear(
                    settings.width,
                    settings.height,
                    film.shadowed_image(),
                    settings.exposure,
                    settings.tone,
                )
            })?;
            tracer::write_png(&picture, &out)?;
        }
        Format::Exr => {
            let scene_name = args.common.scene.display().to_string();
            let mut metadata = tracer::ExrMetadata::new(scene_name, &scene.camera, &settings);
            metadata.render_seconds = stats.render_time.as_secs_f64();
            let options = tracer::ExrOptions {
                compression: args.exr_compression,
                half: args.half,
                metadata,
            };
            tracer::write_exr(&film, &light_names(&scene), &out, &options)?
        }
    }
    if !args.common.quiet {
        summary(&scene, settings.max_depth, &stats, &out);
    }
    Ok(())
}

/// `compare`: shadowed | unshadowed | difference, plus per-light shadow statistics.
pub fn compare(args: &CompareArgs) -> Result<(), Failure> {
    let out = output_path(&args.common.scene, args.output.as_deref(), "-compare.png");
    if extension(&out).as_deref() != Some("png") {
        return Err(Failure::input(format!(
            "{}: expected an output file ending in .png",
            out.display()
        )));
    }
    check_output_dir(&out)?;
    let (scene, settings, film, stats) =
        load_and_render(&args.common, None, true, Layers::All, Job::Compare)?;
    let picture = on_threads(args.common.threads, || {
        tracer::compare_picture(&film, settings.exposure, settings.tone)
    })?;
    tracer::write_png(&picture, &out)?;
    println!(
        "{:<20} {:>12} {:>12} {:>12} {:>12}",
        "light", "in shadow", "umbra", "penumbra", "light taken"
    );
    for r in tracer::shadow_reports(&film, &light_names(&scene)) {
        println!(
            "{:<20} {:>11.2}% {:>11.2}% {:>11.2}% {:>11.2}%",
            r.name,
            r.shadowed_share * 100.0,
            r.umbra_share * 100.0,
            r.penumbra_share * 100.0,
            r.light_taken * 100.0
        );
    }
    if !args.common.quiet {
        summary(&scene, settings.max_depth, &stats, &out);
    }
    Ok(())
}

/// Runs `f` on `threads` worker threads (0: one per core), as many as the render had: the
/// picture's encoding is parallel too.
fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> Result<R, Failure> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Failure {
            code: 1,
            message: e.to_string(),
        })?;
    Ok(pool.install(f))
}

fn light_names(scene: &Scene) -> Vec<String> {
    scene.lights.iter().map(|l| l.light.name.clone()).collect()
}

/// The lower-cased extension of a path, which chooses the output format.
pub(crate) fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// `-o` or the scene's file stem (without `.gz` first) with `suffix`, in the current folder.
fn output_path(scene: &Path, output: Option<&Path>, suffix: &str) -> PathBuf {
    output.map(Path::to_path_buf).unwrap_or_else(|| {
        let unzipped = match scene.extension() {
            Some(e) if e.eq_ignore_ascii_case("gz") => scene.with_extension(""),
            _ => scene.to_path_buf(),
        };
        let stem = unzipped
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("penumbra");
        PathBuf::from(format!("{stem}{suffix}"))
    })
}

/// Fails before rendering when the output folder does not exist.
pub(crate) fn check_output_dir(out: &Path) -> Result<(), Failure> {
    match out.parent() {
        Some(d) if !d.as_os_str().is_empty() && !d.is_dir() => Err(Failure::input(format!(
            "{}: the folder {} does not exist",
            out.display(),
            d.display()
        ))),
        _ => Ok(()),
    }
}

/// The scene's settings with the command line's overrides.
fn settings(scene: &Scene, a: &RenderSettings) -> Result<Settings, Failure> {
    let mut s = scene.settings.clone();
    s.width = a.width.unwrap_or(s.width);
    s.height = a.height.unwrap_or(s.height);
    s.spp = a.spp.unwrap_or(s.spp);
    s.seed = a.seed.unwrap_or(s.seed);
    s.max_depth = a.max_depth.unwrap_or(s.max_depth);
    s.textures = a.textures.unwrap_or(s.textures);
    s.exposure = a.exposure.unwrap_or(s.exposure);
    s.validate("--")?;
    Ok(s)
}

fn load_and_render(
    a: &RenderSettings,
    region: Option<tracer::Region>,
    shadows: bool,
    layers: Layers,
    job: Job,
) -> Result<(Scene, Settings, Film, RenderStats), Failure> {
    let choose = |file: &Settings, lights: &[tracer::SceneLight], triangles: usize| {
        // The whole frame's rays, even for a region: every part of a farm render then builds
        // the tree the whole render builds.
        let mut s = file.clone();
        s.width = a.width.unwrap_or(s.width);
        s.height = a.height.unwrap_or(s.height);
        s.spp = a.spp.unwrap_or(s.spp);
        super::preset_for(a.bvh_preset, &s, lights, shadows, triangles)
    };
    // Loading and building run on `--threads` workers too, as the render does, reusing the
    // memory they free rather than handing it back between them.
    geometry::keep_freed_memory();
    let scene = on_threads(a.threads, || {
        super::mesh_scene::load(&a.scene, a.cache.cache().as_ref(), choose)
    })??;
    // Warnings are printed even with --quiet, which silences progress and summaries only.
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let mut settings = settings(&scene, a)?;
    settings.region = region;
    settings.validate("--")?;
    memory::check(&settings, job, scene.lights.len(), memory::available())?;
    let (_, _, window_w, window_h) = settings.window();
    let bar = progress::bar(window_w as u64 * window_h as u64, settings.spp, a.quiet);
    let rays = progress::Rays::new();
    let tick = |pixels: u64, n: u64| rays.tile(&bar, pixels, n);
    let options = RenderOptions {
        settings: &settings,
        threads: a.threads,
        shadows,
        layers,
        progress: Some(&tick),
    };
    let (film, stats) = tracer::render(&scene, &options)?;
    bar.finish_and_clear();
    Ok((scene, settings, film, stats))
}

/// "s" unless there is exactly one.
fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn summary(scene: &Scene, max_depth: u32, stats: &RenderStats, out: &Path) {
    let b = scene.bvh.stats();
    let r = &stats.rays;
    eprintln!("wrote {}", out.display());
    eprintln!(
        "{} triangles, {} light{}; load {:.3} s, BVH {:.3} s{}, render {:.3} s on {} thread{}",
        b.triangles,
        scene.lights.len(),
        plural(scene.lights.len()),
        scene.load_time.as_secs_f64(),
        b.build_time.as_secs_f64(),
        if b.cached { " (from the cache)" } else { "" },
        stats.render_time.as_secs_f64(),
        stats.threads,
        plural(stats.threads)
    );
    let t = &scene.textures;
    if t.count > 0 {
        eprintln!(
            "{} texture{}, {:.1} MiB with their mip-maps, loaded in {:.3} s (part of the load)",
            t.count,
            plural(t.count),
            t.bytes as f64 / (1024.0 * 1024.0),
            t.time.as_secs_f64()
        );
    }
    eprintln!(
        "{} primary rays ({:.1}% hit), {} shadow rays ({:.1}% blocked): {:.2} Mrays/s",
        r.primary,
        100.0 * r.primary_hits as f64 / r.primary.max(1) as f64,
        r.shadow,
        100.0 * r.shadow_blocked as f64 / r.shadow.max(1) as f64,
        stats.mrays_per_second()
    );
    if r.secondary() + r.stopped_depth + r.stopped_bailout + r.stopped_budget > 0 {
        eprintln!(
            "{} mirror and {} refracted rays ({:.1}% hit); not traced: {} past max_depth = {}, \
             {} below the bailout, {} over the budget",
            r.reflected,
            r.refracted,
            100.0 * r.secondary_hits as f64 / r.secondary().max(1) as f64,
            r.stopped_depth,
            max_depth,
            r.stopped_bailout,
            r.stopped_budget
        );
    }
    if let Some((primary, secondary)) = stats.closest_hit_mrays() {
        eprintln!(
            "closest hits per thread: primary {primary:.2} Mrays/s, secondary {secondary:.2} \
             Mrays/s ({:.2}×)",
            secondary / primary
        );
    }
}
