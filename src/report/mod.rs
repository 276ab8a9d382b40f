//! `phong-oracle report`: one command that verifies everything on the fixtures. Every fixture scene
//! is rendered by the reference and compared with its committed reference image, with the fast
//! path, and with each external renderer's fixture; the accuracy/time table, the stability suite and
//! the grading of a sample class are added; the result is a terminal summary and one
//! self-contained HTML page.

pub mod checks;
pub mod html;

use crate::image_io::Image;
use serde::Serialize;

/// One comparison with its verdict.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// The scene (file stem).
    pub scene: String,
    /// What was compared: "fixture" (reference vs its committed image, exact), "fast" (bounded),
    /// "mitsuba" (statistical), "pyrender" (edge tolerance and bound).
    pub kind: String,
    pub pass: bool,
    /// The key figure, for the one-line summary.
    pub metric: String,
    /// Where it failed (pixel, channel, gate), empty on a pass.
    pub detail: String,
    /// Images to show: (caption, image), linear.
    #[serde(skip)]
    pub images: Vec<(String, Image)>,
}

impl Comparison {
    pub fn line(&self) -> String {
        let verdict = if self.pass { "ok  " } else { "FAIL" };
        let mut s = format!(
            "{verdict} {:<24} {:<9} {}",
            self.scene, self.kind, self.metric
        );
        if !self.detail.is_empty() {
            s += &format!("  [{}]", self.detail);
        }
        s
    }
}
