//! The reports of a `check` run: text for the terminal, one JSON object, one self-contained HTML
//! page with the pictures of every distinct failure.

use super::runner::{Failure, PixelBreakdown, Summary};
use crate::report::html;
use serde_json::{Value, json};
use std::fmt::Write as _;

fn rgb(v: [f64; 3]) -> String {
    format!("{:.6} {:.6} {:.6}", v[0], v[1], v[2])
}

/// The breakdown as aligned text lines.
pub fn breakdown_text(b: &PixelBreakdown) -> String {
    let mut s = format!(
        "reference at pixel ({}, {}): triangle {} ({}), point ({:.4}, {:.4}, {:.4}), normal ({:.4}, {:.4}, {:.4})\n",
        b.x,
        b.y,
        b.triangle,
        b.note,
        b.point[0],
        b.point[1],
        b.point[2],
        b.normal[0],
        b.normal[1],
        b.normal[2]
    );
    let _ = writeln!(s, "  {:<22} {}", "ambient", rgb(b.ambient));
    for (i, l) in b.lights.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {:<22} {}   N.L {:.6}",
            format!("light {i} diffuse"),
            rgb(l.diffuse),
            l.n_dot_l
        );
        let _ = writeln!(
            s,
            "  {:<22} {}   specular base {:.6}",
            format!("light {i} specular"),
            rgb(l.specular),
            l.spec_base
        );
    }
    let _ = writeln!(s, "  {:<22} {}", "total", rgb(b.total));
    s
}

fn failure_text(i: usize, f: &Failure) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "failure {}: {}", i + 1, f.identity.describe());
    let n = f.cases.len();
    let _ = writeln!(
        s,
        "  {} case{} failed this way (first: {})",
        n,
        if n == 1 { "" } else { "s" },
        f.original_path.display()
    );
    if let (Some(sh), Some(_)) = (&f.shrunk, &f.minimal) {
        let _ = writeln!(
            s,
            "  shrunk in {} runs ({} simplifications{}) to {}",
            sh.steps,
            sh.kept,
            if sh.limited {
                ", stopped at the limit"
            } else {
                ""
            },
            f.scene_summary
        );
    } else {
        let _ = writeln!(s, "  scene: {}", f.scene_summary);
    }
    if !f.reproduced {
        let _ = writeln!(
            s,
            "  FLAKY: the re-run on this case gave \"{}\"",
            f.outcome.identity.describe()
        );
    }
    for line in f.outcome.message.lines() {
        let _ = writeln!(s, "  {line}");
    }
    if let Some(b) = &f.breakdown {
        for line in breakdown_text(b).lines() {
            let _ = writeln!(s, "  {line}");
        }
    }
    let _ = writeln!(s, "  files: {}", f.dir.display());
    let _ = writeln!(s, "  reproduce: {}", f.reproduce);
    s
}

/// The report for people.
pub fn text(sum: &Summary) -> String {
    let mut s = String::new();
    let p = &sum.plan;
    let _ = writeln!(
        s,
        "{} of {} cases passed (preset {}, profile {}, seed {}, renderer: {})",
        sum.passed,
        sum.cases,
        p.settings.preset.name(),
        p.profile.name,
        p.seed,
        p.settings.renderer.template
    );
    for (v, n) in &sum.per_verdict {
        if *v != super::Verdict::Pass {
            let _ = writeln!(s, "  {n} {}", v.name());
        }
    }
    for e in &sum.setup_errors {
        let _ = writeln!(s, "  setup error: {e}");
    }
    for (i, f) in sum.failures.iter().enumerate() {
        s.push('\n');
        s += &failure_text(i, f);
    }
    let t = &sum.timing;
    let n = sum.cases.max(1) as f64;
    let _ = writeln!(
        s,
        "\ntime per case: generate {:.1} ms, reference {:.1} ms, renderer {:.1} ms, compare {:.1} ms; {:.1} s in all ({} jobs)",
        1e3 * t.generate / n,
        1e3 * t.reference / n,
        1e3 * t.renderer / n,
        1e3 * t.compare / n,
        sum.wall.as_secs_f64(),
        p.jobs
    );
    let _ = writeln!(s, "report: {}", p.out.join("report.html").display());
    s
}

