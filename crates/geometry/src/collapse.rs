//! Collapsing a binary BVH (obvhs's PLOC's, or [`crate::morton`]'s) into the eight-wide
//! hierarchy of [`crate::wide`]: each wide node takes an inner node's two children and keeps
//! replacing its largest inner child (by surface area) with that child's two children until it
//! has eight (Wald et al. 2008), or takes the children the least-cost plan of
//! [`crate::collapse_plan`] chose for it. A subtree holding at most [`PACK`] triangles becomes
//! one leaf, so a BVH built with one triangle per leaf still fills its four-lane groups. The top
//! of the tree is collapsed first; the subtrees below it are collapsed in parallel and
//! concatenated, their references shifted by where they land. Only then are the leaves'
//! four-triangle groups packed, in parallel and straight into their final array, each reading
//! its triangles a few groups after asking for them.

use crate::collapse_plan::Plan;
use crate::huge::HugeArray;
use crate::tri4::Tri4;
use crate::wide::{Node8, Wide};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::rt_triangle::RtTriangle;
use obvhs::triangle::Triangle;
use rayon::prelude::*;

/// Triangles a build reads by index: obvhs's triangles, or the scene's own (its corners read
/// through its vertex indices, the same values without a copy of them).
pub(crate) trait Corners: Sync {
    /// How many triangles there are.
    fn count(&self) -> usize;
    /// Triangle `i`.
    fn triangle(&self, i: usize) -> Triangle;
    /// Asks the cache for triangle `i`, to be read soon.
    fn prefetch(&self, i: usize);
    /// A box holding the triangles' centroids (by default their own box).
    fn centroid_box(&self) -> Aabb {
        (0..self.count())
            .into_par_iter()
            .with_min_len(crate::grain::min_len(self.count()))
            .fold(Aabb::empty, |mut b, i| {
                let t = self.triangle(i);
                b.extend((t.v0 + t.v1 + t.v2) * (1.0 / 3.0));
                b
            })
            .reduce(Aabb::empty, |a, b| a.union(&b))
    }
}

impl Corners for [Triangle] {
    fn count(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn triangle(&self, i: usize) -> Triangle {
        self[i]
    }
    #[inline(always)]
    fn prefetch(&self, i: usize) {
        crate::wide::prefetch(&self[i]);
    }
}

impl Corners for crate::SceneGeometry {
    fn count(&self) -> usize {
        self.triangles.len()
    }
    #[inline(always)]
    fn triangle(&self, i: usize) -> Triangle {
        let [v0, v1, v2] = self.corners(i).map(glam::Vec3A::from);
        Triangle { v0, v1, v2 }
    }
    #[inline(always)]
    fn prefetch(&self, i: usize) {
        crate::wide::prefetch(&self.triangles[i]);
    }
    /// The vertices' box, which holds every centroid: one pass over the positions in order,
    /// not three scattered reads per triangle.
    fn centroid_box(&self) -> Aabb {
        self.positions
            .par_iter()
            .with_min_len(crate::grain::min_len(self.triangles.len()))
            .fold(Aabb::empty, |mut b, &p| {
                b.extend(p.into());
                b
            })
            .reduce(Aabb::empty, |a, b| a.union(&b))
    }
}

/// Subtrees with at most this many triangles become a single leaf.
pub(crate) const PACK: u32 = 4;
/// Wide levels collapsed before the rest is split into parallel tasks.
const TOP_LEVELS: u32 = 2;

/// The binary BVH, and the optimal collapse's plan for it when one was asked for.
struct Source<'a> {
    bvh2: &'a Bvh2,
    plan: Option<Plan>,
}

/// A candidate child of a wide node: a bvh2 node, whether it becomes a leaf, its half area.
#[derive(Clone, Copy, Default)]
struct Kid {
    node: usize,
    leaf: bool,
    area: f32,
}

