//! `check`: differential testing of any renderer against the oracle.
//!
//! The pieces, in the order a run uses them:
//! - [`profile`]: which features and ranges generated scenes may use;
//! - [`generate`]: the seeded generator, case `i` of seed `s` a function of (s, i) alone;
//! - [`case`]: a scene as data, written as scene TOML (and OBJ) files, edited by the shrinker;
//! - [`process`]: the renderer as an external command, with a timeout and its process group;
//! - [`output`]: the renderer's image, recognised by content, never trusted;
//! - [`judge`]: the tolerance presets and the verdict on an image;
//! - [`shrink`]: reduction of a failing case to a minimal one that fails the same way;
//! - [`report`]: the terminal, JSON and HTML reports.
//!
//! The renderer contract is in `docs/check.md`.

pub mod case;
pub mod generate;
pub mod judge;
pub mod output;
pub mod process;
pub mod profile;
pub mod report;
pub mod runner;
pub mod shrink;
#[cfg(any(test, feature = "proptest"))]
pub mod strategy;

use crate::grade::diagnosis::{Codes, ImageDiagnosis, SceneRenders};
use crate::image_io::Image;
use crate::scene::Scene;
use case::Case;
use judge::{Expectation, Judgement, PixelClass, Preset};
use output::OutputProblem;
use process::{Exit, RendererCommand, Run};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The output format asked of the renderer (the extension of `{out}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OutFormat {
    Png,
    Exr,
    Pfm,
}

impl OutFormat {
    pub fn extension(self) -> &'static str {
        match self {
            OutFormat::Png => "png",
            OutFormat::Exr => "exr",
            OutFormat::Pfm => "pfm",
        }
    }
}

/// How one case went: each way a renderer can fail is its own kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Pass,
    /// A readable image of the right size that the preset does not accept.
    WrongImage,
    WrongSize,
    /// Exited 0 without writing the output file.
    NoOutput,
    /// The output is not a PNG, EXR or PFM image.
    Unreadable,
    /// NaN or infinity in an EXR or PFM.
    NonFinite,
    /// Exited with a non-zero code.
    NonZeroExit,
    /// Killed at the timeout.
    Timeout,
    /// Killed by a signal.
    Crash,
    /// Could not be started at all.
    NotStarted,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::WrongImage => "wrong image",
            Verdict::WrongSize => "wrong size",
            Verdict::NoOutput => "no output",
            Verdict::Unreadable => "unreadable output",
            Verdict::NonFinite => "NaN or infinity",
            Verdict::NonZeroExit => "non-zero exit",
            Verdict::Timeout => "timeout",
            Verdict::Crash => "crash",
            Verdict::NotStarted => "not started",
        }
    }
}

/// What makes two failures the same bug: the verdict kind and its detail (the diagnosed mistake
/// of the catalogue, else the class of the failing pixels; the exit code; the signal). A shrink
/// step is kept only when the smaller case fails with the same identity, so shrinking cannot
/// slip from one bug to another.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Identity {
    pub verdict: Verdict,
    pub detail: String,
}

impl Identity {
    pub fn describe(&self) -> String {
        if self.detail.is_empty() {
            self.verdict.name().to_string()
        } else {
            format!("{}: {}", self.verdict.name(), self.detail)
        }
    }

    /// A short file-name-safe form.
    pub fn slug(&self) -> String {
        let s = format!("{}-{}", self.verdict.name(), self.detail);
        let s: String = s
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '-'
                }
            })
            .collect();
        let mut out = String::new();
        for part in s.split('-').filter(|p| !p.is_empty()) {
            if !out.is_empty() {
                out.push('-');
            }
            out.push_str(part);
        }
        out.chars().take(60).collect()
    }
}

/// Settings of a check run that every case shares.
#[derive(Debug, Clone)]
pub struct Settings {
    pub renderer: RendererCommand,
    pub preset: Preset,
    pub format: OutFormat,
    pub timeout: Duration,
}

/// Time spent per phase of one case.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timing {
    /// Generating and writing the case files (TOML, OBJ, JSON).
    pub generate: f64,
    /// The reference's expectation (renders on the fine grid, intervals).
    pub reference: f64,
    /// The renderer's process, from start to exit.
    pub renderer: f64,
    /// Reading and judging its output (and the diagnosis of a wrong image).
    pub compare: f64,
}

impl std::ops::AddAssign for Timing {
    fn add_assign(&mut self, o: Timing) {
        self.generate += o.generate;
        self.reference += o.reference;
        self.renderer += o.renderer;
        self.compare += o.compare;
    }
}

/// Everything known about one evaluated case.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub identity: Identity,
    /// In words, for people.
    pub message: String,
    pub judgement: Option<Judgement>,
    pub diagnosis: Option<ImageDiagnosis>,
    pub run: Run,
    /// The renderer's image, when it could be read.
    pub image: Option<Image>,
    pub timing: Timing,
}

impl Outcome {
    pub fn passed(&self) -> bool {
        self.identity.verdict == Verdict::Pass
    }
}

/// The paths of a case's files in its directory.
#[derive(Debug, Clone)]
pub struct CaseFiles {
    pub dir: PathBuf,
    pub stem: String,
    pub scene: PathBuf,
    pub json: PathBuf,
    pub out: PathBuf,
}

impl CaseFiles {
    pub fn new(dir: &Path, stem: &str, format: OutFormat) -> CaseFiles {
        CaseFiles {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            scene: dir.join(format!("{stem}.toml")),
            json: dir.join(format!("{stem}.json")),
            out: dir.join(format!("{stem}.out.{}", format.extension())),
        }
    }
}

/// Writes `case` to `files` (TOML, meshes, JSON) and loads it as the loader reads it.
pub fn write_case(case: &Case, files: &CaseFiles) -> Result<Scene, String> {
    std::fs::create_dir_all(&files.dir).map_err(|e| format!("{}: {e}", files.dir.display()))?;
    let scene = case
        .load(&files.dir, &files.stem)
        .map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(&crate::scene::export::to_json(&scene))
        .map_err(|e| e.to_string())?;
    std::fs::write(&files.json, json).map_err(|e| format!("{}: {e}", files.json.display()))?;
    Ok(scene)
}

/// The detail of a wrong image's identity: the diagnosed mistake, else the most telling class
/// of failing pixels (interior before background before edge).
fn wrong_image_detail(j: &Judgement, d: Option<&ImageDiagnosis>) -> String {
    if let Some(m) = d.and_then(|d| d.diagnosis.mistake.clone()) {
        return m;
    }
    let has = |c: PixelClass| j.classes.iter().any(|x| x.0 == c);
    let class = if has(PixelClass::Interior) {
        "interior pixels"
    } else if has(PixelClass::Background) {
        "background pixels"
    } else if has(PixelClass::Edge) {
        "edge pixels"
    } else {
        "pixels"
    };
    format!("unexplained, {class}")
}

/// Runs the renderer on a written case and judges what it wrote.
pub fn evaluate(
    scene: &Scene,
    expectation: &Expectation,
    files: &CaseFiles,
    settings: &Settings,
    diagnose: bool,
) -> Outcome {
    let _ = std::fs::remove_file(&files.out);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let argv = settings
        .renderer
        .argv(&files.scene, &files.json, &files.out, w, h);
    let run = process::run(&argv, &files.dir, &files.stem, settings.timeout);
    let t_compare = Instant::now();
    let mut timing = Timing {
        renderer: run.elapsed.as_secs_f64(),
        ..Default::default()
    };
    let out = |verdict: Verdict, detail: String, message: String, timing: Timing| Outcome {
        identity: Identity { verdict, detail },
        message,
        judgement: None,
        diagnosis: None,
        run: run.clone(),
        image: None,
        timing,
    };
    let stderr = if run.stderr_tail.is_empty() {
        String::new()
    } else {
        format!("; its last words on stderr:\n{}", run.stderr_tail)
    };
    match &run.exit {
        Exit::NotStarted { message } => {
            return out(Verdict::NotStarted, String::new(), message.clone(), timing);
        }
        Exit::Timeout { seconds } => {
            return out(
                Verdict::Timeout,
                String::new(),
                format!("the renderer was still running after {seconds} s and was killed{stderr}"),
                timing,
            );
        }
        Exit::Signal { signal } => {
            let name = process::signal_name(*signal);
            return out(
                Verdict::Crash,
                name.clone(),
                format!("the renderer was killed by {name}{stderr}"),
                timing,
            );
        }
        Exit::Code { code } if *code != 0 => {
            return out(
                Verdict::NonZeroExit,
                format!("exit {code}"),
                format!("the renderer exited with code {code}{stderr}"),
                timing,
            );
        }
        Exit::Code { .. } => {}
    }
    let (image, storage) = match output::read(&files.out, (w, h), scene.render.encoding) {
        Ok(x) => x,
        Err(p) => {
            let verdict = match p {
                OutputProblem::Missing => Verdict::NoOutput,
                OutputProblem::Unreadable { .. } => Verdict::Unreadable,
                OutputProblem::WrongSize { .. } => Verdict::WrongSize,
                OutputProblem::NonFinite { .. } => Verdict::NonFinite,
            };
            // The size is in the message, not the identity: a renderer that writes a fixed size
            // fails every scene the same way.
            let detail = String::new();
            timing.compare = t_compare.elapsed().as_secs_f64();
            return out(verdict, detail, p.describe((w, h)), timing);
        }
    };
    let judgement = expectation.judge(&image, storage);
    let diagnosis = (!judgement.pass && diagnose).then(|| {
        let renders = SceneRenders::new(scene.clone(), scene.render.encoding);
        renders.diagnose(&Codes::of_submission(&image, scene.render.encoding))
    });
    timing.compare = t_compare.elapsed().as_secs_f64();
    let (identity, message) = if judgement.pass {
        (
            Identity {
                verdict: Verdict::Pass,
                detail: String::new(),
            },
            format!(
                "every pixel within the {} preset's intervals",
                settings.preset.name()
            ),
        )
    } else {
        let detail = wrong_image_detail(&judgement, diagnosis.as_ref());
        let what = match &judgement.worst {
            Some(f) => format!(
                "{} of {} pixels outside the {} preset's intervals; the worst {}",
                judgement.failed_pixels,
                judgement.compared_pixels,
                settings.preset.name(),
                f.describe()
            ),
            None => judgement.reasons.join("; "),
        };
        let why = diagnosis
            .as_ref()
            .map(|d| format!(". {}", d.diagnosis.explanation))
            .unwrap_or_default();
        (
            Identity {
                verdict: Verdict::WrongImage,
                detail,
            },
            format!("{what}{why}"),
        )
    };
    Outcome {
        identity,
        message,
        judgement: Some(judgement),
        diagnosis,
        run,
        image: Some(image),
        timing,
    }
}

/// Generates, writes and evaluates case `index` (the files go to `dir/case-INDEX.*`).
pub fn run_case(
    profile: &profile::Profile,
    seed: u64,
    index: u64,
    dir: &Path,
    settings: &Settings,
) -> Result<(Case, Scene, Outcome), String> {
    let t = Instant::now();
    let generated = generate::generate(profile, seed, index);
    let files = CaseFiles::new(dir, &format!("case-{index:05}"), settings.format);
    let scene = write_case(&generated.case, &files)?;
    let t_gen = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let expectation = Expectation::new(&scene, settings.preset);
    let t_ref = t.elapsed().as_secs_f64();
    let mut outcome = evaluate(&scene, &expectation, &files, settings, true);
    outcome.timing.generate = t_gen;
    outcome.timing.reference = t_ref;
    Ok((generated.case, scene, outcome))
}

/// Judges `image` (linear, in memory: stored as f32, no 8-bit quantisation) of `scene` under
/// `preset`; on failure the message gives the failing pixels, the allowed interval and the
/// diagnosis ("specular uses L.V instead of R.V ...: a render with this mistake is 0.000 codes
/// from the submission").
pub fn check_image(scene: &Scene, image: &Image, preset: Preset) -> Result<(), String> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    if (image.width, image.height) != (w, h) {
        return Err(format!(
            "the image is {} x {} pixels; the scene's camera is {w} x {h}",
            image.width, image.height
        ));
    }
    let exp = Expectation::new(scene, preset);
    let j = exp.judge(image, judge::Storage::Float);
    if j.pass {
        return Ok(());
    }
    let d = SceneRenders::new(scene.clone(), scene.render.encoding)
        .diagnose(&Codes::of_submission(image, scene.render.encoding));
    let worst = j
        .worst
        .as_ref()
        .map_or(String::new(), |f| format!("; the worst {}", f.describe()));
    let first = j.first.as_ref().map_or(String::new(), |f| {
        format!("; the first at ({}, {})", f.x, f.y)
    });
    Err(format!(
        "{}: {} of {} pixels outside the {} preset's intervals{worst}{first}. {}",
        d.diagnosis
            .mistake
            .as_deref()
            .unwrap_or("no catalogue mistake"),
        j.failed_pixels,
        j.compared_pixels,
        preset.name(),
        d.diagnosis.explanation
    ))
}

/// Asserts that `image` is what a correct renderer of `preset`'s kind draws for `scene`.
///
/// # Panics
/// When it is not, with [`check_image`]'s message: the diagnosis and the numbers.
///
/// ```
/// use phong_oracle::check::{assert_matches_reference, judge::Preset};
/// use phong_oracle::scene::{SceneFile, parse_str};
/// # let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/scenes/tutorial7.toml")).unwrap();
/// # let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/scenes/tutorial7.toml"));
/// let SceneFile::Scene(scene) = parse_str(&text, path).unwrap() else { unreachable!() };
/// // Your renderer's image, in linear RGB: here the project's f32 rasterizer.
/// let image = phong_oracle::fast::render(&scene, &Default::default()).unwrap();
/// assert_matches_reference(&scene, &image, Preset::F32);
/// // An upside-down image fails, and the message names the mistake.
/// let flipped = image.flipped_y();
/// let err = phong_oracle::check::check_image(&scene, &flipped, Preset::F32).unwrap_err();
/// assert!(err.starts_with("y_flipped"), "{err}");
/// ```
#[track_caller]
pub fn assert_matches_reference(scene: &Scene, image: &Image, preset: Preset) {
    if let Err(e) = check_image(scene, image, preset) {
        panic!("{e}");
    }
}
