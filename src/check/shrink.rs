//! Shrinking a failing case to a small one that fails the same way.
//!
//! Greedy, in the manner of delta debugging and Hypothesis: a list of simplifications, largest
//! first (drop an object, half of an object's triangles, one triangle, a light; zero the ambient
//! and background; one sample per pixel; half the resolution; switch effects off; simpler
//! materials; round coordinates; a canonical camera), each tried on the current case and kept
//! when the smaller case still fails with the same [`Identity`] (verdict kind and diagnosis);
//! after a kept step the list starts over. It stops when no simplification is kept, or at the
//! step or time limit, keeping the smallest case found so far.

use super::Identity;
use super::case::{Case, CaseLight, V3};
use crate::scene::{Encoding, FlatColor, SpecularModel, Visibility};
use std::time::{Duration, Instant};

/// Bounds on one shrink.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Renderer runs at most.
    pub steps: usize,
    pub time: Duration,
}

/// What a shrink did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Shrunk {
    /// Renderer runs tried.
    pub steps: usize,
    /// Simplifications kept.
    pub kept: usize,
    /// Whether a limit stopped it before no simplification applied.
    pub limited: bool,
}

fn round_v(v: V3, digits: i32) -> V3 {
    let s = 10f64.powi(digits);
    v.map(|x| (x * s).round() / s)
}

