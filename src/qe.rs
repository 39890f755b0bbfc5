//! The exists-forall engine (`synth --engine qe`): the SSP-STL condition of docs/DESIGN.md §3 as
//! one quantified formula of linear real arithmetic per kind, decided by Z3's quantifier
//! procedures, with exact bisection on the worst-case margin.
//!
//! * cooperative: `∃uL ∃w ∀uF: succ(uL,w) ∧ φL_r(uL,w) ∧ (succ(uL,uF) → φL_r(uL,uF))`
//! * antagonistic: `∃uL ∀uF: ¬succ(uL,uF) ∧ φL_r(uL,fallback)`
//! * adversarial: `∃uL ∀uF: (uF ∈ U_F ∧ adm(uL,uF)) → φL_r(uL,uF)`
//!
//! with `uL ∈ U_L`, the fallback play admissible, `succ = uF ∈ U_F ∧ admissible ∧ φF`, and
//! `φL_r = φL ∧ ρ(φL) ≥ r`. From horizon 1,000 on ([`Qe::with_states`]) states are
//! variables tied by the dynamics: the fallback's and `w`'s existential, the response's
//! bound with `uF` under the `∀`, its equalities the premise. A `sat` answer is never a
//! certificate by itself: its plan is judged by the exact [`Checker`]. An `unsat` answer
//! is a proof (labelled `z3-unsat`, quantified), re-derived by `verify` with its own
//! encoding. Complete where Z3 answers, so it also proves "no plan exists".
//!
//! Z3's quantifier procedures have given wrong `unsat` answers (Z3 issues #2975, #4175,
//! #6946, #7376; `tests/z3_regressions.rs`). So the `unsat` that would become a
//! "no plan" claim is never taken from one procedure alone: [`cross_check`] decides the
//! same formula, as SMT-LIB2 text, by cvc5 and Z3's other fast procedures
//! ([`CROSS_CHECK_ROUTES`]) and [`combine`]s the answers. A `sat` from any route vetoes the claim
//! ([`Stop::Disputed`]); the claim is *confirmed* only when cvc5, which shares no code
//! with Z3, also answers `unsat`, and is marked unconfirmed in the certificate otherwise.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use num_traits::{One, Zero};
use z3::ast::{forall_const, Ast, Bool};
use z3::{Params, SatResult, Solver, Tactic};

use crate::dynamics::Sequence;
use crate::encode::{conjunction, Encoder, Input, Inputs, Lin, Margin, StateEncoding};
use crate::external::Program;
use crate::game::Kind;
use crate::game::{CheckOptions, CheckResult, Checker, FollowerModel, Verdict};
use crate::portfolio::Racer;
use crate::problem::Problem;
use crate::rational::Rat;
pub use crate::stop::Stop;

/// Which Z3 procedure decides the quantified formula.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// The `qsat` tactic (quantifier satisfaction by model-based projection).
    Qsat,
    /// The `qe` tactic (quantifier elimination), then the `smt` tactic.
    QeSmt,
    /// The default solver (model-based quantifier instantiation).
    Mbqi,
}

impl Strategy {
    /// The name used on the command line and in reports.
    pub fn as_str(&self) -> &'static str {
        match self {
            Strategy::Qsat => "qsat",
            Strategy::QeSmt => "qe",
            Strategy::Mbqi => "mbqi",
        }
    }
}

/// One decision of the quantified formula.
#[derive(Debug, Clone)]
pub struct Query {
    /// The margin asked for (`None`: Boolean satisfaction only).
    pub margin: Option<Rat>,
    /// `sat`, `unsat` or `unknown`.
    pub answer: String,
    /// Wall time.
    pub time: Duration,
    /// Whether the query asked for a margin strictly above `margin`.
    pub strict: bool,
    /// For `sat`: the exact worst-case robustness the checker certified for the plan.
    pub certified: Option<Rat>,
    /// With a portfolio ([`Qe::with_portfolio`]): who answered, and every solver's answer.
    pub raced: Option<Race>,
}

/// A raced query, as a [`Query`] records it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Race {
    /// The solver whose answer was taken (`z3`, `cvc5`, `yices`), or `None` when nobody
    /// decided.
    pub solver: Option<String>,
    /// Every solver's answer, in words.
    pub answers: String,
}

