//! The fast path against the f64 reference, bounded tier: over random scenes (cameras,
//! triangles, lights, materials, all three shading modes), at samples covered in both and
//! farther than the snapping slack from every edge, the images agree within the per-mode bounds
//! of `tolerance` (`fast_eval_abs`, `fast_gouraud_abs`, `fast_phong_abs`); coverage differs only
//! at samples within the slack of an edge. Plus the metamorphic test: translating scene and
//! camera by 1e5 keeps the fast image within the same bounds.
//!
//! Generator conditioning (documented limits of the bounded tier, each excluded for a reason):
//! - shading scenes are layered along the view axis (no interpenetration, no depth ties: a
//!   z-fight is a different surface, not an f32 error);
//! - every vertex normal faces every light with N.L >= 0.2 at every vertex, so no sample sits on
//!   the discontinuity of the specular gate [N.L > 0]; n >= 1 (max(0, x)^0 is discontinuous);
//! - triangles have raster altitudes >= 4 px and vertices within 3 half-diagonals of the image
//!   centre (the barycentric bound grows as 1 / altitude; slivers are covered by the coverage
//!   property and by tests/fast_coverage.rs).
//!
//! The coverage property has no such limits: degenerate, tiny, huge and behind-the-eye triangles.
//!
//! BSP: the reference draws `visibility = "bsp"` scenes with its z-buffer until the BSP module
//! lands, so the fast painter's image is compared with the reference z-buffer image
//! (docs/conventions.md#visibility: the same image for scenes without interpenetration), coverage
//! and flat colour.

// Pixels are indexed across several parallel arrays (images, hits, edge masks).
#![allow(clippy::needless_range_loop)]

mod fast_support;

use fast_support::{ExactCam, Rng, base, inside, scene, tri, with_triangles};
use glam::{DVec2, DVec3};
use phong_oracle::fast::{self, FastOptions};
use phong_oracle::image_io::Image;
use phong_oracle::reference::render::{self as reference, RenderOptions};
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::{Light, Scene, Shading, SpecularModel, Triangle, Visibility};
use phong_oracle::tolerance::*;
use proptest::prelude::*;

const W: u32 = 128;
const H: u32 = 96;

/// The discrete choices of a shading scene; geometry comes from `seed`.
#[derive(Debug, Clone)]
struct Params {
    seed: u64,
    shading: Shading,
    ortho: bool,
    blinn: bool,
    clamp: bool,
    two_sided: bool,
    exponent: f64,
    lights: usize,
    triangles: usize,
    attenuated: bool,
}

fn params() -> impl Strategy<Value = Params> {
    (
        any::<u64>(),
        prop_oneof![
            Just(Shading::Flat),
            Just(Shading::Gouraud),
            Just(Shading::Phong)
        ],
        prop::bool::weighted(0.25),
        any::<bool>(),
        any::<bool>(),
        prop::bool::weighted(0.2),
        // Biased toward large exponents, where x^n amplifies error the most. The integers go by
        // repeated squaring (127: all seven bits set, the longest chain), the rest by exp2.
        prop_oneof![
            Just(1.0),
            Just(2.0),
            Just(10.0),
            Just(32.0),
            Just(64.0),
            Just(127.0),
            1.0..100.0f64
        ],
        1usize..=2,
        1usize..=4,
        any::<bool>(),
    )
        .prop_map(
            |(
                seed,
                shading,
                ortho,
                blinn,
                clamp,
                two_sided,
                exponent,
                lights,
                triangles,
                attenuated,
            )| {
                Params {
                    seed,
                    shading,
                    ortho,
                    blinn,
                    clamp,
                    two_sided,
                    exponent,
                    lights,
                    triangles,
                    attenuated,
                }
            },
        )
}

/// A vector within `deg` degrees of `n`.
fn near(rng: &mut Rng, n: DVec3, deg: f64) -> DVec3 {
    let t = (deg.to_radians() * rng.next()).tan();
    (n + rng.unit().reject_from(n).normalize_or_zero() * t).normalize()
}

