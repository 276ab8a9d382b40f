//! The effects a scene calls for: which terms of the illumination model (SPEC section 4) can be
//! non-zero anywhere in the scene, and why the others cannot.
//!
//! This is a shared *type*, not an algorithm: a renderer may use it to skip work that provably
//! contributes nothing (the fast path runs a shading kernel specialised to exactly these effects),
//! and people read it in `render --explain`. Every "skipped" verdict is a proof from the scene's
//! numbers, never a guess: a term is skipped only when each of its products is exactly zero for
//! every material and light, so skipping it cannot change a single bit of a correct renderer's
//! result.

use super::{Light, Scene, SpecularModel};
use crate::tolerance::CLAMP_SKIP_MARGIN;
use glam::DVec3;
use std::fmt;

/// What a scene's illumination needs. Built by [`Effects::of`].
#[derive(Debug, Clone, PartialEq)]
pub struct Effects {
    /// Some material has Ka * Ia != 0.
    pub ambient: bool,
    /// Some (material, light) pair has Kd * Ii != 0.
    pub diffuse: bool,
    /// The specular model, when some (material, light) pair has Ks * Ii != 0.
    pub specular: Option<SpecularModel>,
    /// Some contributing point light has an attenuation other than none or [1, 0, 0].
    pub attenuation: bool,
    /// Indices (in `scene.lights`) of the lights with non-zero intensity: the only ones that can
    /// contribute.
    pub lights: Vec<usize>,
    /// Some colour in the scene (Ia, Ii, Ka, Kd, Ks, background) has unequal channels. When false
    /// every channel of every pixel is the same number and one channel is enough.
    pub coloured: bool,
    /// The scene asks for clamping and the clamp can bite: the largest possible value of some
    /// channel reaches `1 - CLAMP_SKIP_MARGIN`. When the scene asks for clamping but no value can
    /// come near 1, the clamp is a no-op and is skipped.
    pub clamp: bool,
    /// `[render] two_sided`.
    pub two_sided: bool,
    /// One sentence per effect, used or skipped, with the reason. Printed by `render --explain`.
    pub notes: Vec<EffectNote>,
}

/// One line of the explanation: an effect, whether it is used, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EffectNote {
    pub effect: &'static str,
    pub used: bool,
    pub why: String,
}

impl fmt::Display for EffectNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let verdict = if self.used { "used   " } else { "skipped" };
        write!(f, "{verdict} {:<12} {}", self.effect, self.why)
    }
}

fn grey(c: DVec3) -> bool {
    c.x == c.y && c.y == c.z
}

impl Effects {
    /// The effects `scene` calls for.
    pub fn of(scene: &Scene) -> Effects {
        let r = &scene.render;
        let mut notes = Vec::new();
        let mut note = |effect: &'static str, used: bool, why: String| {
            notes.push(EffectNote { effect, used, why })
        };

        let lights: Vec<usize> = (0..scene.lights.len())
            .filter(|&i| scene.lights[i].intensity() != DVec3::ZERO)
            .collect();
        let dark = scene.lights.len() - lights.len();
        note(
            "lights",
            !lights.is_empty(),
            match (lights.len(), dark) {
                (0, 0) => "the scene has no lights: only ambient light".into(),
                (0, d) => format!("all {d} lights have zero intensity: only ambient light"),
                (n, 0) => format!("{n} light(s), each evaluated"),
                (n, d) => format!("{n} light(s) evaluated; {d} with zero intensity dropped"),
            },
        );

        let ambient = scene.ambient != DVec3::ZERO
            && scene
                .materials
                .iter()
                .any(|m| m.ka * scene.ambient != DVec3::ZERO);
        note(
            "ambient",
            ambient,
            if ambient {
                "Ka * Ia is non-zero for some material".into()
            } else if scene.ambient == DVec3::ZERO {
                "the ambient intensity Ia is zero".into()
            } else {
                "every material has Ka * Ia = 0".into()
            },
        );

