//! The `stackstl` command line: parses arguments, calls the library, prints.
//! Exit codes (docs/DESIGN.md §5): 0 certified / check passed, 1 proven no plan / refuted,
//! 2 bad input or usage, 3 unknown.
//!
//! Output hygiene (issues 22 and 25):
//! * every output file is checked before the run ([`check_outputs`]) and written
//!   atomically ([`io::write_atomic`]); when one cannot be written, what it would have
//!   held goes to stdout instead (and what stdout would have shown, to stderr), exit 2;
//! * a closed stdout or stderr (`stackstl … --json | head -c 10`) ends the output
//!   quietly ([`say`], [`note`]); see [`say`] for the exit code;
//! * the run happens on a thread with a large stack ([`STACK`]), a backstop for the
//!   recursive passes over formulas;
//! * input files are read with a size limit ([`io::read_input`], `STACKSTL_MAX_INPUT`).
#![allow(clippy::result_large_err)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use stackstl::certificate;
use stackstl::game::{CheckOptions, Checker, FollowerModel, Verdict};
use stackstl::io;
use stackstl::plot;
use stackstl::problem::Problem;
use stackstl::report::{self, Target};
use stackstl::synth;
use stackstl::verify::{self, VerifyOptions};

/// The `--help` text on exit codes and limits shared by every command (docs/DESIGN.md §5).
const LIMITS_HELP: &str = "\
Input files (problems, plans, traces, certificates) are read up to 64 MiB each; set
STACKSTL_MAX_INPUT (bytes, or with K, M, G: e.g. STACKSTL_MAX_INPUT=512M) to change it.
Output files are checked before the run and written atomically (a temporary file
renamed into place); one that cannot be written leaves the previous file unchanged,
its content is printed on stdout instead, and the exit code is 2.";

const TOP_HELP: &str = "\
Exit codes: 0 certified / check passed, 1 proven no plan / plan refuted,
2 bad input or usage, 3 unknown (timeout, iteration limit, interrupt).
Each command's --help says what its codes mean for it.";

const SYNTH_HELP: &str = "\
Exit codes:
  0  a plan is certified (also when --timeout, --patience or an interrupt stops the
     search after a plan was certified: the summary states the proven bound and gap)
  1  proven: no plan of the requested kind exists
  2  bad input or usage (nothing is run), or an output file could not be written
  3  unknown: no plan certified before the time limit, the iteration limit
     (--max-iters) or an interrupt; the best plan found is reported uncertified";

const CHECK_HELP: &str = "\
Exit codes:
  0  the plan passes (cooperative, antagonistic, or adversarial with --follower adversarial)
  1  the plan is refuted (the counterexample is in the summary and the certificate)
  2  bad input or usage, or an output file could not be written
  3  unknown (--timeout, or a solver answered unknown)";

const VERIFY_HELP: &str = "\
Exit codes:
  0  the certificate is accepted
  1  the certificate is rejected (a claim does not re-check)
  2  bad input or usage, or an output file could not be written
  3  accepted, but the certificate's own verdict is `unknown`";

const PLOT_HELP: &str = "\
Exit codes:
  0  the picture is written
  2  bad input or usage, or the picture could not be written (it is printed on stdout)";

