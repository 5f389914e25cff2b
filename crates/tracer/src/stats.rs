//! Render statistics: counted per tile (so per thread, with no atomics in the hot loop) and
//! merged at the end.

use std::ops::AddAssign;
use std::time::Duration;

/// Ray counts of a render or of one tile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    /// Camera rays.
    pub primary: u64,
    /// Camera rays that hit a surface.
    pub primary_hits: u64,
    /// Shadow rays cast.
    pub shadow: u64,
    /// Shadow rays that found an occluder (an opaque surface, or filters that took every
    /// channel).
    pub shadow_blocked: u64,
    /// Mirror rays traced.
    pub reflected: u64,
    /// Refracted rays traced.
    pub refracted: u64,
    /// Mirror and refracted rays that hit a surface.
    pub secondary_hits: u64,
    /// Mirror and refracted rays not traced because they would pass `max_depth`.
    pub stopped_depth: u64,
    /// Mirror and refracted rays not traced because their weight fell below the bailout.
    pub stopped_bailout: u64,
    /// Mirror and refracted rays not traced because their camera sample had followed its
    /// budget of them.
    pub stopped_budget: u64,
    /// Time spent finding camera rays' closest hits, in the stage clock's ticks
    /// ([`RenderStats::nanos_per_tick`]; measured only in scenes with mirrors or glass, 0
    /// elsewhere).
    pub primary_ticks: u64,
    /// The same for mirror and refracted rays.
    pub secondary_ticks: u64,
}

impl RayCounts {
    /// Mirror plus refracted rays traced.
    pub fn secondary(&self) -> u64 {
        self.reflected + self.refracted
    }
}

impl AddAssign for RayCounts {
    fn add_assign(&mut self, o: Self) {
        self.primary += o.primary;
        self.primary_hits += o.primary_hits;
        self.shadow += o.shadow;
        self.shadow_blocked += o.shadow_blocked;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
        self.secondary_hits += o.secondary_hits;
        self.stopped_depth += o.stopped_depth;
        self.stopped_bailout += o.stopped_bailout;
        self.stopped_budget += o.stopped_budget;
        self.primary_ticks += o.primary_ticks;
        self.secondary_ticks += o.secondary_ticks;
    }
}

/// What a render did and how long it took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Rays traced.
    pub rays: RayCounts,
    /// Wall-clock time of the render loop.
    pub render_time: Duration,
    /// Threads used.
    pub threads: usize,
    /// Nanoseconds a tick of the stage clock took during the render (the closest-hit times').
    pub nanos_per_tick: f64,
}

impl RenderStats {
    /// Primary, secondary and shadow rays per second of render time, in millions.
    pub fn mrays_per_second(&self) -> f64 {
        let r = &self.rays;
        (r.primary + r.secondary() + r.shadow) as f64
            / self.render_time.as_secs_f64().max(1e-9)
            / 1e6
    }

    /// Camera and secondary rays per second of the time spent finding their closest hits,
    /// in millions (summed over threads, so per thread), when that time was measured.
    pub fn closest_hit_mrays(&self) -> Option<(f64, f64)> {
        let r = &self.rays;
        let rate = |n: u64, ticks: u64| n as f64 / (ticks as f64 * self.nanos_per_tick) * 1e3;
        let measured = r.primary_ticks > 0 && r.secondary_ticks > 0 && self.nanos_per_tick > 0.0;
        measured.then(|| {
            (
                rate(r.primary, r.primary_ticks),
                rate(r.secondary(), r.secondary_ticks),
            )
        })
    }
}
