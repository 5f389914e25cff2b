//! `penumbra bench`: rays per second on the Embree peer's workloads (`workload::PeerSetup`), one
//! warm-up then the best and median of several timed runs, for each thread count. Thread counts
//! take turns round by round, and with 1 among them each other count's speed-up over it is
//! reported (`scaling`), both sides measured through the same slow and fast spells of the
//! machine. Only the traversal loop is timed, as in the peer; `render` times a whole shaded frame
//! with a shadow ray per hit. Output is a table, or with `--json` one JSON object per line like
//! the peer's.

mod reflect;

use crate::Failure;
use crate::commands::memory::{self, Job};
use clap::{Args, ValueEnum};
use geometry::{BuildPreset, Bvh, SceneGeometry, Vec3};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tracer::{MAX_IMAGE_SIDE, RenderOptions, Scene, Settings};
use workload::{PeerSetup, PrimaryResult};

/// `penumbra bench`.
#[derive(Args)]
pub struct BenchArgs {
    /// An OBJ mesh (`.obj`, `.obj.gz`) or a scene file (`.toml`; its geometry and materials are
    /// used, with the peer's camera and light).
    pub input: PathBuf,
    /// Which workload to run.
    #[arg(long, value_enum, default_value_t = Workload::All)]
    pub workload: Workload,
    /// Thread counts to measure, comma-separated, each 0 (every core) to 1024 (default: 1 and
    /// every core); they take turns run by run, and with 1 among them each other count's
    /// speed-up over it is reported.
    #[arg(long, value_delimiter = ',', value_parser = crate::cli::thread_count)]
    pub threads: Vec<usize>,
    /// Image width (rays per workload = width × height).
    #[arg(long, default_value_t = 1024)]
    pub width: u32,
    /// Image height.
    #[arg(long, default_value_t = 1024)]
    pub height: u32,
    /// BVH build preset: morton, fastest, very-fast, fast, medium (the default: the best tree short of pre-splits, for rays per second), slow, very-slow.
    #[arg(long, default_value = "medium", value_parser = |s: &str| s.parse::<BuildPreset>())]
    pub bvh_preset: BuildPreset,
    /// Timed runs after the warm-up.
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// One JSON object per line instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The workloads.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Workload {
    /// Closest-hit camera rays.
    Primary,
    /// Occlusion rays from each primary hit to the light.
    Shadow,
    /// Incoherent closest-hit rays, traced as streams of eight in flight (one at a time on a
    /// tree that fits in the caches), and also one by one.
    Random,
    /// A whole shaded frame with a shadow ray per hit.
    Render,
    /// Soft shadows: 16 occlusion rays per hit towards a sphere light (radius 2 % of the box's
    /// diagonal) at the peer's light, against the point light's shadow rays, and the whole frame
    /// with that light against the hard-shadow frame (not part of `all`).
    Soft,
    /// Mirror rays: the render frame with the mesh on a mirror floor (kr 0.7), against the same
    /// frame on a matte floor (not part of `all`).
    Reflect,
    /// The BVH build alone (every run measures it).
    Build,
    /// Every ray workload.
    All,
}

/// Best and median of timed runs.
struct Timing {
    best: Duration,
    median: Duration,
    /// For builds: obvhs's binary-BVH part of the best build.
    binary: Duration,
}

/// Runs `f` on every pool once to warm up, then `repeats` rounds in which every pool runs it once
/// (the warm-up alone when `repeats` is 0); the timings per pool, in the pools' order. Thread
/// counts take turns within each round, so that a slow spell of the machine weighs on them
/// alike and their ratio (the scaling lines) is measured in the same run.
fn measure_each(
    pools: &[(usize, rayon::ThreadPool)],
    repeats: usize,
    mut f: impl FnMut(&rayon::ThreadPool) -> Duration,
) -> Vec<Timing> {
    let mut runs = vec![Vec::new(); pools.len()];
    for round in 0..=repeats {
        for i in round_order(round, pools.len()) {
            let t = f(&pools[i].1);
            if round > 0 || repeats == 0 {
                runs[i].push(t);
            }
        }
    }
    runs.into_iter().map(Timing::of).collect()
}

/// The order in which `n` thread counts take their turn in a round: forwards, then backwards in
/// the next round, so that none always runs just after another.
fn round_order(round: usize, n: usize) -> impl Iterator<Item = usize> {
    let backwards = round % 2 == 1;
    (0..n).map(move |k| if backwards { n - 1 - k } else { k })
}

impl Timing {
    /// The best and median of some runs (at least one).
    fn of(mut runs: Vec<Duration>) -> Self {
        runs.sort();
        Timing {
            best: runs[0],
            median: runs[runs.len() / 2],
            binary: Duration::ZERO,
        }
    }
}

