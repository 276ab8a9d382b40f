//! Tile binning: each setup triangle is listed in every 64 x 64 tile its pixel bounding box
//! touches, in draw order, so that each tile can be rasterized by one thread without sharing
//! pixels and without sorting.
//!
//! Bins are per chunk of consecutive primitives (setup runs in parallel over chunks of a fixed
//! size, independent of the thread count); a tile walks the chunks in order, so the draw order is
//! the primitives' order whatever the parallelism.

use super::raster::{Chunk, TILE};
use super::setup::RasterTri;

/// Tile counts across and down for an image.
pub fn tiles(width: u32, height: u32) -> (usize, usize) {
    (
        (width as usize).div_ceil(TILE),
        (height as usize).div_ceil(TILE),
    )
}

/// Set in a bin item for a triangle that faces away from the eye ([`RasterTri::front`] false);
/// the low 31 bits are the index in the chunk.
pub const BACK: u32 = 1 << 31;

/// Bins `chunk.tris` (already in draw order) into CSR bins over `tiles_x * tiles_y` tiles,
/// reusing the chunk's bin vectors (a frame's chunks are kept for the next frame).
pub fn bin(chunk: &mut Chunk, tiles_x: usize, tiles_y: usize) {
    let n = tiles_x * tiles_y;
    let range = |t: &RasterTri| {
        (
            t.bbox[0] as usize / TILE,
            t.bbox[1] as usize / TILE,
            t.bbox[2] as usize / TILE,
            t.bbox[3] as usize / TILE,
        )
    };
    let Chunk {
        tris,
        offsets: counts,
        items,
        fill,
    } = chunk;
    counts.clear();
    counts.resize(n + 1, 0);
    for t in tris.iter() {
        let (x0, y0, x1, y1) = range(t);
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                counts[ty * tiles_x + tx + 1] += 1;
            }
        }
    }
    for i in 0..n {
        counts[i + 1] += counts[i];
    }
    fill.clear();
    fill.extend_from_slice(&counts[..n]);
    items.clear();
    items.resize(counts[n] as usize, 0);
    for (i, t) in tris.iter().enumerate() {
        let (x0, y0, x1, y1) = range(t);
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                let slot = &mut fill[ty * tiles_x + tx];
                items[*slot as usize] = i as u32 | if t.front { 0 } else { BACK };
                *slot += 1;
            }
        }
    }
}
