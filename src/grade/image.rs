//! `grade image`: a student's rendered image against the reference, with a score, a verdict and
//! a diagnosis ([`super::diagnosis`]).
//!
//! The reference is the f64 render of the scene (linear, at the scene's samples per pixel); the
//! submission is a PNG decoded with the task's encoding (by default the scene's
//! `[render] encoding`). They are compared by the diff engine ([`crate::compare::diff`]) with
//! grading defaults ([`ImageThresholds::default`]): a per-pixel threshold that admits a correct
//! f32 renderer's rounding ([`GRADE_FAIL_LINEAR_PNG`] / [`GRADE_FAIL_SRGB_PNG`]), an edge
//! tolerance of one pixel ([`GRADE_EDGE_TOLERANCE_PX`]), no failed pixels allowed. An
//! assignment file or command-line flags may set every threshold.
//!
//! **Score** (the task's `credit`, [`Credit`]): by default all of the task's points when the
//! comparison passes and none otherwise (partial credit by failed-pixel fraction would reward an
//! image that is wrong everywhere but on its background). An assignment may instead give
//! *bands* (full points within the strict rule, a fraction within each looser rule) or a score
//! *from the error* (GMU graphics101's rule, [`GRADE_ERROR_CREDIT_SLOPE`]). The diagnosis is
//! reported whether or not the image passes (a mistake whose effect stays within the
//! thresholds, such as corner sampling within the edge tolerance, is still worth telling the
//! student about).
//!
//! **Alpha.** A student's PNG may carry an alpha channel that means nothing (never set, so 0
//! everywhere, or 255 everywhere). Unless the task asks for coverage in alpha
//! (`coverage_in_alpha`), the submission's alpha is ignored: its colours are compared with the
//! reference's composited colours at every pixel, and an alpha of 0 everywhere earns a warning
//! (the image shows as empty in most viewers). A task that grades coverage compares alpha as the
//! diff engine does, and fails an image whose alpha carries no coverage at all.

use super::diagnosis::{Codes, ImageDiagnosis, SceneRenders};
use crate::compare::{CompareError, DiffOptions, DiffReport, diff};
use crate::image_io::Image;
use crate::scene::Encoding;
use crate::tolerance::{
    COVERAGE_TOL, GRADE_EDGE_TOLERANCE_PX, GRADE_ERROR_CREDIT_SLOPE, GRADE_FAIL_LINEAR_PNG,
    GRADE_FAIL_SRGB_PNG,
};
use serde_json::{Value, json};
use std::borrow::Cow;

/// The pass/fail thresholds of an image task (the diff engine's gates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageThresholds {
    /// Per-pixel threshold on the largest channel error, linear; `None` = the grading default
    /// for the encoding ([`default_fail`]).
    pub fail: Option<f64>,
    /// Percent of pixels allowed to fail.
    pub fail_percent: f64,
    /// Any pixel error above this fails the image.
    pub hard_fail: f64,
    /// Failed pixels always allowed.
    pub allow_failures: usize,
    /// Edge tolerance radius, pixels.
    pub edge_tolerance: u32,
    /// Grade the submission's alpha as coverage (otherwise it is ignored).
    pub coverage_in_alpha: bool,
}

impl Default for ImageThresholds {
    fn default() -> Self {
        ImageThresholds {
            fail: None,
            fail_percent: 0.0,
            hard_fail: f64::INFINITY,
            allow_failures: 0,
            edge_tolerance: GRADE_EDGE_TOLERANCE_PX,
            coverage_in_alpha: false,
        }
    }
}

/// The grading default of `fail` for a PNG of this encoding.
pub fn default_fail(encoding: Encoding) -> f64 {
    match encoding {
        Encoding::Linear => GRADE_FAIL_LINEAR_PNG,
        Encoding::Srgb => GRADE_FAIL_SRGB_PNG,
    }
}

impl ImageThresholds {
    pub fn diff_options(&self, encoding: Encoding) -> DiffOptions {
        DiffOptions {
            fail: self.fail.unwrap_or_else(|| default_fail(encoding)),
            fail_percent: self.fail_percent,
            hard_fail: self.hard_fail,
            allow_failures: self.allow_failures,
            edge_tolerance: self.edge_tolerance,
            ..Default::default()
        }
    }
}

