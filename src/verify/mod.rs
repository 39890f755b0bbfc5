//! The independent re-check of a certificate (`stackstl verify`).
//!
//! It shares nothing with the checker but the problem loader and the exact semantics:
//! every witness, counterexample and fallback is replayed in rationals, and every UNSAT
//! claim is re-derived with a fresh Z3 solver and a *different encoding* — states as
//! variables tied by the dynamics' equalities (not affine substitution), formulas
//! encoded straight from the core syntax with negation (not from NNF), and robustness
//! bounds from the recursive definition `ρ(φ) ≥ v` / `ρ(φ) > v` (not from the margin
//! shift of atoms). Optionally each UNSAT query is also written as SMT-LIB2 and handed to
//! `cvc5` for a second opinion.

use num_traits::Zero;

use crate::certificate::Certificate;
use crate::problem::Problem;
use crate::rational::Rat;

mod affine;
mod bounds;
mod claim;
mod explained;
mod formula;
mod load;
mod locate;
mod no_plan;
mod outcome;
mod play;
mod terms;
mod verdict;
mod verifier;

// the shared encoders and the verifier, at `super::` for every submodule
use formula::Enc;
use terms::{and, num, or, set_facts, sum};
use verdict::verify_claims;
use verifier::{own_smt2_dir, smt2_dir, RemoveOnDrop, Verifier};

pub use load::load_certificate;
pub use locate::{locate_problem, problem_candidates, Located};
pub use outcome::{ClaimCheck, Verification, VerifyOptions};
pub use verifier::cvc5_version;

/// Verifies a certificate against a problem.
pub fn verify(p: &Problem, cert: &Certificate, opts: &VerifyOptions) -> Verification {
    // the default SMT-LIB2 folder is this re-check's own: removed however it ends
    let own = (opts.second_opinion && opts.smt2_dir.is_none()).then(own_smt2_dir);
    let _remove = RemoveOnDrop(own.clone());
    let with_own;
    let opts = match own {
        Some(d) => {
            with_own = VerifyOptions {
                smt2_dir: Some(d),
                ..opts.clone()
            };
            &with_own
        }
        None => opts,
    };
    let mut v = verify_claims(p, cert, opts);
    let mut bv = Verifier {
        p,
        plan: vec![vec![Rat::zero(); p.leader_inputs.len()]; p.horizon],
        opts,
        smt2_dir: smt2_dir(opts),
        count: 10_000,
        proofs: &cert.proofs,
    };
    let (claims, problems) = bounds::check_bounds(&mut bv, cert);
    v.claims.extend(claims);
    v.problems.extend(problems);
    if cert.solution.as_deref() == Some("plain") && !p.is_plain() {
        // "plain" answers for the cooperative kind only: sound only without a follower
        v.problems.push(
            "the certificate is of plain synthesis, but the problem has a follower (inputs or a spec other than `true`)".into(),
        );
    }
    if let Some(lv) = &cert.least_violating {
        least_violating(p, cert, lv, opts, &mut v);
    }
    if let Some(ex) = &cert.explanation {
        explained::check(p, cert, ex, opts, &mut v);
    }
    let mut unchecked = Vec::new();
    let mut note = |present: bool, name: &str| {
        if present {
            unchecked.push(name.to_string());
        }
    };
    note(cert.margin_bracket.is_some(), "margin_bracket");
    note(!cert.history.is_empty(), "history");
    note(!cert.bisection.is_empty(), "bisection");
    note(cert.alternatives.is_some(), "alternatives");
    note(cert.milp.is_some(), "milp");
    v.unchecked = unchecked;
    v
}

/// The `least_violating` section re-checked: its certificate verified against the problem
/// raised by its shift (rebuilt here from the problem), every claim of it listed as
/// `least-violating:…`, and its figures recomputed from that certificate
/// ([`crate::certificate::lowered`]).
fn least_violating(
    p: &Problem,
    cert: &Certificate,
    lv: &crate::certificate::LeastViolatingOut,
    opts: &VerifyOptions,
    v: &mut Verification,
) {
    use crate::certificate::{lowered, rat_in, CertVerdict};
    if cert.verdict != CertVerdict::NoPlan {
        v.problems
            .push("only a no-plan certificate carries a least-violating plan".into());
    }
    let Some(shift) = rat_in(&lv.shift).filter(|c| *c > Rat::zero()) else {
        v.problems.push(format!(
            "least_violating: the shift `{}` is not a positive number",
            lv.shift
        ));
        return;
    };
    if lv.certificate.solution != cert.solution
        || lv.certificate.follower_model != cert.follower_model
    {
        v.problems.push(
            "least_violating: its certificate is about other kinds of plan than the no-plan verdict"
                .into(),
        );
    }
    let raised = p.with_leader_raised(&shift);
    let inner = verify(&raised, &lv.certificate, opts);
    v.absorb(inner, "least-violating:", "least_violating: ");
    let again = lowered(p, &shift, lv.certificate.clone());
    if again.verdict != lv.verdict
        || again.leader_plan != lv.leader_plan
        || again.worst_case != lv.worst_case
        || again.cost_bound != lv.cost_bound
        || again.optimal != lv.optimal
    {
        v.problems.push(
            "least_violating: its plan, worst case or bound differ from its certificate's, less the shift".into(),
        );
    }
}

/// Whether a plan of `kind` (`cooperative | antagonistic | adversarial`) must keep the
/// fallback play in X, read here from the problem's setting (docs/DESIGN.md §1): only a
/// cooperative plan under `fallback_admissibility = "when-played"` is exempt.
fn fallback_required(p: &Problem, kind: &str) -> bool {
    kind != "cooperative"
        || p.fallback_admissibility == crate::problem::FallbackAdmissibility::Always
}
