//! Plans and follower sequences from either kind of file: a plan file
//! (`{"leader": ..., "follower": ...}`, a follower file `{"follower": ...}`) or a
//! certificate, whose plan and plays (`--play worst-case|counterexample|witness|fallback`,
//! or `candidate:K`, the K-th counterexample synthesis recorded) stand in for them.

use stackstl::certificate::{self, Certificate, PlayName};
use stackstl::dynamics::Sequence;
use stackstl::io;
use stackstl::problem::Problem;
use std::path::Path;

use crate::load_certificate;
use crate::output::BadInput;

/// What an input file holds, by its content (read once).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Holds {
    /// A JSON object with a `format` key.
    Certificate,
    /// A closed-loop run (`stackstl-mpc/1`, `stackstl mpc`'s `mpc.json`).
    ClosedLoop,
    /// Not JSON at all (a CSV plan), or a JSON object with a `leader` key and no `format`.
    Plan,
    /// Anything else (JSON of another shape, or unreadable): each reader gives its own
    /// error for it.
    Other,
}

/// What the file at `path` holds.
pub(crate) fn holds(path: &Path) -> Holds {
    let Ok(text) = io::read_input(path) else {
        return Holds::Other;
    };
    if !text
        .trim_start_matches('\u{feff}')
        .trim_start()
        .starts_with(['{', '[', '"'])
    {
        return Holds::Plan;
    }
    match serde_json::from_str::<serde_json::Value>(&text) {
        Ok(v) if v.get("format").and_then(|f| f.as_str()) == Some(stackstl::mpc::json::FORMAT) => {
            Holds::ClosedLoop
        }
        Ok(v) if v.get("format").is_some() => Holds::Certificate,
        Ok(v) if v.get("leader").is_some() => Holds::Plan,
        _ => Holds::Other,
    }
}

/// The leader's plan of a plan file (JSON or CSV) or of a certificate, and the certificate when it
/// is one.
pub(crate) fn plan_of(
    path: &Path,
    p: &Problem,
) -> Result<(io::Plan, Option<Certificate>), BadInput> {
    if holds(path) != Holds::Certificate {
        return Ok((io::load_plan_for(path, p)?, None));
    }
    let c = load_certificate(path)?;
    if c.problem.sha256 != p.source.sha256 {
        crate::output::note(&format!(
            "warning: {} was made for the problem `{}` ({}), not for {}; its plan is judged against {} as given",
            path.display(),
            c.problem.name,
            c.problem.path,
            p.source.path,
            p.source.path
        ));
    }
    let leader = c
        .leader_plan
        .as_deref()
        .and_then(certificate::seq_in)
        .ok_or_else(|| {
            BadInput(format!(
                "error: the certificate has no leader plan (its verdict is `{}`)\n  --> {}",
                c.verdict,
                path.display()
            ))
        })?;
    Ok((
        io::Plan {
            leader,
            follower: None,
        },
        Some(c),
    ))
}

/// A certificate's follower sequence named `play` (default: the play its verdict rests
/// on, `certificate::deciding_play`), with the words that say where it came from.
pub(crate) fn play_of(
    c: &Certificate,
    play: Option<&str>,
    path: &Path,
) -> Result<(Sequence, String), BadInput> {
    let bad = |why: String| BadInput(format!("error: {why}\n  --> {}", path.display()));
    let have: Vec<&str> = c
        .plays
        .iter()
        .map(|p| p.play.as_str())
        .chain((!c.counterexamples.is_empty()).then_some("candidate:K"))
        .collect();
    let name = match play {
        Some(n) => n.to_string(),
        None => certificate::deciding_play(c)
            .map_or("fallback", |p| p.play.as_str())
            .to_string(),
    };
    let seq = if let Some(k) = name.strip_prefix("candidate:") {
        let k: usize = k
            .parse()
            .map_err(|_| bad(format!("`{name}`: K must be a whole number from 1")))?;
        c.counterexamples
            .get(k.wrapping_sub(1))
            .map(|cx| &cx.follower)
            .ok_or_else(|| {
                bad(format!(
                    "the certificate records {} counterexamples, not {k}",
                    c.counterexamples.len()
                ))
            })?
    } else {
        let Some(which) = PlayName::ALL.into_iter().find(|p| p.as_str() == name) else {
            return Err(bad(format!(
                "`{name}` is not a play: expected worst-case, counterexample, witness, fallback or candidate:K"
            )));
        };
        certificate::recorded(c, which).ok_or_else(|| {
            bad(format!(
                "the certificate has no `{name}` play (it has: {})",
                have.join(", ")
            ))
        })?
    };
    let seq = certificate::seq_in(seq).ok_or_else(|| bad(format!("`{name}` is malformed")))?;
    Ok((seq, format!("the certificate's {name}")))
}

/// A follower sequence from a follower file, a plan file or a certificate.
pub(crate) fn follower_of(path: &Path, play: Option<&str>) -> Result<(Sequence, String), BadInput> {
    if holds(path) == Holds::Certificate {
        play_of(&load_certificate(path)?, play, path)
    } else {
        Ok((io::load_follower(path)?, "file".to_string()))
    }
}
