//! Judging a renderer's image of a scene against the f64 reference, under a tolerance preset.
//!
//! **The interval rule** (presets `f32`, `gpu`, `antialiased`). Every pixel gets, per channel, an
//! interval [lo, hi] of values a correct renderer of the preset's kind may write, and passes when
//! the renderer's value lies in it. The interval is built from the reference's samples on a fine
//! grid (the scene's k x k samples per pixel; at least 4 x 4 for `antialiased`):
//! - a sample farther than the preset's coverage slack from every projected edge has one correct
//!   value, the reference's, give or take the preset's shading bound for its triangle;
//! - a sample within the slack of an edge may be covered by any triangle whose edge passes there,
//!   or by none where the edge is a silhouette: its interval spans those candidates' reference
//!   shading at the sample (each triangle's exact shading on the sample's ray) and the
//!   background;
//! - `f32` and `gpu`: the pixel is the box filter of its samples, so its interval is the mean of
//!   their intervals;
//! - `antialiased`: an edge pixel may be any blend of what lies in and around it (MSAA sample
//!   patterns, wider filters), and a supersampled interior pixel any average over it, so its
//!   interval is the hull of the intervals of the samples in the pixel and in the ring of samples
//!   around it;
//! - then widened by the output format's quantisation (half a code of an 8-bit PNG, in its
//!   encoding; f32 rounding for EXR and PFM) and, for 8-bit and 16-bit PNGs, clamped to [0, 1]
//!   as encoding clamps.
//!
//! The shading bound of `f32` is the one the project's own f32 rasterizer is held to
//! ([`crate::tolerance::fast_eval_abs`] and the Gouraud and Phong interpolation terms); `gpu`
//! adds [`crate::tolerance::CHECK_GPU_SHADING_CODES`] codes for GPU transcendental functions and
//! interpolator precision. The coverage slack of `f32` is the fast path's, snapping to 1/256 px
//! plus the f32 vertex transform, except on edges whose endpoints project exactly onto the
//! 1/256 px lattice, where a rasterizer with 8 subpixel bits (or exact arithmetic) decides
//! exactly as the reference: the top-left rule is checked there. `gpu` allows 2^-8 px on every
//! edge, as dEQP does for rasterizers with 8 subpixel bits.
//!
//! **The `student` preset** is the grading rule of `grade image` (a per-pixel threshold of a
//! correct f32 renderer's rounding, one pixel of edge tolerance; see [`crate::grade::image`]).

use crate::compare::{self, DiffOptions};
use crate::grade::image::ImageThresholds;
use crate::image_io::Image;
use crate::reference::camera::ViewCamera;
use crate::reference::clip::{ClipVertex, clip_polygon};
use crate::reference::render::{RenderOptions, grid_side, render, sample_hits};
use crate::reference::shading::{Surface, effective_mode};
use crate::reference::{Deviations, Lighting};
use crate::scene::{Encoding, Light, Scene, Shading};
use crate::tolerance as tol;
use glam::{DVec2, DVec3};
use std::collections::HashMap;

/// What "correct" means for a kind of renderer (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// A correct single-precision rasterizer or ray caster with the exact coverage rule.
    F32,
    /// A GPU: coverage may differ within 2^-8 px of an edge, shading by a few codes.
    Gpu,
    /// Antialiased output (MSAA, supersampling, wider filters): edge pixels between the
    /// reference's sub-pixel samples.
    Antialiased,
    /// The grading defaults of `grade image`.
    Student,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Preset::F32 => "f32",
            Preset::Gpu => "gpu",
            Preset::Antialiased => "antialiased",
            Preset::Student => "student",
        }
    }
}

/// How the renderer's image was stored: decides the quantisation the interval is widened by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Storage {
    /// 8-bit PNG codes in the scene's encoding.
    Png8,
    /// 16-bit PNG codes in the scene's encoding.
    Png16,
    /// f16 samples (an EXR of half floats).
    Half,
    /// f32 samples (EXR, PFM).
    Float,
}

