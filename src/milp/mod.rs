//! The MILP variant (docs/DESIGN.md §3): the paper's big-M encoding (docs/METHOD.md §7,
//! after Raman et al.), solved by HiGHS, as a backend of the one CEGIS loop
//! ([`crate::cegis`]). Its answers are *candidates*: the loop hands every plan it
//! returns to the exact checker, and every "infeasible" to an exact Z3 relaxation.
//!
//! Encoding, built from the same [`Problem`](crate::problem::Problem) and NNF formulas as
//! the Z3 encoder, with exact rational coefficients (converted to `f64` only when the
//! model is handed to HiGHS):
//! * states are affine in the inputs (the exact
//!   [`AffineMaps`](crate::dynamics::AffineMaps));
//! * each atom `e ≥ 0` at each time step (after the margin shift `e − r`) gets a binary
//!   `z` with `z = 1 ⇒ e ≥ 0` and `z = 0 ⇒ e ≤ −ε` (for a strict atom `e > 0`:
//!   `z = 1 ⇒ e ≥ ε`, `z = 0 ⇒ e ≤ 0`), i.e. `e ≥ δ₁ − M₁(1 − z)` and
//!   `e ≤ −δ₀ + M₀z`. The values in the gap `(−ε, 0)` are what the MILP cannot see;
//! * `∧`/`∨` (and the unrolled temporal operators) get a continuous `z ∈ [0, 1]` tied to
//!   its children both ways (`z ≤ zᵢ, z ≥ Σzᵢ − (k−1)`; dually for `∨`), so it is
//!   integral whenever the atoms are;
//! * `M`: by default *per row*, from the variables' bounds by exact interval
//!   arithmetic (`M₁ = δ₁ − min e`, `M₀ = max e + δ₀`), the smallest valid value; a
//!   row whose implication holds for every value of the box needs no row at all.
//!   `--big-m` replaces it by one global `M` (which may then be too small: the boundary
//!   suite shows what that does).
//!
//! Defaults and why: `ε = 10⁻⁶`; HiGHS' primal and MIP feasibility tolerances `10⁻⁹`
//! (so that `M·tol` stays below `ε` for every `M ≤ 10³`, else a "binary" of `1 − tol`
//! would let an atom pass by more than the gap); relative MIP gap `10⁻⁹` (the default
//! `10⁻⁴` would make the "optimal" plan up to 0.01 % off). One thread, so runs repeat.

use std::path::PathBuf;

use thiserror::Error;

use crate::rational::Rat;

mod backend;
mod callback;
mod counterexample;
mod encoder;
mod exact_lp;
mod model;
mod mps;
mod solve;
mod synthesis;
#[cfg(test)]
mod tests;

pub use backend::{MilpSynth, Solve};
pub use model::{Ind, Model};
pub use mps::highs_version;
pub use solve::{MilpStatus, Solved};

/// MILP options (see the module docs for the defaults' reasons).
#[derive(Debug, Clone)]
pub struct MilpOptions {
    /// One global big-M instead of the per-row values derived from the bounds.
    pub big_m: Option<Rat>,
    /// The strictness gap `ε`.
    pub epsilon: Rat,
    /// HiGHS `primal_feasibility_tolerance` and `mip_feasibility_tolerance`.
    pub feasibility_tolerance: f64,
    /// HiGHS `mip_rel_gap`.
    pub mip_rel_gap: f64,
    /// Write every MILP solved, as MPS, into this directory.
    pub emit_mps: Option<PathBuf>,
    /// Replace HiGHS' synthesis answer by the exact optimum of the LP over the binaries
    /// it chose (default `true`; `false`: HiGHS' own `f64` values, judged as they are).
    pub exact_lp: bool,
}

impl Default for MilpOptions {
    fn default() -> Self {
        MilpOptions {
            big_m: None,
            epsilon: Rat::new(1.into(), 1_000_000.into()),
            feasibility_tolerance: 1e-9,
            mip_rel_gap: 1e-9,
            emit_mps: None,
            exact_lp: true,
        }
    }
}

/// Why the MILP engine cannot start.
#[derive(Debug, Error)]
pub enum MilpError {
    /// Big-M needs bounded inputs.
    #[error("the MILP engine derives big-M from the input bounds, but {0} is unbounded; give bounds or `--big-m`")]
    Unbounded(String),
    /// `ε` or `M` out of range.
    #[error("{0}")]
    Option(String),
    /// HiGHS rejected a model.
    #[error("HiGHS rejected the model: {0}")]
    Highs(String),
    /// Writing an MPS file failed.
    #[error("cannot write {0}: {1}")]
    Write(String, String),
}
