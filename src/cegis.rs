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
use crate::relax::{self, Fact};
use crate::robust;

/// What a counterexample broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
    /// The synthesis margin `r`.
    pub margin: Option<Rat>,
    /// The certified worst-case cost of this iteration's plan, if it was certified.
    pub certified: Option<Rat>,
    /// The counterexample found (and what it broke), if any.
    pub counterexample: Option<(Sequence, Broke)>,
    /// Time in the synthesis step.
    pub synth_time: Duration,
    /// Time in the verification step.
    pub verify_time: Duration,
    /// The certified worst-case cost of the robust step's plan, when that step ran in
    /// this iteration and its plan was certified ([`Backend::restricted`]).
    pub robust: Option<Rat>,
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stop {
    /// A certified plan whose cost meets the proven bound (within the tolerance).
    Optimal,
    /// A certified plan; the proven bound leaves a gap the engine cannot close (the
    /// lexicographic fallback, or the effort approximation at its limit).
    Gap,
    /// The relaxation is infeasible: no plan of this kind exists (proven).
    NoPlan,
    /// The iteration limit was reached.
    IterationLimit,
    /// A plan is certified, and neither its cost nor the relaxation's bound improved in
    /// this many iterations ([`Cegis::with_patience`]).
    Stalled(usize),
    /// The wall-clock limit was reached.
    Timeout,
    /// Interrupted (SIGINT; [`crate::interrupt`]).
    Interrupted,
    /// A solver answered `unknown`.
    SolverUnknown(String),
    /// The engine claimed a plan valid and the exact checker refuted it (MILP engine
    /// without `--repair`): a soundness disagreement, reported, never hidden.
    Refuted(String),
    /// The engine claimed its synthesis step infeasible and the exact relaxation over
    /// the same candidates has a plan (MILP engine): a disagreement.
    Disputed(String),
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
    /// Iteration records.
    pub history: Vec<Iteration>,
    /// Every counterexample, with the iteration that found it.
    pub counterexamples: Vec<(usize, Sequence, Broke)>,
    /// Disagreements between the engine and the exact checker, by iteration.
    pub disagreements: Vec<(usize, String)>,
    /// Which backend ran the synthesis step (`cegis`: Z3, `milp`: HiGHS).
    pub engine: &'static str,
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
}

impl Outcome {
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
    budgets: Budgets,
    progress: Option<Progress<'p>>,
}

impl std::fmt::Debug for Cegis<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Cegis({}, {} iterations)", self.p.name, self.iter_limit)
    }
}

