//! `phong-oracle render --renderer fast [--explain] [--json]` end to end on the built binary,
//! and the fast image of every fixture scene against the reference image (`diff` gates).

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

/// `render SCENE -o OUT --renderer fast EXTRA...`.
fn render_fast(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--renderer",
        "fast",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A fast render of fixture `name` with `--explain` and `extra`, which must succeed.
fn explained(name: &str, extra: &[&str]) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.png");
    let args: Vec<&str> = extra.iter().copied().chain(["--explain"]).collect();
    let o = render_fast(&fixture(name), &out, &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    o
}

/// The `--explain` text (stderr) of a fast render of fixture `name`, which must succeed.
fn explain(name: &str) -> String {
    text(&explained(name, &[]).stderr)
}

#[test]
fn renders_with_the_fast_renderer_and_explains_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.png");
    let scene = fixture("tutorial7.toml");
    let o = render_fast(&scene, &out, &["--explain"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(out.is_file());
    let e = text(&o.stderr);
    for want in [
        "fast renderer plan",
        "used    specular",
        "skipped attenuation",
        "kernel",
        "simd",
    ] {
        assert!(e.contains(want), "--explain lacks {want:?}: {e}");
    }
    assert!(text(&o.stdout).contains("fast"));
    let o = render_fast(&scene, &out, &["--json", "--explain"]);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["renderer"], "fast");
    assert_eq!(v["covered_pixels"].as_u64().map(|c| c > 0), Some(true));
    assert!(
        v["plan"]["effects"]
            .as_array()
            .is_some_and(|a| a.len() == 8),
        "{v}"
    );
    // tutorial7's object is one open triangle: its back faces are drawn, and the plan says why.
    assert_eq!(v["plan"]["back_faces"][0]["skipped"], false, "{v}");
    assert!(
        v["plan"]["back_faces"][0]["why"]
            .as_str()
            .is_some_and(|w| w.starts_with("drawn: not a closed surface")),
        "{v}"
    );
}

/// `--explain` says how each specular exponent is raised (colored_two_lights: n = 40 and 5, both
/// integers, so by repeated squaring), in text and as `"pow"` in the JSON plan.
#[test]
fn explains_how_each_specular_exponent_is_raised() {
    let e = explain("colored_two_lights.toml");
    assert!(
        e.contains("  pow        n = 40 (gold): repeated squaring, 7 multiplication(s)\n             n = 5 (teal): repeated squaring, 4 multiplication(s)\n"),
        "{e}"
    );
    let o = explained("colored_two_lights.toml", &["--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["plan"]["pow"].as_array().map(|a| a.len()), Some(2), "{v}");
}

/// `--explain` names the objects whose hidden back faces are skipped (the icosphere fixture: a
/// closed sphere seen from outside).
#[test]
fn explains_which_back_faces_are_skipped() {
    let e = explain("icosphere.toml");
    assert!(
        e.contains("back faces\n    object 0: skipped: closed and star-shaped"),
        "{e}"
    );
}

#[test]
fn bad_options_exit_2_without_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.exr");
    let scene = fixture("tutorial7.toml");
    let o = render_fast(&scene, &out, &["--spp", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).starts_with("error: "),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists());
}

#[test]
fn every_fixture_scene_renders_fast_close_to_the_reference() {
    // The fast image of each fixture passes `diff` against the reference image with the edge
    // tolerance (coverage may differ within snapping distance of an edge: 1 px) and a mean error
    // gate of 1e-3 (the per-mode bounds are per-sample; this is the end-to-end smoke test).
    let dir = tempfile::tempdir().unwrap();
    for f in std::fs::read_dir(fixture("")).unwrap() {
        let p = f.unwrap().path();
        if p.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let r = dir.path().join("r.exr");
        let t = dir.path().join("f.exr");
        let o = run(&["render", p.to_str().unwrap(), "-o", r.to_str().unwrap()]);
        if o.status.code() != Some(0) {
            continue; // not a scene the reference renders (e.g. a BSP exercise)
        }
        let o = render_fast(&p, &t, &[]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}: {}",
            p.display(),
            text(&o.stderr)
        );
        let o = run(&[
            "diff",
            r.to_str().unwrap(),
            t.to_str().unwrap(),
            "--edge-tolerance",
            "1",
            "--fail",
            "0.02",
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_default();
        assert_eq!(o.status.code(), Some(0), "{}: {v}", p.display());
        assert!(
            v["mean"].as_f64().is_some_and(|m| m < 1e-3),
            "{}: {v}",
            p.display()
        );
    }
}

#[test]
fn writes_the_files_that_the_f64_image_gives() {
    // `render --renderer fast` renders into the image that its output holds: the 8-bit codes for
    // a PNG with the `linear` encoding, f32 values for an EXR, the f64 image only for an sRGB
    // PNG. Each file must be byte for byte the one that `image_io::write` of the f64 image gives
    // (`fast::Prepared::render`, the library's own image), and `covered_pixels` that image's
    // count of pixels with alpha > 0. Scenes: one sample a pixel (tutorial7), four with
    // fractional alpha at the edges (colored_two_lights), and both again with `--spp 9` and
    // `--spp 256` (where a pixel with one sample covered has alpha 1/256, the 8-bit code 1: the
    // smallest coverage the count must see), in each encoding.
    use phong_oracle::fast::{FastOptions, Prepared};
    use phong_oracle::image_io;
    use phong_oracle::scene::{self, Encoding};
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(fixture("icosphere.obj"), dir.path().join("icosphere.obj")).unwrap();
    let mut checked = 0;
    for name in ["tutorial7.toml", "colored_two_lights.toml"] {
        for srgb in [false, true] {
            // The scene in a temporary directory beside the mesh it names, with `encoding =
            // "srgb"` set in its [render] table for the sRGB case.
            let src = std::fs::read_to_string(fixture(name)).unwrap();
            assert!(src.contains("\n[render]\n"), "{name}: no [render] table");
            let toml = if srgb {
                src.replace("\n[render]\n", "\n[render]\nencoding = \"srgb\"\n")
            } else {
                src
            };
            let path = dir.path().join(name);
            std::fs::write(&path, toml).unwrap();
            let sc = scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(sc.render.encoding == Encoding::Srgb, srgb, "{name}");
            for spp in [None, Some(9), Some(256)] {
                let opts = FastOptions {
                    spp,
                    ..Default::default()
                };
                let want = Prepared::new(&sc).render(&opts).unwrap();
                let want_covered = want.pixels.iter().filter(|p| p[3] > 0.0).count();
                for ext in ["png", "exr"] {
                    let ours = dir.path().join(format!("cli.{ext}"));
                    let lib = dir.path().join(format!("lib.{ext}"));
                    let spp_arg = spp.map(|n| n.to_string());
                    let mut extra = vec!["--json"];
                    if let Some(n) = &spp_arg {
                        extra.extend(["--spp", n]);
                    }
                    let o = render_fast(&path, &ours, &extra);
                    assert_eq!(o.status.code(), Some(0), "{name}: {}", text(&o.stderr));
                    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                    image_io::write(&lib, &want, sc.render.encoding).unwrap();
                    let what = format!("{name}, srgb {srgb}, spp {spp:?}, .{ext}");
                    assert!(
                        std::fs::read(&ours).unwrap() == std::fs::read(&lib).unwrap(),
                        "{what}: the CLI's file differs from image_io::write of the f64 image"
                    );
                    assert_eq!(v["covered_pixels"], want_covered, "{what}");
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 24);
}
