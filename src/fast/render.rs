//! The frame: per-source-triangle preparation, setup and binning, then the vertex and face
//! colours of the triangles setup kept, in parallel chunks; then the tile rows in parallel.
//!
//! Every parallel split is by data of a fixed size (chunks of [`CHUNK`] primitives, rows of
//! tiles), never by thread count, and each output pixel is computed by exactly one tile in draw
//! order: the image is the same bits for any number of threads.

use super::bin::{bin, tiles};
use super::bsp::{Fragment, painter_order};
use super::cluster::{CLUSTER, Cluster, ClusterCamera, skipped};
use super::kernels::{KernelId, MaterialF, Shader, shade};
use super::plan::Plan;
use super::raster::{Chunk, Frame, OutPixel, SourceTri, TILE, TileBuf, TileOut, tile_row};
use super::setup::{BATCH, ClipVertex, View, setup_batch, setup_polygon};
use super::share::{ChunkVertices, SharedVertices, VertexPositions};
use super::simd::{F8, Isa, LANES, V8};
use super::solid::Solid;
use super::{FastError, FastOptions};
use crate::image_io::{Image, ImageF32, ImageU8};
use crate::scene::{FlatColor, Scene, Shading, Visibility};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

thread_local! {
    static TILE_BUF: std::cell::RefCell<TileBuf> = std::cell::RefCell::new(TileBuf::new());
}

/// Primitives per setup chunk.
pub const CHUNK: usize = 4096;

/// Largest camera-relative coordinate the f32 pipeline accepts: squares of distances (light
/// attenuation, normalisation) must stay far from f32's 3.4e38.
pub const MAX_RELATIVE_COORD: f64 = 1e15;

type TileRowFn = fn(&Frame, usize, TileOut, &mut TileBuf) -> Option<usize>;
type SourcesFn = fn(&Scene, usize, &mut [SourceTri], Option<Shading>, &[bool], u64) -> (f64, bool);
type ShadeFn = fn(&Scene, &Shader, &mut [SourceTri], Drawn, Shared);

/// A bit per source slot, set for the triangles setup kept, or None (all drawn).
type Drawn<'a> = Option<&'a [u64]>;

/// A chunk's shared vertices ([`SharedVertices::chunk`]), or None.
type Shared<'a> = Option<(&'a [u32], usize)>;

/// The kernel-specialised entry points for one (kernel, ISA) pair: the tiles and the vertex and
/// face shading.
#[derive(Clone, Copy)]
struct Entry {
    tile_row: TileRowFn,
    shade: ShadeFn,
}

macro_rules! entry {
    ($s:literal, $r:literal, $a:literal, $isa:expr) => {{
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        fn tile_avx2(f: &Frame, ty: usize, out: TileOut, b: &mut TileBuf) -> Option<usize> {
            tile_row::<$s, $r, $a, true>(f, ty, out, b)
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        fn shade_avx2(sc: &Scene, sh: &Shader, o: &mut [SourceTri], d: Drawn, v: Shared) {
            shade_sources::<$s, $r, $a>(sc, sh, o, d, v)
        }
        fn tile_portable(f: &Frame, ty: usize, out: TileOut, b: &mut TileBuf) -> Option<usize> {
            tile_row::<$s, $r, $a, false>(f, ty, out, b)
        }
        fn shade_portable(sc: &Scene, sh: &Shader, o: &mut [SourceTri], d: Drawn, v: Shared) {
            shade_sources::<$s, $r, $a>(sc, sh, o, d, v)
        }
        match $isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => Entry {
                // SAFETY: Isa::Avx2 is only chosen after is_x86_feature_detected!("avx2") and
                // ("fma") returned true.
                tile_row: |f, ty, out, b| unsafe { tile_avx2(f, ty, out, b) },
                shade: |sc, sh, out, d, v| unsafe { shade_avx2(sc, sh, out, d, v) },
            },
            _ => Entry {
                tile_row: tile_portable,
                shade: shade_portable,
            },
        }
    }};
}

fn entry(k: KernelId, isa: Isa) -> Entry {
    match (k.spec, k.rgb, k.att) {
        (0, false, false) => entry!(0, false, false, isa),
        (0, false, true) => entry!(0, false, true, isa),
        (0, true, false) => entry!(0, true, false, isa),
        (0, true, true) => entry!(0, true, true, isa),
        (1, false, false) => entry!(1, false, false, isa),
        (1, false, true) => entry!(1, false, true, isa),
        (1, true, false) => entry!(1, true, false, isa),
        (1, true, true) => entry!(1, true, true, isa),
        (_, false, false) => entry!(2, false, false, isa),
        (_, false, true) => entry!(2, false, true, isa),
        (_, true, false) => entry!(2, true, false, isa),
        (_, true, true) => entry!(2, true, true, isa),
    }
}

