//! Triangle setup: from camera-relative f32 positions to snapped raster triangles ready to bin.
//!
//! - **Camera-relative.** Positions reach f32 only after the eye is subtracted in f64
//!   (`(P - eye) as f32`), so a scene translated 1e5 from the origin loses nothing: f32's relative
//!   precision applies to distances from the eye, not from the world origin.
//! - **Homogeneous clipping** against the near and far planes (docs/conventions.md#clipping) and a
//!   guard band (below), Sutherland-Hodgman on the homogeneous vertex (x, y, depth, w). An
//!   intersection on an edge is always computed from the inside vertex toward the outside one, so
//!   two triangles that share an edge get the very same new vertex and stay watertight.
//! - **Guard band.** x and y are clipped only where raster coordinates would leave
//!   +-[`GUARD_PX`] (virtual pixels), far outside any image: huge triangles are clipped where it
//!   cannot change coverage, and snapped coordinates stay below 2^29, so every edge-function
//!   product fits an i64 (2 * 2^30 * 2^30 = 2^61 < 2^63).
//! - **Snapping** to 8 subpixel bits (1/256 pixel), as GPUs and llvmpipe do. A vertex snaps as a
//!   function of its own coordinates only, so shared vertices stay shared.
//! - **Orientation.** Both windings are drawn (docs/conventions.md#coverage-and-the-top-left-rule):
//!   a triangle of negative snapped area has two vertices swapped. Zero snapped area draws nothing.
//! - **Interpolation planes** (screen-linear Q = 1/w, U_i = lambda_i / w_i and a depth key) are
//!   built in f64 from the *unsnapped* raster positions, so attributes carry f32 round-off but not
//!   the 1/512-pixel snapping offset; for slivers whose unsnapped area is tiny or of the other
//!   sign the snapped positions are used instead.
//!
//! Multi-sampling (`samples_per_pixel` = k^2): raster space is a virtual image k times wider and
//! higher, whose sample centres are exactly the k x k stratified grid of
//! docs/conventions.md#raster-space-and-pixel-centres; pass (i, j) of a pixel tile evaluates
//! virtual sample (x k + i, y k + j).

use super::raster::SourceTri;
use crate::scene::{Camera, Projection, Shading};
use glam::DVec3;

/// Subpixel bits of snapped coordinates.
pub const SUBPIXEL_BITS: u32 = 8;
/// 2^SUBPIXEL_BITS: fixed-point units per (virtual) pixel.
pub const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
/// Guard band: raster coordinates are kept within +-2^21 virtual pixels.
pub const GUARD_PX: f64 = (1u64 << 21) as f64;

/// Margin of [`View::holds_ball`], relative to the ball's farthest distance from the eye
/// (|center| + radius).
///
/// Derivation: the clipper compares each vertex's f32 view depth d with near and far. That depth
/// is the camera-relative position rounded to f32 (relative error u = 2^-24 per coordinate) and
/// then a 3-term f32 dot product with a rotation row that was itself rounded to f32 (error
/// below 5 u |p| for the products and sums, 3 u |p| for the row): under 9 u |p| ~ 5.4e-7 of the
/// vertex's distance |p| from the eye, the same for x and y. 1e-5, about 20 times that, keeps the
/// f32 values on the same side of every plane as the exact ones.
pub const BALL_SLACK_REL: f64 = 1e-5;

/// Whether `c` is a perspective camera, and its clip scales in f64: clip x = sx * view x, clip
/// y = sy * view y (divided by the depth in perspective).
pub fn projection_scales(c: &Camera) -> (bool, f64, f64) {
    let aspect = c.width as f64 / c.height as f64;
    match c.projection {
        Projection::Perspective { fov_y_deg } => {
            let t = (fov_y_deg.to_radians() / 2.0).tan();
            (true, 1.0 / (t * aspect), 1.0 / t)
        }
        Projection::Orthographic { height } => (false, 2.0 / (height * aspect), 2.0 / height),
    }
}

/// The camera as the fast path uses it: rotation into view space (camera-relative, so no
/// translation), projection scales, clip distances, virtual raster size.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Rows: right, up, back (view = rot * (P - eye)); view space looks down -Z.
    pub rot: [[f32; 3]; 3],
    pub perspective: bool,
    /// Clip x = sx * view x, clip y = sy * view y.
    pub sx: f32,
    pub sy: f32,
    pub near: f32,
    pub far: f32,
    /// Virtual raster size (pixels times k).
    pub wv: f64,
    pub hv: f64,
    /// Samples per pixel side.
    pub k: u32,
    pub width: u32,
    pub height: u32,
    /// Guard band limits on x / w and y / w.
    gx: f32,
    gy: f32,
}

impl View {
    /// `k` samples per pixel side.
    pub fn new(c: &Camera, k: u32) -> View {
        let f = (c.target - c.eye).normalize();
        let r = f.cross(c.up).normalize();
        let u = r.cross(f);
        let b = -f;
        let row = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
        let (perspective, sx, sy) = projection_scales(c);
        let wv = c.width as f64 * k as f64;
        let hv = c.height as f64 * k as f64;
        View {
            rot: [row(r), row(u), row(b)],
            perspective,
            sx: sx as f32,
            sy: sy as f32,
            near: c.near as f32,
            far: c.far as f32,
            wv,
            hv,
            k,
            width: c.width,
            height: c.height,
            // xr = (x/w + 1) / 2 * wv within +-GUARD_PX  <=  |x/w| <= 2 GUARD_PX / wv - 1.
            gx: (2.0 * GUARD_PX / wv - 1.0) as f32,
            gy: (2.0 * GUARD_PX / hv - 1.0) as f32,
        }
    }

    /// Homogeneous clip vertex of a camera-relative position.
    #[inline]
    pub fn clip(&self, p: [f32; 3]) -> Clip {
        let m = &self.rot;
        let vx = m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2];
        let vy = m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2];
        let vz = m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2];
        let d = -vz;
        Clip {
            x: self.sx * vx,
            y: self.sy * vy,
            d,
            w: if self.perspective { d } else { 1.0 },
        }
    }

    /// Whether every point of the ball of `radius` around the camera-relative `center` lies
    /// strictly between the near and far planes and well inside the guard band, with the
    /// margin [`BALL_SLACK_REL`]: then no triangle inside the ball is clipped, in exact or in
    /// this module's f32 arithmetic, and every view ray starts outside the ball (the check of
    /// [`super::solid`]).
    pub fn holds_ball(&self, center: DVec3, radius: f64) -> bool {
        let row = |i: usize| {
            let r = self.rot[i];
            DVec3::new(r[0] as f64, r[1] as f64, r[2] as f64)
        };
        let (vx, vy, d) = (center.dot(row(0)), center.dot(row(1)), -center.dot(row(2)));
        let slack = BALL_SLACK_REL * (center.length() + radius);
        let r = radius + slack;
        let (near, far) = (self.near as f64, self.far as f64);
        if !(d - r > near && d + r < far) {
            return false;
        }
        // |x / w| over the ball: at most (|vx| + r) sx / (d - r) (perspective), (|vx| + r) sx
        // (orthographic); half the guard band's limit.
        let w = if self.perspective { d - r } else { 1.0 };
        let fits = |v: f64, s: f32, g: f32| (v.abs() + r) * s as f64 <= 0.5 * g as f64 * w;
        fits(vx, self.sx, self.gx) && fits(vy, self.sy, self.gy)
    }

    /// Signed distances to the six clip planes (inside >= 0): near, far, left, right, bottom, top.
    #[inline]
    fn planes(&self, c: &Clip) -> [f32; 6] {
        [
            c.d - self.near,
            self.far - c.d,
            c.x + self.gx * c.w,
            self.gx * c.w - c.x,
            c.y + self.gy * c.w,
            self.gy * c.w - c.y,
        ]
    }

    #[inline]
    fn outcode(&self, c: &Clip) -> u8 {
        let p = self.planes(c);
        let mut o = 0;
        for (i, &v) in p.iter().enumerate() {
            // NaN compares as neither: it is marked outside too.
            if v.is_nan() || v < 0.0 {
                o |= 1 << i;
            }
        }
        o
    }
}

