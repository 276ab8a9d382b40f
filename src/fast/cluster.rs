//! Clusters of back faces dropped before the source pass and setup: the per-triangle skipping of
//! [`super::solid`], decided 64 triangles at a time without reading them.
//!
//! In a frame that skips an object's hidden back faces, setup still transforms, snaps and tests
//! every back face before dropping it, and the source pass reads each from the scene and writes
//! its 128-byte [`super::raster::SourceTri`] first. For a sphere that is more than half of the
//! triangles. [`Cluster`] summarises 64 consecutive triangles of one certified object (a cone
//! around their face normals, a ball around their vertices, and two shape bounds), once per
//! scene ([`super::Prepared`]); each frame, [`Cluster::skippable`] proves from the summary alone
//! that setup would drop every one of them, and the frame skips the cluster in both passes.
//! Meshes are usually stored with neighbouring triangles near each other (an icosphere's
//! subdivision makes each aligned run of 64 one patch), so the back side of a closed mesh is
//! mostly whole clusters.
//!
//! ## What "setup would drop it" needs
//!
//! Setup drops a triangle of an object whose back faces are hidden in this frame when its
//! snapped signed area says back-facing or zero (`front` false, `src/fast/setup.rs`). So the test
//! must bound the snapped area of every triangle of the cluster away from the front-facing sign,
//! not only the exact one: a tiny or grazing triangle that is back-facing in exact arithmetic can
//! snap to front-facing, and dropping it could open a hole (the coverage argument of
//! [`super::solid`] counts it as a front face). A cluster is skipped only when, for each of its
//! triangles, the exact projected area is larger than anything snapping and f32 rounding can
//! take from it. The images are then the same bits as without cluster skipping (tested in
//! `tests/fast_hidden.rs` and, adversarially, in this module's unit tests).
//!
//! ## The bound (perspective)
//!
//! Camera-relative positions D (eye at the origin), view depth Z, focal scales Fx, Fy in virtual
//! pixels (raster x = cx + Fx X / Z). For a triangle with edges e1 = P2 - P1, e2 = P3 - P1 and
//! the face normal N (|N| twice its area), its exact raster area is
//! 2A = Fx Fy |det(D1, D2, D3)| / (Z1 Z2 Z3) = Fx Fy |N . D1| / (Z1 Z2 Z3).
//! 1. **Cone.** Every unit face normal n lies within angle alpha of the axis a, and every vertex
//!    in the ball (c, r). With L = |c - eye| and theta the angle between a and c - eye,
//!    n . D >= L cos(theta + alpha) - r >= mu |D| for every D in the ball, where
//!    mu = (L cos(theta + alpha) - r) / (L + r); mu > 0 says every triangle faces away from the
//!    eye (back-facing). Then |N . D1| >= mu |N| Z1 and 2A >= Fx Fy mu |N| / Zmax^2 (Zmax, Zmin:
//!    the ball's depth range).
//! 2. **What snapping can take.** Setup's area is (x2 - x1)(y3 - y1) - (y2 - y1)(x3 - x1) on
//!    positions each within delta of the exact raster position per coordinate. Each difference
//!    moves by at most 2 delta, so the area moves by at most 2 delta S + 8 delta^2, where S is
//!    the sum of the four |differences|. With q = D / Z, |q2 - q1| <= |e1| (1 + rho) / Zmin, where
//!    rho = (L + r) / Zmin bounds |D| / Z, so S <= (Fx + Fy)(1 + rho)(|e1| + |e2|) / Zmin.
//! 3. **delta** is 1/512 pixel (snapping rounds to the nearest 1/256) plus E, the f32 pipeline's
//!    error in the raster position. The position is rounded to f32 (u = 2^-24 of |D| per
//!    coordinate); the view coordinates are f32 dot products with f32-rounded rotation rows
//!    (under 5 u |D| each: u for the input, u for the rows, 3 u for the products and sums); the
//!    clip x is one more product with a rounded scale (7 u sx |D| in all); dividing by the depth
//!    d (itself within 5 u |D|) gives |x/w - exact| <= sx u rho (7 + 5 rho) to first order. In
//!    virtual pixels, E <= max(Fx, Fy) u rho (7 + 5 rho); the f64 steps after it add below 2^-28
//!    pixel (`EXTRA_PX`), and E is taken 1.01 times larger plus 2^-20 pixel.
//!
//! A cluster is skipped when Fx Fy mu / Zmax^2 > [`SAFETY`] (2 delta (Fx + Fy)(1 + rho) kappa1 /
//! Zmin + 8 delta^2 kappa2), with kappa1 the cluster's largest (|e1| + |e2|) / |N| and kappa2 its
//! largest 1 / |N|. Orthographic cameras are the same with Z = 1, rho = 0 in the shape terms, D
//! the view direction in the cone test, and E <= max(Fx, Fy) 7 u (L + r).

