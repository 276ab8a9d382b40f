//! `phong-oracle diff REFERENCE TEST [options]`: compare two images (EXR or PNG, any mix).
//!
//! Exit 0 when every gate passes, 1 when one fails, 2 when the images cannot be compared
//! (missing or unreadable file, different sizes, NaN in an EXR, bad option).

use super::Outcome;
use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use phong_oracle::compare::{self, DiffOptions, Source};
use phong_oracle::image_io;
use phong_oracle::scene::Encoding;
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum EncodingArg {
    /// code = round(255 v)
    Linear,
    /// the IEC 61966-2-1 curve
    Srgb,
}

impl From<EncodingArg> for Encoding {
    fn from(e: EncodingArg) -> Self {
        match e {
            EncodingArg::Linear => Encoding::Linear,
            EncodingArg::Srgb => Encoding::Srgb,
        }
    }
}

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The reference image (.exr or .png).
    reference: PathBuf,
    /// The image under test (.exr or .png).
    test: PathBuf,
    /// A pixel fails when its largest channel difference (linear) exceeds A. Default: half an
    /// 8-bit code, 1.961e-3, or 4.455e-3 when a side is an sRGB PNG (the widest sRGB half code).
    #[arg(long, value_name = "A")]
    fail: Option<f64>,
    /// Percent of pixels allowed to fail.
    #[arg(
        long = "fail-percent",
        visible_alias = "failpercent",
        value_name = "P",
        default_value_t = 0.0
    )]
    failpercent: f64,
    /// Fail if any pixel differs by more than H (default: no hard limit).
    #[arg(long = "hard-fail", visible_alias = "hardfail", value_name = "H")]
    hardfail: Option<f64>,
    /// Number of failed pixels always allowed.
    #[arg(
        long = "allow-failures",
        visible_alias = "allowfailures",
        value_name = "N",
        default_value_t = 0
    )]
    allowfailures: usize,
    /// Forgive a failed pixel that matches within PX pixels in both directions.
    #[arg(long, value_name = "PX", default_value_t = 0)]
    edge_tolerance: u32,
    /// Per-pixel variance of the reference (EXR): the statistical Z-test replaces --fail.
    #[arg(long, value_name = "VAR.exr")]
    variance: Option<PathBuf>,
    /// Family-wise significance level of the Z-test (Sidak-corrected per test).
    #[arg(long, value_name = "A", default_value_t = 0.01, requires = "variance")]
    alpha: f64,
    /// Samples per pixel of the test image: the Z-test uses VAR / N (1 = VAR is already the
    /// variance of the pixel estimate).
    #[arg(long, value_name = "N", default_value_t = 1, requires = "variance")]
    spp: u32,
    /// Compare only where the mask is white (red >= 0.5, alpha >= 0.5).
    #[arg(long, value_name = "M.png")]
    mask: Option<PathBuf>,
    /// Write a magma heat map of the difference (with a legend strip below it).
    #[arg(long, value_name = "OUT.png")]
    heatmap: Option<PathBuf>,
    /// The error at the top of the heat map's scale (default: the largest error).
    #[arg(long, value_name = "E", requires = "heatmap")]
    heatmap_scale: Option<f64>,
    /// PNG encoding of both images.
    #[arg(long, value_enum, default_value = "linear")]
    encoding: EncodingArg,
    /// PNG encoding of the reference (overrides --encoding).
    #[arg(long, value_enum)]
    ref_encoding: Option<EncodingArg>,
    /// PNG encoding of the test image (overrides --encoding).
    #[arg(long, value_enum)]
    test_encoding: Option<EncodingArg>,
    /// Compute FLIP (LDR; HDR values are clamped to [0, 1]).
    #[arg(long)]
    flip: bool,
    /// Fail if the mean FLIP exceeds T.
    #[arg(long, value_name = "T")]
    flip_mean: Option<f64>,
    /// Fail if FLIP's weighted percentile P (a fraction, e.g. 0.99) exceeds T.
    #[arg(long, value_name = "P:T", value_parser = percentile_threshold)]
    flip_percentile: Option<(f64, f64)>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    json: bool,
}