/// A homogeneous clip-space vertex: x, y (scaled view x, y), view depth d, and w (d or 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clip {
    pub x: f32,
    pub y: f32,
    pub d: f32,
    pub w: f32,
}

/// A vertex through clipping: clip position and barycentric coordinates in its source triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipVertex {
    pub c: Clip,
    pub bary: [f32; 3],
}

impl ClipVertex {
    fn lerp(a: &ClipVertex, b: &ClipVertex, t: f32) -> ClipVertex {
        let l = |x: f32, y: f32| x + t * (y - x);
        ClipVertex {
            c: Clip {
                x: l(a.c.x, b.c.x),
                y: l(a.c.y, b.c.y),
                d: l(a.c.d, b.c.d),
                w: l(a.c.w, b.c.w),
            },
            bary: [
                l(a.bary[0], b.bary[0]),
                l(a.bary[1], b.bary[1]),
                l(a.bary[2], b.bary[2]),
            ],
        }
    }
}

/// Most vertices a convex polygon can have after clipping a polygon of up to `MAX_IN` vertices
/// against six planes (each plane adds at most one).
pub const MAX_IN: usize = 12;
const MAX_POLY: usize = MAX_IN + 6;

/// A triangle ready for the tile rasterizer. `repr(C)`: the AVX2 setup writes its first 96 bytes
/// (`v`, `bbox`, `origin`, `planes`: 24 four-byte words) as three 32-byte rows
/// (`lane_rows_avx2`); the offsets it relies on are asserted below.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
pub struct RasterTri {
    /// Snapped virtual raster vertices (fixed point, 1/256 virtual px), positive orientation.
    pub v: [[i32; 2]; 3],
    /// Inclusive pixel bounding box over all passes, clamped to the image: x0, y0, x1, y1.
    pub bbox: [i32; 4],
    /// Plane origin (virtual pixels).
    pub origin: [i32; 2],
    /// Screen-linear planes (c, a, b): value = c + a (X - ox) + b (Y - oy), X, Y virtual pixels.
    /// 0: Q = sum lambda_i / w_i; 1, 2: U_i = lambda_i / w_i; 3: depth key (larger = nearer).
    pub planes: [[f32; 3]; 4],
    /// Source barycentrics of the three vertices (after the orientation swap).
    pub bary: [[f32; 3]; 3],
    /// Index of the source triangle in `scene.triangles`.
    pub source: u32,
    /// The source triangle's shading mode (here so that the tiles need not read the source
    /// triangle to learn that a flat one needs no interpolation).
    pub mode: Shading,
    /// Faces the eye: the face normal (P1 - P3) x (P2 - P3) points toward it, i.e. the
    /// triangle winds counter-clockwise on screen (y up), negatively in y-down raster space.
    /// Both windings are drawn alike; the tiles use this to rasterize likely occluders first
    /// (see `raster`). The one exception: setup drops the back faces of a source triangle whose
    /// [`SourceTri::hidden_back`] is set, which no sample can show (see [`super::solid`]).
    pub front: bool,
}

const _: () = {
    assert!(std::mem::size_of::<RasterTri>() == 140);
    assert!(std::mem::offset_of!(RasterTri, bbox) == 24);
    assert!(std::mem::offset_of!(RasterTri, origin) == 40);
    assert!(std::mem::offset_of!(RasterTri, planes) == 48);
    assert!(std::mem::offset_of!(RasterTri, bary) == 96);
};

/// Clips the polygon `poly` (camera-relative positions with source barycentrics; convex, planar)
/// and emits its fan triangles through `emit`.
#[inline(always)]
pub fn setup_polygon(
    view: &View,
    source: u32,
    mode: Shading,
    verts: &[ClipVertex],
    emit: &mut impl FnMut(RasterTri),
) {
    let n = verts.len().min(MAX_IN);
    let mut and = 0xff;
    let mut or = 0;
    for v in &verts[..n] {
        let o = view.outcode(&v.c);
        and &= o;
        or |= o;
    }
    if and != 0 {
        return; // entirely outside one plane
    }
    if or == 0 {
        for i in 1..n.saturating_sub(1) {
            triangle(
                view,
                source,
                mode,
                [&verts[0], &verts[i], &verts[i + 1]],
                emit,
            );
        }
        return;
    }
    let mut a = [verts[0]; MAX_POLY];
    let mut b = [verts[0]; MAX_POLY];
    a[..n].copy_from_slice(&verts[..n]);
    let mut len = n;
    for plane in 0..6 {
        if or & (1 << plane) == 0 {
            continue;
        }
        let mut out = 0;
        for i in 0..len {
            let p = &a[i];
            let q = &a[(i + 1) % len];
            let dp = view.planes(&p.c)[plane];
            let dq = view.planes(&q.c)[plane];
            let pin = dp >= 0.0;
            let qin = dq >= 0.0;
            if pin {
                b[out] = *p;
                out += 1;
            }
            if pin != qin {
                // From the inside vertex toward the outside one: the same point whichever
                // triangle the edge belongs to.
                let v = if pin {
                    ClipVertex::lerp(p, q, dp / (dp - dq))
                } else {
                    ClipVertex::lerp(q, p, dq / (dq - dp))
                };
                b[out] = v;
                out += 1;
            }
        }
        std::mem::swap(&mut a, &mut b);
        len = out;
        if len < 3 {
            return;
        }
    }
    for i in 1..len - 1 {
        triangle(view, source, mode, [&a[0], &a[i], &a[i + 1]], emit);
    }
}

/// Raster position (virtual pixels, f64) of a clip vertex inside the guard band; `iw` = 1 / w.
#[inline]
fn raster(view: &View, c: &Clip, iw: f64) -> [f64; 2] {
    [
        (c.x as f64 * iw + 1.0) * 0.5 * view.wv,
        (1.0 - c.y as f64 * iw) * 0.5 * view.hv,
    ]
}

#[inline]
fn snap(r: [f64; 2]) -> [i32; 2] {
    let s = SUBPIXEL as f64;
    [round_i32(r[0] * s), round_i32(r[1] * s)]
}

