//! `grade numbers`: a numeric exercise like the tutorial's. A student's ambient, diffuse, specular
//! and total at a point (any subset, a number or [r, g, b]) are checked against the oracle with a
//! tolerance that admits a three-decimal hand calculation, and a wrong set of answers is matched
//! against the mistake catalogue evaluated at the same point.
//!
//! Conventions: `diffuse` and `specular` are sums over all lights; a single number stands for the
//! same value in every channel. The correct value is what `eval` prints for the same point.

use super::{Candidate, Diagnosis};
use crate::reference::illumination::{Breakdown, Lighting};
use crate::reference::point::SurfacePoint;
use crate::reference::{Deviation, Deviations};
use crate::scene::{Material, Scene, SceneError, Shading, SpecularModel};
use crate::tolerance::{HAND_DOT, HAND_ROUNDINGS, THREE_DECIMALS};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::path::Path;
use toml::Spanned;

/// The four quantities a student may answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Field {
    Ambient,
    Diffuse,
    Specular,
    Total,
}

impl Field {
    pub const ALL: [Field; 4] = [
        Field::Ambient,
        Field::Diffuse,
        Field::Specular,
        Field::Total,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Field::Ambient => "ambient",
            Field::Diffuse => "diffuse",
            Field::Specular => "specular",
            Field::Total => "total",
        }
    }
}

/// A student's answers, per field, per channel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Answers {
    pub values: Vec<(Field, DVec3)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnswers {
    ambient: Option<Spanned<toml::Value>>,
    diffuse: Option<Spanned<toml::Value>>,
    specular: Option<Spanned<toml::Value>>,
    total: Option<Spanned<toml::Value>>,
}

/// What a TOML value is, in words ("a string", "an array of 2 values").
fn kind_of(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => {
            format!("a string (\"{}\")", s.chars().take(40).collect::<String>())
        }
        toml::Value::Integer(_) | toml::Value::Float(_) => "a number".into(),
        toml::Value::Boolean(b) => format!("a boolean ({b})"),
        toml::Value::Datetime(_) => "a date".into(),
        toml::Value::Array(a) => format!(
            "an array of {} value{}",
            a.len(),
            if a.len() == 1 { "" } else { "s" }
        ),
        toml::Value::Table(_) => "a table".into(),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}

/// An answer's value: a number (the same in every channel) or [r, g, b]; otherwise what is
/// wrong with it, in words.
fn answer_value(v: &toml::Value) -> Result<DVec3, String> {
    const WANT: &str = "expected a number (0.642) or three numbers [r, g, b] ([0.642, 0.5, 0])";
    if let Some(x) = number(v) {
        return Ok(DVec3::splat(x));
    }
    match v {
        toml::Value::Array(a) if a.len() == 3 => {
            let mut c = [0.0; 3];
            for (i, x) in a.iter().enumerate() {
                c[i] = number(x).ok_or_else(|| {
                    format!(
                        "the {} value of [r, g, b] is {}, not a number",
                        ["first", "second", "third"][i],
                        kind_of(x)
                    )
                })?;
            }
            Ok(DVec3::from_array(c))
        }
        toml::Value::String(s) if s.trim().parse::<f64>().is_ok() => Err(format!(
            "{} in quotes: write the number without quotes ({WANT})",
            kind_of(v)
        )),
        _ => Err(format!("{WANT}, found {}", kind_of(v))),
    }
}

