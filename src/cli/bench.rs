//! `phong-oracle bench [SCENE ...] [--quick] [--json] [--plot OUT.png] [--csv OUT.csv]`.

use super::Outcome;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use phong_oracle::bench::{self, BenchOptions, Row};
use phong_oracle::scene;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scene files to measure (default: the fixture scenes, plus with the full run the generated
    /// 81,920- and 5,120-triangle icospheres at 1024 x 1024).
    scenes: Vec<PathBuf>,
    /// Seconds, not minutes: fixture scenes only, truth at 16 spp, 3 runs, no peers.
    #[arg(long)]
    quick: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Write the error-against-time plot (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the rows as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Skip FLIP (about 1 s per megapixel comparison).
    #[arg(long)]
    no_flip: bool,
}

pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    let root = root();
    let mut opts = if a.quick {
        BenchOptions::quick(root.clone())
    } else {
        BenchOptions::full(root.clone())
    };
    opts.flip = !a.no_flip;
    let tmp = tempfile::tempdir().context("temporary folder for generated scenes")?;
    let mut paths: Vec<PathBuf> = if a.scenes.is_empty() {
        bench::default_scenes(&root.join("fixtures"))
    } else {
        a.scenes.clone()
    };
    if a.scenes.is_empty() && !a.quick {
        paths.push(bench::scenes::write_icosphere_scene(
            tmp.path(),
            6,
            1024,
            "phong",
        )?);
        paths.push(bench::scenes::write_icosphere_scene(
            tmp.path(),
            4,
            1024,
            "phong",
        )?);
    }
    let scenes = paths
        .iter()
        .map(|p| scene::load_scene(p).map_err(anyhow::Error::from))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let per_scene = bench::pipelines(&opts).len() as u64 + 2;
    let pb = ProgressBar::with_draw_target(
        Some(per_scene * scenes.len() as u64),
        ProgressDrawTarget::stderr(),
    );
    pb.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({elapsed})").expect("template"),
    );
    let mut rows: Vec<Row> = Vec::new();
    for (path, s) in paths.iter().zip(&scenes) {
        let name = stem(path);
        rows.extend(bench::bench_scene(&name, s, &opts, |what| {
            pb.set_message(format!("{name}: {what}"));
            pb.inc(1);
        })?);
    }
    pb.finish_and_clear();
    if let Some(p) = &a.plot {
        bench::plot::write(p, &rows)
            .with_context(|| format!("writing the plot {}", p.display()))?;
    }
    if let Some(p) = &a.csv {
        super::grade::write_atomic(p, &bench::csv(&rows))?;
    }
    let stability = phong_oracle::stability::all();
    if a.json {
        let v = serde_json::json!({
            "quick": a.quick,
            "truth_spp": opts.truth_spp,
            "rows": rows,
            "stability": stability,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", bench::table(&rows));
        println!(
            "\ntruth: the reference at {} spp; errors are linear; * = on the Pareto front of time and mean error",
            opts.truth_spp
        );
        println!("\nstability (error / bound, <= 1 passes):");
        for c in &stability {
            let verdict = if c.pass() { "ok  " } else { "FAIL" };
            println!(
                "{verdict} {:<12} {:<58} {:>9.2e}  {}",
                c.renderer, c.name, c.worst_ratio, c.detail
            );
        }
    }
    Ok(if stability.iter().all(|c| c.pass()) {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scene")
        .to_string()
}
