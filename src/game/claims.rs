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
    /// The follower witness is a successful response.
    WitnessSuccessful,
    /// No successful response violates `φL`.
    NoSuccessfulBreaksLeader,
    /// No successful response has leader robustness `< v`.
    SuccessfulRobustnessAtLeast(Rat),
    /// No successful response has leader robustness `≤ v` (an unattained infimum).
    SuccessfulRobustnessAbove(Rat),
    /// The given successful response has leader robustness exactly `v`.
    ResponseRobustness(Rat),
    /// No successful response exists.
    NoSuccessfulResponse,
    /// The fallback play satisfies `φL`, with robustness `v`.
    FallbackSatisfiesLeader(Rat),
    /// The fallback play violates `φL`.
    FallbackBreaksLeader,
    /// The counterexample is a successful response that violates `φL`.
    CounterexampleBreaksLeader,
    /// No admissible follower sequence violates `φL`.
    NoAdmissibleBreaksLeader,
    /// No admissible follower sequence has leader robustness `< v`.
    AdmissibleRobustnessAtLeast(Rat),
    /// No admissible follower sequence has leader robustness `≤ v`.
    AdmissibleRobustnessAbove(Rat),
    /// The counterexample is admissible and violates `φL`.
    CounterexampleAdmissibleBreaksLeader,
    /// The given admissible follower sequence has leader robustness exactly `v`.
    AdmissibleResponseRobustness(Rat),
}

impl ClaimKind {
    /// A stable identifier.
    pub fn id(&self) -> &'static str {
        match self {
            ClaimKind::PlanInBounds => "plan-in-bounds",
            ClaimKind::FallbackAdmissible => "fallback-admissible",
            ClaimKind::WitnessSuccessful => "witness-successful",
            ClaimKind::NoSuccessfulBreaksLeader => "no-successful-response-breaks-leader",
            ClaimKind::SuccessfulRobustnessAtLeast(_) => "successful-robustness-at-least",
            ClaimKind::SuccessfulRobustnessAbove(_) => "successful-robustness-above",
            ClaimKind::ResponseRobustness(_) => "worst-response-robustness",
            ClaimKind::NoSuccessfulResponse => "no-successful-response",
            ClaimKind::FallbackSatisfiesLeader(_) => "fallback-satisfies-leader",
            ClaimKind::FallbackBreaksLeader => "fallback-breaks-leader",
            ClaimKind::CounterexampleBreaksLeader => "counterexample-breaks-leader",
            ClaimKind::NoAdmissibleBreaksLeader => "no-admissible-response-breaks-leader",
            ClaimKind::AdmissibleRobustnessAtLeast(_) => "admissible-robustness-at-least",
            ClaimKind::AdmissibleRobustnessAbove(_) => "admissible-robustness-above",
            ClaimKind::CounterexampleAdmissibleBreaksLeader => {
                "counterexample-admissible-breaks-leader"
            }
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
            | ClaimKind::AdmissibleResponseRobustness(v) => Some(v),
            _ => None,
        }
    }

    /// The human sentence.
    pub fn sentence(&self) -> String {
        let v = |r: &Rat| format_rational(r);
        match self {
            ClaimKind::PlanInBounds => "every leader input lies in U_L".into(),
            ClaimKind::FallbackAdmissible => "the fallback play stays in X".into(),
            ClaimKind::WitnessSuccessful => "the follower witness is a successful response (admissible, satisfies the follower spec)".into(),
            ClaimKind::NoSuccessfulBreaksLeader => "no successful follower response violates the leader spec".into(),
            ClaimKind::SuccessfulRobustnessAtLeast(r) => format!("no successful follower response gives leader robustness < {}", v(r)),
            ClaimKind::SuccessfulRobustnessAbove(r) => format!("no successful follower response gives leader robustness <= {}", v(r)),
            ClaimKind::ResponseRobustness(r) => format!("the worst-case response is successful and gives leader robustness {}", v(r)),
            ClaimKind::NoSuccessfulResponse => "no successful follower response exists".into(),
            ClaimKind::FallbackSatisfiesLeader(r) => format!("the fallback play satisfies the leader spec with robustness {}", v(r)),
            ClaimKind::FallbackBreaksLeader => "the fallback play violates the leader spec".into(),
            ClaimKind::CounterexampleBreaksLeader => "the counterexample is a successful response under which the leader spec fails".into(),
            ClaimKind::NoAdmissibleBreaksLeader => "no admissible follower sequence violates the leader spec".into(),
            ClaimKind::AdmissibleRobustnessAtLeast(r) => format!("no admissible follower sequence gives leader robustness < {}", v(r)),
            ClaimKind::AdmissibleRobustnessAbove(r) => format!("no admissible follower sequence gives leader robustness <= {}", v(r)),
            ClaimKind::CounterexampleAdmissibleBreaksLeader => "the counterexample is an admissible follower sequence under which the leader spec fails".into(),
            ClaimKind::AdmissibleResponseRobustness(r) => format!("the worst-case admissible sequence gives leader robustness {}", v(r)),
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
        }
    }
    /// A claim decided by exact replay.
    pub fn replay(kind: ClaimKind, holds: bool) -> Claim {
        Claim {
            kind,
            method: Method::ExactReplay,
            holds,
        }
    }
}
