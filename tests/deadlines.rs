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
    // Case 1's cooperative run without eager KKT candidates does not close its gap within
    // the limit; the antagonistic one stops at a gap in a few seconds. The cooperative kind runs first,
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
        "--no-eager-kkt",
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

/// A kind's outcome with only its clock set: `elapsed`, when its first plan was certified,
/// and where its share stopped it before it resumed.
fn clocked(
    kind: stackstl::game::Kind,
    elapsed: u64,
    first: Option<u64>,
    suspended: Option<(u64, u64)>,
) -> stackstl::cegis::Outcome {
    let ms = Duration::from_millis;
    stackstl::cegis::Outcome {
        kind,
        stop: stackstl::cegis::Stop::Timeout,
        best: None,
        best_iteration: None,
        last_plan: None,
        proven_bound: None,
        proven_margin: None,
        proven_facts: 0,
        history: Vec::new(),
        counterexamples: Vec::new(),
        disagreements: Vec::new(),
        engine: stackstl::cegis::EngineName::Cegis,
        candidates: Vec::new(),
        facts: Vec::new(),
        elapsed: ms(elapsed),
        first_certified: first.map(ms),
        suspended: suspended.map(|(a, w)| (ms(a), ms(w))),
    }
}

#[test]
fn a_resumed_kind_keeps_its_first_plan_on_the_runs_clock() {
    use stackstl::game::Kind::{Antagonistic, Cooperative};
    use stackstl::synth::{Solution, SynthRun};
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper/double_integrator.toml"
    ))
    .unwrap();
    let p = stackstl::problem::Problem::from_toml("double_integrator.toml", &text).unwrap();
    let first = |outcomes| {
        let run = SynthRun::from_outcomes(Solution::Auto, outcomes, Vec::new(), Duration::ZERO);
        stackstl::certificate::from_run(&p, &run)
            .stats
            .first_certified_ms
    };
    // the cooperative kind: 10 s to its share's end, then 3 s waiting for the
    // antagonistic kind, then 7 s more (17 s of its own); its first plan at its 12th
    // second came at the run's 15th
    let late = clocked(Cooperative, 17_000, Some(12_000), Some((10_000, 3_000)));
    let quick = clocked(Antagonistic, 3_000, None, None);
    assert_eq!(first(vec![late, quick.clone()]), Some(15_000));
    // a plan before the share's end is where it was
    let early = clocked(Cooperative, 17_000, Some(4_000), Some((10_000, 3_000)));
    assert_eq!(first(vec![early, quick]), Some(4_000));
    // the antagonistic kind started where the cooperative one's share ended (10 s), not
    // at its end (17 s)
    let none = clocked(Cooperative, 17_000, None, Some((10_000, 3_000)));
    let found = clocked(Antagonistic, 3_000, Some(2_000), None);
    assert_eq!(first(vec![none, found]), Some(12_000));
}
