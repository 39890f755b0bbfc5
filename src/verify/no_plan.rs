//! The re-check of a no-plan certificate: "no plan of this kind exists" re-derived from
//! the recorded candidates (or the kind's proof), or from the exists-forall formula.

use std::collections::HashMap;
use std::path::PathBuf;

use num_traits::Zero;
use z3::ast::Bool;

use super::play::{encode_play, leader_terms};
use super::{and, ClaimCheck, Enc, Verifier, VerifyOptions};
use crate::certificate::Certificate;
use crate::dynamics::{self, Sequence};
use crate::game::FollowerModel;
use crate::problem::Problem;
use crate::rational::Rat;

impl Verifier<'_> {
    /// Re-derives "no plan of this kind exists": the Boolean synthesis relaxation over
    /// the recorded candidates is infeasible (every candidate must lie in `U_F`).
    pub(super) fn no_plan(
        &mut self,
        kind: &str,
        candidates: &[Sequence],
    ) -> (bool, String, Vec<String>) {
        let p = self.p;
        if let Some(pr) = self
            .proofs
            .iter()
            .find(|pr| pr.kind.as_str() == kind && pr.claim == "no-plan")
        {
            // the relaxation of the kind's own facts (points, paths, …)
            let pr = pr.clone();
            let mut v = Verifier {
                p,
                plan: self.plan.clone(),
                opts: self.opts,
                smt2_dir: self.smt2_dir.clone(),
                count: self.count + 1000,
                proofs: &[],
            };
            return v.proof(&pr).0;
        }
        for c in candidates {
            if dynamics::check_shape(p, c, "follower", &p.follower_inputs).is_err()
                || dynamics::input_violation(&p.follower_set, c).is_some()
            {
                return (
                    false,
                    "a recorded candidate is not a follower sequence in U_F".into(),
                    Vec::new(),
                );
            }
        }
        self.count += 1;
        let tag = self.count.to_string();
        let mut facts = Vec::new();
        let leader = leader_terms(p, None, &tag, &mut facts);
        let fb = encode_play(p, &leader, Some(&p.fallback), &format!("{tag}f"));
        facts.extend(fb.facts.iter().cloned());
        if super::fallback_required(p, kind) {
            facts.push(fb.admissible.clone());
        }
        let lead = &p.leader.core;
        let fol = &p.follower.core;
        match kind {
            "cooperative" => {
                let w = encode_play(p, &leader, None, &format!("{tag}w"));
                let mut e = Enc {
                    states: &w.states,
                    memo: HashMap::new(),
                };
                facts.extend(w.facts.iter().cloned());
                facts.push(w.admissible.clone());
                facts.push(e.sat(fol, 0));
                facts.push(e.sat(lead, 0));
            }
            "antagonistic" => {
                let mut e = Enc {
                    states: &fb.states,
                    memo: HashMap::new(),
                };
                facts.push(e.sat(lead, 0));
            }
            "adversarial" => {
                let mut e = Enc {
                    states: &fb.states,
                    memo: HashMap::new(),
                };
                facts.push(e.sat(lead, 0));
            }
            other => return (false, format!("unknown plan kind `{other}`"), Vec::new()),
        }
        for (k, c) in candidates.iter().enumerate() {
            let play = encode_play(p, &leader, Some(c), &format!("{tag}c{k}"));
            let mut e = Enc {
                states: &play.states,
                memo: HashMap::new(),
            };
            facts.extend(play.facts.iter().cloned());
            let succeeds = Bool::and(&[play.admissible.clone(), e.sat(fol, 0)]);
            facts.push(match kind {
                "cooperative" => succeeds.implies(e.sat(lead, 0)),
                "antagonistic" => succeeds.not(),
                _ => play.admissible.implies(e.sat(lead, 0)),
            });
        }
        self.decide(&facts, &tag)
    }

    /// Re-derives "no plan of this kind exists" from the exists-forall formula, encoded
    /// here from scratch (state variables quantified with the follower's inputs) and
    /// decided by Z3's default solver (MBQI — a different procedure from the engine's).
    pub(super) fn no_plan_quantified(&mut self, kind: &str) -> (bool, String, Vec<String>) {
        self.quantified(kind, None)
    }

    /// Re-derives "no plan of this kind has a worst-case margin `≥ m`" (`> m` when
    /// strict) from the exists-forall formula, as [`Verifier::no_plan_quantified`].
    pub(super) fn margin_quantified(
        &mut self,
        kind: &str,
        m: &Rat,
        strict: bool,
    ) -> (bool, String, Vec<String>) {
        self.quantified(kind, Some((m.clone(), strict)))
    }

    fn quantified(
        &mut self,
        kind: &str,
        margin: Option<(Rat, bool)>,
    ) -> (bool, String, Vec<String>) {
        let p = self.p;
        self.count += 1;
        let tag = self.count.to_string();
        let mut facts = Vec::new();
        let leader = leader_terms(p, None, &tag, &mut facts);
        let fb = encode_play(p, &leader, Some(&p.fallback), &format!("{tag}f"));
        facts.extend(fb.facts.iter().cloned());
        if super::fallback_required(p, kind) {
            facts.push(fb.admissible.clone());
        }
        let lead = &p.leader.core;
        let fol = &p.follower.core;
        let inner = encode_play(p, &leader, None, &format!("{tag}q"));
        let mut e = Enc {
            states: &inner.states,
            memo: HashMap::new(),
        };
        let succ = Bool::and(&[inner.admissible.clone(), e.sat(fol, 0)]);
        // φL, and with a margin, ρ(φL) ≥ m (> m when strict)
        let ok = |e: &mut Enc| match &margin {
            None => e.sat(lead, 0),
            Some((m, strict)) => Bool::and(&[
                e.sat(lead, 0),
                e.go(lead, 0, if *strict { 2 } else { 1 }, m),
            ]),
        };
        let body = match kind {
            "cooperative" => {
                let w = encode_play(p, &leader, None, &format!("{tag}w"));
                let mut ew = Enc::new(&w.states);
                facts.extend(w.facts.iter().cloned());
                facts.push(w.admissible.clone());
                facts.push(ew.sat(fol, 0));
                facts.push(ok(&mut ew));
                succ.implies(ok(&mut e))
            }
            "antagonistic" => {
                let mut ef = Enc::new(&fb.states);
                facts.push(ok(&mut ef));
                succ.not()
            }
            "adversarial" => inner.admissible.implies(ok(&mut e)),
            other => return (false, format!("unknown plan kind `{other}`"), Vec::new()),
        };
        let bound: Vec<&dyn z3::ast::Ast> =
            inner.vars.iter().map(|r| r as &dyn z3::ast::Ast).collect();
        facts.push(z3::ast::forall_const(
            &bound,
            &[],
            &and(inner.facts.clone()).implies(&body),
        ));
        self.decide_logic(&facts, &tag, "LRA")
    }
}

