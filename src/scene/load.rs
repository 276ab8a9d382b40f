//! Validation: from the raw TOML structures to a [`Scene`] or [`SegmentScene`], with every
//! error naming file, line and field.
//!
//! Defaults where SPEC section 1 leaves a key optional (documented in README "Scene files"):
//! `near = 0.1`, `far = 1000` (the SPEC example's values); no `[ambient]` = zero ambient; material
//! coefficients absent = 0, `n` absent = 1, `albedo` absent = white, `specular_color` absent =
//! albedo; `[render]` keys as [`RenderSettings::default`].

use super::error::LineIndex;
use super::file::{RawCamera, RawFile, RawLight, RawMaterial, RawObject, RawRender, S};
use super::obj::load_obj;
use super::*;
use glam::DVec3;
use std::collections::HashMap;
use std::path::Path;

/// Reads and validates a scene file of either kind.
pub fn load(path: &Path) -> Result<SceneFile, SceneError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError::new(path, None, None, format!("cannot read scene file: {e}")))?;
    parse_str(&text, path)
}

/// Reads a 3D scene; a 2D segment file is an error.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    match load(path)? {
        SceneFile::Scene(s) => Ok(*s),
        SceneFile::Segments(_) => Err(SceneError::new(
            path,
            None,
            Some("camera"),
            "this is a 2D segment file (no [camera]); this command needs a 3D scene",
        )),
    }
}

/// Reads a 2D segment file; a 3D scene is an error.
pub fn load_segments(path: &Path) -> Result<SegmentScene, SceneError> {
    match load(path)? {
        SceneFile::Segments(s) => Ok(s),
        SceneFile::Scene(_) => Err(SceneError::new(
            path,
            None,
            Some("segment"),
            "expected a 2D segment file",
        )),
    }
}

/// Parses scene text; `path` names the file in errors and anchors relative mesh paths.
pub fn parse_str(text: &str, path: &Path) -> Result<SceneFile, SceneError> {
    let cx = Cx {
        path,
        lines: LineIndex::new(text),
    };
    let raw: RawFile = toml::from_str(text).map_err(|e| SceneError::from_toml(&e, text, path))?;
    if !raw.segment.is_empty() {
        return cx.segments(raw).map(SceneFile::Segments);
    }
    cx.scene(raw).map(|s| SceneFile::Scene(Box::new(s)))
}

struct Cx<'a> {
    path: &'a Path,
    lines: LineIndex,
}

type R<T> = Result<T, SceneError>;

