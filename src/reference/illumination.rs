//! The Phong illumination model of docs/conventions.md#illumination, in f64, with its full
//! breakdown.
//!
//! ```text
//! I_c = Ka_c Ia_c + sum_i att_i Ii_c ( Kd_c max(0, N.L_i) + Ks_c spec_i [N.L_i > 0] )
//! spec_i = max(0, R_i.V)^n, R_i = 2 (N.L_i) N - L_i     (phong)
//! spec_i = max(0, N.H_i)^n, H_i = normalize(L_i + V)    (blinn)
//! ```
//!
//! Degenerate configurations are data, not errors: a point light at P (d = 0, no L) contributes
//! nothing; an eye at P (no V) contributes no specular and no two-sided flip; L = -V (no H)
//! gives no Blinn specular. `max(0, x)^n` is 0 for x <= 0 and every n, including n = 0. The
//! base of the power is clamped to at most 1 (R.V, N.H and L.V of unit vectors are <= 1; the
//! clamp only removes round-off that a large n would blow up to infinity). No NaN can come out
//! of finite inputs.

use super::deviation::{Deviation, Deviations};
use crate::scene::{Light, Material, RenderSettings, Scene, SpecularModel};
use glam::DVec3;

/// How the model is evaluated: the scene's `[render]` choices plus any deliberate deviations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    pub specular: SpecularModel,
    pub clamp: bool,
    pub two_sided: bool,
    pub deviations: Deviations,
}

impl Model {
    /// The correct model for `settings` with `deviations` applied on top.
    pub fn new(settings: &RenderSettings, deviations: Deviations) -> Self {
        let specular = match settings.specular {
            SpecularModel::Phong if deviations.has(Deviation::BlinnInsteadOfPhong) => {
                SpecularModel::Blinn
            }
            SpecularModel::Blinn if deviations.has(Deviation::PhongInsteadOfBlinn) => {
                SpecularModel::Phong
            }
            s => s,
        };
        Model {
            specular,
            clamp: settings.clamp && !deviations.has(Deviation::NoClamp),
            two_sided: settings.two_sided,
            deviations,
        }
    }
}

/// One light's contribution at a point, per channel, attenuation included.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LightTerms {
    /// att Ii Kd max(0, N.L).
    pub diffuse: DVec3,
    /// att Ii Ks spec [N.L > 0].
    pub specular: DVec3,
    /// N.L (unclamped; 0 when the light has no direction at P).
    pub n_dot_l: f64,
    /// The base of the specular power (R.V, N.H or L.V) after clamping to [0, 1]; 0 when there is
    /// no specular term.
    pub spec_base: f64,
    /// att Ii: the light's intensity arriving at P.
    pub incident: DVec3,
}

/// The full breakdown at a point: what `eval` prints.
#[derive(Debug, Clone, PartialEq)]
pub struct Breakdown {
    /// The shading normal actually used (after a two-sided flip).
    pub normal: DVec3,
    /// Ka Ia.
    pub ambient: DVec3,
    pub lights: Vec<LightTerms>,
    /// ambient + sum of all terms, clamped to [0, 1] when the model clamps.
    pub total: DVec3,
}

/// Everything illumination needs from a scene: ambient, lights, eye, and the model.
#[derive(Debug, Clone)]
pub struct Lighting<'a> {
    pub ambient: DVec3,
    pub lights: &'a [Light],
    pub eye: DVec3,
    pub model: Model,
}

impl<'a> Lighting<'a> {
    pub fn new(scene: &'a Scene, deviations: Deviations) -> Self {
        Lighting {
            ambient: scene.ambient,
            lights: &scene.lights,
            eye: scene.camera.eye,
            model: Model::new(&scene.render, deviations),
        }
    }

    /// The total at `p` with shading normal `n` (unit, or deliberately not: the renderer passes
    /// the unnormalised one for the `unnormalized_normals` deviation).
    pub fn shade(&self, p: DVec3, n: DVec3, m: &Material) -> DVec3 {
        self.eval(p, n, m, |_| {}).1
    }

    /// The total and every term.
    pub fn breakdown(&self, p: DVec3, n: DVec3, m: &Material) -> Breakdown {
        let mut lights = Vec::with_capacity(self.lights.len());
        let (normal, total, ambient) = {
            let (normal, total) = self.eval(p, n, m, |t| lights.push(t));
            (normal, total, self.ambient_term(m))
        };
        Breakdown {
            normal,
            ambient,
            lights,
            total,
        }
    }

