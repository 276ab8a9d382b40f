//! Bad scene files: every validation error names the file, the line and the field, and the CLI
//! exits with code 2 without panicking.

use phong_oracle::scene::{SceneError, SceneFile, parse_str};
use std::path::{Path, PathBuf};
use std::process::Command;

const GOOD: &str = r#"[camera]
eye = [1, 2, 5]
target = [0.333, 1, 1]
up = [0, 1, 0]
fov_y_deg = 45
width = 64
height = 64

[ambient]
intensity = [0.1, 0.1, 0.1]

[[light]]
kind = "point"
position = [1, 1, 5]
intensity = [0.5, 0.5, 0.5]

[[material]]
name = "white"
ka = 0.7
kd = 0.9
ks = 0.6
n = 10

[[object]]
triangles = [[[1, 1, 1], [0, 2, 1], [0, 0, 1]]]
material = "white"
"#;

/// `GOOD` with line `line` (1-based) replaced by `with`.
fn edit(line: usize, with: &str) -> String {
    let mut lines: Vec<&str> = GOOD.lines().collect();
    lines[line - 1] = with;
    lines.join("\n")
}

fn err(text: &str) -> SceneError {
    match parse_str(text, Path::new("scene.toml")) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

fn check(e: &SceneError, line: usize, field: &str, words: &str) {
    assert_eq!(e.line, Some(line), "{e}");
    assert!(
        e.field.as_deref().is_some_and(|f| f.contains(field)),
        "field {field:?} not named in: {e}"
    );
    assert!(e.to_string().contains(words), "{words:?} not in: {e}");
    assert!(e.to_string().starts_with("scene.toml:"), "{e}");
}

#[test]
fn good_scene_parses() {
    let SceneFile::Scene(s) = parse_str(GOOD, Path::new("scene.toml")).unwrap() else {
        panic!()
    };
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.materials[0].kd.x, 0.9);
}

#[test]
fn unknown_key_names_key_and_line() {
    check(
        &err(&edit(21, "shininess = 10")),
        21,
        "shininess",
        "unknown field",
    );
}

#[test]
fn missing_field_names_field() {
    let e = err(&edit(2, ""));
    assert!(e.to_string().contains("eye"), "{e}");
    assert!(e.line.is_some(), "{e}");
}

#[test]
fn non_finite_numbers_are_rejected() {
    check(
        &err(&edit(15, "intensity = [0.5, nan, 0.5]")),
        15,
        "light[0].intensity",
        "finite",
    );
    check(&err(&edit(20, "kd = inf")), 20, "material[0].kd", "finite");
    check(
        &err(&edit(
            25,
            "triangles = [[[1, 1, 1], [0, 2, -inf], [0, 0, 1]]]",
        )),
        25,
        "object[0].triangles",
        "finite",
    );
}

#[test]
fn negative_exponent_is_rejected() {
    check(&err(&edit(22, "n = -1")), 22, "material[0].n", ">= 0");
}

#[test]
fn unknown_material_is_rejected() {
    check(
        &err(&edit(26, "material = \"chrome\"")),
        26,
        "object[0].material",
        "unknown material \"chrome\"",
    );
}

#[test]
fn mixed_material_forms_are_rejected() {
    check(
        &err(&edit(19, "Ka = [0.7, 0.7, 0.7]")),
        19,
        "material[0].Ka",
        "mixes",
    );
}

#[test]
fn bad_camera_values_are_rejected() {
    check(
        &err(&edit(5, "fov_y_deg = 180")),
        5,
        "camera.fov_y_deg",
        "(0, 180)",
    );
    check(&err(&edit(6, "width = 0")), 6, "camera.width", "1..=");
    check(&err(&edit(6, "width = 100000")), 6, "camera.width", "1..=");
    check(
        &err(&edit(3, "target = [1, 2, 5]")),
        3,
        "camera.target",
        "equals eye",
    );
}

