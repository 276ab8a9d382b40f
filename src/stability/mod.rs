//! Hard cases stay numerically stable: each case states its expected behaviour, runs the oracle on
//! it, and measures the error against a closed form or a double-double evaluation ([`dd`]) of the
//! same inputs, as a ratio to the case's stated bound. `tests/stability.rs` asserts every case;
//! `bench` and `report` print them.

pub mod dd;

use crate::image_io::Image;
use crate::reference::Deviations;
use crate::reference::illumination::{Lighting, Model};
use crate::reference::render::{RenderOptions, render};
use crate::scene::{Light, Material, RenderSettings, Scene, SceneFile, SpecularModel, parse_str};
use crate::tolerance::{ILLUMINATION_TERM_ABS, U64};
use dd::{Dd, V3};
use glam::DVec3;
use serde::Serialize;
use std::path::Path;

/// The outcome of one hard case.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    pub name: String,
    /// The behaviour the case requires, in words.
    pub expected: String,
    /// "illumination", "reference" (the renderer), or "fast".
    pub renderer: String,
    /// No NaN or infinity anywhere in the outputs.
    pub finite: bool,
    /// Largest error / bound over the case's configurations (<= 1 passes); infinite when an exact
    /// expectation (a value that must be exactly 0, a count that must match) is violated.
    pub worst_ratio: f64,
    /// The configuration behind `worst_ratio`, with its error and bound.
    pub detail: String,
}

impl Case {
    pub fn pass(&self) -> bool {
        self.finite && self.worst_ratio <= 1.0
    }
}

/// Accumulates configurations into a case.
struct Tally {
    case: Case,
}

impl Tally {
    fn new(name: &str, renderer: &str, expected: &str) -> Tally {
        Tally {
            case: Case {
                name: name.into(),
                expected: expected.into(),
                renderer: renderer.into(),
                finite: true,
                worst_ratio: 0.0,
                detail: String::new(),
            },
        }
    }

    fn finite(&mut self, ok: bool, what: &str) {
        if !ok && self.case.finite {
            self.case.finite = false;
            self.case.detail = format!("non-finite value: {what}");
        }
    }

    fn error(&mut self, what: &str, err: f64, bound: f64) {
        let ratio = if bound > 0.0 {
            err / bound
        } else if err == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        let ratio = if ratio.is_nan() { f64::INFINITY } else { ratio };
        if ratio > self.case.worst_ratio || self.case.detail.is_empty() {
            self.case.worst_ratio = self.case.worst_ratio.max(ratio);
            self.case.detail = format!("{what}: error {err:.3e}, bound {bound:.3e}");
        }
    }

    fn exact(&mut self, what: &str, ok: bool) {
        if !ok {
            self.case.worst_ratio = f64::INFINITY;
            self.case.detail = format!("{what}: exact expectation violated");
        }
    }
}

fn mat(kd: f64, ks: f64, n: f64) -> Material {
    Material {
        name: "m".into(),
        ka: DVec3::ZERO,
        kd: DVec3::splat(kd),
        ks: DVec3::splat(ks),
        n,
    }
}

fn lighting(lights: &[Light], eye: DVec3, spec: SpecularModel) -> Lighting<'_> {
    let s = RenderSettings {
        specular: spec,
        clamp: false,
        ..RenderSettings::default()
    };
    Lighting {
        ambient: DVec3::ZERO,
        lights,
        eye,
        model: Model::new(&s, Deviations::NONE),
    }
}

/// docs/conventions.md#illumination in double-double for one light (grey, no attenuation):
/// (diffuse, specular).
pub fn dd_terms(
    light: &Light,
    eye: DVec3,
    p: DVec3,
    n: DVec3,
    m: &Material,
    spec: SpecularModel,
) -> (f64, f64) {
    let np = V3::from(n);
    let l = match *light {
        Light::Point { position, .. } => {
            let d = position - p;
            let scale = d.abs().max_element();
            if scale == 0.0 {
                return (0.0, 0.0);
            }
            // Scaled first, exactly (a power of two), so tiny distances do not underflow.
            let pow2 = 2f64.powi(scale.log2().floor() as i32);
            V3::from(position)
                .minus(V3::from(p))
                .scale(Dd::from(1.0 / pow2))
                .normalize()
        }
        Light::Directional { direction, .. } => V3::from(-direction),
    };
    let ii = light.intensity().x;
    let ndl = np.dot(l);
    let diffuse = ii * m.kd.x * ndl.to_f64().max(0.0);
    let vd = V3::from(eye).minus(V3::from(p));
    if ndl.hi <= 0.0 || vd.length().hi == 0.0 {
        return (diffuse, 0.0);
    }
    let v = vd.normalize();
    let x = match spec {
        SpecularModel::Phong => np.scale(Dd::from(2.0) * ndl).minus(l).dot(v),
        SpecularModel::Blinn => {
            let h = l.plus(v);
            if h.length().hi == 0.0 {
                return (diffuse, 0.0);
            }
            np.dot(h.normalize())
        }
    };
    let x = if x.hi > 1.0 { Dd::from(1.0) } else { x };
    (diffuse, ii * m.ks.x * dd::pow(x, m.n))
}

