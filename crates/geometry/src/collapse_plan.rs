//! The collapse to eight wide that minimises the SAH cost of [`crate::BvhStats::sah_cost`] for
//! a given binary tree (Ylitie, Karras and Laine 2017, "Efficient incoherent ray traversal on
//! GPUs through compressed wide BVHs", §4.1). For each binary node n with area A(n) and each
//! i ≤ 8, C(n, i) is the least cost of covering n's subtree with at most i children of a wide
//! node, worked out from the leaves up:
//!
//!   C(n, 1) = A(n)                  a leaf, if n holds at most [`PACK`] triangles (one group)
//!           = A(n) + D(n, 8)        otherwise, a wide node whose children cover n's two halves
//!   C(n, i) = min(C(n, 1), D(n, i)),    D(n, i) = min over 1 ≤ j < i of C(l, j) + C(r, i − j)
//!
//! (1 per node entered, 1 per four-triangle group, each weighted by its box's area). A binary
//! leaf is a leaf at A(n) per group. The greedy collapse of [`crate::collapse`] opens the
//! largest child first instead, which is faster to build and costs a few per cent more.
//!
//! The area is that of the box grown by a beam's width w on each axis,
//! A(n) = (x + w)(y + w) + (y + w)(z + w) + (z + w)(x + w) for a box of sides x, y, z: a packet of
//! coherent rays, a beam w wide, meets a box when its middle ray meets the box grown by w (their
//! Minkowski sum), so that is what its chance of visiting the box scales with (w = 0 is the
//! single-ray heuristic). Boxes much smaller than a beam then pay for being many, and the plan
//! makes fewer and fuller leaves. w is [`BEAM`] of the root box's diagonal.

use crate::collapse::PACK;
use obvhs::bvh2::Bvh2;
use std::sync::atomic::{AtomicU64, Ordering};
use wide::f32x8;

/// A subtree's least costs C(n, i) for i = 1..=8, and its triangles counted up to [`PACK`] + 1.
#[derive(Clone, Copy)]
struct Cost {
    c: [f32; 8],
    count: u32,
}

/// The beam width the plan assumes, as a fraction of the root box's diagonal: of the order of a
/// 4 × 4 tile's footprint on a mesh that fills a 1024² frame (an estimate; the value was chosen
/// by measurement, see BENCHMARKS.md).
pub(crate) const BEAM: f32 = 0.01;

