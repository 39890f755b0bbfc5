//! The STL text syntax (docs/DESIGN.md §4): a tokenizer and a recursive-descent parser with
//! one point of backtracking (a `(` may open a formula or an arithmetic term).
//!
//! Precedence, tightest first: unary (`!`, `F`, `G`) > `&` > `|` > `U`/`R` > `->` > `<->`.
//! `&`, `|`, `<->` associate to the left; `U`, `R`, `->` to the right. An `&`/`|` chain
//! standing as an operand of `U`/`R` without parentheses of its own is a warning
//! ([`ParseWarningKind::Grouping`]); an operator of other tools that the grammar lacks
//! (`X`, `H`, `S`, …) an error that names it ([`ParseErrorKind::NotAnOperator`]).
//! Aliases: `always`/`alw_`/`[]_` for `G`, `eventually`/`ev_`/`<>_` for `F`, `until`,
//! `release`, `and`/`&&`, `or`/`||`, `not`/`~`, `implies`/`=>`, `iff`; intervals may be
//! written `[a,b]` or `[a:b]`.

use thiserror::Error;

use super::ast::Formula;
use crate::diag::Span;
use crate::rational::Rat;

mod atoms;
mod formula;
mod lexer;

use lexer::{describe, tokenize, Tok};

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
    /// An operator of other STL tools that stackstl's STL does not have (`X`, `S`, …),
    /// written where an operator goes, with what to write instead.
    #[error("{0}")]
    NotAnOperator(String),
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

/// A formula that parses, but whose text may not say what its writer meant.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParseWarningKind {
    /// An `&`/`|` chain written, without parentheses, as an operand of `U`/`R`: it binds
    /// tighter, so `a U[0,2] b & c` is `a U[0,2] (b & c)` (docs/DESIGN.md §4).
    #[error("`{op}` and `{temporal}` mixed without parentheses: the `{op}` is grouped inside the {side} operand of `{temporal}`")]
    Grouping {
        /// `&` or `|`.
        op: String,
        /// The temporal operator with its interval, `U[0,2]`.
        temporal: String,
        /// `left` or `right`.
        side: String,
        /// The `U`/`R` sub-formula grouped ([`super::print_grouped`], maybe shortened).
        read_as: String,
    },
}

/// A warning with the span (into the formula text) it is about: the operand whose
/// grouping no parentheses decide.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{kind}")]
pub struct ParseWarning {
    /// What may be meant otherwise.
    pub kind: ParseWarningKind,
    /// Where, in the formula text.
    pub span: Span,
}

/// A parsed formula and the warnings about its text.
#[derive(Debug, Clone)]
pub struct Parsed {
    /// The formula.
    pub formula: Formula,
    /// Groupings the text leaves to the precedence rules, in text order of discovery.
    pub warnings: Vec<ParseWarning>,
}

/// Parses a formula. Region names and variables are not checked here (see
/// [`super::resolve`]): an identifier standing alone is a region, one inside a
/// comparison is a variable.
pub fn parse(text: &str) -> Result<Formula, ParseError> {
    parse_with(text, &|_| false).map(|p| p.formula)
}

/// Parses a formula, with the warnings about its text ([`ParseWarningKind`]).
/// `declared` says which names the problem declares (state variables, regions): an
/// operator of other tools (`X`, `H`, `S`, …) is reported as such only when it is not
/// one of them.
pub fn parse_with(text: &str, declared: &dyn Fn(&str) -> bool) -> Result<Parsed, ParseError> {
    let toks = tokenize(text)?;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        numbers: std::collections::HashMap::new(),
        text,
        declared,
        parenthesized: std::collections::HashSet::new(),
        warnings: Vec::new(),
    };
    let f = p.formula()?;
    match p.peek() {
        Tok::Eof => Ok(Parsed {
            formula: f,
            warnings: p.warnings,
        }),
        t => Err(ParseError {
            kind: ParseErrorKind::Trailing(describe(t)),
            span: p.span(),
        }),
    }
}

struct Parser<'a> {
    toks: Vec<(Tok, Span)>,
    pos: usize,
    depth: usize,
    /// Numbers already read, by token index: the one point of backtracking re-reads the
    /// inside of a `(` as arithmetic (found by fuzzing: nested parentheses around large
    /// literals took seconds).
    numbers: std::collections::HashMap<usize, Rat>,
    /// The formula text (for the grouped text of a warning).
    text: &'a str,
    /// Whether the problem declares a name.
    declared: &'a dyn Fn(&str) -> bool,
    /// The spans of the formulas written in parentheses (a parenthesized formula's span
    /// includes them).
    parenthesized: std::collections::HashSet<Span>,
    warnings: Vec<ParseWarning>,
}

type PResult<T> = Result<T, ParseError>;

impl Parser<'_> {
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
}

/// What to say about an operator of other STL tools (RTAMT, Breach, MTL texts) that
/// stackstl's STL does not have: `(message, binary)`.
fn foreign_operator(name: &str) -> Option<(String, bool)> {
    let past = |what: &str, instead: &str| {
        format!(
            "`{name}` ({what}) is a past-time operator, not an operator of stackstl's STL: its specs are read at t = 0 and look ahead only; {instead}"
        )
    };
    Some(match name {
        "X" | "next" => (
            format!("`{name}` (next) is not an operator of stackstl's STL; write `F[1,1] φ` (or `G[1,1] φ`, the same at one step) for φ at the next step"),
            false,
        ),
        "O" | "once" => (past("once", "for φ at some step of [a, b] write `F[a,b] φ`"), false),
        "H" | "historically" => (
            past("historically", "for φ at every step of [a, b] write `G[a,b] φ`"),
            false,
        ),
        "P" | "Y" | "prev" | "previous" => (
            past("previous", "for φ one step later write `F[1,1] φ`"),
            false,
        ),
        "S" | "since" => (
            past("since", "write the property forward in time with `U[a,b]`"),
            true,
        ),
        "W" | "unless" => (
            format!("`{name}` (weak until) is not an operator of stackstl's STL; write `(φ U[a,b] ψ) | G[0,b] φ`"),
            true,
        ),
        "xor" => (
            format!("`{name}` is not an operator of stackstl's STL; write `!(φ <-> ψ)`"),
            true,
        ),
        _ => return None,
    })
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

#[cfg(test)]
mod tests;
