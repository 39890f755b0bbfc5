//! Malformed problem files, formulas, plans and traces, fed to the built binary.
//!
//! Every case must end with exit code 2 (docs/DESIGN.md §5: bad input), a stderr that starts
//! with `error:`, names the offending file (with `:line:col` where the position is
//! known), says what was expected or found, and never shows a panic. Nothing goes to
//! stdout.
//!
//! Each case starts from [`BASE`] (a copy of `problems/small/cooperative_1d.toml`) and
//! changes one thing. Expected lines and columns were computed by hand from the text
//! written; the line numbers of `BASE` are listed next to it.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `problems/small/cooperative_1d.toml`, verbatim. Line numbers used below:
/// 10 `horizon = 2`, 12 `[system]`, 13 `state`, 14 `leader_inputs`, 15 `follower_inputs`,
/// 16 `A`, 17 `B_leader`, 18 `B_follower`, 19 `initial`, 21 `[bounds]`, 22 `state`,
/// 23 `leader`, 24 `follower`, 26 `[leader]`, 27 its `spec`, 29 `[follower]`, 30 its
/// `spec`, 32 `[cost]`, 33 `effort`, 34 `robustness_weight`.
const BASE: &str = r#"name = "cooperative-1d"
description = """Hand-checkable. x[t+1] = x[t] + uL[t] + uF[t], x[0] = 0, uL, uF in [-1, 1], N = 2.
Follower: reach x >= 2 at t = 2; leader: x >= 1 at t = 2.
Every successful response has x[2] >= 2, so the leader's spec holds with margin >= 1;
a successful response exists iff uL[0] + uL[1] >= 0, and then the follower can stop at x[2] = 2 exactly,
so the worst-case leader robustness of every cooperative plan is exactly 1.
Expected: cooperative plan, worst-case robustness 1, cheapest uL = (0, 0) with effort 0, cost -1.
No antagonistic plan (no successful response means uL sum < 0, and the zero fallback then ends at x[2] < 0).
No adversarial plan: the follower can always pull x[2] down by 2, and uL sum <= 2 < 3."""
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
state = { x = [-10, 10] }
leader = { uL = [-1, 1] }
follower = { uF = [-1, 1] }

[leader]
spec = "F[2,2] x >= 1"

[follower]
spec = "F[2,2] x >= 2"

[cost]
effort = { weight = "1/100", norm = "l1" }
robustness_weight = 1
"#;

/// A valid trace for [`BASE`] (times 0..2).
const TRACE: &str = "x\n0\n1\n2\n";
/// A valid plan for [`BASE`] (two steps of one leader input).
const PLAN: &str = "{\"leader\": [[0], [0]]}\n";

/// `BASE` with the one occurrence of `old` replaced by `new`.
fn edit(old: &str, new: &str) -> String {
    assert_eq!(
        BASE.matches(old).count(),
        1,
        "test bug: {old:?} must occur exactly once in BASE"
    );
    BASE.replacen(old, new, 1)
}

/// Which file the error is about.
#[derive(Clone, Copy, Debug)]
enum Blame {
    Problem,
    Plan,
    Trace,
    /// A `--formula` given on the command line (shown as `<formula>`).
    Formula,
}

/// What the error's location must be.
#[derive(Clone, Copy, Debug)]
enum At {
    /// Exactly this 1-based line and column.
    Exact(usize, usize),
    /// Some line and column, the line being one of these.
    Lines(&'static [usize]),
    /// Only the file name (no position is known, e.g. a JSON shape error).
    File,
}

/// The command to run.
#[derive(Clone, Debug)]
enum Run {
    /// `robustness PROBLEM --trace TRACE [extra...]`
    Robustness(Vec<&'static str>),
    /// `simulate PROBLEM PLAN`
    Simulate,
}

struct Case {
    name: &'static str,
    problem: String,
    trace: String,
    plan: String,
    run: Run,
    blame: Blame,
    at: At,
    /// Phrases stderr must contain (what was expected / what was found).
    phrases: &'static [&'static str],
}

impl Case {
    /// A malformed problem file, run through `robustness` on a valid trace.
    fn problem(
        name: &'static str,
        problem: String,
        at: At,
        phrases: &'static [&'static str],
    ) -> Case {
        Case {
            name,
            problem,
            trace: TRACE.into(),
            plan: PLAN.into(),
            run: Run::Robustness(vec![]),
            blame: Blame::Problem,
            at,
            phrases,
        }
    }

