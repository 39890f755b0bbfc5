//! Differential testing (issue #8, item 3): random small problems (`common::random`:
//! horizon ≤ 3, ≤ 2 states, random F/G/U/∧/∨/¬ specs), four oracles that must agree:
//!
//! - the exact checker (`game::Checker`) on leader plans from a rational grid and on
//!   every engine's plan, each verdict re-judged by **brute force** over follower
//!   sequences from a rational grid: a grid response that is successful for the follower
//!   and breaks the leader (or does worse than the certified worst case) refutes a
//!   "certified" claim outright; a grid success refutes "antagonistic";
//! - the `qe` engine: its proven "no plan" and its proven margin bound `hi` must hold for
//!   every certified plan of that kind (grid plans, CEGIS's, its own);
//! - CEGIS: the same for its proven "no plan" and its proven cost lower bound.
//!
//! A second property ([`auto_optimality_claims_agree_with_qe`], issue 24) judges the
//! `--solution auto` certificate built from both kinds' CEGIS runs: its `optimal` and
//! `cost_bound` are claims over both kinds, judged by qe's optimum of each kind and by
//! the kinds' own outcomes (`common::claims`).
//!
//! Zero disagreements allowed. The case count comes from `PROPTEST_CASES` (default 128,
//! about a minute here; `make soak` runs 2,000). A failing case is shrunk by proptest and
//! printed as a problem file: keep it under `tests/regressions/differential/`, which
//! [`regressions_still_agree`] replays.

mod common;

use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

use common::{claims, random};
use stackstl::cegis::{Cegis, Kind, Outcome, Stop};
use stackstl::certificate;
use stackstl::dynamics::{self, Sequence};
use stackstl::game::{CheckOptions, CheckResult, Checker, FollowerModel, Verdict};
use stackstl::problem::Problem;
use stackstl::qe::{Qe, QeOutcome};
use stackstl::rational::{format_rational, parse_rational, Rat};
use stackstl::stl;

const LIMIT: Duration = Duration::from_secs(10);

/// `lo, lo + (hi−lo)/k, …, hi`.
fn grid(lo: &Rat, hi: &Rat, k: i64) -> Vec<Rat> {
    (0..=k)
        .map(|i| lo + (hi - lo) * Rat::new(i.into(), k.into()))
        .collect()
}

/// Every sequence of `n` steps over `values` (one input).
fn sequences(values: &[Rat], n: usize) -> Vec<Sequence> {
    let mut out: Vec<Sequence> = vec![Vec::new()];
    for _ in 0..n {
        out = out
            .into_iter()
            .flat_map(|s| {
                values.iter().map(move |v| {
                    let mut s = s.clone();
                    s.push(vec![v.clone()]);
                    s
                })
            })
            .collect();
    }
    out
}

/// One play, replayed exactly: admissible, follower spec, leader spec, leader robustness.
struct Play {
    admissible: bool,
    follower: bool,
    leader: bool,
    rho: Option<Rat>,
}

fn play(p: &Problem, plan: &Sequence, w: &Sequence) -> Play {
    let ok_in = dynamics::input_violation(&p.follower_set, w).is_none();
    let t = dynamics::simulate(p, plan, w).expect("shapes agree");
    let rho = match stl::robustness(&p.leader.core, &t, 0).unwrap() {
        stl::Ext::Fin(r) => Some(r),
        _ => None,
    };
    Play {
        admissible: ok_in && dynamics::state_violation(p, &t).is_none(),
        follower: stl::satisfied(&p.follower.core, &t, 0).unwrap(),
        leader: stl::satisfied(&p.leader.core, &t, 0).unwrap(),
        rho,
    }
}