impl Answers {
    /// Reads an ANSWERS.toml file (`ambient = 0.07`, `total = [0.369, 0, 0]`, ...).
    pub fn load(path: &Path) -> Result<Answers, SceneError> {
        let bytes = std::fs::read(path)
            .map_err(|e| SceneError::new(path, None, None, format!("cannot read answers: {e}")))?;
        let text = String::from_utf8(bytes).map_err(|_| {
            SceneError::new(
                path,
                None,
                None,
                "not a text file (it is not UTF-8 text): the answers are a TOML text file \
                 such as `ambient = 0.07`",
            )
        })?;
        Answers::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Answers, SceneError> {
        let line = |at: usize| text[..at.min(text.len())].matches('\n').count() + 1;
        let raw: RawAnswers = toml::from_str(text).map_err(|e| {
            let mut err = SceneError::from_toml(&e, text, path);
            err.message = super::assignment::plain_message(&err.message);
            err
        })?;
        let mut values = Vec::new();
        for (field, v) in
            Field::ALL
                .into_iter()
                .zip([raw.ambient, raw.diffuse, raw.specular, raw.total])
        {
            let Some(v) = v else { continue };
            let at = Some(line(v.span().start));
            let rgb = answer_value(v.get_ref())
                .map_err(|m| SceneError::new(path, at, Some(field.name()), m))?;
            if !rgb.is_finite() {
                return Err(SceneError::new(
                    path,
                    at,
                    Some(field.name()),
                    "not a finite number",
                ));
            }
            values.push((field, rgb));
        }
        if values.is_empty() {
            return Err(SceneError::new(
                path,
                None,
                None,
                "no answers: give any of ambient, diffuse, specular, total",
            ));
        }
        Ok(Answers { values })
    }
}

/// The quantities of one evaluation, with the tolerance a hand calculation of each deserves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Values {
    pub value: [DVec3; 4],
    pub tolerance: [DVec3; 4],
}

impl Values {
    pub fn get(&self, f: Field) -> (DVec3, DVec3) {
        let i = Field::ALL.iter().position(|g| *g == f).unwrap_or(0);
        (self.value[i], self.tolerance[i])
    }

    /// Largest |answer - value| / tolerance over every answered field and channel.
    pub fn distance(&self, answers: &Answers) -> f64 {
        answers
            .values
            .iter()
            .map(|&(f, a)| {
                let (v, t) = self.get(f);
                ((a - v).abs() / t).max_element()
            })
            .fold(0.0, f64::max)
    }
}

/// Tolerance of a hand calculation of each term (linear, per channel).
///
/// A term `scale * g(x)` with x a dot product of unit vectors the student rounded to three
/// decimals moves by `scale * |g'(x)| * HAND_DOT`; the chain's own roundings add
/// `HAND_ROUNDINGS * THREE_DECIMALS`. Diffuse: g(x) = x, g' = 1. Specular: g(x) = x^n,
/// g' = n x^(n-1), taken at x + HAND_DOT (capped at 1) so the bound covers the curvature too.
/// The total's tolerance is the sum of its terms' (they add); a clamped total is only rounded.
fn values(b: &Breakdown, m: &Material, clamp: bool) -> Values {
    let round = HAND_ROUNDINGS * THREE_DECIMALS;
    let mut diffuse = DVec3::ZERO;
    let mut specular = DVec3::ZERO;
    let mut tol_d = DVec3::splat(round);
    let mut tol_s = DVec3::splat(round);
    let n = m.n;
    for t in &b.lights {
        diffuse += t.diffuse;
        specular += t.specular;
        tol_d += t.incident * m.kd * HAND_DOT;
        let x_hi = (t.spec_base + HAND_DOT).min(1.0);
        let slope = if n >= 1.0 {
            n * x_hi.powf(n - 1.0)
        } else {
            n / t.spec_base.max(HAND_DOT).powf(1.0 - n)
        };
        tol_s += t.incident * m.ks * slope * HAND_DOT;
    }
    let tol_a = DVec3::splat(round);
    let mut tol_t = tol_a + tol_d + tol_s;
    if clamp {
        for c in 0..3 {
            if b.total[c] >= 1.0 || b.total[c] <= 0.0 {
                tol_t[c] = tol_t[c].min(round);
            }
        }
    }
    Values {
        value: [b.ambient, diffuse, specular, b.total],
        tolerance: [tol_a, tol_d, tol_s, tol_t],
    }
}

/// One answered field, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    pub field: Field,
    pub given: [f64; 3],
    pub expected: [f64; 3],
    pub tolerance: [f64; 3],
    pub correct: bool,
}

