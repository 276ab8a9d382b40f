//! `phong-oracle grade image` and `grade batch` end to end: exit codes (0 pass, 1 fail, 2 error),
//! `--json`, `--gradescope` (written even for an unreadable submission), `--html`, and errors
//! that name the file.

#[path = "grade_support/schema.rs"]
mod schema;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn class(p: &str) -> PathBuf {
    root().join("fixtures/class").join(p)
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!("{e}: {}", String::from_utf8_lossy(&o.stdout));
    })
}

const SPHERE: &str = "scenes/sphere_floor.toml";

#[test]
fn correct_image_passes_with_exit_0_and_no_diagnosis() {
    let o = run(&[
        "grade",
        "image",
        "--scene",
        s(&class(SPHERE)),
        s(&class("submissions/alice/sphere.png")),
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j = json(&o);
    assert_eq!(j["pass"], true);
    assert_eq!(j["score"], 1.0);
    assert_eq!(j["max_score"], 1.0);
    assert!(j["diagnosis"]["mistake"].is_null());
    assert!(j["diagnosis"]["explanation"].is_string());
}

#[test]
fn mistaken_image_fails_with_exit_1_and_writes_reports() {
    let dir = tempfile::tempdir().unwrap();
    let (gs, html) = (dir.path().join("results.json"), dir.path().join("r.html"));
    let o = run(&[
        "grade",
        "image",
        "--scene",
        s(&class(SPHERE)),
        s(&class("submissions/bob/sphere.png")),
        "--points",
        "10",
        "--json",
        "--gradescope",
        s(&gs),
        "--html",
        s(&html),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j = json(&o);
    assert_eq!(j["pass"], false);
    assert_eq!(j["score"], 0.0);
    assert_eq!(j["max_score"], 10.0);
    assert_eq!(j["diagnosis"]["mistake"], "lv_instead_of_rv");
    assert!(j["diagnosis"]["candidates"].as_array().unwrap().len() > 10);
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&gs).unwrap()).unwrap();
    schema::validate_results(&r, "grade image");
    assert_eq!(r["tests"][0]["status"], "failed");
    assert_eq!(r["extra_data"]["max_score"], 10.0);
    let page = std::fs::read_to_string(&html).unwrap();
    // Reference, submission, heat map and the diagnosed mistake's render, all embedded.
    assert_eq!(
        page.matches("src=\"data:image/png;base64,").count(),
        4,
        "{page}"
    );
    assert!(page.contains("lv_instead_of_rv"));
    // The human report says it too.
    let o = run(&[
        "grade",
        "image",
        "--scene",
        s(&class(SPHERE)),
        s(&class("submissions/bob/sphere.png")),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("FAIL") && out.contains("Diagnosis: lv_instead_of_rv"),
        "{out}"
    );
}

#[test]
fn unreadable_submissions_are_errors_naming_the_file_with_a_zero_for_gradescope() {
    let dir = tempfile::tempdir().unwrap();
    for (file, words) in [
        (
            "submissions/frank/sphere.png",
            &["frank/sphere.png", "missing"][..],
        ),
        (
            "submissions/heidi/sphere.png",
            &["heidi/sphere.png", "not a valid PNG"][..],
        ),
        ("submissions/grace/sphere.png", &["96 x 96", "64 x 64"][..]),
    ] {
        let gs = dir.path().join("results.json");
        let _ = std::fs::remove_file(&gs);
        let o = run(&[
            "grade",
            "image",
            "--scene",
            s(&class(SPHERE)),
            s(&class(file)),
            "--gradescope",
            s(&gs),
        ]);
        assert_eq!(o.status.code(), Some(2), "{file}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with("error: "), "{err}");
        for w in words {
            assert!(err.contains(w), "{file}: {w:?} not in {err}");
        }
        let r: Value = serde_json::from_str(&std::fs::read_to_string(&gs).unwrap()).unwrap();
        schema::validate_results(&r, file);
        assert_eq!(r["score"], 0.0, "{file}");
    }
    // A scene that does not load: exit 2, named.
    let o = run(&[
        "grade",
        "image",
        "--scene",
        "nope.toml",
        s(&class("submissions/alice/sphere.png")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.toml"));
    // An output folder that does not exist: exit 2 before any work, no file.
    let o = run(&[
        "grade",
        "image",
        "--scene",
        s(&class(SPHERE)),
        s(&class("submissions/alice/sphere.png")),
        "--html",
        "/nonexistent/dir/r.html",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn batch_runs_the_class_with_exit_0() {
    let out = tempfile::tempdir().unwrap();
    let o = run(&[
        "grade",
        "batch",
        s(&class("assignment.toml")),
        s(&class("submissions")),
        "--out",
        s(out.path()),
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j = json(&o);
    let students = j["students"].as_array().unwrap();
    assert_eq!(students.len(), 10);
    assert_eq!(j["ignored"][0], "README.txt");
    for f in [
        "gradebook.csv",
        "index.html",
        "alice/results.json",
        "heidi/report.html",
        "reference/sphere.png",
    ] {
        assert!(out.path().join(f).is_file(), "{f}");
    }
    // The human summary lists every student.
    let out2 = tempfile::tempdir().unwrap();
    let o = run(&[
        "grade",
        "batch",
        s(&class("assignment.toml")),
        s(&class("submissions")),
        "--out",
        s(out2.path()),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    for st in ["alice", "frank", "judy"] {
        assert!(text.contains(st), "{text}");
    }
}

#[test]
fn batch_with_a_bad_assignment_exits_2_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("bad.toml");
    std::fs::write(&a, "[[task]]\nname = \"x\"\nkind = \"image\"\nscene = \"s.toml\"\nfile = \"x.png\"\npoints = 1\nthreshold = 3\n").unwrap();
    let o = run(&[
        "grade",
        "batch",
        s(&a),
        s(&class("submissions")),
        "--out",
        s(&dir.path().join("out")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml:7") && err.contains("threshold"),
        "{err}"
    );
    let o = run(&[
        "grade",
        "batch",
        s(&class("assignment.toml")),
        "/nonexistent",
        "--out",
        s(&dir.path().join("out")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent"));
}

#[test]
fn help_documents_the_subcommands() {
    let o = run(&["grade", "--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for w in ["numbers", "image", "batch"] {
        assert!(text.contains(w), "{text}");
    }
    let o = run(&["grade", "image", "--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("--gradescope"));
}

#[test]
fn grade_bsp_exit_codes_and_json() {
    let scene = root().join("fixtures/scenes/bsp_exercise.toml");
    let ok = run(&[
        "grade",
        "bsp",
        s(&scene),
        "--eye",
        "8,6",
        "--order",
        "1 3b 4b 5b 0 2 5ff 3f 4f 5fb",
    ]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    let bad = run(&[
        "grade",
        "bsp",
        s(&scene),
        "--eye",
        "8,6",
        "--order",
        "1 3b 4b 5b 0 2 4f 5fb 3f 5ff",
        "--json",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    let j = json(&bad);
    for k in ["score", "max_score", "pass", "diagnosis"] {
        assert!(j.get(k).is_some(), "{k}: {j}");
    }
    assert_eq!(j["first_wrong"]["position"], 7);
    assert_eq!(j["first_wrong"]["node"], "3f");
    assert_eq!(j["first_wrong"]["eye_side"], "back");
    // A 3D eye for a 2D file, a bad number: exit 2.
    for eye in ["1,2,3", "1,x"] {
        let o = run(&["grade", "bsp", s(&scene), "--eye", eye, "--order", "0"]);
        assert_eq!(o.status.code(), Some(2), "{eye}");
    }
}

/// A correct PNG with an alpha of 0 everywhere (a student who never set alpha) passes with a
/// warning, and no message contradicts the numbers; `--coverage-in-alpha` fails it with the
/// reason.
#[test]
fn an_unset_alpha_channel_passes_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut img = image::open(class("submissions/alice/sphere.png"))
        .unwrap()
        .to_rgba8();
    for p in img.pixels_mut() {
        p.0[3] = 0;
    }
    let png = dir.path().join("sphere.png");
    img.save(&png).unwrap();
    let gs = dir.path().join("results.json");
    let scene = class(SPHERE);
    let args = [
        "grade",
        "image",
        "--scene",
        s(&scene),
        s(&png),
        "--gradescope",
        s(&gs),
    ];
    let o = run(&args);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.starts_with("PASS"), "{out}");
    assert!(out.contains("alpha channel is 0 at every pixel"), "{out}");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&gs).unwrap()).unwrap();
    assert_eq!(r["tests"][0]["status"], "passed");
    let o = run(&[&args[..], &["--coverage-in-alpha"]].concat());
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("nothing is covered"), "{out}");
    assert!(!out.contains("equals the correct render"), "{out}");
}

/// The options have the assignment file's names with hyphens; the old spellings still work, in
/// `grade image` and in `diff`.
#[test]
fn options_have_one_vocabulary_and_the_old_spellings_still_work() {
    let bob = class("submissions/bob/sphere.png");
    for spelling in [
        ["--fail-percent", "--hard-fail", "--allow-failures"],
        ["--failpercent", "--hardfail", "--allowfailures"],
    ] {
        let o = run(&[
            "grade",
            "image",
            "--scene",
            s(&class(SPHERE)),
            s(&bob),
            spelling[0],
            "100",
            spelling[1],
            "1",
            spelling[2],
            "3",
            "--json",
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{spelling:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let j = json(&o);
        assert_eq!(j["comparison"]["thresholds"]["allowfailures"], 3, "{j}");
    }
    let alice = class("submissions/alice/sphere.png");
    let o = run(&[
        "diff",
        s(&alice),
        s(&bob),
        "--fail-percent",
        "100",
        "--allow-failures",
        "2",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let help = String::from_utf8_lossy(&run(&["grade", "image", "--help"]).stdout).into_owned();
    for opt in [
        "--fail-percent",
        "--hard-fail",
        "--allow-failures",
        "--edge-tolerance",
        "--coverage-in-alpha",
        "failpercent",
    ] {
        assert!(help.contains(opt), "{opt} not in {help}");
    }
}
