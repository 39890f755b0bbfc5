//! The grouped printing of a formula: how the parser read it, every grouping decided by
//! parentheses (docs/DESIGN.md §4 "What was parsed"), so that a user can see what
//! `a U[2,6] b & c R[0,6] d` means (`a U[2,6] ((b & c) R[0,6] d)`).
//!
//! The rules:
//! * an operand of a binary operator (`&`, `|`, `->`, `<->`, `U`, `R`) is written bare
//!   when it is a leaf (`true`, `false`, a comparison, a range, a region name), else in
//!   parentheses;
//! * so is the operand of `F` and `G` (`F[0,5] x >= 1`, `G[0,2] (a & b)`); the operand
//!   of `!` is written bare only when it is `true`, `false` or a region name
//!   (`!(x >= 1)`: `!x >= 1` would read as a comparison of `!x`);
//! * a chain `a & b & c` (one left-nested chain of one operator, which resolution turns
//!   into one n-ary node) is written flat, `(a & b & c)` as an operand;
//! * comparisons and ranges are shown as written (whitespace collapsed, outer
//!   parentheses dropped) when `source` holds their text, else in the canonical form of
//!   [`super::print`];
//! * region names are kept: their definitions are printed on their own.
//!
//! `parse(&print_grouped(f, src)) == f` (unit tests here and in `tests/stl_properties.rs`).
//! The printing walks an explicit work list, never the call stack: a chain of 10,000
//! conjuncts (or a left-nested `<->` chain) is as deep as it is long.

use super::ast::{Formula, Kind};
use super::parser::parse;
use super::printer::leaf;

/// Where a sub-formula stands, which decides its parentheses.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Place {
    /// The whole formula: no parentheses.
    Top,
    /// An operand of `&`, `|`, `->`, `<->`, `U`, `R`, `F`, `G`.
    Operand,
    /// The operand of `!`.
    Not,
}

enum Job<'a> {
    Node(&'a Formula, Place),
    Text(String),
}

/// `f` with every grouping in parentheses; `source` is the text `f` was parsed from
/// (its spans point into it), or `""`.
pub fn print_grouped(f: &Formula, source: &str) -> String {
    let mut out = String::new();
    let mut work = vec![Job::Node(f, Place::Top)];
    while let Some(job) = work.pop() {
        let (f, place) = match job {
            Job::Text(t) => {
                out.push_str(&t);
                continue;
            }
            Job::Node(f, place) => (f, place),
        };
        if f.is_leaf() {
            let bare =
                place != Place::Not || matches!(f.kind, Kind::True | Kind::False | Kind::Region(_));
            if !bare {
                out.push('(');
            }
            written_leaf(f, source, &mut out);
            if !bare {
                out.push(')');
            }
            continue;
        }
        if place != Place::Top {
            out.push('(');
            work.push(Job::Text(")".into()));
        }
        // pushed in reverse: the last pushed is printed first
        match &f.kind {
            Kind::Not(g) => {
                work.push(Job::Node(g, Place::Not));
                work.push(Job::Text("!".into()));
            }
            Kind::Eventually(iv, g) | Kind::Always(iv, g) => {
                let op = if matches!(f.kind, Kind::Eventually(..)) {
                    "F"
                } else {
                    "G"
                };
                work.push(Job::Node(g, Place::Operand));
                work.push(Job::Text(format!("{op}[{},{}] ", iv.a, iv.b)));
            }
            Kind::And(..) | Kind::Or(..) => {
                let and = matches!(f.kind, Kind::And(..));
                let op = if and { " & " } else { " | " };
                // the chain's operands, last first, along its left spine
                let mut at = f;
                let mut first = true;
                while let (Kind::And(a, b), true) | (Kind::Or(a, b), false) = (&at.kind, and) {
                    if !first {
                        work.push(Job::Text(op.into()));
                    }
                    work.push(Job::Node(b, Place::Operand));
                    first = false;
                    at = a;
                }
                work.push(Job::Text(op.into()));
                work.push(Job::Node(at, Place::Operand));
            }
            Kind::Implies(a, b) | Kind::Iff(a, b) => {
                let op = if matches!(f.kind, Kind::Implies(..)) {
                    " -> "
                } else {
                    " <-> "
                };
                work.push(Job::Node(b, Place::Operand));
                work.push(Job::Text(op.into()));
                work.push(Job::Node(a, Place::Operand));
            }
            Kind::Until(iv, a, b) | Kind::Release(iv, a, b) => {
                let op = if matches!(f.kind, Kind::Until(..)) {
                    "U"
                } else {
                    "R"
                };
                work.push(Job::Node(b, Place::Operand));
                work.push(Job::Text(format!(" {op}[{},{}] ", iv.a, iv.b)));
                work.push(Job::Node(a, Place::Operand));
            }
            Kind::True | Kind::False | Kind::Atom { .. } | Kind::In { .. } | Kind::Region(_) => {}
        }
    }
    out
}

/// A leaf as its source text says it (whitespace collapsed, outer parentheses dropped),
/// when that text reads back as the same leaf; else its canonical text.
fn written_leaf(f: &Formula, source: &str, out: &mut String) {
    if matches!(f.kind, Kind::Atom { .. } | Kind::In { .. }) {
        if let Some(text) = source.get(f.span.start..f.span.end) {
            let same = |t: &str| !t.is_empty() && parse(t).is_ok_and(|g| g == *f);
            let mut text = text.split_whitespace().collect::<Vec<_>>().join(" ");
            if same(&text) {
                // `((x >= 1))` → `x >= 1`; not `(x + 1) >= (y)`, nor `x in (0, 1)`'s `)`
                while let Some(inner) = text.strip_prefix('(').and_then(|t| t.strip_suffix(')')) {
                    if !same(inner.trim()) {
                        break;
                    }
                    text = inner.trim().to_string();
                }
                out.push_str(&text);
                return;
            }
        }
    }
    leaf(f, out);
}

