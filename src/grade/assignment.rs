//! The assignment file of `grade batch` and `grade submission`: which tasks a student's folder
//! must hold and how each is graded. Like scene files, unknown keys and misplaced keys are errors
//! that name the file, the line and the key ([`crate::scene::SceneError`]); paths are relative to
//! the assignment file. `docs/grading.md` documents every key with its default.
//!
//! ```toml
//! name = "Assignment 3: local illumination"   # optional, the report's title
//! leaderboard = true               # optional: Gradescope leaderboard columns (score, errors)
//!
//! [render]                         # optional: run the student's renderer (tasks with source = "render")
//! command = ["python3", "render.py", "{scene}", "{output}"]   # run in the submission folder
//! build = ["make"]                 # optional: run once before the renders
//! timeout = 60                     # seconds per scene (and for the build)
//!
//! [[task]]
//! name = "sphere"                  # unique; the column of the gradebook, the Gradescope test
//! kind = "image"                   # "image" | "numbers" | "bsp"
//! scene = "scenes/sphere.toml"     # a 3D scene (image, numbers) or a 2D segment file (bsp)
//! file = "sphere.png"              # what the student's folder must contain
//! points = 10
//! visibility = "visible"           # "visible" | "hidden" | "after_due_date" | "after_published"
//! # image only (all optional; defaults: grade image's, see `grade::image`):
//! source = "upload"                # "upload" (the student's file) | "render" (run [render].command)
//! encoding = "srgb"                # how the PNG is decoded; default the scene's [render] encoding
//! fail = 0.004                     # per-pixel threshold, linear
//! fail_percent = 0.5               # % of pixels allowed to fail
//! hard_fail = 0.5                  # any pixel beyond this fails
//! allow_failures = 3               # failed pixels always allowed
//! edge_tolerance = 1               # pixels
//! coverage_in_alpha = false        # grade alpha as coverage (otherwise alpha is ignored)
//! credit = "bands"                 # "all_or_nothing" (default) | "bands" | "error"
//! credit_slope = 10                # credit = "error": percent lost per percent of mean error
//! [[task.band]]                    # credit = "bands": a looser rule and its share of the points
//! credit = 0.5
//! fail_percent = 2
//! edge_tolerance = 2
//!
//! [[task]]
//! name = "tutorial"
//! kind = "numbers"
//! scene = "scenes/tutorial7.toml"
//! point = [0.333, 1, 1]            # numbers only: the point asked about (must lie on a triangle)
//! file = "answers.toml"            # ambient = .., diffuse = .., specular = .., total = ..
//! points = 4                       # shared in proportion to the correct answers
//!
//! [[task]]
//! name = "bsp"
//! kind = "bsp"
//! scene = "scenes/bsp_exercise.toml"
//! eye = [1, 2]                     # bsp only: [x, y] for a segment file, [x, y, z] for a scene
//! file = "bsp.txt"                 # the back-to-front order, names separated by spaces
//! points = 2
//! ```

use super::gradescope::Visibility;
use super::image::{Band, Credit, DEFAULT_ERROR_SLOPE, ImageThresholds};
use crate::scene::{Encoding, SceneError};
use crate::tolerance::RENDER_TIMEOUT_SECONDS;
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Where an image task's image comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Source {
    /// The file the student uploaded.
    #[default]
    Upload,
    /// The student's renderer ([`RenderCommand`]) run on the task's scene by the autograder: the
    /// way to grade scenes the students never see.
    Render,
}

/// What a task grades.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskKind {
    Image {
        /// `None`: the scene's `[render] encoding`.
        encoding: Option<Encoding>,
        thresholds: ImageThresholds,
        credit: Credit,
        source: Source,
    },
    Numbers {
        point: [f64; 3],
    },
    Bsp {
        /// Two coordinates (a segment file) or three (a scene).
        eye: Vec<f64>,
    },
}

impl TaskKind {
    pub fn name(&self) -> &'static str {
        match self {
            TaskKind::Image { .. } => "image",
            TaskKind::Numbers { .. } => "numbers",
            TaskKind::Bsp { .. } => "bsp",
        }
    }
}

