//! A follower response affine in the plan, read off a counterexample's path by a
//! model-based projection ([`response_map`]).
//!
//! The rows of a path of the follower spec (with the admissibility rows) imply a
//! successful response on every play that meets them, and an antagonistic plan admits
//! no successful response. So for *any* map `uL ↦ v(uL)` into follower sequences,
//! "`v(uL)` in `U_F` does not meet the rows" holds on every antagonistic plan: the fact
//! is sound whatever the map ([`super::Fact::Response`]).
//!
//! The map here is the witness of a Loos–Weispfenning projection of the path's polytope
//! (its rows and `U_F`, over the plan and the follower's inputs), guided by the play of
//! the counterexample `c` at the plan `uL*`: each follower input in turn is set to the
//! midpoint of its greatest lower and least upper bound at that play, a linear term in
//! what is left. Composed, the terms give `v(uL) = offset + G·uL`, which meets every row
//! at `uL*` and on a polyhedral cell around it. The fact excludes that whole cell, where
//! the point candidate `c` excludes one plan, and no quantifier is eliminated (the exact
//! projection of a path of 100 follower inputs runs past its budget: DECISIONS "The
//! antagonistic loop's paths").

use std::collections::BTreeMap;

use num_traits::{One, Signed, Zero};

use super::{set_rows, Row};
use crate::deadline::Deadline;
use crate::dynamics::{AffineMaps, Sequence};
use crate::problem::Problem;
use crate::rational::Rat;

/// An input's place in a sequence: `(time step, input index)`.
pub type Entry = (usize, usize);

/// A follower sequence affine in the plan: `v[s][j] = offset[s][j] + Σ g·uL[s'][i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct AffineResponse {
    /// The constant part.
    pub offset: Sequence,
    /// Per follower input `(s, j)` that moves, its gains per leader input `(s', i)`
    /// (none zero), both in increasing order.
    pub gains: Vec<(Entry, Vec<(Entry, Rat)>)>,
    /// The path it was read from: the fact is that `v(uL)` in `U_F` does not meet
    /// these rows.
    pub rows: Vec<Row>,
}

impl AffineResponse {
    /// The follower sequence at `plan`.
    pub fn at(&self, plan: &Sequence) -> Sequence {
        let mut v = self.offset.clone();
        for ((s, j), g) in &self.gains {
            for ((t, i), k) in g {
                v[*s][*j] += k * &plan[*t][*i];
            }
        }
        v
    }
}

/// `Σ terms + k ≥ 0` (`> 0` when strict), over the follower's inputs (indices
/// `0..nv`, `s·mF + j`) and the plan's (`nv + s·mL + i`).
#[derive(Debug, Clone)]
struct Cons {
    terms: BTreeMap<usize, Rat>,
    k: Rat,
    strict: bool,
}

impl Cons {
    fn value(&self, at: &[Rat]) -> Rat {
        let mut v = self.k.clone();
        for (x, a) in &self.terms {
            v += a * &at[*x];
        }
        v
    }
    fn holds(&self, at: &[Rat]) -> bool {
        let v = self.value(at);
        if self.strict {
            v.is_positive()
        } else {
            !v.is_negative()
        }
    }
}

/// A linear term over the variables.
type Term = (BTreeMap<usize, Rat>, Rat);

/// `acc += k·t`, zero coefficients dropped.
fn add_scaled(acc: &mut Term, t: &Term, k: &Rat) {
    for (x, a) in &t.0 {
        let e = acc.0.entry(*x).or_insert_with(Rat::zero);
        *e += k * a;
        if e.is_zero() {
            acc.0.remove(x);
        }
    }
    acc.1 += k * &t.1;
}

