//! Unit tests of the robust restrictions: skeletons, paths, Lagrangian bounds, emptiness
//! certificates, tracking.

use num_traits::{One, Zero};
use z3::ast::Real;
use z3::SatResult;

use super::*;
use crate::dynamics::{AffineMaps, Sequence};
use crate::game::{CheckOptions, Checker};
use crate::problem::Problem;
use crate::rational::{numeral, rat, Rat};
use crate::stl::{Affine, Core};

/// The pursuit family at horizon `n` (the scaling problem's `{N}` substituted).
fn pursuit(n: usize) -> Problem {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/scaling/pursuit_di.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let text = crate::bench::at_horizon(&text, n).unwrap();
    Problem::from_toml("pursuit_di.toml", &text).unwrap()
}

#[test]
fn the_skeleton_keeps_conjuncts_and_the_best_time_of_an_eventually() {
    // F[0,2] (x ≥ 1) ∧ G[0,1] (x ≤ 5) on x = 0, 3, 2, 4 (one state coordinate)
    let atom = |c: i64, k: i64| Core::Atom {
        mu: Affine {
            coefs: vec![rat(c, 1)],
            constant: rat(k, 1),
        },
        strict: false,
    };
    let iv = |a, b| crate::stl::Interval { a, b };
    let f = Core::And(vec![
        Core::Eventually(iv(0, 2), Box::new(atom(1, -1))),
        Core::Always(iv(0, 1), Box::new(atom(-1, 5))),
    ]);
    let trace: Vec<Vec<Rat>> = [0, 3, 2, 4].iter().map(|&v| vec![rat(v, 1)]).collect();
    let mut out = Vec::new();
    skeleton(&f, &trace, 0, &mut out);
    let times: Vec<(usize, i64)> = out
        .iter()
        .map(|(t, mu)| (*t, if mu.coefs[0] > Rat::zero() { 1 } else { -1 }))
        .collect();
    // F: only t = 1 (x − 1 = 2 is the largest); G: both its times
    assert_eq!(times, vec![(1, 1), (0, -1), (1, -1)]);
    // a subset of every occurrence
    let mut all = Vec::new();
    occurrences(&f, 0, &mut all);
    assert!(out.iter().all(|o| all.contains(o)));
    assert_eq!(all.len(), 5);
}

fn constant_plan(p: &Problem, v: Rat) -> Sequence {
    vec![vec![v; p.leader_inputs.len()]; p.horizon]
}

/// `min cᵀuF` over `U_F` ∩ the rows, exactly by Z3 (`None`: empty).
fn exact_min(p: &Problem, rows: &[Live<'_>], c: &[Vec<Rat>]) -> Option<Rat> {
    let m = p.follower_inputs.len();
    let vars: Vec<Vec<Real>> = (0..p.horizon)
        .map(|s| {
            (0..m)
                .map(|j| Real::new_const(format!("u{s}_{j}")))
                .collect()
        })
        .collect();
    let q = |r: &Rat| Real::from_big_rational(r);
    let dot = |k: &[Vec<Rat>]| {
        let mut parts = vec![q(&Rat::zero())];
        for (s, row) in k.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                parts.push(Real::mul(&[q(x), vars[s][j].clone()]));
            }
        }
        Real::add(&parts)
    };
    let opt = crate::z3opt::optimizer();
    for row in &vars {
        for (j, v) in row.iter().enumerate() {
            opt.assert(v.ge(q(p.follower_set.lower[j].as_ref().unwrap())));
            opt.assert(v.le(q(p.follower_set.upper[j].as_ref().unwrap())));
        }
    }
    for (_, n, f) in rows {
        opt.assert(Real::add(&[dot(f), q(n)]).ge(q(&Rat::zero())));
    }
    let obj = dot(c);
    opt.minimize(&obj);
    if opt.check(&[]) != SatResult::Sat {
        return None;
    }
    numeral(&opt.get_model()?.eval(&obj, true)?.to_string())
}