/// SplitMix64: a tiny, stable, seeded generator (the same samples on every platform).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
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
            budgets: Budgets::DEFAULT,
            progress: None,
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
    /// When the exact checker refutes a plan the engine claimed valid (the MILP
    /// engine's soundness cross-check), add its counterexample to the candidates and go
    /// on (default false: stop and report the disagreement).
    pub fn with_repair(mut self, on: bool) -> Self {
        self.repair = on;
        self
    }
    /// A callback after each iteration (progress reporting).
    pub fn with_progress(mut self, f: impl FnMut(Kind, &Iteration) + 'p) -> Self {
        self.progress = Some(Box::new(f));
        self
    }

    /// Seeded random follower sequences from a rational grid of `U_F` (9 points per axis).
    pub fn samples(&self) -> Vec<Sequence> {
        let p = self.p;
        let mut rng = SplitMix(self.seed);
        let mut out = Vec::new();
        let mut tries = 0;
        while out.len() < self.samples && tries < 100 * (self.samples + 1) {
            tries += 1;
            let seq: Sequence = (0..p.horizon)
                .map(|_| {
                    (0..p.follower_inputs.len())
                        .map(|j| {
                            let lo = p.follower_set.lower[j].clone().unwrap_or_else(Rat::zero);
                            let hi = p.follower_set.upper[j].clone().unwrap_or_else(Rat::zero);
                            let k = Rat::from_integer(((rng.next() % 9) as i64).into());
                            &lo + (&hi - &lo) * k / Rat::from_integer(8.into())
                        })
                        .collect()
                })
                .collect();
            if dynamics::input_violation(&p.follower_set, &seq).is_none() {
                out.push(seq);
            }
        }
        out
    }

    /// Runs one kind with the exact Z3 synthesis step.
    pub fn run(&mut self, kind: Kind) -> Outcome {
        let mut backend = Synth::new(self.p, kind, self.rlimit);
        backend.budgets = self.budgets;
        self.drive(kind, backend).0
    }

    /// The problem.
    pub(crate) fn problem(&self) -> &'p Problem {
        self.p
    }

    /// The one CEGIS loop, over any synthesis backend (the MILP's: `milp.rs`).
    pub(crate) fn drive<B: Backend>(&mut self, kind: Kind, mut synth: B) -> (Outcome, B) {
        let start = Instant::now();
        let deadline = self.timeout.map(|t| start + t);
        let p = self.p;
        let checker = Checker::new(p);
        let mut candidates = self.samples();
        if kind == Kind::Adversarial {
            candidates.insert(0, p.fallback.clone());
        }
        let mut out = Outcome {
            kind,
            stop: Stop::IterationLimit,
            best: None,
            best_iteration: None,
            last_plan: None,
            proven_bound: None,
            history: Vec::new(),
            counterexamples: Vec::new(),
            disagreements: Vec::new(),
            engine: synth.engine(),
            candidates: Vec::new(),
            facts: candidates.iter().cloned().map(Fact::Candidate).collect(),
            elapsed: Duration::ZERO,
            first_certified: None,
        };
        let mut cuts: Vec<Sequence> = Vec::new();
        // The robust step: not yet tried, or (out of its budget) waiting for a
        // certified plan, with the seed it was tried at.
        let mut restricted = RobustStep::Pending;
        let paths = (self.tracking && kind == Kind::Cooperative).then(|| robust::Paths::new(p));
        let maps = crate::dynamics::AffineMaps::new(p);
        let mut trackings: Vec<robust::Tracking> = Vec::new();
        // The largest bound so far and its iteration (the patience's other clock).
        let mut best_bound: Option<(Rat, usize)> = None;
        // The stall's end-game (one KKT candidate, one more iteration): not begun (`None`),
        // or begun, with the worst response whose KKT candidate it added (re-added after a
        // `--no-incremental` rebuild).
        let mut endgame: Option<Option<Worst>> = None;
        for c in &candidates {
            synth.add_candidate(c);
        }
        for index in 1..=self.iter_limit {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                out.stop = Stop::Timeout;
                break;
            }
            if crate::interrupt::requested() {
                out.stop = Stop::Interrupted;
                break;
            }
            let room = (&mut endgame, true);
            if self.stalled(&mut synth, &mut out, index, &best_bound, room, deadline) {
                break;
            }
            if !self.incremental && index > 1 {
                if let Some(fresh) = synth.rebuilt() {
                    synth = fresh;
                    for c in &candidates {
                        synth.add_candidate(c);
                    }
                    for plan in &cuts {
                        synth.refine_effort(plan);
                    }
                    for tr in &trackings {
                        synth.add_tracking(tr);
                    }
                    if let Some(Some((plan, response, rho))) = &endgame {
                        synth.add_kkt(plan, response, rho);
                    }
                    for f in out.facts.iter().filter(|f| matches!(f, Fact::EmptyPath(_))) {
                        synth.add_fact(f);
                    }
                }
            }
            let t0 = Instant::now();
            let step = synth.solve(deadline);
            let synth_time = t0.elapsed();
            let mut it = Iteration {
                index,
                candidates: candidates.len(),
                bound: None,
                margin: None,
                certified: None,
                counterexample: None,
                synth_time,
                verify_time: Duration::ZERO,
                robust: None,
            };
            let (plan, margin, bound) = match step {
                Step::Infeasible => {
                    out.stop = Stop::NoPlan;
                    self.report(kind, &it);
                    out.history.push(it);
                    break;
                }
                Step::Disputed(why) => {
                    out.disagreements.push((index, why.clone()));
                    out.stop = Stop::Disputed(why);
                    self.report(kind, &it);
                    out.history.push(it);
                    break;
                }
                Step::Unknown(why) => {
                    out.stop = if crate::interrupt::requested() {
                        Stop::Interrupted
                    } else if expired(deadline) {
                        Stop::Timeout
                    } else {
                        Stop::SolverUnknown(why)
                    };
                    out.history.push(it);
                    break;
                }
                Step::Plan {
                    plan,
                    margin,
                    bound,
                } => (plan, margin, bound),
            };
            // The patience's bound clock: a bound larger by more than the engine's
            // tolerance (the MILP's float noise is not progress) restarts it, and so does
            // one that falls by as much (the step changed mode, to margin first or past
            // `Order::Untracked`: a weaker relaxation, whose own bounds count from here).
            let tol = synth.tolerance(&self.tolerance);
            if best_bound
                .as_ref()
                .is_none_or(|(b, _)| &bound - b > tol || b - &bound > tol)
            {
                best_bound = Some((bound.clone(), index));
            }
            it.bound = Some(bound.clone());
            it.margin = Some(margin.clone());
            out.last_plan = Some(plan.clone());
            // The best certified plan so far may already meet this iteration's bound.
            if let Some(stop) = close(&synth, &mut out, &bound, &self.tolerance, deadline) {
                if stop != Stop::Timeout {
                    self.report(kind, &it);
                }
                out.stop = stop;
                out.history.push(it);
                break;
            }

            let t1 = Instant::now();
            // The engine's own verification step, if it has one (the MILP's
            // counterexample query); the exact checker judges whatever it accepts.
            let claimed_valid = match synth.engine_check(&plan, &margin, deadline) {
                EngineCheck::Exact => false,
                EngineCheck::Valid => true,
                EngineCheck::Unknown(why) => {
                    it.verify_time = t1.elapsed();
                    out.stop = if expired(deadline) {
                        Stop::Timeout
                    } else {
                        Stop::SolverUnknown(why)
                    };
                    out.history.push(it);
                    break;
                }
                EngineCheck::Counterexample(c) => {
                    // The engine's step goes on, but its plan may still be certified
                    // exactly (a worst case just below the synthesis margin): keep it.
                    if let Ok(r) = checker.check(&plan, &check_options(kind, deadline)) {
                        if r.verdict == wanted(kind) {
                            it.certified = r.worst_case.as_ref().map(|w| w.cost.clone());
                            keep_if_better(&mut out, r, index, start);
                        }
                    }
                    it.verify_time = t1.elapsed();
                    let broke = self.classify(kind, &plan, &c);
                    if !add_counterexample(&mut synth, &mut candidates, &mut out, &mut it, c, broke)
                    {
                        out.stop = Stop::SolverUnknown(
                            "the engine's counterexample repeated a candidate".into(),
                        );
                        out.history.push(it);
                        break;
                    }
                    self.report(kind, &it);
                    out.history.push(it);
                    continue;
                }
            };
            let mut plan = plan;
            if claimed_valid && self.repair {
                if let Some(v) = dynamics::input_violation(&p.leader_set, &plan) {
                    // a floating-point plan may overshoot U_L's box by the solver's
                    // tolerance: recorded as a disagreement, repaired by clamping
                    out.disagreements.push((
                        index,
                        format!(
                            "the {} engine's plan of iteration {index} leaves U_L ({v}); clamped into its box",
                            synth.engine()
                        ),
                    ));
                    plan = clamp(&p.leader_set, &plan);
                    out.last_plan = Some(plan.clone());
                }
            }
            let opts = check_options(kind, deadline);
            let r = match checker.check(&plan, &opts) {
                Ok(r) => r,
                Err(e) => {
                    out.stop = Stop::SolverUnknown(e.to_string());
                    out.history.push(it);
                    break;
                }
            };
            it.verify_time = t1.elapsed();
            let wanted = wanted(kind);
            if r.verdict == Verdict::Unknown {
                out.stop = if crate::interrupt::requested() {
                    Stop::Interrupted
                } else if expired(deadline) {
                    Stop::Timeout
                } else {
                    Stop::SolverUnknown(r.reason.clone())
                };
                out.history.push(it);
                break;
            }
            let mut next: Option<(Sequence, Broke)> = None;
            if r.verdict == wanted {
                let w = r.worst_case.clone();
                let certified = w.as_ref().map(|w| w.cost.clone());
                it.certified.clone_from(&certified);
                keep_if_better(&mut out, r.clone(), index, start);
                if let Some(w) = &w {
                    // A best response below the synthesis margin is a counterexample: the
                    // worst one, or (unattained infimum) the bracketing one, by its own value.
                    let own = if w.attained {
                        Some(&w.leader_robustness)
                    } else {
                        w.upper.as_ref()
                    };
                    if let (Some(v), Some(resp)) = (own, &w.response) {
                        if v < &margin && kind != Kind::Antagonistic {
                            next = Some((resp.clone(), Broke::CostBound));
                        }
                    }
                }
                if claimed_valid {
                    if let Some((_, Broke::CostBound)) = &next {
                        let why = format!(
                            "the {} engine found no response below margin {} for the plan of iteration {index}; the exact worst case is {}",
                            synth.engine(),
                            crate::rational::format_rational(&margin),
                            w.as_ref().map_or("-".into(), |w| crate::rational::format_rational(&w.leader_robustness))
                        );
                        out.disagreements.push((index, why));
                        if !self.repair {
                            // the plan stands, at its exact (lower) worst case
                            out.stop = Stop::Gap;
                            self.report(kind, &it);
                            out.history.push(it);
                            break;
                        }
                    }
                }
                if next.is_none() {
                    if let Some(stop) = close(&synth, &mut out, &bound, &self.tolerance, deadline) {
                        if stop != Stop::Timeout {
                            self.report(kind, &it);
                        }
                        out.stop = stop;
                        out.history.push(it);
                        break;
                    }
                    if synth.refinable() {
                        // Only the effort approximation separates bound and value: refine it.
                        synth.refine_effort(&plan);
                        cuts.push(plan.clone());
                        out.facts.push(Fact::TangentCut(plan.clone()));
                    } else {
                        // Nothing left to tighten. Try the least-effort plan of the
                        // same cell (kept only if its certified cost is lower), then
                        // prove the bound and report the gap.
                        if synth.lexicographic() {
                            if let Some(polished) = synth.polish(&margin, deadline) {
                                if let Ok(r2) = checker.check(&polished, &opts) {
                                    let c2 = (r2.verdict == wanted)
                                        .then(|| r2.worst_case.as_ref().map(|w| w.cost.clone()))
                                        .flatten();
                                    let cur = out
                                        .best
                                        .as_ref()
                                        .and_then(|b| b.worst_case.as_ref())
                                        .map(|w| w.cost.clone());
                                    if let (Some(c2), Some(cur)) = (c2, cur) {
                                        if c2 < cur {
                                            it.certified = Some(c2);
                                            out.best = Some(r2);
                                            out.best_iteration = Some(index);
                                        }
                                    }
                                }
                            }
                        }
                        prove_gap(&synth, &mut out, &bound, &margin, deadline);
                        out.stop = Stop::Gap;
                        self.report(kind, &it);
                        out.history.push(it);
                        break;
                    }
                }
            } else {
                if claimed_valid {
                    let why = format!(
                        "the {} engine accepted the plan of iteration {index}; the exact checker refutes it: {}",
                        synth.engine(),
                        r.reason
                    );
                    out.disagreements.push((index, why.clone()));
                    if !self.repair {
                        out.stop = Stop::Refuted(why);
                        self.report(kind, &it);
                        out.history.push(it);
                        break;
                    }
                }
                next = match kind {
                    Kind::Antagonistic => {
                        let left = crate::deadline::Deadline(deadline).left();
                        let strongest = checker.strongest_success(&plan, left).ok().flatten();
                        strongest
                            .or_else(|| r.witness.clone())
                            .map(|w| (w, Broke::FollowerMustFail))
                    }
                    _ => r.counterexample.clone().map(|c| (c, Broke::LeaderSpec)),
                };
                if next.is_none() {
                    out.stop = Stop::SolverUnknown(format!(
                        "the plan was refuted without a counterexample: {}",
                        r.reason
                    ));
                    out.history.push(it);
                    break;
                }
            }
            // Once, when the relaxation's first plan is not the answer: a restriction's
            // plan (sufficient, not a bound), judged exactly. Out of its budget, it is
            // tried again with twice the budget on each later iteration that has a
            // certified plan (anytime: a first certified plan before the costly
            // improvement, and the iterations go on between the tries).
            let attempt = match &restricted {
                RobustStep::Pending if self.robust_step && next.is_some() => Some((
                    (plan.clone(), margin.clone()),
                    Attempt::First {
                        local: self.local_search,
                    },
                )),
                RobustStep::Deferred(seed, next) if out.best.is_some() => {
                    Some((seed.clone(), Attempt::Full(*next)))
                }
                _ => None,
            };
            if let Some((seed, attempt)) = attempt {
                let t = Instant::now();
                let mut attempt = Some(attempt);
                while let Some(a) = attempt.take() {
                    let result = synth.restricted(std::slice::from_ref(&seed), deadline, a);
                    restricted = match &result {
                        Restricted::OutOfBudget(used) => RobustStep::after(seed.clone(), *used),
                        _ => RobustStep::Done,
                    };
                    if let Restricted::Plan(rp, then) = result {
                        let opts = check_options(kind, deadline);
                        let checked = if then == Then::Done {
                            checker.check(&rp, &opts)
                        } else {
                            // the local search's plan, checked in a context of its own
                            // like the search (Synth::isolated): the loop's context, and
                            // so the full optimization after it, stay as they were
                            z3::with_z3_config(&z3::Config::new(), || {
                                Checker::new(p).check(&rp, &opts)
                            })
                        };
                        if let Ok(r) = checked {
                            if r.verdict == wanted {
                                if let Some(w) = &r.worst_case {
                                    if it.robust.as_ref().is_none_or(|b| &w.cost < b) {
                                        it.robust = Some(w.cost.clone());
                                    }
                                }
                                keep_if_better(&mut out, r, index, start);
                            }
                        }
                        // the local search's plan is kept (and counted) before the full
                        // optimization runs
                        match then {
                            Then::Done => {}
                            Then::Full(b) => attempt = Some(Attempt::Full(b)),
                            Then::Later(used) => restricted = RobustStep::after(seed.clone(), used),
                        }
                    }
                }
                it.synth_time += t.elapsed();
                if let Some(stop) = close(&synth, &mut out, &bound, &self.tolerance, deadline) {
                    if stop != Stop::Timeout {
                        self.report(kind, &it);
                    }
                    out.stop = stop;
                    out.history.push(it);
                    break;
                }
            }
            if let Some((c, broke)) = next {
                if let Some(paths) = paths.as_ref().filter(|_| synth.tracks()) {
                    if let Some(tr) = robust::tracking(p, &maps, paths, &plan, &c) {
                        synth.add_tracking(&tr);
                        out.facts.push(moving_fact(&tr));
                        trackings.push(tr);
                    }
                }
                // an antagonistic counterexample stands for its whole path: no follower
                // sequence may meet it (DECISIONS "The antagonistic loop's paths")
                let path = (broke == Broke::FollowerMustFail)
                    .then(|| dynamics::simulate(p, &plan, &c).ok())
                    .flatten()
                    .and_then(|traj| relax::followed_path(p, &traj))
                    .map(Fact::EmptyPath);
                if let Some(f) = path {
                    if !out.facts.contains(&f) && synth.add_fact(&f) {
                        out.facts.push(f);
                    }
                }
                if !add_counterexample(&mut synth, &mut candidates, &mut out, &mut it, c, broke) {
                    // Cannot happen for an exact synthesis step; never loop on it.
                    out.stop = Stop::SolverUnknown("a counterexample repeated".into());
                    out.history.push(it);
                    break;
                }
            }
            self.report(kind, &it);
            out.history.push(it);
        }
        // a run that stalls on its last allowed iteration says so (and proves its bound)
        if out.stop == Stop::IterationLimit {
            let last = self.iter_limit + 1;
            // (no iteration is left for an end-game)
            let room = (&mut endgame, false);
            self.stalled(&mut synth, &mut out, last, &best_bound, room, deadline);
        }
        out.candidates = candidates;
        out.elapsed = start.elapsed();
        (out, synth)
    }

    /// Whether the run has stalled before iteration `index` ([`Cegis::with_patience`]): a
    /// certified plan, and `patience` iterations since the best cost or the bound last
    /// improved. With `room` (an iteration left), the first stall is the end-game's start
    /// instead: the KKT candidate of the best plan's worst response ([`Synth::add_kkt`]),
    /// and one more iteration. Then the last iteration's bound, the one the synthesis
    /// step's current mode gives, is proven as at a gap (the certificate's `cost_bound`)
    /// and the stop is set.
    fn stalled<B: Backend>(
        &self,
        synth: &mut B,
        out: &mut Outcome,
        index: usize,
        best_bound: &Option<(Rat, usize)>,
        (endgame, room): (&mut Option<Option<Worst>>, bool),
        deadline: Option<Instant>,
    ) -> bool {
        let (Some(k), Some(last), Some((_, at))) =
            (self.patience, out.best_iteration, best_bound.as_ref())
        else {
            return false;
        };
        // `last` and `at` are earlier iterations than `index`
        if endgame.is_none() && index - last.max(*at) <= k {
            return false;
        }
        if endgame.is_none() && room {
            // The end-game: the KKT candidate of the best plan's worst response, then one
            // more iteration (its bound is the one proven below).
            *endgame = Some(None);
            let worst = out.best.as_ref().and_then(|b| {
                let w = b.worst_case.as_ref().filter(|w| w.attained)?;
                Some((
                    b.leader.clone(),
                    w.response.clone()?,
                    w.leader_robustness.clone(),
                ))
            });
            if let Some((plan, response, rho)) = worst {
                if let Some(fact) = synth.add_kkt(&plan, &response, &rho) {
                    out.facts.push(fact);
                    *endgame = Some(Some((plan, response, rho)));
                    return false;
                }
            }
        }
        let Some((bound, margin)) = out
            .history
            .last()
            .and_then(|it| Some((it.bound.clone()?, it.margin.clone()?)))
        else {
            return false;
        };
        prove_gap(synth, out, &bound, &margin, deadline);
        out.stop = Stop::Stalled(k);
        true
    }

    /// What an engine's counterexample breaks, by exact replay: the leader spec itself,
    /// or (it still holds) only the margin.
    fn classify(&self, kind: Kind, plan: &Sequence, c: &Sequence) -> Broke {
        if kind == Kind::Antagonistic {
            return Broke::FollowerMustFail;
        }
        let p = self.p;
        let holds = dynamics::simulate(p, plan, c)
            .ok()
            .and_then(|traj| crate::stl::satisfied(p.leader.nnf.core(), &traj, 0).ok())
            .unwrap_or(false);
        if holds {
            Broke::CostBound
        } else {
            Broke::LeaderSpec
        }
    }

    fn report(&mut self, kind: Kind, it: &Iteration) {
        if let Some(f) = &mut self.progress {
            f(kind, it);
        }
    }
}