fn raster_altitude_ok(cam: &ExactCam, p: &[DVec3; 3]) -> bool {
    let poly = cam.raster_polygon(p);
    if poly.len() != 3 {
        return false;
    }
    let lim = 3.0 * DVec2::new(cam.w, cam.h).length() / 2.0;
    if poly
        .iter()
        .any(|&q| cam.magnitude(q) - DVec2::new(cam.w, cam.h).length() / 2.0 > lim)
    {
        return false;
    }
    let area2 = (poly[1] - poly[0]).perp_dot(poly[2] - poly[0]).abs();
    (0..3).all(|i| {
        let e = (poly[(i + 2) % 3] - poly[(i + 1) % 3]).length();
        e > 0.0 && area2 / e >= 4.0
    })
}

/// Builds a well-conditioned random scene, or None when the seed gives none in 100 tries.
fn shading_scene(p: &Params) -> Option<Scene> {
    let mut rng = Rng(p.seed);
    for _ in 0..100 {
        let dir = loop {
            let d = rng.unit();
            if d.y.abs() < 0.8 {
                break d;
            }
        };
        let eye = dir * (5.0 + 3.0 * rng.next());
        let target = rng.unit() * 0.3 * rng.next();
        let proj = if p.ortho {
            format!("ortho_height = {}", 4.0 + 2.0 * rng.next())
        } else {
            format!("fov_y_deg = {}", 35.0 + 25.0 * rng.next())
        };
        let camera = format!(
            "eye = [{}, {}, {}]\ntarget = [{}, {}, {}]\nup = [0, 1, 0]\n{proj}\nwidth = {W}\nheight = {H}\nnear = 0.1\nfar = 100",
            eye.x, eye.y, eye.z, target.x, target.y, target.z
        );
        let f = (target - eye).normalize();
        let mut lights = String::new();
        let mut light_pos = Vec::new();
        for _ in 0..p.lights {
            let i = [rng.next(), rng.next(), rng.next()].map(|x| 0.2 + 0.6 * x);
            if rng.next() < 0.7 {
                let lp = eye + rng.unit() * (1.0 + 2.0 * rng.next());
                let att = if p.attenuated {
                    "attenuation = [1, 0.1, 0.02]\n"
                } else {
                    ""
                };
                lights += &format!(
                    "[[light]]\nkind = \"point\"\nposition = [{}, {}, {}]\nintensity = [{}, {}, {}]\n{att}",
                    lp.x, lp.y, lp.z, i[0], i[1], i[2]
                );
                light_pos.push(Some(lp));
            } else {
                let d = near(&mut rng, f, 40.0);
                lights += &format!(
                    "[[light]]\nkind = \"directional\"\ndirection = [{}, {}, {}]\nintensity = [{}, {}, {}]\n",
                    d.x, d.y, d.z, i[0], i[1], i[2]
                );
                light_pos.push(None);
            }
            let _ = &light_pos;
        }
        let mut materials = String::new();
        for m in 0..2 {
            let c = [rng.next(), rng.next(), rng.next()];
            materials += &format!(
                "[[material]]\nname = \"m{m}\"\nka = {}\nkd = {}\nks = {}\nn = {}\nalbedo = [{}, {}, {}]\n",
                rng.next() * 0.5,
                rng.next(),
                rng.next(),
                p.exponent,
                c[0],
                c[1],
                c[2]
            );
        }
        let shading = match p.shading {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        };
        let text = format!(
            "[camera]\n{camera}\n[ambient]\nintensity = [0.2, 0.15, 0.1]\n{lights}{materials}\
             [render]\nshading = \"{shading}\"\nspecular = \"{}\"\nclamp = {}\ntwo_sided = {}\n\
             [[object]]\ntriangles = [[[0, 0, -100], [0, 0, -100], [0, 0, -100]]]\nmaterial = \"m0\"\n",
            if p.blinn { "blinn" } else { "phong" },
            p.clamp,
            p.two_sided
        );
        let s = scene(&text);
        let cam = ExactCam::new(&s.camera);
        // Triangles in layers along the view axis, tilted <= 40 degrees from facing the eye.
        let (r, u) = {
            let r = f.cross(DVec3::Y).normalize();
            (r, r.cross(f))
        };
        let mut tris = Vec::new();
        for k in 0..p.triangles {
            let c = target
                + f * ((k as f64 - (p.triangles as f64 - 1.0) / 2.0) * 1.3)
                + r * (rng.next() - 0.5) * 2.0
                + u * (rng.next() - 0.5) * 1.5;
            let normal = near(&mut rng, -f, 40.0);
            let (a, b) = {
                let a = normal.any_orthonormal_vector();
                (a, normal.cross(a))
            };
            let mut pts = [0.0, 2.1, 4.2].map(|ang: f64| {
                let ang = ang + rng.next() * 1.2;
                let rad = 0.5 + 0.6 * rng.next();
                c + (a * ang.cos() + b * ang.sin()) * rad
            });
            let mut face = (pts[0] - pts[2]).cross(pts[1] - pts[2]).normalize();
            if face.dot(eye - c) < 0.0 {
                pts.swap(0, 1);
                face = -face;
            }
            let n = [0, 1, 2].map(|_| near(&mut rng, face, 30.0));
            tris.push(Triangle {
                p: pts,
                n,
                material: k % 2,
                object: 0,
                shading: p.shading,
                normals_from_file: true,
            });
        }
        let ok_geometry = tris.iter().all(|t| raster_altitude_ok(&cam, &t.p));
        let ok_light = tris.iter().all(|t| {
            s.lights.iter().all(|l| {
                t.p.iter().all(|&pj| {
                    let l = match *l {
                        Light::Point { position, .. } => (position - pj).normalize(),
                        Light::Directional { direction, .. } => -direction,
                    };
                    t.n.iter()
                        .chain(std::iter::once(&t.face_normal().unwrap()))
                        .all(|ni| ni.dot(l) >= 0.2)
                })
            })
        });
        let ok_view = tris.iter().all(|t| {
            t.p.iter().all(|&pj| {
                let v = (s.camera.eye - pj).normalize();
                t.n.iter().all(|ni| ni.dot(v) >= 0.2)
            })
        });
        if ok_geometry && ok_light && ok_view {
            return Some(with_triangles(s, tris));
        }
    }
    None
}

