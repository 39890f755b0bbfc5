//! `stackstl synth` with the CEGIS engine: hand-checked small problems, the adversarial
//! baseline's conservatism, proven infeasibility, determinism, the paper's antagonistic
//! case, and certificate snapshots. Every certificate is re-checked by `verify`.

mod common;
use common::*;

use serde_json::Value;

/// Runs synth; returns (exit, certificate, certificate text, stdout).
fn synth(problem: &str, extra: &[&str]) -> (i32, Value, String, String) {
    let dir = tmp();
    let cert = dir.path().join("cert.json").display().to_string();
    let mut args = vec!["synth", problem, "-q", "-o", &cert];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    let text = std::fs::read_to_string(&cert).expect("synth writes its certificate");
    assert_verifies(&cert);
    (code(&o), json(&cert), text, stdout(&o))
}

fn s(v: &Value) -> String {
    v.as_str()
        .map(str::to_string)
        .unwrap_or_else(|| v.to_string())
}

#[test]
fn small_problems_reach_their_hand_derived_answers() {
    // (problem, verdict, worst-case robustness, cost, optimal proven)
    for (problem, verdict, rho, cost, optimal) in [
        ("antagonistic_1d", "antagonistic", "1", "-1", true),
        ("chase_2d", "cooperative", "1", "-1", true),
    ] {
        let (code, cert, text, out) = synth(&format!("problems/small/{problem}.toml"), &[]);
        assert_eq!(code, 0, "{problem}: {out}");
        assert_eq!(s(&cert["verdict"]), verdict, "{problem}");
        assert_eq!(
            s(&cert["worst_case"]["leader_robustness"]),
            rho,
            "{problem}"
        );
        assert_eq!(s(&cert["worst_case"]["cost"]), cost, "{problem}");
        assert_eq!(cert["optimal"], Value::Bool(optimal), "{problem}");
        assert_eq!(
            s(&cert["cost_bound"]),
            cost,
            "{problem}: the proven bound meets the value"
        );
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("synth-{problem}"), without_timings(&text));
        });
    }
}

#[test]
fn cooperative_1d_optimum_is_proven_by_moving_counterexamples() {
    // Every cooperative plan has worst-case robustness exactly 1 (DESIGN: the follower can
    // stop at x = 2). Refuted one fixed follower sequence at a time, CEGIS certifies plans
    // but cannot prove the optimum −1; counterexamples that move with the plan (their
    // tight rows kept tight) close the bound.
    let (code, cert, _, _) = synth(
        "problems/small/cooperative_1d.toml",
        &["--solution", "cooperative", "--max-iters", "8"],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert["verdict"]), "cooperative");
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1");
    assert_eq!(cert["optimal"], Value::Bool(true));
    assert!(cert["history"].as_array().unwrap().len() <= 3);

    let (code, cert, _, _) = synth(
        "problems/small/cooperative_1d.toml",
        &[
            "--solution",
            "cooperative",
            "--max-iters",
            "8",
            "--no-tracking",
            "--no-eager-kkt",
        ],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1");
    assert_eq!(cert["optimal"], Value::Bool(false));
    let history = cert["history"].as_array().unwrap();
    assert_eq!(history.len(), 8);
    assert!(
        history.iter().all(|h| h["broke"] == "cost-bound"),
        "each iteration finds a worse success"
    );
}

#[test]
fn antagonistic_infeasibility_is_proven() {
    // cooperative_1d: no successful response needs uL sum < 0, and then the fallback fails
    let (code, cert, _, _) = synth(
        "problems/small/cooperative_1d.toml",
        &["--solution", "antagonistic"],
    );
    assert_eq!(code, 1);
    assert_eq!(s(&cert["verdict"]), "no-plan");
    assert_eq!(cert["claims"][0]["claim"], "no-antagonistic-plan");
}

#[test]
fn no_plan_at_all_exits_1_with_the_reason() {
    let (code, cert, text, out) = synth("problems/small/no_plan_1d.toml", &[]);
    assert_eq!(code, 1, "{out}");
    assert_eq!(s(&cert["verdict"]), "no-plan");
    assert!(s(&cert["reason"]).contains("no cooperative or antagonistic plan exists"));
    assert!(cert["leader_plan"].is_null() && cert["worst_case"].is_null());
    // nothing was ever certified: no anytime figure
    assert!(
        cert["stats"].get("first_certified_ms").is_none(),
        "{}",
        cert["stats"]
    );
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("synth-no_plan_1d", without_timings(&text));
    });
}

