//! A scene file's lights resolved: each `[[lights]]` table into a [`Light`] (its kind's keys,
//! then its shape's, [`crate::light_shape_keys`]), each glowing object (a material with
//! `emitter = true`) into an area light over its placed triangles, and every light's name kept
//! unique, since the name is its layer.

use crate::error::TracerError;
use crate::light_shape_keys;
use crate::scene::{Ctx, SceneLight};
use crate::scene_file::{LightDesc, ObjectDesc, SceneFile};
use glam::Vec3;
use lighting::{Area, Light, LightingError, RadialAttenuation, Shape, SpotFalloff, Triangles};

/// Adds a light to the scene's, refusing a name already taken (by a `[[lights]]` table or a
/// glowing object): the name is the light's layer. `(table, i)` is where it was given.
pub(crate) fn push_light(
    lights: &mut Vec<SceneLight>,
    light: SceneLight,
    (table, i): (&str, usize),
    ctx: &Ctx,
) -> Result<(), TracerError> {
    if lights.iter().any(|l| l.light.name == light.light.name) {
        return Err(ctx.error(
            Some(i),
            table,
            "name",
            format!(
                "a light is already named `{}`: names must be unique",
                light.light.name
            ),
        ));
    }
    lights.push(light);
    Ok(())
}

/// The emitter materials (`emitter = true`) by name, with their ke; an emitter without ke is
/// an error.
pub(crate) fn emitters(
    file: &SceneFile,
    ctx: &Ctx,
) -> Result<std::collections::HashMap<String, Vec3>, TracerError> {
    let mut out = std::collections::HashMap::new();
    for (name, d) in &file.materials {
        if d.emitter != Some(true) {
            continue;
        }
        let ke = Vec3::from(d.ke.unwrap_or([0.0; 3]));
        if ke.max_element() <= 0.0 {
            return Err(ctx.error(
                None,
                &format!("materials.{name}"),
                "emitter",
                "an emitter needs `ke` > 0 in some channel: its light's colour".into(),
            ));
        }
        out.insert(name.clone(), ke);
    }
    Ok(out)
}

/// The light of a glowing object: its placed triangles, sampled by area, of colour ke, named
/// by the object.
pub(crate) fn glowing_light(
    d: &ObjectDesc,
    mesh: &geometry::Mesh,
    ke: Vec3,
) -> Result<Light, LightingError> {
    let name = d.name.clone().ok_or_else(|| {
        LightingError::new(
            "name",
            "a glowing object needs `name`: it names its light's layer",
        )
    })?;
    let corners: Vec<[Vec3; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| mesh.positions[v as usize]))
        .collect();
    let triangles = Triangles::new(corners)?;
    let centre = triangles.centre();
    Light::point(&name, centre, ke, RadialAttenuation::NONE)?.with_area(Area {
        shape: Shape::Triangles(std::sync::Arc::new(triangles)),
        samples: d.samples.unwrap_or(light_shape_keys::DEFAULT_LIGHT_SAMPLES),
        illumination: light_shape_keys::illumination(d.illumination.as_deref())?,
        grid: None,
    })
}

/// A scene light: its kind's keys, then its shape's ([`crate::light_shape_keys`]).
pub(crate) fn light(d: &LightDesc, index: usize) -> Result<Light, LightingError> {
    let light = base_light(d, index)?;
    let axis = match &light.kind {
        lighting::LightKind::Spot { axis, .. } => Some(*axis),
        _ => None,
    };
    match light_shape_keys::area(d, axis)? {
        Some(area) => light.with_area(area),
        None => Ok(light),
    }
}

