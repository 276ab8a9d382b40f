//! `gen`, `export` and `check` as a renderer author uses them, against renderers written
//! separately from the reference: `scripts/toy_renderer.py` (an independent pure-Python
//! rasterizer of the JSON scene, with switchable classic bugs), the project's own f32 rasterizer
//! run as an external command, and shell one-liners that crash, hang or write garbage.
//!
//! The Python tests need `python3` (any CPython from 3.9; no packages); where it is missing they
//! print that they were skipped and why.

use phong_oracle::check::generate::generate;
use phong_oracle::check::profile::{BUILTIN, HardCase, LightKind, Profile, ProjectionKind, Shape};
use phong_oracle::check::{CaseFiles, OutFormat, write_case};
use phong_oracle::reference::render::{RenderOptions, render};
use phong_oracle::scene::{Encoding, FlatColor, Shading, SpecularModel, Visibility};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_phong-oracle")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn python() -> Option<&'static str> {
    let ok = Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("SKIPPED: python3 is not on PATH; the toy renderer's checks need it");
    }
    ok.then_some("python3")
}

/// Runs `check` with `args`; returns the exit code and the JSON report.
fn check(renderer: &str, out: &Path, args: &[&str]) -> (i32, Value) {
    let o = Command::new(bin())
        .args(["check", "--renderer", renderer, "--json", "--out"])
        .arg(out)
        .args(args)
        .output()
        .expect("runs");
    let code = o.status.code().unwrap_or(-1);
    let json: Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "check printed no JSON ({e}); exit {code}; stderr: {}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    (code, json)
}

fn toy(bugs: &[&str]) -> String {
    let mut s = format!(
        "python3 {} {{json}} {{out}}",
        shell_quote(&root().join("scripts/toy_renderer.py").display().to_string())
    );
    for b in bugs {
        s += &format!(" --bug {b}");
    }
    s
}

fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

#[test]
fn the_same_seed_gives_the_same_files() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for d in [a.path(), b.path()] {
        let s = Command::new(bin())
            .args(["gen", "--seed", "5", "--count", "25", "--profile", "full"])
            .arg(d)
            .status()
            .unwrap();
        assert!(s.success());
    }
    let mut names: Vec<_> = std::fs::read_dir(a.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(names.len() >= 50, "{} files", names.len());
    for n in &names {
        let (x, y) = (
            std::fs::read_to_string(a.path().join(n)).unwrap(),
            std::fs::read_to_string(b.path().join(n)).unwrap(),
        );
        // The JSON names the scene file it came from, which is in another folder.
        let strip = |s: &str| {
            s.lines()
                .filter(|l| !l.contains("\"source\""))
                .collect::<Vec<_>>()
                .join("\n")
        };
        if strip(&x) != strip(&y) {
            let line = strip(&x)
                .lines()
                .zip(strip(&y).lines())
                .position(|(p, q)| p != q);
            panic!("{n:?} differs (first at line {line:?})");
        }
    }
    // Case i does not depend on the count: the first case of 25 is the first case of 1.
    let c = tempfile::tempdir().unwrap();
    Command::new(bin())
        .args(["gen", "--seed", "5", "--count", "1", "--profile", "full"])
        .arg(c.path())
        .status()
        .unwrap();
    assert_eq!(
        std::fs::read_to_string(a.path().join("case-00000.toml")).unwrap(),
        std::fs::read_to_string(c.path().join("case-00000.toml")).unwrap()
    );
}

#[test]
fn every_generated_scene_loads_and_renders() {
    let dir = tempfile::tempdir().unwrap();
    for (name, _) in BUILTIN {
        let p = Profile::resolve(name).unwrap();
        for i in 0..120 {
            let g = generate(&p, 11, i);
            let files = CaseFiles::new(dir.path(), &format!("{name}-{i}"), OutFormat::Png);
            let scene =
                write_case(&g.case, &files).unwrap_or_else(|e| panic!("{name} case {i}: {e}"));
            assert!(scene.camera.width >= p.width[0] && scene.camera.width <= p.width[1]);
            assert!(scene.triangles.len() <= p.max_triangles as usize);
            let img = render(&scene, &RenderOptions::default());
            assert!(
                img.pixels.iter().flatten().all(|v| v.is_finite()),
                "{name} case {i}: a non-finite value"
            );
            // The JSON beside it is the export of the scene.
            let j: Value =
                serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();
            assert_eq!(
                j["triangles"].as_array().unwrap().len(),
                scene.triangles.len()
            );
        }
    }
}