pub(super) fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Shading requests, batched: (slot in `out`, colour slot, position, normal), or for a shared
/// vertex (its index among the chunk's distinct vertices, [`VERTEX`], position, normal).
type Batch = Vec<(usize, usize, [f32; 3], [f32; 3])>;

/// The colour slot of a batched request for a shared vertex (its colour goes to the chunk's
/// vertex colours, not to a source triangle).
const VERTEX: usize = 3;

/// Shades a batch of up to eight vertex or face requests of material `mat` with the
/// specialised kernel and stores the colours (a function, not a closure, so that it is
/// inlined into, and compiled for, the instruction set of its caller).
#[inline(always)]
fn flush<const S: u8, const R: bool, const A: bool>(
    sh: &Shader,
    batch: &mut Batch,
    mat: u32,
    out: &mut [SourceTri],
    vertex_colours: &mut [[f32; 3]],
) {
    if batch.is_empty() {
        return;
    }
    let mut p = V8::splat([0.0; 3]);
    let mut n = V8::splat([0.0, 0.0, 1.0]);
    for (l, (_, _, bp, bn)) in batch.iter().enumerate() {
        p.x.0[l] = bp[0];
        p.y.0[l] = bp[1];
        p.z.0[l] = bp[2];
        n.x.0[l] = bn[0];
        n.y.0[l] = bn[1];
        n.z.0[l] = bn[2];
    }
    let m: &MaterialF = &sh.materials[mat as usize];
    let c: [F8; 3] = shade::<S, R, A, LANES>(sh, m, p, n, V8::splat([0.0, 0.0, 1.0]));
    for (l, &(slot, cs, _, _)) in batch.iter().enumerate() {
        let colour = [c[0].0[l], c[1].0[l], c[2].0[l]];
        if cs == VERTEX {
            vertex_colours[slot] = colour;
        } else {
            out[slot].colour[cs] = colour;
        }
    }
    batch.clear();
}

/// Builds the [`SourceTri`]s of the triangles `first..first + out.len()` (zero-area ones get a
/// zero face normal and are never drawn): camera-relative positions and normals; their flat and
/// Gouraud colours are left to [`shade_sources`]. Returns the largest camera-relative coordinate
/// of their vertices (max |P - eye| component), for the range check: measured in the same pass,
/// as the scene's triangles are read only here; and whether any triangle here is flat or
/// Gouraud (shaded at its vertices).
/// `hidden[o]`: the back faces of object `o` are never visible in this frame (empty: none are
/// known to be; see [`super::solid`]). `skip`: bit b set for a cluster of [`CLUSTER`] triangles
/// (`first + 64 b ..`) that setup would drop whole ([`super::cluster`]): its slots are left as
/// they are, unread by setup, and its vertices are within range (checked by the cluster test).
#[inline(always)]
fn prepare(
    scene: &Scene,
    first: usize,
    out: &mut [SourceTri],
    override_mode: Option<Shading>,
    hidden: &[bool],
    skip: u64,
) -> (f64, bool) {
    let eye = scene.camera.eye;
    let mut far = 0.0f64;
    // Whether any triangle here is shaded at its vertices (flat or Gouraud): only then does the
    // second pass below run.
    let mut vertex_shaded = false;
    let slots = out.iter_mut().zip(&scene.triangles[first..]).enumerate();
    for (i, (o, t)) in slots {
        if skip >> (i / CLUSTER) & 1 != 0 {
            continue;
        }
        // Face normal from world positions in f64 (differences are translation-exact enough:
        // |P| 1e5 gives 1e-11 absolute), narrowed once.
        let face = t.face_normal().map_or([0.0; 3], f3);
        let d = t.p.map(|v| v - eye);
        for &v in &d {
            far = far.max(eye_distance(v));
        }
        let p = d.map(f3);
        // Raw vertex normals (zero where none could be had): Phong interpolates them as they are.
        let n = t.n.map(f3);
        let shading = override_mode.unwrap_or(t.shading);
        vertex_shaded |= shading != Shading::Phong;
        *o = SourceTri {
            p,
            n,
            face,
            colour: [[0.0; 3]; 3],
            material: t.material as u32,
            shading,
            hidden_back: hidden.get(t.object).copied().unwrap_or(false),
        };
    }
    (far, vertex_shaded)
}

