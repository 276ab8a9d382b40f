//! `phong-oracle report [FIXTURES_DIR] [--out DIR] [--json]`: verify everything on the fixtures.

use super::Outcome;
use anyhow::Context;
use glam::DVec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use phong_oracle::bench::{self, BenchOptions};
use phong_oracle::grade::numbers::{self, Answers, Site};
use phong_oracle::reference::point;
use phong_oracle::report::html::{escape, img, img_png, page, table};
use phong_oracle::report::{Comparison, checks};
use phong_oracle::scene;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The fixtures folder (scenes/, reference/, mitsuba/, pyrender/, answers/); default: the
    /// fixtures shipped in this source tree.
    fixtures: Option<PathBuf>,
    /// Where to write report.html (and report.json).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    let fixtures = a
        .fixtures
        .clone()
        .unwrap_or_else(|| super::bench::root().join("fixtures"));
    if !fixtures.join("scenes").is_dir() {
        anyhow::bail!(
            "{}: no scenes/ folder: not a fixtures folder",
            fixtures.display()
        );
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(fixtures.join("scenes"))
        .with_context(|| format!("cannot list {}", fixtures.join("scenes").display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    let pb =
        ProgressBar::with_draw_target(Some(scenes.len() as u64 + 3), ProgressDrawTarget::stderr());
    pb.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({elapsed})").expect("template"),
    );

    // 1. Every scene against its committed reference and each peer.
    let mut comparisons: Vec<Comparison> = Vec::new();
    let mut renders = Vec::new();
    for path in &scenes {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("?")
            .to_string();
        pb.set_message(name.clone());
        pb.inc(1);
        let s = match scene::load(path) {
            Ok(scene::SceneFile::Scene(s)) => *s,
            Ok(scene::SceneFile::Segments(_)) => continue,
            Err(e) => {
                comparisons.push(failed(&name, "scene", &e.to_string()));
                continue;
            }
        };
        let ours = checks::reference(&s);
        comparisons.push(checks::fast(&name, &s, &ours));
        let expected = fixtures.join("reference").join(format!("{name}.exr"));
        if expected.is_file() {
            comparisons.push(checks::fixture(&name, &s, &ours, &expected));
        }
        match checks::mitsuba(&name, &s, &fixtures.join("mitsuba")) {
            Ok(Some(c)) => comparisons.push(c),
            Ok(None) => {}
            Err(e) => comparisons.push(failed(&name, "mitsuba", &format!("{e:#}"))),
        }
        match checks::pyrender(&name, &s, &fixtures.join("pyrender")) {
            Ok(cs) => comparisons.extend(cs),
            Err(e) => comparisons.push(failed(&name, "pyrender", &format!("{e:#}"))),
        }
        renders.push((name, ours));
    }

    // 2. What accuracy costs in time, on the default bench scenes.
    pb.set_message("accuracy and time");
    pb.inc(1);
    let opts = BenchOptions {
        flip: false,
        ..BenchOptions::quick(super::bench::root())
    };
    let mut rows = Vec::new();
    for p in bench::default_scenes(&fixtures) {
        if let Ok(s) = scene::load_scene(&p) {
            let name = p
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("?")
                .to_string();
            rows.extend(bench::bench_scene(&name, &s, &opts, |_| {})?);
        }
    }
    let plot_png = {
        let path = a.out.join("accuracy_time.png");
        bench::plot::write(&path, &rows)?;
        std::fs::read(&path).unwrap_or_default()
    };

    // 3. Hard cases stay numerically stable.
    pb.set_message("stability");
    let stability = phong_oracle::stability::all();
    for c in &stability {
        comparisons.push(Comparison {
            scene: c.name.clone(),
            kind: "stability".into(),
            pass: c.pass(),
            metric: format!("{} error/bound {:.2e}", c.renderer, c.worst_ratio),
            detail: if c.pass() {
                String::new()
            } else {
                c.detail.clone()
            },
            images: Vec::new(),
        });
    }

    // 4. Grading: the tutorial's numeric exercise, shipped answers.
    pb.set_message("grading");
    pb.inc(1);
    let grading = grade_answers(&fixtures);
    for (name, g) in &grading {
        if let Err(e) = g {
            comparisons.push(failed(name, "grading", e));
        }
    }
    // 5. A sample class: every student of fixtures/class graded (the full batch output, with
    // Gradescope files and per-student pages, goes to OUT/class).
    let class = grade_class(&fixtures, &a.out.join("class"));
    if let Err(e) = &class {
        comparisons.push(failed("class", "grading", e));
    }
    pb.finish_and_clear();

    // The page and the summary.
    let all_pass = comparisons.iter().all(|c| c.pass);
    let class_rows = class.as_ref().map(|c| c.as_slice()).unwrap_or(&[]);
    let html = build_page(
        &comparisons,
        &renders,
        &rows,
        &plot_png,
        &stability,
        &grading,
        class_rows,
        all_pass,
    );
    let html_path = a.out.join("report.html");
    super::grade::write_atomic(&html_path, &html)?;
    let json = serde_json::json!({
        "pass": all_pass,
        "comparisons": comparisons,
        "bench": rows,
        "stability": stability,
        "class": class_rows.iter().map(|r| serde_json::json!({"student": r.0, "task": r.1, "score": r.2, "max_score": r.3, "mistake": r.4, "output": r.5})).collect::<Vec<_>>(),
        "grading": grading.iter().map(|(n, g)| serde_json::json!({"name": n, "result": g.as_ref().ok()})).collect::<Vec<_>>(),
        "html": html_path,
    });
    super::grade::write_atomic(
        &a.out.join("report.json"),
        &serde_json::to_string_pretty(&json)?,
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        for c in &comparisons {
            println!("{}", c.line());
        }
        for (n, g) in &grading {
            if let Ok(g) = g {
                println!(
                    "ok   {n:<24} grading   score {}/{}, diagnosis {}",
                    g.score,
                    g.max_score,
                    g.diagnosis.mistake.as_deref().unwrap_or("none")
                );
            }
        }
        // One line per student: total, then each task's points and diagnosis.
        let mut students: Vec<&str> = class_rows.iter().map(|r| r.0.as_str()).collect();
        students.dedup();
        for st in students {
            let mine: Vec<&ClassRow> = class_rows.iter().filter(|r| r.0 == st).collect();
            let (got, max) = mine.iter().fold((0.0, 0.0), |(g, m), r| (g + r.2, m + r.3));
            let tasks: Vec<String> = mine
                .iter()
                .map(|r| format!("{} {}/{} {}", r.1, r.2, r.3, r.4.as_deref().unwrap_or("-")))
                .collect();
            println!("ok   {st:<24} class     {got}/{max}: {}", tasks.join(", "));
        }
        let failed = comparisons.iter().filter(|c| !c.pass).count();
        println!(
            "\n{} comparisons, {} failed. Page: {}",
            comparisons.len(),
            failed,
            html_path.display()
        );
    }
    Ok(if all_pass {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}

fn failed(scene: &str, kind: &str, why: &str) -> Comparison {
    Comparison {
        scene: scene.into(),
        kind: kind.into(),
        pass: false,
        metric: "error".into(),
        detail: why.into(),
        images: Vec::new(),
    }
}

type Graded = Vec<(String, Result<numbers::NumbersGrade, String>)>;

/// (student, task, score, max score, diagnosis, grader's output)
type ClassRow = (String, String, f64, f64, Option<String>, String);

/// Grades the shipped sample class: the batch (writing its own outputs under `out`), then each
/// student's tasks for the page.
fn grade_class(fixtures: &Path, out: &Path) -> Result<Vec<ClassRow>, String> {
    use phong_oracle::grade::batch;
    let assignment = fixtures.join("class/assignment.toml");
    let submissions = fixtures.join("class/submissions");
    let (a, tasks) = batch::prepare(&assignment).map_err(|e| e.to_string())?;
    batch::run(&a, &tasks, &submissions, out, false).map_err(|e| e.to_string())?;
    let mut students: Vec<PathBuf> = std::fs::read_dir(&submissions)
        .map_err(|e| format!("{}: {e}", submissions.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    students.sort();
    let mut rows = Vec::new();
    for s in students {
        let name = s
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        for p in &tasks {
            let o = batch::grade_task(p, &s.join(&p.task.file));
            rows.push((
                name.clone(),
                p.task.name.clone(),
                o.score,
                o.max_score,
                o.mistake.clone(),
                o.output.clone(),
            ));
        }
    }
    Ok(rows)
}

/// The tutorial's exercise graded for every shipped answer file.
fn grade_answers(fixtures: &Path) -> Graded {
    let mut out = Vec::new();
    let scene_path = fixtures.join("scenes/tutorial7.toml");
    let Ok(entries) = std::fs::read_dir(fixtures.join("answers")) else {
        return out;
    };
    let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    files.sort();
    for f in files
        .into_iter()
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
    {
        let name = f
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("?")
            .to_string();
        let r = (|| -> Result<numbers::NumbersGrade, String> {
            let s = scene::load_scene(&scene_path).map_err(|e| e.to_string())?;
            let answers = Answers::load(&f).map_err(|e| e.to_string())?;
            let p = DVec3::new(0.333, 1.0, 1.0);
            let sp = point::surface_at(&s, p)
                .map_err(|_| "the tutorial point is on no triangle".to_string())?;
            let site = Site {
                point: p,
                normal: sp.normal,
                surface: Some(sp),
                material: s.triangles[sp.triangle].material,
            };
            Ok(numbers::grade(&s, &site, &answers))
        })();
        out.push((name, r));
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn build_page(
    comparisons: &[Comparison],
    renders: &[(String, phong_oracle::image_io::Image)],
    rows: &[bench::Row],
    plot_png: &[u8],
    stability: &[phong_oracle::stability::Case],
    grading: &Graded,
    class: &[ClassRow],
    all_pass: bool,
) -> String {
    let mut body = String::new();
    let failed = comparisons.iter().filter(|c| !c.pass).count();
    body += &format!(
        "<p class=\"{}\">{} comparisons, {} failed.</p>",
        if all_pass { "pass" } else { "fail" },
        comparisons.len(),
        failed
    );
    body += "<h2>Comparisons</h2>";
    let crow: Vec<Vec<String>> = comparisons
        .iter()
        .map(|c| {
            vec![
                format!(
                    "<span class=\"{}\">{}</span>",
                    if c.pass { "pass" } else { "fail" },
                    if c.pass { "ok" } else { "FAIL" }
                ),
                escape(&c.scene),
                escape(&c.kind),
                escape(&c.metric),
                escape(&c.detail),
            ]
        })
        .collect();
    body += &table(
        &["verdict", "scene", "comparison", "metric", "where"],
        &crow,
    );
    body += "<h2>Scenes</h2>";
    for (name, ours) in renders {
        body += &format!("<div class=\"scene\"><h3>{}</h3>", escape(name));
        body += &img(ours, "reference (ours)", 2);
        for c in comparisons
            .iter()
            .filter(|c| c.scene.starts_with(name.as_str()))
        {
            for (cap, im) in &c.images {
                if cap == "reference" {
                    continue;
                }
                body += &img(im, &format!("{}: {cap}", c.scene), 2);
            }
        }
        body += "</div>";
    }
    body += "<h2>What accuracy costs in time</h2>";
    body += &img_png(
        plot_png,
        "mean error against time (log-log); the line is the Pareto front",
        1200,
    );
    let brow: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let f = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.2e}"));
            vec![
                escape(&r.scene),
                escape(&r.pipeline),
                format!("{:.2}", r.median_ms),
                f(r.mean),
                f(r.p99),
                f(r.max),
                if r.pareto { "*".into() } else { String::new() },
            ]
        })
        .collect();
    body += &table(
        &[
            "scene",
            "pipeline",
            "median ms",
            "mean",
            "p99",
            "max",
            "Pareto",
        ],
        &brow,
    );
    body += "<h2>Hard cases stay numerically stable</h2>";
    let srow: Vec<Vec<String>> = stability
        .iter()
        .map(|c| {
            vec![
                format!(
                    "<span class=\"{}\">{}</span>",
                    if c.pass() { "pass" } else { "fail" },
                    if c.pass() { "ok" } else { "FAIL" }
                ),
                escape(&c.renderer),
                escape(&c.name),
                escape(&c.expected),
                format!("{:.2e}", c.worst_ratio),
                escape(&c.detail),
            ]
        })
        .collect();
    body += &table(
        &[
            "verdict",
            "renderer",
            "case",
            "expected behaviour",
            "error / bound",
            "worst configuration",
        ],
        &srow,
    );
    body += "<h2>Grading</h2>";
    let grow: Vec<Vec<String>> = grading
        .iter()
        .map(|(n, g)| match g {
            Ok(g) => vec![
                escape(n),
                format!("{}/{}", g.score, g.max_score),
                escape(g.diagnosis.mistake.as_deref().unwrap_or("none")),
                escape(&g.diagnosis.explanation),
            ],
            Err(e) => vec![escape(n), "error".into(), String::new(), escape(e)],
        })
        .collect();
    body += &table(
        &["answers (tutorial 7)", "score", "diagnosis", "explanation"],
        &grow,
    );
    body += "<h3>The sample class (fixtures/class)</h3><p>Every student's tasks graded; the batch's \
             own pages, Gradescope files and gradebook are in the <code>class/</code> folder beside \
             this page.</p>";
    let krow: Vec<Vec<String>> = class
        .iter()
        .map(|r| {
            vec![
                escape(&r.0),
                escape(&r.1),
                format!("{}/{}", r.2, r.3),
                escape(r.4.as_deref().unwrap_or("none")),
                escape(&r.5.chars().take(300).collect::<String>()),
            ]
        })
        .collect();
    body += &table(
        &["student", "task", "score", "diagnosis", "grader's output"],
        &krow,
    );
    page("phong-oracle report", &body)
}
