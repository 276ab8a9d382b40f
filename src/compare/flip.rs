//! FLIP (Andersson et al. 2020, NVIDIA's perceptual difference metric) through the nv-flip crate.
//!
//! LDR-FLIP takes sRGB-encoded colours in [0, 1]. Our images are linear, so each channel is
//! clamped to [0, 1], encoded with the sRGB curve and rounded to 8 bits (the only input the crate
//! accepts): exactly what an sRGB PNG of the image holds, so FLIP of two sRGB PNGs read by
//! `image_io` sees the files' own codes (the round trip is exact, see `image_io`'s tests).
//!
//! HDR input (EXR with values above 1): this crate applies the **documented clamp** above rather
//! than HDR-FLIP's exposure sweep: the oracle's images are clamped to [0, 1] by default (SPEC 4),
//! and a display shows the clamped image. The report says how many samples were clamped
//! (`flip_clamped`), so a user comparing unclamped HDR renders sees that FLIP ignored their
//! highlights.
//!
//! Viewing conditions: flip-evaluator's defaults, 0.7 m from a 0.7 m wide 3840-pixel monitor,
//! i.e. 67.02 pixels per degree (nv-flip's `DEFAULT_PIXELS_PER_DEGREE` rounds it to 67).
//!
//! Pooling: the mean is over the compared pixels (the mask), accumulated in f64. The percentile
//! gate uses FLIP's own histogram pool, weighted, as wgpu's image tests do
//! (`pool.get_percentile(p, true)`), so thresholds copied from there mean the same here.

use crate::image_io::{Image, srgb_encode};

/// Viewing distance, monitor width in pixels and in metres of flip-evaluator's default.
pub const VIEWING: (f32, f32, f32) = (0.7, 3840.0, 0.7);

/// FLIP's per-pixel error map, row-major, in [0, 1].
#[derive(Debug, Clone)]
pub struct FlipMap {
    pub width: u32,
    pub height: u32,
    pub values: Vec<f32>,
    /// Colour samples (both images) outside [0, 1] that were clamped before encoding.
    pub clamped: usize,
}

/// Pixels per degree of the default viewing conditions.
pub fn pixels_per_degree() -> f32 {
    nv_flip::pixels_per_degree(VIEWING.0, VIEWING.1, VIEWING.2)
}

/// The 8-bit sRGB codes FLIP sees for a linear value.
fn code(v: f64, clamped: &mut usize) -> u8 {
    if !(0.0..=1.0).contains(&v) {
        *clamped += 1;
    }
    let v = v.clamp(0.0, 1.0);
    (255.0 * srgb_encode(v)).round() as u8
}

fn to_rgb8(img: &Image, clamped: &mut usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(img.pixels.len() * 3);
    for p in &img.pixels {
        for &c in &p[..3] {
            out.push(code(c, clamped));
        }
    }
    out
}

/// FLIP error map of `test` against `reference` (same size; the caller checks).
pub fn flip_map(reference: &Image, test: &Image) -> FlipMap {
    let mut clamped = 0;
    let r = to_rgb8(reference, &mut clamped);
    let t = to_rgb8(test, &mut clamped);
    let (w, h) = (reference.width, reference.height);
    let ri = nv_flip::FlipImageRgb8::with_data(w, h, &r);
    let ti = nv_flip::FlipImageRgb8::with_data(w, h, &t);
    let map = nv_flip::flip(ri, ti, pixels_per_degree());
    FlipMap {
        width: w,
        height: h,
        values: map.to_vec(),
        clamped,
    }
}

/// Mean FLIP over the pixels for which `keep(i)` holds (f64 sum); 0 for none.
pub fn mean(map: &FlipMap, keep: impl Fn(usize) -> bool) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (i, &v) in map.values.iter().enumerate() {
        if keep(i) {
            sum += v as f64;
            n += 1;
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// FLIP's weighted percentile (fraction in [0, 1]) of the kept pixels, through FLIP's pool, as
/// wgpu's `ComparisonType::Percentile`.
pub fn weighted_percentile(map: &FlipMap, fraction: f64, keep: impl Fn(usize) -> bool) -> f64 {
    let kept: Vec<f32> = map
        .values
        .iter()
        .enumerate()
        .filter(|&(i, _)| keep(i))
        .map(|(_, &v)| v)
        .collect();
    if kept.is_empty() {
        return 0.0;
    }
    let img = nv_flip::FlipImageFloat::with_data(kept.len() as u32, 1, &kept);
    let mut pool = nv_flip::FlipPool::from_image(&img);
    pool.get_percentile(fraction as f32, true) as f64
}