pub(super) fn verify_no_plan(
    p: &Problem,
    cert: &Certificate,
    opts: &VerifyOptions,
    dir: PathBuf,
    candidates: &[Sequence],
    claims: &mut Vec<ClaimCheck>,
    problems: &mut Vec<String>,
) {
    let mut v = Verifier {
        p,
        plan: vec![vec![Rat::zero(); p.leader_inputs.len()]; p.horizon],
        opts,
        smt2_dir: dir,
        count: 0,
        proofs: &cert.proofs,
    };
    for c in &cert.claims {
        let quantified = c
            .claim
            .strip_prefix("no-")
            .and_then(|k| k.strip_suffix("-plan-quantified"));
        let is_no_plan =
            c.method == "z3-unsat" && c.claim.starts_with("no-") && c.claim.ends_with("-plan");
        let (ok, note, confirmed) =
            if let (Some(kind), "z3-unsat") = (quantified, c.method.as_str()) {
                v.no_plan_quantified(kind)
            } else if is_no_plan {
                let kind = c
                    .claim
                    .trim_start_matches("no-")
                    .trim_end_matches("-plan")
                    .to_string();
                v.no_plan(&kind, candidates)
            } else {
                (
                    !c.holds,
                    format!(
                        "claim `{}` does not belong in a no-plan certificate",
                        c.claim
                    ),
                    Vec::new(),
                )
            };
        claims.push(ClaimCheck {
            claim: c.claim.clone(),
            ok: ok == c.holds,
            note,
            confirmed_by: confirmed,
        });
    }
    let kinds: Vec<&str> = cert
        .claims
        .iter()
        .filter(|c| c.holds)
        .map(|c| c.claim.trim_end_matches("-quantified"))
        .collect();
    let need: &[&str] = match (cert.follower_model, cert.solution.as_deref()) {
        (FollowerModel::Adversarial, _) => &["no-adversarial-plan"],
        (_, Some("cooperative") | Some("plain")) => &["no-cooperative-plan"],
        (_, Some("antagonistic")) => &["no-antagonistic-plan"],
        _ => &["no-cooperative-plan", "no-antagonistic-plan"],
    };
    if !need.iter().all(|k| kinds.iter().any(|c| c == k)) {
        problems.push(format!(
            "a no-plan certificate needs the claims {}",
            need.join(" and ")
        ));
    }
    if cert.worst_case.is_some() {
        problems.push("a no-plan certificate has no worst case".into());
    }
}
