//! The f64 reference renderer: exact coverage, z-buffer (or painter's order), supersampling,
//! flat / Gouraud / Phong shading, in that order of trust.
//!
//! Pipeline, per scene triangle (objects in file order, triangles in file order):
//! 1. world -> view space ([`super::camera`]), clipping against near / far / guard band
//!    ([`super::clip`]), projection to raster space (y down), fan triangulation of the clipped
//!    polygon;
//! 2. per sample position, exact coverage with the top-left rule ([`super::coverage`]);
//! 3. per covered sample, the *source* triangle is intersected with the sample's view ray
//!    (Moller-Trumbore in world space): that gives the view depth for the z-test and the
//!    perspective-correct barycentric coordinates for shading. This is the exact meaning of
//!    "barycentrics weighted by 1/w", computed without a detour through the clipped polygon, so a
//!    sample shades identically whichever clipped piece or BSP fragment covers it. Only if the
//!    ray is parallel to the plane (det = 0, a triangle seen exactly edge-on that still covers a
//!    sample by rounding) are the weights taken from the raster triangle with 1/w weighting.
//!    Barycentrics are clamped to >= 0 and renormalised to sum 1 (they are inside in exact
//!    arithmetic; this only removes round-off so Gouraud colours stay within their vertices').
//! 4. z-buffer: strictly nearer wins, so an exact tie keeps the first drawn (GL_LESS);
//! 5. after all triangles, the winning sample of each position is shaded ([`super::shading`]);
//! 6. a pixel is the box filter of its k x k samples: colour = (the sum of the covered samples'
//!    colours, plus the background once per uncovered sample) / k^2, alpha = covered samples /
//!    k^2. The colour is therefore already composited over the background (not premultiplied).
//!
//! Samples: pixel (x, y) has a k x k stratified grid with k^2 = samples_per_pixel; sample
//! (i, j) of pixel (x, y) sits at the centre of its stratum, ((c + 0.5) / k, (r + 0.5) / k) with
//! c = k x + i, r = k y + j (no jitter: the oracle is deterministic). For k = 1 that is the
//! pixel centre (x + 0.5, y + 0.5).
//!
//! Parallelism: the image is cut into strips of rows, each rendered independently (rayon) with
//! every triangle that overlaps it, in draw order. A sample's value depends only on the ordered
//! triangle list, never on the strip cut or the thread count, so the image is bit-identical for
//! any `RAYON_NUM_THREADS`.
//!
//! Deviations implemented here (docs/mistakes.md): `affine_interpolation` (screen-space
//! barycentrics for positions, normals and colours; depth stays correct, as a z-buffer's does),
//! `pixel_corner_sampling` (the whole sample grid shifted by (-0.5, -0.5) px, so with k = 1 the
//! sample of pixel (x, y) is (x, y)), `y_flipped` (the finished image upside down), and, through
//! [`super::shading`], `flipped_normals`, `unnormalized_normals` and `shading_*`. The
//! illumination-level ones are applied inside [`Lighting`]; the encoding-level ones
//! (`srgb_missing`, `srgb_twice`) belong to whoever encodes the PNG.
//!
//! BSP visibility (`visibility = "bsp"`) is drawn by [`render_painter`] from the fragments of
//! the scene's BSP tree in back-to-front order from the camera ([`super::bsp::painter_fragments`]).

use super::camera::ViewCamera;
use super::clip::{ClipVertex, clip_polygon};
use super::coverage::RasterTriangle;
use super::deviation::{Deviation, Deviations};
use super::illumination::Lighting;
use super::shading::{Surface, effective_mode};
use crate::image_io::Image;
use crate::scene::{MAX_SAMPLES_PER_PIXEL, Scene, Shading, Visibility};
use glam::{DVec2, DVec3};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::time::{Duration, Instant};

/// How to render a scene: overrides of its `[render]` settings, deliberate mistakes, progress.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderOptions {
    /// Overrides every object's shading mode (CLI `--shading`).
    pub shading: Option<Shading>,
    /// Overrides `[render].visibility` (CLI `--visibility`).
    pub visibility: Option<Visibility>,
    /// Overrides `samples_per_pixel`: a square number k*k in 1..=[`MAX_SAMPLES_PER_PIXEL`].
    pub spp: Option<u32>,
    /// Deliberate mistakes (for the grader).
    pub deviations: Deviations,
    /// Show a progress bar on stderr once rendering has taken more than a second (hidden when
    /// stderr is not a terminal).
    pub progress: bool,
}