/// The half surface area of `aabb` grown by `w` on each axis.
pub(crate) fn grown_area(aabb: &obvhs::aabb::Aabb, w: f32) -> f32 {
    let d = aabb.diagonal() + glam::Vec3A::splat(w);
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// Binary levels below the root whose two halves are planned in parallel.
const PARALLEL_LEVELS: u32 = 10;

/// The choices for one binary node, packed in a word: byte k (k < 7) is the split for at most
/// i = k + 2 children (0 when the node itself is the one child, else j: the left half gets at
/// most j children and the right half at most i − j); the last byte holds the j of D(n, 8), how
/// the node's halves share the eight children of its own wide node, and in its top bit whether
/// the node, as one child, is a leaf.
type Packed = u64;

/// The least costs of a binary leaf of `count` triangles with box area `area`, and its choices.
fn leaf(area: f32, count: u32) -> (Cost, Packed) {
    let groups = count.div_ceil(4).max(1) as f32;
    let cost = Cost {
        c: [area * groups; 8],
        count: count.min(PACK + 1),
    };
    (cost, 1 << 63)
}

/// The least costs of an inner binary node of box area `area` with halves `l` and `r`, and its
/// choices.
fn inner(area: f32, l: &Cost, r: &Cost) -> (Cost, Packed) {
    choose(area, l, r, splits(l, r))
}

/// D(n, i) and its j for i = 1..=8 (lane i − 1; D(n, 1) is infinite), all eight at once: for
/// each j, C(l, j) plus `r`'s costs shifted up j lanes (lane i − 1 gets C(r, i − j); lanes
/// below j, where i ≤ j, get infinity), kept where lower than the best so far. The same sums
/// and comparisons, in the same order of j, as [`splits_scalar`]'s, so the same values.
fn splits(l: &Cost, r: &Cost) -> ([f32; 8], [u8; 8]) {
    // r's costs after eight infinities: the eight from 8 − j on are r's shifted up j lanes.
    let mut rows = [f32::INFINITY; 16];
    rows[8..].copy_from_slice(&r.c);
    let (mut d, mut dj) = (f32x8::splat(f32::INFINITY), f32x8::ZERO);
    for j in 1..8 {
        let shifted: [f32; 8] = rows[8 - j..16 - j].try_into().expect("eight lanes");
        let c = f32x8::splat(l.c[j - 1]) + f32x8::from(shifted);
        let lower = c.simd_lt(d);
        d = lower.bitselect(c, d);
        dj = lower.bitselect(f32x8::splat(j as f32), dj);
    }
    (d.to_array(), dj.to_array().map(|j| j as u8))
}

/// [`splits`] one sum at a time: the rule as the module states it.
#[cfg(test)]
fn splits_scalar(l: &Cost, r: &Cost) -> ([f32; 8], [u8; 8]) {
    let mut d = [f32::INFINITY; 8];
    let mut dj = [0u8; 8];
    for i in 2..=8 {
        for j in 1..i {
            let c = l.c[j - 1] + r.c[i - j - 1];
            if c < d[i - 1] {
                (d[i - 1], dj[i - 1]) = (c, j as u8);
            }
        }
    }
    (d, dj)
}

/// [`inner`] with [`splits_scalar`]: the test's oracle.
#[cfg(test)]
fn inner_scalar(area: f32, l: &Cost, r: &Cost) -> (Cost, Packed) {
    choose(area, l, r, splits_scalar(l, r))
}

/// An inner node's least costs and choices from its splits' D(n, i) and j: C(n, 1) is the node
/// as one child, and each C(n, i) the lower of that and D(n, i).
fn choose(area: f32, l: &Cost, r: &Cost, (d, dj): ([f32; 8], [u8; 8])) -> (Cost, Packed) {
    let count = (l.count + r.count).min(PACK + 1);
    let is_leaf = count <= PACK;
    let one = if is_leaf { area } else { area + d[7] };
    let mut cost = Cost { c: [one; 8], count };
    let mut packed = (u64::from(is_leaf) << 63) | (u64::from(dj[7]) << 56);
    for i in 1..8 {
        if d[i] < one {
            cost.c[i] = d[i];
            packed |= u64::from(dj[i]) << (8 * (i - 1));
        }
    }
    (cost, packed)
}

/// The optimal collapse's choices for every node of a binary tree.
pub(crate) struct Plan {
    choices: Vec<AtomicU64>,
    /// The beam width w, in scene units.
    w: f32,
}

impl Plan {
    /// Works out the choices of every node of `bvh2` for a beam of `beam` times the root box's
    /// diagonal, children before parents, the top levels' halves in parallel.
    pub(crate) fn new(bvh2: &Bvh2, beam: f32) -> Self {
        let plan = Plan {
            choices: (0..bvh2.nodes.len()).map(|_| AtomicU64::new(0)).collect(),
            w: bvh2
                .nodes
                .first()
                .map_or(0.0, |root| beam * root.aabb().diagonal().length()),
        };
        if !bvh2.nodes.is_empty() {
            if crate::grain::serial(bvh2.primitive_indices.len()) {
                plan.solve(bvh2, 0);
            } else {
                plan.solve_parallel(bvh2, 0, 0);
            }
        }
        plan
    }

    fn set(&self, n: usize, packed: Packed) {
        self.choices[n].store(packed, Ordering::Relaxed);
    }

    fn get(&self, n: usize) -> Packed {
        self.choices[n].load(Ordering::Relaxed)
    }

    /// Plans node `n`'s subtree, its two halves in parallel while above [`PARALLEL_LEVELS`].
    fn solve_parallel(&self, bvh2: &Bvh2, n: usize, level: u32) -> Cost {
        let node = &bvh2.nodes[n];
        if node.is_leaf() || level >= PARALLEL_LEVELS {
            return self.solve(bvh2, n);
        }
        let f = node.first_index as usize;
        let (l, r) = rayon::join(
            || self.solve_parallel(bvh2, f, level + 1),
            || self.solve_parallel(bvh2, f + 1, level + 1),
        );
        let (cost, packed) = inner(grown_area(node.aabb(), self.w), &l, &r);
        self.set(n, packed);
        cost
    }

    /// Plans node `n`'s subtree by a post-order walk, its costs kept on a stack as an RPN
    /// calculator keeps its values: a node pushed again, marked, under its two halves, takes
    /// their two costs off when it comes back.
    fn solve(&self, bvh2: &Bvh2, n: usize) -> Cost {
        let mut walk = vec![(n, false)];
        let mut costs: Vec<Cost> = Vec::new();
        while let Some((n, halves_done)) = walk.pop() {
            let node = &bvh2.nodes[n];
            let area = grown_area(node.aabb(), self.w);
            let (cost, packed) = if node.is_leaf() {
                leaf(area, node.prim_count)
            } else if halves_done {
                let r = costs.pop().expect("the right half's cost");
                let l = costs.pop().expect("the left half's cost");
                inner(area, &l, &r)
            } else {
                let f = node.first_index as usize;
                walk.extend([(n, true), (f + 1, false), (f, false)]);
                continue;
            };
            self.set(n, packed);
            costs.push(cost);
        }
        costs.pop().expect("the subtree's cost")
    }

    /// True when binary node `n`, as one child of a wide node, becomes a leaf.
    pub(crate) fn is_leaf(&self, n: usize) -> bool {
        self.get(n) >> 63 != 0
    }

    /// The binary nodes that become the children of the wide node made of inner node `b`, into
    /// `out`; returns how many.
    pub(crate) fn children(&self, bvh2: &Bvh2, b: usize, out: &mut [usize; 8]) -> usize {
        let f = bvh2.nodes[b].first_index as usize;
        let j = ((self.get(b) >> 56) & 0x7f) as usize;
        let n = self.cover(bvh2, f, j, out, 0);
        self.cover(bvh2, f + 1, 8 - j, out, n)
    }

    /// Writes from `out[at]` the at most `i` binary nodes that cover node `n`'s subtree at
    /// least cost; returns where they end.
    fn cover(&self, bvh2: &Bvh2, n: usize, i: usize, out: &mut [usize; 8], at: usize) -> usize {
        let j = if i == 1 {
            0
        } else {
            ((self.get(n) >> (8 * (i - 2))) & 0xff) as usize
        };
        if j == 0 {
            out[at] = n;
            return at + 1;
        }
        let f = bvh2.nodes[n].first_index as usize;
        let at = self.cover(bvh2, f, j, out, at);
        self.cover(bvh2, f + 1, i - j, out, at)
    }
}

#[cfg(test)]
mod tests {
    use super::{BEAM, grown_area};
    use crate::collapse::{PACK, collapse};
    use crate::preset::BuildPreset;
    use obvhs::bvh2::Bvh2;
    use obvhs::bvh2::builder::build_bvh2_from_tris;
    use obvhs::triangle::Triangle;
    use std::time::Duration;

    /// `n` small triangles scattered in a cube, from `seed`.
    fn soup(n: usize, seed: u64) -> Vec<Triangle> {
        crate::test_rng::triangle_soup(n, seed, 4.0, 0.5)
    }

    fn bvh2_of(tris: &[Triangle]) -> Bvh2 {
        build_bvh2_from_tris(tris, BuildPreset::Medium.params(), &mut Duration::default())
    }

    /// Triangles under binary node `n`.
    fn count(b: &Bvh2, n: usize) -> u32 {
        let node = &b.nodes[n];
        let f = node.first_index as usize;
        match node.is_leaf() {
            true => node.prim_count,
            false => count(b, f) + count(b, f + 1),
        }
    }

    /// Every set of at most `k` binary nodes covering node `n`'s subtree.
    fn covers(b: &Bvh2, n: usize, k: usize) -> Vec<Vec<usize>> {
        let mut all = vec![vec![n]];
        let node = &b.nodes[n];
        if !node.is_leaf() && k >= 2 {
            let f = node.first_index as usize;
            for l in covers(b, f, k - 1) {
                for r in covers(b, f + 1, k - l.len()) {
                    all.push([l.clone(), r].concat());
                }
            }
        }
        all
    }

    /// The least cost of node `n` as one child of a wide node, by trying every cover of its
    /// halves: a leaf if it holds at most PACK triangles, else a wide node (boxes grown by `w`).
    fn exhaustive(b: &Bvh2, n: usize, w: f32) -> f64 {
        let node = &b.nodes[n];
        let area = f64::from(grown_area(node.aabb(), w));
        if node.is_leaf() {
            return area * f64::from(node.prim_count.div_ceil(4).max(1));
        }
        if count(b, n) <= PACK {
            return area;
        }
        area + wide_children(b, n, w)
    }

    /// The least cost of the eight children of a wide node made of inner node `n`.
    fn wide_children(b: &Bvh2, n: usize, w: f32) -> f64 {
        let f = b.nodes[n].first_index as usize;
        let mut best = f64::INFINITY;
        for l in covers(b, f, 7) {
            for r in covers(b, f + 1, 8 - l.len()) {
                let c: f64 = l.iter().chain(&r).map(|&c| exhaustive(b, c, w)).sum();
                best = best.min(c);
            }
        }
        best
    }

    /// The beam widths the tests plan for: none (the single-ray heuristic), the builds' own,
    /// and a wide one; with each box's growth in scene units for `b`.
    fn beams(b: &Bvh2) -> [(f32, f32); 3] {
        let diagonal = b.nodes[0].aabb().diagonal().length();
        [0.0, BEAM, 0.2].map(|beam| (beam, beam * diagonal))
    }

    #[test]
    fn the_plan_collapses_at_the_least_cost_of_every_cover() {
        for (n, seed) in [(9, 1), (14, 2), (20, 3), (26, 4), (30, 5)] {
            let tris = soup(n, seed);
            let b = bvh2_of(&tris);
            for (beam, w) in beams(&b) {
                let root = f64::from(grown_area(b.nodes[0].aabb(), w));
                let least = 1.0 + wide_children(&b, 0, w) / root;
                let planned =
                    f64::from(collapse(b.clone(), &tris[..], Some(beam)).sah_cost_grown(w));
                let greedy = f64::from(collapse(b.clone(), &tris[..], None).sah_cost_grown(w));
                assert!(
                    (planned - least).abs() <= 1e-5 * least,
                    "{n} triangles, beam {beam}: planned {planned}, least {least}"
                );
                assert!(
                    greedy >= least * (1.0 - 1e-5),
                    "{n}, beam {beam}: greedy {greedy} < {least}"
                );
            }
        }
    }

    #[test]
    fn the_plan_never_costs_more_than_the_greedy_collapse() {
        let mut strictly_less = 0;
        for seed in 0..6 {
            let tris = soup(3000, seed);
            let b = bvh2_of(&tris);
            for (beam, w) in beams(&b) {
                let planned = collapse(b.clone(), &tris[..], Some(beam)).sah_cost_grown(w);
                let greedy = collapse(b.clone(), &tris[..], None).sah_cost_grown(w);
                assert!(planned <= greedy * (1.0 + 1e-5), "{planned} > {greedy}");
                strictly_less += usize::from(planned < greedy * 0.999);
            }
        }
        assert!(
            strictly_less >= 6,
            "the plan did better than greedy {strictly_less} times"
        );
    }

    #[test]
    fn a_wider_beam_makes_fewer_leaves() {
        // Boxes smaller than the beam pay for being many, so planning for a beam never makes
        // more groups, and on a soup of small triangles makes fewer.
        let tris = soup(3000, 9);
        let b = bvh2_of(&tris);
        let groups: Vec<usize> = beams(&b)
            .map(|(beam, _)| collapse(b.clone(), &tris[..], Some(beam)).groups.len())
            .to_vec();
        assert!(groups[0] > groups[1] && groups[1] > groups[2], "{groups:?}");
    }

    #[test]
    fn the_vector_step_gives_the_scalar_rules_costs_and_choices() {
        use super::{Cost, inner, inner_scalar};
        let mut u = crate::test_rng::signed_uniforms(17);
        for case in 0..20_000 {
            // Costs falling with i as the plan's do, some of them equal (ties pick the least j),
            // and counts on both sides of a leaf's.
            let mut side = || {
                let mut c = [0.0f32; 8];
                let mut at = 1.0 + u().abs() * 4.0;
                for x in &mut c {
                    if case % 3 != 0 {
                        at = (at - u().abs()).max(0.25);
                    }
                    *x = if case % 5 == 0 { at.round() } else { at };
                }
                Cost {
                    c,
                    count: (u().abs() * 6.0) as u32,
                }
            };
            let (l, r) = (side(), side());
            let area = 0.5 + u().abs() * 8.0;
            let (a, pa) = inner(area, &l, &r);
            let (b, pb) = inner_scalar(area, &l, &r);
            assert_eq!(a.c.map(f32::to_bits), b.c.map(f32::to_bits), "case {case}");
            assert_eq!((a.count, pa), (b.count, pb), "case {case}");
        }
    }
}