impl Storage {
    /// Half a storage step at linear value `v` (the largest rounding of one stored channel), and
    /// whether storing clamps to [0, 1].
    fn quantum(self, encoding: Encoding, v: f64) -> (f64, bool) {
        match (self, encoding) {
            (Storage::Png8, Encoding::Linear) => (tol::DIFF_FAIL_LINEAR_PNG, true),
            (Storage::Png8, Encoding::Srgb) => (tol::DIFF_FAIL_SRGB_PNG, true),
            (Storage::Png16, Encoding::Linear) => (tol::CHECK_PNG16_LINEAR, true),
            (Storage::Png16, Encoding::Srgb) => (tol::CHECK_PNG16_SRGB, true),
            (Storage::Half, _) => (
                tol::CHECK_HALF_REL * v.abs().max(tol::CHECK_HALF_MIN_NORMAL),
                false,
            ),
            (Storage::Float, _) => (tol::U32 * v.abs().max(1.0) + tol::gamma(2, tol::U64), false),
        }
    }
}

/// Where a failing pixel lies, for the failure's identity and the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PixelClass {
    /// Every sample of the reference pixel is background.
    Background,
    /// Some sample lies within the coverage slack of an edge.
    Edge,
    /// Covered, away from every edge.
    Interior,
}

/// One pixel that failed, with what was allowed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PixelFailure {
    pub x: u32,
    pub y: u32,
    pub channel: usize,
    pub class: PixelClass,
    pub reference: f64,
    pub actual: f64,
    pub lo: f64,
    pub hi: f64,
    /// How far outside [lo, hi] the value is.
    pub excess: f64,
}

impl PixelFailure {
    /// "at (x, y), channel C: V where [LO, HI] is allowed (the reference R)".
    pub fn describe(&self) -> String {
        format!(
            "at ({}, {}), channel {}: {:.6} where [{:.6}, {:.6}] is allowed (the reference {:.6})",
            self.x,
            self.y,
            ["R", "G", "B"][self.channel],
            self.actual,
            self.lo,
            self.hi,
            self.reference
        )
    }
}

/// The verdict on one image.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Judgement {
    pub pass: bool,
    pub failed_pixels: usize,
    pub compared_pixels: usize,
    /// The first failing pixel in row order (the first failing channel of it).
    pub first: Option<PixelFailure>,
    /// The failing pixel farthest outside its interval.
    pub worst: Option<PixelFailure>,
    /// Failing pixels per class.
    pub classes: Vec<(PixelClass, usize)>,
    /// For the `student` preset: the grading rule's reasons.
    pub reasons: Vec<String>,
}

/// The reference's expectation for one scene under one preset, computed once and used to judge
/// any number of images (the renderer's, and its re-run).
pub struct Expectation {
    pub preset: Preset,
    pub width: u32,
    pub height: u32,
    /// The reference image at the scene's samples per pixel (what is shown beside the renderer's).
    pub reference: Image,
    /// Per pixel and channel, the allowed interval before quantisation.
    lo: Vec<[f64; 3]>,
    hi: Vec<[f64; 3]>,
    class: Vec<PixelClass>,
    encoding: Encoding,
    /// Relative rounding of an f32 box filter over the scene's samples
    /// ([`tol::check_filter_rel`]).
    filter_rel: f64,
}

