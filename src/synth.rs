//! The library entry point of synthesis: [`run`] takes a [`Problem`] and
//! [`SynthOptions`] (which engine, which kinds, the limits) and gives a [`SynthRun`]: one
//! engine-neutral record per kind ([`KindRun`]), from which `certificate::from_run`
//! writes the certificate and `report::synth_summary` the summary. `stackstl synth` is
//! this function and a printer; tests and users call it with types.
//!
//! ```no_run
//! use stackstl::problem::Problem;
//! use stackstl::synth::{self, SynthOptions};
//!
//! let text = std::fs::read_to_string("problems/paper/double_integrator.toml").unwrap();
//! let p = Problem::from_toml("double_integrator.toml", &text).unwrap();
//! let run = synth::run(&p, &SynthOptions::default(), |_| {}).unwrap();
//! let cert = stackstl::certificate::from_run(&p, &run);
//! println!("{}", cert.verdict);
//! ```

use std::time::{Duration, Instant};

use crate::cegis::{Cegis, Iteration, Outcome, Snapshot, DEFAULT_PATIENCE};
use crate::dynamics::Sequence;
use crate::game::CheckResult;
pub use crate::game::Kind;
use crate::interrupt::{Sent, Waited};
use crate::milp::{MilpError, MilpOptions, Solve};
use crate::problem::Problem;
use crate::qe::{Qe, QeOutcome, Query, Strategy};
use crate::rational::Rat;
pub use crate::stop::{EngineName, Stop};
use num_traits::{Signed, Zero};

/// Which plans are asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solution {
    /// Both kinds against a rational follower, the cheaper certified plan returned.
    Auto,
    /// A plan with a successful follower response (docs/DESIGN.md §1).
    Cooperative,
    /// A plan under which no successful response exists (the fallback is played).
    Antagonistic,
    /// A plan against any admissible follower input (the adversarial follower model).
    Adversarial,
}

impl Solution {
    /// The kinds run, in order.
    pub fn kinds(self) -> Vec<Kind> {
        match self {
            Solution::Auto => vec![Kind::Cooperative, Kind::Antagonistic],
            Solution::Cooperative => vec![Kind::Cooperative],
            Solution::Antagonistic => vec![Kind::Antagonistic],
            Solution::Adversarial => vec![Kind::Adversarial],
        }
    }

    /// The kinds run on `p`: [`Solution::kinds`], except that `auto` on a plain problem
    /// ([`Problem::is_plain`]) runs the cooperative kind only, the one that can have
    /// plans (plain synthesis).
    pub fn kinds_for(self, p: &Problem) -> Vec<Kind> {
        if self == Solution::Auto && p.is_plain() {
            vec![Kind::Cooperative]
        } else {
            self.kinds()
        }
    }
}

/// Which engine synthesizes.
#[derive(Debug, Clone)]
pub enum Engine {
    /// The CEGIS loop over Z3's relaxation.
    Cegis,
    /// The same loop over the paper's big-M MILP (HiGHS); every answer re-checked exactly.
    Milp(MilpOptions),
    /// The exists-forall engine: the quantified formula decided by Z3, exact bisection
    /// on the margin to `precision`.
    Qe {
        /// Z3's quantifier procedure.
        strategy: Strategy,
        /// The bisection's precision (positive).
        precision: Rat,
        /// The solvers each query is raced across ([`Qe::with_portfolio`]): whether Z3
        /// runs, and the external solvers (default: Z3 alone).
        portfolio: crate::portfolio::Portfolio,
    },
}

