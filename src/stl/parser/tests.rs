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

/// The warnings of `s`, as `(operator, temporal, side, warned text)`.
fn warnings(s: &str) -> Vec<(String, String, String, String)> {
    parse_with(s, &|_| false)
        .unwrap_or_else(|e| panic!("{s}: {e}"))
        .warnings
        .into_iter()
        .map(|w| {
            let ParseWarningKind::Grouping {
                op, temporal, side, ..
            } = w.kind;
            (op, temporal, side, s[w.span.start..w.span.end].to_string())
        })
        .collect()
}

#[test]
fn and_or_inside_until_release_without_parentheses_is_warned() {
    let w = |op: &str, t: &str, side: &str, text: &str| {
        (
            op.to_string(),
            t.to_string(),
            side.to_string(),
            text.to_string(),
        )
    };
    // the example of the issue: `a U[2,6] ((b & c) R[0,6] d)`
    assert_eq!(
        warnings("(a) U[2,6] (b) & (c) R[0,6] (d)"),
        [w("&", "R[0,6]", "left", "(b) & (c)")]
    );
    assert_eq!(
        warnings("a | b U[0,3] c & d"),
        [
            w("|", "U[0,3]", "left", "a | b"),
            w("&", "U[0,3]", "right", "c & d")
        ]
    );
    assert_eq!(
        warnings("a R[0,1] b until[0,2] c or d"),
        [w("|", "U[0,2]", "right", "c or d")]
    );
    // parentheses that decide the grouping, or no `&`/`|` beside `U`/`R`: no warning
    for s in [
        "(a & b) U[0,3] c",
        "a U[0,3] (b | c)",
        "((a & b)) U[0,3] ((c | d))",
        "a & (b U[0,3] c)",
        "(a) & (b) | c",
        "a U[0,1] b R[0,2] c",
        "F[0,2] a U[0,1] !b",
        "a U[0,1] b -> c & d",
        "(a U[0,1] b) & c",
        "x + 1 >= 2 U[0,1] y <= 1",
    ] {
        assert!(warnings(s).is_empty(), "{s}: {:?}", warnings(s));
    }
    // a warning in a reading given up (a `(` re-read as arithmetic) is dropped with it
    assert!(warnings("(x + 1) >= 2 & y >= 0").is_empty());
    // `parse` is the same parse, without the warnings
    assert_eq!(
        p("(a) U[2,6] (b) & (c) R[0,6] (d)"),
        p("a U[2,6] ((b & c) R[0,6] d)")
    );
}

#[test]
fn the_grouping_warning_says_how_it_was_read() {
    let parsed = parse_with("(a) U[2,6] (b) & (c) R[0,6] (d)", &|_| false).unwrap();
    let [w] = &parsed.warnings[..] else {
        panic!("{:?}", parsed.warnings)
    };
    let ParseWarningKind::Grouping { read_as, .. } = &w.kind;
    assert_eq!(read_as, "(b & c) R[0,6] d");
    assert_eq!(
        w.to_string(),
        "`&` and `R[0,6]` mixed without parentheses: the `&` is grouped inside the left operand of `R[0,6]`"
    );
}

#[test]
fn operators_of_other_tools_are_named() {
    let none = |_: &str| false;
    for (text, name, needle, at) in [
        (
            "X x >= 1",
            "X",
            "`X` (next) is not an operator of stackstl's STL; write `F[1,1] φ`",
            0,
        ),
        (
            "G[0,3] (a -> next b)",
            "next",
            "`next` (next) is not an operator",
            13,
        ),
        ("F[0,2] X[1,1] a", "X", "(next)", 7),
        ("(X (a))", "X", "(next)", 1),
        (
            "H[0,3] a",
            "H",
            "`H` (historically) is a past-time operator",
            0,
        ),
        ("once[0,3] a", "once", "write `F[a,b] φ`", 0),
        ("O (x >= 1)", "O", "(once)", 0),
        ("prev a", "prev", "past-time", 0),
        ("a S[0,2] b", "S", "`S` (since) is a past-time operator", 2),
        ("(a since[0,2] b) & c", "since", "past-time", 3),
        ("a W[0,2] b", "W", "weak until", 2),
        ("a xor b", "xor", "`!(φ <-> ψ)`", 2),
    ] {
        let e = parse_with(text, &none).expect_err(text);
        assert!(
            matches!(e.kind, ParseErrorKind::NotAnOperator(_)),
            "{text}: {e}"
        );
        assert!(e.to_string().contains(needle), "{text}: {e}");
        assert_eq!(e.span.start, at, "{text}: {e}");
        assert_eq!(&text[e.span.start..e.span.end], name, "{text}");
        // a name the problem declares is a name: the generic message
        let e = parse_with(text, &|n| n == name).expect_err(text);
        assert!(
            !matches!(e.kind, ParseErrorKind::NotAnOperator(_)),
            "{text}: {e}"
        );
    }
    // names standing where names go are names, whatever they spell
    for text in [
        "X & a",
        "F[0,1] H",
        "X >= 1 | S",
        "H in [0, 1]",
        "X U[0,2] next",
    ] {
        assert!(parse_with(text, &none).is_ok(), "{text}");
    }
}
