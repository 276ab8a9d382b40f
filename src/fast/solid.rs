//! Objects whose back faces can never be seen: the fast path's one piece of visibility
//! knowledge beyond the z-buffer.
//!
//! docs/conventions.md#coverage-and-the-top-left-rule draws both windings and culls nothing, and
//! the fast path follows it: every triangle is rasterized. But for some objects and cameras,
//! geometry alone says that no back face can ever be the nearest surface at a sample, and then
//! drawing the back faces changes nothing (in exact arithmetic) and only costs time: for the
//! 81,920-triangle sphere of the peer benchmark they are half the triangles. [`certify`] finds such
//! objects once per scene ([`super::Prepared`]); each frame then checks the camera
//! ([`super::setup::View::holds_ball`]) and, where both hold, setup drops the object's back faces
//! before binning.
//!
//! ## The argument
//!
//! [`certify`] accepts an object when its triangles are
//! 1. **a closed surface**: every directed edge (between two vertices identified by their exact
//!    f64 positions) appears once, and its reverse appears once, in the object's triangles, and
//!    no triangle has zero area;
//! 2. **star-shaped from its vertex centroid C**: every triangle faces away from C (the
//!    determinant det(P1 - C, P2 - C, P3 - C), which has the sign of N . (P1 - C), is positive
//!    with the margin [`STAR_MARGIN`]);
//! 3. **of degree 1 around C**: the solid angles of the triangles seen from C sum to 4 pi.
//!
//! By 2, each triangle's radial projection from C onto the unit sphere is positively oriented. By
//! 1, the triangles form a cycle, so every direction (off the projected edges) is covered by the
//! same number of them, the degree, which 3 says is one. So each ray from C meets the surface
//! exactly once: the surface is the boundary of the star-shaped solid it encloses, with its front
//! faces (the face normal) outward, and it lies in the ball of [`Solid::radius`] around C (a ball
//! is convex and holds the vertices).
//!
//! A view ray that starts outside that solid enters it before it can leave it. Entering crosses a
//! front face (the ray runs against the outward normal), leaving crosses a back face, so along
//! every view ray the first crossing is a front face. The frame's check (the whole ball between
//! the near and far planes, hence the eye outside the solid and no triangle of the object
//! clipped) makes every view ray start outside. Then a back face of the object is never the
//! nearest surface of the object, nor of anything else (the front face in front of it is nearer
//! still), except where the two are at the same depth: on the silhouette, where a front and a
//! back face share an edge.
//!
//! ## What it changes in the fast image
//!
//! Coverage: nothing. In snapped raster coordinates the object's triangles still form a cycle
//! (shared vertices snap alike), so at every sample as many back faces cover it as front faces
//! (the top-left rule keeps this exact on shared edges); a sample a back face covers is covered
//! by a front face too. (That needs every front face that setup receives to be drawn: setup
//! drops zero-area triangles, which cover nothing, and ones whose interpolation planes overflow
//! f32, which an unclipped triangle has only at extreme scales, such as a mesh of 1e-20 units
//! seen from 1e-20 away; the tests have not met one.)
//!
//! Colour: only where the unculled image showed a back face, which needs the snapped, f32
//! surface to put a back face nearer than every front face. That happens only within rounding
//! of the silhouette: at samples on or next to a silhouette edge (a front face and a back face
//! meeting at equal depth, decided there by rounding and the draw-order tie rule), within the
//! snapping distance that the comparison with the reference already leaves to rounding. The
//! tests (`tests/fast_hidden.rs`) check both claims on random star-shaped meshes and cameras.
//!
//! Objects that fail the certificate (open meshes, ones that are not star-shaped from their
//! vertex centroid such as a torus, meshes with their faces inward, any zero-area triangle) and
//! frames that fail the check
//! (the eye inside or near the ball, the near plane cutting it) draw every triangle, as before.

use crate::scene::Triangle;
use glam::DVec3;
use std::collections::HashMap;

/// A closed surface bounding a solid that is star-shaped from `center`, with its front faces
/// outward, inside the ball of `radius` around `center` (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solid {
    pub center: DVec3,
    pub radius: f64,
}

