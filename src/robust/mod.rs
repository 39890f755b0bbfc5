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

use crate::stl::Affine;

mod at_plan;
mod lagrange;
mod occurrences;
mod paths;
mod tracking;

pub use at_plan::{box_range, influence, supported, AtPlan};
#[cfg(test)]
pub use at_plan::{live, Live};
pub use lagrange::{bound, emptiness, Lagrange, Tightening};
pub use occurrences::{occurrences, skeleton};
pub use paths::Paths;
pub use tracking::{tracking, Tracking};

/// One linear condition on a play: `μ(x[t]) ≥ 0` (strict rows are relaxed to `≥`,
/// which only weakens what they imply).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Row {
    /// The affine function of the state.
    pub mu: Affine,
    /// The time step.
    pub t: usize,
}

#[cfg(test)]
mod tests;
