//! Grading: student images, numeric answers and BSP orders, each with a diagnosis from the
//! mistake catalogue (SPEC section 10), and reports (JSON, Gradescope, HTML); one student's
//! upload in Gradescope's layout ([`submission`]).

pub mod assignment;
pub mod batch;
pub mod bsp;
pub mod diagnosis;
pub mod gradescope;
pub mod html;
pub mod image;
pub mod numbers;
pub mod submission;

use serde::Serialize;

/// Which catalogue entry explains a wrong answer (SPEC section 9: `"diagnosis": {"mistake", "explanation"}`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    /// The catalogue ID(s), `+`-joined for a pair, or `None` when nothing explains the difference
    /// better than the correct answer.
    pub mistake: Option<String>,
    pub explanation: String,
    /// The candidates considered, best first, with their distance to the submission (in units of
    /// the grading tolerance, or the image metric), so a grader can judge.
    pub candidates: Vec<Candidate>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub mistake: String,
    pub distance: f64,
}
