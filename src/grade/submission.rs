//! `grade submission`: one student's upload in Gradescope's layout, graded on every task of an
//! assignment, into one `results.json` ([`super::gradescope`]).
//!
//! **Always a result.** Whatever the upload holds (nothing, a zip that was not unpacked, wrong
//! names, a folder where a file belongs, a text file named `.png`, a file of gigabytes), every
//! task gets a test: its score, or a zero with the reason in plain words. A panic while grading
//! one task (a bug, not an input error) is a zero for that task. When the assignment itself
//! cannot be used (its file, a scene, the renderer's build), the result is a zero with that
//! reason and no tests, so that Gradescope still shows the student something, and
//! [`Verdict::Broken`] tells the caller to exit 2.
//!
//! **Finding the files.** A task's file is looked for at the top of the upload, then below it
//! (at most [`SUBMISSION_SEARCH_DEPTH`] folders down, among [`SUBMISSION_SEARCH_ENTRIES`]
//! entries): a student who zipped the folder holding the files, or uploaded a repository, is
//! graded on the file found (the report says where). A file with the right name in another case,
//! an archive left packed and the names that were uploaded are reported when a file is missing.
//!
//! **Rendered tasks** (`source = "render"`): the assignment's `[render] command` (the student's
//! renderer) is run in the upload folder on the task's scene, with a time limit, and its image
//! is graded like an uploaded one. Scenes the students never see are graded this way, with
//! `visibility = "hidden"` or `"after_due_date"`, so that a class cannot tune to the visible
//! ones.

use super::assignment::{Assignment, RenderCommand, Source, TaskKind};
use super::batch::{self, Prepared, PreparedTask, TaskOutcome};
use super::gradescope::{LeaderboardEntry, Results, Test, Visibility};
use crate::tolerance::{RENDER_LOG_TAIL_BYTES, SUBMISSION_SEARCH_DEPTH, SUBMISSION_SEARCH_ENTRIES};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How the grading of a submission ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Every task passed (exit 0).
    Passed,
    /// Some task did not (exit 1).
    Failed,
    /// The assignment could not be used (exit 2); the results say why.
    Broken,
}

/// The graded submission.
#[derive(Debug, Clone)]
pub struct Graded {
    pub results: Results,
    pub verdict: Verdict,
    /// The outcome of each task (empty when the assignment is broken).
    pub outcomes: Vec<TaskOutcome>,
}

/// A file of the upload, relative to its top folder.
#[derive(Debug, Clone)]
struct Entry {
    rel: PathBuf,
    depth: usize,
    is_dir: bool,
}

/// The upload's entries, breadth first, bounded in depth and count (symbolic links are listed
/// but not followed into).
fn inventory(root: &Path) -> (Vec<Entry>, bool) {
    let mut out = Vec::new();
    let mut queue = std::collections::VecDeque::from([(PathBuf::new(), 0usize)]);
    let mut truncated = false;
    while let Some((rel, depth)) = queue.pop_front() {
        let Ok(rd) = std::fs::read_dir(root.join(&rel)) else {
            continue;
        };
        let mut names: Vec<_> = rd.filter_map(|e| e.ok()).collect();
        names.sort_by_key(|e| e.file_name());
        for e in names {
            if out.len() >= SUBMISSION_SEARCH_ENTRIES {
                truncated = true;
                return (out, truncated);
            }
            let r = rel.join(e.file_name());
            let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
            if is_dir && depth < SUBMISSION_SEARCH_DEPTH {
                queue.push_back((r.clone(), depth + 1));
            }
            out.push(Entry {
                rel: r,
                depth,
                is_dir,
            });
        }
    }
    (out, truncated)
}

/// A file name for markdown: in a code span, without backticks or line breaks.
fn code(s: &str) -> String {
    let clean: String = s
        .chars()
        .map(|c| if c == '`' || c.is_control() { '?' } else { c })
        .take(120)
        .collect();
    format!("`{clean}`")
}

