//! The STL text syntax (docs/DESIGN.md §4): a tokenizer and a recursive-descent parser with
//! one point of backtracking (a `(` may open a formula or an arithmetic term).
//!
//! Precedence, tightest first: unary (`!`, `F`, `G`) > `&` > `|` > `U`/`R` > `->` > `<->`.
//! `&`, `|`, `<->` associate to the left; `U`, `R`, `->` to the right.
//! Aliases: `always`/`alw_`/`[]_` for `G`, `eventually`/`ev_`/`<>_` for `F`, `until`,
//! `release`, `and`/`&&`, `or`/`||`, `not`/`~`, `implies`/`=>`, `iff`; intervals may be
//! written `[a,b]` or `[a:b]`.

use num_traits::{One, Zero};
use thiserror::Error;

use super::ast::{Cmp, Formula, Interval, Kind, LinExpr};
use crate::diag::Span;
use crate::rational::{parse_rational, Rat};

/// What went wrong while parsing a formula.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParseErrorKind {
    /// A character that starts no token.
    #[error("unexpected character `{0}`")]
    BadChar(char),
    /// A token other than the ones the grammar allows here.
    #[error("expected {expected}, found {found}")]
    Unexpected {
        /// What the grammar allows here.
        expected: String,
        /// What the text has.
        found: String,
    },
    /// Text after a complete formula.
    #[error("unexpected {0} after the end of the formula")]
    Trailing(String),
    /// A number token that is not a number.
    #[error("{0}")]
    Number(String),
    /// A temporal operator's bounds are not naturals with `a ≤ b`.
    #[error("invalid time interval: {0}")]
    Interval(String),
    /// A product of two variables, division by a variable, and the like.
    #[error("not linear: {0}")]
    Nonlinear(String),
    /// Nesting deeper than the parser's limit.
    #[error("formula nested too deeply (more than {0} levels)")]
    TooDeep(usize),
}

/// A parse error with the span (into the formula text) it is about.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{kind}")]
pub struct ParseError {
    /// What went wrong.
    pub kind: ParseErrorKind,
    /// Where, in the formula text.
    pub span: Span,
}

/// Nesting limit (parentheses and operators); keeps the recursion bounded.
const MAX_DEPTH: usize = 256;
/// Largest time bound accepted in an interval.
const MAX_TIME: usize = 1_000_000;
/// Largest numerator or denominator of a folded number, in bits (twice a literal's
/// [`crate::rational::MAX_BITS`]).
const MAX_NUMBER_BITS: u64 = 8192;

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(String),
    Ident(String),
    LParen,
    RParen,
    LBrack,
    RBrack,
    Comma,
    Colon,
    Plus,
    Minus,
    Star,
    Slash,
    Ge,
    Gt,
    Le,
    Lt,
    Not,
    And,
    Or,
    Implies,
    Iff,
    BoxOp,
    DiamondOp,
    Eof,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(n) => format!("number `{n}`"),
        Tok::Ident(i) => format!("`{i}`"),
        Tok::Eof => "end of formula".to_string(),
        other => format!("`{}`", symbol(other)),
    }
}

fn symbol(t: &Tok) -> &'static str {
    match t {
        Tok::LParen => "(",
        Tok::RParen => ")",
        Tok::LBrack => "[",
        Tok::RBrack => "]",
        Tok::Comma => ",",
        Tok::Colon => ":",
        Tok::Plus => "+",
        Tok::Minus => "-",
        Tok::Star => "*",
        Tok::Slash => "/",
        Tok::Ge => ">=",
        Tok::Gt => ">",
        Tok::Le => "<=",
        Tok::Lt => "<",
        Tok::Not => "!",
        Tok::And => "&",
        Tok::Or => "|",
        Tok::Implies => "->",
        Tok::Iff => "<->",
        Tok::BoxOp => "[]_",
        Tok::DiamondOp => "<>_",
        _ => "?",
    }
}

