//! Interruption of long runs (SIGINT, Ctrl-C): a process-wide flag that the engines check
//! between steps — once per CEGIS iteration, once per `qe` bisection query, and before
//! every query of the exact checker — so that `synth` stops cleanly and reports what it
//! has: the best *certified* plan if there is one, else the last plan, *uncertified*
//! (verdict `unknown`, exit 3), exactly as when its `--timeout` runs out.
//!
//! The query in flight is cut too: a run is [`watched`], a thread beside it that
//! interrupts the running thread's Z3 context (`Z3_interrupt`, the one call Z3 allows
//! from another thread) as soon as a stop is requested or the run's deadline passes, so
//! a long query ends within [`POLL`] of either; the engine then reads the query's
//! `unknown` as the interruption's or the deadline's. A second SIGINT ends the process
//! at once with exit code 130.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

static REQUESTED: AtomicBool = AtomicBool::new(false);

thread_local! {
    /// The deadline of the run being [`watched`] on this thread; `None`: none.
    static DEADLINE: std::cell::Cell<Option<Instant>> = const { std::cell::Cell::new(None) };
}

/// How often the watcher looks at the flag and the deadline.
pub const POLL: Duration = Duration::from_millis(20);

/// Installs the SIGINT handler (first signal: request a stop; second: exit 130).
/// Calling it twice is an error of the `ctrlc` crate, reported as text.
pub fn install() -> Result<(), String> {
    // Z3 installs its own SIGINT handler around each query (parameter `ctrl_c`) and
    // swallows the signal, cancelling only that query: switch it off so the signal is ours.
    z3::set_global_param("ctrl_c", "false");
    ctrlc::set_handler(|| {
        if REQUESTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("interrupted: stopping the current query (again to quit at once)");
    })
    .map_err(|e| e.to_string())
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Requests a stop (what the handler does; for embedding and tests).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Clears a request (for embedding: before the next run).
pub fn reset() {
    REQUESTED.store(false, Ordering::SeqCst);
}

/// The deadline of the run being [`watched`] on this thread, if any (read by solvers
/// that stop themselves: HiGHS' interrupt callback).
pub fn current_deadline() -> Option<Instant> {
    DEADLINE.with(std::cell::Cell::get)
}

/// Runs `f`, a whole run that ends at `deadline`, [`watching`] its Z3 queries: each is
/// interrupted once a stop is requested or the deadline has passed. Inside a watched
/// run, the earlier of the two deadlines holds.
pub fn watched<R>(deadline: Option<Instant>, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Instant>);
    impl Drop for Restore {
        fn drop(&mut self) {
            DEADLINE.with(|d| d.set(self.0));
        }
    }
    let outer = DEADLINE.with(std::cell::Cell::get);
    let deadline = match (outer, deadline) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    let _restore = Restore(DEADLINE.with(|d| d.replace(deadline)));
    watching(f)
}

/// Runs `f` with a watcher on this thread's current Z3 context: while `f` runs, every
/// [`POLL`] the watcher interrupts the context's query in flight if a stop is requested
/// or the deadline of the run being [`watched`] on this thread has passed. A part of a
/// run that works in a Z3 context of its own (`z3::with_z3_config`) is watched inside it.
pub fn watching<R>(f: impl FnOnce() -> R) -> R {
    let deadline = DEADLINE.with(std::cell::Cell::get);
    let ctx = z3::Context::thread_local();
    let handle = ctx.handle();
    let done = AtomicBool::new(false);
    std::thread::scope(|s| {
        let watcher = s.spawn(|| {
            while !done.load(Ordering::SeqCst) {
                if requested() || deadline.is_some_and(|d| Instant::now() >= d) {
                    handle.interrupt();
                }
                std::thread::park_timeout(POLL);
            }
        });
        // set and woken however `f` ends (a panic too), so that the scope can join
        struct Stop<'a>(&'a AtomicBool, std::thread::Thread);
        impl Drop for Stop<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::SeqCst);
                self.1.unpark();
            }
        }
        let _stop = Stop(&done, watcher.thread().clone());
        f()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use z3::ast::Bool;

    /// The pigeonhole principle for `n + 1` pigeons in `n` holes, as clauses: UNSAT, and
    /// exponentially hard for Z3's search (`n = 11`: minutes).
    fn pigeonhole(s: &z3::Solver, n: usize) {
        let p: Vec<Vec<Bool>> = (0..=n)
            .map(|i| {
                (0..n)
                    .map(|h| Bool::new_const(format!("p{i}_{h}")))
                    .collect()
            })
            .collect();
        for row in &p {
            s.assert(Bool::or(row));
        }
        for (i, a) in p.iter().enumerate() {
            for b in &p[i + 1..] {
                for (x, y) in a.iter().zip(b) {
                    s.assert(Bool::or(&[x.not(), y.not()]));
                }
            }
        }
    }

    #[test]
    fn the_deadline_cuts_a_query_without_a_time_limit() {
        let s = z3::Solver::new();
        pigeonhole(&s, 11);
        let t = Instant::now();
        let deadline = Some(t + Duration::from_millis(300));
        let r = watched(deadline, || s.check());
        assert_eq!(r, z3::SatResult::Unknown);
        assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
        // the context is usable afterwards: a query after the run is not cut
        let q = z3::Solver::new();
        q.assert(Bool::from_bool(true));
        assert_eq!(q.check(), z3::SatResult::Sat);
    }

    #[test]
    fn a_run_in_time_is_not_cut() {
        let s = z3::Solver::new();
        pigeonhole(&s, 3);
        let deadline = Some(Instant::now() + Duration::from_secs(60));
        assert_eq!(watched(deadline, || s.check()), z3::SatResult::Unsat);
        assert_eq!(DEADLINE.with(std::cell::Cell::get), None);
    }
}
