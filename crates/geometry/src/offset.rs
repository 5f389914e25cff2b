//! Moving a ray origin off the surface it starts on, so it cannot hit that surface again
//! (the method of Wächter & Binder, *Ray Tracing Gems* ch. 6). The origin is nudged along the
//! geometric normal by a fixed number of float ULPs, which scales with the position's magnitude;
//! near the world origin, where ULPs are tiny, a small fixed distance is used instead.
//! This matters because obvhs's CWBVH node test ignores `ray.tmin`. [`offset_ray_origins`] does
//! the same for sixteen origins at once, one per SIMD lane, with the same bits.

use glam::Vec3;
use wide::bytemuck::cast;
use wide::{f32x16, i32x16};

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

/// [`offset_ray_origin`] for sixteen lanes, one row per axis: lane k of the result is
/// `offset_ray_origin` of lane k of `p`, `n` and `direction`, bit for bit (the same operations,
/// each branch a per-lane selection).
#[inline]
pub fn offset_ray_origins(
    p: &[f32x16; 3],
    n: &[f32x16; 3],
    direction: &[f32x16; 3],
) -> [f32x16; 3] {
    let facing = n[0] * direction[0] + n[1] * direction[1] + n[2] * direction[2];
    let flip = facing.simd_lt(f32x16::ZERO);
    std::array::from_fn(|a| {
        let (p, n) = (p[a], flip.bitselect(-n[a], n[a]));
        let near = p + f32x16::splat(FLOAT_STEP) * n;
        // `trunc_int` saturates as `as i32` does.
        let ulps = (f32x16::splat(INT_STEP) * n).trunc_int();
        let bits: i32x16 = cast(p);
        let (up, down): (f32x16, f32x16) = (cast(bits + ulps), cast(bits - ulps));
        let far = p.simd_lt(f32x16::ZERO).bitselect(down, up);
        p.abs()
            .simd_lt(f32x16::splat(ORIGIN_ZONE))
            .bitselect(near, far)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_lanes_give_the_bits_of_one_at_a_time() {
        // Coordinates on both sides of zero and of the fixed-step zone, normals on both sides
        // of the direction, a zero normal component and the zone's own edge.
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
        ];
        let unit =
            |k: usize| Vec3::new((k as f32 * 0.37).sin(), (k as f32 * 0.91).cos(), 0.3).normalize();
        for round in 0..values.len() {
            let lane = |k: usize| {
                let v = |j: usize| values[(round + k * 3 + j) % values.len()];
                let n = if k == 5 {
                    Vec3::new(0.0, 1.0, 0.0)
                } else {
                    unit(k)
                };
                (Vec3::new(v(0), v(1), v(2)), n, unit(k + round + 1))
            };
            let rows = |f: &dyn Fn(usize) -> Vec3| {
                std::array::from_fn(|a| f32x16::new(std::array::from_fn(|k| f(k)[a])))
            };
            let wide = offset_ray_origins(
                &rows(&|k| lane(k).0),
                &rows(&|k| lane(k).1),
                &rows(&|k| lane(k).2),
            );
            for k in 0..16 {
                let (p, n, d) = lane(k);
                let one = offset_ray_origin(p, n, d);
                for a in 0..3 {
                    assert_eq!(
                        wide[a].to_array()[k].to_bits(),
                        one[a].to_bits(),
                        "lane {k} axis {a}"
                    );
                }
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