fn shown(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// Where the upload holds `file`: the top folder, else the shallowest match below (with a note
/// saying where), else why it is missing.
fn locate(root: &Path, entries: &[Entry], file: &str) -> Result<(PathBuf, Option<String>), String> {
    let top = root.join(file);
    if top.symlink_metadata().is_ok() {
        return Ok((top, None));
    }
    let named = |e: &&Entry| e.rel.file_name().is_some_and(|n| n == file);
    if let Some(e) = entries.iter().filter(named).min_by_key(|e| e.depth) {
        return Ok((
            root.join(&e.rel),
            Some(format!(
                "Graded {} (not at the top of the upload, where {} belongs).",
                code(&shown(&e.rel)),
                code(file)
            )),
        ));
    }
    let mut why = format!(
        "{} is missing: the upload has no file of that name.",
        code(file)
    );
    let lower = file.to_lowercase();
    let stem = Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().to_lowercase());
    if let Some(e) = entries.iter().find(|e| {
        e.rel
            .file_name()
            .is_some_and(|n| n.to_string_lossy().to_lowercase() == lower)
    }) {
        why += &format!(
            " {} has the right name in another case: rename it to {} (names are case-sensitive).",
            code(&shown(&e.rel)),
            code(file)
        );
    } else if let Some(e) = entries.iter().find(|e| {
        !e.is_dir
            && e.rel
                .file_stem()
                .is_some_and(|n| Some(n.to_string_lossy().to_lowercase()) == stem)
    }) {
        why += &format!(
            " {} has the right name with another extension: save the image as {} (renaming \
             does not convert it).",
            code(&shown(&e.rel)),
            code(file)
        );
    }
    let archives: Vec<&Entry> = entries
        .iter()
        .filter(|e| {
            let n = e.rel.to_string_lossy().to_lowercase();
            !e.is_dir
                && [".zip", ".tar", ".tar.gz", ".tgz", ".7z", ".rar"]
                    .iter()
                    .any(|x| n.ends_with(x))
        })
        .collect();
    if let Some(a) = archives.first() {
        why += &format!(
            " The upload holds the archive {}, which is not unpacked: upload the files \
             themselves, or one zip of them on its own (Gradescope unpacks a zip uploaded \
             alone).",
            code(&shown(&a.rel))
        );
    }
    let files: Vec<String> = entries
        .iter()
        .filter(|e| !e.is_dir)
        .take(12)
        .map(|e| code(&shown(&e.rel)))
        .collect();
    if files.is_empty() {
        why += " Nothing was uploaded.";
    } else {
        let more = entries.iter().filter(|e| !e.is_dir).count() - files.len();
        why += &format!(
            " The upload holds {}{}.",
            files.join(", "),
            if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            }
        );
    }
    Err(why)
}

/// The last `n` bytes of a log, as text.
fn tail(bytes: &[u8], n: usize) -> String {
    let start = bytes.len().saturating_sub(n);
    let t = String::from_utf8_lossy(&bytes[start..]).replace("```", "'''");
    if start > 0 { format!("...{t}") } else { t }
}

/// Runs the student's renderer (or its build step): `args` in `cwd`, with stdin closed, output
/// kept in files of `logs`, and killed (with every process it started) after `timeout`.
/// Returns the elapsed time, or why it failed with the end of its error output.
fn run_student(
    args: &[String],
    cwd: &Path,
    logs: &Path,
    timeout: f64,
    what: &str,
) -> Result<Duration, String> {
    let mut prog = PathBuf::from(&args[0]);
    if prog.is_relative() && args[0].contains('/') {
        prog = cwd.join(prog);
    }
    let out = std::fs::File::create(logs.join("stdout.txt"));
    let err = std::fs::File::create(logs.join("stderr.txt"));
    let (Ok(out), Ok(err)) = (out, err) else {
        return Err(format!("{what}: cannot create its log files"));
    };
    let mut cmd = std::process::Command::new(&prog);
    cmd.args(&args[1..])
        .current_dir(cwd)
        .stdin(std::process::Stdio::null())
        .stdout(out)
        .stderr(err);
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        cmd.process_group(0);
    }
    let start = Instant::now();
    let mut child = cmd.spawn().map_err(|e| {
        format!(
            "{what} could not be started ({}): {e}",
            code(&args.join(" "))
        )
    })?;
    let limit = Duration::from_secs_f64(timeout);
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) if start.elapsed() >= limit => break None,
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => return Err(format!("{what}: cannot wait for it: {e}")),
        }
    };
    let kill_group = |pid: u32| {
        #[cfg(unix)]
        // SAFETY: kill(2) on the process group the child leads (created above); no memory is
        // touched.
        unsafe {
            libc::kill(-(pid as libc::pid_t), libc::SIGKILL);
        }
        #[cfg(not(unix))]
        let _ = pid;
    };
    let elapsed = start.elapsed();
    let log = std::fs::read(logs.join("stderr.txt")).unwrap_or_default();
    let log_md = if log.iter().all(u8::is_ascii_whitespace) {
        String::new()
    } else {
        format!(
            "\n\nIts error output ends:\n\n```\n{}\n```",
            tail(&log, RENDER_LOG_TAIL_BYTES)
        )
    };
    match status {
        None => {
            kill_group(child.id());
            let _ = child.kill();
            let _ = child.wait();
            Err(format!(
                "{what} did not finish within {timeout} s and was stopped.{log_md}"
            ))
        }
        Some(s) => {
            // Whatever it left running in the background goes too.
            kill_group(child.id());
            if s.success() {
                Ok(elapsed)
            } else {
                Err(format!(
                    "{what} failed ({}) after {:.2} s.{log_md}",
                    match s.code() {
                        Some(c) => format!("exit status {c}"),
                        None => "killed by a signal".to_string(),
                    },
                    elapsed.as_secs_f64()
                ))
            }
        }
    }
}