/// k for samples_per_pixel = k*k, or `None` when `spp` is not a square in
/// 1..=[`MAX_SAMPLES_PER_PIXEL`].
pub fn grid_side(spp: u32) -> Option<u32> {
    if spp == 0 || spp > MAX_SAMPLES_PER_PIXEL {
        return None;
    }
    let k = (spp as f64).sqrt().round() as u32;
    (k * k == spp).then_some(k)
}

/// The visibility mode in force: the option, else the scene's.
pub fn effective_visibility(scene: &Scene, opts: &RenderOptions) -> Visibility {
    opts.visibility.unwrap_or(scene.render.visibility)
}

/// The samples per pixel in force: the option, else the scene's.
pub fn effective_spp(scene: &Scene, opts: &RenderOptions) -> u32 {
    opts.spp.unwrap_or(scene.render.samples_per_pixel)
}

/// Position along one raster axis of sample index `c` (c = k * pixel + stratum): the centre of
/// its stratum, (c + 0.5) / k, or for `pixel_corner_sampling` the grid shifted by half a pixel,
/// (c + 0.5 - k / 2) / k (= c for k = 1).
#[inline]
pub fn sample_position(c: u32, k: u32, corner: bool) -> f64 {
    let kf = k as f64;
    let offset = if corner { 0.5 - 0.5 * kf } else { 0.5 };
    (c as f64 + offset) / kf
}

/// Renders `scene` in linear RGB with alpha = coverage fraction (see the module docs).
///
/// # Panics
/// If `opts.spp` is given and is not a square number in 1..=[`MAX_SAMPLES_PER_PIXEL`] (the CLI
/// checks it first; scenes are checked by the loader).
pub fn render(scene: &Scene, opts: &RenderOptions) -> Image {
    if effective_visibility(scene, opts) == Visibility::Bsp {
        return render_painter(scene, opts, &super::bsp::painter_fragments(scene));
    }
    let setup = Setup::new(scene, opts, true);
    let polys = scene
        .triangles
        .iter()
        .enumerate()
        .map(|(i, t)| (Poly::Triangle(t.p), i));
    setup.image(polys, opts.progress)
}

/// Draws `fragments` in the given order with **no depth test** (later overwrites earlier): the
/// painter's algorithm, for BSP visibility. Each fragment is a convex planar polygon of world
/// positions (at least 3, in order around it) lying on the scene triangle whose index in
/// [`Scene::triangles`] it carries; every sample it covers is shaded with that *source*
/// triangle's attributes, exactly as [`render`] shades it, so a split fragment shades
/// bit-identically to the unsplit triangle. Coverage, clipping, supersampling, shading modes and
/// deviations are as in [`render`]; the scene's visibility setting is not consulted.
///
/// # Panics
/// If a fragment's source index is out of range for `scene.triangles` (a caller bug), or as
/// [`render`] for `opts.spp`.
pub fn render_painter(
    scene: &Scene,
    opts: &RenderOptions,
    fragments: &[(Vec<DVec3>, usize)],
) -> Image {
    let setup = Setup::new(scene, opts, false);
    let polys = fragments.iter().map(|(ps, src)| {
        assert!(
            *src < scene.triangles.len(),
            "fragment source {src} out of range"
        );
        (Poly::Fragment(ps), *src)
    });
    setup.image(polys, opts.progress)
}

/// The sample grid of a render, row-major: `width * k` columns by `height * k` rows.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleGrid<T> {
    pub k: u32,
    pub columns: u32,
    pub rows: u32,
    pub values: Vec<T>,
}

impl<T: Copy> SampleGrid<T> {
    /// The value at sample column `c`, row `r`.
    pub fn get(&self, c: u32, r: u32) -> T {
        self.values[r as usize * self.columns as usize + c as usize]
    }
}

