//! The reference against Mitsuba 3 (`fixtures/mitsuba/`, made by `scripts/render_mitsuba.py`:
//! `scalar_rgb`, `direct` integrator, box filter, 256 independent samples per pixel, a Python
//! BSDF whose eval is docs/conventions.md#illumination term for term).
//!
//! Tier: *statistical*. A Mitsuba pixel estimates the box-filtered integral of radiance over the
//! pixel square, so the reference is rendered with a [`REFERENCE_SPP`] stratified grid (the
//! midpoint rule for the same integral) and compared by the diff engine's per-pixel Z-test
//! against the fixture's variance-of-the-mean image, Sidak-corrected at alpha = 0.01, passing
//! when at least `ZTEST_PASS_FRACTION` of the channel tests accept (Mitsuba's own rule).
//!
//! Pixels left out, each for a stated reason (counts printed by the figures):
//! - *not smooth*: some sample of the pixel or of its 8 neighbours sees another object or the
//!   background. There the integrand jumps and a k x k midpoint grid is no estimate of the box
//!   integral to within Mitsuba's noise (its coverage estimate alone is off by up to 1/k of the
//!   jump). Coverage mismatches there are expected, and they are not compared.
//! - *terminator*: some sample of the pixel or a neighbour has the smooth shading normal facing a
//!   light whose direction the flat triangle faces away from (N_face.L <= 0 < N.L). Mitsuba's
//!   shadow ray from such a point starts below the triangle's plane, enters the convex mesh and
//!   hits it (the shadow-terminator problem), so Mitsuba draws a shadow the conventions do not
//!   have. Also *light terminator*: the samples of the pixel or a neighbour have N.L of both signs
//!   for some light (the kink of max(0, N.L) and the jump of the specular gate: not smooth either).
//!   Both are computed here from the geometry, in addition to
//! - *the committed shadow mask* `NAME.shadowmask.png` (the same effect found by the fixture
//!   script's ray caster).
//!
//! The variance image is floored per pixel and channel at `mitsuba_variance_floor` (its own f32
//! cancellation error): at dozens of bright pixels it holds exactly 0.
//!
//! `cargo test --test xr_mitsuba -- --nocapture` prints the figures per scene; `cargo test
//! --test xr_mitsuba -- --ignored side_by_side` writes `docs/xr_side_by_side.png`.

mod xr_support;

use glam::DVec3;
use phong_oracle::compare::stats::{erfc, sidak_level, two_sided_p};
use phong_oracle::compare::{DiffOptions, DiffReport, diff, heatmap};
use phong_oracle::image_io::{self, Image};
use phong_oracle::reference::render::{RenderOptions, render, sample_hits};
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::{Encoding, Light, Scene};
use phong_oracle::tolerance::{
    DIFF_FAIL_LINEAR_PNG, MITSUBA_QUADRATURE_REJECTIONS, ZTEST_VARIANCE_FLOOR,
    mitsuba_variance_floor,
};
use xr_support::*;

/// The six Mitsuba scenes: diffuse, Phong R.V, Blinn N.H, three coloured lights, coloured
/// materials (scalar and MTL forms), directional + point light.
const SCENES: [&str; 6] = [
    "xr_diffuse_sphere",
    "xr_phong_sphere",
    "xr_blinn_quad",
    "xr_three_lights",
    "xr_colored_spheres",
    "xr_directional",
];

/// Samples per pixel of the reference (an 8 x 8 grid). The midpoint rule's error on a smooth
/// pixel is (h^2 / 24) |f_xx + f_yy| with h = 1/8 px, small against Mitsuba's standard errors
/// except at sharp highlights on small spheres (xr_colored_spheres: 1.3e-4, 0.19 standard
/// errors); a 4 x 4 grid shifted z by up to 5 there, 8 x 8 by at most 1.34 (measured against a
/// 16 x 16 grid). `refinement_changes_nothing_measurable` holds the effect on the verdict below
/// `MITSUBA_QUADRATURE_REJECTIONS`.
const REFERENCE_SPP: u32 = 64;

/// Per pixel: what the Z-test may look at, and why not.
struct Region {
    keep: Vec<bool>,
    not_smooth: usize,
    terminator: usize,
    shadow_mask: usize,
}

