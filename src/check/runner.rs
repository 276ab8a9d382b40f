//! A whole `check` run: cases in parallel with a progress bar, the distinct failures grouped by
//! identity, each shrunk, re-run on its minimal case, and written out with its pictures.

use super::case::Case;
use super::judge::Expectation;
use super::profile::Profile;
use super::shrink::{self, Limits, Shrunk};
use super::{
    CaseFiles, Identity, Outcome, Settings, Timing, Verdict, evaluate, run_case, write_case,
};
use crate::image_io::{self, Image};
use crate::reference::render::{RenderOptions, sample_hits};
use crate::reference::{Breakdown, Deviations, Lighting};
use crate::scene::{FlatColor, Scene, Shading};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A case of a run: its index, the case (None for a given scene file), its scene, how it went,
/// and its scene file.
type Member = (u64, Option<Case>, Scene, Outcome, PathBuf);

/// What to run.
#[derive(Debug, Clone)]
pub struct Plan {
    pub settings: Settings,
    pub profile: Profile,
    pub seed: u64,
    pub cases: u64,
    pub jobs: usize,
    pub out: PathBuf,
    pub shrink: Option<Limits>,
    /// Check these scene files instead of generated cases (no shrinking: they are not cases the
    /// generator can edit).
    pub scenes: Vec<PathBuf>,
    pub progress: bool,
}

/// The reference's breakdown at a failing pixel's centre: which triangle, and each term.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PixelBreakdown {
    pub x: u32,
    pub y: u32,
    pub triangle: usize,
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub shading: &'static str,
    /// Where the model was evaluated for this pixel.
    pub note: &'static str,
    pub ambient: [f64; 3],
    /// Per light: diffuse, specular, N.L, the specular base (R.V or N.H).
    pub lights: Vec<LightBreakdown>,
    pub total: [f64; 3],
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct LightBreakdown {
    pub diffuse: [f64; 3],
    pub specular: [f64; 3],
    pub n_dot_l: f64,
    pub spec_base: f64,
}

/// One distinct failure, shrunk.
#[derive(Debug, Clone)]
pub struct Failure {
    pub identity: Identity,
    /// Cases that failed this way.
    pub cases: Vec<u64>,
    /// The first of them, as generated (None for a given scene file).
    pub original: Option<Case>,
    pub original_path: PathBuf,
    pub minimal: Option<Case>,
    pub shrunk: Option<Shrunk>,
    /// Where the failure's files are.
    pub dir: PathBuf,
    pub scene_path: PathBuf,
    /// The outcome on the final case (the re-run).
    pub outcome: Outcome,
    /// Whether the re-run failed the same way.
    pub reproduced: bool,
    pub breakdown: Option<PixelBreakdown>,
    pub scene_summary: String,
    pub reproduce: String,
    pub reference: Image,
}

/// The result of a run.
#[derive(Debug)]
pub struct Summary {
    pub cases: usize,
    pub passed: usize,
    pub per_verdict: BTreeMap<Verdict, usize>,
    pub failures: Vec<Failure>,
    pub timing: Timing,
    pub wall: Duration,
    /// Cases that could not be set up (a generator or loader error: a bug of ours).
    pub setup_errors: Vec<String>,
    pub plan: Plan,
}