/// The surface that won a sample: what the renderer shades there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index into [`Scene::triangles`].
    pub triangle: usize,
    /// Barycentric weights of the triangle's vertices at the sample (perspective-correct, or
    /// screen-space under `affine_interpolation`).
    pub bary: DVec3,
    /// View depth of the visible point.
    pub depth: f64,
}

/// The visible surface at every sample, as [`render`] (z-buffer) finds it before shading.
pub fn sample_hits(scene: &Scene, opts: &RenderOptions) -> SampleGrid<Option<Hit>> {
    let setup = Setup::new(scene, opts, true);
    let polys = scene
        .triangles
        .iter()
        .enumerate()
        .map(|(i, t)| (Poly::Triangle(t.p), i));
    let fans = setup.fans(polys);
    let strips = setup.strips(&fans);
    let values = strips
        .into_par_iter()
        .flat_map_iter(|s| {
            let buf = setup.raster_strip(&fans, &s);
            buf.owner
                .into_iter()
                .zip(buf.bary)
                .zip(buf.depth)
                .map(|((o, bary), depth)| {
                    (o != NONE).then(|| Hit {
                        triangle: fans_source(&fans, o),
                        bary,
                        depth,
                    })
                })
                .collect::<Vec<_>>()
        })
        .collect();
    setup.grid(values)
}

/// For every sample, how many raster triangles cover it, ignoring depth: the count a tiling
/// must make exactly 1 (pieces of one clipped triangle count separately; they tile too).
pub fn coverage_counts(scene: &Scene, opts: &RenderOptions) -> SampleGrid<u32> {
    let setup = Setup::new(scene, opts, true);
    let polys = scene
        .triangles
        .iter()
        .enumerate()
        .map(|(i, t)| (Poly::Triangle(t.p), i));
    let fans = setup.fans(polys);
    let mut values = vec![0u32; setup.columns as usize * setup.rows as usize];
    for f in &fans {
        for r in f.rows.0..=f.rows.1 {
            let sy = sample_position(r, setup.k, setup.corner);
            for c in f.cols.0..=f.cols.1 {
                let sx = sample_position(c, setup.k, setup.corner);
                if f.tri.covers(DVec2::new(sx, sy)) {
                    values[r as usize * setup.columns as usize + c as usize] += 1;
                }
            }
        }
    }
    setup.grid(values)
}

const NONE: u32 = u32::MAX;

/// Rows of pixels per strip (fewer when a row of samples is very wide, to bound memory).
const STRIP_ROWS: u32 = 8;
/// Target sample count of one strip's buffers (~36 bytes each).
const STRIP_SAMPLES: u64 = 1 << 20;

enum Poly<'a> {
    Triangle([DVec3; 3]),
    Fragment(&'a [DVec3]),
}

/// One raster triangle of a clipped polygon, with what interpolation needs.
struct Fan {
    tri: RasterTriangle,
    /// Homogeneous W of each vertex (view depth, or 1 for orthographic).
    w: [f64; 3],
    /// View depth of each vertex.
    d: [f64; 3],
    /// Barycentric coordinates of each vertex in the source triangle.
    b: [DVec3; 3],
    source: u32,
    /// Inclusive sample column and row ranges to test.
    cols: (u32, u32),
    rows: (u32, u32),
}

fn fans_source(fans: &[Fan], i: u32) -> usize {
    fans[i as usize].source as usize
}

struct Strip {
    /// Sample rows [r0, r1).
    r0: u32,
    r1: u32,
    /// Indices into the fan list, in draw order.
    fans: Vec<u32>,
}

struct StripBuffers {
    depth: Vec<f64>,
    owner: Vec<u32>,
    bary: Vec<DVec3>,
}

struct Setup<'a> {
    scene: &'a Scene,
    cam: ViewCamera,
    lighting: Lighting<'a>,
    surfaces: Vec<Option<Surface>>,
    k: u32,
    columns: u32,
    rows: u32,
    corner: bool,
    affine: bool,
    depth_test: bool,
}

