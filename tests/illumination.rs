//! The illumination model (docs/conventions.md#illumination): analytic cases with derivations, and
//! invariants.

use approx::assert_abs_diff_eq;
use glam::{DMat3, DQuat, DVec3};
use phong_oracle::reference::illumination::{Lighting, Model, clamped_pow};
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::{Light, Material, RenderSettings, SpecularModel};
use phong_oracle::tolerance::{ILLUMINATION_REL, RIGID_MOTION_REL};
use proptest::prelude::*;

fn mat(ka: f64, kd: f64, ks: f64, n: f64) -> Material {
    Material {
        name: "m".into(),
        ka: DVec3::splat(ka),
        kd: DVec3::splat(kd),
        ks: DVec3::splat(ks),
        n,
    }
}

fn lighting<'a>(
    lights: &'a [Light],
    eye: DVec3,
    specular: SpecularModel,
    clamp: bool,
) -> Lighting<'a> {
    let settings = RenderSettings {
        specular,
        clamp,
        ..RenderSettings::default()
    };
    Lighting {
        ambient: DVec3::splat(0.1),
        lights,
        eye,
        model: Model::new(&settings, Deviations::NONE),
    }
}

fn point(position: DVec3, i: f64) -> Light {
    Light::Point {
        position,
        intensity: DVec3::splat(i),
        attenuation: None,
    }
}

/// Bound for a value v computed with about 64 f64 operations and an exponent n.
fn rel(v: f64, n: f64) -> f64 {
    v.abs() * ILLUMINATION_REL * (1.0 + n) + f64::MIN_POSITIVE
}

#[test]
fn light_along_the_normal() {
    // N = L = V = +Z: N.L = 1, R = 2N - L = +Z, R.V = 1, so
    // I = ka Ia + Ii (kd + ks) = 0.7 * 0.1 + 0.5 * (0.9 + 0.6) = 0.82 (unclamped, < 1 anyway).
    let lights = [point(DVec3::new(0.0, 0.0, 4.0), 0.5)];
    let l = lighting(
        &lights,
        DVec3::new(0.0, 0.0, 2.0),
        SpecularModel::Phong,
        true,
    );
    let b = l.breakdown(DVec3::ZERO, DVec3::Z, &mat(0.7, 0.9, 0.6, 10.0));
    assert_abs_diff_eq!(b.lights[0].diffuse.x, 0.45, epsilon = rel(0.45, 0.0));
    assert_abs_diff_eq!(b.lights[0].specular.x, 0.3, epsilon = rel(0.3, 10.0));
    assert_abs_diff_eq!(b.total.x, 0.82, epsilon = rel(0.82, 10.0));
}

#[test]
fn light_at_ninety_degrees_gives_no_diffuse_and_no_specular() {
    // L = +X on a surface with N = +Z: N.L = 0 exactly, so max(0, N.L) = 0 and the gate
    // [N.L > 0] is closed: only ambient remains, 0.7 * 0.1 = 0.07.
    let lights = [point(DVec3::new(3.0, 0.0, 0.0), 1.0)];
    let l = lighting(
        &lights,
        DVec3::new(-1.0, 0.0, 1.0),
        SpecularModel::Phong,
        true,
    );
    let b = l.breakdown(DVec3::ZERO, DVec3::Z, &mat(0.7, 0.9, 0.6, 10.0));
    assert_eq!(b.lights[0].diffuse, DVec3::ZERO);
    assert_eq!(b.lights[0].specular, DVec3::ZERO);
    assert_abs_diff_eq!(b.total.x, 0.07, epsilon = rel(0.07, 0.0));
}

