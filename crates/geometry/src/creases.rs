//! Smooth normals that keep a mesh's edges, for meshes whose files give none. A vertex keeps its
//! angle-weighted normal ([`crate::normals`]) where the triangles around it meet at no more than
//! the crease angle θc ([`CREASE_DEGREES`]); at a vertex where two of them meet at more (the
//! edges of a box), each corner takes the angle-weighted sum over the triangles around the
//! vertex whose normals lie within θc of its own triangle's (3ds Max's and three.js's rule),
//! and the vertex is split into one vertex per distinct corner normal. A cube is shaded flat; a
//! finely tessellated sphere keeps its normals to the bit, and a scan changes only at its few
//! folds sharper than θc.
//!
//! A vertex needs the per-corner sums only if some triangle's normal lies more than θc/2 from
//! its vertex normal (otherwise every two lie within θc of each other): that test, over all
//! triangles in parallel, picks the few vertices worked out corner by corner.

use crate::normals::{corner_angle, face_normal};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// Triangles around a vertex meeting at more than this many degrees keep the edge between them.
pub const CREASE_DEGREES: f32 = 60.0;

/// Triangles tested per parallel task.
const TASK: usize = 1 << 14;

/// Splits the vertices of `triangles` (which refer to vertices `base..` only, whose angle-weighted
/// normals `normals` holds) where the triangles around them meet at more than the crease angle:
/// the module's rule. New vertices are appended to `positions`, `normals` and `uvs` (copies of
/// the split vertex's position and coordinates, with their corners' normal), and the triangles'
/// corners renumbered.
pub fn keep_creases(
    positions: &mut Vec<Vec3>,
    normals: &mut Vec<Vec3>,
    uvs: Option<&mut Vec<Vec2>>,
    triangles: &mut [[u32; 3]],
    base: usize,
) {
    let half = (0.5 * CREASE_DEGREES).to_radians().cos();
    let crease = CREASE_DEGREES.to_radians().cos();
    let count = positions.len() - base;
    // The vertices some triangle's normal leaves by more than θc/2, marked, then ranked in
    // order.
    let leaving: Vec<Vec<u32>> = triangles
        .par_chunks(TASK)
        .map(|run| {
            let mut out = Vec::new();
            for tri in run {
                // n·N < cos(θc/2) for the unnormalised normal c = |c|·n, without the root:
                // c·N < 0, or (c·N)² < cos²(θc/2)·|c|².
                let p = tri.map(|i| positions[i as usize]);
                let c = (p[1] - p[0]).cross(p[2] - p[0]);
                let bound = half * half * c.length_squared();
                if bound > 0.0 {
                    out.extend(tri.iter().filter(|&&v| {
                        let d = c.dot(normals[v as usize]);
                        d < 0.0 || d * d < bound
                    }));
                }
            }
            out
        })
        .collect();
    if leaving.iter().all(Vec::is_empty) {
        return;
    }
    let mut rank = vec![0u32; count];
    for &v in leaving.iter().flatten() {
        rank[v as usize - base] = 1;
    }
    let mut picked = Vec::new();
    for (i, r) in rank.iter_mut().enumerate() {
        *r = if *r == 1 {
            picked.push((base + i) as u32);
            picked.len() as u32 - 1
        } else {
            u32::MAX
        };
    }
    let rank_of = |v: u32| rank[v as usize - base];
    let mut start = vec![0u32; picked.len() + 1];
    for tri in triangles.iter() {
        for &v in tri {
            if rank_of(v) != u32::MAX {
                start[rank_of(v) as usize + 1] += 1;
            }
        }
    }
    for i in 1..start.len() {
        start[i] += start[i - 1];
    }
    // Every corner at a picked vertex: (triangle, corner, the vertex's rank).
    let mut corners = vec![(0u32, 0u8, 0u32); start[picked.len()] as usize];
    let mut next = start.clone();
    for (t, tri) in triangles.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            let r = rank_of(v);
            if r != u32::MAX {
                corners[next[r as usize] as usize] = (t as u32, k as u8, r);
                next[r as usize] += 1;
            }
        }
    }
    // Each corner's triangle normal and angle, then its normal: the sum over its vertex's
    // corners within θc, in triangle order as the vertex's own normal was summed (so a corner
    // whose neighbours all lie within θc gets that normal's bits).
    let faces: Vec<(Vec3, f32)> = corners
        .par_iter()
        .map(|&(t, k, _)| {
            // The vertex normal's own terms ([`crate::normals`]), so the sums match its bits.
            let p = triangles[t as usize].map(|i| positions[i as usize]);
            let n = face_normal(&p);
            let angle = if n == Vec3::ZERO {
                0.0
            } else {
                corner_angle(&p, k as usize)
            };
            (n, angle)
        })
        .collect();
    let corner_normals: Vec<Vec3> = corners
        .par_iter()
        .zip(&faces)
        .map(|(&(_, _, r), &(own, _))| {
            if own == Vec3::ZERO {
                return normals[picked[r as usize] as usize];
            }
            let around = &faces[start[r as usize] as usize..start[r as usize + 1] as usize];
            let mut sum = Vec3::ZERO;
            for &(n, angle) in around {
                if n != Vec3::ZERO && own.dot(n) >= crease {
                    sum += n * angle;
                }
            }
            sum.normalize_or_zero()
        })
        .collect();
    let bits = |a: Vec3| a.to_array().map(f32::to_bits);
    // The split copies (the vertex they copy, their normal), numbered from the arrays' end and
    // appended at once, so the arrays grow by exactly them.
    let first = positions.len() as u32;
    let mut copies: Vec<(u32, Vec3)> = Vec::new();
    // A vertex's distinct normals met so far and their vertices: the first keeps the vertex.
    let mut made: Vec<(Vec3, u32)> = Vec::new();
    for (r, &v) in picked.iter().enumerate() {
        let range = start[r] as usize..start[r + 1] as usize;
        made.clear();
        for (&(t, k, _), &normal) in corners[range.clone()].iter().zip(&corner_normals[range]) {
            let at = match made.iter().find(|m| bits(m.0) == bits(normal)) {
                Some(&(_, at)) => at,
                None => {
                    let at = if made.is_empty() {
                        normals[v as usize] = normal;
                        v
                    } else {
                        copies.push((v, normal));
                        first + copies.len() as u32 - 1
                    };
                    made.push((normal, at));
                    at
                }
            };
            triangles[t as usize][k as usize] = at;
        }
    }
    positions.reserve_exact(copies.len());
    normals.reserve_exact(copies.len());
    for &(v, normal) in &copies {
        positions.push(positions[v as usize]);
        normals.push(normal);
    }
    if let Some(uvs) = uvs {
        uvs.reserve_exact(copies.len());
        for &(v, _) in &copies {
            uvs.push(uvs[v as usize]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normals::angle_weighted_normals;

    /// A unit cube of 8 shared vertices and 12 triangles, facing out.
    fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32))
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (p, t)
    }

    #[test]
    fn a_cube_of_shared_vertices_is_shaded_flat() {
        let (mut p, mut t) = cube();
        let mut n = angle_weighted_normals(&p, &t);
        let mut uv: Vec<Vec2> = (0..8).map(|i| Vec2::splat(i as f32)).collect();
        keep_creases(&mut p, &mut n, Some(&mut uv), &mut t, 0);
        // Each corner of the cube is three vertices, one per face.
        assert_eq!((p.len(), n.len(), uv.len()), (24, 24, 24));
        for tri in &t {
            let q = tri.map(|i| p[i as usize]);
            let face = (q[1] - q[0]).cross(q[2] - q[0]).normalize();
            for &i in tri {
                assert!(
                    (n[i as usize] - face).length() < 1e-6,
                    "{:?}",
                    n[i as usize]
                );
            }
        }
        // The copies keep their vertex's position and coordinates.
        for i in 8..24 {
            let original = (0..8).find(|&j| p[j] == p[i]).expect("a copy");
            assert_eq!(uv[i], uv[original]);
        }
    }

    #[test]
    fn a_smooth_surface_keeps_its_normals_bit_for_bit() {
        // A bumpy grid, every two neighbouring triangles well within the crease angle.
        let side = 12;
        let p: Vec<Vec3> = (0..side * side)
            .map(|i| {
                let (x, z) = ((i % side) as f32, (i / side) as f32);
                Vec3::new(x, 0.3 * (0.7 * x).sin() * (0.5 * z).cos(), z)
            })
            .collect();
        let mut t = Vec::new();
        for z in 0..side - 1 {
            for x in 0..side - 1 {
                let i = (z * side + x) as u32;
                let s = side as u32;
                t.push([i, i + s, i + 1]);
                t.push([i + 1, i + s, i + s + 1]);
            }
        }
        let n = angle_weighted_normals(&p, &t);
        let (mut p2, mut n2, mut t2) = (p.clone(), n.clone(), t.clone());
        keep_creases(&mut p2, &mut n2, None, &mut t2, 0);
        assert_eq!((p2, t2), (p, t));
        let bits = |v: &[Vec3]| {
            v.iter()
                .map(|n| n.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&n2), bits(&n));
    }

    #[test]
    fn a_fold_beyond_the_crease_angle_splits_and_one_within_it_does_not() {
        // Two triangles sharing the edge 0–1, the second turned by `degrees` about it (the
        // angle between their normals) and reaching out to x = `reach`: the farther, the
        // smaller its corner at vertex 0, and the more vertex 0's normal leans to the first.
        let folded = |degrees: f32, reach: f32| {
            let a = degrees.to_radians();
            let p = vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(0.5, 0.0, -1.0),
                Vec3::new(reach, a.sin(), a.cos()),
            ];
            let t = vec![[0, 1, 2], [1, 0, 3]];
            let n = angle_weighted_normals(&p, &t);
            let (mut p2, mut n2, mut t2) = (p.clone(), n.clone(), t.clone());
            keep_creases(&mut p2, &mut n2, None, &mut t2, 0);
            let same = n2[..4]
                .iter()
                .zip(&n)
                .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits));
            (p2.len(), same)
        };
        assert_eq!(folded(CREASE_DEGREES + 5.0, 0.5).0, 6);
        assert_eq!(folded(CREASE_DEGREES - 5.0, 0.5), (4, true));
        // Here the second triangle's normal lies more than half the crease angle from vertex
        // 0's, so the vertex is worked out corner by corner, and still keeps its normal's bits.
        let n = angle_weighted_normals(
            &[
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(0.5, 0.0, -1.0),
                Vec3::new(3.0, 0.82, 0.57),
            ],
            &[[0, 1, 2], [1, 0, 3]],
        );
        assert!(
            n[0].dot(Vec3::new(0.0, 0.57, -0.82).normalize())
                < (0.5 * CREASE_DEGREES).to_radians().cos()
        );
        assert_eq!(folded(CREASE_DEGREES - 5.0, 3.0), (4, true));
    }
}
