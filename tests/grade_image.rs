//! `grade image`: the diagnosis of every catalogue mistake on the fixture scenes, its robustness
//! to noise and to one-pixel edge differences, pairs, and the pass/fail verdict (which must fail
//! on a deliberately wrong image).

mod grade_support;

use grade_support::{block_noise, edge_shift, shifted, uniform_noise};
use phong_oracle::compare::PixelRule;
use phong_oracle::compare::edge::tolerated_error;
use phong_oracle::grade::diagnosis::{Codes, SceneRenders};
use phong_oracle::grade::image::{ImageThresholds, grade_image};
use phong_oracle::image_io::Image;
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::load_scene;
use phong_oracle::tolerance::{DIAGNOSIS_FRACTION, DIAGNOSIS_NOISE_FLOOR_CODES};
use std::collections::BTreeSet;
use std::path::Path;

fn renders(path: &str) -> SceneRenders {
    let s = load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    let enc = s.render.encoding;
    SceneRenders::new(s, enc)
}

/// The scenes the diagnosis is tested on: the class fixture's two, and two reference fixtures
/// (Blinn with 2 x 2 supersampling and per-object shading; a perspective plane near the camera).
const SCENES: [&str; 4] = [
    "fixtures/class/scenes/sphere_floor.toml",
    "fixtures/class/scenes/cube_blinn.toml",
    "fixtures/scenes/colored_two_lights.toml",
    "fixtures/scenes/near_plane.toml",
];

/// The catalogue IDs a diagnosis may name for a submission made with `d`: d and its aliases.
fn acceptable(rs: &SceneRenders, d: Deviation) -> Vec<String> {
    let s = rs
        .singles()
        .candidates
        .iter()
        .find(|s| s.deviation == d || s.aliases.contains(&d))
        .unwrap();
    std::iter::once(s.deviation)
        .chain(s.aliases.iter().copied())
        .map(|d| d.id().to_string())
        .collect()
}

#[test]
fn every_mistake_that_changes_a_fixture_image_is_diagnosed_as_itself() {
    let mut covered = BTreeSet::new();
    for path in SCENES {
        let rs = renders(path);
        let enc = rs.encoding();
        let changing: Vec<Deviation> = rs
            .singles()
            .candidates
            .iter()
            .flat_map(|s| std::iter::once(s.deviation).chain(s.aliases.iter().copied()))
            .collect();
        for d in changing {
            covered.insert(d);
            let sub = rs.codes(d.into());
            let g = rs.diagnose(&sub);
            let ok = acceptable(&rs, d);
            let m = g.diagnosis.mistake.clone().unwrap_or_default();
            assert!(
                ok.contains(&m),
                "{path}: a submission made with {d} is diagnosed as {m:?} (acceptable {ok:?}): {:#?}",
                g.diagnosis
            );
            // Through the image the grader decodes, too.
            let via_image = rs.diagnose(&Codes::of_submission(&sub.decoded(enc), enc));
            assert_eq!(
                via_image.diagnosis.mistake, g.diagnosis.mistake,
                "{path}: {d}"
            );
        }
        // The correct render: no diagnosis.
        let g = rs.diagnose(&rs.codes(Deviations::NONE));
        assert_eq!(g.diagnosis.mistake, None, "{path}: {:#?}", g.diagnosis);
    }
    // Together the scenes exercise the whole catalogue.
    let missing: Vec<&str> = Deviation::ALL
        .iter()
        .filter(|d| !covered.contains(d))
        .map(|d| d.id())
        .collect();
    assert!(
        missing.is_empty(),
        "no fixture scene changes under {missing:?}"
    );
}

#[test]
fn noise_on_a_correct_image_is_never_blamed_on_a_mistake() {
    for path in SCENES {
        let rs = renders(path);
        let correct = rs.codes(Deviations::NONE);
        for seed in 1..=3 {
            for (what, sub) in [
                ("uniform +/-2", uniform_noise(&correct, 2, seed)),
                ("uniform +/-1", uniform_noise(&correct, 1, seed)),
                ("blockwise", block_noise(&correct, seed)),
            ] {
                let g = rs.diagnose(&sub);
                assert_eq!(
                    g.diagnosis.mistake, None,
                    "{path}: {what} noise (seed {seed}) blamed: {:#?}",
                    g.diagnosis
                );
                assert!(g.correct_distance > 0.0);
            }
        }
    }
}

