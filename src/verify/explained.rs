//! The `explanation` section re-checked (docs/DECISIONS.md "Why there is no plan"): every
//! modified problem rebuilt from the problem and its certificate verified against it;
//! the answers it proves set against what the explanation says of them (the conflict
//! has no plan, each drop gives a plan, every smaller set is covered, each window is
//! inside its own and still conflicts); the defeating sequences found in the conflict's
//! proof; the follower's task replayed or its infeasibility re-derived UNSAT; a
//! refutation's conjuncts replayed on the counterexample.

use std::collections::{BTreeMap, HashMap};

use num_traits::Zero;
use z3::ast::Bool;

use super::play::{encode_play, leader_terms};
use super::{ClaimCheck, Enc, Verification, Verifier, VerifyOptions};
use crate::certificate::{self, CertVerdict, Certificate, ExplanationOut, SubOut, WindowAt};
use crate::certificate::{answer_of, conjuncts_on, follower_succeeds, subsets, Answer};
use crate::problem::{Problem, Window};
use crate::rational::Rat;
use crate::stl::{Core, Interval};

type Key = (Vec<usize>, Option<WindowAt>);

/// Re-checks `ex`, the explanation of `cert`, pushing its claims (`explanation:…`) and
/// problems onto `v`.
pub(super) fn check(
    p: &Problem,
    cert: &Certificate,
    ex: &ExplanationOut,
    opts: &VerifyOptions,
    v: &mut Verification,
) {
    let conjuncts = p.leader_conjuncts();
    let n = conjuncts.len();
    let texts: Vec<&String> = conjuncts.iter().map(|(t, _)| t).collect();
    if ex.conjuncts.iter().collect::<Vec<_>>() != texts {
        v.problems.push(
            "explanation: its conjuncts are not the leader spec's top-level conjuncts".into(),
        );
        return;
    }
    if !ex.under_counterexample.is_empty() {
        let again = match (&cert.leader_plan, &cert.counterexample) {
            (Some(l), Some(c)) => certificate::seq_in(l)
                .zip(certificate::seq_in(c))
                .and_then(|(l, c)| conjuncts_on(p, &l, &c)),
            _ => None,
        };
        let ok = cert.verdict == CertVerdict::Refuted
            && again.as_ref() == Some(&ex.under_counterexample);
        v.claims.push(ClaimCheck {
            claim: "explanation:under-counterexample".into(),
            ok,
            note: if ok {
                "replayed: each conjunct's robustness and truth on the counterexample's play".into()
            } else {
                "the conjuncts' robustness or truth differ from the counterexample's play (or there is none)".into()
            },
            confirmed_by: Vec::new(),
        });
    }
    if let Some(c) = &ex.conflict {
        if cert.verdict != CertVerdict::NoPlan {
            v.problems
                .push("explanation: only a no-plan certificate carries a conflict".into());
        }
        // every modified problem, verified once
        let mut subs: Vec<&SubOut> = vec![&c.conflict];
        subs.extend(&c.drops);
        subs.extend(&c.smaller);
        for w in &c.windows {
            subs.push(&w.conflict);
            subs.extend(&w.looser);
        }
        let mut answers: BTreeMap<Key, Answer> = BTreeMap::new();
        let mut seen: BTreeMap<Key, &SubOut> = BTreeMap::new();
        for s in subs {
            let key = (s.conjuncts.clone(), s.window);
            if let Some(prev) = seen.get(&key) {
                if *prev != s {
                    v.problems.push(format!(
                        "explanation: two different certificates for the conjuncts {}",
                        set_text(&s.conjuncts)
                    ));
                }
                continue;
            }
            seen.insert(key.clone(), s);
            let a = sub(p, &conjuncts, cert, s, opts, v);
            answers.insert(key, a);
        }
        let ans = |k: &[usize], w: Option<WindowAt>| {
            answers
                .get(&(k.to_vec(), w))
                .copied()
                .unwrap_or(Answer::Undecided)
        };
        let m = &c.conflict.conjuncts;
        let claim = |v: &mut Verification, name: &str, ok: bool, note: &str| {
            v.claims.push(ClaimCheck {
                claim: format!("explanation:{name}"),
                ok,
                note: note.into(),
                confirmed_by: Vec::new(),
            })
        };
        claim(
            v,
            "conflict-has-no-plan",
            c.conflict.window.is_none() && ans(m, None) == Answer::NoPlan,
            "its certificate, verified against the leader spec cut down to the conflict, proves no plan",
        );
        // each drop: the conflict less one conjunct (and perhaps more), one per conjunct
        let mut dropped: Vec<usize> = Vec::new();
        let mut all_plans = true;
        for d in &c.drops {
            let missing: Vec<usize> = m
                .iter()
                .copied()
                .filter(|k| !d.conjuncts.contains(k))
                .collect();
            if missing.len() != 1 || d.window.is_some() {
                v.problems.push(format!(
                    "explanation: the drop {} does not leave out exactly one conjunct of the conflict",
                    set_text(&d.conjuncts)
                ));
                continue;
            }
            dropped.push(missing[0]);
            all_plans &= ans(&d.conjuncts, None) == Answer::Plan;
        }
        dropped.sort_unstable();
        dropped.dedup();
        let mut sorted_m = m.clone();
        sorted_m.sort_unstable();
        if dropped != sorted_m || c.drops.len() != m.len() {
            v.problems
                .push("explanation: the drops are not one per conjunct of the conflict".into());
        }
        match c.size.as_str() {
            "minimal" => claim(
                v,
                "conflict-minimal",
                all_plans,
                "dropping any one conjunct of the conflict gives a certified plan",
            ),
            "minimum" => {
                let plans: Vec<&Vec<usize>> = c
                    .drops
                    .iter()
                    .chain(&c.smaller)
                    .filter(|s| s.window.is_none() && ans(&s.conjuncts, None) == Answer::Plan)
                    .map(|s| &s.conjuncts)
                    .collect();
                let covered = m.is_empty()
                    || subsets(n, m.len() - 1)
                        .iter()
                        .all(|s| plans.iter().any(|t| s.iter().all(|k| t.contains(k))));
                claim(
                    v,
                    "conflict-minimum",
                    all_plans && covered,
                    "every set of conjuncts one smaller than the conflict lies inside one with a certified plan",
                );
            }
            "not-shown-minimal" => {}
            other => v
                .problems
                .push(format!("explanation: unknown conflict size `{other}`")),
        }
        for w in &c.windows {
            let Some(at) = w.conflict.window else {
                v.problems
                    .push("explanation: a window's conflict has no window".into());
                continue;
            };
            let own = match conjuncts.get(at.conjunct) {
                Some((_, Core::Always(iv, _))) => Some(*iv),
                _ => None,
            };
            let inside = own.is_some_and(|iv| iv.a <= at.a && at.a <= at.b && at.b <= iv.b);
            let ok = inside
                && w.conflict.conjuncts == *m
                && m.contains(&at.conjunct)
                && ans(m, Some(at)) == Answer::NoPlan;
            claim(
                v,
                &format!("window-conflicts:{}:[{},{}]", at.conjunct, at.a, at.b),
                ok,
                "the conflict with this G window (inside its own) has no plan: verified",
            );
            if w.tight {
                let shorter = |a: usize, b: usize| WindowAt {
                    conjunct: at.conjunct,
                    a,
                    b,
                };
                let ok = at.a == at.b
                    || (ans(m, Some(shorter(at.a, at.b - 1))) == Answer::Plan
                        && ans(m, Some(shorter(at.a + 1, at.b))) == Answer::Plan
                        && w.looser.iter().all(|l| l.conjuncts == *m));
                claim(
                    v,
                    &format!("window-tight:{}:[{},{}]", at.conjunct, at.a, at.b),
                    ok,
                    "the window one step shorter at either end gives a certified plan",
                );
            }
        }
        let cxs: Vec<&Vec<Vec<String>>> = c
            .conflict
            .certificate
            .counterexamples
            .iter()
            .map(|x| &x.follower)
            .collect();
        // the list is the proof's counterexamples, each once: none left out (an empty or
        // short list would read "none was needed"), none added, none twice
        let listed: Vec<&Vec<Vec<String>>> = c.defeated_by.iter().collect();
        let once = listed
            .iter()
            .enumerate()
            .all(|(i, d)| !listed[..i].contains(d));
        let ok = once
            && listed.iter().all(|d| cxs.contains(d))
            && cxs.iter().all(|x| listed.contains(x));
        claim(
            v,
            "defeated-by",
            ok,
            "the defeating follower sequences are the counterexamples of the conflict's proof, each once",
        );
    }
    if let Some(t) = &ex.follower_task {
        let (ok, note) = match t.answer.as_str() {
            "feasible" => {
                let seqs = t
                    .leader
                    .as_deref()
                    .and_then(certificate::seq_in)
                    .zip(t.follower.as_deref().and_then(certificate::seq_in));
                match seqs {
                    Some((l, f)) if follower_succeeds(p, &l, &f) => (
                        true,
                        "replayed: the follower succeeds on this leader sequence".to_string(),
                    ),
                    _ => (
                        false,
                        "the recorded sequences do not make the follower succeed".to_string(),
                    ),
                }
            }
            "infeasible" => {
                let mut ver = Verifier {
                    p,
                    plan: vec![vec![Rat::zero(); p.leader_inputs.len()]; p.horizon],
                    opts,
                    smt2_dir: super::smt2_dir(opts),
                    count: 20_000,
                    proofs: &[],
                };
                let (holds, note, confirmed) = ver.follower_never_succeeds();
                v.claims.push(ClaimCheck {
                    claim: "explanation:follower-task-infeasible".into(),
                    ok: holds,
                    note,
                    confirmed_by: confirmed,
                });
                return;
            }
            "unknown" => return,
            other => (false, format!("unknown answer `{other}`")),
        };
        v.claims.push(ClaimCheck {
            claim: "explanation:follower-task-feasible".into(),
            ok,
            note,
            confirmed_by: Vec::new(),
        });
    }
}

