//! The verifier's own affine unrolling of the dynamics, for the relaxations of
//! `bounds.rs`: each state an explicit linear form over the inputs.

use std::collections::BTreeMap;

use num_traits::{One, Zero};
use z3::ast::{Bool, Real};

use super::{and, num, set_facts, sum};
use crate::dynamics::Sequence;
use crate::problem::Problem;
use crate::rational::Rat;
use crate::stl::Affine;

/// An affine form over the relaxation's variables. The relaxation's plays are the
/// verifier's own substitution of the dynamics: each state an explicit linear form over
/// the inputs (its UNSAT claims about one plan use state variables instead; a relaxation
/// holds dozens of plays, and Z3 decides the flattened sums far faster).
#[derive(Debug, Clone, Default)]
pub(super) struct Form {
    pub(super) terms: BTreeMap<usize, Rat>,
    pub(super) k: Rat,
}

impl Form {
    pub(super) fn constant(k: Rat) -> Form {
        Form {
            terms: BTreeMap::new(),
            k,
        }
    }

    /// `self += c·other`.
    pub(super) fn add(&mut self, other: &Form, c: &Rat) {
        if c.is_zero() {
            return;
        }
        self.k += c * &other.k;
        for (v, a) in &other.terms {
            let e = self.terms.entry(*v).or_insert_with(Rat::zero);
            *e += c * a;
            if e.is_zero() {
                self.terms.remove(v);
            }
        }
    }

    /// `μ(x)` for states given as forms.
    pub(super) fn of(mu: &Affine, x: &[Form]) -> Form {
        let mut f = Form::constant(mu.constant.clone());
        for (c, xi) in mu.coefs.iter().zip(x) {
            f.add(xi, c);
        }
        f
    }
}

/// The relaxation's variables.
#[derive(Default)]
pub(super) struct Vars {
    pub(super) reals: Vec<Real>,
}

impl Vars {
    pub(super) fn fresh(&mut self, name: String) -> Form {
        self.reals.push(Real::new_const(name));
        let mut terms = BTreeMap::new();
        terms.insert(self.reals.len() - 1, Rat::one());
        Form {
            terms,
            k: Rat::zero(),
        }
    }

    pub(super) fn term(&self, f: &Form) -> Real {
        let mut parts: Vec<Real> = f
            .terms
            .iter()
            .map(|(v, c)| Real::mul(&[num(c), self.reals[*v].clone()]))
            .collect();
        parts.push(num(&f.k));
        sum(parts)
    }

    /// A fresh sequence of `width` inputs per step, `prefix_t_j`.
    pub(super) fn grid(&mut self, prefix: &str, horizon: usize, width: usize) -> Vec<Vec<Form>> {
        (0..horizon)
            .map(|t| {
                (0..width)
                    .map(|j| self.fresh(format!("{prefix}_{t}_{j}")))
                    .collect()
            })
            .collect()
    }
}

pub(super) fn known(s: &Sequence) -> Vec<Vec<Form>> {
    s.iter()
        .map(|u| u.iter().map(|v| Form::constant(v.clone())).collect())
        .collect()
}

/// One play of the relaxation: its states as forms and as terms, and "admissible".
pub(super) struct AffinePlay {
    pub(super) forms: Vec<Vec<Form>>,
    pub(super) states: Vec<Vec<Real>>,
    pub(super) admissible: Bool,
}

impl Vars {
    /// `x[t+1] = A x[t] + B_L uL[t] + B_F uF[t] + c`, unrolled from `x[0]`.
    pub(super) fn play(
        &self,
        p: &Problem,
        leader: &[Vec<Form>],
        follower: &[Vec<Form>],
    ) -> AffinePlay {
        let n = p.n();
        let mut forms: Vec<Vec<Form>> = vec![p
            .initial
            .iter()
            .map(|x| Form::constant(x.clone()))
            .collect()];
        for t in 0..p.horizon {
            let next: Vec<Form> = (0..n)
                .map(|i| {
                    let mut f = Form::constant(p.c[i].clone());
                    for (j, x) in forms[t].iter().enumerate() {
                        f.add(x, &p.a[(i, j)]);
                    }
                    for (j, u) in leader[t].iter().enumerate() {
                        f.add(u, &p.b_leader[(i, j)]);
                    }
                    for (j, w) in follower[t].iter().enumerate() {
                        f.add(w, &p.b_follower[(i, j)]);
                    }
                    f
                })
                .collect();
            forms.push(next);
        }
        let states: Vec<Vec<Real>> = forms
            .iter()
            .map(|x| x.iter().map(|f| self.term(f)).collect())
            .collect();
        let mut adm = Vec::new();
        for x in &states[1..] {
            set_facts(&p.state_set, x, &mut adm);
        }
        AffinePlay {
            forms,
            states,
            admissible: and(adm),
        }
    }

    /// "Every input of `grid` lies in `U_F`".
    pub(super) fn in_follower_set(&self, p: &Problem, grid: &[Vec<Form>]) -> Bool {
        let mut out = Vec::new();
        for row in grid {
            let terms: Vec<Real> = row.iter().map(|f| self.term(f)).collect();
            set_facts(&p.follower_set, &terms, &mut out);
        }
        and(out)
    }
}
