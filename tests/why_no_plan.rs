//! `synth --explain` on hand-checked no-plan problems (problems/tiny/why_*.toml, the
//! answers derived in their descriptions), every explanation re-checked by `verify`,
//! forged ones rejected; and `check`'s refuted certificate naming the conjuncts the
//! counterexample breaks.

mod common;

use common::*;
use serde_json::Value;

fn explained(problem: &str, extra: &[&str], dir: &std::path::Path) -> (String, Value, String) {
    let cert = dir.join("c.json").display().to_string();
    let mut args = vec!["synth", problem, "--explain", "-q", "-o", &cert];
    args.extend(extra);
    let o = run(&args);
    assert_eq!(code(&o), 1, "no plan: {}", ctx(&o));
    let v = json(&cert);
    (cert, v, stdout(&o))
}

fn forge(cert: &str, dir: &std::path::Path, name: &str, f: impl FnOnce(&mut Value)) -> String {
    let mut v = json(cert);
    f(&mut v);
    write(dir, name, &serde_json::to_string_pretty(&v).unwrap())
}

#[test]
fn push_conflict_minimum_with_least_window() {
    let d = tmp();
    let (cert, v, out) = explained(
        "problems/tiny/why_push_1d.toml",
        &["--engine", "qe"],
        d.path(),
    );
    let c = &v["explanation"]["conflict"];
    // {(0) G[0,3] x <= 1, (1) F[3,3] x >= 1}: minimum, each drop a plan
    assert_eq!(c["conflict"]["conjuncts"], serde_json::json!([0, 1]));
    assert_eq!(c["size"], "minimum");
    assert_eq!(c["drops"].as_array().unwrap().len(), 2);
    // (0) needs only [2,2]
    let w = &c["windows"][0];
    assert_eq!(
        w["conflict"]["window"],
        serde_json::json!({"conjunct": 0, "a": 2, "b": 2})
    );
    assert_eq!(w["tight"], true);
    assert_eq!(v["explanation"]["follower_task"]["answer"], "feasible");
    assert!(
        out.contains("{G[0,3] x <= 1, F[3,3] x >= 1} cannot be guaranteed together (minimum"),
        "{out}"
    );
    assert!(out.contains("G[0,3] x <= 1 needs only [2,2]"), "{out}");
    assert_verifies(&cert);
    // forged: a window that does not conflict ([0,1] gives a plan), claimed to
    let bad = forge(&cert, d.path(), "w.json", |v| {
        let w = &mut v["explanation"]["conflict"]["windows"][0]["conflict"]["window"];
        *w = serde_json::json!({"conjunct": 0, "a": 0, "b": 1});
    });
    assert_rejected(&bad, "a window that does not conflict");
    // forged: a conflict set that is not the one its certificate was made for
    let bad = forge(&cert, d.path(), "c.json", |v| {
        v["explanation"]["conflict"]["conflict"]["conjuncts"] = serde_json::json!([0, 2]);
    });
    assert_rejected(&bad, "a conflict relabelled");
    // forged: minimum claimed with a drop's plan certificate gone
    let bad = forge(&cert, d.path(), "d.json", |v| {
        v["explanation"]["conflict"]["drops"]
            .as_array_mut()
            .unwrap()
            .pop();
    });
    assert_rejected(&bad, "a drop left out");
}

#[test]
fn push_conflict_cegis_names_defeating_sequences() {
    let d = tmp();
    let (cert, v, out) = explained(
        "problems/tiny/why_push_1d.toml",
        &["--max-iters", "20"],
        d.path(),
    );
    let c = &v["explanation"]["conflict"];
    assert_eq!(c["conflict"]["conjuncts"], serde_json::json!([0, 1]));
    assert_eq!(c["size"], "minimum");
    assert!(!c["defeated_by"].as_array().unwrap().is_empty());
    assert!(out.contains("defeated by follower sequence"), "{out}");
    assert_verifies(&cert);
    let bad = forge(&cert, d.path(), "s.json", |v| {
        v["explanation"]["conflict"]["defeated_by"] =
            serde_json::json!([[["1/3"], ["1/3"], ["1/3"]]]);
    });
    assert_rejected(&bad, "a defeating sequence not in the proof");
    // forged: the list emptied (the report would say the proof needed none), or one
    // sequence written twice
    let bad = forge(&cert, d.path(), "e.json", |v| {
        v["explanation"]["conflict"]["defeated_by"] = serde_json::json!([]);
    });
    assert_rejected(&bad, "the defeating sequences left out");
    let bad = forge(&cert, d.path(), "t.json", |v| {
        let list = v["explanation"]["conflict"]["defeated_by"]
            .as_array_mut()
            .unwrap();
        let first = list[0].clone();
        list.push(first);
    });
    assert_rejected(&bad, "a defeating sequence twice");
}

