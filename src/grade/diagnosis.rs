//! Image diagnosis: which mistake of the catalogue (SPEC section 10) explains a student's image.
//!
//! The scene is rendered under every catalogue deviation; each render is turned into the 8-bit
//! codes a student making that mistake would have written ([`Codes`]), and compared with the
//! submission's codes. The distance is the **mean absolute code difference** over every pixel and
//! R, G, B ([`Codes::distance`], unit: 8-bit codes of the task's encoding). Codes, not linear
//! values, because that is what a student writes and what noise (JPEG artefacts, dithering) is
//! measured in; the mean, not a maximum or a median, because a mistake may change only a small
//! region (a highlight, the far side of a sphere) while noise is everywhere.
//!
//! The decision ([`SceneRenders::diagnose`]): the closest candidate explains the submission if
//! 1. it is at most [`DIAGNOSIS_FRACTION`] of the correct render's distance ("far better"), and
//! 2. it is within [`DIAGNOSIS_NOISE_FLOOR_CODES`] (it explains the image up to noise).
//!
//! The derivations are with the constants. Candidates that render identically (in codes) to the
//! correct image are skipped and listed; candidates that render identically to each other are one
//! candidate, named by the first in catalogue order, with the others listed as aliases (nothing in
//! the image could tell them apart). After the single mistakes come pairs of the likeliest: the
//! [`DIAGNOSIS_PAIR_POOL`] closest singles with each other, and the closest single with every
//! other one (its partner may rank low alone when the first mistake dominates the image or the
//! two partly cancel). Mutually exclusive ones, such as two shading modes, are not paired. A pair
//! replaces the best single only if it is far better by the same factor.
//!
//! **Encoding-level mistakes** (`srgb_missing`, `srgb_twice`) are image transforms of the linear
//! render as the grader decodes it: with an sRGB task a student who forgot the curve writes
//! round(255 v) where round(255 srgb(v)) was expected, one who applied it twice writes
//! round(255 srgb(srgb(v))). With a linear task the expected encoding is the identity, and
//! leaving it out or applying it twice changes nothing: both render identically to the correct
//! image and are skipped. (A student who applies sRGB to a linear task makes a mistake outside
//! the catalogue; it shows up as "no diagnosis".)
//!
//! **Caching.** The renders do not depend on the submission: a [`SceneRenders`] keeps every
//! render it made (linear images and codes, keyed by the deviation set), computes each at most
//! once even when many threads ask at the same time, and is shared by all the students of a
//! batch.

use super::{Candidate, Diagnosis};
use crate::image_io::{self, Image, srgb_encode};
use crate::reference::render::{RenderOptions, render};
use crate::reference::{Deviation, Deviations};
use crate::scene::{Encoding, Scene};
use crate::tolerance::{DIAGNOSIS_FRACTION, DIAGNOSIS_NOISE_FLOOR_CODES, DIAGNOSIS_PAIR_POOL};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// The unit of every image distance, for reports.
pub const DISTANCE_UNIT: &str = "mean absolute 8-bit code difference over pixels and R, G, B";

/// An image as 8-bit R, G, B codes of some encoding: what a PNG holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Codes {
    pub width: u32,
    pub height: u32,
    /// Row-major R, G, B codes.
    pub rgb: Vec<u8>,
}

/// The deviations that act on the encoding, not on the render.
const ENCODING_DEVIATIONS: [Deviation; 2] = [Deviation::SrgbMissing, Deviation::SrgbTwice];

/// Catalogue entries that exclude each other: never combined in a pair.
const EXCLUSIVE: [&[Deviation]; 3] = [
    &[
        Deviation::ShadingFlat,
        Deviation::ShadingGouraud,
        Deviation::ShadingPhong,
    ],
    &[
        Deviation::BlinnInsteadOfPhong,
        Deviation::PhongInsteadOfBlinn,
    ],
    &[Deviation::SrgbMissing, Deviation::SrgbTwice],
];

