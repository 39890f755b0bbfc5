//! The `stackstl` command line: parses arguments, calls the library, prints.
//! Exit codes (DESIGN §5): 0 certified / check passed, 1 proven no plan / refuted,
//! 2 bad input or usage, 3 unknown.
#![allow(clippy::result_large_err)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use stackstl::cegis::{Cegis, Kind};
use stackstl::certificate;
use stackstl::game::{CheckOptions, Checker, FollowerModel, Verdict};
use stackstl::io;
use stackstl::plot;
use stackstl::problem::Problem;
use stackstl::report::{self, Target};
use stackstl::verify::{self, VerifyOptions};

#[derive(Parser)]
#[command(
    name = "stackstl",
    version,
    about = "Exact Stackelberg STL control synthesis with uncontrollable agents"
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
        /// Iteration limit per kind.
        #[arg(long, default_value_t = 100)]
        max_iters: usize,
        /// Once a plan is certified, stop after this many iterations in a row that
        /// improve neither its cost nor the bound (`stalled`, exit 0, the gap stated);
        /// 0 runs to the iteration limit.
        #[arg(long, default_value_t = stackstl::cegis::DEFAULT_PATIENCE)]
        patience: usize,
        /// Wall-clock limit in seconds (then `unknown`, exit 3, best plan uncertified).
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
        /// measurement: README "Incremental solving").
        #[arg(long)]
        no_incremental: bool,
        /// Skip the robust step (a restriction's plan, tried once, or again within growing
        /// budgets; README "How CEGIS converges"), for measurement.
        #[arg(long)]
        no_robust_step: bool,
        /// Start the robust step with its full optimization instead of its local search
        /// (README "How CEGIS converges"), for measurement.
        #[arg(long)]
        no_local_search: bool,
        /// Add counterexamples as fixed follower sequences only, not as sequences that
        /// move with the plan (README "How CEGIS converges"), for measurement.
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
        /// faster here) or affine functions of the inputs (README "Encodings").
        #[arg(long, value_enum, default_value = "state-vars")]
        encoding: Encoding,
        /// Print the certificate (JSON) instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// Independent re-check of a certificate against its problem.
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
        /// `--max-iters` of every run.
        #[arg(long)]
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
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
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

/// Writes a synthesis certificate (`-o`), prints it or the summary; the exit code.
fn emit_synthesis(
    cert: &certificate::Certificate,
    output: Option<PathBuf>,
    json: bool,
    summary: &str,
) -> Result<u8, BadInput> {
    emit(cert, output, json, summary)?;
    Ok(match cert.verdict.as_str() {
        "no-plan" => 1,
        "unknown" => 3,
        _ => 0,
    })
}

