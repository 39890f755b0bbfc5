//! The re-check of one claim of a plan's certificate: an exact replay of a recorded
//! sequence, or the re-derivation of an UNSAT claim about the plan's responses.

use std::collections::HashMap;

use super::play::{encode_play, leader_terms};
use super::{Enc, Verifier};
use crate::certificate::ClaimOut;
use crate::dynamics::{self, Sequence};
use crate::problem::Problem;
use crate::rational::{format_rational, Rat};
use crate::stl::{self, Core, Ext};

/// What one UNSAT claim asserts is impossible.
pub(super) enum Query {
    /// successful ∧ ¬φL
    SuccessfulBreaks,
    /// successful ∧ ρ(φL) < v
    SuccessfulBelow(Rat),
    /// successful ∧ ρ(φL) ≤ v
    SuccessfulAtMost(Rat),
    /// successful
    Successful,
    /// admissible ∧ ¬φL
    AdmissibleBreaks,
    /// admissible ∧ ρ(φL) < v
    AdmissibleBelow(Rat),
    /// admissible ∧ ρ(φL) ≤ v
    AdmissibleAtMost(Rat),
}

impl Verifier<'_> {
    /// Re-derives an UNSAT claim; returns (holds, note, confirmations).
    pub(super) fn unsat(&mut self, q: Query) -> (bool, String, Vec<String>) {
        self.count += 1;
        let tag = self.count.to_string();
        let mut facts = Vec::new();
        let leader = leader_terms(self.p, Some(&self.plan), &tag, &mut facts);
        let play = encode_play(self.p, &leader, None, &tag);
        let mut enc = Enc {
            states: &play.states,
            memo: HashMap::new(),
        };
        facts.extend(play.facts.iter().cloned());
        facts.push(play.admissible.clone());
        let successful = matches!(
            q,
            Query::SuccessfulBreaks
                | Query::SuccessfulBelow(_)
                | Query::SuccessfulAtMost(_)
                | Query::Successful
        );
        if successful {
            facts.push(enc.sat(&self.p.follower.core, 0));
        }
        let leader = &self.p.leader.core;
        match &q {
            Query::SuccessfulBreaks | Query::AdmissibleBreaks => {
                facts.push(enc.sat(leader, 0).not())
            }
            Query::SuccessfulBelow(v) | Query::AdmissibleBelow(v) => {
                facts.push(enc.go(leader, 0, 1, v).not())
            }
            Query::SuccessfulAtMost(v) | Query::AdmissibleAtMost(v) => {
                facts.push(enc.go(leader, 0, 2, v).not())
            }
            Query::Successful => {}
        }
        self.decide(&facts, &tag)
    }
}

/// Replays a follower sequence: in U_F and admissible; the trajectory.
fn admissible(p: &Problem, plan: &Sequence, uf: &Sequence) -> Result<dynamics::Trajectory, String> {
    dynamics::check_shape(p, uf, "follower", &p.follower_inputs).map_err(|e| e.to_string())?;
    if let Some(v) = dynamics::input_violation(&p.follower_set, uf) {
        return Err(format!("follower input leaves U_F {v}"));
    }
    let traj = dynamics::simulate(p, plan, uf).map_err(|e| e.to_string())?;
    if let Some(v) = dynamics::state_violation(p, &traj) {
        return Err(format!("the play leaves X {v}"));
    }
    Ok(traj)
}

fn sat(f: &Core, traj: &dynamics::Trajectory) -> bool {
    stl::satisfied(f, traj, 0).unwrap_or(false)
}

fn rho(f: &Core, traj: &dynamics::Trajectory) -> Option<Rat> {
    match stl::robustness(f, traj, 0) {
        Ok(Ext::Fin(r)) => Some(r),
        _ => None,
    }
}