/// The result of one kind.
#[derive(Debug, Clone)]
pub struct QeOutcome {
    /// The kind.
    pub kind: Kind,
    /// Why it stopped: [`Stop::Converged`] (the bracket `[lo, hi]` is narrower than the
    /// precision), [`Stop::NoPlan`] (the Boolean formula is unsat), the deadline, the
    /// interrupt or Z3's `unknown`, [`Stop::Refuted`] (the exact checker refuted the plan
    /// of a `sat` answer: a solver bug, reported) or [`Stop::Disputed`] (the Boolean
    /// formula got `unsat` from the engine's procedure but `sat` from another route of
    /// [`cross_check`]: a solver bug, reported, no verdict).
    pub stop: Stop,
    /// The best certified plan's check.
    pub best: Option<CheckResult>,
    /// Lower end of the margin bracket: achieved by `best` (certified).
    pub lo: Option<Rat>,
    /// Upper end: proven infeasible (no plan has worst-case margin ≥ hi), when known;
    /// equal to `lo` when "margin > lo" is proven infeasible (`lo` is the optimum).
    pub hi: Option<Rat>,
    /// Every query.
    pub queries: Vec<Query>,
    /// The cross-check of an `unsat` answer to the Boolean formula (the "no plan" claim).
    pub cross_check: Option<CrossCheck>,
    /// Wall time.
    pub elapsed: Duration,
}

impl QeOutcome {
    /// A kind's outcome before its first query answered: stopped by its time limit.
    pub(crate) fn empty(kind: Kind) -> QeOutcome {
        QeOutcome {
            kind,
            stop: Stop::Timeout,
            best: None,
            lo: None,
            hi: None,
            queries: Vec::new(),
            cross_check: None,
            elapsed: Duration::ZERO,
        }
    }
}

/// The exists-forall engine.
pub struct Qe<'p> {
    p: &'p Problem,
    strategy: Strategy,
    precision: Rat,
    timeout: Option<Duration>,
    cross_check_limit: Duration,
    /// The external solvers raced against Z3 on every query (empty: Z3 alone).
    portfolio: Vec<Program>,
    /// Whether Z3 runs in the race (a portfolio of external solvers only, when not).
    z3: bool,
    /// How the formula gives states to Z3 (`None`: by the horizon, as the loop does).
    states: Option<StateEncoding>,
}

impl std::fmt::Debug for Qe<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Qe({}, {})", self.p.name, self.strategy.as_str())
    }
}

