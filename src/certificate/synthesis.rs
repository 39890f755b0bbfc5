//! The certificate of a synthesis run ([`from_run`]), whichever engine ran it: the
//! returned plan's check, the claims over every asked kind, each kind's proof, and the
//! engine's own record (the loop's counterexamples and history, the bisection's queries,
//! the MILP's solves).

use super::*;
use crate::cegis::Outcome;
use crate::game::{Kind, Verdict};
use crate::qe::QeOutcome;
use crate::synth::{EngineRun, KindRun, Solution, Stop, SynthRun};

/// The certificate of a synthesis run: the cheapest certified plan (under `auto`, over
/// both kinds), the claims over every kind asked for, each kind's proof, and the MILP
/// engine's record when it ran ([`milp_record`]).
pub fn from_run(p: &Problem, run: &SynthRun) -> Certificate {
    let all = &run.kinds;
    let follower = if all.iter().any(|k| k.kind() == Kind::Adversarial) {
        FollowerModel::Adversarial
    } else {
        FollowerModel::Rational
    };
    let engine = all.first().map_or(EngineName::Cegis, KindRun::engine);
    // a loop counts its iterations; the exists-forall engine its queries
    let steps: usize = all.iter().map(steps).sum();
    let mut cert = match run.chosen() {
        Some(k) => {
            let r = k.best().expect("chosen runs have a certified plan");
            let mut c = from_check(p, r, follower, engine, steps);
            c.certified = Some(true);
            let bounds: Vec<KindBound> = all.iter().map(|k| k.bound(p).0).collect();
            let (bound, optimal) = combined_claims(&bounds, k.cost());
            c.optimal = Some(optimal);
            c.cost_bound = bound.as_ref().map(format_rational);
            let margins: Vec<(KindBound, Option<Rat>)> = all
                .iter()
                .map(|k| (k.bound(p).0, k.margin_bound(p)))
                .collect();
            let robustness = r.worst_case.as_ref().map(|w| &w.leader_robustness);
            let (margin, margin_optimal) = combined_margin(&margins, robustness);
            if let Some(m) = margin {
                c.margin_bound = Some(format_rational(&m));
                c.margin_optimal = Some(margin_optimal);
            }
            if let Some(o) = k.qe_outcome() {
                c.margin_bracket = o.lo.as_ref().map(|lo| Bracket {
                    lo: format_rational(lo),
                    hi: o.hi.as_ref().map(format_rational),
                });
            }
            c
        }
        None => uncertified(p, run, follower, engine, steps),
    };
    cert.solution = Some(match run.options.solution {
        // plain synthesis: `auto` ran the one kind that can have plans
        Solution::Auto if p.is_plain() => "plain".to_string(),
        Solution::Auto => "auto".to_string(),
        _ => all
            .iter()
            .map(|k| k.kind().as_str())
            .collect::<Vec<_>>()
            .join(","),
    });
    cert.proofs = all.iter().filter_map(|k| proof(p, k)).collect();
    cert.stats.elapsed_ms = run.elapsed.as_millis() as u64;
    if all.iter().all(|k| k.loop_outcome().is_some()) {
        loop_record(&mut cert, run);
    } else {
        cert.bisection = all
            .iter()
            .filter_map(KindRun::qe_outcome)
            .flat_map(bisection)
            .collect();
    }
    cert.milp = milp_record(&cert, run);
    cert
}

/// The steps a kind's run took: the loop's iterations, the bisection's queries.
fn steps(k: &KindRun) -> usize {
    match &k.0 {
        EngineRun::Loop(o, _) => o.history.len(),
        EngineRun::Qe(o) => o.queries.len(),
    }
}

