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
        let answer = s.check();
        if answer == SatResult::Unknown && logic == "LRA" {
            if let Some(r) = self.portfolio(&s) {
                return r;
            }
        }
        let (holds, note) = match answer {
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

    /// A quantified query Z3 left undecided, asked of the portfolio's installed solvers
    /// ([`crate::external`]) on this verifier's own SMT-LIB2 text: re-derived when one
    /// answers UNSAT and none SAT; `None` when none is installed or none decides.
    fn portfolio(&self, s: &Solver) -> Option<(bool, String, Vec<String>)> {
        use crate::external::{Program, Word};
        // each solver within the per-query limit, or a minute (a re-check, not a search)
        let limit = self.opts.timeout.unwrap_or(Duration::from_secs(60));
        let smt2 = s.to_string();
        let never = std::sync::atomic::AtomicBool::new(false);
        let mut unsat = Vec::new();
        for p in Program::ALL {
            let Ok(reply) = crate::external::run(p, &smt2, &[], limit, &never) else {
                continue;
            };
            match reply.word {
                Word::Sat => {
                    return Some((
                        false,
                        format!("Z3 could not decide the query, and {} finds it SATISFIABLE: the claim is false", p.label()),
                        Vec::new(),
                    ))
                }
                Word::Unsat => unsat.push(p.label()),
                Word::Unknown(_) => {}
            }
        }
        (!unsat.is_empty()).then(|| {
            (
                true,
                format!(
                    "re-derived: Z3 could not decide it; {} UNSAT on the verifier's own encoding",
                    unsat.join(" and ")
                ),
                unsat,
            )
        })
    }

    fn cvc5(&self, s: &Solver, tag: &str, logic: &str) -> Result<Option<String>, String> {
        std::fs::create_dir_all(&self.smt2_dir).map_err(|e| e.to_string())?;
        let path = self.smt2_dir.join(format!("claim-{tag}.smt2"));
        let script = format!("(set-logic {logic})\n{}", s.to_smt2());
        crate::io::write_atomic(&path, script.as_bytes()).map_err(|e| e.to_string())?;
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

/// A folder removed when dropped (`None`: nothing to remove): the default SMT-LIB2
/// folder of a re-check, so that no `stackstl-verify-*` folder is left behind, after an
/// error or a panic too.
pub(super) struct RemoveOnDrop(pub(super) Option<PathBuf>);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        if let Some(d) = &self.0 {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}

/// Where the SMT-LIB2 files of `--second-opinion` go: `--smt2-dir`, else (a re-check
/// run by [`super::verify`] always has one) a fresh folder.
pub(super) fn smt2_dir(opts: &VerifyOptions) -> PathBuf {
    opts.smt2_dir.clone().unwrap_or_else(own_smt2_dir)
}

/// A fresh folder name for one re-check's SMT-LIB2 files: `stackstl-verify-PID-N` in the
/// system's temporary folder (`N` counts the re-checks of the process).
pub(super) fn own_smt2_dir() -> PathBuf {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::env::temp_dir().join(format!("stackstl-verify-{}-{n}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rational::Rat;
    use z3::ast::{forall_const, Ast, Real};

    fn verifier<'a>(p: &'a Problem, opts: &'a VerifyOptions) -> Verifier<'a> {
        Verifier {
            p,
            plan: Vec::new(),
            opts,
            smt2_dir: std::env::temp_dir(),
            count: 0,
            proofs: &[],
        }
    }

    #[test]
    fn the_portfolio_decides_a_quantified_query_for_the_verifier() {
        // ∃x ∀y ∈ [0, 1]: x + y ≥ 2 ∧ x ≤ 1 is unsat; with x ≤ 2 it is sat
        let p = crate::problem::tests::case1();
        let opts = VerifyOptions::default();
        let v = verifier(&p, &opts);
        let (x, y) = (Real::new_const("x"), Real::new_const("y"));
        let num = |n: i64| Real::from_big_rational(&Rat::from_integer(n.into()));
        let query = |cap: i64| {
            let s = Solver::new();
            let body = Bool::and(&[y.ge(num(0)), y.le(num(1))]).implies((&x + &y).ge(num(2)));
            s.assert(forall_const(&[&y as &dyn Ast], &[], &body));
            s.assert(x.le(num(cap)));
            s
        };
        let (holds, note, by) = v.portfolio(&query(1)).expect("a solver decides it");
        assert!(holds, "{note}");
        assert_eq!(by.len(), 2, "both solvers answer unsat: {by:?}");
        let (holds, note, _) = v.portfolio(&query(2)).expect("a solver decides it");
        assert!(!holds && note.contains("SATISFIABLE"), "{note}");
    }
}
