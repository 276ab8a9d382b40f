//! Wavefront OBJ/MTL meshes through tobj, with a line-numbered validation pass first (tobj
//! reports out-of-range indices without saying where).

use super::{Material, SceneError};
use glam::DVec3;
use std::path::Path;

/// A triangle as read from an OBJ file: positions, and for each corner either the file's `vn`
/// (normalised) or the index of its position within its group, for area weighting later.
pub(crate) struct ObjMesh {
    pub triangles: Vec<ObjTriangle>,
    /// Materials from the MTL file(s), in tobj's order; `ObjTriangle::material` indexes these.
    pub materials: Vec<Material>,
    /// Why the MTL file(s) could not be loaded, if they could not (tobj's message): a face then
    /// has no MTL material, which the scene's `material` must supply.
    pub mtl_error: Option<String>,
}

pub(crate) struct ObjTriangle {
    pub p: [DVec3; 3],
    /// Vertex normals from `vn`, if the face gave them for all three corners.
    pub vn: Option<[DVec3; 3]>,
    /// Identity of each corner's position (group index, position index) for area weighting.
    pub key: [(usize, u32); 3],
    pub material: Option<usize>,
}

/// Checks every face index and every number of `text` (an OBJ file), naming the line.
fn prescan(path: &Path, text: &str) -> Result<(), SceneError> {
    let (mut nv, mut nvt, mut nvn) = (0i64, 0i64, 0i64);
    // Whether the first vertex has colours (None before it).
    let mut first_coloured: Option<bool> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let mut words = raw.split_whitespace();
        let Some(tag) = words.next() else { continue };
        let err = |field: &str, msg: String| SceneError::new(path, Some(line), Some(field), msg);
        match tag {
            "v" | "vn" | "vt" => {
                let mut nums = Vec::new();
                for w in words.clone() {
                    match w.parse::<f64>() {
                        Ok(x) if x.is_finite() => nums.push(x),
                        _ => return Err(err(tag, format!("`{w}` is not a finite number"))),
                    }
                }
                // The counts tobj accepts (its errors name no line): v x y z [w | r g b],
                // vn x y z, vt u v; tobj ignores numbers past the third of a vn, the second of a vt.
                let n = nums.len();
                match tag {
                    "v" => {
                        if !matches!(n, 3 | 4 | 6) {
                            return Err(err(
                                "v",
                                format!(
                                    "a vertex is x y z, x y z w or x y z r g b: got {n} numbers"
                                ),
                            ));
                        }
                        if n == 4 {
                            // tobj divides x, y and z by w.
                            let w = nums[3];
                            if w == 0.0 {
                                return Err(err(
                                    "v",
                                    "w = 0: x, y and z cannot be divided by it".into(),
                                ));
                            }
                            if let Some(x) = nums[..3].iter().find(|&&x| !(x / w).is_finite()) {
                                return Err(err(
                                    "v",
                                    format!("{x} / w (w = {w:e}) is not a finite number"),
                                ));
                            }
                        }
                        // tobj keeps the colours in a list of their own, which a face then
                        // indexes by vertex: some vertices without them fail it, line unnamed.
                        let coloured = n == 6;
                        match first_coloured {
                            None => first_coloured = Some(coloured),
                            Some(c) if c != coloured => {
                                return Err(err(
                                    "v",
                                    format!(
                                        "vertex colours (x y z r g b) must be given for every \
                                         vertex or none: this one {} them, the first vertex {}",
                                        if coloured { "has" } else { "lacks" },
                                        if c { "has" } else { "does not" }
                                    ),
                                ));
                            }
                            Some(_) => {}
                        }
                        nv += 1
                    }
                    "vn" if n < 3 => {
                        return Err(err("vn", format!("a normal is x y z: got {n} numbers")));
                    }
                    "vn" => nvn += 1,
                    _ if n < 2 => {
                        return Err(err(
                            "vt",
                            format!("a texture coordinate is u v: got {n} numbers"),
                        ));
                    }
                    _ => nvt += 1,
                }
            }
            "f" => {
                let corners: Vec<&str> = words.collect();
                if corners.len() < 3 {
                    return Err(err(
                        "f",
                        format!("a face needs at least 3 vertices, got {}", corners.len()),
                    ));
                }
                for c in corners {
                    for (k, part) in c.split('/').enumerate() {
                        if part.is_empty() && k > 0 {
                            continue;
                        }
                        let (count, what) = match k {
                            0 => (nv, "vertex"),
                            1 => (nvt, "texture coordinate"),
                            2 => (nvn, "normal"),
                            _ => {
                                return Err(err("f", format!("`{c}` has more than three indices")));
                            }
                        };
                        let idx: i64 = part
                            .parse()
                            .map_err(|_| err("f", format!("`{part}` in `{c}` is not an index")))?;
                        let ok = if idx > 0 {
                            idx <= count
                        } else {
                            idx < 0 && -idx <= count
                        };
                        if !ok {
                            return Err(err(
                                "f",
                                format!(
                                    "{what} index {idx} is out of range: {count} defined so far"
                                ),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Loads `path` (an OBJ file), triangulating polygons as fans.
pub(crate) fn load_obj(path: &Path) -> Result<ObjMesh, SceneError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError::new(path, None, None, format!("cannot read mesh: {e}")))?;
    prescan(path, &text)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let (models, materials) = tobj::load_obj(path, &options)
        .map_err(|e| SceneError::new(path, None, None, format!("cannot parse OBJ: {e}")))?;
    let mtl_error = materials.as_ref().err().map(|e| e.to_string());
    let materials = match materials {
        Ok(ms) => ms
            .iter()
            .map(mtl_material)
            .collect::<Result<Vec<_>, _>>()
            .map_err(|m| {
                SceneError::new(
                    path,
                    None,
                    Some("mtllib"),
                    format!("material `{m}` has a non-finite or negative value"),
                )
            })?,
        Err(_) => Vec::new(),
    };
    let mut triangles = Vec::new();
    for (g, model) in models.iter().enumerate() {
        let m = &model.mesh;
        let pos = |i: u32| {
            let i = i as usize * 3;
            DVec3::new(m.positions[i], m.positions[i + 1], m.positions[i + 2])
        };
        let nrm = |i: u32| {
            let i = i as usize * 3;
            DVec3::new(m.normals[i], m.normals[i + 1], m.normals[i + 2]).normalize_or_zero()
        };
        let has_normals = !m.normal_indices.is_empty() && m.normal_indices.len() == m.indices.len();
        for (f, c) in m.indices.chunks_exact(3).enumerate() {
            let vn = has_normals.then(|| {
                let ni = &m.normal_indices[f * 3..f * 3 + 3];
                [nrm(ni[0]), nrm(ni[1]), nrm(ni[2])]
            });
            triangles.push(ObjTriangle {
                p: [pos(c[0]), pos(c[1]), pos(c[2])],
                vn,
                key: [(g, c[0]), (g, c[1]), (g, c[2])],
                material: m.material_id,
            });
        }
    }
    Ok(ObjMesh {
        triangles,
        materials,
        mtl_error,
    })
}

/// The MTL form: Ka, Kd, Ks per channel and Ns = n. Absent colours are 0, absent Ns is 1.
fn mtl_material(m: &tobj::Material) -> Result<Material, String> {
    let v = |c: Option<[f64; 3]>| DVec3::from_array(c.unwrap_or([0.0; 3]));
    let mat = Material {
        name: m.name.clone(),
        ka: v(m.ambient),
        kd: v(m.diffuse),
        ks: v(m.specular),
        n: m.shininess.unwrap_or(1.0),
    };
    let ok = [mat.ka, mat.kd, mat.ks]
        .iter()
        .all(|c| c.is_finite() && c.min_element() >= 0.0)
        && mat.n.is_finite()
        && mat.n >= 0.0;
    if ok { Ok(mat) } else { Err(m.name.clone()) }
}