fn bar(n: u64, show: bool, what: &str) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(
        Some(n),
        if show {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    pb.set_style(
        ProgressStyle::with_template(&format!(
            "{what} [{{bar:30}}] {{pos}}/{{len}} {{msg}} ({{elapsed}}, eta {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb
}

/// A short description of a scene's size: "1 triangle, 1 light, 8 x 8 px, 1 spp".
pub fn scene_summary(s: &Scene) -> String {
    let n = s.triangles.len();
    let l = s.lights.len();
    format!(
        "{n} triangle{}, {l} light{}, {} x {} px, {} spp",
        if n == 1 { "" } else { "s" },
        if l == 1 { "" } else { "s" },
        s.camera.width,
        s.camera.height,
        s.render.samples_per_pixel
    )
}

/// The reference's breakdown at the centre of pixel (x, y), if a triangle is visible there.
pub fn breakdown_at(scene: &Scene, x: u32, y: u32) -> Option<PixelBreakdown> {
    let opts = RenderOptions {
        spp: Some(1),
        ..Default::default()
    };
    let hits = sample_hits(scene, &opts);
    let hit = hits.get(x, y)?;
    let t = &scene.triangles[hit.triangle];
    let b = hit.bary;
    let face = t.face_normal()?;
    let vertex_normal = |i: usize| if t.n[i] == DVec3::ZERO { face } else { t.n[i] };
    // Where the model is evaluated for this pixel: flat shading once per triangle (the centroid
    // with the face normal, or the provoking vertex with its normal), Phong at the sample's
    // point; Gouraud interpolates the vertices' colours, so the model at the point is shown.
    let (p, normal, note) = match t.shading {
        Shading::Flat => match scene.render.flat_color {
            FlatColor::Centroid => (
                (t.p[0] + t.p[1] + t.p[2]) / 3.0,
                face,
                "flat: the model at the centroid",
            ),
            FlatColor::ProvokingVertex => (
                t.p[2],
                vertex_normal(2),
                "flat: the model at the provoking (last) vertex",
            ),
        },
        Shading::Gouraud | Shading::Phong => {
            let p = t.p[0] * b.x + t.p[1] * b.y + t.p[2] * b.z;
            let n = (t.n[0] * b.x + t.n[1] * b.y + t.n[2] * b.z)
                .try_normalize()
                .unwrap_or(face);
            let note = if t.shading == Shading::Gouraud {
                "gouraud: the pixel interpolates the vertices' colours; the model at the point"
            } else {
                "phong: the model at the pixel's point"
            };
            (p, n, note)
        }
    };
    let lighting = Lighting::new(scene, Deviations::NONE);
    let Breakdown {
        normal: used,
        ambient,
        lights,
        total,
        ..
    } = lighting.breakdown(p, normal, &scene.materials[t.material]);
    Some(PixelBreakdown {
        x,
        y,
        triangle: hit.triangle,
        point: p.to_array(),
        normal: used.to_array(),
        shading: crate::scene::export::shading_name(t.shading),
        note,
        ambient: ambient.to_array(),
        lights: lights
            .iter()
            .map(|l| LightBreakdown {
                diffuse: l.diffuse.to_array(),
                specular: l.specular.to_array(),
                n_dot_l: l.n_dot_l,
                spec_base: l.spec_base,
            })
            .collect(),
        total: total.to_array(),
    })
}

/// Quotes a string for a POSIX shell.
fn quote(s: &str) -> String {
    shell_words::quote(s).into_owned()
}

fn reproduce_line(plan: &Plan, scene: &Path) -> String {
    format!(
        "phong-oracle check --renderer {} --scene {} --preset {} --format {} --timeout {}",
        quote(&plan.settings.renderer.template),
        quote(&scene.display().to_string()),
        plan.settings.preset.name(),
        plan.settings.format.extension(),
        plan.settings.timeout.as_secs_f64()
    )
}

/// Evaluates a case written to `files`, for the shrinker: its identity, or None when it does
/// not load (a simplification the loader refuses).
fn identity_of(case: &Case, files: &CaseFiles, settings: &Settings) -> Option<Identity> {
    let scene = write_case(case, files).ok()?;
    let exp = Expectation::new(&scene, settings.preset);
    Some(evaluate(&scene, &exp, files, settings, true).identity)
}

/// Runs the plan: every case, then every distinct failure shrunk and written out.
pub fn run(plan: Plan) -> Result<Summary, String> {
    let start = Instant::now();
    let cases_dir = plan.out.join("cases");
    let failures_dir = plan.out.join("failures");
    for d in [&cases_dir, &failures_dir] {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: cannot create: {e}", d.display()))?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(plan.jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let given = !plan.scenes.is_empty();
    let n = if given {
        plan.scenes.len() as u64
    } else {
        plan.cases
    };
    let pb = bar(n, plan.progress, "cases");
    let failed_count = Mutex::new(0usize);
    type Row = (u64, Result<(Option<Case>, Scene, Outcome, PathBuf), String>);
    let rows: Vec<Row> = pool.install(|| {
        (0..n)
            .into_par_iter()
            .map(|i| {
                let r = if given {
                    run_given(&plan, i as usize, &cases_dir)
                } else {
                    run_case(&plan.profile, plan.seed, i, &cases_dir, &plan.settings).map(
                        |(c, s, o)| {
                            let p = cases_dir.join(format!("case-{i:05}.toml"));
                            (Some(c), s, o, p)
                        },
                    )
                };
                if let Ok((_, _, o, _)) = &r
                    && !o.passed()
                {
                    let mut f = failed_count.lock().unwrap_or_else(|e| e.into_inner());
                    *f += 1;
                    pb.set_message(format!("{} failed", *f));
                }
                pb.inc(1);
                (i, r)
            })
            .collect()
    });
    pb.finish_and_clear();

    let mut per_verdict: BTreeMap<Verdict, usize> = BTreeMap::new();
    let mut timing = Timing::default();
    let mut setup_errors = Vec::new();
    let mut groups: BTreeMap<Identity, Vec<Member>> = BTreeMap::new();
    let mut passed = 0;
    for (i, r) in rows {
        match r {
            Ok((case, scene, outcome, path)) => {
                timing += outcome.timing;
                *per_verdict.entry(outcome.identity.verdict).or_default() += 1;
                if outcome.passed() {
                    passed += 1;
                } else {
                    groups
                        .entry(outcome.identity.clone())
                        .or_default()
                        .push((i, case, scene, outcome, path));
                }
            }
            Err(e) => setup_errors.push(format!("case {i}: {e}")),
        }
    }

    // Each distinct failure: the unshrunk case is saved first, then shrunk, then re-run.
    let groups: Vec<(Identity, Vec<Member>)> = groups.into_iter().collect();
    let pb = bar(
        groups.len() as u64,
        plan.progress && plan.shrink.is_some(),
        "shrinking",
    );
    let failures: Vec<Failure> = pool.install(|| {
        groups
            .into_par_iter()
            .enumerate()
            .map(|(k, (identity, members))| {
                let f = finish_failure(&plan, k, identity, members, &failures_dir);
                pb.inc(1);
                f
            })
            .collect()
    });
    pb.finish_and_clear();
    Ok(Summary {
        cases: n as usize,
        passed,
        per_verdict,
        failures,
        timing,
        wall: start.elapsed(),
        setup_errors,
        plan,
    })
}

fn run_given(
    plan: &Plan,
    i: usize,
    dir: &Path,
) -> Result<(Option<Case>, Scene, Outcome, PathBuf), String> {
    let path = &plan.scenes[i];
    let t = Instant::now();
    let scene = crate::scene::load_scene(path).map_err(|e| e.to_string())?;
    let stem = format!("scene-{i:05}");
    let files = CaseFiles {
        dir: dir.to_path_buf(),
        stem: stem.clone(),
        scene: path.clone(),
        json: dir.join(format!("{stem}.json")),
        out: dir.join(format!("{stem}.out.{}", plan.settings.format.extension())),
    };
    let json = serde_json::to_string_pretty(&crate::scene::export::to_json(&scene))
        .map_err(|e| e.to_string())?;
    std::fs::write(&files.json, json).map_err(|e| format!("{}: {e}", files.json.display()))?;
    let t_gen = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let exp = Expectation::new(&scene, plan.settings.preset);
    let t_ref = t.elapsed().as_secs_f64();
    let mut o = evaluate(&scene, &exp, &files, &plan.settings, true);
    o.timing.generate = t_gen;
    o.timing.reference = t_ref;
    Ok((None, scene, o, path.clone()))
}

fn finish_failure(
    plan: &Plan,
    k: usize,
    identity: Identity,
    members: Vec<Member>,
    failures_dir: &Path,
) -> Failure {
    let cases: Vec<u64> = members.iter().map(|m| m.0).collect();
    // The smallest member (fewest triangles, then pixels) is the best start.
    let (_, case, scene, outcome, path) = members
        .into_iter()
        .min_by_key(|m| {
            (
                m.2.triangles.len(),
                m.2.camera.width * m.2.camera.height,
                m.0,
            )
        })
        .expect("a group has members");
    let first_path = path.clone();
    let dir = failures_dir.join(format!("{:02}-{}", k + 1, identity.slug()));
    let _ = std::fs::create_dir_all(&dir);
    let mut minimal = None;
    let mut shrunk = None;
    let (scene, outcome, scene_path, reproduced) = match (&case, plan.shrink) {
        (Some(c), Some(limits)) => {
            // Saved before shrinking starts, so an interrupted run keeps what it found.
            let orig = CaseFiles::new(&dir, "original", plan.settings.format);
            let _ = write_case(c, &orig);
            let work = CaseFiles::new(&dir.join("work"), "candidate", plan.settings.format);
            let (small, s) = shrink::shrink(c, &identity, limits, |cand| {
                identity_of(cand, &work, &plan.settings)
            });
            let _ = std::fs::remove_dir_all(&work.dir);
            let files = CaseFiles::new(&dir, "minimal", plan.settings.format);
            match write_case(&small, &files) {
                Ok(sc) => {
                    let exp = Expectation::new(&sc, plan.settings.preset);
                    // The re-run on the final case rules out a flaky renderer.
                    let o = evaluate(&sc, &exp, &files, &plan.settings, true);
                    let same = o.identity == identity;
                    minimal = Some(small);
                    shrunk = Some(s);
                    (sc, o, files.scene, same)
                }
                Err(_) => (scene, outcome, path, true),
            }
        }
        (Some(c), None) => {
            let files = CaseFiles::new(&dir, "original", plan.settings.format);
            let _ = write_case(c, &files);
            let sc_path = files.scene.clone();
            (scene, outcome, sc_path, true)
        }
        (None, _) => (scene, outcome, path, true),
    };
    let reference = crate::reference::render(&scene, &RenderOptions::default());
    // Pictures for people: the reference, the renderer's image and a heat map, as PNGs.
    let enc = scene.render.encoding;
    let _ = image_io::write(&dir.join("reference.png"), &reference, enc);
    if let Some(img) = &outcome.image {
        let _ = image_io::write(&dir.join("renderer.png"), img, enc);
        let opts = crate::compare::DiffOptions::default();
        let _ =
            crate::compare::write_heatmap(&dir.join("heatmap.png"), &reference, img, &opts, None);
    }
    let breakdown = outcome
        .judgement
        .as_ref()
        .and_then(|j| j.first.as_ref())
        .and_then(|f| breakdown_at(&scene, f.x, f.y));
    let reproduce = reproduce_line(plan, &scene_path);
    Failure {
        identity,
        cases,
        original: case,
        original_path: first_path,
        minimal,
        shrunk,
        dir,
        scene_path,
        scene_summary: scene_summary(&scene),
        outcome,
        reproduced,
        breakdown,
        reproduce,
        reference,
    }
}
