//! The boundary suite (`problems/boundary/`): problems whose answer depends on
//! strictness or on margins below the MILP's tolerances. For each, the exact engines'
//! answer is asserted (and verified), and what the MILP engine claims — with whether the
//! exact check accepts it — is recorded in a snapshot (`snapshots/boundary__milp.snap`);
//! the README reports the counts.

mod common;
use common::*;

use serde_json::Value;

/// (problem, exact engine and its flags, exact verdict, exact worst-case margin, MILP flags)
type Case = (
    &'static str,
    &'static [&'static str],
    &'static str,
    Option<&'static str>,
    &'static [&'static str],
);
const CASES: &[Case] = &[
    (
        "gap_follower_strict",
        &["--engine", "qe"],
        "no-plan",
        None,
        &[],
    ),
    (
        "strict_below_epsilon",
        &[],
        "cooperative",
        Some("1/10000000"),
        &[],
    ),
    ("edge_touch", &[], "cooperative", Some("0"), &[]),
    ("tiny_margin", &[], "cooperative", Some("0"), &[]),
    (
        "small_big_m",
        &[],
        "cooperative",
        Some("3"),
        &["--big-m", "2"],
    ),
    ("tolerance_cut", &[], "cooperative", Some("0"), &[]),
    // effort-only cost: the margin is no optimum here, only the verdict is asserted
    ("strict_effort_only", &[], "cooperative", None, &[]),
];

/// `verify` accepts what was written (exit 0, or 3 for an honest `unknown`).
fn assert_accepted(cert: &str) {
    let o = run(&["verify", cert]);
    assert!(
        matches!(code(&o), 0 | 3) && stdout(&o).contains("ACCEPTED"),
        "verify rejected {cert}:\n{}{}",
        stdout(&o),
        stderr(&o)
    );
}

fn synth(problem: &str, extra: &[&str], cert: &str) -> (i32, Value) {
    let mut args = vec!["synth", problem, "-q", "-o", cert, "--max-iters", "20"];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(
        matches!(code(&o), 0 | 1 | 3),
        "{problem} {extra:?}: {}{}",
        stdout(&o),
        stderr(&o)
    );
    (code(&o), json(cert))
}

#[test]
fn exact_answers_hold_and_milp_claims_are_recorded() {
    let dir = tmp();
    let mut table =
        String::from("problem | exact | milp verdict | exact check of milp | disagreements\n");
    let mut unsound = 0;
    for (name, exact_flags, verdict, margin, milp_flags) in CASES {
        let problem = format!("problems/boundary/{name}.toml");
        let ce = dir
            .path()
            .join(format!("{name}-exact.json"))
            .display()
            .to_string();
        let (_, exact) = synth(&problem, exact_flags, &ce);
        assert_eq!(exact["verdict"], *verdict, "{name}: exact verdict");
        if let Some(m) = margin {
            assert_eq!(
                exact["worst_case"]["leader_robustness"], *m,
                "{name}: exact worst-case margin"
            );
        }
        assert_verifies(&ce);

        let cm = dir
            .path()
            .join(format!("{name}-milp.json"))
            .display()
            .to_string();
        let mut flags = vec!["--engine", "milp"];
        flags.extend_from_slice(milp_flags);
        let (_, milp) = synth(&problem, &flags, &cm);
        // whatever the MILP claims, what is written is judged exactly: verify accepts it
        assert_accepted(&cm);
        let rec = &milp["milp"];
        let disagreements = rec["disagreements"].as_array().map_or(0, Vec::len);
        if disagreements > 0 {
            unsound += 1;
        }
        // the engine never certifies a margin above the exact optimum
        if let (Some(m), Some(got)) = (margin, milp["worst_case"]["leader_robustness"].as_str()) {
            let m = stackstl::rational::parse_rational(m).unwrap();
            let got = stackstl::rational::parse_rational(got).unwrap();
            assert!(
                got <= m,
                "{name}: milp certified {got} above the optimum {m}"
            );
        }
        table.push_str(&format!(
            "{name} | {verdict} {} | {} | {} | {}\n",
            margin.unwrap_or("-"),
            milp["verdict"].as_str().unwrap_or("?"),
            rec["exact_verdict"].as_str().unwrap_or("?"),
            rec["disagreements"]
                .as_array()
                .map(|a| a
                    .iter()
                    .map(|d| d["what"]
                        .as_str()
                        .unwrap_or("")
                        .split(':')
                        .next()
                        .unwrap_or("")
                        .to_string())
                    .collect::<Vec<_>>()
                    .join("; "))
                .unwrap_or_default()
        ));
    }
    table.push_str(&format!(
        "problems where HiGHS and the exact check disagree: {unsound} of {}\n",
        CASES.len()
    ));
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => true}, {
        insta::assert_snapshot!("milp", table);
    });
}

