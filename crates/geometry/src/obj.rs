//! Wavefront OBJ (plain or gzip-compressed) with its MTL libraries. The file is read in runs of
//! whole lines parsed in parallel ([`crate::obj_chunk`]), a gzip file's runs as they come out of
//! the decompressor, which works beside the parsers; the runs are then joined into one mesh as
//! tobj makes and penumbra merges its models ([`crate::obj_models`]): polygons fan-triangulated,
//! vertices single-indexed, every object and group a named triangle range, smooth normals for
//! meshes without them. MTL files are read through `tobj`. A missing or broken MTL is a warning
//! with the default material; a malformed OBJ is an error naming the file and the line.

use crate::cache::Cache;
use crate::error::ObjError;
use crate::mesh::Mesh;
use crate::mtl::{MtlMaterial, MtlSource};
use crate::obj_cache;
use crate::obj_chunk::{Chunk, Counts, split_points};
use crate::obj_models::{Library, NO_MATERIAL, assemble};
use rayon::prelude::*;
use std::io::Read;
use std::path::Path;
use std::sync::Mutex;

/// The size of the runs of text parsed on their own.
const RUN: usize = 1 << 20;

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
    load_obj_cached(path, None)
}

/// Loads a mesh file: a PLY ([`crate::load_ply`]) for `.ply` and `.ply.gz`, else an OBJ through
/// the cache ([`load_obj_cached`]).
pub fn load_mesh_cached(
    path: impl AsRef<Path>,
    cache: Option<&Cache>,
) -> Result<LoadedObj, ObjError> {
    load_mesh_for(path, cache, true)
}

/// Loads a mesh file as [`load_mesh_cached`] does, with vertex normals only if
/// `vertex_normals`. A mesh to be shaded flat needs none, so neither the file's are kept nor
/// smooth ones made (the angle-weighted sums were a fifth of the full dragon's load).
pub fn load_mesh_for(
    path: impl AsRef<Path>,
    cache: Option<&Cache>,
    vertex_normals: bool,
) -> Result<LoadedObj, ObjError> {
    let path = path.as_ref();
    let name = path.to_string_lossy().to_ascii_lowercase();
    if name.ends_with(".ply") || name.ends_with(".ply.gz") {
        crate::ply::load_ply_for(path, vertex_normals)
    } else {
        load_obj_for(path, cache, vertex_normals)
    }
}

/// Loads an OBJ file as [`load_obj`] does, through a cache: a file loaded before (the same
/// bytes, the same MTL texts) is read back from it instead of parsed.
pub fn load_obj_cached(
    path: impl AsRef<Path>,
    cache: Option<&Cache>,
) -> Result<LoadedObj, ObjError> {
    load_obj_for(path, cache, true)
}

/// [`load_obj_cached`], with vertex normals only if `vertex_normals`; the two are cached apart.
fn load_obj_for(
    path: impl AsRef<Path>,
    cache: Option<&Cache>,
    vertex_normals: bool,
) -> Result<LoadedObj, ObjError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    // Hashed only when there is a cache to look in.
    let key = cache.map(|_| obj_cache::key(&bytes, vertex_normals));
    if let Some(obj) = cache
        .zip(key)
        .and_then(|(c, k)| obj_cache::read(c, k, path, dir))
    {
        return Ok(obj);
    }
    let (obj, recipe) = if bytes.starts_with(&[0x1f, 0x8b]) {
        let chunks = parse_gzip(&bytes, path)?;
        finish(
            || gzip_texts(&bytes, path),
            chunks,
            path,
            dir,
            vertex_normals,
        )?
    } else {
        let text = std::str::from_utf8(&bytes).map_err(|e| io_error(path, invalid(e)))?;
        load_text(text, path, dir, vertex_normals)?
    };
    if let (Some(c), Some(k)) = (cache, key) {
        obj_cache::write(c, k, &obj.mesh, &recipe);
    }
    Ok(obj)
}

