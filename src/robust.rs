//! Robust restrictions of the synthesis problem: sufficient conditions, linear in the
//! leader's inputs, under which a plan keeps the leader spec against *every* best
//! response. They never give a bound (they are restrictions, not relaxations); their
//! plans are judged by the exact checker like every other plan.
//!
//! The dynamics are affine, so on the play of `(uL, uF)` an atom is
//! `μ(x[t]) = μ(x̄[t]) + cᵀuF`, with `x̄` the play of `(uL, 0)` and `c` the follower's
//! influence on `μ` at `t` (from the maps `Γᶠ`). Two lower bounds on `cᵀuF`:
//!
//! - **reach**: `min_{uF∈U_F} cᵀuF`, a constant (the follower's worst push over its
//!   whole input set; [`crate::encode::Encoder::follower_reach`]);
//! - **Lagrangian, per path**: a best response satisfies the follower spec, so it
//!   follows one of the spec's *paths* (the terms of its disjunctive normal form,
//!   [`Paths`]: which step each `F` picks, …): it satisfies every row
//!   `g_i(uL, uF) = n_i(uL) + f_iᵀuF ≥ 0` of that path and of admissibility. For
//!   multipliers `λ ≥ 0`, weak duality gives, for every such `uF`,
//!   `cᵀuF ≥ min_{uF∈U_F} (c − Σλ_i f_i)ᵀuF − Σ λ_i n_i(uL)`: affine in `uL` for fixed
//!   `λ`, and equal to the exact minimum over the path's polytope at the plan whose LP
//!   dual gave `λ` ([`bound`]). A path no best response can follow is discharged by a
//!   Farkas certificate of the same shape, `min_{U_F}(−Σλ_i f_i)ᵀuF − Σλ_i n_i(uL) > 0`
//!   ([`emptiness`]). This is how the follower's own task pins down what it can do to
//!   the leader.
//!
//! Substituting a bound for `cᵀuF` in every atom of the leader's NNF formula (monotone
//! in its atoms) — the reach, or on every path a Lagrangian bound or an emptiness
//! certificate — gives a formula over `uL` alone that implies the leader spec, shifted
//! by the margin, on the play of every best response ([`crate::encode::Margin::Robust`]).
//! Multipliers are fixed numbers: the LPs that choose them run at given plans, and any
//! `λ ≥ 0` gives a valid bound, so their optimality is never trusted.

use std::collections::HashMap;

use num_traits::{One, Zero};
use z3::ast::Real;
use z3::{Optimize, SatResult};

use crate::dynamics::{AffineMaps, Sequence};
use crate::problem::{LinearSet, Problem};
use crate::rational::numeral;
use crate::rational::Rat;
use crate::stl::{Affine, Core};

/// One linear condition on a play: `μ(x[t]) ≥ 0` (strict rows are relaxed to `≥`,
/// which only weakens what they imply).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Row {
    /// The affine function of the state.
    pub mu: Affine,
    /// The time step.
    pub t: usize,
}

/// Most follower paths enumerated; beyond it, one path: the spec's conjunctive
/// skeleton (the rows every satisfying play meets).
pub const MAX_PATHS: usize = 64;

/// The follower spec's paths, each with the admissibility rows (X at every step).
#[derive(Debug, Clone, Default)]
pub struct Paths {
    /// Rows per path (deduplicated), admissibility rows last.
    pub paths: Vec<Vec<Row>>,
    /// Whether `paths` is the DNF (false: the skeleton stands for every path).
    pub exact: bool,
}

impl Paths {
    /// The paths of `p`'s follower spec.
    pub fn new(p: &Problem) -> Paths {
        let admissible = admissibility(p);
        let (mut paths, exact) = match dnf(p.follower.nnf.core(), 0) {
            Some(ps) if !ps.is_empty() => (ps, true),
            _ => {
                let mut rows = Vec::new();
                necessary(p.follower.nnf.core(), 0, &mut rows);
                (vec![rows], false)
            }
        };
        for path in &mut paths {
            path.extend(admissible.iter().cloned());
            let mut seen = std::collections::HashSet::new();
            path.retain(|r| r.t > 0 && seen.insert(r.clone()));
        }
        Paths { paths, exact }
    }
}

