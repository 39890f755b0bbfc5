//! Plans from floating-point solvers: JSON floats read as the decimals they print as, CSV
//! plans, violations stated with their exact size, and `check --snap TOL`, which judges
//! the plan with every entry replaced by the simplest rational within TOL beside the raw
//! one (`docs/paper-plans/`: plans the paper's published scripts produced with Gurobi).

mod common;
use common::*;

const DI: &str = "problems/paper/double_integrator.toml";
const FLOATS: &str = "docs/paper-plans/antagonistic_seed1_floats.json";
const COOP: &str = "problems/small/cooperative_1d.toml";

#[test]
fn a_float_plan_fails_by_its_rounding_and_the_failure_says_how_much() {
    let o = run(&["check", DI, FLOATS, "--plan-format", "none"]);
    assert_eq!(code(&o), 1);
    // vx[5] = 3 + 3/1250000000000000: the rounding of Gurobi's floats, exactly
    assert!(
        stdout(&o).contains(
            "vx = 3750000000000003/1250000000000000 is above its upper bound 3 by 3/1250000000000000 (≈ 2.4e-15)"
        ),
        "{}",
        stdout(&o)
    );
}

#[test]
fn snapping_undoes_the_rounding_and_both_verdicts_are_reported() {
    let dir = tmp();
    let cert = dir.path().join("snapped.json").display().to_string();
    let o = run(&["check", DI, FLOATS, "--snap", "1e-9", "-o", &cert]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("--snap 1/1000000000: each entry replaced"),
        "{out}"
    );
    assert!(
        out.contains("largest change ≈ 9.2e-10, at uly t = 20"),
        "{out}"
    );
    assert!(
        out.contains("  raw plan:     refuted — the fallback play leaves X at t = 5"),
        "{out}"
    );
    assert!(out.contains("  snapped plan: antagonistic — "), "{out}");
    // the certificate is the snapped plan's: simple rationals, and it verifies
    let v = json(&cert);
    assert_eq!(v["verdict"], "antagonistic");
    assert_eq!(v["leader_plan"][0][0], "71203/30000");
    assert_verifies(&cert);
    // the raw plan as written: the same numbers as the plan with quoted decimals
    let raw = run(&[
        "check",
        DI,
        "docs/paper-plans/antagonistic_seed1.json",
        "--json",
    ]);
    let floats = run(&["check", DI, FLOATS, "--json"]);
    let plan = |o: &std::process::Output| {
        serde_json::from_str::<serde_json::Value>(&stdout(o)).unwrap()["leader_plan"].clone()
    };
    assert_eq!(plan(&raw), plan(&floats));
    // a tolerance of 0 changes nothing
    let o = run(&["check", DI, FLOATS, "--snap", "0", "--plan-format", "none"]);
    assert_eq!(code(&o), 1);
    assert!(
        stdout(&o).contains("largest change ≈ 0.0e0"),
        "{}",
        stdout(&o)
    );
    for bad in ["-1", "tiny"] {
        let flag = format!("--snap={bad}");
        let o = run(&["check", DI, FLOATS, &flag]);
        assert_eq!(code(&o), 2, "{bad}");
        assert!(
            stderr(&o).contains("--snap must be a tolerance >= 0"),
            "{bad}"
        );
    }
}

#[test]
fn plans_may_be_csv() {
    let dir = tmp();
    // uL = (0, 0): the cooperative optimum (docs in the problem file)
    for (name, text) in [
        ("plain.csv", "uL\n0\n0\n"),
        ("timed.csv", "t,uL\n0,0\n1,0\n"),
        ("with_follower.csv", "uL,uF\n0,1\n0,1\n"),
    ] {
        let f = write(dir.path(), name, text);
        let o = run(&["check", COOP, &f, "--plan-format", "none"]);
        assert_eq!(code(&o), 0, "{name}: {}", stderr(&o));
        assert!(stdout(&o).contains("verdict: cooperative"), "{name}");
    }
    // simulate plays the CSV's own follower column
    let f = write(dir.path(), "f.csv", "uL,uF\n0,1\n0,1\n");
    let o = run(&["simulate", COOP, &f]);
    assert!(
        stdout(&o).contains("follower inputs: plan"),
        "{}",
        stdout(&o)
    );
    assert!(
        stdout(&o).lines().any(|l| l.trim() == "2  2"),
        "{}",
        stdout(&o)
    );
    for (text, why) in [
        ("uF\n1\n1\n", "the header lacks the leader inputs uL"),
        (
            "uL,v\n0,0\n",
            "`v` in the header is not a leader or follower input",
        ),
        ("uL\n0\nhalf\n", "half"),
        ("t,uL\n1,0\n2,0\n", "time column"),
    ] {
        let f = write(dir.path(), "bad.csv", text);
        let o = run(&["check", COOP, &f]);
        assert_eq!(code(&o), 2, "{text:?}");
        assert!(stderr(&o).contains(why), "{text:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("bad.csv:"), "located: {}", stderr(&o));
    }
}
