//! What was parsed (issue 22 item 3), through the built binary: `stackstl parse` shows
//! the specs with every grouping in parentheses; the warning about `&`/`|` mixed with
//! `U`/`R` goes to stderr, located, for every command that loads the problem, and changes
//! neither stdout nor the exit code; an operator of other tools (`X`) is named; the
//! summaries of `synth`, `check` and `verify` show both specs, long ones cut.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{code, stderr, stdout, tmp, without_timings, write};

const BIN: &str = env!("CARGO_BIN_EXE_stackstl");
/// x[t+1] = x[t] + uL + uF, horizon 2, leader spec `F[2,2] x >= 1` on line 27.
const PROBLEM: &str = "problems/small/cooperative_1d.toml";
const LEADER: &str = "spec = \"F[2,2] x >= 1\"";
/// The leader spec with `&` inside the left operand of `R` and no parentheses saying so.
const MIXED: &str = "(x >= 0) U[0,1] (x >= -1) & (x <= 5) R[0,1] (x >= 1)";
/// How [`MIXED`] is read.
const MIXED_READ: &str = "x >= 0 U[0,1] ((x >= -1 & x <= 5) R[0,1] x >= 1)";
const PLAN: &str = "{\"leader\": [[0], [0]]}\n";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(root())
        .output()
        .expect("the stackstl binary runs")
}

fn ctx(o: &Output) -> String {
    format!(
        "exit {}\n--- stdout\n{}\n--- stderr\n{}",
        code(o),
        stdout(o),
        stderr(o)
    )
}

/// [`PROBLEM`] with the leader spec `spec`, written into `dir`.
fn with_leader(dir: &Path, name: &str, spec: &str) -> String {
    let text = std::fs::read_to_string(root().join(PROBLEM)).unwrap();
    assert_eq!(text.matches(LEADER).count(), 1);
    write(
        dir,
        name,
        &text.replace(LEADER, &format!("spec = \"{spec}\"")),
    )
}

