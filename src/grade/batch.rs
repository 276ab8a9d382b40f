//! `grade batch`: a whole class. The assignment ([`super::assignment`]) lists the tasks; the
//! submissions directory holds one folder per student. Every student is graded on every task in
//! parallel (rayon), and the outputs are, under `--out DIR`:
//!
//! - `DIR/<student>/results.json`: Gradescope's autograder format ([`super::gradescope`]);
//! - `DIR/<student>/report.html` with its images (`<task>.submission.png`, `<task>.heatmap.png`,
//!   `<task>.diagnosis.png`), and `DIR/reference/<task>.png` shared by every student;
//! - `DIR/gradebook.csv`: one row per student, one column per task, total, notes;
//! - `DIR/index.html`: the class at a glance, linking every student's report.
//!
//! **Never stops on a student.** A missing, unreadable, corrupt or wrongly sized submission scores
//! zero for that task with a message saying which file and why; a panic while grading one
//! student (a bug, not an input error) is caught, reported the same way, and the class goes on.
//! Only problems with the assignment itself (its file, a scene, the output folder) stop the
//! batch, before any student is graded.
//!
//! **Cost.** What does not depend on the submission is computed once per task before the
//! students: the reference and every single-mistake render ([`SceneRenders`]), so a student costs
//! one diff, one diagnosis (distances to the cached renders, plus the pair renders, themselves
//! cached: students with the same pair of mistakes share them) and the report's PNG files.

