//! Image comparison: the one place where images from different renderers meet (ours, Mitsuba 3,
//! pyrender, students'). Tests, fixtures and the grader all decide "same image or not" here.
//!
//! [`diff`] compares a test image with a reference of the same size and returns a [`DiffReport`]:
//! error statistics ([`metrics`]), optional FLIP ([`flip`]), and a pass/fail verdict from gates
//! modelled on OpenImageIO's `idiff`:
//!
//! - **fail gate** (`fail`, `fail_percent`, `allow_failures`): a pixel *fails* when its largest
//!   channel error exceeds `fail` (or its coverage differs); the image fails when the number of
//!   failed pixels exceeds both `allow_failures` and `fail_percent` % of the compared pixels.
//! - **hard-fail gate** (`hard_fail`): the image fails if any pixel's error exceeds it.
//! - **FLIP gates** (`flip_mean`, `flip_percentile` = (fraction, threshold)), as wgpu's tests.
//! - **Z-test gate** (`variance`): the statistical tier ([`stats`]); it *replaces* the per-pixel
//!   `fail` test (noise would fail it), coverage mismatches still fail pixels.
//!
//! With `edge_tolerance` = r > 0 a pixel that fails is compared with its neighbourhood in both
//! directions ([`edge`]); it passes if both best matches are within `fail` (counted in
//! `edge_tolerated`). The fail and hard-fail gates use these tolerated errors; the statistics
//! describe the images as they are (no tolerance).
//!
//! **Alpha.** Alpha is coverage. Coverage is compared only when *both* images carry it (some
//! alpha below 1 - [`COVERAGE_TOL`]); an opaque image (an RGB PNG) says nothing about coverage, so
//! then colour is compared at every pixel, background included. When both carry it, colour is
//! compared where both are covered (alpha > COVERAGE_TOL), pixels uncovered in both are skipped,
//! and a pixel whose alphas differ by more than COVERAGE_TOL is a *coverage mismatch*: reported
//! separately and counted as a failed pixel.
//!
//! **Mask.** Only pixels where the mask is set (red >= 0.5 and alpha >= 0.5, i.e. white on a
//! black or transparent mask) take part in statistics and gates.
//!
//! **Defaults** ([`DiffOptions::default`]): fail = half an 8-bit linear code
//! ([`DIFF_FAIL_LINEAR_PNG`], 1.96e-3), fail_percent = 0, allow_failures = 0, hard_fail = inf,
//! no edge tolerance, alpha = 0.01, no FLIP. That is idiff's rule with idiff's 1e-6 widened to
//! the smallest difference an 8-bit PNG can show, so an EXR and its own PNG compare equal while
//! anything visible fails. [`default_fail`] widens it to [`DIFF_FAIL_SRGB_PNG`] when a side is an
//! sRGB PNG.

pub mod edge;
pub mod flip;
pub mod heatmap;
pub mod metrics;
pub mod stats;

pub use metrics::{ErrorStats, MaxError};
pub use stats::ZTestReport;

use crate::image_io::Image;
use crate::scene::Encoding;
use crate::tolerance::{COVERAGE_TOL, DIFF_FAIL_LINEAR_PNG, DIFF_FAIL_SRGB_PNG};
use metrics::{CHANNELS, finite_or_null, percentiles_json};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// How a comparison is judged. `Default` documents the defaults (module docs).
#[derive(Debug, Clone)]
pub struct DiffOptions {
    /// Per-pixel failure threshold on the largest channel error, linear.
    pub fail: f64,
    /// Percent of compared pixels allowed to fail, [0, 100].
    pub fail_percent: f64,
    /// Any pixel error above this fails the image; `f64::INFINITY` disables the gate.
    pub hard_fail: f64,
    /// Number of failed pixels always allowed.
    pub allow_failures: usize,
    /// Neighbourhood radius (pixels, Chebyshev) of the edge tolerance; 0 = strict.
    pub edge_tolerance: u32,
    /// Per-pixel variance image of the reference (R, G, B used): enables the Z-test.
    pub variance: Option<Image>,
    /// Samples per pixel of the test image: the Z-test uses variance / variance_spp. 1 when the
    /// variance image is already the variance of the pixel estimate.
    pub variance_spp: u32,
    /// Family-wise significance level of the Z-test, in (0, 1).
    pub alpha: f64,
    /// Compare only where the mask is set (red >= 0.5 and alpha >= 0.5).
    pub mask: Option<Image>,
    /// Gate: mean FLIP must be <= this.
    pub flip_mean: Option<f64>,
    /// Gate: FLIP's weighted percentile at `fraction` (in (0, 1]) must be <= `threshold`.
    pub flip_percentile: Option<(f64, f64)>,
    /// Compute FLIP even without a FLIP gate (implied by one).
    pub compute_flip: bool,
}

