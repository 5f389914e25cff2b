//! A triangle mesh: shared vertex positions, per-vertex shading normals (or none, for flat
//! shading, where the geometric normal e1 × e2 is used), optional texture coordinates, a material
//! index per triangle and named groups of consecutive triangles.

use crate::normals::angle_weighted_normals;
use crate::transform::Transform;
use glam::{Vec2, Vec3};
use std::ops::Range;

/// A named run of consecutive triangles (an OBJ `o` or `g`, or a generated primitive).
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The object or group name.
    pub name: String,
    /// The triangles of the group, as indices into [`Mesh::triangles`].
    pub triangles: Range<usize>,
}

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Unit shading normals, one per vertex; `None` means flat shading.
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinates, one per vertex, when the source had them.
    pub uvs: Option<Vec<Vec2>>,
    /// Vertex indices of each triangle, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Material index of each triangle (into the material list that came with the mesh).
    pub material_ids: Vec<u32>,
    /// Named triangle ranges, in order, covering every triangle.
    pub groups: Vec<Group>,
}

impl Mesh {
    /// A mesh of one group from positions and triangles, all with material 0, flat shaded.
    pub fn new(name: &str, positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Self {
        let n = triangles.len();
        Mesh {
            positions,
            normals: None,
            uvs: None,
            material_ids: vec![0; n],
            groups: vec![Group {
                name: name.to_string(),
                triangles: 0..n,
            }],
            triangles,
        }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `i`.
    pub fn corners(&self, i: usize) -> [Vec3; 3] {
        self.triangles[i].map(|v| self.positions[v as usize])
    }

    /// Computes smooth shading normals by angle-weighted averaging, replacing any present.
    pub fn with_smooth_normals(mut self) -> Self {
        self.normals = Some(angle_weighted_normals(&self.positions, &self.triangles));
        self
    }

    /// Drops the shading normals so the mesh is shaded flat with its geometric normals.
    pub fn with_flat_shading(mut self) -> Self {
        self.normals = None;
        self
    }

    /// Sets every triangle's material index.
    pub fn with_material(mut self, id: u32) -> Self {
        self.material_ids.iter_mut().for_each(|m| *m = id);
        self
    }

    /// Applies an affine transform to positions and (by the inverse transpose) normals.
    pub fn transformed(mut self, t: &Transform) -> Self {
        let m = t.matrix();
        let n = t.normal_matrix();
        self.positions
            .iter_mut()
            .for_each(|p| *p = m.transform_point3(*p));
        if let Some(normals) = &mut self.normals {
            normals
                .iter_mut()
                .for_each(|v| *v = n.mul_vec3(*v).normalize_or_zero());
        }
        // A mirroring transform turns the winding inside out: flip it back so fronts stay fronts.
        if m.matrix3.determinant() < 0.0 {
            self.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        }
        self
    }

    /// Axis-aligned bounds (min, max) of the positions, or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))),
        )
    }
}