/// Verifies one modified problem's certificate against the problem rebuilt here; its
/// claims go onto `v` as `explanation:[conjuncts]:claim`. Returns what it proves
/// (undecided when rejected).
fn sub(
    p: &Problem,
    conjuncts: &[(String, Core)],
    cert: &Certificate,
    s: &SubOut,
    opts: &VerifyOptions,
    v: &mut Verification,
) -> Answer {
    let n = conjuncts.len();
    let mut sorted = s.conjuncts.clone();
    sorted.sort_unstable();
    sorted.dedup();
    let window_ok = s.window.is_none_or(|w| {
        s.conjuncts.contains(&w.conjunct)
            && matches!(conjuncts.get(w.conjunct), Some((_, Core::Always(iv, _)))
                if iv.a <= w.a && w.a <= w.b && w.b <= iv.b)
    });
    let label = match s.window {
        Some(w) => format!(
            "{}:G{}[{},{}]",
            set_text(&s.conjuncts),
            w.conjunct,
            w.a,
            w.b
        ),
        None => set_text(&s.conjuncts),
    };
    if sorted.len() != s.conjuncts.len() || sorted.iter().any(|&k| k >= n) || !window_ok {
        v.problems.push(format!(
            "explanation: {label} is not a set of the leader spec's conjuncts (with a window inside a G's own)"
        ));
        return Answer::Undecided;
    }
    if s.certificate.solution != cert.solution
        || s.certificate.follower_model != cert.follower_model
    {
        v.problems.push(format!(
            "explanation: {label}: its certificate is about other kinds of plan than the no-plan verdict"
        ));
        return Answer::Undecided;
    }
    let q = p.with_leader_conjuncts(
        &s.conjuncts,
        s.window.map(|w| Window {
            conjunct: w.conjunct,
            interval: Interval { a: w.a, b: w.b },
        }),
    );
    let inner = super::verify(&q, &s.certificate, opts);
    let accepted = v.absorb(
        inner,
        &format!("explanation:{label}:"),
        &format!("explanation: {label}: "),
    );
    if accepted {
        answer_of(&s.certificate)
    } else {
        Answer::Undecided
    }
}

/// A set of conjuncts as `[0, 2]`.
fn set_text(k: &[usize]) -> String {
    let items: Vec<String> = k.iter().map(usize::to_string).collect();
    format!("[{}]", items.join(", "))
}

impl Verifier<'_> {
    /// Re-derives "no leader sequence in U_L and follower sequence in U_F give an
    /// admissible play meeting the follower spec": UNSAT, the verifier's encoding.
    fn follower_never_succeeds(&mut self) -> (bool, String, Vec<String>) {
        let p = self.p;
        self.count += 1;
        let tag = self.count.to_string();
        let mut facts = Vec::new();
        let leader = leader_terms(p, None, &tag, &mut facts);
        let w = encode_play(p, &leader, None, &format!("{tag}w"));
        let mut e = Enc {
            states: &w.states,
            memo: HashMap::new(),
        };
        facts.extend(w.facts.iter().cloned());
        facts.push(w.admissible.clone());
        facts.push(e.sat(&p.follower.core, 0));
        let facts: Vec<Bool> = facts;
        self.decide(&facts, &tag)
    }
}
