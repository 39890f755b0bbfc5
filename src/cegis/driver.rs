//! What the CEGIS loop ([`Cegis::drive`], `run.rs`) needs to record, stop and prove: the
//! closing proof, the gap's proof, the stall and its end-game, the exact checker's
//! options, the records of certified plans and counterexamples.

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
    if &bc - bound > synth.tolerance(tolerance) || contradicted(out, bound, None) {
        return None;
    }
    match synth.prove(Claim::CostAtLeast(bound), deadline) {
        // certified, but the bound is only the engine's claim
        Proof::Unsupported => Some(Stop::Gap),
        Proof::Proven => {
            out.prove_bound(bound, None);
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
///
/// When that bound is refuted (the step's model stops short of an open infimum or
/// supremum, a strict atom's), the step's limit ([`Backend::limit`]) is tried instead.
/// Returns the answer for the step's own bound: the limit is read (and the loop looks
/// for a plan nearer it) only after a refutation, since reading it builds terms in Z3's
/// context, and they changed the next kind's search (multi-agent under `auto`).
pub(super) fn prove_gap<B: Backend>(
    synth: &B,
    out: &mut Outcome,
    bound: &Rat,
    margin: &Rat,
    deadline: Option<Instant>,
) -> Proof {
    let prove = |c: Claim<'_>| synth.prove(c, deadline);
    let own = claim(out, synth.mode(), bound, margin, prove);
    if own == Proof::Refuted {
        if let Some(l) = synth.limit() {
            claim(out, synth.mode(), &l.bound, &l.margin, prove);
        }
    }
    own
}

/// The first synthesis step's bound, proven at once by [`Backend::prove_isolated`] within
/// [`FIRST_PROOF_LIMIT`] (and a twentieth of the time left): the relaxation then holds
/// the initial candidates alone, and its bound is often quick to prove (the regions'
/// reach: the margin 1 at horizons 50 and 100 of case 1 in 14–180 ms), where the last
/// step's may not be proven before the limit. A run that stops without a proof of its
/// own, at its time limit, still states a proven bound and the gap. The budget covers
/// the backend's rebuild (which cannot be interrupted): `Unknown` without a try when
/// building it took `built`, more than half the budget.
pub(super) fn prove_first<B: Backend>(
    synth: &B,
    out: &mut Outcome,
    (bound, margin): (&Rat, &Rat),
    deadline: Option<Instant>,
    built: Duration,
) -> Proof {
    let now = Instant::now();
    let share = Deadline(deadline)
        .left()
        .map_or(FIRST_PROOF_LIMIT, |left| (left / 20).min(FIRST_PROOF_LIMIT));
    if built * 2 > share {
        return Proof::Unknown;
    }
    let until = Some(now + share);
    let facts = out.facts.clone();
    claim(out, synth.mode(), bound, margin, |c| {
        synth.prove_isolated(c, &facts, until)
    })
}

/// The budget of [`prove_first`]'s proof.
pub(super) const FIRST_PROOF_LIMIT: Duration = Duration::from_secs(1);

/// A step's bound claimed when `prove` proves it: the margin (lexicographic steps: with
/// `bound = −w_r·margin` and effort ≥ 0, `r ≤ margin` suffices) or the cost. `Refuted`
/// without a query when the best certified plan contradicts it (a plan nearer an open
/// limit than the step's own does).
fn claim(
    out: &mut Outcome,
    mode: Mode,
    bound: &Rat,
    margin: &Rat,
    prove: impl Fn(Claim<'_>) -> Proof,
) -> Proof {
    let lexicographic = mode.lexicographic;
    if contradicted(out, bound, lexicographic.then_some(margin)) {
        return Proof::Refuted;
    }
    let claim = if lexicographic {
        Claim::MarginAtMost(margin)
    } else {
        Claim::CostAtLeast(bound)
    };
    let proven = prove(claim);
    if proven == Proof::Proven {
        out.prove_bound(bound, lexicographic.then_some(margin));
    }
    proven
}

/// Whether the best certified plan contradicts a step's bound: it costs less than
/// `bound`, or (a margin claim) its worst case exceeds `margin`. A relaxation's bound
/// never does, so such a bound is a solver's error, and nothing is claimed of it (the
/// system's Z3 4.8.12 reported a combined step's optimum 1.000002 on multi-agent's
/// antagonistic relaxation, a plan of cost −0.999998 certified in it: DECISIONS
/// "A step's attained optimum is not a proof").
pub(super) fn contradicted(out: &Outcome, bound: &Rat, margin: Option<&Rat>) -> bool {
    out.best
        .as_ref()
        .and_then(|b| b.worst_case.as_ref())
        .is_some_and(|w| &w.cost < bound || margin.is_some_and(|m| &w.leader_robustness > m))
}

/// Whether an `unknown` answer is the deadline's ([`Deadline::near`]).
pub(super) fn expired(deadline: Option<Instant>) -> bool {
    Deadline(deadline).near()
}

/// The exact checker's options inside the loop, its states encoded as `states`.
pub(super) fn check_options(
    kind: Kind,
    deadline: Option<Instant>,
    states: crate::encode::StateEncoding,
) -> CheckOptions {
    CheckOptions {
        follower: if kind == Kind::Adversarial {
            FollowerModel::Adversarial
        } else {
            FollowerModel::Rational
        },
        timeout: crate::deadline::Deadline(deadline).left(),
        emit_smt2: None,
        states,
        diagnose: false,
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
    let fact = Fact::Candidate(c.clone());
    synth.add_fact(&fact);
    candidates.push(c.clone());
    out.facts.push(fact);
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

/// A fact's place in a rebuild's replay ([`Cegis::drive`]).
pub(super) fn replay_group(f: &Fact) -> u8 {
    match f {
        Fact::Candidate(_) => 0,
        Fact::TangentCut(_) => 1,
        Fact::Moving { .. } => 2,
        Fact::Kkt { .. } => 3,
        Fact::EmptyPath(_) | Fact::Response(_) => 4,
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

/// A moving counterexample as a relaxation fact.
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
/// The KKT candidates a run added, with the worst responses they were chosen from
/// (re-chosen after a `--no-incremental` rebuild), and whether the stall's end-game has
/// begun.
#[derive(Default)]
pub(super) struct KktLog {
    pub(super) endgame: bool,
    pub(super) added: Vec<Worst>,
}

impl KktLog {
    /// The KKT candidate of a worst response ([`Synth::add_kkt`]), recorded as a fact:
    /// whether one was added (none for a path and atom already taken).
    pub(super) fn add<B: Backend>(
        &mut self,
        synth: &mut B,
        out: &mut Outcome,
        w: Worst,
        max_rows: Option<usize>,
    ) -> bool {
        let Some(fact) = synth.add_kkt(&w.0, &w.1, &w.2, max_rows) else {
            return false;
        };
        out.facts.push(fact);
        self.added.push(w);
        true
    }
}

impl<'p> Cegis<'p> {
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
        (kkt, room): (&mut KktLog, bool),
        deadline: Option<Instant>,
    ) -> bool {
        let (Some(k), Some(last), Some((_, at))) =
            (self.patience, out.best_iteration, best_bound.as_ref())
        else {
            return false;
        };
        // `last` and `at` are earlier iterations than `index`
        if !kkt.endgame && index - last.max(*at) <= k {
            return false;
        }
        if !kkt.endgame && room {
            // The end-game: the KKT candidate of the best plan's worst response, then one
            // more iteration (its bound is the one proven below).
            kkt.endgame = true;
            let worst = out.best.as_ref().and_then(|b| {
                let w = b.worst_case.as_ref().filter(|w| w.attained)?;
                Some((
                    b.leader.clone(),
                    w.response.clone()?,
                    w.leader_robustness.clone(),
                ))
            });
            if let Some((plan, response, rho)) = worst {
                if kkt.add(synth, out, (plan, response, rho), None) {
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
