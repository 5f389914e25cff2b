//! The progress bar: shown on a terminal unless `--quiet`, with rays per second and time left.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A bar over `pixels` pixels, hidden when `quiet` or when stderr is not a terminal.
pub fn bar(pixels: u64, spp: u32, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(pixels), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(pixels);
    let template = format!(
        "{{elapsed_precise}} [{{wide_bar}}] {{percent}}% {{msg}} ({{per_sec}} px/s, ×{spp} spp), {{eta}} left"
    );
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}