/// Largest (|light - eye| + |P - eye|) / |light - P| over vertices and point lights.
fn kappa(s: &Scene) -> f64 {
    let eye = s.camera.eye;
    let mut k: f64 = 1.0;
    for t in &s.triangles {
        for &p in &t.p {
            for l in &s.lights {
                if let Light::Point { position, .. } = *l {
                    k = k.max(
                        ((position - eye).length() + (p - eye).length()) / (position - p).length(),
                    );
                }
            }
        }
    }
    k
}

/// The per-sample bound for the sample's triangle `t` (from the reference's hit), channel `c`.
struct Bounds {
    kappa: f64,
    bary: f64,
    /// Largest view-depth ratio of a triangle's vertices over the scene's triangles
    /// (`fast_bary_abs`, `fast_phong_abs`).
    depth_ratio: f64,
}

impl Bounds {
    fn new(s: &Scene) -> Bounds {
        let cam = ExactCam::new(&s.camera);
        let mut mag: f64 = 0.0;
        let mut h_min = f64::INFINITY;
        let mut depth_ratio: f64 = 1.0;
        for t in &s.triangles {
            depth_ratio = depth_ratio.max(cam.depth_ratio(&t.p));
            let poly = cam.raster_polygon(&t.p);
            let area2 = (poly[1] - poly[0]).perp_dot(poly[2] - poly[0]).abs();
            for i in 0..3 {
                mag = mag.max(cam.magnitude(poly[i]));
                h_min = h_min.min(area2 / (poly[(i + 2) % 3] - poly[(i + 1) % 3]).length());
            }
        }
        Bounds {
            kappa: kappa(s),
            bary: fast_bary_abs(mag, h_min, depth_ratio),
            depth_ratio,
        }
    }

    fn at(&self, s: &Scene, t: &Triangle, c: usize) -> f64 {
        let m = &s.materials[t.material];
        let (mut kd, mut ks) = (0.0, 0.0);
        for l in &s.lights {
            // att <= 1 / kc = 1 for the generator's attenuation.
            kd += l.intensity()[c] * m.kd[c];
            ks += l.intensity()[c] * m.ks[c];
        }
        let eval = fast_eval_abs(kd, ks, m.n, self.kappa);
        match t.shading {
            Shading::Flat => eval,
            Shading::Gouraud => {
                let range = m.ka[c] * s.ambient[c] + kd + ks;
                fast_gouraud_abs(eval, self.bary, range)
            }
            // Vertex normals within 30 degrees of the face normal: |interpolated| >= cos 30.
            Shading::Phong => fast_phong_abs(
                eval,
                self.bary,
                kd,
                ks,
                m.n,
                0.866,
                self.kappa,
                self.depth_ratio,
            ),
        }
    }
}

