//! The tile rasterizer: integer edge functions with the top-left rule, 8 x 8 block trivial
//! accept / reject, 8 samples per step, depth test before any shading, then shading in full
//! 8-lane batches.
//!
//! A tile is drawn in two phases. *Visibility*: every binned triangle is rasterized into the
//! tile's depth and triangle-id buffers (z-buffer: a sample takes the triangle if its depth key
//! is strictly nearer, so ties keep the first drawn, `GL_LESS`; painter's order: the last drawn
//! wins, in draw order). The z-buffer takes the front-facing triangles first and then the
//! back-facing ones, each tested first against the farthest depth held in the 8 x 8 blocks it
//! touches and skipped when it is farther everywhere ([`hidden`]); a back face that does run
//! takes an equal depth from a triangle drawn after it, so the winner of every sample is the one
//! draw order gives (nearest key, then smallest draw index). Nothing is shaded yet. *Shading*:
//! each run of 4 x 2 pixels is shaded once, for whichever triangles won its samples: the lanes of
//! each triangle get that triangle's interpolated attributes, then one kernel call shades all
//! eight. This is the early depth test taken to its end: no sample is shaded twice, and small
//! triangles (a 13-pixel triangle covers a few lanes of a run) do not waste the kernel's lanes. The
//! image is the same as drawing and shading in order, because the colour of a sample depends
//! only on the triangle that wins it.
//!
//! Coverage (docs/conventions.md#coverage-and-the-top-left-rule) is decided with exact integer
//! arithmetic on snapped coordinates: for the edge a -> b of a positively oriented triangle, `E(p)
//! = dx (p.y - a.y) - dy (p.x - a.x)` (i64, fixed point), and a sample is covered when `E + bias >=
//! 0` for all three edges, with `bias = 0` on top edges (dy = 0, dx > 0: horizontal, triangle below
//! in y-down raster space) and left edges (dy < 0: triangle to the right) and `bias = -1`
//! elsewhere, which turns `>= 0` into `> 0`. Hence a mesh tiling a region covers each sample
//! exactly once.
//!
//! Each tile (64 x 64 pixels) is rasterized by one thread from its own bins, into its own
//! buffers, in draw order: the image is the same bits for any number of threads.

// Lane-wise loops index several arrays in step; that form is what LLVM vectorises cleanly.
#![allow(clippy::needless_range_loop)]

use super::bin::BACK;
use super::kernels::{Shader, shade};
use super::setup::{RasterTri, SUBPIXEL, View};
use super::simd::{F8, Fx, I8, J8, LANES, M8, Mx, V8, Vx};
use crate::scene::Shading;

/// Tile side in pixels.
pub const TILE: usize = 64;
/// Block side in pixels (trivial accept / reject unit).
pub const BLOCK: usize = 8;

/// What the tiles read about each source triangle (index = index in `scene.triangles`).
/// In C order: what setup reads (positions, shading mode, back-face flag) first, in its first
/// 40 bytes, which also hold all that a frame of a prepared scene writes once the other fields
/// are kept (`render::place`); then the rest of what the per-pixel shading of a Phong triangle
/// reads (up to byte 92); the vertex colours (flat and Gouraud) last; 128 bytes in all, which
/// [`prefetch_source`] asks for ahead of use.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
pub struct SourceTri {
    /// Camera-relative positions.
    pub p: [[f32; 3]; 3],
    pub shading: Shading,
    /// Its object is certified ([`super::solid`]) and the frame's camera passed the check, so
    /// setup drops the triangle when it is back-facing: no sample can show it.
    pub hidden_back: bool,
    pub material: u32,
    /// Unit face normal (P1 - P3) x (P2 - P3).
    pub face: [f32; 3],
    /// Vertex normals (unit; the face normal where the scene has none).
    pub n: [[f32; 3]; 3],
    /// Gouraud: the three vertex colours; flat: the colour in slot 0.
    pub colour: [[f32; 3]; 3],
}

const _: () = assert!(std::mem::size_of::<SourceTri>() == 128);

/// Asks the memory system for the shading data of `src` now, while the tile still rasterizes:
/// the source triangles are read in the shading phase at scattered addresses (a tile's
/// triangles are a sparse subset of the scene's), and each first read was a cache miss that
/// stalled the pixel loop. A hint only: it changes no result.
#[inline(always)]
fn prefetch_source(src: &SourceTri) {
    prefetch(src);
}

/// Asks the memory system for every cache line of `*v` (a hint that never faults and changes no
/// result).
#[inline(always)]
fn prefetch<T>(v: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = v as *const T as *const i8;
        let size = std::mem::size_of::<T>();
        if size == 0 {
            return;
        }
        let mut at = 0;
        while at < size {
            // SAFETY: prefetching is a hint that never faults; p + at is inside `*v`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.add(at)) };
            at += 64;
        }
        // SAFETY: as above; the last byte of `*v` (its line when `*v` straddles one more).
        unsafe { _mm_prefetch::<_MM_HINT_T0>(p.add(size - 1)) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

/// How many triangles ahead the tile loops ask for a raster triangle ([`prefetch`]): the
/// setup triangles (140 bytes each, ~4.6 MB for the 32,752 that setup keeps of the peer
/// benchmark's 81,920) are long out of cache when a tile reads them, and the first read of each
/// was the largest single stall of the visibility phase in `perf annotate`.
const AHEAD: usize = 4;

/// Binned setup results of one run of consecutive primitives.
#[derive(Debug, Default)]
pub struct Chunk {
    pub tris: Vec<RasterTri>,
    /// CSR bins: the triangles of tile t are `items[offsets[t]..offsets[t + 1]]`, in draw order,
    /// each an index into `tris` with [`super::bin::BACK`] set for a back-facing triangle.
    pub offsets: Vec<u32>,
    pub items: Vec<u32>,
    /// Binning's per-tile write positions (kept only for its memory).
    pub fill: Vec<u32>,
}

/// Everything a tile reads.
pub struct Frame<'a> {
    pub view: View,
    pub shader: &'a Shader,
    pub sources: &'a [SourceTri],
    pub chunks: &'a [Chunk],
    pub depth_test: bool,
    /// Z-buffer in plain draw order (no front-first pass, no hierarchical rejection).
    pub draw_order: bool,
    /// Coverage counting: alpha counts the triangles covering each sample (no depth test).
    pub count: bool,
    /// Every tile shaded by the general loop ([`FastOptions::mixed_tiles`](super::FastOptions)).
    pub mixed_tiles: bool,
    pub background: [f32; 3],
    pub tiles_x: usize,
}

impl Frame<'_> {
    /// The raster triangle of a tile list entry (chunk, index in chunk).
    #[inline(always)]
    fn tri(&self, (c, i): (u32, u32)) -> &RasterTri {
        &self.chunks[c as usize].tris[i as usize]
    }

    /// Whether the z-buffer takes a tile's front faces first and tests its back faces against
    /// them (see `tile_row`), rather than drawing in plain order.
    #[inline(always)]
    fn front_first(&self) -> bool {
        self.depth_test && !self.draw_order
    }
}

/// One tile's working buffers (allocated once per worker).
pub struct TileBuf {
    col: [Vec<f32>; 3],
    depth: Vec<f32>,
    /// Winning triangle per sample: index into `tris`, or `NONE`.
    id: Vec<u32>,
    /// Coverage (1) or, when counting, the number of covering triangles.
    cov: Vec<f32>,
    acc: [Vec<f32>; 4],
    /// The tile's triangles in draw order: (chunk, index in chunk).
    tris: Vec<(u32, u32)>,
    /// Indices into `tris` of the front-facing triangles, then of the back-facing ones, each in
    /// draw order (z-buffer visibility only).
    front: Vec<u32>,
    back: Vec<u32>,
    /// Per 8 x 8 block of the tile: the farthest depth key it holds (`-inf` while any sample
    /// of the block is empty).
    hiz: [f32; (TILE / BLOCK) * (TILE / BLOCK)],
    /// The back-facing entries of `tris` whose visibility ran (not [`hidden`]) in this pass.
    ran_back: Vec<u32>,
    /// Per entry of `tris`: its shading data for this pass, written before the shading phase
    /// for every triangle that can hold a sample (see [`prepare_all`]); the entries of the
    /// others are left from earlier tiles and never read. Only grows.
    prepared: Vec<Prepared>,
    /// Set by the shading phase when a colour it computed is not finite (infinite or NaN): only
    /// then does the image write look for the pixel that holds it.
    non_finite: bool,
}

const NONE: u32 = u32::MAX;

impl TileBuf {
    pub fn new() -> TileBuf {
        let v = || vec![0.0f32; TILE * TILE];
        TileBuf {
            col: [v(), v(), v()],
            depth: v(),
            id: vec![NONE; TILE * TILE],
            cov: v(),
            acc: [v(), v(), v(), v()],
            tris: Vec::new(),
            front: Vec::new(),
            back: Vec::new(),
            hiz: [f32::NEG_INFINITY; (TILE / BLOCK) * (TILE / BLOCK)],
            ran_back: Vec::new(),
            prepared: Vec::new(),
            non_finite: false,
        }
    }
}

impl Default for TileBuf {
    fn default() -> Self {
        Self::new()
    }
}

#[derive(Clone, Copy)]
struct Edge {
    /// E at the tile's first sample (bias included).
    e0: i64,
    step_x: i64,
    step_y: i64,
}

/// A triangle's shading data for one tile and sample pass.
#[derive(Clone, Copy)]
struct Prepared {
    /// Planes Q, U1, U2 at tile-local pixel (x, y): (c + a x + b y) as f32 + lane offset. A
    /// fourth, zero entry pads each to one 4-lane f64 vector ([`planes_avx2`]).
    pc: [f64; 4],
    pa: [f64; 4],
    pb: [f64; 4],
    lane: [F8; 3],
    /// (A0, A1 - A0, A2 - A0) of colour, position and normal at the raster vertices; the
    /// position only in orthographic views (zero in perspective, where [`Rays`] gives it).
    attrs: [[[f32; 3]; 3]; 3],
    face: [f32; 3],
    material: u32,
    mode: Shading,
}

impl Prepared {
    /// A flat triangle's shading data: its one colour (in `attrs[0][0]`), no planes.
    fn flat(colour: [f32; 3], face: [f32; 3], material: u32) -> Prepared {
        Prepared {
            pc: [0.0; 4],
            pa: [0.0; 4],
            pb: [0.0; 4],
            lane: [F8::ZERO; 3],
            attrs: [[colour, [0.0; 3], [0.0; 3]], [[0.0; 3]; 3], [[0.0; 3]; 3]],
            face,
            material,
            mode: Shading::Flat,
        }
    }
}

