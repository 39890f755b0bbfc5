//! Lagrangian bounds and emptiness (Farkas) certificates over one path's polytope, with
//! the multipliers chosen so far.

use std::collections::HashMap;

use num_traits::{One, Zero};
use z3::ast::Real;
use z3::SatResult;

use super::at_plan::{box_min, supported, Live};
use super::Row;
use crate::dynamics::{AffineMaps, Sequence};
use crate::problem::Problem;
use crate::rational::numeral;
use crate::rational::Rat;
use crate::stl::Affine;

/// A bound linear in the leader's plan: `constant − Σ λ_i · μ_i(x̄[t_i])`, with `x̄` the
/// play of `(uL, 0)`. As a Lagrangian bound it bounds the follower's part `cᵀuF` of
/// one atom from below on one path; as an emptiness certificate, `> 0` proves that no
/// best response follows the path.
#[derive(Debug, Clone, PartialEq)]
pub struct Lagrange {
    /// `min_{uF∈U_F} (c − Σλ_i f_i)ᵀuF`.
    pub constant: Rat,
    /// `(row, λ_i)`, `λ_i > 0`.
    pub multipliers: Vec<(Row, Rat)>,
}

impl Lagrange {
    /// Its value at a plan.
    pub fn at(&self, maps: &AffineMaps, plan: &Sequence, m: usize) -> Rat {
        let zeros = vec![vec![Rat::zero(); m]; plan.len()];
        let mut v = self.constant.clone();
        for (row, l) in &self.multipliers {
            v -= l * row.mu.eval(&maps.state(row.t, plan, &zeros));
        }
        v
    }
}

/// The multipliers chosen so far.
#[derive(Debug, Clone, Default)]
pub struct Tightening {
    /// Per path, its emptiness certificates.
    pub empty: Vec<Vec<Lagrange>>,
    /// Per leader atom occurrence `(μ, t)`, per path, its Lagrangian bounds.
    pub bounds: HashMap<(Affine, usize), Vec<Vec<Lagrange>>>,
}

