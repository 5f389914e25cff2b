//! One mesh from an OBJ file's parsed chunks, made as tobj makes its models (`single_index`,
//! `triangulate`) and as penumbra has always merged them. A model ends where an `o` or `g`
//! follows faces, where `usemtl` changes the material after faces, and at the end of the file.
//! Within a model, each distinct (v, vt, vn) triple of indices is one vertex, numbered in the
//! order first used (for corners without a `vn`, also by smoothing group: a vertex is not
//! shared between groups, nor between two faces of `s off` or `s 0`, so made normals are smooth
//! only within a group; faces before any `s` are group 1); a face of n corners becomes the fan
//! (a, b, c), (a, c, d), …, and a point or a two-corner line (`l`) a degenerate triangle. A
//! model's normals are its `vn`s (made unit) when every vertex has one, else angle-weighted with
//! the edges sharper than the crease angle kept ([`crate::creases`], which appends the vertices
//! it splits); its texture coordinates the `vt`s when every vertex has one, else zeros.

use crate::creases::keep_creases;
use crate::mesh::{Group, Mesh};
use crate::normals::angle_weighted_normals_into;
use crate::obj_chunk::{Chunk, Event, EventKind, MISSING};
use glam::{Vec2, Vec3};
use std::collections::HashMap;

/// A material library as read: its materials and their names' indices.
pub(crate) type Library = (Vec<tobj::Material>, HashMap<String, usize>);

/// A mesh whose triangles' materials index `materials`, or are [`NO_MATERIAL`].
pub(crate) struct Models {
    /// The merged mesh.
    pub mesh: Mesh,
    /// The materials of every library read, in order.
    pub materials: Vec<tobj::Material>,
    /// The name of the first model with no known material, when one has none.
    pub unmaterialed: Option<String>,
    /// The first `usemtl` naming no material of the libraries read whose model has faces: its
    /// name, chunk and line within the chunk.
    pub unknown_material: Option<(String, usize, usize)>,
}

/// The material index of a triangle whose model names no known material.
pub(crate) const NO_MATERIAL: u32 = u32::MAX;

/// Builds the mesh; `library(name, chunk, line)` reads the library an `mtllib` names. Without
/// `vertex_normals` (a mesh to be shaded flat) the mesh has none: neither the file's nor the
/// angle-weighted ones made where the file gives none.
pub(crate) fn assemble(
    chunks: &[Chunk],
    vertex_normals: bool,
    mut library: impl FnMut(&str, usize, usize) -> Option<Library>,
) -> Models {
    let positions: Vec<Vec3> = gather(chunks, |c| &c.positions, |p| Vec3::from_array(*p));
    let texcoords: Vec<Vec2> = gather(chunks, |c| &c.texcoords, |t| Vec2::from_array(*t));
    // The file's normals are read only for a mesh that keeps them.
    let normals: Vec<Vec3> = if vertex_normals {
        gather(chunks, |c| &c.normals, |n| Vec3::from_array(*n))
    } else {
        Vec::new()
    };
    let faces: usize = chunks.iter().map(|c| c.arity.len()).sum();
    let corners: usize = chunks.iter().map(|c| c.corners.len()).sum();
    let mut b = Builder {
        positions: &positions,
        texcoords: &texcoords,
        normals: &normals,
        slot: vec![u32::MAX; positions.len()],
        // Most files make one model vertex per position: room for that many from the start
        // (reserved room is not memory until written).
        keys: Vec::with_capacity(positions.len()),
        next: Vec::with_capacity(positions.len()),
        mesh: Mesh {
            positions: Vec::with_capacity(positions.len()),
            normals: vertex_normals.then(|| Vec::with_capacity(positions.len())),
            // Without `vt` lines no corner has one: no zero uvs written, to be dropped.
            uvs: (!texcoords.is_empty()).then(|| Vec::with_capacity(positions.len())),
            triangles: Vec::with_capacity(corners.saturating_sub(2 * faces).max(faces)),
            ..Mesh::default()
        },
        base: 0,
        first_triangle: 0,
        real_uvs: 0,
        real_normals: 0,
        any_uvs: false,
        name: "unnamed_object".to_string(),
        material: None,
        unmaterialed: None,
        asked: None,
        unknown_material: None,
        smoothing: 1,
        faces: 0,
    };
    let mut materials = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    // One face's corners, gathered from the chunk's columns.
    let mut face = Vec::new();
    for (c, chunk) in chunks.iter().enumerate() {
        let mut events = chunk.events.iter().peekable();
        let mut corner = 0;
        for (f, &n) in chunk.arity.iter().enumerate() {
            while let Some(e) = events.next_if(|e| e.face == f) {
                b.event(e, c, &mut materials, &mut names, &mut library);
            }
            let n = n as usize;
            face.clear();
            face.extend((corner..corner + n).map(|i| chunk.corners.get(i)));
            b.face(&face);
            corner += n;
        }
        for e in events {
            b.event(e, c, &mut materials, &mut names, &mut library);
        }
    }
    b.end_model();
    let mut mesh = b.mesh;
    if !b.any_uvs {
        mesh.uvs = None;
    }
    Models {
        mesh,
        materials,
        unmaterialed: b.unmaterialed,
        unknown_material: b.unknown_material,
    }
}

