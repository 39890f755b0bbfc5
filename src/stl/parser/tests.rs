//! Unit tests of the parser: precedence, atoms, ranges and regions, aliases, errors.

use super::*;
use crate::rational::{int, rat};
use crate::stl::ast::{Formula, Kind};

fn p(s: &str) -> Formula {
    parse(s).unwrap_or_else(|e| panic!("{s}: {e} at {:?}", e.span))
}

/// The parsed formula's kind, moved out (`Formula` has a `Drop`).
fn k(s: &str) -> Kind {
    std::mem::replace(&mut p(s).kind, Kind::True)
}

#[test]
fn precedence() {
    // unary > & > | > U > -> > <->
    let f = p("a & b | c");
    assert!(matches!(f.kind, Kind::Or(..)));
    let f = p("a | b U[0,3] c | d");
    assert!(matches!(f.kind, Kind::Until(..)));
    let f = p("a U[0,1] b -> c");
    assert!(matches!(f.kind, Kind::Implies(..)));
    let f = p("a -> b <-> c");
    assert!(matches!(f.kind, Kind::Iff(..)));
    let f = p("F[0,2] a & b");
    assert!(matches!(f.kind, Kind::And(..)));
    let f = p("!a & b");
    assert!(matches!(f.kind, Kind::And(..)));
    // -> is right-associative
    let Kind::Implies(_, r) = k("a -> b -> c") else {
        panic!()
    };
    assert!(matches!(r.kind, Kind::Implies(..)));
    // & is left-associative
    let Kind::And(l, _) = k("a & b & c") else {
        panic!()
    };
    assert!(matches!(l.kind, Kind::And(..)));
}

#[test]
fn atoms_are_normalized() {
    let Kind::Atom { expr, strict } = k("x + 0.5*vx <= 3") else {
        panic!()
    };
    assert!(!strict);
    assert_eq!(expr.constant, int(3));
    assert_eq!(expr.terms["x"], int(-1));
    assert_eq!(expr.terms["vx"], rat(-1, 2));
    let Kind::Atom { expr, strict } = k("2*y - x > 1/3") else {
        panic!()
    };
    assert!(strict);
    assert_eq!(expr.constant, rat(-1, 3));
    assert_eq!(expr.terms["y"], int(2));
    let Kind::Atom { expr, .. } = k("(x + y)/2 >= -(1 - y)") else {
        panic!()
    };
    assert_eq!(expr.terms["x"], rat(1, 2));
    assert_eq!(expr.terms["y"], rat(-1, 2));
    assert_eq!(expr.constant, int(1));
}

#[test]
fn ranges_and_regions() {
    let Kind::And(l, r) = k("x in [8, 10] & A1") else {
        panic!()
    };
    assert!(matches!(
        l.kind,
        Kind::In {
            lo_open: false,
            hi_open: false,
            ..
        }
    ));
    assert_eq!(r.kind, Kind::Region("A1".into()));
    assert!(matches!(
        p("y in (6.5, 8]").kind,
        Kind::In {
            lo_open: true,
            hi_open: false,
            ..
        }
    ));
    assert!(matches!(p("x in [-1/2, 1e1]").kind, Kind::In { .. }));
}

#[test]
fn aliases() {
    assert_eq!(p("always[0:3] eventually[1,2] a"), p("G[0,3] F[1,2] a"));
    assert_eq!(p("alw_[0,3] ev_[1,2] a"), p("G[0,3] F[1,2] a"));
    assert_eq!(p("[]_[0,3] <>_[1,2] a"), p("G[0,3] F[1,2] a"));
    assert_eq!(p("a until[0,3] b"), p("a U[0,3] b"));
    assert_eq!(
        p("not a and b or c implies d iff e"),
        p("!a & b | c -> d <-> e")
    );
    assert_eq!(p("a && b || c"), p("a & b | c"));
}

#[test]
fn parenthesized_terms_and_formulas() {
    assert!(matches!(p("(x >= 1)").kind, Kind::Atom { .. }));
    assert!(matches!(p("(x + 1) >= 1").kind, Kind::Atom { .. }));
    assert!(matches!(p("((a | b)) & c").kind, Kind::And(..)));
    assert!(matches!(p("(a)").kind, Kind::Region(_)));
}

#[test]
fn errors() {
    let cases = [
        ("F[1,10] A1 )", "unexpected"),
        ("F[3,1] a", "lower bound 3 exceeds upper bound 1"),
        ("F a", "bounded interval"),
        ("x * y >= 1", "product of two variable"),
        ("x / y >= 1", "division by a variable"),
        ("x >= 1 &", "expected a formula"),
        ("x in [1 2]", "`,`"),
        ("G[0,1.5] a", "whole number"),
        ("x @ 3", "unexpected character `@`"),
        ("(a & b", "`)`"),
        ("x >= ", "a number, a variable"),
        ("x >= 1/0", "division by zero"),
        ("F[-1,2] a", "non-negative"),
        ("x + 1", "comparison"),
        ("", "a formula"),
    ];
    for (text, needle) in cases {
        let e = parse(text).expect_err(text);
        assert!(
            e.to_string().contains(needle),
            "{text:?}: {e} does not mention {needle:?}"
        );
        assert!(e.span.start <= text.len());
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let text = format!("{}a{}", "(".repeat(5000), ")".repeat(5000));
    assert!(matches!(
        parse(&text).unwrap_err().kind,
        ParseErrorKind::TooDeep(_)
    ));
    let text = format!("{}a", "!".repeat(5000));
    assert!(parse(&text).is_err());
    let text = format!("{}x >= 1", "-".repeat(5000));
    assert!(parse(&text).is_err());
}
