//! The tree: one structure serving neighbour search (and, later, gravity).
//!
//! Nodes are stored in depth-first order with *skip* pointers: `first_child` descends, `next`
//! jumps past the node's whole subtree. Any walk is then a single loop without a stack, and the
//! same walk serves binary (k-d) and 2^D-ary (octree) builders. Each node covers a contiguous
//! range of particle slots: the builder returns the permutation that makes this so, and the
//! particle store is re-ordered by it, so leaves are contiguous in memory. Three builders
//! (`TreeKind`) produce this one structure; the walks do not know which built it.

pub mod kd;
pub mod nn_tree;
pub mod octree;

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};

/// `[tree]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub kind: TreeKind,
    /// Maximum particles per leaf cell.
    pub leaf_size: usize,
    /// Rebuild the tree (and re-order the particles) every this many steps; in between, the
    /// same structure is re-stocked: bounding boxes, supports and cell moments recomputed.
    pub rebuild_every: u64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TreeKind {
    /// Balanced binary tree split at the median of the longest axis.
    Kd,
    /// Barnes-Hut octree (2^D cubic children, empty ones omitted).
    Octree,
    /// Binary tree built bottom-up by merging nearest-neighbour nodes.
    NearestNeighbour,
}

impl TreeKind {
    pub const ALL: [TreeKind; 3] = [TreeKind::Kd, TreeKind::Octree, TreeKind::NearestNeighbour];
}

/// Builds a tree of the given kind over `pos`. Returns the tree and the permutation `perm`
/// such that slot `k` holds particle `perm[k]`; the caller re-orders its arrays by `perm` and
/// then calls `Tree::restock`.
pub fn build<const D: usize>(
    kind: TreeKind,
    pos: &[Vector<D>],
    leaf_size: usize,
) -> (Tree<D>, Vec<usize>) {
    match kind {
        TreeKind::Kd => kd::build(pos, leaf_size),
        TreeKind::Octree => octree::build(pos, leaf_size),
        TreeKind::NearestNeighbour => nn_tree::build(pos, leaf_size),
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            kind: TreeKind::Kd,
            leaf_size: 32,
            rebuild_every: 1,
        }
    }
}

impl Section for Params {
    const NAME: &'static str = "tree";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        check(
            (1..=4096).contains(&self.leaf_size),
            "tree.leaf_size",
            || format!("must lie in 1..=4096, got {}", self.leaf_size),
        )?;
        check(self.rebuild_every >= 1, "tree.rebuild_every", || {
            "must be at least 1".into()
        })
    }
}

use crate::boundary::Boundary;
use crate::math::Vector;

/// Marks "no node" (a leaf's `first_child`, the last node's `next`).
pub const NONE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
pub struct Node<const D: usize> {
    /// Bounding box of the particle positions in the node.
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    /// Largest kernel support radius (SUPPORT * h) of the node's particles.
    pub r_max: f64,
    pub first_child: u32,
    /// Next node in depth-first order after this node's subtree (NONE at the end).
    pub next: u32,
    /// First particle slot and particle count.
    pub start: u32,
    pub count: u32,
}

impl<const D: usize> Node<D> {
    pub fn is_leaf(&self) -> bool {
        self.first_child == NONE
    }

    pub fn range(&self) -> std::ops::Range<usize> {
        self.start as usize..(self.start + self.count) as usize
    }
}

/// A built tree over particle slots `0..n`.
#[derive(Clone, Debug, Default)]
pub struct Tree<const D: usize> {
    pub nodes: Vec<Node<D>>,
    /// Leaf node indices in slot order (leaf k covers slots before leaf k+1's).
    pub leaves: Vec<u32>,
}

