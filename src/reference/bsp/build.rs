//! Building the tree, iteratively, in the textbook order or with a splitter heuristic.
//!
//! The textbook build (SPEC section 6): take the first polygon of the list as the node; every
//! other polygon, in list order, goes to the front list, the back list, joins the node (coplanar)
//! or is split into a front part and a back part that take its place in the two lists; recurse
//! on the front and back lists. Here the recursion is a loop over an explicit stack of jobs, so a
//! 100,000-deep tree (a convex mesh) needs no call stack.
//!
//! Speed: a convex mesh in textbook order is a chain (every polygon lies behind every other's
//! plane), so the naive build classifies n^2/2 polygons. Lists are therefore kept as runs
//! ("chunks") of up to [`CHUNK`] consecutive fragments with their bounding box: a chunk whose box
//! clears the thick plane by the rounding margin [`BSP_BOX_MARGIN_REL`] goes to one side whole.
//! This changes only the speed, never the tree: a box that clears the plane by that margin holds
//! no vertex that per-vertex classification would put on the plane or on the other side (and
//! `tests/bsp_build.rs` checks the chunked build against a naive one).
//!
//! The heuristic ([`BuildOrder::Heuristic`]) takes as the node the best of [`CANDIDATES`]
//! fragments spread evenly over the list (the first among them), scored on a sample of up to
//! [`SAMPLE`] fragments of the list as `SPLIT_WEIGHT * splits + |front - back|` (fewer splits,
//! better balance; ties go to the earliest candidate, so a list where all candidates score alike,
//! such as a convex mesh, is built exactly as the textbook does). Deterministic: no randomness.

use super::plane::{Plane, Point, scene_size, thickness};
use super::polygon::{Class, child_name, classify, split};
use super::{Fragment, FragmentId, InputPolygon, Node, NodeId, Tree};
use crate::tolerance::BSP_BOX_MARGIN_REL;

/// How the node of each list is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BuildOrder {
    /// The first polygon of the remaining list (SPEC section 6, the tutorial's).
    #[default]
    Textbook,
    /// The best of a few candidates: fewer splits and better balance (smaller depth).
    Heuristic,
}

/// Largest number of fragments in one chunk of a list.
pub const CHUNK: usize = 64;
/// Number of splitter candidates the heuristic scores per node.
pub const CANDIDATES: usize = 5;
/// Number of fragments the heuristic classifies against each candidate.
pub const SAMPLE: usize = 64;
/// How many fragments of imbalance one split is worth to the heuristic.
pub const SPLIT_WEIGHT: i64 = 8;

struct Chunk<P> {
    lo: P,
    hi: P,
    items: Vec<FragmentId>,
}

/// A list under construction: full chunks plus the chunk being filled, in list order.
struct ListBuilder<P> {
    chunks: Vec<Chunk<P>>,
    cur: Option<Chunk<P>>,
}

impl<P: Point> ListBuilder<P> {
    fn new() -> Self {
        ListBuilder {
            chunks: Vec::new(),
            cur: None,
        }
    }

    fn push(&mut self, id: FragmentId, vertices: &[P]) {
        let (mut lo, mut hi) = (vertices[0], vertices[0]);
        for &v in &vertices[1..] {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        match &mut self.cur {
            Some(c) => {
                c.lo = c.lo.min(lo);
                c.hi = c.hi.max(hi);
                c.items.push(id);
            }
            None => {
                let mut items = Vec::with_capacity(CHUNK);
                items.push(id);
                self.cur = Some(Chunk { lo, hi, items });
            }
        }
        if self.cur.as_ref().is_some_and(|c| c.items.len() >= CHUNK) {
            self.chunks.extend(self.cur.take());
        }
    }

    /// Appends a whole chunk (merging it into the chunk being filled when both fit in one).
    fn push_chunk(&mut self, c: Chunk<P>) {
        match &mut self.cur {
            Some(cur) if cur.items.len() + c.items.len() <= CHUNK => {
                cur.lo = cur.lo.min(c.lo);
                cur.hi = cur.hi.max(c.hi);
                cur.items.extend_from_slice(&c.items);
            }
            _ => {
                self.chunks.extend(self.cur.take());
                self.cur = Some(c);
            }
        }
        if self.cur.as_ref().is_some_and(|c| c.items.len() >= CHUNK) {
            self.chunks.extend(self.cur.take());
        }
    }

    fn finish(mut self) -> Vec<Chunk<P>> {
        self.chunks.extend(self.cur.take());
        self.chunks
    }
}

#[derive(Clone, Copy)]
enum Slot {
    Root,
    Front(NodeId),
    Back(NodeId),
}

struct Job<P> {
    list: Vec<Chunk<P>>,
    slot: Slot,
    depth: usize,
}

impl<P: Point> Tree<P> {
    /// Builds the tree over `input` (in list order). Degenerate polygons are skipped and listed
    /// in [`Tree::skipped`].
    pub fn build(input: &[InputPolygon<P>], order: BuildOrder) -> Tree<P> {
        Self::build_with_progress(input, order, &mut |_| {})
    }