use super::assignment::{Assignment, Task, TaskKind};
use super::bsp::{BspExercise, BspGrade};
use super::diagnosis::{Codes, SceneRenders};
use super::gradescope::Visibility;
use super::gradescope::{Results, Test};
use super::html::{self, Figure, ImgSrc, IndexRow, TaskView};
use super::image::{Credit, ImageGrade, grade_image_with};
use super::numbers::{self, Answers, Site};
use crate::compare::heatmap;
use crate::image_io::{self, Image};
use crate::reference::point;
use crate::scene::{self, Encoding, Scene, SceneError};
use crate::tolerance::{TEXT_SUBMISSION_MAX_BYTES, png_max_bytes};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The smallest top of a heat map's scale, in multiples of the task's `fail` threshold (a
/// display choice, not a tolerance).
pub const HEATMAP_MIN_SCALE_FAILS: f64 = 8.0;

/// What does not depend on the submission, per task.
pub enum Prepared {
    Image(Box<SceneRenders>, super::image::ImageThresholds, Credit),
    Numbers(Box<Scene>, Site),
    Bsp(Box<BspExercise>),
}

/// A task with its prepared grader.
pub struct PreparedTask {
    pub task: Task,
    pub prepared: Prepared,
}

/// Why a batch (or a task) could not be set up: always the assignment's fault, or the output's.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error(transparent)]
    Input(#[from] SceneError),
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> BatchError {
    BatchError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl PreparedTask {
    /// Loads the task's scene and precomputes what every submission is compared with (for an
    /// image task: the reference and every single-mistake render).
    pub fn new(task: Task) -> Result<PreparedTask, BatchError> {
        let prepared = match &task.kind {
            TaskKind::Image {
                encoding,
                thresholds,
                credit,
                ..
            } => {
                let s = scene::load_scene(&task.scene)?;
                let enc = encoding.unwrap_or(s.render.encoding);
                let r = SceneRenders::new(s, enc);
                r.singles();
                Prepared::Image(Box::new(r), *thresholds, credit.clone())
            }
            TaskKind::Numbers { point: p } => {
                let s = scene::load_scene(&task.scene)?;
                let p = glam::DVec3::from_array(*p);
                let Ok(sp) = point::surface_at(&s, p) else {
                    return Err(SceneError::new(
                        &task.scene,
                        None,
                        Some("point"),
                        format!(
                            "the point {:?} of task \"{}\" lies on no triangle of this scene",
                            p.to_array(),
                            task.name
                        ),
                    )
                    .into());
                };
                let site = Site {
                    point: p,
                    normal: sp.normal,
                    surface: Some(sp),
                    material: s.triangles[sp.triangle].material,
                };
                Prepared::Numbers(Box::new(s), site)
            }
            TaskKind::Bsp { eye } => Prepared::Bsp(Box::new(BspExercise::load(&task.scene, eye)?)),
        };
        Ok(PreparedTask { task, prepared })
    }
}

/// Pictures of one graded task, for the report.
#[derive(Debug, Clone, Default)]
pub struct TaskImages {
    /// The submission as the student wrote it.
    pub submission: Option<Codes>,
    /// The difference heat map (magma; stored for sRGB display).
    pub heatmap: Option<(Image, f64)>,
    /// The diagnosed mistake's render: (mistake, codes).
    pub diagnosis: Option<(String, Codes)>,
}

/// One task graded for one student. Never an error: a bad submission is a zero with a message.
#[derive(Debug, Clone)]
pub struct TaskOutcome {
    pub task: String,
    pub kind: &'static str,
    pub score: f64,
    pub max_score: f64,
    pub pass: bool,
    /// When the student sees this task's result (the assignment's setting).
    pub visibility: Visibility,
    /// Why the submission could not be graded (missing, unreadable, wrong size), if so.
    pub error: Option<String>,
    /// For people (and Gradescope's `output`).
    pub output: String,
    /// The machine-readable grade (SPEC section 9 fields).
    pub json: Value,
    pub mistake: Option<String>,
    pub metrics: Vec<(String, String)>,
    pub candidates: Vec<(String, f64)>,
    pub images: TaskImages,
}

impl TaskOutcome {
    /// A zero for `task`, with the reason.
    pub fn failed(task: &Task, message: String) -> TaskOutcome {
        TaskOutcome {
            task: task.name.clone(),
            kind: task.kind.name(),
            score: 0.0,
            max_score: task.points,
            pass: false,
            visibility: task.visibility,
            json: json!({
                "score": 0.0, "max_score": task.points, "pass": false, "error": message,
                "diagnosis": {"mistake": null, "explanation": "not graded"},
            }),
            output: format!("0/{} points: {message}", task.points),
            error: Some(message),
            mistake: None,
            metrics: Vec::new(),
            candidates: Vec::new(),
            images: TaskImages::default(),
        }
    }

    /// The Gradescope test of this task: its output (markdown), visibility, and the grade's
    /// numbers under `extra_data` (the diff report, the diagnosis and its candidates).
    pub fn gradescope(&self) -> Test {
        let metrics: serde_json::Map<String, Value> = self
            .metrics
            .iter()
            .map(|(k, v)| (k.clone(), Value::String(v.clone())))
            .collect();
        Test::new(&self.task, self.score, self.max_score, &self.output)
            .with_visibility(self.visibility)
            .with_extra_data(json!({
                "kind": self.kind,
                "pass": self.pass,
                "error": self.error,
                "mistake": self.mistake,
                "metrics": metrics,
                "grade": self.json,
            }))
    }

    /// The report's view of this task with the given figures.
    pub fn view(&self, figures: Vec<Figure>) -> TaskView {
        TaskView {
            name: self.task.clone(),
            kind: self.kind.to_string(),
            score: self.score,
            max_score: self.max_score,
            pass: self.pass,
            output: self.output.clone(),
            metrics: self.metrics.clone(),
            mistake: self.mistake.clone(),
            figures,
            candidates: self.candidates.clone(),
        }
    }
}

/// Grades the student's file for a task. Every failure becomes a zero-score outcome naming the
/// file and the reason.
pub fn grade_task(p: &PreparedTask, file: &Path) -> TaskOutcome {
    let t = &p.task;
    let size = match &p.prepared {
        Prepared::Image(r, ..) => Some((r.scene().camera.width, r.scene().camera.height)),
        _ => None,
    };
    if let Err(why) = check_file(file, &t.file, size) {
        return TaskOutcome::failed(t, why);
    }
    match &p.prepared {
        Prepared::Image(renders, th, credit) => {
            let enc = renders.encoding();
            let img = match image_io::read(file, enc) {
                Ok(i) => i,
                Err(e) => {
                    return TaskOutcome::failed(
                        t,
                        format!(
                            "{}: is not a valid PNG image (damaged or cut short): {}",
                            file.display(),
                            plain_decode_error(&e.to_string())
                        ),
                    );
                }
            };
            match grade_image_with(renders, &img, th, credit, t.points) {
                Ok(g) => image_outcome(t, renders, &img, &g),
                Err(e) => TaskOutcome::failed(t, format!("{}: {e}", file.display())),
            }
        }
        Prepared::Numbers(scene, site) => {
            let answers = match Answers::load(file) {
                Ok(a) => a,
                Err(e) => return TaskOutcome::failed(t, e.to_string()),
            };
            let g = numbers::grade(scene, site, &answers);
            let frac = if g.max_score > 0.0 {
                g.score / g.max_score
            } else {
                0.0
            };
            let mut output =
                String::from("| answer | given | expected | within | |\n|---|---|---|---|---|\n");
            for c in &g.checks {
                let f = |v: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2]);
                output += &format!(
                    "| {} | {} | {} | {} | {} |\n",
                    c.field.name(),
                    f(c.given),
                    f(c.expected),
                    f(c.tolerance),
                    if c.correct { "ok" } else { "WRONG" }
                );
            }
            output += &format!(
                "\n{}/{} answers correct: {} of {} points (the points are shared among the \
                 answers given).",
                g.score,
                g.max_score,
                (t.points * frac * 1e4).round() / 1e4,
                t.points
            );
            if !g.pass {
                output += &format!(
                    "\n\nDiagnosis: {}. {}",
                    g.diagnosis.mistake.as_deref().unwrap_or("none"),
                    g.diagnosis.explanation
                );
            }
            let mut json = serde_json::to_value(&g).unwrap_or(Value::Null);
            json["score"] = json!(t.points * frac);
            json["max_score"] = json!(t.points);
            TaskOutcome {
                task: t.name.clone(),
                kind: "numbers",
                score: t.points * frac,
                max_score: t.points,
                pass: g.pass,
                visibility: t.visibility,
                error: None,
                output,
                json,
                mistake: g.diagnosis.mistake.clone(),
                metrics: Vec::new(),
                candidates: g
                    .diagnosis
                    .candidates
                    .iter()
                    .map(|c| (c.mistake.clone(), c.distance))
                    .collect(),
                images: TaskImages::default(),
            }
        }
        Prepared::Bsp(ex) => match std::fs::read(file) {
            Ok(bytes) => match String::from_utf8(bytes) {
                Ok(text) => bsp_outcome(t, &ex.grade(&text)),
                Err(_) => TaskOutcome::failed(
                    t,
                    format!(
                        "{}: not a text file (it is not UTF-8 text): the order is a text file of \
                         fragment names separated by spaces",
                        file.display()
                    ),
                ),
            },
            Err(e) => TaskOutcome::failed(t, format!("{}: cannot read: {e}", file.display())),
        },
    }
}

/// What a file's first bytes say it is, when it is not what a task expects.
pub fn sniff(bytes: &[u8]) -> Option<&'static str> {
    const KINDS: [(&[u8], &str); 12] = [
        (b"\x89PNG\r\n\x1a\n", "a PNG image"),
        (b"\xff\xd8\xff", "a JPEG image"),
        (b"GIF8", "a GIF image"),
        (b"BM", "a BMP image"),
        (b"RIFF", "a WebP image or other RIFF file"),
        (b"II*\0", "a TIFF image"),
        (b"MM\0*", "a TIFF image"),
        (b"v/1\x01", "an OpenEXR image"),
        (b"PK\x03\x04", "a zip archive"),
        (b"%PDF", "a PDF document"),
        (b"\x1f\x8b", "a gzip archive"),
        (b"P6", "a PPM image"),
    ];
    KINDS
        .iter()
        .find(|(magic, _)| bytes.starts_with(magic))
        .map(|(_, k)| *k)
}

