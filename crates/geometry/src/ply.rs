//! Stanford PLY meshes (ASCII, binary little- or big-endian; plain or gzip-compressed), the
//! Stanford scans' own format and pbrt's for large meshes, read through `ply-rs-bw`. The
//! `vertex` element gives x, y, z and, where present, nx, ny, nz (made unit) and u, v (or s, t);
//! the `face` element's `vertex_indices` (or `vertex_index`) lists are fan-triangulated as OBJ
//! polygons are. Other elements are read past. One group, the default material; meshes without
//! normals get angle-weighted smooth ones, their edges sharper than the crease angle kept
//! ([`crate::creases`]). Bad input is an error naming the file.

use crate::creases::keep_creases;
use crate::error::ObjError;
use crate::mesh::{Group, Mesh};
use crate::mtl::MtlMaterial;
use crate::normals::angle_weighted_normals;
use crate::obj::LoadedObj;
use crate::ply_errors::{Start, payload_error};
use glam::{Vec2, Vec3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{Property, PropertyAccess};
use std::io::Read;
use std::path::Path;

/// One `vertex` record: the properties penumbra reads, as they come.
#[derive(Default)]
struct Vertex {
    p: [f32; 3],
    n: [Option<f32>; 3],
    uv: [Option<f32>; 2],
}

/// One `face` record's corner indices (negative ones kept, to be refused).
#[derive(Default)]
struct Face(Vec<i64>);

/// A record of an element penumbra does not read.
struct Other;

/// A scalar property as a number.
fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => v as f64,
        Property::UChar(v) => v as f64,
        Property::Short(v) => v as f64,
        Property::UShort(v) => v as f64,
        Property::Int(v) => v as f64,
        Property::UInt(v) => v as f64,
        Property::Float(v) => v as f64,
        Property::Double(v) => v,
        _ => return None,
    })
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }
    fn set_property(&mut self, key: &str, property: Property) {
        let Some(x) = scalar(&property) else { return };
        let x = x as f32;
        match key {
            "x" => self.p[0] = x,
            "y" => self.p[1] = x,
            "z" => self.p[2] = x,
            "nx" => self.n[0] = Some(x),
            "ny" => self.n[1] = Some(x),
            "nz" => self.n[2] = Some(x),
            "u" | "s" | "texture_u" => self.uv[0] = Some(x),
            "v" | "t" | "texture_v" => self.uv[1] = Some(x),
            _ => {}
        }
    }
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face::default()
    }
    fn set_property(&mut self, key: &str, property: Property) {
        if key != "vertex_indices" && key != "vertex_index" {
            return;
        }
        self.0 = match property {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => Vec::new(),
        };
    }
}

impl PropertyAccess for Other {
    fn new() -> Self {
        Other
    }
}

/// Loads a `.ply` or `.ply.gz` file.
pub fn load_ply(path: impl AsRef<Path>) -> Result<LoadedObj, ObjError> {
    load_ply_for(path, true)
}

/// [`load_ply`], with vertex normals only if `vertex_normals` (as [`crate::load_mesh_for`]).
pub(crate) fn load_ply_for(
    path: impl AsRef<Path>,
    vertex_normals: bool,
) -> Result<LoadedObj, ObjError> {
    let path = path.as_ref();
    let bad = |message: String| ObjError::Format {
        path: path.to_path_buf(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|source| ObjError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .read_to_end(&mut out)
            .map_err(|e| bad(format!("cannot decompress it: {e}")))?;
        out
    } else {
        bytes
    };
    let mut reader = std::io::BufReader::new(&bytes[..]);
    let header = Parser::<Vertex>::new()
        .read_header(&mut reader)
        .map_err(|e| bad(format!("not a PLY header: {e}")))?;
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    // An ASCII file's entries are a line each, after the header's lines.
    let ascii = header.encoding == ply_rs_bw::ply::Encoding::Ascii;
    let header_lines = header_line_count(&bytes);
    let mut line = ascii.then_some(header_lines + 1);
    for element in header.elements.values() {
        let start = Start { line };
        let what = |e: std::io::Error| bad(payload_error(&e, element, start));
        line = line.map(|l| l + element.count);
        match element.name.as_str() {
            "vertex" => {
                vertices = Parser::<Vertex>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(what)?
            }
            "face" => {
                faces = Parser::<Face>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(what)?
            }
            _ => {
                Parser::<Other>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(what)?;
            }
        }
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("ply");
    let name = name.split('.').next().unwrap_or(name);
    mesh_of(name, &vertices, &faces, vertex_normals)
        .map_err(bad)
        .map(|mesh| LoadedObj {
            mesh,
            materials: vec![MtlMaterial::fallback()],
            warnings: Vec::new(),
        })
}

/// The lines of a PLY header, `end_header`'s included (0 if it has none).
fn header_line_count(bytes: &[u8]) -> usize {
    let key = b"end_header";
    bytes
        .windows(key.len())
        .position(|w| w == key)
        .map_or(0, |at| {
            bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1
        })
}

/// The mesh (one group, `name`) of the records, or what is wrong with them.
fn mesh_of(
    name: &str,
    vertices: &[Vertex],
    faces: &[Face],
    vertex_normals: bool,
) -> Result<Mesh, String> {
    if let Some(i) = vertices
        .iter()
        .position(|v| v.p.iter().any(|x| !x.is_finite()))
    {
        return Err(format!("vertex {i} is not a finite point"));
    }
    let n = vertices.len();
    let mut triangles = Vec::with_capacity(faces.len());
    for (f, face) in faces.iter().enumerate() {
        if let Some(&i) = face.0.iter().find(|&&i| i < 0 || i as usize >= n) {
            return Err(format!(
                "face {f} refers to vertex {i}, but the file has {n} (0..{n})"
            ));
        }
        if face.0.len() < 3 {
            return Err(format!(
                "face {f} has {} corners, at least 3 expected",
                face.0.len()
            ));
        }
        let c: Vec<u32> = face.0.iter().map(|&i| i as u32).collect();
        triangles.extend((2..c.len()).map(|k| [c[0], c[k - 1], c[k]]));
    }
    if triangles.is_empty() {
        return Err("it has no faces: expected a `face` element with `vertex_indices`".into());
    }
    let mut positions: Vec<Vec3> = vertices.iter().map(|v| Vec3::from_array(v.p)).collect();
    let mut uvs: Option<Vec<Vec2>> = vertices
        .iter()
        .all(|v| v.uv.iter().all(Option::is_some))
        .then(|| {
            vertices
                .iter()
                .map(|v| Vec2::from_array(v.uv.map(|x| x.unwrap_or(0.0))))
                .collect()
        });
    let normals = if !vertex_normals {
        None
    } else if vertices.iter().all(|v| v.n.iter().all(Option::is_some)) {
        Some(
            vertices
                .iter()
                .map(|v| Vec3::from_array(v.n.map(|x| x.unwrap_or(0.0))).normalize_or_zero())
                .collect(),
        )
    } else {
        let mut made = angle_weighted_normals(&positions, &triangles);
        // Edges sharper than the crease angle kept: vertices split, appended.
        keep_creases(&mut positions, &mut made, uvs.as_mut(), &mut triangles, 0);
        Some(made)
    };
    let count = triangles.len();
    Ok(Mesh {
        positions,
        normals,
        uvs,
        material_ids: vec![0; count],
        groups: vec![Group {
            name: name.into(),
            triangles: 0..count,
        }],
        triangles,
    })
}