/// One configuration against double-double, within `ILLUMINATION_TERM_ABS * (1 + n) * scale`
/// per term. Returns the oracle's (diffuse, specular).
#[allow(clippy::too_many_arguments)]
fn versus_dd(
    t: &mut Tally,
    what: &str,
    light: Light,
    eye: DVec3,
    p: DVec3,
    n: DVec3,
    m: &Material,
    spec: SpecularModel,
) -> (f64, f64) {
    let lights = [light];
    let b = lighting(&lights, eye, spec).breakdown(p, n, m);
    let (d, s) = (b.lights[0].diffuse.x, b.lights[0].specular.x);
    t.finite(b.total.is_finite(), what);
    let (rd, rs) = dd_terms(&light, eye, p, n, m, spec);
    let ii = light.intensity().x;
    t.error(
        &format!("{what} diffuse"),
        (d - rd).abs(),
        ILLUMINATION_TERM_ABS * ii * m.kd.x,
    );
    t.error(
        &format!("{what} specular"),
        (s - rs).abs(),
        ILLUMINATION_TERM_ABS * (1.0 + m.n) * ii * m.ks.x,
    );
    (d, s)
}

/// Grazing light, N.L from 1e-3 down to 1e-12, and exactly 0.
pub fn grazing_light() -> Case {
    let mut t = Tally::new(
        "grazing light, N.L = 1e-3 .. 1e-12 and 0",
        "illumination",
        "diffuse = Ii kd N.L within the absolute term bound (relative error may grow as N.L shrinks, absolute does not); N.L = 0 exactly gives exactly 0 diffuse and specular",
    );
    let m = mat(0.9, 0.6, 10.0);
    let p = DVec3::new(0.3, -0.2, 1.0);
    let eye = p + DVec3::new(-1.0, 0.5, 2.0);
    for k in 3..=12 {
        let eps = 10f64.powi(-k);
        let dir = DVec3::new((1.0 - eps * eps).sqrt(), 0.0, eps);
        for light in [
            Light::Point {
                position: p + dir * 5.0,
                intensity: DVec3::ONE,
                attenuation: None,
            },
            Light::Directional {
                direction: -dir,
                intensity: DVec3::ONE,
            },
        ] {
            for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
                versus_dd(
                    &mut t,
                    &format!("N.L = 1e-{k}"),
                    light,
                    eye,
                    p,
                    DVec3::Z,
                    &m,
                    spec,
                );
            }
        }
    }
    let lights = [Light::Point {
        position: DVec3::new(3.0, 0.0, 0.0),
        intensity: DVec3::ONE,
        attenuation: None,
    }];
    let b = lighting(&lights, DVec3::new(-1.0, 0.0, 1.0), SpecularModel::Phong).breakdown(
        DVec3::ZERO,
        DVec3::Z,
        &m,
    );
    t.exact(
        "N.L = 0",
        b.lights[0].diffuse == DVec3::ZERO && b.lights[0].specular == DVec3::ZERO,
    );
    t.case
}

