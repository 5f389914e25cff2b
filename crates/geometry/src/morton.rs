//! A binary BVH from Morton codes (Lauterbach et al. 2009's linear BVH, with Karras 2012's split
//! rule; Embree's low-quality build is of this kind): each triangle's centroid, scaled into a
//! box that holds the centroids (for a scene, its vertices' box), is given a Morton code of
//! b = min(21, ⌊(64 − index bits)/3⌋) bits per axis, its bits interleaved so that sorting the
//! codes orders the triangles along a Z curve. The code keeps the triangle's index in its low
//! bits, so that every key differs and the order is a function of the input alone. A range of
//! the sorted keys is split where its first and last codes first differ (the highest bit of
//! their exclusive or: the halves of that octree cell), or in its middle where their codes are
//! equal, down to ranges of at most [`crate::collapse::PACK`] triangles, which become leaves. A
//! node's box is its children's union. The tree is laid out as obvhs's [`Bvh2`] (the root at 0,
//! siblings side by side), so that the collapse to eight wide takes it as it takes PLOC's.
//! The top is split one range at a time into tasks; each task's inner nodes are counted (its
//! splits alone), and then the tasks write their nodes in parallel, in place. A tree of one
//! task writes its nodes into room for the most it can have (2(n − 1) slots), cut afterwards.
//!
//! Against PLOC it saves the clustering passes and their buffers: one array of keys, sorted by
//! radix (on one thread, only their code bits: [`crate::key_sort`]; a small mesh's few
//! thousand by comparison, [`crate::grain`]), and binary leaves of up to
//! four triangles where PLOC's hold one (fewer nodes to write). Its trees trace about as fast
//! as PLOC's with the nearest neighbour only on scanned meshes, and worse on architecture
//! (large walls beside small ornaments), whose centroids the Z curve orders poorly.

use crate::collapse::{Corners, PACK};
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::node::Bvh2Node;
use rayon::prelude::*;
use rdst::RadixSort;

/// A parallel task of the build holds at least this many triangles (fewer are not worth one).
const PARALLEL_MIN: usize = 8192;
/// About how many tasks a large build is split into.
const TASKS: usize = 64;

/// Bits a key keeps for the triangle index, given the triangle count.
fn index_bits(count: usize) -> u32 {
    (usize::BITS - count.saturating_sub(1).leading_zeros()).max(1)
}

/// The Morton code of cell (x, y, z): their low 21 bits interleaved, x's highest.
#[inline(always)]
fn interleave(x: u64, y: u64, z: u64) -> u64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "bmi2"))]
    {
        use std::arch::x86_64::_pdep_u64;
        const EVERY_THIRD: u64 = 0x1249_2492_4924_9249;
        // SAFETY: BMI2 is enabled for this build (the cfg above); pdep has no memory operands.
        unsafe {
            _pdep_u64(x, EVERY_THIRD << 2)
                | _pdep_u64(y, EVERY_THIRD << 1)
                | _pdep_u64(z, EVERY_THIRD)
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "bmi2")))]
    {
        spread(x) << 2 | spread(y) << 1 | spread(z)
    }
}

/// `x`'s low 21 bits spread out to every third bit.
#[cfg_attr(all(target_arch = "x86_64", target_feature = "bmi2"), allow(dead_code))]
fn spread(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    (x | x << 2) & 0x1249_2492_4924_9249
}

