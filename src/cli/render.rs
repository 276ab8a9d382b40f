//! `phong-oracle render SCENE -o OUT.exr|OUT.png [--renderer reference|fast] [--shading M]
//! [--visibility zbuffer|bsp] [--spp N] [--explain] [--json]` (SPEC section 9).
//!
//! Everything that can be checked before rendering is (output extension and directory, sample
//! count, renderer, visibility), so a bad command fails at once with exit 2. The output file is
//! written atomically: a failed run never leaves part of a file.

use super::Outcome;
use anyhow::{Context, bail};
use phong_oracle::image_io::{self, Format};
use phong_oracle::reference::render::{self, RenderOptions, grid_side};
use phong_oracle::scene::{self, MAX_SAMPLES_PER_PIXEL, Shading, Visibility};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum RendererArg {
    /// The f64 oracle.
    Reference,
    /// The f32 rasterizer.
    Fast,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ShadingArg {
    Flat,
    Gouraud,
    Phong,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum VisibilityArg {
    Zbuffer,
    Bsp,
}

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Output image: .exr (linear f32 RGBA, alpha = coverage) or .png (8-bit, the scene's
    /// `[render] encoding`).
    #[arg(short, long)]
    output: PathBuf,
    /// Which renderer draws the image.
    #[arg(long, value_enum, default_value = "reference")]
    renderer: RendererArg,
    /// Shading mode for every object (overrides the scene and per-object settings).
    #[arg(long, value_enum)]
    shading: Option<ShadingArg>,
    /// Visibility: z-buffer, or BSP painter's order (overrides `[render].visibility`).
    #[arg(long, value_enum)]
    visibility: Option<VisibilityArg>,
    /// Samples per pixel: a square number k*k (k x k stratified grid, box filter).
    #[arg(long)]
    spp: Option<u32>,
    /// Explain the fast renderer's plan (only meaningful with `--renderer fast`).
    #[arg(long)]
    explain: bool,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

fn shading_name(s: Shading) -> &'static str {
    match s {
        Shading::Flat => "flat",
        Shading::Gouraud => "gouraud",
        Shading::Phong => "phong",
    }
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    let format = Format::of(&a.output)?;
    let dir = match a.output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!(
            "{}: cannot write: {} is not an existing directory",
            a.output.display(),
            dir.display()
        );
    }
    if a.output.is_dir() {
        bail!("{}: cannot write: it is a directory", a.output.display());
    }
    if let Some(n) = a.spp
        && grid_side(n).is_none()
    {
        bail!("--spp {n}: must be a square number k*k from 1 to {MAX_SAMPLES_PER_PIXEL}");
    }
    let scene = scene::load_scene(&a.scene)?;
    let opts = RenderOptions {
        shading: a.shading.map(|s| match s {
            ShadingArg::Flat => Shading::Flat,
            ShadingArg::Gouraud => Shading::Gouraud,
            ShadingArg::Phong => Shading::Phong,
        }),
        visibility: a.visibility.map(|v| match v {
            VisibilityArg::Zbuffer => Visibility::ZBuffer,
            VisibilityArg::Bsp => Visibility::Bsp,
        }),
        spp: a.spp,
        deviations: Default::default(),
        progress: std::io::stderr().is_terminal() && !a.json,
    };
    if a.renderer == RendererArg::Fast {
        let request = super::render_fast::Request {
            scene_path: &a.scene,
            output: &a.output,
            format,
            shading: opts.shading,
            visibility: opts.visibility,
            spp: opts.spp,
            explain: a.explain,
            json: a.json,
            progress: opts.progress,
        };
        return super::render_fast::run(&scene, request);
    }
    if a.explain && !a.json {
        eprintln!("note: --explain describes the fast renderer's plan; the reference has one plan");
    }
    let start = Instant::now();
    let img = render::render(&scene, &opts);
    let elapsed = start.elapsed();
    image_io::write(&a.output, &img, scene.render.encoding)
        .with_context(|| format!("rendering {}", a.scene.display()))?;
    let covered = super::render_fast::covered(&img.pixels, |a| a > 0.0);
    let spp = render::effective_spp(&scene, &opts);
    let shading = opts.shading.map_or_else(
        || {
            if scene.objects.iter().any(|o| o.shading.is_some()) {
                "per-object".to_string()
            } else {
                shading_name(scene.render.shading).to_string()
            }
        },
        |s| shading_name(s).to_string(),
    );
    let time_ms = elapsed.as_secs_f64() * 1e3;
    if a.json {
        let out = serde_json::json!({
            "scene": a.scene.display().to_string(),
            "output": a.output.display().to_string(),
            "format": match format { Format::Png => "png", Format::Exr => "exr" },
            "width": img.width,
            "height": img.height,
            "renderer": "reference",
            "shading": shading,
            "visibility": match render::effective_visibility(&scene, &opts) {
                Visibility::ZBuffer => "zbuffer",
                Visibility::Bsp => "bsp",
            },
            "spp": spp,
            "triangles": scene.triangles.len(),
            "covered_pixels": covered,
            "time_ms": time_ms,
        });
        println!("{}", serde_json::to_string_pretty(&out).context("JSON")?);
    } else {
        println!(
            "{} -> {}: {} x {}, reference, {shading} shading, {spp} spp, {} triangles, {covered} covered pixels, {time_ms:.1} ms",
            a.scene.display(),
            a.output.display(),
            img.width,
            img.height,
            scene.triangles.len(),
        );
    }
    Ok(Outcome::Pass)
}
