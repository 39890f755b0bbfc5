//! Unit tests of the model builder and the HiGHS hand-off.

use num_traits::One;

use super::*;
use crate::encode::Lin;
use crate::rational::{int, Rat};

#[test]
fn atom_bounds_decide_constants_and_derive_m() {
    let opts = MilpOptions::default();
    let mut m = Model::new(&opts);
    let x = m.column(Some(int(-2)), Some(int(3)));
    // x + 5 ≥ 0 always: no binary
    let mut e = Lin::var(x);
    e.constant = int(5);
    assert_eq!(m.atom(&e, false), Ind::Const(true));
    // x − 4 ≥ 0 never
    let mut e = Lin::var(x);
    e.constant = int(-4);
    assert_eq!(m.atom(&e, false), Ind::Const(false));
    // x ≥ 0: a binary with M1 = 2, M0 = 3 + ε
    let z = m.atom(&Lin::var(x), false);
    assert!(matches!(z, Ind::Col(_)));
    assert_eq!(m.binaries(), 1);
    assert_eq!(m.rows.len(), 2);
    assert_eq!(m.rows[0].lo, Some(int(-2)));
}

#[test]
fn solves_a_small_milp_and_respects_strictness() {
    // maximize x s.t. z = [x ≥ 1] must be false: x ≤ 1 − ε
    let opts = MilpOptions::default();
    let mut m = Model::new(&opts);
    let x = m.column(Some(int(0)), Some(int(5)));
    let mut e = Lin::var(x);
    e.constant = int(-1);
    let z = m.atom(&e, false);
    m.require(z, false);
    let mut obj = Lin::default();
    obj.add_scaled(&Lin::var(x), &-Rat::one());
    let s = m.solve(&obj, None, "t").unwrap();
    assert_eq!(s.status, MilpStatus::Optimal);
    assert!((s.values[x] - (1.0 - 1e-6)).abs() < 1e-8, "{:?}", s.values);
}

#[test]
fn infeasible_is_reported_as_such() {
    let opts = MilpOptions::default();
    let mut m = Model::new(&opts);
    let x = m.column(Some(int(0)), Some(int(1)));
    let a = m.atom(&Lin::var(x), true); // x > 0
    let mut e = Lin::var(x);
    e.add_scaled(&Lin::constant(int(0)), &Rat::one());
    m.require(a, true);
    let mut neg = Lin::var(x);
    neg.add_scaled(&Lin::var(x), &-Rat::from_integer(2.into())); // −x ≥ 0
    let b = m.atom(&neg, false);
    m.require(b, true);
    let s = m.solve(&Lin::default(), None, "t").unwrap();
    assert_eq!(s.status, MilpStatus::Infeasible);
}

#[test]
fn and_or_follow_their_children() {
    let opts = MilpOptions::default();
    let mut m = Model::new(&opts);
    let x = m.column(Some(int(-1)), Some(int(1)));
    let y = m.column(Some(int(-1)), Some(int(1)));
    let a = m.atom(&Lin::var(x), false);
    let b = m.atom(&Lin::var(y), false);
    let both = m.and(vec![a, b]);
    let either = m.or(vec![a, b]);
    m.require(either, true);
    m.require(both, false);
    // maximize x + y: one of them ≥ 0 (up to 1), the other ≤ −ε
    let mut obj = Lin::var(x);
    obj.add_scaled(&Lin::var(y), &Rat::one());
    let mut neg = Lin::default();
    neg.add_scaled(&obj, &-Rat::one());
    let s = m.solve(&neg, None, "t").unwrap();
    assert_eq!(s.status, MilpStatus::Optimal);
    assert!((s.objective + (1.0 - 1e-6)).abs() < 1e-7, "{}", s.objective);
}

/// A market-split instance (Cornuéjols and Dawande): `rows` equations `Σⱼ aᵢⱼ zⱼ = bᵢ`
/// over binaries `zⱼ`, `aᵢⱼ ∈ [0, 99]` pseudo-random, `bᵢ = ⌊Σⱼ aᵢⱼ / 2⌋`. Almost always
/// infeasible, and branch-and-bound cannot tell: 4 × 40 takes HiGHS far longer than any
/// test may.
fn market_split(rows: usize, cols: usize) -> Model {
    let opts = MilpOptions::default();
    let mut m = Model::new(&opts);
    let z: Vec<usize> = (0..cols)
        .map(|_| {
            let x = m.column(Some(int(0)), Some(int(1)));
            let mut e = Lin::var(x);
            e.constant = Rat::new((-1).into(), 2.into());
            match m.atom(&e, false) {
                Ind::Col(c) => c,
                Ind::Const(_) => unreachable!("x in [0, 1] against 1/2 is undecided"),
            }
        })
        .collect();
    let mut seed: u64 = 0x5eed;
    for _ in 0..rows {
        let mut e = Lin::default();
        let mut sum = 0i64;
        for &c in &z {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let a = ((seed >> 33) % 100) as i64;
            sum += a;
            e.add_scaled(&Lin::var(c), &int(a));
        }
        m.row(&e, Some(int(sum / 2)), Some(int(sum / 2)));
    }
    m
}

