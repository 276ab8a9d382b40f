//! Coverage of the fast rasterizer, exact tier
//! (docs/conventions.md#coverage-and-the-top-left-rule): tilings cover each sample exactly once,
//! and every sample farther than the snapping slack from every edge is covered exactly as f64
//! arithmetic says. Hard cases: huge and tiny triangles, slivers, vertices behind the eye, a
//! 10,000-triangle fan around one vertex.

mod fast_support;

use fast_support::*;
use glam::{DVec2, DVec3};
use phong_oracle::fast::{self, FastOptions};
use phong_oracle::scene::{Scene, Shading, Triangle};
use phong_oracle::tolerance::fast_coverage_slack_px;

fn counts(s: &Scene) -> Vec<u32> {
    fast::coverage_counts(s, &FastOptions::default()).expect("fast coverage")
}

fn flat_scene(camera: &str, tris: Vec<Triangle>) -> Scene {
    with_triangles(
        base(camera, "ka = 1\nalbedo = [1, 1, 1]", "shading = \"flat\""),
        tris,
    )
}

/// A jittered grid of quads (two triangles each, shared vertices) over raster [x0, x1] x [y0, y1].
fn grid(nx: usize, ny: usize, x0: f64, y0: f64, x1: f64, y1: f64, jitter: f64) -> Vec<Triangle> {
    let mut rng = Rng(7);
    let (dx, dy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
    let mut v = vec![vec![DVec3::ZERO; nx + 1]; ny + 1];
    for (j, row) in v.iter_mut().enumerate() {
        for (i, p) in row.iter_mut().enumerate() {
            let inner = i > 0 && i < nx && j > 0 && j < ny;
            let (jx, jy) = if inner {
                (
                    (rng.next() - 0.5) * jitter * dx,
                    (rng.next() - 0.5) * jitter * dy,
                )
            } else {
                (0.0, 0.0)
            };
            *p = rp(x0 + i as f64 * dx + jx, y0 + j as f64 * dy + jy);
        }
    }
    let mut t = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (v[j][i], v[j][i + 1], v[j + 1][i + 1], v[j + 1][i]);
            // Alternate the diagonal and the winding: both windings are drawn.
            if (i + j) % 2 == 0 {
                t.push(tri([a, b, c], Shading::Flat));
                t.push(tri([a, d, c], Shading::Flat));
            } else {
                t.push(tri([b, c, d], Shading::Flat));
                t.push(tri([d, a, b], Shading::Flat));
            }
        }
    }
    t
}

#[test]
fn a_jittered_grid_beyond_the_image_covers_every_sample_exactly_once() {
    // The grid spans raster [-13.3, 170.7] x [-9.1, 130.2] over a 160 x 120 image: every sample
    // is inside the tiled region, so each must be covered exactly once.
    let s = flat_scene(
        &raster_camera(160, 120),
        grid(23, 17, -13.3, -9.1, 170.7, 130.2, 0.6),
    );
    let c = counts(&s);
    for (i, &n) in c.iter().enumerate() {
        assert_eq!(n, 1, "pixel ({}, {}) covered {n} times", i % 160, i / 160);
    }
    let checked = check_coverage(&s, &c, 1).unwrap();
    assert!(
        checked > 160 * 120 / 2,
        "only {checked} samples away from edges"
    );
}

#[test]
fn a_grid_with_vertices_exactly_on_samples_covers_each_sample_once() {
    // Grid lines through sample centres (x + 0.5): every edge passes exactly through samples,
    // so only the top-left rule decides.
    let s = flat_scene(
        &raster_camera(64, 64),
        grid(21, 21, -10.5, -10.5, 73.5, 73.5, 0.0),
    );
    let c = counts(&s);
    assert!(
        c.iter().all(|&n| n == 1),
        "{:?}",
        c.iter().filter(|&&n| n != 1).count()
    );
}

#[test]
fn a_perspective_grid_covers_the_region_exactly() {
    // A tilted, jittered plane seen in perspective: exact coverage away from edges, never twice.
    let cam = "eye = [0.3, 2.0, 4.0]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 50\n\
               width = 128\nheight = 96\nnear = 0.1\nfar = 100";
    let mut t = grid(16, 16, -3.0, -3.0, 3.0, 3.0, 0.5);
    for tr in &mut t {
        for p in &mut tr.p {
            *p = DVec3::new(p.x, 0.0, p.y); // raster-camera grid laid on the ground plane y = 0
        }
    }
    let s = flat_scene(cam, t);
    let c = counts(&s);
    let checked = check_coverage(&s, &c, 1).unwrap();
    assert!(checked > 5000, "only {checked} samples checked");
}