/// `x.round() as i32` (half away from zero, saturating, NaN to 0) without the libm call that
/// `f64::round` compiles to on baseline x86_64 (no SSE4.1 `roundsd`), and without branches
/// (which mispredicted often enough to show in profiles). Exact: x is first clamped to
/// +-2^40 (beyond i32 either way, so the final clamp gives the same answer; NaN stays NaN and
/// casts to 0, whose fraction compares false both ways); `t = x as i64` truncates, and
/// `x - t` is exact for |x| < 2^52.
#[inline]
fn round_i32(x: f64) -> i32 {
    const LIM: f64 = (1u64 << 40) as f64;
    let x = x.clamp(-LIM, LIM);
    let t = x as i64;
    let frac = x - t as f64;
    let r = t + (frac >= 0.5) as i64 - (frac <= -0.5) as i64;
    r.clamp(i32::MIN as i64, i32::MAX as i64) as i32
}

/// The barycentric planes (c, a, b) of a triangle with raster vertices `r` relative to `o`:
/// lambda_i(X, Y) = c + a (X - ox) + b (Y - oy).
#[inline(always)]
fn lambda_planes(r: [[f64; 2]; 3], o: [f64; 2]) -> Option<[[f64; 3]; 3]> {
    let area =
        (r[1][0] - r[0][0]) * (r[2][1] - r[0][1]) - (r[1][1] - r[0][1]) * (r[2][0] - r[0][0]);
    if area == 0.0 || !area.is_finite() {
        return None;
    }
    let mut out = [[0.0; 3]; 3];
    // One division: the planes carry f64 round-off (2^-53 relative per operation), far below the
    // f32 rounding they are stored with.
    let inv = 1.0 / area;
    for (i, plane) in out.iter_mut().enumerate() {
        // lambda_i = E_jk(p) / area, E_jk(p) = (k - j) x (p - j).
        let j = r[(i + 1) % 3];
        let k = r[(i + 2) % 3];
        let dx = k[0] - j[0];
        let dy = k[1] - j[1];
        let a = -dy * inv;
        let b = dx * inv;
        let c = (dx * (o[1] - j[1]) - dy * (o[0] - j[0])) * inv;
        *plane = [c, a, b];
    }
    Some(out)
}

/// The screen-linear planes of [`RasterTri::planes`] from the barycentric planes `lam`
/// ([`lambda_planes`]): Q = sum lambda_i q_i, U_1 = lambda_1 q_1, U_2 = lambda_2 q_2 (`q` = 1 / w
/// per vertex in perspective, 1 orthographic), and the depth key: Q itself in perspective, the
/// key per vertex `key` (minus the view depth) interpolated orthographically. f64 sums narrowed
/// once to f32.
#[inline(always)]
fn interpolation_planes(
    lam: &[[f64; 3]; 3],
    q: [f64; 3],
    key: [f64; 3],
    perspective: bool,
) -> [[f32; 3]; 4] {
    let comb = |w: [f64; 3]| -> [f32; 3] {
        let mut p = [0.0; 3];
        for (k, v) in p.iter_mut().enumerate() {
            *v = (lam[0][k] * w[0] + lam[1][k] * w[1] + lam[2][k] * w[2]) as f32;
        }
        p
    };
    let q_plane = comb(q);
    [
        q_plane,
        comb([0.0, q[1], 0.0]),
        comb([0.0, 0.0, q[2]]),
        if perspective { q_plane } else { comb(key) },
    ]
}

