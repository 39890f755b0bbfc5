//! What the reports show of the answer (issue 22 items 1 and 2): the plan beside the play
//! that decides the verdict, where the leader's robustness is decided, the plays written
//! with the certificate (and re-checked by `verify`), certificates taken where a plan or
//! a follower sequence is expected, and the robustness signal over time.

mod common;
use common::*;

const COOP: &str = "problems/small/cooperative_1d.toml";
const DI: &str = "problems/paper/double_integrator.toml";

/// `synth` on the hand-checked 1-D problem: the certified plan uL = (0, 0) and the worst
/// best response uF = (1, 1), which ends at x[2] = 2 (robustness 1, decided at t = 2).
fn coop_certificate(dir: &std::path::Path) -> String {
    let cert = dir.join("c.json").display().to_string();
    let o = run(&["synth", COOP, "-q", "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    cert
}

#[test]
fn synth_shows_the_plan_beside_the_worst_play_and_where_it_is_decided() {
    let o = run(&["synth", COOP, "-q"]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    assert!(
        out.contains("plan and the worst-case play (the worst best response):"),
        "{out}"
    );
    let table: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("plan and"))
        .skip(1)
        .take(4)
        .map(str::trim_end)
        .collect();
    assert_eq!(
        table,
        [
            "  t  uL  uF  x",
            "  0   0   1  0",
            "  1   0   1  1",
            "  2          2"
        ]
    );
    assert!(
        out.contains("leader robustness on it: 1 (≈ 1.000000), decided by `x >= 1` at t = 2"),
        "{out}"
    );
    assert!(out.contains("other plays: witness, fallback"), "{out}");
}

#[test]
fn plan_formats_csv_json_and_none() {
    let csv = stdout(&run(&["synth", COOP, "-q", "--plan-format", "csv"]));
    assert!(csv.contains("play,t,uL,uF,x\n"), "{csv}");
    for row in [
        "worst-case,1,0,1,1\n",
        "worst-case,2,,,2\n",
        "fallback,2,,,0\n",
    ] {
        assert!(csv.contains(row), "{row} in {csv}");
    }
    let json = stdout(&run(&["synth", COOP, "-q", "--plan-format", "json"]));
    let start = json.find("{\n").unwrap();
    let end = json[start..].find("\n}\n").unwrap() + start + 2;
    let v: serde_json::Value = serde_json::from_str(&json[start..end]).unwrap();
    assert_eq!(v["plan"], serde_json::json!([["0"], ["0"]]));
    assert_eq!(
        v["plays"][0]["states"],
        serde_json::json!([["0"], ["1"], ["2"]])
    );
    let none = stdout(&run(&["synth", COOP, "-q", "--plan-format", "none"]));
    assert!(!none.contains("plan and the"), "{none}");
    assert!(
        none.contains("follower witness: a successful response"),
        "{none}"
    );
    let bad = run(&["synth", COOP, "-q", "--plan-format", "xml"]);
    assert_eq!(code(&bad), 2);
}

#[test]
fn the_certificate_writes_the_plays_and_verify_replays_them() {
    let dir = tmp();
    let cert = coop_certificate(dir.path());
    let v = json(&cert);
    let plays: Vec<&str> = v["plays"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["play"].as_str().unwrap())
        .collect();
    assert_eq!(plays, ["worst-case", "witness", "fallback"]);
    assert_eq!(
        v["plays"][2]["states"],
        serde_json::json!([["0"], ["0"], ["0"]])
    );
    assert_verifies(&cert);
    // a play whose states are not the plan's trajectory
    let mut forged = v.clone();
    forged["plays"][0]["states"][2][0] = "3".into();
    let f = write(dir.path(), "states.json", &forged.to_string());
    assert_rejected(&f, "a play's states are not the plan's trajectory");
    // a play that is not the sequence it names
    let mut forged = v.clone();
    forged["plays"][2]["follower"][0][0] = "1".into();
    let f = write(dir.path(), "follower.json", &forged.to_string());
    assert_rejected(&f, "a play's follower is not the recorded sequence");
    // the same play twice
    let mut forged = v;
    let first = forged["plays"][0].clone();
    forged["plays"].as_array_mut().unwrap().push(first);
    let f = write(dir.path(), "twice.json", &forged.to_string());
    assert_rejected(&f, "a play written twice");
}

#[test]
fn check_of_a_refuted_plan_shows_the_counterexample_and_where_it_fails() {
    let o = run(&["check", DI, "problems/paper/plans/refuted.json"]);
    assert_eq!(code(&o), 1);
    let out = stdout(&o);
    assert!(
        out.contains(
            "plan and the counterexample play (a successful response that breaks the leader spec):"
        ),
        "{out}"
    );
    // the table has a row per step, t = 0..=25, the states exact where they are short
    assert!(
        out.lines()
            .any(|l| l.trim_start().starts_with("0 ") && l.contains("-2.49")),
        "{out}"
    );
    assert!(
        out.lines().any(|l| l.trim_start().starts_with("25 ")),
        "{out}"
    );
    // the leader's A3 (x in [8, 10] at some t in 20..25) is missed by 443/800 at t = 22
    assert!(
        out.contains(
            "leader robustness on it: -443/800 (≈ -0.553750), decided by `x >= 8` at t = 22"
        ),
        "{out}"
    );
    assert!(out.contains("F[20,25] at t = 0"), "{out}");
}

#[test]
fn check_simulate_and_plot_take_a_certificate() {
    let dir = tmp();
    let cert = coop_certificate(dir.path());
    // check: the certificate's plan
    let o = run(&["check", COOP, &cert, "--plan-format", "none"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("verdict: cooperative"));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // a certificate of another problem is judged, with a warning
    let o = run(&[
        "check",
        "problems/small/antagonistic_1d.toml",
        &cert,
        "--plan-format",
        "none",
    ]);
    assert!(
        stderr(&o).contains("was made for the problem `cooperative-1d`"),
        "{}",
        stderr(&o)
    );
    // simulate: the deciding play by default, any play by name, a recorded candidate
    let o = run(&["simulate", COOP, &cert]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    assert!(out.contains("the certificate's worst-case"), "{out}");
    assert!(
        out.contains("leader spec: satisfied, robustness 1 "),
        "{out}"
    );
    let o = run(&["simulate", COOP, &cert, "--play", "fallback"]);
    assert!(stdout(&o).contains("leader spec: violated, robustness -1 "));
    let o = run(&["simulate", COOP, &cert, "--play", "candidate:1"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("the certificate's candidate:1"));
    // --follower may be a certificate too
    let plan = write(dir.path(), "plan.json", r#"{"leader": [[1], [0]]}"#);
    let o = run(&[
        "simulate",
        COOP,
        &plan,
        "--follower",
        &cert,
        "--play",
        "witness",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stdout(&o).lines().any(|l| l.trim() == "2  3"),
        "{}",
        stdout(&o)
    );
    // mistakes: a play that is not one, one the certificate lacks, --play without a certificate
    for (args, why) in [
        (vec!["--play", "witnes"], "is not a play"),
        (
            vec!["--play", "counterexample"],
            "has no `counterexample` play",
        ),
        (
            vec!["--play", "candidate:9"],
            "records 2 counterexamples, not 9",
        ),
    ] {
        let mut a = vec!["simulate", COOP, cert.as_str()];
        a.extend(args);
        let o = run(&a);
        assert_eq!(code(&o), 2, "{a:?}");
        assert!(stderr(&o).contains(why), "{a:?}: {}", stderr(&o));
    }
    let o = run(&["simulate", COOP, &plan, "--play", "witness"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("neither the plan nor --follower is a certificate"));
    // plot: a plan file is drawn as its check's certificate, given its problem
    let svg = dir.path().join("p.svg").display().to_string();
    let o = run(&["plot", &plan, "-o", &svg]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("give its problem with --problem"));
    let o = run(&["plot", &plan, "--problem", COOP, "-o", &svg]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn a_no_plan_certificate_is_not_a_plan() {
    let dir = tmp();
    let cert = dir.path().join("n.json").display().to_string();
    let o = run(&["synth", "problems/small/no_plan_1d.toml", "-q", "-o", &cert]);
    assert_eq!(code(&o), 1);
    assert!(json(&cert).get("plays").is_none());
    let o = run(&["check", "problems/small/no_plan_1d.toml", &cert]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("the certificate has no leader plan (its verdict is `no-plan`)"));
}

#[test]
fn robustness_signal_over_time_and_per_subformula() {
    let dir = tmp();
    let trace = write(dir.path(), "t.csv", "x\n0\n1\n2\n3\n");
    let f = "F[0,1] (x >= 1 & x <= 2)";
    let o = run(&[
        "robustness",
        COOP,
        "--trace",
        &trace,
        "--formula",
        f,
        "--signal",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // ρ(x ∈ [1, 2]) = -1, 0, 0, -1; F[0,1] of it: 0, 0, 0 (t = 3 is past the trace)
    assert_eq!(
        v["signals"][0]["robustness"],
        serde_json::json!(["0", "0", "0"])
    );
    assert_eq!(v["signals"].as_array().unwrap().len(), 1);
    assert_eq!(
        v["decided_by"].as_array().unwrap().last().unwrap()["what"],
        "x >= 1"
    );
    let o = run(&[
        "robustness",
        COOP,
        "--trace",
        &trace,
        "--formula",
        f,
        "--subformulas",
    ]);
    let out = stdout(&o);
    assert!(out.contains("  [2] x >= 1 & x <= 2\n"), "{out}");
    assert!(out.contains("  [4] x <= 2\n"), "{out}");
    let rows: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("  t  [1]"))
        .skip(1)
        .collect();
    assert_eq!(
        rows,
        [
            "  0    0   -1   -1    2",
            "  1    0    0    0    1",
            "  2    0    0    1    0",
            "  3        -1    2   -1"
        ]
    );
    assert!(out.contains("decided by `x >= 1` at t = 1"), "{out}");
}

/// A progress bound that falls below the best one so far says why; one that only rises
/// says nothing. (`problems/tiny/antagonistic_paths_1d.toml`'s strict atoms: the
/// combined step's optimum is an infimum whose value it only approaches.)
#[test]
fn a_falling_progress_bound_is_marked() {
    let o = run(&[
        "synth",
        "problems/tiny/antagonistic_paths_1d.toml",
        "--solution",
        "cooperative",
        "--max-iters",
        "6",
    ]);
    let err = stderr(&o);
    let marked: Vec<&str> = err.lines().filter(|l| l.contains("(falls: ")).collect();
    assert!(!marked.is_empty(), "{err}");
    assert!(
        marked.iter().all(|l| l.contains("bounds count from here")),
        "{err}"
    );
    let err = stderr(&run(&["synth", COOP]));
    assert!(err.contains("iteration   2"), "{err}");
    assert!(!err.contains("(falls: "), "{err}");
}

/// An antagonistic plan rests on the fallback play: that is the table shown, and what
/// `simulate` replays by default.
#[test]
fn an_antagonistic_plan_shows_its_fallback_play() {
    let dir = tmp();
    let cert = dir.path().join("a.json").display().to_string();
    let a = "problems/small/antagonistic_1d.toml";
    let o = run(&["synth", a, "-q", "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("plan and the fallback play (no successful response exists"),
        "{out}"
    );
    assert!(out.contains("decided by `x <= -1` at t = 2"), "{out}");
    let o = run(&["simulate", a, &cert]);
    assert!(
        stdout(&o).contains("the certificate's fallback"),
        "{}",
        stdout(&o)
    );
}
