//! MTL texture statements (`map_Kd [options] file`, …, `norm` or `map_Kn` for a normal map) as
//! plain data: the file (unquoted, `\` read as `/`), resolved against the OBJ's folder,
//! and the options a renderer applies to the lookup. A map at texture coordinates (u, v) is
//! read at (u·s + o) with `-s` the scale and `-o` the offset (first two numbers of each);
//! `-clamp on` clamps to [0, 1]² instead of repeating; `-bm` scales a bump map's heights.
//! Options that do not change a lookup here (`-blendu`, `-blendv`, `-cc`, `-mm`, `-t`,
//! `-texres`, `-imfchan`, `-type`, `-boost`) are read past and ignored.

use std::path::{Path, PathBuf};

/// One MTL map statement's file and options.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// The image file, resolved against [`TextureRef::folder`].
    pub path: PathBuf,
    /// The folder the file name was resolved against (the OBJ's), where a file not at `path`
    /// is looked for.
    pub folder: PathBuf,
    /// `-s`: the scale of (u, v).
    pub scale: [f32; 2],
    /// `-o`: the offset of (u, v), after scaling.
    pub offset: [f32; 2],
    /// `-clamp on`: clamp coordinates to [0, 1] instead of repeating.
    pub clamp: bool,
    /// `-bm`: the bump multiplier (1 unless given).
    pub bump_multiplier: f32,
}

/// A material's map statements, each as read or the reason it could not be.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaps {
    /// `map_Ka`.
    pub ka: Option<Result<TextureRef, String>>,
    /// `map_Kd`.
    pub kd: Option<Result<TextureRef, String>>,
    /// `map_Ks`.
    pub ks: Option<Result<TextureRef, String>>,
    /// `map_Ns`.
    pub ns: Option<Result<TextureRef, String>>,
    /// `map_Ke`.
    pub ke: Option<Result<TextureRef, String>>,
    /// `map_d` (alpha: where below ½ the surface is a hole).
    pub d: Option<Result<TextureRef, String>>,
    /// `bump` or `map_Bump` (heights).
    pub bump: Option<Result<TextureRef, String>>,
    /// `norm` or `map_Kn` (a tangent-space normal map).
    pub normal: Option<Result<TextureRef, String>>,
}

/// How many numbers each known option takes (at most; `-s`, `-o` and `-t` take one to three).
fn arity(option: &str) -> Option<(usize, usize)> {
    Some(match option {
        "-s" | "-o" | "-t" => (1, 3),
        "-clamp" | "-blendu" | "-blendv" | "-cc" | "-imfchan" | "-type" => (1, 1),
        "-bm" | "-boost" | "-texres" => (1, 1),
        "-mm" => (2, 2),
        _ => return None,
    })
}

/// Parses the text after a map keyword: options, then the file name (which may hold spaces).
pub fn parse_map(text: &str, dir: &Path) -> Result<TextureRef, String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let mut map = TextureRef {
        path: PathBuf::new(),
        folder: dir.to_path_buf(),
        scale: [1.0; 2],
        offset: [0.0; 2],
        clamp: false,
        bump_multiplier: 1.0,
    };
    let mut i = 0;
    while i < words.len() && words[i].starts_with('-') && words[i].len() > 1 {
        let option = words[i];
        let (min, max) = arity(option).ok_or_else(|| {
            format!("unknown map option `{option}` (expected -s, -o, -clamp, -bm, …)")
        })?;
        i += 1;
        let mut args = Vec::new();
        while args.len() < max && i < words.len() && i + 1 < words.len() {
            let numeric = words[i].parse::<f32>().is_ok();
            let word_arg = matches!(
                option,
                "-clamp" | "-blendu" | "-blendv" | "-cc" | "-imfchan" | "-type"
            );
            if !(numeric || word_arg && args.is_empty()) {
                break;
            }
            args.push(words[i]);
            i += 1;
        }
        if args.len() < min {
            return Err(format!(
                "`{option}` needs {min} value(s) before the file name"
            ));
        }
        let number = |k: usize| -> Result<f32, String> {
            let v: f32 = args[k]
                .parse()
                .map_err(|_| format!("`{option}` expected a number, found `{}`", args[k]))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!(
                    "`{option}` expected a finite number, found `{}`",
                    args[k]
                ))
            }
        };
        match option {
            "-s" => map.scale = [number(0)?, args.get(1).map_or(number(0), |_| number(1))?],
            "-o" => map.offset = [number(0)?, args.get(1).map_or(Ok(0.0), |_| number(1))?],
            "-bm" => map.bump_multiplier = number(0)?,
            "-clamp" => {
                map.clamp = match args[0] {
                    "on" => true,
                    "off" => false,
                    other => return Err(format!("`-clamp` expected on or off, found `{other}`")),
                }
            }
            _ => {}
        }
    }
    let name = file_name(&words[i..].join(" "));
    if name.is_empty() {
        return Err("expected an image file name after the options".into());
    }
    map.path = dir.join(name);
    Ok(map)
}

/// A statement's file name (a map's, or `mtllib`'s) as a path here: one pair of surrounding
/// double quotes taken off, and Windows' separators (`textures\wood.png`, as assets made there
/// have them) read as `/`.
pub(crate) fn file_name(text: &str) -> String {
    let unquoted = text
        .strip_prefix('"')
        .and_then(|t| t.strip_suffix('"'))
        .unwrap_or(text);
    unquoted.replace('\\', "/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_read_and_the_rest_is_the_file() {
        let m = parse_map(
            "-s 2 3 1 -o 0.5 0.25 -clamp on -bm 0.1 my stone.png",
            Path::new("d"),
        )
        .unwrap();
        assert_eq!(m.path, Path::new("d").join("my stone.png"));
        assert_eq!(
            (m.scale, m.offset, m.clamp),
            ([2.0, 3.0], [0.5, 0.25], true)
        );
        assert_eq!(m.bump_multiplier, 0.1);
        let plain = parse_map("kamen.png", Path::new("")).unwrap();
        assert_eq!(
            (plain.scale, plain.offset, plain.clamp),
            ([1.0; 2], [0.0; 2], false)
        );
        let one = parse_map("-s 4 a.png", Path::new("")).unwrap();
        assert_eq!(one.scale, [4.0, 4.0]);
    }

    #[test]
    fn windows_separators_and_quotes_are_read_as_a_path_here() {
        let m = parse_map("-bm 0.5 textures\\stone wall.png", Path::new("d")).unwrap();
        assert_eq!(m.path, Path::new("d/textures/stone wall.png"));
        assert_eq!(m.bump_multiplier, 0.5);
        let quoted = parse_map("\"my maps/a b.png\"", Path::new("d")).unwrap();
        assert_eq!(quoted.path, Path::new("d/my maps/a b.png"));
        // A lone quote is part of the name.
        let lone = parse_map("\"a.png", Path::new("")).unwrap();
        assert_eq!(lone.path, Path::new("\"a.png"));
    }

    #[test]
    fn bad_options_say_what_was_expected() {
        for (text, says) in [
            ("-s x.png", "needs 1 value"),
            ("-clamp maybe x.png", "on or off"),
            ("-zz 1 x.png", "unknown map option `-zz`"),
            ("-bm 2", "needs 1 value"),
            ("-clamp on", "file name"),
        ] {
            let e = parse_map(text, Path::new("")).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
    }
}
