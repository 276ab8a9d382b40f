//! Back-to-front traversal: the tutorial's DrawTree, iteratively.
//!
//! ```text
//! DrawTree(T): if eye is in front of T.root: DrawTree(T.behind); DrawPoly(T.root); DrawTree(T.front)
//!              else:                          DrawTree(T.front);  DrawPoly(T.root); DrawTree(T.behind)
//! ```
//!
//! "In front" is strictly in front of the thick plane; an eye behind or *on* the plane takes the
//! second branch (docs/conventions.md#bsp-trees). DrawPoly of a node draws its fragments in order:
//! the splitter, then the coplanar fragments that joined it.
//!
//! The trace ([`Tree::trace`]) writes the recursion out the way the tutorial works it on the
//! board: the first line is the expansion of DrawTree at the root (`behind(0) 0 front(0)`), and
//! each further line replaces the leftmost pending call (`behind(X)` / `front(X)`: the subtree
//! behind / in front of node X) by its expansion, until the last line is the drawing order.
//! Empty subtrees draw nothing and are not written.

use super::plane::{self, Point, Side};
use super::{FragmentId, NodeId, Tree};
use crate::tolerance::BSP_PLANE_THICKNESS_REL;

/// Largest tree (in nodes) [`Tree::trace`] writes out: the trace has one line per node, each up to
/// the whole order long, so it is for exercises, not meshes.
pub const TRACE_MAX_NODES: usize = 500;

impl<P: Point> Tree<P> {
    /// The plane thickness used to classify `eye` (at least): the tree's thickness, widened in
    /// proportion for an eye farther from the origin than the scene (its distances round in
    /// proportion to |eye|). A node uses the larger of this and its own
    /// [`Node::thickness`](super::Node::thickness).
    pub fn eye_thickness(&self, eye: P) -> f64 {
        BSP_PLANE_THICKNESS_REL * self.size.max(eye.abs().length())
    }

    /// The side of node `id`'s plane the eye is on. [`Side::Front`] takes DrawTree's first
    /// branch (behind, node, front); [`Side::Back`] and [`Side::On`] the second.
    pub fn eye_side(&self, id: NodeId, eye: P) -> Side {
        let n = &self.nodes[id];
        n.plane.side(eye, n.thickness.max(self.eye_thickness(eye)))
    }

    /// [`Tree::eye_side`] for every node, indexed by node id.
    pub fn eye_sides(&self, eye: P) -> Vec<Side> {
        let eps = self.eye_thickness(eye);
        self.nodes
            .iter()
            .map(|n| n.plane.side(eye, n.thickness.max(eps)))
            .collect()
    }

    /// The children of node `id` in the order DrawTree visits them for this eye side: (first,
    /// second) = (back, front) when the eye is in front, else (front, back).
    fn visit_order(&self, id: NodeId, side: Side) -> (Option<NodeId>, Option<NodeId>) {
        let n = &self.nodes[id];
        if side == Side::Front {
            (n.back, n.front)
        } else {
            (n.front, n.back)
        }
    }

    /// The back-to-front drawing order of every fragment for `eye`.
    pub fn order(&self, eye: P) -> Vec<FragmentId> {
        self.order_for_sides(&self.eye_sides(eye))
    }

    /// The eye side of every node for an eye at infinity looking along `view_dir` (an
    /// orthographic camera: every view ray runs along `view_dir`): in front of a plane when
    /// `normal . view_dir < 0`, on it when `|normal . view_dir| <= 4 u |view_dir|` (the
    /// rounding of the dot product: the planes seen exactly edge-on).
    pub fn sides_from_direction(&self, view_dir: P) -> Vec<Side> {
        let eps = 4.0 * crate::tolerance::U64 * view_dir.length();
        self.nodes
            .iter()
            .map(|n| plane::side_of(-n.plane.normal.dot(view_dir), eps))
            .collect()
    }

    /// The back-to-front order for an eye at infinity looking along `view_dir` (orthographic).
    pub fn order_from_direction(&self, view_dir: P) -> Vec<FragmentId> {
        self.order_for_sides(&self.sides_from_direction(view_dir))
    }

