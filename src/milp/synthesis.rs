//! The synthesis MILP: a plan (and margin) that every candidate response and the
//! fallback accept, at least effort; HiGHS' "infeasible" confirmed by the exact relaxation.

use std::time::Instant;

use num_traits::{One, Zero};

use super::encoder::{boolean_pos, require_boolean, Encoder};
use super::exact_lp::eval_exact;
use super::solve::{eval, exact};
use super::{MilpError, MilpStatus, MilpSynth, Model};
use crate::cegis::Step;
use crate::dynamics::Sequence;
use crate::encode::Lin;
use crate::game::Kind;
use crate::problem::{Norm, Problem};
use crate::rational::{format_rational, Rat};

/// The range `[lo, hi]` the margin variable can usefully take: from `−max|μ|` to
/// `min(cap, max μ)` over the leader's atoms and the state bounds (every robustness
/// value lies in it; outside it the margin constraints are vacuous or infeasible).
///
/// With `r ≥ 0` and no strict atom in `φL`, `ρ ≥ r` implies `φL` itself, so the Boolean
/// copy of `φL` is left out ([`needs_boolean_copy`](super::encoder::needs_boolean_copy)),
/// halving its binaries.
///
/// The range always starts at 0: a play satisfying `φL` has `ρ ≥ 0` (NNF), so `r ≥ 0`
/// loses no plan. A zero robustness weight pins `r = 0` (the objective would leave it
/// arbitrary, and the verification step would chase it).
fn margin_range(p: &Problem) -> (Rat, Rat) {
    if p.cost.robustness_weight.is_zero() {
        return (Rat::zero(), Rat::zero());
    }
    let cap = p.robustness_cap(p.leader.nnf.core());
    (Rat::zero(), cap.unwrap_or_else(Rat::zero).max(Rat::zero()))
}

