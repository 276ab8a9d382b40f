//! The seeded scene generator: case `i` of seed `s` is a function of (s, i) and the profile only
//! (a ChaCha8 stream per case, reproducible across platforms and releases of `rand_chacha`), so
//! `gen --count 10` and `gen --count 1000` share their first ten cases.
//!
//! Scenes are built to exercise what renderers get wrong: objects in front of the camera with
//! lights on both sides, shared edges (tilings, each sample covered once), triangles crossing the
//! near plane or passing behind the eye, needles, and, where the profile allows, the stability
//! suite's hard cases. With an orthographic camera and power-of-two image sides, a tiling may be
//! laid on the sample lattice itself ("exact grid"): its vertices project exactly onto sample
//! positions, so its edges pass through samples and only the top-left rule decides them.

use super::case::{Case, CaseCamera, CaseLight, CaseMaterial, CaseObject, CaseRender, V3};
use super::profile::{HardCase, LightKind, Profile, ProjectionKind, Shape};
use crate::scene::{Encoding, FlatColor, Shading, SpecularModel, Visibility};
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Probability of each hard case the profile allows, per generated scene.
const HARD_CASE_PROBABILITY: f64 = 0.25;
/// Offset magnitude of the far-from-origin hard case, world units: 10^4 moves every coordinate's
/// f32 ulp to ~1e-3, so a renderer that does not compute relative to the camera shows it.
const FAR_OFFSET: f64 = 1e4;

/// The generator's choices for one case, beside the case itself.
#[derive(Debug, Clone)]
pub struct Generated {
    pub case: Case,
    pub features: Vec<&'static str>,
}

/// The random stream of case `index` of `seed`.
fn rng(seed: u64, index: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(index);
    r
}

fn pick<T: Copy>(r: &mut ChaCha8Rng, xs: &[T]) -> T {
    xs[r.random_range(0..xs.len())]
}

fn unit(r: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let v = DVec3::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        );
        let l = v.length();
        if l > 0.1 && l <= 1.0 {
            return v / l;
        }
    }
}

