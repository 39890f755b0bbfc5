//! Cutting a HiGHS solve in flight: HiGHS' interrupt callbacks (simplex, interior point,
//! branch-and-bound), which HiGHS calls between its own steps and which stop the solve
//! when they set `user_interrupt`. Ours sets it once a stop is requested (SIGINT,
//! [`crate::interrupt::requested`]) or the deadline has passed: the solve's own and that
//! of the run being [`watched`](crate::interrupt::watched) on this thread, whichever comes
//! first. HiGHS then ends with the status *interrupted*, which the engines read as
//! `unknown` and the run as its interruption or its deadline, as a Z3 query cut by the
//! watcher. (HiGHS' `time_limit` stays: it bounds the solve by the deadline alone; the
//! callback is what a SIGINT reaches.)
//!
//! With `unsafe` calls into HiGHS' C API: the one place besides the MPS writer
//! (`mps.rs`).

use std::ffi::{c_char, c_int, c_void};
use std::time::Instant;

use highs_sys::{HighsCallbackDataIn, HighsCallbackDataOut};

use super::MilpError;

/// What the callback reads, owned by the solve that installed it.
pub(super) struct Watch {
    deadline: Option<Instant>,
}

impl Watch {
    /// Whether the solve is to stop now.
    fn stop(&self) -> bool {
        crate::interrupt::requested() || self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

/// HiGHS' callback: asks HiGHS to stop when [`Watch::stop`]. It neither panics nor
/// allocates (it runs inside HiGHS' C++ code).
#[allow(unsafe_code)]
unsafe extern "C" fn on_interrupt_point(
    _kind: c_int,
    _message: *const c_char,
    _out: *const HighsCallbackDataOut,
    data_in: *mut HighsCallbackDataIn,
    user: *mut c_void,
) {
    if data_in.is_null() || user.is_null() {
        return;
    }
    // SAFETY: `user` is the `Watch` that `install` registered, boxed and kept alive by
    // the solve until HiGHS has returned (no callback comes after `Highs_run` ends);
    // `data_in` is HiGHS' own input record for this call, valid for its duration.
    unsafe {
        if (*(user as *const Watch)).stop() {
            (*data_in).user_interrupt = 1;
        }
    }
}

/// Installs the interrupt callbacks on `model`, for a solve that ends at `deadline`
/// (combined with the watched run's). The returned box is what the callback reads: keep
/// it until the solve has returned.
#[allow(unsafe_code)]
pub(super) fn install(
    model: &mut highs::Model,
    deadline: Option<Instant>,
) -> Result<Box<Watch>, MilpError> {
    let deadline = match (deadline, crate::interrupt::current_deadline()) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    let watch = Box::new(Watch { deadline });
    let user = &*watch as *const Watch as *mut c_void;
    let ptr = model.as_mut_ptr();
    // SAFETY: `ptr` is the live HiGHS instance owned by `model`, borrowed mutably for
    // these calls; the callback is a plain `extern "C"` function and `user` points into
    // a box the caller keeps for the solve (see above).
    let status = unsafe { highs_sys::Highs_setCallback(ptr, Some(on_interrupt_point), user) };
    if status == highs_sys::STATUS_ERROR {
        return Err(MilpError::Highs(
            "could not set the interrupt callback".into(),
        ));
    }
    for kind in [
        highs_sys::kHighsCallbackSimplexInterrupt,
        highs_sys::kHighsCallbackIpmInterrupt,
        highs_sys::kHighsCallbackMipInterrupt,
    ] {
        // SAFETY: as above; `kind` is one of HiGHS' callback constants.
        let status = unsafe { highs_sys::Highs_startCallback(ptr, kind) };
        if status == highs_sys::STATUS_ERROR {
            return Err(MilpError::Highs(format!(
                "could not start the interrupt callback {kind}"
            )));
        }
    }
    Ok(watch)
}