fn failure_json(f: &Failure) -> Value {
    json!({
        "identity": f.identity,
        "description": f.identity.describe(),
        "cases": f.cases,
        "first_case": f.original_path.display().to_string(),
        "minimal_scene": f.scene_path.display().to_string(),
        "minimal_json": f.scene_path.with_extension("json").display().to_string(),
        "scene": f.scene_summary,
        "shrink": f.shrunk,
        "reproduced": f.reproduced,
        "message": f.outcome.message,
        "judgement": f.outcome.judgement,
        "diagnosis": f.outcome.diagnosis,
        "breakdown": f.breakdown,
        "files": f.dir.display().to_string(),
        "reproduce": f.reproduce,
        "renderer_stderr": f.outcome.run.stderr_tail,
    })
}

/// The report for machines.
pub fn to_json(sum: &Summary) -> Value {
    let p = &sum.plan;
    let n = sum.cases.max(1) as f64;
    let t = &sum.timing;
    json!({
        "pass": sum.failures.is_empty() && sum.setup_errors.is_empty(),
        "cases": sum.cases,
        "passed": sum.passed,
        "failed": sum.cases - sum.passed,
        "verdicts": sum.per_verdict.iter().map(|(v, n)| (v.name().to_string(), json!(n))).collect::<serde_json::Map<String, Value>>(),
        "preset": p.settings.preset.name(),
        "profile": p.profile.name,
        "seed": p.seed,
        "renderer": p.settings.renderer.template,
        "format": p.settings.format.extension(),
        "failures": sum.failures.iter().map(failure_json).collect::<Vec<_>>(),
        "setup_errors": sum.setup_errors,
        "time_per_case_ms": {
            "generate": 1e3 * t.generate / n,
            "reference": 1e3 * t.reference / n,
            "renderer": 1e3 * t.renderer / n,
            "compare": 1e3 * t.compare / n,
        },
        "wall_seconds": sum.wall.as_secs_f64(),
        "jobs": p.jobs,
        "out": p.out.display().to_string(),
    })
}

/// The report page: a summary, then every distinct failure with the reference, the renderer's
/// image and the heat map side by side, the diagnosis, the breakdown and the command.
pub fn page(sum: &Summary) -> String {
    let p = &sum.plan;
    let mut body = format!(
        "<p class=\"{}\">{} of {} cases passed: preset <b>{}</b>, profile <b>{}</b>, seed {}.</p>\
         <p>Renderer: <code>{}</code></p>",
        if sum.failures.is_empty() {
            "pass"
        } else {
            "fail"
        },
        sum.passed,
        sum.cases,
        p.settings.preset.name(),
        html::escape(&p.profile.name),
        p.seed,
        html::escape(&p.settings.renderer.template)
    );
    let rows: Vec<Vec<String>> = sum
        .per_verdict
        .iter()
        .map(|(v, n)| vec![html::escape(v.name()), n.to_string()])
        .collect();
    body += &html::table(&["verdict", "cases"], &rows);
    for (i, f) in sum.failures.iter().enumerate() {
        body += &format!(
            "<div class=\"scene\"><h2 class=\"fail\">Failure {}: {}</h2>",
            i + 1,
            html::escape(&f.identity.describe())
        );
        let w = crate::grade::html::display_width(f.reference.width);
        body += &html::img(&f.reference, "reference", w / f.reference.width.max(1));
        if let Some(img) = &f.outcome.image {
            body += &html::img(img, "renderer", w / img.width.max(1));
            let opts = crate::compare::DiffOptions::default();
            if let Ok((map, scale)) = crate::compare::heatmap(&f.reference, img, &opts, None) {
                body += &html::img_png(
                    &html::png_bytes(&map),
                    &format!("|difference|, full scale {scale:.3e}"),
                    w,
                );
            }
        }
        body += &format!("<pre>{}</pre>", html::escape(&failure_text(i, f)));
        body += "</div>";
    }
    html::page("phong-oracle check", &body)
}