fn timed(f: impl FnOnce()) -> Duration {
    let start = Instant::now();
    f();
    start.elapsed()
}

/// Runs the benchmark.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    let side = 1..=MAX_IMAGE_SIDE;
    if !side.contains(&args.width) || !side.contains(&args.height) {
        return Err(Failure::input(format!(
            "--width and --height: expected 1 to {MAX_IMAGE_SIDE} pixels"
        )));
    }
    if args.repeats == 0 {
        return Err(Failure::input("--repeats: expected at least 1 timed run"));
    }
    let frame = Settings::frame(args.width, args.height);
    memory::check(&frame, Job::Bench, 1, memory::available())?;
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = if args.threads.is_empty() {
        if all > 1 { vec![1, all] } else { vec![1] }
    } else {
        // 0 is every core, reported as the number it stands for.
        args.threads
            .iter()
            .map(|&n| if n == 0 { all } else { n })
            .collect()
    };
    let (mut scene, (lo, hi), setup, load) = load(&args.input, args)?;
    let triangles = scene.bvh.stats().triangles;
    let report = Report {
        json: args.json,
        label: label(&args.input),
    };
    report.line(
        json!({"event": "mesh", "file": args.input.display().to_string(), "triangles": triangles,
        "load_s": load.as_secs_f64(), "bbox_min": lo.to_array(), "bbox_max": hi.to_array()}),
    );
    let builds = build_times(&mut scene, args)?;
    let b = *scene.bvh.stats();
    report.line(json!({"event": "build", "preset": args.bvh_preset.name(), "best_s": builds.best.as_secs_f64(),
        "median_s": builds.median.as_secs_f64(), "binary_bvh_s": builds.binary.as_secs_f64(), "nodes": b.nodes, "depth": b.depth, "sah_cost": b.sah_cost}));
    let np = args.width as usize * args.height as usize;
    let pools = threads
        .iter()
        .map(|&n| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build();
            pool.map(|p| (n, p)).map_err(|e| Failure {
                code: 1,
                message: e.to_string(),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let extra = |w: Workload| matches!(w, Workload::Soft | Workload::Reflect);
    let want = |w: Workload| args.workload == w || (args.workload == Workload::All && !extra(w));
    // Each workload's best time per thread count, for the scaling lines.
    let mut bests: Vec<(&str, Vec<Duration>)> = Vec::new();
    if want(Workload::Random) {
        let rays = setup.random_rays(workload::PEER_SEED);
        let mut hit = vec![0u32; rays.len()];
        let t = measure_each(&pools, args.repeats, |pool| {
            pool.install(|| timed(|| workload::trace_closest(&scene.bvh, &rays, &mut hit)))
        });
        let hits = hit.iter().filter(|&&h| h != u32::MAX).count();
        // The same rays one after another, as the peer's rtcIntersect1 takes them.
        let mut single = vec![0u32; rays.len()];
        let one = measure_each(&pools, args.repeats, |pool| {
            pool.install(|| {
                timed(|| workload::trace_closest_one_by_one(&scene.bvh, &rays, &mut single))
            })
        });
        for (((n, _), t), one) in pools.iter().zip(&t).zip(&one) {
            let one_by_one = rays.len() as f64 / one.best.as_secs_f64() / 1e6;
            let extra = json!({"hit_fraction": hits as f64 / rays.len() as f64,
                "one_by_one_mrays_best": one_by_one});
            report.rays("random", *n, rays.len(), t, extra);
        }
        bests.push(("random", t.iter().map(|t| t.best).collect()));
        // Random rays first, their arrays handed back before the frame's are made: the two
        // sets never sit in memory together.
        drop((rays, hit, single));
        geometry::release_free_memory(triangles);
    }
    let mut primary = vec![PrimaryResult::default(); np];
    // Primary rays also produce the shadow rays, so they run whenever shadows are wanted. Timed
    // only when reported: otherwise one run gives the shadow rays (the render workload times its
    // own rounds of these kernels).
    if want(Workload::Primary)
        || want(Workload::Shadow)
        || want(Workload::Render)
        || want(Workload::Soft)
    {
        let repeats = if want(Workload::Primary) {
            args.repeats
        } else {
            0
        };
        let t = measure_each(&pools, repeats, |pool| {
            pool.install(|| timed(|| setup.trace_primary(&scene.bvh, &mut primary)))
        });
        let hits = primary.iter().filter(|p| p.triangle != u32::MAX).count();
        if want(Workload::Primary) {
            for ((n, _), t) in pools.iter().zip(&t) {
                let extra = json!({"hits": hits, "hit_fraction": hits as f64 / np as f64});
                report.rays("primary", *n, np, t, extra);
            }
            bests.push(("primary", t.iter().map(|t| t.best).collect()));
        }
    }
    let shadow_rays = if want(Workload::Shadow) || want(Workload::Render) || want(Workload::Soft) {
        setup.shadow_rays(&primary)
    } else {
        Vec::new()
    };
    if want(Workload::Shadow) {
        let mut occluded = vec![false; shadow_rays.len()];
        let t = measure_each(&pools, args.repeats, |pool| {
            pool.install(|| {
                timed(|| workload::trace_shadow(&scene.bvh, &shadow_rays, &mut occluded))
            })
        });
        let occ = occluded.iter().filter(|&&o| o).count();
        for ((n, _), t) in pools.iter().zip(&t) {
            let extra = json!({"occluded": occ,
                "occluded_fraction": occ as f64 / shadow_rays.len().max(1) as f64});
            report.rays("shadow", *n, shadow_rays.len(), t, extra);
        }
        bests.push(("shadow", t.iter().map(|t| t.best).collect()));
    }
    if want(Workload::Render) {
        let settings = Settings::frame(args.width, args.height);
        // The frame and the trace-only kernels it is compared with run in turn, round after
        // round (and thread count after thread count), so that a slow spell of the machine
        // weighs on both sides of the ratio.
        let mut occluded = vec![false; shadow_rays.len()];
        let mut rays = vec![0; pools.len()];
        let mut rounds = vec![Vec::new(); pools.len()];
        for round in 0..=args.repeats {
            for i in round_order(round, pools.len()) {
                let (n, pool) = &pools[i];
                let p = pool.install(|| timed(|| setup.trace_primary(&scene.bvh, &mut primary)));
                let s = pool.install(|| {
                    timed(|| workload::trace_shadow(&scene.bvh, &shadow_rays, &mut occluded))
                });
                let options = RenderOptions {
                    settings: &settings,
                    threads: *n,
                    shadows: true,
                    layers: tracer::Layers::Image,
                    progress: None,
                };
                let (_, stats) = tracer::render(&scene, &options).expect("valid settings");
                // Every ray the frame traced, as `render`'s summary counts them (mirror and
                // refracted rays too, where the mesh's materials send some).
                rays[i] = stats.rays.primary + stats.rays.secondary() + stats.rays.shadow;
                if round > 0 {
                    rounds[i].push((stats.render_time, p + s));
                }
            }
        }
        let trace_rays = (np + shadow_rays.len()) as f64;
        let mut frames = Vec::new();
        for (((n, _), rounds), &rays) in pools.iter().zip(&rounds).zip(&rays) {
            let best_trace = rounds.iter().map(|r| r.1).min().unwrap_or_default();
            let t = Timing::of(rounds.iter().map(|r| r.0).collect());
            let trace_only = trace_rays / best_trace.as_secs_f64();
            let render = rays as f64 / t.best.as_secs_f64();
            let extra = json!({"vs_trace_only": render / trace_only,
                "trace_only_mrays": trace_only / 1e6});
            report.rays("render", *n, rays as usize, &t, extra);
            frames.push(t.best);
        }
        bests.push(("render", frames));
    }
    if want(Workload::Soft) {
        bests.extend(soft(
            &mut scene,
            &setup,
            &pools,
            &primary,
            &shadow_rays,
            args,
            &report,
        ));
    }
    if want(Workload::Reflect) {
        bests.extend(reflect::reflect(&scene, &setup, &pools, args, &report)?);
    }
    // Two or more thread counts, one of them 1: how many times faster each other one ran.
    if let Some(one) = threads.iter().position(|&n| n == 1) {
        for (kind, best) in &bests {
            for (&n, b) in threads.iter().zip(best).filter(|(n, _)| **n != 1) {
                let x = best[one].as_secs_f64() / b.as_secs_f64();
                report.line(json!({"event": "scaling", "kind": kind, "threads": n,
                    "vs_one_thread": x}));
            }
        }
    }
    report.line(
        json!({"event": "memory", "bvh_bytes": b.bvh_bytes, "mesh_bytes": b.mesh_bytes,
        "walked_bytes": scene.bvh.walked_bytes(),
        "bytes_per_triangle": (b.bvh_bytes + b.mesh_bytes) as f64 / b.triangles.max(1) as f64,
        "peak_rss_kb": peak_rss_kb()}),
    );
    Ok(())
}

/// The soft workload: the point light's shadow rays and the sphere light's, then the hard and
/// the soft frame, each pair timed in turn round after round (and thread count after thread
/// count), so that a slow spell weighs on both sides of each ratio. The best times per thread
/// count, for the scaling lines.
fn soft<'a>(
    scene: &mut Scene,
    setup: &PeerSetup,
    pools: &[(usize, rayon::ThreadPool)],
    primary: &[PrimaryResult],
    hard_rays: &[geometry::Ray],
    args: &BenchArgs,
    report: &Report,
) -> Vec<(&'a str, Vec<Duration>)> {
    let soft_rays = setup.soft_shadow_rays(primary);
    let (mut hard_occ, mut soft_occ) = (vec![false; hard_rays.len()], vec![false; soft_rays.len()]);
    let settings = Settings::frame(args.width, args.height);
    let hard_light = scene.lights[0].light.clone();
    let soft_light = hard_light
        .clone()
        .with_area(setup.soft_light())
        .expect("a valid sphere");
    let n = pools.len();
    let (mut traces, mut frames) = (vec![Vec::new(); n], vec![Vec::new(); n]);
    let mut frame_rays = vec![(0, 0); n];
    for round in 0..=args.repeats {
        for i in round_order(round, n) {
            let (threads, pool) = &pools[i];
            let t = |rays: &[geometry::Ray], occ: &mut [bool]| {
                pool.install(|| timed(|| workload::trace_shadow(&scene.bvh, rays, occ)))
            };
            let (h, s) = (t(hard_rays, &mut hard_occ), t(&soft_rays, &mut soft_occ));
            let options = RenderOptions {
                settings: &settings,
                threads: *threads,
                shadows: true,
                layers: tracer::Layers::Image,
                progress: None,
            };
            let mut frame = |light: &lighting::Light| {
                scene.lights[0].light = light.clone();
                let (_, stats) = tracer::render(scene, &options).expect("valid settings");
                (stats.render_time, stats.rays.primary + stats.rays.shadow)
            };
            let ((hard_t, hard_n), (soft_t, soft_n)) = (frame(&hard_light), frame(&soft_light));
            frame_rays[i] = (hard_n, soft_n);
            if round > 0 {
                traces[i].push((h, s));
                frames[i].push((hard_t, soft_t));
            }
        }
    }
    scene.lights[0].light = hard_light;
    let blocked = soft_occ.iter().filter(|&&o| o).count();
    let mut best = Vec::new();
    for (i, (threads, _)) in pools.iter().enumerate() {
        let rate = |rays: usize, t: Duration| rays as f64 / t.as_secs_f64();
        let hard = Timing::of(traces[i].iter().map(|r| r.0).collect());
        let soft = Timing::of(traces[i].iter().map(|r| r.1).collect());
        let hard_frame = Timing::of(frames[i].iter().map(|r| r.0).collect());
        let soft_frame = Timing::of(frames[i].iter().map(|r| r.1).collect());
        let extra = json!({"samples": workload::SOFT_SAMPLES, "occluded_fraction":
            blocked as f64 / soft_rays.len().max(1) as f64,
            "vs_shadow": rate(soft_rays.len(), soft.best) / rate(hard_rays.len(), hard.best),
            "frame_s": soft_frame.best.as_secs_f64(), "hard_frame_s": hard_frame.best.as_secs_f64(),
            "frame_vs_hard": soft_frame.best.as_secs_f64() / hard_frame.best.as_secs_f64(),
            "frame_rays": frame_rays[i].1, "hard_frame_rays": frame_rays[i].0});
        report.rays("soft", *threads, soft_rays.len(), &soft, extra);
        best.push(soft.best);
    }
    vec![("soft", best)]
}

/// Builds the BVH again `--repeats` times, at least 3, to time it (the first came with loading).
fn build_times(scene: &mut Scene, args: &BenchArgs) -> Result<Timing, Failure> {
    // One tree at a time: the scene's is taken apart for its triangles, each timed build's
    // taken apart for the next, and the last kept as the scene's.
    let placeholder = Bvh::build(SceneGeometry::new(), args.bvh_preset).expect("an empty tree");
    let mut geometry = std::mem::replace(&mut scene.bvh, placeholder).into_geometry();
    let repeats = args.repeats.max(3);
    let mut runs: Vec<(Duration, Duration)> = Vec::with_capacity(repeats);
    for k in 0..repeats {
        let b = Bvh::build(geometry, args.bvh_preset).map_err(|e| Failure::input(e.to_string()))?;
        runs.push((b.stats().build_time, b.stats().binary_build_time));
        if k + 1 == repeats {
            scene.bvh = b;
            break;
        }
        geometry = b.into_geometry();
    }
    Ok(Timing {
        // The binary-BVH part of the quickest build.
        binary: runs.iter().min().map_or(Duration::ZERO, |r| r.1),
        ..Timing::of(runs.iter().map(|r| r.0).collect())
    })
}

/// Loads a mesh or scene, with its bounds and the peer's set-up for them. The bounds are those
/// of the triangles' corners (the peer takes every `v` line: the same box unless the file has
/// vertices no face uses, as none of the shared meshes has); either way the scene gets the peer's
/// camera and light from those bounds, so that the `render` workload shades exactly the rays
/// the trace workloads time.
fn load(
    path: &Path,
    args: &BenchArgs,
) -> Result<(Scene, (Vec3, Vec3), PeerSetup, Duration), Failure> {
    let start = Instant::now();
    crate::commands::mesh_scene::readable_format(path)?;
    let no_geometry = || {
        Failure::input(format!(
            "{}: no triangle with an area (its vertices lie on a single point or a line): \
             expected vertices spread in space",
            path.display()
        ))
    };
    let no_view = || {
        Failure::input(format!(
            "{}: the bounding box is a single point (or overflows): expected vertices spread \
             in space, for the peer's camera to look at",
            path.display()
        ))
    };
    let is_scene = path.extension().is_some_and(|e| e == "toml");
    let (scene, bounds, setup) = if is_scene {
        let mut scene = Scene::load(path)?;
        let bounds = scene.bvh.geometry().bounds().ok_or_else(no_geometry)?;
        let setup = peer_setup(bounds, args);
        (scene.camera, scene.lights) = {
            let (camera, light) = setup.camera_and_light().ok_or_else(no_view)?;
            (camera, vec![light])
        };
        (scene, bounds, setup)
    } else {
        let obj =
            geometry::load_mesh_cached(path, None).map_err(|e| Failure::input(e.to_string()))?;
        let mut g = SceneGeometry::new();
        // A bare mesh is shaded with the one grey material, whatever its MTL says.
        g.add("mesh", &obj.mesh.with_material(0), 0);
        let bounds = g.bounds().ok_or_else(no_geometry)?;
        let bvh = Bvh::build(g, args.bvh_preset).map_err(|e| Failure::input(e.to_string()))?;
        let setup = peer_setup(bounds, args);
        (setup.scene(path, bvh).ok_or_else(no_view)?, bounds, setup)
    };
    Ok((scene, bounds, setup, start.elapsed()))
}

/// The peer's camera, light and rays for the bounds `(lo, hi)` at the requested size.
fn peer_setup((lo, hi): (Vec3, Vec3), args: &BenchArgs) -> PeerSetup {
    PeerSetup::from_bounds(lo, hi, args.width, args.height)
}

fn label(path: &Path) -> String {
    path.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// Peak resident memory of this process (VmHWM), in KiB.
fn peak_rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// Prints events as JSON lines or as a table.
struct Report {
    json: bool,
    label: String,
}

impl Report {
    fn line(&self, mut v: serde_json::Value) {
        v["label"] = json!(self.label);
        if self.json {
            println!("{v}");
        } else {
            let event = v["event"].as_str().unwrap_or("").to_string();
            let fields: Vec<String> = v
                .as_object()
                .into_iter()
                .flatten()
                .filter(|(k, _)| *k != "event" && *k != "label")
                .map(|(k, x)| format!("{k}={x}"))
                .collect();
            println!("{event:<8} {}", fields.join(" "));
        }
    }

    fn rays(&self, kind: &str, threads: usize, rays: usize, t: &Timing, extra: serde_json::Value) {
        let mrays = |d: Duration| rays as f64 / d.as_secs_f64() / 1e6;
        if self.json {
            let mut v = json!({"event": "rays", "kind": kind, "threads": threads, "rays": rays,
                "best_s": t.best.as_secs_f64(), "median_s": t.median.as_secs_f64(),
                "mrays_best": mrays(t.best), "mrays_median": mrays(t.median)});
            for (k, x) in extra.as_object().into_iter().flatten() {
                v[k] = x.clone();
            }
            self.line(v);
        } else {
            let extra: Vec<String> = extra
                .as_object()
                .into_iter()
                .flatten()
                .map(|(k, x)| format!("{k}={x}"))
                .collect();
            println!(
                "{kind:<8} {threads} thr  {rays:>9} rays  best {:>8.4} s  median {:>8.4} s  {:>7.2} Mrays/s  {}",
                t.best.as_secs_f64(),
                t.median.as_secs_f64(),
                mrays(t.best),
                extra.join(" ")
            );
        }
    }
}