const BENCH_HELP: &str = "\
Exit codes:
  0  the table is printed (each row's verdict is in the table)
  2  bad input or usage, or a run failed";

const ROBUSTNESS_HELP: &str = "\
Exit codes:
  0  the trace satisfies the formula
  1  the trace violates the formula
  2  bad input or usage (also a trace too short for the formula)";

const SIMULATE_HELP: &str = "\
Exit codes:
  0  the trajectory is admissible (inputs and states within their bounds)
  1  the trajectory leaves a bound
  2  bad input or usage";

#[derive(Parser)]
#[command(
    name = "stackstl",
    version,
    about = "Exact Stackelberg STL control synthesis with uncontrollable agents",
    after_help = format!("{TOP_HELP}\n\n{LIMITS_HELP}")
)]
struct Cli {
    /// Z3 resource limit for every query (deterministic, machine-independent; a query
    /// that exhausts it answers `unknown`, exit 3). Default: none (`--timeout` is the
    /// wall-clock backstop). CEGIS's combined-objective step keeps its own budget.
    #[arg(long, global = true)]
    rlimit: Option<u32>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Which {
    Leader,
    Follower,
}

#[derive(Clone, Copy, ValueEnum)]
enum Follower {
    /// Rational followers: best responses (the Stackelberg semantics).
    Rational,
    /// Every admissible follower sequence (classic robust synthesis).
    Adversarial,
}

#[derive(Clone, Copy, ValueEnum)]
enum Encoding {
    /// States as affine functions of the inputs.
    Affine,
    /// States as variables tied by the dynamics.
    StateVars,
}

#[derive(Clone, Copy, ValueEnum)]
enum Solution {
    /// Both kinds; the cheaper certified one is returned, both are reported.
    Auto,
    /// The follower succeeds, and every success keeps the leader's spec.
    Cooperative,
    /// The follower cannot succeed, and the fallback play keeps the leader's spec.
    Antagonistic,
}

#[derive(Clone, Copy, ValueEnum)]
enum Engine {
    /// Exact counterexample-guided synthesis with Z3.
    Cegis,
    /// The exists-forall formula decided by Z3's quantifier procedures (small instances).
    Qe,
    /// The paper's big-M MILP encoding solved by HiGHS in the same CEGIS loop; every
    /// plan it accepts is judged by the exact checker (the soundness cross-check).
    Milp,
}

#[derive(Clone, Copy, ValueEnum)]
enum QeStrategy {
    /// Z3's `qsat` tactic.
    Qsat,
    /// Z3's `qe` tactic, then `smt`.
    Qe,
    /// The default solver (MBQI).
    Mbqi,
}

#[derive(Subcommand)]
enum Command {
    /// Synthesize a certified leader plan.
    #[command(after_help = format!("{SYNTH_HELP}\n\n{LIMITS_HELP}"))]
    Synth {
        /// The problem file (TOML).
        problem: PathBuf,
        /// Which kind of solution.
        #[arg(long, value_enum, default_value = "auto")]
        solution: Solution,
        /// The engine.
        #[arg(long, value_enum, default_value = "cegis")]
        engine: Engine,
        /// Rational followers (Stackelberg, default) or adversarial (robust baseline).
        #[arg(long, value_enum, default_value = "rational")]
        follower: Follower,
        /// Seed of the random initial follower candidates.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Number of random initial follower candidates.
        #[arg(long, default_value_t = 0)]
        samples: usize,
        /// Iteration limit per kind (at least 1; reaching it without a certified plan is
        /// `unknown`, exit 3).
        #[arg(long, default_value_t = 100, value_parser = at_least_one)]
        max_iters: usize,
        /// Once a plan is certified, stop after this many iterations in a row that
        /// improve neither its cost nor the bound (`stalled`, exit 0, the gap stated);
        /// 0 runs to the iteration limit.
        #[arg(long, default_value_t = stackstl::cegis::DEFAULT_PATIENCE)]
        patience: usize,
        /// Wall-clock limit in seconds: the search stops then, with exit 0 if a plan was
        /// certified by then, else `unknown`, exit 3 (the best plan reported uncertified).
        #[arg(long)]
        timeout: Option<f64>,
        /// Write the certificate here.
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Also draw the certificate (as `stackstl plot` does) into this SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
        /// Print the certificate (JSON) instead of the summary.
        #[arg(long)]
        json: bool,
        /// No per-iteration progress on stderr.
        #[arg(long, short = 'q')]
        quiet: bool,
        /// The quantifier procedure of `--engine qe`.
        #[arg(long, value_enum, default_value = "qsat")]
        qe_strategy: QeStrategy,
        /// `--engine qe`: bisect the margin until the bracket is this narrow.
        #[arg(long, default_value = "1/1000")]
        precision: String,
        /// Rebuild the synthesis solver every iteration instead of keeping it (for
        /// measurement: docs/BENCHMARKS.md "Incremental solving or a rebuild per iteration?").
        #[arg(long)]
        no_incremental: bool,
        /// Skip the robust step (a restriction's plan, tried once, or again within growing
        /// budgets; docs/GUIDE.md "How CEGIS converges"), for measurement.
        #[arg(long)]
        no_robust_step: bool,
        /// Start the robust step with its full optimization instead of its local search
        /// (docs/GUIDE.md "How CEGIS converges"), for measurement.
        #[arg(long)]
        no_local_search: bool,
        /// Add counterexamples as fixed follower sequences only, not as sequences that
        /// move with the plan (docs/GUIDE.md "How CEGIS converges"), for measurement.
        #[arg(long)]
        no_tracking: bool,
        /// `--engine milp`: one global big-M (default: per row, the smallest value the
        /// variables' bounds allow).
        #[arg(long)]
        big_m: Option<String>,
        /// `--engine milp`: the strictness gap ε of the atoms' binaries.
        #[arg(long, default_value = "1e-6")]
        epsilon: String,
        /// `--engine milp`: HiGHS' primal and MIP feasibility tolerance.
        #[arg(long, default_value_t = 1e-9)]
        feasibility_tol: f64,
        /// `--engine milp`: HiGHS' relative MIP gap.
        #[arg(long, default_value_t = 1e-9)]
        mip_gap: f64,
        /// `--engine milp`: write every MILP solved as an MPS file into this folder.
        #[arg(long)]
        emit_mps: Option<PathBuf>,
        /// `--engine milp`: when the exact checker refutes a plan the MILP accepted, add
        /// its counterexample to the candidates and go on (default: stop and report).
        #[arg(long)]
        repair: bool,
    },
    /// Exact verdict for a given leader plan: cooperative / antagonistic / refuted.
    #[command(after_help = format!("{CHECK_HELP}\n\n{LIMITS_HELP}"))]
    Check {
        /// The problem file (TOML).
        problem: PathBuf,
        /// The plan: JSON {"leader": [[...], ...]}.
        plan: PathBuf,
        /// Judge against rational (default) or adversarial followers.
        #[arg(long, value_enum, default_value = "rational")]
        follower: Follower,
        /// Write the certificate here.
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Wall-clock limit in seconds (the verdict is then `unknown`, exit 3).
        #[arg(long)]
        timeout: Option<f64>,
        /// Write every solver query as an SMT-LIB2 file into this folder.
        #[arg(long)]
        emit_smt2: Option<PathBuf>,
        /// How states reach the solver: variables tied by the dynamics (default, measured
        /// faster here) or affine functions of the inputs (docs/BENCHMARKS.md "Affine substitution or state variables?").
        #[arg(long, value_enum, default_value = "state-vars")]
        encoding: Encoding,
        /// Print the certificate (JSON) instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// Independent re-check of a certificate against its problem.
    #[command(after_help = format!("{VERIFY_HELP}\n\n{LIMITS_HELP}"))]
    Verify {
        /// The certificate (JSON).
        cert: PathBuf,
        /// The problem file (default: the path recorded in the certificate).
        #[arg(long)]
        problem: Option<PathBuf>,
        /// Also run cvc5 on every UNSAT claim (SMT-LIB2 files in --smt2-dir).
        #[arg(long)]
        second_opinion: bool,
        /// Where to write the SMT-LIB2 files of the UNSAT claims.
        #[arg(long)]
        smt2_dir: Option<PathBuf>,
        /// Write the certificate with the second opinions recorded (`confirmed_by`).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Per-query time limit in seconds.
        #[arg(long)]
        timeout: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Draw a certificate as SVG: regions, trajectories, counterexamples (or `--timeline`).
    #[command(after_help = format!("{PLOT_HELP}\n\n{LIMITS_HELP}"))]
    Plot {
        /// The certificate (JSON).
        cert: PathBuf,
        /// The SVG file to write.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// The problem file (default: the path recorded in the certificate).
        #[arg(long)]
        problem: Option<PathBuf>,
        /// The two coordinates to draw, e.g. `x,y` (state names, or `t` for time).
        /// Default: the first two position-like state names, else the first two states.
        #[arg(long)]
        axes: Option<String>,
        /// Draw each spec's robustness over time instead of the trajectories.
        #[arg(long)]
        timeline: bool,
    },
    /// Benchmark: problems × engines, each run N times (`synth` then `verify`).
    #[command(after_help = format!("{BENCH_HELP}\n\n{LIMITS_HELP}"))]
    Bench {
        /// Problem files or folders (every `*.toml` inside).
        #[arg(required = true)]
        problems: Vec<PathBuf>,
        /// Engines, comma-separated: cegis, milp, qe.
        #[arg(long, default_value = "cegis,milp", value_delimiter = ',')]
        engines: Vec<String>,
        /// Runs per problem and engine.
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// `--solution` values, comma-separated: a row for each.
        #[arg(long, default_value = "auto", value_delimiter = ',')]
        solution: Vec<String>,
        /// `--timeout` of every run, seconds (a run that hits it reports `unknown`, or
        /// its best certified plan, like `synth --timeout`).
        #[arg(long, default_value_t = 30.0)]
        timeout: f64,
        /// `--max-iters` of every run (at least 1).
        #[arg(long, value_parser = at_least_one)]
        max_iters: Option<usize>,
        /// `--patience` of every run (default: synth's).
        #[arg(long)]
        patience: Option<usize>,
        /// Horizon sweep, e.g. `10,25,50,100`: each problem re-run with that horizon.
        #[arg(long, value_delimiter = ',')]
        horizon: Vec<usize>,
        /// Print the rows as JSON.
        #[arg(long, conflicts_with = "markdown")]
        json: bool,
        /// Print a Markdown table (default).
        #[arg(long)]
        markdown: bool,
    },
    /// Exact satisfaction and robustness of a state trace.
    #[command(after_help = format!("{ROBUSTNESS_HELP}\n\n{LIMITS_HELP}"))]
    Robustness {
        /// The problem file (TOML).
        problem: PathBuf,
        /// The trace: CSV with a header of state names, or JSON {"states": [[...], ...]}.
        #[arg(long)]
        trace: PathBuf,
        /// A formula over the problem's state variables and regions.
        #[arg(long, conflicts_with = "spec")]
        formula: Option<String>,
        /// Which of the problem's specs to evaluate (default: leader).
        #[arg(long, value_enum)]
        spec: Option<Which>,
        /// The time to evaluate at.
        #[arg(long, default_value_t = 0)]
        at: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Exact trajectory of a plan.
    #[command(after_help = format!("{SIMULATE_HELP}\n\n{LIMITS_HELP}"))]
    Simulate {
        /// The problem file (TOML).
        problem: PathBuf,
        /// The plan: JSON {"leader": [[...], ...]} (optionally with "follower").
        plan: PathBuf,
        /// A follower sequence file {"follower": [[...], ...]} (default: the plan's, else the fallback).
        #[arg(long)]
        follower: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// A count of at least 1 (`--max-iters 0` would stop before the first iteration).
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1 (0 iterations would do nothing)".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("`{s}` is not a whole number: {e}")),
    }
}

/// A failure to report on stderr with exit code 2.
struct BadInput(String);

impl<E: std::fmt::Display> From<E> for BadInput {
    fn from(e: E) -> BadInput {
        BadInput(e.to_string())
    }
}

/// An error about a whole input file (no line known): `error: …` and the file.
fn located(path: &std::path::Path, e: impl std::fmt::Display) -> BadInput {
    BadInput(format!("error: {e}\n  --> {}", path.display()))
}

fn print_json<T: serde::Serialize>(v: &T) -> Result<(), BadInput> {
    say(&format!("{}\n", serde_json::to_string_pretty(v)?))
}

/// Writes `text` to stdout. A reader that has gone away (`EPIPE`: `… --json | head -c
/// 10`) ends the output quietly: the rest is dropped and the process exits with the
/// code of its outcome, as if the whole text had been read. Rust ignores `SIGPIPE`, so
/// without this `print!` would panic (exit 101); dying of the signal instead (exit
/// 141 in a shell, like `cat`) would hide the verdict's exit code, which is what a
/// script reads. Any other failure to write stdout (a full disk behind `>`) is an
/// error, exit 2.
fn say(text: &str) -> Result<(), BadInput> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(BadInput(format!("error: cannot write to stdout: {e}"))),
    }
}

/// Writes `text` and a newline (if missing) to stderr; a closed stderr is ignored, so
/// that progress lines never stop a run.
fn note(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes());
    if !text.ends_with('\n') {
        let _ = err.write_all(b"\n");
    }
}

/// Checks the output files of a command before anything is run (`(flag, path)`): a
/// missing folder, a read-only one, a path that is a folder — exit 2 at once, so that
/// a long run is not thrown away at its end.
fn check_outputs(outputs: &[(&str, Option<&Path>)]) -> Result<(), BadInput> {
    for (flag, path) in outputs {
        if let Some(path) = path {
            io::check_writable(path).map_err(|why| {
                BadInput(format!(
                    "error: {flag} {}: cannot write there: {why}\n  = note: checked before the run; nothing was run",
                    path.display()
                ))
            })?;
        }
    }
    Ok(())
}

/// Checks an output folder (`--emit-mps`, `--emit-smt2`, `--smt2-dir`): an existing
/// folder must accept new files; a missing one must be creatable (its parent exists).
fn check_output_dir(flag: &str, dir: Option<&Path>) -> Result<(), BadInput> {
    let Some(dir) = dir else { return Ok(()) };
    let bad = |why: String| {
        BadInput(format!(
            "error: {flag} {}: {why}\n  = note: checked before the run; nothing was run",
            dir.display()
        ))
    };
    if dir.exists() && !dir.is_dir() {
        return Err(bad("is a file, not a folder".into()));
    }
    if dir.is_dir() {
        io::check_writable(&dir.join("probe")).map_err(bad)
    } else {
        match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() && !p.is_dir() => Err(bad(format!(
                "its parent folder {} does not exist",
                p.display()
            ))),
            _ => Ok(()),
        }
    }
}

