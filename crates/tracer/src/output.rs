//! Writing images, always atomically: the bytes go to a temporary file in the destination's
//! folder, which is renamed over the destination only once complete. A failed or interrupted
//! write leaves no partial file and never clobbers an existing one.
//!
//! - PNG: each linear channel through [`crate::tonemap::encode`] (exposure, tone curve, sRGB), 8 bits,
//!   the picture's pixels in parallel.
//! - OpenEXR (the same bytes for the same film): linear f32, one part with channels `R`, `G`, `B` (the shadowed image);
//!   `unshadowed.{R,G,B}`, `ambient.{R,G,B}`, `emission.{R,G,B}`, `diffuse.{R,G,B}`,
//!   `specular.{R,G,B}`; and `shadow.<light name>`, the fraction of each pixel's samples that
//!   reached that light.

use crate::error::TracerError;
use crate::exr_options::ExrOptions;
use crate::film::Film;
use crate::parts::Part;
use crate::tonemap::{Tone, encode_scaled};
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
            .for_each(|(out, c)| {
                for (o, v) in out.iter_mut().zip(c.to_array()) {
                    *o = encode_scaled(v, scale, tone);
                }
            });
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

/// Writes the film's layers as a multi-channel OpenEXR file (see [`ExrOptions`]);
/// `lights` names the shadow channels.
pub fn write_exr(
    film: &Film,
    lights: &[String],
    path: &Path,
    options: &ExrOptions,
) -> Result<(), TracerError> {
    use exr::prelude::*;
    let shadowed = film.shadowed_image();
    let unshadowed = film.unshadowed_image();
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    let samples = |values: Vec<f32>| {
        if options.half {
            FlatSamples::F16(values.into_iter().map(f16::from_f32).collect())
        } else {
            FlatSamples::F32(values)
        }
    };
    let mut rgb = |prefix: &str, layer: &[Vec3]| {
        for (k, c) in ["R", "G", "B"].iter().enumerate() {
            let name = if prefix.is_empty() {
                c.to_string()
            } else {
                format!("{prefix}.{c}")
            };
            let values = layer.iter().map(|p| p[k]).collect();
            channels.push(AnyChannel::new(name.as_str(), samples(values)));
        }
    };
    rgb("", shadowed);
    rgb("unshadowed", &unshadowed);
    for part in Part::ALL {
        if let Some(name) = part.exr_layer() {
            rgb(name, film.part(part));
        }
    }
    for (name, vis) in lights.iter().zip(&film.visibility) {
        channels.push(AnyChannel::new(
            format!("shadow.{name}").as_str(),
            samples(vis.clone()),
        ));
    }
    let size = (film.width as usize, film.height as usize);
    let layer = Layer::new(
        size,
        options.metadata.layer_attributes(),
        // Tiles in increasing order: compressed in parallel, they would otherwise land in the
        // file in whatever order they finished, and the same film would not give the same bytes.
        Encoding {
            compression: options.compression.exr(),
            line_order: LineOrder::Increasing,
            ..Encoding::FAST_LOSSLESS
        },
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut image = Image::from_layer(layer);
    let (key, value) = options.metadata.image_attribute();
    image.attributes.other.insert(key, value);
    atomic_write(path, |file| {
        image
            .write()
            .to_buffered(BufWriter::new(file))
            .map_err(|e| e.to_string())
    })
}