/// Renders one row of tiles (`ty`) into `out` (the image rows of that tile row, full width, in
/// the image's pixel type). Returns the index in those rows of the first (row-major) pixel
/// holding a non-finite value, if any.
/// `AVX`: compiled into the AVX2 entry point, which runs only on a CPU that has AVX2
/// ([`super::Isa::Avx2`]); the hottest loop then uses AVX2 instructions directly
/// (`rows_avx2`).
#[inline(always)]
pub fn tile_row<const S: u8, const R: bool, const A: bool, const AVX: bool>(
    f: &Frame,
    ty: usize,
    mut out: TileOut,
    buf: &mut TileBuf,
) -> Option<usize> {
    let mut bad: Option<usize> = None;
    let width = f.view.width as usize;
    let height = f.view.height as usize;
    let y0 = ty * TILE;
    let th = TILE.min(height - y0);
    for tx in 0..f.tiles_x {
        let x0 = tx * TILE;
        let tw = TILE.min(width - x0);
        let tile = ty * f.tiles_x + tx;
        let k = f.view.k as usize;
        let passes = k * k;
        // The tile's triangles, and the front- and back-facing ones among them, without a
        // branch on the facing (it follows the mesh's order, which a predictor cannot): each
        // index is written to both lists and only the one it belongs to grows.
        let total: usize = f
            .chunks
            .iter()
            .map(|ch| (ch.offsets[tile + 1] - ch.offsets[tile]) as usize)
            .sum();
        buf.tris.resize(total, (0, 0));
        buf.front.resize(total, 0);
        buf.back.resize(total, 0);
        let (mut j, mut nf, mut nb) = (0, 0, 0);
        for (c, chunk) in f.chunks.iter().enumerate() {
            let (a, b) = (
                chunk.offsets[tile] as usize,
                chunk.offsets[tile + 1] as usize,
            );
            for &i in &chunk.items[a..b] {
                buf.tris[j] = (c as u32, i & !BACK);
                buf.front[nf] = j as u32;
                buf.back[nb] = j as u32;
                let back = (i & BACK != 0) as usize;
                nf += 1 - back;
                nb += back;
                j += 1;
            }
        }
        buf.front.truncate(nf);
        buf.back.truncate(nb);
        for pass in 0..passes {
            let s = [pass % k, pass / k];
            buf.depth.fill(f32::NEG_INFINITY);
            if f.count {
                buf.cov.fill(0.0);
            }
            buf.id.fill(NONE);
            if f.front_first() {
                // Front-facing triangles first, in draw order, then the back-facing ones, in
                // draw order, each first tested against the farthest depth of the blocks it
                // touches (skipped when nearer nowhere). The image is the draw-order z-buffer's
                // (GL_LESS: the nearest key wins, ties keep the first drawn): a sample's winner
                // is the triangle of largest key and, among equal keys, smallest draw index,
                // whatever the order of processing, provided a later-processed triangle also
                // takes a sample on an equal key when it was drawn earlier. Among the
                // front-facing ones (processed in draw order) that never happens; a back-facing
                // one uses that rule (`ORDERED` below). For a closed mesh seen from outside,
                // most back faces are hidden behind front faces and cost a few comparisons.
                let sources = f.sources;
                for n in 0..buf.front.len() {
                    if let Some(&a) = buf.front.get(n + AHEAD) {
                        prefetch(f.tri(buf.tris[a as usize]));
                    }
                    let j = buf.front[n];
                    let t = f.tri(buf.tris[j as usize]);
                    prefetch_source(&sources[t.source as usize]);
                    visibility::<false, AVX>(f, t, j, [x0, y0], [tw, th], s, buf);
                }
                buf.ran_back.clear();
                if !buf.back.is_empty() {
                    far_depths(buf);
                    for n in 0..buf.back.len() {
                        if let Some(&a) = buf.back.get(n + AHEAD) {
                            prefetch(f.tri(buf.tris[a as usize]));
                        }
                        let j = buf.back[n];
                        let t = f.tri(buf.tris[j as usize]);
                        if !hidden(f, t, [x0, y0], [tw, th], s, &buf.hiz) {
                            buf.ran_back.push(j);
                            prefetch_source(&sources[t.source as usize]);
                            visibility::<true, AVX>(f, t, j, [x0, y0], [tw, th], s, buf);
                        }
                    }
                }
            } else {
                // Painter's order (the last drawn wins), coverage counting, and the z-buffer
                // when asked for plain draw order.
                for j in 0..buf.tris.len() as u32 {
                    visibility::<false, AVX>(
                        f,
                        f.tri(buf.tris[j as usize]),
                        j,
                        [x0, y0],
                        [tw, th],
                        s,
                        buf,
                    );
                }
            }
            if !f.count {
                let kind = prepare_all(f, [x0, y0], s, buf);
                let kind = if f.mixed_tiles {
                    TileKind::Mixed {
                        phong: kind.has_phong(),
                    }
                } else {
                    kind
                };
                // Only a tile with Phong triangles reads the rays (not flat or Gouraud ones).
                let rays = if kind.has_phong() {
                    Rays::new(&f.view, [x0, y0], s)
                } else {
                    None
                };
                match kind {
                    TileKind::Phong(mat) => {
                        shading::<S, R, A, PHONG_ONE, AVX>(f, [tw, th], mat, rays, buf)
                    }
                    TileKind::Gouraud => {
                        shading::<S, R, A, GOURAUD_ONLY, AVX>(f, [tw, th], 0, None, buf)
                    }
                    TileKind::Mixed { .. } => {
                        shading::<S, R, A, MIXED, AVX>(f, [tw, th], 0, rays, buf)
                    }
                }
            }
            if passes > 1 {
                let bg = f.background;
                if pass == 0 {
                    for a in &mut buf.acc {
                        a.fill(0.0);
                    }
                }
                for i in 0..TILE * TILE {
                    let c = buf.id[i] != NONE;
                    for ch in 0..3 {
                        buf.acc[ch][i] += if c { buf.col[ch][i] } else { bg[ch] };
                    }
                    buf.acc[3][i] += if c { 1.0 } else { 0.0 };
                }
            }
        }
        // The last (or only) pass's buffers, or the sums over the passes.
        let found = match &mut out {
            TileOut::F64(o) => write_tile::<_, AVX>(f, buf, o, [x0, tw, th], passes),
            TileOut::F32(o) => write_tile::<_, AVX>(f, buf, o, [x0, tw, th], passes),
            TileOut::U8(o) => write_tile::<_, AVX>(f, buf, o, [x0, tw, th], passes),
        };
        if let Some(i) = found {
            bad = Some(bad.map_or(i, |b| b.min(i)));
        }
    }
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of x86_64. Orders the streaming stores of `write_pixels` before
    // whatever follows (the image is read by other threads after the parallel loop).
    unsafe {
        std::arch::x86_64::_mm_sfence()
    };
    bad
}