impl<'p> Qe<'p> {
    /// An engine for `p`: `qsat`, precision 1/1000, no time limit, 10 s per cross-check
    /// route.
    pub fn new(p: &'p Problem) -> Qe<'p> {
        Qe {
            p,
            strategy: Strategy::Qsat,
            precision: Rat::new(1.into(), 1000.into()),
            timeout: None,
            cross_check_limit: Duration::from_secs(10),
            portfolio: Vec::new(),
            z3: true,
            states: None,
        }
    }
    /// How the quantified formula gives states to Z3 (default `None`: variables from
    /// horizon 1,000 on, [`StateEncoding::for_horizon`]): the fallback's and the
    /// cooperating witness's state variables are existential, tied by their dynamics'
    /// equalities; the response's are bound with its inputs under the `∀`, their
    /// equalities the premise of what must hold.
    pub fn with_states(mut self, states: Option<StateEncoding>) -> Self {
        self.states = states;
        self
    }
    /// Race every query across Z3 (when `z3`) and the external solvers `externals`
    /// ([`crate::portfolio::race`]; default: Z3 alone). The first decisive answer is
    /// taken: a `sat` answer's plan is certified by the exact checker as Z3's is, and a
    /// "no plan" `unsat` is cross-checked by the other routes, as Z3's is.
    pub fn with_portfolio(mut self, portfolio: crate::portfolio::Portfolio) -> Self {
        self.z3 = portfolio.z3 || portfolio.externals.is_empty();
        self.portfolio = portfolio.externals;
        self
    }
    /// The quantifier procedure (default `qsat`).
    pub fn with_strategy(mut self, s: Strategy) -> Self {
        self.strategy = s;
        self
    }
    /// Stop when the margin bracket is at most this wide (default 1/1000).
    pub fn with_precision(mut self, r: Rat) -> Self {
        self.precision = r;
        self
    }
    /// Wall-clock limit (default none).
    pub fn with_timeout(mut self, t: Option<Duration>) -> Self {
        self.timeout = t;
        self
    }
    /// Time limit of each route of the [`cross_check`] of a "no plan" answer (default
    /// 10 s; also cut to what is left of [`Qe::with_timeout`]). A route out of time
    /// answers `unknown`, which neither confirms nor vetoes the claim.
    pub fn with_cross_check_limit(mut self, t: Duration) -> Self {
        self.cross_check_limit = t;
        self
    }

    /// The quantified formula of `kind` at margin `r` (`None`: Boolean), and the
    /// encoder and leader inputs to read a model with.
    /// `strict`: ask for `ρ(φL) > r` instead of `≥ r`.
    pub fn formula(
        &self,
        kind: Kind,
        margin: Option<&Rat>,
        strict: bool,
    ) -> (Bool, Encoder<'p>, Inputs) {
        let p = self.p;
        // states as variables from horizon 1,000 on ([`Qe::with_states`]): affine states
        // are quadratic in the horizon, 7 GB built past every deadline at 10,000
        let states = self
            .states
            .unwrap_or_else(|| StateEncoding::for_horizon(p.horizon));
        let mut enc = Encoder::new(p).with_states(states);
        let ul = enc.fresh_leader("uL");
        let uf = enc.fresh_follower("uF");
        let fb = enc.play(ul.clone(), Encoder::known(&p.fallback));
        let lead = |enc: &Encoder, play: &crate::encode::Play| {
            let mut parts = vec![enc.formula(play, &p.leader.nnf, 0, &Margin::None)];
            if let Some(r) = margin {
                parts.push(enc.formula(
                    play,
                    &p.leader.nnf,
                    0,
                    &Margin::Shift(Lin::constant(r.clone()), strict),
                ));
            }
            conjunction(parts)
        };
        let succ = |enc: &Encoder, play: &crate::encode::Play, u: &Inputs| {
            conjunction(vec![
                enc.inputs_in(&p.follower_set, u),
                enc.admissible(play),
                enc.formula(play, &p.follower.nnf, 0, &Margin::None),
            ])
        };
        let play = enc.play(ul.clone(), uf.clone());
        let mut outer = vec![enc.inputs_in(&p.leader_set, &ul)];
        outer.extend(fb.facts.iter().cloned());
        if kind.needs_admissible_fallback(p) {
            outer.push(enc.admissible(&fb));
        }
        let inner = match kind {
            Kind::Cooperative => {
                let w = enc.fresh_follower("w");
                let wp = enc.play(ul.clone(), w.clone());
                outer.extend(wp.facts.iter().cloned());
                outer.push(succ(&enc, &wp, &w));
                outer.push(lead(&enc, &wp));
                succ(&enc, &play, &uf).implies(lead(&enc, &play))
            }
            Kind::Antagonistic => {
                outer.push(lead(&enc, &fb));
                succ(&enc, &play, &uf).not()
            }
            Kind::Adversarial => conjunction(vec![
                enc.inputs_in(&p.follower_set, &uf),
                enc.admissible(&play),
            ])
            .implies(lead(&enc, &play)),
        };
        let inner = if play.facts.is_empty() {
            inner
        } else {
            conjunction(play.facts.clone()).implies(inner)
        };
        let bound = enc.response_vars(&play);
        let refs: Vec<&dyn Ast> = bound.iter().map(|r| r as &dyn Ast).collect();
        outer.push(if refs.is_empty() {
            inner
        } else {
            forall_const(&refs, &[], &inner)
        });
        (conjunction(outer), enc, ul)
    }

    fn solver(&self, deadline: Option<Instant>) -> Solver {
        z3_solver(self.strategy, crate::deadline::Deadline(deadline).left())
    }

    /// Decides `kind`: feasibility, then exact bisection of the worst-case margin.
    pub fn run(&self, kind: Kind) -> QeOutcome {
        self.run_with(kind, &mut |_, _| {})
    }

    /// [`Qe::run`], with `progress` told of every query as it is answered.
    pub fn run_with(&self, kind: Kind, progress: &mut dyn FnMut(Kind, &Query)) -> QeOutcome {
        self.run_reporting(kind, &mut |k, q, _| progress(k, q))
    }

    /// [`Qe::run`], with `report` told of every query as it is answered and of the
    /// outcome so far (what a caller that stops waiting goes on with).
    pub fn run_reporting(
        &self,
        kind: Kind,
        report: &mut dyn FnMut(Kind, &Query, &QeOutcome),
    ) -> QeOutcome {
        let start = Instant::now();
        let mut b = Bisection::new(self, kind, self.timeout.map(|t| start + t));
        loop {
            let before = b.out.queries.len();
            let flow = b.step();
            b.out.elapsed = start.elapsed();
            for q in &b.out.queries[before..] {
                report(kind, q, &b.out);
            }
            if flow.is_break() {
                break;
            }
        }
        b.out.elapsed = start.elapsed();
        b.out
    }
}

/// The bisection of [`Qe::run`] between two queries: the outcome so far, the margin of
/// the next query and whether it asks for more than that margin.
struct Bisection<'q, 'p> {
    qe: &'q Qe<'p>,
    kind: Kind,
    deadline: Option<Instant>,
    checker: Checker<'p>,
    out: QeOutcome,
    margin: Option<Rat>,
    /// Set for the last query: "some plan has worst-case margin > lo"; unsat proves lo optimal.
    strict: bool,
}

impl<'q, 'p> Bisection<'q, 'p> {
    /// Before the first query: the Boolean formula (no margin) is asked first.
    fn new(qe: &'q Qe<'p>, kind: Kind, deadline: Option<Instant>) -> Self {
        let p = qe.p;
        let checker = Checker::new(p);
        let out = QeOutcome {
            kind,
            stop: Stop::Converged,
            best: None,
            lo: None,
            // strictly above every attainable value: "unsat at hi" is never needed
            hi: p
                .robustness_cap(p.leader.nnf.core())
                .map(|c| c + Rat::one()),
            queries: Vec::new(),
            cross_check: None,
            elapsed: Duration::ZERO,
        };
        Bisection {
            qe,
            kind,
            deadline,
            checker,
            out,
            margin: None,
            strict: false,
        }
    }

