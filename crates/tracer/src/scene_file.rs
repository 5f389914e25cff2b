//! The TOML scene format, parsed strictly: every table rejects keys it does not know, and every
//! error names the file, line, column and key. `docs/scene-format.md` documents each key.

use crate::error::TracerError;
use serde::Deserialize;
use std::path::Path;

/// A whole scene file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The pinhole camera.
    pub camera: CameraDesc,
    /// Image size, sampling and output settings.
    #[serde(default)]
    pub image: ImageDesc,
    /// Ambient intensity Ia, constant over the scene.
    #[serde(default = "default_ambient", deserialize_with = "crate::exact::array3")]
    pub ambient: [f32; 3],
    /// Named materials.
    #[serde(default)]
    pub materials: std::collections::BTreeMap<String, MaterialDesc>,
    /// Placed objects.
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    /// Light sources.
    #[serde(default)]
    pub lights: Vec<LightDesc>,
}

fn default_ambient() -> [f32; 3] {
    [0.0; 3]
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye position.
    #[serde(deserialize_with = "crate::exact::array3")]
    pub eye: [f32; 3],
    /// Point looked at.
    #[serde(deserialize_with = "crate::exact::array3")]
    pub target: [f32; 3],
    /// Up direction.
    #[serde(default = "default_up", deserialize_with = "crate::exact::array3")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    40.0
}

/// `[image]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageDesc {
    /// Width in pixels.
    #[serde(default = "default_width")]
    pub width: u32,
    /// Height in pixels.
    #[serde(default = "default_height")]
    pub height: u32,
    /// Samples per pixel.
    #[serde(default = "default_spp")]
    pub spp: u32,
    /// Colour where rays miss.
    #[serde(default, deserialize_with = "crate::exact::array3")]
    pub background: [f32; 3],
    /// Exposure in stops for PNG output.
    #[serde(default)]
    pub exposure: f32,
    /// Tone curve for PNG output: "clamp" or "reinhard".
    #[serde(default = "default_tone")]
    pub tone: String,
    /// Seed of the sample jitter.
    #[serde(default)]
    pub seed: u64,
    /// Mirror and glass bounces followed (POV-Ray's `max_trace_level`).
    #[serde(default = "default_max_depth")]
    pub max_depth: u32,
    /// A secondary ray whose weight falls below this in every channel is not traced (POV-Ray's
    /// `adc_bailout`).
    #[serde(default = "default_bailout")]
    pub bailout: f32,
    /// How textures are read: "mipmap" (trilinear, the default), "bilinear" or "off".
    #[serde(default = "default_textures")]
    pub textures: String,
}

fn default_textures() -> String {
    "mipmap".into()
}

fn default_max_depth() -> u32 {
    crate::settings::DEFAULT_MAX_DEPTH
}
fn default_bailout() -> f32 {
    crate::settings::DEFAULT_BAILOUT
}

fn default_width() -> u32 {
    512
}
fn default_height() -> u32 {
    512
}
fn default_spp() -> u32 {
    4
}
fn default_tone() -> String {
    "clamp".into()
}

impl Default for ImageDesc {
    fn default() -> Self {
        ImageDesc {
            width: default_width(),
            height: default_height(),
            spp: default_spp(),
            background: [0.0; 3],
            exposure: 0.0,
            tone: default_tone(),
            seed: 0,
            max_depth: default_max_depth(),
            bailout: default_bailout(),
            textures: default_textures(),
        }
    }
}

