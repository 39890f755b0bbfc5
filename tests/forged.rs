//! Forged certificates (issue #8, item 6): hundreds of mutations generated systematically
//! from a few real certificates — every rational nudged and its sign flipped, numbers made
//! malformed, counterexamples and witnesses swapped, verdicts changed, claims removed,
//! flipped, re-labelled and duplicated, the problem edited (with and without a recomputed
//! SHA-256), fields removed, duplicated and added. The library's `verify` must reject
//! every one that is a forgery, and never panic; a sample also goes through the binary
//! (exit 1 rejected, 2 unreadable, never 0).
//!
//! A mutation can leave a certificate *true* (a witness nudged inside the success set, a
//! refutation whose other claims are dropped): such mutations are classified as neutral
//! by an exact replay here, counted, and must then be accepted — they are not forgeries.

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};

use serde_json::Value;

use common::{code, run, stderr, stdout, tmp, write};
use stackstl::cegis::Kind;
use stackstl::certificate::Certificate;
use stackstl::dynamics::{self, Sequence};
use stackstl::game::{CheckOptions, Checker, FollowerModel};
use stackstl::problem::Problem;
use stackstl::qe::{Qe, Stop};
use stackstl::rational::{format_rational, parse_rational, Rat};
use stackstl::stl;
use stackstl::verify::{self, VerifyOptions};

/// A real certificate and its problem.
struct Base {
    name: &'static str,
    problem_text: String,
    cert: Value,
}

impl Base {
    fn problem(&self) -> Problem {
        Problem::from_toml(self.name, &self.problem_text).expect("the base problem loads")
    }
}

fn cli_json(args: &[&str]) -> Value {
    let o = run(args);
    assert!(
        matches!(code(&o), 0 | 1),
        "{args:?}: {}{}",
        stdout(&o),
        stderr(&o)
    );
    serde_json::from_str(&stdout(&o)).expect("a JSON certificate")
}

/// x[1] = u + w, w ∈ [0, 1]: the leader wants x ≤ 2, the follower x < 2 (unattained infimum).
const INFIMUM: &str = r#"name = "infimum"
horizon = 1
[system]
state = ["x"]
leader_inputs = ["u"]
follower_inputs = ["w"]
A = [[1]]
B_leader = [[1]]
B_follower = [[1]]
initial = [0]
[bounds]
state = { x = [-5, 5] }
leader = { u = [-1, 1] }
follower = { w = [0, 1] }
[leader]
spec = "F[1,1] x <= 2"
[follower]
spec = "F[1,1] x < 2"
"#;

