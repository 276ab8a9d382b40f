//! Shared by the grading tests and the class fixture's generator: deterministic noise and
//! one-pixel edge differences applied to 8-bit codes.
#![allow(dead_code)]

pub mod class;
pub mod schema;

use phong_oracle::grade::diagnosis::Codes;

/// A small deterministic generator (xorshift64*), so every noisy image is reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform integer in [-k, k].
    pub fn offset(&mut self, k: i32) -> i32 {
        (self.next() % (2 * k as u64 + 1)) as i32 - k
    }
}

fn add(c: u8, o: i32) -> u8 {
    (c as i32 + o).clamp(0, 255) as u8
}

/// Independent uniform noise of +/-k codes on every channel of every pixel.
pub fn uniform_noise(c: &Codes, k: i32, seed: u64) -> Codes {
    let mut r = Rng(seed);
    Codes {
        rgb: c.rgb.iter().map(|&v| add(v, r.offset(k))).collect(),
        ..c.clone()
    }
}

/// JPEG-like blockwise noise: each 8 x 8 block gets one offset of +/-2 codes per channel, and each
/// pixel another +/-1 on top.
pub fn block_noise(c: &Codes, seed: u64) -> Codes {
    let mut r = Rng(seed);
    let (w, h) = (c.width as usize, c.height as usize);
    let bw = w.div_ceil(8);
    let blocks: Vec<[i32; 3]> = (0..bw * h.div_ceil(8))
        .map(|_| [r.offset(2), r.offset(2), r.offset(2)])
        .collect();
    let mut out = c.clone();
    for y in 0..h {
        for x in 0..w {
            let b = blocks[(y / 8) * bw + x / 8];
            for (ch, off) in b.iter().enumerate() {
                let i = 3 * (y * w + x) + ch;
                out.rgb[i] = add(c.rgb[i], off + r.offset(1));
            }
        }
    }
    out
}

/// A one-pixel edge difference, sparse: at about half of the pixels on an edge (a pixel whose
/// right neighbour differs by more than 16 codes in some channel) the neighbour's value is taken
/// instead, as a renderer with another coverage tie rule draws it. Only at steps (the pixels on
/// either side have the same codes as their neighbours): the edge moves, but no one-pixel-thin
/// feature or antialiased transition pixel vanishes, which no edge tolerance could excuse.
pub fn edge_shift(c: &Codes, seed: u64) -> (Codes, usize) {
    let mut r = Rng(seed);
    let (w, h) = (c.width as usize, c.height as usize);
    let px = |x: usize, y: usize| &c.rgb[3 * (y * w + x)..3 * (y * w + x) + 3];
    let within = |a: &[u8], b: &[u8], k: u8| a.iter().zip(b).all(|(p, q)| p.abs_diff(*q) <= k);
    let mut out = c.clone();
    let mut changed = 0;
    for y in 0..h {
        for x in 1..w - 2 {
            let edge = !within(px(x, y), px(x + 1, y), 16);
            let step = px(x - 1, y) == px(x, y) && px(x + 1, y) == px(x + 2, y);
            if edge && step && r.next().is_multiple_of(2) {
                let i = 3 * (y * w + x);
                out.rgb[i..i + 3].copy_from_slice(px(x + 1, y));
                changed += 1;
            }
        }
    }
    (out, changed)
}

/// The whole image moved by (dx, dy) pixels (a renderer whose pixel centres are a pixel off),
/// the uncovered border filled with the image's own edge pixels.
pub fn shifted(c: &Codes, dx: i64, dy: i64) -> Codes {
    let (w, h) = (c.width as i64, c.height as i64);
    let mut out = c.clone();
    for y in 0..h {
        for x in 0..w {
            let (sx, sy) = ((x - dx).clamp(0, w - 1), (y - dy).clamp(0, h - 1));
            let (i, j) = (3 * (y * w + x) as usize, 3 * (sy * w + sx) as usize);
            out.rgb[i..i + 3].copy_from_slice(&c.rgb[j..j + 3]);
        }
    }
    out
}
