//! The re-check of a certificate as a whole: its parts, every claim, whether the claims
//! support its verdict, and its worst case.

use num_traits::Signed;

use super::claim::{check_claim, normalized_claims};
use super::no_plan::verify_no_plan;
use super::{smt2_dir, ClaimCheck, Verification, Verifier, VerifyOptions};
use crate::certificate::{rat_in, recorded, seq_in, CertVerdict, Certificate, FORMAT};
use crate::dynamics::{self, Sequence};
use crate::game::FollowerModel;
use crate::game::{cost, effort};
use crate::problem::Problem;
use crate::rational::{format_rational, Rat};

/// The certificate's parts and every claim it makes, re-checked (the bound proofs apart:
/// [`super::verify`] adds those).
pub(super) fn verify_claims(p: &Problem, cert: &Certificate, opts: &VerifyOptions) -> Verification {
    let mut problems = Vec::new();
    let mut claims = Vec::new();
    if cert.format != FORMAT {
        problems.push(format!(
            "unknown format `{}` (expected `{FORMAT}`)",
            cert.format
        ));
    }
    if cert.problem.sha256 != p.source.sha256 {
        problems.push(format!(
            "the problem file's SHA-256 is {}, the certificate was made for {}",
            p.source.sha256, cert.problem.sha256
        ));
    }
    let plan = match cert.leader_plan.as_deref().map(seq_in) {
        Some(Some(s)) if dynamics::check_shape(p, &s, "leader", &p.leader_inputs).is_ok() => {
            Some(s)
        }
        Some(_) => {
            problems.push("the leader plan is malformed (shape or numbers)".into());
            None
        }
        None => None,
    };
    if cert.fallback_admissibility != p.fallback_admissibility {
        problems.push(format!(
            "the certificate was made under fallback_admissibility = \"{}\", the problem says \"{}\"",
            cert.fallback_admissibility.as_str(),
            p.fallback_admissibility.as_str()
        ));
    }
    let fallback_ok = seq_in(&cert.fallback).is_some_and(|f| f == p.fallback);
    if !fallback_ok {
        problems.push("the certificate's fallback is not the problem's".into());
    }
    let candidates: Vec<Sequence> = cert
        .counterexamples
        .iter()
        .filter_map(|c| seq_in(&c.follower))
        .collect();
    if candidates.len() != cert.counterexamples.len() {
        problems.push("a recorded counterexample has a malformed number".into());
    }
    structure(p, cert, &candidates, &mut problems);
    let dir = smt2_dir(opts);
    let Some(plan) = plan else {
        if !cert.plays.is_empty() {
            problems.push("the certificate writes out plays but has no leader plan".into());
        }
        match cert.verdict {
            CertVerdict::NoPlan => {
                verify_no_plan(p, cert, opts, dir, &candidates, &mut claims, &mut problems)
            }
            CertVerdict::Unknown => {}
            other => problems.push(format!("a `{other}` certificate needs a leader plan")),
        }
        return Verification {
            claims,
            problems,
            verdict: cert.verdict,
            unchecked: Vec::new(),
        };
    };
    let mut v = Verifier {
        p,
        plan: plan.clone(),
        opts,
        smt2_dir: dir,
        count: 0,
        proofs: &cert.proofs,
    };
    let seq = |s: &Option<Vec<Vec<String>>>| s.as_deref().and_then(seq_in);
    let witness = seq(&cert.follower_witness);
    let cx = seq(&cert.counterexample);
    let worst_resp = cert.worst_case.as_ref().and_then(|w| seq(&w.response));
    let fallback_traj = dynamics::simulate(p, &plan, &p.fallback).ok();
    check_plays(p, cert, &plan, &mut problems);

    for c in &cert.claims {
        let value = c.value.as_deref().and_then(rat_in);
        let (ok, note, confirmed) = check_claim(
            &mut v,
            c,
            value,
            &plan,
            &witness,
            &cx,
            &worst_resp,
            &fallback_traj,
            &candidates,
        );
        let agrees = ok == Some(c.holds);
        claims.push(ClaimCheck {
            claim: c.claim.clone(),
            ok: agrees,
            note,
            confirmed_by: confirmed,
        });
    }
    let supported = supports_verdict(cert, &witness, &cx);
    if !supported {
        problems.push(format!(
            "the claims do not support the verdict `{}`",
            cert.verdict
        ));
    }
    if cert.verdict.certifies()
        || (cert.verdict == CertVerdict::Refuted && cert.worst_case.is_some())
    {
        // a refuted plan's worst case (check's diagnosis) is backed like any other
        check_worst_case(p, cert, &plan, &mut problems);
    }
    Verification {
        claims,
        problems,
        verdict: cert.verdict,
        unchecked: Vec::new(),
    }
}

