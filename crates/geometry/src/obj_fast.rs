//! The fast path of the two statements that make up nearly all of a big mesh, `v x y z` and
//! `f` with its corners, read from the line's bytes: words split at ASCII whitespace, corner
//! indices read digit by digit, coordinates by `f32`'s own parser. It takes only lines it reads
//! exactly as the general reader ([`Chunk::parse`]) does, and keeps nothing of a line it
//! declines: any other statement, a `v` with a w or a colour, a word that is not a number, a
//! value that is not finite, an index of 0 or beyond 32 bits, a line with a byte outside ASCII.
//! The general reader then reads that line, with the same values or the same error.

use crate::obj_chunk::{Chunk, MISSING};

/// The most corners a face read here may have (longer ones are read by the general reader).
const MOST_CORNERS: usize = 16;

/// Whether `b` separates words, as `char::is_whitespace` says of an ASCII character.
#[inline(always)]
fn blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\x0b' | b'\x0c' | b'\r')
}

/// The words of an ASCII line, as `split_whitespace` gives them.
#[inline(always)]
fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|&b| blank(b)).filter(|w| !w.is_empty())
}

/// An integer as `i64`'s parser reads it (an optional sign, then decimal digits), if it has at
/// most 18 digits (no overflow); `None` otherwise.
/// (`str::parse::<i64>` here, after `str::from_utf8`, made the full dragon's load on one
/// thread 0.30–0.33 s at best against 0.26–0.28 s.)
#[inline(always)]
fn integer(word: &[u8]) -> Option<i64> {
    let (negative, digits) = match word.split_first()? {
        (b'-', rest) => (true, rest),
        (b'+', rest) => (false, rest),
        _ => (false, word),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut n = 0i64;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        n = n * 10 + i64::from(d - b'0');
    }
    Some(if negative { -n } else { n })
}

/// A finite coordinate, as `f32`'s parser reads `word`.
#[inline(always)]
fn coordinate(word: &[u8]) -> Option<f32> {
    // SAFETY: the line was checked to be ASCII, so every slice of it is UTF-8.
    let text = unsafe { std::str::from_utf8_unchecked(word) };
    text.parse::<f32>().ok().filter(|x| x.is_finite())
}

impl Chunk {
    /// Reads `line` if it is a statement of the fast path (see the module), true then; false,
    /// with nothing kept, for the general reader to read it.
    #[inline]
    pub(crate) fn fast_statement(&mut self, line: &str) -> bool {
        let bytes = line.as_bytes();
        match bytes {
            [b'v', b, ..] if blank(*b) && bytes.is_ascii() => self.fast_vertex(&bytes[2..]),
            [b'f', b, ..] if blank(*b) && bytes.is_ascii() => self.fast_face(&bytes[2..]),
            _ => false,
        }
    }

    /// `v` with exactly three finite numbers.
    fn fast_vertex(&mut self, rest: &[u8]) -> bool {
        let mut w = words(rest);
        let (Some(x), Some(y), Some(z), None) = (w.next(), w.next(), w.next(), w.next()) else {
            return false;
        };
        let (Some(x), Some(y), Some(z)) = (coordinate(x), coordinate(y), coordinate(z)) else {
            return false;
        };
        self.positions.push([x, y, z]);
        true
    }

    /// `f` with three to [`MOST_CORNERS`] corners, each `v`, `v/t`, `v//n` or `v/t/n`, whose
    /// indices are in range of what a chunk can check alone.
    fn fast_face(&mut self, rest: &[u8]) -> bool {
        let so_far = self.counts();
        let mut corners = [[MISSING; 3]; MOST_CORNERS];
        let mut relative = [0u8; MOST_CORNERS];
        let mut n = 0;
        for word in words(rest) {
            if n == MOST_CORNERS {
                return false;
            }
            let mut corner = [MISSING; 3];
            let mut rel = 0u8;
            for (k, part) in word.split(|&b| b == b'/').enumerate() {
                if k >= 3 {
                    return false;
                }
                if part.is_empty() && k > 0 {
                    continue;
                }
                let local = match integer(part) {
                    Some(i) if i > 0 && i <= i32::MAX as i64 => i - 1,
                    Some(i) if i < 0 => {
                        rel |= 1 << k;
                        let local = so_far[k] as i64 + i;
                        if local < i32::MIN as i64 + 1 {
                            return false;
                        }
                        local
                    }
                    _ => return false,
                };
                corner[k] = local as i32;
            }
            (corners[n], relative[n]) = (corner, rel);
            n += 1;
        }
        if n < 3 {
            return false;
        }
        for (&c, &r) in corners[..n].iter().zip(&relative[..n]) {
            self.corners.push(c, r);
        }
        self.arity.push(n as u32);
        true
    }
}

#[cfg(test)]
mod tests {
    use crate::obj_chunk::Chunk;

    /// The chunk of `text` with the fast path, and the chunk the general reader alone makes.
    fn both(text: &str) -> (Chunk, Chunk) {
        (Chunk::parse(text, None), Chunk::parse_general(text))
    }

    #[test]
    fn the_fast_path_reads_what_the_general_reader_reads() {
        let text = "v 1 2 3\nv\t-0.5e-3  +2.25 7\r\nv 1 2 3 0.5\nv 1 2 3 1 0 0\nvt 0.5 0.5\n\
                    vn 0 0 1\nf 1 2 3\nf -1 -2 -3 -4\nf 1/1 2/1 3/1\nf 1//1 2//1 3//1\n\
                    f 1/1/1 2/1/1 3/1/1 4/1/1\nf +1 2 3\nl 1 2\nv 1 2 3 # a comment\n\
                    f 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18\nv 1\u{a0}2 3\n";
        let (fast, general) = both(text);
        assert_eq!(fast.error, general.error);
        assert_eq!(fast.positions, general.positions);
        assert_eq!(fast.corners, general.corners);
        assert_eq!(fast.arity, general.arity);
        assert_eq!(fast.counts(), [6, 1, 1]);
    }

    #[test]
    fn lines_it_declines_get_the_general_readers_errors() {
        for bad in [
            "v 1 zero 3\n",
            "v 1 inf 3\n",
            "v 1 2\n",
            "v 1 2 3\nf 1 2\n",
            "v 1 2 3\nf 0 1 2\n",
            "v 1 2 3\nf 1 2 x\n",
            "v 1 2 3\nf 1/2/3/4 1 1\n",
            "v 1 2 3\nf 99999999999 1 1\n",
            "v 1 2 3\nf 1 2 -99999999999\n",
            "v 1 2 3\nf /1 1 1\n",
        ] {
            let (fast, general) = both(bad);
            assert!(general.error.is_some(), "{bad:?}");
            assert_eq!(fast.error, general.error, "{bad:?}");
            assert_eq!(fast.corners, general.corners, "{bad:?}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        /// Lines made of the characters these statements are made of, read both ways.
        #[test]
        fn any_lines_of_these_characters_read_the_same_both_ways(
            text in "((v|f|vt|l)[ \t]{1,2}[-+0-9./e ]{0,24}\r?\n){1,12}"
        ) {
            let (fast, general) = both(&text);
            proptest::prop_assert_eq!(&fast.error, &general.error);
            proptest::prop_assert_eq!(
                fast.positions.iter().map(|p| p.map(f32::to_bits)).collect::<Vec<_>>(),
                general.positions.iter().map(|p| p.map(f32::to_bits)).collect::<Vec<_>>()
            );
            proptest::prop_assert_eq!(&fast.corners, &general.corners);
            proptest::prop_assert_eq!(&fast.arity, &general.arity);
        }
    }
}