/// A looser rule of a banded task: within `thresholds`, `credit` (a fraction in (0, 1)) of the
/// points.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub credit: f64,
    pub thresholds: ImageThresholds,
}

/// How an image task's points are given.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Credit {
    /// All within the task's thresholds, none otherwise.
    #[default]
    AllOrNothing,
    /// All within the task's thresholds; else the largest credit among the bands whose looser
    /// thresholds the image meets; else none.
    Bands(Vec<Band>),
    /// All within the task's thresholds; else max(0, 100 - slope x d) % of them, d = the mean
    /// absolute difference in percent of the 8-bit range ([`mean_abs_percent`]).
    Error { slope: f64 },
}

impl Credit {
    /// The policy in a sentence, for each student's report.
    pub fn describe(&self) -> String {
        match self {
            Credit::AllOrNothing => "all points within the thresholds, none otherwise".to_string(),
            Credit::Bands(bands) => {
                let mut s = "all points within the thresholds".to_string();
                for b in bands {
                    s += &format!(
                        "; {} % within {}",
                        (b.credit * 1e4).round() / 1e2,
                        b.thresholds.describe()
                    );
                }
                s + "; none otherwise"
            }
            Credit::Error { slope } => format!(
                "all points within the thresholds, otherwise max(0, 100 - {slope} x d) % of them, \
                 d = the mean absolute difference in percent of the 8-bit range \
                 (each pixel at its best match within the edge tolerance)"
            ),
        }
    }
}

impl ImageThresholds {
    /// The thresholds in words (for reports): "fail 1.98e-3, fail_percent 2 %, ...".
    pub fn describe(&self) -> String {
        let mut s = match self.fail {
            Some(f) => format!("fail {f:.3e}"),
            None => "the default fail".to_string(),
        };
        s += &format!(", fail_percent {} %", self.fail_percent);
        if self.hard_fail.is_finite() {
            s += &format!(", hard_fail {}", self.hard_fail);
        }
        if self.allow_failures > 0 {
            s += &format!(", allow_failures {}", self.allow_failures);
        }
        s + &format!(", edge_tolerance {} px", self.edge_tolerance)
    }
}

/// The default slope of [`Credit::Error`].
pub const DEFAULT_ERROR_SLOPE: f64 = GRADE_ERROR_CREDIT_SLOPE;

/// The grade of one image.
#[derive(Debug, Clone)]
pub struct ImageGrade {
    pub score: f64,
    pub max_score: f64,
    /// The strict rule (the task's thresholds, and coverage when graded) holds.
    pub pass: bool,
    pub report: DiffReport,
    pub diagnosis: ImageDiagnosis,
    /// Mean absolute difference in percent of the 8-bit range (GMU's measure; see
    /// [`mean_abs_percent`]).
    pub mean_abs_percent: f64,
    /// Why the image failed beyond the diff's gates (an alpha without coverage).
    pub coverage_problem: Option<String>,
    /// Things the student should know that did not decide the grade (an alpha of 0 everywhere).
    pub warnings: Vec<String>,
    /// How the score was reached, in a sentence ("within the band of 50 %", ...).
    pub credit_note: String,
    /// The credit policy in words.
    pub policy: String,
}

/// Whether an image's alpha is 0 (within the coverage tolerance) at every pixel.
pub fn alpha_all_zero(img: &Image) -> bool {
    !img.pixels.is_empty() && img.pixels.iter().all(|p| p[3] <= COVERAGE_TOL)
}

/// Whether an image is opaque (alpha 1 within the coverage tolerance at every pixel): it says
/// nothing about coverage.
pub fn opaque(img: &Image) -> bool {
    img.pixels.iter().all(|p| p[3] >= 1.0 - COVERAGE_TOL)
}

