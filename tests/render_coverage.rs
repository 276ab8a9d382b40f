//! Coverage is exact (tier: exact): the orientation predicate agrees with integer arithmetic, a
//! mesh that tiles a region covers each sample exactly once (random tilings, samples exactly on
//! shared edges and vertices), the top-left rule decides the boundary, and triangles covering no
//! sample centre, or of zero area, draw nothing. Also through the whole renderer: a world-space
//! mesh seen in perspective, crossing the near plane, still covers every sample once.

mod render_support;

use glam::{DVec2, DVec3};
use phong_oracle::reference::coverage::{RasterTriangle, orient2d};
use phong_oracle::reference::render::{RenderOptions, coverage_counts, render};
use proptest::prelude::*;
use render_support::{scene, triangles};
use std::cmp::Ordering;

/// Exact sign of (a - c) x (b - c) for points on the lattice 2^-s Z^2 (|coordinates| < 2^40,
/// exact in f64): the products fit in i128.
fn orient_i128(a: (i64, i64), b: (i64, i64), c: (i64, i64)) -> Ordering {
    let (ax, ay, bx, by, cx, cy) = (
        a.0 as i128,
        a.1 as i128,
        b.0 as i128,
        b.1 as i128,
        c.0 as i128,
        c.1 as i128,
    );
    ((ax - cx) * (by - cy) - (ay - cy) * (bx - cx)).cmp(&0)
}

fn lattice() -> impl Strategy<Value = (i64, i64)> {
    let coord = prop_oneof![-(1i64 << 35)..(1i64 << 35), -64i64..64];
    (coord.clone(), coord)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Random points, and points made collinear (c = a + t (b - a)) then nudged by one lattice
    /// step: the cases where a float determinant goes wrong.
    #[test]
    fn orient2d_is_exact(a in lattice(), b in lattice(), t in -8i64..8, nudge in -1i64..=1, s in 0u32..60) {
        let c_line = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1) + nudge);
        let scale = 2f64.powi(-(s as i32));
        let f = |p: (i64, i64)| DVec2::new(p.0 as f64 * scale, p.1 as f64 * scale);
        // |a|, |b| < 2^35 and |t| <= 8 keep |c| < 2^40.
        for c in [c_line, (b.1, a.0)] {
            // Every lattice value below 2^40 is exact in f64, and scaling by 2^-s is exact.
            prop_assert_eq!(orient2d(f(a), f(b), f(c)), orient_i128(a, b, c));
        }
    }
}

/// A tiling of the rectangle [x0, x1) x [y0, y1): a fan from an interior point to boundary
/// points (corners included), then random splits of triangles at interior points, which are
/// often snapped to sample centres so that samples lie exactly on shared edges and vertices.
#[derive(Debug, Clone)]
struct Tiling {
    rect: (f64, f64, f64, f64),
    tris: Vec<[DVec2; 3]>,
}

fn quarter(lo: i32, hi: i32) -> impl Strategy<Value = f64> {
    (lo * 4..hi * 4).prop_map(|q| q as f64 / 4.0)
}

