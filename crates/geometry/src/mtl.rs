//! Wavefront MTL materials as plain data: every field the lighting model reads
//! (Ka, Kd, Ks, Ns, Ke, d, Tr, Tf, Ni, illum) and its maps ([`crate::mtl_maps`]). Dissolve follows the MTL convention:
//! where `d` is absent and `Tr` present, d = 1 − Tr.

use crate::mtl_maps::{MtlMaps, parse_map};
use std::path::PathBuf;

/// One material from an MTL file, with absent fields as `None`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    /// The `newmtl` name.
    pub name: String,
    /// Ambient reflectance `Ka`.
    pub ka: Option<[f32; 3]>,
    /// Diffuse reflectance `Kd`.
    pub kd: Option<[f32; 3]>,
    /// Specular reflectance `Ks`.
    pub ks: Option<[f32; 3]>,
    /// Specular exponent `Ns`.
    pub ns: Option<f32>,
    /// Emission `Ke`.
    pub ke: Option<[f32; 3]>,
    /// Dissolve (opacity) `d`, or 1 − `Tr` where only `Tr` is given.
    pub d: Option<f32>,
    /// Transparency `Tr` as written.
    pub tr: Option<f32>,
    /// Index of refraction `Ni`.
    pub ni: Option<f32>,
    /// Transmission filter `Tf` (three numbers; one stands for all three).
    pub tf: Option<[f32; 3]>,
    /// Illumination model `illum`.
    pub illum: Option<u8>,
    /// The texture maps (`map_Kd`, `bump`, …), resolved against the OBJ's folder.
    pub maps: MtlMaps,
    /// Where the material was read, for messages.
    pub source: Option<MtlSource>,
}

/// The MTL file a material was read from, and the line of each of its statements.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlSource {
    /// The `.mtl` file.
    pub path: PathBuf,
    /// Each statement's keyword (`newmtl`, `Kd`, …) and 1-based line, in the material's block.
    pub lines: Vec<(String, usize)>,
}

impl MtlSource {
    /// The line of the first statement `keyword` (case-insensitive), else of `newmtl`.
    pub fn line_of(&self, keyword: &str) -> usize {
        self.line_of_any(&[keyword])
    }

    /// The line of the first statement that is any of `keywords` (case-insensitive; a keyword
    /// and its synonyms, as `bump` and `map_Bump`), else of `newmtl`.
    pub fn line_of_any(&self, keywords: &[&str]) -> usize {
        let find = |ks: &[&str]| {
            self.lines
                .iter()
                .find(|(w, _)| ks.iter().any(|k| w.eq_ignore_ascii_case(k)))
                .map(|&(_, l)| l)
        };
        find(keywords).or_else(|| find(&["newmtl"])).unwrap_or(0)
    }

    /// The block of `newmtl name` in `text` (the file at `path`), if it is there.
    pub(crate) fn find(path: &std::path::Path, text: &str, name: &str) -> Option<Self> {
        let mut lines = Vec::new();
        let mut inside = false;
        for (i, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace();
            let Some(keyword) = words.next() else {
                continue;
            };
            if keyword == "newmtl" {
                if inside {
                    break;
                }
                inside = words.collect::<Vec<_>>().join(" ") == name;
            }
            if inside {
                lines.push((keyword.to_string(), i + 1));
            }
        }
        (!lines.is_empty()).then(|| MtlSource {
            path: path.to_path_buf(),
            lines,
        })
    }
}

/// Three numbers, or one for all three (as MTL colour statements allow); `None` otherwise.
fn rgb(s: &str) -> Option<[f32; 3]> {
    let v: Vec<f32> = s
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .ok()?;
    match v[..] {
        [x] => Some([x; 3]),
        [r, g, b] => Some([r, g, b]),
        _ => None,
    }
}

impl MtlMaterial {
    /// The material used where a file names none or its library is missing.
    pub fn fallback() -> Self {
        MtlMaterial {
            name: "default".into(),
            ..Self::default()
        }
    }

    /// Converts tobj's material, resolving texture paths against `dir`.
    pub(crate) fn from_tobj(m: &tobj::Material, dir: &std::path::Path) -> Self {
        let tr = m
            .unknown_param
            .get("Tr")
            .and_then(|s| s.split_whitespace().next()?.parse().ok());
        MtlMaterial {
            name: m.name.clone(),
            ka: m.ambient,
            kd: m.diffuse,
            ks: m.specular,
            ns: m.shininess,
            ke: m.emissive,
            d: m.dissolve.or(tr.map(|t: f32| 1.0 - t)),
            tr,
            ni: m.optical_density,
            tf: m.unknown_param.get("Tf").and_then(|s| rgb(s)),
            illum: m.illumination_model,
            maps: maps(m, dir),
            source: None,
        }
    }
}

/// The material's map statements parsed ([`parse_map`]).
fn maps(m: &tobj::Material, dir: &std::path::Path) -> MtlMaps {
    let parse = |s: Option<&String>| s.map(|t| parse_map(t, dir));
    MtlMaps {
        ka: parse(m.ambient_texture.as_ref()),
        kd: parse(m.diffuse_texture.as_ref()),
        ks: parse(m.specular_texture.as_ref()),
        ns: parse(m.shininess_texture.as_ref()),
        ke: parse(m.unknown_param.get("map_Ke")),
        d: parse(m.dissolve_texture.as_ref()),
        bump: parse(m.normal_texture.as_ref()),
        normal: parse(
            m.unknown_param
                .get("norm")
                .or_else(|| m.unknown_param.get("map_Kn")),
        ),
    }
}
