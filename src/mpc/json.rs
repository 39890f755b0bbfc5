//! The machine-readable form of a closed-loop run, `stackstl-mpc/1` (docs/DESIGN.md §9).

use serde::Serialize;

use super::{MpcRun, MpcStop};
use crate::certificate::{seq_out, Certificate};
use crate::problem::Problem;
use crate::rational::format_rational;

/// The format tag.
pub const FORMAT: &str = "stackstl-mpc/1";

/// `stackstl mpc --json`.
#[derive(Debug, Serialize)]
pub struct MpcOut<'a> {
    /// `stackstl-mpc/1`.
    pub format: &'static str,
    /// The problem as given.
    pub problem: ProblemOut,
    /// The follower's policy.
    pub policy: &'static str,
    /// `x[0..=N]` as played (fewer when the run stopped early).
    pub states: Vec<Vec<String>>,
    /// `uL[k]` as played.
    pub leader_inputs: Vec<Vec<String>>,
    /// `uF[k]` as played.
    pub follower_inputs: Vec<Vec<String>>,
    /// A record per step.
    pub steps: Vec<StepOut>,
    /// Every commitment's certificate, in step order (steps that committed).
    pub commitments: Vec<&'a Certificate>,
    /// Both specs on the played trajectory (a completed run).
    pub played: Option<PlayedOut>,
    /// The first commitment's certified worst-case leader robustness.
    pub open_loop_margin: Option<String>,
    /// How the run ended.
    pub stop: StopOut,
}

/// The problem a run was made on.
#[derive(Debug, Serialize)]
pub struct ProblemOut {
    /// Its name.
    pub name: String,
    /// The file as given.
    pub path: String,
    /// SHA-256 of the file.
    pub sha256: String,
}

/// One step.
#[derive(Debug, Serialize)]
pub struct StepOut {
    /// `k`.
    pub step: usize,
    /// The step's problem file.
    pub problem: String,
    /// The commitment's certificate file (`null`: the leader's spec was decided, the
    /// last commitment played on).
    pub certificate: Option<String>,
    /// `uL[k..N)`.
    pub commitment: Vec<Vec<String>>,
    /// Its certified worst-case leader robustness.
    pub margin: Option<String>,
    /// Its certified worst-case cost to go.
    pub cost: Option<String>,
    /// The previous commitment's tail judged in this step's game.
    pub warm_start: Option<WarmOut>,
    /// The follower's chosen sequence against the commitment (`uF[k..N)`).
    pub response: Vec<Vec<String>>,
    /// Where the follower left its best responses.
    pub deviation: Option<String>,
}

/// The previous commitment's tail.
#[derive(Debug, Serialize)]
pub struct WarmOut {
    /// The exact checker's verdict on it in this step's game.
    pub verdict: String,
    /// Its certified worst-case leader robustness there.
    pub margin: Option<String>,
    /// Whether it is this step's commitment.
    pub kept: bool,
    /// The checker's reason for its verdict.
    pub reason: String,
}

/// The specs on the played trajectory.
#[derive(Debug, Serialize)]
pub struct PlayedOut {
    /// `ρ(φL, x)`.
    pub leader_robustness: String,
    /// Whether `φL` holds.
    pub leader_satisfied: bool,
    /// `ρ(φF, x)`.
    pub follower_robustness: String,
    /// Whether `φF` holds.
    pub follower_satisfied: bool,
    /// The leader's effort over the played inputs.
    pub leader_effort: String,
}

/// How a run ended.
#[derive(Debug, Serialize)]
pub struct StopOut {
    /// `completed`, `no-plan` or `unknown`.
    pub status: &'static str,
    /// The step that stopped it.
    pub step: Option<usize>,
    /// Why.
    pub why: Option<String>,
}

