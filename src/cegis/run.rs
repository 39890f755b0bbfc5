//! The CEGIS loop as state plus one step: [`Run`] holds what the loop carries from one
//! iteration to the next, [`Run::next_iter`] is one iteration, and [`Cegis::drive`] is
//! the one short outer loop that records each iteration, reports progress and stops.
//!
//! Every exit of an iteration is an `Err(Stop)` from one of its named steps (propose,
//! judge, the robust step, learn); the outer loop is the only place that acts on it.

use super::driver::*;
use super::*;
use crate::dynamics::AffineMaps;

/// An iteration's step: its value, or the run's stop.
type Flow<T> = Result<T, Stop>;

/// An `unknown` answer read by [`Stop::of_unknown`].
fn triage(deadline: Option<Instant>, why: impl Into<String>) -> Stop {
    Stop::of_unknown(
        crate::interrupt::requested().then(|| Stop::requested(crate::interrupt::over_memory())),
        expired(deadline),
        why,
    )
}

/// What a synthesis step proposes: a plan, its synthesis margin and the step's bound.
struct Proposal {
    plan: Sequence,
    margin: Rat,
    bound: Rat,
}

/// The state of one kind's CEGIS run between iterations.
pub(super) struct Run<'p, B: Backend> {
    p: &'p Problem,
    kind: Kind,
    synth: B,
    checker: Checker<'p>,
    /// The candidate follower sequences (initial samples, then counterexamples).
    candidates: Vec<Sequence>,
    /// The outcome as recorded so far (its `stop` is set when the run stops).
    out: Outcome,
    /// The robust step: not yet tried, or (out of its budget) waiting for a certified
    /// plan, with the seed it was tried at.
    restricted: RobustStep,
    /// The follower's paths, for moving counterexamples (cooperative, `--tracking`).
    paths: Option<robust::Paths>,
    maps: AffineMaps,
    /// How the checker's encoding gives states to Z3 ([`Cegis::with_states`]).
    states: crate::encode::StateEncoding,
    /// The largest bound so far and its iteration (the patience's other clock).
    best_bound: Option<(Rat, usize)>,
    /// The backend's mode at the last synthesis step (a bound that falls is explained
    /// by a change of mode, or else by an optimum the step only approaches).
    last_mode: Option<Mode>,
    /// The KKT candidates added (as soon as a certified plan's worst response is seen,
    /// and at the stall's end-game) and whether the end-game has begun.
    kkt: KktLog,
    /// When its clock started (moved on by the time it waited, when resumed).
    start: Instant,
    /// How long building its backend took (a first proof rebuilds it: [`prove_first`]).
    built: Duration,
    deadline: Option<Instant>,
    /// An antagonistic path's exact projection was past its size or ran past its
    /// budget: the later paths go straight to their response maps.
    projection_over_budget: bool,
    /// The next iteration's index.
    next: usize,
    /// Its place in the kinds run ([`Snapshot::slot`]).
    slot: usize,
    /// When it last stopped.
    stopped: Option<Instant>,
}

impl<'p> Cegis<'p> {
    /// The one CEGIS loop, over any synthesis backend (the MILP's: `milp/backend.rs`): each
    /// iteration is recorded and reported here, and here the run stops. The run's clock
    /// (its time limit and recorded time) started at `start`, before `synth` was built.
    pub(crate) fn drive<B: Backend>(
        &mut self,
        kind: Kind,
        start: Instant,
        synth: B,
    ) -> (Outcome, B) {
        let deadline = self.timeout.map(|t| start + t);
        let mut run = Run::new(self, (kind, 0), start, deadline, synth);
        self.advance(&mut run);
        run.finish(self)
    }

