//! `phong-oracle eval` end to end: the table, the JSON object of SPEC section 9, exit codes.

use std::process::{Command, Output};

fn eval(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("eval")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn json_has_the_spec_fields_and_the_correct_total() {
    let out = eval(&[
        "fixtures/scenes/tutorial7.toml",
        "--point",
        "0.333,1,1",
        "--json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["point", "normal", "ambient", "lights", "total"] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["normal"], serde_json::json!([0.0, 0.0, 1.0]));
    // tests/tutorial.rs derives 0.641914494502 by hand; printed JSON keeps every digit.
    let total = v["total"][0].as_f64().unwrap();
    assert!((total - 0.641914494502).abs() < 1e-11, "{total}");
    assert_eq!(v["lights"].as_array().unwrap().len(), 1);
    assert!(v["lights"][0]["specular"][1].as_f64().is_some());
}

#[test]
fn table_prints_every_term() {
    let out = eval(&["fixtures/scenes/tutorial7.toml", "--point", "0.333,1,1"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0));
    for word in [
        "ambient",
        "light 0 diffuse",
        "light 0 specular",
        "total",
        "0.641914",
        "0.128043",
        "0.443871",
    ] {
        assert!(text.contains(word), "{word:?} missing from:\n{text}");
    }
}

#[test]
fn explicit_normal_is_normalised() {
    // --normal 0,0,5 is the same as the face normal (0,0,1).
    let out = eval(&[
        "fixtures/scenes/tutorial7.toml",
        "--point",
        "0.333,1,1",
        "--normal",
        "0,0,5",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["normal"], serde_json::json!([0.0, 0.0, 1.0]));
    assert!((v["total"][0].as_f64().unwrap() - 0.641914494502).abs() < 1e-11);
}

#[test]
fn point_off_the_surface_is_an_error_naming_the_distance() {
    let out = eval(&["fixtures/scenes/tutorial7.toml", "--point", "0.333,1,1.5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("lies on no triangle") && err.contains("5.000e-1"),
        "{err}"
    );
}

#[test]
fn malformed_point_and_missing_scene_exit_2() {
    let out = eval(&["fixtures/scenes/tutorial7.toml", "--point", "1,2"]);
    assert_eq!(out.status.code(), Some(2));
    let out = eval(&["fixtures/scenes/nope.toml", "--point", "1,2,3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.toml"));
}
