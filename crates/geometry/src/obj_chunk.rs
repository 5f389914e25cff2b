//! One run of an OBJ file's lines, parsed on its own so that a file's runs parse in parallel.
//! Vertex data is read as written (`v` divided by its w), face corners keep their indices as
//! written, made 0-based: an absolute index i becomes i − 1; a relative one −k (k back from the
//! last vertex so far) becomes "this chunk's count so far − k", marked relative, and is made
//! absolute once the counts before the chunk are known ([`Chunk::resolve`]). Statements that
//! split the file into models (`o`, `g`, `usemtl`, `mtllib`), and smoothing groups (`s`), are
//! kept as events at the face count where they stand. A line ending in `\` continues on the next; the logical line is numbered by
//! its first physical line. Plain `v` and `f` lines are read by a fast path ([`crate::obj_fast`])
//! that gives the same values.

use crate::obj_corners::Corners;

/// A missing corner index (`1//3` has no texture coordinate).
pub(crate) const MISSING: i32 = i32::MIN;

/// Which statement an event is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum EventKind {
    /// `o` or `g`: a new object or group name.
    Group,
    /// `usemtl`: a material name.
    UseMaterial,
    /// `mtllib`: a material library file.
    Library,
    /// `s`: a smoothing group (`off` or 0: none).
    Smoothing,
}

/// A model-splitting statement and where it stands.
#[derive(Clone, Debug)]
pub(crate) struct Event {
    /// The number of this chunk's faces before it.
    pub face: usize,
    /// Its 1-based line within the chunk.
    pub line: usize,
    /// Which statement.
    pub kind: EventKind,
    /// Its argument, as tobj reads it (the rest of the line, trimmed).
    pub text: String,
}

/// What was wrong on a line of a chunk.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LineError {
    /// The 1-based line within the chunk.
    pub line: usize,
    /// What was found and what was expected.
    pub message: String,
}

/// The vertex counts of a file before a chunk, and in all, for checking face indices.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Counts {
    /// `v`, `vt` and `vn` lines before the chunk.
    pub before: [usize; 3],
    /// `v`, `vt` and `vn` lines in the whole file.
    pub total: [usize; 3],
}

/// One chunk's statements.
#[derive(Debug, Default)]
pub(crate) struct Chunk {
    /// Physical lines in the chunk.
    pub lines: usize,
    /// `v` positions.
    pub positions: Vec<[f32; 3]>,
    /// `vt` coordinates (the first two numbers).
    pub texcoords: Vec<[f32; 2]>,
    /// `vn` normals.
    pub normals: Vec<[f32; 3]>,
    /// Corner indices of every face, face after face, with the bits of those written
    /// relative (negative).
    pub corners: Corners,
    /// The number of corners of each face (`f`, or `l`, which tobj reads as one).
    pub arity: Vec<u32>,
    /// Model-splitting statements, in order.
    pub events: Vec<Event>,
    /// The first malformed line, when there is one (the chunk stops there).
    pub error: Option<LineError>,
}

/// Names of the three corner indices, for messages.
const NAMES: [&str; 3] = ["vertex", "texture coordinate", "normal"];

impl Chunk {
    /// Parses `text`, a whole number of lines; with `counts`, face indices are checked against
    /// the file's vertex counts as well, so that an index error gets its line and message.
    pub fn parse(text: &str, counts: Option<&Counts>) -> Chunk {
        Self::parse_with(text, counts, counts.is_none())
    }

    /// [`Chunk::parse`] without the fast path, for tests of it.
    #[cfg(test)]
    pub fn parse_general(text: &str) -> Chunk {
        Self::parse_with(text, None, false)
    }