#[test]
fn light_behind_the_surface_gives_no_specular_even_on_the_mirror_ray() {
    // Light at -Z, eye at -Z too (both behind the surface N = +Z): L = -Z, N.L = -1, so the diffuse
    // term is max(0, -1) = 0 and the specular gate [N.L > 0] is closed, although
    // R = 2(N.L)N - L = -2Z + Z = -Z and V = -Z give R.V = 1: an ungated model would add ks Ii.
    let lights = [point(DVec3::new(0.0, 0.0, -5.0), 1.0)];
    let l = lighting(
        &lights,
        DVec3::new(0.0, 0.0, -2.0),
        SpecularModel::Phong,
        false,
    );
    let m = mat(0.0, 0.9, 0.6, 10.0);
    let b = l.breakdown(DVec3::ZERO, DVec3::Z, &m);
    assert_eq!(b.total, DVec3::ZERO);
    // The deliberate mistake shows what the gate prevents: specular 0.6 * 1 * 1^10 = 0.6.
    let mut ungated = l.clone();
    ungated.model.deviations = Deviation::SpecularNotGated.into();
    assert_abs_diff_eq!(
        ungated.shade(DVec3::ZERO, DVec3::Z, &m).x,
        0.6,
        epsilon = rel(0.6, 10.0)
    );
}

#[test]
fn viewer_on_the_reflection_ray_sees_the_full_highlight() {
    // N = +Z, light at (-1, 0, 1) * 3 so L = (-1, 0, 1)/sqrt2, N.L = 1/sqrt2; R = 2(N.L)N - L =
    // (1, 0, 1)/sqrt2. Eye on that ray at (2, 0, 2): V = R, R.V = 1, so spec = 1 for every n:
    // specular = Ii ks = 0.6, diffuse = Ii kd / sqrt2 = 0.9 / sqrt2.
    let lights = [point(DVec3::new(-3.0, 0.0, 3.0), 1.0)];
    let l = lighting(
        &lights,
        DVec3::new(2.0, 0.0, 2.0),
        SpecularModel::Phong,
        false,
    );
    for n in [0.0, 1.0, 10.0, 1000.0, 1e6] {
        let b = l.breakdown(DVec3::ZERO, DVec3::Z, &mat(0.0, 0.9, 0.6, n));
        assert_abs_diff_eq!(b.lights[0].specular.x, 0.6, epsilon = rel(0.6, n));
        assert_abs_diff_eq!(
            b.lights[0].diffuse.x,
            0.9 / 2f64.sqrt(),
            epsilon = rel(0.9, 0.0)
        );
    }
}

#[test]
fn blinn_and_phong_on_the_same_point() {
    // N = +Z, L = (-1,0,1)/sqrt2 (45 degrees), V = +Z (eye straight above).
    // Phong: R = (1,0,1)/sqrt2, R.V = cos 45 = 1/sqrt2, spec = (1/sqrt2)^n.
    // Blinn: H = normalize(L + V) is at 22.5 degrees from N, N.H = cos 22.5 = 0.923879532511,
    // spec = cos(22.5)^n. With n = 8: Phong 2^-4 = 0.0625, Blinn 0.923879532511^8 = 0.530790042945.
    let lights = [Light::Directional {
        direction: DVec3::new(1.0, 0.0, -1.0).normalize(),
        intensity: DVec3::ONE,
    }];
    let m = mat(0.0, 0.0, 1.0, 8.0);
    let phong = lighting(
        &lights,
        DVec3::new(0.0, 0.0, 5.0),
        SpecularModel::Phong,
        false,
    );
    let blinn = lighting(
        &lights,
        DVec3::new(0.0, 0.0, 5.0),
        SpecularModel::Blinn,
        false,
    );
    assert_abs_diff_eq!(
        phong.shade(DVec3::ZERO, DVec3::Z, &m).x,
        0.0625,
        epsilon = rel(0.0625, 8.0)
    );
    let cos22 = (std::f64::consts::PI / 8.0).cos();
    assert_abs_diff_eq!(cos22.powi(8), 0.530790042945, epsilon = 5e-13);
    assert_abs_diff_eq!(
        blinn.shade(DVec3::ZERO, DVec3::Z, &m).x,
        cos22.powi(8),
        epsilon = rel(0.53, 8.0)
    );
}

