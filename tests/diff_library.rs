//! The comparison engine through its library API: metric values on hand-computed images, each
//! gate on an image built to trip it (and the same gate passing on a correct image), edge
//! tolerance, alpha, masks, heat maps, FLIP against its provenance fixture.

use phong_oracle::compare::{
    self, CompareError, DiffOptions, DiffReport, Source, diff, heatmap::LEGEND_HEIGHT,
};
use phong_oracle::image_io::{self, Image};
use phong_oracle::scene::Encoding;
use phong_oracle::tolerance::{
    COVERAGE_TOL, DIFF_FAIL_LINEAR_PNG, DIFF_FAIL_SRGB_PNG, FLIP_FIXTURE_TOL, METRIC_REL,
};
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/diff")
        .join(name)
}

/// Asserts |actual - expected| <= rel * |expected|, printing all four.
#[track_caller]
fn assert_rel(what: &str, expected: f64, actual: f64, rel: f64) {
    let diff = (actual - expected).abs();
    let bound = rel * expected.abs();
    assert!(
        diff <= bound,
        "{what}: expected {expected:e}, actual {actual:e}, difference {diff:e}, bound {bound:e}"
    );
}

/// A small "render": 32 x 24, black uncovered background (alpha 0), a shaded disc (alpha 1) with
/// an antialiased rim (alpha 0.5), shading that varies with x and y, and an asymmetric bright
/// bar in the top rows, so that a y-flip changes both colour and coverage.
fn render_like() -> Image {
    let (w, h) = (32u32, 24u32);
    let mut img = Image::new(w, h, [0.0, 0.0, 0.0, 0.0]);
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = (x as f64 + 0.5 - 16.0, y as f64 + 0.5 - 13.0);
            let d2 = dx * dx + dy * dy;
            let shade = 0.2 + 0.4 * (x as f64 / w as f64) + 0.3 * (y as f64 / h as f64);
            if d2 <= 64.0 {
                img.set(x, y, [shade, 0.5 * shade, 0.25, 1.0]);
            } else if d2 <= 81.0 {
                img.set(x, y, [0.5 * shade, 0.25 * shade, 0.125, 0.5]);
            }
        }
    }
    for x in 4..28 {
        img.set(x, 1, [1.0, 1.0, 0.75, 1.0]);
    }
    img
}

fn opaque(w: u32, h: u32, v: f64) -> Image {
    Image::new(w, h, [v, v, v, 1.0])
}

fn failed_gates(r: &DiffReport) -> Vec<&'static str> {
    r.gates.iter().filter(|g| !g.pass).map(|g| g.name).collect()
}

// ---- identical, one pixel, shifts, flips ------------------------------------------------------

#[test]
fn identical_images_pass_and_a_changed_code_fails() {
    let a = render_like();
    let r = diff(&a, &a.clone(), &DiffOptions::default()).unwrap();
    assert!(r.pass, "{}", r.human());
    assert_eq!(
        (r.mean, r.rms, r.failed_pixels, r.coverage_mismatch),
        (0.0, 0.0, 0, 0)
    );
    assert_eq!(r.psnr, f64::INFINITY);
    assert!(r.reasons.is_empty());
    // Deliberately wrong: one channel of one covered pixel one 8-bit code (1/255) off fails the
    // default gate, whose threshold is half a code.
    let mut b = a.clone();
    let mut p = b.get(16, 13);
    p[1] += 1.0 / 255.0;
    b.set(16, 13, p);
    let r = diff(&a, &b, &DiffOptions::default()).unwrap();
    assert!(!r.pass);
    assert_eq!(r.failed_pixels, 1);
    assert_eq!(failed_gates(&r), ["fail"]);
}

