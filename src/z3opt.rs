//! Z3's optimizer as every stage here builds it ([`optimizer`]): without Z3 5.4.1's search
//! for a certificate that an objective is unbounded (`opt.optsmt_unbounded_curve`). The
//! objectives here are bounded (robustness caps, efforts ≥ 0, LP duals over bounded
//! sets), and that search went into nonlinear arithmetic on horizon-2 problems and never
//! came back: its rationals grew without end (`mpz` powers under `nla::monomial_bounds`),
//! under no resource limit and past every interrupt (found with a KKT block in the
//! relaxation, and in the checker's worst-case minimization on a differential
//! regression; `tests/synth.rs`, `tests/differential.rs`).
//!
//! The checker's worst-case minimization is built by [`linear_optimizer`], also without
//! the exact optimization over nlsat cells (`optsmt_nlsat`). Its objective is linear over
//! linear constraints, yet with it on Z3 loads the whole query into nlsat to certify an
//! open supremum (`optsmt::prove_unbounded_above` → `nlsat_opt::check_limit`): on `check`
//! of a horizon-1,000 plan it spent over 10 s there (`polynomial::lex_sort`), where no
//! interrupt reaches, and ended by the overrun bound. Off, the same minimization proves
//! the worst case in a few seconds; an open supremum is then a bound with an
//! infinitesimal, and the checker reads only the model and proves its bound by a query of
//! its own. The other optimizers keep it: off everywhere, case 1's cooperative run took
//! 30.1 s against 18.6 s (the margin bound's proof after the last iteration got harder
//! from the relaxation's other optimal vertices; measured while that proof was a query
//! of its own).

use std::sync::Once;

/// The linked Z3's version, `major.minor.build` (what certificates record).
pub fn version() -> String {
    version_of(z3::full_version())
}

/// `major.minor.build` of Z3's `full_version` text (`5.4.1.0` → `5.4.1`).
fn version_of(full: &str) -> String {
    let digits = full.trim_start_matches(|c: char| !c.is_ascii_digit());
    digits
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .next()
        .unwrap_or(digits)
        .splitn(4, '.')
        .take(3)
        .collect::<Vec<_>>()
        .join(".")
}

/// Whether the linked Z3 has the options set here: they came with Z3 5 (a system Z3
/// 4.x, `make deps Z3=system`, has neither search, and rejects their names).
fn has_options() -> bool {
    major(&version()).is_some_and(|m| m >= 5)
}

/// The major number of a `major.minor.build` version.
fn major(version: &str) -> Option<u32> {
    version.split('.').next()?.parse().ok()
}

/// Sets the process-wide option once (before the first optimizer).
pub fn setup() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if has_options() {
            z3::set_global_param("opt.optsmt_unbounded_curve", "false");
        }
    });
}

/// A fresh `Optimize`, after [`setup`].
pub fn optimizer() -> z3::Optimize {
    setup();
    z3::Optimize::new()
}

/// [`optimizer`] without the exact optimization over nlsat cells, for the checker's
/// worst-case minimization.
pub fn linear_optimizer() -> z3::Optimize {
    let o = optimizer();
    if has_options() {
        let mut p = z3::Params::new();
        p.set_bool("optsmt_nlsat", false);
        o.set_params(&p);
    }
    o
}

#[cfg(test)]
mod tests {
    /// Z3's version text is read as `major.minor.build`, and its major number.
    #[test]
    fn the_version_and_its_major_number_are_read() {
        use super::{major, version_of};
        assert_eq!(version_of("5.4.1.0"), "5.4.1");
        assert_eq!(version_of("4.8.12.0"), "4.8.12");
        assert_eq!(major(&version_of("5.4.1.0")), Some(5));
        assert_eq!(major(&version_of("4.8.12.0")), Some(4));
        assert_eq!(major(""), None);
    }
}