    /// [`Cegis::drive`] for several kinds within one time limit, in turn: each gets an
    /// equal share of what is left of `limit` when it starts, so that what a kind leaves
    /// unused goes to those after it; and once the last has stopped, a kind its share
    /// stopped (`timeout` before the limit) resumes where it was, in order, until the
    /// limit, so that what the later kinds left goes back to it (docs/DESIGN.md §5). A kind
    /// with no time left when its turn comes (or less than the kind before took to build
    /// its backend: it would get no iteration), or after an interrupt, is not built
    /// (`timeout` or `interrupted`, no iteration, no backend): building an encoding cannot
    /// be interrupted. `build` makes a kind's backend; `engine` names it for a kind not
    /// built.
    pub(crate) fn drive_shared<B: Backend, E>(
        &mut self,
        kinds: &[Kind],
        limit: Option<Duration>,
        engine: EngineName,
        mut build: impl FnMut(&Cegis<'p>, Kind) -> Result<B, E>,
    ) -> Result<Vec<(Outcome, Option<B>)>, E> {
        let end = limit.map(|l| Instant::now() + l);
        let n = kinds.len();
        let mut runs: Vec<Result<Run<'p, B>, Outcome>> = Vec::with_capacity(n);
        // how long the kind before took to build its backend
        let mut built = Duration::ZERO;
        for (i, &kind) in kinds.iter().enumerate() {
            let start = Instant::now();
            let share = end.map(|e| start + e.saturating_duration_since(start) / (n - i) as u32);
            let stop = if crate::interrupt::requested() {
                Some(Stop::requested(crate::interrupt::over_memory()))
            } else {
                let left = Deadline(share).left();
                left.is_some_and(|l| l.is_zero() || l < built)
                    .then_some(Stop::Timeout)
            };
            if let Some(stop) = stop {
                let mut out = Outcome::empty(kind, engine, Vec::new());
                out.stop = stop;
                runs.push(Err(out));
                continue;
            }
            let synth = build(self, kind)?;
            built = start.elapsed();
            let mut run = Run::new(self, (kind, i), start, share, synth);
            self.advance(&mut run);
            runs.push(Ok(run));
        }
        for run in runs.iter_mut().filter_map(|r| r.as_mut().ok()) {
            let cut = run.out.stop == Stop::Timeout && run.deadline < end;
            if cut && !Deadline(end).near() && !crate::interrupt::requested() {
                run.resume(end);
                self.advance(run);
            }
        }
        Ok(runs
            .into_iter()
            .map(|r| match r {
                Ok(run) => {
                    let (out, b) = run.finish(self);
                    (out, Some(b))
                }
                Err(out) => (out, None),
            })
            .collect())
    }

    /// Iterations of `run` from its next one, until it stops.
    fn advance<B: Backend>(&mut self, run: &mut Run<'p, B>) {
        while run.next <= self.iter_limit {
            let index = run.next;
            run.next += 1;
            match run.next_iter(self, index) {
                Ok(it) => {
                    self.report(run.kind, &it);
                    run.out.history.push(it);
                    self.snapshot(run, false);
                }
                Err((stop, it)) => {
                    if let Some(it) = it {
                        // an iteration that ended without an answer is not progress
                        if !stop.unanswered() {
                            self.report(run.kind, &it);
                        }
                        run.out.history.push(it);
                    }
                    if stop == Stop::NoPlan {
                        run.out.forget_bound();
                    }
                    run.out.stop = stop;
                    break;
                }
            }
        }
        run.stopped = Some(Instant::now());
        self.snapshot(run, true);
    }

    /// Tells the snapshots' callback ([`Cegis::with_snapshots`]) of `run`'s outcome so far.
    fn snapshot<B: Backend>(&mut self, run: &Run<'p, B>, stopped: bool) {
        if let Some(f) = &mut self.snapshots {
            let mut outcome = run.out.clone();
            outcome.candidates = run.candidates.clone();
            outcome.elapsed = run.start.elapsed();
            f(Snapshot {
                slot: run.slot,
                outcome,
                stopped,
            });
        }
    }
}

impl<'p, B: Backend> Run<'p, B> {
    /// A run of `kind` over `synth`, its samples added (and, for the adversarial kind,
    /// the fallback first); `slot` is its place among the run's kinds (its snapshots').
    fn new(
        cegis: &Cegis<'p>,
        (kind, slot): (Kind, usize),
        start: Instant,
        deadline: Option<Instant>,
        mut synth: B,
    ) -> Self {
        let p = cegis.p;
        let built = start.elapsed();
        let mut candidates = cegis.samples();
        if kind == Kind::Adversarial {
            candidates.insert(0, p.fallback.clone());
        }
        let facts: Vec<Fact> = candidates.iter().cloned().map(Fact::Candidate).collect();
        for f in &facts {
            synth.add_fact(f);
        }
        let mut out = Outcome::empty(kind, synth.engine(), facts);
        let checker = Checker::new(p);
        if let Some(plan) = &cegis.warm_start {
            // judged exactly like any proposal; kept only when certified for this kind
            if let Ok(r) =
                checker.check(plan, &check_options(kind, deadline, cegis.state_encoding()))
            {
                if r.verdict == wanted(kind) {
                    keep_if_better(&mut out, r, 0, start);
                }
            }
        }
        Run {
            p,
            kind,
            synth,
            checker,
            candidates,
            out,
            restricted: RobustStep::Pending,
            paths: (cegis.tracking && kind == Kind::Cooperative).then(|| robust::Paths::new(p)),
            maps: AffineMaps::new(p),
            states: cegis.state_encoding(),
            best_bound: None,
            last_mode: None,
            kkt: KktLog::default(),
            start,
            built,
            deadline,
            projection_over_budget: false,
            next: 1,
            slot,
            stopped: None,
        }
    }