/// The image rows of one row of tiles, in the pixel type of the image rendered into.
pub enum TileOut<'a> {
    F64(&'a mut [[f64; 4]]),
    F32(&'a mut [[f32; 4]]),
    U8(&'a mut [[u8; 4]]),
}

/// Writes the finished tile at image column `x0`, `tw` x `th` pixels, from `buf` into `out` (the
/// image rows of its row of tiles): the colour of each covered sample or the background (one
/// sample pass), the mean over `passes` passes (several), or the coverage counts. Returns the
/// index in `out` of the first (row-major) pixel holding a non-finite value, if any.
/// `AVX`: as in [`tile_row`]; a pixel type with an AVX2 row loop ([`OutPixel::row_avx2`]) then
/// writes a one-pass tile's rows with it.
#[inline(always)]
fn write_tile<P: OutPixel, const AVX: bool>(
    f: &Frame,
    buf: &TileBuf,
    out: &mut [P],
    [x0, tw, th]: [usize; 3],
    passes: usize,
) -> Option<usize> {
    let width = f.view.width as usize;
    let bg = f.background;
    let mut bad: Option<usize> = None;
    let mut note = |at: usize, found: Option<usize>| {
        if let Some(x) = found {
            bad = Some(bad.map_or(at + x, |b| b.min(at + x)));
        }
    };
    if passes > 1 {
        let inv = 1.0 / passes as f64;
        for y in 0..th {
            let at = y * width + x0;
            let px = |x: usize| {
                let i = y * TILE + x;
                [
                    buf.acc[0][i] as f64 * inv,
                    buf.acc[1][i] as f64 * inv,
                    buf.acc[2][i] as f64 * inv,
                    buf.acc[3][i] as f64 * inv,
                ]
            };
            note(at, write_pixels::<P, true>(&mut out[at..at + tw], px));
        }
        return bad;
    }
    // Branches hoisted out of the pixel loop and rows zipped with the tile's buffers, so the
    // loop is a straight store. A pixel holds a shaded colour, the background or a coverage
    // count: only the first two can be non-finite, and the shading phase has said whether any of
    // its colours was, so the pixels are searched only then (a per-pixel test of the f64 values
    // cost 4% of a frame).
    let bgp = [bg[0] as f64, bg[1] as f64, bg[2] as f64, 0.0];
    let check = buf.non_finite || bg.iter().any(|c| !c.is_finite());
    for y in 0..th {
        let at = y * width + x0;
        let row = &mut out[at..at + tw];
        let t = y * TILE..y * TILE + tw;
        if f.count {
            let cov = &buf.cov[t];
            note(
                at,
                write_pixels::<P, false>(row, |x| [0.0, 0.0, 0.0, cov[x] as f64]),
            );
            continue;
        }
        let (r, g, b, id) = (
            &buf.col[0][t.clone()],
            &buf.col[1][t.clone()],
            &buf.col[2][t.clone()],
            &buf.id[t],
        );
        let px = |x: usize| {
            if id[x] != NONE {
                [r[x] as f64, g[x] as f64, b[x] as f64, 1.0]
            } else {
                bgp
            }
        };
        #[cfg(target_arch = "x86_64")]
        if AVX && !check {
            // SAFETY: AVX is true only in the AVX2 entry point, which runs only on a CPU that
            // has AVX2 (`Isa::detect`).
            let done = unsafe { P::row_avx2(row, [r, g, b], id, bg) };
            if done > 0 {
                // The rest of the row (fewer than 8 pixels) by the portable loop; every value
                // is finite (`check` is false), so there is nothing to note.
                write_pixels::<P, false>(&mut row[done..], |x| px(done + x));
                continue;
            }
        }
        note(
            at,
            if check {
                write_pixels::<P, true>(row, px)
            } else {
                write_pixels::<P, false>(row, px)
            },
        );
    }
    bad
}

/// A pixel type the tiles write: [f64; 4] ([`crate::image_io::Image`]), [f32; 4]
/// ([`crate::image_io::ImageF32`]) or [u8; 4] ([`crate::image_io::ImageU8`]). The values given
/// are f32 results (exact in the first two types) or, multi-sampled, f64 means of f32 sums
/// (rounded once to f32 in an f32 image); an 8-bit image holds their linear PNG codes
/// ([`crate::image_io::png_pixel`]).
pub trait OutPixel: Copy + Send + Sync {
    /// The pixel holding `v`.
    fn from_f64(v: [f64; 4]) -> Self;
    /// Stores `v` at `p` with streaming stores (written without first being read into the cache).
    ///
    /// # Safety
    /// `p` must be valid for writing one pixel and aligned to 16 bytes or to the pixel's size,
    /// whichever is smaller.
    #[cfg(target_arch = "x86_64")]
    unsafe fn stream(p: *mut Self, v: Self);
    /// Writes the first pixels of one row of a one-pass tile, every value finite, in groups of
    /// eight: pixel x is `[r[x], g[x], b[x], 1]` where `id[x]` holds a triangle, else `[bg, 0]`,
    /// the values [`write_tile`]'s portable loop writes, in the same bits. Returns how many it
    /// wrote (`dst.len()` rounded down to a multiple of 8; the caller writes the rest), or 0 when
    /// this pixel type has no such loop or `dst` is not 16-byte aligned.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (as the AVX2 entry point's CPU has); `col` and `id` hold
    /// at least `dst.len()` values.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn row_avx2(dst: &mut [Self], col: [&[f32]; 3], id: &[u32], bg: [f32; 3]) -> usize {
        let _ = (dst, col, id, bg);
        0
    }
}

impl OutPixel for [f64; 4] {
    #[inline(always)]
    fn from_f64(v: [f64; 4]) -> Self {
        v
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn stream(p: *mut Self, v: Self) {
        use std::arch::x86_64::{_mm_set_pd, _mm_stream_pd};
        let p = p as *mut f64;
        // SAFETY: the pixel's four f64 at p are writable (the caller's promise); p and p + 2 are
        // 16-byte aligned (p is).
        unsafe {
            _mm_stream_pd(p, _mm_set_pd(v[1], v[0]));
            _mm_stream_pd(p.add(2), _mm_set_pd(v[3], v[2]));
        }
    }
}

impl OutPixel for [f32; 4] {
    #[inline(always)]
    fn from_f64(v: [f64; 4]) -> Self {
        v.map(|c| c as f32)
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn stream(p: *mut Self, v: Self) {
        use std::arch::x86_64::{_mm_set_ps, _mm_stream_ps};
        // SAFETY: the pixel's four f32 at p are writable and 16-byte aligned (the caller's
        // promise).
        unsafe { _mm_stream_ps(p as *mut f32, _mm_set_ps(v[3], v[2], v[1], v[0])) };
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn row_avx2(dst: &mut [Self], col: [&[f32]; 3], id: &[u32], bg: [f32; 3]) -> usize {
        if !(dst.as_ptr() as usize).is_multiple_of(16) {
            return 0;
        }
        // SAFETY: the CPU has AVX2 and the slices are long enough (the caller's promise); dst
        // is 16-byte aligned (checked).
        unsafe { f32_row_avx2(dst, col, id, bg) }
    }
}

impl OutPixel for [u8; 4] {
    #[inline(always)]
    fn from_f64(v: [f64; 4]) -> Self {
        crate::image_io::png_pixel(v, crate::scene::Encoding::Linear)
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn stream(p: *mut Self, v: Self) {
        use std::arch::x86_64::_mm_stream_si32;
        // SAFETY: the pixel's four bytes at p are writable and 4-byte aligned (the caller's
        // promise).
        unsafe { _mm_stream_si32(p as *mut i32, i32::from_ne_bytes(v)) };
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn row_avx2(dst: &mut [Self], col: [&[f32]; 3], id: &[u32], bg: [f32; 3]) -> usize {
        if !(dst.as_ptr() as usize).is_multiple_of(16) {
            return 0;
        }
        // SAFETY: the CPU has AVX2 and FMA and the slices are long enough (the caller's
        // promise); dst is 16-byte aligned (checked).
        unsafe { u8_row_avx2(dst, col, id, bg) }
    }
}

/// [`OutPixel::row_avx2`] for an 8-bit image: eight pixels at a time, each channel's eight f32
/// values clamped to [0, 1] and rounded to round(255 v), the round half away from zero of
/// [`crate::image_io::encode`] (of the value widened to f64, where 255 v is exact), then packed
/// into RGBA bytes and written as two 16-byte streaming stores. The rounding stays in f32 and is
/// made exact: k = floor(fma(v, 255, 0.5)) is the code or one more (the fused sum is rounded
/// once, and rounding is monotonic, so it lands on the integer above the code only when rounded
/// up onto it), and the sign of fma(v, 255, 0.5 - k), exact since a rounding keeps the sign of a
/// nonzero value, says which. Without that correction, some values would be a code too high: the
/// fused sum's rounding error (up to 2^-17, half an ulp below 256) exceeds the distance of
/// 255 v + 0.5 below an integer for some f32 values (the unit test finds them, the first at
/// v = 1.96e-3, and asserts that there are such values). The same codes as the portable loop's
/// [`OutPixel::from_f64`] (`tests/fast_kernels.rs`; the unit test `u8_codes_are_the_pngs`
/// checks every f32 value near every code's boundary, and fails without the correction).
///
/// # Safety
/// The CPU must have AVX2 and FMA; `dst` is 16-byte aligned; `col` and `id` hold at least
/// `dst.len()` values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn u8_row_avx2(dst: &mut [[u8; 4]], col: [&[f32]; 3], id: &[u32], bg: [f32; 3]) -> usize {
    use std::arch::x86_64::*;
    let n = dst.len();
    assert!(col.iter().all(|c| c.len() >= n) && id.len() >= n);
    let p = dst.as_mut_ptr() as *mut __m128i;
    let none = _mm256_set1_epi32(NONE as i32);
    let opaque = _mm256_set1_epi32(0xff00_0000u32 as i32);
    let bgv = [
        _mm256_set1_ps(bg[0]),
        _mm256_set1_ps(bg[1]),
        _mm256_set1_ps(bg[2]),
    ];
    let (c255, half) = (_mm256_set1_ps(255.0), _mm256_set1_ps(0.5));
    let mut x = 0;
    while x + LANES <= n {
        // SAFETY: x + 8 <= n, within every slice (asserted above); p + x / 4 is dst[x], 16-byte
        // aligned (dst is, and x is a multiple of 8), and the 32 bytes from there are
        // dst[x..x + 8].
        unsafe {
            let empty = _mm256_cmpeq_epi32(
                _mm256_loadu_si256(id.as_ptr().add(x) as *const __m256i),
                none,
            );
            let mut px = _mm256_andnot_si256(empty, opaque);
            let mut code = [_mm256_setzero_si256(); 3];
            for k in 0..3 {
                let v = _mm256_blendv_ps(
                    _mm256_loadu_ps(col[k].as_ptr().add(x)),
                    bgv[k],
                    _mm256_castsi256_ps(empty),
                );
                let v = _mm256_min_ps(_mm256_max_ps(v, _mm256_setzero_ps()), _mm256_set1_ps(1.0));
                let up = _mm256_floor_ps(_mm256_fmadd_ps(v, c255, half));
                let over = _mm256_cmp_ps::<_CMP_LT_OQ>(
                    _mm256_fmadd_ps(v, c255, _mm256_sub_ps(half, up)),
                    _mm256_setzero_ps(),
                );
                // `over` is -1 in the lanes where `up` is one above the code.
                code[k] = _mm256_add_epi32(_mm256_cvttps_epi32(up), _mm256_castps_si256(over));
            }
            px = _mm256_or_si256(px, code[0]);
            px = _mm256_or_si256(px, _mm256_slli_epi32::<8>(code[1]));
            px = _mm256_or_si256(px, _mm256_slli_epi32::<16>(code[2]));
            let o = p.add(x / 4);
            _mm_stream_si128(o, _mm256_castsi256_si128(px));
            _mm_stream_si128(o.add(1), _mm256_extracti128_si256::<1>(px));
        }
        x += LANES;
    }
    x
}

/// [`OutPixel::row_avx2`] for an f32 image: eight pixels at a time, the tile's planar colours and
/// ids turned into RGBA pixels with in-register shuffles (a 4 x 4 transpose in each 128-bit half)
/// and written as streaming stores. Returns how many pixels it wrote; the last `dst.len() % 8` are
/// left to the caller's portable loop. That loop put each pixel together from scalar loads
/// (`vinsertps`) and converted the background from f64 every time; this one is measurably faster
/// (`benches/README.md`). The values are copied, not computed, so they are the portable loop's bits
/// (`tests/fast_kernels.rs`).
///
/// # Safety
/// The CPU must have AVX2; `dst` is 16-byte aligned; `col` and `id` hold at least `dst.len()`
/// values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn f32_row_avx2(dst: &mut [[f32; 4]], col: [&[f32]; 3], id: &[u32], bg: [f32; 3]) -> usize {
    use std::arch::x86_64::*;
    let n = dst.len();
    assert!(col.iter().all(|c| c.len() >= n) && id.len() >= n);
    let p = dst.as_mut_ptr() as *mut f32;
    let none = _mm256_set1_epi32(NONE as i32);
    let one = _mm256_set1_ps(1.0);
    let bgv = [
        _mm256_set1_ps(bg[0]),
        _mm256_set1_ps(bg[1]),
        _mm256_set1_ps(bg[2]),
    ];
    let mut x = 0;
    while x + LANES <= n {
        // SAFETY: x + 8 <= n, within every slice (asserted above); p + 4x is dst[x], 16-byte
        // aligned, and the 32 f32 from there are dst[x..x + 8].
        unsafe {
            let empty = _mm256_castsi256_ps(_mm256_cmpeq_epi32(
                _mm256_loadu_si256(id.as_ptr().add(x) as *const __m256i),
                none,
            ));
            let [r, g, b] = [0, 1, 2]
                .map(|k| _mm256_blendv_ps(_mm256_loadu_ps(col[k].as_ptr().add(x)), bgv[k], empty));
            let a = _mm256_andnot_ps(empty, one);
            // rg01 = [r0 g0 r1 g1 | r4 g4 r5 g5], and so on; then [r g b a] of pixels 0 and 4,
            // 1 and 5, 2 and 6, 3 and 7.
            let rg01 = _mm256_unpacklo_ps(r, g);
            let rg23 = _mm256_unpackhi_ps(r, g);
            let ba01 = _mm256_unpacklo_ps(b, a);
            let ba23 = _mm256_unpackhi_ps(b, a);
            let q = [
                _mm256_shuffle_ps::<0x44>(rg01, ba01),
                _mm256_shuffle_ps::<0xEE>(rg01, ba01),
                _mm256_shuffle_ps::<0x44>(rg23, ba23),
                _mm256_shuffle_ps::<0xEE>(rg23, ba23),
            ];
            let o = p.add(4 * x);
            for (k, v) in q.iter().enumerate() {
                _mm_stream_ps(o.add(4 * k), _mm256_castps256_ps128(*v));
                _mm_stream_ps(o.add(16 + 4 * k), _mm256_extractf128_ps::<1>(*v));
            }
        }
        x += LANES;
    }
    x
}

/// Writes `px(x)` to `dst[x]` for every x and, when `CHECK`, returns the first x whose value is
/// not finite (checked on the values as they are stored, not read back; without `CHECK`, the
/// caller knows that every value is finite and None is returned). On x86-64 with a
/// 16-byte-aligned row (what the allocator gives a large image), the pixels go out as streaming
/// stores: the image is written without first being read into the cache, and without evicting
/// the triangles and bins the other tiles still need (plain stores: 0.90x a frame).
#[inline(always)]
fn write_pixels<P: OutPixel, const CHECK: bool>(
    dst: &mut [P],
    px: impl Fn(usize) -> [f64; 4],
) -> Option<usize> {
    let mut any = 0u64;
    let n = dst.len();
    #[cfg(target_arch = "x86_64")]
    if (dst.as_ptr() as usize).is_multiple_of(16) {
        let p = dst.as_mut_ptr();
        for x in 0..n {
            let v = px(x);
            if CHECK {
                any |= non_finite(v);
            }
            // SAFETY: x < dst.len(), so p + x is dst[x], borrowed mutably; it is 16-byte aligned
            // (p is, and a pixel is 16 or 32 bytes) or, a pixel of 4 bytes, 4-byte aligned.
            unsafe { P::stream(p.add(x), P::from_f64(v)) };
        }
        return (any != 0).then(|| first_non_finite(n, px));
    }
    for (x, d) in dst.iter_mut().enumerate() {
        let v = px(x);
        if CHECK {
            any |= non_finite(v);
        }
        *d = P::from_f64(v);
    }
    (any != 0).then(|| first_non_finite(n, px))
}

/// The tiles' image write alone, for the write-limit benchmark (`membw_stream` in
/// `benches/fast.rs`): every pixel of the `width`-wide f64 image `pixels` set to `v` through
/// [`write_pixels`], the tiles' own store loop, in the tiles' pieces (rows of 64-pixel segments,
/// a row of tiles per parallel task) on all threads.
#[doc(hidden)]
pub fn fill_as_tiles(pixels: &mut [[f64; 4]], width: usize, v: [f64; 4]) {
    use rayon::prelude::*;
    pixels.par_chunks_mut(TILE * width).for_each(|rows| {
        for row in rows.chunks_mut(width) {
            for piece in row.chunks_mut(TILE) {
                write_pixels::<_, false>(piece, |_| v);
            }
        }
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86_64; orders the streaming stores, as `tile_row` does.
        unsafe {
            std::arch::x86_64::_mm_sfence()
        };
    });
}

/// 1 when any of `v` is infinite or NaN (all exponent bits set), else 0; branch-free.
#[inline(always)]
fn non_finite(v: [f64; 4]) -> u64 {
    v.iter()
        .fold(0, |a, x| a | ((!x.to_bits() & EXP_MASK) == 0) as u64)
}

#[cold]
fn first_non_finite(n: usize, px: impl Fn(usize) -> [f64; 4]) -> usize {
    (0..n)
        .find(|&x| px(x).iter().any(|v| !v.is_finite()))
        .unwrap_or(0)
}

/// The exponent bits of an f64: all set for infinities and NaNs.
const EXP_MASK: u64 = 0x7ff0_0000_0000_0000;

/// Tile-local pixel (0, 0)'s sample, relative to the triangle's plane origin (virtual px).
#[inline(always)]
fn plane_origin(f: &Frame, t: &RasterTri, org: [usize; 2], s: [usize; 2]) -> (f64, f64) {
    let kf = f.view.k as f64;
    (
        (org[0] as f64 * kf + s[0] as f64 + 0.5) - t.origin[0] as f64,
        (org[1] as f64 * kf + s[1] as f64 + 0.5) - t.origin[1] as f64,
    )
}

/// The triangle's pixel range inside the tile (tile-local, inclusive: x0, y0, x1, y1), or None
/// when its bounding box misses the tile.
#[inline(always)]
fn local_box(t: &RasterTri, org: [usize; 2], size: [usize; 2]) -> Option<[i64; 4]> {
    let lx0 = (t.bbox[0] as i64 - org[0] as i64).max(0);
    let ly0 = (t.bbox[1] as i64 - org[1] as i64).max(0);
    let lx1 = (t.bbox[2] as i64 - org[0] as i64).min(size[0] as i64 - 1);
    let ly1 = (t.bbox[3] as i64 - org[1] as i64).min(size[1] as i64 - 1);
    (lx0 <= lx1 && ly0 <= ly1).then_some([lx0, ly0, lx1, ly1])
}

/// Plane `i` of `t` as the tiles evaluate it: (c, a, b) with value c + a x + b y at tile-local
/// pixel (x, y) of sample pass `s`, in f64 (rounded to f32 once per row or run by the callers).
#[inline(always)]
fn plane_at(f: &Frame, t: &RasterTri, i: usize, org: [usize; 2], s: [usize; 2]) -> [f64; 3] {
    let (px0, py0) = plane_origin(f, t, org, s);
    let kf = f.view.k as f64;
    let p = t.planes[i];
    [
        p[0] as f64 + p[1] as f64 * px0 + p[2] as f64 * py0,
        p[1] as f64 * kf,
        p[2] as f64 * kf,
    ]
}

/// Fills `buf.hiz`: per 8 x 8 block, the minimum (farthest) depth key over its samples.
#[inline(always)]
fn far_depths(buf: &mut TileBuf) {
    let per_row = TILE / BLOCK;
    for by in 0..per_row {
        for bx in 0..per_row {
            let mut m = F8::splat(f32::INFINITY);
            for r in 0..BLOCK {
                m = m.min(load(&buf.depth, (by * BLOCK + r) * TILE + bx * BLOCK));
            }
            buf.hiz[by * per_row + bx] = m.0.iter().fold(f32::INFINITY, |a, &b| a.min(b));
        }
    }
}

/// Relative bound on the error of a depth key as the tiles compute it (`depth_row` in
/// [`visibility`]) against the exact plane value: the row value is rounded to f32 once
/// (2^-24 of its magnitude), the lane step once and its multiple once (2^-24 each of at most
/// 8 |a|), and the sum once (2^-24): four roundings of magnitudes below
/// M = |c| + 72 |a| + 64 |b|, hence at most 2^-22 M. Taken four times larger (2^-20 M): a
/// triangle is skipped only when even then it is farther than every sample it could cover.
const KEY_ERR_REL: f64 = 1.0 / (1u64 << 20) as f64;

/// True when `t` is strictly farther than every depth held in the blocks its bounding box
/// touches in this tile, so that it can take no sample (nor tie any): the largest key it can
/// have on a covered sample (the plane's maximum over the box, plus [`KEY_ERR_REL`]) is below
/// each block's farthest depth. Depths only grow nearer afterwards, so the test stays valid.
#[inline(always)]
fn hidden(
    f: &Frame,
    t: &RasterTri,
    org: [usize; 2],
    size: [usize; 2],
    s: [usize; 2],
    hiz: &[f32; (TILE / BLOCK) * (TILE / BLOCK)],
) -> bool {
    let Some([lx0, ly0, lx1, ly1]) = local_box(t, org, size) else {
        return true; // no sample in this tile
    };
    let per_row = TILE / BLOCK;
    let (bx0, bx1) = (lx0 as usize / BLOCK, lx1 as usize / BLOCK);
    let (by0, by1) = (ly0 as usize / BLOCK, ly1 as usize / BLOCK);
    let mut far = f32::INFINITY;
    for by in by0..=by1 {
        for bx in bx0..=bx1 {
            far = far.min(hiz[by * per_row + bx]);
        }
    }
    if far == f32::NEG_INFINITY {
        return false;
    }
    let [kc, ka, kb] = plane_at(f, t, 3, org, s);
    let x = if ka > 0.0 { lx1 } else { lx0 } as f64;
    let y = if kb > 0.0 { ly1 } else { ly0 } as f64;
    let top = kc + ka * x + kb * y;
    let m = kc.abs() + 72.0 * ka.abs() + 64.0 * kb.abs();
    top + KEY_ERR_REL * m < far as f64
}

/// Visibility phase for one triangle: coverage, depth test, id and depth writes. `ORDERED`:
/// the triangle is processed after triangles drawn later than itself, so it also takes a
/// sample whose key equals the held one when the holder was drawn later (a larger id).
#[inline(always)]
fn visibility<const ORDERED: bool, const AVX: bool>(
    f: &Frame,
    t: &RasterTri,
    id: u32,
    org: [usize; 2],
    size: [usize; 2],
    s: [usize; 2],
    buf: &mut TileBuf,
) {
    let k = f.view.k as i64;
    let Some([lx0, ly0, lx1, ly1]) = local_box(t, org, size) else {
        return;
    };
    // Fixed-point position of the sample of tile-local pixel (0, 0) in this pass.
    let sx0 = ((org[0] as i64 * k) + s[0] as i64) * SUBPIXEL + SUBPIXEL / 2;
    let sy0 = ((org[1] as i64 * k) + s[1] as i64) * SUBPIXEL + SUBPIXEL / 2;
    let mut edges = [Edge {
        e0: 0,
        step_x: 0,
        step_y: 0,
    }; 3];
    for e in 0..3 {
        let a = t.v[e];
        let b = t.v[(e + 1) % 3];
        let dx = b[0] as i64 - a[0] as i64;
        let dy = b[1] as i64 - a[1] as i64;
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        let bias = if top_left { 0 } else { -1 };
        edges[e] = Edge {
            e0: dx * (sy0 - a[1] as i64) - dy * (sx0 - a[0] as i64) + bias,
            step_x: -dy * SUBPIXEL * k,
            step_y: dx * SUBPIXEL * k,
        };
    }
    // The 64-bit edge values' offsets over a row's eight lanes, for the paths that use them:
    // found only there, since the common path (a narrow triangle whose values fit in 32 bits,
    // in the AVX2 build) does not (`callgrind` counted these ramps at ~1.4% of the tile
    // function's instructions when every call found them).
    let lane_offsets = || edges.map(|edge| I8::ramp(0, edge.step_x));
    // Depth key plane: (c + a x + b y) as f32 + lane offset.
    let [kc, ka, kb] = plane_at(f, t, 3, org, s);
    let klane = F8::ramp(0.0, ka as f32);
    let ids = U8::splat(id);
    let depth_row =
        |bx: usize, y: usize| F8::splat((kc + ka * bx as f64 + kb * y as f64) as f32) + klane;
    let (ly0, ly1) = (ly0 as usize, ly1 as usize);
    // The rows `ys` of the 8-sample window at tile-local column `bx` by `rows_avx2`, from the
    // 32-bit edge values `row` at the window's first sample of row `ys[0]`. Only the edges in
    // `cut` are tested; the callers pass the others (>= 0 over the whole window) with `row` 0, and
    // have checked that the tested edges' values fit.
    #[cfg(target_arch = "x86_64")]
    let avx_rows = |buf: &mut TileBuf, bx: usize, ys: [usize; 2], row: [i32; 3], cut: [bool; 3]| {
        // An edge that does not cut the window is tested as the constant 0 (>= 0: covered).
        let step = |e: usize, s: i64| if cut[e] { s as i32 } else { 0 };
        let rows = Rows8 {
            bx,
            ys,
            valid: size[0].saturating_sub(bx).min(LANES),
            row,
            step: [0, 1, 2].map(|e| step(e, edges[e].step_y)),
            step_x: [0, 1, 2].map(|e| step(e, edges[e].step_x)),
            id,
            key: [kc, ka, kb],
            key_lane: klane.0,
            depth_test: f.depth_test,
        };
        debug_assert!(AVX);
        // SAFETY: called only when AVX is true, i.e. in the AVX2 entry point, which runs only
        // after the CPU was found to have AVX2 (`Isa::detect`).
        unsafe { rows_avx2::<ORDERED>(&rows, buf) };
    };

    // Small triangles (most of a dense mesh: 81,920 triangles at 1024 x 1024 average ~10 px):
    // when the bounding box is at most eight pixels wide, one 8-lane window per row covers it,
    // so walk the rows directly instead of the 8 x 8 blocks (which would evaluate each row
    // twice when the box straddles a block boundary, and test the block corners first). The
    // window may extend past the box: samples outside the box are outside the triangle's convex
    // hull, so the edge functions reject them exactly as the block path does. Same coverage,
    // same order of writes, same bits.
    if lx1 - lx0 < LANES as i64 {
        let bx = (lx0 as usize).min(TILE - LANES);
        let valid_x = M8::first(size[0].saturating_sub(bx).min(LANES));
        let mut row = [0i64; 3];
        for e in 0..3 {
            row[e] = edges[e].e0 + bx as i64 * edges[e].step_x + ly0 as i64 * edges[e].step_y;
        }
        // The edge values over the window (8 samples by the box's rows) are at most
        // |E(first)| + 7 |step_x| + rows |step_y| in magnitude (E is linear): when that is below
        // 2^30 for all three edges, the same integers are computed in 32-bit lanes, eight to a
        // register instead of four, with no 64-to-32-bit mask packing. Exact either way.
        let rows = (ly1 - ly0) as i64;
        let fits = (0..3).all(|e| {
            row[e].abs() + (LANES as i64 - 1) * edges[e].step_x.abs() + rows * edges[e].step_y.abs()
                < 1 << 30
        });
        if fits {
            #[cfg(target_arch = "x86_64")]
            if AVX && !f.count {
                avx_rows(buf, bx, [ly0, ly1], row.map(|v| v as i32), [true; 3]);
                return;
            }
            let mut r32 = [0i32; 3];
            let mut step = [0i32; 3];
            let mut lanes = [J8::splat(0); 3];
            for e in 0..3 {
                r32[e] = row[e] as i32;
                step[e] = edges[e].step_y as i32;
                lanes[e] = J8::ramp(0, edges[e].step_x as i32);
            }
            for y in ly0..=ly1 {
                let mut cov = valid_x;
                for e in 0..3 {
                    cov = cov & (J8::splat(r32[e]) + lanes[e]).non_negative();
                    r32[e] += step[e];
                }
                samples::<ORDERED>(f, buf, bx, y, cov, ids, depth_row);
            }
            return;
        }
        let lane_e = lane_offsets();
        for y in ly0..=ly1 {
            let mut cov = valid_x;
            for e in 0..3 {
                cov = cov & (I8::splat(row[e]) + lane_e[e]).non_negative();
                row[e] += edges[e].step_y;
            }
            samples::<ORDERED>(f, buf, bx, y, cov, ids, depth_row);
        }
        return;
    }

    let lane_e = lane_offsets();
    let bx0 = (lx0 as usize / BLOCK) * BLOCK;
    let by0 = (ly0 / BLOCK) * BLOCK;
    let mut by = by0;
    while by <= ly1 {
        let mut bx = bx0;
        while bx as i64 <= lx1 {
            // Edge values at the block's first sample, and their extremes over the block.
            let mut reject = false;
            // The edges with a negative value somewhere in the block.
            let mut cut = [false; 3];
            let mut eb = [0i64; 3];
            for (e, edge) in edges.iter().enumerate() {
                let v = edge.e0 + bx as i64 * edge.step_x + by as i64 * edge.step_y;
                eb[e] = v;
                let span = (BLOCK as i64 - 1) * edge.step_x;
                let spany = (BLOCK as i64 - 1) * edge.step_y;
                let lo = v + span.min(0) + spany.min(0);
                let hi = v + span.max(0) + spany.max(0);
                // As assignments, not branches (an `if` setting `cut[e]` compiled to a branch
                // that cachegrind's simulator counted mispredicted at 28% of its runs).
                reject |= hi < 0;
                cut[e] = lo < 0;
            }
            // Only the rows of the block inside the triangle's bounding box.
            let r0 = ly0.saturating_sub(by);
            let r1 = (ly1 - by).min(BLOCK - 1);
            #[cfg(target_arch = "x86_64")]
            if AVX && !f.count && !reject {
                // The block's rows in 32-bit lanes when their edge values provably fit (as in
                // the narrow path); a fully covered block gives `valid` lanes from the edge test
                // too (all its values are >= 0).
                let bound = |e: usize, row: i64| {
                    row.abs()
                        + (LANES as i64 - 1) * edges[e].step_x.abs()
                        + (r1 - r0) as i64 * edges[e].step_y.abs()
                };
                let row = [0, 1, 2].map(|e| eb[e] + r0 as i64 * edges[e].step_y);
                if (0..3).all(|e| bound(e, row[e]) < 1 << 30) {
                    avx_rows(
                        buf,
                        bx,
                        [by + r0, by + r1],
                        row.map(|v| v as i32),
                        [true; 3],
                    );
                    bx += BLOCK;
                    continue;
                }
                // Far inside a large triangle the values pass 2^30, and such blocks had gone to
                // the 64-bit rows below. An edge that does not cut the block (all its values
                // over it are >= 0) covers every sample of it, so it is tested as the constant
                // 0, whatever the size of its values; the rows run in 32-bit lanes when the
                // edges that do cut it fit. A cut edge's values over the block lie in [lo, hi]
                // with lo < 0 <= hi, so they are at most hi - lo = 7 (|step_x| + |step_y|) in
                // magnitude, and `bound` adds at most as much again: this holds for every edge
                // with |dx| + |dy| under 2^30 / (14 x 256 x 256) = 1,170 px (one sample a
                // pixel). The same integers' signs either way, so the same coverage and bits.
                // Tried only after the test above, which blocks of small triangles pass: done
                // first for every block, it cost the 81,920-triangle peer scene ~1%.
                let row = [0, 1, 2].map(|e| if cut[e] { row[e] } else { 0 });
                if (0..3).all(|e| !cut[e] || bound(e, row[e]) < 1 << 30) {
                    avx_rows(buf, bx, [by + r0, by + r1], row.map(|v| v as i32), cut);
                    bx += BLOCK;
                    continue;
                }
            }
            if !reject {
                let valid_x = M8::first(size[0].saturating_sub(bx).min(LANES));
                for r in r0..=r1 {
                    let y = by + r;
                    // Only the edges that cut the block (none for a fully covered one).
                    let mut cov = valid_x;
                    for e in (0..3).filter(|&e| cut[e]) {
                        let row = eb[e] + r as i64 * edges[e].step_y;
                        cov = cov & (I8::splat(row) + lane_e[e]).non_negative();
                    }
                    samples::<ORDERED>(f, buf, bx, y, cov, ids, depth_row);
                }
            }
            bx += BLOCK;
        }
        by += BLOCK;
    }
}

/// What [`rows_avx2`] needs of a triangle's 8-sample window over some rows (a narrow triangle's
/// rows, or those of one 8 x 8 block of a wider one): the 32-bit edge values at the window's
/// first sample of row `ys[0]`, their steps per row and per lane, and the depth key plane.
#[cfg(target_arch = "x86_64")]
struct Rows8 {
    /// The window's first pixel column (tile-local); `valid` of its lanes are inside the tile.
    bx: usize,
    valid: usize,
    /// First and last row (inclusive).
    ys: [usize; 2],
    row: [i32; 3],
    step: [i32; 3],
    step_x: [i32; 3],
    id: u32,
    /// (c, a, b) of the depth key at tile-local pixels, and its f32 lane offsets.
    key: [f64; 3],
    key_lane: [f32; LANES],
    depth_test: bool,
}

/// The rows of [`visibility`] with 32-bit edge values (a narrow triangle's window, its commonest
/// case, or one 8 x 8 block of a wider triangle), written with AVX2 instructions: the same
/// integers, compares and f32 operations as the portable code (`J8` or `I8` coverage, then
/// [`samples`]), so the same bits. Written out because LLVM compiled the
/// portable form of this loop half scalar (lane masks assembled with `cmov` and `pinsrw`, the
/// 8-lane rows loaded and stored in pieces), about three times the instructions.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn rows_avx2<const ORDERED: bool>(r: &Rows8, buf: &mut TileBuf) {
    use std::arch::x86_64::*;
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let valid = _mm256_cmpgt_epi32(_mm256_set1_epi32(r.valid as i32), lane);
    let lanes = r
        .step_x
        .map(|s| _mm256_mullo_epi32(lane, _mm256_set1_epi32(s)));
    let ids = _mm256_set1_epi32(r.id as i32);
    // SAFETY: reads the LANES floats of `key_lane`.
    let key_lane = unsafe { _mm256_loadu_ps(r.key_lane.as_ptr()) };
    let [kc, ka, kb] = r.key;
    let mut e = r.row;
    for y in r.ys[0]..=r.ys[1] {
        // A lane is covered when all three edge values are >= 0: none has its sign bit set.
        let v0 = _mm256_add_epi32(_mm256_set1_epi32(e[0]), lanes[0]);
        let v1 = _mm256_add_epi32(_mm256_set1_epi32(e[1]), lanes[1]);
        let v2 = _mm256_add_epi32(_mm256_set1_epi32(e[2]), lanes[2]);
        let neg = _mm256_srai_epi32::<31>(_mm256_or_si256(_mm256_or_si256(v0, v1), v2));
        let cov = _mm256_andnot_si256(neg, valid);
        for k in 0..3 {
            e[k] += r.step[k];
        }
        // No early exit for a row with no covered lane (as `samples` has): its depths and ids
        // are loaded and stored back unchanged. Whether a row of the window is empty depends on
        // the triangle's shape, so the branch mispredicts often (Cachegrind's branch simulator,
        // `--branch-sim=yes`), and a frame is faster without it (`benches/README.md`).
        let base = y * TILE + r.bx;
        let held_id = buf.id[base..base + LANES].as_mut_ptr();
        // SAFETY: `held_id` points at LANES u32 of `buf.id` (the slice above).
        let old_ids = unsafe { _mm256_loadu_si256(held_id as *const __m256i) };
        let pass = if r.depth_test {
            let held = buf.depth[base..base + LANES].as_mut_ptr();
            let key = _mm256_add_ps(
                _mm256_set1_ps((kc + ka * r.bx as f64 + kb * y as f64) as f32),
                key_lane,
            );
            // SAFETY: `held` points at LANES f32 of `buf.depth` (the slice above).
            let old = unsafe { _mm256_loadu_ps(held) };
            let mut nearer = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(key, old));
            if ORDERED {
                let tie = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_EQ_OQ>(key, old));
                let earlier = _mm256_cmpgt_epi32(old_ids, ids);
                nearer = _mm256_or_si256(nearer, _mm256_and_si256(tie, earlier));
            }
            let pass = _mm256_and_si256(cov, nearer);
            let d = _mm256_blendv_ps(old, key, _mm256_castsi256_ps(pass));
            // Through `opaque`, as in `write_row`: LLVM had folded this load-blend-store into a
            // masked store (`vmaskmovps`), microcoded on AMD Zen; the instruction after it took
            // 31% of this function's samples in `perf annotate`.
            // SAFETY: as for the load (`opaque` returns `held` unchanged).
            unsafe { _mm256_storeu_ps(opaque(held), d) };
            pass
        } else {
            cov
        };
        let new_ids = _mm256_blendv_epi8(old_ids, ids, pass);
        // SAFETY: as for the load of `old_ids`.
        unsafe { _mm256_storeu_si256(held_id as *mut __m256i, new_ids) };
    }
}

/// The visibility writes of one row of eight samples starting at tile-local pixel (bx, y), of
/// which `cov` are covered: coverage count, or depth test (key from `depth_row`) then id,
/// depth and coverage writes.
#[inline(always)]
fn samples<const ORDERED: bool>(
    f: &Frame,
    buf: &mut TileBuf,
    bx: usize,
    y: usize,
    cov: M8,
    ids: U8,
    depth_row: impl Fn(usize, usize) -> F8,
) {
    if !cov.any() {
        return;
    }
    let base = y * TILE + bx;
    if f.count {
        let c = load(&buf.cov, base) + F8::ONE;
        store(&mut buf.cov, base, cov, c);
        return;
    }
    let pass = if f.depth_test {
        let key = depth_row(bx, y);
        let held = load(&buf.depth, base);
        let mut nearer = key.gt(held);
        if ORDERED {
            // Ids are draw-order indices below 2^31 wherever a key is held (an empty sample
            // holds -inf, which every finite key beats): a signed compare is exact.
            nearer = nearer | (key.eq(held) & ids.lt(load_u(&buf.id, base)));
        }
        let pass = cov & nearer;
        store(&mut buf.depth, base, pass, key);
        pass
    } else {
        cov
    };
    store_u(&mut buf.id, base, pass, ids);
}

/// Writes `buf.prepared[j]` for every triangle j of the tile that can hold a sample after
/// visibility: with the front-first z-buffer ([`Frame::front_first`]), the front-facing ones and
/// the back-facing ones whose visibility ran (`buf.ran_back`); otherwise all. Done before the
/// shading phase rather than on first use inside it: the lookup of a lazily prepared entry and its
/// unpredictable first-use branch sat at the head of every (triangle, run) merge. A triangle whose
/// bounding box touches the tile but that covers none of its samples is prepared for nothing (11%
/// of the front-facing visits on the peer benchmark's sphere).
///
/// Returns what the prepared triangles have in common ([`TileKind`]), for the shading phase to
/// take the loop made for it.
#[inline(always)]
fn prepare_all(f: &Frame, org: [usize; 2], s: [usize; 2], buf: &mut TileBuf) -> TileKind {
    if buf.prepared.len() < buf.tris.len() {
        let blank = Prepared::flat([0.0; 3], [0.0; 3], 0);
        buf.prepared.resize(buf.tris.len(), blank);
    }
    let TileBuf {
        tris,
        front,
        ran_back,
        prepared,
        ..
    } = buf;
    // Whether every prepared triangle so far is Phong-shaded with material `mat` (None: none
    // prepared yet), and whether every one is Gouraud-shaded. Each entry is written in place and
    // read back: passed by value through a closure, the Gouraud and flat frames measured 0.96x
    // (`benches/README.md`).
    let mut mat: Option<u32> = None;
    let mut phong = true;
    let mut gouraud = true;
    let mut any_phong = false;
    let mut note = |p: &Prepared| {
        phong &= p.mode == Shading::Phong && mat.is_none_or(|m| m == p.material);
        gouraud &= p.mode == Shading::Gouraud;
        any_phong |= p.mode == Shading::Phong;
        mat = Some(p.material);
    };
    if f.front_first() {
        for &j in front.iter().chain(ran_back.iter()) {
            prepared[j as usize] = prepare(f, f.tri(tris[j as usize]), org, s);
            note(&prepared[j as usize]);
        }
    } else {
        for (j, &t) in tris.iter().enumerate() {
            prepared[j] = prepare(f, f.tri(t), org, s);
            note(&prepared[j]);
        }
    }
    match mat {
        Some(m) if phong => TileKind::Phong(m),
        Some(_) if gouraud => TileKind::Gouraud,
        _ => TileKind::Mixed { phong: any_phong },
    }
}

/// What the triangles prepared for a tile have in common ([`prepare_all`]), which picks the
/// instance of [`shading`] that runs (its `K`).
#[derive(Clone, Copy, Debug)]
enum TileKind {
    /// All Phong-shaded, of this one material ([`PHONG_ONE`]).
    Phong(u32),
    /// All Gouraud-shaded, of any materials: their colours were shaded at the vertices
    /// ([`GOURAUD_ONLY`]).
    Gouraud,
    /// Anything else, or nothing prepared ([`MIXED`]); `phong`: some triangle is Phong-shaded.
    Mixed { phong: bool },
}

impl TileKind {
    /// Whether some prepared triangle is Phong-shaded (the shading phase then needs [`Rays`]).
    fn has_phong(self) -> bool {
        match self {
            TileKind::Phong(_) => true,
            TileKind::Gouraud => false,
            TileKind::Mixed { phong } => phong,
        }
    }
}

/// [`shading`]'s general loop: any mix of shading modes and materials.
const MIXED: u8 = 0;
/// [`shading`]'s loop for a tile of Phong triangles of one material.
const PHONG_ONE: u8 = 1;
/// [`shading`]'s loop for a tile of Gouraud triangles.
const GOURAUD_ONLY: u8 = 2;

/// A triangle's shading data for one tile and sample pass ([`Prepared`]); a flat triangle's is
/// its colour alone ([`Prepared::flat`]).
#[inline(always)]
fn prepare(f: &Frame, t: &RasterTri, org: [usize; 2], s: [usize; 2]) -> Prepared {
    let src = &f.sources[t.source as usize];
    if t.mode == Shading::Flat {
        return Prepared::flat(src.colour[0], src.face, src.material);
    }
    let mut pc = [0.0; 4];
    let mut pa = [0.0; 4];
    let mut pb = [0.0; 4];
    let mut lane = [F8::ZERO; 3];
    for i in 0..3 {
        [pc[i], pa[i], pb[i]] = plane_at(f, t, i, org, s);
        lane[i] = run_offsets(pa[i], pb[i]);
    }
    let at = |vals: &[[f32; 3]; 3], j: usize| -> [f32; 3] {
        let b = t.bary[j];
        let mut r = [0.0; 3];
        for (c, rc) in r.iter_mut().enumerate() {
            *rc = b[0] * vals[0][c] + b[1] * vals[1][c] + b[2] * vals[2][c];
        }
        r
    };
    let tri = |vals: &[[f32; 3]; 3]| {
        let a = [at(vals, 0), at(vals, 1), at(vals, 2)];
        let d = |i: usize| [a[i][0] - a[0][0], a[i][1] - a[0][1], a[i][2] - a[0][2]];
        [a[0], d(1), d(2)]
    };
    let z = [[0.0; 3]; 3];
    let attrs = match src.shading {
        // In perspective the shading phase rebuilds positions from the pixels' rays ([`Rays`]).
        Shading::Phong if f.view.perspective => [z, z, tri(&src.n)],
        Shading::Phong => [z, tri(&src.p), tri(&src.n)],
        Shading::Gouraud => [tri(&src.colour), z, z],
        Shading::Flat => [[src.colour[0], [0.0; 3], [0.0; 3]], z, z],
    };
    Prepared {
        pc,
        pa,
        pb,
        lane,
        attrs,
        face: src.face,
        material: src.material,
        mode: src.shading,
    }
}

/// Width and height of a shading run: eight pixels in four columns by two rows, shaded with one
/// merge per triangle that won some of its samples. For the small triangles of a dense mesh a
/// 4 x 2 run meets fewer triangles than a row of eight (153k against 202k (triangle, run) pairs on
/// the 81,920-triangle sphere of the peer benchmark at 1024 x 1024) in about as many runs.
const RUN_W: usize = 4;
const RUN_H: usize = 2;
const _: () =
    assert!(RUN_W * RUN_H == LANES && TILE.is_multiple_of(RUN_W) && TILE.is_multiple_of(RUN_H));

/// A plane's offsets over the lanes of a run: lane l is at (l % RUN_W, l / RUN_W) from the run's
/// first pixel; `a x + b y` in f64, rounded to f32 once.
#[inline(always)]
fn run_offsets(a: f64, b: f64) -> F8 {
    let mut r = [0.0; LANES];
    for (l, v) in r.iter_mut().enumerate() {
        *v = (a * (l % RUN_W) as f64 + b * (l / RUN_W) as f64) as f32;
    }
    Fx(r)
}

/// The ids of the run whose first pixel is at `base` (lane l: row l / RUN_W, column l % RUN_W).
#[inline(always)]
fn load_run(v: &[u32], base: usize) -> U8 {
    const _: () = assert!(RUN_W == 4 && RUN_H == 2);
    let a = &v[base..base + 4];
    let b = &v[base + TILE..base + TILE + 4];
    U8([a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]])
}