#[inline(always)]
fn triangle(
    view: &View,
    source: u32,
    mode: Shading,
    t: [&ClipVertex; 3],
    emit: &mut impl FnMut(RasterTri),
) {
    // 1 / w once per vertex: the raster position and (perspective) the Q plane both use it.
    let mut iw = t.map(|v| 1.0 / v.c.w as f64);
    let mut r = [
        raster(view, &t[0].c, iw[0]),
        raster(view, &t[1].c, iw[1]),
        raster(view, &t[2].c, iw[2]),
    ];
    let mut v = [snap(r[0]), snap(r[1]), snap(r[2])];
    let mut t = t;
    let e = |a: [i32; 2], b: [i32; 2], c: [i32; 2]| -> i64 {
        (b[0] as i64 - a[0] as i64) * (c[1] as i64 - a[1] as i64)
            - (b[1] as i64 - a[1] as i64) * (c[0] as i64 - a[0] as i64)
    };
    let area = e(v[0], v[1], v[2]);
    if area == 0 {
        return;
    }
    if area < 0 {
        v.swap(1, 2);
        r.swap(1, 2);
        t.swap(1, 2);
        iw.swap(1, 2);
    }
    let s = SUBPIXEL as f64;
    let (mut x0, mut y0, mut x1, mut y1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
    for p in &v {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    // Pixel x holds virtual samples x k + i + 1/2, i < k: conservative pixel range,
    // floor(f / (256 k)) = floor(floor(f / 256) / k) (an arithmetic shift, then a division only
    // when multi-sampling: the 64-bit division by a run-time k showed in profiles).
    let k = view.k as i64;
    let px = |f: i32| {
        let v = (f as i64) >> SUBPIXEL_BITS;
        if k == 1 { v } else { v.div_euclid(k) }
    };
    let bbox = [
        px(x0).max(0),
        px(y0).max(0),
        px(x1).min(view.width as i64 - 1),
        px(y1).min(view.height as i64 - 1),
    ];
    if bbox[0] > bbox[2] || bbox[1] > bbox[3] {
        return;
    }
    let origin = [x0 >> SUBPIXEL_BITS, y0 >> SUBPIXEL_BITS];
    let o = [origin[0] as f64, origin[1] as f64];
    let snapped = v.map(|p| [p[0] as f64 / s, p[1] as f64 / s]);
    let snapped_area = area.unsigned_abs() as f64 / (s * s);
    let unsnapped_ok = {
        let ua =
            (r[1][0] - r[0][0]) * (r[2][1] - r[0][1]) - (r[1][1] - r[0][1]) * (r[2][0] - r[0][0]);
        ua > snapped_area / 1024.0
    };
    let lam = if unsnapped_ok {
        lambda_planes(r, o)
    } else {
        None
    }
    .or_else(|| lambda_planes(snapped, o));
    let Some(lam) = lam else { return };
    let q = if view.perspective { iw } else { [1.0; 3] };
    let key = if view.perspective {
        q
    } else {
        t.map(|v| -(v.c.d as f64))
    };
    let planes = interpolation_planes(&lam, q, key, view.perspective);
    if planes.iter().flatten().any(|x| !x.is_finite()) {
        return;
    }
    emit(RasterTri {
        v,
        bbox: bbox.map(|b| b as i32),
        origin,
        planes,
        bary: [t[0].bary, t[1].bary, t[2].bary],
        source,
        mode,
        front: area < 0,
    });
}

/// Triangles per batch of [`setup_batch`].
pub const BATCH: usize = 8;

/// The setup of up to [`BATCH`] source triangles at once (`sources`, the triangles
/// `first..first + sources.len()`; those of zero face normal are skipped), in draw order: the
/// same results, bit for bit, as [`setup_polygon`] on each (the tests check it), with the
/// arithmetic of the common case (no clipping) written lane-wise across the batch so that it
/// compiles to vector instructions (four f64 or eight f32 lanes with AVX2), where one triangle
/// at a time is a chain of scalar operations. A triangle that needs clipping, or whose
/// lane-wise planes come out degenerate (the rare cases where the scalar code changes course),
/// is set up by [`setup_polygon`] in its place in the batch. The raster triangles are appended
/// to `tris`. `AVX`: called from a function compiled for AVX2 (on a CPU that has it), which then
/// takes the first steps with `front_avx2` instead of `front` (the same bits).
#[inline(always)]
// Lane-wise loops index several arrays in step; that form is what LLVM vectorises cleanly.
#[allow(clippy::needless_range_loop)]
pub fn setup_batch<const AVX: bool>(
    view: &View,
    sources: &[SourceTri],
    first: usize,
    tris: &mut Vec<RasterTri>,
) {
    const L: usize = BATCH;
    let n = sources.len().min(L);
    if n == 0 {
        return;
    }
    // Used in place (a reference per field): moving the fields out copied them with wide loads
    // just after their narrower stores, which stalls.
    let mut fr = {
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: AVX is true only in the AVX2 setup entry point, which runs only after the
            // CPU was found to have AVX2 (`Isa::detect`).
            unsafe { front_avx2(view, sources, n) }
        } else {
            front(view, sources, n)
        }
        #[cfg(not(target_arch = "x86_64"))]
        front(view, sources, n)
    };
    let Front {
        fate,
        iw,
        rx,
        ry,
        vx,
        vy,
        dd,
    } = &mut fr;
    let s = SUBPIXEL as f64;
    let k = view.k as i64;
    let mut area = [0i64; L];
    for l in 0..L {
        // Wrapping: exact for the coordinates below 2^30 that a lane-wise lane has (a lane set
        // aside for the scalar code may hold anything, and its area is not used).
        let (ax, ay) = (vx[0][l] as i64, vy[0][l] as i64);
        let d = |a: i32, b: i64| (a as i64).wrapping_sub(b);
        area[l] = d(vx[1][l], ax)
            .wrapping_mul(d(vy[2][l], ay))
            .wrapping_sub(d(vy[1][l], ay).wrapping_mul(d(vx[2][l], ax)));
    }
    // Orientation: vertices 1 and 2 swapped where the snapped area is negative.
    for l in 0..L {
        if area[l] < 0 {
            for a in [&mut *iw, &mut *rx, &mut *ry] {
                let t = a[1][l];
                a[1][l] = a[2][l];
                a[2][l] = t;
            }
            for a in [&mut *vx, &mut *vy] {
                let t = a[1][l];
                a[1][l] = a[2][l];
                a[2][l] = t;
            }
            let t = dd[1][l];
            dd[1][l] = dd[2][l];
            dd[2][l] = t;
        }
    }
    let px = |f: i32| {
        let v = (f as i64) >> SUBPIXEL_BITS;
        if k == 1 { v } else { v.div_euclid(k) }
    };
    // Results lane-major (index [field][lane]) like the other lane arrays: each lane's value is
    // later read alone, and a whole per-lane group read at once (as a [[i32; 4]; L] gave) stalled
    // on its element-wise stores (see the end of this function).
    let mut bbox = [[0i32; L]; 4];
    let mut origin = [[0i32; L]; 2];
    let mut ox = [0.0f64; L];
    let mut oy = [0.0f64; L];
    let mut keep = [false; L];
    for l in 0..L {
        let x0 = vx[0][l].min(vx[1][l]).min(vx[2][l]);
        let y0 = vy[0][l].min(vy[1][l]).min(vy[2][l]);
        let x1 = vx[0][l].max(vx[1][l]).max(vx[2][l]);
        let y1 = vy[0][l].max(vy[1][l]).max(vy[2][l]);
        let b = [
            px(x0).max(0),
            px(y0).max(0),
            px(x1).min(view.width as i64 - 1),
            px(y1).min(view.height as i64 - 1),
        ];
        keep[l] = area[l] != 0 && b[0] <= b[2] && b[1] <= b[3];
        for k in 0..4 {
            bbox[k][l] = b[k] as i32;
        }
        origin[0][l] = x0 >> SUBPIXEL_BITS;
        origin[1][l] = y0 >> SUBPIXEL_BITS;
        ox[l] = origin[0][l] as f64;
        oy[l] = origin[1][l] as f64;
    }
    // Interpolation planes from the unsnapped positions, or the snapped ones for slivers.
    let mut cx = [[0.0f64; L]; 3];
    let mut cy = [[0.0f64; L]; 3];
    for l in 0..L {
        let ua = (rx[1][l] - rx[0][l]) * (ry[2][l] - ry[0][l])
            - (ry[1][l] - ry[0][l]) * (rx[2][l] - rx[0][l]);
        let snapped_area = area[l].unsigned_abs() as f64 / (s * s);
        let unsnapped_ok = ua > snapped_area / 1024.0;
        for j in 0..3 {
            cx[j][l] = if unsnapped_ok {
                rx[j][l]
            } else {
                vx[j][l] as f64 / s
            };
            cy[j][l] = if unsnapped_ok {
                ry[j][l]
            } else {
                vy[j][l] as f64 / s
            };
        }
    }
    // lambda_i = c + a (X - ox) + b (Y - oy), as `lambda_planes`.
    let mut lam = [[[0.0f64; L]; 3]; 3];
    let mut lam_ok = [false; L];
    for l in 0..L {
        let ar = (cx[1][l] - cx[0][l]) * (cy[2][l] - cy[0][l])
            - (cy[1][l] - cy[0][l]) * (cx[2][l] - cx[0][l]);
        lam_ok[l] = ar != 0.0 && ar.is_finite();
        let inv = 1.0 / ar;
        for i in 0..3 {
            let (j, kk) = ((i + 1) % 3, (i + 2) % 3);
            let dx = cx[kk][l] - cx[j][l];
            let dy = cy[kk][l] - cy[j][l];
            lam[i][0][l] = (dx * (oy[l] - cy[j][l]) - dy * (ox[l] - cx[j][l])) * inv;
            lam[i][1][l] = -dy * inv;
            lam[i][2][l] = dx * inv;
        }
    }
    let mut planes = [[[0.0f32; L]; 3]; 4];
    let mut finite = [true; L];
    for l in 0..L {
        let q = if view.perspective {
            [iw[0][l], iw[1][l], iw[2][l]]
        } else {
            [1.0; 3]
        };
        let lam_l = [0, 1, 2].map(|i| [lam[i][0][l], lam[i][1][l], lam[i][2][l]]);
        let key = [dd[0][l], dd[1][l], dd[2][l]].map(|d| -(d as f64));
        let lp = interpolation_planes(&lam_l, q, key, view.perspective);
        for k in 0..4 {
            for c in 0..3 {
                planes[k][c][l] = lp[k][c];
            }
        }
        finite[l] = lp.iter().flatten().all(|x| x.is_finite());
    }
    const E: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    // The vertices' source barycentrics: as given, and with vertices 1 and 2 swapped (front).
    static BARY: [[[f32; 3]; 3]; 2] = [E, [E[0], E[2], E[1]]];
    // AVX2: the lanes' first 24 words, transposed into one row per lane and word group.
    #[cfg(target_arch = "x86_64")]
    let rows = if AVX {
        // SAFETY: AVX is true only in the AVX2 setup entry point, which runs only after the
        // CPU was found to have AVX2 (`Isa::detect`).
        Some(unsafe { lane_rows_avx2(vx, vy, &bbox, &origin, &planes) })
    } else {
        None
    };
    for l in 0..n {
        let src = &sources[l];
        let (source, mode) = ((first + l) as u32, src.shading);
        if fate[l] == 2 || (fate[l] == 1 && keep[l] && !lam_ok[l]) {
            // Clipping, or planes the scalar code would take from the snapped positions.
            let v = [0, 1, 2].map(|j| ClipVertex {
                c: view.clip(src.p[j]),
                bary: E[j],
            });
            let hidden = src.hidden_back;
            setup_polygon(view, source, mode, &v, &mut |t| {
                if t.front || !hidden {
                    tris.push(t)
                }
            });
            continue;
        }
        let front = area[l] < 0;
        if fate[l] == 0 || !keep[l] || !finite[l] || (src.hidden_back && !front) {
            continue;
        }
        // From a static table, not a local array: the local was assembled on the stack with
        // narrow stores and read back with wider loads (store-to-load forwarding failed).
        let bary = &BARY[front as usize];
        // Written field by field into the vector's memory: built whole, the triangle was a stack
        // temporary assembled from stores of several widths and then copied with wide loads,
        // which stalled (store-to-load forwarding fails on such loads); `perf annotate` showed it
        // as the largest single cost of setup.
        tris.reserve(1);
        let t = tris.spare_capacity_mut()[0].as_mut_ptr();
        #[cfg(target_arch = "x86_64")]
        if let Some(rows) = &rows {
            // SAFETY: as below; each row is 8 four-byte words of lane l, written over the
            // triangle's words 8 g .. 8 g + 8 (`v`, `bbox`, `origin`, `planes`: its first 96
            // bytes, `repr(C)`, the offsets asserted at the type).
            unsafe {
                let w = t.cast::<i32>();
                for (g, row) in rows.iter().enumerate() {
                    std::ptr::copy_nonoverlapping(row[l].as_ptr(), w.add(8 * g), 8);
                }
                (&raw mut (*t).bary).write(*bary);
                (&raw mut (*t).source).write(source);
                (&raw mut (*t).mode).write(mode);
                (&raw mut (*t).front).write(front);
                tris.set_len(tris.len() + 1);
            }
            continue;
        }
        // SAFETY: `t` points at the vector's first unused slot (reserved above: in bounds and
        // aligned); every field of the RasterTri is written before `set_len` makes it part of
        // the vector, and nothing reads it before.
        unsafe {
            for j in 0..3 {
                (&raw mut (*t).v[j][0]).write(vx[j][l]);
                (&raw mut (*t).v[j][1]).write(vy[j][l]);
                for c in 0..3 {
                    (&raw mut (*t).bary[j][c]).write(bary[j][c]);
                }
            }
            for k in 0..4 {
                (&raw mut (*t).bbox[k]).write(bbox[k][l]);
                for c in 0..3 {
                    (&raw mut (*t).planes[k][c]).write(planes[k][c][l]);
                }
            }
            for k in 0..2 {
                (&raw mut (*t).origin[k]).write(origin[k][l]);
            }
            (&raw mut (*t).source).write(source);
            (&raw mut (*t).mode).write(mode);
            (&raw mut (*t).front).write(front);
            tris.set_len(tris.len() + 1);
        }
    }
}

/// The lanes' words 0..24 of a [`RasterTri`] (`v` as x, y per vertex, `bbox`, `origin`,
/// `planes`), from [`setup_batch`]'s lane-major arrays: `[g][l]` is lane l's words
/// `8 g .. 8 g + 8`, three 8 x 8 transposes of four-byte words. So the AVX2 setup writes a
/// triangle's first 96 bytes with three 32-byte copies, where the field-by-field write took 24
/// loads of single lanes and 24 four-byte stores.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn lane_rows_avx2(
    vx: &[[i32; BATCH]; 3],
    vy: &[[i32; BATCH]; 3],
    bbox: &[[i32; BATCH]; 4],
    origin: &[[i32; BATCH]; 2],
    planes: &[[[f32; BATCH]; 3]; 4],
) -> [[[i32; BATCH]; BATCH]; 3] {
    use std::arch::x86_64::*;
    // The triangle's words 0..12 in order (`r[0..12]` below); `r[12..24]` are the planes'.
    let words: [&[i32; BATCH]; 12] = [
        &vx[0], &vy[0], &vx[1], &vy[1], &vx[2], &vy[2], &bbox[0], &bbox[1], &bbox[2], &bbox[3],
        &origin[0], &origin[1],
    ];
    let mut out = [[[0i32; BATCH]; BATCH]; 3];
    // SAFETY: every load reads one whole [i32; 8] (or [f32; 8], the same bytes) and every store
    // writes one whole row of `out`; the rest is register arithmetic (AVX2: the caller's
    // contract).
    unsafe {
        // Loads written out rather than through a closure, as in the project's other AVX2
        // functions (ARCHITECTURE.md: needed before Rust 1.86, a habit since).
        let mut r = [_mm256_setzero_si256(); 24];
        for (i, w) in words.iter().enumerate() {
            r[i] = _mm256_loadu_si256(w.as_ptr().cast());
        }
        for k in 0..4 {
            for c in 0..3 {
                r[12 + 3 * k + c] = _mm256_castps_si256(_mm256_loadu_ps(planes[k][c].as_ptr()));
            }
        }
        for (g, rows) in out.iter_mut().enumerate() {
            let a = &r[8 * g..8 * g + 8];
            // Pairs of words, then quads (each 128-bit half: lanes 0-3, then 4-7), then the
            // halves brought together: row l is lane l's eight words.
            let t = [
                _mm256_unpacklo_epi32(a[0], a[1]),
                _mm256_unpackhi_epi32(a[0], a[1]),
                _mm256_unpacklo_epi32(a[2], a[3]),
                _mm256_unpackhi_epi32(a[2], a[3]),
                _mm256_unpacklo_epi32(a[4], a[5]),
                _mm256_unpackhi_epi32(a[4], a[5]),
                _mm256_unpacklo_epi32(a[6], a[7]),
                _mm256_unpackhi_epi32(a[6], a[7]),
            ];
            // q[i]: lanes i and i + 4, words 0-3 (q[i]) and 4-7 (q[4 + i]).
            let q = [
                _mm256_unpacklo_epi64(t[0], t[2]),
                _mm256_unpackhi_epi64(t[0], t[2]),
                _mm256_unpacklo_epi64(t[1], t[3]),
                _mm256_unpackhi_epi64(t[1], t[3]),
                _mm256_unpacklo_epi64(t[4], t[6]),
                _mm256_unpackhi_epi64(t[4], t[6]),
                _mm256_unpacklo_epi64(t[5], t[7]),
                _mm256_unpackhi_epi64(t[5], t[7]),
            ];
            for i in 0..4 {
                let lo = _mm256_permute2x128_si256::<0x20>(q[i], q[4 + i]);
                let hi = _mm256_permute2x128_si256::<0x31>(q[i], q[4 + i]);
                _mm256_storeu_si256(rows[i].as_mut_ptr().cast(), lo);
                _mm256_storeu_si256(rows[4 + i].as_mut_ptr().cast(), hi);
            }
        }
    }
    out
}

