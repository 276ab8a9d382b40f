//! BSP trees (docs/conventions.md#bsp-trees): built once in object space, traversed back to front
//! for any eye.
//!
//! What this module promises:
//! - **Build** ([`Tree::build`]): the textbook order by default (the first polygon of the
//!   remaining list becomes the node, the rest is partitioned in list order into its front and
//!   back lists), or [`BuildOrder::Heuristic`] (the node is the best of a few candidates, scored on
//!   a sample by splits and balance). Classification uses a thick plane ([`plane`]); polygons
//!   coplanar with a node join it (drawn right after it, in list order); straddling polygons are
//!   split into a front and a back convex part ([`polygon`]), named `5f`/`5b`, `5ff`/`5fb`, ...
//! - **Traversal** ([`Tree::order`], [`traverse`]): the tutorial's DrawTree. Eye in front of the
//!   node's plane: back subtree, node, front subtree; otherwise (behind *or on* the plane): front,
//!   node, back.
//! - Both are iterative (explicit stacks): a convex mesh of 100,000 triangles gives a tree
//!   100,000 deep in textbook order, which must not and does not overflow the call stack.
//! - Degenerate input polygons (no plane: zero area, zero length) are skipped and listed in
//!   [`Tree::skipped`], never a panic.
//! - The same code runs 3D polygons ([`glam::DVec3`]) and the 2D segments of textbook exercises
//!   ([`glam::DVec2`], [`segments`]).
//!
//! Choices the conventions leave open (docs/conventions.md#bsp-trees):
//! - Depth counts nodes: an empty tree has depth 0, a single node depth 1, a chain of n nodes n.
//! - A fragment's plane is its source polygon's plane (computed once from the input vertices),
//!   never recomputed from the fragment's rounded vertices.
//! - The eye is classified with the same thick plane, widened for an eye far outside the scene
//!   (thickness relative to max(scene size, |eye|)), so an eye typed exactly on a node's line is
//!   "on" and takes the second branch, as docs/conventions.md#bsp-trees says.

pub mod build;
pub mod plane;
pub mod polygon;
pub mod segments;
pub mod traverse;

pub use build::BuildOrder;
pub use plane::{Plane, Point, Side};
pub use polygon::Class;
pub use traverse::{Mismatch, first_mismatch};

use crate::scene::{Projection, Scene};
use glam::DVec3;

/// Index of a node in [`Tree::nodes`].
pub type NodeId = usize;
/// Index of a fragment in [`Tree::fragments`].
pub type FragmentId = usize;

/// One input polygon: a name ("0", "1", ... for scene triangles, the segment's name in 2D) and
/// its vertices in order (a convex polygon in 3D, the two end points a, b in 2D).
#[derive(Debug, Clone, PartialEq)]
pub struct InputPolygon<P> {
    pub name: String,
    pub vertices: Vec<P>,
}

/// A polygon stored in the tree: an input polygon or a part of one.
#[derive(Debug, Clone, PartialEq)]
pub struct Fragment {
    /// The tutorial's name: the source's name plus one `f`/`b` per split (`5`, `5f`, `5fb`).
    pub name: String,
    /// Index of the source polygon in the build input (for a scene: in `Scene::triangles`).
    pub source: usize,
    /// Where its vertices are in the tree's vertex store ([`Tree::vertices`]).
    start: usize,
    len: usize,
}

/// A node: a plane and the fragments lying in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Node<P> {
    /// The splitter's plane (its source polygon's plane).
    pub plane: Plane<P>,
    /// The thickness of this plane (world units): the tree's [`Tree::thickness`] plus the
    /// flatness of the splitter's source (how far its own vertices lie from the computed plane,
    /// far below the thickness except for needle-thin triangles), so that a polygon is always
    /// "on" its own plane and classification never claims more than the plane can tell.
    pub thickness: f64,
    /// The fragments drawn at this node: the splitter first, then the coplanar fragments that
    /// joined it, in list order.
    pub fragments: Vec<FragmentId>,
    /// Subtree on the side the normal points to.
    pub front: Option<NodeId>,
    /// Subtree behind ("behind" in the tutorial).
    pub back: Option<NodeId>,
    /// 1 for the root.
    pub depth: usize,
}