/// The camera-relative position of a Phong sample in perspective, rebuilt from the sample's ray and
/// its view depth w = 1 / Q (Q: the winning triangle's own plane, evaluated for its barycentrics in
/// the merge anyway) instead of interpolated: `p = w d`, where `d` is the sample's ray scaled to
/// unit view depth, `-back + ((2 X / wv - 1) / sx) right + ((1 - 2 Y / hv) / sy) up` at virtual
/// raster (X, Y), the inverse of setup's projection (`View`). In exact arithmetic it is the same
/// point as the perspective-correct interpolation of the vertices' positions
/// (docs/conventions.md#shading-modes), for a merge one select of w in place of three two-term
/// interpolations and three selects, and `prepare` no longer interpolates the positions to the
/// raster vertices (the measured effect is in `benches/README.md`). The error bound changes form
/// (`tolerance::fast_phong_abs`): an error in Q scales p along its own ray, so V = -p / |p| keeps
/// its direction, and L moves by |p| dQ / Q.
///
/// w is clamped to [near, far]: the view depths a clipped triangle's vertices have (up to the
/// clipper's rounding), so a sample that snapping covers just outside its triangle, where the
/// extrapolated Q can be near zero or negative, still gets a point between the clip planes on its
/// ray, never an infinity (the interpolation clamps the barycentrics for the same reason).
/// Orthographic views interpolate (w is 1 there, and the position is not along one ray).
#[derive(Clone, Copy)]
struct Rays {
    /// `d` at tile-local pixel (0, 0) of the pass (f64), and its steps per pixel in x and y.
    d0: [f64; 3],
    dx: [f64; 3],
    dy: [f64; 3],
    /// `d`'s offsets over a run's lanes ([`run_offsets`] of the steps).
    lane: [F8; 3],
    near: f32,
    far: f32,
}

