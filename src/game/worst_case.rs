//! The certified worst case over the best responses (or every admissible follower
//! sequence): a candidate from optimizing over the closure, certified by the UNSAT of
//! "strictly worse"; an unattained infimum is bracketed.

use num_traits::{Signed, Zero};
use z3::ast::Bool;

use super::checker::{leader_rho, worst_unknown, Ctx};
use super::claims::{Claim, ClaimFn, ClaimKind};
use super::session::Answer;
use super::{cost, effort, CheckError, CheckResult, Checker, WorstCase};
use crate::dynamics::{self, Sequence};
use crate::encode::{Lin, Margin};
use crate::rational::Rat;
use crate::stl::Nnf;

/// A response and its leader robustness to go on from, or `None`: the result holds the
/// answer already (a bracketed infimum, or why the search stopped).
type Next = Option<(Sequence, Rat)>;

/// What the worst case is over, successful responses (`rational`) or every admissible
/// follower sequence, and the claims it makes there.
#[derive(Clone, Copy)]
struct Over {
    rational: bool,
    at_least: ClaimFn,
    above: ClaimFn,
    attained: ClaimFn,
}

impl Over {
    fn new(rational: bool) -> Over {
        let (at_least, above, attained): (ClaimFn, ClaimFn, ClaimFn) = if rational {
            (
                ClaimKind::SuccessfulRobustnessAtLeast,
                ClaimKind::SuccessfulRobustnessAbove,
                ClaimKind::ResponseRobustness,
            )
        } else {
            (
                ClaimKind::AdmissibleRobustnessAtLeast,
                ClaimKind::AdmissibleRobustnessAbove,
                ClaimKind::AdmissibleResponseRobustness,
            )
        };
        Over {
            rational,
            at_least,
            above,
            attained,
        }
    }
}

