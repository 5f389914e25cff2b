//! Generated primitives for scenes and tests, each centred on the origin with +Y up:
//! a quad and a plane in the xz-plane facing +Y, an axis-aligned box, a capped cylinder along y,
//! an icosphere (an icosahedron whose faces are split in four `level` times, vertices pushed onto
//! the sphere) and a UV sphere (`4·2^level` segments around, half as many rings).
//! All are closed, and where a shape's texture coordinates or normals break (a box's edges, a
//! sphere's or cylinder's seam) the vertices on both sides share their positions bit for bit, so
//! rays cannot slip between triangles. Every shape has texture coordinates: the quad and plane
//! [0, 1]² over their face, each box face [0, 1]², a cylinder's side u around (from +x,
//! counter-clockwise seen from above) and v up, its caps the disc mapped onto [0, 1]², spheres
//! u = φ/2π around and v = 1 − θ/π from the south pole up (the icosphere's seam split where its
//! triangles cross it).

use crate::mesh::Mesh;
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::f32::consts::PI;

/// A `width` × `depth` rectangle in the xz-plane facing +Y, with UVs over [0, 1]².
pub fn quad(width: f32, depth: f32) -> Mesh {
    let (w, d) = (width * 0.5, depth * 0.5);
    let positions = vec![
        Vec3::new(-w, 0.0, d),
        Vec3::new(w, 0.0, d),
        Vec3::new(w, 0.0, -d),
        Vec3::new(-w, 0.0, -d),
    ];
    let mut mesh = Mesh::new("quad", positions, vec![[0, 1, 2], [0, 2, 3]]);
    mesh.normals = Some(vec![Vec3::Y; 4]);
    mesh.uvs = Some(vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ]);
    mesh
}

/// A square floor of side `size`, facing +Y (a large quad).
pub fn plane(size: f32) -> Mesh {
    let mut mesh = quad(size, size);
    mesh.groups[0].name = "plane".into();
    mesh
}

/// An axis-aligned box of the given edge lengths, flat shaded, faces pointing outwards.
pub fn cuboid(size: Vec3) -> Mesh {
    let h = size * 0.5;
    let positions = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { -h.x } else { h.x },
                if i & 2 == 0 { -h.y } else { h.y },
                if i & 4 == 0 { -h.z } else { h.z },
            )
        })
        .collect();
    let faces = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    let corners: Vec<Vec3> = positions;
    // Four vertices a face, so each face has its own texture coordinates.
    let positions = faces.iter().flatten().map(|&c| corners[c]).collect();
    let triangles = (0..6u32)
        .flat_map(|f| [[4 * f, 4 * f + 1, 4 * f + 2], [4 * f, 4 * f + 2, 4 * f + 3]])
        .collect();
    let mut mesh = Mesh::new("box", positions, triangles);
    let face_uv = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
    mesh.uvs = Some((0..6).flat_map(|_| face_uv).collect());
    mesh
}

/// A cylinder of the given radius and height along y with `segments` sides and flat caps;
/// smooth normals on the side, flat on the caps.
pub fn cylinder(radius: f32, height: f32, segments: u32) -> Mesh {
    let n = segments.max(3);
    let h = height * 0.5;
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let ring = |i: u32| {
        let a = 2.0 * PI * i as f32 / n as f32;
        Vec3::new(a.cos(), 0.0, -a.sin())
    };
    let mut uvs = Vec::new();
    // Side: rings at bottom (2i) and top (2i+1) with radial normals; column n repeats column
    // 0's positions with u = 1, the seam.
    for i in 0..=n {
        let r = ring(i % n);
        positions.extend([r * radius - Vec3::Y * h, r * radius + Vec3::Y * h]);
        normals.extend([r, r]);
        let u = i as f32 / n as f32;
        uvs.extend([Vec2::new(u, 0.0), Vec2::new(u, 1.0)]);
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        let j = i + 1;
        let (b0, t0, b1, t1) = (2 * i, 2 * i + 1, 2 * j, 2 * j + 1);
        triangles.extend([[b0, b1, t1], [b0, t1, t0]]);
    }
    // Caps: their own vertices (sharing positions) so the edge stays sharp, plus a centre each.
    for (y, normal) in [(-h, -Vec3::Y), (h, Vec3::Y)] {
        let base = positions.len() as u32;
        positions.push(Vec3::new(0.0, y, 0.0));
        normals.push(normal);
        uvs.push(Vec2::splat(0.5));
        for i in 0..n {
            let r = ring(i);
            positions.push(r * radius + Vec3::new(0.0, y, 0.0));
            normals.push(normal);
            uvs.push(Vec2::new(0.5 + 0.5 * r.x, 0.5 - 0.5 * r.z));
        }
        for i in 0..n {
            let (a, b) = (base + 1 + i, base + 1 + (i + 1) % n);
            triangles.push(if y > 0.0 { [base, a, b] } else { [base, b, a] });
        }
    }
    let mut mesh = Mesh::new("cylinder", positions, triangles);
    mesh.normals = Some(normals);
    mesh.uvs = Some(uvs);
    mesh
}

