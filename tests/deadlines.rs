//! `synth --timeout` through the binary (issue 22, items 4 and 5): a 5,000-atom
//! conjunction ends within its time limit (it ran past 60 s of a 10 s limit: a quadratic
//! robustness cap and an encoding built off the clock), and under `--solution auto` a
//! kind that finishes early leaves its unused time to the other.
//!
//! Wall times are bounded with generous slack (the machine is shared and loaded); the
//! slack documented in docs/DESIGN.md §5 is what cannot be interrupted.

mod common;

use std::time::{Duration, Instant};

use common::{code, json, run, stderr, stdout, tmp, write};

/// A 1-D problem whose leader spec is `F[0,2]` of a conjunction of `n` atoms; with
/// `distinct`, every atom has a coefficient of its own (`k·x ≥ −10k − 1`), so that no
/// simplification merges them and the run has to meet its deadline; else they are
/// `x ≥ −10 − k`, one bound on one expression.
fn conjunction(n: usize, distinct: bool) -> String {
    let atoms: Vec<String> = (1..=n)
        .map(|k| {
            if distinct {
                format!("{k}*x >= -{}", 10 * k + 1)
            } else {
                format!("x >= -{}", 9 + k)
            }
        })
        .collect();
    format!(
        r#"name = "xop"
horizon = 2
[system]
state = ["x"]
leader_inputs = ["uL"]
follower_inputs = ["uF"]
A = [[1]]
B_leader = [[1]]
B_follower = [[1]]
initial = [0]
[bounds]
state = {{ x = [-10, 10] }}
leader = {{ uL = [-1, 1] }}
follower = {{ uF = [-1, 1] }}
[leader]
spec = "F[0,2] ({})"
[follower]
spec = "F[2,2] x >= 2"
"#,
        atoms.join(" & ")
    )
}

/// `stackstl synth PROBLEM --timeout T -q` and its wall time.
fn timed(problem: &str, timeout: &str) -> (std::process::Output, Duration) {
    let t = Instant::now();
    let o = run(&["synth", problem, "--timeout", timeout, "-q"]);
    (o, t.elapsed())
}

#[test]
fn a_5000_atom_conjunction_ends_within_its_timeout() {
    let dir = tmp();
    let problem = write(dir.path(), "distinct.toml", &conjunction(5000, true));
    let (o, took) = timed(&problem, "10");
    // 10 s and at most a few seconds of what cannot be interrupted (about 1 s measured,
    // docs/BENCHMARKS.md "Long formulas"); it took 177 s before the fix
    assert!(took < Duration::from_secs(18), "took {took:?}");
    // a certified plan, or `unknown`: whichever the machine's load allowed
    assert!(matches!(code(&o), 0 | 3), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("verdict:"), "{out}");
    // a kind's seconds are never printed as `-0.00`
    assert!(!out.contains("-0.00"), "{out}");
}

#[test]
fn one_bound_on_one_expression_5000_times_is_solved_at_once() {
    // `x >= -10 & x >= -11 & ...`: the conjunction is its first atom, and the problem
    // (trivial) is solved and proven optimal well within the limit
    let dir = tmp();
    let problem = write(dir.path(), "same.toml", &conjunction(5000, false));
    let cert = dir.path().join("c.json").display().to_string();
    let t = Instant::now();
    let o = run(&["synth", &problem, "--timeout", "10", "-q", "-o", &cert]);
    let took = t.elapsed();
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    assert!(took < Duration::from_secs(8), "took {took:?}");
    let c = json(&cert);
    assert_eq!(c["verdict"], "cooperative", "{}", c["reason"]);
    assert_eq!(c["alternatives"]["cooperative"]["stop"], "optimal");
    assert_eq!(
        c["alternatives"]["cooperative"]["worst_case"]["cost"],
        "-12"
    );
}

/// The summary's `synth s` plus `verify s` of `kind` (the kind's time in its steps).
fn step_seconds(summary: &str, kind: &str) -> f64 {
    let row = summary
        .lines()
        .find(|l| l.starts_with(kind) && l.split_whitespace().nth(1).is_some())
        .unwrap_or_else(|| panic!("no {kind} row in {summary}"));
    let cols: Vec<&str> = row.split_whitespace().collect();
    // kind verdict iters robustness cost bound synth verify stop
    let n = cols.len();
    cols[n - 3].parse::<f64>().unwrap() + cols[n - 2].parse::<f64>().unwrap()
}

#[test]
fn a_kind_that_finishes_early_leaves_its_time_to_the_other() {
    // Case 1's cooperative run never closes its gap and runs to the limit; the
    // antagonistic one stops at a gap in a few seconds. The cooperative kind runs first,
    // is stopped by its half (10 s), and resumes with what the antagonistic kind left: its
    // time in its steps exceeds the half (with halves it stayed below 10 s).
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let t = Instant::now();
    let o = run(&[
        "synth",
        "problems/paper/double_integrator.toml",
        "--timeout",
        "20",
        "-q",
        "-o",
        &cert,
    ]);
    let took = t.elapsed();
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let c = json(&cert);
    assert_eq!(c["alternatives"]["antagonistic"]["stop"], "gap");
    assert_eq!(c["alternatives"]["cooperative"]["stop"], "timeout");
    let cooperative = step_seconds(&stdout(&o), "cooperative");
    let antagonistic = step_seconds(&stdout(&o), "antagonistic");
    assert!(
        cooperative > 12.0,
        "cooperative {cooperative} s, antagonistic {antagonistic} s, in {took:?}:\n{}",
        stdout(&o)
    );
    // and the whole run still ends at the limit
    assert!(took < Duration::from_secs(26), "took {took:?}");
}