/// The command's arguments with `{scene}`, `{output}`, `{width}` and `{height}` filled in.
fn fill(args: &[String], scene: &Path, output: &Path, w: u32, h: u32) -> Vec<String> {
    args.iter()
        .map(|a| {
            a.replace("{scene}", &shown(scene))
                .replace("{output}", &shown(output))
                .replace("{width}", &w.to_string())
                .replace("{height}", &h.to_string())
        })
        .collect()
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Grades one task of the upload at `root` (its file found, or rendered by the student's
/// renderer into `work`). Never fails: a bad upload is a zero with the reason.
fn grade_one(
    p: &PreparedTask,
    render: Option<&RenderCommand>,
    root: &Path,
    entries: &[Entry],
    work: &Path,
    build_error: Option<&str>,
) -> (TaskOutcome, Option<Duration>) {
    let t = &p.task;
    let source = match &t.kind {
        TaskKind::Image { source, .. } => *source,
        _ => Source::Upload,
    };
    let (file, note, time) = match (source, render) {
        (Source::Render, Some(r)) => {
            if let Some(e) = build_error {
                return (TaskOutcome::failed(t, e.to_string()), None);
            }
            let (w, h) = match &p.prepared {
                Prepared::Image(rs, ..) => (rs.scene().camera.width, rs.scene().camera.height),
                _ => (0, 0),
            };
            let dir = work.join(super::html::url_segment(&t.name));
            if let Err(e) = std::fs::create_dir_all(&dir) {
                return (
                    TaskOutcome::failed(t, format!("cannot create a folder for the render: {e}")),
                    None,
                );
            }
            let out = dir.join(&t.file);
            let args = fill(&r.command, &absolute(&t.scene), &out, w, h);
            match run_student(&args, root, &dir, r.timeout, "Your renderer") {
                Ok(d) => (
                    out,
                    Some(format!(
                        "Rendered by your renderer ({}) in {:.2} s.",
                        code(&r.command.join(" ")),
                        d.as_secs_f64()
                    )),
                    Some(d),
                ),
                Err(e) => return (TaskOutcome::failed(t, e), None),
            }
        }
        _ => match locate(root, entries, &t.file) {
            Ok((f, note)) => (f, note, None),
            Err(why) => return (TaskOutcome::failed(t, why), None),
        },
    };
    let mut o = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        batch::grade_task(p, &file)
    }))
    .unwrap_or_else(|_| {
        TaskOutcome::failed(
            t,
            format!(
                "{}: internal error of the grader while grading it (please tell the course staff)",
                code(&t.file)
            ),
        )
    });
    // Messages name files as the student knows them: relative to the upload (or by the task's
    // file name for a render).
    let prefixes = [format!("{}/", shown(root)), format!("{}/", shown(work))];
    for pre in &prefixes {
        o.output = o.output.replace(pre.as_str(), "");
        o.error = o.error.map(|e| e.replace(pre.as_str(), ""));
    }
    if let Some(n) = note {
        o.output = format!("{n}\n\n{}", o.output);
    }
    (o, time)
}

/// Grades the upload at `submission` on the assignment at `assignment`.
pub fn grade(assignment: &Path, submission: &Path) -> Graded {
    let start = Instant::now();
    let prepared = std::panic::catch_unwind(|| batch::prepare(assignment)).unwrap_or_else(|_| {
        Err(batch::BatchError::Io {
            path: assignment.to_path_buf(),
            message: "internal error while preparing the assignment".into(),
        })
    });
    let (a, tasks) = match prepared {
        Ok(x) => x,
        Err(e) => return broken(&e.to_string(), start),
    };
    grade_prepared(&a, &tasks, submission, start)
}

/// The results of an assignment that cannot be used: a zero, the reason, no tests.
pub fn broken(reason: &str, start: Instant) -> Graded {
    let mut r = Results::zero(format!(
        "**The autograder could not grade this submission: its assignment is broken.** This is \
         not a problem with your submission; please tell the course staff.\n\n```\n{}\n```",
        reason.replace("```", "'''")
    ));
    r.execution_time = Some(start.elapsed().as_secs_f64());
    r.extra_data["error"] = Value::String(reason.to_string());
    Graded {
        results: r,
        verdict: Verdict::Broken,
        outcomes: Vec::new(),
    }
}