    /// Goes on after its share stopped it, until `deadline`: its clock moves on by the
    /// time it waited, so its recorded times stay its own.
    fn resume(&mut self, deadline: Option<Instant>) {
        let stopped = self.stopped.unwrap_or_else(Instant::now);
        let waited = stopped.elapsed();
        self.out.suspended = Some((stopped.duration_since(self.start), waited));
        self.start += waited;
        self.deadline = deadline;
        self.out.stop = Stop::IterationLimit;
    }

    /// One iteration: its record, or the stop (with the record, when the iteration had
    /// begun).
    fn next_iter(
        &mut self,
        cegis: &Cegis<'p>,
        index: usize,
    ) -> Result<Iteration, (Stop, Option<Iteration>)> {
        self.begin(cegis, index).map_err(|stop| (stop, None))?;
        let mut it = Iteration {
            index,
            candidates: self.candidates.len(),
            bound: None,
            bound_fell: None,
            margin: None,
            certified: None,
            counterexample: None,
            synth_time: Duration::ZERO,
            verify_time: Duration::ZERO,
            robust: None,
        };
        match self.iterate(cegis, &mut it) {
            Ok(()) => Ok(it),
            Err(stop) => Err((stop, Some(it))),
        }
    }

    /// Before an iteration: the deadline, the interrupt, the patience, and (with
    /// `--no-incremental`) the rebuild.
    fn begin(&mut self, cegis: &Cegis<'p>, index: usize) -> Flow<()> {
        if Deadline(self.deadline).passed() {
            return Err(Stop::Timeout);
        }
        if crate::interrupt::requested() {
            return Err(Stop::requested(crate::interrupt::over_memory()));
        }
        let room = (&mut self.kkt, true);
        let best = &self.best_bound;
        if cegis.stalled(
            &mut self.synth,
            &mut self.out,
            index,
            best,
            room,
            self.deadline,
        ) {
            return Err(self.out.stop.clone());
        }
        if !cegis.incremental && index > 1 {
            self.rebuild();
        }
        Ok(())
    }

    /// A fresh backend with the one list of facts replayed by the same code that added
    /// them, in the order a rebuild has always asserted them: the candidates, the
    /// effort's cuts, the moving candidates, the KKT candidate (re-chosen from its worst
    /// response, as when it was added), the empty paths and response maps.
    fn rebuild(&mut self) {
        let Some(fresh) = self.synth.rebuilt() else {
            return;
        };
        self.synth = fresh;
        for group in 0..5 {
            if group == 3 {
                for (plan, response, rho) in &self.kkt.added {
                    self.synth.add_kkt(plan, response, rho, None);
                }
                continue;
            }
            for f in self.out.facts.iter().filter(|f| replay_group(f) == group) {
                self.synth.add_fact(f);
            }
        }
    }

