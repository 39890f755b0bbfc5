//! What a verification reports (each claim's re-check, the certificate's problems, the
//! annotations left unchecked) and its options.

use std::path::PathBuf;
use std::time::Duration;

/// The outcome of one claim's re-check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClaimCheck {
    /// The claim's identifier.
    pub claim: String,
    /// Whether the re-check agrees with the certificate.
    pub ok: bool,
    /// What was found.
    pub note: String,
    /// Second solvers that confirmed it (with `--second-opinion`).
    pub confirmed_by: Vec<String>,
}

/// The outcome of verifying a certificate.
#[derive(Debug, Clone)]
pub struct Verification {
    /// Every claim re-checked, in certificate order.
    pub claims: Vec<ClaimCheck>,
    /// Problems with the certificate as a whole (verdict not supported, values inconsistent).
    pub problems: Vec<String>,
    /// The certificate's verdict.
    pub verdict: crate::certificate::CertVerdict,
    /// Engine annotations present in the certificate that `verify` does not re-derive
    /// (`margin_bracket`, `history`, …): reported, not accepted. (`optimal` and
    /// `cost_bound` are re-derived from `proofs`, and rejected when not backed.)
    pub unchecked: Vec<String>,
}

impl Verification {
    /// Whether the certificate is accepted.
    pub fn accepted(&self) -> bool {
        self.problems.is_empty() && self.claims.iter().all(|c| c.ok)
    }

    /// Takes in the verification of a certificate embedded in this one (a least-violating
    /// plan's, an explanation's sub-problem): its claims named `{claim_prefix}{claim}`,
    /// its problems `{problem_prefix}{problem}`. Returns whether it was accepted.
    pub(crate) fn absorb(
        &mut self,
        inner: Verification,
        claim_prefix: &str,
        problem_prefix: &str,
    ) -> bool {
        let accepted = inner.accepted();
        self.claims
            .extend(inner.claims.into_iter().map(|c| ClaimCheck {
                claim: format!("{claim_prefix}{}", c.claim),
                ..c
            }));
        self.problems.extend(
            inner
                .problems
                .into_iter()
                .map(|m| format!("{problem_prefix}{m}")),
        );
        accepted
    }
}

/// Options of a verification.
#[derive(Debug, Clone, Default)]
pub struct VerifyOptions {
    /// Run `cvc5` on every UNSAT claim.
    pub second_opinion: bool,
    /// Where to write the SMT-LIB2 files (default: a temporary folder).
    pub smt2_dir: Option<PathBuf>,
    /// Per-query time limit.
    pub timeout: Option<Duration>,
}
