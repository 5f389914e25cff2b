//! A scene file's objects as meshes: an OBJ file loaded (with its MTL materials) or a generated
//! shape, shaded smooth or flat, then placed by its transform (scale, then rotations about x,
//! y and z in degrees, then translation). Each bad key is an error naming the object and key.

use crate::error::TracerError;
use crate::scene::Ctx;
use crate::scene_file::ObjectDesc;
use geometry::{Mesh, MtlMaterial, Transform, primitives};
use glam::Vec3;
use std::path::Path;

/// Builds an object's mesh (loaded or generated, then placed) and its MTL materials.
pub(crate) fn object_mesh(
    d: &ObjectDesc,
    i: usize,
    ctx: &Ctx,
    warnings: &mut Vec<String>,
) -> Result<(String, Mesh, Vec<MtlMaterial>), TracerError> {
    let err = |key: &str, message: String| ctx.error(Some(i), "objects", key, message);
    let (name, mesh, mtl) = match (&d.mesh, &d.shape) {
        (Some(file), None) => {
            for (present, key) in d.shape_keys() {
                if present {
                    return Err(err(
                        key,
                        format!("`{key}` applies to generated shapes, not to a mesh file"),
                    ));
                }
            }
            let full = ctx.path.parent().unwrap_or(Path::new(".")).join(file);
            // A mesh shaded flat is loaded without vertex normals: they would be dropped.
            let smooth = d.shading.as_deref() != Some("flat");
            let obj = geometry::load_mesh_for(&full, ctx.cache, smooth)
                .map_err(|e| err("mesh", e.to_string()))?;
            warnings.extend(obj.warnings);
            let name = Path::new(file)
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or(file)
                .to_string();
            (name, obj.mesh, obj.materials)
        }
        (None, Some(shape)) => (
            shape.clone(),
            shape_mesh(d, shape).map_err(|(k, m)| err(k, m))?,
            vec![MtlMaterial::fallback()],
        ),
        (Some(_), Some(_)) => {
            return Err(err(
                "shape",
                "give either `mesh` or `shape`, not both".into(),
            ));
        }
        (None, None) => {
            return Err(err(
                "mesh",
                "an object needs `mesh` (an OBJ file) or `shape`".into(),
            ));
        }
    };
    let transform = transform(d).map_err(|(k, m)| err(k, m))?;
    let mesh = match d.shading.as_deref() {
        None | Some("smooth") => mesh,
        Some("flat") => mesh.with_flat_shading(),
        Some(other) => {
            return Err(err(
                "shading",
                format!("expected \"smooth\" or \"flat\", found \"{other}\""),
            ));
        }
    };
    Ok((
        d.name.clone().unwrap_or(name),
        mesh.transformed(&transform),
        mtl,
    ))
}

type KeyError = (&'static str, String);

/// A number or [x, y, z] as a vector.
fn scalar_or_vec3(v: &toml::Value, key: &'static str) -> Result<Vec3, KeyError> {
    let num = |v: &toml::Value| {
        v.as_float()
            .or_else(|| v.as_integer().map(|i| i as f64))
            .map(|f| f as f32)
    };
    let out = match v {
        toml::Value::Array(a) if a.len() == 3 => {
            let c: Option<Vec<f32>> = a.iter().map(num).collect();
            c.map(|c| Vec3::from_slice(&c))
        }
        other => num(other).map(Vec3::splat),
    };
    match out {
        Some(v) if v.is_finite() && v.min_element() > 0.0 => Ok(v),
        _ => Err((
            key,
            format!("expected a positive number or [x, y, z] of positive numbers, found {v}"),
        )),
    }
}

fn shape_mesh(d: &ObjectDesc, shape: &str) -> Result<Mesh, KeyError> {
    let allowed: &[&str] = match shape {
        "plane" | "quad" | "box" => &["size"],
        "cylinder" => &["radius", "height", "segments"],
        "sphere" | "uv-sphere" => &["radius", "subdivisions"],
        other => {
            return Err((
                "shape",
                format!(
                    "unknown shape \"{other}\": expected plane, quad, box, cylinder, sphere or uv-sphere"
                ),
            ));
        }
    };
    for (present, key) in d.shape_keys() {
        if present && !allowed.contains(&key) {
            return Err((
                key,
                format!(
                    "`{key}` does not apply to shape \"{shape}\" (it takes {})",
                    allowed.join(", ")
                ),
            ));
        }
    }
    let positive = |v: Option<f32>, default: f32, key: &'static str| match v {
        None => Ok(default),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err((key, format!("expected a positive number, found {x}"))),
    };
    let size = d
        .size
        .as_ref()
        .map(|s| scalar_or_vec3(s, "size"))
        .transpose()?;
    let subdivisions = d.subdivisions.unwrap_or(3);
    if subdivisions > 8 {
        return Err((
            "subdivisions",
            format!("expected a level from 0 to 8, found {subdivisions}"),
        ));
    }
    Ok(match shape {
        "plane" => primitives::plane(size.map_or(10.0, |s| s.x)),
        "quad" => {
            let s = size.unwrap_or(Vec3::ONE);
            primitives::quad(s.x, s.z)
        }
        "box" => primitives::cuboid(size.unwrap_or(Vec3::ONE)),
        "cylinder" => {
            let segments = d.segments.unwrap_or(64);
            if !(3..=65_536).contains(&segments) {
                return Err((
                    "segments",
                    format!("expected 3 to 65536 sides, found {segments}"),
                ));
            }
            primitives::cylinder(
                positive(d.radius, 0.5, "radius")?,
                positive(d.height, 1.0, "height")?,
                segments,
            )
        }
        "sphere" => primitives::icosphere(positive(d.radius, 1.0, "radius")?, subdivisions),
        _ => primitives::uv_sphere(positive(d.radius, 1.0, "radius")?, subdivisions + 2),
    })
}

fn transform(d: &ObjectDesc) -> Result<Transform, KeyError> {
    let check = |v: Option<[f32; 3]>, key: &'static str, default: Vec3| {
        let v = v.map_or(default, Vec3::from);
        if v.is_finite() {
            Ok(v)
        } else {
            Err((key, format!("expected finite numbers, found {v}")))
        }
    };
    Ok(Transform {
        translate: check(d.translate, "translate", Vec3::ZERO)?,
        rotate_degrees: check(d.rotate, "rotate", Vec3::ZERO)?,
        scale: d
            .scale
            .as_ref()
            .map(|s| scalar_or_vec3(s, "scale"))
            .transpose()?
            .unwrap_or(Vec3::ONE),
    })
}
