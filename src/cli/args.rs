//! The command line's grammar (clap): the commands, their arguments and their help.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use stackstl::synth::LoopOptions;

/// The `--help` text on exit codes and limits shared by every command (docs/DESIGN.md §5).
pub(crate) const LIMITS_HELP: &str = "\
Input files (problems, plans, traces, certificates) are read up to 64 MiB each; set
--max-input SIZE or STACKSTL_MAX_INPUT (bytes, or with K, M, G: e.g. 512M) to change it.
Output files are checked before the run and written atomically (a temporary file
renamed into place); one that cannot be written leaves the previous file unchanged,
its content is printed on stdout instead, and the exit code is 2.
A run of synth, check, mpc or sweep is stopped when the process holds more memory
than half the machine's (set --max-memory SIZE or STACKSTL_MAX_MEMORY, e.g. 8G): it
ends as at a timeout (stop memory-limit), or at once with exit 3 if a phase that
cannot be interrupted grows a quarter past the limit.";

pub(crate) const TOP_HELP: &str = "\
Exit codes: 0 certified / check passed, 1 proven no plan / plan refuted,
2 bad input or usage, 3 unknown (timeout, iteration limit, interrupt).
Each command's --help says what its codes mean for it.";

pub(crate) const SYNTH_HELP: &str = "\
Exit codes:
  0  a plan is certified (also when --timeout, --patience or an interrupt stops the
     search after a plan was certified: the summary states the proven bound and gap)
  1  proven: no plan of the requested kind exists
  2  bad input or usage (nothing is run), or an output file could not be written
  3  unknown: no plan certified before the time limit, the iteration limit
     (--max-iters) or an interrupt; the best plan found is reported uncertified";

pub(crate) const CHECK_HELP: &str = "\
Exit codes:
  0  the plan passes (cooperative, antagonistic, or adversarial with --follower adversarial)
  1  the plan is refuted (the counterexample is in the summary and the certificate)
  2  bad input or usage, or an output file could not be written
  3  unknown (--timeout, or a solver answered unknown)";

pub(crate) const VERIFY_HELP: &str = "\
Exit codes:
  0  the certificate is accepted
  1  the certificate is rejected (a claim does not re-check)
  2  bad input or usage, or an output file could not be written
  3  accepted, but the certificate's own verdict is `unknown`";

pub(crate) const PLOT_HELP: &str = "\
Exit codes:
  0  the picture is written
  2  bad input or usage, or the picture could not be written (it is printed on stdout)";

pub(crate) const BENCH_HELP: &str = "\
Exit codes:
  0  the table is printed (each row's verdict is in the table)
  2  bad input or usage, or a run failed";

pub(crate) const ROBUSTNESS_HELP: &str = "\
Exit codes:
  0  the trace satisfies the formula
  1  the trace violates the formula
  2  bad input or usage (also a trace too short for the formula)";

pub(crate) const SIMULATE_HELP: &str = "\
Exit codes:
  0  the trajectory is admissible (inputs and states within their bounds)
  1  the trajectory leaves a bound
  2  bad input or usage";

pub(crate) const PARSE_HELP: &str = "\
Prints the leader and follower specs as they were parsed, every grouping in parentheses
(`&` and `|` bind tighter than `U` and `R`), each with how many steps it looks ahead,
the regions they name, and the warnings (also on stderr, as every command prints them).

Exit codes:
  0  the problem file is valid (warnings do not change this)
  2  bad input or usage (the error is located in the file)";

pub(crate) const SWEEP_HELP: &str = "\
The problem file holds `{NAME}` where the parameter goes (a follower bound, a deadline,
a region's edge); each value is written there exactly (`p/q` inside a quoted string, an
integer or `\"p/q\"` as a bare value). LO and HI are synthesized first; when their
answers differ, exact bisection keeps a certified plan at one end and a no-plan proof
at the other until the bracket is at most --precision wide. Monotonicity is not assumed:
the bracket holds *a* switching point. Each value's problem file and certificate go into
--out (`stackstl verify CERT` re-checks each); an undecided value (timeout, iteration
limit) is never a bracket end.

