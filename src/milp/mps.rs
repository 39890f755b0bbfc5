//! Writing the model HiGHS holds as an MPS file (`--emit-mps`), and HiGHS' version: the
//! crate's only `unsafe` calls, into HiGHS' C API.

use std::path::Path;

use super::MilpError;

/// Writes the model HiGHS holds as an MPS file (HiGHS' own writer).
#[allow(unsafe_code)]
pub(super) fn write_mps(model: &mut highs::Model, path: &Path) -> Result<(), MilpError> {
    let shown = path.display().to_string();
    let c = std::ffi::CString::new(shown.clone())
        .map_err(|e| MilpError::Write(shown.clone(), e.to_string()))?;
    // SAFETY: the pointer is the live HiGHS instance owned by `model`, borrowed mutably
    // for the call; `c` outlives the call; Highs_writeModel only reads the path.
    let status = unsafe { highs_sys::Highs_writeModel(model.as_mut_ptr(), c.as_ptr()) };
    if status == highs_sys::STATUS_ERROR {
        return Err(MilpError::Write(shown, "HiGHS could not write it".into()));
    }
    Ok(())
}

/// The HiGHS version linked, `major.minor.patch` (the `solver:` line of a MILP run).
#[allow(unsafe_code)]
pub fn highs_version() -> String {
    // SAFETY: these C functions take no arguments and return constants compiled into HiGHS.
    let (major, minor, patch) = unsafe {
        (
            highs_sys::Highs_versionMajor(),
            highs_sys::Highs_versionMinor(),
            highs_sys::Highs_versionPatch(),
        )
    };
    format!("{major}.{minor}.{patch}")
}