#[test]
fn adversarial_baseline_is_more_conservative() {
    // chase_2d: the Stackelberg plan is certified (above); robust synthesis finds none.
    let (code, cert, _, _) = synth(
        "problems/small/chase_2d.toml",
        &["--follower", "adversarial"],
    );
    assert_eq!(code, 1);
    assert_eq!(s(&cert["verdict"]), "no-plan");
    // antagonistic_1d: both exist; the Stackelberg margin 1 beats the adversarial 1/2.
    let (code, cert, _, _) = synth(
        "problems/small/antagonistic_1d.toml",
        &["--follower", "adversarial"],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert["verdict"]), "adversarial");
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1/2");
}

#[test]
fn auto_reports_both_kinds_and_picks_the_cheaper() {
    let (_, cert, _, _) = synth("problems/small/antagonistic_1d.toml", &[]);
    let alt = &cert["alternatives"];
    assert_eq!(alt["cooperative"]["verdict"], "no-plan");
    assert_eq!(alt["antagonistic"]["verdict"], "antagonistic");
    assert_eq!(cert["verdict"], "antagonistic");
}

#[test]
fn same_seed_same_certificate() {
    let args = ["--samples", "3", "--seed", "7", "--max-iters", "5"];
    let (_, _, a, _) = synth("problems/small/cooperative_1d.toml", &args);
    let (_, _, b, _) = synth("problems/small/cooperative_1d.toml", &args);
    assert_eq!(without_timings(&a), without_timings(&b));
    let (_, c, _, _) = synth(
        "problems/small/cooperative_1d.toml",
        &["--samples", "3", "--seed", "8", "--max-iters", "5"],
    );
    let samples = |v: &Value| {
        v["counterexamples"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["broke"] == "initial-sample")
            .count()
    };
    assert_eq!(samples(&c), 3);
}

#[test]
fn paper_antagonistic_case_is_certified_below_the_papers_cost() {
    let (code, cert, text, _) = synth(
        "problems/paper/double_integrator.toml",
        &["--solution", "antagonistic"],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert["verdict"]), "antagonistic");
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1");
    let cost = stackstl::rational::parse_rational(&s(&cert["worst_case"]["cost"])).unwrap();
    assert!(cost <= stackstl::rational::rat(-9999, 10000), "cost {cost}");
    // the proven bound: no antagonistic plan has margin above 1
    assert_eq!(s(&cert["cost_bound"]), "-1");
    // deterministic: a second run gives the same certificate, byte for byte but timings
    let (_, _, again, _) = synth(
        "problems/paper/double_integrator.toml",
        &["--solution", "antagonistic"],
    );
    assert_eq!(without_timings(&text), without_timings(&again));
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("synth-double-integrator-antagonistic", without_timings(&text));
    });
}

