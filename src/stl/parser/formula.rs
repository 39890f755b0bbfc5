//! The formula grammar: the logical and temporal operators by precedence, their time
//! intervals, and the primaries (parentheses, `true`/`false`, regions, atoms).

use super::lexer::{describe, Tok};
use super::{is_keyword, PResult, ParseError, ParseErrorKind, Parser};
use crate::rational::parse_rational;
use crate::stl::ast::{Formula, Interval, Kind};

/// Largest time bound accepted in an interval.
const MAX_TIME: usize = 1_000_000;

enum Unary {
    Not,
    Ev,
    Alw,
}

enum Binary {
    Until,
    Release,
}

impl Parser {
    pub(super) fn formula(&mut self) -> PResult<Formula> {
        self.enter()?;
        let r = self.iff();
        self.depth -= 1;
        r
    }

    fn iff(&mut self) -> PResult<Formula> {
        let mut l = self.implies()?;
        while matches!(self.peek(), Tok::Iff) || self.is_kw(&["iff"]) {
            self.bump();
            let r = self.implies()?;
            l = bin(Kind::Iff, l, r);
        }
        Ok(l)
    }

    fn implies(&mut self) -> PResult<Formula> {
        let l = self.until()?;
        if matches!(self.peek(), Tok::Implies) || self.is_kw(&["implies"]) {
            self.bump();
            self.enter()?;
            let r = self.implies();
            self.depth -= 1;
            return Ok(bin(Kind::Implies, l, r?));
        }
        Ok(l)
    }

    fn binary_temporal(&self) -> Option<Binary> {
        match self.peek() {
            Tok::Ident(w) if matches!(self.peek_at(1), Tok::LBrack) => match w.as_str() {
                "U" | "until" => Some(Binary::Until),
                "R" | "release" => Some(Binary::Release),
                _ => None,
            },
            _ => None,
        }
    }

    fn until(&mut self) -> PResult<Formula> {
        let l = self.or()?;
        if let Some(op) = self.binary_temporal() {
            self.bump();
            let iv = self.interval()?;
            self.enter()?;
            let r = self.until();
            self.depth -= 1;
            let r = r?;
            let span = l.span.join(r.span);
            let kind = match op {
                Binary::Until => Kind::Until(iv, Box::new(l), Box::new(r)),
                Binary::Release => Kind::Release(iv, Box::new(l), Box::new(r)),
            };
            return Ok(Formula { kind, span });
        }
        Ok(l)
    }

    fn or(&mut self) -> PResult<Formula> {
        let mut l = self.and()?;
        while matches!(self.peek(), Tok::Or) || self.is_kw(&["or"]) {
            self.bump();
            let r = self.and()?;
            l = bin(Kind::Or, l, r);
        }
        Ok(l)
    }

    fn and(&mut self) -> PResult<Formula> {
        let mut l = self.unary()?;
        while matches!(self.peek(), Tok::And) || self.is_kw(&["and"]) {
            self.bump();
            let r = self.unary()?;
            l = bin(Kind::And, l, r);
        }
        Ok(l)
    }

    fn unary_op(&self) -> Option<Unary> {
        match self.peek() {
            Tok::Not => Some(Unary::Not),
            Tok::BoxOp => Some(Unary::Alw),
            Tok::DiamondOp => Some(Unary::Ev),
            Tok::Ident(w) => match w.as_str() {
                "not" => Some(Unary::Not),
                "F" | "eventually" | "ev_" | "ev" if matches!(self.peek_at(1), Tok::LBrack) => {
                    Some(Unary::Ev)
                }
                "G" | "always" | "alw_" | "alw" if matches!(self.peek_at(1), Tok::LBrack) => {
                    Some(Unary::Alw)
                }
                "F" | "G" | "eventually" | "always" | "ev_" | "alw_"
                    if !matches!(
                        self.peek_at(1),
                        Tok::Plus
                            | Tok::Minus
                            | Tok::Star
                            | Tok::Slash
                            | Tok::Ge
                            | Tok::Gt
                            | Tok::Le
                            | Tok::Lt
                    ) && !matches!(self.peek_at(1), Tok::Ident(w) if w == "in") =>
                {
                    // An unbounded temporal operator: report it at the operator.
                    Some(Unary::Ev)
                }
                _ => None,
            },
            _ => None,
        }
    }

    fn unary(&mut self) -> PResult<Formula> {
        let Some(op) = self.unary_op() else {
            return self.primary();
        };
        let (tok, start) = self.bump();
        let iv = match op {
            Unary::Not => None,
            _ => {
                if !matches!(self.peek(), Tok::LBrack) {
                    return Err(ParseError {
                        kind: ParseErrorKind::Unexpected {
                            expected: format!(
                                "`[a,b]` after {}: temporal operators need a bounded interval",
                                describe(&tok)
                            ),
                            found: describe(self.peek()),
                        },
                        span: self.span(),
                    });
                }
                Some(self.interval()?)
            }
        };
        self.enter()?;
        let body = self.unary();
        self.depth -= 1;
        let body = body?;
        let span = start.join(body.span);
        let kind = match (op, iv) {
            (Unary::Not, _) => Kind::Not(Box::new(body)),
            (Unary::Ev, Some(iv)) => Kind::Eventually(iv, Box::new(body)),
            (Unary::Alw, Some(iv)) => Kind::Always(iv, Box::new(body)),
            _ => unreachable!("temporal operators always carry an interval"),
        };
        Ok(Formula { kind, span })
    }

