//! A scene's texture maps bound to its materials, from MTL map statements (`map_Kd`, `bump`, …
//! with their options) and from `[materials.NAME]` keys (`kd_map`, `bump_map`, `uv_scale`, …,
//! paths relative to the scene file). Every image is loaded once ([`TextureCache`]). A map
//! whose file is missing is a warning and the material keeps its constant (as Blender does); an
//! unreadable or corrupt one, or a malformed statement, is an error naming the MTL file and
//! line, or the scene key.

use crate::error::TracerError;
use crate::scene::Ctx;
use crate::scene_file::{MaterialDesc, UvScale};
use crate::texture::Wrap;
use crate::texture_load::{Encoding, TextureCache};
use crate::texture_maps::{MapRef, MaterialMaps};
use geometry::{MtlMaterial, TextureRef};
use glam::Vec2;
use std::sync::Arc;

/// The maps of an MTL material (`None` when it has none), loading what they name.
pub(crate) fn mtl_maps(
    m: &MtlMaterial,
    cache: &mut TextureCache,
    warnings: &mut Vec<String>,
) -> Result<Option<Arc<MaterialMaps>>, String> {
    let at = |keyword: &str| match &m.source {
        Some(src) => {
            let synonyms: &[&str] = match keyword {
                "bump" => &["bump", "map_Bump"],
                "norm" => &["norm", "map_Kn"],
                k => &[k],
            };
            let line = src.line_of_any(synonyms);
            let path = src.path.display();
            format!("{path}:{line}: `{keyword}` of material `{}`", m.name)
        }
        None => format!("`{keyword}` of material `{}`", m.name),
    };
    let mut maps = MaterialMaps {
        bump_scale: 1.0,
        ka_follows_kd: m.ka.is_none() && m.maps.ka.is_none(),
        ..MaterialMaps::default()
    };
    let slots = [
        ("map_Ka", &m.maps.ka, Encoding::Srgb, &mut maps.ka),
        ("map_Kd", &m.maps.kd, Encoding::Srgb, &mut maps.kd),
        ("map_Ks", &m.maps.ks, Encoding::Srgb, &mut maps.ks),
        ("map_Ke", &m.maps.ke, Encoding::Srgb, &mut maps.ke),
        ("map_Ns", &m.maps.ns, Encoding::Linear, &mut maps.ns),
        ("map_d", &m.maps.d, Encoding::Linear, &mut maps.alpha),
        ("bump", &m.maps.bump, Encoding::Height, &mut maps.bump),
        ("norm", &m.maps.normal, Encoding::Linear, &mut maps.normal),
    ];
    let mut any = false;
    for (keyword, statement, encoding, slot) in slots {
        let Some(statement) = statement else { continue };
        let r: &TextureRef = statement
            .as_ref()
            .map_err(|e| format!("{}: {e}", at(keyword)))?;
        let place = at(keyword);
        let loaded = cache.load_or_warn(&r.path, &r.folder, encoding, &place, warnings);
        if let Some(texture) = loaded.map_err(|e| format!("{place}: {e}"))? {
            *slot = Some(MapRef {
                texture,
                scale: Vec2::from(r.scale),
                offset: Vec2::from(r.offset),
                wrap: if r.clamp { Wrap::Clamp } else { Wrap::Repeat },
            });
            any = true;
            if keyword == "bump" {
                maps.bump_scale = r.bump_multiplier;
            }
        }
    }
    Ok(any.then(|| Arc::new(maps)))
}

/// The maps of scene material `name` (`None` when it has none).
pub(crate) fn scene_maps(
    name: &str,
    d: &MaterialDesc,
    ctx: &Ctx,
    cache: &mut TextureCache,
    warnings: &mut Vec<String>,
) -> Result<Option<Arc<MaterialMaps>>, TracerError> {
    let table = format!("materials.{name}");
    let error = |key: &str, m: String| ctx.error(None, &table, key, m);
    let scale = match &d.uv_scale {
        None => Vec2::ONE,
        Some(UvScale::One(s)) => Vec2::splat(*s),
        Some(UvScale::Each(v)) => match v[..] {
            [u, v] => Vec2::new(u, v),
            _ => {
                return Err(error(
                    "uv_scale",
                    "expected one number or two, [u, v]".into(),
                ));
            }
        },
    };
    if !scale.is_finite() || scale.x == 0.0 || scale.y == 0.0 {
        return Err(error(
            "uv_scale",
            format!("expected finite non-zero numbers, found {scale}"),
        ));
    }
    let wrap = match d.wrap.as_deref() {
        None | Some("repeat") => Wrap::Repeat,
        Some("clamp") => Wrap::Clamp,
        Some(other) => {
            let m = format!("expected \"repeat\" or \"clamp\", found \"{other}\"");
            return Err(error("wrap", m));
        }
    };
    let bump_scale = d.bump_scale.unwrap_or(1.0);
    if !bump_scale.is_finite() {
        return Err(error(
            "bump_scale",
            format!("expected a finite number, found {bump_scale}"),
        ));
    }
    let mut maps = MaterialMaps {
        bump_scale,
        ka_follows_kd: d.ka.is_none(),
        ..MaterialMaps::default()
    };
    let dir = ctx.path.parent().unwrap_or(std::path::Path::new(""));
    let slots = [
        ("kd_map", &d.kd_map, Encoding::Srgb, &mut maps.kd),
        ("ks_map", &d.ks_map, Encoding::Srgb, &mut maps.ks),
        ("ke_map", &d.ke_map, Encoding::Srgb, &mut maps.ke),
        ("alpha_map", &d.alpha_map, Encoding::Linear, &mut maps.alpha),
        ("bump_map", &d.bump_map, Encoding::Height, &mut maps.bump),
        (
            "normal_map",
            &d.normal_map,
            Encoding::Linear,
            &mut maps.normal,
        ),
    ];
    let mut any = false;
    for (key, file, encoding, slot) in slots {
        let Some(file) = file else { continue };
        if file.trim().is_empty() {
            let m = "expected an image file's path, found an empty string".into();
            return Err(error(key, m));
        }
        let place = format!("{}: `{table}.{key}`", ctx.path.display());
        // Windows' separators read as `/`, as in MTL files.
        let path = dir.join(file.replace('\\', "/"));
        let loaded = cache.load_or_warn(&path, dir, encoding, &place, warnings);
        if let Some(texture) = loaded.map_err(|e| error(key, e))? {
            *slot = Some(MapRef {
                texture,
                scale,
                offset: Vec2::ZERO,
                wrap,
            });
            any = true;
        }
    }
    let named = [
        &d.kd_map,
        &d.ks_map,
        &d.ke_map,
        &d.alpha_map,
        &d.bump_map,
        &d.normal_map,
    ];
    let modifiers = [
        (d.uv_scale.is_some(), "uv_scale"),
        (d.bump_scale.is_some(), "bump_scale"),
        (d.wrap.is_some(), "wrap"),
    ];
    if let Some(&(_, key)) = modifiers
        .iter()
        .find(|m| m.0)
        .filter(|_| named.iter().all(|m| m.is_none()))
    {
        return Err(error(
            key,
            "applies to a material with a texture map".into(),
        ));
    }
    Ok(any.then(|| Arc::new(maps)))
}