    /// One query (unless the deadline has passed or an interrupt is requested): the
    /// formula at the current margin decided, its answer taken in, the next margin chosen.
    /// `Break` when the run stops (`out.stop` says why).
    fn step(&mut self) -> ControlFlow<()> {
        let deadline = self.deadline;
        if crate::deadline::Deadline(deadline).passed() {
            self.out.stop = Stop::Timeout;
            return ControlFlow::Break(());
        }
        if crate::interrupt::requested() {
            self.out.stop = Stop::requested(crate::interrupt::over_memory());
            return ControlFlow::Break(());
        }
        let (f, enc, ul) = self
            .qe
            .formula(self.kind, self.margin.as_ref(), self.strict);
        let s = self.qe.solver(deadline);
        s.assert(&f);
        let t0 = Instant::now();
        let (res, raced) = if self.qe.portfolio.is_empty() {
            (s.check(), None)
        } else {
            let names: Vec<String> = crate::encode::free_vars(&ul)
                .map(|v| enc.name(v).to_string())
                .collect();
            // no time limit: a year, the deadline's watcher and SIGINT still stop it
            let limit = crate::deadline::Deadline(deadline)
                .left()
                .unwrap_or(Duration::from_secs(365 * 24 * 3600));
            let r = crate::portfolio::race(&s, self.qe.z3, &self.qe.portfolio, &names, limit);
            (r.result, Some(r))
        };
        let q = Query {
            margin: self.margin.clone(),
            answer: match res {
                SatResult::Sat => "sat",
                SatResult::Unsat => "unsat",
                SatResult::Unknown => "unknown",
            }
            .into(),
            time: t0.elapsed(),
            strict: self.strict,
            certified: None,
            raced: raced.as_ref().map(|r| Race {
                solver: r.winner.map(|w| match w {
                    Racer::Z3 => "z3".to_string(),
                    Racer::External(p) => p.as_str().to_string(),
                }),
                answers: r.summary(),
            }),
        };
        let primary = match raced.as_ref().and_then(|r| r.winner) {
            Some(Racer::External(p)) => Route::External(p),
            _ => Route::Z3(self.qe.strategy),
        };
        match res {
            SatResult::Unknown => self.unknown(&s, q, raced.as_ref()),
            SatResult::Unsat => self.unsat(&s, q, primary),
            SatResult::Sat => {
                let plan = match raced.as_ref() {
                    Some(r) if primary != Route::Z3(self.qe.strategy) => {
                        plan_of(&r.values, &enc, &ul)
                    }
                    _ => s.get_model().and_then(|m| enc.values(&m, &ul).ok()),
                };
                self.sat(plan, q, primary)
            }
        }?;
        self.next_margin()
    }

    /// `unknown`: the run stops (deadline, interrupt, or Z3's reason).
    fn unknown(
        &mut self,
        s: &Solver,
        q: Query,
        raced: Option<&crate::portfolio::Raced>,
    ) -> ControlFlow<()> {
        let why = match raced {
            Some(r) => format!("no solver of the portfolio decided: {}", r.summary()),
            None => s.get_reason_unknown().unwrap_or_else(|| "unknown".into()),
        };
        let expired = crate::deadline::Deadline(self.deadline).near();
        self.out.stop = Stop::of_unknown(
            crate::interrupt::requested().then(|| Stop::requested(crate::interrupt::over_memory())),
            expired,
            why,
        );
        self.out.queries.push(q);
        ControlFlow::Break(())
    }

