//! The statistical tier: the Z-test against a variance image accepts noise drawn from the
//! reference's own distribution at the nominal rate, and rejects a bias of three standard errors.
//!
//! Images are synthetic: a 16 x 16 reference with values in [0.2, 0.8] and a per-pixel standard
//! error sigma in [0.005, 0.05]; a "Monte Carlo estimate" is ref + sigma * N(0, 1) per channel,
//! from a seeded SplitMix64 + Box-Muller generator (deterministic: the counts below are the same
//! on every run and platform).

use phong_oracle::compare::{DiffOptions, diff, stats};
use phong_oracle::image_io::Image;

/// SplitMix64 (Steele et al.): a seeded, statistically sound 64-bit generator.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1]: 53 random bits, never 0 (Box-Muller takes a logarithm).
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal by Box-Muller (one of the pair).
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

const W: u32 = 16;
const H: u32 = 16;

/// The reference and its variance image (sigma^2 per channel).
fn reference() -> (Image, Image) {
    let mut r = Image::new(W, H, [0.0; 4]);
    let mut v = Image::new(W, H, [0.0; 4]);
    for y in 0..H {
        for x in 0..W {
            let t = (x + W * y) as f64 / (W * H) as f64;
            r.set(x, y, [0.2 + 0.6 * t, 0.8 - 0.6 * t, 0.5, 1.0]);
            let s = [0.005 + 0.045 * t, 0.05 - 0.045 * t, 0.02];
            v.set(x, y, [s[0] * s[0], s[1] * s[1], s[2] * s[2], 1.0]);
        }
    }
    (r, v)
}

/// ref + (bias + N(0, 1)) * sigma per channel.
fn estimate(r: &Image, var: &Image, bias: f64, rng: &mut Rng) -> Image {
    let mut out = r.clone();
    for (p, v) in out.pixels.iter_mut().zip(&var.pixels) {
        for c in 0..3 {
            p[c] += (bias + rng.normal()) * v[c].sqrt();
        }
    }
    out
}

fn ztest(alpha: f64, var: &Image) -> DiffOptions {
    DiffOptions {
        variance: Some(var.clone()),
        alpha,
        ..DiffOptions::default()
    }
}

/// Binomial acceptance interval: mean n p, half-width k sqrt(n p (1 - p)).
fn binomial_bounds(n: usize, p: f64, k: f64) -> (f64, f64) {
    let mean = n as f64 * p;
    let sd = (n as f64 * p * (1.0 - p)).sqrt();
    (mean - k * sd, mean + k * sd)
}

#[test]
fn unbiased_noise_passes_at_the_nominal_rate() {
    // 1,000 images from the null distribution. Sidak's level makes the family-wise rate exact:
    // an image rejects any of its 768 channel tests with probability alpha. At alpha = 0.1 the
    // count of images with a rejection is Binomial(1000, 0.1): mean 100, sd 9.49. Accept within
    // 4.5 sd, [57.3, 142.7]: a correct implementation falls outside with probability 6.8e-6
    // (normal tail), while a missing Sidak correction (level 0.1 per test: every image rejects)
    // or a level N times too small (rate ~1e-4: no image rejects) falls far outside.
    let (r, var) = reference();
    let mut rng = Rng(0x5EED_0001);
    let n = 1000;
    for alpha in [0.1, 0.01] {
        let opts = ztest(alpha, &var);
        let (mut with_rejection, mut gate_pass, mut rejected_tests) = (0, 0, 0);
        for _ in 0..n {
            let t = estimate(&r, &var, 0.0, &mut rng);
            let z = diff(&r, &t, &opts).unwrap().ztest.unwrap();
            assert_eq!(z.tests, 768);
            with_rejection += (z.rejected > 0) as usize;
            gate_pass += z.pass as usize;
            rejected_tests += z.rejected;
        }
        let level = stats::sidak_level(alpha, 768);
        println!(
            "alpha {alpha}: {} of {n} unbiased images rejected no test (nominal {:.1}); \
             {rejected_tests} of {} channel tests rejected (nominal {:.2}, level {level:.3e}); \
             {gate_pass} of {n} pass the 99.75 % gate",
            n - with_rejection,
            n as f64 * (1.0 - alpha),
            n * 768,
            (n * 768) as f64 * level
        );
        let (lo, hi) = binomial_bounds(n, alpha, 4.5);
        let k = with_rejection as f64;
        assert!(
            (lo.max(0.0)..=hi).contains(&k),
            "alpha {alpha}: {with_rejection} images with a rejection, expected {:.1} within [{lo:.1}, {hi:.1}]",
            n as f64 * alpha
        );
        // Mitsuba's gate allows 0.25 % = 1.9 rejections per image; an unbiased image rejects
        // Poisson(alpha) tests, P(>= 2) <= alpha^2 / 2 = 5e-3: expect about 5 failures at
        // alpha = 0.1, bound it by 4.5 sd of Binomial(1000, 5e-3), i.e. <= 15.
        let (_, hi) = binomial_bounds(n, alpha * alpha / 2.0, 4.5);
        assert!(
            ((n - gate_pass) as f64) <= hi,
            "alpha {alpha}: {} unbiased images failed the gate, bound {hi:.1}",
            n - gate_pass
        );
    }
}

