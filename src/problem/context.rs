//! The validation context: located errors, and reading numbers, vectors, matrices, names
//! and formulas out of the raw TOML values.

use std::collections::BTreeMap;
use std::ops::Range;

use nalgebra::DMatrix;
use num_traits::Zero;
use toml::Spanned;

use super::raw::{RawNum, SMat, SNames, SNum, SVec};
use super::{ProblemError, ProblemErrorKind, ProblemWarning};
use crate::diag::{Location, Span};
use crate::rational::{parse_rational, Rat};
use crate::stl::{self, Formula, ParseWarningKind};

/// The file being validated: its name and text, for located errors, and the warnings
/// found on the way.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) text: &'a str,
    pub(super) warnings: std::cell::RefCell<Vec<ProblemWarning>>,
}

pub(super) type PResult<T> = Result<T, ProblemError>;

impl Ctx<'_> {
    pub(super) fn err(
        &self,
        kind: ProblemErrorKind,
        span: Range<usize>,
        help: Option<String>,
    ) -> ProblemError {
        let at = if span.is_empty() && span.start == 0 {
            Location::file_only(self.file)
        } else {
            Location::of(self.file, self.text, Span::new(span.start, span.end))
        };
        ProblemError { kind, at, help }
    }

    pub(super) fn num(&self, n: &SNum) -> PResult<Rat> {
        let span = n.span();
        let parsed = match n.get_ref() {
            RawNum::Int(i) => Ok(Rat::from_integer((*i).into())),
            // A TOML float is read as the decimal it was written as: its source text.
            RawNum::Float(_) => {
                let src = self.text.get(span.clone()).unwrap_or("").trim();
                parse_rational(src)
            }
            RawNum::Str(s) => parse_rational(s),
        };
        parsed.map_err(|e| {
            self.err(
                ProblemErrorKind::Number(e.to_string()),
                span,
                Some("write exact numbers as integers, decimals (\"0.125\", \"1.6e-7\") or fractions (\"1/8\")".into()),
            )
        })
    }

    /// A number of the fallback table (a plain TOML value). A float is read as the
    /// shortest decimal that denotes it — the decimal it was written as, unless it was
    /// written with more than 17 significant digits (write a string to be exact then).
    pub(super) fn fallback_num(&self, v: &toml::Value, span: Range<usize>) -> PResult<Rat> {
        let parsed = match v {
            toml::Value::Integer(i) => Ok(Rat::from_integer((*i).into())),
            toml::Value::Float(f) => parse_rational(&format!("{f}")),
            toml::Value::String(s) => parse_rational(s),
            other => Err(crate::rational::RationalError::Malformed(other.to_string())),
        };
        parsed.map_err(|e| self.err(ProblemErrorKind::Number(e.to_string()), span, None))
    }

    pub(super) fn vector(&self, v: &SVec, len: usize, what: &str) -> PResult<Vec<Rat>> {
        if v.get_ref().len() != len {
            return Err(self.err(
                ProblemErrorKind::Shape(format!(
                    "{what} has {} entries, expected {len}",
                    v.get_ref().len()
                )),
                v.span(),
                None,
            ));
        }
        v.get_ref().iter().map(|n| self.num(n)).collect()
    }

    pub(super) fn matrix(
        &self,
        m: &SMat,
        rows: usize,
        cols: usize,
        what: &str,
    ) -> PResult<DMatrix<Rat>> {
        if m.get_ref().len() != rows {
            return Err(self.err(
                ProblemErrorKind::Shape(format!(
                    "{what} has {} rows, expected {rows} (one per state variable)",
                    m.get_ref().len()
                )),
                m.span(),
                None,
            ));
        }
        let mut out = DMatrix::from_element(rows, cols, Rat::zero());
        for (i, row) in m.get_ref().iter().enumerate() {
            let r = self.vector(row, cols, &format!("row {} of {what}", i + 1))?;
            for (j, v) in r.into_iter().enumerate() {
                out[(i, j)] = v;
            }
        }
        Ok(out)
    }

    pub(super) fn names(
        &self,
        n: &SNames,
        seen: &mut BTreeMap<String, Range<usize>>,
    ) -> PResult<Vec<String>> {
        let mut out = Vec::new();
        for s in n.get_ref() {
            let name = s.get_ref();
            let ok = name
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
            if !ok || stl::is_reserved(name) {
                return Err(self.err(
                    ProblemErrorKind::Name(format!("`{name}` cannot be a variable name")),
                    s.span(),
                    Some("names are identifiers (letters, digits, `_`) other than the STL keywords and operators F, G, U, R".into()),
                ));
            }
            if seen.contains_key(name) {
                return Err(self.err(
                    ProblemErrorKind::Name(format!("the name `{name}` is used twice")),
                    s.span(),
                    Some("state, leader input and follower input names must all differ".into()),
                ));
            }
            seen.insert(name.clone(), s.span());
            out.push(name.clone());
        }
        Ok(out)
    }

    /// Where a formula's text starts inside the file (for spans into the formula).
    fn formula_base(&self, s: &Spanned<String>) -> Option<usize> {
        let span = s.span();
        let raw = self.text.get(span.clone())?;
        for delim in ["\"\"\"", "'''", "\"", "'"] {
            if raw.len() >= 2 * delim.len() && raw.starts_with(delim) && raw.ends_with(delim) {
                let inner = &raw[delim.len()..raw.len() - delim.len()];
                if inner == s.get_ref() {
                    return Some(span.start + delim.len());
                }
            }
        }
        None
    }

    /// The span in the file of `span`, a span into the formula text `s` (the whole
    /// string's span when the text is not found as written, e.g. with escapes).
    fn in_file(&self, s: &Spanned<String>, span: Span) -> Range<usize> {
        match self.formula_base(s) {
            Some(base) => {
                let sp = span.shift(base);
                sp.start..sp.end
            }
            None => s.span(),
        }
    }

    pub(super) fn formula_err(
        &self,
        s: &Spanned<String>,
        kind: ProblemErrorKind,
        span: Span,
        help: Option<String>,
    ) -> ProblemError {
        self.err(kind, self.in_file(s, span), help)
    }

    /// The formula written as `s`; `declared` says which names the problem declares (an
    /// operator of other tools is named as such only when it is not one of them). Its
    /// warnings, located in the file, join [`Ctx::warnings`].
    pub(super) fn parse_formula(
        &self,
        s: &Spanned<String>,
        declared: &dyn Fn(&str) -> bool,
    ) -> PResult<Formula> {
        let parsed = stl::parse_with(s.get_ref(), declared).map_err(|e| {
            self.formula_err(s, ProblemErrorKind::Parse(e.kind.to_string()), e.span, None)
        })?;
        for w in parsed.warnings {
            let at = self.in_file(s, w.span);
            let mut warning = formula_warning(&w.kind, Location::file_only(self.file));
            if !(at.is_empty() && at.start == 0) {
                warning.at = Location::of(self.file, self.text, Span::new(at.start, at.end));
            }
            self.warnings.borrow_mut().push(warning);
        }
        Ok(parsed.formula)
    }
}

/// The warning about a formula's text, at `at`.
pub(super) fn formula_warning(kind: &ParseWarningKind, at: Location) -> ProblemWarning {
    let help = match kind {
        ParseWarningKind::Grouping { read_as, .. } => format!(
            "read as `{read_as}` (`&` and `|` bind tighter than `U` and `R`); write parentheses to say which grouping is meant"
        ),
    };
    ProblemWarning {
        message: kind.to_string(),
        at,
        help: Some(help),
    }
}