impl Default for DiffOptions {
    fn default() -> Self {
        DiffOptions {
            fail: DIFF_FAIL_LINEAR_PNG,
            fail_percent: 0.0,
            hard_fail: f64::INFINITY,
            allow_failures: 0,
            edge_tolerance: 0,
            variance: None,
            variance_spp: 1,
            alpha: 0.01,
            mask: None,
            flip_mean: None,
            flip_percentile: None,
            compute_flip: false,
        }
    }
}

/// Where an image came from, for choosing the default `fail`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// An EXR file or an in-memory render: no quantisation.
    Float,
    /// An 8-bit (or 16-bit) PNG decoded with this encoding.
    Png(Encoding),
}

impl Source {
    /// The source of an image file, by extension.
    pub fn of(path: &Path, encoding: Encoding) -> Source {
        match crate::image_io::Format::of(path) {
            Ok(crate::image_io::Format::Png) => Source::Png(encoding),
            _ => Source::Float,
        }
    }
}

/// The default `fail` for comparing images from these sources: half an sRGB code at its widest
/// ([`DIFF_FAIL_SRGB_PNG`]) if either side is an sRGB PNG, else half a linear code
/// ([`DIFF_FAIL_LINEAR_PNG`]).
pub fn default_fail(reference: Source, test: Source) -> f64 {
    let srgb = Source::Png(Encoding::Srgb);
    if reference == srgb || test == srgb {
        DIFF_FAIL_SRGB_PNG
    } else {
        DIFF_FAIL_LINEAR_PNG
    }
}

