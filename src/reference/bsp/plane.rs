//! Planes (lines in 2D) and thick-plane classification.
//!
//! A [`Plane`] is the set of points x with `normal . x = offset`, `normal` a unit vector pointing
//! to the *front* side (docs/conventions.md#bsp-trees: the side the face normal points to; in 2D
//! the left of a -> b). Classification is thick: a point whose computed signed distance lies within
//! the thickness `eps` is *on* the plane. The thickness is [`thickness`] of the scene size, see
//! [`crate::tolerance::BSP_PLANE_THICKNESS_REL`] for why that value.
//!
//! The same code serves 3D polygons and 2D segments through the small [`Point`] trait, so the
//! 2D textbook exercises run exactly the algorithm the renderer uses.

use crate::tolerance::BSP_PLANE_THICKNESS_REL;
use glam::{DVec2, DVec3};
use std::fmt;

/// A point (and vector) type the BSP can work in: `DVec3` for scenes, `DVec2` for exercises.
pub trait Point: Copy + PartialEq + fmt::Debug + Send + Sync + 'static {
    /// Whether a polygon of this space is a closed loop (3D polygons) or an open chain (a 2D
    /// segment a -> b: splitting it yields two segments, not a loop).
    const CLOSED: bool;
    /// Number of coordinates.
    const DIM: usize;
    /// Every coordinate `x`.
    fn splat(x: f64) -> Self;
    /// The identity of `min` (every coordinate +inf).
    fn splat_max() -> Self {
        Self::splat(f64::INFINITY)
    }
    /// The identity of `max` (every coordinate -inf).
    fn splat_min() -> Self {
        Self::splat(f64::NEG_INFINITY)
    }
    fn dot(self, o: Self) -> f64;
    fn sub(self, o: Self) -> Self;
    fn add(self, o: Self) -> Self;
    fn scale(self, s: f64) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    fn abs(self) -> Self;
    fn length(self) -> f64;
    fn coords(self) -> Vec<f64>;
    fn is_finite(self) -> bool;
    /// The supporting plane of a convex polygon (3D) or segment (2D) given by its vertices in
    /// order, front side as docs/conventions.md#bsp-trees; `None` when there is none (zero area or
    /// length, fewer than 3 (3D) / 2 (2D) vertices, non-finite input).
    fn plane_through(vertices: &[Self]) -> Option<Plane<Self>>;
}

impl Point for DVec3 {
    const CLOSED: bool = true;
    const DIM: usize = 3;
    fn splat(x: f64) -> Self {
        DVec3::splat(x)
    }
    fn dot(self, o: Self) -> f64 {
        DVec3::dot(self, o)
    }
    fn sub(self, o: Self) -> Self {
        self - o
    }
    fn add(self, o: Self) -> Self {
        self + o
    }
    fn scale(self, s: f64) -> Self {
        self * s
    }
    fn min(self, o: Self) -> Self {
        DVec3::min(self, o)
    }
    fn max(self, o: Self) -> Self {
        DVec3::max(self, o)
    }
    fn abs(self) -> Self {
        DVec3::abs(self)
    }
    fn length(self) -> f64 {
        DVec3::length(self)
    }
    fn coords(self) -> Vec<f64> {
        self.to_array().to_vec()
    }
    fn is_finite(self) -> bool {
        DVec3::is_finite(self)
    }
    fn plane_through(v: &[Self]) -> Option<Plane<Self>> {
        if v.len() < 3 || v.iter().any(|p| !p.is_finite()) {
            return None;
        }
        let normal = if v.len() == 3 {
            // The cross product of the two edges at the vertex opposite the longest edge (the best
            // conditioned of the three equal-in-exact-arithmetic forms): (P1-P3)x(P2-P3) =
            // (P2-P1)x(P3-P1) = (P3-P2)x(P1-P2), the face normal's orientation
            // (docs/conventions.md#shading-modes).
            let len = |i: usize| (v[(i + 1) % 3] - v[(i + 2) % 3]).length_squared();
            let pivot = (0..3)
                .max_by(|&a, &b| len(a).total_cmp(&len(b)))
                .unwrap_or(2);
            // Whether there is a plane at all is decided by the face normal's own formula
            // (docs/conventions.md#shading-modes), as `Triangle::face_normal` does, so the BSP
            // skips exactly the triangles the renderers draw nothing for.
            let spec = (v[0] - v[2]).cross(v[1] - v[2]);
            if spec == DVec3::ZERO {
                return None;
            }
            let (p, q, r) = (v[pivot], v[(pivot + 1) % 3], v[(pivot + 2) % 3]);
            let n = (q - p).cross(r - p);
            if n == DVec3::ZERO { spec } else { n }
        } else {
            // Newell's method about the centroid, for convex polygons of more than 3 vertices.
            let c = v.iter().copied().sum::<DVec3>() / v.len() as f64;
            let mut n = DVec3::ZERO;
            for i in 0..v.len() {
                let (a, b) = (v[i] - c, v[(i + 1) % v.len()] - c);
                n += a.cross(b);
            }
            n
        };
        Plane::from_normal(normal, v)
    }
}