#[test]
fn a_fan_of_10000_triangles_around_one_vertex_has_no_holes_or_double_coverage() {
    // Centre exactly on the sample of pixel (100, 100): all 10,000 edges meet at a sample.
    let n = 10_000;
    let c = DVec2::new(100.5, 100.5);
    let r = 90.0;
    let rim: Vec<DVec2> = (0..n)
        .map(|i| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            c + DVec2::new(a.cos(), a.sin()) * r
        })
        .collect();
    let t: Vec<Triangle> = (0..n)
        .map(|i| {
            let (a, b) = (rim[i], rim[(i + 1) % n]);
            tri([rp(c.x, c.y), rp(a.x, a.y), rp(b.x, b.y)], Shading::Flat)
        })
        .collect();
    let s = flat_scene(&raster_camera(201, 201), t);
    let counts = counts(&s);
    let slack = fast_coverage_slack_px(400.0);
    let mut inside_checked = 0;
    for y in 0..201 {
        for x in 0..201 {
            let k = counts[y * 201 + x];
            assert!(k <= 1, "pixel ({x}, {y}) covered {k} times");
            let sd = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let (inside_rim, d) = inside(&rim, sd);
            if d > slack {
                assert_eq!(
                    k, inside_rim as u32,
                    "pixel ({x}, {y}): {k} vs exact {inside_rim}"
                );
                inside_checked += inside_rim as usize;
            }
        }
    }
    assert_eq!(counts[100 * 201 + 100], 1, "the shared centre sample");
    // The disc of radius 90 holds ~25,400 samples.
    assert!(inside_checked > 25_000, "{inside_checked}");
}

#[test]
fn huge_triangles_neither_overflow_nor_lose_coverage() {
    // Two triangles 1e7 pixels across sharing a diagonal through the image: exactly once.
    let e = 1e7;
    let s = flat_scene(
        &raster_camera(96, 64),
        vec![
            tri(
                [rp(-e, -e), rp(e, -e * 0.999), rp(-e * 1.001, e)],
                Shading::Flat,
            ),
            tri(
                [rp(e, -e * 0.999), rp(e, e), rp(-e * 1.001, e)],
                Shading::Flat,
            ),
        ],
    );
    let c = counts(&s);
    assert!(c.iter().all(|&n| n == 1));
    // And in perspective, a triangle reaching far beyond the guard band and behind the eye.
    let cam = "eye = [0, 0, 0]\ntarget = [0, 0, -1]\nup = [0, 1, 0]\nfov_y_deg = 60\n\
               width = 80\nheight = 60\nnear = 0.01\nfar = 1e9";
    let s = flat_scene(
        cam,
        vec![tri(
            [
                DVec3::new(-1e8, -1e8, -1.0),
                DVec3::new(1e8, -1e8, -1.0),
                DVec3::new(0.0, 1e8, 50.0),
            ],
            Shading::Flat,
        )],
    );
    let c = counts(&s);
    check_coverage(&s, &c, 1).unwrap();
}

/// Large triangles' interiors, rendered as images. An edge function's value is the edge's length
/// times the sample's distance from its line, both in 1/256 px (2^30, the 32-bit rows' limit, is
/// 33 px from a 500 px edge), and a triangle's three values sum to twice its area at every
/// sample. Here that is 2 x 93,000 px^2 x 256^2, so at every sample one value is at least a third
/// of it, 4.1e9 > 2^30: every 8 x 8 block of these two triangles fails the plain 32-bit check.
/// There the AVX2 build tests only the edges that cut the block, in 32-bit lanes, and takes each
/// edge that does not as covered (it had sent those blocks to its 64-bit rows). Coverage counts
/// (`counts`) never take the AVX2 rows, so this test reads coverage from the images' alpha: it
/// must be exact, and both builds' images the same bits (compared where the CPU has AVX2).
#[test]
fn large_triangles_interiors_are_covered_exactly_by_both_builds() {
    let (w, h) = (512, 384);
    // A 500 x 372 px rectangle split along its diagonal: every inner sample covered once.
    let (a, b, c, d) = (
        rp(6.0, 6.0),
        rp(506.0, 6.0),
        rp(506.0, 378.0),
        rp(6.0, 378.0),
    );
    let s = flat_scene(
        &raster_camera(w, h),
        vec![tri([a, b, c], Shading::Flat), tri([a, c, d], Shading::Flat)],
    );
    let mut images = Vec::new();
    for isa in isas() {
        let opts = FastOptions {
            isa: Some(isa),
            ..Default::default()
        };
        let img = fast::render(&s, &opts).expect("fast render");
        let covered: Vec<u32> = img.pixels.iter().map(|p| (p[3] > 0.0) as u32).collect();
        check_coverage(&s, &covered, 1).unwrap_or_else(|e| panic!("{isa:?}: {e}"));
        // Every sample centre of the rectangle (500 x 372 of them) lies 0.5 px inside its sides,
        // so covered once; `check_coverage` skips the samples near the diagonal, and this count
        // finds a hole there.
        let n: u32 = covered.iter().sum();
        assert_eq!(n, 500 * 372, "{isa:?}");
        images.push(img);
    }
    if let [p, a] = &images[..] {
        same_bits(p, a).unwrap();
    }
}

