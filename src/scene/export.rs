//! The flattened scene as JSON (`phong-oracle export SCENE --json`): what a renderer in any
//! language needs, with nothing left to derive.
//!
//! Every triangle carries its three positions, its resolved unit vertex normals (OBJ `vn`, or the
//! area-weighted sums the loader computed; `[0, 0, 0]` where a vertex has none, as
//! `scene::Triangle::n` holds it), its unit face
//! normal (`null` for a triangle of zero area, which draws nothing), its material index and its
//! shading mode in force. Materials are the per-channel products Ka, Kd, Ks (albedo and specular
//! colour folded in) and the exponent n. The camera is given both as eye/target/up with its
//! projection and as three 4 x 4 matrices (row-major, column vectors):
//! - `view_matrix`: world -> view space, gluLookAt's;
//! - `projection_matrix`: view -> OpenGL clip space, gluPerspective's or glOrtho's with the
//!   camera's near and far planes (NDC = clip.xyz / clip.w, z in [-1, 1]);
//! - `viewport_matrix`: NDC -> raster space, x right, y down, origin at the top-left corner,
//!   pixel (x, y) covering [x, x+1) x [y, y+1), depth mapped to [0, 1].
//!
//! The format is versioned (`"version": 1`) and described by `docs/scene.schema.json`; the page
//! `docs/scene-json.md` documents it for renderer authors.

use super::{Encoding, FlatColor, Light, Projection, Scene, Shading, SpecularModel, Visibility};
use glam::{DMat4, DVec3};
use serde_json::{Value, json};

/// The `version` this module writes.
pub const JSON_VERSION: u32 = 1;

fn v3(v: DVec3) -> Value {
    json!([v.x, v.y, v.z])
}

fn rows(m: DMat4) -> Value {
    // glam stores columns; the JSON lists rows.
    let t = m.transpose();
    json!([
        t.x_axis.to_array(),
        t.y_axis.to_array(),
        t.z_axis.to_array(),
        t.w_axis.to_array()
    ])
}

/// Lowercase name of a shading mode, as in scene files.
pub fn shading_name(s: Shading) -> &'static str {
    match s {
        Shading::Flat => "flat",
        Shading::Gouraud => "gouraud",
        Shading::Phong => "phong",
    }
}

/// The world -> view matrix of `look_at(eye, target, up)` (gluLookAt): rows s, u, -f with
/// f = normalize(target - eye), s = normalize(f x up), u = s x f, translated by -eye.
pub fn view_matrix(scene: &Scene) -> DMat4 {
    let c = &scene.camera;
    let f = (c.target - c.eye).normalize();
    let s = f.cross(c.up).normalize();
    let u = s.cross(f);
    DMat4::from_cols_array_2d(&[
        [s.x, u.x, -f.x, 0.0],
        [s.y, u.y, -f.y, 0.0],
        [s.z, u.z, -f.z, 0.0],
        [-s.dot(c.eye), -u.dot(c.eye), f.dot(c.eye), 1.0],
    ])
}

/// The view -> clip matrix with the camera's near plane n and far plane f: gluPerspective's
/// (cot(fov/2) / aspect, cot(fov/2), (f + n) / (n - f), 2 f n / (n - f), w = -z) or glOrtho's
/// for the symmetric volume of the orthographic height.
pub fn projection_matrix(scene: &Scene) -> DMat4 {
    let c = &scene.camera;
    let aspect = c.width as f64 / c.height as f64;
    let (n, f) = (c.near, c.far);
    match c.projection {
        Projection::Perspective { fov_y_deg } => {
            let g = 1.0 / (fov_y_deg.to_radians() / 2.0).tan();
            DMat4::from_cols_array_2d(&[
                [g / aspect, 0.0, 0.0, 0.0],
                [0.0, g, 0.0, 0.0],
                [0.0, 0.0, (f + n) / (n - f), -1.0],
                [0.0, 0.0, 2.0 * f * n / (n - f), 0.0],
            ])
        }
        Projection::Orthographic { height } => {
            let (hw, hh) = (height * aspect / 2.0, height / 2.0);
            DMat4::from_cols_array_2d(&[
                [1.0 / hw, 0.0, 0.0, 0.0],
                [0.0, 1.0 / hh, 0.0, 0.0],
                [0.0, 0.0, -2.0 / (f - n), 0.0],
                [0.0, 0.0, -(f + n) / (f - n), 1.0],
            ])
        }
    }
}

