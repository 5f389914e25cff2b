//! One sample of a 4×4 tile, its sixteen pixels at once: the camera packet's closest hits come
//! back as rows (one lane per pixel), and for each light the incident light, the diffuse and
//! specular terms, the shadow-ray origins and the shadow packet are worked out for all lanes
//! together ([`lighting::light_terms_lanes`], [`geometry::offset_ray_origins`],
//! [`geometry::Bvh::occluded_rows`]). Each pixel's sums over its samples are kept the same way,
//! as rows of the film's six parts, so one SIMD operation adds a part for the whole tile. Every
//! lane takes the same operations in the same order as one pixel traced on its own, so the film
//! is the same bits as the one-ray-at-a-time oracle's (tested).

use crate::film::luminance;
use crate::render::{RenderOptions, shadow_reach};
use crate::scene::Scene;
use crate::stats::RayCounts;
use geometry::{HitRows, PACKET, RayPacket, offset_ray_origins};
use glam::Vec3;
use lighting::{SurfaceLanes, lane_mask, lanes, light_terms_lanes};
use wide::f32x16;

/// A tile's working state, reused from tile to tile (no allocation per pixel or ray).
pub(crate) struct Tile {
    /// The sample's camera rays, one per lane (in structure-of-arrays form).
    pub camera: RayPacket,
    /// Their closest hits.
    hits: HitRows,
    /// Each pixel's sums over its samples, one lane per pixel: the film's six parts (ambient,
    /// emission, diffuse, specular, unshadowed diffuse and specular), each as rows of x, y, z.
    /// A lane takes the same additions in the same order as a pixel's `PixelSum`.
    pub sums: [[f32x16; 3]; 6],
}

/// Every part of every pixel at zero.
const NO_SUMS: [[f32x16; 3]; 6] = [[f32x16::ZERO; 3]; 6];

impl Tile {
    /// A tile with no rays and zero sums.
    pub fn new() -> Self {
        Tile {
            camera: RayPacket::EMPTY,
            hits: HitRows::EMPTY,
            sums: NO_SUMS,
        }
    }

    /// Sets every pixel's sums to zero, before its first sample.
    pub fn clear_sums(&mut self) {
        self.sums = NO_SUMS;
    }
}

/// The ka, kd and ke of each hit lane's material as rows, and the lanes whose material has a
/// highlight (ks ≠ 0). Lanes that missed hold no meaning.
fn materials(scene: &Scene, hits: &HitRows) -> ([[f32x16; 3]; 3], u32) {
    let colours = |m: &lighting::Material| [m.ka, m.kd, m.ke];
    let shiny = |m: &lighting::Material| m.ks != Vec3::ZERO;
    let material = |k: usize| &scene.materials[hits.material[k] as usize];
    let mut hit = lanes(hits.found);
    let Some(first) = hit.next() else {
        return ([[f32x16::ZERO; 3]; 3], 0);
    };
    if hit.all(|k| hits.material[k] == hits.material[first]) {
        // One material for the whole packet (the common case): its colours in every lane.
        let m = material(first);
        let rows = colours(m).map(|c| c.to_array().map(f32x16::splat));
        return (rows, if shiny(m) { hits.found } else { 0 });
    }
    let mut rows = [[[0.0f32; PACKET]; 3]; 3];
    let mut shiny_lanes = 0u32;
    for k in lanes(hits.found) {
        for (row, v) in rows.iter_mut().zip(colours(material(k))) {
            (row[0][k], row[1][k], row[2][k]) = (v.x, v.y, v.z);
        }
        shiny_lanes |= u32::from(shiny(material(k))) << k;
    }
    (rows.map(|c| c.map(f32x16::new)), shiny_lanes)
}

/// Adds `x` to `sum`, lane by lane.
fn add(sum: &mut [f32x16; 3], x: &[f32x16; 3]) {
    for (s, x) in sum.iter_mut().zip(x) {
        *s += *x;
    }
}

/// `x` in the lanes of `on`, +0 in the others: added to a sum (never −0 here), it leaves the
/// sum as it is, as a pixel that skips the addition would.
fn only(on: f32x16, x: &[f32x16; 3]) -> [f32x16; 3] {
    x.map(|c| on.bitselect(c, f32x16::ZERO))
}

