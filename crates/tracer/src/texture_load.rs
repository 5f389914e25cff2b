//! Image files decoded into [`Texture`]s, each file loaded once per encoding and shared by every
//! material that names it. PNG, JPEG, TGA, BMP, TIFF, WebP, Radiance HDR and OpenEXR, through
//! the `image` crate's decoders, the format known from the file's first bytes or, for TGA,
//! which has no signature, its extension.
//!
//! Colour maps (Kd, Ka, Ks, Ke) are sRGB-encoded and decoded to linear exactly:
//! c ≤ 0.04045: c/12.92; else ((c + 0.055)/1.055)^2.4, with c the stored value / (2^bits − 1).
//! Scalar maps (Ns, alpha, bump) and every alpha channel are linear: the stored value / (2^bits − 1).
//! Floating-point images (HDR, EXR, float TIFF) are linear as stored, for every map.
//! Colour maps are stored decoded (linear floats); 8-bit data maps keep their bytes.

use crate::texture::Texture;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How a map's stored values become linear numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Encoding {
    /// Colour: RGB decoded from sRGB, alpha linear.
    Srgb,
    /// Data: every channel linear.
    Linear,
    /// Heights for bump mapping: linear, the mean of RGB kept ([`Texture::heights`]).
    Height,
}

/// The sRGB transfer function's inverse, in f64 and rounded once to f32.
pub(crate) fn srgb_to_linear(c: f64) -> f32 {
    (if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

/// Why a texture could not be had.
#[derive(Debug)]
pub(crate) enum LoadFailure {
    /// The file is not there: the material keeps its constant colour.
    Missing,
    /// The file is there but unreadable or not a decodable image.
    Bad(String),
}

/// Every texture a scene has loaded, by file and encoding, and the time spent loading them.
#[derive(Default)]
pub(crate) struct TextureCache {
    loaded: HashMap<(PathBuf, Encoding), Arc<Texture>>,
    /// Time spent reading, decoding and building pyramids.
    pub time: Duration,
}

impl TextureCache {
    /// The texture of `path` decoded as `encoding`, loaded on first use.
    pub fn get(&mut self, path: &Path, encoding: Encoding) -> Result<Arc<Texture>, LoadFailure> {
        let key = (path.to_path_buf(), encoding);
        if let Some(t) = self.loaded.get(&key) {
            return Ok(t.clone());
        }
        let start = Instant::now();
        let result = load(path, encoding);
        self.time += start.elapsed();
        let t = Arc::new(result?);
        self.loaded.insert(key, t.clone());
        Ok(t)
    }

    /// [`TextureCache::get`] for a map named at `place` (a scene key, or an MTL file and line),
    /// its file resolved against `folder` (the OBJ's or the scene file's). A file that is
    /// not there is looked for where assets made elsewhere have it ([`found_instead`]), with a
    /// warning saying which file is used; if it is nowhere, `None` with a warning (the material
    /// keeps its constant). The reason where it cannot be read.
    pub fn load_or_warn(
        &mut self,
        path: &Path,
        folder: &Path,
        encoding: Encoding,
        place: &str,
        warnings: &mut Vec<String>,
    ) -> Result<Option<Arc<Texture>>, String> {
        let failure = match self.get(path, encoding) {
            Ok(texture) => return Ok(Some(texture)),
            Err(LoadFailure::Bad(e)) => return Err(e),
            Err(LoadFailure::Missing) => found_instead(path, folder),
        };
        let Some(other) = failure else {
            warnings.push(format!(
                "{place}: texture {} not found; the material's constant is used",
                path.display()
            ));
            return Ok(None);
        };
        warnings.push(format!(
            "{place}: texture {} not found; {} is used instead",
            path.display(),
            other.display()
        ));
        match self.get(&other, encoding) {
            Ok(texture) => Ok(Some(texture)),
            Err(LoadFailure::Bad(e)) => Err(e),
            Err(LoadFailure::Missing) => Ok(None),
        }
    }
}

/// Where a map's file that is not at `path` may be, as assets made on another machine name
/// them (Blender looks for them the same way): the path's components after `folder` (the OBJ's
/// or scene file's, which names were resolved against), each folder and the file matched in
/// any case (names written on Windows or macOS, whose file systems ignore case); else fewer of
/// its last components, longest first (an absolute path from the author's machine,
/// `C:/Users/…/textures/wood.png`, found as `textures/wood.png` or `wood.png` there). `None` when no such file is there.
pub(crate) fn found_instead(path: &Path, folder: &Path) -> Option<PathBuf> {
    use std::path::Component;
    let relative = path.strip_prefix(folder).unwrap_or(path);
    let parts: Vec<Component> = relative
        .components()
        .filter(|c| matches!(c, Component::Normal(_) | Component::ParentDir))
        .collect();
    (1..=parts.len()).rev().find_map(|kept| {
        let mut at = folder.to_path_buf();
        for part in &parts[parts.len() - kept..] {
            at = in_any_case(&at, part.as_os_str())?;
        }
        (at.is_file() && at != path).then_some(at)
    })
}

/// `dir`'s entry `name`, else the one whose name is `name` in another case (the first by byte
/// order if several); `None` if there is neither.
fn in_any_case(dir: &Path, name: &std::ffi::OsStr) -> Option<PathBuf> {
    let exact = dir.join(name);
    if exact.exists() || name == ".." {
        return Some(exact);
    }
    let lower = name.to_string_lossy().to_lowercase();
    let listed = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let mut found: Vec<_> = std::fs::read_dir(listed)
        .ok()?
        .flatten()
        .map(|e| e.file_name())
        .filter(|n| n.to_string_lossy().to_lowercase() == lower)
        .collect();
    found.sort();
    found.first().map(|n| dir.join(n))
}

/// Reads and decodes one image file.
fn load(path: &Path, encoding: Encoding) -> Result<Texture, LoadFailure> {
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => LoadFailure::Missing,
        _ => LoadFailure::Bad(format!("cannot read {}: {e}", path.display())),
    })?;
    let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| LoadFailure::Bad(format!("cannot read {}: {e}", path.display())))?;
    if reader.format().is_none() {
        // TGA files carry no signature: their extension names them.
        if let Ok(format) = image::ImageFormat::from_path(path) {
            reader.set_format(format);
        }
    }
    let image = reader.decode().map_err(|e| {
        LoadFailure::Bad(format!(
            "{} is not a readable image (PNG, JPEG, TGA, BMP, TIFF, WebP, HDR or EXR): {e}",
            path.display()
        ))
    })?;
    let has_alpha = image.color().has_alpha();
    let (w, h) = (image.width() as usize, image.height() as usize);
    let deep = image.color().bytes_per_pixel() / image.color().channel_count() > 1;
    let float = matches!(
        image.color(),
        image::ColorType::Rgb32F | image::ColorType::Rgba32F
    );
    let texture = if float {
        // HDR and EXR images hold linear values already (above 1 where bright, as an emission
        // map may be); NaN, infinities and negatives are read as 0.
        let clean = |x: f32| if x.is_finite() { x.max(0.0) } else { 0.0 };
        let texels = image
            .into_rgba32f()
            .pixels()
            .map(|p| p.0.map(clean))
            .collect();
        Texture::new(w, h, texels, has_alpha)
    } else if deep {
        let lut: Vec<f32> = (0..=u16::MAX)
            .map(|c| decode(c as f64 / 65535.0, encoding))
            .collect();
        let texels = image
            .into_rgba16()
            .pixels()
            .map(|p| {
                let [r, g, b, a] = p.0;
                let a = a as f32 / 65535.0;
                [lut[r as usize], lut[g as usize], lut[b as usize], a]
            })
            .collect();
        Texture::new(w, h, texels, has_alpha)
    } else if encoding == Encoding::Height {
        let texels = image
            .into_rgba8()
            .pixels()
            .map(|p| {
                let [r, g, b, _] = p.0.map(|c| c as f32 / 255.0);
                (r + g + b) / 3.0
            })
            .collect();
        Texture::heights(w, h, texels)
    } else if encoding == Encoding::Linear {
        let texels = image.into_rgba8().pixels().map(|p| p.0).collect();
        Texture::from_bytes(w, h, texels, has_alpha)
    } else {
        let lut: [f32; 256] = std::array::from_fn(|c| decode(c as f64 / 255.0, encoding));
        let texels = image
            .into_rgba8()
            .pixels()
            .map(|p| {
                let [r, g, b, a] = p.0;
                [
                    lut[r as usize],
                    lut[g as usize],
                    lut[b as usize],
                    a as f32 / 255.0,
                ]
            })
            .collect();
        Texture::new(w, h, texels, has_alpha)
    };
    texture.ok_or_else(|| {
        LoadFailure::Bad(format!(
            "{} has no pixels, or more than 2^30 (32768 x 32768)",
            path.display()
        ))
    })
}

