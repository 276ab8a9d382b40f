//! `phong-oracle grade numbers|image|bsp|batch|submission`.
//!
//! Option names are the assignment file's keys with hyphens (`--fail-percent` for
//! `fail_percent`); the older spellings (`--failpercent`, `--hardfail`, `--allowfailures`) stay
//! as aliases. `docs/grading.md` lists every option with its default.

use super::{Outcome, args};
use anyhow::{Context, bail};
use glam::DVec3;
use phong_oracle::grade::batch;
use phong_oracle::grade::bsp::BspExercise;
use phong_oracle::grade::gradescope::{Results, Test};
use phong_oracle::grade::html;
use phong_oracle::grade::image::ImageThresholds;
use phong_oracle::grade::numbers::{self, Answers, Site};
use phong_oracle::reference::point;
use phong_oracle::scene;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Grade numeric answers (ambient, diffuse, specular, total) at a point, with a diagnosis.
    Numbers(NumbersArgs),
    /// Grade a rendered image against the reference, with a diagnosis from the mistake catalogue.
    Image(ImageArgs),
    /// Grade a back-to-front BSP order for an eye against the tree's DrawTree traversal.
    Bsp(BspArgs),
    /// Grade a whole class: an assignment file and one folder per student.
    Batch(BatchArgs),
    /// Grade one student's upload (Gradescope's layout) on an assignment: always writes
    /// results.json; exit 0 all passed, 1 something failed, 2 the assignment is broken.
    Submission(SubmissionArgs),
}

#[derive(clap::Args)]
struct SubmissionArgs {
    /// The assignment file (TOML: tasks with scene, kind, file, points, visibility, credit).
    assignment: PathBuf,
    /// The student's upload (Gradescope: /autograder/submission).
    submission: PathBuf,
    /// Where results.json goes (Gradescope: /autograder/results/results.json); its folder is
    /// created if missing.
    #[arg(long, value_name = "results.json")]
    gradescope: PathBuf,
    /// Also write a self-contained HTML report here.
    #[arg(long)]
    html: Option<PathBuf>,
    /// Print results.json on stdout too.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct BspArgs {
    /// The exercise: a 2D segment file (eye X,Y) or a 3D scene (eye X,Y,Z).
    scene: PathBuf,
    /// The eye position.
    #[arg(long, allow_hyphen_values = true)]
    eye: String,
    /// The student's order, back to front: fragment names separated by spaces or commas
    /// ("1 3b 4b 5b 0 2 5ff 3f 4f 5fb").
    #[arg(long, allow_hyphen_values = true)]
    order: String,
    #[arg(long)]
    json: bool,
    /// Also write a Gradescope results.json here.
    #[arg(long)]
    gradescope: Option<PathBuf>,
    /// Also write an HTML report here.
    #[arg(long)]
    html: Option<PathBuf>,
}

#[derive(clap::Args)]
struct ImageArgs {
    /// The exercise's scene.
    #[arg(long)]
    scene: PathBuf,
    /// The student's image (PNG, decoded with --encoding).
    submission: PathBuf,
    /// How the PNG is decoded [default: the scene's `[render] encoding`].
    #[arg(long, value_enum)]
    encoding: Option<super::diff::EncodingArg>,
    /// Per-pixel failure threshold on the largest channel error, linear [default: a correct f32
    /// renderer's rounding: 1.98e-3 for linear PNGs, 4.47e-3 for sRGB].
    #[arg(long)]
    fail: Option<f64>,
    /// Percent of pixels allowed to fail.
    #[arg(long = "fail-percent", visible_alias = "failpercent", default_value_t = ImageThresholds::default().fail_percent)]
    fail_percent: f64,
    /// Any pixel error above this fails the image [default: no limit].
    #[arg(long = "hard-fail", visible_alias = "hardfail")]
    hard_fail: Option<f64>,
    /// Number of failed pixels always allowed.
    #[arg(long = "allow-failures", visible_alias = "allowfailures", default_value_t = ImageThresholds::default().allow_failures)]
    allow_failures: usize,
    /// Edge tolerance radius in pixels (0 = strict).
    #[arg(long, default_value_t = ImageThresholds::default().edge_tolerance)]
    edge_tolerance: u32,
    /// Grade the submission's alpha as coverage (by default alpha is ignored).
    #[arg(long)]
    coverage_in_alpha: bool,
    /// Points of the task (the score is all of them on a pass, none on a fail).
    #[arg(long, default_value_t = 1.0)]
    points: f64,
    #[arg(long)]
    json: bool,
    /// Also write a Gradescope results.json here (also when the submission cannot be read).
    #[arg(long)]
    gradescope: Option<PathBuf>,
    /// Also write a self-contained HTML report here (images embedded).
    #[arg(long)]
    html: Option<PathBuf>,
    /// Also write the difference heat map (sRGB PNG) here.
    #[arg(long)]
    heatmap: Option<PathBuf>,
}