#[test]
fn one_pixel_edge_differences_are_not_diagnosed_and_pass() {
    for path in SCENES {
        let rs = renders(path);
        let enc = rs.encoding();
        let correct = rs.codes(Deviations::NONE);
        let (sparse, changed) = edge_shift(&correct, 7);
        // Antialiased scenes (2 x 2 supersampling) have few sharp steps.
        let enough = if rs.scene().render.samples_per_pixel == 1 {
            10
        } else {
            1
        };
        assert!(
            changed >= enough,
            "{path}: only {changed} edge pixels changed"
        );
        let mut subs = vec![("sparse".to_string(), sparse)];
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            subs.push((format!("shift ({dx}, {dy})"), shifted(&correct, dx, dy)));
        }
        let th = ImageThresholds::default();
        for (what, sub) in subs {
            assert_ne!(sub, *correct);
            let g = rs.diagnose(&sub);
            if what == "sparse" {
                assert_eq!(
                    g.diagnosis.mistake, None,
                    "{path} {what}: {:#?}",
                    g.diagnosis
                );
            } else {
                // A whole-image shift also moves interior gradients; on a scene with steep ones
                // (near_plane) it is nearer to corner sampling's half-pixel shift than to the
                // correct image, and may be diagnosed as that, but never as anything else.
                let m = g.diagnosis.mistake.as_deref();
                assert!(
                    m.is_none() || m == Some("pixel_corner_sampling"),
                    "{path} {what}: {:#?}",
                    g.diagnosis
                );
            }
            let img = sub.decoded(enc);
            let grade = grade_image(&rs, &img, &th, 10.0).unwrap();
            if what == "sparse" {
                assert!(grade.pass, "{path} {what}: {}", grade.summary());
            } else {
                // A whole-image shift pushes the last row or column out of the image: there the
                // reference value has no counterpart when the image has a gradient at its border
                // (a real one-pixel-off renderer fails there too). Everywhere else it passes.
                let fail = th.diff_options(enc).fail;
                let r = rs.reference();
                let rule = PixelRule { coverage: false };
                for y in 1..r.height - 1 {
                    for x in 1..r.width - 1 {
                        let e = tolerated_error(&r, &img, &rule, x, y, 1).unwrap();
                        assert!(
                            e <= fail,
                            "{path} {what}: pixel ({x}, {y}) error {e:.4e} > {fail:.4e} after edge tolerance"
                        );
                    }
                }
            }
            assert!(grade.report.edge_tolerated > 0, "{path} {what}");
        }
    }
}

#[test]
fn mistakes_under_noise_are_diagnosed_as_themselves_or_not_at_all() {
    // A mistake whose effect is large against the noise must still be found; a small one may be
    // masked by the noise (no diagnosis), but noise must never turn it into another mistake.
    for path in SCENES {
        let rs = renders(path);
        let correct = rs.codes(Deviations::NONE);
        for s in &rs.singles().candidates {
            let d = s.deviation;
            let sub = uniform_noise(&s.codes, 2, 11);
            let g = rs.diagnose(&sub);
            let ok = acceptable(&rs, d);
            match &g.diagnosis.mistake {
                Some(m) => assert!(
                    ok.contains(m),
                    "{path}: {d} with noise diagnosed as {m}: {:#?}",
                    g.diagnosis
                ),
                None => {
                    // Only allowed when the mistake's own effect is within a few noise levels:
                    // E|n| = 1.2 codes for +/-2 noise, and the effect must exceed the noise by
                    // the far-better factor (see DIAGNOSIS_FRACTION) for a diagnosis.
                    let effect = correct.distance(&s.codes);
                    let noise = 1.2;
                    assert!(
                        effect < noise / DIAGNOSIS_FRACTION + noise,
                        "{path}: {d} (effect {effect:.3} codes) not found under +/-2 noise: {:#?}",
                        g.diagnosis
                    );
                }
            }
        }
    }
}