/// The answer of a synthesis step.
pub(crate) enum Step {
    /// A plan of the relaxation, its margin and objective value (the engine's bound).
    Plan {
        plan: Sequence,
        margin: Rat,
        bound: Rat,
    },
    /// The relaxation is infeasible (proven by Z3).
    Infeasible,
    /// No answer.
    Unknown(String),
    /// The engine says infeasible, the exact relaxation disagrees.
    Disputed(String),
}

/// An engine's own verification step, run before the exact checker.
pub(crate) enum EngineCheck {
    /// None: the exact checker is the verification step (the Z3 engine).
    Exact,
    /// The engine found no counterexample (a claim the exact checker then judges).
    Valid,
    /// The engine's counterexample.
    Counterexample(Sequence),
    /// No answer.
    Unknown(String),
}

/// The answer to "prove this bound".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Proof {
    Proven,
    Refuted,
    Unknown,
    /// The engine cannot prove bounds (an MILP optimum is not a proof).
    Unsupported,
}

/// A synthesis backend of the CEGIS loop (docs/CONVENTIONS.md §8): the loop is written once.
pub(crate) trait Backend: Sized {
    /// Adds a candidate follower sequence to the relaxation.
    fn add_candidate(&mut self, c: &Sequence);
    /// One synthesis step.
    fn solve(&mut self, deadline: Option<Instant>) -> Step;
    /// The engine's own verification step, if any.
    fn engine_check(
        &mut self,
        plan: &Sequence,
        margin: &Rat,
        deadline: Option<Instant>,
    ) -> EngineCheck;
    /// UNSAT(relaxation ∧ objective < bound).
    fn prove_bound(&self, bound: &Rat, deadline: Option<Instant>) -> Proof;
    /// UNSAT(relaxation ∧ r > margin).
    fn prove_margin(&self, margin: &Rat, deadline: Option<Instant>) -> Proof;
    /// The least-effort plan of the last step's cell at the margin.
    fn polish(&self, margin: &Rat, deadline: Option<Instant>) -> Option<Sequence>;
    /// Whether only the effort approximation separates bound and value.
    fn refinable(&self) -> bool;
    /// Tightens the effort approximation at a plan.
    fn refine_effort(&mut self, plan: &Sequence);
    /// Whether the steps are margin-first (the bound is then `−w_r·r`).
    fn lexicographic(&self) -> bool;
    /// A fresh backend (non-incremental runs), if rebuilding means anything.
    fn rebuilt(&self) -> Option<Self> {
        None
    }
    /// The certificate's engine name.
    fn engine(&self) -> &'static str;
    /// A plan from a restriction of the problem (a sufficient condition, so never a
    /// bound), judged by the exact checker: the first try ([`Attempt`]), or the full
    /// optimization within a given budget.
    fn restricted(
        &mut self,
        _seeds: &[(Sequence, Rat)],
        _deadline: Option<Instant>,
        _attempt: Attempt,
    ) -> Restricted {
        Restricted::Nothing
    }
    /// Adds a counterexample that moves with the plan (a no-op where unsupported).
    fn add_tracking(&mut self, _tr: &robust::Tracking) {}
    /// Adds the KKT candidate of a stalled run's worst response ([`Synth::add_kkt`]):
    /// the fact added, `None` when nothing was.
    fn add_kkt(
        &mut self,
        _plan: &Sequence,
        _response: &Sequence,
        _robustness: &Rat,
    ) -> Option<Fact> {
        None
    }
    /// Adds a fact of another shape ([`Fact::EmptyPath`]); `false` where unsupported
    /// (the fact is then not part of the relaxation, nor of its proof).
    fn add_fact(&mut self, _f: &Fact) -> bool {
        false
    }
    /// Whether [`Backend::add_tracking`] adds anything now (else the loop does not
    /// compute the moving counterexample).
    fn tracks(&self) -> bool {
        false
    }
    /// How close value and bound must be to stop refining (given the loop's own).
    fn tolerance(&self, loop_tolerance: &Rat) -> Rat {
        loop_tolerance.clone()
    }
}

impl Backend for Synth<'_> {
    fn add_candidate(&mut self, c: &Sequence) {
        Synth::add_candidate(self, c)
    }
    fn solve(&mut self, deadline: Option<Instant>) -> Step {
        Synth::solve(self, deadline)
    }
    fn engine_check(&mut self, _: &Sequence, _: &Rat, _: Option<Instant>) -> EngineCheck {
        EngineCheck::Exact
    }
    fn prove_bound(&self, bound: &Rat, deadline: Option<Instant>) -> Proof {
        proof(Synth::prove_bound(self, bound, deadline))
    }
    fn prove_margin(&self, margin: &Rat, deadline: Option<Instant>) -> Proof {
        proof(Synth::prove_margin(self, margin, deadline))
    }
    fn polish(&self, margin: &Rat, deadline: Option<Instant>) -> Option<Sequence> {
        Synth::polish(self, margin, deadline)
    }
    fn refinable(&self) -> bool {
        self.combined && !self.squares.is_empty()
    }
    fn refine_effort(&mut self, plan: &Sequence) {
        Synth::refine_effort(self, plan)
    }
    fn lexicographic(&self) -> bool {
        !self.combined
    }
    fn rebuilt(&self) -> Option<Self> {
        let mut fresh = Synth::new(self.p, self.kind, self.rlimit);
        fresh.budgets = self.budgets;
        if self.order == Order::Untracked {
            // the way it was given up stays given up (`--no-incremental` measures the
            // rebuild, not the budget)
            fresh.untrack();
        }
        Some(fresh)
    }
    fn engine(&self) -> &'static str {
        "cegis"
    }
    fn restricted(
        &mut self,
        seeds: &[(Sequence, Rat)],
        deadline: Option<Instant>,
        attempt: Attempt,
    ) -> Restricted {
        let (budget, local) = match attempt {
            Attempt::First { local } => (self.robust_budget(), local),
            Attempt::Full(b) => (b, false),
        };
        if local {
            // past the LP budget, the skeleton's atoms only, and the full step later
            match self.expanded(seeds, deadline, Some(budget), true) {
                Err(OutOfBudget) => return Restricted::OutOfBudget(budget),
                Ok(None) => return Restricted::Nothing,
                Ok(Some((rc, skeleton))) => {
                    let seed = &seeds[0].0;
                    let found = self.isolated(&rc, |s, rc| {
                        s.robust_local(rc, seed, deadline, budget.rlimit)
                    });
                    match (found, skeleton) {
                        (Some((plan, _)), false) => {
                            return Restricted::Plan(plan, Then::Full(budget))
                        }
                        (Some((plan, _)), true) => {
                            return Restricted::Plan(plan, Then::Later(budget))
                        }
                        (None, true) => return Restricted::OutOfBudget(budget),
                        // the full optimization at once, on the cached bounds
                        (None, false) => {}
                    }
                }
            }
        }
        match self.robust(seeds, deadline, Some(budget)) {
            Ok(Some((plan, _))) => Restricted::Plan(plan, Then::Done),
            Ok(None) => Restricted::Nothing,
            Err(OutOfBudget) => Restricted::OutOfBudget(budget),
        }
    }
    fn add_tracking(&mut self, tr: &robust::Tracking) {
        Synth::add_tracking(self, tr)
    }
    fn add_kkt(&mut self, plan: &Sequence, response: &Sequence, robustness: &Rat) -> Option<Fact> {
        Synth::add_kkt(self, plan, response, robustness)
    }
    fn add_fact(&mut self, f: &Fact) -> bool {
        match f {
            Fact::EmptyPath(rows) => Synth::add_empty_path(self, rows),
            _ => false,
        }
    }
    fn tracks(&self) -> bool {
        self.kind == Kind::Cooperative && self.order != Order::Untracked
    }
}

/// `max x_objective` subject to `e ≥ LOCAL_SLACK` for every row (`e ≥ 0` / `e > 0` rows
/// alike; with `strict_only`, `e ≥ 0` for the non-strict ones), over variables `0..n`
/// (free), by HiGHS: the values, `None` unless optimal. Floating point only proposes
/// here: the plan read from it is judged by the exact checker.
fn lp_max(
    rows: &[(Lin, bool)],
    n: usize,
    objective: usize,
    deadline: Option<Instant>,
    strict_only: bool,
) -> Option<Vec<f64>> {
    let f = crate::rational::to_f64;
    let mut pb = highs::RowProblem::default();
    let cols: Vec<highs::Col> = (0..n)
        .map(|v| {
            let cost = if v == objective { 1.0 } else { 0.0 };
            pb.add_column(cost, f64::NEG_INFINITY..=f64::INFINITY)
        })
        .collect();
    for (e, strict) in rows {
        let coefs: Vec<(highs::Col, f64)> = e.terms.iter().map(|(v, c)| (cols[*v], f(c))).collect();
        let slack = if *strict || !strict_only {
            LOCAL_SLACK
        } else {
            0.0
        };
        pb.add_row((slack - f(&e.constant))..=f64::INFINITY, &coefs);
    }
    let mut model = highs::Model::try_new(pb).ok()?;
    model.make_quiet();
    model.set_sense(highs::Sense::Maximise);
    model.try_set_option("threads", 1).ok()?;
    if let Some(left) = Deadline(deadline).highs_seconds() {
        model.try_set_option("time_limit", left).ok()?;
    }
    let solved = model.try_solve().ok()?;
    if solved.status() != highs::HighsModelStatus::Optimal {
        return None;
    }
    Some(solved.get_solution().columns().to_vec())
}

/// When the best certified plan so far meets `bound` within the engine's tolerance:
/// prove the bound (the relaxation cannot do strictly better) and say how the run
/// stops; `None` when the plan is not there yet or the relaxation does better.
fn close<B: Backend>(
    synth: &B,
    out: &mut Outcome,
    bound: &Rat,
    tolerance: &Rat,
    deadline: Option<Instant>,
) -> Option<Stop> {
    let bc = out
        .best
        .as_ref()
        .and_then(|b| b.worst_case.as_ref())
        .map(|w| w.cost.clone())?;
    if &bc - bound > synth.tolerance(tolerance) {
        return None;
    }
    match synth.prove_bound(bound, deadline) {
        // certified, but the bound is only the engine's claim
        Proof::Unsupported => Some(Stop::Gap),
        Proof::Proven => {
            out.proven_bound = Some(bound.clone());
            // optimal only when value and proven bound meet; within the tolerance
            // but apart: a stated gap
            Some(if &bc == bound {
                Stop::Optimal
            } else {
                Stop::Gap
            })
        }
        Proof::Refuted => None,
        Proof::Unknown => Some(Stop::Timeout),
    }
}

/// Proves the last synthesis step's bound for a run that stops with a gap, and records
/// it when proven: the cost bound, or (lexicographic steps) the margin, since with
/// `bound = −w_r·r_max` and effort ≥ 0, proving `r ≤ r_max` suffices.
fn prove_gap<B: Backend>(
    synth: &B,
    out: &mut Outcome,
    bound: &Rat,
    margin: &Rat,
    deadline: Option<Instant>,
) {
    let proven = if !synth.lexicographic() {
        synth.prove_bound(bound, deadline)
    } else {
        synth.prove_margin(margin, deadline)
    };
    if proven == Proof::Proven {
        out.proven_bound = Some(bound.clone());
    }
}

/// Whether an `unknown` answer is the deadline's ([`Deadline::near`]).
fn expired(deadline: Option<Instant>) -> bool {
    Deadline(deadline).near()
}

