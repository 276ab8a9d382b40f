//! The fast path's hidden back faces (`fast::solid`, `fast::Prepared`): which objects are
//! certified, which frames skip their back faces, and what that changes in the image.
//!
//! The claims (the argument is in `src/fast/solid.rs`):
//! - `certify` accepts closed surfaces that are star-shaped from their vertex centroid with their
//!   faces outward, and nothing else: open, inward, non-star-shaped, doubled or degenerate meshes
//!   are refused;
//! - a frame skips a certified object's back faces only with the z-buffer and when the object's
//!   ball lies between the near and far planes (so the eye is outside it); every other frame is
//!   the plain image bit for bit;
//! - where it skips them, coverage (alpha) is the plain image's at every pixel, and colour differs
//!   only at samples within the coverage slack of an edge of a triangle at the silhouette (one
//!   that touches an edge between a front and a back face, in exact arithmetic);
//! - skipping whole clusters of 64 back faces before setup (`fast::cluster`) changes nothing: the
//!   image is the same bits as with every back face set up and dropped one by one
//!   (`FastOptions::keep_clusters`);
//! - shading each vertex that Gouraud triangles share once per setup chunk (`fast::share`)
//!   changes nothing: the image is the same bits as with each triangle's vertices shaded on their
//!   own (`FastOptions::unshared_vertices`).

mod fast_support;

use fast_support::{ExactCam, Rng, base, inside, same_bits, sphere_scene, with_triangles};
use glam::{DVec2, DVec3};
use phong_oracle::fast::cluster::{CLUSTER, Cluster, ClusterCamera};
use phong_oracle::fast::{self, FastOptions, Prepared, Refusal, certify};
use phong_oracle::image_io::Image;
use phong_oracle::scene::{Object, Scene, Shading, Triangle, Visibility};
use phong_oracle::tolerance::fast_coverage_slack_px;
use proptest::prelude::*;
use std::collections::{HashMap, HashSet};

/// Triangles of an icosphere of `levels` subdivisions whose vertex at unit direction u sits at
/// radius `radius(u)` (star-shaped from the origin for any positive radius function that varies
/// slowly enough), scaled by `scale` and moved to `c`, faces outward, vertex normals the
/// directions u.
fn star_mesh(levels: u32, radius: impl Fn(DVec3) -> f64, scale: f64, c: DVec3) -> Vec<Triangle> {
    let (v, f) = phong_oracle::bench::scenes::icosphere(levels);
    let p: Vec<DVec3> = v.iter().map(|&u| c + u * radius(u) * scale).collect();
    f.iter()
        .map(|&[a, b, cc]| Triangle {
            p: [p[a], p[b], p[cc]],
            n: [v[a], v[b], v[cc]],
            material: 0,
            object: 0,
            shading: Shading::Phong,
            normals_from_file: false,
        })
        .collect()
}

fn sphere(levels: u32) -> Vec<Triangle> {
    fast_support::icosphere(levels, DVec3::ZERO, 1.0, Shading::Phong)
}

#[test]
fn certify_accepts_closed_star_shaped_outward_surfaces() {
    let s = certify(&sphere(3)).expect("a sphere is certified");
    assert!(s.center.length() < 1e-12, "centre {:?}", s.center);
    assert!((s.radius - 1.0).abs() < 1e-12, "radius {}", s.radius);
    // Not convex, still star-shaped: radius 1 +- 0.3 in bumps.
    let bumpy = star_mesh(
        3,
        |u| 1.0 + 0.3 * (3.0 * u.x).sin() * (2.0 * u.y).cos(),
        2.0,
        DVec3::new(5.0, -1.0, 2.0),
    );
    let s = certify(&bumpy).expect("a bumpy star-shaped mesh is certified");
    // The vertices lie 2 (1 +- 0.3) from the mesh's centre c, the centroid C within 0.5 of c, so
    // max |v - C| is within 0.5 of max |v - c|, which is between 2 (half the vertices have a bump
    // factor >= 1) and 2.6.
    assert!((s.center - DVec3::new(5.0, -1.0, 2.0)).length() < 0.5);
    assert!(
        s.radius <= 2.6 + 0.5 && s.radius >= 2.0 - 0.5,
        "radius {}",
        s.radius
    );
}

