//! Unit tests of the robust restrictions: skeletons, paths, Lagrangian bounds, emptiness
//! certificates, tracking.

use num_traits::{One, Zero};
use z3::ast::Real;
use z3::SatResult;

use super::lagrange::{bound_in, emptiness_in, farkas_params, Form, PLAIN_FARKAS_FROM};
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

/// The walks as they read before their memos (every node at every enclosing step, each
/// atom checked against all found so far, each disjunct's robustness from scratch): the
/// reference the memoized ones must reproduce, order included.
mod naive {
    use crate::rational::Rat;
    use crate::stl::{Affine, Core};

    pub fn occurrences(f: &Core, t: usize, out: &mut Vec<(usize, Affine)>) {
        match f {
            Core::True | Core::False => {}
            Core::Atom { mu, .. } => {
                if !out.iter().any(|(u, m)| *u == t && m == mu) {
                    out.push((t, mu.clone()));
                }
            }
            Core::Shared(s) => occurrences(s.core(), t, out),
            Core::Not(g) => occurrences(g, t, out),
            Core::And(gs) | Core::Or(gs) => gs.iter().for_each(|g| occurrences(g, t, out)),
            Core::Eventually(iv, g) | Core::Always(iv, g) => {
                (t + iv.a..=t + iv.b).for_each(|u| occurrences(g, u, out))
            }
            Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
                (t + iv.a..=t + iv.b).for_each(|u| occurrences(g, u, out));
                (t..=t + iv.b).for_each(|u| occurrences(a, u, out));
            }
        }
    }

    pub fn skeleton(f: &Core, trace: &[Vec<Rat>], t: usize, out: &mut Vec<(usize, Affine)>) {
        fn best<'f>(
            trace: &[Vec<Rat>],
            options: Vec<(&'f Core, usize)>,
        ) -> Option<(&'f Core, usize)> {
            options
                .into_iter()
                .map(|(g, u)| (crate::stl::robustness(g, trace, u).ok(), g, u))
                .reduce(|a, b| if b.0 > a.0 { b } else { a })
                .map(|(_, g, u)| (g, u))
        }
        match f {
            Core::True | Core::False => {}
            Core::Shared(s) => skeleton(s.core(), trace, t, out),
            Core::Atom { .. } | Core::Not(_) | Core::Until(..) | Core::Release(..) => {
                occurrences(f, t, out)
            }
            Core::And(gs) => gs.iter().for_each(|g| skeleton(g, trace, t, out)),
            Core::Always(iv, g) => (t + iv.a..=t + iv.b).for_each(|u| skeleton(g, trace, u, out)),
            Core::Or(gs) => {
                if let Some((g, u)) = best(trace, gs.iter().map(|g| (g, t)).collect()) {
                    skeleton(g, trace, u, out)
                }
            }
            Core::Eventually(iv, g) => {
                if let Some((g, u)) =
                    best(trace, (t + iv.a..=t + iv.b).map(|u| (&**g, u)).collect())
                {
                    skeleton(g, trace, u, out)
                }
            }
        }
    }
}

/// A formula of depth ≤ `depth` over two atoms of a 2-D state, from a seeded generator.
fn random_formula(seed: &mut u64, depth: usize) -> Core {
    let mut next = |k: u64| {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*seed >> 33) % k
    };
    let atom = |i: u64, k: u64| Core::Atom {
        mu: Affine {
            coefs: if i == 0 {
                vec![Rat::one(), Rat::zero()]
            } else {
                vec![Rat::zero(), -Rat::one()]
            },
            constant: rat(k as i64 - 2, 1),
        },
        strict: false,
    };
    let choice = if depth == 0 { 0 } else { next(8) };
    let (a, w) = (next(3) as usize, next(4) as usize);
    let iv = crate::stl::Interval { a, b: a + w };
    let sub = |seed: &mut u64| Box::new(random_formula(seed, depth - 1));
    let (i, k) = (next(2), next(5));
    match choice {
        0 => atom(i, k),
        1 => Core::And(vec![*sub(seed), *sub(seed)]),
        2 => Core::Or(vec![*sub(seed), *sub(seed)]),
        3 => Core::Eventually(iv, sub(seed)),
        4 => Core::Always(iv, sub(seed)),
        5 => Core::Until(iv, sub(seed), sub(seed)),
        6 => Core::Release(iv, sub(seed), sub(seed)),
        _ => Core::Not(sub(seed)),
    }
}