/// Prints on stdout the content of an output file that could not be written (`why`);
/// the error to report.
fn instead(content: &str, why: String) -> BadInput {
    match say(content) {
        Ok(()) => BadInput(why),
        Err(BadInput(e)) => BadInput(format!("{why}\n{e}")),
    }
}

/// Writes an output file atomically; on failure the message, which says where its
/// content went instead (`instead`).
fn write_output(path: &Path, bytes: &[u8], instead: &str) -> Result<(), String> {
    io::write_atomic(path, bytes).map_err(|e| {
        let kept = if path.exists() {
            " (the previous file is unchanged)"
        } else {
            ""
        };
        format!(
            "error: cannot write {}: {e}{kept}; {instead}",
            path.display()
        )
    })
}

fn timeout(t: Option<f64>) -> Result<Option<std::time::Duration>, BadInput> {
    match t {
        None => Ok(None),
        Some(s) if s.is_finite() && s > 0.0 && s < 1e9 => {
            Ok(Some(std::time::Duration::from_secs_f64(s)))
        }
        Some(s) => Err(BadInput(format!(
            "error: --timeout must be a positive number of seconds, found {s}"
        ))),
    }
}

/// Writes a synthesis certificate (`-o`, `--svg`), prints it or the summary; the exit code.
fn emit_synthesis(
    cert: &certificate::Certificate,
    output: Option<PathBuf>,
    svg: Option<(PathBuf, &Problem)>,
    json: bool,
    summary: &str,
) -> Result<u8, BadInput> {
    emit(cert, output, svg, json, summary)?;
    Ok(match cert.verdict.as_str() {
        "no-plan" => 1,
        "unknown" => 3,
        _ => 0,
    })
}

