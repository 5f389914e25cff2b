//! Wavefront OBJ (plain or gzip-compressed) with its MTL libraries, through `tobj`: polygons are
//! fan-triangulated and vertices single-indexed, every object and group becomes a named triangle
//! range, and meshes without normals get angle-weighted smooth ones. A missing or broken MTL is a
//! warning with the default material; a malformed OBJ is an error naming the file and the line.

use crate::error::ObjError;
use crate::mesh::{Group, Mesh};
use crate::mtl::{MtlMaterial, MtlSource};
use crate::normals::angle_weighted_normals;
use glam::{Vec2, Vec3};
use std::cell::RefCell;
use std::io::Read;
use std::path::Path;

/// The result of loading an OBJ: one mesh, its materials, and any warnings.
#[derive(Clone, Debug)]
pub struct LoadedObj {
    /// All the file's triangles; `material_ids` index [`LoadedObj::materials`].
    pub mesh: Mesh,
    /// The materials the mesh refers to (the default material last, when some face has none).
    pub materials: Vec<MtlMaterial>,
    /// Problems that did not stop loading, such as a missing MTL file.
    pub warnings: Vec<String>,
}

/// Loads an `.obj` or `.obj.gz` file; MTL and texture paths are relative to its folder.
pub fn load_obj(path: impl AsRef<Path>) -> Result<LoadedObj, ObjError> {
    let path = path.as_ref();
    let io = |source| ObjError::Io {
        path: path.to_path_buf(),
        source,
    };
    let bytes = std::fs::read(path).map_err(io)?;
    let text = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut s = String::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_string(&mut s)
            .map_err(io)?;
        s
    } else {
        String::from_utf8(bytes)
            .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    load_obj_str(&text, path, dir)
}

/// Loads OBJ text; `path` names it in messages, `dir` is where MTL files are looked up.
pub fn load_obj_str(text: &str, path: &Path, dir: &Path) -> Result<LoadedObj, ObjError> {
    let joined = join_continuations(text);
    let text: &str = &joined;
    check_faces(text, path)?;
    let warnings = RefCell::new(Vec::new());
    // Each material library read, with its text: where each material's statements stand.
    let libraries = RefCell::new(Vec::new());
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, materials) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |mtl| {
        let file = dir.join(mtl);
        let (result, read) = load_mtl(&file, text, path, &mut warnings.borrow_mut());
        if let Some(read) = read {
            libraries.borrow_mut().push((file, read));
        }
        result
    })
    .map_err(|e| locate_error(text, path, e))?;
    let mut warnings = warnings.into_inner();
    let mut materials: Vec<MtlMaterial> = materials
        .unwrap_or_default()
        .iter()
        .map(|m| {
            let mut mtl = MtlMaterial::from_tobj(m, dir);
            mtl.source = libraries
                .borrow()
                .iter()
                .find_map(|(file, text)| MtlSource::find(file, text, &mtl.name));
            mtl
        })
        .collect();
    if models.iter().all(|m| m.mesh.indices.is_empty()) {
        return Err(ObjError::Parse {
            path: path.to_path_buf(),
            line: text.lines().count().max(1),
            message: "the file has no faces: expected `v` vertex lines and `f` face lines".into(),
        });
    }
    let finite = |xs: &[f32]| xs.iter().all(|x| x.is_finite());
    let attributes_finite = models.iter().all(|m| {
        let m = &m.mesh;
        finite(&m.positions) && finite(&m.normals) && finite(&m.texcoords)
    });
    if !attributes_finite {
        return Err(locate_non_finite(text, path));
    }
    let mesh = merge_models(&models, &mut materials, &mut warnings, path);
    let has_area = mesh.triangles.iter().any(|t| {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        (b - a).cross(c - a).length_squared() > 0.0
    });
    if !has_area {
        warnings.push(format!(
            "{}: every one of its {} triangles is degenerate (no area): nothing of it will be seen",
            path.display(),
            mesh.triangles.len()
        ));
    }
    Ok(LoadedObj {
        mesh,
        materials,
        warnings,
    })
}

/// The text with OBJ's line continuations (a `\\` ending a line) joined into one logical line,
/// each followed by as many empty lines as it swallowed, so that later lines keep their numbers.
fn join_continuations(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.contains("\\\n") && !text.contains("\\\r\n") {
        return text.into();
    }
    let mut out = String::with_capacity(text.len());
    let mut swallowed = 0;
    for line in text.lines() {
        match line.strip_suffix('\\') {
            Some(head) => {
                out.push_str(head);
                out.push(' ');
                swallowed += 1;
            }
            None => {
                out.push_str(line);
                out.push('\n');
                (0..swallowed).for_each(|_| out.push('\n'));
                swallowed = 0;
            }
        }
    }
    out.into()
}