/// [`prepare`]'s part that depends on the camera, for source triangles whose other fields an
/// earlier frame of the same prepared scene wrote (`out`, one setup chunk): the camera-relative
/// positions, found once per distinct vertex of the chunk (`v`, [`VertexPositions`]) instead of
/// once per triangle vertex, and the back-face flag. The same values as [`prepare`]'s: a triangle
/// vertex takes the f32 of its own world position minus the eye. The returned range measure is
/// over every vertex of the chunk, where [`prepare`]'s skips the clusters in `skip`: the same
/// verdict, since a skipped cluster's vertices are within range (the cluster test checks it),
/// and the same largest value when out of range. Reads no scene triangle: the pass over the
/// 168-byte triangles (14 MB for 81,920) had a quarter of the samples before the tiles (`perf`:
/// 4.7% of a Phong frame's 17.9%), and skipping it whole bounded its gain at 1.057x.
#[inline(always)]
fn place(
    eye: DVec3,
    out: &mut [SourceTri],
    v: ChunkVertices,
    hidden: &[bool],
    skip: u64,
) -> (f64, bool) {
    let mut far = 0.0f64;
    let mut q: Vec<[f32; 3]> = Vec::with_capacity(v.pos.len());
    for &p in v.pos {
        let d = p - eye;
        far = far.max(eye_distance(d));
        q.push(f3(d));
    }
    let mut vertex_shaded = false;
    for (i, o) in out.iter_mut().enumerate() {
        if skip >> (i / CLUSTER) & 1 != 0 {
            continue;
        }
        for j in 0..3 {
            o.p[j] = q[v.ids[3 * i + j] as usize];
        }
        o.hidden_back = hidden.get(v.objects[i] as usize).copied().unwrap_or(false);
        vertex_shaded |= o.shading != Shading::Phong;
    }
    (far, vertex_shaded)
}

/// The colours of the flat and Gouraud triangles among `out` (built by [`prepare`]), shaded eight
/// requests at a time by the specialised kernel; `drawn`: a bit per slot, set for the triangles
/// setup kept (the others are never drawn, so their colours are never read: for a closed mesh
/// with hidden back faces that is half the vertices; `None`: all). `shared`: the chunk's shared
/// vertices ([`SharedVertices`]): a Gouraud vertex is then shaded once, at its first drawn use,
/// and its other uses take that colour (the same request, so the same bits); None: each triangle
/// vertex is shaded on its own.
#[inline(always)]
fn shade_sources<const S: u8, const R: bool, const A: bool>(
    scene: &Scene,
    sh: &Shader,
    out: &mut [SourceTri],
    drawn: Drawn,
    shared: Shared,
) {
    // Per distinct vertex, whether it is shaded (or waits in the batch), and its colour; and the
    // Gouraud slots whose colours are the vertices' (in a compact array, read in cache: copied
    // from the giving triangle's slot instead, the scattered reads were the function's hottest
    // line in `perf report --sort srcline`).
    let distinct = shared.map_or(0, |(_, n)| n);
    let mut seen = vec![false; distinct];
    let mut vertex_colours = vec![[0.0f32; 3]; distinct];
    let mut from_vertices: Vec<u32> = Vec::new();
    // Shading requests: (slot in `out`, colour slot, position, normal), batched by material.
    let provoking = scene.render.flat_color == FlatColor::ProvokingVertex;
    let mut batch: Batch = Vec::with_capacity(LANES);
    let mut batch_mat = u32::MAX;
    for slot in 0..out.len() {
        // Tested in place before the 128-byte copy: the copy of every triangle, just after its
        // stores above, was ~8% of this function in `perf annotate` (read as a store-forwarding
        // stall: wide loads after narrower stores).
        if out[slot].shading == Shading::Phong || out[slot].face == [0.0; 3] {
            continue;
        }
        if drawn.is_some_and(|d| d[slot / 64] >> (slot % 64) & 1 == 0) {
            continue;
        }
        let s = out[slot];
        let requests: [(usize, [f32; 3], [f32; 3]); 3];
        let count = match s.shading {
            Shading::Flat if provoking => {
                requests = [(0, s.p[2], s.n[2]); 3];
                1
            }
            Shading::Flat => {
                let c = |k: usize| (s.p[0][k] + s.p[1][k] + s.p[2][k]) / 3.0;
                requests = [(0, [c(0), c(1), c(2)], s.face); 3];
                1
            }
            _ => {
                requests = [
                    (0, s.p[0], s.n[0]),
                    (1, s.p[1], s.n[1]),
                    (2, s.p[2], s.n[2]),
                ];
                3
            }
        };
        let ids = shared.filter(|_| count == 3).map(|(ids, _)| ids);
        if ids.is_some() {
            from_vertices.push(slot as u32);
        }
        for &(cs, p, n) in &requests[..count] {
            // The request's destination: the shared vertex's colour, or the slot's own.
            let (dst, dcs) = match ids {
                Some(ids) => {
                    let u = ids[3 * slot + cs] as usize;
                    if seen[u] {
                        continue;
                    }
                    seen[u] = true;
                    (u, VERTEX)
                }
                None => (slot, cs),
            };
            // One vertex normal evaluated alone: the face normal where it has zero length.
            let n = if n == [0.0; 3] { s.face } else { n };
            if s.material != batch_mat || batch.len() == LANES {
                flush::<S, R, A>(sh, &mut batch, batch_mat, out, &mut vertex_colours);
                batch_mat = s.material;
            }
            batch.push((dst, dcs, p, n));
        }
    }
    flush::<S, R, A>(sh, &mut batch, batch_mat, out, &mut vertex_colours);
    if let Some((ids, _)) = shared {
        for &slot in &from_vertices {
            let slot = slot as usize;
            for j in 0..3 {
                out[slot].colour[j] = vertex_colours[ids[3 * slot + j] as usize];
            }
        }
    }
}

