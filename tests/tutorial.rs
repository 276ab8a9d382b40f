//! CSC418 Tutorial 7's worked example (SPEC section 8), derived by hand and checked against the
//! oracle, plus the slip the tutorial makes (L.V in place of R.V).

use approx::assert_abs_diff_eq;
use glam::DVec3;
use phong_oracle::reference::{Deviation, Deviations, Lighting, point};
use phong_oracle::scene::load_scene;
use phong_oracle::tolerance::{ILLUMINATION_REL, THREE_DECIMALS, three_decimal_power_bound};
use std::path::Path;

/// Hand-derived values below are quoted to 12 significant digits: half a unit of the last digit.
const QUOTED: f64 = 5e-12;

fn tutorial(name: &str) -> phong_oracle::scene::Scene {
    load_scene(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/scenes")
            .join(name),
    )
    .unwrap()
}

const P: DVec3 = DVec3::new(0.333, 1.0, 1.0);

// Hand derivation (exact arithmetic on the inputs, decimals rounded only where quoted):
//   N   = (P1 - P3) x (P2 - P3) = (1,1,0) x (0,2,0) = (0, 0, 2) -> (0, 0, 1)
//   L   = (1,1,5) - P = (0.667, 0, 4), |L|^2 = 0.444889 + 16 = 16.444889, |L| = 4.05522983319
//       -> L = (0.164478963570, 0, 0.986380591122)
//   N.L = 0.986380591122
//   R   = 2 (N.L) N - L = (-0.164478963570, 0, 0.986380591122)
//   V   = (1,2,5) - P = (0.667, 1, 4), |V|^2 = 17.444889 -> V = (0.159695150753, 0.239423014623, 0.957692058490)
//   R.V = -0.164478963570 * 0.159695150753 + 0.986380591122 * 0.957692058490 = 0.918382365884
//   L.V =  0.164478963570 * 0.159695150753 + 0.986380591122 * 0.957692058490 = 0.970915351650
//   ambient  = Ia ka = 0.1 * 0.7 = 0.07
//   diffuse  = Ii kd (N.L) = 0.45 * 0.986380591122 = 0.443871266005
//   specular = Ii ks (R.V)^10 = 0.3 * 0.426810761657 = 0.128043228497
//   total    = 0.07 + 0.443871266005 + 0.128043228497 = 0.641914494502  (< 1: the clamp is idle)
const N_DOT_L: f64 = 0.986380591122;
const R_DOT_V: f64 = 0.918382365884;
const L_DOT_V: f64 = 0.970915351650;
const DIFFUSE: f64 = 0.443871266005;
const SPECULAR: f64 = 0.128043228497;
const TOTAL: f64 = 0.641914494502;

#[test]
fn hand_derivation_is_consistent() {
    // The quoted intermediates reproduce the quoted terms (so the constants above are not typos).
    assert_abs_diff_eq!(0.45 * N_DOT_L, DIFFUSE, epsilon = QUOTED * 2.0);
    assert_abs_diff_eq!(0.3 * R_DOT_V.powi(10), SPECULAR, epsilon = QUOTED * 10.0);
    assert_abs_diff_eq!(0.07 + DIFFUSE + SPECULAR, TOTAL, epsilon = QUOTED * 3.0);
    // And the vectors: L and V from their components, R.V and L.V from them.
    let l = DVec3::new(0.667, 0.0, 4.0).normalize();
    let v = DVec3::new(0.667, 1.0, 4.0).normalize();
    let r = 2.0 * l.z * DVec3::Z - l;
    assert_abs_diff_eq!(l.z, N_DOT_L, epsilon = QUOTED);
    assert_abs_diff_eq!(r.dot(v), R_DOT_V, epsilon = QUOTED);
    assert_abs_diff_eq!(l.dot(v), L_DOT_V, epsilon = QUOTED);
}

