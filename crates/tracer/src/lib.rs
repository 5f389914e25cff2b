//! The tracer: a scene file in, a still out. A pinhole [`Camera`] shoots stratified samples;
//! each hit is shaded with the local lighting model of the `lighting` crate, each light's
//! visibility decided by a shadow ray through the `geometry` crate's BVH. One render yields the
//! shadowed and unshadowed images and every term as a layer of the [`Film`], written as PNG or
//! multi-layer OpenEXR.

#![deny(missing_docs)]

mod batch;
mod bounce_stage;
mod camera;
mod compare;
mod error;
mod exact;
mod exr_file;
mod exr_options;
mod film;
mod light_shape_keys;
mod light_stage;
mod output;
mod parts;
#[cfg(test)]
mod reference;
mod render;
mod sampler;
mod scene;
mod scene_file;
mod scene_lights;
mod scene_materials;
mod scene_objects;
mod scene_textures;
mod settings;
mod shadow_stage;
mod srgb_table;
mod stage_clock;
mod stats;
mod texture;
mod texture_load;
mod texture_maps;
mod texture_simd;
mod texture_stage;
mod texture_taps;
#[cfg(test)]
mod texture_tests;
mod tile;
mod tonemap;
mod triangle_frames;

pub use camera::{Camera, Raster};
pub use compare::{LightShadowReport, compare_picture, hot, shadow_reports};
pub use error::TracerError;
pub use exr_file::{ExrChannels, ExrPart, read_exr, write_exr, write_exr_channels};
pub use exr_options::{ExrCompression, ExrMetadata, ExrOptions};
pub use film::{Film, Layers, luminance};
pub use output::{Picture, atomic_write, write_png};
pub use parts::Part;
pub use render::{RenderOptions, SHADOW_SHORTFALL, TILE, render};
pub use sampler::{light_sample, sample_offset};
pub use scene::{Scene, SceneLight, TextureSummary};
pub use settings::{MAX_IMAGE_SIDE, MAX_SPP, Region, Settings, TextureMode};
pub use stats::{RayCounts, RenderStats};
pub use texture::{Texture, Wrap};
pub use texture_maps::{MapRef, MaterialMaps};
pub use tonemap::{Tone, encode};
pub use triangle_frames::TriangleFrames;
