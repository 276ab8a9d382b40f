//! Convex polygons (and 2D segments) against a thick plane: classification and splitting.
//!
//! A polygon is its vertex list in order (the source polygon's orientation is kept, so a fragment
//! faces the way its source does). Against a plane of thickness eps it is
//! - [`Class::Coplanar`] when every vertex is on the plane,
//! - [`Class::Front`] / [`Class::Back`] when no vertex is strictly on the other side,
//! - [`Class::Straddling`] otherwise, and then [`split`] cuts it in two.
//!
//! The split is as exact as floating point allows: vertices within eps of the plane go to both
//! parts unchanged; each edge from a strictly-front to a strictly-back vertex gets one crossing
//! point, computed once from the nearer end point (the shorter, better conditioned step) and
//! shared bit for bit by both parts, so the two parts meet along exactly the same edge and leave
//! no crack between them. Both parts are convex with at least one strictly-off-plane vertex, so
//! neither is degenerate (a part may be a sliver; that is data, not an error).
//!
//! Fragment names follow the tutorial: splitting `5` gives `5f` (front part) and `5b` (back part),
//! splitting `5f` again gives `5ff` and `5fb` ([`child_name`]).

use super::plane::{Plane, Point, Side, side_of};

/// A polygon's relation to a thick plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Class {
    Front,
    Back,
    Coplanar,
    Straddling,
}

/// Classifies `vertices` against `plane` of thickness `eps`, leaving the signed distances in
/// `dist` (reused by [`split`]).
pub fn classify<P: Point>(
    vertices: &[P],
    plane: &Plane<P>,
    eps: f64,
    dist: &mut Vec<f64>,
) -> Class {
    dist.clear();
    let (mut front, mut back) = (false, false);
    for &v in vertices {
        let d = plane.distance(v);
        dist.push(d);
        match side_of(d, eps) {
            Side::Front => front = true,
            Side::Back => back = true,
            Side::On => {}
        }
    }
    match (front, back) {
        (true, true) => Class::Straddling,
        (true, false) => Class::Front,
        (false, true) => Class::Back,
        (false, false) => Class::Coplanar,
    }
}

/// Splits a straddling polygon: appends its front part to `front` and its back part to `back`
/// (both in the source's vertex order, starting where the source starts). `dist` are the signed
/// distances from [`classify`]. Closed loops (3D) also cut the closing edge; open chains (2D
/// segments) do not.
pub fn split<P: Point>(
    vertices: &[P],
    dist: &[f64],
    eps: f64,
    front: &mut Vec<P>,
    back: &mut Vec<P>,
) {
    let n = vertices.len();
    let edges = if P::CLOSED { n } else { n.saturating_sub(1) };
    for i in 0..n {
        let (a, da) = (vertices[i], dist[i]);
        match side_of(da, eps) {
            Side::Front => front.push(a),
            Side::Back => back.push(a),
            Side::On => {
                front.push(a);
                back.push(a);
            }
        }
        if i >= edges {
            continue;
        }
        let j = (i + 1) % n;
        let (b, db) = (vertices[j], dist[j]);
        let (sa, sb) = (side_of(da, eps), side_of(db, eps));
        let crosses = matches!(
            (sa, sb),
            (Side::Front, Side::Back) | (Side::Back, Side::Front)
        );
        if crosses {
            let x = crossing(a, da, b, db);
            front.push(x);
            back.push(x);
        }
    }
}

/// The point where the segment a -> b (signed distances da, db of opposite strict signs) meets
/// the plane: stepped from the end point nearer to the plane, t = d_near / (d_near - d_far) in
/// (0, 1/2].
#[inline]
pub fn crossing<P: Point>(a: P, da: f64, b: P, db: f64) -> P {
    if da.abs() <= db.abs() {
        a.add(b.sub(a).scale(da / (da - db)))
    } else {
        b.add(a.sub(b).scale(db / (db - da)))
    }
}

/// The name of a part of fragment `name`: `name + "f"` (front) or `name + "b"` (back).
pub fn child_name(name: &str, front: bool) -> String {
    let mut s = String::with_capacity(name.len() + 1);
    s.push_str(name);
    s.push(if front { 'f' } else { 'b' });
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    fn z0() -> Plane<DVec3> {
        Plane {
            normal: DVec3::Z,
            offset: 0.0,
        }
    }

    #[test]
    fn straddling_triangle_splits_into_triangle_and_quad_sharing_the_crossing_points() {
        // Vertices at z = 1, -1, -1: the front part is a triangle (a, x_ab, x_ca), the back part
        // a quad (x_ab, b, c, x_ca); the crossings are the edge midpoints (t = 1/2).
        let v = [
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(2.0, 0.0, -1.0),
            DVec3::new(0.0, 2.0, -1.0),
        ];
        let mut d = Vec::new();
        assert_eq!(classify(&v, &z0(), 1e-12, &mut d), Class::Straddling);
        let (mut f, mut b) = (Vec::new(), Vec::new());
        split(&v, &d, 1e-12, &mut f, &mut b);
        let xab = DVec3::new(1.0, 0.0, 0.0);
        let xca = DVec3::new(0.0, 1.0, 0.0);
        assert_eq!(f, vec![v[0], xab, xca]);
        assert_eq!(b, vec![xab, v[1], v[2], xca]);
    }

    #[test]
    fn vertex_on_the_plane_goes_to_both_parts_and_creates_no_extra_point() {
        let v = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(1.0, 0.0, -1.0),
        ];
        let mut d = Vec::new();
        assert_eq!(classify(&v, &z0(), 1e-12, &mut d), Class::Straddling);
        let (mut f, mut b) = (Vec::new(), Vec::new());
        split(&v, &d, 1e-12, &mut f, &mut b);
        let x = DVec3::new(1.0, 0.0, 0.0);
        assert_eq!(f, vec![v[0], v[1], x]);
        assert_eq!(b, vec![v[0], x, v[2]]);
    }

    #[test]
    fn touching_is_not_straddling() {
        let v = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(1.0, 1.0, 0.0),
        ];
        let mut d = Vec::new();
        assert_eq!(classify(&v, &z0(), 1e-12, &mut d), Class::Front);
        let flat = [DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(classify(&flat, &z0(), 1e-12, &mut d), Class::Coplanar);
    }

    #[test]
    fn segment_split_keeps_direction() {
        // y = 0 line with front +y; the segment (1,-1) -> (1,3) crosses at (1,0).
        let plane = Plane {
            normal: DVec2::Y,
            offset: 0.0,
        };
        let v = [DVec2::new(1.0, -1.0), DVec2::new(1.0, 3.0)];
        let mut d = Vec::new();
        assert_eq!(classify(&v, &plane, 1e-12, &mut d), Class::Straddling);
        let (mut f, mut b) = (Vec::new(), Vec::new());
        split(&v, &d, 1e-12, &mut f, &mut b);
        assert_eq!(b, vec![v[0], DVec2::new(1.0, 0.0)]);
        assert_eq!(f, vec![DVec2::new(1.0, 0.0), v[1]]);
    }

    #[test]
    fn names() {
        assert_eq!(child_name("5", true), "5f");
        assert_eq!(child_name("5f", false), "5fb");
    }
}