#[test]
fn attenuation_divides_by_the_polynomial() {
    // Light 2 units straight above: d = 2, N.L = 1; [kc, kl, kq] = [1, 0.5, 0.25]:
    // att = 1 / (1 + 0.5*2 + 0.25*4) = 1/3, diffuse = Ii kd att = 0.9 / 3 = 0.3.
    let lights = [Light::Point {
        position: DVec3::new(0.0, 0.0, 2.0),
        intensity: DVec3::ONE,
        attenuation: Some([1.0, 0.5, 0.25]),
    }];
    let l = lighting(
        &lights,
        DVec3::new(1.0, 0.0, 1.0),
        SpecularModel::Phong,
        false,
    );
    let b = l.breakdown(DVec3::ZERO, DVec3::Z, &mat(0.0, 0.9, 0.0, 1.0));
    assert_abs_diff_eq!(b.lights[0].diffuse.x, 0.3, epsilon = rel(0.3, 0.0));
    // Inverse-square ([0, 0, 1]) at d = 2: 0.9 / 4.
    let lights = [Light::Point {
        position: DVec3::new(0.0, 0.0, 2.0),
        intensity: DVec3::ONE,
        attenuation: Some([0.0, 0.0, 1.0]),
    }];
    let l = lighting(
        &lights,
        DVec3::new(1.0, 0.0, 1.0),
        SpecularModel::Phong,
        false,
    );
    assert_abs_diff_eq!(
        l.shade(DVec3::ZERO, DVec3::Z, &mat(0.0, 0.9, 0.0, 1.0)).x,
        0.225,
        epsilon = rel(0.225, 0.0)
    );
}

#[test]
fn degenerate_configurations_give_no_nan() {
    let m = mat(0.7, 0.9, 0.6, 0.0);
    // Light exactly at P: no L, the light contributes nothing; ambient only.
    let lights = [point(DVec3::ZERO, 1.0)];
    let l = lighting(
        &lights,
        DVec3::new(0.0, 0.0, 1.0),
        SpecularModel::Phong,
        false,
    );
    let b = l.breakdown(DVec3::ZERO, DVec3::Z, &m);
    assert_eq!(b.lights[0].diffuse + b.lights[0].specular, DVec3::ZERO);
    assert_abs_diff_eq!(b.total.x, 0.07, epsilon = rel(0.07, 0.0));
    // Eye exactly at P: no V, no specular; diffuse still counts (Ii kd N.L = 0.9).
    let lights = [point(DVec3::new(0.0, 0.0, 1.0), 1.0)];
    for spec in [SpecularModel::Phong, SpecularModel::Blinn] {
        let l = lighting(&lights, DVec3::ZERO, spec, false);
        let b = l.breakdown(DVec3::ZERO, DVec3::Z, &m);
        assert_eq!(b.lights[0].specular, DVec3::ZERO);
        assert_abs_diff_eq!(b.lights[0].diffuse.x, 0.9, epsilon = rel(0.9, 0.0));
    }
    // Blinn with L = -V (no half vector) contributes no specular (and N.L > 0 keeps the gate open).
    let lights = [Light::Directional {
        direction: DVec3::new(0.0, -1.0, -1.0).normalize(),
        intensity: DVec3::ONE,
    }];
    let l = lighting(
        &lights,
        DVec3::new(0.0, -1.0, -1.0),
        SpecularModel::Blinn,
        false,
    );
    let b = l.breakdown(DVec3::ZERO, DVec3::new(0.0, 0.6, 0.8), &m);
    assert!(b.total.is_finite());
    assert_eq!(b.lights[0].specular, DVec3::ZERO);
}