fn bases() -> Vec<Base> {
    let dir = tmp();
    let file = |p: &str| std::fs::read_to_string(p).unwrap();
    let mut out = Vec::new();
    let synth = |p: &'static str, extra: &[&str]| {
        let mut args = vec!["synth", p, "--json", "-q"];
        args.extend_from_slice(extra);
        cli_json(&args)
    };
    out.push(Base {
        name: "problems/small/chase_2d.toml",
        problem_text: file("problems/small/chase_2d.toml"),
        cert: synth("problems/small/chase_2d.toml", &[]),
    });
    out.push(Base {
        name: "problems/small/antagonistic_1d.toml",
        problem_text: file("problems/small/antagonistic_1d.toml"),
        cert: synth("problems/small/antagonistic_1d.toml", &[]),
    });
    out.push(Base {
        name: "problems/small/no_plan_1d.toml",
        problem_text: file("problems/small/no_plan_1d.toml"),
        cert: synth("problems/small/no_plan_1d.toml", &[]),
    });
    out.push(Base {
        name: "problems/small/no_plan_1d.toml",
        problem_text: file("problems/small/no_plan_1d.toml"),
        cert: synth("problems/small/no_plan_1d.toml", &["--engine", "qe"]),
    });
    out.push(Base {
        name: "problems/small/chase_2d.toml",
        problem_text: file("problems/small/chase_2d.toml"),
        cert: synth(
            "problems/small/chase_2d.toml",
            &["--follower", "adversarial"],
        ),
    });
    out.push(Base {
        name: "problems/tiny/reach_1d.toml",
        problem_text: file("problems/tiny/reach_1d.toml"),
        cert: synth(
            "problems/tiny/reach_1d.toml",
            &["--follower", "adversarial"],
        ),
    });
    out.push(Base {
        name: "problems/tiny/two_agents_2d.toml",
        problem_text: file("problems/tiny/two_agents_2d.toml"),
        cert: synth(
            "problems/tiny/two_agents_2d.toml",
            &["--solution", "cooperative"],
        ),
    });
    let plan = write(dir.path(), "zero.json", r#"{"leader": [[0], [0]]}"#);
    out.push(Base {
        name: "problems/small/chase_2d.toml",
        problem_text: file("problems/small/chase_2d.toml"),
        cert: cli_json(&["check", "problems/small/chase_2d.toml", &plan, "--json"]),
    });
    let inf = write(dir.path(), "infimum.toml", INFIMUM);
    let plan1 = write(dir.path(), "one.json", r#"{"leader": [[1]]}"#);
    let mut cert = cli_json(&["check", &inf, &plan1, "--json"]);
    cert["problem"]["path"] = Value::from("infimum.toml");
    out.push(Base {
        name: "infimum.toml",
        problem_text: INFIMUM.to_string(),
        cert,
    });
    out
}

/// One mutated certificate (as text: some mutations are textual).
struct Mutant {
    base: usize,
    label: String,
    text: String,
    /// A different problem text to verify against (the problem edited).
    problem: Option<String>,
}

fn rat(v: &Value) -> Option<Rat> {
    v.as_str().and_then(|s| parse_rational(s).ok())
}

fn set_rat(v: &mut Value, r: &Rat) {
    *v = Value::from(format_rational(r));
}

/// Every path (JSON pointer) to a rational string in the meaningful parts of a certificate.
fn rational_paths(c: &Value) -> Vec<String> {
    fn walk(v: &Value, at: String, out: &mut Vec<String>) {
        match v {
            Value::String(_) if rat(v).is_some() => out.push(at),
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, format!("{at}/{i}"), out);
                }
            }
            Value::Object(m) => {
                for (k, x) in m {
                    walk(x, format!("{at}/{k}"), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for key in [
        "leader_plan",
        "follower_witness",
        "fallback",
        "counterexample",
        "worst_case",
    ] {
        walk(&c[key], format!("/{key}"), &mut out);
    }
    if let Some(cl) = c["claims"].as_array() {
        for (i, x) in cl.iter().enumerate() {
            walk(&x["value"], format!("/claims/{i}/value"), &mut out);
        }
    }
    out
}

fn mutants(bases: &[Base]) -> Vec<Mutant> {
    let mut out = Vec::new();
    for (b, base) in bases.iter().enumerate() {
        let c = &base.cert;
        let mut push = |label: String, v: Value| {
            out.push(Mutant {
                base: b,
                label,
                text: serde_json::to_string_pretty(&v).unwrap(),
                problem: None,
            })
        };
        // 1. every rational: nudged both ways, sign flipped, doubled, made malformed
        for path in rational_paths(c) {
            let x = rat(c.pointer(&path).unwrap()).unwrap();
            let eps = Rat::new(1.into(), 1000.into());
            let tiny = Rat::new(1.into(), 1_000_000_000_000i64.into());
            let mut edits: Vec<(String, Rat)> = vec![
                ("+1/1000".into(), &x + &eps),
                ("-1/1000".into(), &x - &eps),
                ("+1e-12".into(), &x + &tiny),
            ];
            if x != Rat::from_integer(0.into()) {
                edits.push(("sign flipped".into(), -x.clone()));
                edits.push(("doubled".into(), &x * Rat::from_integer(2.into())));
            } else {
                edits.push(("0 -> 1".into(), Rat::from_integer(1.into())));
            }
            for (what, r) in edits {
                let mut m = c.clone();
                set_rat(m.pointer_mut(&path).unwrap(), &r);
                push(format!("{path} {what}"), m);
            }
            for bad in ["1/0", "abc", "", "0x10", "1e99999", "NaN"] {
                let mut m = c.clone();
                *m.pointer_mut(&path).unwrap() = Value::from(bad);
                push(format!("{path} = {bad:?}"), m);
            }
            let mut m = c.clone();
            *m.pointer_mut(&path).unwrap() = serde_json::json!(1.5);
            push(format!("{path} = a JSON number"), m);
        }
        // 2. the verdict and the follower model changed
        for v in [
            "cooperative",
            "antagonistic",
            "adversarial",
            "refuted",
            "no-plan",
            "unknown",
            "bogus",
            "",
            "Cooperative",
        ] {
            if c["verdict"] != v {
                let mut m = c.clone();
                m["verdict"] = Value::from(v);
                push(format!("verdict -> {v:?}"), m);
            }
        }
        for f in ["rational", "adversarial", "bogus"] {
            if c["follower_model"] != f {
                let mut m = c.clone();
                m["follower_model"] = Value::from(f);
                push(format!("follower_model -> {f}"), m);
            }
        }
        let mut m = c.clone();
        m["format"] = Value::from("stackstl-certificate/2");
        push("format changed".into(), m);
        // 3. claims: removed, flipped, re-labelled, renamed, duplicated with a change
        let claims = c["claims"].as_array().cloned().unwrap_or_default();
        for (i, cl) in claims.iter().enumerate() {
            let id = cl["claim"].as_str().unwrap_or("").to_string();
            let mut m = c.clone();
            m["claims"].as_array_mut().unwrap().remove(i);
            push(format!("claim {id} removed"), m);
            let mut m = c.clone();
            m["claims"][i]["holds"] = Value::Bool(!cl["holds"].as_bool().unwrap());
            push(format!("claim {id} holds flipped"), m);
            for method in ["exact-replay", "z3-unsat", "cvc5-unsat", "trusted"] {
                if cl["method"] != method {
                    let mut m = c.clone();
                    m["claims"][i]["method"] = Value::from(method);
                    push(format!("claim {id} method -> {method}"), m);
                }
            }
            let mut m = c.clone();
            m["claims"][i]["claim"] = Value::from(format!("{id}-v2"));
            push(format!("claim {id} renamed"), m);
            if cl["value"].is_string() {
                let mut m = c.clone();
                m["claims"][i]["value"] = Value::Null;
                push(format!("claim {id} value removed"), m);
            }
            let mut dup = cl.clone();
            dup["holds"] = Value::Bool(!cl["holds"].as_bool().unwrap());
            let mut m = c.clone();
            m["claims"].as_array_mut().unwrap().push(dup);
            push(format!("claim {id} duplicated, flipped"), m);
        }
        let mut m = c.clone();
        m["claims"] = Value::Array(Vec::new());
        push("all claims removed".into(), m);
        // 4. sequences swapped: witness, counterexample and worst response exchanged,
        //    reversed, one row dropped or added, a value moved out of U_F
        let seqs: Vec<(&str, Value)> = vec![
            ("fallback", c["fallback"].clone()),
            ("witness", c["follower_witness"].clone()),
            ("counterexample", c["counterexample"].clone()),
            ("worst response", c["worst_case"]["response"].clone()),
        ];
        for target in [
            "/follower_witness",
            "/counterexample",
            "/worst_case/response",
        ] {
            let Some(cur) = c.pointer(target) else {
                continue;
            };
            if cur.is_null() {
                // a sequence added where there is none
                for (name, s) in &seqs {
                    if !s.is_null() {
                        let mut m = c.clone();
                        *m.pointer_mut(target).unwrap() = s.clone();
                        push(format!("{target} := {name} (was null)"), m);
                    }
                }
                continue;
            }
            for (name, s) in &seqs {
                if s != cur {
                    let mut m = c.clone();
                    *m.pointer_mut(target).unwrap() = s.clone();
                    push(format!("{target} := {name}"), m);
                }
            }
            let rows = cur.as_array().unwrap().clone();
            let mut rev = rows.clone();
            rev.reverse();
            if rev != rows {
                let mut m = c.clone();
                *m.pointer_mut(target).unwrap() = Value::Array(rev);
                push(format!("{target} reversed"), m);
            }
            let mut m = c.clone();
            *m.pointer_mut(target).unwrap() = Value::Array(rows[1..].to_vec());
            push(format!("{target} a row dropped"), m);
            let mut longer = rows.clone();
            longer.push(rows[0].clone());
            let mut m = c.clone();
            *m.pointer_mut(target).unwrap() = Value::Array(longer);
            push(format!("{target} a row added"), m);
            let mut m = c.clone();
            *m.pointer_mut(&format!("{target}/0/0")).unwrap() = Value::from("1000");
            push(format!("{target} out of U_F"), m);
        }
        if c["verdict"] == "no-plan" || !c["counterexamples"].as_array().unwrap().is_empty() {
            // a recorded candidate outside U_F
            let mut m = c.clone();
            m["counterexamples"]
                .as_array_mut()
                .unwrap()
                .push(serde_json::json!({
                    "iteration": 1,
                    "follower": vec![vec!["1000"]; c["fallback"].as_array().unwrap().len()],
                    "broke": "leader-spec"
                }));
            push("a candidate outside U_F added".into(), m);
        }
        // 5. the worst case: attained flipped, removed, added to a no-plan
        if c["worst_case"].is_object() {
            let mut m = c.clone();
            let a = m["worst_case"]["attained"].as_bool().unwrap();
            m["worst_case"]["attained"] = Value::Bool(!a);
            push("worst_case.attained flipped".into(), m);
            let mut m = c.clone();
            m["worst_case"] = Value::Null;
            push("worst_case removed".into(), m);
        }
        // 6. fields removed
        for key in c.as_object().unwrap().keys() {
            let mut m = c.clone();
            m.as_object_mut().unwrap().remove(key);
            push(format!("field {key} removed"), m);
        }
        if let Some(w) = c["worst_case"].as_object() {
            for key in w.keys() {
                let mut m = c.clone();
                m["worst_case"].as_object_mut().unwrap().remove(key);
                push(format!("field worst_case.{key} removed"), m);
            }
        }
        // 7. the problem edited: SHA-256 changed; the file changed (hash kept, or
        //    recomputed as a forger would)
        let mut m = c.clone();
        let sha = m["problem"]["sha256"].as_str().unwrap().to_string();
        let flipped: String = sha
            .chars()
            .enumerate()
            .map(|(i, ch)| {
                if i == 0 {
                    if ch == '0' {
                        '1'
                    } else {
                        '0'
                    }
                } else {
                    ch
                }
            })
            .collect();
        m["problem"]["sha256"] = Value::from(flipped);
        push("problem sha256 changed".into(), m);
        for (what, edited) in problem_edits(&base.problem_text) {
            for recompute in [false, true] {
                let mut m = c.clone();
                if recompute {
                    let p = Problem::from_toml("edited.toml", &edited).unwrap();
                    m["problem"]["sha256"] = Value::from(p.source.sha256.clone());
                }
                out.push(Mutant {
                    base: b,
                    label: format!(
                        "problem edited: {what}{}",
                        if recompute {
                            ", SHA-256 recomputed"
                        } else {
                            ""
                        }
                    ),
                    text: serde_json::to_string_pretty(&m).unwrap(),
                    problem: Some(edited.clone()),
                });
            }
        }
        // 8. textual: a field duplicated, a field added, the JSON truncated
        let text = serde_json::to_string_pretty(c).unwrap();
        for key in ["verdict", "leader_plan", "claims", "worst_case"] {
            let needle = format!("\n  \"{key}\": ");
            if let Some(i) = text.find(&needle) {
                let dup = match key {
                    "verdict" => "\n  \"verdict\": \"cooperative\",".to_string(),
                    _ => format!("\n  \"{key}\": null,"),
                };
                let mut t = text.clone();
                t.insert_str(i, &dup);
                out.push(Mutant {
                    base: b,
                    label: format!("field {key} duplicated"),
                    text: t,
                    problem: None,
                });
            }
        }
        let mut t = text.clone();
        t.insert_str(1, "\n  \"trusted\": true,");
        out.push(Mutant {
            base: b,
            label: "an unknown field added".into(),
            text: t,
            problem: None,
        });
        out.push(Mutant {
            base: b,
            label: "truncated".into(),
            text: text[..text.len() / 2].to_string(),
            problem: None,
        });
    }
    out
}

/// Edits of a problem file that keep it loadable: the initial state, an input bound, a
/// spec threshold, a dynamics coefficient.
fn problem_edits(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut edit = |what: &str, from: &str, to: &str| {
        if let Some(i) = text.find(from) {
            let mut t = text.to_string();
            t.replace_range(i..i + from.len(), to);
            if Problem::from_toml("edited.toml", &t).is_ok() {
                out.push((what.to_string(), t));
            }
        }
    };
    edit("initial state", "initial = [0", "initial = [1");
    edit(
        "leader spec",
        "[leader]\nspec = \"",
        "[leader]\nspec = \"G[0,0] x >= -4 & ",
    );
    edit(
        "follower spec",
        "[follower]\nspec = \"",
        "[follower]\nspec = \"G[1,1] x <= 0 & ",
    );
    edit("A", "A = [[1", "A = [[2");
    out
}

/// Whether a mutated certificate is still *true* — its mutation changed nothing a claim
/// states: a follower sequence swapped for one with the same replayed facts, refutation
/// claims dropped while another still carries the verdict, a no-plan certificate's
/// `solution` narrowed. Replayed exactly here, independently of the mutation's label.
fn neutral(p: &Problem, base: &Value, m: &Certificate, mv: &Value) -> bool {
    let seq = |v: &Value| -> Option<Sequence> {
        let rows = v.as_array()?;
        rows.iter()
            .map(|r| r.as_array()?.iter().map(rat).collect::<Option<Vec<_>>>())
            .collect()
    };
    let facts = |s: &Sequence| -> Option<(bool, bool, Option<Rat>)> {
        let plan = seq(&base["leader_plan"])?;
        dynamics::check_shape(p, s, "follower", &p.follower_inputs).ok()?;
        if dynamics::input_violation(&p.follower_set, s).is_some() {
            return None;
        }
        let t = dynamics::simulate(p, &plan, s).ok()?;
        if dynamics::state_violation(p, &t).is_some() {
            return None;
        }
        let rho = match stl::robustness(&p.leader.core, &t, 0).ok()? {
            stl::Ext::Fin(r) => Some(r),
            _ => None,
        };
        Some((
            stl::satisfied(&p.follower.core, &t, 0).ok()?,
            stl::satisfied(&p.leader.core, &t, 0).ok()?,
            rho,
        ))
    };
    // Everything but one follower sequence is the base's: compare replayed facts.
    for key in ["follower_witness", "counterexample"] {
        let mut rest = mv.clone();
        rest[key] = base[key].clone();
        if rest == *base && mv[key] != base[key] {
            return match (seq(&mv[key]), seq(&base[key])) {
                (Some(a), Some(b)) => match (facts(&a), facts(&b)) {
                    (Some(fa), Some(fb)) => {
                        if key == "follower_witness" {
                            fa.0 == fb.0
                        } else {
                            (fa.0, fa.1) == (fb.0, fb.1)
                        }
                    }
                    _ => false,
                },
                _ => false,
            };
        }
    }
    {
        let mut rest = mv.clone();
        rest["worst_case"]["response"] = base["worst_case"]["response"].clone();
        if rest == *base && mv["worst_case"]["response"] != base["worst_case"]["response"] {
            return match (
                seq(&mv["worst_case"]["response"]),
                seq(&base["worst_case"]["response"]),
            ) {
                (Some(a), Some(b)) => match (facts(&a), facts(&b)) {
                    (Some(fa), Some(fb)) => {
                        let rational = base["follower_model"] == "rational";
                        (!rational || fa.0 == fb.0) && fa.2 == fb.2
                    }
                    _ => false,
                },
                _ => false,
            };
        }
    }
    // A refutation keeps its verdict when the claim that carries it is left.
    if m.verdict.as_str() == "refuted" && base["verdict"] == "refuted" {
        let mut rest = mv.clone();
        rest["claims"] = base["claims"].clone();
        let base_claims = base["claims"].as_array().unwrap();
        let subset = m.claims.iter().all(|c| {
            base_claims
                .iter()
                .any(|b| serde_json::to_value(c).unwrap() == *b)
        });
        let carried = m
            .claims
            .iter()
            .any(|c| c.claim == "no-successful-response-breaks-leader" && !c.holds);
        if rest == *base && subset && carried {
            return true;
        }
    }
    // A refutation of a nudged plan that still holds: replay every claim on the new plan.
    if m.verdict.as_str() == "refuted" && base["verdict"] == "refuted" {
        let mut rest = mv.clone();
        rest["leader_plan"] = base["leader_plan"].clone();
        if rest == *base && mv["leader_plan"] != base["leader_plan"] {
            let (Some(plan), Some(cx)) = (seq(&mv["leader_plan"]), seq(&mv["counterexample"]))
            else {
                return false;
            };
            if dynamics::check_shape(p, &plan, "leader", &p.leader_inputs).is_err() {
                return false;
            }
            return m.claims.iter().all(|c| {
                let truth = match c.claim.as_str() {
                    "plan-in-bounds" => dynamics::input_violation(&p.leader_set, &plan).is_none(),
                    "fallback-admissible" => dynamics::simulate(p, &plan, &p.fallback)
                        .is_ok_and(|t| dynamics::state_violation(p, &t).is_none()),
                    "successful-response-exists" => seq(&mv["follower_witness"]).is_some_and(|w| {
                        dynamics::input_violation(&p.follower_set, &w).is_none()
                            && dynamics::simulate(p, &plan, &w).is_ok_and(|t| {
                                dynamics::state_violation(p, &t).is_none()
                                    && stl::satisfied(&p.follower.core, &t, 0) == Ok(true)
                            })
                    }),
                    "no-successful-response-breaks-leader" if !c.holds => {
                        // refuted by the counterexample, whose leader robustness is the value
                        let refutes = dynamics::input_violation(&p.follower_set, &cx).is_none()
                            && dynamics::simulate(p, &plan, &cx).is_ok_and(|t| {
                                dynamics::state_violation(p, &t).is_none()
                                    && stl::satisfied(&p.follower.core, &t, 0) == Ok(true)
                                    && stl::satisfied(&p.leader.core, &t, 0) == Ok(false)
                                    && stl::robustness(&p.leader.core, &t, 0).ok().and_then(|r| {
                                        r.finite().map(stackstl::rational::format_rational)
                                    }) == c.value
                            });
                        !refutes
                    }
                    _ => return false,
                };
                truth == c.holds
            });
        }
    }
    // A no-plan answer about both kinds is also one about each, or about both unnamed.
    if m.verdict.as_str() == "no-plan"
        && (base["solution"] == "auto"
            || m.follower_model == stackstl::game::FollowerModel::Adversarial)
    {
        let mut rest = mv.clone();
        rest["solution"] = base["solution"].clone();
        if rest == *base
            && (m.follower_model == stackstl::game::FollowerModel::Adversarial
                || matches!(
                    m.solution.as_deref(),
                    Some("cooperative") | Some("antagonistic") | None
                ))
        {
            return true;
        }
    }
    false
}

/// Engine annotations `verify` lists as not re-checked, and descriptive text: a mutation
/// there (or a removal of a null field) changes nothing the certificate claims.
fn annotation_only(base: &Value, mv: &Value) -> bool {
    let free = [
        "optimal",
        "cost_bound",
        "margin_bound",
        "margin_optimal",
        "history",
        "margin_bracket",
        "bisection",
        "alternatives",
        "certified",
        "reason",
        "stats",
        "solver",
        "engine",
    ];
    let (Some(b), Some(m)) = (base.as_object(), mv.as_object()) else {
        return false;
    };
    let same = |k: &str| {
        let bv = b.get(k).unwrap_or(&Value::Null);
        let mv = m.get(k).unwrap_or(&Value::Null);
        bv == mv
    };
    let keys: std::collections::BTreeSet<&String> = b.keys().chain(m.keys()).collect();
    let wc_null_removed = {
        // worst_case.upper: null removed
        let mut bw = b.get("worst_case").cloned().unwrap_or(Value::Null);
        let mut mw = m.get("worst_case").cloned().unwrap_or(Value::Null);
        if let (Some(bo), Some(mo)) = (bw.as_object_mut(), mw.as_object_mut()) {
            bo.retain(|_, v| !v.is_null());
            mo.retain(|_, v| !v.is_null());
        }
        bw == mw
    };
    // `solution` names the kinds a no-plan answer is about; for a plan it is annotation
    let plan_solution = |k: &str| k == "solution" && b.get("verdict") != Some(&"no-plan".into());
    // `proofs` back `cost_bound` and `optimal` (re-derived by `verify`); without those
    // claims, what is left is backed by the claims alone
    let claims_nothing = m.get("cost_bound").is_none_or(Value::is_null)
        && m.get("optimal") != Some(&Value::Bool(true))
        && m.get("margin_bound").is_none_or(Value::is_null)
        && m.get("margin_optimal") != Some(&Value::Bool(true));
    let free_proofs = |k: &str| k == "proofs" && claims_nothing;
    // `plays` only write out the recorded sequences' states: without them nothing is
    // claimed (a changed play is another matter: verify replays it)
    let plays_removed = |k: &str| k == "plays" && m.get("plays").is_none();
    // likewise an `explanation` removed claims nothing (a changed one is re-checked)
    let explanation_removed = |k: &str| k == "explanation" && m.get(k).is_none();
    // `fallback_admissibility` reads as `always` when absent (certificates from before it)
    let default_setting = |k: &str| {
        k == "fallback_admissibility"
            && m.get(k).is_none()
            && b.get(k) == Some(&Value::from("always"))
    };
    keys.iter().all(|k| {
        default_setting(k) ||
        free.contains(&k.as_str()) && k.as_str() != "stats" // stats is required
            || plan_solution(k)
            || free_proofs(k)
            || plays_removed(k)
            || explanation_removed(k)
            || same(k)
            || (k.as_str() == "worst_case" && wc_null_removed)
    })
}

/// Whether the qe engine (complete on these sizes) proves "no plan" of every kind the
/// certificate is about — the oracle for a no-plan certificate of an edited problem.
fn no_plan_holds(p: &Problem, cert: &Certificate) -> bool {
    use stackstl::game::FollowerModel;
    let kinds: &[Kind] = match (cert.follower_model, cert.solution.as_deref()) {
        (FollowerModel::Adversarial, _) => &[Kind::Adversarial],
        (_, Some("cooperative")) => &[Kind::Cooperative],
        (_, Some("antagonistic")) => &[Kind::Antagonistic],
        _ => &[Kind::Cooperative, Kind::Antagonistic],
    };
    kinds.iter().all(|k| {
        Qe::new(p)
            .with_timeout(Some(std::time::Duration::from_secs(20)))
            .run(*k)
            .stop
            == Stop::NoPlan
    })
}

#[test]
fn forged_certificates_are_rejected() {
    let bases = bases();
    let mut problems: Vec<Problem> = bases.iter().map(Base::problem).collect();
    // the bases themselves are accepted
    for (b, base) in bases.iter().enumerate() {
        let cert: Certificate = serde_json::from_value(base.cert.clone()).unwrap();
        let v = verify::verify(&problems[b], &cert, &VerifyOptions::default());
        assert!(v.accepted(), "base {} rejected: {v:?}", base.name);
    }
    let all = mutants(&bases);
    let (mut rejected_load, mut rejected, mut neutral_count, mut unknown_ok) = (0, 0, 0, 0);
    let mut accepted = Vec::new();
    for m in &all {
        let p_edit;
        let p = match &m.problem {
            Some(text) => {
                p_edit = Problem::from_toml("edited.toml", text).unwrap();
                &p_edit
            }
            None => &problems[m.base],
        };
        let base = &bases[m.base].cert;
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let cert: Certificate = match serde_json::from_str(&m.text) {
                Ok(c) => c,
                Err(_) => return None,
            };
            let v = verify::verify(p, &cert, &VerifyOptions::default());
            Some((cert, v))
        }));
        let Ok(outcome) = outcome else {
            panic!("verify panicked on `{}` ({})", m.label, bases[m.base].name);
        };
        let Some((cert, v)) = outcome else {
            rejected_load += 1;
            continue;
        };
        if !v.accepted() {
            rejected += 1;
            continue;
        }
        let mv: Value = serde_json::from_str(&m.text).unwrap();
        if m.problem.is_some() {
            // an edited problem with a recomputed hash: a forgery only when the exact
            // checker disagrees with the certificate about the edited problem
            if let Some(plan) = cert
                .leader_plan
                .as_deref()
                .and_then(stackstl::certificate::seq_in)
            {
                let model = if cert.follower_model == stackstl::game::FollowerModel::Adversarial {
                    FollowerModel::Adversarial
                } else {
                    FollowerModel::Rational
                };
                let r = Checker::new(p)
                    .check(
                        &plan,
                        &CheckOptions {
                            follower: model,
                            // a refuted plan's certificate has its worst case too
                            diagnose: true,
                            ..CheckOptions::default()
                        },
                    )
                    .unwrap();
                let same_worst = r
                    .worst_case
                    .as_ref()
                    .map(|w| format_rational(&w.leader_robustness))
                    == cert
                        .worst_case
                        .as_ref()
                        .map(|w| w.leader_robustness.clone());
                if r.verdict.as_str() == cert.verdict.as_str() && same_worst {
                    neutral_count += 1;
                    continue;
                }
            }
            if cert.verdict.as_str() == "no-plan" && no_plan_holds(p, &cert) {
                neutral_count += 1;
                continue;
            }
            accepted.push(format!("{} — {}", bases[m.base].name, m.label));
            continue;
        }
        if v.verdict.as_str() == "unknown" {
            // accepted as `unknown` (exit 3): it certifies nothing
            unknown_ok += 1;
            continue;
        }
        if annotation_only(base, &mv) || neutral(p, base, &cert, &mv) {
            neutral_count += 1;
            continue;
        }
        accepted.push(format!("{} — {}", bases[m.base].name, m.label));
    }
    problems.clear();
    let forgeries = all.len() - neutral_count;
    eprintln!(
        "forged certificates: {} mutants, {} forgeries rejected ({} unreadable, {} by verify), \
         {} accepted only as unknown, {} neutral (still true), {} accepted",
        all.len(),
        rejected_load + rejected,
        rejected_load,
        rejected,
        unknown_ok,
        neutral_count,
        accepted.len()
    );
    assert!(
        accepted.is_empty(),
        "verify accepted {} forged certificates:\n{}",
        accepted.len(),
        accepted.join("\n")
    );
    assert!(forgeries >= 200, "only {forgeries} forgeries");
}