    /// Also check the problem through `simulate` (both commands load problems the same way).
    fn with_simulate(mut self) -> Case {
        self.run = Run::Simulate;
        self
    }

    /// A malformed trace for the valid problem.
    fn trace(name: &'static str, trace: &str, at: At, phrases: &'static [&'static str]) -> Case {
        Case {
            trace: trace.into(),
            blame: Blame::Trace,
            ..Case::problem(name, BASE.into(), at, phrases)
        }
    }

    /// A malformed plan for the valid problem, run through `simulate`.
    fn plan(name: &'static str, plan: &str, at: At, phrases: &'static [&'static str]) -> Case {
        Case {
            plan: plan.into(),
            run: Run::Simulate,
            blame: Blame::Plan,
            ..Case::problem(name, BASE.into(), at, phrases)
        }
    }

    /// A malformed `--formula` against the valid problem.
    fn formula(
        name: &'static str,
        formula: &'static str,
        at: At,
        phrases: &'static [&'static str],
    ) -> Case {
        Case {
            run: Run::Robustness(vec!["--formula", formula]),
            blame: Blame::Formula,
            ..Case::problem(name, BASE.into(), at, phrases)
        }
    }
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write a test input");
    p
}

fn os(s: &str) -> &OsStr {
    OsStr::new(s)
}

fn exe(args: &[&OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args(args)
        .output()
        .expect("run stackstl")
}

/// The `file`, line and column of the first `-->` line of a rendered error (indented to
/// the width of the line-number gutter, as codespan-reporting aligns it).
fn location(stderr: &str) -> Option<(String, Option<(usize, usize)>)> {
    let rest = stderr
        .lines()
        .find_map(|l| l.trim_start().strip_prefix("--> "))?;
    let mut parts = rest.rsplitn(3, ':');
    let (c, l, f) = (parts.next(), parts.next(), parts.next());
    if let (Some(c), Some(l), Some(f)) = (c, l, f) {
        if let (Ok(l), Ok(c)) = (l.parse(), c.parse()) {
            return Some((f.to_string(), Some((l, c))));
        }
    }
    Some((rest.to_string(), None))
}

/// Runs a case and checks every part of the error contract.
fn check(case: Case) {
    let dir = tempfile::tempdir().expect("temp dir");
    let problem = write(dir.path(), &format!("{}.toml", case.name), &case.problem);
    let trace = write(dir.path(), &format!("{}.csv", case.name), &case.trace);
    let plan = write(dir.path(), &format!("{}.json", case.name), &case.plan);
    let out = match &case.run {
        Run::Robustness(extra) => {
            let mut args = vec![
                os("robustness"),
                problem.as_os_str(),
                os("--trace"),
                trace.as_os_str(),
            ];
            args.extend(extra.iter().map(|s| os(s)));
            exe(&args)
        }
        Run::Simulate => exe(&[os("simulate"), problem.as_os_str(), plan.as_os_str()]),
    };
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let name = case.name;
    let ctx = format!("case `{name}`\n--- stderr ---\n{stderr}--- stdout ---\n{stdout}");

    assert!(!stderr.contains("panicked"), "{ctx}\npanicked");
    assert_eq!(out.status.code(), Some(2), "{ctx}\nexit code");
    assert!(
        stderr.starts_with("error:"),
        "{ctx}\nstderr must start with `error:`"
    );
    assert!(
        stdout.is_empty(),
        "{ctx}\nnothing may go to stdout on bad input"
    );

    let file = match case.blame {
        Blame::Problem => problem.display().to_string(),
        Blame::Plan => plan.display().to_string(),
        Blame::Trace => trace.display().to_string(),
        Blame::Formula => "<formula>".to_string(),
    };
    let Some((shown, pos)) = location(&stderr) else {
        panic!("{ctx}\nno `--> FILE` location line");
    };
    assert_eq!(shown, file, "{ctx}\nthe error must name the offending file");
    match case.at {
        At::Exact(l, c) => assert_eq!(pos, Some((l, c)), "{ctx}\nline:column"),
        At::Lines(ls) => match pos {
            Some((l, _)) => assert!(ls.contains(&l), "{ctx}\nline {l} not in {ls:?}"),
            None => panic!("{ctx}\nexpected a `:line:col` location"),
        },
        At::File => {}
    }
    if let Some((l, c)) = pos {
        // The caret display: the line's number, then a caret under column c.
        let caret = stderr
            .lines()
            .find(|s| s.trim_start().starts_with('|') && s.contains('^'))
            .unwrap_or_else(|| panic!("{ctx}\nno caret line"));
        let bar = caret.find('|').unwrap();
        let col = caret[bar + 2..].find('^').map(|i| i + 1);
        assert_eq!(col, Some(c), "{ctx}\ncaret column");
        assert!(
            stderr.contains(&format!("\n{l} | ")),
            "{ctx}\nthe offending line {l} must be shown"
        );
    }
    for p in case.phrases {
        assert!(stderr.contains(p), "{ctx}\nstderr must mention {p:?}");
    }
}

// ---------------------------------------------------------------------------------
// The valid base really is valid (otherwise every case below proves nothing).

#[test]
fn base_problem_trace_and_plan_are_valid() {
    let dir = tempfile::tempdir().unwrap();
    let problem = write(dir.path(), "base.toml", BASE);
    let trace = write(dir.path(), "base.csv", TRACE);
    let plan = write(dir.path(), "base.json", PLAN);
    let out = exe(&[
        os("robustness"),
        problem.as_os_str(),
        os("--trace"),
        trace.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let out = exe(&[os("simulate"), problem.as_os_str(), plan.as_os_str()]);
    // The zero plan with the zero fallback ends at x = 0: admissible, leader violated,
    // exit 0 (simulate reports admissibility).
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(out.stderr.is_empty(), "{out:?}");
}

// ---------------------------------------------------------------------------------
// TOML shape

#[test]
fn toml_syntax_error() {
    // `horizon = ` is 10 characters: the second `=` is at column 11.
    check(Case::problem(
        "toml_syntax_error",
        edit("horizon = 2\n", "horizon = = 2\n"),
        At::Exact(10, 11),
        &["expected"],
    ));
}

#[test]
fn toml_unterminated_string() {
    // The string runs to the end of line 27; `spec = "F[2,2] x >= 1` has 21 characters.
    check(Case::problem(
        "toml_unterminated_string",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] x >= 1"),
        At::Exact(27, 22),
        &["string"],
    ));
}

#[test]
fn missing_required_key_horizon() {
    // No position is really known for a key that is absent: only the file must be named.
    check(Case::problem(
        "missing_required_key_horizon",
        edit("horizon = 2\n", ""),
        At::File,
        &["missing field `horizon`"],
    ));
}

#[test]
fn missing_required_key_in_table() {
    // `[leader]` without `spec`: reported at the table header, line 26.
    check(Case::problem(
        "missing_required_key_in_table",
        edit("[leader]\nspec = \"F[2,2] x >= 1\"\n", "[leader]\n"),
        At::Exact(26, 1),
        &["missing field `spec`"],
    ));
}

#[test]
fn unknown_top_level_key() {
    check(Case::problem(
        "unknown_top_level_key",
        edit("horizon = 2\n", "horizon = 2\ncolour = \"red\"\n"),
        At::Exact(11, 1),
        &["unknown field `colour`", "expected one of", "`horizon`"],
    ));
}

#[test]
fn unknown_key_in_system() {
    // Inserted right after `initial` (line 19): line 20.
    check(Case::problem(
        "unknown_key_in_system",
        edit("initial = [0]\n", "initial = [0]\nD = [[0]]\n"),
        At::Exact(20, 1),
        &["unknown field `D`", "`B_leader`"],
    ));
}

#[test]
fn wrong_value_type() {
    check(Case::problem(
        "wrong_value_type",
        edit("horizon = 2", "horizon = \"two\""),
        At::Exact(10, 11),
        &["invalid type", "\"two\""],
    ));
}

// ---------------------------------------------------------------------------------
// Shapes

#[test]
fn a_has_too_many_rows() {
    // `A = ` is 4 characters: the matrix starts at column 5.
    check(Case::problem(
        "a_has_too_many_rows",
        edit("A = [[1]]", "A = [[1], [1]]"),
        At::Exact(16, 5),
        &["A has 2 rows, expected 1"],
    ));
}

#[test]
fn a_has_too_many_columns() {
    // The first row `[1, 0]` starts at column 6.
    check(Case::problem(
        "a_has_too_many_columns",
        edit("A = [[1]]", "A = [[1, 0]]"),
        At::Exact(16, 6),
        &["row 1 of A has 2 entries, expected 1"],
    ));
}

#[test]
fn b_leader_has_too_many_columns() {
    // `B_leader = [` is 12 characters: the row starts at column 13.
    check(Case::problem(
        "b_leader_has_too_many_columns",
        edit("B_leader = [[1]]", "B_leader = [[1, 2]]"),
        At::Exact(17, 13),
        &["row 1 of B_leader has 2 entries, expected 1"],
    ));
}

#[test]
fn initial_of_wrong_length() {
    check(Case::problem(
        "initial_of_wrong_length",
        edit("initial = [0]", "initial = [0, 0]"),
        At::Exact(19, 11),
        &["initial has 2 entries, expected 1"],
    ));
}

#[test]
fn duplicate_variable_name() {
    // `leader_inputs = [` is 17 characters: the name is at column 18.
    check(Case::problem(
        "duplicate_variable_name",
        edit("leader_inputs = [\"uL\"]", "leader_inputs = [\"x\"]"),
        At::Exact(14, 18),
        &["`x` is used twice"],
    ));
}

// ---------------------------------------------------------------------------------
// Formulas in the problem file (line 27 is `spec = "..."`; the formula starts at column 9)

#[test]
fn unknown_variable_in_spec() {
    // `F[2,2] ` is 7 characters: the atom `z >= 1` starts at column 16.
    check(Case::problem(
        "unknown_variable_in_spec",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] z >= 1\""),
        At::Exact(27, 16),
        &["unknown variable `z`", "state variables: x"],
    ));
}

#[test]
fn unknown_region_in_spec() {
    check(Case::problem(
        "unknown_region_in_spec",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] Goal\""),
        At::Exact(27, 16),
        &["unknown region `Goal`"],
    ));
}

