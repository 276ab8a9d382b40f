//! The plan of a fast render: which effects the scene calls for, which kernel runs, and how the
//! work is split. `render --explain` prints it.

use super::FastOptions;
use super::kernels::KernelId;
use super::raster::TILE;
use super::simd::Isa;
use crate::scene::{Effects, Scene, Shading, Visibility};
use rayon::prelude::*;
use std::fmt;

/// What [`super::render`] will do for a scene and options.
#[derive(Debug, Clone)]
pub struct Plan {
    pub effects: Effects,
    /// The kernel that runs (the general one when `force_general`).
    pub kernel: KernelId,
    /// The kernel the effects alone would pick.
    pub specialised: KernelId,
    pub force_general: bool,
    /// Triangles per shading mode (after `--shading`), flat / Gouraud / Phong; `None` in the
    /// plan a frame is rendered with (counting is a pass over every triangle of the scene, 2.4%
    /// of a one-thread frame of 81,920 triangles in `perf`, and the frame does not need it).
    pub shading_counts: Option<[usize; 3]>,
    pub visibility: Visibility,
    /// Z-buffer in plain draw order ([`FastOptions::draw_order`]).
    pub draw_order: bool,
    pub isa: Isa,
    pub threads: usize,
    pub tiles: (usize, usize),
    /// Samples per pixel side (k of k x k).
    pub k: u32,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    /// Per object, whether its back faces are skipped ([`super::Prepared::plan`]; empty in a
    /// plan of the scene alone, whose frames draw every back face).
    pub back_faces: Vec<BackFaces>,
    /// How the kernel raises to each specular exponent ([`pow_methods`]; empty without a
    /// specular term, and in the plan a frame is rendered with, like `shading_counts`).
    pub powers: Vec<String>,
}

/// One line per specular exponent of the materials with a specular colour (grouped by the
/// exponent as the kernels hold it, in f32): how [`super::simd::Fx::clamped_pow`] computes
/// `x^n`, repeated squaring (with its multiplication count) or `exp2(n log2 x)`. Empty when the
/// kernel has no specular term.
pub fn pow_methods(scene: &Scene, kernel: KernelId) -> Vec<String> {
    if kernel.spec == 0 {
        return Vec::new();
    }
    let mut groups: Vec<(f32, Vec<&str>)> = Vec::new();
    for m in scene.materials.iter().filter(|m| m.ks != glam::DVec3::ZERO) {
        let n = m.n as f32;
        match groups.iter_mut().find(|(g, _)| g.to_bits() == n.to_bits()) {
            Some((_, names)) => names.push(&m.name),
            None => groups.push((n, vec![&m.name])),
        }
    }
    groups
        .into_iter()
        .map(|(n, names)| {
            let how = match super::simd::int_exponent(n) {
                Some(e) => format!(
                    "repeated squaring, {} multiplication(s)",
                    super::simd::squaring_multiplications(e)
                ),
                None => format!(
                    "exp2(n log2 x) (not an integer in 0..={})",
                    super::simd::INT_POW_MAX
                ),
            };
            format!("n = {n} ({}): {how}", names.join(", "))
        })
        .collect()
}

/// What a frame does with one object's back faces.
#[derive(Debug, Clone, PartialEq)]
pub struct BackFaces {
    pub skipped: bool,
    /// "skipped: ..." or "drawn: ..." with the reason.
    pub why: String,
    /// The object's clusters of [`super::cluster::CLUSTER`] triangles with a summary, and how
    /// many of them this frame skips whole, before the source pass and setup.
    pub clusters: usize,
    pub clusters_skipped: usize,
}

/// The plan for `scene` under `opts`, with the triangles counted per shading mode and the
/// kernel's way with each specular exponent.
pub fn plan(scene: &Scene, opts: &FastOptions) -> Plan {
    let mut p = plan_to_render(scene, opts);
    p.powers = pow_methods(scene, p.kernel);
    p.shading_counts = Some(match opts.shading {
        Some(s) => {
            let mut c = [0; 3];
            c[s as usize] = scene.triangles.len();
            c
        }
        None => scene
            .triangles
            .par_chunks(super::render::CHUNK)
            .map(|c| {
                let mut n = [0; 3];
                for t in c {
                    n[t.shading as usize] += 1;
                }
                n
            })
            .reduce(|| [0; 3], |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2]]),
    });
    p
}