#[test]
fn the_memoized_walks_find_what_the_naive_ones_find_in_the_same_order() {
    let mut seed = 7;
    let mut nested = 0;
    for case in 0..300 {
        let f = random_formula(&mut seed, 1 + case % 4);
        let len = f.horizon() + 3;
        let trace: Vec<Vec<Rat>> = (0..len)
            .map(|t| {
                vec![
                    rat(((t * 7 + case) % 5) as i64, 1),
                    rat(((t * 3) % 4) as i64, 1),
                ]
            })
            .collect();
        let (mut fast, mut slow) = (Vec::new(), Vec::new());
        occurrences(&f, 1, &mut fast);
        naive::occurrences(&f, 1, &mut slow);
        assert_eq!(fast, slow, "occurrences of case {case}");
        let (mut fast, mut slow) = (Vec::new(), Vec::new());
        skeleton(&f, &trace, 1, &mut fast);
        naive::skeleton(&f, &trace, 1, &mut slow);
        assert_eq!(fast, slow, "skeleton of case {case}");
        nested += usize::from(slow.len() > 4);
    }
    // the cases include windows in windows, where the memos skip repeated visits
    assert!(nested > 30, "{nested}");
}

#[test]
fn a_window_in_a_window_is_read_once_per_node_and_time() {
    // G[0,40] F[0,40] G[0,40] x ≥ 0: 121 occurrences; walked naively, 41³ atom visits
    let atom = Core::Atom {
        mu: Affine {
            coefs: vec![Rat::one()],
            constant: Rat::zero(),
        },
        strict: false,
    };
    let iv = crate::stl::Interval { a: 0, b: 40 };
    let f = Core::Always(
        iv,
        Box::new(Core::Eventually(
            iv,
            Box::new(Core::Always(iv, Box::new(atom))),
        )),
    );
    let mut out = Vec::new();
    occurrences(&f, 0, &mut out);
    let times: Vec<usize> = out.iter().map(|(t, _)| *t).collect();
    assert_eq!(times, (0..=120).collect::<Vec<_>>());
    let trace: Vec<Vec<Rat>> = (0..=120).map(|t| vec![rat((t % 7) as i64, 1)]).collect();
    let mut bones = Vec::new();
    skeleton(&f, &trace, 0, &mut bones);
    let mut slow = Vec::new();
    naive::skeleton(&f, &trace, 0, &mut slow);
    assert_eq!(bones, slow);
}

/// The rows live on a play that stays at 0 (the zero plan from 0): each row's nominal
/// value is its constant.
fn at_zero_play<'r>(maps: &AffineMaps, rows: &'r [Row]) -> Vec<Live<'r>> {
    rows.iter()
        .map(|r| {
            let f = std::sync::Arc::new(influence(maps, &r.mu, r.t));
            (r, r.mu.constant.clone(), f)
        })
        .collect()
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
    // the pursuit (a double integrator, one follower input) and the paper's multi-agent
    // problem (six states, four follower inputs), against an exact LP of their own
    // written in the inputs alone (the bound's LP is written in the state)
    // the follower keeping only its follow-distance tasks, so that the zero plan has
    // best responses
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper/multi_agent.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let (head, tail) = text.split_once("[follower]").unwrap();
    let rest = tail.split_once("fallback").unwrap().1;
    let text = format!("{head}[follower]\nspec = \"G[0,25] D2 & G[0,25] D3\"\nfallback{rest}");
    let multi = Problem::from_toml("multi_agent.toml", &text).unwrap();
    let cases = [
        (
            pursuit(4),
            vec![rat(1, 2), rat(1, 4), Rat::one(), rat(-1, 2)],
            usize::MAX,
        ),
        (multi, vec![Rat::zero(), rat(1, 4)], 12),
    ];
    for (p, values, most) in cases {
        let maps = AffineMaps::new(&p);
        let paths = Paths::new(&p);
        let m = p.follower_inputs.len();
        let mut tested = 0;
        for v in values {
            let plan = constant_plan(&p, v);
            // the leader's atoms, and the follower's (on the multi-agent problem the
            // followers do not move the leader's atoms)
            let mut atoms = Vec::new();
            occurrences(p.leader.nnf.core(), 0, &mut atoms);
            occurrences(p.follower.nnf.core(), 0, &mut atoms);
            let moved = |(t, mu): &&(usize, Affine)| {
                let (lo, hi) = box_range(&p.follower_set, &influence(&maps, mu, *t));
                lo != hi
            };
            let atoms = atoms.iter().filter(moved).take(most);
            let rows = paths.paths.iter().take(3);
            for (rows, (t, mu)) in rows.flat_map(|r| atoms.clone().map(move |a| (r, a))) {
                let live = live(&p, &maps, rows, &plan);
                let c = influence(&maps, mu, *t);
                let Some(exact) = exact_min(&p, &live, &c) else {
                    continue;
                };
                // both forms of the LP (the problem's horizon chooses one of them)
                for form in [Form::Inputs, Form::State] {
                    let Some(l) = bound_in(form, &p, &live, (mu, *t), &c) else {
                        continue;
                    };
                    let at = l.at(&maps, &plan, m);
                    assert!(
                        at <= exact,
                        "a Lagrangian bound above the minimum: {at} > {exact}"
                    );
                    // strong duality at the plan, up to the multipliers' 2⁻³⁰ rounding
                    assert!(&exact - &at < rat(1, 1_000_000), "{exact} vs {at}");
                    tested += 1;
                }
            }
        }
        assert!(tested > 0, "{}", p.name);
    }
}

