//! Helpers shared by the integration tests: run the built binary, read certificates.
#![allow(dead_code)]

pub mod claims;
pub mod random;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `stackstl ARGS` from the crate root.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the stackstl binary runs")
}

/// Exit code, stdout, stderr.
pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A run's exit status, stdout and stderr, for assertion messages.
pub fn ctx(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        o.status,
        stdout(o),
        stderr(o)
    )
}

/// A fresh temporary directory (kept for the test's life).
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary directory")
}

/// Writes `text` to `dir/name` and returns the path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p: PathBuf = dir.join(name);
    std::fs::write(&p, text).expect("write a test file");
    p.display().to_string()
}

/// Reads a certificate as JSON.
pub fn json(path: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("certificate exists"))
        .expect("certificate is JSON")
}

/// The claim `id` of a certificate (panics, naming the claims, when there is none).
pub fn claim(cert: &serde_json::Value, id: &str) -> serde_json::Value {
    cert["claims"]
        .as_array()
        .expect("a certificate has claims")
        .iter()
        .find(|c| c["claim"] == id)
        .unwrap_or_else(|| panic!("no claim {id}: {}", cert["claims"]))
        .clone()
}

/// Certificate (or report) text with its timings redacted (every `"…_ms": <digits>`
/// field: `elapsed_ms`, `first_certified_ms`) and the problem's absolute path
/// (`"canonical"`, machine-dependent): what determinism tests and snapshots compare.
/// Field order is the certificate's own.
pub fn without_timings(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        if let Some(i) = line.find("\"canonical\": \"") {
            let tail = if line.ends_with(',') { "," } else { "" };
            out.push_str(&format!("{}\"canonical\": \"[path]\"{tail}\n", &line[..i]));
            continue;
        }
        match line.find("_ms\": ") {
            Some(i) if line[..i].trim_start().starts_with('"') => {
                let rest = &line[i + 6..];
                let tail = rest.trim_start_matches(|c: char| c.is_ascii_digit());
                out.push_str(&format!("{}_ms\": \"[redacted]\"{tail}", &line[..i]));
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

/// `verify CERT` must accept (exit 0) — every certificate the tests produce is re-checked.
pub fn assert_verifies(cert: &str) {
    let o = run(&["verify", cert]);
    assert_eq!(
        code(&o),
        0,
        "verify rejected {cert}:\n{}{}",
        stdout(&o),
        stderr(&o)
    );
    assert!(stdout(&o).contains("ACCEPTED"));
}

/// `verify CERT` must reject (exit 1).
pub fn assert_rejected(cert: &str, why: &str) {
    let o = run(&["verify", cert]);
    assert_eq!(
        code(&o),
        1,
        "verify accepted a forged certificate ({why}):\n{}{}",
        stdout(&o),
        stderr(&o)
    );
    assert!(stdout(&o).contains("REJECTED"), "{why}");
}

/// The largest resident set of any child process waited for so far, in KiB.
#[allow(unsafe_code)]
pub fn children_max_rss_kib() -> i64 {
    // SAFETY: getrusage fills the zeroed struct it is handed and reads nothing else.
    unsafe {
        let mut u: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::getrusage(libc::RUSAGE_CHILDREN, &mut u), 0);
        u.ru_maxrss
    }
}

/// The 1-D problem of the long-horizon benchmarks (`scripts/horizon_bench.sh`, docs/
/// BENCHMARKS.md "Long horizons"): `x[t+1] = x[t] + uL[t] + uF[t]`, x in [−100, 100],
/// both inputs in [−1, 1], the follower's spec `G[1,1] x >= -100`; the leader's `spec` at
/// `horizon` steps, written to `dir/name`.
pub fn long_1d(dir: &Path, name: &str, horizon: usize, spec: &str) -> String {
    write(
        dir,
        name,
        &format!(
            "name = \"long-1d\"\nhorizon = {horizon}\n\n[system]\nstate = [\"x\"]\n\
             leader_inputs = [\"uL\"]\nfollower_inputs = [\"uF\"]\nA = [[1]]\nB_leader = [[1]]\n\
             B_follower = [[1]]\ninitial = [0]\n\n[bounds]\nstate = {{ x = [-100, 100] }}\n\
             leader = {{ uL = [-1, 1] }}\nfollower = {{ uF = [-1, 1] }}\n\n[leader]\n\
             spec = \"{spec}\"\n\n[follower]\nspec = \"G[1,1] x >= -100\"\n"
        ),
    )
}