/// The first bytes of a file, to tell what it is.
fn head(file: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut buf = vec![0u8; 64];
    let mut f = std::fs::File::open(file)?;
    let mut n = 0;
    while n < buf.len() {
        match f.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    buf.truncate(n);
    Ok(buf)
}

fn mb(bytes: u64) -> String {
    format!("{:.1} MB", bytes as f64 / 1e6)
}

/// Checks a student's file before it is read: it exists, is a file, is not empty or larger than
/// any answer of its kind can be, and (for an image task of `size` pixels) is a PNG of that size
/// (read from its header, before any decoding). The error is the sentence a student reads.
pub fn check_file(file: &Path, expected: &str, size: Option<(u32, u32)>) -> Result<(), String> {
    let shown = file.display();
    let meta = match std::fs::metadata(file) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!(
                "{shown}: missing (expected a file named \"{expected}\")"
            ));
        }
        Err(e) => return Err(format!("{shown}: cannot be read: {e}")),
    };
    if meta.is_dir() {
        return Err(format!(
            "{shown}: is a folder, not a file (expected the file \"{expected}\" itself)"
        ));
    }
    if !meta.is_file() {
        return Err(format!("{shown}: is not a regular file"));
    }
    if meta.len() == 0 {
        return Err(format!("{shown}: is empty (0 bytes)"));
    }
    let bytes = head(file).map_err(|e| format!("{shown}: cannot be read: {e}"))?;
    let looks_text = bytes
        .iter()
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace() || b >= 0x80);
    match size {
        Some((w, h)) => {
            let limit = png_max_bytes(w, h);
            if meta.len() > limit {
                return Err(format!(
                    "{shown}: is {}, larger than any PNG of {w} x {h} pixels can be ({}): not \
                     the image of this scene",
                    mb(meta.len()),
                    mb(limit)
                ));
            }
            match sniff(&bytes) {
                Some("a PNG image") => {}
                Some(kind) => {
                    return Err(format!(
                        "{shown}: is {kind}, not a PNG image (save the image as PNG; renaming \
                         the file does not convert it)"
                    ));
                }
                None if looks_text => {
                    let start: String = String::from_utf8_lossy(&bytes)
                        .chars()
                        .take(40)
                        .map(|c| if c.is_control() { ' ' } else { c })
                        .collect();
                    return Err(format!(
                        "{shown}: is a text file, not a PNG image (it starts \"{}\")",
                        start.trim()
                    ));
                }
                None => return Err(format!("{shown}: is not a PNG image")),
            }
            // IHDR: width and height, big-endian, at bytes 16..24.
            if bytes.len() >= 24 && &bytes[12..16] == b"IHDR" {
                let be = |i: usize| {
                    u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]])
                };
                let (fw, fh) = (be(16), be(20));
                if (fw, fh) != (w, h) {
                    return Err(format!(
                        "{shown}: is {fw} x {fh} pixels; the scene's image is {w} x {h} (render at \
                         the camera's width and height)"
                    ));
                }
            } else {
                return Err(format!(
                    "{shown}: is not a valid PNG image (its header is damaged or cut short)"
                ));
            }
        }
        None => {
            if meta.len() > TEXT_SUBMISSION_MAX_BYTES {
                return Err(format!(
                    "{shown}: is {}, far larger than an answer can be ({} at most)",
                    mb(meta.len()),
                    mb(TEXT_SUBMISSION_MAX_BYTES)
                ));
            }
            if let Some(kind) = sniff(&bytes) {
                return Err(format!(
                    "{shown}: is {kind}, not a text file (expected \"{expected}\" as text)"
                ));
            }
        }
    }
    Ok(())
}