fn exclusive(a: Deviation, b: Deviation) -> bool {
    a == b || EXCLUSIVE.iter().any(|g| g.contains(&a) && g.contains(&b))
}

/// `d` without its encoding-level deviations: what the renderer is asked for.
fn render_part(d: Deviations) -> Deviations {
    d.iter()
        .filter(|x| !ENCODING_DEVIATIONS.contains(x))
        .collect()
}

/// The `+`-joined IDs of a deviation set, in catalogue order.
pub fn name(d: Deviations) -> String {
    d.iter().map(|x| x.id()).collect::<Vec<_>>().join("+")
}

impl Codes {
    /// The codes a student who makes the mistakes `deviations` writes for the linear render
    /// `img` when `encoding` is expected (see the module docs for the encoding-level mistakes;
    /// the other deviations must already be in `img`).
    pub fn encode(img: &Image, encoding: Encoding, deviations: Deviations) -> Codes {
        let srgb = encoding == Encoding::Srgb;
        let f: Box<dyn Fn(f64) -> u8 + Sync> = if srgb && deviations.has(Deviation::SrgbMissing) {
            Box::new(|v| image_io::encode(v, Encoding::Linear))
        } else if srgb && deviations.has(Deviation::SrgbTwice) {
            Box::new(|v| {
                let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
                (255.0 * srgb_encode(srgb_encode(v))).round() as u8
            })
        } else {
            Box::new(move |v| image_io::encode(v, encoding))
        };
        let rgb = img
            .pixels
            .iter()
            .flat_map(|p| [f(p[0]), f(p[1]), f(p[2])])
            .collect();
        Codes {
            width: img.width,
            height: img.height,
            rgb,
        }
    }

    /// A submission's codes: the decoded image encoded again (exact for 8-bit PNGs, see
    /// `image_io`'s round-trip test; 16-bit ones are rounded to 8 bits).
    pub fn of_submission(img: &Image, encoding: Encoding) -> Codes {
        Codes::encode(img, encoding, Deviations::NONE)
    }

    /// Mean |a - b| over every pixel and R, G, B, in codes; infinite when the sizes differ.
    pub fn distance(&self, other: &Codes) -> f64 {
        if self.width != other.width || self.height != other.height || self.rgb.is_empty() {
            return f64::INFINITY;
        }
        let sum: u64 = self
            .rgb
            .iter()
            .zip(&other.rgb)
            .map(|(&a, &b)| a.abs_diff(b) as u64)
            .sum();
        sum as f64 / self.rgb.len() as f64
    }

    /// The image the grader reads from these codes (opaque).
    pub fn decoded(&self, encoding: Encoding) -> Image {
        let pixels = self
            .rgb
            .chunks_exact(3)
            .map(|c| {
                let d = |v: u8| image_io::decode(v, encoding);
                [d(c[0]), d(c[1]), d(c[2]), 1.0]
            })
            .collect();
        Image {
            width: self.width,
            height: self.height,
            pixels,
        }
    }
}

type Slot<T> = Arc<OnceLock<Arc<T>>>;

/// A compute-once map: each key's value is computed by the first caller; concurrent callers of
/// the same key wait for it instead of computing it again.
struct Memo<T>(Mutex<HashMap<Deviations, Slot<T>>>);

impl<T> Memo<T> {
    fn new() -> Self {
        Memo(Mutex::new(HashMap::new()))
    }

    fn get(&self, key: Deviations, make: impl FnOnce() -> T) -> Arc<T> {
        let slot = {
            // A poisoned lock only means another thread panicked while inserting an empty slot.
            let mut map = self.0.lock().unwrap_or_else(|e| e.into_inner());
            map.entry(key).or_default().clone()
        };
        slot.get_or_init(|| Arc::new(make())).clone()
    }
}

/// One distinct single-mistake candidate of a scene.
#[derive(Debug, Clone)]
pub struct Single {
    pub deviation: Deviation,
    /// Catalogue entries whose render is identical (in codes) to this one's.
    pub aliases: Vec<Deviation>,
    pub codes: Arc<Codes>,
}

