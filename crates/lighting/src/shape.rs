//! Lights with a shape (the lecture's "shape" property; POV-Ray's `area_light`, pbrt-v4's
//! `DiffuseAreaLight`). A shaped light of colour I_l is the average of point lights of colour
//! I_l spread over its shape, each with the textbook f_rad(d) (and a spot's f_ang) from its own
//! position: so its brightness does not depend on its size, only its shadows (and, in `shape`
//! mode, its highlights) do.
//!
//! | shape | parameters | a sample point, from (u, v) ∈ [0, 1)² | back side |
//! |---|---|---|---|
//! | sphere | radius r | uniform in the solid angle of the cone the sphere subtends from the shaded point (pbrt-v4's `Sphere::Sample`), on the side facing it; uniform on the sphere from inside | never sampled (it is hidden) |
//! | disk | radius r, unit normal n | concentric map of (u, v) onto the disk (Shirley and Chiu 1997) | emits as its front |
//! | rect | edge vectors e1, e2 (centred on the position) | position + (u − ½)·e1 + (v − ½)·e2, uniform by area | emits as its front |
//! | triangles (a glowing mesh) | world-space triangles | a triangle chosen by area, then uniform in it | emits as its front |
//!
//! No emitter cosine is applied: each sample is an isotropic point light, as the model says, so
//! far along a disk's or rect's axis (and in every direction) the light equals a point light of
//! the same colour at its centre.
//!
//! | illumination | diffuse and specular terms | visibility |
//! |---|---|---|
//! | `centre` (default) | the point light's at the centre, exactly | the fraction of the shape's samples the point sees |
//! | `shape` | the mean of the terms from each sample point, each visible or not | (in the terms) |
//! | `mean` | the mean of the terms from each sample point, as `shape` | the fraction of the shape's samples the point sees (POV-Ray's `area_illumination`) |

use crate::error::LightingError;
use crate::validate::{direction, finite, finite3};
use glam::Vec3;
use lanes::{V3, v3};
use std::f32::consts::{FRAC_PI_4, PI};
use std::sync::Arc;
use wide::f32x16;

/// The largest number of samples a shaped light may take per shaded point.
pub const MAX_LIGHT_SAMPLES: u32 = 4096;

/// The geometry of a light with a shape, around its position.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere of this radius centred on the light's position.
    Sphere {
        /// Radius, > 0.
        radius: f32,
    },
    /// A disk of this radius centred on the light's position, facing along `normal`.
    Disk {
        /// Radius, > 0.
        radius: f32,
        /// Unit normal.
        normal: Vec3,
    },
    /// A parallelogram centred on the light's position with these two edge vectors.
    Rect {
        /// The two edges (POV-Ray's `area_light` axes), non-zero and not parallel.
        edges: [Vec3; 2],
    },
    /// A glowing mesh's triangles, in world space.
    Triangles(Arc<Triangles>),
}

/// Triangles sampled by area.
#[derive(Clone, Debug, PartialEq)]
pub struct Triangles {
    corners: Vec<[Vec3; 3]>,
    /// Running sums of the triangles' areas, the last one the total.
    cdf: Vec<f32>,
    /// The area-weighted centroid.
    centre: Vec3,
}

impl Triangles {
    /// The triangles of a glowing mesh; fails when none has an area.
    pub fn new(corners: Vec<[Vec3; 3]>) -> Result<Self, LightingError> {
        let mut total = 0.0f64;
        let mut centre = glam::DVec3::ZERO;
        let cdf = corners
            .iter()
            .map(|[a, b, c]| {
                let area = 0.5 * f64::from((*b - *a).cross(*c - *a).length());
                total += area;
                centre += (*a + *b + *c).as_dvec3() / 3.0 * area;
                total as f32
            })
            .collect();
        if !(total > 0.0 && total.is_finite()) {
            return Err(LightingError::new(
                "emitter",
                "a glowing mesh needs triangles with an area",
            ));
        }
        Ok(Triangles {
            corners,
            cdf,
            centre: (centre / total).as_vec3(),
        })
    }

