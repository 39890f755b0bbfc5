//! The Stackelberg semantics (docs/DESIGN.md §1–2) decided exactly for one leader plan: the
//! exact checker behind `stackstl check`, and the verification step of every engine.
//!
//! Order of the questions (each answer backed by exact replay or a Z3 UNSAT):
//! 1. the plan lies in `U_L`, and the fallback play is admissible (exact replay; under
//!    `fallback_admissibility = "when-played"` required only when the fallback is played);
//! 2. does a successful follower response exist? (Z3; the witness is replayed; if not,
//!    the follower's closest admissible response, diagnosis only);
//! 3. if yes: does a successful response break `φL`? (Z3; a counterexample is replayed);
//!    and the worst-case leader robustness over successful responses, certified by
//!    the UNSAT of "some successful response does strictly worse";
//! 4. if no: does the fallback play satisfy `φL`? (exact replay).
//!
//! The engines' verification step stops at the first failed condition; `stackstl check`
//! ([`CheckOptions::diagnose`]) evaluates every one and states each failure's amount.
//!
//! Every model Z3 returns is replayed in rationals before it is used; a model that
//! fails its replay is an error, never a result.

use std::path::PathBuf;
use std::time::Duration;

use num_traits::{Signed, Zero};

use crate::dynamics::{self, Sequence};
pub use crate::encode::StateEncoding;
use crate::problem::{Norm, Problem};
use crate::rational::Rat;

mod checker;
mod claims;
mod session;
mod worst_case;

pub use checker::Checker;
pub use claims::{Claim, ClaimKind, Method};

/// Which followers the leader's plan is judged against (a certificate's
/// `follower_model`: `rational` or `adversarial`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FollowerModel {
    /// Rational followers: best responses (docs/DESIGN.md §1).
    Rational,
    /// Every admissible follower sequence (classic robust synthesis).
    Adversarial,
}

/// The answer about one plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Successful responses exist and every one keeps `φL`.
    Cooperative,
    /// No successful response exists and the fallback play keeps `φL`.
    Antagonistic,
    /// Every admissible follower sequence keeps `φL`.
    Adversarial,
    /// The plan fails; see the reason and counterexample.
    Refuted,
    /// A solver gave up (timeout, resource limit).
    Unknown,
}

impl Verdict {
    /// The certificate's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Cooperative => "cooperative",
            Verdict::Antagonistic => "antagonistic",
            Verdict::Adversarial => "adversarial",
            Verdict::Refuted => "refuted",
            Verdict::Unknown => "unknown",
        }
    }
}
/// The certified worst case over the best responses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WorstCase {
    /// Worst-case leader robustness: attained by `response`, or (`attained: false`) a
    /// proven strict lower bound `l` — every best response has robustness `> l` — with
    /// `response` a best response of robustness `upper < l + 10⁻⁶·(1 + |l|)`.
    pub leader_robustness: Rat,
    /// Whether `response` attains it.
    pub attained: bool,
    /// A best response attaining it, or the bracketing one.
    pub response: Option<Sequence>,
    /// `attained: false`: the robustness of `response`.
    pub upper: Option<Rat>,
    /// The leader's effort (exact).
    pub effort: Rat,
    /// `w_e·effort − w_r·robustness`: the worst-case cost (`attained: false`: a proven
    /// upper bound on it, within the bracket).
    pub cost: Rat,
}

/// Why a check stopped without an answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StopReason {
    /// The solver's reason (e.g. `timeout`, `canceled`).
    pub reason: String,
    /// Which question was being asked.
    pub during: String,
}

/// The full answer about one plan.
#[derive(Debug, Clone)]
pub struct CheckResult {
    /// The verdict.
    pub verdict: Verdict,
    /// One sentence saying why.
    pub reason: String,
    /// The plan checked.
    pub leader: Sequence,
    /// A successful response (cooperative).
    pub witness: Option<Sequence>,
    /// The refuting follower sequence (refuted).
    pub counterexample: Option<Sequence>,
    /// The certified worst case.
    pub worst_case: Option<WorstCase>,
    /// What was shown, and how.
    pub claims: Vec<Claim>,
    /// Set when the verdict is unknown.
    pub stop: Option<StopReason>,
    /// Z3 queries made.
    pub queries: usize,
    /// Wall time.
    pub elapsed: Duration,
}

