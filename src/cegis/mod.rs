//! The exact CEGIS engine (docs/DESIGN.md §3; the paper's Procedure 1 and its antagonistic
//! variant), as a small state machine over one Z3 `Optimize` instance kept across
//! iterations (new candidates are asserted incrementally).
//!
//! Synthesis step: the leader plan `uL`, a margin `r` and — for the cooperative kind —
//! a *free* witness follower sequence `w` are variables; the objective is
//! `w_e·effort − w_r·r`. Each candidate follower sequence `c` adds
//! * cooperative: `(c admissible ∧ φF(uL, c)) → φL holds with ρ ≥ r`,
//! * antagonistic: `¬(c admissible ∧ φF(uL, c))` ("the follower must fail"),
//! * adversarial: `c admissible → φL holds with ρ ≥ r`.
//!
//! With the witness free, every synthesis step is a *relaxation* of the true problem,
//! so its optimum bounds the best achievable cost from below; a plan whose certified
//! worst-case cost meets that bound is proven optimal (the bound itself is proven by
//! the UNSAT of "the relaxation does strictly better", never taken from the optimizer).
//! Verification step: the exact [`Checker`]; its counterexample (or its worst-case
//! response, when that is below the synthesis margin) joins the candidates.
//!
//! Effort: `l1`/`linf` exactly (auxiliary variables); `l2sq` by an outer approximation
//! with tangent cuts, refined at the current plan until the gap is below the tolerance.
//!
//! One concept per file: the types and the builder here; `run.rs` the loop (state plus
//! one step); `driver.rs` what it records, stops and proves; `backend.rs` the backend
//! trait (the MILP's is `milp/backend.rs`); `relaxation.rs` the Z3 relaxation and its
//! proofs; `facts.rs` the moving, KKT, empty-path and response-map facts;
//! `effort.rs` the effort term; `robust_step.rs` the robust step (a plan proposer);
//! `samples.rs` the random initial candidates.

use std::time::{Duration, Instant};

use num_traits::{One, Zero};
use z3::ast::Bool;
use z3::{Optimize, Params, SatResult, Solver};

use crate::deadline::Deadline;
use crate::dynamics::{self, Sequence};
use crate::encode::{conjunction, Encoder, Input, Inputs, Lin, Margin};
pub use crate::game::Kind;
use crate::game::{CheckOptions, CheckResult, Checker, FollowerModel, Verdict};
use crate::problem::{Norm, Problem};
use crate::rational::Rat;
use crate::relax;
pub use crate::relax::Fact;
use crate::robust;
pub use crate::stop::{EngineName, Stop};

/// What a counterexample broke (a certificate's `broke` fields).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Broke {
    /// A best response under which `φL` fails.
    LeaderSpec,
    /// A best response whose leader robustness is below the synthesis margin.
    CostBound,
    /// A successful response where the antagonistic plan needs none.
    FollowerMustFail,
}

impl Broke {
    /// The certificate's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Broke::LeaderSpec => "leader-spec",
            Broke::CostBound => "cost-bound",
            Broke::FollowerMustFail => "follower-must-fail",
        }
    }
}

/// One CEGIS iteration.
#[derive(Debug, Clone)]
pub struct Iteration {
    /// 1-based.
    pub index: usize,
    /// Candidate follower sequences in the synthesis step.
    pub candidates: usize,
    /// The synthesis step's objective value (`w_e·effort − w_r·r`): a lower bound on
    /// the cost of every valid plan of this kind.
    pub bound: Option<Rat>,
    /// The bound fell below the best one so far, and why in words: the synthesis step
    /// changed mode (margin first, or a weaker relaxation), or its optimum is an infimum
    /// it only approaches (strict atoms). Either way its bounds count from here.
    pub bound_fell: Option<&'static str>,
    /// The synthesis margin `r`.
    pub margin: Option<Rat>,
    /// The certified worst-case cost of this iteration's plan, if it was certified.
    pub certified: Option<Rat>,
    /// The counterexample found (and what it broke), if any.
    pub counterexample: Option<(Sequence, Broke)>,
    /// Time in the synthesis step, the robust step and learning the counterexample (its
    /// facts: a moving counterexample, an antagonistic path's projection).
    pub synth_time: Duration,
    /// Time in the verification step.
    pub verify_time: Duration,
    /// The certified worst-case cost of the robust step's plan, when that step ran in
    /// this iteration and its plan was certified ([`Backend::restricted`]).
    pub robust: Option<Rat>,
}