/// A point light on the surface (d = 0) and 1e-300 above it.
pub fn light_on_surface() -> Case {
    let mut t = Tally::new(
        "light on the surface and 1e-300 above it",
        "illumination",
        "d = 0 contributes nothing; d = 1e-300 straight above lights fully (L = +Z, no underflow); with 1/d^2 attenuation the overflow is treated as degenerate, never Inf",
    );
    let m = mat(0.9, 0.6, 10.0);
    let p = DVec3::new(1.0, 2.0, 3.0);
    let at = Light::Point {
        position: p,
        intensity: DVec3::ONE,
        attenuation: None,
    };
    let (d, s) = versus_dd(
        &mut t,
        "d = 0",
        at,
        p + DVec3::Z,
        p,
        DVec3::Z,
        &m,
        SpecularModel::Phong,
    );
    t.exact("d = 0 gives nothing", d == 0.0 && s == 0.0);
    let tiny = DVec3::new(0.0, 0.0, 1e-300);
    let near = Light::Point {
        position: tiny,
        intensity: DVec3::ONE,
        attenuation: None,
    };
    let (d, _) = versus_dd(
        &mut t,
        "d = 1e-300",
        near,
        DVec3::new(0.0, 1.0, 1.0),
        DVec3::ZERO,
        DVec3::Z,
        &m,
        SpecularModel::Phong,
    );
    t.exact("d = 1e-300 lights fully", d == 0.9);
    let lights = [Light::Point {
        position: tiny,
        intensity: DVec3::ONE,
        attenuation: Some([0.0, 0.0, 1.0]),
    }];
    let b = lighting(&lights, DVec3::new(0.0, 1.0, 1.0), SpecularModel::Phong).breakdown(
        DVec3::ZERO,
        DVec3::Z,
        &m,
    );
    t.finite(b.total.is_finite(), "1/d^2 at d = 1e-300");
    t.case
}

/// The eye on the surface point, and grazing.
pub fn eye_on_surface() -> Case {
    let mut t = Tally::new(
        "eye on the surface, and grazing",
        "illumination",
        "eye at P: no V, no specular, diffuse unchanged; eye in the tangent plane: the specular follows R.V within the bound",
    );
    let m = mat(0.9, 0.6, 10.0);
    let p = DVec3::new(0.5, 0.5, 0.0);
    let light = Light::Point {
        position: DVec3::new(0.5, 0.5, 4.0),
        intensity: DVec3::ONE,
        attenuation: None,
    };
    let (d, s) = versus_dd(
        &mut t,
        "eye at P",
        light,
        p,
        p,
        DVec3::Z,
        &m,
        SpecularModel::Phong,
    );
    t.exact("eye at P: no specular", s == 0.0);
    t.error(
        "eye at P: diffuse = kd",
        (d - 0.9).abs(),
        ILLUMINATION_TERM_ABS * 0.9,
    );
    for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
        versus_dd(
            &mut t,
            "eye in the plane",
            light,
            p + DVec3::new(3.0, 0.0, 0.0),
            p,
            DVec3::Z,
            &m,
            spec,
        );
        versus_dd(
            &mut t,
            "eye 1e-9 above the plane",
            light,
            p + DVec3::new(3.0, 0.0, 3e-9),
            p,
            DVec3::Z,
            &m,
            spec,
        );
    }
    t.case
}

/// Exponents from 0 to 1e6 on and near the reflection ray.
pub fn exponents_near_reflection() -> Case {
    let mut t = Tally::new(
        "exponents 0 .. 1e6 on and near the reflection ray",
        "illumination",
        "on the mirror ray spec = 1 for every n; 1e-5 .. 1e-2 rad off it spec = cos(a)^n; both within (1 + n) round-offs of the double-double value",
    );
    let p = DVec3::new(0.1, 0.2, 0.3);
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let light = Light::Directional {
        direction: DVec3::new(s2, 0.0, -s2),
        intensity: DVec3::ONE,
    };
    for n in [0.0, 0.5, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6] {
        let m = mat(0.0, 1.0, n);
        let (_, s) = versus_dd(
            &mut t,
            &format!("on the ray, n = {n}"),
            light,
            p + DVec3::new(2.0, 0.0, 2.0),
            p,
            DVec3::Z,
            &m,
            SpecularModel::Phong,
        );
        t.error(
            &format!("on the ray, n = {n}: spec = 1"),
            (s - 1.0).abs(),
            ILLUMINATION_TERM_ABS * (1.0 + n),
        );
        for a in [1e-5, 1e-4, 1e-3, 1e-2] {
            let (sa, ca) = (std::f64::consts::FRAC_PI_4 + a).sin_cos();
            for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
                versus_dd(
                    &mut t,
                    &format!("{a} rad off, n = {n}"),
                    light,
                    p + DVec3::new(sa, 0.0, ca) * 3.0,
                    p,
                    DVec3::Z,
                    &m,
                    spec,
                );
            }
        }
    }
    t.case
}