/// The features a profile allows, by the names the generator reports.
fn allowed(p: &Profile) -> Vec<&'static str> {
    let mut v = Vec::new();
    for s in &p.shapes {
        v.push(match s {
            Shape::Triangle => "shape_triangle",
            Shape::Tiling => "shape_tiling",
            Shape::Sphere => "shape_sphere",
            Shape::NearCrossing => "shape_near_crossing",
            Shape::Needle => "shape_needle",
        });
    }
    for s in &p.shading {
        v.push(match s {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        });
    }
    if p.shading.contains(&Shading::Flat) {
        for f in &p.flat_color {
            v.push(match f {
                FlatColor::Centroid => "flat_centroid",
                FlatColor::ProvokingVertex => "flat_provoking_vertex",
            });
        }
    }
    for s in &p.specular {
        v.push(match s {
            SpecularModel::Phong => "specular_phong",
            SpecularModel::Blinn => "specular_blinn",
        });
    }
    for s in &p.visibility {
        v.push(match s {
            Visibility::ZBuffer => "zbuffer",
            Visibility::Bsp => "bsp",
        });
    }
    for s in &p.encoding {
        v.push(match s {
            Encoding::Linear => "encoding_linear",
            Encoding::Srgb => "encoding_srgb",
        });
    }
    for s in &p.projection {
        v.push(match s {
            ProjectionKind::Perspective => "perspective",
            ProjectionKind::Orthographic => "orthographic",
        });
    }
    if p.lights[1] > 0 {
        for k in &p.light_kinds {
            v.push(match k {
                LightKind::Point => "point_light",
                LightKind::Directional => "directional_light",
            });
        }
    }
    if p.lights[1] > 1 {
        v.push("several_lights");
    }
    if p.objects[1] > 1 {
        v.push("several_objects");
    }
    if p.attenuation && p.light_kinds.contains(&LightKind::Point) {
        v.push("attenuation");
    }
    if p.clamp.contains(&true) {
        v.push("clamp");
    }
    if p.clamp.contains(&false) {
        v.push("no_clamp");
    }
    if p.two_sided.contains(&true) {
        v.push("two_sided");
    }
    if p.samples_per_pixel.contains(&1) {
        v.push("one_sample");
    }
    if p.samples_per_pixel.iter().any(|&s| s > 1) {
        v.push("supersampled");
    }
    if p.meshes && p.max_triangles > 1 {
        v.push("mesh_obj");
    }
    v.push("inline_triangles");
    if p.coloured {
        v.extend(["coloured_albedo", "specular_color"]);
    }
    if p.ambient {
        v.push("ambient");
    }
    if p.background {
        v.push("background");
    }
    if p.per_object_shading {
        v.push("per_object_shading");
    }
    let pow2 = |r: [u32; 2]| {
        [4, 8, 16, 32, 64, 128, 256]
            .iter()
            .any(|s| (r[0]..=r[1]).contains(s))
    };
    if p.projection.contains(&ProjectionKind::Orthographic)
        && p.shapes.contains(&Shape::Tiling)
        && pow2(p.width)
        && pow2(p.height)
    {
        v.push("exact_grid");
    }
    for h in &p.hard_cases {
        v.push(match h {
            HardCase::GrazingLight => "hard_grazing_light",
            HardCase::LargeExponent => "hard_large_exponent",
            HardCase::FarFromOrigin => "hard_far_from_origin",
        });
    }
    v
}