/// The result of one kind's run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The kind synthesized.
    pub kind: Kind,
    /// Why it stopped.
    pub stop: Stop,
    /// The best certified plan's check (if any plan was certified).
    pub best: Option<CheckResult>,
    /// The iteration whose plan is `best`.
    pub best_iteration: Option<usize>,
    /// The last plan synthesized, when none was certified (uncertified).
    pub last_plan: Option<Sequence>,
    /// The proven lower bound on the cost (from the last synthesis step), if proven.
    pub proven_bound: Option<Rat>,
    /// The proven upper bound on the worst-case margin of every plan of the kind, when
    /// the bound was proven through the margin (a margin-first step: `proven_bound` is
    /// `−w_r` times it).
    pub proven_margin: Option<Rat>,
    /// How many of `facts` (the first ones) the proof of `proven_bound` used: a bound
    /// proven early holds over the relaxation of its time.
    pub proven_facts: usize,
    /// Iteration records.
    pub history: Vec<Iteration>,
    /// Every counterexample, with the iteration that found it.
    pub counterexamples: Vec<(usize, Sequence, Broke)>,
    /// Disagreements between the engine and the exact checker, by iteration.
    pub disagreements: Vec<(usize, String)>,
    /// Which backend ran the synthesis step (`cegis`: Z3, `milp`: HiGHS).
    pub engine: EngineName,
    /// The candidate set at the end (initial samples + counterexamples).
    pub candidates: Vec<Sequence>,
    /// Every fact the relaxation holds, in the order added: the proof of `proven_bound`
    /// and of a `NoPlan` stop ([`crate::relax`]).
    pub facts: Vec<Fact>,
    /// Wall time.
    pub elapsed: Duration,
    /// Wall time until the first certified plan (an anytime measure: later plans may be
    /// better), if any plan was certified.
    pub first_certified: Option<Duration>,
    /// When its share of a time limit stopped it and it was resumed after the other
    /// kinds ([`Cegis::drive_shared`]): its own time then, and how long it waited (not
    /// counted in `elapsed` and `first_certified`).
    pub suspended: Option<(Duration, Duration)>,
}

impl Outcome {
    /// Records a proven cost bound (`margin`: proven through the margin) over the
    /// relaxation of the facts so far, unless a tighter one is proven already: a bound
    /// proven over fewer facts stays true as facts are added, so the largest is kept.
    pub(crate) fn prove_bound(&mut self, bound: &Rat, margin: Option<&Rat>) {
        if self.proven_bound.as_ref().is_some_and(|b| b >= bound) {
            return;
        }
        self.proven_bound = Some(bound.clone());
        self.proven_margin = margin.cloned();
        self.proven_facts = self.facts.len();
    }

    /// Drops the proven bound: "no plan" is the run's claim, and a bound an earlier step
    /// proved says less.
    pub(crate) fn forget_bound(&mut self) {
        self.proven_bound = None;
        self.proven_margin = None;
        self.proven_facts = 0;
    }

    /// A kind's outcome before its first iteration.
    pub(crate) fn empty(kind: Kind, engine: EngineName, facts: Vec<Fact>) -> Outcome {
        Outcome {
            kind,
            stop: Stop::IterationLimit,
            best: None,
            best_iteration: None,
            last_plan: None,
            proven_bound: None,
            proven_margin: None,
            proven_facts: 0,
            history: Vec::new(),
            counterexamples: Vec::new(),
            disagreements: Vec::new(),
            engine,
            candidates: Vec::new(),
            facts,
            elapsed: Duration::ZERO,
            first_certified: None,
            suspended: None,
        }
    }

    /// Whether the best plan is proven optimal.
    pub fn optimal(&self) -> bool {
        self.stop == Stop::Optimal
    }
}

/// A per-iteration callback.
type Progress<'p> = Box<dyn FnMut(Kind, &Iteration) + 'p>;

/// A plan, its worst response and that response's leader robustness.
type Worst = (Sequence, Sequence, Rat);

/// The CEGIS engine (builder style; defaults in each method's docs).
pub struct Cegis<'p> {
    p: &'p Problem,
    iter_limit: usize,
    patience: Option<usize>,
    timeout: Option<Duration>,
    seed: u64,
    samples: usize,
    tolerance: Rat,
    incremental: bool,
    rlimit: u32,
    repair: bool,
    robust_step: bool,
    local_search: bool,
    tracking: bool,
    eager_kkt: bool,
    states: Option<crate::encode::StateEncoding>,
    budgets: Budgets,
    progress: Option<Progress<'p>>,
    snapshots: Option<Snapshots<'p>>,
    warm_start: Option<Sequence>,
}