    fn ambient_term(&self, m: &Material) -> DVec3 {
        let d = self.model.deviations;
        if d.has(Deviation::MissingAmbient) {
            DVec3::ZERO
        } else if d.has(Deviation::AmbientPerLight) {
            m.ka * self.ambient * self.lights.len() as f64
        } else {
            m.ka * self.ambient
        }
    }

    /// Core evaluation: returns (normal used, total) and hands each light's terms to `each`.
    #[inline]
    fn eval(
        &self,
        p: DVec3,
        n: DVec3,
        m: &Material,
        mut each: impl FnMut(LightTerms),
    ) -> (DVec3, DVec3) {
        let dev = self.model.deviations;
        let toward = if dev.has(Deviation::ViewFromOrigin) {
            DVec3::ZERO
        } else {
            self.eye
        };
        let v = (toward - p).try_normalize();
        let mut n = n;
        if self.model.two_sided
            && let Some(v) = v
            && n.dot(v) < 0.0
        {
            n = -n;
        }
        let mut total = self.ambient_term(m);
        for light in self.lights {
            let t = self.light_terms(light, p, n, v, m);
            total += t.diffuse + t.specular;
            each(t);
        }
        if self.model.clamp {
            total = total.clamp(DVec3::ZERO, DVec3::ONE);
        }
        (n, total)
    }

    fn light_terms(
        &self,
        light: &Light,
        p: DVec3,
        n: DVec3,
        v: Option<DVec3>,
        m: &Material,
    ) -> LightTerms {
        let dev = self.model.deviations;
        let (l, att) = match *light {
            Light::Point {
                position,
                attenuation,
                ..
            } => {
                let d = position - p;
                // |d| without squaring d's components first: d = 1e-300 must not underflow to 0.
                let scale = d.abs().max_element();
                if scale == 0.0 {
                    return LightTerms::default();
                }
                let unit_ish = d / scale;
                let dist = scale * unit_ish.length();
                let att = match attenuation {
                    Some([kc, kl, kq]) => 1.0 / (kc + kl * dist + kq * dist * dist),
                    None => 1.0,
                };
                if !att.is_finite() {
                    // kc = kl = 0 and d^2 underflowed: as degenerate as d = 0.
                    return LightTerms::default();
                }
                (unit_ish / unit_ish.length(), att)
            }
            Light::Directional { direction, .. } => (-direction, 1.0),
        };
        let l = if dev.has(Deviation::LightVectorReversed) {
            -l
        } else {
            l
        };
        let ii = light.intensity() * att;
        let n_dot_l = n.dot(l);
        let diffuse = if dev.has(Deviation::MissingDiffuse) {
            DVec3::ZERO
        } else if dev.has(Deviation::NoDiffuseClamp) {
            ii * m.kd * n_dot_l
        } else {
            ii * m.kd * n_dot_l.max(0.0)
        };
        let gated = n_dot_l > 0.0 || dev.has(Deviation::SpecularNotGated);
        let mut spec_base = 0.0;
        let specular = match v {
            Some(v) if gated && !dev.has(Deviation::MissingSpecular) => {
                let base = if dev.has(Deviation::LvInsteadOfRv) {
                    Some(l.dot(v))
                } else {
                    match self.model.specular {
                        SpecularModel::Phong => Some((2.0 * n_dot_l * n - l).dot(v)),
                        SpecularModel::Blinn => (l + v).try_normalize().map(|h| n.dot(h)),
                    }
                };
                spec_base = base.unwrap_or(0.0).clamp(0.0, 1.0);
                ii * m.ks * clamped_pow(base.unwrap_or(0.0), m.n)
            }
            _ => DVec3::ZERO,
        };
        LightTerms {
            diffuse,
            specular,
            n_dot_l,
            spec_base,
            incident: ii,
        }
    }
}

/// `max(0, x)^n` with 0 for x <= 0 whatever n (no 0^0 = 1), and the base capped at 1.
#[inline]
pub fn clamped_pow(x: f64, n: f64) -> f64 {
    if x > 0.0 { x.min(1.0).powf(n) } else { 0.0 }
}
