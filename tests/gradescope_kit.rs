//! The Gradescope kit (`gradescope/`) end to end: a temporary folder laid out as Gradescope's
//! `/autograder/{source,submission,results}`, the kit's `run_autograder` executed with the built
//! binary (passed in `PHONG_ORACLE`, so nothing is built here), and results.json checked against
//! `gradescope/results.schema.json`, for a good upload, a wrong one, an empty one, a garbage one,
//! a broken assignment and a missing binary.

#[path = "grade_support/schema.rs"]
mod schema;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_phong-oracle");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), &dst).unwrap();
        }
    }
}

/// `/autograder` in a temporary folder: the kit's files in `source/` as the zip holds them, an
/// empty `submission/` and `results/`.
struct Autograder {
    dir: tempfile::TempDir,
}

impl Autograder {
    fn new() -> Autograder {
        let dir = tempfile::tempdir().unwrap();
        let ag = dir.path().join("autograder");
        let src = ag.join("source");
        std::fs::create_dir_all(&src).unwrap();
        for f in ["run_autograder", "setup.sh"] {
            std::fs::copy(root().join("gradescope").join(f), src.join(f)).unwrap();
        }
        copy_dir(
            &root().join("gradescope/assignment"),
            &src.join("assignment"),
        );
        std::fs::create_dir_all(ag.join("submission")).unwrap();
        std::fs::create_dir_all(ag.join("results")).unwrap();
        Autograder { dir }
    }

    fn ag(&self) -> PathBuf {
        self.dir.path().join("autograder")
    }

    fn submission(&self) -> PathBuf {
        self.ag().join("submission")
    }

    fn scene(&self, name: &str) -> PathBuf {
        self.ag().join("source/assignment").join(name)
    }

