//! `phong-oracle diff` end to end: exit codes 0 / 1 / 2, JSON, heat maps, and clear errors for
//! bad input (missing, unreadable, truncated files, different sizes, NaN in an EXR).

use phong_oracle::image_io::{self, Image};
use phong_oracle::scene::Encoding;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
}

fn run(args: &[&str]) -> Output {
    bin()
        .arg("diff")
        .args(args)
        .output()
        .expect("run phong-oracle")
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exit code")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn fixture(name: &str) -> String {
    format!("{}/fixtures/diff/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A 24 x 16 gradient, uncovered in the leftmost column and the two rightmost ones (so that a
/// copy shifted right by one loses no content), with a white block near the top.
fn gradient() -> Image {
    let mut img = Image::new(24, 16, [0.0; 4]);
    for y in 0..16 {
        for x in 1..22 {
            let v = (x * 16 + y) as f64 / 384.0;
            img.set(x, y, [v, 1.0 - v, 0.5, 1.0]);
        }
    }
    for y in 1..5 {
        for x in 3..9 {
            img.set(x, y, [1.0, 1.0, 1.0, 1.0]);
        }
    }
    img
}

fn write(dir: &Path, name: &str, img: &Image, enc: Encoding) -> String {
    let p = dir.join(name);
    image_io::write(&p, img, enc).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn exit_codes_pass_fail_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let img = gradient();
    let exr = write(dir.path(), "a.exr", &img, Encoding::Linear);
    let png = write(dir.path(), "a.png", &img, Encoding::Linear);
    let srgb = write(dir.path(), "a_srgb.png", &img, Encoding::Srgb);
    let flipped = write(
        dir.path(),
        "flipped.exr",
        &img.flipped_y(),
        Encoding::Linear,
    );
    // An EXR against itself and against its own linear PNG and sRGB PNG: pass.
    assert_eq!(code(&run(&[&exr, &exr])), 0);
    let o = run(&[&exr, &png]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).starts_with("reference"), "{}", stdout(&o));
    let o = run(&[&exr, &srgb, "--test-encoding", "srgb"]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    // Deliberately wrong: the sRGB PNG read as linear is far off; a flipped image fails.
    assert_eq!(code(&run(&[&exr, &srgb])), 1);
    let o = run(&[&exr, &flipped, "--json"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(j["pass"], false);
    for key in [
        "mean",
        "rms",
        "psnr",
        "max",
        "percentiles",
        "flip_mean",
        "failed_pixels",
        "failed_percent",
    ] {
        assert!(j.get(key).is_some(), "missing {key}");
    }
    assert!(j["failed_pixels"].as_u64().unwrap() > 0);
    assert!(!j["reasons"].as_array().unwrap().is_empty());
    // Gates from the command line.
    assert_eq!(
        code(&run(&[
            &exr,
            &flipped,
            "--fail",
            "1",
            "--failpercent",
            "100"
        ])),
        0
    );
    assert_eq!(
        code(&run(&[
            &exr,
            &flipped,
            "--failpercent",
            "100",
            "--hardfail",
            "0.5"
        ])),
        1
    );
    assert_eq!(
        code(&run(&[
            &exr,
            &flipped,
            "--failpercent",
            "100",
            "--flip-mean",
            "0.01"
        ])),
        1
    );
    let o = run(&[&exr, &exr, "--flip-percentile", "0.99:0.05", "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["flip_mean"], 0.0);
}

#[test]
fn edge_tolerance_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let img = gradient();
    let mut shifted = img.clone();
    for y in 0..img.height {
        for x in 1..img.width {
            shifted.set(x, y, img.get(x - 1, y));
        }
    }
    let a = write(dir.path(), "a.exr", &img, Encoding::Linear);
    let b = write(dir.path(), "b.exr", &shifted, Encoding::Linear);
    assert_eq!(code(&run(&[&a, &b])), 1);
    let o = run(&[&a, &b, "--edge-tolerance", "1", "--json"]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j["edge_tolerated"].as_u64().unwrap() > 0);
}

#[test]
fn variance_mask_and_heatmap_options() {
    let dir = tempfile::tempdir().unwrap();
    let img = gradient();
    let a = write(dir.path(), "a.exr", &img, Encoding::Linear);
    let mut noisy = img.clone();
    noisy.pixels[40][0] += 0.01; // 1 sigma at variance 1e-4
    let b = write(dir.path(), "b.exr", &noisy, Encoding::Linear);
    let var = write(
        dir.path(),
        "var.exr",
        &Image::new(24, 16, [1e-4, 1e-4, 1e-4, 1.0]),
        Encoding::Linear,
    );
    assert_eq!(code(&run(&[&a, &b])), 1);
    let o = run(&[&a, &b, "--variance", &var, "--alpha", "0.01", "--json"]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["ztest"]["tests"], 3 * 21 * 16);
    // --fail and --variance together are contradictory: an error, not a silent choice.
    let o = run(&[&a, &b, "--variance", &var, "--fail", "0.1"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--fail"), "{}", stderr(&o));
    // A mask excluding the changed pixel (40 = (16, 1)) passes.
    let mut mask = Image::new(24, 16, [1.0, 1.0, 1.0, 1.0]);
    mask.set(16, 1, [0.0, 0.0, 0.0, 1.0]);
    let m = write(dir.path(), "mask.png", &mask, Encoding::Linear);
    assert_eq!(code(&run(&[&a, &b, "--mask", &m])), 0);
    // Heat map.
    let heat = dir.path().join("heat.png");
    let o = run(&[&a, &b, "--heatmap", heat.to_str().unwrap()]);
    assert_eq!(code(&o), 1);
    assert!(stdout(&o).contains("heat map"), "{}", stdout(&o));
    let h = image_io::read(&heat, Encoding::Srgb).unwrap();
    assert_eq!(
        (h.width, h.height),
        (24, 16 + phong_oracle::compare::heatmap::LEGEND_HEIGHT)
    );
}

fn assert_error(o: &Output, needles: &[&str]) {
    assert_eq!(code(o), 2, "stdout {} stderr {}", stdout(o), stderr(o));
    let e = stderr(o);
    assert!(e.starts_with("error: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "{e:?} should mention {n:?}");
    }
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = write(d, "good.png", &gradient(), Encoding::Linear);
    let exr = write(d, "good.exr", &gradient(), Encoding::Linear);
    // Missing file.
    let missing = d.join("missing.png");
    assert_error(
        &run(&[missing.to_str().unwrap(), &good]),
        &["missing.png", "reference"],
    );
    assert_error(
        &run(&[&good, missing.to_str().unwrap()]),
        &["missing.png", "test image"],
    );
    // Not an image, and truncated images.
    let junk = d.join("junk.png");
    std::fs::write(&junk, b"this is not a PNG").unwrap();
    assert_error(&run(&[&good, junk.to_str().unwrap()]), &["junk.png", "PNG"]);
    for (src, name) in [(&good, "cut.png"), (&exr, "cut.exr")] {
        let bytes = std::fs::read(src).unwrap();
        let cut = d.join(name);
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        assert_error(&run(&[&good, cut.to_str().unwrap()]), &[name]);
    }
    let junk_exr = d.join("junk.exr");
    std::fs::write(&junk_exr, [0u8; 64]).unwrap();
    assert_error(
        &run(&[&exr, junk_exr.to_str().unwrap()]),
        &["junk.exr", "EXR"],
    );
    // Unknown extension.
    let txt = d.join("image.txt");
    std::fs::write(&txt, b"").unwrap();
    assert_error(
        &run(&[&good, txt.to_str().unwrap()]),
        &["image.txt", "extension"],
    );
    // Different sizes: both sizes in the message.
    let small = write(
        d,
        "small.png",
        &Image::new(8, 4, [0.0, 0.0, 0.0, 1.0]),
        Encoding::Linear,
    );
    assert_error(&run(&[&good, &small]), &["24 x 16", "8 x 4", "small.png"]);
    // NaN in an EXR (written directly: image_io refuses to write one).
    let nan = d.join("nan.exr");
    exr::prelude::write_rgba_file(&nan, 24, 16, |x, y| {
        if (x, y) == (3, 2) {
            (f32::NAN, 0.0, 0.0, 1.0)
        } else {
            (0.0, 0.0, 0.0, 1.0)
        }
    })
    .unwrap();
    assert_error(
        &run(&[&exr, nan.to_str().unwrap()]),
        &["nan.exr", "(3, 2)", "NaN"],
    );
    // Bad option values.
    assert_error(
        &run(&[&good, &good, "--flip-percentile", "99:0.1"]),
        &["fraction"],
    );
    assert_error(&run(&[&good, &good, "--flip-percentile", "0.99"]), &["P:T"]);
    assert_error(
        &run(&[&good, &good, "--failpercent", "200"]),
        &["failpercent"],
    );
    let o = run(&[&good, &good, "--alpha", "0.05"]); // clap: --alpha needs --variance
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    // A variance image of another size.
    let var = write(d, "var.exr", &Image::new(2, 2, [0.0; 4]), Encoding::Linear);
    assert_error(
        &run(&[&good, &good, "--variance", &var]),
        &["variance", "2 x 2"],
    );
}

#[test]
fn an_unwritable_heatmap_is_an_error_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.exr", &gradient(), Encoding::Linear);
    let target: PathBuf = dir.path().join("no-such-dir").join("heat.png");
    assert_error(
        &run(&[&a, &a, "--heatmap", target.to_str().unwrap()]),
        &["heat map"],
    );
    assert!(!target.exists());
    // Wrong extension for the heat map.
    let txt = dir.path().join("heat.txt");
    assert_error(
        &run(&[&a, &a, "--heatmap", txt.to_str().unwrap()]),
        &["heat.txt"],
    );
    assert!(!txt.exists());
}

#[test]
fn help_lists_the_options() {
    let o = bin().args(["diff", "--help"]).output().unwrap();
    assert_eq!(code(&o), 0);
    let h = stdout(&o);
    for opt in [
        "--fail",
        "--failpercent",
        "--hardfail",
        "--allowfailures",
        "--edge-tolerance",
        "--variance",
        "--alpha",
        "--mask",
        "--heatmap",
        "--json",
        "--encoding",
        "--ref-encoding",
        "--test-encoding",
        "--flip",
        "--flip-mean",
        "--flip-percentile",
    ] {
        assert!(h.contains(opt), "--help lacks {opt}");
    }
}

#[test]
fn the_flip_fixture_pair_from_the_command_line() {
    let o = run(&[
        &fixture("flip_ref.png"),
        &fixture("flip_test.png"),
        "--encoding",
        "srgb",
        "--flip",
        "--json",
    ]);
    assert_eq!(code(&o), 1);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let m = j["flip_mean"].as_f64().unwrap();
    // The library test checks the value against flip-evaluator; here, that the CLI reads the
    // pair as sRGB and reports it (the pair read as linear gives a different mean).
    let o2 = run(&[
        &fixture("flip_ref.png"),
        &fixture("flip_test.png"),
        "--flip",
        "--json",
    ]);
    let j2: serde_json::Value = serde_json::from_slice(&o2.stdout).unwrap();
    assert_ne!(j2["flip_mean"].as_f64().unwrap(), m);
    let text = std::fs::read_to_string(fixture("flip_pair.toml")).unwrap();
    let want = text.parse::<toml::Table>().unwrap()["mean"]
        .as_float()
        .unwrap();
    let tol = phong_oracle::tolerance::FLIP_FIXTURE_TOL;
    assert!(
        (m - want).abs() <= tol,
        "CLI FLIP mean {m}, fixture {want}, bound {tol:e}"
    );
}