impl Rays {
    /// For the tile at pixel `org`, sample pass `s`; None in orthographic views.
    fn new(v: &View, org: [usize; 2], s: [usize; 2]) -> Option<Rays> {
        if !v.perspective {
            return None;
        }
        let kf = v.k as f64;
        let [r, u, b] = v.rot.map(|row| row.map(f64::from));
        let (sx, sy) = (v.sx as f64, v.sy as f64);
        // Virtual raster X = (org + x) k + s + 0.5 at tile-local pixel x; likewise Y.
        let nx = (org[0] as f64 * kf + s[0] as f64 + 0.5) * 2.0 / v.wv - 1.0;
        let ny = 1.0 - (org[1] as f64 * kf + s[1] as f64 + 0.5) * 2.0 / v.hv;
        let (gx, gy) = (2.0 * kf / (v.wv * sx), -2.0 * kf / (v.hv * sy));
        let d0 = std::array::from_fn(|c| -b[c] + nx / sx * r[c] + ny / sy * u[c]);
        let dx = r.map(|rc| gx * rc);
        let dy = u.map(|uc| gy * uc);
        let lane = std::array::from_fn(|c| run_offsets(dx[c], dy[c]));
        Some(Rays {
            d0,
            dx,
            dy,
            lane,
            near: v.near,
            far: v.far,
        })
    }

