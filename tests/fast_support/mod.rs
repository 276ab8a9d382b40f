//! Scene builders shared by the fast path's tests and benchmarks (`benches/fast.rs` includes this
//! file by path).
#![allow(dead_code)]

use glam::DVec3;
use phong_oracle::image_io::Image;
use phong_oracle::scene::{self, Scene, SceneFile, Shading, Triangle};
use std::path::Path;

/// Bit-for-bit equality, naming the first difference.
pub fn same_bits(a: &Image, b: &Image) -> Result<(), String> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!(
            "sizes {}x{} vs {}x{}",
            a.width, a.height, b.width, b.height
        ));
    }
    for (i, (p, q)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        for c in 0..4 {
            if p[c].to_bits() != q[c].to_bits() {
                return Err(format!(
                    "pixel ({}, {}) channel {c}: expected {}, actual {}, difference {:e}, bound 0 (bit-identical)",
                    i % a.width as usize,
                    i / a.width as usize,
                    p[c],
                    q[c],
                    (p[c] - q[c]).abs()
                ));
            }
        }
    }
    Ok(())
}

/// The instruction sets this CPU runs: the portable code always, the AVX2 build where the CPU
/// has AVX2 and FMA. For tests that hold the two to the same bits.
pub fn isas() -> Vec<phong_oracle::fast::Isa> {
    use phong_oracle::fast::Isa;
    let mut v = vec![Isa::Portable];
    if Isa::detect() == Isa::Avx2 {
        v.push(Isa::Avx2);
    }
    v
}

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
/// counter-clockwise faces (face normal (P1 - P3) x (P2 - P3) points out).
pub fn icosphere(subdiv: u32, c: DVec3, r: f64, shading: Shading) -> Vec<Triangle> {
    let (v, f) = phong_oracle::bench::scenes::icosphere(subdiv);
    f.iter()
        .map(|&[a, b, cc]| {
            // The base faces are counter-clockwise seen from outside for (a, b, c); the
            // conventions' normal (P1 - P3) x (P2 - P3) of (a, b, c) is the same orientation.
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
        &format!(
            "shading = \"{}\"",
            match shading {
                Shading::Flat => "flat",
                Shading::Gouraud => "gouraud",
                Shading::Phong => "phong",
            }
        ),
    );
    with_triangles(s, icosphere(subdiv, DVec3::ZERO, 1.0, shading))
}

// ---- exact (f64) projection, independent of the fast path -------------------------------------

use glam::DVec2;
use phong_oracle::scene::{Camera, Projection};

/// docs/conventions.md#camera-and-view-space in f64, written again here so that coverage checks do
/// not trust the code they check.
pub struct ExactCam {
    eye: DVec3,
    r: DVec3,
    u: DVec3,
    b: DVec3,
    persp: bool,
    sx: f64,
    sy: f64,
    near: f64,
    far: f64,
    pub w: f64,
    pub h: f64,
}

impl ExactCam {
    pub fn new(c: &Camera) -> ExactCam {
        let f = (c.target - c.eye).normalize();
        let r = f.cross(c.up).normalize();
        let u = r.cross(f);
        let aspect = c.width as f64 / c.height as f64;
        let (persp, sx, sy) = match c.projection {
            Projection::Perspective { fov_y_deg } => {
                let t = (fov_y_deg.to_radians() / 2.0).tan();
                (true, 1.0 / (t * aspect), 1.0 / t)
            }
            Projection::Orthographic { height } => (false, 2.0 / (height * aspect), 2.0 / height),
        };
        ExactCam {
            eye: c.eye,
            r,
            u,
            b: -f,
            persp,
            sx,
            sy,
            near: c.near,
            far: c.far,
            w: c.width as f64,
            h: c.height as f64,
        }
    }

    /// View-space position (x right, y up, -z forward).
    pub fn view(&self, p: DVec3) -> DVec3 {
        let d = p - self.eye;
        DVec3::new(d.dot(self.r), d.dot(self.u), d.dot(self.b))
    }

    fn raster(&self, v: DVec3) -> DVec2 {
        let w = if self.persp { -v.z } else { 1.0 };
        DVec2::new(
            (self.sx * v.x / w + 1.0) / 2.0 * self.w,
            (1.0 - self.sy * v.y / w) / 2.0 * self.h,
        )
    }

    /// The triangle clipped to near <= depth <= far, projected: a convex raster polygon.
    pub fn raster_polygon(&self, p: &[DVec3; 3]) -> Vec<DVec2> {
        self.clipped(p).iter().map(|&v| self.raster(v)).collect()
    }

    /// The largest view depth of the clipped triangle over its smallest (the `depth_ratio` of
    /// `tolerance::fast_bary_abs` and `tolerance::fast_phong_abs`); 1 in orthographic views,
    /// where w is 1.
    pub fn depth_ratio(&self, p: &[DVec3; 3]) -> f64 {
        if !self.persp {
            return 1.0;
        }
        let d: Vec<f64> = self.clipped(p).iter().map(|v| -v.z).collect();
        d.iter().fold(0.0f64, |a, &b| a.max(b)) / d.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    }

    /// The triangle clipped to near <= depth <= far, in view space.
    fn clipped(&self, p: &[DVec3; 3]) -> Vec<DVec3> {
        let mut poly: Vec<DVec3> = p.iter().map(|&q| self.view(q)).collect();
        for (plane, sign) in [(self.near, 1.0), (self.far, -1.0)] {
            let dist = |v: &DVec3| sign * (-v.z - plane);
            let mut out = Vec::new();
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let (da, db) = (dist(&a), dist(&b));
                if da >= 0.0 {
                    out.push(a);
                }
                if (da >= 0.0) != (db >= 0.0) {
                    out.push(a + (b - a) * (da / (da - db)));
                }
            }
            poly = out;
        }
        poly
    }

    /// Raster magnitude of a point: distance from the image centre plus the half diagonal.
    pub fn magnitude(&self, q: DVec2) -> f64 {
        let c = DVec2::new(self.w / 2.0, self.h / 2.0);
        (q - c).length() + c.length()
    }
}

