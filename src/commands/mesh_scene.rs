//! A mesh named where a scene file is expected (`penumbra render bunny.obj`): the scene a
//! model viewer would show, framed as `bench` frames a mesh (the Embree peer's view,
//! [`workload::PeerSetup`]: from the front and a little above the box's centre, 40°
//! vertically, a white point light above and to the right that casts shadows), ambient 0.1,
//! the mesh with its own MTL materials (grey where it has none), the image settings' defaults.

use crate::Failure;
use geometry::{BuildPreset, Cache};
use std::path::Path;
use tracer::{Scene, SceneLight, Settings, TracerError};
use workload::PeerSetup;

/// True when `path` names a mesh (`.obj`, `.ply`, either gzipped) rather than a scene file.
pub fn is_mesh(path: &Path) -> bool {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    [".obj", ".obj.gz", ".ply", ".ply.gz"]
        .iter()
        .any(|e| name.ends_with(e))
}

/// Model formats penumbra does not read, which a user may well try.
const OTHER_FORMATS: [&str; 12] = [
    "stl", "fbx", "gltf", "glb", "3ds", "dae", "usd", "usda", "usdz", "abc", "blend", "off",
];

/// An input error for a model format penumbra does not read (by the file's extension).
pub fn readable_format(path: &Path) -> Result<(), Failure> {
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if OTHER_FORMATS
        .iter()
        .any(|f| f.eq_ignore_ascii_case(extension))
    {
        return Err(Failure::input(format!(
            "{}: penumbra does not read .{extension} models: expected a scene file (.toml) or a \
             mesh (.obj or .ply, gzipped or not); export the model as OBJ",
            path.display()
        )));
    }
    Ok(())
}

/// The scene file at `path`, or the scene of the module's rules around the mesh at `path`;
/// its BVH built with the preset `choose` picks (for a mesh, counting the one light to come).
pub fn load(
    path: &Path,
    cache: Option<&Cache>,
    choose: impl FnOnce(&Settings, &[SceneLight], usize) -> BuildPreset,
) -> Result<Scene, Failure> {
    readable_format(path)?;
    if !is_mesh(path) {
        return Ok(Scene::load_choosing(path, cache, choose)?);
    }
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return Err(Failure::input(format!(
            "{}: expected a file name in UTF-8 for a mesh",
            path.display()
        )));
    };
    // The camera is a stand-in until the mesh's bounds are known.
    let text = format!(
        "ambient = [0.1, 0.1, 0.1]\n\n[camera]\neye = [0, 0, 1]\ntarget = [0, 0, 0]\nfov = 40\n\n\
         [[objects]]\nmesh = {}\n",
        toml::Value::String(name.to_owned())
    );
    let (_, stand_in) = PeerSetup::from_bounds(-glam::Vec3::ONE, glam::Vec3::ONE, 1, 1)
        .camera_and_light()
        .expect("the unit box has a view");
    let choose = |s: &Settings, _: &[SceneLight], triangles: usize| {
        choose(s, std::slice::from_ref(&stand_in), triangles)
    };
    let mut scene = Scene::from_text_cached(&text, path, choose, cache).map_err(|e| match e {
        // Not a line of the user's: the mesh's own message names its file and line.
        TracerError::Scene { message, .. } => Failure::input(message),
        e => e.into(),
    })?;
    let view = scene.bvh.geometry().bounds().and_then(|(lo, hi)| {
        let s = &scene.settings;
        PeerSetup::from_bounds(lo, hi, s.width, s.height).camera_and_light()
    });
    let Some((camera, light)) = view else {
        return Err(Failure::input(format!(
            "{}: no view of the mesh (it has no triangle with an area, or its box is a single \
             point or overflows): expected vertices spread in space",
            path.display()
        )));
    };
    (scene.camera, scene.lights) = (camera, vec![light]);
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_are_told_from_scene_files_by_their_names() {
        for mesh in [
            "bunny.obj",
            "a/B.OBJ",
            "dragon.obj.gz",
            "scan.ply",
            "scan.PLY.gz",
        ] {
            assert!(is_mesh(Path::new(mesh)), "{mesh}");
        }
        for scene in ["scene.toml", "obj", "x.obj.toml", "a.objx", "mesh.gz", ""] {
            assert!(!is_mesh(Path::new(scene)), "{scene}");
        }
    }
}