/// Loads OBJ text; `path` names it in messages, `dir` is where MTL files are looked up.
pub fn load_obj_str(text: &str, path: &Path, dir: &Path) -> Result<LoadedObj, ObjError> {
    load_text(text, path, dir, true).map(|(obj, _)| obj)
}

/// Loads OBJ text, with what a cache needs to make the same result from the mesh alone.
fn load_text(
    text: &str,
    path: &Path,
    dir: &Path,
    vertex_normals: bool,
) -> Result<(LoadedObj, Recipe), ObjError> {
    let points = split_points(text.as_bytes(), RUN);
    let texts: Vec<&str> = points.windows(2).map(|w| &text[w[0]..w[1]]).collect();
    let chunks = texts.par_iter().map(|t| Chunk::parse(t, None)).collect();
    let again = || Ok(texts.iter().map(|t| t.to_string()).collect());
    finish(again, chunks, path, dir, vertex_normals)
}

/// An I/O error reading the OBJ.
fn io_error(path: &Path, source: std::io::Error) -> ObjError {
    ObjError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Text that is not UTF-8, as an I/O error.
fn invalid(e: std::str::Utf8Error) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, e)
}

/// Decompresses a gzip file in runs of whole lines, handing each to `each` in order as it
/// comes out of the decompressor.
fn gzip_runs(bytes: &[u8], path: &Path, mut each: impl FnMut(String)) -> Result<(), ObjError> {
    let mut decoder = flate2::read::MultiGzDecoder::new(bytes);
    let mut carry = Vec::new();
    loop {
        let mut block = std::mem::take(&mut carry);
        block.reserve(RUN);
        let want = RUN.saturating_sub(block.len()) as u64;
        let got = (&mut decoder)
            .take(want.max(1))
            .read_to_end(&mut block)
            .map_err(|e| io_error(path, e))?;
        let done = got == 0;
        if block.is_empty() && done {
            return Ok(());
        }
        let end = if done {
            block.len()
        } else {
            match crate::obj_chunk::safe_end(&block, 0) {
                Some(end) => end,
                // One line longer than a run: read on.
                None => {
                    carry = block;
                    continue;
                }
            }
        };
        carry = block.split_off(end);
        each(String::from_utf8(block).map_err(|e| io_error(path, invalid(e.utf8_error())))?);
        if done {
            return Ok(());
        }
    }
}

/// Decompresses a gzip file in runs of whole lines ([`gzip_runs`]), each parsed (on the
/// thread pool) while the next is decompressed; the runs' chunks, in order. A run's text is
/// freed once parsed, so that the next runs reuse its memory (the texts are decompressed again
/// for an error's message, [`gzip_texts`]). With one worker the runs are parsed as they come,
/// while still in the cache.
fn parse_gzip(bytes: &[u8], path: &Path) -> Result<Vec<Chunk>, ObjError> {
    if rayon::current_num_threads() == 1 {
        let mut chunks = Vec::new();
        gzip_runs(bytes, path, |text| chunks.push(Chunk::parse(&text, None)))?;
        return Ok(chunks);
    }
    let parsed = Mutex::new(Vec::new());
    rayon::scope(|s| {
        let mut index = 0;
        gzip_runs(bytes, path, |text| {
            let (i, parsed) = (index, &parsed);
            index += 1;
            s.spawn(move |_| {
                let chunk = Chunk::parse(&text, None);
                parsed.lock().expect("no parser panics").push((i, chunk));
            });
        })
    })?;
    let mut parsed = parsed.into_inner().expect("no parser panics");
    parsed.sort_by_key(|(i, _)| *i);
    Ok(parsed.into_iter().map(|(_, c)| c).collect())
}

/// The runs of a gzip file again, as [`parse_gzip`] cut them (for an error's message).
fn gzip_texts(bytes: &[u8], path: &Path) -> Result<Vec<String>, ObjError> {
    let mut texts = Vec::new();
    gzip_runs(bytes, path, |text| texts.push(text))?;
    Ok(texts)
}

