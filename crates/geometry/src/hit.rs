//! A ray p(t) = origin + t·direction, and what a closest-hit query reports about the surface it
//! meets: the distance, the triangle, its barycentric coordinates (b1, b2) with
//! p = (1 − b1 − b2)·v0 + b1·v1 + b2·v2, and the attributes interpolated with them.

use glam::{Vec2, Vec3};

/// A ray; the direction need not be unit length (t is measured in units of it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Where it goes.
    pub direction: Vec3,
}

impl Ray {
    /// A ray from `origin` along `direction`.
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        Ray { origin, direction }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }

    /// True when origin and direction are finite and the direction is not zero.
    pub fn is_valid(&self) -> bool {
        self.origin.is_finite() && self.direction.is_finite() && self.direction != Vec3::ZERO
    }
}

/// The first surface a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Index of the triangle in the scene geometry's triangle list.
    pub triangle: u32,
    /// Barycentric weights (b1, b2) of vertices 1 and 2; vertex 0 has 1 − b1 − b2.
    pub barycentrics: Vec2,
    /// The hit point, interpolated from the triangle's vertices.
    pub position: Vec3,
    /// Unit geometric normal, (v1 − v0) × (v2 − v0) normalised.
    pub geometric_normal: Vec3,
    /// Unit shading normal interpolated from the vertex normals (the geometric one when flat).
    pub shading_normal: Vec3,
    /// Interpolated texture coordinates (zero when the mesh has none).
    pub uv: Vec2,
    /// Scene-wide material index of the triangle.
    pub material: u32,
    /// Index of the placed mesh the triangle came from.
    pub mesh: u32,
    /// True when the ray arrived on the side the geometric normal points to.
    pub front_face: bool,
}

/// The minimal result of a closest-hit query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Index of the triangle in the scene geometry's triangle list.
    pub triangle: u32,
    /// Barycentric weights (b1, b2) of vertices 1 and 2.
    pub barycentrics: Vec2,
    /// Geometric normal (v1 − v0) × (v2 − v0), not normalised.
    pub normal: Vec3,
}