/// The loop engines' settings (`cegis`, `milp`); each field's default is the CLI's.
#[derive(Debug, Clone)]
pub struct LoopOptions {
    /// The seed of the initial samples (default 0).
    pub seed: u64,
    /// The number of random initial samples (default 0).
    pub samples: usize,
    /// The iteration limit per kind (default 100).
    pub max_iters: usize,
    /// Stop after this many iterations without a better cost or bound (default
    /// [`DEFAULT_PATIENCE`]).
    pub patience: usize,
    /// Keep one solver across iterations (default `true`; `false` rebuilds each one).
    pub incremental: bool,
    /// The robust step (default `true`).
    pub robust_step: bool,
    /// The robust step's local search (default `true`).
    pub local_search: bool,
    /// Moving counterexamples (default `true`).
    pub tracking: bool,
    /// KKT candidates as soon as a certified plan's worst response is seen (default
    /// `true`; `false`: only at a stall's end-game).
    pub eager_kkt: bool,
    /// How the encoders give states to Z3, the loop's and `qe`'s formula (default `None`:
    /// by the horizon, [`Cegis::with_states`], [`Qe::with_states`]).
    pub states: Option<crate::encode::StateEncoding>,
    /// MILP: clamp plans that overshoot U_L and go on after a disagreement (default `false`).
    pub repair: bool,
    /// A plan judged before the first iteration, kept when certified (default none;
    /// [`Cegis::with_warm_start`]).
    pub warm_start: Option<Sequence>,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            seed: 0,
            samples: 0,
            max_iters: 100,
            patience: DEFAULT_PATIENCE,
            incremental: true,
            robust_step: true,
            local_search: true,
            tracking: true,
            eager_kkt: true,
            states: None,
            repair: false,
            warm_start: None,
        }
    }
}

/// What to synthesize and how.
#[derive(Debug, Clone)]
pub struct SynthOptions {
    /// The kinds asked for (default [`Solution::Auto`]).
    pub solution: Solution,
    /// The engine (default [`Engine::Cegis`]).
    pub engine: Engine,
    /// The wall-clock limit of the whole run, shared among the kinds (default none).
    pub timeout: Option<Duration>,
    /// The loop engines' settings.
    pub loop_options: LoopOptions,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            solution: Solution::Auto,
            engine: Engine::Cegis,
            timeout: None,
            loop_options: LoopOptions::default(),
        }
    }
}

/// What one engine recorded for one kind.
#[derive(Debug, Clone)]
pub enum EngineRun {
    /// A CEGIS loop run (Z3 or HiGHS), with the MILPs it solved (HiGHS only).
    Loop(Outcome, Vec<Solve>),
    /// An exists-forall run.
    Qe(QeOutcome),
}

/// One kind's run, whichever engine ran it.
#[derive(Debug, Clone)]
pub struct KindRun(pub EngineRun);

impl KindRun {
    /// The kind.
    pub fn kind(&self) -> Kind {
        match &self.0 {
            EngineRun::Loop(o, _) => o.kind,
            EngineRun::Qe(o) => o.kind,
        }
    }

    /// Why it stopped.
    pub fn stop(&self) -> &Stop {
        match &self.0 {
            EngineRun::Loop(o, _) => &o.stop,
            EngineRun::Qe(o) => &o.stop,
        }
    }

    /// The best certified plan's check.
    pub fn best(&self) -> Option<&CheckResult> {
        match &self.0 {
            EngineRun::Loop(o, _) => o.best.as_ref(),
            EngineRun::Qe(o) => o.best.as_ref(),
        }
    }

    /// The certified worst-case cost of the best plan.
    pub fn cost(&self) -> Option<&Rat> {
        self.best()
            .and_then(|r| r.worst_case.as_ref())
            .map(|w| &w.cost)
    }

    /// The engine's name in the certificate (`cegis`, `milp`, `qe`).
    pub fn engine(&self) -> EngineName {
        match &self.0 {
            EngineRun::Loop(o, _) => o.engine,
            EngineRun::Qe(_) => EngineName::Qe,
        }
    }

    /// The loop's outcome, for a loop engine.
    pub fn loop_outcome(&self) -> Option<&Outcome> {
        match &self.0 {
            EngineRun::Loop(o, _) => Some(o),
            EngineRun::Qe(_) => None,
        }
    }

    /// The exists-forall outcome, for `qe`.
    pub fn qe_outcome(&self) -> Option<&QeOutcome> {
        match &self.0 {
            EngineRun::Qe(o) => Some(o),
            EngineRun::Loop(..) => None,
        }
    }

