//! Finding the surface under a point given by hand (`eval --point` without `--normal`), and the
//! shading normal the scene's mode uses there.

use crate::scene::{Scene, Shading, Triangle};
use glam::DVec3;

/// How far (world units) a point typed by hand may lie from the surface and still be "on" it.
///
/// Derivation: points are typed to three decimals (the tutorial's P = (0.333, 1, 1) for the
/// centroid (1/3, 1, 1)), so each coordinate is off by at most 0.0005 and the point by at most
/// 0.0005 * sqrt(3) = 8.66e-4. Anything farther is a different point, and the user must say
/// which normal they mean with `--normal`.
pub const ON_SURFACE_TOL: f64 = 0.0005 * 1.732_050_807_568_877_2;

/// A triangle under the point and the normal to shade it with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Index into `Scene::triangles` (the first in draw order within tolerance).
    pub triangle: usize,
    /// Distance from the point to the triangle.
    pub distance: f64,
    /// The shading normal: the face normal for flat shading, the renormalised interpolated vertex
    /// normal for Gouraud and Phong (falling back to the face normal where that is zero).
    pub normal: DVec3,
    /// Barycentric weights of the closest point of the triangle, for t.p[0], t.p[1], t.p[2].
    pub weights: [f64; 3],
}

/// The nearest point of triangle `t` to `p`, as barycentric weights (w0, w1, w2) of t.p.
pub fn closest_barycentric(t: &Triangle, p: DVec3) -> Option<[f64; 3]> {
    let [a, b, c] = t.p;
    let n = t.cross();
    let area2 = n.length_squared();
    if area2 == 0.0 {
        return None;
    }
    // Project onto the plane, then clamp to the triangle by checking edges.
    let q = p - n * (n.dot(p - a) / area2);
    let w0 = n.dot((b - q).cross(c - q)) / area2;
    let w1 = n.dot((c - q).cross(a - q)) / area2;
    let w2 = 1.0 - w0 - w1;
    if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
        return Some([w0, w1, w2]);
    }
    // Outside: the closest point lies on an edge.
    let seg = |u: DVec3, v: DVec3| -> f64 {
        ((p - u).dot(v - u) / (v - u).length_squared()).clamp(0.0, 1.0)
    };
    let cands = [
        {
            let s = seg(a, b);
            [1.0 - s, s, 0.0]
        },
        {
            let s = seg(b, c);
            [0.0, 1.0 - s, s]
        },
        {
            let s = seg(c, a);
            [s, 0.0, 1.0 - s]
        },
    ];
    cands.into_iter().min_by(|x, y| {
        let d = |w: &[f64; 3]| (a * w[0] + b * w[1] + c * w[2] - p).length_squared();
        d(x).total_cmp(&d(y))
    })
}

/// The first triangle (in draw order) within [`ON_SURFACE_TOL`] of `p`, or the nearest one's
/// distance as the error.
pub fn surface_at(scene: &Scene, p: DVec3) -> Result<SurfacePoint, Option<f64>> {
    let mut nearest: Option<f64> = None;
    for (i, t) in scene.triangles.iter().enumerate() {
        let Some(w) = closest_barycentric(t, p) else {
            continue;
        };
        let q = t.p[0] * w[0] + t.p[1] * w[1] + t.p[2] * w[2];
        let distance = (q - p).length();
        if distance <= ON_SURFACE_TOL {
            let Some(face) = t.face_normal() else {
                continue;
            };
            let normal = match t.shading {
                Shading::Flat => face,
                Shading::Gouraud | Shading::Phong => {
                    (t.n[0] * w[0] + t.n[1] * w[1] + t.n[2] * w[2])
                        .try_normalize()
                        .unwrap_or(face)
                }
            };
            return Ok(SurfacePoint {
                triangle: i,
                distance,
                normal,
                weights: w,
            });
        }
        nearest = Some(nearest.map_or(distance, |d: f64| d.min(distance)));
    }
    Err(nearest)
}