fn admissibility(p: &Problem) -> Vec<Row> {
    let n = p.n();
    let mut rows = Vec::new();
    for t in 1..=p.horizon {
        for (i, (lo, hi)) in p.state_set.lower.iter().zip(&p.state_set.upper).enumerate() {
            let unit = |k: Rat| {
                let mut coefs = vec![Rat::zero(); n];
                coefs[i] = k;
                coefs
            };
            if let Some(lo) = lo {
                rows.push(Row {
                    mu: Affine {
                        coefs: unit(Rat::one()),
                        constant: -lo.clone(),
                    },
                    t,
                });
            }
            if let Some(hi) = hi {
                rows.push(Row {
                    mu: Affine {
                        coefs: unit(-Rat::one()),
                        constant: hi.clone(),
                    },
                    t,
                });
            }
        }
        for c in &p.state_set.constraints {
            rows.push(Row {
                mu: Affine {
                    coefs: c.coefs.clone(),
                    constant: c.constant.clone(),
                },
                t,
            });
        }
    }
    rows
}

/// The DNF of an NNF formula at time `t`, as row sets; `None` past [`MAX_PATHS`].
fn dnf(f: &Core, t: usize) -> Option<Vec<Vec<Row>>> {
    let all = |parts: Vec<Vec<Vec<Row>>>| -> Option<Vec<Vec<Row>>> {
        let mut acc: Vec<Vec<Row>> = vec![Vec::new()];
        for part in parts {
            let mut next = Vec::new();
            for a in &acc {
                for b in &part {
                    let mut c = a.clone();
                    c.extend(b.iter().cloned());
                    next.push(c);
                }
            }
            if next.len() > MAX_PATHS {
                return None;
            }
            acc = next;
        }
        Some(acc)
    };
    let any = |parts: Vec<Vec<Vec<Row>>>| -> Option<Vec<Vec<Row>>> {
        let out: Vec<Vec<Row>> = parts.into_iter().flatten().collect();
        (out.len() <= MAX_PATHS).then_some(out)
    };
    match f {
        Core::True => Some(vec![Vec::new()]),
        Core::False => Some(Vec::new()),
        Core::Atom { mu, .. } => Some(vec![vec![Row { mu: mu.clone(), t }]]),
        // not in NNF: no paths to offer
        Core::Not(_) => None,
        Core::And(gs) => all(gs.iter().map(|g| dnf(g, t)).collect::<Option<_>>()?),
        Core::Or(gs) => any(gs.iter().map(|g| dnf(g, t)).collect::<Option<_>>()?),
        Core::Always(iv, g) => all((t + iv.a..=t + iv.b)
            .map(|u| dnf(g, u))
            .collect::<Option<_>>()?),
        Core::Eventually(iv, g) => any((t + iv.a..=t + iv.b)
            .map(|u| dnf(g, u))
            .collect::<Option<_>>()?),
        Core::Until(iv, a, g) => {
            let mut opts = Vec::new();
            for u in t + iv.a..=t + iv.b {
                let mut parts = vec![dnf(g, u)?];
                for v in t..=u {
                    parts.push(dnf(a, v)?);
                }
                opts.push(all(parts)?);
            }
            any(opts)
        }
        Core::Release(iv, a, g) => {
            let mut conds = Vec::new();
            for u in t + iv.a..=t + iv.b {
                let mut parts = vec![dnf(g, u)?];
                for v in t..=u {
                    parts.push(dnf(a, v)?);
                }
                conds.push(any(parts)?);
            }
            all(conds)
        }
    }
}

fn necessary(f: &Core, t: usize, out: &mut Vec<Row>) {
    match f {
        Core::Atom { mu, .. } => out.push(Row { mu: mu.clone(), t }),
        Core::And(gs) => gs.iter().for_each(|g| necessary(g, t, out)),
        Core::Always(iv, g) => (t + iv.a..=t + iv.b).for_each(|u| necessary(g, u, out)),
        Core::Eventually(iv, g) if iv.a == iv.b => necessary(g, t + iv.a, out),
        Core::Until(iv, a, _) => (t..=t + iv.a).for_each(|u| necessary(a, u, out)),
        _ => {}
    }
}

/// The follower's influence on `μ(x[t])`: per step `s < t`, per follower input,
/// `(aᵀΓᶠ_{t,s})_j`.
pub fn influence(maps: &AffineMaps, mu: &Affine, t: usize) -> Vec<Vec<Rat>> {
    (0..t)
        .map(|s| {
            let g = maps.gamma_follower(t, s);
            (0..g.ncols())
                .map(|j| {
                    let mut v = Rat::zero();
                    for (i, a) in mu.coefs.iter().enumerate() {
                        v += a * &g[(i, j)];
                    }
                    v
                })
                .collect()
        })
        .collect()
}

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

