//! Truth and robustness bounds of a formula over a play's state terms, encoded straight
//! from the definitions (the core syntax, with negation; not from NNF).

use std::collections::HashMap;

use num_traits::Zero;
use z3::ast::{Bool, Real};

use super::terms::lin;
use super::{and, num, or};
use crate::rational::Rat;
use crate::stl::{Affine, Core};

/// Encodes truth and robustness bounds straight from the definitions.
pub(super) struct Enc<'a> {
    pub(super) states: &'a [Vec<Real>],
    pub(super) memo: HashMap<(usize, usize, u8, Rat), Bool>,
}

impl<'a> Enc<'a> {
    pub(super) fn new(states: &'a [Vec<Real>]) -> Enc<'a> {
        Enc {
            states,
            memo: HashMap::new(),
        }
    }

    /// `(x, 0) ⊨ f`, with a memo of its own.
    pub(super) fn sat_ref(&self, f: &Core) -> Bool {
        Enc::new(self.states).sat(f, 0)
    }

    pub(super) fn mu(&self, mu: &Affine, t: usize) -> Real {
        lin(&mu.coefs, &self.states[t], &mu.constant)
    }

    /// `(x, t) ⊨ f`.
    pub(super) fn sat(&mut self, f: &Core, t: usize) -> Bool {
        self.go(f, t, 0, &Rat::zero())
    }

    /// mode 0: truth; 1: `ρ(f, t) ≥ v`; 2: `ρ(f, t) > v`.
    pub(super) fn go(&mut self, f: &Core, t: usize, mode: u8, v: &Rat) -> Bool {
        let key = (f as *const Core as usize, t, mode, v.clone());
        if let Some(b) = self.memo.get(&key) {
            return b.clone();
        }
        let b = match f {
            Core::True => Bool::from_bool(true),
            Core::False => Bool::from_bool(false),
            Core::Atom { mu, strict } => {
                let m = self.mu(mu, t);
                match mode {
                    0 if *strict => m.gt(num(&Rat::zero())),
                    0 => m.ge(num(&Rat::zero())),
                    1 => m.ge(num(v)),
                    _ => m.gt(num(v)),
                }
            }
            // the memo is by node: a shared formula is one node wherever it is named
            Core::Shared(s) => self.go(s.core(), t, mode, v),
            Core::Not(g) => match mode {
                0 => self.go(g, t, 0, v).not(),
                // ρ(¬g) ≥ v ⟺ ρ(g) ≤ −v ⟺ ¬(ρ(g) > −v)
                1 => self.go(g, t, 2, &-v.clone()).not(),
                // ρ(¬g) > v ⟺ ρ(g) < −v ⟺ ¬(ρ(g) ≥ −v)
                _ => self.go(g, t, 1, &-v.clone()).not(),
            },
            Core::And(gs) => {
                let bs = gs.iter().map(|g| self.go(g, t, mode, v)).collect();
                and(bs)
            }
            Core::Or(gs) => {
                let bs = gs.iter().map(|g| self.go(g, t, mode, v)).collect();
                or(bs)
            }
            Core::Eventually(iv, g) => {
                let bs = (t + iv.a..=t + iv.b)
                    .map(|u| self.go(g, u, mode, v))
                    .collect();
                or(bs)
            }
            Core::Always(iv, g) => {
                let bs = (t + iv.a..=t + iv.b)
                    .map(|u| self.go(g, u, mode, v))
                    .collect();
                and(bs)
            }
            Core::Until(iv, a, g) => {
                let mut opts = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut c = vec![self.go(g, u, mode, v)];
                    for w in t..=u {
                        c.push(self.go(a, w, mode, v));
                    }
                    opts.push(and(c));
                }
                or(opts)
            }
            Core::Release(iv, a, g) => {
                let mut conds = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut d = vec![self.go(g, u, mode, v)];
                    for w in t..=u {
                        d.push(self.go(a, w, mode, v));
                    }
                    conds.push(or(d));
                }
                and(conds)
            }
        };
        self.memo.insert(key, b.clone());
        b
    }
}