/// Writes a certificate (`-o`), then prints it (`--json`) or the summary.
fn emit(
    cert: &certificate::Certificate,
    output: Option<PathBuf>,
    json: bool,
    summary: &str,
) -> Result<(), BadInput> {
    if let Some(out) = output {
        std::fs::write(&out, cert.to_json())
            .map_err(|e| format!("error: cannot write {}: {e}", out.display()))?;
    }
    if json {
        print!("{}", cert.to_json());
    } else {
        print!("{summary}");
    }
    Ok(())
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

/// Writes the picture of a certificate (`plot`, `synth --svg`).
fn write_plot(
    p: &Problem,
    cert: &certificate::Certificate,
    out: &std::path::Path,
    axes: Option<&str>,
    timeline: bool,
) -> Result<(), BadInput> {
    let bad = |e: plot::PlotError| BadInput(format!("error: {e}"));
    let opts = plot::PlotOptions {
        axes: axes.map(plot::parse_axes).transpose().map_err(bad)?,
        ..plot::PlotOptions::default()
    };
    let svg = if timeline {
        plot::timeline_svg(p, cert, &opts)
    } else {
        plot::trajectories_svg(p, cert, &opts)
    }
    .map_err(bad)?;
    std::fs::write(out, svg).map_err(|e| format!("error: cannot write {}: {e}", out.display()))?;
    Ok(())
}

/// The time limit of the `i`-th of `n` kinds: an equal share of what is left, so that
/// under `auto` the first kind cannot starve the second (what one leaves unused goes on).
fn share(
    limit: Option<std::time::Duration>,
    start: std::time::Instant,
    i: u32,
    n: u32,
) -> Option<std::time::Duration> {
    limit.map(|l| l.saturating_sub(start.elapsed()) / (n - i).max(1))
}

fn kinds_of(follower: Follower, solution: Solution) -> Vec<Kind> {
    match (follower, solution) {
        (Follower::Adversarial, _) => vec![Kind::Adversarial],
        (Follower::Rational, Solution::Auto) => vec![Kind::Cooperative, Kind::Antagonistic],
        (Follower::Rational, Solution::Cooperative) => vec![Kind::Cooperative],
        (Follower::Rational, Solution::Antagonistic) => vec![Kind::Antagonistic],
    }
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
            engine: Engine::Qe,
            follower,
            timeout: t,
            output,
            svg,
            json,
            qe_strategy,
            precision,
            ..
        } => {
            let p = Problem::load(&problem)?;
            let start = std::time::Instant::now();
            let prec = stackstl::rational::parse_rational(&precision)
                .ok()
                .filter(|r| r > &stackstl::rational::int(0))
                .ok_or_else(|| {
                    BadInput(format!(
                        "error: --precision must be a positive number, found `{precision}`"
                    ))
                })?;
            let limit = timeout(t)?;
            let kinds = kinds_of(follower, solution);
            let mut outcomes = Vec::new();
            let n = kinds.len() as u32;
            for (i, k) in kinds.into_iter().enumerate() {
                let left = share(limit, start, i as u32, n);
                let engine = stackstl::qe::Qe::new(&p)
                    .with_precision(prec.clone())
                    .with_timeout(left)
                    .with_strategy(match qe_strategy {
                        QeStrategy::Qsat => stackstl::qe::Strategy::Qsat,
                        QeStrategy::Qe => stackstl::qe::Strategy::QeSmt,
                        QeStrategy::Mbqi => stackstl::qe::Strategy::Mbqi,
                    });
                outcomes.push(engine.run(k));
            }
            let refs: Vec<_> = outcomes.iter().collect();
            let auto = matches!(solution, Solution::Auto) && matches!(follower, Follower::Rational);
            let cert = certificate::from_qe(&p, &refs, auto, start.elapsed().as_millis() as u64);
            let summary = report::qe_summary(&p, &cert, &refs);
            if let Some(svg) = svg {
                write_plot(&p, &cert, &svg, None, false)?;
            }
            emit_synthesis(&cert, output, json, &summary)
        }
        Command::Synth {
            problem,
            solution,
            engine: engine @ (Engine::Cegis | Engine::Milp),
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
            ..
        } => {
            let milp = match engine {
                Engine::Milp => Some(milp_options(
                    big_m,
                    &epsilon,
                    feasibility_tol,
                    mip_gap,
                    emit_mps,
                )?),
                _ => None,
            };
            let p = Problem::load(&problem)?;
            let start = std::time::Instant::now();
            let kinds = kinds_of(follower, solution);
            let limit = timeout(t)?;
            let mut engine = Cegis::new(&p)
                .with_seed(seed)
                .with_samples(samples)
                .with_iter_limit(max_iters)
                .with_patience(Some(patience))
                .with_incremental(!no_incremental)
                .with_robust_step(!no_robust_step)
                .with_local_search(!no_local_search)
                .with_tracking(!no_tracking)
                .with_repair(repair)
                .with_progress(move |kind, it| {
                    if !quiet {
                        eprintln!("{}", report::progress_line(kind, it));
                    }
                });
            let sample_set = engine.samples();
            let mut outcomes = Vec::new();
            let mut solves = Vec::new();
            let n = kinds.len() as u32;
            for (i, k) in kinds.into_iter().enumerate() {
                let left = share(limit, start, i as u32, n);
                engine = engine.with_timeout(left);
                match &milp {
                    None => outcomes.push(engine.run(k)),
                    Some(opts) => {
                        let (o, s) = engine
                            .run_milp(k, opts)
                            .map_err(|e| BadInput(format!("error: {e}")))?;
                        outcomes.push(o);
                        solves.push(s);
                    }
                }
            }
            let refs: Vec<_> = outcomes.iter().collect();
            let auto = matches!(solution, Solution::Auto) && matches!(follower, Follower::Rational);
            let mut cert = certificate::from_synthesis(
                &p,
                &refs,
                &sample_set,
                auto,
                start.elapsed().as_millis() as u64,
            );
            if let Some(opts) = &milp {
                let runs: Vec<_> = outcomes
                    .iter()
                    .zip(&solves)
                    .map(|(o, s)| (o, s.as_slice()))
                    .collect();
                let rec = certificate::milp_record(&cert, opts, repair, &runs);
                for d in &rec.disagreements {
                    eprintln!(
                        "SOUNDNESS: MILP and exact check disagree ({}, iteration {}): {}",
                        d.kind, d.iteration, d.what
                    );
                }
                cert.milp = Some(rec);
            }
            let summary = report::synth_summary(&p, &cert, &refs);
            if let Some(svg) = svg {
                write_plot(&p, &cert, &svg, None, false)?;
            }
            emit_synthesis(&cert, output, json, &summary)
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
            let p = Problem::load(&problem)?;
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
            emit(&cert, output, json, &report::check_summary(&p, &cert))?;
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
            let mut c = verify::load_certificate(&cert)?;
            let path = problem_of(&cert, problem, &c.problem.path);
            let p = Problem::load(&path)?;
            let opts = VerifyOptions {
                second_opinion,
                smt2_dir,
                timeout: timeout(t)?,
            };
            let v = verify::verify(&p, &c, &opts);
            if let Some(out) = output {
                for (claim, check) in c.claims.iter_mut().zip(&v.claims) {
                    claim.confirmed_by.clone_from(&check.confirmed_by);
                }
                std::fs::write(&out, c.to_json())
                    .map_err(|e| format!("error: cannot write {}: {e}", out.display()))?;
            }
            if json {
                print_json(&report::verification_json(&v))?;
            } else {
                print!("{}", report::verification_summary(&v));
            }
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
                eprintln!(
                    "{} / {} / {}: {} in {:.2} s (median of {})",
                    r.problem, r.solution, r.engine, r.verdict, r.median_s, r.runs
                )
            })
            .map_err(BadInput)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&rows).map_err(|e| format!("error: {e}"))?
                );
            } else {
                print!("{}", stackstl::bench::markdown(&rows));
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
            let c = verify::load_certificate(&cert)?;
            let path = problem_of(&cert, problem, &c.problem.path);
            let p = Problem::load(&path)?;
            if p.source.sha256 != c.problem.sha256 {
                eprintln!(
                    "warning: {} is not the file the certificate was made for (SHA-256 differs)",
                    path.display()
                );
            }
            write_plot(&p, &c, &output, axes.as_deref(), timeline)
                .map_err(|BadInput(m)| BadInput(format!("{m}\n  --> {}", cert.display())))?;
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
            let p = Problem::load(&problem)?;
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
                print!("{}", r.human());
            }
            Ok(if r.satisfied { 0 } else { 1 })
        }
        Command::Simulate {
            problem,
            plan,
            follower,
            json,
        } => {
            let p = Problem::load(&problem)?;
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
                print!("{}", r.human());
            }
            Ok(if r.admissible { 0 } else { 1 })
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(BadInput(msg)) => {
            eprint!("{msg}");
            if !msg.ends_with('\n') {
                eprintln!();
            }
            ExitCode::from(2)
        }
    }
}