#[test]
fn two_mistakes_are_diagnosed_as_the_pair() {
    let rs = renders("fixtures/class/scenes/sphere_floor.toml");
    let pair = Deviations::from(Deviation::MissingAmbient).with(Deviation::LvInsteadOfRv);
    let g = rs.diagnose(&rs.codes(pair));
    assert_eq!(
        g.diagnosis.mistake.as_deref(),
        Some("lv_instead_of_rv+missing_ambient"),
        "{:#?}",
        g.diagnosis
    );
    assert_eq!(g.deviations, Some(pair));
}

#[test]
fn unexplained_differences_get_no_diagnosis() {
    // A submission far from everything (a uniform grey image) is not "explained" by the least
    // bad candidate: it fails the noise floor.
    let rs = renders("fixtures/class/scenes/cube_blinn.toml");
    let c = rs.codes(Deviations::NONE);
    let grey = Codes {
        rgb: vec![128; c.rgb.len()],
        ..(*c).clone()
    };
    let g = rs.diagnose(&grey);
    assert_eq!(g.diagnosis.mistake, None, "{:#?}", g.diagnosis);
    let best = g.diagnosis.candidates[0].distance;
    assert!(best > DIAGNOSIS_NOISE_FLOOR_CODES, "{best}");
}

#[test]
fn grade_passes_the_correct_image_and_fails_a_deliberately_wrong_one() {
    let rs = renders("fixtures/class/scenes/sphere_floor.toml");
    let enc = rs.encoding();
    let th = ImageThresholds::default();
    let ok = grade_image(&rs, &rs.codes(Deviations::NONE).decoded(enc), &th, 10.0).unwrap();
    assert!(ok.pass, "{}", ok.summary());
    assert_eq!((ok.score, ok.max_score), (10.0, 10.0));
    assert_eq!(ok.diagnosis.diagnosis.mistake, None);
    // The deliberately wrong image: no specular term.
    let wrong = grade_image(
        &rs,
        &rs.codes(Deviation::MissingSpecular.into()).decoded(enc),
        &th,
        10.0,
    )
    .unwrap();
    assert!(!wrong.pass, "{}", wrong.summary());
    assert_eq!(wrong.score, 0.0);
    assert_eq!(
        wrong.diagnosis.diagnosis.mistake.as_deref(),
        Some("missing_specular")
    );
    let j = wrong.to_json();
    for key in ["score", "max_score", "pass", "diagnosis"] {
        assert!(j.get(key).is_some(), "{key} missing: {j}");
    }
    assert_eq!(j["diagnosis"]["mistake"], "missing_specular");
    assert!(j["diagnosis"]["explanation"].is_string());
}

#[test]
fn a_submission_of_the_wrong_size_is_an_error_naming_both_sizes() {
    let rs = renders("fixtures/class/scenes/cube_blinn.toml");
    let small = Image::new(64, 64, [0.0, 0.0, 0.0, 1.0]);
    let e = grade_image(&rs, &small, &ImageThresholds::default(), 1.0).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("96 x 96") && msg.contains("64 x 64"), "{msg}");
}

/// Prints every candidate's effect (distance from the correct render) on each scene: the
/// figures behind the noise test's expectations. `cargo test --test grade_image -- --ignored
/// --nocapture print_effects`.
#[test]
#[ignore]
fn print_effects() {
    for path in SCENES {
        let rs = renders(path);
        let correct = rs.codes(Deviations::NONE);
        println!(
            "{path}: identical to correct: {:?}",
            rs.singles().identical_to_correct
        );
        for s in &rs.singles().candidates {
            println!(
                "  {:<24} {:>8.3} codes  aliases {:?}",
                s.deviation.id(),
                correct.distance(&s.codes),
                s.aliases
            );
        }
    }
}

