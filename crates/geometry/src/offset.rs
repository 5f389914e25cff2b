//! Moving a ray origin off the surface it starts on, so it cannot hit that surface again
//! (the method of Wächter & Binder, *Ray Tracing Gems* ch. 6). The origin is nudged along the
//! geometric normal by a fixed number of float ULPs, which scales with the position's magnitude;
//! near the world origin, where ULPs are tiny, a small fixed distance is used instead.
//! This matters because obvhs's CWBVH node test ignores `ray.tmin`.

use glam::Vec3;

/// Below this magnitude a coordinate is offset by a fixed distance instead of by ULPs.
const ORIGIN_ZONE: f32 = 1.0 / 32.0;
/// The fixed distance used near the origin, per unit of normal.
const FLOAT_STEP: f32 = 1.0 / 65536.0;
/// ULPs to move per unit of normal.
const INT_STEP: f32 = 256.0;

/// Offsets `p` along the geometric normal `n`, towards the side `direction` points to.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3, direction: Vec3) -> Vec3 {
    let n = if n.dot(direction) < 0.0 { -n } else { n };
    let offset = |p: f32, n: f32| -> f32 {
        if p.abs() < ORIGIN_ZONE {
            return p + FLOAT_STEP * n;
        }
        let ulps = (INT_STEP * n) as i32;
        // Moving away from zero grows the bit pattern of a positive float and shrinks a negative one.
        let step = if p < 0.0 { -ulps } else { ulps };
        f32::from_bits((p.to_bits() as i32).wrapping_add(step) as u32)
    };
    Vec3::new(offset(p.x, n.x), offset(p.y, n.y), offset(p.z, n.z))
}

#[cfg(test)]
mod tests {
    use super::*;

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
