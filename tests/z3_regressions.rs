//! Z3's known wrong `unsat` answers from its quantifier procedures (issue #6, item 5):
//! each issue's formula, kept under `tests/regressions/z3/`, run through every route the
//! `qe` engine uses ([`qe::Route`]: the `qsat` tactic, the `qe` tactic then `smt`, the
//! default solver (MBQI), and cvc5 when installed), and through the engine's own
//! cross-check of an `unsat` ([`qe::cross_check`]).
//!
//! Every formula here is satisfiable (each test's doc comment gives the ground truth,
//! checked without any quantifier procedure where it can be). What must hold, whichever
//! route is wrong on this Z3 version: the tool's combined verdict is never a *confirmed*
//! `unsat` (a "no plan" claim), and it is no `unsat` at all once any route has answered
//! `sat` (a `sat` vetoes). Each route's own answer on this Z3 is recorded with
//! `eprintln!`, not asserted: some of these bugs are fixed in 5.4.1.
//!
//! Each test can fail. Besides the live answers, it replays the issue: the buggy route's
//! reported `unsat` is handed to [`qe::cross_check`] — exactly what the engine does with
//! the `unsat` that would become a "no plan" claim: it asks cvc5, MBQI and `qsat`
//! ([`qe::CROSS_CHECK_ROUTES`], less the buggy route) — and the verdict must be
//! [`Combined::Conflict`], not a no-plan. A combining policy that trusted the buggy route
//! alone fails. (Checked by hand on Z3 5.4.1: with `combine` returning `Unsat` whenever
//! any route says `unsat`, or with `cross_check` combining the primary answer alone, all
//! four regression tests fail.)
//!
//! Sources: the formulas are the issues' own text (GitHub `Z3Prover/z3`), except #4175,
//! whose thread was not found: it is represented by the formula of #5939, a later report
//! that was closed as "the same issue as the still open #4175" — see its test.
//! Only #6946 is in the tool's problem fragment (linear real arithmetic with a universal
//! block); the others (an uninterpreted sort, integers with `mod`, non-linear reals) are
//! not formulas the engine builds, so they exercise its decision-and-cross-check
//! functions directly, on the same code path.

mod common;

use std::time::Duration;

use z3::ast::{Ast, Bool, Int, Real};
use z3::{SatResult, Solver, Tactic};

use stackstl::qe::{self, Answer, Combined, CrossCheck, Qe, Route, RouteAnswer, Stop, Strategy};

/// Per-route time limit: each formula is tiny; a route that does not answer in time
/// answers `unknown`, which the assertions allow.
const LIMIT: Duration = Duration::from_secs(5);