/// A sample of forgeries through the binary: exit 1 (rejected) or 2 (unreadable), never
/// 0, never a panic.
#[test]
fn forged_certificates_through_the_cli() {
    let bases = bases();
    let all = mutants(&bases);
    let dir = tmp();
    // the problem beside the certificate, for the bases whose problem is a temp file
    write(dir.path(), "infimum.toml", INFIMUM);
    let step = (all.len() / 25).max(1);
    for m in all.iter().step_by(step) {
        if m.problem.is_some() {
            continue;
        }
        let path = write(dir.path(), "forged.json", &m.text);
        let o = run(&["verify", &path]);
        let c = code(&o);
        assert!(
            !stderr(&o).contains("panicked"),
            "verify panicked on `{}`: {}",
            m.label,
            stderr(&o)
        );
        let mv: Option<Value> = serde_json::from_str(&m.text).ok();
        let base = &bases[m.base].cert;
        // harmless: an annotation, or (as the library test judges) a mutant still true
        let problem = bases[m.base].problem();
        let harmless = mv.as_ref().is_some_and(|mv| {
            annotation_only(base, mv)
                || serde_json::from_value::<Certificate>(mv.clone())
                    .is_ok_and(|c| neutral(&problem, base, &c, mv))
        });
        if harmless {
            continue;
        }
        assert!(
            (1..=3).contains(&c),
            "verify exited {c} on `{}` ({}):\n{}{}",
            m.label,
            bases[m.base].name,
            stdout(&o),
            stderr(&o)
        );
        if c == 3 {
            assert!(m.label.contains("unknown"), "exit 3 on `{}`", m.label);
        }
    }
}