/// The sorted keys: each triangle's Morton code above its index.
fn sorted_keys<T: Corners + ?Sized>(triangles: &T, idx_bits: u32) -> Vec<u64> {
    let centre = |i: usize| {
        let t = triangles.triangle(i);
        (t.v0 + t.v1 + t.v2) * (1.0 / 3.0)
    };
    let bounds = triangles.centroid_box();
    let per_axis = ((64 - idx_bits) / 3).min(21);
    let cells = ((1u64 << per_axis) - 1) as f32;
    let extent = bounds.diagonal();
    // A flat axis (all centroids in one plane) scales to 0, not to a division by zero.
    let scale = Vec3A::select(extent.cmpgt(Vec3A::ZERO), cells / extent, Vec3A::ZERO);
    let n = triangles.count();
    let mut keys: Vec<u64> = (0..n)
        .into_par_iter()
        .with_min_len(crate::grain::min_len(n))
        .map(|i| {
            let q = ((centre(i) - bounds.min) * scale).clamp(Vec3A::ZERO, Vec3A::splat(cells));
            let code = interleave(q.x as u64, q.y as u64, q.z as u64);
            code << idx_bits | i as u64
        })
        .collect();
    if crate::grain::serial(n) {
        // A few thousand keys: a comparison sort is quicker than the radix passes' counts
        // (2–7 % of a small mesh's build). The keys differ, so every sort orders them alike.
        keys.sort_unstable();
    } else if rayon::current_num_threads() == 1 {
        // The indices are in order already: only the codes need sorting (half the passes).
        crate::key_sort::sort_above(&mut keys, idx_bits);
    } else {
        keys.radix_sort_unstable();
    }
    keys
}

/// Where range `keys` (longer than one) splits: after the keys below the highest bit at which
/// its first and last codes differ, or at its middle where the codes are equal.
fn split(keys: &[u64], idx_bits: u32) -> usize {
    let differ = (keys[0] ^ keys[keys.len() - 1]) >> idx_bits;
    if differ == 0 {
        return keys.len() / 2;
    }
    let bit = 1u64 << (63 - differ.leading_zeros() + idx_bits);
    // The range shares every bit above `bit`: the keys with it set come last.
    keys.partition_point(|&k| k & bit == 0)
}

/// What every node of a build reads.
struct Ctx<'a, T: ?Sized> {
    triangles: &'a T,
    keys: &'a [u64],
    idx_bits: u32,
}

/// The triangle index a key keeps in its low `idx_bits` bits.
fn index_of(key: u64, idx_bits: u32) -> u32 {
    (key & ((1u64 << idx_bits) - 1)) as u32
}

impl<T: Corners + ?Sized> Ctx<'_, T> {
    /// The box of the triangles at sorted positions `range`.
    fn leaf_box(&self, range: std::ops::Range<usize>) -> Aabb {
        self.keys[range].iter().fold(Aabb::empty(), |b, &k| {
            let t = index_of(k, self.idx_bits) as usize;
            b.union(&self.triangles.triangle(t).aabb())
        })
    }

    /// The inner nodes of the subtree over sorted positions `range` (its splits alone, no
    /// boxes): its descendants take two slots for each.
    fn inner_nodes(&self, range: std::ops::Range<usize>) -> usize {
        if range.len() <= PACK as usize {
            return 0;
        }
        let m = range.start + split(&self.keys[range.clone()], self.idx_bits);
        1 + self.inner_nodes(range.start..m) + self.inner_nodes(m..range.end)
    }

    /// The root of the subtree over sorted positions `range`, its descendants written into
    /// `out` (children pairs depth first from slot `*next` on; slot 0 is node number `base`).
    fn grow(
        &self,
        range: std::ops::Range<usize>,
        out: &mut [Bvh2Node],
        next: &mut usize,
        base: usize,
    ) -> Bvh2Node {
        if range.len() <= PACK as usize {
            let aabb = self.leaf_box(range.clone());
            return Bvh2Node::new(aabb, range.len() as u32, range.start as u32);
        }
        let m = range.start + split(&self.keys[range.clone()], self.idx_bits);
        let pair = *next;
        *next += 2;
        let a = self.grow(range.start..m, out, next, base);
        let b = self.grow(m..range.end, out, next, base);
        (out[pair], out[pair + 1]) = (a, b);
        Bvh2Node::new(a.aabb().union(b.aabb()), 0, (base + pair) as u32)
    }
}

