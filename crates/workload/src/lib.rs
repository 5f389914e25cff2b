//! The benchmark workloads of the Embree peer (`../shared/peers/embree_native.c`), reproduced ray
//! for ray so that rays per second can be compared side by side:
//!
//! - camera and light from the bounding box (centre c, diagonal length diag):
//!   eye = c + (0, 0.2, 1.2)·diag, target = c, up = +y, vertical fov 40°, light =
//!   c + (0.5, 1.0, 0.8)·diag; pixel (x, y) looks along unit(f + sx·r·tw + sy·u·th) with
//!   sx = 2(x + ½)/W − 1, sy = 1 − 2(y + ½)/H, th = tan(fov/2), tw = th·W/H;
//! - **primary**: one closest-hit ray per pixel;
//! - **shadow**: one occlusion ray per primary hit: origin = p + 1e-4·diag·n̂ (n̂ the geometric
//!   normal turned to face the camera), direction = light − origin (not normalised), t ∈ [0, 1 − 1e-4];
//! - **random**: W·H rays with origins uniform in the bounding box enlarged by 5 % + 1e-3 per side
//!   and directions uniform on the sphere, from SplitMix64 seeded with 1234;
//! - **soft** (ours, no peer): 16 occlusion rays per primary hit from the shadow workload's
//!   origins to points of a sphere light of radius 2 % of diag at the light's position;
//! - **reflect** (ours, no peer): the render workload's frame with a mirror floor under the
//!   mesh: a square of side 4·diag at the box's lowest y, kd 0.2, kr 0.7 (grey), so that every
//!   hit on it sends a mirror ray that sees the mesh from below.
//!
//! These rules are the benchmark's, not the renderer's: `penumbra bench` and the criterion
//! benches use them; the tracer knows nothing of them.

#![deny(missing_docs)]

use geometry::{Bvh, PACKET, Ray, RayPacket};
use glam::{DVec3, Vec3};
use lanes::{Float, SplitMix64, V3, v3};
use lighting::{Area, Illumination, Light, Material, RadialAttenuation, Shape};
use rayon::prelude::*;
use std::path::Path;
use std::time::Duration;
use tracer::{Camera, Scene, SceneLight, Settings};
use wide::f32x16;

/// The peer's seed for random rays.
pub const PEER_SEED: u64 = 1234;
/// Samples of the soft workload's sphere light per hit.
pub const SOFT_SAMPLES: u32 = 16;
/// Side of the square pixel tile traced as one packet.
const TILE: usize = tracer::TILE;

/// For a tile `tw` = 1 … [`TILE`] pixels wide, lane k's column and row in it (k mod tw and
/// k div tw): where [`PeerSetup::primary_tile`] puts each pixel.
const TILE_LANES: [[[f32; PACKET]; 2]; TILE] = {
    let mut t = [[[0.0; PACKET]; 2]; TILE];
    let mut w = 1;
    while w <= TILE {
        let mut k = 0;
        while k < PACKET {
            t[w - 1][0][k] = (k % w) as f32;
            t[w - 1][1][k] = (k / w) as f32;
            k += 1;
        }
        w += 1;
    }
    t
};

/// Rays a worker takes at a time.
const CHUNK: usize = 1024;
/// How far a shadow ray goes, as a fraction of its length: short of the light by the renderer's
/// shortfall, which is the peer's too.
const SHADOW_TFAR: f32 = 1.0 - tracer::SHADOW_SHORTFALL;

/// Camera, light and ray offsets derived from a bounding box, as the peer derives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeerSetup {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Eye position.
    pub eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// Point light position.
    pub light: Vec3,
    /// Shadow origin offset 1e-4·diag.
    pub shadow_eps: f64,
    lo: DVec3,
    hi: DVec3,
}

/// One primary ray's result: distance (∞ for a miss), triangle and normal.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrimaryResult {
    /// Ray parameter, `f32::INFINITY` for a miss.
    pub t: f32,
    /// Triangle index (`u32::MAX` for a miss).
    pub triangle: u32,
    /// Geometric normal, not normalised.
    pub normal: Vec3,
}