#[test]
fn each_profile_exercises_every_feature_it_allows_over_1000_cases() {
    for (name, _) in BUILTIN {
        let p = Profile::resolve(name).unwrap();
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for i in 0..1000 {
            for f in generate(&p, 2026, i).features {
                *counts.entry(f).or_default() += 1;
            }
        }
        let want = allowed(&p);
        let missing: Vec<&&str> = want.iter().filter(|f| !counts.contains_key(**f)).collect();
        eprintln!("profile {name}: {counts:?}");
        assert!(
            missing.is_empty(),
            "profile {name}: never generated {missing:?} in 1000 cases; counts {counts:?}"
        );
        // Nothing the profile forbids.
        let extra: Vec<&&str> = counts.keys().filter(|f| !want.contains(f)).collect();
        assert!(
            extra.is_empty(),
            "profile {name}: generated {extra:?}, which it does not allow"
        );
    }
}

#[test]
fn export_gives_the_flattened_scene() {
    let o = Command::new(bin())
        .args(["export", "--json"])
        .arg(root().join("fixtures/scenes/tutorial7.toml"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["format"], "phong-oracle-scene");
    assert_eq!(j["version"], 1);
    // The tutorial's triangle: (P1 - P3) x (P2 - P3) = (1, 1, 0) x (0, 2, 0) = (0, 0, 2).
    assert_eq!(
        j["triangles"][0]["face_normal"],
        serde_json::json!([0.0, 0.0, 1.0])
    );
    // Without --json it says what to add (exit 2).
    let o = Command::new(bin())
        .arg("export")
        .arg(root().join("fixtures/scenes/tutorial7.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--json"));
}

fn verdicts(j: &Value) -> BTreeMap<String, u64> {
    j["verdicts"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_u64().unwrap()))
        .collect()
}

#[test]
fn the_runner_survives_renderers_that_crash_hang_or_write_garbage() {
    let dir = tempfile::tempdir().unwrap();
    let pids = dir.path().join("pids");
    std::fs::create_dir(&pids).unwrap();
    let wrong_size = root().join("fixtures/diff/flip_ref.png");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "garbage",
            "sh -c 'head -c 3000 /dev/urandom > \"$1\"' sh {out} {scene}".into(),
            "unreadable output",
        ),
        (
            "text",
            "sh -c 'echo not a picture > \"$1\"' sh {out} {scene}".into(),
            "unreadable output",
        ),
        (
            "nothing",
            "sh -c 'exit 0' sh {out} {scene}".into(),
            "no output",
        ),
        (
            "exit-139",
            "sh -c 'exit 139' sh {out} {scene}".into(),
            "non-zero exit",
        ),
        (
            "segv",
            "sh -c 'kill -SEGV $$' sh {out} {scene}".into(),
            "crash",
        ),
        (
            "wrong-size",
            format!(
                "sh -c 'cp \"$2\" \"$1\"' sh {{out}} {} {{scene}}",
                shell_quote(&wrong_size.display().to_string())
            ),
            "wrong size",
        ),
        (
            "hang",
            format!(
                "sh -c 'sleep 1000 & echo $! > {}/$$; wait' sh {{out}} {{scene}}",
                pids.display()
            ),
            "timeout",
        ),
        (
            "missing-program",
            "/nonexistent/renderer {out} {scene}".into(),
            "not started",
        ),
    ];
    for (name, renderer, verdict) in cases {
        let out = dir.path().join(name);
        let (code, j) = check(
            &renderer,
            &out,
            &["--cases", "3", "--timeout", "2", "--shrink-steps", "4"],
        );
        assert_eq!(code, 1, "{name}: {j}");
        let v = verdicts(&j);
        assert_eq!(v.get(verdict), Some(&3), "{name}: verdicts {v:?}");
        // The failure is reported once, with its minimal scene written.
        let f = &j["failures"][0];
        assert_eq!(j["failures"].as_array().unwrap().len(), 1, "{name}");
        assert!(
            Path::new(f["minimal_scene"].as_str().unwrap()).is_file(),
            "{name}"
        );
        assert!(
            f["reproduce"]
                .as_str()
                .unwrap()
                .starts_with("phong-oracle check --renderer ")
        );
    }
    // The hanging renderer's child was killed with its process group.
    for e in std::fs::read_dir(&pids).unwrap() {
        let pid: i32 = std::fs::read_to_string(e.unwrap().path())
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        // Killed processes are reaped by init shortly after; a zombie is dead. SAFETY: kill with
        // signal 0 only asks whether the process exists.
        let running = || {
            let exists = unsafe { libc::kill(pid, 0) } == 0;
            let zombie = std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
                s.rsplit(')')
                    .next()
                    .is_some_and(|r| r.trim_start().starts_with('Z'))
            });
            exists && !zombie
        };
        let mut tries = 0;
        while running() && tries < 50 {
            std::thread::sleep(std::time::Duration::from_millis(100));
            tries += 1;
        }
        assert!(
            !running(),
            "the renderer's child {pid} outlived the timeout"
        );
    }
}