use super::setup::View;
use super::solid::Solid;
use crate::scene::{Camera, Triangle};
use glam::DVec3;

/// Triangles per cluster: consecutive in the scene, aligned to multiples of 64, within one
/// object. A setup chunk ([`super::render::CHUNK`]) is 64 clusters, so one bit mask per chunk
/// says which of them a frame skips.
pub const CLUSTER: usize = 64;

/// Factor by which the exact area must exceed the bound on what snapping and rounding can take
/// from it. The bound of the module documentation is first order in u (the neglected terms are
/// u^2 rho^2 relative, below 1e-12 for any rho a frame accepts) and the test is evaluated in f64
/// (relative error ~1e-15 per operation, a few dozen operations): 2 covers both by far. It costs
/// few clusters: on the peer benchmark's sphere 684 of 1,280 are skipped, against 716 with a
/// factor of 1 (`fast_frame -- 1 phong reused peer`, measured with the factor changed).
pub const SAFETY: f64 = 2.0;

/// f32's unit roundoff.
const U: f64 = 1.0 / (1u64 << 24) as f64;

/// Snapping's error per coordinate: half a subpixel (1/256 pixel), in virtual pixels.
const SNAP_PX: f64 = 0.5 / super::setup::SUBPIXEL as f64;

/// What a frame needs to know about [`CLUSTER`] consecutive triangles of a certified object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cluster {
    /// The object the triangles belong to (index into `scene.objects`).
    pub object: usize,
    /// A ball holding every vertex.
    pub center: DVec3,
    pub radius: f64,
    /// A cone holding every unit face normal: within angle alpha of `axis` (unit), with
    /// cos alpha >= `cos_a` > 0 and sin alpha <= `sin_a`.
    pub axis: DVec3,
    pub cos_a: f64,
    pub sin_a: f64,
    /// Largest (|P2 - P1| + |P3 - P1|) / |N| over the triangles (N = the face normal, twice the
    /// area): how far snapping can swing the area of the thinnest one, per unit of its area.
    pub kappa1: f64,
    /// Largest 1 / |N|.
    pub kappa2: f64,
}

/// Relative widening of the summaries (radius larger, cone wider, kappas larger) against their
/// own f64 rounding (each a few operations of relative error 2^-53).
const WIDEN: f64 = 1e-12;