/// Brute force against one checked plan: every grid follower sequence judged exactly.
fn judge(
    p: &Problem,
    r: &CheckResult,
    model: FollowerModel,
    followers: &[Sequence],
) -> Result<(), String> {
    let plan = &r.leader;
    let plan_in = dynamics::input_violation(&p.leader_set, plan).is_none();
    let fb = play(p, plan, &p.fallback);
    let plays: Vec<(usize, Play)> = followers
        .iter()
        .enumerate()
        .map(|(i, w)| (i, play(p, plan, w)))
        .filter(|(_, x)| x.admissible)
        .collect();
    let members = |rational: bool| {
        plays
            .iter()
            .filter(move |(_, x)| !rational || x.follower)
            .collect::<Vec<_>>()
    };
    let show = |i: usize| {
        format!(
            "{:?}",
            followers[i]
                .iter()
                .map(|u| format_rational(&u[0]))
                .collect::<Vec<_>>()
        )
    };
    let wc = r.worst_case.as_ref();
    let check_members = |rational: bool| -> Result<(), String> {
        let wc = wc.ok_or("a certified plan without worst case")?;
        for (i, x) in members(rational) {
            if !x.leader {
                return Err(format!(
                    "grid response {} {} and breaks the leader spec",
                    show(*i),
                    if rational {
                        "succeeds"
                    } else {
                        "is admissible"
                    }
                ));
            }
            if let Some(rho) = &x.rho {
                if rho < &wc.leader_robustness || (!wc.attained && rho == &wc.leader_robustness) {
                    return Err(format!(
                        "grid response {} has leader robustness {} below the certified worst case {}",
                        show(*i),
                        format_rational(rho),
                        format_rational(&wc.leader_robustness)
                    ));
                }
            }
        }
        if !plan_in || !fb.admissible {
            return Err("certified, but the plan leaves U_L or the fallback leaves X".into());
        }
        Ok(())
    };
    match r.verdict {
        Verdict::Cooperative => {
            check_members(true)?;
            let w = r.witness.as_ref().ok_or("no witness")?;
            let x = play(p, plan, w);
            if !(x.admissible && x.follower) {
                return Err("the witness is not a successful response".into());
            }
        }
        Verdict::Antagonistic => {
            if let Some((i, _)) = members(true).first() {
                return Err(format!(
                    "antagonistic, but grid response {} succeeds",
                    show(*i)
                ));
            }
            if !(plan_in && fb.admissible && fb.leader) {
                return Err("antagonistic, but the fallback play breaks the leader spec".into());
            }
            let wc = wc.ok_or("no worst case")?;
            if fb.rho.as_ref() != Some(&wc.leader_robustness) {
                return Err("antagonistic worst case is not the fallback's robustness".into());
            }
        }
        Verdict::Adversarial => check_members(false)?,
        Verdict::Refuted => match &r.counterexample {
            Some(cx) => {
                let x = play(p, plan, cx);
                let rational = model == FollowerModel::Rational;
                let breaks = x.admissible && (!rational || x.follower) && !x.leader;
                // or the fallback itself, when no response succeeds and it breaks φL
                let fallback =
                    rational && cx == &p.fallback && members(true).is_empty() && !fb.leader;
                if !(breaks || fallback) {
                    return Err("the counterexample does not replay".into());
                }
            }
            None => {
                let no_success = members(true).is_empty();
                let explained = !plan_in
                    || !fb.admissible
                    || (model == FollowerModel::Rational && no_success && !fb.leader);
                if !explained {
                    return Err(format!("refuted without a replayable reason: {}", r.reason));
                }
            }
        },
        Verdict::Unknown => {}
    }
    Ok(())
}

#[derive(Default, Debug)]
struct Stats {
    cases: usize,
    skipped: usize,
    plans_checked: usize,
    grid_plays: usize,
    certified: usize,
    qe_no_plan: usize,
    qe_proven_optimal: usize,
    cegis_no_plan: usize,
    unknown: usize,
}

fn kind_verdict(k: Kind) -> Verdict {
    match k {
        Kind::Cooperative => Verdict::Cooperative,
        Kind::Antagonistic => Verdict::Antagonistic,
        Kind::Adversarial => Verdict::Adversarial,
    }
}

