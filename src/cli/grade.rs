//! `phong-oracle grade numbers|image|bsp|batch`.

use super::{Outcome, args};
use anyhow::{Context, bail};
use glam::DVec3;
use phong_oracle::grade::gradescope::{Results, Test};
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
    }
}

fn numbers_cmd(a: NumbersArgs) -> anyhow::Result<Outcome> {
    let scene = scene::load_scene(&a.scene)?;
    let answers = Answers::load(&a.answers)?;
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
                let out = format!(
                    "given {:?}, expected {:?} (within {:?})",
                    c.given,
                    c.expected.map(|v| (v * 1e4).round() / 1e4),
                    c.tolerance.map(|v| (v * 1e4).round() / 1e4)
                );
                Test::new(c.field.name(), if c.correct { 1.0 } else { 0.0 }, 1.0, out)
            })
            .collect();
        let r = Results::from_tests(tests, g.diagnosis.explanation.clone());
        write_atomic(path, &serde_json::to_string_pretty(&r)?)?;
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
