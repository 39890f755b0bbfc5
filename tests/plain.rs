//! Plain STL synthesis (no follower) as a first-class case, the MILP engine certifying
//! plans that push a state onto its bound (its exact LP over HiGHS' binaries), and
//! `synth --least-violating`: every engine, every kind, the adversarial follower, each
//! certificate re-checked by `verify`, and forged least-violating sections rejected.

mod common;
use common::*;

use serde_json::Value;

/// Runs synth; returns (exit, certificate, stdout); the certificate is verified.
fn synth(problem: &str, extra: &[&str]) -> (i32, Value, String) {
    let dir = tmp();
    let cert = dir.path().join("cert.json").display().to_string();
    let mut args = vec!["synth", problem, "-q", "-o", &cert];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(!stderr(&o).contains("panicked"), "{}", ctx(&o));
    assert!(
        std::path::Path::new(&cert).exists(),
        "synth wrote no certificate: {}",
        ctx(&o)
    );
    assert_verifies(&cert);
    (code(&o), json(&cert), stdout(&o))
}

fn s(v: &Value) -> String {
    v.as_str()
        .map(str::to_string)
        .unwrap_or_else(|| v.to_string())
}

const BOUND: &str = "problems/plain/bound_1d.toml";
const UNREACHABLE: &str = "problems/plain/unreachable_1d.toml";

