//! `grade numbers`: tolerance of three-decimal hand calculations, and the diagnosis of every
//! point-level mistake of the catalogue.

#[path = "grade_support/schema.rs"]
mod schema;

use glam::DVec3;
use phong_oracle::grade::numbers::{self, Answers, Field, Site};
use phong_oracle::reference::point;
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::{Scene, load_scene};
use proptest::prelude::*;
use std::path::Path;

fn scene(name: &str) -> Scene {
    load_scene(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/scenes")
            .join(name),
    )
    .unwrap()
}

fn site(scene: &Scene, p: DVec3) -> Site {
    let s = point::surface_at(scene, p).unwrap();
    Site {
        point: p,
        normal: s.normal,
        surface: Some(s),
        material: scene.triangles[s.triangle].material,
    }
}

/// Rounds to three decimals, as a student writes an answer.
fn r3(v: DVec3) -> DVec3 {
    (v * 1000.0).round() / 1000.0
}

fn answers_from(values: &numbers::Values, fields: &[Field]) -> Answers {
    Answers {
        values: fields.iter().map(|&f| (f, r3(values.get(f).0))).collect(),
    }
}

#[test]
fn tutorial_printed_answers_are_diagnosed_as_lv_instead_of_rv() {
    let s = scene("tutorial7.toml");
    let a = Answers::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/answers/tutorial7_printed.toml"),
    )
    .unwrap();
    let g = numbers::grade(&s, &site(&s, DVec3::new(0.333, 1.0, 1.0)), &a);
    assert!(!g.pass);
    assert_eq!(g.score, 2.0, "ambient and diffuse are right: {g:#?}");
    assert_eq!(
        g.diagnosis.mistake.as_deref(),
        Some("lv_instead_of_rv"),
        "{:#?}",
        g.diagnosis
    );
}

#[test]
fn correct_three_decimal_answers_pass_without_diagnosis() {
    let s = scene("tutorial7.toml");
    let a = Answers::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/answers/tutorial7_correct.toml"),
    )
    .unwrap();
    let g = numbers::grade(&s, &site(&s, DVec3::new(0.333, 1.0, 1.0)), &a);
    assert!(g.pass, "{g:#?}");
    assert_eq!(g.diagnosis.mistake, None);
}

#[test]
fn wrong_answer_outside_rounding_fails() {
    // 0.650 is 8e-3 from the correct total 0.6419: more than the total's hand tolerance, which is
    // about 1.5e-3 (ambient) + 2.3e-3 (diffuse) + 3.5e-3 (specular at R.V = 0.918, n = 10).
    let s = scene("tutorial7.toml");
    let a = Answers {
        values: vec![(Field::Total, DVec3::splat(0.650))],
    };
    let g = numbers::grade(&s, &site(&s, DVec3::new(0.333, 1.0, 1.0)), &a);
    assert!(!g.pass, "{g:#?}");
    let a = Answers {
        values: vec![(Field::Total, DVec3::splat(0.642))],
    };
    assert!(numbers::grade(&s, &site(&s, DVec3::new(0.333, 1.0, 1.0)), &a).pass);
}

#[test]
fn every_point_level_mistake_is_diagnosed() {
    let s = scene("numbers_two_lights.toml");
    let st = site(&s, DVec3::new(0.5, 0.6, -1.0));
    let correct = numbers::evaluate(&s, &st, Deviations::NONE);
    let all = numbers::point_deviations(&s, &st);
    let mut diagnosed = 0;
    let mut same_as_correct = Vec::new();
    for &d in &all {
        let v = numbers::evaluate(&s, &st, d.into());
        // A student making mistake d, showing every quantity to three decimals.
        let a = answers_from(&v, &Field::ALL);
        let g = numbers::grade(&s, &st, &a);
        if v.value == correct.value {
            // Indistinguishable at this point (e.g. Gouraud = Phong on a flat triangle): then the
            // answers are correct and must pass.
            assert!(g.pass, "{d}: {g:#?}");
            same_as_correct.push(d);
            continue;
        }
        assert!(!g.pass, "{d} was graded correct: {g:#?}");
        let got = g.diagnosis.mistake.clone().unwrap_or_default();
        // The diagnosis is d itself, or a mistake giving the very same numbers here.
        let same = got
            .parse::<Deviation>()
            .map(|e| numbers::evaluate(&s, &st, e.into()).value == v.value);
        assert!(
            got == d.id() || same == Ok(true),
            "{d} diagnosed as {got:?}: {:#?}",
            g.diagnosis
        );
        diagnosed += 1;
    }
    // The scene was built so that every mistake shows except flat shading, which on a single planar
    // triangle uses the same normal as Phong shading.
    assert_eq!(
        same_as_correct,
        vec![Deviation::ShadingFlat],
        "{diagnosed} of {} diagnosed",
        all.len()
    );
}