#[test]
fn certify_refuses_everything_else() {
    let ball = sphere(2);
    // Open: one triangle missing.
    assert_eq!(certify(&ball[1..]), Err(Refusal::Open), "open mesh");
    // Inward: every triangle wound the other way.
    let inward: Vec<Triangle> = ball
        .iter()
        .map(|t| Triangle {
            p: [t.p[0], t.p[2], t.p[1]],
            ..*t
        })
        .collect();
    assert_eq!(certify(&inward), Err(Refusal::NotStar), "faces inward");
    // One triangle flipped: not a consistently oriented cycle.
    let mut flipped = ball.clone();
    flipped[7].p.swap(1, 2);
    assert_eq!(certify(&flipped), Err(Refusal::Open), "one face flipped");
    // The sphere twice: every directed edge twice.
    let twice: Vec<Triangle> = ball.iter().chain(&ball).copied().collect();
    assert_eq!(certify(&twice), Err(Refusal::Open), "doubled");
    // A zero-area triangle (a repeated vertex) added.
    let mut degenerate = ball.clone();
    let t = ball[0];
    degenerate.push(Triangle {
        p: [t.p[0], t.p[0], t.p[1]],
        ..t
    });
    assert_eq!(
        certify(&degenerate),
        Err(Refusal::ZeroArea),
        "zero-area triangle"
    );
    // Closed, outward and of degree 1 around its centroid, but not star-shaped from it: a sphere
    // whose cap x > 0.6 is mirrored inward into a bowl reaching x = 0.2 (96 of its faces, on the
    // bowl's walls, face the centre; the centroid is inside, so the degree is 1).
    let (v, f) = phong_oracle::bench::scenes::icosphere(3);
    let p: Vec<DVec3> = v
        .iter()
        .map(|&u| {
            if u.x > 0.6 {
                DVec3::new(1.2 - u.x, u.y, u.z)
            } else {
                u
            }
        })
        .collect();
    let dimpled: Vec<Triangle> = f
        .iter()
        .map(|&[a, b, c]| Triangle {
            p: [p[a], p[b], p[c]],
            ..sphere(0)[0]
        })
        .collect();
    assert_eq!(
        certify(&dimpled),
        Err(Refusal::NotStar),
        "dimpled (faces toward the centre)"
    );
    // Two spheres in one object: closed, outward, but the centroid between them is outside both.
    let mut two = star_mesh(2, |_| 1.0, 1.0, DVec3::new(-2.0, 0.0, 0.0));
    two.extend(star_mesh(2, |_| 1.0, 1.0, DVec3::new(2.0, 0.0, 0.0)));
    assert_eq!(certify(&two), Err(Refusal::NotStar), "two spheres");
    // Two concentric spheres, both outward: every face positive from the centre, closed, but of
    // degree 2 (no solid has this boundary).
    let mut nested = sphere(2);
    nested.extend(star_mesh(2, |_| 1.0, 2.0, DVec3::ZERO));
    assert!(
        matches!(certify(&nested), Err(Refusal::Degree(d)) if (d - 2.0).abs() < 1e-9),
        "nested spheres: {:?}",
        certify(&nested)
    );
    // A torus: closed and outward, not star-shaped.
    assert_eq!(certify(&torus(24, 12)), Err(Refusal::NotStar), "torus");
    assert_eq!(certify(&[]), Err(Refusal::Empty), "empty");
}

/// A torus (major radius 1, minor 0.35) of `n` x `m` quads, faces outward.
fn torus(n: usize, m: usize) -> Vec<Triangle> {
    let at = |i: usize, j: usize| {
        let (a, b) = (
            (i % n) as f64 / n as f64 * std::f64::consts::TAU,
            (j % m) as f64 / m as f64 * std::f64::consts::TAU,
        );
        let r = 1.0 + 0.35 * b.cos();
        DVec3::new(r * a.cos(), r * a.sin(), 0.35 * b.sin())
    };
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let (p00, p10, p11, p01) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            for p in [[p00, p10, p11], [p00, p11, p01]] {
                let nn = (p[0] - p[2]).cross(p[1] - p[2]).normalize();
                out.push(Triangle {
                    p,
                    n: [nn; 3],
                    material: 0,
                    object: 0,
                    shading: Shading::Flat,
                    normals_from_file: false,
                });
            }
        }
    }
    out
}