/// A correct image whose alpha is 0 everywhere (a student who never set alpha) passes with a
/// warning: alpha is ignored unless the task grades coverage, and then it fails with the reason,
/// never with "every pixel differs ... the submission equals the correct render".
#[test]
fn an_unset_alpha_is_ignored_with_a_warning_unless_coverage_is_graded() {
    let rs = renders("fixtures/class/scenes/sphere_floor.toml");
    let enc = rs.encoding();
    let mut img = rs.codes(Deviations::NONE).decoded(enc);
    for p in &mut img.pixels {
        p[3] = 0.0;
    }
    let th = ImageThresholds::default();
    let g = grade_image(&rs, &img, &th, 10.0).unwrap();
    let s = g.summary();
    assert!(g.pass && g.score == 10.0, "{s}");
    assert!(
        s.contains("Warning: The image's alpha channel is 0 at every pixel"),
        "{s}"
    );
    assert!(s.starts_with("PASS (10/10 points). 0 of"), "{s}");
    let cov = ImageThresholds {
        coverage_in_alpha: true,
        ..th
    };
    let g = grade_image(&rs, &img, &cov, 10.0).unwrap();
    let s = g.summary();
    assert!(!g.pass && g.score == 0.0, "{s}");
    assert!(s.contains("nothing is covered"), "{s}");
    assert!(s.contains("Coverage (alpha) differs"), "{s}");
    assert!(!s.contains("equals the correct render"), "{s}");
    // An opaque image carries no coverage either, when the scene has background.
    let opaque = rs.codes(Deviations::NONE).decoded(enc);
    let g = grade_image(&rs, &opaque, &cov, 10.0).unwrap();
    assert!(!g.pass, "{}", g.summary());
    assert!(
        g.summary().contains("carries no coverage"),
        "{}",
        g.summary()
    );
    // The correct coverage passes.
    let g = grade_image(&rs, &rs.reference(), &cov, 10.0).unwrap();
    assert!(g.pass, "{}", g.summary());
}

/// Partial credit: bands give their fraction of the points when the image meets their looser
/// rule, and the error rule gives max(0, 100 - 10 d) %, d = GMU's mean absolute difference.
#[test]
fn partial_credit_by_bands_and_by_error() {
    use phong_oracle::grade::image::{Band, Credit, grade_image_with, mean_abs_percent};
    let rs = renders("fixtures/class/scenes/sphere_floor.toml");
    let enc = rs.encoding();
    let th = ImageThresholds::default();
    let reference = rs.codes(Deviations::NONE);
    // A correct image with +/-3 codes of noise: fails the strict rule everywhere but is close.
    let noisy = uniform_noise(&reference, 3, 7);
    let img = noisy.decoded(enc);
    let strict = grade_image(&rs, &img, &th, 10.0).unwrap();
    assert!(!strict.pass);
    let loose = ImageThresholds {
        fail: Some(0.05),
        ..th
    };
    let bands = Credit::Bands(vec![
        Band {
            credit: 0.25,
            thresholds: ImageThresholds {
                fail_percent: 100.0,
                ..th
            },
        },
        Band {
            credit: 0.5,
            thresholds: loose,
        },
    ]);
    let g = grade_image_with(&rs, &img, &th, &bands, 10.0).unwrap();
    assert_eq!(g.score, 5.0, "{}", g.summary());
    assert!(
        g.summary().contains("within the band of 50 %"),
        "{}",
        g.summary()
    );
    // A wrong image meets neither band's colour rule but the first's 100 %.
    let wrong = rs.codes(Deviation::MissingSpecular.into()).decoded(enc);
    let g = grade_image_with(&rs, &wrong, &th, &bands, 10.0).unwrap();
    assert_eq!(g.score, 2.5, "{}", g.summary());
    // The error rule.
    let d = mean_abs_percent(&reference, &noisy, th.edge_tolerance);
    assert!(d > 0.0 && d < 1.0, "{d}");
    let g = grade_image_with(&rs, &img, &th, &Credit::Error { slope: 10.0 }, 10.0).unwrap();
    let want = 10.0 * (100.0 - 10.0 * d) / 100.0;
    assert!((g.score - want).abs() < 1e-9, "{} vs {want}", g.score);
    assert_eq!(mean_abs_percent(&reference, &reference, 1), 0.0);
    // Every channel 255 codes off scores 0 (floored).
    let inverted = phong_oracle::grade::diagnosis::Codes {
        rgb: reference.rgb.iter().map(|&c| 255 - c).collect(),
        ..(*reference).clone()
    };
    let g = grade_image_with(
        &rs,
        &inverted.decoded(enc),
        &th,
        &Credit::Error { slope: 10.0 },
        10.0,
    )
    .unwrap();
    assert_eq!(g.score, 0.0);
}
