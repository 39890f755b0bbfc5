//! `stackstl sweep`: the bracket of each hand-checked sweep problem contains the threshold
//! derived by hand in its file (problems/tiny/sweep_*.toml), is at most `--precision`
//! wide, and both of its ends' certificates pass `stackstl verify`; ends that do not
//! differ exit 1; bad input exits 2.

mod common;

use common::*;
use stackstl::rational::{parse_rational, Rat};

fn rat(s: &str) -> Rat {
    parse_rational(s).unwrap()
}

/// Runs `sweep PROBLEM --param P ARGS --json --out TMP`: the exit code and the document.
fn sweep(problem: &str, param: &str, args: &[&str]) -> (i32, serde_json::Value, tempfile::TempDir) {
    let dir = tmp();
    let out = dir.path().join("points").display().to_string();
    let mut all = vec![
        "sweep", problem, "--param", param, "--json", "-q", "--out", &out,
    ];
    all.extend_from_slice(args);
    let o = run(&all);
    let doc = serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("{e}\n{}", ctx(&o)));
    (code(&o), doc, dir)
}

/// The bracket's ends, checked: width at most `precision`, both certificates verified
/// (and embedded with the verdicts they should have: with `--margin`, the no-plan end may
/// be a plan whose proven cost bound keeps every plan below the margin).
fn bracket(doc: &serde_json::Value, precision: &str) -> (Rat, Rat) {
    let margin = !doc["margin"].is_null();
    assert_eq!(doc["format"], "stackstl-sweep/1");
    assert_eq!(doc["outcome"], "bracket", "{doc}");
    let b = &doc["bracket"];
    let (p, q) = (
        rat(b["plan_at"].as_str().unwrap()),
        rat(b["no_plan_at"].as_str().unwrap()),
    );
    let w = if p > q { &p - &q } else { &q - &p };
    assert!(w <= rat(precision), "width {w} > {precision}");
    assert_eq!(rat(b["width"].as_str().unwrap()), w);
    for (file, verdicts) in [
        (
            "plan_certificate_file",
            &["cooperative", "antagonistic", "adversarial"][..],
        ),
        (
            "no_plan_certificate_file",
            if margin {
                &["no-plan", "cooperative", "antagonistic", "adversarial"][..]
            } else {
                &["no-plan"][..]
            },
        ),
    ] {
        let f = b[file].as_str().unwrap();
        assert_verifies(f);
        let v = json(f)["verdict"].as_str().unwrap().to_string();
        assert!(verdicts.contains(&v.as_str()), "{file}: {v}");
    }
    // the embedded certificates are the files'
    assert_eq!(
        doc["plan_certificate"],
        json(b["plan_certificate_file"].as_str().unwrap())
    );
    assert_eq!(
        doc["no_plan_certificate"],
        json(b["no_plan_certificate_file"].as_str().unwrap())
    );
    assert!(doc["plan_certificate"]["verdict"].as_str().unwrap() != "no-plan");
    if !margin {
        assert_eq!(doc["no_plan_certificate"]["verdict"], "no-plan");
    }
    (p, q)
}

#[test]
fn reach_threshold_is_bracketed_and_both_ends_verify() {
    // plans exist exactly for a <= 2 (the file's description)
    let (c, doc, _d) = sweep(
        "problems/tiny/sweep_reach_1d.toml",
        "a=0..3",
        &["--precision", "1/64"],
    );
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/64");
    assert!(p <= rat("2") && rat("2") < q, "plan at {p}, no plan at {q}");
    // the probes are the simplest rationals of each gap's middle third: 2 itself is one
    assert_eq!(p, rat("2"));
    assert_eq!(doc["monotone_assumed"], false);
    // every evaluated value has its problem file and certificate written
    for pt in doc["points"].as_array().unwrap() {
        assert!(std::path::Path::new(pt["problem_file"].as_str().unwrap()).exists());
        assert!(std::path::Path::new(pt["certificate_file"].as_str().unwrap()).exists());
    }
}

