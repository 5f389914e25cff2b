//! A cheap clock for the render statistics' per-batch closest-hit times: the CPU's time-stamp
//! counter where there is one (x86-64's `rdtsc`, a few cycles a read, where asking the OS for
//! the time costs a call a read, two calls a sixteen-ray batch), read in ticks; a render
//! measures how many nanoseconds a tick took over its wall-clock span
//! ([`Calibration::nanos_per_tick`]). Elsewhere the ticks are nanoseconds since the first read.
//! Only statistics read it, never a pixel.

use std::time::Instant;

/// The clock's reading, in ticks.
#[inline(always)]
pub(crate) fn now() -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `rdtsc` is on every x86-64 CPU and only reads the counter.
        unsafe { std::arch::x86_64::_rdtsc() }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        START.get_or_init(Instant::now).elapsed().as_nanos() as u64
    }
}

/// A span's start on both clocks, to convert ticks into nanoseconds at its end.
pub(crate) struct Calibration {
    wall: Instant,
    ticks: u64,
}

impl Calibration {
    /// Both clocks now.
    pub(crate) fn start() -> Self {
        Self {
            wall: Instant::now(),
            ticks: now(),
        }
    }

    /// Nanoseconds per tick of the stage clock, at the rate the span since the start ran (0
    /// for a span too short to tell).
    pub(crate) fn nanos_per_tick(&self) -> f64 {
        let wall = self.wall.elapsed().as_nanos() as f64;
        let span = now().saturating_sub(self.ticks) as f64;
        if span > 0.0 { wall / span } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_of_a_span_convert_to_about_its_wall_time() {
        let c = Calibration::start();
        let (t0, wall) = (now(), Instant::now());
        while wall.elapsed().as_millis() < 30 {
            std::hint::black_box(0);
        }
        let ticks = now() - t0;
        let nanos = ticks as f64 * c.nanos_per_tick();
        let want = wall.elapsed().as_nanos() as f64;
        // The span measured is the whole of the calibration's but for a few reads.
        assert!((nanos / want - 1.0).abs() < 0.2, "{nanos} ns for {want} ns");
    }
}