/// `[materials.NAME]`: every lighting-crate field.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    /// Ambient reflectance (defaults to kd).
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub ka: Option<[f32; 3]>,
    /// Diffuse reflectance.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub kd: Option<[f32; 3]>,
    /// Specular reflectance.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub ks: Option<[f32; 3]>,
    /// Emission.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub ke: Option<[f32; 3]>,
    /// Shininess exponent.
    pub ns: Option<f32>,
    /// "blinn-phong" or "phong".
    pub specular: Option<String>,
    /// Mirror reflectance.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub kr: Option<[f32; 3]>,
    /// Transmittance.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub kt: Option<[f32; 3]>,
    /// Index of refraction.
    pub ior: Option<f32>,
    /// True: kr and kt follow the Fresnel term.
    pub fresnel: Option<bool>,
    /// True: an object of this material is also a light shaped by its triangles, of colour ke.
    pub emitter: Option<bool>,
    /// Diffuse colour map (sRGB image), relative to the scene file: kd × map.
    pub kd_map: Option<String>,
    /// Specular colour map: ks × map.
    pub ks_map: Option<String>,
    /// Emission map: ke × map.
    pub ke_map: Option<String>,
    /// Cut-out map (linear): below ½ the surface is a hole.
    pub alpha_map: Option<String>,
    /// Height map (linear) perturbing the shading normal.
    pub bump_map: Option<String>,
    /// Heights are the bump map's values times this (default 1).
    pub bump_scale: Option<f32>,
    /// Tangent-space normal map (linear RGB, OpenGL's convention: green along +v) giving the
    /// shading normal.
    pub normal_map: Option<String>,
    /// Texture coordinates are multiplied by this: one number, or [u, v] (default 1).
    pub uv_scale: Option<UvScale>,
    /// How the maps read outside [0, 1]: "repeat" (the default) or "clamp".
    pub wrap: Option<String>,
}

/// `uv_scale`: one number for both coordinates, or [u, v].
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum UvScale {
    /// The same scale for u and v.
    One(f32),
    /// Scales for u and v.
    Each(Vec<f32>),
}

/// `[[objects]]`: a mesh file or a generated shape, placed by a transform.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// Name (defaults to the file name or the shape).
    pub name: Option<String>,
    /// OBJ file, relative to the scene file.
    pub mesh: Option<String>,
    /// Generated shape: "quad", "plane", "box", "cylinder", "sphere", "uv-sphere".
    pub shape: Option<String>,
    /// Shape size: plane side, quad [width, depth], box [x, y, z].
    pub size: Option<toml::Value>,
    /// Sphere or cylinder radius.
    pub radius: Option<f32>,
    /// Cylinder height.
    pub height: Option<f32>,
    /// Cylinder sides.
    pub segments: Option<u32>,
    /// Sphere subdivision level.
    pub subdivisions: Option<u32>,
    /// Translation.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub translate: Option<[f32; 3]>,
    /// Rotation in degrees about x, y, z (applied in that order).
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub rotate: Option<[f32; 3]>,
    /// Scale: one number or [x, y, z].
    pub scale: Option<toml::Value>,
    /// Material overriding the mesh's own.
    pub material: Option<String>,
    /// Materials of `[materials]` standing in for some of the mesh's own, by MTL name.
    #[serde(default)]
    pub materials: std::collections::BTreeMap<String, String>,
    /// "smooth" (default) or "flat".
    pub shading: Option<String>,
    /// Shadow rays per point of the glowing mesh's light (with an emitter material).
    pub samples: Option<u32>,
    /// "centre" (default), "shape" or "mean", for the glowing mesh's light.
    pub illumination: Option<String>,
}