    /// What the run proved about its kind: "no plan", a lower bound on the cost of
    /// every plan of the kind, or nothing; with, for `qe`, the unsat margin query the
    /// bound comes from.
    pub fn bound(&self, p: &Problem) -> (KindBound, Option<(Rat, bool)>) {
        match &self.0 {
            EngineRun::Loop(o, _) => (loop_bound(o), None),
            EngineRun::Qe(o) => qe_bound(p, o),
        }
    }

    /// The proven upper bound on the worst-case margin of every plan of the kind, when
    /// its cost bound was proven through the margin: a margin-first step's, `qe`'s last
    /// unsat margin query, or any bound when the cost has no effort term (then the cost
    /// is `−w_r` times the margin).
    pub fn margin_bound(&self, p: &Problem) -> Option<Rat> {
        let (bound, query) = self.bound(p);
        let KindBound::AtLeast(b) = bound else {
            return None;
        };
        let wr = &p.cost.robustness_weight;
        if let Some((m, _)) = query {
            return Some(m);
        }
        let o = self.loop_outcome()?;
        if let Some(m) = &o.proven_margin {
            return Some(m.clone());
        }
        (p.cost.effort_weight.is_zero() && wr.is_positive()).then(|| -(b / wr))
    }
}

/// The margin claims over every kind asked for: the largest of the kinds' proven margin
/// bounds (when every kind is decided, each bound proven through the margin, and some
/// kind has a plan) and whether the returned plan's worst-case margin meets it. Each
/// entry is a kind's cost bound and its margin bound ([`KindRun::margin_bound`]).
pub fn combined_margin(
    bounds: &[(KindBound, Option<Rat>)],
    chosen_margin: Option<&Rat>,
) -> (Option<Rat>, bool) {
    let mut largest: Option<Rat> = None;
    for (b, m) in bounds {
        match (b, m) {
            (KindBound::NoPlan, _) => {}
            (KindBound::AtLeast(_), Some(m)) => {
                if largest.as_ref().is_none_or(|l| m > l) {
                    largest = Some(m.clone());
                }
            }
            _ => return (None, false),
        }
    }
    let optimal = matches!((&largest, chosen_margin), (Some(m), Some(c)) if m == c);
    (largest, optimal)
}

/// What a CEGIS or MILP run proved about its kind.
fn loop_bound(o: &Outcome) -> KindBound {
    match (&o.stop, &o.proven_bound) {
        (Stop::NoPlan, _) => KindBound::NoPlan,
        (_, Some(b)) => KindBound::AtLeast(b.clone()),
        _ => KindBound::Open,
    }
}

/// What a `qe` run proved about its kind: "no plan", or the cost bound of its last
/// unsat margin query (no plan reaches the margin `m`, so with effort ≥ 0 every plan
/// costs at least `−w_r·m`), with that query.
fn qe_bound(p: &Problem, o: &QeOutcome) -> (KindBound, Option<(Rat, bool)>) {
    if o.stop == Stop::NoPlan {
        return (KindBound::NoPlan, None);
    }
    let last = o
        .queries
        .iter()
        .rev()
        .find(|q| q.answer == "unsat" && q.margin.is_some());
    let weights_fit = p.cost.robustness_weight > Rat::from_integer(0.into())
        && p.cost.effort_weight >= Rat::from_integer(0.into());
    match last {
        Some(q) if weights_fit => {
            let m = q.margin.clone().expect("a margin query");
            (
                KindBound::AtLeast(-(&p.cost.robustness_weight * &m)),
                Some((m, q.strict)),
            )
        }
        _ => (KindBound::Open, None),
    }
}

/// What one kind's run proved about the cost of its plans.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum KindBound {
    /// No plan of the kind exists (proven).
    NoPlan,
    /// Every plan of the kind costs at least this (proven).
    AtLeast(Rat),
    /// Nothing proven: the kind is open.
    Open,
}