    fn run_with(&self, envs: &[(&str, &str)]) -> (Output, Value) {
        let mut c = Command::new("bash");
        c.arg(self.ag().join("source/run_autograder"))
            .current_dir(self.ag())
            .env("AUTOGRADER_ROOT", self.ag())
            .env("PHONG_ORACLE", BIN);
        for (k, v) in envs {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        let text =
            std::fs::read_to_string(self.ag().join("results/results.json")).unwrap_or_else(|e| {
                panic!(
                    "no results.json ({e}): {}\n{}",
                    String::from_utf8_lossy(&o.stdout),
                    String::from_utf8_lossy(&o.stderr)
                )
            });
        let r: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
        schema::validate_results(&r, "kit");
        (o, r)
    }

    fn run(&self) -> (Output, Value) {
        self.run_with(&[])
    }
}

fn render(scene: &Path, out: &Path, extra: &[&str]) {
    let o = Command::new(BIN)
        .args([
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A student renderer: the reference itself, through `$PHONG_ORACLE` (inherited from the
/// autograder's environment), with `extra` arguments.
fn renderer(dir: &Path, extra: &str) {
    std::fs::write(
        dir.join("render.sh"),
        format!("#!/bin/sh\nexec \"$PHONG_ORACLE\" render \"$1\" -o \"$2\" {extra}\n"),
    )
    .unwrap();
}

fn test_of<'a>(r: &'a Value, name: &str) -> &'a Value {
    r["tests"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("no test {name}: {r:#}"))
}

fn status_line(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_good_upload_gets_every_point() {
    let k = Autograder::new();
    let s = k.submission();
    render(&k.scene("scenes/cube.toml"), &s.join("cube.png"), &[]);
    std::fs::write(
        s.join("answers.toml"),
        "ambient = 0.07\ndiffuse = 0.444\nspecular = 0.128\ntotal = 0.642\n",
    )
    .unwrap();
    renderer(&s, "");
    let (o, r) = k.run();
    assert!(o.status.success(), "{}", status_line(&o));
    assert!(status_line(&o).contains("status 0"), "{}", status_line(&o));
    let tests = r["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 4, "{r:#}");
    for t in tests {
        assert_eq!(t["status"], "passed", "{t:#}");
    }
    assert_eq!(r["score"].as_f64(), Some(20.0), "{r:#}");
    assert_eq!(r["extra_data"]["max_score"].as_f64(), Some(20.0));
    // The hidden scene's test is there, with its visibility, and the summary does not give it
    // away.
    let hidden = test_of(&r, "hidden cube");
    assert_eq!(hidden["visibility"], "after_due_date");
    assert!(
        hidden["output"]
            .as_str()
            .unwrap()
            .contains("Rendered by your renderer")
    );
    assert!(
        !r["output"].as_str().unwrap().contains("hidden cube"),
        "{r:#}"
    );
    assert!(
        r["output"]
            .as_str()
            .unwrap()
            .contains("1 more test (a scene"),
        "{r:#}"
    );
    assert!(r["execution_time"].as_f64().unwrap() > 0.0);
    // The leaderboard: score first, then the visible image tasks' errors and render times.
    let lb = r["leaderboard"].as_array().unwrap();
    assert_eq!(lb[0]["name"], "Score");
    assert!(
        lb.iter()
            .any(|e| e["name"] == "cube (your renderer): render time (s)")
    );
    assert!(
        !lb.iter()
            .any(|e| e["name"].as_str().unwrap().contains("hidden"))
    );
    // Outputs are markdown, with the metrics under extra_data.
    let cube = test_of(&r, "cube");
    assert_eq!(cube["output_format"], "md");
    assert!(
        cube["extra_data"]["metrics"]["failed pixels"].is_string(),
        "{cube:#}"
    );
}

#[test]
fn a_wrong_upload_is_diagnosed_with_partial_credit() {
    let k = Autograder::new();
    let s = k.submission();
    // Gouraud where the scene asks for flat shading, in the upload and in the renderer; the
    // tutorial's printed answers (its L.V slip).
    render(
        &k.scene("scenes/cube.toml"),
        &s.join("cube.png"),
        &["--shading", "gouraud"],
    );
    std::fs::write(
        s.join("answers.toml"),
        "ambient = 0.07\ndiffuse = 0.444\nspecular = 0.224\ntotal = 0.738\n",
    )
    .unwrap();
    renderer(&s, "--shading gouraud");
    let (o, r) = k.run();
    assert!(o.status.success());
    assert!(status_line(&o).contains("status 1"), "{}", status_line(&o));
    let cube = test_of(&r, "cube");
    assert_eq!(cube["status"], "failed");
    let out = cube["output"].as_str().unwrap();
    assert!(out.contains("Diagnosis: shading_gouraud"), "{out}");
    assert!(
        out.contains("Scoring: all points within the thresholds; 50 % within"),
        "{out}"
    );
    let tut = test_of(&r, "tutorial");
    assert_eq!(tut["score"].as_f64(), Some(2.0), "{tut:#}");
    assert!(tut["output"].as_str().unwrap().contains("lv_instead_of_rv"));
    // The rendered visible cube: a score from the error, between 0 and all.
    let rc = test_of(&r, "cube (your renderer)");
    let sc = rc["score"].as_f64().unwrap();
    assert!(sc > 0.0 && sc < 2.0, "{rc:#}");
    assert!(
        rc["output"].as_str().unwrap().contains("max(0, 100 - 10 x"),
        "{rc:#}"
    );
    assert_eq!(test_of(&r, "hidden cube")["status"], "failed");
    assert!(r["score"].as_f64().unwrap() < 20.0);
}

#[test]
fn an_empty_upload_scores_zero_with_reasons() {
    let k = Autograder::new();
    let (o, r) = k.run();
    assert!(o.status.success());
    assert_eq!(r["score"].as_f64(), Some(0.0));
    assert!(
        r["output"]
            .as_str()
            .unwrap()
            .contains("Nothing was uploaded"),
        "{r:#}"
    );
    for t in r["tests"].as_array().unwrap() {
        assert_eq!(t["score"].as_f64(), Some(0.0));
        let out = t["output"].as_str().unwrap();
        assert!(
            out.contains("missing") || out.contains("Nothing was uploaded"),
            "{out}"
        );
    }
    // No submission folder at all: the same.
    std::fs::remove_dir_all(k.submission()).unwrap();
    let (_, r) = k.run();
    assert_eq!(r["score"].as_f64(), Some(0.0));
    assert_eq!(r["tests"].as_array().unwrap().len(), 4);
}

#[test]
fn a_garbage_upload_scores_zero_with_plain_reasons() {
    let k = Autograder::new();
    let s = k.submission();
    std::fs::write(s.join("cube.png"), "hello, this is not an image\n").unwrap();
    std::fs::create_dir_all(s.join("answers.toml")).unwrap();
    std::fs::write(
        s.join("render.sh"),
        "echo 'Segmentation fault' >&2\nexit 3\n",
    )
    .unwrap();
    std::fs::write(s.join("homework.zip"), b"PK\x03\x04junk").unwrap();
    let (o, r) = k.run();
    assert!(o.status.success());
    assert_eq!(r["score"].as_f64(), Some(0.0), "{r:#}");
    let out = |name: &str| test_of(&r, name)["output"].as_str().unwrap().to_string();
    assert!(
        out("cube").contains("is a text file, not a PNG image"),
        "{}",
        out("cube")
    );
    assert!(
        out("tutorial").contains("is a folder, not a file"),
        "{}",
        out("tutorial")
    );
    let rendered = out("cube (your renderer)");
    assert!(rendered.contains("exit status 3"), "{rendered}");
    assert!(rendered.contains("Segmentation fault"), "{rendered}");
    for t in r["tests"].as_array().unwrap() {
        let o = t["output"].as_str().unwrap();
        assert!(!o.contains("serde") && !o.contains("untagged"), "{o}");
    }

    // Wrong names, a zipped folder and a huge file.
    let k = Autograder::new();
    let s = k.submission();
    std::fs::create_dir_all(s.join("hw3")).unwrap();
    render(&k.scene("scenes/cube.toml"), &s.join("hw3/cube.png"), &[]);
    std::fs::write(s.join("Answers.TOML"), "ambient = 0.07\n").unwrap();
    let (_, r) = k.run();
    let cube = test_of(&r, "cube");
    assert_eq!(cube["status"], "passed", "{cube:#}");
    assert!(cube["output"].as_str().unwrap().contains("hw3/cube.png"));
    let tut = test_of(&r, "tutorial")["output"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(tut.contains("in another case"), "{tut}");
    // A zip inside the upload is not unpacked: said so.
    let z = Autograder::new();
    std::fs::write(z.submission().join("submission.zip"), b"PK\x03\x04junk").unwrap();
    let (_, zr) = z.run();
    let out = test_of(&zr, "cube")["output"].as_str().unwrap().to_string();
    assert!(
        out.contains("`submission.zip`, which is not unpacked"),
        "{out}"
    );
    let f = std::fs::File::create(s.join("hw3/cube.png")).unwrap();
    f.set_len(3 << 30).unwrap(); // sparse: 3 GB that take no disk
    let (_, r) = k.run();
    let out = test_of(&r, "cube")["output"].as_str().unwrap().to_string();
    assert!(
        out.contains("larger than any PNG of 96 x 96 pixels"),
        "{out}"
    );
}

#[test]
fn a_broken_assignment_or_a_missing_binary_still_writes_results() {
    let k = Autograder::new();
    let a = k.ag().join("source/assignment/assignment.toml");
    let text = std::fs::read_to_string(&a).unwrap();
    std::fs::write(&a, text.replace("points = 6", "points = \"six\"")).unwrap();
    let (o, r) = k.run();
    assert!(status_line(&o).contains("status 2"), "{}", status_line(&o));
    assert_eq!(r["score"].as_f64(), Some(0.0));
    assert!(r["tests"].as_array().unwrap().is_empty());
    let out = r["output"].as_str().unwrap();
    assert!(out.contains("assignment is broken"), "{out}");
    assert!(
        out.contains("assignment.toml:") && out.contains("points"),
        "{out}"
    );
    assert!(out.contains("expected a number, found"), "{out}");

    let k = Autograder::new();
    let (o, r) = k.run_with(&[("PHONG_ORACLE", "/nonexistent/phong-oracle")]);
    assert!(o.status.success());
    assert!(
        r["output"].as_str().unwrap().contains("failed to run"),
        "{r:#}"
    );
}

/// setup.sh installs a prebuilt binary placed beside it (the path that needs no network), to
/// the folder `PHONG_ORACLE_BIN_DIR` names; without a binary or a source tree it fails loudly.
#[test]
fn setup_installs_a_prebuilt_binary() {
    let k = Autograder::new();
    let src = k.ag().join("source");
    let bin_dir = k.dir.path().join("bin");
    let setup = |dir: &Path| {
        Command::new("bash")
            .arg(src.join("setup.sh"))
            .env("PHONG_ORACLE_BIN_DIR", dir)
            .env("PHONG_ORACLE_CRATE", k.dir.path().join("no-such-crate"))
            .output()
            .unwrap()
    };
    let o = setup(&bin_dir);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("neither a prebuilt"));
    std::fs::copy(BIN, src.join("phong-oracle")).unwrap();
    let o = setup(&bin_dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = Command::new(bin_dir.join("phong-oracle"))
        .arg("--version")
        .output()
        .unwrap();
    assert!(v.status.success());
}
