//! `render --renderer fast [--explain]`: the fast f32 rasterizer behind the `render` command.
//!
//! `render.rs` checks the arguments and loads the scene as for the reference, then hands over
//! here. `--explain` prints the plan (effects used and skipped, with the reason, the kernel, the
//! instruction set, threads) on stderr before rendering, or as `"plan"` in the `--json` object.

use super::Outcome;
use anyhow::Context;
use phong_oracle::fast::{self, FastOptions};
use phong_oracle::image_io::{self, Format, Image, ImageF32, ImageU8};
use phong_oracle::scene::{Encoding, Scene, Shading, Visibility};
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
    let (rendered, time_ms) = render(&prepared, &opts, r.format, scene.render.encoding)?;
    let enc = scene.render.encoding;
    let (width, height, covered, written) = match &rendered {
        Rendered::F64(i) => {
            let c = covered(&i.pixels, |a| a > 0.0);
            (i.width, i.height, c, image_io::write(r.output, i, enc))
        }
        Rendered::F32(i) => {
            let c = covered(&i.pixels, |a| a > 0.0);
            (i.width, i.height, c, image_io::write_f32(r.output, i, enc))
        }
        Rendered::U8(i) => {
            let c = covered(&i.pixels, |a| a > 0);
            (i.width, i.height, c, image_io::write_u8(r.output, i))
        }
    };
    written.with_context(|| format!("rendering {}", r.scene_path.display()))?;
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
            "width": width,
            "height": height,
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
            width,
            height,
            scene.triangles.len(),
        );
    }
    Ok(Outcome::Pass)
}

/// The fast image, in the form the output file needs.
enum Rendered {
    F64(Image),
    F32(ImageF32),
    U8(ImageU8),
}

/// Renders `prepared` straight into the image that the output holds, with the render's time in
/// ms. A PNG with the `linear` encoding holds the 8-bit codes that [`ImageU8`] holds (the same
/// bytes as the f64 image's PNG: `fast::render_into_u8`), an EXR the f32 values of
/// [`ImageF32`] (the f64 image's values rounded to f32, which is what an EXR of it stores): an
/// eighth and a half of the f64 image's memory (at 1024 x 1024, 4 and 16 MB against 32 MB).
/// A PNG with the `srgb` encoding is encoded from the f64 image: a multi-sampled pixel's mean
/// is an f64 there, and encoding its f32 rounding could move a value that lies within an f32
/// rounding of a code boundary to the other code (none of the 3.1M channel codes of the
/// 81,920-triangle sphere at 1024 x 1024 moved at 4, 9 or 16 spp, but nothing rules it out).
fn render(
    prepared: &fast::Prepared,
    opts: &FastOptions,
    format: Format,
    encoding: Encoding,
) -> anyhow::Result<(Rendered, f64)> {
    let start = Instant::now();
    let rendered = match (format, encoding) {
        (Format::Png, Encoding::Linear) => {
            let mut img = ImageU8::new(0, 0, [0; 4]);
            prepared.render_into_u8(opts, &mut img)?;
            Rendered::U8(img)
        }
        (Format::Exr, _) => {
            let mut img = ImageF32::new(0, 0, [0.0; 4]);
            prepared.render_into_f32(opts, &mut img)?;
            Rendered::F32(img)
        }
        (Format::Png, Encoding::Srgb) => Rendered::F64(prepared.render(opts)?),
    };
    Ok((rendered, start.elapsed().as_secs_f64() * 1e3))
}

const _: () = assert!(phong_oracle::scene::MAX_SAMPLES_PER_PIXEL <= 256);

/// How many pixels have a coverage (alpha) that `is_covered` accepts. In an 8-bit image the alpha
/// code is round(255 a) of a = m / k^2, m of the k^2 <= 256 samples covered, so it is 0 exactly
/// when a is: 255 / 256 rounds to 1. The same count from each image.
pub(crate) fn covered<T: Copy>(pixels: &[[T; 4]], is_covered: impl Fn(T) -> bool) -> usize {
    pixels.iter().filter(|p| is_covered(p[3])).count()
}