/// The mean absolute difference of two 8-bit images over every pixel and R, G, B, each pixel of
/// `submission` taking its best match (smallest sum over R, G, B) among the pixels of
/// `reference` within `radius` (Chebyshev), in percent of the 8-bit range: GMU graphics101's
/// measure with its 3 x 3 neighbourhood when `radius` is 1. Infinite when the sizes differ.
pub fn mean_abs_percent(reference: &Codes, submission: &Codes, radius: u32) -> f64 {
    if reference.width != submission.width
        || reference.height != submission.height
        || reference.rgb.is_empty()
    {
        return f64::INFINITY;
    }
    let (w, h) = (reference.width as i64, reference.height as i64);
    let r = radius as i64;
    let px = |c: &Codes, x: i64, y: i64| {
        let i = 3 * (y * w + x) as usize;
        [c.rgb[i], c.rgb[i + 1], c.rgb[i + 2]]
    };
    let mut total: u64 = 0;
    for y in 0..h {
        for x in 0..w {
            let s = px(submission, x, y);
            let mut best = u32::MAX;
            for ny in (y - r).max(0)..=(y + r).min(h - 1) {
                for nx in (x - r).max(0)..=(x + r).min(w - 1) {
                    let q = px(reference, nx, ny);
                    let d: u32 = (0..3).map(|k| s[k].abs_diff(q[k]) as u32).sum();
                    best = best.min(d);
                }
            }
            total += best as u64;
        }
    }
    100.0 * total as f64 / (3.0 * 255.0 * (w * h) as f64)
}

/// Grades `submission` (decoded with `renders.encoding()`) against the scene's reference, all
/// or nothing.
///
/// Errors: a submission of another size than the scene's camera (the message gives both sizes),
/// invalid thresholds.
pub fn grade_image(
    renders: &SceneRenders,
    submission: &Image,
    thresholds: &ImageThresholds,
    points: f64,
) -> Result<ImageGrade, CompareError> {
    grade_image_with(
        renders,
        submission,
        thresholds,
        &Credit::AllOrNothing,
        points,
    )
}

/// The submission as graded: its alpha set to 1 unless the task grades coverage.
fn as_graded<'a>(submission: &'a Image, coverage_in_alpha: bool) -> Cow<'a, Image> {
    if coverage_in_alpha || submission.pixels.iter().all(|p| p[3] == 1.0) {
        Cow::Borrowed(submission)
    } else {
        let mut img = submission.clone();
        for p in &mut img.pixels {
            p[3] = 1.0;
        }
        Cow::Owned(img)
    }
}

/// As [`grade_image`], with the task's credit policy.
pub fn grade_image_with(
    renders: &SceneRenders,
    submission: &Image,
    thresholds: &ImageThresholds,
    credit: &Credit,
    points: f64,
) -> Result<ImageGrade, CompareError> {
    let reference = renders.reference();
    let enc = renders.encoding();
    let graded = as_graded(submission, thresholds.coverage_in_alpha);
    let report = diff(&reference, &graded, &thresholds.diff_options(enc))?;
    let sub_codes = Codes::of_submission(submission, enc);
    let diagnosis = renders.diagnose(&sub_codes);
    let mut warnings = Vec::new();
    let mut coverage_problem = None;
    let unset = alpha_all_zero(submission);
    if thresholds.coverage_in_alpha {
        let uncovered = reference
            .pixels
            .iter()
            .filter(|p| p[3] < 1.0 - COVERAGE_TOL)
            .count();
        if unset {
            coverage_problem = Some(
                "The image's alpha is 0 at every pixel: nothing is covered. This task grades \
                 coverage in alpha: write alpha = the covered fraction of each pixel (1 inside \
                 the objects, 0 on the background)."
                    .to_string(),
            );
        } else if opaque(submission) && uncovered > 0 {
            coverage_problem = Some(format!(
                "The image carries no coverage: its alpha is 1 at every pixel, while {uncovered} \
                 pixels of the correct render are background (alpha 0) or partly covered. This \
                 task grades coverage in alpha: write alpha = the covered fraction of each pixel."
            ));
        }
    } else if unset {
        warnings.push(
            "The image's alpha channel is 0 at every pixel, so most viewers show it as empty. \
             This task grades colour only and ignored alpha; write alpha = 1 (or an RGB PNG) so \
             that the image shows."
                .to_string(),
        );
    }
    let pass = report.pass && coverage_problem.is_none();
    let ref_codes = renders.codes(crate::reference::Deviations::NONE);
    let mean_abs_percent = mean_abs_percent(&ref_codes, &sub_codes, thresholds.edge_tolerance);
    let (fraction, credit_note) = if pass {
        (1.0, "within the thresholds: all points".to_string())
    } else if coverage_problem.is_some() {
        (0.0, "no coverage in alpha: no points".to_string())
    } else {
        match credit {
            Credit::AllOrNothing => (0.0, "outside the thresholds: no points".to_string()),
            Credit::Bands(bands) => {
                let mut best: Option<&Band> = None;
                for b in bands {
                    if best.is_some_and(|x| x.credit >= b.credit) {
                        continue;
                    }
                    let r = diff(&reference, &graded, &b.thresholds.diff_options(enc))?;
                    if r.pass {
                        best = Some(b);
                    }
                }
                match best {
                    Some(b) => (
                        b.credit,
                        format!(
                            "outside the thresholds, within the band of {} % ({}): {} % of the points",
                            (b.credit * 1e4).round() / 1e2,
                            b.thresholds.describe(),
                            (b.credit * 1e4).round() / 1e2
                        ),
                    ),
                    None => (
                        0.0,
                        "outside the thresholds and every band: no points".to_string(),
                    ),
                }
            }
            Credit::Error { slope } => {
                let pct = (100.0 - slope * mean_abs_percent).clamp(0.0, 100.0);
                (
                    pct / 100.0,
                    format!(
                        "outside the thresholds; mean absolute difference {mean_abs_percent:.3} % \
                         of the 8-bit range: max(0, 100 - {slope} x {mean_abs_percent:.3}) = \
                         {:.2} % of the points",
                        pct
                    ),
                )
            }
        }
    };
    Ok(ImageGrade {
        score: points * fraction,
        max_score: points,
        pass,
        report,
        diagnosis,
        mean_abs_percent,
        coverage_problem,
        warnings,
        credit_note,
        policy: credit.describe(),
    })
}