/// The re-check of one claim: its method must fit it (`z3-unsat` for an UNSAT claim,
/// `exact-replay` for every other), then it is re-derived or replayed; returns (holds,
/// note, confirmations).
#[allow(clippy::too_many_arguments)]
pub(super) fn check_claim(
    v: &mut Verifier,
    c: &ClaimOut,
    value: Option<Rat>,
    plan: &Sequence,
    witness: &Option<Sequence>,
    cx: &Option<Sequence>,
    worst: &Option<Sequence>,
    fallback_traj: &Option<dynamics::Trajectory>,
    candidates: &[Sequence],
) -> (bool, String, Vec<String>) {
    let expect_method = |m: &str| c.method == m;
    let id = c.claim.as_str();
    let unsat_ids = [
        "no-successful-response-breaks-leader",
        "no-cooperative-plan",
        "no-antagonistic-plan",
        "no-adversarial-plan",
        "successful-robustness-at-least",
        "successful-robustness-above",
        "no-successful-response",
        "no-admissible-response-breaks-leader",
        "admissible-robustness-at-least",
        "admissible-robustness-above",
    ];
    let unsat = unsat_ids.contains(&id);
    let method_ok = if unsat {
        expect_method("z3-unsat")
    } else {
        expect_method("exact-replay")
    };
    if !method_ok {
        return (
            !c.holds,
            format!("claim `{id}` cannot be backed by `{}`", c.method),
            Vec::new(),
        );
    }
    if unsat {
        unsat_claim(v, c, value, candidates)
    } else {
        replay_claim(v.p, c, value, plan, witness, cx, worst, fallback_traj)
    }
}

/// A claim without its (valid) value.
fn needs_value() -> (bool, String, Vec<String>) {
    (
        false,
        "the claim has no (valid) value".to_string(),
        Vec::new(),
    )
}

/// An exact replay's answer (no second solver).
fn replay(ok: bool, note: String) -> (bool, String, Vec<String>) {
    (ok, note, Vec::new())
}

/// An `exact-replay` claim, replayed on the recorded plan and sequences.
#[allow(clippy::too_many_arguments)]
fn replay_claim(
    p: &Problem,
    c: &ClaimOut,
    value: Option<Rat>,
    plan: &Sequence,
    witness: &Option<Sequence>,
    cx: &Option<Sequence>,
    worst: &Option<Sequence>,
    fallback_traj: &Option<dynamics::Trajectory>,
) -> (bool, String, Vec<String>) {
    let id = c.claim.as_str();
    match id {
        "plan-in-bounds" => {
            let bad = dynamics::input_violation(&p.leader_set, plan);
            replay(
                bad.is_none(),
                bad.map_or("replayed: the plan lies in U_L".into(), |b| {
                    format!("the plan leaves U_L {b}")
                }),
            )
        }
        "fallback-admissible" => match fallback_traj {
            Some(t) => {
                let bad = dynamics::state_violation(p, t);
                replay(
                    bad.is_none(),
                    bad.map_or("replayed: the fallback play stays in X".into(), |b| {
                        format!("the fallback play leaves X {b}")
                    }),
                )
            }
            None => replay(false, "the fallback play cannot be simulated".into()),
        },
        "witness-successful" => match witness {
            Some(w) => match admissible(p, plan, w) {
                Ok(t) if sat(&p.follower.core, &t) => {
                    replay(true, "replayed: admissible, follower spec holds".into())
                }
                Ok(_) => replay(
                    false,
                    "the witness does not satisfy the follower spec".into(),
                ),
                Err(e) => replay(false, format!("the witness is not admissible: {e}")),
            },
            None => replay(false, "no witness in the certificate".into()),
        },
        "counterexample-breaks-leader" | "counterexample-admissible-breaks-leader" => match cx {
            Some(s) => match admissible(p, plan, s) {
                Ok(t) => {
                    let succ = id == "counterexample-admissible-breaks-leader"
                        || sat(&p.follower.core, &t);
                    let breaks = !sat(&p.leader.core, &t);
                    replay(
                        succ && breaks,
                        format!(
                            "replayed: follower spec {}, leader spec {}",
                            if succ { "holds" } else { "fails" },
                            if breaks { "fails" } else { "holds" }
                        ),
                    )
                }
                Err(e) => replay(false, format!("the counterexample is not admissible: {e}")),
            },
            None => replay(false, "no counterexample in the certificate".into()),
        },
        "worst-response-robustness" | "worst-admissible-response-robustness" => {
            replay_worst(p, id, value, plan, worst)
        }
        "fallback-satisfies-leader" | "fallback-breaks-leader" => {
            replay_fallback_leader(p, id, value, fallback_traj)
        }
        other => (!c.holds, format!("unknown claim `{other}`"), Vec::new()),
    }
}