    /// The iteration's steps: a plan proposed, judged by the engine and exactly, the
    /// robust step, and what the relaxation learns from the counterexample.
    fn iterate(&mut self, cegis: &Cegis<'p>, it: &mut Iteration) -> Flow<()> {
        let mut proposal = self.propose(cegis, it)?;
        let t1 = Instant::now();
        let Some(claimed_valid) = self.engine_judgment(cegis, &proposal, it, t1)? else {
            // the engine's own counterexample is learnt; the iteration is over
            return Ok(());
        };
        if claimed_valid && cegis.repair {
            self.repair(&mut proposal.plan, it.index);
        }
        let r = self
            .checker
            .check(
                &proposal.plan,
                &check_options(self.kind, self.deadline, self.states),
            )
            .map_err(|e| Stop::SolverUnknown(e.to_string()))?;
        it.verify_time = t1.elapsed();
        if r.verdict == Verdict::Unknown {
            return Err(triage(self.deadline, r.reason.clone()));
        }
        let next = if r.verdict == wanted(self.kind) {
            self.on_certified(cegis, &proposal, r, claimed_valid, it)?
        } else {
            Some(self.on_refuted(cegis, &proposal.plan, &r, claimed_valid, it.index)?)
        };
        self.robust_step(cegis, &proposal, next.is_some(), it)?;
        if let Some((c, broke)) = next {
            // learning builds the relaxation (an antagonistic path's projection can take
            // seconds): synthesis time, as the robust step's is
            let t = Instant::now();
            let learnt = self.learn(&proposal.plan, c, broke, it);
            it.synth_time += t.elapsed();
            learnt?;
        }
        Ok(())
    }

    /// The synthesis step: its plan, margin and bound (the patience's bound clock
    /// restarted when the bound moves); a stop when there is no plan, the engine
    /// disputes, the solver gives up, or the best certified plan already meets the bound.
    fn propose(&mut self, cegis: &Cegis<'p>, it: &mut Iteration) -> Flow<Proposal> {
        let t0 = Instant::now();
        let step = self.synth.solve(self.deadline);
        it.synth_time = t0.elapsed();
        let (plan, margin, bound) = match step {
            Step::Infeasible => return Err(Stop::NoPlan),
            Step::Disputed(why) => {
                self.out.disagreements.push((it.index, why.clone()));
                return Err(Stop::Disputed(why));
            }
            Step::Unknown(why) => return Err(triage(self.deadline, why)),
            Step::Plan {
                plan,
                margin,
                bound,
            } => (plan, margin, bound),
        };
        // A bound larger by more than the engine's tolerance (the MILP's float noise is
        // not progress) restarts the clock, and so does one that falls by as much (the
        // step changed mode, to margin first or past `Order::Untracked`: a weaker
        // relaxation, whose own bounds count from here).
        let tol = self.synth.tolerance(&cegis.tolerance);
        let mode = self.synth.mode();
        let changed = self.last_mode.is_some_and(|m| m != mode);
        self.last_mode = Some(mode);
        if self
            .best_bound
            .as_ref()
            .is_some_and(|(b, _)| b - &bound > tol)
        {
            it.bound_fell = Some(match (changed, mode.lexicographic) {
                (true, true) => "the step changed mode, now margin first",
                (true, false) => "the step changed mode",
                // the combined step's value on strict atoms: an infimum it only approaches
                (false, _) => {
                    "the step's optimum is not attained (a strict atom), its value approaches it"
                }
            });
        }
        if self
            .best_bound
            .as_ref()
            .is_none_or(|(b, _)| &bound - b > tol || b - &bound > tol)
        {
            self.best_bound = Some((bound.clone(), it.index));
        }
        it.bound = Some(bound.clone());
        it.margin = Some(margin.clone());
        self.out.last_plan = Some(plan.clone());
        // The first step's bound, while it is quick to prove: a run its time limit
        // stops still states a proven bound (a rebuild of the backend, so only when
        // building it takes less than half the proof's budget).
        if self.out.history.is_empty() {
            let claimed = (&bound, &margin);
            prove_first(
                &self.synth,
                &mut self.out,
                claimed,
                self.deadline,
                self.built,
            );
        }
        // The best certified plan so far may already meet this iteration's bound, or
        // (margin first) its margin.
        self.close(cegis, &bound)?;
        self.margin_attained(&margin, &bound, it)?;
        Ok(Proposal {
            plan,
            margin,
            bound,
        })
    }