/// Writes a certificate (`-o`) and its picture (`--svg`), then prints the certificate
/// (`--json`) or the summary. When the certificate cannot be written it is printed on
/// stdout instead (the summary then goes to stderr) and the result is exit 2; when the
/// picture cannot be, the message says how to draw it again from the certificate.
fn emit(
    cert: &certificate::Certificate,
    output: Option<PathBuf>,
    svg: Option<(PathBuf, &Problem)>,
    json: bool,
    summary: &str,
) -> Result<(), BadInput> {
    let text = cert.to_json();
    let mut failures = Vec::new();
    let mut cert_on_stdout = json;
    if let Some(out) = &output {
        if let Err(m) = write_output(
            out,
            text.as_bytes(),
            "the certificate is printed on stdout instead",
        ) {
            failures.push(m);
            cert_on_stdout = true;
        }
    }
    if let Some((path, p)) = svg {
        let again = match &output {
            Some(o) if failures.is_empty() => {
                format!("draw it again with `stackstl plot {} -o FILE`", o.display())
            }
            _ => "draw it again with `stackstl plot CERT -o FILE` from the certificate".into(),
        };
        match render_plot(p, cert, None, false) {
            Ok(picture) => {
                if let Err(m) = write_output(&path, picture.as_bytes(), &again) {
                    failures.push(m);
                }
            }
            Err(BadInput(m)) => failures.push(m),
        }
    }
    let printed = if cert_on_stdout {
        if !json {
            note(summary);
        }
        say(&text)
    } else {
        say(summary)
    };
    if let Err(BadInput(m)) = printed {
        failures.push(m);
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(BadInput(failures.join("\n")))
    }
}