/// Grades the upload on prepared tasks (see [`grade`]).
pub fn grade_prepared(
    a: &Assignment,
    tasks: &[PreparedTask],
    submission: &Path,
    start: Instant,
) -> Graded {
    let root = absolute(submission);
    let (entries, truncated) = if root.is_dir() {
        inventory(&root)
    } else {
        (Vec::new(), false)
    };
    let work = match tempfile::tempdir() {
        Ok(d) => d,
        Err(e) => return broken(&format!("cannot create a temporary folder: {e}"), start),
    };
    // The renderer's build, once, when a task renders.
    let renders = tasks.iter().any(|p| {
        matches!(
            p.task.kind,
            TaskKind::Image {
                source: Source::Render,
                ..
            }
        )
    });
    let empty = !root.is_dir() || entries.iter().all(|e| e.is_dir);
    let mut build_error = None;
    if let (true, Some(r)) = (renders, &a.render) {
        if empty {
            build_error = Some("Nothing was uploaded: no renderer to run.".to_string());
        } else if let Some(b) = &r.build {
            let logs = work.path().join("build");
            let _ = std::fs::create_dir_all(&logs);
            if let Err(e) = run_student(b, &root, &logs, r.timeout, "The build of your renderer") {
                build_error = Some(e);
            }
        }
    }
    let mut outcomes = Vec::new();
    let mut times = Vec::new();
    for p in tasks {
        let (o, t) = grade_one(
            p,
            a.render.as_ref(),
            &root,
            &entries,
            work.path(),
            build_error.as_deref(),
        );
        outcomes.push(o);
        times.push(t);
    }
    let tests: Vec<Test> = outcomes.iter().map(TaskOutcome::gradescope).collect();
    let passed = outcomes.iter().all(|o| o.pass);
    let mut top = Vec::new();
    let visible: Vec<&TaskOutcome> = outcomes
        .iter()
        .filter(|o| o.visibility == Visibility::Visible)
        .collect();
    let failed: Vec<String> = visible
        .iter()
        .filter(|o| !o.pass)
        .map(|o| code(&o.task))
        .collect();
    if empty {
        top.push("**Nothing was uploaded**: every task scores 0.".to_string());
    }
    if failed.is_empty() {
        top.push(format!(
            "{} of {} visible tests passed.",
            visible.len(),
            visible.len()
        ));
    } else {
        top.push(format!(
            "Not passed: {} (each test below says why).",
            failed.join(", ")
        ));
    }
    let later = outcomes.len() - visible.len();
    if later > 0 {
        top.push(format!(
            "{later} more {} (a scene you have not seen, or a result shown later) will appear \
             after the due date or when the grades are published, or {} hidden.",
            if later == 1 { "test" } else { "tests" },
            if later == 1 { "is kept" } else { "are kept" }
        ));
    }
    if truncated {
        top.push(format!(
            "The upload holds more than {SUBMISSION_SEARCH_ENTRIES} files; only the first were \
             searched."
        ));
    }
    let mut results = Results::from_tests(tests, top.join("\n\n"));
    results.execution_time = Some(start.elapsed().as_secs_f64());
    results.extra_data = json!({
        "max_score": results.max_score,
        "assignment": a.name,
        "passed": passed,
        "tasks": outcomes.iter().map(|o| json!({
            "name": o.task, "kind": o.kind, "score": o.score, "max_score": o.max_score,
            "pass": o.pass, "error": o.error, "mistake": o.mistake,
        })).collect::<Vec<_>>(),
    });
    if a.leaderboard {
        results.leaderboard = leaderboard(&results, &outcomes, &times);
    }
    Graded {
        results,
        verdict: if passed {
            Verdict::Passed
        } else {
            Verdict::Failed
        },
        outcomes,
    }
}

/// Leaderboard columns: the score, each visible image task's mean absolute difference (smaller
/// first), and each rendered task's render time (smaller first).
fn leaderboard(
    results: &Results,
    outcomes: &[TaskOutcome],
    times: &[Option<Duration>],
) -> Vec<LeaderboardEntry> {
    let mut v = vec![LeaderboardEntry {
        name: "Score".into(),
        value: results.score,
        order: None,
    }];
    for (o, t) in outcomes.iter().zip(times) {
        if o.visibility != Visibility::Visible || o.kind != "image" {
            continue;
        }
        if let Some(m) = o.json["mean_abs_percent"]
            .as_f64()
            .filter(|m| m.is_finite())
        {
            v.push(LeaderboardEntry {
                name: format!("{}: mean error (%)", o.task),
                value: (m * 1e4).round() / 1e4,
                order: Some("asc"),
            });
        }
        if let Some(d) = t {
            v.push(LeaderboardEntry {
                name: format!("{}: render time (s)", o.task),
                value: (d.as_secs_f64() * 1e3).round() / 1e3,
                order: Some("asc"),
            });
        }
    }
    v
}