    /// Margin first: a stop once the best certified plan's worst case reaches the step's
    /// margin, the relaxation's largest. The margin optimum is then attained, and only
    /// the effort separates value and bound; more counterexamples could not raise the
    /// margin. The least-effort plan at that margin is tried, the margin bound proven
    /// ([`prove_gap`]), and the run stops at a gap.
    fn margin_attained(&mut self, margin: &Rat, bound: &Rat, it: &mut Iteration) -> Flow<()> {
        if !self.synth.mode().lexicographic {
            return Ok(());
        }
        let reached = self
            .out
            .best
            .as_ref()
            .and_then(|b| b.worst_case.as_ref())
            .is_some_and(|w| w.attained && &w.leader_robustness >= margin);
        if !reached {
            return Ok(());
        }
        self.polish(margin, it);
        if prove_gap(&self.synth, &mut self.out, bound, margin, self.deadline) == Proof::Refuted {
            self.approach(it);
        }
        Err(Stop::Gap)
    }

    /// A stop when the best certified plan meets `bound` ([`close`]).
    fn close(&mut self, cegis: &Cegis<'p>, bound: &Rat) -> Flow<()> {
        match close(
            &self.synth,
            &mut self.out,
            bound,
            &cegis.tolerance,
            self.deadline,
        ) {
            Some(stop) => Err(stop),
            None => Ok(()),
        }
    }

    /// The engine's own verification step, if it has one (the MILP's counterexample
    /// query): whether it claims the plan valid, or `None` when its counterexample was
    /// learnt (the plan, certified exactly, is still kept).
    fn engine_judgment(
        &mut self,
        cegis: &Cegis<'p>,
        proposal: &Proposal,
        it: &mut Iteration,
        t1: Instant,
    ) -> Flow<Option<bool>> {
        let plan = &proposal.plan;
        match self
            .synth
            .engine_check(plan, &proposal.margin, self.deadline)
        {
            EngineCheck::Exact => Ok(Some(false)),
            EngineCheck::Valid => Ok(Some(true)),
            EngineCheck::Unknown(why) => {
                it.verify_time = t1.elapsed();
                Err(triage(self.deadline, why))
            }
            EngineCheck::Counterexample(c) => {
                // The engine's step goes on, but its plan may still be certified
                // exactly (a worst case just below the synthesis margin): keep it.
                let opts = check_options(self.kind, self.deadline, self.states);
                if let Ok(r) = self.checker.check(plan, &opts) {
                    if r.verdict == wanted(self.kind) {
                        it.certified = r.worst_case.as_ref().map(|w| w.cost.clone());
                        keep_if_better(&mut self.out, r, it.index, self.start);
                    }
                }
                it.verify_time = t1.elapsed();
                let broke = cegis.classify(self.kind, plan, &c);
                self.add_counterexample(it, c, broke).map_err(|()| {
                    Stop::SolverUnknown("the engine's counterexample repeated a candidate".into())
                })?;
                Ok(None)
            }
        }
    }

    /// A floating-point plan may overshoot U_L's box by the solver's tolerance: recorded
    /// as a disagreement, repaired by clamping.
    fn repair(&mut self, plan: &mut Sequence, index: usize) {
        let set = &self.p.leader_set;
        if let Some(v) = dynamics::input_violation(set, plan) {
            self.out.disagreements.push((
                index,
                format!(
                    "the {} engine's plan of iteration {index} leaves U_L ({v}); clamped into its box",
                    self.synth.engine()
                ),
            ));
            *plan = clamp(set, plan);
            self.out.last_plan = Some(plan.clone());
        }
    }