/// A scene of `tris` (object 0) seen by `camera` (TOML lines), `shading` for every triangle,
/// and optionally a second object: a large triangle behind or through object 0.
fn scene_of(
    tris: Vec<Triangle>,
    camera: &str,
    shading: Shading,
    second: Option<[DVec3; 3]>,
) -> Scene {
    let mode = format!("shading = \"{}\"", format!("{shading:?}").to_lowercase());
    let mut s = with_triangles(
        base(
            camera,
            "ka = 0.2\nkd = 0.6\nks = 0.4\nn = 24\nalbedo = [1, 0.6, 0.3]",
            &mode,
        ),
        tris.into_iter()
            .map(|t| Triangle { shading, ..t })
            .collect(),
    );
    if let Some(p) = second {
        let n = (p[0] - p[2]).cross(p[1] - p[2]).normalize();
        let first = s.triangles.len();
        s.triangles.push(Triangle {
            p,
            n: [n; 3],
            material: 0,
            object: 1,
            shading,
            normals_from_file: false,
        });
        s.objects.push(Object {
            index: 1,
            line: s.objects[0].line,
            triangles: first..first + 1,
            ..s.objects[0].clone()
        });
    }
    s
}

fn camera(eye: DVec3, target: DVec3, proj: &str, w: u32, h: u32, near: f64) -> String {
    format!(
        "eye = [{}, {}, {}]\ntarget = [{}, {}, {}]\nup = [0, 1, 0]\n{proj}\nwidth = {w}\nheight = {h}\nnear = {near}\nfar = 100",
        eye.x, eye.y, eye.z, target.x, target.y, target.z
    )
}

/// Pixels (one sample each) within the coverage slack of an edge of a triangle of object 0 that
/// has a vertex on a silhouette edge: an edge whose two triangles face the eye differently, in
/// exact arithmetic.
fn near_silhouette(s: &Scene) -> Vec<bool> {
    let cam = ExactCam::new(&s.camera);
    let c = &s.camera;
    let ortho_dir = c.eye - c.target;
    let persp = matches!(
        c.projection,
        phong_oracle::scene::Projection::Perspective { .. }
    );
    let tris = &s.triangles[s.objects[0].triangles.clone()];
    let faces = |t: &Triangle| {
        let n = (t.p[0] - t.p[2]).cross(t.p[1] - t.p[2]);
        n.dot(if persp { c.eye - t.p[0] } else { ortho_dir }) > 0.0
    };
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let mut edges: HashMap<([u64; 3], [u64; 3]), Vec<bool>> = HashMap::new();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (key(t.p[k]), key(t.p[(k + 1) % 3]));
            edges
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push(faces(t));
        }
    }
    let rim: HashSet<[u64; 3]> = edges
        .iter()
        .filter(|(_, f)| f.iter().any(|&x| x) && f.iter().any(|&x| !x))
        .flat_map(|((a, b), _)| [*a, *b])
        .collect();
    let ring: Vec<(Vec<DVec2>, f64)> = tris
        .iter()
        .filter(|t| t.p.iter().any(|&p| rim.contains(&key(p))))
        .map(|t| {
            let p = cam.raster_polygon(&t.p);
            let m = p.iter().map(|&q| cam.magnitude(q)).fold(0.0, f64::max);
            (p, fast_coverage_slack_px(m))
        })
        .collect();
    let (w, h) = (c.width as usize, c.height as usize);
    let mut out = vec![false; w * h];
    // Each ring triangle marks the samples of its box, grown by the slack, that are that close.
    for (p, sl) in &ring {
        if p.len() < 3 {
            continue;
        }
        let lo = p.iter().fold(DVec2::INFINITY, |a, &q| a.min(q)) - *sl;
        let hi = p.iter().fold(DVec2::NEG_INFINITY, |a, &q| a.max(q)) + *sl;
        let range = |a: f64, b: f64, n: usize| {
            let a = (a - 0.5).ceil().clamp(0.0, n as f64) as usize;
            let b = ((b - 0.5).floor() + 1.0).clamp(0.0, n as f64) as usize;
            a..b
        };
        for y in range(lo.y, hi.y, h) {
            for x in range(lo.x, hi.x, w) {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                out[y * w + x] |= inside(p, q).1 <= *sl;
            }
        }
    }
    out
}