#[test]
fn cyclic_regions() {
    // `[regions]` becomes line 26, `P = ...` line 27, `Q = ...` line 28; the error may
    // be reported at either reference of the cycle.
    check(Case::problem(
        "cyclic_regions",
        edit(
            "[leader]\n",
            "[regions]\nP = \"Q & x >= 0\"\nQ = \"F[0,1] P\"\n\n[leader]\n",
        ),
        At::Lines(&[27, 28]),
        &["cycle", "P", "Q"],
    ));
}

#[test]
fn interval_lower_bound_exceeds_upper() {
    // The interval `[2,1]` starts at column 10.
    check(Case::problem(
        "interval_lower_bound_exceeds_upper",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,1] x >= 1\""),
        At::Exact(27, 10),
        &["lower bound 2 exceeds upper bound 1"],
    ));
}

#[test]
fn horizon_too_short_for_spec() {
    // Reported at the whole spec string (its opening quote, column 8).
    check(Case::problem(
        "horizon_too_short_for_spec",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,3] x >= 1\""),
        At::Exact(27, 8),
        &["3 steps ahead", "horizon is 2", "expected horizon >= 3"],
    ));
}

#[test]
fn trailing_garbage_in_formula() {
    // `F[2,2] x >= 1 ` is 14 characters: the stray `x` is at column 9 + 14 = 23.
    check(Case::problem(
        "trailing_garbage_in_formula",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] x >= 1 x\""),
        At::Exact(27, 23),
        &["unexpected `x` after the end of the formula"],
    ));
}