/// The first steps of [`setup_batch`], per lane: each lane's fate (0 nothing to draw, 1 set up
/// lane-wise, 2 left to the scalar code), and for the vertices of the lane-wise lanes (a spare
/// triangle in the others) 1 / w, the raster position, the snapped position and the view depth.
#[derive(Debug, Clone, Copy, Default)]
struct Front {
    fate: [u8; BATCH],
    iw: [[f64; BATCH]; 3],
    rx: [[f64; BATCH]; 3],
    ry: [[f64; BATCH]; 3],
    vx: [[i32; BATCH]; 3],
    vy: [[i32; BATCH]; 3],
    dd: [[f32; BATCH]; 3],
}

// The size `front_avx2`'s comment gives.
const _: () = assert!(std::mem::size_of::<Front>() == 872);

/// A small triangle well inside the image for the lanes not computed lane-wise (clip x, y, d,
/// w of its three vertices), so that every lane's arithmetic stays finite and in range.
const SPARE: [[f32; 4]; 3] = [
    [0.0, 0.0, 1.0, 1.0],
    [0.01, 0.0, 1.0, 1.0],
    [0.0, 0.01, 1.0, 1.0],
];

/// [`Front`] of up to [`BATCH`] source triangles (`n` of them in `sources`).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn front(view: &View, sources: &[SourceTri], n: usize) -> Front {
    const L: usize = BATCH;
    let mut f = Front::default();
    let Front {
        fate,
        iw,
        rx,
        ry,
        vx,
        vy,
        dd,
    } = &mut f;
    // Clip coordinates (`View::clip`), stored lane-wise: x, y, d, w per vertex; outcodes
    // (`View::outcode`) and the lanes' fate: 0 nothing to draw, 1 lane-wise, 2 the scalar code.
    let mut c = [[[0.0f32; L]; 4]; 3];
    for l in 0..L {
        let (mut and, mut or) = (0x3fu8, 0u8);
        for j in 0..3 {
            let v = view.clip(sources[l.min(n - 1)].p[j]);
            [c[j][0][l], c[j][1][l], c[j][2][l], c[j][3][l]] = [v.x, v.y, v.d, v.w];
            let o = view.outcode(&v);
            and &= o;
            or |= o;
        }
        let drawn = l < n && sources[l].face != [0.0; 3] && and == 0;
        fate[l] = if !drawn {
            0
        } else if or == 0 {
            1
        } else {
            2
        };
    }
    for j in 0..3 {
        for q in 0..4 {
            for l in 0..L {
                if fate[l] != 1 {
                    c[j][q][l] = SPARE[j][q];
                }
            }
        }
    }
    let s = SUBPIXEL as f64;
    for j in 0..3 {
        for l in 0..L {
            let (cx, cy) = (c[j][0][l], c[j][1][l]);
            let w = 1.0 / c[j][3][l] as f64;
            iw[j][l] = w;
            rx[j][l] = (cx as f64 * w + 1.0) * 0.5 * view.wv;
            ry[j][l] = (1.0 - cy as f64 * w) * 0.5 * view.hv;
            // Inside the guard band |r s| <= 2^29 (plus f32 rounding): `round_i32` in i32
            // arithmetic. A lane beyond 2^30 (none should be) is set up by the scalar code.
            let (x, y) = (rx[j][l] * s, ry[j][l] * s);
            vx[j][l] = round_small(x);
            vy[j][l] = round_small(y);
            if !(x.abs() < SMALL && y.abs() < SMALL) && fate[l] == 1 {
                fate[l] = 2;
            }
            dd[j][l] = c[j][2][l];
        }
    }
    f
}