fn tokenize(text: &str) -> Result<Vec<(Tok, Span)>, ParseError> {
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let rest = &text[i..];
        let two = |s: &str| rest.starts_with(s);
        let (tok, len) = if two("<->") {
            (Tok::Iff, 3)
        } else if two("<>_") {
            (Tok::DiamondOp, 3)
        } else if two("<>") {
            (Tok::DiamondOp, 2)
        } else if two("[]_") {
            (Tok::BoxOp, 3)
        } else if two("[]") {
            (Tok::BoxOp, 2)
        } else if two("->") || two("=>") {
            (Tok::Implies, 2)
        } else if two(">=") {
            (Tok::Ge, 2)
        } else if two("<=") {
            (Tok::Le, 2)
        } else if two("&&") {
            (Tok::And, 2)
        } else if two("||") {
            (Tok::Or, 2)
        } else if c.is_ascii_digit()
            || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let mut j = i;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit() || bytes[j] == b'.' || bytes[j] == b'_')
            {
                j += 1;
            }
            if j < bytes.len() && (bytes[j] == b'e' || bytes[j] == b'E') {
                let mut k = j + 1;
                if k < bytes.len() && (bytes[k] == b'+' || bytes[k] == b'-') {
                    k += 1;
                }
                if k < bytes.len() && bytes[k].is_ascii_digit() {
                    while k < bytes.len() && bytes[k].is_ascii_digit() {
                        k += 1;
                    }
                    j = k;
                }
            }
            (Tok::Num(text[i..j].to_string()), j - i)
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'_') {
                j += 1;
            }
            (Tok::Ident(text[i..j].to_string()), j - i)
        } else {
            let t = match c {
                b'(' => Tok::LParen,
                b')' => Tok::RParen,
                b'[' => Tok::LBrack,
                b']' => Tok::RBrack,
                b',' => Tok::Comma,
                b':' => Tok::Colon,
                b'+' => Tok::Plus,
                b'-' => Tok::Minus,
                b'*' => Tok::Star,
                b'/' => Tok::Slash,
                b'>' => Tok::Gt,
                b'<' => Tok::Lt,
                b'!' | b'~' => Tok::Not,
                b'&' => Tok::And,
                b'|' => Tok::Or,
                _ => {
                    let ch = rest.chars().next().unwrap_or('?');
                    return Err(ParseError {
                        kind: ParseErrorKind::BadChar(ch),
                        span: Span::new(i, i + ch.len_utf8()),
                    });
                }
            };
            (t, 1)
        };
        i += len;
        out.push((tok, Span::new(start, i)));
    }
    out.push((Tok::Eof, Span::new(text.len(), text.len())));
    Ok(out)
}

/// Parses a formula. Region names and variables are not checked here (see
/// [`super::resolve`]): an identifier standing alone is a region, one inside a
/// comparison is a variable.
pub fn parse(text: &str) -> Result<Formula, ParseError> {
    let toks = tokenize(text)?;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        numbers: std::collections::HashMap::new(),
    };
    let f = p.formula()?;
    match p.peek() {
        Tok::Eof => Ok(f),
        t => Err(ParseError {
            kind: ParseErrorKind::Trailing(describe(t)),
            span: p.span(),
        }),
    }
}

struct Parser {
    toks: Vec<(Tok, Span)>,
    pos: usize,
    depth: usize,
    /// Numbers already read, by token index: the one point of backtracking re-reads the
    /// inside of a `(` as arithmetic (found by fuzzing: nested parentheses around large
    /// literals took seconds).
    numbers: std::collections::HashMap<usize, Rat>,
}

type PResult<T> = Result<T, ParseError>;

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
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }
    fn peek_at(&self, k: usize) -> &Tok {
        &self.toks[(self.pos + k).min(self.toks.len() - 1)].0
    }
    fn span(&self) -> Span {
        self.toks[self.pos].1
    }
    fn prev_end(&self) -> usize {
        if self.pos == 0 {
            0
        } else {
            self.toks[self.pos - 1].1.end
        }
    }
    fn bump(&mut self) -> (Tok, Span) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn err<T>(&self, expected: &str) -> PResult<T> {
        Err(ParseError {
            kind: ParseErrorKind::Unexpected {
                expected: expected.to_string(),
                found: describe(self.peek()),
            },
            span: self.span(),
        })
    }
    fn expect(&mut self, t: Tok, expected: &str) -> PResult<Span> {
        if *self.peek() == t {
            Ok(self.bump().1)
        } else {
            self.err(expected)
        }
    }
    fn is_kw(&self, words: &[&str]) -> bool {
        matches!(self.peek(), Tok::Ident(w) if words.contains(&w.as_str()))
    }
    fn enter(&mut self) -> PResult<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ParseError {
                kind: ParseErrorKind::TooDeep(MAX_DEPTH),
                span: self.span(),
            });
        }
        Ok(())
    }

    fn formula(&mut self) -> PResult<Formula> {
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

    fn in_interval(&mut self, var: String, start: Span) -> PResult<Formula> {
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

    fn atom(&mut self) -> PResult<Formula> {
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

/// Whether `name` cannot name a variable or region: a keyword, or an operator name
/// (`F`, `G`, `U`, `R` and the aliases) that would make formulas ambiguous.
pub fn is_reserved(name: &str) -> bool {
    is_keyword(name) || matches!(name, "F" | "G" | "U" | "R" | "alw_" | "ev_" | "alw" | "ev")
}

fn is_keyword(w: &str) -> bool {
    matches!(
        w,
        "true"
            | "false"
            | "and"
            | "or"
            | "not"
            | "implies"
            | "iff"
            | "in"
            | "until"
            | "release"
            | "always"
            | "eventually"
    )
}

fn bin(make: fn(Box<Formula>, Box<Formula>) -> Kind, l: Formula, r: Formula) -> Formula {
    let span = l.span.join(r.span);
    Formula {
        kind: make(Box::new(l), Box::new(r)),
        span,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::{int, rat};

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
}