/// Samples within the coverage slack of any edge of any triangle.
fn near_edges(s: &Scene) -> Vec<bool> {
    let cam = ExactCam::new(&s.camera);
    let polys: Vec<(Vec<DVec2>, f64)> = s
        .triangles
        .iter()
        .map(|t| {
            let p = cam.raster_polygon(&t.p);
            let m = p.iter().map(|&q| cam.magnitude(q)).fold(0.0, f64::max);
            (p, fast_coverage_slack_px(m))
        })
        .collect();
    let (w, h) = (s.camera.width as usize, s.camera.height as usize);
    let mut out = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            out[y * w + x] = polys.iter().any(|(p, sl)| inside(p, q).1 <= *sl);
        }
    }
    out
}

/// Checks `fast` against `want` (the reference image of `s`) at samples covered in both and not
/// near an edge, with the per-sample bounds; coverage may differ only near edges. Returns the
/// number of samples compared.
fn check_bounded(s: &Scene, want: &Image, fast: &Image) -> Result<usize, String> {
    check_bounded_ratio(s, want, fast).map(|r| r.0)
}

/// [`check_bounded`], also returning the largest difference / bound seen.
fn check_bounded_ratio(s: &Scene, want: &Image, fast: &Image) -> Result<(usize, f64), String> {
    let hits = reference::sample_hits(s, &RenderOptions::default());
    let near = near_edges(s);
    let b = Bounds::new(s);
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for i in 0..want.pixels.len() {
        let (x, y) = (i % want.width as usize, i / want.width as usize);
        let (r, f) = (want.pixels[i], fast.pixels[i]);
        if r[3] != f[3] {
            if near[i] {
                continue;
            }
            return Err(format!(
                "pixel ({x}, {y}): coverage {} (fast) vs {} (reference), not near an edge",
                f[3], r[3]
            ));
        }
        if r[3] == 0.0 || near[i] {
            continue;
        }
        let Some(hit) = hits.values[i] else {
            return Err(format!("pixel ({x}, {y}): no reference hit"));
        };
        let t = &s.triangles[hit.triangle];
        for c in 0..3 {
            let bound = b.at(s, t, c);
            let d = (f[c] - r[c]).abs();
            worst = worst.max(d / bound);
            if d > bound {
                return Err(format!(
                    "pixel ({x}, {y}) channel {c} ({:?}): expected {}, actual {}, difference {d:e}, bound {bound:e}",
                    t.shading, r[c], f[c]
                ));
            }
        }
        compared += 1;
    }
    Ok((compared, worst))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn fast_agrees_with_the_reference_within_the_per_mode_bounds(p in params()) {
        let Some(s) = shading_scene(&p) else { return Ok(()) };
        let want = reference::render(&s, &RenderOptions::default());
        let got = fast::render(&s, &FastOptions::default()).unwrap();
        if let Err(e) = check_bounded(&s, &want, &got) {
            prop_assert!(false, "{e}");
        }
    }

    #[test]
    fn painters_order_gives_the_z_buffer_image_without_interpenetration(p in params()) {
        // Flat shading: a fragment's colour is its source triangle's, so the painter's image must
        // match the reference z-buffer image within the flat bound, away from edges.
        let p = Params { shading: Shading::Flat, ..p };
        let Some(mut s) = shading_scene(&p) else { return Ok(()) };
        s.render.visibility = Visibility::Bsp;
        let want = reference::render(&s, &RenderOptions { visibility: Some(Visibility::ZBuffer), ..Default::default() });
        let got = fast::render(&s, &FastOptions::default()).unwrap();
        if let Err(e) = check_bounded(&s, &want, &got) {
            prop_assert!(false, "{e}");
        }
    }

    #[test]
    fn translating_scene_and_camera_by_1e5_keeps_the_fast_image_within_bound(p in params(), axis in 0usize..3) {
        let Some(s) = shading_scene(&p) else { return Ok(()) };
        let mut d = DVec3::ZERO;
        d[axis] = 1e5;
        let moved = translated(&s, d);
        let want = reference::render(&s, &RenderOptions::default());
        let got = fast::render(&moved, &FastOptions::default()).unwrap();
        // The translated fast image is held to the same bound against the untranslated oracle.
        if let Err(e) = check_bounded(&s, &want, &got) {
            prop_assert!(false, "{e}");
        }
    }
}