#[test]
fn tiny_triangles_tile_without_holes() {
    // 0.37-pixel cells over a 20 x 20 region: 2 triangles per cell, most smaller than a pixel and
    // most covering no sample at all; together they cover each sample of the region once.
    let s = flat_scene(
        &raster_camera(32, 32),
        grid(54, 54, 6.0, 6.0, 26.0, 26.0, 0.5),
    );
    let c = counts(&s);
    let n = check_coverage(&s, &c, 1).unwrap();
    for y in 6..26 {
        for x in 6..26 {
            assert_eq!(c[y * 32 + x], 1, "pixel ({x}, {y})");
        }
    }
    assert!(n > 0);
}

#[test]
fn slivers_tile_a_rectangle_exactly_once() {
    // A fan from the top-left corner of a rectangle to 4,000 points along its bottom and right
    // sides: slivers 0.01 to 0.02 px wide at the far end, thousands crossing each sample row.
    let (w, h) = (60.0, 40.0);
    let mut pts = Vec::new();
    for i in 0..=2000 {
        pts.push(DVec2::new(w * i as f64 / 2000.0, h));
    }
    for i in (0..2000).rev() {
        pts.push(DVec2::new(w, h * i as f64 / 2000.0));
    }
    let o = DVec2::new(0.0, 0.0);
    let t: Vec<Triangle> = pts
        .windows(2)
        .map(|p| {
            tri(
                [rp(o.x, o.y), rp(p[0].x, p[0].y), rp(p[1].x, p[1].y)],
                Shading::Flat,
            )
        })
        .collect();
    let s = flat_scene(&raster_camera(60, 40), t);
    let c = counts(&s);
    // Every sample of the 60 x 40 image is inside the rectangle [0, 60] x [0, 40].
    for (i, &n) in c.iter().enumerate() {
        assert_eq!(n, 1, "pixel ({}, {})", i % 60, i / 60);
    }
}

#[test]
fn vertices_behind_the_eye_are_clipped_not_projected() {
    // A ground quad y = -1 reaching 10 units behind the eye: it must cover exactly the samples
    // below the horizon whose rays hit it, and nothing above the horizon.
    let cam = "eye = [0, 0, 0]\ntarget = [0, 0, -1]\nup = [0, 1, 0]\nfov_y_deg = 70\n\
               width = 96\nheight = 72\nnear = 0.05\nfar = 1000";
    let (a, b, c, d) = (
        DVec3::new(-40.0, -1.0, 10.0),
        DVec3::new(40.0, -1.0, 10.0),
        DVec3::new(40.0, -1.0, -60.0),
        DVec3::new(-40.0, -1.0, -60.0),
    );
    let s = flat_scene(
        cam,
        vec![tri([a, b, c], Shading::Flat), tri([a, c, d], Shading::Flat)],
    );
    let k = counts(&s);
    let n = check_coverage(&s, &k, 1).unwrap();
    assert!(n > 96 * 72 / 2);
    for x in 0..96 {
        assert_eq!(k[x], 0, "top row pixel {x} is sky");
        assert_eq!(k[71 * 96 + x], 1, "bottom row pixel {x} is ground");
    }
}

#[test]
fn the_coverage_check_fails_on_wrong_counts() {
    // The checks above must be able to fail: corrupt a correct coverage map three ways.
    let s = flat_scene(
        &raster_camera(64, 48),
        grid(7, 5, -5.0, -5.0, 70.0, 55.0, 0.5),
    );
    let good = counts(&s);
    check_coverage(&s, &good, 1).unwrap();
    let mut hole = good.clone();
    hole[20 * 64 + 30] = 0;
    let mut twice = good.clone();
    twice[10 * 64 + 5] = 2;
    let flipped: Vec<u32> = good
        .chunks(64)
        .rev()
        .flatten()
        .map(|&c| if c == 1 { 0 } else { 1 })
        .collect();
    for (name, bad) in [("hole", hole), ("double", twice), ("inverted", flipped)] {
        assert!(
            check_coverage(&s, &bad, 1).is_err(),
            "{name}: a wrong map passed"
        );
    }
}