    /// `unsat`: without a margin, the "no plan" claim (cross-checked; the run stops);
    /// at a margin, the new upper end `hi` (the strict query's: `lo` is optimal, stop).
    fn unsat(&mut self, s: &Solver, q: Query, route: Route) -> ControlFlow<()> {
        let time = q.time;
        self.out.queries.push(q);
        match &self.margin {
            None => {
                // The "no plan" claim: never on one procedure's word.
                let primary = RouteAnswer {
                    route,
                    answer: Answer::Unsat,
                    time,
                };
                let cc = cross_check_with(
                    &s.to_string(),
                    primary,
                    &self.qe.portfolio,
                    self.qe.cross_check_limit,
                    self.deadline,
                );
                self.out.stop = match cc.combined {
                    Combined::Conflict => Stop::Disputed(format!(
                        "the decision routes disagree on the formula without margin ({}): a solver bug, no verdict",
                        cc.summary()
                    )),
                    _ => Stop::NoPlan,
                };
                self.out.cross_check = Some(cc);
                self.out.hi = None;
                return ControlFlow::Break(());
            }
            Some(r) => self.out.hi = Some(r.clone()),
        }
        if self.strict {
            self.out.stop = Stop::Converged;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }

    /// `sat`: the model's plan certified by the exact checker, its worst case the new
    /// lower end `lo` when better; the run stops when the checker disagrees with Z3.
    fn sat(&mut self, plan: Option<Sequence>, mut q: Query, route: Route) -> ControlFlow<()> {
        let Some(plan) = plan else {
            self.out.stop = Stop::SolverUnknown(format!(
                "the model of {}'s sat answer has no plan",
                route.as_str()
            ));
            self.out.queries.push(q);
            return ControlFlow::Break(());
        };
        let who = route.solver();
        let r = match self.certify(&plan, &who) {
            Ok(r) => r,
            Err(stop) => {
                self.out.stop = stop;
                self.out.queries.push(q);
                return ControlFlow::Break(());
            }
        };
        let value = r
            .worst_case
            .as_ref()
            .map(|w| w.leader_robustness.clone())
            .unwrap_or_else(Rat::zero);
        // Z3 said some plan keeps margin ≥ m (> m when strict); the certified
        // worst case must agree, else the answers disagree: stop, loudly.
        let attained = r.worst_case.as_ref().is_some_and(|w| w.attained);
        let strict = self.strict;
        if let Some(m) = &self.margin {
            // (an unattained worst case equal to m still has every response > m)
            if value < *m || (strict && value == *m && attained) {
                self.out.stop = Stop::Refuted(format!(
                    "{who} answered sat at margin {}{}, but the exact worst case of its plan is {}",
                    if strict { ">" } else { ">=" },
                    crate::rational::format_rational(m),
                    crate::rational::format_rational(&value)
                ));
                q.certified = Some(value.clone());
                self.out.queries.push(q);
                // the plan itself is certified by the checker: keep it if better
                self.keep(value, r);
                return ControlFlow::Break(());
            }
        }
        q.certified = Some(value.clone());
        self.out.queries.push(q);
        self.keep(value, r);
        ControlFlow::Continue(())
    }

    /// The exact checker's check of a `sat` answer's plan, or why the run stops: the
    /// check failed or is undecided, or the plan is not a plan of the kind.
    fn certify(&self, plan: &Sequence, who: &str) -> Result<CheckResult, Stop> {
        let kind = self.kind;
        let opts = CheckOptions {
            follower: if kind == Kind::Adversarial {
                FollowerModel::Adversarial
            } else {
                FollowerModel::Rational
            },
            timeout: crate::deadline::Deadline(self.deadline).left(),
            ..CheckOptions::default()
        };
        let wanted = match kind {
            Kind::Cooperative => Verdict::Cooperative,
            Kind::Antagonistic => Verdict::Antagonistic,
            Kind::Adversarial => Verdict::Adversarial,
        };
        let r = match self.checker.check(plan, &opts) {
            Ok(r) => r,
            Err(e) => return Err(Stop::SolverUnknown(e.to_string())),
        };
        if r.verdict == Verdict::Unknown {
            return Err(Stop::SolverUnknown(r.reason.clone()));
        }
        if r.verdict != wanted {
            return Err(Stop::Refuted(format!(
                "{who} answered sat at margin {}, but the exact checker refutes its plan: {}",
                self.margin
                    .as_ref()
                    .map_or("(none)".into(), crate::rational::format_rational),
                r.reason
            )));
        }
        Ok(r)
    }

    /// A certified plan of worst case `value`: the best so far if it beats `lo`.
    fn keep(&mut self, value: Rat, r: CheckResult) {
        if self.out.lo.as_ref().is_none_or(|lo| &value > lo) {
            self.out.lo = Some(value);
            self.out.best = Some(r);
        }
    }

    /// The next margin: bisect `[lo, hi]`; within the precision, one last strict query
    /// "worst-case margin > lo"; stop when that one is answered or the bracket is closed.
    fn next_margin(&mut self) -> ControlFlow<()> {
        let (Some(lo), Some(hi)) = (self.out.lo.clone(), self.out.hi.clone()) else {
            self.out.stop = Stop::SolverUnknown("the margin is unbounded above (some state the leader's spec mentions has no bounds)".into());
            return ControlFlow::Break(());
        };
        if self.strict || &hi - &lo <= self.qe.precision {
            if self.strict || hi == lo {
                self.out.stop = Stop::Converged;
                return ControlFlow::Break(());
            }
            // Within precision: one last query, "worst-case margin > lo".
            self.strict = true;
            self.margin = Some(lo);
            return ControlFlow::Continue(());
        }
        let mid = (&lo + &hi) / Rat::from_integer(2.into());
        // Prefer a short dyadic rational inside the bracket (readable, smaller numbers).
        self.margin = Some(round_between(&lo, &hi, &mid));
        ControlFlow::Continue(())
    }
}

/// The plan of an external solver's `sat` answer: the values of the leader inputs, by
/// name (`None` when one is missing).
fn plan_of(values: &[(String, Rat)], enc: &Encoder, ul: &Inputs) -> Option<Sequence> {
    ul.iter()
        .map(|row| {
            row.iter()
                .map(|i| match i {
                    Input::Var(v) => values
                        .iter()
                        .find(|(n, _)| n == enc.name(*v))
                        .map(|(_, x)| x.clone()),
                    Input::Known(x) => Some(x.clone()),
                })
                .collect()
        })
        .collect()
}

/// A rational with a small power-of-two denominator strictly inside `(lo, hi)`, close
/// to `mid` (falls back to `mid`).
fn round_between(lo: &Rat, hi: &Rat, mid: &Rat) -> Rat {
    let mut den = Rat::one();
    for _ in 0..64 {
        let cand = (mid * &den).round() / &den;
        if &cand > lo && &cand < hi {
            return cand;
        }
        den *= Rat::from_integer(2.into());
    }
    mid.clone()
}

/// A fresh Z3 solver of `strategy` with a time limit.
fn z3_solver(strategy: Strategy, limit: Option<Duration>) -> Solver {
    let s = match strategy {
        Strategy::Qsat => Tactic::new("qsat").solver(),
        Strategy::QeSmt => Tactic::new("qe").and_then(&Tactic::new("smt")).solver(),
        Strategy::Mbqi => Solver::new(),
    };
    if let Some(t) = limit {
        let mut prm = Params::new();
        prm.set_u32("timeout", crate::deadline::z3_ms(t));
        s.set_params(&prm);
    }
    s
}

/// A procedure that decides a formula: one of Z3's three strategies, or cvc5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// A fresh Z3 solver of this strategy, in this process.
    Z3(Strategy),
    /// cvc5, run as a process on the SMT-LIB2 text: the one route sharing no code with Z3.
    Cvc5,
    /// A portfolio solver ([`crate::external`]), run as a process on the SMT-LIB2 text.
    External(Program),
}

impl Route {
    /// Every route, in the order [`decide_all`] runs them.
    pub const ALL: [Route; 4] = [
        Route::Z3(Strategy::Qsat),
        Route::Z3(Strategy::QeSmt),
        Route::Z3(Strategy::Mbqi),
        Route::Cvc5,
    ];
    /// `qsat`, `qe`, `mbqi`, `cvc5` (the system's), or a portfolio solver's name
    /// (`cvc5-pypi`, `yices`).
    pub fn as_str(&self) -> &'static str {
        match self {
            Route::Z3(s) => s.as_str(),
            Route::Cvc5 => "cvc5",
            Route::External(Program::Cvc5) => "cvc5-pypi",
            Route::External(Program::Yices) => "yices",
        }
    }

