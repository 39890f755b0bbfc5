//! [`Verifier`], the state of a re-check (the plan, the options, the query counter), and
//! how it decides a query: a fresh Z3 solver, and cvc5 for a second opinion.

use std::path::PathBuf;
use std::time::Duration;

use z3::ast::Bool;
use z3::{SatResult, Solver};

use super::VerifyOptions;
use crate::dynamics::Sequence;
use crate::problem::Problem;

/// The state of a re-check: the plan the claims are about, the options, the counter that
/// tags each query's variables and SMT-LIB2 file.
pub(super) struct Verifier<'a> {
    pub(super) p: &'a Problem,
    pub(super) plan: Sequence,
    pub(super) opts: &'a VerifyOptions,
    pub(super) smt2_dir: PathBuf,
    pub(super) count: usize,
    /// The certificate's proofs (a no-plan claim is re-derived from its kind's facts).
    pub(super) proofs: &'a [crate::certificate::ProofOut],
}

impl Verifier<'_> {
    /// Checks that `facts` are UNSAT with a fresh solver (and cvc5 when asked).
    pub(super) fn decide(&self, facts: &[Bool], tag: &str) -> (bool, String, Vec<String>) {
        self.decide_logic(facts, tag, "QF_LRA")
    }

    pub(super) fn decide_logic(
        &self,
        facts: &[Bool],
        tag: &str,
        logic: &str,
    ) -> (bool, String, Vec<String>) {
        let s = Solver::new();
        if let Some(t) = self.opts.timeout {
            let mut prm = z3::Params::new();
            prm.set_u32("timeout", crate::deadline::z3_ms(t));
            s.set_params(&prm);
        }
        for f in facts {
            s.assert(f);
        }
        let (holds, note) = match s.check() {
            SatResult::Unsat => (
                true,
                "re-derived: fresh Z3 solver, state-variable encoding, UNSAT".to_string(),
            ),
            SatResult::Sat => (
                false,
                "a fresh solver finds the query SATISFIABLE: the claim is false".to_string(),
            ),
            SatResult::Unknown => (
                false,
                format!(
                    "a fresh solver could not decide the query ({})",
                    s.get_reason_unknown().unwrap_or_default()
                ),
            ),
        };
        let mut confirmed = Vec::new();
        if holds && self.opts.second_opinion {
            match self.cvc5(&s, tag, logic) {
                Ok(Some(v)) => confirmed.push(v),
                Ok(None) => return (false, "cvc5 does not confirm UNSAT".into(), confirmed),
                Err(e) => return (false, format!("cvc5 could not be run: {e}"), confirmed),
            }
        }
        (holds, note, confirmed)
    }

    fn cvc5(&self, s: &Solver, tag: &str, logic: &str) -> Result<Option<String>, String> {
        std::fs::create_dir_all(&self.smt2_dir).map_err(|e| e.to_string())?;
        let path = self.smt2_dir.join(format!("claim-{tag}.smt2"));
        let script = format!("(set-logic {logic})\n{}", s.to_smt2());
        std::fs::write(&path, &script).map_err(|e| e.to_string())?;
        match crate::cvc5::check(&script, Duration::from_secs(600))? {
            crate::cvc5::Cvc5Answer::Unsat => Ok(Some(format!("cvc5 {}", cvc5_version()))),
            _ => Ok(None),
        }
    }
}

/// The installed cvc5's version (`1.0.3`), or `unknown`.
pub fn cvc5_version() -> String {
    crate::cvc5::version()
}

/// Where the SMT-LIB2 files of `--second-opinion` go.
pub(super) fn smt2_dir(opts: &VerifyOptions) -> PathBuf {
    opts.smt2_dir.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("stackstl-verify-{}", std::process::id()))
    })
}