#[test]
fn usage_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        vec!["check", "--renderer", "render {scene}"],
        vec!["check", "--renderer", "render {out}"],
        vec![
            "check",
            "--renderer",
            "r {scene} {out}",
            "--profile",
            "no-such-profile",
        ],
        vec!["check", "--renderer", "r {scene} {out}", "--timeout", "0"],
        vec!["check", "--renderer", "r {scene} {out}", "--jobs", "0"],
        vec!["gen", "--seed", "1", "--count", "0", "x"],
    ] {
        let o = Command::new(bin())
            .args(&args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            String::from_utf8_lossy(&o.stderr).starts_with("error: "),
            "{args:?}"
        );
    }
}

#[test]
fn the_fast_path_as_an_external_command_passes_at_the_f32_preset() {
    let dir = tempfile::tempdir().unwrap();
    let renderer = format!(
        "{} render {{scene}} -o {{out}} --renderer fast",
        shell_quote(bin())
    );
    for profile in ["standard", "full"] {
        let (code, j) = check(
            &renderer,
            &dir.path().join(profile),
            &["--cases", "200", "--profile", profile, "--seed", "7"],
        );
        assert_eq!(code, 0, "{profile}: {:#}", j["failures"]);
        assert_eq!(j["passed"], 200);
    }
    // EXR output is judged at f32 rounding instead of 8-bit codes.
    let (code, j) = check(
        &renderer,
        &dir.path().join("exr"),
        &["--cases", "100", "--format", "exr", "--seed", "8"],
    );
    assert_eq!(code, 0, "{:#}", j["failures"]);
}

#[test]
fn the_independent_toy_renderer_passes_at_the_f32_preset() {
    if python().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (code, j) = check(&toy(&[]), dir.path(), &["--cases", "200", "--seed", "3"]);
    assert_eq!(code, 0, "{:#}", j["failures"]);
    assert_eq!(j["passed"], 200);
    eprintln!("toy renderer, 200 cases: {}", j["time_per_case_ms"]);
}

