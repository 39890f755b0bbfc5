//! Cross-engine agreement on every hand-checkable problem (`problems/small`,
//! `problems/tiny`): the `qe` engine's verdict and proven-optimal margin, the CEGIS
//! engine's certified value, and the value derived by hand in each file's description
//! all agree. Every certificate passes `verify`.

mod common;
use common::*;

use serde_json::Value;
use stackstl::rational::{parse_rational, Rat};

/// (problem, verdict of `auto`, its optimal worst-case margin, adversarial optimum)
const CASES: &[(&str, &str, Option<&str>, Option<&str>)] = &[
    ("small/cooperative_1d", "cooperative", Some("1"), None),
    (
        "small/antagonistic_1d",
        "antagonistic",
        Some("1"),
        Some("1/2"),
    ),
    ("small/chase_2d", "cooperative", Some("1"), None),
    ("small/no_plan_1d", "no-plan", None, None),
    ("tiny/reach_1d", "antagonistic", Some("1"), Some("0")),
    ("tiny/always_1d", "cooperative", Some("3/2"), Some("3/2")),
    (
        "tiny/strict_infimum_1d",
        "cooperative",
        Some("2"),
        Some("2"),
    ),
    ("tiny/two_agents_2d", "cooperative", Some("1/2"), None),
    ("tiny/until_1d", "cooperative", Some("0"), Some("0")),
];

fn synth(problem: &str, extra: &[&str]) -> Value {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let mut args = vec!["synth", problem, "-q", "-o", &cert, "--max-iters", "30"];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(
        matches!(code(&o), 0 | 1),
        "{problem} {extra:?}: {}{}",
        stdout(&o),
        stderr(&o)
    );
    assert_verifies(&cert);
    json(&cert)
}

fn rat(v: &Value) -> Rat {
    parse_rational(v.as_str().unwrap_or_else(|| panic!("not a rational: {v}"))).unwrap()
}

#[test]
fn qe_cegis_and_hand_values_agree() {
    for (name, verdict, margin, _) in CASES {
        let problem = format!("problems/{name}.toml");
        let qe = synth(&problem, &["--engine", "qe"]);
        assert_eq!(qe["verdict"], *verdict, "{name}: qe verdict");
        let cegis = synth(&problem, &[]);
        assert_eq!(cegis["verdict"], *verdict, "{name}: cegis verdict");
        let Some(m) = margin else { continue };
        let m = parse_rational(m).unwrap();
        // qe: the optimum, proven (bracket closed)
        assert_eq!(rat(&qe["margin_bracket"]["lo"]), m, "{name}: qe optimum");
        assert_eq!(
            rat(&qe["margin_bracket"]["hi"]),
            m,
            "{name}: qe proves nothing larger"
        );
        assert_eq!(
            rat(&qe["worst_case"]["leader_robustness"]),
            m,
            "{name}: qe's plan is certified at the optimum"
        );
        // cegis: certified, never above the optimum; the same where it proves optimality
        let c = rat(&cegis["worst_case"]["leader_robustness"]);
        assert!(
            c <= m,
            "{name}: cegis certified {c} above the proven optimum {m}"
        );
        if cegis["optimal"] == Value::Bool(true) {
            assert_eq!(c, m, "{name}: cegis says optimal");
        }
    }
}

#[test]
fn adversarial_baselines_agree() {
    for (name, _, _, adversarial) in CASES {
        let problem = format!("problems/{name}.toml");
        let qe = synth(&problem, &["--engine", "qe", "--follower", "adversarial"]);
        let cegis = synth(&problem, &["--follower", "adversarial"]);
        match adversarial {
            None => {
                assert_eq!(qe["verdict"], "no-plan", "{name}: qe adversarial");
                assert_eq!(cegis["verdict"], "no-plan", "{name}: cegis adversarial");
            }
            Some(m) => {
                let m = parse_rational(m).unwrap();
                assert_eq!(qe["verdict"], "adversarial", "{name}");
                assert_eq!(
                    rat(&qe["margin_bracket"]["lo"]),
                    m,
                    "{name}: qe adversarial optimum"
                );
                assert!(
                    rat(&cegis["worst_case"]["leader_robustness"]) <= m,
                    "{name}"
                );
            }
        }
    }
}

#[test]
fn qe_strategies_agree_on_the_tiny_problems() {
    for name in ["tiny/always_1d", "tiny/two_agents_2d", "small/chase_2d"] {
        let problem = format!("problems/{name}.toml");
        let a = synth(&problem, &["--engine", "qe", "--qe-strategy", "qsat"]);
        for strategy in ["qe", "mbqi"] {
            let b = synth(&problem, &["--engine", "qe", "--qe-strategy", strategy]);
            assert_eq!(a["verdict"], b["verdict"], "{name} {strategy}");
            assert_eq!(
                a["margin_bracket"], b["margin_bracket"],
                "{name} {strategy}"
            );
        }
    }
}

/// A wrong `unsat` from a quantifier procedure (Z3 issues #4175, #6946, #2975, #7376 are
/// such bugs; their formulas are in `tests/z3_regressions.rs`) must not become a passing
/// certificate: forge exactly that — a `no-plan` certificate claiming the exists-forall
/// formula unsatisfiable for a problem that has plans — and `verify`, which re-derives
/// the claim with its own encoding and MBQI, rejects it.
#[test]
fn a_wrong_quantified_unsat_is_rejected() {
    let qe = synth(
        "problems/tiny/always_1d.toml",
        &["--engine", "qe", "--solution", "antagonistic"],
    );
    // always_1d has no antagonistic plan (the follower always succeeds): a genuine no-plan
    assert_eq!(qe["verdict"], "no-plan");
    let mut forged = qe.clone();
    forged["solution"] = Value::from("cooperative");
    forged["claims"][0]["claim"] = Value::from("no-cooperative-plan-quantified");
    forged["claims"][0]["statement"] = Value::from("forged");
    let dir = tmp();
    let p = write(
        dir.path(),
        "forged.json",
        &serde_json::to_string_pretty(&forged).unwrap(),
    );
    assert_rejected(&p, "a cooperative plan exists");
}

/// `--engine qe` reports each query on stderr as it is answered (one line per query, as
/// the loop engines report iterations), and `-q` silences it; the summary's table has the
/// same columns for every engine.
#[test]
fn qe_reports_its_queries_as_progress() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let args = [
        "synth",
        "problems/small/chase_2d.toml",
        "--engine",
        "qe",
        "-o",
        &cert,
    ];
    let o = run(&args);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let c = json(&cert);
    let queries = c["bisection"]
        .as_array()
        .expect("the bisection's queries")
        .len();
    let err = stderr(&o);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| {
            l.starts_with("[cooperative] query: ") || l.starts_with("[antagonistic] query: ")
        })
        .collect();
    assert_eq!(lines.len(), queries, "{err}");
    assert!(lines[0].contains("any plan? — sat"), "{}", lines[0]);
    assert!(
        lines
            .iter()
            .any(|l| l.contains("its plan certified at margin 1.000000")),
        "{lines:?}"
    );
    let out = stdout(&o);
    assert!(out.contains("synth s  verify s  stop"), "{out}");
    assert!(out.contains("converged"), "{out}");
    let mut quiet = args.to_vec();
    quiet.push("-q");
    let o = run(&quiet);
    assert!(!stderr(&o).contains("query:"), "{}", stderr(&o));
}
