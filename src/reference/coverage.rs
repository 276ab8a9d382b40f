//! Exact coverage (docs/conventions.md#coverage-and-the-top-left-rule): which sample positions a
//! raster-space triangle covers.
//!
//! A sample is covered if it lies strictly inside the triangle, or exactly on a *top* edge
//! (horizontal, triangle below it, y down) or a *left* edge (triangle to its right). Both
//! windings are covered; a triangle of zero raster area covers nothing.
//!
//! Exactness: the side of an edge a sample lies on is the sign of the orientation determinant
//! (a - c) x (b - c), evaluated by [`orient2d`] *exactly* for f64 inputs: a floating-point
//! filter (Shewchuk's bound [`crate::tolerance::ORIENT2D_FILTER`]) answers almost every call, and
//! the rest are decided by an error-free expansion of the determinant (six products split by
//! FMA into exact pairs, summed without rounding). The one assumption is that no product of two
//! coordinates underflows (|x y| >= 2^-969 unless zero); raster coordinates are sample positions
//! (multiples of 1/(2k)) and projected vertices bounded by the clip guard band, so this fails
//! only for vertices within about 1e-145 px of the origin, which we accept and document.
//!
//! Consequence, by the classic argument: triangles that tile a region in raster space (shared
//! edges with identical end points) cover each sample of the region exactly once.

use glam::DVec2;
use std::cmp::Ordering;

/// Sign of (a - c) x (b - c) = (ax - cx)(by - cy) - (ay - cy)(bx - cx), exactly:
/// `Greater` when a, b, c turn counter-clockwise in a y-up frame (clockwise on screen, y down).
#[inline]
pub fn orient2d(a: DVec2, b: DVec2, c: DVec2) -> Ordering {
    let left = (a.x - c.x) * (b.y - c.y);
    let right = (a.y - c.y) * (b.x - c.x);
    let det = left - right;
    let bound = crate::tolerance::ORIENT2D_FILTER * (left.abs() + right.abs());
    if det > bound {
        Ordering::Greater
    } else if -det > bound {
        Ordering::Less
    } else {
        orient2d_exact(a, b, c)
    }
}

/// The error-free path: (a - c) x (b - c) expanded as
/// ax by - ax cy - cx by - ay bx + ay cx + cy bx (the cx cy terms cancel), each product an exact
/// pair (p, e) with p + e = x y (FMA), and the twelve doubles summed into a nonoverlapping
/// expansion whose largest component carries the sign.
#[cold]
pub fn orient2d_exact(a: DVec2, b: DVec2, c: DVec2) -> Ordering {
    let products = [
        (a.x, b.y),
        (-a.x, c.y),
        (-c.x, b.y),
        (-a.y, b.x),
        (a.y, c.x),
        (c.y, b.x),
    ];
    let mut expansion: Vec<f64> = Vec::with_capacity(16);
    for (x, y) in products {
        let p = x * y;
        let e = x.mul_add(y, -p);
        grow_expansion(&mut expansion, p);
        grow_expansion(&mut expansion, e);
    }
    let top = expansion.iter().rev().find(|v| **v != 0.0).copied();
    match top {
        Some(v) if v > 0.0 => Ordering::Greater,
        Some(_) => Ordering::Less,
        None => Ordering::Equal,
    }
}

/// Knuth's TwoSum: s + err = a + b exactly.
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bv = s - a;
    let av = s - bv;
    (s, (a - av) + (b - bv))
}

/// Shewchuk's GROW-EXPANSION with zero elimination: adds `b` to the nonoverlapping expansion
/// `e` (increasing magnitude) exactly.
fn grow_expansion(e: &mut Vec<f64>, b: f64) {
    let mut q = b;
    let mut out = Vec::with_capacity(e.len() + 1);
    for &x in e.iter() {
        let (s, h) = two_sum(q, x);
        if h != 0.0 {
            out.push(h);
        }
        q = s;
    }
    if q != 0.0 {
        out.push(q);
    }
    *e = out;
}

/// A triangle in raster space (y down) with its edges' top-left classification precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterTriangle {
    pub v: [DVec2; 3],
    /// Orientation of (v0, v1, v2): the sign every interior sample has against each edge.
    /// `Equal` for a zero-area triangle.
    pub winding: Ordering,
    /// Whether edge i (from v[i] to v[i+1 mod 3]) is a top or left edge.
    pub top_left: [bool; 3],
}

impl RasterTriangle {
    pub fn new(v: [DVec2; 3]) -> Self {
        let winding = orient2d(v[0], v[1], v[2]);
        let s = match winding {
            Ordering::Greater => 1.0,
            Ordering::Less => -1.0,
            Ordering::Equal => 0.0,
        };
        let top_left = std::array::from_fn(|i| {
            let d = v[(i + 1) % 3] - v[i];
            // The interior lies along sign(s) * (-d.y, d.x) from the edge (that vector dotted
            // with (opposite - from) is orient2d's determinant with the edge's end points first).
            // Left edge: that normal points to +x. Top edge: horizontal, normal to +y (down).
            if d.y != 0.0 {
                -s * d.y > 0.0
            } else {
                s * d.x > 0.0
            }
        });
        RasterTriangle {
            v,
            winding,
            top_left,
        }
    }