    /// As [`Tree::build`], calling `progress(nodes_built)` every 4096 nodes (for progress bars).
    pub fn build_with_progress(
        input: &[InputPolygon<P>],
        order: BuildOrder,
        progress: &mut dyn FnMut(usize),
    ) -> Tree<P> {
        Self::build_impl(input, order, progress, true)
    }

    /// The same build without the chunk-box shortcut: every fragment is classified vertex by
    /// vertex. Slow (n^2 / 2 classifications for a convex mesh); for tests that check the
    /// shortcut changes nothing.
    #[doc(hidden)]
    pub fn build_naive(input: &[InputPolygon<P>], order: BuildOrder) -> Tree<P> {
        Self::build_impl(input, order, &mut |_| {}, false)
    }

    fn build_impl(
        input: &[InputPolygon<P>],
        order: BuildOrder,
        progress: &mut dyn FnMut(usize),
        boxes: bool,
    ) -> Tree<P> {
        let size = scene_size(input.iter().flat_map(|p| p.vertices.iter().copied()));
        let eps = thickness(size);
        let mut t = Tree {
            nodes: Vec::new(),
            root: None,
            fragments: Vec::new(),
            store: Vec::new(),
            planes: Vec::with_capacity(input.len()),
            skipped: Vec::new(),
            splits: 0,
            depth: 0,
            size,
            thickness: eps,
            order,
        };
        let mut first = ListBuilder::new();
        for (i, p) in input.iter().enumerate() {
            let plane = P::plane_through(&p.vertices);
            t.planes.push(plane);
            if plane.is_none() {
                t.skipped.push(i);
                continue;
            }
            let id = t.push_fragment(p.name.clone(), i, &p.vertices);
            first.push(id, &p.vertices);
        }
        let mut b = Builder {
            eps,
            clear: if boxes {
                eps + BSP_BOX_MARGIN_REL * size
            } else {
                f64::INFINITY
            },
            dist: Vec::new(),
            fbuf: Vec::new(),
            bbuf: Vec::new(),
        };
        let mut stack = vec![Job {
            list: first.finish(),
            slot: Slot::Root,
            depth: 1,
        }];
        while let Some(job) = stack.pop() {
            let Job { list, slot, depth } = job;
            let Some((id, front, back)) = b.node(&mut t, list, order, depth) else {
                continue;
            };
            match slot {
                Slot::Root => t.root = Some(id),
                Slot::Front(p) => t.nodes[p].front = Some(id),
                Slot::Back(p) => t.nodes[p].back = Some(id),
            }
            t.depth = t.depth.max(depth);
            if t.nodes.len() % 4096 == 0 {
                progress(t.nodes.len());
            }
            // Back first so that the front subtree is popped (and numbered) first: preorder ids.
            if !back.is_empty() {
                stack.push(Job {
                    list: back,
                    slot: Slot::Back(id),
                    depth: depth + 1,
                });
            }
            if !front.is_empty() {
                stack.push(Job {
                    list: front,
                    slot: Slot::Front(id),
                    depth: depth + 1,
                });
            }
        }
        t.compact();
        t
    }

    fn push_fragment(&mut self, name: String, source: usize, vertices: &[P]) -> FragmentId {
        let start = self.store.len();
        self.store.extend_from_slice(vertices);
        self.fragments.push(Fragment {
            name,
            source,
            start,
            len: vertices.len(),
        });
        self.fragments.len() - 1
    }

    /// Drops the fragments that were split (they are at no node) and renumbers the rest in
    /// drawing order of the preorder walk: node by node, each node's list in order.
    fn compact(&mut self) {
        let mut fragments = Vec::new();
        let mut store = Vec::new();
        for n in &mut self.nodes {
            for id in &mut n.fragments {
                let f = &mut self.fragments[*id];
                let start = store.len();
                store.extend_from_slice(&self.store[f.start..f.start + f.len]);
                fragments.push(Fragment {
                    name: std::mem::take(&mut f.name),
                    source: f.source,
                    start,
                    len: f.len,
                });
                *id = fragments.len() - 1;
            }
        }
        self.fragments = fragments;
        self.store = store;
    }
}

struct Builder<P> {
    eps: f64,
    /// eps plus the rounding margin a chunk's box must clear to be classified whole.
    clear: f64,
    dist: Vec<f64>,
    fbuf: Vec<P>,
    bbuf: Vec<P>,
}

type Lists<P> = (NodeId, Vec<Chunk<P>>, Vec<Chunk<P>>);

impl<P: Point> Builder<P> {
    /// Makes the node of one list; returns its id and its front and back lists.
    fn node(
        &mut self,
        t: &mut Tree<P>,
        mut list: Vec<Chunk<P>>,
        order: BuildOrder,
        depth: usize,
    ) -> Option<Lists<P>> {
        let splitter = match order {
            BuildOrder::Textbook => take_at(&mut list, 0)?,
            BuildOrder::Heuristic => {
                let pos = self.best_candidate(t, &list)?;
                take_at(&mut list, pos)?
            }
        };
        let plane = t.planes[t.fragments[splitter].source].expect("fragments have planes");
        let id = t.nodes.len();
        t.nodes.push(Node {
            plane,
            fragments: vec![splitter],
            front: None,
            back: None,
            depth,
        });
        let mut front = ListBuilder::new();
        let mut back = ListBuilder::new();
        for chunk in list {
            if chunk.items.is_empty() {
                continue;
            }
            let (lo, hi) = plane.box_range(chunk.lo, chunk.hi);
            if lo > self.clear {
                front.push_chunk(chunk);
                continue;
            }
            if hi < -self.clear {
                back.push_chunk(chunk);
                continue;
            }
            for f in chunk.items {
                self.place(t, id, &plane, f, &mut front, &mut back);
            }
        }
        Some((id, front.finish(), back.finish()))
    }

