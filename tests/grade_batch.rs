//! `grade batch` on the fixture class (`fixtures/class/`): Gradescope results that validate
//! against Gradescope's field names, a gradebook with every student, HTML reports whose every
//! image exists, diagnoses of the mistaken students, and a batch that goes on past missing,
//! wrongly sized and corrupt submissions.

mod grade_support;

use grade_support::class;
use phong_oracle::grade::batch;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn class_dir() -> PathBuf {
    root().join("fixtures/class")
}

/// Regenerates the committed fixture class (run on purpose only).
#[test]
#[ignore]
fn generate_class() {
    let dir = class_dir();
    let _ = std::fs::remove_dir_all(dir.join("submissions"));
    class::generate(&root(), &dir);
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn class_fixture_matches_its_generator() {
    let tmp = tempfile::tempdir().unwrap();
    class::generate(&root(), tmp.path());
    let want = files(tmp.path());
    let have: Vec<_> = files(&class_dir())
        .into_iter()
        .filter(|(p, _)| !p.starts_with("scenes"))
        .collect();
    let names = |v: &[(PathBuf, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&have),
        names(&want),
        "the committed class differs from the generator: run \
         `cargo test --test grade_batch -- --ignored generate_class`"
    );
    for ((p, a), (_, b)) in have.iter().zip(&want) {
        assert!(
            a == b,
            "{} differs from the generator's output",
            p.display()
        );
    }
    let students = std::fs::read_dir(class_dir().join("submissions"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().is_dir())
        .count();
    assert!(students >= 8, "{students}");
}

struct Graded {
    out: tempfile::TempDir,
    summary: batch::BatchSummary,
}

fn grade_class() -> Graded {
    let out = tempfile::tempdir().unwrap();
    let (a, tasks) = batch::prepare(&class_dir().join("assignment.toml")).unwrap();
    let summary = batch::run(
        &a,
        &tasks,
        &class_dir().join("submissions"),
        out.path(),
        false,
    )
    .unwrap();
    Graded { out, summary }
}

fn results(g: &Graded, student: &str) -> Value {
    let p = g.out.path().join(student).join("results.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn test_of<'a>(r: &'a Value, task: &str) -> &'a Value {
    r["tests"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == task)
        .unwrap_or_else(|| panic!("no test {task} in {r}"))
}

/// Gradescope's results.json: `gradescope/results.schema.json` (the documented fields only),
/// the totals, and the test's status against its score.
fn validate_gradescope(r: &Value, who: &str) {
    grade_support::schema::validate_results(r, who);
    assert!(!r["tests"].as_array().unwrap().is_empty(), "{who}");
    let max: f64 = r["tests"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["max_score"].as_f64().unwrap())
        .sum();
    assert_eq!(r["extra_data"]["max_score"].as_f64().unwrap(), max, "{who}");
}

#[test]
fn batch_grades_the_fixture_class() {
    let g = grade_class();
    let students: Vec<&str> = g
        .summary
        .students
        .iter()
        .map(|s| s.student.as_str())
        .collect();
    let folders: Vec<String> = {
        let mut v: Vec<String> = std::fs::read_dir(class_dir().join("submissions"))
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.path().is_dir())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    // Every student graded, the batch did not stop at frank, grace or heidi.
    assert_eq!(students, folders);
    assert_eq!(g.summary.ignored, vec!["README.txt"]);
    for s in &students {
        validate_gradescope(&results(&g, s), s);
    }

    // alice: everything right.
    let alice = results(&g, "alice");
    assert_eq!(alice["score"].as_f64(), Some(22.0), "{alice}");
    // bob: the L.V slip in the image and in his numbers.
    let bob = results(&g, "bob");
    let sphere = test_of(&bob, "sphere");
    assert_eq!(sphere["score"].as_f64(), Some(0.0));
    assert!(
        sphere["output"]
            .as_str()
            .unwrap()
            .contains("Diagnosis: lv_instead_of_rv"),
        "{sphere}"
    );
    let tut = test_of(&bob, "tutorial");
    assert!(
        tut["output"].as_str().unwrap().contains("lv_instead_of_rv"),
        "{tut}"
    );
    assert_eq!(
        tut["score"].as_f64(),
        Some(2.0),
        "ambient and diffuse right: {tut}"
    );
    // The other mistakes.
    for (who, task, mistake) in [
        ("carol", "sphere", "srgb_missing"),
        ("carol", "cube", "phong_instead_of_blinn"),
        ("dave", "sphere", "y_flipped"),
        ("dave", "cube", "flipped_normals"),
        ("erin", "sphere", "shading_flat"),
        ("erin", "cube", "shading_gouraud"),
        ("ivan", "cube", "light_vector_reversed"),
        ("judy", "cube", "lv_instead_of_rv+missing_ambient"),
    ] {
        let t = test_of(&results(&g, who), task).clone();
        let out = t["output"].as_str().unwrap();
        assert!(
            out.contains(&format!("Diagnosis: {mistake}.")),
            "{who} {task}: {out}"
        );
        assert_eq!(t["status"], "failed");
    }
    // ivan's noisy but correct sphere fails the strict default threshold, and noise is not
    // blamed on a mistake; judy's one-pixel edge differences pass.
    let ivan = test_of(&results(&g, "ivan"), "sphere").clone();
    assert!(
        ivan["output"]
            .as_str()
            .unwrap()
            .contains("Diagnosis: none."),
        "{ivan}"
    );
    assert_eq!(test_of(&results(&g, "judy"), "sphere")["status"], "passed");
    // erin handed in no answers: zero for that task, the rest graded.
    let erin = test_of(&results(&g, "erin"), "tutorial").clone();
    assert!(
        erin["output"].as_str().unwrap().contains("missing"),
        "{erin}"
    );

    // BSP orders: front to back, a valid painter's order that is not the tree's, unsplit names.
    for (who, words) in [
        ("bob", "drawn front to back"),
        ("carol", "valid painter's order"),
        ("heidi", "not fragments of the tree: 3 4 5"),
    ] {
        let t = test_of(&results(&g, who), "bsp").clone();
        assert_eq!(t["score"].as_f64(), Some(0.0), "{who}: {t}");
        assert!(t["output"].as_str().unwrap().contains(words), "{who}: {t}");
    }
    assert_eq!(test_of(&results(&g, "dave"), "bsp")["status"], "passed");

    // The bad submissions: zero with a clear message naming the file.
    for (who, task, words) in [
        ("frank", "sphere", &["sphere.png", "missing"][..]),
        ("grace", "sphere", &["is 64 x 64 pixels", "96 x 96"][..]),
        ("heidi", "sphere", &["sphere.png", "not a valid PNG"][..]),
        ("heidi", "cube", &["cube.png", "not a valid PNG"][..]),
        ("heidi", "tutorial", &["answers.toml:1"][..]),
    ] {
        let r = results(&g, who);
        let t = test_of(&r, task);
        assert_eq!(t["score"].as_f64(), Some(0.0), "{who} {task}");
        let out = t["output"].as_str().unwrap();
        for w in words {
            assert!(out.contains(w), "{who} {task}: {w:?} not in {out:?}");
        }
        assert!(r["output"].as_str().unwrap().contains(task), "{who}: {r}");
    }
    // ... and their other tasks are graded normally.
    assert_eq!(test_of(&results(&g, "frank"), "cube")["status"], "passed");
    assert_eq!(
        test_of(&results(&g, "grace"), "tutorial")["status"],
        "passed"
    );
}

#[test]
fn gradebook_has_every_student_and_task() {
    let g = grade_class();
    let csv = std::fs::read_to_string(g.out.path().join("gradebook.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("student,sphere,cube,tutorial,bsp,total,max_score,notes")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.splitn(8, ',').collect()).collect();
    assert_eq!(rows.len(), g.summary.students.len());
    for (row, s) in rows.iter().zip(&g.summary.students) {
        assert_eq!(row[0], s.student);
        assert_eq!(row[6], "22", "{row:?}");
        let parts: f64 = row[1..5].iter().map(|v| v.parse::<f64>().unwrap()).sum();
        assert_eq!(row[5].parse::<f64>().unwrap(), parts, "{row:?}");
    }
    let alice = rows.iter().find(|r| r[0] == "alice").unwrap();
    assert_eq!(alice[5], "22");
    let frank = rows.iter().find(|r| r[0] == "frank").unwrap();
    assert!(frank[7].contains("missing"), "{frank:?}");
}

/// Every `src="..."` and `href="..."` of a page that is not a data URI or an anchor.
fn links(html: &str) -> Vec<String> {
    let mut v = Vec::new();
    for attr in ["src=\"", "href=\""] {
        let mut rest = html;
        while let Some(i) = rest.find(attr) {
            rest = &rest[i + attr.len()..];
            let end = rest.find('"').unwrap();
            let url = &rest[..end];
            if !url.starts_with("data:") && !url.starts_with('#') {
                v.push(url.to_string());
            }
        }
    }
    v
}

#[test]
fn html_reports_link_only_existing_images_and_pages() {
    let g = grade_class();
    let index = std::fs::read_to_string(g.out.path().join("index.html")).unwrap();
    let pages = links(&index);
    assert_eq!(pages.len(), g.summary.students.len());
    for page in pages {
        let p = g.out.path().join(&page);
        let html = std::fs::read_to_string(&p).unwrap();
        let imgs: Vec<String> = links(&html)
            .into_iter()
            .filter(|l| l.ends_with(".png"))
            .collect();
        // Every student page shows the reference of both image tasks.
        assert!(
            imgs.iter()
                .filter(|l| l.starts_with("../reference/"))
                .count()
                == 2,
            "{page}"
        );
        for l in imgs {
            let f = p.parent().unwrap().join(&l);
            let img = image::open(&f).unwrap_or_else(|e| panic!("{page}: {l}: {e}"));
            assert!(img.width() > 0);
        }
    }
    // alice's page: reference, submission and heat map of both image tasks.
    let alice = std::fs::read_to_string(g.out.path().join("alice/report.html")).unwrap();
    assert_eq!(alice.matches("<img").count(), 6);
    // bob's page also shows the render of his diagnosed mistake.
    let bob = std::fs::read_to_string(g.out.path().join("bob/report.html")).unwrap();
    assert!(bob.contains("sphere.diagnosis.png") && bob.contains("lv_instead_of_rv"));
}

#[test]
fn a_bad_assignment_stops_the_batch_before_any_student() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.toml");
    // The class's assignment with absolute scene paths, so that only the planted fault is one.
    let text = class::ASSIGNMENT
        .replace(
            "\"../scenes/",
            &format!("\"{}/fixtures/scenes/", root().display()),
        )
        .replace("\"scenes/", &format!("\"{}/scenes/", class_dir().display()));
    std::fs::write(&a, &text).unwrap();
    assert!(batch::prepare(&a).is_ok());
    std::fs::write(&a, text.replace("points = 6", "points = 6\nweight = 2")).unwrap();
    let e = match batch::prepare(&a) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted an unknown key"),
    };
    assert!(e.contains("a.toml:") && e.contains("weight"), "{e}");
    // A scene that does not exist: named, with the assignment's folder.
    std::fs::write(&a, text.replace("scenes/cube_blinn.toml", "nope.toml")).unwrap();
    let e = match batch::prepare(&a) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted a missing scene"),
    };
    assert!(e.contains("nope.toml"), "{e}");
}

/// The reports open in headless Chromium and every image loads; a report with a deleted image
/// is caught. Needs chromium (`apt-get install -y chromium`) and a release build:
/// `cargo build --release && cargo test --test grade_batch -- --ignored chromium`.
#[test]
#[ignore]
fn html_report_opens_in_chromium_and_every_image_loads() {
    let g = grade_class();
    let script = root().join("scripts/check_report_chromium.sh");
    let run = || {
        std::process::Command::new("bash")
            .arg(&script)
            .arg(g.out.path())
            .output()
            .unwrap()
    };
    let o = run();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("PASS"), "{text}");
    assert!(g.out.path().join("screenshots/bob_report.png").is_file());
    // The deliberately broken report: one image gone.
    std::fs::remove_file(g.out.path().join("bob/sphere.heatmap.png")).unwrap();
    let o = run();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("BROKEN bob/report.html sphere.heatmap.png"),
        "{text}"
    );
}
