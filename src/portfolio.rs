//! One query raced across solvers (`synth --engine qe --portfolio`): Z3 in this process
//! and the external solvers ([`crate::external`]) on the query's SMT-LIB2 text, at once.
//! The first decisive answer (`sat` or `unsat`) is taken and every other solver is
//! stopped: Z3 by its context's interrupt, the others by killing their process. Nothing
//! here trusts the answer: the `qe` engine certifies a `sat` answer's plan with the exact
//! checker and cross-checks a "no plan" `unsat` ([`crate::qe::cross_check`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use z3::{SatResult, Solver};

use crate::external::{self, Program, Reply, Word};
use crate::rational::Rat;

/// Which solvers each query is raced across: Z3 (in this process) or not, and the
/// external solvers. Z3 alone by default (`synth --portfolio z3`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Portfolio {
    /// Whether Z3 runs in the race (a portfolio of external solvers only, when not).
    pub z3: bool,
    /// The external solvers (empty: Z3 alone).
    pub externals: Vec<Program>,
}

impl Default for Portfolio {
    fn default() -> Self {
        Portfolio {
            z3: true,
            externals: Vec::new(),
        }
    }
}

/// Who answered a raced query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Racer {
    /// Z3, in this process (the `qe` engine's own strategy).
    Z3,
    /// An external solver.
    External(Program),
}

/// A raced query's outcome: the first decisive answer and its solver (`None`: nobody
/// decided), the values of the names asked for when an external solver answered `sat`,
/// and every solver's answer in words, in the order they came.
#[derive(Debug, Clone)]
pub struct Raced {
    /// Z3's `SatResult` of the winning answer (`Unknown` when nobody decided).
    pub result: SatResult,
    /// Who gave it.
    pub winner: Option<Racer>,
    /// An external `sat`: the values of the names asked for (empty when unreadable).
    pub values: Vec<(String, Rat)>,
    /// `(solver, answer)` for every solver that ran.
    pub answers: Vec<(String, String)>,
}

impl Raced {
    /// `z3 sat, yices unknown (cancelled: …)`.
    pub fn summary(&self) -> String {
        self.answers
            .iter()
            .map(|(who, a)| format!("{who} {a}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Races the query asserted in `s` (Z3 too when `z3`) against `externals`, each within
/// `limit`; an external solver asked for the values of `names` after `sat`. Z3 runs on
/// this thread, in its context; the others in threads of their own.
pub fn race(
    s: &Solver,
    z3: bool,
    externals: &[Program],
    names: &[String],
    limit: Duration,
) -> Raced {
    let smt2 = s.to_string();
    let ctx = z3::Context::thread_local();
    let handle = ctx.handle();
    let decided = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(Program, Result<Reply, String>, Duration, bool)>();
    let mut raced = Raced {
        result: SatResult::Unknown,
        winner: None,
        values: Vec::new(),
        answers: Vec::new(),
    };
    std::thread::scope(|scope| {
        for &p in externals {
            let tx = tx.clone();
            let (smt2, decided, handle) = (&smt2, &decided, &handle);
            scope.spawn(move || {
                let t0 = Instant::now();
                let reply = external::run(p, smt2, names, limit, decided);
                let decisive = matches!(&reply, Ok(r) if matches!(r.word, Word::Sat | Word::Unsat));
                // the first decisive answer wins, and Z3 stops its query in flight
                // (nothing happens when none runs)
                let won = decisive && !decided.swap(true, Ordering::SeqCst);
                if won {
                    handle.interrupt();
                }
                let _ = tx.send((p, reply, t0.elapsed(), won));
            });
        }
        drop(tx);
        if z3 {
            let t0 = Instant::now();
            let res = s.check();
            let won = res != SatResult::Unknown && !decided.swap(true, Ordering::SeqCst);
            let text = match res {
                SatResult::Sat => "sat".to_string(),
                SatResult::Unsat => "unsat".to_string(),
                SatResult::Unknown => format!(
                    "unknown ({})",
                    s.get_reason_unknown().unwrap_or_else(|| "unknown".into())
                ),
            };
            raced.answers.push((
                "z3".into(),
                format!("{text} in {:.2} s", t0.elapsed().as_secs_f64()),
            ));
            if won {
                raced.result = res;
                raced.winner = Some(Racer::Z3);
            }
        }
        for (p, reply, time, won) in rx {
            let secs = time.as_secs_f64();
            match reply {
                Ok(r) => {
                    let late = if won || !matches!(r.word, Word::Sat | Word::Unsat) {
                        ""
                    } else {
                        ", not first"
                    };
                    raced
                        .answers
                        .push((p.label(), format!("{}{late} in {secs:.2} s", word(&r.word))));
                    if won {
                        raced.result = match r.word {
                            Word::Sat => SatResult::Sat,
                            _ => SatResult::Unsat,
                        };
                        raced.winner = Some(Racer::External(p));
                        raced.values = r.values;
                    }
                }
                Err(why) => raced.answers.push((p.label(), format!("not run ({why})"))),
            }
        }
    });
    raced
}

fn word(w: &Word) -> String {
    match w {
        Word::Sat => "sat".into(),
        Word::Unsat => "unsat".into(),
        Word::Unknown(why) => format!("unknown ({why})"),
    }
}