    /// A certified plan: kept if best; a best response below the synthesis margin is the
    /// next counterexample. Without one, the relaxation is at its fixpoint
    /// ([`Run::at_fixpoint`]).
    fn on_certified(
        &mut self,
        cegis: &Cegis<'p>,
        proposal: &Proposal,
        r: CheckResult,
        claimed_valid: bool,
        it: &mut Iteration,
    ) -> Flow<Option<(Sequence, Broke)>> {
        let w = r.worst_case.clone();
        it.certified = w.as_ref().map(|w| w.cost.clone());
        keep_if_better(&mut self.out, r, it.index, self.start);
        let mut next = None;
        if let Some(w) = &w {
            // The worst best response, or (unattained infimum) the bracketing one, by
            // its own value.
            let own = if w.attained {
                Some(&w.leader_robustness)
            } else {
                w.upper.as_ref()
            };
            if let (Some(v), Some(resp)) = (own, &w.response) {
                if v < &proposal.margin && self.kind != Kind::Antagonistic {
                    next = Some((resp.clone(), Broke::CostBound));
                    if w.attained && cegis.eager_kkt {
                        let worst = (proposal.plan.clone(), resp.clone(), v.clone());
                        let most = Some(EAGER_KKT_ROWS);
                        self.kkt.add(&mut self.synth, &mut self.out, worst, most);
                    }
                }
            }
        }
        if claimed_valid && next.is_some() {
            let why = format!(
                "the {} engine found no response below margin {} for the plan of iteration {}; the exact worst case is {}",
                self.synth.engine(),
                crate::rational::format_rational(&proposal.margin),
                it.index,
                w.as_ref().map_or("-".into(), |w| crate::rational::format_rational(&w.leader_robustness))
            );
            self.out.disagreements.push((it.index, why));
            if !cegis.repair {
                // the plan stands, at its exact (lower) worst case
                return Err(Stop::Gap);
            }
        }
        if next.is_none() {
            self.at_fixpoint(cegis, proposal, it)?;
        }
        Ok(next)
    }

    /// No counterexample: the plan meets the bound (a stop), or the effort's
    /// approximation is refined at it, or nothing is left to tighten: the least-effort
    /// plan of the same cell is tried (kept only if its certified cost is lower), the
    /// bound is proven and the run stops at a gap.
    fn at_fixpoint(
        &mut self,
        cegis: &Cegis<'p>,
        proposal: &Proposal,
        it: &mut Iteration,
    ) -> Flow<()> {
        self.close(cegis, &proposal.bound)?;
        let mode = self.synth.mode();
        if mode.refinable {
            // Only the effort approximation separates bound and value: refine it.
            let cut = Fact::TangentCut(proposal.plan.clone());
            self.synth.add_fact(&cut);
            self.out.facts.push(cut);
            return Ok(());
        }
        if mode.lexicographic {
            self.polish(&proposal.margin, it);
        }
        let (bound, margin) = (&proposal.bound, &proposal.margin);
        if prove_gap(&self.synth, &mut self.out, bound, margin, self.deadline) == Proof::Refuted {
            self.approach(it);
        }
        Err(Stop::Gap)
    }

    /// The least-effort plan at `margin`, kept when its certified cost is lower.
    fn polish(&mut self, margin: &Rat, it: &mut Iteration) {
        if let Some(polished) = self.synth.polish(margin, self.deadline) {
            self.keep_if_cheaper(polished, it);
        }
    }

    /// After the step's bound was refuted at a stop: a plan nearer the step's open limit
    /// ([`Backend::approach`]), kept when its certified cost is lower.
    fn approach(&mut self, it: &mut Iteration) {
        if let Some(nearer) = self.synth.approach(self.deadline) {
            self.keep_if_cheaper(nearer, it);
        }
    }

    /// `plan`, certified exactly, as the best plan when its cost is lower.
    fn keep_if_cheaper(&mut self, plan: Sequence, it: &mut Iteration) {
        let opts = check_options(self.kind, self.deadline, self.states);
        let Ok(r2) = self.checker.check(&plan, &opts) else {
            return;
        };
        let c2 = (r2.verdict == wanted(self.kind))
            .then(|| r2.worst_case.as_ref().map(|w| w.cost.clone()))
            .flatten();
        let cur = self
            .out
            .best
            .as_ref()
            .and_then(|b| b.worst_case.as_ref())
            .map(|w| w.cost.clone());
        if let (Some(c2), Some(cur)) = (c2, cur) {
            if c2 < cur {
                it.certified = Some(c2);
                self.out.best = Some(r2);
                self.out.best_iteration = Some(it.index);
            }
        }
    }

