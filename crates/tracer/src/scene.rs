//! A scene ready to render: the scene file resolved into a camera, settings, materials, lights
//! ([`crate::scene_lights`]) and one BVH over every placed object. Materials named in the scene
//! come first; each OBJ's own MTL materials follow, unless the object names a material that
//! overrides them.

use crate::camera::Camera;
use crate::error::TracerError;
use crate::scene_file::{self, SceneFile};
use crate::scene_lights::{emitters, glowing_light, light, push_light};
use crate::scene_materials::{material, mtl_error, mtl_params, over_unity_warning, stand_ins};
use crate::scene_objects::object_mesh;
use crate::scene_textures::{mtl_maps, scene_maps};
use crate::settings::Settings;
use crate::texture_load::TextureCache;
use crate::texture_maps::{MaterialMaps, pair_heights, texture_bytes};
use crate::triangle_frames::{TriangleFrame, TriangleFrames, frames_of};
use geometry::{BuildPreset, Bvh, Cache, SceneGeometry};
use glam::Vec3;
use lighting::{Light, LightingError, Material};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A light of the scene and whether it casts shadows.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneLight {
    /// The light.
    pub light: Light,
    /// False for POV-Ray's `shadowless`: no shadow rays are cast towards it.
    pub shadows: bool,
}

/// The textures a scene loaded.
#[derive(Clone, Copy, Debug, Default)]
pub struct TextureSummary {
    /// Distinct images (one file read as colour and as data counts twice).
    pub count: usize,
    /// Bytes of their mip-map pyramids.
    pub bytes: usize,
    /// Time spent reading and decoding them and building their pyramids.
    pub time: Duration,
}

/// Everything a render needs.
pub struct Scene {
    /// The scene file.
    pub path: PathBuf,
    /// The camera.
    pub camera: Camera,
    /// Image settings from the file (the command line may override them).
    pub settings: Settings,
    /// Ambient intensity Ia.
    pub ambient: Vec3,
    /// All materials, indexed by the BVH's material ids.
    pub materials: Vec<Material>,
    /// Their names.
    pub material_names: Vec<String>,
    /// Each material's texture maps, if it has any.
    pub maps: Vec<Option<Arc<MaterialMaps>>>,
    /// The textures loaded: how many, their bytes and the time they took.
    pub textures: TextureSummary,
    /// The lights.
    pub lights: Vec<SceneLight>,
    /// The triangles and their hierarchy.
    pub bvh: Bvh,
    /// Non-fatal problems (a missing MTL, say).
    pub warnings: Vec<String>,
    /// Time spent reading the scene and its meshes.
    pub load_time: Duration,
    /// Each triangle's texture frame, for the texture stage: worked out at load when some
    /// material has maps that shade, else when first asked for.
    pub frames: TriangleFrames,
}