#[test]
fn parse_shows_the_specs_grouped_with_their_reach_and_regions() {
    let o = run(&["parse", "problems/paper/double_integrator.toml"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let out = stdout(&o);
    for line in [
        "leader spec (looks 25 steps ahead):\n  (F[1,10] A1) & (G[14,16] A2) & (F[20,25] A3)\n",
        "follower spec (looks 13 steps ahead):\n  (F[4,9] B1) & (G[12,13] B2)\n",
        "fallback play must stay in X: always (fallback_admissibility = \"always\")\n",
        "regions:\n  A1 = x in [8, 10] & y in [8, 10]\n",
        "  B1 = x in [1, 3] & y in [6.5, 8]\n",
        "warnings: none\n",
    ] {
        assert!(out.contains(line), "{line:?} missing:\n{}", ctx(&o));
    }
    assert_eq!(stderr(&o), "", "{}", ctx(&o));
    let o = run(&["parse", "problems/paper/double_integrator.toml", "--json"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(v["format"], "stackstl-parse/1");
    assert_eq!(
        v["leader"]["parsed"],
        "(F[1,10] A1) & (G[14,16] A2) & (F[20,25] A3)"
    );
    assert_eq!(v["leader"]["looks_ahead"], 25);
    assert_eq!(v["follower"]["looks_ahead"], 13);
    assert_eq!(v["regions"][0]["name"], "A1");
    assert_eq!(v["regions"][0]["used"], true);
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(0));
}

#[test]
fn parse_shows_the_grouping_and_warns_where_no_parentheses_decide_it() {
    let dir = tmp();
    let p = with_leader(dir.path(), "mixed.toml", MIXED);
    let o = run(&["parse", &p]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(
        stdout(&o).contains(&format!(
            "leader spec (looks 2 steps ahead):\n  {MIXED_READ}\n"
        )),
        "{}",
        ctx(&o)
    );
    assert!(stdout(&o).contains("warnings: 1\n"), "{}", ctx(&o));
    let err = stderr(&o);
    assert!(
        err.starts_with("warning: `&` and `R[0,1]` mixed without parentheses: the `&` is grouped inside the left operand of `R[0,1]`"),
        "{}",
        ctx(&o)
    );
    // located at `(x >= -1) & (x <= 5)`, line 27, column 25, with a caret under it
    assert!(err.contains("mixed.toml:27:25"), "{}", ctx(&o));
    assert!(
        err.contains(&"^".repeat("(x >= -1) & (x <= 5)".len())),
        "{}",
        ctx(&o)
    );
    assert!(
        err.contains("read as `(x >= -1 & x <= 5) R[0,1] x >= 1`"),
        "{}",
        ctx(&o)
    );
    let o = run(&["parse", &p, "--json"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("stdout stays JSON");
    assert_eq!(v["leader"]["parsed"], MIXED_READ);
    assert_eq!(v["warnings"][0]["line"], 27);
    assert_eq!(v["warnings"][0]["column"], 25);
    assert!(stderr(&o).contains("warning: "), "{}", ctx(&o));

    // parentheses that decide the grouping (the same one): no warning, the same reading
    let q = with_leader(
        dir.path(),
        "grouped.toml",
        "x >= 0 U[0,1] ((x >= -1 & x <= 5) R[0,1] x >= 1)",
    );
    let o = run(&["parse", &q]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert_eq!(stderr(&o), "", "{}", ctx(&o));
    assert!(stdout(&o).contains(MIXED_READ), "{}", ctx(&o));
}

#[test]
fn a_warning_changes_neither_stdout_nor_the_exit_code() {
    let dir = tmp();
    let mixed = with_leader(dir.path(), "mixed.toml", MIXED);
    let grouped = with_leader(dir.path(), "grouped.toml", MIXED_READ);
    let plan = write(dir.path(), "plan.json", PLAN);
    let trace = write(dir.path(), "t.csv", "x\n0\n1\n2\n");
    for args in [
        vec!["check", "PROBLEM", &plan, "--json"],
        vec!["check", "PROBLEM", &plan],
        vec!["simulate", "PROBLEM", &plan, "--json"],
        vec!["robustness", "PROBLEM", "--trace", &trace, "--json"],
    ] {
        let with = |p: &str| {
            let a: Vec<&str> = args
                .iter()
                .map(|a| if *a == "PROBLEM" { p } else { a })
                .collect();
            run(&a)
        };
        let (w, g) = (with(&mixed), with(&grouped));
        assert_eq!(code(&w), code(&g), "{args:?}: {}", ctx(&w));
        assert!(
            stderr(&w).contains("warning: `&` and `R[0,1]`"),
            "{args:?}: {}",
            ctx(&w)
        );
        assert!(
            stderr(&w).contains("mixed.toml:27:25"),
            "{args:?}: {}",
            ctx(&w)
        );
        assert!(!stderr(&g).contains("warning"), "{args:?}: {}", ctx(&g));
        // the same answer, apart from the file's name and hash
        let same = |o: &Output, p: &str| {
            let sha = |o: &Output| {
                serde_json::from_str::<serde_json::Value>(&stdout(o))
                    .ok()
                    .and_then(|v| v["problem"]["sha256"].as_str().map(String::from))
            };
            let mut s = without_timings(&stdout(o))
                .replace(p, "P")
                .replace(MIXED, MIXED_READ);
            if let Some(h) = sha(o) {
                s = s.replace(&h, "H");
            }
            s
        };
        assert_eq!(same(&w, &mixed), same(&g, &grouped), "{args:?}");
        if args.contains(&"--json") {
            serde_json::from_str::<serde_json::Value>(&stdout(&w)).expect("stdout stays JSON");
        }
    }
    // a `--formula` is warned about too, located in `<formula>`
    let o = run(&[
        "robustness",
        &grouped,
        "--trace",
        &trace,
        "--formula",
        MIXED,
    ]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(stderr(&o).contains("<formula>:1:17"), "{}", ctx(&o));
}

#[test]
fn an_operator_we_do_not_have_is_named() {
    let dir = tmp();
    let p = with_leader(dir.path(), "next.toml", "G[0,1] X x >= 1");
    for cmd in [vec!["parse", &p], vec!["synth", &p, "-q"]] {
        let o = run(&cmd);
        assert_eq!(code(&o), 2, "{}", ctx(&o));
        let err = stderr(&o);
        assert!(
            err.contains("error: in formula: `X` (next) is not an operator of stackstl's STL; write `F[1,1] φ`"),
            "{}",
            ctx(&o)
        );
        assert!(err.contains("next.toml:27:16"), "{}", ctx(&o));
        assert!(!err.contains("unexpected"), "{}", ctx(&o));
    }
    let p = with_leader(dir.path(), "since.toml", "x >= 1 S[0,1] x >= 0");
    let o = run(&["parse", &p]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(
        stderr(&o).contains("`S` (since) is a past-time operator"),
        "{}",
        ctx(&o)
    );
}

#[test]
fn summaries_show_both_specs_grouped() {
    let dir = tmp();
    let p = with_leader(dir.path(), "mixed.toml", MIXED);
    let plan = write(dir.path(), "plan.json", PLAN);
    let o = run(&["check", &p, &plan]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let out = stdout(&o);
    assert!(
        out.starts_with(&format!(
            "problem: cooperative-1d ({p})\nleader spec: {MIXED_READ}\nfollower spec: F[2,2] x >= 2\nverdict: "
        )),
        "{}",
        ctx(&o)
    );
    let cert = dir.path().join("cert.json").display().to_string();
    let o = run(&["synth", PROBLEM, "-q", "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(
        stdout(&o).contains("\nleader spec: F[2,2] x >= 1\nfollower spec: F[2,2] x >= 2\n"),
        "{}",
        ctx(&o)
    );
    let o = run(&["verify", &cert]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let out = stdout(&o);
    let mut lines = out.lines();
    assert!(
        lines
            .next()
            .is_some_and(|l| l.starts_with("certificate ACCEPTED")),
        "{out}"
    );
    assert_eq!(lines.next(), Some("leader spec: F[2,2] x >= 1"), "{out}");
    assert_eq!(lines.next(), Some("follower spec: F[2,2] x >= 2"), "{out}");
    // --json stays the machine form, without spec lines
    let o = run(&["verify", &cert, "--json"]);
    assert!(!stdout(&o).contains("leader spec"), "{}", ctx(&o));
    serde_json::from_str::<serde_json::Value>(&stdout(&o)).expect("JSON");
}

#[test]
fn a_long_spec_is_cut_in_summaries_and_shown_whole_by_parse() {
    let dir = tmp();
    let spec = format!("F[2,2] x >= 1 & {}", vec!["x >= -5"; 2_000].join(" & "));
    let p = with_leader(dir.path(), "long.toml", &spec);
    let plan = write(dir.path(), "plan.json", PLAN);
    let o = run(&["check", &p, &plan]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let out = stdout(&o);
    let line = out
        .lines()
        .find(|l| l.starts_with("leader spec: "))
        .expect("a leader spec line");
    assert!(line.chars().count() < 260, "{line}");
    assert!(
        line.ends_with("… (2001 atoms; `stackstl parse` shows all)"),
        "{line}"
    );
    assert!(
        line.starts_with("leader spec: (F[2,2] x >= 1) & x >= -5 & "),
        "{line}"
    );
    let o = run(&["parse", &p]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let whole = format!("(F[2,2] x >= 1) & {}", vec!["x >= -5"; 2_000].join(" & "));
    assert!(
        stdout(&o).contains(&format!("\n  {whole}\n")),
        "parse shows it all"
    );
}

#[test]
fn parse_help_lists_the_exit_codes_and_bad_input_is_exit_2() {
    let o = run(&["parse", "--help"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let h = stdout(&o);
    assert!(h.contains("Exit codes:"), "{h}");
    for c in ["  0  ", "  2  ", "STACKSTL_MAX_INPUT"] {
        assert!(h.contains(c), "parse --help lacks {c:?}:\n{h}");
    }
    let o = run(&["--help"]);
    assert!(stdout(&o).contains("parse"), "{}", ctx(&o));
    let o = run(&["parse", "no/such/problem.toml"]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(
        stderr(&o).contains("cannot read the problem file"),
        "{}",
        ctx(&o)
    );
}