/// A built BSP tree over points of type `P` (`DVec3` for scenes, `DVec2` for 2D exercises).
#[derive(Debug, Clone)]
pub struct Tree<P> {
    pub(crate) nodes: Vec<Node<P>>,
    pub(crate) root: Option<NodeId>,
    pub(crate) fragments: Vec<Fragment>,
    pub(crate) store: Vec<P>,
    pub(crate) planes: Vec<Option<Plane<P>>>,
    pub(crate) flatness: Vec<f64>,
    pub(crate) skipped: Vec<usize>,
    pub(crate) splits: usize,
    pub(crate) depth: usize,
    pub(crate) size: f64,
    pub(crate) thickness: f64,
    pub(crate) order: BuildOrder,
}

impl<P: Point> Tree<P> {
    /// All nodes; node ids are indices. Ids are in preorder (node, its front subtree, its back
    /// subtree), the root is 0.
    pub fn nodes(&self) -> &[Node<P>] {
        &self.nodes
    }

    pub fn node(&self, id: NodeId) -> &Node<P> {
        &self.nodes[id]
    }

    pub fn root(&self) -> Option<NodeId> {
        self.root
    }

    /// Every fragment in the tree (each appears at exactly one node).
    pub fn fragments(&self) -> &[Fragment] {
        &self.fragments
    }

    pub fn fragment(&self, id: FragmentId) -> &Fragment {
        &self.fragments[id]
    }

    /// The vertices of a fragment, in its source's orientation.
    pub fn vertices(&self, id: FragmentId) -> &[P] {
        let f = &self.fragments[id];
        &self.store[f.start..f.start + f.len]
    }

    /// The plane of input polygon `source` (`None` for a skipped, degenerate one).
    pub fn source_plane(&self, source: usize) -> Option<Plane<P>> {
        self.planes.get(source).copied().flatten()
    }

    /// Number of input polygons (including skipped ones).
    pub fn inputs(&self) -> usize {
        self.planes.len()
    }

    /// Indices of the input polygons skipped as degenerate (no plane), ascending.
    pub fn skipped(&self) -> &[usize] {
        &self.skipped
    }

    /// Number of split operations (each adds one fragment).
    pub fn splits(&self) -> usize {
        self.splits
    }

    /// Number of nodes on the longest root-to-leaf path (0 for an empty tree).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The scene size S the thickness is relative to ([`plane::scene_size`] of the input).
    pub fn size(&self) -> f64 {
        self.size
    }

    /// The base plane thickness eps, world units (each node adds its source's flatness, see
    /// [`Node::thickness`]).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    pub fn build_order(&self) -> BuildOrder {
        self.order
    }

    /// The name of a node: the name of its splitter fragment (as the tutorial's `front(3b)`).
    pub fn node_name(&self, id: NodeId) -> &str {
        &self.fragments[self.nodes[id].fragments[0]].name
    }
}

impl Tree<DVec3> {
    /// The tree over a scene's triangles, named by their index in `Scene::triangles`.
    pub fn from_scene(scene: &Scene, order: BuildOrder) -> Tree<DVec3> {
        Tree::build(&scene_polygons(scene), order)
    }
}

/// What `visibility = "bsp"` paints: the scene's fragments (vertices, source triangle index)
/// back to front from its camera, in the textbook tree. A perspective camera orders them from
/// its eye; an orthographic one from the eye at infinity behind it (its rays are parallel).
pub fn painter_fragments(scene: &Scene) -> Vec<(Vec<DVec3>, usize)> {
    let tree = Tree::from_scene(scene, BuildOrder::Textbook);
    let c = &scene.camera;
    let order = match c.projection {
        Projection::Perspective { .. } => tree.order(c.eye),
        Projection::Orthographic { .. } => tree.order_from_direction(c.target - c.eye),
    };
    order
        .into_iter()
        .map(|f| (tree.vertices(f).to_vec(), tree.fragment(f).source))
        .collect()
}

/// A scene's triangles as BSP input polygons: triangle `i` of `Scene::triangles` is named `"i"`.
pub fn scene_polygons(scene: &Scene) -> Vec<InputPolygon<DVec3>> {
    scene
        .triangles
        .iter()
        .enumerate()
        .map(|(i, t)| InputPolygon {
            name: i.to_string(),
            vertices: t.p.to_vec(),
        })
        .collect()
}