/// The NDC -> raster matrix: x_r = (x_n + 1) / 2 w, y_r = (1 - y_n) / 2 h, z_r = (z_n + 1) / 2.
pub fn viewport_matrix(scene: &Scene) -> DMat4 {
    let (w, h) = (scene.camera.width as f64, scene.camera.height as f64);
    DMat4::from_cols_array_2d(&[
        [w / 2.0, 0.0, 0.0, 0.0],
        [0.0, -h / 2.0, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0],
        [w / 2.0, h / 2.0, 0.5, 1.0],
    ])
}

/// The flattened scene (see the module docs).
pub fn to_json(scene: &Scene) -> Value {
    let c = &scene.camera;
    let (projection, fov, ortho) = match c.projection {
        Projection::Perspective { fov_y_deg } => ("perspective", json!(fov_y_deg), Value::Null),
        Projection::Orthographic { height } => ("orthographic", Value::Null, json!(height)),
    };
    let lights: Vec<Value> = scene
        .lights
        .iter()
        .map(|l| match *l {
            Light::Point {
                position,
                intensity,
                attenuation,
            } => json!({
                "kind": "point",
                "position": v3(position),
                "intensity": v3(intensity),
                "attenuation": attenuation,
            }),
            Light::Directional {
                direction,
                intensity,
            } => json!({
                "kind": "directional",
                "direction": v3(direction),
                "intensity": v3(intensity),
            }),
        })
        .collect();
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .map(|m| {
            json!({
                "name": m.name,
                "ka": v3(m.ka),
                "kd": v3(m.kd),
                "ks": v3(m.ks),
                "n": m.n,
            })
        })
        .collect();
    let objects: Vec<Value> = scene
        .objects
        .iter()
        .map(|o| {
            json!({
                "index": o.index,
                "shading": shading_name(o.shading.unwrap_or(scene.render.shading)),
                // Relative to the scene file's folder, as the scene file names it.
                "mesh": o.mesh.as_ref().map(|p| {
                    let dir = scene.path.parent().unwrap_or(std::path::Path::new(""));
                    p.strip_prefix(dir).unwrap_or(p).display().to_string()
                }),
                "first_triangle": o.triangles.start,
                "triangle_count": o.triangles.len(),
            })
        })
        .collect();
    let triangles: Vec<Value> = scene
        .triangles
        .iter()
        .map(|t| {
            json!({
                "positions": t.p.map(|p| p.to_array()),
                "normals": t.n.map(|n| n.to_array()),
                "face_normal": t.face_normal().map(v3),
                "material": t.material,
                "object": t.object,
                "shading": shading_name(t.shading),
            })
        })
        .collect();
    let r = &scene.render;
    json!({
        "format": "phong-oracle-scene",
        "version": JSON_VERSION,
        "source": scene.path.display().to_string(),
        "camera": {
            "eye": v3(c.eye),
            "target": v3(c.target),
            "up": v3(c.up),
            "projection": projection,
            "fov_y_deg": fov,
            "ortho_height": ortho,
            "width": c.width,
            "height": c.height,
            "near": c.near,
            "far": c.far,
            "view_matrix": rows(view_matrix(scene)),
            "projection_matrix": rows(projection_matrix(scene)),
            "viewport_matrix": rows(viewport_matrix(scene)),
        },
        "ambient": v3(scene.ambient),
        "lights": lights,
        "materials": materials,
        "objects": objects,
        "triangles": triangles,
        "render": {
            "shading": shading_name(r.shading),
            "visibility": match r.visibility {
                Visibility::ZBuffer => "zbuffer",
                Visibility::Bsp => "bsp",
            },
            "specular": match r.specular {
                SpecularModel::Phong => "phong",
                SpecularModel::Blinn => "blinn",
            },
            "clamp": r.clamp,
            "two_sided": r.two_sided,
            "background": v3(r.background),
            "encoding": match r.encoding {
                Encoding::Linear => "linear",
                Encoding::Srgb => "srgb",
            },
            "samples_per_pixel": r.samples_per_pixel,
            "flat_color": match r.flat_color {
                FlatColor::Centroid => "centroid",
                FlatColor::ProvokingVertex => "provoking_vertex",
            },
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{SceneFile, parse_str};
    use glam::DVec4;
    use std::path::Path;

    fn scene(camera: &str) -> Scene {
        let text = format!(
            "[camera]\n{camera}\n[[light]]\nkind = \"point\"\nposition = [1, 1, 5]\n\
             intensity = [0.5, 0.5, 0.5]\n[[material]]\nname = \"m\"\nkd = 1\n\
             [[object]]\ntriangles = [[[1, 1, 1], [0, 2, 1], [0, 0, 1]]]\nmaterial = \"m\"\n"
        );
        match parse_str(&text, Path::new("t.toml")).unwrap() {
            SceneFile::Scene(s) => *s,
            SceneFile::Segments(_) => unreachable!(),
        }
    }

    /// The three matrices take a world point to the raster position the reference's own camera
    /// computes (an independent composition of the same conventions), for both projections.
    #[test]
    fn matrices_compose_to_the_reference_raster_position() {
        for cam in [
            "eye = [1, 2, 5]\ntarget = [0.3, 1, 1]\nup = [0, 1, 0]\nfov_y_deg = 50\nwidth = 64\n\
             height = 32\nnear = 0.5\nfar = 20",
            "eye = [1, 2, 5]\ntarget = [0.3, 1, 1]\nup = [0, 1, 0]\northo_height = 3\nwidth = 40\n\
             height = 50\nnear = 0.5\nfar = 20",
        ] {
            let s = scene(cam);
            let rc = crate::reference::camera::ViewCamera::new(&s.camera);
            let m = viewport_matrix(&s) * projection_matrix(&s) * view_matrix(&s);
            for p in [DVec3::new(0.2, 1.3, 0.7), DVec3::new(-1.0, 0.5, 2.0)] {
                let clip = m * DVec4::new(p.x, p.y, p.z, 1.0);
                let via_matrices = clip.truncate() / clip.w;
                let want = rc.to_raster(rc.to_view(p));
                let err = (via_matrices.truncate() - want).length();
                // A convention error moves a point by pixels; rounding, by EXPORT_MATRIX_PX.
                assert!(
                    err < crate::tolerance::EXPORT_MATRIX_PX,
                    "{p}: {via_matrices} vs {want}"
                );
                // Depth: the near plane maps to 0 and the far plane to 1, linear in 1/d for
                // perspective; here just inside [0, 1].
                assert!((0.0..=1.0).contains(&via_matrices.z), "{}", via_matrices.z);
            }
        }
    }

    #[test]
    fn triangles_carry_normals_face_normal_and_material() {
        let s = scene(
            "eye = [1, 2, 5]\ntarget = [0.3, 1, 1]\nup = [0, 1, 0]\nfov_y_deg = 50\nwidth = 8\nheight = 8",
        );
        let j = to_json(&s);
        let t = &j["triangles"][0];
        // (P1 - P3) x (P2 - P3) = (1, 1, 0) x (0, 2, 0) = (0, 0, 2): face normal +z.
        assert_eq!(t["face_normal"], json!([0.0, 0.0, 1.0]));
        assert_eq!(t["normals"][2], json!([0.0, 0.0, 1.0]));
        assert_eq!(
            j["materials"][t["material"].as_u64().unwrap() as usize]["kd"],
            json!([1.0, 1.0, 1.0])
        );
        assert_eq!(j["camera"]["fov_y_deg"], json!(50.0));
        assert_eq!(j["camera"]["ortho_height"], Value::Null);
        assert_eq!(j["render"]["samples_per_pixel"], json!(1));
    }
}