/// One task of the assignment.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub name: String,
    pub kind: TaskKind,
    /// The scene, resolved against the assignment file's folder.
    pub scene: PathBuf,
    /// The file name expected in each student's folder (for a rendered task: the name of the
    /// image the renderer writes, shown in reports).
    pub file: String,
    pub points: f64,
    /// When the student sees the task's result on Gradescope.
    pub visibility: Visibility,
    /// Line of the task's `kind` key, for messages.
    pub line: usize,
}

/// The student's renderer, for tasks with `source = "render"`.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderCommand {
    /// Program and arguments; `{scene}` and `{output}` are replaced by the scene's absolute path
    /// and the absolute path of the PNG to write, `{width}` and `{height}` by the image size.
    pub command: Vec<String>,
    /// Run once in the submission folder before the first render (compiling the renderer), with
    /// the same time limit.
    pub build: Option<Vec<String>>,
    /// Seconds per scene (and for the build).
    pub timeout: f64,
}

/// A parsed, validated assignment.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    pub path: PathBuf,
    pub name: String,
    pub tasks: Vec<Task>,
    pub render: Option<RenderCommand>,
    /// Write Gradescope leaderboard entries.
    pub leaderboard: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAssignment {
    name: Option<String>,
    leaderboard: Option<bool>,
    render: Option<Spanned<RawRender>>,
    #[serde(default)]
    task: Vec<RawTask>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRender {
    command: Spanned<Vec<String>>,
    build: Option<Spanned<Vec<String>>>,
    timeout: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    name: Spanned<String>,
    kind: Spanned<String>,
    scene: Spanned<String>,
    file: Spanned<String>,
    points: Spanned<f64>,
    visibility: Option<Spanned<String>>,
    source: Option<Spanned<String>>,
    encoding: Option<Spanned<String>>,
    fail: Option<Spanned<f64>>,
    fail_percent: Option<Spanned<f64>>,
    hard_fail: Option<Spanned<f64>>,
    allow_failures: Option<Spanned<i64>>,
    edge_tolerance: Option<Spanned<i64>>,
    coverage_in_alpha: Option<Spanned<bool>>,
    credit: Option<Spanned<String>>,
    credit_slope: Option<Spanned<f64>>,
    band: Option<Spanned<Vec<Spanned<RawBand>>>>,
    point: Option<Spanned<Vec<f64>>>,
    eye: Option<Spanned<Vec<f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBand {
    credit: Spanned<f64>,
    fail: Option<Spanned<f64>>,
    fail_percent: Option<Spanned<f64>>,
    hard_fail: Option<Spanned<f64>>,
    allow_failures: Option<Spanned<i64>>,
    edge_tolerance: Option<Spanned<i64>>,
}

/// serde's wording of a TOML shape error in plain words ("invalid type: string \"ten\", expected
/// f64" becomes "expected a number, found a string \"ten\""). Messages it does not know are kept.
pub fn plain_message(m: &str) -> String {
    let what = |t: &str| -> String {
        let t = t.trim();
        match t {
            "f64" | "f32" | "a float" => "a number".into(),
            "i64" | "u64" | "i32" | "u32" | "usize" | "an integer" => "a whole number".into(),
            "a boolean" | "bool" => "true or false".into(),
            "a string" => "a string in quotes".into(),
            "a sequence" => "an array [..]".into(),
            _ if t.starts_with("an array of length") || t.starts_with("a sequence") => {
                "an array [..]".into()
            }
            _ => t.replace("sequence", "array").replace("map", "table"),
        }
    };
    if let Some(rest) = m.strip_prefix("invalid type: ")
        && let Some((found, expected)) = rest.split_once(", expected ")
    {
        let found = found.trim();
        let found = [
            ("string", "a string"),
            ("integer", "the whole number"),
            ("floating point", "the number"),
            ("boolean", "the boolean"),
            ("sequence", "an array"),
            ("map", "a table"),
        ]
        .iter()
        .find_map(|(k, v)| found.strip_prefix(k).map(|rest| format!("{v}{rest}")))
        .unwrap_or_else(|| found.to_string());
        return format!("expected {}, found {found}", what(expected));
    }
    if let Some(rest) = m.strip_prefix("unknown field ")
        && let Some((key, known)) = rest.split_once(", expected ")
    {
        return format!(
            "unknown key {key} (the keys here are {})",
            known.trim_start_matches("one of ")
        );
    }
    if let Some(rest) = m.strip_prefix("missing field ") {
        return format!("missing key {rest}");
    }
    if let Some(rest) = m.strip_prefix("invalid length ")
        && let Some((n, expected)) = rest.split_once(", expected ")
    {
        return format!("expected {expected}, found {n} values");
    }
    m.replace(
        "data did not match any variant of untagged enum",
        "unexpected value for",
    )
}

fn toml_error(e: &toml::de::Error, text: &str, path: &Path) -> SceneError {
    let mut err = SceneError::from_toml(e, text, path);
    err.message = plain_message(&err.message);
    err
}

impl Assignment {
    /// Reads and validates an assignment file.
    pub fn load(path: &Path) -> Result<Assignment, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            SceneError::new(path, None, None, format!("cannot read assignment: {e}"))
        })?;
        Assignment::parse(&text, path)
    }

    /// Parses assignment text; `path` names the file in errors and anchors relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<Assignment, SceneError> {
        let line = |at: usize| text[..at.min(text.len())].matches('\n').count() + 1;
        let raw: RawAssignment = toml::from_str(text).map_err(|e| toml_error(&e, text, path))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let err = |span: Range<usize>, field: &str, msg: String| {
            SceneError::new(path, Some(line(span.start)), Some(field), msg)
        };
        if raw.task.is_empty() {
            return Err(SceneError::new(
                path,
                None,
                Some("task"),
                "no [[task]]: an assignment needs at least one",
            ));
        }
        let render = match &raw.render {
            None => None,
            Some(r) => {
                let cmd = r.get_ref().command.get_ref().clone();
                if cmd.is_empty() || cmd[0].trim().is_empty() {
                    return Err(err(
                        r.get_ref().command.span(),
                        "render.command",
                        "must name a program: [\"program\", \"arg\", ...]".into(),
                    ));
                }
                let timeout = match &r.get_ref().timeout {
                    None => RENDER_TIMEOUT_SECONDS,
                    Some(t) => {
                        let x = *t.get_ref();
                        if !(x > 0.0 && x <= 86_400.0) {
                            return Err(err(
                                t.span(),
                                "render.timeout",
                                format!("{x} must be a number of seconds in (0, 86400]"),
                            ));
                        }
                        x
                    }
                };
                let build = match &r.get_ref().build {
                    None => None,
                    Some(b) if b.get_ref().is_empty() || b.get_ref()[0].trim().is_empty() => {
                        return Err(err(
                            b.span(),
                            "render.build",
                            "must name a program: [\"make\"], [\"sh\", \"build.sh\"], ...".into(),
                        ));
                    }
                    Some(b) => Some(b.get_ref().clone()),
                };
                Some(RenderCommand {
                    command: cmd,
                    build,
                    timeout,
                })
            }
        };
        let mut tasks: Vec<Task> = Vec::new();
        for (i, t) in raw.task.into_iter().enumerate() {
            let f = |k: &str| format!("task[{i}].{k}");
            let name = t.name.get_ref().trim().to_string();
            if name.is_empty() {
                return Err(err(t.name.span(), &f("name"), "must not be empty".into()));
            }
            if tasks.iter().any(|o| o.name == name) {
                return Err(err(
                    t.name.span(),
                    &f("name"),
                    format!("a second task named \"{name}\" (names must be unique)"),
                ));
            }
            let file = t.file.get_ref().clone();
            if file.is_empty() || file.contains(['/', '\\']) || file == "." || file == ".." {
                return Err(err(
                    t.file.span(),
                    &f("file"),
                    format!("\"{file}\" must be a plain file name inside the student's folder"),
                ));
            }
            let points = *t.points.get_ref();
            if !(points.is_finite() && points >= 0.0) {
                return Err(err(
                    t.points.span(),
                    &f("points"),
                    format!("{points} must be a finite number >= 0"),
                ));
            }
            let visibility = match &t.visibility {
                None => Visibility::Visible,
                Some(v) => Visibility::parse(v.get_ref()).ok_or_else(|| {
                    err(
                        v.span(),
                        &f("visibility"),
                        format!(
                            "\"{}\": expected one of {}",
                            v.get_ref(),
                            Visibility::NAMES.map(|n| format!("\"{n}\"")).join(", ")
                        ),
                    )
                })?,
            };
            // Keys that belong to another kind are errors, not silently ignored.
            let g = &t;
            let image_keys: [(&str, Option<Range<usize>>); 11] = [
                ("source", t.source.as_ref().map(|s| s.span())),
                ("encoding", t.encoding.as_ref().map(|s| s.span())),
                ("fail", g.fail.as_ref().map(|s| s.span())),
                ("fail_percent", g.fail_percent.as_ref().map(|s| s.span())),
                ("hard_fail", g.hard_fail.as_ref().map(|s| s.span())),
                (
                    "allow_failures",
                    g.allow_failures.as_ref().map(|s| s.span()),
                ),
                (
                    "edge_tolerance",
                    g.edge_tolerance.as_ref().map(|s| s.span()),
                ),
                (
                    "coverage_in_alpha",
                    t.coverage_in_alpha.as_ref().map(|s| s.span()),
                ),
                ("credit", t.credit.as_ref().map(|s| s.span())),
                ("credit_slope", t.credit_slope.as_ref().map(|s| s.span())),
                ("band", t.band.as_ref().map(|s| s.span())),
            ];
            let kind_name = t.kind.get_ref().as_str();
            let misplaced = |key: &str, span: Option<Range<usize>>| match span {
                Some(s) => Err(err(
                    s,
                    &f(key),
                    format!("not a key of a \"{kind_name}\" task"),
                )),
                None => Ok(()),
            };
            let kind = match kind_name {
                "image" => {
                    misplaced("point", t.point.as_ref().map(|s| s.span()))?;
                    misplaced("eye", t.eye.as_ref().map(|s| s.span()))?;
                    let encoding = match &t.encoding {
                        None => None,
                        Some(s) => Some(match s.get_ref().as_str() {
                            "linear" => Encoding::Linear,
                            "srgb" => Encoding::Srgb,
                            other => {
                                return Err(err(
                                    s.span(),
                                    &f("encoding"),
                                    format!("\"{other}\": expected \"linear\" or \"srgb\""),
                                ));
                            }
                        }),
                    };
                    let source = match &t.source {
                        None => Source::Upload,
                        Some(s) => match s.get_ref().as_str() {
                            "upload" => Source::Upload,
                            "render" if render.is_some() => Source::Render,
                            "render" => {
                                return Err(err(
                                    s.span(),
                                    &f("source"),
                                    "\"render\" needs the assignment's [render] command \
                                     (the student's renderer)"
                                        .into(),
                                ));
                            }
                            other => {
                                return Err(err(
                                    s.span(),
                                    &f("source"),
                                    format!("\"{other}\": expected \"upload\" or \"render\""),
                                ));
                            }
                        },
                    };
                    let mut th = ImageThresholds::default();
                    apply_gates(
                        &mut th,
                        [
                            g.fail.as_ref(),
                            g.fail_percent.as_ref(),
                            g.hard_fail.as_ref(),
                        ],
                        [g.allow_failures.as_ref(), g.edge_tolerance.as_ref()],
                        &f(""),
                        &err,
                    )?;
                    if let Some(v) = &t.coverage_in_alpha {
                        th.coverage_in_alpha = *v.get_ref();
                    }
                    let credit_name = t.credit.as_ref().map(|c| (c.get_ref().as_str(), c.span()));
                    if let (Some(s), Some(("all_or_nothing" | "bands", _)) | None) =
                        (&t.credit_slope, credit_name.clone())
                    {
                        return Err(err(
                            s.span(),
                            &f("credit_slope"),
                            "only for credit = \"error\"".into(),
                        ));
                    }
                    if let (Some(b), Some(("all_or_nothing" | "error", _)) | None) =
                        (&t.band, credit_name.clone())
                    {
                        return Err(err(
                            b.span(),
                            &f("band"),
                            "[[task.band]] only for credit = \"bands\"".into(),
                        ));
                    }
                    let credit = match credit_name {
                        None | Some(("all_or_nothing", _)) => Credit::AllOrNothing,
                        Some(("error", _)) => {
                            let slope = match &t.credit_slope {
                                None => DEFAULT_ERROR_SLOPE,
                                Some(s) => {
                                    let x = *s.get_ref();
                                    if !(x.is_finite() && x > 0.0) {
                                        return Err(err(
                                            s.span(),
                                            &f("credit_slope"),
                                            format!("{x} must be a finite number > 0"),
                                        ));
                                    }
                                    x
                                }
                            };
                            Credit::Error { slope }
                        }
                        Some(("bands", span)) => {
                            let Some(bands) = &t.band else {
                                return Err(err(
                                    span,
                                    &f("band"),
                                    "credit = \"bands\" needs at least one [[task.band]] \
                                     (credit = 0.5 and looser thresholds)"
                                        .into(),
                                ));
                            };
                            let mut out = Vec::new();
                            for (j, b) in bands.get_ref().iter().enumerate() {
                                let fb = |k: &str| format!("task[{i}].band[{j}].{k}");
                                let rb = b.get_ref();
                                let c = *rb.credit.get_ref();
                                if !(c > 0.0 && c < 1.0) {
                                    return Err(err(
                                        rb.credit.span(),
                                        &fb("credit"),
                                        format!(
                                            "{c} must be a fraction of the points in (0, 1) \
                                             (the strict rule gives all of them)"
                                        ),
                                    ));
                                }
                                let mut bth = th;
                                apply_gates(
                                    &mut bth,
                                    [
                                        rb.fail.as_ref(),
                                        rb.fail_percent.as_ref(),
                                        rb.hard_fail.as_ref(),
                                    ],
                                    [rb.allow_failures.as_ref(), rb.edge_tolerance.as_ref()],
                                    &format!("task[{i}].band[{j}]."),
                                    &err,
                                )?;
                                out.push(Band {
                                    credit: c,
                                    thresholds: bth,
                                });
                            }
                            Credit::Bands(out)
                        }
                        Some((other, span)) => {
                            return Err(err(
                                span,
                                &f("credit"),
                                format!(
                                    "\"{other}\": expected \"all_or_nothing\", \"bands\" or \"error\""
                                ),
                            ));
                        }
                    };
                    TaskKind::Image {
                        encoding,
                        thresholds: th,
                        credit,
                        source,
                    }
                }
                "numbers" | "bsp" => {
                    for (key, span) in image_keys {
                        misplaced(key, span)?;
                    }
                    let (key, other) = if kind_name == "numbers" {
                        ("point", &t.eye)
                    } else {
                        ("eye", &t.point)
                    };
                    misplaced(
                        if kind_name == "numbers" {
                            "eye"
                        } else {
                            "point"
                        },
                        other.as_ref().map(|s| s.span()),
                    )?;
                    let given = if kind_name == "numbers" {
                        &t.point
                    } else {
                        &t.eye
                    };
                    let Some(v) = given else {
                        return Err(SceneError::new(
                            path,
                            Some(line(t.kind.span().start)),
                            Some(&f(key)),
                            format!("a \"{kind_name}\" task needs `{key}`"),
                        ));
                    };
                    let xs = v.get_ref().clone();
                    let dims_ok = if kind_name == "numbers" {
                        xs.len() == 3
                    } else {
                        xs.len() == 2 || xs.len() == 3
                    };
                    if !dims_ok || xs.iter().any(|x| !x.is_finite()) {
                        let want = if kind_name == "numbers" {
                            "[x, y, z]"
                        } else {
                            "[x, y] or [x, y, z]"
                        };
                        return Err(err(
                            v.span(),
                            &f(key),
                            format!("expected {want} of finite numbers"),
                        ));
                    }
                    if kind_name == "numbers" {
                        TaskKind::Numbers {
                            point: [xs[0], xs[1], xs[2]],
                        }
                    } else {
                        TaskKind::Bsp { eye: xs }
                    }
                }
                other => {
                    return Err(err(
                        t.kind.span(),
                        &f("kind"),
                        format!("\"{other}\": expected \"image\", \"numbers\" or \"bsp\""),
                    ));
                }
            };
            tasks.push(Task {
                name,
                kind,
                scene: dir.join(t.scene.get_ref()),
                file,
                points,
                visibility,
                line: line(t.kind.span().start),
            });
        }
        let name = raw.name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "assignment".into())
        });
        Ok(Assignment {
            path: path.to_path_buf(),
            name,
            tasks,
            render,
            leaderboard: raw.leaderboard.unwrap_or(false),
        })
    }
}