/// A callback told of each kind's outcome so far ([`Cegis::with_snapshots`]).
type Snapshots<'p> = Box<dyn FnMut(Snapshot) + 'p>;

/// A kind's outcome so far, after one of its iterations or when it stopped (for a caller
/// that may stop waiting for the run: `synth`'s worker, `interrupt::detached`).
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The kind's place in the kinds run.
    pub slot: usize,
    /// Its outcome so far (its candidates and time included).
    pub outcome: Outcome,
    /// Whether it had stopped (else its `stop` is not yet meaningful).
    pub stopped: bool,
}

impl std::fmt::Debug for Cegis<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Cegis({}, {} iterations)", self.p.name, self.iter_limit)
    }
}

impl<'p> Cegis<'p> {
    /// An engine for `p`.
    pub fn new(p: &'p Problem) -> Cegis<'p> {
        Cegis {
            p,
            iter_limit: 100,
            patience: Some(DEFAULT_PATIENCE),
            timeout: None,
            seed: 0,
            samples: 0,
            tolerance: Rat::new(1.into(), 1_000_000_000.into()),
            incremental: true,
            rlimit: 5_000_000,
            repair: false,
            robust_step: true,
            local_search: true,
            tracking: true,
            eager_kkt: true,
            states: None,
            budgets: Budgets::DEFAULT,
            progress: None,
            snapshots: None,
            warm_start: None,
        }
    }
    /// At most `n` iterations per kind (default 100).
    pub fn with_iter_limit(mut self, n: usize) -> Self {
        self.iter_limit = n.max(1);
        self
    }
    /// Stop once a plan is certified and `n` iterations in a row have improved neither
    /// the best certified cost nor the relaxation's bound ([`Stop::Stalled`]; default
    /// [`DEFAULT_PATIENCE`]); `None` runs to the iteration limit.
    pub fn with_patience(mut self, n: Option<usize>) -> Self {
        self.patience = n.filter(|&n| n > 0);
        self
    }
    /// Wall-clock limit for the whole run (default: none).
    pub fn with_timeout(mut self, t: Option<Duration>) -> Self {
        self.timeout = t;
        self
    }
    /// Seed of the random initial candidates (default 0).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Number of random initial candidates (default 0: the first synthesis step has
    /// none but the fallback; the witness is free, so none are needed).
    pub fn with_samples(mut self, k: usize) -> Self {
        self.samples = k;
        self
    }
    /// Stop refining when the certified cost is within this of the proven bound (default
    /// 10⁻⁹); the run is reported `Optimal` only when they are equal, else `Gap`.
    pub fn with_tolerance(mut self, tol: Rat) -> Self {
        self.tolerance = tol;
        self
    }
    /// Keep one solver across iterations (default true) or rebuild it each time.
    pub fn with_incremental(mut self, on: bool) -> Self {
        self.incremental = on;
        self
    }
    /// Z3 resource budget (`rlimit`) for the combined-objective synthesis step and the
    /// effort polish (default 5,000,000, about a second here). Past it the engine switches,
    /// for the rest of the run, to margin first and effort second. Deterministic.
    pub fn with_rlimit(mut self, r: u32) -> Self {
        self.rlimit = r;
        self
    }
    /// Run the robust step (default true): once, on the first iteration with a
    /// counterexample, or later within growing budgets ([`RobustStep`]); a restriction's
    /// plan, robust against every best response by the follower's reach and the
    /// Lagrangian bounds of its paths ([`crate::robust`]), checked exactly.
    pub fn with_robust_step(mut self, on: bool) -> Self {
        self.robust_step = on;
        self
    }
    /// Start the robust step with its local search (default true): a first robust plan
    /// from one LP over an implicant of the restriction ([`Synth::robust_local`]), checked
    /// at once, then the full optimization as without it ([`Attempt::First`]).
    pub fn with_local_search(mut self, on: bool) -> Self {
        self.local_search = on;
        self
    }
    /// Generalize each cooperative counterexample to a follower sequence that moves
    /// with the plan, keeping its path's tight rows tight (default true;
    /// [`crate::robust::Tracking`]).
    pub fn with_tracking(mut self, on: bool) -> Self {
        self.tracking = on;
        self
    }
    /// How the loop's encoders give states to Z3: `None` (the default) by the horizon
    /// (variables from [`crate::encode::STATE_VARIABLES_FROM`] steps on, else affine).
    pub fn with_states(mut self, states: Option<crate::encode::StateEncoding>) -> Self {
        self.states = states;
        self
    }

    /// The state encoding the loop uses ([`Cegis::with_states`]).
    pub(crate) fn state_encoding(&self) -> crate::encode::StateEncoding {
        self.states
            .unwrap_or_else(|| crate::encode::StateEncoding::for_horizon(self.p.horizon))
    }

    /// Add the KKT candidate of each certified plan's worst response as soon as it is
    /// seen, one per path and atom, up to [`KKT_BLOCKS`] (default true; `false`: only
    /// at a stall's end-game, [`Synth::add_kkt`]). None with state variables.
    pub fn with_eager_kkt(mut self, on: bool) -> Self {
        self.eager_kkt = on;
        self
    }
    /// When the exact checker refutes a plan the engine claimed valid (the MILP
    /// engine's soundness cross-check), add its counterexample to the candidates and go
    /// on (default false: stop and report the disagreement).
    pub fn with_repair(mut self, on: bool) -> Self {
        self.repair = on;
        self
    }
    /// A plan to judge before the first iteration (default none): when the exact checker
    /// certifies it for the kind, it is the best plan from the start (iteration 0), so the
    /// loop stops as soon as a bound meets its cost. `stackstl mpc` passes the previous
    /// commitment's tail (docs/DESIGN.md §9). A plan of the wrong shape is ignored.
    pub fn with_warm_start(mut self, plan: Option<Sequence>) -> Self {
        self.warm_start = plan;
        self
    }
    /// A callback after each iteration (progress reporting).
    pub fn with_progress(mut self, f: impl FnMut(Kind, &Iteration) + 'p) -> Self {
        self.progress = Some(Box::new(f));
        self
    }
    /// Calls `f` with each kind's outcome so far after each of its iterations and when it
    /// stops ([`Snapshot`]; default: none).
    pub fn with_snapshots(mut self, f: impl FnMut(Snapshot) + 'p) -> Self {
        self.snapshots = Some(Box::new(f));
        self
    }

    /// Runs `kinds` in turn with the exact Z3 synthesis step, sharing `limit` among them
    /// (the engine's own timeout is not read): an equal share of what is left to each when
    /// it starts, and what the later kinds leave to a kind its share stopped, resumed
    /// ([`Cegis::drive_shared`]).
    pub fn run_shared(&mut self, kinds: &[Kind], limit: Option<Duration>) -> Vec<Outcome> {
        let build = |c: &Cegis<'p>, kind| {
            let mut backend = Synth::new(c.p, kind, c.rlimit, c.state_encoding());
            backend.budgets = c.budgets;
            Ok::<_, std::convert::Infallible>(backend)
        };
        match self.drive_shared(kinds, limit, EngineName::Cegis, build) {
            Ok(runs) => runs.into_iter().map(|(o, _)| o).collect(),
            Err(never) => match never {},
        }
    }

