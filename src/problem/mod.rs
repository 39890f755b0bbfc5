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

use nalgebra::{DMatrix, DVector};

use crate::diag::{Location, Span};
use crate::rational::Rat;
use crate::stl::{self, Core, Formula, Nnf, Scope};

mod bounds;
mod builder;
mod cap;
mod conjuncts;
mod context;
mod error;
mod load;
mod raw;
mod sets;
mod shown;
mod specs;

pub use builder::ProblemBuilder;
pub use conjuncts::Window;
pub use error::{ProblemError, ProblemErrorKind, ProblemWarning};
pub use sets::{LinearConstraint, LinearSet};
pub use shown::{ParsedProblem, ParsedRegion, ParsedSpec, WarningOut};

/// The largest horizon a problem may have.
pub const MAX_HORIZON: usize = 10_000;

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

/// When the fallback play must stay in `X` (`[follower] fallback_admissibility`,
/// docs/DESIGN.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FallbackAdmissibility {
    /// Always: every plan must keep the fallback play admissible (the default).
    #[default]
    Always,
    /// Only when the fallback is played (no successful response exists): the paper's
    /// own formulation, where a cooperative plan's fallback play may leave `X`.
    WhenPlayed,
}

impl FallbackAdmissibility {
    /// The problem file's (and the certificate's) spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            FallbackAdmissibility::Always => "always",
            FallbackAdmissibility::WhenPlayed => "when-played",
        }
    }

    /// Whether a plan that has successful responses must still keep the fallback play in
    /// `X` (a plan without them always must: its fallback is played).
    pub fn always(self) -> bool {
        self == FallbackAdmissibility::Always
    }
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
    /// Named regions as written (the text the spans of `regions` point into).
    pub region_texts: BTreeMap<String, String>,
    /// `φL`.
    pub leader: Spec,
    /// `φF`.
    pub follower: Spec,
    /// The follower's play when it has no successful response (N × m_F).
    pub fallback: Vec<Vec<Rat>>,
    /// When the fallback play must be admissible.
    pub fallback_admissibility: FallbackAdmissibility,
    /// The cost.
    pub cost: Cost,
    /// Provenance.
    pub source: Source,
    /// What in the file is accepted but may not say what was meant (docs/DESIGN.md §4):
    /// every command that loads the problem prints these on stderr.
    pub warnings: Vec<ProblemWarning>,
}

impl Problem {
    /// The names a formula over this problem may use.
    pub fn scope(&self) -> Scope {
        Scope {
            vars: self.state.clone(),
            regions: self.regions.clone(),
        }
    }

    /// Parses and resolves a formula written against this problem (e.g. `--formula`).
    pub fn formula(&self, text: &str) -> Result<Core, ProblemError> {
        self.formula_with_warnings(text).map(|(core, _)| core)
    }

    /// [`Problem::formula`], with the warnings about its text (located in `<formula>`).
    pub fn formula_with_warnings(
        &self,
        text: &str,
    ) -> Result<(Core, Vec<ProblemWarning>), ProblemError> {
        let here = |kind, span: Span| ProblemError {
            kind,
            at: Location::of("<formula>", text, span),
            help: None,
        };
        let declared = |n: &str| self.state.iter().any(|v| v == n) || self.regions.contains_key(n);
        let parsed = stl::parse_with(text, &declared)
            .map_err(|e| here(ProblemErrorKind::Parse(e.kind.to_string()), e.span))?;
        let warnings = parsed
            .warnings
            .iter()
            .map(|w| context::formula_warning(&w.kind, Location::of("<formula>", text, w.span)))
            .collect();
        let f = parsed.formula;
        let core = stl::resolve(&f, &self.scope()).map_err(|e| {
            let mut err = here(ProblemErrorKind::Resolve(e.kind.to_string()), e.span);
            if let Some(r) = e.region {
                err.at = Location::file_only(&self.source.path);
                err.help = Some(format!("in region `{r}`"));
            }
            err
        })?;
        Ok((core, warnings))
    }

    /// Number of state variables.
    pub fn n(&self) -> usize {
        self.state.len()
    }

    /// Plain STL synthesis: no follower inputs and the follower's spec `true` (or no
    /// `[follower]` table). The one play is the plan's own; a plan is valid when that
    /// play stays in X and meets `φL`, so only the cooperative kind can have plans (its
    /// fallback play is the same play: an antagonistic plan would need it both outside
    /// and inside X). docs/DECISIONS.md "Plain synthesis".
    pub fn is_plain(&self) -> bool {
        self.follower_inputs.is_empty() && matches!(self.follower.nnf.core(), Core::True)
    }

    /// The same problem with the leader's robustness raised by `c` (every atom of `φL`
    /// shifted, [`stl::raised`]): a plan's worst-case robustness there is its own plus
    /// `c`, its cost its own minus `w_r·c`. What `synth --least-violating` solves.
    pub fn with_leader_raised(&self, c: &Rat) -> Problem {
        let mut p = self.clone();
        let core = stl::raised(&self.leader.core, c);
        p.leader.nnf = stl::nnf(&core);
        p.leader.core = core;
        p
    }
}

#[cfg(test)]
pub(crate) mod tests;
