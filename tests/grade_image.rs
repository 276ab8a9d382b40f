//! `grade image`: the diagnosis of every catalogue mistake on the fixture scenes, its robustness
//! to noise and to one-pixel edge differences, pairs, and the pass/fail verdict (which must fail
//! on a deliberately wrong image).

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

/// A small deterministic generator (xorshift64*), so every noisy image is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform integer in [-k, k].
    fn offset(&mut self, k: i32) -> i32 {
        (self.next() % (2 * k as u64 + 1)) as i32 - k
    }
}

fn add(c: u8, o: i32) -> u8 {
    (c as i32 + o).clamp(0, 255) as u8
}

/// Independent uniform noise of +/-k codes on every channel of every pixel.
fn uniform_noise(c: &Codes, k: i32, seed: u64) -> Codes {
    let mut r = Rng(seed);
    Codes {
        rgb: c.rgb.iter().map(|&v| add(v, r.offset(k))).collect(),
        ..c.clone()
    }
}

/// JPEG-like blockwise noise: each 8 x 8 block gets one offset of +/-2 codes per channel, and each
/// pixel another +/-1 on top.
fn block_noise(c: &Codes, seed: u64) -> Codes {
    let mut r = Rng(seed);
    let (w, h) = (c.width as usize, c.height as usize);
    let bw = w.div_ceil(8);
    let blocks: Vec<[i32; 3]> = (0..bw * h.div_ceil(8))
        .map(|_| [r.offset(2), r.offset(2), r.offset(2)])
        .collect();
    let mut out = c.clone();
    for y in 0..h {
        for x in 0..w {
            let b = blocks[(y / 8) * bw + x / 8];
            for ch in 0..3 {
                let i = 3 * (y * w + x) + ch;
                out.rgb[i] = add(c.rgb[i], b[ch] + r.offset(1));
            }
        }
    }
    out
}

/// A one-pixel edge difference, sparse: at about half of the pixels on an edge (a pixel whose
/// right neighbour differs by more than 16 codes in some channel) the neighbour's value is taken
/// instead, as a renderer with another coverage tie rule draws it. Only at steps (the pixels on
/// either side have the same codes as their neighbours): the edge moves, but no one-pixel-thin
/// feature or antialiased transition pixel vanishes, which no edge tolerance could excuse.
fn edge_shift(c: &Codes, seed: u64) -> (Codes, usize) {
    let mut r = Rng(seed);
    let (w, h) = (c.width as usize, c.height as usize);
    let px = |x: usize, y: usize| &c.rgb[3 * (y * w + x)..3 * (y * w + x) + 3];
    let within = |a: &[u8], b: &[u8], k: u8| a.iter().zip(b).all(|(p, q)| p.abs_diff(*q) <= k);
    let mut out = c.clone();
    let mut changed = 0;
    for y in 0..h {
        for x in 1..w - 2 {
            let edge = !within(px(x, y), px(x + 1, y), 16);
            let step = px(x - 1, y) == px(x, y) && px(x + 1, y) == px(x + 2, y);
            if edge && step && r.next() % 2 == 0 {
                let i = 3 * (y * w + x);
                out.rgb[i..i + 3].copy_from_slice(px(x + 1, y));
                changed += 1;
            }
        }
    }
    (out, changed)
}

/// The whole image moved by (dx, dy) pixels (a renderer whose pixel centres are a pixel off),
/// the uncovered border filled with the image's own edge pixels.
fn shifted(c: &Codes, dx: i64, dy: i64) -> Codes {
    let (w, h) = (c.width as i64, c.height as i64);
    let mut out = c.clone();
    for y in 0..h {
        for x in 0..w {
            let (sx, sy) = ((x - dx).clamp(0, w - 1), (y - dy).clamp(0, h - 1));
            let (i, j) = (3 * (y * w + x) as usize, 3 * (sy * w + sx) as usize);
            out.rgb[i..i + 3].copy_from_slice(&c.rgb[j..j + 3]);
        }
    }
    out
}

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