impl Tightening {
    /// No multipliers yet, for `paths` paths.
    pub fn new(paths: usize) -> Tightening {
        Tightening {
            empty: vec![Vec::new(); paths],
            bounds: HashMap::new(),
        }
    }
    /// Adds a bound for `(μ, t)` on path `k` (once).
    pub fn add_bound(&mut self, mu: &Affine, t: usize, k: usize, l: Lagrange) {
        let n = self.empty.len();
        let per = self
            .bounds
            .entry((mu.clone(), t))
            .or_insert_with(|| vec![Vec::new(); n]);
        if !per[k].contains(&l) {
            per[k].push(l);
        }
    }
    /// Adds an emptiness certificate for path `k` (once).
    pub fn add_empty(&mut self, k: usize, l: Lagrange) {
        if !self.empty[k].contains(&l) {
            self.empty[k].push(l);
        }
    }
}
/// A Lagrangian bound on `cᵀuF` (the follower's part of the atom `μ` at `t`, `c` its
/// influence) over one path's polytope, with multipliers from the LP dual at the plan the
/// `rows` were made live at ([`live`](super::live)). `None` when `U_F` is not a finite box
/// ([`supported`]), no row is live, or the LP has no optimum (the path is empty at this
/// plan: see [`emptiness`]).
pub fn bound(
    p: &Problem,
    rows: &[Live<'_>],
    atom: (&Affine, usize),
    c: &[Vec<Rat>],
) -> Option<Lagrange> {
    bound_in(Form::of(p), p, rows, atom, c)
}

/// [`bound`] with its LP in the given form.
pub(super) fn bound_in(
    form: Form,
    p: &Problem,
    rows: &[Live<'_>],
    atom: (&Affine, usize),
    c: &[Vec<Rat>],
) -> Option<Lagrange> {
    if !supported(&p.follower_set) || rows.is_empty() {
        return None;
    }
    let lambdas = match form {
        Form::State => primal_duals_in_state(p, rows, atom)?,
        Form::Inputs => primal_duals_in_inputs(p, rows, c)?,
    };
    Some(exact_bound(p, rows, c, &lambdas))
}

/// A Farkas certificate that no follower input in `U_F` follows the path at `plan`
/// (and, being linear in the plan, near it): `Some` only when its value at `plan` is
/// positive. `rows`: the path's rows made live at `plan`.
pub fn emptiness(
    p: &Problem,
    maps: &AffineMaps,
    rows: &[Live<'_>],
    plan: &Sequence,
) -> Option<Lagrange> {
    emptiness_in(Form::of(p), p, maps, rows, plan)
}

/// [`emptiness`] with its LP in the given form.
pub(super) fn emptiness_in(
    form: Form,
    p: &Problem,
    maps: &AffineMaps,
    rows: &[Live<'_>],
    plan: &Sequence,
) -> Option<Lagrange> {
    if !supported(&p.follower_set) {
        return None;
    }
    let l = match form {
        Form::State => farkas_in_state(p, rows)?,
        Form::Inputs => farkas_in_inputs(p, rows)?,
    };
    let m = p.follower_inputs.len();
    (l.at(maps, plan, m) > Rat::zero()).then_some(l)
}

/// How the robust step's LPs are written. Both are exact forms of the same LPs (the
/// state columns are determined by the inputs): the same optima, the same optimal duals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Form {
    /// In the follower's inputs alone: a row at step `t` reads all `t·m` earlier inputs
    /// (its influence `f_i`), `O(N²)` nonzeros per LP.
    Inputs,
    /// With the follower's part of the state as columns (costates in the Farkas LP):
    /// `O(N (n² + nm))`.
    State,
}

impl Form {
    /// The state form from horizon [`STATE_FORM_FROM`] on.
    pub(super) fn of(p: &Problem) -> Form {
        if p.horizon >= STATE_FORM_FROM {
            Form::State
        } else {
            Form::Inputs
        }
    }
}

/// The horizon from which the robust step's LPs are written in the follower's part of the
/// state ([`Form::State`]). Below it the LPs are small in either form, and the input
/// forms' multipliers are the ones the paper's horizon-25 cases were measured with
/// (case 1's end-game proof after their robust step: 24–33 s in six runs, 50–62 s in
/// four of five runs after the state forms'; DECISIONS "The state forms from horizon 50
/// on").
pub const STATE_FORM_FROM: usize = 50;

/// The horizon from which the Farkas LPs skip Z3's preprocessing (its `incremental`
/// mode). The preprocessing's `solve_eqs` substitutes each costate's definition into
/// the next, rebuilding the `O(N²)` terms the state form avoids: at 1,500 steps the
/// largest allocation live at the run's peak, 0.7 GB of 2.4 GB (docs/DECISIONS.md "The
/// Farkas LPs without Z3's preprocessing"). Below it the LPs are small, and their
/// multipliers are the ones the shipped problems were measured with.
pub const PLAIN_FARKAS_FROM: usize = 1_000;

/// The Farkas LPs' parameters: a 10 s limit and, from [`PLAIN_FARKAS_FROM`] on, no
/// preprocessing. One call sets both: each `set_params` of Z3's optimizer reads its
/// `incremental` flag afresh, default off, from the parameters it is given.
pub(super) fn farkas_params(p: &Problem) -> z3::Params {
    let mut prm = z3::Params::new();
    prm.set_u32("timeout", 10_000);
    if p.horizon >= PLAIN_FARKAS_FROM {
        prm.set_bool("incremental", true);
    }
    prm
}

/// The row duals of `min cᵀuF s.t. uF ∈ U_F, f_iᵀuF ≥ −n_i` from HiGHS, rounded to
/// rationals and clamped at 0. Floating point only *chooses* the multipliers: the
/// bound built from them ([`exact_bound`]) is exact and valid for any `λ ≥ 0`. `None`
/// when HiGHS does not find the optimum (e.g. the path is empty here).
///
/// The LP is written with the follower's part of the state as columns, `d[0] = 0`,
/// `d[t+1] = A d[t] + B_F uF[t]`, so a row is `μ_i`'s coefficients on `d[t_i]` and the
/// objective `μ`'s on `d[t]`: `O(N (n² + n m))` nonzeros. Written in the inputs alone
/// (`f_i`, each row reading every earlier input) it had `O(N²)`, and building and
/// presolving those dense LPs was nearly all of a long horizon's first iteration (on
/// `G[0,200] F[0,200] G[0,200]` over 600 steps, about 90 % of 98 s; DECISIONS "The
/// robust step's LPs in the state"). The two LPs have the same optimum and the same set
/// of optimal row duals.
///
/// A fresh model per call: re-solving one model per path from its last basis was 5×
/// faster at horizon 100, but its (degenerate) duals made the robust step at horizon 50
/// 4× slower (DECISIONS).
fn primal_duals_in_state(
    p: &Problem,
    rows: &[Live<'_>],
    atom: (&Affine, usize),
) -> Option<Vec<Rat>> {
    let set = &p.follower_set;
    let (m, n) = (p.follower_inputs.len(), p.state.len());
    let steps = atom
        .1
        .max(rows.iter().map(|(r, _, _)| r.t).max().unwrap_or(0));
    let f = crate::rational::to_f64;
    let mut pb = highs::RowProblem::default();
    let inputs = input_columns(&mut pb, set, steps, m, |_, _| 0.0);
    let mut parts = Vec::with_capacity(steps * n);
    for t in 1..=steps {
        for k in 0..n {
            let cost = if t == atom.1 {
                f(&atom.0.coefs[k])
            } else {
                0.0
            };
            parts.push(pb.add_column(cost, f64::NEG_INFINITY..=f64::INFINITY));
        }
    }
    // d[t]'s k-th entry (t ≥ 1; d[0] = 0 has no column)
    let d = |t: usize, k: usize| parts[(t - 1) * n + k];
    let on = |mu: &Affine, t: usize| -> Vec<(highs::Col, f64)> {
        if t == 0 {
            return Vec::new();
        }
        let nonzero = mu.coefs.iter().enumerate().filter(|(_, a)| !a.is_zero());
        nonzero.map(|(k, a)| (d(t, k), f(a))).collect()
    };
    // the path's rows first: their duals are the first `rows.len()`
    for (row, nominal, _) in rows {
        pb.add_row(-f(nominal)..=f64::INFINITY, on(&row.mu, row.t));
    }
    for t in 0..steps {
        for k in 0..n {
            let mut coefs = vec![(d(t + 1, k), 1.0)];
            if t > 0 {
                let a = (0..n).filter(|&l| !p.a[(k, l)].is_zero());
                coefs.extend(a.map(|l| (d(t, l), -f(&p.a[(k, l)]))));
            }
            let b = (0..m).filter(|&j| !p.b_follower[(k, j)].is_zero());
            coefs.extend(b.map(|j| (inputs[t * m + j], -f(&p.b_follower[(k, j)]))));
            pb.add_row(0.0..=0.0, &coefs);
        }
    }
    row_duals(pb, rows.len())
}

/// [`primal_duals_in_state`] with the LP written in the follower's inputs alone
/// ([`Form::Inputs`]).
fn primal_duals_in_inputs(p: &Problem, rows: &[Live<'_>], c: &[Vec<Rat>]) -> Option<Vec<Rat>> {
    let m = p.follower_inputs.len();
    let steps = c
        .len()
        .max(rows.iter().map(|(r, _, _)| r.t).max().unwrap_or(0));
    let f = crate::rational::to_f64;
    let mut pb = highs::RowProblem::default();
    let cost = |s: usize, j: usize| c.get(s).map_or(0.0, |r| f(&r[j]));
    let cols = input_columns(&mut pb, &p.follower_set, steps, m, cost);
    for (_, nominal, fi) in rows {
        let coefs: Vec<(highs::Col, f64)> = fi
            .iter()
            .enumerate()
            .flat_map(|(s, r)| r.iter().enumerate().map(move |(j, k)| (s, j, k)))
            .filter(|(_, _, k)| !k.is_zero())
            .map(|(s, j, k)| (cols[s * m + j], f(k)))
            .collect();
        pb.add_row(-f(nominal)..=f64::INFINITY, &coefs);
    }
    row_duals(pb, rows.len())
}

/// A column per follower input and step `s < steps`, bounded by `U_F`'s box, with cost
/// `cost(s, j)`; in the order `s * m + j`.
fn input_columns(
    pb: &mut highs::RowProblem,
    set: &crate::problem::LinearSet,
    steps: usize,
    m: usize,
    cost: impl Fn(usize, usize) -> f64,
) -> Vec<highs::Col> {
    let f = crate::rational::to_f64;
    let mut cols = Vec::with_capacity(steps * m);
    for s in 0..steps {
        for j in 0..m {
            let lo = set.lower[j].as_ref().map_or(f64::NEG_INFINITY, f);
            let hi = set.upper[j].as_ref().map_or(f64::INFINITY, f);
            cols.push(pb.add_column(cost(s, j), lo..=hi));
        }
    }
    cols
}

/// HiGHS's optimum of `pb` and the duals of its first `rows` rows, on the 2⁻³⁰ grid
/// (small numbers for Z3) and clamped at 0 (`λ ≥ 0` by construction). `None` when HiGHS
/// finds no optimum.
fn row_duals(pb: highs::RowProblem, rows: usize) -> Option<Vec<Rat>> {
    let mut model = highs::Model::try_new(pb).ok()?;
    model.make_quiet();
    model.try_set_option("threads", 1).ok()?;
    let solved = model.try_solve().ok()?;
    if solved.status() != highs::HighsModelStatus::Optimal {
        return None;
    }
    let sol = solved.get_solution();
    let duals = sol.dual_rows().get(..rows)?;
    let grid = |y: f64| {
        let scaled = (y.max(0.0) * 1_073_741_824.0).round();
        if scaled.is_finite() {
            Rat::new(
                num_bigint::BigInt::from(scaled as i64),
                num_bigint::BigInt::from(1_073_741_824i64),
            )
        } else {
            Rat::zero()
        }
    };
    Some(duals.iter().map(|&y| grid(y)).collect())
}

/// The exact Lagrangian bound for given multipliers `λ ≥ 0`.
fn exact_bound(p: &Problem, rows: &[Live<'_>], c: &[Vec<Rat>], lambdas: &[Rat]) -> Lagrange {
    let m = p.follower_inputs.len();
    let steps = c
        .len()
        .max(rows.iter().map(|(r, _, _)| r.t).max().unwrap_or(0));
    let mut combined: Vec<Vec<Rat>> = (0..steps)
        .map(|s| c.get(s).cloned().unwrap_or_else(|| vec![Rat::zero(); m]))
        .collect();
    let mut multipliers = Vec::new();
    for ((row, _, f), l) in rows.iter().zip(lambdas) {
        if l <= &Rat::zero() {
            continue;
        }
        for (s, r) in f.iter().enumerate() {
            for (j, k) in r.iter().enumerate() {
                combined[s][j] -= l * k;
            }
        }
        multipliers.push(((*row).clone(), l.clone()));
    }
    Lagrange {
        constant: box_min(&p.follower_set, &combined),
        multipliers,
    }
}

/// `max_{λ≥0, Σλ_i=1} min_{U_F}(−Σλ_i f_i)ᵀuF − Σλ_i n_i`, exactly by Z3 over the
/// box's separable inner minimum (positive: no input in `U_F` meets every row); the
/// constant is recomputed exactly from the multipliers read back.
///
/// `Σλ_i f_i` is written through costates, `p[t] = Aᵀ p[t+1] + Σ_{t_i = t} λ_i μ_i`
/// (`p` past the last row's step zero), whose step-`s` part is `B_Fᵀ p[s+1]`: `O(N n)`
/// variables and `O(N (n² + nm))` terms, where summing the rows' influences had
/// `O(N²)` (the rows over the inputs alone; 16 s of a 1,500-step first iteration). Each
/// costate is tied to its expression by two inequalities, which the optimizer's
/// preprocessing does not substitute back (it solves equalities).
fn farkas_in_state(p: &Problem, rows: &[Live<'_>]) -> Option<Lagrange> {
    if rows.is_empty() {
        return None;
    }
    let set = &p.follower_set;
    let (m, n) = (p.follower_inputs.len(), p.state.len());
    let steps = rows.iter().map(|(r, _, _)| r.t).max().unwrap_or(0);
    let q = |r: &Rat| Real::from_big_rational(r);
    let zero = q(&Rat::zero());
    let lambdas: Vec<Real> = (0..rows.len())
        .map(|i| Real::new_const(format!("lagrange_l{i}")))
        .collect();
    let opt = crate::z3opt::optimizer();
    let mut objective: Vec<Real> = Vec::new();
    for (i, (_, nominal, _)) in rows.iter().enumerate() {
        opt.assert(lambdas[i].ge(&zero));
        objective.push(Real::mul(&[q(&-nominal.clone()), lambdas[i].clone()]));
    }
    opt.assert(Real::add(&lambdas).eq(q(&Rat::one())));
    let mut at: Vec<Vec<usize>> = vec![Vec::new(); steps + 1];
    for (i, (row, _, _)) in rows.iter().enumerate() {
        at[row.t].push(i);
    }
    // costates p[t], t = steps down to 1 (p[steps + 1] = 0)
    let mut next: Option<Vec<Real>> = None;
    let mut parts_at: Vec<Option<Vec<Real>>> = vec![None; steps + 1];
    for t in (1..=steps).rev() {
        let here: Vec<Real> = (0..n)
            .map(|k| {
                let mut parts = Vec::new();
                if let Some(nx) = &next {
                    for (l, x) in nx.iter().enumerate() {
                        let a = &p.a[(l, k)];
                        if !a.is_zero() {
                            parts.push(Real::mul(&[q(a), x.clone()]));
                        }
                    }
                }
                for &i in &at[t] {
                    let c = &rows[i].0.mu.coefs[k];
                    if !c.is_zero() {
                        parts.push(Real::mul(&[q(c), lambdas[i].clone()]));
                    }
                }
                let v = Real::new_const(format!("lagrange_p{t}_{k}"));
                let e = if parts.is_empty() {
                    zero.clone()
                } else {
                    Real::add(&parts)
                };
                opt.assert(v.le(&e));
                opt.assert(v.ge(&e));
                v
            })
            .collect();
        parts_at[t] = Some(here.clone());
        next = Some(here);
    }
    for s in 0..steps {
        let Some(ps) = &parts_at[s + 1] else { continue };
        for j in 0..m {
            // the step-s coefficient of −Σλ_i f_i: −(B_Fᵀ p[s+1])_j
            let parts: Vec<Real> = (0..n)
                .filter(|&k| !p.b_follower[(k, j)].is_zero())
                .map(|k| Real::mul(&[q(&-p.b_follower[(k, j)].clone()), ps[k].clone()]))
                .collect();
            if parts.is_empty() {
                continue;
            }
            let coef = Real::add(&parts);
            let w = Real::new_const(format!("lagrange_w{s}_{j}"));
            for end in [&set.lower[j], &set.upper[j]].into_iter().flatten() {
                opt.assert(w.le(Real::mul(&[coef.clone(), q(end)])));
            }
            objective.push(w);
        }
    }
    opt.maximize(&Real::add(&objective));
    opt.set_params(&farkas_params(p));
    if opt.check(&[]) != SatResult::Sat {
        return None;
    }
    // a finite optimum only (unbounded: no input follows the rows here)
    numeral(&opt.get_upper(0)?.to_string())?;
    let model = opt.get_model()?;
    read_back(p, rows, &model, &lambdas)
}

/// [`farkas_in_state`] summing the rows' influences `f_i` over the inputs
/// ([`Form::Inputs`]).
fn farkas_in_inputs(p: &Problem, rows: &[Live<'_>]) -> Option<Lagrange> {
    if rows.is_empty() {
        return None;
    }
    let set = &p.follower_set;
    let m = p.follower_inputs.len();
    let steps = rows.iter().map(|(r, _, _)| r.t).max().unwrap_or(0);
    let q = |r: &Rat| Real::from_big_rational(r);
    let zero = q(&Rat::zero());
    let lambdas: Vec<Real> = (0..rows.len())
        .map(|i| Real::new_const(format!("lagrange_l{i}")))
        .collect();
    let opt = crate::z3opt::optimizer();
    let mut objective: Vec<Real> = Vec::new();
    for (i, (_, nominal, _)) in rows.iter().enumerate() {
        opt.assert(lambdas[i].ge(&zero));
        objective.push(Real::mul(&[q(&-nominal.clone()), lambdas[i].clone()]));
    }
    opt.assert(Real::add(&lambdas).eq(q(&Rat::one())));
    for s in 0..steps {
        for j in 0..m {
            let mut parts = vec![zero.clone()];
            for (i, (_, _, f)) in rows.iter().enumerate() {
                if let Some(k) = f.get(s).map(|r| &r[j]) {
                    if !k.is_zero() {
                        parts.push(Real::mul(&[q(&-k.clone()), lambdas[i].clone()]));
                    }
                }
            }
            if parts.len() == 1 {
                continue;
            }
            let coef = Real::add(&parts);
            let w = Real::new_const(format!("lagrange_w{s}_{j}"));
            for end in [&set.lower[j], &set.upper[j]].into_iter().flatten() {
                opt.assert(w.le(Real::mul(&[coef.clone(), q(end)])));
            }
            objective.push(w);
        }
    }
    opt.maximize(&Real::add(&objective));
    opt.set_params(&farkas_params(p));
    if opt.check(&[]) != SatResult::Sat {
        return None;
    }
    // a finite optimum only (unbounded: no input follows the rows here)
    numeral(&opt.get_upper(0)?.to_string())?;
    let model = opt.get_model()?;
    read_back(p, rows, &model, &lambdas)
}

/// A Farkas certificate from the optimum's multipliers, its constant recomputed exactly
/// from them ([`exact_bound`]). `None` when a multiplier is negative or all are zero.
fn read_back(
    p: &Problem,
    rows: &[Live<'_>],
    model: &z3::Model,
    lambdas: &[Real],
) -> Option<Lagrange> {
    let mut ls = Vec::with_capacity(lambdas.len());
    for l in lambdas {
        let l = numeral(&model.eval(l, true)?.to_string())?;
        if l < Rat::zero() {
            return None;
        }
        ls.push(l);
    }
    let l = exact_bound(p, rows, &[], &ls);
    (!l.multipliers.is_empty()).then_some(l)
}