/// The range check's measure of a camera-relative point: its largest coordinate magnitude.
#[inline(always)]
fn eye_distance(d: DVec3) -> f64 {
    d.abs().max_element()
}

/// [`prepare`] compiled for `isa` (it does not depend on the kernel: one pair of entry points,
/// not one per kernel).
fn prepare_fn(isa: Isa) -> SourcesFn {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn avx2(
        sc: &Scene,
        first: usize,
        out: &mut [SourceTri],
        o: Option<Shading>,
        hidden: &[bool],
        skip: u64,
    ) -> (f64, bool) {
        prepare(sc, first, out, o, hidden, skip)
    }
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: Isa::Avx2 is only chosen after is_x86_feature_detected!("avx2") and ("fma").
        Isa::Avx2 => |sc, i, out, o, c, k| unsafe { avx2(sc, i, out, o, c, k) },
        _ => prepare,
    }
}

type SetupFn = fn(&View, &[SourceTri], usize, u64, usize, usize, &mut Chunk);

/// Setup and binning of `sources`, the source triangles `first..first + sources.len()`
/// (z-buffer order: the scene's), into `chunk` (its vectors reused), without the clusters of
/// [`CLUSTER`] triangles marked in `skip` (bit b: `64 b ..`; see [`prepare`]).
#[inline(always)]
fn setup_chunk<const AVX: bool>(
    view: &View,
    sources: &[SourceTri],
    first: usize,
    skip: u64,
    tx: usize,
    ty: usize,
    chunk: &mut Chunk,
) {
    const _: () = assert!(CLUSTER.is_multiple_of(BATCH));
    let tris = &mut chunk.tris;
    tris.clear();
    for (b, batch) in sources.chunks(BATCH).enumerate() {
        if skip >> (b * BATCH / CLUSTER) & 1 != 0 {
            continue;
        }
        setup_batch::<AVX>(view, batch, first + b * BATCH, tris);
    }
    bin(chunk, tx, ty)
}

/// [`setup_chunk`] compiled for `isa` (the same IEEE operations either way: Rust never fuses a
/// multiply and an add, so the snapped vertices and planes are the same bits).
fn setup_fn(isa: Isa) -> SetupFn {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn avx2(v: &View, s: &[SourceTri], at: usize, k: u64, tx: usize, ty: usize, c: &mut Chunk) {
        setup_chunk::<true>(v, s, at, k, tx, ty, c)
    }
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: Isa::Avx2 is only chosen after is_x86_feature_detected!("avx2") and ("fma").
        Isa::Avx2 => |v, s, at, k, tx, ty, c| unsafe { avx2(v, s, at, k, tx, ty, c) },
        _ => setup_chunk::<false>,
    }
}

/// An image the tiles can render into: [`Image`] (f64), [`ImageF32`] or [`ImageU8`] (8-bit).
pub trait FastImage: Send {
    type Px: OutPixel;
    fn size(&self) -> (u32, u32);
    fn pixels_mut(&mut self) -> &mut [Self::Px];
    /// Replaces the image by a zeroed one of `width` x `height`.
    fn reset(&mut self, width: u32, height: u32);
    /// The rows of one row of tiles, for [`tile_row`].
    fn tile_out(rows: &mut [Self::Px]) -> TileOut<'_>;
}

impl FastImage for Image {
    type Px = [f64; 4];
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    fn pixels_mut(&mut self) -> &mut [[f64; 4]] {
        &mut self.pixels
    }
    fn reset(&mut self, width: u32, height: u32) {
        *self = Image::new(width, height, [0.0; 4]);
        advise_huge_pages(&self.pixels);
    }
    fn tile_out(rows: &mut [[f64; 4]]) -> TileOut<'_> {
        TileOut::F64(rows)
    }
}