impl Source<'_> {
    /// True when node `c` becomes a leaf of the wide tree: a bvh2 leaf, or a subtree of at most
    /// [`PACK`] triangles (found by a walk that gives up as soon as it sees more).
    fn is_leaf(&self, c: usize) -> bool {
        let nodes = &self.bvh2.nodes;
        if nodes[c].is_leaf() {
            return true;
        }
        let mut stack = [0usize; PACK as usize];
        let f = nodes[c].first_index as usize;
        (stack[0], stack[1]) = (f, f + 1);
        let (mut sp, mut seen) = (2, 0);
        while sp > 0 {
            sp -= 1;
            let n = &nodes[stack[sp]];
            if n.is_leaf() {
                seen += n.prim_count;
                if seen > PACK {
                    return false;
                }
            } else {
                // Every pending node holds at least one triangle.
                if seen + sp as u32 + 2 > PACK {
                    return false;
                }
                let f = n.first_index as usize;
                (stack[sp], stack[sp + 1]) = (f, f + 1);
                sp += 2;
            }
        }
        true
    }

    /// True when node `c` becomes a leaf, by the plan or else by [`Source::is_leaf`].
    fn becomes_leaf(&self, c: usize) -> bool {
        match &self.plan {
            Some(plan) => plan.is_leaf(c),
            None => self.is_leaf(c),
        }
    }

    fn kid(&self, node: usize) -> Kid {
        Kid {
            node,
            leaf: self.becomes_leaf(node),
            area: self.bvh2.nodes[node].aabb().half_area(),
        }
    }

    /// Up to eight nodes replacing inner node `b`: the plan's, or the greedy choice.
    fn collapse(&self, b: usize) -> ([Kid; 8], usize) {
        let mut kids = [Kid::default(); 8];
        if let Some(plan) = &self.plan {
            let mut nodes = [0; 8];
            let n = plan.children(self.bvh2, b, &mut nodes);
            for (k, &c) in kids.iter_mut().zip(&nodes[..n]) {
                *k = self.kid(c);
            }
            return (kids, n);
        }
        let first = self.bvh2.nodes[b].first_index as usize;
        (kids[0], kids[1]) = (self.kid(first), self.kid(first + 1));
        let mut n = 2;
        while n < 8 {
            let mut best: Option<(usize, f32)> = None;
            for (i, k) in kids[..n].iter().enumerate() {
                if !k.leaf && best.is_none_or(|(_, a)| k.area > a) {
                    best = Some((i, k.area));
                }
            }
            let Some((i, _)) = best else { break };
            let f = self.bvh2.nodes[kids[i].node].first_index as usize;
            kids[i] = self.kid(f);
            kids[n] = self.kid(f + 1);
            n += 1;
        }
        (kids, n)
    }

    /// The triangles under node `c`, in leaf order (`stack` is scratch space).
    fn triangles_under(&self, c: usize, out: &mut Vec<u32>, stack: &mut Vec<usize>) {
        out.clear();
        stack.clear();
        stack.push(c);
        while let Some(n) = stack.pop() {
            let node = &self.bvh2.nodes[n];
            let f = node.first_index as usize;
            if node.is_leaf() {
                out.extend_from_slice(
                    &self.bvh2.primitive_indices[f..f + node.prim_count as usize],
                );
            } else {
                stack.extend([f + 1, f]);
            }
        }
    }
}

/// A wide subtree while it grows, with references local to it.
#[derive(Default)]
struct Part {
    nodes: Vec<Node8>,
    /// The triangles of each four-lane group (packed once the whole tree is known).
    group_triangles: Vec<[u32; 4]>,
    depth: u32,
    /// Slots left for subtrees collapsed separately: (wide node, slot, bvh2 node, depth).
    pending: Vec<(u32, usize, usize, u32)>,
    /// Scratch space for gathering a leaf's triangles.
    ids: Vec<u32>,
    stack: Vec<usize>,
}

impl Part {
    /// Collapses the subtree under bvh2 inner node `root`; below `stop_depth`, inner children
    /// are left pending instead.
    fn grow(src: &Source, root: usize, depth: u32, stop_depth: u32) -> Self {
        let mut part = Part::default();
        part.nodes.push(Node8::empty());
        let mut work = vec![(root, 0u32, depth)];
        while let Some((b, w, depth)) = work.pop() {
            part.depth = part.depth.max(depth);
            let (kids, n) = src.collapse(b);
            for (slot, kid) in kids[..n].iter().enumerate() {
                let c = kid.node;
                let aabb = src.bvh2.nodes[c].aabb();
                if kid.leaf {
                    let leaf = part.leaf(src, c);
                    part.nodes[w as usize].set(slot, aabb.min, aabb.max, leaf);
                } else if depth + 1 >= stop_depth {
                    part.nodes[w as usize].set(slot, aabb.min, aabb.max, 0);
                    part.pending.push((w, slot, c, depth + 1));
                } else {
                    let idx = part.nodes.len() as u32;
                    part.nodes.push(Node8::empty());
                    part.nodes[w as usize].set(slot, aabb.min, aabb.max, idx);
                    work.push((c, idx, depth + 1));
                }
            }
        }
        part
    }

    /// Puts the triangles under `c` in groups of four; returns the leaf reference.
    fn leaf(&mut self, src: &Source, c: usize) -> u32 {
        let mut ids = std::mem::take(&mut self.ids);
        src.triangles_under(c, &mut ids, &mut self.stack);
        let first = self.group_triangles.len() as u32;
        for chunk in ids.chunks(4) {
            let mut g = [u32::MAX; 4];
            g[..chunk.len()].copy_from_slice(chunk);
            self.group_triangles.push(g);
        }
        self.ids = ids;
        crate::wide::leaf_ref(first, self.group_triangles.len() as u32 - first)
    }
}