    /// The area-weighted centroid: where `centre` illumination is worked out from.
    pub fn centre(&self) -> Vec3 {
        self.centre
    }

    /// A point uniform by area: a triangle chosen with `u` (by its share of the area), then
    /// (u rescaled within the triangle's share, v) mapped uniformly onto it.
    fn sample(&self, u: f32, v: f32) -> Vec3 {
        let total = self.cdf[self.cdf.len() - 1];
        let x = u * total;
        let i = self
            .cdf
            .partition_point(|&c| c <= x)
            .min(self.cdf.len() - 1);
        let below = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let share = self.cdf[i] - below;
        let u = if share > 0.0 {
            ((x - below) / share).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let [a, b, c] = self.corners[i];
        // Uniform on a triangle: b0 = 1 − √u, b1 = v·√u.
        let s = u.sqrt();
        a + (b - a) * (s * (1.0 - v)) + (c - a) * (s * v)
    }
}

/// Where a shaped light's diffuse and specular terms are worked out from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Illumination {
    /// From the centre, exactly the point light's; only the visibility is the shape's.
    #[default]
    Centre,
    /// Averaged over the samples (wider highlights, light reaching round edges), each
    /// sample's terms counted where its own shadow ray comes back clear.
    Shape,
    /// Averaged over the samples, as `Shape`, but the mean of every sample's terms scaled by
    /// the fraction of the samples seen (POV-Ray's `area_illumination on`).
    Mean,
}

/// A light's shape, how many samples it takes per shaded point, and its illumination mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Area {
    /// The shape.
    pub shape: Shape,
    /// Shadow rays per shaded point and camera sample, 1 to [`MAX_LIGHT_SAMPLES`].
    pub samples: u32,
    /// Where the terms come from.
    pub illumination: Illumination,
    /// A rect's samples on a regular grid of n1 × n2 points along its edges, corners included
    /// (POV-Ray's `area_light` without `jitter`), the same for every pixel, weighted as POV-Ray
    /// weighs them ([`Area::grid_weight`]); `None`: scrambled per pixel.
    pub grid: Option<[u32; 2]>,
}

impl Area {
    /// Checks the shape's sizes and directions (naming the key) and normalises the normal; a
    /// grid must have at least one point along each edge, as many as `samples` in all, and
    /// belong to a rect.
    pub fn validated(mut self) -> Result<Self, LightingError> {
        if let Some([n1, n2]) = self.grid {
            let (points, max) = (u64::from(n1) * u64::from(n2), u64::from(MAX_LIGHT_SAMPLES));
            let problem = if !matches!(self.shape, Shape::Rect { .. }) {
                Some("a grid applies to a rect light only".to_string())
            } else if n1 == 0 || n2 == 0 || points > max {
                Some(format!(
                    "expected [n1, n2] of at least 1 each and at most {max} points, found [{n1}, {n2}]"
                ))
            } else if points != u64::from(self.samples) {
                Some(format!(
                    "a {n1} × {n2} grid has {points} samples, not {}",
                    self.samples
                ))
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(LightingError::new("grid", problem));
            }
        }
        if !(1..=MAX_LIGHT_SAMPLES).contains(&self.samples) {
            return Err(LightingError::new(
                "samples",
                format!(
                    "expected 1 to {MAX_LIGHT_SAMPLES} samples per point, found {}",
                    self.samples
                ),
            ));
        }
        let positive = |key: &str, v: f32| -> Result<f32, LightingError> {
            if finite(key, v)? > 0.0 {
                Ok(v)
            } else {
                Err(LightingError::new(
                    key,
                    format!("expected a size > 0, found {v}"),
                ))
            }
        };
        match &mut self.shape {
            Shape::Sphere { radius } => {
                positive("radius", *radius)?;
            }
            Shape::Disk { radius, normal } => {
                positive("radius", *radius)?;
                *normal = direction("normal", *normal)?;
            }
            Shape::Rect { edges } => {
                for e in edges.iter() {
                    finite3("size", *e)?;
                }
                let area = edges[0].cross(edges[1]).length();
                if area.is_nan() || area <= 0.0 {
                    return Err(LightingError::new(
                        "size",
                        "a rect needs two non-zero, non-parallel edges (a size > 0 each)",
                    ));
                }
            }
            Shape::Triangles(_) => {}
        }
        Ok(self)
    }