/// The worst-case response's leader robustness: replayed, a member of the responses the
/// claim ranges over, and equal to the claimed value.
fn replay_worst(
    p: &Problem,
    id: &str,
    value: Option<Rat>,
    plan: &Sequence,
    worst: &Option<Sequence>,
) -> (bool, String, Vec<String>) {
    let Some(val) = value else {
        return needs_value();
    };
    match worst {
        Some(s) => match admissible(p, plan, s) {
            Ok(t) => {
                let member =
                    id == "worst-admissible-response-robustness" || sat(&p.follower.core, &t);
                let r = rho(&p.leader.core, &t);
                replay(
                    member && r.as_ref() == Some(&val),
                    format!(
                        "replayed: {} response, leader robustness {}",
                        if member {
                            "a successful"
                        } else {
                            "NOT a successful"
                        },
                        r.map_or("undefined".into(), |r| format_rational(&r))
                    ),
                )
            }
            Err(e) => replay(
                false,
                format!("the worst-case response is not admissible: {e}"),
            ),
        },
        None => replay(false, "no worst-case response in the certificate".into()),
    }
}

/// The fallback play against the leader's spec (with its robustness, when it holds).
fn replay_fallback_leader(
    p: &Problem,
    id: &str,
    value: Option<Rat>,
    fallback_traj: &Option<dynamics::Trajectory>,
) -> (bool, String, Vec<String>) {
    match fallback_traj {
        Some(t) => {
            let s = sat(&p.leader.core, t);
            if id == "fallback-breaks-leader" {
                replay(
                    !s,
                    format!(
                        "replayed: the leader spec {}",
                        if s { "holds" } else { "fails" }
                    ),
                )
            } else {
                let Some(val) = value else {
                    return needs_value();
                };
                let r = rho(&p.leader.core, t);
                replay(
                    s && r.as_ref() == Some(&val),
                    format!(
                        "replayed: leader spec {}, robustness {}",
                        if s { "holds" } else { "fails" },
                        r.map_or("undefined".into(), |r| format_rational(&r))
                    ),
                )
            }
        }
        None => replay(false, "the fallback play cannot be simulated".into()),
    }
}

/// A `z3-unsat` claim about the plan's responses (or that no plan exists), re-derived.
fn unsat_claim(
    v: &mut Verifier,
    c: &ClaimOut,
    value: Option<Rat>,
    candidates: &[Sequence],
) -> (bool, String, Vec<String>) {
    let id = c.claim.as_str();
    match id {
        "no-successful-response-breaks-leader" => v.unsat(Query::SuccessfulBreaks),
        "no-successful-response" => v.unsat(Query::Successful),
        "no-admissible-response-breaks-leader" => v.unsat(Query::AdmissibleBreaks),
        "successful-robustness-at-least" => match value {
            Some(val) => v.unsat(Query::SuccessfulBelow(val)),
            None => needs_value(),
        },
        "successful-robustness-above" => match value {
            Some(val) => v.unsat(Query::SuccessfulAtMost(val)),
            None => needs_value(),
        },
        "admissible-robustness-at-least" => match value {
            Some(val) => v.unsat(Query::AdmissibleBelow(val)),
            None => needs_value(),
        },
        "admissible-robustness-above" => match value {
            Some(val) => v.unsat(Query::AdmissibleAtMost(val)),
            None => needs_value(),
        },
        "no-cooperative-plan" | "no-antagonistic-plan" | "no-adversarial-plan" => {
            let kind = id
                .trim_start_matches("no-")
                .trim_end_matches("-plan")
                .to_string();
            v.no_plan(&kind, candidates)
        }
        other => (!c.holds, format!("unknown claim `{other}`"), Vec::new()),
    }
}
