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
//! **Score** (a choice the SPEC leaves open): all of the task's points when the comparison
//! passes, none otherwise. Partial credit by failed-pixel fraction would reward an image that is
//! wrong everywhere but on its background; an assignment that wants finer credit splits the work
//! into several tasks. The diagnosis is reported whether or not the image passes (a mistake whose
//! effect stays within the thresholds, such as corner sampling within the edge tolerance, is
//! still worth telling the student about).

use super::diagnosis::{Codes, ImageDiagnosis, SceneRenders};
use crate::compare::{CompareError, DiffOptions, DiffReport, diff};
use crate::image_io::Image;
use crate::scene::Encoding;
use crate::tolerance::{GRADE_EDGE_TOLERANCE_PX, GRADE_FAIL_LINEAR_PNG, GRADE_FAIL_SRGB_PNG};
use serde_json::{Value, json};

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
}

impl Default for ImageThresholds {
    fn default() -> Self {
        ImageThresholds {
            fail: None,
            fail_percent: 0.0,
            hard_fail: f64::INFINITY,
            allow_failures: 0,
            edge_tolerance: GRADE_EDGE_TOLERANCE_PX,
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

/// The grade of one image.
#[derive(Debug, Clone)]
pub struct ImageGrade {
    pub score: f64,
    pub max_score: f64,
    pub pass: bool,
    pub report: DiffReport,
    pub diagnosis: ImageDiagnosis,
}

/// Grades `submission` (decoded with `renders.encoding()`) against the scene's reference.
///
/// Errors: a submission of another size than the scene's camera (the message gives both sizes),
/// invalid thresholds.
pub fn grade_image(
    renders: &SceneRenders,
    submission: &Image,
    thresholds: &ImageThresholds,
    points: f64,
) -> Result<ImageGrade, CompareError> {
    let reference = renders.reference();
    let opts = thresholds.diff_options(renders.encoding());
    let report = diff(&reference, submission, &opts)?;
    let diagnosis = renders.diagnose(&Codes::of_submission(submission, renders.encoding()));
    let pass = report.pass;
    Ok(ImageGrade {
        score: if pass { points } else { 0.0 },
        max_score: points,
        pass,
        report,
        diagnosis,
    })
}

impl ImageGrade {
    /// SPEC section 9's grading JSON: "score", "max_score", "pass", "diagnosis" (mistake,
    /// explanation, candidates with distances), plus the diff report under "comparison".
    pub fn to_json(&self) -> Value {
        json!({
            "score": self.score,
            "max_score": self.max_score,
            "pass": self.pass,
            "diagnosis": self.diagnosis,
            "comparison": self.report.to_json(),
        })
    }

    /// A few lines for people (and Gradescope's `output`): verdict, key metrics, diagnosis.
    pub fn summary(&self) -> String {
        let r = &self.report;
        let mut s = format!(
            "{} ({}/{} points). {} of {} pixels differ by more than {:.3e} after a {}-pixel edge \
             tolerance ({:.3} %); mean error {:.3e}, largest {:.3e} at ({}, {}).",
            if self.pass { "PASS" } else { "FAIL" },
            self.score,
            self.max_score,
            r.failed_pixels,
            r.considered_pixels,
            r.fail,
            r.edge_tolerance,
            r.failed_percent,
            r.mean,
            r.max.value,
            r.max.x,
            r.max.y,
        );
        let d = &self.diagnosis.diagnosis;
        match &d.mistake {
            Some(m) => s += &format!("\nDiagnosis: {m}. {}", d.explanation),
            None if !self.pass => s += &format!("\nDiagnosis: none. {}", d.explanation),
            None => {}
        }
        s
    }
}