#[test]
fn one_pixel_changed_by_0_8_fails_by_hardfail() {
    let a = render_like();
    let (x, y) = (10, 13); // covered, red = 0.2 + 0.4 * 10 / 32 + 0.3 * 13 / 24 = 0.4875
    let mut b = a.clone();
    let mut p = b.get(x, y);
    let before = p[0];
    p[0] = before + 0.8;
    b.set(x, y, p);
    // 1 failed pixel of ~270 considered is < 1 %: the fail gate alone lets it through ...
    let lenient = DiffOptions {
        fail_percent: 1.0,
        ..DiffOptions::default()
    };
    let r = diff(&a, &b, &lenient).unwrap();
    assert!(r.pass, "{}", r.human());
    assert_eq!(r.failed_pixels, 1);
    // ... the hard limit does not.
    let hard = DiffOptions {
        hard_fail: 0.5,
        ..lenient
    };
    let r = diff(&a, &b, &hard).unwrap();
    assert!(!r.pass);
    assert_eq!(failed_gates(&r), ["hardfail"]);
    assert_eq!(r.hard_failed_pixels, 1);
    // The maximum is that pixel, red, by exactly the f64 difference.
    assert_eq!((r.max.x, r.max.y, r.max.channel), (x, y, 0));
    assert_eq!(r.max.value, ((before + 0.8) - before).abs());
    // The same options pass the identical image: the gate is not failing by construction.
    assert!(diff(&a, &a, &hard).unwrap().pass);
}

/// `img` moved right by `dx` pixels (the leftmost columns repeat column 0).
fn shifted(img: &Image, dx: u32) -> Image {
    let mut out = img.clone();
    for y in 0..img.height {
        for x in 0..img.width {
            out.set(x, y, img.get(x.saturating_sub(dx), y));
        }
    }
    out
}

#[test]
fn a_one_pixel_shift_fails_strictly_and_passes_with_edge_tolerance_1() {
    let a = render_like();
    let b = shifted(&a, 1);
    let strict = diff(&a, &b, &DiffOptions::default()).unwrap();
    assert!(!strict.pass);
    assert!(strict.failed_pixels > 20, "{}", strict.human());
    let tolerant = DiffOptions {
        edge_tolerance: 1,
        ..DiffOptions::default()
    };
    let r = diff(&a, &b, &tolerant).unwrap();
    assert!(r.pass, "{}", r.human());
    assert_eq!(r.edge_tolerated, strict.failed_pixels);
    // Statistics describe the images as they are, not the tolerated errors.
    assert_eq!(r.mean, strict.mean);
    // Deliberately wrong: a three-pixel shift is not an edge-placement difference.
    let r = diff(&a, &shifted(&a, 3), &tolerant).unwrap();
    assert!(!r.pass, "{}", r.human());
}

#[test]
fn edge_tolerance_checks_both_directions() {
    // A one-pixel-wide line on a grey background. A test image without it finds background next
    // to every reference line pixel in one direction only: the line's pixels find no line in the
    // test. Checking one direction would pass this image.
    let mut a = opaque(9, 9, 0.25);
    for y in 0..9 {
        a.set(4, y, [1.0, 1.0, 1.0, 1.0]);
    }
    let b = opaque(9, 9, 0.25);
    let tolerant = DiffOptions {
        edge_tolerance: 1,
        ..DiffOptions::default()
    };
    for (r, t) in [(&a, &b), (&b, &a)] {
        let rep = diff(r, t, &tolerant).unwrap();
        assert!(!rep.pass);
        assert_eq!((rep.failed_pixels, rep.edge_tolerated), (9, 0));
    }
}

#[test]
fn a_y_flipped_image_fails_every_default_gate() {
    let a = render_like();
    let flipped = a.flipped_y();
    let defaults = DiffOptions::default();
    let r = diff(&a, &flipped, &defaults).unwrap();
    assert!(!r.pass);
    // The default gates: the per-pixel fail gate, in which both colour and coverage take part.
    assert_eq!(failed_gates(&r), ["fail"]);
    assert!(
        r.coverage_compared && r.coverage_mismatch > 0,
        "{}",
        r.human()
    );
    assert!(
        r.failed_pixels > r.coverage_mismatch,
        "colour must fail too: {}",
        r.human()
    );
    // And every optional gate, each alone (the fail gate opened with failpercent 100).
    let open = DiffOptions {
        fail_percent: 100.0,
        ..DiffOptions::default()
    };
    let var = Image::new(a.width, a.height, [1e-4, 1e-4, 1e-4, 1.0]); // sigma = 0.01
    let gates = [
        (
            "hardfail",
            DiffOptions {
                hard_fail: 0.25,
                ..open.clone()
            },
        ),
        (
            "flip_mean",
            DiffOptions {
                flip_mean: Some(0.05),
                ..open.clone()
            },
        ),
        (
            "flip_percentile",
            DiffOptions {
                flip_percentile: Some((0.99, 0.3)),
                ..open.clone()
            },
        ),
        (
            "ztest",
            DiffOptions {
                variance: Some(var),
                ..open.clone()
            },
        ),
    ];
    for (name, opts) in gates {
        let r = diff(&a, &flipped, &opts).unwrap();
        assert_eq!(failed_gates(&r), [name], "{}", r.human());
        let same = diff(&a, &a, &opts).unwrap();
        assert!(
            same.pass,
            "{name} must pass identical images: {}",
            same.human()
        );
    }
}

