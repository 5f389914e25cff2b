//! How an OpenEXR file is written, as compositing tools expect it: ZIP compression by default
//! (as pbrt and Blender write), or none, RLE or PIZ; 32-bit floats, or 16-bit with `half`; and
//! the standard header attributes: `software`, `comments` (the scene file and the seed),
//! `worldToCamera` and `worldToNDC` (the camera), and penumbra's own `penumbra.spp` and
//! `penumbra.renderTime` (seconds). (One attribute of penumbra's per attribute map: the exr
//! crate writes a map in its hash order, which would change the bytes from run to run.)
//!
//! The matrices follow OpenEXR's (Imath's) convention, points as row vectors multiplied on the
//! left (p' = p·M, stored row by row): the camera looks down −z with +y up and +x to the right;
//! NDC is OpenGL's perspective projection with the render's vertical field of view and aspect,
//! near plane 0.01 and far plane 10⁶ scene units.

use crate::camera::Camera;
use exr::meta::attribute::{AttributeValue, Text};
use std::str::FromStr;

/// The compression of an OpenEXR file's blocks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ExrCompression {
    /// No compression.
    None,
    /// Run-length encoding.
    Rle,
    /// zlib over blocks of 16 lines (lossless; the default).
    #[default]
    Zip,
    /// Wavelet compression (lossless; good for noisy images).
    Piz,
}

impl ExrCompression {
    /// The exr crate's compression.
    pub(crate) fn exr(self) -> exr::compression::Compression {
        use exr::compression::Compression as C;
        match self {
            ExrCompression::None => C::Uncompressed,
            ExrCompression::Rle => C::RLE,
            ExrCompression::Zip => C::ZIP16,
            ExrCompression::Piz => C::PIZ,
        }
    }
}

impl ExrCompression {
    /// The choice an exr crate compression stands for (other kinds, which penumbra does not
    /// write, as ZIP).
    pub(crate) fn of_exr(c: exr::compression::Compression) -> Self {
        use exr::compression::Compression as C;
        match c {
            C::Uncompressed => ExrCompression::None,
            C::RLE => ExrCompression::Rle,
            C::PIZ => ExrCompression::Piz,
            _ => ExrCompression::Zip,
        }
    }
}

impl FromStr for ExrCompression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(ExrCompression::None),
            "rle" => Ok(ExrCompression::Rle),
            "zip" => Ok(ExrCompression::Zip),
            "piz" => Ok(ExrCompression::Piz),
            other => Err(format!("expected none, rle, zip or piz, found `{other}`")),
        }
    }
}

/// What an EXR file says of the render, beyond its pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrMetadata {
    /// The scene file, as given.
    pub scene: String,
    /// Samples per pixel.
    pub spp: u32,
    /// The sample jitter's seed.
    pub seed: u64,
    /// The PNG's exposure in stops (for a PNG assembled from parts).
    pub exposure: f32,
    /// The PNG's tone curve.
    pub tone: crate::tonemap::Tone,
    /// Seconds the render loop took.
    pub render_seconds: f64,
    /// World to camera, OpenEXR's layout (row vectors, row by row).
    pub world_to_camera: [f32; 16],
    /// World to normalised device coordinates, the same layout.
    pub world_to_ndc: [f32; 16],
}

impl ExrMetadata {
    /// The metadata of a render of `scene` with `camera` and these settings.
    pub fn new(scene: String, camera: &Camera, settings: &crate::Settings) -> Self {
        let (width, height) = (settings.width, settings.height);
        let (spp, seed) = (settings.spp, settings.seed);
        let view = camera.world_to_camera();
        let aspect = width as f32 / height as f32;
        let (near, far) = (0.01f32, 1e6f32);
        let f = 1.0 / (camera.fov_y() * 0.5).tan();
        let projection = glam::Mat4::from_cols(
            glam::Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            glam::Vec4::new(0.0, f, 0.0, 0.0),
            glam::Vec4::new(0.0, 0.0, (far + near) / (near - far), -1.0),
            glam::Vec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
        );
        // glam multiplies column vectors (p' = M·p) and stores column by column: the same
        // numbers, in the same order, as OpenEXR's row-vector matrix stored row by row.
        ExrMetadata {
            scene,
            spp,
            seed,
            exposure: settings.exposure,
            tone: settings.tone,
            render_seconds: 0.0,
            world_to_camera: view.to_cols_array(),
            world_to_ndc: (projection * view).to_cols_array(),
        }
    }

    /// The layer's header attributes.
    pub(crate) fn layer_attributes(&self) -> exr::meta::header::LayerAttributes {
        let mut a = exr::meta::header::LayerAttributes::named("penumbra");
        let text = |s: &str| Text::from(s);
        a.software_name = Some(text(&format!("penumbra {}", env!("CARGO_PKG_VERSION"))));
        a.comments = Some(text(&format!(
            "{COMMENT}{}{SEED}{}{TONE}{}{EXPOSURE}{}",
            self.scene,
            self.seed,
            self.tone.name(),
            self.exposure
        )));
        a.world_to_camera = Some(self.world_to_camera);
        a.world_to_normalized_device = Some(self.world_to_ndc);
        a.other.insert(
            text("penumbra.renderTime"),
            AttributeValue::F32(self.render_seconds as f32),
        );
        a
    }

    /// The metadata a header written by [`ExrMetadata::layer_attributes`] holds; `None` when it
    /// is not one of penumbra's.
    pub(crate) fn from_header(
        a: &exr::meta::header::LayerAttributes,
        spp: Option<u32>,
    ) -> Option<Self> {
        let comments = a.comments.as_ref()?.to_string();
        let rest = comments.strip_prefix(COMMENT)?;
        let (scene, rest) = rest.rsplit_once(SEED)?;
        let (seed, rest) = rest.split_once(TONE)?;
        let (tone, exposure) = rest.split_once(EXPOSURE)?;
        let render_seconds = match a.other.get(&Text::from("penumbra.renderTime"))? {
            AttributeValue::F32(t) => f64::from(*t),
            _ => return None,
        };
        Some(ExrMetadata {
            scene: scene.to_string(),
            spp: spp?,
            seed: seed.parse().ok()?,
            exposure: exposure.parse().ok()?,
            tone: tone.parse().ok()?,
            render_seconds,
            world_to_camera: a.world_to_camera?,
            world_to_ndc: a.world_to_normalized_device?,
        })
    }

    /// The image's own attribute: the samples per pixel.
    pub(crate) fn image_attribute(&self) -> (Text, AttributeValue) {
        let spp = self.spp.min(i32::MAX as u32) as i32;
        (Text::from("penumbra.spp"), AttributeValue::I32(spp))
    }
}

/// The header comment's pieces: "rendered from SCENE with seed S; tone T, exposure E stops".
const COMMENT: &str = "rendered from ";
const SEED: &str = " with seed ";
const TONE: &str = "; tone ";
const EXPOSURE: &str = ", exposure ";

/// How to write an OpenEXR file.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrOptions {
    /// The blocks' compression.
    pub compression: ExrCompression,
    /// 16-bit floats instead of 32-bit ones.
    pub half: bool,
    /// The header's attributes.
    pub metadata: ExrMetadata,
}
