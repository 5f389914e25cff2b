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
use geometry::{Candidate, PACKET};
#[cfg(test)]
use glam::Vec2;
use glam::Vec3;
use lanes::{Float, V3, lane_mask, lanes, v3};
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
    /// The shading normals, bumped where a bump map says.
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

/// A triangle's texture frame, worked out once per scene ([`frames_of`]): its corners'
/// (u, v), ∂p/∂u, ∂p/∂v and (u, v) units per unit of length, one cache line, so that a hit
/// reads one line instead of its triangle's record, three positions and three (u, v).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(crate) struct TriangleFrame {
    uv: [[f32; 2]; 3],
    dpdu: [f32; 3],
    dpdv: [f32; 3],
    per_length: f32,
}

/// A scene's triangle frames, worked out once (at load, or when first asked for).
#[derive(Debug, Default)]
pub struct TriangleFrames(pub(crate) std::sync::OnceLock<Vec<TriangleFrame>>);

/// The texture frames of every triangle of `scene`'s geometry, sixteen at a time through the
/// formulas of [`frame16`].
pub(crate) fn frames_of(scene_geometry: &geometry::SceneGeometry) -> Vec<TriangleFrame> {
    let g = scene_geometry;
    let n = g.triangles.len();
    let mut frames = vec![TriangleFrame::default(); n];
    for (chunk, out) in frames.chunks_mut(PACKET).enumerate() {
        let first = chunk * PACKET;
        let mask = lanes::mask::first(out.len());
        let (mut p, mut t) = ([[[0.0f32; PACKET]; 3]; 3], [[[0.0f32; PACKET]; 2]; 3]);
        for k in lanes(mask) {
            let info = &g.triangles[first + k];
            for (c, &v) in info.vertices.iter().enumerate() {
                let q = g.positions[v as usize];
                (p[c][0][k], p[c][1][k], p[c][2][k]) = (q.x, q.y, q.z);
                if info.textured {
                    let uv = g.uvs[v as usize];
                    (t[c][0][k], t[c][1][k]) = (uv.x, uv.y);
                }
            }
        }
        let corners = t.map(|r| r.map(f32x16::new));
        let (dpdu, dpdv, per_length) = frame16(p.map(|r| v3::rows(&r)), &corners, mask);
        let (u, v, per_length) = (v3::arrays(&dpdu), v3::arrays(&dpdv), per_length.to_array());
        for (k, f) in out.iter_mut().enumerate() {
            *f = TriangleFrame {
                uv: std::array::from_fn(|c| [t[c][0][k], t[c][1][k]]),
                dpdu: [u[0][k], u[1][k], u[2][k]],
                dpdv: [v[0][k], v[1][k], v[2][k]],
                per_length: per_length[k],
            };
        }
    }
    frames
}