/// The image decoder's message without its own jargon ("Format error decoding Png: ...").
fn plain_decode_error(m: &str) -> String {
    m.split(": ")
        .filter(|p| !p.starts_with("Format error decoding"))
        .last()
        .unwrap_or(m)
        .to_string()
}

fn bsp_outcome(t: &Task, g: &BspGrade) -> TaskOutcome {
    let score = if g.pass { t.points } else { 0.0 };
    let mut json = serde_json::to_value(g).unwrap_or(Value::Null);
    json["score"] = json!(score);
    json["max_score"] = json!(t.points);
    TaskOutcome {
        task: t.name.clone(),
        kind: "bsp",
        score,
        max_score: t.points,
        pass: g.pass,
        visibility: t.visibility,
        error: None,
        output: format!("given:    {}\n{}", g.given.join(" "), g.explanation),
        json,
        mistake: g.diagnosis.mistake.clone(),
        metrics: Vec::new(),
        candidates: Vec::new(),
        images: TaskImages::default(),
    }
}

fn image_outcome(t: &Task, renders: &SceneRenders, img: &Image, g: &ImageGrade) -> TaskOutcome {
    let enc = renders.encoding();
    let r = &g.report;
    let metrics = vec![
        (
            "failed pixels".into(),
            format!(
                "{} of {} ({:.3} %)",
                r.failed_pixels, r.considered_pixels, r.failed_percent
            ),
        ),
        ("edge-tolerated pixels".into(), r.edge_tolerated.to_string()),
        ("mean error (linear)".into(), format!("{:.4e}", r.mean)),
        ("RMS error (linear)".into(), format!("{:.4e}", r.rms)),
        (
            "PSNR".into(),
            if r.psnr.is_finite() {
                format!("{:.2} dB", r.psnr)
            } else {
                "inf".into()
            },
        ),
        (
            "largest error".into(),
            format!("{:.4e} at ({}, {})", r.max.value, r.max.x, r.max.y),
        ),
        ("threshold (fail)".into(), format!("{:.4e}", r.fail)),
        (
            "mean absolute difference (% of 8-bit range)".into(),
            format!("{:.4}", g.mean_abs_percent),
        ),
        (
            "distance to correct render".into(),
            format!("{:.4} codes", g.diagnosis.correct_distance),
        ),
    ];
    let reference = renders.reference();
    // The heat map's scale: the largest error, but at least HEATMAP_MIN_SCALE_FAILS times the
    // failure threshold, so a passing image's rounding stays near black instead of being
    // stretched over the whole colour map.
    let scale = r.max.value.max(HEATMAP_MIN_SCALE_FAILS * r.fail);
    let hm = (scale > 0.0)
        .then(|| heatmap(&reference, img, &Default::default(), Some(scale)).ok())
        .flatten();
    let diagnosis = g
        .diagnosis
        .deviations
        .zip(g.diagnosis.diagnosis.mistake.clone())
        .map(|(d, m)| (m, (*renders.codes(d)).clone()));
    TaskOutcome {
        task: t.name.clone(),
        kind: "image",
        score: g.score,
        max_score: g.max_score,
        pass: g.pass,
        visibility: t.visibility,
        error: None,
        output: format!("{}\n\nScoring: {}.", g.summary(), g.policy),
        json: g.to_json(),
        mistake: g.diagnosis.diagnosis.mistake.clone(),
        metrics,
        candidates: g
            .diagnosis
            .diagnosis
            .candidates
            .iter()
            .map(|c| (c.mistake.clone(), c.distance))
            .collect(),
        images: TaskImages {
            submission: Some(Codes::of_submission(img, enc)),
            heatmap: hm,
            diagnosis,
        },
    }
}

