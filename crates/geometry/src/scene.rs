//! Many placed meshes merged into one triangle set, each triangle remembering the mesh it came
//! from and its scene-wide material. Degenerate triangles (zero area, or a non-finite corner) are
//! dropped here, since no ray can hit them and they only slow the BVH down.

use crate::mesh::{Group, Mesh};
use glam::{Vec2, Vec3};

/// Where a triangle's attributes live and what it is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleInfo {
    /// Indices into the scene's vertex arrays.
    pub vertices: [u32; 3],
    /// Scene-wide material index.
    pub material: u32,
    /// Index of the placed mesh.
    pub mesh: u32,
    /// Whether vertex normals are interpolated (false: flat, geometric normal).
    pub smooth: bool,
    /// Whether the mesh has texture coordinates (false: a hit's uv is zero, not looked up).
    pub textured: bool,
}

/// The merged triangles of a whole scene.
#[derive(Clone, Debug, Default)]
pub struct SceneGeometry {
    /// Vertex positions of all meshes.
    pub positions: Vec<Vec3>,
    /// Vertex normals, up to the last vertex of a smooth mesh (zero for the vertices of flat
    /// meshes before it; empty when no mesh is smooth): read only for triangles that are
    /// [`TriangleInfo::smooth`].
    pub normals: Vec<Vec3>,
    /// Vertex texture coordinates, up to the last vertex of a mesh that has them (zero for the
    /// vertices of meshes without, before it; empty when no mesh has them): read only for
    /// triangles that are [`TriangleInfo::textured`].
    pub uvs: Vec<Vec2>,
    /// Every kept triangle.
    pub triangles: Vec<TriangleInfo>,
    /// Object and group names with their triangle ranges in [`SceneGeometry::triangles`].
    pub groups: Vec<Group>,
    /// Name of each placed mesh.
    pub mesh_names: Vec<String>,
    /// How many degenerate triangles were dropped.
    pub degenerate_dropped: usize,
}

impl SceneGeometry {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Gives back the arrays' spare capacity (a big realloc is a remap, not a copy).
    pub fn shrink_to_fit(&mut self) {
        self.positions.shrink_to_fit();
        self.normals.shrink_to_fit();
        self.uvs.shrink_to_fit();
        self.triangles.shrink_to_fit();
        self.groups.shrink_to_fit();
    }

    /// Adds a placed mesh; its material ids are shifted by `material_offset`. Returns its index.
    pub fn add(&mut self, name: &str, mesh: &Mesh, material_offset: u32) -> u32 {
        let mesh_id = self.mesh_names.len() as u32;
        self.mesh_names.push(name.to_string());
        let base = self.positions.len() as u32;
        self.positions.extend(&mesh.positions);
        // A flat mesh's normals are never read: none written (the full dragon's 5 MB).
        if let Some(n) = &mesh.normals {
            self.normals.resize(base as usize, Vec3::ZERO);
            self.normals.extend(n);
        }
        if let Some(uv) = &mesh.uvs {
            self.uvs.resize(base as usize, Vec2::ZERO);
            self.uvs.extend(uv);
        }
        let smooth = mesh.normals.is_some();
        let textured = mesh.uvs.is_some();
        // Room for every triangle at once: grown by doubling, the array of the full dragon
        // was allocated five times over (49 MB) and copied for a 21 MB result.
        self.triangles.reserve(mesh.triangles.len());
        for group in &mesh.groups {
            let start = self.triangles.len();
            for i in group.triangles.clone() {
                if is_degenerate(mesh.corners(i)) {
                    self.degenerate_dropped += 1;
                    continue;
                }
                self.triangles.push(TriangleInfo {
                    vertices: mesh.triangles[i].map(|v| v + base),
                    material: mesh.material_ids[i] + material_offset,
                    mesh: mesh_id,
                    smooth,
                    textured,
                });
            }
            self.groups.push(Group {
                name: group.name.clone(),
                triangles: start..self.triangles.len(),
            });
        }
        mesh_id
    }

    /// The corner positions of triangle `i`.
    pub fn corners(&self, i: usize) -> [Vec3; 3] {
        self.triangles[i]
            .vertices
            .map(|v| self.positions[v as usize])
    }

    /// Axis-aligned bounds of all kept triangles, or `None` when there are none.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        (0..self.triangles.len())
            .flat_map(|i| self.corners(i))
            .fold(None, |acc, p| match acc {
                None => Some((p, p)),
                Some((lo, hi)) => Some((p.min(lo), p.max(hi))),
            })
    }

    /// Bytes held by the vertex and triangle arrays.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        self.positions.len() * size_of::<Vec3>()
            + self.normals.len() * size_of::<Vec3>()
            + self.uvs.len() * size_of::<Vec2>()
            + self.triangles.len() * size_of::<TriangleInfo>()
    }
}

/// True for triangles no ray can hit: zero area or a non-finite corner.
fn is_degenerate([a, b, c]: [Vec3; 3]) -> bool {
    let n = (b - a).cross(c - a);
    !(a.is_finite() && b.is_finite() && c.is_finite()) || n == Vec3::ZERO || !n.is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quad of two triangles at height `z`, with texture coordinates when `uv` is given.
    fn quad(z: f32, uv: Option<f32>) -> Mesh {
        let p = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].map(|[x, y]| Vec3::new(x, y, z));
        let mut m = Mesh::new("quad", p.to_vec(), vec![[0, 1, 2], [0, 2, 3]]);
        m.uvs = uv.map(|s| p.iter().map(|q| Vec2::new(q.x * s, q.y * s)).collect());
        m
    }

    /// Texture coordinates are kept up to the last mesh that has them, zero before it for the
    /// meshes without, and each textured triangle reads its own mesh's.
    #[test]
    fn texture_coordinates_end_with_the_last_mesh_that_has_them() {
        let mut g = SceneGeometry::new();
        g.add("plain", &quad(0.0, None), 0);
        assert!(g.uvs.is_empty());
        g.add("textured", &quad(1.0, Some(2.0)), 0);
        g.add("plain again", &quad(2.0, None), 0);
        assert_eq!(g.uvs.len(), 8);
        assert!(g.uvs[..4].iter().all(|&t| t == Vec2::ZERO));
        let centre = Vec2::splat(1.0 / 3.0);
        for (t, info) in g.triangles.iter().enumerate() {
            let uv = g.uv_at(t as u32, centre);
            if info.textured {
                let corners = info
                    .vertices
                    .map(|v| g.positions[v as usize].truncate() * 2.0);
                let expected = (corners[0] + corners[1] + corners[2]) / 3.0;
                assert!(
                    (uv - expected).length() < 1e-6,
                    "{t}: {uv} against {expected}"
                );
            } else {
                assert_eq!(uv, Vec2::ZERO);
            }
        }
        assert_eq!(g.triangles.iter().filter(|t| t.textured).count(), 2);
    }
}
