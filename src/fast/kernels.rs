//! Shading kernels specialised to the effects a scene calls for ([`crate::scene::Effects`]).
//!
//! One generic kernel, [`shade`], is monomorphised per effect set through three const
//! parameters: `SPEC` (0 = no specular: R, V and pow are never computed; 1 = Phong R.V; 2 =
//! Blinn N.H), `RGB` (false = a grey scene: one channel is shaded and copied) and `ATT`
//! (attenuation computed). Ambient is a per-material constant and the clamp and two-sided flip are
//! uniform flags, cheap enough not to multiply the variants.
//!
//! The *general* kernel is `shade::<model, true, true>`: every channel, attenuation
//! (`1 / (1 + 0 d + 0 d^2)` = 1 exactly for an unattenuated light), both terms. A specialised
//! kernel leaves out only operations whose results are exact zeros or ones (Ks Ii = 0 makes
//! `Ks Ii spec` +0, a grey scene makes G and B the same numbers as R), so it gives the general
//! kernel's bits: the tests check equality, not closeness.
//!
//! Everything is camera-relative: the eye is the origin, V = normalize(-P).
//!
//! Per-channel model (docs/conventions.md#illumination), with `kd_ii = Kd Ii` and `ks_ii = Ks Ii`
//! premultiplied: `I = Ka Ia + sum_i att_i (kd_ii max(0, N.L) + ks_ii spec [N.L > 0])`.

use super::simd::{Fx, Mx, Vx};
use crate::scene::{Effects, Light, Scene, SpecularModel};

/// A light, camera-relative, f32.
#[derive(Debug, Clone, Copy)]
pub enum LightF {
    Point {
        pos: [f32; 3],
        /// kc, kl, kq; [1, 0, 0] when the light is not attenuated.
        att: [f32; 3],
    },
    Directional {
        /// Unit L (= -direction).
        l: [f32; 3],
    },
}

/// A material's constants for the kernels.
#[derive(Debug, Clone)]
pub struct MaterialF {
    /// Ka Ia.
    pub ambient: [f32; 3],
    pub n: f32,
    /// Per contributing light: Kd Ii and Ks Ii.
    pub kd_ii: Vec<[f32; 3]>,
    pub ks_ii: Vec<[f32; 3]>,
}

/// Which kernel variant runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KernelId {
    /// 0: none, 1: Phong, 2: Blinn.
    pub spec: u8,
    pub rgb: bool,
    pub att: bool,
}

impl KernelId {
    /// The kernel specialised to `effects`.
    pub fn specialised(e: &Effects, model: SpecularModel) -> KernelId {
        let _ = model;
        KernelId {
            spec: match e.specular {
                None => 0,
                Some(SpecularModel::Phong) => 1,
                Some(SpecularModel::Blinn) => 2,
            },
            rgb: e.coloured,
            att: e.attenuation,
        }
    }

    /// The all-effects kernel for a scene with specular model `model`.
    pub fn general(model: SpecularModel) -> KernelId {
        KernelId {
            spec: match model {
                SpecularModel::Phong => 1,
                SpecularModel::Blinn => 2,
            },
            rgb: true,
            att: true,
        }
    }

    pub fn describe(self) -> String {
        let spec = match self.spec {
            0 => "no specular (no R, V or pow)",
            1 => "Phong specular max(0, R.V)^n",
            _ => "Blinn specular max(0, N.H)^n",
        };
        format!(
            "{spec}; {}; {}",
            if self.rgb { "RGB" } else { "one grey channel" },
            if self.att {
                "attenuation"
            } else {
                "no attenuation"
            }
        )
    }
}

/// Everything the kernels read: lights, materials, flags.
#[derive(Debug, Clone)]
pub struct Shader {
    pub lights: Vec<LightF>,
    pub materials: Vec<MaterialF>,
    /// Clamp to [0, 1] (skipped when [`Effects::clamp`] proves it a no-op).
    pub clamp: bool,
    pub two_sided: bool,
}