/// The comparison region of `scene` rendered with `opts` (see the module docs), with the
/// committed shadow mask `shadowed`.
fn region(scene: &Scene, opts: &RenderOptions, shadowed: &[bool]) -> Region {
    let hits = sample_hits(scene, opts);
    let (w, h, k) = (
        scene.camera.width as usize,
        scene.camera.height as usize,
        hits.k,
    );
    let lights: Vec<(Option<DVec3>, DVec3)> = scene
        .lights
        .iter()
        .map(|l| match *l {
            Light::Point { position, .. } => (Some(position), DVec3::ZERO),
            Light::Directional { direction, .. } => (None, -direction),
        })
        .collect();
    // Per pixel: the object every sample sees (None inside = background), or None if mixed;
    // and whether any sample is on the shadow terminator.
    let mut label: Vec<Option<Option<usize>>> = Vec::with_capacity(w * h);
    let mut term = Vec::with_capacity(w * h);
    for y in 0..h as u32 {
        for x in 0..w as u32 {
            let mut first = None;
            let mut mixed = false;
            let mut on_terminator = false;
            // Per light: bit 0 = some sample unlit (N.L <= 0), bit 1 = some sample lit.
            let mut lit_sides = vec![0u8; lights.len()];
            for j in 0..k {
                for i in 0..k {
                    let hit = hits.get(x * k + i, y * k + j);
                    let obj = hit.map(|h| scene.triangles[h.triangle].object);
                    match first {
                        None => first = Some(obj),
                        Some(f) if f != obj => mixed = true,
                        _ => {}
                    }
                    let Some(hit) = hit else { continue };
                    let t = &scene.triangles[hit.triangle];
                    let b = hit.bary;
                    let p = t.p[0] * b.x + t.p[1] * b.y + t.p[2] * b.z;
                    let n = (t.n[0] * b.x + t.n[1] * b.y + t.n[2] * b.z).normalize_or_zero();
                    let face = t.face_normal().unwrap_or(n);
                    for (li, &(pos, dir)) in lights.iter().enumerate() {
                        let l = pos.map_or(dir, |q| (q - p).normalize_or_zero());
                        on_terminator |= face.dot(l) <= 0.0 && n.dot(l) > 0.0;
                        lit_sides[li] |= 1 << u8::from(n.dot(l) > 0.0);
                    }
                }
            }
            label.push(if mixed { None } else { first });
            term.push(on_terminator || lit_sides.contains(&3));
        }
    }
    if opts.deviations.has(Deviation::YFlipped) {
        label = label.chunks(w).rev().flatten().copied().collect();
        term = term.chunks(w).rev().flatten().copied().collect();
    }
    let mut r = Region {
        keep: vec![false; w * h],
        not_smooth: 0,
        terminator: 0,
        shadow_mask: 0,
    };
    for y in 0..h {
        for x in 0..w {
            let me = label[y * w + x];
            let (mut smooth, mut near_term) = (me.is_some(), false);
            for yy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for xx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    smooth &= label[yy * w + xx] == me;
                    near_term |= term[yy * w + xx];
                }
            }
            let i = y * w + x;
            if !smooth {
                r.not_smooth += 1;
            } else if near_term {
                r.terminator += 1;
            } else if shadowed[i] {
                r.shadow_mask += 1;
            } else {
                r.keep[i] = true;
            }
        }
    }
    r
}

/// The fixture's variance image floored at its own round-off (`mitsuba_variance_floor`).
fn floored_variance(m: &Mitsuba) -> Image {
    let mut v = m.variance.clone();
    for (p, mean) in v.pixels.iter_mut().zip(&m.mean.pixels) {
        for c in 0..3 {
            p[c] = p[c].max(mitsuba_variance_floor(mean[c], p[c], m.spp));
        }
    }
    v
}

struct Comparison {
    tag: String,
    diff_opts: DiffOptions,
    ours: Image,
    region: Region,
    report: DiffReport,
    /// Per-pixel error (largest channel) on the compared covered pixels.
    figures: Figures,
}

impl Comparison {
    fn figures(&self) -> String {
        let z = self.report.ztest.as_ref().expect("a Z-test");
        format!(
            "{:20} {} | Z: {} tests, {} rejected, accepted {:.5}, max |z| {:.2} | left out: {} \
             not smooth, {} terminator, {} shadow mask; coverage mismatches {}",
            self.tag,
            self.figures,
            z.tests,
            z.rejected,
            z.accepted_fraction,
            z.max_abs_z,
            self.region.not_smooth,
            self.region.terminator,
            self.region.shadow_mask,
            self.report.coverage_mismatch
        )
    }
}

