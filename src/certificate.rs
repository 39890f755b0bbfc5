//! Certificates (DESIGN §6): self-contained JSON documents, serialization types kept
//! apart from the internal ones. Rationals are canonical `"p/q"` strings; the field
//! order is fixed by the struct order, so a snapshot changes only when meaning changes.

use serde::{Deserialize, Serialize};

use crate::dynamics::Sequence;
use crate::game::{CheckResult, FollowerModel};
use crate::problem::Problem;
use crate::rational::{format_rational, parse_rational, Rat};

/// The format tag every certificate carries.
pub const FORMAT: &str = "stackstl-certificate/1";

/// A certificate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// Always [`FORMAT`].
    pub format: String,
    /// `cooperative | antagonistic | adversarial | refuted | no-plan | unknown`.
    pub verdict: String,
    /// One sentence: why.
    pub reason: String,
    /// Which problem.
    pub problem: ProblemRef,
    /// `cegis | qe | milp | check`.
    pub engine: String,
    /// `rational` (Stackelberg best responses) or `adversarial`.
    pub follower_model: String,
    /// `uL[0..N]`.
    pub leader_plan: Option<Vec<Vec<String>>>,
    /// A successful follower response (cooperative verdicts), else null.
    pub follower_witness: Option<Vec<Vec<String>>>,
    /// The follower's fallback play.
    pub fallback: Vec<Vec<String>>,
    /// The refuting follower sequence (refuted verdicts), else null.
    pub counterexample: Option<Vec<Vec<String>>>,
    /// The certified worst case over best responses (null where there is no plan).
    pub worst_case: Option<WorstCaseOut>,
    /// Counterexamples found during synthesis.
    pub counterexamples: Vec<CounterexampleOut>,
    /// What was shown, and how.
    pub claims: Vec<ClaimOut>,
    /// The solver that answered the UNSAT claims.
    pub solver: SolverOut,
    /// Statistics (timings are redacted in snapshots).
    pub stats: StatsOut,
}

/// The problem a certificate is about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemRef {
    /// The problem's name.
    pub name: String,
    /// The file as given when the certificate was made.
    pub path: String,
    /// SHA-256 of the file.
    pub sha256: String,
}

/// The worst case over best responses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorstCaseOut {
    /// Worst-case (supremum) cost `w_e·effort − w_r·robustness`.
    pub cost: String,
    /// Worst-case (infimum) leader robustness.
    pub leader_robustness: String,
    /// The leader's effort.
    pub effort: String,
    /// Whether a best response attains it; false: an infimum (strict atoms).
    pub attained: bool,
    /// A best response attaining it (or within `upper` of an unattained infimum).
    pub response: Option<Vec<Vec<String>>>,
    /// For an unattained infimum: the robustness of `response`.
    pub upper: Option<String>,
}

/// A counterexample found by synthesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CounterexampleOut {
    /// The iteration that found it.
    pub iteration: usize,
    /// The follower sequence.
    pub follower: Vec<Vec<String>>,
    /// `leader-spec | cost-bound | follower-must-fail`.
    pub broke: String,
}

/// One claim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimOut {
    /// Stable identifier of the claim kind.
    pub claim: String,
    /// The sentence.
    pub statement: String,
    /// The value the claim is about, if any.
    pub value: Option<String>,
    /// `exact-replay | z3-unsat`.
    pub method: String,
    /// Whether it holds.
    pub holds: bool,
    /// Second solvers that confirmed this UNSAT claim (e.g. `cvc5 1.0.3`).
    #[serde(default)]
    pub confirmed_by: Vec<String>,
}

/// Solver name and version.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverOut {
    /// `z3`.
    pub name: String,
    /// e.g. `5.4.1`.
    pub version: String,
}

/// Statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatsOut {
    /// Synthesis iterations (0 for `check`).
    pub iterations: usize,
    /// Solver queries.
    pub queries: usize,
    /// Wall time in milliseconds.
    pub elapsed_ms: u64,
}

/// A sequence as strings.
pub fn seq_out(s: &Sequence) -> Vec<Vec<String>> {
    s.iter()
        .map(|u| u.iter().map(format_rational).collect())
        .collect()
}

/// A sequence from strings; `None` if any entry is not an exact number.
pub fn seq_in(s: &[Vec<String>]) -> Option<Sequence> {
    s.iter()
        .map(|u| u.iter().map(|x| parse_rational(x).ok()).collect())
        .collect()
}

/// Reads one rational field.
pub fn rat_in(s: &str) -> Option<Rat> {
    parse_rational(s).ok()
}

/// The Z3 version in use, `major.minor.build`.
pub fn z3_version() -> String {
    // `Z3 5.4.1.0` → `5.4.1`
    let full = z3::full_version();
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

/// The certificate of a check.
pub fn from_check(
    p: &Problem,
    r: &CheckResult,
    follower: FollowerModel,
    engine: &str,
    iterations: usize,
) -> Certificate {
    Certificate {
        format: FORMAT.to_string(),
        verdict: r.verdict.as_str().to_string(),
        reason: r.reason.clone(),
        problem: ProblemRef {
            name: p.name.clone(),
            path: p.source.path.clone(),
            sha256: p.source.sha256.clone(),
        },
        engine: engine.to_string(),
        follower_model: match follower {
            FollowerModel::Rational => "rational",
            FollowerModel::Adversarial => "adversarial",
        }
        .to_string(),
        leader_plan: Some(seq_out(&r.leader)),
        follower_witness: r.witness.as_ref().map(seq_out),
        fallback: seq_out(&p.fallback),
        counterexample: r.counterexample.as_ref().map(seq_out),
        worst_case: r.worst_case.as_ref().map(|w| WorstCaseOut {
            cost: format_rational(&w.cost),
            leader_robustness: format_rational(&w.leader_robustness),
            effort: format_rational(&w.effort),
            attained: w.attained,
            response: w.response.as_ref().map(seq_out),
            upper: w.upper.as_ref().map(format_rational),
        }),
        counterexamples: Vec::new(),
        claims: r
            .claims
            .iter()
            .map(|c| ClaimOut {
                claim: c.kind.id().to_string(),
                statement: c.kind.sentence(),
                value: c.kind.value().map(format_rational),
                method: c.method.as_str().to_string(),
                holds: c.holds,
                confirmed_by: Vec::new(),
            })
            .collect(),
        solver: SolverOut {
            name: "z3".to_string(),
            version: z3_version(),
        },
        stats: StatsOut {
            iterations,
            queries: r.queries,
            elapsed_ms: r.elapsed.as_millis() as u64,
        },
    }
}

impl Certificate {
    /// Pretty JSON with a trailing newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        s.push('\n');
        s
    }
}
