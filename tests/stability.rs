//! Hard cases stay numerically stable. The cases, their expected behaviour and their
//! bounds live in `phong_oracle::stability` (so `bench` and `report` can print them); this file
//! asserts each one and checks the double-double support itself.

use phong_oracle::stability::{self, Case, dd::Dd};

fn assert_case(c: Case) {
    assert!(
        c.pass(),
        "{} ({}): {}\n  expected: {}",
        c.name,
        c.renderer,
        c.detail,
        c.expected
    );
}

#[test]
fn grazing_light() {
    assert_case(stability::grazing_light());
}

#[test]
fn light_on_surface() {
    assert_case(stability::light_on_surface());
}

#[test]
fn eye_on_surface() {
    assert_case(stability::eye_on_surface());
}

#[test]
fn exponents_near_reflection() {
    assert_case(stability::exponents_near_reflection());
}

#[test]
fn far_from_origin() {
    assert_case(stability::far_from_origin());
}

#[test]
fn opposite_normals() {
    assert_case(stability::opposite_normals());
}

#[test]
fn degenerate_triangles() {
    assert_case(stability::degenerate_triangles());
}

#[test]
fn behind_the_eye() {
    assert_case(stability::behind_the_eye());
}

#[test]
fn translated_scene() {
    assert_case(stability::translated_scene());
}

#[test]
fn fast_hard_cases() {
    assert_case(stability::fast_hard_cases());
}

#[test]
fn the_double_double_reference_is_more_precise_than_f64() {
    // (1 + 2^-60) - 1 is lost in f64 but kept in double-double, and sqrt(2)^2 = 2 to ~1e-32.
    let x = Dd::from(1.0) + Dd::from(2f64.powi(-60));
    assert_eq!((x - Dd::from(1.0)).to_f64(), 2f64.powi(-60));
    let r = Dd::from(2.0).sqrt();
    let e = r * r - Dd::from(2.0);
    assert!(e.to_f64().abs() < 1e-30, "{e:?}");
}

#[test]
fn a_wrong_oracle_fails_the_double_double_check() {
    // The check can fail: a specular computed with the tutorial's L.V differs from the
    // double-double R.V evaluation by far more than the bound.
    use glam::DVec3;
    use phong_oracle::reference::illumination::{Lighting, Model};
    use phong_oracle::reference::{Deviation, Deviations};
    use phong_oracle::scene::{Light, Material, RenderSettings, SpecularModel};
    let m = Material {
        name: "m".into(),
        ka: DVec3::ZERO,
        kd: DVec3::ZERO,
        ks: DVec3::ONE,
        n: 10.0,
    };
    let light = Light::Point {
        position: DVec3::new(1.0, 1.0, 5.0),
        intensity: DVec3::ONE,
        attenuation: None,
    };
    let eye = DVec3::new(1.0, 2.0, 5.0);
    let p = DVec3::new(0.333, 1.0, 1.0);
    let lights = [light];
    let wrong = Lighting {
        ambient: DVec3::ZERO,
        lights: &lights,
        eye,
        model: Model::new(
            &RenderSettings::default(),
            Deviations::from(Deviation::LvInsteadOfRv),
        ),
    };
    let (_, rs) = stability::dd_terms(&light, eye, p, DVec3::Z, &m, SpecularModel::Phong);
    let got = wrong.breakdown(p, DVec3::Z, &m).lights[0].specular.x;
    assert!(
        (got - rs).abs() > 1e3 * phong_oracle::tolerance::ILLUMINATION_TERM_ABS * 11.0,
        "{got} vs {rs}"
    );
    let _ = Deviations::NONE;
}
