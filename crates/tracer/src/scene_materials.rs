//! A scene's materials from what its files say: `[materials.NAME]` tables (every lighting-crate
//! field, kr + kt checked against 1), MTL materials (the MTL conventions of
//! [`lighting::Material::from_mtl`], a bad value named by its MTL file and line, kr + kt above 1
//! a warning), and an object's `materials` table of scene materials standing in for MTL ones.

use crate::error::TracerError;
use crate::scene::Ctx;
use crate::scene_file::{MaterialDesc, ObjectDesc};
use geometry::MtlMaterial;
use glam::Vec3;
use lighting::{LightingError, Material, MtlParams};

/// A bad MTL value, at its file and line when known: the lighting model's field named by the
/// MTL statement it came from.
pub(crate) fn mtl_error(m: &MtlMaterial, e: &LightingError) -> String {
    let field = e.field.split('.').next().unwrap_or(&e.field);
    let key = match field {
        "ka" => "Ka",
        "kd" => "Kd",
        "ks" | "kr" => "Ks",
        "ke" => "Ke",
        "ns" => "Ns",
        "kt" => "d",
        "ior" => "Ni",
        other => other,
    };
    match &m.source {
        Some(src) => format!(
            "{}:{}: `{key}` of material `{}`: {}",
            src.path.display(),
            src.line_of(key),
            m.name,
            e.message
        ),
        None => format!("material `{}`: {e}", m.name),
    }
}

/// An object's `materials` table checked: each MTL material it names is the mesh's, each
/// stand-in is in `[materials]`, and `material` (which replaces them all) is not also given.
/// Gives the stand-in's index by MTL name.
pub(crate) fn stand_ins<'d>(
    desc: &'d ObjectDesc,
    i: usize,
    mtl: &[MtlMaterial],
    names: &[String],
    ctx: &Ctx,
) -> Result<std::collections::HashMap<&'d str, usize>, TracerError> {
    let mut out = std::collections::HashMap::new();
    for (from, to) in &desc.materials {
        let bad = |message: String| ctx.error(Some(i), "objects", "materials", message);
        if !mtl.iter().any(|m| &m.name == from) {
            let known: Vec<&str> = mtl.iter().map(|m| m.name.as_str()).collect();
            return Err(bad(format!(
                "the mesh has no material `{from}` (its materials: {})",
                known.join(", ")
            )));
        }
        let id = names
            .iter()
            .position(|n| n == to)
            .ok_or_else(|| bad(format!("no material named `{to}` in [materials]")))?;
        out.insert(from.as_str(), id);
    }
    Ok(out)
}

/// The warning for an MTL material that sends on more than the light reaching it (`v` in
/// channel `c`): common in exported files, so rendered as given.
pub(crate) fn over_unity_warning(m: &MtlMaterial, (c, v): (usize, f32)) -> String {
    let at = match &m.source {
        Some(src) => format!("{}:{}: ", src.path.display(), src.line_of("newmtl")),
        None => String::new(),
    };
    format!(
        "{at}material `{}`: its mirror and transmitted shares add to {v} in the {} channel \
         (above 1: the surface sends on more light than reaches it); rendered as given",
        m.name,
        ["red", "green", "blue"][c]
    )
}

/// A `[materials.NAME]` table as a material, checked.
pub(crate) fn material(d: &MaterialDesc) -> Result<Material, LightingError> {
    let base = Material::matte(d.kd.map_or(Material::default().kd, Vec3::from));
    let model = match d.specular.as_deref() {
        None | Some("blinn-phong") => lighting::SpecularModel::BlinnPhong,
        Some("phong") => lighting::SpecularModel::Phong,
        Some(other) => {
            return Err(LightingError::new(
                "specular",
                format!("expected \"blinn-phong\" or \"phong\", found \"{other}\""),
            ));
        }
    };
    Material {
        ka: d.ka.map_or(base.kd, Vec3::from),
        ks: d.ks.map_or(base.ks, Vec3::from),
        ke: d.ke.map_or(base.ke, Vec3::from),
        ns: d.ns.unwrap_or(base.ns),
        specular_model: model,
        kr: d.kr.map_or(base.kr, Vec3::from),
        kt: d.kt.map_or(base.kt, Vec3::from),
        ior: d.ior.unwrap_or(base.ior),
        fresnel: d.fresnel.unwrap_or(base.fresnel),
        ..base
    }
    .validated()
    .and_then(|m| match m.over_unity() {
        Some((c, v)) => Err(LightingError::new(
            if d.kt.is_some() { "kt" } else { "kr" },
            format!(
                "{} is {v} in the {} channel: a surface cannot send on more light than reaches \
                 it (expected at most 1)",
                if m.fresnel { "kr or kt" } else { "kr + kt" },
                ["red", "green", "blue"][c]
            ),
        )),
        None => Ok(m),
    })
}

/// The MTL statements a material is built from.
pub(crate) fn mtl_params(m: &MtlMaterial) -> MtlParams {
    let v = |c: Option<[f32; 3]>| c.map(Vec3::from);
    MtlParams {
        ka: v(m.ka),
        kd: v(m.kd),
        ks: v(m.ks),
        ke: v(m.ke),
        ns: m.ns,
        d: m.d,
        ni: m.ni,
        tf: v(m.tf),
        illum: m.illum,
    }
}
