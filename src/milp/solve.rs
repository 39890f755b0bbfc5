//! Handing a [`Model`] to HiGHS (in `f64`) and reading its answer back: the status,
//! the values, and their exact rational readings.

use std::time::Instant;

use num_traits::Zero;

use super::mps::write_mps;
use super::{MilpError, Model};
use crate::encode::Lin;
use crate::rational::Rat;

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
    /// Stopped by the interrupt callback: a SIGINT, or the watched run's deadline.
    Interrupted,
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
            MilpStatus::Interrupted => "interrupted".into(),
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

impl Model {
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
        let mut model = highs::Model::try_new(pb).map_err(|s| MilpError::Highs(words(&s)))?;
        model.make_quiet();
        let tol = self.opts.feasibility_tolerance;
        let set = |m: &mut highs::Model, k: &str, v: f64| {
            m.try_set_option(k, v)
                .map_err(|e| MilpError::Highs(format!("option {k}: {}", words(&e))))
        };
        set(&mut model, "primal_feasibility_tolerance", tol)?;
        set(&mut model, "mip_feasibility_tolerance", tol)?;
        set(&mut model, "mip_rel_gap", self.opts.mip_rel_gap)?;
        model
            .try_set_option("threads", 1)
            .map_err(|e| MilpError::Highs(format!("option threads: {}", words(&e))))?;
        if let Some(left) = crate::deadline::Deadline(deadline).highs_seconds() {
            set(&mut model, "time_limit", left)?;
        }
        if let Some(dir) = &self.opts.emit_mps {
            write_mps(&mut model, &dir.join(format!("{name}.mps")))?;
        }
        // read by HiGHS' interrupt callback until the solve returns
        let _watch = super::callback::install(&mut model, deadline)?;
        let solved = model.try_solve().map_err(|s| MilpError::Highs(words(&s)))?;
        use highs::HighsModelStatus as H;
        let status = match solved.status() {
            H::Optimal => MilpStatus::Optimal,
            H::Infeasible => MilpStatus::Infeasible,
            H::Unbounded => MilpStatus::Unbounded,
            H::UnboundedOrInfeasible => MilpStatus::UnboundedOrInfeasible,
            H::ReachedTimeLimit => MilpStatus::TimeLimit,
            H::ReachedInterrupt => MilpStatus::Interrupted,
            other => MilpStatus::Other(words(&other)),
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

/// `f64 → Rat`, exactly (every finite double is a dyadic rational).
pub(super) fn exact(x: f64) -> Rat {
    crate::rational::rational_from_f64(x).unwrap_or_else(Rat::zero)
}

/// The exact value of `e` at HiGHS' column values.
pub(super) fn eval(e: &Lin, values: &[f64]) -> Rat {
    let mut v = e.constant.clone();
    for (x, c) in &e.terms {
        v += c * exact(values[*x]);
    }
    v
}

/// A HiGHS status (a field-less enum of the `highs` crate, which has no `Display`) as
/// words for messages: `ReachedIterationLimit` → `reached iteration limit`.
fn words(status: &impl std::fmt::Debug) -> String {
    let name = format!("{status:?}"); // debug-ok: a field-less enum's name, made into words
    let mut out = String::new();
    for (i, ch) in name.chars().enumerate() {
        if ch.is_uppercase() && i > 0 {
            out.push(' ');
        }
        out.extend(ch.to_lowercase());
    }
    out
}
