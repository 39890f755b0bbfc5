//! The MILP variant (docs/DESIGN.md §3): the paper's big-M encoding (docs/METHOD.md §7,
//! after Raman et al.), solved by HiGHS, as a backend of the one CEGIS loop
//! ([`crate::cegis`]). Its answers are *candidates*: the loop hands every plan it
//! returns to the exact checker, and every "infeasible" to an exact Z3 relaxation.
//!
//! Encoding, built from the same [`Problem`] and NNF formulas as the Z3 encoder, with
//! exact rational coefficients (converted to `f64` only when the model is handed to
//! HiGHS):
//! * states are affine in the inputs (the exact [`AffineMaps`]);
//! * each atom `e ≥ 0` at each time step (after the margin shift `e − r`) gets a binary
//!   `z` with `z = 1 ⇒ e ≥ 0` and `z = 0 ⇒ e ≤ −ε` (for a strict atom `e > 0`:
//!   `z = 1 ⇒ e ≥ ε`, `z = 0 ⇒ e ≤ 0`), i.e. `e ≥ δ₁ − M₁(1 − z)` and
//!   `e ≤ −δ₀ + M₀z`. The values in the gap `(−ε, 0)` are what the MILP cannot see;
//! * `∧`/`∨` (and the unrolled temporal operators) get a continuous `z ∈ [0, 1]` tied to
//!   its children both ways (`z ≤ zᵢ, z ≥ Σzᵢ − (k−1)`; dually for `∨`), so it is
//!   integral whenever the atoms are;
//! * `M`: by default *per row*, from the variables' bounds by exact interval
//!   arithmetic (`M₁ = δ₁ − min e`, `M₀ = max e + δ₀`), the smallest valid value; a
//!   row whose implication holds for every value of the box needs no row at all.
//!   `--big-m` replaces it by one global `M` (which may then be too small: the boundary
//!   suite shows what that does).
//!
//! Defaults and why: `ε = 10⁻⁶`; HiGHS' primal and MIP feasibility tolerances `10⁻⁹`
//! (so that `M·tol` stays below `ε` for every `M ≤ 10³`, else a "binary" of `1 − tol`
//! would let an atom pass by more than the gap); relative MIP gap `10⁻⁹` (the default
//! `10⁻⁴` would make the "optimal" plan up to 0.01 % off). One thread, so runs repeat.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use num_traits::{One, Signed, Zero};
use thiserror::Error;

use crate::cegis::{Backend, EngineCheck, Proof, Step};
use crate::dynamics::{AffineMaps, Sequence};
use crate::encode::Lin;
use crate::game::Kind;
use crate::problem::{LinearSet, Norm, Problem};
use crate::rational::{format_rational, Rat};
use crate::stl::Core;

/// MILP options (see the module docs for the defaults' reasons).
#[derive(Debug, Clone)]
pub struct MilpOptions {
    /// One global big-M instead of the per-row values derived from the bounds.
    pub big_m: Option<Rat>,
    /// The strictness gap `ε`.
    pub epsilon: Rat,
    /// HiGHS `primal_feasibility_tolerance` and `mip_feasibility_tolerance`.
    pub feasibility_tolerance: f64,
    /// HiGHS `mip_rel_gap`.
    pub mip_rel_gap: f64,
    /// Write every MILP solved, as MPS, into this directory.
    pub emit_mps: Option<PathBuf>,
}

impl Default for MilpOptions {
    fn default() -> Self {
        MilpOptions {
            big_m: None,
            epsilon: Rat::new(1.into(), 1_000_000.into()),
            feasibility_tolerance: 1e-9,
            mip_rel_gap: 1e-9,
            emit_mps: None,
        }
    }
}

/// Why the MILP engine cannot start.
#[derive(Debug, Error)]
pub enum MilpError {
    /// Big-M needs bounded inputs.
    #[error("the MILP engine derives big-M from the input bounds, but {0} is unbounded; give bounds or `--big-m`")]
    Unbounded(String),
    /// `ε` or `M` out of range.
    #[error("{0}")]
    Option(String),
    /// HiGHS rejected a model.
    #[error("HiGHS rejected the model: {0}")]
    Highs(String),
    /// Writing an MPS file failed.
    #[error("cannot write {0}: {1}")]
    Write(String, String),
}

/// HiGHS' answer, kept distinct (the list and the rest).
#[derive(Debug, Clone, PartialEq)]
pub enum MilpStatus {
    /// Optimal (within `mip_rel_gap`).
    Optimal,
    /// Infeasible.
    Infeasible,
    /// Infeasible, decided by exact interval arithmetic while encoding (a required
    /// constraint is constant false); HiGHS is not called.
    EncodingInfeasible,
    /// Unbounded.
    Unbounded,
    /// Unbounded or infeasible (HiGHS could not tell which).
    UnboundedOrInfeasible,
    /// The time limit was reached.
    TimeLimit,
    /// Anything else (the HiGHS status, spelled out).
    Other(String),
}

impl MilpStatus {
    /// The certificate's spelling.
    pub fn as_str(&self) -> String {
        match self {
            MilpStatus::Optimal => "optimal".into(),
            MilpStatus::Infeasible => "infeasible".into(),
            MilpStatus::EncodingInfeasible => "infeasible-while-encoding".into(),
            MilpStatus::Unbounded => "unbounded".into(),
            MilpStatus::UnboundedOrInfeasible => "unbounded-or-infeasible".into(),
            MilpStatus::TimeLimit => "time-limit".into(),
            MilpStatus::Other(s) => s.clone(),
        }
    }
}

/// One solved MILP.
#[derive(Debug, Clone)]
pub struct Solved {
    /// HiGHS' status.
    pub status: MilpStatus,
    /// Column values (empty unless a solution exists).
    pub values: Vec<f64>,
    /// The objective value HiGHS reports.
    pub objective: f64,
}