/// How many leaves (comparisons, ranges, region names, `true`, `false`) `f` has.
pub fn atom_count(f: &Formula) -> usize {
    let mut n = 0;
    let mut work = vec![f];
    while let Some(g) = work.pop() {
        if g.is_leaf() {
            n += 1;
        }
        work.extend(g.children());
    }
    n
}

/// `text` cut to about `max` characters, at a character boundary, with `… (N atoms;
/// stackstl parse shows all)` after the cut; unchanged when it is no longer than `max`.
pub fn shorten(text: &str, atoms: usize, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let keep: String = text.chars().take(max.saturating_sub(40).max(20)).collect();
    format!("{keep} … ({atoms} atoms; `stackstl parse` shows all)")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grouped(s: &str) -> String {
        print_grouped(&parse(s).unwrap(), s)
    }

    #[test]
    fn shows_the_grouping() {
        // the example of the issue: & binds tighter than U and R, U and R to the right
        assert_eq!(
            grouped("(a) U[2,6] (b) & (c) R[0,6] (d)"),
            "a U[2,6] ((b & c) R[0,6] d)"
        );
        assert_eq!(grouped("a | b U[0,3] c | d"), "(a | b) U[0,3] (c | d)");
        assert_eq!(grouped("a & b | c & d"), "(a & b) | (c & d)");
        assert_eq!(grouped("a & b & c & d"), "a & b & c & d");
        assert_eq!(grouped("a & (b & c)"), "a & (b & c)");
        assert_eq!(grouped("a -> b -> c"), "a -> (b -> c)");
        assert_eq!(grouped("a <-> b <-> c"), "(a <-> b) <-> c");
        assert_eq!(grouped("F[0,2] a & b"), "(F[0,2] a) & b");
        assert_eq!(grouped("!a & x >= 1"), "(!a) & x >= 1");
        assert_eq!(grouped("G[0,4] x >= 1"), "G[0,4] x >= 1");
        assert_eq!(grouped("!x >= 1 & !a"), "(!(x >= 1)) & (!a)");
        assert_eq!(grouped("!!a"), "!(!a)");
        assert_eq!(
            grouped("F[1,10] A1 & G[14,16] A2 & F[20,25] A3"),
            "(F[1,10] A1) & (G[14,16] A2) & (F[20,25] A3)"
        );
    }

    #[test]
    fn atoms_are_shown_as_written() {
        assert_eq!(
            grouped("x + 0.5*vx <= 3 &  ((y in [1, 2]))"),
            "x + 0.5*vx <= 3 & y in [1, 2]"
        );
        assert_eq!(
            grouped("(x + 1) >= 2 | y\n  > 1/3"),
            "(x + 1) >= 2 | y > 1/3"
        );
        // no source (a formula built in code): the canonical form
        let f = parse("x + 0.5*vx <= 3 & a").unwrap();
        assert_eq!(print_grouped(&f, ""), "-1/2*vx - x >= -3 & a");
    }

    #[test]
    fn round_trips() {
        for s in [
            "F[1,10] A1 & G[14,16] A2 & F[20,25] A3",
            "(a) U[2,6] (b) & (c) R[0,6] (d)",
            "a & (b & c)",
            "(a | b) & c",
            "!(a & b)",
            "!!a",
            "(a -> b) -> c",
            "a -> b -> c",
            "a <-> (b <-> c)",
            "a <-> b <-> c",
            "(a U[0,2] b) U[1,3] c",
            "a R[0,2] b R[1,3] c",
            "x + 0.5*vx <= 3",
            "(x + y)/2 >= -(1 - y) & ((x >= 1))",
            "x in (1, 2] | y in [-1/2, 3)",
            "G[0,4] (x >= 1 -> F[0,2] y < -2)",
            "3 >= 2",
            "!F[0,1] a",
            "true & !false",
            "not a and b or c implies d iff e",
            "always[0:3] eventually[1,2] (x > 0) until[0,2] y <= 1",
        ] {
            let f = parse(s).unwrap();
            for src in [s, ""] {
                let printed = print_grouped(&f, src);
                let g = parse(&printed).unwrap_or_else(|e| panic!("{printed}: {e}"));
                assert_eq!(f, g, "{s} printed as {printed}");
            }
        }
    }

    #[test]
    fn a_long_chain_prints_without_recursion() {
        let s = vec!["x >= 0"; 10_000].join(" & ");
        let f = parse(&s).unwrap();
        assert_eq!(print_grouped(&f, &s), s);
        assert_eq!(atom_count(&f), 10_000);
        let s = vec!["a"; 5_000].join(" <-> ");
        let f = parse(&s).unwrap();
        let printed = print_grouped(&f, &s);
        assert!(printed.starts_with("((((") && printed.ends_with(") <-> a"));
        assert_eq!(printed.matches('(').count(), 4_998);
    }

    #[test]
    fn long_lines_are_cut() {
        let s = vec!["x >= 0"; 100].join(" & ");
        let short = shorten(&s, 100, 200);
        assert!(short.chars().count() < 220, "{short}");
        assert!(short.ends_with("… (100 atoms; `stackstl parse` shows all)"));
        assert_eq!(shorten("a & b", 2, 200), "a & b");
    }
}
