//! The claims of an `auto` certificate (issue 24, item 4): under `synth --solution auto`
//! both kinds run and the cheaper certified plan is returned, and its `optimal` and
//! `cost_bound` are claims over *both* kinds (the contract: `common::claims`):
//! `optimal: true` only when every kind is decided ("no plan" or a cost bound proven) and
//! the returned plan is the cheapest; `cost_bound` the minimum of the kinds' proven
//! bounds, absent when some kind (not proven to have no plan) has none.
//!
//! The problem is `problems/small/auto_antagonistic_hidden.toml`, from the issue: a
//! cooperative plan of cost −27/20 was returned with `optimal: true` while the
//! antagonistic run had merely hit its iteration limit, and the antagonistic plan
//! `uL = (3/2, −1/2, −3/2)` costs −63/20 (checked by hand in the file's description, and
//! here by the exact checker). On this file at commit 3ab0a70 the antagonistic run does
//! stop at its iteration limit without a plan, but the cooperative run is not decided
//! either, so the wrong claim itself needs the outcomes set by hand:
//! [`from_run_claims_over_both_kinds`] does that.

mod common;
use common::claims::{cost_of, unbacked_claims};
use common::*;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use stackstl::cegis::{Cegis, Kind, Outcome, Stop, DEFAULT_PATIENCE};
use stackstl::certificate::{self, Certificate};
use stackstl::game::{CheckOptions, CheckResult, Checker, Verdict};
use stackstl::problem::Problem;
use stackstl::rational::{format_rational, parse_rational, Rat};
use stackstl::synth::{Solution, SynthRun};
use stackstl::verify::{self, VerifyOptions};

const FILE: &str = "problems/small/auto_antagonistic_hidden.toml";

fn path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(FILE)
}

fn problem() -> Problem {
    Problem::load(&path()).expect("the issue's problem loads")
}

fn q(s: &str) -> Rat {
    parse_rational(s).expect("a rational")
}

/// The cost of the antagonistic plan of the file's description.
fn hidden_cost() -> Rat {
    q("-63/20")
}

fn hidden_plan() -> Vec<Vec<Rat>> {
    vec![vec![q("3/2")], vec![q("-1/2")], vec![q("-3/2")]]
}

/// `synth --solution auto` through the library, as `stackstl synth` runs it: one engine,
/// the kinds in order (cooperative, antagonistic), each with an equal share of what is
/// left of `limit`; `iters[i]` is kind i's iteration limit.
fn synth_auto(p: &Problem, iters: [usize; 2], limit: Duration) -> (Certificate, Vec<Outcome>) {
    let start = Instant::now();
    let mut engine = Cegis::new(p)
        .with_seed(0)
        .with_samples(0)
        .with_patience(Some(DEFAULT_PATIENCE));
    let samples = engine.samples();
    let mut outcomes = Vec::new();
    for (i, k) in [Kind::Cooperative, Kind::Antagonistic]
        .into_iter()
        .enumerate()
    {
        let left = limit.saturating_sub(start.elapsed()) / (2 - i as u32);
        engine = engine.with_iter_limit(iters[i]).with_timeout(Some(left));
        outcomes.push(engine.run(k));
    }
    let run = SynthRun::from_outcomes(Solution::Auto, outcomes.clone(), samples, start.elapsed());
    (certificate::from_run(p, &run), outcomes)
}