/// Why two images could not be compared at all.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error(
        "size mismatch: the reference is {ref_w} x {ref_h} pixels, the {what} is {other_w} x {other_h}"
    )]
    Size {
        what: &'static str,
        ref_w: u32,
        ref_h: u32,
        other_w: u32,
        other_h: u32,
    },
    #[error("invalid option {name}: {message}")]
    Option { name: &'static str, message: String },
    #[error("the mask selects no pixel")]
    EmptyMask,
    #[error("variance image: {message} at pixel ({x}, {y}), channel {channel}")]
    Variance {
        x: u32,
        y: u32,
        channel: &'static str,
        message: String,
    },
    #[error(transparent)]
    Image(#[from] crate::image_io::ImageError),
}

/// One pass/fail gate and how it came out.
#[derive(Debug, Clone, PartialEq)]
pub struct Gate {
    /// "fail", "hardfail", "coverage", "flip_mean", "flip_percentile", "ztest".
    pub name: &'static str,
    pub pass: bool,
    /// Human explanation (why it failed, or what it checked).
    pub message: String,
}

/// Everything a comparison found. Field names follow SPEC section 9's JSON.
#[derive(Debug, Clone)]
pub struct DiffReport {
    pub pass: bool,
    pub width: u32,
    pub height: u32,
    /// Mean absolute error over R, G, B of the colour-compared pixels, linear.
    pub mean: f64,
    /// RMS error over R, G, B, linear.
    pub rms: f64,
    /// PSNR (peak 1) over R, G, B, dB; +inf when identical.
    pub psnr: f64,
    /// Largest channel error and where.
    pub max: MaxError,
    /// Nearest-rank percentiles (50, 90, 95, 99) of the per-pixel error (largest channel).
    pub percentiles: Vec<(f64, f64)>,
    /// Per channel R, G, B: mean, rms, psnr, max, percentiles.
    pub channels: Vec<ErrorStats>,
    /// Mean FLIP over the selected pixels, when computed.
    pub flip_mean: Option<f64>,
    /// (fraction, FLIP weighted percentile), when a percentile gate was given.
    pub flip_percentile: Option<(f64, f64)>,
    /// Colour samples FLIP had to clamp to [0, 1] (HDR input).
    pub flip_clamped: usize,
    /// Pixels taking part in the gates (selected by the mask, not uncovered in both).
    pub considered_pixels: usize,
    /// Pixels whose colour was compared (the statistics' population).
    pub compared_pixels: usize,
    /// Failed pixels (after edge tolerance), and their percentage of `considered_pixels`.
    pub failed_pixels: usize,
    pub failed_percent: f64,
    /// Pixels whose error (after edge tolerance) exceeds `hard_fail`.
    pub hard_failed_pixels: usize,
    /// Whether coverage was compared (both images carry alpha).
    pub coverage_compared: bool,
    /// Pixels whose coverage differs by more than COVERAGE_TOL (before edge tolerance).
    pub coverage_mismatch: usize,
    /// Pixels that failed directly but passed through the edge tolerance.
    pub edge_tolerated: usize,
    /// The statistical comparison, with a variance image.
    pub ztest: Option<ZTestReport>,
    pub gates: Vec<Gate>,
    /// The messages of the gates that failed (empty when `pass`).
    pub reasons: Vec<String>,
    /// The thresholds used.
    pub fail: f64,
    pub fail_percent: f64,
    pub hard_fail: f64,
    pub allow_failures: usize,
    pub edge_tolerance: u32,
}

/// How two pixels are compared (see the module docs on alpha).
#[derive(Debug, Clone, Copy)]
pub struct PixelRule {
    /// Both images carry coverage.
    pub coverage: bool,
}

impl PixelRule {
    pub fn covered(&self, p: [f64; 4]) -> bool {
        !self.coverage || p[3] > COVERAGE_TOL
    }

    pub fn both_uncovered(&self, r: [f64; 4], t: [f64; 4]) -> bool {
        self.coverage && !self.covered(r) && !self.covered(t)
    }

    pub fn coverage_matches(&self, r: [f64; 4], t: [f64; 4]) -> bool {
        !self.coverage || (r[3] - t[3]).abs() <= COVERAGE_TOL
    }

    /// Largest |r_c - t_c| over R, G, B.
    pub fn colour_error(r: [f64; 4], t: [f64; 4]) -> f64 {
        (r[0] - t[0])
            .abs()
            .max((r[1] - t[1]).abs())
            .max((r[2] - t[2]).abs())
    }

    /// The gate error of a pixel pair: None when coverage differs, 0 when both are uncovered,
    /// else the largest channel error.
    pub fn error(&self, r: [f64; 4], t: [f64; 4]) -> Option<f64> {
        if !self.coverage_matches(r, t) {
            None
        } else if self.both_uncovered(r, t) {
            Some(0.0)
        } else {
            Some(Self::colour_error(r, t))
        }
    }
}

/// Which pixels take part: all, or those set in the mask.
pub(crate) struct Selection(Option<Vec<bool>>);

impl Selection {
    pub(crate) fn selected(&self, i: usize) -> bool {
        self.0.as_ref().is_none_or(|m| m[i])
    }
}

fn check_size(reference: &Image, other: &Image, what: &'static str) -> Result<(), CompareError> {
    if reference.width != other.width || reference.height != other.height {
        return Err(CompareError::Size {
            what,
            ref_w: reference.width,
            ref_h: reference.height,
            other_w: other.width,
            other_h: other.height,
        });
    }
    Ok(())
}

fn check_options(o: &DiffOptions) -> Result<(), CompareError> {
    let bad = |name, message: &str| {
        Err(CompareError::Option {
            name,
            message: message.to_string(),
        })
    };
    if !(o.fail.is_finite() && o.fail >= 0.0) {
        return bad("fail", &format!("{} must be a finite number >= 0", o.fail));
    }
    if !(0.0..=100.0).contains(&o.fail_percent) {
        return bad(
            "failpercent",
            &format!("{} must be a percentage in [0, 100]", o.fail_percent),
        );
    }
    if o.hard_fail.is_nan() || o.hard_fail < 0.0 {
        return bad("hardfail", &format!("{} must be >= 0", o.hard_fail));
    }
    if !(o.alpha > 0.0 && o.alpha < 1.0) {
        return bad(
            "alpha",
            &format!("{} must be a significance level in (0, 1)", o.alpha),
        );
    }
    if o.variance_spp == 0 {
        return bad("spp", "must be at least 1");
    }
    if let Some(t) = o.flip_mean
        && !(t.is_finite() && t >= 0.0)
    {
        return bad("flip-mean", &format!("{t} must be a finite number >= 0"));
    }
    if let Some((p, t)) = o.flip_percentile {
        if !(p > 0.0 && p <= 1.0) {
            return bad(
                "flip-percentile",
                &format!("the percentile {p} must be a fraction in (0, 1], e.g. 0.99"),
            );
        }
        if !(t.is_finite() && t >= 0.0) {
            return bad(
                "flip-percentile",
                &format!("the threshold {t} must be a finite number >= 0"),
            );
        }
    }
    if o.variance.is_some() && o.edge_tolerance > 0 {
        return bad(
            "edge-tolerance",
            "cannot be combined with a variance image (the Z-test compares pixels one to one)",
        );
    }
    Ok(())
}

/// True when some pixel is less than fully covered.
fn carries_coverage(img: &Image) -> bool {
    img.pixels.iter().any(|p| p[3] < 1.0 - COVERAGE_TOL)
}

fn selection(reference: &Image, opts: &DiffOptions) -> Result<Selection, CompareError> {
    let Some(mask) = &opts.mask else {
        return Ok(Selection(None));
    };
    check_size(reference, mask, "mask")?;
    let m: Vec<bool> = mask
        .pixels
        .iter()
        .map(|p| p[0] >= 0.5 && p[3] >= 0.5)
        .collect();
    if !m.iter().any(|&b| b) {
        return Err(CompareError::EmptyMask);
    }
    Ok(Selection(Some(m)))
}

/// Running sums of one channel.
#[derive(Default, Clone, Copy)]
struct Acc {
    sum_abs: f64,
    sum_sq: f64,
    max: f64,
    at: usize,
}

/// Compares `test` with `reference` (same size) under `opts`.
///
/// Errors: different sizes (of the test, the mask or the variance image: the message gives both
/// sizes), invalid options, an empty mask, a negative variance.
pub fn diff(
    reference: &Image,
    test: &Image,
    opts: &DiffOptions,
) -> Result<DiffReport, CompareError> {
    check_options(opts)?;
    check_size(reference, test, "test image")?;
    let sel = selection(reference, opts)?;
    if let Some(var) = &opts.variance {
        check_size(reference, var, "variance image")?;
        for (i, p) in var.pixels.iter().enumerate() {
            if let Some(c) = (0..3).find(|&c| !(p[c] >= 0.0 && p[c].is_finite())) {
                let w = var.width as usize;
                return Err(CompareError::Variance {
                    x: (i % w) as u32,
                    y: (i / w) as u32,
                    channel: CHANNELS[c],
                    message: format!("variance {} is not a finite number >= 0", p[c]),
                });
            }
        }
    }
    let rule = PixelRule {
        coverage: carries_coverage(reference) && carries_coverage(test),
    };
    let (w, n) = (reference.width as usize, reference.pixels.len());
    let zmode = opts.variance.is_some();

    let mut acc = [Acc::default(); 3];
    let mut per_pixel = Vec::with_capacity(n);
    let mut per_channel: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(n));
    let mut considered = 0usize;
    let mut failed = 0usize;
    let mut hard_failed = 0usize;
    let mut coverage_mismatch = 0usize;
    let mut edge_tolerated = 0usize;
    let mut worst_gate_error = 0.0f64;
    let mut ztest = opts
        .variance
        .as_ref()
        .map(|_| stats::ZTest::new(opts.alpha, opts.variance_spp));

    for i in 0..n {
        if !sel.selected(i) {
            continue;
        }
        let (r, t) = (reference.pixels[i], test.pixels[i]);
        if rule.both_uncovered(r, t) {
            continue;
        }
        considered += 1;
        let both_covered = rule.covered(r) && rule.covered(t);
        if both_covered {
            let mut m = 0.0f64;
            for c in 0..3 {
                let d = (r[c] - t[c]).abs();
                let a = &mut acc[c];
                a.sum_abs += d;
                a.sum_sq += d * d;
                if d > a.max {
                    a.max = d;
                    a.at = i;
                }
                per_channel[c].push(d);
                m = m.max(d);
            }
            per_pixel.push(m);
            if let (Some(z), Some(var)) = (ztest.as_mut(), &opts.variance) {
                z.push((i % w) as u32, (i / w) as u32, r, t, var.pixels[i]);
            }
        }
        let direct = rule.error(r, t);
        if direct.is_none() {
            coverage_mismatch += 1;
        }
        // The per-pixel test: coverage always; colour unless the Z-test replaces it.
        let ok = |e: Option<f64>| e.is_some_and(|e| zmode || e <= opts.fail);
        let (pixel_ok, gate_error) = if ok(direct) {
            (true, direct)
        } else if opts.edge_tolerance > 0 {
            let (x, y) = ((i % w) as u32, (i / w) as u32);
            let tol = edge::tolerated_error(reference, test, &rule, x, y, opts.edge_tolerance);
            if ok(tol) {
                edge_tolerated += 1;
                (true, tol)
            } else {
                (false, tol.or(direct))
            }
        } else {
            (false, direct)
        };
        if !pixel_ok {
            failed += 1;
        }
        // The hard-fail gate looks at colour: the tolerated error, or for a pixel whose coverage
        // matched nowhere, its own colour error when both are (partly) covered.
        let hard_error = gate_error.or(both_covered.then(|| PixelRule::colour_error(r, t)));
        if let Some(e) = hard_error {
            worst_gate_error = worst_gate_error.max(e);
            if e > opts.hard_fail {
                hard_failed += 1;
            }
        }
    }

    let compared = per_pixel.len();
    let channels: Vec<ErrorStats> = (0..3)
        .map(|c| {
            let a = acc[c];
            let max = MaxError {
                value: a.max,
                x: (a.at % w) as u32,
                y: (a.at / w) as u32,
                channel: c,
            };
            ErrorStats::new(a.sum_abs, a.sum_sq, compared, max, &mut per_channel[c])
        })
        .collect();
    let total_abs: f64 = acc.iter().map(|a| a.sum_abs).sum();
    let total_sq: f64 = acc.iter().map(|a| a.sum_sq).sum();
    let overall = ErrorStats::new(
        total_abs,
        total_sq,
        3 * compared,
        channels
            .iter()
            .map(|s| s.max)
            .fold(MaxError::NONE, |m, c| if c.value > m.value { c } else { m }),
        &mut per_pixel,
    );

    // FLIP, when asked for.
    let want_flip = opts.compute_flip || opts.flip_mean.is_some() || opts.flip_percentile.is_some();
    let (mut flip_mean, mut flip_percentile, mut flip_clamped) = (None, None, 0);
    if want_flip {
        let map = flip::flip_map(reference, test);
        let keep = |i: usize| sel.selected(i);
        flip_mean = Some(flip::mean(&map, keep));
        flip_percentile = opts
            .flip_percentile
            .map(|(p, _)| (p, flip::weighted_percentile(&map, p, keep)));
        flip_clamped = map.clamped;
    }
    let ztest = ztest.map(stats::ZTest::finish);

    // The gates.
    let failed_percent = if considered == 0 {
        0.0
    } else {
        100.0 * failed as f64 / considered as f64
    };
    let mut gates = Vec::new();
    let allowed_by_percent = opts.fail_percent / 100.0 * considered as f64;
    let fail_ok = failed <= opts.allow_failures || failed as f64 <= allowed_by_percent;
    let what = if zmode {
        "pixels with mismatched coverage".to_string()
    } else {
        format!("pixels differ by more than {:.6e}", opts.fail)
    };
    gates.push(Gate {
        name: "fail",
        pass: fail_ok,
        message: format!(
            "{failed} of {considered} {what} ({failed_percent:.4} %; allowed: {} pixels or {} %)",
            opts.allow_failures, opts.fail_percent
        ),
    });
    if opts.hard_fail.is_finite() {
        gates.push(Gate {
            name: "hardfail",
            pass: hard_failed == 0,
            message: format!(
                "{hard_failed} pixels differ by more than the hard limit {:.6e} (largest {:.6e})",
                opts.hard_fail, worst_gate_error
            ),
        });
    }
    if let (Some(t), Some(m)) = (opts.flip_mean, flip_mean) {
        gates.push(Gate {
            name: "flip_mean",
            pass: m <= t,
            message: format!("mean FLIP {m:.6} (limit {t})"),
        });
    }
    if let (Some((p, t)), Some((_, v))) = (opts.flip_percentile, flip_percentile) {
        gates.push(Gate {
            name: "flip_percentile",
            pass: v <= t,
            message: format!("FLIP weighted percentile {p}: {v:.6} (limit {t})"),
        });
    }
    if let Some(z) = &ztest {
        gates.push(Gate {
            name: "ztest",
            pass: z.pass,
            message: format!(
                "Z-test: {} of {} channel tests rejected at Sidak level {:.3e} (alpha {}); \
                 {:.4} % accepted, {:.2} % required",
                z.rejected,
                z.tests,
                z.level,
                z.alpha,
                100.0 * z.accepted_fraction,
                100.0 * crate::tolerance::ZTEST_PASS_FRACTION
            ),
        });
    }
    let reasons: Vec<String> = gates
        .iter()
        .filter(|g| !g.pass)
        .map(|g| g.message.clone())
        .collect();
    Ok(DiffReport {
        pass: reasons.is_empty(),
        width: reference.width,
        height: reference.height,
        mean: overall.mean,
        rms: overall.rms,
        psnr: overall.psnr,
        max: overall.max,
        percentiles: overall.percentiles,
        channels,
        flip_mean,
        flip_percentile,
        flip_clamped,
        considered_pixels: considered,
        compared_pixels: compared,
        failed_pixels: failed,
        failed_percent,
        hard_failed_pixels: hard_failed,
        coverage_compared: rule.coverage,
        coverage_mismatch,
        edge_tolerated,
        ztest,
        gates,
        reasons,
        fail: opts.fail,
        fail_percent: opts.fail_percent,
        hard_fail: opts.hard_fail,
        allow_failures: opts.allow_failures,
        edge_tolerance: opts.edge_tolerance,
    })
}

