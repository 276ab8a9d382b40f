//! Shared by `xr_mitsuba` and `xr_pyrender`: the committed cross-renderer fixtures
//! (`fixtures/mitsuba/`, `fixtures/pyrender/`, scenes `fixtures/scenes/xr_*.toml`), the
//! deliberate perturbations of the reference that each comparison must reject, geometry of the
//! projected triangle edges, agreement figures, and failure evidence under `tests/output/`.
//!
//! Nothing here renders differently from the library: the reference images come from
//! `phong_oracle::reference::render` and `sample_hits`, the verdicts from `phong_oracle::compare`.
#![allow(dead_code)]

use glam::{DVec2, DVec3};
use phong_oracle::compare::{self, DiffOptions};
use phong_oracle::image_io::{self, Image};
use phong_oracle::reference::camera::ViewCamera;
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::{Encoding, Light, Projection, Scene, SpecularModel, load_scene};
use std::fmt::Write as _;
use std::path::PathBuf;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `fixtures/scenes/NAME.toml`, validated.
pub fn scene(name: &str) -> Scene {
    let path = root().join("fixtures/scenes").join(format!("{name}.toml"));
    load_scene(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Reads a fixture image (EXR linear, PNG linear codes), panicking with the file's error.
pub fn read(rel: &str) -> Image {
    image_io::read(&root().join(rel), Encoding::Linear).unwrap_or_else(|e| panic!("{e}"))
}

/// A Mitsuba fixture: `NAME.exr` (mean, A = covered fraction), `NAME.var.exr` (variance of the
/// mean per channel, already divided by spp: the manifest says so), `NAME.shadowmask.png`
/// (255 = a pixel Mitsuba's shadow rays darken, left out).
pub struct Mitsuba {
    pub mean: Image,
    pub variance: Image,
    /// true = left out of every comparison.
    pub shadowed: Vec<bool>,
    pub spp: u64,
}

pub fn mitsuba(name: &str) -> Mitsuba {
    let mean = read(&format!("fixtures/mitsuba/{name}.exr"));
    let variance = read(&format!("fixtures/mitsuba/{name}.var.exr"));
    let mask = read(&format!("fixtures/mitsuba/{name}.shadowmask.png"));
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join(format!("fixtures/mitsuba/{name}.json")))
            .unwrap_or_else(|e| panic!("fixtures/mitsuba/{name}.json: {e}")),
    )
    .unwrap_or_else(|e| panic!("fixtures/mitsuba/{name}.json: {e}"));
    let channels = manifest["channels"].as_str().unwrap_or_default();
    assert!(
        channels.contains("variance of the mean"),
        "fixtures/mitsuba/{name}.json: the variance image is not the variance of the mean \
         ({channels:?}); the test would need variance_spp"
    );
    let spp = manifest["spp"].as_u64().expect("manifest spp");
    assert_eq!((mean.width, mean.height), (variance.width, variance.height));
    assert_eq!((mean.width, mean.height), (mask.width, mask.height));
    Mitsuba {
        shadowed: mask.pixels.iter().map(|p| p[0] >= 0.5).collect(),
        mean,
        variance,
        spp,
    }
}

/// A pyrender fixture: colour (A = 1 covered, 0 background; one sample at each pixel centre)
/// and view depth (0 on the background).
pub struct Pyrender {
    pub colour: Image,
    pub depth: Image,
}

/// `fixtures/pyrender/FILE.exr` and `FILE.depth.exr`, FILE = scene or scene.mode.
pub fn pyrender(file: &str) -> Pyrender {
    Pyrender {
        colour: read(&format!("fixtures/pyrender/{file}.exr")),
        depth: read(&format!("fixtures/pyrender/{file}.depth.exr")),
    }
}

/// The deliberate mistakes every comparison must reject.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Perturbation {
    /// The vertical field of view 2 degrees wider.
    FovPlus2,
    /// The image upside down (`Deviation::YFlipped`).
    YFlip,
    /// The other specular model (`BlinnInsteadOfPhong` / `PhongInsteadOfBlinn`).
    OtherSpecular,
    /// Every point light's `attenuation` removed (factor 1).
    NoAttenuation,
}

impl Perturbation {
    pub const ALL: [Perturbation; 4] = [
        Perturbation::FovPlus2,
        Perturbation::YFlip,
        Perturbation::OtherSpecular,
        Perturbation::NoAttenuation,
    ];

    /// The perturbed scene and the deviations to render it with.
    pub fn apply(self, scene: &Scene) -> (Scene, Deviations) {
        let mut s = scene.clone();
        let mut dev = Deviations::default();
        match self {
            Perturbation::FovPlus2 => {
                let Projection::Perspective { fov_y_deg } = s.camera.projection else {
                    panic!("the fixtures are perspective");
                };
                s.camera.projection = Projection::Perspective {
                    fov_y_deg: fov_y_deg + 2.0,
                };
            }
            Perturbation::YFlip => dev = dev.with(Deviation::YFlipped),
            Perturbation::OtherSpecular => {
                dev = dev.with(match s.render.specular {
                    SpecularModel::Phong => Deviation::BlinnInsteadOfPhong,
                    SpecularModel::Blinn => Deviation::PhongInsteadOfBlinn,
                })
            }
            Perturbation::NoAttenuation => {
                for l in &mut s.lights {
                    if let Light::Point { attenuation, .. } = l {
                        *attenuation = None;
                    }
                }
            }
        }
        (s, dev)
    }