#[test]
fn timeout_gives_unknown_with_the_plan_uncertified() {
    let o = run(&[
        "synth",
        "problems/paper/double_integrator.toml",
        "--solution",
        "cooperative",
        "--timeout",
        "0.001",
        "-q",
    ]);
    assert_eq!(code(&o), 3, "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("verdict: unknown"));
}

#[test]
fn auto_splits_the_time_limit_between_the_kinds() {
    // Case 1's cooperative run without eager KKT candidates does not close its gap within
    // the limit; with the limit split, the antagonistic run still gets its share and
    // `auto` returns its (cheaper) plan.
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&[
        "synth",
        "problems/paper/double_integrator.toml",
        // 10 s each: the cooperative kind's first certified plan takes about 2.4 s alone
        // and the antagonistic run about 1.5 s; with 6 s each, both ran out when a load
        // of 5 shared the two cores
        "--timeout",
        "20",
        "--no-eager-kkt",
        "-q",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let c = json(&cert);
    assert_eq!(c["verdict"], "antagonistic", "{}", c["reason"]);
    assert_eq!(c["alternatives"]["cooperative"]["stop"], "timeout");
    // the cooperative kind ran first and certified a plan before its share ran out (a
    // plan judged, not a time compared: on a busy machine the times stretch)
    assert_eq!(
        c["alternatives"]["cooperative"]["verdict"], "cooperative",
        "{}",
        c["alternatives"]["cooperative"]
    );
    assert!(c["stats"]["first_certified_ms"].as_u64().is_some());
    assert_verifies(&cert);
}

/// The pursuit family at horizon `n`, written to `dir`.
fn pursuit(dir: &std::path::Path, n: usize) -> String {
    let text = std::fs::read_to_string("problems/scaling/pursuit_di.toml").unwrap();
    let text = stackstl::bench::at_horizon(&text, n).unwrap();
    write(dir, &format!("pursuit_h{n}.toml"), &text)
}

#[test]
fn moving_counterexamples_prove_the_pursuit_optimum() {
    // The follower's worst response moves with the plan (it stays level with the leader):
    // fixed candidates are dodged one at a time, a counterexample that keeps its tight rows
    // tight is not. qe proves the optimum 1/8 (docs/BENCHMARKS.md).
    let dir = tmp();
    let problem = pursuit(dir.path(), 8);
    let (code, cert, _, _) = synth(
        &problem,
        &[
            "--solution",
            "cooperative",
            "--max-iters",
            "10",
            "--no-robust-step",
        ],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1/8");
    assert_eq!(
        cert["optimal"],
        Value::Bool(true),
        "proven: bound and value meet"
    );
    let (_, fixed, _, _) = synth(
        &problem,
        &[
            "--solution",
            "cooperative",
            "--max-iters",
            "10",
            "--no-robust-step",
            "--no-tracking",
            "--no-eager-kkt",
        ],
    );
    assert_eq!(
        fixed["optimal"],
        Value::Bool(false),
        "fixed candidates alone do not close the gap in 10 iterations"
    );
}

#[test]
fn robust_step_finds_the_pursuit_optimum_where_the_reach_alone_cannot() {
    // Over all of U_F the follower could run away from the leader (no robust plan); the
    // follower's own task (stay level, never ahead) and the velocity bounds pin it: the
    // Lagrangian bounds of its path give the optimal plan on the first iteration.
    let dir = tmp();
    let problem = pursuit(dir.path(), 16);
    let (code, cert, _, _) = synth(
        &problem,
        &[
            "--solution",
            "cooperative",
            "--max-iters",
            "1",
            "--no-tracking",
        ],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "1/8");
    assert!(
        cert["history"][0]["robust"].is_string(),
        "the robust step's plan is the certified one"
    );
}

#[test]
fn paper_cooperative_case_is_certified_below_the_papers_cost() {
    // Table I: −0.3613. The robust step's plan on the first iteration (47/128 margin).
    let (code, cert, _, _) = synth(
        "problems/paper/double_integrator.toml",
        &["--solution", "cooperative", "--max-iters", "1"],
    );
    assert_eq!(code, 0);
    assert_eq!(s(&cert["verdict"]), "cooperative");
    let cost = stackstl::rational::parse_rational(&s(&cert["worst_case"]["cost"])).unwrap();
    assert!(
        cost <= stackstl::rational::parse_rational("-0.3613").unwrap(),
        "certified cost {cost}"
    );
    let (_, plain, _, _) = synth(
        "problems/paper/double_integrator.toml",
        &[
            "--solution",
            "cooperative",
            "--max-iters",
            "1",
            "--no-robust-step",
        ],
    );
    let plain = stackstl::rational::parse_rational(&s(&plain["worst_case"]["cost"])).unwrap();
    assert!(plain > cost, "without the robust step: {plain}");
}

#[test]
fn a_run_that_stops_improving_stops_with_its_bound_proven() {
    // Case 1 cooperative improves on iteration 1 only (the robust step's 47/128; without
    // eager KKT candidates the relaxation's bound stays at 607/1600 until the stall's).
    let case1 = |max_iters: &str, patience: &str| {
        let extra = [
            "--solution",
            "cooperative",
            "--max-iters",
            max_iters,
            "--patience",
            patience,
            "--no-eager-kkt",
        ];
        synth("problems/paper/double_integrator.toml", &extra)
    };
    // with patience 1 it stalls after iteration 2; the end-game adds the KKT candidate of
    // the worst response and runs iteration 3, whose bound is 47/128, the certified
    // margin: the margin optimum is attained, proven, and the run stops there (the effort
    // term is the gap left)
    let (code, cert, _, out) = case1("4", "1");
    assert_eq!(code, 0);
    assert_eq!(s(&cert["verdict"]), "cooperative");
    assert_eq!(cert["history"].as_array().unwrap().len(), 3, "{out}");
    assert!(out.contains("  gap\n"), "{out}");
    assert_eq!(cert["margin_optimal"], Value::Bool(true));
    assert_eq!(s(&cert["cost_bound"]), "-47/128");
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "47/128");
    assert_eq!(cert["optimal"], Value::Bool(false));
    // the same stall on the last allowed iteration is a stall too, its bound proven (no
    // iteration is left for the end-game)
    let (_, cert, _, out) = case1("2", "1");
    assert!(
        out.contains("stalled: no better cost or bound in 1 iteration(s)"),
        "{out}"
    );
    assert_eq!(s(&cert["cost_bound"]), "-607/1600");
    // patience 0: to the iteration limit; and a patience at usize's top waits (no
    // overflow into an early stop)
    for patience in ["0".to_string(), usize::MAX.to_string()] {
        let (code, cert, _, out) = case1("2", &patience);
        assert_eq!(code, 0);
        assert_eq!(cert["history"].as_array().unwrap().len(), 2, "{out}");
        assert!(out.contains("iteration-limit"), "{out}");
    }
}

#[test]
fn case1s_margin_optimum_is_proven_by_the_default_run() {
    // The KKT candidate of iteration 1's worst response (the follower's least x at t = 9
    // on its path) is added at once: iteration 2's bound is 47/128, the robust step's
    // certified margin, so the margin optimum is attained and proven, and the run stops
    // (the effort term is the gap left, so the cost is not proven optimal).
    let (code, cert, _, out) = synth(
        "problems/paper/double_integrator.toml",
        &["--solution", "cooperative"],
    );
    assert_eq!(code, 0, "{out}");
    assert_eq!(cert["history"].as_array().unwrap().len(), 2, "{out}");
    assert_eq!(s(&cert["worst_case"]["leader_robustness"]), "47/128");
    assert_eq!(s(&cert["margin_bound"]), "47/128");
    assert_eq!(cert["margin_optimal"], Value::Bool(true));
    assert_eq!(s(&cert["cost_bound"]), "-47/128");
    assert_eq!(cert["optimal"], Value::Bool(false));
    let facts = cert["proofs"][0]["facts"].as_array().unwrap();
    assert_eq!(
        facts.iter().filter(|f| f["fact"] == "kkt").count(),
        1,
        "{out}"
    );
    assert!(
        out.contains(
            "margin: optimal, 47/128 (≈ 0.367188) (proven: no plan's worst case is higher)"
        ),
        "{out}"
    );
}

#[test]
fn a_kkt_block_does_not_send_z3s_optimizer_into_nonlinear_arithmetic() {
    // With seed 8's samples, iteration 1 adds a KKT candidate; Z3 5.4.1's search for a
    // certificate of an unbounded objective then went into nonlinear arithmetic and never
    // came back (the relaxation's optimizers now turn it off). Under --timeout the run
    // would end with exit 3 instead of this proof.
    let (code, cert, _, out) = synth(
        "problems/small/cooperative_1d.toml",
        &[
            "--samples",
            "3",
            "--seed",
            "8",
            "--max-iters",
            "5",
            "--timeout",
            "30",
        ],
    );
    assert_eq!(code, 0, "{out}");
    assert_eq!(cert["optimal"], Value::Bool(true), "{out}");
    assert_eq!(s(&cert["cost_bound"]), "-1");
}

/// The loop's two state encodings (`--encoding`; variables are the default from horizon
/// 1,000 on, where affine substitution's memory grows with the square of the horizon)
/// certify the same verdicts, worst cases and proven bounds, and `verify` accepts both:
/// with state variables the relaxation's plays carry the dynamics as equalities, the
/// robust step's LP holds them as equality rows, and an empty path's projection
/// eliminates the play's states with the follower's inputs. `qe`'s quantified formula
/// too: its response's state variables bound under the `∀` with its inputs.
#[test]
fn both_state_encodings_certify_the_same_answers() {
    let dir = tmp();
    let pursuit = pursuit(dir.path(), 16);
    for problem in [
        "problems/small/antagonistic_1d.toml",
        "problems/small/chase_2d.toml",
        "problems/small/cooperative_1d.toml",
        "problems/small/no_plan_1d.toml",
        pursuit.as_str(),
    ] {
        for engine in ["cegis", "qe"] {
            if engine == "qe" && problem == pursuit {
                continue; // qe does not decide pursuit_di at N = 16 in the test's time
            }
            let affine = synth(problem, &["--engine", engine, "--encoding", "affine"]);
            let vars = synth(problem, &["--engine", engine, "--encoding", "state-vars"]);
            let what = format!("{problem} ({engine})");
            assert_eq!(affine.0, vars.0, "{what}: {}\n{}", affine.3, vars.3);
            for key in ["verdict", "cost_bound", "optimal", "margin_bound"] {
                assert_eq!(affine.1[key], vars.1[key], "{what}: {key}");
            }
            for key in ["leader_robustness", "cost"] {
                assert_eq!(
                    affine.1["worst_case"][key], vars.1["worst_case"][key],
                    "{what}: {key}"
                );
            }
        }
    }
}
