//! Z3's optimizer as every stage here builds it ([`optimizer`]): without Z3 5.4.1's search
//! for a certificate that an objective is unbounded (`opt.optsmt_unbounded_curve`). The
//! objectives here are bounded (robustness caps, efforts ≥ 0, LP duals over bounded
//! sets), and that search went into nonlinear arithmetic on horizon-2 problems and never
//! came back: its rationals grew without end (`mpz` powers under `nla::monomial_bounds`),
//! under no resource limit and past every interrupt (found with a KKT block in the
//! relaxation, and in the checker's worst-case minimization on a differential
//! regression; `tests/synth.rs`, `tests/differential.rs`).

use std::sync::Once;

/// Sets the process-wide option once (before the first optimizer).
pub fn setup() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| z3::set_global_param("opt.optsmt_unbounded_curve", "false"));
}

/// A fresh `Optimize`, after [`setup`].
pub fn optimizer() -> z3::Optimize {
    setup();
    z3::Optimize::new()
}
