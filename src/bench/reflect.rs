//! The reflect workload: the render workload's frame with the mesh on a mirror floor
//! ([`PeerSetup::on_floor`]), against the same frame on a matte floor, the two rendered in turn
//! round after round (and thread count after thread count), so that a slow spell weighs on both
//! sides of each ratio. Reported per thread count: the mirror frame's rays per second (camera,
//! mirror and shadow rays), the closest-hit rate of its mirror rays against its camera rays
//! (the render's own timers; median over the rounds), and its time against the matte frame's.

use super::{Report, Timing, round_order};
use crate::Failure;
use serde_json::json;
use std::time::Duration;
use tracer::{RenderOptions, RenderStats, Scene, Settings};
use workload::PeerSetup;

/// Runs the workload; the best mirror-frame times per thread count, for the scaling lines.
pub(super) fn reflect(
    scene: &Scene,
    setup: &PeerSetup,
    pools: &[(usize, rayon::ThreadPool)],
    args: &super::BenchArgs,
    report: &Report,
) -> Result<Vec<(&'static str, Vec<Duration>)>, Failure> {
    let floor = |mirror: bool| {
        setup
            .on_floor(scene, mirror, args.bvh_preset)
            .map_err(|e| Failure::input(e.to_string()))
    };
    let (mirror, matte) = (floor(true)?, floor(false)?);
    let settings = Settings::frame(args.width, args.height);
    let frame = |s: &Scene, threads: usize| -> RenderStats {
        let options = RenderOptions {
            settings: &settings,
            threads,
            shadows: true,
            layers: tracer::Layers::Image,
            progress: None,
        };
        tracer::render(s, &options).expect("valid settings").1
    };
    let mut rounds: Vec<Vec<(RenderStats, Duration)>> = vec![Vec::new(); pools.len()];
    for round in 0..=args.repeats {
        for i in round_order(round, pools.len()) {
            let n = pools[i].0;
            let (m, plain) = (frame(&mirror, n), frame(&matte, n));
            if round > 0 {
                rounds[i].push((m, plain.render_time));
            }
        }
    }
    let mut best = Vec::new();
    for ((n, _), rounds) in pools.iter().zip(&rounds) {
        let r = rounds[0].0.rays;
        let rays = (r.primary + r.secondary() + r.shadow) as usize;
        let t = Timing::of(rounds.iter().map(|x| x.0.render_time).collect());
        let matte = Timing::of(rounds.iter().map(|x| x.1).collect());
        let mut ratios: Vec<f64> = rounds
            .iter()
            .filter_map(|x| x.0.closest_hit_mrays().map(|(p, s)| s / p))
            .collect();
        ratios.sort_by(f64::total_cmp);
        let extra = json!({"mirror_rays": r.reflected, "mirror_hit_fraction":
            r.secondary_hits as f64 / r.secondary().max(1) as f64,
            "secondary_vs_primary": ratios.get(ratios.len() / 2),
            "frame_vs_matte": t.best.as_secs_f64() / matte.best.as_secs_f64()});
        report.rays("reflect", *n, rays, &t, extra);
        best.push(t.best);
    }
    Ok(vec![("reflect", best)])
}