// ---- metric values on hand-computed images ------------------------------------------------------

#[test]
fn metrics_of_a_hand_computed_2x2_image() {
    // Reference: grey 0.5. Test: (0,0) red +1/8, (1,0) green -1/4, (0,1) blue +3/8, (1,1) equal.
    // All values are dyadic, so every difference is exact.
    let a = opaque(2, 2, 0.5);
    let mut b = a.clone();
    b.set(0, 0, [0.625, 0.5, 0.5, 1.0]);
    b.set(1, 0, [0.5, 0.25, 0.5, 1.0]);
    b.set(0, 1, [0.5, 0.5, 0.875, 1.0]);
    let r = diff(&a, &b, &DiffOptions::default()).unwrap();
    // 12 channel values, |errors| 1/8, 1/4, 3/8: mean = (6/8) / 12 = 1/16 exactly.
    assert_eq!(r.mean, 0.0625);
    // MSE = (1/64 + 1/16 + 9/64) / 12 = (14/64) / 12 = 7/384; PSNR = 10 log10(384 / 7).
    let mse: f64 = 7.0 / 384.0;
    assert_rel("rms", mse.sqrt(), r.rms, METRIC_REL);
    assert_rel("psnr", 10.0 * (384.0f64 / 7.0).log10(), r.psnr, METRIC_REL);
    assert_eq!(
        (r.max.value, r.max.x, r.max.y, r.max.channel),
        (0.375, 0, 1, 2)
    );
    // Per-pixel error (largest channel): [1/8, 1/4, 3/8, 0]. Nearest rank of 4 values:
    // p50 -> rank 2 -> 1/8; p90 -> rank ceil(3.6) = 4 -> 3/8; p95, p99 -> rank 4 -> 3/8.
    assert_eq!(
        r.percentiles,
        vec![(50.0, 0.125), (90.0, 0.375), (95.0, 0.375), (99.0, 0.375)]
    );
    // Red alone: errors [1/8, 0, 0, 0]: mean 1/32, rms sqrt(1/256) = 1/16 exactly,
    // PSNR = 10 log10(256) = 24.08 dB, p50 = 0 (rank 2), p99 = 1/8.
    let red = &r.channels[0];
    assert_eq!((red.mean, red.rms), (0.03125, 0.0625));
    assert_rel("red psnr", 10.0 * 256f64.log10(), red.psnr, METRIC_REL);
    assert_eq!(red.percentile(50.0), Some(0.0));
    assert_eq!(red.percentile(99.0), Some(0.125));
    assert_eq!((red.max.x, red.max.y), (0, 0));
    assert_eq!(r.channels[1].max.value, 0.25);
    // 3 of 4 pixels fail the default threshold.
    assert_eq!((r.failed_pixels, r.failed_percent), (3, 75.0));
}

#[test]
fn percentiles_of_ten_pixels() {
    // A 10 x 1 image whose pixel k (in a scrambled order) is off by k/16 in green only.
    let a = opaque(10, 1, 0.0);
    let mut b = a.clone();
    for (x, k) in [3, 7, 1, 10, 5, 2, 9, 4, 8, 6].into_iter().enumerate() {
        b.set(x as u32, 0, [0.0, k as f64 / 16.0, 0.0, 1.0]);
    }
    let r = diff(&a, &b, &DiffOptions::default()).unwrap();
    // Nearest rank: p50 -> rank 5, p90 -> rank 9, p95 -> ceil(9.5) = 10, p99 -> 10.
    let want = vec![
        (50.0, 5.0 / 16.0),
        (90.0, 9.0 / 16.0),
        (95.0, 10.0 / 16.0),
        (99.0, 10.0 / 16.0),
    ];
    assert_eq!(r.percentiles, want);
    assert_eq!(r.channels[1].percentiles, want);
    // Red is untouched: all its percentiles are 0.
    assert!(r.channels[0].percentiles.iter().all(|&(_, v)| v == 0.0));
}