fn proof(o: Option<bool>) -> Proof {
    match o {
        Some(true) => Proof::Proven,
        Some(false) => Proof::Refuted,
        None => Proof::Unknown,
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
const KKT_BLOCKS: usize = 1;

/// Default patience ([`Cegis::with_patience`]): iterations without a better certified
/// cost or bound before a run with a certified plan stops. Case 1 cooperative improves
/// on iteration 1 only (then 298 iterations for nothing, DECISIONS "Case 1's optimality,
/// second round"); h50's best comes on iteration 6 of 17 in 60 s.
pub const DEFAULT_PATIENCE: usize = 20;

/// The robust step's first budget, relative to the margin step before it (Z3 resource
/// units), with a floor. Measured: case 1 needs 0.8× (2.3·10⁶ units), horizon 50 0.3×
/// (2.5·10⁷); horizon 100 more than 25× (1.9·10⁸ in 220 s without an answer). Past
/// it the step waits for a certified plan ([`RobustStep::Deferred`]).
const ROBUST_BUDGET_FACTOR: u64 = 2;
const ROBUST_BUDGET_FLOOR: u64 = 10_000_000;
/// Most Lagrangian LPs (binding atoms × follower paths) the robust step's first try
/// builds: case 1 needs 180, horizon 50 836, horizon 100 4,368 (about 40 s of LPs).
const EXPANSION_BUDGET: usize = 2_000;
/// Most threads for the robust step's Lagrangian LPs (HiGHS, one model each).
const LP_WORKERS: usize = 4;
/// The robust step's local search ([`Synth::robust_local`]): its LP's rows hold with
/// this slack (so its floating-point answer, rounded to the 2^-`LOCAL_GRID` grid, stays
/// inside them: at h100 a row sums about 10³ inputs' coefficients).
const LOCAL_SLACK: f64 = 1e-6;
const LOCAL_GRID: u32 = 36;

/// The budgets of the margin step's first order and of the robust step's first try.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Budgets {
    /// [`MARGIN_BUDGET`].
    pub(crate) margin: u32,
    /// [`EXPANSION_BUDGET`].
    pub(crate) expansion: usize,
    /// [`ROBUST_BUDGET_FACTOR`].
    pub(crate) robust_factor: u64,
    /// [`ROBUST_BUDGET_FLOOR`].
    pub(crate) robust_floor: u64,
}

impl Budgets {
    pub(crate) const DEFAULT: Budgets = Budgets {
        margin: MARGIN_BUDGET,
        expansion: EXPANSION_BUDGET,
        robust_factor: ROBUST_BUDGET_FACTOR,
        robust_floor: ROBUST_BUDGET_FLOOR,
    };
}

/// The robust step's budget: Z3 resource units for its optimization, and its LPs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RobustBudget {
    rlimit: u32,
    lps: usize,
}

impl RobustBudget {
    /// Twice this budget; `None` once it cannot grow (a retry would repeat a try).
    fn doubled(self) -> Option<RobustBudget> {
        let next = RobustBudget {
            rlimit: self.rlimit.saturating_mul(2),
            lps: self.lps.saturating_mul(2),
        };
        (next != self).then_some(next)
    }
}

/// The robust step's resource budget ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct OutOfBudget;

/// What is left of the robust step after a plan ([`Restricted::Plan`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Then {
    /// Nothing.
    Done,
    /// The full optimization within this budget, right after the plan is checked and
    /// kept (the plan was the local search's).
    Full(RobustBudget),
    /// The full expansion ran out of this budget (the local search's plan was made on
    /// the skeleton's bounds): as [`Restricted::OutOfBudget`].
    Later(RobustBudget),
}

/// Which try of the robust step [`Backend::restricted`] makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Attempt {
    /// The first: the expansion within the first budget, then (with `local`) the local
    /// search ([`Synth::robust_local`]) and, after its plan is checked, the full
    /// optimization within the same budget; without `local`, or when it finds nothing,
    /// the full optimization at once. With `local`, an expansion past the LP budget is
    /// made for the leader spec's skeleton at the seed only ([`robust::skeleton`]), for
    /// the local search, and the full step waits as after running out of its budget.
    First { local: bool },
    /// The full optimization within this budget (the expansion is cached).
    Full(RobustBudget),
}

/// What [`Backend::restricted`] gives.
pub(crate) enum Restricted {
    /// A plan, and what is left of the step.
    Plan(Sequence, Then),
    Nothing,
    /// Out of this budget.
    OutOfBudget(RobustBudget),
}

/// Where the run is with the robust step.
enum RobustStep {
    Pending,
    /// The full optimization at this seed, within this budget (twice the one that ran
    /// out), on the next iteration with a certified plan; doubled again each time, until
    /// the budget cannot grow.
    Deferred((Sequence, Rat), RobustBudget),
    Done,
}

impl RobustStep {
    /// After the full step ran out of `used` at `seed`: again at twice the budget, until
    /// it cannot grow.
    fn after(seed: (Sequence, Rat), used: RobustBudget) -> RobustStep {
        used.doubled()
            .map_or(RobustStep::Done, |next| RobustStep::Deferred(seed, next))
    }
}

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

/// Z3's resource counter (`rlimit count`), shared by every solver of the context
/// (read as 32 bits by the z3 crate: see [`units_between`]).
fn rlimit_count(o: &Optimize) -> u64 {
    match o.get_statistics().value("rlimit count") {
        Some(z3::StatisticsValue::UInt(v)) => v.into(),
        Some(z3::StatisticsValue::Double(v)) => v as u64,
        None => 0,
    }
}

/// The units spent between two readings of [`rlimit_count`]: the 32-bit reading wraps
/// after 4.3·10⁹ units of the whole process (about two minutes of Z3 at h100), exact
/// for any one check below that.
fn units_between(before: u64, after: u64) -> u64 {
    if after >= before {
        after - before
    } else if before <= u64::from(u32::MAX) {
        after + (1u64 << 32) - before
    } else {
        0
    }
}

/// The robust step's seeds and the multipliers expanded at them.
type RobustCache = (Vec<(Sequence, Rat)>, std::rc::Rc<robust::Tightening>);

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
    /// Empty-path facts added ([`Synth::add_empty_path`]), for unique variable names.
    empty_paths: usize,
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
}