/// One of the chunks' vertex arrays, concatenated.
fn gather<T, U>(
    chunks: &[Chunk],
    part: impl Fn(&Chunk) -> &Vec<T>,
    make: impl Fn(&T) -> U,
) -> Vec<U> {
    let mut out = Vec::with_capacity(chunks.iter().map(|c| part(c).len()).sum());
    for c in chunks {
        out.extend(part(c).iter().map(&make));
    }
    out
}

/// The mesh so far and the model being made.
struct Builder<'a> {
    /// Every `v` of the file.
    positions: &'a [Vec3],
    /// Every `vt`.
    texcoords: &'a [Vec2],
    /// Every `vn`.
    normals: &'a [Vec3],
    /// Per `v`: the model's last vertex made from it, or `u32::MAX`.
    slot: Vec<u32>,
    /// The (v, vt, vn, smoothing tag) of each of the model's vertices.
    keys: Vec<[i32; 4]>,
    /// Per model vertex: the one made before it from the same `v`, or `u32::MAX`.
    next: Vec<u32>,
    /// The merged mesh.
    mesh: Mesh,
    /// The model's first vertex in the mesh.
    base: usize,
    /// The model's first triangle.
    first_triangle: usize,
    /// The model's vertices with a `vt`.
    real_uvs: usize,
    /// The model's vertices with a `vn`.
    real_normals: usize,
    /// Whether some model had texture coordinates.
    any_uvs: bool,
    /// The model's name.
    name: String,
    /// The model's material.
    material: Option<usize>,
    /// The first model with no known material.
    unmaterialed: Option<String>,
    /// The `usemtl` in force when it names no known material: name, chunk, line.
    asked: Option<(String, usize, usize)>,
    /// The first such `usemtl` that faces followed.
    unknown_material: Option<(String, usize, usize)>,
    /// The smoothing group in force (0: none; 1 before any `s`).
    smoothing: i32,
    /// Faces so far (a face without a smoothing group shares no vertex with another).
    faces: u32,
}