    /// A refuted plan: a disagreement when the engine claimed it valid (a stop without
    /// `--repair`), and the counterexample to learn.
    fn on_refuted(
        &mut self,
        cegis: &Cegis<'p>,
        plan: &Sequence,
        r: &CheckResult,
        claimed_valid: bool,
        index: usize,
    ) -> Flow<(Sequence, Broke)> {
        if claimed_valid {
            let why = format!(
                "the {} engine accepted the plan of iteration {index}; the exact checker refutes it: {}",
                self.synth.engine(),
                r.reason
            );
            self.out.disagreements.push((index, why.clone()));
            if !cegis.repair {
                return Err(Stop::Refuted(why));
            }
        }
        let next = match self.kind {
            Kind::Antagonistic => {
                let left = Deadline(self.deadline).left();
                let strongest = self.checker.strongest_success(plan, left).ok().flatten();
                strongest
                    .or_else(|| r.witness.clone())
                    .map(|w| (w, Broke::FollowerMustFail))
            }
            _ => r.counterexample.clone().map(|c| (c, Broke::LeaderSpec)),
        };
        next.ok_or_else(|| {
            Stop::SolverUnknown(format!(
                "the plan was refuted without a counterexample: {}",
                r.reason
            ))
        })
    }

    /// Once, when the relaxation's first plan is not the answer: a restriction's plan
    /// (sufficient, not a bound), judged exactly. Out of its budget, it is tried again
    /// with twice the budget on each later iteration that has a certified plan (anytime:
    /// a first certified plan before the costly improvement, and the iterations go on
    /// between the tries).
    fn robust_step(
        &mut self,
        cegis: &Cegis<'p>,
        proposal: &Proposal,
        has_next: bool,
        it: &mut Iteration,
    ) -> Flow<()> {
        let attempt = match &self.restricted {
            RobustStep::Pending if cegis.robust_step && has_next => Some((
                (proposal.plan.clone(), proposal.margin.clone()),
                Attempt::First {
                    local: cegis.local_search,
                },
            )),
            RobustStep::Deferred(seed, next) if self.out.best.is_some() => {
                Some((seed.clone(), Attempt::Full(*next)))
            }
            _ => None,
        };
        let Some((seed, attempt)) = attempt else {
            return Ok(());
        };
        let t = Instant::now();
        let mut attempt = Some(attempt);
        while let Some(a) = attempt.take() {
            let result = self
                .synth
                .restricted(std::slice::from_ref(&seed), self.deadline, a);
            self.restricted = match &result {
                Restricted::OutOfBudget(used) => RobustStep::after(seed.clone(), *used),
                _ => RobustStep::Done,
            };
            if let Restricted::Plan(rp, then) = result {
                self.judge_restricted(&rp, then == Then::Done, it);
                // the local search's plan is kept (and counted) before the full
                // optimization runs
                match then {
                    Then::Done => {}
                    Then::Full(b) => attempt = Some(Attempt::Full(b)),
                    Then::Later(used) => self.restricted = RobustStep::after(seed.clone(), used),
                }
            }
        }
        it.synth_time += t.elapsed();
        self.close(cegis, &proposal.bound)
    }

    /// The robust step's plan, checked exactly and kept if best. The local search's plan
    /// (`!in_loop_context`) is checked in a context of its own like the search
    /// (`Synth::isolated`): the loop's context, and so the full optimization after it,
    /// stay as they were.
    fn judge_restricted(&mut self, plan: &Sequence, in_loop_context: bool, it: &mut Iteration) {
        let opts = check_options(self.kind, self.deadline, self.states);
        let checked = if in_loop_context {
            self.checker.check(plan, &opts)
        } else {
            let p = self.p;
            z3::with_z3_config(&z3::Config::new(), || {
                crate::interrupt::watching(|| Checker::new(p).check(plan, &opts))
            })
        };
        let Ok(r) = checked else {
            return;
        };
        if r.verdict == wanted(self.kind) {
            if let Some(w) = &r.worst_case {
                if it.robust.as_ref().is_none_or(|b| &w.cost < b) {
                    it.robust = Some(w.cost.clone());
                }
            }
            keep_if_better(&mut self.out, r, it.index, self.start);
        }
    }

