//! `visibility = "bsp"` in the reference renderer: the painter's image in BSP order equals the
//! z-buffer image (tier: exact, every sample), for random soups with interpenetration, except at
//! samples this test names (a depth tie the deciding plane's thickness cannot order, or a sample
//! within the split rounding of a fragment edge); per sample the last fragment drawn is the
//! nearest hit; and a split polygon's fragments cover exactly its samples. Each comparison is
//! shown to fail on a deliberately wrong image.

mod bsp_support;

use bsp_support::{Hit, hit, lca, node_of, parents, soup_strategy};
use glam::{DVec2, DVec3};
use phong_oracle::image_io::Image;
use phong_oracle::reference::bsp::{BuildOrder, Tree, painter_fragments};
use phong_oracle::reference::camera::ViewCamera;
use phong_oracle::reference::{RenderOptions, render, render_painter};
use phong_oracle::scene::{Scene, SceneFile, Visibility, parse_str};
use phong_oracle::tolerance::{BSP_EDGE_BAND_PROJECTION, BSP_RAY_HIT_REL, BSP_SPLIT_POINT_REL};
use proptest::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

const SIDE: u32 = 40;
const FOV_DEG: f64 = 40.0;
const EYE_DISTANCE: f64 = 15.0;

/// Triangle i's colour: unique per triangle, exact in f64 (ambient-only flat shading with
/// ka = 1 and white ambient 1 gives colour = albedo exactly), decodable from a pixel.
fn albedo(i: usize) -> [f64; 3] {
    [
        ((i % 8) + 1) as f64 / 9.0,
        ((i / 8 % 8) + 1) as f64 / 9.0,
        ((i / 64) + 1) as f64 / 9.0,
    ]
}

/// A scene of `tris` (one object and colour each) seen from `eye` toward the origin.
fn scene_of(tris: &[[DVec3; 3]], eye: DVec3) -> Scene {
    let up = if eye.normalize().dot(DVec3::Z).abs() > 0.9 {
        "[0, 1, 0]"
    } else {
        "[0, 0, 1]"
    };
    let mut s = format!(
        "[camera]\neye = [{}, {}, {}]\ntarget = [0, 0, 0]\nup = {up}\nfov_y_deg = {FOV_DEG}\nwidth = {SIDE}\nheight = {SIDE}\nnear = 0.1\nfar = 100\n\n[ambient]\nintensity = [1, 1, 1]\n\n[render]\nshading = \"flat\"\nclamp = true\n\n",
        eye.x, eye.y, eye.z
    );
    for (i, t) in tris.iter().enumerate() {
        let [r, g, b] = albedo(i);
        writeln!(
            s,
            "[[material]]\nname = \"m{i}\"\nka = 1\nalbedo = [{r}, {g}, {b}]\n"
        )
        .ok();
        let p = |v: DVec3| format!("[{:e}, {:e}, {:e}]", v.x, v.y, v.z);
        writeln!(
            s,
            "[[object]]\ntriangles = [[{}, {}, {}]]\nmaterial = \"m{i}\"\n",
            p(t[0]),
            p(t[1]),
            p(t[2])
        )
        .ok();
    }
    match parse_str(&s, Path::new("generated.toml")).expect("generated scene is valid") {
        SceneFile::Scene(s) => *s,
        SceneFile::Segments(_) => unreachable!(),
    }
}

/// The triangle whose colour a pixel shows (`None` for background).
fn winner(img: &Image, x: u32, y: u32, n: usize) -> Option<usize> {
    let p = img.pixels[(y * img.width + x) as usize];
    if p[3] == 0.0 {
        return None;
    }
    (0..n).find(|&i| albedo(i) == [p[0], p[1], p[2]])
}

/// The test's edge band in px for this camera (see tolerance::BSP_EDGE_BAND_PROJECTION).
fn edge_band_px(tree: &Tree<DVec3>) -> f64 {
    let focal = SIDE as f64 / 2.0 / (FOV_DEG.to_radians() / 2.0).tan();
    let z_min = EYE_DISTANCE - tree.size();
    4.0 * BSP_SPLIT_POINT_REL * tree.size() * focal / z_min
        + BSP_EDGE_BAND_PROJECTION * 2.0 * SIDE as f64
}