#[test]
fn unbalanced_parenthesis() {
    // The formula `F[2,2] (x >= 1` ends after 14 characters: end of formula at column 23.
    check(Case::problem(
        "unbalanced_parenthesis",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] (x >= 1\""),
        At::Exact(27, 23),
        &["expected `)`", "found end of formula"],
    ));
}

#[test]
fn nonlinear_atom() {
    // The `*` is at formula offset 8: column 17.
    check(Case::problem(
        "nonlinear_atom",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] x*y >= 1\""),
        At::Exact(27, 17),
        &["not linear", "product of two variable terms"],
    ));
}

#[test]
fn division_by_zero_in_formula() {
    // The `/` of `1/0` is at formula offset 13: column 22.
    check(Case::problem(
        "division_by_zero_in_formula",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] x >= 1/0\""),
        At::Exact(27, 22),
        &["division by zero"],
    ));
}

#[test]
fn bad_follower_spec_is_located_on_its_line() {
    // Line 30 is the follower's spec; `@` is at formula offset 9: column 18.
    check(Case::problem(
        "bad_follower_spec_is_located_on_its_line",
        edit("spec = \"F[2,2] x >= 2\"", "spec = \"F[2,2] x @ 2\""),
        At::Exact(30, 18),
        &["unexpected character `@`"],
    ));
}

