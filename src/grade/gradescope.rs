//! Gradescope's autograder `results.json`, with the fields its specification documents
//! (<https://gradescope-autograders.readthedocs.io/en/latest/specs/>): top-level `score`,
//! `execution_time`, `output`, `output_format`, `test_output_format`, `stdout_visibility`,
//! `extra_data`, `tests` and `leaderboard`; each test `name`, `score`, `max_score`, `status`,
//! `output`, `output_format`, `visibility` and `extra_data`. `gradescope/results.schema.json`
//! is the JSON Schema of the same fields, and the tests validate every file written against it.
//!
//! Outputs are markdown (`output_format: "md"`): Gradescope renders a test's output in its
//! format, so a diagnosis reads as prose and a table of answers as a table. The submission's
//! maximum score is not a field of the format (Gradescope takes it from the assignment's
//! settings): it is under `extra_data.max_score`, beside the sum of the tests' `max_score`.

use serde::Serialize;
use serde_json::{Value, json};

/// When a student sees a test (Gradescope's four settings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Visibility {
    /// At once.
    #[default]
    Visible,
    /// Never (instructors only).
    Hidden,
    /// Once the due date has passed.
    AfterDueDate,
    /// Once the grades are published.
    AfterPublished,
}

impl Visibility {
    pub const NAMES: [&'static str; 4] = ["visible", "hidden", "after_due_date", "after_published"];

    pub fn parse(s: &str) -> Option<Visibility> {
        Some(match s {
            "visible" => Visibility::Visible,
            "hidden" => Visibility::Hidden,
            "after_due_date" => Visibility::AfterDueDate,
            "after_published" => Visibility::AfterPublished,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Visibility::Visible => "visible",
            Visibility::Hidden => "hidden",
            Visibility::AfterDueDate => "after_due_date",
            Visibility::AfterPublished => "after_published",
        }
    }
}

/// A leaderboard column: a number, and whether smaller ranks first.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LeaderboardEntry {
    pub name: String,
    pub value: f64,
    /// "asc" (smaller first) or "desc" (Gradescope's default, larger first).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order: Option<&'static str>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Results {
    pub score: f64,
    /// The sum of the tests' `max_score` (written under `extra_data`, not a top-level field of
    /// the format).
    #[serde(skip)]
    pub max_score: f64,
    /// Seconds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub execution_time: Option<f64>,
    pub output: String,
    pub output_format: &'static str,
    pub test_output_format: &'static str,
    /// The autograder's stdout is for the staff (its log), not the students.
    pub stdout_visibility: &'static str,
    pub extra_data: Value,
    pub tests: Vec<Test>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub leaderboard: Vec<LeaderboardEntry>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Test {
    pub name: String,
    pub score: f64,
    pub max_score: f64,
    /// "passed" or "failed".
    pub status: &'static str,
    /// Markdown.
    pub output: String,
    pub output_format: &'static str,
    pub visibility: Visibility,
    #[serde(skip_serializing_if = "Value::is_null")]
    pub extra_data: Value,
}

impl Test {
    /// A visible test; "passed" when the score is the maximum.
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
            output_format: "md",
            visibility: Visibility::Visible,
            extra_data: Value::Null,
        }
    }

    pub fn with_visibility(mut self, v: Visibility) -> Test {
        self.visibility = v;
        self
    }

    pub fn with_extra_data(mut self, v: Value) -> Test {
        self.extra_data = v;
        self
    }
}

impl Results {
    /// The results of `tests`: the score is their sum; `output` (markdown) is shown above them.
    pub fn from_tests(tests: Vec<Test>, output: impl Into<String>) -> Results {
        let score = tests.iter().map(|t| t.score).sum();
        let max_score = tests.iter().map(|t| t.max_score).sum();
        Results {
            score,
            max_score,
            execution_time: None,
            output: output.into(),
            output_format: "md",
            test_output_format: "md",
            stdout_visibility: "hidden",
            extra_data: json!({ "max_score": max_score }),
            tests,
            leaderboard: Vec::new(),
        }
    }

    /// A zero with the reason and no tests: what Gradescope shows when nothing could be graded
    /// (the autograder's own set-up is broken).
    pub fn zero(output: impl Into<String>) -> Results {
        Results::from_tests(Vec::new(), output)
    }

    pub fn to_json_pretty(&self) -> String {
        // Serialising plain fields and `Value`s cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "{\"score\": 0}".into())
    }
}

/// Escapes text for a markdown paragraph: characters that would start emphasis, code, links or
/// HTML are backslash-escaped, so a student's file name or a parser's message reads as written.
pub fn md_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if matches!(
            c,
            '\\' | '`' | '*' | '_' | '[' | ']' | '<' | '>' | '#' | '|' | '~'
        ) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}