fn seg_dist(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let t = if d.length_squared() > 0.0 {
        ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t - p).length()
}

/// Whether the sample `s` lies strictly inside the convex polygon, and its distance to the
/// polygon's boundary.
pub fn inside(poly: &[DVec2], s: DVec2) -> (bool, f64) {
    if poly.len() < 3 {
        return (false, f64::INFINITY);
    }
    let mut pos = true;
    let mut neg = true;
    let mut dist = f64::INFINITY;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let e = (b - a).perp_dot(s - a);
        pos &= e > 0.0;
        neg &= e < 0.0;
        dist = dist.min(seg_dist(s, a, b));
    }
    (pos || neg, dist)
}

/// The exact coverage check of docs/conventions.md#coverage-and-the-top-left-rule against `counts`
/// (one sample per pixel): every sample farther than the slack (tolerance::fast_coverage_slack_px)
/// from every edge must be covered by exactly as many triangles as exact arithmetic says; `at_most`
/// bounds every count (1 for a tiling: no double coverage anywhere, even at edges).
pub fn check_coverage(scene: &Scene, counts: &[u32], at_most: u32) -> Result<usize, String> {
    let cam = ExactCam::new(&scene.camera);
    let polys: Vec<Vec<DVec2>> = scene
        .triangles
        .iter()
        .map(|t| cam.raster_polygon(&t.p))
        .collect();
    let slack: Vec<f64> = polys
        .iter()
        .map(|p| {
            let m = p.iter().map(|&q| cam.magnitude(q)).fold(0.0, f64::max);
            phong_oracle::tolerance::fast_coverage_slack_px(m)
        })
        .collect();
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            let c = counts[y * w + x];
            if c > at_most {
                return Err(format!(
                    "pixel ({x}, {y}) covered {c} times, at most {at_most} allowed"
                ));
            }
            let s = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let mut want = 0;
            let mut ambiguous = false;
            for (p, &sl) in polys.iter().zip(&slack) {
                let (i, d) = inside(p, s);
                if d <= sl {
                    ambiguous = true;
                    break;
                }
                want += i as u32;
            }
            if ambiguous {
                continue;
            }
            checked += 1;
            if c != want {
                return Err(format!(
                    "pixel ({x}, {y}): covered {c} times, exact coverage {want}"
                ));
            }
        }
    }
    Ok(checked)
}

/// Deterministic pseudo-random numbers in [0, 1) (splitmix64), for test geometry.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A unit vector, uniform on the sphere (rejection sampling in the cube).
    pub fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0;
            if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

/// An orthographic camera looking down -Z whose raster pixel (x, y) sample centre is world
/// (x + 0.5, -(y + 0.5), 0): world x = raster x, world y = -raster y. Handy for 2D tilings.
pub fn raster_camera(w: u32, h: u32) -> String {
    format!(
        "eye = [{cx}, {cy}, 10]\ntarget = [{cx}, {cy}, 0]\nup = [0, 1, 0]\northo_height = {h}\n\
         width = {w}\nheight = {h}\nnear = 1\nfar = 100",
        cx = w as f64 / 2.0,
        cy = -(h as f64) / 2.0
    )
}

/// A world point of the raster camera at raster (x, y).
pub fn rp(x: f64, y: f64) -> DVec3 {
    DVec3::new(x, -y, 0.0)
}