#[test]
fn bad_light_values_are_rejected() {
    check(
        &err(&edit(13, "kind = \"spot\"")),
        13,
        "light[0].kind",
        "\"spot\"",
    );
    let zero_att = GOOD.replace(
        "intensity = [0.5, 0.5, 0.5]",
        "intensity = [0.5, 0.5, 0.5]\nattenuation = [0, 0, 0]",
    );
    check(
        &err(&zero_att),
        16,
        "light[0].attenuation",
        "divides by zero",
    );
}

#[test]
fn bad_render_values_are_rejected() {
    let text = format!("{GOOD}\n[render]\nsamples_per_pixel = 3\n");
    let e = err(&text);
    assert_eq!(e.field.as_deref(), Some("render.samples_per_pixel"), "{e}");
    assert!(e.to_string().contains("square"), "{e}");
    let text = format!("{GOOD}\n[render]\nshading = \"smooth\"\n");
    assert!(err(&text).to_string().contains("\"smooth\" is not one of"));
}

/// A scratch directory for mesh files, unique per test.
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("scene_errors")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn with_mesh(name: &str, obj: &str) -> Result<SceneFile, SceneError> {
    let dir = scratch(name);
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let text = GOOD.replace(
        "triangles = [[[1, 1, 1], [0, 2, 1], [0, 0, 1]]]",
        "mesh = \"m.obj\"",
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, &text).unwrap();
    phong_oracle::scene::load(&path)
}

#[test]
fn missing_mesh_file_names_the_field() {
    let dir = scratch("missing");
    let text = GOOD.replace(
        "triangles = [[[1, 1, 1], [0, 2, 1], [0, 0, 1]]]",
        "mesh = \"nothere.obj\"",
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let e = phong_oracle::scene::load(&path).unwrap_err();
    assert_eq!(e.line, Some(25), "{e}");
    assert_eq!(e.field.as_deref(), Some("object[0].mesh"));
    assert!(
        e.to_string().contains("nothere.obj") && e.to_string().contains("not found"),
        "{e}"
    );
}

#[test]
fn obj_index_out_of_range_names_obj_file_and_line() {
    let e = with_mesh("range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n").unwrap_err();
    assert!(e.file.ends_with("m.obj"), "{e}");
    assert_eq!(e.line, Some(5), "{e}");
    assert!(e.to_string().contains("index 4 is out of range"), "{e}");
    let e = with_mesh(
        "nrange",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//2\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("normal index 2"), "{e}");
}

/// OBJ statements with the wrong count of numbers, and a `w` that scales a vertex to infinity:
/// tobj's own errors for the former name no line ("position parse error"), and it divides by
/// the latter, which had given the reference a vertex at infinity (the fast path refused it as out
/// of range). Each is reported with the OBJ file, its line and the statement.
#[test]
fn obj_coordinate_counts_and_w_are_checked_with_their_line() {
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let cases = [
        ("v 1 0\n", 4, "v", "got 2 numbers"),
        ("v 1 0 0 1 1\n", 4, "v", "got 5 numbers"),
        ("v 1 0 0 0.5 0.5 0.5 0.5\n", 4, "v", "got 7 numbers"),
        ("v 1 0 0 0\n", 4, "v", "w = 0"),
        ("v 1 0 0 1e-320\n", 4, "v", "not a finite number"),
        ("vn 1 0\n", 4, "vn", "got 2 numbers"),
        ("vt 0.5\n", 4, "vt", "got 1 numbers"),
        ("v 1 1 0 0.5 0.5 0.5\n", 4, "v", "every vertex or none"),
    ];
    for (i, (bad, line, field, words)) in cases.into_iter().enumerate() {
        let obj = format!("{tri}{bad}f 1 2 3\n");
        let e = with_mesh(&format!("counts{i}"), &obj).unwrap_err();
        assert!(e.file.ends_with("m.obj"), "{bad:?}: {e}");
        assert_eq!(e.line, Some(line), "{bad:?}: {e}");
        assert_eq!(e.field.as_deref(), Some(field), "{bad:?}: {e}");
        assert!(
            e.to_string().contains(words),
            "{bad:?}: {words:?} not in {e}"
        );
    }
    // What tobj accepts still loads: w (dividing x y z), vertex colours, extra vn and vt numbers.
    let ok = "v 0 0 0 2\nv 2 0 0 2\nv 0 1 0 1\nvn 0 0 1 9\nvt 0 0 0\nf 1//1 2//1 3//1\n";
    let SceneFile::Scene(s) = with_mesh("counts_ok", ok).unwrap() else {
        panic!()
    };
    assert_eq!(s.triangles[0].p[1], glam::DVec3::new(1.0, 0.0, 0.0));
    let coloured = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n";
    assert!(with_mesh("counts_colours", coloured).is_ok());
}

/// An OBJ whose MTL file cannot be loaded, on an object without `material`: the error says why
/// its faces have no material (it had said only that they have none).
#[test]
fn missing_mtl_file_is_named_when_a_face_needs_it() {
    let dir = scratch("mtl");
    let obj = "mtllib nothere.mtl\nusemtl shiny\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let text = GOOD.replace(
        "triangles = [[[1, 1, 1], [0, 2, 1], [0, 0, 1]]]\nmaterial = \"white\"",
        "mesh = \"m.obj\"",
    );
    assert!(
        !text.contains("triangles ="),
        "the object's lines were replaced"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, &text).unwrap();
    let e = phong_oracle::scene::load(&path).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("object[0].material"), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("MTL file could not be loaded") && msg.contains("set `material`"),
        "{msg}"
    );
}