// ---------------------------------------------------------------------------------
// Horizon

#[test]
fn horizon_zero() {
    check(Case::problem(
        "horizon_zero",
        edit("horizon = 2", "horizon = 0"),
        At::Exact(10, 11),
        &["horizon 0 is out of range", "1 <= horizon"],
    ));
}

#[test]
fn horizon_one_million() {
    check(
        Case::problem(
            "horizon_one_million",
            edit("horizon = 2", "horizon = 1000000"),
            At::Exact(10, 11),
            &["horizon 1000000 is out of range", "horizon <="],
        )
        .with_simulate(),
    );
}

#[test]
fn horizon_negative() {
    check(Case::problem(
        "horizon_negative",
        edit("horizon = 2", "horizon = -3"),
        At::Exact(10, 11),
        &["horizon -3 is out of range"],
    ));
}

// ---------------------------------------------------------------------------------
// Bounds and the initial state

#[test]
fn empty_bounds() {
    // `state = { x = ` is 14 characters: the bounds start at column 15.
    check(Case::problem(
        "empty_bounds",
        edit("x = [-10, 10]", "x = [10, -10]"),
        At::Exact(22, 15),
        &["bounds of `x` are empty", "lower 10 exceeds upper -10"],
    ));
}

#[test]
fn bounds_for_unknown_variable() {
    // `state = { x = [-10, 10], w = ` is 29 characters: column 30.
    check(Case::problem(
        "bounds_for_unknown_variable",
        edit("x = [-10, 10] }", "x = [-10, 10], w = [0, 1] }"),
        At::Exact(22, 30),
        &[
            "bounds for `w`",
            "not a state variable",
            "state variables: x",
        ],
    ));
}

#[test]
fn bounds_with_three_entries() {
    check(Case::problem(
        "bounds_with_three_entries",
        edit("uL = [-1, 1]", "uL = [-1, 0, 1]"),
        At::Exact(23, 17),
        &["3 entries", "expected [lower, upper]"],
    ));
}

#[test]
fn follower_input_without_bounds() {
    // Reported at the `[bounds]` table's name (line 21, `bounds` from column 2).
    check(Case::problem(
        "follower_input_without_bounds",
        edit("follower = { uF = [-1, 1] }\n", ""),
        At::Exact(21, 2),
        &["follower input `uF` has no bounds", "finite bounds"],
    ));
}

#[test]
fn infinite_input_bound() {
    // Inputs need finite bounds: `"-inf"` is only allowed for states.
    // `leader = { uL = [` is 17 characters: column 18.
    check(Case::problem(
        "infinite_input_bound",
        edit("uL = [-1, 1]", "uL = [\"-inf\", 1]"),
        At::Exact(23, 18),
        &["`-inf` is not a finite number"],
    ));
}

#[test]
fn initial_state_outside_state_bounds() {
    check(Case::problem(
        "initial_state_outside_state_bounds",
        edit("initial = [0]", "initial = [11]"),
        At::Exact(19, 11),
        &[
            "initial state is outside the state bounds",
            "x = 11 is above its upper bound 10",
        ],
    ));
}

// Inconsistent but parseable (issue #8): each box is fine, their combination is not.

#[test]
fn empty_follower_input_set() {
    // line 25 `follower_constraints = ["uF >= 2"]`: the list's first string at column 25
    check(Case::problem(
        "empty_follower_input_set",
        edit(
            "follower = { uF = [-1, 1] }",
            "follower = { uF = [-1, 1] }\nfollower_constraints = [\"uF >= 2\"]",
        ),
        At::Exact(25, 25),
        &["follower set U_F is empty", "contain a point"],
    ));
}

