//! `[follower] fallback_admissibility` (docs/DESIGN.md §1) and `check`'s full diagnosis
//! (§6): the hand-checked problem whose only cooperative plans leave the fallback play
//! outside X, under both settings and every engine; every condition of a refuted plan
//! stated with its exact amount and re-derived by `verify`; forged settings rejected.

mod common;
use common::*;

use serde_json::Value;

const WHEN: &str = "problems/tiny/when_played_1d.toml";
const ALWAYS: &str = "problems/tiny/when_played_always_1d.toml";

fn s(v: &Value) -> String {
    v.as_str()
        .map(str::to_string)
        .unwrap_or_else(|| v.to_string())
}

/// Runs a command writing `-o cert.json`; (exit, certificate, its path, stdout).
fn with_cert(args: &[&str], dir: &tempfile::TempDir) -> (i32, Value, String, String) {
    let cert = dir.path().join("cert.json").display().to_string();
    let mut all = args.to_vec();
    all.extend(["-o", &cert]);
    let o = run(&all);
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    (code(&o), json(&cert), cert, stdout(&o))
}

#[test]
fn when_played_certifies_what_always_refutes_with_every_engine() {
    for engine in ["cegis", "qe", "milp"] {
        let dir = tmp();
        let (c, cert, path, out) = with_cert(&["synth", WHEN, "-q", "--engine", engine], &dir);
        assert_eq!(c, 0, "{engine}: {out}");
        assert_eq!(s(&cert["verdict"]), "cooperative", "{engine}");
        assert_eq!(s(&cert["fallback_admissibility"]), "when-played");
        assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1", "{engine}");
        assert_eq!(cert["leader_plan"], serde_json::json!([["-1"]]), "{engine}");
        // the fallback play leaves X, which this setting allows
        let fb = claim(&cert, "fallback-admissible");
        assert_eq!(fb["holds"], false, "{engine}");
        assert!(s(&fb["detail"]).contains("x = -1 is below its lower bound 1 by 2"));
        assert_verifies(&path);
        if engine != "milp" {
            assert_eq!(cert["optimal"], Value::Bool(true), "{engine}: {out}");
        }

        let dir = tmp();
        let (c, cert, path, out) = with_cert(&["synth", ALWAYS, "-q", "--engine", engine], &dir);
        assert_eq!(c, 1, "{engine}: {out}");
        assert_eq!(s(&cert["verdict"]), "no-plan", "{engine}");
        assert_eq!(s(&cert["fallback_admissibility"]), "always");
        assert_verifies(&path);
    }
}