fn describe(outcomes: &[Outcome]) -> String {
    outcomes
        .iter()
        .map(|o| {
            format!(
                "{}: stop {:?}, cost {:?}, proven bound {:?}",
                o.kind.as_str(),
                o.stop,
                cost_of(o).as_ref().map(format_rational),
                o.proven_bound.as_ref().map(format_rational)
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// What the certificate claims that the hand-checked antagonistic plan refutes.
fn refuted_by_hidden_plan(cert: &Certificate) -> Vec<String> {
    let mut out = Vec::new();
    let cost = cert.worst_case.as_ref().map(|w| q(&w.cost));
    if cert.optimal == Some(true) && cost.as_ref().is_none_or(|c| c > &hidden_cost()) {
        out.push(format!(
            "optimal: true at cost {:?}, but an antagonistic plan costs -63/20",
            cost.as_ref().map(format_rational)
        ));
    }
    if let Some(b) = cert.cost_bound.as_deref().map(q) {
        if b > hidden_cost() {
            out.push(format!(
                "cost_bound {}, but an antagonistic plan costs -63/20",
                format_rational(&b)
            ));
        }
    }
    out
}

fn assert_accepted(p: &Problem, cert: &Certificate) {
    let v = verify::verify(p, cert, &VerifyOptions::default());
    assert!(
        v.accepted(),
        "verify rejects the certificate: {:?} {:?}\n{}",
        v.problems,
        v.claims.iter().filter(|c| !c.ok).collect::<Vec<_>>(),
        cert.to_json()
    );
}

/// The file says what its description says: the hand-checked plan is antagonistic, its
/// worst case (the fallback play) has leader robustness 7/2, effort 7/2, cost −63/20.
#[test]
fn the_hand_checked_plan_is_antagonistic_at_cost_minus_63_20() {
    let p = problem();
    let r = Checker::new(&p)
        .check(
            &hidden_plan(),
            &CheckOptions {
                timeout: Some(Duration::from_secs(30)),
                ..CheckOptions::default()
            },
        )
        .expect("the checker runs");
    assert_eq!(r.verdict, Verdict::Antagonistic, "{}", r.reason);
    let w = r.worst_case.expect("a worst case");
    assert_eq!(w.leader_robustness, q("7/2"));
    assert_eq!(w.effort, q("7/2"));
    assert_eq!(w.cost, hidden_cost());
}

/// A check of `p`'s plan `plan`, which must come out `want`.
fn checked(p: &Problem, plan: &[&str], want: Verdict) -> CheckResult {
    let plan: Vec<Vec<Rat>> = plan.iter().map(|x| vec![q(x)]).collect();
    let r = Checker::new(p)
        .check(
            &plan,
            &CheckOptions {
                timeout: Some(Duration::from_secs(30)),
                ..CheckOptions::default()
            },
        )
        .expect("the checker runs");
    assert_eq!(r.verdict, want, "{}", r.reason);
    r
}

/// A kind's outcome as `from_run` reads it: how it stopped, its plan, its bound.
fn outcome(kind: Kind, stop: Stop, best: Option<&CheckResult>, bound: Option<&str>) -> Outcome {
    Outcome {
        kind,
        stop,
        best: best.cloned(),
        best_iteration: best.map(|_| 1),
        last_plan: None,
        proven_bound: bound.map(q),
        proven_margin: None,
        proven_facts: 0,
        history: Vec::new(),
        counterexamples: Vec::new(),
        disagreements: Vec::new(),
        engine: stackstl::cegis::EngineName::Cegis,
        candidates: Vec::new(),
        facts: Vec::new(),
        elapsed: Duration::ZERO,
        first_certified: best.map(|_| Duration::ZERO),
        suspended: None,
    }
}

/// The contract on `from_run` itself, fed both kinds' outcomes directly (so the
/// engines' luck plays no part): the cooperative plan `(2, 1/4, 7/4)` (cost −31/10) and
/// the antagonistic `(3/2, −1/2, −3/2)` (cost −63/20), with stops and proven bounds set
/// per row. Row 1 is the issue's certificate: a decided cooperative kind beside an
/// antagonistic run at its iteration limit. Rows 1, 4 and 6 fail at commit 3ab0a70
/// (there `optimal` and `cost_bound` are the returned kind's alone).
#[test]
fn from_run_claims_over_both_kinds() {
    let p = problem();
    let co = checked(&p, &["2", "1/4", "7/4"], Verdict::Cooperative);
    let an = checked(&p, &["3/2", "-1/2", "-3/2"], Verdict::Antagonistic);
    assert_eq!(co.worst_case.as_ref().unwrap().cost, q("-31/10"));
    use Kind::{Antagonistic as A, Cooperative as C};
    // (cooperative, antagonistic, returned verdict, optimal, allowed cost bounds)
    #[allow(clippy::type_complexity)]
    let rows: Vec<(Outcome, Outcome, &str, bool, &[Option<&str>])> = vec![
        (
            outcome(C, Stop::Optimal, Some(&co), Some("-31/10")),
            outcome(A, Stop::IterationLimit, None, None),
            "cooperative",
            false,
            &[None],
        ),
        (
            outcome(C, Stop::Optimal, Some(&co), Some("-31/10")),
            outcome(A, Stop::NoPlan, None, None),
            "cooperative",
            true,
            // a kind without plans has no bound to state: either reading of the contract
            &[None, Some("-31/10")],
        ),
        (
            outcome(C, Stop::Optimal, Some(&co), Some("-31/10")),
            outcome(A, Stop::Gap, Some(&an), Some("-4")),
            "antagonistic",
            false,
            &[Some("-4")],
        ),
        (
            outcome(C, Stop::IterationLimit, Some(&co), Some("-4")),
            outcome(A, Stop::Optimal, Some(&an), Some("-63/20")),
            "antagonistic",
            false,
            &[Some("-4")],
        ),
        (
            outcome(C, Stop::Optimal, Some(&co), Some("-31/10")),
            outcome(A, Stop::Optimal, Some(&an), Some("-63/20")),
            "antagonistic",
            true,
            &[Some("-63/20")],
        ),
        (
            outcome(C, Stop::Timeout, None, None),
            outcome(A, Stop::Optimal, Some(&an), Some("-63/20")),
            "antagonistic",
            false,
            &[None],
        ),
    ];
    let mut wrong = Vec::new();
    for (i, (c, a, verdict, optimal, bounds)) in rows.into_iter().enumerate() {
        let outcomes = [c, a];
        let run =
            SynthRun::from_outcomes(Solution::Auto, outcomes.to_vec(), vec![], Duration::ZERO);
        let cert = certificate::from_run(&p, &run);
        let row = format!("row {} ({})", i + 1, describe(&outcomes));
        if cert.verdict.as_str() != verdict || cert.certified != Some(true) {
            wrong.push(format!(
                "{row}: returns {}, expected {verdict}",
                cert.verdict
            ));
        }
        if (cert.optimal == Some(true)) != optimal {
            wrong.push(format!(
                "{row}: optimal {:?}, expected {optimal}",
                cert.optimal
            ));
        }
        if !bounds.contains(&cert.cost_bound.as_deref()) {
            wrong.push(format!(
                "{row}: cost_bound {:?}, expected one of {bounds:?}",
                cert.cost_bound
            ));
        }
        wrong.extend(
            unbacked_claims(&cert, &outcomes)
                .into_iter()
                .map(|w| format!("{row}: {w}")),
        );
        // `verify` re-checks the plan's claims; the bounds it re-derives from the recorded
        // proofs, and these hand-set outcomes record no facts (so it may reject them)
        let v = verify::verify(&p, &cert, &VerifyOptions::default());
        let plan_claims_ok = v
            .claims
            .iter()
            .filter(|c| !c.claim.ends_with("cost-at-least") && !c.claim.ends_with("no-plan"))
            .all(|c| c.ok);
        assert!(plan_claims_ok, "{row}: {:?}", v.claims);
        assert!(!v.unchecked.iter().any(|u| u == "optimal"), "{row}");
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The issue through the library: the antagonistic run must find a plan of cost at most
/// −63/20, the cheaper certified plan is returned (the cooperative kind reaches about
/// −3.175 here, but qe bounds its margin below 3585/1024, so its cost stays above
/// −3.51; the antagonistic optimum is at most −147/40), the certificate claims only what
/// both kinds prove, and `verify` accepts it.
/// Fails at commit 3ab0a70: the antagonistic run stops at its iteration limit without
/// any certified plan.
#[test]
fn auto_finds_the_antagonistic_plan_and_returns_the_cheaper() {
    let p = problem();
    let (cert, outcomes) = synth_auto(&p, [100, 100], Duration::from_secs(60));
    let why = describe(&outcomes);
    assert_eq!(cert.certified, Some(true), "{why}");
    assert_eq!(cert.solution.as_deref(), Some("auto"));
    let mut wrong = refuted_by_hidden_plan(&cert);
    wrong.extend(unbacked_claims(&cert, &outcomes));
    assert!(wrong.is_empty(), "{}\n{why}", wrong.join("\n"));
    let an = cost_of(&outcomes[1]);
    assert!(
        an.as_ref().is_some_and(|c| c <= &hidden_cost()),
        "the antagonistic run must find a plan of cost <= -63/20: {why}"
    );
    let cheapest = outcomes
        .iter()
        .filter_map(|o| cost_of(o).map(|c| (c, o.kind)))
        .min_by(|a, b| a.0.cmp(&b.0))
        .expect("a certified plan");
    let cost = q(&cert.worst_case.as_ref().expect("a worst case").cost);
    assert_eq!(cost, cheapest.0, "not the cheaper plan: {why}");
    assert_eq!(cert.verdict.as_str(), cheapest.1.as_str(), "{why}");
    assert!(cost <= hidden_cost(), "{why}");
    assert_accepted(&p, &cert);
}

/// The issue's situation made on purpose: the antagonistic run stops at its iteration
/// limit after one iteration. Whatever each kind finds, the certificate may claim only
/// what both prove; in particular it must not call a plan above −63/20 optimal.
#[test]
fn auto_claims_nothing_an_unfinished_kind_has_not_proven() {
    let p = problem();
    let (cert, outcomes) = synth_auto(&p, [100, 1], Duration::from_secs(30));
    let why = describe(&outcomes);
    let mut wrong = refuted_by_hidden_plan(&cert);
    wrong.extend(unbacked_claims(&cert, &outcomes));
    assert!(wrong.is_empty(), "{}\n{why}", wrong.join("\n"));
    if cert.certified == Some(true) {
        assert_accepted(&p, &cert);
    }
}

/// The same through the binary: `check` on the hand-checked plan, then `synth` (auto):
/// the antagonistic alternative at most −63/20, the cheaper plan returned, claims
/// backed by the alternatives, `verify` accepting. Fails at commit 3ab0a70 (its
/// antagonistic run finds no plan).
#[test]
fn cli_check_and_synth_on_the_issue_problem() {
    let dir = tmp();
    let plan = write(
        dir.path(),
        "plan.json",
        r#"{"leader": [["3/2"], ["-1/2"], ["-3/2"]]}"#,
    );
    let o = run(&["check", FILE, &plan, "--json"]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let c: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("check --json");
    assert_eq!(c["verdict"], "antagonistic");
    assert_eq!(c["worst_case"]["cost"], "-63/20");

    let out = dir.path().join("cert.json").display().to_string();
    let o = run(&["synth", FILE, "-q", "--timeout", "60", "-o", &out]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let cert = json(&out);
    let alt = &cert["alternatives"];
    let why = format!("alternatives {alt}");
    // decided: "no plan" proven, or the kind's cost bound proven
    let decided = |k: &str| alt[k]["verdict"] == "no-plan" || alt[k]["cost_bound"].is_string();
    let alt_cost = |k: &str| alt[k]["worst_case"]["cost"].as_str().map(q);
    if cert["optimal"] == true {
        assert!(
            decided("cooperative") && decided("antagonistic"),
            "optimal: true, but not both kinds are decided: {why}"
        );
    }
    if let Some(b) = cert["cost_bound"].as_str() {
        assert!(q(b) <= hidden_cost(), "cost_bound {b}: {why}");
    }
    let an = alt_cost("antagonistic");
    assert!(
        an.as_ref().is_some_and(|c| c <= &hidden_cost()),
        "the antagonistic run must find a plan of cost <= -63/20: {why}"
    );
    let cost = q(cert["worst_case"]["cost"].as_str().expect("a cost"));
    let cheapest = ["cooperative", "antagonistic"]
        .into_iter()
        .filter_map(|k| alt_cost(k).map(|c| (c, k)))
        .min_by(|a, b| a.0.cmp(&b.0))
        .expect("a certified alternative");
    assert_eq!(cost, cheapest.0, "not the cheaper plan: {why}");
    assert_eq!(cert["verdict"], cheapest.1, "{why}");
    assert_verifies(&out);
}

/// `problems/tiny/antagonistic_paths_1d.toml` (issue 24's problem with the follower's
/// target strict): the antagonistic optimum −149/40 at `uL = (2, 0, 3/4)`, derived by hand
/// in the file, is found and proven optimal with an empty-path fact in its proof, and
/// `verify` re-derives that proof (the path's soundness, its projection, the bound), cvc5
/// confirming it.
#[test]
fn the_antagonistic_optimum_is_proven_through_its_paths() {
    let dir = tmp();
    let out = dir.path().join("cert.json").display().to_string();
    let file = "problems/tiny/antagonistic_paths_1d.toml";
    let o = run(&[
        "synth",
        file,
        "--solution",
        "antagonistic",
        "-q",
        "-o",
        &out,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let cert = json(&out);
    assert_eq!(cert["verdict"], "antagonistic");
    assert_eq!(
        cert["leader_plan"],
        serde_json::json!([["2"], ["0"], ["3/4"]])
    );
    assert_eq!(cert["worst_case"]["cost"], "-149/40");
    assert_eq!(cert["optimal"], true);
    assert_eq!(cert["cost_bound"], "-149/40");
    let facts = cert["proofs"][0]["facts"]
        .as_array()
        .expect("the proof's facts");
    assert!(
        facts.iter().any(|f| f["fact"] == "empty-path"),
        "the bound rests on an empty path: {facts:?}"
    );
    let o = run(&["verify", &out, "--second-opinion"]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("antagonistic-cost-at-least") && stdout(&o).contains("cvc5"),
        "{}",
        stdout(&o)
    );
    // a response map (the fact where a projection is past its budget) beside it: any map
    // along the path's rows is sound, so the proof still holds; without the rows that
    // make its play a successful response, `verify` refuses the fact and the claims
    let path = facts
        .iter()
        .find(|f| f["fact"] == "empty-path")
        .expect("an empty path")["rows"]
        .clone();
    let with = |rows: serde_json::Value, name: &str| {
        let mut c = cert.clone();
        c["proofs"][0]["facts"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({
                "fact": "response",
                "rows": rows,
                "offset": [["0"], ["1/4"], ["0"]],
                "moving": [{"t": 2, "input": 0, "gains": [{"t": 0, "input": 0, "gain": "-1/2"}]}],
            }));
        let f = dir.path().join(name).display().to_string();
        std::fs::write(&f, serde_json::to_string(&c).unwrap()).unwrap();
        f
    };
    assert_verifies(&with(path, "with-map.json"));
    let forged = with(serde_json::json!([]), "forged-map.json");
    assert_rejected(&forged, "a response map whose rows imply nothing");
    let o = run(&["verify", &forged]);
    assert!(
        stdout(&o).contains("does not imply a successful response"),
        "{}",
        stdout(&o)
    );
}

/// A run that stops before proving a bound of its own (here its iteration limit with no
/// patience, so no end-game proof) still states the first step's bound, proven over the
/// relaxation of that step: its proof lists the facts it used (none, though the run
/// learnt a counterexample after it), and `verify` re-derives it from those. A tighter
/// bound, true (the optimum's cost is −1) but not implied by those facts, is rejected.
#[test]
fn a_run_stopped_early_states_its_first_steps_proven_bound() {
    let dir = tmp();
    let out = dir.path().join("cert.json").display().to_string();
    let file = "problems/small/cooperative_1d.toml";
    let args = [
        "synth",
        file,
        "--solution",
        "cooperative",
        "--max-iters",
        "1",
        "--patience",
        "0",
        "-q",
        "-o",
        &out,
    ];
    let o = run(&args);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let cert = json(&out);
    assert_eq!(cert["certified"], true, "{cert}");
    assert_eq!(cert["history"].as_array().map(Vec::len), Some(1));
    assert_eq!(cert["counterexamples"].as_array().map(Vec::len), Some(1));
    assert_eq!(cert["cost_bound"], "-149/50", "{cert}");
    assert_eq!(cert["optimal"], false);
    let proof = &cert["proofs"][0];
    assert_eq!(proof["bound"], "-149/50", "{proof}");
    let facts = proof["facts"].as_array().map_or(0, Vec::len);
    assert_eq!(facts, 0, "the first step's proof used no fact: {proof}");
    assert_verifies(&out);
    // the same certificate claiming the optimum's cost as its bound
    let text = std::fs::read_to_string(&out).unwrap();
    let forged = text.replace("\"-149/50\"", "\"-1\"");
    assert_ne!(forged, text);
    let forged = write(dir.path(), "forged.json", &forged);
    assert_rejected(&forged, "cost-at-least");
}
