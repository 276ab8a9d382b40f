//! The three shading modes of docs/conventions.md#shading-modes, in f64, evaluated at a point of a
//! source triangle given by its barycentric coordinates.
//!
//! - **Flat**: one evaluation per triangle, at the centroid with the face normal, or with
//!   `flat_color = "provoking_vertex"` at the last vertex with its vertex normal (GL_FLAT).
//! - **Gouraud**: one evaluation per vertex with its vertex normal; the colours are interpolated.
//! - **Phong**: position and the unnormalised vertex normals are interpolated, the normal is
//!   renormalised (the face normal where it has zero length) and evaluated per sample.
//!
//! The barycentric coordinates are perspective-correct (the caller computes them from the
//! sample's view ray, see [`super::render`]), or screen-space for the `affine_interpolation`
//! deviation. A vertex normal of zero length (none could be had) is replaced by the face normal
//! wherever a single vertex normal is evaluated (Gouraud, provoking vertex).
//!
//! Deviations applied here: `flipped_normals` (face normal from (P2 - P3) x (P1 - P3); the
//! area-weighted vertex normals, being sums of face cross products, flip with it; OBJ `vn` do
//! not), `unnormalized_normals` (Phong without renormalising), `shading_*` (that mode everywhere;
//! chosen by the caller through [`Surface::new`]'s `mode`).

use super::deviation::{Deviation, Deviations};
use super::illumination::Lighting;
use crate::scene::{FlatColor, Material, Shading, Triangle};
use glam::DVec3;

/// What a sample of one source triangle needs to be shaded.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    pub p: [DVec3; 3],
    /// Vertex normals as interpolated (unit or zero; flipped with the face for the
    /// `flipped_normals` deviation when they came from face cross products).
    pub n: [DVec3; 3],
    /// The unit face normal (flipped for `flipped_normals`).
    pub face: DVec3,
    pub material: usize,
    pub mode: Shading,
    colors: Colors,
    renormalize: bool,
}

#[derive(Debug, Clone, PartialEq)]
enum Colors {
    Flat(DVec3),
    Gouraud([DVec3; 3]),
    Phong,
}

/// The shading mode in force for a triangle: a `shading_*` deviation, else the caller's override
/// (CLI `--shading`), else the triangle's own (object override or `[render].shading`).
pub fn effective_mode(t: &Triangle, override_mode: Option<Shading>, dev: Deviations) -> Shading {
    if dev.has(Deviation::ShadingFlat) {
        Shading::Flat
    } else if dev.has(Deviation::ShadingGouraud) {
        Shading::Gouraud
    } else if dev.has(Deviation::ShadingPhong) {
        Shading::Phong
    } else {
        override_mode.unwrap_or(t.shading)
    }
}

impl Surface {
    /// Precomputes a triangle's shading (the flat colour, or the three Gouraud vertex colours).
    /// `None` for a triangle of zero area, which has no normal and draws nothing.
    pub fn new(
        t: &Triangle,
        mode: Shading,
        flat_color: FlatColor,
        lighting: &Lighting,
        materials: &[Material],
    ) -> Option<Surface> {
        let dev = lighting.model.deviations;
        let flip = dev.has(Deviation::FlippedNormals);
        let face = t.face_normal()?;
        let face = if flip { -face } else { face };
        let n = if flip && !t.normals_from_file {
            t.n.map(|v| -v)
        } else {
            t.n
        };
        let m = &materials[t.material];
        let vertex_normal = |i: usize| if n[i] == DVec3::ZERO { face } else { n[i] };
        let colors = match mode {
            Shading::Flat => Colors::Flat(match flat_color {
                FlatColor::Centroid => {
                    let c = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
                    lighting.shade(c, face, m)
                }
                FlatColor::ProvokingVertex => lighting.shade(t.p[2], vertex_normal(2), m),
            }),
            Shading::Gouraud => Colors::Gouraud(std::array::from_fn(|i| {
                lighting.shade(t.p[i], vertex_normal(i), m)
            })),
            Shading::Phong => Colors::Phong,
        };
        Some(Surface {
            p: t.p,
            n,
            face,
            material: t.material,
            mode,
            colors,
            renormalize: !dev.has(Deviation::UnnormalizedNormals),
        })
    }

    /// The colour at barycentric coordinates `b` (weights of p[0], p[1], p[2]; non-negative,
    /// summing to 1).
    #[inline]
    pub fn shade(&self, b: DVec3, lighting: &Lighting, materials: &[Material]) -> DVec3 {
        match &self.colors {
            Colors::Flat(c) => *c,
            Colors::Gouraud(c) => c[0] * b.x + c[1] * b.y + c[2] * b.z,
            Colors::Phong => {
                let p = self.p[0] * b.x + self.p[1] * b.y + self.p[2] * b.z;
                let n = self.n[0] * b.x + self.n[1] * b.y + self.n[2] * b.z;
                let n = if n.length_squared() == 0.0 {
                    self.face
                } else if self.renormalize {
                    n.try_normalize().unwrap_or(self.face)
                } else {
                    n
                };
                lighting.shade(p, n, &materials[self.material])
            }
        }
    }
}
