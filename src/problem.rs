//! Problem files (docs/DESIGN.md §4): TOML text → a validated [`Problem`].
//!
//! A `Problem` can only be obtained through [`Problem::from_toml`] / [`Problem::load`],
//! which check everything the later stages rely on: matrix shapes agree with the named
//! variables, names are unique, bounds are non-empty (and finite for inputs), the
//! horizon is at least 1 and covers every spec, regions resolve without cycles, the
//! fallback sequence has the right shape and lies in `U_F`, the initial state lies in
//! the state bounds. Every error names the file, line and column, what was expected
//! and what was found.
//!
//! Decisions the contract leaves open (documented in README "Problem files"):
//! * `[system] c` (the affine term) is optional, zero by default.
//! * Bounds are per variable (`name = [lo, hi]`); a state variable without bounds is
//!   unbounded, and `"-inf"` / `"inf"` may stand for a missing end of a state bound.
//!   Every input needs finite bounds. Extra linear inequalities go in
//!   `[bounds] state_constraints`, `leader_constraints`, `follower_constraints`
//!   (lists of atoms such as `"x + y <= 10"` over the respective variables).
//! * `[cost]` is optional: effort weight 0 (norm `l1`), robustness weight 1.
//! * The horizon is at most [`MAX_HORIZON`].

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use num_traits::Zero;
use serde::Deserialize;
use sha2::{Digest, Sha256};
use thiserror::Error;
use toml::Spanned;

use crate::diag::{render, Location, Span};
use crate::rational::{format_rational, parse_rational, Rat};
use crate::stl::{self, Core, Formula, Nnf, Scope};

mod builder;
pub use builder::ProblemBuilder;

/// The largest horizon a problem may have.
pub const MAX_HORIZON: usize = 10_000;

/// What is wrong with a problem file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ProblemErrorKind {
    /// The file could not be read.
    #[error("cannot read the problem file: {0}")]
    Io(String),
    /// The text is not TOML, or not of the problem file's shape (missing or unknown keys,
    /// wrong value types), as the TOML reader reports it.
    #[error("{0}")]
    Toml(String),
    /// A number that is not an exact number.
    #[error("{0}")]
    Number(String),
    /// A matrix or vector of the wrong size.
    #[error("wrong shape: {0}")]
    Shape(String),
    /// A name used twice, or a name that cannot be used.
    #[error("{0}")]
    Name(String),
    /// Bounds that are empty, missing, or for an unknown variable.
    #[error("{0}")]
    Bounds(String),
    /// The horizon is out of range or shorter than a spec's horizon.
    #[error("{0}")]
    Horizon(String),
    /// A formula that does not parse.
    #[error("in formula: {0}")]
    Parse(String),
    /// A formula that does not resolve (unknown variable or region, cycle, empty range).
    #[error("{0}")]
    Resolve(String),
    /// The fallback sequence is malformed or leaves `U_F`.
    #[error("{0}")]
    Fallback(String),
    /// Any other inconsistency (initial state outside the bounds, bad cost).
    #[error("{0}")]
    Invalid(String),
}

/// An error in a problem file: what, where, and (optionally) what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProblemError {
    /// What went wrong.
    pub kind: ProblemErrorKind,
    /// Where.
    pub at: Location,
    /// What would have been accepted.
    pub help: Option<String>,
}

impl std::fmt::Display for ProblemError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}",
            render(&self.kind.to_string(), &self.at, self.help.as_deref())
        )
    }
}

impl std::error::Error for ProblemError {}

/// The effort norm of the cost (docs/DESIGN.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Norm {
    /// `Σ_t Σ_i |u_i[t]|`
    L1,
    /// `Σ_t max_i |u_i[t]|`
    Linf,
    /// `Σ_t Σ_i u_i[t]²`
    L2sq,
}

/// `J = effort_weight · effort(uL) − robustness_weight · ρ(φL)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// `w_e`
    pub effort_weight: Rat,
    /// The effort norm.
    pub norm: Norm,
    /// `w_r`
    pub robustness_weight: Rat,
}

/// One linear inequality `coefs · v + constant ≥ 0` (`> 0` when strict).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearConstraint {
    /// One coefficient per variable of the set.
    pub coefs: Vec<Rat>,
    /// The constant.
    pub constant: Rat,
    /// Strict inequality.
    pub strict: bool,
    /// The text it was written as.
    pub text: String,
}

