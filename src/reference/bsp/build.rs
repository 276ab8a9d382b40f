//! Building the tree, iteratively, in the textbook order or with a splitter heuristic.
//!
//! The textbook build (docs/conventions.md#bsp-trees): take the first polygon of the list as the
//! node; every other polygon, in list order, goes to the front list, the back list, joins the node
//! (coplanar) or is split into a front part and a back part that take its place in the two lists;
//! recurse on the front and back lists. Here the recursion is a loop over an explicit stack of
//! jobs, so a 100,000-deep tree (a convex mesh) needs no call stack.
//!
//! Speed: a convex mesh in textbook order is a chain (every polygon lies behind every other's
//! plane), so the naive build classifies n^2/2 polygons. Lists are therefore kept as a hierarchy
//! of bounding boxes over list order ([`CHUNK`] fragments per leaf, [`FANOUT`] children per
//! node): a box that clears the thick plane by the rounding margin [`BSP_BOX_MARGIN_REL`] goes to
//! one side whole, and only boxes near the plane are opened. Partitioning keeps the hierarchy's
//! shape (each side is the same hierarchy filtered), so it never grows taller. This changes only
//! the speed, never the tree: a box that clears the plane by that margin holds no vertex that
//! per-vertex classification would put on the plane or on the other side (`tests/bsp_build.rs`
//! checks the boxed build against [`Tree::build_naive`]).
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
    /// The first polygon of the remaining list (docs/conventions.md#bsp-trees, the tutorial's).
    #[default]
    Textbook,
    /// The best of a few candidates: fewer splits and better balance (smaller depth).
    Heuristic,
}

/// Largest number of fragments in one leaf of a list's box hierarchy.
pub const CHUNK: usize = 8;
/// Largest number of children of an inner node of a list's box hierarchy.
pub const FANOUT: usize = 8;
/// Number of splitter candidates the heuristic scores per node.
pub const CANDIDATES: usize = 5;
/// Number of fragments the heuristic classifies against each candidate.
pub const SAMPLE: usize = 64;
/// How many fragments of imbalance one split is worth to the heuristic.
pub const SPLIT_WEIGHT: i64 = 8;

/// A list of fragments in list order, as a hierarchy of bounding boxes: leaves hold up to
/// [`CHUNK`] consecutive fragments, inner nodes up to [`FANOUT`] consecutive children. Boxes may
/// be larger than their contents (after a fragment is taken out) but never smaller.
enum Rope<P> {
    Leaf {
        lo: P,
        hi: P,
        items: Vec<FragmentId>,
    },
    Node {
        lo: P,
        hi: P,
        len: usize,
        kids: Vec<Rope<P>>,
    },
}

impl<P: Point> Rope<P> {
    /// A placeholder that owns no allocation.
    fn empty() -> Rope<P> {
        Rope::Leaf {
            lo: P::splat_max(),
            hi: P::splat_min(),
            items: Vec::new(),
        }
    }

    fn len(&self) -> usize {
        match self {
            Rope::Leaf { items, .. } => items.len(),
            Rope::Node { len, .. } => *len,
        }
    }

    fn bounds(&self) -> (P, P) {
        match self {
            Rope::Leaf { lo, hi, .. } | Rope::Node { lo, hi, .. } => (*lo, *hi),
        }
    }

    /// An inner node over `kids` (in order), or the only kid, or nothing.
    fn node(mut kids: Vec<Rope<P>>) -> Option<Rope<P>> {
        match kids.len() {
            0 => None,
            1 => kids.pop(),
            _ => {
                let (mut lo, mut hi) = kids[0].bounds();
                let mut len = 0;
                for k in &kids {
                    let (l, h) = k.bounds();
                    lo = lo.min(l);
                    hi = hi.max(h);
                    len += k.len();
                }
                Some(Rope::Node { lo, hi, len, kids })
            }
        }
    }

