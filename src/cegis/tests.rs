use super::relaxation::units_between;
use super::*;
use crate::encode::StateEncoding;
use crate::problem::tests::case1;
use num_traits::Signed;

fn margin(step: Step) -> Rat {
    match step {
        Step::Plan { margin, .. } => margin,
        _ => panic!("no plan"),
    }
}

fn zero_tracking(p: &Problem) -> robust::Tracking {
    robust::Tracking {
        base: vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon],
        rows: Vec::new(),
        pivots: Vec::new(),
    }
}

#[test]
fn a_margin_step_past_its_budget_goes_on_in_the_other_order() {
    let p = case1();
    let mut first = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    let optimum = margin(first.solve(None));
    assert_eq!(first.order, Order::Construction);
    assert_eq!(optimum, Rat::new(607.into(), 1600.into()));
    // one resource unit: construction order gives up at once, the other answers
    let mut starved = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    starved.budgets.margin = 1;
    assert_eq!(margin(starved.solve(None)), optimum);
    assert_eq!(starved.order, Order::Untracked);
    assert!(starved.margin_usage > 0);
    // a rebuild (`--no-incremental`) keeps the way it was given up
    assert_eq!(Backend::rebuilt(&starved).unwrap().order, Order::Untracked);
    // moving counterexamples: added before, not after
    let tr = zero_tracking(&p);
    let (n, held) = (
        first.margin_facts.len(),
        first.margin_opt.get_assertions().len(),
    );
    first.add_tracking(&tr);
    assert!(first.margin_facts.len() > n);
    assert!(first.margin_opt.get_assertions().len() > held);
    let n = starved.margin_facts.len();
    starved.add_tracking(&tr);
    assert_eq!(starved.margin_facts.len(), n);
    // and those added before the switch leave the rebuilt optimizer
    first.untrack();
    assert_eq!(first.margin_opt.get_assertions().len(), held);
    assert_eq!(margin(first.solve(None)), optimum);
}

#[test]
fn a_steps_bound_is_proven_by_a_fresh_query() {
    // case 1's first step is margin first (its combined objective is past the budget at
    // once): its optimum 607/1600 and anything above it are proven, 1/100 below is not
    let p = case1();
    let mut s = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    let optimum = margin(s.solve(None));
    assert!(s.mode().lexicographic);
    assert_eq!(s.prove_margin(&optimum, None), Some(true));
    assert_eq!(s.prove_margin(&(&optimum + Rat::one()), None), Some(true));
    let below = &optimum - Rat::new(1.into(), 100.into());
    assert_eq!(s.prove_margin(&below, None), Some(false));
    // the combined objective: a 1-D problem whose step stays combined
    let p = three_paths();
    let mut s = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    let Step::Plan { bound, .. } = s.solve(None) else {
        panic!("no plan")
    };
    assert!(!s.mode().lexicographic);
    assert_eq!(s.prove_bound(&bound, None), Some(true));
    assert_eq!(s.prove_bound(&(&bound + Rat::one()), None), Some(false));
}

/// A step's bound that the best certified plan beats is never claimed, and no proof is
/// tried for it (the regression: the system's Z3 4.8.12 reported a combined step's
/// optimum 1.000002 on multi-agent's antagonistic relaxation, where a plan of cost
/// −0.999998 was certified, and its attained bound was taken as the proof).
#[test]
fn a_bound_the_certified_plan_beats_is_never_claimed() {
    let p = three_paths();
    let opts = check_options(Kind::Cooperative, None, StateEncoding::Affine);
    let checker = Checker::new(&p);
    let best = random_plans(&p, 40, 7, None)
        .into_iter()
        .filter_map(|plan| checker.check(&plan, &opts).ok())
        .find(|r| r.verdict == Verdict::Cooperative && r.worst_case.is_some())
        .expect("a certified plan");
    let w = best.worst_case.clone().unwrap();
    let mut out = Outcome::empty(Kind::Cooperative, EngineName::Cegis, Vec::new());
    out.best = Some(best);
    let up = |r: &Rat| r + Rat::new(1.into(), 1000.into());
    assert!(contradicted(&out, &up(&w.cost), None));
    assert!(!contradicted(&out, &w.cost, None));
    assert!(contradicted(
        &out,
        &w.cost,
        Some(&(&w.leader_robustness - Rat::new(1.into(), 1000.into())))
    ));
    assert!(!contradicted(&out, &w.cost, Some(&w.leader_robustness)));
    // a relaxation that "proves" the false bound (here: no facts of the kind beyond the
    // plan set, so a claim above the certified cost is refuted by a fresh query anyway)
    // is not even asked: nothing is recorded
    let s = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    prove_gap(&s, &mut out, &up(&w.cost), &w.leader_robustness, None);
    assert_eq!(out.proven_bound, None);
    assert_eq!(close(&s, &mut out, &up(&w.cost), &Rat::one(), None), None);
    assert_eq!(out.proven_bound, None);
}