/// [`front`] with AVX2 instructions: the same IEEE operations in the same order (no fused
/// multiply-adds), so the same bits (the unit test compares the two). It restates, lane-wise,
/// `View::clip`, `View::planes`, `View::outcode` and `round_small` (through [`round4`]): a change
/// to those must be made here too, and the unit tests fail until it is. Written out because LLVM
/// compiled the lane-wise form of these steps largely scalar: the clip coordinates and outcodes one
/// vertex at a time, the saturating float-to-int casts of the snapping one lane at a time.
///
/// `inline`: in the AVX2 setup entry point the batch's lanes then stay in its frame instead of
/// coming back through a returned 872-byte `Front` (Phong 1.004-1.029x a frame in three runs of
/// 41-61 pairs, flat 1.001x: at the edge of the noise).
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(clippy::needless_range_loop)]
unsafe fn front_avx2(view: &View, sources: &[SourceTri], n: usize) -> Front {
    use std::arch::x86_64::*;
    const L: usize = BATCH;
    let m = &view.rot;
    macro_rules! sp {
        ($v:expr) => {
            _mm256_set1_ps($v)
        };
    }
    // Lane bits: per plane, all three vertices outside it; any vertex outside any plane.
    let mut all = [0xffu32; 6];
    let mut or = 0u32;
    let mut c = [[_mm256_setzero_ps(); 4]; 3];
    for j in 0..3 {
        // (Macros, not closures: a closure does not inherit `target_feature`, and was called.)
        let mut p = [[0.0f32; L]; 3];
        for l in 0..L {
            let v = sources[l.min(n - 1)].p[j];
            for k in 0..3 {
                p[k][l] = v[k];
            }
        }
        // SAFETY: reads the L lanes of each row of `p`.
        let (p0, p1, p2) = unsafe {
            (
                _mm256_loadu_ps(p[0].as_ptr()),
                _mm256_loadu_ps(p[1].as_ptr()),
                _mm256_loadu_ps(p[2].as_ptr()),
            )
        };
        macro_rules! row {
            ($r:expr) => {
                _mm256_add_ps(
                    _mm256_add_ps(_mm256_mul_ps(sp!($r[0]), p0), _mm256_mul_ps(sp!($r[1]), p1)),
                    _mm256_mul_ps(sp!($r[2]), p2),
                )
            };
        }
        let (vx, vy, vz) = (row!(m[0]), row!(m[1]), row!(m[2]));
        let d = _mm256_xor_ps(vz, sp!(-0.0));
        let x = _mm256_mul_ps(sp!(view.sx), vx);
        let y = _mm256_mul_ps(sp!(view.sy), vy);
        let w = if view.perspective { d } else { sp!(1.0) };
        let gxw = _mm256_mul_ps(sp!(view.gx), w);
        let gyw = _mm256_mul_ps(sp!(view.gy), w);
        let planes = [
            _mm256_sub_ps(d, sp!(view.near)),
            _mm256_sub_ps(sp!(view.far), d),
            _mm256_add_ps(x, gxw),
            _mm256_sub_ps(gxw, x),
            _mm256_add_ps(y, gyw),
            _mm256_sub_ps(gyw, y),
        ];
        for (i, &pl) in planes.iter().enumerate() {
            // Outside unless >= 0 (NaN is outside), as `View::outcode`.
            let outside = _mm256_cmp_ps::<_CMP_NGE_UQ>(pl, _mm256_setzero_ps());
            let out = _mm256_movemask_ps(outside) as u32;
            all[i] &= out;
            or |= out;
        }
        c[j] = [x, y, d, w];
    }
    let and = all.iter().fold(0, |a, &b| a | b);
    // Lane bits: drawn (a triangle with a face normal, not wholly outside one plane), and among
    // those the ones with no vertex outside any plane (set up lane-wise).
    let mut drawn = 0u32;
    for l in 0..n {
        drawn |= ((sources[l].face != [0.0; 3]) as u32) << l;
    }
    drawn &= !and;
    let inside = drawn & !or;
    let mut fate = [0u8; L];
    for l in 0..L {
        fate[l] = if drawn & (1 << l) == 0 {
            0
        } else if inside & (1 << l) != 0 {
            1
        } else {
            2
        };
    }
    // The lane-wise lanes as a vector mask, made from their bits in registers: built in an
    // array of eight i32 and loaded whole, the load waited on the eight narrow stores (the
    // hottest line of setup in `perf report --sort srcline`: 1.6% of a Phong frame's samples).
    let bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    let keep = _mm256_castsi256_ps(_mm256_cmpeq_epi32(
        _mm256_and_si256(_mm256_set1_epi32(inside as i32), bit),
        bit,
    ));
    let s = _mm256_set1_pd(SUBPIXEL as f64);
    let small = _mm256_set1_pd(SMALL);
    macro_rules! abs {
        ($v:expr) => {
            _mm256_andnot_pd(_mm256_set1_pd(-0.0), $v)
        };
    }
    let mut big = 0u32;
    // The results are kept as vectors and put into the `Front` at the end: a `Front` made
    // first and then stored into cost a call to `memset` for its 872 bytes per batch (1.4-2.7%
    // of a Phong frame's samples, `perf record`), since LLVM does not see that the stores
    // below overwrite all of it.
    let mut dd = [_mm256_setzero_ps(); 3];
    let mut iw = [[_mm256_setzero_pd(); 2]; 3];
    let mut rxs = [[_mm256_setzero_pd(); 2]; 3];
    let mut rys = [[_mm256_setzero_pd(); 2]; 3];
    let mut vxs = [[_mm_setzero_si128(); 2]; 3];
    let mut vys = [[_mm_setzero_si128(); 2]; 3];
    for j in 0..3 {
        macro_rules! q {
            ($k:expr) => {
                _mm256_blendv_ps(sp!(SPARE[j][$k]), c[j][$k], keep)
            };
        }
        let (cx, cy, cd, cw) = (q!(0), q!(1), q!(2), q!(3));
        dd[j] = cd;
        for h in 0..2 {
            macro_rules! half {
                ($v:expr) => {
                    if h == 0 {
                        _mm256_cvtps_pd(_mm256_castps256_ps128($v))
                    } else {
                        _mm256_cvtps_pd(_mm256_extractf128_ps::<1>($v))
                    }
                };
            }
            let w = _mm256_div_pd(_mm256_set1_pd(1.0), half!(cw));
            let rx = _mm256_mul_pd(
                _mm256_mul_pd(
                    _mm256_add_pd(_mm256_mul_pd(half!(cx), w), _mm256_set1_pd(1.0)),
                    _mm256_set1_pd(0.5),
                ),
                _mm256_set1_pd(view.wv),
            );
            let ry = _mm256_mul_pd(
                _mm256_mul_pd(
                    _mm256_sub_pd(_mm256_set1_pd(1.0), _mm256_mul_pd(half!(cy), w)),
                    _mm256_set1_pd(0.5),
                ),
                _mm256_set1_pd(view.hv),
            );
            let (x, y) = (_mm256_mul_pd(rx, s), _mm256_mul_pd(ry, s));
            let inside = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_LT_OQ>(abs!(x), small),
                _mm256_cmp_pd::<_CMP_LT_OQ>(abs!(y), small),
            );
            big |= ((!_mm256_movemask_pd(inside) as u32) & 0xf) << (4 * h);
            iw[j][h] = w;
            rxs[j][h] = rx;
            rys[j][h] = ry;
            vxs[j][h] = round4(x);
            vys[j][h] = round4(y);
        }
    }
    for l in 0..L {
        if big & (1 << l) != 0 && fate[l] == 1 {
            fate[l] = 2;
        }
    }
    // SAFETY: each transmute is between two arrays of plain numbers of the same size (checked
    // by `transmute`), the vector halves in lane order: lanes 0-3 then 4-7.
    unsafe {
        Front {
            fate,
            iw: std::mem::transmute::<[[__m256d; 2]; 3], [[f64; L]; 3]>(iw),
            rx: std::mem::transmute::<[[__m256d; 2]; 3], [[f64; L]; 3]>(rxs),
            ry: std::mem::transmute::<[[__m256d; 2]; 3], [[f64; L]; 3]>(rys),
            vx: std::mem::transmute::<[[__m128i; 2]; 3], [[i32; L]; 3]>(vxs),
            vy: std::mem::transmute::<[[__m128i; 2]; 3], [[i32; L]; 3]>(vys),
            dd: std::mem::transmute::<[__m256; 3], [[f32; L]; 3]>(dd),
        }
    }
}

