//! The located surface syntax of STL formulas, exactly as written (but with every
//! comparison normalized to `expr ≥ 0` / `expr > 0`).

use std::collections::BTreeMap;

use num_traits::{One, Zero};

use crate::diag::Span;
use crate::rational::Rat;

/// A bounded time window `[a, b]`, `a ≤ b`, in steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Interval {
    /// Lower end (inclusive).
    pub a: usize,
    /// Upper end (inclusive).
    pub b: usize,
}

/// A comparison operator as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    /// `>=`
    Ge,
    /// `>`
    Gt,
    /// `<=`
    Le,
    /// `<`
    Lt,
}

/// An affine expression over named variables, `Σ cᵢ·xᵢ + k`, with no zero coefficients.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LinExpr {
    /// Coefficient per variable name (never zero).
    pub terms: BTreeMap<String, Rat>,
    /// The constant part.
    pub constant: Rat,
}

impl LinExpr {
    /// The constant `k`.
    pub fn constant(k: Rat) -> LinExpr {
        LinExpr {
            terms: BTreeMap::new(),
            constant: k,
        }
    }
    /// The variable `name` with coefficient 1.
    pub fn var(name: &str) -> LinExpr {
        let mut terms = BTreeMap::new();
        terms.insert(name.to_string(), Rat::one());
        LinExpr {
            terms,
            constant: Rat::zero(),
        }
    }
    /// `self + sign·other`.
    pub fn add(mut self, other: &LinExpr, sign: &Rat) -> LinExpr {
        for (v, c) in &other.terms {
            let e = self.terms.entry(v.clone()).or_insert_with(Rat::zero);
            *e += c * sign;
            if e.is_zero() {
                self.terms.remove(v);
            }
        }
        self.constant += &other.constant * sign;
        self
    }
    /// `k·self`.
    pub fn scale(mut self, k: &Rat) -> LinExpr {
        if k.is_zero() {
            return LinExpr::constant(Rat::zero());
        }
        for c in self.terms.values_mut() {
            *c *= k;
        }
        self.constant *= k;
        self
    }
    /// Whether the expression mentions no variable.
    pub fn is_constant(&self) -> bool {
        self.terms.is_empty()
    }
}

/// A formula with the span of the text it was parsed from.
///
/// Equality ignores spans: two formulas are equal when they say the same thing in the
/// same shape (this is what the parse → print → parse round trip promises).
#[derive(Debug, Clone)]
pub struct Formula {
    /// What the formula is.
    pub kind: Kind,
    /// Where it was written (byte offsets into the formula text).
    pub span: Span,
}

/// Dropped without recursion: a chain `a & b & …` parses left-nested, as deep as it is
/// long, and the drop glue would recurse once per level (a stack overflow at some
/// hundred thousand conjuncts). Sub-formulas with children of their own are moved to a
/// work list and emptied there, so no drop goes deeper than one level.
impl Drop for Formula {
    fn drop(&mut self) {
        let mut work = Vec::new();
        take_deep_children(&mut self.kind, &mut work);
        while let Some(mut f) = work.pop() {
            take_deep_children(&mut f.kind, &mut work);
        }
    }
}

/// Moves the sub-formulas of `k` that have children themselves into `out` (leaving
/// `true` in their place); leaves stay, they drop without recursion.
fn take_deep_children(k: &mut Kind, out: &mut Vec<Formula>) {
    let mut take = |b: &mut Box<Formula>| {
        if !b.is_leaf() {
            out.push(std::mem::replace(&mut **b, Formula::new(Kind::True)));
        }
    };
    match k {
        Kind::True | Kind::False | Kind::Atom { .. } | Kind::In { .. } | Kind::Region(_) => {}
        Kind::Not(f) | Kind::Eventually(_, f) | Kind::Always(_, f) => take(f),
        Kind::And(a, b)
        | Kind::Or(a, b)
        | Kind::Implies(a, b)
        | Kind::Iff(a, b)
        | Kind::Until(_, a, b)
        | Kind::Release(_, a, b) => {
            take(a);
            take(b);
        }
    }
}

impl PartialEq for Formula {
    fn eq(&self, other: &Formula) -> bool {
        self.kind == other.kind
    }
}

/// The shapes of a surface formula.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// `true`
    True,
    /// `false`
    False,
    /// `expr ≥ 0` (`strict = false`) or `expr > 0` (`strict = true`).
    Atom {
        /// The affine expression compared with zero.
        expr: LinExpr,
        /// Whether the comparison is strict.
        strict: bool,
    },
    /// `var in [lo, hi]`; a round bracket makes that end strict.
    In {
        /// The variable.
        var: String,
        /// Lower end.
        lo: Rat,
        /// Upper end.
        hi: Rat,
        /// `(` instead of `[`.
        lo_open: bool,
        /// `)` instead of `]`.
        hi_open: bool,
    },
    /// A named region of the problem file.
    Region(String),
    /// `!φ`
    Not(Box<Formula>),
    /// `φ & ψ`
    And(Box<Formula>, Box<Formula>),
    /// `φ | ψ`
    Or(Box<Formula>, Box<Formula>),
    /// `φ -> ψ`
    Implies(Box<Formula>, Box<Formula>),
    /// `φ <-> ψ`
    Iff(Box<Formula>, Box<Formula>),
    /// `F[a,b] φ`
    Eventually(Interval, Box<Formula>),
    /// `G[a,b] φ`
    Always(Interval, Box<Formula>),
    /// `φ U[a,b] ψ`
    Until(Interval, Box<Formula>, Box<Formula>),
    /// `φ R[a,b] ψ`
    Release(Interval, Box<Formula>, Box<Formula>),
}

impl Formula {
    /// A formula with an empty span (for formulas built in code).
    pub fn new(kind: Kind) -> Formula {
        Formula {
            kind,
            span: Span::default(),
        }
    }

    /// Whether the formula has no sub-formulas.
    pub fn is_leaf(&self) -> bool {
        matches!(
            self.kind,
            Kind::True | Kind::False | Kind::Atom { .. } | Kind::In { .. } | Kind::Region(_)
        )
    }

    /// The direct sub-formulas.
    pub fn children(&self) -> Vec<&Formula> {
        match &self.kind {
            Kind::True | Kind::False | Kind::Atom { .. } | Kind::In { .. } | Kind::Region(_) => {
                vec![]
            }
            Kind::Not(f) | Kind::Eventually(_, f) | Kind::Always(_, f) => vec![f],
            Kind::And(a, b)
            | Kind::Or(a, b)
            | Kind::Implies(a, b)
            | Kind::Iff(a, b)
            | Kind::Until(_, a, b)
            | Kind::Release(_, a, b) => vec![a, b],
        }
    }
}