#[test]
fn empty_leader_input_set() {
    // line 24 `leader_constraints = [...]`: column 23
    check(Case::problem(
        "empty_leader_input_set",
        edit(
            "leader = { uL = [-1, 1] }",
            "leader = { uL = [-1, 1] }\nleader_constraints = [\"uL >= 1/2\", \"uL <= 1/4\"]",
        ),
        At::Exact(24, 23),
        &["leader set U_L is empty"],
    ));
}

#[test]
fn empty_state_set() {
    // line 23 `state_constraints = ["x >= 11"]`: column 22
    check(Case::problem(
        "empty_state_set",
        edit(
            "state = { x = [-10, 10] }",
            "state = { x = [-10, 10] }\nstate_constraints = [\"x >= 11\"]",
        ),
        At::Exact(23, 22),
        &["state set X is empty"],
    ));
}

#[test]
fn leader_spec_mentioning_no_variable() {
    // line 27 `spec = "F[2,2] 1 >= 0"`: the formula at column 8 (its opening quote)
    check(Case::problem(
        "leader_spec_mentioning_no_variable",
        edit("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] 1 >= 0\""),
        At::Lines(&[27]),
        &["leader spec mentions no state variable"],
    ));
}

// ---------------------------------------------------------------------------------
// Numbers

#[test]
fn non_numeric_string_for_number() {
    // `initial = [` is 11 characters: the string is at column 12.
    check(Case::problem(
        "non_numeric_string_for_number",
        edit("initial = [0]", "initial = [\"abc\"]"),
        At::Exact(19, 12),
        &["expected a number", "found `abc`"],
    ));
}

#[test]
fn division_by_zero_in_number() {
    // `effort = { weight = ` is 20 characters: column 21.
    check(Case::problem(
        "division_by_zero_in_number",
        edit("weight = \"1/100\"", "weight = \"1/0\""),
        At::Exact(33, 21),
        &["division by zero in `1/0`"],
    ));
}

// ---------------------------------------------------------------------------------
// Fallback and cost

#[test]
fn unknown_fallback_word() {
    // Inserted after the follower's spec (line 30): line 31; `fallback = ` is 11 characters.
    check(Case::problem(
        "unknown_fallback_word",
        edit(
            "spec = \"F[2,2] x >= 2\"\n",
            "spec = \"F[2,2] x >= 2\"\nfallback = \"ones\"\n",
        ),
        At::Exact(31, 12),
        &["unknown fallback `ones`", "expected \"zero\""],
    ));
}

#[test]
fn fallback_of_wrong_length() {
    check(Case::problem(
        "fallback_of_wrong_length",
        edit(
            "spec = \"F[2,2] x >= 2\"\n",
            "spec = \"F[2,2] x >= 2\"\nfallback = [[0]]\n",
        ),
        At::Exact(31, 12),
        &["fallback has 1 steps, expected 2"],
    ));
}

#[test]
fn fallback_outside_follower_bounds() {
    check(Case::problem(
        "fallback_outside_follower_bounds",
        edit(
            "spec = \"F[2,2] x >= 2\"\n",
            "spec = \"F[2,2] x >= 2\"\nfallback = [[0], [2]]\n",
        ),
        At::Exact(31, 12),
        &[
            "fallback step 1 is outside U_F",
            "uF = 2 is above its upper bound 1",
        ],
    ));
}

#[test]
fn unknown_effort_norm() {
    // `effort = { weight = "1/100", norm = ` is 36 characters: column 37.
    check(Case::problem(
        "unknown_effort_norm",
        edit("norm = \"l1\"", "norm = \"l3\""),
        At::Exact(33, 37),
        &["unknown effort norm `l3`", "\"l1\", \"linf\" or \"l2sq\""],
    ));
}

#[test]
fn negative_robustness_weight() {
    check(Case::problem(
        "negative_robustness_weight",
        edit("robustness_weight = 1", "robustness_weight = -1"),
        At::Exact(34, 21),
        &["robustness weight is negative", "expected a weight >= 0"],
    ));
}

// ---------------------------------------------------------------------------------
// `--formula` on the command line

