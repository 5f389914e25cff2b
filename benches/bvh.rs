//! Criterion benchmarks of the kernels `penumbra bench` measures: BVH build time, closest-hit
//! (primary; random, as streams and one by one) and occlusion (shadow) rays per second, and whole
//! shaded frames (the `render` workload), on the Stanford bunny and the full dragon, with 1
//! thread and all threads. The rays and the frame's camera and light are the Embree peer's
//! (`workload::PeerSetup`).
//! Run with `cargo bench`; compare a change with its parent with `--save-baseline`/`--baseline`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use geometry::{BuildPreset, Bvh, SceneGeometry, load_obj};
use std::path::Path;
use std::time::Duration;
use tracer::{Layers, RenderOptions};
use workload::{PeerSetup, PrimaryResult};

const MESHES: [(&str, &str); 2] = [
    ("bunny", "../shared/data/bunny/stanford-bunny.obj.gz"),
    ("dragon", "../shared/data/dragon/dragon_vrip.obj.gz"),
];
/// Rays per measurement: a 512 × 512 image.
const SIDE: u32 = 512;

fn geometry(path: &str) -> SceneGeometry {
    let obj = load_obj(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("shared mesh");
    let mut g = SceneGeometry::new();
    g.add("mesh", &obj.mesh, 0);
    g
}

fn pools() -> Vec<(String, rayon::ThreadPool)> {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut counts = vec![1];
    if all > 1 {
        counts.push(all);
    }
    counts
        .into_iter()
        .map(|n| {
            (
                format!("{n}thr"),
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .unwrap(),
            )
        })
        .collect()
}

fn build(c: &mut Criterion) {
    let mut group = c.benchmark_group("build");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    for (name, path) in MESHES {
        let g = geometry(path);
        group.throughput(Throughput::Elements(g.triangles.len() as u64));
        for preset in [BuildPreset::Fastest, BuildPreset::Medium] {
            group.bench_function(BenchmarkId::new(preset.name(), name), |b| {
                b.iter_batched(
                    || g.clone(),
                    |g| Bvh::build(g, preset).unwrap(),
                    criterion::BatchSize::LargeInput,
                )
            });
        }
    }
    group.finish();
}

fn rays(c: &mut Criterion) {
    let pools = pools();
    for (name, path) in MESHES {
        let bvh = Bvh::new(geometry(path)).unwrap();
        let (lo, hi) = bvh.geometry().bounds().unwrap();
        let setup = PeerSetup::from_bounds(lo, hi, SIDE, SIDE);
        let mut primary = vec![PrimaryResult::default(); (SIDE * SIDE) as usize];
        setup.trace_primary(&bvh, &mut primary);
        let shadow = setup.shadow_rays(&primary);
        let random = setup.random_rays(workload::PEER_SEED);
        let mut group = c.benchmark_group(format!("rays/{name}"));
        group.sample_size(10);
        for (threads, pool) in &pools {
            group.throughput(Throughput::Elements(primary.len() as u64));
            group.bench_function(BenchmarkId::new("primary", threads), |b| {
                b.iter(|| pool.install(|| setup.trace_primary(&bvh, &mut primary)))
            });
            let mut occluded = vec![false; shadow.len()];
            group.throughput(Throughput::Elements(shadow.len() as u64));
            group.bench_function(BenchmarkId::new("shadow", threads), |b| {
                b.iter(|| pool.install(|| workload::trace_shadow(&bvh, &shadow, &mut occluded)))
            });
            let mut hit = vec![0u32; random.len()];
            group.throughput(Throughput::Elements(random.len() as u64));
            group.bench_function(BenchmarkId::new("random", threads), |b| {
                b.iter(|| pool.install(|| workload::trace_closest(&bvh, &random, &mut hit)))
            });
            group.bench_function(BenchmarkId::new("random-one-by-one", threads), |b| {
                b.iter(|| {
                    pool.install(|| workload::trace_closest_one_by_one(&bvh, &random, &mut hit))
                })
            });
        }
        group.finish();
    }
}

/// Whole frames as the `render` workload shades them: the peer's camera and light, one sample,
/// a shadow ray per lit hit, the picture alone.
fn frames(c: &mut Criterion) {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    for (name, path) in MESHES {
        let bvh = Bvh::new(geometry(path)).unwrap();
        let (lo, hi) = bvh.geometry().bounds().unwrap();
        let scene = PeerSetup::from_bounds(lo, hi, SIDE, SIDE)
            .scene(Path::new(path), bvh)
            .unwrap();
        let mut group = c.benchmark_group(format!("render/{name}"));
        group.sample_size(10);
        group.throughput(Throughput::Elements(u64::from(SIDE * SIDE)));
        for threads in if all > 1 { vec![1, all] } else { vec![1] } {
            let options = RenderOptions {
                settings: &scene.settings,
                threads,
                shadows: true,
                layers: Layers::Image,
                progress: None,
            };
            group.bench_function(BenchmarkId::new("frame", format!("{threads}thr")), |b| {
                b.iter(|| tracer::render(&scene, &options).unwrap())
            });
        }
        group.finish();
    }
}

criterion_group!(benches, build, rays, frames);
criterion_main!(benches);