impl<const D: usize> Tree<D> {
    /// Recomputes bounding boxes and support radii bottom-up for the current positions and
    /// supports, keeping the structure (the "re-stock" between rebuilds): the leaves from
    /// their particles in parallel (each leaf reads only its own slots), then the internal
    /// nodes from their children.
    pub fn restock(&mut self, pos: &[Vector<D>], support: &[f64]) {
        use rayon::prelude::*;
        self.nodes
            .par_iter_mut()
            .with_min_len(crate::parallel::CHEAP_ITEMS / 16)
            .filter(|node| node.is_leaf())
            .for_each(|node| {
                let mut lo = Vector::splat(f64::INFINITY);
                let mut hi = Vector::splat(f64::NEG_INFINITY);
                let mut r_max: f64 = 0.0;
                for s in node.range() {
                    lo = lo.min(&pos[s]);
                    hi = hi.max(&pos[s]);
                    r_max = r_max.max(support[s]);
                }
                node.lo = lo;
                node.hi = hi;
                node.r_max = r_max;
            });
        for n in (0..self.nodes.len()).rev() {
            let node = self.nodes[n];
            if node.is_leaf() {
                continue;
            }
            let mut lo = Vector::splat(f64::INFINITY);
            let mut hi = Vector::splat(f64::NEG_INFINITY);
            let mut r_max: f64 = 0.0;
            let mut c = node.first_child;
            while c != node.next && c != NONE {
                let child = &self.nodes[c as usize];
                lo = lo.min(&child.lo);
                hi = hi.max(&child.hi);
                r_max = r_max.max(child.r_max);
                c = child.next;
            }
            let node = &mut self.nodes[n];
            node.lo = lo;
            node.hi = hi;
            node.r_max = r_max;
        }
    }

    /// Calls `visit(slot)` for every particle whose position may lie within `radius` of the box
    /// [lo, hi] (exactly those leaves whose boxes are that close are scanned, and each of their
    /// particles is tested against the box). With `use_support`, the test distance for a
    /// particle is max(radius, its own support): the gather-scatter criterion.
    #[allow(clippy::too_many_arguments)]
    pub fn for_each_near_box(
        &self,
        lo: &Vector<D>,
        hi: &Vector<D>,
        radius: f64,
        use_support: bool,
        pos: &[Vector<D>],
        support: &[f64],
        boundary: &Boundary<D>,
        visit: impl FnMut(usize),
    ) {
        self.for_each_near_box_from(
            0,
            lo,
            hi,
            radius,
            use_support,
            pos,
            support,
            boundary,
            visit,
        )
    }

    /// `for_each_near_box` over the slots from `first` on only: the subtrees of lower slots
    /// are not entered.
    #[allow(clippy::too_many_arguments)]
    pub fn for_each_near_box_from(
        &self,
        first: usize,
        lo: &Vector<D>,
        hi: &Vector<D>,
        radius: f64,
        use_support: bool,
        pos: &[Vector<D>],
        support: &[f64],
        boundary: &Boundary<D>,
        mut visit: impl FnMut(usize),
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let periods = boundary.periods();
        let mut n = 0u32;
        while n != NONE {
            let node = &self.nodes[n as usize];
            if node.range().end <= first {
                n = node.next;
                continue;
            }
            let reach = if use_support {
                radius.max(node.r_max)
            } else {
                radius
            };
            let d2 = periods.box_box_distance2(lo, hi, &node.lo, &node.hi);
            if d2 >= reach * reach {
                n = node.next;
                continue;
            }
            if node.is_leaf() {
                // The leaf's members within reach are listed first, without a branch per
                // member (which pass is hard to predict), then visited.
                let mut near = [0u32; 32];
                let range = node.range();
                let mut from = range.start.max(first);
                while from < range.end {
                    let last = range.end.min(from + near.len());
                    let mut found = 0;
                    for s in from..last {
                        let r = if use_support {
                            radius.max(support[s])
                        } else {
                            radius
                        };
                        near[found] = s as u32;
                        let d2 = periods.box_box_distance2(&pos[s], &pos[s], lo, hi);
                        found += usize::from(d2 < r * r);
                    }
                    for &s in &near[..found] {
                        visit(s as usize);
                    }
                    from = last;
                }
                n = node.next;
            } else {
                n = node.first_child;
            }
        }
    }
}

/// Squared distance between two boxes, with minimum image on periodic axes.
#[inline]
pub fn box_box_distance2<const D: usize>(
    alo: &Vector<D>,
    ahi: &Vector<D>,
    blo: &Vector<D>,
    bhi: &Vector<D>,
    boundary: &Boundary<D>,
) -> f64 {
    boundary.periods().box_box_distance2(alo, ahi, blo, bhi)
}

