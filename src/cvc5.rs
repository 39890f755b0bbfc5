//! `cvc5` as the second solver (docs/DESIGN.md §8: the Debian package, 1.0.3), run as a separate
//! process on SMT-LIB2 text. It shares no code with Z3, which is the point: the `qe`
//! engine cross-checks its "no plan" answers with it ([`crate::qe::cross_check`]) and
//! `verify --second-opinion` re-checks every UNSAT claim with it.

use std::io::Write;
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

/// What cvc5 printed for the script's `(check-sat)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Cvc5Answer {
    /// `sat`.
    Sat,
    /// `unsat`.
    Unsat,
    /// `unknown`, an `(error …)` or no answer (e.g. the time limit): the first line printed.
    Unknown(String),
}

/// Runs `cvc5 --lang=smt2 --tlimit=<limit>` on `script` (a whole SMT-LIB2 script, ending
/// in `(check-sat)`), fed on standard input. `Err` (why) when cvc5 cannot be run at all.
pub fn check(script: &str, limit: Duration) -> Result<Cvc5Answer, String> {
    let ms = limit.as_millis().clamp(1, u64::MAX as u128);
    let mut child = Command::new("cvc5")
        .arg("--lang=smt2")
        .arg(format!("--tlimit={ms}"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("{e} (install it with `make deps`)"))?;
    let mut stdin = child.stdin.take().expect("stdin is piped");
    // A write error (cvc5 stopped reading early) shows as a missing answer below.
    let _ = stdin.write_all(script.as_bytes());
    drop(stdin);
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(answer_of(&text))
}

fn answer_of(stdout: &str) -> Cvc5Answer {
    for line in stdout.lines().map(str::trim) {
        match line {
            "sat" => return Cvc5Answer::Sat,
            "unsat" => return Cvc5Answer::Unsat,
            "" => {}
            other => return Cvc5Answer::Unknown(other.to_string()),
        }
    }
    Cvc5Answer::Unknown("no answer".into())
}

/// The installed cvc5's version (`1.0.3`), or `unknown` (asked once per process).
pub fn version() -> String {
    static VERSION: OnceLock<String> = OnceLock::new();
    VERSION.get_or_init(ask_version).clone()
}

fn ask_version() -> String {
    Command::new("cvc5")
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .skip_while(|w| *w != "version")
                .nth(1)
                .map(str::to_string)
        })
        .unwrap_or_else(|| "unknown".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_printed_line_is_the_answer() {
        assert_eq!(answer_of("unsat\n"), Cvc5Answer::Unsat);
        assert_eq!(answer_of("\nsat\n(model)"), Cvc5Answer::Sat);
        assert_eq!(
            answer_of("unknown\n"),
            Cvc5Answer::Unknown("unknown".into())
        );
        assert_eq!(
            answer_of("(error \"x\")\nunsat\n"),
            Cvc5Answer::Unknown("(error \"x\")".into())
        );
        assert_eq!(answer_of(""), Cvc5Answer::Unknown("no answer".into()));
    }
}