/// Every atom occurrence `(t, μ)` of a formula evaluated at time `t`.
pub fn occurrences(f: &Core, t: usize, out: &mut Vec<(usize, Affine)>) {
    match f {
        Core::True | Core::False => {}
        Core::Atom { mu, .. } => {
            if !out.iter().any(|(u, m)| *u == t && m == mu) {
                out.push((t, mu.clone()));
            }
        }
        Core::Not(g) => occurrences(g, t, out),
        Core::And(gs) | Core::Or(gs) => gs.iter().for_each(|g| occurrences(g, t, out)),
        Core::Eventually(iv, g) | Core::Always(iv, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| occurrences(g, u, out))
        }
        Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
            (t + iv.a..=t + iv.b).for_each(|u| occurrences(g, u, out));
            (t..=t + iv.b).for_each(|u| occurrences(a, u, out));
        }
    }
}

/// The atom occurrences of `f` at `t` that decide its robustness on `trace`: every
/// conjunct, and of each disjunction (`∨`, `F`) only the disjunct of the largest
/// robustness there (the first of equals); `U` and `R` whole, as [`occurrences`] does.
/// A subset of [`occurrences`]: where it is too many to bound them all, the robust step's
/// first try bounds these (DECISIONS "The robust step's local search").
pub fn skeleton(f: &Core, trace: &[Vec<Rat>], t: usize, out: &mut Vec<(usize, Affine)>) {
    fn best<'f>(trace: &[Vec<Rat>], options: Vec<(&'f Core, usize)>) -> Option<(&'f Core, usize)> {
        options
            .into_iter()
            .map(|(g, u)| (crate::stl::robustness(g, trace, u).ok(), g, u))
            .reduce(|a, b| if b.0 > a.0 { b } else { a })
            .map(|(_, g, u)| (g, u))
    }
    match f {
        Core::True | Core::False => {}
        Core::Atom { .. } | Core::Not(_) | Core::Until(..) | Core::Release(..) => {
            occurrences(f, t, out)
        }
        Core::And(gs) => gs.iter().for_each(|g| skeleton(g, trace, t, out)),
        Core::Always(iv, g) => (t + iv.a..=t + iv.b).for_each(|u| skeleton(g, trace, u, out)),
        Core::Or(gs) => {
            if let Some((g, u)) = best(trace, gs.iter().map(|g| (g, t)).collect()) {
                skeleton(g, trace, u, out)
            }
        }
        Core::Eventually(iv, g) => {
            if let Some((g, u)) = best(trace, (t + iv.a..=t + iv.b).map(|u| (&**g, u)).collect()) {
                skeleton(g, trace, u, out)
            }
        }
    }
}

/// Whether the Lagrangian bounds support `U_F`: a box with finite ends and no extra
/// constraints (the inner minimum is then separable in closed form).
pub fn supported(set: &LinearSet) -> bool {
    set.constraints.is_empty()
        && set.lower.iter().all(Option::is_some)
        && set.upper.iter().all(Option::is_some)
}

/// `min_{uF∈U_F} cᵀuF` over a finite box (steps past `c`'s end count as zero).
pub fn box_min(set: &LinearSet, c: &[Vec<Rat>]) -> Rat {
    box_range(set, c).0
}

/// `(min, max)` of `cᵀuF` over a finite box `U_F` (per step, separable).
pub fn box_range(set: &LinearSet, c: &[Vec<Rat>]) -> (Rat, Rat) {
    let (mut lo, mut hi) = (Rat::zero(), Rat::zero());
    for row in c {
        for (j, k) in row.iter().enumerate() {
            if let (Some(a), Some(b)) = (&set.lower[j], &set.upper[j]) {
                let (x, y) = (k * a, k * b);
                if x < y {
                    lo += x;
                    hi += y;
                } else {
                    lo += y;
                    hi += x;
                }
            }
        }
    }
    (lo, hi)
}

/// A row at a plan: the row, its nominal value, the follower's influence on it.
pub type Live<'r> = (&'r Row, Rat, Influence);

/// A row's influence, per step and follower input (shared between the paths).
pub type Influence = std::sync::Arc<Vec<Vec<Rat>>>;

