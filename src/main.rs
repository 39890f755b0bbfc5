//! The `stackstl` command line: parses arguments, calls the library, prints.
//! Exit codes (DESIGN §5): 0 certified / check passed, 1 proven no plan / refuted,
//! 2 bad input or usage, 3 unknown.
#![allow(clippy::result_large_err)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use stackstl::io;
use stackstl::problem::Problem;
use stackstl::report::{self, Target};

#[derive(Parser)]
#[command(
    name = "stackstl",
    version,
    about = "Exact Stackelberg STL control synthesis with uncontrollable agents"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Which {
    Leader,
    Follower,
}

#[derive(Subcommand)]
enum Command {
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

fn print_json<T: serde::Serialize>(v: &T) -> Result<(), BadInput> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

fn run(cli: Cli) -> Result<u8, BadInput> {
    match cli.command {
        Command::Robustness {
            problem,
            trace,
            formula,
            spec,
            at,
            json,
        } => {
            let p = Problem::load(&problem)?;
            let trace = io::load_trace(&trace, &p)?;
            let target = match (formula, spec) {
                (Some(text), _) => {
                    let core = p.formula(&text)?;
                    Target::Formula(text, core)
                }
                (None, Some(Which::Follower)) => Target::Follower,
                (None, _) => Target::Leader,
            };
            let r = report::robustness(&p, &trace, &target, at)?;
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
            let plan = io::load_plan(&plan)?;
            let (uf, source) = match (follower, plan.follower) {
                (Some(f), _) => (io::load_follower(&f)?, "file"),
                (None, Some(f)) => (f, "plan"),
                (None, None) => (p.fallback.clone(), "fallback"),
            };
            let r = report::simulate(&p, &plan.leader, &uf, source)?;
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