#[test]
fn psnr_of_a_known_mse() {
    // Every channel of every pixel off by exactly 1/16: MSE = 1/256, PSNR = 10 log10(256).
    let a = opaque(4, 4, 0.5);
    let b = opaque(4, 4, 0.5625);
    let r = diff(&a, &b, &DiffOptions::default()).unwrap();
    assert_eq!(r.rms, 0.0625);
    assert_rel("psnr", 10.0 * 256f64.log10(), r.psnr, METRIC_REL);
}

// ---- defaults ------------------------------------------------------------------------------------

#[test]
fn an_exr_and_its_own_png_compare_equal_by_default() {
    // Values all over [0, 1], plus the worst case of each encoding: a linear rounding tie
    // (0.5/255 is read back as 1/255 or 0, off by exactly half a code), and the sRGB value at the
    // bottom of code 255's interval (srgb^-1(254.5/255), read back as 1 or as code 254: off by
    // 4.455e-3 or 4.443e-3, at least 99.7 % of the sRGB allowance).
    let mut a = Image::new(64, 4, [0.0; 4]);
    for x in 0..64u32 {
        for y in 0..4u32 {
            let v = (x * 4 + y) as f64 / 255.0 + if y % 2 == 0 { 0.5 / 255.0 } else { 0.0 };
            a.set(x, y, [v.min(1.0), (1.0 - v).max(0.0), 0.5 * v, 1.0]);
        }
    }
    let worst_srgb = image_io::srgb_decode(254.5 / 255.0);
    a.set(0, 0, [0.5 / 255.0, worst_srgb, 0.0, 1.0]);
    for (enc, fail) in [
        (Encoding::Linear, DIFF_FAIL_LINEAR_PNG),
        (Encoding::Srgb, DIFF_FAIL_SRGB_PNG),
    ] {
        assert_eq!(compare::default_fail(Source::Float, Source::Png(enc)), fail);
        let opts = DiffOptions {
            fail,
            ..DiffOptions::default()
        };
        let png = a.quantized(enc);
        let r = diff(&a, &png, &opts).unwrap();
        assert!(r.pass, "{enc:?}: {}", r.human());
        // The allowance is tight: the worst pixel uses 99.7 % of it or more.
        assert!(
            r.max.value > 0.997 * fail,
            "{enc:?}: max {} of {fail}",
            r.max.value
        );
        // Deliberately wrong: a PNG a little brighter than it should be fails. At pixel (31, 3)
        // red is 127/255 = 0.498. One linear code (3.9e-3) exceeds half a linear code; an sRGB
        // code there spans only 5.9e-3 linear, so one code up can stay within the sRGB
        // allowance, two (>= 1.5 codes = 8.9e-3 from the true value) cannot.
        let mut off = png.clone();
        let codes = if enc == Encoding::Linear { 1 } else { 2 };
        let v = off.get(31, 3);
        let c = image_io::encode(v[0], enc);
        off.set(31, 3, [image_io::decode(c + codes, enc), v[1], v[2], v[3]]);
        assert!(!diff(&a, &off, &opts).unwrap().pass, "{enc:?}");
    }
}

// ---- alpha and masks -------------------------------------------------------------------------------

#[test]
fn colour_is_compared_only_where_both_are_covered() {
    let a = render_like();
    // Repaint the background of the test (uncovered in both): not compared.
    let mut b = a.clone();
    for p in b.pixels.iter_mut().filter(|p| p[3] == 0.0) {
        *p = [0.9, 0.1, 0.4, 0.0];
    }
    let r = diff(&a, &b, &DiffOptions::default()).unwrap();
    assert!(r.pass, "{}", r.human());
    assert!(r.considered_pixels < (a.width * a.height) as usize);
    // An opaque test image (an RGB PNG) carries no coverage: colour is compared everywhere,
    // so the same repaint fails.
    let mut c = b.clone();
    let mut a_opaque = a.clone();
    for (p, q) in c.pixels.iter_mut().zip(a_opaque.pixels.iter_mut()) {
        p[3] = 1.0;
        q[3] = 1.0;
    }
    let r = diff(&a, &c, &DiffOptions::default()).unwrap();
    assert!(!r.coverage_compared && !r.pass);
    assert!(diff(&a, &a_opaque, &DiffOptions::default()).unwrap().pass);
}

