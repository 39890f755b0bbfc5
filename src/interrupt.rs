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
//! at once with exit code 130. A run still going [`HARD_SLACK`] past its deadline (in a
//! phase that cannot be interrupted) ends the process with exit code 3. The CEGIS loop
//! and `qe`'s kinds run on a [`detached`] worker, which the run leaves behind
//! [`DETACHED_SLACK`] past its deadline (or after a requested stop), going on with what
//! the worker last reported.
//!
//! The same watcher holds the process to a memory limit ([`memory_limit`]: the
//! environment variable [`MEMORY_ENV`], by default half the machine's memory): once the
//! resident set passes it, a stop is requested as for a SIGINT, and the run ends
//! `unknown` (stop `memory-limit`) or with its best certified plan, instead of growing
//! until the system kills it. A phase that builds without a solver call (an encoding's
//! construction) cannot be cut; if it grows a quarter past the limit, the process ends
//! at once with exit code 3 and nothing more written.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static OVER_MEMORY: AtomicBool = AtomicBool::new(false);
/// The memory limit in bytes; 0: not set (the default applies).
static MEMORY_LIMIT: AtomicU64 = AtomicU64::new(0);

/// The environment variable from which the command line takes [`memory_limit`]: a size
/// with an optional binary suffix (`STACKSTL_MAX_MEMORY=8G`).
pub const MEMORY_ENV: &str = "STACKSTL_MAX_MEMORY";

thread_local! {
    /// The deadline of the run being [`watched`] on this thread; `None`: none.
    static DEADLINE: std::cell::Cell<Option<Instant>> = const { std::cell::Cell::new(None) };
    /// Whether the watcher of this thread's run ends the process at [`HARD_SLACK`] past
    /// the deadline: not on a [`detached`] worker, whose caller stops waiting first.
    static HARD_EXIT: std::cell::Cell<bool> = const { std::cell::Cell::new(true) };
}

/// How long past its deadline the caller of a [`detached`] worker waits for it before it
/// goes on without it.
pub const DETACHED_SLACK: Duration = Duration::from_secs(1);

/// The stack of a thread that runs a command or a [`detached`] worker: 256 MiB of address
/// space, of which only what is touched is ever committed. The parser bounds nesting, and
/// `&`/`|` chains become n-ary nodes, but recursive passes over formulas (resolution
/// through nested regions, NNF, the encoders, the drop of a parsed chain) can still go
/// deep on legal input; a thread's default 2 MiB, or the main thread's 8 MiB, would
/// overflow (exit 134) where this does not.
pub const RUN_STACK: usize = 256 << 20;

/// How often the watcher looks at the flag and the deadline.
pub const POLL: Duration = Duration::from_millis(20);

/// How long past its deadline a watched run may go on in a phase that cannot be
/// interrupted (an encoding's construction) before the watcher ends the process with
/// exit code 3: the bound on `--timeout`'s overrun.
pub const HARD_SLACK: Duration = Duration::from_secs(10);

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

/// Whether a stop was requested (by SIGINT, [`request`], or the memory limit).
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed) || OVER_MEMORY.load(Ordering::Relaxed)
}

/// Whether the stop requested is the memory limit's.
pub fn over_memory() -> bool {
    OVER_MEMORY.load(Ordering::Relaxed)
}

/// What set [`memory_limit`], as the note that names it says it (`--max-memory`,
/// [`MEMORY_ENV`]); `None`: the default.
static MEMORY_SOURCE: std::sync::Mutex<Option<&'static str>> = std::sync::Mutex::new(None);

/// Sets [`memory_limit`] (process-wide), naming where the limit came from (an option or
/// a variable) for the note printed when a run goes past it.
pub fn set_memory_limit_by(bytes: u64, source: &'static str) {
    MEMORY_LIMIT.store(bytes, Ordering::Relaxed);
    if let Ok(mut s) = MEMORY_SOURCE.lock() {
        *s = Some(source);
    }
}

/// What set [`memory_limit`] (`--max-memory`, [`MEMORY_ENV`]); `None`: the default.
pub fn memory_limit_set_by() -> Option<&'static str> {
    MEMORY_SOURCE.lock().ok().and_then(|s| *s)
}

/// Where [`memory_limit`] came from: what set it, or the default's description.
pub fn memory_limit_source() -> &'static str {
    memory_limit_set_by().unwrap_or("the default, half the machine's memory")
}