/// The grade of a set of numeric answers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NumbersGrade {
    pub score: f64,
    pub max_score: f64,
    pub pass: bool,
    pub checks: Vec<Check>,
    pub diagnosis: Diagnosis,
}

/// Where on the scene a numeric exercise is evaluated: the point, its triangle, and the normal the
/// correct model uses there (the `eval` conventions).
#[derive(Debug, Clone, Copy)]
pub struct Site {
    pub point: DVec3,
    pub normal: DVec3,
    pub surface: Option<SurfacePoint>,
    pub material: usize,
}

/// The deviations that can change a value at a single point for this scene and site.
pub fn point_deviations(scene: &Scene, site: &Site) -> Vec<Deviation> {
    use Deviation::*;
    let mode = site.surface.map(|s| scene.triangles[s.triangle].shading);
    let mut v = vec![
        LvInsteadOfRv,
        NoDiffuseClamp,
        SpecularNotGated,
        LightVectorReversed,
        ViewFromOrigin,
        FlippedNormals,
        MissingAmbient,
        MissingDiffuse,
        MissingSpecular,
        AmbientPerLight,
        NoClamp,
    ];
    v.push(match scene.render.specular {
        SpecularModel::Phong => BlinnInsteadOfPhong,
        SpecularModel::Blinn => PhongInsteadOfBlinn,
    });
    match mode {
        Some(Shading::Flat) => v.extend([ShadingPhong, ShadingGouraud]),
        Some(Shading::Phong) => v.extend([ShadingFlat, ShadingGouraud]),
        Some(Shading::Gouraud) => v.extend([ShadingFlat, ShadingPhong]),
        None => {}
    }
    v
}

/// Evaluates the site under a set of deviations: the values a student making those mistakes gets.
pub fn evaluate(scene: &Scene, site: &Site, deviations: Deviations) -> Values {
    let lighting = Lighting::new(scene, deviations);
    let m = &scene.materials[site.material];
    let flip = |n: DVec3, t: Option<&crate::scene::Triangle>| {
        let from_file = t.is_some_and(|t| t.normals_from_file);
        if deviations.has(Deviation::FlippedNormals) && !from_file {
            -n
        } else {
            n
        }
    };
    let Some(s) = site.surface else {
        let b = lighting.breakdown(site.point, flip(site.normal, None), m);
        return values(&b, m, lighting.model.clamp);
    };
    let t = &scene.triangles[s.triangle];
    let face = t.face_normal().unwrap_or(site.normal);
    let face = if deviations.has(Deviation::FlippedNormals) {
        -face
    } else {
        face
    };
    let w = s.weights;
    let interpolated = |n: [DVec3; 3]| {
        (n[0] * w[0] + n[1] * w[1] + n[2] * w[2])
            .try_normalize()
            .unwrap_or(face)
    };
    let vertex_normals = t.n.map(|n| {
        if n == DVec3::ZERO {
            face
        } else {
            flip(n, Some(t))
        }
    });
    if deviations.has(Deviation::ShadingGouraud) {
        // Vertex colours interpolated to the point: each term and the clamped totals, weighted.
        let bs: Vec<Breakdown> = (0..3)
            .map(|i| lighting.breakdown(t.p[i], vertex_normals[i], m))
            .collect();
        let vs: Vec<Values> = bs
            .iter()
            .map(|b| values(b, m, lighting.model.clamp))
            .collect();
        let mut out = vs[0];
        for k in 0..4 {
            out.value[k] = vs[0].value[k] * w[0] + vs[1].value[k] * w[1] + vs[2].value[k] * w[2];
            out.tolerance[k] = vs[0].tolerance[k]
                .max(vs[1].tolerance[k])
                .max(vs[2].tolerance[k]);
        }
        return out;
    }
    let normal = if deviations.has(Deviation::ShadingFlat) {
        face
    } else if deviations.has(Deviation::ShadingPhong) {
        interpolated(vertex_normals)
    } else {
        match t.shading {
            Shading::Flat => face,
            _ => interpolated(vertex_normals),
        }
    };
    let b = lighting.breakdown(site.point, normal, m);
    values(&b, m, lighting.model.clamp)
}