impl Builder<'_> {
    /// Applies an `o`, `g`, `usemtl` or `mtllib` statement.
    fn event(
        &mut self,
        e: &Event,
        chunk: usize,
        materials: &mut Vec<tobj::Material>,
        names: &mut HashMap<String, usize>,
        library: &mut impl FnMut(&str, usize, usize) -> Option<Library>,
    ) {
        let has_faces = self.mesh.triangles.len() > self.first_triangle;
        match e.kind {
            EventKind::Group => {
                if has_faces {
                    self.end_model();
                }
                self.name = if e.text.is_empty() {
                    "unnamed_object".into()
                } else {
                    e.text.clone()
                };
            }
            EventKind::UseMaterial => {
                let wanted = names.get(&e.text).copied();
                if self.material != wanted && has_faces {
                    self.end_model();
                }
                self.material = wanted;
                self.asked = (wanted.is_none() && !e.text.is_empty())
                    .then(|| (e.text.clone(), chunk, e.line));
            }
            EventKind::Smoothing => {
                // `s off` and `s 0` end smoothing; any other group number (or word) starts one.
                self.smoothing = match e.text.as_str() {
                    "off" | "0" => 0,
                    t => t.parse::<i32>().ok().filter(|&g| g > 0).unwrap_or(1),
                };
            }
            EventKind::Library => {
                if let Some((mut more, map)) = library(&e.text, chunk, e.line) {
                    let offset = materials.len();
                    materials.append(&mut more);
                    names.extend(map.into_iter().map(|(k, v)| (k, v + offset)));
                }
            }
        }
    }

    /// Adds one face's triangles.
    fn face(&mut self, corners: &[[i32; 3]]) {
        self.faces = self.faces.wrapping_add(1);
        // The smoothing tag of a corner without a normal: its group, or, without one, this
        // face alone (its corners shared only within it).
        let tag = match self.smoothing {
            0 => -1 - (self.faces & 0x7fff_ffff) as i32,
            g => g,
        };
        let key = |c: &[i32; 3]| [c[0], c[1], c[2], if c[2] == MISSING { tag } else { 0 }];
        let a = self.vertex(key(&corners[0]));
        match corners {
            [_] => self.triangle([a; 3]),
            [_, b] => {
                let b = self.vertex(key(b));
                self.triangle([a, b, b]);
            }
            [_, b, rest @ ..] => {
                let mut previous = self.vertex(key(b));
                for c in rest {
                    let c = self.vertex(key(c));
                    self.triangle([a, previous, c]);
                    previous = c;
                }
            }
            [] => {}
        }
    }

    /// Adds a triangle of model vertices.
    fn triangle(&mut self, t: [u32; 3]) {
        let base = self.base as u32;
        self.mesh.triangles.push(t.map(|i| i + base));
    }

    /// The model vertex of a corner, made on its first use.
    fn vertex(&mut self, key: [i32; 4]) -> u32 {
        let v = key[0] as usize;
        let mut i = self.slot[v];
        while i != u32::MAX {
            if self.keys[i as usize] == key {
                return i;
            }
            i = self.next[i as usize];
        }
        let made = self.keys.len() as u32;
        self.keys.push(key);
        self.next.push(self.slot[v]);
        self.slot[v] = made;
        self.mesh.positions.push(self.positions[v]);
        let uv = (key[1] != MISSING).then(|| self.texcoords[key[1] as usize]);
        self.real_uvs += uv.is_some() as usize;
        if let Some(uvs) = self.mesh.uvs.as_mut() {
            uvs.push(uv.unwrap_or(Vec2::ZERO));
        }
        if let Some(normals) = self.mesh.normals.as_mut() {
            let n = (key[2] != MISSING).then(|| self.normals[key[2] as usize]);
            self.real_normals += n.is_some() as usize;
            normals.push(n.unwrap_or(Vec3::ZERO));
        }
        made
    }

    /// Ends the model: its normals, texture coordinates, material and group.
    fn end_model(&mut self) {
        let (base, end) = (self.base, self.mesh.positions.len());
        let count = end - base;
        let first = self.first_triangle;
        let last = self.mesh.triangles.len();
        let Mesh {
            positions,
            normals,
            uvs,
            triangles,
            ..
        } = &mut self.mesh;
        if let Some(normals) = normals.as_mut() {
            if self.real_normals == count {
                normals[base..]
                    .iter_mut()
                    .for_each(|n| *n = n.normalize_or_zero());
            } else {
                angle_weighted_normals_into(
                    positions,
                    &triangles[first..],
                    &mut normals[base..],
                    base,
                );
                // Edges sharper than the crease angle kept: vertices split, appended.
                keep_creases(
                    positions,
                    normals,
                    uvs.as_mut(),
                    &mut triangles[first..],
                    base,
                );
            }
        }
        if let Some(uvs) = self.mesh.uvs.as_mut()
            && self.real_uvs != count
        {
            uvs[base..].iter_mut().for_each(|t| *t = Vec2::ZERO);
        }
        self.any_uvs |= self.real_uvs > 0;
        let material = match self.material {
            Some(i) => i as u32,
            None => {
                self.unmaterialed.get_or_insert_with(|| self.name.clone());
                if self.unknown_material.is_none() {
                    self.unknown_material.clone_from(&self.asked);
                }
                NO_MATERIAL
            }
        };
        self.mesh
            .material_ids
            .extend(std::iter::repeat_n(material, last - first));
        match self.mesh.groups.last_mut() {
            Some(g) if g.name == self.name && g.triangles.end == first => g.triangles.end = last,
            _ => self.mesh.groups.push(Group {
                name: self.name.clone(),
                triangles: first..last,
            }),
        }
        for key in self.keys.drain(..) {
            self.slot[key[0] as usize] = u32::MAX;
        }
        self.next.clear();
        self.base = self.mesh.positions.len();
        self.first_triangle = last;
        self.real_uvs = 0;
        self.real_normals = 0;
    }
}