/// The path's rows as constraints over the inputs (states substituted by the affine
/// maps), followed by `U_F` at every step.
fn constraints(p: &Problem, maps: &AffineMaps, rows: &[Row]) -> Vec<Cons> {
    let (ml, mf) = (p.leader_inputs.len(), p.follower_inputs.len());
    let nv = p.horizon * mf;
    let mut out = Vec::with_capacity(rows.len() + p.horizon * 2 * mf);
    for r in rows {
        let a = &r.mu.coefs;
        let mut k = r.mu.constant.clone();
        for (ai, x) in a.iter().zip(maps.free[r.t].iter()) {
            k += ai * x;
        }
        let mut terms = BTreeMap::new();
        for s in 0..r.t {
            let (gl, gf) = (maps.gamma_leader(r.t, s), maps.gamma_follower(r.t, s));
            for (cols, g, base) in [(ml, gl, nv + s * ml), (mf, gf, s * mf)] {
                for j in 0..cols {
                    let mut c = Rat::zero();
                    for (i, ai) in a.iter().enumerate() {
                        if !ai.is_zero() {
                            c += ai * &g[(i, j)];
                        }
                    }
                    if !c.is_zero() {
                        terms.insert(base + j, c);
                    }
                }
            }
        }
        out.push(Cons {
            terms,
            k,
            strict: r.strict,
        });
    }
    for s in 0..p.horizon {
        for r in set_rows(&p.follower_set, s) {
            let terms =
                r.mu.coefs
                    .iter()
                    .enumerate()
                    .filter(|(_, a)| !a.is_zero())
                    .map(|(j, a)| (s * mf + j, a.clone()))
                    .collect();
            out.push(Cons {
                terms,
                k: r.mu.constant,
                strict: r.strict,
            });
        }
    }
    out
}

/// The response map of the counterexample `c` to `plan` along `rows` (a path of the
/// follower spec with the admissibility rows: [`super::followed_path`]); `None` when
/// `c` does not meet the rows or `U_F` on its play (then there is no cell to read), or
/// once `until` has passed (checked per follower input: the exact coefficients can grow
/// long: one of multi-agent's maps took 5.8 s in a development build where most took
/// 0.4 s).
pub fn response_map(
    p: &Problem,
    maps: &AffineMaps,
    plan: &Sequence,
    c: &Sequence,
    rows: &[Row],
    until: Option<std::time::Instant>,
) -> Option<AffineResponse> {
    let (ml, mf) = (p.leader_inputs.len(), p.follower_inputs.len());
    let nv = p.horizon * mf;
    let mut cons = constraints(p, maps, rows);
    let mut model: Vec<Rat> = c.iter().flatten().cloned().collect();
    model.extend(plan.iter().flatten().cloned());
    if model.len() != nv + p.horizon * ml || !cons.iter().all(|k| k.holds(&model)) {
        return None;
    }
    // the follower's inputs from the last step back: a row at step t holds the inputs
    // before t, so the late inputs have the fewest rows
    let mut witness: Vec<(usize, Term)> = Vec::with_capacity(nv);
    for x in (0..nv).rev() {
        if Deadline(until).passed() || crate::interrupt::requested() {
            return None;
        }
        let w = eliminate(&mut cons, &mut model, x);
        witness.push((x, w));
    }
    // back-substitution, from the last eliminated (a term of the plan alone) on
    let mut resolved: BTreeMap<usize, Term> = BTreeMap::new();
    for (x, w) in witness.into_iter().rev() {
        // a follower input is resolved before any witness uses it; the plan's stay
        let mut out: Term = (BTreeMap::new(), w.1.clone());
        for (y, a) in &w.0 {
            let unit = (BTreeMap::from([(*y, Rat::one())]), Rat::zero());
            add_scaled(&mut out, resolved.get(y).unwrap_or(&unit), a);
        }
        resolved.insert(x, out);
    }
    let mut offset = vec![vec![Rat::zero(); mf]; p.horizon];
    let mut gains = Vec::new();
    for (x, (terms, k)) in resolved {
        let (s, j) = (x / mf, x % mf);
        offset[s][j] = k;
        let g: Vec<(Entry, Rat)> = terms
            .into_iter()
            .map(|(y, a)| {
                let y = y - nv;
                ((y / ml, y % ml), a)
            })
            .collect();
        if !g.is_empty() {
            gains.push(((s, j), g));
        }
    }
    Some(AffineResponse {
        offset,
        gains,
        rows: rows.to_vec(),
    })
}

