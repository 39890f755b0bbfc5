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
    /// admissible ∧ ρ(φF) > v
    FollowerAbove(Rat),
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
            Query::FollowerAbove(v) => facts.push(enc.go(&self.p.follower.core, 0, 2, v)),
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

/// The spelling of certificates written before every condition was stated with its
/// truth value: `witness-successful` is `successful-response-exists` (holds),
/// `no-successful-response` the same failing, `counterexample-breaks-leader` (and its
/// adversarial twin) the failing `no-…-breaks-leader`, `fallback-breaks-leader` the
/// failing `fallback-satisfies-leader`.
fn normalized(c: &ClaimOut) -> ClaimOut {
    let (id, holds) = match (c.claim.as_str(), c.holds) {
        ("witness-successful", h) => ("successful-response-exists", h),
        ("no-successful-response", h) => ("successful-response-exists", !h),
        ("counterexample-breaks-leader", h) => ("no-successful-response-breaks-leader", !h),
        ("counterexample-admissible-breaks-leader", h) => {
            ("no-admissible-response-breaks-leader", !h)
        }
        ("fallback-breaks-leader", h) => ("fallback-satisfies-leader", !h),
        _ => return c.clone(),
    };
    ClaimOut {
        claim: id.into(),
        holds,
        ..c.clone()
    }
}

/// The claims' ids after [`normalized`], as the verdict's support reads them.
pub(super) fn normalized_claims(cert: &crate::certificate::Certificate) -> Vec<ClaimOut> {
    cert.claims.iter().map(normalized).collect()
}

/// The re-check of one claim: its method must fit it (`z3-unsat` where a solver's UNSAT
/// answer decides its truth value, `exact-replay` for every other), then it is re-derived
/// or replayed; returns (its truth value, `None` when it cannot be established; note;
/// confirmations).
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
) -> (Option<bool>, String, Vec<String>) {
    // the old spellings carried no value on a failure
    let aliased = normalized(c).claim != c.claim;
    let c = &normalized(c);
    let id = c.claim.as_str();
    let unsat_ids = [
        "no-cooperative-plan",
        "no-antagonistic-plan",
        "no-adversarial-plan",
        "successful-robustness-at-least",
        "successful-robustness-above",
        "admissible-robustness-at-least",
        "admissible-robustness-above",
        "follower-robustness-at-most",
    ];
    // a condition's truth value is proven by UNSAT one way, shown by a replayed sequence
    // the other
    let unsat = match id {
        "successful-response-exists" => !c.holds,
        "no-successful-response-breaks-leader" | "no-admissible-response-breaks-leader" => c.holds,
        _ => unsat_ids.contains(&id),
    };
    // a value exactly where the claim is about one (a failed breaks-condition's is the
    // counterexample's leader robustness), and a well-formed one
    let valued = [
        "successful-robustness-at-least",
        "successful-robustness-above",
        "worst-response-robustness",
        "fallback-satisfies-leader",
        "admissible-robustness-at-least",
        "admissible-robustness-above",
        "worst-admissible-response-robustness",
        "follower-robustness-at-most",
        "follower-closest-response-robustness",
    ];
    let breaks = matches!(
        id,
        "no-successful-response-breaks-leader" | "no-admissible-response-breaks-leader"
    );
    let wants_value = valued.contains(&id) || (breaks && !c.holds);
    let may_lack = aliased && !c.holds;
    if c.value.is_some() && (value.is_none() || !wants_value)
        || c.value.is_none() && wants_value && !may_lack
    {
        return (
            None,
            format!("claim `{id}` has a value it cannot have, or lacks the one it needs"),
            Vec::new(),
        );
    }
    let method_ok = c.method == if unsat { "z3-unsat" } else { "exact-replay" };
    if !method_ok {
        return (
            None,
            format!(
                "claim `{id}` (holds: {}) cannot be backed by `{}`",
                c.holds, c.method
            ),
            Vec::new(),
        );
    }
    if unsat {
        let (proven, note, confirmed) = unsat_claim(v, c, value, candidates);
        // UNSAT proves the claim, except "a successful response exists", which it refutes
        (
            proven.then_some(id != "successful-response-exists"),
            note,
            confirmed,
        )
    } else {
        let (truth, note, _) = replay_claim(v.p, c, value, plan, witness, cx, worst, fallback_traj);
        (truth, note, Vec::new())
    }
}

