//! `phong-oracle export SCENE --json`: the flattened scene for renderers in any language
//! (`docs/scene-json.md`; the format is `phong_oracle::scene::export`'s).

use super::Outcome;
use anyhow::bail;
use phong_oracle::scene;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Print the flattened scene as JSON (the only output format).
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    if !a.json {
        bail!("export writes JSON only: add --json (the flattened scene on stdout)");
    }
    let scene = scene::load_scene(&a.scene)?;
    let text = serde_json::to_string_pretty(&scene::export::to_json(&scene))?;
    super::print_stdout(&text)?;
    Ok(Outcome::Pass)
}