#[test]
fn command_line_formula_unbalanced() {
    check(Case::formula(
        "command_line_formula_unbalanced",
        "F[0,1] (x >= 1",
        At::Exact(1, 15),
        &["expected `)`"],
    ));
}

#[test]
fn command_line_formula_unknown_variable() {
    check(Case::formula(
        "command_line_formula_unknown_variable",
        "F[0,1] q >= 1",
        At::Exact(1, 8),
        &["unknown variable `q`"],
    ));
}

// ---------------------------------------------------------------------------------
// Plans (`simulate`)

#[test]
fn plan_is_not_json() {
    // `oops` (an unquoted key) at line 2, column 3.
    check(Case::plan(
        "plan_is_not_json",
        "{\"leader\": [[0], [0]],\n  oops}\n",
        At::Exact(2, 3),
        &["not valid JSON", "key must be a string"],
    ));
}

#[test]
fn plan_with_non_numeric_entry() {
    check(Case::plan(
        "plan_with_non_numeric_entry",
        "{\"leader\": [[0], [\"abc\"]]}",
        At::File,
        &["`leader[1][0]` is not an exact number"],
    ));
}

#[test]
fn plan_with_unknown_key() {
    check(Case::plan(
        "plan_with_unknown_key",
        "{\"leader\": [[0], [0]], \"leaders\": []}",
        At::File,
        &["unknown key `leaders`"],
    ));
}

#[test]
fn plan_that_is_a_list() {
    check(Case::plan(
        "plan_that_is_a_list",
        "[[0], [0]]",
        At::File,
        &["must be a JSON object", "found a list"],
    ));
}

#[test]
fn plan_with_duplicate_key() {
    // serde_json alone would keep the second `leader` silently (issue 25.4)
    check(Case::plan(
        "plan_with_duplicate_key",
        "{\"leader\": [[0], [0]],\n \"leader\": [[1], [1]]}\n",
        At::Exact(2, 2),
        &["duplicate key `leader`"],
    ));
}

#[test]
fn json_trace_with_duplicate_key() {
    check(Case::trace(
        "json_trace_with_duplicate_key",
        "{\"states\": [[0], [1], [2]],\n  \"states\": [[5], [5], [5]]}\n",
        At::Exact(2, 3),
        &["duplicate key `states`"],
    ));
}

#[test]
fn plan_with_wrong_number_of_steps() {
    check(Case::plan(
        "plan_with_wrong_number_of_steps",
        "{\"leader\": [[0]]}",
        At::File,
        &["1 steps, expected 2"],
    ));
}

// ---------------------------------------------------------------------------------
// Traces (`robustness`)

#[test]
fn trace_with_unknown_header_name() {
    // `vx` starts at column 3 of the header.
    check(Case::trace(
        "trace_with_unknown_header_name",
        "x,vx\n0,0\n1,0\n2,0\n",
        At::Exact(1, 3),
        &[
            "`vx` in the header is not a state variable",
            "expected a header naming",
        ],
    ));
}

#[test]
fn trace_with_non_numeric_cell() {
    check(Case::trace(
        "trace_with_non_numeric_cell",
        "x\n0\n1\nabc\n",
        At::Exact(4, 1),
        &["expected a number", "found `abc`"],
    ));
}

#[test]
fn trace_with_indented_bad_cell_after_comment() {
    // A comment line still counts as a line; the cell ` 1/0` has one leading space.
    check(Case::trace(
        "trace_with_indented_bad_cell_after_comment",
        "# t, x\nx\n0\n 1/0\n2\n",
        At::Exact(4, 2),
        &["division by zero in `1/0`"],
    ));
}

#[test]
fn trace_row_with_too_many_values() {
    check(Case::trace(
        "trace_row_with_too_many_values",
        "x\n0\n1,2\n2\n",
        At::Exact(3, 1),
        &["row has 2 values, expected 1"],
    ));
}

#[test]
fn trace_too_short_for_spec() {
    check(Case::trace(
        "trace_too_short_for_spec",
        "x\n0\n1\n",
        At::File,
        &["needs states up to time 2"],
    ));
}

#[test]
fn evaluation_time_near_usize_max() {
    let t = usize::MAX.to_string();
    let t: &'static str = Box::leak(t.into_boxed_str());
    check(Case {
        run: Run::Robustness(vec!["--at", t]),
        ..Case::trace("evaluation_time_near_usize_max", TRACE, At::File, &["time"])
    });
}