    /// [`Chunk::parse`], the lines of the fast path ([`crate::obj_fast`]) read there if `fast`.
    fn parse_with(text: &str, counts: Option<&Counts>, fast: bool) -> Chunk {
        // A byte-order mark (as some Windows tools write) is not part of the first statement.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        // Arrays sized for the text's `v` and `f` lines (a triangle a face), so that they are
        // filled once rather than grown by copies into fresh memory.
        let (vertices, faces) = statement_counts(text);
        let mut chunk = Chunk {
            positions: Vec::with_capacity(vertices),
            corners: Corners::with_capacity(3 * faces),
            arity: Vec::with_capacity(faces),
            ..Chunk::default()
        };
        let mut joined = String::new();
        // The first physical line of a logical line continued by `\`, or 0.
        let mut first = 0;
        for (i, raw) in lines(text).enumerate() {
            chunk.lines = i + 1;
            if let Some(head) = raw.strip_suffix('\\') {
                if first == 0 {
                    first = i + 1;
                }
                joined.push_str(head);
                joined.push(' ');
                continue;
            }
            let (at, result) = if first == 0 {
                if fast && chunk.fast_statement(raw) {
                    continue;
                }
                (i + 1, chunk.statement(raw, i + 1, counts))
            } else {
                joined.push_str(raw);
                let result = chunk.statement(&joined, first, counts);
                joined.clear();
                (std::mem::replace(&mut first, 0), result)
            };
            if let Err(message) = result {
                chunk.error = Some(LineError { line: at, message });
                return chunk;
            }
        }
        if first != 0 {
            // A continuation on the last line continues into nothing.
            if let Err(message) = chunk.statement(&joined, first, counts) {
                chunk.error = Some(LineError {
                    line: first,
                    message,
                });
            }
        }
        chunk
    }

    /// The chunk's `v`, `vt` and `vn` counts.
    pub fn counts(&self) -> [usize; 3] {
        [
            self.positions.len(),
            self.texcoords.len(),
            self.normals.len(),
        ]
    }

    /// Makes every corner index absolute, given the counts before the chunk; false when one is
    /// out of range (before the first vertex, or beyond the file's last).
    pub fn resolve(&mut self, counts: &Counts) -> bool {
        self.corners.map(|k, index, relative| {
            let absolute = if relative {
                index as i64 + counts.before[k] as i64
            } else {
                index as i64
            };
            let ok = absolute >= 0 && absolute < counts.total[k] as i64;
            (absolute.clamp(0, i32::MAX as i64) as i32, ok)
        })
    }

