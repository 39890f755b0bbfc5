//! The `stackstl` command line: parses arguments, calls the library, prints.
//! Exit codes (docs/DESIGN.md §5): 0 certified / check passed, 1 proven no plan / refuted,
//! 2 bad input or usage, 3 unknown. `args.rs` is the grammar (clap), `commands.rs` one
//! function per command, `output.rs` what is printed and written; this file starts the
//! worker thread and dispatches.
//!
//! Output hygiene (issues 22 and 25):
//! * every output file is checked before the run ([`output::check_outputs`]) and written
//!   atomically ([`io::write_atomic`]); when one cannot be written, what it would have
//!   held goes to stdout instead (and what stdout would have shown, to stderr), exit 2;
//! * a closed stdout or stderr (`stackstl … --json | head -c 10`) ends the output
//!   quietly ([`output::say`], [`output::note`]); see [`output::say`] for the exit code;
//! * the run happens on a thread with a large stack ([`STACK`]), a backstop for the
//!   recursive passes over formulas;
//! * input files are read with a size limit ([`io::read_input`], `--max-input`).
#![allow(clippy::result_large_err)]

mod args;
mod commands;
mod inputs;
mod mpc;
mod output;
mod relevance;

use clap::{CommandFactory, FromArgMatches};
use stackstl::certificate;
use stackstl::io;
use stackstl::problem::Problem;
use stackstl::verify;
use std::path::Path;
use std::process::ExitCode;

use args::{Cli, Command};
use commands::*;
use output::*;

/// Runs the parsed command: its exit code, or bad input (exit 2).
fn run(cli: Cli) -> Result<u8, BadInput> {
    if let Some(r) = cli.rlimit {
        z3::set_global_param("rlimit", &r.to_string());
    }
    if matches!(
        cli.command,
        Command::Synth { .. } | Command::Mpc { .. } | Command::Sweep { .. }
    ) {
        // SIGINT: stop after the current step and report (stackstl::interrupt)
        let _ = stackstl::interrupt::install();
    }
    match cli.command {
        Command::Synth(args) => synth(args),
        Command::Check(args) => check(args),
        Command::Verify(args) => verify(args),
        Command::Bench(args) => bench(args),
        Command::Plot(args) => plot(args),
        Command::Robustness(args) => robustness(args),
        Command::Simulate(args) => simulate(args),
        Command::Parse(args) => parse(args),
        Command::Mpc(args) => mpc::mpc(args),
        Command::Sweep(args) => sweep(args),
    }
}

/// Reads and validates a problem file, with the input size limit ([`io::read_input`]).
fn load_problem(path: &Path) -> Result<Problem, BadInput> {
    use stackstl::problem::{ProblemError, ProblemErrorKind};
    // worded as `Problem::load` words it: "cannot read the problem file: …"
    let text = io::read_input(path).map_err(|e| ProblemError {
        kind: ProblemErrorKind::Io(match e.kind {
            io::InputErrorKind::Io(why) => why,
            other => other.to_string(),
        }),
        at: e.at,
        help: e.help,
    })?;
    let p = Problem::from_toml(&path.display().to_string(), &text)?;
    // on stderr, for every command: stdout (and its JSON) and the exit code stay as they are
    for w in &p.warnings {
        note(&w.to_string());
    }
    Ok(p)
}

/// Reads a certificate (`verify::load_certificate`: the size limit and the duplicate-key
/// check of every JSON input).
fn load_certificate(path: &Path) -> Result<certificate::Certificate, BadInput> {
    Ok(verify::load_certificate(path)?)
}

/// The stack of the thread that runs the command ([`stackstl::interrupt::RUN_STACK`]).
const STACK: usize = stackstl::interrupt::RUN_STACK;

fn main() -> ExitCode {
    ignore_sigxfsz();
    let parsed = Cli::command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m).map(|c| (c, m)));
    let cli = match parsed {
        Ok((c, m)) => {
            if let Some(("synth", s)) = m.subcommand() {
                for w in relevance::synth_warnings(s) {
                    note(&w);
                }
            }
            c
        }
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = std::thread::Builder::new()
        .name("stackstl".into())
        .stack_size(STACK)
        .spawn(move || limits(&cli).and_then(|()| run(cli)))
        .map_err(|e| BadInput(format!("error: cannot start the worker thread: {e}")))
        .and_then(|h| match h.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        });
    match result {
        Ok(code) => ExitCode::from(code),
        Err(BadInput(msg)) => {
            note(&msg);
            ExitCode::from(2)
        }
    }
}

/// Sets the input size limit (default 64 MiB) and the memory limit (default half the
/// machine's memory): from `--max-input` and `--max-memory`, else from
/// `STACKSTL_MAX_INPUT` and `STACKSTL_MAX_MEMORY`. A size that does not parse is bad
/// input, named by where it came from.
fn limits(cli: &Cli) -> Result<(), BadInput> {
    use stackstl::interrupt::{set_memory_limit_by, MEMORY_ENV};
    let size = |flag: &Option<String>, flag_name: &'static str, var: &'static str| {
        let (text, from) = match flag {
            Some(v) => (v.clone(), flag_name),
            None => match std::env::var(var) {
                Err(std::env::VarError::NotPresent) => return Ok(None),
                Err(e) => return Err(BadInput(format!("error: {var}: {e}"))),
                Ok(v) => (v, var),
            },
        };
        io::parse_size(&text)
            .map(|bytes| Some((bytes, from)))
            .map_err(|e| BadInput(format!("error: {from}: {e}")))
    };
    if let Some((bytes, _)) = size(&cli.max_input, "--max-input", io::INPUT_LIMIT_ENV)? {
        io::set_input_limit(bytes);
    }
    if let Some((bytes, from)) = size(&cli.max_memory, "--max-memory", MEMORY_ENV)? {
        set_memory_limit_by(bytes, from);
    }
    Ok(())
}

/// Ignores `SIGXFSZ`, so that a write past the file-size limit (`ulimit -f`) fails with
/// `EFBIG` — which [`io::write_atomic`] turns into "the previous file is unchanged, the
/// content is on stdout" — instead of killing the process with a half-written file.
#[cfg(unix)]
#[allow(unsafe_code)]
fn ignore_sigxfsz() {
    // SAFETY: `signal` with `SIG_IGN` installs no handler code; it is called once, at
    // the start of `main`, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

#[cfg(not(unix))]
fn ignore_sigxfsz() {}
