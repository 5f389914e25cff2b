//! A rect light sampled on a regular grid, as POV-Ray's `area_light` (without `jitter` or
//! `adaptive`) samples it: n1 × n2 points along its edges, corners included, point (i, j) at
//! (u, v) = (i/(n1 − 1), j/(n2 − 1)) (the middle of an edge of one point), the same for every
//! shaded point.
//!
//! POV-Ray does not take the points' plain mean. It averages the region's four corners, and
//! while a region spans more than two points along an edge it splits it into four quarters,
//! [a, ⌊(a + b)/2⌋] and [⌈(a + b)/2⌉, b] along each edge, and averages the quarters' values
//! instead (3.7's `TraceAreaLightSubsetShadowRay`, whose adaptive test never stops it before
//! level 100). Where an edge's count is odd the middle point belongs to both halves, so it
//! weighs more. The weights factor by edge: point (i, j) weighs w(n1, i)·w(n2, j), with
//! w(n, k) the share of point k in one edge's recursion over 0..=n − 1:
//!
//! share(a, b) = ½(δ_a + δ_b) when b − a ≤ 1, else ½·share(a, ⌊m⌋) + ½·share(⌈m⌉, b), m = (a + b)/2.
//!
//! [`Area::grid_weight`] gives n·w(n, k) per edge, so weights are relative to the plain mean:
//! every weight is 1 on an edge of 1, 2, 4, 8… points (no point is shared), and an edge of 3
//! weighs ¾, 1½, ¾. They are dyadic fractions, exact in `f32`, and an edge's weights sum to n.

use crate::shape::Area;

impl Area {
    /// The (u, v) ∈ [0, 1]² of sample `index` on the grid n1 × n2: (i/(n1 − 1), j/(n2 − 1)) for
    /// index = j·n1 + i, the middle along an edge of one point.
    pub fn grid_point(grid: [u32; 2], index: u32) -> [f32; 2] {
        // A validated grid has a point along each edge; an empty edge reads as one.
        let [n1, n2] = grid.map(|n| n.max(1));
        let at = |k: u32, n: u32| {
            if n > 1 {
                k as f32 / (n - 1) as f32
            } else {
                0.5
            }
        };
        [at(index % n1, n1), at(index / n1 % n2, n2)]
    }

    /// The weight of sample `index` on the grid n1 × n2 relative to the plain mean (the
    /// module's rule: POV-Ray's recursive quarters): the product of its two edges' n·w(n, k).
    pub fn grid_weight(grid: [u32; 2], index: u32) -> f32 {
        let [n1, n2] = grid.map(|n| n.max(1));
        edge_weight(n1, index % n1) * edge_weight(n2, index / n1 % n2)
    }
}

/// n·w(n, k): point k's share of an edge of n ≥ 1 points, times n.
fn edge_weight(n: u32, k: u32) -> f32 {
    (f64::from(n) * share(0, n - 1, k)) as f32
}

/// Point k's share in the recursive average over the points a..=b of an edge (the module's
/// formula; a == b is one point, of share 1).
fn share(a: u32, b: u32, k: u32) -> f64 {
    if b - a <= 1 {
        return 0.5 * (f64::from(u8::from(k == a)) + f64::from(u8::from(k == b)));
    }
    let (low, high) = ((a + b) / 2, (a + b).div_ceil(2));
    let mut s = 0.0;
    if k <= low {
        s += 0.5 * share(a, low, k);
    }
    if k >= high {
        s += 0.5 * share(high, b, k);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_spans_the_rect_corner_to_corner_row_by_row() {
        let g = |n, i| Area::grid_point(n, i);
        assert_eq!(g([2, 2], 0), [0.0, 0.0]);
        assert_eq!(g([2, 2], 1), [1.0, 0.0]);
        assert_eq!(g([2, 2], 2), [0.0, 1.0]);
        assert_eq!(g([2, 2], 3), [1.0, 1.0]);
        assert_eq!(g([5, 3], 7), [0.5, 0.5]);
        assert_eq!(g([5, 3], 14), [1.0, 1.0]);
        // One point along an edge sits in its middle.
        assert_eq!(g([1, 3], 2), [0.5, 1.0]);
    }

    /// POV-Ray's recursion over the region [u1, u2] × [v1, v2] of an n1 × n2 grid written out
    /// as it is, on the values `f` at the grid's points (u·n2 + v, POV-Ray's order).
    fn povray(f: &[f64], n2: usize, [u1, v1, u2, v2]: [usize; 4]) -> f64 {
        let at = |u: usize, v: usize| f[u * n2 + v];
        let mut c = [at(u1, v1), at(u2, v1), at(u1, v2), at(u2, v2)];
        if u2 - u1 > 1 || v2 - v1 > 1 {
            let (ul, uh) = ((u1 + u2) / 2, (u1 + u2).div_ceil(2));
            let (vl, vh) = ((v1 + v2) / 2, (v1 + v2).div_ceil(2));
            c = [
                povray(f, n2, [u1, v1, ul, vl]),
                povray(f, n2, [uh, v1, u2, vl]),
                povray(f, n2, [u1, vh, ul, v2]),
                povray(f, n2, [uh, vh, u2, v2]),
            ];
        }
        (c[0] + c[1] + c[2] + c[3]) * 0.25
    }

    #[test]
    fn the_weights_are_povrays_recursive_average_of_the_grid() {
        for n1 in 1..=9u32 {
            for n2 in 1..=9u32 {
                let count = (n1 * n2) as usize;
                let mut sum = 0.0f64;
                for index in 0..n1 * n2 {
                    let (i, j) = ((index % n1) as usize, (index / n1) as usize);
                    // The recursion's weight of one point: its value on a grid of one 1.
                    let mut f = vec![0.0; count];
                    f[i * n2 as usize + j] = 1.0;
                    let expected =
                        povray(&f, n2 as usize, [0, 0, n1 as usize - 1, n2 as usize - 1]);
                    let w = Area::grid_weight([n1, n2], index);
                    assert_eq!(
                        f64::from(w),
                        expected * count as f64,
                        "{n1} × {n2}, ({i}, {j})"
                    );
                    sum += f64::from(w);
                }
                assert_eq!(sum, count as f64, "{n1} × {n2}: the weights' mean is 1");
            }
        }
    }

    #[test]
    fn shared_middle_points_weigh_more() {
        let edge = |n: u32| -> Vec<f32> { (0..n).map(|k| Area::grid_weight([n, 1], k)).collect() };
        assert_eq!(edge(3), [0.75, 1.5, 0.75]);
        assert_eq!(edge(5), [0.625, 1.25, 1.25, 1.25, 0.625]);
        // No point is shared on edges of a power of two: the plain mean.
        for n in [1, 2, 4, 8, 16, 64] {
            assert!(edge(n).iter().all(|&w| w == 1.0), "{n}");
        }
        // Symmetric along each edge, and the product of the edges' weights.
        for n in 1..=64 {
            let e = edge(n);
            assert!(e.iter().eq(e.iter().rev()), "{n}");
        }
        assert_eq!(Area::grid_weight([3, 5], 3 + 1), 1.5 * 1.25);
        // An empty edge (never validated) reads as one point, not a division by zero.
        assert_eq!(Area::grid_weight([0, 3], 1), 1.5);
        assert_eq!(Area::grid_point([0, 3], 1), [0.5, 0.5]);
    }
}
