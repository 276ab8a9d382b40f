//! Scenes: the file format of SPEC section 1, OBJ/MTL meshes, and validation.
//!
//! A [`Scene`] is validated on construction: every number is finite, every reference resolves,
//! every direction that must be a direction is non-zero. Both renderers read the same `Scene`
//! and compute independently from it ("share types, not algorithms").

pub mod effects;
mod error;
pub mod export;
mod file;
mod load;
mod obj;

pub use effects::Effects;
pub use error::SceneError;
pub use load::{load, load_scene, load_segments, parse_str};

use glam::{DVec2, DVec3};
use std::path::PathBuf;

/// Largest accepted image side, in pixels. Larger requests are an input error rather than an
/// out-of-memory abort: 16384^2 RGBA f64 pixels are already 8 GiB.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// Largest accepted pixel count (width x height): 64 Mpixel, 2 GiB of RGBA f64.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 26;
/// Largest accepted `samples_per_pixel` (a 16 x 16 grid).
pub const MAX_SAMPLES_PER_PIXEL: u32 = 256;

/// What a scene file holds: a 3D scene, or the 2D segments of a BSP exercise (SPEC section 6).
#[derive(Debug, Clone)]
pub enum SceneFile {
    Scene(Box<Scene>),
    Segments(SegmentScene),
}

/// A validated 3D scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file it came from (meshes are resolved relative to it).
    pub path: PathBuf,
    pub camera: Camera,
    /// Ambient intensity Ia per channel.
    pub ambient: DVec3,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    /// Every triangle of every object, in draw order (objects in file order, triangles in file
    /// order): the order that breaks z-buffer ties and names BSP polygons.
    pub triangles: Vec<Triangle>,
    pub render: RenderSettings,
}

/// `look_at(eye, target, up)` with a perspective or orthographic projection (SPEC section 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    pub projection: Projection,
    pub width: u32,
    pub height: u32,
    /// View-space distance of the near clipping plane (> 0).
    pub near: f64,
    /// View-space distance of the far clipping plane (> near).
    pub far: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Full vertical field of view in degrees, in (0, 180).
    Perspective { fov_y_deg: f64 },
    /// Height of the view volume in world units (> 0).
    Orthographic { height: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    Point {
        position: DVec3,
        /// Ii per channel.
        intensity: DVec3,
        /// `[kc, kl, kq]`: factor 1 / (kc + kl d + kq d^2); `None` = factor 1.
        attenuation: Option<[f64; 3]>,
    },
    Directional {
        /// Unit vector: the way the light travels (L = -direction).
        direction: DVec3,
        intensity: DVec3,
    },
}

impl Light {
    pub fn intensity(&self) -> DVec3 {
        match *self {
            Light::Point { intensity, .. } | Light::Directional { intensity, .. } => intensity,
        }
    }
}

/// Per-channel Phong coefficients (the MTL form; the scalar form is sugar for it).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    /// Ka = ka * albedo.
    pub ka: DVec3,
    /// Kd = kd * albedo.
    pub kd: DVec3,
    /// Ks = ks * specular_color (albedo when no specular colour is given).
    pub ks: DVec3,
    /// Specular exponent n >= 0.
    pub n: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shading {
    Flat,
    Gouraud,
    Phong,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Visibility {
    ZBuffer,
    Bsp,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SpecularModel {
    /// max(0, R.V)^n, the tutorial's.
    Phong,
    /// max(0, N.H)^n, OpenGL's and MTL's.
    Blinn,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// round(255 v).
    Linear,
    /// The IEC 61966-2-1 curve, then round(255 v).
    Srgb,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlatColor {
    /// Illumination at the centroid with the face normal (the tutorial).
    Centroid,
    /// OpenGL's GL_FLAT: the colour at the last vertex with its vertex normal.
    ProvokingVertex,
}

/// The `[render]` table with its defaults applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    pub shading: Shading,
    pub visibility: Visibility,
    pub specular: SpecularModel,
    pub clamp: bool,
    pub two_sided: bool,
    pub background: DVec3,
    pub encoding: Encoding,
    /// A square number k*k.
    pub samples_per_pixel: u32,
    pub flat_color: FlatColor,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            shading: Shading::Phong,
            visibility: Visibility::ZBuffer,
            specular: SpecularModel::Phong,
            clamp: true,
            two_sided: false,
            background: DVec3::ZERO,
            encoding: Encoding::Linear,
            samples_per_pixel: 1,
            flat_color: FlatColor::Centroid,
        }
    }
}

/// One `[[object]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Index in file order.
    pub index: usize,
    /// The mesh file, for OBJ objects.
    pub mesh: Option<PathBuf>,
    /// The `shading` override, if any (else `[render].shading`).
    pub shading: Option<Shading>,
    /// Line of the `[[object]]` table in the scene file.
    pub line: usize,
    /// Range of this object's triangles in [`Scene::triangles`].
    pub triangles: std::ops::Range<usize>,
}

/// A triangle ready to shade: world positions, unit vertex normals, material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    pub p: [DVec3; 3],
    /// Unit vertex normals (OBJ `vn`, or area-weighted sums of the faces sharing the vertex).
    /// Zero where no normal can be had (then shading falls back to the face normal).
    pub n: [DVec3; 3],
    pub material: usize,
    pub object: usize,
    /// The shading mode in force for this triangle (object override or `[render].shading`).
    pub shading: Shading,
    /// Whether `n` came from the file (OBJ `vn`) rather than from face cross products.
    pub normals_from_file: bool,
}

impl Triangle {
    /// (P1 - P3) x (P2 - P3): twice the area, pointing to the front (SPEC section 5).
    pub fn cross(&self) -> DVec3 {
        (self.p[0] - self.p[2]).cross(self.p[1] - self.p[2])
    }

    /// The unit face normal, or `None` for a triangle of zero area.
    pub fn face_normal(&self) -> Option<DVec3> {
        self.cross().try_normalize()
    }
}

/// A 2D BSP exercise: named segments in list order (SPEC section 6).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentScene {
    pub path: PathBuf,
    pub segments: Vec<Segment>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub name: String,
    pub a: DVec2,
    pub b: DVec2,
    /// Line of the `[[segment]]` table.
    pub line: usize,
}

impl Segment {
    /// The (unnormalised) front normal (-(b-a).y, (b-a).x): the left of a -> b.
    pub fn normal(&self) -> DVec2 {
        let d = self.b - self.a;
        DVec2::new(-d.y, d.x)
    }
}

impl Scene {
    /// The diagonal of the bounding box of every vertex, the eye and the point lights: the
    /// length that scene-relative tolerances refer to (never zero).
    pub fn extent(&self) -> f64 {
        let mut lo = self.camera.eye;
        let mut hi = self.camera.eye;
        for t in &self.triangles {
            for p in t.p {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        for l in &self.lights {
            if let Light::Point { position, .. } = l {
                lo = lo.min(*position);
                hi = hi.max(*position);
            }
        }
        (hi - lo).length().max(f64::MIN_POSITIVE)
    }
}
