//! Sorting keys whose low bits are already in order: a least-significant-digit radix sort of
//! the bits above them alone. Each pass distributes the keys by one digit of [`DIGIT`] bits,
//! keeping the order of keys with equal digits (stable), so after the passes over bits
//! `low..64` the keys are ordered by those bits and, among equal ones, as they came. When the
//! keys came in increasing order of their low bits (a Morton code above the triangle's index,
//! made in index order), that is their full order, and the passes over the index bits that a
//! sort of whole keys makes are saved (the full dragon's 42 code bits take four passes instead
//! of eight). All passes' digit counts are taken in one read; a pass whose digit is the same
//! for every key (the bits above the codes' highest) is skipped.

/// Bits sorted per pass (2,048 buckets: the counts and the buckets' open cache lines fit L2).
const DIGIT: u32 = 11;
/// Buckets per pass.
const BUCKETS: usize = 1 << DIGIT;

/// Sorts `keys` by their bits from `low` up, stably (see the module).
pub(crate) fn sort_above(keys: &mut Vec<u64>, low: u32) {
    let n = keys.len();
    if n < 2 || low >= 64 {
        return;
    }
    // Passes over every bit above `low`: one whose digit no key has set is skipped below.
    let passes = (64 - low).div_ceil(DIGIT) as usize;
    let digit = |k: u64, pass: usize| ((k >> (low + pass as u32 * DIGIT)) as usize) & (BUCKETS - 1);
    let mut counts = vec![[0usize; BUCKETS]; passes];
    for &k in keys.iter() {
        for (pass, c) in counts.iter_mut().enumerate() {
            c[digit(k, pass)] += 1;
        }
    }
    let mut from = std::mem::take(keys);
    let mut to = vec![0u64; n];
    for (pass, c) in counts.iter_mut().enumerate() {
        if c.contains(&n) {
            continue;
        }
        // Each bucket's first place.
        let mut at = 0;
        for m in c.iter_mut() {
            (*m, at) = (at, at + *m);
        }
        for &k in &from {
            let d = digit(k, pass);
            to[c[d]] = k;
            c[d] += 1;
        }
        std::mem::swap(&mut from, &mut to);
    }
    *keys = from;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keys of random high bits (of `high` bits) above their index (of `low` bits).
    fn keys(n: usize, low: u32, high: u32, mut seed: u64) -> Vec<u64> {
        // splitmix64
        let mut next = move || {
            seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let z = (seed ^ seed >> 30).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            let z = (z ^ z >> 27).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ z >> 31
        };
        (0..n as u64)
            .map(|i| (next() >> (64 - high)) << low | i)
            .collect()
    }

    #[test]
    fn keys_in_index_order_come_out_as_a_full_sort_gives_them() {
        for (n, low, high, seed) in [
            (0, 1, 10, 1),
            (1, 1, 10, 2),
            (1000, 10, 3, 3),
            (5000, 13, 51, 4),
            (100_000, 17, 42, 5),
            (70_000, 17, 1, 6),
        ] {
            let mut ours = keys(n, low, high, seed);
            let mut full = ours.clone();
            full.sort_unstable();
            sort_above(&mut ours, low);
            assert_eq!(ours, full, "{n} keys, {low} low bits, {high} high bits");
        }
    }

    #[test]
    fn equal_digits_keep_their_order() {
        // Sorting by the bits above 4 only: keys equal there keep their input order, which is
        // not the order of their low bits.
        let mut k = vec![0x35, 0x12, 0x3f, 0x10, 0x31, 0x2a];
        sort_above(&mut k, 4);
        assert_eq!(k, vec![0x12, 0x10, 0x2a, 0x35, 0x3f, 0x31]);
    }
}
