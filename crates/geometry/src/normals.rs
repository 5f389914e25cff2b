//! Angle-weighted vertex normals (Thürmer & Wüthrich 1998): each triangle adds its unit normal to
//! each of its corners, weighted by the corner's interior angle, so the result does not depend on
//! how a surface happens to be tessellated.

use glam::Vec3;
use rayon::prelude::*;

/// Unit vertex normals averaged from the triangles around each vertex, weighted by corner angle.
/// A vertex that no non-degenerate triangle touches gets the zero vector.
pub fn angle_weighted_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; positions.len()];
    angle_weighted_normals_into(positions, triangles, &mut normals, 0);
    normals
}

/// The same for the vertices `base..base + out.len()`, which `triangles` alone refer to. In
/// parallel over runs of vertices, each run summing what every triangle gives its corners in
/// the run, in triangle order: the same sums, bit for bit, as one pass over the triangles.
pub(crate) fn angle_weighted_normals_into(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    out: &mut [Vec3],
    base: usize,
) {
    /// Vertices per run, at least: below it, one pass is quicker than several scans.
    const RUN: usize = 1 << 16;
    let runs = (rayon::current_num_threads() * 2)
        .min(out.len().div_ceil(RUN))
        .max(1);
    let size = out.len().div_ceil(runs).max(1);
    out.par_chunks_mut(size).enumerate().for_each(|(r, run)| {
        let lo = base + r * size;
        accumulate(positions, triangles, run, lo);
    });
}

/// The unit normal of the triangle with corners `p` (zero for one without area).
#[inline]
pub(crate) fn face_normal(p: &[Vec3; 3]) -> Vec3 {
    (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero()
}

/// The interior angle at corner k of the triangle with corners `p`: the weight of its normal
/// at that corner.
#[inline]
pub(crate) fn corner_angle(p: &[Vec3; 3], k: usize) -> f32 {
    let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
    let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
    a.dot(b).clamp(-1.0, 1.0).acos()
}

/// Adds what each triangle gives its corners among the vertices `lo..lo + out.len()`, then
/// makes each sum unit.
fn accumulate(positions: &[Vec3], triangles: &[[u32; 3]], out: &mut [Vec3], lo: usize) {
    out.iter_mut().for_each(|n| *n = Vec3::ZERO);
    let hi = lo + out.len();
    let inside = |i: u32| (lo..hi).contains(&(i as usize));
    for tri in triangles {
        if !tri.iter().any(|&i| inside(i)) {
            continue;
        }
        let p = tri.map(|i| positions[i as usize]);
        let n = face_normal(&p);
        if n == Vec3::ZERO {
            continue;
        }
        for k in 0..3 {
            if inside(tri[k]) {
                out[tri[k] as usize - lo] += n * corner_angle(&p, k);
            }
        }
    }
    out.iter_mut().for_each(|n| *n = n.normalize_or_zero());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_corner_normal_is_the_diagonal_whatever_the_tessellation() {
        // Three faces meeting at the origin; the x face is split into two triangles, the others
        // are one each. Angle weighting makes the split irrelevant: the normal is -(1,1,1)/√3.
        let p = vec![
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Z,
            Vec3::new(0.0, 1.0, 1.0),
            Vec3::X,
        ];
        let tris = vec![[0, 2, 1], [1, 2, 3], [0, 1, 4], [0, 4, 2]];
        let n = angle_weighted_normals(&p, &tris);
        let expected = -Vec3::ONE.normalize();
        assert!((n[0] - expected).length() < 1e-6, "{:?}", n[0]);
    }

    #[test]
    fn degenerate_triangles_contribute_nothing() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(2.0, 0.0, 0.0)];
        let n = angle_weighted_normals(&p, &[[0, 1, 2], [0, 1, 3]]);
        assert!((n[0] - Vec3::Z).length() < 1e-6);
        assert_eq!(n[3], Vec3::ZERO);
    }
}