/// A welded icosphere of the given radius, subdivided `level` times (20·4^level triangles),
/// with exact sphere normals.
pub fn icosphere(radius: f32, level: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut unit: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, unit: &mut Vec<Vec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                unit.push((unit[a as usize] + unit[b as usize]).normalize());
                unit.len() as u32 - 1
            })
        };
        triangles = triangles
            .iter()
            .flat_map(|&[a, b, c]| {
                let ab = midpoint(a, b, &mut unit);
                let bc = midpoint(b, c, &mut unit);
                let ca = midpoint(c, a, &mut unit);
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    let uvs = spherical_uvs(&mut unit, &mut triangles);
    let mut mesh = sphere_mesh("icosphere", radius, unit, triangles);
    mesh.uvs = Some(uvs);
    mesh
}

/// A UV sphere of the given radius with `4·2^level` segments and `2·2^level` rings; the seam's
/// column and each pole's vertex are repeated (same positions) for their texture coordinates.
pub fn uv_sphere(radius: f32, level: u32) -> Mesh {
    let segments = 4u32 << level;
    let rings = 2u32 << level;
    let mut unit = Vec::new();
    let mut uvs = Vec::new();
    // The poles: one vertex a segment, at the middle of its u range.
    for s in 0..segments {
        unit.push(Vec3::Y);
        uvs.push(Vec2::new((s as f32 + 0.5) / segments as f32, 1.0));
    }
    for r in 1..rings {
        let theta = PI * r as f32 / rings as f32;
        let first = unit.len();
        for s in 0..=segments {
            let phi = 2.0 * PI * s as f32 / segments as f32;
            let p = if s == segments {
                unit[first] // the seam: column 0's position, bit for bit
            } else {
                Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                )
            };
            unit.push(p);
            uvs.push(Vec2::new(
                s as f32 / segments as f32,
                1.0 - r as f32 / rings as f32,
            ));
        }
    }
    let south = unit.len() as u32;
    for s in 0..segments {
        unit.push(-Vec3::Y);
        uvs.push(Vec2::new((s as f32 + 0.5) / segments as f32, 0.0));
    }
    let at = |r: u32, s: u32| segments + (r - 1) * (segments + 1) + s;
    let mut triangles = Vec::new();
    for s in 0..segments {
        triangles.push([s, at(1, s), at(1, s + 1)]);
        triangles.push([south + s, at(rings - 1, s + 1), at(rings - 1, s)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (at(r, s), at(r, s + 1), at(r + 1, s), at(r + 1, s + 1));
            triangles.extend([[a, c, d], [a, d, b]]);
        }
    }
    let mut mesh = sphere_mesh("uv_sphere", radius, unit, triangles);
    mesh.uvs = Some(uvs);
    mesh
}

/// Spherical texture coordinates for the unit vertices of a sphere, u = φ/2π with
/// φ = atan2(−z, x) in [0, 2π), v = 1 − θ/π: triangles that cross the seam (their u spanning
/// more than ½) get copies of their low-u vertices at u + 1, the same positions.
fn spherical_uvs(unit: &mut Vec<Vec3>, triangles: &mut [[u32; 3]]) -> Vec<Vec2> {
    let uv = |p: Vec3| {
        let phi = (-p.z).atan2(p.x).rem_euclid(2.0 * PI);
        Vec2::new(phi / (2.0 * PI), 1.0 - p.y.clamp(-1.0, 1.0).acos() / PI)
    };
    let mut uvs: Vec<Vec2> = unit.iter().map(|&p| uv(p)).collect();
    let mut copies: HashMap<u32, u32> = HashMap::new();
    for t in triangles.iter_mut() {
        let us = t.map(|v| uvs[v as usize].x);
        let (lo, hi) = (
            us.iter().copied().fold(1.0, f32::min),
            us.iter().copied().fold(0.0, f32::max),
        );
        if hi - lo <= 0.5 {
            continue;
        }
        for v in t.iter_mut() {
            if uvs[*v as usize].x < 0.5 {
                *v = *copies.entry(*v).or_insert_with(|| {
                    unit.push(unit[*v as usize]);
                    uvs.push(uvs[*v as usize] + Vec2::X);
                    unit.len() as u32 - 1
                });
            }
        }
    }
    uvs
}

/// Scales unit-sphere vertices to `radius`, keeping them as the exact normals.
fn sphere_mesh(name: &str, radius: f32, unit: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Mesh {
    let positions = unit.iter().map(|u| *u * radius).collect();
    let mut mesh = Mesh::new(name, positions, triangles);
    mesh.normals = Some(unit);
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume by the divergence theorem: positive when every face points outwards.
    fn signed_volume(m: &Mesh) -> f32 {
        (0..m.triangle_count())
            .map(|i| {
                let [a, b, c] = m.corners(i);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Every edge of a closed, consistently wound mesh appears once in each direction, its
    /// vertices welded by position (seams repeat positions bit for bit).
    fn is_closed(m: &Mesh) -> bool {
        let key = |v: u32| {
            m.positions[v as usize]
                .to_array()
                .map(|x| (x + 0.0).to_bits())
        };
        let mut edges = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                *edges.entry((key(t[k]), key(t[(k + 1) % 3]))).or_insert(0) += 1;
            }
        }
        edges
            .iter()
            .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
    }

    #[test]
    fn closed_solids_enclose_their_analytic_volume_facing_outwards() {
        let sphere_volume = 4.0 / 3.0 * PI * 8.0;
        let ico = icosphere(2.0, 4);
        assert_eq!(ico.triangle_count(), 20 * 256);
        assert!(is_closed(&ico));
        assert!((signed_volume(&ico) / sphere_volume - 1.0).abs() < 0.01);
        let uv = uv_sphere(2.0, 4);
        assert!(is_closed(&uv));
        assert!((signed_volume(&uv) / sphere_volume - 1.0).abs() < 0.02);
        let b = cuboid(Vec3::new(1.0, 2.0, 3.0));
        assert!(is_closed(&b));
        assert!((signed_volume(&b) - 6.0).abs() < 1e-5);
        let c = cylinder(1.0, 2.0, 256);
        assert!(is_closed(&c));
        assert!((signed_volume(&c) / (2.0 * PI) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn every_shape_has_texture_coordinates_that_do_not_jump_across_a_triangle() {
        let shapes = [
            quad(1.0, 2.0),
            plane(3.0),
            cuboid(Vec3::ONE),
            cylinder(1.0, 2.0, 16),
            icosphere(1.0, 3),
            uv_sphere(1.0, 3),
        ];
        for m in &shapes {
            let uvs = m.uvs.as_ref().expect("texture coordinates");
            assert_eq!(uvs.len(), m.positions.len());
            assert!(
                uvs.iter()
                    .all(|uv| uv.cmpge(Vec2::ZERO).all() && uv.x <= 1.5 && uv.y <= 1.0)
            );
            let round = ["cylinder", "icosphere", "uv_sphere"].contains(&m.groups[0].name.as_str());
            for t in m.triangles.iter().filter(|_| round) {
                // No triangle wraps around the seam: its u lies within half a turn.
                let [a, b, c] = t.map(|v| uvs[v as usize]);
                let span = a.max(b).max(c) - a.min(b).min(c);
                assert!(span.x <= 0.5, "{:?}: {a} {b} {c}", m.groups[0].name);
            }
        }
        // A sphere's texture coordinates follow its angles: v = 1 − θ/π, u = φ/2π.
        let s = uv_sphere(1.0, 2);
        for (p, uv) in s.positions.iter().zip(s.uvs.as_ref().unwrap()) {
            assert!((uv.y - (1.0 - p.y.clamp(-1.0, 1.0).acos() / PI)).abs() < 1e-5);
        }
    }

    #[test]
    fn quad_faces_up_and_sphere_normals_are_radial() {
        let q = quad(2.0, 3.0);
        let [a, b, c] = q.corners(0);
        assert!((b - a).cross(c - a).normalize().abs_diff_eq(Vec3::Y, 1e-6));
        let s = icosphere(3.0, 2);
        for (p, n) in s.positions.iter().zip(s.normals.as_ref().unwrap()) {
            assert!((p.length() - 3.0).abs() < 1e-5);
            assert!((*p / 3.0).abs_diff_eq(*n, 1e-6));
        }
    }
}
