//! Clipping of convex polygons in view space against the near and far planes
//! (docs/conventions.md#clipping) and a guard band, before projection.
//!
//! Near clipping is what makes projection safe: after it every vertex has view depth >= near > 0
//! (perspective), so nothing behind the eye ever projects. The guard band (|X| <= G W,
//! |Y| <= G W, [`GUARD_BAND`] image half-widths from the centre) only keeps raster coordinates
//! small enough that the exact edge predicates of [`super::coverage`] cannot overflow; it lies
//! far outside the image, so it changes no sample.
//!
//! Watertightness: where an edge crosses a plane, the new vertex is computed from the edge's
//! inside end toward its outside end, so it depends only on the (unordered) edge. Two triangles
//! sharing an edge therefore get bit-identical clipped vertices on it, and the exact coverage
//! test keeps them tiling.

use super::camera::ViewCamera;
use glam::DVec3;

/// Guard band half-width in NDC units (2^20 image half-widths): raster coordinates stay below
/// 2^20 * 16384 = 2^34 px, so the edge predicates' products (< 2^70) are far from overflow.
pub const GUARD_BAND: f64 = (1u64 << 20) as f64;

/// A polygon vertex being clipped: its view-space position and the barycentric coordinates of
/// that position in the source triangle (an attribute linear in view space, so clipping can
/// interpolate it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipVertex {
    pub view: DVec3,
    pub bary: DVec3,
}

/// The values whose sign says inside (>= 0) for each clipping plane, in clipping order: near,
/// far, then the four guard planes.
fn planes(cam: &ViewCamera, v: DVec3) -> [f64; 6] {
    let d = -v.z;
    let w = if cam.perspective { d } else { 1.0 };
    let x = v.x / cam.half_w;
    let y = v.y / cam.half_h;
    let g = GUARD_BAND * w;
    [d - cam.near, cam.far - d, g - x, g + x, g - y, g + y]
}

/// The point where edge (inside `a`, outside `b`) crosses a plane: a + (b - a) t with
/// t = fa / (fa - fb) in [0, 1].
fn cross_plane(a: &ClipVertex, fa: f64, b: &ClipVertex, fb: f64) -> ClipVertex {
    let t = fa / (fa - fb);
    ClipVertex {
        view: a.view + (b.view - a.view) * t,
        bary: a.bary + (b.bary - a.bary) * t,
    }
}

/// Sutherland-Hodgman clipping of a convex polygon against every plane. Returns the clipped
/// convex polygon (empty, or at least 3 vertices). A vertex exactly on a plane is inside.
pub fn clip_polygon(cam: &ViewCamera, poly: &[ClipVertex]) -> Vec<ClipVertex> {
    let mut cur: Vec<ClipVertex> = poly.to_vec();
    let mut next = Vec::with_capacity(poly.len() + 6);
    for k in 0..6 {
        if cur.len() < 3 {
            return Vec::new();
        }
        let f: Vec<f64> = cur.iter().map(|v| planes(cam, v.view)[k]).collect();
        if f.iter().all(|&x| x >= 0.0) {
            continue;
        }
        next.clear();
        for i in 0..cur.len() {
            let j = (i + 1) % cur.len();
            let (fi, fj) = (f[i], f[j]);
            if fi >= 0.0 {
                next.push(cur[i]);
            }
            match (fi >= 0.0, fj >= 0.0) {
                (true, false) => next.push(cross_plane(&cur[i], fi, &cur[j], fj)),
                (false, true) => next.push(cross_plane(&cur[j], fj, &cur[i], fi)),
                _ => {}
            }
        }
        std::mem::swap(&mut cur, &mut next);
    }
    if cur.len() < 3 { Vec::new() } else { cur }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, Projection};

    fn cam() -> ViewCamera {
        ViewCamera::new(&Camera {
            eye: DVec3::ZERO,
            target: DVec3::NEG_Z,
            up: DVec3::Y,
            projection: Projection::Perspective { fov_y_deg: 60.0 },
            width: 64,
            height: 64,
            near: 1.0,
            far: 10.0,
        })
    }

    fn v(x: f64, y: f64, z: f64) -> ClipVertex {
        ClipVertex {
            view: DVec3::new(x, y, z),
            bary: DVec3::ZERO,
        }
    }

    #[test]
    fn a_triangle_through_the_eye_loses_everything_nearer_than_near() {
        // One vertex behind the eye (z = +2), two in front.
        let out = clip_polygon(
            &cam(),
            &[v(0.0, 0.0, 2.0), v(-1.0, 0.0, -5.0), v(1.0, 0.0, -5.0)],
        );
        assert_eq!(out.len(), 4);
        for p in &out {
            let d = -p.view.z;
            assert!((1.0 - 1e-15..=10.0).contains(&d), "depth {d}");
        }
    }

    #[test]
    fn wholly_outside_is_empty_and_wholly_inside_is_untouched() {
        let behind = [v(0.0, 0.0, 1.0), v(-1.0, 0.0, 2.0), v(1.0, 0.0, 2.0)];
        assert!(clip_polygon(&cam(), &behind).is_empty());
        let beyond = [v(0.0, 0.0, -11.0), v(-1.0, 0.0, -12.0), v(1.0, 0.0, -12.0)];
        assert!(clip_polygon(&cam(), &beyond).is_empty());
        let inside = [v(0.0, 0.0, -2.0), v(-1.0, 0.0, -3.0), v(1.0, 0.0, -3.0)];
        assert_eq!(clip_polygon(&cam(), &inside), inside.to_vec());
    }

    #[test]
    fn a_shared_edge_is_clipped_identically_from_both_sides() {
        let a = v(0.3, 0.1, 3.0);
        let b = v(-0.7, 0.2, -4.0);
        let t1 = clip_polygon(&cam(), &[a, b, v(1.0, 1.0, -4.0)]);
        let t2 = clip_polygon(&cam(), &[b, a, v(-1.0, -1.0, -4.0)]);
        // Besides B itself, the only point both clipped polygons can share is the crossing of AB
        // with the near plane: it must be the same bits in both.
        let shared: Vec<DVec3> = t1
            .iter()
            .map(|p| p.view)
            .filter(|p| *p != b.view && t2.iter().any(|q| q.view == *p))
            .collect();
        assert_eq!(shared.len(), 1, "{t1:?} vs {t2:?}");
        assert!((-shared[0].z - 1.0).abs() < 1e-15);
    }
}