/// The binary BVH over `triangles` (the module's rules).
pub(crate) fn build<T: Corners + ?Sized>(triangles: &T) -> Bvh2 {
    let n = triangles.count();
    if n == 0 {
        return Bvh2::default();
    }
    let idx_bits = index_bits(n);
    let keys = sorted_keys(triangles, idx_bits);
    let ctx = Ctx {
        triangles,
        keys: &keys,
        idx_bits,
    };
    // The top of the tree, split one range at a time until the ranges are small enough to be
    // built as tasks; `tasks` holds each one's slot in `top` and its range.
    // The same tasks on any number of threads, so that the layout is the same too.
    let task_size = (n / TASKS).max(PARALLEL_MIN);
    let mut top = vec![Bvh2Node::default()];
    let (mut tasks, mut split_nodes) = (Vec::new(), Vec::new());
    let mut todo = vec![(0usize, 0..n)];
    while let Some((me, range)) = todo.pop() {
        if range.len() <= task_size {
            tasks.push((me, range));
            continue;
        }
        let m = range.start + split(&keys[range.clone()], idx_bits);
        let pair = top.len();
        top.extend([Bvh2Node::default(); 2]);
        top[me] = Bvh2Node::new(Aabb::empty(), 0, pair as u32);
        split_nodes.push(me);
        todo.push((pair + 1, m..range.end));
        todo.push((pair, range.start..m));
    }
    let grain = crate::grain::min_len(n);
    let nodes = match &tasks[..] {
        [(0, range)] => ctx.whole(range.clone()),
        _ => ctx.in_tasks(top, &tasks, &split_nodes, grain),
    };
    Bvh2 {
        nodes,
        primitive_indices: keys
            .par_iter()
            .with_min_len(grain)
            .map(|&k| index_of(k, idx_bits))
            .collect(),
        ..Bvh2::default()
    }
}