#[test]
fn units_between_readings_survive_the_32_bit_wrap() {
    assert_eq!(units_between(10, 25), 15);
    assert_eq!(units_between(u64::from(u32::MAX) - 4, 5), 10);
}

/// A cooperative synthesis encoding of `p` and its first plan as the robust step's seed.
fn seeded(p: &Problem) -> (Synth<'_>, [(Sequence, Rat); 1]) {
    let mut s = Synth::new(p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    let Step::Plan { plan, margin, .. } = s.solve(None) else {
        panic!("no plan")
    };
    (s, [(plan, margin)])
}

/// Two cooperative iterations with this LP budget, in a Z3 context of their own (a
/// run's search depends on what its context held before it).
fn two_iterations(p: &Problem, expansion: usize, local: bool) -> Outcome {
    z3::with_z3_config(&z3::Config::new(), || {
        let mut c = Cegis::new(p).with_iter_limit(2).with_local_search(local);
        c.budgets.expansion = expansion;
        c.run(Kind::Cooperative)
    })
}

/// Per iteration, the certified cost of the robust step's plan.
fn robust(o: &Outcome) -> Vec<Option<Rat>> {
    o.history.iter().map(|i| i.robust.clone()).collect()
}

#[test]
fn a_robust_step_out_of_resources_keeps_its_multipliers_for_the_retry() {
    let p = case1();
    let (mut s, seeds) = seeded(&p);
    let starved = RobustBudget {
        rlimit: 1,
        lps: EXPANSION_BUDGET,
    };
    assert_eq!(s.robust(&seeds, None, Some(starved)), Err(OutOfBudget));
    assert!(s.robust_cache.is_some(), "the expansion ran and is kept");
    let (plan, r) = s
        .robust(&seeds, None, None)
        .unwrap()
        .expect("a robust plan");
    assert_eq!(r, Rat::new(47.into(), 128.into()));
    assert!(dynamics::input_violation(&p.leader_set, &plan).is_none());
    // doubling stops where the budget cannot grow
    let top = RobustBudget {
        rlimit: u32::MAX,
        lps: usize::MAX,
    };
    assert_eq!(top.doubled(), None);
    assert_eq!(starved.doubled().map(|b| b.rlimit), Some(2));
}

#[test]
fn a_robust_step_past_its_budget_waits_for_a_certified_plan() {
    let p = case1();
    let run = |expansion: usize| two_iterations(&p, expansion, false);
    // case 1's expansion: 30 binding atoms × 6 paths = 180 LPs
    let on_time = run(EXPANSION_BUDGET);
    let deferred = run(100);
    assert!(robust(&on_time)[0].is_some(), "{:?}", robust(&on_time));
    assert_eq!(robust(&deferred)[0], None);
    // iteration 1 certified a plan: iteration 2 tries again at twice the budget and
    // finds the same robust plan (its effort polish may differ in the last digits)
    let (late, first) = (
        robust(&deferred)[1].clone().expect("tried again"),
        robust(&on_time)[0].clone().unwrap(),
    );
    assert!((&late - &first).abs() < Rat::new(1.into(), 100_000.into()));
    // a quarter of the LPs: the retry at twice the budget is still short
    let short = run(45);
    assert!(robust(&short).iter().all(Option::is_none));
}

#[test]
fn the_local_search_plan_is_inside_the_restriction() {
    let p = case1();
    let (mut s, seeds) = seeded(&p);
    let (rc, skeleton) = s
        .expanded(&seeds, None, None, false)
        .unwrap()
        .expect("bounds");
    assert!(!skeleton);
    let (plan, r) = s
        .isolated(&rc, |w, rc| w.robust_local(rc, &seeds[0].0, None, u32::MAX))
        .expect("a local plan");
    // the LP's margin, and the exact worst case of its plan at least that (its rows
    // held at a slack): measured 0.3584 against the full optimization's 47/128
    assert!(r > Rat::new(35.into(), 100.into()) && r < Rat::new(47.into(), 128.into()));
    let c = Checker::new(&p)
        .check(&plan, &CheckOptions::default())
        .unwrap();
    assert_eq!(c.verdict, Verdict::Cooperative, "{}", c.reason);
    assert!(c.worst_case.unwrap().leader_robustness >= r);
}

#[test]
fn a_local_search_runs_on_the_skeleton_past_the_lp_budget() {
    let p = case1();
    // case 1's full expansion is 180 LPs; its skeleton's, fewer
    let run = |local: bool| two_iterations(&p, 100, local);
    let (with, without) = (run(true), run(false));
    assert_eq!(robust(&without)[0], None);
    // a plan at once from the skeleton's bounds, then the full step at twice the
    // budget on iteration 2, as without the local search
    let first = robust(&with)[0].clone().expect("the local search's plan");
    let late = robust(&with)[1].clone().expect("the full step, deferred");
    assert!(late < first, "{late} vs {first}");
    let alone = robust(&without)[1].clone().unwrap();
    assert!((&late - &alone).abs() < Rat::new(1.into(), 100_000.into()));
}

#[test]
fn lp_max_holds_its_rows_at_the_slack() {
    // max x subject to 2 − x ≥ 0 and x − y ≥ 0, y free: x = 2 − slack
    let row = |terms: &[(usize, i64)], k: i64| {
        let mut e = Lin::constant(Rat::from_integer(k.into()));
        for &(v, c) in terms {
            e.add_scaled(&Lin::var(v), &Rat::from_integer(c.into()));
        }
        (e, false)
    };
    let rows = [row(&[(0, -1)], 2), row(&[(0, 1), (1, -1)], 0)];
    let v = lp_max(&rows, &[], 2, 0, None, false).expect("optimal");
    assert!((v[0] - (2.0 - LOCAL_SLACK)).abs() < 1e-9, "{v:?}");
    assert!(v[0] - v[1] >= LOCAL_SLACK - 1e-12);
    // unbounded: no optimum
    assert!(lp_max(&rows[1..], &[], 2, 0, None, false).is_none());
    // x = 2 as two rows: empty at the slack, x = 2 with the strict rows only at it
    let eq = [row(&[(0, -1)], 2), row(&[(0, 1)], -2)];
    assert!(lp_max(&eq, &[], 1, 0, None, false).is_none());
    let v = lp_max(&eq, &[], 1, 0, None, true).expect("optimal");
    assert!((v[0] - 2.0).abs() < 1e-9, "{v:?}");
    // the dynamics' equalities (state variables) hold exactly, not at the slack: max x
    // subject to 2 − y ≥ 0 and x − y − 1 = 0, so x = 3 − slack and x − y = 1
    let mut tie = Lin::var(0);
    tie.add_scaled(&Lin::var(1), &-Rat::one());
    tie.constant = -Rat::one();
    let v = lp_max(&[row(&[(1, -1)], 2)], &[tie], 2, 0, None, false).expect("optimal");
    assert!((v[0] - v[1] - 1.0).abs() < 1e-12, "{v:?}");
    assert!((v[0] - (3.0 - LOCAL_SLACK)).abs() < 1e-9, "{v:?}");
    // and an equality with no room: x = 2 and x ≤ 1 − slack is empty
    let mut two = Lin::var(0);
    two.constant = -Rat::from_integer(2.into());
    assert!(lp_max(&[row(&[(0, -1)], 1)], &[two], 1, 0, None, false).is_none());
}

/// A 1-D game whose follower has three paths (reach 2 at t = 1, 2 or 3) and whose
/// leader's robustness comes from different atoms along them.
const THREE_PATHS: &str = r#"
name = "three-paths-1d"
horizon = 3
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
leader = { uL = [-2, 2] }
follower = { uF = [-1, 1] }
[leader]
spec = "G[1,3] x <= 4 & F[3,3] x >= 1"
[follower]
spec = "F[1,3] x >= 2"
[cost]
effort = { weight = "1/100", norm = "l1" }
robustness_weight = 1
"#;

fn three_paths() -> Problem {
    inline("three_paths", THREE_PATHS)
}

/// A problem file's text, loaded (through a file of its own in the temporary dir).
fn inline(name: &str, text: &str) -> Problem {
    let dir = std::env::temp_dir().join(format!("stackstl-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let p = Problem::load(&path).expect("loads");
    std::fs::remove_dir_all(&dir).ok();
    p
}

/// A 1-D game with two follower inputs and a two-path follower spec (reach 1, or stay at
/// −3 or below from t = 2 on): pushing down far enough blocks the first path, too far
/// opens the second, so some plans are antagonistic and some are not.
const TWO_PATHS_TWO_INPUTS: &str = r#"
name = "two-paths-two-inputs-1d"
horizon = 3
[system]
state = ["x"]
leader_inputs = ["uL"]
follower_inputs = ["a", "b"]
A = [[1]]
B_leader = [[1]]
B_follower = [[1, 1]]
initial = [0]
[bounds]
state = { x = [-10, 10] }
leader = { uL = [-1, 1] }
follower = { a = ["-1/4", "1/4"], b = ["-1/4", "1/4"] }
[leader]
spec = "F[3,3] x <= -1"
[follower]
spec = "F[1,3] x >= 1 | G[2,3] x <= -3"
fallback = "zero"
"#;

#[test]
fn response_maps_keep_the_antagonistic_relaxation_a_relaxation() {
    // Soundness of every response map, on random plans that the exact checker judges:
    // each map's sequence meets its path at its own plan (so the fact excludes that
    // plan: the test can fail), and every antagonistic plan stays admitted at its
    // fallback margin however many maps were added.
    let p = inline("two_paths_two_inputs", TWO_PATHS_TWO_INPUTS);
    let maps = dynamics::AffineMaps::new(&p);
    let checker = Checker::new(&p);
    let opts = check_options(Kind::Antagonistic, None, StateEncoding::Affine);
    let (mut valid, mut learnt) = (Vec::new(), Vec::new());
    for plan in random_plans(&p, 60, 5, None) {
        let r = checker.check(&plan, &opts).unwrap();
        if r.verdict == Verdict::Antagonistic {
            valid.push((plan, r.worst_case.unwrap().leader_robustness));
            continue;
        }
        let Some(c) = r.witness.or(r.counterexample) else {
            continue;
        };
        let traj = dynamics::simulate(&p, &plan, &c).unwrap();
        let Some(rows) = relax::followed_path(&p, &traj) else {
            continue;
        };
        let map = relax::response_map(&p, &maps, &plan, &c, &rows, None).expect("c meets its path");
        let v = map.at(&plan);
        assert!(
            v.iter().all(|u| p.follower_set.contains(u)),
            "{plan:?}: {v:?}"
        );
        let tv = dynamics::simulate(&p, &plan, &v).unwrap();
        assert!(rows.iter().all(|r| r.holds(&tv)), "{plan:?}: {v:?}");
        learnt.push((plan, map));
    }
    assert!(valid.len() >= 3, "{} antagonistic plans", valid.len());
    assert!(learnt.len() >= 3, "{} maps", learnt.len());
    assert!(
        learnt.iter().any(|(_, m)| !m.gains.is_empty()),
        "no map moves"
    );
    let mut s = Synth::new(&p, Kind::Antagonistic, 5_000_000, StateEncoding::Affine);
    for (_, m) in &learnt {
        assert!(s.add_response(m));
    }
    for (plan, rho) in &valid {
        assert_eq!(s.admits(plan, rho), SatResult::Sat, "{plan:?} at {rho}");
    }
    let low = Rat::from_integer((-100).into());
    for (plan, _) in &learnt {
        assert_eq!(s.admits(plan, &low), SatResult::Unsat, "{plan:?}");
    }
    // the cooperative kind takes none
    let mut coop = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    assert!(!coop.add_response(&learnt[0].1));
}

/// Random plans, deterministic: on a grid of U_L's box (eighths), or (`around`) within
/// a plan, each entry scaled down by up to half a percent.
fn random_plans(p: &Problem, n: usize, seed: u64, around: Option<&Sequence>) -> Vec<Sequence> {
    let mut state = seed;
    let mut next = move |k: i64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        Rat::from_integer((((state >> 33) as i64) % k).into())
    };
    let int = |k: i64| Rat::from_integer(k.into());
    (0..n)
        .map(|_| {
            (0..p.horizon)
                .map(|t| {
                    (0..p.leader_inputs.len())
                        .map(|j| {
                            let lo = p.leader_set.lower[j].clone().unwrap();
                            let hi = p.leader_set.upper[j].clone().unwrap();
                            match around {
                                None => &lo + (&hi - &lo) * next(9) / int(8),
                                Some(base) => {
                                    let v = &base[t][j] * (int(1) - next(11) / int(2_000));
                                    v.clamp(lo, hi)
                                }
                            }
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// The certified cooperative plans among `plans`, with their attained worst cases.
fn worst_cases(p: &Problem, plans: Vec<Sequence>) -> Vec<(Sequence, Sequence, Rat)> {
    let checker = Checker::new(p);
    let opts = check_options(Kind::Cooperative, None, StateEncoding::Affine);
    plans
        .into_iter()
        .filter_map(|plan| {
            let r = checker.check(&plan, &opts).ok()?;
            let w = r
                .worst_case
                .filter(|w| w.attained && r.verdict == Verdict::Cooperative)?;
            Some((plan, w.response?, w.leader_robustness))
        })
        .collect()
}

#[test]
fn kkt_candidates_keep_the_relaxation_a_relaxation() {
    // Soundness of every KKT candidate, on random plans whose true worst case the exact
    // checker computes: a valid plan at its worst-case margin stays admitted however
    // many candidates were added; and each candidate binds at its own plan (no margin
    // above the worst case there), so the test can fail.
    let plan = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper/plans/cooperative.json"
    );
    let shipped = crate::io::load_plan(std::path::Path::new(plan))
        .unwrap()
        .leader;
    for (name, p, around) in [
        ("three paths", three_paths(), None),
        ("case 1", case1(), Some(&shipped)),
    ] {
        let seen = worst_cases(&p, random_plans(&p, 40, 7, around));
        assert!(seen.len() >= 4, "{name}: {} certified plans", seen.len());
        let mut s = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
        let mut added = Vec::new();
        for (plan, resp, rho) in &seen {
            if s.add_kkt(plan, resp, rho, None).is_some() {
                added.push((plan.clone(), rho.clone()));
            }
        }
        assert!(!added.is_empty(), "{name}: no KKT candidate added");
        for (plan, _, rho) in &seen {
            assert_eq!(
                s.admits(plan, rho),
                SatResult::Sat,
                "{name}: {plan:?} at {rho}"
            );
        }
        for (plan, rho) in &added[..1] {
            let above = rho + Rat::new(1.into(), 10.into());
            assert_eq!(s.admits(plan, &above), SatResult::Unsat, "{name}: {plan:?}");
        }
    }
}

/// A path past [`facts::PROJECTION_MAX_VARS`] builds nothing for its projection (terms
/// made and left unused changed Z3's later searches), and its response map is taken.
#[test]
fn a_path_past_the_projections_size_builds_nothing() {
    let long = TWO_PATHS_TWO_INPUTS.replace("horizon = 3", "horizon = 33");
    let p = inline("long_two_inputs", &long);
    assert!(p.horizon * p.follower_inputs.len() > facts::PROJECTION_MAX_VARS);
    let mut s = Synth::new(&p, Kind::Antagonistic, 5_000_000, StateEncoding::Affine);
    let before = s.enc.var_count();
    let rows = relax::admissibility_rows(&p);
    assert!(!s.add_fact(&Fact::EmptyPath(rows.clone())));
    assert_eq!((s.enc.var_count(), s.empty_paths), (before, 0));
    let zeros = vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon];
    let plan = vec![vec![Rat::zero(); 1]; p.horizon];
    let maps = dynamics::AffineMaps::new(&p);
    let map = relax::response_map(&p, &maps, &plan, &zeros, &rows, None).expect("a map");
    assert!(s.add_fact(&Fact::Response(map)));
}

/// A projection larger than [`facts::PROJECTION_MAX_VARS`] is not tried (Z3's `qe` tactic
/// overran its time limit by seconds and grew to gigabytes at horizon 1,200), and one
/// below it is exact: `∃ y_1..y_n: x ≤ y_1 ≤ … ≤ y_n ≤ 1` is `x ≤ 1`.
#[test]
fn a_projection_past_its_size_is_not_tried() {
    use z3::ast::Real;
    let chain = |n: usize| {
        let x = Real::new_const("x");
        let ys: Vec<Real> = (0..n).map(|i| Real::new_const(format!("y{i}"))).collect();
        let mut body = vec![
            x.le(&ys[0]),
            ys[n - 1].le(Real::from_big_rational(&Rat::one())),
        ];
        body.extend(ys.windows(2).map(|w| w[0].le(&w[1])));
        (x, ys, crate::encode::conjunction(body))
    };
    let (x, ys, body) = chain(20);
    let projected = facts::project(&ys, &body).expect("20 variables are projected");
    let s = z3::Solver::new();
    s.assert(projected.xor(x.le(Real::from_big_rational(&Rat::one()))));
    assert_eq!(s.check(), z3::SatResult::Unsat);
    // not tried: at once, where Z3 would spend its whole limit (5 s) on this chain
    let (_, ys, body) = chain(facts::PROJECTION_MAX_VARS + 1);
    let t = std::time::Instant::now();
    assert!(facts::project(&ys, &body).is_none());
    let took = t.elapsed();
    assert!(
        took < facts::PROJECTION_LIMIT / 5,
        "{} s",
        took.as_secs_f64()
    );
}

/// A 1-D corridor: the leader pushes down, the follower (two pushers) wants up to 2, or
/// to stay at −3 or below; an antagonistic plan blocks both, so its relaxation holds the
/// strict atoms of "the candidate fails" and the combined step's infimum is open.
const OPEN_INFIMUM: &str = r#"
name = "open-infimum-corridor"
horizon = 4
[system]
state = ["x"]
leader_inputs = ["u"]
follower_inputs = ["a", "b"]
A = [[1]]
B_leader = [[1]]
B_follower = [[1, 1]]
initial = [0]
[bounds]
state = { x = [-50, 50] }
leader = { u = [-1, 1] }
follower = { a = ["-1/4", "1/4"], b = ["-1/4", "1/4"] }
[leader]
spec = "F[4,4] x <= -1"
[follower]
spec = "F[1,4] x >= 2 | G[2,4] x <= -3"
fallback = "zero"
[cost]
effort = { weight = "1/100", norm = "l1" }
robustness_weight = 1
"#;

#[test]
fn an_open_infimum_is_approached_and_its_limit_proven() {
    // with the follower pushing down at full strength as the candidate that must fail,
    // "x > −3 at some t in [2, 4]" bounds the margin strictly: r < 3
    let p = inline("open_infimum", OPEN_INFIMUM);
    let mut s = Synth::new(&p, Kind::Antagonistic, 5_000_000, StateEncoding::Affine);
    let quarter = Rat::new((-1).into(), 4.into());
    s.add_candidate(&vec![vec![quarter.clone(), quarter]; p.horizon]);
    let Step::Plan { bound, .. } = s.solve(None) else {
        panic!("no plan")
    };
    assert!(!s.mode().lexicographic);
    let limit = s.limit().expect("an open infimum");
    // the limit: margin 3 at effort 4 (the plan at −1 each step), never attained
    assert_eq!(limit.bound, Rat::new((-74).into(), 25.into()));
    assert!(bound > limit.bound);
    assert_eq!(s.prove_bound(&bound, None), Some(false));
    assert_eq!(s.prove_bound(&limit.bound, None), Some(true));
    // the loop claims the limit when the step's own bound is refuted, and only then
    let mut out = Outcome::empty(Kind::Antagonistic, EngineName::Cegis, Vec::new());
    prove_gap(&s, &mut out, &bound, &Rat::zero(), None);
    assert_eq!(out.proven_bound, Some(limit.bound.clone()));
    let mut out = Outcome::empty(Kind::Antagonistic, EngineName::Cegis, Vec::new());
    let below = &limit.bound - Rat::one();
    prove_gap(&s, &mut out, &below, &Rat::zero(), None);
    assert_eq!(out.proven_bound, Some(below));
    // the plan nearer the limit: within 2⁻²⁰ of the optimizer's model's distance from it
    // (that model stops short by a finite amount)
    let plan = s.approach(None).expect("a plan nearer the limit");
    // and the plan is one the exact checker certifies at that cost
    let opts = check_options(Kind::Antagonistic, None, StateEncoding::Affine);
    let r = Checker::new(&p).check(&plan, &opts).unwrap();
    assert_eq!(r.verdict, Verdict::Antagonistic);
    let cost = r.worst_case.unwrap().cost;
    assert!(cost < bound, "{cost}");
    assert!(
        &cost - &limit.bound < Rat::new(1.into(), 1_000_000.into()),
        "{cost}"
    );
}

/// `uL = plan` in `s`'s encoding.
fn at_plan(s: &Synth<'_>, plan: &Sequence) -> Vec<Bool> {
    let mut fixed = Vec::new();
    for (row, values) in s.ul.iter().zip(plan) {
        for (input, value) in row.iter().zip(values) {
            if let Input::Var(v) = input {
                let value = z3::ast::Real::from_big_rational(value);
                fixed.push(s.enc.var_term(*v).eq(value));
            }
        }
    }
    fixed
}

#[test]
fn the_projection_is_exact_at_every_plan_tried() {
    // every path a random plan's successful response follows: at each of 40 plans, the
    // projected formula holds exactly when some follower sequence in U_F meets the path
    // (a satisfiability query of its own, the plan fixed)
    let p = inline("two_paths_two_inputs", TWO_PATHS_TWO_INPUTS);
    let checker = Checker::new(&p);
    let opts = check_options(Kind::Antagonistic, None, StateEncoding::Affine);
    let mut s = Synth::new(&p, Kind::Antagonistic, 5_000_000, StateEncoding::Affine);
    let probes = random_plans(&p, 40, 23, None);
    let (mut paths, mut met, mut unmet) = (0, 0, 0);
    for plan in random_plans(&p, 30, 11, None) {
        let r = checker.check(&plan, &opts).unwrap();
        let Some(c) = r.witness.or(r.counterexample) else {
            continue;
        };
        let traj = dynamics::simulate(&p, &plan, &c).unwrap();
        let Some(rows) = relax::followed_path(&p, &traj) else {
            continue;
        };
        let (bound, body) = s.path_body(&rows);
        let projected = super::facts::project(&bound, &body);
        let projected = projected.unwrap_or_else(|| panic!("not projected: {rows:?}"));
        for probe in &probes {
            let decide = |f: &Bool| {
                let q = Solver::new();
                q.assert(f);
                for e in at_plan(&s, probe) {
                    q.assert(&e);
                }
                q.check()
            };
            let meets = decide(&body);
            assert_eq!(decide(&projected), meets, "{probe:?}: {rows:?}");
            if meets == SatResult::Sat {
                met += 1;
            } else {
                unmet += 1;
            }
        }
        paths += 1;
    }
    assert!(paths >= 5, "{paths} paths");
    assert!(met > 0 && unmet > 0, "{met} plans meet, {unmet} do not");
    // and the horizon-4 corridor's first path, past Z3's `qe` tactic's budget (virtual
    // substitution), is projected
    let p = inline("open_infimum", OPEN_INFIMUM);
    let mut s = Synth::new(&p, Kind::Antagonistic, 5_000_000, StateEncoding::Affine);
    let quarter = Rat::new(1.into(), 4.into());
    let up = vec![vec![quarter.clone(), quarter]; p.horizon];
    // (at the zero plan, pushing up reaches 2 at t = 4)
    let plan = vec![vec![Rat::zero()]; p.horizon];
    let traj = dynamics::simulate(&p, &plan, &up).unwrap();
    let rows = relax::followed_path(&p, &traj).expect("a path");
    assert!(s.add_empty_path(&rows), "not projected: {rows:?}");
}

/// The first step's bound proven in a context of its own ([`prove_first`]), recorded with
/// the facts it used; a bound proven later replaces it only when tighter, and a refuted
/// or unfinished proof claims nothing.
#[test]
fn the_first_bound_is_proven_apart_and_kept_until_a_tighter_one() {
    let p = case1();
    let mut s = Synth::new(&p, Kind::Cooperative, 5_000_000, StateEncoding::Affine);
    let Step::Plan { margin, bound, .. } = s.solve(None) else {
        panic!("no plan")
    };
    assert!(s.mode().lexicographic);
    let mut out = Outcome::empty(Kind::Cooperative, EngineName::Cegis, Vec::new());
    // no time: unknown, nothing claimed
    let past = Some(Instant::now());
    assert_eq!(
        prove_first(&s, &mut out, (&bound, &margin), past, Duration::ZERO),
        Proof::Unknown
    );
    assert_eq!(out.proven_bound, None);
    // a rebuild that takes more than half the budget: not tried
    let slow = 2 * FIRST_PROOF_LIMIT;
    let tried = prove_first(&s, &mut out, (&bound, &margin), None, slow);
    assert_eq!((tried, &out.proven_bound), (Proof::Unknown, &None));
    // a margin below the optimum 607/1600 is refuted
    let below = &margin - Rat::new(1.into(), 100.into());
    let wr = p.cost.robustness_weight.clone();
    let low_bound = -(&wr * &below);
    assert_eq!(
        prove_first(&s, &mut out, (&low_bound, &below), None, Duration::ZERO),
        Proof::Refuted
    );
    assert_eq!(out.proven_bound, None);
    assert_eq!(
        prove_first(&s, &mut out, (&bound, &margin), None, Duration::ZERO),
        Proof::Proven
    );
    assert_eq!(out.proven_bound.as_ref(), Some(&bound));
    assert_eq!(out.proven_margin.as_ref(), Some(&margin));
    assert_eq!(out.proven_facts, 0);
    // a counterexample learnt: a weaker bound proven over more facts leaves the first
    let c = vec![vec![Rat::zero(); p.follower_inputs.len()]; p.horizon];
    out.facts.push(Fact::Candidate(c));
    let weaker = &bound - Rat::one();
    out.prove_bound(&weaker, None);
    assert_eq!(out.proven_bound.as_ref(), Some(&bound));
    assert_eq!(out.proven_margin.as_ref(), Some(&margin));
    assert_eq!(out.proven_facts, 0);
    // a tighter one replaces it, with its own facts and claim (the cost, not the margin)
    let tighter = &bound + Rat::new(1.into(), 100.into());
    out.prove_bound(&tighter, None);
    assert_eq!(out.proven_bound.as_ref(), Some(&tighter));
    assert_eq!(out.proven_margin, None);
    assert_eq!(out.proven_facts, 1);
}
