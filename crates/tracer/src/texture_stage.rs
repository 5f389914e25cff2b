//! The texture stage, between a batch's closest hits and their shading: each hit's ray cone
//! width, w = w₀ + γ·t (w₀ the cone's width where its ray began, γ the camera's pixel spread,
//! [`crate::Camera::pixel_spread`]; mirror and glass bounces pass their hit's width on with the
//! same spread, as for flat surfaces), and, at hits on textured materials, the material's maps
//! read at that footprint ([`crate::texture_maps`]): the lane's ka, kd, ks, ke and ns, and its
//! shading normal bumped. The lanes of one material are worked out together, sixteen at once
//! (their triangles' texture frames, [`geometry::UvFrame`]'s formulas, then each map); the
//! one-ray oracle calls the same function with one lane, so both give the same bits. Cut-outs
//! are decided earlier, during traversal ([`in_hole`]).

use crate::batch::RayBatch;
use crate::scene::Scene;
use crate::settings::TextureMode;
#[cfg(test)]
use crate::texture_maps::Textured;
use crate::texture_maps::{LaneLookup, textured16};
use crate::tile::{Frame, Tile};
use crate::triangle_frames::frame_rows;
use geometry::{Candidate, PACKET};
#[cfg(test)]
use glam::{Vec2, Vec3};
use lanes::{V3, lane_mask, v3};
use wide::f32x16;

/// Sixteen rows of floats, one per axis.
type Rows3 = [[f32; PACKET]; 3];

/// The textured lanes of a batch's hits and their material values after the maps.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TexturedLanes {
    /// The lanes whose values are here (the others take their material's).
    pub mask: u32,
    /// ka, ke, kd and ks (the order the shading stage gathers them in), one row per channel.
    pub colours: [Rows3; 4],
    /// ns.
    pub ns: [f32; PACKET],
    /// The shading normals, bumped where a bump map says (meaningful only when `mask` is not 0).
    pub normal: Rows3,
}

impl TexturedLanes {
    /// No textured lanes.
    pub const NONE: TexturedLanes = TexturedLanes {
        mask: 0,
        colours: [[[0.0; PACKET]; 3]; 4],
        ns: [0.0; PACKET],
        normal: [[0.0; PACKET]; 3],
    };
}

/// Sixteen hits as the texture stage reads them (lanes of `found`).
pub(crate) struct TextureHits<'a> {
    pub found: u32,
    pub material: &'a [u32; PACKET],
    pub triangle: &'a [u32; PACKET],
    pub barycentrics: &'a [[f32; PACKET]; 2],
    /// The ray cone's width at the hit.
    pub cone: &'a [f32; PACKET],
    pub direction: &'a Rows3,
    pub geometric: &'a Rows3,
    pub shading: &'a Rows3,
}

/// The texture frames of the lanes of `mask` (their triangles' [`TriangleFrame`]s), their
/// (u, v) interpolated, and their footprints' widths in (u, v) units (the cone's width over
/// |N_g·D|, times the triangle's (u, v) units per unit of length).
pub(crate) fn lookups(scene: &Scene, h: &TextureHits, mask: u32) -> LaneLookup {
    let rows = frame_rows(scene.triangle_frames(), h.triangle, mask);
    let [t0, t1, t2] = [0, 1, 2].map(|c| [rows[2 * c], rows[2 * c + 1]]);
    let (u, v) = ([rows[6], rows[7], rows[8]], [rows[9], rows[10], rows[11]]);
    let per_length = rows[12];
    let (b1, b2) = (
        f32x16::new(h.barycentrics[0]),
        f32x16::new(h.barycentrics[1]),
    );
    let w0 = f32x16::ONE - b1 - b2;
    let uv = std::array::from_fn(|a| t0[a] * w0 + t1[a] * b1 + t2[a] * b2);
    let geometric = v3::rows(h.geometric);
    let cos = v3::dot(&geometric, &v3::rows(h.direction))
        .abs()
        .max(f32x16::splat(1e-4));
    LaneLookup {
        uv,
        width: f32x16::new(*h.cone) / cos * per_length,
        shading: v3::rows(h.shading),
        dpdu: u,
        dpdv: v,
    }
}