#[test]
fn fallback_always_plays() {
    let d = tmp();
    let (cert, v, out) = explained("problems/tiny/why_fallback_1d.toml", &[], d.path());
    let c = &v["explanation"]["conflict"];
    assert_eq!(c["conflict"]["conjuncts"], serde_json::json!([0, 1]));
    assert_eq!(c["size"], "minimum");
    assert_eq!(
        c["windows"][0]["conflict"]["window"],
        serde_json::json!({"conjunct": 1, "a": 2, "b": 2})
    );
    assert_eq!(v["explanation"]["follower_task"]["answer"], "infeasible");
    assert!(
        out.contains("the follower's task is infeasible on every leader sequence: a rational follower always plays its fallback"),
        "{out}"
    );
    assert_verifies(&cert);
    // forged: the follower's task said feasible, with sequences that do not succeed
    let bad = forge(&cert, d.path(), "f.json", |v| {
        v["explanation"]["follower_task"] = serde_json::json!({
            "answer": "feasible", "leader": [["1"], ["1"], ["1"]], "follower": [["1"], ["1"], ["1"]]
        });
    });
    assert_rejected(&bad, "a feasible follower task that is not");
}

#[test]
fn infeasible_follower_task_on_a_feasible_one_is_rejected() {
    let d = tmp();
    let (cert, _, _) = explained(
        "problems/tiny/why_push_1d.toml",
        &["--engine", "qe"],
        d.path(),
    );
    let bad = forge(&cert, d.path(), "i.json", |v| {
        v["explanation"]["follower_task"] = serde_json::json!({"answer": "infeasible"});
    });
    assert_rejected(&bad, "an infeasible follower task that is feasible");
}

#[test]
fn refuted_check_names_the_broken_conjuncts() {
    let d = tmp();
    let cert = d.path().join("r.json").display().to_string();
    let o = run(&[
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/refuted.json",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 1, "{}", ctx(&o));
    let v = json(&cert);
    let under = v["explanation"]["under_counterexample"]
        .as_array()
        .unwrap()
        .clone();
    assert_eq!(under.len(), 3);
    // the README's refutation: F[20,25] A3 broken at robustness -443/800
    assert_eq!(under[2]["satisfied"], false);
    assert_eq!(under[2]["robustness"], "-443/800");
    assert!(
        stdout(&o).contains("it breaks F[20,25] A3 (robustness -443/800"),
        "{}",
        stdout(&o)
    );
    assert_verifies(&cert);
    let bad = forge(&cert, d.path(), "rf.json", |v| {
        v["explanation"]["under_counterexample"][2]["robustness"] = serde_json::json!("-1/2");
    });
    assert_rejected(&bad, "a conjunct's robustness changed");
}

#[test]
fn paper_case_1_with_a_weak_leader() {
    // the paper's case 1, accelerations bounded by 1: from A1 by t = 10 the leader cannot
    // be in A2 at t = 14 (one CEGIS iteration per run certifies each answer here)
    let d = tmp();
    let (cert, v, out) = explained(
        "problems/paper/no_plan/double_integrator_weak_leader.toml",
        &["--max-iters", "1"],
        d.path(),
    );
    let c = &v["explanation"]["conflict"];
    assert_eq!(c["conflict"]["conjuncts"], serde_json::json!([0, 1]));
    assert_eq!(c["size"], "minimum");
    assert_eq!(
        c["windows"][0]["conflict"]["window"],
        serde_json::json!({"conjunct": 1, "a": 14, "b": 14})
    );
    assert!(
        out.contains("{F[1,10] A1, G[14,16] A2} cannot be guaranteed together (minimum"),
        "{out}"
    );
    assert_verifies(&cert);
}

/// A spec of one conjunct that no plan guarantees: the conflict is that conjunct alone,
/// minimum, since the empty spec (always true) has a certified plan.
#[test]
fn a_single_conjunct_conflict_is_minimum() {
    let d = tmp();
    let (cert, v, out) = explained("problems/small/no_plan_1d.toml", &[], d.path());
    let c = &v["explanation"]["conflict"];
    assert_eq!(c["size"], "minimum", "{out}");
    assert_eq!(c["drops"][0]["conjuncts"], serde_json::json!([]));
    assert_eq!(c["drops"][0]["certificate"]["verdict"], "cooperative");
    assert!(
        out.contains("cannot be guaranteed on its own (minimum, of 1 conjunct)"),
        "{out}"
    );
    assert_verifies(&cert);
}