    /// Reads one logical line at `line`.
    fn statement(&mut self, line: &str, at: usize, counts: Option<&Counts>) -> Result<(), String> {
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            return Ok(());
        };
        match keyword {
            "v" => {
                let p = floats::<3>(&mut words, "v", 3)?;
                // Then nothing, a w that divides the point, or an RGB colour (not kept).
                let extra = [words.next(), words.next(), words.next(), words.next()];
                let p = match extra {
                    [None, ..] | [Some(_), Some(_), Some(_), None] => p,
                    [Some(w), None, ..] => {
                        let w = number(w, "v")?;
                        if w == 0.0 {
                            return Err("`v` has a w of 0: a point at infinity".into());
                        }
                        p.map(|x| x / w)
                    }
                    _ => {
                        let n = 3 + extra.iter().flatten().count() + words.count();
                        return Err(format!(
                            "`v` expects 3 numbers, then a w or an RGB colour, found {n}"
                        ));
                    }
                };
                finite("v", &p, line)?;
                self.positions.push(p);
            }
            "vt" => {
                let t = floats::<2>(&mut words, "vt", 2)?;
                finite("vt", &t, line)?;
                self.texcoords.push(t);
            }
            "vn" => {
                let n = floats::<3>(&mut words, "vn", 3)?;
                finite("vn", &n, line)?;
                self.normals.push(n);
            }
            "f" | "l" => self.face(keyword, words, counts)?,
            "o" | "g" => {
                // tobj's reading: the line less its first character, trimmed.
                let size = line.chars().next().map_or(0, char::len_utf8);
                let name = line[size..].trim();
                self.event(EventKind::Group, at, name);
            }
            "mtllib" => {
                let rest = line.split_once(' ').unwrap_or_default().1.trim();
                self.event(EventKind::Library, at, rest);
            }
            "s" => {
                let rest = line.split_once(' ').unwrap_or_default().1.trim();
                self.event(EventKind::Smoothing, at, rest);
            }
            "usemtl" => {
                let rest = line.split_once(' ').unwrap_or_default().1.trim();
                if rest.is_empty() {
                    return Err("`usemtl` expects a material name".into());
                }
                self.event(EventKind::UseMaterial, at, rest);
            }
            _ => {}
        }
        Ok(())
    }

    /// Records an event before the next face.
    fn event(&mut self, kind: EventKind, line: usize, text: &str) {
        self.events.push(Event {
            face: self.arity.len(),
            line,
            kind,
            text: text.to_string(),
        });
    }

    /// Reads the corners of an `f` or `l` statement.
    fn face<'a>(
        &mut self,
        keyword: &str,
        words: impl Iterator<Item = &'a str>,
        counts: Option<&Counts>,
    ) -> Result<(), String> {
        let so_far = self.counts();
        let mut n = 0;
        for word in words {
            let mut corner = [MISSING; 3];
            let mut rel = 0u8;
            for (k, part) in word.split('/').enumerate() {
                if k >= 3 {
                    return Err(format!("face corner `{word}` has more than three indices"));
                }
                if part.is_empty() && k > 0 {
                    continue;
                }
                let Ok(index) = part.parse::<i64>() else {
                    return Err(format!("face index `{part}` is not an integer"));
                };
                let before = so_far[k] + counts.map_or(0, |c| c.before[k]);
                let local = match index {
                    0 => return Err(out_of_range(k, 0, counts, before)),
                    i if i > 0 => {
                        if counts.is_some_and(|c| i > c.total[k] as i64) || i > i32::MAX as i64 {
                            return Err(out_of_range(k, i, counts, before));
                        }
                        i - 1
                    }
                    i => {
                        rel |= 1 << k;
                        let local = so_far[k] as i64 + i;
                        if (counts.is_some() && i < -(before as i64)) || local < i32::MIN as i64 + 1
                        {
                            return Err(out_of_range(k, i, counts, before));
                        }
                        local
                    }
                };
                corner[k] = local as i32;
            }
            self.corners.push(corner, rel);
            n += 1;
        }
        let least = if keyword == "f" { 3 } else { 1 };
        if n < least {
            self.corners.truncate(self.corners.len() - n);
            let what = if keyword == "f" { "a face" } else { "a line" };
            return Err(format!("{what} needs at least {least} vertices, found {n}"));
        }
        self.arity.push(n as u32);
        Ok(())
    }
}

/// The message for an index out of range, naming the file's count when it is known.
fn out_of_range(k: usize, index: i64, counts: Option<&Counts>, before: usize) -> String {
    let n = counts.map_or(before, |c| c.total[k]);
    format!(
        "face {} index {index} is out of range: the file has {n} (indices run 1..={n}, or back to -{before} from this line)",
        NAMES[k]
    )
}

/// The first `N` numbers of a statement; an error when there are fewer than `min` or one is
/// not a number.
fn floats<'a, const N: usize>(
    words: &mut impl Iterator<Item = &'a str>,
    keyword: &str,
    min: usize,
) -> Result<[f32; N], String> {
    let mut out = [0.0; N];
    for (k, slot) in out.iter_mut().enumerate() {
        let Some(word) = words.next() else {
            return Err(format!(
                "`{keyword}` expects at least {min} numbers, found {k}"
            ));
        };
        *slot = number(word, keyword)?;
    }
    Ok(out)
}

/// One number of a `keyword` statement.
fn number(word: &str, keyword: &str) -> Result<f32, String> {
    word.parse::<f32>()
        .map_err(|_| format!("`{keyword}` expects numbers, found `{word}`"))
}

/// An error naming the first word of `line` that is not a finite number, when a value is not.
fn finite(keyword: &str, values: &[f32], line: &str) -> Result<(), String> {
    if values.iter().all(|x| x.is_finite()) {
        return Ok(());
    }
    let bad = line
        .split_whitespace()
        .skip(1)
        .find(|w| w.parse::<f32>().is_ok_and(|x| !x.is_finite()))
        .unwrap_or("?");
    Err(format!("`{keyword}` expects finite numbers, found `{bad}`"))
}