/// A set of vectors given by a box (ends may be absent) and linear inequalities.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSet {
    /// Variable names, in order.
    pub names: Vec<String>,
    /// Lower end per variable (`None`: unbounded below).
    pub lower: Vec<Option<Rat>>,
    /// Upper end per variable (`None`: unbounded above).
    pub upper: Vec<Option<Rat>>,
    /// Extra inequalities.
    pub constraints: Vec<LinearConstraint>,
}

impl LinearSet {
    /// Whether no point satisfies the bounds and constraints (decided exactly by Z3;
    /// `unknown` counts as non-empty).
    pub fn is_empty(&self) -> bool {
        use num_traits::Zero;
        use z3::ast::Real;
        let num = |r: &Rat| Real::from_big_rational(r);
        let s = z3::Solver::new();
        let xs: Vec<Real> = (0..self.names.len())
            .map(|i| Real::new_const(format!("p{i}")))
            .collect();
        for (i, x) in xs.iter().enumerate() {
            if let Some(lo) = &self.lower[i] {
                s.assert(x.ge(num(lo)));
            }
            if let Some(hi) = &self.upper[i] {
                s.assert(x.le(num(hi)));
            }
        }
        for c in &self.constraints {
            let mut parts = vec![num(&c.constant)];
            for (k, x) in c.coefs.iter().zip(&xs) {
                if !k.is_zero() {
                    parts.push(Real::mul(&[num(k), x.clone()]));
                }
            }
            let e = Real::add(&parts);
            let zero = num(&Rat::zero());
            s.assert(if c.strict { e.gt(zero) } else { e.ge(zero) });
        }
        s.check() == z3::SatResult::Unsat
    }

    /// The first bound or constraint `v` violates, described, or `None` if `v` is in the set.
    pub fn violation(&self, v: &[Rat]) -> Option<String> {
        for (i, x) in v.iter().enumerate() {
            if let Some(lo) = &self.lower[i] {
                if x < lo {
                    return Some(format!(
                        "{} = {} is below its lower bound {}",
                        self.names[i],
                        format_rational(x),
                        format_rational(lo)
                    ));
                }
            }
            if let Some(hi) = &self.upper[i] {
                if x > hi {
                    return Some(format!(
                        "{} = {} is above its upper bound {}",
                        self.names[i],
                        format_rational(x),
                        format_rational(hi)
                    ));
                }
            }
        }
        for c in &self.constraints {
            let mut val = c.constant.clone();
            for (a, x) in c.coefs.iter().zip(v) {
                val += a * x;
            }
            let ok = if c.strict {
                val > Rat::zero()
            } else {
                val >= Rat::zero()
            };
            if !ok {
                return Some(format!("constraint `{}` is violated", c.text));
            }
        }
        None
    }

    /// Whether `v` is in the set.
    pub fn contains(&self, v: &[Rat]) -> bool {
        self.violation(v).is_none()
    }
}

/// A validated STL specification.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The text as written in the problem file.
    pub text: String,
    /// The parsed surface formula (spans into `text`).
    pub formula: Formula,
    /// Regions inlined, sugar removed.
    pub core: Core,
    /// Negation normal form of `core`.
    pub nnf: Nnf,
}

/// Where a problem came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Source {
    /// The file name as given (or `<memory>`).
    pub path: String,
    /// SHA-256 of the file's bytes, lowercase hex.
    pub sha256: String,
}

/// A validated problem. Built only by [`Problem::from_toml`] or [`Problem::load`] — or,
/// in code, by [`ProblemBuilder`], which goes through the same validation
/// (`non_exhaustive`: other crates cannot build one without validation).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Problem {
    /// Short name.
    pub name: String,
    /// Free text (the expected answer, for hand-checked problems).
    pub description: String,
    /// `N`: states `x[0..=N]`, inputs `u[0..N]`.
    pub horizon: usize,
    /// State variable names.
    pub state: Vec<String>,
    /// Leader input names.
    pub leader_inputs: Vec<String>,
    /// Follower input names.
    pub follower_inputs: Vec<String>,
    /// `A` (n × n).
    pub a: DMatrix<Rat>,
    /// `B_L` (n × m_L).
    pub b_leader: DMatrix<Rat>,
    /// `B_F` (n × m_F).
    pub b_follower: DMatrix<Rat>,
    /// `c` (n).
    pub c: DVector<Rat>,
    /// `x[0]` (n).
    pub initial: DVector<Rat>,
    /// `X`, required for `t = 1..N`.
    pub state_set: LinearSet,
    /// `U_L`.
    pub leader_set: LinearSet,
    /// `U_F`.
    pub follower_set: LinearSet,
    /// Named regions as parsed.
    pub regions: BTreeMap<String, Formula>,
    /// `φL`.
    pub leader: Spec,
    /// `φF`.
    pub follower: Spec,
    /// The follower's play when it has no successful response (N × m_F).
    pub fallback: Vec<Vec<Rat>>,
    /// The cost.
    pub cost: Cost,
    /// Provenance.
    pub source: Source,
}