    /// The solver in words: `Z3`, `cvc5 1.0.3`, `cvc5 1.4.2`, `yices 2.6.5`.
    pub fn solver(&self) -> String {
        match self {
            Route::Z3(_) => "Z3".into(),
            Route::Cvc5 => format!("cvc5 {}", crate::cvc5::version()),
            Route::External(p) => p.label(),
        }
    }

    /// The solvers that share code: Z3's strategies, and the two cvc5 builds.
    fn family(&self) -> &'static str {
        match self {
            Route::Z3(_) => "z3",
            Route::Cvc5 | Route::External(Program::Cvc5) => "cvc5",
            Route::External(Program::Yices) => "yices",
        }
    }
}

/// What one route answered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    /// `sat`.
    Sat,
    /// `unsat`.
    Unsat,
    /// Undecided (time limit, a procedure that does not apply, …): the reason.
    Unknown(String),
    /// The route could not be run (cvc5 not installed): why.
    NotRun(String),
}

impl std::fmt::Display for Answer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Answer::Sat => write!(f, "sat"),
            Answer::Unsat => write!(f, "unsat"),
            Answer::Unknown(r) => write!(f, "unknown ({r})"),
            Answer::NotRun(r) => write!(f, "not run ({r})"),
        }
    }
}

/// One route's answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RouteAnswer {
    /// The route.
    pub route: Route,
    /// What it answered.
    pub answer: Answer,
    /// Wall time.
    pub time: Duration,
}

