//! Running an external renderer: a command template with placeholders, run without a shell in
//! its own process group, with a wall-clock timeout after which the whole group is killed, its
//! standard output and error kept in files beside the case. A renderer can neither hang nor
//! crash the runner: a signal, a non-zero exit and a timeout are verdicts like any other.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use wait_timeout::ChildExt;

/// The placeholders a command template may use.
pub const PLACEHOLDERS: [&str; 5] = ["{scene}", "{json}", "{out}", "{width}", "{height}"];

/// A renderer command: the template split into words as a POSIX shell would (quotes and
/// backslashes), with placeholders substituted word by word, so paths with spaces stay one
/// argument. To use shell features, write `sh -c '...'` yourself.
#[derive(Debug, Clone, PartialEq)]
pub struct RendererCommand {
    pub template: String,
    words: Vec<String>,
}

/// How a renderer run ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Exit {
    /// Exited with this code.
    Code { code: i32 },
    /// Killed by this signal (a crash: SIGSEGV, SIGABRT, ...).
    Signal { signal: i32 },
    /// Still running at the timeout: killed, with its process group.
    Timeout { seconds: f64 },
    /// Could not be started (no such program, not executable).
    NotStarted { message: String },
}

/// One run of the renderer.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub exit: Exit,
    pub elapsed: Duration,
    /// The last lines of its standard error, for the report.
    pub stderr_tail: String,
}

impl RendererCommand {
    /// Parses a template; it must name the output (`{out}`) and either input (`{scene}` or
    /// `{json}`).
    pub fn parse(template: &str) -> Result<RendererCommand, String> {
        let words = shell_words::split(template)
            .map_err(|e| format!("--renderer: cannot split \"{template}\" into words: {e}"))?;
        if words.is_empty() {
            return Err("--renderer: the command is empty".into());
        }
        if !template.contains("{out}") {
            return Err(format!(
                "--renderer: \"{template}\" does not name the output file: put {{out}} where the \
                 renderer takes it (placeholders: {})",
                PLACEHOLDERS.join(" ")
            ));
        }
        if !template.contains("{scene}") && !template.contains("{json}") {
            return Err(format!(
                "--renderer: \"{template}\" names no scene: put {{scene}} (the TOML file) or \
                 {{json}} (the flattened JSON scene) where the renderer takes it"
            ));
        }
        Ok(RendererCommand {
            template: template.to_string(),
            words,
        })
    }

    /// The argument vector for one case.
    pub fn argv(
        &self,
        scene: &Path,
        json: &Path,
        out: &Path,
        width: u32,
        height: u32,
    ) -> Vec<String> {
        let values = [
            scene.display().to_string(),
            json.display().to_string(),
            out.display().to_string(),
            width.to_string(),
            height.to_string(),
        ];
        self.words
            .iter()
            .map(|w| {
                let mut w = w.clone();
                for (p, v) in PLACEHOLDERS.iter().zip(&values) {
                    w = w.replace(p, v);
                }
                w
            })
            .collect()
    }
}

