//! The exact checker: the questions of the semantics in order, each answer backed by an
//! exact replay or a Z3 UNSAT (the worst case is [`super::worst_case`]'s).

use std::time::{Duration, Instant};

use z3::ast::Bool;

use super::claims::{Claim, ClaimKind};
use super::session::{Answer, Session};
use super::{
    cost, effort, CheckError, CheckOptions, CheckResult, FollowerModel, StopReason, Verdict,
    WorstCase,
};
use crate::dynamics::{self, Sequence};
use crate::encode::{Encoder, Inputs, Lin, Margin, Play, StateEncoding};
use crate::problem::Problem;
use crate::rational::Rat;
use crate::stl::{self, Core, Ext, Nnf};
use num_traits::One;

/// The exact checker for one problem (reusable across plans).
#[derive(Debug)]
pub struct Checker<'p> {
    pub(super) p: &'p Problem,
    /// `nnf(¬φL)`: its margin form gives "leader robustness ≤ r".
    pub(super) leader_neg: Nnf,
}

/// One check's encoding: the follower's free inputs, their play with the plan, the
/// facts every query shares, and the session.
pub(super) struct Ctx<'e, 'p> {
    pub(super) enc: Encoder<'p>,
    pub(super) uf: Inputs,
    pub(super) play: Play,
    pub(super) base: Vec<Bool>,
    pub(super) session: &'e mut Session,
}

/// What [`Checker::successes`] builds: the query of a plan's successful responses.
struct Successes<'p> {
    session: Session,
    enc: Encoder<'p>,
    uf: Inputs,
    play: Play,
    facts: Vec<Bool>,
}