/// A number rounded to `digits` decimals: generated scene files stay short and readable.
fn round(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

fn round3(v: DVec3, digits: i32) -> V3 {
    [round(v.x, digits), round(v.y, digits), round(v.z, digits)]
}

fn colour(r: &mut ChaCha8Rng, coloured: bool, lo: f64, hi: f64) -> V3 {
    if coloured {
        [0; 3].map(|_| round(r.random_range(lo..=hi), 2))
    } else {
        let g = round(r.random_range(lo..=hi), 2);
        [g; 3]
    }
}

/// Case `index` of `seed` under `profile`.
pub fn generate(profile: &Profile, seed: u64, index: u64) -> Generated {
    let mut r = rng(seed, index);
    let mut features: Vec<&'static str> = Vec::new();
    let r = &mut r;
    let mut hard: Vec<HardCase> = Vec::new();
    for &h in &profile.hard_cases {
        if r.random_bool(HARD_CASE_PROBABILITY) {
            hard.push(h);
        }
    }

    // Render settings first: the exact-grid tiling depends on the sample count.
    let spp = pick(r, &profile.samples_per_pixel);
    let projection = pick(r, &profile.projection);
    let shape_of_first = pick(r, &profile.shapes);
    let pow2 = |lo: u32, hi: u32| {
        [4u32, 8, 16, 32, 64, 128, 256]
            .into_iter()
            .filter(move |s| (lo..=hi).contains(s))
    };
    let exact_grid = projection == ProjectionKind::Orthographic
        && shape_of_first == Shape::Tiling
        && hard.is_empty()
        && pow2(profile.width[0], profile.width[1]).next().is_some()
        && pow2(profile.height[0], profile.height[1]).next().is_some()
        && matches!(spp, 1 | 4 | 9 | 16)
        && r.random_bool(0.5);
    let (width, height) = if exact_grid {
        let ws: Vec<u32> = pow2(profile.width[0], profile.width[1]).collect();
        let hs: Vec<u32> = pow2(profile.height[0], profile.height[1]).collect();
        (pick(r, &ws), pick(r, &hs))
    } else {
        (
            r.random_range(profile.width[0]..=profile.width[1]),
            r.random_range(profile.height[0]..=profile.height[1]),
        )
    };

    let camera = if exact_grid {
        features.push("exact_grid");
        // Axis-aligned orthographic view with s = 2^j pixels per world unit: raster x =
        // s x + width / 2, raster y = height / 2 - s y, exact in binary floating point.
        let s = 2f64.powi(r.random_range(2..=4));
        CaseCamera {
            eye: [0.0, 0.0, 5.0],
            target: [0.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            ortho_height: Some(height as f64 / s),
            fov_y_deg: 45.0,
            width,
            height,
            near: 0.5,
            far: 50.0,
        }
    } else {
        let mut dir = unit(r);
        if dir.y.abs() > 0.9 {
            dir.y *= 0.5;
            dir = dir.normalize();
        }
        let dist = r.random_range(3.0..5.0);
        let target = DVec3::new(
            r.random_range(-0.3..0.3),
            r.random_range(-0.3..0.3),
            r.random_range(-0.3..0.3),
        );
        let ortho = projection == ProjectionKind::Orthographic;
        CaseCamera {
            eye: round3(target + dir * dist, 3),
            target: round3(target, 3),
            up: [0.0, 1.0, 0.0],
            ortho_height: ortho.then(|| round(r.random_range(2.5..4.0), 2)),
            fov_y_deg: round(r.random_range(30.0..60.0), 1),
            width,
            height,
            near: round(r.random_range(0.1..0.5), 2),
            far: 100.0,
        }
    };
    features.push(match projection {
        ProjectionKind::Perspective => "perspective",
        ProjectionKind::Orthographic => "orthographic",
    });

    // Objects within the triangle budget.
    let n_objects = r.random_range(profile.objects[0]..=profile.objects[1]);
    let mut objects: Vec<CaseObject> = Vec::new();
    let mut materials: Vec<CaseMaterial> = Vec::new();
    let mut budget = profile.max_triangles as usize;
    for i in 0..n_objects {
        let shape = if i == 0 {
            shape_of_first
        } else {
            pick(r, &profile.shapes)
        };
        let tris = if i == 0 && exact_grid {
            exact_tiling(r, &camera, spp, budget)
        } else {
            shape_triangles(r, shape, &camera, budget)
        };
        if tris.is_empty() || tris.len() > budget {
            continue;
        }
        budget -= tris.len();
        features.push(match shape {
            Shape::Triangle => "shape_triangle",
            Shape::Tiling => "shape_tiling",
            Shape::Sphere => "shape_sphere",
            Shape::NearCrossing => "shape_near_crossing",
            Shape::Needle => "shape_needle",
        });
        let mesh = profile.meshes && tris.len() > 1 && r.random_bool(0.5);
        if mesh {
            features.push("mesh_obj");
        } else {
            features.push("inline_triangles");
        }
        let shading =
            (profile.per_object_shading && r.random_bool(0.3)).then(|| pick(r, &profile.shading));
        if shading.is_some() {
            features.push("per_object_shading");
        }
        materials.push(material(r, profile, &hard, &mut features));
        objects.push(CaseObject {
            triangles: tris,
            mesh,
            material: materials.len() - 1,
            shading,
        });
    }
    if objects.is_empty() {
        // The budget or the shapes gave nothing: one plain triangle.
        materials.push(material(r, profile, &hard, &mut features));
        objects.push(CaseObject {
            triangles: shape_triangles(r, Shape::Triangle, &camera, 1),
            mesh: false,
            material: 0,
            shading: None,
        });
    }
    if objects.len() > 1 {
        features.push("several_objects");
    }

    // Lights.
    let n_lights = r.random_range(profile.lights[0]..=profile.lights[1]);
    let mut lights = Vec::new();
    let eye = DVec3::from_array(camera.eye);
    for k in 0..n_lights {
        let kind = pick(r, &profile.light_kinds);
        let intensity = colour(r, profile.coloured, 0.3, 1.0);
        // Half the lights on the viewer's side of the scene, the others anywhere.
        let mut dir = unit(r);
        if k % 2 == 0 && dir.dot(eye) < 0.0 {
            dir = -dir;
        }
        let light = match kind {
            LightKind::Point => {
                features.push("point_light");
                let attenuation = (profile.attenuation && r.random_bool(0.4)).then(|| {
                    features.push("attenuation");
                    [
                        1.0,
                        round(r.random_range(0.0..0.3), 2),
                        round(r.random_range(0.0..0.1), 3),
                    ]
                });
                CaseLight::Point {
                    position: round3(dir * r.random_range(2.0..5.0), 2),
                    intensity,
                    attenuation,
                }
            }
            LightKind::Directional => {
                features.push("directional_light");
                CaseLight::Directional {
                    direction: round3(-dir, 3),
                    intensity,
                }
            }
        };
        lights.push(light);
    }
    if n_lights > 1 {
        features.push("several_lights");
    }
    if hard.contains(&HardCase::GrazingLight)
        && let Some(t) = objects[0].triangles.first()
    {
        features.push("hard_grazing_light");
        let p = t.map(DVec3::from_array);
        let n = (p[0] - p[2]).cross(p[1] - p[2]).normalize_or_zero();
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let tangent = (p[0] - c).normalize_or_zero();
        let side = if n.dot(eye - c) >= 0.0 { 1.0 } else { -1.0 };
        let position = c + tangent * 3.0 + n * (side * 0.02);
        lights.insert(
            0,
            CaseLight::Point {
                position: position.to_array(),
                intensity: [0.8, 0.8, 0.8],
                attenuation: None,
            },
        );
    }

    let ambient = if profile.ambient && r.random_bool(0.8) {
        features.push("ambient");
        colour(r, profile.coloured, 0.0, 0.3)
    } else {
        [0.0; 3]
    };
    let background = if profile.background && r.random_bool(0.3) {
        features.push("background");
        colour(r, true, 0.0, 0.5)
    } else {
        [0.0; 3]
    };
    let shading = pick(r, &profile.shading);
    let render = CaseRender {
        shading,
        visibility: pick(r, &profile.visibility),
        specular: pick(r, &profile.specular),
        clamp: pick(r, &profile.clamp),
        two_sided: pick(r, &profile.two_sided),
        background,
        encoding: pick(r, &profile.encoding),
        samples_per_pixel: spp,
        flat_color: pick(r, &profile.flat_color),
    };
    let used_shadings: Vec<Shading> = std::iter::once(render.shading)
        .chain(objects.iter().filter_map(|o| o.shading))
        .collect();
    for s in &used_shadings {
        features.push(match s {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        });
    }
    if used_shadings.contains(&Shading::Flat) {
        features.push(match render.flat_color {
            FlatColor::Centroid => "flat_centroid",
            FlatColor::ProvokingVertex => "flat_provoking_vertex",
        });
    }
    features.push(match render.visibility {
        Visibility::ZBuffer => "zbuffer",
        Visibility::Bsp => "bsp",
    });
    features.push(match render.specular {
        SpecularModel::Phong => "specular_phong",
        SpecularModel::Blinn => "specular_blinn",
    });
    features.push(if render.clamp { "clamp" } else { "no_clamp" });
    if render.two_sided {
        features.push("two_sided");
    }
    features.push(match render.encoding {
        Encoding::Linear => "encoding_linear",
        Encoding::Srgb => "encoding_srgb",
    });
    features.push(if spp > 1 {
        "supersampled"
    } else {
        "one_sample"
    });

    let mut case = Case {
        camera,
        ambient,
        lights,
        materials,
        objects,
        render,
    };
    if hard.contains(&HardCase::FarFromOrigin) {
        features.push("hard_far_from_origin");
        let d = unit(r) * FAR_OFFSET;
        let d = round3(d, 0);
        translate(&mut case, DVec3::from_array(d));
    }
    features.sort_unstable();
    features.dedup();
    Generated { case, features }
}

/// Moves every position of the case (eye, target, point lights, vertices) by `d`.
pub fn translate(case: &mut Case, d: DVec3) {
    let mv = |p: &mut V3| *p = (DVec3::from_array(*p) + d).to_array();
    mv(&mut case.camera.eye);
    mv(&mut case.camera.target);
    for l in &mut case.lights {
        if let CaseLight::Point { position, .. } = l {
            mv(position);
        }
    }
    for o in &mut case.objects {
        for t in &mut o.triangles {
            t.iter_mut().for_each(mv);
        }
    }
}

fn material(
    r: &mut ChaCha8Rng,
    profile: &Profile,
    hard: &[HardCase],
    features: &mut Vec<&'static str>,
) -> CaseMaterial {
    let [lo, hi] = profile.exponent;
    let n = if hard.contains(&HardCase::LargeExponent) {
        features.push("hard_large_exponent");
        round(r.random_range(300.0..3000.0), 0)
    } else {
        match r.random_range(0..4) {
            0 => lo,
            1 => round(r.random_range(lo..=hi), 0).clamp(lo, hi),
            _ => round(r.random_range(lo..=hi), 1).clamp(lo, hi),
        }
    };
    let albedo = if profile.coloured && r.random_bool(0.6) {
        features.push("coloured_albedo");
        colour(r, true, 0.2, 1.0)
    } else {
        [1.0; 3]
    };
    let specular_color = (profile.coloured && r.random_bool(0.3)).then(|| {
        features.push("specular_color");
        colour(r, true, 0.2, 1.0)
    });
    CaseMaterial {
        ka: round(r.random_range(0.0..0.6), 2),
        kd: round(r.random_range(0.2..1.0), 2),
        ks: round(r.random_range(0.0..1.0), 2),
        n,
        albedo,
        specular_color,
    }
}

/// The camera's forward, right and up unit vectors (gluLookAt's).
fn basis(c: &CaseCamera) -> (DVec3, DVec3, DVec3) {
    let eye = DVec3::from_array(c.eye);
    let f = (DVec3::from_array(c.target) - eye).normalize();
    let s = f.cross(DVec3::from_array(c.up)).normalize();
    (f, s, s.cross(f))
}

fn tri(p: [DVec3; 3]) -> [V3; 3] {
    p.map(|q| round3(q, 3))
}

fn shape_triangles(
    r: &mut ChaCha8Rng,
    shape: Shape,
    c: &CaseCamera,
    budget: usize,
) -> Vec<[V3; 3]> {
    let target = DVec3::from_array(c.target);
    let eye = DVec3::from_array(c.eye);
    let centre = target
        + DVec3::new(
            r.random_range(-0.6..0.6),
            r.random_range(-0.6..0.6),
            r.random_range(-0.6..0.6),
        );
    match shape {
        Shape::Triangle => loop {
            let p = [0; 3].map(|_| centre + unit(r) * r.random_range(0.4..1.2));
            let n = (p[0] - p[2]).cross(p[1] - p[2]);
            // A well-shaped triangle: its area against its longest side squared.
            let longest = (p[0] - p[1])
                .length()
                .max((p[1] - p[2]).length())
                .max((p[2] - p[0]).length());
            if n.length() > 0.2 * longest * longest {
                return vec![tri(p)];
            }
        },
        Shape::Needle => {
            let a = unit(r);
            let w = unit(r).cross(a).normalize_or_zero() * r.random_range(0.005..0.03);
            let len = r.random_range(0.8..1.6);
            vec![tri([
                centre - a * len / 2.0,
                centre + a * len / 2.0,
                centre + w,
            ])]
        }
        Shape::NearCrossing => {
            let (f, s, u) = basis(c);
            // One vertex nearer than the near plane (or behind the eye), two well inside.
            let d = if r.random_bool(0.5) {
                c.near * 0.5
            } else {
                -0.5
            };
            let a = eye + f * d + s * r.random_range(-0.5..0.5) + u * r.random_range(-0.5..0.5);
            let b = centre + s * 0.8;
            let cc = centre - s * 0.4 + u * 0.8;
            vec![tri([a, b, cc])]
        }
        Shape::Tiling => {
            let (nx, ny) = (r.random_range(1..=3usize), r.random_range(1..=3usize));
            if 2 * nx * ny > budget {
                return Vec::new();
            }
            let a = unit(r);
            let b = unit(r).cross(a).normalize_or_zero();
            let size = r.random_range(0.3..0.6);
            let o = centre - a * size * nx as f64 / 2.0 - b * size * ny as f64 / 2.0;
            // Jittered interior vertices keep the tiling watertight (shared by exact position).
            let mut grid = vec![vec![DVec3::ZERO; ny + 1]; nx + 1];
            for (i, col) in grid.iter_mut().enumerate() {
                for (j, g) in col.iter_mut().enumerate() {
                    let interior = i > 0 && j > 0 && i < nx && j < ny;
                    let jitter = if interior {
                        a * r.random_range(-0.1..0.1) * size + b * r.random_range(-0.1..0.1) * size
                    } else {
                        DVec3::ZERO
                    };
                    *g = DVec3::from_array(round3(
                        o + a * size * i as f64 + b * size * j as f64 + jitter,
                        3,
                    ));
                }
            }
            cells(&grid, r)
        }
        Shape::Sphere => {
            let levels = if budget >= 80 && r.random_bool(0.5) {
                1
            } else {
                0
            };
            if 20 * 4usize.pow(levels) > budget {
                return Vec::new();
            }
            let (v, f) = crate::bench::scenes::icosphere(levels);
            let rad = r.random_range(0.4..0.9);
            f.iter()
                .map(|&[i, j, k]| {
                    tri([
                        centre + v[i] * rad,
                        centre + v[j] * rad,
                        centre + v[k] * rad,
                    ])
                })
                .collect()
        }
    }
}

/// Two triangles per grid cell, split along a random diagonal, consistently wound.
fn cells(grid: &[Vec<DVec3>], r: &mut ChaCha8Rng) -> Vec<[V3; 3]> {
    let mut out = Vec::new();
    for i in 0..grid.len() - 1 {
        for j in 0..grid[0].len() - 1 {
            let (p00, p10, p01, p11) = (
                grid[i][j],
                grid[i + 1][j],
                grid[i][j + 1],
                grid[i + 1][j + 1],
            );
            let q = [p00, p10, p11, p01].map(|p| p.to_array());
            if r.random_bool(0.5) {
                out.push([q[0], q[1], q[2]]);
                out.push([q[0], q[2], q[3]]);
            } else {
                out.push([q[0], q[1], q[3]]);
                out.push([q[1], q[2], q[3]]);
            }
        }
    }
    out
}

/// A tiling laid on the sample lattice of an exact-grid camera (see the module docs): vertices
/// at sample positions, so edges pass through samples.
fn exact_tiling(r: &mut ChaCha8Rng, c: &CaseCamera, spp: u32, budget: usize) -> Vec<[V3; 3]> {
    let s = c.height as f64 / c.ortho_height.unwrap_or(1.0);
    let k = (spp as f64).sqrt().round() as u32;
    // Sample positions along an axis: (m + 0.5) / k for even k (exact for k = 2, 4), and pixel
    // centres m + 0.5 for odd k (the middle sample of a pixel).
    let step = if k.is_multiple_of(2) {
        1.0 / k as f64
    } else {
        1.0
    };
    let (w, h) = (c.width as f64, c.height as f64);
    let (nx, ny) = (r.random_range(1..=3usize), r.random_range(1..=3usize));
    if 2 * nx * ny > budget {
        return Vec::new();
    }
    let cols = ((w / step) as usize).max(2);
    let rows = ((h / step) as usize).max(2);
    let cell = r.random_range(2..=((cols.min(rows) / (nx.max(ny) + 1)).max(2)));
    let x0 = r.random_range(0..=(cols.saturating_sub(cell * nx + 1)).max(1) - 1);
    let y0 = r.random_range(0..=(rows.saturating_sub(cell * ny + 1)).max(1) - 1);
    let raster = |i: usize, j: usize| {
        let xr = ((x0 + i * cell) as f64 + 0.5) * step;
        let yr = ((y0 + j * cell) as f64 + 0.5) * step;
        // Inverse of raster x = s x + w / 2, raster y = h / 2 - s y.
        DVec3::new((xr - w / 2.0) / s, (h / 2.0 - yr) / s, 0.0)
    };
    let grid: Vec<Vec<DVec3>> = (0..=nx)
        .map(|i| (0..=ny).map(|j| raster(i, j)).collect())
        .collect();
    cells(&grid, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::profile::Profile;

    #[test]
    fn the_same_seed_and_index_give_the_same_case() {
        let p = Profile::resolve("full").unwrap();
        for i in 0..20 {
            assert_eq!(generate(&p, 7, i).case, generate(&p, 7, i).case);
        }
        assert_ne!(generate(&p, 7, 0).case, generate(&p, 8, 0).case);
        assert_ne!(generate(&p, 7, 0).case, generate(&p, 7, 1).case);
    }
}
