//! `render --renderer fast [--explain]`: the fast f32 rasterizer behind the `render` command.
//!
//! `render.rs` checks the arguments and loads the scene as for the reference, then hands over
//! here. `--explain` prints the plan (effects used and skipped, with the reason, the kernel, the
//! instruction set, threads) on stderr before rendering, or as `"plan"` in the `--json` object.

use super::Outcome;
use anyhow::Context;
use phong_oracle::fast::{self, FastOptions};
use phong_oracle::image_io::{self, Format};
use phong_oracle::scene::{Scene, Shading, Visibility};
use std::path::Path;
use std::time::Instant;

/// What `render` passes on.
pub(crate) struct Request<'a> {
    pub scene_path: &'a Path,
    pub output: &'a Path,
    pub format: Format,
    pub shading: Option<Shading>,
    pub visibility: Option<Visibility>,
    pub spp: Option<u32>,
    pub explain: bool,
    pub json: bool,
    pub progress: bool,
}

pub(crate) fn run(scene: &Scene, r: Request) -> anyhow::Result<Outcome> {
    let opts = FastOptions {
        shading: r.shading,
        visibility: r.visibility,
        spp: r.spp,
        progress: r.progress,
        ..Default::default()
    };
    // Prepared once, as a frame loop would: the closed objects seen from outside skip their
    // hidden back faces (`fast::solid`), and `--explain` says which.
    let prepared = fast::Prepared::new(scene);
    let plan = prepared.plan(&opts);
    if r.explain && !r.json {
        eprintln!("{plan}");
    }
    let start = Instant::now();
    let img = prepared.render(&opts)?;
    let time_ms = start.elapsed().as_secs_f64() * 1e3;
    image_io::write(r.output, &img, scene.render.encoding)
        .with_context(|| format!("rendering {}", r.scene_path.display()))?;
    let covered = img.pixels.iter().filter(|p| p[3] > 0.0).count();
    let spp = plan.k * plan.k;
    let visibility = match plan.visibility {
        Visibility::ZBuffer => "zbuffer",
        Visibility::Bsp => "bsp",
    };
    // `fast::plan` always counts.
    let [fl, go, ph] = plan.shading_counts.unwrap_or_default();
    let shading = match (fl > 0, go > 0, ph > 0) {
        (true, false, false) => "flat",
        (false, true, false) => "gouraud",
        (false, false, true) => "phong",
        (false, false, false) => "none",
        _ => "per-object",
    };
    if r.json {
        let mut out = serde_json::json!({
            "scene": r.scene_path.display().to_string(),
            "output": r.output.display().to_string(),
            "format": match r.format { Format::Png => "png", Format::Exr => "exr" },
            "width": img.width,
            "height": img.height,
            "renderer": "fast",
            "shading": shading,
            "visibility": visibility,
            "spp": spp,
            "triangles": scene.triangles.len(),
            "covered_pixels": covered,
            "time_ms": time_ms,
        });
        if r.explain {
            let e = &plan.effects;
            out["plan"] = serde_json::json!({
                "effects": e.notes.iter().map(|n| serde_json::json!({
                    "effect": n.effect, "used": n.used, "why": n.why,
                })).collect::<Vec<_>>(),
                "kernel": plan.kernel.describe(),
                "pow": plan.powers,
                "isa": format!("{:?}", plan.isa),
                "threads": plan.threads,
                "tiles": [plan.tiles.0, plan.tiles.1],
                "back_faces": plan.back_faces.iter().enumerate().map(|(i, b)| serde_json::json!({
                    "object": i, "skipped": b.skipped, "why": b.why,
                    "clusters": b.clusters, "clusters_skipped": b.clusters_skipped,
                })).collect::<Vec<_>>(),
            });
        }
        println!("{}", serde_json::to_string_pretty(&out).context("JSON")?);
    } else {
        println!(
            "{} -> {}: {} x {}, fast, {shading} shading, {visibility}, {spp} spp, {} triangles, {covered} covered pixels, {time_ms:.1} ms",
            r.scene_path.display(),
            r.output.display(),
            img.width,
            img.height,
            scene.triangles.len(),
        );
    }
    Ok(Outcome::Pass)
}
