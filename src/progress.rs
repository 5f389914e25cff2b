//! The progress bar: shown on a terminal unless `--quiet`, with rays per second and time left.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A bar over `pixels` pixels, hidden when `quiet` or when stderr is not a terminal; its message
/// shows rays per second (see [`Rays`]).
pub fn bar(pixels: u64, spp: u32, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(pixels), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(pixels);
    let template = format!(
        "{{elapsed_precise}} [{{wide_bar}}] {{percent}}% {{msg}} ({spp} spp), {{eta}} left"
    );
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}

/// Counts rays as tiles finish and shows the rate in the bar's message.
pub struct Rays {
    rays: std::sync::atomic::AtomicU64,
    start: std::time::Instant,
}

impl Rays {
    /// A counter starting now.
    pub fn new() -> Self {
        Rays {
            rays: 0.into(),
            start: std::time::Instant::now(),
        }
    }

    /// Records a finished tile.
    pub fn tile(&self, bar: &ProgressBar, pixels: u64, rays: u64) {
        let total = self
            .rays
            .fetch_add(rays, std::sync::atomic::Ordering::Relaxed)
            + rays;
        let rate = total as f64 / self.start.elapsed().as_secs_f64().max(1e-9) / 1e6;
        bar.set_message(format!("{rate:.2} Mrays/s"));
        bar.inc(pixels);
    }
}
