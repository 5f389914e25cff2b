//! A scene light's shape keys (`shape`, `radius`, `normal`, `up`, `size`, `edges`, `samples`,
//! `illumination`) read into a [`lighting::Area`], and a glowing mesh's light. Each key applies
//! to some shapes only; any other is an error naming it.
//!
//! | key | shapes | default | meaning |
//! |---|---|---|---|
//! | `shape` | | none (a point) | `"sphere"`, `"disk"` or `"rect"` |
//! | `radius` | sphere, disk | required | > 0 |
//! | `normal` | disk, rect | a spot's axis | the way the disk or rect faces (non-zero) |
//! | `size` | rect | required (or `edges`) | [w, h] > 0: w across `up`, h along it |
//! | `up` | rect | [0, 1, 0] (or [0, 0, 1] when the normal is vertical) | the direction of the h edge |
//! | `edges` | rect | | two edge vectors, POV-Ray's `area_light` axes, instead of size, normal and up |
//! | `samples` | any shape | 16 | shadow rays per point and camera sample |
//! | `grid` | rect | | [n1, n2] ≥ 1: the samples on a regular grid along the edges, corners included (POV-Ray's `area_light` without `jitter`), instead of `samples` |
//! | `illumination` | any shape | `"centre"` | `"centre"`, `"shape"` or `"mean"` (see `lighting::shape`) |

use crate::scene_file::LightDesc;
use glam::Vec3;
use lighting::{Area, Illumination, LightingError, Shape};

/// The default number of samples of a shaped light.
pub const DEFAULT_LIGHT_SAMPLES: u32 = 16;

/// An error at `key`.
fn err(key: &str, message: impl Into<String>) -> LightingError {
    LightingError::new(key, message)
}

/// The illumination mode a key names.
pub(crate) fn illumination(v: Option<&str>) -> Result<Illumination, LightingError> {
    match v {
        None | Some("centre") | Some("center") => Ok(Illumination::Centre),
        Some("shape") => Ok(Illumination::Shape),
        Some("mean") => Ok(Illumination::Mean),
        Some(other) => Err(err(
            "illumination",
            format!("expected \"centre\", \"shape\" or \"mean\", found \"{other}\""),
        )),
    }
}

/// The light's area from its keys, `None` without `shape`; `axis` is a spot's axis (the
/// default normal of a disk or rect).
pub(crate) fn area(d: &LightDesc, axis: Option<Vec3>) -> Result<Option<Area>, LightingError> {
    let keys = [
        (d.radius.is_some(), "radius"),
        (d.normal.is_some(), "normal"),
        (d.up.is_some(), "up"),
        (d.size.is_some(), "size"),
        (d.edges.is_some(), "edges"),
        (d.grid.is_some(), "grid"),
        (d.samples.is_some(), "samples"),
        (d.illumination.is_some(), "illumination"),
    ];
    let Some(kind) = d.shape.as_deref() else {
        if let Some((_, key)) = keys.iter().find(|(present, _)| *present) {
            return Err(err(
                key,
                format!(
                    "`{key}` applies to a light with a `shape` (\"sphere\", \"disk\" or \"rect\")"
                ),
            ));
        }
        return Ok(None);
    };
    let allowed: &[&str] = match kind {
        "sphere" => &["radius"],
        "disk" => &["radius", "normal"],
        "rect" => &["normal", "up", "size", "edges", "grid"],
        other => {
            return Err(err(
                "shape",
                format!("expected \"sphere\", \"disk\" or \"rect\", found \"{other}\""),
            ));
        }
    };
    for (present, key) in keys.iter().take(6) {
        if *present && !allowed.contains(key) {
            return Err(err(
                key,
                format!("`{key}` does not apply to a {kind} light"),
            ));
        }
    }
    let radius = || {
        d.radius
            .ok_or_else(|| err("radius", format!("a {kind} light needs `radius`")))
    };
    let normal = || {
        d.normal.map(Vec3::from).or(axis).ok_or_else(|| {
            err(
                "normal",
                format!("a {kind} light needs `normal` (or a spot's axis)"),
            )
        })
    };
    let shape = match kind {
        "sphere" => Shape::Sphere { radius: radius()? },
        "disk" => Shape::Disk {
            radius: radius()?,
            normal: normal()?,
        },
        _ => Shape::Rect {
            edges: rect_edges(d, normal)?,
        },
    };
    // A grid's points are its samples (`Area::validated` checks the grid itself).
    let samples = match (d.grid, d.samples) {
        (Some(_), Some(_)) => {
            return Err(err(
                "samples",
                "give a rect either `grid` or `samples`, not both",
            ));
        }
        (Some([n1, n2]), None) => n1.saturating_mul(n2),
        (None, samples) => samples.unwrap_or(DEFAULT_LIGHT_SAMPLES),
    };
    let area = Area {
        shape,
        samples,
        illumination: illumination(d.illumination.as_deref())?,
        grid: d.grid,
    };
    area.validated().map(Some)
}

/// A rect's edges: `edges` as given, or w across and h along `up` (made perpendicular to the
/// normal).
fn rect_edges(
    d: &LightDesc,
    normal: impl Fn() -> Result<Vec3, LightingError>,
) -> Result<[Vec3; 2], LightingError> {
    if let Some([a, b]) = d.edges {
        for (present, key) in [
            (d.size.is_some(), "size"),
            (d.normal.is_some(), "normal"),
            (d.up.is_some(), "up"),
        ] {
            if present {
                return Err(err(
                    key,
                    format!("give a rect either `edges` or `{key}`, not both"),
                ));
            }
        }
        return Ok([Vec3::from(a), Vec3::from(b)]);
    }
    let [w, h] = d
        .size
        .ok_or_else(|| err("size", "a rect light needs `size = [w, h]` (or `edges`)"))?;
    if !(w.is_finite() && w > 0.0 && h.is_finite() && h > 0.0) {
        return Err(err("size", format!("expected sizes > 0, found [{w}, {h}]")));
    }
    let n = normal()?
        .try_normalize()
        .ok_or_else(|| err("normal", "expected a non-zero normal"))?;
    let up = match d.up {
        Some(u) => Vec3::from(u),
        None if n.y.abs() > 0.9 => Vec3::Z,
        None => Vec3::Y,
    };
    let along = (up - n * up.dot(n))
        .try_normalize()
        .ok_or_else(|| err("up", "expected an `up` that is not parallel to the normal"))?;
    let across = along.cross(n);
    Ok([across * w, along * h])
}
