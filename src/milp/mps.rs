//! Writing the model HiGHS holds as an MPS file (`--emit-mps`), and HiGHS' version: the
//! crate's only `unsafe` calls, into HiGHS' C API.

use std::path::Path;

use super::MilpError;

/// Writes the model HiGHS holds as an MPS file (HiGHS' own writer), atomically as every
/// output ([`crate::io::write_atomic`]): into a temporary `.mps` file beside `path`
/// (HiGHS picks the format by the extension), flushed to disk, renamed over `path`; on
/// failure the temporary file is removed and `path` is left as it was.
pub(super) fn write_mps(model: &mut highs::Model, path: &Path) -> Result<(), MilpError> {
    let shown = path.display().to_string();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model.mps".into());
    let tmp = path.with_file_name(format!(".{name}.{}.tmp.mps", std::process::id()));
    let written = highs_write(model, &tmp).map_err(|e| match e {
        MilpError::Write(_, why) => MilpError::Write(shown.clone(), why),
        e => e,
    });
    // HiGHS does not report a write that failed part way (a full disk, `ulimit -f`): a
    // complete MPS file ends with its `ENDATA` line
    let written = written.and_then(|()| match std::fs::read(&tmp) {
        Ok(b) if b.trim_ascii_end().ends_with(b"ENDATA") => Ok(()),
        Ok(_) => Err(MilpError::Write(
            shown.clone(),
            "HiGHS wrote it only in part (is the disk full?)".into(),
        )),
        Err(e) => Err(MilpError::Write(shown.clone(), e.to_string())),
    });
    let written = written.and_then(|()| {
        let sync = std::fs::File::open(&tmp).and_then(|f| f.sync_all());
        sync.and_then(|()| std::fs::rename(&tmp, path))
            .map_err(|e| MilpError::Write(shown.clone(), e.to_string()))
    });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// HiGHS' own MPS writer into `path`.
#[allow(unsafe_code)]
fn highs_write(model: &mut highs::Model, path: &Path) -> Result<(), MilpError> {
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
