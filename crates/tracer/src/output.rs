//! Writing images, always atomically: the bytes go to a temporary file in the destination's
//! folder, which is renamed over the destination only once complete. A failed or interrupted
//! write leaves no partial file and never clobbers an existing one.
//!
//! - PNG: each linear channel through [`crate::tonemap::encode`] (exposure, tone curve, sRGB
//!   from its table), 8 bits, the picture's pixels in parallel.
//! - OpenEXR (the same bytes for the same film): linear f32, one part with channels `R`, `G`, `B` (the shadowed image);
//!   `unshadowed.{R,G,B}`, `ambient.{R,G,B}`, `emission.{R,G,B}`, `diffuse.{R,G,B}`,
//!   `specular.{R,G,B}`; and `shadow.<light name>`, the fraction of each pixel's samples that
//!   reached that light.

use crate::error::TracerError;
use crate::tonemap::{Tone, encode_lanes};
use glam::Vec3;
use image::ImageEncoder;
use rayon::prelude::*;
use std::io::{BufWriter, Write};
use std::path::Path;

/// An 8-bit sRGB picture.
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGB bytes, row-major, top row first.
    pub rgb: Vec<u8>,
}

impl Picture {
    /// Encodes linear pixels with an exposure and tone curve, in parallel on the current rayon
    /// pool (each byte depends on its own channel alone).
    pub fn from_linear(
        width: u32,
        height: u32,
        pixels: &[Vec3],
        exposure: f32,
        tone: Tone,
    ) -> Self {
        let scale = exposure.exp2();
        let mut rgb = vec![0u8; pixels.len() * 3];
        rgb.par_chunks_mut(3)
            .zip(pixels.par_iter())
            .with_min_len(4096)
            .for_each(|(out, p)| out.copy_from_slice(&encode_lanes(p.to_array(), scale, tone)));
        Picture { width, height, rgb }
    }
}

/// Writes a file atomically: `write` fills a temporary file that then replaces `path`.
pub fn atomic_write(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> Result<(), String>,
) -> Result<(), TracerError> {
    let fail = |message: String| TracerError::Output {
        path: path.to_path_buf(),
        message,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".penumbra-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| {
            fail(format!(
                "cannot create a temporary file in {}: {e}",
                dir.display()
            ))
        })?;
    write(tmp.as_file_mut()).map_err(&fail)?;
    // tempfile creates 0600; an image is as readable as any file the user writes.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let perms = std::fs::Permissions::from_mode(0o644);
        tmp.as_file()
            .set_permissions(perms)
            .map_err(|e| fail(e.to_string()))?;
    }
    tmp.as_file().sync_all().map_err(|e| fail(e.to_string()))?;
    tmp.persist(path).map_err(|e| fail(e.error.to_string()))?;
    Ok(())
}

/// Writes a picture as PNG.
pub fn write_png(picture: &Picture, path: &Path) -> Result<(), TracerError> {
    atomic_write(path, |file| {
        let mut w = BufWriter::new(file);
        if picture.rgb.len() != picture.width as usize * picture.height as usize * 3 {
            return Err("picture buffer has the wrong size".into());
        }
        // Encoded straight from the picture's bytes, without a copy.
        image::codecs::png::PngEncoder::new(&mut w)
            .write_image(
                &picture.rgb,
                picture.width,
                picture.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| e.to_string())?;
        w.flush().map_err(|e| e.to_string())
    })
}
