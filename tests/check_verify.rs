//! The exact checker (`stackstl check`) and the independent verifier (`stackstl verify`):
//! shipped plans on the paper's case study, hand-checked small problems, strictness at
//! μ = 0, unattained infima, and forged certificates.

mod common;
use common::*;

use serde_json::Value;

/// Checks `plan` (a file or inline JSON) on `problem`; returns (exit, certificate JSON).
fn check(problem: &str, plan: &str, extra: &[&str]) -> (i32, Value, String) {
    let (code, cert, out, _) = check_text(problem, plan, extra);
    (code, cert, out)
}

/// As [`check`], also returning the certificate's text.
fn check_text(problem: &str, plan: &str, extra: &[&str]) -> (i32, Value, String, String) {
    let dir = tmp();
    let plan_path = if plan.trim_start().starts_with('{') {
        write(dir.path(), "plan.json", plan)
    } else {
        plan.to_string()
    };
    let cert = dir.path().join("cert.json").display().to_string();
    let mut args = vec!["check", problem, &plan_path, "-o", &cert];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    let c = json(&cert);
    let text = std::fs::read_to_string(&cert).unwrap();
    assert_verifies(&cert);
    // keep the directory alive until verify ran
    drop(dir);
    (code(&o), c, stdout(&o), text)
}

fn s(v: &Value, path: &[&str]) -> String {
    let mut cur = v;
    for k in path {
        cur = &cur[*k];
    }
    cur.as_str()
        .map(str::to_string)
        .unwrap_or_else(|| cur.to_string())
}

#[test]
fn paper_plans_have_their_verdicts_and_snapshots() {
    for (name, verdict, exit) in [
        ("antagonistic", "antagonistic", 0),
        ("cooperative", "cooperative", 0),
        ("refuted", "refuted", 1),
    ] {
        let plan = format!("problems/paper/plans/{name}.json");
        let (code, cert, out, text) =
            check_text("problems/paper/double_integrator.toml", &plan, &[]);
        assert_eq!(code, exit, "{name}: {out}");
        assert_eq!(s(&cert, &["verdict"]), verdict);
        assert_eq!(
            s(&cert, &["solver", "version"]),
            "5.4.1",
            "the pinned Z3 (docs/DESIGN.md §8)"
        );
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("check-double-integrator-{name}"), without_timings(&text));
        });
    }
}

#[test]
fn paper_antagonistic_plan_meets_the_papers_cost() {
    let (_, cert, _) = check(
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/antagonistic.json",
        &[],
    );
    let cost = stackstl::rational::parse_rational(&s(&cert, &["worst_case", "cost"])).unwrap();
    assert!(
        cost <= stackstl::rational::rat(-9999, 10000),
        "cost {cost} above the paper's -0.9999"
    );
    assert_eq!(s(&cert, &["worst_case", "leader_robustness"]), "1");
}

#[test]
fn refuted_plan_has_a_replayable_counterexample() {
    let (_, cert, _) = check(
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/refuted.json",
        &[],
    );
    assert!(cert["counterexample"].is_array());
    // the diagnosis: the failed condition with the counterexample's exact leader
    // robustness and where it is decided, and the worst case over the best responses
    let breaks = claim(&cert, "no-successful-response-breaks-leader");
    assert_eq!(breaks["holds"], false);
    assert_eq!(breaks["method"], "exact-replay");
    assert_eq!(s(&breaks, &["value"]), "-443/800");
    assert!(
        s(&breaks, &["detail"]).contains("decided by `x >= 8` at t = 22"),
        "{breaks}"
    );
    assert_eq!(claim(&cert, "successful-response-exists")["holds"], true);
    let worst = s(&cert, &["worst_case", "leader_robustness"]);
    let worst = stackstl::rational::parse_rational(&worst).unwrap();
    assert!(worst <= stackstl::rational::parse_rational("-443/800").unwrap());
}