impl ObjectDesc {
    /// Which of the generated-shape keys are given.
    pub fn shape_keys(&self) -> [(bool, &'static str); 5] {
        [
            (self.size.is_some(), "size"),
            (self.radius.is_some(), "radius"),
            (self.height.is_some(), "height"),
            (self.segments.is_some(), "segments"),
            (self.subdivisions.is_some(), "subdivisions"),
        ]
    }
}

/// `[[lights]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    /// "point", "directional" or "spot".
    #[serde(rename = "type")]
    pub kind: String,
    /// Name (defaults to `light<N>`).
    pub name: Option<String>,
    /// Colour (linear RGB, may exceed 1).
    #[serde(default = "default_colour", deserialize_with = "crate::exact::array3")]
    pub color: [f32; 3],
    /// Position of a point or spot light.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub position: Option<[f32; 3]>,
    /// Travel direction of a directional light.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub direction: Option<[f32; 3]>,
    /// Spot axis.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub axis: Option<[f32; 3]>,
    /// Spot cutoff half-angle in degrees.
    pub cutoff: Option<f32>,
    /// Spot exponent.
    pub exponent: Option<f32>,
    /// "textbook" (default), "smooth" or "smoothstep".
    pub falloff: Option<String>,
    /// Inner angle of the smooth and smoothstep falloffs, degrees.
    pub inner_cutoff: Option<f32>,
    /// [a0, a1, a2].
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub attenuation: Option<[f32; 3]>,
    /// Whether the light casts shadows.
    #[serde(default = "default_true")]
    pub shadows: bool,
    /// "sphere", "disk" or "rect": the light's shape.
    pub shape: Option<String>,
    /// Radius of a sphere or disk.
    pub radius: Option<f32>,
    /// Normal of a disk or rect.
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub normal: Option<[f32; 3]>,
    /// Up direction of a rect (its second edge runs along it).
    #[serde(default, deserialize_with = "crate::exact::option3")]
    pub up: Option<[f32; 3]>,
    /// [w, h] of a rect.
    #[serde(default, deserialize_with = "crate::exact::option2")]
    pub size: Option<[f32; 2]>,
    /// A rect's two edge vectors (POV-Ray's `area_light` axes), instead of size, normal and up.
    #[serde(default, deserialize_with = "crate::exact::option2x3")]
    pub edges: Option<[[f32; 3]; 2]>,
    /// Shadow rays per point and camera sample.
    pub samples: Option<u32>,
    /// A rect's samples as a regular grid of [n1, n2] points along its edges, corners included
    /// (POV-Ray's `area_light` counts, without `jitter`), instead of `samples`.
    pub grid: Option<[u32; 2]>,
    /// "centre" (default), "shape" or "mean".
    pub illumination: Option<String>,
}

fn default_colour() -> [f32; 3] {
    [1.0; 3]
}
fn default_true() -> bool {
    true
}

/// The keys a scene file must give at its top level (no table has a field of these names).
const ROOT_REQUIRED: &[&str] = &["camera"];

/// Parses scene text; errors carry the line, column and key.
pub fn parse(text: &str, path: &Path) -> Result<SceneFile, TracerError> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e
            .span()
            .map(|s| line_column(text, s.start))
            .unwrap_or((0, 0));
        let mut message = e.message().to_string();
        if message.starts_with("duplicate key") {
            // The span is the second key itself: name it.
            let key = e
                .span()
                .map(|s| text[s].trim().trim_matches('"').to_string());
            if let Some(key) = key.filter(|k| !k.is_empty()) {
                message = format!("duplicate key `{key}`: a key may be given once in a table");
            }
        }
        let named = message.split('`').nth(1).filter(|_| {
            message.starts_with("unknown field")
                || message.starts_with("missing field")
                || message.starts_with("duplicate key")
        });
        // A wrong type points at the value: the key is what stands before `=` on its line.
        let line_start = |at: usize| text[..at.min(text.len())].rfind('\n').map_or(0, |i| i + 1);
        let key = named
            .map(|k| match e.span() {
                // The file's own required keys are reported at its start, whatever table
                // comes first.
                _ if message.starts_with("missing field") && ROOT_REQUIRED.contains(&k) => {
                    k.to_string()
                }
                // A missing field is reported at its table's header, which names the table.
                Some(s) if message.starts_with("missing field") => {
                    let end = text[s.start.min(text.len())..]
                        .find('\n')
                        .map_or(text.len(), |i| s.start + i);
                    table_path(&text[..end], k)
                }
                Some(s) => table_path(&text[..line_start(s.start)], k),
                None => k.to_string(),
            })
            .or_else(|| e.span().and_then(|s| key_before(text, s.start)))
            .unwrap_or_default();
        TracerError::Scene {
            path: path.to_path_buf(),
            line,
            column,
            key,
            message,
        }
    })
}