/// A positive rational option (`--precision`).
fn positive_rational(flag: &str, text: &str) -> Result<stackstl::rational::Rat, BadInput> {
    stackstl::rational::parse_rational(text)
        .ok()
        .filter(|r| r > &stackstl::rational::int(0))
        .ok_or_else(|| {
            BadInput(format!(
                "error: {flag} must be a positive number, found `{text}`"
            ))
        })
}

fn milp_options(
    big_m: Option<String>,
    epsilon: &str,
    feasibility_tol: f64,
    mip_gap: f64,
    emit_mps: Option<PathBuf>,
) -> Result<stackstl::milp::MilpOptions, BadInput> {
    let num = |flag: &str, v: &str| {
        stackstl::rational::parse_rational(v)
            .map_err(|e| BadInput(format!("error: {flag} `{v}`: {e}")))
    };
    let positive = |flag: &str, x: f64| {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(BadInput(format!(
                "error: {flag} must be a positive number (got {x})"
            )))
        }
    };
    Ok(stackstl::milp::MilpOptions {
        big_m: big_m.map(|m| num("--big-m", &m)).transpose()?,
        epsilon: num("--epsilon", epsilon)?,
        feasibility_tolerance: positive("--feasibility-tol", feasibility_tol)?,
        mip_rel_gap: positive("--mip-gap", mip_gap)?,
        emit_mps,
    })
}