/// The document of `run` on `p`.
pub fn document<'a>(p: &Problem, run: &'a MpcRun) -> MpcOut<'a> {
    let fmt = |r: &crate::rational::Rat| format_rational(r);
    MpcOut {
        format: FORMAT,
        problem: ProblemOut {
            name: p.name.clone(),
            path: p.source.path.clone(),
            sha256: p.source.sha256.clone(),
        },
        policy: run.policy,
        states: seq_out(&run.states),
        leader_inputs: seq_out(&run.leader_inputs()),
        follower_inputs: seq_out(&run.follower_inputs()),
        steps: run
            .steps
            .iter()
            .map(|s| StepOut {
                step: s.k,
                problem: s.problem.display().to_string(),
                certificate: s.certificate_path.as_ref().map(|c| c.display().to_string()),
                commitment: seq_out(&s.commitment),
                margin: s.margin.as_ref().map(fmt),
                cost: s.cost.as_ref().map(fmt),
                warm_start: s.warm.as_ref().map(|w| WarmOut {
                    verdict: crate::certificate::CertVerdict::from(w.verdict).to_string(),
                    margin: w.margin.as_ref().map(fmt),
                    kept: w.kept,
                    reason: w.reason.clone(),
                }),
                response: seq_out(&s.response),
                deviation: s.deviation.clone(),
            })
            .collect(),
        commitments: run
            .steps
            .iter()
            .filter_map(|s| s.certificate.as_ref())
            .collect(),
        played: run.played.as_ref().map(|pl| PlayedOut {
            leader_robustness: pl.leader_robustness.to_string(),
            leader_satisfied: pl.leader_satisfied,
            follower_robustness: pl.follower_robustness.to_string(),
            follower_satisfied: pl.follower_satisfied,
            leader_effort: fmt(&pl.leader_effort),
        }),
        open_loop_margin: run.open_loop_margin().map(fmt),
        stop: match &run.stop {
            MpcStop::Completed => StopOut {
                status: "completed",
                step: None,
                why: None,
            },
            MpcStop::NoPlan { step, why } => StopOut {
                status: "no-plan",
                step: Some(*step),
                why: Some(why.clone()),
            },
            MpcStop::LeftStates { step, why } => StopOut {
                status: "left-states",
                step: Some(*step),
                why: Some(why.clone()),
            },
            MpcStop::Unknown { step, why } => StopOut {
                status: "unknown",
                step: Some(*step),
                why: Some(why.clone()),
            },
        },
    }
}

/// What a picture needs, read back from a `stackstl-mpc/1` document: the first
/// commitment's certificate, the played states, each commitment's step, plan and
/// follower answer, the policy. An error names what is missing or malformed.
pub type ReadBack = (
    Certificate,
    Vec<Vec<crate::rational::Rat>>,
    Vec<(usize, crate::dynamics::Sequence, crate::dynamics::Sequence)>,
    String,
);

/// Reads a `stackstl-mpc/1` document back ([`ReadBack`]).
pub fn read_back(v: &serde_json::Value) -> Result<ReadBack, String> {
    if v.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
        return Err(format!("not a `{FORMAT}` document"));
    }
    let seq = |x: &serde_json::Value, what: &str| -> Result<crate::dynamics::Sequence, String> {
        let rows: Vec<Vec<String>> =
            serde_json::from_value(x.clone()).map_err(|e| format!("`{what}`: {e}"))?;
        crate::certificate::seq_in(&rows).ok_or_else(|| format!("`{what}` has a malformed number"))
    };
    let first = v
        .get("commitments")
        .and_then(|c| c.get(0))
        .ok_or("the run made no commitment")?;
    let first: Certificate =
        serde_json::from_value(first.clone()).map_err(|e| format!("`commitments[0]`: {e}"))?;
    let states = seq(&v["states"], "states")?;
    let mut commitments = Vec::new();
    for s in v["steps"].as_array().ok_or("`steps` is missing")? {
        if s["certificate"].is_null() {
            continue;
        }
        let k = s["step"].as_u64().ok_or("a step has no `step`")? as usize;
        commitments.push((
            k,
            seq(&s["commitment"], "commitment")?,
            seq(&s["response"], "response")?,
        ));
    }
    let policy = v["policy"].as_str().unwrap_or("?").to_string();
    Ok((first, states, commitments, policy))
}