fn translated(s: &Scene, d: DVec3) -> Scene {
    let mut m = s.clone();
    m.camera.eye += d;
    m.camera.target += d;
    for t in &mut m.triangles {
        for p in &mut t.p {
            *p += d;
        }
    }
    for l in &mut m.lights {
        if let Light::Point { position, .. } = l {
            *position += d;
        }
    }
    m
}

/// A random triangle for the coverage property: biased toward degenerate, tiny, huge and
/// behind-the-eye cases.
fn wild_triangle(rng: &mut Rng) -> [DVec3; 3] {
    let base = rng.unit() * 2.0 * rng.next();
    let kind = (rng.next() * 6.0) as usize;
    let scale = match kind {
        0 => 1e-3,
        1 => 1e3,
        _ => 0.3 + 2.0 * rng.next(),
    };
    let mut p = [0; 3].map(|_| base + rng.unit() * scale * rng.next());
    match kind {
        2 => p[2] = p[0] + (p[1] - p[0]) * rng.next(), // collinear
        3 => p[1] = p[0],                              // repeated vertex
        4 => p[0].z += 12.0,                           // behind the eye (eye at z = 6)
        _ => {}
    }
    p
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn coverage_differs_from_the_reference_only_within_the_slack_of_an_edge(seed in any::<u64>(), n in 1usize..8, ortho in any::<bool>()) {
        let mut rng = Rng(seed);
        let cam = if ortho {
            "eye = [0.2, 0.1, 6]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\northo_height = 5\nwidth = 64\nheight = 48\nnear = 0.5\nfar = 50"
        } else {
            "eye = [0.2, 0.1, 6]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 50\nwidth = 64\nheight = 48\nnear = 0.5\nfar = 50"
        };
        let tris: Vec<Triangle> = (0..n).map(|_| tri(wild_triangle(&mut rng), Shading::Flat)).collect();
        let s = with_triangles(base(cam, "ka = 1", "shading = \"flat\""), tris);
        let want = reference::coverage_counts(&s, &RenderOptions::default());
        let got = fast::coverage_counts(&s, &FastOptions::default()).unwrap();
        let near = near_edges(&s);
        for i in 0..got.len() {
            if got[i] != want.values[i] {
                prop_assert!(near[i], "pixel ({}, {}): fast covers {} times, reference {}, not near an edge",
                    i % 64, i / 64, got[i], want.values[i]);
            }
        }
    }
}

#[test]
fn the_bounded_check_fails_on_a_deliberately_wrong_image() {
    // A scene the check passes, then the same scene drawn with mistakes: each must fail.
    let p = Params {
        seed: 11,
        shading: Shading::Phong,
        ortho: false,
        blinn: false,
        clamp: true,
        two_sided: false,
        exponent: 32.0,
        lights: 1,
        triangles: 3,
        attenuated: false,
    };
    let s = shading_scene(&p).expect("a scene");
    let want = reference::render(&s, &RenderOptions::default());
    let good = fast::render(&s, &FastOptions::default()).unwrap();
    let n = check_bounded(&s, &want, &good).unwrap();
    assert!(n > 100, "only {n} samples compared");
    for d in [
        Deviation::BlinnInsteadOfPhong,
        Deviation::MissingAmbient,
        Deviation::YFlipped,
        Deviation::AffineInterpolation,
    ] {
        let opts = RenderOptions {
            deviations: Deviations::NONE.with(d),
            ..Default::default()
        };
        let wrong = reference::render(&s, &opts);
        assert!(
            check_bounded(&s, &want, &wrong).is_err(),
            "{d:?} passed the bounded check"
        );
    }
    // And a single pixel nudged just past its bound.
    let mut nudged = good.clone();
    let i = nudged.pixels.iter().position(|p| p[3] == 1.0).unwrap();
    let hits = reference::sample_hits(&s, &RenderOptions::default());
    let near = near_edges(&s);
    let i = (i..nudged.pixels.len())
        .find(|&j| nudged.pixels[j][3] == 1.0 && !near[j])
        .unwrap();
    let t = &s.triangles[hits.values[i].unwrap().triangle];
    nudged.pixels[i][1] = want.pixels[i][1] + 1.01 * Bounds::new(&s).at(&s, t, 1);
    assert!(check_bounded(&s, &want, &nudged).is_err());
    let _ = SpecularModel::Phong;
}

