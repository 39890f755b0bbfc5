//! The CEGIS loop: [`Cegis::drive`], the one loop over any synthesis backend, and what
//! it needs to record, stop and prove.

use super::*;

/// When the best certified plan so far meets `bound` within the engine's tolerance:
/// prove the bound (the relaxation cannot do strictly better) and say how the run
/// stops; `None` when the plan is not there yet or the relaxation does better.
pub(super) fn close<B: Backend>(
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
pub(super) fn prove_gap<B: Backend>(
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
pub(super) fn expired(deadline: Option<Instant>) -> bool {
    Deadline(deadline).near()
}

/// The exact checker's options inside the loop.
pub(super) fn check_options(kind: Kind, deadline: Option<Instant>) -> CheckOptions {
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
pub(super) fn wanted(kind: Kind) -> Verdict {
    match kind {
        Kind::Cooperative => Verdict::Cooperative,
        Kind::Antagonistic => Verdict::Antagonistic,
        Kind::Adversarial => Verdict::Adversarial,
    }
}

/// Keeps a certified check as the best plan when its certified cost is lower.
pub(super) fn keep_if_better(out: &mut Outcome, r: CheckResult, index: usize, start: Instant) {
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
pub(super) fn add_counterexample<B: Backend>(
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
/// A fact's place in a rebuild's replay ([`Cegis::drive`]).
fn replay_group(f: &Fact) -> u8 {
    match f {
        Fact::Candidate(_) => 0,
        Fact::TangentCut(_) => 1,
        Fact::Moving { .. } => 2,
        Fact::Kkt { .. } => 3,
        Fact::EmptyPath(_) => 4,
    }
}

/// The moving counterexample a [`Fact::Moving`] records ([`moving_fact`]'s inverse).
pub(super) fn tracking_of(f: &Fact) -> Option<robust::Tracking> {
    let Fact::Moving { base, rows, pivots } = f else {
        return None;
    };
    Some(robust::Tracking {
        base: base.clone(),
        rows: rows
            .iter()
            .map(|(r, n)| {
                (
                    robust::Row {
                        mu: r.mu.clone(),
                        t: r.t,
                    },
                    n.clone(),
                )
            })
            .collect(),
        pivots: pivots.clone(),
    })
}

pub(super) fn moving_fact(tr: &robust::Tracking) -> Fact {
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
impl<'p> Cegis<'p> {
    /// The one CEGIS loop, over any synthesis backend (the MILP's: `milp/backend.rs`).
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
        // The robust step: not yet tried, or (out of its budget) waiting for a
        // certified plan, with the seed it was tried at.
        let mut restricted = RobustStep::Pending;
        let paths = (self.tracking && kind == Kind::Cooperative).then(|| robust::Paths::new(p));
        let maps = crate::dynamics::AffineMaps::new(p);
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
                    // the one list of facts, replayed by the same code that added them, in
                    // the order a rebuild has always asserted them: the candidates, the
                    // effort's cuts, the moving candidates, the KKT candidate (re-chosen
                    // from its worst response, as when it was added), the empty paths
                    for group in 0..5 {
                        if group == 3 {
                            if let Some(Some((plan, response, rho))) = &endgame {
                                synth.add_kkt(plan, response, rho);
                            }
                            continue;
                        }
                        for f in out.facts.iter().filter(|f| replay_group(f) == group) {
                            synth.add_fact(f);
                        }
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
    pub(super) fn stalled<B: Backend>(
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
    pub(super) fn classify(&self, kind: Kind, plan: &Sequence, c: &Sequence) -> Broke {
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

    pub(super) fn report(&mut self, kind: Kind, it: &Iteration) {
        if let Some(f) = &mut self.progress {
            f(kind, it);
        }
    }
}