impl<'a> Setup<'a> {
    fn new(scene: &'a Scene, opts: &RenderOptions, depth_test: bool) -> Self {
        let spp = effective_spp(scene, opts);
        let k = grid_side(spp).unwrap_or_else(|| {
            panic!("samples per pixel must be a square in 1..={MAX_SAMPLES_PER_PIXEL}, got {spp}")
        });
        let dev = opts.deviations;
        let lighting = Lighting::new(scene, dev);
        let surfaces = scene
            .triangles
            .par_iter()
            .map(|t| {
                let mode = effective_mode(t, opts.shading, dev);
                Surface::new(
                    t,
                    mode,
                    scene.render.flat_color,
                    &lighting,
                    &scene.materials,
                )
            })
            .collect();
        let cam = ViewCamera::new(&scene.camera);
        Setup {
            scene,
            cam,
            lighting,
            surfaces,
            k,
            columns: cam.width * k,
            rows: cam.height * k,
            corner: dev.has(Deviation::PixelCornerSampling),
            affine: dev.has(Deviation::AffineInterpolation),
            depth_test,
        }
    }

    fn grid<T>(&self, values: Vec<T>) -> SampleGrid<T> {
        SampleGrid {
            k: self.k,
            columns: self.columns,
            rows: self.rows,
            values,
        }
    }

