//! Image and sampling settings: the frame's size, samples per pixel, seed, background, the
//! PNG's exposure and tone curve, the region of the image to render (all of it by default), and
//! how far mirror and glass rays are followed, each checked against its range.

use crate::error::TracerError;
use crate::tonemap::Tone;
use glam::Vec3;

/// The largest exposure, in stops either way (2^64 scales a picture past any use).
pub const MAX_EXPOSURE: f32 = 64.0;

/// Largest accepted image side, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16_384;
/// Largest accepted number of samples per pixel.
pub const MAX_SPP: u32 = 65_536;
/// Mirror and glass bounces followed unless told otherwise (POV-Ray's `max_trace_level`).
pub const DEFAULT_MAX_DEPTH: u32 = 5;
/// Largest accepted `max_depth`.
pub const MAX_DEPTH: u32 = 64;
/// The weight below which a secondary ray is not traced unless told otherwise: 1/255, one
/// step of an 8-bit channel (POV-Ray's `adc_bailout`).
pub const DEFAULT_BAILOUT: f32 = 1.0 / 255.0;

/// Image and sampling settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of the sample jitter.
    pub seed: u64,
    /// Colour where primary rays miss.
    pub background: Vec3,
    /// Exposure in stops (PNG).
    pub exposure: f32,
    /// Tone curve (PNG).
    pub tone: Tone,
    /// The pixels to render, when not the whole image (pbrt's `--pixelbounds`).
    pub region: Option<Region>,
    /// Mirror and glass bounces followed: 0 renders the local model alone.
    pub max_depth: u32,
    /// Secondary rays whose weight is below this in every channel are not traced.
    pub bailout: f32,
    /// How texture maps are read.
    pub textures: TextureMode,
}

/// How texture maps are read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TextureMode {
    /// Trilinear lookups in the mip-map pyramid, the level from the ray cone's footprint.
    #[default]
    Mipmap,
    /// Bilinear lookups in the full image, whatever the footprint (aliases when minified).
    Bilinear,
    /// Every map ignored: the materials' constants alone.
    Off,
}

impl std::str::FromStr for TextureMode {
    type Err = String;
    /// `mipmap`, `bilinear` or `off`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "mipmap" => Ok(TextureMode::Mipmap),
            "bilinear" => Ok(TextureMode::Bilinear),
            "off" => Ok(TextureMode::Off),
            other => Err(format!(
                "expected \"mipmap\", \"bilinear\" or \"off\", found \"{other}\""
            )),
        }
    }
}

/// A rectangle of pixels, [x0, x1) × [y0, y1), of a larger image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl std::str::FromStr for Region {
    type Err = String;
    /// `X0,Y0,X1,Y1`.
    fn from_str(s: &str) -> Result<Self, String> {
        let v: Vec<u32> = s
            .split(',')
            .map(|p| p.trim().parse::<u32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("expected X0,Y0,X1,Y1 in whole pixels, found `{s}`"))?;
        match v[..] {
            [x0, y0, x1, y1] => Ok(Region { x0, y0, x1, y1 }),
            _ => Err(format!("expected four numbers X0,Y0,X1,Y1, found `{s}`")),
        }
    }
}

impl Settings {
    /// The rendered window: its origin in the image, its width and height.
    pub fn window(&self) -> (u32, u32, u32, u32) {
        match self.region {
            Some(r) => (r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0),
            None => (0, 0, self.width, self.height),
        }
    }

    /// A `width` × `height` frame of one sample per pixel, black background, no exposure, clamp.
    pub fn frame(width: u32, height: u32) -> Self {
        Settings {
            width,
            height,
            spp: 1,
            seed: 0,
            background: Vec3::ZERO,
            exposure: 0.0,
            tone: Tone::Clamp,
            region: None,
            max_depth: DEFAULT_MAX_DEPTH,
            bailout: DEFAULT_BAILOUT,
            textures: TextureMode::Mipmap,
        }
    }

    /// Checks the image size and sample count; `prefix` names where they came from.
    pub fn validate(&self, prefix: &str) -> Result<(), TracerError> {
        // On the command line (`--`), keys are spelled with hyphens: `--max-depth`.
        let bad = |key: &str, message: String| TracerError::Setting {
            key: match prefix {
                "--" => format!("--{}", key.replace('_', "-")),
                _ => format!("{prefix}{key}"),
            },
            message,
        };
        for (key, v) in [("width", self.width), ("height", self.height)] {
            if !(1..=MAX_IMAGE_SIDE).contains(&v) {
                return Err(bad(
                    key,
                    format!("expected 1 to {MAX_IMAGE_SIDE} pixels, found {v}"),
                ));
            }
        }
        if !(1..=MAX_SPP).contains(&self.spp) {
            return Err(bad(
                "spp",
                format!(
                    "expected 1 to {MAX_SPP} samples per pixel, found {}",
                    self.spp
                ),
            ));
        }
        if let Some(r) = self.region
            && !(r.x0 < r.x1 && r.x1 <= self.width && r.y0 < r.y1 && r.y1 <= self.height)
        {
            return Err(bad(
                "region",
                format!(
                    "expected X0 < X1 ≤ {} and Y0 < Y1 ≤ {} (the image), found {},{},{},{}",
                    self.width, self.height, r.x0, r.y0, r.x1, r.y1
                ),
            ));
        }
        if self.max_depth > MAX_DEPTH {
            return Err(bad(
                "max_depth",
                format!(
                    "expected 0 to {MAX_DEPTH} bounces, found {}",
                    self.max_depth
                ),
            ));
        }
        if !(0.0..=1.0).contains(&self.bailout) {
            return Err(bad(
                "bailout",
                format!("expected a weight in [0, 1], found {}", self.bailout),
            ));
        }
        // 2^±64 is already absurd; beyond ±127 stops 2^exposure is no longer a finite f32.
        if !self.exposure.is_finite() || self.exposure.abs() > MAX_EXPOSURE {
            return Err(bad(
                "exposure",
                format!(
                    "expected a number of stops in [-{MAX_EXPOSURE}, {MAX_EXPOSURE}], found {}",
                    self.exposure
                ),
            ));
        }
        Ok(())
    }
}