    /// Classifies fragment `f` against the plane of node `id` and puts it (or its two parts)
    /// where it belongs.
    fn place(
        &mut self,
        t: &mut Tree<P>,
        id: NodeId,
        plane: &Plane<P>,
        f: FragmentId,
        front: &mut ListBuilder<P>,
        back: &mut ListBuilder<P>,
    ) {
        let (start, len) = (t.fragments[f].start, t.fragments[f].len);
        let v = &t.store[start..start + len];
        match classify(v, plane, self.eps, &mut self.dist) {
            Class::Coplanar => t.nodes[id].fragments.push(f),
            Class::Front => front.push(f, v),
            Class::Back => back.push(f, v),
            Class::Straddling => {
                self.fbuf.clear();
                self.bbuf.clear();
                split(v, &self.dist, self.eps, &mut self.fbuf, &mut self.bbuf);
                let source = t.fragments[f].source;
                let name = &t.fragments[f].name;
                let (nf, nb) = (child_name(name, true), child_name(name, false));
                let idf = t.push_fragment(nf, source, &self.fbuf);
                let idb = t.push_fragment(nb, source, &self.bbuf);
                t.splits += 1;
                front.push(idf, &self.fbuf);
                back.push(idb, &self.bbuf);
            }
        }
    }

    /// The list position of the heuristic's splitter.
    fn best_candidate(&mut self, t: &Tree<P>, list: &[Chunk<P>]) -> Option<usize> {
        let n: usize = list.iter().map(|c| c.items.len()).sum();
        if n == 0 {
            return None;
        }
        let k = CANDIDATES.min(n);
        let s = SAMPLE.min(n);
        let sample: Vec<FragmentId> = (0..s).filter_map(|j| item_at(list, j * n / s)).collect();
        let mut best: Option<(i64, usize)> = None;
        for i in 0..k {
            let pos = i * n / k;
            let Some(cand) = item_at(list, pos) else {
                continue;
            };
            let plane = t.planes[t.fragments[cand].source].expect("fragments have planes");
            let (mut fc, mut bc, mut sc) = (0i64, 0i64, 0i64);
            for &f in &sample {
                if f == cand {
                    continue;
                }
                match classify(t.vertices_raw(f), &plane, self.eps, &mut self.dist) {
                    Class::Front => fc += 1,
                    Class::Back => bc += 1,
                    Class::Straddling => {
                        sc += 1;
                        fc += 1;
                        bc += 1;
                    }
                    Class::Coplanar => {}
                }
            }
            let score = SPLIT_WEIGHT * sc + (fc - bc).abs();
            if best.is_none_or(|(b, _)| score < b) {
                best = Some((score, pos));
            }
        }
        best.map(|(_, pos)| pos)
    }
}

impl<P: Point> Tree<P> {
    /// Vertices of a fragment during the build (before compaction).
    fn vertices_raw(&self, f: FragmentId) -> &[P] {
        let fr = &self.fragments[f];
        &self.store[fr.start..fr.start + fr.len]
    }
}

/// The fragment at list position `pos`.
fn item_at<P>(list: &[Chunk<P>], mut pos: usize) -> Option<FragmentId> {
    for c in list {
        if pos < c.items.len() {
            return Some(c.items[pos]);
        }
        pos -= c.items.len();
    }
    None
}

/// Removes and returns the fragment at list position `pos` (the chunk's box stays a superset).
fn take_at<P>(list: &mut [Chunk<P>], mut pos: usize) -> Option<FragmentId> {
    for c in list.iter_mut() {
        if pos < c.items.len() {
            return Some(c.items.remove(pos));
        }
        pos -= c.items.len();
    }
    None
}
