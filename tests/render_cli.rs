//! `phong-oracle render` end to end on the built binary: images written, `--json`, and bad
//! input (unwritable output, unknown extension, zero or absurd image sizes, bad --spp,
//! unavailable renderer or visibility) exiting 2 with a clear message and no file left behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/scenes")
        .join(name)
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run phong-oracle")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Names of every entry in `dir` (to check nothing, not even a temporary file, is left).
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn assert_error(o: &Output, needles: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let e = stderr(o);
    assert!(e.starts_with("error: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "expected {n:?} in: {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn renders_exr_and_png_and_reports_json() {
    let dir = tempfile::tempdir().unwrap();
    let scene = fixture("cube_two_lights.toml");
    let exr = dir.path().join("cube.exr");
    let png = dir.path().join("cube.png");
    let o = run(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        exr.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(j["width"], 128);
    assert_eq!(j["height"], 128);
    assert_eq!(j["renderer"], "reference");
    assert_eq!(j["shading"], "flat");
    assert_eq!(j["spp"], 1);
    assert!(j["covered_pixels"].as_u64().unwrap() > 1000);
    assert!(j["time_ms"].as_f64().unwrap() >= 0.0);
    let img = phong_oracle::image_io::read(&exr, phong_oracle::scene::Encoding::Linear).unwrap();
    assert_eq!((img.width, img.height), (128, 128));
    // PNG with overrides; the human summary names them.
    let o = run(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--shading",
        "gouraud",
        "--spp",
        "4",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("gouraud") && out.contains("4 spp"), "{out}");
    assert_eq!(listing(dir.path()), vec!["cube.exr", "cube.png"]);
}

#[test]
fn help_lists_the_options() {
    let o = run(&["render", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    let h = String::from_utf8_lossy(&o.stdout);
    for opt in [
        "--output",
        "--renderer",
        "--shading",
        "--visibility",
        "--spp",
        "--explain",
        "--json",
    ] {
        assert!(h.contains(opt), "{opt} missing from:\n{h}");
    }
}

#[test]
fn unwritable_outputs_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let scene = fixture("grid_2x2.toml");
    let scene = scene.to_str().unwrap();
    // The parent is a regular file (root can write anywhere else, so permissions can't be used).
    std::fs::write(dir.path().join("file.txt"), "x").unwrap();
    let under_file = dir.path().join("file.txt/out.exr");
    assert_error(
        &run(&["render", scene, "-o", under_file.to_str().unwrap()]),
        &["out.exr", "cannot write"],
    );
    // A missing directory.
    let missing = dir.path().join("no/such/dir/out.png");
    assert_error(
        &run(&["render", scene, "-o", missing.to_str().unwrap()]),
        &["cannot write"],
    );
    // The output is an existing directory.
    std::fs::create_dir(dir.path().join("taken.exr")).unwrap();
    let taken = dir.path().join("taken.exr");
    assert_error(
        &run(&["render", scene, "-o", taken.to_str().unwrap()]),
        &["taken.exr", "directory"],
    );
    // Unknown extension.
    let jpg = dir.path().join("out.jpg");
    assert_error(
        &run(&["render", scene, "-o", jpg.to_str().unwrap()]),
        &["out.jpg", "extension"],
    );
    assert_eq!(listing(dir.path()), vec!["file.txt", "taken.exr"]);
}

fn scene_with_size(dir: &Path, w: u64, h: u64) -> PathBuf {
    let p = dir.join(format!("s{w}x{h}.toml"));
    std::fs::write(
        &p,
        format!(
            "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 40\n\
             width = {w}\nheight = {h}\n[[material]]\nname = \"m\"\nkd = 1\n\
             [[object]]\nmaterial = \"m\"\ntriangles = [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]]\n"
        ),
    )
    .unwrap();
    p
}

#[test]
fn zero_and_absurd_image_sizes_are_errors_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.exr");
    let out = out.to_str().unwrap();
    for (w, h, field, words) in [
        (0, 64, "camera.width", "must be in 1..=16384"),
        (64, 0, "camera.height", "must be in 1..=16384"),
        (100_000, 64, "camera.width", "must be in 1..=16384"),
        // Each side allowed, but 16384 x 16384 = 2^28 pixels is over MAX_IMAGE_PIXELS = 2^26.
        (16384, 16384, "camera.width", "over the limit"),
    ] {
        let scene = scene_with_size(dir.path(), w, h);
        let o = run(&["render", scene.to_str().unwrap(), "-o", out]);
        // The message starts FILE:LINE: field `...`.
        let name = scene.file_name().unwrap().to_str().unwrap();
        assert_error(&o, &[name, &format!("field `{field}`"), words]);
        let line = stderr(&o)
            .split(name)
            .nth(1)
            .and_then(|r| r.split(':').nth(1))
            .unwrap_or("")
            .to_string();
        assert!(
            line.parse::<u32>().is_ok(),
            "no line number in {}",
            stderr(&o)
        );
    }
    assert!(!Path::new(out).exists());
    assert!(listing(dir.path()).iter().all(|n| n.ends_with(".toml")));
}

#[test]
fn bad_options_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.exr");
    let out = out.to_str().unwrap();
    let scene = fixture("grid_2x2.toml");
    let scene = scene.to_str().unwrap();
    assert_error(
        &run(&["render", scene, "-o", out, "--spp", "3"]),
        &["--spp 3", "square"],
    );
    assert_error(
        &run(&["render", scene, "-o", out, "--spp", "1024"]),
        &["--spp 1024"],
    );
    let missing = dir.path().join("missing.toml");
    assert_error(
        &run(&["render", missing.to_str().unwrap(), "-o", out]),
        &["missing.toml"],
    );
    // clap's own errors (unknown value) also exit 2.
    let o = run(&["render", scene, "-o", out, "--shading", "toon"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!Path::new(out).exists());
}
