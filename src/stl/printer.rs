//! Prints a [`Formula`] in the text syntax with the fewest parentheses that parse back
//! to the same formula: `parse(&print(f)) == f`.

use num_traits::{One, Signed, Zero};

use super::ast::{Formula, Interval, Kind, LinExpr};
use crate::rational::{format_rational, Rat};

const IFF: u8 = 1;
const IMPLIES: u8 = 2;
const UNTIL: u8 = 3;
const OR: u8 = 4;
const AND: u8 = 5;
const UNARY: u8 = 6;
const ATOM: u8 = 7;

/// The canonical text of a formula.
pub fn print(f: &Formula) -> String {
    let mut out = String::new();
    go(f, 0, &mut out);
    out
}

fn prec(f: &Formula) -> u8 {
    match &f.kind {
        Kind::Iff(..) => IFF,
        Kind::Implies(..) => IMPLIES,
        Kind::Until(..) | Kind::Release(..) => UNTIL,
        Kind::Or(..) => OR,
        Kind::And(..) => AND,
        Kind::Not(_) | Kind::Eventually(..) | Kind::Always(..) => UNARY,
        _ => ATOM,
    }
}

fn go(f: &Formula, need: u8, out: &mut String) {
    let p = prec(f);
    let paren = p < need;
    if paren {
        out.push('(');
    }
    match &f.kind {
        Kind::True | Kind::False | Kind::Atom { .. } | Kind::In { .. } | Kind::Region(_) => {
            leaf(f, out)
        }
        Kind::Not(g) => {
            out.push('!');
            go(g, UNARY, out);
        }
        Kind::Eventually(iv, g) => unary("F", iv, g, out),
        Kind::Always(iv, g) => unary("G", iv, g, out),
        // left-associative: the right operand must bind tighter
        Kind::And(..) => chain(f, " & ", AND, out),
        Kind::Or(..) => chain(f, " | ", OR, out),
        Kind::Iff(a, b) => binary(a, " <-> ", b, IFF, IFF + 1, out),
        // right-associative: the left operand must bind tighter
        Kind::Implies(a, b) => binary(a, " -> ", b, IMPLIES + 1, IMPLIES, out),
        Kind::Until(iv, a, b) => binary(
            a,
            &format!(" U[{},{}] ", iv.a, iv.b),
            b,
            UNTIL + 1,
            UNTIL,
            out,
        ),
        Kind::Release(iv, a, b) => binary(
            a,
            &format!(" R[{},{}] ", iv.a, iv.b),
            b,
            UNTIL + 1,
            UNTIL,
            out,
        ),
    }
    if paren {
        out.push(')');
    }
}

/// The canonical text of a leaf (`true`, `false`, an atom, a range, a region name);
/// nothing for a formula with sub-formulas.
pub(super) fn leaf(f: &Formula, out: &mut String) {
    match &f.kind {
        Kind::True => out.push_str("true"),
        Kind::False => out.push_str("false"),
        Kind::Atom { expr, strict } => atom(expr, *strict, out),
        Kind::In {
            var,
            lo,
            hi,
            lo_open,
            hi_open,
        } => {
            out.push_str(&format!(
                "{var} in {}{}, {}{}",
                if *lo_open { '(' } else { '[' },
                format_rational(lo),
                format_rational(hi),
                if *hi_open { ')' } else { ']' }
            ));
        }
        Kind::Region(r) => out.push_str(r),
        _ => {}
    }
}

fn unary(op: &str, iv: &Interval, g: &Formula, out: &mut String) {
    out.push_str(&format!("{op}[{},{}] ", iv.a, iv.b));
    go(g, UNARY, out);
}

/// A left-nested chain of one associative operator (`&` or `|`, precedence `p`),
/// printed along its left spine in a loop: a chain of 10,000 conjuncts is 10,000 deep.
fn chain(f: &Formula, op: &str, p: u8, out: &mut String) {
    let mut rights = Vec::new();
    let mut at = f;
    while let Kind::And(a, b) | Kind::Or(a, b) = &at.kind {
        if prec(at) != p {
            break;
        }
        rights.push(&**b);
        at = a;
    }
    go(at, p, out);
    for b in rights.into_iter().rev() {
        out.push_str(op);
        go(b, p + 1, out);
    }
}

fn binary(a: &Formula, op: &str, b: &Formula, left: u8, right: u8, out: &mut String) {
    go(a, left, out);
    out.push_str(op);
    go(b, right, out);
}

/// `Σ cᵢxᵢ ≥ −k` with the constant moved to the right (`x >= 8`, `-x >= -10`).
fn atom(e: &LinExpr, strict: bool, out: &mut String) {
    let op = if strict { ">" } else { ">=" };
    let rhs = format_rational(&-e.constant.clone());
    if e.terms.is_empty() {
        out.push_str(&format!("0 {op} {rhs}"));
        return;
    }
    let mut first = true;
    for (v, c) in &e.terms {
        let neg = c.is_negative();
        let mag = c.abs();
        if first {
            if neg {
                out.push('-');
            }
        } else {
            out.push_str(if neg { " - " } else { " + " });
        }
        first = false;
        coefficient(&mag, v, out);
    }
    out.push_str(&format!(" {op} {rhs}"));
}

fn coefficient(mag: &Rat, v: &str, out: &mut String) {
    debug_assert!(!mag.is_zero());
    if mag.is_one() {
        out.push_str(v);
    } else {
        out.push_str(&format!("{}*{v}", format_rational(mag)));
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use super::*;

    #[test]
    fn round_trips() {
        for s in [
            "F[1,10] A1 & G[14,16] A2 & F[20,25] A3",
            "a & (b & c)",
            "(a | b) & c",
            "!(a & b)",
            "!!a",
            "(a -> b) -> c",
            "a -> b -> c",
            "a <-> (b <-> c)",
            "(a U[0,2] b) U[1,3] c",
            "a R[0,2] b R[1,3] c",
            "x + 0.5*vx <= 3",
            "2*y - x > 1/3",
            "x in (1, 2] | y in [-1/2, 3)",
            "G[0,4] (x >= 1 -> F[0,2] y < -2)",
            "3 >= 2",
            "F[0,1] (a | b)",
            "!F[0,1] a",
            "true & !false",
        ] {
            let f = parse(s).unwrap();
            let printed = print(&f);
            let g = parse(&printed).unwrap_or_else(|e| panic!("{printed}: {e}"));
            assert_eq!(f, g, "{s} printed as {printed}");
        }
    }

    #[test]
    fn prints_readably() {
        let f = parse("x + 0.5*vx <= 3").unwrap();
        assert_eq!(print(&f), "-1/2*vx - x >= -3");
        let f = parse("F[1,10] (x in [8, 10] & y in [8, 10])").unwrap();
        assert_eq!(print(&f), "F[1,10] (x in [8, 10] & y in [8, 10])");
    }
}