/// `cost_bound`, `optimal` and `proofs` are claims (issue 24): a bound above what the
/// re-derived proofs give, an `optimal` they do not back, a proof whose bound was raised
/// or whose facts were dropped, are each rejected; weakening a claim is not a forgery.
#[test]
fn forged_bounds_are_rejected() {
    let base = cli_json(&["synth", "problems/small/chase_2d.toml", "--json", "-q"]);
    let p = Problem::load(std::path::Path::new("problems/small/chase_2d.toml")).unwrap();
    let judge = |v: &Value| {
        let cert: Certificate = serde_json::from_value(v.clone()).unwrap();
        verify::verify(&p, &cert, &VerifyOptions::default()).accepted()
    };
    assert!(judge(&base), "the base certificate is accepted");
    assert_eq!(
        base["optimal"],
        Value::Bool(true),
        "chase_2d is proven optimal"
    );
    // and its margin optimum 1, proven through the margin
    assert_eq!(base["margin_bound"], Value::from("1"));
    assert_eq!(base["margin_optimal"], Value::Bool(true));
    let bound = parse_rational(base["cost_bound"].as_str().unwrap()).unwrap();
    let eps = Rat::new(1.into(), 1000.into());
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut m = base.clone();
        f(&mut m);
        m
    };
    let forged = [
        (
            "cost_bound raised",
            edit(&|m| m["cost_bound"] = Value::from(format_rational(&(&bound + &eps)))),
        ),
        (
            "proofs removed",
            edit(&|m| m["proofs"] = Value::Array(Vec::new())),
        ),
        (
            "margin_bound lowered",
            edit(&|m| {
                m["margin_bound"] =
                    Value::from(format_rational(&(Rat::from_integer(1.into()) - &eps)))
            }),
        ),
        (
            "margin_bound raised, margin_optimal kept",
            edit(&|m| m["margin_bound"] = Value::from("2")),
        ),
        (
            "margin_optimal without a margin_bound",
            edit(&|m| {
                m.as_object_mut().unwrap().remove("margin_bound");
            }),
        ),
        (
            "the antagonistic no-plan proof removed",
            edit(&|m| {
                let kept: Vec<Value> = m["proofs"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|pr| pr["kind"] != "antagonistic")
                    .cloned()
                    .collect();
                m["proofs"] = Value::Array(kept);
            }),
        ),
        (
            "a proof's bound raised with the certificate's",
            edit(&|m| {
                let raised = Value::from(format_rational(&(&bound + &eps)));
                m["cost_bound"] = raised.clone();
                for pr in m["proofs"].as_array_mut().unwrap() {
                    if pr["claim"] == "cost-at-least" {
                        pr["bound"] = raised.clone();
                    }
                }
            }),
        ),
        (
            "a candidate outside U_F in the cooperative proof",
            edit(&|m| {
                for pr in m["proofs"].as_array_mut().unwrap() {
                    if pr["kind"] == "cooperative" {
                        // chase_2d: two steps of one follower input in [0, 1]
                        if !pr["facts"].is_array() {
                            pr["facts"] = Value::Array(Vec::new());
                        }
                        pr["facts"].as_array_mut().unwrap().push(serde_json::json!({
                            "fact": "candidate",
                            "follower": [["7"], ["7"]],
                        }));
                    }
                }
            }),
        ),
        (
            "a proof of the wrong kind",
            edit(&|m| {
                for pr in m["proofs"].as_array_mut().unwrap() {
                    if pr["kind"] == "antagonistic" {
                        pr["kind"] = Value::from("cooperative");
                        pr["facts"] = Value::Array(Vec::new());
                    }
                }
                // the antagonistic kind is then open
            }),
        ),
    ];
    for (what, m) in &forged {
        assert!(!judge(m), "verify accepted a forgery: {what}");
    }
    // optimal claimed where the antagonistic kind is open
    let hidden = cli_json(&[
        "synth",
        "problems/small/auto_antagonistic_hidden.toml",
        "--json",
        "-q",
        "--max-iters",
        "5",
    ]);
    let hp = Problem::load(std::path::Path::new(
        "problems/small/auto_antagonistic_hidden.toml",
    ))
    .unwrap();
    let mut m = hidden.clone();
    m["optimal"] = Value::Bool(true);
    m["cost_bound"] = m["worst_case"]["cost"].clone();
    let cert: Certificate = serde_json::from_value(m).unwrap();
    assert!(!verify::verify(&hp, &cert, &VerifyOptions::default()).accepted());
    // weaker claims stand
    let weaker = [
        edit(&|m| m["cost_bound"] = Value::from(format_rational(&(&bound - &eps)))),
        edit(&|m| m["optimal"] = Value::Bool(false)),
    ];
    for m in &weaker {
        assert!(judge(m), "a weaker claim is still true");
    }
}