/// The claims over every kind asked for: the cost bound (the least of the kinds' bounds,
/// when every kind is decided and some has a plan) and whether the returned plan's cost
/// meets it. A kind left open leaves both unproven, whatever the others proved.
pub fn combined_claims(bounds: &[KindBound], chosen_cost: Option<&Rat>) -> (Option<Rat>, bool) {
    if bounds.contains(&KindBound::Open) {
        return (None, false);
    }
    let least = bounds
        .iter()
        .filter_map(|b| match b {
            KindBound::AtLeast(r) => Some(r),
            _ => None,
        })
        .min()
        .cloned();
    let optimal = matches!((&least, chosen_cost), (Some(b), Some(c)) if b == c);
    (least, optimal)
}

/// A synthesis run: every asked kind's record, in the order run.
#[derive(Debug, Clone)]
pub struct SynthRun {
    /// What was asked.
    pub options: SynthOptions,
    /// Each kind's run.
    pub kinds: Vec<KindRun>,
    /// The loop engines' initial samples (empty for `qe`).
    pub samples: Vec<Sequence>,
    /// Wall time of the whole run.
    pub elapsed: Duration,
}

impl SynthRun {
    /// The kind whose plan is returned: the cheapest certified one (the first among
    /// equals).
    pub fn chosen(&self) -> Option<&KindRun> {
        self.kinds
            .iter()
            .filter(|k| k.best().is_some())
            .min_by(|a, b| a.cost().cmp(&b.cost()))
    }

    /// A loop (`cegis`) run from outcomes its caller produced by driving [`Cegis`]
    /// itself, in the order run: what `certificate::from_run` and the summary read.
    pub fn from_outcomes(
        solution: Solution,
        outcomes: Vec<Outcome>,
        samples: Vec<Sequence>,
        elapsed: Duration,
    ) -> SynthRun {
        SynthRun {
            options: SynthOptions {
                solution,
                ..SynthOptions::default()
            },
            kinds: outcomes
                .into_iter()
                .map(|o| KindRun(EngineRun::Loop(o, Vec::new())))
                .collect(),
            samples,
            elapsed,
        }
    }

    /// Whether every kind is proven to have no plan.
    pub fn no_plan(&self) -> bool {
        self.kinds.iter().all(|k| k.stop() == &Stop::NoPlan)
    }

    /// The MILP settings, when the MILP engine ran.
    pub fn milp(&self) -> Option<&MilpOptions> {
        match &self.options.engine {
            Engine::Milp(o) => Some(o),
            _ => None,
        }
    }

    /// Whether MILP plans were repaired (`--repair`).
    pub fn repair(&self) -> bool {
        self.options.loop_options.repair
    }
}

/// Why synthesis could not start.
#[derive(Debug)]
pub enum SynthError {
    /// The MILP encoding cannot be built (an unbounded big-M, an option out of range).
    Milp(MilpError),
}

impl std::fmt::Display for SynthError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SynthError::Milp(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SynthError {}

/// What the loop's worker tells the run while it goes.
enum Heard {
    /// An iteration, for the progress lines.
    Iteration(Kind, Box<Iteration>),
    /// A kind's outcome so far.
    Snapshot(Box<Snapshot>),
}

/// The loop engine as `l` sets it (its progress and snapshots are the caller's).
fn loop_engine<'a>(p: &'a Problem, l: &LoopOptions) -> Cegis<'a> {
    Cegis::new(p)
        .with_seed(l.seed)
        .with_samples(l.samples)
        .with_iter_limit(l.max_iters)
        .with_patience(Some(l.patience))
        .with_incremental(l.incremental)
        .with_robust_step(l.robust_step)
        .with_local_search(l.local_search)
        .with_tracking(l.tracking)
        .with_eager_kkt(l.eager_kkt)
        .with_states(l.states)
        .with_repair(l.repair)
        .with_warm_start(l.warm_start.clone())
}

/// Why a run whose worker is left behind stopped: the stop requested, or its time.
fn stop_now() -> Stop {
    if crate::interrupt::requested() {
        Stop::requested(crate::interrupt::over_memory())
    } else {
        Stop::Timeout
    }
}

