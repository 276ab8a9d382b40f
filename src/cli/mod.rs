//! Command-line glue: one module per subcommand, each parsing its arguments with clap and
//! calling the library. Exit codes (SPEC section 9): 0 pass, 1 fail, 2 error.

mod args;
mod bench;
mod bsp;
mod check;
mod diff;
mod eval;
mod export;
mod generate;
mod grade;
mod render;
mod render_fast;
mod report;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "phong-oracle",
    version,
    about = "What a local-illumination renderer should have drawn."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Per-channel illumination breakdown at one point: ambient, per-light diffuse and specular, total.
    Eval(eval::Args),
    /// BSP tree of a scene or 2D segment exercise and its back-to-front order for one eye.
    Bsp(bsp::Args),
    /// Grade student work: numeric answers, images, BSP orders, whole classes.
    Grade(grade::Args),
    /// Compare two images (EXR/PNG): error statistics, FLIP, edge tolerance, Z-test; idiff-style gates.
    Diff(diff::Args),
    /// Render a scene to an EXR (linear f32, alpha = coverage) or PNG image.
    Render(render::Args),
    /// What accuracy costs in time: every pipeline's median time and error against the truth.
    Bench(bench::Args),
    /// Verify everything on the fixtures: every comparison with its verdict, and an HTML page.
    Report(report::Args),
    /// Generate seeded test scenes (TOML, OBJ and the flattened JSON scene beside each).
    Gen(generate::Args),
    /// Print a scene flattened to JSON: triangles with normals and materials, lights, camera
    /// matrices.
    Export(export::Args),
    /// Test your renderer: run it on generated scenes, shrink each failure, name the mistake.
    Check(check::Args),
}

/// The verdict of a command that ran to the end.
pub(crate) enum Outcome {
    Pass,
    // Constructed by the comparing and grading commands (diff, grade), not by eval or render.
    Fail,
}

/// Prints `text` and a newline on stdout. A closed pipe (`... | head`) ends the output quietly
/// instead of panicking, as command-line tools do.
pub(crate) fn print_stdout(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(a) => eval::run(a),
        Command::Bsp(a) => bsp::run(a),
        Command::Grade(a) => grade::run(a),
        Command::Diff(a) => diff::run(a),
        Command::Render(a) => render::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Report(a) => report::run(a),
        Command::Gen(a) => generate::run(a),
        Command::Export(a) => export::run(a),
        Command::Check(a) => check::run(a),
    };
    match result {
        Ok(Outcome::Pass) => ExitCode::SUCCESS,
        Ok(Outcome::Fail) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