/// The verdict [`combine`] draws from the routes' answers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Combined {
    /// Some route answered `sat`, none `unsat`.
    Sat,
    /// Some route answered `unsat`, none `sat`. `confirmed_by`: the second solvers (not
    /// Z3) among them, e.g. `cvc5 1.0.3`; empty when the `unsat` is Z3's word alone —
    /// the claim is then *unconfirmed*.
    Unsat {
        /// The second solvers that answered `unsat`.
        confirmed_by: Vec<String>,
    },
    /// Some routes answered `sat` and others `unsat`: one solver is wrong. No verdict.
    Conflict,
    /// No route decided.
    Unknown,
}

/// Every route's answer on one formula and the verdict drawn from them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CrossCheck {
    /// In the order they were run.
    pub answers: Vec<RouteAnswer>,
    /// [`combine`] of `answers`.
    pub combined: Combined,
}

impl CrossCheck {
    /// The second solvers that confirmed an `unsat` (empty unless [`Combined::Unsat`]).
    pub fn confirmed_by(&self) -> Vec<String> {
        match &self.combined {
            Combined::Unsat { confirmed_by } => confirmed_by.clone(),
            _ => Vec::new(),
        }
    }
    /// `qsat unsat, cvc5 1.0.3 unsat, qe unsat, mbqi unknown (timeout)`.
    pub fn summary(&self) -> String {
        self.answers
            .iter()
            .map(|a| match (a.route, &a.answer) {
                (Route::Cvc5, Answer::Sat | Answer::Unsat | Answer::Unknown(_)) => {
                    format!("cvc5 {} {}", crate::cvc5::version(), a.answer)
                }
                (Route::External(p), ans) => format!("{} {ans}", p.label()),
                (r, ans) => format!("{} {ans}", r.as_str()),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The combining policy, the whole of it: a `sat` from any route vetoes an `unsat` from
/// any other ([`Combined::Conflict`]: one solver is wrong, so neither answer is used);
/// an `unsat` is *confirmed* only by a route that shares no code with the first route's
/// solver (the primary: Z3, then cvc5 or Yices confirm; cvc5 or Yices, then Z3 or the
/// other). Z3's three strategies share its rewriter, arithmetic core and (`qsat`, `qe`)
/// projection code, and the two cvc5 builds their code, so their agreement is recorded
/// but is not a confirmation.
pub fn combine(answers: &[RouteAnswer]) -> Combined {
    let primary = answers.first().map_or("z3", |a| a.route.family());
    let sat = answers.iter().any(|a| a.answer == Answer::Sat);
    let unsat = answers.iter().any(|a| a.answer == Answer::Unsat);
    match (sat, unsat) {
        (true, true) => Combined::Conflict,
        (true, false) => Combined::Sat,
        (false, true) => Combined::Unsat {
            confirmed_by: {
                let mut by: Vec<String> = answers
                    .iter()
                    .filter(|a| a.route.family() != primary && a.answer == Answer::Unsat)
                    .map(|a| a.route.solver())
                    .collect();
                by.dedup();
                by
            },
        },
        (false, false) => Combined::Unknown,
    }
}

/// Decides `smt2` — SMT-LIB2 declarations and assertions, no commands (as a Z3 solver
/// prints itself) — by one route with a time limit.
pub fn decide(route: Route, smt2: &str, limit: Duration) -> RouteAnswer {
    let t0 = Instant::now();
    let answer = match route {
        Route::Z3(strategy) => {
            let s = z3_solver(strategy, Some(limit));
            s.from_string(smt2);
            if s.get_assertions().is_empty() {
                Answer::Unknown("no assertion was read from the text".into())
            } else {
                match s.check() {
                    SatResult::Sat => Answer::Sat,
                    SatResult::Unsat => Answer::Unsat,
                    SatResult::Unknown => {
                        Answer::Unknown(s.get_reason_unknown().unwrap_or_else(|| "unknown".into()))
                    }
                }
            }
        }
        Route::Cvc5 => match crate::cvc5::check(&format!("{smt2}\n(check-sat)\n"), limit) {
            Ok(crate::cvc5::Cvc5Answer::Sat) => Answer::Sat,
            Ok(crate::cvc5::Cvc5Answer::Unsat) => Answer::Unsat,
            Ok(crate::cvc5::Cvc5Answer::Unknown(why)) => Answer::Unknown(why),
            Err(why) => Answer::NotRun(why),
        },
        Route::External(p) => {
            let never = std::sync::atomic::AtomicBool::new(false);
            match crate::external::run(p, smt2, &[], limit, &never) {
                Ok(r) => match r.word {
                    crate::external::Word::Sat => Answer::Sat,
                    crate::external::Word::Unsat => Answer::Unsat,
                    crate::external::Word::Unknown(why) => Answer::Unknown(why),
                },
                Err(why) => Answer::NotRun(why),
            }
        }
    };
    RouteAnswer {
        route,
        answer,
        time: t0.elapsed(),
    }
}

/// Every route on `smt2` (see [`decide`]), `limit` each, and the combined verdict.
pub fn decide_all(smt2: &str, limit: Duration) -> CrossCheck {
    let answers: Vec<RouteAnswer> = Route::ALL.iter().map(|r| decide(*r, smt2, limit)).collect();
    CrossCheck {
        combined: combine(&answers),
        answers,
    }
}

/// The routes of [`cross_check`], in order: cvc5 (the one that can confirm), then MBQI and
/// `qsat`, Z3's two fast procedures. The `qe` tactic is left out although it is a route
/// of the engine: measured on the metamorphic suite's 644 "no plan" answers it took
/// 261 s of the cross-check's 274 s (17 of them at the 10 s limit), and its `unsat`
/// never confirms — it could only veto, which MBQI and `qsat` already can. (It is also
/// the route that still gives a wrong `unsat` on Z3 5.4.1, issue #4175 via #5939.)
pub const CROSS_CHECK_ROUTES: [Route; 3] = [
    Route::Cvc5,
    Route::Z3(Strategy::Mbqi),
    Route::Z3(Strategy::Qsat),
];

/// The cross-check of `primary`'s answer on `smt2` (see [`decide`]): every route of
/// [`CROSS_CHECK_ROUTES`] but the primary's own, each within `limit` and what is left
/// before `deadline`, and the combined verdict. This is what the engine does with the
/// `unsat` that would become a "no plan" claim.
pub fn cross_check(
    smt2: &str,
    primary: RouteAnswer,
    limit: Duration,
    deadline: Option<Instant>,
) -> CrossCheck {
    cross_check_with(smt2, primary, &[], limit, deadline)
}

/// [`cross_check`], with the portfolio's solvers `extra` after the usual routes.
pub fn cross_check_with(
    smt2: &str,
    primary: RouteAnswer,
    extra: &[Program],
    limit: Duration,
    deadline: Option<Instant>,
) -> CrossCheck {
    let mut answers = vec![primary];
    let routes = CROSS_CHECK_ROUTES
        .into_iter()
        .chain(extra.iter().map(|p| Route::External(*p)));
    for r in routes {
        if r == answers[0].route {
            continue;
        }
        let left = deadline.map_or(limit, |d| {
            d.saturating_duration_since(Instant::now()).min(limit)
        });
        answers.push(decide(r, smt2, left.max(Duration::from_millis(1))));
    }
    CrossCheck {
        combined: combine(&answers),
        answers,
    }
}