/// The claims for a frame that skips back faces: alpha equal everywhere, colour equal except near
/// the silhouette. Returns the number of pixels whose colour differs.
fn check_hidden(s: &Scene, plain: &Image, prepared: &Image) -> Result<usize, String> {
    let near = near_silhouette(s);
    let w = s.camera.width as usize;
    let mut differ = 0;
    for (i, (a, b)) in plain.pixels.iter().zip(&prepared.pixels).enumerate() {
        let (x, y) = (i % w, i / w);
        if a[3].to_bits() != b[3].to_bits() {
            return Err(format!(
                "pixel ({x}, {y}): coverage {} with back faces skipped, {} with them drawn",
                b[3], a[3]
            ));
        }
        if (0..3).any(|c| a[c].to_bits() != b[c].to_bits()) {
            if !near[i] {
                return Err(format!(
                    "pixel ({x}, {y}): colour {:?} with back faces skipped, {:?} with them drawn, not near the silhouette",
                    &b[..3],
                    &a[..3]
                ));
            }
            differ += 1;
        }
    }
    Ok(differ)
}

/// A random star-shaped mesh, camera outside it (perspective or orthographic), and maybe a
/// second object; returns the scene, or `None` for the rare draw whose mesh is not certified.
fn random_scene(seed: u64, shading: Shading, ortho: bool, second: bool) -> Option<Scene> {
    let mut rng = Rng(seed);
    let amp = 0.3 * rng.next();
    let (f1, f2, ph) = (
        1.0 + 3.0 * rng.next(),
        1.0 + 3.0 * rng.next(),
        6.0 * rng.next(),
    );
    let scale = 0.5 + 1.5 * rng.next();
    let c = (DVec3::new(rng.next(), rng.next(), rng.next()) - 0.5) * 4.0;
    let levels = 2 + (rng.next() * 2.0) as u32;
    let tris = star_mesh(
        levels,
        |u| 1.0 + amp * (f1 * u.x + ph).sin() * (f2 * u.y).cos(),
        scale,
        c,
    );
    let solid = certify(&tris).ok()?;
    let dir = loop {
        let d = rng.unit();
        if d.y.abs() < 0.9 {
            break d;
        }
    };
    let dist = solid.radius * (1.3 + 4.0 * rng.next());
    let eye = solid.center + dir * dist;
    let target = solid.center + rng.unit() * 0.2 * solid.radius;
    let proj = if ortho {
        format!("ortho_height = {}", solid.radius * (2.0 + 2.0 * rng.next()))
    } else {
        format!("fov_y_deg = {}", 40.0 + 40.0 * rng.next())
    };
    let (w, h) = (
        96 + (rng.next() * 64.0) as u32,
        80 + (rng.next() * 64.0) as u32,
    );
    let cam = camera(eye, target, &proj, w, h, 0.1);
    let other = second.then(|| {
        // Through the object's centre, or behind it.
        let back = solid.center - dir * solid.radius * 2.0 * rng.next();
        let a = rng.unit() * solid.radius * 3.0;
        let b = rng.unit() * solid.radius * 3.0;
        [back + a, back + b, back - a - b]
    });
    Some(scene_of(tris, &cam, shading, other))
}

/// The property below is not vacuous: almost every draw of the generator is certified.
#[test]
fn the_generator_yields_certified_meshes() {
    let made = (0..200u64)
        .filter(|&seed| random_scene(seed, Shading::Phong, seed % 2 == 0, false).is_some())
        .count();
    assert!(made >= 190, "{made} of 200 draws certified");
}