#[test]
fn adversarial_follower_bound_threshold() {
    // plans against every push exist exactly for b <= 1/4
    let (c, doc, _d) = sweep(
        "problems/tiny/sweep_push_1d.toml",
        "b=0..1",
        &["--follower", "adversarial", "--precision", "1/100"],
    );
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/100");
    assert!(
        p <= rat("1/4") && rat("1/4") < q,
        "plan at {p}, no plan at {q}"
    );
    assert_eq!(p, rat("1/4"));
}

#[test]
fn margin_form_threshold() {
    // the best worst-case margin is 2 - a: at least 1/2 exactly for a <= 3/2
    let (c, doc, _d) = sweep(
        "problems/tiny/sweep_reach_1d.toml",
        "a=0..3",
        &["--margin", "1/2", "--precision", "1/32"],
    );
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/32");
    assert!(
        p <= rat("3/2") && rat("3/2") < q,
        "plan at {p}, no plan at {q}"
    );
    assert_eq!(p, rat("3/2"));
    assert!(
        rat(doc["plan_certificate"]["worst_case"]["leader_robustness"]
            .as_str()
            .unwrap())
            >= rat("1/2")
    );
    // the no-plan end of the margin form: a plan exists there, its proven bound is < 1/2
    let no = doc["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|pt| pt["value"] == doc["bracket"]["no_plan_at"])
        .unwrap();
    assert!(
        rat(no["margin_bound"].as_str().unwrap()) < rat("1/2"),
        "{no}"
    );
}

#[test]
fn deadline_is_bisected_over_integers() {
    // F[0,T] x >= 3 with x[t] <= t: plans exactly for T >= 3
    let (c, doc, _d) = sweep("problems/tiny/sweep_deadline_1d.toml", "T=0..4", &[]);
    assert_eq!(c, 0, "{doc}");
    assert_eq!(doc["integer"], true);
    let (p, q) = bracket(&doc, "1");
    assert_eq!((p, q), (rat("3"), rat("2")));
    for pt in doc["points"].as_array().unwrap() {
        assert!(rat(pt["value"].as_str().unwrap()).is_integer(), "{pt}");
    }
}

#[test]
fn ends_that_do_not_differ_exit_1() {
    // the rational follower never succeeds: a plan at every follower bound
    let (c, doc, _d) = sweep("problems/tiny/sweep_push_1d.toml", "b=0..1", &[]);
    assert_eq!(c, 1, "{doc}");
    assert_eq!(doc["outcome"], "same-plan");
    assert_eq!(doc["points"].as_array().unwrap().len(), 2);
    // no cooperative plan at any target: no plan at both ends
    let (c, doc, _d) = sweep(
        "problems/tiny/sweep_reach_1d.toml",
        "a=0..3",
        &["--solution", "cooperative"],
    );
    assert_eq!(c, 1, "{doc}");
    assert_eq!(doc["outcome"], "same-no-plan");
    let o = run(&[
        "sweep",
        "problems/tiny/sweep_push_1d.toml",
        "--param",
        "b=0..1",
        "-q",
        "--out",
        &tmp().path().join("p").display().to_string(),
    ]);
    assert!(
        stdout(&o).contains("no switch to bracket: both ends of [0, 1] are plan"),
        "{}",
        ctx(&o)
    );
}

#[test]
fn bad_param_and_missing_placeholder_exit_2() {
    let d = tmp();
    let out = d.path().join("p").display().to_string();
    for (param, says) in [
        ("a", "no `=`"),
        ("a=1", "no `..`"),
        ("a=2..1", "LO must be less than HI"),
        ("a=x..1", "LO `x`"),
        ("1a=0..1", "not a parameter name"),
    ] {
        let o = run(&[
            "sweep",
            "problems/tiny/sweep_reach_1d.toml",
            "--param",
            param,
            "--out",
            &out,
        ]);
        assert_eq!(code(&o), 2, "{param}: {}", ctx(&o));
        assert!(stderr(&o).contains(says), "{param}: {}", ctx(&o));
    }
    let o = run(&[
        "sweep",
        "problems/tiny/sweep_reach_1d.toml",
        "--param",
        "b=0..1",
        "--out",
        &out,
    ]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("no placeholder `{b}`"), "{}", ctx(&o));
    // an integer place needs integer ends
    let o = run(&[
        "sweep",
        "problems/tiny/sweep_deadline_1d.toml",
        "--param",
        "T=0..5/2",
        "--out",
        &out,
    ]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("integer ends"), "{}", ctx(&o));
    // a value that makes the file invalid is located in the file written for it
    let text = std::fs::read_to_string("problems/tiny/sweep_deadline_1d.toml").unwrap();
    let f = write(d.path(), "bad.toml", &text.replace("F[0,{T}]", "F[{T},2]"));
    let o = run(&["sweep", &f, "--param", "T=0..4", "--out", &out]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(
        stderr(&o).contains("not valid") && stderr(&o).contains("bad_T_4.toml"),
        "{}",
        ctx(&o)
    );
}

#[test]
fn svg_draws_the_margin() {
    let d = tmp();
    let svg = d.path().join("m.svg").display().to_string();
    let out = d.path().join("p").display().to_string();
    let o = run(&[
        "sweep",
        "problems/tiny/sweep_reach_1d.toml",
        "--param",
        "a=0..3",
        "--precision",
        "1/4",
        "-q",
        "--out",
        &out,
        "--svg",
        &svg,
    ]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.contains("proven bracket") && s.contains("<circle"));
    assert!(stdout(&o).contains("bracket: plan at a = "), "{}", ctx(&o));
}

#[test]
fn undecided_values_are_never_bracket_ends() {
    // with an effort term the proven cost bound does not bound the margin: between the
    // plan of margin >= 1/2 (a <= 3/2) and "no plan at all" (a > 2) nothing is decided
    let d = tmp();
    let text = std::fs::read_to_string("problems/tiny/sweep_reach_1d.toml").unwrap()
        + "\n[cost]\neffort = { weight = \"1/100\", norm = \"l1\" }\nrobustness_weight = 1\n";
    let f = write(d.path(), "effort.toml", &text);
    let (c, doc, _d) = sweep(&f, "a=0..3", &["--margin", "1/2", "--max-undecided", "2"]);
    assert_eq!(c, 3, "{doc}");
    assert_eq!(doc["outcome"], "bracket-wide", "{doc}");
    let b = &doc["bracket"];
    assert_eq!(b["narrow"], false);
    let undecided: Vec<&serde_json::Value> = doc["points"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["status"] == "undecided")
        .collect();
    assert_eq!(undecided.len(), 2, "{doc}");
    for u in undecided {
        assert!(u["value"] != b["plan_at"] && u["value"] != b["no_plan_at"]);
        // certified, but below the margin: a plan that is not claimed to be one
        assert!(rat(u["margin"].as_str().unwrap()) < rat("1/2"), "{u}");
    }
    let (p, q) = (
        rat(b["plan_at"].as_str().unwrap()),
        rat(b["no_plan_at"].as_str().unwrap()),
    );
    assert!(
        p <= rat("3/2") && rat("2") < q,
        "plan at {p}, no plan at {q}"
    );
    assert_verifies(b["plan_certificate_file"].as_str().unwrap());
    assert_verifies(b["no_plan_certificate_file"].as_str().unwrap());
}

#[test]
fn paper_case1_deadline_threshold() {
    // problems/paper/sweeps/double_integrator_deadline_sweep.toml: x climbs from 2 to 8 no
    // sooner than t = 5 (its description), so F[1,T] A1 has plans exactly from T = 5
    let (c, doc, _d) = sweep(
        "problems/paper/sweeps/double_integrator_deadline_sweep.toml",
        "T=3..6",
        &["--solution", "antagonistic", "--max-iters", "1"],
    );
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1");
    assert_eq!((p, q), (rat("5"), rat("4")));
}

#[test]
fn two_switches_are_not_assumed_away() {
    // plans exactly for -5 <= a <= 5 (the file's description)
    let f = "problems/tiny/sweep_window_1d.toml";
    let (c, doc, _d) = sweep(f, "a=-6..6", &[]);
    assert_eq!(c, 1, "{doc}");
    assert_eq!(doc["outcome"], "same-no-plan");
    // each side's switch, found from either direction (the plan at HI, then at LO)
    let (c, doc, _d) = sweep(f, "a=-6..0", &["--precision", "1/16"]);
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/16");
    assert!(
        q < rat("-5") && rat("-5") <= p,
        "plan at {p}, no plan at {q}"
    );
    assert_eq!(p, rat("-5"));
    let (c, doc, _d) = sweep(f, "a=0..6", &["--precision", "1/16"]);
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/16");
    assert!(p <= rat("5") && rat("5") < q, "plan at {p}, no plan at {q}");
}

#[test]
fn cooperative_and_antagonistic_thresholds() {
    // cooperative (and auto): plans exactly for a <= 2; antagonistic: exactly for a < 1
    let f = "problems/tiny/sweep_coop_1d.toml";
    for solution in ["cooperative", "auto"] {
        let (c, doc, _d) = sweep(
            f,
            "a=0..3",
            &["--solution", solution, "--precision", "1/32"],
        );
        assert_eq!(c, 0, "{solution}: {doc}");
        let (p, q) = bracket(&doc, "1/32");
        assert!(
            p <= rat("2") && rat("2") < q,
            "{solution}: plan at {p}, no plan at {q}"
        );
        assert_eq!(doc["plan_certificate"]["verdict"], "cooperative");
    }
    let (c, doc, _d) = sweep(
        f,
        "a=0..3",
        &["--solution", "antagonistic", "--precision", "1/32"],
    );
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/32");
    assert!(p < rat("1") && rat("1") <= q, "plan at {p}, no plan at {q}");
    assert_eq!(q, rat("1"));
    assert_eq!(doc["plan_certificate"]["verdict"], "antagonistic");
}

#[test]
fn paper_case2_follower_bound_bracket() {
    // measured (docs/BENCHMARKS.md): a cooperative plan at b = 5/11, none at b = 9/20
    let (c, doc, _d) = sweep(
        "problems/paper/sweeps/multi_agent_sweep.toml",
        "b=9/20..5/11",
        &["--solution", "cooperative", "--timeout", "60"],
    );
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/100");
    assert_eq!((p, q), (rat("5/11"), rat("9/20")));
    assert_eq!(doc["points"].as_array().unwrap().len(), 2);
}

/// A value substituted into a formula is a number of its own: `6/{a}` at `a = 11/5` is
/// `6/(11/5)`, not `6/11/5` (which reads 6/55). On the reach problem (x[2] <= 2) plans
/// exist exactly for 6/a <= 2, a >= 3: the bracket holds 3, each end verifies against its
/// own substituted file. A placeholder only in a comment is none; `F [0,{T}]` is an
/// interval (integers) although a space precedes its bracket.
#[test]
fn substituted_values_keep_their_meaning() {
    let dir = tmp();
    let text = std::fs::read_to_string("problems/tiny/sweep_reach_1d.toml").unwrap();
    let div = write(
        dir.path(),
        "div.toml",
        &text.replace("x >= {a}\"", "x >= 6/{a}\""),
    );
    let (c, doc, _d) = sweep(&div, "a=2..12", &["--precision", "1/64"]);
    assert_eq!(c, 0, "{doc}");
    let (p, q) = bracket(&doc, "1/64");
    assert!(q < rat("3") && rat("3") <= p, "plan at {p}, no plan at {q}");
    let commented = write(
        dir.path(),
        "commented.toml",
        &text.replace("x >= {a}\"", "x >= 1\" # was {a}"),
    );
    let o = run(&["sweep", &commented, "--param", "a=0..3", "-q"]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("outside comments"), "{}", ctx(&o));
    let spaced = write(
        dir.path(),
        "spaced.toml",
        &text.replace("F[2,2] x >= {a}", "F [0,{T}] x >= 2"),
    );
    let (c, doc, _d) = sweep(&spaced, "T=0..2", &[]);
    assert_eq!(c, 0, "{doc}");
    assert_eq!(doc["integer"], true, "{doc}");
    let (p, q) = bracket(&doc, "1");
    assert_eq!((p, q), (rat("2"), rat("1")));
}
