//! Shared by the BSP tests and `benches/bsp.rs`: mesh generators and exact-as-possible ray casting
//! against the tree's fragments, written independently of the renderer (a second computation of
//! what the painter's order must achieve).
#![allow(dead_code)]

use glam::DVec3;
use phong_oracle::reference::bsp::{InputPolygon, NodeId, Point, Tree};
use proptest::prelude::*;

pub fn named(tris: Vec<[DVec3; 3]>) -> Vec<InputPolygon<DVec3>> {
    tris.into_iter()
        .enumerate()
        .map(|(i, t)| InputPolygon {
            name: i.to_string(),
            vertices: t.to_vec(),
        })
        .collect()
}

/// A triangular lattice of `cols` x `rows` points, spacing 1/(cols-1), lifted onto the paraboloid
/// z = x^2 + y^2: 2 (cols-1)(rows-1) triangles forming a convex surface with no two triangles
/// coplanar. Why: lifting to the paraboloid maps a point inside (outside) a triangle's
/// circumcircle to below (above) the lifted triangle's plane, and the equilateral lattice's
/// triangulation is strictly Delaunay (the vertex opposite an edge is at power h^2 > 0 from the
/// circumcircle), so every other vertex lies strictly on one side of each triangle's plane, at
/// least h^2 / sqrt(1 + |grad z|^2) >= h^2 / 3.5 away, far above the plane thickness. Hence in
/// textbook order each node has all remaining triangles on one side: a chain as deep as the mesh.
pub fn paraboloid(cols: usize, rows: usize) -> Vec<[DVec3; 3]> {
    let h = 1.0 / (cols - 1) as f64;
    let s = h * 3f64.sqrt() / 2.0;
    let p = |i: usize, j: usize| {
        let x = (i as f64 + if j % 2 == 1 { 0.5 } else { 0.0 }) * h;
        let y = j as f64 * s;
        DVec3::new(x, y, x * x + y * y)
    };
    let mut out = Vec::with_capacity(2 * (cols - 1) * (rows - 1));
    for j in 0..rows - 1 {
        for i in 0..cols - 1 {
            if j % 2 == 0 {
                out.push([p(i, j), p(i + 1, j), p(i, j + 1)]);
                out.push([p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]);
            } else {
                out.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
                out.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
            }
        }
    }
    out
}

/// An icosphere of radius 1: the icosahedron subdivided `k` times (20 * 4^k triangles, each
/// face's children contiguous, outward normals).
pub fn icosphere(k: u32) -> Vec<[DVec3; 3]> {
    let (v, f) = phong_oracle::bench::scenes::icosphere(k);
    f.iter().map(|&[a, b, c]| [v[a], v[b], v[c]]).collect()
}

/// A small deterministic generator (xorshift64*), so benchmarks and ignored tests need no seeds file.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn v(&mut self) -> DVec3 {
        DVec3::new(self.f(), self.f(), self.f())
    }
}

/// `n` random triangles with centres uniform in the unit cube and edges about `size` long
/// (interpenetrating wherever they meet).
pub fn soup(n: usize, size: f64, seed: u64) -> Vec<[DVec3; 3]> {
    let mut r = Rng(seed | 1);
    (0..n)
        .map(|_| {
            let c = r.v();
            let d = |r: &mut Rng| (r.v() - DVec3::splat(0.5)) * size;
            [c + d(&mut r), c + d(&mut r), c + d(&mut r)]
        })
        .collect()
}

/// Where a ray o + t dir (t > 0) meets a fragment.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    pub t: f64,
    pub point: DVec3,
    /// |cos| of the angle between the ray and the hit triangle's normal.
    pub cos: f64,
    /// Distance of the hit point to the polygon's nearest edge (the hit is inside).
    pub edge: f64,
    /// Conditioning of the hit triangle: its aspect ratio ([`kappa`]; 1.15 for an equilateral
    /// triangle, 1e7 and more for needles): how much rounding in its vertices moves where a ray
    /// meets it.
    pub kappa: f64,
}

/// The ray's hit with the convex polygon `v`, drawn as the renderer draws it (a fan of
/// triangles from v[0]): Moller-Trumbore on each fan triangle, strictly inside. The hit point is
/// the barycentric combination of the triangle's vertices (not o + t dir), so its distance to any
/// plane is the same combination of the vertices' distances: a needle's ill-conditioned plane
/// cannot move it off the polygon. `edge` is its 3D distance to the polygon's nearest edge.
pub fn hit(v: &[DVec3], o: DVec3, dir: DVec3) -> Option<Hit> {
    for i in 1..v.len().saturating_sub(1) {
        let (a, b, c) = (v[0], v[i], v[i + 1]);
        let (e1, e2) = (b - a, c - a);
        let pv = dir.cross(e2);
        let det = e1.dot(pv);
        if det == 0.0 || !det.is_finite() {
            continue;
        }
        let tv = o - a;
        let u = tv.dot(pv) / det;
        let qv = tv.cross(e1);
        let w = dir.dot(qv) / det;
        if !(u > 0.0 && w > 0.0 && u + w < 1.0) {
            continue;
        }
        let point = a * (1.0 - u - w) + b * u + c * w;
        let t = (point - o).dot(dir) / dir.length_squared();
        if t.is_nan() || t <= 0.0 {
            continue;
        }
        let n = e1.cross(e2);
        return Some(Hit {
            t,
            point,
            cos: n.dot(dir).abs() / (n.length() * dir.length()),
            edge: edge_gap(v, point),
            kappa: kappa(&[a, b, c]),
        });
    }
    None
}

