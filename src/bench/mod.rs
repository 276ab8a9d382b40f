//! What accuracy costs in time (`phong-oracle bench`): every pipeline on the same scenes, the
//! median time of several runs, and the error against the reference at its highest setting.
//!
//! Pipelines: the f64 reference at 1 and k x k samples per pixel; the fast f32 path in the
//! scene's shading mode with its effect specialisation and with every effect forced on, and in each
//! of flat, Gouraud and Phong shading (against the truth in the scene's own mode, so the row shows
//! what that mode gives up); and, when `scripts/setup_python.sh` has made `.venv`, the peers pyrender (Mesa
//! llvmpipe) and Mitsuba 3, timed by `scripts/bench_*.py` in the same run, their error taken from
//! the committed fixture image of the same scene where there is one.

pub mod plot;
pub mod scenes;

use crate::compare::{DiffOptions, diff};
use crate::fast::{self, FastOptions};
use crate::image_io::{self, Image};
use crate::reference::render::{RenderOptions, render};
use crate::scene::{Encoding, Scene, Shading};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The fixture scenes `bench` (and `report`) measure by default: one per kind of effect.
pub const DEFAULT_SCENES: &[&str] = &[
    "icosphere",
    "cube_two_lights",
    "colored_two_lights",
    "xr_diffuse_sphere",
    "xr_three_lights",
];

/// [`DEFAULT_SCENES`] as paths under a fixtures folder.
pub fn default_scenes(fixtures: &Path) -> Vec<PathBuf> {
    DEFAULT_SCENES
        .iter()
        .map(|s| fixtures.join("scenes").join(format!("{s}.toml")))
        .collect()
}

/// One way of drawing a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pipeline {
    /// The f64 oracle with `spp` samples per pixel (a square number).
    Reference { spp: u32 },
    /// The f32 fast path at 1 spp: `shading` overrides the scene's mode; `general` forces the
    /// all-effects kernel instead of the one specialised to the scene's effects.
    Fast {
        shading: Option<Shading>,
        general: bool,
    },
}

impl Pipeline {
    pub fn name(&self) -> String {
        match self {
            Pipeline::Reference { spp } => format!("reference f64, {spp} spp"),
            Pipeline::Fast {
                shading: None,
                general: false,
            } => "fast f32, scene's shading, specialised".into(),
            Pipeline::Fast {
                shading: None,
                general: true,
            } => "fast f32, scene's shading, every effect on".into(),
            Pipeline::Fast {
                shading: Some(m), ..
            } => format!("fast f32, {} shading", format!("{m:?}").to_lowercase()),
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Pipeline::Reference { .. } => "reference",
            Pipeline::Fast { .. } => "fast",
        }
    }

    /// One image of `scene`; the fast path draws from `prepared` (the same scene, prepared once
    /// per scene as a frame loop would: [`fast::Prepared`]) when it is given.
    pub fn run(&self, scene: &Scene, prepared: Option<&fast::Prepared>) -> anyhow::Result<Image> {
        match *self {
            Pipeline::Reference { spp } => Ok(render(
                scene,
                &RenderOptions {
                    spp: Some(spp),
                    ..RenderOptions::default()
                },
            )),
            Pipeline::Fast { shading, general } => {
                let opts = FastOptions {
                    shading,
                    force_general: general,
                    ..FastOptions::default()
                };
                Ok(match prepared {
                    Some(p) => p.render(&opts)?,
                    None => fast::render(scene, &opts)?,
                })
            }
        }
    }
}

/// One row of the accuracy/time table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub scene: String,
    pub pipeline: String,
    pub kind: String,
    pub median_ms: f64,
    pub runs: usize,
    /// Error against the truth image (linear): mean absolute, 99th percentile of the per-pixel
    /// largest channel error, maximum; FLIP mean when computed. `None` when there is no image to
    /// compare (a peer timed on a scene without a fixture).
    pub mean: Option<f64>,
    pub p99: Option<f64>,
    pub max: Option<f64>,
    pub flip_mean: Option<f64>,
    /// Whether the row lies on the Pareto front of (time, mean error) for its scene.
    pub pareto: bool,
    pub note: String,
}

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Runs per pipeline (the median is reported).
    pub runs: usize,
    /// Samples per pixel of the truth image.
    pub truth_spp: u32,
    /// Reference settings to time besides the truth.
    pub reference_spp: Vec<u32>,
    /// Compute FLIP (about 1 s per 1024 x 1024 comparison).
    pub flip: bool,
    /// Time the peers when `.venv` exists.
    pub peers: bool,
    /// The project root, where `scripts/`, `.venv` and `fixtures/` are.
    pub root: PathBuf,
}

impl BenchOptions {
    pub fn quick(root: PathBuf) -> Self {
        BenchOptions {
            runs: 3,
            truth_spp: 16,
            reference_spp: vec![1, 4],
            flip: true,
            peers: false,
            root,
        }
    }

    pub fn full(root: PathBuf) -> Self {
        BenchOptions {
            runs: 5,
            truth_spp: 64,
            reference_spp: vec![1, 4, 16],
            flip: true,
            peers: true,
            root,
        }
    }
}