#[test]
fn coverage_differences_are_counted_separately() {
    let a = render_like();
    let mut b = a.clone();
    // Three rim pixels lose coverage (0.5 -> 0.5 - 2 COVERAGE_TOL), colour unchanged; a fourth
    // changes by less than the tolerance.
    let rim: Vec<usize> = (0..a.pixels.len())
        .filter(|&i| a.pixels[i][3] == 0.5)
        .take(4)
        .collect();
    for &i in &rim[..3] {
        b.pixels[i][3] -= 2.0 * COVERAGE_TOL;
    }
    b.pixels[rim[3]][3] -= 0.5 * COVERAGE_TOL;
    let r = diff(&a, &b, &DiffOptions::default()).unwrap();
    assert_eq!((r.coverage_mismatch, r.failed_pixels), (3, 3));
    assert_eq!(r.max.value, 0.0, "colour is identical");
    assert!(!r.pass);
}

#[test]
fn a_mask_limits_the_comparison() {
    let a = opaque(8, 8, 0.5);
    let mut b = a.clone();
    b.set(1, 1, [0.0, 0.0, 0.0, 1.0]);
    let mut mask = opaque(8, 8, 0.0);
    for y in 4..8 {
        for x in 4..8 {
            mask.set(x, y, [1.0, 1.0, 1.0, 1.0]);
        }
    }
    let masked = DiffOptions {
        mask: Some(mask.clone()),
        ..DiffOptions::default()
    };
    let r = diff(&a, &b, &masked).unwrap();
    assert!(r.pass, "{}", r.human());
    assert_eq!(r.considered_pixels, 16);
    // Deliberately wrong: the same change inside the mask fails.
    b.set(5, 5, [0.0, 0.0, 0.0, 1.0]);
    assert!(!diff(&a, &b, &masked).unwrap().pass);
    // An empty mask is an error, not a vacuous pass.
    let empty = DiffOptions {
        mask: Some(opaque(8, 8, 0.0)),
        ..DiffOptions::default()
    };
    assert!(matches!(diff(&a, &b, &empty), Err(CompareError::EmptyMask)));
}

// ---- errors ----------------------------------------------------------------------------------------

#[test]
fn size_mismatch_is_an_error_naming_both_sizes() {
    let e = diff(
        &opaque(4, 3, 0.0),
        &opaque(3, 4, 0.0),
        &DiffOptions::default(),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("4 x 3") && msg.contains("3 x 4"), "{msg}");
    let opts = DiffOptions {
        mask: Some(opaque(2, 2, 1.0)),
        ..DiffOptions::default()
    };
    let msg = diff(&opaque(4, 3, 0.0), &opaque(4, 3, 0.0), &opts)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("mask") && msg.contains("2 x 2"), "{msg}");
}

#[test]
fn invalid_options_are_errors() {
    let a = opaque(2, 2, 0.0);
    let bad = [
        DiffOptions {
            fail: f64::NAN,
            ..DiffOptions::default()
        },
        DiffOptions {
            fail_percent: 101.0,
            ..DiffOptions::default()
        },
        DiffOptions {
            hard_fail: -1.0,
            ..DiffOptions::default()
        },
        DiffOptions {
            alpha: 1.0,
            ..DiffOptions::default()
        },
        DiffOptions {
            flip_percentile: Some((99.0, 0.1)),
            ..DiffOptions::default()
        },
        DiffOptions {
            variance: Some(opaque(2, 2, 0.0)),
            edge_tolerance: 1,
            ..DiffOptions::default()
        },
        DiffOptions {
            variance: Some(opaque(2, 2, -1.0)),
            ..DiffOptions::default()
        },
    ];
    for o in bad {
        let r = diff(&a, &a, &o);
        assert!(r.is_err(), "accepted {o:?}");
    }
}

// ---- heat map ---------------------------------------------------------------------------------------

