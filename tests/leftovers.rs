//! Nothing left behind, nothing silently accepted: the query dumps (`--emit-smt2`,
//! `--emit-mps`) written whole or not at all, `verify --second-opinion` leaving no
//! folder in the temporary folder, a strict state constraint that `check` decides, the
//! `qe` bisection on a state without bounds, and the per-kind table telling a proven
//! "no plan" from a stop.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{code, ctx, run, stderr, stdout, tmp, write};

const BIN: &str = env!("CARGO_BIN_EXE_stackstl");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `stackstl ARGS` under `ulimit -f 2` (2 KiB): every larger file write fails.
fn run_ulimit(args: &[&str]) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg("ulimit -f 2 && exec \"$0\" \"$@\"")
        .arg(BIN)
        .args(args)
        .current_dir(root())
        .output()
        .expect("bash runs")
}

/// The names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn smt2_dumps_past_a_file_size_limit_leave_no_fragment() {
    let dir = tmp();
    let out = dir.path().join("smt2");
    let plan = write(
        dir.path(),
        "plan.json",
        &format!("{{\"leader\": [{}]}}", vec!["[0, 0]"; 25].join(", ")),
    );
    // the double integrator's first query is some 35 KB of SMT-LIB2
    let args = [
        "check",
        "problems/paper/double_integrator.toml",
        &plan,
        "--emit-smt2",
        out.to_str().unwrap(),
    ];
    let o = run_ulimit(&args);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("File too large"), "{}", ctx(&o));
    assert_eq!(listing(&out), Vec::<String>::new(), "a fragment was left");
    // without the limit every file is whole
    let o = run(&args);
    assert_eq!(code(&o), 1, "{}", ctx(&o));
    for f in listing(&out) {
        let text = std::fs::read_to_string(out.join(&f)).unwrap();
        assert!(text.trim_end().ends_with("(check-sat)"), "{f}");
    }
}

#[test]
fn mps_dumps_past_a_file_size_limit_leave_no_fragment() {
    let dir = tmp();
    let out = dir.path().join("mps");
    // the cooperative kind's third model is some 2.3 KB of MPS
    let args = [
        "synth",
        "problems/small/cooperative_1d.toml",
        "--engine",
        "milp",
        "-q",
        "--emit-mps",
        out.to_str().unwrap(),
    ];
    let o = run_ulimit(&args);
    assert!(!stderr(&o).contains("panicked"), "{}", ctx(&o));
    // (the engine stops the kind whose model could not be written, and says why)
    assert!(stdout(&o).contains("only in part"), "{}", ctx(&o));
    for f in listing(&out) {
        assert!(
            f.ends_with(".mps") && !f.starts_with('.'),
            "left behind: {f}"
        );
        let text = std::fs::read_to_string(out.join(&f)).unwrap();
        assert!(text.trim_end().ends_with("ENDATA"), "{f} is a fragment");
    }
}

#[test]
fn second_opinions_leave_no_folder_behind() {
    let dir = tmp();
    let temp = dir.path().join("temp");
    std::fs::create_dir(&temp).unwrap();
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&[
        "synth",
        "problems/small/cooperative_1d.toml",
        "-q",
        "-o",
        &cert,
    ]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let verify = |path: &str| {
        Command::new(BIN)
            .args(["verify", &cert, "--second-opinion"])
            .env("TMPDIR", &temp)
            .env("PATH", path)
            .current_dir(root())
            .output()
            .expect("the binary runs")
    };
    // with cvc5 (when installed), and without it: an error on the way out
    let o = verify(&std::env::var("PATH").unwrap_or_default());
    assert!(matches!(code(&o), 0 | 1), "{}", ctx(&o));
    assert_eq!(listing(&temp), Vec::<String>::new(), "{}", ctx(&o));
    let o = verify("/nonexistent");
    assert_eq!(code(&o), 1, "{}", ctx(&o));
    assert!(stdout(&o).contains("cvc5 could not be run"), "{}", ctx(&o));
    assert_eq!(listing(&temp), Vec::<String>::new(), "{}", ctx(&o));
    // a folder asked for is kept, with its files
    let kept = dir.path().join("kept");
    let o = Command::new(BIN)
        .args(["verify", &cert, "--second-opinion", "--smt2-dir"])
        .arg(&kept)
        .current_dir(root())
        .output()
        .unwrap();
    if code(&o) == 0 {
        assert!(!listing(&kept).is_empty(), "{}", ctx(&o));
    }
}

