//! A generated test case as data: the scene file's tables, which the generator fills and the
//! shrinker edits, written out as a scene TOML file (and an OBJ file per mesh object) that the
//! loader reads like any other.
//!
//! Numbers are written with Rust's shortest round-trip form (`{:?}`), so the file holds exactly
//! the values generated.

use crate::scene::{
    Encoding, FlatColor, Scene, SceneError, SceneFile, Shading, SpecularModel, Visibility,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub type V3 = [f64; 3];

#[derive(Debug, Clone, PartialEq)]
pub struct CaseCamera {
    pub eye: V3,
    pub target: V3,
    pub up: V3,
    /// `Some(height)` for an orthographic camera, else perspective with `fov_y_deg`.
    pub ortho_height: Option<f64>,
    pub fov_y_deg: f64,
    pub width: u32,
    pub height: u32,
    pub near: f64,
    pub far: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum CaseLight {
    Point {
        position: V3,
        intensity: V3,
        attenuation: Option<V3>,
    },
    Directional {
        direction: V3,
        intensity: V3,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct CaseMaterial {
    pub ka: f64,
    pub kd: f64,
    pub ks: f64,
    pub n: f64,
    pub albedo: V3,
    pub specular_color: Option<V3>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CaseObject {
    pub triangles: Vec<[V3; 3]>,
    /// Written as an OBJ file (shared vertices, no `vn`) rather than inline.
    pub mesh: bool,
    /// Index into [`Case::materials`].
    pub material: usize,
    pub shading: Option<Shading>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CaseRender {
    pub shading: Shading,
    pub visibility: Visibility,
    pub specular: SpecularModel,
    pub clamp: bool,
    pub two_sided: bool,
    pub background: V3,
    pub encoding: Encoding,
    pub samples_per_pixel: u32,
    pub flat_color: FlatColor,
}

/// One scene, as the tables of its file.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub camera: CaseCamera,
    pub ambient: V3,
    pub lights: Vec<CaseLight>,
    pub materials: Vec<CaseMaterial>,
    pub objects: Vec<CaseObject>,
    pub render: CaseRender,
}

fn v(x: V3) -> String {
    format!("[{:?}, {:?}, {:?}]", x[0], x[1], x[2])
}

fn word_shading(s: Shading) -> &'static str {
    crate::scene::export::shading_name(s)
}

impl Case {
    /// Triangles over all objects.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.triangles.len()).sum()
    }

    /// The OBJ file name of mesh object `i` for a scene file named `stem`.toml.
    pub fn mesh_name(stem: &str, i: usize) -> String {
        format!("{stem}.object{i}.obj")
    }

    /// The scene file's text; mesh objects refer to [`Case::mesh_name`]`(stem, i)`.
    pub fn to_toml(&self, stem: &str) -> String {
        let c = &self.camera;
        let mut s = String::new();
        let _ = writeln!(s, "[camera]");
        let _ = writeln!(s, "eye = {}", v(c.eye));
        let _ = writeln!(s, "target = {}", v(c.target));
        let _ = writeln!(s, "up = {}", v(c.up));
        match c.ortho_height {
            Some(h) => _ = writeln!(s, "ortho_height = {h:?}"),
            None => _ = writeln!(s, "fov_y_deg = {:?}", c.fov_y_deg),
        }
        let _ = writeln!(s, "width = {}\nheight = {}", c.width, c.height);
        let _ = writeln!(s, "near = {:?}\nfar = {:?}", c.near, c.far);
        let _ = writeln!(s, "\n[ambient]\nintensity = {}", v(self.ambient));
        for l in &self.lights {
            match l {
                CaseLight::Point {
                    position,
                    intensity,
                    attenuation,
                } => {
                    let _ = writeln!(s, "\n[[light]]\nkind = \"point\"");
                    let _ = writeln!(
                        s,
                        "position = {}\nintensity = {}",
                        v(*position),
                        v(*intensity)
                    );
                    if let Some(a) = attenuation {
                        let _ = writeln!(s, "attenuation = {}", v(*a));
                    }
                }
                CaseLight::Directional {
                    direction,
                    intensity,
                } => {
                    let _ = writeln!(s, "\n[[light]]\nkind = \"directional\"");
                    let _ = writeln!(
                        s,
                        "direction = {}\nintensity = {}",
                        v(*direction),
                        v(*intensity)
                    );
                }
            }
        }
        for (i, m) in self.materials.iter().enumerate() {
            let _ = writeln!(s, "\n[[material]]\nname = \"m{i}\"");
            let _ = writeln!(
                s,
                "ka = {:?}\nkd = {:?}\nks = {:?}\nn = {:?}\nalbedo = {}",
                m.ka,
                m.kd,
                m.ks,
                m.n,
                v(m.albedo)
            );
            if let Some(sc) = m.specular_color {
                let _ = writeln!(s, "specular_color = {}", v(sc));
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            let _ = writeln!(s, "\n[[object]]");
            if o.mesh {
                let _ = writeln!(s, "mesh = \"{}\"", Case::mesh_name(stem, i));
            } else {
                let tris: Vec<String> = o
                    .triangles
                    .iter()
                    .map(|t| format!("[{}, {}, {}]", v(t[0]), v(t[1]), v(t[2])))
                    .collect();
                let _ = writeln!(s, "triangles = [\n  {},\n]", tris.join(",\n  "));
            }
            let _ = writeln!(s, "material = \"m{}\"", o.material);
            if let Some(sh) = o.shading {
                let _ = writeln!(s, "shading = \"{}\"", word_shading(sh));
            }
        }
        let r = &self.render;
        let _ = writeln!(s, "\n[render]");
        let _ = writeln!(s, "shading = \"{}\"", word_shading(r.shading));
        let vis = match r.visibility {
            Visibility::ZBuffer => "zbuffer",
            Visibility::Bsp => "bsp",
        };
        let spec = match r.specular {
            SpecularModel::Phong => "phong",
            SpecularModel::Blinn => "blinn",
        };
        let enc = match r.encoding {
            Encoding::Linear => "linear",
            Encoding::Srgb => "srgb",
        };
        let flat = match r.flat_color {
            FlatColor::Centroid => "centroid",
            FlatColor::ProvokingVertex => "provoking_vertex",
        };
        let _ = writeln!(s, "visibility = \"{vis}\"\nspecular = \"{spec}\"");
        let _ = writeln!(s, "clamp = {}\ntwo_sided = {}", r.clamp, r.two_sided);
        let _ = writeln!(s, "background = {}\nencoding = \"{enc}\"", v(r.background));
        let _ = writeln!(
            s,
            "samples_per_pixel = {}\nflat_color = \"{flat}\"",
            r.samples_per_pixel
        );
        s
    }

    /// The OBJ text of object `i` (vertices shared by exact position, faces 1-based).
    pub fn obj_text(&self, i: usize) -> String {
        let mut verts: Vec<V3> = Vec::new();
        let mut faces = Vec::new();
        for t in &self.objects[i].triangles {
            let mut f = [0usize; 3];
            for (k, p) in t.iter().enumerate() {
                let bits = p.map(f64::to_bits);
                f[k] = match verts.iter().position(|q| q.map(f64::to_bits) == bits) {
                    Some(j) => j + 1,
                    None => {
                        verts.push(*p);
                        verts.len()
                    }
                };
            }
            faces.push(f);
        }
        let mut s = String::from("# generated by phong-oracle gen\n");
        for p in verts {
            let _ = writeln!(s, "v {:?} {:?} {:?}", p[0], p[1], p[2]);
        }
        for f in faces {
            let _ = writeln!(s, "f {} {} {}", f[0], f[1], f[2]);
        }
        s
    }

    /// Writes `dir/stem.toml` and its mesh files; returns the scene file's path.
    pub fn write(&self, dir: &Path, stem: &str) -> std::io::Result<PathBuf> {
        for (i, o) in self.objects.iter().enumerate() {
            if o.mesh {
                std::fs::write(dir.join(Case::mesh_name(stem, i)), self.obj_text(i))?;
            }
        }
        let path = dir.join(format!("{stem}.toml"));
        std::fs::write(&path, self.to_toml(stem))?;
        Ok(path)
    }

    /// Loads the case as the loader reads its files (written to `dir` as `stem`).
    pub fn load(&self, dir: &Path, stem: &str) -> Result<Scene, SceneError> {
        let path = self.write(dir, stem).map_err(|e| {
            SceneError::new(
                &dir.join(stem),
                None,
                None,
                format!("cannot write case: {e}"),
            )
        })?;
        match crate::scene::load(&path)? {
            SceneFile::Scene(s) => Ok(*s),
            SceneFile::Segments(_) => unreachable!("a case always has a camera"),
        }
    }
}
