//! `phong-oracle check --renderer 'CMD {scene} {json} {out}' ...`: runs an external renderer on
//! generated scenes (or given ones), judges each image against the reference under a tolerance
//! preset, shrinks each distinct failure to a minimal scene and names the mistake. Exit 0 when
//! every case passes, 1 when any fails, 2 on a usage or setup error. The contract is in
//! `docs/check.md`.

use super::Outcome;
use anyhow::{Context, bail};
use phong_oracle::check::judge::Preset;
use phong_oracle::check::process::RendererCommand;
use phong_oracle::check::profile::{DEFAULT_PROFILE, Profile};
use phong_oracle::check::runner::{self, Plan};
use phong_oracle::check::shrink::Limits;
use phong_oracle::check::{OutFormat, Settings, report};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum PresetArg {
    /// A correct single-precision rasterizer or ray caster (the default).
    F32,
    /// A GPU: coverage within 2^-8 px of edges, shading within a few codes.
    Gpu,
    /// Antialiased output (MSAA, supersampling): edge pixels between the sub-pixel samples.
    Antialiased,
    /// The grading defaults of `grade image`.
    Student,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum FormatArg {
    Png,
    Exr,
    Pfm,
}

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The renderer command. Placeholders: {scene} (scene TOML), {json} (flattened JSON scene),
    /// {out} (the image to write), {width}, {height}. Split into words like a shell; no shell runs.
    #[arg(long)]
    renderer: String,
    /// How many generated cases.
    #[arg(long, default_value_t = 100)]
    cases: u64,
    /// The generator's seed (case i of a seed is the same whatever --cases).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A built-in profile (minimal, raster-course, standard, full) or a profile TOML file.
    #[arg(long, default_value = DEFAULT_PROFILE)]
    profile: String,
    /// What "correct" means: f32, gpu, antialiased, student.
    #[arg(long, value_enum, default_value = "f32")]
    preset: PresetArg,
    /// The image format asked for: the extension of {out} (the file is recognised by content).
    #[arg(long, value_enum, default_value = "png")]
    format: FormatArg,
    /// Seconds a renderer run may take before it (and its process group) is killed.
    #[arg(long, default_value_t = 20.0)]
    timeout: f64,
    /// Renderer runs at once (default: the number of CPUs).
    #[arg(long)]
    jobs: Option<usize>,
    /// Where cases, failures and the report go.
    #[arg(long, default_value = "phong-oracle-check")]
    out: PathBuf,
    /// Check these scene files instead of generated cases (repeatable; no shrinking).
    #[arg(long)]
    scene: Vec<PathBuf>,
    /// Do not shrink failures.
    #[arg(long)]
    no_shrink: bool,
    /// Renderer runs one shrink may take.
    #[arg(long, default_value_t = 400)]
    shrink_steps: usize,
    /// Seconds one shrink may take.
    #[arg(long, default_value_t = 120.0)]
    shrink_seconds: f64,
    /// Print one JSON object instead of the report for people.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    let renderer = RendererCommand::parse(&a.renderer).map_err(anyhow::Error::msg)?;
    if !(a.timeout.is_finite() && a.timeout > 0.0 && a.timeout <= 86_400.0) {
        bail!(
            "--timeout {}: must be a number of seconds in (0, 86400]",
            a.timeout
        );
    }
    if !(a.shrink_seconds.is_finite() && a.shrink_seconds >= 0.0) {
        bail!(
            "--shrink-seconds {}: must be a number of seconds >= 0",
            a.shrink_seconds
        );
    }
    if a.scene.is_empty() && (a.cases == 0 || a.cases > 1_000_000) {
        bail!("--cases {}: must be from 1 to 1000000", a.cases);
    }
    if a.jobs == Some(0) {
        bail!("--jobs 0: must be at least 1");
    }
    for s in &a.scene {
        phong_oracle::scene::load_scene(s)?;
    }
    let profile = Profile::resolve(&a.profile)?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create", a.out.display()))?;
    let preset = match a.preset {
        PresetArg::F32 => Preset::F32,
        PresetArg::Gpu => Preset::Gpu,
        PresetArg::Antialiased => Preset::Antialiased,
        PresetArg::Student => Preset::Student,
    };
    let format = match a.format {
        FormatArg::Png => OutFormat::Png,
        FormatArg::Exr => OutFormat::Exr,
        FormatArg::Pfm => OutFormat::Pfm,
    };
    let plan = Plan {
        settings: Settings {
            renderer,
            preset,
            format,
            timeout: Duration::from_secs_f64(a.timeout),
        },
        profile,
        seed: a.seed,
        cases: a.cases,
        jobs: a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out: a.out.clone(),
        shrink: (!a.no_shrink).then_some(Limits {
            steps: a.shrink_steps,
            time: Duration::from_secs_f64(a.shrink_seconds),
        }),
        scenes: a.scene.clone(),
        progress: std::io::stderr().is_terminal() && !a.json,
    };
    let summary = runner::run(plan).map_err(anyhow::Error::msg)?;
    if !summary.setup_errors.is_empty() {
        bail!(
            "cannot set up the cases: {}",
            summary.setup_errors.join("; ")
        );
    }
    let page = report::page(&summary);
    let page_path = a.out.join("report.html");
    std::fs::write(&page_path, page)
        .with_context(|| format!("{}: cannot write", page_path.display()))?;
    let json = report::to_json(&summary);
    let json_text = serde_json::to_string_pretty(&json)?;
    let json_path = a.out.join("report.json");
    std::fs::write(&json_path, &json_text)
        .with_context(|| format!("{}: cannot write", json_path.display()))?;
    if a.json {
        super::print_stdout(&json_text)?;
    } else {
        super::print_stdout(report::text(&summary).trim_end())?;
    }
    Ok(if summary.failures.is_empty() {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}
