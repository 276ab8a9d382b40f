//! The reference against pyrender on Mesa llvmpipe (`fixtures/pyrender/`, made by
//! `scripts/render_pyrender.py` with our GLSL shaders, one sample at each pixel centre, f32
//! colour and depth read back unquantized).
//!
//! Comparison tiers, per fixture:
//! - **exact**: coverage. Wherever a pixel centre is farther than [`PYRENDER_SNAP_PX`] from
//!   every projected triangle edge, pyrender's alpha (0 or 1) equals our coverage at the same
//!   sample, with no exception.
//! - **bounded**: colour on those interior pixels, against a per-pixel bound derived from f32
//!   round-off times the shader's operations, the cancellation in its differences and
//!   interpolation, and the growth of pow's error with n ([`colour_bound`]); view depth against
//!   the hyperbolic depth buffer's bound ([`depth_bound`]).
//! - **edge tolerance**: the whole image through `compare::diff` with a 1-pixel edge tolerance
//!   and `fail` = the largest interior bound of the image, so pixels whose centre lies on an edge
//!   (flat shading's shared edges under the provoking-vertex rule, snapped silhouettes) may take
//!   a neighbour's value, but nothing else may differ.
//!
//! Flat (provoking vertex and centroid) and Gouraud are compared here only (Mitsuba cannot
//! express them). Each comparison must also reject the reference perturbed by a wrong fov, a y
//! flip, the other specular model and missing attenuation
//! (`every_perturbation_fails_against_pyrender`).
//!
//! Figures: `cargo test --test xr_pyrender -- --nocapture` prints them per fixture.

mod xr_support;

use glam::DVec3;
use phong_oracle::compare::{DiffOptions, DiffReport, diff};
use phong_oracle::image_io::Image;
use phong_oracle::reference::render::{Hit, RenderOptions, render, sample_hits};
use phong_oracle::reference::shading::effective_mode;
use phong_oracle::reference::{Deviation, Deviations, Lighting};
use phong_oracle::scene::{FlatColor, Light, Scene, Shading, SpecularModel};
use phong_oracle::tolerance::{
    LLVMPIPE_DIRECTION, LLVMPIPE_DOT, LLVMPIPE_EXP2_REL, LLVMPIPE_INTERPOLATION, LLVMPIPE_LOG2_ABS,
    LLVMPIPE_TERM_REL, PYRENDER_DEPTH_NDC_ABS, PYRENDER_SNAP_PX, U32, gamma,
};
use xr_support::*;

/// (scene, fixture file, shading override as `render_pyrender.py --mode`).
const FIXTURES: [(&str, &str, Option<Shading>); 11] = [
    ("xr_diffuse_sphere", "xr_diffuse_sphere", None),
    ("xr_phong_sphere", "xr_phong_sphere", None),
    ("xr_blinn_quad", "xr_blinn_quad", None),
    ("xr_three_lights", "xr_three_lights", None),
    (
        "xr_three_lights",
        "xr_three_lights.gouraud",
        Some(Shading::Gouraud),
    ),
    (
        "xr_three_lights",
        "xr_three_lights.flat",
        Some(Shading::Flat),
    ),
    ("xr_colored_spheres", "xr_colored_spheres", None),
    ("xr_directional", "xr_directional", None),
    ("xr_flat_provoking", "xr_flat_provoking", None),
    ("xr_flat_centroid", "xr_flat_centroid", None),
    ("xr_gouraud_ambient", "xr_gouraud_ambient", None),
];

const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Geometry of one triangle that the bound needs.
struct TriangleGeometry {
    /// |largest raster coordinate| / sqrt(2 area): how much of llvmpipe's plane equations
    /// cancels at a pixel of this triangle.
    raster_condition: f64,
    /// Largest component range of the world positions and of the vertex normals.
    position_range: f64,
    normal_range: f64,
}

