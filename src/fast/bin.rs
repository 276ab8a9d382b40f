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
///
/// Consecutive triangles of a mesh mostly fall in one and the same tile. Counted and placed with
/// one `+= 1` in memory each, those increments of one counter formed a chain through memory
/// (each waits on the last one's store): the two increments were `bin`'s hottest instructions
/// in `perf annotate`. So a run of consecutive one-tile triangles in one tile is counted, and
/// placed, in a register, and written once at its end; a triangle over several tiles ends the
/// run and takes the plain loops. The same counts and the same items (`bin_plain` in the
/// tests).
pub fn bin(chunk: &mut Chunk, tiles_x: usize, tiles_y: usize) {
    let n = tiles_x * tiles_y;
    let Chunk {
        tris,
        offsets: counts,
        items,
        fill,
    } = chunk;
    counts.clear();
    counts.resize(n + 1, 0);
    // The run: its tile (usize::MAX: none) and how many triangles it holds.
    let (mut run, mut held) = (usize::MAX, 0u32);
    for t in tris.iter() {
        let (x0, y0, x1, y1) = tile_range(t);
        if x0 == x1 && y0 == y1 {
            let k = y0 * tiles_x + x0;
            if k != run {
                if held != 0 {
                    counts[run + 1] += held;
                }
                (run, held) = (k, 0);
            }
            held += 1;
            continue;
        }
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                counts[ty * tiles_x + tx + 1] += 1;
            }
        }
    }
    if held != 0 {
        counts[run + 1] += held;
    }
    for i in 0..n {
        counts[i + 1] += counts[i];
    }
    fill.clear();
    fill.extend_from_slice(&counts[..n]);
    items.clear();
    items.resize(counts[n] as usize, 0);
    // The run: its tile (usize::MAX: none) and its next write position, which `fill` gets back
    // when the run ends.
    let (mut run, mut at) = (usize::MAX, 0u32);
    for (i, t) in tris.iter().enumerate() {
        let item = i as u32 | if t.front { 0 } else { BACK };
        let (x0, y0, x1, y1) = tile_range(t);
        if x0 == x1 && y0 == y1 {
            let k = y0 * tiles_x + x0;
            if k != run {
                if run != usize::MAX {
                    fill[run] = at;
                }
                (run, at) = (k, fill[k]);
            }
            items[at as usize] = item;
            at += 1;
            continue;
        }
        if run != usize::MAX {
            fill[run] = at;
            run = usize::MAX;
        }
        for ty in y0..=y1 {
            for tx in x0..=x1 {
                let slot = &mut fill[ty * tiles_x + tx];
                items[*slot as usize] = item;
                *slot += 1;
            }
        }
    }
}

/// The tiles a triangle's pixel bounding box touches: x0, y0, x1, y1 (inclusive).
#[inline(always)]
fn tile_range(t: &RasterTri) -> (usize, usize, usize, usize) {
    (
        t.bbox[0] as usize / TILE,
        t.bbox[1] as usize / TILE,
        t.bbox[2] as usize / TILE,
        t.bbox[3] as usize / TILE,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Shading;

    /// The bins by definition: every triangle listed in every tile of its range, in order, with
    /// one increment in memory each (what [`bin`] did before it counted runs in registers).
    fn bin_plain(tris: &[RasterTri], tiles_x: usize, tiles_y: usize) -> (Vec<u32>, Vec<u32>) {
        let mut lists = vec![Vec::new(); tiles_x * tiles_y];
        for (i, t) in tris.iter().enumerate() {
            let (x0, y0, x1, y1) = tile_range(t);
            for ty in y0..=y1 {
                for tx in x0..=x1 {
                    lists[ty * tiles_x + tx].push(i as u32 | if t.front { 0 } else { BACK });
                }
            }
        }
        let mut offsets = vec![0];
        let mut items = Vec::new();
        for l in lists {
            items.extend(l);
            offsets.push(items.len() as u32);
        }
        (offsets, items)
    }

    fn tri(bbox: [i32; 4], front: bool) -> RasterTri {
        RasterTri {
            v: [[0; 2]; 3],
            bbox,
            origin: [0; 2],
            planes: [[0.0; 3]; 4],
            bary: [[0.0; 3]; 3],
            source: 0,
            mode: Shading::Phong,
            front,
        }
    }

    #[test]
    fn runs_in_registers_give_the_plain_bins() {
        // 3 x 2 tiles (an image of 3 TILE - 5 by 2 TILE px). Runs of one-tile triangles of
        // random lengths, ended by a tile change or by a triangle over two or six tiles (often
        // including the run's own tile), back faces among them; and prefixes of 0, 1, 2 and 7
        // triangles.
        let (w, h) = (3 * TILE as i32 - 5, 2 * TILE as i32);
        let t = TILE as i32;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = |m: i32| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % m as u64) as i32
        };
        let mut tris: Vec<RasterTri> = Vec::new();
        for _ in 0..2000 {
            let bbox = match next(10) {
                // Two tiles (across the first vertical tile edge), or all six.
                0 => [t - 3, 5, t + 2, 9],
                1 => [0, 0, w - 1, h - 1],
                // One pixel, in the last triangle's tile three times in four.
                _ => {
                    let (tx, ty) = match tris.last() {
                        Some(l) if next(4) != 0 => (l.bbox[0] / t, l.bbox[1] / t),
                        _ => (next(3), next(2)),
                    };
                    let x = tx * t + next(t.min(w - tx * t));
                    let y = ty * t + next(t);
                    [x, y, x, y]
                }
            };
            tris.push(tri(bbox, next(3) != 0));
        }
        let single = tris
            .iter()
            .filter(|t| {
                let (x0, y0, x1, y1) = tile_range(t);
                x0 == x1 && y0 == y1
            })
            .count();
        assert!(
            single > 1000 && single < tris.len(),
            "{single} one-tile triangles"
        );
        for n in [0, 1, 2, 7, tris.len()] {
            let mut chunk = Chunk {
                tris: tris[..n].to_vec(),
                ..Chunk::default()
            };
            bin(&mut chunk, 3, 2);
            let (offsets, items) = bin_plain(&tris[..n], 3, 2);
            assert_eq!(chunk.offsets, offsets, "{n} triangles: offsets");
            assert_eq!(chunk.items, items, "{n} triangles: items");
            // And again into the vectors this binning left (a frame's chunks are reused).
            bin(&mut chunk, 3, 2);
            assert_eq!(
                (chunk.offsets, chunk.items),
                (offsets, items),
                "{n}, reused"
            );
        }
    }
}