    /// The positions of the run whose first pixel is tile-local (bx, y), at view depths `w`.
    #[inline(always)]
    fn at(&self, bx: usize, y: usize, w: F8) -> V8 {
        let w = w.max(F8::splat(self.near)).min(F8::splat(self.far));
        let c = |c: usize| {
            let base = self.d0[c] + self.dx[c] * bx as f64 + self.dy[c] * y as f64;
            (F8::splat(base as f32) + self.lane[c]) * w
        };
        V8 {
            x: c(0),
            y: c(1),
            z: c(2),
        }
    }
}

/// Shading phase: every run of 4 x 2 pixels ([`RUN_W`], [`RUN_H`]), once. Each run's
/// attributes are merged on their own (a run meets fewer triangles than a wider one), but its
/// Phong lanes then wait for the next run with Phong lanes of the same material, and the two are
/// shaded by one 16-lane kernel call. The kernel is a long chain of dependent operations (two
/// normalisations, the light's distance and attenuation, pow); two independent
/// chains side by side keep the core busy where one left it waiting (1.05-1.08x a frame on the
/// peer benchmark). Lane-wise it is the same operations, so the same bits as shading each run
/// alone. The waiting run is held in locals: kept in an array of waiting runs (a generic count)
/// it measured 0.92-0.95x this, and returned from a per-run function as a struct 0.70-0.88x
/// (the run lived in memory and its lane selects became masked stores).
///
/// `K`: which triangles the tile holds ([`prepare_all`]'s [`TileKind`]). [`PHONG_ONE`]: all
/// Phong-shaded with material `tile_mat`, so the merges test no shading mode and no change of
/// material, and carry no flat or Gouraud colour (a Phong frame of the peer benchmark is
/// 1.07-1.09x faster than with `FastOptions::mixed_tiles`). [`GOURAUD_ONLY`]: all
/// Gouraud-shaded, so the merges test no shading mode and never reach the Phong code: no Phong
/// attributes carried, no run waits (under 1% a Gouraud frame, measured within one build).
/// [`MIXED`]: the general loop, which every tile takes under `mixed_tiles`. The lanes see the
/// same operations in each, so the same bits (`tests/fast_kernels.rs` compares the images).
#[inline(always)]
fn shading<const S: u8, const R: bool, const A: bool, const K: u8, const AVX: bool>(
    f: &Frame,
    size: [usize; 2],
    tile_mat: u32,
    rays: Option<Rays>,
    buf: &mut TileBuf,
) {
    // Lanes of some run whose colour came out infinite or NaN (for `buf.non_finite`).
    let mut non_finite = M8::NONE;
    // A run whose Phong lanes wait to be shaded with the next run's.
    let mut pend_p = V8::splat([0.0; 3]);
    let mut pend_n = V8::splat([0.0; 3]);
    let mut pend_face = V8::splat([0.0; 3]);
    let mut pend_phong = M8::NONE;
    let mut pend_mat = u32::MAX;
    let mut pend_colour = [F8::ZERO; 3];
    let mut pend_base = 0;
    for y in (0..size[1]).step_by(RUN_H) {
        for bx in (0..size[0]).step_by(RUN_W) {
            let base = y * TILE + bx;
            // Rows past the tile's height and columns past its width hold NONE (the buffers
            // are TILE x TILE and visibility writes only inside the tile).
            let ids = load_run(&buf.id, base);
            let left = ids.ne(NONE);
            if !left.any() {
                continue;
            }
            let mut colour = [F8::ZERO; 3];
            let mut p = V8::splat([0.0; 3]);
            // With `rays`: the Phong lanes' view depths, from which `p` is built ([`Rays`]).
            let mut w = F8::ZERO;
            let mut n = V8::splat([0.0; 3]);
            let mut face = V8::splat([0.0; 3]);
            let mut phong = M8::NONE;
            let mut phong_mat = u32::MAX;
            // The run's triangles in the order of their first lanes. In the general loop (which
            // flat tiles take) from `first_lanes`, all found at once: a flat merge is a few
            // selects, and finding each next triangle from the lanes the last one left had been
            // the critical path. The other loops take the lowest lane still to shade, and all
            // lanes of its id: their merges are long enough to hide that chain, and the extra
            // work of `first_lanes` measured 0.93-1.006x a Phong frame and 0.994-0.997x a
            // Gouraud one (two versions, `benches/README.md`). The same triangles in the same
            // order either way, so the same bits.
            let mut todo = if K == MIXED {
                first_lanes(ids, left).bits()
            } else {
                left.bits()
            };
            while todo != 0 {
                let id = ids.0[todo.trailing_zeros() as usize];
                let m = ids.eq(id);
                todo &= if K == MIXED { todo - 1 } else { !m.bits() };
                let pr = &buf.prepared[id as usize];
                // By reference: taken by value, LLVM copied the 108 bytes of attributes into
                // registers and stack slots at every merge instead of broadcasting each
                // coefficient from the entry where it is used (`perf annotate`).
                let [ca, pa, na] = &pr.attrs;
                if K == MIXED && pr.mode == Shading::Flat {
                    // One colour for the whole triangle: no planes, no attributes.
                    for ch in 0..3 {
                        colour[ch] = F8::select(m, F8::splat(ca[0][ch]), colour[ch]);
                    }
                    continue;
                }
                let [q, u1, u2] = planes::<AVX>(pr, bx, y);
                let inv_q = F8::ONE / q;
                let b1 = (u1 * inv_q).max(F8::ZERO).min(F8::ONE);
                let b2 = (u2 * inv_q).max(F8::ZERO).min(F8::ONE);
                let lerp1 = |a: &[[f32; 3]; 3], c: usize| {
                    F8::splat(a[0][c]) + b1 * F8::splat(a[1][c]) + b2 * F8::splat(a[2][c])
                };
                let lerp = |a: &[[f32; 3]; 3]| V8 {
                    x: lerp1(a, 0),
                    y: lerp1(a, 1),
                    z: lerp1(a, 2),
                };
                if K == GOURAUD_ONLY || (K == MIXED && pr.mode == Shading::Gouraud) {
                    let chans = if R { 3 } else { 1 };
                    for (ch, c) in colour.iter_mut().enumerate().take(chans) {
                        *c = F8::select(m, lerp1(ca, ch), *c);
                    }
                    if !R {
                        colour[1] = colour[0];
                        colour[2] = colour[0];
                    }
                    continue;
                }
                // Phong: lanes of one material are shaded together.
                if K == MIXED && phong.any() && pr.material != phong_mat {
                    if let Some(r) = &rays {
                        p = r.at(bx, y, w);
                    }
                    colour = shade_run::<S, R, A>(f.shader, phong_mat, [p, n, face], phong, colour);
                    phong = M8::NONE;
                }
                phong_mat = if K == PHONG_ONE {
                    tile_mat
                } else {
                    pr.material
                };
                if rays.is_some() {
                    w = F8::select(m, inv_q, w);
                } else {
                    p = V8::select(m, lerp(pa), p);
                }
                n = V8::select(m, lerp(na), n);
                face = V8::select(m, V8::splat(pr.face), face);
                phong = phong | m;
            }
            if phong.any() {
                if let Some(r) = &rays {
                    p = r.at(bx, y, w);
                }
                if pend_phong.any() && pend_mat == phong_mat {
                    // Both runs' Phong lanes in one 16-lane call.
                    let mat = &f.shader.materials[phong_mat as usize];
                    let c = shade::<S, R, A, { 2 * LANES }>(
                        f.shader,
                        mat,
                        join(pend_p, p),
                        join(pend_n, n),
                        join(pend_face, face),
                    );
                    for ch in 0..3 {
                        pend_colour[ch] = F8::select(pend_phong, half(c[ch], 0), pend_colour[ch]);
                        colour[ch] = F8::select(phong, half(c[ch], 1), colour[ch]);
                    }
                    store_run(buf, pend_base, &pend_colour, &mut non_finite);
                    store_run(buf, base, &colour, &mut non_finite);
                    pend_phong = M8::NONE;
                } else {
                    if pend_phong.any() {
                        let attrs = [pend_p, pend_n, pend_face];
                        let c = shade_run::<S, R, A>(
                            f.shader,
                            pend_mat,
                            attrs,
                            pend_phong,
                            pend_colour,
                        );
                        store_run(buf, pend_base, &c, &mut non_finite);
                    }
                    // This run waits for the next one.
                    pend_p = p;
                    pend_n = n;
                    pend_face = face;
                    pend_phong = phong;
                    pend_mat = phong_mat;
                    pend_colour = colour;
                    pend_base = base;
                }
            } else {
                store_run(buf, base, &colour, &mut non_finite);
            }
        }
    }
    if pend_phong.any() {
        let attrs = [pend_p, pend_n, pend_face];
        let c = shade_run::<S, R, A>(f.shader, pend_mat, attrs, pend_phong, pend_colour);
        store_run(buf, pend_base, &c, &mut non_finite);
    }
    buf.non_finite = non_finite.any();
}

