//! The exact repair of an MILP answer: the LP left when every binary is fixed at the
//! value HiGHS chose, solved in rationals (Z3 over linear real arithmetic). HiGHS works in
//! `f64` within its tolerances, so a plan that pushes a state onto its bound replays
//! exactly ~10⁻¹⁵ outside it, and its margin is one rounding step above what the plan
//! attains; the exact optimum of the same LP has neither fault, and is the vertex HiGHS
//! was approximating (docs/DECISIONS.md "MILP engine: the exact LP over HiGHS' binaries").

use std::time::Instant;

use num_traits::{One, Zero};
use z3::ast::Real;
use z3::{Params, SatResult};

use super::Model;
use crate::deadline::Deadline;
use crate::encode::{numeral, Lin};
use crate::rational::Rat;

impl Model {
    /// Minimizes `objective` over this model with every integer column fixed at HiGHS'
    /// value (rounded), exactly: the columns' exact values at the optimum, or `None` when
    /// that LP is infeasible (HiGHS' binaries hold only within its tolerances), unbounded,
    /// or Z3 gives up (then HiGHS' own values stand, judged exactly as before).
    pub(super) fn exact_lp(
        &self,
        objective: &Lin,
        values: &[f64],
        deadline: Option<Instant>,
    ) -> Option<Vec<Rat>> {
        if values.len() != self.cols.len() {
            return None;
        }
        let fixed: Vec<Option<Rat>> = self
            .cols
            .iter()
            .zip(values)
            .map(|(c, v)| {
                c.integer
                    .then(|| if *v >= 0.5 { Rat::one() } else { Rat::zero() })
            })
            .collect();
        let vars: Vec<Option<Real>> = fixed
            .iter()
            .enumerate()
            .map(|(i, f)| f.is_none().then(|| Real::new_const(format!("lp{i}"))))
            .collect();
        let o = crate::z3opt::optimizer();
        let mut prm = Params::new();
        if let Some(ms) = Deadline(deadline).z3_ms() {
            prm.set_u32("timeout", ms);
        }
        o.set_params(&prm);
        let num = |r: &Rat| Real::from_big_rational(r);
        for (i, c) in self.cols.iter().enumerate() {
            match (&fixed[i], &vars[i]) {
                (Some(f), _) => {
                    if c.lo.as_ref().is_some_and(|l| f < l) || c.hi.as_ref().is_some_and(|h| f > h)
                    {
                        return None;
                    }
                }
                (None, Some(x)) => {
                    if let Some(l) = &c.lo {
                        o.assert(x.ge(num(l)));
                    }
                    if let Some(h) = &c.hi {
                        o.assert(x.le(num(h)));
                    }
                }
                (None, None) => unreachable!("a column is fixed or a variable"),
            }
        }
        // Σ coefs·x with the fixed columns folded into the constant
        let term = |coefs: &mut dyn Iterator<Item = (usize, &Rat)>| -> (Option<Real>, Rat) {
            let mut k = Rat::zero();
            let mut parts = Vec::new();
            for (v, c) in coefs {
                match (&fixed[v], &vars[v]) {
                    (Some(f), _) => k += c * f,
                    (None, Some(x)) => parts.push(Real::mul(&[num(c), x.clone()])),
                    (None, None) => {}
                }
            }
            ((!parts.is_empty()).then(|| Real::add(&parts)), k)
        };
        for r in &self.rows {
            let (t, k) = term(&mut r.coefs.iter().map(|(v, c)| (*v, c)));
            match t {
                Some(t) => {
                    if let Some(l) = &r.lo {
                        o.assert(t.ge(num(&(l - &k))));
                    }
                    if let Some(h) = &r.hi {
                        o.assert(t.le(num(&(h - &k))));
                    }
                }
                None => {
                    let ok = r.lo.as_ref().is_none_or(|l| &k >= l)
                        && r.hi.as_ref().is_none_or(|h| &k <= h);
                    if !ok {
                        return None;
                    }
                }
            }
        }
        let (obj, _) = term(&mut objective.terms.iter().map(|(v, c)| (*v, c)));
        if let Some(obj) = &obj {
            o.minimize(obj);
        }
        if o.check(&[]) != SatResult::Sat {
            return None;
        }
        // an unbounded objective has no optimum: `-oo` is not a numeral
        if obj.is_some() {
            numeral(&o.get_lower(0)?.to_string())?;
        }
        let model = o.get_model()?;
        let mut out = Vec::with_capacity(self.cols.len());
        for (f, x) in fixed.iter().zip(&vars) {
            out.push(match (f, x) {
                (Some(f), _) => f.clone(),
                (None, Some(x)) => numeral(&model.eval(x, true)?.to_string())?,
                (None, None) => return None,
            });
        }
        Some(out)
    }
}

/// The exact value of `e` at exact column values.
pub(super) fn eval_exact(e: &Lin, values: &[Rat]) -> Rat {
    let mut v = e.constant.clone();
    for (x, c) in &e.terms {
        v += c * &values[*x];
    }
    v
}