/// All oracles on one problem; `picks` chooses the grid plans.
fn agree(text: &str, picks: &[usize], stats: &mut Stats) -> Result<(), String> {
    let p = match Problem::from_toml("random.toml", text) {
        Ok(p) => p,
        Err(_) => {
            stats.skipped += 1;
            return Ok(());
        }
    };
    stats.cases += 1;
    let n = p.horizon;
    let (ulo, uhi) = (
        p.leader_set.lower[0].clone().unwrap(),
        p.leader_set.upper[0].clone().unwrap(),
    );
    let (wlo, whi) = (
        p.follower_set.lower[0].clone().unwrap(),
        p.follower_set.upper[0].clone().unwrap(),
    );
    let followers = sequences(&grid(&wlo, &whi, 4), n);
    let leader_grid = sequences(&grid(&ulo, &uhi, 2), n);
    let checker = Checker::new(&p);
    let check = |plan: &Sequence, model: FollowerModel| {
        checker
            .check(
                plan,
                &CheckOptions {
                    follower: model,
                    timeout: Some(LIMIT),
                    ..CheckOptions::default()
                },
            )
            .map_err(|e| format!("checker error: {e}"))
    };
    // certified results per kind, from every source
    let mut certified: Vec<(Kind, String, CheckResult)> = Vec::new();
    let judge_all = |r: &CheckResult,
                     model: FollowerModel,
                     src: &str,
                     stats: &mut Stats|
     -> Result<(), String> {
        stats.plans_checked += 1;
        stats.grid_plays += followers.len();
        judge(&p, r, model, &followers).map_err(|e| {
            format!(
                "{src}: plan {:?} judged {}: {e}",
                r.leader
                    .iter()
                    .map(|u| format_rational(&u[0]))
                    .collect::<Vec<_>>(),
                r.verdict.as_str()
            )
        })
    };
    for &i in picks {
        let plan = &leader_grid[i % leader_grid.len()];
        for model in [FollowerModel::Rational, FollowerModel::Adversarial] {
            let r = check(plan, model)?;
            judge_all(&r, model, "grid plan", stats)?;
            if r.verdict == Verdict::Unknown {
                stats.unknown += 1;
            }
            for k in [Kind::Cooperative, Kind::Antagonistic, Kind::Adversarial] {
                if r.verdict == kind_verdict(k) {
                    certified.push((k, "grid plan".into(), r.clone()));
                }
            }
        }
    }
    for k in [Kind::Cooperative, Kind::Antagonistic, Kind::Adversarial] {
        let model = if k == Kind::Adversarial {
            FollowerModel::Adversarial
        } else {
            FollowerModel::Rational
        };
        let qe = Qe::new(&p).with_timeout(Some(LIMIT)).run(k);
        if let Stop::Refuted(why) | Stop::Disputed(why) = &qe.stop {
            return Err(format!(
                "qe {}: the solvers or the checker disagree: {why}",
                k.as_str()
            ));
        }
        // (a continuous follower space can keep CEGIS iterating: 10 iterations, 5 s)
        let cg = Cegis::new(&p)
            .with_iter_limit(10)
            .with_timeout(Some(LIMIT / 2))
            .run(k);
        let mut mine: Vec<(String, CheckResult)> = certified
            .iter()
            .filter(|(kk, _, _)| *kk == k)
            .map(|(_, s, r)| (s.clone(), r.clone()))
            .collect();
        for (src, best) in [("qe", &qe.best), ("cegis", &cg.best)] {
            if let Some(r) = best {
                if r.verdict != kind_verdict(k) {
                    return Err(format!(
                        "{src} {}: best plan has verdict {}",
                        k.as_str(),
                        r.verdict.as_str()
                    ));
                }
                judge_all(r, model, src, stats)?;
                // an engine's plan, checked again from scratch
                let again = check(&r.leader, model)?;
                if again.verdict != r.verdict
                    || again.worst_case.as_ref().map(|w| &w.leader_robustness)
                        != r.worst_case.as_ref().map(|w| &w.leader_robustness)
                {
                    return Err(format!("{src} {}: a re-check disagrees", k.as_str()));
                }
                mine.push((src.to_string(), r.clone()));
            }
        }
        stats.certified += mine.len();
        let margin = |r: &CheckResult| r.worst_case.as_ref().map(|w| w.leader_robustness.clone());
        if qe.stop == Stop::NoPlan {
            stats.qe_no_plan += 1;
            if let Some((src, _)) = mine.first() {
                return Err(format!(
                    "qe proves no {} plan, but {src} has a certified one",
                    k.as_str()
                ));
            }
        }
        if cg.stop == Stop::NoPlan {
            stats.cegis_no_plan += 1;
            if let Some((src, _)) = mine.first() {
                return Err(format!(
                    "cegis proves no {} plan, but {src} has a certified one",
                    k.as_str()
                ));
            }
        }
        if qe.stop.unanswered() {
            stats.unknown += 1;
        }
        if let (Some(hi), Some(lo)) = (&qe.hi, &qe.lo) {
            let strict_proof = hi == lo;
            if strict_proof {
                stats.qe_proven_optimal += 1;
            }
            for (src, r) in &mine {
                let Some(m) = margin(r) else { continue };
                if (strict_proof && &m > lo) || (!strict_proof && &m >= hi) {
                    return Err(format!(
                        "{src}'s certified {} margin {} refutes qe's proven bound (hi {}, lo {})",
                        k.as_str(),
                        format_rational(&m),
                        format_rational(hi),
                        format_rational(lo)
                    ));
                }
            }
        }
        if let Some(b) = &cg.proven_bound {
            for (src, r) in &mine {
                let Some(w) = &r.worst_case else { continue };
                if &w.cost < b {
                    return Err(format!(
                        "{src}'s certified {} cost {} is below cegis's proven bound {}",
                        k.as_str(),
                        format_rational(&w.cost),
                        format_rational(b)
                    ));
                }
            }
        }
        // with effort weight 0 and robustness weight 1 the cost is −ρ
        for (src, r) in &mine {
            if let Some(w) = &r.worst_case {
                if w.cost != -w.leader_robustness.clone() {
                    return Err(format!(
                        "{src}: cost {} is not −ρ",
                        format_rational(&w.cost)
                    ));
                }
            }
        }
    }
    Ok(())
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(128)
}