impl PeerSetup {
    /// The peer's default camera and light for a box, rendering `width` × `height`.
    pub fn from_bounds(lo: Vec3, hi: Vec3, width: u32, height: u32) -> Self {
        let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
        let c = (lo + hi) * 0.5;
        let diag = (hi - lo).length();
        let eye = c + DVec3::new(0.0, 0.2, 1.2) * diag;
        let light = c + DVec3::new(0.5, 1.0, 0.8) * diag;
        let f = (c - eye).normalize();
        let r = f.cross(DVec3::Y).normalize();
        let u = r.cross(f);
        let th = (40.0f64.to_radians() / 2.0).tan();
        let tw = th * width as f64 / height as f64;
        PeerSetup {
            width,
            height,
            eye: eye.as_vec3(),
            forward: f.as_vec3(),
            right: (r * tw).as_vec3(),
            up: (u * th).as_vec3(),
            light: light.as_vec3(),
            shadow_eps: 1e-4 * diag,
            lo,
            hi,
        }
    }

    /// The peer's view as a camera (from the eye towards the box centre, +y up, 40° vertically)
    /// and its point light (white, unattenuated, casting shadows); `None` when the box is a
    /// single point (the eye would sit on the centre) or so large that the eye or light overflow.
    pub fn camera_and_light(&self) -> Option<(Camera, SceneLight)> {
        let target = (self.lo.as_vec3() + self.hi.as_vec3()) * 0.5;
        let camera = Camera::look_at(self.eye, target, Vec3::Y, 40.0)?;
        let light = Light::point("light", self.light, Vec3::ONE, RadialAttenuation::NONE).ok()?;
        let light = SceneLight {
            light,
            shadows: true,
        };
        Some((camera, light))
    }

    /// The scene the `render` workload shades around `bvh` (read from `path`): the peer's camera
    /// and light, one grey matte material, ambient 0.1, one sample per pixel at the setup's size
    /// (`None` without a camera and light, see [`PeerSetup::camera_and_light`]).
    pub fn scene(&self, path: &Path, bvh: Bvh) -> Option<Scene> {
        let (camera, light) = self.camera_and_light()?;
        Some(Scene {
            path: path.to_path_buf(),
            camera,
            settings: Settings::frame(self.width, self.height),
            ambient: Vec3::splat(0.1),
            materials: vec![Material::default()],
            material_names: vec!["default".into()],
            maps: vec![None],
            textures: Default::default(),
            lights: vec![light],
            bvh,
            warnings: Vec::new(),
            load_time: Duration::ZERO,
            frames: Default::default(),
        })
    }

    /// `scene` (the peer's view of the mesh, [`PeerSetup::scene`]) standing on a floor at the
    /// box's lowest y, a mirror (the reflect workload's, see the crate's rules) or, with
    /// `mirror` false, the same floor matte; the hierarchy rebuilt with `preset`.
    pub fn on_floor(
        &self,
        scene: &Scene,
        mirror: bool,
        preset: geometry::BuildPreset,
    ) -> Result<Scene, geometry::BvhError> {
        let (lo, hi) = (self.lo.as_vec3(), self.hi.as_vec3());
        let side = 4.0 * (hi - lo).length();
        let centre = (lo + hi) * 0.5;
        let mut floor = geometry::primitives::quad(side, side);
        let at = Vec3::new(centre.x, lo.y, centre.z);
        floor.positions.iter_mut().for_each(|p| *p += at);
        let mut geometry = scene.bvh.geometry().clone();
        let mut materials = scene.materials.clone();
        geometry.add("floor", &floor, materials.len() as u32);
        materials.push(Material {
            kr: Vec3::splat(if mirror { 0.7 } else { 0.0 }),
            ..Material::matte(Vec3::splat(0.2))
        });
        let mut names = scene.material_names.clone();
        names.push("floor".into());
        let mut maps = scene.maps.clone();
        maps.push(None);
        Ok(Scene {
            path: scene.path.clone(),
            camera: scene.camera,
            settings: scene.settings.clone(),
            ambient: scene.ambient,
            materials,
            material_names: names,
            maps,
            textures: scene.textures,
            lights: scene.lights.clone(),
            bvh: Bvh::build(geometry, preset)?,
            warnings: Vec::new(),
            load_time: Duration::ZERO,
            frames: Default::default(),
        })
    }