/// A claim without its (valid) value: its truth cannot be established.
fn needs_value() -> (Option<bool>, String, Vec<String>) {
    (
        None,
        "the claim has no (valid) value".to_string(),
        Vec::new(),
    )
}

/// An exact replay's answer (no second solver).
fn replay(ok: bool, note: String) -> (Option<bool>, String, Vec<String>) {
    (Some(ok), note, Vec::new())
}

/// A claim whose recorded detail is not what the replay finds.
fn detail_differs(c: &ClaimOut, found: &Option<String>) -> bool {
    c.detail.is_some() && c.detail != *found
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
) -> (Option<bool>, String, Vec<String>) {
    let id = c.claim.as_str();
    match id {
        "plan-in-bounds" => {
            let bad = dynamics::input_violation(&p.leader_set, plan)
                .map(|b| format!("the leader plan leaves U_L {b}"));
            if detail_differs(c, &bad) {
                return (
                    None,
                    format!(
                        "the recorded amount is not the plan's: {}",
                        bad.unwrap_or_else(|| "it lies in U_L".into())
                    ),
                    Vec::new(),
                );
            }
            replay(
                bad.is_none(),
                bad.unwrap_or_else(|| "replayed: the plan lies in U_L".into()),
            )
        }
        "fallback-admissible" => match fallback_traj {
            Some(t) => {
                let bad = dynamics::state_violation(p, t)
                    .map(|b| format!("the fallback play leaves X {b}"));
                if detail_differs(c, &bad) {
                    return (
                        None,
                        format!(
                            "the recorded amount is not the fallback play's: {}",
                            bad.unwrap_or_else(|| "it stays in X".into())
                        ),
                        Vec::new(),
                    );
                }
                replay(
                    bad.is_none(),
                    bad.unwrap_or_else(|| "replayed: the fallback play stays in X".into()),
                )
            }
            None => (
                None,
                "the fallback play cannot be simulated".into(),
                Vec::new(),
            ),
        },
        "successful-response-exists" => match witness {
            Some(w) => match admissible(p, plan, w) {
                Ok(t) if sat(&p.follower.core, &t) => replay(
                    true,
                    "replayed: the witness is admissible, the follower spec holds".into(),
                ),
                Ok(_) => (
                    None,
                    "the witness does not satisfy the follower spec".into(),
                    Vec::new(),
                ),
                Err(e) => (
                    None,
                    format!("the witness is not admissible: {e}"),
                    Vec::new(),
                ),
            },
            None => (None, "no witness in the certificate".into(), Vec::new()),
        },
        "no-successful-response-breaks-leader" | "no-admissible-response-breaks-leader" => {
            match cx {
                Some(s) => match admissible(p, plan, s) {
                    Ok(t) => {
                        let succ = id == "no-admissible-response-breaks-leader"
                            || sat(&p.follower.core, &t);
                        let breaks = !sat(&p.leader.core, &t);
                        let note = format!(
                            "replayed the counterexample: follower spec {}, leader spec {}",
                            if succ { "holds" } else { "fails" },
                            if breaks { "fails" } else { "holds" }
                        );
                        let amount_ok = match (&value, rho(&p.leader.core, &t)) {
                            (None, _) => true,
                            (Some(v), Some(r)) => *v == r,
                            (Some(_), None) => false,
                        };
                        if succ && breaks && amount_ok {
                            // the counterexample refutes the condition
                            replay(false, note)
                        } else if !amount_ok {
                            (None, format!("{note}; the recorded leader robustness is not the counterexample's"), Vec::new())
                        } else {
                            (None, note, Vec::new())
                        }
                    }
                    Err(e) => (
                        None,
                        format!("the counterexample is not admissible: {e}"),
                        Vec::new(),
                    ),
                },
                None => (
                    None,
                    "no counterexample in the certificate".into(),
                    Vec::new(),
                ),
            }
        }
        "worst-response-robustness" | "worst-admissible-response-robustness" => {
            replay_worst(p, id, value, plan, worst)
        }
        "fallback-satisfies-leader" => replay_fallback_leader(p, value, fallback_traj),
        "follower-closest-response-robustness" => {
            let Some(val) = value else {
                return needs_value();
            };
            let Some(s) = c.follower.as_deref().and_then(crate::certificate::seq_in) else {
                return (
                    None,
                    "the claim names no follower sequence".into(),
                    Vec::new(),
                );
            };
            match admissible(p, plan, &s) {
                Ok(t) => {
                    let r = rho(&p.follower.core, &t);
                    replay(
                        r.as_ref() == Some(&val),
                        format!(
                            "replayed: admissible, follower robustness {}",
                            r.map_or("undefined".into(), |r| format_rational(&r))
                        ),
                    )
                }
                Err(e) => (
                    None,
                    format!("the follower sequence is not admissible: {e}"),
                    Vec::new(),
                ),
            }
        }
        other => (None, format!("unknown claim `{other}`"), Vec::new()),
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
) -> (Option<bool>, String, Vec<String>) {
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

/// The fallback play against the leader's spec: its truth, and its robustness, which
/// must be the claimed value whether the spec holds or fails.
fn replay_fallback_leader(
    p: &Problem,
    value: Option<Rat>,
    fallback_traj: &Option<dynamics::Trajectory>,
) -> (Option<bool>, String, Vec<String>) {
    let Some(t) = fallback_traj else {
        return (
            None,
            "the fallback play cannot be simulated".into(),
            Vec::new(),
        );
    };
    let s = sat(&p.leader.core, t);
    let r = rho(&p.leader.core, t);
    let note = format!(
        "replayed: leader spec {}, robustness {}",
        if s { "holds" } else { "fails" },
        r.as_ref().map_or("undefined".into(), format_rational)
    );
    match value {
        // certificates from before the value was recorded for a failure
        None if !s => replay(false, note),
        None => needs_value(),
        Some(v) if r.as_ref() == Some(&v) => replay(s, note),
        Some(_) => (None, format!("{note}, not the recorded value"), Vec::new()),
    }
}

/// A `z3-unsat` claim about the plan's responses (or that no plan exists), re-derived:
/// whether its query is UNSAT.
fn unsat_claim(
    v: &mut Verifier,
    c: &ClaimOut,
    value: Option<Rat>,
    candidates: &[Sequence],
) -> (bool, String, Vec<String>) {
    let id = c.claim.as_str();
    let with = |value: Option<Rat>, q: fn(Rat) -> Query, v: &mut Verifier| match value {
        Some(val) => v.unsat(q(val)),
        None => (false, "the claim has no (valid) value".into(), Vec::new()),
    };
    match id {
        "no-successful-response-breaks-leader" => v.unsat(Query::SuccessfulBreaks),
        "successful-response-exists" => v.unsat(Query::Successful),
        "no-admissible-response-breaks-leader" => v.unsat(Query::AdmissibleBreaks),
        "successful-robustness-at-least" => with(value, Query::SuccessfulBelow, v),
        "successful-robustness-above" => with(value, Query::SuccessfulAtMost, v),
        "admissible-robustness-at-least" => with(value, Query::AdmissibleBelow, v),
        "admissible-robustness-above" => with(value, Query::AdmissibleAtMost, v),
        "follower-robustness-at-most" => with(value, Query::FollowerAbove, v),
        "no-cooperative-plan" | "no-antagonistic-plan" | "no-adversarial-plan" => {
            let kind = id
                .trim_start_matches("no-")
                .trim_end_matches("-plan")
                .to_string();
            v.no_plan(&kind, candidates)
        }
        other => (false, format!("unknown claim `{other}`"), Vec::new()),
    }
}