#[test]
fn worked_example_correct_values() {
    let scene = tutorial("tutorial7.toml");
    let on = point::surface_at(&scene, P).expect("P lies on the triangle");
    assert_eq!(on.normal, DVec3::Z, "face normal (0,0,1)");
    let b = Lighting::new(&scene, Deviations::NONE).breakdown(P, on.normal, &scene.materials[0]);
    let bound = |v: f64| v * ILLUMINATION_REL * 11.0 + QUOTED; // (1 + n) for the power, n = 10
    for c in 0..3 {
        assert_abs_diff_eq!(b.ambient[c], 0.07, epsilon = bound(0.07));
        assert_abs_diff_eq!(b.lights[0].diffuse[c], DIFFUSE, epsilon = bound(DIFFUSE));
        assert_abs_diff_eq!(b.lights[0].specular[c], SPECULAR, epsilon = bound(SPECULAR));
        assert_abs_diff_eq!(b.total[c], TOTAL, epsilon = bound(TOTAL));
    }
}

#[test]
fn coloured_variant_multiplies_every_term_by_the_albedo() {
    // Albedo (0.5, 0, 0) multiplies ambient, diffuse and specular (specular_color defaults to the
    // albedo): total = 0.5 * 0.641914494502 = 0.320957247251 in red, 0 elsewhere. The tutorial's
    // (0.369, 0, 0) is 0.5 times its own (wrong) 0.738.
    let scene = tutorial("tutorial7_red.toml");
    let on = point::surface_at(&scene, P).unwrap();
    let b = Lighting::new(&scene, Deviations::NONE).breakdown(P, on.normal, &scene.materials[0]);
    assert_abs_diff_eq!(
        b.total.x,
        0.5 * TOTAL,
        epsilon = TOTAL * ILLUMINATION_REL * 11.0 + QUOTED
    );
    assert_eq!((b.total.y, b.total.z), (0.0, 0.0));
    assert_abs_diff_eq!(
        b.lights[0].specular.x,
        0.5 * SPECULAR,
        epsilon = SPECULAR * ILLUMINATION_REL * 11.0 + QUOTED
    );
}

#[test]
fn tutorial_printed_numbers_come_from_l_dot_v() {
    let scene = tutorial("tutorial7.toml");
    let m = &scene.materials[0];
    let correct = Lighting::new(&scene, Deviations::NONE).breakdown(P, DVec3::Z, m);
    let slip = Lighting::new(&scene, Deviation::LvInsteadOfRv.into()).breakdown(P, DVec3::Z, m);
    // The tutorial's chain: L.V = 0.970915 printed as 0.971, 0.971^10 = 0.74530, x 0.3 = 0.22359
    // printed 0.224; 0.5 * 0.9 * 0.986 = 0.4437 printed 0.444; 0.07 + 0.444 + 0.224 = 0.738.
    assert_eq!((L_DOT_V * 1000.0).round() / 1000.0, 0.971);
    assert_eq!((0.3f64 * 0.971f64.powi(10) * 1000.0).round(), 224.0);
    // With L.V, every printed number is within the rounding of a three-decimal hand calculation;
    // with R.V the specular and the total are far outside it.
    let spec_bound = three_decimal_power_bound(0.3, L_DOT_V, 10.0);
    let diffuse_bound = 0.45 * THREE_DECIMALS + THREE_DECIMALS;
    let total_bound = spec_bound + diffuse_bound + THREE_DECIMALS;
    let within = |got: f64, printed: f64, bound: f64| (got - printed).abs() <= bound;
    assert!(within(slip.ambient.x, 0.07, THREE_DECIMALS));
    assert!(within(slip.lights[0].diffuse.x, 0.444, diffuse_bound));
    assert!(
        within(slip.lights[0].specular.x, 0.224, spec_bound),
        "{} vs 0.224 +- {spec_bound}",
        slip.lights[0].specular.x
    );
    assert!(
        within(slip.total.x, 0.738, total_bound),
        "{} vs 0.738 +- {total_bound}",
        slip.total.x
    );
    assert!(!within(correct.lights[0].specular.x, 0.224, spec_bound));
    assert!(!within(correct.total.x, 0.738, total_bound));
    // Diffuse and ambient do not depend on the slip.
    assert_eq!(slip.lights[0].diffuse, correct.lights[0].diffuse);
    assert_eq!(slip.ambient, correct.ambient);
}
