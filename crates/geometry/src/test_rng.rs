//! Unit tests' random numbers: a 64-bit linear congruential generator (Knuth's MMIX constants),
//! its top 24 bits mapped to [−1, 1), so that a test's inputs are the same on every run; and
//! the triangle soups the build tests make from them.

use glam::Vec3A;
use obvhs::triangle::Triangle;

/// An endless stream of numbers in [−1, 1) from `seed`.
pub(crate) fn signed_uniforms(mut seed: u64) -> impl FnMut() -> f32 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }
}

/// `n` triangles from `seed`, their centres in a cube of half-width `extent`, their corners
/// within `size` of their centres.
pub(crate) fn triangle_soup(n: usize, seed: u64, extent: f32, size: f32) -> Vec<Triangle> {
    let mut u = signed_uniforms(seed);
    let mut p = move |s: f32| Vec3A::new(u() * s, u() * s, u() * s);
    (0..n)
        .map(|_| {
            let c = p(extent);
            Triangle {
                v0: c + p(size),
                v1: c + p(size),
                v2: c + p(size),
            }
        })
        .collect()
}

/// A soup's triangles as a scene, each its own three vertices, in the soup's order, with
/// material 0 (none is degenerate: the soup's corners are random in three dimensions).
pub(crate) fn soup_scene(tris: &[Triangle]) -> crate::scene::SceneGeometry {
    let mut g = crate::scene::SceneGeometry::new();
    add_soup(&mut g, tris, 0);
    assert_eq!(g.triangles.len(), tris.len());
    g
}

/// Adds a soup's triangles to `g` as one flat mesh, each its own three vertices, its materials
/// shifted by `material`.
pub(crate) fn add_soup(g: &mut crate::scene::SceneGeometry, tris: &[Triangle], material: u32) {
    let positions = tris
        .iter()
        .flat_map(|t| [t.v0, t.v1, t.v2].map(glam::Vec3::from))
        .collect();
    let faces = (0..tris.len() as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    g.add(
        "soup",
        &crate::mesh::Mesh::new("soup", positions, faces),
        material,
    );
}