impl Cluster {
    /// The summary of `tris` (one object's, `object`), or None when they do not all face within
    /// 90 degrees of one direction (such a cluster could never be skipped) or one has zero area
    /// or non-finite coordinates.
    pub fn of(object: usize, tris: &[Triangle]) -> Option<Cluster> {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let mut sum = DVec3::ZERO;
        let (mut kappa1, mut kappa2) = (0.0f64, 0.0f64);
        let mut normals = Vec::with_capacity(tris.len());
        for t in tris {
            let n = t.cross();
            let len = n.length();
            if !(len > 0.0 && len.is_finite()) {
                return None;
            }
            for p in t.p {
                lo = lo.min(p);
                hi = hi.max(p);
            }
            let unit = n / len;
            normals.push(unit);
            sum += unit;
            let e = (t.p[1] - t.p[0]).length() + (t.p[2] - t.p[0]).length();
            kappa1 = kappa1.max(e / len);
            kappa2 = kappa2.max(1.0 / len);
        }
        let center = (lo + hi) * 0.5;
        let axis = sum.try_normalize()?;
        let radius = tris
            .iter()
            .flat_map(|t| t.p)
            .map(|p| (p - center).length())
            .fold(0.0f64, f64::max);
        let cos_a = normals.iter().map(|&n| axis.dot(n)).fold(1.0f64, f64::min);
        let cos_a = cos_a - WIDEN;
        if !(cos_a > 0.0 && center.is_finite() && radius.is_finite()) {
            return None;
        }
        Some(Cluster {
            object,
            center,
            radius: radius * (1.0 + WIDEN) + WIDEN * center.abs().max_element(),
            axis,
            cos_a,
            sin_a: (1.0 - cos_a * cos_a).max(0.0).sqrt() + WIDEN,
            kappa1: kappa1 * (1.0 + WIDEN),
            kappa2: kappa2 * (1.0 + WIDEN),
        })
    }

    /// Whether setup would drop every triangle of the cluster in a frame with camera `cam` that
    /// skips the object's hidden back faces (the module documentation's test).
    pub fn skippable(&self, cam: &ClusterCamera) -> bool {
        let d = self.center - cam.eye;
        let l = d.length();
        let r = self.radius;
        if (l + r).is_nan() || l + r > super::render::MAX_RELATIVE_COORD {
            return false;
        }
        let (fx, fy) = (cam.fx, cam.fy);
        // cos(theta + alpha), theta the angle between the axis and the direction to the
        // triangles (the view direction for orthographic cameras): a lower bound on the cosine
        // between any face normal and any such direction, while it is positive.
        let cos_after = |dir: DVec3| {
            let c = self.axis.dot(dir).clamp(-1.0, 1.0);
            let s = (1.0 - c * c).max(0.0).sqrt();
            c * self.cos_a - s * self.sin_a
        };
        if cam.perspective {
            let depth = d.dot(cam.forward);
            let (zmin, zmax) = (depth - r, depth + r);
            if !(zmin > 0.0 && l > 0.0) {
                return false;
            }
            let mu = (l * cos_after(d / l) - r) / (l + r);
            if mu.is_nan() || mu <= 0.0 {
                return false;
            }
            let rho = (l + r) / zmin;
            let delta = SNAP_PX + 1.01 * fx.max(fy) * U * rho * (7.0 + 5.0 * rho) + EXTRA_PX;
            let area = fx * fy * mu / (zmax * zmax);
            let swing = 2.0 * delta * (fx + fy) * (1.0 + rho) * self.kappa1 / zmin
                + 8.0 * delta * delta * self.kappa2;
            area > SAFETY * swing
        } else {
            let mu = cos_after(cam.forward);
            if mu.is_nan() || mu <= 0.0 {
                return false;
            }
            let delta = SNAP_PX + 1.01 * fx.max(fy) * 7.0 * U * (l + r) + EXTRA_PX;
            let area = fx * fy * mu;
            let swing = 2.0 * delta * (fx + fy) * self.kappa1 + 8.0 * delta * delta * self.kappa2;
            area > SAFETY * swing
        }
    }
}

/// The f64 steps of setup after the f32 clip coordinates, bounded generously: a few roundings of
/// 2^-53 relative to raster values below 2^22 virtual pixels (the guard band's 2^21 plus the
/// image), under 2^-28 pixel in all.
const EXTRA_PX: f64 = 1.0 / (1u64 << 20) as f64;

