//! Exact tier for the fast z-buffer's processing order: each tile rasterizes its front faces
//! first and skips back faces hidden behind them (`raster::hidden`), which must give the image of
//! plain draw order (`FastOptions::draw_order`) bit for bit, ties included: GL_LESS keeps the
//! first drawn triangle on an equal depth, even when that triangle faces away and is processed
//! last.

mod fast_support;

use fast_support::*;
use glam::DVec3;
use phong_oracle::fast::{self, FastOptions};
use phong_oracle::image_io::Image;
use phong_oracle::scene::{Scene, Shading, Triangle};

fn render(s: &Scene, draw_order: bool) -> Image {
    fast::render(
        s,
        &FastOptions {
            draw_order,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Default processing order against plain draw order, bit for bit.
fn same_as_draw_order(name: &str, s: &Scene) -> Image {
    let fast = render(s, false);
    let plain = render(s, true);
    same_bits(&plain, &fast).unwrap_or_else(|e| panic!("{name}: {e}"));
    fast
}

const CAMERA: &str = "eye = [0.3, 0.2, 3]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 50\n\
                      width = 80\nheight = 64\nnear = 0.1\nfar = 100";
const MATERIAL: &str = "ka = 0.2\nkd = 0.6\nks = 0.4\nn = 20\nalbedo = [1, 0.6, 0.3]";

/// A scene with `tris`, where material i has its own albedo (so that the image tells which
/// triangle won a pixel).
fn scene_with(tris: Vec<Triangle>, materials: usize, render: &str) -> Scene {
    scene_seen_from(CAMERA, tris, materials, render)
}

fn scene_seen_from(camera: &str, tris: Vec<Triangle>, materials: usize, render: &str) -> Scene {
    let mut s = base(camera, MATERIAL, render);
    let m0 = s.materials[0].clone();
    s.materials = (0..materials.max(1))
        .map(|i| {
            let mut m = m0.clone();
            let k = 1.0 / (1.0 + i as f64);
            m.kd = DVec3::new(0.6 * k, 0.6 * (1.0 - k), 0.3 + 0.1 * (i % 3) as f64);
            m.name = format!("m{i}");
            m
        })
        .collect();
    with_triangles(s, tris)
}

/// Two copies of a tilted grid of triangles in opposite windings, each triangle once as
/// (a, b, c) and once as (a, c, b): after setup puts both in the same vertex order, twins have
/// the very same edge functions and depth planes, so every covered sample is a tie between a
/// front-facing and a back-facing triangle, and the grid covers whole 8 x 8 blocks, so the
/// back faces meet the hidden-triangle test with finite depths in every block. The first
/// drawn copy must win every sample, whichever way it faces (the back faces are processed
/// after the front faces).
///
/// Twice: a tilted grid in perspective, and a grid facing an orthographic camera squarely, whose
/// depth is the same everywhere (so that a back face's nearest possible depth equals the
/// farthest depth held in its blocks: the hidden-triangle test must not skip on equality).
#[test]
fn the_first_drawn_keeps_an_equal_depth_whichever_way_it_faces() {
    coincident_grids(CAMERA, 0.15, -0.1);
    coincident_grids(
        "eye = [0.3, 0.2, 3]\ntarget = [0.3, 0.2, 0]\nup = [0, 1, 0]\northo_height = 3\n\
         width = 80\nheight = 64\nnear = 0.1\nfar = 100",
        0.0,
        0.0,
    );
}

fn coincident_grids(camera: &str, tilt_x: f64, tilt_y: f64) {
    let n = 6;
    let at = |i: usize, j: usize| {
        let (x, y) = (
            -1.6 + 3.2 * i as f64 / n as f64,
            -1.4 + 2.8 * j as f64 / n as f64,
        );
        DVec3::new(x, y, tilt_x * x + tilt_y * y)
    };
    let mut front = Vec::new();
    let mut back = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for [a, b, c] in [
                [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
            ] {
                let mut f = tri([a, b, c], Shading::Phong);
                let mut k = tri([a, c, b], Shading::Phong);
                f.material = 0;
                k.material = 1;
                front.push(f);
                back.push(k);
            }
        }
    }
    let mut images = Vec::new();
    for first_back in [true, false] {
        let (first, second) = if first_back {
            (back.clone(), front.clone())
        } else {
            (front.clone(), back.clone())
        };
        let all: Vec<Triangle> = first.iter().chain(&second).cloned().collect();
        let s = scene_seen_from(camera, all, 2, "shading = \"phong\"");
        let img = same_as_draw_order("coincident grids", &s);
        // The image of the first copy alone, wherever it covers.
        let alone = render(
            &scene_seen_from(camera, first, 2, "shading = \"phong\""),
            true,
        );
        let mut covered = 0;
        for (i, (p, q)) in img.pixels.iter().zip(&alone.pixels).enumerate() {
            if q[3] > 0.0 {
                covered += 1;
                assert_eq!(
                    p.map(f64::to_bits),
                    q.map(f64::to_bits),
                    "first_back {first_back}: pixel {i}: expected the first drawn copy's {q:?}, actual {p:?}"
                );
            }
        }
        assert!(covered > 3000, "the grid covers only {covered} pixels");
        images.push(img);
    }
    // The two materials are told apart: had the other copy won, the test would see it.
    assert!(same_bits(&images[0], &images[1]).is_err());
}

/// Closed meshes from outside, from inside and cut by the near plane; nested spheres (the inner
/// one inside-out); coplanar duplicates of both windings; several shading modes and 4 samples
/// per pixel.
#[test]
fn closed_open_nested_and_coplanar_meshes_match_draw_order() {
    let sphere = |c: DVec3, r: f64, sh: Shading, flip: bool, mat: usize| -> Vec<Triangle> {
        icosphere(3, c, r, sh)
            .into_iter()
            .map(|mut t| {
                if flip {
                    t.p.swap(1, 2);
                    t.n.swap(1, 2);
                }
                t.material = mat;
                t
            })
            .collect()
    };
    for sh in [Shading::Phong, Shading::Gouraud, Shading::Flat] {
        let mode = format!("shading = \"{}\"", format!("{sh:?}").to_lowercase());
        let mut cases: Vec<(&str, Scene)> = vec![
            (
                "sphere from outside",
                scene_with(sphere(DVec3::ZERO, 1.0, sh, false, 0), 1, &mode),
            ),
            (
                "sphere around the eye",
                scene_with(
                    sphere(DVec3::new(0.3, 0.2, 3.0), 2.0, sh, false, 0),
                    1,
                    &mode,
                ),
            ),
            (
                "sphere cut by the near plane",
                scene_with(
                    sphere(DVec3::new(0.3, 0.2, 2.5), 0.8, sh, false, 0),
                    1,
                    &mode,
                ),
            ),
        ];
        let mut nested = sphere(DVec3::ZERO, 1.0, sh, false, 0);
        nested.extend(sphere(DVec3::new(0.2, 0.0, 0.0), 0.5, sh, true, 1));
        // An inside-out sphere in front of the big one: its visible side faces away.
        nested.extend(sphere(DVec3::new(-0.4, 0.3, 1.6), 0.3, sh, true, 2));
        cases.push((
            "nested and inside-out spheres",
            scene_with(nested, 3, &mode),
        ));
        let mut soup = Vec::new();
        let mut rng = Rng(7);
        for i in 0..300 {
            let p = |rng: &mut Rng| {
                DVec3::new(
                    rng.next() * 3.0 - 1.5,
                    rng.next() * 3.0 - 1.5,
                    rng.next() * 2.0 - 1.0,
                )
            };
            let t = [p(&mut rng), p(&mut rng), p(&mut rng)];
            let mut a = tri(t, sh);
            a.material = i % 4;
            soup.push(a);
            if i % 3 == 0 {
                // A coplanar duplicate of the other winding, drawn next or much later.
                let mut b = tri([t[0], t[2], t[1]], sh);
                b.material = (i + 1) % 4;
                if i % 2 == 0 {
                    soup.push(b);
                } else {
                    soup.insert(soup.len() / 2, b);
                }
            }
        }
        cases.push((
            "random soup with coplanar pairs",
            scene_with(soup, 4, &mode),
        ));
        for (name, s) in &cases {
            same_as_draw_order(&format!("{name}, {sh:?}"), s);
            let mut ms = s.clone();
            ms.render.samples_per_pixel = 4;
            same_as_draw_order(&format!("{name}, {sh:?}, 4 spp"), &ms);
        }
    }
}

/// A back face processed after a front face but nearer than it is drawn, not skipped: a small
/// back-facing triangle in front of a front face that covers the whole image (so every block
/// holds a finite depth), drawn after it, shows wherever it covers.
#[test]
fn a_back_face_in_front_of_a_front_face_is_not_skipped() {
    let big = tri(
        [
            DVec3::new(-30.0, -30.0, -0.5),
            DVec3::new(30.0, -30.0, -0.5),
            DVec3::new(0.0, 30.0, -0.5),
        ],
        Shading::Phong,
    );
    // Clockwise from the eye: back-facing, nearer than the big one.
    let mut small = tri(
        [
            DVec3::new(-0.3, -0.3, 0.5),
            DVec3::new(0.0, 0.3, 0.5),
            DVec3::new(0.3, -0.3, 0.5),
        ],
        Shading::Phong,
    );
    small.material = 1;
    let s = scene_with(vec![big, small], 2, "shading = \"phong\"");
    let img = same_as_draw_order("back face in front", &s);
    let alone = render(&scene_with(vec![small], 2, "shading = \"phong\""), true);
    let mut seen = 0;
    for (p, q) in img.pixels.iter().zip(&alone.pixels) {
        if q[3] > 0.0 {
            seen += 1;
            assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits));
        }
    }
    assert!(seen > 50, "the small triangle covers {seen} pixels");
}

/// `render --explain` says which processing order runs.
#[test]
fn the_plan_says_which_order_runs() {
    let s = scene_with(
        icosphere(1, DVec3::ZERO, 1.0, Shading::Phong),
        1,
        "shading = \"phong\"",
    );
    let default = fast::plan(&s, &FastOptions::default()).to_string();
    assert!(default.contains("front faces first"), "{default}");
    let plain = fast::plan(
        &s,
        &FastOptions {
            draw_order: true,
            ..Default::default()
        },
    )
    .to_string();
    assert!(
        plain.contains("plain draw order") && !plain.contains("front faces first"),
        "{plain}"
    );
}