// ---------------------------------------------------------------------------------
// Raw TOML shape

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum RawNum {
    Int(i64),
    /// The value is re-read from the source text (exactly), not taken from this f64.
    Float(#[allow(dead_code)] f64),
    Str(String),
}

type SNum = Spanned<RawNum>;
type SVec = Spanned<Vec<SNum>>;
type SMat = Spanned<Vec<SVec>>;
type SNames = Spanned<Vec<Spanned<String>>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    horizon: Spanned<i64>,
    system: RawSystem,
    bounds: Spanned<RawBounds>,
    #[serde(default)]
    regions: BTreeMap<String, Spanned<String>>,
    leader: RawSpec,
    follower: RawFollower,
    cost: Option<Spanned<RawCost>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawSystem {
    state: SNames,
    leader_inputs: SNames,
    #[serde(default = "empty_names")]
    follower_inputs: SNames,
    A: SMat,
    B_leader: SMat,
    B_follower: Option<SMat>,
    c: Option<SVec>,
    initial: SVec,
}

fn empty_names() -> SNames {
    Spanned::new(0..0, Vec::new())
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    #[serde(default)]
    state: BTreeMap<String, SVec>,
    #[serde(default)]
    leader: BTreeMap<String, SVec>,
    #[serde(default)]
    follower: BTreeMap<String, SVec>,
    #[serde(default)]
    state_constraints: Vec<Spanned<String>>,
    #[serde(default)]
    leader_constraints: Vec<Spanned<String>>,
    #[serde(default)]
    follower_constraints: Vec<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    spec: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFollower {
    spec: Spanned<String>,
    /// `"zero"` or a list of steps; read from a plain TOML value (spans cannot be
    /// kept inside an untagged enum), see [`Ctx::fallback_num`].
    fallback: Option<Spanned<toml::Value>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCost {
    effort: Option<Spanned<RawEffort>>,
    robustness_weight: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEffort {
    weight: SNum,
    #[serde(default = "default_norm")]
    norm: Spanned<String>,
}

fn default_norm() -> Spanned<String> {
    Spanned::new(0..0, "l1".to_string())
}

// ---------------------------------------------------------------------------------
// Validation

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

type PResult<T> = Result<T, ProblemError>;

impl Ctx<'_> {
    fn err(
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

    fn num(&self, n: &SNum) -> PResult<Rat> {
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
    fn fallback_num(&self, v: &toml::Value, span: Range<usize>) -> PResult<Rat> {
        let parsed = match v {
            toml::Value::Integer(i) => Ok(Rat::from_integer((*i).into())),
            toml::Value::Float(f) => parse_rational(&format!("{f}")),
            toml::Value::String(s) => parse_rational(s),
            other => Err(crate::rational::RationalError::Malformed(other.to_string())),
        };
        parsed.map_err(|e| self.err(ProblemErrorKind::Number(e.to_string()), span, None))
    }

    fn vector(&self, v: &SVec, len: usize, what: &str) -> PResult<Vec<Rat>> {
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

    fn matrix(&self, m: &SMat, rows: usize, cols: usize, what: &str) -> PResult<DMatrix<Rat>> {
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

    fn names(&self, n: &SNames, seen: &mut BTreeMap<String, Range<usize>>) -> PResult<Vec<String>> {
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

    fn formula_err(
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

    fn parse_formula(&self, s: &Spanned<String>) -> PResult<Formula> {
        stl::parse(s.get_ref()).map_err(|e| {
            self.formula_err(s, ProblemErrorKind::Parse(e.kind.to_string()), e.span, None)
        })
    }

    fn set(
        &self,
        names: &[String],
        bounds: &BTreeMap<String, SVec>,
        constraints: &[Spanned<String>],
        what: &str,
        table_span: Range<usize>,
        need_finite: bool,
    ) -> PResult<LinearSet> {
        let mut lower = vec![None; names.len()];
        let mut upper = vec![None; names.len()];
        for (name, v) in bounds {
            let Some(i) = names.iter().position(|n| n == name) else {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "bounds for `{name}`, which is not a {what} variable"
                    )),
                    v.span(),
                    Some(format!("{what} variables: {}", names.join(", "))),
                ));
            };
            if v.get_ref().len() != 2 {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "bounds of `{name}` have {} entries, expected [lower, upper]",
                        v.get_ref().len()
                    )),
                    v.span(),
                    None,
                ));
            }
            let end = |k: usize, inf: &str| -> PResult<Option<Rat>> {
                let n = &v.get_ref()[k];
                if let RawNum::Str(s) = n.get_ref() {
                    if s.trim() == inf && !need_finite {
                        return Ok(None);
                    }
                }
                self.num(n).map(Some)
            };
            let lo = end(0, "-inf")?;
            let hi = end(1, "inf")?;
            if let (Some(l), Some(h)) = (&lo, &hi) {
                if l > h {
                    return Err(self.err(
                        ProblemErrorKind::Bounds(format!(
                            "the bounds of `{name}` are empty: lower {} exceeds upper {}",
                            format_rational(l),
                            format_rational(h)
                        )),
                        v.span(),
                        Some("write [lower, upper] with lower <= upper".into()),
                    ));
                }
            }
            lower[i] = lo;
            upper[i] = hi;
        }
        if need_finite {
            if let Some(i) = (0..names.len()).find(|&i| lower[i].is_none()) {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "the {what} input `{}` has no bounds",
                        names[i]
                    )),
                    table_span,
                    Some(format!(
                        "every input needs finite bounds, e.g. {} = [-1, 1] under [bounds] {what}",
                        names[i]
                    )),
                ));
            }
        }
        let scope = Scope {
            vars: names.to_vec(),
            regions: BTreeMap::new(),
        };
        let mut cons = Vec::new();
        for s in constraints {
            let f = self.parse_formula(s)?;
            let core = stl::resolve(&f, &scope).map_err(|e| {
                self.formula_err(
                    s,
                    ProblemErrorKind::Resolve(e.kind.to_string()),
                    e.span,
                    None,
                )
            })?;
            let mut atoms = Vec::new();
            if !flatten_atoms(&core, &mut atoms) {
                return Err(self.err(
                    ProblemErrorKind::Bounds(format!(
                        "`{}` is not a conjunction of linear inequalities",
                        s.get_ref()
                    )),
                    s.span(),
                    Some("write constraints such as \"x + y <= 10\"".into()),
                ));
            }
            for (mu, strict) in atoms {
                cons.push(LinearConstraint {
                    coefs: mu.coefs,
                    constant: mu.constant,
                    strict,
                    text: s.get_ref().clone(),
                });
            }
        }
        let set = LinearSet {
            names: names.to_vec(),
            lower,
            upper,
            constraints: cons,
        };
        if !constraints.is_empty() && set.is_empty() {
            let first = constraints[0].span();
            let last = constraints[constraints.len() - 1].span();
            return Err(self.err(
                ProblemErrorKind::Bounds(format!(
                    "the {what} set {} is empty: no point satisfies its bounds and constraints",
                    match what {
                        "leader" => "U_L",
                        "follower" => "U_F",
                        _ => "X",
                    }
                )),
                first.start..last.end,
                Some(format!(
                    "a {what} set must contain a point (check the signs of the constraints)"
                )),
            ));
        }
        Ok(set)
    }
}