/// Grades `answers` at `site`: one point per answered field, and a diagnosis when any is wrong.
pub fn grade(scene: &Scene, site: &Site, answers: &Answers) -> NumbersGrade {
    let correct = evaluate(scene, site, Deviations::NONE);
    let checks: Vec<Check> = answers
        .values
        .iter()
        .map(|&(field, given)| {
            let (v, t) = correct.get(field);
            let ok = ((given - v).abs() - t).max_element() <= 0.0;
            Check {
                field,
                given: given.to_array(),
                expected: v.to_array(),
                tolerance: t.to_array(),
                correct: ok,
            }
        })
        .collect();
    let score = checks.iter().filter(|c| c.correct).count() as f64;
    let max_score = checks.len() as f64;
    let pass = score == max_score;
    let diagnosis = diagnose(scene, site, answers, &correct, pass);
    NumbersGrade {
        score,
        max_score,
        pass,
        checks,
        diagnosis,
    }
}

/// Which deviation (or pair of the likeliest) explains the answers within hand-calculation
/// tolerance. Candidates whose values equal the correct ones at this site are left out: nothing
/// could tell them apart.
pub fn diagnose(
    scene: &Scene,
    site: &Site,
    answers: &Answers,
    correct: &Values,
    pass: bool,
) -> Diagnosis {
    let d_correct = correct.distance(answers);
    let mut cands: Vec<(Vec<Deviation>, f64)> = Vec::new();
    let singles = point_deviations(scene, site);
    let differs = |v: &Values| v.value != correct.value;
    for &d in &singles {
        let v = evaluate(scene, site, d.into());
        if differs(&v) {
            cands.push((vec![d], v.distance(answers)));
        }
    }
    // Every pair: at a single point an evaluation costs microseconds.
    let top: Vec<Deviation> = cands.iter().map(|c| c.0[0]).collect();
    for (i, &a) in top.iter().enumerate() {
        for &b in &top[i + 1..] {
            let v = evaluate(scene, site, Deviations::from(a).with(b));
            if differs(&v) {
                cands.push((vec![a, b], v.distance(answers)));
            }
        }
    }
    // Best first; a single beats a pair at equal distance.
    cands.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.len().cmp(&b.0.len())));
    let name = |ds: &[Deviation]| ds.iter().map(|d| d.id()).collect::<Vec<_>>().join("+");
    let mut candidates = vec![Candidate {
        mistake: "correct".into(),
        distance: d_correct,
    }];
    candidates.extend(cands.iter().take(8).map(|(ds, d)| Candidate {
        mistake: name(ds),
        distance: *d,
    }));
    candidates.sort_by(|a, b| a.distance.total_cmp(&b.distance));
    if pass {
        return Diagnosis {
            mistake: None,
            explanation: "The answers match the correct model.".into(),
            candidates,
        };
    }
    match cands.first() {
        Some((ds, d)) if *d <= 1.0 => {
            let explanation = ds
                .iter()
                .map(|d| d.explanation())
                .collect::<Vec<_>>()
                .join(" ");
            Diagnosis {
                mistake: Some(name(ds)),
                explanation: format!(
                    "{explanation} With this mistake every answer is within hand-calculation rounding \
                     ({d:.2} of the tolerance), while the correct values are {d_correct:.1} tolerances away."
                ),
                candidates,
            }
        }
        _ => Diagnosis {
            mistake: None,
            explanation: format!(
                "No mistake of the catalogue explains these answers (the closest is {} tolerances away; \
                 the correct values are {d_correct:.1} away).",
                cands
                    .first()
                    .map_or(f64::INFINITY, |c| c.1)
                    .min(1e9)
                    .round()
            ),
            candidates,
        },
    }
}