fn round_n(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

/// Every simplification of `c`, largest first; each is a smaller or simpler case, never `c`.
pub fn candidates(c: &Case) -> Vec<Case> {
    let mut out: Vec<Case> = Vec::new();
    let mut push = |x: Case| {
        if x != *c && !out.contains(&x) {
            out.push(x);
        }
    };
    // Drop an object (its material stays: names are by index).
    if c.objects.len() > 1 {
        for i in 0..c.objects.len() {
            let mut x = c.clone();
            x.objects.remove(i);
            push(x);
        }
    }
    // Half an object's triangles, then single triangles.
    for (i, o) in c.objects.iter().enumerate() {
        let n = o.triangles.len();
        if n > 1 {
            for keep_first in [true, false] {
                let mut x = c.clone();
                let t = &mut x.objects[i].triangles;
                if keep_first {
                    t.truncate(n / 2);
                } else {
                    t.drain(..n / 2);
                }
                push(x);
            }
        }
    }
    for (i, o) in c.objects.iter().enumerate() {
        if o.triangles.len() > 1 && o.triangles.len() <= 16 {
            for j in 0..o.triangles.len() {
                let mut x = c.clone();
                x.objects[i].triangles.remove(j);
                push(x);
            }
        }
    }
    for l in 0..c.lights.len() {
        let mut x = c.clone();
        x.lights.remove(l);
        push(x);
    }
    let mut x = c.clone();
    x.ambient = [0.0; 3];
    push(x);
    let mut x = c.clone();
    x.render.background = [0.0; 3];
    push(x);
    let mut x = c.clone();
    x.render.samples_per_pixel = 1;
    push(x);
    for (w, h) in [
        (c.camera.width / 2, c.camera.height / 2),
        (c.camera.width / 2, c.camera.height),
        (c.camera.width, c.camera.height / 2),
    ] {
        if w >= 4 && h >= 4 {
            let mut x = c.clone();
            // Halving both keeps the aspect, so the picture only loses resolution.
            x.camera.width = w;
            x.camera.height = h;
            push(x);
        }
    }
    // Effects off.
    let mut x = c.clone();
    x.render.clamp = true;
    push(x);
    let mut x = c.clone();
    x.render.two_sided = false;
    push(x);
    let mut x = c.clone();
    x.render.visibility = Visibility::ZBuffer;
    push(x);
    let mut x = c.clone();
    x.render.encoding = Encoding::Linear;
    push(x);
    let mut x = c.clone();
    x.render.flat_color = FlatColor::Centroid;
    push(x);
    let mut x = c.clone();
    x.render.specular = SpecularModel::Phong;
    push(x);
    for i in 0..c.objects.len() {
        let mut x = c.clone();
        x.objects[i].shading = None;
        push(x);
        let mut x = c.clone();
        x.objects[i].mesh = false;
        push(x);
    }
    for l in 0..c.lights.len() {
        let mut x = c.clone();
        if let CaseLight::Point { attenuation, .. } = &mut x.lights[l] {
            *attenuation = None;
        }
        push(x);
        let mut x = c.clone();
        match &mut x.lights[l] {
            CaseLight::Point { intensity, .. } | CaseLight::Directional { intensity, .. } => {
                *intensity = [1.0; 3];
            }
        }
        push(x);
    }
    // Simpler materials.
    for m in 0..c.materials.len() {
        let mut x = c.clone();
        x.materials[m].albedo = [1.0; 3];
        x.materials[m].specular_color = None;
        push(x);
        for digits in [0, 1] {
            let mut x = c.clone();
            let mm = &mut x.materials[m];
            mm.ka = round_n(mm.ka, digits);
            mm.kd = round_n(mm.kd, digits);
            mm.ks = round_n(mm.ks, digits);
            mm.n = round_n(mm.n, 0);
            push(x);
        }
        let mut x = c.clone();
        x.materials[m].n = 1.0;
        push(x);
    }
    // Short decimals everywhere.
    for digits in [0, 1, 2] {
        let mut x = c.clone();
        for o in &mut x.objects {
            for t in &mut o.triangles {
                *t = t.map(|p| round_v(p, digits));
            }
        }
        for l in &mut x.lights {
            match l {
                CaseLight::Point { position, .. } => *position = round_v(*position, digits),
                CaseLight::Directional { direction, .. } => {
                    *direction = round_v(*direction, digits)
                }
            }
        }
        x.camera.eye = round_v(x.camera.eye, digits);
        x.camera.target = round_v(x.camera.target, digits);
        push(x);
    }
    // A canonical camera pose.
    let mut x = c.clone();
    x.camera.target = [0.0; 3];
    push(x);
    let mut x = c.clone();
    x.camera.fov_y_deg = 45.0;
    x.camera.near = 0.1;
    push(x);
    out
}

/// Shrinks `case`, which fails with `identity`, with `test` (None when a candidate cannot be
/// evaluated, e.g. it no longer loads). Returns the smallest case found and what was done.
pub fn shrink(
    case: &Case,
    identity: &Identity,
    limits: Limits,
    mut test: impl FnMut(&Case) -> Option<Identity>,
) -> (Case, Shrunk) {
    let start = Instant::now();
    let mut current = case.clone();
    let mut steps = 0;
    let mut kept = 0;
    'outer: loop {
        for cand in candidates(&current) {
            if steps >= limits.steps || start.elapsed() >= limits.time {
                return (
                    current,
                    Shrunk {
                        steps,
                        kept,
                        limited: true,
                    },
                );
            }
            steps += 1;
            if test(&cand).as_ref() == Some(identity) {
                current = cand;
                kept += 1;
                continue 'outer;
            }
        }
        return (
            current,
            Shrunk {
                steps,
                kept,
                limited: false,
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::super::Verdict;
    use super::*;
    use crate::check::generate::generate;
    use crate::check::profile::Profile;

    /// A "renderer bug" that needs a Phong-shaded object with at least one light: the shrinker
    /// reaches one triangle, one light, and the smallest resolution, and keeps the identity.
    #[test]
    fn shrinks_to_what_the_failure_needs() {
        let p = Profile::resolve("standard").unwrap();
        let id = Identity {
            verdict: Verdict::WrongImage,
            detail: "x".into(),
        };
        let fails = |c: &Case| {
            let ok = !c.lights.is_empty() && c.triangle_count() > 0;
            ok.then(|| id.clone())
        };
        for i in 0..10 {
            let g = generate(&p, 3, i);
            if g.case.lights.is_empty() {
                continue;
            }
            let limits = Limits {
                steps: 10_000,
                time: Duration::from_secs(60),
            };
            let (small, s) = shrink(&g.case, &id, limits, fails);
            assert!(!s.limited);
            assert_eq!(small.triangle_count(), 1, "{small:?}");
            assert_eq!(small.lights.len(), 1);
            assert_eq!(small.objects.len(), 1);
            assert!(
                small.camera.width < 8 && small.camera.height < 8,
                "{}x{}",
                small.camera.width,
                small.camera.height
            );
            assert_eq!(small.render.samples_per_pixel, 1);
            // A candidate that changes the identity is never kept.
            let other = |c: &Case| {
                Some(Identity {
                    verdict: Verdict::Crash,
                    detail: format!("{}", c.triangle_count()),
                })
            };
            let (same, s2) = shrink(&g.case, &id, limits, other);
            assert_eq!(same, g.case);
            assert_eq!(s2.kept, 0);
        }
    }
}