#[derive(Debug, Clone)]
struct Column {
    lo: Option<Rat>,
    hi: Option<Rat>,
    integer: bool,
}

#[derive(Debug, Clone)]
struct Row {
    coefs: Vec<(usize, Rat)>,
    lo: Option<Rat>,
    hi: Option<Rat>,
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
    opts: MilpOptions,
    cols: Vec<Column>,
    rows: Vec<Row>,
    /// A constraint was found false while encoding.
    infeasible: bool,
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

    fn binary(&mut self) -> usize {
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
    fn range(&self, e: &Lin) -> (Option<Rat>, Option<Rat>) {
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
    fn junction(&mut self, parts: Vec<Ind>, conj: bool) -> Ind {
        let mut cols = Vec::new();
        for p in parts {
            match p {
                Ind::Const(b) if b != conj => return Ind::Const(b),
                Ind::Const(_) => {}
                Ind::Col(c) => {
                    if !cols.contains(&c) {
                        cols.push(c)
                    }
                }
            }
        }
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

    /// Minimizes `objective` with HiGHS. `name`: the MPS file's stem under `--emit-mps`.
    pub fn solve(
        &self,
        objective: &Lin,
        deadline: Option<Instant>,
        name: &str,
    ) -> Result<Solved, MilpError> {
        if self.infeasible {
            return Ok(Solved {
                status: MilpStatus::EncodingInfeasible,
                values: Vec::new(),
                objective: f64::NAN,
            });
        }
        let f = |r: &Rat| crate::rational::to_f64(r);
        let mut pb = highs::RowProblem::default();
        let mut handles = Vec::with_capacity(self.cols.len());
        for (i, c) in self.cols.iter().enumerate() {
            let cost = objective.terms.get(&i).map(f).unwrap_or(0.0);
            let lo = c.lo.as_ref().map(f).unwrap_or(f64::NEG_INFINITY);
            let hi = c.hi.as_ref().map(f).unwrap_or(f64::INFINITY);
            handles.push(if c.integer {
                pb.add_integer_column(cost, lo..=hi)
            } else {
                pb.add_column(cost, lo..=hi)
            });
        }
        for r in &self.rows {
            let lo = r.lo.as_ref().map(f).unwrap_or(f64::NEG_INFINITY);
            let hi = r.hi.as_ref().map(f).unwrap_or(f64::INFINITY);
            let coefs: Vec<(highs::Col, f64)> =
                r.coefs.iter().map(|(v, c)| (handles[*v], f(c))).collect();
            pb.add_row(lo..=hi, &coefs);
        }
        let mut model =
            highs::Model::try_new(pb).map_err(|s| MilpError::Highs(format!("{s:?}")))?;
        model.make_quiet();
        let tol = self.opts.feasibility_tolerance;
        let set = |m: &mut highs::Model, k: &str, v: f64| {
            m.try_set_option(k, v)
                .map_err(|e| MilpError::Highs(format!("option {k}: {e:?}")))
        };
        set(&mut model, "primal_feasibility_tolerance", tol)?;
        set(&mut model, "mip_feasibility_tolerance", tol)?;
        set(&mut model, "mip_rel_gap", self.opts.mip_rel_gap)?;
        model
            .try_set_option("threads", 1)
            .map_err(|e| MilpError::Highs(format!("option threads: {e:?}")))?;
        if let Some(left) = crate::deadline::Deadline(deadline).highs_seconds() {
            set(&mut model, "time_limit", left)?;
        }
        if let Some(dir) = &self.opts.emit_mps {
            write_mps(&mut model, &dir.join(format!("{name}.mps")))?;
        }
        let solved = model
            .try_solve()
            .map_err(|s| MilpError::Highs(format!("{s:?}")))?;
        use highs::HighsModelStatus as H;
        let status = match solved.status() {
            H::Optimal => MilpStatus::Optimal,
            H::Infeasible => MilpStatus::Infeasible,
            H::Unbounded => MilpStatus::Unbounded,
            H::UnboundedOrInfeasible => MilpStatus::UnboundedOrInfeasible,
            H::ReachedTimeLimit => MilpStatus::TimeLimit,
            other => MilpStatus::Other(format!("{other:?}")),
        };
        let values = if status == MilpStatus::Optimal {
            solved.get_solution().columns().to_vec()
        } else {
            Vec::new()
        };
        Ok(Solved {
            status,
            objective: solved.objective_value() + f(&objective.constant),
            values,
        })
    }
}

/// Writes the model HiGHS holds as an MPS file (HiGHS' own writer).
#[allow(unsafe_code)]
fn write_mps(model: &mut highs::Model, path: &Path) -> Result<(), MilpError> {
    let shown = path.display().to_string();
    let c = std::ffi::CString::new(shown.clone())
        .map_err(|e| MilpError::Write(shown.clone(), e.to_string()))?;
    // SAFETY: the pointer is the live HiGHS instance owned by `model`, borrowed mutably
    // for the call; `c` outlives the call; Highs_writeModel only reads the path.
    let status = unsafe { highs_sys::Highs_writeModel(model.as_mut_ptr(), c.as_ptr()) };
    if status == highs_sys::STATUS_ERROR {
        return Err(MilpError::Write(shown, "HiGHS could not write it".into()));
    }
    Ok(())
}

/// A robustness value: infinite, or a linear expression with its exact range.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // short-lived, built once per node
enum Rob {
    PosInf,
    NegInf,
    Lin(Lin, Rat, Rat),
}

/// The problem-level encoder: plays, formulas, admissibility, effort.
struct Encoder<'p> {
    p: &'p Problem,
    maps: AffineMaps,
    memo: HashMap<(usize, usize, usize, usize), Ind>,
    rmemo: HashMap<(usize, usize, usize), Rob>,
}

impl<'p> Encoder<'p> {
    fn new(p: &'p Problem) -> Encoder<'p> {
        Encoder {
            p,
            maps: AffineMaps::new(p),
            memo: HashMap::new(),
            rmemo: HashMap::new(),
        }
    }

    /// `ρ = min(parts)` (`max` when `!min`), with a binary per part picking the one it
    /// equals (the paper's min/max encoding, big-M from the exact ranges).
    fn extremum(m: &mut Model, parts: Vec<Rob>, min: bool) -> Rob {
        let (absorb, neutral) = if min {
            (Rob::NegInf, Rob::PosInf)
        } else {
            (Rob::PosInf, Rob::NegInf)
        };
        let mut lins = Vec::new();
        for p in parts {
            match p {
                Rob::Lin(e, lo, hi) => lins.push((e, lo, hi)),
                x if std::mem::discriminant(&x) == std::mem::discriminant(&absorb) => {
                    return absorb
                }
                _ => {}
            }
        }
        if lins.is_empty() {
            return neutral;
        }
        if lins.len() == 1 {
            let (e, lo, hi) = lins.pop().expect("one part");
            return Rob::Lin(e, lo, hi);
        }
        let pick = |a: &Rat, b: &Rat| {
            if min {
                a.min(b).clone()
            } else {
                a.max(b).clone()
            }
        };
        let lo = lins
            .iter()
            .skip(1)
            .fold(lins[0].1.clone(), |a, x| pick(&a, &x.1));
        let hi = lins
            .iter()
            .skip(1)
            .fold(lins[0].2.clone(), |a, x| pick(&a, &x.2));
        let rho = m.column(Some(lo.clone()), Some(hi.clone()));
        let mut sum = Lin::default();
        for (e, elo, ehi) in &lins {
            let b = m.binary();
            sum.add_scaled(&Lin::var(b), &Rat::one());
            // min: ρ ≤ e and ρ ≥ e − M(1 − b), M = ehi − lo
            // max: ρ ≥ e and ρ ≤ e + M(1 − b), M = hi − elo
            let mut d = e.clone();
            d.add_scaled(&Lin::var(rho), &-Rat::one()); // e − ρ
            if min {
                m.row(&d, Some(Rat::zero()), None);
                let big = ehi - &lo;
                // e − ρ − M·b ≤ ... : ρ ≥ e − M + M·b  ⇔  e − ρ + M·b ≤ M
                let mut c = d.clone();
                c.add_scaled(&Lin::var(b), &big);
                m.row(&c, None, Some(big));
            } else {
                m.row(&d, None, Some(Rat::zero()));
                let big = &hi - elo;
                // ρ ≤ e + M − M·b  ⇔  e − ρ − M·b ≥ −M
                let mut c = d.clone();
                c.add_scaled(&Lin::var(b), &-big.clone());
                m.row(&c, Some(-big), None);
            }
        }
        m.row(&sum, Some(Rat::one()), Some(Rat::one()));
        Rob::Lin(Lin::var(rho), lo, hi)
    }

    /// The robustness `ρ(f, x, t)` as an MILP expression (NNF formulas).
    fn robustness(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        f: &Core,
        t: usize,
    ) -> Rob {
        let key = (play, f as *const Core as usize, t);
        if let Some(r) = self.rmemo.get(&key) {
            return r.clone();
        }
        let r = match f {
            Core::True => Rob::PosInf,
            Core::False => Rob::NegInf,
            Core::Atom { mu, .. } => {
                let mut e = Lin::constant(mu.constant.clone());
                for (k, c) in mu.coefs.iter().enumerate() {
                    e.add_scaled(&states[t][k], c);
                }
                match m.range(&e) {
                    (Some(lo), Some(hi)) => Rob::Lin(e, lo, hi),
                    // unbounded (only with --big-m): clamp to ±M
                    _ => {
                        let big = m.opts.big_m.clone().unwrap_or_else(Rat::one);
                        Rob::Lin(e, -big.clone(), big)
                    }
                }
            }
            Core::Not(g) => match self.robustness(m, play, states, g, t) {
                Rob::PosInf => Rob::NegInf,
                Rob::NegInf => Rob::PosInf,
                Rob::Lin(e, lo, hi) => {
                    let mut n = Lin::default();
                    n.add_scaled(&e, &-Rat::one());
                    Rob::Lin(n, -hi, -lo)
                }
            },
            Core::And(gs) | Core::Or(gs) => {
                let parts = gs
                    .iter()
                    .map(|g| self.robustness(m, play, states, g, t))
                    .collect();
                Self::extremum(m, parts, matches!(f, Core::And(_)))
            }
            Core::Eventually(iv, g) | Core::Always(iv, g) => {
                let parts = (t + iv.a..=t + iv.b)
                    .map(|u| self.robustness(m, play, states, g, u))
                    .collect();
                Self::extremum(m, parts, matches!(f, Core::Always(..)))
            }
            Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
                let until = matches!(f, Core::Until(..));
                let mut opts = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut inner = vec![self.robustness(m, play, states, g, u)];
                    for v in t..=u {
                        inner.push(self.robustness(m, play, states, a, v));
                    }
                    opts.push(Self::extremum(m, inner, until));
                }
                Self::extremum(m, opts, !until)
            }
        };
        self.rmemo.insert(key, r.clone());
        r
    }

    /// Input columns in a box (bounds required), linear constraints as hard rows.
    fn inputs(
        &self,
        m: &mut Model,
        set: &LinearSet,
        who: &str,
    ) -> Result<Vec<Vec<Lin>>, MilpError> {
        let mut out = Vec::new();
        for _ in 0..self.p.horizon {
            let mut row = Vec::new();
            for j in 0..set.names.len() {
                let (lo, hi) = (set.lower[j].clone(), set.upper[j].clone());
                if (lo.is_none() || hi.is_none()) && m.opts.big_m.is_none() {
                    return Err(MilpError::Unbounded(format!(
                        "the {who} input `{}`",
                        set.names[j]
                    )));
                }
                row.push(Lin::var(m.column(lo, hi)));
            }
            self.hard_in(m, set, &row);
            out.push(row);
        }
        Ok(out)
    }

    /// The set's linear constraints on `v`, as hard rows (strict: `≥ ε`).
    fn hard_in(&self, m: &mut Model, set: &LinearSet, v: &[Lin]) {
        for c in &set.constraints {
            let mut e = Lin::constant(c.constant.clone());
            for (a, x) in c.coefs.iter().zip(v) {
                e.add_scaled(x, a);
            }
            let lo = if c.strict {
                m.opts.epsilon.clone()
            } else {
                Rat::zero()
            };
            m.row(&e, Some(lo), None);
        }
    }

    fn known(seq: &Sequence) -> Vec<Vec<Lin>> {
        seq.iter()
            .map(|row| row.iter().map(|v| Lin::constant(v.clone())).collect())
            .collect()
    }

    /// States `x[0..=N]`, affine in the inputs.
    fn play(&self, leader: &[Vec<Lin>], follower: &[Vec<Lin>]) -> Vec<Vec<Lin>> {
        let n = self.p.n();
        (0..=self.p.horizon)
            .map(|t| {
                let mut x: Vec<Lin> = (0..n)
                    .map(|i| Lin::constant(self.maps.free[t][i].clone()))
                    .collect();
                for s in 0..t {
                    let gl = self.maps.gamma_leader(t, s);
                    let gf = self.maps.gamma_follower(t, s);
                    for (i, xi) in x.iter_mut().enumerate() {
                        for (j, u) in leader[s].iter().enumerate() {
                            xi.add_scaled(u, &gl[(i, j)]);
                        }
                        for (j, u) in follower[s].iter().enumerate() {
                            xi.add_scaled(u, &gf[(i, j)]);
                        }
                    }
                }
                x
            })
            .collect()
    }

    /// States `1..=N` in X.
    fn admissible(&mut self, m: &mut Model, states: &[Vec<Lin>]) -> Ind {
        let parts = states
            .iter()
            .skip(1)
            .flat_map(|x| crate::encode::set_rows(&self.p.state_set, x))
            .map(|(e, strict)| m.atom(&e, strict))
            .collect();
        m.and(parts)
    }

    /// `(x, t) ⊨ f` with every atom shifted by `shift` (`μ − r ≥ 0`, docs/DESIGN.md §3) —
    /// `play` tags the memo (one per call site's state grid).
    fn formula(
        &mut self,
        m: &mut Model,
        play: usize,
        states: &[Vec<Lin>],
        f: &Core,
        t: usize,
        shift: Option<&Lin>,
    ) -> Ind {
        let key = (
            play,
            f as *const Core as usize,
            t,
            shift.map_or(0, |s| s as *const Lin as usize),
        );
        if let Some(i) = self.memo.get(&key) {
            return *i;
        }
        let i = match f {
            Core::True => Ind::Const(true),
            Core::False => Ind::Const(false),
            Core::Atom { mu, strict } => {
                let mut e = Lin::constant(mu.constant.clone());
                for (k, c) in mu.coefs.iter().enumerate() {
                    e.add_scaled(&states[t][k], c);
                }
                match shift {
                    None => m.atom(&e, *strict),
                    Some(r) => {
                        e.add_scaled(r, &-Rat::one());
                        m.atom(&e, false)
                    }
                }
            }
            // NNF: no negation below the top
            Core::Not(g) => {
                let inner = self.formula(m, play, states, g, t, shift);
                match inner {
                    Ind::Const(b) => Ind::Const(!b),
                    Ind::Col(c) => {
                        let z = m.column(Some(Rat::zero()), Some(Rat::one()));
                        let mut e = Lin::var(z);
                        e.add_scaled(&Lin::var(c), &Rat::one());
                        m.row(&e, Some(Rat::one()), Some(Rat::one()));
                        Ind::Col(z)
                    }
                }
            }
            Core::And(gs) | Core::Or(gs) => {
                let parts = gs
                    .iter()
                    .map(|g| self.formula(m, play, states, g, t, shift))
                    .collect();
                m.junction(parts, matches!(f, Core::And(_)))
            }
            Core::Eventually(iv, g) | Core::Always(iv, g) => {
                let parts = (t + iv.a..=t + iv.b)
                    .map(|u| self.formula(m, play, states, g, u, shift))
                    .collect();
                m.junction(parts, matches!(f, Core::Always(..)))
            }
            // a U b: some u with b at u and a on [t, u]; a R b, its dual
            Core::Until(iv, a, g) | Core::Release(iv, a, g) => {
                let until = matches!(f, Core::Until(..));
                let mut outer = Vec::new();
                for u in t + iv.a..=t + iv.b {
                    let mut inner = vec![self.formula(m, play, states, g, u, shift)];
                    for v in t..=u {
                        inner.push(self.formula(m, play, states, a, v, shift));
                    }
                    outer.push(m.junction(inner, until));
                }
                m.junction(outer, !until)
            }
        };
        self.memo.insert(key, i);
        i
    }
}

/// The range `[lo, hi]` the margin variable can usefully take: from `−max|μ|` to
/// `min(cap, max μ)` over the leader's atoms and the state bounds (every robustness
/// value lies in it; outside it the margin constraints are vacuous or infeasible).
///
/// With `r ≥ 0` and no strict atom in `φL`, `ρ ≥ r` implies `φL` itself, so the Boolean
/// copy of `φL` is left out ([`needs_boolean_copy`]), halving its binaries.
///
/// The range always starts at 0: a play satisfying `φL` has `ρ ≥ 0` (NNF), so `r ≥ 0`
/// loses no plan. A zero robustness weight pins `r = 0` (the objective would leave it
/// arbitrary, and the verification step would chase it).
fn margin_range(p: &Problem) -> (Rat, Rat) {
    if p.cost.robustness_weight.is_zero() {
        return (Rat::zero(), Rat::zero());
    }
    let cap = p.robustness_cap(p.leader.nnf.core());
    (Rat::zero(), cap.unwrap_or_else(Rat::zero).max(Rat::zero()))
}

/// Whether `f` has a strict atom (then `ρ ≥ 0` does not imply `f`).
fn needs_boolean_copy(f: &Core) -> bool {
    match f {
        Core::Atom { strict, .. } => *strict,
        Core::True | Core::False => false,
        Core::Not(g) | Core::Eventually(_, g) | Core::Always(_, g) => needs_boolean_copy(g),
        Core::And(gs) | Core::Or(gs) => gs.iter().any(needs_boolean_copy),
        Core::Until(_, a, b) | Core::Release(_, a, b) => {
            needs_boolean_copy(a) || needs_boolean_copy(b)
        }
    }
}

/// `f64 → Rat`, exactly (every finite double is a dyadic rational).
fn exact(x: f64) -> Rat {
    crate::rational::rational_from_f64(x).unwrap_or_else(Rat::zero)
}

/// The record of one MILP solved in the loop (for the certificate).
#[derive(Debug, Clone)]
pub struct Solve {
    /// `synthesis` or `verification`.
    pub step: &'static str,
    /// HiGHS' status.
    pub status: MilpStatus,
    /// The objective HiGHS reports (synthesis: the claimed cost bound).
    pub objective: Option<f64>,
    /// Binary columns.
    pub binaries: usize,
    /// Wall time.
    pub time: Duration,
}

/// The MILP backend of the CEGIS loop.
pub struct MilpSynth<'p> {
    p: &'p Problem,
    kind: Kind,
    opts: MilpOptions,
    candidates: Vec<Sequence>,
    /// Points of the l2sq tangent cuts added so far (plans).
    cuts: Vec<Sequence>,
    /// The exact Z3 relaxation over the same candidates, for "infeasible" claims.
    exact: crate::cegis::Synth<'p>,
    /// Every MILP solved, in order.
    pub solves: Vec<Solve>,
    counter: usize,
}