/// Whether some atom of `c` has a non-zero coefficient on a state variable.
fn mentions_state(c: &Core) -> bool {
    match c {
        Core::True | Core::False => false,
        Core::Atom { mu, .. } => !mu.is_constant(),
        Core::Not(f) | Core::Eventually(_, f) | Core::Always(_, f) => mentions_state(f),
        Core::And(fs) | Core::Or(fs) => fs.iter().any(mentions_state),
        Core::Until(_, f, g) | Core::Release(_, f, g) => mentions_state(f) || mentions_state(g),
    }
}

fn flatten_atoms(c: &Core, out: &mut Vec<(stl::Affine, bool)>) -> bool {
    match c {
        Core::Atom { mu, strict } => {
            out.push((mu.clone(), *strict));
            true
        }
        Core::And(fs) => fs.iter().all(|f| flatten_atoms(f, out)),
        Core::True => true,
        _ => false,
    }
}

impl Problem {
    /// Reads and validates a problem file.
    pub fn load(path: &Path) -> Result<Problem, ProblemError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ProblemError {
            kind: ProblemErrorKind::Io(e.to_string()),
            at: Location::file_only(&name),
            help: None,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ProblemError {
            kind: ProblemErrorKind::Io(format!("the file is not UTF-8 text ({e})")),
            at: Location::file_only(&name),
            help: None,
        })?;
        Problem::from_toml(&name, &text)
    }

    /// Validates problem-file text; `file` names it in errors.
    pub fn from_toml(file: &str, text: &str) -> Result<Problem, ProblemError> {
        let cx = Ctx { file, text };
        let raw: RawProblem = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            cx.err(
                ProblemErrorKind::Toml(e.message().trim().to_string()),
                span,
                Some("see README \"Problem files\" for the expected keys".into()),
            )
        })?;
        let sha256 = {
            let mut h = Sha256::new();
            h.update(text.as_bytes());
            h.finalize().iter().map(|b| format!("{b:02x}")).collect()
        };

        // Horizon
        let h = *raw.horizon.get_ref();
        if h < 1 || h as u64 > MAX_HORIZON as u64 {
            return Err(cx.err(
                ProblemErrorKind::Horizon(format!("horizon {h} is out of range")),
                raw.horizon.span(),
                Some(format!("expected 1 <= horizon <= {MAX_HORIZON}")),
            ));
        }
        let horizon = h as usize;

        // Names and shapes
        let sys = &raw.system;
        let mut seen = BTreeMap::new();
        let state = cx.names(&sys.state, &mut seen)?;
        let leader_inputs = cx.names(&sys.leader_inputs, &mut seen)?;
        let follower_inputs = cx.names(&sys.follower_inputs, &mut seen)?;
        if state.is_empty() {
            return Err(cx.err(
                ProblemErrorKind::Shape("the state has no variables".into()),
                sys.state.span(),
                Some("expected e.g. state = [\"x\", \"v\"]".into()),
            ));
        }
        let (n, ml, mf) = (state.len(), leader_inputs.len(), follower_inputs.len());
        let a = cx.matrix(&sys.A, n, n, "A")?;
        let b_leader = cx.matrix(&sys.B_leader, n, ml, "B_leader")?;
        let b_follower = match &sys.B_follower {
            Some(m) => cx.matrix(m, n, mf, "B_follower")?,
            None if mf == 0 => DMatrix::from_element(n, 0, Rat::zero()),
            None => {
                return Err(cx.err(
                    ProblemErrorKind::Shape("B_follower is missing".into()),
                    sys.follower_inputs.span(),
                    Some("a problem with follower inputs needs [system] B_follower".into()),
                ))
            }
        };
        let c = match &sys.c {
            Some(v) => DVector::from_vec(cx.vector(v, n, "c")?),
            None => DVector::from_element(n, Rat::zero()),
        };
        let initial = DVector::from_vec(cx.vector(&sys.initial, n, "initial")?);

        // Bounds
        let b = raw.bounds.get_ref();
        let bspan = raw.bounds.span();
        let state_set = cx.set(
            &state,
            &b.state,
            &b.state_constraints,
            "state",
            bspan.clone(),
            false,
        )?;
        let leader_set = cx.set(
            &leader_inputs,
            &b.leader,
            &b.leader_constraints,
            "leader",
            bspan.clone(),
            true,
        )?;
        let follower_set = cx.set(
            &follower_inputs,
            &b.follower,
            &b.follower_constraints,
            "follower",
            bspan.clone(),
            true,
        )?;
        if let Some(v) = state_set.violation(initial.as_slice()) {
            return Err(cx.err(
                ProblemErrorKind::Invalid(format!(
                    "the initial state is outside the state bounds: {v}"
                )),
                sys.initial.span(),
                None,
            ));
        }

        // Regions
        let mut regions = BTreeMap::new();
        for (name, text) in &raw.regions {
            if seen.contains_key(name) || stl::is_reserved(name) {
                return Err(cx.err(
                    ProblemErrorKind::Name(format!(
                        "region name `{name}` clashes with a variable name or keyword"
                    )),
                    text.span(),
                    None,
                ));
            }
            regions.insert(name.clone(), cx.parse_formula(text)?);
        }
        let scope = Scope {
            vars: state.clone(),
            regions: regions.clone(),
        };
        let resolve = |s: &Spanned<String>, f: &Formula| -> PResult<Core> {
            stl::resolve(f, &scope).map_err(|e| {
                let (src, help) = match &e.region {
                    Some(r) => (&raw.regions[r], Some(format!("in region `{r}`"))),
                    None => (s, None),
                };
                cx.formula_err(
                    src,
                    ProblemErrorKind::Resolve(e.kind.to_string()),
                    e.span,
                    help,
                )
            })
        };
        for (name, f) in &regions {
            resolve(&raw.regions[name], f)?;
        }

        // Specs
        let spec = |s: &Spanned<String>, who: &str| -> PResult<Spec> {
            let formula = cx.parse_formula(s)?;
            let core = resolve(s, &formula)?;
            if core.horizon() > horizon {
                return Err(cx.err(
                    ProblemErrorKind::Horizon(format!(
                        "the {who} spec looks {} steps ahead, but the horizon is {horizon}",
                        core.horizon()
                    )),
                    s.span(),
                    Some(format!(
                        "expected horizon >= {} (or shorter time windows)",
                        core.horizon()
                    )),
                ));
            }
            let nnf = stl::nnf(&core);
            if who == "leader" && nnf.is_constant() {
                return Err(cx.err(
                    ProblemErrorKind::Invalid(format!(
                        "the leader spec is equivalent to `{}`: it constrains nothing a plan could change",
                        if matches!(nnf.core(), Core::True) { "true" } else { "false" }
                    )),
                    s.span(),
                    Some("write a leader spec that mentions the state, e.g. \"F[0,5] x >= 1\"".into()),
                ));
            }
            if who == "leader" && !mentions_state(nnf.core()) {
                return Err(cx.err(
                    ProblemErrorKind::Invalid(
                        "the leader spec mentions no state variable: its truth and robustness are constants that no plan could change".into(),
                    ),
                    s.span(),
                    Some("write a leader spec that mentions the state, e.g. \"F[0,5] x >= 1\"".into()),
                ));
            }
            Ok(Spec {
                text: s.get_ref().clone(),
                formula,
                core,
                nnf,
            })
        };
        let leader = spec(&raw.leader.spec, "leader")?;
        let follower = spec(&raw.follower.spec, "follower")?;

        // Fallback
        let zero = || vec![vec![Rat::zero(); mf]; horizon];
        let fallback = match &raw.follower.fallback {
            None => zero(),
            Some(fb) => match fb.get_ref() {
                toml::Value::String(w) if w == "zero" => zero(),
                toml::Value::Array(rows) => {
                    if rows.len() != horizon {
                        return Err(cx.err(
                            ProblemErrorKind::Fallback(format!(
                                "the fallback has {} steps, expected {horizon} (one per time step 0..{})",
                                rows.len(),
                                horizon - 1
                            )),
                            fb.span(),
                            None,
                        ));
                    }
                    let mut seq = Vec::new();
                    for (t, row) in rows.iter().enumerate() {
                        let cells = match row {
                            toml::Value::Array(c) if c.len() == mf => c,
                            _ => {
                                return Err(cx.err(
                                    ProblemErrorKind::Fallback(format!(
                                        "fallback step {t} must be a list of {mf} numbers ({})",
                                        follower_inputs.join(", ")
                                    )),
                                    fb.span(),
                                    None,
                                ))
                            }
                        };
                        let mut v = Vec::new();
                        for c in cells {
                            v.push(cx.fallback_num(c, fb.span())?);
                        }
                        seq.push(v);
                    }
                    seq
                }
                other => {
                    let shown = match other {
                        toml::Value::String(w) => w.clone(),
                        v => v.to_string(),
                    };
                    return Err(cx.err(
                        ProblemErrorKind::Fallback(format!("unknown fallback `{shown}`")),
                        fb.span(),
                        Some(format!("expected \"zero\" or a list of {horizon} follower inputs, each of {mf} numbers")),
                    ));
                }
            },
        };
        for (t, u) in fallback.iter().enumerate() {
            if let Some(v) = follower_set.violation(u) {
                let span = raw.follower.fallback.as_ref().map_or(0..0, |f| f.span());
                return Err(cx.err(
                    ProblemErrorKind::Fallback(format!("fallback step {t} is outside U_F: {v}")),
                    span,
                    None,
                ));
            }
        }

        // Cost
        let mut cost = Cost {
            effort_weight: Rat::zero(),
            norm: Norm::L1,
            robustness_weight: Rat::from_integer(1.into()),
        };
        if let Some(rc) = &raw.cost {
            if let Some(e) = &rc.get_ref().effort {
                cost.effort_weight = cx.num(&e.get_ref().weight)?;
                let norm = &e.get_ref().norm;
                cost.norm = match norm.get_ref().as_str() {
                    "l1" => Norm::L1,
                    "linf" => Norm::Linf,
                    "l2sq" => Norm::L2sq,
                    other => {
                        return Err(cx.err(
                            ProblemErrorKind::Invalid(format!("unknown effort norm `{other}`")),
                            norm.span(),
                            Some("expected \"l1\", \"linf\" or \"l2sq\"".into()),
                        ))
                    }
                };
                if cost.effort_weight < Rat::zero() {
                    return Err(cx.err(
                        ProblemErrorKind::Invalid("the effort weight is negative".into()),
                        e.get_ref().weight.span(),
                        Some("expected a weight >= 0".into()),
                    ));
                }
            }
            if let Some(w) = &rc.get_ref().robustness_weight {
                cost.robustness_weight = cx.num(w)?;
                if cost.robustness_weight < Rat::zero() {
                    return Err(cx.err(
                        ProblemErrorKind::Invalid("the robustness weight is negative".into()),
                        w.span(),
                        Some("expected a weight >= 0".into()),
                    ));
                }
            }
        }

        Ok(Problem {
            name: raw.name.get_ref().clone(),
            description: raw.description.clone(),
            horizon,
            state,
            leader_inputs,
            follower_inputs,
            a,
            b_leader,
            b_follower,
            c,
            initial,
            state_set,
            leader_set,
            follower_set,
            regions,
            leader,
            follower,
            fallback,
            cost,
            source: Source {
                path: file.to_string(),
                sha256,
            },
        })
    }

    /// The names a formula over this problem may use.
    pub fn scope(&self) -> Scope {
        Scope {
            vars: self.state.clone(),
            regions: self.regions.clone(),
        }
    }

    /// Parses and resolves a formula written against this problem (e.g. `--formula`).
    pub fn formula(&self, text: &str) -> Result<Core, ProblemError> {
        let here = |kind, span: Span| ProblemError {
            kind,
            at: Location::of("<formula>", text, span),
            help: None,
        };
        let f = stl::parse(text)
            .map_err(|e| here(ProblemErrorKind::Parse(e.kind.to_string()), e.span))?;
        stl::resolve(&f, &self.scope()).map_err(|e| {
            let mut err = here(ProblemErrorKind::Resolve(e.kind.to_string()), e.span);
            if let Some(r) = e.region {
                err.at = Location::file_only(&self.source.path);
                err.help = Some(format!("in region `{r}`"));
            }
            err
        })
    }

    /// An upper bound on the robustness any trajectory in the state bounds can give `f`
    /// (at least 0), by structure: an atom's largest value on the state box; for a
    /// conjunction, also half the largest value of the sum of any two of its atoms (an
    /// interval's `x ≥ a ∧ x ≤ b` gives `(b − a)/2`); a disjunction's largest; a temporal
    /// operator's operand (the box is the same at every step, and the initial state lies
    /// in it). `None` when no finite bound follows (an atom on an unbounded state under
    /// every branch). Keeps margin optimizations bounded: Z3's `max r` over case 1 at
    /// horizon 50 took 49 s with the loose cap 10 and about 4 s with the cap 1.
    pub fn robustness_cap(&self, f: &Core) -> Option<Rat> {
        self.cap(f).map(|c| c.max(Rat::zero()))
    }

    /// [`Problem::robustness_cap`] without the floor at 0 (`None` = unbounded). `False`
    /// has robustness −∞; it is read as any finite value below its siblings.
    fn cap(&self, f: &Core) -> Option<Rat> {
        let max_on_box = |mu: &stl::Affine| -> Option<Rat> {
            let mut m = mu.constant.clone();
            for (i, c) in mu.coefs.iter().enumerate() {
                if c.is_zero() {
                    continue;
                }
                let end = if c > &Rat::zero() {
                    &self.state_set.upper[i]
                } else {
                    &self.state_set.lower[i]
                };
                m += c * end.as_ref()?;
            }
            Some(m)
        };
        let min = |a: Option<Rat>, b: Option<Rat>| match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, None) => a,
            (None, b) => b,
        };
        match f {
            Core::Atom { mu, .. } => max_on_box(mu),
            Core::True => None,
            // no trajectory satisfies it: any bound is sound; 0 keeps the floor
            Core::False => Some(Rat::zero()),
            Core::And(fs) => {
                let atoms: Vec<&stl::Affine> = fs
                    .iter()
                    .filter_map(|g| match g {
                        Core::Atom { mu, .. } => Some(mu),
                        _ => None,
                    })
                    .collect();
                let mut cap: Option<Rat> = None;
                for g in fs {
                    cap = min(cap, self.cap(g));
                }
                // min(μ_i, μ_j) ≤ (μ_i + μ_j)/2 ≤ max over the box of (μ_i + μ_j)/2
                for (k, a) in atoms.iter().enumerate() {
                    for b in &atoms[k + 1..] {
                        let sum = stl::Affine {
                            coefs: a.coefs.iter().zip(&b.coefs).map(|(x, y)| x + y).collect(),
                            constant: &a.constant + &b.constant,
                        };
                        cap = min(
                            cap,
                            max_on_box(&sum).map(|m| m / Rat::from_integer(2.into())),
                        );
                    }
                }
                cap
            }
            // (empty: `false`, the floor)
            Core::Or(fs) => fs
                .iter()
                .try_fold(Rat::zero(), |cap, g| Some(cap.max(self.cap(g)?))),
            // not in negation normal form; only atoms are bounded here
            Core::Not(g) => match &**g {
                Core::Atom { mu, .. } => max_on_box(&mu.neg()),
                _ => None,
            },
            Core::Eventually(_, g) | Core::Always(_, g) => self.cap(g),
            // ρ(φ U ψ) ≤ ρ(ψ) somewhere; ρ(φ R ψ) ≤ max(ρ(φ), ρ(ψ))
            Core::Until(_, _, b) => self.cap(b),
            Core::Release(_, a, b) => Some(self.cap(a)?.max(self.cap(b)?)),
        }
    }

    /// Number of state variables.
    pub fn n(&self) -> usize {
        self.state.len()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::rational::rat;
    use crate::stl::nnf;

    /// The paper's case 1 (`problems/paper/double_integrator.toml`), for unit tests.
    pub(crate) fn case1() -> Problem {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/paper/double_integrator.toml"
        );
        Problem::load(Path::new(path)).expect("case 1 loads")
    }

    #[test]
    fn robustness_cap_reads_intervals_as_half_widths() {
        let p = case1();
        // A1..A3 are 2 wide on both axes: ρ ≤ 1 (the atoms' own largest value on the
        // state box [0, 10] would allow 10)
        assert_eq!(p.robustness_cap(p.leader.nnf.core()), Some(rat(1, 1)));
        // B1's y range [6.5, 8] is the narrowest interval: 3/4
        assert_eq!(p.robustness_cap(p.follower.nnf.core()), Some(rat(3, 4)));
        // an atom alone, a disjunction (its widest branch), and an unbounded-above `True`
        let f = |s: &str| nnf(&p.formula(s).expect("parses"));
        assert_eq!(p.robustness_cap(f("x >= 4").core()), Some(rat(6, 1)));
        assert_eq!(
            p.robustness_cap(f("x in [1, 2] | G[0,3] y in [0, 4]").core()),
            Some(rat(2, 1))
        );
        assert_eq!(
            p.robustness_cap(f("x >= 4 & y <= 1").core()),
            Some(rat(1, 1))
        );
        assert_eq!(p.robustness_cap(f("true").core()), None);
        // the floor at 0: no trajectory in the box gets above −1, the cap says 0
        assert_eq!(p.robustness_cap(f("x >= 11").core()), Some(rat(0, 1)));
    }
}