fn geometry(scene: &Scene) -> Vec<TriangleGeometry> {
    let raster = raster_triangles(scene);
    scene
        .triangles
        .iter()
        .zip(raster)
        .map(|(t, r)| {
            let area2 = ((r[1] - r[0]).perp_dot(r[2] - r[0])).abs();
            let biggest = r
                .iter()
                .map(|v| v.x.abs().max(v.y.abs()))
                .fold(0.0, f64::max);
            let range = |v: &[DVec3; 3]| {
                let lo = v[0].min(v[1]).min(v[2]);
                let hi = v[0].max(v[1]).max(v[2]);
                (hi - lo).max_element()
            };
            TriangleGeometry {
                raster_condition: biggest / area2.sqrt().max(f64::MIN_POSITIVE),
                position_range: range(&t.p),
                normal_range: range(&t.n),
            }
        })
        .collect()
}

/// The bound, per channel, on |pyrender - reference| of one illumination evaluation at world
/// point `p` with unit normal `n`, when pyrender's `p` carries an absolute error `e_p` and its
/// unit normal a component error `e_n` (all linear units).
///
/// Error propagation, each step's roundings from `phong_oracle::tolerance`:
/// - a direction normalize(a - b): component error LLVMPIPE_DIRECTION (1 + (|a| + |b|) /
///   |a - b|) + e_p / |a - b| (the position error moves the difference);
/// - a dot of unit vectors: sqrt(3) (e_a + e_b) + LLVMPIPE_DOT; R = 2 (N.L) N - L: 2 e_NL +
///   2 e_N + e_L + 3 gamma(2); H = normalize(L + V): 2 (e_L + e_V) / |L + V| + LLVMPIPE_DIRECTION;
/// - max(0, x)^n for x known to +-e_x: the function is monotone, so its spread over the interval
///   is max(0, x + e_x)^n - max(0, x - e_x)^n; pow's own error on top:
///   spec (LLVMPIPE_EXP2_REL + ln 2 n (1 + |log2 x|) LLVMPIPE_LOG2_ABS) (see their docs);
/// - the gate [N.L > 0]: when |N.L| <= e_NL either side may be taken, so the whole specular
///   term is added to the bound;
/// - the term att Ii (Kd max(0, N.L) + Ks spec): the spreads above times att Ii K, plus the term
///   itself times (LLVMPIPE_TERM_REL + 2 e_L) (d enters att squared; e_L bounds d's relative
///   error);
/// - the sum over lights plus ambient: the total times gamma(lights + 1).
fn point_bound(
    scene: &Scene,
    material: usize,
    p: DVec3,
    n: DVec3,
    e_p: f64,
    e_n: f64,
    dev: Deviations,
) -> DVec3 {
    let m = &scene.materials[material];
    let eye = scene.camera.eye;
    let direction = |a: DVec3, b: DVec3| -> (DVec3, f64, f64) {
        let d = a - b;
        let len = d.length();
        let e = LLVMPIPE_DIRECTION * (1.0 + (a.length() + b.length()) / len) + e_p / len;
        (d / len, e, len)
    };
    let (v, e_v, _) = direction(eye, p);
    let blinn = match scene.render.specular {
        SpecularModel::Phong => dev.has(Deviation::BlinnInsteadOfPhong),
        SpecularModel::Blinn => !dev.has(Deviation::PhongInsteadOfBlinn),
    };
    let mut bound = m.ka * scene.ambient * gamma(3, U32);
    let mut total = m.ka * scene.ambient;
    for light in &scene.lights {
        let (l, e_l, att) = match *light {
            Light::Point {
                position,
                attenuation,
                ..
            } => {
                let (l, e, dist) = direction(position, p);
                let att = attenuation.map_or(1.0, |[kc, kl, kq]| {
                    1.0 / (kc + kl * dist + kq * dist * dist)
                });
                (l, e, att)
            }
            // L = -normalize(direction), computed in f64 by the script and stored as f32.
            Light::Directional { direction, .. } => (-direction, U32, 1.0),
        };
        let ii = light.intensity();
        let nl = n.dot(l);
        let e_nl = SQRT3 * (e_n + e_l) + LLVMPIPE_DOT;
        let (x, e_x) = if blinn {
            let h = l + v;
            let hl = h.length();
            let e_h = 2.0 * (e_l + e_v) / hl + LLVMPIPE_DIRECTION;
            (n.dot(h / hl), SQRT3 * (e_n + e_h) + LLVMPIPE_DOT)
        } else {
            let r = 2.0 * nl * n - l;
            let e_r = 2.0 * e_nl + 2.0 * e_n + e_l + 3.0 * gamma(2, U32);
            (r.dot(v), SQRT3 * (e_r + e_v) + LLVMPIPE_DOT)
        };
        let pw = |x: f64| if x > 0.0 { x.min(1.0).powf(m.n) } else { 0.0 };
        let spec = pw(x);
        let mut e_spec = pw(x + e_x) - pw(x - e_x);
        if spec > 0.0 {
            e_spec += spec
                * (LLVMPIPE_EXP2_REL
                    + std::f64::consts::LN_2 * m.n * (1.0 + x.log2().abs()) * LLVMPIPE_LOG2_ABS);
        }
        let lit = nl > 0.0;
        let term = if lit {
            m.kd * nl + m.ks * spec
        } else {
            DVec3::ZERO
        };
        let mut spread = m.kd * e_nl + m.ks * e_spec;
        if nl.abs() <= e_nl {
            spread += m.ks * pw(x + e_x);
        }
        bound += att * ii * spread + att * ii * term * (LLVMPIPE_TERM_REL + 2.0 * e_l);
        total += att * ii * term;
    }
    bound + total * gamma(scene.lights.len() as u32 + 1, U32)
}