/// The resident memory above which a watched run is stopped: as set, else half the
/// machine's memory (`MemTotal`, rounded down to a whole MiB so that the note names it
/// in MiB; no limit where it cannot be read).
pub fn memory_limit() -> u64 {
    match MEMORY_LIMIT.load(Ordering::Relaxed) {
        0 => {
            let total = kib_field("/proc/meminfo", "MemTotal:").map_or(u64::MAX, |k| k << 10);
            let limit = (total / 2) & !((1 << 20) - 1);
            MEMORY_LIMIT.store(limit, Ordering::Relaxed);
            limit
        }
        l => l,
    }
}

/// This process's resident memory in bytes (`VmRSS`), where the system tells it.
pub fn resident_bytes() -> Option<u64> {
    kib_field("/proc/self/status", "VmRSS:").map(|k| k << 10)
}

/// A `NAME: N kB` field of a `/proc` file, in KiB.
fn kib_field(file: &str, name: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(name))?;
    line[name.len()..].split_whitespace().next()?.parse().ok()
}

/// Checks the resident memory against [`memory_limit`]. Past it, requests the stop
/// (once, with a note on stderr); past it by a quarter more (a phase that builds without
/// a solver call went on growing), ends the process at once with exit code 3
/// (`unknown`; nothing more is written, and an output file written atomically keeps its
/// earlier content).
fn check_memory() {
    let limit = memory_limit();
    let Some(rss) = resident_bytes().filter(|&r| r > limit) else {
        return;
    };
    if !OVER_MEMORY.swap(true, Ordering::SeqCst) {
        eprintln!(
            "memory: the process holds {} MiB, over its limit of {} ({}): stopping",
            rss >> 20,
            show_size(limit),
            memory_limit_source()
        );
    } else if rss > limit.saturating_add(limit / 4) {
        eprintln!(
            "memory: {} MiB and still growing in a phase that cannot be interrupted: exiting (unknown, exit 3; no certificate written)",
            rss >> 20
        );
        std::process::exit(3);
    }
}

/// A size for the limits' messages (the memory limit's here, the input limit's in
/// [`crate::io`]), exact: `64 MiB`, `1 KiB`, `1536 bytes` (the largest binary unit
/// that divides it).
pub fn show_size(b: u64) -> String {
    for (shift, unit) in [(30, "GiB"), (20, "MiB"), (10, "KiB")] {
        if b >= 1 << shift && b.is_multiple_of(1 << shift) {
            return format!("{} {unit}", b >> shift);
        }
    }
    format!("{b} bytes")
}