#[test]
fn heat_map_colours_errors_with_magma_and_has_a_legend() {
    let lut = compare::heatmap::magma();
    let a = opaque(6, 4, 0.5);
    let mut b = a.clone();
    b.set(2, 1, [0.75, 0.5, 0.5, 1.0]); // the largest error: the top of the scale
    b.set(3, 1, [0.625, 0.5, 0.5, 1.0]); // half of it
    let (map, scale) = compare::heatmap(&a, &b, &DiffOptions::default(), None).unwrap();
    assert_eq!(scale, 0.25);
    assert_eq!((map.width, map.height), (6, 4 + LEGEND_HEIGHT));
    let code = |x, y| {
        let p = map.get(x, y);
        [0, 1, 2].map(|c| image_io::encode(p[c], Encoding::Srgb))
    };
    assert_eq!(code(0, 0), lut[0]);
    assert_eq!(code(2, 1), lut[255]);
    assert_eq!(code(3, 1), lut[128]); // round(255 * 0.5) = 128 (half away from zero)
    // The legend runs from magma[0] to magma[255].
    let last = 4 + LEGEND_HEIGHT - 1;
    assert_eq!((code(0, last), code(5, last)), (lut[0], lut[255]));
    // Written as a PNG it holds exactly these codes.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("heat.png");
    let s = compare::write_heatmap(&path, &a, &b, &DiffOptions::default(), None).unwrap();
    assert_eq!(s, scale);
    let back = image_io::read(&path, Encoding::Srgb).unwrap();
    assert_eq!(
        back.quantized(Encoding::Srgb),
        map.quantized(Encoding::Srgb)
    );
}

// ---- FLIP ---------------------------------------------------------------------------------------------

#[test]
fn flip_of_identical_images_is_zero() {
    let a = render_like();
    let opts = DiffOptions {
        compute_flip: true,
        ..DiffOptions::default()
    };
    assert_eq!(diff(&a, &a, &opts).unwrap().flip_mean, Some(0.0));
}

#[test]
fn flip_matches_flip_evaluator_on_the_fixture_pair() {
    #[derive(serde::Deserialize)]
    struct Fixture {
        reference: String,
        test: String,
        mean: f64,
        mean_of_map_f64: f64,
    }
    let text = std::fs::read_to_string(fixture("flip_pair.toml")).unwrap();
    let f: Fixture = toml::from_str(&text).unwrap();
    let read = |n: &str| image_io::read(&fixture(n), Encoding::Srgb).unwrap();
    let (a, b) = (read(&f.reference), read(&f.test));
    let opts = DiffOptions {
        compute_flip: true,
        ..DiffOptions::default()
    };
    let ours = diff(&a, &b, &opts).unwrap().flip_mean.unwrap();
    let d = (ours - f.mean).abs();
    assert!(
        d <= FLIP_FIXTURE_TOL,
        "FLIP mean: flip-evaluator {}, ours {ours}, difference {d:e}, bound {FLIP_FIXTURE_TOL:e}",
        f.mean
    );
    // The package's error map averaged in f64 (same accumulation as ours).
    let d = (ours - f.mean_of_map_f64).abs();
    assert!(
        d <= FLIP_FIXTURE_TOL,
        "FLIP mean: flip-evaluator's map in f64 {}, ours {ours}, difference {d:e}, bound {FLIP_FIXTURE_TOL:e}",
        f.mean_of_map_f64
    );
    // Deliberately wrong: the test image upside down is a different pair with a different FLIP.
    let wrong = diff(&a, &b.flipped_y(), &opts).unwrap().flip_mean.unwrap();
    assert!(
        (wrong - f.mean).abs() > FLIP_FIXTURE_TOL,
        "flipped gives {wrong}"
    );
}

#[test]
fn json_has_the_spec_fields() {
    let a = render_like();
    let r = diff(&a, &a.flipped_y(), &DiffOptions::default()).unwrap();
    let j = r.to_json();
    for key in [
        "pass",
        "mean",
        "rms",
        "psnr",
        "max",
        "percentiles",
        "flip_mean",
        "failed_pixels",
        "failed_percent",
    ] {
        assert!(j.get(key).is_some(), "missing {key}: {j}");
    }
    for key in ["value", "x", "y", "channel"] {
        assert!(j["max"].get(key).is_some(), "missing max.{key}");
    }
    assert_eq!(j["pass"], false);
    assert_eq!(j["failed_pixels"], r.failed_pixels);
    assert!(j["percentiles"]["99"].is_number());
    // Identical images: PSNR is infinite, which JSON cannot hold: null.
    assert!(diff(&a, &a, &DiffOptions::default()).unwrap().to_json()["psnr"].is_null());
}