fn tiling() -> impl Strategy<Value = Tiling> {
    (
        quarter(0, 6),
        quarter(0, 6),
        quarter(4, 14),
        quarter(4, 14),
        prop::collection::vec((0.0f64..1.0, any::<bool>()), 0..12),
        (0.05f64..0.95, 0.05f64..0.95),
        prop::collection::vec(
            (
                0usize..1000,
                0.05f64..1.0,
                0.05f64..1.0,
                0.05f64..1.0,
                0u8..3,
            ),
            0..25,
        ),
    )
        .prop_map(|(x0, y0, w, h, boundary, centre, splits)| {
            let (x1, y1) = (x0 + w, y0 + h);
            // Boundary points in order around the rectangle, corners included; some snapped to
            // quarter pixels (which includes sample centres and pixel corners).
            let mut ring = Vec::new();
            let sides = [
                (DVec2::new(x0, y0), DVec2::new(x1, y0)),
                (DVec2::new(x1, y0), DVec2::new(x1, y1)),
                (DVec2::new(x1, y1), DVec2::new(x0, y1)),
                (DVec2::new(x0, y1), DVec2::new(x0, y0)),
            ];
            for (k, (a, b)) in sides.iter().enumerate() {
                ring.push(*a);
                // Snap first, then order along the side: snapping can move a point past its
                // neighbour, and an out-of-order ring would make overlapping fan triangles.
                let mut ps: Vec<DVec2> = boundary
                    .iter()
                    .skip(k)
                    .step_by(4)
                    .map(|&(t, snap)| {
                        let p = *a + (*b - *a) * t;
                        if snap { (p * 4.0).round() / 4.0 } else { p }
                    })
                    .collect();
                ps.sort_by(|p, q| (*p - *a).dot(*b - *a).total_cmp(&(*q - *a).dot(*b - *a)));
                for p in ps {
                    if p != *a && p != *b && ring.last() != Some(&p) {
                        ring.push(p);
                    }
                }
            }
            let c = DVec2::new(x0 + w * centre.0, y0 + h * centre.1);
            let mut tris: Vec<[DVec2; 3]> = (0..ring.len())
                .map(|i| [c, ring[i], ring[(i + 1) % ring.len()]])
                .collect();
            for (pick, w0, w1, w2, snap) in splits {
                let i = pick % tris.len();
                let [a, b, cc] = tris[i];
                let mut q = (a * w0 + b * w1 + cc * w2) / (w0 + w1 + w2);
                match snap {
                    0 => q = (q - 0.5).round() + 0.5, // a sample centre
                    1 => q = (q * 2.0).round() / 2.0, // a half-pixel lattice point
                    _ => {}
                }
                let strictly_inside = |t: &RasterTriangle| {
                    let s = t.winding;
                    orient2d(a, b, q) == s && orient2d(b, cc, q) == s && orient2d(cc, a, q) == s
                };
                if strictly_inside(&RasterTriangle::new([a, b, cc])) {
                    tris[i] = [a, b, q];
                    tris.push([b, cc, q]);
                    tris.push([cc, a, q]);
                }
            }
            Tiling {
                rect: (x0, y0, x1, y1),
                tris,
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Each sample centre inside the rectangle is covered exactly once, and exactly those with
    /// x0 <= x < x1 and y0 <= y < y1 are (the rectangle's own top and left sides are in, its
    /// right and bottom sides out), whatever the winding of each triangle.
    #[test]
    fn a_tiling_covers_each_sample_exactly_once(t in tiling(), flip in prop::collection::vec(any::<bool>(), 64)) {
        let (x0, y0, x1, y1) = t.rect;
        let tris: Vec<RasterTriangle> = t.tris.iter().enumerate().map(|(i, v)| {
            let v = if flip[i % flip.len()] { [v[0], v[2], v[1]] } else { *v };
            RasterTriangle::new(v)
        }).collect();
        for y in 0..24 {
            for x in 0..24 {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let count = tris.iter().filter(|t| t.covers(p)).count();
                let expected = (x0 <= p.x && p.x < x1 && y0 <= p.y && p.y < y1) as usize;
                prop_assert_eq!(count, expected, "sample {} in rect {:?}", p, t.rect);
            }
        }
    }

    /// A fan of triangles around a vertex placed exactly on a sample centre: that sample is
    /// covered exactly once, and no sample twice.
    #[test]
    fn a_vertex_on_a_sample_belongs_to_exactly_one_triangle(
        steps in prop::collection::vec((0.2f64..1.0, 1.0f64..4.0, any::<bool>()), 3..12),
    ) {
        let c = DVec2::new(8.5, 8.5);
        let total: f64 = steps.iter().map(|s| s.0).sum();
        let mut angle = 0.0f64;
        let mut ring = Vec::new();
        for (da, r, snap) in &steps {
            let mut p = c + DVec2::new(angle.cos(), angle.sin()) * *r;
            if *snap {
                p = (p - 0.5).round() + 0.5;
            }
            ring.push(p);
            angle += da / total * std::f64::consts::TAU;
        }
        // Consecutive directions are less than 180 degrees apart unless one step is huge.
        prop_assume!(steps.iter().all(|s| s.0 / total < 0.45));
        let tris: Vec<RasterTriangle> = (0..ring.len())
            .map(|i| RasterTriangle::new([c, ring[i], ring[(i + 1) % ring.len()]]))
            .collect();
        // Snapping may fold a thin triangle over its neighbour; the fan is a tiling only if all
        // triangles keep one orientation.
        prop_assume!(tris.iter().all(|t| t.winding == tris[0].winding));
        prop_assert_eq!(tris.iter().filter(|t| t.covers(c)).count(), 1);
        for y in 0..18 {
            for x in 0..18 {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                prop_assert!(tris.iter().filter(|t| t.covers(p)).count() <= 1, "{}", p);
            }
        }
    }
}

/// A camera over the plane z = 0 and a grid mesh on it with jittered interior vertices.
fn grid_scene(
    eye: DVec3,
    target: DVec3,
    n: usize,
    jitter: &[(f64, f64)],
    diagonal: &[bool],
    extent: f64,
) -> String {
    let cell = 2.0 * extent / n as f64;
    let point = |i: usize, j: usize| {
        let mut p = DVec3::new(-extent + i as f64 * cell, -extent + j as f64 * cell, 0.0);
        if i > 0 && i < n && j > 0 && j < n {
            let (dx, dy) = jitter[(i * (n + 1) + j) % jitter.len()];
            p += DVec3::new(dx, dy, 0.0) * cell;
        }
        p
    };
    let mut ts = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (
                point(i, j),
                point(i + 1, j),
                point(i + 1, j + 1),
                point(i, j + 1),
            );
            if diagonal[(i * n + j) % diagonal.len()] {
                ts.extend([[a, b, c], [a, c, d]]);
            } else {
                ts.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    format!(
        "[camera]\neye = [{}, {}, {}]\ntarget = [{}, {}, {}]\nup = [0, 0, 1]\nfov_y_deg = 50\nwidth = 48\nheight = 40\nnear = 0.3\nfar = 1000\n\
         [[material]]\nname = \"m\"\nkd = 1\n[[object]]\nmaterial = \"m\"\ntriangles = {}\n",
        eye.x,
        eye.y,
        eye.z,
        target.x,
        target.y,
        target.z,
        triangles(&ts)
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// The whole pipeline (view transform, near clipping, projection, fans): a jittered grid
    /// covering everything in view covers every sample exactly once, also when it reaches
    /// behind the eye and is clipped by the near plane.
    #[test]
    fn a_world_mesh_in_view_covers_every_sample_once(
        n in 2usize..7,
        jitter in prop::collection::vec((-0.2f64..0.2, -0.2f64..0.2), 1..50),
        diagonal in prop::collection::vec(any::<bool>(), 1..50),
        low in any::<bool>(),
        spp in prop::sample::select(vec![1u32, 4, 9]),
    ) {
        // Looking down from above (mesh ahead), or low over the plane with the mesh passing
        // under and behind the eye (near clipping on many triangles) and looking down enough
        // that the mesh fills the view.
        let (eye, target) = if low {
            (DVec3::new(0.3, -0.2, 0.6), DVec3::new(0.5, 2.0, -1.2))
        } else {
            (DVec3::new(0.5, -1.0, 6.0), DVec3::new(0.0, 0.0, 0.0))
        };
        let s = scene(&grid_scene(eye, target, n, &jitter, &diagonal, 40.0));
        let counts = coverage_counts(&s, &RenderOptions { spp: Some(spp), ..Default::default() });
        for r in 0..counts.rows {
            for c in 0..counts.columns {
                prop_assert_eq!(counts.get(c, r), 1, "sample ({}, {})", c, r);
            }
        }
    }
}

fn ortho_scene(tris: &[[DVec3; 3]]) -> String {
    // 32 x 32 px, ortho height 32: one world unit per pixel, raster = (x + 16, 16 - y).
    format!(
        "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\northo_height = 32\nwidth = 32\nheight = 32\n\
         [ambient]\nintensity = [1, 1, 1]\n[[material]]\nname = \"m\"\nka = 1\n\
         [[object]]\nmaterial = \"m\"\ntriangles = {}\n",
        triangles(tris)
    )
}

/// World point of raster position (x, y) in [`ortho_scene`].
fn w(x: f64, y: f64) -> DVec3 {
    DVec3::new(x - 16.0, 16.0 - y, 0.0)
}

#[test]
fn a_triangle_between_sample_centres_draws_nothing() {
    // Raster (10.6, 10.6), (11.4, 10.6), (11.0, 11.4): inside pixel (10..12) but around no
    // centre (the nearest, (10.5, 10.5), (11.5, 10.5), (10.5, 11.5), (11.5, 11.5), are outside).
    let s = scene(&ortho_scene(&[[
        w(10.6, 10.6),
        w(11.0, 11.4),
        w(11.4, 10.6),
    ]]));
    let img = render(&s, &RenderOptions::default());
    assert!(img.pixels.iter().all(|p| p[3] == 0.0 && p[0] == 0.0));
    // Control: the same triangle grown to contain (11.5, 10.9)... centre (11.5, 11.5) is drawn.
    let s = scene(&ortho_scene(&[[
        w(10.6, 10.6),
        w(11.0, 12.4),
        w(12.4, 10.6),
    ]]));
    let img = render(&s, &RenderOptions::default());
    assert_eq!(img.get(11, 11)[3], 1.0);
    assert_eq!(img.pixels.iter().filter(|p| p[3] > 0.0).count(), 1);
}

#[test]
fn degenerate_triangles_draw_nothing() {
    // Collinear, a repeated vertex, and all three equal: zero area, no normal.
    let s = scene(&ortho_scene(&[
        [w(2.5, 2.5), w(8.5, 8.5), w(20.5, 20.5)],
        [w(2.5, 20.5), w(2.5, 20.5), w(20.5, 2.5)],
        [w(5.5, 5.5), w(5.5, 5.5), w(5.5, 5.5)],
    ]));
    let img = render(
        &s,
        &RenderOptions {
            spp: Some(16),
            ..Default::default()
        },
    );
    assert!(img.pixels.iter().all(|p| p[3] == 0.0));
}

#[test]
fn shared_edges_through_samples_follow_the_top_left_rule() {
    // Square [4.5, 12.5]^2 in raster (edges through sample centres), split along both diagonals
    // into four triangles meeting at the sample (8.5, 8.5).
    let (a, b, c, d, m) = (
        w(4.5, 4.5),
        w(12.5, 4.5),
        w(12.5, 12.5),
        w(4.5, 12.5),
        w(8.5, 8.5),
    );
    let s = scene(&ortho_scene(&[[a, m, b], [b, m, c], [c, m, d], [d, m, a]]));
    let counts = coverage_counts(&s, &RenderOptions::default());
    for y in 0..32 {
        for x in 0..32 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let inside = (4.5..12.5).contains(&px) && (4.5..12.5).contains(&py);
            assert_eq!(counts.get(x, y), inside as u32, "sample ({px}, {py})");
        }
    }
    let img = render(&s, &RenderOptions::default());
    assert_eq!(img.pixels.iter().filter(|p| p[3] == 1.0).count(), 64);
}
