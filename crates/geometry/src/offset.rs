//! Moving a ray origin off the surface it starts on, so it cannot hit that surface again
//! (the method of Wächter & Binder, *Ray Tracing Gems* ch. 6). The origin is nudged along the
//! geometric normal by a fixed number of float ULPs, which scales with the position's magnitude;
//! near the world origin, where ULPs are tiny, a small fixed distance is used instead.
//! Our traversal honours a ray's t_min, but a shadow or secondary ray starting exactly on a
//! surface would still meet it again at t ≈ 0 by rounding: the offset puts its origin past it.
//! Written once over a lane type ([`offset_ray_origins`]), for one origin or sixteen.

use glam::Vec3;
use lanes::{Float, V3, v3};

/// Below this magnitude a coordinate is offset by a fixed distance instead of by ULPs.
const ORIGIN_ZONE: f32 = 1.0 / 32.0;
/// The fixed distance used near the origin, per unit of normal.
const FLOAT_STEP: f32 = 1.0 / 65536.0;
/// ULPs to move per unit of normal.
const INT_STEP: f32 = 256.0;

/// Offsets `p` along the geometric normal `n`, towards the side `direction` points to.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3, direction: Vec3) -> Vec3 {
    let o = offset_ray_origins::<f32>(&p.to_array(), &n.to_array(), &direction.to_array());
    Vec3::from_array(o)
}

/// [`offset_ray_origin`] at one point or at sixteen (one per lane): each coordinate moves by
/// INT_STEP·n ULPs away from zero, or by FLOAT_STEP·n where it lies within ORIGIN_ZONE of zero,
/// with n turned to the side of the direction.
#[inline(always)]
pub fn offset_ray_origins<F: Float>(p: &V3<F>, n: &V3<F>, direction: &V3<F>) -> V3<F> {
    let zero = F::splat(0.0);
    let flip = v3::dot(n, direction).lt(zero);
    let axis = |a: usize| {
        let (p, n) = (p[a], F::select(flip, -n[a], n[a]));
        let near = p + F::splat(FLOAT_STEP) * n;
        // Moving away from zero grows the bit pattern of a positive float and shrinks a
        // negative one's.
        let ulps = F::splat(INT_STEP) * n;
        let far = F::select(p.lt(zero), p.add_ulps(-ulps), p.add_ulps(ulps));
        F::select(p.abs().lt(F::splat(ORIGIN_ZONE)), near, far)
    };
    // Written out (`array::from_fn` was an out-of-line call for the wide lanes).
    [axis(0), axis(1), axis(2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_lane_moves_by_the_stated_ulps_or_fixed_step() {
        use wide::f32x16;
        // Coordinates on both sides of zero and of the fixed-step zone, normals on both sides
        // of the direction.
        let values = [
            -3e4f32,
            -2.5,
            -1.0 / 32.0,
            -0.01,
            -0.0,
            0.0,
            0.004,
            1.0 / 32.0,
            0.7,
            9e5,
            1.0,
            -1.0,
            3.0,
            -0.02,
            0.02,
            100.0,
        ];
        let p = [
            f32x16::new(values),
            f32x16::splat(2.0),
            f32x16::splat(-0.001),
        ];
        let n = [f32x16::splat(0.6), f32x16::splat(0.0), f32x16::splat(-0.8)];
        for side in [1.0f32, -1.0] {
            let d = [f32x16::splat(side), f32x16::splat(0.0), f32x16::splat(0.0)];
            let o = offset_ray_origins(&p, &n, &d);
            for (k, &x) in values.iter().enumerate() {
                let nx = 0.6 * side;
                let want = if x.abs() < ORIGIN_ZONE {
                    x + FLOAT_STEP * nx
                } else {
                    let ulps = (INT_STEP * nx) as i32 * if x < 0.0 { -1 } else { 1 };
                    f32::from_bits((x.to_bits() as i32 + ulps) as u32)
                };
                assert_eq!(o[0].as_array()[k].to_bits(), want.to_bits(), "lane {k}");
                assert_eq!(o[1].as_array()[k], 2.0);
                let z = -0.001 + FLOAT_STEP * (-0.8 * side);
                assert_eq!(o[2].as_array()[k].to_bits(), z.to_bits());
            }
        }
    }

    #[test]
    fn moves_to_the_side_of_the_direction_and_scales_with_magnitude() {
        let n = Vec3::Y;
        for y in [-1e4f32, -3.0, -0.01, 0.0, 0.01, 2.0, 5e5] {
            let p = Vec3::new(1.0, y, -7.0);
            let up = offset_ray_origin(p, n, Vec3::Y);
            let down = offset_ray_origin(p, n, -Vec3::Y);
            assert!(up.y > p.y && down.y < p.y, "y = {y}");
            assert_eq!((up.x, up.z), (p.x, p.z));
            // The step is a bounded number of ULPs of y (or a tiny fixed step near zero).
            let step = up.y - p.y;
            assert!(step <= (y.abs() * 256.0 * f32::EPSILON).max(FLOAT_STEP * 1.01));
        }
    }
}