    /// The unit directions of the primary rays through pixels (x, y) (whole numbers, one or
    /// sixteen at once), as the peer computes them: unit(f + sx·r·tw + sy·u·th).
    #[inline(always)]
    pub fn primary_directions<F: Float>(&self, x: F, y: F) -> V3<F> {
        let s = F::splat;
        let sx = s(2.0) * (x + s(0.5)) / s(self.width as f32) - s(1.0);
        let sy = s(1.0) - s(2.0) * (y + s(0.5)) / s(self.height as f32);
        let d = std::array::from_fn(|a| {
            s(self.forward[a]) + sx * s(self.right[a]) + sy * s(self.up[a])
        });
        v3::normalize(&d)
    }

    /// The unit direction of the primary ray through pixel (x, y).
    #[inline]
    pub fn primary_direction(&self, x: u32, y: u32) -> Vec3 {
        Vec3::from_array(self.primary_directions(x as f32, y as f32))
    }

    /// The primary rays of the `tw` × `h` pixels from (x0, y0), lane k being pixel
    /// (x0 + k mod tw, y0 + k div tw), sixteen lanes at once.
    pub fn primary_tile(&self, x0: usize, y0: usize, tw: usize, h: usize) -> RayPacket {
        assert!(tw * h <= PACKET, "at most {PACKET} pixels in a tile");
        let s = f32x16::splat;
        // Whole numbers below 2²⁴ (the frame is at most MAX_IMAGE_SIDE wide), so x0 + dx is exact;
        // built as vectors, not lane by lane.
        let [dx, dy] = TILE_LANES[tw - 1];
        let x = s(x0 as f32) + f32x16::new(dx);
        let y = s(y0 as f32) + f32x16::new(dy);
        let d = self.primary_directions(x, y);
        RayPacket::from_origin(self.eye, v3::arrays(&d), tw * h)
    }

    /// Traces every primary ray into `out` (row-major), on the current rayon pool, as packets
    /// of 4×4 pixels.
    pub fn trace_primary(&self, bvh: &Bvh, out: &mut [PrimaryResult]) {
        let w = self.width as usize;
        out.par_chunks_mut(w * TILE)
            .enumerate()
            .for_each(|(band, rows)| {
                let y0 = band * TILE;
                let h = rows.len() / w;
                for x0 in (0..w).step_by(TILE) {
                    let tw = TILE.min(w - x0);
                    let rays = self.primary_tile(x0, y0, tw, h);
                    // Where lane k's result goes: pixel (x0 + k mod tw, y0 + k div tw).
                    let mut at = [0; PACKET];
                    for dy in 0..h {
                        for dx in 0..tw {
                            at[dy * tw + dx] = dy * w + x0 + dx;
                        }
                    }
                    bvh.intersect_rows(&rays, 0.0, f32::INFINITY, |k, hit| {
                        rows[at[k]] = match hit {
                            Some(h) => PrimaryResult {
                                t: h.t,
                                triangle: h.triangle,
                                normal: h.normal,
                            },
                            None => PrimaryResult {
                                t: f32::INFINITY,
                                triangle: u32::MAX,
                                normal: Vec3::ZERO,
                            },
                        };
                    });
                }
            });
    }

    /// The shadow ray of each primary hit (origin, unnormalised direction), as the peer builds it,
    /// listed tile by tile (4×4 pixels, rows of tiles top to bottom) so that consecutive rays
    /// start close together, as the peer's packets do.
    pub fn shadow_rays(&self, primary: &[PrimaryResult]) -> Vec<Ray> {
        // Room for exactly the hits: collected by doubling, the buffer would keep up to half of
        // itself spare, and the heap the smaller buffers it grew out of.
        let hits = primary.iter().filter(|p| p.triangle != u32::MAX).count();
        let mut rays = Vec::with_capacity(hits);
        rays.extend(
            self.tile_hits(primary)
                .map(|(_, o)| Ray::new(o, self.light - o)),
        );
        rays
    }

