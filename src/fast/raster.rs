//! The tile rasterizer: integer edge functions with the top-left rule, 8 x 8 block trivial
//! accept / reject, 8 samples per step, early depth test, then the shading kernel.
//!
//! Coverage (SPEC section 3) is decided with exact integer arithmetic on snapped coordinates:
//! for the edge a -> b of a positively oriented triangle, `E(p) = dx (p.y - a.y) - dy (p.x - a.x)`
//! (i64, fixed point), and a sample is covered when `E + bias >= 0` for all three edges, with
//! `bias = 0` on top edges (dy = 0, dx > 0: horizontal, triangle below in y-down raster space) and
//! left edges (dy < 0: triangle to the right) and `bias = -1` elsewhere, which turns `>= 0` into
//! `> 0`. Hence a mesh tiling a region covers each sample exactly once.
//!
//! Each tile (64 x 64 pixels) is rasterized by one thread from its own bins, into its own
//! buffers, in draw order: the image is the same bits for any number of threads.

use super::kernels::{Shader, shade};
use super::setup::{RasterTri, SUBPIXEL, View};
use super::simd::{F8, I8, LANES, M8, V8};
use crate::scene::Shading;

/// Tile side in pixels.
pub const TILE: usize = 64;
/// Block side in pixels (trivial accept / reject unit).
pub const BLOCK: usize = 8;

/// What the tiles read about each source triangle (index = index in `scene.triangles`).
#[derive(Debug, Clone, Copy)]
pub struct SourceTri {
    /// Camera-relative positions.
    pub p: [[f32; 3]; 3],
    /// Vertex normals (unit; the face normal where the scene has none).
    pub n: [[f32; 3]; 3],
    /// Unit face normal (P1 - P3) x (P2 - P3).
    pub face: [f32; 3],
    /// Gouraud: the three vertex colours; flat: the colour in slot 0.
    pub colour: [[f32; 3]; 3],
    pub material: u32,
    pub shading: Shading,
}

/// Binned setup results of one run of consecutive primitives.
#[derive(Debug, Default)]
pub struct Chunk {
    pub tris: Vec<RasterTri>,
    /// CSR bins: the triangles of tile t are `items[offsets[t]..offsets[t + 1]]`, in draw order.
    pub offsets: Vec<u32>,
    pub items: Vec<u32>,
}

/// Everything a tile reads.
pub struct Frame<'a> {
    pub view: View,
    pub shader: &'a Shader,
    pub sources: &'a [SourceTri],
    pub chunks: &'a [Chunk],
    pub depth_test: bool,
    /// Coverage counting: alpha counts the triangles covering each sample (no depth test).
    pub count: bool,
    pub background: [f32; 3],
    pub tiles_x: usize,
}

/// One tile's working buffers (allocated once per tile row).
pub struct TileBuf {
    col: [Vec<f32>; 3],
    depth: Vec<f32>,
    cov: Vec<f32>,
    acc: [Vec<f32>; 4],
}