/// Margin of the star test: det(P1 - C, P2 - C, P3 - C) > STAR_MARGIN |P1 - C| |P2 - C| |P3 - C|.
///
/// Derivation: the determinant is a 3 x 3 triple product of f64 differences, which has an
/// absolute error below gamma(8, 2^-53) |a| |b| |c| ~ 9e-16 |a| |b| |c| (each of the 3 products
/// of 3 factors and the 2 sums, after one rounding of each difference). A margin a million times
/// larger (1e-9) makes the computed sign the exact sign, and it rejects only triangles whose
/// plane passes within ~1e-9 of their own size from C, i.e. seen edge-on from C, which a
/// star-shaped mesh does not need.
pub const STAR_MARGIN: f64 = 1e-9;

/// Largest accepted |sum of solid angles / (4 pi) - 1|.
///
/// Derivation: with every triangle positive from C (the star test), the sum is 4 pi times a
/// positive integer, the degree, up to rounding: each solid angle is a `atan2` of
/// well-conditioned f64 values (relative error ~1e-15), so the sum of n of them is off by less
/// than n 1e-15 4 pi. Halfway between degree 1 and degree 2 (0.5) separates them for any mesh of
/// fewer than 10^14 triangles.
pub const DEGREE_SLACK: f64 = 0.5;

/// Why [`certify`] refused an object (its back faces are then always drawn).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("no triangles")]
    Empty,
    #[error("a triangle of zero area")]
    ZeroArea,
    #[error("not a closed surface: an edge without its reverse, or drawn twice")]
    Open,
    #[error("not star-shaped from its vertex centroid (a face turned toward it)")]
    NotStar,
    #[error("degree {0:.3} around its vertex centroid, not 1")]
    Degree(f64),
    #[error("coordinates beyond the range of the test")]
    Range,
}

/// The certificate of `tris` (one object's triangles), or the first of the three conditions of
/// the module documentation that fails.
pub fn certify(tris: &[Triangle]) -> Result<Solid, Refusal> {
    if tris.is_empty() {
        return Err(Refusal::Empty);
    }
    // 1. Vertices by exact position (bit patterns: 0.0 and -0.0 make two vertices, which can
    // only refuse a closed mesh, never accept an open one), then the directed edges as
    // (from, to) ids.
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let mut ids: HashMap<[u64; 3], u32> = HashMap::with_capacity(tris.len());
    let mut verts: Vec<DVec3> = Vec::with_capacity(tris.len() / 2 + 3);
    let mut edges: Vec<u64> = Vec::with_capacity(3 * tris.len());
    for t in tris {
        t.face_normal().ok_or(Refusal::ZeroArea)?;
        let v = t.p.map(|p| {
            *ids.entry(key(p)).or_insert_with(|| {
                verts.push(p);
                (verts.len() - 1) as u32
            })
        });
        for k in 0..3 {
            let (a, b) = (v[k] as u64, v[(k + 1) % 3] as u64);
            edges.push(a << 32 | b);
        }
    }
    edges.sort_unstable();
    if edges.windows(2).any(|w| w[0] == w[1]) {
        return Err(Refusal::Open);
    }
    let reverse = |e: u64| e.rotate_right(32);
    if edges
        .iter()
        .any(|&e| edges.binary_search(&reverse(e)).is_err())
    {
        return Err(Refusal::Open);
    }
    // 2. Star-shaped from the vertex centroid, every face outward.
    let center = verts.iter().fold(DVec3::ZERO, |s, &p| s + p) / verts.len() as f64;
    let mut solid_angle = 0.0;
    for t in tris {
        let [a, b, c] = t.p.map(|p| p - center);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let det = a.dot(b.cross(c));
        if det.is_nan() || det <= STAR_MARGIN * la * lb * lc {
            return Err(Refusal::NotStar);
        }
        // Van Oosterom and Strackee's solid angle of the triangle seen from C, in (0, 2 pi).
        let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
        solid_angle += 2.0 * det.atan2(den);
    }
    // 3. Degree one.
    let degree = solid_angle / (4.0 * std::f64::consts::PI);
    if degree.is_nan() || (degree - 1.0).abs() >= DEGREE_SLACK {
        return Err(Refusal::Degree(degree));
    }
    let radius = verts
        .iter()
        .map(|&p| (p - center).length())
        .fold(0.0, f64::max);
    if !(center.is_finite() && radius.is_finite()) {
        return Err(Refusal::Range);
    }
    Ok(Solid { center, radius })
}
