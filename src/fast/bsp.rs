//! The fast path's own BSP order for painter's drawing (`visibility = "bsp"`).
//!
//! Split by trust, the fast path does not import `crate::reference::bsp`: it builds its own tree
//! with the rules of docs/conventions.md#bsp-trees (object space, view-independent; the textbook
//! build order, the first polygon of the remaining list becomes the node; coplanar polygons join
//! the node; a straddling polygon is split in two; back-to-front traversal: eye strictly in front
//! of the node's plane draws back, node, front, otherwise front, node, back). It only needs the
//! *drawing* order, not fragment names, so it is small; the reference's tree is what `bsp` and
//! `grade bsp` report.
//!
//! Plane thickness: a vertex within `FAST_BSP_PLANE_EPS_REL * scene.extent()` of a plane is on
//! it. Split points are computed from the lexicographically smaller endpoint of the edge, so the
//! two polygons sharing an edge get the same point and painter's drawing stays watertight.
//! Fragments carry barycentric coordinates in their source triangle, so their attributes
//! (normals, Gouraud colours) are exactly the source triangle's, as an unsplit triangle would
//! interpolate them.
//!
//! Cost: building is O(n^2) in the worst case (a convex mesh puts every later polygon behind
//! every node); build and traversal use explicit stacks, so deep trees cannot overflow the stack.

use crate::scene::{Projection, Scene};
use crate::tolerance::FAST_BSP_PLANE_EPS_REL;
use glam::DVec3;

/// A convex planar polygon: world positions with barycentrics in `scene.triangles[source]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fragment {
    pub source: u32,
    pub verts: Vec<(DVec3, [f64; 3])>,
}

struct Poly {
    frag: Fragment,
    n: DVec3,
    d: f64,
}

struct Node {
    n: DVec3,
    d: f64,
    polys: Vec<Fragment>,
    front: Option<usize>,
    back: Option<usize>,
}

enum Side {
    Front,
    Back,
    On,
    Split(Fragment, Fragment),
}

fn classify(p: &Fragment, n: DVec3, d: f64, eps: f64) -> Side {
    let dist: Vec<f64> = p.verts.iter().map(|(v, _)| n.dot(*v) - d).collect();
    let front = dist.iter().any(|&x| x > eps);
    let back = dist.iter().any(|&x| x < -eps);
    match (front, back) {
        (false, false) => Side::On,
        (true, false) => Side::Front,
        (false, true) => Side::Back,
        (true, true) => {
            let m = p.verts.len();
            let mut f = Vec::with_capacity(m + 1);
            let mut b = Vec::with_capacity(m + 1);
            for i in 0..m {
                let j = (i + 1) % m;
                let (vi, di) = (p.verts[i], dist[i]);
                let (vj, dj) = (p.verts[j], dist[j]);
                let si = if di > eps {
                    1
                } else if di < -eps {
                    -1
                } else {
                    0
                };
                let sj = if dj > eps {
                    1
                } else if dj < -eps {
                    -1
                } else {
                    0
                };
                if si >= 0 {
                    f.push(vi);
                }
                if si <= 0 {
                    b.push(vi);
                }
                if si * sj < 0 {
                    // Canonical direction: from the lexicographically smaller endpoint.
                    let key = |v: DVec3| (v.x, v.y, v.z);
                    let ((a, da), (c, dc)) = if key(vi.0) <= key(vj.0) {
                        ((vi, di), (vj, dj))
                    } else {
                        ((vj, dj), (vi, di))
                    };
                    let t = da / (da - dc);
                    let pos = a.0 + (c.0 - a.0) * t;
                    let mut bary = [0.0; 3];
                    for (k, b) in bary.iter_mut().enumerate() {
                        *b = a.1[k] + (c.1[k] - a.1[k]) * t;
                    }
                    f.push((pos, bary));
                    b.push((pos, bary));
                }
            }
            let mk = |verts| Fragment {
                source: p.source,
                verts,
            };
            Side::Split(mk(f), mk(b))
        }
    }
}