#[test]
fn engines_checker_and_brute_force_agree() {
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 200,
        ..Config::default()
    });
    let stats = std::cell::RefCell::new(Stats::default());
    let strategy = (
        proptest::collection::vec(any::<u8>(), 0..48),
        proptest::collection::vec(any::<usize>(), 3),
    );
    let result = runner.run(&strategy, |(bytes, picks)| {
        let spec = random::problem(&bytes);
        let text = spec.toml();
        agree(&text, &picks, &mut stats.borrow_mut())
            .map_err(|e| TestCaseError::fail(format!("{e}\n--- problem ---\n{text}")))
    });
    let s = stats.borrow();
    eprintln!("differential: {s:?}");
    if let Err(e) = result {
        panic!("disagreement (minimized):\n{e}");
    }
}

/// Every kept disagreement (none found so far; the folder holds hand-made edge cases).
#[test]
fn regressions_still_agree() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions/differential");
    let mut stats = Stats::default();
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("the regression folder") {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            agree(&text, &[0, 4, 8, 13, 26], &mut stats)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
    }
    assert!(n > 0 && stats.skipped == 0, "{stats:?}");
}

/// What the oracles found about the `auto` certificates' claims.
#[derive(Default, Debug)]
struct ClaimStats {
    cases: usize,
    skipped: usize,
    certified: usize,
    optimal_claims: usize,
    optimal_claims_qe_decided: usize,
    cost_bounds: usize,
    qe_both_decided: usize,
    cegis_undecided: usize,
    optimal_claims_cegis_undecided: usize,
}

/// qe's verdict on one kind's optimum cost (effort weight 0: cost = −margin):
/// `Some(Some(c))` the optimum `c` (converged: `lo = hi`, "margin > lo" proven
/// infeasible), `Some(None)` no plan (+∞), `None` undecided.
fn qe_optimum(o: &QeOutcome) -> Option<Option<Rat>> {
    match o.stop {
        Stop::NoPlan => Some(None),
        Stop::Converged if o.lo.is_some() && o.lo == o.hi => Some(o.lo.clone().map(|m| -m)),
        _ => None,
    }
}

fn kind_named(s: &str) -> Option<Kind> {
    [Kind::Cooperative, Kind::Antagonistic]
        .into_iter()
        .find(|k| k.as_str() == s)
}

