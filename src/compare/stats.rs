//! The statistical tier: a per-pixel Z-test of a Monte Carlo image against a reference whose
//! per-pixel variance is known, as Mitsuba 3's own render tests do it.
//!
//! Null hypothesis, per pixel and channel: the test value is an unbiased estimate of the
//! reference value with variance `var / spp` (`var` from the variance image, the per-sample
//! variance when `spp` > 1 or the variance of the estimate itself when `spp` = 1). Then
//! z = (test - ref) / sqrt(max(var / spp, floor)) is standard normal and its two-sided p-value is
//! p = erfc(|z| / sqrt 2). With N tests in the image, each is run at Sidak's corrected level
//! alpha_1 = 1 - (1 - alpha)^(1/N), so that an image drawn from the null distribution rejects
//! *any* test with probability exactly alpha (for independent pixels). The image passes when at
//! least [`ZTEST_PASS_FRACTION`] of its tests accept (Mitsuba's rule).
//!
//! Choice where Mitsuba is loose: N here is the number of channel tests actually run (3 per
//! compared pixel); Mitsuba's corrects for the pixel count and counts channels / 3.
//! The reference is assumed converged (its own noise ignored), as in Mitsuba.

use crate::tolerance::{ZTEST_PASS_FRACTION, ZTEST_VARIANCE_FLOOR};
use serde_json::{Value, json};

/// The outcome of the Z-test over an image.
#[derive(Debug, Clone, PartialEq)]
pub struct ZTestReport {
    /// Family-wise significance level asked for.
    pub alpha: f64,
    /// Sidak-corrected per-test level, 1 - (1 - alpha)^(1/tests).
    pub level: f64,
    /// Number of channel tests run (3 per compared pixel).
    pub tests: usize,
    /// Tests whose p-value fell below `level`.
    pub rejected: usize,
    /// Fraction of tests that accepted.
    pub accepted_fraction: f64,
    /// Mitsuba's gate: accepted_fraction >= ZTEST_PASS_FRACTION.
    pub pass: bool,
    /// Pixels with at least one rejected channel, (x, y, channel, z), worst |z| first, at most
    /// [`MAX_LISTED`].
    pub failing: Vec<(u32, u32, usize, f64)>,
    /// Pixels with at least one rejected channel.
    pub failing_pixels: usize,
    /// The largest |z| in the image.
    pub max_abs_z: f64,
}

/// How many failing pixels a report lists.
pub const MAX_LISTED: usize = 20;

impl ZTestReport {
    pub fn to_json(&self) -> Value {
        let failing: Vec<Value> = self
            .failing
            .iter()
            .map(|&(x, y, c, z)| {
                json!({"x": x, "y": y, "channel": super::metrics::CHANNELS[c], "z": z,
                       "p": two_sided_p(z)})
            })
            .collect();
        json!({
            "pass": self.pass,
            "alpha": self.alpha,
            "level": self.level,
            "tests": self.tests,
            "rejected": self.rejected,
            "accepted_fraction": self.accepted_fraction,
            "required_fraction": ZTEST_PASS_FRACTION,
            "failing_pixels": self.failing_pixels,
            "max_abs_z": self.max_abs_z,
            "failing": failing,
        })
    }
}

/// Sidak's per-test level for `tests` independent tests at family-wise level `alpha`:
/// 1 - (1 - alpha)^(1/tests), computed as -expm1(ln1p(-alpha) / tests) to keep its digits
/// when it is ~1e-8.
pub fn sidak_level(alpha: f64, tests: usize) -> f64 {
    if tests == 0 {
        return alpha;
    }
    -((-alpha).ln_1p() / tests as f64).exp_m1()
}

/// The z statistic of one channel test.
pub fn z_score(test: f64, reference: f64, variance: f64, spp: u32) -> f64 {
    let var = (variance / spp as f64).max(ZTEST_VARIANCE_FLOOR);
    (test - reference) / var.sqrt()
}

/// Two-sided p-value of a standard normal statistic: P(|Z| >= |z|) = erfc(|z| / sqrt 2).
pub fn two_sided_p(z: f64) -> f64 {
    erfc(z.abs() / std::f64::consts::SQRT_2)
}