/// The scene's polygons (triangles with an area; zero-area ones draw nothing) back to front
/// as seen from the eye.
pub fn painter_order(scene: &Scene) -> Vec<Fragment> {
    let eps = FAST_BSP_PLANE_EPS_REL * scene.extent();
    let polys: Vec<Poly> = scene
        .triangles
        .iter()
        .enumerate()
        .filter_map(|(i, t)| {
            let n = t.face_normal()?;
            Some(Poly {
                n,
                d: n.dot(t.p[2]),
                frag: Fragment {
                    source: i as u32,
                    verts: vec![
                        (t.p[0], [1.0, 0.0, 0.0]),
                        (t.p[1], [0.0, 1.0, 0.0]),
                        (t.p[2], [0.0, 0.0, 1.0]),
                    ],
                },
            })
        })
        .collect();
    let mut nodes: Vec<Node> = Vec::new();
    // (remaining polygons in list order, where to attach: None = root, Some((node, front?)))
    type Work = (Vec<Poly>, Option<(usize, bool)>);
    let mut work: Vec<Work> = vec![(polys, None)];
    while let Some((list, attach)) = work.pop() {
        let mut it = list.into_iter();
        let Some(first) = it.next() else { continue };
        let (n, d) = (first.n, first.d);
        let mut node = Node {
            n,
            d,
            polys: vec![first.frag],
            front: None,
            back: None,
        };
        let mut front = Vec::new();
        let mut back = Vec::new();
        for p in it {
            match classify(&p.frag, n, d, eps) {
                Side::On => node.polys.push(p.frag),
                Side::Front => front.push(p),
                Side::Back => back.push(p),
                Side::Split(f, b) => {
                    front.push(Poly {
                        frag: f,
                        n: p.n,
                        d: p.d,
                    });
                    back.push(Poly {
                        frag: b,
                        n: p.n,
                        d: p.d,
                    });
                }
            }
        }
        let id = nodes.len();
        nodes.push(node);
        if let Some((parent, is_front)) = attach {
            if is_front {
                nodes[parent].front = Some(id);
            } else {
                nodes[parent].back = Some(id);
            }
        }
        work.push((front, Some((id, true))));
        work.push((back, Some((id, false))));
    }
    if nodes.is_empty() {
        return Vec::new();
    }
    let eye = scene.camera.eye;
    // An orthographic camera's rays are parallel: its eye is at infinity behind it, in front of a
    // plane when the plane faces against the view direction (the eye point itself may lie on
    // either side of a plane that passes near it, behind the near plane).
    let view_dir = match scene.camera.projection {
        Projection::Orthographic { .. } => Some(scene.camera.target - eye),
        Projection::Perspective { .. } => None,
    };
    let mut out = Vec::new();
    enum Step {
        Visit(usize),
        Emit(usize),
    }
    let mut stack = vec![Step::Visit(0)];
    let mut emitted: Vec<Option<Vec<Fragment>>> = nodes
        .iter_mut()
        .map(|n| Some(std::mem::take(&mut n.polys)))
        .collect();
    while let Some(s) = stack.pop() {
        match s {
            Step::Emit(i) => out.extend(emitted[i].take().unwrap_or_default()),
            Step::Visit(i) => {
                let nd = &nodes[i];
                let in_front = match view_dir {
                    Some(v) => nd.n.dot(v) < 0.0,
                    None => nd.n.dot(eye) - nd.d > 0.0,
                };
                let (first, last) = if in_front {
                    (nd.back, nd.front)
                } else {
                    (nd.front, nd.back)
                };
                // Pushed in reverse: first subtree, node, last subtree.
                if let Some(l) = last {
                    stack.push(Step::Visit(l));
                }
                stack.push(Step::Emit(i));
                if let Some(f) = first {
                    stack.push(Step::Visit(f));
                }
            }
        }
    }
    out
}
