//! Fixture references: every scene in [`FIXTURES`] re-renders bit-identically to its committed
//! EXR under `fixtures/reference/`, and a deliberately wrong render fails the same check.
//!
//! Comparison tier: *exact*. The EXR stores f32, so the definition of "identical" is: the f64
//! render narrowed to f32, bit for bit, equals the stored f32 (the one place where narrowing is
//! the comparison's definition, because it is the file format's precision).
//!
//! References change only on request: `PHONG_ORACLE_BLESS=1 cargo test --test render_fixtures`
//! rewrites them and their provenance in `fixtures/reference/README.md`. On a mismatch the test
//! writes actual, expected and a diff heat map under `tests/output/` and prints the paths.

use phong_oracle::image_io::{self, Image};
use phong_oracle::reference::{Deviation, RenderOptions, render};
use phong_oracle::scene::{Encoding, load_scene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The fixture scenes (under `fixtures/scenes/`), each rendered with default options.
const FIXTURES: &[&str] = &[
    "icosphere",
    "cube_two_lights",
    "colored_two_lights",
    "near_plane",
    "grid_2x2",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scene_path(name: &str) -> PathBuf {
    root().join("fixtures/scenes").join(format!("{name}.toml"))
}

fn reference_path(name: &str) -> PathBuf {
    root()
        .join("fixtures/reference")
        .join(format!("{name}.exr"))
}

fn blessing() -> bool {
    std::env::var("PHONG_ORACLE_BLESS").is_ok_and(|v| v == "1")
}

/// The f32 bits an EXR of `img` holds.
fn f32_bits(img: &Image) -> Vec<[u32; 4]> {
    img.pixels
        .iter()
        .map(|p| p.map(|v| (v as f32).to_bits()))
        .collect()
}

/// Exact check of `actual` against the stored reference of `name`; on failure writes the
/// evidence under `tests/output/` and returns a report naming it.
fn check(name: &str, actual: &Image) -> Result<(), String> {
    let path = reference_path(name);
    let expected = image_io::read(&path, Encoding::Linear).map_err(|e| {
        format!("{e}\n(create it with PHONG_ORACLE_BLESS=1 cargo test --test render_fixtures)")
    })?;
    if (expected.width, expected.height) != (actual.width, actual.height) {
        return Err(format!(
            "{name}: size {}x{} but the reference is {}x{}",
            actual.width, actual.height, expected.width, expected.height
        ));
    }
    let a = f32_bits(actual);
    let e = f32_bits(&expected);
    let differing: Vec<usize> = (0..a.len()).filter(|&i| a[i] != e[i]).collect();
    if differing.is_empty() {
        return Ok(());
    }
    let w = actual.width as usize;
    let mut max = 0.0f64;
    let mut heat = Image::new(actual.width, actual.height, [0.0, 0.0, 0.0, 1.0]);
    for &i in &differing {
        let d = (0..4)
            .map(|c| (actual.pixels[i][c] - expected.pixels[i][c]).abs())
            .fold(0.0, f64::max);
        max = max.max(d);
        heat.pixels[i] = [d, d, d, 1.0];
    }
    for &i in &differing {
        // Scale so the largest difference is white; any difference at all is at least dark grey.
        let v = (heat.pixels[i][0] / max).max(0.25);
        heat.pixels[i] = [v, v, v, 1.0];
    }
    let out = root().join("tests/output");
    let _ = std::fs::create_dir_all(&out);
    let files = [
        (out.join(format!("{name}.actual.exr")), actual),
        (out.join(format!("{name}.expected.exr")), &expected),
        (out.join(format!("{name}.diff.png")), &heat),
    ];
    let mut report = String::new();
    let i = differing[0];
    let _ = write!(
        report,
        "{name}: {} of {} pixels differ from {} (max difference {max:.3e}); first at ({}, {}): \
         actual {:?}, expected {:?}",
        differing.len(),
        a.len(),
        path.display(),
        i % w,
        i / w,
        actual.pixels[i],
        expected.pixels[i]
    );
    for (p, img) in files {
        match image_io::write(&p, img, Encoding::Linear) {
            Ok(()) => {
                let _ = write!(report, "\n  wrote {}", p.display());
            }
            Err(e) => {
                let _ = write!(report, "\n  could not write evidence: {e}");
            }
        }
    }
    Err(report)
}

fn render_fixture(name: &str, opts: &RenderOptions) -> Image {
    let scene = load_scene(&scene_path(name)).unwrap_or_else(|e| panic!("{e}"));
    render(&scene, opts)
}

fn git_head() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(root())
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

fn bless(renders: &[(&str, Image)]) {
    let mut manifest = String::from(
        "# Reference renders\n\n\
         Linear f32 RGBA EXRs (alpha = coverage) of the scenes in `fixtures/scenes/`, made by the\n\
         f64 reference renderer with default options (`phong-oracle render SCENE -o NAME.exr`).\n\
         `cargo test --test render_fixtures` requires every re-render, narrowed to f32, to equal\n\
         these bit for bit. They change only on request:\n\n\
         ```\nPHONG_ORACLE_BLESS=1 cargo test --test render_fixtures\n```\n\n\
         which rewrites them and this file. Review the images before committing a re-bless.\n\n\
         | image | scene | size | samples per pixel | blessed at commit |\n\
         | --- | --- | --- | --- | --- |\n",
    );
    let head = git_head();
    for (name, img) in renders {
        let path = reference_path(name);
        image_io::write(&path, img, Encoding::Linear).unwrap_or_else(|e| panic!("{e}"));
        let scene = load_scene(&scene_path(name)).unwrap_or_else(|e| panic!("{e}"));
        let _ = writeln!(
            manifest,
            "| `{name}.exr` | `fixtures/scenes/{name}.toml` | {} x {} | {} | {head} (+ working tree) |",
            img.width, img.height, scene.render.samples_per_pixel
        );
    }
    std::fs::write(root().join("fixtures/reference/README.md"), manifest).unwrap();
}

#[test]
fn every_fixture_re_renders_bit_identically() {
    let renders: Vec<(&str, Image)> = FIXTURES
        .iter()
        .map(|n| (*n, render_fixture(n, &RenderOptions::default())))
        .collect();
    for (name, img) in &renders {
        assert!(
            img.pixels.iter().flatten().all(|v| v.is_finite()),
            "{name}: non-finite value"
        );
    }
    if blessing() {
        bless(&renders);
        eprintln!("blessed {} references", renders.len());
        return;
    }
    let failures: Vec<String> = renders
        .iter()
        .filter_map(|(n, img)| check(n, img).err())
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_deliberately_wrong_render_fails_the_fixture_check() {
    if blessing() {
        return;
    }
    // Flipped face normals turn the lit faces of the cube dark.
    let wrong = render_fixture(
        "cube_two_lights",
        &RenderOptions {
            deviations: Deviation::FlippedNormals.into(),
            ..Default::default()
        },
    );
    let err = check("cube_two_lights", &wrong).expect_err("flipped normals must fail");
    assert!(err.contains("pixels differ"), "{err}");
    // Half a pixel of sampling shift on the grid moves only its edge pixels: still caught.
    let shifted = render_fixture(
        "grid_2x2",
        &RenderOptions {
            deviations: Deviation::PixelCornerSampling.into(),
            ..Default::default()
        },
    );
    assert!(check("grid_2x2", &shifted).is_err());
    // One ulp of f32 in one pixel is caught too: the tier is exact.
    let mut nudged = render_fixture("near_plane", &RenderOptions::default());
    let p = &mut nudged.pixels[64 * 128 + 64];
    p[0] = f32::from_bits((p[0] as f32).to_bits() + 1) as f64;
    assert!(check("near_plane", &nudged).is_err());
}

/// The icosphere of `fixtures/scenes/icosphere.obj`, from the library's generator
/// (`phong_oracle::bench::scenes::icosphere`): an icosahedron subdivided `levels` times, vertices on
/// the unit sphere, `vn` = the unit position, faces counter-clockwise from outside.
fn icosphere_obj(levels: u32) -> String {
    let (v, f) = phong_oracle::bench::scenes::icosphere(levels);
    for [a, b, c] in &f {
        let n = (v[*a] - v[*c]).cross(v[*b] - v[*c]);
        assert!(n.dot(v[*a] + v[*b] + v[*c]) > 0.0, "face wound inward");
    }
    let header = [
        format!(
            "Icosphere: icosahedron subdivided {levels} times, {} vertices, {} faces; vn = unit position.",
            v.len(),
            f.len()
        ),
        "Generated by `cargo test --test render_fixtures -- --ignored generate_icosphere`."
            .to_string(),
    ];
    phong_oracle::bench::scenes::icosphere_obj(levels, &header)
}

const ICOSPHERE_LEVELS: u32 = 3;

fn icosphere_path() -> PathBuf {
    root().join("fixtures/scenes/icosphere.obj")
}

#[test]
#[ignore = "writes fixtures/scenes/icosphere.obj; run on purpose"]
fn generate_icosphere() {
    std::fs::write(icosphere_path(), icosphere_obj(ICOSPHERE_LEVELS)).unwrap();
}

#[test]
fn the_committed_icosphere_is_the_generators_output() {
    let committed = std::fs::read_to_string(icosphere_path()).unwrap();
    assert!(
        committed == icosphere_obj(ICOSPHERE_LEVELS),
        "{} differs from its generator; regenerate with \
         `cargo test --test render_fixtures -- --ignored generate_icosphere`",
        Path::new("fixtures/scenes/icosphere.obj").display()
    );
}