/// The figures of an image task: reference, submission, heat map (and the diagnosed mistake's
/// render), embedded in the page.
pub fn inline_figures(p: &PreparedTask, o: &TaskOutcome) -> Vec<Figure> {
    let Prepared::Image(renders, ..) = &p.prepared else {
        return Vec::new();
    };
    let reference = renders.codes(crate::reference::Deviations::NONE);
    let w = html::display_width(reference.width);
    let mut f = vec![Figure {
        caption: "reference".into(),
        src: ImgSrc::Inline(html::codes_png(&reference)),
        width: w,
    }];
    if let Some(s) = &o.images.submission {
        f.push(Figure {
            caption: "submission".into(),
            src: ImgSrc::Inline(html::codes_png(s)),
            width: html::display_width(s.width),
        });
    }
    if let Some((m, scale)) = &o.images.heatmap {
        f.push(Figure {
            caption: format!("difference (top of scale {scale:.3e})"),
            src: ImgSrc::Inline(html::heatmap_png(m)),
            width: html::display_width(m.width),
        });
    }
    if let Some((name, c)) = &o.images.diagnosis {
        f.push(Figure {
            caption: format!("render with {name}"),
            src: ImgSrc::Inline(html::codes_png(c)),
            width: w,
        });
    }
    f
}

/// One student's result.
#[derive(Debug, Clone)]
pub struct StudentResult {
    pub student: String,
    pub tasks: Vec<(f64, bool)>,
    pub score: f64,
    pub max_score: f64,
    pub notes: Vec<String>,
}

/// The class's results.
#[derive(Debug, Clone)]
pub struct BatchSummary {
    pub students: Vec<StudentResult>,
    /// Entries of the submissions directory that are not folders (ignored).
    pub ignored: Vec<String>,
}