fn shading_mode(i: u8) -> Shading {
    match i % 3 {
        0 => Shading::Flat,
        1 => Shading::Gouraud,
        _ => Shading::Phong,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn skipping_hidden_back_faces_keeps_coverage_and_changes_colour_only_at_the_silhouette(
        seed in any::<u64>(), mode in 0u8..3, ortho in any::<bool>(), second in any::<bool>(),
    ) {
        let Some(s) = random_scene(seed, shading_mode(mode), ortho, second) else { return Ok(()) };
        let opts = FastOptions::default();
        let p = Prepared::new(&s);
        prop_assert!(p.solids()[0].is_ok(), "the generator's mesh is certified");
        let skipped = p.hidden_back_faces(&opts);
        prop_assert!(skipped[0], "the camera is outside the ball: back faces skipped");
        prop_assert!(!skipped.get(1).copied().unwrap_or(false), "a single triangle is not closed");
        let plain = fast::render(&s, &opts).unwrap();
        let prepared = p.render(&opts).unwrap();
        if let Err(e) = check_hidden(&s, &plain, &prepared) {
            prop_assert!(false, "{e}");
        }
        let keep = FastOptions { keep_clusters: true, ..opts.clone() };
        if let Err(e) = same_bits(&p.render(&keep).unwrap(), &prepared) {
            prop_assert!(false, "skipping whole clusters changed the image: {e}");
        }
        let unshared = FastOptions { unshared_vertices: true, ..opts.clone() };
        if let Err(e) = same_bits(&p.render(&unshared).unwrap(), &prepared) {
            prop_assert!(false, "shading shared vertices once changed the image: {e}");
        }
    }
}

/// A 20,480-triangle sphere (several setup chunks) whose neighbouring triangles alternate
/// between two materials, with every seventh triangle's vertex normal zero at one vertex, all
/// shaded `shading`, seen whole at 160 x 120; `second` as in [`scene_of`].
fn two_material_sphere(shading: Shading, second: Option<[DVec3; 3]>) -> Scene {
    let mut tris = fast_support::icosphere(5, DVec3::ZERO, 1.0, shading);
    for (i, t) in tris.iter_mut().enumerate() {
        t.material = i % 2;
        if i % 7 == 0 {
            t.n[i % 3] = DVec3::ZERO;
        }
    }
    let cam = camera(
        DVec3::new(0.4, 0.9, 2.6),
        DVec3::ZERO,
        "fov_y_deg = 50",
        160,
        120,
        0.1,
    );
    let mut s = scene_of(tris, &cam, shading, second);
    let mut other = s.materials[0].clone();
    other.kd = DVec3::new(0.1, 0.5, 0.6);
    other.ks = DVec3::new(0.9, 0.9, 0.2);
    other.n = 5.0;
    s.materials.push(other);
    s
}

/// Shared vertices shaded once give the image of each triangle vertex shaded on its own, where
/// sharing could go wrong: neighbouring triangles alternate between two materials (a vertex is
/// shared only within one), some vertex normals are zero (shaded with each triangle's own face
/// normal, so never shared), and the mesh spans several setup chunks (numbered on their own). The
/// scene is drawn both as given and with every triangle overridden to Gouraud.
#[test]
fn shared_vertices_shaded_once_keep_the_image() {
    let s = two_material_sphere(Shading::Gouraud, None);
    let p = Prepared::new(&s);
    assert!(
        s.triangles.len() > 4 * fast::render::CHUNK,
        "several chunks"
    );
    // Not vacuous: most triangle vertices share a vertex (an icosphere's vertex is in six
    // triangles, and within one material in three).
    let share = fast::share::SharedVertices::of(&s.triangles);
    let distinct: u32 = share.counts.iter().sum();
    assert!(
        2 * (distinct as usize) < share.ids.len(),
        "{distinct} distinct vertices of {} triangle vertices",
        share.ids.len()
    );
    for shading in [None, Some(Shading::Gouraud)] {
        let opts = FastOptions {
            shading,
            ..FastOptions::default()
        };
        let unshared = FastOptions {
            unshared_vertices: true,
            ..opts.clone()
        };
        let shared = p.render(&opts).unwrap();
        same_bits(&p.render(&unshared).unwrap(), &shared).unwrap();
        // Not vacuous: the sphere covers a good part of the image. Its radius 1 seen from
        // |eye| = 2.78 spans asin(1 / 2.78) = 21 degrees, tan(21) / tan(25) = 0.82 of the
        // 60-pixel half height: ~49 pixels, ~7,500 pixels of the 19,200 (a quarter is 4,800).
        let lit = shared.pixels.iter().filter(|px| px[3] == 1.0).count();
        assert!(lit > 160 * 120 / 4, "{lit} pixels covered");
    }
}

/// A prepared scene keeps its source triangles from one frame to the next (`render::place`):
/// every frame after the first writes only their camera-relative positions and back-face flags,
/// the rest (normals, face normal, material, shading mode) staying from the first. A sequence of
/// frames whose options change what those kept fields must hold or which of them are read (the
/// shading override; the clusters skipped, so that a frame reads triangles that the first one
/// skipped; the samples per pixel) gives, frame by frame, the image of a freshly prepared scene
/// with the same options, whose first frame writes every field. The mesh mixes the three shading
/// modes and two materials, has zero vertex normals, spans several setup chunks, and has a second,
/// uncertified object.
#[test]
fn kept_source_triangles_give_each_frame_the_image_of_a_fresh_scene() {
    let behind = [
        DVec3::new(-3.0, -3.0, -2.0),
        DVec3::new(3.0, -3.0, -2.0),
        DVec3::new(0.0, 3.0, -2.0),
    ];
    let mut s = two_material_sphere(Shading::Phong, Some(behind));
    for (i, t) in s.triangles.iter_mut().enumerate() {
        t.shading = [Shading::Phong, Shading::Gouraud, Shading::Flat][i % 3];
    }
    assert!(
        s.triangles.len() > 4 * fast::render::CHUNK,
        "several chunks"
    );
    let p = Prepared::new(&s);
    let default = FastOptions::default();
    // Not vacuous: the first frame skips clusters, whose triangles the second one draws.
    let b = &p.plan(&default).back_faces[0];
    assert!(b.skipped && b.clusters_skipped > 0, "{b:?}");
    let frames = [
        default.clone(),
        FastOptions {
            keep_clusters: true,
            ..default.clone()
        },
        FastOptions {
            shading: Some(Shading::Gouraud),
            ..default.clone()
        },
        FastOptions {
            shading: Some(Shading::Flat),
            ..default.clone()
        },
        FastOptions {
            spp: Some(4),
            ..default.clone()
        },
        default.clone(),
    ];
    for (k, opts) in frames.iter().enumerate() {
        let kept = p.render(opts).unwrap();
        let fresh = Prepared::new(&s).render(opts).unwrap();
        same_bits(&fresh, &kept).unwrap_or_else(|e| panic!("frame {k} ({opts:?}): {e}"));
        // Not vacuous: the sources are kept after each frame (none runs alongside).
        assert_eq!(p.kept_sources(), Some(s.triangles.len()), "frame {k}");
    }
}

/// Clusters skipped whole in the property above: how many of the generator's draws skip some,
/// so that its comparison with `keep_clusters` is not vacuous.
#[test]
fn the_generator_skips_whole_clusters() {
    let opts = FastOptions::default();
    let (mut draws, mut skipping, mut skipped, mut all) = (0, 0, 0, 0);
    for seed in 0..100u64 {
        let Some(s) = random_scene(seed, Shading::Phong, seed % 2 == 0, false) else {
            continue;
        };
        let b = &Prepared::new(&s).plan(&opts).back_faces[0];
        draws += 1;
        skipping += (b.clusters_skipped > 0) as usize;
        skipped += b.clusters_skipped;
        all += b.clusters;
    }
    eprintln!("{skipping} of {draws} draws skip clusters; {skipped} of {all} clusters skipped");
    // 40 of 100 when written: the meshes are small (320 or 1,280 triangles, so a cluster is a
    // twentieth of the mesh or more, and its normals spread widely).
    assert!(
        skipping * 4 >= draws,
        "{skipping} of {draws} draws skip clusters"
    );
}

/// A 64 x 48 perspective camera.
fn small(eye: DVec3, target: DVec3, fov_y_deg: f64, near: f64) -> String {
    camera(
        eye,
        target,
        &format!("fov_y_deg = {fov_y_deg}"),
        64,
        48,
        near,
    )
}

/// A camera inside the unit sphere, looking at its inside.
fn eye_inside() -> String {
    small(
        DVec3::new(0.1, 0.2, 0.3),
        DVec3::new(0.0, 0.0, -1.0),
        60.0,
        0.01,
    )
}

/// Frames that must not skip anything: the prepared image is the plain one bit for bit.
#[test]
fn frames_that_cannot_skip_draw_every_back_face() {
    let opts = FastOptions::default();
    let shading = Shading::Phong;
    let cases = [
        // The eye inside the sphere: its inside is all back faces, and they are what it sees.
        ("eye inside", eye_inside(), false),
        // Outside, but the near plane cuts the sphere open: back faces show through the cut.
        (
            "near plane cuts it",
            small(DVec3::new(0.0, 0.0, 1.5), DVec3::ZERO, 90.0, 1.0),
            false,
        ),
        // Outside, the ball just inside the near plane's margin.
        (
            "ball touches the near plane",
            small(DVec3::new(0.0, 0.0, 1.5), DVec3::ZERO, 60.0, 0.5),
            false,
        ),
        (
            "painter's order",
            small(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, 40.0, 0.1),
            true,
        ),
    ];
    for (what, cam, bsp) in cases {
        let mut s = scene_of(sphere(2), &cam, shading, None);
        if bsp {
            s.render.visibility = Visibility::Bsp;
        }
        let p = Prepared::new(&s);
        assert!(p.solids()[0].is_ok(), "{what}: certified");
        assert!(!p.hidden_back_faces(&opts)[0], "{what}: must not skip");
        let plain = fast::render(&s, &opts).unwrap();
        let prepared = p.render(&opts).unwrap();
        same_bits(&plain, &prepared).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(
            plain.pixels.iter().any(|q| q[3] > 0.0),
            "{what}: something is drawn"
        );
    }
    // An uncertified object (open: one triangle missing) seen from outside.
    let cam = small(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, 40.0, 0.1);
    let s = scene_of(sphere(2)[1..].to_vec(), &cam, shading, None);
    let p = Prepared::new(&s);
    assert_eq!(p.solids()[0], Err(Refusal::Open));
    assert!(!p.hidden_back_faces(&opts)[0]);
    same_bits(&fast::render(&s, &opts).unwrap(), &p.render(&opts).unwrap()).unwrap();
}

/// Whole clusters are skipped only for the objects whose back faces the frame skips: with the
/// eye inside a large sphere, every cluster of it faces away from the eye (its inside is all
/// back faces), but it is what the frame shows behind a small sphere in front; the small one
/// skips clusters, the large one none, and both images are the same bits.
#[test]
fn clusters_are_skipped_only_where_back_faces_are() {
    let opts = FastOptions::default();
    let cam = small(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), 60.0, 0.1);
    let near = fast_support::icosphere(3, DVec3::new(0.0, 0.0, -4.0), 1.0, Shading::Phong);
    let mut s = scene_of(near, &cam, Shading::Phong, None);
    let first = s.triangles.len();
    assert_eq!(first % 64, 0, "the second object's clusters start aligned");
    s.triangles.extend(
        fast_support::icosphere(4, DVec3::ZERO, 10.0, Shading::Phong)
            .into_iter()
            .map(|t| Triangle { object: 1, ..t }),
    );
    s.objects.push(Object {
        index: 1,
        line: s.objects[0].line,
        triangles: first..s.triangles.len(),
        ..s.objects[0].clone()
    });
    let p = Prepared::new(&s);
    assert!(p.solids().iter().all(|c| c.is_ok()), "both certified");
    let plan = p.plan(&opts);
    let b = &plan.back_faces;
    assert!(b[0].skipped && b[0].clusters_skipped > 0, "{b:?}");
    assert!(!b[1].skipped && b[1].clusters_skipped == 0, "{b:?}");
    // The large sphere's clusters pass the cluster test on their own (from inside, each faces
    // away): only the object's frame check keeps them.
    let view = fast::setup::View::new(&s.camera, 1);
    let cam = ClusterCamera::new(&s.camera, &view);
    let facing_away = s.triangles[first..]
        .chunks(CLUSTER)
        .filter(|c| Cluster::of(1, c).is_some_and(|c| c.skippable(&cam)))
        .count();
    assert!(facing_away > 0, "the test would not see a missing check");
    let keep = FastOptions {
        keep_clusters: true,
        ..opts.clone()
    };
    let img = p.render(&opts).unwrap();
    same_bits(&p.render(&keep).unwrap(), &img).unwrap();
    assert!(
        img.pixels.iter().all(|q| q[3] == 1.0),
        "the large sphere fills the view"
    );
}