/// The per-pixel colour bound (largest channel) for the surface `hit` shows, by shading mode:
/// Phong evaluates at the interpolated point and normal (their interpolation error from
/// [`LLVMPIPE_INTERPOLATION`]); Gouraud at each vertex, plus the interpolation of the
/// vertex colours; flat at the centroid with the face normal or at the provoking (last) vertex.
fn colour_bound(
    scene: &Scene,
    geo: &[TriangleGeometry],
    lighting: &Lighting,
    hit: &Hit,
    opts: &RenderOptions,
) -> f64 {
    let t = &scene.triangles[hit.triangle];
    let g = &geo[hit.triangle];
    let dev = opts.deviations;
    let interp = LLVMPIPE_INTERPOLATION * g.raster_condition;
    let face = t.face_normal().unwrap_or(DVec3::Z);
    let vertex_normal = |i: usize| if t.n[i] == DVec3::ZERO { face } else { t.n[i] };
    let b = match effective_mode(t, opts.shading, dev) {
        Shading::Phong => {
            let p = t.p[0] * hit.bary.x + t.p[1] * hit.bary.y + t.p[2] * hit.bary.z;
            let ni = t.n[0] * hit.bary.x + t.n[1] * hit.bary.y + t.n[2] * hit.bary.z;
            let len = ni.length();
            let (n, e_n) = if len > 0.0 {
                (ni / len, LLVMPIPE_DIRECTION + interp * g.normal_range / len)
            } else {
                (face, LLVMPIPE_DIRECTION)
            };
            point_bound(scene, t.material, p, n, interp * g.position_range, e_n, dev)
        }
        Shading::Gouraud => {
            let mut worst = DVec3::ZERO;
            let mut lo = DVec3::splat(f64::INFINITY);
            let mut hi = DVec3::splat(f64::NEG_INFINITY);
            let m = &scene.materials[t.material];
            for i in 0..3 {
                let n = vertex_normal(i);
                worst = worst.max(point_bound(
                    scene,
                    t.material,
                    t.p[i],
                    n,
                    0.0,
                    LLVMPIPE_DIRECTION,
                    dev,
                ));
                let c = lighting.shade(t.p[i], n, m);
                lo = lo.min(c);
                hi = hi.max(c);
            }
            worst + interp * (hi - lo) + gamma(2, U32) * hi
        }
        Shading::Flat => match scene.render.flat_color {
            FlatColor::Centroid => {
                let c = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
                point_bound(scene, t.material, c, face, 0.0, LLVMPIPE_DIRECTION, dev)
            }
            FlatColor::ProvokingVertex => point_bound(
                scene,
                t.material,
                t.p[2],
                vertex_normal(2),
                0.0,
                LLVMPIPE_DIRECTION,
                dev,
            ),
        },
    };
    b.max_element()
}