impl Checker<'_> {
    /// The certified worst-case leader robustness over `cx.base` (successful responses, or
    /// all admissible sequences): candidate from optimizing over the closure (strict atoms
    /// made non-strict), then certified by UNSAT of "strictly worse"; an unattained
    /// infimum is bracketed.
    pub(super) fn worst_case(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
        rational: bool,
    ) -> Result<(), CheckError> {
        let over = Over::new(rational);
        let Some((best, value)) = self.closure_optimum(plan, cx, r, rational)? else {
            return Ok(());
        };
        let start = if self.member(plan, &best, rational) {
            Some((best, value))
        } else {
            // The closure's optimum is not attained by a member: an infimum candidate `l`.
            self.infimum(plan, cx, r, over, value)?
        };
        match start {
            Some((best, value)) => self.certify(plan, cx, r, over, best, value),
            None => Ok(()),
        }
    }

    /// The candidate: a response minimizing the leader robustness over the closure
    /// (strict atoms made non-strict), with its exact leader robustness.
    fn closure_optimum(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
        rational: bool,
    ) -> Result<Next, CheckError> {
        let p = self.p;
        // "leader robustness ≤ r": ρ(¬φL) ≥ −r, i.e. atoms of nnf(¬φL) shifted by −r.
        let rv = cx.enc.fresh("rho".into());
        let below_var = |cx: &Ctx, strict: bool, k: Lin| {
            cx.enc
                .formula(&cx.play, &self.leader_neg, 0, &Margin::Shift(k, strict))
        };
        let neg_r = {
            let mut l = Lin::var(rv);
            l.constant = Rat::zero();
            let mut n = Lin::default();
            n.add_scaled(&l, &-Rat::from_integer(1.into()));
            n
        };
        let closure: Vec<Bool> = {
            // Optimize over the closure: the same base, with every strict atom made non-strict.
            let closed = self.closure_base(cx, rational);
            let mut c = closed;
            c.push(below_var(cx, false, neg_r));
            c
        };
        let r_term = cx.enc.var_term(rv).clone();
        let candidate = match cx.session.minimize(&closure, &r_term)? {
            Answer::Unknown(why) => return worst_unknown(r, why).map(|()| None),
            Answer::Unsat => return Err(CheckError::ModelReplay(
                "the worst-case query over the closure is unsatisfiable although a response exists"
                    .into(),
            )),
            Answer::Sat(m) => cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?,
        };
        let traj = dynamics::simulate(p, plan, &candidate)?;
        let rho = leader_rho(p, &traj)?;
        Ok(Some((candidate, rho)))
    }

    /// The closure's optimum `l` is no member: is it the infimum, attained after all, or
    /// bracketed by a member just above it? Otherwise the search starts from a real member.
    fn infimum(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
        over: Over,
        l: Rat,
    ) -> Result<Next, CheckError> {
        let p = self.p;
        let mut q = cx.base.clone();
        q.push(self.below(cx, &l, true));
        match cx.session.solve("infimum-lower-bound", &q)? {
            Answer::Unknown(why) => return worst_unknown(r, why).map(|()| None),
            Answer::Sat(_) => {
                return worst_unknown(r, "the closure bound is not a lower bound".into())
                    .map(|()| None)
            }
            Answer::Unsat => {}
        }
        let mut q = cx.base.clone();
        q.push(self.below(cx, &l, false));
        match cx.session.solve("infimum-attained", &q)? {
            Answer::Unknown(why) => worst_unknown(r, why).map(|()| None),
            Answer::Sat(m) => {
                // attained at l after all: certify it below like any member
                let s = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                if !self.member(plan, &s, over.rational) {
                    return Err(CheckError::ModelReplay(
                        "a worst-case response is not a member".into(),
                    ));
                }
                let traj = dynamics::simulate(p, plan, &s)?;
                Ok(Some((s, leader_rho(p, &traj)?)))
            }
            Answer::Unsat => self.bracket(plan, cx, r, over, l),
        }
    }

    /// Not attained at `l`: a bracket `(l, l + δ)` with a replayed member inside, or
    /// the search's start from a real member.
    fn bracket(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
        over: Over,
        l: Rat,
    ) -> Result<Next, CheckError> {
        let p = self.p;
        // Not attained at l. Report it only with a replayed member strictly
        // inside (l, l + δ): then every best response has robustness > l and
        // some has robustness `upper` < l + δ.
        let delta = Rat::new(1.into(), 1_000_000.into()) * (Rat::from_integer(1.into()) + l.abs());
        let mut q = cx.base.clone();
        q.push(self.below(cx, &(&l + &delta), true));
        if let Answer::Sat(m) = cx.session.solve("infimum-bracket", &q)? {
            let s = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
            if self.member(plan, &s, over.rational) {
                let traj = dynamics::simulate(p, plan, &s)?;
                let rho = leader_rho(p, &traj)?;
                r.claims.push(Claim::unsat((over.at_least)(l.clone())));
                r.claims.push(Claim::unsat((over.above)(l.clone())));
                r.claims
                    .push(Claim::replay((over.attained)(rho.clone()), true));
                r.worst_case = Some(WorstCase {
                    cost: cost(p, plan, &l),
                    effort: effort(p.cost.norm, plan),
                    leader_robustness: l,
                    attained: false,
                    response: Some(s),
                    upper: Some(rho),
                });
                return Ok(None);
            }
        }
        // The closure point is no limit of best responses: descend from a
        // real one (the witness, or the admissible fallback).
        let start = if over.rational {
            r.witness.clone()
        } else {
            Some(p.fallback.clone())
        };
        let Some(s) = start else {
            return worst_unknown(
                r,
                "no best response to start the worst-case search from".into(),
            )
            .map(|()| None);
        };
        let traj = dynamics::simulate(p, plan, &s)?;
        Ok(Some((s, leader_rho(p, &traj)?)))
    }

    /// Certify: nothing strictly worse than `value`. Descend if the optimizer stopped short.
    fn certify(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
        over: Over,
        mut best: Sequence,
        mut value: Rat,
    ) -> Result<(), CheckError> {
        let p = self.p;
        for _ in 0..16 {
            let mut q = cx.base.clone();
            q.push(self.below(cx, &value, true));
            match cx.session.solve("worst-case-lower-bound", &q)? {
                Answer::Unknown(why) => return worst_unknown(r, why),
                Answer::Unsat => {
                    r.claims.push(Claim::unsat((over.at_least)(value.clone())));
                    r.claims
                        .push(Claim::replay((over.attained)(value.clone()), true));
                    r.worst_case = Some(WorstCase {
                        cost: cost(p, plan, &value),
                        effort: effort(p.cost.norm, plan),
                        leader_robustness: value,
                        attained: true,
                        response: Some(best),
                        upper: None,
                    });
                    return Ok(());
                }
                Answer::Sat(m) => {
                    let s = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                    if !self.member(plan, &s, over.rational) {
                        return Err(CheckError::ModelReplay(
                            "a response below the candidate worst case is not a member".into(),
                        ));
                    }
                    let traj = dynamics::simulate(p, plan, &s)?;
                    let rho = leader_rho(p, &traj)?;
                    if rho >= value {
                        return Err(CheckError::ModelReplay(
                            "a response said to be worse is not worse".into(),
                        ));
                    }
                    best = s;
                    value = rho;
                }
            }
        }
        worst_unknown(
            r,
            "the worst-case search did not converge (an unattained infimum?)".into(),
        )
    }

    /// Whether `s` is in the set the worst case is over, replayed exactly: a successful
    /// response (`rational`) or an admissible follower sequence.
    fn member(&self, plan: &Sequence, s: &Sequence, rational: bool) -> bool {
        if rational {
            self.replay_successful(plan, s).is_ok()
        } else {
            self.replay_admissible(plan, s).is_ok()
        }
    }

    /// "Leader robustness `< v`" (`strict`) or "`≤ v`" on `cx`'s play.
    fn below(&self, cx: &Ctx, v: &Rat, strict: bool) -> Bool {
        // robustness < v  ⟺  ρ(¬φL) > −v ;  robustness ≤ v  ⟺  ρ(¬φL) ≥ −v
        cx.enc.formula(
            &cx.play,
            &self.leader_neg,
            0,
            &Margin::Shift(Lin::constant(-v.clone()), strict),
        )
    }

    /// `cx.base` closed: the follower spec's strict atoms (rational mode) and the strict
    /// constraints of `U_F` and `X` made non-strict.
    fn closure_base(&self, cx: &Ctx, rational: bool) -> Vec<Bool> {
        let p = self.p;
        let closed = |f: &Nnf| close(f);
        let mut out = cx.play.facts.clone();
        // the sets' strict constraints closed too: optimizing over an open set, Z3 gives
        // a point that is no optimum, and the candidate was then no lower bound
        out.extend([
            cx.enc.inputs_in(&p.follower_set.closure(), &cx.uf),
            cx.enc.admissible_closure(&cx.play),
        ]);
        if rational {
            out.push(
                cx.enc
                    .formula(&cx.play, &closed(&p.follower.nnf), 0, &Margin::None),
            );
        }
        out
    }
}

/// The closure of an NNF formula: every strict atom made non-strict.
fn close(f: &Nnf) -> Nnf {
    // with_margin(0) turns every atom into `μ ≥ 0`.
    f.with_margin(&Rat::zero())
}