impl<'p> Checker<'p> {
    /// A checker for `p`.
    pub fn new(p: &'p Problem) -> Checker<'p> {
        Checker {
            p,
            leader_neg: stl::nnf(&Core::Not(Box::new(p.leader.core.clone()))),
        }
    }

    /// Decides the Stackelberg semantics (or the adversarial one) for `plan`.
    pub fn check(&self, plan: &Sequence, opts: &CheckOptions) -> Result<CheckResult, CheckError> {
        // the deadline cuts the query in flight too (crate::interrupt::watched)
        let deadline = opts.timeout.map(|d| Instant::now() + d);
        crate::interrupt::watched(deadline, || self.check_watched(plan, opts))
    }

    fn check_watched(
        &self,
        plan: &Sequence,
        opts: &CheckOptions,
    ) -> Result<CheckResult, CheckError> {
        let start = Instant::now();
        let p = self.p;
        dynamics::check_shape(p, plan, "leader", &p.leader_inputs)?;
        let mut session = Session {
            deadline: opts.timeout.map(|d| start + d),
            queries: 0,
            emit: opts.emit_smt2.clone(),
        };
        let mut r = CheckResult {
            verdict: Verdict::Refuted,
            reason: String::new(),
            leader: plan.clone(),
            witness: None,
            counterexample: None,
            worst_case: None,
            claims: Vec::new(),
            stop: None,
            queries: 0,
            elapsed: Duration::ZERO,
        };
        self.decide(plan, opts, &mut session, &mut r)?;
        r.queries = session.queries;
        r.elapsed = start.elapsed();
        Ok(r)
    }

    fn decide(
        &self,
        plan: &Sequence,
        opts: &CheckOptions,
        session: &mut Session,
        r: &mut CheckResult,
    ) -> Result<(), CheckError> {
        let p = self.p;
        let (mode, full) = (opts.follower, opts.diagnose);
        // What refutes the plan, in the order found (the reason lists them all).
        let mut refuted: Vec<String> = Vec::new();
        // 1. The plan and the fallback play, exactly.
        let outside = dynamics::input_violation(&p.leader_set, plan)
            .map(|v| format!("the leader plan leaves U_L {v}"));
        r.claims.push(
            Claim::replay(ClaimKind::PlanInBounds, outside.is_none()).with_detail(outside.clone()),
        );
        if let Some(why) = outside {
            refuted.push(why);
            if !full {
                return finish(r, refuted);
            }
        }
        let fallback_traj = dynamics::simulate(p, plan, &p.fallback)?;
        let fallback_out = dynamics::state_violation(p, &fallback_traj)
            .map(|v| format!("the fallback play leaves X {v}"));
        // Required of every plan, or (when-played) only of one whose fallback is played.
        let always = mode == FollowerModel::Adversarial || p.fallback_admissibility.always();
        r.claims.push(
            Claim::replay(ClaimKind::FallbackAdmissible, fallback_out.is_none())
                .with_detail(fallback_out.clone()),
        );
        if let (Some(why), true) = (&fallback_out, always) {
            refuted.push(why.clone());
            if !full {
                return finish(r, refuted);
            }
        }

        // The follower's choices as Z3 variables; the plan folds into constants.
        let mut enc = Encoder::new(p).with_states(opts.states);
        let uf = enc.fresh_follower("uF");
        let play = enc.play(Encoder::known(plan), uf.clone());
        let mut base = play.facts.clone();
        base.extend([enc.inputs_in(&p.follower_set, &uf), enc.admissible(&play)]);
        if mode == FollowerModel::Rational {
            base.push(enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
        }
        let mut cx = Ctx {
            enc,
            uf,
            play,
            base,
            session,
        };

        if mode == FollowerModel::Adversarial {
            return self.adversarial(plan, &mut cx, r, refuted, full);
        }

        // 2. Does a successful response exist?
        match cx.session.solve("successful-response", &cx.base)? {
            Answer::Unknown(why) => {
                return unknown_unless(r, refuted, why, "does a successful response exist?")
            }
            Answer::Sat(m) => {
                let w = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                self.replay_successful(plan, &w)?;
                r.claims
                    .push(Claim::replay(ClaimKind::SuccessfulResponseExists, true));
                r.witness = Some(w);
            }
            Answer::Unsat => {
                let closest = if full {
                    self.closest(plan, &mut cx)?
                } else {
                    None
                };
                r.claims.push(
                    Claim::unsat_fails(ClaimKind::SuccessfulResponseExists).with_detail(
                        match &closest {
                            Some(Closest::Found(v, _)) => Some(format!(
                                "the follower's best admissible response misses its spec: \
                                 follower robustness {}",
                                shown(v)
                            )),
                            Some(Closest::NoAdmissible) => {
                                Some("no admissible follower sequence exists".into())
                            }
                            None => None,
                        },
                    ),
                );
                if let Some(Closest::Found(v, s)) = closest {
                    r.claims
                        .push(Claim::unsat(ClaimKind::FollowerRobustnessAtMost(v.clone())));
                    let mut c = Claim::replay(ClaimKind::FollowerClosest(v), true);
                    c.follower = Some(s);
                    r.claims.push(c);
                }
                // the fallback is played
                if let (Some(why), false) = (&fallback_out, always) {
                    refuted.push(format!(
                        "no successful response exists, so the fallback is played, and {why}"
                    ));
                }
                // 4. The fallback play decides.
                let ok = stl::satisfied(&p.leader.core, &fallback_traj, 0).unwrap_or(false);
                let rho = leader_rho(p, &fallback_traj)?;
                r.claims.push(
                    Claim::replay(ClaimKind::FallbackSatisfiesLeader(rho.clone()), ok)
                        .with_detail((!ok).then(|| decided(p, &fallback_traj)).flatten()),
                );
                if !ok {
                    r.counterexample = Some(p.fallback.clone());
                    refuted.push(format!(
                        "no successful response exists, and the fallback play violates the \
                         leader spec (leader robustness {})",
                        shown(&rho)
                    ));
                }
                if refuted.is_empty() || full {
                    r.worst_case = Some(WorstCase {
                        cost: cost(p, plan, &rho),
                        effort: effort(p.cost.norm, plan),
                        leader_robustness: rho,
                        attained: true,
                        response: Some(p.fallback.clone()),
                        upper: None,
                    });
                }
                if refuted.is_empty() {
                    r.verdict = Verdict::Antagonistic;
                    r.reason = "no successful follower response exists, and the fallback play satisfies the leader spec".into();
                    return Ok(());
                }
                return finish(r, refuted);
            }
        }

        // 3. Does a successful response break φL?
        let breaks = cx.enc.formula(&cx.play, &self.leader_neg, 0, &Margin::None);
        let mut q = cx.base.clone();
        q.push(breaks);
        match cx.session.solve("successful-breaks-leader", &q)? {
            Answer::Unknown(why) => {
                return unknown_unless(
                    r,
                    refuted,
                    why,
                    "does a successful response break the leader spec?",
                )
            }
            Answer::Sat(m) => {
                let c = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                let traj = self.replay_successful(plan, &c)?;
                let why = refutation(p, r, ClaimKind::NoSuccessfulBreaksLeader, c, &traj)?;
                refuted.push(format!("a successful follower response {why}"));
                if !full {
                    return finish(r, refuted);
                }
            }
            Answer::Unsat => r
                .claims
                .push(Claim::unsat(ClaimKind::NoSuccessfulBreaksLeader)),
        }
        if refuted.is_empty() {
            r.verdict = Verdict::Cooperative;
            r.reason =
                "successful follower responses exist, and every one keeps the leader spec".into();
            return self.worst_case(plan, &mut cx, r, true);
        }
        // 5. (diagnosis) the worst case over the best responses of a refuted plan
        self.worst_case(plan, &mut cx, r, true)?;
        finish(r, refuted)
    }

    fn adversarial(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
        mut refuted: Vec<String>,
        full: bool,
    ) -> Result<(), CheckError> {
        let p = self.p;
        let breaks = cx.enc.formula(&cx.play, &self.leader_neg, 0, &Margin::None);
        let mut q = cx.base.clone();
        q.push(breaks);
        match cx.session.solve("admissible-breaks-leader", &q)? {
            Answer::Unknown(why) => {
                return unknown_unless(
                    r,
                    refuted,
                    why,
                    "does an admissible follower sequence break the leader spec?",
                )
            }
            Answer::Sat(m) => {
                let c = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                let traj = self.replay_admissible(plan, &c)?;
                let why = refutation(p, r, ClaimKind::NoAdmissibleBreaksLeader, c, &traj)?;
                refuted.push(format!("an admissible follower sequence {why}"));
                if !full {
                    return finish(r, refuted);
                }
            }
            Answer::Unsat => r
                .claims
                .push(Claim::unsat(ClaimKind::NoAdmissibleBreaksLeader)),
        }
        if refuted.is_empty() {
            r.verdict = Verdict::Adversarial;
            r.reason = "every admissible follower sequence keeps the leader spec".into();
            return self.worst_case(plan, cx, r, false);
        }
        self.worst_case(plan, cx, r, false)?;
        finish(r, refuted)
    }

    /// The admissible follower sequence of the largest follower robustness when none
    /// succeeds (diagnosis): Z3's optimum over the closure, replayed, and proven the
    /// largest by the UNSAT of "some admissible sequence does strictly better"
    /// (descending from the optimizer's answer if it stopped short). `None` when a
    /// solver gives up or the search does not settle.
    fn closest(&self, plan: &Sequence, cx: &mut Ctx) -> Result<Option<Closest>, CheckError> {
        let p = self.p;
        let fol = &p.follower.nnf;
        let mut adm = cx.play.facts.clone();
        adm.extend([
            cx.enc.inputs_in(&p.follower_set, &cx.uf),
            cx.enc.admissible(&cx.play),
        ]);
        let rv = cx.enc.fresh("rhoF".into());
        let mut q = adm.clone();
        q.push(
            cx.enc
                .formula(&cx.play, fol, 0, &Margin::Shift(Lin::var(rv), false)),
        );
        if let Some(cap) = p.robustness_cap(fol.core()) {
            let mut e = Lin::constant(cap);
            e.add_scaled(&Lin::var(rv), &-Rat::one());
            q.push(cx.enc.compare(&e, false));
        }
        let mut neg = Lin::default();
        neg.add_scaled(&Lin::var(rv), &-Rat::one());
        let objective = cx.enc.term(&neg);
        let mut best = match cx.session.minimize(&q, &objective)? {
            Answer::Sat(m) => cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?,
            Answer::Unsat => {
                return match cx.session.solve("admissible-response", &adm)? {
                    Answer::Unsat => Ok(Some(Closest::NoAdmissible)),
                    _ => Ok(None),
                }
            }
            Answer::Unknown(_) => return Ok(None),
        };
        for _ in 0..16 {
            let traj = self.replay_admissible(plan, &best)?;
            let Ok(Ext::Fin(v)) = stl::robustness(&p.follower.core, &traj, 0) else {
                return Ok(None);
            };
            let mut q = adm.clone();
            q.push(cx.enc.formula(
                &cx.play,
                fol,
                0,
                &Margin::Shift(Lin::constant(v.clone()), true),
            ));
            match cx.session.solve("follower-closest", &q)? {
                Answer::Unsat => return Ok(Some(Closest::Found(v, best))),
                Answer::Sat(m) => {
                    best = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?
                }
                Answer::Unknown(_) => return Ok(None),
            }
        }
        Ok(None)
    }

    /// The query of the successful responses to `plan`: a session ending at `timeout`,
    /// the follower's inputs `uf` and their play, and the facts that make a response
    /// successful (inputs in `U_F`, states in `X`, `φF`), for an objective to be added.
    fn successes(&self, plan: &Sequence, timeout: Option<Duration>) -> Successes<'p> {
        let p = self.p;
        let session = Session {
            deadline: timeout.map(|d| Instant::now() + d),
            queries: 0,
            emit: None,
        };
        // (as the loop's: substitution is quadratic in the horizon)
        let mut enc = Encoder::new(p).with_states(StateEncoding::for_horizon(p.horizon));
        let uf = enc.fresh_follower("uF");
        let play = enc.play(Encoder::known(plan), uf.clone());
        let mut facts = play.facts.clone();
        facts.extend([enc.inputs_in(&p.follower_set, &uf), enc.admissible(&play)]);
        facts.push(enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
        Successes {
            session,
            enc,
            uf,
            play,
            facts,
        }
    }

    /// The successful response with the largest follower robustness, if any (`None` also
    /// when the solver gives up). CEGIS uses it as the antagonistic counterexample: the
    /// most robust success stays successful for the most plans, so excluding it cuts the
    /// most. Replayed exactly before it is returned.
    pub fn strongest_success(
        &self,
        plan: &Sequence,
        timeout: Option<Duration>,
    ) -> Result<Option<Sequence>, CheckError> {
        let p = self.p;
        let Successes {
            mut session,
            mut enc,
            uf,
            play,
            mut facts,
        } = self.successes(plan, timeout);
        let r = enc.fresh("rhoF".into());
        facts.push(enc.formula(
            &play,
            &p.follower.nnf,
            0,
            &Margin::Shift(Lin::var(r), false),
        ));
        if let Some(cap) = p.robustness_cap(p.follower.nnf.core()) {
            let mut e = Lin::constant(cap);
            e.add_scaled(&Lin::var(r), &-Rat::from_integer(1.into()));
            facts.push(enc.compare(&e, false));
        }
        let mut neg = Lin::default();
        neg.add_scaled(&Lin::var(r), &-Rat::from_integer(1.into()));
        let objective = enc.term(&neg);
        match session.minimize(&facts, &objective)? {
            Answer::Sat(m) => {
                let s = enc.values(&m, &uf).map_err(CheckError::ModelReplay)?;
                self.replay_successful(plan, &s)?;
                Ok(Some(s))
            }
            _ => Ok(None),
        }
    }

    /// A successful response chosen by `weights` (one per follower input and step): the
    /// minimizer of `Σ w·uF` over the successful responses, a vertex of one of their
    /// polytopes when the weights are generic (closed-loop play, `stackstl mpc
    /// --follower-policy random`). Replayed exactly before it is returned; `None` when no
    /// response succeeds, the minimum is unbounded or not attained (a strict atom), or the
    /// solver gives up.
    pub fn sample_success(
        &self,
        plan: &Sequence,
        weights: &[Vec<Rat>],
        timeout: Option<Duration>,
    ) -> Result<Option<Sequence>, CheckError> {
        let Successes {
            mut session,
            enc,
            uf,
            facts,
            ..
        } = self.successes(plan, timeout);
        let mut objective = Lin::default();
        for (row, ws) in uf.iter().zip(weights) {
            for (u, w) in row.iter().zip(ws) {
                objective.add_scaled(&u.lin(), w);
            }
        }
        let objective = enc.term(&objective);
        match session.minimize(&facts, &objective)? {
            Answer::Sat(m) => {
                let s = enc.values(&m, &uf).map_err(CheckError::ModelReplay)?;
                match self.replay_successful(plan, &s) {
                    Ok(_) => Ok(Some(s)),
                    Err(_) => Ok(None),
                }
            }
            _ => Ok(None),
        }
    }

    /// Replays a follower sequence exactly: in `U_F`, admissible; returns the trajectory.
    pub(super) fn replay_admissible(
        &self,
        plan: &Sequence,
        uf: &Sequence,
    ) -> Result<dynamics::Trajectory, CheckError> {
        let p = self.p;
        if let Some(v) = dynamics::input_violation(&p.follower_set, uf) {
            return Err(CheckError::ModelReplay(format!(
                "follower input leaves U_F {v}"
            )));
        }
        let traj = dynamics::simulate(p, plan, uf)?;
        if let Some(v) = dynamics::state_violation(p, &traj) {
            return Err(CheckError::ModelReplay(format!("the play leaves X {v}")));
        }
        Ok(traj)
    }

    /// Replays a follower sequence exactly as a successful response.
    pub(super) fn replay_successful(
        &self,
        plan: &Sequence,
        uf: &Sequence,
    ) -> Result<dynamics::Trajectory, CheckError> {
        let traj = self.replay_admissible(plan, uf)?;
        if !stl::satisfied(&self.p.follower.core, &traj, 0).unwrap_or(false) {
            return Err(CheckError::ModelReplay(
                "the follower spec does not hold".into(),
            ));
        }
        Ok(traj)
    }
}
/// The exact leader robustness of a trajectory. Finite: problem validation rejects a
/// leader spec equivalent to a constant, and no other formula has infinite robustness
/// (see [`stl::nnf`]).
pub(super) fn leader_rho(p: &Problem, traj: &dynamics::Trajectory) -> Result<Rat, CheckError> {
    match stl::robustness(&p.leader.core, traj, 0) {
        Ok(Ext::Fin(r)) => Ok(r),
        Ok(e) => Err(CheckError::ModelReplay(format!(
            "leader robustness {e} is not finite"
        ))),
        Err(e) => Err(CheckError::ModelReplay(e.to_string())),
    }
}

/// The follower's closest admissible response when none succeeds.
enum Closest {
    /// The largest follower robustness, and a sequence attaining it.
    Found(Rat, Sequence),
    /// No follower sequence is admissible at all.
    NoAdmissible,
}

/// A rational for a sentence: exact, with its decimal when that is long.
fn shown(v: &Rat) -> String {
    crate::rational::amount_text(v)
}

/// Where the leader's robustness on a play is decided: "decided by `ATOM` at t = T".
fn decided(p: &Problem, traj: &dynamics::Trajectory) -> Option<String> {
    let chain = stl::explain::decide(&p.leader.core, traj, 0, &p.state).ok()?;
    let last = chain.last()?;
    Some(format!("decided by `{}` at t = {}", last.what, last.t))
}

/// A refuting play's detail: its leader robustness and where it is decided.
fn counterexample_detail(p: &Problem, rho: &Rat, traj: &dynamics::Trajectory) -> Option<String> {
    Some(match decided(p, traj) {
        Some(d) => format!("leader robustness {} on it, {d}", shown(rho)),
        None => format!("leader robustness {} on it", shown(rho)),
    })
}

/// A replayed counterexample refutes `kind` (a `no-…-breaks-leader` condition): it must
/// violate φL; the failed claim with its leader robustness and where it is decided, and
/// the counterexample recorded. Returns the reason's predicate.
fn refutation(
    p: &Problem,
    r: &mut CheckResult,
    kind: ClaimKind,
    c: Sequence,
    traj: &dynamics::Trajectory,
) -> Result<String, CheckError> {
    if stl::satisfied(&p.leader.core, traj, 0).unwrap_or(true) {
        return Err(CheckError::ModelReplay(
            "the counterexample does not violate the leader spec".into(),
        ));
    }
    let rho = leader_rho(p, traj)?;
    let mut claim = Claim::replay(kind, false).with_detail(counterexample_detail(p, &rho, traj));
    claim.amount = Some(rho.clone());
    r.claims.push(claim);
    r.counterexample = Some(c);
    Ok(format!(
        "violates the leader spec (leader robustness {} on it)",
        shown(&rho)
    ))
}

/// Ends a refuted check: the verdict and every reason found.
fn finish(r: &mut CheckResult, refuted: Vec<String>) -> Result<(), CheckError> {
    r.verdict = Verdict::Refuted;
    r.reason = refuted.join("; ");
    r.stop = None;
    Ok(())
}

/// A solver gave up: the verdict is unknown, unless an exact condition already refutes
/// the plan (then it stays refuted; the question left open is named in the reason).
fn unknown_unless(
    r: &mut CheckResult,
    refuted: Vec<String>,
    why: String,
    during: &str,
) -> Result<(), CheckError> {
    if refuted.is_empty() {
        return unknown(r, why, during);
    }
    finish(r, refuted)?;
    r.reason
        .push_str(&format!(" (the solver gave up ({why}) on: {during})"));
    Ok(())
}

fn unknown(r: &mut CheckResult, why: String, during: &str) -> Result<(), CheckError> {
    r.verdict = Verdict::Unknown;
    r.reason = format!("the solver gave up ({why}) on: {during}");
    r.stop = Some(StopReason {
        reason: why,
        during: during.to_string(),
    });
    Ok(())
}

pub(super) fn worst_unknown(r: &mut CheckResult, why: String) -> Result<(), CheckError> {
    unknown(r, why, "the worst-case leader robustness")
}
