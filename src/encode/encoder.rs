//! The encoder: its variables, linear terms and comparisons, plays (states affine in the
//! inputs, or state variables), input sets, and exact values read back from models.

use std::collections::HashMap;

use num_traits::{One, Zero};
use z3::ast::{Bool, Real};
use z3::Model;

use super::{
    conjunction, numeral, set_min, set_rows, AstMap, Input, Inputs, Lin, Play, StateEncoding,
};
use crate::dynamics::{AffineMaps, Sequence};
use crate::problem::{LinearSet, Problem};
use crate::rational::Rat;
use crate::stl::Affine;

/// The Z3 encoder of one problem.
pub struct Encoder<'p> {
    p: &'p Problem,
    maps: AffineMaps,
    vars: Vec<Real>,
    names: Vec<String>,
    states: StateEncoding,
    plays: usize,
    /// Every (in)equality built so far, for [`Encoder::atoms`].
    atoms: std::cell::RefCell<Vec<Bool>>,
    /// Each (in)equality built so far with its linear expression and strictness, for
    /// [`Encoder::linear_rows`].
    linear: std::cell::RefCell<AstMap<Bool, (Lin, bool)>>,
    /// `min_{v∈U_F} cᵀv` per coefficient vector `c` (`None`: unbounded below).
    reach: std::cell::RefCell<HashMap<Vec<Rat>, Option<Rat>>>,
    /// Each of the dynamics' equalities `e = 0` built so far ([`StateEncoding::Variables`])
    /// with its `e`, for [`Encoder::equation`].
    equations: std::cell::RefCell<AstMap<Bool, Lin>>,
}

impl std::fmt::Debug for Encoder<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Encoder({} vars)", self.vars.len())
    }
}

