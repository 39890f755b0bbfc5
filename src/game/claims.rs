//! Claims: what a check states about a plan, and how each statement is backed.

use crate::rational::{format_rational, Rat};

/// How a claim is backed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Re-simulated in rationals; no solver involved.
    ExactReplay,
    /// A solver's UNSAT answer (trusted, and labelled as such).
    Z3Unsat,
}

impl Method {
    /// The certificate's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Method::ExactReplay => "exact-replay",
            Method::Z3Unsat => "z3-unsat",
        }
    }
}

/// What a claim states; verifiers re-derive each from the problem and the plan alone.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClaimKind {
    /// Every leader input lies in `U_L`.
    PlanInBounds,
    /// The play (plan, fallback) stays in X.
    FallbackAdmissible,
    /// A successful response exists: holds with the witness (replayed), fails by an
    /// UNSAT proof of emptiness.
    SuccessfulResponseExists,
    /// No successful response violates `φL`: holds by UNSAT, fails with the
    /// counterexample (replayed; the value is its leader robustness).
    NoSuccessfulBreaksLeader,
    /// No successful response has leader robustness `< v`.
    SuccessfulRobustnessAtLeast(Rat),
    /// No successful response has leader robustness `≤ v` (an unattained infimum).
    SuccessfulRobustnessAbove(Rat),
    /// The given successful response has leader robustness exactly `v`.
    ResponseRobustness(Rat),
    /// The fallback play satisfies `φL`; its leader robustness is `v` (holds or fails).
    FallbackSatisfiesLeader(Rat),
    /// No admissible follower sequence violates `φL`: holds by UNSAT, fails with the
    /// counterexample (replayed; the value is its leader robustness).
    NoAdmissibleBreaksLeader,
    /// No admissible follower sequence has follower robustness `> v` (UNSAT): with
    /// [`ClaimKind::FollowerClosest`], the largest follower robustness is `v`.
    FollowerRobustnessAtMost(Rat),
    /// The claim's follower sequence is admissible and gives follower robustness `v`.
    FollowerClosest(Rat),
    /// No admissible follower sequence has leader robustness `< v`.
    AdmissibleRobustnessAtLeast(Rat),
    /// No admissible follower sequence has leader robustness `≤ v`.
    AdmissibleRobustnessAbove(Rat),
    /// The given admissible follower sequence has leader robustness exactly `v`.
    AdmissibleResponseRobustness(Rat),
}