/// `problems/tiny/antagonistic_paths_1d.toml` with the state constraint `x < 1`.
fn strict_problem(dir: &Path) -> String {
    let text =
        std::fs::read_to_string(root().join("problems/tiny/antagonistic_paths_1d.toml")).unwrap();
    let old = "state = { x = [-10, 10] }";
    assert_eq!(text.matches(old).count(), 1);
    write(
        dir,
        "strict.toml",
        &text.replace(old, &format!("{old}\nstate_constraints = [\"x < 1\"]")),
    )
}

#[test]
fn a_strict_state_constraint_is_decided() {
    // On the plan (0, 0, 0) the successful responses keep x[1] = 1/2 - uF[0] < 1: the
    // leader robustness max(3/2 - x[1], ·) has the infimum 1/2, not attained. Over the
    // closure of the follower spec but the open X, Z3's optimum was no optimum, and the
    // answer was `unknown`.
    let dir = tmp();
    let p = strict_problem(dir.path());
    let plan = write(dir.path(), "plan.json", "{\"leader\": [[0], [0], [0]]}");
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&["check", &p, &plan, "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(stdout(&o).contains("verdict: cooperative"), "{}", ctx(&o));
    assert!(
        stdout(&o).contains("leader robustness inf 1/2"),
        "{}",
        ctx(&o)
    );
    common::assert_verifies(&cert);
}

#[test]
fn qe_bisects_the_margin_of_a_state_without_bounds() {
    // x has no bounds, but x[t] = Σ uL + Σ uF with bounded inputs: the dynamics bound the
    // margin, and the bisection goes on to the optimum 1 (it stopped at its first plan,
    // margin 0, "the margin is unbounded above")
    let dir = tmp();
    let text = std::fs::read_to_string(root().join("problems/tiny/reach_1d.toml")).unwrap();
    let old = "state = { x = [-10, 10] }";
    assert_eq!(text.matches(old).count(), 1);
    let p = write(
        dir.path(),
        "unbounded.toml",
        &text.replace(old, "state = {}"),
    );
    let o = run(&["synth", &p, "--engine", "qe", "-q"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let out = stdout(&o);
    assert!(!out.contains("unbounded above"), "{}", ctx(&o));
    assert!(out.contains("leader robustness 1 "), "{}", ctx(&o));
    assert!(
        out.contains("worst-case margin: 1 (proven optimal"),
        "{}",
        ctx(&o)
    );
}

#[test]
fn the_kind_table_tells_a_proven_no_plan_from_a_stop() {
    let row = |o: &Output, kind: &str| -> Vec<String> {
        let out = stdout(o);
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("{kind} ")))
            .unwrap_or_else(|| panic!("no {kind} row: {}", ctx(o)))
            .to_string();
        line.split_whitespace().map(str::to_string).collect()
    };
    let o = run(&["synth", "problems/small/no_plan_1d.toml", "-q"]);
    let r = row(&o, "cooperative");
    assert_eq!(
        (r[1].as_str(), r.last().unwrap().as_str()),
        ("no-plan", "no-plan")
    );
    let o = run(&[
        "synth",
        "problems/small/cooperative_1d.toml",
        "-q",
        "--max-iters",
        "1",
    ]);
    let r = row(&o, "antagonistic");
    assert_eq!(
        (r[1].as_str(), r.last().unwrap().as_str()),
        ("none", "iteration-limit")
    );
}