    /// The soft workload's light: the peer's point light as a sphere of radius 2 % of the
    /// bounding box's diagonal, taking [`SOFT_SAMPLES`] samples, as `penumbra render` samples it.
    pub fn soft_light(&self) -> Area {
        Area {
            shape: Shape::Sphere {
                radius: (0.02 * (self.hi - self.lo).length()) as f32,
            },
            samples: SOFT_SAMPLES,
            illumination: Illumination::Centre,
            grid: None,
        }
    }

    /// [`SOFT_SAMPLES`] shadow rays per primary hit towards points of [`PeerSetup::soft_light`]
    /// (placed as the renderer places them, for pixel y·W + x and camera sample 0), listed as the
    /// render traces them: tile by tile, and within a tile sample index by sample index.
    pub fn soft_shadow_rays(&self, primary: &[PrimaryResult]) -> Vec<Ray> {
        let area = self.soft_light();
        let hits: Vec<(usize, Vec3)> = self.tile_hits(primary).collect();
        let mut rays = Vec::with_capacity(hits.len() * SOFT_SAMPLES as usize);
        // A tile's hits are consecutive; the tile is their pixels' 4×4 block.
        let tile_of = |i: usize| {
            (
                i % self.width as usize / TILE,
                i / self.width as usize / TILE,
            )
        };
        for group in hits.chunk_by(|a, b| tile_of(a.0) == tile_of(b.0)) {
            for s in 0..SOFT_SAMPLES {
                for &(i, o) in group {
                    let u = tracer::light_sample(0, i as u32, 0, s);
                    let q = area.point(self.light, o, u);
                    rays.push(Ray::new(o, q - o));
                }
            }
        }
        rays
    }

    /// Each primary hit's pixel and shadow-ray origin (the hit moved off its surface by
    /// 1e-4·diag along the normal turned to the camera), tile by tile.
    fn tile_hits<'a>(
        &'a self,
        primary: &'a [PrimaryResult],
    ) -> impl Iterator<Item = (usize, Vec3)> + 'a {
        let (w, h) = (self.width as usize, self.height as usize);
        let tiles = (0..h).step_by(TILE).flat_map(move |ty| {
            (0..w).step_by(TILE).flat_map(move |tx| {
                (ty..(ty + TILE).min(h))
                    .flat_map(move |y| (tx..(tx + TILE).min(w)).map(move |x| (x, y)))
            })
        });
        tiles.filter_map(move |(x, y)| {
            let p = &primary[y * w + x];
            if p.triangle == u32::MAX {
                return None;
            }
            let d = self.primary_direction(x as u32, y as u32).as_dvec3();
            let hit = self.eye.as_dvec3() + p.t as f64 * d;
            let mut n = p.normal.as_dvec3() / p.normal.as_dvec3().length().max(1e-30);
            if n.dot(d) > 0.0 {
                n = -n;
            }
            Some((y * w + x, (hit + self.shadow_eps * n).as_vec3()))
        })
    }

    /// W·H incoherent rays, the peer's random workload.
    pub fn random_rays(&self, seed: u64) -> Vec<Ray> {
        let mut rng = SplitMix64(seed);
        let mut uniform = || rng.next_f64();
        let ext = self.hi - self.lo;
        let n = self.width as usize * self.height as usize;
        (0..n)
            .map(|_| {
                let mut o = [0.0f64; 3];
                for (k, ok) in o.iter_mut().enumerate() {
                    let pad = 0.05 * ext[k] + 1e-3;
                    *ok = self.lo[k] - pad + uniform() * (ext[k] + 2.0 * pad);
                }
                let z = 2.0 * uniform() - 1.0;
                let phi = 2.0 * std::f64::consts::PI * uniform();
                let s = (1.0 - z * z).max(0.0).sqrt();
                Ray::new(
                    DVec3::from(o).as_vec3(),
                    DVec3::new(s * phi.cos(), s * phi.sin(), z).as_vec3(),
                )
            })
            .collect()
    }
}

