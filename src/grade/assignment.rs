//! The assignment file of `grade batch`: which tasks a student's folder must hold and how each is
//! graded. Like scene files, unknown keys and misplaced keys are errors that name the file, the
//! line and the key ([`crate::scene::SceneError`]); paths are relative to the assignment file.
//!
//! ```toml
//! name = "Assignment 3: local illumination"   # optional, the report's title
//!
//! [[task]]
//! name = "sphere"                  # unique; the column of the gradebook
//! kind = "image"                   # "image" | "numbers" | "bsp"
//! scene = "scenes/sphere.toml"     # a 3D scene (image, numbers) or a 2D segment file (bsp)
//! file = "sphere.png"              # what the student's folder must contain
//! points = 10
//! # image only (all optional; defaults: grade image's, see `grade::image`):
//! encoding = "srgb"                # how the PNG is decoded; default the scene's [render] encoding
//! fail = 0.004                     # per-pixel threshold, linear
//! fail_percent = 0.5               # % of pixels allowed to fail
//! hard_fail = 0.5                  # any pixel beyond this fails
//! allow_failures = 3               # failed pixels always allowed
//! edge_tolerance = 1               # pixels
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

use super::image::ImageThresholds;
use crate::scene::{Encoding, SceneError};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// What a task grades.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskKind {
    Image {
        /// `None`: the scene's `[render] encoding`.
        encoding: Option<Encoding>,
        thresholds: ImageThresholds,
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
    /// The file name expected in each student's folder.
    pub file: String,
    pub points: f64,
    /// Line of the task's `kind` key, for messages.
    pub line: usize,
}

/// A parsed, validated assignment.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    pub path: PathBuf,
    pub name: String,
    pub tasks: Vec<Task>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAssignment {
    name: Option<String>,
    #[serde(default)]
    task: Vec<RawTask>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    name: Spanned<String>,
    kind: Spanned<String>,
    scene: Spanned<String>,
    file: Spanned<String>,
    points: Spanned<f64>,
    encoding: Option<Spanned<String>>,
    fail: Option<Spanned<f64>>,
    fail_percent: Option<Spanned<f64>>,
    hard_fail: Option<Spanned<f64>>,
    allow_failures: Option<Spanned<i64>>,
    edge_tolerance: Option<Spanned<i64>>,
    point: Option<Spanned<Vec<f64>>>,
    eye: Option<Spanned<Vec<f64>>>,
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
        let raw: RawAssignment =
            toml::from_str(text).map_err(|e| SceneError::from_toml(&e, text, path))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let err = |span: std::ops::Range<usize>, field: &str, msg: String| {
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
            // Keys that belong to another kind are errors, not silently ignored.
            let image_keys: [(&str, Option<std::ops::Range<usize>>); 6] = [
                ("encoding", t.encoding.as_ref().map(|s| s.span())),
                ("fail", t.fail.as_ref().map(|s| s.span())),
                ("fail_percent", t.fail_percent.as_ref().map(|s| s.span())),
                ("hard_fail", t.hard_fail.as_ref().map(|s| s.span())),
                (
                    "allow_failures",
                    t.allow_failures.as_ref().map(|s| s.span()),
                ),
                (
                    "edge_tolerance",
                    t.edge_tolerance.as_ref().map(|s| s.span()),
                ),
            ];
            let kind_name = t.kind.get_ref().as_str();
            let misplaced = |key: &str, span: Option<std::ops::Range<usize>>| match span {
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
                    let mut th = ImageThresholds::default();
                    let nonneg = |v: &Spanned<f64>, key: &str| {
                        let x = *v.get_ref();
                        if x.is_nan() || x < 0.0 {
                            Err(err(v.span(), &f(key), format!("{x} must be >= 0")))
                        } else {
                            Ok(x)
                        }
                    };
                    if let Some(v) = &t.fail {
                        let x = nonneg(v, "fail")?;
                        if !x.is_finite() {
                            return Err(err(v.span(), &f("fail"), "must be finite".into()));
                        }
                        th.fail = Some(x);
                    }
                    if let Some(v) = &t.fail_percent {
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
                    if let Some(v) = &t.hard_fail {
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
                    if let Some(v) = &t.allow_failures {
                        th.allow_failures =
                            count(v, "allow_failures", i64::from(u32::MAX))? as usize;
                    }
                    if let Some(v) = &t.edge_tolerance {
                        th.edge_tolerance = count(v, "edge_tolerance", 16)? as u32;
                    }
                    TaskKind::Image {
                        encoding,
                        thresholds: th,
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
        })
    }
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
}