    /// Clips, projects and triangulates every polygon, keeping draw order.
    fn fans<'p>(&self, polys: impl Iterator<Item = (Poly<'p>, usize)>) -> Vec<Fan> {
        let polys: Vec<(Poly, usize)> = polys.collect();
        polys
            .par_iter()
            .map(|(poly, src)| self.poly_fans(poly, *src))
            .collect::<Vec<_>>()
            .into_iter()
            .flatten()
            .collect()
    }

    fn poly_fans(&self, poly: &Poly, src: usize) -> Vec<Fan> {
        let Some(surface) = &self.surfaces[src] else {
            return Vec::new(); // zero-area source: no normal, draws nothing
        };
        let verts: Vec<ClipVertex> = match poly {
            Poly::Triangle(p) => vec![
                ClipVertex {
                    view: self.cam.to_view(p[0]),
                    bary: DVec3::X,
                },
                ClipVertex {
                    view: self.cam.to_view(p[1]),
                    bary: DVec3::Y,
                },
                ClipVertex {
                    view: self.cam.to_view(p[2]),
                    bary: DVec3::Z,
                },
            ],
            Poly::Fragment(ps) => ps
                .iter()
                .map(|&q| ClipVertex {
                    view: self.cam.to_view(q),
                    bary: barycentric_on_plane(&surface.p, q),
                })
                .collect(),
        };
        if verts.len() < 3 {
            return Vec::new();
        }
        let clipped = clip_polygon(&self.cam, &verts);
        let raster: Vec<(DVec2, f64, f64)> = clipped
            .iter()
            .map(|v| {
                let d = -v.view.z;
                let w = if self.cam.perspective { d } else { 1.0 };
                (self.cam.to_raster(v.view), w, d)
            })
            .collect();
        let mut out = Vec::new();
        for i in 1..clipped.len().saturating_sub(1) {
            let idx = [0, i, i + 1];
            let tri = RasterTriangle::new(idx.map(|j| raster[j].0));
            if tri.is_degenerate() {
                continue;
            }
            let Some((cols, rows)) = self.sample_ranges(&tri) else {
                continue;
            };
            out.push(Fan {
                tri,
                w: idx.map(|j| raster[j].1),
                d: idx.map(|j| raster[j].2),
                b: idx.map(|j| clipped[j].bary),
                source: src as u32,
                cols,
                rows,
            });
        }
        out
    }

    /// Inclusive sample index ranges that can hold covered samples (conservative by one sample;
    /// the exact test decides), or `None` when the triangle misses the image.
    fn sample_ranges(&self, tri: &RasterTriangle) -> Option<((u32, u32), (u32, u32))> {
        let (lo, hi) = tri.bounds();
        let kf = self.k as f64;
        let offset = if self.corner { 0.5 - 0.5 * kf } else { 0.5 };
        let range = |lo: f64, hi: f64, n: u32| -> Option<(u32, u32)> {
            let a = (lo * kf - offset).floor() - 1.0;
            let b = (hi * kf - offset).ceil() + 1.0;
            if b < 0.0 || a > (n - 1) as f64 {
                return None;
            }
            Some((a.max(0.0) as u32, b.min((n - 1) as f64) as u32))
        };
        Some((
            range(lo.x, hi.x, self.columns)?,
            range(lo.y, hi.y, self.rows)?,
        ))
    }

    /// Cuts the sample rows into strips and lists, for each, the fans overlapping it.
    fn strips(&self, fans: &[Fan]) -> Vec<Strip> {
        let row_samples = self.columns as u64 * self.k as u64;
        let pixel_rows = (STRIP_SAMPLES / row_samples.max(1)).clamp(1, STRIP_ROWS as u64) as u32;
        let strip_rows = pixel_rows * self.k;
        let n = self.rows.div_ceil(strip_rows);
        let mut strips: Vec<Strip> = (0..n)
            .map(|s| Strip {
                r0: s * strip_rows,
                r1: ((s + 1) * strip_rows).min(self.rows),
                fans: Vec::new(),
            })
            .collect();
        for (i, f) in fans.iter().enumerate() {
            for s in
                &mut strips[(f.rows.0 / strip_rows) as usize..=(f.rows.1 / strip_rows) as usize]
            {
                s.fans.push(i as u32);
            }
        }
        strips
    }

    /// Coverage and visibility for one strip: the winning fan, barycentrics and depth per sample.
    fn raster_strip(&self, fans: &[Fan], strip: &Strip) -> StripBuffers {
        let n = (strip.r1 - strip.r0) as usize * self.columns as usize;
        let mut buf = StripBuffers {
            depth: vec![f64::INFINITY; n],
            owner: vec![NONE; n],
            bary: vec![DVec3::ZERO; n],
        };
        for &fi in &strip.fans {
            let f = &fans[fi as usize];
            let surface = self.surfaces[f.source as usize]
                .as_ref()
                .expect("fans exist only for surfaces");
            for r in f.rows.0.max(strip.r0)..=f.rows.1.min(strip.r1 - 1) {
                let sy = sample_position(r, self.k, self.corner);
                let row = (r - strip.r0) as usize * self.columns as usize;
                for c in f.cols.0..=f.cols.1 {
                    let p = DVec2::new(sample_position(c, self.k, self.corner), sy);
                    if !f.tri.covers(p) {
                        continue;
                    }
                    let (depth, bary) = self.hit(f, surface, p);
                    let i = row + c as usize;
                    // GL_LESS: only strictly nearer replaces (depth is never NaN).
                    if self.depth_test && depth >= buf.depth[i] {
                        continue;
                    }
                    buf.depth[i] = depth;
                    buf.owner[i] = fi;
                    buf.bary[i] = bary;
                }
            }
        }
        buf
    }

    /// View depth and barycentric coordinates (in the source triangle) of covered sample `p`.
    #[inline]
    fn hit(&self, f: &Fan, s: &Surface, p: DVec2) -> (f64, DVec3) {
        let ray = self.cam.ray(p);
        let exact = moller_trumbore(&s.p, ray);
        let lambda = || f.tri.screen_weights(p).map(|l| l.max(0.0));
        let from_raster = || {
            let l = lambda();
            let q = [l[0] / f.w[0], l[1] / f.w[1], l[2] / f.w[2]];
            let sum = q[0] + q[1] + q[2];
            if !(sum > 0.0 && sum.is_finite()) {
                let b = (f.b[0] + f.b[1] + f.b[2]) / 3.0;
                return ((f.d[0] + f.d[1] + f.d[2]) / 3.0, b);
            }
            let b = (f.b[0] * q[0] + f.b[1] * q[1] + f.b[2] * q[2]) / sum;
            let depth = if self.cam.perspective {
                1.0 / sum
            } else {
                f.d[0] * l[0] + f.d[1] * l[1] + f.d[2] * l[2]
            };
            (depth, b)
        };
        let (depth, bary) = match exact {
            Some(hit) => hit,
            None => from_raster(),
        };
        let bary = if self.affine {
            let l = lambda();
            f.b[0] * l[0] + f.b[1] * l[1] + f.b[2] * l[2]
        } else {
            bary
        };
        (depth, normalize_weights(bary))
    }

    /// Renders the polygons in order (z-tested or painter's) into the final image.
    fn image<'p>(&self, polys: impl Iterator<Item = (Poly<'p>, usize)>, progress: bool) -> Image {
        let fans = self.fans(polys);
        let strips = self.strips(&fans);
        let bar = Progress::new(progress, strips.len() as u64);
        let (w, k) = (self.cam.width as usize, self.k as usize);
        let bg = self.scene.render.background;
        let kk = (k * k) as f64;
        let rows: Vec<Vec<[f64; 4]>> = strips
            .par_iter()
            .map(|s| {
                let buf = self.raster_strip(&fans, s);
                let pixel_rows = (s.r1 - s.r0) as usize / k;
                let mut out = Vec::with_capacity(pixel_rows * w);
                for py in 0..pixel_rows {
                    for px in 0..w {
                        let mut sum = DVec3::ZERO;
                        let mut covered = 0u32;
                        for j in 0..k {
                            let row = (py * k + j) * self.columns as usize;
                            for i in 0..k {
                                let idx = row + px * k + i;
                                let o = buf.owner[idx];
                                if o == NONE {
                                    sum += bg;
                                } else {
                                    let surface = self.surfaces[fans_source(&fans, o)]
                                        .as_ref()
                                        .expect("fans exist only for surfaces");
                                    sum += surface.shade(
                                        buf.bary[idx],
                                        &self.lighting,
                                        &self.scene.materials,
                                    );
                                    covered += 1;
                                }
                            }
                        }
                        let c = sum / kk;
                        out.push([c.x, c.y, c.z, covered as f64 / kk]);
                    }
                }
                bar.tick();
                out
            })
            .collect();
        bar.finish();
        let img = Image {
            width: self.cam.width,
            height: self.cam.height,
            pixels: rows.into_iter().flatten().collect(),
        };
        if self.lighting.model.deviations.has(Deviation::YFlipped) {
            img.flipped_y()
        } else {
            img
        }
    }
}