/// Bound on |pyrender depth - reference view depth| at view depth `d` (world units): the NDC
/// error [`PYRENDER_DEPTH_NDC_ABS`] through the derivative of the linearization,
/// d (f - n) / (2 n f), relative, plus gamma(3) for its last product and division.
fn depth_bound(scene: &Scene, d: f64) -> f64 {
    let (n, f) = (scene.camera.near, scene.camera.far);
    d * (d * (f - n) / (2.0 * n * f) * PYRENDER_DEPTH_NDC_ABS + gamma(3, U32))
}

/// A pixel that broke a check: (x, y, ours, theirs, bound).
type Offender = (u32, u32, f64, f64, f64);

/// Everything one comparison of the reference with a pyrender fixture found.
struct Comparison {
    tag: String,
    /// Pixels within PYRENDER_SNAP_PX of a projected edge (left out of the exact checks).
    near_edge: usize,
    /// Interior pixels whose coverage was compared, and those that differ.
    coverage_compared: usize,
    coverage_mismatch: Vec<(u32, u32)>,
    /// Interior covered pixels: colour error figures and the pixels beyond their bound.
    colour: Figures,
    colour_worst_ratio: f64,
    colour_offenders: Vec<Offender>,
    /// Relative depth error figures and the pixels beyond the depth bound.
    depth: Figures,
    depth_offenders: Vec<Offender>,
    /// The whole image with a 1-pixel edge tolerance, and its options.
    edge: DiffReport,
    edge_opts: DiffOptions,
    ours: Image,
}

impl Comparison {
    fn pass(&self) -> bool {
        self.coverage_mismatch.is_empty()
            && self.colour_offenders.is_empty()
            && self.depth_offenders.is_empty()
            && self.edge.pass
    }

    /// Which checks failed, with the first offenders (expected, actual, difference, bound).
    fn failures(&self) -> String {
        let mut s = String::new();
        if !self.coverage_mismatch.is_empty() {
            s += &format!(
                "\n  coverage: {} of {} interior pixels differ, first {:?}",
                self.coverage_mismatch.len(),
                self.coverage_compared,
                &self.coverage_mismatch[..self.coverage_mismatch.len().min(5)]
            );
        }
        for (what, list) in [
            ("colour", &self.colour_offenders),
            ("depth", &self.depth_offenders),
        ] {
            if list.is_empty() {
                continue;
            }
            s += &format!(
                "\n  {what}: {} interior pixels beyond their bound",
                list.len()
            );
            for &(x, y, ours, theirs, bound) in list.iter().take(5) {
                s += &format!(
                    "\n    ({x}, {y}): expected (ours) {ours:.9}, actual (pyrender) {theirs:.9}, \
                     difference {:.3e}, bound {bound:.3e}",
                    (ours - theirs).abs()
                );
            }
        }
        if !self.edge.pass {
            s += &format!("\n  edge-tolerant diff: {}", self.edge.reasons.join("; "));
        }
        s
    }

    fn figures(&self) -> String {
        format!(
            "{:28} colour {} (worst error/bound {:.3}); depth rel {}; coverage {} interior px, {} \
             mismatched, {} near an edge; edge-tolerant diff: {} failed, {} tolerated",
            self.tag,
            self.colour,
            self.colour_worst_ratio,
            self.depth,
            self.coverage_compared,
            self.coverage_mismatch.len(),
            self.near_edge,
            self.edge.failed_pixels,
            self.edge.edge_tolerated
        )
    }
}

