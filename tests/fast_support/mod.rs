//! Scene builders shared by the fast path's tests and benchmarks (`benches/fast.rs` includes this
//! file by path).
#![allow(dead_code)]

use glam::DVec3;
use phong_oracle::scene::{self, Scene, SceneFile, Shading, Triangle};
use std::path::Path;

/// Parses scene text (panics with the error: test input is ours).
pub fn scene(text: &str) -> Scene {
    match scene::parse_str(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}")) {
        SceneFile::Scene(s) => *s,
        SceneFile::Segments(_) => panic!("not a 3D scene"),
    }
}

/// A camera, one white point light and one material, with no objects (tests add triangles).
pub fn base(camera: &str, material: &str, render: &str) -> Scene {
    scene(&format!(
        "[camera]\n{camera}\n[ambient]\nintensity = [0.1, 0.1, 0.1]\n\
         [[light]]\nkind = \"point\"\nposition = [2, 3, 4]\nintensity = [0.8, 0.8, 0.8]\n\
         [[material]]\nname = \"m\"\n{material}\n[render]\n{render}\n\
         [[object]]\ntriangles = [[[0, 0, -100], [0, 0, -100], [0, 0, -100]]]\nmaterial = \"m\"\n"
    ))
}

/// A triangle with face normals as vertex normals (flat normals), material 0.
pub fn tri(p: [DVec3; 3], shading: Shading) -> Triangle {
    let n = (p[0] - p[2]).cross(p[1] - p[2]).normalize_or_zero();
    Triangle {
        p,
        n: [n; 3],
        material: 0,
        object: 0,
        shading,
        normals_from_file: false,
    }
}

/// Replaces the scene's triangles (all in object 0).
pub fn with_triangles(mut s: Scene, tris: Vec<Triangle>) -> Scene {
    s.objects[0].triangles = 0..tris.len();
    s.triangles = tris;
    s
}

/// An icosphere of radius `r` at `c`: 20 * 4^subdiv triangles, smooth unit normals, outward
/// counter-clockwise faces (SPEC face normal (P1 - P3) x (P2 - P3) points out).
pub fn icosphere(subdiv: u32, c: DVec3, r: f64, shading: Shading) -> Vec<Triangle> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        [-1.0, t, 0.0], [1.0, t, 0.0], [-1.0, -t, 0.0], [1.0, -t, 0.0],
        [0.0, -1.0, t], [0.0, 1.0, t], [0.0, -1.0, -t], [0.0, 1.0, -t],
        [t, 0.0, -1.0], [t, 0.0, 1.0], [-t, 0.0, -1.0], [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|a| DVec3::from_array(*a).normalize())
    .collect();
    let mut f: Vec<[usize; 3]> = vec![
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ];
    for _ in 0..subdiv {
        let mut mid = std::collections::HashMap::new();
        let mut m = |a: usize, b: usize, v: &mut Vec<DVec3>| -> usize {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a] + v[b]) / 2.0).normalize());
                v.len() - 1
            })
        };
        let mut g = Vec::with_capacity(f.len() * 4);
        for [a, b, c] in f {
            let ab = m(a, b, &mut v);
            let bc = m(b, c, &mut v);
            let ca = m(c, a, &mut v);
            g.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = g;
    }
    f.iter()
        .map(|&[a, b, cc]| {
            // The base faces are counter-clockwise seen from outside for (a, b, c); SPEC's
            // normal (P1 - P3) x (P2 - P3) of (a, b, c) is the same orientation.
            let p = [c + v[a] * r, c + v[b] * r, c + v[cc] * r];
            Triangle {
                p,
                n: [v[a], v[b], v[cc]],
                material: 0,
                object: 0,
                shading,
                normals_from_file: false,
            }
        })
        .collect()
}

/// The benchmark scene: an icosphere of `subdiv` (5 -> 20,480; 6 -> 81,920 triangles) filling
/// most of a `size` x `size` image, Phong material, one point light.
pub fn sphere_scene(subdiv: u32, size: u32, shading: Shading) -> Scene {
    let s = base(
        &format!(
            "eye = [0, 0, 3]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 45\n\
             width = {size}\nheight = {size}\nnear = 0.1\nfar = 100"
        ),
        "ka = 0.3\nkd = 0.7\nks = 0.5\nn = 32\nalbedo = [1, 0.5, 0.25]",
        &format!("shading = \"{}\"", match shading {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        }),
    );
    with_triangles(s, icosphere(subdiv, DVec3::ZERO, 1.0, shading))
}