/// Sixteen triangles' texture frames from their corners' positions and (u, v)
/// ([`geometry::UvFrame`]'s formulas): ∂p/∂u, ∂p/∂v (a frame around the normal where the
/// corners' (u, v) give none) and the (u, v) units per unit of length.
fn frame16(
    [p0, p1, p2]: [V3<f32x16>; 3],
    [t0, t1, t2]: &[[f32x16; 2]; 3],
    mask: u32,
) -> (V3<f32x16>, V3<f32x16>, f32x16) {
    let (d02, d12) = (
        [t0[0] - t2[0], t0[1] - t2[1]],
        [t1[0] - t2[0], t1[1] - t2[1]],
    );
    let (dp02, dp12) = (v3::sub(&p0, &p2), v3::sub(&p1, &p2));
    let det = d02[0] * d12[1] - d02[1] * d12[0];
    let e1 = v3::sub(&p1, &p0);
    let e2 = v3::sub(&p2, &p0);
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let area = v3::dot(&n, &n).sqrt();
    let finite = det.is_finite();
    let ok = det.abs().gt(f32x16::splat(1e-12)) & finite;
    let inv = f32x16::ONE / det;
    let mut dpdu = v3::scale(
        &v3::sub(&v3::scale(&dp02, d12[1]), &v3::scale(&dp12, d02[1])),
        inv,
    );
    let mut dpdv = v3::scale(
        &v3::sub(&v3::scale(&dp12, d02[0]), &v3::scale(&dp02, d12[0])),
        inv,
    );
    let flat = !f32x16::bits(ok) & mask;
    if flat != 0 {
        // No texture frame (no coordinates, or corners sharing one): a frame around the normal.
        let (mut u, mut v) = (v3::arrays(&dpdu), v3::arrays(&dpdv));
        for k in lanes(flat) {
            let normal = v3::lane(&n, k).normalize_or(Vec3::Z);
            let (a, b) = normal.any_orthonormal_pair();
            (u[0][k], u[1][k], u[2][k]) = (a.x, a.y, a.z);
            (v[0][k], v[1][k], v[2][k]) = (b.x, b.y, b.z);
        }
        (dpdu, dpdv) = (v3::rows(&u), v3::rows(&v));
    }
    let has_area = area.gt(f32x16::ZERO) & finite;
    let per_length = f32x16::select(has_area, (det.abs() / area).sqrt(), f32x16::ZERO);
    (dpdu, dpdv, per_length)
}

/// The texture frames of the lanes of `mask` (their triangles' [`TriangleFrame`]s), their
/// (u, v) interpolated, and their footprints' widths in (u, v) units (the cone's width over
/// |N_g·D|, times the triangle's (u, v) units per unit of length).
pub(crate) fn lookups(scene: &Scene, h: &TextureHits, mask: u32) -> LaneLookup {
    let frames = scene.triangle_frames();
    let (mut t, mut u, mut v) = (
        [[[0.0f32; PACKET]; 2]; 3],
        [[0.0f32; PACKET]; 3],
        [[0.0f32; PACKET]; 3],
    );
    let mut per_length = [0.0f32; PACKET];
    for k in lanes(mask) {
        let f = &frames[h.triangle[k] as usize];
        for c in 0..3 {
            (t[c][0][k], t[c][1][k]) = (f.uv[c][0], f.uv[c][1]);
            (u[c][k], v[c][k]) = (f.dpdu[c], f.dpdv[c]);
        }
        per_length[k] = f.per_length;
    }
    let [t0, t1, t2] = t.map(|r| r.map(f32x16::new));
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
        width: f32x16::new(*h.cone) / cos * f32x16::new(per_length),
        shading: v3::rows(h.shading),
        dpdu: v3::rows(&u),
        dpdv: v3::rows(&v),
    }
}

/// The texture stage's values for the lanes of `h` on materials with maps that shade, into
/// `out` (whose normals start as the hits' own).
pub(crate) fn texture_lanes(
    scene: &Scene,
    mode: TextureMode,
    h: &TextureHits,
    out: &mut TexturedLanes,
) {
    out.mask = 0;
    out.normal = *h.shading;
    if mode == TextureMode::Off {
        return;
    }
    let shades = |id: u32| scene.maps[id as usize].as_ref().is_some_and(|m| m.shade());
    // The found lanes by material, one comparison of all sixteen a material (neighbouring
    // lanes mostly share one).
    let materials = wide::u32x16::new(*h.material);
    let mut todo = h.found;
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
        let at = lookups(scene, h, same);
        let t = textured16(maps, &scene.materials[id as usize], &at, mode, same);
        let on = lane_mask(same);
        let put = |rows: &mut Rows3, v: &V3<f32x16>| {
            *rows = v3::arrays(&v3::select(on, v, &v3::rows(rows)))
        };
        for (rows, v) in out.colours.iter_mut().zip([&t.ka, &t.ke, &t.kd, &t.ks]) {
            put(rows, v);
        }
        put(&mut out.normal, &t.normal);
        out.ns = f32x16::select(on, t.ns, f32x16::new(out.ns)).to_array();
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