/// The sample grid as the image shows it (rows reversed under `y_flipped`, which the renderer
/// applies to the finished image only).
fn hits_as_shown(scene: &Scene, opts: &RenderOptions) -> Vec<Option<Hit>> {
    let hits = sample_hits(scene, opts);
    assert_eq!(hits.k, 1, "pyrender samples once per pixel");
    if opts.deviations.has(Deviation::YFlipped) {
        hits.values
            .chunks(hits.columns as usize)
            .rev()
            .flatten()
            .copied()
            .collect()
    } else {
        hits.values
    }
}

/// Compares the reference render of `scene` (with `shading` and deviations `dev`) with the
/// pyrender fixture `file`.
fn compare(
    fixture: &Pyrender,
    scene: &Scene,
    shading: Option<Shading>,
    dev: Deviations,
    tag: &str,
) -> Comparison {
    let file = tag;
    let opts = RenderOptions {
        shading,
        deviations: dev,
        spp: Some(1),
        ..Default::default()
    };
    let ours = render(scene, &opts);
    assert_eq!(
        (ours.width, ours.height),
        (fixture.colour.width, fixture.colour.height),
        "{file}: size"
    );
    let hits = hits_as_shown(scene, &opts);
    let lighting = Lighting::new(scene, dev);
    let geo = geometry(scene);
    let near = near_edge(scene, PYRENDER_SNAP_PX);
    let w = ours.width;
    let mut c = Comparison {
        tag: tag.to_string(),
        near_edge: near.iter().filter(|b| **b).count(),
        coverage_compared: 0,
        coverage_mismatch: Vec::new(),
        colour: Figures::default(),
        colour_worst_ratio: 0.0,
        colour_offenders: Vec::new(),
        depth: Figures::default(),
        depth_offenders: Vec::new(),
        edge: diff(&ours, &fixture.colour, &DiffOptions::default()).expect("same size"),
        edge_opts: DiffOptions::default(),
        ours: Image::new(0, 0, [0.0; 4]),
    };
    let (mut colour_errors, mut depth_errors) = (Vec::new(), Vec::new());
    let mut image_bound = 0.0f64;
    for (i, hit) in hits.iter().enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        let theirs = fixture.colour.pixels[i];
        if let Some(h) = hit {
            image_bound = image_bound.max(colour_bound(scene, &geo, &lighting, h, &opts));
        }
        if near[i] {
            continue;
        }
        c.coverage_compared += 1;
        let their_cover = theirs[3];
        assert!(
            their_cover == 0.0 || their_cover == 1.0,
            "{file}: pyrender alpha {their_cover} at ({x}, {y}) is not 0 or 1 (MSAA?)"
        );
        if hit.is_some() != (their_cover == 1.0) {
            c.coverage_mismatch.push((x, y));
            continue;
        }
        let Some(h) = hit else { continue };
        let bound = colour_bound(scene, &geo, &lighting, h, &opts);
        let mine = ours.pixels[i];
        let (mut worst, mut at) = (0.0f64, 0);
        for ch in 0..3 {
            let e = (mine[ch] - theirs[ch]).abs();
            if e > worst {
                (worst, at) = (e, ch);
            }
        }
        colour_errors.push(worst);
        c.colour_worst_ratio = c.colour_worst_ratio.max(worst / bound);
        if worst > bound {
            c.colour_offenders.push((x, y, mine[at], theirs[at], bound));
        }
        let d = fixture.depth.pixels[i][0];
        let e = (d - h.depth).abs();
        depth_errors.push(e / h.depth);
        let db = depth_bound(scene, h.depth);
        if e > db {
            c.depth_offenders.push((x, y, h.depth, d, db));
        }
    }
    c.colour = Figures::of(colour_errors);
    c.depth = Figures::of(depth_errors);
    let edge_opts = DiffOptions {
        fail: image_bound,
        edge_tolerance: 1,
        ..Default::default()
    };
    c.edge = diff(&ours, &fixture.colour, &edge_opts).expect("same size");
    c.ours = ours;
    c.edge_opts = edge_opts;
    c
}