/// Squared distance from a point to a box, with minimum image on periodic axes.
#[inline]
pub fn point_box_distance2<const D: usize>(
    p: &Vector<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
    boundary: &Boundary<D>,
) -> f64 {
    box_box_distance2(p, p, lo, hi, boundary)
}

/// Structural checks shared by the builders' unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use super::{NONE, Tree};
    use crate::math::Vector;

    /// Deterministic random numbers (splitmix64).
    pub struct Rng(pub u64);

    impl Rng {
        pub fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
        }

        pub fn points<const D: usize>(&mut self, n: usize) -> Vec<Vector<D>> {
            (0..n)
                .map(|_| Vector::from_fn(|_| self.uniform()))
                .collect()
        }

        /// Half uniform in the unit cube, half in a few tight Gaussian-ish clumps.
        pub fn clustered<const D: usize>(&mut self, n: usize) -> Vec<Vector<D>> {
            let centres = self.points::<D>(3);
            let mut out = self.points::<D>(n / 2);
            let mut c = 0;
            while out.len() < n {
                let w = [1e-2, 1e-4, 1e-7][c % 3];
                let p = centres[c % 3]
                    + Vector::from_fn(|_| {
                        w * (self.uniform() + self.uniform() + self.uniform() - 1.5)
                    });
                out.push(p);
                c += 1;
            }
            out
        }
    }

    /// Shape of a checked tree.
    #[derive(Debug)]
    pub struct Shape {
        pub max_leaf_depth: usize,
        pub min_children: usize,
        pub max_children: usize,
        /// Leaves holding more than `leaf_size` (coincident particles only).
        pub overfull_leaves: usize,
    }

    /// Asserts the output contract of a builder: `perm` is a permutation; the skip-pointer walk
    /// visits every node once in storage order; every internal node's first child follows it,
    /// its 2+ children tile its slot range and link to each other by `next`, and its `next`
    /// jumps exactly past its subtree; `leaves` lists the leaf nodes in slot order, covering
    /// every slot once; leaves hold at most `leaf_size` particles unless their particles lie
    /// within `coincident` of each other on every axis.
    pub fn check_structure<const D: usize>(
        pos: &[Vector<D>],
        tree: &Tree<D>,
        perm: &[usize],
        leaf_size: usize,
        coincident: f64,
    ) -> Shape {
        let n = pos.len();
        assert_eq!(perm.len(), n);
        let mut hit = vec![false; n];
        for &k in perm {
            assert!(!hit[k], "particle {k} twice in perm");
            hit[k] = true;
        }
        let mut shape = Shape {
            max_leaf_depth: 0,
            min_children: usize::MAX,
            max_children: 0,
            overfull_leaves: 0,
        };
        if n == 0 {
            assert!(tree.nodes.is_empty() && tree.leaves.is_empty());
            return shape;
        }
        let root = tree.nodes[0];
        assert_eq!((root.start, root.count), (0, n as u32), "root range");

        let mut order = Vec::new();
        let mut k = 0u32;
        while k != NONE {
            order.push(k as usize);
            assert!(order.len() <= tree.nodes.len(), "walk does not end");
            let node = &tree.nodes[k as usize];
            k = if node.is_leaf() {
                node.next
            } else {
                node.first_child
            };
        }
        assert_eq!(
            order,
            (0..tree.nodes.len()).collect::<Vec<_>>(),
            "walk order"
        );

        let total = subtree(pos, tree, perm, 0, 0, leaf_size, coincident, &mut shape);
        assert_eq!(total, tree.nodes.len(), "unreachable nodes");

        let leaf_nodes: Vec<u32> = (0..tree.nodes.len() as u32)
            .filter(|&i| tree.nodes[i as usize].is_leaf())
            .collect();
        assert_eq!(tree.leaves, leaf_nodes, "leaf list");
        let mut owned = vec![false; n];
        let mut next_slot = 0;
        for &l in &tree.leaves {
            let node = tree.nodes[l as usize];
            assert_eq!(node.start as usize, next_slot, "leaves out of slot order");
            next_slot += node.count as usize;
            for s in node.range() {
                assert!(!owned[s], "slot {s} in two leaves");
                owned[s] = true;
            }
        }
        assert_eq!(next_slot, n, "leaves do not cover every slot");
        shape
    }

    /// Checks node `n`'s subtree at `depth`; returns its node count.
    #[allow(clippy::too_many_arguments)]
    fn subtree<const D: usize>(
        pos: &[Vector<D>],
        tree: &Tree<D>,
        perm: &[usize],
        n: usize,
        depth: usize,
        leaf_size: usize,
        coincident: f64,
        shape: &mut Shape,
    ) -> usize {
        let node = tree.nodes[n];
        assert!(node.count >= 1, "node {n} is empty");
        let size = if node.is_leaf() {
            shape.max_leaf_depth = shape.max_leaf_depth.max(depth);
            if node.count as usize > leaf_size {
                shape.overfull_leaves += 1;
                let first = pos[perm[node.start as usize]];
                for s in node.range() {
                    let d = pos[perm[s]] - first;
                    assert!(
                        (0..D).all(|k| d[k].abs() <= coincident),
                        "leaf {n} holds {} > {leaf_size} particles that do not coincide",
                        node.count
                    );
                }
            }
            1
        } else {
            assert_eq!(node.first_child as usize, n + 1, "first child of {n}");
            let mut size = 1;
            let mut c = n + 1;
            let mut slot = node.start;
            let mut children = 0;
            loop {
                let child = tree.nodes[c];
                assert_eq!(child.start, slot, "children of {n} do not tile it");
                slot += child.count;
                children += 1;
                let sub = subtree(pos, tree, perm, c, depth + 1, leaf_size, coincident, shape);
                size += sub;
                let end = node.start + node.count;
                if slot == end {
                    assert_eq!(child.next, node.next, "last child of {n} skips elsewhere");
                    break;
                }
                assert!(slot < end, "children overrun {n}");
                assert_eq!(child.next as usize, c + sub, "sibling link in {n}");
                c += sub;
            }
            assert!(children >= 2, "node {n} has one child");
            shape.min_children = shape.min_children.min(children);
            shape.max_children = shape.max_children.max(children);
            size
        };
        let after = n + size;
        let expected = if after == tree.nodes.len() {
            NONE
        } else {
            after as u32
        };
        assert_eq!(node.next, expected, "skip pointer of node {n}");
        size
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::{Rng, check_structure};
    use super::*;

    fn all_kinds<const D: usize>(seed: u64) {
        let mut rng = Rng(seed);
        for n in [0, 1, 2, 3, 5, 17, 100, 1000, 4097] {
            let sets = [rng.points::<D>(n), rng.clustered::<D>(n)];
            for pos in &sets {
                for kind in TreeKind::ALL {
                    for leaf_size in [0, 1, 2, 8, 32] {
                        let (tree, perm) = build(kind, pos, leaf_size);
                        let tol = if kind == TreeKind::Octree {
                            // The refinement limit: cubes of 2^-MAX_LEVEL of the root side.
                            2f64.powi(1 - octree::MAX_LEVEL as i32) * 2.0
                        } else {
                            0.0
                        };
                        let shape = check_structure(pos, &tree, &perm, leaf_size.max(1), tol);
                        assert_eq!(shape.overfull_leaves, 0, "{kind:?}, N = {n}");
                    }
                }
            }
        }
    }

    #[test]
    fn every_kind_meets_the_contract_1d() {
        all_kinds::<1>(1);
    }

    #[test]
    fn every_kind_meets_the_contract_2d() {
        all_kinds::<2>(2);
    }

    #[test]
    fn every_kind_meets_the_contract_3d() {
        all_kinds::<3>(3);
    }

    #[test]
    fn kinds_have_their_parameter_names() {
        for (kind, name) in [
            (TreeKind::Kd, "kd"),
            (TreeKind::Octree, "octree"),
            (TreeKind::NearestNeighbour, "nearest_neighbour"),
        ] {
            let p: Params = toml::from_str(&format!("kind = \"{name}\"")).unwrap();
            assert_eq!(p.kind, kind);
        }
        let p: Params = toml::from_str("").unwrap();
        assert_eq!(p.kind, TreeKind::Kd);
    }
}