        let pair = |f: &dyn Fn(&super::Material) -> DVec3| {
            lights.iter().any(|&i| {
                let ii = scene.lights[i].intensity();
                scene.materials.iter().any(|m| f(m) * ii != DVec3::ZERO)
            })
        };
        let diffuse = pair(&|m| m.kd);
        note(
            "diffuse",
            diffuse,
            if diffuse {
                "Kd * Ii is non-zero for some material and light".into()
            } else if lights.is_empty() {
                "no light contributes".into()
            } else {
                "every material has Kd * Ii = 0".into()
            },
        );

        let spec_used = pair(&|m| m.ks);
        let specular = spec_used.then_some(r.specular);
        note(
            "specular",
            spec_used,
            if spec_used {
                match r.specular {
                    SpecularModel::Phong => "Phong: max(0, R.V)^n (R, V and pow computed)".into(),
                    SpecularModel::Blinn => "Blinn: max(0, N.H)^n (H, V and pow computed)".into(),
                }
            } else if lights.is_empty() {
                "no light contributes: R, V and pow never computed".into()
            } else {
                "every material has Ks * Ii = 0: R, V and pow never computed".into()
            },
        );

        let attenuation = lights.iter().any(|&i| {
            matches!(scene.lights[i], Light::Point { attenuation: Some(a), .. } if a != [1.0, 0.0, 0.0])
        });
        note(
            "attenuation",
            attenuation,
            if attenuation {
                "a point light has 1 / (kc + kl d + kq d^2) other than 1".into()
            } else {
                "no contributing point light is attenuated (factor 1)".into()
            },
        );

        let colours = std::iter::once(scene.ambient)
            .chain(lights.iter().map(|&i| scene.lights[i].intensity()))
            .chain(scene.materials.iter().flat_map(|m| [m.ka, m.kd, m.ks]))
            .chain(std::iter::once(r.background));
        let coloured = !colours.clone().all(grey);
        note(
            "colour",
            coloured,
            if coloured {
                "some colour has unequal channels: R, G and B shaded".into()
            } else {
                "every colour is grey: one channel shaded, copied to R, G and B".into()
            },
        );

        // Largest possible value per channel: Ka Ia + sum_i att_max Ii (Kd + Ks), with
        // max(0, N.L) <= 1 and spec <= 1; att_max = 1 / kc (d >= 0, kl, kq >= 0), unbounded if kc = 0.
        let mut bound = DVec3::ZERO;
        for m in &scene.materials {
            let mut b = m.ka * scene.ambient;
            for &i in &lights {
                let l = &scene.lights[i];
                let att_max = match *l {
                    Light::Point {
                        attenuation: Some([kc, ..]),
                        ..
                    } => {
                        if kc > 0.0 {
                            1.0 / kc
                        } else {
                            f64::INFINITY
                        }
                    }
                    _ => 1.0,
                };
                let term = l.intensity() * (m.kd + m.ks);
                if term != DVec3::ZERO {
                    b += term * att_max;
                }
            }
            bound = bound.max(b);
        }
        let can_bite = bound.max_element() > 1.0 - CLAMP_SKIP_MARGIN;
        let clamp = r.clamp && can_bite;
        note(
            "clamp",
            clamp,
            if !r.clamp {
                "the scene sets clamp = false".into()
            } else if can_bite {
                format!(
                    "values can reach {:.3} > 1 - {CLAMP_SKIP_MARGIN}",
                    bound.max_element()
                )
            } else {
                format!(
                    "no value can exceed {:.3} (Ka Ia + sum Ii (Kd + Ks) / kc): clamping is a no-op",
                    bound.max_element()
                )
            },
        );

        note(
            "two_sided",
            r.two_sided,
            if r.two_sided {
                "N is flipped toward the viewer where N.V < 0".into()
            } else {
                "the scene sets two_sided = false".into()
            },
        );

        Effects {
            ambient,
            diffuse,
            specular,
            attenuation,
            lights,
            coloured,
            clamp,
            two_sided: r.two_sided,
            notes,
        }
    }
}