#[test]
fn check_judges_the_same_plan_under_both_settings() {
    let dir = tmp();
    let plan = write(dir.path(), "plan.json", r#"{"leader": [["-1"]]}"#);
    let (c, cert, path, out) = with_cert(&["check", WHEN, &plan], &dir);
    assert_eq!(c, 0, "{out}");
    assert_eq!(s(&cert["verdict"]), "cooperative");
    assert!(
        out.contains("[not required] the fallback play stays in X"),
        "{out}"
    );
    assert_verifies(&path);

    let dir = tmp();
    let (c, cert, path, out) = with_cert(&["check", ALWAYS, &plan], &dir);
    assert_eq!(c, 1, "{out}");
    assert_eq!(s(&cert["verdict"]), "refuted");
    assert!(s(&cert["reason"]).contains("the fallback play leaves X at t = 1"));
    // every other condition is still evaluated: the plan would be cooperative
    assert_eq!(claim(&cert, "successful-response-exists")["holds"], true);
    assert_eq!(
        claim(&cert, "no-successful-response-breaks-leader")["holds"],
        true
    );
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1");
    assert!(
        out.contains("[fails] the fallback play stays in X"),
        "{out}"
    );
    assert_verifies(&path);
}

#[test]
fn a_played_fallback_must_stay_in_x_under_both_settings() {
    // uL = -2: no follower input keeps x in X, so none succeeds; the fallback is played
    // and leaves X
    let dir = tmp();
    let plan = write(dir.path(), "plan.json", r#"{"leader": [["-2"]]}"#);
    for problem in [WHEN, ALWAYS] {
        let (c, cert, path, out) = with_cert(&["check", problem, &plan], &dir);
        assert_eq!(c, 1, "{problem}: {out}");
        assert_eq!(s(&cert["verdict"]), "refuted");
        let sr = claim(&cert, "successful-response-exists");
        assert_eq!(sr["holds"], false);
        assert_eq!(sr["method"], "z3-unsat");
        assert_eq!(s(&sr["detail"]), "no admissible follower sequence exists");
        assert_eq!(claim(&cert, "fallback-admissible")["holds"], false);
        assert_verifies(&path);
    }
}

#[test]
fn the_follower_missing_its_task_by_rounding_is_stated_exactly() {
    // A plan of the paper's cooperative script: no follower response quite succeeds.
    let dir = tmp();
    let (c, cert, path, out) = with_cert(
        &[
            "check",
            "problems/paper/double_integrator_when_played.toml",
            "docs/paper-plans/cooperative_seed1.json",
            "--plan-format",
            "none",
        ],
        &dir,
    );
    assert_eq!(c, 1, "{out}");
    let at_most = claim(&cert, "follower-robustness-at-most");
    assert_eq!(s(&at_most["value"]), "-29/40000000000000000");
    assert_eq!(at_most["method"], "z3-unsat");
    let closest = claim(&cert, "follower-closest-response-robustness");
    assert_eq!(s(&closest["value"]), "-29/40000000000000000");
    assert!(closest["follower"].is_array());
    assert!(
        out.contains("follower robustness -29/40000000000000000 (≈ -7.3e-16)"),
        "{out}"
    );
    assert!(
        s(&cert["reason"]).contains("no successful response exists, so the fallback is played"),
        "{}",
        cert["reason"]
    );
    assert_verifies(&path);

    // a forged amount is rejected
    let mut forged = cert.clone();
    for c in forged["claims"].as_array_mut().unwrap() {
        if c["claim"] == "follower-closest-response-robustness" {
            c["value"] = Value::from("-1/40000000000000000");
        }
    }
    let f = write(dir.path(), "forged.json", &forged.to_string());
    assert_rejected(&f, "a forged closest-response robustness");
}

#[test]
fn a_forged_setting_is_rejected() {
    let dir = tmp();
    let (_, cert, _, _) = with_cert(&["synth", WHEN, "-q"], &dir);
    let mut forged = cert.clone();
    forged["fallback_admissibility"] = Value::from("always");
    let f = write(dir.path(), "forged.json", &forged.to_string());
    assert_rejected(&f, "the setting changed to always");
    // an old-style certificate without the field reads as "always": for this problem
    // that is another setting, so it is rejected too
    let mut old = cert;
    old.as_object_mut()
        .unwrap()
        .remove("fallback_admissibility");
    let f = write(dir.path(), "old.json", &old.to_string());
    assert_rejected(&f, "the setting left out");
}

#[test]
fn the_setting_is_read_and_a_typo_is_located() {
    let dir = tmp();
    let text = std::fs::read_to_string(WHEN)
        .unwrap()
        .replace("\"when-played\"", "\"whenplayed\"");
    let bad = write(dir.path(), "bad.toml", &text);
    let o = run(&["parse", &bad]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(
        err.contains("unknown fallback_admissibility `whenplayed`"),
        "{err}"
    );
    assert!(err.contains("bad.toml:"), "{err}");

    let o = run(&["parse", WHEN, "--json"]);
    assert_eq!(code(&o), 0);
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["fallback_admissibility"], "when-played");
    let o = run(&["parse", WHEN]);
    assert!(stdout(&o).contains("fallback play must stay in X: only when it is played"));
}

#[test]
fn certificate_snapshot_under_when_played() {
    let dir = tmp();
    let (_, _, path, _) = with_cert(&["synth", WHEN, "-q"], &dir);
    let text = std::fs::read_to_string(path).unwrap();
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("synth-when_played_1d", without_timings(&text));
    });
}

#[test]
fn plot_marks_a_fallback_play_that_is_not_played() {
    let dir = tmp();
    let (_, _, cert, _) = with_cert(&["synth", WHEN, "-q"], &dir);
    let svg = dir.path().join("p.svg").display().to_string();
    let o = run(&["plot", &cert, "-o", &svg]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("not played: may leave X"), "the legend");
    assert!(
        !text.contains("class=\"rejected\""),
        "the certificate verifies"
    );
}
