//! stlpy's benchmarks (reach-avoid, narrow passage, either-or, multitarget, door puzzle),
//! converted by `scripts/stlpy_convert.py` into plain-synthesis problems under
//! `problems/stlpy/`: each engine's exact answer, the unsatisfiable ones' least-violating
//! plans with proven bounds, every certificate verified. The short horizons run here; the
//! examples' full sizes are `#[ignore]`d and run by `make soak` (docs/BENCHMARKS.md
//! "stlpy's benchmarks" has the times, and the cross-check against stlpy's own robustness
//! function).

mod common;
use common::*;

use serde_json::Value;

/// (problem, worst-case robustness, whether a plan meets the spec)
const SHORT: &[(&str, &str, bool)] = &[
    ("reach_avoid_t10", "1/2", true),
    ("narrow_passage_t15", "2/5", true),
    ("either_or_t13_d2", "1/3", true),
    (
        "multitarget_t10",
        "-24730563317123627/25000000000000000",
        false,
    ),
    ("door_puzzle_t10_p1", "-91/40", false),
];

const FULL: &[(&str, &str, bool)] = &[
    ("narrow_passage_t25", "2/5", true),
    ("either_or_t20_d5", "1/2", true),
    ("multitarget_t25", "999999999999999/2000000000000000", true),
    ("door_puzzle_t25_p2", "2/5", true),
];

fn s(v: &Value) -> String {
    v.as_str()
        .map(str::to_string)
        .unwrap_or_else(|| v.to_string())
}

/// Synthesizes `name` with `engine` (and `--least-violating`), checks the exact answer
/// and the proof, and verifies the certificate.
fn solve(name: &str, rho: &str, feasible: bool, engine: &str) {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let problem = format!("problems/stlpy/{name}.toml");
    let o = run(&[
        "synth",
        &problem,
        "--engine",
        engine,
        "--least-violating",
        "-q",
        "-o",
        &cert,
    ]);
    let want = if feasible { 0 } else { 1 };
    assert_eq!(code(&o), want, "{name} {engine}: {}", ctx(&o));
    let c = json(&cert);
    assert_eq!(s(&c["solution"]), "plain", "{name}");
    let (w, optimal) = if feasible {
        assert_eq!(s(&c["verdict"]), "cooperative", "{name} {engine}");
        (&c["worst_case"], &c["optimal"])
    } else {
        assert_eq!(s(&c["verdict"]), "no-plan", "{name} {engine}");
        let lv = &c["least_violating"];
        (&lv["worst_case"], &lv["optimal"])
    };
    assert_eq!(
        s(&w["leader_robustness"]),
        rho,
        "{name} {engine}: {}",
        ctx(&o)
    );
    assert_eq!(
        optimal,
        &Value::Bool(true),
        "{name} {engine}: proven optimal"
    );
    if engine == "milp" {
        assert_eq!(
            c["milp"]["disagreements"],
            serde_json::json!([]),
            "{name}: HiGHS and the exact checks agree"
        );
    }
    assert_verifies(&cert);
}

#[test]
fn short_horizons_cegis() {
    for (name, rho, feasible) in SHORT {
        solve(name, rho, *feasible, "cegis");
    }
}

#[test]
fn short_horizons_milp() {
    for (name, rho, feasible) in SHORT {
        solve(name, rho, *feasible, "milp");
    }
}

#[test]
#[ignore = "the examples' full sizes: make soak"]
fn full_sizes_cegis() {
    for (name, rho, feasible) in FULL {
        solve(name, rho, *feasible, "cegis");
    }
}

#[test]
#[ignore = "the examples' full sizes: make soak"]
fn full_sizes_milp() {
    for (name, rho, feasible) in FULL {
        solve(name, rho, *feasible, "milp");
    }
}