/// [`round_small`] of four lanes (AVX2): the same truncation, fraction and adjustment, in f64
/// (exact: the values are integers below 2^31 in magnitude), for |x| < [`SMALL`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn round4(x: std::arch::x86_64::__m256d) -> std::arch::x86_64::__m128i {
    use std::arch::x86_64::*;
    let t = _mm256_cvtepi32_pd(_mm256_cvttpd_epi32(x));
    let frac = _mm256_sub_pd(x, t);
    let one = _mm256_set1_pd(1.0);
    let up = _mm256_and_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(frac, _mm256_set1_pd(0.5)), one);
    let down = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(frac, _mm256_set1_pd(-0.5)), one);
    _mm256_cvttpd_epi32(_mm256_sub_pd(_mm256_add_pd(t, up), down))
}

/// Magnitude below which [`round_small`] is `round_i32`.
const SMALL: f64 = (1u64 << 30) as f64;

/// `round_i32(x)` for |x| < [`SMALL`] (snapping inside the guard band gives |x| <= 2^29), in i32
/// arithmetic, which vectorises: the truncation is exact in range, and so is `x - t`. Out of
/// range the result is meaningless (wrapping, never a panic) and the caller does not use it.
#[inline(always)]
fn round_small(x: f64) -> i32 {
    let t = x as i32;
    let frac = x - t as f64;
    t.wrapping_add((frac >= 0.5) as i32)
        .wrapping_sub((frac <= -0.5) as i32)
}

#[cfg(test)]
mod round_tests {
    use super::round_i32;

    /// 20,000 deterministic values `at(u)` (u uniform in [0, 1), from xorshift64 seeded with
    /// `seed`), each followed by the half nearest it away from zero and that half's two
    /// neighbours.
    fn spread(seed: u64, at: impl Fn(f64) -> f64) -> Vec<f64> {
        let mut v = seed;
        let mut xs = Vec::new();
        for _ in 0..20000 {
            v ^= v << 13;
            v ^= v >> 7;
            v ^= v << 17;
            let x = at((v >> 11) as f64 / (1u64 << 53) as f64);
            let h = x.trunc() + 0.5f64.copysign(x);
            xs.extend([
                x,
                h,
                f64::from_bits(h.to_bits() + 1),
                f64::from_bits(h.to_bits() - 1),
            ]);
        }
        xs
    }