impl FastImage for ImageF32 {
    type Px = [f32; 4];
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    fn pixels_mut(&mut self) -> &mut [[f32; 4]] {
        &mut self.pixels
    }
    fn reset(&mut self, width: u32, height: u32) {
        *self = ImageF32::new(width, height, [0.0; 4]);
        advise_huge_pages(&self.pixels);
    }
    fn tile_out(rows: &mut [[f32; 4]]) -> TileOut<'_> {
        TileOut::F32(rows)
    }
}

impl FastImage for ImageU8 {
    type Px = [u8; 4];
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    fn pixels_mut(&mut self) -> &mut [[u8; 4]] {
        &mut self.pixels
    }
    fn reset(&mut self, width: u32, height: u32) {
        *self = ImageU8::new(width, height, [0; 4]);
        advise_huge_pages(&self.pixels);
    }
    fn tile_out(rows: &mut [[u8; 4]]) -> TileOut<'_> {
        TileOut::U8(rows)
    }
}

/// What a [`super::Prepared`] scene knows about its triangles, found once per scene: the
/// objects' certificates ([`Solid`], one per object or none), the clusters of back faces
/// ([`Cluster`]) and the shared vertices ([`SharedVertices`]). [`Known::NOTHING`]: a plain scene.
#[derive(Clone, Copy)]
pub(crate) struct Known<'a> {
    pub solids: &'a [Option<Solid>],
    pub clusters: &'a [Option<Cluster>],
    pub shared: &'a SharedVertices,
    /// The scene's source triangles, kept from one frame to the next ([`SourceCache`]), and the
    /// positions that a frame then reads instead of the scene's triangles.
    pub sources: Option<(&'a KeptSources, &'a VertexPositions)>,
}

/// A prepared scene's [`SourceCache`]. A clone starts empty (its first frame writes its own),
/// and `Debug` shows whether anything is kept.
#[derive(Default)]
pub(crate) struct KeptSources(std::sync::Mutex<SourceCache>);

impl KeptSources {
    /// How many source triangles are kept with all their fields written, if any (None also
    /// while a frame holds them).
    pub fn kept(&self) -> Option<usize> {
        let c = self.0.try_lock().ok()?;
        c.written.map(|_| c.sources.len())
    }
}

impl Clone for KeptSources {
    fn clone(&self) -> Self {
        KeptSources::default()
    }
}

impl std::fmt::Debug for KeptSources {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KeptSources")
            .field("triangles", &self.kept())
            .finish()
    }
}

/// A prepared scene's source triangles, kept between its frames (see [`render_inner`]).
#[derive(Default)]
pub(crate) struct SourceCache {
    /// The shading override (`FastOptions::shading`) whose camera-independent fields `sources`
    /// holds for every triangle, or None when they are not all written.
    written: Option<Option<Shading>>,
    sources: Vec<SourceTri>,
}

static NO_SHARED: SharedVertices = SharedVertices {
    ids: Vec::new(),
    counts: Vec::new(),
};

impl Known<'_> {
    pub const NOTHING: Known<'static> = Known {
        solids: &[],
        clusters: &[],
        shared: &NO_SHARED,
        sources: None,
    };
}

/// Renders with the given plan (see [`super::render`]), with what `known` holds of the scene.
pub(crate) fn render_with<I: FastImage>(
    scene: &Scene,
    known: Known,
    opts: &FastOptions,
    plan: &Plan,
    count: bool,
    img: &mut I,
) -> Result<(), FastError> {
    let spp = opts.spp.unwrap_or(scene.render.samples_per_pixel);
    if spp == 0 || spp > crate::scene::MAX_SAMPLES_PER_PIXEL || plan.k * plan.k != spp {
        return Err(FastError::Spp(spp));
    }
    // The range check: the lights here, the vertices in the first pass of the frame (which
    // reads every triangle anyway; a separate pass over the ~13 MB of an 81,920-triangle scene
    // showed in profiles).
    let eye = scene.camera.eye;
    let lights_far = scene
        .lights
        .iter()
        .filter_map(|l| match l {
            crate::scene::Light::Point { position, .. } => Some(eye_distance(*position - eye)),
            _ => None,
        })
        .fold(0.0, f64::max);
    let out_of_range = |distance: f64| FastError::OutOfRange {
        file: scene.path.clone(),
        distance,
    };
    if lights_far > MAX_RELATIVE_COORD {
        // Reported as the farthest of everything, as when the vertices are too far.
        let verts = scene
            .triangles
            .iter()
            .flat_map(|t| t.p)
            .map(|p| eye_distance(p - eye))
            .fold(0.0, f64::max);
        return Err(out_of_range(lights_far.max(verts)));
    }
    let bad = match opts.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| FastError::Threads(e.to_string()))?
            .install(|| render_inner(scene, known, opts, plan, count, &mut *img)),
        // From a thread outside the pool, the whole frame runs on one of its workers: each
        // parallel phase is then begun and ended inside the pool, and the calling thread is
        // woken once a frame instead of after every phase.
        None if rayon::current_thread_index().is_none() => {
            rayon::scope(|_| render_inner(scene, known, opts, plan, count, &mut *img))
        }
        None => render_inner(scene, known, opts, plan, count, img),
    }
    .map_err(|verts| out_of_range(verts.max(lights_far)))?;
    if let Some(i) = bad {
        let w = img.size().0 as usize;
        return Err(FastError::NonFinite {
            file: scene.path.clone(),
            x: (i % w) as u32,
            y: (i / w) as u32,
        });
    }
    Ok(())
}

