//! A hit's place in texture space: its (u, v) interpolated from the corners,
//! uv = uv0·(1 − b1 − b2) + uv1·b1 + uv2·b2, and the triangle's texture frame (pbrt's):
//!
//!   Δuv02 = uv0 − uv2, Δuv12 = uv1 − uv2, Δp02 = p0 − p2, Δp12 = p1 − p2,
//!   det = Δu02·Δv12 − Δv02·Δu12,
//!   ∂p/∂u = (Δv12·Δp02 − Δv02·Δp12)/det,  ∂p/∂v = (Δu02·Δp12 − Δu12·Δp02)/det,
//!
//! with `uv_per_length` = √(|uv area| / |world area|): how many (u, v) units one unit of length
//! on the surface spans (a ray cone's footprint times it is its width in texture space). A
//! triangle without texture coordinates, or whose corners share one (u, v), has uv_per_length
//! 0 and an orthonormal frame around its normal.

use crate::scene::SceneGeometry;
use glam::{Vec2, Vec3};

/// Where a hit lies in texture space, and how texture space lies on its triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvFrame {
    /// The interpolated texture coordinates.
    pub uv: Vec2,
    /// ∂p/∂u on the triangle.
    pub dpdu: Vec3,
    /// ∂p/∂v on the triangle.
    pub dpdv: Vec3,
    /// (u, v) units per unit of length on the triangle, √(uv area / area).
    pub uv_per_length: f32,
}

impl SceneGeometry {
    /// The texture coordinates of scene triangle `triangle` at barycentrics (b1, b2) (zero
    /// where its mesh has none).
    pub fn uv_at(&self, triangle: u32, b: Vec2) -> Vec2 {
        let info = &self.triangles[triangle as usize];
        if !info.textured {
            return Vec2::ZERO;
        }
        let [t0, t1, t2] = info.vertices.map(|v| self.uvs[v as usize]);
        t0 * (1.0 - b.x - b.y) + t1 * b.x + t2 * b.y
    }

    /// The texture frame of scene triangle `triangle` at barycentrics (b1, b2).
    pub fn uv_frame(&self, triangle: u32, b: Vec2) -> UvFrame {
        let info = &self.triangles[triangle as usize];
        let [p0, p1, p2] = self.corners(triangle as usize);
        let n = (p1 - p0).cross(p2 - p0);
        let basis = || {
            let (t, b) = n.normalize_or(Vec3::Z).any_orthonormal_pair();
            (t, b)
        };
        if !info.textured {
            let (dpdu, dpdv) = basis();
            return UvFrame {
                uv: Vec2::ZERO,
                dpdu,
                dpdv,
                uv_per_length: 0.0,
            };
        }
        let [t0, t1, t2] = info.vertices.map(|v| self.uvs[v as usize]);
        let uv = self.uv_at(triangle, b);
        let (d02, d12) = (t0 - t2, t1 - t2);
        let (dp02, dp12) = (p0 - p2, p1 - p2);
        let det = d02.x * d12.y - d02.y * d12.x;
        let area = n.length();
        let (dpdu, dpdv) = if det.abs() > 1e-12 && det.is_finite() {
            let inv = 1.0 / det;
            (
                (dp02 * d12.y - dp12 * d02.y) * inv,
                (dp12 * d02.x - dp02 * d12.x) * inv,
            )
        } else {
            basis()
        };
        let uv_per_length = if area > 0.0 && det.is_finite() {
            (det.abs() / area).sqrt()
        } else {
            0.0
        };
        UvFrame {
            uv,
            dpdu,
            dpdv,
            uv_per_length,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Mesh, SceneGeometry};
    use glam::{Vec2, Vec3};

    #[test]
    fn a_stretched_triangle_has_the_closed_form_frame() {
        // uv (0,0), (1,0), (0,1) on corners (0,0,0), (4,0,0), (0,0,-2).
        let mut mesh = Mesh::new(
            "t",
            vec![
                Vec3::ZERO,
                Vec3::new(4.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, -2.0),
            ],
            vec![[0, 1, 2]],
        );
        mesh.uvs = Some(vec![Vec2::ZERO, Vec2::X, Vec2::Y]);
        let mut g = SceneGeometry::new();
        g.add("t", &mesh, 0);
        let f = g.uv_frame(0, Vec2::new(0.25, 0.5));
        assert_eq!(f.uv, Vec2::new(0.25, 0.5));
        assert!((f.dpdu - Vec3::new(4.0, 0.0, 0.0)).length() < 1e-6);
        assert!((f.dpdv - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-6);
        // uv area ½, world area 4: √(½ / 4).
        assert!((f.uv_per_length - (0.5f32 / 4.0).sqrt()).abs() < 1e-6);
    }
}