fn round_points(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

impl ImageGrade {
    /// SPEC section 9's grading JSON: "score", "max_score", "pass", "diagnosis" (mistake,
    /// explanation, candidates with distances), plus the diff report under "comparison", the
    /// credit, the warnings and GMU's mean absolute difference.
    pub fn to_json(&self) -> Value {
        json!({
            "score": self.score,
            "max_score": self.max_score,
            "pass": self.pass,
            "diagnosis": self.diagnosis,
            "comparison": self.report.to_json(),
            "credit": {"policy": self.policy, "note": self.credit_note},
            "mean_abs_percent": self.mean_abs_percent,
            "coverage_problem": self.coverage_problem,
            "warnings": self.warnings,
        })
    }

    /// The verdict and the key numbers for people (and, being markdown too, Gradescope's
    /// `output`): one paragraph each for the verdict with the comparison, coverage, warnings,
    /// the credit and the diagnosis.
    pub fn summary(&self) -> String {
        let r = &self.report;
        let mut paras = Vec::new();
        let what = if r.coverage_compared {
            "fail (a colour differs by more than"
        } else {
            "differ by more than"
        };
        let close = if r.coverage_compared {
            ", or the coverage differs)"
        } else {
            ""
        };
        paras.push(format!(
            "{} ({}/{} points). {} of {} pixels {what} {:.3e}{close} after a {}-pixel edge \
             tolerance ({:.3} %); mean colour error {:.3e}, largest {:.3e} at ({}, {}).",
            if self.pass { "PASS" } else { "FAIL" },
            round_points(self.score),
            round_points(self.max_score),
            r.failed_pixels,
            r.considered_pixels,
            r.fail,
            r.edge_tolerance,
            r.failed_percent,
            r.mean,
            r.max.value,
            r.max.x,
            r.max.y,
        ));
        if r.coverage_compared {
            paras.push(if r.coverage_mismatch > 0 {
                format!(
                    "Coverage (alpha) differs from the correct render's at {} pixels.",
                    r.coverage_mismatch
                )
            } else {
                "Coverage (alpha) matches the correct render's.".to_string()
            });
        }
        if let Some(c) = &self.coverage_problem {
            paras.push(c.clone());
        }
        for w in &self.warnings {
            paras.push(format!("Warning: {w}"));
        }
        if !self.pass {
            paras.push(format!("Credit: {}.", self.credit_note));
        }
        let d = &self.diagnosis.diagnosis;
        match &d.mistake {
            Some(m) => paras.push(format!("Diagnosis: {m}. {}", d.explanation)),
            None if !self.pass => paras.push(format!("Diagnosis: none. {}", d.explanation)),
            None => {}
        }
        paras.join("\n\n")
    }
}
