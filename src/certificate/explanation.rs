//! The certificate's `explanation` section (docs/DESIGN.md §6, docs/DECISIONS.md "Why
//! there is no plan"): why there is no plan, each fact backed by the certificate of a
//! modified problem (the leader spec cut down to some of its top-level conjuncts), which
//! `verify` rebuilds from the problem and re-checks.

use serde::{Deserialize, Serialize};

use super::Certificate;
use crate::dynamics::{self, Sequence};
use crate::problem::Problem;

/// Why there is no plan, or what the refuting counterexample breaks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExplanationOut {
    /// The leader spec's top-level conjuncts, as written (numbered from 0 below).
    pub conjuncts: Vec<String>,
    /// `check`, refuted by a counterexample: each conjunct's exact robustness and truth
    /// on the counterexample's play.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub under_counterexample: Vec<ConjunctOut>,
    /// `no-plan`: a set of conjuncts that cannot be guaranteed together.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conflict: Option<ConflictOut>,
    /// `no-plan`: whether the follower's own task can succeed on some plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follower_task: Option<FollowerTaskOut>,
}

/// One conjunct on a play.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConjunctOut {
    /// Which conjunct.
    pub conjunct: usize,
    /// Its exact robustness at `t = 0` (`inf`/`-inf` for constants).
    pub robustness: String,
    /// Whether the play satisfies it.
    pub satisfied: bool,
}

/// A window put on one `G` conjunct of a modified problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowAt {
    /// Which conjunct.
    pub conjunct: usize,
    /// The window's start.
    pub a: usize,
    /// The window's end.
    pub b: usize,
}

/// A modified problem (the leader spec the conjunction of `conjuncts`, in that order,
/// with `window` on one of them) and its synthesis certificate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubOut {
    /// The conjuncts kept.
    pub conjuncts: Vec<usize>,
    /// A shrunk `G` window on one of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<WindowAt>,
    /// Its certificate: `no-plan`, a certified plan, or `unknown` (undecided).
    pub certificate: Certificate,
}

/// A conflict: conjuncts that cannot be guaranteed together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConflictOut {
    /// The conflict, its no-plan certificate.
    pub conflict: SubOut,
    /// `minimum` (every smaller set of conjuncts has a plan), `minimal` (dropping any one
    /// conjunct of it gives a plan), or `not-shown-minimal` (some drop is undecided).
    pub size: String,
    /// For each conjunct of the conflict, a set without it but with the rest of the
    /// conflict: a certified plan (dropping it gives a plan), or undecided.
    pub drops: Vec<SubOut>,
    /// `minimum` only: certified plans of sets that, with `drops`, cover every set of
    /// conjuncts one smaller than the conflict.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub smaller: Vec<SubOut>,
    /// For each `G` conjunct of the conflict, the least window found that still
    /// conflicts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub windows: Vec<WindowOut>,
    /// The follower sequences the conflict's no-plan proof holds (its counterexamples).
    pub defeated_by: Vec<Vec<Vec<String>>>,
}

/// A `G` conjunct's window shrunk: `G[a,b]` (inside its own) still conflicts with the rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowOut {
    /// The conflict with the window: a no-plan certificate.
    pub conflict: SubOut,
    /// Whether every window strictly inside it is shown to give a plan (`looser`).
    pub tight: bool,
    /// Certified plans with the window one step shorter at either end.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub looser: Vec<SubOut>,
}

/// Whether the follower's task can succeed on some plan: some leader sequence in `U_L`
/// and some follower sequence in `U_F` with the play in X and the follower spec met.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FollowerTaskOut {
    /// `feasible` (the sequences below, replayed by `verify`), `infeasible` (UNSAT,
    /// re-derived by `verify`: the fallback is played on every plan) or `unknown`.
    pub answer: String,
    /// `feasible`: the leader sequence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leader: Option<Vec<Vec<String>>>,
    /// `feasible`: the follower sequence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follower: Option<Vec<Vec<String>>>,
}

/// What a run proved about one modified problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    /// A proven no-plan.
    NoPlan,
    /// A certified plan.
    Plan,
    /// Neither (a limit, a solver's `unknown`).
    Undecided,
}

/// What a certificate proves.
pub fn answer_of(c: &Certificate) -> Answer {
    if c.verdict == super::CertVerdict::NoPlan {
        Answer::NoPlan
    } else if c.verdict.certifies() && c.certified == Some(true) {
        Answer::Plan
    } else {
        Answer::Undecided
    }
}

/// Every `k`-subset of `0..n`, in lexicographic order.
pub fn subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    fn go(n: usize, k: usize, from: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for i in from..n {
            cur.push(i);
            go(n, k, i + 1, cur, out);
            cur.pop();
        }
    }
    go(n, k, 0, &mut cur, &mut out);
    out
}

/// Exact replay: `l` in `U_L`, `f` in `U_F`, the play in X, the follower spec met.
pub fn follower_succeeds(p: &Problem, l: &Sequence, f: &Sequence) -> bool {
    if dynamics::input_violation(&p.leader_set, l).is_some()
        || dynamics::input_violation(&p.follower_set, f).is_some()
    {
        return false;
    }
    let Ok(traj) = dynamics::simulate(p, l, f) else {
        return false;
    };
    dynamics::state_violation(p, &traj).is_none()
        && crate::stl::satisfied(&p.follower.core, &traj, 0).unwrap_or(false)
}

/// Each top-level conjunct of the leader spec on the play of `leader` against
/// `follower`: its exact robustness and truth at `t = 0` (`None` if the sequences do not
/// fit the problem).
pub fn conjuncts_on(
    p: &Problem,
    leader: &Sequence,
    follower: &Sequence,
) -> Option<Vec<ConjunctOut>> {
    let traj = dynamics::simulate(p, leader, follower).ok()?;
    p.leader_conjuncts()
        .iter()
        .enumerate()
        .map(|(k, (_, c))| {
            Some(ConjunctOut {
                conjunct: k,
                robustness: crate::stl::robustness(c, &traj, 0).ok()?.to_string(),
                satisfied: crate::stl::satisfied(c, &traj, 0).ok()?,
            })
        })
        .collect()
}