/// The `--solution auto` certificate (issue 24) against `qe` on both kinds. With effort
/// weight 0 the cost is −ρ, so qe's margin optimum is the cost optimum. Its `optimal`
/// and `cost_bound` are claims over both kinds:
/// (i) `optimal: true` ⇒ its cost is the minimum over kinds of qe's proven optimum (no
///     plan = +∞) whenever qe decided both kinds, and no certified plan of either kind
///     is cheaper in any case;
/// (ii) a stated `cost_bound` is ≤ the cost of every certified plan of either kind
///     (qe's, and CEGIS's own);
/// (iii) a certified plan's cost is ≥ qe's proven optimum of its kind (and so of both);
/// (iv) the claims are backed by CEGIS's own outcomes ([`claims::unbacked_claims`]:
///     `optimal` only when both kinds are decided, `cost_bound` only from proven bounds).
/// Each kind's iteration limit is drawn (1–10), so undecided kinds come up.
fn auto_claims(text: &str, iters: [usize; 2], stats: &mut ClaimStats) -> Result<(), String> {
    let p = match Problem::from_toml("random.toml", text) {
        Ok(p) => p,
        Err(_) => {
            stats.skipped += 1;
            return Ok(());
        }
    };
    stats.cases += 1;
    let kinds = [Kind::Cooperative, Kind::Antagonistic];
    // as `synth --solution auto` runs them: one engine, the kinds in order; each kind's
    // iteration limit is drawn, so that undecided kinds (the case) come up
    let mut engine = Cegis::new(&p).with_timeout(Some(LIMIT / 2));
    let samples = engine.samples();
    let mut outcomes: Vec<Outcome> = Vec::new();
    for (k, n) in kinds.into_iter().zip(iters) {
        engine = engine.with_iter_limit(n);
        outcomes.push(engine.run(k));
    }
    let run = stackstl::synth::SynthRun::from_outcomes(
        stackstl::synth::Solution::Auto,
        outcomes.clone(),
        samples,
        Duration::ZERO,
    );
    let cert = certificate::from_run(&p, &run);
    if outcomes
        .iter()
        .any(|o| !matches!(o.stop, Stop::Optimal | Stop::NoPlan))
    {
        stats.cegis_undecided += 1;
        if cert.optimal == Some(true) {
            stats.optimal_claims_cegis_undecided += 1;
        }
    }
    let mut qe = Vec::new();
    for k in kinds {
        let o = Qe::new(&p).with_timeout(Some(LIMIT)).run(k);
        if let Stop::Refuted(why) | Stop::Disputed(why) = &o.stop {
            return Err(format!(
                "qe {}: the solvers or the checker disagree: {why}",
                k.as_str()
            ));
        }
        qe.push(o);
    }
    let summary = || {
        let cg = outcomes
            .iter()
            .map(|o| {
                format!(
                    "cegis {}: {:?}, cost {:?}, bound {:?}",
                    o.kind.as_str(),
                    o.stop,
                    o.best
                        .as_ref()
                        .and_then(|b| b.worst_case.as_ref())
                        .map(|w| format_rational(&w.cost)),
                    o.proven_bound.as_ref().map(format_rational)
                )
            })
            .chain(qe.iter().map(|o| {
                format!(
                    "qe {}: {:?}, lo {:?}, hi {:?}",
                    o.kind.as_str(),
                    o.stop,
                    o.lo.as_ref().map(format_rational),
                    o.hi.as_ref().map(format_rational)
                )
            }))
            .collect::<Vec<_>>()
            .join("; ");
        format!(
            "certificate: verdict {}, optimal {:?}, cost {:?}, cost_bound {:?}\n{cg}",
            cert.verdict,
            cert.optimal,
            cert.worst_case.as_ref().map(|w| w.cost.clone()),
            cert.cost_bound
        )
    };
    let rat = |s: &str| parse_rational(s).map_err(|e| format!("certificate number {s}: {e}"));
    // every certified plan of either kind, from both engines
    let mut plans: Vec<(String, Rat)> = Vec::new();
    for (src, best) in qe
        .iter()
        .map(|o| ("qe", o.kind, &o.best))
        .chain(outcomes.iter().map(|o| ("cegis", o.kind, &o.best)))
        .map(|(s, k, b)| (format!("{s} {}", k.as_str()), b))
    {
        if let Some(w) = best.as_ref().and_then(|b| b.worst_case.as_ref()) {
            plans.push((src, w.cost.clone()));
        }
    }
    let optima: Vec<Option<Option<Rat>>> = qe.iter().map(qe_optimum).collect();
    if optima.iter().all(Option::is_some) {
        stats.qe_both_decided += 1;
    }
    let certified = cert.certified == Some(true);
    let cost = match (&cert.worst_case, certified) {
        (Some(w), true) => Some(rat(&w.cost)?),
        _ => None,
    };
    // (iii) a certified plan is no cheaper than qe proves possible for its kind
    if let Some(c) = &cost {
        stats.certified += 1;
        let k = kind_named(cert.verdict.as_str())
            .ok_or_else(|| format!("a certified auto plan of verdict {}", cert.verdict))?;
        let o = &qe[kinds.iter().position(|x| *x == k).unwrap()];
        if o.stop == Stop::NoPlan {
            return Err(format!(
                "qe proves no {} plan, but the certificate returns one\n{}",
                k.as_str(),
                summary()
            ));
        }
        if let Some(hi) = &o.hi {
            // cost = −margin; no plan has margin ≥ hi (> hi when lo = hi)
            let m = -c.clone();
            let exact = o.lo.as_ref() == Some(hi);
            if (exact && &m > hi) || (!exact && &m >= hi) {
                return Err(format!(
                    "(iii) the certified {} cost {} is below qe's proven optimum (margin bound {}{})\n{}",
                    k.as_str(),
                    format_rational(c),
                    if exact { "≤ " } else { "< " },
                    format_rational(hi),
                    summary()
                ));
            }
        }
    }
    // (ii) a stated cost bound is below every certified plan of either kind
    if let Some(b) = &cert.cost_bound {
        stats.cost_bounds += 1;
        let b = rat(b)?;
        for (src, c) in &plans {
            if c < &b {
                return Err(format!(
                    "(ii) cost_bound {} is above the certified {src} plan's cost {}\n{}",
                    format_rational(&b),
                    format_rational(c),
                    summary()
                ));
            }
        }
    }
    // (i) an optimal claim is the optimum over both kinds
    if cert.optimal == Some(true) {
        stats.optimal_claims += 1;
        let c = cost
            .clone()
            .ok_or_else(|| format!("optimal: true without a certified plan\n{}", summary()))?;
        for (src, other) in &plans {
            if other < &c {
                return Err(format!(
                    "(i) optimal: true at cost {}, but the certified {src} plan costs {}\n{}",
                    format_rational(&c),
                    format_rational(other),
                    summary()
                ));
            }
        }
        if optima.iter().all(Option::is_some) {
            stats.optimal_claims_qe_decided += 1;
            let best = optima.iter().flatten().flatten().min();
            if best != Some(&c) {
                return Err(format!(
                    "(i) optimal: true at cost {}, but qe's optimum over both kinds is {}\n{}",
                    format_rational(&c),
                    best.map_or("+∞ (no plan)".into(), format_rational),
                    summary()
                ));
            }
        }
    }
    // (iv) every claim is backed by the kinds' own outcomes (decided, bounds proven)
    let unbacked = claims::unbacked_claims(&cert, &outcomes);
    if !unbacked.is_empty() {
        return Err(format!("(iv) {}\n{}", unbacked.join("; "), summary()));
    }
    Ok(())
}