fn percentile_threshold(s: &str) -> Result<(f64, f64), String> {
    let (p, t) = s
        .split_once(':')
        .ok_or_else(|| format!("expected P:T (e.g. 0.99:0.05), got \"{s}\""))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("\"{v}\" is not a finite number"))
    };
    Ok((num(p)?, num(t)?))
}

fn spinner() -> ProgressBar {
    let pb = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    pb.set_style(ProgressStyle::with_template("{spinner} {msg} ({elapsed})").expect("template"));
    pb.enable_steady_tick(Duration::from_millis(120));
    pb
}

fn read(path: &Path, encoding: Encoding, what: &str) -> anyhow::Result<image_io::Image> {
    // The message already names the file and the cause; flattening it keeps `{:#}` from
    // printing the I/O cause twice.
    image_io::read(path, encoding).map_err(|e| anyhow::anyhow!("reading the {what}: {e}"))
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    if a.variance.is_some() && a.fail.is_some() {
        bail!("--fail has no effect with --variance: the Z-test replaces the per-pixel threshold");
    }
    let ref_enc: Encoding = a.ref_encoding.unwrap_or(a.encoding).into();
    let test_enc: Encoding = a.test_encoding.unwrap_or(a.encoding).into();
    let pb = spinner();
    pb.set_message("reading images");
    let reference = read(&a.reference, ref_enc, "reference")?;
    let test = read(&a.test, test_enc, "test image")?;
    let mask = match &a.mask {
        Some(p) => Some(read(p, Encoding::Linear, "mask")?),
        None => None,
    };
    let variance = match &a.variance {
        Some(p) => Some(read(p, Encoding::Linear, "variance image")?),
        None => None,
    };
    let fail = a.fail.unwrap_or_else(|| {
        compare::default_fail(
            Source::of(&a.reference, ref_enc),
            Source::of(&a.test, test_enc),
        )
    });
    let opts = DiffOptions {
        fail,
        fail_percent: a.failpercent,
        hard_fail: a.hardfail.unwrap_or(f64::INFINITY),
        allow_failures: a.allowfailures,
        edge_tolerance: a.edge_tolerance,
        variance,
        variance_spp: a.spp,
        alpha: a.alpha,
        mask,
        flip_mean: a.flip_mean,
        flip_percentile: a.flip_percentile,
        compute_flip: a.flip,
    };
    let context = || {
        format!(
            "comparing {} with {}",
            a.test.display(),
            a.reference.display()
        )
    };
    pb.set_message(
        if opts.compute_flip || opts.flip_mean.is_some() || opts.flip_percentile.is_some() {
            "comparing (with FLIP)"
        } else {
            "comparing"
        },
    );
    let report = compare::diff(&reference, &test, &opts).with_context(context)?;
    let heatmap = match &a.heatmap {
        Some(path) => {
            pb.set_message("writing the heat map");
            let scale = compare::write_heatmap(path, &reference, &test, &opts, a.heatmap_scale)
                .with_context(|| format!("writing the heat map {}", path.display()))?;
            Some((path, scale))
        }
        None => None,
    };
    pb.finish_and_clear();
    if a.json {
        let mut v = report.to_json();
        v["reference"] = a.reference.display().to_string().into();
        v["test"] = a.test.display().to_string().into();
        v["heatmap"] = match heatmap {
            Some((p, s)) => serde_json::json!({"path": p.display().to_string(), "scale": s}),
            None => serde_json::Value::Null,
        };
        println!("{}", serde_json::to_string_pretty(&v).context("JSON")?);
    } else {
        println!("reference {}", a.reference.display());
        println!("test      {}", a.test.display());
        print!("{}", report.human());
        if let Some((p, s)) = heatmap {
            println!(
                "  heat map {} (magma: black = 0, yellow = {s:.6e}; grey = not compared, cyan = coverage differs)",
                p.display()
            );
        }
    }
    Ok(if report.pass {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}
