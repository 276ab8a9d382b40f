//! Error statistics of a set of per-pixel differences: mean absolute error, RMS, PSNR, the
//! maximum with where it is, and percentiles.
//!
//! Everything here is computed in f64 from the f64 differences, summed in pixel order (so results
//! are reproducible bit for bit). Percentiles are *nearest-rank*: the P-th percentile of n values
//! is the smallest value v such that at least P % of the values are <= v (rank ceil(P n / 100)),
//! each compared pixel weighing the same. The nearest rank never invents a value that is not in
//! the image and is checkable by hand on small images.

use serde_json::{Value, json};

/// The percentiles every report carries, in percent.
pub const PERCENTILES: [f64; 4] = [50.0, 90.0, 95.0, 99.0];

/// Channel names, in pixel order.
pub const CHANNELS: [&str; 4] = ["R", "G", "B", "A"];

/// The largest error and where it is. When no pixel's colour was compared (every pixel masked
/// out or differing in coverage) it is 0 at (0, 0), channel R: check `compared_pixels`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxError {
    /// |reference - test|, linear.
    pub value: f64,
    pub x: u32,
    pub y: u32,
    /// 0 = R, 1 = G, 2 = B.
    pub channel: usize,
}

impl MaxError {
    pub const NONE: MaxError = MaxError {
        value: 0.0,
        x: 0,
        y: 0,
        channel: 0,
    };

    pub fn to_json(&self) -> Value {
        json!({"value": self.value, "x": self.x, "y": self.y, "channel": CHANNELS[self.channel]})
    }
}

/// Statistics of absolute errors: of one channel, or of all three together.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorStats {
    /// Mean absolute error, linear.
    pub mean: f64,
    /// Root mean square error, linear.
    pub rms: f64,
    /// Peak signal-to-noise ratio in dB with peak 1 (linear [0, 1]): 10 log10(1 / MSE).
    /// Infinite when the MSE is 0 (identical images).
    pub psnr: f64,
    pub max: MaxError,
    /// (percent, value) for each of [`PERCENTILES`], nearest rank.
    pub percentiles: Vec<(f64, f64)>,
}

impl ErrorStats {
    /// From the sum of |e|, the sum of e^2 and the number of values; percentiles from `values`
    /// (reordered in place).
    pub fn new(sum_abs: f64, sum_sq: f64, n: usize, max: MaxError, values: &mut [f64]) -> Self {
        let (mean, mse) = if n == 0 {
            (0.0, 0.0)
        } else {
            (sum_abs / n as f64, sum_sq / n as f64)
        };
        ErrorStats {
            mean,
            rms: mse.sqrt(),
            psnr: psnr(mse),
            max,
            percentiles: percentiles(values, &PERCENTILES),
        }
    }

    pub fn percentile(&self, p: f64) -> Option<f64> {
        self.percentiles
            .iter()
            .find(|(q, _)| *q == p)
            .map(|&(_, v)| v)
    }

    pub fn to_json(&self) -> Value {
        json!({
            "mean": self.mean,
            "rms": self.rms,
            "psnr": finite_or_null(self.psnr),
            "max": self.max.to_json(),
            "percentiles": percentiles_json(&self.percentiles),
        })
    }
}

/// PSNR in dB for peak 1: 10 log10(1 / mse); +inf for mse = 0.
pub fn psnr(mse: f64) -> f64 {
    if mse <= 0.0 {
        f64::INFINITY
    } else {
        -10.0 * mse.log10()
    }
}

/// Nearest-rank percentiles of `values` (non-negative, finite), for each percent in `ps`
/// (ascending, in (0, 100]). Reorders `values`. An empty set gives 0 for every percentile.
///
/// Cost: one selection per percentile, each on the part of the slice above the previous rank, so
/// about 1.6 n comparisons for [50, 90, 95, 99] instead of a sort's n log n.
pub fn percentiles(values: &mut [f64], ps: &[f64]) -> Vec<(f64, f64)> {
    let n = values.len();
    let mut out = Vec::with_capacity(ps.len());
    let mut lo = 0;
    for &p in ps {
        if n == 0 {
            out.push((p, 0.0));
            continue;
        }
        let rank = nearest_rank(p, n);
        // `rank` is 1-based; everything below `lo` is already <= values[lo..].
        let k = rank - 1;
        let v = if k < lo {
            values[k]
        } else {
            let (_, v, _) = values[lo..].select_nth_unstable_by(k - lo, f64::total_cmp);
            *v
        };
        lo = k;
        out.push((p, v));
    }
    out
}

/// The 1-based nearest rank of percentile `p` (percent) among `n` values: ceil(p n / 100),
/// clamped to [1, n]. Computed in integers of p * 1e6 so that 90 % of 10 is exactly 9.
pub fn nearest_rank(p: f64, n: usize) -> usize {
    let micro = (p * 1e6).round() as u128;
    let r = (micro * n as u128).div_ceil(100_000_000) as usize;
    r.clamp(1, n)
}

pub(crate) fn percentiles_json(ps: &[(f64, f64)]) -> Value {
    let mut m = serde_json::Map::new();
    for &(p, v) in ps {
        m.insert(format!("{p}"), json!(v));
    }
    Value::Object(m)
}

pub(crate) fn finite_or_null(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_is_the_textbook_one() {
        // ceil(P n / 100): 50 % of 10 -> 5, 90 % of 10 -> 9, 95 % of 10 -> ceil(9.5) = 10,
        // 99 % of 100 -> 99, 50 % of 1 -> 1.
        assert_eq!(nearest_rank(50.0, 10), 5);
        assert_eq!(nearest_rank(90.0, 10), 9);
        assert_eq!(nearest_rank(95.0, 10), 10);
        assert_eq!(nearest_rank(99.0, 100), 99);
        assert_eq!(nearest_rank(50.0, 1), 1);
        assert_eq!(nearest_rank(100.0, 7), 7);
    }

    #[test]
    fn percentiles_of_one_to_ten() {
        // The values 1..=10 shuffled: nearest rank gives the rank itself.
        let mut v = [7.0, 3.0, 10.0, 1.0, 5.0, 9.0, 2.0, 8.0, 4.0, 6.0];
        let p = percentiles(&mut v, &PERCENTILES);
        assert_eq!(
            p,
            vec![(50.0, 5.0), (90.0, 9.0), (95.0, 10.0), (99.0, 10.0)]
        );
    }

    #[test]
    fn psnr_of_a_known_mse() {
        // MSE 0.01 -> 10 log10(1 / 0.01) = 20 dB exactly; MSE 1e-4 -> 40 dB.
        assert_eq!(psnr(0.01), 20.0);
        assert_eq!(psnr(1e-4), 40.0);
        assert_eq!(psnr(0.0), f64::INFINITY);
    }
}
