//! A Z3 session for one check: the deadline, the query count, optional SMT-LIB2 dumps.

use std::path::PathBuf;
use std::time::Instant;

use z3::ast::{Bool, Real};
use z3::{Model, Params, SatResult, Solver};

use super::CheckError;

/// A solver's answer to one query.
pub(super) enum Answer {
    Sat(Model),
    Unsat,
    Unknown(String),
}

/// A Z3 session for one check: deadline, query count, optional SMT-LIB2 dumps.
pub(super) struct Session {
    pub(super) deadline: Option<Instant>,
    pub(super) queries: usize,
    pub(super) emit: Option<PathBuf>,
}

impl Session {
    fn params(&self) -> Option<Params> {
        let mut p = Params::new();
        if let Some(ms) = crate::deadline::Deadline(self.deadline).z3_ms() {
            p.set_u32("timeout", ms);
        }
        Some(p)
    }

    fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d) || crate::interrupt::requested()
    }

    fn why_stopped(&self) -> String {
        if crate::interrupt::requested() {
            "interrupted".into()
        } else {
            "timeout".into()
        }
    }

    pub(super) fn solve(&mut self, name: &str, facts: &[Bool]) -> Result<Answer, CheckError> {
        if self.expired() {
            return Ok(Answer::Unknown(self.why_stopped()));
        }
        let s = Solver::new();
        if let Some(p) = self.params() {
            s.set_params(&p);
        }
        for f in facts {
            s.assert(f);
        }
        self.queries += 1;
        self.dump(name, &s)?;
        Ok(match s.check() {
            SatResult::Sat => match s.get_model() {
                Some(m) => Answer::Sat(m),
                None => Answer::Unknown("no model".into()),
            },
            SatResult::Unsat => Answer::Unsat,
            SatResult::Unknown => {
                Answer::Unknown(s.get_reason_unknown().unwrap_or_else(|| "unknown".into()))
            }
        })
    }

    pub(super) fn minimize(
        &mut self,
        facts: &[Bool],
        objective: &Real,
    ) -> Result<Answer, CheckError> {
        if self.expired() {
            return Ok(Answer::Unknown(self.why_stopped()));
        }
        let o = crate::z3opt::linear_optimizer();
        if let Some(p) = self.params() {
            o.set_params(&p);
        }
        for f in facts {
            o.assert(f);
        }
        o.minimize(objective);
        self.queries += 1;
        Ok(match o.check(&[]) {
            SatResult::Sat => match o.get_model() {
                Some(m) => Answer::Sat(m),
                None => Answer::Unknown("no model".into()),
            },
            SatResult::Unsat => Answer::Unsat,
            SatResult::Unknown => {
                Answer::Unknown(o.get_reason_unknown().unwrap_or_else(|| "unknown".into()))
            }
        })
    }

    fn dump(&self, name: &str, s: &Solver) -> Result<(), CheckError> {
        if let Some(dir) = &self.emit {
            std::fs::create_dir_all(dir).map_err(|e| CheckError::Io(e.to_string()))?;
            let path = dir.join(format!("{:02}-{name}.smt2", self.queries));
            let text = format!("(set-logic QF_LRA)\n{}", s.to_smt2());
            crate::io::write_atomic(&path, text.as_bytes())
                .map_err(|e| CheckError::Io(format!("{}: {e}", path.display())))?;
        }
        Ok(())
    }
}