/// The first error of the file, if any; else the mesh and materials of its parsed runs.
/// `texts` gives the runs' texts again, for an error's message.
fn finish(
    texts: impl FnOnce() -> Result<Vec<String>, ObjError>,
    mut chunks: Vec<Chunk>,
    path: &Path,
    dir: &Path,
    vertex_normals: bool,
) -> Result<(LoadedObj, Recipe), ObjError> {
    // Each run's vertex counts and first line before it, and the file's counts.
    let (mut counts, mut lines_before) = (Vec::new(), Vec::new());
    let (mut total, mut lines) = ([0usize; 3], 0);
    for c in &chunks {
        counts.push(total);
        lines_before.push(lines);
        let n = c.counts();
        (0..3).for_each(|k| total[k] += n[k]);
        lines += c.lines;
    }
    let resolved: Vec<bool> = chunks
        .par_iter_mut()
        .zip(&counts)
        .map(|(c, &before)| c.error.is_none() && c.resolve(&Counts { before, total }))
        .collect();
    if let Some(bad) = resolved.iter().position(|ok| !ok) {
        let stopped = chunks.iter().any(|c| c.error.is_some());
        let at = Counts {
            before: counts[bad],
            total,
        };
        let texts = texts()?;
        let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
        return Err(first_error(
            &texts,
            stopped,
            bad,
            at,
            lines_before[bad],
            path,
        ));
    }
    if chunks.iter().all(|c| c.arity.is_empty()) {
        return Err(ObjError::Parse {
            path: path.to_path_buf(),
            line: lines.max(1),
            message: "the file has no faces: expected `v` vertex lines and `f` face lines".into(),
        });
    }
    let mut read = MtlReading::default();
    let models = assemble(&chunks, vertex_normals, |name, chunk, line| {
        read.library(name, lines_before[chunk] + line, path, dir)
    });
    drop(chunks);
    let mesh = models.mesh;
    let has_area = mesh.triangles.par_iter().any(|t| {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        (b - a).cross(c - a).length_squared() > 0.0
    });
    let recipe = Recipe {
        libraries: read.statements.clone(),
        mtl_hash: read.hash(),
        unmaterialed: models.unmaterialed,
        unknown_material: models
            .unknown_material
            .map(|(name, chunk, line)| (name, lines_before[chunk] + line)),
        has_area,
    };
    let obj = complete(mesh, models.materials, read, &recipe, path, dir);
    Ok((obj, recipe))
}

/// The MTL libraries an OBJ names, as read: the statements, the texts, the warnings.
#[derive(Default)]
pub(crate) struct MtlReading {
    /// Each `mtllib` argument and its line, in order.
    pub statements: Vec<(String, usize)>,
    /// Each library read, with its text.
    pub texts: Vec<(std::path::PathBuf, Option<String>)>,
    /// What went wrong reading them.
    pub warnings: Vec<String>,
}

impl MtlReading {
    /// Reads the libraries an `mtllib` statement names at `line`: one file, or, where its text
    /// is no file and holds spaces, each word a file (`mtllib a.mtl b.mtl`, as the OBJ format
    /// allows); their materials, later names overriding earlier ones as later statements do,
    /// unless every one is missing or broken.
    pub fn library(&mut self, name: &str, line: usize, path: &Path, dir: &Path) -> Option<Library> {
        use crate::mtl_maps::file_name;
        self.statements.push((name.to_string(), line));
        let whole = dir.join(file_name(name));
        let words: Vec<&str> = name.split_whitespace().collect();
        let files = if words.len() > 1 && !whole.is_file() {
            words.iter().map(|w| dir.join(file_name(w))).collect()
        } else {
            vec![whole]
        };
        let mut read: Option<Library> = None;
        for file in files {
            let (result, text) = load_mtl(&file, line, path, &mut self.warnings);
            self.texts.push((file, text));
            if let Ok((materials, names)) = result {
                let (all, by_name) = read.get_or_insert_with(Default::default);
                let offset = all.len();
                all.extend(materials);
                by_name.extend(names.into_iter().map(|(k, v)| (k, v + offset)));
            }
        }
        read
    }