impl Point for DVec2 {
    const CLOSED: bool = false;
    const DIM: usize = 2;
    fn splat(x: f64) -> Self {
        DVec2::splat(x)
    }
    fn dot(self, o: Self) -> f64 {
        DVec2::dot(self, o)
    }
    fn sub(self, o: Self) -> Self {
        self - o
    }
    fn add(self, o: Self) -> Self {
        self + o
    }
    fn scale(self, s: f64) -> Self {
        self * s
    }
    fn min(self, o: Self) -> Self {
        DVec2::min(self, o)
    }
    fn max(self, o: Self) -> Self {
        DVec2::max(self, o)
    }
    fn abs(self) -> Self {
        DVec2::abs(self)
    }
    fn length(self) -> f64 {
        DVec2::length(self)
    }
    fn coords(self) -> Vec<f64> {
        self.to_array().to_vec()
    }
    fn is_finite(self) -> bool {
        DVec2::is_finite(self)
    }
    fn plane_through(v: &[Self]) -> Option<Plane<Self>> {
        if v.len() != 2 || v.iter().any(|p| !p.is_finite()) {
            return None;
        }
        let d = v[1] - v[0];
        Plane::from_normal(DVec2::new(-d.y, d.x), v)
    }
}

/// Which side of a thick plane a point is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Signed distance > eps: the side the normal points to.
    Front,
    /// Signed distance < -eps.
    Back,
    /// Within eps of the plane.
    On,
}

impl Side {
    /// "front", "back" or "on" (the JSON spelling).
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Front => "front",
            Side::Back => "back",
            Side::On => "on",
        }
    }
}

/// The oriented plane `normal . x = offset`, `normal` of unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane<P> {
    pub normal: P,
    pub offset: f64,
}

impl<P: Point> Plane<P> {
    /// The plane with the direction of `normal` (any length) through the mean of `n . v_i`
    /// (averaging spreads the rounding of the offset over the vertices). `None` if the normal is
    /// zero or not finite.
    pub fn from_normal(normal: P, vertices: &[P]) -> Option<Plane<P>> {
        let len = normal.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let normal = normal.scale(1.0 / len);
        let offset =
            vertices.iter().map(|v| normal.dot(*v)).sum::<f64>() / vertices.len().max(1) as f64;
        offset.is_finite().then_some(Plane { normal, offset })
    }

    /// Signed distance `normal . p - offset`: positive in front.
    #[inline]
    pub fn distance(&self, p: P) -> f64 {
        self.normal.dot(p) - self.offset
    }

    /// The side of `p` for a plane of thickness `eps` (>= 0).
    #[inline]
    pub fn side(&self, p: P, eps: f64) -> Side {
        side_of(self.distance(p), eps)
    }

    /// The range [min, max] of signed distances over the axis-aligned box [lo, hi], before rounding
    /// (callers allow for it with [`crate::tolerance::BSP_BOX_MARGIN_REL`]).
    #[inline]
    pub fn box_range(&self, lo: P, hi: P) -> (f64, f64) {
        let c = lo.add(hi).scale(0.5);
        let e = hi.sub(lo).scale(0.5);
        let mid = self.distance(c);
        let r = self.normal.abs().dot(e);
        (mid - r, mid + r)
    }
}

/// The side for a signed distance `d` and thickness `eps`.
#[inline]
pub fn side_of(d: f64, eps: f64) -> Side {
    if d > eps {
        Side::Front
    } else if d < -eps {
        Side::Back
    } else {
        Side::On
    }
}

/// The scene size S that BSP tolerances are relative to: the length of the vector of the largest
/// absolute coordinate per axis over `points` (so |p| <= S for every point, and S >= half the
/// bounding-box diagonal). Never zero: `f64::MIN_POSITIVE` for an empty or all-zero input.
pub fn scene_size<P: Point>(points: impl IntoIterator<Item = P>) -> f64 {
    let mut m: Option<P> = None;
    for p in points {
        let a = p.abs();
        m = Some(match m {
            Some(q) => q.max(a),
            None => a,
        });
    }
    m.map_or(0.0, |v| v.length()).max(f64::MIN_POSITIVE)
}

/// The plane thickness (world units) for a scene of size `size` (see [`scene_size`]).
pub fn thickness(size: f64) -> f64 {
    BSP_PLANE_THICKNESS_REL * size
}