impl Shader {
    /// The scene's lights (contributing ones only) and materials, camera-relative, in f32.
    /// `general`: keep every light with its attenuation as given and clamp whenever the scene
    /// asks (the all-effects reference point of the specialisation tests).
    pub fn new(scene: &Scene, effects: &Effects, general: bool) -> Shader {
        let eye = scene.camera.eye;
        let f3 = |v: glam::DVec3| [v.x as f32, v.y as f32, v.z as f32];
        let lights = effects
            .lights
            .iter()
            .map(|&i| match scene.lights[i] {
                Light::Point {
                    position,
                    attenuation,
                    ..
                } => LightF::Point {
                    // Camera-relative before narrowing: the eye's magnitude never reaches f32.
                    pos: f3(position - eye),
                    att: attenuation.map_or([1.0, 0.0, 0.0], |a| a.map(|x| x as f32)),
                },
                Light::Directional { direction, .. } => LightF::Directional { l: f3(-direction) },
            })
            .collect();
        let materials = scene
            .materials
            .iter()
            .map(|m| MaterialF {
                ambient: f3(m.ka * scene.ambient),
                n: m.n as f32,
                kd_ii: effects
                    .lights
                    .iter()
                    .map(|&i| f3(m.kd * scene.lights[i].intensity()))
                    .collect(),
                ks_ii: effects
                    .lights
                    .iter()
                    .map(|&i| f3(m.ks * scene.lights[i].intensity()))
                    .collect(),
            })
            .collect();
        Shader {
            lights,
            materials,
            clamp: if general {
                scene.render.clamp
            } else {
                effects.clamp
            },
            two_sided: scene.render.two_sided,
        }
    }
}

/// Shades N points (eight, or sixteen for two shading runs at once): `p` camera-relative
/// positions, `n` (unnormalised) normals, `face` the unit face normals used where `n` has zero
/// length. Returns linear RGB (for `!RGB` all three lane vectors are the one grey channel).
#[inline(always)]
pub fn shade<const SPEC: u8, const RGB: bool, const ATT: bool, const N: usize>(
    sh: &Shader,
    m: &MaterialF,
    p: Vx<N>,
    n: Vx<N>,
    face: Vx<N>,
) -> [Fx<N>; 3] {
    let (n, n_ok) = n.normalize();
    let mut n = Vx::select(n_ok, n, face);
    let need_v = SPEC != 0 || sh.two_sided;
    let (v, v_ok) = if need_v {
        p.negated().normalize()
    } else {
        (Vx::splat([0.0; 3]), Mx::NONE)
    };
    if sh.two_sided {
        let flip = n.dot(v).lt(Fx::ZERO) & v_ok;
        n = Vx::select(flip, n.negated(), n);
    }
    let channels = if RGB { 3 } else { 1 };
    let mut total = [Fx::ZERO; 3];
    for (c, t) in total.iter_mut().enumerate().take(channels) {
        *t = Fx::splat(m.ambient[c]);
    }
    for (li, light) in sh.lights.iter().enumerate() {
        let (l, ok, att) = match *light {
            LightF::Point { pos, att } => {
                let d = Vx::splat(pos).minus(p);
                let dist2 = d.dot(d);
                let dist = dist2.sqrt();
                let ok = dist.gt(Fx::ZERO);
                let l = d.scale(Fx::select(ok, Fx::ONE / dist, Fx::ZERO));
                if ATT {
                    let den =
                        Fx::splat(att[0]) + Fx::splat(att[1]) * dist + Fx::splat(att[2]) * dist2;
                    let a = Fx::ONE / den;
                    // kc = kl = kq = 0 (or an underflowed d^2): as degenerate as d = 0.
                    let finite = a.lt(Fx::splat(f32::INFINITY)) & den.gt(Fx::ZERO);
                    (l, ok & finite, a)
                } else {
                    (l, ok, Fx::ONE)
                }
            }
            LightF::Directional { l } => (Vx::splat(l), Mx::ALL, Fx::ONE),
        };
        let ndl = n.dot(l);
        let diff = ndl.max(Fx::ZERO);
        let spec = if SPEC == 0 {
            Fx::ZERO
        } else {
            let gate = ndl.gt(Fx::ZERO) & v_ok & ok;
            let (base, base_ok) = if SPEC == 1 {
                let r = n.scale(Fx::splat(2.0) * ndl).minus(l);
                (r.dot(v), Mx::ALL)
            } else {
                let (h, h_ok) = l.plus(v).normalize();
                (n.dot(h), h_ok)
            };
            Fx::select(gate & base_ok, base.clamped_pow(m.n), Fx::ZERO)
        };
        for (c, t) in total.iter_mut().enumerate().take(channels) {
            let mut term = Fx::splat(m.kd_ii[li][c]) * diff;
            if SPEC != 0 {
                term = term + Fx::splat(m.ks_ii[li][c]) * spec;
            }
            if ATT {
                term = term * att;
            }
            *t = *t + Fx::select(ok, term, Fx::ZERO);
        }
    }
    if sh.clamp {
        for t in total.iter_mut().take(channels) {
            *t = t.max(Fx::ZERO).min(Fx::ONE);
        }
    }
    if !RGB {
        total[1] = total[0];
        total[2] = total[0];
    }
    total
}