/// The complementary error function, relative error < 1.2e-7 everywhere (the Chebyshev fit of
/// Numerical Recipes' `erfcc`). Relative accuracy in the tail is what a p-value of 1e-6 needs;
/// 1.2e-7 relative moves a Sidak threshold of z ~ 4.4 by < 1e-7 standard errors.
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// Accumulates channel tests in pixel order, then decides.
pub(crate) struct ZTest {
    alpha: f64,
    spp: u32,
    /// Every test's (x, y, channel, z); the decision needs N before it can compare.
    zs: Vec<(u32, u32, u8, f32)>,
}

impl ZTest {
    pub(crate) fn new(alpha: f64, spp: u32) -> Self {
        ZTest {
            alpha,
            spp,
            zs: Vec::new(),
        }
    }

    /// One compared pixel: three channel tests.
    pub(crate) fn push(
        &mut self,
        x: u32,
        y: u32,
        reference: [f64; 4],
        test: [f64; 4],
        var: [f64; 4],
    ) {
        for c in 0..3 {
            let z = z_score(test[c], reference[c], var[c], self.spp);
            self.zs.push((x, y, c as u8, z as f32));
        }
    }

    pub(crate) fn finish(self) -> ZTestReport {
        let tests = self.zs.len();
        let level = sidak_level(self.alpha, tests);
        // p < level  <=>  |z| > z_crit; the p-value is monotone in |z|, so compute it per test
        // (cheap enough) rather than invert erfc.
        let mut rejected = Vec::new();
        let mut max_abs_z = 0.0f64;
        for &(x, y, c, z) in &self.zs {
            let z = z as f64;
            max_abs_z = max_abs_z.max(z.abs());
            if two_sided_p(z) < level {
                rejected.push((x, y, c as usize, z));
            }
        }
        let accepted_fraction = if tests == 0 {
            1.0
        } else {
            (tests - rejected.len()) as f64 / tests as f64
        };
        let mut failing_pixels = 0;
        let mut last = None;
        for &(x, y, _, _) in &rejected {
            if last != Some((x, y)) {
                failing_pixels += 1;
                last = Some((x, y));
            }
        }
        let n_rejected = rejected.len();
        rejected.sort_by(|a, b| b.3.abs().total_cmp(&a.3.abs()));
        rejected.truncate(MAX_LISTED);
        ZTestReport {
            alpha: self.alpha,
            level,
            tests,
            rejected: n_rejected,
            accepted_fraction,
            pass: accepted_fraction >= ZTEST_PASS_FRACTION,
            failing: rejected,
            failing_pixels,
            max_abs_z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_known_values() {
        // erfc(0) = 1; erfc(1) = 0.157299207050285; erfc(3) = 2.20904969985854e-5 (A&S table
        // 7.1); the p-value of z = 1.959963985 is 0.05.
        let cases = [
            (0.0, 1.0),
            (1.0, 0.157_299_207_050_285),
            (3.0, 2.209_049_699_858_54e-5),
        ];
        for (x, want) in cases {
            let got = erfc(x);
            let rel = ((got - want) / want).abs();
            assert!(
                rel < 1.2e-7,
                "erfc({x}): expected {want}, got {got}, rel {rel:e}, bound 1.2e-7"
            );
        }
        let p = two_sided_p(1.959_963_985);
        assert!((p - 0.05).abs() < 0.05 * 1.2e-7, "p(1.96) = {p}");
        assert!((erfc(-1.0) - (2.0 - 0.157_299_207_050_285)).abs() < 1e-7);
    }

    #[test]
    fn sidak_level_inverts_the_family_rate() {
        // (1 - level)^N = 1 - alpha by construction.
        for n in [1usize, 768, 1_000_000] {
            let l = sidak_level(0.01, n);
            let family = 1.0 - (1.0 - l).powf(n as f64);
            assert!(
                (family - 0.01).abs() < 1e-9,
                "n {n}: level {l:e} gives family rate {family}"
            );
        }
        assert_eq!(sidak_level(0.01, 1), 0.01);
    }
}