/// Traces shadow rays (t up to 1 − 1e-4 of their length) into `occluded`, on the current pool.
pub fn trace_shadow(bvh: &Bvh, rays: &[Ray], occluded: &mut [bool]) {
    occluded
        .par_chunks_mut(CHUNK)
        .zip(rays.par_chunks(CHUNK))
        .for_each(|(out, rays)| {
            // Consecutive shadow rays come from neighbouring pixels and meet at the light.
            for (o, r) in out.chunks_mut(PACKET).zip(rays.chunks(PACKET)) {
                let occluded =
                    bvh.occluded_rows(&RayPacket::from_rays(r), [SHADOW_TFAR; PACKET], u32::MAX);
                for (i, o) in o.iter_mut().enumerate() {
                    *o = occluded & (1 << i) != 0;
                }
            }
        });
}

/// Traces closest-hit rays into `triangles` (`u32::MAX` for a miss), on the current pool, as
/// streams of rays in flight together where the tree is too big for the caches
/// ([`Bvh::intersect_stream`]).
pub fn trace_closest(bvh: &Bvh, rays: &[Ray], triangles: &mut [u32]) {
    triangles
        .par_chunks_mut(CHUNK)
        .zip(rays.par_chunks(CHUNK))
        // One buffer of hits for each piece of work rayon splits off, not one per chunk: the
        // stream writes every hit it is given room for, so the buffer need not be cleared.
        .for_each_init(
            || vec![None; CHUNK],
            |hits, (out, rays)| {
                let hits = &mut hits[..rays.len()];
                bvh.intersect_stream(rays, 0.0, f32::INFINITY, hits);
                for (o, h) in out.iter_mut().zip(hits.iter()) {
                    *o = h.map_or(u32::MAX, |h| h.triangle);
                }
            },
        );
}