Exit codes:
  0  a proven bracket at most --precision wide
  1  both ends of [LO, HI] have the same answer (plan at both, or no plan at both)
  2  bad input or usage (bad --param, no placeholder, a substituted file that is invalid)
  3  an end of [LO, HI] is undecided, or undecided values kept the bracket wider than
     --precision (the bracket proven so far is reported)";

#[derive(Parser)]
#[command(
    name = "stackstl",
    version,
    about = "Exact Stackelberg STL control synthesis with uncontrollable agents",
    after_help = format!("{TOP_HELP}\n\n{LIMITS_HELP}")
)]
pub(crate) struct Cli {
    /// Z3 resource limit for every query (deterministic, machine-independent; a query
    /// that exhausts it answers `unknown`, exit 3). Default: none (`--timeout` is the
    /// wall-clock backstop). CEGIS's combined-objective step keeps its own budget.
    #[arg(long, global = true)]
    pub(crate) rlimit: Option<u32>,
    /// Stop a run of synth, check, mpc or sweep (and bench's runs) once the process holds
    /// more than SIZE of memory (bytes, or with K, M, G: e.g. 8G); it ends as at a
    /// timeout (stop `memory-limit`, exit 3). Overrides STACKSTL_MAX_MEMORY. Default:
    /// half the machine's memory.
    #[arg(long, global = true, value_name = "SIZE")]
    pub(crate) max_memory: Option<String>,
    /// Read input files up to SIZE each (bytes, or with K, M, G: e.g. 512M). Overrides
    /// STACKSTL_MAX_INPUT. Default: 64M.
    #[arg(long, global = true, value_name = "SIZE")]
    pub(crate) max_input: Option<String>,
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Which {
    Leader,
    Follower,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Follower {
    /// Rational followers: best responses (the Stackelberg semantics).
    Rational,
    /// Every admissible follower sequence (classic robust synthesis).
    Adversarial,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Encoding {
    /// States as affine functions of the inputs.
    Affine,
    /// States as variables tied by the dynamics.
    StateVars,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Solution {
    /// Both kinds; the cheaper certified one is returned, both are reported.
    Auto,
    /// The follower succeeds, and every success keeps the leader's spec.
    Cooperative,
    /// The follower cannot succeed, and the fallback play keeps the leader's spec.
    Antagonistic,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Engine {
    /// Exact counterexample-guided synthesis with Z3.
    Cegis,
    /// The exists-forall formula decided by Z3's quantifier procedures (small instances).
    Qe,
    /// The paper's big-M MILP encoding solved by HiGHS in the same CEGIS loop; every
    /// plan it accepts is judged by the exact checker (the soundness cross-check).
    Milp,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum PlanFormat {
    /// The plan beside the play that decides the verdict, and where the leader's
    /// robustness on it is decided.
    Table,
    /// Every play, exact, as CSV (`play,t,` then inputs and states).
    Csv,
    /// The plan and every play, exact, as JSON.
    Json,
    /// Not shown (the certificate has them).
    None,
}

impl From<PlanFormat> for stackstl::report::PlanFormat {
    fn from(f: PlanFormat) -> Self {
        match f {
            PlanFormat::Table => Self::Table,
            PlanFormat::Csv => Self::Csv,
            PlanFormat::Json => Self::Json,
            PlanFormat::None => Self::None,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum QeStrategy {
    /// Z3's `qsat` tactic.
    Qsat,
    /// Z3's `qe` tactic, then `smt`.
    Qe,
    /// The default solver (MBQI).
    Mbqi,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Synthesize a certified leader plan.
    #[command(after_help = format!("{SYNTH_HELP}\n\n{LIMITS_HELP}"))]
    Synth(SynthArgs),
    /// Exact verdict for a given leader plan: cooperative / antagonistic / refuted.
    #[command(after_help = format!("{CHECK_HELP}\n\n{LIMITS_HELP}"))]
    Check(CheckArgs),
    /// Independent re-check of a certificate against its problem.
    #[command(after_help = format!("{VERIFY_HELP}\n\n{LIMITS_HELP}"))]
    Verify(VerifyArgs),
    /// Draw a certificate as SVG: regions, trajectories, counterexamples (or `--timeline`).
    #[command(after_help = format!("{PLOT_HELP}\n\n{LIMITS_HELP}"))]
    Plot(PlotArgs),
    /// Benchmark: problems × engines, each run N times (`synth` then `verify`).
    #[command(after_help = format!("{BENCH_HELP}\n\n{LIMITS_HELP}"))]
    Bench(BenchArgs),
    /// Exact satisfaction and robustness of a state trace.
    #[command(after_help = format!("{ROBUSTNESS_HELP}\n\n{LIMITS_HELP}"))]
    Robustness(RobustnessArgs),
    /// Exact trajectory of a plan.
    #[command(after_help = format!("{SIMULATE_HELP}\n\n{LIMITS_HELP}"))]
    Simulate(SimulateArgs),
    /// What was parsed: the specs and regions with every grouping in parentheses.
    #[command(after_help = format!("{PARSE_HELP}\n\n{LIMITS_HELP}"))]
    Parse(ParseArgs),
    /// Receding-horizon play: the leader re-commits every step from the observed state,
    /// each commitment certified; the follower plays from a policy.
    #[command(after_help = format!("{MPC_HELP}\n\n{LIMITS_HELP}"))]
    Mpc(MpcArgs),
    /// Parameter synthesis: bisect a `{NAME}` placeholder to a proven bracket where plans stop (or start) existing.
    #[command(after_help = format!("{SWEEP_HELP}\n\n{LIMITS_HELP}"))]
    Sweep(SweepArgs),
}

pub(crate) const MPC_HELP: &str = "\
At step k = 0..N-1 the leader commits to uL[k..N) by solving the step's game (the past
fixed, both specs read over the whole trajectory: docs/DESIGN.md §9); the step's problem
file and its certificate are written into --out (step-KKK.toml, step-KKK.cert.json), each
re-checked by `stackstl verify DIR/step-KKK.cert.json`. The previous commitment's tail is
judged first and is the engine's warm start.
Follower policies:
  worst        the certified worst best response to each commitment
  random       a seeded (--seed) random best response: a vertex of the successful responses
  replay FILE  a recorded sequence ({\"follower\": [[...], ...]}, or a certificate's play)
  adversarial  the admissible sequence worst for the leader, successful or not
Exit codes:
  0  every step played and the leader's spec holds on the played trajectory
  1  the leader's spec fails on the played trajectory, or a step's game has no plan
     (after the follower left its best responses; the summary says where)
  2  bad input or usage
  3  a step's synthesis gave up (--timeout per commitment) with no certified plan";

/// The arguments of `stackstl mpc`.
#[derive(Args)]
pub(crate) struct MpcArgs {
    /// The problem file (TOML).
    pub(crate) problem: PathBuf,
    /// The follower's policy: `worst`, `random`, `replay FILE`, `adversarial`.
    #[arg(long, num_args = 1..=2, value_names = ["POLICY", "FILE"], default_values_t = ["worst".to_string()])]
    pub(crate) follower_policy: Vec<String>,
    /// Which kind of solution each commitment is.
    #[arg(long, value_enum, default_value = "auto")]
    pub(crate) solution: Solution,
    /// The engine of every commitment.
    #[arg(long, value_enum, default_value = "cegis")]
    pub(crate) engine: Engine,
    /// Rational followers (Stackelberg, default) or adversarial (robust baseline), for
    /// the commitments.
    #[arg(long, value_enum, default_value = "rational")]
    pub(crate) follower: Follower,
    /// Wall-clock limit per commitment in seconds (its best certified plan is then
    /// committed; none certified: exit 3). Default: none.
    #[arg(long)]
    pub(crate) timeout: Option<f64>,
    /// Iteration limit per commitment and kind.
    #[arg(long, default_value_t = LoopOptions::default().max_iters, value_parser = at_least_one)]
    pub(crate) max_iters: usize,
    /// As `synth --patience`, per commitment.
    #[arg(long, default_value_t = LoopOptions::default().patience)]
    pub(crate) patience: usize,
    /// The seed of `--follower-policy random`.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// The folder for every step's problem file and certificate, and `mpc.json`.
    #[arg(long, default_value = "mpc-out")]
    pub(crate) out: PathBuf,
    /// Draw the played trajectory, each commitment's plan faded behind it (SVG).
    #[arg(long)]
    pub(crate) svg: Option<PathBuf>,
    /// Print the run (JSON, `stackstl-mpc/1`) instead of the summary.
    #[arg(long)]
    pub(crate) json: bool,
    /// No per-step progress on stderr.
    #[arg(long, short = 'q')]
    pub(crate) quiet: bool,
}

/// The arguments of `stackstl parse`.
#[derive(Args)]
pub(crate) struct ParseArgs {
    /// The problem file (TOML).
    pub(crate) problem: PathBuf,
    /// Print JSON (`stackstl-parse/1`).
    #[arg(long)]
    pub(crate) json: bool,
}

/// The arguments of `stackstl synth`.
#[derive(Args)]
pub(crate) struct SynthArgs {
    /// The problem file (TOML).
    pub(crate) problem: PathBuf,
    /// Which kind of solution.
    #[arg(long, value_enum, default_value = "auto")]
    pub(crate) solution: Solution,
    /// The engine.
    #[arg(long, value_enum, default_value = "cegis")]
    pub(crate) engine: Engine,
    /// Rational followers (Stackelberg, default) or adversarial (robust baseline).
    #[arg(long, value_enum, default_value = "rational")]
    pub(crate) follower: Follower,
    /// Seed of the random initial follower candidates.
    #[arg(long, default_value_t = LoopOptions::default().seed)]
    pub(crate) seed: u64,
    /// Number of random initial follower candidates.
    #[arg(long, default_value_t = LoopOptions::default().samples)]
    pub(crate) samples: usize,
    /// Iteration limit per kind (at least 1; reaching it without a certified plan is
    /// `unknown`, exit 3).
    #[arg(long, default_value_t = LoopOptions::default().max_iters, value_parser = at_least_one)]
    pub(crate) max_iters: usize,
    /// Once a plan is certified, stop after this many iterations in a row that
    /// improve neither its cost nor the bound (`stalled`, exit 0, the gap stated);
    /// 0 runs to the iteration limit.
    #[arg(long, default_value_t = LoopOptions::default().patience)]
    pub(crate) patience: usize,
    /// Wall-clock limit in seconds, counted from the start (reading the problem
    /// included): the search stops then, with exit 0 if a plan was certified by then,
    /// else `unknown`, exit 3 (the best plan reported uncertified). It may overrun by what
    /// cannot be interrupted (a solver's reaction, encoding a query, writing the
    /// certificate: docs/DESIGN.md §5). Under `--solution auto` the kinds share it, in
    /// turn: each gets an equal share of what is left when it starts (a kind that finishes
    /// early leaves the rest to the next), and a kind its share stopped resumes with what
    /// the other left. Default: none (`--max-iters` and `--patience` end the run).
    #[arg(long)]
    pub(crate) timeout: Option<f64>,
    /// Write the certificate here.
    #[arg(short = 'o', long = "output")]
    pub(crate) output: Option<PathBuf>,
    /// Also draw the certificate (as `stackstl plot` does) into this file: SVG, or PNG
    /// for a `.png` name.
    #[arg(long)]
    pub(crate) svg: Option<PathBuf>,
    /// Print the certificate (JSON) instead of the summary.
    #[arg(long)]
    pub(crate) json: bool,
    /// No per-iteration progress on stderr.
    #[arg(long, short = 'q')]
    pub(crate) quiet: bool,
    /// How the summary shows the plan and its plays (the certificate has them all).
    #[arg(long, value_enum, default_value = "table")]
    pub(crate) plan_format: PlanFormat,
    /// The quantifier procedure of `--engine qe`.
    #[arg(long, value_enum, default_value = "qsat")]
    pub(crate) qe_strategy: QeStrategy,
    /// `--engine qe`: bisect the margin until the bracket is this narrow.
    #[arg(long, default_value = "1/1000")]
    pub(crate) precision: String,
    /// `--engine qe`: the solvers each query is raced across, comma-separated: `z3` (the
    /// `--qe-strategy` procedure), `cvc5` (PyPI's cvc5), `yices` (Yices' exists-forall
    /// solver), or `all`. The first decisive answer is taken; a plan from `sat` is
    /// certified exactly, a "no plan" `unsat` cross-checked (docs/GUIDE.md "The qe
    /// portfolio").
    #[arg(long, default_value = "z3")]
    pub(crate) portfolio: String,
    /// Rebuild the synthesis solver every iteration instead of keeping it (for
    /// measurement: docs/BENCHMARKS.md "Incremental solving or a rebuild per iteration?").
    #[arg(long)]
    pub(crate) no_incremental: bool,
    /// Skip the robust step (a restriction's plan, tried once, or again within growing
    /// budgets; docs/GUIDE.md "How CEGIS converges"), for measurement.
    #[arg(long)]
    pub(crate) no_robust_step: bool,
    /// Start the robust step with its full optimization instead of its local search
    /// (docs/GUIDE.md "How CEGIS converges"), for measurement.
    #[arg(long)]
    pub(crate) no_local_search: bool,
    /// Add counterexamples as fixed follower sequences only, not as sequences that
    /// move with the plan (docs/GUIDE.md "How CEGIS converges"), for measurement.
    #[arg(long)]
    pub(crate) no_tracking: bool,
    /// Add a KKT candidate only at a stall's end-game, not as soon as a certified plan's
    /// worst response is seen (docs/GUIDE.md "How CEGIS converges"), for measurement.
    #[arg(long)]
    pub(crate) no_eager_kkt: bool,
    /// How the encoders (the loop's, and `qe`'s formula) give states to Z3: affine
    /// functions of the inputs, or variables tied by the dynamics (default: variables from
    /// horizon 1,000 on, where substitution's memory grows with the square of the horizon;
    /// affine below, where it is faster: docs/BENCHMARKS.md "Long horizons").
    #[arg(long, value_enum)]
    pub(crate) encoding: Option<Encoding>,
    /// `--engine milp`: one global big-M (default: per row, the smallest value the
    /// variables' bounds allow).
    #[arg(long)]
    pub(crate) big_m: Option<String>,
    /// `--engine milp`: the strictness gap ε of the atoms' binaries.
    #[arg(long, default_value = "1e-6")]
    pub(crate) epsilon: String,
    /// `--engine milp`: HiGHS' primal and MIP feasibility tolerance.
    #[arg(long, default_value_t = 1e-9)]
    pub(crate) feasibility_tol: f64,
    /// `--engine milp`: HiGHS' relative MIP gap.
    #[arg(long, default_value_t = 1e-9)]
    pub(crate) mip_gap: f64,
    /// `--engine milp`: write every MILP solved as an MPS file into this folder.
    #[arg(long)]
    pub(crate) emit_mps: Option<PathBuf>,
    /// `--engine milp`: when the exact checker refutes a plan the MILP accepted, add
    /// its counterexample to the candidates and go on (default: stop and report).
    #[arg(long)]
    pub(crate) repair: bool,
    /// `--engine milp`: take HiGHS' own floating-point plan, not the exact optimum of the
    /// LP over the binaries it chose (the default repair; docs/DECISIONS.md).
    #[arg(long)]
    pub(crate) no_exact_lp: bool,
    /// When no plan meets the leader spec: also the plan of greatest worst-case leader
    /// robustness though it is negative, certified with its bound proven (the
    /// certificate's `least_violating`; every kind, and `--follower adversarial`).
    #[arg(long)]
    pub(crate) least_violating: bool,
    /// When no plan exists: say why. The least set of the leader spec's top-level
    /// conjuncts that cannot be guaranteed together (each set judged by a synthesis
    /// run of its own: one per conjunct, and up to 2^n more), the least `G` window
    /// inside it, the follower sequences that defeat it, and whether the follower's task
    /// can succeed on any plan (the certificate's `explanation`, re-checked by `verify`);
    /// `--timeout` limits each run.
    #[arg(long)]
    pub(crate) explain: bool,
}

/// The arguments of `stackstl check`.
#[derive(Args)]
pub(crate) struct CheckArgs {
    /// The problem file (TOML).
    pub(crate) problem: PathBuf,
    /// The plan: JSON {"leader": [[...], ...]}, or a certificate (its plan is checked).
    pub(crate) plan: PathBuf,
    /// Judge against rational (default) or adversarial followers.
    #[arg(long, value_enum, default_value = "rational")]
    pub(crate) follower: Follower,
    /// Write the certificate here.
    #[arg(short = 'o', long = "output")]
    pub(crate) output: Option<PathBuf>,
    /// Wall-clock limit in seconds (the verdict is then `unknown`, exit 3). Default: none.
    #[arg(long)]
    pub(crate) timeout: Option<f64>,
    /// Write every solver query as an SMT-LIB2 file into this folder.
    #[arg(long)]
    pub(crate) emit_smt2: Option<PathBuf>,
    /// How states reach the solver: variables tied by the dynamics (default, measured
    /// faster here) or affine functions of the inputs (docs/BENCHMARKS.md "Affine substitution or state variables?").
    #[arg(long, value_enum, default_value = "state-vars")]
    pub(crate) encoding: Encoding,
    /// How the summary shows the plan and its plays (the certificate has them all).
    #[arg(long, value_enum, default_value = "table")]
    pub(crate) plan_format: PlanFormat,
    /// Also judge the plan with every entry replaced by the simplest rational within TOL
    /// (e.g. `1e-9`: a floating-point solver's rounding undone); both verdicts are
    /// reported, the snapped plan's certificate is written and decides the exit code.
    /// Default: none (the plan as written).
    #[arg(long, value_name = "TOL")]
    pub(crate) snap: Option<String>,
    /// Print the certificate (JSON) instead of the summary.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The arguments of `stackstl verify`.
#[derive(Args)]
pub(crate) struct VerifyArgs {
    /// The certificate (JSON).
    pub(crate) cert: PathBuf,
    /// The problem file (default: the one recorded in the certificate, found from here,
    /// from its recorded absolute path or from the certificate's folders).
    #[arg(long)]
    pub(crate) problem: Option<PathBuf>,
    /// Also run cvc5 on every UNSAT claim (SMT-LIB2 files in --smt2-dir).
    #[arg(long)]
    pub(crate) second_opinion: bool,
    /// Where to write the SMT-LIB2 files of the UNSAT claims (default:
    /// a folder in the system's temporary folder, removed afterwards).
    #[arg(long)]
    pub(crate) smt2_dir: Option<PathBuf>,
    /// Write the certificate with the second opinions recorded (`confirmed_by`).
    #[arg(short = 'o', long = "output")]
    pub(crate) output: Option<PathBuf>,
    /// Per-query time limit in seconds. Default: none.
    #[arg(long)]
    pub(crate) timeout: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The arguments of `stackstl plot`.
#[derive(Args)]
pub(crate) struct PlotArgs {
    /// The certificate (JSON), or a plan file (drawn as its check's certificate; needs
    /// --problem).
    pub(crate) cert: PathBuf,
    /// The picture to write: SVG, or PNG for a `.png` name (other extensions: exit 2).
    #[arg(short = 'o', long = "output")]
    pub(crate) output: PathBuf,
    /// The problem file (default: the path recorded in the certificate).
    #[arg(long)]
    pub(crate) problem: Option<PathBuf>,
    /// The two coordinates to draw, e.g. `x,y` (state names, or `t` for time).
    /// Default: the first two position-like state names, else the first two states.
    #[arg(long)]
    pub(crate) axes: Option<String>,
    /// Draw each spec's robustness over time instead of the trajectories.
    #[arg(long)]
    pub(crate) timeline: bool,
}

/// The arguments of `stackstl bench`.
#[derive(Args)]
pub(crate) struct BenchArgs {
    /// Problem files or folders (every `*.toml` inside).
    #[arg(required = true)]
    pub(crate) problems: Vec<PathBuf>,
    /// Engines, comma-separated: cegis, milp, qe.
    #[arg(long, default_value = "cegis,milp", value_delimiter = ',')]
    pub(crate) engines: Vec<String>,
    /// Runs per problem and engine.
    #[arg(long, default_value_t = 5)]
    pub(crate) runs: usize,
    /// `--solution` values, comma-separated: a row for each.
    #[arg(long, default_value = "auto", value_delimiter = ',')]
    pub(crate) solution: Vec<String>,
    /// `--timeout` of every run, seconds (a run that hits it reports `unknown`, or
    /// its best certified plan, like `synth --timeout`).
    #[arg(long, default_value_t = 30.0)]
    pub(crate) timeout: f64,
    /// `--max-iters` of every run (at least 1; default: synth's, 100).
    #[arg(long, value_parser = at_least_one)]
    pub(crate) max_iters: Option<usize>,
    /// `--patience` of every run (default: synth's).
    #[arg(long)]
    pub(crate) patience: Option<usize>,
    /// Horizon sweep, e.g. `10,25,50,100`: each problem re-run with that horizon
    /// (default: none, each problem's own horizon).
    #[arg(long, value_delimiter = ',')]
    pub(crate) horizon: Vec<usize>,
    /// Print the rows as JSON.
    #[arg(long, conflicts_with = "markdown")]
    pub(crate) json: bool,
    /// Print a Markdown table (default).
    #[arg(long)]
    pub(crate) markdown: bool,
}

/// The arguments of `stackstl robustness`.
#[derive(Args)]
pub(crate) struct RobustnessArgs {
    /// The problem file (TOML).
    pub(crate) problem: PathBuf,
    /// The trace: CSV with a header of state names, or JSON {"states": [[...], ...]}.
    #[arg(long)]
    pub(crate) trace: PathBuf,
    /// A formula over the problem's state variables and regions (default: the spec of
    /// `--spec`).
    #[arg(long, conflicts_with = "spec")]
    pub(crate) formula: Option<String>,
    /// Which of the problem's specs to evaluate (default: leader).
    #[arg(long, value_enum)]
    pub(crate) spec: Option<Which>,
    /// The time to evaluate at.
    #[arg(long, default_value_t = 0)]
    pub(crate) at: usize,
    /// Also print the robustness at every time the trace allows (the signal).
    #[arg(long)]
    pub(crate) signal: bool,
    /// The signal of every sub-formula too, the formula first (implies --signal).
    #[arg(long)]
    pub(crate) subformulas: bool,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The arguments of `stackstl simulate`.
#[derive(Args)]
pub(crate) struct SimulateArgs {
    /// The problem file (TOML).
    pub(crate) problem: PathBuf,
    /// The plan: JSON {"leader": [[...], ...]} (optionally with "follower"), or a
    /// certificate (its plan, and by default the play that decides its verdict).
    pub(crate) plan: PathBuf,
    /// A follower sequence: a file {"follower": [[...], ...]} or a certificate (its
    /// `--play`). Default: the plan file's, the certificate's play, else the fallback.
    #[arg(long)]
    pub(crate) follower: Option<PathBuf>,
    /// Which of a certificate's follower sequences to play: worst-case,
    /// counterexample, witness, fallback, or candidate:K (the K-th counterexample
    /// synthesis recorded). Default: the play that decides the certificate's verdict.
    #[arg(long)]
    pub(crate) play: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The arguments of `stackstl sweep`.
#[derive(Args)]
pub(crate) struct SweepArgs {
    /// The problem file (TOML) with `{NAME}` placeholders.
    pub(crate) problem: PathBuf,
    /// The parameter and its range, `NAME=LO..HI` (exact numbers: `a=0..3`,
    /// `b=1/100..0.25`).
    #[arg(long)]
    pub(crate) param: String,
    /// Bisect over integers (automatic when the placeholder is on the `horizon` line or in
    /// a temporal operator's interval, e.g. `F[0,{T}]`).
    #[arg(long)]
    pub(crate) integer: bool,
    /// Stop when the bracket is at most this wide (integers: at width 1).
    #[arg(long, default_value = "1/100")]
    pub(crate) precision: String,
    /// "Plan" means a certified plan of worst-case leader robustness at least M; "no
    /// plan" a no-plan proof, or a proven bound below M (docs/DECISIONS.md "Parameter
    /// sweeps"). The threshold is then where such plans stop existing. Default: none
    /// (plan existence).
    #[arg(long, value_name = "M")]
    pub(crate) margin: Option<String>,
    /// Which kind of solution.
    #[arg(long, value_enum, default_value = "auto")]
    pub(crate) solution: Solution,
    /// The engine.
    #[arg(long, value_enum, default_value = "cegis")]
    pub(crate) engine: Engine,
    /// Rational followers (Stackelberg, default) or adversarial (robust baseline).
    #[arg(long, value_enum, default_value = "rational")]
    pub(crate) follower: Follower,
    /// Seed of the random initial follower candidates.
    #[arg(long, default_value_t = LoopOptions::default().seed)]
    pub(crate) seed: u64,
    /// Number of random initial follower candidates.
    #[arg(long, default_value_t = LoopOptions::default().samples)]
    pub(crate) samples: usize,
    /// Iteration limit per kind and value (as synth's).
    #[arg(long, default_value_t = LoopOptions::default().max_iters, value_parser = at_least_one)]
    pub(crate) max_iters: usize,
    /// As synth's `--patience`, per value.
    #[arg(long, default_value_t = LoopOptions::default().patience)]
    pub(crate) patience: usize,
    /// Wall-clock limit of each value's synthesis, seconds (an undecided value is never
    /// a bracket end). Default: none.
    #[arg(long)]
    pub(crate) timeout: Option<f64>,
    /// Stop bisecting after this many undecided values.
    #[arg(long, default_value_t = 4)]
    pub(crate) max_undecided: usize,
    /// `--engine qe`: the margin bisection's precision.
    #[arg(long, default_value = "1/1000")]
    pub(crate) qe_precision: String,
    /// The folder for each value's problem file and certificate (default:
    /// `sweep-STEM-NAME` in the current folder).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Also draw the certified margin against the parameter (SVG, or PNG for `.png`).
    #[arg(long)]
    pub(crate) svg: Option<PathBuf>,
    /// Print the `stackstl-sweep/1` document instead of the summary.
    #[arg(long)]
    pub(crate) json: bool,
    /// No per-value progress on stderr.
    #[arg(long, short = 'q')]
    pub(crate) quiet: bool,
}

/// A count of at least 1 (`--max-iters 0` would stop before the first iteration).
pub(crate) fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1 (0 iterations would do nothing)".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("`{s}` is not a whole number: {e}")),
    }
}