/// The loop's kinds when its worker was left behind or failed: each kind's outcome after
/// its last iteration (a kind that had not stopped stops with `stop`), or, for a kind
/// not begun, an empty one.
fn left_behind(
    engine: EngineName,
    kinds: &[Kind],
    last: Vec<Option<Snapshot>>,
    stop: Stop,
) -> Vec<Outcome> {
    kinds
        .iter()
        .zip(last)
        .map(|(&kind, snap)| match snap {
            Some(Snapshot {
                outcome,
                stopped: true,
                ..
            }) => outcome,
            Some(Snapshot { mut outcome, .. }) => {
                outcome.stop = stop.clone();
                outcome
            }
            None => {
                let mut out = Outcome::empty(kind, engine, Vec::new());
                out.stop = stop.clone();
                out
            }
        })
        .collect()
}

/// A `qe` kind whose worker was still running when its time was up (or a stop was
/// requested), or failed ([`crate::interrupt::detached`]): the outcome it last reported
/// (or none: no query answered), with the stop `stop`.
fn abandoned(kind: Kind, last: Option<QeOutcome>, begun: Instant, stop: Stop) -> QeOutcome {
    let mut out = last.unwrap_or_else(|| QeOutcome::empty(kind));
    out.stop = stop;
    out.elapsed = begun.elapsed();
    out
}

/// The time limit of the `i`-th of `n` kinds: an equal share of what is left, so that
/// under `auto` the first kind cannot starve the second (what one leaves unused goes on).
/// The loop engines share it as [`Cegis::run_shared`] does, which also gives back to the
/// first what the second left; `qe` runs cannot be resumed.
fn share(limit: Option<Duration>, start: Instant, i: usize, n: usize) -> Option<Duration> {
    limit.map(|l| l.saturating_sub(start.elapsed()) / (n - i).max(1) as u32)
}