impl Scene {
    /// Loads a scene file and everything it references, and builds the BVH.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, TracerError> {
        Self::load_cached(path, None)
    }

    /// Loads a scene as [`Scene::load`] does, reading meshes loaded and trees built before from
    /// the cache (and storing them there the first time).
    pub fn load_cached(path: impl AsRef<Path>, cache: Option<&Cache>) -> Result<Self, TracerError> {
        Self::load_choosing(path, cache, |_, _, _| BuildPreset::default())
    }

    /// Loads a scene through a cache, its BVH built with the preset `choose` picks from the
    /// scene's settings, lights and triangle count.
    pub fn load_choosing(
        path: impl AsRef<Path>,
        cache: Option<&Cache>,
        choose: impl FnOnce(&Settings, &[SceneLight], usize) -> BuildPreset,
    ) -> Result<Self, TracerError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| TracerError::Scene {
            path: path.to_path_buf(),
            line: 0,
            column: 0,
            key: String::new(),
            message: format!("cannot read the scene file: {e}"),
        })?;
        Self::from_text_cached(&text, path, choose, cache)
    }

    /// Resolves scene text; `path` names it in messages and anchors relative mesh paths.
    pub fn from_text(text: &str, path: &Path, preset: BuildPreset) -> Result<Self, TracerError> {
        Self::from_text_cached(text, path, |_, _, _| preset, None)
    }

    /// Resolves scene text as [`Scene::from_text`] does, through a cache, with the preset
    /// `choose` picks.
    pub fn from_text_cached(
        text: &str,
        path: &Path,
        choose: impl FnOnce(&Settings, &[SceneLight], usize) -> BuildPreset,
        mesh_cache: Option<&Cache>,
    ) -> Result<Self, TracerError> {
        let start = Instant::now();
        let file = scene_file::parse(text, path)?;
        let ctx = Ctx {
            text,
            path,
            cache: mesh_cache,
        };
        let camera = camera(&file, &ctx)?;
        let settings = settings(&file, &ctx)?;
        let ambient = finite3(&ctx, "ambient", None, "ambient", file.ambient)?;
        if ambient.min_element() < 0.0 {
            return Err(ctx.error(
                None,
                "ambient",
                "ambient",
                "expected non-negative channels".into(),
            ));
        }
        let mut materials = Vec::new();
        let mut material_names = Vec::new();
        let (mut maps, mut cache, mut warnings) = (Vec::new(), TextureCache::default(), Vec::new());
        for (name, desc) in &file.materials {
            materials.push(
                material(desc).map_err(|e| ctx.lighting(&format!("materials.{name}"), None, e))?,
            );
            material_names.push(name.clone());
            maps.push(scene_maps(name, desc, &ctx, &mut cache, &mut warnings)?);
        }
        let mut lights = Vec::new();
        for (i, desc) in file.lights.iter().enumerate() {
            let light = light(desc, i).map_err(|e| ctx.lighting("lights", Some(i), e))?;
            let light = SceneLight {
                light,
                shadows: desc.shadows,
            };
            push_light(&mut lights, light, ("lights", i), &ctx)?;
        }
        let emitters = emitters(&file, &ctx)?;
        let mut geometry = SceneGeometry::new();
        for (i, desc) in file.objects.iter().enumerate() {
            let (name, mesh, mtl) = object_mesh(desc, i, &ctx, &mut warnings)?;
            let glowing = desc.material.as_ref().and_then(|m| emitters.get(m));
            match glowing {
                Some(&ke) => {
                    let light = glowing_light(desc, &mesh, ke)
                        .map_err(|e| ctx.lighting("objects", Some(i), e))?;
                    let light = SceneLight {
                        light,
                        shadows: true,
                    };
                    push_light(&mut lights, light, ("objects", i), &ctx)?;
                }
                None => {
                    for (present, key) in [
                        (desc.samples.is_some(), "samples"),
                        (desc.illumination.is_some(), "illumination"),
                    ] {
                        if present {
                            return Err(ctx.error(
                                Some(i),
                                "objects",
                                key,
                                format!(
                                    "`{key}` applies to an object whose material is an emitter"
                                ),
                            ));
                        }
                    }
                }
            }
            let offset = materials.len() as u32;
            if desc.material.is_some() && !desc.materials.is_empty() {
                return Err(ctx.error(
                    Some(i),
                    "objects",
                    "materials",
                    "`materials` replaces some of the mesh's materials, `material` all of them: \
                     give one"
                        .into(),
                ));
            }
            let (mesh, offset) = match &desc.material {
                Some(m) => {
                    let id = material_names.iter().position(|n| n == m).ok_or_else(|| {
                        ctx.error(
                            Some(i),
                            "objects",
                            "material",
                            format!("no material named `{m}` in [materials]"),
                        )
                    })?;
                    (mesh.with_material(id as u32), 0)
                }
                None => {
                    let stand_in = stand_ins(desc, i, &mtl, &material_names, &ctx)?;
                    for m in &mtl {
                        let mat = match stand_in.get(m.name.as_str()) {
                            Some(&id) => {
                                maps.push(maps[id].clone());
                                materials[id].clone()
                            }
                            None => {
                                maps.push(
                                    mtl_maps(m, &mut cache, &mut warnings)
                                        .map_err(|e| ctx.error(Some(i), "objects", "mesh", e))?,
                                );
                                let mat = Material::from_mtl(&mtl_params(m)).map_err(|e| {
                                    ctx.error(Some(i), "objects", "mesh", mtl_error(m, &e))
                                })?;
                                if let Some(excess) = mat.over_unity() {
                                    warnings.push(over_unity_warning(m, excess));
                                }
                                mat
                            }
                        };
                        materials.push(mat);
                        material_names.push(m.name.clone());
                    }
                    (mesh, offset)
                }
            };
            geometry.add(&name, &mesh, offset);
        }
        if materials.is_empty() {
            materials.push(Material::default());
            material_names.push("default".into());
            maps.push(None);
        }
        pair_heights(&mut maps);
        let (count, bytes) = texture_bytes(&maps);
        let textures = TextureSummary {
            count,
            bytes,
            time: cache.time,
        };
        let load_time = start.elapsed();
        let preset = choose(&settings, &lights, geometry.triangles.len());
        let bvh = Bvh::build_cached(geometry, preset, mesh_cache)?;
        if let Some(c) = mesh_cache {
            warnings.extend(c.take_warnings());
        }
        let frames = TriangleFrames::default();
        if maps.iter().flatten().any(|m| m.shade()) {
            let _ = frames.0.set(frames_of(bvh.geometry()));
        }
        Ok(Scene {
            path: path.to_path_buf(),
            camera,
            settings,
            ambient,
            materials,
            material_names,
            maps,
            textures,
            lights,
            bvh,
            warnings,
            load_time,
            frames,
        })
    }

    /// Each triangle's texture frame ([`TriangleFrame`]).
    pub(crate) fn triangle_frames(&self) -> &[TriangleFrame] {
        self.frames.0.get_or_init(|| frames_of(self.bvh.geometry()))
    }

    /// Bytes held by the triangles' texture frames (none unless some material has maps that
    /// shade).
    pub fn texture_frame_bytes(&self) -> usize {
        self.frames
            .0
            .get()
            .map_or(0, |f| std::mem::size_of_val(f.as_slice()))
    }
}

