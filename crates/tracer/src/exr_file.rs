//! OpenEXR files of a render (options and header in [`crate::exr_options`]): a film written as
//! channels, `R`, `G`, `B` (the shadowed image), `unshadowed.{R,G,B}`, each part's layer
//! (`ambient`, `emission`, `diffuse`, `specular`) and `shadow.<light>`, one part whose data
//! window is the film's pixels inside the whole image's display window (a region of it, for
//! renders split across machines); and such a file read back as channels, to assemble parts.

use crate::error::TracerError;
use crate::exr_options::{ExrMetadata, ExrOptions};
use crate::film::Film;
use crate::output::atomic_write;
use crate::parts::Part;
use std::io::BufWriter;
use std::path::Path;

/// A film's pixels as named channels, with where they lie in the whole image.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrChannels {
    /// Width and height of the pixels held.
    pub size: [u32; 2],
    /// Their first pixel's place in the image.
    pub origin: [u32; 2],
    /// The whole image's width and height.
    pub display: [u32; 2],
    /// Each channel's name and values, row by row.
    pub channels: Vec<(String, Vec<f32>)>,
}

impl ExrChannels {
    /// The film's channels; `lights` names the shadow channels.
    pub fn of_film(film: &Film, lights: &[String]) -> Self {
        let mut channels = Vec::new();
        let mut rgb = |prefix: &str, layer: &[glam::Vec3]| {
            for (k, c) in ["R", "G", "B"].iter().enumerate() {
                let name = if prefix.is_empty() {
                    c.to_string()
                } else {
                    format!("{prefix}.{c}")
                };
                channels.push((name, layer.iter().map(|p| p[k]).collect()));
            }
        };
        rgb("", film.shadowed_image());
        rgb("unshadowed", &film.unshadowed_image());
        for part in Part::ALL {
            if let Some(name) = part.exr_layer() {
                rgb(name, film.part(part));
            }
        }
        for (name, vis) in lights.iter().zip(&film.visibility) {
            channels.push((format!("shadow.{name}"), vis.clone()));
        }
        ExrChannels {
            size: [film.width, film.height],
            origin: film.origin,
            display: film.display,
            channels,
        }
    }
}

/// Writes the film's layers as a multi-channel OpenEXR file (see [`ExrOptions`]); `lights`
/// names the shadow channels.
pub fn write_exr(
    film: &Film,
    lights: &[String],
    path: &Path,
    options: &ExrOptions,
) -> Result<(), TracerError> {
    write_exr_channels(ExrChannels::of_film(film, lights), path, options)
}

/// Writes channels as an OpenEXR file: the same bytes for the same channels and options.
pub fn write_exr_channels(
    c: ExrChannels,
    path: &Path,
    options: &ExrOptions,
) -> Result<(), TracerError> {
    use exr::prelude::*;
    let half = options.half;
    let channels: Vec<AnyChannel<FlatSamples>> = c
        .channels
        .into_iter()
        .map(|(name, values)| {
            let samples = if half {
                FlatSamples::F16(values.into_iter().map(f16::from_f32).collect())
            } else {
                FlatSamples::F32(values)
            };
            AnyChannel::new(name.as_str(), samples)
        })
        .collect();
    let mut attributes = options.metadata.layer_attributes();
    attributes.layer_position = Vec2(c.origin[0] as i32, c.origin[1] as i32);
    let layer = Layer::new(
        (c.size[0] as usize, c.size[1] as usize),
        attributes,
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
    let display = (c.display[0] as usize, c.display[1] as usize);
    image.attributes.display_window = exr::meta::attribute::IntegerBounds::from_dimensions(display);
    let (key, value) = options.metadata.image_attribute();
    image.attributes.other.insert(key, value);
    atomic_write(path, |file| {
        image
            .write()
            .to_buffered(BufWriter::new(file))
            .map_err(|e| e.to_string())
    })
}

/// An OpenEXR file penumbra wrote, read back: its channels and how it was written.
#[derive(Clone, Debug)]
pub struct ExrPart {
    /// The pixels, as channels.
    pub channels: ExrChannels,
    /// The compression, precision and header it was written with.
    pub options: ExrOptions,
}

/// Reads an OpenEXR file of penumbra's; an error names the file and what is wrong.
pub fn read_exr(path: &Path) -> Result<ExrPart, String> {
    use exr::prelude::*;
    let at = |m: String| format!("{}: {m}", path.display());
    let image = read_all_flat_layers_from_file(path).map_err(|e| at(e.to_string()))?;
    let [layer] = &image.layer_data[..] else {
        return Err(at("expected one layer, as penumbra writes".into()));
    };
    let a = &layer.attributes;
    // Written as the image's attribute; a reader may put it in either map.
    let key = Text::from("penumbra.spp");
    let spp = [&image.attributes.other, &a.other]
        .iter()
        .find_map(|m| match m.get(&key) {
            Some(AttributeValue::I32(n)) => Some(*n as u32),
            _ => None,
        });
    let metadata = ExrMetadata::from_header(a, spp).ok_or_else(|| {
        at("not a render of penumbra's (its header lacks the render's attributes)".into())
    })?;
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    let half = layer
        .channel_data
        .list
        .iter()
        .all(|c| matches!(c.sample_data, FlatSamples::F16(_)));
    let d = image.attributes.display_window.size;
    let pos = a.layer_position;
    if pos.0 < 0 || pos.1 < 0 {
        return Err(at("its data window starts outside the image".into()));
    }
    Ok(ExrPart {
        channels: ExrChannels {
            size: [layer.size.0 as u32, layer.size.1 as u32],
            origin: [pos.0 as u32, pos.1 as u32],
            display: [d.0 as u32, d.1 as u32],
            channels,
        },
        options: ExrOptions {
            compression: crate::exr_options::ExrCompression::of_exr(layer.encoding.compression),
            half,
            metadata,
        },
    })
}