    /// Zero raster area: draws nothing.
    pub fn is_degenerate(&self) -> bool {
        self.winding == Ordering::Equal
    }

    /// Whether sample position `p` is covered (top-left rule, exact).
    #[inline]
    pub fn covers(&self, p: DVec2) -> bool {
        if self.is_degenerate() {
            return false;
        }
        for i in 0..3 {
            let a = self.v[i];
            let b = self.v[(i + 1) % 3];
            // orient2d(a, b, p) has the sign of orient2d(a, b, opposite) = winding inside.
            let side = orient2d(a, b, p);
            if side == Ordering::Equal {
                if !self.top_left[i] {
                    return false;
                }
            } else if side != self.winding {
                return false;
            }
        }
        true
    }

    /// The bounding box (min, max) of the vertices.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let lo = self.v[0].min(self.v[1]).min(self.v[2]);
        let hi = self.v[0].max(self.v[1]).max(self.v[2]);
        (lo, hi)
    }

    /// Screen-space (affine) barycentric weights of `p`, in f64 (not exact; for interpolation
    /// only). Sum to 1 up to rounding.
    #[inline]
    pub fn screen_weights(&self, p: DVec2) -> [f64; 3] {
        let [a, b, c] = self.v;
        let area = (b - a).perp_dot(c - a);
        [
            (c - b).perp_dot(p - b) / area,
            (a - c).perp_dot(p - c) / area,
            (b - a).perp_dot(p - a) / area,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn the_filter_hands_near_degenerate_cases_to_the_exact_path() {
        // Collinear in exact arithmetic: c = a + 3 (b - a) with dyadic coordinates.
        let a = p(0.5, 0.25);
        let b = p(12.0, 7.0);
        let c = p(0.5 + 3.0 * 11.5, 0.25 + 3.0 * 6.75);
        assert_eq!(orient2d(a, b, c), Ordering::Equal);
        // One ulp off the line must be seen.
        let c_up = p(c.x, f64::from_bits(c.y.to_bits() + 1));
        assert_ne!(orient2d(a, b, c_up), Ordering::Equal);
        assert_eq!(orient2d(a, b, c_up), orient2d_exact(a, b, c_up));
    }

    #[test]
    fn a_square_owns_its_top_and_left_sides_only() {
        // Square [1, 3] x [1, 3] as two triangles; samples on its sides and corners.
        let t1 = RasterTriangle::new([p(1.0, 1.0), p(3.0, 1.0), p(3.0, 3.0)]);
        let t2 = RasterTriangle::new([p(1.0, 1.0), p(3.0, 3.0), p(1.0, 3.0)]);
        let count = |q: DVec2| t1.covers(q) as u32 + t2.covers(q) as u32;
        assert_eq!(count(p(1.0, 1.0)), 1, "top-left corner");
        assert_eq!(count(p(2.0, 1.0)), 1, "top side");
        assert_eq!(count(p(1.0, 2.0)), 1, "left side");
        assert_eq!(count(p(2.0, 2.0)), 1, "on the shared diagonal");
        assert_eq!(count(p(3.0, 2.0)), 0, "right side");
        assert_eq!(count(p(2.0, 3.0)), 0, "bottom side");
        assert_eq!(count(p(3.0, 1.0)), 0, "top-right corner");
        assert_eq!(count(p(1.0, 3.0)), 0, "bottom-left corner");
        assert_eq!(count(p(3.0, 3.0)), 0, "bottom-right corner");
        // The diagonal from (1,1) to (3,3) goes down-right; t2 lies to its left (x smaller), t1
        // to its right, so the diagonal is a left edge of t1: t1 owns it.
        assert!(t1.covers(p(2.0, 2.0)) && !t2.covers(p(2.0, 2.0)));
    }

    #[test]
    fn both_windings_cover_the_same_samples() {
        let a = RasterTriangle::new([p(0.2, 0.3), p(5.1, 1.0), p(2.0, 4.5)]);
        let b = RasterTriangle::new([p(0.2, 0.3), p(2.0, 4.5), p(5.1, 1.0)]);
        for y in 0..6 {
            for x in 0..6 {
                let q = p(x as f64 + 0.5, y as f64 + 0.5);
                assert_eq!(a.covers(q), b.covers(q), "{q}");
            }
        }
    }

    #[test]
    fn degenerate_triangles_cover_nothing() {
        let line = RasterTriangle::new([p(0.5, 0.5), p(1.5, 1.5), p(2.5, 2.5)]);
        let point = RasterTriangle::new([p(0.5, 0.5); 3]);
        for t in [line, point] {
            assert!(t.is_degenerate());
            assert!(!t.covers(p(0.5, 0.5)) && !t.covers(p(1.5, 1.5)));
        }
    }
}