    /// The balanced hierarchy over leaves given in order.
    fn from_leaves(mut level: Vec<Rope<P>>) -> Option<Rope<P>> {
        while level.len() > 1 {
            let mut up = Vec::with_capacity(level.len().div_ceil(FANOUT));
            let mut it = level.into_iter().peekable();
            while it.peek().is_some() {
                let group: Vec<Rope<P>> = it.by_ref().take(FANOUT).collect();
                up.extend(Rope::node(group));
            }
            level = up;
        }
        level.pop()
    }

    /// The fragment at list position `pos`.
    fn item_at(&self, mut pos: usize) -> Option<FragmentId> {
        let mut cur = self;
        loop {
            match cur {
                Rope::Leaf { items, .. } => return items.get(pos).copied(),
                Rope::Node { kids, .. } => {
                    let mut next = None;
                    for k in kids {
                        if pos < k.len() {
                            next = Some(k);
                            break;
                        }
                        pos -= k.len();
                    }
                    cur = next?;
                }
            }
        }
    }

    /// Removes and returns the fragment at list position `pos`.
    fn take_at(&mut self, mut pos: usize) -> Option<FragmentId> {
        if pos >= self.len() {
            return None;
        }
        let mut cur = self;
        loop {
            match cur {
                Rope::Leaf { items, .. } => return Some(items.remove(pos)),
                Rope::Node { len, kids, .. } => {
                    *len -= 1;
                    let mut i = 0;
                    while pos >= kids[i].len() {
                        pos -= kids[i].len();
                        i += 1;
                    }
                    cur = &mut kids[i];
                }
            }
        }
    }
}

/// A leaf under construction.
struct LeafBuilder<P> {
    lo: P,
    hi: P,
    items: Vec<FragmentId>,
}

impl<P: Point> LeafBuilder<P> {
    fn new() -> Self {
        LeafBuilder {
            lo: P::splat_max(),
            hi: P::splat_min(),
            items: Vec::new(),
        }
    }

    fn push(&mut self, id: FragmentId, vertices: &[P]) {
        for &v in vertices {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
        self.items.push(id);
    }

    fn with_items(items: Vec<FragmentId>) -> Self {
        LeafBuilder {
            items,
            ..LeafBuilder::new()
        }
    }

    fn finish(self) -> Option<Rope<P>> {
        (!self.items.is_empty()).then_some(Rope::Leaf {
            lo: self.lo,
            hi: self.hi,
            items: self.items,
        })
    }
}

#[derive(Clone, Copy)]
enum Slot {
    Root,
    Front(NodeId),
    Back(NodeId),
}

struct Job<P> {
    list: Rope<P>,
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