/// The planes Q, U1, U2 of `pr` over the run whose first pixel is tile-local (bx, y): each
/// `(c + a bx + b y)` in f64, rounded to f32 and broadcast, plus its lane offsets.
#[inline(always)]
fn planes<const AVX: bool>(pr: &Prepared, bx: usize, y: usize) -> [F8; 3] {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        // SAFETY: AVX is true only in the AVX2 entry point, which runs only after the CPU was
        // found to have AVX2 (`Isa::detect`).
        return unsafe { planes_avx2(pr, bx as f64, y as f64) };
    }
    let plane = |i: usize| {
        F8::splat((pr.pc[i] + pr.pa[i] * bx as f64 + pr.pb[i] * y as f64) as f32) + pr.lane[i]
    };
    [plane(0), plane(1), plane(2)]
}

/// [`planes`] with AVX2 instructions: the three planes' f64 values as one 4-lane vector (the
/// same multiplications and additions in the same order, so the same bits), rounded together
/// and each lane broadcast by a permute. LLVM had compiled them one plane at a time (scalar
/// f64, a conversion and a broadcast each), and a portable 4-lane form measured 0.98x.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn planes_avx2(pr: &Prepared, bx: f64, y: f64) -> [F8; 3] {
    use std::arch::x86_64::*;
    // SAFETY: the loads read the 4-entry arrays `pc`, `pa`, `pb` and the 8-lane `lane` vectors
    // whole; the rest is register arithmetic (AVX2: the caller's contract).
    unsafe {
        let c = _mm256_loadu_pd(pr.pc.as_ptr());
        let a = _mm256_loadu_pd(pr.pa.as_ptr());
        let b = _mm256_loadu_pd(pr.pb.as_ptr());
        let v = _mm256_add_pd(
            _mm256_add_pd(c, _mm256_mul_pd(a, _mm256_set1_pd(bx))),
            _mm256_mul_pd(b, _mm256_set1_pd(y)),
        );
        let v = _mm256_castps128_ps256(_mm256_cvtpd_ps(v));
        let mut out = [F8::ZERO; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let s = _mm256_permutevar8x32_ps(v, _mm256_set1_epi32(i as i32));
            let r = _mm256_add_ps(s, _mm256_loadu_ps(pr.lane[i].0.as_ptr()));
            _mm256_storeu_ps(o.0.as_mut_ptr(), r);
        }
        out
    }
}

/// `colour` with the lanes `phong` of one run shaded (material `mat`, attributes
/// [position, normal, face normal]) by an 8-lane kernel call. By value and with a plain loop over
/// the channels (the same function with `[0, 1, 2].map` measured 0.96x a frame).
#[inline(always)]
fn shade_run<const S: u8, const R: bool, const A: bool>(
    sh: &Shader,
    mat: u32,
    [p, n, face]: [V8; 3],
    phong: M8,
    colour: [F8; 3],
) -> [F8; 3] {
    let c = shade::<S, R, A, LANES>(sh, &sh.materials[mat as usize], p, n, face);
    let mut colour = colour;
    for ch in 0..3 {
        colour[ch] = F8::select(phong, c[ch], colour[ch]);
    }
    colour
}

/// The colours of the run at `base`, through a whole-run buffer, one 8-lane store per channel
/// (`write_row`): with the colours stored half a run at a time, LLVM compiled the run's whole
/// shading four lanes wide (and so it did when the halves were stored straight from an AVX2
/// register: 5 million more instructions a Phong frame, 0.92x). The buffer is left uninitialised
/// and its rows are copied out after one bounds check per channel: zeroed and copied through
/// six checked slices, a call took ~75 instructions (`callgrind`), on every run.
#[inline(always)]
fn store_run(buf: &mut TileBuf, base: usize, colour: &[F8; 3], non_finite: &mut M8) {
    let mut run = std::mem::MaybeUninit::<[[f32; LANES]; 3]>::uninit();
    let run_p = run.as_mut_ptr().cast::<f32>();
    for (ch, c) in colour.iter().enumerate() {
        *non_finite = *non_finite | c.non_finite();
        // SAFETY: channel `ch`'s LANES floats lie inside `run` (3 x LANES floats).
        unsafe { write_lanes(run_p.add(ch * LANES), c.0) };
    }
    for (ch, col) in buf.col.iter_mut().enumerate() {
        // The run's last pixel, RUN_W - 1 columns right of and RUN_H - 1 rows below `base`.
        assert!(base + (RUN_H - 1) * TILE + RUN_W <= col.len());
        let p = col.as_mut_ptr();
        for r in 0..RUN_H {
            // SAFETY: row r of channel ch's lanes (written above) is RUN_W floats inside `run`;
            // its destination, RUN_W floats from `base + r TILE`, is inside `col` (the assert);
            // `run` is a local, so the two do not overlap. Read in place: moved out of the
            // `MaybeUninit` first, the buffer was copied whole on the stack.
            unsafe {
                let src = run_p.add(ch * LANES + r * RUN_W);
                std::ptr::copy_nonoverlapping(src, p.add(base + r * TILE), RUN_W)
            };
        }
    }
}

/// Two 8-lane vectors side by side as one of 16 lanes.
#[inline(always)]
fn join(a: V8, b: V8) -> Vx<{ 2 * LANES }> {
    let j = |a: F8, b: F8| {
        let mut r = [0.0; 2 * LANES];
        r[..LANES].copy_from_slice(&a.0);
        r[LANES..].copy_from_slice(&b.0);
        Fx(r)
    };
    Vx {
        x: j(a.x, b.x),
        y: j(a.y, b.y),
        z: j(a.z, b.z),
    }
}

/// Half `h` (lanes 8 h .. 8 h + 8) of a 16-lane vector.
#[inline(always)]
fn half(x: Fx<{ 2 * LANES }>, h: usize) -> F8 {
    let mut r = [0.0; LANES];
    r.copy_from_slice(&x.0[h * LANES..(h + 1) * LANES]);
    Fx(r)
}

/// The lanes of `left` whose id no earlier lane holds: each triangle of a run at its first lane.
/// Walking these in lane order visits the triangles in the order that repeatedly taking the lowest
/// lane not yet shaded (and all lanes of its id) would, so the merges and their results are the
/// same. But the next triangle is found without waiting on the last one's lane mask: that chain
/// (the id's load, its compare with the run and the mask as bits) had been the critical path of
/// a flat run's merges, and most of a flat tile's shading loop.
#[inline(always)]
fn first_lanes(ids: U8, left: M8) -> M8 {
    // LATER[j]: the lanes after lane j (a table: built in the loop, the masks were not folded).
    const LATER: [M8; LANES] = {
        let mut t = [Mx([0; LANES]); LANES];
        let mut j = 0;
        while j < LANES {
            let mut l = j + 1;
            while l < LANES {
                t[j].0[l] = -1;
                l += 1;
            }
            j += 1;
        }
        t
    };
    let mut seen = M8::NONE;
    for (j, later) in LATER.iter().enumerate().take(LANES - 1) {
        // Lanes after j that hold lane j's id.
        seen = seen | (ids.eq(ids.0[j]) & *later);
    }
    left & !seen
}

/// Eight u32 lanes (triangle ids).
#[derive(Clone, Copy)]
struct U8([u32; LANES]);

impl U8 {
    #[inline(always)]
    fn splat(v: u32) -> U8 {
        U8([v; LANES])
    }
    #[inline(always)]
    fn eq(self, v: u32) -> M8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = -((self.0[i] == v) as i32);
        }
        Mx(r)
    }
    #[inline(always)]
    fn ne(self, v: u32) -> M8 {
        !self.eq(v)
    }
    /// Lane-wise `self < o` as signed 32-bit integers.
    #[inline(always)]
    fn lt(self, o: U8) -> M8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = -(((self.0[i] as i32) < (o.0[i] as i32)) as i32);
        }
        Mx(r)
    }
}

#[inline(always)]
fn load_u(v: &[u32], at: usize) -> U8 {
    let mut r = [0; LANES];
    r.copy_from_slice(&v[at..at + LANES]);
    U8(r)
}

#[inline(always)]
fn store_u(v: &mut [u32], at: usize, m: M8, x: U8) {
    let old = load_u(v, at);
    let mut r = old.0;
    for i in 0..LANES {
        let mm = m.0[i] as u32;
        r[i] = (x.0[i] & mm) | (old.0[i] & !mm);
    }
    write_row(&mut v[at..at + LANES], r);
}

