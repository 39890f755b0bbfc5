//! The words every engine shares: its name ([`EngineName`]) and why a synthesis run of
//! one kind stopped ([`Stop`]), whichever engine ran it (the CEGIS loop over Z3 or
//! HiGHS, or the exists-forall engine): one set of words for the certificate, the
//! summary and the exit code.

use serde::{Deserialize, Serialize};

/// Which engine produced a certificate (its `engine` field).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EngineName {
    /// The CEGIS loop over Z3's relaxation.
    Cegis,
    /// The CEGIS loop over the big-M MILP (HiGHS).
    Milp,
    /// The exists-forall engine.
    Qe,
    /// No synthesis: `stackstl check` judged a given plan.
    Check,
}

impl EngineName {
    /// The certificate's spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            EngineName::Cegis => "cegis",
            EngineName::Milp => "milp",
            EngineName::Qe => "qe",
            EngineName::Check => "check",
        }
    }
}

impl std::fmt::Display for EngineName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stop {
    /// A certified plan whose cost meets the proven bound (within the tolerance).
    Optimal,
    /// A certified plan; the proven bound leaves a gap the engine cannot close (the
    /// lexicographic fallback, or the effort approximation at its limit).
    Gap,
    /// The exists-forall engine's margin bracket is narrower than its precision.
    Converged,
    /// No plan of this kind exists (proven).
    NoPlan,
    /// The iteration limit was reached.
    IterationLimit,
    /// A plan is certified, and neither its cost nor the relaxation's bound improved in
    /// this many iterations (`Cegis::with_patience`).
    Stalled(usize),
    /// The wall-clock limit was reached.
    Timeout,
    /// Interrupted (SIGINT; [`crate::interrupt`]).
    Interrupted,
    /// Stopped at the memory limit ([`crate::interrupt::memory_limit`]).
    MemoryLimit,
    /// A solver answered `unknown`.
    SolverUnknown(String),
    /// The engine claimed a plan valid and the exact checker refuted it (MILP engine
    /// without `--repair`, or a `sat` answer of the exists-forall engine): a soundness
    /// disagreement, reported, never hidden.
    Refuted(String),
    /// The engine's "no plan" is disputed: the MILP claimed its synthesis step infeasible
    /// and the exact relaxation over the same candidates has a plan, or another solver
    /// route answered `sat` to the exists-forall formula a procedure called unsat.
    Disputed(String),
}

impl Stop {
    /// The certificate's spelling (`alternatives.<kind>.stop`, the reasons).
    pub fn text(&self) -> String {
        match self {
            Stop::Optimal => "optimal".into(),
            Stop::NoPlan => "no-plan".into(),
            Stop::Gap => "gap".into(),
            Stop::Converged => "converged".into(),
            Stop::IterationLimit => "iteration-limit".into(),
            Stop::Stalled(k) => format!("stalled: no better cost or bound in {k} iteration(s)"),
            Stop::Timeout => "timeout".into(),
            Stop::Interrupted => "interrupted".into(),
            Stop::MemoryLimit => "memory-limit".into(),
            Stop::SolverUnknown(w) => format!("solver-unknown: {w}"),
            Stop::Refuted(w) => format!("refuted-by-exact-check: {w}"),
            Stop::Disputed(w) => format!("infeasibility-disputed: {w}"),
        }
    }

    /// The one reading of a solver's `unknown`: a requested stop (`requested`: the
    /// interrupt's or the memory limit's, [`Stop::requested`]), the deadline's
    /// (`expired`: at or near it, `Deadline::near`), or the solver's own `why`.
    pub fn of_unknown(requested: Option<Stop>, expired: bool, why: impl Into<String>) -> Stop {
        if let Some(stop) = requested {
            stop
        } else if expired {
            Stop::Timeout
        } else {
            Stop::SolverUnknown(why.into())
        }
    }

    /// The stop a request means (`crate::interrupt::requested`): the memory limit's when
    /// `over_memory`, else the user's interrupt.
    pub fn requested(over_memory: bool) -> Stop {
        if over_memory {
            Stop::MemoryLimit
        } else {
            Stop::Interrupted
        }
    }

    /// Whether the run ended without an answer of its own: the deadline, the interrupt,
    /// the memory limit, or a solver's `unknown`.
    pub fn unanswered(&self) -> bool {
        matches!(
            self,
            Stop::Timeout | Stop::Interrupted | Stop::MemoryLimit | Stop::SolverUnknown(_)
        )
    }
}