/// Renders into `img`; returns the row-major index of the first pixel holding a non-finite
/// value, if any (each tile checks the values as it stores them, so the image is not re-read),
/// or `Err(distance)` when a vertex is farther than [`MAX_RELATIVE_COORD`] from the eye (the
/// image is then left as it was).
fn render_inner<I: FastImage>(
    scene: &Scene,
    known: Known,
    opts: &FastOptions,
    plan: &Plan,
    count: bool,
    img: &mut I,
) -> Result<Option<usize>, f64> {
    let Known {
        solids,
        clusters,
        shared,
        sources: kept,
    } = known;
    let effects = &plan.effects;
    let shader = Shader::new(scene, effects, opts.force_general);
    let e = entry(plan.kernel, plan.isa);
    let view = View::new(&scene.camera, plan.k);
    let (tx, ty) = tiles(scene.camera.width, scene.camera.height);

    // 1. Source triangles and, for the z-buffer, their setup and binning in the same parallel
    // chunk (while the chunk's sources are in cache), in chunks of primitives in draw order.
    let n = scene.triangles.len();
    let zbuffer = plan.visibility == Visibility::ZBuffer;
    let setup = setup_fn(plan.isa);
    let blank = SourceTri {
        p: [[0.0; 3]; 3],
        n: [[0.0; 3]; 3],
        face: [0.0; 3],
        material: 0,
        shading: Shading::Flat,
        hidden_back: false,
        colour: [[0.0; 3]; 3],
    };
    // The previous frame's working memory, when there is one (its vectors keep their capacity):
    // a fresh ~22 MB of sources and setup triangles per 81,920-triangle frame is newly mapped
    // memory, whose page faults and kernel zeroing showed in profiles (3-5% of a frame).
    let mut scratch = take_scratch();
    // A prepared scene's own source triangles, unless another frame of it holds them now: their
    // fields that do not depend on the camera (normals, face normal, material, shading mode)
    // are then written by its first frame (and again when the shading override changes), and
    // each later frame writes only the camera-relative positions and the back-face flag. The
    // same values either way, so the same bits.
    // (Not above KEEP_SCRATCH_TRIANGLES, which bounds the memory a scene holds on to.)
    let kept = kept.filter(|_| n <= KEEP_SCRATCH_TRIANGLES);
    let positions = kept.map(|(_, v)| v);
    let mut kept = kept.and_then(|(m, _)| m.0.try_lock().ok());
    let (sources, mut kept_key) = match kept.as_deref_mut() {
        Some(SourceCache { written, sources }) => (sources, Some(written)),
        None => (&mut scratch.sources, None),
    };
    // Whether this frame writes every field (of every slot, when the sources are kept: the
    // clusters skipped now are read by a later frame that keeps them or draws in painter's
    // order).
    let whole = match &kept_key {
        Some(w) => **w != Some(opts.shading) || sources.len() != n,
        None => true,
    };
    if let Some(w) = kept_key.as_deref_mut().filter(|_| whole) {
        // Until this frame's pass has written them all.
        *w = None;
    }
    sources.truncate(n);
    // Every slot is overwritten by `prepare`; only new slots need a value first (in parallel:
    // a serial fill of the ~10 MiB a large mesh needs showed in profiles).
    let have = sources.len();
    sources.par_extend((have..n).into_par_iter().map(|_| blank));
    // The objects whose back faces no sample of this frame can show (z-buffer only: painter's
    // order draws what it is given, and coverage counts count every triangle).
    let hidden: Vec<bool> = if zbuffer && !count {
        hidden_back_faces(scene, solids, &view)
    } else {
        Vec::new()
    };
    // Among those objects, the clusters whose every triangle setup would drop (per chunk).
    let skip: Vec<u64> = if hidden.contains(&true) && !clusters.is_empty() && !opts.keep_clusters {
        let cam = ClusterCamera::new(&scene.camera, &view);
        skipped(clusters, &hidden, &cam, n.div_ceil(CHUNK))
    } else {
        Vec::new()
    };
    let skip_of = |c: usize| skip.get(c).copied().unwrap_or(0);
    let shared_of = |c: usize| {
        if opts.unshared_vertices {
            None
        } else {
            shared.chunk(c)
        }
    };
    let sources_fn = prepare_fn(plan.isa);
    let fill_all = whole && kept_key.is_some();
    let prep = |c: usize, out: &mut [SourceTri]| {
        let vertices = positions
            .filter(|_| !whole)
            .and_then(|v| v.chunk(shared, c));
        match vertices {
            Some(v) => place(scene.camera.eye, out, v, &hidden, skip_of(c)),
            None => {
                let skip = if fill_all { 0 } else { skip_of(c) };
                sources_fn(scene, c * CHUNK, out, opts.shading, &hidden, skip)
            }
        }
    };
    let far = if zbuffer {
        let zchunks = &mut scratch.chunks;
        zchunks.truncate(n.div_ceil(CHUNK));
        zchunks.resize_with(n.div_ceil(CHUNK), Chunk::default);
        sources
            .par_chunks_mut(CHUNK)
            .zip(zchunks.par_iter_mut())
            .enumerate()
            .map(|(c, (out, chunk))| {
                let (far, vertex_shaded) = prep(c, out);
                // Out of range: no setup (the frame ends with the error).
                if far <= MAX_RELATIVE_COORD {
                    setup(&view, out, c * CHUNK, skip_of(c), tx, ty, chunk);
                    // Colours only for the triangles setup kept.
                    if vertex_shaded {
                        let mut drawn = [0u64; CHUNK / 64];
                        for t in &chunk.tris {
                            let slot = t.source as usize - c * CHUNK;
                            drawn[slot / 64] |= 1 << (slot % 64);
                        }
                        (e.shade)(scene, &shader, out, Some(&drawn), shared_of(c));
                    }
                }
                far
            })
            .reduce(|| 0.0, f64::max)
    } else {
        // Painter's order: the BSP fragments, set up later, may come from any triangle.
        sources
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, out)| {
                let (far, vertex_shaded) = prep(c, out);
                if vertex_shaded && far <= MAX_RELATIVE_COORD {
                    (e.shade)(scene, &shader, out, None, shared_of(c));
                }
                far
            })
            .reduce(|| 0.0, f64::max)
    };
    if far > MAX_RELATIVE_COORD {
        drop(kept);
        put_scratch(scratch);
        return Err(far);
    }
    if let Some(w) = kept_key {
        *w = Some(opts.shading);
    }
    let sources: &[SourceTri] = sources;

    // 2. Painter's order: setup and binning of the BSP fragments.
    let eye = scene.camera.eye;
    let clip_vertex = |p: DVec3, bary: [f32; 3]| ClipVertex {
        c: view.clip(f3(p - eye)),
        bary,
    };
    let bsp_chunks: Vec<Chunk>;
    let chunks: &[Chunk] = match plan.visibility {
        Visibility::ZBuffer => &scratch.chunks,
        Visibility::Bsp => {
            let order: Vec<Fragment> = painter_order(scene);
            bsp_chunks = order
                .par_chunks(CHUNK)
                .map(|frags| {
                    let mut tris = Vec::new();
                    for fr in frags {
                        let b = |k: usize| fr.verts[k].1.map(|x| x as f32);
                        let v0 = clip_vertex(fr.verts[0].0, b(0));
                        for k in 1..fr.verts.len().saturating_sub(1) {
                            let v = [
                                v0,
                                clip_vertex(fr.verts[k].0, b(k)),
                                clip_vertex(fr.verts[k + 1].0, b(k + 1)),
                            ];
                            setup_polygon(
                                &view,
                                fr.source,
                                sources[fr.source as usize].shading,
                                &v,
                                &mut |t| tris.push(t),
                            );
                        }
                    }
                    let mut chunk = Chunk {
                        tris,
                        ..Chunk::default()
                    };
                    bin(&mut chunk, tx, ty);
                    chunk
                })
                .collect();
            &bsp_chunks
        }
    };

    // 3. Tiles.
    let bg = f3(scene.render.background);
    let frame = Frame {
        view,
        shader: &shader,
        sources,
        chunks,
        depth_test: plan.visibility == Visibility::ZBuffer && !count,
        draw_order: opts.draw_order,
        count,
        mixed_tiles: opts.mixed_tiles,
        background: bg,
        tiles_x: tx,
    };
    let w = scene.camera.width as usize;
    let npx = scene.camera.width as usize * scene.camera.height as usize;
    if img.size() != (scene.camera.width, scene.camera.height) || img.pixels_mut().len() != npx {
        img.reset(scene.camera.width, scene.camera.height);
    }
    let bar = if opts.progress {
        let b = ProgressBar::with_draw_target(Some(ty as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("fast render {bar:40} {pos}/{len} tile rows {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    // The rows of tiles, heaviest first (by their bin entries, all chunks), taken one at a time
    // by whichever thread is free: the last rows taken are the lightest, so the threads finish
    // close together. Split in halves by rayon instead, one thread had ended its last row
    // 0.11-0.22 ms a frame before the other (on 5.6-5.9 ms of tiles). Each row is drawn on its
    // own, so the image is the same in any order and on any number of threads.
    let rows: Vec<std::sync::Mutex<Option<&mut [I::Px]>>> = img
        .pixels_mut()
        .chunks_mut(TILE * w)
        .map(|r| std::sync::Mutex::new(Some(r)))
        .collect();
    let weight = |row: usize| -> u64 {
        let (a, b) = (row * tx, row * tx + tx);
        chunks
            .iter()
            .map(|ch| (ch.offsets[b] - ch.offsets[a]) as u64)
            .sum()
    };
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by_key(|&r| std::cmp::Reverse(weight(r)));
    let next = std::sync::atomic::AtomicUsize::new(0);
    // The first non-finite pixel's index over all rows (usize::MAX: none).
    let found = std::sync::atomic::AtomicUsize::new(usize::MAX);
    let worker = || {
        loop {
            let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(&row) = order.get(k) else { break };
            let out = rows[row]
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .take()
                .expect("each row is taken once");
            // One set of tile buffers per worker thread, kept between frames.
            let out = I::tile_out(out);
            let bad = TILE_BUF.with(|b| (e.tile_row)(&frame, row, out, &mut b.borrow_mut()));
            bar.inc(1);
            if let Some(i) = bad {
                found.fetch_min(row * TILE * w + i, std::sync::atomic::Ordering::Relaxed);
            }
        }
    };
    rayon::scope(|s| {
        for _ in 1..rayon::current_num_threads() {
            s.spawn(|_| worker());
        }
        worker();
    });
    let bad = Some(found.into_inner()).filter(|&i| i != usize::MAX);
    bar.finish_and_clear();
    drop(kept);
    put_scratch(scratch);
    Ok(bad)
}

/// Per object, whether its certificate (`solids`, one per object or none) holds for this
/// frame's camera: the object's ball lies between the near and far planes (see
/// [`super::solid`]).
pub(crate) fn hidden_back_faces(scene: &Scene, solids: &[Option<Solid>], view: &View) -> Vec<bool> {
    solids
        .iter()
        .map(|s| s.is_some_and(|s| view.holds_ball(s.center - scene.camera.eye, s.radius)))
        .collect()
}

/// A frame's working memory: source triangles and z-buffer setup chunks.
#[derive(Default)]
struct Scratch {
    sources: Vec<SourceTri>,
    chunks: Vec<Chunk>,
}

/// The last finished frame's working memory, kept for the next frame (one set per process: a
/// frame rendered while another runs makes its own).
static SCRATCH: std::sync::Mutex<Option<Scratch>> = std::sync::Mutex::new(None);

/// Largest scene (triangles) whose working memory is kept between frames: ~270 bytes per
/// triangle (a 128-byte source, a 140-byte setup triangle, its bin entries), so at most ~280 MB
/// stays allocated after a frame; and the largest prepared scene that keeps its sources (128
/// bytes a triangle) and its vertex table.
pub(crate) const KEEP_SCRATCH_TRIANGLES: usize = 1 << 20;

fn take_scratch() -> Scratch {
    SCRATCH
        .lock()
        .ok()
        .and_then(|mut s| s.take())
        .unwrap_or_default()
}

fn put_scratch(s: Scratch) {
    if s.sources.len() > KEEP_SCRATCH_TRIANGLES {
        return;
    }
    if let Ok(mut slot) = SCRATCH.lock() {
        *slot = Some(s);
    }
}

/// Asks Linux to back a fresh image with 2 MiB pages before its first write (a hint: failure
/// changes nothing). A zeroed 32 MiB image is untouched mapped memory, and writing it first
/// costs a page fault per 4 KiB page: 8,192 faults, which on this project's virtual machines
/// took about as long as drawing the frame (`cargo bench --bench fast -- membw`); 2 MiB pages
/// need 16.
fn advise_huge_pages<T>(v: &[T]) {
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let start = (v.as_ptr() as usize).next_multiple_of(PAGE);
        let end = (v.as_ptr() as usize + std::mem::size_of_val(v)) & !(PAGE - 1);
        if end > start {
            // SAFETY: [start, end) is page-aligned and inside the allocation of `v`;
            // MADV_HUGEPAGE only changes how the kernel backs it, never its contents.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}