/// Sets the diff gates given in a task or a band on `th`, each checked: `floats` are fail,
/// fail_percent and hard_fail, `counts` allow_failures and edge_tolerance. `prefix` is the key
/// path of the table ("task[0]." or "task[0].band[1].").
fn apply_gates(
    th: &mut ImageThresholds,
    floats: [Option<&Spanned<f64>>; 3],
    counts: [Option<&Spanned<i64>>; 2],
    prefix: &str,
    err: &dyn Fn(Range<usize>, &str, String) -> SceneError,
) -> Result<(), SceneError> {
    let f = |k: &str| format!("{prefix}{k}");
    let nonneg = |v: &Spanned<f64>, key: &str| {
        let x = *v.get_ref();
        if x.is_nan() || x < 0.0 {
            Err(err(v.span(), &f(key), format!("{x} must be >= 0")))
        } else {
            Ok(x)
        }
    };
    let [fail, fail_percent, hard_fail] = floats;
    if let Some(v) = fail {
        let x = nonneg(v, "fail")?;
        if !x.is_finite() {
            return Err(err(v.span(), &f("fail"), "must be finite".into()));
        }
        th.fail = Some(x);
    }
    if let Some(v) = fail_percent {
        let x = nonneg(v, "fail_percent")?;
        if x > 100.0 {
            return Err(err(
                v.span(),
                &f("fail_percent"),
                format!("{x} must be a percentage in [0, 100]"),
            ));
        }
        th.fail_percent = x;
    }
    if let Some(v) = hard_fail {
        th.hard_fail = nonneg(v, "hard_fail")?;
    }
    let count = |v: &Spanned<i64>, key: &str, max: i64| {
        let x = *v.get_ref();
        if (0..=max).contains(&x) {
            Ok(x)
        } else {
            Err(err(v.span(), &f(key), format!("{x} must be in 0..={max}")))
        }
    };
    let [allow_failures, edge_tolerance] = counts;
    if let Some(v) = allow_failures {
        th.allow_failures = count(v, "allow_failures", i64::from(u32::MAX))? as usize;
    }
    if let Some(v) = edge_tolerance {
        th.edge_tolerance = count(v, "edge_tolerance", 16)? as u32;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Assignment, SceneError> {
        Assignment::parse(s, Path::new("dir/a.toml"))
    }

    const OK: &str = "name = \"A\"\n[[task]]\nname = \"s\"\nkind = \"image\"\nscene = \"s.toml\"\n\
                      file = \"s.png\"\npoints = 10\nedge_tolerance = 2\n";

    #[test]
    fn parses_an_image_task_with_thresholds() {
        let a = parse(OK).unwrap();
        assert_eq!(a.name, "A");
        assert_eq!(a.tasks[0].scene, Path::new("dir/s.toml"));
        let TaskKind::Image { thresholds, .. } = a.tasks[0].kind else {
            panic!()
        };
        assert_eq!(thresholds.edge_tolerance, 2);
        assert_eq!(a.tasks[0].line, 4);
    }

    #[test]
    fn unknown_and_misplaced_keys_name_file_line_and_key() {
        let e = parse(&format!("{OK}colour = 1\n")).unwrap_err();
        assert_eq!(e.line, Some(9), "{e}");
        assert!(e.to_string().contains("colour"), "{e}");
        assert!(e.to_string().starts_with("dir/a.toml:9"), "{e}");
        let e = parse(&format!("{OK}eye = [1, 2]\n")).unwrap_err();
        assert_eq!(e.line, Some(9), "{e}");
        assert_eq!(e.field.as_deref(), Some("task[0].eye"));
        let e = parse(&OK.replace("\"image\"", "\"picture\"")).unwrap_err();
        assert_eq!(
            (e.line, e.field.as_deref()),
            (Some(4), Some("task[0].kind"))
        );
        let e = parse(&OK.replace("s.png", "../s.png")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task[0].file"));
        let e = parse(&OK.replace("edge_tolerance = 2", "fail_percent = 101")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task[0].fail_percent"));
        let e = parse(
            "[[task]]\nname = \"n\"\nkind = \"numbers\"\nscene = \"t\"\nfile = \"f\"\npoints = 1\n",
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task[0].point"), "{e}");
    }

    #[test]
    fn parses_visibility_credit_bands_and_the_renderer() {
        let text = format!(
            "[render]\ncommand = [\"sh\", \"r.sh\", \"{{scene}}\", \"{{output}}\"]\n{}\
             visibility = \"after_due_date\"\nsource = \"render\"\ncredit = \"bands\"\n\
             [[task.band]]\ncredit = 0.5\nfail_percent = 2\n",
            &OK[11..]
        );
        let a = parse(&text).unwrap();
        let t = &a.tasks[0];
        assert_eq!(t.visibility, Visibility::AfterDueDate);
        let TaskKind::Image {
            credit: Credit::Bands(b),
            source,
            thresholds,
            ..
        } = &t.kind
        else {
            panic!("{t:?}")
        };
        assert_eq!(*source, Source::Render);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].credit, 0.5);
        assert_eq!(b[0].thresholds.fail_percent, 2.0);
        // A band keeps the task's other thresholds.
        assert_eq!(b[0].thresholds.edge_tolerance, thresholds.edge_tolerance);
        assert_eq!(a.render.as_ref().unwrap().timeout, RENDER_TIMEOUT_SECONDS);
        let e = parse(&format!("{OK}credit = \"error\"\ncredit_slope = -1\n")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task[0].credit_slope"), "{e}");
        let e = parse(&format!("{OK}visibility = \"secret\"\n")).unwrap_err();
        assert_eq!(
            (e.line, e.field.as_deref()),
            (Some(9), Some("task[0].visibility"))
        );
        let e = parse(&format!("{OK}source = \"render\"\n")).unwrap_err();
        assert!(e.to_string().contains("[render]"), "{e}");
        let e = parse(&format!("{OK}credit = \"bands\"\n")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task[0].band"), "{e}");
        let e = parse(&format!("{OK}[[task.band]]\ncredit = 0.5\n")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task[0].band"), "{e}");
        let e = parse(&format!(
            "{OK}credit = \"bands\"\n[[task.band]]\ncredit = 1.5\n"
        ))
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task[0].band[0].credit"), "{e}");
    }

    #[test]
    fn shape_errors_are_in_plain_words() {
        let e = parse(&OK.replace("points = 10", "points = \"ten\"")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("expected a number, found a string"), "{m}");
        assert!(!m.contains("invalid type") && !m.contains("f64"), "{m}");
        assert_eq!(e.line, Some(7), "{m}");
        let e = parse(&OK.replace("edge_tolerance = 2", "coverage_in_alpha = 1")).unwrap_err();
        assert!(e.to_string().contains("expected true or false"), "{e}");
    }
}