    /// DrawTree with the given eye side per node.
    pub fn order_for_sides(&self, sides: &[Side]) -> Vec<FragmentId> {
        enum Step {
            Visit(NodeId),
            Draw(NodeId),
        }
        let mut out = Vec::with_capacity(self.fragments.len());
        let mut stack: Vec<Step> = self.root.map(Step::Visit).into_iter().collect();
        while let Some(step) = stack.pop() {
            match step {
                Step::Draw(id) => out.extend_from_slice(&self.nodes[id].fragments),
                Step::Visit(id) => {
                    let (first, second) = self.visit_order(id, sides[id]);
                    // Pushed in reverse: first subtree, then the node, then the second subtree.
                    stack.extend(second.map(Step::Visit));
                    stack.push(Step::Draw(id));
                    stack.extend(first.map(Step::Visit));
                }
            }
        }
        out
    }

    /// [`Tree::order`] as fragment names.
    pub fn order_names(&self, eye: P) -> Vec<&str> {
        self.order(eye)
            .into_iter()
            .map(|f| self.fragments[f].name.as_str())
            .collect()
    }

    /// The fragments to paint for `eye`, back to front: (vertices, source polygon index).
    pub fn painter_sequence(&self, eye: P) -> impl Iterator<Item = (&[P], usize)> + '_ {
        self.order(eye)
            .into_iter()
            .map(move |f| (self.vertices(f), self.fragments[f].source))
    }

    /// The tutorial-style expansion of DrawTree for `eye`, one line per expanded call (see the
    /// module docs). `None` when the tree has more than [`TRACE_MAX_NODES`] nodes.
    pub fn trace(&self, eye: P) -> Option<Vec<String>> {
        #[derive(Clone, Copy)]
        enum Tok {
            /// The subtree rooted at `node`, which is the `front` (or behind) child of `parent`.
            Call {
                node: NodeId,
                parent: NodeId,
                front: bool,
            },
            Frag(FragmentId),
        }
        if self.nodes.len() > TRACE_MAX_NODES {
            return None;
        }
        let sides = self.eye_sides(eye);
        let expand = |id: NodeId| -> Vec<Tok> {
            let n = &self.nodes[id];
            let call = |c: Option<NodeId>, front: bool| {
                c.map(|node| Tok::Call {
                    node,
                    parent: id,
                    front,
                })
            };
            let (first, second) = if sides[id] == Side::Front {
                (call(n.back, false), call(n.front, true))
            } else {
                (call(n.front, true), call(n.back, false))
            };
            let mut v: Vec<Tok> = first.into_iter().collect();
            v.extend(n.fragments.iter().map(|&f| Tok::Frag(f)));
            v.extend(second);
            v
        };
        let render = |toks: &[Tok]| -> String {
            let words: Vec<String> = toks
                .iter()
                .map(|t| match *t {
                    Tok::Frag(f) => self.fragments[f].name.clone(),
                    Tok::Call { parent, front, .. } => format!(
                        "{}({})",
                        if front { "front" } else { "behind" },
                        self.node_name(parent)
                    ),
                })
                .collect();
            words.join(" ")
        };
        let mut lines = Vec::new();
        let Some(root) = self.root else {
            return Some(lines);
        };
        let mut toks = expand(root);
        lines.push(render(&toks));
        while let Some(i) = toks.iter().position(|t| matches!(t, Tok::Call { .. })) {
            let Tok::Call { node, .. } = toks[i] else {
                unreachable!()
            };
            toks.splice(i..=i, expand(node));
            lines.push(render(&toks));
        }
        Some(lines)
    }
}

/// Where a proposed order first differs from the expected one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mismatch {
    /// 0-based position of the first difference.
    pub position: usize,
    /// The expected name there (`None`: the proposal is longer than the order).
    pub expected: Option<String>,
    /// The proposed name there (`None`: the proposal stops early).
    pub found: Option<String>,
}

/// The first position where `proposed` differs from `expected`, or `None` if they are equal.
pub fn first_mismatch<A: AsRef<str>, B: AsRef<str>>(
    expected: &[A],
    proposed: &[B],
) -> Option<Mismatch> {
    let n = expected.len().max(proposed.len());
    (0..n).find_map(|i| {
        let e = expected.get(i).map(|s| s.as_ref());
        let f = proposed.get(i).map(|s| s.as_ref());
        (e != f).then(|| Mismatch {
            position: i,
            expected: e.map(str::to_owned),
            found: f.map(str::to_owned),
        })
    })
}