    /// A hash of every library's text (or its absence), in order.
    pub fn hash(&self) -> u64 {
        let mut h = xxhash_rust::xxh3::Xxh3::new();
        for (_, text) in &self.texts {
            match text {
                Some(t) => {
                    h.update(&[1]);
                    h.update(&(t.len() as u64).to_le_bytes());
                    h.update(t.as_bytes());
                }
                None => h.update(&[0]),
            }
        }
        h.digest()
    }
}

/// What makes a loaded mesh's materials and warnings again, besides the mesh.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Recipe {
    /// Each `mtllib` argument and its line, in order.
    pub libraries: Vec<(String, usize)>,
    /// [`MtlReading::hash`] of the libraries as they were read.
    pub mtl_hash: u64,
    /// The first model without a known material.
    pub unmaterialed: Option<String>,
    /// The first `usemtl` (name, line) naming no material of the libraries read.
    pub unknown_material: Option<(String, usize)>,
    /// Whether any triangle has an area.
    pub has_area: bool,
}

/// The loaded OBJ from its mesh and the materials read: the fallback material where a model
/// has none, and the warnings.
pub(crate) fn complete(
    mut mesh: Mesh,
    library_materials: Vec<tobj::Material>,
    read: MtlReading,
    recipe: &Recipe,
    path: &Path,
    dir: &Path,
) -> LoadedObj {
    let mut warnings = read.warnings;
    let mut materials: Vec<MtlMaterial> = library_materials
        .iter()
        .map(|m| {
            let mut mtl = MtlMaterial::from_tobj(m, dir);
            mtl.source = read.texts.iter().find_map(|(file, text)| {
                text.as_ref()
                    .and_then(|t| MtlSource::find(file, t, &mtl.name))
            });
            mtl
        })
        .collect();
    if let Some(name) = &recipe.unmaterialed {
        if materials.is_empty() {
            // No library: faces without materials are the file's plain intent.
        } else if let Some((wanted, line)) = &recipe.unknown_material {
            warnings.push(format!(
                "{}:{line}: `usemtl {wanted}`: no material of that name in the libraries read; \
                 its faces use the default material",
                path.display()
            ));
        } else {
            warnings.push(format!(
                "{}: object `{name}` has no known material; using the default material",
                path.display()
            ));
        }
        materials.push(MtlMaterial::fallback());
        let fallback = materials.len() as u32 - 1;
        mesh.material_ids
            .iter_mut()
            .filter(|m| **m == NO_MATERIAL)
            .for_each(|m| *m = fallback);
    }
    if !recipe.has_area {
        warnings.push(format!(
            "{}: every one of its {} triangles is degenerate (no area): nothing of it will be seen",
            path.display(),
            mesh.triangles.len()
        ));
    }
    LoadedObj {
        mesh,
        materials,
        warnings,
    }
}

/// The error of run `bad`, the first with a malformed line or an index out of range: the run
/// parsed again with the file's vertex counts `at`, which finds the line and says what is
/// wrong. When a run `stopped` at an error its counts are short, and the text's are taken.
fn first_error(
    texts: &[&str],
    stopped: bool,
    bad: usize,
    mut at: Counts,
    lines_before: usize,
    path: &Path,
) -> ObjError {
    if stopped {
        at.total = texts.iter().fold([0usize; 3], |mut n, t| {
            let c = crate::obj_chunk::count_vertices(t);
            (0..3).for_each(|k| n[k] += c[k]);
            n
        });
    }
    let again = Chunk::parse(texts[bad], Some(&at));
    let (line, message) = match again.error {
        Some(e) => (lines_before + e.line, e.message),
        None => (lines_before + 1, "malformed statement".into()),
    };
    ObjError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// Reads one MTL library (named at `line` of the OBJ), turning a missing or malformed file into a warning; with its text
/// when it was read.
fn load_mtl(
    file: &Path,
    line: usize,
    obj_path: &Path,
    warnings: &mut Vec<String>,
) -> (tobj::MTLLoadResult, Option<String>) {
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
        let colours = crate::mtl_text::prepared(s)?;
        let loaded = tobj::load_mtl_buf(&mut colours.as_bytes()).map_err(|e| e.to_string())?;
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