/// The last `n` lines of a file (lossy UTF-8), for reports.
fn tail(path: &Path, n: usize) -> String {
    let Ok(bytes) = std::fs::read(path) else {
        return String::new();
    };
    let text = String::from_utf8_lossy(&bytes[bytes.len().saturating_sub(4096)..]).into_owned();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// Runs `argv` in `dir` with no standard input, its output and error in `dir/{log}.stdout` and
/// `.stderr`, killing its process group at `timeout`.
pub fn run(argv: &[String], dir: &Path, log: &str, timeout: Duration) -> Run {
    let start = Instant::now();
    let out_path = dir.join(format!("{log}.stdout"));
    let err_path = dir.join(format!("{log}.stderr"));
    let not_started = |message: String| Run {
        exit: Exit::NotStarted { message },
        elapsed: start.elapsed(),
        stderr_tail: String::new(),
    };
    let (Ok(out), Ok(err)) = (
        std::fs::File::create(&out_path),
        std::fs::File::create(&err_path),
    ) else {
        return not_started(format!("cannot create the log files in {}", dir.display()));
    };
    let mut cmd = Command::new(&argv[0]);
    cmd.args(&argv[1..])
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .process_group(0);
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => return not_started(format!("cannot start {}: {e}", argv[0])),
    };
    let pgid = child.id() as i32;
    let kill_group = || {
        // SAFETY: kill(2) with a negative pid signals the process group the child leads (it was
        // made its own group by process_group(0)); no memory is involved.
        unsafe {
            libc::kill(-pgid, libc::SIGKILL);
        }
    };
    let status = match child.wait_timeout(timeout) {
        Ok(Some(s)) => Some(s),
        Ok(None) => None,
        Err(e) => {
            kill_group();
            let _ = child.wait();
            return not_started(format!("waiting for the renderer failed: {e}"));
        }
    };
    // Whatever the leader did, nothing it started outlives the case.
    kill_group();
    let exit = match status {
        Some(s) => match (s.code(), s.signal()) {
            (Some(code), _) => Exit::Code { code },
            (None, Some(signal)) => Exit::Signal { signal },
            (None, None) => Exit::Code { code: -1 },
        },
        None => {
            let _ = child.wait();
            Exit::Timeout {
                seconds: timeout.as_secs_f64(),
            }
        }
    };
    Run {
        exit,
        elapsed: start.elapsed(),
        stderr_tail: tail(&err_path, 8),
    }
}

/// The name of a signal, for reports ("SIGSEGV").
pub fn signal_name(sig: i32) -> String {
    let name = match sig {
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGPIPE => "SIGPIPE",
        _ => return format!("signal {sig}"),
    };
    name.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn templates_split_like_a_shell_and_substitute_per_word() {
        let c = RendererCommand::parse(
            "python3 'my renderer.py' {json} -o {out} --size {width}x{height}",
        )
        .unwrap();
        let argv = c.argv(
            Path::new("a b/s.toml"),
            Path::new("a b/s.json"),
            Path::new("o.png"),
            32,
            16,
        );
        assert_eq!(
            argv,
            [
                "python3",
                "my renderer.py",
                "a b/s.json",
                "-o",
                "o.png",
                "--size",
                "32x16"
            ]
        );
        assert!(
            RendererCommand::parse("render {scene}")
                .unwrap_err()
                .contains("{out}")
        );
        assert!(
            RendererCommand::parse("render {out}")
                .unwrap_err()
                .contains("{scene}")
        );
        assert!(RendererCommand::parse("render 'unclosed {out}").is_err());
    }

    #[test]
    fn exits_signals_and_timeouts_are_told_apart() {
        let dir = tempfile::tempdir().unwrap();
        let sh = |s: &str| vec!["sh".to_string(), "-c".to_string(), s.to_string()];
        let t = Duration::from_secs(10);
        assert_eq!(
            run(&sh("exit 3"), dir.path(), "a", t).exit,
            Exit::Code { code: 3 }
        );
        assert_eq!(
            run(&sh("kill -SEGV $$"), dir.path(), "b", t).exit,
            Exit::Signal {
                signal: libc::SIGSEGV
            }
        );
        // A sleeping child of the renderer is killed with it: the run ends at the timeout, not
        // when the child would have.
        let r = run(
            &sh("sleep 30 & sleep 30"),
            dir.path(),
            "c",
            Duration::from_millis(300),
        );
        assert!(matches!(r.exit, Exit::Timeout { .. }));
        assert!(r.elapsed < Duration::from_secs(10), "{:?}", r.elapsed);
        let r = run(&["/nonexistent/renderer".to_string()], dir.path(), "d", t);
        assert!(matches!(r.exit, Exit::NotStarted { .. }));
        let r = run(&sh("echo oops >&2; exit 1"), dir.path(), "e", t);
        assert_eq!(r.stderr_tail, "oops");
    }
}
