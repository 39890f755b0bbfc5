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
use crate::encode::{Encoder, Inputs, Lin, Margin, Play};
use crate::problem::Problem;
use crate::rational::Rat;
use crate::stl::{self, Core, Ext, Nnf};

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
        self.decide(plan, opts.follower, opts.states, &mut session, &mut r)?;
        r.queries = session.queries;
        r.elapsed = start.elapsed();
        Ok(r)
    }

    fn decide(
        &self,
        plan: &Sequence,
        mode: FollowerModel,
        states: crate::encode::StateEncoding,
        session: &mut Session,
        r: &mut CheckResult,
    ) -> Result<(), CheckError> {
        let p = self.p;
        // 1. The plan and the fallback play, exactly.
        if let Some(v) = dynamics::input_violation(&p.leader_set, plan) {
            r.claims.push(Claim::replay(ClaimKind::PlanInBounds, false));
            r.reason = format!("the leader plan leaves U_L {v}");
            return Ok(());
        }
        r.claims.push(Claim::replay(ClaimKind::PlanInBounds, true));
        let fallback_traj = dynamics::simulate(p, plan, &p.fallback)?;
        if let Some(v) = dynamics::state_violation(p, &fallback_traj) {
            r.claims
                .push(Claim::replay(ClaimKind::FallbackAdmissible, false));
            r.reason = format!("the fallback play leaves X {v}");
            return Ok(());
        }
        r.claims
            .push(Claim::replay(ClaimKind::FallbackAdmissible, true));

        // The follower's choices as Z3 variables; the plan folds into constants.
        let mut enc = Encoder::new(p).with_states(states);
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
            return self.adversarial(plan, &mut cx, r);
        }

        // 2. Does a successful response exist?
        match cx.session.solve("successful-response", &cx.base)? {
            Answer::Unknown(why) => return unknown(r, why, "does a successful response exist?"),
            Answer::Sat(m) => {
                let w = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                self.replay_successful(plan, &w)?;
                r.claims
                    .push(Claim::replay(ClaimKind::WitnessSuccessful, true));
                r.witness = Some(w);
            }
            Answer::Unsat => {
                r.claims.push(Claim::unsat(ClaimKind::NoSuccessfulResponse));
                // 4. The fallback play decides.
                let ok = stl::satisfied(&p.leader.core, &fallback_traj, 0).unwrap_or(false);
                let rho = leader_rho(p, &fallback_traj)?;
                if !ok {
                    r.claims
                        .push(Claim::replay(ClaimKind::FallbackBreaksLeader, true));
                    r.counterexample = Some(p.fallback.clone());
                    r.reason = "no successful response exists, and the fallback play violates the leader spec".into();
                    return Ok(());
                }
                r.claims.push(Claim::replay(
                    ClaimKind::FallbackSatisfiesLeader(rho.clone()),
                    true,
                ));
                r.verdict = Verdict::Antagonistic;
                r.reason = "no successful follower response exists, and the fallback play satisfies the leader spec".into();
                r.worst_case = Some(WorstCase {
                    cost: cost(p, plan, &rho),
                    effort: effort(p.cost.norm, plan),
                    leader_robustness: rho,
                    attained: true,
                    response: Some(p.fallback.clone()),
                    upper: None,
                });
                return Ok(());
            }
        }

        // 3. Does a successful response break φL?
        let breaks = cx.enc.formula(&cx.play, &self.leader_neg, 0, &Margin::None);
        let mut q = cx.base.clone();
        q.push(breaks);
        match cx.session.solve("successful-breaks-leader", &q)? {
            Answer::Unknown(why) => {
                return unknown(r, why, "does a successful response break the leader spec?")
            }
            Answer::Sat(m) => {
                let c = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                let traj = self.replay_successful(plan, &c)?;
                if stl::satisfied(&p.leader.core, &traj, 0).unwrap_or(true) {
                    return Err(CheckError::ModelReplay(
                        "the counterexample does not violate the leader spec".into(),
                    ));
                }
                r.claims
                    .push(Claim::replay(ClaimKind::CounterexampleBreaksLeader, true));
                r.counterexample = Some(c);
                r.reason = "a successful follower response violates the leader spec".into();
                return Ok(());
            }
            Answer::Unsat => r
                .claims
                .push(Claim::unsat(ClaimKind::NoSuccessfulBreaksLeader)),
        }
        r.verdict = Verdict::Cooperative;
        r.reason =
            "successful follower responses exist, and every one keeps the leader spec".into();
        self.worst_case(plan, &mut cx, r, true)
    }

    fn adversarial(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
    ) -> Result<(), CheckError> {
        let p = self.p;
        let breaks = cx.enc.formula(&cx.play, &self.leader_neg, 0, &Margin::None);
        let mut q = cx.base.clone();
        q.push(breaks);
        match cx.session.solve("admissible-breaks-leader", &q)? {
            Answer::Unknown(why) => unknown(
                r,
                why,
                "does an admissible follower sequence break the leader spec?",
            ),
            Answer::Sat(m) => {
                let c = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                let traj = self.replay_admissible(plan, &c)?;
                if stl::satisfied(&p.leader.core, &traj, 0).unwrap_or(true) {
                    return Err(CheckError::ModelReplay(
                        "the counterexample does not violate the leader spec".into(),
                    ));
                }
                r.claims.push(Claim::replay(
                    ClaimKind::CounterexampleAdmissibleBreaksLeader,
                    true,
                ));
                r.counterexample = Some(c);
                r.reason = "an admissible follower sequence violates the leader spec".into();
                Ok(())
            }
            Answer::Unsat => {
                r.claims
                    .push(Claim::unsat(ClaimKind::NoAdmissibleBreaksLeader));
                r.verdict = Verdict::Adversarial;
                r.reason = "every admissible follower sequence keeps the leader spec".into();
                self.worst_case(plan, cx, r, false)
            }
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
        let mut session = Session {
            deadline: timeout.map(|d| Instant::now() + d),
            queries: 0,
            emit: None,
        };
        let mut enc = Encoder::new(p);
        let uf = enc.fresh_follower("uF");
        let play = enc.play(Encoder::known(plan), uf.clone());
        let r = enc.fresh("rhoF".into());
        let mut facts = play.facts.clone();
        facts.extend([enc.inputs_in(&p.follower_set, &uf), enc.admissible(&play)]);
        facts.push(enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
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