fn compare(m: &Mitsuba, scene: &Scene, dev: Deviations, tag: &str) -> Comparison {
    let opts = RenderOptions {
        spp: Some(REFERENCE_SPP),
        deviations: dev,
        ..Default::default()
    };
    let ours = render(scene, &opts);
    let region = region(scene, &opts, &m.shadowed);
    let diff_opts = DiffOptions {
        variance: Some(floored_variance(m)),
        variance_spp: 1,
        alpha: 0.01,
        mask: Some(mask_image(ours.width, ours.height, &region.keep)),
        ..Default::default()
    };
    let report = diff(&ours, &m.mean, &diff_opts).unwrap_or_else(|e| panic!("{tag}: {e}"));
    let errors = (0..ours.pixels.len())
        .filter(|&i| region.keep[i] && ours.pixels[i][3] > 0.0)
        .map(|i| {
            (0..3)
                .map(|c| (ours.pixels[i][c] - m.mean.pixels[i][c]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    Comparison {
        tag: tag.to_string(),
        diff_opts,
        ours,
        region,
        report,
        figures: Figures::of(errors),
    }
}

#[test]
fn every_mitsuba_fixture_passes_the_z_test() {
    let mut failures = String::new();
    for name in SCENES {
        let m = mitsuba(name);
        let c = compare(&m, &scene(name), Deviations::default(), name);
        println!("{}", c.figures());
        let z = c.report.ztest.as_ref().expect("a Z-test");
        // The test must look at most of the object, not only the background.
        assert!(
            c.figures.pixels > 3000 && z.tests == 3 * c.figures.pixels,
            "{name}: only {} covered pixels / {} tests",
            c.figures.pixels,
            z.tests
        );
        if !c.report.pass {
            let files = evidence(name, &c.ours, &m.mean, &c.diff_opts);
            failures += &format!("\n{}\n{}{files}", c.figures(), c.report.human());
        }
    }
    assert!(failures.is_empty(), "Mitsuba disagrees:{failures}");
}

/// Each perturbation must fail the Z-test on every scene where it changes the image; where it
/// cannot (`Perturbation::not_applicable`: Blinn vs Phong on the diffuse sphere), the perturbed
/// render must be identical, so skipping it hides nothing.
#[test]
fn every_perturbation_fails_against_mitsuba() {
    let mut survived = Vec::new();
    let mut rejected = 0;
    for name in SCENES {
        let s = scene(name);
        let m = mitsuba(name);
        for p in Perturbation::ALL {
            let (ps, dev) = p.apply(&s);
            if let Some(why) = p.not_applicable(&s) {
                let opts = |d| RenderOptions {
                    spp: Some(REFERENCE_SPP),
                    deviations: d,
                    ..Default::default()
                };
                assert_eq!(
                    render(&ps, &opts(dev)),
                    render(&s, &opts(Deviations::default())),
                    "{name}: {p:?} said not applicable ({why}) but changes the image"
                );
                continue;
            }
            let c = compare(&m, &ps, dev, &format!("{name}.{p:?}"));
            let z = c.report.ztest.as_ref().expect("a Z-test");
            println!(
                "{name:20} {p:14?} Z accepted {:.4} ({} of {} rejected), coverage mismatches {}",
                z.accepted_fraction, z.rejected, z.tests, c.report.coverage_mismatch
            );
            if c.report.pass {
                survived.push(c.figures());
            } else {
                rejected += 1;
            }
        }
    }
    assert!(
        survived.is_empty(),
        "perturbed references passed against Mitsuba:\n{}",
        survived.join("\n")
    );
    assert_eq!(rejected, 4 * SCENES.len() - 1, "perturbed comparisons run");
}

/// A deliberately wrong image: the reference one linear 8-bit code brighter on the covered
/// pixels ([`DIFF_FAIL_LINEAR_PNG`] is half a code) must fail the Z-test on every scene.
#[test]
fn one_code_brighter_fails_the_z_test() {
    for name in SCENES {
        let m = mitsuba(name);
        let c = compare(&m, &scene(name), Deviations::default(), name);
        let mut brighter = c.ours.clone();
        for p in &mut brighter.pixels {
            if p[3] > 0.0 {
                for v in &mut p[..3] {
                    *v += 2.0 * DIFF_FAIL_LINEAR_PNG;
                }
            }
        }
        let opts = DiffOptions {
            variance: Some(floored_variance(&m)),
            mask: Some(mask_image(brighter.width, brighter.height, &c.region.keep)),
            ..Default::default()
        };
        let r = diff(&brighter, &m.mean, &opts).unwrap();
        assert!(
            !r.pass,
            "{name}: one code brighter still passes: {}",
            r.human()
        );
    }
}

/// The 8 x 8 grid is converged for this purpose: taking a 16 x 16 grid as the box integral, the
/// reference's quadrature error shifts each compared test's z by delta = |ref_256 - ref_64| / sd,
/// which raises its rejection probability at the Sidak level from p0 to P(|Z + delta| > z*). The
/// sum of those increases over all tests must stay below [`MITSUBA_QUADRATURE_REJECTIONS`].
#[test]
fn refinement_changes_nothing_measurable() {
    // The scene with the sharpest highlight (the largest shift measured); all six with
    // `refinement_changes_nothing_measurable_all` (ignored: about 10 s).
    refinement_check(&["xr_colored_spheres"]);
}

#[test]
#[ignore]
fn refinement_changes_nothing_measurable_all() {
    refinement_check(&SCENES);
}

fn refinement_check(scenes: &[&str]) {
    for &name in scenes {
        let s = scene(name);
        let m = mitsuba(name);
        let c = compare(&m, &s, Deviations::default(), name);
        let fine = render(
            &s,
            &RenderOptions {
                spp: Some(256),
                ..Default::default()
            },
        );
        let z = c.report.ztest.as_ref().expect("a Z-test");
        let level = sidak_level(z.alpha, z.tests);
        // z* with two_sided_p(z*) = level, by bisection (p is monotone in |z|).
        let (mut lo, mut hi) = (0.0f64, 40.0f64);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if two_sided_p(mid) > level {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let z_star = hi;
        let tail = |x: f64| 0.5 * erfc(x / std::f64::consts::SQRT_2);
        let var = floored_variance(&m);
        let (mut extra, mut worst) = (0.0f64, 0.0f64);
        for i in 0..fine.pixels.len() {
            if !c.region.keep[i] || c.ours.pixels[i][3] == 0.0 {
                continue;
            }
            for ch in 0..3 {
                let sd = var.pixels[i][ch].max(ZTEST_VARIANCE_FLOOR).sqrt();
                let delta = (fine.pixels[i][ch] - c.ours.pixels[i][ch]).abs() / sd;
                worst = worst.max(delta);
                extra += tail(z_star - delta) + tail(z_star + delta) - two_sided_p(z_star);
            }
        }
        println!(
            "{name}: {REFERENCE_SPP} vs 256 spp: largest z shift {worst:.3}, expected extra \
             rejections {extra:.2e} (z* = {z_star:.3})"
        );
        assert!(
            extra <= MITSUBA_QUADRATURE_REJECTIONS,
            "{name}: the {REFERENCE_SPP}-spp reference is not converged: expected extra \
             rejections {extra:.3e} > bound {MITSUBA_QUADRATURE_REJECTIONS} (largest shift \
             {worst:.3} standard errors)"
        );
    }
}

/// Writes `docs/xr_side_by_side.png`: xr_colored_spheres as ours, Mitsuba, pyrender, the heat
/// map of |ours - Mitsuba| and of |ours - pyrender| (magma; both scaled to 4 linear 8-bit codes,
/// grey = not compared, cyan = coverage differs), left to right with 4-pixel white gaps.
/// Run with `cargo test --test xr_mitsuba -- --ignored side_by_side`.
#[test]
#[ignore]
fn side_by_side() {
    let name = "xr_colored_spheres";
    let s = scene(name);
    let m = mitsuba(name);
    let c = compare(&m, &s, Deviations::default(), name);
    let pyr = pyrender(name).colour;
    let ours_1 = render(&s, &RenderOptions::default());
    let scale = 4.0 / 255.0;
    let heat_m = heatmap(
        &c.ours,
        &m.mean,
        &DiffOptions {
            mask: Some(mask_image(128, 128, &c.region.keep)),
            ..Default::default()
        },
        Some(scale),
    )
    .unwrap()
    .0;
    let heat_p = heatmap(&ours_1, &pyr, &DiffOptions::default(), Some(scale))
        .unwrap()
        .0;
    let tiles = [&c.ours, &m.mean, &pyr, &heat_m, &heat_p];
    let gap = 4;
    let width: u32 = tiles.iter().map(|t| t.width).sum::<u32>() + gap * (tiles.len() as u32 - 1);
    let height = tiles.iter().map(|t| t.height).max().unwrap();
    let mut out = Image::new(width, height, [1.0; 4]);
    let mut x0 = 0;
    for t in tiles {
        for y in 0..t.height {
            for x in 0..t.width {
                let p = t.get(x, y);
                out.set(x0 + x, y, [p[0], p[1], p[2], 1.0]);
            }
        }
        x0 += t.width + gap;
    }
    let path = root().join("docs/xr_side_by_side.png");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    image_io::write(&path, &out, Encoding::Srgb).unwrap_or_else(|e| panic!("{e}"));
    println!("wrote {}", path.display());
}