/// Each classic bug of the toy renderer is found, shrunk, and named where the catalogue has it.
#[test]
fn each_bug_of_the_toy_renderer_is_found_shrunk_and_named() {
    if python().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Edges exactly through samples: orthographic tilings on the sample lattice.
    let lattice = dir.path().join("lattice.toml");
    std::fs::write(
        &lattice,
        "projection = [\"orthographic\"]\nshapes = [\"tiling\"]\nobjects = [1, 2]\nhard_cases = []\n\
         width = [16, 32]\nheight = [16, 32]\n",
    )
    .unwrap();
    let lattice = lattice.display().to_string();
    // (bug, profile, the identity expected: the catalogue mistake, or the verdict's detail).
    let bugs: [(&str, &str, &str); 13] = [
        (
            "lv_instead_of_rv",
            "minimal",
            "wrong image: lv_instead_of_rv",
        ),
        ("y_flipped", "minimal", "wrong image: y_flipped"),
        (
            "no_diffuse_clamp",
            "raster-course",
            "wrong image: no_diffuse_clamp",
        ),
        (
            "pixel_corner_sampling",
            "minimal",
            "wrong image: pixel_corner_sampling",
        ),
        (
            "unnormalized_normals",
            "raster-course",
            "wrong image: unnormalized_normals",
        ),
        (
            "light_vector_reversed",
            "minimal",
            "wrong image: light_vector_reversed",
        ),
        ("missing_ambient", "minimal", "wrong image: missing_ambient"),
        ("top_left_violation", &lattice, "wrong image: unexplained"),
        ("viewport_off_by_one", "minimal", "wrong image:"),
        ("crash_on_directional", "raster-course", "crash: SIGSEGV"),
        ("hang_on_many_lights", "raster-course", "timeout"),
        ("garbage_output", "minimal", "unreadable output"),
        ("no_output", "minimal", "no output"),
    ];
    let mut table = Vec::new();
    for (bug, profile, want) in bugs {
        let (code, j) = check(
            &toy(&[bug]),
            &dir.path().join(bug),
            &[
                "--cases",
                "40",
                "--seed",
                "5",
                "--profile",
                profile,
                "--timeout",
                if bug.starts_with("hang") { "1" } else { "10" },
                "--shrink-steps",
                "150",
                "--shrink-seconds",
                "30",
            ],
        );
        assert_eq!(code, 1, "{bug}: not found in 40 cases");
        let failures = j["failures"].as_array().unwrap();
        let f = failures
            .iter()
            .find(|f| f["description"].as_str().unwrap().starts_with(want))
            .unwrap_or_else(|| {
                let got: Vec<&str> = failures
                    .iter()
                    .map(|f| f["description"].as_str().unwrap())
                    .collect();
                panic!("{bug}: no failure \"{want}...\" among {got:?}")
            });
        assert_eq!(
            f["reproduced"], true,
            "{bug}: the re-run failed differently"
        );
        let minimal: Value = serde_json::from_str(
            &std::fs::read_to_string(f["minimal_json"].as_str().unwrap()).unwrap(),
        )
        .unwrap();
        let tris = minimal["triangles"].as_array().unwrap().len();
        let lights = minimal["lights"].as_array().unwrap().len();
        let (w, h) = (
            minimal["camera"]["width"].as_u64().unwrap(),
            minimal["camera"]["height"].as_u64().unwrap(),
        );
        table.push(format!(
            "{bug}: {} -> {tris} triangles, {lights} lights, {w} x {h}",
            f["description"]
        ));
        // Shrinking reached a small scene: a few triangles at most, a light only where the bug
        // needs lights, no more than 16 x 16 pixels where the image's content decides.
        assert!(tris <= 4, "{bug}: {tris} triangles left");
        assert!(lights <= 3, "{bug}: {lights} lights left");
    }
    eprintln!("{}", table.join("\n"));
}