#[test]
fn obj_loads_with_smooth_normals_when_no_vn() {
    // Two triangles of a unit square in z = 0 sharing an edge: all normals +Z, and the shared
    // vertices' area-weighted normals are +Z too.
    let f = with_mesh(
        "ok",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let SceneFile::Scene(s) = f else { panic!() };
    assert_eq!(s.triangles.len(), 2);
    for t in &s.triangles {
        assert_eq!(t.n, [glam::DVec3::Z; 3]);
        assert!(!t.normals_from_file);
    }
}

#[test]
fn cli_exits_2_with_the_message_and_no_panic() {
    let dir = scratch("cli");
    let path = dir.join("bad.toml");
    std::fs::write(&path, edit(22, "n = -3")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .args(["eval", path.to_str().unwrap(), "--point", "0.333,1,1"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("bad.toml:22") && stderr.contains("material[0].n"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The field of a TOML shape error is the key path where the error falls, not a word from
/// serde's message: that message quotes the offending *value* ("invalid type: boolean `true`,
/// expected f64"), which had been reported as the field (`true`, `5`), or names nothing.
#[test]
fn shape_errors_name_the_key_path_not_the_value() {
    let cases = [
        // (line, replacement, reported line, field, words)
        (
            15,
            "intensity = [0.5, true, 0.5]",
            15,
            "light[0].intensity[1]",
            "invalid type",
        ),
        (
            15,
            "intensity = 3",
            15,
            "light[0].intensity",
            "array of length 3",
        ),
        (13, "kind = 5", 13, "light[0].kind", "expected a string"),
        (20, "kd = \"x\"", 20, "material[0].kd", "invalid type"),
        (
            26,
            "material = { a = 1 }",
            26,
            "object[0].material",
            "invalid type",
        ),
        (
            25,
            "triangles = [[[1, 1, 1], [0, 2, true], [0, 0, 1]]]",
            25,
            "object[0].triangles[0][1][2]",
            "invalid type",
        ),
        (
            21,
            "shininess = 10",
            21,
            "material[0].shininess",
            "unknown field",
        ),
        // A syntax error inside a value: the key whose value it falls in.
        (20, "kd = 1.2.3", 20, "material[0].kd", "invalid float"),
        // Missing keys: the table's header line, the table's path and the key.
        (2, "", 1, "camera.eye", "missing field"),
        (13, "", 12, "light[0].kind", "missing field"),
        (
            16,
            "[[light]]\nkind = \"point\"",
            16,
            "light[1].intensity",
            "missing field",
        ),
    ];
    for (line, with, at, field, words) in cases {
        let e = err(&edit(line, with));
        assert_eq!(e.field.as_deref(), Some(field), "{with:?}: {e}");
        check(&e, at, field, words);
    }
}