/// The median time in milliseconds of `runs` calls, and the last result.
pub fn time<T>(runs: usize, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<(f64, T)> {
    let mut times = Vec::with_capacity(runs.max(1));
    let mut last = None;
    for _ in 0..runs.max(1) {
        let t0 = Instant::now();
        last = Some(f()?);
        times.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], last.expect("at least one run")))
}

/// The error of `img` against `truth` as (mean, p99, max, flip).
pub fn error(
    truth: &Image,
    img: &Image,
    flip: bool,
) -> anyhow::Result<(f64, f64, f64, Option<f64>)> {
    let opts = DiffOptions {
        compute_flip: flip,
        ..DiffOptions::default()
    };
    let r = diff(truth, img, &opts)?;
    let p99 = r
        .percentiles
        .iter()
        .find(|(p, _)| *p == 99.0)
        .map_or(r.max.value, |x| x.1);
    Ok((r.mean, p99, r.max.value, r.flip_mean))
}

/// The pipelines measured on every scene, besides the truth.
pub fn pipelines(opts: &BenchOptions) -> Vec<Pipeline> {
    let mut v: Vec<Pipeline> = opts
        .reference_spp
        .iter()
        .map(|&spp| Pipeline::Reference { spp })
        .collect();
    v.push(Pipeline::Fast {
        shading: None,
        general: false,
    });
    v.push(Pipeline::Fast {
        shading: None,
        general: true,
    });
    for m in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        v.push(Pipeline::Fast {
            shading: Some(m),
            general: false,
        });
    }
    v
}

/// Measures every pipeline on one scene; `name` labels the rows.
pub fn bench_scene(
    name: &str,
    scene: &Scene,
    opts: &BenchOptions,
    mut progress: impl FnMut(&str),
) -> anyhow::Result<Vec<Row>> {
    let truth_p = Pipeline::Reference {
        spp: opts.truth_spp,
    };
    progress(&truth_p.name());
    let truth_runs = if opts.truth_spp >= 64 {
        1
    } else {
        opts.runs.min(3)
    };
    let (t_ms, truth) = time(truth_runs, || truth_p.run(scene, None))?;
    // The fast rows draw from the scene prepared once (its closed objects certified), as a frame
    // loop would; the preparation's time is in their note.
    let t0 = Instant::now();
    let prepared = fast::Prepared::new(scene);
    let prepare_ms = t0.elapsed().as_secs_f64() * 1e3;
    let certified = prepared.solids().iter().filter(|s| s.is_ok()).count();
    let fast_note = format!(
        "scene prepared once in {prepare_ms:.1} ms: {certified} of {} objects closed and star-shaped (their hidden back faces skipped when seen from outside)",
        prepared.solids().len()
    );
    let mut rows = vec![Row {
        scene: name.into(),
        pipeline: truth_p.name(),
        kind: "reference".into(),
        median_ms: t_ms,
        runs: truth_runs,
        mean: Some(0.0),
        p99: Some(0.0),
        max: Some(0.0),
        flip_mean: Some(0.0),
        pareto: false,
        note: "the truth image".into(),
    }];
    for p in pipelines(opts) {
        progress(&p.name());
        let (ms, img) = time(opts.runs, || p.run(scene, Some(&prepared)))?;
        let (mean, p99, max, flip) = error(&truth, &img, opts.flip)?;
        rows.push(Row {
            scene: name.into(),
            pipeline: p.name(),
            kind: p.kind().into(),
            median_ms: ms,
            runs: opts.runs,
            mean: Some(mean),
            p99: Some(p99),
            max: Some(max),
            flip_mean: flip,
            pareto: false,
            note: match p {
                Pipeline::Fast { .. } => fast_note.clone(),
                Pipeline::Reference { .. } => String::new(),
            },
        });
    }
    if opts.peers {
        progress("peers");
        rows.extend(peer_rows(name, scene, &truth, opts));
    }
    mark_pareto(&mut rows);
    Ok(rows)
}

/// Marks, per scene, the rows no other row beats in both time and mean error.
pub fn mark_pareto(rows: &mut [Row]) {
    let snapshot: Vec<(String, f64, Option<f64>)> = rows
        .iter()
        .map(|r| (r.scene.clone(), r.median_ms, r.mean))
        .collect();
    for r in rows.iter_mut() {
        let Some(e) = r.mean else { continue };
        r.pareto = !snapshot.iter().any(|(s, t, m)| {
            *s == r.scene
                && m.is_some_and(|m| (*t <= r.median_ms && m <= e) && (*t < r.median_ms || m < e))
        });
    }
}

fn python(root: &Path) -> Option<PathBuf> {
    let p = root.join(".venv/bin/python");
    p.is_file().then_some(p)
}

