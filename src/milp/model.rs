//! The MILP under construction: exact columns and rows, the big-M indicator of an atom,
//! and the `∧`/`∨` junctions and requirements over indicators.

use num_traits::{One, Signed, Zero};

use super::MilpOptions;
use crate::encode::Lin;
use crate::rational::Rat;

#[derive(Debug, Clone)]
pub(super) struct Column {
    pub(super) lo: Option<Rat>,
    pub(super) hi: Option<Rat>,
    pub(super) integer: bool,
}

#[derive(Debug, Clone)]
pub(super) struct Row {
    pub(super) coefs: Vec<(usize, Rat)>,
    pub(super) lo: Option<Rat>,
    pub(super) hi: Option<Rat>,
}

/// A truth value: fixed, or a column in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ind {
    /// Decided while encoding (by exact interval arithmetic).
    Const(bool),
    /// A column.
    Col(usize),
}

/// An MILP under construction, exact until [`Model::solve`].
#[derive(Debug)]
pub struct Model {
    pub(super) opts: MilpOptions,
    pub(super) cols: Vec<Column>,
    pub(super) rows: Vec<Row>,
    /// A constraint was found false while encoding.
    pub(super) infeasible: bool,
    binaries: usize,
}

impl Model {
    /// An empty model.
    pub fn new(opts: &MilpOptions) -> Model {
        Model {
            opts: opts.clone(),
            cols: Vec::new(),
            rows: Vec::new(),
            infeasible: false,
            binaries: 0,
        }
    }

    /// Number of binary columns.
    pub fn binaries(&self) -> usize {
        self.binaries
    }

    /// A continuous column in `[lo, hi]`.
    pub fn column(&mut self, lo: Option<Rat>, hi: Option<Rat>) -> usize {
        self.cols.push(Column {
            lo,
            hi,
            integer: false,
        });
        self.cols.len() - 1
    }

    pub(super) fn binary(&mut self) -> usize {
        self.binaries += 1;
        self.cols.push(Column {
            lo: Some(Rat::zero()),
            hi: Some(Rat::one()),
            integer: true,
        });
        self.cols.len() - 1
    }

    /// `lo ≤ e ≤ hi` (either end optional).
    pub fn row(&mut self, e: &Lin, lo: Option<Rat>, hi: Option<Rat>) {
        if e.terms.is_empty() {
            let ok = lo.as_ref().is_none_or(|l| e.constant >= *l)
                && hi.as_ref().is_none_or(|h| e.constant <= *h);
            if !ok {
                self.infeasible = true;
            }
            return;
        }
        let k = &e.constant;
        self.rows.push(Row {
            coefs: e.terms.iter().map(|(v, c)| (*v, c.clone())).collect(),
            lo: lo.map(|l| l - k),
            hi: hi.map(|h| h - k),
        });
    }

    /// The exact range of `e` over the columns' bounds (`None`: unbounded that way).
    pub(super) fn range(&self, e: &Lin) -> (Option<Rat>, Option<Rat>) {
        let mut lo = Some(e.constant.clone());
        let mut hi = Some(e.constant.clone());
        for (v, c) in &e.terms {
            let col = &self.cols[*v];
            let (a, b) = if c.is_positive() {
                (&col.lo, &col.hi)
            } else {
                (&col.hi, &col.lo)
            };
            lo = lo.zip(a.as_ref()).map(|(l, a)| l + c * a);
            hi = hi.zip(b.as_ref()).map(|(h, b)| h + c * b);
        }
        (lo, hi)
    }