/// The follower's influence and nominal value of each row at `plan`, for the rows the
/// follower can push below zero from `U_F` (the others never bind).
pub fn live<'r>(p: &Problem, maps: &AffineMaps, rows: &'r [Row], plan: &Sequence) -> Vec<Live<'r>> {
    AtPlan::new(p, maps, plan).live(p, rows)
}

/// The rows of the follower's paths read at one plan: the play of `(uL, 0)` computed
/// once, and each row's influence once (the admissibility rows repeat on every path;
/// reading them per path and per step took 11 s of h100's robust step).
pub struct AtPlan<'m> {
    maps: &'m AffineMaps,
    /// `x̄[0..=N]`, the play of `(uL, 0)`.
    states: Vec<Vec<Rat>>,
    /// Per row, its influence and the least value of it over `U_F`.
    influence: HashMap<Row, (Influence, Rat)>,
}

impl<'m> AtPlan<'m> {
    /// The play of `(plan, 0)`.
    pub fn new(p: &Problem, maps: &'m AffineMaps, plan: &Sequence) -> AtPlan<'m> {
        let zeros = vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon];
        let states = crate::dynamics::simulate(p, plan, &zeros).unwrap_or_else(|_| {
            (0..=p.horizon)
                .map(|t| maps.state(t, plan, &zeros))
                .collect()
        });
        AtPlan {
            maps,
            states,
            influence: HashMap::new(),
        }
    }

    /// `x̄[t]`, the state of the play of `(uL, 0)` at `t`.
    pub fn state(&self, t: usize) -> &[Rat] {
        &self.states[t]
    }

    /// `x̄[0..=N]`.
    pub fn states(&self) -> &[Vec<Rat>] {
        &self.states
    }

    /// [`live`], with the influences cached.
    pub fn live<'r>(&mut self, p: &Problem, rows: &'r [Row]) -> Vec<Live<'r>> {
        rows.iter()
            .filter_map(|row| {
                let maps = self.maps;
                let (f, least) = self.influence.entry(row.clone()).or_insert_with(|| {
                    let f = influence(maps, &row.mu, row.t);
                    let least = box_min(&p.follower_set, &f);
                    (std::sync::Arc::new(f), least)
                });
                let nominal = row.mu.eval(&self.states[row.t]);
                (&nominal + &*least < Rat::zero()).then(|| (row, nominal, f.clone()))
            })
            .collect()
    }
}

