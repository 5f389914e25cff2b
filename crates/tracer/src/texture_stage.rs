//! The texture stage, between a batch's closest hits and their shading: each hit's ray cone
//! width, w = w₀ + γ·t (w₀ the cone's width where its ray began, γ the camera's pixel spread,
//! [`crate::Camera::pixel_spread`]; mirror and glass bounces pass their hit's width on with the
//! same spread, as for flat surfaces), and, at hits on textured materials, the material's maps
//! read at that footprint ([`crate::texture_maps`]): the lane's ka, kd, ks, ke and ns, and its
//! shading normal bumped. One hit at a time, by the same function the one-ray oracle calls, so
//! both give the same bits. Cut-outs are decided earlier, during traversal ([`in_hole`]).

use crate::batch::RayBatch;
use crate::scene::Scene;
use crate::settings::TextureMode;
use crate::texture_maps::{Lookup, Textured, textured};
use crate::tile::{Frame, Tile};
use geometry::{Candidate, PACKET};
use glam::{Vec2, Vec3};
use lanes::lanes;

/// The textured lanes of a batch's hits and their material values after the maps.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TexturedLanes {
    /// The lanes whose values are here (the others take their material's).
    pub mask: u32,
    /// ka, ke, kd and ks (the order the shading stage gathers them in), one row per channel.
    pub colours: [[[f32; PACKET]; 3]; 4],
    /// ns.
    pub ns: [f32; PACKET],
}

impl TexturedLanes {
    /// No textured lanes.
    pub const NONE: TexturedLanes = TexturedLanes {
        mask: 0,
        colours: [[[0.0; PACKET]; 3]; 4],
        ns: [0.0; PACKET],
    };
}

/// A hit as the texture stage reads it.
pub(crate) struct TextureHit {
    pub material: u32,
    pub triangle: u32,
    pub barycentrics: Vec2,
    pub cone_width: f32,
    pub direction: Vec3,
    pub geometric: Vec3,
    pub shading: Vec3,
}

/// The material values and shading normal at a hit after its material's maps; `None` where it
/// has none that shade (or textures are off).
pub(crate) fn texture_hit(scene: &Scene, mode: TextureMode, h: &TextureHit) -> Option<Textured> {
    if mode == TextureMode::Off {
        return None;
    }
    let maps = scene.maps[h.material as usize].as_deref()?;
    if !maps.shade() {
        return None;
    }
    let at = Lookup {
        frame: scene.bvh.geometry().uv_frame(h.triangle, h.barycentrics),
        cone_width: h.cone_width,
        direction: h.direction,
        geometric: h.geometric,
        shading: h.shading,
    };
    Some(textured(
        maps,
        &scene.materials[h.material as usize],
        &at,
        mode,
    ))
}

/// True when the candidate lies in a hole of its material's cut-out map (textures on).
pub(crate) fn in_hole(scene: &Scene, mode: TextureMode, c: &Candidate) -> bool {
    if mode == TextureMode::Off {
        return false;
    }
    match scene.maps[c.material as usize].as_deref() {
        Some(maps) if maps.alpha.is_some() => {
            !maps.present(scene.bvh.geometry().uv_at(c.triangle, c.barycentrics))
        }
        _ => false,
    }
}

/// Whether some material of `scene` has a cut-out map that `mode` reads.
pub(crate) fn has_cutouts(scene: &Scene, mode: TextureMode) -> bool {
    mode != TextureMode::Off && scene.maps.iter().flatten().any(|m| m.alpha.is_some())
}

/// Whether some material of `scene` has maps that shade and `mode` reads.
pub(crate) fn has_shading_maps(scene: &Scene, mode: TextureMode) -> bool {
    mode != TextureMode::Off && scene.maps.iter().flatten().any(|m| m.shade())
}

impl Tile {
    /// The texture stage of a batch whose closest hits are in: each hit's cone width, and the
    /// textured lanes' values and bumped normals (the module's rules).
    pub(crate) fn texture(&mut self, frame: &Frame, batch: &RayBatch) {
        let hits = &mut self.hits;
        for k in lanes(hits.found) {
            self.cone_at_hit[k] = batch.cone[k] + frame.spread * hits.t[k];
        }
        self.textured.mask = 0;
        if !frame.textured {
            return;
        }
        let mode = frame.options.settings.textures;
        let row = |r: &[[f32; PACKET]; 3], k: usize| Vec3::new(r[0][k], r[1][k], r[2][k]);
        for k in lanes(hits.found) {
            let h = TextureHit {
                material: hits.material[k],
                triangle: hits.triangle[k],
                barycentrics: Vec2::new(hits.barycentrics[0][k], hits.barycentrics[1][k]),
                cone_width: self.cone_at_hit[k],
                direction: row(&batch.rays.directions, k),
                geometric: row(&hits.geometric_normal, k),
                shading: row(&hits.shading_normal, k),
            };
            let Some(t) = texture_hit(frame.scene, mode, &h) else {
                continue;
            };
            let out = &mut self.textured;
            out.mask |= 1 << k;
            for (rows, v) in out.colours.iter_mut().zip([t.ka, t.ke, t.kd, t.ks]) {
                (rows[0][k], rows[1][k], rows[2][k]) = (v.x, v.y, v.z);
            }
            out.ns[k] = t.ns;
            let n = &mut hits.shading_normal;
            (n[0][k], n[1][k], n[2][k]) = (t.normal.x, t.normal.y, t.normal.z);
        }
    }
}
