//! A loaded OBJ in the cache ([`crate::cache`]), keyed by the file's bytes. Stored: the mesh's
//! arrays (its triangles' materials as runs) and a short text of what else makes the result
//! (the `mtllib` statements and a hash of the libraries' texts, the model left without a
//! material, whether any triangle has an area).
//! Read back, the MTL libraries are read again (they are small, and their warnings and texture
//! paths belong to this run); if their texts changed the entry is stale and the OBJ is parsed.

use crate::cache::{Cache, KeyHasher, Lookup, Sections, bytes_of};
use crate::mesh::{Group, Mesh};
use crate::obj::{LoadedObj, MtlReading, Recipe, complete};
use glam::{Vec2, Vec3};
use std::path::Path;

/// The kind of cache file.
const KIND: &str = "obj";

/// The key of an OBJ file's bytes, loaded with vertex normals or without.
pub(crate) fn key(bytes: &[u8], vertex_normals: bool) -> u128 {
    KeyHasher::new(KIND)
        .bytes(bytes)
        .bytes(&[u8::from(vertex_normals)])
        .finish()
}

/// Stores a loaded mesh with its recipe.
pub(crate) fn write(cache: &Cache, key: u128, mesh: &Mesh, recipe: &Recipe) {
    let ranges: Vec<[u64; 2]> = mesh
        .groups
        .iter()
        .map(|g| [g.triangles.start as u64, g.triangles.end as u64])
        .collect();
    let mut meta = format!(
        "normals\t{}\nuvs\t{}\nhas_area\t{}\nmtl_hash\t{:016x}\n",
        mesh.normals.is_some() as u8,
        mesh.uvs.is_some() as u8,
        recipe.has_area as u8,
        recipe.mtl_hash
    );
    if let Some(name) = &recipe.unmaterialed {
        meta += &format!("unmaterialed\t{name}\n");
    }
    if let Some((name, line)) = &recipe.unknown_material {
        meta += &format!("unknown_material\t{line}\t{name}\n");
    }
    for (name, line) in &recipe.libraries {
        meta += &format!("library\t{line}\t{name}\n");
    }
    for g in &mesh.groups {
        meta += &format!("group\t{}\n", g.name);
    }
    cache.write(
        KIND,
        key,
        &[
            bytes_of(&mesh.positions),
            bytes_of(mesh.normals.as_deref().unwrap_or_default()),
            bytes_of(mesh.uvs.as_deref().unwrap_or_default()),
            bytes_of(&mesh.triangles),
            bytes_of(&material_runs(&mesh.material_ids)),
            bytes_of(&ranges),
            meta.as_bytes(),
        ],
    );
}

/// The loaded OBJ stored under `key`, unless there is none, it is damaged (a warning) or its
/// MTL libraries changed.
pub(crate) fn read(cache: &Cache, key: u128, path: &Path, dir: &Path) -> Option<LoadedObj> {
    let Lookup::Hit(sections) = cache.read(KIND, key) else {
        return None;
    };
    let (mesh, recipe) = match decode(&sections) {
        Ok(found) => found,
        Err(reason) => {
            cache.warn(format!(
                "cache file {} is damaged ({reason}); loading {} again",
                cache.path_of(KIND, key).display(),
                path.display()
            ));
            return None;
        }
    };
    let mut read = MtlReading::default();
    let mut materials = Vec::new();
    for (name, line) in &recipe.libraries {
        if let Some((mut more, _)) = read.library(name, *line, path, dir) {
            materials.append(&mut more);
        }
    }
    if read.hash() != recipe.mtl_hash {
        return None;
    }
    let obj = complete(mesh, materials, read, &recipe, path, dir);
    let count = obj.materials.len() as u32;
    if obj.mesh.material_ids.iter().any(|&m| m >= count) {
        cache.warn(format!(
            "cache file {} is damaged (a material index is out of range); loading {} again",
            cache.path_of(KIND, key).display(),
            path.display()
        ));
        return None;
    }
    Some(obj)
}

/// Each triangle's material as runs of (count, material): a mesh's triangles mostly come in
/// long runs of one material (the full dragon's one run of 871,306 was 3.5 MB of the file).
fn material_runs(ids: &[u32]) -> Vec<[u32; 2]> {
    let mut runs: Vec<[u32; 2]> = Vec::new();
    for &m in ids {
        match runs.last_mut() {
            Some([count, id]) if *id == m && *count < u32::MAX => *count += 1,
            _ => runs.push([1, m]),
        }
    }
    runs
}