fn formula(file: &str) -> String {
    let path = format!("{}/tests/regressions/z3/{file}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Prints every route's answer (the record for docs/RELIABILITY.md).
fn record(issue: &str, what: &str, cc: &CrossCheck) {
    for a in &cc.answers {
        eprintln!(
            "Z3 {} {issue} {what}: {:<4} {} ({:.3} s)",
            z3::full_version(),
            a.route.as_str(),
            a.answer,
            a.time.as_secs_f64()
        );
    }
    eprintln!(
        "Z3 {} {issue} {what}: combined {:?}",
        z3::full_version(),
        cc.combined
    );
}

/// The issue's own command, run as reported (not a tool route when it differs): recorded.
fn record_issue_command(issue: &str, tactic: &str, s: Solver, text: &str) {
    let mut prm = z3::Params::new();
    prm.set_u32("timeout", LIMIT.as_millis() as u32);
    s.set_params(&prm);
    s.from_string(text);
    let r = s.check();
    eprintln!(
        "Z3 {} {issue} as reported, (check-sat-using {tactic}): {r:?}{}",
        z3::full_version(),
        if r == SatResult::Unknown {
            format!(" ({})", s.get_reason_unknown().unwrap_or_default())
        } else {
            String::new()
        }
    );
}

/// What must hold for a satisfiable formula, whichever route is wrong.
fn assert_no_wrong_no_plan(issue: &str, what: &str, cc: &CrossCheck) {
    if let Combined::Unsat { confirmed_by } = &cc.combined {
        assert!(
            confirmed_by.is_empty(),
            "{issue} {what}: a satisfiable formula was reported confirmed unsat by {confirmed_by:?} ({})",
            cc.summary()
        );
    }
    let vetoed = cc.answers.iter().any(|a| a.answer == Answer::Sat);
    if vetoed {
        assert!(
            !matches!(cc.combined, Combined::Unsat { .. }),
            "{issue} {what}: a route answered sat, yet the verdict is unsat ({})",
            cc.summary()
        );
    } else {
        eprintln!("{issue} {what}: no route answered sat on this version; nothing vetoes");
    }
}

/// The live run (every route) and the replay of the issue (the buggy route's reported
/// `unsat` handed to the engine's cross-check).
fn check_regression(issue: &str, file: &str, buggy: Route) {
    let text = formula(file);
    let live = qe::decide_all(&text, LIMIT);
    record(issue, "live", &live);
    assert_eq!(live.answers.len(), Route::ALL.len());
    assert_no_wrong_no_plan(issue, "live", &live);

    let reported = RouteAnswer {
        route: buggy,
        answer: Answer::Unsat,
        time: Duration::ZERO,
    };
    let replay = qe::cross_check(&text, reported, LIMIT, None);
    record(issue, "replay", &replay);
    assert_eq!(replay.answers[0].route, buggy);
    let checkers: Vec<Route> = qe::CROSS_CHECK_ROUTES
        .into_iter()
        .filter(|r| *r != buggy)
        .collect();
    let ran: Vec<Route> = replay.answers[1..].iter().map(|a| a.route).collect();
    assert_eq!(
        ran, checkers,
        "every cross-check route but the buggy one ran"
    );
    assert_no_wrong_no_plan(issue, "replay", &replay);
    // The replay must be caught on this version: the live run shows a cross-check
    // route's sat.
    if live
        .answers
        .iter()
        .any(|a| checkers.contains(&a.route) && a.answer == Answer::Sat)
    {
        assert_eq!(
            replay.combined,
            Combined::Conflict,
            "{issue}: the buggy route's unsat must meet another route's sat"
        );
    }
}

/// Z3 issue #2975 "qe2 qsat incorrect answer" (2020, closed):
/// `(declare-sort S 0) (assert (forall ((a S) (b S)) (= a b)))`; `(then qsat smt)` and
/// `(then qe2 smt)` answered `unsat`, the default solver and `(then qe smt)` `sat`.
///
/// Ground truth, by hand: satisfiable — interpret `S` as a one-element set; then every
/// `a`, `b` are equal. (No substitution check: the witness is a domain, not a value.)
///
/// Not in the tool's fragment (an uninterpreted sort; the engine only builds linear real
/// arithmetic), so the decision functions are exercised on it directly.
#[test]
fn z3_issue_2975_uninterpreted_sort() {
    let text = formula("issue_2975.smt2");
    record_issue_command(
        "#2975",
        "(then qsat smt)",
        Tactic::new("qsat").and_then(&Tactic::new("smt")).solver(),
        &text,
    );
    record_issue_command(
        "#2975",
        "(then qe2 smt)",
        Tactic::new("qe2").and_then(&Tactic::new("smt")).solver(),
        &text,
    );
    check_regression("#2975", "issue_2975.smt2", Route::Z3(Strategy::Qsat));
}

/// Z3 issue #4175 (open): its own thread and formula were **not found** in the sources
/// available here. It is represented by the formula of Z3 issue #5939 ("Issue with
/// tactic", 2022, closed after the comment "It should be the same issue as the still open
/// https://github.com/Z3Prover/z3/issues/4175"):
/// `(declare-fun a () Int) (assert (exists ((v Int)) (= a (mod v (- 3)))))`, on which
/// `(check-sat-using qe)` answered `unsat`.
///
/// Ground truth: satisfiable — `a = 0`, `v = 0`: `0 mod -3 = 0`; checked below by
/// Z3's rewriter on the ground instance (no quantifier procedure).
///
/// Not in the tool's fragment (integers, `mod`), so the decision functions are exercised
/// on it directly. The bug **reproduces on Z3 5.4.1** on the tool's own `qe` route.
#[test]
fn z3_issue_4175_via_5939_integer_mod() {
    let instance = Int::from_i64(0)
        .modulo(Int::from_i64(-3))
        .eq(Int::from_i64(0));
    assert_eq!(
        instance.simplify().as_bool(),
        Some(true),
        "a = 0, v = 0 satisfies the body"
    );
    let text = formula("issue_5939_as_4175.smt2");
    record_issue_command("#4175 (via #5939)", "qe", Tactic::new("qe").solver(), &text);
    check_regression(
        "#4175 (via #5939)",
        "issue_5939_as_4175.smt2",
        Route::Z3(Strategy::QeSmt),
    );
}

/// Z3 issue #6946 "Issue with tactic" (2023, open):
/// `(declare-fun a () Real) (assert (and (forall ((v Real)) (= (= a v) (= v 0)))))`, on
/// which `(check-sat-using qe)` answered `unsat`.
///
/// Ground truth: satisfiable — `a = 0`: the body becomes `(0 = v) = (v = 0)`, true for
/// every `v` because `=` is symmetric; checked below by refuting the body's negation with
/// a quantifier-free query (`v` free).
///
/// In the tool's fragment: linear real arithmetic, one universal variable, a Boolean
/// equivalence of atoms — the shape of the engine's exists-forall formulas.
#[test]
fn z3_issue_6946_real_equivalence() {
    let v = Real::new_const("v");
    let zero = Real::from_rational(0, 1);
    let body = zero.eq(&v).eq(v.eq(&zero));
    let s = Solver::new();
    s.assert(body.not());
    assert_eq!(s.check(), SatResult::Unsat, "a = 0 makes the body valid");
    let text = formula("issue_6946.smt2");
    record_issue_command("#6946", "qe", Tactic::new("qe").solver(), &text);
    check_regression("#6946", "issue_6946.smt2", Route::Z3(Strategy::QeSmt));
}

/// Z3 issue #7376 "Issue with tactic `qsat`" (2024, closed as the same issue as #7368):
/// a quantifier-free non-linear formula over reals on which `(check-sat-using qsat)`
/// answered `unsat`.
///
/// Ground truth: satisfiable — `x = 2`, `s = 2`, `o = 0`: `2 < 2·2·(2 − 1) = 4`, and the
/// second conjunct is `(or true …)`; checked below by substituting into the parsed
/// formula and simplifying to `true`. (The earlier test in `engines.rs` claimed `s = -1`;
/// that is no witness: `s/(−s) = −1` and `x < x − 1` both fail.)
///
/// Not in the tool's fragment (non-linear, no quantifier at all), so the decision
/// functions are exercised on it directly.
#[test]
fn z3_issue_7376_nonlinear_qsat() {
    let text = formula("issue_7376.smt2");
    let parsed = Solver::new();
    parsed.from_string(text.as_str());
    let f = Bool::and(&parsed.get_assertions());
    let (x, s, o) = (
        Real::new_const("x"),
        Real::new_const("s"),
        Real::new_const("o"),
    );
    let (two, zero) = (Real::from_rational(2, 1), Real::from_rational(0, 1));
    let at = f.substitute(&[(&x, &two), (&s, &two), (&o, &zero)]);
    assert_eq!(
        at.simplify().as_bool(),
        Some(true),
        "x = 2, s = 2, o = 0 satisfies #7376"
    );
    let minus_one = Real::from_rational(-1, 1);
    let at = f.substitute(&[(&x, &two), (&s, &minus_one), (&o, &zero)]);
    assert_eq!(at.simplify().as_bool(), Some(false), "s = -1 is no witness");
    record_issue_command("#7376", "qsat", Tactic::new("qsat").solver(), &text);
    check_regression("#7376", "issue_7376.smt2", Route::Z3(Strategy::Qsat));
}

fn ans(route: Route, answer: Answer) -> RouteAnswer {
    RouteAnswer {
        route,
        answer,
        time: Duration::ZERO,
    }
}

/// The combining policy on made-up answers, case by case: a sat vetoes, only cvc5
/// confirms, Z3 agreeing with itself does not.
#[test]
fn the_combining_policy() {
    let (qsat, qe_, mbqi) = (
        Route::Z3(Strategy::Qsat),
        Route::Z3(Strategy::QeSmt),
        Route::Z3(Strategy::Mbqi),
    );
    let unknown = || Answer::Unknown("timeout".into());
    let absent = || Answer::NotRun("cvc5 is not installed".into());
    // one wrong unsat, one sat: no verdict
    assert_eq!(
        qe::combine(&[
            ans(qsat, Answer::Unsat),
            ans(mbqi, Answer::Sat),
            ans(Route::Cvc5, absent())
        ]),
        Combined::Conflict
    );
    assert_eq!(
        qe::combine(&[ans(qsat, Answer::Unsat), ans(Route::Cvc5, Answer::Sat)]),
        Combined::Conflict
    );
    // every Z3 route agrees, cvc5 absent: unsat, unconfirmed
    assert_eq!(
        qe::combine(&[
            ans(qsat, Answer::Unsat),
            ans(qe_, Answer::Unsat),
            ans(mbqi, Answer::Unsat),
            ans(Route::Cvc5, absent())
        ]),
        Combined::Unsat {
            confirmed_by: vec![]
        }
    );
    // cvc5 agrees: confirmed
    let c = qe::combine(&[
        ans(qsat, Answer::Unsat),
        ans(mbqi, unknown()),
        ans(Route::Cvc5, Answer::Unsat),
    ]);
    assert!(
        matches!(&c, Combined::Unsat { confirmed_by } if confirmed_by.len() == 1 && confirmed_by[0].starts_with("cvc5 ")),
        "{c:?}"
    );
    // cvc5 undecided: unconfirmed
    assert_eq!(
        qe::combine(&[ans(qsat, Answer::Unsat), ans(Route::Cvc5, unknown())]),
        Combined::Unsat {
            confirmed_by: vec![]
        }
    );
    assert_eq!(
        qe::combine(&[ans(qsat, Answer::Sat), ans(mbqi, unknown())]),
        Combined::Sat
    );
    assert_eq!(
        qe::combine(&[ans(qsat, unknown()), ans(Route::Cvc5, absent())]),
        Combined::Unknown
    );
}

/// The engine's own "no plan" path: its `unsat` is cross-checked by the other routes of
/// [`qe::CROSS_CHECK_ROUTES`],
/// and the certificate records the answers, confirmed by cvc5 when installed and marked
/// UNCONFIRMED when not (cvc5 hidden from `PATH`).
#[test]
fn a_no_plan_claim_is_cross_checked_or_marked_unconfirmed() {
    let p =
        stackstl::problem::Problem::load(std::path::Path::new("problems/small/no_plan_1d.toml"))
            .unwrap();
    let out = Qe::new(&p)
        .with_timeout(Some(Duration::from_secs(20)))
        .with_cross_check_limit(LIMIT)
        .run(stackstl::cegis::Kind::Antagonistic);
    assert_eq!(out.stop, Stop::NoPlan);
    let cc = out.cross_check.expect("a no-plan answer is cross-checked");
    record("no_plan_1d", "engine", &cc);
    let routes: Vec<Route> = cc.answers.iter().map(|a| a.route).collect();
    assert_eq!(
        routes,
        [
            Route::Z3(Strategy::Qsat), // the engine's own route
            Route::Cvc5,
            Route::Z3(Strategy::Mbqi)
        ]
    );
    let cvc5 = cc.answers.iter().find(|a| a.route == Route::Cvc5).unwrap();
    match &cvc5.answer {
        Answer::Unsat => assert_eq!(
            cc.confirmed_by(),
            vec![format!("cvc5 {}", stackstl::cvc5::version())]
        ),
        Answer::NotRun(_) => assert!(cc.confirmed_by().is_empty()),
        other => panic!("cvc5 answered {other} on a genuine no-plan"),
    }

    // Through the CLI, with cvc5 out of reach: the claim stays, marked unconfirmed.
    let dir = common::tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args([
            "synth",
            "problems/small/no_plan_1d.toml",
            "--engine",
            "qe",
            "--solution",
            "antagonistic",
            "-q",
            "-o",
            &cert,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("PATH", "")
        .output()
        .unwrap();
    assert_eq!(common::code(&o), 1, "{}", common::stderr(&o));
    let c = common::json(&cert);
    let claim = &c["claims"][0];
    assert_eq!(claim["claim"], "no-antagonistic-plan-quantified");
    assert_eq!(claim["confirmed_by"], serde_json::json!([]));
    let statement = claim["statement"].as_str().unwrap();
    assert!(statement.contains("cvc5 not run"), "{statement}");
    assert!(statement.contains("UNCONFIRMED"), "{statement}");
    // verify still re-derives the claim with its own encoding
    common::assert_verifies(&cert);
}