#[test]
fn the_watched_deadline_cuts_a_highs_solve_in_flight() {
    let m = market_split(4, 40);
    let t = std::time::Instant::now();
    let deadline = Some(t + std::time::Duration::from_millis(300));
    // no deadline of the solve's own (so no HiGHS time_limit): only the callback stops it
    let s = crate::interrupt::watched(deadline, || m.solve(&Lin::default(), None, "t")).unwrap();
    assert_eq!(s.status, MilpStatus::Interrupted);
    assert!(
        t.elapsed() < std::time::Duration::from_secs(5),
        "{:?}",
        t.elapsed()
    );
    // outside the watched run nothing cuts a solve: a small one answers
    let small = market_split(1, 4);
    let s = small.solve(&Lin::default(), None, "t").unwrap();
    assert!(
        matches!(s.status, MilpStatus::Optimal | MilpStatus::Infeasible),
        "{:?}",
        s.status
    );
}

/// Long windows met at many times are encoded by blocks (`encoder::SHARE_FROM`,
/// `Encoder::window`): at every time of a random trace, the two-way and the one-way
/// indicators of nested wide windows (with a conjunction of windows over one shared
/// child) are the trace's truth values, and the robustness expression's value in the
/// solved model is the trace's exact robustness. The windows' widths and offsets make
/// blocks start at odd times, and each window is met at its first time unshared.
#[test]
fn windows_by_blocks_are_the_windows() {
    use crate::problem::Problem;
    use crate::stl::{robustness, satisfied, Ext};
    let n = 900;
    let spec = "G[3,303] F[0,260] (x >= 4) | F[7,300] G[2,270] (x <= 2 | x >= 4)";
    let text = format!(
        "name = \"windows\"\nhorizon = {n}\n[system]\nstate = [\"x\"]\nleader_inputs = [\"u\"]\n\
         follower_inputs = [\"v\"]\nA = [[1]]\nB_leader = [[1]]\nB_follower = [[1]]\n\
         initial = [0]\n[bounds]\nstate = {{ x = [-100, 100] }}\nleader = {{ u = [-1, 1] }}\n\
         follower = {{ v = [-1, 1] }}\n[leader]\nspec = \"{spec}\"\n[follower]\n\
         spec = \"G[1,1] x >= -100\"\n"
    );
    let p = Problem::from_toml("windows.toml", &text).expect("it loads");
    let f = p.leader.nnf.core();
    assert!(f.horizon() <= 600);
    let mut seed = 11u64;
    let mut seen = [0usize; 2];
    for _trial in 0..3 {
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize
        };
        // segments of 150–450 steps at levels 0, 3 or 5 with a little noise, so that the
        // windows' answers change along the trace
        let mut trace: Vec<Vec<Rat>> = Vec::new();
        while trace.len() <= n {
            let (len, level) = (150 + next() % 300, [0, 3, 5][next() % 3]);
            for _ in 0..len {
                let noise = (next() % 5) as i64 - 2;
                trace.push(vec![crate::rational::rat(level * 8 + noise, 8)]);
            }
        }
        trace.truncate(n + 1);
        let states: Vec<Vec<Lin>> = trace
            .iter()
            .map(|x| vec![Lin::constant(x[0].clone())])
            .collect();
        let opts = MilpOptions::default();
        let mut m = Model::new(&opts);
        let mut enc = encoder::Encoder::new(&p);
        let times = 0..=n - 600;
        let mut robs = Vec::new();
        for t in times.clone() {
            let truth = satisfied(f, &trace, t).unwrap();
            seen[truth as usize] += 1;
            assert_eq!(
                enc.formula(&mut m, 0, &states, f, t, None),
                Ind::Const(truth),
                "t = {t}"
            );
            assert_eq!(
                enc.positive(&mut m, 0, &states, f, t, None),
                Ind::Const(truth),
                "t = {t}"
            );
            robs.push(enc.robustness(&mut m, 0, &states, f, t));
        }
        let s = m.solve(&Lin::default(), None, "windows").unwrap();
        assert_eq!(s.status, MilpStatus::Optimal);
        for (t, r) in times.zip(robs) {
            let Ext::Fin(exact) = robustness(f, &trace, t).unwrap() else {
                panic!("finite robustness expected")
            };
            let encoder::Rob::Lin(e, _, _) = r else {
                panic!("a finite expression expected")
            };
            let value = crate::rational::to_f64(&e.constant)
                + e.terms
                    .iter()
                    .map(|(c, k)| s.values[*c] * crate::rational::to_f64(k))
                    .sum::<f64>();
            assert!(
                (value - crate::rational::to_f64(&exact)).abs() < 1e-6,
                "t = {t}: {value} against {}",
                crate::rational::to_f64(&exact)
            );
        }
    }
    assert!(seen[0] > 50 && seen[1] > 50, "{seen:?}");
}