/// The magma heat map of the difference (see [`heatmap`]): the map with its legend strip, and
/// the error the top of the scale stands for (`scale`, or the largest error when None).
pub fn heatmap(
    reference: &Image,
    test: &Image,
    opts: &DiffOptions,
    scale: Option<f64>,
) -> Result<(Image, f64), CompareError> {
    check_size(reference, test, "test image")?;
    let sel = selection(reference, opts)?;
    if let Some(s) = scale
        && !(s.is_finite() && s > 0.0)
    {
        return Err(CompareError::Option {
            name: "heatmap-scale",
            message: format!("{s} must be a finite number > 0"),
        });
    }
    let rule = PixelRule {
        coverage: carries_coverage(reference) && carries_coverage(test),
    };
    Ok(heatmap::render(reference, test, &rule, &sel, scale))
}

/// Writes the heat map as an sRGB PNG (atomically) and returns its scale.
pub fn write_heatmap(
    path: &Path,
    reference: &Image,
    test: &Image,
    opts: &DiffOptions,
    scale: Option<f64>,
) -> Result<f64, CompareError> {
    let (map, scale) = heatmap(reference, test, opts, scale)?;
    heatmap::write(path, &map)?;
    Ok(scale)
}

impl DiffReport {
    /// The machine-readable report. SPEC section 9's fields ("pass", "mean", "rms", "psnr",
    /// "max" {value, x, y, channel}, "percentiles", "flip_mean", "failed_pixels",
    /// "failed_percent") plus the rest. Infinite numbers (PSNR of identical images, a disabled
    /// hard-fail) are `null`.
    pub fn to_json(&self) -> Value {
        let channels: serde_json::Map<String, Value> = self
            .channels
            .iter()
            .enumerate()
            .map(|(c, s)| (CHANNELS[c].to_string(), s.to_json()))
            .collect();
        let gates: Vec<Value> = self
            .gates
            .iter()
            .map(|g| json!({"name": g.name, "pass": g.pass, "message": g.message}))
            .collect();
        json!({
            "pass": self.pass,
            "width": self.width,
            "height": self.height,
            "mean": self.mean,
            "rms": self.rms,
            "psnr": finite_or_null(self.psnr),
            "max": self.max.to_json(),
            "percentiles": percentiles_json(&self.percentiles),
            "channels": channels,
            "flip_mean": self.flip_mean,
            "flip_percentile": self.flip_percentile.map(|(p, v)| json!({"fraction": p, "value": v})),
            "flip_clamped": self.flip_clamped,
            "considered_pixels": self.considered_pixels,
            "compared_pixels": self.compared_pixels,
            "failed_pixels": self.failed_pixels,
            "failed_percent": self.failed_percent,
            "hard_failed_pixels": self.hard_failed_pixels,
            "coverage_compared": self.coverage_compared,
            "coverage_mismatch": self.coverage_mismatch,
            "edge_tolerated": self.edge_tolerated,
            "ztest": self.ztest.as_ref().map(ZTestReport::to_json),
            "gates": gates,
            "reasons": self.reasons,
            "thresholds": {
                "fail": self.fail,
                "failpercent": self.fail_percent,
                "hardfail": finite_or_null(self.hard_fail),
                "allowfailures": self.allow_failures,
                "edge_tolerance": self.edge_tolerance,
            },
        })
    }

