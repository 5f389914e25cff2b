//! Three-vectors over a lane type: `[F; 3]`, one row per axis or colour channel. Each helper
//! takes glam's operations in glam's order (`Vec3::dot` sums x, y, z left to right;
//! `normalize` multiplies by 1 / sqrt(v·v)), so that the scalar instance gives glam's bits.

use crate::Float;
use glam::Vec3;
use wide::f32x16;

/// A three-vector over the lane type `F`.
pub type V3<F> = [F; 3];

/// `v` in every lane.
#[inline(always)]
pub fn splat<F: Float>(v: Vec3) -> V3<F> {
    [F::splat(v.x), F::splat(v.y), F::splat(v.z)]
}

/// a·b, as [`Vec3::dot`] sums it.
#[inline(always)]
pub fn dot<F: Float>(a: &V3<F>, b: &V3<F>) -> F {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a + b.
#[inline(always)]
pub fn add<F: Float>(a: &V3<F>, b: &V3<F>) -> V3<F> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a − b.
#[inline(always)]
pub fn sub<F: Float>(a: &V3<F>, b: &V3<F>) -> V3<F> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a·s, channel by channel.
#[inline(always)]
pub fn scale<F: Float>(a: &V3<F>, s: F) -> V3<F> {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a·b, channel by channel (a colour times a colour).
#[inline(always)]
pub fn mul<F: Float>(a: &V3<F>, b: &V3<F>) -> V3<F> {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

/// −a.
#[inline(always)]
pub fn neg<F: Float>(a: &V3<F>) -> V3<F> {
    [-a[0], -a[1], -a[2]]
}

/// Per lane, `a` where `m` holds and `b` elsewhere.
#[inline(always)]
pub fn select<F: Float>(m: F::Mask, a: &V3<F>, b: &V3<F>) -> V3<F> {
    [
        F::select(m, a[0], b[0]),
        F::select(m, a[1], b[1]),
        F::select(m, a[2], b[2]),
    ]
}

/// `a` where `m` holds, +0 elsewhere: added to a sum (never −0 where the tracer uses it), it
/// leaves the sum as it is, as a pixel that skips the addition would.
#[inline(always)]
pub fn only<F: Float>(m: F::Mask, a: &V3<F>) -> V3<F> {
    select(m, a, &[F::splat(0.0); 3])
}

/// The reciprocal length 1 / sqrt(v·v), as [`Vec3::length_recip`].
#[inline(always)]
pub fn length_recip<F: Float>(v: &V3<F>) -> F {
    F::splat(1.0) / dot(v, v).sqrt()
}

/// v / |v|, as [`Vec3::normalize`] works it out.
#[inline(always)]
pub fn normalize<F: Float>(v: &V3<F>) -> V3<F> {
    scale(v, length_recip(v))
}

/// v / |v| where the reciprocal length is finite and positive, `fallback` elsewhere, as
/// [`Vec3::normalize_or`] (and so `try_normalize` and `normalize_or_zero`) decide.
#[inline(always)]
pub fn normalize_or<F: Float>(v: &V3<F>, fallback: &V3<F>) -> V3<F> {
    let rcp = length_recip(v);
    let ok = rcp.lt(F::splat(f32::INFINITY)) & rcp.gt(F::splat(0.0));
    select(ok, &scale(v, rcp), fallback)
}

/// The scalar instance as a glam vector.
#[inline(always)]
pub fn to_vec3(v: &V3<f32>) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// Lane `k` of sixteen-lane rows.
#[inline(always)]
pub fn lane(rows: &V3<f32x16>, k: usize) -> Vec3 {
    Vec3::new(
        rows[0].as_array()[k],
        rows[1].as_array()[k],
        rows[2].as_array()[k],
    )
}

/// Rows from plain arrays, one per axis.
#[inline(always)]
pub fn rows(a: &[[f32; 16]; 3]) -> V3<f32x16> {
    a.map(f32x16::new)
}

/// Rows as plain arrays, one per axis.
#[inline(always)]
pub fn arrays(r: &V3<f32x16>) -> [[f32; 16]; 3] {
    r.map(|c| c.to_array())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bits(v: Vec3) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    #[test]
    fn the_scalar_instance_is_glams_arithmetic() {
        let vs = [
            Vec3::new(0.3, -1.7, 2.2),
            Vec3::new(1e-20, 3e-21, 0.0),
            Vec3::ZERO,
            Vec3::new(f32::NAN, 1.0, 0.0),
            Vec3::new(1e30, 1e30, -1e30),
        ];
        for &v in &vs {
            let r = v.to_array();
            assert_eq!(dot(&r, &r).to_bits(), v.dot(v).to_bits());
            if v.try_normalize().is_some() {
                assert_eq!(bits(to_vec3(&normalize(&r))), bits(v.normalize()));
            }
            let n = normalize_or(&r, &[0.0; 3]);
            assert_eq!(bits(to_vec3(&n)), bits(v.normalize_or_zero()));
            let fallback = Vec3::X.to_array();
            let t = to_vec3(&normalize_or(&r, &fallback));
            assert_eq!(bits(t), bits(v.try_normalize().unwrap_or(Vec3::X)));
        }
    }
}