/// The certificate when no plan is certified: "no plan" when every kind proved it
/// (each kind's claim), else `unknown` with the last plan synthesized, uncertified.
fn uncertified(
    p: &Problem,
    run: &SynthRun,
    follower: FollowerModel,
    engine: EngineName,
    steps: usize,
) -> Certificate {
    let all = &run.kinds;
    let nothing = CheckResult {
        verdict: Verdict::Unknown,
        reason: String::new(),
        leader: Vec::new(),
        witness: None,
        counterexample: None,
        worst_case: None,
        claims: Vec::new(),
        stop: None,
        // (the exists-forall engine has always counted its queries here too)
        queries: if all.iter().any(|k| k.qe_outcome().is_some()) {
            steps
        } else {
            0
        },
        elapsed: std::time::Duration::ZERO,
    };
    let mut c = from_check(p, &nothing, follower, engine, steps);
    c.certified = Some(false);
    let kinds: Vec<&str> = all.iter().map(|k| k.kind().as_str()).collect();
    let last = all
        .iter()
        .rev()
        .find_map(|k| k.loop_outcome().and_then(|o| o.last_plan.clone()));
    c.leader_plan = None;
    if run.no_plan() {
        c.verdict = CertVerdict::NoPlan;
        let why = match all.first().map(|k| &k.0) {
            Some(EngineRun::Qe(_)) => "the exists-forall formula is unsatisfiable",
            _ => "each synthesis relaxation is infeasible",
        };
        c.reason = format!("no {} plan exists: {why}", kinds.join(" or "));
        c.claims = all.iter().map(no_plan_claim).collect();
    } else {
        c.verdict = CertVerdict::Unknown;
        let stops: Vec<String> = all
            .iter()
            .map(|k| format!("{}: {}", k.kind().as_str(), k.stop().text()))
            .collect();
        c.reason = format!("no plan was certified ({})", stops.join(", "));
        if let Some(plan) = &last {
            c.reason
                .push_str("; the last plan synthesized is uncertified");
            c.leader_plan = Some(seq_out(plan));
        }
    }
    c.plays = plays(p, &c);
    c
}

/// A kind's "no plan" claim: the relaxation's infeasibility (a loop), or the
/// exists-forall formula's unsat, cross-checked (`qe`).
fn no_plan_claim(k: &KindRun) -> ClaimOut {
    let kind = k.kind().as_str();
    let Some(o) = k.qe_outcome() else {
        return ClaimOut {
            claim: format!("no-{kind}-plan"),
            statement: format!(
                "no {kind} plan exists: the synthesis relaxation over the recorded candidate follower sequences is infeasible"
            ),
            value: None,
            method: "z3-unsat".into(),
            holds: true,
            detail: None,
            follower: None,
            confirmed_by: Vec::new(),
        };
    };
    // qe::cross_check: every route's answer; confirmed only by cvc5
    let (routes, confirmed_by) = o.cross_check.as_ref().map_or_else(
        || ("not cross-checked".to_string(), Vec::new()),
        |cc| (cc.summary(), cc.confirmed_by()),
    );
    ClaimOut {
        claim: format!("no-{kind}-plan-quantified"),
        statement: format!(
            "no {kind} plan exists: the exists-forall formula (without margin) is unsatisfiable ({routes}){}",
            if confirmed_by.is_empty() {
                "; UNCONFIRMED: no second solver answered unsat"
            } else {
                ""
            }
        ),
        value: None,
        method: "z3-unsat".into(),
        holds: true,
        detail: None,
        follower: None,
        confirmed_by,
    }
}

/// A kind's proof, when it proved something: "no plan", or its bound with the facts
/// (a loop) or the unsat margin query (`qe`) that prove it.
fn proof(p: &Problem, k: &KindRun) -> Option<ProofOut> {
    let (bound, query) = k.bound(p);
    let quantified = k.qe_outcome().is_some();
    let (claim, bound) = match (bound, quantified) {
        (KindBound::Open, _) => return None,
        (KindBound::NoPlan, false) => ("no-plan", None),
        (KindBound::NoPlan, true) => ("no-plan-quantified", None),
        (KindBound::AtLeast(b), false) => ("cost-at-least", Some(format_rational(&b))),
        (KindBound::AtLeast(b), true) => ("margin-at-most-quantified", Some(format_rational(&b))),
    };
    Some(ProofOut {
        kind: k.kind(),
        claim: claim.into(),
        bound,
        margin: query.map(|(m, strict)| margin_text(&m, strict)),
        // a bound's own facts (one proven early holds over the first ones); "no plan"
        // over them all
        facts: k.loop_outcome().map_or_else(Vec::new, |o| {
            let used = if claim == "no-plan" {
                o.facts.len()
            } else {
                o.proven_facts
            };
            o.facts[..used].iter().map(fact_out).collect()
        }),
    })
}