#[test]
fn every_pyrender_fixture_agrees_with_the_reference() {
    let mut failures = String::new();
    for (scene_name, file, shading) in FIXTURES {
        let s = scene(scene_name);
        let fixture = pyrender(file);
        let c = compare(&fixture, &s, shading, Deviations::default(), file);
        println!("{}", c.figures());
        if !c.pass() {
            let files = evidence(file, &c.ours, &fixture.colour, &c.edge_opts);
            failures += &format!("\n{}:{}{files}", c.tag, c.failures());
        }
        // The checks must have looked at something: most of the image is interior.
        assert!(
            c.colour.pixels > 1000 && c.coverage_compared > 10_000,
            "{file}: only {} colour / {} coverage pixels compared",
            c.colour.pixels,
            c.coverage_compared
        );
    }
    assert!(failures.is_empty(), "pyrender disagrees:{failures}");
}

/// The perturbations must each make the comparison fail, on every fixture where they change the
/// image; where they cannot (`Perturbation::not_applicable`), the perturbed render must be
/// identical, so that skipping it hides nothing.
#[test]
fn every_perturbation_fails_against_pyrender() {
    let mut survived = Vec::new();
    let mut rejected = 0;
    for p in Perturbation::ALL {
        for (scene_name, file, shading) in FIXTURES {
            let s = scene(scene_name);
            let (ps, dev) = p.apply(&s);
            if let Some(why) = p.not_applicable(&s) {
                let opts = |d| RenderOptions {
                    shading,
                    deviations: d,
                    ..Default::default()
                };
                assert_eq!(
                    render(&ps, &opts(dev)),
                    render(&s, &opts(Deviations::default())),
                    "{file}: {p:?} said not applicable ({why}) but changes the image"
                );
                continue;
            }
            let c = compare(&pyrender(file), &ps, shading, dev, &format!("{file}.{p:?}"));
            println!(
                "{file:24} {p:14?} rejected: {} coverage, {} colour, {} depth mismatches; \
                 edge-tolerant diff {}",
                c.coverage_mismatch.len(),
                c.colour_offenders.len(),
                c.depth_offenders.len(),
                if c.edge.pass { "passes" } else { "fails" }
            );
            if c.pass() {
                survived.push(format!("{file} {p:?}: {}", c.figures()));
            } else {
                rejected += 1;
            }
        }
    }
    assert!(
        survived.is_empty(),
        "perturbed references passed against pyrender:\n{}",
        survived.join("\n")
    );
    assert_eq!(
        rejected,
        4 * FIXTURES.len() - 1,
        "perturbed comparisons run"
    );
}

/// A deliberately wrong image (the fixture itself, darkened by one 8-bit code in the green
/// channel of a 4 x 4 block in the middle of the sphere) must fail the bounded check at exactly
/// those 16 pixels, and the edge-tolerant diff too (an interior change is no edge).
#[test]
fn a_small_local_change_fails_the_bounded_check() {
    let s = scene("xr_phong_sphere");
    let mut wrong = pyrender("xr_phong_sphere");
    let mut changed = Vec::new();
    for y in 62..66 {
        for x in 62..66 {
            let mut p = wrong.colour.get(x, y);
            p[1] -= 1.0 / 255.0;
            wrong.colour.set(x, y, p);
            changed.push((x, y));
        }
    }
    let c = compare(
        &wrong,
        &s,
        None,
        Deviations::default(),
        "xr_phong_sphere.darkened",
    );
    let mut offenders: Vec<(u32, u32)> = c.colour_offenders.iter().map(|o| (o.0, o.1)).collect();
    offenders.sort_by_key(|&(x, y)| (y, x));
    assert_eq!(offenders, changed, "{}", c.failures());
    assert!(c.coverage_mismatch.is_empty() && c.depth_offenders.is_empty());
    assert!(
        !c.edge.pass,
        "the edge tolerance must not forgive an interior change"
    );
    assert_eq!(c.edge.failed_pixels, 16, "{}", c.failures());
}