impl Cx<'_> {
    fn err<T>(&self, at: std::ops::Range<usize>, field: &str, msg: impl Into<String>) -> R<T> {
        Err(SceneError::new(
            self.path,
            Some(self.lines.line(at.start)),
            Some(field),
            msg,
        ))
    }

    fn line_of<T>(&self, s: &S<T>) -> usize {
        self.lines.line(s.span().start)
    }

    fn num(&self, v: &S<f64>, field: &str) -> R<f64> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return self.err(v.span(), field, format!("{x} is not a finite number"));
        }
        Ok(x)
    }

    fn nonneg(&self, v: &S<f64>, field: &str) -> R<f64> {
        let x = self.num(v, field)?;
        if x < 0.0 {
            return self.err(v.span(), field, format!("must be >= 0, got {x}"));
        }
        Ok(x)
    }

    fn vec3(&self, v: &S<[f64; 3]>, field: &str) -> R<DVec3> {
        if let Some(x) = v.get_ref().iter().find(|x| !x.is_finite()) {
            return self.err(v.span(), field, format!("{x} is not a finite number"));
        }
        Ok(DVec3::from_array(*v.get_ref()))
    }

    fn color(&self, v: &S<[f64; 3]>, field: &str) -> R<DVec3> {
        let c = self.vec3(v, field)?;
        if c.min_element() < 0.0 {
            return self.err(
                v.span(),
                field,
                format!("components must be >= 0, got {:?}", v.get_ref()),
            );
        }
        Ok(c)
    }

    fn word<T: Copy>(&self, v: &S<String>, field: &str, options: &[(&str, T)]) -> R<T> {
        match options.iter().find(|(name, _)| name == v.get_ref()) {
            Some((_, t)) => Ok(*t),
            None => {
                let names: Vec<String> = options.iter().map(|(n, _)| format!("\"{n}\"")).collect();
                self.err(
                    v.span(),
                    field,
                    format!("\"{}\" is not one of {}", v.get_ref(), names.join(", ")),
                )
            }
        }
    }

    fn scene(&self, raw: RawFile) -> R<Scene> {
        let Some(camera) = &raw.camera else {
            return Err(SceneError::new(
                self.path,
                None,
                Some("camera"),
                "missing [camera] table (a 2D BSP exercise has [[segment]] tables instead)",
            ));
        };
        let camera = self.camera(camera)?;
        let ambient = match &raw.ambient {
            Some(a) => self.color(&a.get_ref().intensity, "ambient.intensity")?,
            None => DVec3::ZERO,
        };
        let lights = raw
            .light
            .iter()
            .enumerate()
            .map(|(i, l)| self.light(l, i))
            .collect::<R<Vec<_>>>()?;
        let mut materials = Vec::new();
        let mut by_name = HashMap::new();
        for (i, m) in raw.material.iter().enumerate() {
            let mat = self.material(m.get_ref(), i)?;
            if by_name.insert(mat.name.clone(), i).is_some() {
                let f = format!("material[{i}].name");
                return self.err(
                    m.get_ref().name.span(),
                    &f,
                    format!("material \"{}\" is defined twice", mat.name),
                );
            }
            materials.push(mat);
        }
        let render = match &raw.render {
            Some(r) => self.render(r.get_ref())?,
            None => RenderSettings::default(),
        };
        let mut objects = Vec::new();
        let mut triangles = Vec::new();
        for (i, o) in raw.object.iter().enumerate() {
            let line = self.line_of(o);
            let obj = self.object(
                o.get_ref(),
                i,
                line,
                &by_name,
                &mut materials,
                &mut triangles,
                &render,
            )?;
            objects.push(obj);
        }
        if raw.segment.is_empty()
            && raw.object.is_empty()
            && raw.light.is_empty()
            && raw.material.is_empty()
        {
            // An empty scene is legal (it renders the background) and needs no special case.
        }
        Ok(Scene {
            path: self.path.to_path_buf(),
            camera,
            ambient,
            lights,
            materials,
            objects,
            triangles,
            render,
        })
    }

    fn camera(&self, c: &S<RawCamera>) -> R<Camera> {
        let r = c.get_ref();
        let eye = self.vec3(&r.eye, "camera.eye")?;
        let target = self.vec3(&r.target, "camera.target")?;
        let up = self.vec3(&r.up, "camera.up")?;
        let forward = target - eye;
        if forward.length_squared() == 0.0 {
            return self.err(
                r.target.span(),
                "camera.target",
                "target equals eye: no view direction",
            );
        }
        if forward.cross(up).length_squared()
            <= 1e-24 * forward.length_squared() * up.length_squared()
            || up.length_squared() == 0.0
        {
            return self.err(
                r.up.span(),
                "camera.up",
                "up is zero or parallel to the view direction",
            );
        }
        let projection = match (&r.fov_y_deg, &r.ortho_height) {
            (Some(f), None) => {
                let fov = self.num(f, "camera.fov_y_deg")?;
                if !(fov > 0.0 && fov < 180.0) {
                    return self.err(
                        f.span(),
                        "camera.fov_y_deg",
                        format!("must be in (0, 180), got {fov}"),
                    );
                }
                Projection::Perspective { fov_y_deg: fov }
            }
            (None, Some(h)) => {
                let h2 = self.num(h, "camera.ortho_height")?;
                if h2 <= 0.0 {
                    return self.err(
                        h.span(),
                        "camera.ortho_height",
                        format!("must be > 0, got {h2}"),
                    );
                }
                Projection::Orthographic { height: h2 }
            }
            (Some(f), Some(_)) => {
                return self.err(
                    f.span(),
                    "camera.fov_y_deg",
                    "give either fov_y_deg or ortho_height, not both",
                );
            }
            (None, None) => {
                return self.err(
                    c.span(),
                    "camera.fov_y_deg",
                    "missing: give fov_y_deg or ortho_height",
                );
            }
        };
        let side = |v: &S<i64>, field: &str| -> R<u32> {
            let x = *v.get_ref();
            if x < 1 || x > MAX_IMAGE_SIDE as i64 {
                return self.err(
                    v.span(),
                    field,
                    format!("must be in 1..={MAX_IMAGE_SIDE}, got {x}"),
                );
            }
            Ok(x as u32)
        };
        let width = side(&r.width, "camera.width")?;
        let height = side(&r.height, "camera.height")?;
        if width as u64 * height as u64 > MAX_IMAGE_PIXELS {
            return self.err(
                r.width.span(),
                "camera.width",
                format!("{width} x {height} is over the limit of {MAX_IMAGE_PIXELS} pixels"),
            );
        }
        let near = match &r.near {
            Some(n) => self.num(n, "camera.near")?,
            None => 0.1,
        };
        let far = match &r.far {
            Some(f) => self.num(f, "camera.far")?,
            None => 1000.0,
        };
        let perspective = matches!(projection, Projection::Perspective { .. });
        if perspective && near <= 0.0 {
            let at = r.near.as_ref().map_or(c.span(), |n| n.span());
            return self.err(
                at,
                "camera.near",
                format!("must be > 0 for a perspective camera, got {near}"),
            );
        }
        if far <= near {
            let at = r.far.as_ref().map_or(c.span(), |f| f.span());
            return self.err(
                at,
                "camera.far",
                format!("must be greater than near ({near}), got {far}"),
            );
        }
        Ok(Camera {
            eye,
            target,
            up,
            projection,
            width,
            height,
            near,
            far,
        })
    }

    fn light(&self, l: &S<RawLight>, i: usize) -> R<Light> {
        let r = l.get_ref();
        let f = |k: &str| format!("light[{i}].{k}");
        let intensity = self.color(&r.intensity, &f("intensity"))?;
        match r.kind.get_ref().as_str() {
            "point" => {
                let Some(p) = &r.position else {
                    return self.err(l.span(), &f("position"), "a point light needs a position");
                };
                if let Some(d) = &r.direction {
                    return self.err(
                        d.span(),
                        &f("direction"),
                        "a point light has no direction (use position)",
                    );
                }
                let position = self.vec3(p, &f("position"))?;
                let attenuation = match &r.attenuation {
                    None => None,
                    Some(a) => {
                        let k = self.color(a, &f("attenuation"))?;
                        if k == DVec3::ZERO {
                            return self.err(
                                a.span(),
                                &f("attenuation"),
                                "[0, 0, 0] divides by zero",
                            );
                        }
                        Some(k.to_array())
                    }
                };
                Ok(Light::Point {
                    position,
                    intensity,
                    attenuation,
                })
            }
            "directional" => {
                let Some(d) = &r.direction else {
                    return self.err(
                        l.span(),
                        &f("direction"),
                        "a directional light needs a direction",
                    );
                };
                if let Some(p) = &r.position {
                    return self.err(
                        p.span(),
                        &f("position"),
                        "a directional light has no position",
                    );
                }
                if let Some(a) = &r.attenuation {
                    return self.err(
                        a.span(),
                        &f("attenuation"),
                        "attenuation applies to point lights only",
                    );
                }
                let dir = self.vec3(d, &f("direction"))?;
                let Some(direction) = dir.try_normalize() else {
                    return self.err(d.span(), &f("direction"), "direction must be non-zero");
                };
                Ok(Light::Directional {
                    direction,
                    intensity,
                })
            }
            other => self.err(
                r.kind.span(),
                &f("kind"),
                format!("\"{other}\" is not one of \"point\", \"directional\""),
            ),
        }
    }

    fn material(&self, r: &RawMaterial, i: usize) -> R<Material> {
        let f = |k: &str| format!("material[{i}].{k}");
        let name = r.name.get_ref().clone();
        let n = match &r.n {
            Some(n) => {
                let x = self.num(n, &f("n"))?;
                if x < 0.0 {
                    return self.err(
                        n.span(),
                        &f("n"),
                        format!("the specular exponent must be >= 0, got {x}"),
                    );
                }
                x
            }
            None => 1.0,
        };
        let scalar = [(&r.ka, "ka"), (&r.kd, "kd"), (&r.ks, "ks")];
        let scalar_extra = [(&r.albedo, "albedo"), (&r.specular_color, "specular_color")];
        let mtl = [(&r.ka_rgb, "Ka"), (&r.kd_rgb, "Kd"), (&r.ks_rgb, "Ks")];
        let first_scalar = scalar
            .iter()
            .find_map(|(v, k)| v.as_ref().map(|v| (v.span(), *k)));
        let first_scalar = first_scalar.or_else(|| {
            scalar_extra
                .iter()
                .find_map(|(v, k)| v.as_ref().map(|v| (v.span(), *k)))
        });
        let first_mtl = mtl
            .iter()
            .find_map(|(v, k)| v.as_ref().map(|v| (v.span(), *k)));
        if let (Some((_, s)), Some((at, m))) = (&first_scalar, &first_mtl) {
            return self.err(
                at.clone(),
                &f(m),
                format!("mixes the scalar form (`{s}`) with the per-channel form (`{m}`): use one"),
            );
        }
        if first_mtl.is_some() {
            let c = |v: &Option<S<[f64; 3]>>, k: &str| match v {
                Some(v) => self.color(v, &f(k)),
                None => Ok(DVec3::ZERO),
            };
            return Ok(Material {
                name,
                ka: c(&r.ka_rgb, "Ka")?,
                kd: c(&r.kd_rgb, "Kd")?,
                ks: c(&r.ks_rgb, "Ks")?,
                n,
            });
        }
        let s = |v: &Option<S<f64>>, k: &str| match v {
            Some(v) => self.nonneg(v, &f(k)),
            None => Ok(0.0),
        };
        let albedo = match &r.albedo {
            Some(a) => self.color(a, &f("albedo"))?,
            None => DVec3::ONE,
        };
        let spec = match &r.specular_color {
            Some(a) => self.color(a, &f("specular_color"))?,
            None => albedo,
        };
        Ok(Material {
            name,
            ka: s(&r.ka, "ka")? * albedo,
            kd: s(&r.kd, "kd")? * albedo,
            ks: s(&r.ks, "ks")? * spec,
            n,
        })
    }

    fn render(&self, r: &RawRender) -> R<RenderSettings> {
        let mut s = RenderSettings::default();
        if let Some(v) = &r.shading {
            s.shading = self.word(v, "render.shading", SHADINGS)?;
        }
        if let Some(v) = &r.visibility {
            s.visibility = self.word(
                v,
                "render.visibility",
                &[("zbuffer", Visibility::ZBuffer), ("bsp", Visibility::Bsp)],
            )?;
        }
        if let Some(v) = &r.specular {
            s.specular = self.word(
                v,
                "render.specular",
                &[
                    ("phong", SpecularModel::Phong),
                    ("blinn", SpecularModel::Blinn),
                ],
            )?;
        }
        if let Some(v) = &r.clamp {
            s.clamp = *v.get_ref();
        }
        if let Some(v) = &r.two_sided {
            s.two_sided = *v.get_ref();
        }
        if let Some(v) = &r.background {
            s.background = self.vec3(v, "render.background")?;
        }
        if let Some(v) = &r.encoding {
            s.encoding = self.word(
                v,
                "render.encoding",
                &[("linear", Encoding::Linear), ("srgb", Encoding::Srgb)],
            )?;
        }
        if let Some(v) = &r.samples_per_pixel {
            let n = *v.get_ref();
            let k = (n.max(0) as f64).sqrt().round() as i64;
            if n < 1 || n > MAX_SAMPLES_PER_PIXEL as i64 || k * k != n {
                return self.err(
                    v.span(),
                    "render.samples_per_pixel",
                    format!(
                        "must be a square number k*k from 1 to {MAX_SAMPLES_PER_PIXEL}, got {n}"
                    ),
                );
            }
            s.samples_per_pixel = n as u32;
        }
        if let Some(v) = &r.flat_color {
            s.flat_color = self.word(
                v,
                "render.flat_color",
                &[
                    ("centroid", FlatColor::Centroid),
                    ("provoking_vertex", FlatColor::ProvokingVertex),
                ],
            )?;
        }
        Ok(s)
    }

    #[allow(clippy::too_many_arguments)]
    fn object(
        &self,
        r: &RawObject,
        index: usize,
        line: usize,
        by_name: &HashMap<String, usize>,
        materials: &mut Vec<Material>,
        triangles: &mut Vec<Triangle>,
        render: &RenderSettings,
    ) -> R<Object> {
        let f = |k: &str| format!("object[{index}].{k}");
        let shading = match &r.shading {
            Some(v) => Some(self.word(v, &f("shading"), SHADINGS)?),
            None => None,
        };
        let mode = shading.unwrap_or(render.shading);
        let material = match &r.material {
            Some(m) => match by_name.get(m.get_ref()) {
                Some(&i) => Some(i),
                None => {
                    let mut known: Vec<&String> = by_name.keys().collect();
                    known.sort();
                    return self.err(
                        m.span(),
                        &f("material"),
                        format!("unknown material \"{}\" (defined: {known:?})", m.get_ref()),
                    );
                }
            },
            None => None,
        };
        let start = triangles.len();
        let mut mesh_path = None;
        match (&r.triangles, &r.mesh) {
            (Some(_), Some(m)) => {
                return self.err(
                    m.span(),
                    &f("mesh"),
                    "give either triangles or mesh, not both",
                );
            }
            (None, None) => {
                return Err(SceneError::new(
                    self.path,
                    Some(line),
                    Some(&f("triangles")),
                    "an object needs triangles or mesh",
                ));
            }
            (Some(tris), None) => {
                let Some(material) = material else {
                    return Err(SceneError::new(
                        self.path,
                        Some(line),
                        Some(&f("material")),
                        "missing: inline triangles need a material",
                    ));
                };
                let mut ps = Vec::with_capacity(tris.get_ref().len());
                for t in tris.get_ref() {
                    if t.iter().flatten().any(|x| !x.is_finite()) {
                        return self.err(
                            tris.span(),
                            &f("triangles"),
                            "every coordinate must be a finite number",
                        );
                    }
                    ps.push(t.map(DVec3::from_array));
                }
                // Vertices are shared between faces of one object when their positions are equal.
                let key = |p: DVec3| p.to_array().map(f64::to_bits);
                let keys: Vec<[[u64; 3]; 3]> = ps.iter().map(|t| t.map(key)).collect();
                let normals = area_weighted(&ps, &keys);
                for (p, n) in ps.iter().zip(normals) {
                    triangles.push(Triangle {
                        p: *p,
                        n,
                        material,
                        object: index,
                        shading: mode,
                        normals_from_file: false,
                    });
                }
            }
            (None, Some(m)) => {
                let path = self
                    .path
                    .parent()
                    .unwrap_or(Path::new("."))
                    .join(m.get_ref());
                if !path.is_file() {
                    return self.err(
                        m.span(),
                        &f("mesh"),
                        format!("mesh file {} not found", path.display()),
                    );
                }
                let mesh = load_obj(&path)?;
                let base = materials.len();
                let obj_name = m.get_ref().clone();
                for mut mm in mesh.materials {
                    mm.name = format!("{obj_name}:{}", mm.name);
                    materials.push(mm);
                }
                let ps: Vec<[DVec3; 3]> = mesh.triangles.iter().map(|t| t.p).collect();
                let keys: Vec<[(usize, u32); 3]> = mesh.triangles.iter().map(|t| t.key).collect();
                let weighted = area_weighted(&ps, &keys);
                for (t, w) in mesh.triangles.iter().zip(weighted) {
                    let mat = match (material, t.material) {
                        (Some(m), _) => m,
                        (None, Some(k)) if base + k < materials.len() => base + k,
                        _ => {
                            let why = mesh.mtl_error.as_ref().map_or(String::new(), |e| {
                                format!(" (its MTL file could not be loaded: {e})")
                            });
                            return self.err(
                                m.span(),
                                &f("material"),
                                format!(
                                    "{} has faces without an MTL material{why}: set `material`",
                                    path.display()
                                ),
                            );
                        }
                    };
                    let (n, from_file) = match t.vn {
                        Some(vn) => (vn, true),
                        None => (w, false),
                    };
                    triangles.push(Triangle {
                        p: t.p,
                        n,
                        material: mat,
                        object: index,
                        shading: mode,
                        normals_from_file: from_file,
                    });
                }
                mesh_path = Some(path);
            }
        }
        Ok(Object {
            index,
            mesh: mesh_path,
            shading,
            line,
            triangles: start..triangles.len(),
        })
    }

    fn segments(&self, raw: RawFile) -> R<SegmentScene> {
        if let Some(c) = &raw.camera {
            return self.err(
                c.span(),
                "camera",
                "a file with [[segment]] tables is a 2D exercise: it has no [camera]",
            );
        }
        if let Some(o) = raw.object.first() {
            return self.err(
                o.span(),
                "object",
                "a 2D segment file cannot also hold [[object]]s",
            );
        }
        let mut segments = Vec::new();
        for (i, s) in raw.segment.iter().enumerate() {
            let r = s.get_ref();
            let f = |k: &str| format!("segment[{i}].{k}");
            let pt = |v: &S<[f64; 2]>, k: &str| -> R<DVec2> {
                if v.get_ref().iter().any(|x| !x.is_finite()) {
                    return self.err(v.span(), &f(k), "every coordinate must be a finite number");
                }
                Ok(DVec2::from_array(*v.get_ref()))
            };
            let a = pt(&r.a, "a")?;
            let b = pt(&r.b, "b")?;
            if a == b {
                return self.err(
                    r.b.span(),
                    &f("b"),
                    "a segment needs two distinct end points",
                );
            }
            let name = r.name.get_ref().clone();
            if name.is_empty() || name.contains(char::is_whitespace) {
                return self.err(
                    r.name.span(),
                    &f("name"),
                    "names must be non-empty and without spaces",
                );
            }
            if segments.iter().any(|s: &Segment| s.name == name) {
                return self.err(
                    r.name.span(),
                    &f("name"),
                    format!("segment \"{name}\" is defined twice"),
                );
            }
            segments.push(Segment {
                name,
                a,
                b,
                line: self.line_of(s),
            });
        }
        Ok(SegmentScene {
            path: self.path.to_path_buf(),
            segments,
        })
    }
}

const SHADINGS: &[(&str, Shading)] = &[
    ("flat", Shading::Flat),
    ("gouraud", Shading::Gouraud),
    ("phong", Shading::Phong),
];

/// Area-weighted vertex normals (SPEC section 5): for every corner, the normalised sum of the
/// unnormalised face cross products of all faces sharing that corner's vertex (by `keys`).
/// Zero where the sum is zero (degenerate or cancelling faces).
fn area_weighted<K: std::hash::Hash + Eq + Copy>(
    ps: &[[DVec3; 3]],
    keys: &[[K; 3]],
) -> Vec<[DVec3; 3]> {
    let mut sums: HashMap<K, DVec3> = HashMap::new();
    for (p, k) in ps.iter().zip(keys) {
        let c = (p[0] - p[2]).cross(p[1] - p[2]);
        for key in k {
            *sums.entry(*key).or_insert(DVec3::ZERO) += c;
        }
    }
    keys.iter()
        .map(|k| k.map(|key| sums[&key].normalize_or_zero()))
        .collect()
}