/// A margin query as written: `>=m`, or `>m` when strict.
fn margin_text(m: &Rat, strict: bool) -> String {
    format!("{}{}", if strict { ">" } else { ">=" }, format_rational(m))
}

/// The bisection's queries of a `qe` run.
fn bisection(o: &QeOutcome) -> impl Iterator<Item = BisectionOut> + '_ {
    o.queries.iter().map(move |q| BisectionOut {
        kind: o.kind,
        margin: q.margin.as_ref().map(|m| margin_text(m, q.strict)),
        answer: q.answer.clone(),
        certified: q.certified.as_ref().map(format_rational),
        solver: q.raced.as_ref().and_then(|r| r.solver.clone()),
        portfolio: q.raced.as_ref().map(|r| r.answers.clone()),
    })
}

/// The loop's own record: every counterexample (after the initial samples), the
/// iterations, the time to the first certified plan, and (under `auto`) each kind's
/// alternative.
fn loop_record(cert: &mut Certificate, run: &SynthRun) {
    let all: Vec<&Outcome> = run.kinds.iter().filter_map(KindRun::loop_outcome).collect();
    let mut counterexamples: Vec<CounterexampleOut> = run
        .samples
        .iter()
        .map(|s| CounterexampleOut {
            iteration: 0,
            follower: seq_out(s),
            broke: Origin::InitialSample,
        })
        .collect();
    for o in &all {
        for (i, c, b) in &o.counterexamples {
            counterexamples.push(CounterexampleOut {
                iteration: *i,
                follower: seq_out(c),
                broke: Origin::Found(o.kind, *b),
            });
        }
    }
    cert.counterexamples = counterexamples;
    cert.history = history(&all);
    cert.stats.iterations = all.iter().map(|o| o.history.len()).sum();
    // the kinds ran in this order, each from the end of the one before (a resumed kind's
    // end: where its share stopped it; its later times come after every other kind's)
    let mut offset = std::time::Duration::ZERO;
    let mut first: Option<std::time::Duration> = None;
    for o in &all {
        if let Some(f) = o.first_certified {
            let wall = match o.suspended {
                Some((at, waited)) if f > at => offset + f + waited,
                _ => offset + f,
            };
            first = Some(first.map_or(wall, |b| b.min(wall)));
        }
        offset += o.suspended.map_or(o.elapsed, |(at, _)| at);
    }
    cert.stats.first_certified_ms = first.map(|d| d.as_millis() as u64);
    if run.options.solution == Solution::Auto && all.len() == 2 {
        cert.alternatives = Some(Alternatives {
            cooperative: alternative(all[0]),
            antagonistic: alternative(all[1]),
        });
    }
}

fn alternative(o: &Outcome) -> Alternative {
    Alternative {
        verdict: match (&o.best, &o.stop) {
            (Some(_), _) => o.kind.into(),
            (None, Stop::NoPlan) => CertVerdict::NoPlan,
            (None, _) => CertVerdict::Unknown,
        },
        worst_case: o
            .best
            .as_ref()
            .and_then(|b| b.worst_case.as_ref())
            .map(worst_out),
        optimal: o.optimal(),
        cost_bound: o.proven_bound.as_ref().map(format_rational),
        iterations: o.history.len(),
        stop: o.stop.text(),
    }
}

fn history(outcomes: &[&Outcome]) -> Vec<IterationOut> {
    outcomes
        .iter()
        .flat_map(|o| {
            o.history.iter().map(|it| IterationOut {
                kind: o.kind,
                iteration: it.index,
                candidates: it.candidates,
                margin: it.margin.as_ref().map(format_rational),
                bound: it.bound.as_ref().map(format_rational),
                certified: it.certified.as_ref().map(format_rational),
                broke: it.counterexample.as_ref().map(|(_, b)| *b),
                robust: it.robust.as_ref().map(format_rational),
            })
        })
        .collect()
}