#[test]
fn paths_enumerate_the_follower_specs_dnf_with_admissibility() {
    let p = pursuit(3);
    let paths = Paths::new(&p);
    // F[3,3] (two atoms) & G[1,3] (one atom): a single conjunction of 5 rows
    assert!(paths.exact);
    assert_eq!(paths.paths.len(), 1);
    let spec_rows = paths.paths[0]
        .iter()
        .filter(|r| {
            r.mu.constant != Rat::zero() || r.mu.coefs.iter().filter(|c| !c.is_zero()).count() > 1
        })
        .count();
    assert!(spec_rows >= 5, "{spec_rows}");
    // admissibility: 4 states × 2 ends × 3 steps
    assert!(paths.paths[0].len() >= 24);
}

#[test]
fn lagrangian_bounds_are_lower_bounds_and_tight_where_they_were_made() {
    let p = pursuit(4);
    let maps = AffineMaps::new(&p);
    let paths = Paths::new(&p);
    let mut tested = 0;
    for v in [rat(1, 2), rat(1, 4), Rat::one(), rat(-1, 2)] {
        let plan = constant_plan(&p, v);
        let live = live(&p, &maps, &paths.paths[0], &plan);
        let mut atoms = Vec::new();
        occurrences(p.leader.nnf.core(), 0, &mut atoms);
        for (t, mu) in &atoms {
            let c = influence(&maps, mu, *t);
            let Some(exact) = exact_min(&p, &live, &c) else {
                continue;
            };
            let Some(l) = bound(&p, &live, &c) else {
                continue;
            };
            let at = l.at(&maps, &plan, 1);
            assert!(
                at <= exact,
                "a Lagrangian bound above the minimum: {at} > {exact}"
            );
            // strong duality at the plan, up to the multipliers' 2⁻³⁰ rounding
            assert!(&exact - &at < rat(1, 1_000_000), "{exact} vs {at}");
            tested += 1;
        }
    }
    assert!(tested > 0);
}

#[test]
fn emptiness_certificates_only_for_empty_paths() {
    // the paper's case 1 with the leader standing still: B1 is out of the follower's
    // reach on every path (empty); the pursuit family: the follower can always copy
    // the leader (never empty)
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper/double_integrator.toml"
    );
    let di = Problem::load(std::path::Path::new(path)).unwrap();
    let (mut empty, mut nonempty) = (0, 0);
    for (p, v) in [
        (di, Rat::zero()),
        (pursuit(4), Rat::one()),
        (pursuit(4), rat(1, 2)),
    ] {
        let maps = AffineMaps::new(&p);
        let paths = Paths::new(&p);
        let plan = constant_plan(&p, v);
        for rows in &paths.paths {
            let live = live(&p, &maps, rows, &plan);
            let exact = exact_min(&p, &live, &[]);
            match emptiness(&p, &maps, &live, &plan) {
                Some(_) => {
                    assert!(
                        exact.is_none(),
                        "an emptiness certificate for a non-empty path"
                    );
                    empty += 1;
                }
                None => nonempty += 1,
            }
        }
    }
    assert_eq!((empty, nonempty), (6, 2));
}

#[test]
fn tracking_keeps_the_tight_rows_tight_as_the_plan_moves() {
    let p = pursuit(4);
    let maps = AffineMaps::new(&p);
    let paths = Paths::new(&p);
    let plan = constant_plan(&p, rat(1, 2));
    // a successful response with tight rows: the exact checker's witness
    let r = Checker::new(&p)
        .check(&plan, &CheckOptions::default())
        .unwrap();
    let resp = r.witness.expect("a successful response");
    let Some(tr) = tracking(&p, &maps, &paths, &plan, &resp) else {
        // no tight row: nothing to keep (still a valid outcome, but not this test's)
        return;
    };
    assert_eq!(tr.base, resp);
    let moved: Sequence = plan
        .iter()
        .enumerate()
        .map(|(s, row)| row.iter().map(|x| x + rat(s as i64 + 1, 1000)).collect())
        .collect();
    let zeros = vec![vec![Rat::zero(); 1]; p.horizon];
    let mut uf = tr.base.clone();
    for ((s, j), coefs) in &tr.pivots {
        for ((row, n), k) in tr.rows.iter().zip(coefs) {
            uf[*s][*j] += k * (row.mu.eval(&maps.state(row.t, &moved, &zeros)) - n);
        }
    }
    for (row, _) in &tr.rows {
        let v = row.mu.eval(&maps.state(row.t, &moved, &uf));
        assert!(v.is_zero(), "row at t={} left tight: {v}", row.t);
    }
}