/// Requests a stop (what the handler does; for embedding and tests).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Clears a request, the memory limit's too (for embedding: before the next run).
pub fn reset() {
    REQUESTED.store(false, Ordering::SeqCst);
    OVER_MEMORY.store(false, Ordering::SeqCst);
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
    let hard_exit = HARD_EXIT.with(std::cell::Cell::get);
    let ctx = z3::Context::thread_local();
    let handle = ctx.handle();
    let done = AtomicBool::new(false);
    std::thread::scope(|s| {
        let watcher = s.spawn(|| {
            while !done.load(Ordering::SeqCst) {
                check_memory();
                if hard_exit && deadline.is_some_and(|d| Instant::now() >= d + HARD_SLACK) {
                    eprintln!(
                        "timeout: still running {} s past the time limit in a phase that cannot be interrupted: exiting (unknown, exit 3; no certificate written)",
                        HARD_SLACK.as_secs()
                    );
                    std::process::exit(3);
                }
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

/// How waiting for a [`detached`] worker ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Waited<R> {
    /// Its result.
    Done(R),
    /// Still running [`DETACHED_SLACK`] past its deadline: left behind.
    Late,
    /// It could not start, or ended without a result (a panic).
    Failed,
}

/// What a [`detached`] worker sends: a report while it runs, or its result.
#[derive(Debug)]
pub enum Sent<P, R> {
    /// A report (progress, or a snapshot of what it has so far).
    Report(P),
    /// Its result.
    Done(R),
}

/// Runs `work` on a thread of its own, in a Z3 context of its own, [`watched`] until
/// `deadline`, and waits for its result: each report it sends (through the sender it is
/// given) is handed to `heard` as it comes. A worker still running [`DETACHED_SLACK`]
/// past the deadline (in a phase Z3's interrupt does not reach, such as the quantifier
/// projection of `qsat`) is left to run until the process ends: the caller goes on with
/// the last report, so that the run ends within its limit and writes what it has
/// ([`Waited::Late`]). So is one still running a [`DETACHED_SLACK`] after a stop was
/// [`requested`]. A worker that cannot start, or ends without a result (a panic), is
/// [`Waited::Failed`].
pub fn detached<P, R>(
    deadline: Option<Instant>,
    work: impl FnOnce(&std::sync::mpsc::Sender<Sent<P, R>>) -> R + Send + 'static,
    mut heard: impl FnMut(P),
) -> Waited<R>
where
    P: Send + 'static,
    R: Send + 'static,
{
    let (tx, rx) = std::sync::mpsc::channel::<Sent<P, R>>();
    let spawned = std::thread::Builder::new()
        .name("stackstl-worker".into())
        .stack_size(RUN_STACK)
        .spawn(move || {
            HARD_EXIT.with(|h| h.set(false));
            // a new thread: Z3 gives it a context of its own
            let r = watched(deadline, || work(&tx));
            let _ = tx.send(Sent::Done(r));
        });
    if spawned.is_err() {
        return Waited::Failed;
    }
    let mut give_up = deadline.map(|d| d + DETACHED_SLACK);
    loop {
        // a stop requested (SIGINT, the memory limit) is a deadline now
        if requested() && give_up.is_none_or(|g| g > Instant::now() + DETACHED_SLACK) {
            give_up = Some(Instant::now() + DETACHED_SLACK);
        }
        if give_up.is_some_and(|g| Instant::now() >= g) {
            // (its result may be there already)
            return match rx.try_recv() {
                Ok(Sent::Done(r)) => Waited::Done(r),
                _ => Waited::Late,
            };
        }
        let wait = give_up.map_or(POLL * 5, |g| {
            g.saturating_duration_since(Instant::now()).min(POLL * 5)
        });
        match rx.recv_timeout(wait) {
            Ok(Sent::Report(p)) => heard(p),
            Ok(Sent::Done(r)) => return Waited::Done(r),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => return Waited::Failed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use z3::ast::Bool;

    #[test]
    fn sizes_are_shown_exactly_in_the_largest_unit_that_divides_them() {
        assert_eq!(show_size(64 << 20), "64 MiB");
        assert_eq!(show_size(1536), "1536 bytes");
        assert_eq!(show_size(1 << 10), "1 KiB");
        assert_eq!(show_size(8 << 30), "8 GiB");
        assert_eq!(show_size(1536 << 20), "1536 MiB");
    }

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
    fn memory_is_read_from_the_system() {
        // this process holds some memory, less than the default limit (half the machine)
        let rss = resident_bytes().expect("VmRSS on Linux");
        assert!(rss > 1 << 20, "{rss}");
        let total = kib_field("/proc/meminfo", "MemTotal:").expect("MemTotal") << 10;
        assert!(rss < total / 2);
        assert_eq!(kib_field("/proc/meminfo", "NoSuchField:"), None);
    }

    #[test]
    fn a_run_in_time_is_not_cut() {
        let s = z3::Solver::new();
        pigeonhole(&s, 3);
        let deadline = Some(Instant::now() + Duration::from_secs(60));
        assert_eq!(watched(deadline, || s.check()), z3::SatResult::Unsat);
        assert_eq!(DEADLINE.with(std::cell::Cell::get), None);
    }

    /// A worker that finishes gives its result, its reports heard in order; one whose
    /// phase does not see the interrupt (a sleep here, `qsat`'s projection in a run) is
    /// left behind [`DETACHED_SLACK`] past the deadline, its reports so far heard; one
    /// that panics has failed. Its Z3 context is its own: the query the first worker
    /// decides is built there.
    #[test]
    fn a_detached_worker_is_waited_for_until_its_deadline_and_a_little_more() {
        let mut heard = Vec::new();
        let deadline = Some(Instant::now() + Duration::from_secs(60));
        let r = detached(
            deadline,
            |tx| {
                for i in 0..3 {
                    let _ = tx.send(Sent::Report(i));
                }
                let s = z3::Solver::new();
                pigeonhole(&s, 3);
                s.check()
            },
            |i| heard.push(i),
        );
        assert_eq!(r, Waited::Done(z3::SatResult::Unsat));
        assert_eq!(heard, vec![0, 1, 2]);

        let mut heard = Vec::new();
        let t = Instant::now();
        let deadline = Some(t + Duration::from_millis(200));
        let r: Waited<()> = detached(
            deadline,
            |tx| {
                let _ = tx.send(Sent::Report(7));
                std::thread::sleep(Duration::from_secs(30));
            },
            |i| heard.push(i),
        );
        let waited = t.elapsed();
        assert_eq!(r, Waited::Late);
        assert_eq!(heard, vec![7]);
        assert!(
            waited >= Duration::from_millis(200) + DETACHED_SLACK,
            "{waited:?}"
        );
        assert!(waited < Duration::from_secs(5), "{waited:?}");

        let r: Waited<()> = detached(
            None,
            |_: &std::sync::mpsc::Sender<Sent<(), ()>>| panic!("the worker fails"),
            |()| {},
        );
        assert_eq!(r, Waited::Failed);
    }
}
