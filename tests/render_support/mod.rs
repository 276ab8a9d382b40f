//! Shared helpers of the `render_*` tests: scenes from TOML text, an independent closed-form Phong
//! evaluation (docs/conventions.md#illumination written out again, not the library's), bounded
//! asserts.
#![allow(dead_code)]

use glam::DVec3;
use phong_oracle::scene::{Scene, SceneFile, parse_str};
use std::path::Path;

/// A scene from TOML text (meshes resolve against `fixtures/scenes/`).
pub fn scene(toml: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/_test.toml");
    match parse_str(toml, &path) {
        Ok(SceneFile::Scene(s)) => *s,
        Ok(_) => panic!("not a 3D scene"),
        Err(e) => panic!("{e}"),
    }
}

/// Loads a fixture scene by name.
pub fn fixture(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/scenes")
        .join(format!("{name}.toml"));
    phong_oracle::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// TOML for an inline triangle list.
pub fn triangles(ts: &[[DVec3; 3]]) -> String {
    let v = |p: DVec3| format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z);
    let rows: Vec<String> = ts
        .iter()
        .map(|t| format!("[{}, {}, {}]", v(t[0]), v(t[1]), v(t[2])))
        .collect();
    format!("[\n{}\n]", rows.join(",\n"))
}

/// One light of the closed form.
pub enum L {
    Point(DVec3, f64),
    Directional(DVec3, f64),
}

/// docs/conventions.md#illumination, grey, scalar coefficients, R.V specular, clamped: written
/// independently of `phong_oracle::reference::illumination`. The arguments are the formula's
/// symbols, in order.
#[allow(clippy::too_many_arguments)]
pub fn phong(
    p: DVec3,
    n: DVec3,
    eye: DVec3,
    lights: &[L],
    ka_ia: f64,
    kd: f64,
    ks: f64,
    e: f64,
) -> f64 {
    let v = (eye - p).normalize();
    let mut i = ka_ia;
    for l in lights {
        let (dir, ii) = match l {
            L::Point(pos, ii) => ((*pos - p).normalize(), *ii),
            L::Directional(d, ii) => (-d.normalize(), *ii),
        };
        let nl = n.dot(dir);
        if nl > 0.0 {
            let r = 2.0 * nl * n - dir;
            let rv = r.dot(v);
            let spec = if rv > 0.0 { rv.min(1.0).powf(e) } else { 0.0 };
            i += ii * (kd * nl + ks * spec);
        }
    }
    i.clamp(0.0, 1.0)
}

/// `Err` naming expected, actual, difference and bound when |actual - expected| > bound.
pub fn close(what: &str, expected: f64, actual: f64, bound: f64) -> Result<(), String> {
    let d = (actual - expected).abs();
    if d <= bound {
        Ok(())
    } else {
        Err(format!(
            "{what}: expected {expected:.17}, actual {actual:.17}, difference {d:.3e} > bound {bound:.3e}"
        ))
    }
}