/// Eliminates `x` from `cons`: its witness term (in the variables left), substituted in
/// every constraint that has `x`, with `model[x]` moved to the witness's value there
/// (every constraint still holds at the model).
fn eliminate(cons: &mut [Cons], model: &mut [Rat], x: usize) -> Term {
    // each constraint with `x` bounds it by `-(rest)/a`: the greatest lower and least
    // upper bound at the model, by their values there (the terms built for these two)
    let mut lower: Option<(Rat, usize)> = None;
    let mut upper: Option<(Rat, usize)> = None;
    for (n, k) in cons.iter().enumerate() {
        let Some(a) = k.terms.get(&x) else { continue };
        let at = &model[x] - k.value(model) / a;
        if a.is_positive() {
            if lower.as_ref().is_none_or(|(m, _)| &at > m) {
                lower = Some((at, n));
            }
        } else if upper.as_ref().is_none_or(|(m, _)| &at < m) {
            upper = Some((at, n));
        }
    }
    let bound = |(at, n): (Rat, usize)| {
        let k = &cons[n];
        let a = &k.terms[&x];
        let mut b: Term = (BTreeMap::new(), -&k.k / a);
        for (y, c) in &k.terms {
            if *y != x {
                b.0.insert(*y, -c / a);
            }
        }
        (at, b)
    };
    let (lower, upper) = (lower.map(bound), upper.map(bound));
    let half = Rat::new(1.into(), 2.into());
    let w: Term = match (lower, upper) {
        (Some((_, l)), Some((_, u))) => {
            let mut w = (BTreeMap::new(), Rat::zero());
            add_scaled(&mut w, &l, &half);
            add_scaled(&mut w, &u, &half);
            w
        }
        // one side only: the bound moved by its distance to the model's value
        (Some((at, mut b)), None) | (None, Some((at, mut b))) => {
            b.1 += &model[x] - at;
            b
        }
        (None, None) => (BTreeMap::new(), model[x].clone()),
    };
    let mut value = w.1.clone();
    for (y, a) in &w.0 {
        value += a * &model[*y];
    }
    model[x] = value;
    for k in cons.iter_mut() {
        let Some(a) = k.terms.remove(&x) else {
            continue;
        };
        let mut t: Term = (std::mem::take(&mut k.terms), k.k.clone());
        add_scaled(&mut t, &w, &a);
        k.terms = t.0;
        k.k = t.1;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64, d: i64) -> Rat {
        Rat::new(n.into(), d.into())
    }

    fn cons(terms: &[(usize, Rat)], k: Rat, strict: bool) -> Cons {
        Cons {
            terms: terms.iter().cloned().collect(),
            k,
            strict,
        }
    }

    #[test]
    fn a_variable_goes_to_the_midpoint_of_its_bounds_at_the_model() {
        // x ≥ y, x > 1/2, x ≤ 2 at the model x = 1, y = 0: the greatest lower bound
        // there is 1/2, the least upper 2, so x := 5/4, and every constraint still holds
        let mut cs = vec![
            cons(&[(0, q(1, 1)), (1, q(-1, 1))], q(0, 1), false),
            cons(&[(0, q(1, 1))], q(-1, 2), true),
            cons(&[(0, q(-1, 1))], q(2, 1), false),
        ];
        let mut model = vec![q(1, 1), q(0, 1)];
        let w = eliminate(&mut cs, &mut model, 0);
        assert!(w.0.is_empty());
        assert_eq!(w.1, q(5, 4));
        assert_eq!(model[0], q(5, 4));
        assert!(cs
            .iter()
            .all(|k| !k.terms.contains_key(&0) && k.holds(&model)));
        // the lower bound y then decides: x := (y + 2)/2 at y = 3/2 > 1/2
        let mut cs = vec![
            cons(&[(0, q(1, 1)), (1, q(-1, 1))], q(0, 1), false),
            cons(&[(0, q(1, 1))], q(-1, 2), true),
            cons(&[(0, q(-1, 1))], q(2, 1), false),
        ];
        let mut model = vec![q(7, 4), q(3, 2)];
        let w = eliminate(&mut cs, &mut model, 0);
        assert_eq!(w.0, BTreeMap::from([(1, q(1, 2))]));
        assert_eq!(w.1, q(1, 1));
        assert_eq!(model[0], q(7, 4));
        // one side only: the bound moved by its distance to the model's value
        let mut cs = vec![cons(&[(0, q(1, 1)), (1, q(-1, 1))], q(0, 1), true)];
        let mut model = vec![q(1, 1), q(0, 1)];
        let w = eliminate(&mut cs, &mut model, 0);
        assert_eq!(w, (BTreeMap::from([(1, q(1, 1))]), q(1, 1)));
        assert!(cs[0].holds(&model));
    }
}