impl<'p> Encoder<'p> {
    /// An encoder for `p` (computes the affine maps once).
    pub fn new(p: &'p Problem) -> Encoder<'p> {
        Encoder {
            p,
            maps: AffineMaps::new(p),
            vars: Vec::new(),
            names: Vec::new(),
            states: StateEncoding::Affine,
            plays: 0,
            atoms: std::cell::RefCell::new(Vec::new()),
            linear: std::cell::RefCell::new(AstMap::default()),
            reach: std::cell::RefCell::new(HashMap::new()),
            equations: std::cell::RefCell::new(AstMap::default()),
        }
    }

    /// Chooses how states are encoded (default [`StateEncoding::Affine`]).
    pub fn with_states(mut self, s: StateEncoding) -> Self {
        self.states = s;
        self
    }

    /// How this encoder gives states to Z3.
    pub fn state_encoding(&self) -> StateEncoding {
        self.states
    }

    /// The problem.
    pub fn problem(&self) -> &Problem {
        self.p
    }

    /// A fresh real variable named `name` (names must be unique per encoder).
    pub fn fresh(&mut self, name: String) -> usize {
        self.vars.push(Real::new_const(name.as_str()));
        self.names.push(name);
        self.vars.len() - 1
    }

    /// The name of variable `v` (its Z3 constant's).
    pub fn name(&self, v: usize) -> &str {
        &self.names[v]
    }

    /// The Z3 term of variable `v`.
    pub fn var_term(&self, v: usize) -> &Real {
        &self.vars[v]
    }

    /// A fresh follower sequence `prefix_t_j`.
    pub fn fresh_follower(&mut self, prefix: &str) -> Inputs {
        let names = self.p.follower_inputs.clone();
        self.fresh_grid(prefix, &names)
    }

    /// A fresh leader sequence `prefix_t_j`.
    pub fn fresh_leader(&mut self, prefix: &str) -> Inputs {
        let names = self.p.leader_inputs.clone();
        self.fresh_grid(prefix, &names)
    }

    fn fresh_grid(&mut self, prefix: &str, names: &[String]) -> Inputs {
        (0..self.p.horizon)
            .map(|t| {
                names
                    .iter()
                    .map(|n| Input::Var(self.fresh(format!("{prefix}_{n}_{t}"))))
                    .collect()
            })
            .collect()
    }

    /// A known sequence as inputs.
    pub fn known(seq: &Sequence) -> Inputs {
        seq.iter()
            .map(|u| u.iter().cloned().map(Input::Known).collect())
            .collect()
    }

    /// The play of two input grids, its states affine in the variables (or, with
    /// [`StateEncoding::Variables`], fresh state variables and the dynamics as facts).
    pub fn play(&mut self, leader: Inputs, follower: Inputs) -> Play {
        let n = self.p.n();
        let lin = Input::lin;
        self.plays += 1;
        if self.states == StateEncoding::Variables {
            let tag = self.plays;
            let mut states: Vec<Vec<Lin>> = vec![(0..n)
                .map(|i| Lin::constant(self.p.initial[i].clone()))
                .collect()];
            let mut facts = Vec::new();
            let mut state_vars = Vec::new();
            for t in 0..self.p.horizon {
                let mut next = Vec::with_capacity(n);
                for i in 0..n {
                    let mut rhs = Lin::constant(self.p.c[i].clone());
                    for (j, x) in states[t].iter().enumerate() {
                        rhs.add_scaled(x, &self.p.a[(i, j)]);
                    }
                    for (j, u) in leader[t].iter().enumerate() {
                        rhs.add_scaled(&lin(u), &self.p.b_leader[(i, j)]);
                    }
                    for (j, u) in follower[t].iter().enumerate() {
                        rhs.add_scaled(&lin(u), &self.p.b_follower[(i, j)]);
                    }
                    let v = self.fresh(format!("x{tag}_{}_{}", self.p.state[i], t + 1));
                    let mut eq = Lin::var(v);
                    eq.add_scaled(&rhs, &-Rat::one());
                    let fact = self.term(&eq).eq(Real::from_big_rational(&Rat::zero()));
                    self.equations.borrow_mut().insert(fact.clone(), eq);
                    facts.push(fact);
                    state_vars.push(v);
                    next.push(Lin::var(v));
                }
                states.push(next);
            }
            return Play {
                leader,
                follower,
                states,
                facts,
                state_vars,
            };
        }
        let mut states = Vec::with_capacity(self.p.horizon + 1);
        for t in 0..=self.p.horizon {
            let mut x: Vec<Lin> = (0..n)
                .map(|i| Lin::constant(self.maps.free[t][i].clone()))
                .collect();
            for s in 0..t {
                let gl = self.maps.gamma_leader(t, s);
                let gf = self.maps.gamma_follower(t, s);
                for (i, xi) in x.iter_mut().enumerate() {
                    for (j, u) in leader[s].iter().enumerate() {
                        xi.add_scaled(&lin(u), &gl[(i, j)]);
                    }
                    for (j, u) in follower[s].iter().enumerate() {
                        xi.add_scaled(&lin(u), &gf[(i, j)]);
                    }
                }
            }
            states.push(x);
        }
        Play {
            leader,
            follower,
            states,
            facts: Vec::new(),
            state_vars: Vec::new(),
        }
    }

    /// `μ(x[t])` as a linear expression.
    pub fn atom_lin(&self, play: &Play, mu: &Affine, t: usize) -> Lin {
        let mut out = Lin::constant(mu.constant.clone());
        for (i, c) in mu.coefs.iter().enumerate() {
            out.add_scaled(&play.states[t][i], c);
        }
        out
    }

    /// The Z3 term of a linear expression.
    pub fn term(&self, e: &Lin) -> Real {
        let mut parts: Vec<Real> = e
            .terms
            .iter()
            .map(|(v, c)| {
                if c.is_one() {
                    self.vars[*v].clone()
                } else {
                    Real::mul(&[Real::from_big_rational(c), self.vars[*v].clone()])
                }
            })
            .collect();
        if !e.constant.is_zero() || parts.is_empty() {
            parts.push(Real::from_big_rational(&e.constant));
        }
        if parts.len() == 1 {
            parts
                .pop()
                .unwrap_or_else(|| Real::from_big_rational(&Rat::zero()))
        } else {
            Real::add(&parts)
        }
    }

    /// `e ≥ 0` (or `e > 0`), decided on our side when `e` is constant.
    pub fn compare(&self, e: &Lin, strict: bool) -> Bool {
        if e.terms.is_empty() {
            let holds = if strict {
                e.constant > Rat::zero()
            } else {
                e.constant >= Rat::zero()
            };
            return Bool::from_bool(holds);
        }
        let mut lhs = e.clone();
        let k = std::mem::take(&mut lhs.constant);
        let rhs = Real::from_big_rational(&-k);
        let l = self.term(&lhs);
        let b = if strict { l.gt(&rhs) } else { l.ge(&rhs) };
        self.atoms.borrow_mut().push(b.clone());
        self.linear
            .borrow_mut()
            .insert(b.clone(), (e.clone(), strict));
        b
    }

    /// The comparisons `e ≥ 0` / `e > 0` (the flag) that `lits` are, as this encoder
    /// built them ([`Encoder::compare`]); `None` if any literal is something else.
    pub fn linear_rows(&self, lits: &[Bool]) -> Option<Vec<(Lin, bool)>> {
        let linear = self.linear.borrow();
        lits.iter().map(|b| linear.get(b).cloned()).collect()
    }

    /// The `e` of `b` when `b` is one of the dynamics' equalities `e = 0` this encoder
    /// built (state variables).
    pub fn equation(&self, b: &Bool) -> Option<Lin> {
        self.equations.borrow().get(b).cloned()
    }

    /// The variables of `play`'s follower response: its free inputs and, with state
    /// variables, the play's states. What a `∀` over the responses binds, and what a
    /// projection of the play onto the plan eliminates.
    pub fn response_vars(&self, play: &Play) -> Vec<Real> {
        super::free_vars(&play.follower)
            .chain(play.state_vars.iter().copied())
            .map(|v| self.var_term(v).clone())
            .collect()
    }

    /// How many variables the encoder has made (indices `0..n`).
    pub fn var_count(&self) -> usize {
        self.vars.len()
    }

    /// Every linear (in)equality the encoder has built. Fixing each to its truth value
    /// in a model confines the variables to that model's polyhedral cell, inside which
    /// every formula built from these atoms keeps its truth value.
    pub fn atoms(&self) -> Vec<Bool> {
        self.atoms.borrow().clone()
    }

    /// The follower's worst influence on `μ(x[t])` over its input set:
    /// `Σ_{s<t} min_{v∈U_F} aᵀΓᶠ_{t,s} v` where `a` are `μ`'s coefficients (the
    /// dynamics are affine, so the follower's part of `x[t]` is `Σ_s Γᶠ_{t,s} uF[s]`
    /// and its minimum separates by step). Exact: a box in closed form, extra
    /// constraints by an exact LP over their closure (an infimum bounds from below
    /// all the same). `None` when the follower can push `μ` without bound.
    pub fn follower_reach(&self, mu: &Affine, t: usize) -> Option<Rat> {
        let p = self.p;
        let mut total = Rat::zero();
        for c in crate::robust::influence(&self.maps, mu, t) {
            if c.iter().all(Zero::is_zero) {
                continue;
            }
            let hit = self.reach.borrow().get(&c).cloned();
            let m = match hit {
                Some(m) => m,
                None => {
                    let m = set_min(&p.follower_set, &c);
                    self.reach.borrow_mut().insert(c, m.clone());
                    m
                }
            };
            total += m?;
        }
        Some(total)
    }

    /// `v ∈ set` for one vector of linear expressions.
    fn in_set(&self, set: &LinearSet, v: &[Lin]) -> Vec<Bool> {
        set_rows(set, v)
            .iter()
            .map(|(e, strict)| self.compare(e, *strict))
            .collect()
    }

    /// Every input of a grid lies in its set.
    pub fn inputs_in(&self, set: &LinearSet, grid: &Inputs) -> Bool {
        let lin = Input::lin;
        conjunction(
            grid.iter()
                .flat_map(|row| self.in_set(set, &row.iter().map(lin).collect::<Vec<_>>()))
                .collect(),
        )
    }

    /// The play is admissible: states `1..=N` in X (inputs are constrained separately).
    pub fn admissible(&self, play: &Play) -> Bool {
        conjunction(
            (1..=self.p.horizon)
                .flat_map(|t| self.in_set(&self.p.state_set, &play.states[t]))
                .collect(),
        )
    }

    /// The play lies in X's closure (its strict constraints made non-strict): states
    /// `1..=N`, as [`Encoder::admissible`].
    pub fn admissible_closure(&self, play: &Play) -> Bool {
        let closed = self.p.state_set.closure();
        conjunction(
            (1..=self.p.horizon)
                .flat_map(|t| self.in_set(&closed, &play.states[t]))
                .collect(),
        )
    }

    /// The exact values of a grid in a model (variables the model leaves free read as 0).
    pub fn values(&self, model: &Model, grid: &Inputs) -> Result<Sequence, String> {
        grid.iter()
            .map(|row| {
                row.iter()
                    .map(|i| match i {
                        Input::Known(r) => Ok(r.clone()),
                        Input::Var(v) => self.value(model, *v),
                    })
                    .collect()
            })
            .collect()
    }

    /// The exact value of one variable in a model.
    pub fn value(&self, model: &Model, v: usize) -> Result<Rat, String> {
        let t = model
            .eval(&self.vars[v], true)
            .ok_or_else(|| format!("the model has no value for {}", self.names[v]))?;
        numeral(&t.to_string()).ok_or_else(|| {
            format!(
                "cannot read Z3's value `{t}` for {} as a rational",
                self.names[v]
            )
        })
    }
}