    /// The truth of `e ≥ 0` (`e > 0` when strict) as an indicator, with big-M rows.
    pub fn atom(&mut self, e: &Lin, strict: bool) -> Ind {
        let eps = self.opts.epsilon.clone();
        // z = 1 ⇒ e ≥ d1;  z = 0 ⇒ e ≤ −d0
        let (d1, d0) = if strict {
            (eps, Rat::zero())
        } else {
            (Rat::zero(), eps)
        };
        let (lo, hi) = self.range(e);
        if lo.as_ref().is_some_and(|l| *l >= d1) {
            return Ind::Const(true);
        }
        if hi.as_ref().is_some_and(|h| *h <= -&d0) {
            return Ind::Const(false);
        }
        let z = self.binary();
        let (m1, m0) = match &self.opts.big_m {
            Some(m) => (Some(m.clone()), Some(m.clone())),
            None => (lo.map(|l| &d1 - l), hi.map(|h| h + &d0)),
        };
        // e − d1 − M1·z ≥ −M1   ⇔  e ≥ d1 − M1(1 − z)
        let (Some(m1), Some(m0)) = (m1, m0) else {
            // unreachable after `check_bounded`; keep the model sound anyway
            self.infeasible = true;
            return Ind::Const(false);
        };
        let mut a = e.clone();
        a.add_scaled(&Lin::var(z), &-m1.clone());
        self.row(&a, Some(&d1 - &m1), None);
        // e − M0·z ≤ −d0
        let mut b = e.clone();
        b.add_scaled(&Lin::var(z), &-m0);
        self.row(&b, None, Some(-d0));
        Ind::Col(z)
    }

    /// `e ≥ 0` (`e > 0` when strict: `e ≥ ε`) as a hard row: a required atom needs no
    /// binary.
    pub(super) fn hard_atom(&mut self, e: &Lin, strict: bool) {
        let d1 = if strict {
            self.opts.epsilon.clone()
        } else {
            Rat::zero()
        };
        self.row(e, Some(d1), None);
    }

    /// The one-way indicator of `e ≥ 0` (`e ≥ ε` when strict): `z = 1 ⇒ e ≥ d1`, one
    /// big-M row; `z = 0` says nothing. Enough where the atom occurs positively (required
    /// true, or on the right of a required implication), as in stlpy's and Raman et al.'s
    /// encodings: half the rows of [`Model::atom`].
    pub(super) fn atom_pos(&mut self, e: &Lin, strict: bool) -> Ind {
        let d1 = if strict {
            self.opts.epsilon.clone()
        } else {
            Rat::zero()
        };
        let (lo, hi) = self.range(e);
        if lo.as_ref().is_some_and(|l| *l >= d1) {
            return Ind::Const(true);
        }
        if hi.as_ref().is_some_and(|h| *h < d1) {
            return Ind::Const(false);
        }
        let m1 = match (&self.opts.big_m, lo) {
            (Some(m), _) => m.clone(),
            (None, Some(l)) => &d1 - l,
            (None, None) => {
                self.infeasible = true;
                return Ind::Const(false);
            }
        };
        let z = self.binary();
        let mut a = e.clone();
        a.add_scaled(&Lin::var(z), &-m1.clone());
        self.row(&a, Some(&d1 - &m1), None);
        Ind::Col(z)
    }

    /// The one-way `⋀`/`⋁` of one-way indicators: `z ≤ cᵢ` each (`∧`), `z ≤ Σcᵢ` (`∨`).
    pub(super) fn junction_pos(&mut self, parts: Vec<Ind>, conj: bool) -> Ind {
        let cols = match columns(parts, conj) {
            Ok(cols) => cols,
            Err(decided) => return decided,
        };
        match cols.len() {
            0 => Ind::Const(conj),
            1 => Ind::Col(cols[0]),
            _ => {
                let z = self.column(Some(Rat::zero()), Some(Rat::one()));
                if conj {
                    for &c in &cols {
                        let mut e = Lin::var(c);
                        e.add_scaled(&Lin::var(z), &-Rat::one());
                        self.row(&e, Some(Rat::zero()), None);
                    }
                } else {
                    let mut e = Lin::default();
                    for &c in &cols {
                        e.add_scaled(&Lin::var(c), &Rat::one());
                    }
                    e.add_scaled(&Lin::var(z), &-Rat::one());
                    self.row(&e, Some(Rat::zero()), None);
                }
                Ind::Col(z)
            }
        }
    }