/// [`trace_closest`] one ray after another ([`Bvh::intersect`]), as Embree's `rtcIntersect1`.
pub fn trace_closest_one_by_one(bvh: &Bvh, rays: &[Ray], triangles: &mut [u32]) {
    triangles
        .par_chunks_mut(CHUNK)
        .zip(rays.par_chunks(CHUNK))
        .for_each(|(out, rays)| {
            for (o, r) in out.iter_mut().zip(rays) {
                *o = bvh
                    .intersect(r, 0.0, f32::INFINITY)
                    .map_or(u32::MAX, |h| h.triangle);
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peers_camera_rule() {
        let s = PeerSetup::from_bounds(Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), 64, 32);
        assert!((s.eye - Vec3::new(1.0, 0.4, 2.4)).length() < 1e-6);
        assert!((s.light - Vec3::new(2.0, 2.0, 1.6)).length() < 1e-6);
        // The centre of the image looks at the box centre.
        let mid = s.forward;
        assert!((mid - (Vec3::new(1.0, 0.0, 0.0) - s.eye).normalize()).length() < 1e-6);
        // Row 0 is at the top; x runs along forward × up.
        assert!(s.primary_direction(32, 0).y > s.primary_direction(32, 31).y);
        assert!(s.primary_direction(63, 16).x > s.primary_direction(0, 16).x);
    }

    #[test]
    fn a_tiles_directions_are_the_peers_rule_for_its_pixels() {
        // Every tile of an image of odd size, so that the right and bottom tiles are partial.
        let s = PeerSetup::from_bounds(
            Vec3::new(-1.0, 0.2, -3.0),
            Vec3::new(2.0, 0.7, 1.5),
            1023,
            517,
        );
        let tiles = (0..517)
            .step_by(TILE)
            .flat_map(|y0| (0..1023).step_by(TILE).map(move |x0| (x0, y0)));
        for (x0, y0) in tiles {
            let (tw, h) = (TILE.min(1023 - x0), TILE.min(517 - y0));
            let tile = s.primary_tile(x0, y0, tw, h);
            assert_eq!(tile.len, tw * h);
            for k in 0..tw * h {
                let (x, y) = ((x0 + k % tw) as u32, (y0 + k / tw) as u32);
                let ray = tile.ray(k);
                assert_eq!(ray.origin, s.eye);
                // The peer's rule in f64: unit(f + sx·r·tw + sy·u·th).
                let sx = 2.0 * (x as f64 + 0.5) / 1023.0 - 1.0;
                let sy = 1.0 - 2.0 * (y as f64 + 0.5) / 517.0;
                let want = (s.forward.as_dvec3() + sx * s.right.as_dvec3() + sy * s.up.as_dvec3())
                    .normalize();
                assert!(
                    (ray.direction.as_dvec3() - want).length() < 1e-6,
                    "pixel ({x}, {y})"
                );
                assert_eq!(ray.direction, s.primary_direction(x, y));
            }
        }
    }

    #[test]
    fn the_peers_scene_looks_from_its_eye_at_the_box_centre_lit_from_its_light() {
        let s = PeerSetup::from_bounds(Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), 64, 32);
        let (camera, light) = s.camera_and_light().unwrap();
        // The image centre's ray leaves the eye along the peer's forward direction.
        let centre = camera.ray(32.0, 16.0, 64, 32);
        assert!((centre.origin - s.eye).length() < 1e-6);
        assert!((centre.direction - s.forward).length() < 1e-6);
        let p = Vec3::new(1.0, 0.0, 0.0);
        let lit = light.light.illuminate(p).unwrap();
        assert!((lit.l - (s.light - p).normalize()).length() < 1e-6);
        assert_eq!(lit.intensity, Vec3::ONE);
        // A box that is one point has no view: the eye would sit on its centre.
        let point = PeerSetup::from_bounds(Vec3::ONE, Vec3::ONE, 8, 8);
        assert!(point.camera_and_light().is_none());
    }

    #[test]
    fn random_rays_fill_the_padded_box_with_unit_directions() {
        let s = PeerSetup::from_bounds(Vec3::ZERO, Vec3::ONE, 16, 16);
        let rays = s.random_rays(PEER_SEED);
        assert_eq!(rays.len(), 256);
        assert_eq!(rays, s.random_rays(PEER_SEED));
        for r in &rays {
            assert!((r.direction.length() - 1.0).abs() < 1e-5);
            assert!(
                r.origin.cmpge(Vec3::splat(-0.052)).all()
                    && r.origin.cmple(Vec3::splat(1.052)).all()
            );
        }
    }

    #[test]
    fn one_shadow_ray_per_primary_hit_from_its_own_hit_point_in_tile_order() {
        // A 10 × 7 image (partial tiles at both edges) with every other pixel a hit.
        let s = PeerSetup::from_bounds(Vec3::ZERO, Vec3::ONE, 10, 7);
        let primary: Vec<PrimaryResult> = (0..70)
            .map(|i| PrimaryResult {
                t: if i % 2 == 0 { 2.0 } else { f32::INFINITY },
                triangle: if i % 2 == 0 { i } else { u32::MAX },
                normal: Vec3::Y,
            })
            .collect();
        let rays = s.shadow_rays(&primary);
        assert_eq!(rays.len(), 35);
        // Tile order: the first tile's hits are pixels 0, 2, 10, 12, 20, 22, 30, 32.
        let expect: Vec<usize> = (0..7)
            .step_by(4)
            .flat_map(|ty| (0..10).step_by(4).map(move |tx| (tx, ty)))
            .flat_map(|(tx, ty)| {
                (ty..(ty + 4).min(7))
                    .flat_map(move |y| (tx..(tx + 4).min(10)).map(move |x| y * 10 + x))
            })
            .filter(|i| i % 2 == 0)
            .collect();
        for (ray, &i) in rays.iter().zip(&expect) {
            let hit = s.eye + 2.0 * s.primary_direction((i % 10) as u32, (i / 10) as u32);
            assert!((ray.origin - hit).length() <= 2e-4 * 3f32.sqrt() + 1e-6);
            assert!((ray.origin + ray.direction - s.light).length() < 1e-5);
        }
        assert_eq!(&expect[..4], &[0, 2, 10, 12]);
    }
}