impl<'p> Synth<'p> {
    pub(crate) fn new(p: &'p Problem, kind: Kind, rlimit: u32) -> Synth<'p> {
        let mut enc = Encoder::new(p);
        let ul = enc.fresh_leader("uL");
        let r = enc.fresh("r".into());
        let mut facts = vec![enc.inputs_in(&p.leader_set, &ul)];
        let fb = enc.play(ul.clone(), Encoder::known(&p.fallback));
        facts.extend(fb.facts.iter().cloned());
        facts.push(enc.admissible(&fb));
        let common = facts.clone();
        let zeros = vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon];
        let nominal = enc.play(ul.clone(), Encoder::known(&zeros));
        let rlin = Lin::var(r);
        let leader_ok = |enc: &Encoder, play: &crate::encode::Play| {
            conjunction(vec![
                enc.formula(play, &p.leader.nnf, 0, &Margin::None),
                enc.formula(play, &p.leader.nnf, 0, &Margin::Shift(rlin.clone(), false)),
            ])
        };
        let mut witness = None;
        match kind {
            Kind::Cooperative => {
                let w = enc.fresh_follower("w");
                let play = enc.play(ul.clone(), w.clone());
                facts.extend(play.facts.iter().cloned());
                facts.push(enc.inputs_in(&p.follower_set, &w));
                facts.push(enc.admissible(&play));
                facts.push(enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
                facts.push(leader_ok(&enc, &play));
                witness = Some(play);
            }
            Kind::Antagonistic => facts.push(leader_ok(&enc, &fb)),
            Kind::Adversarial => {}
        }
        let cap = p.robustness_cap(p.leader.nnf.core()).map(|bound| {
            enc.compare(
                &{
                    let mut e = Lin::constant(bound);
                    e.add_scaled(&rlin, &-Rat::one());
                    e
                },
                false,
            )
        });
        facts.extend(cap.iter().cloned());
        // Effort (its facts are kept out of the margin-only optimizer).
        let core_facts = facts.len();
        let mut effort = Lin::default();
        let mut squares = Vec::new();
        let step_vars: Vec<Vec<usize>> = ul
            .iter()
            .map(|row| {
                row.iter()
                    .map(|i| {
                        if let Input::Var(v) = i {
                            *v
                        } else {
                            usize::MAX
                        }
                    })
                    .collect()
            })
            .collect();
        for (t, row) in step_vars.iter().enumerate() {
            match p.cost.norm {
                Norm::L1 => {
                    for (j, &u) in row.iter().enumerate() {
                        let a = enc.fresh(format!("abs_{t}_{j}"));
                        facts.push(ge(&enc, a, u, true));
                        facts.push(ge(&enc, a, u, false));
                        effort.add_scaled(&Lin::var(a), &Rat::one());
                    }
                }
                Norm::Linf => {
                    let m = enc.fresh(format!("max_{t}"));
                    for &u in row {
                        facts.push(ge(&enc, m, u, true));
                        facts.push(ge(&enc, m, u, false));
                    }
                    facts.push(enc.compare(&Lin::var(m), false));
                    effort.add_scaled(&Lin::var(m), &Rat::one());
                }
                Norm::L2sq => {
                    for (j, &u) in row.iter().enumerate() {
                        let s = enc.fresh(format!("sq_{t}_{j}"));
                        facts.push(enc.compare(&Lin::var(s), false));
                        squares.push((u, s));
                        effort.add_scaled(&Lin::var(s), &Rat::one());
                        let (lo, hi) = (
                            p.leader_set.lower[j].clone().unwrap_or_else(Rat::zero),
                            p.leader_set.upper[j].clone().unwrap_or_else(Rat::zero),
                        );
                        for k in 0..=8 {
                            let at = &lo
                                + (&hi - &lo) * Rat::from_integer(k.into())
                                    / Rat::from_integer(8.into());
                            facts.push(tangent(&enc, u, s, &at));
                        }
                    }
                }
            }
        }
        let mut objective = Lin::default();
        objective.add_scaled(&effort, &p.cost.effort_weight);
        objective.add_scaled(&rlin, &-p.cost.robustness_weight.clone());
        let opt = Optimize::new();
        let margin_opt = Optimize::new();
        for (k, f) in facts.iter().enumerate() {
            opt.assert(f);
            if k < core_facts {
                margin_opt.assert(f);
            }
        }
        let margin_facts = facts[..core_facts]
            .iter()
            .map(|f| (f.clone(), false))
            .collect();
        opt.minimize(&enc.term(&objective));
        margin_opt.maximize(&enc.term(&rlin));
        let effort_facts = facts[core_facts..].to_vec();
        Synth {
            common,
            cap,
            effort_facts,
            robust_calls: 0,
            robust_cache: None,
            trackings: 0,
            kkts: 0,
            empty_paths: 0,
            witness,
            nominal,
            p,
            kind,
            enc,
            ul,
            r,
            squares,
            facts,
            opt,
            margin_opt,
            margin_facts,
            core_facts,
            budgets: Budgets::DEFAULT,
            order: Order::Construction,
            margin_usage: 0,
            objective,
            effort,
            combined: true,
            rlimit,
            candidates: 0,
            last_margin_model: None,
        }
    }

    /// Adds a candidate follower sequence to the relaxation.
    pub(crate) fn add_candidate(&mut self, c: &Sequence) {
        self.add_grid(Encoder::known(c), false, false);
    }

    /// Adds a counterexample that moves with the plan ([`robust::Tracking`]): "if it is
    /// a best response, the leader spec holds with margin r on its play". Cooperative
    /// only (elsewhere a no-op: the antagonistic relaxation needs fixed candidates).
    pub(crate) fn add_tracking(&mut self, tr: &robust::Tracking) {
        if self.kind != Kind::Cooperative || self.order == Order::Untracked {
            return;
        }
        let deltas: Vec<Lin> = tr
            .rows
            .iter()
            .map(|(row, n)| {
                let mut e = self.enc.atom_lin(&self.nominal, &row.mu, row.t);
                e.constant -= n;
                e
            })
            .collect();
        // each moving input is a fresh variable tied to its expression: the plays' atoms
        // stay sparse (substituting the expressions made h50's synthesis steps 10× slower)
        self.trackings += 1;
        let mut grid = Encoder::known(&tr.base);
        let mut ties = Vec::new();
        for ((s, j), coefs) in &tr.pivots {
            let mut e = Lin::constant(tr.base[*s][*j].clone());
            for (d, k) in deltas.iter().zip(coefs) {
                e.add_scaled(d, k);
            }
            let v = self.enc.fresh(format!("track{}_{s}_{j}", self.trackings));
            e.add_scaled(&Lin::var(v), &-Rat::one());
            ties.push(
                self.enc
                    .term(&e)
                    .eq(z3::ast::Real::from_big_rational(&Rat::zero())),
            );
            grid[*s][*j] = Input::Var(v);
        }
        for f in &ties {
            self.assert_fact(f, true);
        }
        self.add_grid(grid, true, true);
    }

    /// A KKT candidate, the end-game of a stalled run (DECISIONS "Case 1's optimality,
    /// proven"): the follower sequence `v` that minimizes one leader atom over one path of
    /// the follower spec (its rows, admissibility, `U_F`), tied to the plan by the LP's KKT
    /// conditions (primal rows, multipliers ≥ 0, stationarity, `λ_i = 0 ∨ g_i = 0`), asserted
    /// only when the witness follows that path. Then the path's polytope is non-empty and
    /// compact, the minimizer exists, and it is a candidate like any other: if it is a best
    /// response, φL holds on its play with margin r. So the bound stays a bound for any
    /// path and atom; they are chosen from the best plan's worst response (the path it
    /// follows, the atom its robustness comes from), which no fixed or moving
    /// counterexample stands for on every plan. `false` when nothing was added.
    pub(crate) fn add_kkt(
        &mut self,
        plan: &Sequence,
        response: &Sequence,
        robustness: &Rat,
    ) -> Option<Fact> {
        let p = self.p;
        if self.kind != Kind::Cooperative
            || self.kkts >= KKT_BLOCKS
            || !robust::supported(&p.follower_set)
        {
            return None;
        }
        let witness = self.witness.clone()?;
        let states = dynamics::simulate(p, plan, response).ok()?;
        let paths = robust::Paths::new(p);
        let rows = paths
            .paths
            .iter()
            .find(|rows| rows.iter().all(|r| r.mu.eval(&states[r.t]) >= Rat::zero()))?;
        let mut atoms = Vec::new();
        robust::occurrences(p.leader.nnf.core(), 0, &mut atoms);
        let tag = self.kkts + 1;
        let grid = self.enc.fresh_follower(&format!("kkt{tag}"));
        let vs: Vec<usize> = grid
            .iter()
            .flatten()
            .filter_map(|i| match i {
                Input::Var(v) => Some(*v),
                Input::Known(_) => None,
            })
            .collect();
        let play = self.enc.play(self.ul.clone(), grid.clone());
        // the atom the worst response's robustness comes from, with the follower's
        // influence on it (its gradient in v)
        let (objective, chosen) = atoms
            .iter()
            .filter(|(t, mu)| &mu.eval(&states[*t]) == robustness)
            .map(|(t, mu)| (self.enc.atom_lin(&play, mu, *t), (*t, mu.clone())))
            .find(|(e, _)| vs.iter().any(|v| e.terms.contains_key(v)))?;
        self.kkts = tag;
        // the rows g ≥ 0: the path's (strict ones as ≥, their closure) and U_F's box
        let mut gs: Vec<Lin> = rows
            .iter()
            .map(|r| self.enc.atom_lin(&play, &r.mu, r.t))
            .collect();
        for u in &grid {
            for (j, input) in u.iter().enumerate() {
                let x = input.lin();
                if let Some(lo) = &p.follower_set.lower[j] {
                    let mut e = x.clone();
                    e.constant -= lo;
                    gs.push(e);
                }
                if let Some(hi) = &p.follower_set.upper[j] {
                    let mut e = Lin::constant(hi.clone());
                    e.add_scaled(&x, &-Rat::one());
                    gs.push(e);
                }
            }
        }
        let zero = z3::ast::Real::from_big_rational(&Rat::zero());
        let mut block = play.facts.clone();
        let mut gradient: Vec<Lin> = vs.iter().map(|_| Lin::default()).collect();
        for (i, g) in gs.iter().enumerate() {
            let l = self.enc.fresh(format!("kkt{tag}_l{i}"));
            let lt = self.enc.var_term(l).clone();
            let gt = self.enc.term(g);
            block.push(gt.ge(&zero));
            block.push(lt.ge(&zero));
            block.push(Bool::or(&[lt.eq(&zero), gt.eq(&zero)]));
            for (k, v) in vs.iter().enumerate() {
                if let Some(c) = g.terms.get(v) {
                    gradient[k].add_scaled(&Lin::var(l), c);
                }
            }
        }
        for (k, v) in vs.iter().enumerate() {
            let c = objective.terms.get(v).cloned().unwrap_or_else(Rat::zero);
            let mut e = gradient[k].clone();
            e.constant -= c;
            block.push(self.enc.term(&e).eq(&zero));
        }
        // the guard: the witness follows the path
        let guard: Vec<Bool> = rows
            .iter()
            .map(|r| {
                self.enc
                    .compare(&self.enc.atom_lin(&witness, &r.mu, r.t), false)
            })
            .collect();
        // not moving facts: the end-game's bound rests on them, so they stay past
        // `Order::Untracked`
        self.assert_fact(&Bool::and(&guard).implies(Bool::and(&block)), false);
        self.add_grid(grid, true, false);
        let row = |t: usize, mu: &crate::stl::Affine| relax::Row {
            t,
            mu: mu.clone(),
            strict: false,
        };
        Some(Fact::Kkt {
            rows: rows.iter().map(|r| row(r.t, &r.mu)).collect(),
            objective: row(chosen.0, &chosen.1),
        })
    }

    /// The fact "no follower sequence in `U_F` meets every row of `rows` on its play"
    /// (antagonistic; [`Fact::EmptyPath`]): the rows' polytope projected onto the plan
    /// by Z3's `qe` tactic (exact for linear real arithmetic), and its complement
    /// asserted. `false` when the projection does not finish within its budget (the
    /// point candidate then stands alone).
    pub(crate) fn add_empty_path(&mut self, rows: &[relax::Row]) -> bool {
        let p = self.p;
        if self.kind != Kind::Antagonistic {
            return false;
        }
        self.empty_paths += 1;
        let grid = self
            .enc
            .fresh_follower(&format!("path{}", self.empty_paths));
        let play = self.enc.play(self.ul.clone(), grid.clone());
        let mut body = play.facts.clone();
        body.push(self.enc.inputs_in(&p.follower_set, &grid));
        for r in rows {
            body.push(
                self.enc
                    .compare(&self.enc.atom_lin(&play, &r.mu, r.t), r.strict),
            );
        }
        let bound: Vec<z3::ast::Real> = grid
            .iter()
            .flatten()
            .filter_map(|i| match i {
                Input::Var(v) => Some(self.enc.var_term(*v).clone()),
                Input::Known(_) => None,
            })
            .collect();
        let Some(projected) = project(&bound, &conjunction(body)) else {
            return false;
        };
        self.assert_fact(&projected.not(), false);
        true
    }

    /// The candidate "if `grid` is a best response, φL holds on its play with margin r";
    /// `free` when `grid` has variables (then "in `U_F`" is part of the premise), `moving`
    /// when the fact is dropped past `Order::Untracked`.
    fn add_grid(&mut self, grid: Inputs, free: bool, moving: bool) {
        let p = self.p;
        self.candidates += 1;
        let play = self.enc.play(self.ul.clone(), grid.clone());
        let mut premise = vec![
            self.enc.admissible(&play),
            self.enc.formula(&play, &p.follower.nnf, 0, &Margin::None),
        ];
        if free {
            premise.push(self.enc.inputs_in(&p.follower_set, &grid));
        }
        let succeeds = conjunction(premise);
        let rlin = Lin::var(self.r);
        let leader_ok = conjunction(vec![
            self.enc.formula(&play, &p.leader.nnf, 0, &Margin::None),
            self.enc
                .formula(&play, &p.leader.nnf, 0, &Margin::Shift(rlin, false)),
        ]);
        let fact = match self.kind {
            Kind::Cooperative => succeeds.implies(&leader_ok),
            Kind::Antagonistic => succeeds.not(),
            Kind::Adversarial => self.enc.admissible(&play).implies(&leader_ok),
        };
        for f in play.facts.iter().chain(std::iter::once(&fact)) {
            self.assert_fact(f, moving);
        }
    }

    /// A fact of the relaxation, in both optimizers and the proofs' list; `moving` when it
    /// is dropped past `Order::Untracked`.
    fn assert_fact(&mut self, f: &Bool, moving: bool) {
        self.opt.assert(f);
        self.margin_opt.assert(f);
        self.margin_facts.push((f.clone(), moving));
        self.facts.push(f.clone());
    }

    fn refine_effort(&mut self, plan: &Sequence) {
        let cuts: Vec<Bool> = self
            .squares
            .iter()
            .enumerate()
            .map(|(k, &(u, s))| {
                let m = self.p.leader_inputs.len();
                tangent(&self.enc, u, s, &plan[k / m][k % m])
            })
            .collect();
        for c in cuts {
            self.opt.assert(&c);
            self.effort_facts.push(c.clone());
            self.facts.push(c);
        }
    }

    /// The robust step, a *restriction* (never a bound): the best plan whose leader spec
    /// holds, atoms tightened by the follower's worst influence over `U_F`
    /// ([`Margin::Robust`]), on the play of every follower sequence in `U_F`, with (for
    /// the cooperative kind) a witness that succeeds. One quantifier-free optimization;
    /// its plan is judged by the exact checker like any other. `None` for the
    /// antagonistic kind or when infeasible; `Err` when the budget runs out.
    pub(crate) fn robust(
        &mut self,
        seeds: &[(Sequence, Rat)],
        deadline: Option<Instant>,
        budget: Option<RobustBudget>,
    ) -> Result<Option<(Sequence, Rat)>, OutOfBudget> {
        match self.expanded(seeds, deadline, budget, false)? {
            Some((rc, _)) => self.robust_solve(&rc, deadline, budget),
            None => Ok(None),
        }
    }

    /// Runs `f` on a fresh encoding of the problem in a fresh Z3 context: the robust
    /// step's local search. Z3's search depends on everything its context holds: with
    /// the local search's terms in the loop's context, the full optimization after it
    /// took from 14 s to past 45 s at h50. Isolated, the local search leaves the loop's
    /// context as it was, and depends on the problem, the bounds and the seed alone.
    fn isolated<R: Send + Sync>(
        &self,
        tight: &robust::Tightening,
        f: impl FnOnce(&mut Synth<'_>, &std::rc::Rc<robust::Tightening>) -> R + Send + Sync,
    ) -> R {
        let (p, kind, rlimit) = (self.p, self.kind, self.rlimit);
        z3::with_z3_config(&z3::Config::new(), move || {
            let mut s = Synth::new(p, kind, rlimit);
            let rc = std::rc::Rc::new(tight.clone());
            f(&mut s, &rc)
        })
    }

    /// The robust step's bounds at the seeds (cached for a retry at the same seeds), and
    /// whether they are the skeleton's only: `None` for the antagonistic kind or past the
    /// deadline. With `skeleton`, an expansion past the budget's LPs is made for the
    /// binding atoms of the leader spec's skeleton at each seed ([`robust::skeleton`];
    /// not cached), if those fit.
    fn expanded(
        &mut self,
        seeds: &[(Sequence, Rat)],
        deadline: Option<Instant>,
        budget: Option<RobustBudget>,
        skeleton: bool,
    ) -> Result<Option<(std::rc::Rc<robust::Tightening>, bool)>, OutOfBudget> {
        let p = self.p;
        if self.kind == Kind::Antagonistic {
            return Ok(None);
        }
        if let Some((at, rc)) = &self.robust_cache {
            if at.as_slice() == seeds {
                return Ok(Some((rc.clone(), false)));
            }
        }
        // The reach bounds, and (cooperative, finite-box U_F) Lagrangian bounds with
        // multipliers from the LP duals at the seeds (the relaxation's plans).
        let lagrangian = self.kind == Kind::Cooperative && robust::supported(&p.follower_set);
        let paths = robust::Paths::new(p);
        let maps = crate::dynamics::AffineMaps::new(p);
        let mut atoms = Vec::new();
        robust::occurrences(p.leader.nnf.core(), 0, &mut atoms);
        let mut tight = robust::Tightening::new(paths.paths.len());
        let mut on_skeleton = false;
        // The atoms that can bind near margin `r` at a plan (the others keep the reach
        // bound), with their influences.
        let binding = |at: &robust::AtPlan, r: &Rat| {
            let mut out = Vec::new();
            for (t, mu) in &atoms {
                let c = robust::influence(&maps, mu, *t);
                let (lo, hi) = robust::box_range(&p.follower_set, &c);
                if lo == hi {
                    continue;
                }
                let v = mu.eval(at.state(*t));
                let range = &hi - &lo;
                if &v + &hi < r - &range || &v + &lo > r + &range {
                    continue;
                }
                out.push((*t, mu, c));
            }
            out
        };
        let expand =
            |tight: &mut robust::Tightening,
             plan: &Sequence,
             mut at: robust::AtPlan,
             binding: Vec<(usize, &crate::stl::Affine, Vec<Vec<Rat>>)>| {
                let mut open = Vec::new();
                for (k, rows) in paths.paths.iter().enumerate() {
                    let live = at.live(p, rows);
                    match robust::emptiness(p, &maps, &live, plan) {
                        Some(l) => tight.add_empty(k, l),
                        None => open.push((k, live)),
                    }
                }
                // The LPs are independent: on every core, each worker taking every
                // `workers`-th atom, then added in the sequential order (the
                // restriction's formula, and so Z3's search, is the same on any machine).
                let workers = std::thread::available_parallelism()
                    .map_or(1, |n| n.get())
                    .clamp(1, LP_WORKERS);
                let one = |i: usize| -> Vec<(usize, Vec<(usize, robust::Lagrange)>)> {
                    let mut out = Vec::new();
                    for (j, (_, _, c)) in binding.iter().enumerate().skip(i).step_by(workers) {
                        if deadline.is_some_and(|d| Instant::now() >= d) {
                            break;
                        }
                        let found = open
                            .iter()
                            .filter_map(|(k, live)| robust::bound(p, live, c).map(|l| (*k, l)))
                            .collect();
                        out.push((j, found));
                    }
                    out
                };
                let mut done: Vec<(usize, Vec<(usize, robust::Lagrange)>)> = if workers == 1 {
                    one(0)
                } else {
                    std::thread::scope(|sc| {
                        let hs: Vec<_> = (0..workers).map(|i| sc.spawn(move || one(i))).collect();
                        hs.into_iter()
                            .flat_map(|h| h.join().unwrap_or_default())
                            .collect()
                    })
                };
                done.sort_by_key(|(j, _)| *j);
                // past the deadline a worker stops early: keep the atoms before the first gap
                for (n, (j, found)) in done.into_iter().enumerate() {
                    if j != n {
                        break;
                    }
                    let (t, mu, _) = &binding[j];
                    for (k, l) in found {
                        tight.add_bound(mu, *t, k, l);
                    }
                }
            };
        if lagrangian {
            let mut points: Vec<_> = seeds
                .iter()
                .map(|(seed, r)| {
                    let at = robust::AtPlan::new(p, &maps, seed);
                    let b = binding(&at, r);
                    (seed, at, b)
                })
                .collect();
            if let Some(budget) = &budget {
                // Within a budget, the expansion's size too: its LPs, one per binding
                // atom and path ([`EXPANSION_BUDGET`]).
                let lps = |points: &[(_, robust::AtPlan, Vec<(usize, _, _)>)]| {
                    points.iter().map(|(_, _, b)| b.len()).sum::<usize>() * paths.paths.len()
                };
                if lps(&points) > budget.lps && skeleton {
                    for (_, at, b) in &mut points {
                        let mut keep = Vec::new();
                        robust::skeleton(p.leader.nnf.core(), at.states(), 0, &mut keep);
                        b.retain(|(t, mu, _)| keep.iter().any(|(u, m)| u == t && &m == mu));
                    }
                    on_skeleton = true;
                }
                if lps(&points) > budget.lps {
                    return Err(OutOfBudget);
                }
            }
            for (seed, at, b) in points {
                expand(&mut tight, seed, at, b);
            }
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return Ok(None);
        }
        let rc = std::rc::Rc::new(tight);
        if !on_skeleton {
            self.robust_cache = Some((seeds.to_vec(), rc.clone()));
        }
        Ok(Some((rc, on_skeleton)))
    }

    /// The robust step's optimization and its effort polish. One optimization:
    /// refinement rounds (expanding at this step's plan, re-solving) gained nothing on
    /// case 1, h50 or the pursuit and cost their time (DECISIONS "Robust step", tried
    /// and not kept).
    fn robust_solve(
        &mut self,
        rc: &std::rc::Rc<robust::Tightening>,
        deadline: Option<Instant>,
        budget: Option<RobustBudget>,
    ) -> Result<Option<(Sequence, Rat)>, OutOfBudget> {
        let p = self.p;
        let rlimit = budget.map(|b| b.rlimit);
        let Some((mut plan, r)) = self.robust_step(rc, None, deadline, rlimit)? else {
            return Ok(None);
        };
        if !self.effort.terms.is_empty() && !p.cost.effort_weight.is_zero() {
            if let Ok(Some((polished, _))) = self.robust_step(rc, Some(&r), deadline, None) {
                plan = polished;
            }
        }
        Ok(Some((plan, r)))
    }

    /// The robust step's first budget: [`ROBUST_BUDGET_FACTOR`] times the last margin
    /// step's resources (at least [`ROBUST_BUDGET_FLOOR`]; the floor alone when the
    /// combined objective answered, since only the margin step is measured) and
    /// [`EXPANSION_BUDGET`] LPs.
    fn robust_budget(&self) -> RobustBudget {
        let rlimit = self
            .margin_usage
            .saturating_mul(self.budgets.robust_factor)
            .max(self.budgets.robust_floor);
        RobustBudget {
            rlimit: rlimit.try_into().unwrap_or(u32::MAX),
            lps: self.budgets.expansion,
        }
    }

    /// The robust restriction's facts: `uL ∈ U_L`, the fallback play, the cap, the leader
    /// spec on the nominal play with every atom robust at margin `r` (and, with `strict`,
    /// at margin 0 with the atoms' own strictness: implied when `r > 0`), and for the
    /// cooperative kind a fresh witness that succeeds.
    fn robust_facts(
        &mut self,
        tight: &std::rc::Rc<robust::Tightening>,
        strict: bool,
        witness: &str,
    ) -> Vec<Bool> {
        let p = self.p;
        let nominal = self.nominal.clone();
        let rlin = Lin::var(self.r);
        let mut facts = self.common.clone();
        facts.extend(self.cap.iter().cloned());
        facts.extend(nominal.facts.iter().cloned());
        let t = Some(tight.clone());
        if strict {
            facts.push(self.enc.formula(
                &nominal,
                &p.leader.nnf,
                0,
                &Margin::Robust(None, t.clone()),
            ));
        }
        facts.push(
            self.enc
                .formula(&nominal, &p.leader.nnf, 0, &Margin::Robust(Some(rlin), t)),
        );
        if self.kind == Kind::Cooperative {
            let w = self.enc.fresh_follower(witness);
            let play = self.enc.play(self.ul.clone(), w.clone());
            facts.extend(play.facts.iter().cloned());
            facts.push(self.enc.inputs_in(&p.follower_set, &w));
            facts.push(self.enc.admissible(&play));
            facts.push(self.enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
        }
        facts
    }

    /// The robust restriction by local search from a seed plan, without a disjunction
    /// for Z3 to search: the seed's best margin (its plan fixed, Z3), an implicant of the
    /// restriction at that model ([`crate::encode::implicant`]: every conjunct, one
    /// disjunct per disjunction, the one with the most slack), and one LP over it,
    /// `max r` ([`lp_max`], HiGHS). Any point of the implicant's polyhedron satisfies the
    /// restriction; the LP's floating-point optimum, with every row held at a slack and
    /// rounded to a fine grid, is only a proposal: the loop judges the plan exactly.
    /// Z3's own `max r` over the same implicant took 2 s at h50 and ran out of its budget
    /// (37 s) at h100; more rounds (re-choosing the disjuncts at the LP's optimum) gained
    /// nothing on case 1 or h50. No effort polish: the full optimization that follows
    /// ([`Attempt::First`]) polishes its own plan. `None` when the seed gives no model,
    /// some literal is not a linear comparison, the LP has no optimum, or the margin is
    /// not positive (the margin-0 facts with the atoms' own strictness are left out:
    /// `r > 0` implies them).
    fn robust_local(
        &mut self,
        tight: &std::rc::Rc<robust::Tightening>,
        seed: &Sequence,
        deadline: Option<Instant>,
        rlimit: u32,
    ) -> Option<(Sequence, Rat)> {
        let facts = self.robust_facts(tight, false, "lw");
        let f = conjunction(facts.clone());
        let o = Optimize::new();
        o.set_params(&Self::params(deadline, Some(rlimit)));
        for x in &facts {
            o.assert(x);
        }
        for (row, vals) in self.ul.iter().zip(seed) {
            for (i, v) in row.iter().zip(vals) {
                if let Input::Var(x) = i {
                    // x = v, as x − v ≥ 0 and v − x ≥ 0
                    let mut e = Lin::var(*x);
                    e.constant -= v;
                    o.assert(self.enc.compare(&e, false));
                    let mut neg = Lin::constant(v.clone());
                    neg.add_scaled(&Lin::var(*x), &-Rat::one());
                    o.assert(self.enc.compare(&neg, false));
                }
            }
        }
        o.maximize(&self.enc.term(&Lin::var(self.r)));
        if o.check(&[]) != SatResult::Sat {
            return None;
        }
        let model = o.get_model()?;
        let lits = crate::encode::implicant(&f, &model);
        let rows = self.enc.linear_rows(&lits)?;
        let n = self.enc.var_count();
        // every row at the slack; if that is empty (an equality among the rows, e.g. a
        // box of zero width), the strict rows only
        let values = lp_max(&rows, n, self.r, deadline, false)
            .or_else(|| lp_max(&rows, n, self.r, deadline, true))?;
        let grid = Rat::from_integer(num_bigint::BigInt::from(1u64 << LOCAL_GRID));
        let read = |v: usize| {
            let x = crate::rational::rational_from_f64(
                (values[v] * 2f64.powi(LOCAL_GRID as i32)).round(),
            )?;
            Some(x / &grid)
        };
        let plan: Option<Sequence> = self
            .ul
            .iter()
            .map(|row| {
                row.iter()
                    .map(|i| match i {
                        Input::Known(k) => Some(k.clone()),
                        Input::Var(v) => read(*v),
                    })
                    .collect()
            })
            .collect();
        let r = read(self.r)?;
        plan.filter(|_| r > Rat::zero()).map(|plan| (plan, r))
    }

    /// One robust optimization: `max r` (or, given `at_least`, the least effort at
    /// margin ≥ `at_least`) subject to the leader spec on the nominal play with every
    /// atom robust ([`Margin::Robust`]) and, for the cooperative kind, a witness.
    fn robust_step(
        &mut self,
        tight: &std::rc::Rc<robust::Tightening>,
        at_least: Option<&Rat>,
        deadline: Option<Instant>,
        budget: Option<u32>,
    ) -> Result<Option<(Sequence, Rat)>, OutOfBudget> {
        self.robust_calls += 1;
        let facts = self.robust_facts(tight, true, &format!("rw{}", self.robust_calls));
        let o = Optimize::new();
        match at_least {
            None => {
                // The margin alone (the combined objective tends to exhaust its budget,
                // as in the relaxation).
                o.set_params(&Self::params(deadline, budget));
                for f in &facts {
                    o.assert(f);
                }
                o.maximize(&self.enc.term(&Lin::var(self.r)));
            }
            Some(r) => {
                o.set_params(&Self::params(deadline, Some(self.rlimit)));
                for f in facts.iter().chain(&self.effort_facts) {
                    o.assert(f);
                }
                let mut e = Lin::var(self.r);
                e.constant -= r;
                o.assert(self.enc.compare(&e, false));
                o.minimize(&self.enc.term(&self.effort));
            }
        }
        let res = o.check(&[]);
        if res == SatResult::Unknown && budget.is_some() && !expired(deadline) {
            return Err(OutOfBudget);
        }
        if res != SatResult::Sat {
            return Ok(None);
        }
        let read = || {
            let m = o.get_model()?;
            let plan = self.enc.values(&m, &self.ul).ok()?;
            let r = self.enc.value(&m, self.r).ok()?;
            Some((plan, r))
        };
        Ok(read())
    }

    fn params(deadline: Option<Instant>, rlimit: Option<u32>) -> Params {
        let mut prm = Params::new();
        if let Some(ms) = Deadline(deadline).z3_ms() {
            prm.set_u32("timeout", ms);
        }
        if let Some(r) = rlimit {
            prm.set_u32("rlimit", r);
        }
        prm
    }

    /// Rebuilds the margin optimizer as [`Order::Untracked`]: construction facts reversed,
    /// the moving counterexamples left out (and no more added).
    fn untrack(&mut self) {
        self.order = Order::Untracked;
        let o = Optimize::new();
        let (core, added) = self.margin_facts.split_at(self.core_facts);
        for (f, _) in core.iter().rev() {
            o.assert(f);
        }
        for (f, _) in added.iter().filter(|(_, moving)| !moving) {
            o.assert(f);
        }
        o.maximize(&self.enc.term(&Lin::var(self.r)));
        self.margin_opt = o;
    }

    /// `max r` over the relaxation: the model and `r`; `None` when infeasible.
    fn margin_step(&mut self, deadline: Option<Instant>) -> Result<Option<(z3::Model, Rat)>, Step> {
        let res = loop {
            let budget = (self.order == Order::Construction).then_some(self.budgets.margin);
            self.margin_opt.set_params(&Self::params(deadline, budget));
            let before = rlimit_count(&self.margin_opt);
            let res = self.margin_opt.check(&[]);
            if res != SatResult::Unknown || self.order == Order::Untracked || expired(deadline) {
                self.margin_usage = units_between(before, rlimit_count(&self.margin_opt));
                break res;
            }
            // The other way, for the rest of the run (see MARGIN_BUDGET).
            self.untrack();
        };
        let o = &self.margin_opt;
        match res {
            SatResult::Unsat => Ok(None),
            SatResult::Unknown => Err(Step::Unknown(
                o.get_reason_unknown().unwrap_or_else(|| "unknown".into()),
            )),
            SatResult::Sat => {
                let m = o
                    .get_model()
                    .ok_or_else(|| Step::Unknown("no model".into()))?;
                let r = self.enc.value(&m, self.r).map_err(Step::Unknown)?;
                Ok(Some((m, r)))
            }
        }
    }

    fn infeasible(&self, deadline: Option<Instant>) -> Step {
        // Confirm with a plain solver: infeasibility is a proof claim.
        let s = Solver::new();
        s.set_params(&Self::params(deadline, None));
        for f in &self.facts {
            s.assert(f);
        }
        match s.check() {
            SatResult::Unsat => Step::Infeasible,
            SatResult::Unknown => {
                Step::Unknown(s.get_reason_unknown().unwrap_or_else(|| "unknown".into()))
            }
            SatResult::Sat => {
                Step::Unknown("the optimizer and the solver disagree on feasibility".into())
            }
        }
    }

    fn read(&self, m: &z3::Model, e: &Lin) -> Result<Rat, String> {
        let mut v = e.constant.clone();
        for (x, c) in &e.terms {
            v += c * self.enc.value(m, *x)?;
        }
        Ok(v)
    }

    /// One synthesis step. First the combined objective (exact optimum of the
    /// relaxation) within a deterministic resource budget; once that budget is exceeded,
    /// lexicographically: maximize the margin, then minimize the effort at that margin
    /// (the bound is then `−w_r·r_max`, valid since effort ≥ 0).
    pub(crate) fn solve(&mut self, deadline: Option<Instant>) -> Step {
        if self.combined {
            self.opt
                .set_params(&Self::params(deadline, Some(self.rlimit)));
            let res = self.opt.check(&[]);
            match res {
                SatResult::Unsat => return self.infeasible(deadline),
                SatResult::Sat => {
                    let Some(m) = self.opt.get_model() else {
                        return Step::Unknown("no model".into());
                    };
                    return match (
                        self.enc.values(&m, &self.ul),
                        self.enc.value(&m, self.r),
                        self.read(&m, &self.objective),
                    ) {
                        (Ok(plan), Ok(margin), Ok(bound)) => Step::Plan {
                            plan,
                            margin,
                            bound,
                        },
                        (Err(e), _, _) | (_, Err(e), _) | (_, _, Err(e)) => Step::Unknown(e),
                    };
                }
                SatResult::Unknown => {
                    if expired(deadline) {
                        return Step::Unknown("timeout".into());
                    }
                    self.combined = false;
                }
            }
        }
        let (m, margin) = match self.margin_step(deadline) {
            Ok(Some(x)) => x,
            Ok(None) => return self.infeasible(deadline),
            Err(step) => return step,
        };
        let plan = match self.enc.values(&m, &self.ul) {
            Ok(p) => p,
            Err(e) => return Step::Unknown(e),
        };
        self.last_margin_model = Some(m);
        let bound = -(&self.p.cost.robustness_weight * &margin);
        Step::Plan {
            plan,
            margin,
            bound,
        }
    }

    /// The least effort inside the last margin model's polyhedral cell (every atom keeps
    /// its truth value, so every constraint stays satisfied) at margin ≥ `margin`: a
    /// linear program. `None` when there is no margin model or the budget runs out.
    fn polish(&self, margin: &Rat, deadline: Option<Instant>) -> Option<Sequence> {
        let m = self.last_margin_model.as_ref()?;
        let polish = Optimize::new();
        polish.set_params(&Self::params(deadline, Some(self.rlimit)));
        // the facts the margin model satisfies: without the moving counterexamples once
        // the margin optimizer left them out
        if self.order == Order::Untracked {
            let kept = self.margin_facts.iter().filter(|(_, moving)| !moving);
            for f in kept.map(|(f, _)| f).chain(&self.effort_facts) {
                polish.assert(f);
            }
        } else {
            for f in &self.facts {
                polish.assert(f);
            }
        }
        for a in self.enc.atoms() {
            match m.eval(&a, true).and_then(|v| v.as_bool()) {
                Some(true) => polish.assert(&a),
                Some(false) => polish.assert(a.not()),
                None => {}
            }
        }
        let mut at_margin = Lin::var(self.r);
        at_margin.constant -= margin;
        polish.assert(self.enc.compare(&at_margin, false));
        polish.minimize(&self.enc.term(&self.effort));
        match polish.check(&[]) {
            SatResult::Sat => polish
                .get_model()
                .and_then(|pm| self.enc.values(&pm, &self.ul).ok()),
            _ => None,
        }
    }

    /// `Some(true)` when UNSAT(relaxation ∧ r > margin) — no plan of the relaxation has
    /// a larger margin.
    fn prove_margin(&self, margin: &Rat, deadline: Option<Instant>) -> Option<bool> {
        let s = Solver::new();
        s.set_params(&Self::params(deadline, None));
        for f in &self.facts {
            s.assert(f);
        }
        let mut e = Lin::var(self.r);
        e.constant -= margin;
        s.assert(self.enc.compare(&e, true));
        match s.check() {
            SatResult::Unsat => Some(true),
            SatResult::Sat => Some(false),
            SatResult::Unknown => None,
        }
    }

    /// `Some(true)` when UNSAT(relaxation ∧ objective < bound) — the bound is proven.
    fn prove_bound(&self, bound: &Rat, deadline: Option<Instant>) -> Option<bool> {
        let s = Solver::new();
        s.set_params(&Self::params(deadline, None));
        for f in &self.facts {
            s.assert(f);
        }
        let mut e = Lin::constant(bound.clone());
        e.add_scaled(&self.objective, &-Rat::one());
        s.assert(self.enc.compare(&e, true));
        match s.check() {
            SatResult::Unsat => Some(true),
            SatResult::Sat => Some(false),
            SatResult::Unknown => None,
        }
    }
}

/// The exact checker's options inside the loop.
fn check_options(kind: Kind, deadline: Option<Instant>) -> CheckOptions {
    CheckOptions {
        follower: if kind == Kind::Adversarial {
            FollowerModel::Adversarial
        } else {
            FollowerModel::Rational
        },
        timeout: crate::deadline::Deadline(deadline).left(),
        emit_smt2: None,
        // measured faster inside CEGIS (docs/BENCHMARKS.md "Affine substitution or state variables?")
        states: crate::encode::StateEncoding::Affine,
    }
}

/// The verdict a plan of `kind` must get.
fn wanted(kind: Kind) -> Verdict {
    match kind {
        Kind::Cooperative => Verdict::Cooperative,
        Kind::Antagonistic => Verdict::Antagonistic,
        Kind::Adversarial => Verdict::Adversarial,
    }
}

/// Keeps a certified check as the best plan when its certified cost is lower.
fn keep_if_better(out: &mut Outcome, r: CheckResult, index: usize, start: Instant) {
    let cost = |c: &CheckResult| c.worst_case.as_ref().map(|w| w.cost.clone());
    let better = match (&out.best, cost(&r)) {
        (None, Some(_)) => true,
        (Some(b), Some(c)) => cost(b).is_some_and(|bc| c < bc),
        _ => false,
    };
    if better {
        if out.best.is_none() {
            out.first_certified = Some(start.elapsed());
        }
        out.best = Some(r);
        out.best_iteration = Some(index);
    }
}

/// Adds a counterexample to the candidates and the records; `false` (nothing added) when
/// it repeats a candidate.
fn add_counterexample<B: Backend>(
    synth: &mut B,
    candidates: &mut Vec<Sequence>,
    out: &mut Outcome,
    it: &mut Iteration,
    c: Sequence,
    broke: Broke,
) -> bool {
    if candidates.contains(&c) {
        return false;
    }
    synth.add_candidate(&c);
    candidates.push(c.clone());
    out.facts.push(Fact::Candidate(c.clone()));
    out.counterexamples.push((it.index, c.clone(), broke));
    it.counterexample = Some((c, broke));
    true
}

/// Each input clamped into the set's box.
pub(crate) fn clamp(set: &crate::problem::LinearSet, seq: &Sequence) -> Sequence {
    seq.iter()
        .map(|row| {
            row.iter()
                .enumerate()
                .map(|(j, v)| {
                    let mut v = v.clone();
                    if let Some(lo) = &set.lower[j] {
                        v = v.max(lo.clone());
                    }
                    if let Some(hi) = &set.upper[j] {
                        v = v.min(hi.clone());
                    }
                    v
                })
                .collect()
        })
        .collect()
}

/// A moving counterexample as a relaxation fact.
fn moving_fact(tr: &robust::Tracking) -> Fact {
    Fact::Moving {
        base: tr.base.clone(),
        rows: tr
            .rows
            .iter()
            .map(|(row, n)| {
                (
                    relax::Row {
                        t: row.t,
                        mu: row.mu.clone(),
                        strict: false,
                    },
                    n.clone(),
                )
            })
            .collect(),
        pivots: tr.pivots.clone(),
    }
}

/// The time one projection may take ([`project`]).
const PROJECTION_LIMIT: Duration = Duration::from_secs(5);

/// `∃ bound: body` as a quantifier-free formula over the other constants, by Z3's `qe`
/// tactic (complete for linear real arithmetic); `None` past [`PROJECTION_LIMIT`] or
/// when a quantifier is left.
pub(crate) fn project(bound: &[z3::ast::Real], body: &Bool) -> Option<Bool> {
    use z3::ast::Ast;
    let refs: Vec<&dyn Ast> = bound.iter().map(|v| v as &dyn Ast).collect();
    let goal = z3::Goal::new(false, false, false);
    goal.assert(&z3::ast::exists_const(&refs, &[], body));
    let result = z3::Tactic::new("qe")
        .try_for(PROJECTION_LIMIT)
        .apply(&goal, None)
        .ok()?;
    let mut disjuncts = Vec::new();
    for g in result.list_subgoals() {
        let parts: Vec<Bool> = g.get_formulas();
        if parts.iter().any(has_quantifier) {
            return None;
        }
        disjuncts.push(conjunction(parts));
    }
    Some(crate::encode::disjunction(disjuncts))
}

fn has_quantifier(b: &Bool) -> bool {
    use z3::ast::{Ast, AstKind, Dynamic};
    fn go(d: &Dynamic) -> bool {
        d.kind() == AstKind::Quantifier || (d.is_app() && d.children().iter().any(go))
    }
    go(&Dynamic::from_ast(b))
}

/// `a ≥ u` (`pos`) or `a ≥ −u`.
fn ge(enc: &Encoder, a: usize, u: usize, pos: bool) -> Bool {
    let mut e = Lin::var(a);
    e.add_scaled(&Lin::var(u), &if pos { -Rat::one() } else { Rat::one() });
    enc.compare(&e, false)
}

/// The tangent cut `s ≥ 2·p·u − p²` of `s ≥ u²` at `p`.
fn tangent(enc: &Encoder, u: usize, s: usize, at: &Rat) -> Bool {
    let mut e = Lin::var(s);
    e.add_scaled(&Lin::var(u), &(-Rat::from_integer(2.into()) * at));
    e.constant += at * at;
    enc.compare(&e, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::tests::case1;
    use num_traits::Signed;

    fn margin(step: Step) -> Rat {
        match step {
            Step::Plan { margin, .. } => margin,
            _ => panic!("no plan"),
        }
    }

    fn zero_tracking(p: &Problem) -> robust::Tracking {
        robust::Tracking {
            base: vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon],
            rows: Vec::new(),
            pivots: Vec::new(),
        }
    }

    #[test]
    fn a_margin_step_past_its_budget_goes_on_in_the_other_order() {
        let p = case1();
        let mut first = Synth::new(&p, Kind::Cooperative, 5_000_000);
        let optimum = margin(first.solve(None));
        assert_eq!(first.order, Order::Construction);
        assert_eq!(optimum, Rat::new(607.into(), 1600.into()));
        // one resource unit: construction order gives up at once, the other answers
        let mut starved = Synth::new(&p, Kind::Cooperative, 5_000_000);
        starved.budgets.margin = 1;
        assert_eq!(margin(starved.solve(None)), optimum);
        assert_eq!(starved.order, Order::Untracked);
        assert!(starved.margin_usage > 0);
        // a rebuild (`--no-incremental`) keeps the way it was given up
        assert_eq!(Backend::rebuilt(&starved).unwrap().order, Order::Untracked);
        // moving counterexamples: added before, not after
        let tr = zero_tracking(&p);
        let (n, held) = (
            first.margin_facts.len(),
            first.margin_opt.get_assertions().len(),
        );
        first.add_tracking(&tr);
        assert!(first.margin_facts.len() > n);
        assert!(first.margin_opt.get_assertions().len() > held);
        let n = starved.margin_facts.len();
        starved.add_tracking(&tr);
        assert_eq!(starved.margin_facts.len(), n);
        // and those added before the switch leave the rebuilt optimizer
        first.untrack();
        assert_eq!(first.margin_opt.get_assertions().len(), held);
        assert_eq!(margin(first.solve(None)), optimum);
    }

    #[test]
    fn units_between_readings_survive_the_32_bit_wrap() {
        assert_eq!(units_between(10, 25), 15);
        assert_eq!(units_between(u64::from(u32::MAX) - 4, 5), 10);
    }

    /// A cooperative synthesis encoding of `p` and its first plan as the robust step's seed.
    fn seeded(p: &Problem) -> (Synth<'_>, [(Sequence, Rat); 1]) {
        let mut s = Synth::new(p, Kind::Cooperative, 5_000_000);
        let Step::Plan { plan, margin, .. } = s.solve(None) else {
            panic!("no plan")
        };
        (s, [(plan, margin)])
    }

    /// Two cooperative iterations with this LP budget, in a Z3 context of their own (a
    /// run's search depends on what its context held before it).
    fn two_iterations(p: &Problem, expansion: usize, local: bool) -> Outcome {
        z3::with_z3_config(&z3::Config::new(), || {
            let mut c = Cegis::new(p).with_iter_limit(2).with_local_search(local);
            c.budgets.expansion = expansion;
            c.run(Kind::Cooperative)
        })
    }

    /// Per iteration, the certified cost of the robust step's plan.
    fn robust(o: &Outcome) -> Vec<Option<Rat>> {
        o.history.iter().map(|i| i.robust.clone()).collect()
    }

    #[test]
    fn a_robust_step_out_of_resources_keeps_its_multipliers_for_the_retry() {
        let p = case1();
        let (mut s, seeds) = seeded(&p);
        let starved = RobustBudget {
            rlimit: 1,
            lps: EXPANSION_BUDGET,
        };
        assert_eq!(s.robust(&seeds, None, Some(starved)), Err(OutOfBudget));
        assert!(s.robust_cache.is_some(), "the expansion ran and is kept");
        let (plan, r) = s
            .robust(&seeds, None, None)
            .unwrap()
            .expect("a robust plan");
        assert_eq!(r, Rat::new(47.into(), 128.into()));
        assert!(dynamics::input_violation(&p.leader_set, &plan).is_none());
        // doubling stops where the budget cannot grow
        let top = RobustBudget {
            rlimit: u32::MAX,
            lps: usize::MAX,
        };
        assert_eq!(top.doubled(), None);
        assert_eq!(starved.doubled().map(|b| b.rlimit), Some(2));
    }

    #[test]
    fn a_robust_step_past_its_budget_waits_for_a_certified_plan() {
        let p = case1();
        let run = |expansion: usize| two_iterations(&p, expansion, false);
        // case 1's expansion: 30 binding atoms × 6 paths = 180 LPs
        let on_time = run(EXPANSION_BUDGET);
        let deferred = run(100);
        assert!(robust(&on_time)[0].is_some(), "{:?}", robust(&on_time));
        assert_eq!(robust(&deferred)[0], None);
        // iteration 1 certified a plan: iteration 2 tries again at twice the budget and
        // finds the same robust plan (its effort polish may differ in the last digits)
        let (late, first) = (
            robust(&deferred)[1].clone().expect("tried again"),
            robust(&on_time)[0].clone().unwrap(),
        );
        assert!((&late - &first).abs() < Rat::new(1.into(), 100_000.into()));
        // a quarter of the LPs: the retry at twice the budget is still short
        let short = run(45);
        assert!(robust(&short).iter().all(Option::is_none));
    }

    #[test]
    fn the_local_search_plan_is_inside_the_restriction() {
        let p = case1();
        let (mut s, seeds) = seeded(&p);
        let (rc, skeleton) = s
            .expanded(&seeds, None, None, false)
            .unwrap()
            .expect("bounds");
        assert!(!skeleton);
        let (plan, r) = s
            .isolated(&rc, |w, rc| w.robust_local(rc, &seeds[0].0, None, u32::MAX))
            .expect("a local plan");
        // the LP's margin, and the exact worst case of its plan at least that (its rows
        // held at a slack): measured 0.3584 against the full optimization's 47/128
        assert!(r > Rat::new(35.into(), 100.into()) && r < Rat::new(47.into(), 128.into()));
        let c = Checker::new(&p)
            .check(&plan, &CheckOptions::default())
            .unwrap();
        assert_eq!(c.verdict, Verdict::Cooperative, "{}", c.reason);
        assert!(c.worst_case.unwrap().leader_robustness >= r);
    }

    #[test]
    fn a_local_search_runs_on_the_skeleton_past_the_lp_budget() {
        let p = case1();
        // case 1's full expansion is 180 LPs; its skeleton's, fewer
        let run = |local: bool| two_iterations(&p, 100, local);
        let (with, without) = (run(true), run(false));
        assert_eq!(robust(&without)[0], None);
        // a plan at once from the skeleton's bounds, then the full step at twice the
        // budget on iteration 2, as without the local search
        let first = robust(&with)[0].clone().expect("the local search's plan");
        let late = robust(&with)[1].clone().expect("the full step, deferred");
        assert!(late < first, "{late} vs {first}");
        let alone = robust(&without)[1].clone().unwrap();
        assert!((&late - &alone).abs() < Rat::new(1.into(), 100_000.into()));
    }

    #[test]
    fn lp_max_holds_its_rows_at_the_slack() {
        // max x subject to 2 − x ≥ 0 and x − y ≥ 0, y free: x = 2 − slack
        let row = |terms: &[(usize, i64)], k: i64| {
            let mut e = Lin::constant(Rat::from_integer(k.into()));
            for &(v, c) in terms {
                e.add_scaled(&Lin::var(v), &Rat::from_integer(c.into()));
            }
            (e, false)
        };
        let rows = [row(&[(0, -1)], 2), row(&[(0, 1), (1, -1)], 0)];
        let v = lp_max(&rows, 2, 0, None, false).expect("optimal");
        assert!((v[0] - (2.0 - LOCAL_SLACK)).abs() < 1e-9, "{v:?}");
        assert!(v[0] - v[1] >= LOCAL_SLACK - 1e-12);
        // unbounded: no optimum
        assert!(lp_max(&rows[1..], 2, 0, None, false).is_none());
        // x = 2 as two rows: empty at the slack, x = 2 with the strict rows only at it
        let eq = [row(&[(0, -1)], 2), row(&[(0, 1)], -2)];
        assert!(lp_max(&eq, 1, 0, None, false).is_none());
        let v = lp_max(&eq, 1, 0, None, true).expect("optimal");
        assert!((v[0] - 2.0).abs() < 1e-9, "{v:?}");
    }
}
