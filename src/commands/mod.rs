//! The `render`, `compare`, `info` and `assemble` subcommands.

mod assemble;
mod info;
pub mod memory;
pub mod mesh_scene;
mod render;

/// The BVH preset for a frame: the one asked for, else the one its rays per triangle call for
/// ([`geometry::BuildPreset::for_rays`]): pixels × samples × (1 + each shadowed light's samples).
pub fn preset_for(
    asked: Option<geometry::BuildPreset>,
    s: &tracer::Settings,
    lights: &[tracer::SceneLight],
    shadows: bool,
    triangles: usize,
) -> geometry::BuildPreset {
    asked.unwrap_or_else(|| {
        let shadow_rays: u32 = lights
            .iter()
            .filter(|l| shadows && l.shadows)
            .map(|l| l.light.area.as_ref().map_or(1, |area| area.samples))
            .sum();
        let rays = s.width as f64 * s.height as f64 * s.spp as f64;
        geometry::BuildPreset::for_rays(rays * (1.0 + shadow_rays as f64), triangles)
    })
}

pub use assemble::assemble;
pub use info::info;
pub use render::{compare, render};
