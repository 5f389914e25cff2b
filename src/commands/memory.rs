//! How much memory a render and its output need, checked against what the machine has free
//! before rendering: peak bytes ≈ pixels × bytes per pixel, with per pixel the film (the picture;
//! with every layer six parts and two sums per light, held twice while they are split per light)
//! and what writing it copies. Beyond what is available (Linux's `MemAvailable`), the render is
//! refused with a message naming the size, instead of being killed part-way by the kernel.

use crate::Failure;
use tracer::{Part, Settings};

/// What a render is for: the file it is written as, for the copies its writer makes, or the
/// benchmark, for the rays it keeps.
#[derive(Clone, Copy)]
pub enum Job {
    /// A PNG of the picture: its 8-bit pixels, and the encoder's slack.
    Png,
    /// An OpenEXR file of every layer: the unshadowed picture, and every channel copied once.
    Exr,
    /// The side-by-side comparison: the unshadowed picture, both pictures in 8 bits, the loss,
    /// a canvas three panels wide.
    Compare,
    /// `penumbra bench`: a primary result, shadow, random ray and two hit records per pixel,
    /// and the render workload's picture.
    Bench,
}

impl Job {
    /// What the file is called in messages.
    fn name(self) -> &'static str {
        match self {
            Job::Png => "PNG",
            Job::Exr => "EXR",
            Job::Compare => "comparison",
            Job::Bench => "benchmark",
        }
    }
}

/// About how many bytes per pixel a render with `lights` lights for `job` holds at its
/// peak (a little more than is allocated, never less).
pub fn bytes_per_pixel(job: Job, lights: u64) -> u64 {
    // An RGB layer of f32: the picture, and each part's layer when every layer is kept.
    let picture = 12;
    let parts = Part::COUNT as u64 * picture;
    let every_layer = picture + parts + (2 * 2 * 4u64).saturating_mul(lights);
    match job {
        Job::Png => picture + 3 + 3,
        // The EXR writer's copies: the unshadowed picture and each channel's samples.
        Job::Exr => (every_layer + picture + parts).saturating_add(4u64.saturating_mul(lights)),
        Job::Compare => every_layer.saturating_add(12 + 2 * 3 + 4 + 3 + 3 * 3),
        Job::Bench => 20 + (24 + 1) + 24 + 2 * 4 + picture,
    }
}

/// Fails when the render of `settings` for `job` would need more than `available` bytes.
pub fn check(
    settings: &Settings,
    job: Job,
    lights: usize,
    available: Option<u64>,
) -> Result<(), Failure> {
    let Some(available) = available else {
        return Ok(());
    };
    let pixels = u64::from(settings.width) * u64::from(settings.height);
    let needed = pixels.saturating_mul(bytes_per_pixel(job, lights as u64));
    if needed <= available {
        return Ok(());
    }
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    Err(Failure::input(format!(
        "width and height: a {}×{} {} with {lights} light(s) needs about {:.1} GiB of memory, \
         more than the {:.1} GiB this machine has available: expected a smaller image",
        settings.width,
        settings.height,
        job.name(),
        gib(needed),
        gib(available)
    )))
}

/// The memory the kernel says could be allocated without swapping (`MemAvailable`), in bytes;
/// `None` where it cannot tell.
pub fn available() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_render_is_refused_exactly_when_it_needs_more_than_is_available() {
        let s = Settings::frame(1000, 500);
        let need = 500_000 * bytes_per_pixel(Job::Exr, 2);
        assert!(check(&s, Job::Exr, 2, Some(need)).is_ok());
        let e = check(&s, Job::Exr, 2, Some(need - 1)).unwrap_err();
        assert_eq!(e.code, 2);
        assert!(
            e.message.contains("1000×500 EXR with 2 light(s)"),
            "{}",
            e.message
        );
        // The largest image with every layer is more than a 24 GiB machine holds;
        // its PNG fits. Unknown availability never refuses.
        let largest = Settings::frame(tracer::MAX_IMAGE_SIDE, tracer::MAX_IMAGE_SIDE);
        assert!(check(&largest, Job::Exr, 1, Some(24 << 30)).is_err());
        assert!(check(&largest, Job::Png, 1, Some(24 << 30)).is_ok());
        assert!(check(&largest, Job::Exr, 1, None).is_ok());
    }

    #[test]
    fn every_layer_costs_more_than_the_picture_and_each_light_adds_to_it() {
        let png = bytes_per_pixel(Job::Png, 1);
        for job in [Job::Exr, Job::Compare] {
            assert!(bytes_per_pixel(job, 0) > png);
            assert!(bytes_per_pixel(job, 2) > bytes_per_pixel(job, 1));
        }
        // The picture's PNG does not depend on the lights.
        assert_eq!(png, bytes_per_pixel(Job::Png, 9));
    }

    #[test]
    fn this_machine_reports_some_memory_available() {
        if cfg!(target_os = "linux") {
            assert!(available().is_some_and(|b| b > 0));
        }
    }
}