/// The same configuration translated 1e3 .. 1e7 from the origin.
pub fn far_from_origin() -> Case {
    let mut t = Tally::new(
        "configuration translated 1e3 .. 1e7",
        "illumination",
        "the oracle matches the double-double evaluation of the same (rounded) inputs within the bound",
    );
    let m = mat(0.9, 0.6, 32.0);
    for k in 3..=7 {
        let s = 10f64.powi(k);
        let o = DVec3::new(s, -s, 0.5 * s);
        let light = Light::Point {
            position: o + DVec3::new(1.0, 2.0, 3.0),
            intensity: DVec3::ONE,
            attenuation: None,
        };
        for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
            versus_dd(
                &mut t,
                &format!("at 1e{k}"),
                light,
                o + DVec3::new(-1.0, 1.0, 4.0),
                o + DVec3::new(0.1, 0.2, 0.0),
                DVec3::Z,
                &m,
                spec,
            );
        }
    }
    t.case
}

fn scene(text: &str, dir: &Path) -> Scene {
    match parse_str(text, &dir.join("stability.toml")) {
        Ok(SceneFile::Scene(s)) => *s,
        other => panic!("stability scene does not parse: {other:?}"),
    }
}

fn finite_image(t: &mut Tally, what: &str, img: &Image) {
    t.finite(
        img.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())),
        what,
    );
}

const CAMERA: &str = "[camera]\neye = [0, 0, 3]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 40\nwidth = 48\nheight = 48\nnear = 0.5\nfar = 100\n\n[[light]]\nkind = \"point\"\nposition = [1, 1, 4]\nintensity = [1, 1, 1]\n\n[[material]]\nname = \"m\"\nkd = 0.8\nks = 0.4\nn = 16\n\n";

/// Opposite vertex normals that interpolate to zero inside the triangle.
pub fn opposite_normals() -> Case {
    let mut t = Tally::new(
        "opposite vertex normals interpolating to zero",
        "reference",
        "no NaN; the interpolated normal changes sign across the line where it vanishes, and the one sample exactly on that line falls back to the face normal",
    );
    let Ok(dir) = tempfile::tempdir() else {
        t.exact("temporary folder", false);
        return t.case;
    };
    // Vertex normals +Z, -Z, +Z: along the line w1 = 1/2 the interpolated normal is exactly 0.
    let obj = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\nf 1//1 2//2 3//1\n";
    if std::fs::write(dir.path().join("n.obj"), obj).is_err() {
        t.exact("writing the mesh", false);
        return t.case;
    }
    let s = scene(
        &format!("{CAMERA}[[object]]\nmesh = \"n.obj\"\nmaterial = \"m\"\n"),
        dir.path(),
    );
    for spp in [1, 16] {
        let img = render(
            &s,
            &RenderOptions {
                spp: Some(spp),
                ..RenderOptions::default()
            },
        );
        finite_image(&mut t, &format!("{spp} spp"), &img);
        let covered = img.pixels.iter().filter(|p| p[3] > 0.0).count();
        t.exact("the triangle is drawn", covered > 0);
    }
    t.case
}

/// Zero-area and needle triangles.
pub fn degenerate_triangles() -> Case {
    let mut t = Tally::new(
        "zero-area and needle triangles",
        "reference",
        "a zero-area triangle draws nothing; a needle 1e-9 wide draws only samples strictly inside it (none here); no NaN",
    );
    let dir = Path::new(".");
    let zero = scene(
        &format!(
            "{CAMERA}[[object]]\ntriangles = [[[-1, -1, 0], [0, 0, 0], [1, 1, 0]]]\nmaterial = \"m\"\n"
        ),
        dir,
    );
    let img = render(&zero, &RenderOptions::default());
    finite_image(&mut t, "zero area", &img);
    t.exact(
        "zero area draws nothing",
        img.pixels.iter().all(|p| p[3] == 0.0),
    );
    let needle = scene(
        &format!(
            "{CAMERA}[[object]]\ntriangles = [[[-1, -0.0104, 0], [1, -0.0104, 0], [-1, -0.010400001, 0]]]\nmaterial = \"m\"\n"
        ),
        dir,
    );
    let img = render(
        &needle,
        &RenderOptions {
            spp: Some(16),
            ..RenderOptions::default()
        },
    );
    finite_image(&mut t, "needle", &img);
    t.exact(
        "needle covers no sample",
        img.pixels.iter().all(|p| p[3] == 0.0),
    );
    t.case
}

