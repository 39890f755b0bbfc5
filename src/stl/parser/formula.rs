//! The formula grammar: the logical and temporal operators by precedence, their time
//! intervals, and the primaries (parentheses, `true`/`false`, regions, atoms).

use super::lexer::{describe, Tok};
use super::{
    foreign_operator, is_keyword, PResult, ParseError, ParseErrorKind, ParseWarning,
    ParseWarningKind, Parser,
};
use crate::rational::parse_rational;
use crate::stl::ast::{Formula, Interval, Kind};
use crate::stl::grouped::{atom_count, print_grouped, shorten};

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

impl Parser<'_> {
    pub(super) fn formula(&mut self) -> PResult<Formula> {
        self.enter()?;
        let r = self.iff();
        self.depth -= 1;
        let f = r?;
        // after a whole formula only an operator of ours, `)` or the end may follow: a
        // binary operator of other tools (`a S[0,2] b`) is named as such
        if let Tok::Ident(w) = self.peek() {
            if let Some((message, true)) = foreign_operator(w) {
                if !(self.declared)(w) {
                    return Err(ParseError {
                        kind: ParseErrorKind::NotAnOperator(message),
                        span: self.span(),
                    });
                }
            }
        }
        Ok(f)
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
            let bare = [(&l, "left"), (&r, "right")].map(|(g, side)| {
                let op = match g.kind {
                    Kind::And(..) => "&",
                    Kind::Or(..) => "|",
                    _ => return None,
                };
                (!self.parenthesized.contains(&g.span)).then_some((op, side, g.span))
            });
            let kind = match op {
                Binary::Until => Kind::Until(iv, Box::new(l), Box::new(r)),
                Binary::Release => Kind::Release(iv, Box::new(l), Box::new(r)),
            };
            let f = Formula { kind, span };
            for (op, side, at) in bare.into_iter().flatten() {
                self.warn_grouping(&f, op, side, at);
            }
            return Ok(f);
        }
        Ok(l)
    }

    /// Warns that the `op` chain at `at`, the `side` operand of the `U`/`R` formula `f`,
    /// is grouped there by precedence alone.
    fn warn_grouping(&mut self, f: &Formula, op: &str, side: &str, at: crate::diag::Span) {
        let (name, iv) = match &f.kind {
            Kind::Until(iv, ..) => ("U", iv),
            Kind::Release(iv, ..) => ("R", iv),
            _ => return,
        };
        let read_as = shorten(&print_grouped(f, self.text), atom_count(f), 200);
        self.warnings.push(ParseWarning {
            kind: ParseWarningKind::Grouping {
                op: op.to_string(),
                temporal: format!("{name}[{},{}]", iv.a, iv.b),
                side: side.to_string(),
                read_as,
            },
            span: at,
        });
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
                let warned = self.warnings.len();
                self.bump();
                let as_formula = self.formula().and_then(|f| {
                    let close = self.expect(Tok::RParen, "`)`")?;
                    Ok((f, close))
                });
                match as_formula {
                    Ok((mut f, close)) if !self.continues_term() => {
                        f.span = start.join(close);
                        self.parenthesized.insert(f.span);
                        Ok(f)
                    }
                    Ok(_) => {
                        self.pos = save;
                        self.depth = depth;
                        self.warnings.truncate(warned);
                        self.atom()
                    }
                    Err(e1) if matches!(e1.kind, ParseErrorKind::NotAnOperator(_)) => Err(e1),
                    Err(e1) => {
                        let reached = self.pos;
                        self.pos = save;
                        self.depth = depth;
                        self.warnings.truncate(warned);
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
            Tok::Ident(w) if self.foreign_unary(&w) => {
                let (message, _) = foreign_operator(&w).unwrap_or_default();
                Err(ParseError {
                    kind: ParseErrorKind::NotAnOperator(message),
                    span: start,
                })
            }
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

    /// Whether the name `w`, here, is a prefix operator of other tools (`X φ`, `H[0,3] φ`):
    /// one we do not declare, followed by what starts a formula (which a name never is).
    fn foreign_unary(&self, w: &str) -> bool {
        let starts_formula = match self.peek_at(1) {
            Tok::LParen | Tok::LBrack | Tok::Not | Tok::BoxOp | Tok::DiamondOp | Tok::Num(_) => {
                true
            }
            Tok::Ident(next) => !matches!(
                next.as_str(),
                "and"
                    | "or"
                    | "implies"
                    | "iff"
                    | "in"
                    | "xor"
                    | "until"
                    | "release"
                    | "since"
                    | "unless"
                    | "U"
                    | "R"
                    | "S"
                    | "W"
            ),
            _ => false,
        };
        starts_formula && matches!(foreign_operator(w), Some((_, false))) && !(self.declared)(w)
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
