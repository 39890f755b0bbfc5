//! Case 1's margin optimum is 47/128, the margin of the plan `synth` certifies
//! (docs/BENCHMARKS.md "Is case 1's cooperative margin optimal?"). The CEGIS loop itself stops with the bound
//! 607/1600; this proof is made outside it, in two steps, each checked here.
//!
//! 1. **Reduction to the x axis.** The axes of case 1 are decoupled, except that the
//!    follower's `F[4,9] B1` visits B1 on both at one time `t*`. Take a plan whose worst-case
//!    margin is `r ≥ 0`. Some `t*` has successful responses, and each of them keeps the x
//!    atoms of the leader spec (A1, A2, A3 with their `y` parts dropped) with margin `r`. So
//!    the x axis alone, with the follower visiting B1 at `t*`, has a cooperative plan of
//!    margin `r`. Those are the problems `problems/paper/case1_x_axis/b1_at_<t*>.toml`.
//!    - For `t* = 5…9`, `synth` proves that none has a cooperative plan (exit 1, verified).
//!    - So every cooperative plan of case 1 has margin at most the optimum of `b1_at_4`.
//! 2. **A KKT relaxation of `b1_at_4`.** Its follower has one path, and so one polytope
//!    `P(uL)` of responses. The response minimizing `x[9]` over `P(uL)` is a success whenever
//!    `P(uL)` is non-empty, and a plan's witness shows that it is. That response is encoded
//!    exactly by its KKT conditions: primal rows, `λ ≥ 0`, stationarity, and
//!    `λ_i = 0 ∨ row_i = 0`. The relaxation asks the leader spec with margin `r` on the
//!    witness and on that response.
//!    - It is unsat for `r > 47/128` (Z3, and cvc5 on the same SMT-LIB2 text), and sat at
//!      `r = 47/128`.
//!    - This is the step the loop's point and moving counterexamples cannot make: the
//!      relaxation slips past each of them (DECISIONS "Case 1's optimality").

mod common;
use common::*;

use num_bigint::BigInt;
use num_rational::BigRational as Rat;
use std::time::Duration;
use z3::ast::{Bool, Real};
use z3::{SatResult, Solver};

const N: usize = 25;

fn q(n: i64, d: i64) -> Rat {
    Rat::new(BigInt::from(n), BigInt::from(d))
}

fn num(r: &Rat) -> Real {
    Real::from_big_rational(r)
}

/// `Σ a_k u_k + b`.
fn affine(a: &[Rat], u: &[Real], b: &Rat) -> Real {
    let mut parts: Vec<Real> = a
        .iter()
        .zip(u)
        .filter(|(c, _)| **c != q(0, 1))
        .map(|(c, x)| Real::mul(&[num(c), x.clone()]))
        .collect();
    parts.push(num(b));
    Real::add(&parts)
}

/// The x axis of case 1: `x[t] = 2 + Σ_{k<t} (1/8 + (t−1−k)/4) u_k`, `vx[t] = Σ_{k<t} u_k/2`
/// (`u` the sum of both agents' inputs), as coefficient rows over `u`.
fn position(t: usize) -> Vec<Rat> {
    (0..N)
        .map(|k| {
            if k < t {
                q(1, 8) + q((t - 1 - k) as i64, 4)
            } else {
                q(0, 1)
            }
        })
        .collect()
}

fn velocity(t: usize) -> Vec<Rat> {
    (0..N)
        .map(|k| if k < t { q(1, 2) } else { q(0, 1) })
        .collect()
}

fn neg(a: &[Rat]) -> Vec<Rat> {
    a.iter().map(|c| -c.clone()).collect()
}

/// `lo + r ≤ x[t] ≤ hi − r`.
fn inside(u: &[Real], t: usize, lo: i64, hi: i64, r: &Real) -> Bool {
    let x = affine(&position(t), u, &q(2, 1));
    let low = Real::add(&[num(&q(lo, 1)), r.clone()]);
    let high = Real::sub(&[num(&q(hi, 1)), r.clone()]);
    Bool::and(&[x.ge(&low), x.le(&high)])
}

/// The x atoms of case 1's leader spec, `F[1,10] A1 ∧ G[14,16] A2 ∧ F[20,25] A3`.
fn leader(u: &[Real], r: &Real) -> Bool {
    let a1: Vec<Bool> = (1..=10).map(|t| inside(u, t, 8, 10, r)).collect();
    let a2: Vec<Bool> = (14..=16).map(|t| inside(u, t, 1, 4, r)).collect();
    let a3: Vec<Bool> = (20..=25).map(|t| inside(u, t, 8, 10, r)).collect();
    Bool::and(&[Bool::or(&a1), Bool::and(&a2), Bool::or(&a3)])
}

/// The rows `a·u + b ≥ 0` of `b1_at_4`'s follower path on the total input `u`:
/// admissibility (`x ∈ [0, 10]`, `vx ∈ [−3, 3]` for `t = 1…25`), `x[4] ∈ [1, 3]`,
/// `x[12], x[13] ∈ [2, 5]`.
fn path_rows() -> Vec<(Vec<Rat>, Rat)> {
    let mut rows = Vec::new();
    let mut between = |a: Vec<Rat>, lo: Rat, hi: Rat, constant: Rat| {
        rows.push((a.clone(), &constant - &lo));
        rows.push((neg(&a), &hi - &constant));
    };
    for t in 1..=N {
        between(position(t), q(0, 1), q(10, 1), q(2, 1));
        between(velocity(t), q(-3, 1), q(3, 1), q(0, 1));
    }
    between(position(4), q(1, 1), q(3, 1), q(2, 1));
    for t in [12, 13] {
        between(position(t), q(2, 1), q(5, 1), q(2, 1));
    }
    rows
}