/// A prepared scene in an animation: the camera circles the sphere, so each frame skips clusters
/// that an earlier frame drew, and between frames another scene of as many triangles is drawn (a
/// small sphere just in front of the eye). A skipped cluster's slots keep whatever the last frame
/// put there, which nothing may read: every frame is the same bits as with every back face set
/// up, and would show the other scene's triangles if setup read them.
#[test]
fn an_orbiting_camera_keeps_every_frame() {
    let opts = FastOptions::default();
    let keep = FastOptions {
        keep_clusters: true,
        ..opts.clone()
    };
    let tris = fast_support::icosphere(4, DVec3::ZERO, 1.0, Shading::Gouraud);
    let cam = small(DVec3::Z * 3.0, DVec3::ZERO, 50.0, 0.1);
    let mut s = scene_of(tris, &cam, Shading::Gouraud, None);
    for frame in 0..6 {
        let a = frame as f64 * std::f64::consts::TAU / 6.0;
        s.camera.eye = DVec3::new(3.0 * a.sin(), 0.5, 3.0 * a.cos());
        let mut other = s.clone();
        other.triangles = fast_support::icosphere(4, s.camera.eye * 0.6, 0.3, Shading::Gouraud);
        let p = Prepared::new(&s);
        assert!(
            p.plan(&opts).back_faces[0].clusters_skipped > 0,
            "frame {frame}"
        );
        fast::render(&other, &opts).unwrap();
        let img = p.render(&opts).unwrap();
        let all = p.render(&keep).unwrap();
        same_bits(&all, &img).unwrap_or_else(|e| panic!("frame {frame}: {e}"));
    }
}