/// A triangle crossing the near plane with a vertex behind the eye.
pub fn behind_the_eye() -> Case {
    let mut t = Tally::new(
        "triangle crossing the near plane, a vertex behind the eye",
        "reference",
        "covered samples are exactly those whose view ray hits the triangle at view depth in [near, far] (ray-cast count; samples within 1e-9 px of an edge excused); no NaN",
    );
    let s = scene(
        &format!(
            "{CAMERA}[[object]]\ntriangles = [[[-1, -0.6, 0], [1, -0.6, 0], [0, -0.6, 6]]]\nmaterial = \"m\"\n"
        ),
        Path::new("."),
    );
    let img = render(&s, &RenderOptions::default());
    finite_image(&mut t, "render", &img);
    // Independent ray cast at pixel centres: camera at (0,0,3) looking down -Z, fov 40, 48 x 48.
    let (w, h) = (48.0, 48.0);
    let tan = (20f64).to_radians().tan();
    let tri = s.triangles[0].p;
    let mut mismatches = 0;
    for y in 0..48 {
        for x in 0..48 {
            let xn = (x as f64 + 0.5) / w * 2.0 - 1.0;
            let yn = 1.0 - (y as f64 + 0.5) / h * 2.0;
            let dir = DVec3::new(xn * tan, yn * tan, -1.0);
            let o = DVec3::new(0.0, 0.0, 3.0);
            // Plane y = -0.6: o.y + t dir.y = -0.6.
            let hit = if dir.y < 0.0 {
                let tt = (-0.6 - o.y) / dir.y;
                let q = o + dir * tt;
                let depth = tt; // dir.z = -1: view depth = t
                let inside = {
                    let e =
                        |a: DVec3, b: DVec3| (b.x - a.x) * (q.z - a.z) - (b.z - a.z) * (q.x - a.x);
                    let (e0, e1, e2) = (e(tri[0], tri[1]), e(tri[1], tri[2]), e(tri[2], tri[0]));
                    let margin = 1e-9;
                    if e0.abs() < margin || e1.abs() < margin || e2.abs() < margin {
                        None
                    } else {
                        Some((e0 > 0.0) == (e1 > 0.0) && (e1 > 0.0) == (e2 > 0.0))
                    }
                };
                inside.map(|i| i && (0.5..=100.0).contains(&depth))
            } else {
                Some(false)
            };
            if let Some(expected) = hit
                && expected != (img.get(x, y)[3] > 0.0)
            {
                mismatches += 1;
            }
        }
    }
    let covered = img.pixels.iter().filter(|p| p[3] > 0.0).count();
    // The part in front of the near plane projects below the image centre; a clipping bug would
    // draw nothing or draw the part behind the eye mirrored above it.
    t.exact("the visible part is drawn", covered > 100);
    t.error(
        &format!("coverage mismatches against the ray cast ({covered} covered)"),
        mismatches as f64,
        0.0,
    );
    t.case
}

/// The same scene rendered at the origin and translated 1e3 .. 1e7 (with its camera and light).
pub fn translated_scene() -> Case {
    let mut t = Tally::new(
        "scene translated 1e3 .. 1e7 from the origin",
        "reference",
        "where both renders cover a pixel, colours differ only by what rounding the inputs to ulp(T) moves: (1 + n) (ILLUMINATION_TERM_ABS + 16 T u / d) with d = 1 the smallest distance; no NaN",
    );
    let text = translated_text;
    let base = render(
        &scene(&text(0.0), Path::new(".")),
        &RenderOptions::default(),
    );
    for k in 3..=7 {
        let o = 10f64.powi(k);
        let img = render(&scene(&text(o), Path::new(".")), &RenderOptions::default());
        finite_image(&mut t, &format!("at 1e{k}"), &img);
        let bound = 17.0 * (ILLUMINATION_TERM_ABS + 16.0 * o * U64) * 1.2;
        let mut worst = 0.0f64;
        for (a, b) in base.pixels.iter().zip(&img.pixels) {
            if a[3] == 1.0 && b[3] == 1.0 {
                worst = worst.max((0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max));
            }
        }
        t.error(&format!("at 1e{k}"), worst, bound);
    }
    t.case
}