fn holds(rows: &[(Vec<Rat>, Rat)], u: &[Real]) -> Bool {
    let all: Vec<Bool> = rows
        .iter()
        .map(|(a, b)| affine(a, u, b).ge(num(&q(0, 1))))
        .collect();
    Bool::and(&all)
}

/// The KKT relaxation of `b1_at_4`, with `margin` the constraint on `r`.
fn relaxation(margin: impl Fn(&Real) -> Bool) -> Solver {
    let s = Solver::new();
    let d = q(1, 100);
    let vars =
        |p: &str| -> Vec<Real> { (0..N).map(|k| Real::new_const(format!("{p}{k}"))).collect() };
    let (ul, w, v) = (vars("ul"), vars("w"), vars("v"));
    let r = Real::new_const("r");
    let sum = |a: &[Real], b: &[Real]| -> Vec<Real> {
        a.iter()
            .zip(b)
            .map(|(x, y)| Real::add(&[x.clone(), y.clone()]))
            .collect()
    };
    let rows = path_rows();
    let admissible: Vec<(Vec<Rat>, Rat)> = rows[..4 * N].to_vec();
    for x in &ul {
        s.assert(x.ge(num(&q(-3, 1))));
        s.assert(x.le(num(&q(3, 1))));
    }
    for x in w.iter().chain(&v) {
        s.assert(x.ge(num(&-d.clone())));
        s.assert(x.le(num(&d)));
    }
    // the fallback (zero) play stays in X; the witness succeeds and keeps the spec
    s.assert(holds(&admissible, &ul));
    let uw = sum(&ul, &w);
    s.assert(holds(&rows, &uw));
    s.assert(leader(&uw, &r));
    // v minimizes x[9] over P(uL): its KKT conditions over the path rows and U_F's box
    let uv = sum(&ul, &v);
    let c = position(9);
    let mut grad: Vec<Vec<Real>> = vec![Vec::new(); N];
    for (i, (a, b)) in rows.iter().enumerate() {
        let l = Real::new_const(format!("l{i}"));
        let g = affine(a, &uv, b);
        s.assert(g.ge(num(&q(0, 1))));
        s.assert(l.ge(num(&q(0, 1))));
        s.assert(Bool::or(&[l.eq(num(&q(0, 1))), g.eq(num(&q(0, 1)))]));
        for k in 0..N {
            if a[k] != q(0, 1) {
                grad[k].push(Real::mul(&[num(&a[k]), l.clone()]));
            }
        }
    }
    for k in 0..N {
        // the box rows v_k ≥ −d and −v_k ≥ −d, multipliers lo and hi
        let lo = Real::new_const(format!("blo{k}"));
        let hi = Real::new_const(format!("bhi{k}"));
        for (m, g) in [
            (&lo, Real::add(&[v[k].clone(), num(&d)])),
            (&hi, Real::sub(&[num(&d), v[k].clone()])),
        ] {
            s.assert(m.ge(num(&q(0, 1))));
            s.assert(Bool::or(&[m.eq(num(&q(0, 1))), g.eq(num(&q(0, 1)))]));
        }
        grad[k].push(lo.clone());
        grad[k].push(Real::mul(&[num(&q(-1, 1)), hi.clone()]));
        s.assert(num(&c[k]).eq(Real::add(&grad[k])));
    }
    s.assert(leader(&uv, &r));
    s.assert(margin(&r));
    s
}

#[test]
fn case1_margin_optimum_is_47_over_128() {
    // Step 1: B1 at t = 5…9 leaves the x axis no cooperative plan.
    let dir = tmp();
    for t in 5..=9 {
        let cert = dir
            .path()
            .join(format!("b1_at_{t}.json"))
            .display()
            .to_string();
        let problem = format!("problems/paper/case1_x_axis/b1_at_{t}.toml");
        let o = run(&[
            "synth",
            &problem,
            "--solution",
            "cooperative",
            "-q",
            "-o",
            &cert,
        ]);
        assert_eq!(code(&o), 1, "t* = {t}: {}", stdout(&o));
        assert_eq!(json(&cert)["verdict"], "no-plan");
        assert_verifies(&cert);
    }
    // Step 2: the KKT relaxation of B1 at t = 4 has no plan with margin above 47/128 ...
    let bound = q(47, 128);
    let above = relaxation(|r| r.gt(num(&bound)));
    assert_eq!(above.check(), SatResult::Unsat);
    let smt2 = format!("(set-logic QF_LRA)\n{above}\n(check-sat)\n");
    // (cvc5 takes about 36 s here, Z3 about 4 s)
    match stackstl::cvc5::check(&smt2, Duration::from_secs(300)) {
        Ok(a) => assert_eq!(a, stackstl::cvc5::Cvc5Answer::Unsat, "cvc5"),
        Err(why) => panic!("cvc5 could not be run: {why}"),
    }
    // ... and one at 47/128 (the certified plan's own margin), so it is not vacuous.
    let at = relaxation(|r| r.eq(num(&bound)));
    assert_eq!(at.check(), SatResult::Sat);
}