/// The cases above that must not skip are the ones where skipping would be wrong: with the eye
/// inside, an image that skipped the back faces would be the background.
#[test]
fn skipping_with_the_eye_inside_would_be_visible() {
    let opts = FastOptions::default();
    let s = scene_of(sphere(2), &eye_inside(), Shading::Phong, None);
    let all = fast::render(&s, &opts).unwrap();
    assert!(
        all.pixels.iter().all(|q| q[3] == 1.0),
        "the inside fills the view"
    );
    // What skipping would draw: the same sphere without its back faces.
    let eye = s.camera.eye;
    let front: Vec<Triangle> = s
        .triangles
        .iter()
        .filter(|t| (t.p[0] - t.p[2]).cross(t.p[1] - t.p[2]).dot(eye - t.p[0]) > 0.0)
        .copied()
        .collect();
    let culled = fast::render(&with_triangles(s.clone(), front), &opts).unwrap();
    assert!(
        culled.pixels.iter().all(|q| q[3] == 0.0),
        "no front face is in view"
    );
}

/// The peer benchmark's sphere (81,920 triangles) at 512 x 512 in each mode: the claims hold on
/// a large mesh too, and the number of pixels that differ is reported.
#[test]
fn the_benchmark_sphere_keeps_its_image() {
    for mode in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        let s = sphere_scene(6, 512, mode);
        let opts = FastOptions::default();
        let p = Prepared::new(&s);
        assert!(
            p.hidden_back_faces(&opts)[0],
            "{mode:?}: back faces skipped"
        );
        let plain = fast::render(&s, &opts).unwrap();
        let prepared = p.render(&opts).unwrap();
        let differ =
            check_hidden(&s, &plain, &prepared).unwrap_or_else(|e| panic!("{mode:?}: {e}"));
        eprintln!("{mode:?}: {differ} of {} pixels differ", 512 * 512);
        // Most of the back side goes in whole clusters, and that changes no bit.
        let b = &p.plan(&opts).back_faces[0];
        assert!(
            b.clusters_skipped * 3 > b.clusters,
            "{mode:?}: {} of {} clusters skipped",
            b.clusters_skipped,
            b.clusters
        );
        let keep = FastOptions {
            keep_clusters: true,
            ..opts.clone()
        };
        same_bits(&p.render(&keep).unwrap(), &prepared).unwrap_or_else(|e| panic!("{mode:?}: {e}"));
        let unshared = FastOptions {
            unshared_vertices: true,
            ..opts.clone()
        };
        same_bits(&p.render(&unshared).unwrap(), &prepared)
            .unwrap_or_else(|e| panic!("{mode:?}: {e}"));
    }
}

/// The check is able to fail: an image whose back faces were skipped from inside (all
/// background) fails on coverage, and one with a pixel recoloured away from the silhouette fails
/// on colour.
#[test]
fn the_check_fails_on_deliberately_wrong_images() {
    let cam = small(DVec3::new(0.0, 0.5, 4.0), DVec3::ZERO, 40.0, 0.1);
    let s = scene_of(sphere(3), &cam, Shading::Phong, None);
    let plain = fast::render(&s, &FastOptions::default()).unwrap();
    let mut wrong = plain.clone();
    let centre = 24 * 64 + 32;
    wrong.pixels[centre][0] += 1e-6;
    let e = check_hidden(&s, &plain, &wrong).unwrap_err();
    assert!(e.contains("not near the silhouette"), "{e}");
    let mut uncovered = plain.clone();
    uncovered.pixels[centre][3] = 0.0;
    let e = check_hidden(&s, &plain, &uncovered).unwrap_err();
    assert!(e.contains("coverage"), "{e}");
    assert_eq!(check_hidden(&s, &plain, &plain), Ok(0));
}