#[inline(always)]
fn load(v: &[f32], at: usize) -> F8 {
    let mut r = [0.0; LANES];
    r.copy_from_slice(&v[at..at + LANES]);
    Fx(r)
}

#[inline(always)]
fn store(v: &mut [f32], at: usize, m: M8, x: F8) {
    let old = load(v, at);
    let new = F8::select(m, x, old);
    write_row(&mut v[at..at + LANES], new.0);
}

/// Writes eight lanes with one plain (unmasked) vector store.
///
/// `store` and `store_u` are read-blend-write of a whole row. Left alone, LLVM folds
/// `store(select(m, x, load(p)), p)` into a masked store (`vmaskmovps`), which is microcoded and
/// slow on AMD Zen and defeats store-to-load forwarding on every x86 (the next row's loads of
/// the same buffers stall): profiling showed it as the largest single cost of the visibility
/// phase. Passing the destination pointer through an empty `asm!` hides from the optimiser
/// that it is the address just loaded from, so the blend stays a blend and the store a plain
/// store. Same bits either way: only the instruction selection changes.
#[inline(always)]
fn write_row<T: Copy>(dst: &mut [T], src: [T; LANES]) {
    assert_eq!(dst.len(), LANES);
    // SAFETY: `dst` holds exactly LANES elements of T, borrowed mutably for this call.
    unsafe { write_lanes(dst.as_mut_ptr(), src) }
}

/// [`write_row`] to a raw destination (which may be uninitialised memory).
///
/// # Safety
/// `dst` must be valid for writes of LANES elements of T that overlap nothing `src` is read
/// from.
#[inline(always)]
unsafe fn write_lanes<T: Copy>(dst: *mut T, src: [T; LANES]) {
    let p = opaque(dst);
    // SAFETY: `p` is `dst` (`opaque` returns it unchanged), valid for LANES writes (the
    // caller's contract).
    unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), p, LANES) }
}

/// `p` unchanged, through an empty `asm!` that the optimiser cannot see into: a store through
/// the result is not known to be a store to the address just loaded from, so LLVM cannot fold
/// a load-blend-store into a masked store ([`write_row`]).
#[inline(always)]
fn opaque<T>(p: *mut T) -> *mut T {
    #[allow(unused_mut)]
    let mut p = p;
    #[cfg(target_arch = "x86_64")]
    // The asm reads and writes no memory: the pointer only passes through a register.
    #[allow(clippy::pointers_in_nomem_asm_block)]
    // SAFETY: the asm is empty: it passes `p` through a register unchanged and touches no memory.
    unsafe {
        std::arch::asm!("/* {0} */", inout(reg) p, options(pure, nomem, nostack, preserves_flags));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Rays::at` is setup's projection inverted: each lane's position lies at view depth w and
    /// projects (in f64, docs/conventions.md#camera-and-view-space) to its sample, for several
    /// tiles, runs and sample passes; a depth outside [near, far] (what snapping can extrapolate
    /// just outside a triangle: zero, negative, infinite) gives the position at the nearer bound,
    /// finite.
    #[test]
    fn rays_invert_the_projection_and_keep_depths_between_the_clip_planes() {
        // A lane's position carries four f32 roundings of |q| (the ray's base narrowed from f64,
        // its lane offset, their sum, the product with w): 4u = 2.4e-7 relative. Its view depth
        // -q.b (in f64) is then off by 4u |q| <= 4u |d| w, |d| <= 1.4 for this 50-degree view:
        // 3.4e-7 of w, bounded by 1e-5 with a 30x margin. Its raster position, |q| times the
        // raster scale of the view (virtual px per unit of x/w, wv sx / 2 <= 280 at k = 2), moves
        // by 2 (4u |d|) 280 = 2e-4 virtual px (numerator and depth both off), bounded by 1e-3.
        const DEPTH_REL: f64 = 1e-5;
        const RASTER_PX: f64 = 1e-3;
        use crate::scene::{Camera, Projection};
        use glam::DVec3;
        let cam = Camera {
            eye: DVec3::new(1.5, -2.0, 7.0),
            target: DVec3::new(-0.5, 0.3, 0.2),
            up: DVec3::new(0.1, 1.0, 0.0),
            projection: Projection::Perspective { fov_y_deg: 50.0 },
            width: 200,
            height: 130,
            near: 0.25,
            far: 40.0,
        };
        for k in [1u32, 2] {
            let v = View::new(&cam, k);
            let [r, u, b] = v.rot.map(|row| DVec3::from(row.map(f64::from)));
            for (org, pass, bx, y) in [([0, 0], [0, 0], 0, 0), ([128, 64], [1, 1], 60, 62)] {
                let pass = if k == 1 { [0, 0] } else { pass };
                let rays = Rays::new(&v, org, pass).unwrap();
                for w in [0.25f32, 1.0, 13.7, 40.0] {
                    let p = rays.at(bx, y, F8::splat(w));
                    for l in 0..LANES {
                        let q = DVec3::new(p.x.0[l] as f64, p.y.0[l] as f64, p.z.0[l] as f64);
                        let depth = -q.dot(b);
                        let px = (q.dot(r) * v.sx as f64 / depth + 1.0) * 0.5 * v.wv;
                        let py = (1.0 - q.dot(u) * v.sy as f64 / depth) * 0.5 * v.hv;
                        let want_x =
                            ((org[0] + bx + l % RUN_W) * k as usize + pass[0]) as f64 + 0.5;
                        let want_y = ((org[1] + y + l / RUN_W) * k as usize + pass[1]) as f64 + 0.5;
                        let dw = (depth - w as f64).abs();
                        assert!(dw <= DEPTH_REL * w as f64, "{depth} {w}");
                        assert!(
                            (px - want_x).abs() < RASTER_PX,
                            "k {k} lane {l}: x {px} {want_x}"
                        );
                        assert!(
                            (py - want_y).abs() < RASTER_PX,
                            "k {k} lane {l}: y {py} {want_y}"
                        );
                    }
                }
                let at = |w: f32| rays.at(bx, y, F8::splat(w));
                let same = |a: V8, b: V8| a.x.0 == b.x.0 && a.y.0 == b.y.0 && a.z.0 == b.z.0;
                for w in [0.0, -1.0, 1e-30, 0.1] {
                    assert!(same(at(w), at(0.25)), "w {w}");
                }
                for w in [f32::INFINITY, 1e30, 41.0] {
                    assert!(same(at(w), at(40.0)), "w {w}");
                }
                assert!(at(f32::INFINITY).x.0.iter().all(|c| c.is_finite()));
            }
        }
    }

    /// The triangles in the order of the walk `first_lanes` replaced in the general loop: the
    /// lowest lane still to shade, then all lanes of its id.
    fn lowest_lane_walk(ids: U8) -> Vec<u32> {
        let mut left = ids.ne(NONE).bits();
        let mut order = Vec::new();
        while left != 0 {
            let id = ids.0[left.trailing_zeros() as usize];
            left &= !ids.eq(id).bits();
            order.push(id);
        }
        order
    }

    #[test]
    fn first_lanes_visits_a_runs_triangles_as_the_lowest_lane_walk_does() {
        // Every run of three triangles and empty lanes (4^8 patterns): each triangle once, in
        // the same order.
        for code in 0..4u32.pow(LANES as u32) {
            let mut ids = [NONE; LANES];
            for (l, id) in ids.iter_mut().enumerate() {
                let d = code / 4u32.pow(l as u32) % 4;
                if d < 3 {
                    *id = 10 + d;
                }
            }
            let ids = U8(ids);
            let mut bits = first_lanes(ids, ids.ne(NONE)).bits();
            let mut order = Vec::new();
            while bits != 0 {
                order.push(ids.0[bits.trailing_zeros() as usize]);
                bits &= bits - 1;
            }
            assert_eq!(order, lowest_lane_walk(ids), "ids {:?}", ids.0);
        }
    }

    /// f32 values to convert: every f32 within 300 ulps of each code's boundary (255 v + 0.5
    /// an integer: v = (k - 0.5) / 255), of 0 and of 1, a sweep of [0, 1], and values outside
    /// it (clamped). The fused sum 255 v + 0.5 (below 256) is rounded by at most 2^-17, half an
    /// ulp, so its floor can be wrong only where it lies within 2^-17 of an integer k, that is
    /// where v is within 2^-17 / 255 of (k - 0.5) / 255: fewer than 2^15 / 255 < 129 ulps of v,
    /// an ulp of v >= 0.5 / 255 being at least 2^-32. So the windows hold every f32 value where
    /// the correction can matter.
    fn u8_test_values() -> Vec<f32> {
        let mut v: Vec<f32> = Vec::new();
        let around = |v: &mut Vec<f32>, c: f32| {
            for d in -300i32..=300 {
                let b = (c.to_bits() as i32 + d).max(0) as u32;
                v.push(f32::from_bits(b));
            }
        };
        for k in 1..=255 {
            around(&mut v, ((k as f64 - 0.5) / 255.0) as f32);
        }
        around(&mut v, 0.0);
        around(&mut v, 1.0);
        v.extend((0..=100_000).map(|i| i as f32 / 100_000.0));
        v.extend([
            -0.0,
            -1e-30,
            -0.5,
            -1e30,
            1.5,
            255.0,
            1e30,
            f32::MIN_POSITIVE,
            1e-45,
        ]);
        v
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn u8_codes_are_the_pngs() {
        // The AVX2 row loop of an 8-bit image gives each channel the code that a PNG of the f64
        // value holds (linear encoding), covered pixels alpha 255 and empty ones the background
        // with alpha 0. (The portable loop's `from_f64` is `png_pixel` itself, so it needs no
        // comparison here; `tests/fast_kernels.rs` compares whole images of both builds.)
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            eprintln!("no AVX2 and FMA on this CPU: the AVX2 loop is not run here");
            return;
        }
        let values = u8_test_values();
        let n = values.len() / LANES * LANES;
        let png = |p: [f32; 4]| {
            crate::image_io::png_pixel(p.map(f64::from), crate::scene::Encoding::Linear)
        };
        // Each value in each channel, the other two channels holding other values; every
        // eleventh pixel empty (the background, an in-range value, then shows).
        let col: [Vec<f32>; 3] =
            [0, 1, 2].map(|k| (0..n).map(|i| values[(i + 7 * k) % n]).collect());
        let id: Vec<u32> = (0..n).map(|i| if i % 11 == 3 { NONE } else { 0 }).collect();
        let bg = [0.2f32, 0.5, 0.7];
        // A 16-byte-aligned destination (the loop's requirement): a Vec of u128 as bytes.
        let mut store = vec![0u128; n.div_ceil(4)];
        // SAFETY: `store` holds n.div_ceil(4) * 16 >= 4 n bytes, 16-byte aligned, and [u8; 4]
        // has no invalid values or alignment of its own.
        let dst = unsafe { std::slice::from_raw_parts_mut(store.as_mut_ptr() as *mut [u8; 4], n) };
        // SAFETY: the CPU has AVX2 and FMA (checked), dst is 16-byte aligned, col and id hold n.
        let done = unsafe { u8_row_avx2(dst, [&col[0], &col[1], &col[2]], &id, bg) };
        assert_eq!(done, n);
        for i in 0..n {
            let want = if id[i] == NONE {
                png([bg[0], bg[1], bg[2], 0.0])
            } else {
                png([col[0][i], col[1][i], col[2][i], 1.0])
            };
            assert_eq!(
                dst[i], want,
                "pixel {i}: ({:e}, {:e}, {:e})",
                col[0][i], col[1][i], col[2][i]
            );
        }
        // The values do reach the case the correction is for: rounding the fused sum in f32
        // without it gives some value a code one too high.
        let uncorrected = |v: f32| (v.clamp(0.0, 1.0).mul_add(255.0, 0.5)).floor() as u8;
        let wrong = values
            .iter()
            .filter(|&&v| v.is_finite() && uncorrected(v) != png([v, 0.0, 0.0, 0.0])[0])
            .count();
        assert!(wrong > 0, "no value here needs the correction");
    }
}
