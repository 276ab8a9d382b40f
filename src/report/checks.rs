//! The comparisons `report` runs for each fixture scene, each on its chosen tier: exact (the
//! committed reference image), statistical (Mitsuba's Monte Carlo image, Z-test against its
//! variance), edge-tolerant and bounded (pyrender on Mesa llvmpipe, f32).

use super::Comparison;
use crate::compare::{DiffOptions, DiffReport, diff, heatmap};
use crate::fast::{self, FastOptions};
use crate::image_io::{self, Image};
use crate::reference::render::{RenderOptions, render};
use crate::scene::{Encoding, Scene, Shading};
use crate::tolerance::{
    FAST_REPORT_GATE, PYRENDER_INTERIOR, ZTEST_ALPHA_FIXTURES, ZTEST_REFERENCE_SPP,
};
use std::path::Path;

/// The reference render of `scene` at its own settings.
pub fn reference(scene: &Scene) -> Image {
    render(scene, &RenderOptions::default())
}

fn where_(r: &DiffReport) -> String {
    let ch = ["R", "G", "B"].get(r.max.channel).copied().unwrap_or("?");
    let mut s = format!("max {:.3e} at ({}, {}) {ch}", r.max.value, r.max.x, r.max.y);
    if !r.reasons.is_empty() {
        s += &format!("; {}", r.reasons.join("; "));
    }
    s
}

fn with_heatmap(reference: &Image, test: &Image, opts: &DiffOptions) -> Vec<(String, Image)> {
    let mut v = vec![
        ("reference".to_string(), reference.clone()),
        ("test".to_string(), test.clone()),
    ];
    if let Ok((map, scale)) = heatmap(reference, test, opts, None) {
        v.push((format!("|difference| (full scale {scale:.2e})"), map));
    }
    v
}

/// Exact tier: the reference render, narrowed to f32 as the EXR stores it, equals the committed
/// image bit for bit.
pub fn fixture(name: &str, scene: &Scene, rendered: &Image, expected_path: &Path) -> Comparison {
    let mut c = Comparison {
        scene: name.into(),
        kind: "fixture".into(),
        pass: false,
        metric: String::new(),
        detail: String::new(),
        images: Vec::new(),
    };
    let expected = match image_io::read(expected_path, scene.render.encoding) {
        Ok(e) => e,
        Err(e) => {
            c.metric = "unreadable reference image".into();
            c.detail = e.to_string();
            return c;
        }
    };
    if (expected.width, expected.height) != (rendered.width, rendered.height) {
        c.metric = format!(
            "size {}x{} vs {}x{}",
            expected.width, expected.height, rendered.width, rendered.height
        );
        return c;
    }
    let narrowed = |p: &[f64; 4]| p.map(|v| v as f32);
    let mut first = None;
    let mut differing = 0usize;
    for (i, (a, b)) in rendered.pixels.iter().zip(&expected.pixels).enumerate() {
        if narrowed(a) != narrowed(b) {
            differing += 1;
            first.get_or_insert(i);
        }
    }
    c.pass = differing == 0;
    c.metric = format!(
        "{differing} pixels differ from {} (exact tier)",
        expected_path.display()
    );
    if let Some(i) = first {
        let w = rendered.width as usize;
        c.detail = format!("first at ({}, {})", i % w, i / w);
        c.images = with_heatmap(&expected, rendered, &DiffOptions::default());
    }
    c
}

fn invert_mask(mask: &Image) -> Image {
    let pixels = mask
        .pixels
        .iter()
        .map(|p| {
            if p[0] >= 0.5 {
                [0.0, 0.0, 0.0, 1.0]
            } else {
                [1.0, 1.0, 1.0, 1.0]
            }
        })
        .collect();
    Image {
        width: mask.width,
        height: mask.height,
        pixels,
    }
}