/// The key assigned on the line containing `offset`, if the offset lies after its `=`.
fn key_before(text: &str, offset: usize) -> Option<String> {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let (key, _) = text[start..offset].split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && !key.starts_with('[')).then(|| table_path(&text[..start], key))
}

/// `key` with the path of the table it stands in, from the headers of the text before it:
/// `lights[0].size` in the first `[[lights]]`, `image.width` in `[image]`.
fn table_path(before: &str, key: &str) -> String {
    let mut path = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    for line in before.lines() {
        let line = line.trim();
        if let Some(name) = line.strip_prefix("[[").and_then(|l| l.strip_suffix("]]")) {
            let name = name.trim().to_string();
            let n = match counts.iter_mut().find(|(t, _)| *t == name) {
                Some((_, n)) => {
                    *n += 1;
                    *n
                }
                None => {
                    counts.push((name.clone(), 0));
                    0
                }
            };
            path = format!("{name}[{n}].");
        } else if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            path = format!("{}.", name.trim());
        }
    }
    format!("{path}{key}")
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Where `key` is set inside the `index`-th `[[table]]` (or in `[table]` when `index` is None):
/// the line and column of the key, else of the table header, else (0, 0).
pub fn locate(text: &str, table: &str, index: Option<usize>, key: &str) -> (usize, usize) {
    let header = match index {
        Some(_) => format!("[[{table}]]"),
        None => format!("[{table}]"),
    };
    let mut seen = 0;
    let mut inside = false;
    let mut header_line = (0, 0);
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            if inside {
                break;
            }
            if trimmed.starts_with(&header) {
                if index.is_none_or(|n| n == seen) {
                    inside = true;
                    header_line = (i + 1, line.len() - trimmed.len() + 1);
                }
                seen += 1;
            }
            continue;
        }
        if inside
            && let Some(rest) = trimmed.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return (i + 1, line.len() - trimmed.len() + 1);
        }
    }
    header_line
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n";

    #[test]
    fn unknown_keys_and_wrong_types_name_line_and_key() {
        let text = format!(
            "{MINIMAL}[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\ncolour = [1, 1, 1]\n"
        );
        let e = parse(&text, Path::new("s.toml")).unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml:7:1: lights[0].colour: unknown field `colour`"),
            "{e}"
        );
        let text = format!("{MINIMAL}[image]\nwidth = \"wide\"\n");
        let e = parse(&text, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:5:9: image.width: "), "{e}");
        assert!(e.contains("expected u32"), "{e}");
    }

    #[test]
    fn missing_keys_are_named_in_their_own_table() {
        let text = "[materials.m]\nkd = [1, 0, 0]\n[[objects]]\nshape = \"quad\"\n";
        let e = parse(text, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains(": camera: missing field `camera`"), "{e}");
        let e = parse("[camera]\ntarget = [0, 0, 0]\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(": camera.eye: missing field `eye`"), "{e}");
        let text = format!("{MINIMAL}[[lights]]\nposition = [0, 1, 0]\n");
        let e = parse(&text, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains(": lights[0].type: missing field `type`"), "{e}");
    }

    #[test]
    fn locate_finds_a_key_in_the_right_table() {
        let text = format!(
            "{MINIMAL}[[lights]]\ntype = \"point\"\n\n[[lights]]\ntype = \"spot\"\n  cutoff = 120\n"
        );
        assert_eq!(locate(&text, "lights", Some(1), "cutoff"), (9, 3));
        assert_eq!(locate(&text, "lights", Some(0), "cutoff"), (4, 1));
        assert_eq!(locate(&text, "camera", None, "target"), (3, 1));
    }
}