/// The single-mistake candidates of a scene, computed once.
#[derive(Debug, Clone)]
pub struct Singles {
    pub candidates: Vec<Single>,
    /// Catalogue entries that render identically to the correct image for this scene.
    pub identical_to_correct: Vec<Deviation>,
}

/// Every render the grader needs for one scene and expected encoding, cached.
pub struct SceneRenders {
    scene: Scene,
    encoding: Encoding,
    linear: Memo<Image>,
    codes: Memo<Codes>,
    singles: OnceLock<Singles>,
}

/// The diagnosis of an image, with what a grader needs to judge it.
#[derive(Debug, Clone, Serialize)]
pub struct ImageDiagnosis {
    #[serde(flatten)]
    pub diagnosis: Diagnosis,
    /// The unit of the distances ([`DISTANCE_UNIT`]).
    pub unit: &'static str,
    /// Distance from the submission to the correct render.
    pub correct_distance: f64,
    /// IDs that render identically to the diagnosed mistake here (equally good explanations).
    pub aliases: Vec<String>,
    /// IDs that render identically to the correct image here (cannot be told apart from it).
    pub identical_to_correct: Vec<String>,
    /// The diagnosed deviation set, to show its render.
    #[serde(skip)]
    pub deviations: Option<Deviations>,
}