    /// Why this perturbation cannot change `scene`'s image, if it cannot (then the test
    /// checks that the perturbed render is indeed identical instead).
    pub fn not_applicable(self, scene: &Scene) -> Option<&'static str> {
        match self {
            Perturbation::OtherSpecular if scene.materials.iter().all(|m| m.ks == DVec3::ZERO) => {
                Some("no material has a specular term (ks = 0)")
            }
            _ => None,
        }
    }
}

/// The raster-space triangles of the scene (perspective projection of every vertex; the
/// fixtures keep all geometry between near and far, which this checks).
pub fn raster_triangles(scene: &Scene) -> Vec<[DVec2; 3]> {
    let cam = ViewCamera::new(&scene.camera);
    scene
        .triangles
        .iter()
        .map(|t| {
            t.p.map(|p| {
                let v = cam.to_view(p);
                assert!(
                    -v.z > cam.near && -v.z < cam.far,
                    "{}: a vertex at view depth {} is clipped; edge distances assume none is",
                    scene.path.display(),
                    -v.z
                );
                cam.to_raster(v)
            })
        })
        .collect()
}

/// Distance from `p` to the segment a-b.
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).length()
}

/// For every pixel: is its centre within `dist` pixels of some projected triangle edge
/// (silhouettes and internal edges alike)?
pub fn near_edge(scene: &Scene, dist: f64) -> Vec<bool> {
    let (w, h) = (scene.camera.width as i64, scene.camera.height as i64);
    let mut near = vec![false; (w * h) as usize];
    for t in raster_triangles(scene) {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let lo = a.min(b) - DVec2::splat(dist + 1.0);
            let hi = a.max(b) + DVec2::splat(dist + 1.0);
            let x0 = (lo.x.floor() as i64).max(0);
            let x1 = (hi.x.ceil() as i64).min(w - 1);
            let y0 = (lo.y.floor() as i64).max(0);
            let y1 = (hi.y.ceil() as i64).min(h - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    if segment_distance(c, a, b) <= dist {
                        near[(y * w + x) as usize] = true;
                    }
                }
            }
        }
    }
    near
}

/// A mask image (white = compare) from a per-pixel predicate.
pub fn mask_image(width: u32, height: u32, keep: &[bool]) -> Image {
    let mut m = Image::new(width, height, [0.0, 0.0, 0.0, 1.0]);
    for (p, &k) in m.pixels.iter_mut().zip(keep) {
        if k {
            *p = [1.0; 4];
        }
    }
    m
}

/// Agreement figures of a set of per-pixel errors (largest channel), linear.
#[derive(Debug, Clone, Copy, Default)]
pub struct Figures {
    pub pixels: usize,
    pub mean: f64,
    pub p99: f64,
    pub max: f64,
}

impl Figures {
    pub fn of(mut errors: Vec<f64>) -> Figures {
        if errors.is_empty() {
            return Figures::default();
        }
        errors.sort_by(f64::total_cmp);
        let n = errors.len();
        let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
        Figures {
            pixels: n,
            mean: errors.iter().sum::<f64>() / n as f64,
            p99: errors[rank - 1],
            max: errors[n - 1],
        }
    }
}

impl std::fmt::Display for Figures {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "n={:5} mean {:.2e} p99 {:.2e} max {:.2e}",
            self.pixels, self.mean, self.p99, self.max
        )
    }
}

/// Writes ours, theirs and the heat map of the difference under `tests/output/xr/` and
/// returns a line naming the files (for a failure message).
pub fn evidence(tag: &str, ours: &Image, theirs: &Image, opts: &DiffOptions) -> String {
    let dir = root().join("tests/output/xr");
    let _ = std::fs::create_dir_all(&dir);
    let ours_p = dir.join(format!("{tag}.ours.exr"));
    let theirs_p = dir.join(format!("{tag}.theirs.exr"));
    let heat_p = dir.join(format!("{tag}.diff.png"));
    let mut s = String::new();
    let mut opts = opts.clone();
    opts.variance = None;
    opts.edge_tolerance = 0;
    let results = [
        image_io::write(&ours_p, ours, Encoding::Linear).map_err(|e| e.to_string()),
        image_io::write(&theirs_p, theirs, Encoding::Linear).map_err(|e| e.to_string()),
        compare::write_heatmap(&heat_p, ours, theirs, &opts, None)
            .map(|_| ())
            .map_err(|e| e.to_string()),
    ];
    for (p, r) in [&ours_p, &theirs_p, &heat_p].iter().zip(results) {
        match r {
            Ok(()) => {
                let _ = write!(s, "\n  wrote {}", p.display());
            }
            Err(e) => {
                let _ = write!(s, "\n  could not write {}: {e}", p.display());
            }
        }
    }
    s
}