/// A scene light without its shape.
fn base_light(d: &LightDesc, index: usize) -> Result<Light, LightingError> {
    let name = d.name.clone().unwrap_or_else(|| format!("light{index}"));
    let color = Vec3::from(d.color);
    let need = |v: Option<[f32; 3]>, key: &str| {
        v.map(Vec3::from)
            .ok_or_else(|| LightingError::new(key, format!("a {} light needs `{key}`", d.kind)))
    };
    let attenuation = || {
        let [a0, a1, a2] = d.attenuation.unwrap_or([1.0, 0.0, 0.0]);
        RadialAttenuation::new(a0, a1, a2)
    };
    let reject = |present: bool, key: &str| {
        if present {
            Err(LightingError::new(
                key,
                format!("`{key}` does not apply to a {} light", d.kind),
            ))
        } else {
            Ok(())
        }
    };
    let spot_keys = [
        (d.axis.is_some(), "axis"),
        (d.cutoff.is_some(), "cutoff"),
        (d.exponent.is_some(), "exponent"),
        (d.falloff.is_some(), "falloff"),
        (d.inner_cutoff.is_some(), "inner_cutoff"),
    ];
    match d.kind.as_str() {
        "point" => {
            reject(d.direction.is_some(), "direction")?;
            for (present, key) in spot_keys {
                reject(present, key)?;
            }
            Light::point(&name, need(d.position, "position")?, color, attenuation()?)
        }
        "directional" => {
            reject(d.position.is_some(), "position")?;
            reject(d.attenuation.is_some(), "attenuation")?;
            for (present, key) in spot_keys {
                reject(present, key)?;
            }
            Light::directional(&name, need(d.direction, "direction")?, color)
        }
        "spot" => {
            reject(d.direction.is_some(), "direction")?;
            let cutoff = d.cutoff.ok_or_else(|| {
                LightingError::new("cutoff", "a spot light needs `cutoff` (degrees)")
            })?;
            let spot = Light::spot(
                &name,
                need(d.position, "position")?,
                need(d.axis, "axis")?,
                cutoff,
                d.exponent.unwrap_or(1.0),
                color,
                attenuation()?,
            )?;
            match d.falloff.as_deref() {
                None | Some("textbook") => {
                    reject(d.inner_cutoff.is_some(), "inner_cutoff")?;
                    Ok(spot)
                }
                Some(kind @ ("smooth" | "smoothstep")) => {
                    let inner = d.inner_cutoff.ok_or_else(|| {
                        LightingError::new(
                            "inner_cutoff",
                            format!("a {kind} falloff needs `inner_cutoff` (degrees)"),
                        )
                    })?;
                    if kind == "smooth" {
                        reject(d.exponent.is_some(), "exponent")?;
                        spot.with_falloff(SpotFalloff::Smooth {
                            inner_degrees: inner,
                        })
                    } else {
                        spot.with_falloff(SpotFalloff::Smoothstep {
                            exponent: d.exponent.unwrap_or(1.0),
                            inner_degrees: inner,
                        })
                    }
                }
                Some(other) => Err(LightingError::new(
                    "falloff",
                    format!(
                        "expected \"textbook\", \"smooth\" or \"smoothstep\", found \"{other}\""
                    ),
                )),
            }
        }
        other => Err(LightingError::new(
            "type",
            format!("expected \"point\", \"directional\" or \"spot\", found \"{other}\""),
        )),
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;
    use geometry::BuildPreset;
    use std::path::Path;

    const BASE: &str = "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n\
        [[lights]]\ntype = \"point\"\nname = \"lamp\"\nposition = [0, 2, 0]\n";

    #[test]
    fn a_light_name_given_twice_is_refused_where_the_second_stands() {
        let second = "[[lights]]\ntype = \"point\"\nname = \"lamp\"\nposition = [1, 2, 0]\n";
        let glowing = "[materials.glow]\nke = [1, 1, 1]\nemitter = true\n\
            [[objects]]\nname = \"lamp\"\nshape = \"quad\"\nmaterial = \"glow\"\n";
        for (extra, key) in [(second, "lights[1].name"), (glowing, "objects[0].name")] {
            let text = format!("{BASE}{extra}");
            let e = Scene::from_text(&text, Path::new("s.toml"), BuildPreset::Fastest)
                .err()
                .expect("refused")
                .to_string();
            assert!(e.contains(key) && e.contains("already named `lamp`"), "{e}");
        }
        let other = BASE.replace("\"lamp\"", "\"sun\"");
        let text = format!("{other}{glowing}");
        assert!(Scene::from_text(&text, Path::new("s.toml"), BuildPreset::Fastest).is_ok());
    }
}