    /// The AVX2 snapping (`round4`) gives `round_small`'s (and so `round_i32`'s) results on
    /// every value below `SMALL` in magnitude: halves, their neighbours, zeros, and a spread.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn round4_matches_round_small() {
        use super::{SMALL, round_small, round4};
        use std::arch::x86_64::*;
        if crate::fast::Isa::detect() != crate::fast::Isa::Avx2 {
            eprintln!("no AVX2 on this CPU: round4 is never used");
            return;
        }
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
        ];
        xs.extend(spread(0x243f6a8885a308d3, |u| {
            (u * 2.0 - 1.0) * (SMALL - 1.0)
        }));
        #[target_feature(enable = "avx2")]
        fn four(x: &[f64]) -> [i32; 4] {
            // SAFETY: reads four f64 of `x` and writes the four i32 of `r`.
            let mut r = [0i32; 4];
            unsafe {
                let v = _mm256_loadu_pd(x.as_ptr());
                _mm_storeu_si128(r.as_mut_ptr() as *mut __m128i, round4(v));
            }
            r
        }
        for c in xs.chunks_exact(4) {
            // SAFETY: the CPU has AVX2 (checked above).
            let got = unsafe { four(c) };
            for (x, g) in c.iter().zip(got) {
                assert_eq!(g, round_small(*x), "round4({x:e})");
                assert_eq!(g, round_i32(*x), "round4({x:e}) against round_i32");
            }
        }
    }

    /// Same results as `f64::round` then the saturating cast, on halves, near-halves, the i32
    /// limits, huge values, infinities and NaN.
    #[test]
    fn round_i32_matches_round_then_cast() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4503599627370495.5,
            -4503599627370495.5,
            4503599627370497.0,
            2147483647.4,
            2147483647.5,
            -2147483648.5,
            -2147483649.0,
            1e19,
            -1e19,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
            f64::MIN,
        ];
        // A deterministic spread of ordinary values and their neighbours.
        xs.extend(spread(0x9e3779b97f4a7c15, |u| u * 2e6 - 1e6));
        for x in xs {
            assert_eq!(round_i32(x), x.round() as i32, "x = {x:e}");
        }
    }
}

#[cfg(test)]
mod batch_tests {
    use super::*;
    use crate::scene::{Camera, Projection};

    fn key(t: &RasterTri) -> Vec<u64> {
        let mut k: Vec<u64> = t.v.iter().flatten().map(|&x| x as u32 as u64).collect();
        k.extend(t.bbox.iter().map(|&x| x as u32 as u64));
        k.extend(t.origin.iter().map(|&x| x as u32 as u64));
        k.extend(t.planes.iter().flatten().map(|x| x.to_bits() as u64));
        k.extend(t.bary.iter().flatten().map(|x| x.to_bits() as u64));
        k.extend([t.source as u64, t.mode as u64, t.front as u64]);
        k
    }

    fn camera(projection: Projection) -> Camera {
        Camera {
            eye: glam::DVec3::ZERO,
            target: glam::DVec3::new(0.0, 0.0, -1.0),
            up: glam::DVec3::Y,
            projection,
            width: 97,
            height: 61,
            near: 0.1,
            far: 100.0,
        }
    }

    /// xorshift64: deterministic test input.
    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// `setup_batch` emits what `setup_polygon` emits for each of its triangles, bit for bit, in
    /// order: for perspective and orthographic views, 1 and 4 samples per pixel, batches of every
    /// length, and triangles of every kind (inside, crossing the near plane and the image edge,
    /// behind the eye, off the image, huge, tiny, slivers, repeated vertices, zero face normal).
    #[test]
    fn batch_setup_is_the_scalar_setup_bit_for_bit() {
        let mut rng = Rng(0x2545f4914f6cdd1d);
        let mut checked = 0;
        for projection in [
            Projection::Perspective { fov_y_deg: 60.0 },
            Projection::Orthographic { height: 3.0 },
        ] {
            for k in [1, 2] {
                let view = View::new(&camera(projection), k);
                for round in 0..400 {
                    let len = 1 + round % BATCH;
                    let mut srcs = Vec::new();
                    for i in 0..len {
                        let kind = (round * 7 + i * 3) % 9;
                        let (scale, spread) = match kind {
                            0 => (0.05, 1.0), // small, in view
                            1 => (3.0, 2.0),  // large: crosses the image edge, often the near plane
                            2 => (1e-4, 1.0), // tiny
                            3 => (1e5, 1.0),  // huge: the guard band
                            4 => (0.5, 30.0), // anywhere, behind the eye too
                            _ => (0.2, 1.5),
                        };
                        let c = [
                            (rng.unit() - 0.5) * 2.0 * spread,
                            (rng.unit() - 0.5) * 2.0 * spread,
                            -(rng.unit() * 4.0 * spread) + 0.5,
                        ];
                        let mut p = [[0.0f32; 3]; 3];
                        for v in &mut p {
                            for a in 0..3 {
                                v[a] = c[a] + (rng.unit() - 0.5) * scale;
                            }
                        }
                        match kind {
                            6 => p[2] = p[1],                                          // repeated vertex
                            7 => p[2] = [0.5 * (p[0][0] + p[1][0]), p[1][1], p[1][2]], // sliver
                            _ => {}
                        }
                        let face = if kind == 8 { [0.0; 3] } else { [0.0, 0.0, 1.0] };
                        srcs.push(SourceTri {
                            p,
                            n: [[0.0; 3]; 3],
                            face,
                            colour: [[0.0; 3]; 3],
                            material: 0,
                            shading: [Shading::Flat, Shading::Gouraud, Shading::Phong][i % 3],
                            // Some marked hidden: their back faces are dropped, the same way on
                            // the lane-wise and the scalar path.
                            hidden_back: i % 5 == 1,
                        });
                    }
                    let first = 1000 * round;
                    if round == 0 {
                        // An empty batch sets up nothing.
                        let mut none = 0;
                        let mut none_tris = Vec::new();
                        setup_batch::<false>(&view, &[], first, &mut none_tris);
                        none += none_tris.len();
                        assert_eq!(none, 0);
                    }
                    let mut batch = Vec::new();
                    let mut tris = Vec::new();
                    setup_batch::<false>(&view, &srcs, first, &mut tris);
                    batch.extend(tris.iter().map(key));
                    #[cfg(target_arch = "x86_64")]
                    if crate::fast::Isa::detect() == crate::fast::Isa::Avx2 {
                        // The AVX2 build's batch (`setup_batch::<true>`), through a function
                        // compiled for AVX2 as the renderer's entry point is.
                        #[target_feature(enable = "avx2,fma")]
                        fn avx2(v: &View, s: &[SourceTri], first: usize, t: &mut Vec<RasterTri>) {
                            setup_batch::<true>(v, s, first, t)
                        }
                        let mut t2 = Vec::new();
                        // SAFETY: the CPU has AVX2 and FMA (checked just above).
                        unsafe { avx2(&view, &srcs, first, &mut t2) };
                        assert_eq!(
                            t2.iter().map(key).collect::<Vec<_>>(),
                            tris.iter().map(key).collect::<Vec<_>>(),
                            "AVX2 batch differs"
                        );
                    }
                    let mut scalar = Vec::new();
                    for (i, s) in srcs.iter().enumerate() {
                        if s.face == [0.0; 3] {
                            continue;
                        }
                        let e = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                        let v = [0, 1, 2].map(|j| ClipVertex {
                            c: view.clip(s.p[j]),
                            bary: e[j],
                        });
                        setup_polygon(&view, (first + i) as u32, s.shading, &v, &mut |t| {
                            if t.front || !s.hidden_back {
                                scalar.push(key(&t))
                            }
                        });
                    }
                    assert_eq!(batch, scalar, "{projection:?}, k {k}, round {round}");
                    checked += scalar.len();
                }
            }
        }
        // Most of them are drawn (the comparison is not of empty lists).
        assert!(checked > 2000, "{checked}");
    }
}
