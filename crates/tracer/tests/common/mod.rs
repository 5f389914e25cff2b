//! What the tracer's integration tests share: a scene from text, a render with every layer kept,
//! and the camera ray through a pixel's centre (the ray a one-sample render traces there).

#![allow(dead_code)] // each test file uses some of these

use geometry::BuildPreset;
use std::path::Path;
use tracer::{Film, RenderOptions, RenderStats, Scene};

/// The scene of `text`, named `test.toml` in messages.
pub fn scene(text: &str) -> Scene {
    Scene::from_text(text, Path::new("test.toml"), BuildPreset::Medium).expect("scene")
}

/// `scene` rendered on `threads` threads (0: one per core), every layer kept.
pub fn render_with(scene: &Scene, threads: usize, shadows: bool) -> (Film, RenderStats) {
    let options = RenderOptions {
        settings: &scene.settings,
        threads,
        shadows,
        layers: tracer::Layers::All,
        progress: None,
    };
    tracer::render(scene, &options).expect("render")
}

/// `scene` rendered on two threads with shadows, every layer kept.
pub fn render(scene: &Scene) -> (Film, RenderStats) {
    render_with(scene, 2, true)
}

/// The camera ray through the centre of pixel `i`.
pub fn pixel_ray(scene: &Scene, i: usize) -> geometry::Ray {
    let s = &scene.settings;
    let (x, y) = (
        (i as u32 % s.width) as f32 + 0.5,
        (i as u32 / s.width) as f32 + 0.5,
    );
    scene.camera.ray(x, y, s.width, s.height)
}

/// The path of `scenes/NAME`, the project's own scenes.
pub fn scene_path(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name)
}

/// `scenes/NAME` at `width` × `height` with `spp` samples, its BVH built with `preset`.
pub fn scene_file(name: &str, (width, height, spp): (u32, u32, u32), preset: BuildPreset) -> Scene {
    let path = scene_path(name);
    let text = std::fs::read_to_string(&path).expect("the scene file");
    let mut scene = Scene::from_text(&text, &path, preset).expect("scene");
    (
        scene.settings.width,
        scene.settings.height,
        scene.settings.spp,
    ) = (width, height, spp);
    scene
}
