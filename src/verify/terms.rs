//! Z3 terms from exact numbers: constants, linear forms, sums, junctions, and the
//! facts of a linear set.

use num_traits::Zero;
use z3::ast::{Bool, Real};

use crate::problem::LinearSet;
use crate::rational::Rat;

pub(super) fn num(r: &Rat) -> Real {
    Real::from_big_rational(r)
}

pub(super) fn lin(coefs: &[Rat], xs: &[Real], constant: &Rat) -> Real {
    let mut parts: Vec<Real> = coefs
        .iter()
        .zip(xs)
        .filter(|(c, _)| !c.is_zero())
        .map(|(c, x)| Real::mul(&[num(c), x.clone()]))
        .collect();
    parts.push(num(constant));
    sum(parts)
}

/// `Σ parts` (one part alone as itself: SMT-LIB has no unary `+`, which cvc5 rejects).
pub(super) fn sum(mut parts: Vec<Real>) -> Real {
    match parts.len() {
        0 => num(&Rat::zero()),
        1 => parts.pop().expect("one part"),
        _ => Real::add(&parts),
    }
}

pub(super) fn and(v: Vec<Bool>) -> Bool {
    if v.is_empty() {
        Bool::from_bool(true)
    } else {
        Bool::and(&v)
    }
}

pub(super) fn or(v: Vec<Bool>) -> Bool {
    if v.is_empty() {
        Bool::from_bool(false)
    } else {
        Bool::or(&v)
    }
}

pub(super) fn set_facts(set: &LinearSet, xs: &[Real], out: &mut Vec<Bool>) {
    for (i, x) in xs.iter().enumerate() {
        if let Some(lo) = &set.lower[i] {
            out.push(x.ge(num(lo)));
        }
        if let Some(hi) = &set.upper[i] {
            out.push(x.le(num(hi)));
        }
    }
    for c in &set.constraints {
        let e = lin(&c.coefs, xs, &c.constant);
        out.push(if c.strict {
            e.gt(num(&Rat::zero()))
        } else {
            e.ge(num(&Rat::zero()))
        });
    }
}