impl ClaimKind {
    /// A stable identifier.
    pub fn id(&self) -> &'static str {
        match self {
            ClaimKind::PlanInBounds => "plan-in-bounds",
            ClaimKind::FallbackAdmissible => "fallback-admissible",
            ClaimKind::SuccessfulResponseExists => "successful-response-exists",
            ClaimKind::NoSuccessfulBreaksLeader => "no-successful-response-breaks-leader",
            ClaimKind::SuccessfulRobustnessAtLeast(_) => "successful-robustness-at-least",
            ClaimKind::SuccessfulRobustnessAbove(_) => "successful-robustness-above",
            ClaimKind::ResponseRobustness(_) => "worst-response-robustness",
            ClaimKind::FallbackSatisfiesLeader(_) => "fallback-satisfies-leader",
            ClaimKind::NoAdmissibleBreaksLeader => "no-admissible-response-breaks-leader",
            ClaimKind::FollowerRobustnessAtMost(_) => "follower-robustness-at-most",
            ClaimKind::FollowerClosest(_) => "follower-closest-response-robustness",
            ClaimKind::AdmissibleRobustnessAtLeast(_) => "admissible-robustness-at-least",
            ClaimKind::AdmissibleRobustnessAbove(_) => "admissible-robustness-above",
            ClaimKind::AdmissibleResponseRobustness(_) => "worst-admissible-response-robustness",
        }
    }

    /// The value the claim is about, if any.
    pub fn value(&self) -> Option<&Rat> {
        match self {
            ClaimKind::SuccessfulRobustnessAtLeast(v)
            | ClaimKind::SuccessfulRobustnessAbove(v)
            | ClaimKind::ResponseRobustness(v)
            | ClaimKind::FallbackSatisfiesLeader(v)
            | ClaimKind::AdmissibleRobustnessAtLeast(v)
            | ClaimKind::AdmissibleRobustnessAbove(v)
            | ClaimKind::AdmissibleResponseRobustness(v)
            | ClaimKind::FollowerRobustnessAtMost(v)
            | ClaimKind::FollowerClosest(v) => Some(v),
            _ => None,
        }
    }

    /// The human sentence.
    pub fn sentence(&self) -> String {
        let v = |r: &Rat| format_rational(r);
        match self {
            ClaimKind::PlanInBounds => "every leader input lies in U_L".into(),
            ClaimKind::FallbackAdmissible => "the fallback play stays in X".into(),
            ClaimKind::SuccessfulResponseExists => {
                "a successful follower response exists (admissible, satisfying the follower spec)"
                    .into()
            }
            ClaimKind::NoSuccessfulBreaksLeader => {
                "no successful follower response violates the leader spec".into()
            }
            ClaimKind::SuccessfulRobustnessAtLeast(r) => format!(
                "no successful follower response gives leader robustness < {}",
                v(r)
            ),
            ClaimKind::SuccessfulRobustnessAbove(r) => format!(
                "no successful follower response gives leader robustness <= {}",
                v(r)
            ),
            ClaimKind::ResponseRobustness(r) => format!(
                "the worst-case response is successful and gives leader robustness {}",
                v(r)
            ),
            ClaimKind::FallbackSatisfiesLeader(r) => format!(
                "the fallback play satisfies the leader spec (leader robustness {})",
                v(r)
            ),
            ClaimKind::NoAdmissibleBreaksLeader => {
                "no admissible follower sequence violates the leader spec".into()
            }
            ClaimKind::FollowerRobustnessAtMost(r) => format!(
                "no admissible follower sequence gives follower robustness > {}",
                v(r)
            ),
            ClaimKind::FollowerClosest(r) => format!(
                "the closest admissible follower sequence gives follower robustness {}",
                v(r)
            ),
            ClaimKind::AdmissibleRobustnessAtLeast(r) => format!(
                "no admissible follower sequence gives leader robustness < {}",
                v(r)
            ),
            ClaimKind::AdmissibleRobustnessAbove(r) => format!(
                "no admissible follower sequence gives leader robustness <= {}",
                v(r)
            ),
            ClaimKind::AdmissibleResponseRobustness(r) => format!(
                "the worst-case admissible sequence gives leader robustness {}",
                v(r)
            ),
        }
    }
}

/// One claim of a check, and how it is backed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Claim {
    /// What is claimed.
    pub kind: ClaimKind,
    /// How it is backed.
    pub method: Method,
    /// Whether it holds.
    pub holds: bool,
    /// Where and by how much a failed condition fails (which state or input, at which
    /// t, the exact amount), or where the leader's robustness on the refuting play is
    /// decided; `None` when there is nothing to add.
    pub detail: Option<String>,
    /// The follower sequence the claim is about, when the certificate names it nowhere
    /// else (the closest response).
    pub follower: Option<crate::dynamics::Sequence>,
    /// The amount of a failed condition whose kind has no value of its own (the leader
    /// robustness on a counterexample).
    pub amount: Option<Rat>,
}

/// Builds a claim about a value.
pub(super) type ClaimFn = fn(Rat) -> ClaimKind;

impl Claim {
    /// A claim backed by a solver's UNSAT answer.
    pub fn unsat(kind: ClaimKind) -> Claim {
        Claim {
            kind,
            method: Method::Z3Unsat,
            holds: true,
            detail: None,
            follower: None,
            amount: None,
        }
    }
    /// A condition refuted by a solver's UNSAT answer (`holds: false`).
    pub fn unsat_fails(kind: ClaimKind) -> Claim {
        Claim {
            holds: false,
            ..Claim::unsat(kind)
        }
    }
    /// The value a certificate records: the kind's own, else the amount.
    pub fn value(&self) -> Option<&Rat> {
        self.kind.value().or(self.amount.as_ref())
    }
    /// The claim with its detail.
    pub fn with_detail(mut self, detail: Option<String>) -> Claim {
        self.detail = detail;
        self
    }
    /// A claim decided by exact replay.
    pub fn replay(kind: ClaimKind, holds: bool) -> Claim {
        Claim {
            kind,
            method: Method::ExactReplay,
            holds,
            detail: None,
            follower: None,
            amount: None,
        }
    }
}
