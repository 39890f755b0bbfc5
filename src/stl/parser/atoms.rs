//! Atoms: comparisons of linear arithmetic terms (`x + 2*y >= 1`), folded to one linear
//! expression, and ranges (`x in [a, b]`).

use num_traits::{One, Zero};

use super::lexer::Tok;
use super::{is_keyword, PResult, ParseError, ParseErrorKind, Parser};
use crate::diag::Span;
use crate::rational::{parse_rational, Rat};
use crate::stl::ast::{Cmp, Formula, Kind, LinExpr};

/// Largest numerator or denominator of a folded number, in bits (twice a literal's
/// [`crate::rational::MAX_BITS`]).
const MAX_NUMBER_BITS: u64 = 8192;

impl Parser<'_> {
    pub(super) fn in_interval(&mut self, var: String, start: Span) -> PResult<Formula> {
        let lo_open = match self.peek() {
            Tok::LBrack => false,
            Tok::LParen => true,
            _ => return self.err("`[` or `(` opening the range after `in`"),
        };
        self.bump();
        let lo = self.constant()?;
        self.expect(Tok::Comma, "`,` between the range's ends")?;
        let hi = self.constant()?;
        let hi_open = match self.peek() {
            Tok::RBrack => false,
            Tok::RParen => true,
            _ => return self.err("`]` or `)` closing the range"),
        };
        let end = self.bump().1;
        Ok(Formula {
            kind: Kind::In {
                var,
                lo,
                hi,
                lo_open,
                hi_open,
            },
            span: start.join(end),
        })
    }

    /// A constant arithmetic expression (`-3`, `1/3`, `6.5`).
    fn constant(&mut self) -> PResult<Rat> {
        let start = self.span();
        let e = self.expr()?;
        if !e.is_constant() {
            return Err(ParseError {
                kind: ParseErrorKind::Unexpected {
                    expected: "a constant".to_string(),
                    found: "an expression with variables".to_string(),
                },
                span: start.join(Span::new(start.start, self.prev_end())),
            });
        }
        Ok(e.constant)
    }

    pub(super) fn atom(&mut self) -> PResult<Formula> {
        let start = self.span();
        let lhs = self.expr()?;
        let op = match self.peek() {
            Tok::Ge => Cmp::Ge,
            Tok::Gt => Cmp::Gt,
            Tok::Le => Cmp::Le,
            Tok::Lt => Cmp::Lt,
            _ => return self.err("a comparison (`>=`, `>`, `<=`, `<`) or an operator"),
        };
        self.bump();
        let rhs = self.expr()?;
        let minus = -Rat::one();
        let (expr, strict) = match op {
            Cmp::Ge => (lhs.add(&rhs, &minus), false),
            Cmp::Gt => (lhs.add(&rhs, &minus), true),
            Cmp::Le => (rhs.add(&lhs, &minus), false),
            Cmp::Lt => (rhs.add(&lhs, &minus), true),
        };
        Ok(Formula {
            kind: Kind::Atom { expr, strict },
            span: start.join(Span::new(start.start, self.prev_end())),
        })
    }

    fn expr(&mut self) -> PResult<LinExpr> {
        self.enter()?;
        let mut acc = self.term()?;
        loop {
            let sign = match self.peek() {
                Tok::Plus => Rat::one(),
                Tok::Minus => -Rat::one(),
                _ => break,
            };
            self.bump();
            let t = self.term()?;
            acc = self.sized(acc.add(&t, &sign))?;
        }
        self.depth -= 1;
        Ok(acc)
    }

    /// Bounds the size of folded numbers: each literal is limited (4,096 bits),
    /// but products and sums of literals multiply sizes, and exact arithmetic on numbers
    /// of millions of digits would hang the tool (found by fuzzing).
    fn sized(&self, e: LinExpr) -> PResult<LinExpr> {
        let big =
            |r: &Rat| r.numer().bits() > MAX_NUMBER_BITS || r.denom().bits() > MAX_NUMBER_BITS;
        if big(&e.constant) || e.terms.values().any(big) {
            return Err(ParseError {
                kind: ParseErrorKind::Number(format!(
                    "a number in this expression needs more than {MAX_NUMBER_BITS} bits"
                )),
                span: self.toks[self.pos.saturating_sub(1)].1,
            });
        }
        Ok(e)
    }

    fn term(&mut self) -> PResult<LinExpr> {
        let mut acc = self.factor()?;
        loop {
            let op = self.peek().clone();
            if !matches!(op, Tok::Star | Tok::Slash) {
                break;
            }
            let op_span = self.bump().1;
            let rhs = self.factor()?;
            let nonlinear = |what: &str| ParseError {
                kind: ParseErrorKind::Nonlinear(what.to_string()),
                span: op_span,
            };
            acc = match op {
                Tok::Star if acc.is_constant() => rhs.scale(&acc.constant),
                Tok::Star if rhs.is_constant() => acc.scale(&rhs.constant),
                Tok::Star => return Err(nonlinear("product of two variable terms")),
                _ if !rhs.is_constant() => return Err(nonlinear("division by a variable term")),
                _ if rhs.constant.is_zero() => {
                    return Err(ParseError {
                        kind: ParseErrorKind::Number("division by zero".to_string()),
                        span: op_span,
                    })
                }
                _ => acc.scale(&(Rat::one() / &rhs.constant)),
            };
            acc = self.sized(acc)?;
        }
        Ok(acc)
    }

    fn factor(&mut self) -> PResult<LinExpr> {
        match self.peek().clone() {
            Tok::Minus => {
                self.bump();
                self.enter()?;
                let f = self.factor();
                self.depth -= 1;
                Ok(f?.scale(&-Rat::one()))
            }
            Tok::Plus => {
                self.bump();
                self.enter()?;
                let f = self.factor();
                self.depth -= 1;
                f
            }
            Tok::Num(n) => {
                let at = self.pos;
                let span = self.bump().1;
                if let Some(v) = self.numbers.get(&at) {
                    return Ok(LinExpr::constant(v.clone()));
                }
                let v = parse_rational(&n).map_err(|e| ParseError {
                    kind: ParseErrorKind::Number(e.to_string()),
                    span,
                })?;
                self.numbers.insert(at, v.clone());
                Ok(LinExpr::constant(v))
            }
            Tok::Ident(w) if !is_keyword(&w) => {
                self.bump();
                Ok(LinExpr::var(&w))
            }
            Tok::LParen => {
                self.bump();
                let e = self.expr()?;
                self.expect(Tok::RParen, "`)`")?;
                Ok(e)
            }
            _ => self.err("a number, a variable or `(`"),
        }
    }
}