/// The camera as [`Cluster::skippable`] uses it, in f64 from the scene's camera.
#[derive(Debug, Clone, Copy)]
pub struct ClusterCamera {
    pub eye: DVec3,
    /// Unit view direction.
    pub forward: DVec3,
    pub perspective: bool,
    /// Virtual pixels per unit of X / Z (perspective) or of X (orthographic), and the same for y.
    pub fx: f64,
    pub fy: f64,
}

impl ClusterCamera {
    pub fn new(c: &Camera, view: &View) -> ClusterCamera {
        let (perspective, sx, sy) = super::setup::projection_scales(c);
        ClusterCamera {
            eye: c.eye,
            forward: (c.target - c.eye).normalize(),
            perspective,
            fx: sx * view.wv / 2.0,
            fy: sy * view.hv / 2.0,
        }
    }
}

/// One summary per aligned run of [`CLUSTER`] triangles of a scene's `triangles` (index: first
/// triangle / 64): Some for runs wholly inside one certified object (`certified[o]`) whose
/// normals fit a cone.
pub fn clusters(triangles: &[Triangle], certified: &[Option<Solid>]) -> Vec<Option<Cluster>> {
    use rayon::prelude::*;
    let n = triangles.len();
    (0..n.div_ceil(CLUSTER))
        .into_par_iter()
        .map(|i| {
            let tris = &triangles[i * CLUSTER..((i + 1) * CLUSTER).min(n)];
            let o = tris[0].object;
            let whole = tris.iter().all(|t| t.object == o);
            (whole && certified.get(o).is_some_and(|s| s.is_some()))
                .then(|| Cluster::of(o, tris))
                .flatten()
        })
        .collect()
}