/// A stored value in [0, 1] as a linear number.
fn decode(c: f64, encoding: Encoding) -> f32 {
    match encoding {
        Encoding::Srgb => srgb_to_linear(c),
        Encoding::Linear | Encoding::Height => c as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_decoding_meets_its_ends_and_its_knee() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert_eq!(srgb_to_linear(1.0), 1.0);
        let knee = 0.04045;
        assert!((srgb_to_linear(knee) - (knee / 12.92) as f32).abs() < 1e-9);
        // Mid-grey 188/255 is about 0.5 linear.
        assert!((srgb_to_linear(188.0 / 255.0) - 0.5029).abs() < 1e-3);
    }

    #[test]
    fn every_format_decodes_to_the_same_texels() {
        let dir = tempfile::tempdir().unwrap();
        let picture = image::RgbImage::from_fn(3, 2, |x, y| {
            image::Rgb([(40 * x + 10) as u8, (90 * y + 20) as u8, (x * y * 60) as u8])
        });
        let read = |name: &str| {
            let path = dir.path().join(name);
            picture.save(&path).unwrap();
            let t = load(&path, Encoding::Linear).unwrap_or_else(|e| panic!("{name}: {e:?}"));
            assert_eq!(t.size(), (3, 2), "{name}");
            // Texel centres, row 0 at the top of the image (t = 1 − (y + ½)/h).
            let at = |x: u32, y: u32| {
                let (s, tt) = ((x as f32 + 0.5) / 3.0, 1.0 - (y as f32 + 0.5) / 2.0);
                t.bilinear(s, tt, crate::texture::Wrap::Clamp)
            };
            (0..2)
                .flat_map(|y| (0..3).map(move |x| (x, y)))
                .map(|(x, y)| at(x, y))
                .collect::<Vec<_>>()
        };
        let png = read("a.png");
        let want: Vec<[f32; 4]> = (0..2)
            .flat_map(|y| (0..3).map(move |x| (x, y)))
            .map(|(x, y)| {
                let [r, g, b] = picture.get_pixel(x, y).0.map(|c| c as f32 / 255.0);
                [r, g, b, 1.0]
            })
            .collect();
        assert_eq!(png, want);
        // Lossless formats give the same texels; TGA is known by its extension alone.
        for name in ["a.tga", "a.bmp", "a.tif", "a.webp"] {
            assert_eq!(read(name), want, "{name}");
        }
        // Float images are linear as stored, above 1 too, for colour maps as for data maps.
        let bright = image::Rgb32FImage::from_pixel(2, 2, image::Rgb([4.5, 0.25, 0.0]));
        for name in ["f.exr", "f.hdr"] {
            let path = dir.path().join(name);
            image::DynamicImage::ImageRgb32F(bright.clone())
                .save(&path)
                .unwrap();
            for encoding in [Encoding::Srgb, Encoding::Linear] {
                let t = load(&path, encoding).unwrap();
                let got = t.bilinear(0.5, 0.5, crate::texture::Wrap::Clamp);
                // HDR stores a shared exponent: 8 bits of mantissa a channel.
                for (g, w) in got.iter().zip([4.5, 0.25, 0.0, 1.0]) {
                    assert!((g - w).abs() <= w * 0.01, "{name}: {got:?}");
                }
            }
        }
        // JPEG is lossy (and halves the chroma): one colour, read back within a few levels.
        let jpg = dir.path().join("a.jpg");
        image::RgbImage::from_pixel(8, 8, image::Rgb([200, 120, 40]))
            .save(&jpg)
            .unwrap();
        let got = load(&jpg, Encoding::Linear).unwrap();
        let got = got.bilinear(0.5, 0.5, crate::texture::Wrap::Clamp);
        for (g, w) in got.iter().zip([200.0, 120.0, 40.0]) {
            assert!((g - w / 255.0).abs() < 0.02, "jpeg {got:?}");
        }
    }

    #[test]
    fn files_load_once_and_failures_say_which() {
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("a.png");
        image::RgbaImage::from_pixel(2, 1, image::Rgba([255, 0, 0, 128]))
            .save(&png)
            .unwrap();
        let mut cache = TextureCache::default();
        let a = cache.get(&png, Encoding::Srgb).unwrap();
        let b = cache.get(&png, Encoding::Srgb).unwrap();
        assert!(Arc::ptr_eq(&a, &b) && cache.loaded.len() == 1);
        assert_eq!(
            a.bilinear(0.25, 0.5, crate::texture::Wrap::Clamp),
            [1.0, 0.0, 0.0, 128.0 / 255.0]
        );
        let missing = cache.get(&dir.path().join("none.png"), Encoding::Srgb);
        assert!(matches!(missing, Err(LoadFailure::Missing)));
        let junk = dir.path().join("junk.png");
        std::fs::write(&junk, b"not an image").unwrap();
        match cache.get(&junk, Encoding::Linear) {
            Err(LoadFailure::Bad(m)) => assert!(m.contains("junk.png"), "{m}"),
            other => panic!("{other:?}"),
        }
    }
}