/// The problem of a certificate: `--problem`, else the recorded path, else that path
/// relative to the certificate's folder.
fn problem_of(cert: &std::path::Path, given: Option<PathBuf>, recorded: &str) -> PathBuf {
    match given {
        Some(p) => p,
        None => {
            let recorded = PathBuf::from(recorded);
            let beside = cert.parent().map(|d| d.join(&recorded));
            match beside {
                Some(b) if !recorded.exists() && b.exists() => b,
                _ => recorded,
            }
        }
    }
}

/// The picture of a certificate (`plot`, `synth --svg`), as SVG text.
fn render_plot(
    p: &Problem,
    cert: &certificate::Certificate,
    axes: Option<&str>,
    timeline: bool,
) -> Result<String, BadInput> {
    let bad = |e: plot::PlotError| BadInput(format!("error: {e}"));
    let opts = plot::PlotOptions {
        axes: axes.map(plot::parse_axes).transpose().map_err(bad)?,
        ..plot::PlotOptions::default()
    };
    if timeline {
        plot::timeline_svg(p, cert, &opts)
    } else {
        plot::trajectories_svg(p, cert, &opts)
    }
    .map_err(bad)
}

fn exit_code(v: Verdict) -> u8 {
    match v {
        Verdict::Cooperative | Verdict::Antagonistic | Verdict::Adversarial => 0,
        Verdict::Refuted => 1,
        Verdict::Unknown => 3,
    }
}