    /// The report for people: verdict, statistics, gates.
    pub fn human(&self) -> String {
        let mut s = String::new();
        let verdict = if self.pass { "PASS" } else { "FAIL" };
        let _ = writeln!(s, "{verdict}  ({} x {} pixels)", self.width, self.height);
        let psnr = if self.psnr.is_finite() {
            format!("{:.2} dB", self.psnr)
        } else {
            "inf (identical)".to_string()
        };
        let m = &self.max;
        let _ = writeln!(
            s,
            "  mean {:.6e}  rms {:.6e}  psnr {psnr}",
            self.mean, self.rms
        );
        let _ = writeln!(
            s,
            "  max  {:.6e} at ({}, {}) channel {}",
            m.value, m.x, m.y, CHANNELS[m.channel]
        );
        let pct: Vec<String> = self
            .percentiles
            .iter()
            .map(|(p, v)| format!("p{p} {v:.3e}"))
            .collect();
        let _ = writeln!(s, "  per-pixel error percentiles: {}", pct.join("  "));
        for (c, st) in self.channels.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {}: mean {:.3e} rms {:.3e} max {:.3e} p99 {:.3e}",
                CHANNELS[c],
                st.mean,
                st.rms,
                st.max.value,
                st.percentile(99.0).unwrap_or(0.0)
            );
        }
        if let Some(f) = self.flip_mean {
            let _ = write!(s, "  FLIP mean {f:.6}");
            if let Some((p, v)) = self.flip_percentile {
                let _ = write!(s, "  weighted percentile {p}: {v:.6}");
            }
            if self.flip_clamped > 0 {
                let _ = write!(
                    s,
                    "  ({} samples outside [0, 1] clamped)",
                    self.flip_clamped
                );
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(
            s,
            "  {} pixels compared, {} failed ({:.4} %), {} edge-tolerated, coverage {}",
            self.considered_pixels,
            self.failed_pixels,
            self.failed_percent,
            self.edge_tolerated,
            if self.coverage_compared {
                format!("mismatched at {} pixels", self.coverage_mismatch)
            } else {
                "not compared (an image is opaque)".to_string()
            }
        );
        if let Some(z) = &self.ztest {
            for &(x, y, c, zv) in z.failing.iter().take(5) {
                let _ = writeln!(
                    s,
                    "  Z-test rejects ({x}, {y}) {}: z = {zv:.2}",
                    CHANNELS[c]
                );
            }
        }
        for g in &self.gates {
            let _ = writeln!(
                s,
                "  [{}] {}: {}",
                if g.pass { "ok" } else { "FAILED" },
                g.name,
                g.message
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image_io::srgb_decode;

    #[test]
    fn srgb_half_code_is_the_widest() {
        // Half-interval of each code c of the sRGB curve, in linear: the largest is at c = 255.
        let mut widest = 0.0f64;
        for c in 0..=255 {
            let v = srgb_decode(c as f64 / 255.0);
            let up = if c < 255 {
                srgb_decode((c as f64 + 0.5) / 255.0) - v
            } else {
                0.0
            };
            let down = if c > 0 {
                v - srgb_decode((c as f64 - 0.5) / 255.0)
            } else {
                0.0
            };
            widest = widest.max(up).max(down);
        }
        let top = 1.0 - srgb_decode(254.5 / 255.0);
        assert_eq!(widest, top);
        // The constant rounds it up at the 7th digit and adds the storage term.
        assert!(
            DIFF_FAIL_SRGB_PNG >= widest,
            "{DIFF_FAIL_SRGB_PNG} < {widest}"
        );
        assert!(DIFF_FAIL_SRGB_PNG - widest < 2e-9 + crate::tolerance::U32);
    }
}