#[test]
fn max_zero_power_is_zero_at_the_clamp_for_every_exponent() {
    // docs/conventions.md#degenerate-cases: max(0, x)^n is 0 when x <= 0, for every n including 0
    // (no 0^0 = 1).
    for n in [0.0, 0.5, 1.0, 10.0, 1e6] {
        assert_eq!(clamped_pow(0.0, n), 0.0);
        assert_eq!(clamped_pow(-0.5, n), 0.0);
        assert_eq!(clamped_pow(1.0, n), 1.0);
    }
    assert_eq!(clamped_pow(0.5, 0.0), 1.0);
    // A base that round-off pushed just above 1 does not explode for a huge exponent.
    assert_eq!(clamped_pow(1.0 + f64::EPSILON, 1e300), 1.0);
}

// ---- invariants over random configurations -------------------------------------------------------

fn unit() -> impl Strategy<Value = DVec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter_map("non-zero", |(x, y, z)| DVec3::new(x, y, z).try_normalize())
}

fn pos() -> impl Strategy<Value = DVec3> {
    (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn material() -> impl Strategy<Value = Material> {
    // Exponents biased toward the extremes: 0, small, and large.
    let n = prop_oneof![Just(0.0), 0.0..4.0f64, 1.0..200.0f64, Just(1e4)];
    (0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64, n).prop_map(|(a, d, s, n)| mat(a, d, s, n))
}

fn light() -> impl Strategy<Value = Light> {
    // Point lights (some grazing: placed near the tangent plane) and directional lights.
    prop_oneof![
        (pos(), 0.0..2.0f64).prop_map(|(p, i)| point(p, i)),
        (unit(), 0.0..2.0f64).prop_map(|(d, i)| Light::Directional {
            direction: d,
            intensity: DVec3::splat(i)
        }),
        (-1.0..1.0f64, -1.0..1.0f64, -1e-9..1e-9f64, 0.0..2.0f64)
            .prop_map(|(x, y, z, i)| point(DVec3::new(x, y, z), i)),
    ]
}

fn config() -> impl Strategy<Value = (DVec3, DVec3, DVec3, Vec<Light>, Material, bool)> {
    (
        pos(),
        unit(),
        pos(),
        prop::collection::vec(light(), 0..4),
        material(),
        any::<bool>(),
    )
}

fn model(spec: SpecularModel, clamp: bool) -> Model {
    Model::new(
        &RenderSettings {
            specular: spec,
            clamp,
            ..RenderSettings::default()
        },
        Deviations::NONE,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn finite_and_clamped((p, n, eye, lights, m, blinn) in config()) {
        let spec = if blinn { SpecularModel::Blinn } else { SpecularModel::Phong };
        for clamp in [false, true] {
            let l = Lighting { ambient: DVec3::splat(0.2), lights: &lights, eye, model: model(spec, clamp) };
            let b = l.breakdown(p, n, &m);
            prop_assert!(b.total.is_finite(), "{:?}", b);
            for t in &b.lights {
                prop_assert!(t.diffuse.is_finite() && t.specular.is_finite());
                prop_assert!(t.diffuse.min_element() >= 0.0 && t.specular.min_element() >= 0.0);
            }
            if clamp {
                prop_assert!(b.total.min_element() >= 0.0 && b.total.max_element() <= 1.0);
            }
        }
    }

    #[test]
    fn ambient_ignores_normal_and_view_and_diffuse_ignores_view(
        (p, n, eye, lights, m, blinn) in config(), n2 in unit(), eye2 in pos()
    ) {
        let spec = if blinn { SpecularModel::Blinn } else { SpecularModel::Phong };
        let a = Lighting { ambient: DVec3::splat(0.2), lights: &lights, eye, model: model(spec, false) };
        let b = Lighting { eye: eye2, ..a.clone() };
        let ba = a.breakdown(p, n, &m);
        prop_assert_eq!(ba.ambient, a.breakdown(p, n2, &m).ambient);
        prop_assert_eq!(ba.ambient, b.breakdown(p, n2, &m).ambient);
        let bb = b.breakdown(p, n, &m);
        for (x, y) in ba.lights.iter().zip(&bb.lights) {
            prop_assert_eq!(x.diffuse, y.diffuse);
        }
    }

    #[test]
    fn terms_scale_linearly_with_coefficients_and_intensity(
        (p, n, eye, lights, m, blinn) in config(), k in 0.0..4.0f64
    ) {
        let spec = if blinn { SpecularModel::Blinn } else { SpecularModel::Phong };
        let base = Lighting { ambient: DVec3::splat(0.2), lights: &lights, eye, model: model(spec, false) };
        let b0 = base.breakdown(p, n, &m);
        let scaled_m = Material { ka: m.ka * k, kd: m.kd * k, ks: m.ks * k, ..m.clone() };
        let b1 = base.breakdown(p, n, &scaled_m);
        let brighter: Vec<Light> = lights.iter().map(|l| match *l {
            Light::Point { position, intensity, attenuation } => Light::Point { position, intensity: intensity * k, attenuation },
            Light::Directional { direction, intensity } => Light::Directional { direction, intensity: intensity * k },
        }).collect();
        let b2 = Lighting { lights: &brighter, ..base.clone() }.breakdown(p, n, &m);
        // One extra multiply each: 2 ulps of the scaled value.
        let tol = |v: f64| v.abs() * 4.0 * f64::EPSILON + f64::MIN_POSITIVE;
        prop_assert!((b1.ambient.x - k * b0.ambient.x).abs() <= tol(k * b0.ambient.x));
        for ((t0, t1), t2) in b0.lights.iter().zip(&b1.lights).zip(&b2.lights) {
            for (a, b) in [(t0.diffuse.x * k, t1.diffuse.x), (t0.specular.x * k, t1.specular.x),
                           (t0.diffuse.x * k, t2.diffuse.x), (t0.specular.x * k, t2.specular.x)] {
                prop_assert!((a - b).abs() <= tol(a), "{} vs {} (k = {})", a, b, k);
            }
        }
    }

    #[test]
    fn rigid_motion_leaves_the_result_unchanged(
        (p, n, eye, lights, m, blinn) in config(),
        axis in unit(), angle in -3.2..3.2f64, t in pos().prop_map(|v| v * 10.0)
    ) {
        // Keep the configuration away from the degenerate spots, where a rounding can switch a
        // term on or off (those are tested on their own above).
        prop_assume!((eye - p).length() > 0.1);
        let spec = if blinn { SpecularModel::Blinn } else { SpecularModel::Phong };
        let q = DMat3::from_quat(DQuat::from_axis_angle(axis, angle));
        let mv = |v: DVec3| q * v + t;
        let moved: Vec<Light> = lights.iter().map(|l| match *l {
            Light::Point { position, intensity, attenuation } => Light::Point { position: mv(position), intensity, attenuation },
            Light::Directional { direction, intensity } => Light::Directional { direction: q * direction, intensity },
        }).collect();
        for l in &lights {
            if let Light::Point { position, .. } = l {
                prop_assume!((*position - p).length() > 0.1);
                let nl = n.dot((*position - p).normalize());
                prop_assume!(nl.abs() > 1e-6);
            }
            if let Light::Directional { direction, .. } = l {
                prop_assume!(n.dot(-*direction).abs() > 1e-6);
            }
        }
        let a = Lighting { ambient: DVec3::splat(0.2), lights: &lights, eye, model: model(spec, false) };
        let b = Lighting { ambient: DVec3::splat(0.2), lights: &moved, eye: mv(eye), model: model(spec, false) };
        let ta = a.shade(p, n, &m);
        let tb = b.shade(mv(p), q * n, &m);
        let scale = 1.0 + ta.max_element();
        let bound = RIGID_MOTION_REL * (1.0 + m.n) * scale;
        prop_assert!((ta - tb).abs().max_element() <= bound,
            "expected {:?}, got {:?}, difference {:?}, bound {}", ta, tb, (ta - tb).abs(), bound);
    }
}
