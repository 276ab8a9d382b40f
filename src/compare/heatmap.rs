//! Difference heat maps: where two images differ and by how much, in the magma colour map.
//!
//! Each compared pixel's error (the largest |reference - test| over R, G, B, linear) is divided by
//! the scale (the image's maximum error unless given) and mapped through magma's 256 entries
//! (FLIP's table, from nv-flip): black = no difference, pale yellow = the scale or more. Pixels
//! that were not compared (outside the mask, or uncovered in both images) are mid grey; pixels
//! whose coverage differs are cyan (a colour magma never uses). Below the image a legend strip,
//! [`LEGEND_HEIGHT`] pixels tall, runs through the colour map from 0 at the left to the scale at
//! the right; the scale itself is printed in the diff report.
//!
//! The result is an [`Image`] whose sRGB-encoded PNG holds exactly the magma codes (values are
//! stored decoded, and the 8-bit sRGB round trip is exact).

use super::{PixelRule, Selection};
use crate::image_io::{self, Image};
use crate::scene::Encoding;
use std::path::Path;

/// Height of the legend strip below the map, pixels (a gap row, then the gradient).
pub const LEGEND_HEIGHT: u32 = 8;

/// Not compared: mid grey, sRGB code 128.
const NOT_COMPARED: [u8; 3] = [128, 128, 128];
/// Coverage differs: cyan.
const COVERAGE: [u8; 3] = [0, 255, 255];

/// The 256 magma colours, sRGB codes.
pub fn magma() -> Vec<[u8; 3]> {
    nv_flip::magma_lut()
        .to_vec()
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}

fn linear(c: [u8; 3]) -> [f64; 4] {
    let d = |v: u8| image_io::decode(v, Encoding::Srgb);
    [d(c[0]), d(c[1]), d(c[2]), 1.0]
}

/// The magma entry for error `e` at `scale`: index round(255 min(e / scale, 1)); scale 0 maps
/// every error to index 0 (the images are identical).
pub fn colour(e: f64, scale: f64, lut: &[[u8; 3]]) -> [u8; 3] {
    let t = if scale > 0.0 {
        (e / scale).clamp(0.0, 1.0)
    } else {
        0.0
    };
    lut[(255.0 * t).round() as usize]
}

/// The heat map of `test` against `reference` (the caller has checked the sizes), with the
/// legend strip below it. `scale` = None: the largest compared error.
pub(crate) fn render(
    reference: &Image,
    test: &Image,
    rule: &PixelRule,
    selection: &Selection,
    scale: Option<f64>,
) -> (Image, f64) {
    let lut = magma();
    let (w, h) = (reference.width, reference.height);
    let errors: Vec<Option<Option<f64>>> = (0..reference.pixels.len())
        .map(|i| {
            if !selection.selected(i) {
                return None;
            }
            let (r, t) = (reference.pixels[i], test.pixels[i]);
            if rule.both_uncovered(r, t) {
                None
            } else {
                Some(rule.error(r, t))
            }
        })
        .collect();
    let scale = scale.unwrap_or_else(|| {
        errors
            .iter()
            .filter_map(|e| e.flatten())
            .fold(0.0, f64::max)
    });
    let mut out = Image::new(w, h + LEGEND_HEIGHT, linear([0, 0, 0]));
    for (i, e) in errors.iter().enumerate() {
        let c = match e {
            None => NOT_COMPARED,
            Some(None) => COVERAGE,
            Some(Some(e)) => colour(*e, scale, &lut),
        };
        out.pixels[i] = linear(c);
    }
    // Legend: one black gap row, then the gradient from 0 (left) to the scale (right).
    for y in h + 1..h + LEGEND_HEIGHT {
        for x in 0..w {
            let t = if w > 1 {
                x as f64 / (w - 1) as f64
            } else {
                1.0
            };
            out.set(x, y, linear(colour(t, 1.0, &lut)));
        }
    }
    (out, scale)
}

/// Writes a heat map PNG (sRGB) atomically.
pub fn write(path: &Path, map: &Image) -> Result<(), image_io::ImageError> {
    image_io::write(path, map, Encoding::Srgb)
}