/// The aspect ratio rho = L^2 / (2 area) of a triangle (L its longest edge; 2 / sqrt 3 for an
/// equilateral one): how much a rounding of its vertices tilts its plane and moves where a ray
/// meets it (see tolerance::BSP_PLANE_THICKNESS_REL). Infinite for a degenerate triangle.
pub fn kappa(v: &[DVec3]) -> f64 {
    let l2 = (0..3)
        .map(|i| (v[(i + 1) % 3] - v[i]).length_squared())
        .fold(0.0, f64::max);
    l2 / (v[1] - v[0]).cross(v[2] - v[0]).length()
}

/// The 3D distance from `p` to the nearest edge segment of polygon `v`.
pub fn edge_gap(v: &[DVec3], p: DVec3) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        let e = b - a;
        let l2 = e.length_squared();
        let t = if l2 > 0.0 {
            ((p - a).dot(e) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        m = m.min((a + e * t - p).length());
    }
    m
}

/// The smallest signed distance (positive inside) from `p` to the edges of the convex polygon
/// `v` with normal `n`, measured in the plane.
pub fn edge_distance(v: &[DVec3], n: DVec3, p: DVec3) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        let e = b - a;
        let len = e.length();
        if len == 0.0 {
            continue;
        }
        m = m.min(n.dot(e.cross(p - a)) / len);
    }
    m
}

/// Parent of every node (`None` for the root).
pub fn parents<P: Point>(tree: &Tree<P>) -> Vec<Option<NodeId>> {
    let mut par = vec![None; tree.nodes().len()];
    for (id, n) in tree.nodes().iter().enumerate() {
        for c in [n.front, n.back].into_iter().flatten() {
            par[c] = Some(id);
        }
    }
    par
}

/// The node each fragment sits at.
pub fn node_of<P: Point>(tree: &Tree<P>) -> Vec<NodeId> {
    let mut at = vec![usize::MAX; tree.fragments().len()];
    for (id, n) in tree.nodes().iter().enumerate() {
        for &f in &n.fragments {
            at[f] = id;
        }
    }
    at
}

/// The lowest common ancestor of two nodes (a node is its own ancestor).
pub fn lca(
    par: &[Option<NodeId>],
    depth: impl Fn(NodeId) -> usize,
    mut a: NodeId,
    mut b: NodeId,
) -> NodeId {
    while depth(a) > depth(b) {
        a = par[a].expect("deeper node has a parent");
    }
    while depth(b) > depth(a) {
        b = par[b].expect("deeper node has a parent");
    }
    while a != b {
        a = par[a].expect("not the root");
        b = par[b].expect("not the root");
    }
    a
}

/// Soups biased toward trouble: integer-grid vertices (exact coplanarity and vertices exactly on
/// other planes), repeated vertices (degenerate), pairs crossing each other, slivers, and
/// copies offset by 1e-9 S (nearly coplanar).
pub fn soup_strategy() -> impl Strategy<Value = Vec<[DVec3; 3]>> {
    let grid = (-3i32..=3).prop_map(f64::from);
    let coord = prop_oneof![2 => grid, 1 => -3.0f64..3.0];
    let pt = (coord.clone(), coord.clone(), coord).prop_map(|(x, y, z)| DVec3::new(x, y, z));
    let tri = prop_oneof![
        8 => [pt.clone(), pt.clone(), pt.clone()],
        1 => (pt.clone(), pt.clone()).prop_map(|(a, b)| [a, b, a]),
        // a sliver: the third vertex 1e-7 off the first edge's midpoint
        1 => (pt.clone(), pt.clone(), pt.clone()).prop_map(|(a, b, c)| [a, b, (a + b) / 2.0 + (c - a) * 1e-7]),
    ];
    (
        prop::collection::vec(tri, 1..24),
        prop::collection::vec(any::<u8>(), 0..4),
    )
        .prop_map(|(mut tris, dups)| {
            for d in dups {
                let t = tris[d as usize % tris.len()];
                if let Some(n) = (t[0] - t[2]).cross(t[1] - t[2]).try_normalize() {
                    tris.push(t.map(|p| p + n * (1e-9 * 5.2)));
                }
            }
            tris
        })
}