/// The texture stage's values for the lanes of `h` on materials with maps that shade, into
/// `out` (its normals, where some lane is textured, the hits' own in the other lanes).
pub(crate) fn texture_lanes(
    scene: &Scene,
    mode: TextureMode,
    h: &TextureHits,
    out: &mut TexturedLanes,
) {
    out.mask = 0;
    if mode == TextureMode::Off {
        return;
    }
    let shades = |id: u32| scene.maps[id as usize].as_ref().is_some_and(|m| m.shade());
    // The found lanes by material, one comparison of all sixteen a material (neighbouring
    // lanes mostly share one).
    let materials = wide::u32x16::new(*h.material);
    let mut todo = h.found;
    // The lookups (frames, uv, footprints) of every lane still to come, worked out at the
    // first material with maps and read by each one after it (a lane's values do not depend
    // on the mask it was worked out under).
    let mut at: Option<LaneLookup> = None;
    while todo != 0 {
        let id = h.material[todo.trailing_zeros() as usize];
        let same = materials.simd_eq(wide::u32x16::splat(id)).to_bitmask() & todo;
        todo &= !same;
        if !shades(id) {
            continue;
        }
        let maps = scene.maps[id as usize]
            .as_deref()
            .expect("a material with maps");
        let at = at.get_or_insert_with(|| lookups(scene, h, same | todo));
        let t = textured16(maps, &scene.materials[id as usize], at, mode, same);
        let on = lane_mask(same);
        // The first material's values go in whole (the lanes outside `out.mask` are never
        // read), later ones by lane: plain stores for the common batch of one material, where
        // a select with the stored rows compiles to masked stores, slow on some CPUs.
        let first = out.mask == 0;
        let put = |rows: &mut Rows3, v: &V3<f32x16>| {
            *rows = if first {
                v3::arrays(v)
            } else {
                v3::arrays(&v3::select(on, v, &v3::rows(rows)))
            }
        };
        for (rows, v) in out.colours.iter_mut().zip([&t.ka, &t.ke, &t.kd, &t.ks]) {
            put(rows, v);
        }
        // Every lane's normal is read: the hits' own outside the textured lanes.
        let before = if first { h.shading } else { &out.normal };
        out.normal = v3::arrays(&v3::select(on, &t.normal, &v3::rows(before)));
        out.ns = if first {
            t.ns.to_array()
        } else {
            f32x16::select(on, t.ns, f32x16::new(out.ns)).to_array()
        };
        out.mask |= same;
    }
}

/// A hit as the oracle reads its maps.
#[cfg(test)]
pub(crate) struct TextureHit {
    pub material: u32,
    pub triangle: u32,
    pub barycentrics: Vec2,
    pub cone_width: f32,
    pub direction: Vec3,
    pub geometric: Vec3,
    pub shading: Vec3,
}

/// The material values and shading normal at one hit after its material's maps (the stage's
/// function with one lane); `None` where it has none that shade (or textures are off).
#[cfg(test)]
pub(crate) fn texture_hit(scene: &Scene, mode: TextureMode, h: &TextureHit) -> Option<Textured> {
    let lane0 = |v: Vec3| {
        let mut r = [[0.0f32; PACKET]; 3];
        (r[0][0], r[1][0], r[2][0]) = (v.x, v.y, v.z);
        r
    };
    let one = |x: f32| {
        let mut r = [0.0f32; PACKET];
        r[0] = x;
        r
    };
    let (mut material, mut triangle) = ([0u32; PACKET], [0u32; PACKET]);
    (material[0], triangle[0]) = (h.material, h.triangle);
    let hits = TextureHits {
        found: 1,
        material: &material,
        triangle: &triangle,
        barycentrics: &[one(h.barycentrics.x), one(h.barycentrics.y)],
        cone: &one(h.cone_width),
        direction: &lane0(h.direction),
        geometric: &lane0(h.geometric),
        shading: &lane0(h.shading),
    };
    let mut out = TexturedLanes::NONE;
    texture_lanes(scene, mode, &hits, &mut out);
    if out.mask & 1 == 0 {
        return None;
    }
    let at = |r: &Rows3| Vec3::new(r[0][0], r[1][0], r[2][0]);
    let [ka, ke, kd, ks] = out.colours.each_ref().map(at);
    Some(Textured {
        ka,
        kd,
        ks,
        ke,
        ns: out.ns[0],
        normal: at(&out.normal),
    })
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
        self.textured.mask = 0;
        if !frame.textured {
            // Nothing reads the cones (the secondary batches' widths included).
            return;
        }
        let hits = &mut self.hits;
        // Every lane at once (the lanes without a hit are never read).
        let width = f32x16::new(batch.cone) + f32x16::splat(frame.spread) * f32x16::new(hits.t);
        self.cone_at_hit = width.to_array();
        let lanes_in = TextureHits {
            found: hits.found,
            material: &hits.material,
            triangle: &hits.triangle,
            barycentrics: &hits.barycentrics,
            cone: &self.cone_at_hit,
            direction: &batch.rays.directions,
            geometric: &hits.geometric_normal,
            shading: &hits.shading_normal,
        };
        texture_lanes(
            frame.scene,
            frame.options.settings.textures,
            &lanes_in,
            &mut self.textured,
        );
        if self.textured.mask != 0 {
            hits.shading_normal = self.textured.normal;
        }
    }
}