#[test]
fn a_bias_of_three_standard_errors_fails() {
    // With every channel biased by 3 sigma, z ~ N(3, 1). The Sidak critical value for 768 tests
    // at alpha = 0.01 is |z| = 4.36, so each test rejects with probability
    // P(N(0,1) > 1.36) = 8.7 %, far above the 0.25 % the gate allows: every image fails. The
    // expected count of rejected tests is 66.8 of 768, sd 7.8; require at least 2 % (15.4).
    let (r, var) = reference();
    let opts = ztest(0.01, &var);
    let mut rng = Rng(0x5EED_0002);
    for _ in 0..50 {
        let t = estimate(&r, &var, 3.0, &mut rng);
        let rep = diff(&r, &t, &opts).unwrap();
        let z = rep.ztest.as_ref().unwrap();
        assert!(!rep.pass && !z.pass, "{}", rep.human());
        assert!(
            z.rejected as f64 >= 0.02 * 768.0,
            "only {} rejected",
            z.rejected
        );
        assert_eq!(rep.reasons.len(), 1, "{:?}", rep.reasons);
        // The report names failing pixels, worst first.
        assert!(!z.failing.is_empty());
        assert_eq!(z.failing[0].3.abs(), z.max_abs_z);
    }
    // Deliberately right: the same noise without the bias passes.
    let t = estimate(&r, &var, 0.0, &mut Rng(0x5EED_0002));
    assert!(diff(&r, &t, &opts).unwrap().pass);
}

#[test]
fn deterministic_pixels_are_held_to_storage_precision() {
    // Zero variance (a background): equal values pass, one 8-bit code off is rejected.
    let r = Image::new(8, 8, [0.25, 0.5, 0.75, 1.0]);
    let var = Image::new(8, 8, [0.0, 0.0, 0.0, 1.0]);
    let opts = ztest(0.01, &var);
    // f32 storage of both sides (as two EXRs) is allowed.
    let mut t = r.clone();
    for p in t.pixels.iter_mut() {
        p[0] = p[0] as f32 as f64;
        p[1] = (p[1] as f32 as f64) * (1.0 + f32::EPSILON as f64 / 2.0);
    }
    assert!(diff(&r, &t, &opts).unwrap().pass);
    let mut off = r.clone();
    off.pixels[10][2] += 1.0 / 255.0;
    let rep = diff(&r, &off, &opts).unwrap();
    let z = rep.ztest.unwrap();
    assert_eq!((z.rejected, z.failing_pixels), (1, 1));
    assert_eq!((z.failing[0].0, z.failing[0].1, z.failing[0].2), (2, 1, 2));
}