/// Raster distance from sample `r` to the nearest projected edge of fragment `f`.
fn raster_edge_gap(cam: &ViewCamera, tree: &Tree<DVec3>, f: usize, r: DVec2) -> f64 {
    let v: Vec<DVec2> = tree
        .vertices(f)
        .iter()
        .map(|&p| cam.to_raster(cam.to_view(p)))
        .collect();
    let mut m = f64::INFINITY;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        let e = b - a;
        let l2 = e.length_squared();
        let t = if l2 > 0.0 {
            ((r - a).dot(e) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        m = m.min((a + e * t - r).length());
    }
    m
}

/// Samples where `painter` and `zbuffer` disagree without a named reason, described.
fn unexcused(scene: &Scene, tree: &Tree<DVec3>, painter: &Image, zbuffer: &Image) -> Vec<String> {
    let cam = ViewCamera::new(&scene.camera);
    let n = scene.triangles.len();
    let band = edge_band_px(tree);
    let par = parents(tree);
    let at = node_of(tree);
    let mut bad = Vec::new();
    for y in 0..SIDE {
        for x in 0..SIDE {
            let (p, z) = (winner(painter, x, y, n), winner(zbuffer, x, y, n));
            if p == z {
                continue;
            }
            let r = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let involved: Vec<usize> = (0..tree.fragments().len())
                .filter(|&f| {
                    Some(tree.fragment(f).source) == p || Some(tree.fragment(f).source) == z
                })
                .collect();
            // Named: within the split rounding of an edge of a fragment of either triangle.
            if involved
                .iter()
                .any(|&f| raster_edge_gap(&cam, tree, f, r) <= band)
            {
                continue;
            }
            // Named: a depth tie. The fragments of p and z on this ray, and the plane that
            // ordered them: both hits within its thickness (plus the hits' rounding).
            let (o, dir) = cam.ray(r);
            let hit_of = |src: Option<usize>| -> Option<(usize, Hit)> {
                let src = src?;
                involved
                    .iter()
                    .filter(|&&f| tree.fragment(f).source == src)
                    .find_map(|&f| hit(tree.vertices(f), o, dir).map(|h| (f, h)))
            };
            if let (Some((fa, ha)), Some((fb, hb))) = (hit_of(p), hit_of(z)) {
                let c = tree.node(lca(&par, |k| tree.node(k).depth, at[fa], at[fb]));
                let reach = BSP_RAY_HIT_REL * (tree.size() + o.length());
                let round = reach * (ha.kappa / ha.cos + hb.kappa / hb.cos);
                let slack = c.thickness.max(tree.eye_thickness(o)) + round;
                if c.plane.distance(ha.point).abs() <= slack
                    && c.plane.distance(hb.point).abs() <= slack
                {
                    continue;
                }
                if (ha.t - hb.t).abs() * dir.length() <= round {
                    continue;
                }
            }
            bad.push(format!(
                "pixel ({x}, {y}): painter shows {p:?}, z-buffer {z:?} (the nearest hit)"
            ));
        }
    }
    bad
}

fn images(scene: &Scene) -> (Image, Image) {
    let z = RenderOptions {
        visibility: Some(Visibility::ZBuffer),
        ..RenderOptions::default()
    };
    let b = RenderOptions {
        visibility: Some(Visibility::Bsp),
        ..RenderOptions::default()
    };
    (render(scene, &b), render(scene, &z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn painters_image_in_bsp_order_equals_the_zbuffer_image(
        tris in soup_strategy(),
        dir in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
    ) {
        let d = DVec3::new(dir.0, dir.1, dir.2);
        prop_assume!(d.length() > 0.1);
        let scene = scene_of(&tris, d.normalize() * EYE_DISTANCE);
        let tree = Tree::from_scene(&scene, BuildOrder::Textbook);
        let (painter, zbuffer) = images(&scene);
        let bad = unexcused(&scene, &tree, &painter, &zbuffer);
        prop_assert!(bad.is_empty(), "{} of {} samples differ without a named reason:\n{}", bad.len(), SIDE * SIDE, bad.join("\n"));
    }

    #[test]
    fn fragments_of_a_split_triangle_cover_exactly_its_samples(
        tris in soup_strategy(),
        dir in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
    ) {
        let d = DVec3::new(dir.0, dir.1, dir.2);
        prop_assume!(d.length() > 0.1);
        let scene = scene_of(&tris, d.normalize() * EYE_DISTANCE);
        let tree = Tree::from_scene(&scene, BuildOrder::Textbook);
        let cam = ViewCamera::new(&scene.camera);
        let band = edge_band_px(&tree);
        let opts = RenderOptions::default();
        let mut split: Vec<usize> = tree.fragments().iter().filter(|f| f.name.ends_with(['f', 'b'])).map(|f| f.source).collect();
        split.dedup();
        for &src in split.iter().take(4) {
            let frags: Vec<usize> = (0..tree.fragments().len()).filter(|&f| tree.fragment(f).source == src).collect();
            let whole = render_painter(&scene, &opts, &[(scene.triangles[src].p.to_vec(), src)]);
            let parts: Vec<(Vec<DVec3>, usize)> = frags.iter().map(|&f| (tree.vertices(f).to_vec(), src)).collect();
            let pieces = render_painter(&scene, &opts, &parts);
            for (i, (a, b)) in whole.pixels.iter().zip(&pieces.pixels).enumerate() {
                if a[3] == b[3] {
                    continue;
                }
                let r = DVec2::new((i as u32 % SIDE) as f64 + 0.5, (i as u32 / SIDE) as f64 + 0.5);
                let near = frags.iter().any(|&f| raster_edge_gap(&cam, &tree, f, r) <= band);
                prop_assert!(near, "triangle {src}: sample {:?} covered {} by the triangle, {} by its fragments, {:e} px from their edges (band {band:e})",
                    r, a[3], b[3], frags.iter().map(|&f| raster_edge_gap(&cam, &tree, f, r)).fold(f64::INFINITY, f64::min));
            }
        }
    }
}

fn fixture() -> Scene {
    phong_oracle::scene::load_scene(Path::new("fixtures/scenes/bsp_interpenetrating.toml"))
        .expect("loads")
}

#[test]
fn interpenetrating_fixture_paints_the_zbuffer_image_exactly() {
    // Its colours are lit, not decodable, so compare bit for bit: no sample may differ.
    let s = fixture();
    assert_eq!(s.render.visibility, Visibility::Bsp);
    let (painter, zbuffer) = images(&s);
    let differ = painter
        .pixels
        .iter()
        .zip(&zbuffer.pixels)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} pixels differ");
    assert!(
        painter.pixels.iter().filter(|p| p[3] > 0.0).count() > 300,
        "the triangles cover the view"
    );
}

#[test]
fn a_wrong_painters_order_fails_the_comparison() {
    // Deliberately wrong images: the whole triangles in file order (no splits: some
    // interpenetration must show wrong), and the BSP fragments in reverse (front to back).
    let tris = [
        [
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ],
        [
            DVec3::new(-1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, -1.0),
            DVec3::new(0.0, 0.0, 1.0),
        ],
        [
            DVec3::new(0.0, -1.0, -1.0),
            DVec3::new(0.0, 1.0, -1.0),
            DVec3::new(0.0, 0.0, 1.0),
        ],
    ];
    let scene = scene_of(&tris, DVec3::new(3.0, -2.0, 2.5).normalize() * EYE_DISTANCE);
    let tree = Tree::from_scene(&scene, BuildOrder::Textbook);
    let (painter, zbuffer) = images(&scene);
    assert!(
        unexcused(&scene, &tree, &painter, &zbuffer).is_empty(),
        "the right order passes"
    );
    let opts = RenderOptions::default();
    let file_order: Vec<(Vec<DVec3>, usize)> = tris
        .iter()
        .enumerate()
        .map(|(i, t)| (t.to_vec(), i))
        .collect();
    let wrong = render_painter(&scene, &opts, &file_order);
    assert!(
        !unexcused(&scene, &tree, &wrong, &zbuffer).is_empty(),
        "file order must fail"
    );
    let mut reversed = painter_fragments(&scene);
    reversed.reverse();
    let wrong = render_painter(&scene, &opts, &reversed);
    let bad = unexcused(&scene, &tree, &wrong, &zbuffer);
    assert!(!bad.is_empty(), "front to back must fail");
}

#[test]
fn render_cli_draws_bsp_visibility() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("bsp.exr");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .args(["render", "fixtures/scenes/bsp_interpenetrating.toml", "-o"])
        .arg(&out)
        .args(["--visibility", "bsp", "--json"])
        .output()
        .expect("runs");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["visibility"], "bsp");
    let img =
        phong_oracle::image_io::read(&out, phong_oracle::scene::Encoding::Linear).expect("EXR");
    let (_, zbuffer) = images(&fixture());
    assert_eq!(img.width, zbuffer.width);
    // EXR holds f32: compare after the same narrowing.
    let narrowed = |p: &[f64; 4]| p.map(|x| x as f32);
    let same = img
        .pixels
        .iter()
        .zip(&zbuffer.pixels)
        .all(|(a, b)| narrowed(a) == narrowed(b));
    assert!(
        same,
        "the CLI's BSP render equals the z-buffer image of the fixture"
    );
}
