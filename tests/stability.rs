//! Hard cases stay numerically stable (issue 8): each case states the expected behaviour and is
//! checked against a double-double evaluation of the same inputs (tests/support/dd.rs) within
//! `ILLUMINATION_TERM_ABS * (1 + n) * scale`, and for NaN/Inf anywhere.

mod support;

use glam::DVec3;
use phong_oracle::reference::Deviations;
use phong_oracle::reference::illumination::{Lighting, Model};
use phong_oracle::scene::{Light, Material, RenderSettings, SpecularModel};
use phong_oracle::tolerance::ILLUMINATION_TERM_ABS;
use support::dd::{self, Dd, V3};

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

/// The double-double evaluation of SPEC section 4 (no attenuation, grey), per light:
/// (diffuse, specular).
fn reference(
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
            // Scaled first (exactly, by a power of two) so tiny distances do not underflow.
            let pow2 = 2f64.powi(scale.log2().floor() as i32);
            V3::from(position)
                .sub(V3::from(p))
                .scale(Dd::from(1.0 / pow2))
                .normalize()
        }
        Light::Directional { direction, .. } => V3::from(-direction),
    };
    let ii = light.intensity().x;
    let ndl = np.dot(l);
    let diffuse = ii * m.kd.x * ndl.to_f64().max(0.0);
    let vd = V3::from(eye).sub(V3::from(p));
    if ndl.hi <= 0.0 || vd.length().hi == 0.0 {
        return (diffuse, 0.0);
    }
    let v = vd.normalize();
    let x = match spec {
        SpecularModel::Phong => np.scale(Dd::from(2.0) * ndl).sub(l).dot(v),
        SpecularModel::Blinn => {
            let h = l.add(v);
            if h.length().hi == 0.0 {
                return (diffuse, 0.0);
            }
            np.dot(h.normalize())
        }
    };
    let x = if x.hi > 1.0 { Dd::from(1.0) } else { x };
    (diffuse, ii * m.ks.x * dd::pow(x, m.n))
}

/// Checks the oracle against the double-double evaluation for one configuration.
fn check(
    case: &str,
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
    assert!(
        b.total.is_finite() && d.is_finite() && s.is_finite(),
        "{case}: non-finite {b:?}"
    );
    let (rd, rs) = reference(&light, eye, p, n, m, spec);
    let ii = light.intensity().x;
    let bd = ILLUMINATION_TERM_ABS * ii * m.kd.x;
    let bs = ILLUMINATION_TERM_ABS * (1.0 + m.n) * ii * m.ks.x;
    assert!(
        (d - rd).abs() <= bd,
        "{case}: diffuse expected {rd:e}, got {d:e}, difference {:e}, bound {bd:e}",
        (d - rd).abs()
    );
    assert!(
        (s - rs).abs() <= bs,
        "{case}: specular expected {rs:e}, got {s:e}, difference {:e}, bound {bs:e}",
        (s - rs).abs()
    );
    (d, s)
}

#[test]
fn grazing_light_from_1e_3_down_to_1e_12_and_exactly_0() {
    // N = +Z at P; the light at angle asin(eps) above the tangent plane. Expected: diffuse =
    // Ii kd eps within the absolute term bound (relative error grows as eps shrinks, absolute does
    // not); at eps = 0 exactly (light in the plane, exact coordinates) both terms are exactly 0.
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
                let (d, _) = check(&format!("eps 1e-{k}"), light, eye, p, DVec3::Z, &m, spec);
                assert!((d - 0.9 * eps).abs() <= 1e-15, "eps {eps}: {d}");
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
    assert_eq!(
        (b.lights[0].diffuse, b.lights[0].specular),
        (DVec3::ZERO, DVec3::ZERO)
    );
}

#[test]
fn light_on_the_surface_and_just_off_it() {
    // d = 0: no L, the light contributes nothing (SPEC 4). d = 1e-300 straight above: L = +Z is
    // well defined, diffuse = Ii kd; with inverse-square attenuation 1/d^2 overflows to infinity,
    // which the oracle treats as degenerate (nothing) rather than writing Inf.
    let m = mat(0.9, 0.6, 10.0);
    let p = DVec3::new(1.0, 2.0, 3.0);
    let at = Light::Point {
        position: p,
        intensity: DVec3::ONE,
        attenuation: None,
    };
    let (d, s) = check(
        "d = 0",
        at,
        p + DVec3::Z,
        p,
        DVec3::Z,
        &m,
        SpecularModel::Phong,
    );
    assert_eq!((d, s), (0.0, 0.0));
    let tiny = DVec3::new(0.0, 0.0, 1e-300);
    let near = Light::Point {
        position: tiny,
        intensity: DVec3::ONE,
        attenuation: None,
    };
    let (d, _) = check(
        "d = 1e-300",
        near,
        DVec3::new(0.0, 1.0, 1.0),
        DVec3::ZERO,
        DVec3::Z,
        &m,
        SpecularModel::Phong,
    );
    assert_eq!(d, 0.9);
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
    assert!(b.total.is_finite(), "{b:?}");
}