#[test]
fn long_region_chain_is_refused_or_accepted_without_crash() {
    let n = 20_000;
    let mut regions = String::from("[regions]\n");
    for i in 0..n {
        regions.push_str(&format!("R{i} = \"R{}\"\n", i + 1));
    }
    regions.push_str(&format!("R{n} = \"x >= 0\"\n\n[leader]\n"));
    let text = edit("[leader]\n", &regions)
        .replace("spec = \"F[2,2] x >= 1\"", "spec = \"F[2,2] x >= 1 & R0\"");
    let dir = tempfile::tempdir().unwrap();
    let problem = write(dir.path(), "chain.toml", &text);
    let trace = write(dir.path(), "chain.csv", TRACE);
    let out = exe(&[
        os("robustness"),
        problem.as_os_str(),
        os("--trace"),
        trace.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Either answer is acceptable (a located "nested too deeply" error, or the result);
    // dying on a signal is not.
    assert!(
        matches!(out.status.code(), Some(0) | Some(2)),
        "{:?}: {stderr}",
        out.status
    );
    assert!(
        !stderr.contains("overflow") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

// ---------------------------------------------------------------------------------
// Until the bugs above are fixed, their inputs must at least be refused cleanly.

#[test]
fn known_bug_inputs_still_exit_2_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let fb_len = edit(
        "spec = \"F[2,2] x >= 2\"\n",
        "spec = \"F[2,2] x >= 2\"\nfallback = [[0]]\n",
    );
    let fb_out = edit(
        "spec = \"F[2,2] x >= 2\"\n",
        "spec = \"F[2,2] x >= 2\"\nfallback = [[0], [2]]\n",
    );
    let base = write(dir.path(), "base.toml", BASE);
    let trace = write(dir.path(), "ok.csv", TRACE);
    let short = write(dir.path(), "short.csv", "x\n0\n1\n");
    let plan = write(dir.path(), "short.json", "{\"leader\": [[0]]}");
    let fb_len = write(dir.path(), "fb_len.toml", &fb_len);
    let fb_out = write(dir.path(), "fb_out.toml", &fb_out);
    let runs: Vec<(&str, Vec<&OsStr>)> = vec![
        (
            "fallback_of_wrong_length",
            vec![
                os("robustness"),
                fb_len.as_os_str(),
                os("--trace"),
                trace.as_os_str(),
            ],
        ),
        (
            "fallback_outside_follower_bounds",
            vec![
                os("robustness"),
                fb_out.as_os_str(),
                os("--trace"),
                trace.as_os_str(),
            ],
        ),
        (
            "trace_too_short_for_spec",
            vec![
                os("robustness"),
                base.as_os_str(),
                os("--trace"),
                short.as_os_str(),
            ],
        ),
        (
            "plan_with_wrong_number_of_steps",
            vec![os("simulate"), base.as_os_str(), plan.as_os_str()],
        ),
    ];
    for (name, args) in runs {
        let out = exe(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(!stderr.trim().is_empty(), "{name}: empty stderr");
    }
}

// ---------------------------------------------------------------------------------
// Usage errors and unreadable files

#[test]
fn missing_argument_is_a_usage_error() {
    let out = exe(&[os("simulate")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("error:"), "{stderr}");
    assert!(stderr.contains("<PROBLEM>"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn missing_problem_file() {
    let dir = tempfile::tempdir().unwrap();
    let trace = write(dir.path(), "ok.csv", TRACE);
    let missing = dir.path().join("nope.toml");
    let out = exe(&[
        os("robustness"),
        missing.as_os_str(),
        os("--trace"),
        trace.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("error:"), "{stderr}");
    assert!(stderr.contains("cannot read"), "{stderr}");
    assert!(
        stderr.contains(&format!("--> {}", missing.display())),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn problem_file_that_is_not_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let trace = write(dir.path(), "ok.csv", TRACE);
    let p = dir.path().join("latin1.toml");
    std::fs::write(&p, b"name = \"caf\xe9\"\n").unwrap();
    let out = exe(&[
        os("robustness"),
        p.as_os_str(),
        os("--trace"),
        trace.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("error:"), "{stderr}");
    assert!(stderr.contains("not UTF-8"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