/// Largest f32 shading error of triangle `t`'s samples, channel-wise (see the module docs);
/// infinite where no bound can be had (zero attenuation constant, degenerate normals).
fn shading_bound(
    scene: &Scene,
    cam: &ViewCamera,
    ti: usize,
    preset: Preset,
    enc: Encoding,
) -> [f64; 3] {
    let t = &scene.triangles[ti];
    let m = &scene.materials[t.material];
    let eye = scene.camera.eye;
    let far_v = t.p.iter().map(|p| (*p - eye).length()).fold(0.0, f64::max);
    let mut kappa: f64 = 1.0;
    let mut kd = DVec3::ZERO;
    let mut ks = DVec3::ZERO;
    for l in &scene.lights {
        let att = match *l {
            Light::Point {
                position,
                attenuation,
                ..
            } => {
                let d_min = crate::reference::point::closest_barycentric(t, position)
                    .map(|w| (t.p[0] * w[0] + t.p[1] * w[1] + t.p[2] * w[2] - position).length())
                    .unwrap_or(0.0);
                if d_min <= 0.0 {
                    return [f64::INFINITY; 3];
                }
                kappa = kappa.max(((position - eye).length() + far_v) / d_min);
                match attenuation {
                    // Every coefficient is >= 0, so the factor is at most 1 / kc.
                    Some([kc, ..]) if kc > 0.0 => 1.0 / kc,
                    Some(_) => return [f64::INFINITY; 3],
                    None => 1.0,
                }
            }
            Light::Directional { .. } => 1.0,
        };
        kd += l.intensity() * m.kd * att;
        ks += l.intensity() * m.ks * att;
    }
    // The interpolation terms, from the clipped raster polygon.
    let verts: Vec<ClipVertex> = (0..3)
        .map(|i| ClipVertex {
            view: cam.to_view(t.p[i]),
            bary: DVec3::ZERO,
        })
        .collect();
    let clipped = clip_polygon(cam, &verts);
    let mut mag: f64 = 0.0;
    let mut h_min = f64::INFINITY;
    let (mut w_lo, mut w_hi) = (f64::INFINITY, 0.0f64);
    let centre = DVec2::new(cam.width as f64, cam.height as f64) / 2.0;
    let half_diag = centre.length();
    let raster: Vec<DVec2> = clipped.iter().map(|v| cam.to_raster(v.view)).collect();
    for (v, r) in clipped.iter().zip(&raster) {
        mag = mag.max((*r - centre).length() + half_diag);
        let w = if cam.perspective { -v.view.z } else { 1.0 };
        w_lo = w_lo.min(w);
        w_hi = w_hi.max(w);
    }
    for i in 1..raster.len().saturating_sub(1) {
        let p = [raster[0], raster[i], raster[i + 1]];
        let area2 = (p[1] - p[0]).perp_dot(p[2] - p[0]).abs();
        for k in 0..3 {
            h_min = h_min.min(area2 / (p[(k + 2) % 3] - p[(k + 1) % 3]).length());
        }
    }
    let depth_ratio = if w_lo > 0.0 {
        w_hi / w_lo
    } else {
        f64::INFINITY
    };
    let bary = tol::fast_bary_abs(mag, h_min, depth_ratio);
    let face = t.face_normal().unwrap_or(DVec3::Z);
    let normals = t.n.map(|n| if n == DVec3::ZERO { face } else { n });
    let u = (normals[0] + normals[1] + normals[2]).normalize_or_zero();
    let n_min = normals.iter().map(|n| n.dot(u)).fold(1.0, f64::min);
    let gpu = if preset == Preset::Gpu {
        tol::CHECK_GPU_SHADING_CODES * tol::check_code_linear(enc)
    } else {
        0.0
    };
    // The model's own discontinuities at the points where flat and Gouraud shading evaluate
    // it: the specular gate [N.L > 0] and the two-sided flip at N.V = 0. Where N.L or N.V there
    // is within an f32 dot product's error of 0, a correct f32 renderer may fall on either side,
    // and its colour jumps by the gated specular term (at most att Ii Ks) or, for the flip, by
    // anything up to the whole value; the jump then spreads over the triangle by interpolation.
    let points: Vec<(DVec3, DVec3)> = match t.shading {
        Shading::Flat => match scene.render.flat_color {
            crate::scene::FlatColor::Centroid => vec![((t.p[0] + t.p[1] + t.p[2]) / 3.0, face)],
            crate::scene::FlatColor::ProvokingVertex => vec![(t.p[2], normals[2])],
        },
        Shading::Gouraud => (0..3).map(|i| (t.p[i], normals[i])).collect(),
        Shading::Phong => Vec::new(),
    };
    let dot_err = tol::fast_dot_abs(kappa);
    let mut jump = DVec3::ZERO;
    for &(p, n) in &points {
        let v = (eye - p).normalize_or_zero();
        if scene.render.two_sided && n.dot(v).abs() <= dot_err {
            jump = jump.max(m.ka * scene.ambient + kd + ks);
        }
        for l in &scene.lights {
            let (dir, att) = match *l {
                Light::Point {
                    position,
                    attenuation,
                    ..
                } => {
                    let att = match attenuation {
                        Some([kc, ..]) if kc > 0.0 => 1.0 / kc,
                        _ => 1.0,
                    };
                    ((position - p).normalize_or_zero(), att)
                }
                Light::Directional { direction, .. } => (-direction, 1.0),
            };
            if n.dot(dir).abs() <= dot_err {
                jump += l.intensity() * m.ks * att;
            }
        }
    }
    std::array::from_fn(|c| {
        let eval = tol::fast_eval_abs(kd[c], ks[c], m.n, kappa) + jump[c];
        let b = match t.shading {
            Shading::Flat => eval,
            Shading::Gouraud => {
                let range = m.ka[c] * scene.ambient[c] + kd[c] + ks[c];
                tol::fast_gouraud_abs(eval, bary, range)
            }
            Shading::Phong if n_min > tol::CHECK_PHONG_MIN_NORMAL => {
                tol::fast_phong_abs(eval, bary, kd[c], ks[c], m.n, n_min, kappa, depth_ratio)
            }
            Shading::Phong => f64::INFINITY,
        };
        if b.is_finite() { b + gpu } else { b }
    })
}