#[test]
fn eye_on_the_surface_and_grazing() {
    // Eye at P: no V, so no specular and the diffuse is unchanged. Eye in the tangent plane
    // (N.V = 0): V is defined, the Phong specular follows R.V.
    let m = mat(0.9, 0.6, 10.0);
    let p = DVec3::new(0.5, 0.5, 0.0);
    let light = Light::Point {
        position: DVec3::new(0.5, 0.5, 4.0),
        intensity: DVec3::ONE,
        attenuation: None,
    };
    let (d, s) = check("eye at P", light, p, p, DVec3::Z, &m, SpecularModel::Phong);
    assert_eq!(s, 0.0);
    assert!((d - 0.9).abs() <= 1e-15);
    for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
        check(
            "eye grazing",
            light,
            p + DVec3::new(3.0, 0.0, 0.0),
            p,
            DVec3::Z,
            &m,
            spec,
        );
        check(
            "eye grazing 1e-9",
            light,
            p + DVec3::new(3.0, 0.0, 3e-9),
            p,
            DVec3::Z,
            &m,
            spec,
        );
    }
}

#[test]
fn exponents_from_0_to_1e6_on_and_near_the_reflection_ray() {
    // Light at 45 degrees, eye on the mirror ray (R.V = 1 exactly in real numbers): spec = 1 for
    // every n within (1 + n) round-offs. Off the ray by an angle a, R.V = cos a and spec = cos(a)^n:
    // for n = 1e6 the highlight is ~1e-3 radians wide, so a in {1e-5, 1e-4, 1e-3, 1e-2} goes from the
    // peak to nothing; every value matches the double-double evaluation within the absolute bound.
    let p = DVec3::new(0.1, 0.2, 0.3);
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let light = Light::Directional {
        direction: DVec3::new(s2, 0.0, -s2),
        intensity: DVec3::ONE,
    };
    for n in [0.0, 0.5, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6] {
        let m = mat(0.0, 1.0, n);
        let (_, s) = check(
            &format!("on ray n={n}"),
            light,
            p + DVec3::new(2.0, 0.0, 2.0),
            p,
            DVec3::Z,
            &m,
            SpecularModel::Phong,
        );
        assert!(
            (s - 1.0).abs() <= ILLUMINATION_TERM_ABS * (1.0 + n),
            "n = {n}: {s}"
        );
        for a in [1e-5, 1e-4, 1e-3, 1e-2] {
            let (sa, ca) = (std::f64::consts::FRAC_PI_4 + a).sin_cos();
            let eye = p + DVec3::new(sa, 0.0, ca) * 3.0;
            for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
                check(
                    &format!("off ray {a} n={n}"),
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
}

#[test]
fn far_from_the_origin_the_model_only_loses_what_the_inputs_lost() {
    // The same configuration translated by 1e3 .. 1e7: the inputs themselves are rounded to
    // ulp(1e7) = 2e-9, so the exact answer for the rounded inputs moves; the oracle still matches
    // the double-double evaluation of those same inputs within the absolute bound.
    let m = mat(0.9, 0.6, 32.0);
    for t in [1e3, 1e4, 1e5, 1e6, 1e7] {
        let o = DVec3::new(t, -t, 0.5 * t);
        let light = Light::Point {
            position: o + DVec3::new(1.0, 2.0, 3.0),
            intensity: DVec3::ONE,
            attenuation: None,
        };
        for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
            check(
                &format!("t = {t}"),
                light,
                o + DVec3::new(-1.0, 1.0, 4.0),
                o + DVec3::new(0.1, 0.2, 0.0),
                DVec3::Z,
                &m,
                spec,
            );
        }
    }
}

#[test]
fn the_double_double_reference_is_more_precise_than_f64() {
    // Self-check of the support code: (1 + 2^-60) - 1 is lost in f64 but kept in double-double, and
    // sqrt(2)^2 = 2 to ~1e-32.
    let x = Dd::from(1.0) + Dd::from(2f64.powi(-60));
    assert_eq!((x - Dd::from(1.0)).to_f64(), 2f64.powi(-60));
    let r = Dd::from(2.0).sqrt();
    let e = r * r - Dd::from(2.0);
    assert!(e.to_f64().abs() < 1e-30, "{e:?}");
}