/// The plan a frame is rendered with: [`plan`] without the per-mode counts.
pub(crate) fn plan_to_render(scene: &Scene, opts: &FastOptions) -> Plan {
    let effects = Effects::of(scene);
    let specialised = KernelId::specialised(&effects, scene.render.specular);
    let kernel = if opts.force_general {
        KernelId::general(scene.render.specular)
    } else {
        specialised
    };
    let spp = opts.spp.unwrap_or(scene.render.samples_per_pixel);
    let k = (spp as f64).sqrt().round() as u32;
    let c = &scene.camera;
    Plan {
        effects,
        kernel,
        specialised,
        force_general: opts.force_general,
        shading_counts: None,
        visibility: opts.visibility.unwrap_or(scene.render.visibility),
        draw_order: opts.draw_order,
        isa: opts.isa.unwrap_or_else(Isa::detect),
        threads: opts
            .threads
            .unwrap_or_else(rayon::current_num_threads)
            .max(1),
        tiles: (
            (c.width as usize).div_ceil(TILE),
            (c.height as usize).div_ceil(TILE),
        ),
        k: k.max(1),
        width: c.width,
        height: c.height,
        triangles: scene.triangles.len(),
        back_faces: Vec::new(),
        powers: Vec::new(),
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "fast renderer plan")?;
        writeln!(
            f,
            "  image      {} x {}, {} sample(s) per pixel, {} x {} tiles of {TILE} x {TILE}",
            self.width,
            self.height,
            self.k * self.k,
            self.tiles.0,
            self.tiles.1
        )?;
        match self.shading_counts {
            Some([fl, go, ph]) => writeln!(
                f,
                "  triangles  {} (flat {fl}, Gouraud {go}, Phong {ph})",
                self.triangles
            )?,
            None => writeln!(f, "  triangles  {}", self.triangles)?,
        }
        writeln!(
            f,
            "  visibility {}",
            match (self.visibility, self.draw_order) {
                (Visibility::ZBuffer, false) =>
                    "z-buffer (f32 1/w; per tile, front faces first, then back faces, a back \
                     face skipped when every 8 x 8 block it touches already holds nearer \
                     depths; early depth test before shading)",
                (Visibility::ZBuffer, true) =>
                    "z-buffer (f32 1/w; plain draw order; early depth test before shading)",
                (Visibility::Bsp, _) =>
                    "painter's order from the fast path's own BSP tree, no depth test",
            }
        )?;
        if !self.back_faces.is_empty() {
            writeln!(f, "  back faces")?;
            for (i, b) in self.back_faces.iter().enumerate() {
                writeln!(f, "    object {i}: {}", b.why)?;
            }
        }
        writeln!(f, "  effects")?;
        for n in &self.effects.notes {
            writeln!(f, "    {n}")?;
        }
        writeln!(f, "  kernel     {}", self.kernel.describe())?;
        if self.force_general && self.kernel != self.specialised {
            writeln!(
                f,
                "             (forced general; the effects alone would run: {})",
                self.specialised.describe()
            )?;
        }
        for (i, p) in self.powers.iter().enumerate() {
            let head = if i == 0 {
                "  pow        "
            } else {
                "             "
            };
            writeln!(f, "{head}{p}")?;
        }
        let per_pixel = self.shading_counts.map(|c| c[Shading::Phong as usize] > 0);
        if per_pixel == Some(false) {
            writeln!(
                f,
                "             run per vertex / per triangle only (no Phong-shaded triangles)"
            )?;
        }
        writeln!(f, "  simd       {}", self.isa.name())?;
        write!(f, "  threads    {}", self.threads)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn pow_methods_name_the_squaring_count_or_exp2_per_exponent() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/colored_two_lights.toml");
        let mut scene = crate::scene::load_scene(&path).unwrap();
        let kernel = plan_to_render(&scene, &FastOptions::default()).kernel;
        // n = 40 = 0b101000: five squarings, two products; n = 5 = 0b101: two and two.
        assert_eq!(
            pow_methods(&scene, kernel),
            [
                "n = 40 (gold): repeated squaring, 7 multiplication(s)",
                "n = 5 (teal): repeated squaring, 4 multiplication(s)",
            ]
        );
        scene.materials[0].n = 7.5;
        scene.materials[1].n = 7.5;
        assert_eq!(
            pow_methods(&scene, kernel),
            ["n = 7.5 (gold, teal): exp2(n log2 x) (not an integer in 0..=128)"]
        );
        scene.materials[1].ks = glam::DVec3::ZERO;
        assert_eq!(
            pow_methods(&scene, kernel).len(),
            1,
            "a material without Ks has no pow"
        );
        let diffuse_only = KernelId { spec: 0, ..kernel };
        assert!(pow_methods(&scene, diffuse_only).is_empty());
    }
}