/// An edge in fine-grid raster space with its coverage slack (fine-grid px).
struct Edge {
    a: DVec2,
    b: DVec2,
    slack: f64,
    /// The slack the preset gives an edge of these endpoints off the lattice (fine-grid px).
    nominal: f64,
    triangle: usize,
    silhouette: bool,
}

fn on_lattice(p: DVec2) -> bool {
    let s = p * 256.0;
    s.x == s.x.round()
        && s.y == s.y.round()
        && s.abs().max_element() < tol::CHECK_LATTICE_MAX * 256.0
}

/// Distance from `q` to segment a-b.
fn segment_distance(q: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let l2 = d.length_squared();
    let t = if l2 > 0.0 {
        ((q - a).dot(d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t - q).length()
}

impl Expectation {
    /// The expectation for `scene` (the scene's own settings) under `preset`.
    pub fn new(scene: &Scene, preset: Preset) -> Expectation {
        let reference = render(scene, &RenderOptions::default());
        let (w, h) = (scene.camera.width, scene.camera.height);
        let encoding = scene.render.encoding;
        let n = (w * h) as usize;
        if preset == Preset::Student {
            return Expectation {
                preset,
                width: w,
                height: h,
                lo: Vec::new(),
                hi: Vec::new(),
                class: vec![PixelClass::Interior; n],
                reference,
                encoding,
                filter_rel: 0.0,
            };
        }
        let k_scene = grid_side(scene.render.samples_per_pixel).unwrap_or(1);
        let k = if preset == Preset::Antialiased {
            // A multiple of the scene's grid with at least 4 x 4 samples.
            k_scene * 4usize.div_ceil(k_scene as usize) as u32
        } else {
            k_scene
        };
        // The fine grid: the scene at k times the resolution, one sample per pixel, samples the
        // same positions as the k x k grid ((c + 0.5) / k in the scene's raster space).
        let mut fine_scene = scene.clone();
        fine_scene.camera.width = w * k;
        fine_scene.camera.height = h * k;
        fine_scene.render.samples_per_pixel = 1;
        let fine_opts = RenderOptions {
            spp: Some(1),
            ..Default::default()
        };
        let fine = render(&fine_scene, &fine_opts);
        let hits = sample_hits(&fine_scene, &fine_opts);
        let cam = ViewCamera::new(&fine_scene.camera);
        let bounds: Vec<[f64; 3]> = (0..scene.triangles.len())
            .map(|i| shading_bound(scene, &ViewCamera::new(&scene.camera), i, preset, encoding))
            .collect();

        // Edges of the clipped raster polygons, with their slack, and which are silhouettes: an
        // edge is interior only where exactly two triangles share it (by exact world endpoints)
        // and their third vertices project to opposite sides of it, so that the two cover the
        // neighbourhood of the edge between them; anything else (a lone edge, a fold, a vertex
        // behind the eye) may leave a sample near it uncovered.
        let mut shared: HashMap<[[u64; 3]; 2], Vec<DVec3>> = HashMap::new();
        let key = |a: DVec3, b: DVec3| {
            let (ka, kb) = (
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits),
            );
            if ka < kb { [ka, kb] } else { [kb, ka] }
        };
        for t in &scene.triangles {
            if t.face_normal().is_some() {
                for i in 0..3 {
                    shared
                        .entry(key(t.p[i], t.p[(i + 1) % 3]))
                        .or_default()
                        .push(t.p[(i + 2) % 3]);
                }
            }
        }
        let projects = |p: DVec3| {
            let v = cam.to_view(p);
            (-v.z >= cam.near).then(|| cam.to_raster(v))
        };
        let interior_edge = |a: DVec3, b: DVec3| -> bool {
            let Some(opposite) = shared.get(&key(a, b)) else {
                return false;
            };
            if opposite.len() != 2 {
                return false;
            }
            match (
                projects(a),
                projects(b),
                projects(opposite[0]),
                projects(opposite[1]),
            ) {
                (Some(ra), Some(rb), Some(o0), Some(o1)) => {
                    let side = |o: DVec2| (rb - ra).perp_dot(o - ra);
                    side(o0) * side(o1) < 0.0
                }
                _ => false,
            }
        };
        let kf = k as f64;
        let centre = DVec2::new(w as f64, h as f64) / 2.0;
        let half_diag = centre.length();
        let mut edges: Vec<Edge> = Vec::new();
        for (ti, t) in scene.triangles.iter().enumerate() {
            if t.face_normal().is_none() {
                continue;
            }
            let verts: Vec<ClipVertex> = (0..3)
                .map(|i| ClipVertex {
                    view: cam.to_view(t.p[i]),
                    bary: DVec3::new(
                        (i == 0) as u8 as f64,
                        (i == 1) as u8 as f64,
                        (i == 2) as u8 as f64,
                    ),
                })
                .collect();
            let clipped = clip_polygon(&cam, &verts);
            let n = clipped.len();
            for i in 0..n {
                let (va, vb) = (&clipped[i], &clipped[(i + 1) % n]);
                // In the scene's raster space (fine / k) for the slack and the lattice test.
                let a = cam.to_raster(va.view) / kf;
                let b = cam.to_raster(vb.view) / kf;
                // The source edge this clipped edge lies on (a vertex-pair edge keeps two
                // barycentrics at 0 and 1 between its ends), for the silhouette test.
                let on_source = (0..3).find(|&j| {
                    let z = (j + 2) % 3;
                    va.bary[z] == 0.0 && vb.bary[z] == 0.0
                });
                let silhouette = match on_source {
                    Some(j) => !interior_edge(t.p[j], t.p[(j + 1) % 3]),
                    None => true, // a near- or far-plane cut
                };
                let mag = (a - centre).length().max((b - centre).length()) + half_diag;
                let nominal = match preset {
                    Preset::F32 | Preset::Antialiased => tol::fast_coverage_slack_px(mag),
                    Preset::Gpu => {
                        tol::CHECK_GPU_COVERAGE_SLACK_PX + tol::FAST_VERTEX_RASTER_REL * mag
                    }
                    Preset::Student => unreachable!(),
                };
                let lattice = preset != Preset::Gpu && on_lattice(a) && on_lattice(b);
                let slack = if lattice { 0.0 } else { nominal };
                edges.push(Edge {
                    a: a * kf,
                    b: b * kf,
                    slack: slack * kf,
                    nominal: nominal * kf,
                    triangle: ti,
                    silhouette,
                });
            }
        }

        // Per fine sample: its interval and whether it is near an edge.
        let (fw, fh) = (w * k, h * k);
        let mut near: Vec<Vec<usize>> = vec![Vec::new(); (fw * fh) as usize];
        for (ei, e) in edges.iter().enumerate() {
            if e.slack <= 0.0 {
                continue;
            }
            let lo = e.a.min(e.b) - DVec2::splat(e.slack + 1.0);
            let hi = e.a.max(e.b) + DVec2::splat(e.slack + 1.0);
            let x0 = lo.x.floor().max(0.0) as u32;
            let y0 = lo.y.floor().max(0.0) as u32;
            let x1 = (hi.x.ceil().min(fw as f64 - 1.0)).max(0.0) as u32;
            let y1 = (hi.y.ceil().min(fh as f64 - 1.0)).max(0.0) as u32;
            if lo.x > fw as f64 || lo.y > fh as f64 || hi.x < 0.0 || hi.y < 0.0 {
                continue;
            }
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    if segment_distance(q, e.a, e.b) <= e.slack {
                        near[(y * fw + x) as usize].push(ei);
                    }
                }
            }
        }
        let lighting = Lighting::new(scene, Deviations::NONE);
        let surfaces: Vec<Option<Surface>> = scene
            .triangles
            .iter()
            .map(|t| {
                Surface::new(
                    t,
                    effective_mode(t, None, Deviations::NONE),
                    scene.render.flat_color,
                    &lighting,
                    &scene.materials,
                )
            })
            .collect();
        let clamp = scene.render.clamp;
        let background = scene.render.background;
        // The slack of a line where two surfaces cross (never on the lattice), fine-grid px.
        let crossing_slack = edges.iter().map(|e| e.nominal).fold(0.0, f64::max);
        // Each triangle's fine raster bounding box, for the depth-tie search.
        let mut boxes: Vec<Option<(DVec2, DVec2)>> = vec![None; scene.triangles.len()];
        for e in &edges {
            let b = boxes[e.triangle].get_or_insert((e.a, e.a));
            b.0 = b.0.min(e.a.min(e.b));
            b.1 = b.1.max(e.a.max(e.b));
        }
        // The triangle `t`'s shading and view depth where the ray (o, d) meets its plane, with
        // the barycentrics there (clamped to the triangle by `closest_barycentric`), or None.
        let on_ray = |ti: usize, o: DVec3, d: DVec3| -> Option<(DVec3, f64, [f64; 3])> {
            let t = &scene.triangles[ti];
            let s = surfaces[ti].as_ref()?;
            let nrm = t.cross();
            let denom = nrm.dot(d);
            if denom == 0.0 {
                return None;
            }
            // The ray's direction has unit view depth (`ViewCamera::ray`): its parameter is
            // the view depth.
            let depth = nrm.dot(t.p[0] - o) / denom;
            let p = o + d * depth;
            let w = crate::reference::point::closest_barycentric(t, p)?;
            let value = s.shade(DVec3::from_array(w), &lighting, &scene.materials);
            let value = if clamp {
                value.clamp(DVec3::ZERO, DVec3::ONE)
            } else {
                value
            };
            Some((value, depth, w))
        };
        let sample_interval = |i: usize| -> ([f64; 3], [f64; 3], bool) {
            let v = fine.pixels[i];
            let own = hits.values[i]
                .map(|h| bounds[h.triangle])
                .unwrap_or([0.0; 3]);
            let mut lo = [0.0; 3];
            let mut hi = [0.0; 3];
            for c in 0..3 {
                lo[c] = v[c] - own[c];
                hi[c] = v[c] + own[c];
            }
            let (x, y) = ((i as u32 % fw) as f64 + 0.5, (i as u32 / fw) as f64 + 0.5);
            let q = DVec2::new(x, y);
            let widen = |value: DVec3, b: [f64; 3], lo: &mut [f64; 3], hi: &mut [f64; 3]| {
                for c in 0..3 {
                    lo[c] = lo[c].min(value[c] - b[c]);
                    hi[c] = hi[c].max(value[c] + b[c]);
                }
            };
            let mut special = !near[i].is_empty();
            let (o, d) = cam.ray(q);
            // Depth ties: another triangle covering the sample at (nearly) the winner's depth,
            // where two surfaces interpenetrate or a BSP split runs, may win in a correct f32
            // renderer.
            let behind_silhouette = near[i].iter().any(|&ei| edges[ei].silhouette);
            if let Some(h) = hits.values[i] {
                let tie = tol::CHECK_DEPTH_TIE_REL * h.depth.abs();
                // Where two surfaces cross, the line of equal depth is an edge of the visible
                // image: snapping moves it like any edge, by up to the coverage slack. Its
                // distance from the sample is the depth difference over that difference's
                // gradient (both planes meet the neighbouring samples' rays too).
                let depth_at = |ti: usize, dq: DVec2| {
                    let (o2, d2) = cam.ray(q + dq);
                    on_ray(ti, o2, d2).map(|r| r.1)
                };
                for (ti, b) in boxes.iter().enumerate() {
                    let Some((bl, bh)) = b else { continue };
                    if ti == h.triangle || q.x < bl.x || q.y < bl.y || q.x > bh.x || q.y > bh.y {
                        continue;
                    }
                    let Some((value, depth, w)) = on_ray(ti, o, d) else {
                        continue;
                    };
                    if !w.iter().all(|&x| x > 0.0) {
                        continue;
                    }
                    let delta = depth - h.depth;
                    let crossing = |dq: DVec2| -> Option<f64> {
                        Some(depth_at(ti, dq)? - depth_at(h.triangle, dq)? - delta)
                    };
                    let near_crossing = match (crossing(DVec2::X), crossing(DVec2::Y)) {
                        (Some(gx), Some(gy)) => {
                            let g = DVec2::new(gx, gy).length();
                            g > 0.0 && delta.abs() / g <= crossing_slack
                        }
                        _ => false,
                    };
                    // Beside a silhouette edge, whatever lies behind the edge's triangle shows
                    // where a correct renderer leaves the sample uncovered by it.
                    if delta.abs() <= tie || near_crossing || behind_silhouette {
                        widen(value, bounds[ti], &mut lo, &mut hi);
                        special = true;
                    }
                }
            }
            for &ei in &near[i] {
                let e = &edges[ei];
                if e.silhouette {
                    widen(background, [0.0; 3], &mut lo, &mut hi);
                }
                // The triangle's shading where the sample's ray meets its plane (barycentrics
                // clamped to the triangle: the sample is within the slack of its edge).
                if let Some((value, _, _)) = on_ray(e.triangle, o, d) {
                    widen(value, bounds[e.triangle], &mut lo, &mut hi);
                }
            }
            (lo, hi, special)
        };
        let samples: Vec<([f64; 3], [f64; 3], bool)> =
            (0..(fw * fh) as usize).map(sample_interval).collect();

        let mut lo = vec![[0.0; 3]; n];
        let mut hi = vec![[0.0; 3]; n];
        let mut class = vec![PixelClass::Interior; n];
        let ring = if preset == Preset::Antialiased {
            1i64
        } else {
            0
        };
        for py in 0..h {
            for px in 0..w {
                let pi = (py * w + px) as usize;
                let mut any_near = false;
                let mut any_covered = false;
                let (mut l, mut u) = ([0.0; 3], [0.0; 3]);
                let (mut hl, mut hu) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for j in -ring..(k as i64 + ring) {
                    for i in -ring..(k as i64 + ring) {
                        let (fx, fy) = (px as i64 * k as i64 + i, py as i64 * k as i64 + j);
                        if fx < 0 || fy < 0 || fx >= fw as i64 || fy >= fh as i64 {
                            continue;
                        }
                        let fi = (fy as u32 * fw + fx as u32) as usize;
                        let (sl, su, sn) = samples[fi];
                        let inside = (0..k as i64).contains(&i) && (0..k as i64).contains(&j);
                        if inside {
                            any_near |= sn;
                            any_covered |= hits.values[fi].is_some();
                            for c in 0..3 {
                                l[c] += sl[c];
                                u[c] += su[c];
                            }
                        }
                        for c in 0..3 {
                            hl[c] = hl[c].min(sl[c]);
                            hu[c] = hu[c].max(su[c]);
                        }
                    }
                }
                let kk = (k * k) as f64;
                if preset == Preset::Antialiased {
                    lo[pi] = hl;
                    hi[pi] = hu;
                } else {
                    lo[pi] = l.map(|x| x / kk);
                    hi[pi] = u.map(|x| x / kk);
                }
                class[pi] = if any_near {
                    PixelClass::Edge
                } else if any_covered {
                    PixelClass::Interior
                } else {
                    PixelClass::Background
                };
            }
        }
        Expectation {
            preset,
            width: w,
            height: h,
            reference,
            lo,
            hi,
            class,
            encoding,
            filter_rel: tol::check_filter_rel(scene.render.samples_per_pixel),
        }
    }

    /// The class of pixel (x, y).
    pub fn class(&self, x: u32, y: u32) -> PixelClass {
        self.class[(y * self.width + x) as usize]
    }

    /// Judges `image` (decoded to linear), stored as `storage`. The image must have the scene's
    /// size (the caller reports a wrong size as its own verdict).
    pub fn judge(&self, image: &Image, storage: Storage) -> Judgement {
        if self.preset == Preset::Student {
            return self.judge_student(image);
        }
        let mut failed = 0;
        let mut first: Option<PixelFailure> = None;
        let mut worst: Option<PixelFailure> = None;
        let mut classes: HashMap<PixelClass, usize> = HashMap::new();
        for (i, p) in image.pixels.iter().enumerate() {
            let (x, y) = (i as u32 % self.width, i as u32 / self.width);
            let mut fail: Option<PixelFailure> = None;
            for (c, &v) in p.iter().take(3).enumerate() {
                let (ql, clamps) = storage.quantum(self.encoding, self.lo[i][c]);
                let (qh, _) = storage.quantum(self.encoding, self.hi[i][c]);
                // The renderer's own f32 box filter rounds its mean of samples too.
                let f = self.filter_rel * self.lo[i][c].abs().max(self.hi[i][c].abs());
                let (mut lo, mut hi) = (self.lo[i][c] - ql - f, self.hi[i][c] + qh + f);
                if clamps {
                    // Encoding clamps to [0, 1]: a value beyond either end is stored as the end.
                    lo = lo.clamp(0.0, 1.0);
                    hi = hi.clamp(0.0, 1.0);
                }
                let excess = if v.is_nan() {
                    f64::INFINITY
                } else if v < lo {
                    lo - v
                } else if v > hi {
                    v - hi
                } else {
                    continue;
                };
                if fail.as_ref().is_none_or(|f| excess > f.excess) {
                    fail = Some(PixelFailure {
                        x,
                        y,
                        channel: c,
                        class: self.class[i],
                        reference: self.reference.pixels[i][c],
                        actual: v,
                        lo,
                        hi,
                        excess,
                    });
                }
            }
            if let Some(f) = fail {
                failed += 1;
                *classes.entry(f.class).or_default() += 1;
                if worst.as_ref().is_none_or(|w| f.excess > w.excess) {
                    worst = Some(f.clone());
                }
                if first.is_none() {
                    first = Some(f);
                }
            }
        }
        let mut classes: Vec<(PixelClass, usize)> = classes.into_iter().collect();
        classes.sort();
        Judgement {
            pass: failed == 0,
            failed_pixels: failed,
            compared_pixels: image.pixels.len(),
            first,
            worst,
            classes,
            reasons: Vec::new(),
        }
    }

    fn judge_student(&self, image: &Image) -> Judgement {
        let opts: DiffOptions = ImageThresholds::default().diff_options(self.encoding);
        // Alpha is not part of the contract (many renderers write 1 or leave it unset): the
        // image is compared with the reference's coverage in its alpha.
        let mut image = image.clone();
        for (p, r) in image.pixels.iter_mut().zip(&self.reference.pixels) {
            p[3] = r[3];
        }
        let image = &image;
        let report = match compare::diff(&self.reference, image, &opts) {
            Ok(r) => r,
            Err(e) => {
                return Judgement {
                    pass: false,
                    failed_pixels: image.pixels.len(),
                    compared_pixels: image.pixels.len(),
                    first: None,
                    worst: None,
                    classes: Vec::new(),
                    reasons: vec![e.to_string()],
                };
            }
        };
        let m = &report.max;
        let worst = (!report.pass).then(|| {
            let r = self.reference.get(m.x, m.y)[m.channel.min(2)];
            let a = image.get(m.x, m.y)[m.channel.min(2)];
            PixelFailure {
                x: m.x,
                y: m.y,
                channel: m.channel.min(2),
                class: self.class(m.x, m.y),
                reference: r,
                actual: a,
                lo: r - report.fail,
                hi: r + report.fail,
                excess: (a - r).abs() - report.fail,
            }
        });
        Judgement {
            pass: report.pass,
            failed_pixels: report.failed_pixels,
            compared_pixels: report.considered_pixels,
            first: worst.clone(),
            worst,
            classes: Vec::new(),
            reasons: report.reasons.clone(),
        }
    }
}
