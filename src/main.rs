//! The `phong-oracle` binary: argument parsing and glue only (see `src/cli/`).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
