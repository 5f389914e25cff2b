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
    /// Shadow rays that found an occluder.
    pub shadow_blocked: u64,
}

impl AddAssign for RayCounts {
    fn add_assign(&mut self, o: Self) {
        self.primary += o.primary;
        self.primary_hits += o.primary_hits;
        self.shadow += o.shadow;
        self.shadow_blocked += o.shadow_blocked;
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
}

impl RenderStats {
    /// Primary plus shadow rays per second of render time, in millions.
    pub fn mrays_per_second(&self) -> f64 {
        (self.rays.primary + self.rays.shadow) as f64
            / self.render_time.as_secs_f64().max(1e-9)
            / 1e6
    }
}