/// Each written-out play is the recorded follower sequence it names, and the exact states
/// the plan and that sequence give.
fn check_plays(p: &Problem, cert: &Certificate, plan: &Sequence, problems: &mut Vec<String>) {
    let mut seen = Vec::new();
    for play in &cert.plays {
        let name = play.play.as_str();
        if seen.contains(&play.play) {
            problems.push(format!("the play `{name}` is written twice"));
            continue;
        }
        seen.push(play.play);
        if recorded(cert, play.play) != Some(&play.follower) {
            problems.push(format!(
                "the play `{name}` is not the certificate's {name} follower sequence"
            ));
            continue;
        }
        let states = seq_in(&play.follower).and_then(|uf| dynamics::simulate(p, plan, &uf).ok());
        if states.is_none() || seq_in(&play.states) != states {
            problems.push(format!(
                "the play `{name}`'s states are not the plan's exact trajectory"
            ));
        }
    }
}

/// Whether the claims that hold (and fail) support the certificate's verdict, with the
/// witness or counterexample it needs. The fallback play must be admissible for every
/// verdict but a cooperative one under `fallback_admissibility = "when-played"`.
fn supports_verdict(cert: &Certificate, witness: &Option<Sequence>, cx: &Option<Sequence>) -> bool {
    let claims = normalized_claims(cert);
    let has = |id: &str| claims.iter().any(|c| c.claim == id && c.holds);
    let fails = |id: &str| claims.iter().any(|c| c.claim == id && !c.holds);
    let rational = cert.follower_model == FollowerModel::Rational;
    let always = cert.fallback_admissibility == crate::problem::FallbackAdmissibility::Always;
    match cert.verdict {
        CertVerdict::Cooperative => {
            rational
                && has("plan-in-bounds")
                && (has("fallback-admissible") || !always)
                && has("successful-response-exists")
                && witness.is_some()
                && has("no-successful-response-breaks-leader")
        }
        CertVerdict::Antagonistic => {
            rational
                && has("plan-in-bounds")
                && has("fallback-admissible")
                && fails("successful-response-exists")
                && has("fallback-satisfies-leader")
        }
        CertVerdict::Adversarial => {
            !rational
                && has("plan-in-bounds")
                && has("fallback-admissible")
                && has("no-admissible-response-breaks-leader")
        }
        CertVerdict::Refuted => {
            let played = fails("successful-response-exists");
            fails("plan-in-bounds")
                || (fails("fallback-admissible") && (always || !rational || played))
                || (rational && fails("no-successful-response-breaks-leader") && cx.is_some())
                || (!rational && fails("no-admissible-response-breaks-leader") && cx.is_some())
                || (rational && played && fails("fallback-satisfies-leader"))
        }
        CertVerdict::Unknown => true,
        // "no plan exists" beside a leader plan: never supported (a no-plan certificate
        // carries no plan, and is judged by verify_no_plan)
        CertVerdict::NoPlan => false,
    }
}