/// A Lagrangian bound on `cᵀuF` (the follower's part of an atom) over one path's
/// polytope, with multipliers from the LP dual at the plan the `rows` were made live
/// at ([`live`]). `None` when `U_F` is not a finite box ([`supported`]), no row is
/// live, or the LP has no optimum (the path is empty at this plan: see [`emptiness`]).
pub fn bound(p: &Problem, rows: &[Live<'_>], c: &[Vec<Rat>]) -> Option<Lagrange> {
    if !supported(&p.follower_set) || rows.is_empty() {
        return None;
    }
    let lambdas = primal_duals(p, rows, c)?;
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
    if !supported(&p.follower_set) {
        return None;
    }
    let l = farkas(p, rows)?;
    let m = p.follower_inputs.len();
    (l.at(maps, plan, m) > Rat::zero()).then_some(l)
}

/// The row duals of `min cᵀuF s.t. uF ∈ U_F, f_iᵀuF ≥ −n_i` from HiGHS, rounded to
/// rationals and clamped at 0. Floating point only *chooses* the multipliers: the
/// bound built from them ([`exact_bound`]) is exact and valid for any `λ ≥ 0`. `None`
/// when HiGHS does not find the optimum (e.g. the path is empty here). A fresh model
/// per call: re-solving one model per path from its last basis was 5× faster at
/// horizon 100, but its (degenerate) duals made the robust step at horizon 50 4× slower
/// (DECISIONS).
fn primal_duals(p: &Problem, rows: &[Live<'_>], c: &[Vec<Rat>]) -> Option<Vec<Rat>> {
    let set = &p.follower_set;
    let m = p.follower_inputs.len();
    let steps = c
        .len()
        .max(rows.iter().map(|(r, _, _)| r.t).max().unwrap_or(0));
    let f = crate::rational::to_f64;
    let mut pb = highs::RowProblem::default();
    let mut cols = Vec::with_capacity(steps * m);
    for s in 0..steps {
        for j in 0..m {
            let cost = c.get(s).map_or(0.0, |r| f(&r[j]));
            let lo = set.lower[j].as_ref().map_or(f64::NEG_INFINITY, f);
            let hi = set.upper[j].as_ref().map_or(f64::INFINITY, f);
            cols.push(pb.add_column(cost, lo..=hi));
        }
    }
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
    let mut model = highs::Model::try_new(pb).ok()?;
    model.make_quiet();
    model.try_set_option("threads", 1).ok()?;
    let solved = model.try_solve().ok()?;
    if solved.status() != highs::HighsModelStatus::Optimal {
        return None;
    }
    let sol = solved.get_solution();
    Some(
        sol.dual_rows()
            .iter()
            .map(|&y| {
                // 2⁻³⁰ grid: small numbers for Z3, and λ ≥ 0 by construction
                let scaled = (y.max(0.0) * 1_073_741_824.0).round();
                if scaled.is_finite() {
                    Rat::new(
                        num_bigint::BigInt::from(scaled as i64),
                        num_bigint::BigInt::from(1_073_741_824i64),
                    )
                } else {
                    Rat::zero()
                }
            })
            .collect(),
    )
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
fn farkas(p: &Problem, rows: &[Live<'_>]) -> Option<Lagrange> {
    let c: &[Vec<Rat>] = &[];
    let normalize = true;
    if rows.is_empty() {
        return None;
    }
    let set = &p.follower_set;
    let m = p.follower_inputs.len();
    let steps = c
        .len()
        .max(rows.iter().map(|(r, _, _)| r.t).max().unwrap_or(0));
    let q = |r: &Rat| Real::from_big_rational(r);
    let zero = q(&Rat::zero());
    let lambdas: Vec<Real> = (0..rows.len())
        .map(|i| Real::new_const(format!("lagrange_l{i}")))
        .collect();
    let opt = Optimize::new();
    let mut objective: Vec<Real> = Vec::new();
    for (i, (_, nominal, _)) in rows.iter().enumerate() {
        opt.assert(lambdas[i].ge(&zero));
        objective.push(Real::mul(&[q(&-nominal.clone()), lambdas[i].clone()]));
    }
    if normalize {
        opt.assert(Real::add(&lambdas).eq(q(&Rat::one())));
    }
    for s in 0..steps {
        for j in 0..m {
            let mut parts = vec![q(&c.get(s).map_or_else(Rat::zero, |r| r[j].clone()))];
            for (i, (_, _, f)) in rows.iter().enumerate() {
                if let Some(k) = f.get(s).map(|r| &r[j]) {
                    if !k.is_zero() {
                        parts.push(Real::mul(&[q(&-k.clone()), lambdas[i].clone()]));
                    }
                }
            }
            if parts.len() == 1 && c.get(s).is_none_or(|r| r[j].is_zero()) {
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
    let mut prm = z3::Params::new();
    prm.set_u32("timeout", 10_000);
    opt.set_params(&prm);
    if opt.check(&[]) != SatResult::Sat {
        return None;
    }
    // a finite optimum only (unbounded: no input follows the rows here)
    numeral(&opt.get_upper(0)?.to_string())?;
    let model = opt.get_model()?;
    let mut multipliers = Vec::new();
    let mut combined: Vec<Vec<Rat>> = (0..steps)
        .map(|s| c.get(s).cloned().unwrap_or_else(|| vec![Rat::zero(); m]))
        .collect();
    for (i, (row, _, f)) in rows.iter().enumerate() {
        let l = numeral(&model.eval(&lambdas[i], true)?.to_string())?;
        if l < Rat::zero() {
            return None;
        }
        if l.is_zero() {
            continue;
        }
        for (s, r) in f.iter().enumerate() {
            for (j, k) in r.iter().enumerate() {
                combined[s][j] -= &l * k;
            }
        }
        multipliers.push(((*row).clone(), l));
    }
    if normalize && multipliers.is_empty() {
        return None;
    }
    Some(Lagrange {
        constant: box_min(set, &combined),
        multipliers,
    })
}

/// A counterexample generalized to the follower sequences it stands for: the response
/// `base` to the plan it refuted, moved with the leader's plan so that the rows of its
/// path that were tight stay tight. For a plan `uL`,
/// `c(uL)[s][j] = base[s][j] + Σ_r D[(s,j)][r] · (μ_r(x̄[t_r]) − n_r)` on the pivot inputs
/// (`x̄` the play of `(uL, 0)`, `n_r` its value at `at`), `base` elsewhere. The follower
/// keeps pushing where it pushed, and re-aims where its task forced it to aim. Any
/// function of the plan is a follower sequence, so "if `c(uL)` is a best response, the
/// leader spec holds on its play" is a valid constraint of the relaxation; the premise
/// (in `U_F`, admissible, the follower spec) is encoded with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// The counterexample.
    pub base: Sequence,
    /// The rows kept tight, with their nominal values at the plan.
    pub rows: Vec<(Row, Rat)>,
    /// Per pivot input `(s, j)`, its coefficient per row.
    pub pivots: Vec<((usize, usize), Vec<Rat>)>,
}

/// The [`Tracking`] of a counterexample `response` to `plan`: the path it follows with
/// the fewest tight rows, a maximal independent set of those rows, and as many pivot
/// inputs (inputs strictly inside `U_F` first, then those at a bound), by exact
/// Gauss–Jordan elimination. `None` when no row is tight (the response is then as
/// good as a fixed candidate) or the path is not found.
pub fn tracking(
    p: &Problem,
    maps: &AffineMaps,
    paths: &Paths,
    plan: &Sequence,
    response: &Sequence,
) -> Option<Tracking> {
    let m = p.follower_inputs.len();
    let zeros = vec![vec![Rat::zero(); m]; p.horizon];
    let value = |row: &Row, uf: &Sequence| row.mu.eval(&maps.state(row.t, plan, uf));
    // the followed path with the fewest tight rows
    let mut chosen: Option<Vec<&Row>> = None;
    for rows in &paths.paths {
        let mut tight = Vec::new();
        let mut holds = true;
        for row in rows {
            let v = value(row, response);
            if v < Rat::zero() {
                holds = false;
                break;
            }
            if v.is_zero() {
                tight.push(row);
            }
        }
        if holds && chosen.as_ref().is_none_or(|c| tight.len() < c.len()) {
            chosen = Some(tight);
        }
    }
    let tight = chosen?;
    if tight.is_empty() {
        return None;
    }
    // columns: inputs strictly inside their box first
    let set = &p.follower_set;
    let inside = |s: usize, j: usize| {
        let v = &response[s][j];
        set.lower[j].as_ref().is_none_or(|lo| v > lo)
            && set.upper[j].as_ref().is_none_or(|hi| v < hi)
    };
    let mut cols: Vec<(usize, usize)> = Vec::new();
    for pass in [true, false] {
        for s in 0..p.horizon {
            for j in 0..m {
                if inside(s, j) == pass {
                    cols.push((s, j));
                }
            }
        }
    }
    // the rows' influence on the columns, then elimination choosing pivots in order
    let infl: Vec<Vec<Vec<Rat>>> = tight.iter().map(|r| influence(maps, &r.mu, r.t)).collect();
    let entry =
        |i: usize, (s, j): (usize, usize)| infl[i].get(s).map_or_else(Rat::zero, |r| r[j].clone());
    let mut a: Vec<Vec<Rat>> = (0..tight.len())
        .map(|i| cols.iter().map(|&c| entry(i, c)).collect())
        .collect();
    // track row operations to keep only independent rows: an identity block
    let k = tight.len();
    let mut ops: Vec<Vec<Rat>> = (0..k)
        .map(|i| {
            (0..k)
                .map(|l| if i == l { Rat::one() } else { Rat::zero() })
                .collect()
        })
        .collect();
    let mut pivots: Vec<(usize, usize)> = Vec::new(); // (row in a, column index)
    let mut used = vec![false; k];
    for c in 0..cols.len() {
        let Some(r) = (0..k).find(|&r| !used[r] && !a[r][c].is_zero()) else {
            continue;
        };
        used[r] = true;
        let inv = Rat::one() / a[r][c].clone();
        for x in a[r].iter_mut() {
            *x *= &inv;
        }
        for x in ops[r].iter_mut() {
            *x *= &inv;
        }
        for r2 in 0..k {
            if r2 != r && !a[r2][c].is_zero() {
                let f = a[r2][c].clone();
                let (row_r, row_o) = (a[r].clone(), ops[r].clone());
                for (x, y) in a[r2].iter_mut().zip(&row_r) {
                    *x -= &f * y;
                }
                for (x, y) in ops[r2].iter_mut().zip(&row_o) {
                    *x -= &f * y;
                }
            }
        }
        pivots.push((r, c));
        if pivots.len() == k {
            break;
        }
    }
    if pivots.is_empty() {
        return None;
    }
    // Rows reduced to zero (dependent) are dropped; for each pivot (row r, column c),
    // δ_c = −Σ_l ops[r][l]·Δn_l − Σ_{non-pivot c'} a[r][c']·δ_c' with δ_c' = 0: the
    // reduced system's solution, coefficients on the original rows' Δn.
    let rows: Vec<(Row, Rat)> = tight
        .iter()
        .map(|r| ((*r).clone(), r.mu.eval(&maps.state(r.t, plan, &zeros))))
        .collect();
    let pivots = pivots
        .into_iter()
        .map(|(r, c)| (cols[c], ops[r].iter().map(|x| -x.clone()).collect()))
        .collect();
    Some(Tracking {
        base: response.clone(),
        rows,
        pivots,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{CheckOptions, Checker};
    use crate::rational::rat;

    /// The pursuit family at horizon `n` (the scaling problem's `{N}` substituted).
    fn pursuit(n: usize) -> Problem {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/scaling/pursuit_di.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let text = crate::bench::at_horizon(&text, n).unwrap();
        Problem::from_toml("pursuit_di.toml", &text).unwrap()
    }

    #[test]
    fn the_skeleton_keeps_conjuncts_and_the_best_time_of_an_eventually() {
        // F[0,2] (x ≥ 1) ∧ G[0,1] (x ≤ 5) on x = 0, 3, 2, 4 (one state coordinate)
        let atom = |c: i64, k: i64| Core::Atom {
            mu: Affine {
                coefs: vec![rat(c, 1)],
                constant: rat(k, 1),
            },
            strict: false,
        };
        let iv = |a, b| crate::stl::Interval { a, b };
        let f = Core::And(vec![
            Core::Eventually(iv(0, 2), Box::new(atom(1, -1))),
            Core::Always(iv(0, 1), Box::new(atom(-1, 5))),
        ]);
        let trace: Vec<Vec<Rat>> = [0, 3, 2, 4].iter().map(|&v| vec![rat(v, 1)]).collect();
        let mut out = Vec::new();
        skeleton(&f, &trace, 0, &mut out);
        let times: Vec<(usize, i64)> = out
            .iter()
            .map(|(t, mu)| (*t, if mu.coefs[0] > Rat::zero() { 1 } else { -1 }))
            .collect();
        // F: only t = 1 (x − 1 = 2 is the largest); G: both its times
        assert_eq!(times, vec![(1, 1), (0, -1), (1, -1)]);
        // a subset of every occurrence
        let mut all = Vec::new();
        occurrences(&f, 0, &mut all);
        assert!(out.iter().all(|o| all.contains(o)));
        assert_eq!(all.len(), 5);
    }

    fn constant_plan(p: &Problem, v: Rat) -> Sequence {
        vec![vec![v; p.leader_inputs.len()]; p.horizon]
    }

    /// `min cᵀuF` over `U_F` ∩ the rows, exactly by Z3 (`None`: empty).
    fn exact_min(p: &Problem, rows: &[Live<'_>], c: &[Vec<Rat>]) -> Option<Rat> {
        let m = p.follower_inputs.len();
        let vars: Vec<Vec<Real>> = (0..p.horizon)
            .map(|s| {
                (0..m)
                    .map(|j| Real::new_const(format!("u{s}_{j}")))
                    .collect()
            })
            .collect();
        let q = |r: &Rat| Real::from_big_rational(r);
        let dot = |k: &[Vec<Rat>]| {
            let mut parts = vec![q(&Rat::zero())];
            for (s, row) in k.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    parts.push(Real::mul(&[q(x), vars[s][j].clone()]));
                }
            }
            Real::add(&parts)
        };
        let opt = Optimize::new();
        for row in &vars {
            for (j, v) in row.iter().enumerate() {
                opt.assert(v.ge(q(p.follower_set.lower[j].as_ref().unwrap())));
                opt.assert(v.le(q(p.follower_set.upper[j].as_ref().unwrap())));
            }
        }
        for (_, n, f) in rows {
            opt.assert(Real::add(&[dot(f), q(n)]).ge(q(&Rat::zero())));
        }
        let obj = dot(c);
        opt.minimize(&obj);
        if opt.check(&[]) != SatResult::Sat {
            return None;
        }
        numeral(&opt.get_model()?.eval(&obj, true)?.to_string())
    }

    #[test]
    fn paths_enumerate_the_follower_specs_dnf_with_admissibility() {
        let p = pursuit(3);
        let paths = Paths::new(&p);
        // F[3,3] (two atoms) & G[1,3] (one atom): a single conjunction of 5 rows
        assert!(paths.exact);
        assert_eq!(paths.paths.len(), 1);
        let spec_rows = paths.paths[0]
            .iter()
            .filter(|r| {
                r.mu.constant != Rat::zero()
                    || r.mu.coefs.iter().filter(|c| !c.is_zero()).count() > 1
            })
            .count();
        assert!(spec_rows >= 5, "{spec_rows}");
        // admissibility: 4 states × 2 ends × 3 steps
        assert!(paths.paths[0].len() >= 24);
    }

    #[test]
    fn lagrangian_bounds_are_lower_bounds_and_tight_where_they_were_made() {
        let p = pursuit(4);
        let maps = AffineMaps::new(&p);
        let paths = Paths::new(&p);
        let mut tested = 0;
        for v in [rat(1, 2), rat(1, 4), Rat::one(), rat(-1, 2)] {
            let plan = constant_plan(&p, v);
            let live = live(&p, &maps, &paths.paths[0], &plan);
            let mut atoms = Vec::new();
            occurrences(p.leader.nnf.core(), 0, &mut atoms);
            for (t, mu) in &atoms {
                let c = influence(&maps, mu, *t);
                let Some(exact) = exact_min(&p, &live, &c) else {
                    continue;
                };
                let Some(l) = bound(&p, &live, &c) else {
                    continue;
                };
                let at = l.at(&maps, &plan, 1);
                assert!(
                    at <= exact,
                    "a Lagrangian bound above the minimum: {at} > {exact}"
                );
                // strong duality at the plan, up to the multipliers' 2⁻³⁰ rounding
                assert!(&exact - &at < rat(1, 1_000_000), "{exact} vs {at}");
                tested += 1;
            }
        }
        assert!(tested > 0);
    }

    #[test]
    fn emptiness_certificates_only_for_empty_paths() {
        // the paper's case 1 with the leader standing still: B1 is out of the follower's
        // reach on every path (empty); the pursuit family: the follower can always copy
        // the leader (never empty)
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/paper/double_integrator.toml"
        );
        let di = Problem::load(std::path::Path::new(path)).unwrap();
        let (mut empty, mut nonempty) = (0, 0);
        for (p, v) in [
            (di, Rat::zero()),
            (pursuit(4), Rat::one()),
            (pursuit(4), rat(1, 2)),
        ] {
            let maps = AffineMaps::new(&p);
            let paths = Paths::new(&p);
            let plan = constant_plan(&p, v);
            for rows in &paths.paths {
                let live = live(&p, &maps, rows, &plan);
                let exact = exact_min(&p, &live, &[]);
                match emptiness(&p, &maps, &live, &plan) {
                    Some(_) => {
                        assert!(
                            exact.is_none(),
                            "an emptiness certificate for a non-empty path"
                        );
                        empty += 1;
                    }
                    None => nonempty += 1,
                }
            }
        }
        assert_eq!((empty, nonempty), (6, 2));
    }

    #[test]
    fn tracking_keeps_the_tight_rows_tight_as_the_plan_moves() {
        let p = pursuit(4);
        let maps = AffineMaps::new(&p);
        let paths = Paths::new(&p);
        let plan = constant_plan(&p, rat(1, 2));
        // a successful response with tight rows: the exact checker's witness
        let r = Checker::new(&p)
            .check(&plan, &CheckOptions::default())
            .unwrap();
        let resp = r.witness.expect("a successful response");
        let Some(tr) = tracking(&p, &maps, &paths, &plan, &resp) else {
            // no tight row: nothing to keep (still a valid outcome, but not this test's)
            return;
        };
        assert_eq!(tr.base, resp);
        let moved: Sequence = plan
            .iter()
            .enumerate()
            .map(|(s, row)| row.iter().map(|x| x + rat(s as i64 + 1, 1000)).collect())
            .collect();
        let zeros = vec![vec![Rat::zero(); 1]; p.horizon];
        let mut uf = tr.base.clone();
        for ((s, j), coefs) in &tr.pivots {
            for ((row, n), k) in tr.rows.iter().zip(coefs) {
                uf[*s][*j] += k * (row.mu.eval(&maps.state(row.t, &moved, &zeros)) - n);
            }
        }
        for (row, _) in &tr.rows {
            let v = row.mu.eval(&maps.state(row.t, &moved, &uf));
            assert!(v.is_zero(), "row at t={} left tight: {v}", row.t);
        }
    }
}
