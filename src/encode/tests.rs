//! Unit tests of the encoder: implicants, set minima, numerals, exact model values.

use z3::ast::Real;
use z3::{SatResult, Solver};

use super::*;
use crate::problem::LinearSet;
use crate::rational::{int, parse_rational, rat};

#[test]
fn an_implicant_keeps_conjuncts_and_the_roomiest_disjunct() {
    let p = crate::problem::tests::case1();
    let mut enc = Encoder::new(&p);
    let (x, y) = (enc.fresh("x".into()), enc.fresh("y".into()));
    let at_least = |v: usize, k: i64| {
        let mut e = Lin::var(v);
        e.constant -= int(k);
        e
    };
    let (x1, x5, y0) = (
        enc.compare(&at_least(x, 1), false),
        enc.compare(&at_least(x, 5), true),
        enc.compare(&at_least(y, 0), false),
    );
    let f = conjunction(vec![disjunction(vec![x5.clone(), x1.clone()]), y0.clone()]);
    let model = |xv: i64, yv: i64| {
        let s = Solver::new();
        s.assert(enc.var_term(x).eq(Real::from_big_rational(&int(xv))));
        s.assert(enc.var_term(y).eq(Real::from_big_rational(&int(yv))));
        assert_eq!(s.check(), SatResult::Sat);
        s.get_model().unwrap()
    };
    // x = 6: x ≥ 1 holds by 5, x > 5 by 1 — the roomier one, and every conjunct
    let lits = implicant(&f, &model(6, 1));
    assert_eq!(lits, vec![x1.clone(), y0.clone()]);
    // x = 3: only x ≥ 1 holds
    assert_eq!(implicant(&f, &model(3, 0)), vec![x1.clone(), y0.clone()]);
    // false in the model: nothing implies it through the model
    assert!(implicant(&f, &model(0, 1)).is_empty());
    // the literals are the encoder's comparisons, read back as rows
    let rows = enc.linear_rows(&lits).unwrap();
    assert_eq!(rows, vec![(at_least(x, 1), false), (at_least(y, 0), false)]);
    assert_eq!(enc.linear_rows(&[f]), None);
}

#[test]
fn set_minimum_box_constraints_and_unbounded() {
    let set = |constraints: Vec<crate::problem::LinearConstraint>, hi: Option<Rat>| LinearSet {
        names: vec!["a".into(), "b".into()],
        lower: vec![Some(int(-1)), Some(int(-1))],
        upper: vec![Some(int(2)), hi],
        constraints,
    };
    // box: min (-a - b) = -4 at (2, 2)
    assert_eq!(
        set_min(&set(vec![], Some(int(2))), &[int(-1), int(-1)]),
        Some(int(-4))
    );
    // with 1 - a - b >= 0: min (-a - b) = -1, by the exact LP
    let c = crate::problem::LinearConstraint {
        coefs: vec![int(-1), int(-1)],
        constant: int(1),
        strict: true,
        text: "a + b < 1".into(),
    };
    assert_eq!(
        set_min(&set(vec![c.clone()], Some(int(2))), &[int(-1), int(-1)]),
        Some(int(-1))
    );
    // b unbounded above: -b has no minimum over the box; with a + b < 1 and a >= -1,
    // b < 2: the infimum -2 over the closure
    assert_eq!(set_min(&set(vec![], None), &[int(0), int(-1)]), None);
    assert_eq!(
        set_min(&set(vec![c], None), &[int(0), int(-1)]),
        Some(int(-2))
    );
}

#[test]
fn numerals_by_hand() {
    assert_eq!(numeral("3.0"), Some(int(3)));
    assert_eq!(numeral("(- 3.0)"), Some(int(-3)));
    assert_eq!(numeral("(/ 1.0 3.0)"), Some(rat(1, 3)));
    assert_eq!(numeral("(- (/ 1.0 3.0))"), Some(rat(-1, 3)));
    assert_eq!(numeral("(/ (- 1.0) 3.0)"), Some(rat(-1, 3)));
    assert_eq!(numeral("0.25"), Some(rat(1, 4)));
    assert_eq!(numeral("(root-obj (+ (^ x 2) (- 2)) 2)"), None);
    assert_eq!(numeral("x"), None);
    assert_eq!(numeral("(/ 1.0 0.0)"), None);
}

#[test]
fn model_values_beyond_i64_are_exact() {
    let big = parse_rational("123456789012345678901234567890123/98765432109876543210987").unwrap();
    let tiny = parse_rational("-1/340282366920938463463374607431768211457").unwrap();
    for value in [big, tiny, rat(7, 3), int(0)] {
        let x = Real::new_const("x");
        let s = Solver::new();
        s.assert(x.eq(Real::from_big_rational(&value)));
        assert_eq!(s.check(), SatResult::Sat);
        let m = s.get_model().unwrap();
        let got = numeral(&m.eval(&x, true).unwrap().to_string()).unwrap();
        assert_eq!(got, value);
    }
    // and values Z3 computes itself: x = 1/3 * 10^30 / 7
    let x = Real::new_const("y");
    let s = Solver::new();
    let k = Rat::from_integer(num_traits::pow(num_bigint::BigInt::from(10), 30));
    s.assert(
        Real::mul(&[Real::from_big_rational(&int(21)), x.clone()]).eq(Real::from_big_rational(&k)),
    );
    assert_eq!(s.check(), SatResult::Sat);
    let got = numeral(&s.get_model().unwrap().eval(&x, true).unwrap().to_string()).unwrap();
    assert_eq!(got, k / int(21));
}