    /// `[a,b]` or `[a:b]` with naturals `a ≤ b`.
    fn interval(&mut self) -> PResult<Interval> {
        let open = self.expect(Tok::LBrack, "`[`")?;
        let a = self.natural()?;
        if matches!(self.peek(), Tok::Comma | Tok::Colon) {
            self.bump();
        } else {
            return self.err("`,` between the interval's bounds");
        }
        let b = self.natural()?;
        let close = self.expect(Tok::RBrack, "`]` closing the interval")?;
        if a > b {
            return Err(ParseError {
                kind: ParseErrorKind::Interval(format!("lower bound {a} exceeds upper bound {b}")),
                span: open.join(close),
            });
        }
        Ok(Interval { a, b })
    }

    fn natural(&mut self) -> PResult<usize> {
        match self.peek().clone() {
            Tok::Num(n) => {
                let span = self.bump().1;
                let bad = |msg: String| ParseError {
                    kind: ParseErrorKind::Interval(msg),
                    span,
                };
                let v = parse_rational(&n).map_err(|e| bad(e.to_string()))?;
                if !v.is_integer() {
                    return Err(bad(format!(
                        "time bound `{n}` is not a whole number of steps"
                    )));
                }
                let v: usize = v
                    .to_integer()
                    .try_into()
                    .ok()
                    .filter(|v| *v <= MAX_TIME)
                    .ok_or_else(|| bad(format!("time bound `{n}` exceeds {MAX_TIME}")))?;
                Ok(v)
            }
            Tok::Minus => Err(ParseError {
                kind: ParseErrorKind::Interval("time bounds must be non-negative".to_string()),
                span: self.span(),
            }),
            _ => self.err("a time bound (a natural number)"),
        }
    }

    fn primary(&mut self) -> PResult<Formula> {
        let start = self.span();
        match self.peek().clone() {
            Tok::LParen => {
                // Either a parenthesized formula or the start of an arithmetic term.
                let save = self.pos;
                let depth = self.depth;
                self.bump();
                let as_formula = self.formula().and_then(|f| {
                    let close = self.expect(Tok::RParen, "`)`")?;
                    Ok((f, close))
                });
                match as_formula {
                    Ok((mut f, close)) if !self.continues_term() => {
                        f.span = start.join(close);
                        Ok(f)
                    }
                    Ok(_) => {
                        self.pos = save;
                        self.depth = depth;
                        self.atom()
                    }
                    Err(e1) => {
                        let reached = self.pos;
                        self.pos = save;
                        self.depth = depth;
                        match self.atom() {
                            Ok(a) => Ok(a),
                            Err(e2) => {
                                // Report whichever reading got further into the text.
                                if reached >= self.pos {
                                    Err(e1)
                                } else {
                                    Err(e2)
                                }
                            }
                        }
                    }
                }
            }
            Tok::Ident(w) if w == "true" => {
                self.bump();
                Ok(Formula {
                    kind: Kind::True,
                    span: start,
                })
            }
            Tok::Ident(w) if w == "false" => {
                self.bump();
                Ok(Formula {
                    kind: Kind::False,
                    span: start,
                })
            }
            Tok::Ident(w) if is_keyword(&w) => self.err("a formula"),
            Tok::Ident(w) if matches!(self.peek_at(1), Tok::Ident(k) if k == "in") => {
                self.bump();
                self.bump();
                self.in_interval(w, start)
            }
            Tok::Ident(w) if !self.ident_continues_term() => {
                self.bump();
                Ok(Formula {
                    kind: Kind::Region(w),
                    span: start,
                })
            }
            Tok::Ident(_) | Tok::Num(_) | Tok::Minus | Tok::Plus => self.atom(),
            _ => self.err("a formula"),
        }
    }

    /// After a `)`, does an arithmetic term or comparison go on?
    fn continues_term(&self) -> bool {
        matches!(
            self.peek(),
            Tok::Plus | Tok::Minus | Tok::Star | Tok::Slash | Tok::Ge | Tok::Gt | Tok::Le | Tok::Lt
        )
    }

    fn ident_continues_term(&self) -> bool {
        matches!(
            self.peek_at(1),
            Tok::Plus | Tok::Minus | Tok::Star | Tok::Slash | Tok::Ge | Tok::Gt | Tok::Le | Tok::Lt
        )
    }
}

fn bin(make: fn(Box<Formula>, Box<Formula>) -> Kind, l: Formula, r: Formula) -> Formula {
    let span = l.span.join(r.span);
    Formula {
        kind: make(Box::new(l), Box::new(r)),
        span,
    }
}