    /// The centre the `centre` illumination is worked out from, for a light at `position`.
    pub fn centre(&self, position: Vec3) -> Vec3 {
        match &self.shape {
            Shape::Triangles(t) => t.centre(),
            _ => position,
        }
    }

    /// A point of the shape around `position`, from (u, v) ∈ [0, 1)², for the shaded point `p`
    /// (the table of the module): [`Area::points`] of one lane.
    pub fn point(&self, position: Vec3, p: Vec3, [u, v]: [f32; 2]) -> Vec3 {
        let q = self.points(
            position,
            &v3::splat(p),
            [f32x16::splat(u), f32x16::splat(v)],
            1,
        );
        v3::lane(&q, 0)
    }

    /// Sixteen points of the shape around `position` at once, lane k from (`u[k]`, `v[k]`) for the
    /// shaded point `p[k]`, in the lanes of `mask` (the others hold no meaning).
    pub fn points(
        &self,
        position: Vec3,
        p: &V3<f32x16>,
        [u, v]: [f32x16; 2],
        mask: u32,
    ) -> V3<f32x16> {
        let c = v3::splat(position);
        match &self.shape {
            Shape::Sphere { radius } => sphere_points(&c, *radius, p, u, v),
            Shape::Disk { radius, normal } => {
                let (t, b) = normal.any_orthonormal_pair();
                let [x, y] = concentric(u, v);
                let r = f32x16::splat(*radius);
                std::array::from_fn(|a| {
                    c[a] + (f32x16::splat(t[a]) * x + f32x16::splat(b[a]) * y) * r
                })
            }
            Shape::Rect { edges } => {
                let half = f32x16::splat(0.5);
                std::array::from_fn(|a| {
                    c[a] + f32x16::splat(edges[0][a]) * (u - half)
                        + f32x16::splat(edges[1][a]) * (v - half)
                })
            }
            Shape::Triangles(t) => {
                let (u, v) = (u.to_array(), v.to_array());
                let mut q = [[0.0f32; 16]; 3];
                for k in lanes::lanes(mask) {
                    let x = t.sample(u[k], v[k]);
                    (q[0][k], q[1][k], q[2][k]) = (x.x, x.y, x.z);
                }
                v3::rows(&q)
            }
        }
    }
}

/// Shirley and Chiu's concentric map of the unit square onto the unit disk (it keeps strata),
/// sixteen lanes at once.
fn concentric(u: f32x16, v: f32x16) -> [f32x16; 2] {
    let one = f32x16::ONE;
    let (a, b) = (u * f32x16::splat(2.0) - one, v * f32x16::splat(2.0) - one);
    let wide_a = a.abs().simd_gt(b.abs());
    // r and θ for |a| > |b|, else for |b| ≥ |a| (a zero denominator is never selected, but is
    // kept from dividing by zero).
    let safe = |x: f32x16| x.simd_eq(f32x16::ZERO).bitselect(one, x);
    let r = wide_a.bitselect(a, b);
    let theta = wide_a.bitselect(
        f32x16::splat(FRAC_PI_4) * (b / safe(a)),
        f32x16::splat(PI / 2.0) - f32x16::splat(FRAC_PI_4) * (a / safe(b)),
    );
    let (sin, cos) = theta.sin_cos();
    let centre = a.simd_eq(f32x16::ZERO) & b.simd_eq(f32x16::ZERO);
    [
        centre.bitselect(f32x16::ZERO, r * cos),
        centre.bitselect(f32x16::ZERO, r * sin),
    ]
}