/// How many lines of `text` start with `v ` and with `f ` (an estimate of its vertices and
/// faces, for sizing arrays: lines that start with a blank or continue another are not counted).
pub(crate) fn statement_counts(text: &str) -> (usize, usize) {
    let b = text.as_bytes();
    let starts = std::iter::once(0).chain(memchr::memchr_iter(b'\n', b).map(|nl| nl + 1));
    let mut counts = (0, 0);
    for at in starts {
        match b.get(at..at + 2) {
            Some([b'v', b' ' | b'\t']) => counts.0 += 1,
            Some([b'f', b' ' | b'\t']) => counts.1 += 1,
            _ => {}
        }
    }
    counts
}

/// The lines of `text` as `str::lines` gives them (split after each `\n`, a `\r` before it
/// dropped, no empty last line), found by a vector search for the newlines.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = &str> {
    let mut start = 0;
    let mut newlines = memchr::memchr_iter(b'\n', text.as_bytes());
    std::iter::from_fn(move || match newlines.next() {
        Some(nl) => {
            let line = &text[start..nl];
            start = nl + 1;
            Some(line.strip_suffix('\r').unwrap_or(line))
        }
        None if start < text.len() => {
            let line = &text[start..];
            start = text.len();
            Some(line)
        }
        None => None,
    })
}

/// Byte offsets that cut `text` into runs of about `target` bytes, each ending after a newline
/// that ends a logical line (not one continued by `\`); the first is 0 and the last the length.
pub(crate) fn split_points(text: &[u8], target: usize) -> Vec<usize> {
    let mut points = vec![0];
    let mut at = 0;
    while text.len() - at > target {
        match safe_end(&text[..(at + target).min(text.len())], at) {
            Some(end) => {
                points.push(end);
                at = end;
            }
            None => break,
        }
    }
    points.push(text.len());
    points.dedup();
    points
}

/// The end (just past its newline) of the last logical line in `text[from..]`, if one ends there.
pub(crate) fn safe_end(text: &[u8], from: usize) -> Option<usize> {
    let mut end = text.len();
    loop {
        let nl = text[from..end].iter().rposition(|&b| b == b'\n')? + from;
        let body = text[..nl].strip_suffix(b"\r").unwrap_or(&text[..nl]);
        if !body.ends_with(b"\\") {
            return Some(nl + 1);
        }
        end = nl;
    }
}

/// How many `v`, `vt` and `vn` statements `text` holds (for messages, when a run stopped early).
pub(crate) fn count_vertices(text: &str) -> [usize; 3] {
    let mut n = [0usize; 3];
    let mut continued = false;
    for line in lines(text) {
        if !continued {
            match line.split_whitespace().next() {
                Some("v") => n[0] += 1,
                Some("vt") => n[1] += 1,
                Some("vn") => n[2] += 1,
                _ => {}
            }
        }
        continued = line.ends_with('\\');
    }
    n
}

#[cfg(test)]
mod tests {
    proptest::proptest! {
        /// Text of short lines with every kind of ending, split as `str::lines` splits it.
        #[test]
        fn lines_are_the_lines_str_gives(text in "([a\\r ]{0,3}(\\n|\\r\\n|\\r)?){0,8}") {
            let ours: Vec<&str> = super::lines(&text).collect();
            let std: Vec<&str> = text.lines().collect();
            proptest::prop_assert_eq!(ours, std);
        }
    }

    #[test]
    fn statements_are_counted_at_line_starts() {
        let text = "v 1 2 3\nvt 0 0\nvn 0 0 1\nf 1 2 3\n\tf 1 2 3\nv\t4 5 6\r\nf 1/1 2/2 3/3";
        assert_eq!(super::statement_counts(text), (2, 2));
        assert_eq!(super::statement_counts(""), (0, 0));
        assert_eq!(super::statement_counts("f"), (0, 0));
    }

    #[test]
    fn line_endings_at_the_end_and_alone() {
        for text in [
            "", "\n", "a", "a\n", "a\r\n", "a\r", "\r\n\r\n", "a\n\nb", "é\r\nü",
        ] {
            let ours: Vec<&str> = super::lines(text).collect();
            assert_eq!(ours, text.lines().collect::<Vec<_>>(), "{text:?}");
        }
    }
}