fn claim_cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200)
}

/// Issue 24, item 4: the `auto` certificate's `optimal` and `cost_bound` against qe on
/// random problems ([`auto_claims`]). The case count comes from `PROPTEST_CASES`
/// (default 200, about 30 s here); a failing case is printed as a problem file, with the
/// iteration limits drawn.
#[test]
fn auto_optimality_claims_agree_with_qe() {
    let mut runner = TestRunner::new(Config {
        cases: claim_cases(),
        failure_persistence: None,
        max_shrink_iters: 100,
        ..Config::default()
    });
    let stats = std::cell::RefCell::new(ClaimStats::default());
    // the problem, and each kind's CEGIS iteration limit
    let strategy = (
        proptest::collection::vec(any::<u8>(), 0..48),
        1..=10usize,
        1..=10usize,
    );
    let result = runner.run(&strategy, |(bytes, co, an)| {
        let text = random::problem(&bytes).toml();
        auto_claims(&text, [co, an], &mut stats.borrow_mut()).map_err(|e| {
            TestCaseError::fail(format!(
                "{e}\niteration limits: cooperative {co}, antagonistic {an}\n--- problem ---\n{text}"
            ))
        })
    });
    let s = stats.borrow();
    eprintln!("auto claims: {s:?}");
    if let Err(e) = result {
        panic!("a wrong auto claim (minimized):\n{e}");
    }
}