#[test]
fn plain_synthesis_runs_one_kind_and_says_so() {
    let (code, cert, out) = synth(BOUND, &[]);
    assert_eq!(code, 0, "{out}");
    assert_eq!(s(&cert["verdict"]), "cooperative");
    assert_eq!(s(&cert["solution"]), "plain");
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1/5");
    assert_eq!(cert["optimal"], Value::Bool(true));
    assert!(cert["alternatives"].is_null(), "one kind ran");
    let kinds: Vec<String> = cert["proofs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| s(&p["kind"]))
        .collect();
    assert_eq!(kinds, ["cooperative"]);
    assert!(out.contains("follower: none (plain synthesis)"), "{out}");
    assert!(
        out.contains("verdict: cooperative (plain synthesis"),
        "{out}"
    );
    assert!(
        out.contains("optimal: yes (proven plain synthesis)"),
        "{out}"
    );
    assert!(
        out.contains("\nplain "),
        "the kind row is named plain: {out}"
    );
    assert!(!out.contains("antagonistic"), "{out}");
    let o = run(&["synth", BOUND]);
    assert!(stderr(&o).contains("[plain] iteration   1"), "{}", ctx(&o));
}

#[test]
fn every_engine_certifies_the_plan_on_the_bound() {
    // The MILP's plan pushes x[3] onto its bound 7/10; HiGHS' own values replay about
    // 1e-16 outside it, the exact LP over its binaries does not.
    for engine in ["cegis", "milp", "qe"] {
        let (code, cert, out) = synth(BOUND, &["--engine", engine]);
        assert_eq!(code, 0, "{engine}: {out}");
        assert_eq!(s(&cert["verdict"]), "cooperative", "{engine}");
        assert_eq!(
            s(&cert["worst_case"]["leader_robustness"]),
            "1/5",
            "{engine}"
        );
        if engine == "milp" {
            assert_eq!(
                cert["milp"]["disagreements"],
                serde_json::json!([]),
                "{out}"
            );
            // one synthesis MILP: no counterexample (the empty follower sequence) added
            assert_eq!(
                cert["stats"]["iterations"],
                Value::from(1),
                "{engine}: {out}"
            );
            let cx = cert["counterexamples"].as_array().map_or(0, |v| v.len());
            assert_eq!(
                cx, 0,
                "{engine}: no counterexample for a plan with no follower"
            );
        }
        if engine != "qe" {
            assert_eq!(cert["optimal"], Value::Bool(true), "{engine}");
        }
    }
}

#[test]
fn a_follower_table_is_needed_only_without_follower_inputs() {
    let dir = tmp();
    let text = std::fs::read_to_string(BOUND).unwrap().replace(
        "leader_inputs = [\"u\"]",
        "leader_inputs = [\"u\"]\nfollower_inputs = [\"w\"]\nB_follower = [[1]]",
    );
    let text = text.replace(
        "leader = { u = [-1, 1] }",
        "leader = { u = [-1, 1] }\nfollower = { w = [0, 0] }",
    );
    let path = write(dir.path(), "with_follower.toml", &text);
    let o = run(&["synth", &path, "-q"]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(
        stderr(&o).contains("a problem with follower inputs needs a [follower] table"),
        "{}",
        ctx(&o)
    );
    assert!(
        stderr(&o).contains("with_follower.toml:"),
        "located: {}",
        ctx(&o)
    );
}

#[test]
fn a_plain_certificate_for_a_problem_with_a_follower_is_rejected() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&["synth", "problems/small/chase_2d.toml", "-q", "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let text = std::fs::read_to_string(&cert)
        .unwrap()
        .replace("\"solution\": \"auto\"", "\"solution\": \"plain\"");
    std::fs::write(&cert, text).unwrap();
    assert_rejected(&cert, "a plain-synthesis certificate of a game");
}

/// The `least_violating` section's (robustness, cost, optimal).
fn least(cert: &Value) -> (String, String, Value) {
    let lv = &cert["least_violating"];
    (
        s(&lv["worst_case"]["leader_robustness"]),
        s(&lv["worst_case"]["cost"]),
        lv["optimal"].clone(),
    )
}

#[test]
fn least_violating_plain_plan_on_every_engine() {
    for engine in ["cegis", "milp", "qe"] {
        let (code, cert, out) = synth(UNREACHABLE, &["--engine", engine, "--least-violating"]);
        assert_eq!(
            code, 1,
            "{engine}: still no plan that meets the spec: {out}"
        );
        assert_eq!(s(&cert["verdict"]), "no-plan", "{engine}");
        let (rho, cost, optimal) = least(&cert);
        assert_eq!(rho, "-13/10", "{engine}: {out}");
        assert_eq!(cost, "13/10", "{engine}");
        if engine != "qe" {
            assert_eq!(optimal, Value::Bool(true), "{engine}: {out}");
        }
        assert!(out.contains("least-violating plan"), "{engine}: {out}");
    }
}

#[test]
fn least_violating_against_rational_and_adversarial_followers() {
    // no_plan_1d: every successful response (x[1] <= 0) breaks x[1] >= 2; the worst one
    // gives x[1] = uL - 1, so the best the leader can do is uL = 1: robustness -2. The
    // adversarial follower's worst is the same play.
    for extra in [&[][..], &["--follower", "adversarial"][..]] {
        let mut args = vec!["--least-violating"];
        args.extend_from_slice(extra);
        let (code, cert, out) = synth("problems/small/no_plan_1d.toml", &args);
        assert_eq!(code, 1, "{extra:?}: {out}");
        let (rho, cost, optimal) = least(&cert);
        assert_eq!(rho, "-2", "{extra:?}: {out}");
        assert_eq!(cost, "2", "{extra:?}");
        assert_eq!(optimal, Value::Bool(true), "{extra:?}: {out}");
        assert_eq!(
            cert["least_violating"]["leader_plan"],
            serde_json::json!([["1"]]),
            "{extra:?}"
        );
    }
}

#[test]
fn forged_least_violating_sections_are_rejected() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&["synth", UNREACHABLE, "-q", "--least-violating", "-o", &cert]);
    assert_eq!(code(&o), 1, "{}", ctx(&o));
    assert_verifies(&cert);
    let good: Value = json(&cert);
    let forge = |name: &str, f: &dyn Fn(&mut Value)| {
        let mut c = good.clone();
        f(&mut c);
        let path = write(dir.path(), &format!("{name}.json"), &c.to_string());
        assert_rejected(&path, name);
    };
    forge("a better robustness", &|c| {
        c["least_violating"]["worst_case"]["leader_robustness"] = Value::from("-1");
    });
    forge("another shift", &|c| {
        c["least_violating"]["shift"] = Value::from("100");
    });
    forge("a plan its certificate does not hold", &|c| {
        c["least_violating"]["leader_plan"] = serde_json::json!([["0"], ["0"], ["0"]]);
    });
    forge("an inner plan that is not certified", &|c| {
        c["least_violating"]["certificate"]["leader_plan"] =
            serde_json::json!([["0"], ["0"], ["0"]]);
        c["least_violating"]["leader_plan"] = serde_json::json!([["0"], ["0"], ["0"]]);
    });
}
