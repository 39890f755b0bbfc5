//! Linear sets (`X`, `U_L`, `U_F`): a box with optional ends and linear inequalities,
//! with exact membership and a Z3 emptiness test.

use num_traits::Zero;

use crate::rational::{format_rational, Rat};

/// One linear inequality `coefs · v + constant ≥ 0` (`> 0` when strict).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearConstraint {
    /// One coefficient per variable of the set.
    pub coefs: Vec<Rat>,
    /// The constant.
    pub constant: Rat,
    /// Strict inequality.
    pub strict: bool,
    /// The text it was written as.
    pub text: String,
}

/// A set of vectors given by a box (ends may be absent) and linear inequalities.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSet {
    /// Variable names, in order.
    pub names: Vec<String>,
    /// Lower end per variable (`None`: unbounded below).
    pub lower: Vec<Option<Rat>>,
    /// Upper end per variable (`None`: unbounded above).
    pub upper: Vec<Option<Rat>>,
    /// Extra inequalities.
    pub constraints: Vec<LinearConstraint>,
}

impl LinearSet {
    /// Whether no point satisfies the bounds and constraints (decided exactly by Z3;
    /// `unknown` counts as non-empty).
    pub fn is_empty(&self) -> bool {
        use num_traits::Zero;
        use z3::ast::Real;
        let num = |r: &Rat| Real::from_big_rational(r);
        let s = z3::Solver::new();
        let xs: Vec<Real> = (0..self.names.len())
            .map(|i| Real::new_const(format!("p{i}")))
            .collect();
        for (i, x) in xs.iter().enumerate() {
            if let Some(lo) = &self.lower[i] {
                s.assert(x.ge(num(lo)));
            }
            if let Some(hi) = &self.upper[i] {
                s.assert(x.le(num(hi)));
            }
        }
        for c in &self.constraints {
            let mut parts = vec![num(&c.constant)];
            for (k, x) in c.coefs.iter().zip(&xs) {
                if !k.is_zero() {
                    parts.push(Real::mul(&[num(k), x.clone()]));
                }
            }
            let e = Real::add(&parts);
            let zero = num(&Rat::zero());
            s.assert(if c.strict { e.gt(zero) } else { e.ge(zero) });
        }
        s.check() == z3::SatResult::Unsat
    }

    /// The first bound or constraint `v` violates, described with the exact amount, or
    /// `None` if `v` is in the set.
    pub fn violation(&self, v: &[Rat]) -> Option<String> {
        for (i, x) in v.iter().enumerate() {
            if let Some(lo) = &self.lower[i] {
                if x < lo {
                    return Some(format!(
                        "{} = {} is below its lower bound {} by {}",
                        self.names[i],
                        format_rational(x),
                        format_rational(lo),
                        amount(&(lo - x))
                    ));
                }
            }
            if let Some(hi) = &self.upper[i] {
                if x > hi {
                    return Some(format!(
                        "{} = {} is above its upper bound {} by {}",
                        self.names[i],
                        format_rational(x),
                        format_rational(hi),
                        amount(&(x - hi))
                    ));
                }
            }
        }
        for c in &self.constraints {
            let mut val = c.constant.clone();
            for (a, x) in c.coefs.iter().zip(v) {
                val += a * x;
            }
            let ok = if c.strict {
                val > Rat::zero()
            } else {
                val >= Rat::zero()
            };
            if !ok {
                return Some(format!(
                    "constraint `{}` is violated by {}",
                    c.text,
                    amount(&-val)
                ));
            }
        }
        None
    }

    /// Whether `v` is in the set.
    pub fn contains(&self, v: &[Rat]) -> bool {
        self.violation(v).is_none()
    }
}

/// A violation's size: exact, and (when that is not short) its order of magnitude, so a
/// rounding error (`3/1250000000000000 (≈ 2.4e-15)`) reads as one.
fn amount(r: &Rat) -> String {
    crate::rational::amount_text(r)
}
