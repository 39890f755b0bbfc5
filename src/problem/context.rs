//! The validation context: located errors, and reading numbers, vectors, matrices, names
//! and formulas out of the raw TOML values.

use std::collections::BTreeMap;
use std::ops::Range;

use nalgebra::DMatrix;
use num_traits::Zero;
use toml::Spanned;

use super::raw::{RawNum, SMat, SNames, SNum, SVec};
use super::{ProblemError, ProblemErrorKind};
use crate::diag::{Location, Span};
use crate::rational::{parse_rational, Rat};
use crate::stl::{self, Formula};

/// The file being validated: its name and text, for located errors.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) text: &'a str,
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

    pub(super) fn formula_err(
        &self,
        s: &Spanned<String>,
        kind: ProblemErrorKind,
        span: Span,
        help: Option<String>,
    ) -> ProblemError {
        match self.formula_base(s) {
            Some(base) => {
                let sp = span.shift(base);
                self.err(kind, sp.start..sp.end, help)
            }
            None => self.err(kind, s.span(), help),
        }
    }

    pub(super) fn parse_formula(&self, s: &Spanned<String>) -> PResult<Formula> {
        stl::parse(s.get_ref()).map_err(|e| {
            self.formula_err(s, ProblemErrorKind::Parse(e.kind.to_string()), e.span, None)
        })
    }
}