impl TileBuf {
    pub fn new() -> TileBuf {
        let v = || vec![0.0f32; TILE * TILE];
        TileBuf {
            col: [v(), v(), v()],
            depth: v(),
            cov: v(),
            acc: [v(), v(), v(), v()],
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
    /// E at the tile's first sample.
    e0: i64,
    step_x: i64,
    step_y: i64,
}

/// Renders one row of tiles (`ty`) into `out` (the image rows of that tile row, full width).
#[inline(always)]
pub fn tile_row<const S: u8, const R: bool, const A: bool>(
    f: &Frame,
    ty: usize,
    out: &mut [[f64; 4]],
    buf: &mut TileBuf,
) {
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
        for pass in 0..passes {
            let (si, sj) = (pass % k, pass / k);
            buf.depth.fill(f32::NEG_INFINITY);
            buf.cov.fill(0.0);
            for chunk in f.chunks {
                let (a, b) = (
                    chunk.offsets[tile] as usize,
                    chunk.offsets[tile + 1] as usize,
                );
                for &i in &chunk.items[a..b] {
                    let t = &chunk.tris[i as usize];
                    raster_tri::<S, R, A>(f, t, [x0, y0], [tw, th], [si, sj], buf);
                }
            }
            let bg = f.background;
            if passes == 1 {
                for y in 0..th {
                    let row = &mut out[y * width + x0..y * width + x0 + tw];
                    for (x, px) in row.iter_mut().enumerate() {
                        let i = y * TILE + x;
                        *px = if f.count {
                            [0.0, 0.0, 0.0, buf.cov[i] as f64]
                        } else if buf.cov[i] != 0.0 {
                            [
                                buf.col[0][i] as f64,
                                buf.col[1][i] as f64,
                                buf.col[2][i] as f64,
                                1.0,
                            ]
                        } else {
                            [bg[0] as f64, bg[1] as f64, bg[2] as f64, 0.0]
                        };
                    }
                }
            } else {
                if pass == 0 {
                    for a in &mut buf.acc {
                        a.fill(0.0);
                    }
                }
                for i in 0..TILE * TILE {
                    let c = buf.cov[i] != 0.0;
                    for ch in 0..3 {
                        buf.acc[ch][i] += if c { buf.col[ch][i] } else { bg[ch] };
                    }
                    buf.acc[3][i] += buf.cov[i];
                }
            }
        }
        if passes > 1 {
            let inv = 1.0 / passes as f64;
            for y in 0..th {
                let row = &mut out[y * width + x0..y * width + x0 + tw];
                for (x, px) in row.iter_mut().enumerate() {
                    let i = y * TILE + x;
                    *px = [
                        buf.acc[0][i] as f64 * inv,
                        buf.acc[1][i] as f64 * inv,
                        buf.acc[2][i] as f64 * inv,
                        buf.acc[3][i] as f64 * inv,
                    ];
                }
            }
        }
    }
}

/// Rasterizes one triangle into the tile at `org` of size `size`, for sample pass `s`.
#[inline(always)]
fn raster_tri<const S: u8, const R: bool, const A: bool>(
    f: &Frame,
    t: &RasterTri,
    org: [usize; 2],
    size: [usize; 2],
    s: [usize; 2],
    buf: &mut TileBuf,
) {
    let k = f.view.k as i64;
    // Pixel range of the triangle inside the tile (tile-local, inclusive).
    let lx0 = (t.bbox[0] as i64 - org[0] as i64).max(0);
    let ly0 = (t.bbox[1] as i64 - org[1] as i64).max(0);
    let lx1 = (t.bbox[2] as i64 - org[0] as i64).min(size[0] as i64 - 1);
    let ly1 = (t.bbox[3] as i64 - org[1] as i64).min(size[1] as i64 - 1);
    if lx0 > lx1 || ly0 > ly1 {
        return;
    }
    // Fixed-point position of the sample of tile-local pixel (0, 0) in this pass.
    let sx0 = ((org[0] as i64 * k) + s[0] as i64) * SUBPIXEL + SUBPIXEL / 2;
    let sy0 = ((org[1] as i64 * k) + s[1] as i64) * SUBPIXEL + SUBPIXEL / 2;
    let mut edges = [Edge {
        e0: 0,
        step_x: 0,
        step_y: 0,
    }; 3];
    for (e, edge) in edges.iter_mut().enumerate() {
        let a = t.v[e];
        let b = t.v[(e + 1) % 3];
        let dx = b[0] as i64 - a[0] as i64;
        let dy = b[1] as i64 - a[1] as i64;
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        let bias = if top_left { 0 } else { -1 };
        *edge = Edge {
            e0: dx * (sy0 - a[1] as i64) - dy * (sx0 - a[0] as i64) + bias,
            step_x: -dy * SUBPIXEL * k,
            step_y: dx * SUBPIXEL * k,
        };
    }

    let src = &f.sources[t.source as usize];
    // Attributes at the three raster vertices from the source barycentrics.
    let at = |vals: &[[f32; 3]; 3], j: usize| -> [f32; 3] {
        let b = t.bary[j];
        let mut r = [0.0; 3];
        for (c, rc) in r.iter_mut().enumerate() {
            *rc = b[0] * vals[0][c] + b[1] * vals[1][c] + b[2] * vals[2][c];
        }
        r
    };
    let delta = |a: [f32; 3], b: [f32; 3]| [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let mode = src.shading;
    let (p0, dp1, dp2, n0, dn1, dn2);
    let (c0, dc1, dc2);
    match mode {
        Shading::Phong => {
            let ps = [at(&src.p, 0), at(&src.p, 1), at(&src.p, 2)];
            let ns = [at(&src.n, 0), at(&src.n, 1), at(&src.n, 2)];
            p0 = ps[0];
            dp1 = delta(ps[0], ps[1]);
            dp2 = delta(ps[0], ps[2]);
            n0 = ns[0];
            dn1 = delta(ns[0], ns[1]);
            dn2 = delta(ns[0], ns[2]);
            c0 = [0.0; 3];
            dc1 = [0.0; 3];
            dc2 = [0.0; 3];
        }
        Shading::Gouraud => {
            let cs = [at(&src.colour, 0), at(&src.colour, 1), at(&src.colour, 2)];
            c0 = cs[0];
            dc1 = delta(cs[0], cs[1]);
            dc2 = delta(cs[0], cs[2]);
            (p0, dp1, dp2, n0, dn1, dn2) =
                ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        }
        Shading::Flat => {
            c0 = src.colour[0];
            dc1 = [0.0; 3];
            dc2 = [0.0; 3];
            (p0, dp1, dp2, n0, dn1, dn2) =
                ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        }
    }
    let material = &f.shader.materials[src.material as usize];

    // Plane evaluation: value at tile-local pixel (x, y) = c + a (Xv - ox) + b (Yv - oy).
    let kf = k as f64;
    let px0 = (org[0] as f64 * kf + s[0] as f64 + 0.5) - t.origin[0] as f64;
    let py0 = (org[1] as f64 * kf + s[1] as f64 + 0.5) - t.origin[1] as f64;
    let plane_at = |p: &[f32; 3], x: i64, y: i64| -> f32 {
        (p[0] as f64 + p[1] as f64 * (px0 + x as f64 * kf) + p[2] as f64 * (py0 + y as f64 * kf))
            as f32
    };
    let plane_step = |p: &[f32; 3]| (p[1] as f64 * kf) as f32;

    let bx0 = (lx0 as usize / BLOCK) * BLOCK;
    let by0 = (ly0 as usize / BLOCK) * BLOCK;
    let mut by = by0;
    while by as i64 <= ly1 {
        let mut bx = bx0;
        while bx as i64 <= lx1 {
            // Edge values at the block's first sample, and their extremes over the block.
            let mut reject = false;
            let mut full = true;
            let mut eb = [0i64; 3];
            for (e, edge) in edges.iter().enumerate() {
                let v = edge.e0 + bx as i64 * edge.step_x + by as i64 * edge.step_y;
                eb[e] = v;
                let span = (BLOCK as i64 - 1) * edge.step_x;
                let spany = (BLOCK as i64 - 1) * edge.step_y;
                let lo = v + span.min(0) + spany.min(0);
                let hi = v + span.max(0) + spany.max(0);
                if hi < 0 {
                    reject = true;
                }
                if lo < 0 {
                    full = false;
                }
            }
            if !reject {
                let valid_x = M8::first(size[0].saturating_sub(bx).min(LANES));
                let rows = size[1].saturating_sub(by).min(BLOCK);
                for r in 0..rows {
                    let y = by + r;
                    let cov = if full {
                        valid_x
                    } else {
                        let mut m = valid_x;
                        for (e, edge) in edges.iter().enumerate() {
                            let row = eb[e] + r as i64 * edge.step_y;
                            m = m & I8::ramp(row, edge.step_x).non_negative();
                        }
                        m
                    };
                    if !cov.any() {
                        continue;
                    }
                    let base = y * TILE + bx;
                    let key = F8::ramp(
                        plane_at(&t.planes[3], bx as i64, y as i64),
                        plane_step(&t.planes[3]),
                    );
                    let pass = if f.depth_test {
                        let zb = load(&buf.depth, base);
                        cov & key.gt(zb)
                    } else {
                        cov
                    };
                    if !pass.any() {
                        continue;
                    }
                    let colour = match mode {
                        Shading::Flat => [F8::splat(c0[0]), F8::splat(c0[1]), F8::splat(c0[2])],
                        _ => {
                            let pl = |i: usize| {
                                F8::ramp(
                                    plane_at(&t.planes[i], bx as i64, y as i64),
                                    plane_step(&t.planes[i]),
                                )
                            };
                            let q = pl(0);
                            let inv_q = F8::ONE / q;
                            let b1 = (pl(1) * inv_q).max(F8::ZERO).min(F8::ONE);
                            let b2 = (pl(2) * inv_q).max(F8::ZERO).min(F8::ONE);
                            let lerp = |a: [f32; 3], d1: [f32; 3], d2: [f32; 3]| V8 {
                                x: F8::splat(a[0]) + b1 * F8::splat(d1[0]) + b2 * F8::splat(d2[0]),
                                y: F8::splat(a[1]) + b1 * F8::splat(d1[1]) + b2 * F8::splat(d2[1]),
                                z: F8::splat(a[2]) + b1 * F8::splat(d1[2]) + b2 * F8::splat(d2[2]),
                            };
                            if mode == Shading::Gouraud {
                                let c = if R {
                                    lerp(c0, dc1, dc2)
                                } else {
                                    let g = F8::splat(c0[0])
                                        + b1 * F8::splat(dc1[0])
                                        + b2 * F8::splat(dc2[0]);
                                    V8 { x: g, y: g, z: g }
                                };
                                [c.x, c.y, c.z]
                            } else {
                                let p = lerp(p0, dp1, dp2);
                                let n = lerp(n0, dn1, dn2);
                                shade::<S, R, A>(f.shader, material, p, n, src.face)
                            }
                        }
                    };
                    for ch in 0..3 {
                        store(&mut buf.col[ch], base, pass, colour[ch]);
                    }
                    if f.depth_test {
                        store(&mut buf.depth, base, pass, key);
                    }
                    let c = if f.count {
                        load(&buf.cov, base) + F8::ONE
                    } else {
                        F8::ONE
                    };
                    store(&mut buf.cov, base, pass, c);
                }
            }
            bx += BLOCK;
        }
        by += BLOCK;
    }
}

#[inline(always)]
fn load(v: &[f32], at: usize) -> F8 {
    let mut r = [0.0; LANES];
    r.copy_from_slice(&v[at..at + LANES]);
    F8(r)
}

#[inline(always)]
fn store(v: &mut [f32], at: usize, m: M8, x: F8) {
    let old = load(v, at);
    let new = F8::select(m, x, old);
    v[at..at + LANES].copy_from_slice(&new.0);
}
