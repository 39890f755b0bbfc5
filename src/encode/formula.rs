//! STL formulas → Z3 Booleans: `(x, t) ⊨ f` on a play, atoms shifted by a margin
//! (including the robust one), sub-formulas at a time shared through a memo table.

use std::collections::HashMap;

use num_traits::One;
use z3::ast::Bool;

use super::{Encoder, Lin, Margin, Play};
use crate::rational::Rat;
use crate::stl::{Core, Nnf};

impl Encoder<'_> {
    /// `(x, t) ⊨ f` (with atoms shifted by `margin`) as a Z3 formula.
    pub fn formula(&self, play: &Play, f: &Nnf, t: usize, margin: &Margin) -> Bool {
        let mut memo = HashMap::new();
        self.go(play, f.core(), t, margin, &mut memo)
    }

    fn go(
        &self,
        play: &Play,
        f: &Core,
        t: usize,
        margin: &Margin,
        memo: &mut HashMap<(usize, usize), Bool>,
    ) -> Bool {
        let key = (f as *const Core as usize, t);
        if let Some(b) = memo.get(&key) {
            return b.clone();
        }
        let all = conjunction;
        let any = disjunction;
        let b = match f {
            Core::True => Bool::from_bool(true),
            Core::False => Bool::from_bool(false),
            Core::Atom { mu, strict } => {
                let mut e = self.atom_lin(play, mu, t);
                match margin {
                    Margin::None => self.compare(&e, *strict),
                    Margin::Shift(r, s) => {
                        e.add_scaled(r, &-Rat::one());
                        self.compare(&e, *s)
                    }
                    Margin::Robust(r, tight) => {
                        let shifted = |mut e: Lin| match r {
                            None => self.compare(&e, *strict),
                            Some(r) => {
                                e.add_scaled(r, &-Rat::one());
                                self.compare(&e, false)
                            }
                        };
                        let mut options = Vec::new();
                        if let Some(d) = self.follower_reach(mu, t) {
                            let mut e = e.clone();
                            e.constant += d;
                            options.push(shifted(e));
                        }
                        if let Some((tg, per)) = tight
                            .as_ref()
                            .and_then(|tg| tg.bounds.get(&(mu.clone(), t)).map(|b| (tg, b)))
                        {
                            // every path: one of its bounds, or a proof nobody follows it
                            let lin = |l: &crate::robust::Lagrange| {
                                let mut e = Lin::constant(l.constant.clone());
                                for (row, lambda) in &l.multipliers {
                                    e.add_scaled(
                                        &self.atom_lin(play, &row.mu, row.t),
                                        &-lambda.clone(),
                                    );
                                }
                                e
                            };
                            let paths = per
                                .iter()
                                .zip(&tg.empty)
                                .map(|(bounds, empty)| {
                                    let mut alts: Vec<Bool> = bounds
                                        .iter()
                                        .map(|l| {
                                            let mut x = e.clone();
                                            x.add_scaled(&lin(l), &Rat::one());
                                            shifted(x)
                                        })
                                        .collect();
                                    alts.extend(empty.iter().map(|l| self.compare(&lin(l), true)));
                                    disjunction(alts)
                                })
                                .collect();
                            options.push(conjunction(paths));
                        }
                        disjunction(options)
                    }
                }
            }
            // the memo is by node: a shared node's formula is one node wherever it is named
            Core::Shared(s) => self.go(play, s.core(), t, margin, memo),
            Core::Not(g) => self.go(play, g, t, margin, memo).not(),
            Core::And(gs) => all(gs
                .iter()
                .map(|g| self.go(play, g, t, margin, memo))
                .collect()),
            Core::Or(gs) => any(gs
                .iter()
                .map(|g| self.go(play, g, t, margin, memo))
                .collect()),
            Core::Eventually(iv, g) => any((t + iv.a..=t + iv.b)
                .map(|u| self.go(play, g, u, margin, memo))
                .collect()),
            Core::Always(iv, g) => all((t + iv.a..=t + iv.b)
                .map(|u| self.go(play, g, u, margin, memo))
                .collect()),
            Core::Until(iv, a, g) => {
                let mut opts = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut conj = vec![self.go(play, g, u, margin, memo)];
                    conj.extend((t..=u).map(|v| self.go(play, a, v, margin, memo)));
                    opts.push(all(conj));
                }
                any(opts)
            }
            Core::Release(iv, a, g) => {
                let mut conds = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut disj = vec![self.go(play, g, u, margin, memo)];
                    disj.extend((t..=u).map(|v| self.go(play, a, v, margin, memo)));
                    conds.push(any(disj));
                }
                all(conds)
            }
        };
        memo.insert(key, b.clone());
        b
    }
}

/// `⋀ bs` (true when empty).
pub fn conjunction(mut bs: Vec<Bool>) -> Bool {
    match bs.len() {
        0 => Bool::from_bool(true),
        1 => bs.pop().unwrap_or_else(|| Bool::from_bool(true)),
        _ => Bool::and(&bs),
    }
}

/// `⋁ bs` (false when empty).
pub fn disjunction(mut bs: Vec<Bool>) -> Bool {
    match bs.len() {
        0 => Bool::from_bool(false),
        1 => bs.pop().unwrap_or_else(|| Bool::from_bool(false)),
        _ => Bool::or(&bs),
    }
}
