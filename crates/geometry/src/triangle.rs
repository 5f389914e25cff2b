//! Ray–triangle intersection (Möller & Trumbore 1997) on obvhs's `RtTriangle` layout
//! (v0, e1 = v0 − v1, e2 = v2 − v0, ng = e1 × e2): with c = v0 − o, r = d × c and
//! det = ng·d, the barycentrics are b1 = r·e2 / det, b2 = r·e1 / det and t = ng·c / det.
//!
//! obvhs's own `intersect` tests the barycentrics' sign bits, so it rejects an exact −0.0 and a
//! ray through the shared diagonal of an axis-aligned quad misses both triangles. And rounding
//! leaves the barycentrics of a ray through a shared vertex a few ULPs below zero on *every*
//! neighbour, so the ray slips through. Here each edge test accepts b ≥ −[`EDGE_TOLERANCE`]:
//! triangles overlap their neighbours by a millionth of their size, which closes the cracks
//! (Embree's watertightness criterion holds) and changes no visible hit. NaN is still rejected.

#[cfg(test)]
use obvhs::{ray::Ray, rt_triangle::RtTriangle};

/// How far below zero a barycentric coordinate may be and still count as inside.
pub(crate) const EDGE_TOLERANCE: f32 = 1e-6;

/// The ray parameter of the hit within [tmin, tmax], or `f32::INFINITY` for a miss: the scalar
/// reference that [`crate::tri4`]'s four-lane kernel is checked against.
#[cfg(test)]
pub(crate) fn intersect(tri: &RtTriangle, ray: &Ray) -> f32 {
    let c = tri.v0 - ray.origin;
    let r = ray.direction.cross(c);
    let det = tri.ng.dot(ray.direction);
    let inv_det = 1.0 / det;
    let b1 = r.dot(tri.e2) * inv_det;
    let b2 = r.dot(tri.e1) * inv_det;
    let b0 = 1.0 - b1 - b2;
    if b1 >= -EDGE_TOLERANCE && b2 >= -EDGE_TOLERANCE && b0 >= -EDGE_TOLERANCE && det != 0.0 {
        let t = tri.ng.dot(c) * inv_det;
        if t >= ray.tmin && t <= ray.tmax {
            return t;
        }
    }
    f32::INFINITY
}
