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

use crate::error::LightingError;
use crate::validate::{direction, finite, finite3};
use glam::Vec3;
use std::f32::consts::{FRAC_PI_4, PI};
use std::sync::Arc;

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
    /// Averaged over the samples (wider highlights, light reaching round edges).
    Shape,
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
}

impl Area {
    /// Checks the shape's sizes and directions (naming the key) and normalises the normal.
    pub fn validated(mut self) -> Result<Self, LightingError> {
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
    /// (the table of the module).
    pub fn point(&self, position: Vec3, p: Vec3, [u, v]: [f32; 2]) -> Vec3 {
        match &self.shape {
            Shape::Sphere { radius } => sphere_point(position, *radius, p, u, v),
            Shape::Disk { radius, normal } => {
                let (t, b) = normal.any_orthonormal_pair();
                let [x, y] = concentric(u, v);
                position + (t * x + b * y) * *radius
            }
            Shape::Rect { edges } => position + edges[0] * (u - 0.5) + edges[1] * (v - 0.5),
            Shape::Triangles(t) => t.sample(u, v),
        }
    }
}

/// Shirley and Chiu's concentric map of the unit square onto the unit disk (it keeps strata).
fn concentric(u: f32, v: f32) -> [f32; 2] {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    if a == 0.0 && b == 0.0 {
        return [0.0, 0.0];
    }
    let (r, theta) = if a.abs() > b.abs() {
        (a, FRAC_PI_4 * (b / a))
    } else {
        (b, PI / 2.0 - FRAC_PI_4 * (a / b))
    };
    [r * theta.cos(), r * theta.sin()]
}

/// A point of the sphere (centre c, radius r) seen from p, uniform in the solid angle of the
/// cone it subtends (pbrt-v4's `Sphere::Sample` with a reference point); uniform on the sphere
/// when p is inside it.
fn sphere_point(c: Vec3, r: f32, p: Vec3, u: f32, v: f32) -> Vec3 {
    let to = c - p;
    let d2 = to.length_squared();
    let phi = 2.0 * PI * v;
    if d2 <= r * r {
        // Inside: uniform on the sphere.
        let z = 1.0 - 2.0 * u;
        let s = (1.0 - z * z).max(0.0).sqrt();
        return c + Vec3::new(s * phi.cos(), s * phi.sin(), z) * r;
    }
    let d = d2.sqrt();
    let w = to / d;
    let sin2_max = r * r / d2;
    let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
    // For a small cone, 1 − cos θ loses its digits: sin²θ directly (pbrt-v4's Taylor branch).
    let (sin2, cos) = if sin2_max < 0.000_685_23 {
        let s2 = sin2_max * u;
        (s2, (1.0 - s2).sqrt())
    } else {
        let cos = (1.0 - u) + u * cos_max;
        (1.0 - cos * cos, cos)
    };
    let sin2 = sin2.max(0.0);
    // The angle α at the centre between −w and the point: cos α from the law of cosines.
    let ds = d * cos - (r * r - d2 * sin2).max(0.0).sqrt();
    let cos_alpha = ((d2 + r * r - ds * ds) / (2.0 * d * r)).clamp(-1.0, 1.0);
    let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
    let (t, b) = w.any_orthonormal_pair();
    let dir = (t * phi.cos() + b * phi.sin()) * sin_alpha - w * cos_alpha;
    c + dir * r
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
    fn bad_shapes_name_their_key() {
        let area = |shape, samples| {
            Area {
                shape,
                samples,
                illumination: Illumination::Centre,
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