/// What a run reports while it goes: a loop engine's iteration, or a `qe` query.
#[derive(Debug, Clone, Copy)]
pub enum Progress<'a> {
    /// A CEGIS iteration of a kind (`cegis`, `milp`).
    Iteration(Kind, &'a Iteration),
    /// An answered query of the exists-forall engine.
    Query(Kind, &'a Query),
}

/// Synthesizes `p` as `opts` asks: each kind in turn, with its share of the time limit
/// (the loop engines: [`Cegis::run_shared`]); `progress` hears every loop iteration and
/// every `qe` query.
pub fn run(
    p: &Problem,
    opts: &SynthOptions,
    progress: impl FnMut(Progress<'_>),
) -> Result<SynthRun, SynthError> {
    let start = Instant::now();
    // SIGINT and the deadline cut the query in flight (crate::interrupt::watched)
    let deadline = opts.timeout.and_then(|t| start.checked_add(t));
    crate::interrupt::watched(deadline, || run_watched(p, opts, start, progress))
}

fn run_watched(
    p: &Problem,
    opts: &SynthOptions,
    start: Instant,
    mut progress: impl FnMut(Progress<'_>),
) -> Result<SynthRun, SynthError> {
    let kinds = opts.solution.kinds_for(p);
    let n = kinds.len();
    let mut runs = Vec::new();
    let mut samples = Vec::new();
    match &opts.engine {
        Engine::Qe {
            strategy,
            precision,
            portfolio,
        } => {
            for (i, k) in kinds.into_iter().enumerate() {
                let limit = share(opts.timeout, start, i, n);
                let begun = Instant::now();
                let owned = (p.clone(), precision.clone(), *strategy, portfolio.clone());
                let states = opts.loop_options.states;
                // Z3's quantifier projection does not check its interrupt: the kind runs on a
                // worker, and the run goes on without it once its time is up (with the
                // last outcome it reported), so that it ends within its limit.
                let deadline = limit.map(|l| begun + l);
                let work = move |tx: &std::sync::mpsc::Sender<_>| {
                    let (p, precision, strategy, portfolio) = owned;
                    // the time left of the same deadline the worker is watched to
                    let left = deadline.map(|d| d.saturating_duration_since(Instant::now()));
                    let engine = Qe::new(&p)
                        .with_precision(precision)
                        .with_timeout(left)
                        .with_strategy(strategy)
                        .with_portfolio(portfolio)
                        .with_states(states);
                    engine.run_reporting(k, &mut |_, q, out| {
                        let _ = tx.send(Sent::Report((q.clone(), out.clone())));
                    })
                };
                let mut last: Option<QeOutcome> = None;
                let heard = |(q, out): (Query, QeOutcome)| {
                    progress(Progress::Query(k, &q));
                    last = Some(out);
                };
                let out = match crate::interrupt::detached(deadline, work, heard) {
                    Waited::Done(out) => out,
                    Waited::Late => abandoned(k, last.take(), begun, stop_now()),
                    Waited::Failed => {
                        let why = "the qe worker ended without an answer".to_string();
                        abandoned(k, last.take(), begun, Stop::SolverUnknown(why))
                    }
                };
                runs.push(KindRun(EngineRun::Qe(out)));
            }
        }
        Engine::Milp(_) | Engine::Cegis => {
            let milp = match &opts.engine {
                Engine::Milp(m) => Some(m.clone()),
                _ => None,
            };
            let name = match milp {
                Some(_) => EngineName::Milp,
                None => EngineName::Cegis,
            };
            let l = opts.loop_options.clone();
            samples = loop_engine(p, &l).samples();
            let (owned, worker_kinds, limit) = (p.clone(), kinds.clone(), opts.timeout);
            // On a worker, as `qe`'s kinds: the run ends within its limit with what the
            // kinds had (their outcomes after their last iteration), whatever phase the
            // worker is in (neither building an encoding nor building the MILP's model
            // and handing it to HiGHS can be interrupted).
            type Ran = Result<Vec<(Outcome, Vec<Solve>)>, MilpError>;
            let work = move |tx: &std::sync::mpsc::Sender<Sent<Heard, Ran>>| -> Ran {
                let mut engine = loop_engine(&owned, &l)
                    .with_progress(|k, it| {
                        let _ = tx.send(Sent::Report(Heard::Iteration(k, Box::new(it.clone()))));
                    })
                    .with_snapshots(|s| {
                        let _ = tx.send(Sent::Report(Heard::Snapshot(Box::new(s))));
                    });
                match &milp {
                    Some(m) => engine.run_milp_shared(&worker_kinds, m, limit),
                    None => Ok(engine
                        .run_shared(&worker_kinds, limit)
                        .into_iter()
                        .map(|o| (o, Vec::new()))
                        .collect()),
                }
            };
            let mut last: Vec<Option<Snapshot>> = vec![None; n];
            let heard = |h: Heard| match h {
                Heard::Iteration(k, it) => progress(Progress::Iteration(k, &it)),
                Heard::Snapshot(s) => {
                    let slot = s.slot;
                    last[slot] = Some(*s);
                }
            };
            let deadline = opts.timeout.and_then(|t| start.checked_add(t));
            // a kind left behind keeps its outcome; its MILP solve log stays on the
            // worker (written empty)
            let unsolved = |o: Vec<Outcome>| o.into_iter().map(|o| (o, Vec::new())).collect();
            let outcomes = match crate::interrupt::detached(deadline, work, heard) {
                Waited::Done(ran) => ran.map_err(SynthError::Milp)?,
                Waited::Late => unsolved(left_behind(name, &kinds, last, stop_now())),
                Waited::Failed => {
                    let why = "the synthesis worker ended without an answer".to_string();
                    unsolved(left_behind(name, &kinds, last, Stop::SolverUnknown(why)))
                }
            };
            runs = outcomes
                .into_iter()
                .map(|(o, s)| KindRun(EngineRun::Loop(o, s)))
                .collect();
        }
    }
    Ok(SynthRun {
        options: opts.clone(),
        kinds: runs,
        samples,
        elapsed: start.elapsed(),
    })
}

/// A least-violating run (`synth --least-violating`, docs/DECISIONS.md "Least-violating
/// plans"): the problem with the leader's robustness raised by `shift` and its synthesis
/// run. A plan of that problem with worst-case robustness `m` is a plan of the original
/// with worst-case robustness `m − shift` (and cost `+ w_r·shift`), its bound likewise:
/// every claim carries over by the one exact identity `ρ(raised(φ, c)) = ρ(φ) + c`.
#[derive(Debug, Clone)]
pub struct LeastViolating {
    /// `c`: how far the leader's robustness is raised.
    pub shift: Rat,
    /// The raised problem ([`Problem::with_leader_raised`]).
    pub problem: Problem,
    /// Its synthesis run.
    pub run: SynthRun,
}

/// The largest the leader's robustness can fall below zero on an admissible play, plus
/// one, when the state bounds say (the robustness cap of `¬φL`): raised by this, every
/// admissible play meets the leader spec with margin ≥ 1, so the raised problem's plans
/// are every plan whose fallback and responses are admissible.
pub fn least_violating_shift(p: &Problem) -> Option<Rat> {
    let neg = crate::stl::nnf(&crate::stl::Core::Not(Box::new(p.leader.core.clone())));
    p.robustness_cap(neg.core())
        .map(|c| c + Rat::from_integer(1.into()))
}

/// The plan maximizing the worst-case leader robustness, negative or not: synthesis on
/// the problem raised by [`least_violating_shift`] (else by 1, 2, 4, … while that is
/// proven to have no plan, at most 2⁴⁰), with `opts` (each run its own time limit).
pub fn least_violating(
    p: &Problem,
    opts: &SynthOptions,
    mut progress: impl FnMut(Progress<'_>),
) -> Result<LeastViolating, SynthError> {
    let capped = least_violating_shift(p);
    let mut shift = capped
        .clone()
        .unwrap_or_else(|| Rat::from_integer(1.into()));
    loop {
        let raised = p.with_leader_raised(&shift);
        let run = run(&raised, opts, &mut progress)?;
        // with the cap's shift every admissible play already meets the raised spec: a
        // "no plan" there is not the leader spec's doing, and raising further cannot help
        let doubled = &shift * Rat::from_integer(2.into());
        let again =
            capped.is_none() && run.no_plan() && doubled <= Rat::from_integer((1u64 << 40).into());
        if !again {
            return Ok(LeastViolating {
                shift,
                problem: raised,
                run,
            });
        }
        shift = doubled;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A worker left behind: a kind that had stopped keeps its stop, one caught between
    /// iterations takes the run's, with what it had (its plan's record, its history), and
    /// a kind not begun is an empty outcome with the run's stop.
    #[test]
    fn the_kinds_of_a_worker_left_behind_keep_what_they_had() {
        let kinds = [Kind::Cooperative, Kind::Antagonistic];
        let mut done = Outcome::empty(Kind::Cooperative, EngineName::Cegis, Vec::new());
        done.stop = Stop::Gap;
        done.proven_bound = Some(Rat::from_integer((-1).into()));
        let mut going = Outcome::empty(Kind::Antagonistic, EngineName::Cegis, Vec::new());
        going.last_plan = Some(vec![vec![Rat::zero()]]);
        let snap = |slot, outcome, stopped| {
            Some(Snapshot {
                slot,
                outcome,
                stopped,
            })
        };
        let out = left_behind(
            EngineName::Cegis,
            &kinds,
            vec![snap(0, done, true), snap(1, going, false)],
            Stop::Timeout,
        );
        assert_eq!(out[0].stop, Stop::Gap);
        assert_eq!(out[0].proven_bound, Some(Rat::from_integer((-1).into())));
        assert_eq!(out[1].stop, Stop::Timeout);
        assert!(out[1].last_plan.is_some());
        let out = left_behind(
            EngineName::Milp,
            &kinds,
            vec![None, None],
            Stop::Interrupted,
        );
        assert_eq!(out.len(), 2);
        assert!(out.iter().all(|o| o.engine == EngineName::Milp));
        assert!(out
            .iter()
            .all(|o| o.stop == Stop::Interrupted && o.history.is_empty()));
        assert_eq!(out[1].kind, Kind::Antagonistic);
    }
}
