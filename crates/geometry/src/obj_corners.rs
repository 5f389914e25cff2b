//! A chunk's face corners, in columns: every corner's `v` index, and its `vt` index, `vn`
//! index and relative-index bits only once some corner of the chunk has one (the corners
//! before it then take "none" there). A corner is the triple (v, vt, vn), `MISSING` where it
//! has no such index, as written. The Stanford scans' `f a b c` faces then take 4 bytes a
//! corner rather than 13: the full dragon's parsed runs held 34 MB of corners (871,306
//! triangles, three corners of 13 bytes), most of it "none", written into fresh pages.

use crate::obj_chunk::MISSING;

/// The corners of a chunk's faces, face after face.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Corners {
    /// Each corner's `v` index.
    v: Vec<i32>,
    /// Each corner's `vt` index, or nothing while no corner has one.
    t: Vec<i32>,
    /// Each corner's `vn` index, or nothing while no corner has one.
    n: Vec<i32>,
    /// Each corner's relative bits (bit k: index k was written negative), or nothing while
    /// none has one.
    relative: Vec<u8>,
}

/// Appends `value` to `column`, which holds a value for each of the first `len` corners or is
/// empty (all `none`); an empty column stays so while `value` is `none`.
fn push_to<T: Copy + PartialEq>(column: &mut Vec<T>, len: usize, value: T, none: T) {
    if column.is_empty() {
        if value == none {
            return;
        }
        column.resize(len, none);
    }
    column.push(value);
}

impl Corners {
    /// Room for `n` corners' `v` indices.
    pub fn with_capacity(n: usize) -> Self {
        Corners {
            v: Vec::with_capacity(n),
            ..Corners::default()
        }
    }

    /// The number of corners.
    pub fn len(&self) -> usize {
        self.v.len()
    }

    /// Appends a corner and its relative bits.
    pub fn push(&mut self, corner: [i32; 3], relative: u8) {
        let len = self.v.len();
        push_to(&mut self.t, len, corner[1], MISSING);
        push_to(&mut self.n, len, corner[2], MISSING);
        push_to(&mut self.relative, len, relative, 0);
        self.v.push(corner[0]);
    }

    /// Keeps the first `len` corners.
    pub fn truncate(&mut self, len: usize) {
        self.v.truncate(len);
        self.t.truncate(len);
        self.n.truncate(len);
        self.relative.truncate(len);
    }

    /// Corner `i`.
    pub fn get(&self, i: usize) -> [i32; 3] {
        let or_missing = |c: &[i32]| c.get(i).copied().unwrap_or(MISSING);
        [self.v[i], or_missing(&self.t), or_missing(&self.n)]
    }

    /// Replaces each index (not `MISSING`) by `f(k, index, relative)`, k being 0, 1 or 2 for
    /// `v`, `vt` or `vn`; false if any call was.
    pub fn map(&mut self, mut f: impl FnMut(usize, i32, bool) -> (i32, bool)) -> bool {
        let mut ok = true;
        let relative = &self.relative;
        for (k, column) in [&mut self.v, &mut self.t, &mut self.n]
            .into_iter()
            .enumerate()
        {
            for (i, index) in column.iter_mut().enumerate() {
                if *index == MISSING {
                    continue;
                }
                let rel = relative.get(i).is_some_and(|&r| r & (1 << k) != 0);
                let (mapped, fine) = f(k, *index, rel);
                *index = mapped;
                ok &= fine;
            }
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_read_back_as_pushed_whichever_columns_they_need() {
        let pushed = [
            ([4, MISSING, MISSING], 0u8),
            ([-2, MISSING, MISSING], 1),
            ([7, 3, MISSING], 0),
            ([1, MISSING, 9], 4),
            ([0, MISSING, MISSING], 0),
        ];
        let mut c = Corners::with_capacity(2);
        for (k, &(corner, rel)) in pushed.iter().enumerate() {
            c.push(corner, rel);
            assert_eq!(c.len(), k + 1);
            assert!((0..=k).all(|i| c.get(i) == pushed[i].0));
        }
        // Only v-indices: the other columns are never made.
        let mut plain = Corners::default();
        plain.push([1, MISSING, MISSING], 0);
        plain.push([2, MISSING, MISSING], 0);
        assert!(plain.t.is_empty() && plain.n.is_empty() && plain.relative.is_empty());
        // Truncated into the columns' prefix, and pushed on again.
        c.truncate(3);
        assert_eq!(c.len(), 3);
        c.push([5, 6, 8], 2);
        assert_eq!(c.get(2), [7, 3, MISSING]);
        assert_eq!(c.get(3), [5, 6, 8]);
        // Every index but MISSING is visited once, with its relative bit.
        let mut seen = Vec::new();
        assert!(!c.map(|k, i, rel| {
            seen.push((k, i, rel));
            (i + 100, i != 6)
        }));
        seen.sort();
        let mut want = vec![
            (0, 4, false),
            (0, -2, true),
            (0, 7, false),
            (0, 5, false),
            (1, 3, false),
            (1, 6, true),
            (2, 8, false),
        ];
        want.sort();
        assert_eq!(seen, want);
        assert_eq!(c.get(1), [98, MISSING, MISSING]);
        assert_eq!(c.get(3), [105, 106, 108]);
    }
}
