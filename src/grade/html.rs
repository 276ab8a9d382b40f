//! HTML grading reports: one page per student (every task with its score, the reference, the
//! submission and the difference heat map side by side, the metrics and the diagnosis) and an
//! index of the class.
//!
//! Images are shown as their PNG codes (the reference encoded as the task expects, the
//! submission as the student wrote it), so the page shows what the files show. They are either
//! files next to the page (batch reports: the reference once per task, shared by every student)
//! or embedded as base64 data URIs (single-submission reports: one self-contained file).

use super::diagnosis::Codes;
use crate::image_io::Image;
use crate::report::html::{escape, png_bytes};
use base64::Engine;

/// Where an `<img>` gets its picture.
#[derive(Debug, Clone)]
pub enum ImgSrc {
    /// A URL relative to the page.
    File(String),
    /// PNG bytes, embedded.
    Inline(Vec<u8>),
}

/// PNG bytes holding exactly these codes (RGB, 8-bit).
pub fn codes_png(c: &Codes) -> Vec<u8> {
    let buf = image::RgbImage::from_raw(c.width, c.height, c.rgb.clone())
        .unwrap_or_else(|| image::RgbImage::new(c.width.max(1), c.height.max(1)));
    let mut out = std::io::Cursor::new(Vec::new());
    // Encoding an in-memory RGB buffer cannot fail.
    let _ = buf.write_to(&mut out, image::ImageFormat::Png);
    out.into_inner()
}

/// PNG bytes of a heat map (its values are stored so that the sRGB PNG holds the magma codes).
pub fn heatmap_png(map: &Image) -> Vec<u8> {
    png_bytes(map)
}

/// One picture of a task.
#[derive(Debug, Clone)]
pub struct Figure {
    pub caption: String,
    pub src: ImgSrc,
    /// Displayed width, CSS pixels (images are scaled up, pixelated, to be inspectable).
    pub width: u32,
}

/// One task as a report shows it.
#[derive(Debug, Clone)]
pub struct TaskView {
    pub name: String,
    pub kind: String,
    pub score: f64,
    pub max_score: f64,
    pub pass: bool,
    /// The grader's text (verdict, metrics, diagnosis): preformatted.
    pub output: String,
    /// (metric, value) rows.
    pub metrics: Vec<(String, String)>,
    pub mistake: Option<String>,
    pub figures: Vec<Figure>,
    /// The closest candidates, (name, distance), best first.
    pub candidates: Vec<(String, f64)>,
}

/// Displayed width for an image of width `w`: scaled by an integer factor to about 256 pixels.
pub fn display_width(w: u32) -> u32 {
    w * (256 / w.max(1)).clamp(1, 4)
}

fn img(f: &Figure) -> String {
    let src = match &f.src {
        ImgSrc::File(url) => escape(url),
        ImgSrc::Inline(png) => format!(
            "data:image/png;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(png)
        ),
    };
    format!(
        "<figure><img src=\"{src}\" width=\"{w}\" style=\"image-rendering:pixelated\" alt=\"{c}\">\
         <figcaption>{c}</figcaption></figure>",
        w = f.width,
        c = escape(&f.caption)
    )
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:24px;max-width:1500px}\
    table{border-collapse:collapse;margin:8px 0} td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px}\
    .pass{color:#070} .fail{color:#b00;font-weight:bold} tr.failed td{background:#fee}\
    figure{display:inline-block;margin:4px 8px;text-align:center;vertical-align:top} figcaption{font-size:12px}\
    section{border-top:1px solid #ddd;margin-top:16px} pre{white-space:pre-wrap;background:#f6f6f6;padding:8px}";

fn page(title: &str, body: &str) -> String {
    format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>{t}</title><style>{STYLE}</style>\
         </head><body>\n<h1>{t}</h1>\n{body}\n</body></html>\n",
        t = escape(title)
    )
}

fn verdict(pass: bool) -> &'static str {
    if pass {
        "<span class=\"pass\">pass</span>"
    } else {
        "<span class=\"fail\">FAIL</span>"
    }
}

fn points(v: f64) -> String {
    let r = (v * 100.0).round() / 100.0;
    format!("{r}")
}