    /// The same build without the box shortcut: every fragment is classified vertex by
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
            flatness: Vec::with_capacity(input.len()),
            skipped: Vec::new(),
            splits: 0,
            depth: 0,
            size,
            thickness: eps,
            order,
        };
        let mut leaves = Vec::new();
        let mut leaf = LeafBuilder::new();
        for (i, p) in input.iter().enumerate() {
            let plane = P::plane_through(&p.vertices);
            t.planes.push(plane);
            let Some(pl) = plane else {
                t.flatness.push(0.0);
                t.skipped.push(i);
                continue;
            };
            let flat = p
                .vertices
                .iter()
                .map(|&v| pl.distance(v).abs())
                .fold(0.0, f64::max);
            t.flatness.push(flat);
            let id = t.push_fragment(p.name.clone(), i, &p.vertices);
            leaf.push(id, &p.vertices);
            if leaf.items.len() == CHUNK {
                leaves.extend(std::mem::replace(&mut leaf, LeafBuilder::new()).finish());
            }
        }
        leaves.extend(leaf.finish());
        let mut b = Builder {
            eps,
            margin: if boxes {
                BSP_BOX_MARGIN_REL * size
            } else {
                f64::INFINITY
            },
            dist: Vec::new(),
            classes: Vec::new(),
            fbuf: Vec::new(),
            bbuf: Vec::new(),
        };
        let mut stack: Vec<Job<P>> = Rope::from_leaves(leaves)
            .map(|list| Job {
                list,
                slot: Slot::Root,
                depth: 1,
            })
            .into_iter()
            .collect();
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
            if let Some(list) = back {
                stack.push(Job {
                    list,
                    slot: Slot::Back(id),
                    depth: depth + 1,
                });
            }
            if let Some(list) = front {
                stack.push(Job {
                    list,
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
    /// The rounding margin a box must clear beyond the node's thickness to go to one side whole
    /// (infinite: never, for the naive build).
    margin: f64,
    dist: Vec<f64>,
    classes: Vec<(FragmentId, Class)>,
    fbuf: Vec<P>,
    bbuf: Vec<P>,
}

/// The plane a list is being partitioned by: node `id`'s, with its thickness.
struct Cut<P> {
    id: NodeId,
    plane: Plane<P>,
    eps: f64,
    /// eps plus the box margin.
    clear: f64,
}

type Lists<P> = (NodeId, Option<Rope<P>>, Option<Rope<P>>);

impl<P: Point> Builder<P> {
    /// Makes the node of one list; returns its id and its front and back lists.
    fn node(
        &mut self,
        t: &mut Tree<P>,
        mut list: Rope<P>,
        order: BuildOrder,
        depth: usize,
    ) -> Option<Lists<P>> {
        let pos = match order {
            BuildOrder::Textbook => 0,
            BuildOrder::Heuristic => self.best_candidate(t, &list)?,
        };
        let splitter = list.take_at(pos)?;
        let source = t.fragments[splitter].source;
        let plane = t.planes[source].expect("fragments have planes");
        let thickness = self.eps + t.flatness[source];
        let id = t.nodes.len();
        t.nodes.push(Node {
            plane,
            thickness,
            fragments: vec![splitter],
            front: None,
            back: None,
            depth,
        });
        let cut = Cut {
            id,
            plane,
            eps: thickness,
            clear: thickness + self.margin,
        };
        let (front, back) = self.partition(t, &cut, list);
        Some((id, front, back))
    }

    /// Splits a list into its front and back parts against node `id`'s plane (coplanar
    /// fragments join the node), keeping list order and the hierarchy's shape: a box that
    /// clears the thick plane moves whole. Recursion depth is the hierarchy's height (a
    /// partition never adds levels): log_FANOUT(n / CHUNK) + 1, 6 for 100,000 fragments.
    fn partition(
        &mut self,
        t: &mut Tree<P>,
        cut: &Cut<P>,
        list: Rope<P>,
    ) -> (Option<Rope<P>>, Option<Rope<P>>) {
        let plane = &cut.plane;
        if list.len() == 0 {
            return (None, None);
        }
        let (lo, hi) = list.bounds();
        let (dmin, dmax) = plane.box_range(lo, hi);
        if dmin > cut.clear {
            return (Some(list), None);
        }
        if dmax < -cut.clear {
            return (None, Some(list));
        }
        // Opening a box: each side is the same hierarchy filtered. The larger side of a leaf
        // (the back side of a node, unless its first non-empty result is front only) keeps the
        // existing vector, so a chain's long list moves down the tree without reallocation.
        match list {
            Rope::Leaf { mut items, .. } => {
                let keep_front = self.classify_leaf(t, cut, &items);
                let classes = std::mem::take(&mut self.classes);
                items.clear();
                let mut kept = LeafBuilder::with_items(items);
                let mut other = LeafBuilder::new();
                for &(f, class) in &classes {
                    for (front, g) in self.place(t, cut, f, class).into_iter().flatten() {
                        let v = t.vertices_raw(g);
                        if front == keep_front {
                            kept.push(g, v);
                        } else {
                            other.push(g, v);
                        }
                    }
                }
                self.classes = classes;
                let (kept, other) = (kept.finish(), other.finish());
                if keep_front {
                    (kept, other)
                } else {
                    (other, kept)
                }
            }
            Rope::Node { mut kids, .. } => {
                let mut keep_front: Option<bool> = None;
                let mut other = Vec::new();
                let mut w = 0;
                for r in 0..kids.len() {
                    let k = std::mem::replace(&mut kids[r], Rope::empty());
                    let (f, b) = self.partition(t, cut, k);
                    let keep = *keep_front.get_or_insert(f.is_some() && b.is_none());
                    let (kept, oth) = if keep { (f, b) } else { (b, f) };
                    if let Some(k) = kept {
                        kids[w] = k;
                        w += 1;
                    }
                    other.extend(oth);
                }
                kids.truncate(w);
                let (kept, other) = (Rope::node(kids), Rope::node(other));
                if keep_front == Some(true) {
                    (kept, other)
                } else {
                    (other, kept)
                }
            }
        }
    }

    /// Classifies every fragment of a leaf into `self.classes` (fragment, class), in order;
    /// returns whether the front side is the larger (the one to keep the leaf's vector).
    /// Coplanar fragments join node `id` here.
    fn classify_leaf(&mut self, t: &mut Tree<P>, cut: &Cut<P>, items: &[FragmentId]) -> bool {
        let out = &mut self.classes;
        out.clear();
        let (mut nf, mut nb) = (0, 0);
        for &f in items {
            let c = classify(t.vertices_raw(f), &cut.plane, cut.eps, &mut self.dist);
            match c {
                Class::Coplanar => {
                    t.nodes[cut.id].fragments.push(f);
                    continue;
                }
                Class::Front => nf += 1,
                Class::Back => nb += 1,
                Class::Straddling => {
                    nf += 1;
                    nb += 1;
                }
            }
            out.push((f, c));
        }
        nf > nb
    }

    /// Where fragment `f` of class `class` goes: up to two (is_front, fragment) entries, its
    /// two parts when it straddles the plane (then split here and named `f`/`b`).
    fn place(
        &mut self,
        t: &mut Tree<P>,
        cut: &Cut<P>,
        f: FragmentId,
        class: Class,
    ) -> [Option<(bool, FragmentId)>; 2] {
        match class {
            Class::Front => [Some((true, f)), None],
            Class::Back => [Some((false, f)), None],
            Class::Coplanar => [None, None],
            Class::Straddling => {
                let (start, len) = (t.fragments[f].start, t.fragments[f].len);
                let v = &t.store[start..start + len];
                classify(v, &cut.plane, cut.eps, &mut self.dist);
                self.fbuf.clear();
                self.bbuf.clear();
                split(v, &self.dist, cut.eps, &mut self.fbuf, &mut self.bbuf);
                let source = t.fragments[f].source;
                let name = &t.fragments[f].name;
                let (nf, nb) = (child_name(name, true), child_name(name, false));
                let idf = t.push_fragment(nf, source, &self.fbuf);
                let idb = t.push_fragment(nb, source, &self.bbuf);
                t.splits += 1;
                [Some((true, idf)), Some((false, idb))]
            }
        }
    }

    /// The list position of the heuristic's splitter.
    fn best_candidate(&mut self, t: &Tree<P>, list: &Rope<P>) -> Option<usize> {
        let n = list.len();
        if n == 0 {
            return None;
        }
        let k = CANDIDATES.min(n);
        let s = SAMPLE.min(n);
        let sample: Vec<FragmentId> = (0..s).filter_map(|j| list.item_at(j * n / s)).collect();
        let mut best: Option<(i64, usize)> = None;
        for i in 0..k {
            let pos = i * n / k;
            let Some(cand) = list.item_at(pos) else {
                continue;
            };
            let source = t.fragments[cand].source;
            let plane = t.planes[source].expect("fragments have planes");
            let eps = self.eps + t.flatness[source];
            let (mut fc, mut bc, mut sc) = (0i64, 0i64, 0i64);
            for &f in &sample {
                if f == cand {
                    continue;
                }
                match classify(t.vertices_raw(f), &plane, eps, &mut self.dist) {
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