/// Options of a check.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// Judge against rational or adversarial followers.
    pub follower: FollowerModel,
    /// Wall-clock limit for the whole check (default: none).
    pub timeout: Option<Duration>,
    /// Write every Z3 query as an SMT-LIB2 file into this folder.
    pub emit_smt2: Option<PathBuf>,
    /// How states are encoded (default: state variables, measured faster for checking).
    pub states: crate::encode::StateEncoding,
    /// Evaluate every condition (docs/DESIGN.md §6), not only up to the first that fails:
    /// the amounts of every failure, the follower's closest response when none succeeds,
    /// and the worst case over best responses of a refuted plan (default: off, as the
    /// engines' verification step needs only the verdict and its counterexample;
    /// `stackstl check` turns it on).
    pub diagnose: bool,
}

impl Default for CheckOptions {
    fn default() -> CheckOptions {
        CheckOptions {
            follower: FollowerModel::Rational,
            timeout: None,
            emit_smt2: None,
            states: crate::encode::StateEncoding::Variables,
            diagnose: false,
        }
    }
}

/// A failure that is not an outcome: a model that failed its exact replay, an I/O error.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckError {
    /// Z3 returned a model that does not replay exactly (a solver or encoder bug).
    #[error("internal error: a Z3 model failed its exact replay ({0}); no result is reported")]
    ModelReplay(String),
    /// The plan has the wrong shape.
    #[error("{0}")]
    Shape(#[from] dynamics::ShapeError),
    /// Writing an SMT-LIB2 file failed.
    #[error("cannot write SMT-LIB2 file: {0}")]
    Io(String),
}

/// The effort of a leader plan (docs/DESIGN.md §1), exactly.
pub fn effort(norm: Norm, plan: &Sequence) -> Rat {
    plan.iter()
        .map(|u| match norm {
            Norm::L1 => u.iter().map(Signed::abs).fold(Rat::zero(), |a, b| a + b),
            Norm::Linf => u.iter().map(Signed::abs).max().unwrap_or_else(Rat::zero),
            Norm::L2sq => u.iter().map(|x| x * x).fold(Rat::zero(), |a, b| a + b),
        })
        .fold(Rat::zero(), |a, b| a + b)
}

/// `w_e·effort − w_r·ρ`.
pub fn cost(p: &Problem, plan: &Sequence, rho: &Rat) -> Rat {
    &p.cost.effort_weight * effort(p.cost.norm, plan) - &p.cost.robustness_weight * rho
}
/// Which kind of solution to synthesize (a certificate's `kind` fields).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// `SR(uL) ≠ ∅` and every successful response keeps `φL`.
    Cooperative,
    /// `SR(uL) = ∅` and the fallback play keeps `φL`.
    Antagonistic,
    /// Every admissible follower sequence keeps `φL` (the robust baseline).
    Adversarial,
}

impl std::fmt::Display for Kind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Kind {
    /// Whether a plan of this kind must keep the fallback play in `X`
    /// (docs/DESIGN.md §1): always, unless the kind is cooperative under
    /// `fallback_admissibility = "when-played"` (its fallback is never played). The
    /// adversarial baseline keeps the requirement under both settings: it guarantees an
    /// admissible play exists, so that "every admissible sequence keeps φL" is not vacuous.
    pub fn needs_admissible_fallback(self, p: &Problem) -> bool {
        self != Kind::Cooperative || p.fallback_admissibility.always()
    }

    /// The certificate's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Kind::Cooperative => "cooperative",
            Kind::Antagonistic => "antagonistic",
            Kind::Adversarial => "adversarial",
        }
    }
}
