//! Linear sets as rows, and the exact minimum of a linear function over one.

use num_traits::{One, Zero};
use z3::ast::Real;

use super::{numeral, Lin};
use crate::problem::LinearSet;
use crate::rational::Rat;

/// `v ∈ set` as linear rows `e ≥ 0` (`e > 0` when the flag is set): the box ends, then
/// the set's inequalities. Shared by the Z3 and the MILP encoders.
pub fn set_rows(set: &LinearSet, v: &[Lin]) -> Vec<(Lin, bool)> {
    let mut out = Vec::new();
    for (i, x) in v.iter().enumerate() {
        if let Some(lo) = &set.lower[i] {
            let mut e = x.clone();
            e.constant -= lo;
            out.push((e, false));
        }
        if let Some(hi) = &set.upper[i] {
            let mut e = Lin::constant(hi.clone());
            e.add_scaled(x, &-Rat::one());
            out.push((e, false));
        }
    }
    for c in &set.constraints {
        let mut e = Lin::constant(c.constant.clone());
        for (a, x) in c.coefs.iter().zip(v) {
            e.add_scaled(x, a);
        }
        out.push((e, c.strict));
    }
    out
}

/// `min_{v∈set} cᵀv` over the set's closure, exactly; `None` when unbounded below (or,
/// for an empty set, when Z3 cannot tell: the caller then assumes nothing).
pub fn set_min(set: &LinearSet, c: &[Rat]) -> Option<Rat> {
    if set.constraints.is_empty() {
        let mut m = Rat::zero();
        for (j, cj) in c.iter().enumerate() {
            let end = if cj > &Rat::zero() {
                &set.lower[j]
            } else if cj < &Rat::zero() {
                &set.upper[j]
            } else {
                continue;
            };
            m += cj * end.as_ref()?;
        }
        return Some(m);
    }
    let opt = crate::z3opt::optimizer();
    let vars: Vec<Real> = (0..c.len())
        .map(|j| Real::new_const(format!("reach_v{j}")))
        .collect();
    let lins: Vec<Lin> = (0..c.len()).map(Lin::var).collect();
    let term = |e: &Lin| {
        let mut parts: Vec<Real> = e
            .terms
            .iter()
            .map(|(v, k)| Real::mul(&[Real::from_big_rational(k), vars[*v].clone()]))
            .collect();
        parts.push(Real::from_big_rational(&e.constant));
        Real::add(&parts)
    };
    for (e, _) in set_rows(set, &lins) {
        opt.assert(term(&e).ge(Real::from_big_rational(&Rat::zero())));
    }
    let mut obj = Lin::default();
    for (j, cj) in c.iter().enumerate() {
        obj.add_scaled(&Lin::var(j), cj);
    }
    opt.minimize(&term(&obj));
    if opt.check(&[]) != z3::SatResult::Sat {
        return None;
    }
    // The objective's proven lower end (`-oo` when unbounded: not a numeral, `None`).
    let lower = opt.get_lower(0)?;
    numeral(&lower.to_string())
}