/// Ray (origin, dir) against triangle `p`: (t, barycentrics) with t the ray parameter (= view
/// depth, see [`ViewCamera::ray`]), or `None` when the ray is parallel to the plane or the
/// result is not finite.
#[inline]
fn moller_trumbore(p: &[DVec3; 3], (o, d): (DVec3, DVec3)) -> Option<(f64, DVec3)> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - p[0];
    let b1 = s.dot(pv) * inv;
    let q = s.cross(e1);
    let b2 = d.dot(q) * inv;
    let t = e2.dot(q) * inv;
    let b = DVec3::new(1.0 - b1 - b2, b1, b2);
    (b.is_finite() && t.is_finite()).then_some((t, b))
}

/// Barycentric coordinates in triangle `p` of `q`'s projection onto its plane.
fn barycentric_on_plane(p: &[DVec3; 3], q: DVec3) -> DVec3 {
    let n = (p[1] - p[0]).cross(p[2] - p[0]);
    let a = n.length_squared();
    DVec3::new(
        n.dot((p[1] - q).cross(p[2] - q)) / a,
        n.dot((p[2] - q).cross(p[0] - q)) / a,
        n.dot((p[0] - q).cross(p[1] - q)) / a,
    )
}

/// Clamps weights to >= 0 and rescales them to sum 1 (equal weights if all are zero).
#[inline]
fn normalize_weights(b: DVec3) -> DVec3 {
    let b = b.max(DVec3::ZERO);
    let sum = b.x + b.y + b.z;
    if sum > 0.0 && sum.is_finite() {
        b / sum
    } else {
        DVec3::splat(1.0 / 3.0)
    }
}

/// A progress bar that stays hidden for the first second (and whenever stderr is no terminal).
struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    shown: AtomicBool,
}

impl Progress {
    fn new(enabled: bool, len: u64) -> Self {
        let bar = enabled.then(|| {
            let b = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
            if let Ok(style) =
                ProgressStyle::with_template("rendering {bar:40} {pos}/{len} strips {elapsed}")
            {
                b.set_style(style);
            }
            b
        });
        Progress {
            bar,
            start: Instant::now(),
            shown: AtomicBool::new(false),
        }
    }

    fn tick(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
            if self.start.elapsed() > Duration::from_secs(1)
                && !self.shown.swap(true, AtomicOrdering::Relaxed)
            {
                b.set_draw_target(ProgressDrawTarget::stderr());
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
