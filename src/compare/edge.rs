//! Edge tolerance: forgive a pixel that differs only because the two renderers put an edge in a
//! slightly different place.
//!
//! Renderers with different coverage rules (top-left vs "centre inside or on any edge", pixel
//! corners vs centres, MSAA patterns) disagree along silhouettes by a pixel. The GMU graphics101
//! autograder's neighbourhood rule forgives that: a pixel passes if the test pixel matches *some*
//! reference pixel within `radius` pixels (Chebyshev distance, the (2r+1)^2 window clipped to the
//! image) **and** the reference pixel matches some test pixel within the same window. Checking
//! both directions matters: one direction alone forgives a test image that drops a thin feature
//! (every dropped pixel finds background nearby in the reference), the other one that adds one.
//!
//! The tolerated error of a pixel is max(best forward, best backward) where each best is the
//! smallest [`PixelRule::error`] over the window (the pixel itself included). Pixels whose
//! coverage matches nowhere in the window have no tolerated error at all.

use super::PixelRule;
use crate::image_io::Image;

/// The best-match error of pixel (x, y) in both directions within `radius`, or `None` when some
/// direction finds no pixel with matching coverage.
pub fn tolerated_error(
    reference: &Image,
    test: &Image,
    rule: &PixelRule,
    x: u32,
    y: u32,
    radius: u32,
) -> Option<f64> {
    let fwd = best_match(test.get(x, y), reference, rule, x, y, radius)?;
    let bwd = best_match(reference.get(x, y), test, rule, x, y, radius)?;
    Some(fwd.max(bwd))
}

/// The smallest error between `p` and a pixel of `other` within `radius` of (x, y).
fn best_match(
    p: [f64; 4],
    other: &Image,
    rule: &PixelRule,
    x: u32,
    y: u32,
    radius: u32,
) -> Option<f64> {
    let x0 = x.saturating_sub(radius);
    let y0 = y.saturating_sub(radius);
    let x1 = x.saturating_add(radius).min(other.width - 1);
    let y1 = y.saturating_add(radius).min(other.height - 1);
    let mut best: Option<f64> = None;
    for yy in y0..=y1 {
        for xx in x0..=x1 {
            if let Some(e) = rule.error(other.get(xx, yy), p)
                && best.is_none_or(|b| e < b)
            {
                best = Some(e);
                if e == 0.0 {
                    return best;
                }
            }
        }
    }
    best
}