impl std::fmt::Debug for MilpSynth<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MilpSynth({} candidates)", self.candidates.len())
    }
}

impl<'p> MilpSynth<'p> {
    /// The backend for one kind; fails when big-M cannot be derived or options are bad.
    pub fn new(p: &'p Problem, kind: Kind, opts: MilpOptions) -> Result<MilpSynth<'p>, MilpError> {
        if !opts.epsilon.is_positive() {
            return Err(MilpError::Option(format!(
                "--epsilon must be positive (got {})",
                format_rational(&opts.epsilon)
            )));
        }
        if let Some(m) = &opts.big_m {
            if !m.is_positive() {
                return Err(MilpError::Option(format!(
                    "--big-m must be positive (got {})",
                    format_rational(m)
                )));
            }
        }
        if let Some(d) = &opts.emit_mps {
            std::fs::create_dir_all(d)
                .map_err(|e| MilpError::Write(d.display().to_string(), e.to_string()))?;
        }
        // fail early on unbounded inputs
        let mut m = Model::new(&opts);
        let enc = Encoder::new(p);
        enc.inputs(&mut m, &p.leader_set, "leader")?;
        enc.inputs(&mut m, &p.follower_set, "follower")?;
        Ok(MilpSynth {
            p,
            kind,
            opts,
            candidates: Vec::new(),
            cuts: Vec::new(),
            exact: crate::cegis::Synth::new(p, kind, 5_000_000),
            solves: Vec::new(),
            counter: 0,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &MilpOptions {
        &self.opts
    }

    fn name(&mut self, step: &str) -> String {
        self.counter += 1;
        format!("{}-{:03}-{step}", self.kind.as_str(), self.counter)
    }

    fn synthesis(&mut self, deadline: Option<Instant>) -> Result<Step, MilpError> {
        let p = self.p;
        let mut m = Model::new(&self.opts);
        let mut enc = Encoder::new(p);
        let ul = enc.inputs(&mut m, &p.leader_set, "leader")?;
        let (rlo, rhi) = margin_range(p);
        let r = m.column(Some(rlo), Some(rhi));
        let rl = Lin::var(r);
        let fb = enc.play(&ul, &Encoder::known(&p.fallback));
        let adm = enc.admissible(&mut m, &fb);
        m.require(adm, true);
        let leader = p.leader.nnf.core();
        let follower = p.follower.nnf.core();
        let mut plays = 0usize;
        let mut next = || {
            plays += 1;
            plays
        };
        match self.kind {
            Kind::Cooperative => {
                let w = enc.inputs(&mut m, &p.follower_set, "follower")?;
                let wp = enc.play(&ul, &w);
                let id = next();
                let a = enc.admissible(&mut m, &wp);
                let f = enc.formula(&mut m, id, &wp, follower, 0, None);
                let l = boolean(&mut enc, &mut m, id, &wp, leader);
                let lr = enc.formula(&mut m, id, &wp, leader, 0, Some(&rl));
                for i in [a, f, l, lr] {
                    m.require(i, true);
                }
            }
            Kind::Antagonistic => {
                let id = next();
                let l = boolean(&mut enc, &mut m, id, &fb, leader);
                let lr = enc.formula(&mut m, id, &fb, leader, 0, Some(&rl));
                m.require(l, true);
                m.require(lr, true);
            }
            Kind::Adversarial => {}
        }
        for c in &self.candidates {
            let cp = enc.play(&ul, &Encoder::known(c));
            let id = next();
            let a = enc.admissible(&mut m, &cp);
            match self.kind {
                Kind::Cooperative | Kind::Adversarial => {
                    let pre = if self.kind == Kind::Cooperative {
                        let f = enc.formula(&mut m, id, &cp, follower, 0, None);
                        m.and(vec![a, f])
                    } else {
                        a
                    };
                    let l = boolean(&mut enc, &mut m, id, &cp, leader);
                    let lr = enc.formula(&mut m, id, &cp, leader, 0, Some(&rl));
                    let ok = m.and(vec![l, lr]);
                    m.require_implies(pre, ok);
                }
                Kind::Antagonistic => {
                    let f = enc.formula(&mut m, id, &cp, follower, 0, None);
                    let s = m.and(vec![a, f]);
                    m.require(s, false);
                }
            }
        }
        // effort
        let mut effort = Lin::default();
        for (t, row) in ul.iter().enumerate() {
            match p.cost.norm {
                Norm::L1 => {
                    for u in row {
                        let a = m.column(Some(Rat::zero()), None);
                        abs_rows(&mut m, a, u);
                        effort.add_scaled(&Lin::var(a), &Rat::one());
                    }
                }
                Norm::Linf => {
                    let a = m.column(Some(Rat::zero()), None);
                    for u in row {
                        abs_rows(&mut m, a, u);
                    }
                    effort.add_scaled(&Lin::var(a), &Rat::one());
                }
                Norm::L2sq => {
                    for (j, u) in row.iter().enumerate() {
                        let s = m.column(Some(Rat::zero()), None);
                        let lo = p.leader_set.lower[j].clone().unwrap_or_else(Rat::zero);
                        let hi = p.leader_set.upper[j].clone().unwrap_or_else(Rat::zero);
                        let mut points: Vec<Rat> = (0..=8)
                            .map(|k| {
                                &lo + (&hi - &lo) * Rat::from_integer(k.into())
                                    / Rat::from_integer(8.into())
                            })
                            .collect();
                        points.extend(self.cuts.iter().map(|c| c[t][j].clone()));
                        for at in points {
                            // s ≥ 2·at·u − at²
                            let mut e = Lin::var(s);
                            e.add_scaled(u, &(-Rat::from_integer(2.into()) * &at));
                            e.constant += &at * &at;
                            m.row(&e, Some(Rat::zero()), None);
                        }
                        effort.add_scaled(&Lin::var(s), &Rat::one());
                    }
                }
            }
        }
        let mut objective = Lin::default();
        objective.add_scaled(&effort, &p.cost.effort_weight);
        objective.add_scaled(&rl, &-p.cost.robustness_weight.clone());
        let solved = self.run(&m, &objective, deadline, "synthesis")?;
        Ok(match solved.status {
            MilpStatus::Optimal => {
                let plan: Sequence = ul
                    .iter()
                    .map(|row| row.iter().map(|u| eval(u, &solved.values)).collect())
                    .collect();
                let margin = exact(solved.values[r]);
                let bound = eval(&objective, &solved.values);
                Step::Plan {
                    plan,
                    margin,
                    bound,
                }
            }
            MilpStatus::Infeasible | MilpStatus::EncodingInfeasible => {
                self.confirm_infeasible(deadline)
            }
            other => Step::Unknown(format!("HiGHS: {}", other.as_str())),
        })
    }

    /// "Infeasible" from HiGHS is a claim: the exact Z3 relaxation over the same
    /// candidates must agree before the loop may say "no plan".
    fn confirm_infeasible(&mut self, deadline: Option<Instant>) -> Step {
        match self.exact.solve(deadline) {
            Step::Infeasible => Step::Infeasible,
            Step::Plan { margin, .. } => Step::Disputed(format!(
                "HiGHS says the synthesis MILP over {} candidates is infeasible, but the exact relaxation over the same candidates has a plan (margin {})",
                self.candidates.len(),
                format_rational(&margin)
            )),
            other => other,
        }
    }

    /// Solves `m`, names its MPS file after `step`, and records it in [`MilpSynth::solves`].
    fn run(
        &mut self,
        m: &Model,
        objective: &Lin,
        deadline: Option<Instant>,
        step: &'static str,
    ) -> Result<Solved, MilpError> {
        let name = self.name(step);
        let t0 = Instant::now();
        let solved = m.solve(objective, deadline, &name)?;
        self.solves.push(Solve {
            step,
            status: solved.status.clone(),
            objective: (solved.status == MilpStatus::Optimal).then_some(solved.objective),
            binaries: m.binaries(),
            time: t0.elapsed(),
        });
        Ok(solved)
    }

    /// The follower's side of a verification MILP against a fixed plan: the follower's
    /// input columns and the play, required admissible and (except against adversarial
    /// followers) successful.
    #[allow(clippy::type_complexity)]
    fn response_model(
        &self,
        plan: &Sequence,
    ) -> Result<(Model, Encoder<'p>, Vec<Vec<Lin>>, Vec<Vec<Lin>>), MilpError> {
        let p = self.p;
        let mut m = Model::new(&self.opts);
        let mut enc = Encoder::new(p);
        let uf = enc.inputs(&mut m, &p.follower_set, "follower")?;
        let play = enc.play(&Encoder::known(plan), &uf);
        let a = enc.admissible(&mut m, &play);
        m.require(a, true);
        if self.kind != Kind::Adversarial {
            let f = enc.formula(&mut m, 1, &play, p.follower.nnf.core(), 0, None);
            m.require(f, true);
        }
        Ok((m, enc, uf, play))
    }

    /// The paper's counterexample query (line 4 of Procedure 1) as an MILP: the most
    /// damaging response to the plan (see below); `Valid` when it does no damage.
    fn verification(
        &mut self,
        plan: &Sequence,
        margin: &Rat,
        deadline: Option<Instant>,
    ) -> Result<EngineCheck, MilpError> {
        let p = self.p;
        let (mut m, mut enc, uf, play) = self.response_model(plan)?;
        // The paper's line 4: the most damaging response — the successful one of least
        // leader robustness (cooperative; adversarial: any admissible one), or the
        // successful one of greatest follower robustness (antagonistic). An optimum at or
        // above the margin (resp. no successful response) means "no counterexample".
        let mut objective = Lin::default();
        let mut threshold: Option<Rat> = None;
        match self.kind {
            Kind::Cooperative | Kind::Adversarial => {
                match enc.robustness(&mut m, 1, &play, p.leader.nnf.core(), 0) {
                    Rob::PosInf => return Ok(EngineCheck::Valid),
                    Rob::NegInf => {}
                    Rob::Lin(e, _, _) => {
                        objective = e;
                        threshold = Some(margin.clone());
                    }
                }
            }
            Kind::Antagonistic => {
                if let Rob::Lin(e, _, _) =
                    enc.robustness(&mut m, 1, &play, p.follower.nnf.core(), 0)
                {
                    objective.add_scaled(&e, &-Rat::one());
                }
            }
        }
        let solved = self.run(&m, &objective, deadline, "verification")?;
        if let (Some(r), MilpStatus::Optimal) = (&threshold, &solved.status) {
            // the least leader robustness reaches the margin: HiGHS sees no response
            // below it; with strict atoms in φL, ρ ≥ r ≥ 0 does not imply φL, so ask
            // for a (successful) response that breaks φL itself
            if eval(&objective, &solved.values) >= *r {
                if needs_boolean_copy(p.leader.nnf.core()) {
                    return self.boolean_counterexample(plan, deadline);
                }
                return Ok(EngineCheck::Valid);
            }
        }
        Ok(self.response_or_valid(&solved, &uf))
    }

    /// `Valid` when no response exists, the response HiGHS found otherwise.
    fn response_or_valid(&self, solved: &Solved, uf: &[Vec<Lin>]) -> EngineCheck {
        match &solved.status {
            MilpStatus::Infeasible | MilpStatus::EncodingInfeasible => EngineCheck::Valid,
            MilpStatus::Optimal => self.follower_of(uf, &solved.values),
            other => EngineCheck::Unknown(format!("HiGHS: {}", other.as_str())),
        }
    }

    /// A follower sequence from HiGHS' values: exact, clamped into U_F's box (HiGHS may
    /// overshoot a bound by its tolerance; a candidate must be a real follower sequence).
    fn follower_of(&self, uf: &[Vec<Lin>], values: &[f64]) -> EngineCheck {
        let set = &self.p.follower_set;
        let raw: Sequence = uf
            .iter()
            .map(|row| row.iter().map(|u| eval(u, values)).collect())
            .collect();
        let c = crate::cegis::clamp(set, &raw);
        if crate::dynamics::input_violation(set, &c).is_some() {
            EngineCheck::Unknown("the MILP counterexample violates U_F's linear constraints".into())
        } else {
            EngineCheck::Counterexample(c)
        }
    }

    /// A (successful, for the cooperative kind) admissible response under which `φL`
    /// itself fails: a feasibility MILP.
    fn boolean_counterexample(
        &mut self,
        plan: &Sequence,
        deadline: Option<Instant>,
    ) -> Result<EngineCheck, MilpError> {
        let p = self.p;
        let (mut m, mut enc, uf, play) = self.response_model(plan)?;
        let l = enc.formula(&mut m, 1, &play, p.leader.nnf.core(), 0, None);
        m.require(l, false);
        let solved = self.run(&m, &Lin::default(), deadline, "verification")?;
        Ok(self.response_or_valid(&solved, &uf))
    }
}

/// `φL` itself, where the margin copy does not already imply it (`r ≥ 0`, no strict atom).
fn boolean(
    enc: &mut Encoder,
    m: &mut Model,
    play: usize,
    states: &[Vec<Lin>],
    leader: &Core,
) -> Ind {
    if needs_boolean_copy(leader) {
        enc.formula(m, play, states, leader, 0, None)
    } else {
        Ind::Const(true)
    }
}

fn negate(e: &Lin) -> Lin {
    let mut n = Lin::default();
    n.add_scaled(e, &-Rat::one());
    n
}

fn eval(e: &Lin, values: &[f64]) -> Rat {
    let mut v = e.constant.clone();
    for (x, c) in &e.terms {
        v += c * exact(values[*x]);
    }
    v
}

/// `a ≥ u` and `a ≥ −u`.
fn abs_rows(m: &mut Model, a: usize, u: &Lin) {
    let mut e = Lin::var(a);
    e.add_scaled(u, &-Rat::one());
    m.row(&e, Some(Rat::zero()), None);
    let mut e = Lin::var(a);
    e.add_scaled(u, &Rat::one());
    m.row(&e, Some(Rat::zero()), None);
}

impl Backend for MilpSynth<'_> {
    fn add_candidate(&mut self, c: &Sequence) {
        self.exact.add_candidate(c);
        self.candidates.push(c.clone());
    }

    fn solve(&mut self, deadline: Option<Instant>) -> Step {
        match self.synthesis(deadline) {
            Ok(s) => s,
            Err(e) => Step::Unknown(e.to_string()),
        }
    }

    fn engine_check(
        &mut self,
        plan: &Sequence,
        margin: &Rat,
        deadline: Option<Instant>,
    ) -> EngineCheck {
        match self.verification(plan, margin, deadline) {
            Ok(c) => c,
            Err(e) => EngineCheck::Unknown(e.to_string()),
        }
    }

    fn prove_bound(&self, _bound: &Rat, _deadline: Option<Instant>) -> Proof {
        // an MILP optimum is not a proof (docs/DESIGN.md §2)
        Proof::Unsupported
    }

    fn prove_margin(&self, _margin: &Rat, _deadline: Option<Instant>) -> Proof {
        Proof::Unsupported
    }

    fn polish(&self, _margin: &Rat, _deadline: Option<Instant>) -> Option<Sequence> {
        None
    }

    fn refinable(&self) -> bool {
        self.p.cost.norm == Norm::L2sq
    }

    fn refine_effort(&mut self, plan: &Sequence) {
        self.cuts.push(plan.clone());
    }

    fn lexicographic(&self) -> bool {
        false
    }

    fn engine(&self) -> &'static str {
        "milp"
    }

    fn tolerance(&self, loop_tolerance: &Rat) -> Rat {
        // HiGHS' optimum is within its gap and tolerances anyway; refining the l2sq cuts
        // below 10⁻⁶ buys nothing the exact cost (which is what is reported) does not say
        loop_tolerance
            .clone()
            .max(Rat::new(1.into(), 1_000_000.into()))
    }
}

impl crate::cegis::Cegis<'_> {
    /// Runs one kind with the MILP synthesis and verification steps (HiGHS), every
    /// plan they accept judged by the exact checker; also returns every MILP solved.
    pub fn run_milp(
        &mut self,
        kind: Kind,
        opts: &MilpOptions,
    ) -> Result<(crate::cegis::Outcome, Vec<Solve>), MilpError> {
        let backend = MilpSynth::new(self.problem(), kind, opts.clone())?;
        let (out, b) = self.drive(kind, backend);
        Ok((out, b.solves))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::int;

    #[test]
    fn atom_bounds_decide_constants_and_derive_m() {
        let opts = MilpOptions::default();
        let mut m = Model::new(&opts);
        let x = m.column(Some(int(-2)), Some(int(3)));
        // x + 5 ≥ 0 always: no binary
        let mut e = Lin::var(x);
        e.constant = int(5);
        assert_eq!(m.atom(&e, false), Ind::Const(true));
        // x − 4 ≥ 0 never
        let mut e = Lin::var(x);
        e.constant = int(-4);
        assert_eq!(m.atom(&e, false), Ind::Const(false));
        // x ≥ 0: a binary with M1 = 2, M0 = 3 + ε
        let z = m.atom(&Lin::var(x), false);
        assert!(matches!(z, Ind::Col(_)));
        assert_eq!(m.binaries(), 1);
        assert_eq!(m.rows.len(), 2);
        assert_eq!(m.rows[0].lo, Some(int(-2)));
    }

    #[test]
    fn solves_a_small_milp_and_respects_strictness() {
        // maximize x s.t. z = [x ≥ 1] must be false: x ≤ 1 − ε
        let opts = MilpOptions::default();
        let mut m = Model::new(&opts);
        let x = m.column(Some(int(0)), Some(int(5)));
        let mut e = Lin::var(x);
        e.constant = int(-1);
        let z = m.atom(&e, false);
        m.require(z, false);
        let mut obj = Lin::default();
        obj.add_scaled(&Lin::var(x), &-Rat::one());
        let s = m.solve(&obj, None, "t").unwrap();
        assert_eq!(s.status, MilpStatus::Optimal);
        assert!((s.values[x] - (1.0 - 1e-6)).abs() < 1e-8, "{:?}", s.values);
    }

    #[test]
    fn infeasible_is_reported_as_such() {
        let opts = MilpOptions::default();
        let mut m = Model::new(&opts);
        let x = m.column(Some(int(0)), Some(int(1)));
        let a = m.atom(&Lin::var(x), true); // x > 0
        let mut e = Lin::var(x);
        e.add_scaled(&Lin::constant(int(0)), &Rat::one());
        m.require(a, true);
        let mut neg = Lin::var(x);
        neg.add_scaled(&Lin::var(x), &-Rat::from_integer(2.into())); // −x ≥ 0
        let b = m.atom(&neg, false);
        m.require(b, true);
        let s = m.solve(&Lin::default(), None, "t").unwrap();
        assert_eq!(s.status, MilpStatus::Infeasible);
    }

    #[test]
    fn and_or_follow_their_children() {
        let opts = MilpOptions::default();
        let mut m = Model::new(&opts);
        let x = m.column(Some(int(-1)), Some(int(1)));
        let y = m.column(Some(int(-1)), Some(int(1)));
        let a = m.atom(&Lin::var(x), false);
        let b = m.atom(&Lin::var(y), false);
        let both = m.and(vec![a, b]);
        let either = m.or(vec![a, b]);
        m.require(either, true);
        m.require(both, false);
        // maximize x + y: one of them ≥ 0 (up to 1), the other ≤ −ε
        let mut obj = Lin::var(x);
        obj.add_scaled(&Lin::var(y), &Rat::one());
        let mut neg = Lin::default();
        neg.add_scaled(&obj, &-Rat::one());
        let s = m.solve(&neg, None, "t").unwrap();
        assert_eq!(s.status, MilpStatus::Optimal);
        assert!((s.objective + (1.0 - 1e-6)).abs() < 1e-7, "{}", s.objective);
    }
}