/// One sample of every pixel of a tile: adds each lane's parts to its sum, and (if `ALL`) its
/// per-light visibility to `vis` and the luminance shadows took to `blocked` at the lane's pixel.
#[allow(clippy::too_many_arguments)]
pub(crate) fn trace_packet<const ALL: bool>(
    scene: &Scene,
    options: &RenderOptions,
    tile: &mut Tile,
    pixels: &[usize],
    stride: usize,
    vis: &mut [f32],
    blocked: &mut [f32],
    counts: &mut RayCounts,
) {
    let n = pixels.len();
    counts.primary += n as u64;
    let hits = &mut tile.hits;
    scene
        .bvh
        .closest_hit_rows(&tile.camera, 0.0, f32::INFINITY, hits);
    let lights = scene.lights.len();
    let hit_lanes = hits.found;
    let hit = lane_mask(hit_lanes);
    let (colours, shiny) = materials(scene, hits);
    if ALL {
        for k in lanes(!hit_lanes & ((1 << n) - 1)) {
            vis[pixels[k] * stride..pixels[k] * stride + lights]
                .iter_mut()
                .for_each(|v| *v += 1.0);
        }
    }
    counts.primary_hits += u64::from(hit_lanes.count_ones());
    let [ka, kd, ke] = colours;
    // ka·Ia and ke where a ray hit, the background's emission where it missed.
    let (ambient, background) = (scene.ambient, options.settings.background);
    let lit_ambient = std::array::from_fn(|a| ka[a] * f32x16::splat(ambient[a]));
    add(&mut tile.sums[0], &only(hit, &lit_ambient));
    let emission = std::array::from_fn(|a| hit.bitselect(ke[a], f32x16::splat(background[a])));
    add(&mut tile.sums[1], &emission);
    if hit_lanes == 0 {
        return;
    }
    let rows = |r: &[[f32; PACKET]; 3]| r.map(f32x16::new);
    let geometric = rows(&hits.geometric_normal);
    let surface = SurfaceLanes {
        position: rows(&hits.position),
        normal: rows(&hits.shading_normal),
        view: tile.camera.directions.map(|d| -f32x16::new(d)),
    };
    let material = |k: usize| &scene.materials[hits.material[k] as usize];
    // This sample's Σ v_l·diffuse_l, Σ v_l·specular_l and (if ALL) Σ diffuse_l, Σ specular_l.
    let mut shaded = [[f32x16::ZERO; 3]; 4];
    for (l, sl) in scene.lights.iter().enumerate() {
        let cast = options.shadows && sl.shadows;
        // A spot's cone cosines once per packet, not once per lane.
        let light = sl.light.prepare();
        let incident = light.illuminate_lanes(&surface.position, hit_lanes);
        // The lanes the light arrives at (`lit`), and those it adds something to (`traced`).
        let lit = incident.arrives;
        if ALL {
            for k in lanes(hit_lanes & !lit) {
                vis[pixels[k] * stride + l] += 1.0;
            }
        }
        let terms = light_terms_lanes(&surface, &kd, &incident, shiny, material);
        let mut blocked_lanes = 0u32;
        let traced = if cast { terms.contributes() & lit } else { 0 };
        if traced != 0 {
            let origins = offset_ray_origins(&surface.position, &geometric, &incident.l);
            let rays = RayPacket {
                origins: origins.map(|o| o.to_array()),
                directions: incident.l.map(|d| d.to_array()),
                len: PACKET,
            };
            let reach = incident.distance.to_array().map(shadow_reach);
            blocked_lanes = scene.bvh.occluded_rows(&rays, reach, traced);
        }
        counts.shadow += u64::from(traced.count_ones());
        counts.shadow_blocked += u64::from(blocked_lanes.count_ones());
        // v = 0 where blocked, 1 where not; lanes the light does not reach add nothing (+0).
        let on = lane_mask(lit);
        let v = lane_mask(blocked_lanes).bitselect(f32x16::ZERO, f32x16::ONE);
        add(&mut shaded[0], &only(on, &terms.diffuse.map(|c| c * v)));
        add(&mut shaded[1], &only(on, &terms.specular.map(|c| c * v)));
        if ALL {
            add(&mut shaded[2], &only(on, &terms.diffuse));
            add(&mut shaded[3], &only(on, &terms.specular));
            for k in lanes(lit) {
                let idx = pixels[k] * stride + l;
                if blocked_lanes & (1 << k) != 0 {
                    let t = terms.lane(k);
                    blocked[idx] += luminance(t.diffuse + t.specular);
                } else {
                    vis[idx] += 1.0;
                }
            }
        }
    }
    let parts = if ALL { 4 } else { 2 };
    for (sum, part) in tile.sums[2..2 + parts].iter_mut().zip(&shaded) {
        add(sum, part);
    }
}