impl MilpSynth<'_> {
    /// The synthesis MILP over the candidates so far, solved: a plan with its margin and
    /// cost bound, a confirmed "infeasible", or why neither.
    pub(super) fn synthesis(&mut self, deadline: Option<Instant>) -> Result<Step, MilpError> {
        let p = self.p;
        let mut m = Model::new(&self.opts);
        let mut enc = Encoder::new(p);
        let ul = enc.inputs(&mut m, &p.leader_set, "leader")?;
        let (rlo, rhi) = margin_range(p);
        let r = m.column(Some(rlo), Some(rhi));
        let rl = Lin::var(r);
        let fb = enc.play_sparse(&mut m, &ul, &Encoder::known(&p.fallback));
        if self.kind.needs_admissible_fallback(p) {
            enc.require_admissible(&mut m, &fb);
        }
        let leader = p.leader.nnf.core();
        let follower = p.follower.nnf.core();
        let mut plays = 0usize;
        let mut next = || {
            plays += 1;
            plays
        };
        match self.kind {
            Kind::Cooperative => {
                let w = enc.inputs(&mut m, &p.follower_set, "follower")?;
                let wp = enc.play_sparse(&mut m, &ul, &w);
                let id = next();
                // required: hard rows and one-way indicators (encoder.rs `require`)
                enc.require_admissible(&mut m, &wp);
                enc.require(&mut m, id, &wp, follower, 0, None);
                require_boolean(&mut enc, &mut m, id, &wp, leader);
                enc.require(&mut m, id, &wp, leader, 0, Some(&rl));
            }
            Kind::Antagonistic => {
                let id = next();
                require_boolean(&mut enc, &mut m, id, &fb, leader);
                enc.require(&mut m, id, &fb, leader, 0, Some(&rl));
            }
            Kind::Adversarial => {}
        }
        for c in &self.candidates {
            let cp = enc.play_sparse(&mut m, &ul, &Encoder::known(c));
            let id = next();
            let a = enc.admissible(&mut m, &cp);
            match self.kind {
                Kind::Cooperative | Kind::Adversarial => {
                    let pre = if self.kind == Kind::Cooperative {
                        let f = enc.formula(&mut m, id, &cp, follower, 0, None);
                        m.and(vec![a, f])
                    } else {
                        a
                    };
                    // `ok` occurs positively (implied): one-way indicators
                    let l = boolean_pos(&mut enc, &mut m, id, &cp, leader);
                    let lr = enc.positive(&mut m, id, &cp, leader, 0, Some(&rl));
                    let ok = m.junction_pos(vec![l, lr], true);
                    m.require_implies(pre, ok);
                }
                Kind::Antagonistic => {
                    let f = enc.formula(&mut m, id, &cp, follower, 0, None);
                    let s = m.and(vec![a, f]);
                    m.require(s, false);
                }
            }
        }
        let effort = self.effort(&mut m, &ul);
        let mut objective = Lin::default();
        objective.add_scaled(&effort, &p.cost.effort_weight);
        objective.add_scaled(&rl, &-p.cost.robustness_weight.clone());
        let solved = self.run(&m, &objective, deadline, "synthesis")?;
        Ok(match solved.status {
            MilpStatus::Optimal => {
                // the exact optimum of the LP over HiGHS' binaries, when it has one
                // (exact_lp.rs); else HiGHS' own values, judged exactly as they are
                let repaired = if self.opts.exact_lp {
                    let r = m.exact_lp(&objective, &solved.values, deadline);
                    if let Some(s) = self.solves.last_mut() {
                        s.exact_lp = Some(r.is_some());
                    }
                    r
                } else {
                    None
                };
                let (plan, margin, bound): (Sequence, Rat, Rat) = match &repaired {
                    Some(v) => (
                        ul.iter()
                            .map(|row| row.iter().map(|u| eval_exact(u, v)).collect())
                            .collect(),
                        v[r].clone(),
                        eval_exact(&objective, v),
                    ),
                    None => (
                        ul.iter()
                            .map(|row| row.iter().map(|u| eval(u, &solved.values)).collect())
                            .collect(),
                        exact(solved.values[r]),
                        eval(&objective, &solved.values),
                    ),
                };
                Step::Plan {
                    plan,
                    margin,
                    bound,
                }
            }
            MilpStatus::Infeasible | MilpStatus::EncodingInfeasible => {
                self.confirm_infeasible(deadline)
            }
            other => Step::Unknown(format!("HiGHS: {}", other.as_str())),
        })
    }

    /// The leader's effort over the input columns `ul`, with its rows: `|u|` columns (l1,
    /// linf) or tangent cuts of `u²` at 9 grid points and at every recorded cut (l2sq).
    fn effort(&self, m: &mut Model, ul: &[Vec<Lin>]) -> Lin {
        let p = self.p;
        let mut effort = Lin::default();
        for (t, row) in ul.iter().enumerate() {
            match p.cost.norm {
                Norm::L1 => {
                    for u in row {
                        let a = m.column(Some(Rat::zero()), None);
                        abs_rows(m, a, u);
                        effort.add_scaled(&Lin::var(a), &Rat::one());
                    }
                }
                Norm::Linf => {
                    let a = m.column(Some(Rat::zero()), None);
                    for u in row {
                        abs_rows(m, a, u);
                    }
                    effort.add_scaled(&Lin::var(a), &Rat::one());
                }
                Norm::L2sq => {
                    for (j, u) in row.iter().enumerate() {
                        let s = m.column(Some(Rat::zero()), None);
                        let lo = p.leader_set.lower[j].clone().unwrap_or_else(Rat::zero);
                        let hi = p.leader_set.upper[j].clone().unwrap_or_else(Rat::zero);
                        let mut points: Vec<Rat> = (0..=8)
                            .map(|k| {
                                &lo + (&hi - &lo) * Rat::from_integer(k.into())
                                    / Rat::from_integer(8.into())
                            })
                            .collect();
                        points.extend(self.cuts.iter().map(|c| c[t][j].clone()));
                        for at in points {
                            // s ≥ 2·at·u − at²
                            let mut e = Lin::var(s);
                            e.add_scaled(u, &(-Rat::from_integer(2.into()) * &at));
                            e.constant += &at * &at;
                            m.row(&e, Some(Rat::zero()), None);
                        }
                        effort.add_scaled(&Lin::var(s), &Rat::one());
                    }
                }
            }
        }
        effort
    }

    /// "Infeasible" from HiGHS is a claim: the exact Z3 relaxation over the same
    /// candidates must agree before the loop may say "no plan".
    fn confirm_infeasible(&mut self, deadline: Option<Instant>) -> Step {
        match self.exact.solve(deadline) {
            Step::Infeasible => Step::Infeasible,
            Step::Plan { margin, .. } => Step::Disputed(format!(
                "HiGHS says the synthesis MILP over {} candidates is infeasible, but the exact relaxation over the same candidates has a plan (margin {})",
                self.candidates.len(),
                format_rational(&margin)
            )),
            other => other,
        }
    }
}

/// `a ≥ u` and `a ≥ −u`.
fn abs_rows(m: &mut Model, a: usize, u: &Lin) {
    let mut e = Lin::var(a);
    e.add_scaled(u, &-Rat::one());
    m.row(&e, Some(Rat::zero()), None);
    let mut e = Lin::var(a);
    e.add_scaled(u, &Rat::one());
    m.row(&e, Some(Rat::zero()), None);
}