    /// Runs one kind with the exact Z3 synthesis step.
    pub fn run(&mut self, kind: Kind) -> Outcome {
        // the kind's time counts from here: building the encoding is part of it
        let start = Instant::now();
        let mut backend = Synth::new(self.p, kind, self.rlimit, self.state_encoding());
        backend.budgets = self.budgets;
        self.drive(kind, start, backend).0
    }

    /// The problem.
    pub(crate) fn problem(&self) -> &'p Problem {
        self.p
    }
}

/// Z3 resource budget (`rlimit`) of a margin step in construction order (bounds
/// first); past it, [`Order::Untracked`] for the rest of the run. Z3's search follows
/// the assertion order, and neither order wins everywhere: case 1 at horizon 100 gets
/// no answer in 120 s in construction order (4·10⁹ units) and one in 4 s reversed
/// (7.5·10⁶), while at horizon 50 construction order's first plan (7.4·10⁷ units,
/// 3.8 s) seeds a better robust step (−0.753 against −0.633). Deterministic, like every
/// budget here.
const MARGIN_BUDGET: u32 = 150_000_000;

/// KKT candidates a run may add ([`Synth::add_kkt`]): each is a few hundred disjunctions
/// (case 1: 300 rows with the box), and one closed case 1's gap.
const KKT_BLOCKS: usize = 8;