fn run(cli: Cli) -> Result<u8, BadInput> {
    if let Some(r) = cli.rlimit {
        z3::set_global_param("rlimit", &r.to_string());
    }
    if matches!(cli.command, Command::Synth { .. }) {
        // SIGINT: stop after the current step and report (stackstl::interrupt)
        let _ = stackstl::interrupt::install();
    }
    match cli.command {
        Command::Synth {
            problem,
            solution,
            engine,
            follower,
            seed,
            samples,
            max_iters,
            patience,
            timeout: t,
            output,
            svg,
            json,
            quiet,
            qe_strategy,
            precision,
            no_incremental,
            no_robust_step,
            no_local_search,
            no_tracking,
            big_m,
            epsilon,
            feasibility_tol,
            mip_gap,
            emit_mps,
            repair,
        } => {
            check_outputs(&[("-o", output.as_deref()), ("--svg", svg.as_deref())])?;
            let engine = match engine {
                Engine::Cegis => synth::Engine::Cegis,
                Engine::Milp => {
                    check_output_dir("--emit-mps", emit_mps.as_deref())?;
                    let opts = milp_options(big_m, &epsilon, feasibility_tol, mip_gap, emit_mps)?;
                    synth::Engine::Milp(opts)
                }
                Engine::Qe => synth::Engine::Qe {
                    strategy: match qe_strategy {
                        QeStrategy::Qsat => stackstl::qe::Strategy::Qsat,
                        QeStrategy::Qe => stackstl::qe::Strategy::QeSmt,
                        QeStrategy::Mbqi => stackstl::qe::Strategy::Mbqi,
                    },
                    precision: positive_rational("--precision", &precision)?,
                },
            };
            let p = load_problem(&problem)?;
            let opts = synth::SynthOptions {
                solution: match (follower, solution) {
                    (Follower::Adversarial, _) => synth::Solution::Adversarial,
                    (Follower::Rational, Solution::Auto) => synth::Solution::Auto,
                    (Follower::Rational, Solution::Cooperative) => synth::Solution::Cooperative,
                    (Follower::Rational, Solution::Antagonistic) => synth::Solution::Antagonistic,
                },
                engine,
                timeout: timeout(t)?,
                loop_options: synth::LoopOptions {
                    seed,
                    samples,
                    max_iters,
                    patience,
                    incremental: !no_incremental,
                    robust_step: !no_robust_step,
                    local_search: !no_local_search,
                    tracking: !no_tracking,
                    repair,
                },
            };
            let progress = |kind, it: &_| {
                if !quiet {
                    note(&report::progress_line(kind, it));
                }
            };
            let run =
                synth::run(&p, &opts, progress).map_err(|e| BadInput(format!("error: {e}")))?;
            let mut cert = certificate::from_run(&p, &run);
            cert.milp = certificate::milp_record(&cert, &run);
            for d in cert.milp.iter().flat_map(|m| &m.disagreements) {
                note(&format!(
                    "SOUNDNESS: MILP and exact check disagree ({}, iteration {}): {}",
                    d.kind, d.iteration, d.what
                ));
            }
            let summary = report::synth_summary(&p, &cert, &run);
            emit_synthesis(&cert, output, svg.map(|s| (s, &p)), json, &summary)
        }
        Command::Check {
            problem,
            plan,
            follower,
            output,
            timeout: t,
            emit_smt2,
            encoding,
            json,
        } => {
            check_outputs(&[("-o", output.as_deref())])?;
            check_output_dir("--emit-smt2", emit_smt2.as_deref())?;
            let p = load_problem(&problem)?;
            let plan_path = plan;
            let plan = io::load_plan(&plan_path)?;
            let model = match follower {
                Follower::Rational => FollowerModel::Rational,
                Follower::Adversarial => FollowerModel::Adversarial,
            };
            let opts = CheckOptions {
                follower: model,
                timeout: timeout(t)?,
                emit_smt2,
                states: match encoding {
                    Encoding::Affine => stackstl::encode::StateEncoding::Affine,
                    Encoding::StateVars => stackstl::encode::StateEncoding::Variables,
                },
            };
            let r = Checker::new(&p)
                .check(&plan.leader, &opts)
                .map_err(|e| match e {
                    stackstl::game::CheckError::Shape(s) => located(&plan_path, s),
                    other => BadInput(format!("error: {other}")),
                })?;
            let cert = certificate::from_check(&p, &r, model, "check", 0);
            emit(&cert, output, None, json, &report::check_summary(&p, &cert))?;
            Ok(exit_code(r.verdict))
        }
        Command::Verify {
            cert,
            problem,
            second_opinion,
            smt2_dir,
            output,
            timeout: t,
            json,
        } => {
            check_outputs(&[("-o", output.as_deref())])?;
            check_output_dir("--smt2-dir", smt2_dir.as_deref())?;
            let mut c = load_certificate(&cert)?;
            let path = problem_of(&cert, problem, &c.problem.path);
            let p = load_problem(&path)?;
            let opts = VerifyOptions {
                second_opinion,
                smt2_dir,
                timeout: timeout(t)?,
            };
            let v = verify::verify(&p, &c, &opts);
            let report = if json {
                format!(
                    "{}\n",
                    serde_json::to_string_pretty(&report::verification_json(&v))?
                )
            } else {
                report::verification_summary(&v)
            };
            if let Some(out) = output {
                for (claim, check) in c.claims.iter_mut().zip(&v.claims) {
                    claim.confirmed_by.clone_from(&check.confirmed_by);
                }
                let text = c.to_json();
                if let Err(m) = write_output(
                    &out,
                    text.as_bytes(),
                    "the certificate is printed on stdout instead (the report on stderr)",
                ) {
                    note(&report);
                    return Err(instead(&text, m));
                }
            }
            say(&report)?;
            Ok(if !v.accepted() {
                1
            } else if v.verdict == "unknown" {
                3
            } else {
                0
            })
        }
        Command::Bench {
            problems,
            engines,
            runs,
            solution,
            timeout,
            max_iters,
            patience,
            horizon,
            json,
            markdown: _,
        } => {
            for e in &engines {
                if !matches!(e.as_str(), "cegis" | "milp" | "qe") {
                    return Err(BadInput(format!(
                        "error: unknown engine `{e}` (expected cegis, milp or qe)"
                    )));
                }
            }
            for s in &solution {
                if !matches!(s.as_str(), "auto" | "cooperative" | "antagonistic") {
                    return Err(BadInput(format!(
                        "error: --solution `{s}` (expected auto, cooperative or antagonistic)"
                    )));
                }
            }
            let opts = stackstl::bench::BenchOptions {
                problems,
                engines,
                runs,
                solutions: solution,
                timeout: Some(timeout),
                max_iters,
                patience,
                horizons: horizon,
                exe: std::env::current_exe().map_err(|e| format!("error: {e}"))?,
            };
            let rows = stackstl::bench::run(&opts, |r| {
                note(&format!(
                    "{} / {} / {}: {} in {:.2} s (median of {})",
                    r.problem, r.solution, r.engine, r.verdict, r.median_s, r.runs
                ))
            })
            .map_err(BadInput)?;
            if json {
                print_json(&rows)?;
            } else {
                say(&stackstl::bench::markdown(&rows))?;
            }
            Ok(0)
        }
        Command::Plot {
            cert,
            output,
            problem,
            axes,
            timeline,
        } => {
            check_outputs(&[("-o", Some(&output))])?;
            let c = load_certificate(&cert)?;
            let path = problem_of(&cert, problem, &c.problem.path);
            let p = load_problem(&path)?;
            if p.source.sha256 != c.problem.sha256 {
                note(&format!(
                    "warning: {} is not the file the certificate was made for (SHA-256 differs)",
                    path.display()
                ));
            }
            let svg = render_plot(&p, &c, axes.as_deref(), timeline)
                .map_err(|BadInput(m)| BadInput(format!("{m}\n  --> {}", cert.display())))?;
            if let Err(m) = write_output(
                &output,
                svg.as_bytes(),
                "the picture is printed on stdout instead",
            ) {
                return Err(instead(&svg, m));
            }
            Ok(0)
        }
        Command::Robustness {
            problem,
            trace,
            formula,
            spec,
            at,
            json,
        } => {
            let p = load_problem(&problem)?;
            let trace_path = trace;
            let trace = io::load_trace(&trace_path, &p)?;
            let target = match (formula, spec) {
                (Some(text), _) => {
                    let core = p.formula(&text)?;
                    Target::Formula(text, core)
                }
                (None, Some(Which::Follower)) => Target::Follower,
                (None, _) => Target::Leader,
            };
            let r =
                report::robustness(&p, &trace, &target, at).map_err(|e| located(&trace_path, e))?;
            if json {
                print_json(&r)?;
            } else {
                say(&r.human())?;
            }
            Ok(if r.satisfied { 0 } else { 1 })
        }
        Command::Simulate {
            problem,
            plan,
            follower,
            json,
        } => {
            let p = load_problem(&problem)?;
            let plan_path = plan;
            let plan = io::load_plan(&plan_path)?;
            let (uf, source) = match (follower, plan.follower) {
                (Some(f), _) => (io::load_follower(&f)?, "file"),
                (None, Some(f)) => (f, "plan"),
                (None, None) => (p.fallback.clone(), "fallback"),
            };
            let r = report::simulate(&p, &plan.leader, &uf, source)
                .map_err(|e| located(&plan_path, e))?;
            if json {
                print_json(&r)?;
            } else {
                say(&r.human())?;
            }
            Ok(if r.admissible { 0 } else { 1 })
        }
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
    Ok(Problem::from_toml(&path.display().to_string(), &text)?)
}

/// Reads a certificate (`verify::load_certificate`: the size limit and the duplicate-key
/// check of every JSON input).
fn load_certificate(path: &Path) -> Result<certificate::Certificate, BadInput> {
    Ok(verify::load_certificate(path)?)
}

/// The stack of the thread that runs the command: 256 MiB of address space, of which
/// only what is touched is ever committed. The parser bounds nesting, and `&`/`|`
/// chains become n-ary nodes, but recursive passes over formulas (resolution through
/// nested regions, NNF, the encoders, the drop of a parsed chain) can still go deep on
/// legal input; the main thread's 8 MiB would overflow (exit 134) where this does not.
const STACK: usize = 256 << 20;

fn main() -> ExitCode {
    ignore_sigxfsz();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = std::thread::Builder::new()
        .name("stackstl".into())
        .stack_size(STACK)
        .spawn(move || input_limit().and_then(|()| run(cli)))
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

/// Sets the input size limit from `STACKSTL_MAX_INPUT` (default 64 MiB).
fn input_limit() -> Result<(), BadInput> {
    match std::env::var(io::INPUT_LIMIT_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(()),
        Err(e) => Err(BadInput(format!("error: {}: {e}", io::INPUT_LIMIT_ENV))),
        Ok(v) => {
            let b = io::parse_size(&v)
                .map_err(|e| BadInput(format!("error: {}: {e}", io::INPUT_LIMIT_ENV)))?;
            io::set_input_limit(b);
            Ok(())
        }
    }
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