/// Per setup chunk ([`super::render::CHUNK`] triangles), the clusters this frame skips: bit b
/// of entry c for cluster 64 c + b. `hidden[o]`: object o's back faces are skipped this frame.
pub fn skipped(
    clusters: &[Option<Cluster>],
    hidden: &[bool],
    cam: &ClusterCamera,
    chunks: usize,
) -> Vec<u64> {
    const _: () = assert!(super::render::CHUNK == 64 * CLUSTER);
    let mut mask = vec![0u64; chunks];
    for (i, c) in clusters.iter().enumerate() {
        if let Some(c) = c
            && hidden.get(c.object).copied().unwrap_or(false)
            && c.skippable(cam)
        {
            mask[i / 64] |= 1 << (i % 64);
        }
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fast::raster::SourceTri;
    use crate::fast::setup::{BATCH, setup_batch};
    use crate::scene::Projection;
    use crate::scene::Shading;

    /// xorshift64: deterministic test input, uniform in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn unit(&mut self) -> DVec3 {
            loop {
                let v = DVec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0;
                let l = v.length();
                if l > 0.1 && l < 1.0 {
                    return v / l;
                }
            }
        }
    }

    fn camera(projection: Projection, width: u32, height: u32) -> Camera {
        Camera {
            eye: DVec3::new(0.3, -0.2, 0.5),
            target: DVec3::new(0.3, -0.2, -0.5),
            up: DVec3::Y,
            projection,
            width,
            height,
            near: 0.1,
            far: 1000.0,
        }
    }

    /// 64 back-facing triangles around `center`, their normals within a cone whose axis is
    /// `grazing` radians from edge-on to the view ray. Hard ones: the axis 0.06 to 6 degrees
    /// from edge-on, triangles down to a thousandth of a pixel and a thousandth as thin as they are
    /// long; the others: the size of a dense mesh's triangles, up to 70 degrees from edge-on.
    fn cluster(rng: &mut Rng, hard: bool, center: DVec3, eye_dir: DVec3, px: f64) -> Vec<Triangle> {
        let side = eye_dir.any_orthonormal_vector();
        let side =
            (side * (rng.next() - 0.5) + side.cross(eye_dir) * (rng.next() - 0.5)).normalize();
        let grazing = if hard {
            10f64.powf(-3.0 + 2.0 * rng.next())
        } else {
            1.2 * rng.next()
        };
        let axis = (eye_dir * grazing.sin() + side * grazing.cos()).normalize();
        let spread = grazing * rng.next() * 0.9;
        let ball = px * 10f64.powf(-1.0 + 2.0 * rng.next());
        // The cluster's smallest triangles (in pixels) and its thinnest (width / length).
        let (smallest, thinnest) = if hard {
            (
                px * 10f64.powf(-3.0 + 3.5 * rng.next()),
                10f64.powf(-3.0 * rng.next()),
            )
        } else {
            (px * (0.3 + 3.0 * rng.next()), 0.2 + 0.5 * rng.next())
        };
        (0..CLUSTER)
            .map(|_| {
                // A normal within `spread` of the axis.
                let n = (axis + rng.unit() * spread.tan() * rng.next()).normalize();
                let (a, b) = (
                    n.any_orthonormal_vector(),
                    n.cross(n.any_orthonormal_vector()),
                );
                let size = smallest * 10f64.powf(rng.next());
                let turn = rng.next() * std::f64::consts::TAU;
                let thin = thinnest.powf(rng.next());
                let u1 = a * turn.cos() + b * turn.sin();
                let u2 = u1 * (rng.next() - 0.5) + n.cross(u1) * thin;
                let p0 = center + rng.unit() * ball * rng.next();
                let p = [p0, p0 + u1 * size, p0 + u2 * size];
                // the face normal (P1 - P3) x (P2 - P3) along n: back-facing, as built.
                let p = if (p[0] - p[2]).cross(p[1] - p[2]).dot(n) > 0.0 {
                    p
                } else {
                    [p[0], p[2], p[1]]
                };
                Triangle {
                    p,
                    n: [n; 3],
                    material: 0,
                    object: 0,
                    shading: Shading::Phong,
                    normals_from_file: false,
                }
            })
            .collect()
    }

    /// Setup's verdict on each triangle (not marked hidden, so that nothing is dropped for being
    /// a back face): how many it would keep as front faces.
    fn front_faces(view: &View, eye: DVec3, tris: &[Triangle]) -> usize {
        let f3 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
        let sources: Vec<SourceTri> = tris
            .iter()
            .map(|t| SourceTri {
                p: t.p.map(|p| f3(p - eye)),
                n: t.n.map(f3),
                face: f3(t.face_normal().unwrap()),
                material: 0,
                shading: Shading::Phong,
                hidden_back: false,
                colour: [[0.0; 3]; 3],
            })
            .collect();
        let mut out = Vec::new();
        for (b, batch) in sources.chunks(BATCH).enumerate() {
            setup_batch::<false>(view, batch, b * BATCH, &mut out);
        }
        out.iter().filter(|t| t.front).count()
    }

    /// Every cluster that [`Cluster::skippable`] accepts is one that setup drops whole: none of
    /// its triangles is set up as a front face, on clusters built to be hard (tiny, thin, nearly
    /// edge-on), for perspective and orthographic cameras at 1 and 4 samples per pixel. And the
    /// test is not vacuous: it accepts many clusters, and among the clusters it refuses are ones
    /// where back faces in exact arithmetic snap to front faces, which a test of the exact
    /// orientation alone would have skipped.
    #[test]
    fn accepted_clusters_are_dropped_whole_by_setup() {
        let mut rng = Rng(0x9e3779b97f4a7c15);
        let (mut accepted, mut refused, mut flipped_refused) = (0, 0, 0);
        for round in 0..1200 {
            let ortho = round % 2 == 1;
            let projection = if ortho {
                Projection::Orthographic { height: 4.0 }
            } else {
                Projection::Perspective { fov_y_deg: 50.0 }
            };
            let cam = camera(projection, 120, 90);
            let k = 1 + (round / 2 % 2) as u32;
            let view = View::new(&cam, k);
            let cc = ClusterCamera::new(&cam, &view);
            // A point in view, 1 to 20 units ahead.
            let depth = 1.0 + 19.0 * rng.next();
            let half = if ortho {
                2.0
            } else {
                (25f64.to_radians()).tan() * depth
            };
            let center = cam.eye
                + DVec3::new(
                    (rng.next() - 0.5) * 1.6 * half,
                    (rng.next() - 0.5) * 1.2 * half,
                    -depth,
                );
            // World units per virtual pixel there.
            let px = 2.0 * half / (cam.height as f64 * k as f64);
            let eye_dir = if ortho {
                cc.forward
            } else {
                (center - cam.eye).normalize()
            };
            let tris = cluster(&mut rng, round % 3 != 0, center, eye_dir, px);
            let Some(cluster) = Cluster::of(0, &tris) else {
                continue;
            };
            let fronts = front_faces(&view, cam.eye, &tris);
            if cluster.skippable(&cc) {
                accepted += 1;
                assert_eq!(
                    fronts, 0,
                    "round {round}: an accepted cluster has front faces"
                );
            } else {
                refused += 1;
                flipped_refused += (fronts > 0) as usize;
            }
        }
        eprintln!(
            "{accepted} accepted, {refused} refused, {flipped_refused} with snapped front faces"
        );
        assert!(accepted > 200, "{accepted} accepted");
        assert!(refused > 200, "{refused} refused");
        assert!(
            flipped_refused > 20,
            "{flipped_refused} refused with snapped front faces"
        );
    }

    /// Clusters that face the eye, or straddle the silhouette, are never skipped; a cluster that
    /// spans two objects or a refused object has no summary.
    #[test]
    fn front_and_mixed_clusters_are_kept() {
        let cam = camera(Projection::Perspective { fov_y_deg: 50.0 }, 120, 90);
        let view = View::new(&cam, 1);
        let cc = ClusterCamera::new(&cam, &view);
        let tri = |p: [DVec3; 3], object: usize| Triangle {
            p,
            n: [DVec3::Z; 3],
            material: 0,
            object,
            shading: Shading::Phong,
            normals_from_file: false,
        };
        let c = cam.eye - DVec3::Z * 5.0;
        let (dx, dy) = (DVec3::X * 0.1, DVec3::Y * 0.1);
        // Normal +Z: toward the eye (a front face); -Z: away (a back face).
        let front = tri([c, c + dx, c + dy], 0);
        let back = tri([c, c + dy, c + dx], 0);
        let of = |t: &[Triangle]| Cluster::of(0, t).unwrap();
        assert!(of(&[back; CLUSTER]).skippable(&cc));
        assert!(!of(&[front; CLUSTER]).skippable(&cc));
        let mut mixed = vec![back; CLUSTER];
        mixed[7] = front;
        assert!(Cluster::of(0, &mixed).is_none_or(|c| !c.skippable(&cc)));
        // Edge-on to the eye: exactly at the silhouette.
        let edge_on = tri([c, c + dx, c - DVec3::Z * 0.1], 0);
        assert!(Cluster::of(0, &[edge_on; CLUSTER]).is_none_or(|c| !c.skippable(&cc)));
        let mut scene_tris = vec![back; CLUSTER * 3];
        for t in &mut scene_tris[CLUSTER + 3..] {
            t.object = 1;
        }
        let cl = clusters(
            &scene_tris,
            &[
                Some(Solid {
                    center: c,
                    radius: 1.0,
                }),
                None,
            ],
        );
        assert_eq!(cl.len(), 3);
        assert!(cl[0].is_some(), "wholly in certified object 0");
        assert!(cl[1].is_none(), "spans objects 0 and 1");
        assert!(cl[2].is_none(), "object 1 is not certified");
    }
}