/// A validator for the JSON Schema keywords `docs/scene.schema.json` uses (type, properties,
/// required, additionalProperties, items, minItems, maxItems, enum, const, minimum, maximum,
/// exclusiveMinimum, exclusiveMaximum, oneOf, allOf, if/then, local $ref): the errors, with the
/// path of each.
fn schema_errors(root: &Value, schema: &Value, v: &Value, at: &str, out: &mut Vec<String>) {
    let Some(s) = schema.as_object() else { return };
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        let mut target = root;
        for part in r.trim_start_matches("#/").split('/') {
            target = &target[part];
        }
        schema_errors(root, target, v, at, out);
    }
    let type_ok = |t: &str| match t {
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "number" => v.is_number(),
        "integer" => v.as_f64().is_some_and(|x| x.fract() == 0.0),
        "boolean" => v.is_boolean(),
        "null" => v.is_null(),
        _ => false,
    };
    match s.get("type") {
        Some(Value::String(t)) if !type_ok(t) => out.push(format!("{at}: not of type {t}: {v}")),
        Some(Value::Array(ts)) if !ts.iter().any(|t| type_ok(t.as_str().unwrap_or(""))) => {
            out.push(format!("{at}: not of types {ts:?}: {v}"))
        }
        _ => {}
    }
    if let Some(e) = s.get("enum").and_then(Value::as_array)
        && !e.contains(v)
    {
        out.push(format!("{at}: {v} not in {e:?}"));
    }
    if let Some(c) = s.get("const")
        && c != v
    {
        out.push(format!("{at}: {v} is not {c}"));
    }
    if let Some(x) = v.as_f64() {
        let num = |k: &str| s.get(k).and_then(Value::as_f64);
        if num("minimum").is_some_and(|m| x < m)
            || num("maximum").is_some_and(|m| x > m)
            || num("exclusiveMinimum").is_some_and(|m| x <= m)
            || num("exclusiveMaximum").is_some_and(|m| x >= m)
        {
            out.push(format!("{at}: {x} out of range"));
        }
    }
    if let Some(o) = v.as_object() {
        let props = s.get("properties").and_then(Value::as_object);
        for r in s
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            if !o.contains_key(r.as_str().unwrap_or("")) {
                out.push(format!("{at}: missing {r}"));
            }
        }
        for (k, x) in o {
            match props.and_then(|p| p.get(k)) {
                Some(ps) => schema_errors(root, ps, x, &format!("{at}.{k}"), out),
                None => match s.get("additionalProperties") {
                    Some(Value::Bool(false)) => out.push(format!("{at}: unknown key {k}")),
                    Some(a @ Value::Object(_)) => {
                        schema_errors(root, a, x, &format!("{at}.{k}"), out)
                    }
                    _ => {}
                },
            }
        }
    }
    if let Some(a) = v.as_array() {
        let n = |k: &str| s.get(k).and_then(Value::as_u64);
        if n("minItems").is_some_and(|m| (a.len() as u64) < m)
            || n("maxItems").is_some_and(|m| (a.len() as u64) > m)
        {
            out.push(format!("{at}: {} items", a.len()));
        }
        if let Some(items) = s.get("items") {
            for (i, x) in a.iter().enumerate() {
                schema_errors(root, items, x, &format!("{at}[{i}]"), out);
            }
        }
    }
    for sub in s
        .get("allOf")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        schema_errors(root, sub, v, at, out);
    }
    if let Some(one) = s.get("oneOf").and_then(Value::as_array) {
        let valid = one
            .iter()
            .filter(|sub| {
                let mut e = Vec::new();
                schema_errors(root, sub, v, at, &mut e);
                e.is_empty()
            })
            .count();
        if valid != 1 {
            out.push(format!(
                "{at}: matches {valid} of oneOf's {} schemas",
                one.len()
            ));
        }
    }
    if let (Some(cond), Some(then)) = (s.get("if"), s.get("then")) {
        let mut e = Vec::new();
        schema_errors(root, cond, v, at, &mut e);
        if e.is_empty() {
            schema_errors(root, then, v, at, out);
        }
    }
}

#[test]
fn exported_scenes_follow_the_json_schema_in_the_repository() {
    let schema: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("docs/scene.schema.json")).unwrap(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root().join("fixtures/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| phong_oracle::scene::load_scene(p).is_ok())
        .collect();
    let p = Profile::resolve("full").unwrap();
    for i in 0..60 {
        let files = CaseFiles::new(dir.path(), &format!("c{i}"), OutFormat::Png);
        write_case(&generate(&p, 4, i).case, &files).unwrap();
        scenes.push(files.scene);
    }
    for s in &scenes {
        let o = Command::new(bin())
            .args(["export", "--json"])
            .arg(s)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", s.display());
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        let mut errors = Vec::new();
        schema_errors(&schema, &schema, &v, "$", &mut errors);
        assert!(errors.is_empty(), "{}: {errors:?}", s.display());
    }
    // The validator and the schema catch a wrong document: a missing key, an unknown key, a
    // wrong type, a normal of two numbers.
    let o = Command::new(bin())
        .args(["export", "--json"])
        .arg(root().join("fixtures/scenes/tutorial7.toml"))
        .output()
        .unwrap();
    let good: Value = serde_json::from_slice(&o.stdout).unwrap();
    let mutants: [fn(&mut Value); 4] = [
        |v| _ = v["camera"].as_object_mut().unwrap().remove("view_matrix"),
        |v| v["render"]["colour"] = Value::Bool(true),
        |v| v["render"]["clamp"] = Value::String("yes".into()),
        |v| v["triangles"][0]["face_normal"] = serde_json::json!([0.0, 1.0]),
    ];
    for (k, m) in mutants.iter().enumerate() {
        let mut bad = good.clone();
        m(&mut bad);
        let mut errors = Vec::new();
        schema_errors(&schema, &schema, &bad, "$", &mut errors);
        assert!(!errors.is_empty(), "mutant {k} passed the schema");
    }
}