#[test]
fn small_problems_hand_checked() {
    // (problem, plan, verdict, worst-case robustness, cost, exit)
    let cases = [
        (
            "cooperative_1d",
            "[[0],[0]]",
            "cooperative",
            Some("1"),
            Some("-1"),
            0,
        ),
        (
            "cooperative_1d",
            "[[1],[0]]",
            "cooperative",
            Some("1"),
            Some("-99/100"),
            0,
        ),
        // uL sum < 0: no successful response; the zero fallback ends at x = -1/2 < 1
        (
            "cooperative_1d",
            "[[\"-1/2\"],[0]]",
            "refuted",
            None,
            None,
            1,
        ),
        (
            "antagonistic_1d",
            "[[-1],[-1]]",
            "antagonistic",
            Some("1"),
            Some("-1"),
            0,
        ),
        // the follower reaches x = 1/4 + 1/4 + 1/2 = 1: a success that breaks x <= -1
        (
            "antagonistic_1d",
            "[[\"1/4\"],[\"1/4\"]]",
            "refuted",
            None,
            None,
            1,
        ),
        (
            "chase_2d",
            "[[1],[1]]",
            "cooperative",
            Some("1"),
            Some("-1"),
            0,
        ),
        // x = 1; the worst success stops y at exactly 1: robustness 0, still satisfied
        (
            "chase_2d",
            "[[\"1/2\"],[\"1/2\"]]",
            "cooperative",
            Some("0"),
            Some("0"),
            0,
        ),
        ("chase_2d", "[[0],[\"1/2\"]]", "refuted", None, None, 1),
        ("no_plan_1d", "[[1]]", "refuted", None, None, 1),
    ];
    for (problem, plan, verdict, rho, cost, exit) in cases {
        let (code, cert, out) = check(
            &format!("problems/small/{problem}.toml"),
            &format!("{{\"leader\": {plan}}}"),
            &[],
        );
        let what = format!("{problem} {plan}: {out}");
        assert_eq!(code, exit, "{what}");
        assert_eq!(s(&cert, &["verdict"]), verdict, "{what}");
        if let Some(r) = rho {
            assert_eq!(s(&cert, &["worst_case", "leader_robustness"]), r, "{what}");
            assert_eq!(cert["worst_case"]["attained"], Value::Bool(true), "{what}");
        }
        if let Some(c) = cost {
            assert_eq!(s(&cert, &["worst_case", "cost"]), c, "{what}");
        }
    }
}

#[test]
fn adversarial_check_by_hand() {
    // x[2] <= -2 + 1/2 for every admissible follower: margin -1 - (-3/2) = 1/2
    let (code, cert, _) = check(
        "problems/small/antagonistic_1d.toml",
        "{\"leader\": [[-1],[-1]]}",
        &["--follower", "adversarial"],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert, &["verdict"]), "adversarial");
    assert_eq!(s(&cert, &["worst_case", "leader_robustness"]), "1/2");
    let (code, cert, _) = check(
        "problems/small/cooperative_1d.toml",
        "{\"leader\": [[1],[1]]}",
        &["--follower", "adversarial"],
    );
    assert_eq!(code, 1);
    assert_eq!(s(&cert, &["verdict"]), "refuted");
}

/// A one-step problem whose answers hinge on μ = 0: x[1] = uL + uF with uF ∈ [0, 1].
fn boundary(leader: &str, follower: &str) -> String {
    format!(
        r#"name = "boundary"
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
state = {{ x = [-5, 5] }}
leader = {{ u = [-1, 1] }}
follower = {{ w = [0, 1] }}
[leader]
spec = "{leader}"
[follower]
spec = "{follower}"
"#
    )
}

#[test]
fn strictness_at_zero_decides() {
    let dir = tmp();
    let plan = r#"{"leader": [[1]]}"#;
    // x[1] = 1 + w ∈ [1, 2]; every w succeeds; x <= 2 holds at w = 1 with robustness 0.
    let p = write(
        dir.path(),
        "ge.toml",
        &boundary("F[1,1] x <= 2", "F[1,1] x >= 0"),
    );
    let (code, cert, _) = check(&p, plan, &[]);
    assert_eq!((code, s(&cert, &["verdict"])), (0, "cooperative".into()));
    assert_eq!(s(&cert, &["worst_case", "leader_robustness"]), "0");
    // the strict x < 2 fails exactly at w = 1
    let p = write(
        dir.path(),
        "gt.toml",
        &boundary("F[1,1] x < 2", "F[1,1] x >= 0"),
    );
    let (code, cert, _) = check(&p, plan, &[]);
    assert_eq!((code, s(&cert, &["verdict"])), (1, "refuted".into()));
    assert_eq!(cert["counterexample"][0][0], Value::from("1"));
}