impl SceneRenders {
    pub fn new(scene: Scene, encoding: Encoding) -> Self {
        SceneRenders {
            scene,
            encoding,
            linear: Memo::new(),
            codes: Memo::new(),
            singles: OnceLock::new(),
        }
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn encoding(&self) -> Encoding {
        self.encoding
    }

    /// The linear render under `d`'s render-level deviations (encoding-level ones do not change
    /// the linear image).
    pub fn linear(&self, d: Deviations) -> Arc<Image> {
        let d = render_part(d);
        self.linear.get(d, || {
            render(
                &self.scene,
                &RenderOptions {
                    deviations: d,
                    ..Default::default()
                },
            )
        })
    }

    /// The correct linear render (the reference).
    pub fn reference(&self) -> Arc<Image> {
        self.linear(Deviations::NONE)
    }

    /// The codes a student making the mistakes `d` writes.
    pub fn codes(&self, d: Deviations) -> Arc<Codes> {
        self.codes
            .get(d, || Codes::encode(&self.linear(d), self.encoding, d))
    }

    /// The distinct single-mistake candidates (rendered in parallel on first use).
    pub fn singles(&self) -> &Singles {
        self.singles.get_or_init(|| {
            let correct = self.codes(Deviations::NONE);
            let rendered: Vec<(Deviation, Arc<Codes>)> = Deviation::ALL
                .par_iter()
                .map(|&d| (d, self.codes(d.into())))
                .collect();
            let mut out = Singles {
                candidates: Vec::new(),
                identical_to_correct: Vec::new(),
            };
            for (d, codes) in rendered {
                if *codes == *correct {
                    out.identical_to_correct.push(d);
                } else if let Some(s) = out.candidates.iter_mut().find(|s| *s.codes == *codes) {
                    s.aliases.push(d);
                } else {
                    out.candidates.push(Single {
                        deviation: d,
                        aliases: Vec::new(),
                        codes,
                    });
                }
            }
            out
        })
    }

    /// Which catalogue mistake (or pair) explains `submission` (see the module docs).
    pub fn diagnose(&self, submission: &Codes) -> ImageDiagnosis {
        let correct = self.codes(Deviations::NONE);
        let singles = self.singles();
        let d_correct = submission.distance(&correct);
        let identical_to_correct = singles
            .identical_to_correct
            .iter()
            .map(|d| d.id().to_string())
            .collect();
        let base = ImageDiagnosis {
            diagnosis: Diagnosis {
                mistake: None,
                explanation: String::new(),
                candidates: Vec::new(),
            },
            unit: DISTANCE_UNIT,
            correct_distance: d_correct,
            aliases: Vec::new(),
            identical_to_correct,
            deviations: None,
        };
        if !d_correct.is_finite() {
            return ImageDiagnosis {
                diagnosis: Diagnosis {
                    explanation: "The submission's size differs from the scene's: no diagnosis."
                        .into(),
                    ..base.diagnosis
                },
                ..base
            };
        }
        // Singles, closest first (catalogue order on ties).
        let mut ranked: Vec<(&Single, f64)> = singles
            .candidates
            .iter()
            .map(|s| (s, submission.distance(&s.codes)))
            .collect();
        ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
        // Pairs of the likeliest.
        let pool: Vec<&Single> = ranked
            .iter()
            .take(DIAGNOSIS_PAIR_POOL)
            .map(|r| r.0)
            .collect();
        let mut pair_keys: Vec<(&Single, &Single)> = Vec::new();
        for (i, &a) in pool.iter().enumerate() {
            for &b in &pool[i + 1..] {
                pair_keys.push((a, b));
            }
        }
        // The closest single with every other one: its partner may rank low alone, because the
        // first mistake dominates the image (or the two partly cancel).
        if let Some(&(a, _)) = ranked.first() {
            for &(b, _) in ranked.iter().skip(pool.len()) {
                pair_keys.push((a, b));
            }
        }
        pair_keys.retain(|(a, b)| !exclusive(a.deviation, b.deviation));
        let mut pairs: Vec<(Deviations, f64)> = pair_keys
            .par_iter()
            .filter_map(|(a, b)| {
                let key = Deviations::from(a.deviation).with(b.deviation);
                let codes = self.codes(key);
                // A pair that renders as the correct image or as one of its members adds nothing.
                let redundant = *codes == *correct || *codes == *a.codes || *codes == *b.codes;
                (!redundant).then(|| (key, submission.distance(&codes)))
            })
            .collect();
        pairs.sort_by(|a, b| a.1.total_cmp(&b.1));

        let mut candidates: Vec<Candidate> = vec![Candidate {
            mistake: "correct".into(),
            distance: d_correct,
        }];
        candidates.extend(ranked.iter().map(|(s, d)| Candidate {
            mistake: s.deviation.id().into(),
            distance: *d,
        }));
        candidates.extend(pairs.iter().map(|(k, d)| Candidate {
            mistake: name(*k),
            distance: *d,
        }));
        candidates.sort_by(|a, b| a.distance.total_cmp(&b.distance));

        // The best explanation: the closest single, unless a pair is far better still.
        let best_single = ranked
            .first()
            .map(|(s, d)| (Deviations::from(s.deviation), *d, s));
        let best = match (best_single, pairs.first()) {
            (Some(s), Some(&(k, d))) if d <= DIAGNOSIS_FRACTION * s.1 && d < s.1 => {
                Some((k, d, Vec::new()))
            }
            (Some((k, d, s)), _) => Some((k, d, s.aliases.clone())),
            (None, _) => None,
        };
        let Some((key, d_best, aliases)) = best else {
            return ImageDiagnosis {
                diagnosis: Diagnosis {
                    explanation: "Every mistake of the catalogue renders this scene exactly as \
                                  the correct model does: nothing to diagnose."
                        .into(),
                    candidates,
                    mistake: None,
                },
                ..base
            };
        };
        let far_better = d_correct > 0.0 && d_best <= DIAGNOSIS_FRACTION * d_correct;
        let within_noise = d_best <= DIAGNOSIS_NOISE_FLOOR_CODES;
        let (mistake, explanation) = if d_correct == 0.0 {
            (
                None,
                "The submission's colours equal the correct render's (8-bit R, G, B codes)."
                    .to_string(),
            )
        } else if far_better && within_noise {
            let what = key
                .iter()
                .map(|d| d.explanation())
                .collect::<Vec<_>>()
                .join(" ");
            let alias = if aliases.is_empty() {
                String::new()
            } else {
                let ids: Vec<&str> = aliases.iter().map(|d| d.id()).collect();
                format!(
                    " ({} render(s) this scene identically: equally possible.)",
                    ids.join(", ")
                )
            };
            (
                Some(name(key)),
                format!(
                    "{what}{alias} A render with this mistake is {d_best:.3} codes from the \
                     submission (mean absolute 8-bit difference), the correct render {d_correct:.3}."
                ),
            )
        } else {
            let why = if !far_better {
                format!(
                    "the closest, {}, is {d_best:.3} codes from the submission, not far better \
                     than the correct render's {d_correct:.3} (it must be at most {DIAGNOSIS_FRACTION} \
                     of it)",
                    name(key)
                )
            } else {
                format!(
                    "the closest, {}, is still {d_best:.3} codes from the submission, above the \
                     noise floor of {DIAGNOSIS_NOISE_FLOOR_CODES} (the correct render: {d_correct:.3})",
                    name(key)
                )
            };
            (
                None,
                format!("No mistake of the catalogue explains the difference: {why}."),
            )
        };
        let diagnosed = mistake.is_some();
        ImageDiagnosis {
            diagnosis: Diagnosis {
                mistake,
                explanation,
                candidates,
            },
            aliases: if diagnosed {
                aliases.iter().map(|d| d.id().to_string()).collect()
            } else {
                Vec::new()
            },
            deviations: diagnosed.then_some(key),
            ..base
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(v: &[f64]) -> Image {
        Image {
            width: v.len() as u32,
            height: 1,
            pixels: v.iter().map(|&x| [x, x, x, 1.0]).collect(),
        }
    }

    #[test]
    fn encoding_mistakes_are_transforms_of_the_linear_render() {
        let i = img(&[0.0, 0.2, 0.5, 1.0]);
        let ok = Codes::encode(&i, Encoding::Srgb, Deviations::NONE);
        let missing = Codes::encode(&i, Encoding::Srgb, Deviation::SrgbMissing.into());
        let twice = Codes::encode(&i, Encoding::Srgb, Deviation::SrgbTwice.into());
        // 255 srgb(0.5) = 187.516 -> 188; 255 * 0.5 = 127.5 -> 128 (half away from zero);
        // 255 srgb(srgb(0.5)) = 222.658 -> 223 (computed with the IEC formula in Python).
        assert_eq!(ok.rgb[6], 188);
        assert_eq!(missing.rgb[6], 128);
        assert_eq!(twice.rgb[6], 223);
        // The ends are fixed points of the curve.
        for c in [&ok, &missing, &twice] {
            assert_eq!((c.rgb[0], c.rgb[9]), (0, 255));
        }
        // With a linear task both are the identity.
        let lin = Codes::encode(&i, Encoding::Linear, Deviations::NONE);
        for d in ENCODING_DEVIATIONS {
            assert_eq!(Codes::encode(&i, Encoding::Linear, d.into()), lin);
        }
    }

    #[test]
    fn distance_is_the_mean_absolute_code_difference() {
        let a = Codes {
            width: 2,
            height: 1,
            rgb: vec![0, 10, 20, 255, 255, 255],
        };
        let b = Codes {
            width: 2,
            height: 1,
            rgb: vec![3, 10, 17, 255, 254, 255],
        };
        // (3 + 0 + 3 + 0 + 1 + 0) / 6 = 7 / 6.
        assert_eq!(a.distance(&b), 7.0 / 6.0);
        assert_eq!(a.distance(&a), 0.0);
        let c = Codes {
            width: 1,
            height: 2,
            rgb: a.rgb.clone(),
        };
        assert!(a.distance(&c).is_infinite());
    }

    #[test]
    fn exclusive_groups_are_not_paired() {
        assert!(exclusive(Deviation::ShadingFlat, Deviation::ShadingPhong));
        assert!(exclusive(Deviation::SrgbMissing, Deviation::SrgbTwice));
        assert!(!exclusive(Deviation::SrgbMissing, Deviation::YFlipped));
    }
}