#[test]
fn milp_engine_agrees_on_the_hand_checked_problems() {
    // (problem, the verdict the MILP engine certifies, its worst-case margin)
    let cases = [
        ("small/antagonistic_1d", "antagonistic", "1"),
        ("small/cooperative_1d", "cooperative", "1"),
        ("small/chase_2d", "cooperative", "1"),
        ("tiny/always_1d", "cooperative", "3/2"),
        ("tiny/reach_1d", "antagonistic", "1"),
        ("tiny/strict_infimum_1d", "cooperative", "2"),
        ("tiny/two_agents_2d", "cooperative", "1/2"),
        ("tiny/until_1d", "cooperative", "0"),
    ];
    let dir = tmp();
    for (name, verdict, margin) in cases {
        let cert = dir.path().join("c.json").display().to_string();
        let (code, c) = synth(
            &format!("problems/{name}.toml"),
            &["--engine", "milp"],
            &cert,
        );
        assert_eq!(code, 0, "{name}");
        assert_eq!(c["engine"], "milp");
        assert_eq!(c["verdict"], verdict, "{name}");
        assert_eq!(c["worst_case"]["leader_robustness"], margin, "{name}");
        assert_eq!(c["milp"]["disagreements"].as_array().map(Vec::len), Some(0));
        assert_verifies(&cert);
    }
    // no plan at all: HiGHS' infeasibility confirmed by the exact relaxation
    let cert = dir.path().join("n.json").display().to_string();
    let (code, c) = synth(
        "problems/small/no_plan_1d.toml",
        &["--engine", "milp"],
        &cert,
    );
    assert_eq!((code, c["verdict"].as_str()), (1, Some("no-plan")));
    assert_verifies(&cert);
}

#[test]
fn disagreement_is_loud_and_repair_recovers() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    // by default the plan is the exact LP's over HiGHS' binaries: inside U_L, certified
    let o = run(&[
        "synth",
        "problems/boundary/tiny_margin.toml",
        "--engine",
        "milp",
        "--solution",
        "cooperative",
        "-q",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let c = json(&cert);
    assert_eq!(c["verdict"], "cooperative");
    assert_eq!(c["worst_case"]["leader_robustness"], "0");
    assert_eq!(c["milp"]["disagreements"], serde_json::json!([]));
    assert_verifies(&cert);
    let o = run(&[
        "synth",
        "problems/boundary/tiny_margin.toml",
        "--engine",
        "milp",
        "--no-exact-lp",
        "--solution",
        "cooperative",
        "-q",
        "-o",
        &cert,
    ]);
    // HiGHS' own plan overshoots U_L by its tolerance: refuted, reported, not certified
    assert_eq!(code(&o), 3, "{}", stdout(&o));
    assert!(stderr(&o).contains("SOUNDNESS"), "{}", stderr(&o));
    let c = json(&cert);
    assert_eq!(c["verdict"], "unknown");
    assert!(c["reason"]
        .as_str()
        .unwrap()
        .contains("refuted-by-exact-check"));
    assert_accepted(&cert);
    // --repair: the plan is clamped into U_L (recorded) and certified exactly
    let o = run(&[
        "synth",
        "problems/boundary/tiny_margin.toml",
        "--engine",
        "milp",
        "--no-exact-lp",
        "--solution",
        "cooperative",
        "--repair",
        "-q",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let c = json(&cert);
    assert_eq!(c["verdict"], "cooperative");
    assert_eq!(c["worst_case"]["leader_robustness"], "0");
    assert!(c["milp"]["repair"].as_bool().unwrap());
    assert!(!c["milp"]["disagreements"].as_array().unwrap().is_empty());
    assert_verifies(&cert);
}

#[test]
fn emit_mps_writes_every_milp() {
    let dir = tmp();
    let mps = dir.path().join("mps");
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&[
        "synth",
        "problems/tiny/reach_1d.toml",
        "--engine",
        "milp",
        "-q",
        "-o",
        &cert,
        "--emit-mps",
        mps.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let c = json(&cert);
    let files: Vec<_> = std::fs::read_dir(&mps).unwrap().flatten().collect();
    // one file per MILP handed to HiGHS (a model found infeasible while encoding is not)
    let solved = c["milp"]["solves"].as_u64().unwrap() as usize;
    assert!(
        !files.is_empty() && files.len() <= solved,
        "{} files, {solved} MILPs",
        files.len()
    );
    for f in files {
        let text = std::fs::read_to_string(f.path()).unwrap();
        assert!(text.contains("ROWS") && text.contains("COLUMNS"), "{text}");
    }
}

#[test]
fn bad_milp_options_are_exit_2() {
    for (flag, value) in [
        ("--epsilon", "0"),
        ("--epsilon", "abc"),
        ("--big-m", "-1"),
        ("--feasibility-tol", "-1"),
    ] {
        let o = run(&[
            "synth",
            "problems/tiny/reach_1d.toml",
            "--engine",
            "milp",
            flag,
            value,
        ]);
        assert_eq!(code(&o), 2, "{flag} {value}: {}", stderr(&o));
        assert!(stderr(&o).contains("error"), "{}", stderr(&o));
    }
}