/// Statistical tier: the reference supersampled at [`ZTEST_REFERENCE_SPP`] (the box-filtered pixel
/// integral Mitsuba's pixels estimate) against Mitsuba's mean, a per-pixel Z-test on Mitsuba's
/// variance of the mean, Sidak-corrected at [`ZTEST_ALPHA_FIXTURES`]; pixels in the shadow mask
/// (Mitsuba's shadow rays hitting the faceted mesh near the terminator) are left out.
pub fn mitsuba(name: &str, scene: &Scene, dir: &Path) -> anyhow::Result<Option<Comparison>> {
    let mean_path = dir.join(format!("{name}.exr"));
    if !mean_path.is_file() {
        return Ok(None);
    }
    let mean = image_io::read(&mean_path, Encoding::Linear)?;
    let var = image_io::read(&dir.join(format!("{name}.var.exr")), Encoding::Linear)?;
    let mask_path = dir.join(format!("{name}.shadowmask.png"));
    let mask = if mask_path.is_file() {
        Some(invert_mask(&image_io::read(&mask_path, Encoding::Linear)?))
    } else {
        None
    };
    // Colours are composited over the background in both, and Mitsuba's coverage is itself a Monte
    // Carlo estimate whose noise is in its variance image: compare composited colour everywhere.
    let opaque = |mut i: Image| {
        i.pixels.iter_mut().for_each(|p| p[3] = 1.0);
        i
    };
    let mean = opaque(mean);
    let ours = opaque(render(
        scene,
        &RenderOptions {
            spp: Some(ZTEST_REFERENCE_SPP),
            ..RenderOptions::default()
        },
    ));
    let opts = DiffOptions {
        variance: Some(var),
        variance_spp: 1,
        alpha: ZTEST_ALPHA_FIXTURES,
        mask,
        ..DiffOptions::default()
    };
    let r = diff(&mean, &ours, &opts)?;
    let z = r.ztest.as_ref();
    Ok(Some(Comparison {
        scene: name.into(),
        kind: "mitsuba".into(),
        pass: r.pass,
        metric: format!(
            "Z-test {:.4} of {} tests accept (alpha {ZTEST_ALPHA_FIXTURES}), mean abs {:.2e}",
            z.map_or(0.0, |z| z.accepted_fraction),
            z.map_or(0, |z| z.tests),
            r.mean
        ),
        detail: if r.pass { String::new() } else { where_(&r) },
        images: with_heatmap(
            &mean,
            &ours,
            &DiffOptions {
                mask: opts.mask.clone(),
                ..DiffOptions::default()
            },
        ),
    }))
}

/// Edge-tolerant and bounded tier: pyrender (one sample per pixel centre, float colour) against the
/// reference at 1 spp with edge tolerance 1 px and [`PYRENDER_INTERIOR`] per channel. Files
/// `NAME.exr` (the scene's own mode) and `NAME.MODE.exr` (a shading override).
pub fn pyrender(name: &str, scene: &Scene, dir: &Path) -> anyhow::Result<Vec<Comparison>> {
    let mut out = Vec::new();
    for (suffix, shading) in [
        ("", None),
        (".flat", Some(Shading::Flat)),
        (".gouraud", Some(Shading::Gouraud)),
        (".phong", Some(Shading::Phong)),
    ] {
        let path = dir.join(format!("{name}{suffix}.exr"));
        if !path.is_file() {
            continue;
        }
        let theirs = image_io::read(&path, Encoding::Linear)?;
        let ours = render(
            scene,
            &RenderOptions {
                shading,
                spp: Some(1),
                ..RenderOptions::default()
            },
        );
        let opts = DiffOptions {
            fail: PYRENDER_INTERIOR,
            edge_tolerance: 1,
            ..DiffOptions::default()
        };
        let r = diff(&ours, &theirs, &opts)?;
        out.push(Comparison {
            scene: format!("{name}{suffix}"),
            kind: "pyrender".into(),
            pass: r.pass,
            metric: format!(
                "mean abs {:.2e}, {} edge pixels tolerated, {} failed",
                r.mean, r.edge_tolerated, r.failed_pixels
            ),
            detail: if r.pass { String::new() } else { where_(&r) },
            images: with_heatmap(&ours, &theirs, &DiffOptions::default()),
        });
    }
    Ok(out)
}

/// Bounded tier: the fast f32 path against the reference at the scene's own settings, within
/// [`FAST_REPORT_GATE`] per channel and 1 px of edge tolerance.
pub fn fast(name: &str, scene: &Scene, reference: &Image) -> Comparison {
    let mut c = Comparison {
        scene: name.into(),
        kind: "fast".into(),
        pass: false,
        metric: String::new(),
        detail: String::new(),
        images: Vec::new(),
    };
    let t0 = std::time::Instant::now();
    let img = match fast::render(scene, &FastOptions::default()) {
        Ok(i) => i,
        Err(e) => {
            c.metric = "the fast path refused the scene".into();
            c.detail = e.to_string();
            return c;
        }
    };
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let opts = DiffOptions {
        fail: FAST_REPORT_GATE,
        edge_tolerance: 1,
        ..DiffOptions::default()
    };
    match diff(reference, &img, &opts) {
        Ok(r) => {
            c.pass = r.pass;
            c.metric = format!(
                "mean abs {:.2e}, max {:.2e}, {} edge pixels tolerated ({ms:.1} ms)",
                r.mean, r.max.value, r.edge_tolerated
            );
            if !r.pass {
                c.detail = where_(&r);
            }
            c.images = with_heatmap(reference, &img, &DiffOptions::default());
        }
        Err(e) => {
            c.metric = "comparison error".into();
            c.detail = e.to_string();
        }
    }
    c
}