#[derive(clap::Args)]
struct BatchArgs {
    /// The assignment file (TOML: tasks with scene, kind, file, points, thresholds).
    assignment: PathBuf,
    /// One folder per student, each holding the files the tasks name.
    submissions: PathBuf,
    /// Where results.json per student, gradebook.csv and the HTML reports go (created).
    #[arg(long)]
    out: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct NumbersArgs {
    /// The exercise's scene.
    #[arg(long)]
    scene: PathBuf,
    /// The point the exercise asks about (must lie on a triangle of the scene).
    #[arg(long, value_parser = args::vec3, allow_hyphen_values = true)]
    point: DVec3,
    /// The student's answers: `ambient = 0.07`, `total = [0.369, 0, 0]`, ... (any subset).
    answers: PathBuf,
    #[arg(long)]
    json: bool,
    /// Also write a Gradescope results.json here.
    #[arg(long)]
    gradescope: Option<PathBuf>,
    /// Also write an HTML report here.
    #[arg(long)]
    html: Option<PathBuf>,
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    match a.what {
        What::Numbers(n) => numbers_cmd(n),
        What::Image(i) => image_cmd(i),
        What::Bsp(b) => bsp_cmd(b),
        What::Batch(b) => batch_cmd(b),
        What::Submission(s) => submission_cmd(s),
    }
}

fn numbers_cmd(a: NumbersArgs) -> anyhow::Result<Outcome> {
    let scene = scene::load_scene(&a.scene)?;
    let answers = match Answers::load(&a.answers) {
        Ok(x) => x,
        Err(e) => {
            // The student's file is at fault: Gradescope still gets a zero with the reason.
            if let Some(path) = &a.gradescope {
                let t = Test::new("numbers", 0.0, 1.0, format!("0/1 points: {e}"));
                let r = Results::from_tests(vec![t], e.to_string());
                write_atomic(path, &r.to_json_pretty())?;
            }
            bail!("{e}");
        }
    };
    let Ok(s) = point::surface_at(&scene, a.point) else {
        bail!(
            "{}: point {:?} lies on no triangle of the scene",
            a.scene.display(),
            a.point.to_array()
        );
    };
    let site = Site {
        point: a.point,
        normal: s.normal,
        surface: Some(s),
        material: scene.triangles[s.triangle].material,
    };
    let g = numbers::grade(&scene, &site, &answers);
    let json = serde_json::to_value(&g).context("JSON")?;
    if let Some(path) = &a.gradescope {
        let tests = g
            .checks
            .iter()
            .map(|c| {
                let f = |v: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2]);
                let out = format!(
                    "given {}, expected {} (within {}): {}",
                    f(c.given),
                    f(c.expected),
                    f(c.tolerance),
                    if c.correct { "correct" } else { "wrong" }
                );
                Test::new(c.field.name(), if c.correct { 1.0 } else { 0.0 }, 1.0, out)
            })
            .collect();
        let r = Results::from_tests(tests, g.diagnosis.explanation.clone());
        write_atomic(path, &r.to_json_pretty())?;
    }
    if let Some(path) = &a.html {
        write_atomic(path, &numbers_html(&a, &g))?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        println!(
            "{:<10}{:>28}{:>28}{:>10}",
            "answer", "given", "expected", ""
        );
        for c in &g.checks {
            let f = |v: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2]);
            let mark = if c.correct { "ok" } else { "WRONG" };
            println!(
                "{:<10}{:>28}{:>28}{:>10}",
                c.field.name(),
                f(c.given),
                f(c.expected),
                mark
            );
        }
        println!(
            "\nscore {}/{}: {}",
            g.score,
            g.max_score,
            if g.pass { "pass" } else { "fail" }
        );
        match &g.diagnosis.mistake {
            Some(m) => println!("diagnosis: {m}: {}", g.diagnosis.explanation),
            None if !g.pass => println!("diagnosis: none. {}", g.diagnosis.explanation),
            None => {}
        }
    }
    Ok(if g.pass { Outcome::Pass } else { Outcome::Fail })
}