/// Consistency of the certificate's parts, whatever its claims: a known follower model;
/// a witness only in cooperative (or refuted) certificates, a counterexample only in
/// refuted ones; every recorded counterexample a follower sequence in `U_F`; an
/// antagonistic worst case is the fallback play's, attained.
fn structure(p: &Problem, cert: &Certificate, candidates: &[Sequence], problems: &mut Vec<String>) {
    use CertVerdict::{Cooperative, Refuted, Unknown};
    if !matches!(cert.verdict, Cooperative | Refuted | Unknown) && cert.follower_witness.is_some() {
        problems.push("only cooperative (or refuted) certificates carry a follower witness".into());
    }
    if !matches!(cert.verdict, Refuted | Unknown) && cert.counterexample.is_some() {
        problems.push("only refuted certificates carry a counterexample".into());
    }
    for s in candidates {
        let bad = dynamics::check_shape(p, s, "follower", &p.follower_inputs)
            .err()
            .map(|e| e.to_string())
            .or_else(|| dynamics::input_violation(&p.follower_set, s).map(|v| format!("{v}")));
        if let Some(why) = bad {
            problems.push(format!(
                "a recorded counterexample is not a follower sequence in U_F: {why}"
            ));
            break;
        }
    }
    let fallback_played = normalized_claims(cert)
        .iter()
        .any(|c| c.claim == "successful-response-exists" && !c.holds);
    let rational = cert.follower_model == FollowerModel::Rational;
    if cert.verdict == CertVerdict::Antagonistic
        || (cert.verdict == CertVerdict::Refuted && rational && fallback_played)
    {
        if let Some(w) = &cert.worst_case {
            let fallback = w.response.as_deref().and_then(seq_in);
            if !w.attained || fallback.as_ref() != Some(&p.fallback) || w.upper.is_some() {
                problems.push(
                    "an antagonistic worst case is the fallback play's: attained, with the fallback as its response"
                        .into(),
                );
            }
        }
    }
}

fn check_worst_case(p: &Problem, cert: &Certificate, plan: &Sequence, problems: &mut Vec<String>) {
    let Some(w) = &cert.worst_case else {
        problems.push("a certified plan needs its worst case".into());
        return;
    };
    let (Some(r), Some(c), Some(e)) = (
        rat_in(&w.leader_robustness),
        rat_in(&w.cost),
        rat_in(&w.effort),
    ) else {
        problems.push("the worst case has a malformed number".into());
        return;
    };
    if e != effort(p.cost.norm, plan) {
        problems.push(format!(
            "the effort is {}, not {}",
            format_rational(&effort(p.cost.norm, plan)),
            w.effort
        ));
    }
    if c != cost(p, plan, &r) {
        problems.push(format!(
            "the cost of robustness {} is {}, not {}",
            w.leader_robustness,
            format_rational(&cost(p, plan, &r)),
            w.cost
        ));
    }
    let claims = normalized_claims(cert);
    let value_claim = |ids: &[&str]| {
        claims.iter().any(|cl| {
            ids.contains(&cl.claim.as_str())
                && (cl.holds || cl.claim == "fallback-satisfies-leader")
                && cl.value.as_deref().and_then(rat_in) == Some(r.clone())
        })
    };
    // An unattained worst case must come with its bracket: a replayed best response
    // (the response claim's value) strictly above r and within 10⁻⁶·(1 + |r|) of it.
    let bracketed = |id: &str| {
        let Some(upper) = w.upper.as_deref().and_then(rat_in) else {
            return false;
        };
        let delta = Rat::new(1.into(), 1_000_000.into()) * (Rat::from_integer(1.into()) + r.abs());
        upper > r
            && upper < &r + delta
            && w.response.is_some()
            && claims.iter().any(|cl| {
                cl.claim == id
                    && cl.holds
                    && cl.value.as_deref().and_then(rat_in) == Some(upper.clone())
            })
    };
    let rational = cert.follower_model == FollowerModel::Rational;
    let played = claims
        .iter()
        .any(|c| c.claim == "successful-response-exists" && !c.holds);
    let over = match cert.verdict {
        CertVerdict::Refuted if rational && played => CertVerdict::Antagonistic,
        CertVerdict::Refuted if rational => CertVerdict::Cooperative,
        v => v,
    };
    let backed = match over {
        CertVerdict::Antagonistic => value_claim(&["fallback-satisfies-leader"]),
        CertVerdict::Cooperative => {
            value_claim(&["successful-robustness-at-least"])
                && if w.attained {
                    value_claim(&["worst-response-robustness"])
                } else {
                    value_claim(&["successful-robustness-above"])
                        && bracketed("worst-response-robustness")
                }
        }
        _ => {
            value_claim(&["admissible-robustness-at-least"])
                && if w.attained {
                    value_claim(&["worst-admissible-response-robustness"])
                } else {
                    value_claim(&["admissible-robustness-above"])
                        && bracketed("worst-admissible-response-robustness")
                }
        }
    };
    if !backed {
        problems.push(format!(
            "the worst-case robustness {} is not backed by matching claims",
            w.leader_robustness
        ));
    }
}