/// The materials of `triangles` triangles from their runs, or why they do not fit.
fn material_ids(runs: &[[u32; 2]], triangles: usize) -> Result<Vec<u32>, String> {
    let total: u64 = runs.iter().map(|r| u64::from(r[0])).sum();
    if total != triangles as u64 {
        return Err("the sections' counts disagree".into());
    }
    let mut ids = Vec::with_capacity(triangles);
    for &[count, id] in runs {
        ids.resize(ids.len() + count as usize, id);
    }
    Ok(ids)
}

/// The mesh and recipe of a sound file, or what is wrong with it.
fn decode(s: &Sections) -> Result<(Mesh, Recipe), String> {
    if s.len() != 7 {
        return Err(format!("{} sections, expected 7", s.len()));
    }
    let meta = std::str::from_utf8(s.bytes(6)).map_err(|e| e.to_string())?;
    let mut flags = [None; 3];
    let mut recipe = Recipe {
        libraries: Vec::new(),
        mtl_hash: 0,
        unmaterialed: None,
        unknown_material: None,
        has_area: false,
    };
    let mut names = Vec::new();
    for line in meta.lines() {
        let (key, value) = line.split_once('\t').ok_or("a record without a value")?;
        let flag = || value == "1";
        match key {
            "normals" => flags[0] = Some(flag()),
            "uvs" => flags[1] = Some(flag()),
            "has_area" => flags[2] = Some(flag()),
            "mtl_hash" => {
                recipe.mtl_hash = u64::from_str_radix(value, 16).map_err(|e| e.to_string())?
            }
            "unmaterialed" => recipe.unmaterialed = Some(value.to_string()),
            "unknown_material" => {
                let (line, name) = value.split_once('\t').ok_or("a material without a line")?;
                let line = line
                    .parse()
                    .map_err(|e: std::num::ParseIntError| e.to_string())?;
                recipe.unknown_material = Some((name.to_string(), line));
            }
            "library" => {
                let (line, name) = value.split_once('\t').ok_or("a library without a line")?;
                let line = line
                    .parse()
                    .map_err(|_| "a library's line is not a number")?;
                recipe.libraries.push((name.to_string(), line));
            }
            "group" => names.push(value.to_string()),
            other => return Err(format!("unknown record `{other}`")),
        }
    }
    let [Some(has_normals), Some(has_uvs), Some(has_area)] = flags else {
        return Err("a flag is missing".into());
    };
    recipe.has_area = has_area;
    let positions = s.values::<Vec3>(0)?.to_vec();
    let n = positions.len();
    // One per vertex when present, none when not.
    let normals = s.values::<Vec3>(1)?;
    let uvs = s.values::<Vec2>(2)?;
    if normals.len() != if has_normals { n } else { 0 } || uvs.len() != if has_uvs { n } else { 0 }
    {
        return Err("the normals or texture coordinates do not match the vertex count".into());
    }
    let triangles = s.values::<[u32; 3]>(3)?.to_vec();
    if triangles.iter().flatten().any(|&v| v as usize >= n) {
        return Err("a triangle's vertex is out of range".into());
    }
    let material_ids = material_ids(s.values::<[u32; 2]>(4)?, triangles.len())?;
    let ranges = s.values::<[u64; 2]>(5)?;
    if ranges.len() != names.len() {
        return Err("the sections' counts disagree".into());
    }
    let mut groups = Vec::with_capacity(names.len());
    for (name, r) in names.into_iter().zip(ranges) {
        let (start, end) = (r[0] as usize, r[1] as usize);
        if start > end || end > triangles.len() {
            return Err("a group's range is out of bounds".into());
        }
        groups.push(Group {
            name,
            triangles: start..end,
        });
    }
    let mesh = Mesh {
        positions,
        normals: has_normals.then(|| normals.to_vec()),
        uvs: has_uvs.then(|| uvs.to_vec()),
        triangles,
        material_ids,
        groups,
    };
    Ok((mesh, recipe))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn material_runs_give_back_each_triangles_material() {
        let mut uniform = crate::test_rng::signed_uniforms(7);
        for len in [0usize, 1, 2, 17, 1000] {
            // Long runs and short ones, a material repeated after others.
            let ids: Vec<u32> = (0..len)
                .scan(0u32, |m, _| {
                    if uniform() > 0.6 {
                        *m = ((uniform() + 1.0) * 1.5) as u32;
                    }
                    Some(*m)
                })
                .collect();
            let runs = material_runs(&ids);
            assert!(
                runs.windows(2).all(|w| w[0][1] != w[1][1]),
                "runs are maximal"
            );
            assert_eq!(material_ids(&runs, len).unwrap(), ids);
            assert!(material_ids(&runs, len + 1).is_err());
        }
        assert_eq!(material_runs(&[4; 6]), vec![[6, 4]]);
    }
}