/// The peers' rows for a scene: pyrender and Mitsuba timed by their scripts; the error from the
/// committed fixture (rendered by the same scripts) when there is one.
fn peer_rows(name: &str, scene: &Scene, truth: &Image, opts: &BenchOptions) -> Vec<Row> {
    let Some(py) = python(&opts.root) else {
        return Vec::new();
    };
    let stem = scene
        .path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("")
        .to_string();
    let generated = stem.starts_with("icosphere_81920");
    let mut rows = Vec::new();
    for (peer, script, fixture) in [
        (
            "pyrender",
            "scripts/bench_pyrender.py",
            format!("fixtures/pyrender/{stem}.exr"),
        ),
        (
            "mitsuba",
            "scripts/bench_mitsuba.py",
            format!("fixtures/mitsuba/{stem}.exr"),
        ),
    ] {
        let mut cmd = std::process::Command::new(&py);
        cmd.current_dir(&opts.root).arg(script);
        if generated && peer == "pyrender" {
            // The script builds the same 81,920-triangle scene itself (no 5 MB OBJ to parse).
            cmd.args(["--runs", "10"]);
        } else if stem.starts_with("xr_") {
            cmd.arg(&scene.path);
        } else {
            continue;
        }
        let Ok(out) = cmd.output() else { continue };
        // Mitsuba's log lines (with terminal colour codes) share stdout: the JSON object is the last
        // line's text from its first brace.
        let text = String::from_utf8_lossy(&out.stdout);
        let Some(v) = text
            .lines()
            .rev()
            .find_map(|l| serde_json::from_str::<serde_json::Value>(&l[l.find('{')?..]).ok())
        else {
            continue;
        };
        let Some(ms) = v["median_ms"].as_f64() else {
            continue;
        };
        let fixture = opts.root.join(fixture);
        let err = image_io::read(&fixture, Encoding::Linear)
            .ok()
            .and_then(|img| error(truth, &img, opts.flip).ok());
        // Mitsuba is timed at a few samples per pixel; its fixture (the error) was rendered at many
        // more. So that time and error describe the same image, its time is scaled to the
        // fixture's samples (Monte Carlo cost is linear in samples; the per-frame overhead is
        // small next to 70 ms per sample in scalar mode).
        let manifest = opts.root.join(format!("fixtures/{peer}/{stem}.json"));
        let fixture_spp = std::fs::read_to_string(&manifest)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|m| m["spp"].as_u64());
        let (pipeline, ms, note, err) = match (peer, fixture_spp, v["ms_per_spp"].as_f64()) {
            ("mitsuba", Some(spp), Some(per)) if err.is_some() => (
                format!("mitsuba 3.9.1 scalar_rgb, {spp} spp"),
                per * spp as f64,
                format!(
                    "time = {spp} x {per:.1} ms per sample measured at {} spp; error from the committed fixture",
                    v["spp"].as_u64().unwrap_or(0)
                ),
                err,
            ),
            ("mitsuba", ..) => (
                format!(
                    "mitsuba 3.9.1 scalar_rgb, {} spp",
                    v["spp"].as_u64().unwrap_or(0)
                ),
                ms,
                "time only".to_string(),
                None,
            ),
            _ => (
                "pyrender 0.1.45 (Mesa llvmpipe, no MSAA)".to_string(),
                ms,
                if err.is_some() {
                    "error from the committed fixture".into()
                } else {
                    "time only".into()
                },
                err,
            ),
        };
        rows.push(Row {
            scene: name.into(),
            pipeline,
            kind: "peer".into(),
            median_ms: ms,
            runs: v["runs"].as_u64().unwrap_or(0) as usize,
            mean: err.map(|e| e.0),
            p99: err.map(|e| e.1),
            max: err.map(|e| e.2),
            flip_mean: err.and_then(|e| e.3),
            pareto: false,
            note,
        });
    }
    rows
}

/// The rows as CSV (header first).
pub fn csv(rows: &[Row]) -> String {
    let f = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.6e}"));
    let mut s =
        String::from("scene,pipeline,kind,median_ms,runs,mean,p99,max,flip_mean,pareto,note\n");
    for r in rows {
        s += &format!(
            "{},\"{}\",{},{:.3},{},{},{},{},{},{},\"{}\"\n",
            r.scene,
            r.pipeline,
            r.kind,
            r.median_ms,
            r.runs,
            f(r.mean),
            f(r.p99),
            f(r.max),
            f(r.flip_mean),
            r.pareto,
            r.note
        );
    }
    s
}

/// The rows as a table for people.
pub fn table(rows: &[Row]) -> String {
    let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2e}"));
    let mut s = format!(
        "{:<28} {:<44} {:>10} {:>9} {:>9} {:>9} {:>9} {}\n",
        "scene", "pipeline", "ms", "mean", "p99", "max", "FLIP", "pareto"
    );
    for r in rows {
        s += &format!(
            "{:<28} {:<44} {:>10.2} {:>9} {:>9} {:>9} {:>9} {}\n",
            r.scene,
            r.pipeline,
            r.median_ms,
            f(r.mean),
            f(r.p99),
            f(r.max),
            f(r.flip_mean),
            if r.pareto { "*" } else { "" }
        );
    }
    s
}