impl<T: Corners + ?Sized> Ctx<'_, T> {
    /// The nodes of a tree of one task, over all of `range`: written into room for the most it
    /// can have (each split leaves both sides non-empty, so at most n − 1 inner nodes of two
    /// slots each) and cut to those written, instead of counted first. The same layout.
    fn whole(&self, range: std::ops::Range<usize>) -> Vec<Bvh2Node> {
        let mut nodes: Vec<Bvh2Node> = bytemuck::zeroed_vec(1 + 2 * (range.len() - 1));
        let mut written = 0;
        nodes[0] = self.grow(range, &mut nodes[1..], &mut written, 1);
        nodes.truncate(1 + written);
        nodes
    }

    /// The nodes of the tree whose `top` was split into `tasks` (each one's slot and range) at
    /// `split_nodes`: each task's descendants land after the top and the tasks before it,
    /// counted first (the splits alone), then written in place, in parallel.
    fn in_tasks(
        &self,
        mut top: Vec<Bvh2Node>,
        tasks: &[(usize, std::ops::Range<usize>)],
        split_nodes: &[usize],
        grain: usize,
    ) -> Vec<Bvh2Node> {
        let sizes: Vec<usize> = tasks
            .par_iter()
            .with_min_len(grain)
            .map(|(_, range)| 2 * self.inner_nodes(range.clone()))
            .collect();
        let total = top.len() + sizes.iter().sum::<usize>();
        let mut nodes: Vec<Bvh2Node> = bytemuck::zeroed_vec(total);
        let (head, mut rest) = nodes.split_at_mut(top.len());
        let mut regions = Vec::with_capacity(tasks.len());
        let mut base = top.len();
        for &size in &sizes {
            let (region, tail) = std::mem::take(&mut rest).split_at_mut(size);
            regions.push((region, base));
            (rest, base) = (tail, base + size);
        }
        let roots: Vec<Bvh2Node> = regions
            .into_par_iter()
            .zip(tasks)
            .with_min_len(grain)
            .map(|((region, base), (_, range))| self.grow(range.clone(), region, &mut 0, base))
            .collect();
        for (&(me, _), root) in tasks.iter().zip(roots) {
            top[me] = root;
        }
        // The top's inner boxes, children before parents (a node is split after its parent).
        for &i in split_nodes.iter().rev() {
            let f = top[i].first_index as usize;
            let aabb = top[f].aabb().union(top[f + 1].aabb());
            top[i].set_aabb(aabb);
        }
        head.copy_from_slice(&top);
        nodes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obvhs::triangle::Triangle;

    /// Every triangle in exactly one leaf of at most PACK, each box holding what is under it,
    /// every inner node's children a pair of slots after it, and no slot left unused.
    fn check(tris: &[Triangle]) {
        let b = build(tris);
        let mut seen = vec![0u32; tris.len()];
        let mut stack = vec![0usize];
        let mut reached = 0;
        let contains = |outer: &Aabb, inner: &Aabb| {
            outer.min.cmple(inner.min).all() && outer.max.cmpge(inner.max).all()
        };
        while let Some(i) = stack.pop() {
            reached += 1;
            let node = &b.nodes[i];
            let f = node.first_index as usize;
            if node.prim_count > 0 {
                assert!(node.prim_count <= PACK);
                for &p in &b.primitive_indices[f..f + node.prim_count as usize] {
                    seen[p as usize] += 1;
                    assert!(contains(node.aabb(), &tris[p as usize].aabb()));
                }
            } else {
                assert!(f > i, "node {i}'s children at {f}");
                for c in [f, f + 1] {
                    assert!(contains(node.aabb(), b.nodes[c].aabb()));
                    stack.push(c);
                }
            }
        }
        assert!(
            seen.iter().all(|&s| s == 1),
            "a triangle in no leaf or in two"
        );
        assert_eq!(reached, b.nodes.len(), "every node slot reached once");
    }

    /// `n` small triangles scattered over a cube.
    fn soup(n: usize, seed: u64) -> Vec<Triangle> {
        crate::test_rng::triangle_soup(n, seed, 1.0, 0.01)
    }

    #[test]
    fn spreading_interleaves_bits() {
        assert_eq!(spread(0b1011), 0b001_000_001_001);
        assert_eq!(spread(0x1f_ffff), 0x1249_2492_4924_9249);
        // Codes order the cells of a 2 × 2 × 2 grid by z, then y, then x bits.
        let code = |x: u64, y: u64, z: u64| spread(x) << 2 | spread(y) << 1 | spread(z);
        assert_eq!(code(1, 0, 0), 4);
        assert_eq!(code(0, 1, 1), 3);
        // The instruction path, where the build has one, gives the same codes.
        let mut u = crate::test_rng::signed_uniforms(7);
        for _ in 0..1000 {
            let [x, y, z] = [(); 3].map(|_| ((u() + 1.0) * 1_048_575.0) as u64);
            assert_eq!(interleave(x, y, z), code(x, y, z));
        }
    }

    #[test]
    fn a_range_splits_at_its_highest_differing_bit_or_its_middle() {
        let idx = 4;
        let keys = [
            0b0001 << idx,
            0b0010 << idx | 1,
            0b0100 << idx | 2,
            0b0101 << idx | 3,
        ];
        assert_eq!(split(&keys, idx), 2);
        let same = [7 << idx, 7 << idx | 1, 7 << idx | 2];
        assert_eq!(split(&same, idx), 1);
    }

    #[test]
    fn every_triangle_lies_in_one_leaf_inside_every_box_above_it() {
        for n in [1, 2, 4, 5, 17, 1000] {
            check(&soup(n, n as u64));
        }
        // Large enough for the top to be split into parallel tasks.
        check(&soup(3 * PARALLEL_MIN + 11, 5));
    }

    #[test]
    fn equal_and_flat_centroids_still_make_a_tree() {
        // Every centroid the same (equal codes: middle splits), then all in one plane.
        let t = Triangle {
            v0: Vec3A::ZERO,
            v1: Vec3A::X,
            v2: Vec3A::Y,
        };
        check(&[t; 100]);
        let flat: Vec<Triangle> = soup(500, 9)
            .into_iter()
            .map(|t| Triangle {
                v0: t.v0 * Vec3A::new(1.0, 1.0, 0.0),
                v1: t.v1 * Vec3A::new(1.0, 1.0, 0.0),
                v2: t.v2 * Vec3A::new(1.0, 1.0, 0.0),
            })
            .collect();
        check(&flat);
    }

    #[test]
    fn the_tree_depends_on_the_triangles_alone() {
        // One thread sorts the codes alone (`key_sort`), more sort whole keys (rdst).
        let tris = soup(20_000, 3);
        let on = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| build(&tris[..]))
        };
        let (a, b) = (on(2), on(1));
        assert_eq!(a.primitive_indices, b.primitive_indices);
        assert_eq!(
            bytemuck::cast_slice::<_, u8>(&a.nodes),
            bytemuck::cast_slice::<_, u8>(&b.nodes)
        );
    }
}