/// Writes text through a temporary file and a rename, so no partial file is left behind.
pub(crate) fn write_atomic(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .with_context(|| format!("cannot write {}", path.display()))?;
    std::io::Write::write_all(&mut tmp, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    phong_oracle::image_io::readable_by_all(tmp.path());
    tmp.persist(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

fn numbers_html(a: &NumbersArgs, g: &numbers::NumbersGrade) -> String {
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut rows = String::new();
    for c in &g.checks {
        rows += &format!(
            "<tr class=\"{}\"><td>{}</td><td>{:?}</td><td>{:?}</td><td>{:?}</td><td>{}</td></tr>\n",
            if c.correct { "ok" } else { "bad" },
            c.field.name(),
            c.given,
            c.expected.map(|v| (v * 1e6).round() / 1e6),
            c.tolerance.map(|v| (v * 1e6).round() / 1e6),
            if c.correct { "correct" } else { "wrong" }
        );
    }
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>phong-oracle: {answers}</title>\
         <style>body{{font-family:sans-serif}} td,th{{padding:4px 10px}} .bad{{background:#fdd}} .ok{{background:#dfd}}</style></head>\
         <body><h1>Numeric answers: {answers}</h1><p>Scene {scene}, point {point:?}</p>\
         <table><tr><th>answer</th><th>given</th><th>expected</th><th>tolerance</th><th></th></tr>{rows}</table>\
         <p><b>Score {score}/{max}</b> ({verdict})</p><p>Diagnosis: <b>{mistake}</b>. {expl}</p></body></html>",
        answers = esc(&a.answers.display().to_string()),
        scene = esc(&a.scene.display().to_string()),
        point = a.point.to_array(),
        score = g.score,
        max = g.max_score,
        verdict = if g.pass { "pass" } else { "fail" },
        mistake = esc(g.diagnosis.mistake.as_deref().unwrap_or("none")),
        expl = esc(&g.diagnosis.explanation),
    )
}

fn image_cmd(a: ImageArgs) -> anyhow::Result<Outcome> {
    let thresholds = ImageThresholds {
        fail: a.fail,
        fail_percent: a.fail_percent,
        hard_fail: a.hard_fail.unwrap_or(f64::INFINITY),
        allow_failures: a.allow_failures,
        edge_tolerance: a.edge_tolerance,
        coverage_in_alpha: a.coverage_in_alpha,
    };
    if !(a.points.is_finite() && a.points >= 0.0) {
        bail!("--points {} must be a finite number >= 0", a.points);
    }
    // Check the output paths' folders first, so a bad command fails before any work.
    for p in [&a.gradescope, &a.html, &a.heatmap].into_iter().flatten() {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty());
        if let Some(d) = dir
            && !d.is_dir()
        {
            bail!("{}: the folder {} does not exist", p.display(), d.display());
        }
    }
    if let Some(h) = &a.heatmap {
        phong_oracle::image_io::Format::of(h)?;
    }
    let scene = scene::load_scene(&a.scene)?;
    let task = batch::image_task(
        "image",
        scene,
        a.encoding.map(Into::into),
        thresholds,
        a.points,
        &a.submission,
    );
    // Rendering every catalogue mistake takes a while for large images: a spinner on stderr
    // after a second (hidden when stderr is not a terminal or with --json).
    let spinner = if std::io::IsTerminal::is_terminal(&std::io::stderr()) && !a.json {
        indicatif::ProgressBar::new_spinner()
    } else {
        indicatif::ProgressBar::hidden()
    };
    spinner.set_message("rendering the reference and every catalogue mistake");
    let start = std::time::Instant::now();
    let o = std::thread::scope(|sc| {
        let job = sc.spawn(|| batch::grade_task(&task, &a.submission));
        while !job.is_finished() {
            if start.elapsed() > std::time::Duration::from_secs(1) {
                spinner.tick();
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        job.join()
    })
    .map_err(|_| anyhow::anyhow!("internal error while grading {}", a.submission.display()))?;
    spinner.finish_and_clear();
    if let Some(path) = &a.gradescope {
        let r = Results::from_tests(vec![o.gradescope()], o.error.clone().unwrap_or_default());
        write_atomic(path, &r.to_json_pretty())?;
    }
    if let Some(e) = &o.error {
        bail!("{e}");
    }
    if let Some(path) = &a.html {
        let title = format!("{}: {}", a.submission.display(), a.scene.display());
        let page = html::student_page(&title, &[o.view(batch::inline_figures(&task, &o))], None);
        write_atomic(path, &page)?;
    }
    if let (Some(path), Some((map, _))) = (&a.heatmap, &o.images.heatmap) {
        phong_oracle::compare::heatmap::write(path, map)?;
    }
    if a.json {
        let mut j = o.json.clone();
        j["submission"] = a.submission.display().to_string().into();
        j["scene"] = a.scene.display().to_string().into();
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!("{}", o.output);
    }
    Ok(if o.pass { Outcome::Pass } else { Outcome::Fail })
}

fn batch_cmd(a: BatchArgs) -> anyhow::Result<Outcome> {
    if !a.submissions.is_dir() {
        bail!(
            "{}: not a folder of student folders",
            a.submissions.display()
        );
    }
    let (assignment, tasks) = batch::prepare(&a.assignment)?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create the output folder {}", a.out.display()))?;
    let summary = batch::run(&assignment, &tasks, &a.submissions, &a.out, !a.json)?;
    if a.json {
        let students: Vec<serde_json::Value> = summary
            .students
            .iter()
            .map(|s| {
                serde_json::json!({
                    "student": s.student, "score": s.score, "max_score": s.max_score,
                    "pass": s.tasks.iter().all(|t| t.1), "notes": s.notes,
                })
            })
            .collect();
        let j = serde_json::json!({
            "assignment": assignment.name,
            "students": students,
            "ignored": summary.ignored,
            "out": a.out.display().to_string(),
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "{}: {} students graded on {} tasks -> {}",
            assignment.name,
            summary.students.len(),
            tasks.len(),
            a.out.display()
        );
        for s in &summary.students {
            println!(
                "  {:<20} {:>7} / {:<7} {}",
                s.student,
                (s.score * 100.0).round() / 100.0,
                (s.max_score * 100.0).round() / 100.0,
                s.notes.join("; ")
            );
        }
        if !summary.ignored.is_empty() {
            println!("  (ignored, not folders: {})", summary.ignored.join(", "));
        }
        println!(
            "  gradebook {}, reports {}",
            a.out.join("gradebook.csv").display(),
            a.out.join("index.html").display()
        );
    }
    // The batch itself succeeded: every student has results, whatever their grades.
    Ok(Outcome::Pass)
}

fn bsp_cmd(a: BspArgs) -> anyhow::Result<Outcome> {
    let eye: Vec<f64> = a
        .eye
        .split(',')
        .map(|p| match p.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(anyhow::anyhow!(
                "--eye: \"{}\" is not a finite number",
                p.trim()
            )),
        })
        .collect::<anyhow::Result<_>>()?;
    let ex = BspExercise::load(&a.scene, &eye)?;
    let g = ex.grade(&a.order);
    let output = format!(
        "given:    {}\nexpected: {}\n{}",
        g.given.join(" "),
        g.expected.join(" "),
        g.explanation
    );
    if let Some(path) = &a.gradescope {
        let r = Results::from_tests(vec![Test::new("bsp", g.score, g.max_score, &output)], "");
        write_atomic(path, &r.to_json_pretty())?;
    }
    if let Some(path) = &a.html {
        let view = html::TaskView {
            name: "bsp".into(),
            kind: "bsp".into(),
            score: g.score,
            max_score: g.max_score,
            pass: g.pass,
            output: output.clone(),
            metrics: vec![
                ("eye".into(), a.eye.clone()),
                ("verdict".into(), format!("{:?}", g.verdict)),
            ],
            mistake: g.diagnosis.mistake.clone(),
            figures: Vec::new(),
            candidates: Vec::new(),
        };
        let title = format!("BSP order: {}", a.scene.display());
        write_atomic(path, &html::student_page(&title, &[view], None))?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&g)?);
    } else {
        println!("{}\n{}", if g.pass { "PASS" } else { "FAIL" }, output);
    }
    Ok(if g.pass { Outcome::Pass } else { Outcome::Fail })
}

fn submission_cmd(a: SubmissionArgs) -> anyhow::Result<Outcome> {
    use phong_oracle::grade::submission::{self, Verdict};
    // results.json must be writable whatever happens next: its folder first.
    if let Some(d) = a.gradescope.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d)
            .with_context(|| format!("cannot create the folder {}", d.display()))?;
    }
    let g = submission::grade(&a.assignment, &a.submission);
    let text = g.results.to_json_pretty();
    write_atomic(&a.gradescope, &text)?;
    if let Some(path) = &a.html
        && g.verdict != Verdict::Broken
    {
        let views: Vec<html::TaskView> = g.outcomes.iter().map(|o| o.view(Vec::new())).collect();
        let title = format!(
            "{}: {}",
            g.results.extra_data["assignment"]
                .as_str()
                .unwrap_or("assignment"),
            a.submission.display()
        );
        write_atomic(path, &html::student_page(&title, &views, None))?;
    }
    if a.json {
        println!("{text}");
    } else {
        println!(
            "{} / {} points -> {}",
            (g.results.score * 1e4).round() / 1e4,
            (g.results.max_score * 1e4).round() / 1e4,
            a.gradescope.display()
        );
        for o in &g.outcomes {
            let verdict = if o.pass { "pass" } else { "FAIL" };
            let why = match (&o.error, &o.mistake) {
                (Some(e), _) => e.lines().next().unwrap_or("").to_string(),
                (None, Some(m)) => format!("diagnosis: {m}"),
                (None, None) => String::new(),
            };
            println!(
                "  {:<20} {:>7} / {:<7} {verdict} {why}",
                o.task,
                (o.score * 1e4).round() / 1e4,
                (o.max_score * 1e4).round() / 1e4,
            );
        }
    }
    match g.verdict {
        Verdict::Passed => Ok(Outcome::Pass),
        Verdict::Failed => Ok(Outcome::Fail),
        Verdict::Broken => bail!(
            "the assignment cannot be used (results.json says why): {}",
            g.results.extra_data["error"].as_str().unwrap_or("")
        ),
    }
}