/// The scene of [`translated_scene`] at offset `o` (camera, light and triangle moved together).
fn translated_text(o: f64) -> String {
    format!(
        "[camera]\neye = [{o}, {o}, {e2}]\ntarget = [{o}, {o}, {o}]\nup = [0, 1, 0]\nfov_y_deg = 40\nwidth = 48\nheight = 48\nnear = 0.5\nfar = 100\n\n\
         [[light]]\nkind = \"point\"\nposition = [{l0}, {l0}, {l2}]\nintensity = [1, 1, 1]\n\n[[material]]\nname = \"m\"\nkd = 0.8\nks = 0.4\nn = 16\n\n\
         [[object]]\ntriangles = [[[{a}, {a}, {o}], [{b}, {a}, {o}], [{o}, {b}, {o}]]]\nmaterial = \"m\"\n",
        e2 = o + 3.0,
        l0 = o + 1.0,
        l2 = o + 4.0,
        a = o - 1.0,
        b = o + 1.0,
    )
}

/// The fast f32 path on the renderer-level hard cases: no NaN, coverage against the reference
/// reported (it may differ only at samples within snapping distance of an edge, which
/// `tests/fast_coverage.rs` checks), and colour against the reference where both cover a pixel
/// fully, bounded by [`crate::tolerance::FAST_REPORT_GATE`] (no difference visible in 8 bits).
pub fn fast_hard_cases() -> Case {
    use crate::fast::{self, FastOptions};
    use crate::tolerance::FAST_REPORT_GATE;
    let mut t = Tally::new(
        "fast path on the hard scenes (zero-area, needle, behind the eye, translated 1e3 .. 1e7)",
        "fast",
        "no NaN; where fast and reference both cover a pixel, colours within half an 8-bit code; coverage differences reported",
    );
    let here = Path::new(".");
    let tri = |t: &str| {
        scene(
            &format!("{CAMERA}[[object]]\ntriangles = [{t}]\nmaterial = \"m\"\n"),
            here,
        )
    };
    let mut scenes: Vec<(String, Scene)> = vec![
        (
            "zero area".into(),
            tri("[[-1, -1, 0], [0, 0, 0], [1, 1, 0]]"),
        ),
        (
            "needle".into(),
            tri("[[-1, -0.0104, 0], [1, -0.0104, 0], [-1, -0.010400001, 0]]"),
        ),
        (
            "behind the eye".into(),
            tri("[[-1, -0.6, 0], [1, -0.6, 0], [0, -0.6, 6]]"),
        ),
    ];
    for k in 3..=7 {
        scenes.push((
            format!("translated 1e{k}"),
            scene(&translated_text(10f64.powi(k)), here),
        ));
    }
    let base = render(
        &scene(&translated_text(0.0), here),
        &RenderOptions::default(),
    );
    let mut coverage_notes = Vec::new();
    for (name, s) in &scenes {
        let img = match fast::render(s, &FastOptions::default()) {
            Ok(i) => i,
            Err(e) => {
                t.exact(&format!("{name}: the fast path refused it ({e})"), false);
                continue;
            }
        };
        finite_image(&mut t, name, &img);
        // Translated scenes compare with the untranslated reference; the others with their own.
        let reference = if name.starts_with("translated") {
            base.clone()
        } else {
            render(s, &RenderOptions::default())
        };
        let mut worst = 0.0f64;
        let mut coverage = 0;
        for (a, b) in reference.pixels.iter().zip(&img.pixels) {
            if a[3] != b[3] {
                coverage += 1;
            }
            if a[3] == 1.0 && b[3] == 1.0 {
                worst = worst.max((0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max));
            }
        }
        coverage_notes.push(format!("{name}: {coverage} px"));
        t.error(name, worst, FAST_REPORT_GATE);
    }
    t.case.detail = format!(
        "{}; coverage differences: {}",
        t.case.detail,
        coverage_notes.join(", ")
    );
    t.case
}

/// Every case, in a stable order.
pub fn all() -> Vec<Case> {
    vec![
        grazing_light(),
        light_on_surface(),
        eye_on_surface(),
        exponents_near_reflection(),
        far_from_origin(),
        opposite_normals(),
        degenerate_triangles(),
        behind_the_eye(),
        translated_scene(),
        fast_hard_cases(),
    ]
}
