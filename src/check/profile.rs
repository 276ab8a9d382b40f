//! Generator profiles: which features and ranges the generated scenes may use, so that the
//! scenes match what a renderer supports (an assignment's "no BSP, no attenuation, 64 x 64").
//!
//! A profile is a small TOML file; every key is optional and an absent key allows everything the
//! scene format allows (the `full` profile is the empty file). Unknown keys and bad values are
//! errors naming the file, line and key. The shipped profiles live in `fixtures/profiles/` and are
//! built into the binary, so `--profile minimal` works anywhere; `--profile PATH.toml` reads a
//! file. `docs/check.md` lists every key.

use crate::scene::{Encoding, FlatColor, SceneError, Shading, SpecularModel, Visibility};
use serde::Deserialize;
use std::path::Path;

/// The profiles built into the binary: (name, file text).
pub const BUILTIN: [(&str, &str); 4] = [
    (
        "minimal",
        include_str!("../../fixtures/profiles/minimal.toml"),
    ),
    (
        "raster-course",
        include_str!("../../fixtures/profiles/raster-course.toml"),
    ),
    (
        "standard",
        include_str!("../../fixtures/profiles/standard.toml"),
    ),
    ("full", include_str!("../../fixtures/profiles/full.toml")),
];

/// The profile `check` and `gen` use when none is given.
pub const DEFAULT_PROFILE: &str = "standard";

/// Kinds of objects the generator draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// One triangle.
    Triangle,
    /// A grid of quads split into triangles: shared edges, each sample covered once.
    Tiling,
    /// An icosphere (20 or 80 triangles) with smooth vertex normals.
    Sphere,
    /// A large triangle that crosses the near plane.
    NearCrossing,
    /// A long thin triangle.
    Needle,
}

/// The stability suite's hard cases, each with its own small probability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HardCase {
    /// A light almost in the plane of a triangle (N.L near 0).
    GrazingLight,
    /// Specular exponents in the hundreds to thousands.
    LargeExponent,
    /// The whole scene, camera and lights translated far from the origin.
    FarFromOrigin,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightKind {
    Point,
    Directional,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionKind {
    Perspective,
    Orthographic,
}

/// A generator profile with every default applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    pub name: String,
    pub description: String,
    /// Inclusive pixel ranges.
    pub width: [u32; 2],
    pub height: [u32; 2],
    pub objects: [u32; 2],
    /// Upper bound on the scene's triangle count (spheres use 20 instead of 80 triangles, and
    /// objects are dropped, to stay within it).
    pub max_triangles: u32,
    pub shapes: Vec<Shape>,
    pub meshes: bool,
    pub lights: [u32; 2],
    pub light_kinds: Vec<LightKind>,
    pub attenuation: bool,
    pub coloured: bool,
    pub ambient: bool,
    pub background: bool,
    pub exponent: [f64; 2],
    pub shading: Vec<Shading>,
    pub per_object_shading: bool,
    pub flat_color: Vec<FlatColor>,
    pub specular: Vec<SpecularModel>,
    pub clamp: Vec<bool>,
    pub two_sided: Vec<bool>,
    pub visibility: Vec<Visibility>,
    pub projection: Vec<ProjectionKind>,
    pub encoding: Vec<Encoding>,
    pub samples_per_pixel: Vec<u32>,
    pub hard_cases: Vec<HardCase>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    description: Option<String>,
    width: Option<[u32; 2]>,
    height: Option<[u32; 2]>,
    objects: Option<[u32; 2]>,
    max_triangles: Option<u32>,
    shapes: Option<Vec<Shape>>,
    meshes: Option<bool>,
    lights: Option<[u32; 2]>,
    light_kinds: Option<Vec<LightKind>>,
    attenuation: Option<bool>,
    coloured: Option<bool>,
    ambient: Option<bool>,
    background: Option<bool>,
    exponent: Option<[f64; 2]>,
    shading: Option<Vec<String>>,
    per_object_shading: Option<bool>,
    flat_color: Option<Vec<String>>,
    specular: Option<Vec<String>>,
    clamp: Option<Vec<bool>>,
    two_sided: Option<Vec<bool>>,
    visibility: Option<Vec<String>>,
    projection: Option<Vec<ProjectionKind>>,
    encoding: Option<Vec<String>>,
    samples_per_pixel: Option<Vec<u32>>,
    hard_cases: Option<Vec<HardCase>>,
}

fn words<T: Copy>(
    path: &Path,
    key: &str,
    given: Option<Vec<String>>,
    options: &[(&str, T)],
) -> Result<Vec<T>, SceneError> {
    let Some(given) = given else {
        return Ok(options.iter().map(|o| o.1).collect());
    };
    let mut out = Vec::new();
    for w in given {
        match options.iter().find(|o| o.0 == w) {
            Some(o) => out.push(o.1),
            None => {
                let names: Vec<&str> = options.iter().map(|o| o.0).collect();
                return Err(SceneError::new(
                    path,
                    None,
                    Some(key),
                    format!("unknown value \"{w}\" (expected one of {names:?})"),
                ));
            }
        }
    }
    Ok(out)
}

impl Profile {
    /// A shipped profile by name, or a profile file by path.
    pub fn resolve(name_or_path: &str) -> Result<Profile, SceneError> {
        if let Some((name, text)) = BUILTIN.iter().find(|b| b.0 == name_or_path) {
            return Profile::parse(text, Path::new(&format!("{name}.toml")), name);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            let names: Vec<&str> = BUILTIN.iter().map(|b| b.0).collect();
            return Err(SceneError::new(
                path,
                None,
                None,
                format!("no such profile file, and not a built-in profile (one of {names:?})"),
            ));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::new(path, None, None, format!("cannot read profile: {e}")))?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Profile::parse(&text, path, &name)
    }