/// Sixteen points of the sphere (centre c, radius r) seen from p, each uniform in the solid
/// angle of the cone the sphere subtends from its p (pbrt-v4's `Sphere::Sample` with a
/// reference point, its Taylor branch for small cones included); uniform on the sphere where p
/// is inside it.
fn sphere_points(c: &V3<f32x16>, r: f32, p: &V3<f32x16>, u: f32x16, v: f32x16) -> V3<f32x16> {
    let s = f32x16::splat;
    let (zero, one, r2, rr) = (f32x16::ZERO, f32x16::ONE, s(r * r), s(r));
    let to = v3::sub(c, p);
    let d2 = v3::dot(&to, &to);
    let (sin_phi, cos_phi) = (s(2.0 * PI) * v).sin_cos();
    // Inside: uniform on the sphere, z = 1 − 2u.
    let z = one - s(2.0) * u;
    let sz = (one - z * z).fast_max(zero).sqrt();
    let inside: V3<f32x16> = [
        c[0] + sz * cos_phi * rr,
        c[1] + sz * sin_phi * rr,
        c[2] + z * rr,
    ];
    let d = d2.sqrt();
    let w = v3::scale(&to, one / d);
    let sin2_max = r2 / d2;
    let cos_max = (one - sin2_max).fast_max(zero).sqrt();
    // For a small cone, 1 − cos θ loses its digits: sin²θ directly (pbrt-v4's Taylor branch).
    let small = sin2_max.simd_lt(s(0.000_685_23));
    let cos_big = (one - u) + u * cos_max;
    let sin2_small = sin2_max * u;
    let cos = small.bitselect((one - sin2_small).sqrt(), cos_big);
    let sin2 = small
        .bitselect(sin2_small, one - cos_big * cos_big)
        .fast_max(zero);
    // The angle α at the centre between −w and the point: cos α from the law of cosines.
    let ds = d * cos - (r2 - d2 * sin2).fast_max(zero).sqrt();
    let cos_alpha = ((d2 + r2 - ds * ds) / (s(2.0 * r) * d))
        .fast_max(-one)
        .fast_min(one);
    let sin_alpha = (one - cos_alpha * cos_alpha).fast_max(zero).sqrt();
    // An orthonormal frame around w (Duff et al. 2017, as glam's any_orthonormal_pair).
    let sign = w[2].simd_lt(zero).bitselect(-one, one);
    let a = -one / (sign + w[2]);
    let b = w[0] * w[1] * a;
    let t = [one + sign * w[0] * w[0] * a, sign * b, -sign * w[0]];
    let bt = [b, sign + w[1] * w[1] * a, -w[1]];
    let outside: V3<f32x16> = std::array::from_fn(|k| {
        let dir = (t[k] * cos_phi + bt[k] * sin_phi) * sin_alpha - w[k] * cos_alpha;
        c[k] + dir * rr
    });
    v3::select(d2.simd_le(r2), &inside, &outside)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> impl Iterator<Item = [f32; 2]> {
        (0..n * n).map(move |i| {
            [
                ((i % n) as f32 + 0.5) / n as f32,
                ((i / n) as f32 + 0.5) / n as f32,
            ]
        })
    }

    #[test]
    fn sphere_samples_lie_on_the_side_facing_the_point_and_cover_its_cone() {
        let (c, r) = (Vec3::new(0.0, 5.0, 0.0), 1.0);
        let a = Area {
            shape: Shape::Sphere { radius: r },
            samples: 16,
            illumination: Illumination::Centre,
            grid: None,
        };
        let p = Vec3::ZERO;
        let mut lowest = f32::INFINITY;
        let mut mean = Vec3::ZERO;
        for u in grid(32) {
            let q = a.point(c, p, u);
            assert!(((q - c).length() - r).abs() < 1e-4, "on the sphere");
            // Seen from p: the sphere's visible cap faces p (the tangent points lie on the
            // plane y = c.y − r²/d).
            assert!(q.y <= c.y - r * r / 5.0 + 1e-3, "{q}");
            lowest = lowest.min(q.y);
            mean += (q - p).normalize();
        }
        // The cap's nearest point is reached, and directions centre on the axis.
        assert!((lowest - 4.0).abs() < 0.01, "{lowest}");
        mean /= 1024.0;
        assert!(mean.x.abs() < 1e-3 && mean.z.abs() < 1e-3);
        // Uniform in solid angle: the mean cosine to the axis is (1 + cos θmax)/2.
        let cos_max = (1.0f32 - 1.0 / 25.0).sqrt();
        assert!((mean.y - (1.0 + cos_max) / 2.0).abs() < 1e-4, "{}", mean.y);
    }

    #[test]
    fn disk_and_rect_samples_fill_their_shape_uniformly() {
        let disk = Area {
            shape: Shape::Disk {
                radius: 2.0,
                normal: Vec3::Y,
            },
            samples: 1,
            illumination: Illumination::Centre,
            grid: None,
        }
        .validated()
        .unwrap();
        let mut inner = 0;
        for u in grid(256) {
            let q = disk.point(Vec3::ONE, Vec3::ZERO, u);
            assert!((q.y - 1.0).abs() < 1e-6 && (q - Vec3::ONE).length() <= 2.0 + 1e-5);
            inner += usize::from((q - Vec3::ONE).length() < 2.0f32 / 2f32.sqrt());
        }
        // Half the area lies within r/√2.
        assert!((inner as f32 / 65536.0 - 0.5).abs() < 0.01, "{inner}");
        let rect = Area {
            shape: Shape::Rect {
                edges: [Vec3::X * 4.0, Vec3::Z * 2.0],
            },
            samples: 1,
            illumination: Illumination::Centre,
            grid: None,
        };
        for u in grid(16) {
            let q = rect.point(Vec3::ZERO, Vec3::Y, u);
            assert!(q.x.abs() <= 2.0 && q.z.abs() <= 1.0 && q.y == 0.0);
        }
    }

    #[test]
    fn triangles_are_sampled_by_area() {
        // A right triangle of area ½ and one of area 1½: a quarter of the samples in the first.
        let small = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let big = [
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(13.0, 0.0, 0.0),
            Vec3::new(10.0, 1.0, 0.0),
        ];
        let t = Triangles::new(vec![small, big]).unwrap();
        let n = grid(64).filter(|&[u, v]| t.sample(u, v).x < 5.0).count();
        assert!((n as f32 / 4096.0 - 0.25).abs() < 0.01, "{n}");
        assert!(Triangles::new(vec![[Vec3::ZERO; 3]]).is_err());
    }

    #[test]
    fn a_grid_is_checked_against_its_shape_and_samples() {
        let rect = Shape::Rect {
            edges: [Vec3::X, Vec3::Z],
        };
        let area = |shape, samples, grid| {
            Area {
                shape,
                samples,
                illumination: Illumination::Centre,
                grid: Some(grid),
            }
            .validated()
        };
        assert!(area(rect.clone(), 6, [3, 2]).is_ok());
        for (shape, samples, grid) in [
            (rect.clone(), 0, [0, 3]),
            (rect.clone(), 6, [2, 2]),
            (rect.clone(), u32::MAX, [100_000, 100_000]),
            (Shape::Sphere { radius: 1.0 }, 4, [2, 2]),
        ] {
            let e = area(shape, samples, grid).unwrap_err();
            assert_eq!(e.field, "grid", "{e:?}");
        }
    }

    #[test]
    fn bad_shapes_name_their_key() {
        let area = |shape, samples| {
            Area {
                shape,
                samples,
                illumination: Illumination::Centre,
                grid: None,
            }
            .validated()
        };
        let key = |r: Result<Area, LightingError>| r.unwrap_err().field;
        assert_eq!(key(area(Shape::Sphere { radius: 0.0 }, 4)), "radius");
        assert_eq!(key(area(Shape::Sphere { radius: -1.0 }, 4)), "radius");
        assert_eq!(
            key(area(
                Shape::Disk {
                    radius: 1.0,
                    normal: Vec3::ZERO
                },
                4
            )),
            "normal"
        );
        assert_eq!(
            key(area(
                Shape::Rect {
                    edges: [Vec3::X, Vec3::X * 2.0]
                },
                4
            )),
            "size"
        );
        assert_eq!(key(area(Shape::Sphere { radius: 1.0 }, 0)), "samples");
        assert_eq!(
            key(area(Shape::Sphere { radius: 1.0 }, MAX_LIGHT_SAMPLES + 1)),
            "samples"
        );
    }
}