#[test]
fn a_pair_of_mistakes_is_diagnosed_as_the_pair() {
    let s = scene("numbers_two_lights.toml");
    let st = site(&s, DVec3::new(0.5, 0.6, -1.0));
    let pair = Deviations::from(Deviation::LvInsteadOfRv).with(Deviation::MissingAmbient);
    let v = numbers::evaluate(&s, &st, pair);
    let g = numbers::grade(&s, &st, &answers_from(&v, &Field::ALL));
    let got = g.diagnosis.mistake.clone().unwrap_or_default();
    // The pair itself, or a pair giving the very same numbers at this point.
    let parsed: Deviations = got
        .split('+')
        .map(|id| id.parse::<Deviation>().unwrap())
        .collect();
    assert_eq!(got.split('+').count(), 2, "{:#?}", g.diagnosis);
    assert_eq!(
        numbers::evaluate(&s, &st, parsed).value,
        v.value,
        "{got}: {:#?}",
        g.diagnosis
    );
}

#[test]
fn unexplained_answers_get_no_diagnosis() {
    let s = scene("tutorial7.toml");
    let a = Answers {
        values: vec![
            (Field::Ambient, DVec3::splat(0.5)),
            (Field::Total, DVec3::splat(0.1)),
        ],
    };
    let g = numbers::grade(&s, &site(&s, DVec3::new(0.333, 1.0, 1.0)), &a);
    assert!(!g.pass);
    assert_eq!(g.diagnosis.mistake, None, "{:#?}", g.diagnosis);
}

#[test]
fn answers_file_errors_name_the_line() {
    let e = Answers::parse("ambient = 0.07\nspecularity = 3\n", Path::new("a.toml")).unwrap_err();
    assert_eq!(e.line, Some(2), "{e}");
    assert!(e.to_string().contains("specularity"));
    let e = Answers::parse("total = nan\n", Path::new("a.toml")).unwrap_err();
    assert_eq!(e.line, Some(1), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Anywhere on the two-light triangle, the correct values rounded to three decimals pass.
    #[test]
    fn rounded_correct_answers_pass_everywhere(u in 0.01..0.98f64, v in 0.01..0.98f64) {
        prop_assume!(u + v < 0.99);
        let s = scene("numbers_two_lights.toml");
        let p = DVec3::new(2.0 * u, 2.0 * v, -1.0);
        let st = site(&s, p);
        let correct = numbers::evaluate(&s, &st, Deviations::NONE);
        let g = numbers::grade(&s, &st, &answers_from(&correct, &Field::ALL));
        prop_assert!(g.pass, "{:#?}", g);
        prop_assert_eq!(g.diagnosis.mistake, None);
    }
}

/// A value of the wrong shape is reported in plain words with file, line and field, not in
/// serde's ("data did not match any variant of untagged enum").
#[test]
fn answers_of_the_wrong_shape_are_explained_in_plain_words() {
    for (text, line, field, words) in [
        (
            "ambient = 0.07\ntotal = [0.6, 0.6]\n",
            2,
            "total",
            &["three numbers [r, g, b]", "found an array of 2 values"][..],
        ),
        (
            "diffuse = \"0.44\"\n",
            1,
            "diffuse",
            &["without quotes"][..],
        ),
        (
            "specular = [0.1, \"x\", 0]\n",
            1,
            "specular",
            &["second value", "a string"][..],
        ),
        ("ambient = true\n", 1, "ambient", &["a boolean"][..]),
    ] {
        let e = Answers::parse(text, Path::new("answers.toml")).unwrap_err();
        let msg = e.to_string();
        assert_eq!(e.line, Some(line), "{msg}");
        assert_eq!(e.field.as_deref(), Some(field), "{msg}");
        assert!(msg.starts_with(&format!("answers.toml:{line}")), "{msg}");
        for w in words {
            assert!(msg.contains(w), "{w:?} not in {msg}");
        }
        for jargon in ["untagged", "variant", "enum", "invalid type"] {
            assert!(!msg.contains(jargon), "{msg}");
        }
    }
}

/// `grade numbers --gradescope` writes a zero with the reason when the answers file cannot be
/// read, as `grade image` does (exit 2).
#[test]
fn a_malformed_answers_file_still_gets_results_json() {
    let dir = tempfile::tempdir().unwrap();
    let answers = dir.path().join("answers.toml");
    std::fs::write(&answers, "total = [0.6, 0.6]\n").unwrap();
    let gs = dir.path().join("results.json");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .args(["grade", "numbers", "--scene"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/tutorial7.toml"))
        .args(["--point", "0.333,1,1"])
        .arg(&answers)
        .arg("--gradescope")
        .arg(&gs)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("answers.toml:1") && !stderr.contains("untagged"),
        "{stderr}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&gs).unwrap()).unwrap();
    schema::validate_results(&r, "grade numbers");
    assert_eq!(r["score"].as_f64(), Some(0.0));
    assert_eq!(r["tests"][0]["status"], "failed");
    assert!(
        r["tests"][0]["output"]
            .as_str()
            .unwrap()
            .contains("three numbers"),
        "{r}"
    );
}