/// Refuses, naming its line, a face that tobj would drop without a word (fewer than three
/// vertices) or whose indices it cannot take: not integers, zero, beyond the file's vertices,
/// or relative (negative) indices reaching before the first vertex defined so far (tobj's
/// arithmetic on those overflows).
fn check_faces(text: &str, path: &Path) -> Result<(), ObjError> {
    let totals = attribute_counts(text);
    let mut so_far = [0usize; 3];
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let keyword = words.next();
        match keyword {
            Some("v") => so_far[0] += 1,
            Some("vt") => so_far[1] += 1,
            Some("vn") => so_far[2] += 1,
            Some("f") => {
                let args: Vec<&str> = words.collect();
                if let Some(message) = check_face(&args, &totals, &so_far) {
                    return Err(ObjError::Parse {
                        path: path.to_path_buf(),
                        line: i + 1,
                        message,
                    });
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// How many `v`, `vt` and `vn` lines the text has, in one pass.
fn attribute_counts(text: &str) -> [usize; 3] {
    let mut n = [0usize; 3];
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => n[0] += 1,
            Some("vt") => n[1] += 1,
            Some("vn") => n[2] += 1,
            _ => {}
        }
    }
    n
}

/// Reads one MTL library, turning a missing or malformed file into a warning; with its text
/// when it was read.
fn load_mtl(
    file: &Path,
    obj_text: &str,
    obj_path: &Path,
    warnings: &mut Vec<String>,
) -> (tobj::MTLLoadResult, Option<String>) {
    let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let line = obj_text
        .lines()
        .position(|l| l.trim_start().starts_with("mtllib") && l.contains(name))
        .map_or(0, |i| i + 1);
    let at = format!("{}:{line}", obj_path.display());
    let outside = match (
        file.canonicalize(),
        obj_path.parent().map(Path::canonicalize),
    ) {
        (Ok(f), Some(Ok(d))) => !f.starts_with(&d),
        _ => false,
    };
    if outside {
        warnings.push(format!(
            "{at}: material library {} lies outside the mesh's folder",
            file.display()
        ));
    }
    let text = std::fs::read_to_string(file).map_err(|e| e.to_string());
    let result = text.as_ref().map_err(Clone::clone).and_then(|s| {
        let loaded = tobj::load_mtl_buf(&mut s.as_bytes()).map_err(|e| e.to_string())?;
        if loaded.0.is_empty() && !s.trim().is_empty() {
            return Err(
                "it defines no material (no `newmtl` line): not a material library?".into(),
            );
        }
        Ok(loaded)
    });
    let result = result.map_err(|reason| {
        warnings.push(format!(
            "{at}: material library {}: {reason}; using the default material",
            file.display()
        ));
        tobj::LoadError::OpenFileFailed
    });
    (result, text.ok())
}

/// The first `v`, `vn` or `vt` line holding a number that is not finite (`nan`, `inf`, or one too
/// large for f32, all of which parse): tobj reads them, but no point or direction is made of them.
fn locate_non_finite(text: &str, path: &Path) -> ObjError {
    let found = text.lines().enumerate().find_map(|(i, line)| {
        let mut words = line.split_whitespace();
        let keyword = words.next().filter(|k| matches!(*k, "v" | "vn" | "vt"))?;
        let bad = words.find(|w| w.parse::<f32>().is_ok_and(|x| !x.is_finite()))?;
        Some((
            i + 1,
            format!("`{keyword}` expects finite numbers, found `{bad}`"),
        ))
    });
    let (line, message) =
        found.unwrap_or_else(|| (0, "a vertex attribute is not a finite number".into()));
    ObjError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// Concatenates tobj's models into one mesh, giving every triangle a valid material index.
fn merge_models(
    models: &[tobj::Model],
    materials: &mut Vec<MtlMaterial>,
    warnings: &mut Vec<String>,
    path: &Path,
) -> Mesh {
    let any_uvs = models.iter().any(|m| !m.mesh.texcoords.is_empty());
    let mut mesh = Mesh {
        normals: Some(Vec::new()),
        uvs: any_uvs.then(Vec::new),
        ..Mesh::default()
    };
    let mut fallback: Option<u32> = None;
    for model in models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let positions: Vec<Vec3> = m.positions.chunks_exact(3).map(Vec3::from_slice).collect();
        let triangles: Vec<[u32; 3]> = m
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        let normals = if m.normals.len() == m.positions.len() {
            m.normals
                .chunks_exact(3)
                .map(|n| Vec3::from_slice(n).normalize_or_zero())
                .collect()
        } else {
            angle_weighted_normals(&positions, &triangles)
        };
        if let Some(uvs) = &mut mesh.uvs {
            if m.texcoords.len() / 2 == positions.len() {
                uvs.extend(m.texcoords.chunks_exact(2).map(Vec2::from_slice));
            } else {
                uvs.extend(std::iter::repeat_n(Vec2::ZERO, positions.len()));
            }
        }
        let material = match m.material_id.filter(|&i| i < materials.len()) {
            Some(i) => i as u32,
            None => *fallback.get_or_insert_with(|| {
                if !materials.is_empty() {
                    warnings.push(format!(
                        "{}: object `{}` has no known material; using the default material",
                        path.display(),
                        model.name
                    ));
                }
                materials.push(MtlMaterial::fallback());
                materials.len() as u32 - 1
            }),
        };
        let start = mesh.triangles.len();
        mesh.positions.extend(positions);
        mesh.normals.as_mut().expect("set above").extend(normals);
        mesh.triangles
            .extend(triangles.iter().map(|t| t.map(|i| i + base)));
        mesh.material_ids
            .extend(std::iter::repeat_n(material, triangles.len()));
        let end = mesh.triangles.len();
        match mesh.groups.last_mut() {
            Some(g) if g.name == model.name && g.triangles.end == start => g.triangles.end = end,
            _ => mesh.groups.push(Group {
                name: model.name.clone(),
                triangles: start..end,
            }),
        }
    }
    mesh
}

/// Finds the line that made tobj fail, so the error can point at it.
fn locate_error(text: &str, path: &Path, err: tobj::LoadError) -> ObjError {
    use tobj::LoadError as E;
    let totals = attribute_counts(text);
    let mut found = None;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let keyword = words.next().unwrap_or("");
        let args: Vec<&str> = words.collect();
        let problem = match keyword {
            "v" | "vn" => check_floats(&args, 3, keyword),
            "vt" => check_floats(&args, 1, keyword),
            "f" => check_face(&args, &totals, &totals),
            _ => None,
        };
        if let Some(message) = problem {
            found = Some((i + 1, message));
            break;
        }
    }
    let (line, message) = found.unwrap_or_else(|| {
        let fallback = match err {
            E::FaceVertexOutOfBounds | E::FaceNormalOutOfBounds | E::FaceTexCoordOutOfBounds => {
                "a face refers to a vertex that does not exist"
            }
            _ => "malformed statement",
        };
        (0, format!("{fallback} ({err})"))
    });
    ObjError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// A problem with a `v`/`vn`/`vt` line: too few numbers or a non-number.
fn check_floats(args: &[&str], min: usize, keyword: &str) -> Option<String> {
    if let Some(bad) = args.iter().find(|a| a.parse::<f32>().is_err()) {
        return Some(format!("`{keyword}` expects numbers, found `{bad}`"));
    }
    (args.len() < min).then(|| format!("`{keyword}` expects at least {min} numbers"))
}

/// A problem with an `f` line: fewer than three corners, a non-integer or out-of-range index
/// (positive ones against the file's `totals`, negative ones against the counts `so_far`).
fn check_face(args: &[&str], totals: &[usize; 3], so_far: &[usize; 3]) -> Option<String> {
    if args.len() < 3 {
        return Some(format!(
            "a face needs at least 3 vertices, found {}",
            args.len()
        ));
    }
    const NAMES: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    for corner in args {
        for (k, part) in corner.split('/').enumerate().take(3) {
            if part.is_empty() && k > 0 {
                continue;
            }
            let Ok(index) = part.parse::<i64>() else {
                return Some(format!("face index `{part}` is not an integer"));
            };
            let (n, before) = (totals[k] as i64, so_far[k] as i64);
            if index == 0 || index > n || index < -before {
                return Some(format!(
                    "face {} index {index} is out of range: the file has {n} (indices run 1..={n}, or back to -{before} from this line)",
                    NAMES[k]
                ));
            }
        }
    }
    None
}
