//! STL + affine dynamics → Z3 terms over exact rational constants.
//!
//! States are *affine functions of the inputs* (the maps of [`crate::dynamics`]): for a
//! fixed leader plan the leader's contribution folds into exact constants on our side,
//! and each atom `μ(x[t]) ⋈ 0` becomes one linear (in)equality over the free input
//! variables. (The alternative, state variables tied by equalities, is what the
//! independent verifier in [`crate::verify`] uses; `stackstl bench` measures both.)
//! Sub-formula-at-time terms are shared through a memo table.
//!
//! Every number reaches Z3 as a `BigRational` numeral; model values come back through
//! [`numeral`], our own exact reader of Z3's numeral text (the crate's `as_rational`
//! stops at `i64`).

use std::collections::BTreeMap;

use num_traits::{One, Zero};
use z3::ast::Bool;

pub use crate::rational::numeral;
use crate::rational::Rat;

mod ast_map;
mod encoder;
mod formula;
mod implicant;
mod sets;

pub use ast_map::AstMap;
pub use encoder::Encoder;
pub use formula::{conjunction, disjunction};
pub use implicant::implicant;
pub use sets::{set_min, set_rows};

/// An affine expression over encoder variables: `Σ cᵢ·vᵢ + k`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Lin {
    /// Coefficient per variable index (never zero).
    pub terms: BTreeMap<usize, Rat>,
    /// The constant.
    pub constant: Rat,
}

impl Lin {
    /// The constant `k`.
    pub fn constant(k: Rat) -> Lin {
        Lin {
            terms: BTreeMap::new(),
            constant: k,
        }
    }
    /// The variable `v`.
    pub fn var(v: usize) -> Lin {
        let mut terms = BTreeMap::new();
        terms.insert(v, Rat::one());
        Lin {
            terms,
            constant: Rat::zero(),
        }
    }
    /// `self += k·other`.
    pub fn add_scaled(&mut self, other: &Lin, k: &Rat) {
        if k.is_zero() {
            return;
        }
        for (v, c) in &other.terms {
            let e = self.terms.entry(*v).or_insert_with(Rat::zero);
            *e += c * k;
            if e.is_zero() {
                self.terms.remove(v);
            }
        }
        self.constant += &other.constant * k;
    }
}

/// One input value: a known rational or an encoder variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    /// Fixed.
    Known(Rat),
    /// Free: the index of an encoder variable.
    Var(usize),
}

impl Input {
    /// The input as a linear expression.
    pub fn lin(&self) -> Lin {
        match self {
            Input::Known(r) => Lin::constant(r.clone()),
            Input::Var(v) => Lin::var(*v),
        }
    }
}

/// A grid of inputs, one row per time step.
pub type Inputs = Vec<Vec<Input>>;

/// The encoder variables of a grid's free inputs, row by row.
pub fn free_vars(grid: &Inputs) -> impl Iterator<Item = usize> + '_ {
    grid.iter().flatten().filter_map(|i| match i {
        Input::Var(v) => Some(*v),
        Input::Known(_) => None,
    })
}

/// A play whose states are affine in the encoder's variables.
#[derive(Debug, Clone)]
pub struct Play {
    /// Leader inputs.
    pub leader: Inputs,
    /// Follower inputs.
    pub follower: Inputs,
    /// `x[t]` per time `0..=N`, per state coordinate.
    pub states: Vec<Vec<Lin>>,
    /// Facts the play needs (the dynamics' equalities, with [`StateEncoding::Variables`]).
    pub facts: Vec<Bool>,
    /// Its state variables (with [`StateEncoding::Variables`]; none with affine states):
    /// what a projection of the play onto the plan eliminates with the follower's inputs.
    pub state_vars: Vec<usize>,
}

/// How states reach the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StateEncoding {
    /// States are affine functions of the inputs, substituted into every atom. The
    /// engines' choice below [`STATE_VARIABLES_FROM`]: measured faster there
    /// (docs/BENCHMARKS.md "Affine substitution or state variables?").
    #[default]
    Affine,
    /// States are variables tied by `x[t+1] = A x[t] + B_L uL[t] + B_F uF[t] + c`. The
    /// default of `stackstl check`: measured faster there (docs/BENCHMARKS.md "Affine substitution or state variables?").
    Variables,
}

/// From this horizon on, the loop's encoders (the relaxation's, the checker's and its
/// antagonistic counterexamples') and `qe`'s formula give states as variables tied by the
/// dynamics (`synth --encoding` overrides it). Affine substitution puts `O(t)` terms into every state at time `t`, so its memory grows with
/// the square of the horizon: at horizon 1,000 a one-atom problem took 3.2 GB and ended
/// by the overrun bound without a certificate, where state variables certify a plan in
/// 1.8 GB; at 10,000, 5.0 GB against 1.2 GB. Below it affine substitution is faster: at
/// horizon 600 it proves the optimum in 34 s that state variables leave unproven at 60 s
/// (docs/BENCHMARKS.md "Long horizons"). No shipped problem reaches it.
pub const STATE_VARIABLES_FROM: usize = 1_000;

impl StateEncoding {
    /// The loop's encoding at `horizon` steps unless told ([`STATE_VARIABLES_FROM`]).
    pub fn for_horizon(horizon: usize) -> StateEncoding {
        if horizon >= STATE_VARIABLES_FROM {
            StateEncoding::Variables
        } else {
            StateEncoding::Affine
        }
    }
}

/// How atoms are shifted: none (Boolean semantics), or `μ − r ⋈ 0` for a margin `r`.
#[derive(Debug, Clone)]
pub enum Margin {
    /// Each atom keeps its own strictness.
    None,
    /// `μ − r ≥ 0` (`strict = false`) or `μ − r > 0`.
    Shift(Lin, bool),
    /// Robust against every admissible-input follower: on a play whose follower inputs
    /// are zero, each atom `μ(x[t])` is tightened by the follower's worst influence over
    /// `U_F`, `ρ_t(μ) = Σ_{s<t} min_{v∈U_F} aᵀΓᶠ_{t,s} v` (see
    /// [`Encoder::follower_reach`]), and then shifted by `r ≥ 0` non-strictly, or (`None`)
    /// kept at its own strictness. For an NNF formula (monotone in its atoms) the result
    /// implies the formula on the play of *every* follower sequence in `U_F`: a
    /// sufficient condition, never a relaxation. With a [`crate::robust::Tightening`],
    /// an atom it covers may use its Lagrangian bound instead (either bound holds, so
    /// the atom is their disjunction).
    Robust(Option<Lin>, Option<std::rc::Rc<crate::robust::Tightening>>),
}

#[cfg(test)]
mod tests;