    /// What the relaxation learns from the counterexample `c` to `plan`: its moving
    /// version (tracking), its empty path (antagonistic), and `c` itself.
    fn learn(
        &mut self,
        plan: &Sequence,
        c: Sequence,
        broke: Broke,
        it: &mut Iteration,
    ) -> Flow<()> {
        let p = self.p;
        if let Some(paths) = self.paths.as_ref().filter(|_| self.synth.mode().tracks) {
            if let Some(tr) = robust::tracking(p, &self.maps, paths, plan, &c) {
                let moving = moving_fact(&tr);
                self.synth.add_fact(&moving);
                self.out.facts.push(moving);
            }
        }
        // an antagonistic counterexample stands for its whole path: no follower
        // sequence may meet it (DECISIONS "The antagonistic loop's paths")
        let path = (broke == Broke::FollowerMustFail && self.synth.mode().paths)
            .then(|| dynamics::simulate(p, plan, &c).ok())
            .flatten()
            .and_then(|traj| relax::followed_path(p, &traj));
        if let Some(rows) = path {
            self.learn_path(plan, &c, rows);
        }
        // Cannot fail for an exact synthesis step; never loop on it.
        self.add_counterexample(it, c, broke)
            .map_err(|()| Stop::SolverUnknown("a counterexample repeated".into()))
    }

    /// The fact of an antagonistic counterexample's path: its exact projection (an empty
    /// path), or, for a path past the projection's size and once a projection of the run
    /// has run past its budget, the path's cell around `c` (a response map; DECISIONS
    /// "The antagonistic loop's paths").
    fn learn_path(&mut self, plan: &Sequence, c: &Sequence, rows: Vec<relax::Row>) {
        if !self.projection_over_budget {
            let f = Fact::EmptyPath(rows.clone());
            if self.out.facts.contains(&f) {
                return;
            }
            if self.synth.add_fact(&f) {
                self.out.facts.push(f);
                return;
            }
            self.projection_over_budget = true;
        }
        self.learn_cell(plan, c, rows);
    }

    /// The response map of `c` along `rows`, within the projection's budget.
    fn learn_cell(&mut self, plan: &Sequence, c: &Sequence, rows: Vec<relax::Row>) {
        let p = self.p;
        let budget = Instant::now() + super::facts::PROJECTION_LIMIT;
        let until = Some(self.deadline.map_or(budget, |d| d.min(budget)));
        if let Some(map) = relax::response_map(p, &self.maps, plan, c, &rows, until) {
            let f = Fact::Response(map);
            if self.synth.add_fact(&f) {
                self.out.facts.push(f);
            }
        }
    }

    /// Adds a counterexample to the candidates and the records; `Err` (nothing added)
    /// when it repeats a candidate.
    fn add_counterexample(
        &mut self,
        it: &mut Iteration,
        c: Sequence,
        broke: Broke,
    ) -> Result<(), ()> {
        let added = add_counterexample(
            &mut self.synth,
            &mut self.candidates,
            &mut self.out,
            it,
            c,
            broke,
        );
        added.then_some(()).ok_or(())
    }

    /// The outcome: a run that stalls on its last allowed iteration says so (and proves
    /// its bound; no iteration is left for an end-game).
    fn finish(mut self, cegis: &Cegis<'p>) -> (Outcome, B) {
        if self.out.stop == Stop::IterationLimit {
            let last = cegis.iter_limit + 1;
            let room = (&mut self.kkt, false);
            let best = &self.best_bound;
            cegis.stalled(
                &mut self.synth,
                &mut self.out,
                last,
                best,
                room,
                self.deadline,
            );
        }
        self.out.candidates = self.candidates;
        self.out.elapsed = self.start.elapsed();
        (self.out, self.synth)
    }
}