/// Writes bytes through a temporary file and a rename (no partial file on failure).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), BatchError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(|e| io_err(path, e))?;
    std::io::Write::write_all(&mut tmp, bytes).map_err(|e| io_err(path, e))?;
    image_io::readable_by_all(tmp.path());
    tmp.persist(path).map_err(|e| io_err(path, e.error))?;
    Ok(())
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: f64) -> String {
    format!("{}", (v * 1e4).round() / 1e4)
}

/// The CSV gradebook: `student,<task>...,total,max_score,notes`.
pub fn gradebook_csv(task_names: &[String], students: &[StudentResult]) -> String {
    let mut s = String::from("student");
    for t in task_names {
        s += &format!(",{}", csv_field(t));
    }
    s += ",total,max_score,notes\n";
    for st in students {
        s += &csv_field(&st.student);
        for (score, _) in &st.tasks {
            s += &format!(",{}", num(*score));
        }
        s += &format!(
            ",{},{},{}\n",
            num(st.score),
            num(st.max_score),
            csv_field(&st.notes.join("; "))
        );
    }
    s
}

/// Grades one student's folder and writes their results.json, report and images.
fn grade_student(
    tasks: &[PreparedTask],
    name: &str,
    folder: &Path,
    out: &Path,
) -> Result<StudentResult, BatchError> {
    let dir = out.join(name);
    std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
    let outcomes: Vec<TaskOutcome> = tasks
        .iter()
        .map(|p| {
            let file = folder.join(&p.task.file);
            // A bug while grading one file must not take the class down with it.
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| grade_task(p, &file)))
                .unwrap_or_else(|_| {
                    TaskOutcome::failed(
                        &p.task,
                        format!(
                            "{}: internal error while grading (please report)",
                            file.display()
                        ),
                    )
                })
        })
        .collect();
    // Messages name files relative to the submissions folder ("alice/sphere.png").
    let base = folder.parent().map(|p| format!("{}/", p.display()));
    let outcomes: Vec<TaskOutcome> = outcomes
        .into_iter()
        .map(|mut o| {
            if let Some(b) = &base {
                o.output = o.output.replace(b.as_str(), "");
                o.error = o.error.map(|e| e.replace(b.as_str(), ""));
            }
            o
        })
        .collect();
    let mut views = Vec::new();
    for (p, o) in tasks.iter().zip(&outcomes) {
        let stem = html::url_segment(&p.task.name);
        let mut figures = Vec::new();
        if let Prepared::Image(renders, ..) = &p.prepared {
            let w = html::display_width(renders.scene().camera.width);
            figures.push(Figure {
                caption: "reference".into(),
                src: ImgSrc::File(format!("../reference/{stem}.png")),
                width: w,
            });
            if let Some(c) = &o.images.submission {
                let f = format!("{stem}.submission.png");
                write_file(&dir.join(&f), &html::codes_png(c))?;
                figures.push(Figure {
                    caption: "submission".into(),
                    src: ImgSrc::File(f),
                    width: html::display_width(c.width),
                });
            }
            if let Some((m, scale)) = &o.images.heatmap {
                let f = format!("{stem}.heatmap.png");
                write_file(&dir.join(&f), &html::heatmap_png(m))?;
                figures.push(Figure {
                    caption: format!("difference (top of scale {scale:.3e})"),
                    src: ImgSrc::File(f),
                    width: html::display_width(m.width),
                });
            }
            if let Some((name, c)) = &o.images.diagnosis {
                let f = format!("{stem}.diagnosis.png");
                write_file(&dir.join(&f), &html::codes_png(c))?;
                figures.push(Figure {
                    caption: format!("render with {name}"),
                    src: ImgSrc::File(f),
                    width: w,
                });
            }
        }
        views.push(o.view(figures));
    }
    let notes: Vec<String> = outcomes
        .iter()
        .filter_map(|o| o.error.as_ref().map(|e| format!("{}: {e}", o.task)))
        .collect();
    let summary = if notes.is_empty() {
        String::new()
    } else {
        format!("Some tasks could not be graded:\n{}", notes.join("\n"))
    };
    let results = Results::from_tests(
        outcomes.iter().map(TaskOutcome::gradescope).collect(),
        summary,
    );
    let json = serde_json::to_string_pretty(&results).map_err(|e| io_err(&dir, e))?;
    write_file(&dir.join("results.json"), json.as_bytes())?;
    let page = html::student_page(name, &views, Some("../index.html"));
    write_file(&dir.join("report.html"), page.as_bytes())?;
    Ok(StudentResult {
        student: name.to_string(),
        tasks: outcomes.iter().map(|o| (o.score, o.pass)).collect(),
        score: results.score,
        max_score: results.max_score,
        notes,
    })
}

