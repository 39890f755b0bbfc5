//! Snapshots of the parsed and printed paper specs and of `robustness --json` on the
//! shipped hand-made trace, whose values were computed by hand (see
//! `problems/paper/traces/hand.csv`: A1 visited at t = 5 with margin 1/2, A2 held over
//! 14..16 with margin 1, A3 visited at t = 22 with margin 3/4 → leader robustness 1/2;
//! the follower misses B1 by 2).

mod common;
use common::*;

use stackstl::problem::Problem;
use stackstl::stl::{parse, print};

#[test]
fn paper_specs_parse_and_print() {
    let mut out = String::new();
    for f in [
        "problems/paper/double_integrator.toml",
        "problems/paper/multi_agent.toml",
    ] {
        let p = Problem::load(std::path::Path::new(f)).unwrap();
        out.push_str(&format!("# {f}\n"));
        for (name, region) in &p.regions {
            out.push_str(&format!("region {name}: {}\n", print(region)));
        }
        for (who, spec) in [("leader", &p.leader), ("follower", &p.follower)] {
            let printed = print(&spec.formula);
            assert_eq!(
                parse(&printed).unwrap(),
                spec.formula,
                "round trip of {who} in {f}"
            );
            out.push_str(&format!(
                "{who}: {printed}\n  horizon {}, {} core nodes\n",
                spec.core.horizon(),
                spec.core.size()
            ));
        }
    }
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("paper-specs", out);
    });
}

#[test]
fn robustness_json_on_the_hand_trace() {
    let o = run(&[
        "robustness",
        "problems/paper/double_integrator.toml",
        "--trace",
        "problems/paper/traces/hand.csv",
        "--spec",
        "leader",
        "--json",
    ]);
    assert_eq!(code(&o), 0);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["satisfied"], true);
    assert_eq!(v["robustness"], "1/2");
    assert_eq!(v["horizon"], 25);
    let f = run(&[
        "robustness",
        "problems/paper/double_integrator.toml",
        "--trace",
        "problems/paper/traces/hand.csv",
        "--spec",
        "follower",
        "--json",
    ]);
    assert_eq!(code(&f), 1, "violated: exit 1");
    let fv: serde_json::Value = serde_json::from_str(&stdout(&f)).unwrap();
    assert_eq!(fv["robustness"], "-2");
    let g = run(&[
        "robustness",
        "problems/paper/double_integrator.toml",
        "--trace",
        "problems/paper/traces/hand.csv",
        "--formula",
        "G[14,16] A2",
        "--json",
    ]);
    let gv: serde_json::Value = serde_json::from_str(&stdout(&g)).unwrap();
    assert_eq!(gv["robustness"], "1");
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("robustness-hand-trace", stdout(&o) + &stdout(&f));
    });
}

#[test]
fn simulate_matches_the_checkers_view() {
    // the shipped antagonistic plan under the zero fallback: admissible, leader spec holds
    let o = run(&[
        "simulate",
        "problems/paper/double_integrator.toml",
        "problems/paper/plans/antagonistic.json",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["admissible"], true);
    assert_eq!(v["follower_source"], "fallback");
    assert_eq!(v["leader_spec"]["satisfied"], true);
    assert_eq!(v["leader_spec"]["robustness"], "1");
    assert_eq!(v["states"].as_array().unwrap().len(), 26);
    // and its JSON trace feeds `robustness`
    let dir = tmp();
    let trace = write(
        dir.path(),
        "t.json",
        &serde_json::json!({"states": v["states"]}).to_string(),
    );
    let r = run(&[
        "robustness",
        "problems/paper/double_integrator.toml",
        "--trace",
        &trace,
        "--json",
    ]);
    let rv: serde_json::Value = serde_json::from_str(&stdout(&r)).unwrap();
    assert_eq!(rv["robustness"], "1");
}
