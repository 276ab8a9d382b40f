//! Gradescope's autograder `results.json` (score, max_score, tests[] with name, score, max_score,
//! status, output, visibility).

use serde::Serialize;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Results {
    pub score: f64,
    pub max_score: f64,
    pub output: String,
    pub tests: Vec<Test>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Test {
    pub name: String,
    pub score: f64,
    pub max_score: f64,
    /// "passed" or "failed".
    pub status: &'static str,
    pub output: String,
    /// "visible" (students see it at once).
    pub visibility: &'static str,
}

impl Test {
    pub fn new(
        name: impl Into<String>,
        score: f64,
        max_score: f64,
        output: impl Into<String>,
    ) -> Test {
        Test {
            name: name.into(),
            score,
            max_score,
            status: if score >= max_score {
                "passed"
            } else {
                "failed"
            },
            output: output.into(),
            visibility: "visible",
        }
    }
}

impl Results {
    pub fn from_tests(tests: Vec<Test>, output: impl Into<String>) -> Results {
        Results {
            score: tests.iter().map(|t| t.score).sum(),
            max_score: tests.iter().map(|t| t.max_score).sum(),
            output: output.into(),
            tests,
        }
    }
}