/// Where a scene file's errors are located: its text and path.
pub(crate) struct Ctx<'a> {
    pub text: &'a str,
    pub path: &'a Path,
    /// Where loaded meshes and built trees are kept, if anywhere.
    pub cache: Option<&'a Cache>,
}

impl Ctx<'_> {
    /// An error at `key` of `table` (the `index`-th when it is an array of tables).
    pub fn error(
        &self,
        index: Option<usize>,
        table: &str,
        key: &str,
        message: String,
    ) -> TracerError {
        let (line, column) = scene_file::locate(self.text, table, index, key);
        let full_key = match index {
            Some(i) => format!("{table}[{i}].{key}"),
            None if table == key => key.to_string(),
            None => format!("{table}.{key}"),
        };
        TracerError::Scene {
            path: self.path.to_path_buf(),
            line,
            column,
            key: full_key,
            message,
        }
    }

    /// A lighting-crate error, located at its field's key.
    fn lighting(&self, table: &str, index: Option<usize>, e: LightingError) -> TracerError {
        let key = e.field.split('.').next().unwrap_or(&e.field).to_string();
        // The key path names the field already; `attenuation.a1` keeps its coefficient.
        let message = if e.field.contains('.') {
            e.to_string()
        } else {
            e.message
        };
        self.error(index, table, &key, message)
    }
}

fn finite3(
    ctx: &Ctx,
    table: &str,
    index: Option<usize>,
    key: &str,
    v: [f32; 3],
) -> Result<Vec3, TracerError> {
    let v = Vec3::from(v);
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx.error(
            index,
            table,
            key,
            format!("expected finite numbers, found {v}"),
        ))
    }
}

fn camera(file: &SceneFile, ctx: &Ctx) -> Result<Camera, TracerError> {
    let c = &file.camera;
    let eye = finite3(ctx, "camera", None, "eye", c.eye)?;
    let target = finite3(ctx, "camera", None, "target", c.target)?;
    let up = finite3(ctx, "camera", None, "up", c.up)?;
    if !(c.fov > 0.0 && c.fov < 180.0) {
        return Err(ctx.error(
            None,
            "camera",
            "fov",
            format!(
                "expected a vertical field of view in (0°, 180°), found {}",
                c.fov
            ),
        ));
    }
    Camera::look_at(eye, target, up, c.fov).ok_or_else(|| {
        // The key at fault: the eye on the target, a zero `up`, or `up` along the view.
        let view = target - eye;
        let (key, message) = if view.length_squared() == 0.0 {
            (
                "target",
                format!("expected a target apart from the eye, found both at {eye}"),
            )
        } else if up.length_squared() == 0.0 {
            (
                "up",
                "expected a direction, found the zero vector".to_string(),
            )
        } else {
            let along = format!("not parallel to the view direction {view}, found {up}");
            ("up", format!("expected a direction {along}"))
        };
        ctx.error(None, "camera", key, message)
    })
}

fn settings(file: &SceneFile, ctx: &Ctx) -> Result<Settings, TracerError> {
    let i = &file.image;
    let tone = i
        .tone
        .parse()
        .map_err(|m| ctx.error(None, "image", "tone", m))?;
    let background = finite3(ctx, "image", None, "background", i.background)?;
    if background.min_element() < 0.0 {
        return Err(ctx.error(
            None,
            "image",
            "background",
            format!("expected non-negative channels, found {background}"),
        ));
    }
    let s = Settings {
        width: i.width,
        height: i.height,
        spp: i.spp,
        seed: i.seed,
        background,
        exposure: i.exposure,
        tone,
        region: None,
        max_depth: i.max_depth,
        bailout: i.bailout,
        textures: i
            .textures
            .parse()
            .map_err(|m| ctx.error(None, "image", "textures", m))?,
    };
    s.validate("image.").map_err(|e| match e {
        TracerError::Setting { key, message } => {
            ctx.error(None, "image", key.trim_start_matches("image."), message)
        }
        other => other,
    })?;
    Ok(s)
}