#[test]
fn the_generator_yields_scenes_and_compares_samples() {
    // The properties above skip seeds that give no well-conditioned scene: most must give one,
    // and those must compare many samples (a property that compares nothing proves nothing).
    let mut scenes = 0;
    let mut samples = 0;
    let mut worst = [0.0f64; 3];
    for seed in 0..24u64 {
        let p = Params {
            seed,
            shading: [Shading::Flat, Shading::Gouraud, Shading::Phong][seed as usize % 3],
            ortho: seed % 4 == 0,
            blinn: seed % 2 == 0,
            clamp: true,
            two_sided: false,
            exponent: 10.0,
            lights: 1 + seed as usize % 2,
            triangles: 1 + seed as usize % 4,
            attenuated: seed % 3 == 0,
        };
        if let Some(s) = shading_scene(&p) {
            scenes += 1;
            let want = reference::render(&s, &RenderOptions::default());
            let got = fast::render(&s, &FastOptions::default()).unwrap();
            let (n, r) = check_bounded_ratio(&s, &want, &got).unwrap();
            samples += n;
            worst[p.shading as usize] = worst[p.shading as usize].max(r);
        }
    }
    assert!(scenes >= 16, "only {scenes} of 24 seeds gave a scene");
    assert!(samples >= 16 * 200, "only {samples} samples compared");
    eprintln!(
        "{scenes} scenes, {samples} samples compared; largest difference / bound: flat {:.3}, gouraud {:.3}, phong {:.3}",
        worst[0], worst[1], worst[2]
    );
}

#[test]
fn triangles_without_vertex_normals_take_the_face_normal() {
    // Vertex normals of zero length (docs/conventions.md#shading-modes): Phong interpolates zero
    // and takes the face normal at every sample, Gouraud takes it at every vertex, flat at the
    // centroid. So the image is that of the same triangles with the face normal at each vertex,
    // which is the reference image the fast one is held to here (the bounds of that
    // well-conditioned scene).
    for (seed, shading) in [
        (3, Shading::Phong),
        (4, Shading::Gouraud),
        (5, Shading::Flat),
    ] {
        let p = Params {
            seed,
            shading,
            ortho: false,
            blinn: false,
            clamp: true,
            two_sided: false,
            exponent: 10.0,
            lights: 2,
            triangles: 3,
            attenuated: true,
        };
        let s = shading_scene(&p).expect("a scene");
        let mut faced = s.clone();
        let mut bare = s.clone();
        for (f, b) in faced.triangles.iter_mut().zip(&mut bare.triangles) {
            f.n = [f.face_normal().unwrap(); 3];
            b.n = [DVec3::ZERO; 3];
        }
        let want = reference::render(&faced, &RenderOptions::default());
        let fast_bare = fast::render(&bare, &FastOptions::default()).unwrap();
        let n = check_bounded(&faced, &want, &fast_bare)
            .unwrap_or_else(|e| panic!("{shading:?}, fast: {e}"));
        assert!(n > 100, "{shading:?}: only {n} samples compared");
        // The reference makes the same choice. Its two images see the same samples through the
        // same code and differ only in the normal (the face normal, or three copies of it
        // interpolated and renormalised), so they agree in coverage exactly and in colour within
        // `SHADED_SAMPLE_REL` (its interpolation and renormalisation) times (1 + n) for the
        // specular exponent, relative to the value.
        let ref_bare = reference::render(&bare, &RenderOptions::default());
        let rel = SHADED_SAMPLE_REL * (1.0 + p.exponent);
        for (i, (r, w)) in ref_bare.pixels.iter().zip(&want.pixels).enumerate() {
            assert_eq!(r[3], w[3], "{shading:?}: reference coverage at pixel {i}");
            for c in 0..3 {
                let d = (r[c] - w[c]).abs();
                assert!(
                    d <= rel * w[c],
                    "{shading:?}: reference pixel {i} channel {c}: {} vs {}, difference {d:e}",
                    r[c],
                    w[c]
                );
            }
        }
        // Not vacuous: the scene's own vertex normals (within 30 degrees of the face normal)
        // give another image, except flat shading, which never reads them.
        let own = fast::render(&s, &FastOptions::default()).unwrap();
        assert_eq!(
            check_bounded(&faced, &want, &own).is_err(),
            shading != Shading::Flat,
            "{shading:?}: the scene's own normals"
        );
    }
}