#[test]
fn unattained_infimum_is_marked() {
    let dir = tmp();
    // successes: w < 1, so x[1] ∈ [1, 2); leader robustness 2 - x ∈ (0, 1]: infimum 0, never attained
    let p = write(
        dir.path(),
        "inf.toml",
        &boundary("F[1,1] x <= 2", "F[1,1] x < 2"),
    );
    let (code, cert, _) = check(&p, r#"{"leader": [[1]]}"#, &[]);
    assert_eq!(code, 0);
    assert_eq!(s(&cert, &["worst_case", "leader_robustness"]), "0");
    assert_eq!(cert["worst_case"]["attained"], Value::Bool(false));
    let upper = stackstl::rational::parse_rational(&s(&cert, &["worst_case", "upper"])).unwrap();
    assert!(upper > stackstl::rational::int(0) && upper < stackstl::rational::rat(1, 100_000));
}

#[test]
fn emit_smt2_writes_the_queries() {
    let dir = tmp();
    let out = dir.path().join("smt");
    let o = run(&[
        "check",
        "problems/small/chase_2d.toml",
        "problems/paper/plans/../../small/chase_2d.toml",
        "--emit-smt2",
        out.to_str().unwrap(),
    ]);
    // the second argument is not a plan: bad input
    assert_eq!(code(&o), 2);
    let plan = write(dir.path(), "p.json", r#"{"leader": [[1],[1]]}"#);
    let o = run(&[
        "check",
        "problems/small/chase_2d.toml",
        &plan,
        "--emit-smt2",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let files: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert!(files.len() >= 3, "one file per query");
    for f in files {
        let text = std::fs::read_to_string(f.unwrap().path()).unwrap();
        assert!(text.starts_with("(set-logic QF_LRA)") && text.contains("(check-sat)"));
    }
}

#[test]
fn second_opinion_by_cvc5_is_recorded() {
    let dir = tmp();
    let plan = write(dir.path(), "p.json", r#"{"leader": [[0],[0]]}"#);
    let cert = dir.path().join("c.json").display().to_string();
    let out = dir.path().join("c2.json").display().to_string();
    assert_eq!(
        code(&run(&[
            "check",
            "problems/small/cooperative_1d.toml",
            &plan,
            "-o",
            &cert
        ])),
        0
    );
    let o = run(&["verify", &cert, "--second-opinion", "-o", &out]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let c = json(&out);
    for claim in c["claims"].as_array().unwrap() {
        let confirmed = claim["confirmed_by"].as_array().unwrap();
        if claim["method"] == "z3-unsat" {
            assert!(
                confirmed
                    .iter()
                    .any(|v| v.as_str().unwrap().starts_with("cvc5")),
                "{claim}"
            );
        } else {
            assert!(confirmed.is_empty());
        }
    }
}

/// The proofs of a synthesis certificate's bounds (issue 24) go to cvc5 as well: each is
/// a QF_LRA script it must parse and confirm (a unary `+` once made it reject them all).
#[test]
fn second_opinion_confirms_the_bound_proofs() {
    for problem in [
        "problems/small/chase_2d.toml",
        "problems/small/antagonistic_1d.toml",
        "problems/small/no_plan_1d.toml",
        "problems/tiny/until_1d.toml",
    ] {
        let dir = tmp();
        let cert = dir.path().join("c.json").display().to_string();
        let o = run(&["synth", problem, "-q", "--max-iters", "10", "-o", &cert]);
        assert!(matches!(code(&o), 0 | 1), "{problem}: {}", stderr(&o));
        let o = run(&["verify", &cert, "--second-opinion"]);
        assert_eq!(code(&o), 0, "{problem}: {}{}", stdout(&o), stderr(&o));
        let text = stdout(&o);
        let proofs: Vec<&str> = text
            .lines()
            .filter(|l| l.contains("-cost-at-least:") || l.contains("-no-plan:"))
            .collect();
        assert!(!proofs.is_empty(), "{problem}: {text}");
        for l in proofs {
            assert!(l.contains("[confirmed by cvc5"), "{problem}: {l}");
        }
    }
}

/// A valid certificate of `problem`/`plan`, as JSON.
fn valid(problem: &str, plan: &str) -> Value {
    check(problem, plan, &[]).1
}

fn forged(mut cert: Value, edit: impl FnOnce(&mut Value), why: &str) {
    edit(&mut cert);
    let dir = tmp();
    let p = write(
        dir.path(),
        "forged.json",
        &serde_json::to_string_pretty(&cert).unwrap(),
    );
    assert_rejected(&p, why);
}

#[test]
fn forged_certificates_are_rejected() {
    let coop = valid(
        "problems/small/cooperative_1d.toml",
        r#"{"leader": [[0],[0]]}"#,
    );
    let anta = valid(
        "problems/small/antagonistic_1d.toml",
        r#"{"leader": [[-1],[-1]]}"#,
    );
    let refuted = valid(
        "problems/small/antagonistic_1d.toml",
        r#"{"leader": [["1/4"],["1/4"]]}"#,
    );
    let nudge = |v: &mut Value, eps: &str| {
        let x = stackstl::rational::parse_rational(v.as_str().unwrap()).unwrap();
        *v = Value::from(stackstl::rational::format_rational(
            &(x + stackstl::rational::parse_rational(eps).unwrap()),
        ));
    };
    // the worst-case response nudged by 1e-9: its robustness no longer matches
    forged(
        coop.clone(),
        |c| nudge(&mut c["worst_case"]["response"][1][0], "1e-9"),
        "worst response nudged",
    );
    // a witness nudged by 1e-9 past U_F (uF <= 1)
    forged(
        coop.clone(),
        |c| c["follower_witness"][0][0] = Value::from("1000000001/1000000000"),
        "witness out of U_F",
    );
    // the leader plan nudged by 1e-9: the worst case changes
    forged(
        anta.clone(),
        |c| nudge(&mut c["leader_plan"][0][0], "1e-9"),
        "plan nudged",
    );
    // a flipped verdict
    forged(
        coop.clone(),
        |c| c["verdict"] = Value::from("antagonistic"),
        "verdict flipped",
    );
    forged(
        refuted.clone(),
        |c| c["verdict"] = Value::from("cooperative"),
        "refuted made cooperative",
    );
    // a better worst case than the truth: the UNSAT claim is false
    forged(
        coop.clone(),
        |c| {
            c["worst_case"]["leader_robustness"] = Value::from("2");
            c["worst_case"]["cost"] = Value::from("-2");
            for cl in c["claims"].as_array_mut().unwrap() {
                if cl["value"].is_string() {
                    cl["value"] = Value::from("2");
                }
            }
        },
        "robustness inflated",
    );
    // a cost that does not follow from effort and robustness
    forged(
        coop.clone(),
        |c| c["worst_case"]["cost"] = Value::from("-3/2"),
        "cost",
    );
    // a counterexample that does not violate: swap in the fallback (unsuccessful)
    forged(
        refuted.clone(),
        |c| c["counterexample"] = Value::from(vec![vec!["0"], vec!["0"]]),
        "counterexample swapped",
    );
    // the problem edited: SHA-256 mismatch
    forged(
        anta.clone(),
        |c| c["problem"]["sha256"] = Value::from("0".repeat(64)),
        "sha256",
    );
    // a claim's method changed to one that cannot back it
    forged(
        coop.clone(),
        |c| c["claims"][3]["method"] = Value::from("exact-replay"),
        "method",
    );
    // a claim removed
    forged(
        anta,
        |c| {
            c["claims"]
                .as_array_mut()
                .unwrap()
                .retain(|cl| cl["claim"] != "successful-response-exists");
        },
        "claim removed",
    );
}

#[test]
fn both_state_encodings_agree() {
    let cases = [
        (
            "problems/paper/double_integrator.toml",
            "problems/paper/plans/antagonistic.json",
        ),
        (
            "problems/paper/double_integrator.toml",
            "problems/paper/plans/cooperative.json",
        ),
        (
            "problems/paper/double_integrator.toml",
            "problems/paper/plans/refuted.json",
        ),
        (
            "problems/paper/multi_agent.toml",
            "problems/paper/plans/multi_agent_cooperative.json",
        ),
    ];
    for (problem, plan) in cases {
        let (ca, a, _) = check(problem, plan, &["--encoding", "affine"]);
        let (cs, b, _) = check(problem, plan, &["--encoding", "state-vars"]);
        assert_eq!(ca, cs, "{plan}");
        assert_eq!(a["verdict"], b["verdict"], "{plan}");
        assert_eq!(
            a["worst_case"]["leader_robustness"], b["worst_case"]["leader_robustness"],
            "{plan}"
        );
        assert_eq!(a["worst_case"]["cost"], b["worst_case"]["cost"], "{plan}");
    }
}

#[test]
fn check_timeout_is_unknown_never_a_guess() {
    let o = run(&[
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/cooperative.json",
        "--timeout",
        "0.000001",
        "--json",
    ]);
    assert_eq!(code(&o), 3, "{}{}", stdout(&o), stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["verdict"], "unknown");
    assert!(v["worst_case"].is_null());
    let o = run(&[
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/cooperative.json",
        "--timeout",
        "-1",
    ]);
    assert_eq!(code(&o), 2, "a negative timeout is bad input");
}

#[test]
fn an_exhausted_resource_limit_is_unknown() {
    // --rlimit: Z3's deterministic resource limit for every query; exhausted ⇒ unknown
    let o = run(&[
        "--rlimit",
        "1",
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/cooperative.json",
        "--json",
    ]);
    assert_eq!(code(&o), 3, "{}{}", stdout(&o), stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["verdict"], "unknown");
    // and a generous one changes nothing
    let o = run(&[
        "--rlimit",
        "4000000000",
        "check",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/cooperative.json",
    ]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn a_closure_point_that_no_response_approaches_is_not_reported() {
    // x[1] = w, w ∈ [0, 3], X: x ≤ 3. Follower: x > 3 ∨ x ≤ 1 — only x ≤ 1 is reachable,
    // but the closure (x ≥ 3 ∨ x ≤ 1) also contains x = 3. Leader: 5 − x ≥ 0, so the
    // true worst case is 4 at x = 1, not the closure's 2.
    let dir = tmp();
    let text = r#"name = "closure"
horizon = 1
[system]
state = ["x"]
leader_inputs = ["u"]
follower_inputs = ["w"]
A = [[0]]
B_leader = [[0]]
B_follower = [[1]]
initial = [0]
[bounds]
state = { x = ["-inf", 3] }
leader = { u = [0, 1] }
follower = { w = [0, 3] }
[leader]
spec = "F[1,1] 5 - x >= 0"
[follower]
spec = "F[1,1] (x > 3 | x <= 1)"
"#;
    let p = write(dir.path(), "closure.toml", text);
    let (code, cert, _) = check(&p, r#"{"leader": [[0]]}"#, &[]);
    assert_eq!(code, 0);
    assert_eq!(s(&cert, &["verdict"]), "cooperative");
    assert_eq!(s(&cert, &["worst_case", "leader_robustness"]), "4");
    assert_eq!(cert["worst_case"]["attained"], Value::Bool(true));
}

#[test]
fn a_lowered_unattained_infimum_is_rejected() {
    let dir = tmp();
    let p = write(
        dir.path(),
        "inf.toml",
        &boundary("F[1,1] x <= 2", "F[1,1] x < 2"),
    );
    let (_, cert, _) = check(&p, r#"{"leader": [[1]]}"#, &[]);
    assert_eq!(cert["worst_case"]["attained"], Value::Bool(false));
    // claim a lower worst case (-1) with a matching cost and claim values: the UNSAT
    // claims still hold (nothing is below -1), but the bracket no longer does
    let mut forged = cert.clone();
    forged["worst_case"]["leader_robustness"] = Value::from("-1");
    forged["worst_case"]["cost"] = Value::from("1");
    for cl in forged["claims"].as_array_mut().unwrap() {
        if cl["claim"] == "successful-robustness-at-least"
            || cl["claim"] == "successful-robustness-above"
        {
            cl["value"] = Value::from("-1");
        }
    }
    let f = write(
        dir.path(),
        "forged.json",
        &serde_json::to_string_pretty(&forged).unwrap(),
    );
    assert_rejected(&f, "infimum lowered");
}

/// A horizon-500 plan's worst case over the best responses is proven within a short
/// limit. With Z3's exact optimization over nlsat cells on (`z3opt`), the linear
/// minimization went into nlsat to certify an open supremum and took 13.7 s (over 10 s
/// past any limit at horizon 1,000, where no interrupt reaches); off, 1.3 s.
#[test]
fn a_long_plans_worst_case_is_proven_within_its_limit() {
    let dir = tmp();
    let n = 500;
    let problem = long_1d(
        dir.path(),
        "long.toml",
        n,
        &format!("G[0,{}] F[0,10] x >= -10", n - 10),
    );
    let plan = format!(r#"{{"leader": [{}]}}"#, vec![r#"["0"]"#; n].join(","));
    let (code, cert, out) = check(&problem, &plan, &["--timeout", "8"]);
    assert_eq!(code, 1, "{out}");
    // the follower may drive x to its bound -100 and hold it there: -90, proven
    assert_eq!(
        s(&cert, &["worst_case", "leader_robustness"]),
        "-90",
        "{out}"
    );
    assert_eq!(cert["worst_case"]["attained"], Value::Bool(true), "{out}");
    let bound = claim(&cert, "successful-robustness-at-least");
    assert_eq!(
        (&bound["holds"], &bound["method"]),
        (&Value::Bool(true), &Value::from("z3-unsat")),
        "{bound}"
    );
    assert_eq!(s(&bound, &["value"]), "-90");
    drop(dir);
}