/// The `milp` record of a synthesis certificate, when the MILP engine ran: its
/// settings, the MILPs each kind solved, and every disagreement with the exact checks.
pub fn milp_record(cert: &Certificate, run: &SynthRun) -> Option<MilpOut> {
    let opts = run.milp()?;
    let runs: Vec<(&Outcome, &[crate::milp::Solve])> = run
        .kinds
        .iter()
        .filter_map(|k| match &k.0 {
            EngineRun::Loop(o, s) => Some((o, s.as_slice())),
            EngineRun::Qe(_) => None,
        })
        .collect();
    let chosen = cert.solution_kind();
    let claimed = runs
        .iter()
        .find(|(o, _)| Some(o.kind) == chosen)
        .and_then(|(o, solves)| {
            // the synthesis step of the iteration whose plan is returned
            let index = o.best_iteration?;
            let synth: Vec<&crate::milp::Solve> =
                solves.iter().filter(|s| s.step == "synthesis").collect();
            index
                .checked_sub(1)
                .and_then(|i| synth.get(i))
                .and_then(|s| s.objective)
        });
    Some(MilpOut {
        big_m: opts
            .big_m
            .as_ref()
            .map_or("per-row".to_string(), format_rational),
        epsilon: format_rational(&opts.epsilon),
        feasibility_tolerance: format!("{:e}", opts.feasibility_tolerance),
        mip_rel_gap: format!("{:e}", opts.mip_rel_gap),
        repair: run.repair(),
        solves: runs.iter().map(|(_, s)| s.len()).sum(),
        max_binaries: runs
            .iter()
            .flat_map(|(_, s)| s.iter().map(|x| x.binaries))
            .max()
            .unwrap_or(0),
        claimed_cost: claimed.map(|c| format!("{c}")),
        exact_verdict: match cert.certified {
            Some(true) => format!("certified {}", cert.verdict),
            _ => cert.verdict.to_string(),
        },
        disagreements: runs
            .iter()
            .flat_map(|(o, _)| {
                o.disagreements.iter().map(|(i, w)| DisagreementOut {
                    kind: o.kind,
                    iteration: *i,
                    what: w.clone(),
                })
            })
            .collect(),
    })
}

/// The `least_violating` section from a least-violating run: the raised problem's
/// certificate and its figures in the original problem's terms ([`lowered`]).
pub fn least_violating_out(p: &Problem, lv: &crate::synth::LeastViolating) -> LeastViolatingOut {
    lowered(p, &lv.shift, from_run(&lv.problem, &lv.run))
}

/// The section for the raised problem's certificate `inner` (raised by `shift`): its
/// plan, and its worst case and cost bound with the shift taken back (robustness `− c`,
/// cost `+ w_r·c`, where `w_r` is `p`'s robustness weight). `verify` recomputes it from
/// the carried certificate and compares.
pub fn lowered(p: &Problem, shift: &Rat, inner: Certificate) -> LeastViolatingOut {
    let wr = &p.cost.robustness_weight;
    let down = |s: &str| rat_in(s).map(|v| format_rational(&(v - shift)));
    let up = |s: &str| rat_in(s).map(|v| format_rational(&(v + wr * shift)));
    let worst_case = inner.worst_case.as_ref().map(|w| WorstCaseOut {
        cost: up(&w.cost).unwrap_or_default(),
        leader_robustness: down(&w.leader_robustness).unwrap_or_default(),
        effort: w.effort.clone(),
        attained: w.attained,
        response: w.response.clone(),
        upper: w.upper.as_deref().and_then(down),
    });
    LeastViolatingOut {
        shift: format_rational(shift),
        verdict: inner.verdict,
        leader_plan: inner.leader_plan.clone(),
        worst_case,
        cost_bound: inner.cost_bound.as_deref().and_then(up),
        optimal: inner.optimal,
        certificate: inner,
    }
}