/// The most rows (complementarity disjunctions) of a KKT candidate added before a stall:
/// case 1's has 312 (its path's 12 rows, 200 state-bound rows, U_F's 100 box ends) and
/// pursuit_di's at horizon 50 has 552; at horizon 100 one of about 1,200 made Z3's
/// optimizer preprocess its formulas for over 10 s past `--timeout`, in a phase that
/// cannot be interrupted (`opt::context::normalize`). The end-game's has no limit.
pub(super) const EAGER_KKT_ROWS: usize = 600;

/// Default patience ([`Cegis::with_patience`]): iterations without a better certified
/// cost or bound before a run with a certified plan stops. Case 1 cooperative improves
/// on iteration 1 only (then 298 iterations for nothing, DECISIONS "Case 1's optimality,
/// second round"); h50's best comes on iteration 6 of 17 in 60 s.
pub const DEFAULT_PATIENCE: usize = 20;

/// How the margin optimizer is built: construction order, within [`MARGIN_BUDGET`];
/// past it, for the rest of the run, its construction facts reversed and without the
/// moving counterexamples (a weaker relaxation, so its bound stays a bound). At horizon
/// 100, with one moving counterexample, the reversed second margin step ran past 100 s
/// or exhausted the budget, and took 2.4 s without it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Order {
    Construction,
    Untracked,
}

/// The synthesis step's encoding, kept across iterations.
pub(crate) struct Synth<'p> {
    p: &'p Problem,
    /// `uL ∈ U_L` and the fallback play's facts (every kind's).
    common: Vec<Bool>,
    /// `r ≤` the leader spec's robustness cap, when X bounds it.
    cap: Option<Bool>,
    /// The effort's facts (absolute values, maxima, the l2sq tangents so far).
    effort_facts: Vec<Bool>,
    /// Robust optimizations built (for unique witness names).
    robust_calls: usize,
    /// The robust step's seeds and multipliers, kept for a retry past its budget.
    robust_cache: Option<RobustCache>,
    /// Moving counterexamples added (for unique variable names).
    trackings: usize,
    /// KKT candidates added ([`Synth::add_kkt`]).
    kkts: usize,
    /// The KKT candidates' facts, one per path and atom.
    kkt_facts: Vec<Fact>,
    /// Empty-path facts added ([`Synth::add_empty_path`]), for unique variable names.
    empty_paths: usize,
    /// Response maps added (fresh variable names).
    responses: usize,
    /// The witness's play (cooperative): the KKT candidates' guards are read on it.
    witness: Option<crate::encode::Play>,
    /// The play of `(uL, 0)`: the robust step's atoms and the moving counterexamples'
    /// rows are read on it.
    nominal: crate::encode::Play,
    kind: Kind,
    enc: Encoder<'p>,
    ul: Inputs,
    r: usize,
    /// `(u_{t,j}, s_{t,j})` for the l2sq outer approximation.
    squares: Vec<(usize, usize)>,
    facts: Vec<Bool>,
    /// The combined objective `w_e·effort − w_r·r`.
    opt: Optimize,
    /// The margin alone (`max r`, effort facts left out), for the lexicographic fallback.
    margin_opt: Optimize,
    /// What `margin_opt` holds, in assertion order (to rebuild it), each marked whether
    /// it belongs to a moving counterexample.
    margin_facts: Vec<(Bool, bool)>,
    budgets: Budgets,
    /// How many of `margin_facts` are construction facts.
    core_facts: usize,
    /// How `margin_opt` is built ([`MARGIN_BUDGET`]).
    order: Order,
    /// Z3 resources (`rlimit` units) of the last margin step that answered.
    margin_usage: u64,
    objective: Lin,
    effort: Lin,
    /// Whether the combined objective is still tried (it is given up for good once it
    /// exhausts its resource budget, so runs stay deterministic).
    combined: bool,
    rlimit: u32,
    candidates: usize,
    /// The last lexicographic step's model (for [`Synth::polish`]).
    last_margin_model: Option<z3::Model>,
    /// The last step's model's value of its objective (the combined objective, or the
    /// margin), and of the margin: where its open limit is measured from
    /// ([`Backend::limit`]).
    last_value: Option<Rat>,
    last_margin: Option<Rat>,
}

mod backend;
mod driver;
mod effort;
mod facts;
mod relaxation;
mod robust_step;
mod run;
mod samples;
pub(crate) use samples::SplitMix;
#[cfg(test)]
mod tests;

pub(crate) use backend::{Backend, Claim, EngineCheck, Limit, Mode, Proof, Step};
pub(crate) use driver::clamp;
use driver::*;
use effort::*;
use robust_step::*;