/// Groups ahead whose triangles are asked of the cache while one is packed.
const PACK_AHEAD: usize = 8;

/// Packs each group's triangles (empty lanes are `u32::MAX`) into its four lanes. The triangles
/// lie in the scene's order and the groups in the tree's, so each read would miss the cache:
/// those of the group [`PACK_AHEAD`] later are asked for first, and their misses overlap.
pub(crate) fn pack_groups<T: Corners + ?Sized>(
    group_triangles: &[[u32; 4]],
    tris: &T,
) -> HugeArray<Tri4> {
    HugeArray::from_fn(group_triangles.len(), |g| {
        if let Some(ahead) = group_triangles.get(g + PACK_AHEAD) {
            for &i in ahead.iter().filter(|&&i| i != u32::MAX) {
                tris.prefetch(i as usize);
            }
        }
        let mut lanes = [RtTriangle::default(); 4];
        let mut n = 0;
        for (lane, &i) in lanes.iter_mut().zip(&group_triangles[g]) {
            if i != u32::MAX {
                *lane = RtTriangle::from(&tris.triangle(i as usize));
                n += 1;
            }
        }
        Tri4::pack(&lanes[..n])
    })
}

/// Collapses a binary BVH over `tris` into the eight-wide hierarchy, greedily or, given a beam
/// width (as a fraction of the root box's diagonal), by the least-cost [`Plan`] for it. The
/// binary tree and the collapse's own buffers are let go before the leaves' groups are packed,
/// the largest array of the build, so that they are not resident beside it.
pub(crate) fn collapse<T: Corners + ?Sized>(bvh2: Bvh2, tris: &T, optimal: Option<f32>) -> Wide {
    let Some(shape) = shape(&bvh2, optimal) else {
        return Wide {
            nodes: HugeArray::default(),
            groups: HugeArray::default(),
            group_triangles: HugeArray::default(),
            depth: 0,
            coordinate_bound: [0.0; 3],
        };
    };
    let triangles = bvh2.primitive_indices.len();
    drop(bvh2);
    crate::huge::release_free_memory(triangles);
    Wide {
        groups: pack_groups(&shape.group_triangles, tris),
        ..shape
    }
}

/// The eight-wide nodes and leaves' triangle lists of `bvh2` (its groups not yet packed), or
/// `None` for an empty tree.
fn shape(bvh2: &Bvh2, optimal: Option<f32>) -> Option<Wide> {
    if bvh2.nodes.is_empty() || bvh2.primitive_indices.is_empty() {
        return None;
    }
    let plan = optimal.map(|beam| Plan::new(bvh2, beam));
    let src = Source { bvh2, plan };
    let mut top = if src.becomes_leaf(0) {
        // A single leaf: one node with one child.
        let mut part = Part::default();
        part.nodes.push(Node8::empty());
        let leaf = part.leaf(&src, 0);
        let aabb = bvh2.nodes[0].aabb();
        part.nodes[0].set(0, aabb.min, aabb.max, leaf);
        part
    } else {
        Part::grow(&src, 0, 0, TOP_LEVELS)
    };
    let pending = std::mem::take(&mut top.pending);
    let grain = crate::grain::min_len(bvh2.primitive_indices.len());
    let mut parts: Vec<Part> = pending
        .par_iter()
        .with_min_len(grain)
        .map(|&(_, _, c, depth)| Part::grow(&src, c, depth, u32::MAX))
        .collect();
    // Where each part lands, after the top and the parts before it.
    let (mut node_at, mut group_at) = (top.nodes.len() as u32, top.group_triangles.len() as u32);
    let mut depth = top.depth;
    for (part, &(w, slot, ..)) in parts.iter_mut().zip(&pending) {
        top.nodes[w as usize].set_ref(slot, node_at);
        let (dn, dg) = (node_at, group_at);
        part.nodes
            .par_iter_mut()
            .with_min_len(grain)
            .for_each(|n| n.shift_refs(dn, dg));
        node_at += part.nodes.len() as u32;
        group_at += part.group_triangles.len() as u32;
        depth = depth.max(part.depth);
    }
    let coordinate_bound = top.nodes[0].coordinate_bound();
    let all = std::iter::once(&top).chain(&parts);
    let group_triangles = HugeArray::concat(
        &all.clone()
            .map(|p| &p.group_triangles[..])
            .collect::<Vec<_>>(),
    );
    Some(Wide {
        nodes: HugeArray::concat(&all.map(|p| &p.nodes[..]).collect::<Vec<_>>()),
        groups: HugeArray::default(),
        group_triangles,
        depth,
        coordinate_bound,
    })
}