#[test]
fn a_path_is_certified_empty_exactly_when_no_input_follows_it() {
    // random 2-D dynamics (A not symmetric, so the certificate's costates must run
    // through Aᵀ) and random rows at random times, against the exact LP of its own
    let mut seed: u64 = 11;
    let mut next = |k: i64| {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((seed >> 33) % (2 * k as u64 + 1)) as i64 - k
    };
    let (mut empty, mut open) = (0, 0);
    for _ in 0..40 {
        let text = format!(
            "name = \"r\"\nhorizon = 4\n[system]\nstate = [\"x\", \"y\"]\n\
             leader_inputs = [\"a\"]\nfollower_inputs = [\"d\", \"e\"]\n\
             A = [[1, {}], [{}, 1]]\nB_leader = [[1], [0]]\nB_follower = [[1, {}], [0, 1]]\n\
             initial = [0, 0]\n[bounds]\nleader = {{ a = [-1, 1] }}\n\
             follower = {{ d = [-1, 1], e = [0, 2] }}\n[leader]\nspec = \"x >= 0\"\n\
             [follower]\nspec = \"y >= -10\"\n",
            next(2),
            next(1),
            next(1)
        );
        let p = Problem::from_toml("r.toml", &text).unwrap();
        let maps = AffineMaps::new(&p);
        let rows: Vec<Row> = (0..3)
            .map(|_| Row {
                mu: Affine {
                    coefs: vec![rat(next(2), 1), rat(next(2), 1)],
                    constant: rat(next(3), 1),
                },
                t: 1 + (next(1) + 1) as usize,
            })
            .collect();
        let live = at_zero_play(&maps, &rows);
        let plan = vec![vec![Rat::zero()]; p.horizon];
        let exact = exact_min(&p, &live, &[]);
        for form in [Form::Inputs, Form::State] {
            match emptiness_in(form, &p, &maps, &live, &plan) {
                Some(_) => {
                    assert!(exact.is_none(), "{text}");
                    empty += 1;
                }
                None => {
                    let why = "an empty path without a certificate";
                    assert!(exact.is_some(), "{why}: {text}");
                    open += 1;
                }
            }
        }
    }
    assert!(empty > 5 && open > 5, "{empty} {open}");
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
                None => {
                    // Farkas: an empty path has a certificate
                    assert!(exact.is_some(), "an empty path without a certificate");
                    nonempty += 1
                }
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

/// From `PLAIN_FARKAS_FROM` steps on, the Farkas LPs run without Z3's preprocessing, and
/// their certificates are still exactly the empty paths: an integrator over 1,000 steps
/// (`x[t+1] = x[t] + d[t]`, `d ∈ [−1, 1]`) with the rows `x[600] ≥ c₁` and `x[900] ≤ −c₂`,
/// which some input follows exactly when `c₁ ≤ 600` and `c₁ + c₂ ≤ 300`.
#[test]
fn long_paths_are_certified_empty_exactly_when_no_input_follows_them() {
    let text = |n: usize| {
        format!(
            "name = \"i\"\nhorizon = {n}\n[system]\nstate = [\"x\"]\nleader_inputs = [\"a\"]\n\
             follower_inputs = [\"d\"]\nA = [[1]]\nB_leader = [[0]]\nB_follower = [[1]]\n\
             initial = [0]\n[bounds]\nleader = {{ a = [-1, 1] }}\n\
             follower = {{ d = [-1, 1] }}\n[leader]\nspec = \"x >= -2000\"\n\
             [follower]\nspec = \"x >= -2000\"\n"
        )
    };
    let short = Problem::from_toml("i.toml", &text(PLAIN_FARKAS_FROM - 1)).unwrap();
    assert!(!farkas_params(&short).to_string().contains("incremental"));
    let p = Problem::from_toml("i.toml", &text(PLAIN_FARKAS_FROM)).unwrap();
    assert!(farkas_params(&p).to_string().contains("incremental"));
    let maps = AffineMaps::new(&p);
    let plan = vec![vec![Rat::zero()]; p.horizon];
    let mut seen = [0usize; 2];
    for (c1, c2) in [
        (200, 100),
        (200, 101),
        (0, 0),
        (601, -1000),
        (600, -300),
        (-50, 351),
    ] {
        let rows = [
            Row {
                mu: Affine {
                    coefs: vec![Rat::one()],
                    constant: rat(-c1, 1),
                },
                t: 600,
            },
            Row {
                mu: Affine {
                    coefs: vec![-Rat::one()],
                    constant: rat(-c2, 1),
                },
                t: 900,
            },
        ];
        let live = at_zero_play(&maps, &rows);
        let followed = c1 <= 600 && c1 + c2 <= 300;
        let certified = emptiness_in(Form::State, &p, &maps, &live, &plan).is_some();
        assert_eq!(certified, !followed, "c1 = {c1}, c2 = {c2}");
        seen[certified as usize] += 1;
    }
    assert_eq!(seen, [3, 3]);
}