    /// `⋀ parts`.
    pub fn and(&mut self, parts: Vec<Ind>) -> Ind {
        self.junction(parts, true)
    }

    /// `⋁ parts`.
    pub fn or(&mut self, parts: Vec<Ind>) -> Ind {
        self.junction(parts, false)
    }

    /// `⋀` (`conj`) or `⋁` of indicators: constants folded; `k ≥ 2` columns get a
    /// continuous `z ∈ [0, 1]` tied both ways — `∧`: `z ≤ cᵢ`, `z ≥ Σcᵢ − (k − 1)`;
    /// `∨`: `z ≥ cᵢ`, `z ≤ Σcᵢ`.
    pub(super) fn junction(&mut self, parts: Vec<Ind>, conj: bool) -> Ind {
        let cols = match columns(parts, conj) {
            Ok(cols) => cols,
            Err(decided) => return decided,
        };
        match cols.len() {
            0 => Ind::Const(conj),
            1 => Ind::Col(cols[0]),
            k => {
                let z = self.column(Some(Rat::zero()), Some(Rat::one()));
                // (z − Σc) ≥ −(k − 1) for ∧, ≤ 0 for ∨
                let mut sum = Lin::var(z);
                for &c in &cols {
                    // ∧: c − z ≥ 0;  ∨: z − c ≥ 0
                    let mut e = Lin::var(c);
                    e.add_scaled(&Lin::var(z), &-Rat::one());
                    if !conj {
                        e = negate(&e);
                    }
                    self.row(&e, Some(Rat::zero()), None);
                    sum.add_scaled(&Lin::var(c), &-Rat::one());
                }
                if conj {
                    self.row(&sum, Some(-Rat::from_integer((k as i64 - 1).into())), None);
                } else {
                    self.row(&sum, None, Some(Rat::zero()));
                }
                Ind::Col(z)
            }
        }
    }

    /// `a → b`, required.
    pub fn require_implies(&mut self, a: Ind, b: Ind) {
        match (a, b) {
            (Ind::Const(false), _) | (_, Ind::Const(true)) => {}
            (Ind::Const(true), b) => self.require(b, true),
            (a, Ind::Const(false)) => self.require(a, false),
            (Ind::Col(a), Ind::Col(b)) => {
                let mut e = Lin::var(b);
                e.add_scaled(&Lin::var(a), &-Rat::one());
                self.row(&e, Some(Rat::zero()), None);
            }
        }
    }

    /// Requires an indicator to be `value`.
    pub fn require(&mut self, i: Ind, value: bool) {
        match i {
            Ind::Const(b) => {
                if b != value {
                    self.infeasible = true
                }
            }
            Ind::Col(c) => {
                let v = if value { Rat::one() } else { Rat::zero() };
                let col = &mut self.cols[c];
                let lo = col.lo.clone().map_or(v.clone(), |l| l.max(v.clone()));
                let hi = col.hi.clone().map_or(v.clone(), |h| h.min(v.clone()));
                if lo > hi {
                    self.infeasible = true;
                }
                col.lo = Some(lo);
                col.hi = Some(hi);
            }
        }
    }
}

fn negate(e: &Lin) -> Lin {
    let mut n = Lin::default();
    n.add_scaled(e, &-Rat::one());
    n
}

/// The distinct columns of a `⋀` (`conj`) or `⋁` of indicators, constants folded:
/// `Err` with the junction's value when a constant decides it.
fn columns(parts: Vec<Ind>, conj: bool) -> Result<Vec<usize>, Ind> {
    let mut cols = Vec::new();
    for p in parts {
        match p {
            Ind::Const(b) if b != conj => return Err(Ind::Const(b)),
            Ind::Const(_) => {}
            Ind::Col(c) => {
                if !cols.contains(&c) {
                    cols.push(c)
                }
            }
        }
    }
    Ok(cols)
}
