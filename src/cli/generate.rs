//! `phong-oracle gen --seed S --count K [--profile P] OUT_DIR`: generated scenes, each as a scene
//! TOML file (with its OBJ meshes) and the flattened JSON scene beside it, reproducible from the
//! seed: case i of seed s is the same whatever the count.

use super::Outcome;
use anyhow::{Context, bail};
use phong_oracle::check::profile::{DEFAULT_PROFILE, Profile};
use phong_oracle::check::{CaseFiles, OutFormat, generate, write_case};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The seed: the same seed, count and profile give the same files.
    #[arg(long)]
    seed: u64,
    /// How many scenes.
    #[arg(long)]
    count: u64,
    /// A built-in profile (minimal, raster-course, standard, full) or a profile TOML file.
    #[arg(long, default_value = DEFAULT_PROFILE)]
    profile: String,
    /// Print one JSON object (the files written, and each case's features) instead of a summary.
    #[arg(long)]
    json: bool,
    /// The folder to write into (created if missing).
    out_dir: PathBuf,
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    if a.count == 0 || a.count > 1_000_000 {
        bail!("--count {}: must be from 1 to 1000000", a.count);
    }
    let profile = Profile::resolve(&a.profile)?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create", a.out_dir.display()))?;
    let mut cases = Vec::new();
    for i in 0..a.count {
        let g = generate::generate(&profile, a.seed, i);
        let files = CaseFiles::new(&a.out_dir, &format!("case-{i:05}"), OutFormat::Png);
        write_case(&g.case, &files).map_err(|e| anyhow::anyhow!("case {i}: {e}"))?;
        cases.push(serde_json::json!({
            "scene": files.scene.display().to_string(),
            "json": files.json.display().to_string(),
            "features": g.features,
        }));
    }
    if a.json {
        let out = serde_json::json!({
            "seed": a.seed,
            "profile": profile.name,
            "count": a.count,
            "cases": cases,
        });
        super::print_stdout(&serde_json::to_string_pretty(&out)?)?;
    } else {
        super::print_stdout(&format!(
            "wrote {} scenes (profile {}, seed {}) to {}: case-NNNNN.toml and case-NNNNN.json",
            a.count,
            profile.name,
            a.seed,
            a.out_dir.display()
        ))?;
    }
    Ok(Outcome::Pass)
}