/// Grades every student folder of `submissions` on `tasks`, writing everything under `out`.
/// `progress`: a progress bar on stderr (hidden when stderr is not a terminal).
pub fn run(
    assignment: &Assignment,
    tasks: &[PreparedTask],
    submissions: &Path,
    out: &Path,
    progress: bool,
) -> Result<BatchSummary, BatchError> {
    let entries = std::fs::read_dir(submissions).map_err(|e| io_err(submissions, e))?;
    let mut students = Vec::new();
    let mut ignored = Vec::new();
    for e in entries {
        let e = e.map_err(|e| io_err(submissions, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if e.path().is_dir() {
            students.push((name, e.path()));
        } else {
            ignored.push(name);
        }
    }
    students.sort();
    ignored.sort();
    let refdir = out.join("reference");
    std::fs::create_dir_all(&refdir).map_err(|e| io_err(&refdir, e))?;
    for p in tasks {
        if let Prepared::Image(r, ..) = &p.prepared {
            let f = refdir.join(format!("{}.png", html::url_segment(&p.task.name)));
            write_file(
                &f,
                &html::codes_png(&r.codes(crate::reference::Deviations::NONE)),
            )?;
        }
    }
    let bar = if progress && std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(students.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "grading {bar:40} {pos}/{len} students ({elapsed}, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results: Vec<Result<StudentResult, BatchError>> = students
        .par_iter()
        .map(|(name, folder)| {
            let r = grade_student(tasks, name, folder, out);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let students: Vec<StudentResult> = results.into_iter().collect::<Result<_, _>>()?;
    let names: Vec<String> = tasks.iter().map(|p| p.task.name.clone()).collect();
    write_file(
        &out.join("gradebook.csv"),
        gradebook_csv(&names, &students).as_bytes(),
    )?;
    let rows: Vec<IndexRow> = students
        .iter()
        .map(|s| IndexRow {
            student: s.student.clone(),
            link: format!("{}/report.html", html::url_segment(&s.student)),
            tasks: s.tasks.clone(),
            score: s.score,
            max_score: s.max_score,
            notes: s.notes.join("; "),
        })
        .collect();
    write_file(
        &out.join("index.html"),
        html::index_page(&assignment.name, &names, &rows).as_bytes(),
    )?;
    Ok(BatchSummary { students, ignored })
}

/// Loads the assignment and prepares every task (in parallel: the renders dominate).
pub fn prepare(path: &Path) -> Result<(Assignment, Vec<PreparedTask>), BatchError> {
    let a = Assignment::load(path)?;
    let tasks: Vec<PreparedTask> = a
        .tasks
        .par_iter()
        .map(|t| PreparedTask::new(t.clone()))
        .collect::<Result<_, _>>()?;
    Ok((a, tasks))
}

/// For callers that grade an image outside an assignment (the `grade image` command).
pub fn image_task(
    name: &str,
    scene: Scene,
    encoding: Option<Encoding>,
    thresholds: super::image::ImageThresholds,
    points: f64,
    file: &Path,
) -> PreparedTask {
    let enc = encoding.unwrap_or(scene.render.encoding);
    let task = Task {
        name: name.to_string(),
        kind: TaskKind::Image {
            encoding: Some(enc),
            thresholds,
            credit: Credit::AllOrNothing,
            source: super::assignment::Source::Upload,
        },
        scene: scene.path.clone(),
        file: file
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
        points,
        visibility: Visibility::Visible,
        line: 0,
    };
    PreparedTask {
        task,
        prepared: Prepared::Image(
            Box::new(SceneRenders::new(scene, enc)),
            thresholds,
            Credit::AllOrNothing,
        ),
    }
}