    /// Parses profile text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path, name: &str) -> Result<Profile, SceneError> {
        let raw: RawProfile =
            toml::from_str(text).map_err(|e| SceneError::from_toml(&e, text, path))?;
        let bad = |key: &str, msg: &str| SceneError::new(path, None, Some(key), msg);
        let range =
            |key: &str, r: Option<[u32; 2]>, all: [u32; 2]| -> Result<[u32; 2], SceneError> {
                let r = r.unwrap_or(all);
                if r[0] > r[1] || r[0] < all[0] || r[1] > all[1] {
                    return Err(bad(
                        key,
                        &format!("must be [lo, hi] with {} <= lo <= hi <= {}", all[0], all[1]),
                    ));
                }
                Ok(r)
            };
        let width = range("width", raw.width, [4, 256])?;
        let height = range("height", raw.height, [4, 256])?;
        let objects = range("objects", raw.objects, [1, 8])?;
        let lights = range("lights", raw.lights, [0, 4])?;
        let exponent = raw.exponent.unwrap_or([0.0, 200.0]);
        if !(exponent[0] >= 0.0 && exponent[0] <= exponent[1] && exponent[1] <= 1e4) {
            return Err(bad(
                "exponent",
                "must be [lo, hi] with 0 <= lo <= hi <= 10000",
            ));
        }
        let shading = words(
            path,
            "shading",
            raw.shading,
            &[
                ("flat", Shading::Flat),
                ("gouraud", Shading::Gouraud),
                ("phong", Shading::Phong),
            ],
        )?;
        let flat_color = words(
            path,
            "flat_color",
            raw.flat_color,
            &[
                ("centroid", FlatColor::Centroid),
                ("provoking_vertex", FlatColor::ProvokingVertex),
            ],
        )?;
        let specular = words(
            path,
            "specular",
            raw.specular,
            &[
                ("phong", SpecularModel::Phong),
                ("blinn", SpecularModel::Blinn),
            ],
        )?;
        let visibility = words(
            path,
            "visibility",
            raw.visibility,
            &[("zbuffer", Visibility::ZBuffer), ("bsp", Visibility::Bsp)],
        )?;
        let encoding = words(
            path,
            "encoding",
            raw.encoding,
            &[("linear", Encoding::Linear), ("srgb", Encoding::Srgb)],
        )?;
        let samples_per_pixel = raw.samples_per_pixel.unwrap_or(vec![1, 4, 9, 16]);
        if let Some(s) = samples_per_pixel
            .iter()
            .find(|&&s| crate::reference::render::grid_side(s).is_none())
        {
            return Err(bad(
                "samples_per_pixel",
                &format!("{s} is not a square number k*k from 1 to 256"),
            ));
        }
        let p = Profile {
            name: name.to_string(),
            description: raw.description.unwrap_or_default(),
            width,
            height,
            objects,
            max_triangles: raw.max_triangles.unwrap_or(64).max(1),
            shapes: raw.shapes.unwrap_or(vec![
                Shape::Triangle,
                Shape::Tiling,
                Shape::Sphere,
                Shape::NearCrossing,
                Shape::Needle,
            ]),
            meshes: raw.meshes.unwrap_or(true),
            lights,
            light_kinds: raw
                .light_kinds
                .unwrap_or(vec![LightKind::Point, LightKind::Directional]),
            attenuation: raw.attenuation.unwrap_or(true),
            coloured: raw.coloured.unwrap_or(true),
            ambient: raw.ambient.unwrap_or(true),
            background: raw.background.unwrap_or(true),
            exponent,
            shading,
            per_object_shading: raw.per_object_shading.unwrap_or(true),
            flat_color,
            specular,
            clamp: raw.clamp.unwrap_or(vec![true, false]),
            two_sided: raw.two_sided.unwrap_or(vec![false, true]),
            visibility,
            projection: raw.projection.unwrap_or(vec![
                ProjectionKind::Perspective,
                ProjectionKind::Orthographic,
            ]),
            encoding,
            samples_per_pixel,
            hard_cases: raw.hard_cases.unwrap_or(vec![
                HardCase::GrazingLight,
                HardCase::LargeExponent,
                HardCase::FarFromOrigin,
            ]),
        };
        for (key, empty) in [
            ("shapes", p.shapes.is_empty()),
            ("light_kinds", p.light_kinds.is_empty() && p.lights[1] > 0),
            ("shading", p.shading.is_empty()),
            ("flat_color", p.flat_color.is_empty()),
            ("specular", p.specular.is_empty()),
            ("clamp", p.clamp.is_empty()),
            ("two_sided", p.two_sided.is_empty()),
            ("visibility", p.visibility.is_empty()),
            ("projection", p.projection.is_empty()),
            ("encoding", p.encoding.is_empty()),
            ("samples_per_pixel", p.samples_per_pixel.is_empty()),
        ] {
            if empty {
                return Err(bad(key, "must allow at least one value"));
            }
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_profile_parses() {
        for (name, _) in BUILTIN {
            let p = Profile::resolve(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(p.name, name);
        }
        assert!(BUILTIN.iter().any(|b| b.0 == DEFAULT_PROFILE));
    }

    #[test]
    fn bad_profiles_name_the_key() {
        let p = Path::new("p.toml");
        let e = Profile::parse("shading = [\"toon\"]", p, "p").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("shading"));
        let e = Profile::parse("width = [64, 8]", p, "p").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("width"));
        let e = Profile::parse("colour = true", p, "p").unwrap_err();
        assert_eq!(e.line, Some(1));
        let e = Profile::parse("samples_per_pixel = [2]", p, "p").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("samples_per_pixel"));
    }
}