/// The report of one student (or one submission): every task.
pub fn student_page(title: &str, tasks: &[TaskView], back: Option<&str>) -> String {
    let score: f64 = tasks.iter().map(|t| t.score).sum();
    let max: f64 = tasks.iter().map(|t| t.max_score).sum();
    let mut body = String::new();
    if let Some(url) = back {
        body += &format!(
            "<p><a href=\"{}\">&larr; class index</a></p>\n",
            escape(url)
        );
    }
    body += &format!(
        "<p id=\"total\"><b>Total: {} / {}</b></p>\n",
        points(score),
        points(max)
    );
    for t in tasks {
        body += &format!(
            "<section class=\"task\"><h2>{} <small>({})</small>: {} / {} {}</h2>\n",
            escape(&t.name),
            escape(&t.kind),
            points(t.score),
            points(t.max_score),
            verdict(t.pass)
        );
        if let Some(m) = &t.mistake {
            body += &format!(
                "<p class=\"diagnosis\">Diagnosis: <b>{}</b></p>\n",
                escape(m)
            );
        }
        for f in &t.figures {
            body += &img(f);
        }
        body += &format!("<pre>{}</pre>\n", escape(&t.output));
        if !t.metrics.is_empty() {
            body += "<table><tr><th>metric</th><th>value</th></tr>";
            for (k, v) in &t.metrics {
                body += &format!("<tr><td>{}</td><td>{}</td></tr>", escape(k), escape(v));
            }
            body += "</table>\n";
        }
        if !t.candidates.is_empty() {
            body += "<details><summary>closest explanations</summary><table>\
                     <tr><th>candidate</th><th>distance</th></tr>";
            for (c, d) in t.candidates.iter().take(8) {
                body += &format!("<tr><td>{}</td><td>{d:.4}</td></tr>", escape(c));
            }
            body += "</table></details>\n";
        }
        body += "</section>\n";
    }
    page(title, &body)
}

/// One row of the class index.
#[derive(Debug, Clone)]
pub struct IndexRow {
    pub student: String,
    /// URL of the student's page, relative to the index.
    pub link: String,
    /// Per task, in assignment order: (score, pass).
    pub tasks: Vec<(f64, bool)>,
    pub score: f64,
    pub max_score: f64,
    pub notes: String,
}

/// The class index: one row per student, one column per task.
pub fn index_page(title: &str, task_names: &[String], rows: &[IndexRow]) -> String {
    let mut body = format!(
        "<p>{} students.</p>\n<table><tr><th>student</th>",
        rows.len()
    );
    for t in task_names {
        body += &format!("<th>{}</th>", escape(t));
    }
    body += "<th>total</th><th>notes</th></tr>\n";
    for r in rows {
        let all = r.tasks.iter().all(|t| t.1);
        body += &format!(
            "<tr class=\"{}\"><td><a href=\"{}\">{}</a></td>",
            if all { "passed" } else { "failed" },
            escape(&r.link),
            escape(&r.student)
        );
        for (s, p) in &r.tasks {
            body += &format!("<td>{} {}</td>", points(*s), verdict(*p));
        }
        body += &format!(
            "<td>{} / {}</td><td>{}</td></tr>\n",
            points(r.score),
            points(r.max_score),
            escape(&r.notes)
        );
    }
    body += "</table>\n";
    page(title, &body)
}

/// A path segment made safe for a relative URL (percent-encoding everything but unreserved
/// characters).
pub fn url_segment(s: &str) -> String {
    let mut out = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out += &format!("%{b:02X}");
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_png_round_trips() {
        let c = Codes {
            width: 2,
            height: 1,
            rgb: vec![0, 1, 2, 253, 254, 255],
        };
        let img = image::load_from_memory(&codes_png(&c)).unwrap().to_rgb8();
        assert_eq!(img.into_raw(), c.rgb);
    }

    #[test]
    fn url_segments_are_escaped() {
        assert_eq!(url_segment("a b#c"), "a%20b%23c");
        assert_eq!(url_segment("alice_1.x"), "alice_1.x");
    }
}
