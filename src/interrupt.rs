//! Interruption of long runs (SIGINT, Ctrl-C): a process-wide flag that the engines check
//! between steps — once per CEGIS iteration, once per `qe` bisection query, and before
//! every query of the exact checker — so that `synth` stops cleanly and reports what it
//! has: the best *certified* plan if there is one, else the last plan, *uncertified*
//! (verdict `unknown`, exit 3), exactly as when its `--timeout` runs out.
//!
//! A Z3 query already running is not cut short (each is bounded by the engine's time and
//! resource limits); a second SIGINT ends the process at once with exit code 130.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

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
        eprintln!("interrupted: stopping after the current step (again to quit at once)");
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
