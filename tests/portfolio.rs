//! The `qe` portfolio (`synth --engine qe --portfolio`): Z3, PyPI's cvc5 and Yices on the
//! same exists-forall queries. Random small problems (`common::random`) must get the same
//! decisive answers from every solver, the raced engine must certify what Z3 alone
//! certifies, and a disagreement found is kept under `tests/regressions/portfolio/`,
//! which [`kept_disagreements_stay_decided`] replays. `make deps` installs the solvers;
//! these tests fail, not skip, without them.

mod common;

use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use serde_json::Value;

use common::{assert_verifies, code, random, run, stderr, tmp, write};
use stackstl::cegis::Kind;
use stackstl::external::Program;
use stackstl::game::StateEncoding;
use stackstl::problem::Problem;
use stackstl::qe::{self, Answer, Qe, Route, Strategy};
use stackstl::rational::Rat;

const LIMIT: Duration = Duration::from_secs(10);

/// The routes compared: two of Z3's procedures and both external solvers.
const ROUTES: [Route; 4] = [
    Route::Z3(Strategy::Qsat),
    Route::Z3(Strategy::Mbqi),
    Route::External(Program::Cvc5),
    Route::External(Program::Yices),
];

/// Every route's answer on each kind's formula at a few margins, with states affine in
/// the inputs and as variables tied by the dynamics (the response's bound under the `∀`,
/// as `qe` builds it from horizon 1,000 on); `Err` on a `sat` against an `unsat` (across
/// routes and encodings), or when an external solver cannot be run. Returns how many
/// queries every route decided under both encodings.
fn agree(p: &Problem) -> Result<usize, String> {
    let mut decided = 0;
    let half = Rat::new(1.into(), 2.into());
    let zero = Rat::from_integer(0.into());
    for kind in [Kind::Cooperative, Kind::Antagonistic, Kind::Adversarial] {
        for margin in [None, Some(&zero), Some(&half)] {
            let mut answers = Vec::new();
            for states in [StateEncoding::Affine, StateEncoding::Variables] {
                let qe = Qe::new(p).with_states(Some(states));
                let (f, _, _) = qe.formula(kind, margin, false);
                let s = z3::Solver::new();
                s.assert(&f);
                let smt2 = s.to_string();
                answers.extend(ROUTES.iter().map(|r| qe::decide(*r, &smt2, LIMIT)));
            }
            if let Some(a) = answers
                .iter()
                .find(|a| matches!(a.answer, Answer::NotRun(_)))
            {
                return Err(format!("{} was not run: {}", a.route.as_str(), a.answer));
            }
            let said = |w: &Answer| answers.iter().any(|a| &a.answer == w);
            if said(&Answer::Sat) && said(&Answer::Unsat) {
                let all: Vec<String> = answers
                    .iter()
                    .map(|a| format!("{} {}", a.route.as_str(), a.answer))
                    .collect();
                return Err(format!(
                    "{kind:?} at margin {margin:?}: the solvers disagree: {}",
                    all.join(", ")
                ));
            }
            if answers
                .iter()
                .all(|a| matches!(a.answer, Answer::Sat | Answer::Unsat))
            {
                decided += 1;
            }
        }
    }
    Ok(decided)
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24)
}

/// The problem, or `None` for a random one the loader rejects (a leader spec over no
/// state, say), which is skipped.
fn load(text: &str) -> Option<Problem> {
    let dir = tmp();
    let path = write(dir.path(), "p.toml", text);
    Problem::load(std::path::Path::new(&path)).ok()
}

#[test]
fn the_solvers_agree_on_random_problems() {
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 100,
        ..Config::default()
    });
    let decided = std::cell::Cell::new(0);
    let result = runner.run(&proptest::collection::vec(any::<u8>(), 0..48), |bytes| {
        let text = random::problem(&bytes).toml();
        let Some(p) = load(&text) else {
            return Ok(());
        };
        let n =
            agree(&p).map_err(|e| TestCaseError::fail(format!("{e}\n--- problem ---\n{text}")))?;
        decided.set(decided.get() + n);
        Ok(())
    });
    if let Err(e) = result {
        panic!("disagreement (minimized):\n{e}");
    }
    // the comparison is not vacuous: most queries get an answer from every solver
    assert!(
        decided.get() >= cases() as usize,
        "{} queries decided by every solver",
        decided.get()
    );
}

/// Every kept disagreement (and hand-picked problems) still gets one answer.
#[test]
fn kept_disagreements_stay_decided() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions/portfolio");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("the regression folder") {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "toml") {
            let p = Problem::load(&path).unwrap();
            agree(&p).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
    }
    assert!(n > 0);
}

fn synth_json(problem: &str, portfolio: &str) -> Value {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&[
        "synth",
        problem,
        "--engine",
        "qe",
        "--portfolio",
        portfolio,
        "-q",
        "-o",
        &cert,
    ]);
    assert!(matches!(code(&o), 0 | 1), "{}", stderr(&o));
    assert_verifies(&cert);
    serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap()
}

#[test]
fn the_raced_engine_certifies_what_z3_alone_does() {
    for problem in [
        "problems/small/cooperative_1d.toml",
        "problems/small/chase_2d.toml",
        "problems/small/antagonistic_1d.toml",
        "problems/small/no_plan_1d.toml",
        "problems/tiny/two_agents_2d.toml",
    ] {
        let alone = synth_json(problem, "z3");
        for portfolio in ["all", "yices", "cvc5"] {
            let raced = synth_json(problem, portfolio);
            // (the plans may differ: qe optimizes the margin, so the effort, and with it
            // `optimal`, depends on the model a solver gives)
            for field in ["verdict", "margin_bracket", "cost_bound", "margin_bound"] {
                assert_eq!(raced[field], alone[field], "{problem} {portfolio}: {field}");
            }
            // each query names the solver whose answer was taken
            for q in raced["bisection"].as_array().unwrap() {
                let who = q["solver"].as_str().unwrap_or("none");
                let allowed: &[&str] = match portfolio {
                    "all" => &["z3", "cvc5", "yices", "none"],
                    one => &[one, "none"],
                };
                assert!(allowed.contains(&who), "{problem} {portfolio}: {q}");
            }
        }
        // Z3 alone: the certificate is as before (no portfolio record)
        assert!(alone["bisection"][0].get("solver").is_none());
    }
}

#[test]
fn a_portfolio_of_unknown_or_missing_solvers_is_bad_input() {
    let p = "problems/small/cooperative_1d.toml";
    let o = run(&["synth", p, "--engine", "qe", "--portfolio", "z3,boolector"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("unknown solver `boolector`"),
        "{}",
        stderr(&o)
    );
    let o = run(&["synth", p, "--engine", "qe", "--portfolio", "yices,yices"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("names a solver twice"),
        "{}",
        stderr(&o)
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args(["synth", p, "--engine", "qe", "--portfolio", "all"])
        .env("STACKSTL_SOLVERS_DIR", "/nonexistent")
        .output()
        .unwrap();
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("is not installed"), "{}", stderr(&o));
    // and the option is qe's: the loop engines warn that they ignore it
    let o = run(&["synth", p, "--portfolio", "all", "-q"]);
    assert_eq!(code(&o), 0);
    assert!(stderr(&o).contains("--portfolio"), "{}", stderr(&o));
}
