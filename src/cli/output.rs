//! What the command line prints and writes: located errors (exit 2), stdout and stderr
//! that end quietly when closed, outputs checked before the run and written atomically,
//! certificates and their pictures.

use stackstl::certificate;
use stackstl::io;
use stackstl::plot;
use stackstl::problem::Problem;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A failure to report on stderr with exit code 2.
pub(crate) struct BadInput(pub(crate) String);

impl<E: std::fmt::Display> From<E> for BadInput {
    fn from(e: E) -> BadInput {
        BadInput(e.to_string())
    }
}

/// An error about a whole input file (no line known): `error: …` and the file.
pub(crate) fn located(path: &std::path::Path, e: impl std::fmt::Display) -> BadInput {
    BadInput(format!("error: {e}\n  --> {}", path.display()))
}

pub(crate) fn print_json<T: serde::Serialize>(v: &T) -> Result<(), BadInput> {
    say(&format!("{}\n", serde_json::to_string_pretty(v)?))
}

/// Writes `text` to stdout. A reader that has gone away (`EPIPE`: `… --json | head -c
/// 10`) ends the output quietly: the rest is dropped and the process exits with the
/// code of its outcome, as if the whole text had been read. Rust ignores `SIGPIPE`, so
/// without this `print!` would panic (exit 101); dying of the signal instead (exit
/// 141 in a shell, like `cat`) would hide the verdict's exit code, which is what a
/// script reads. Any other failure to write stdout (a full disk behind `>`) is an
/// error, exit 2.
pub(crate) fn say(text: &str) -> Result<(), BadInput> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(BadInput(format!("error: cannot write to stdout: {e}"))),
    }
}

/// Writes `text` and a newline (if missing) to stderr; a closed stderr is ignored, so
/// that progress lines never stop a run.
pub(crate) fn note(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes());
    if !text.ends_with('\n') {
        let _ = err.write_all(b"\n");
    }
}

/// Checks the output files of a command before anything is run (`(flag, path)`): a
/// missing folder, a read-only one, a path that is a folder — exit 2 at once, so that
/// a long run is not thrown away at its end.
pub(crate) fn check_outputs(outputs: &[(&str, Option<&Path>)]) -> Result<(), BadInput> {
    for (flag, path) in outputs {
        if let Some(path) = path {
            io::check_writable(path).map_err(|why| {
                BadInput(format!(
                    "error: {flag} {}: cannot write there: {why}\n  = note: checked before the run; nothing was run",
                    path.display()
                ))
            })?;
        }
    }
    Ok(())
}

/// Checks an output folder (`--emit-mps`, `--emit-smt2`, `--smt2-dir`): an existing
/// folder must accept new files; a missing one must be creatable (its parent exists).
pub(crate) fn check_output_dir(flag: &str, dir: Option<&Path>) -> Result<(), BadInput> {
    let Some(dir) = dir else { return Ok(()) };
    let bad = |why: String| {
        BadInput(format!(
            "error: {flag} {}: {why}\n  = note: checked before the run; nothing was run",
            dir.display()
        ))
    };
    if dir.exists() && !dir.is_dir() {
        return Err(bad("is a file, not a folder".into()));
    }
    if dir.is_dir() {
        io::check_writable(&dir.join("probe")).map_err(bad)
    } else {
        match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() && !p.is_dir() => Err(bad(format!(
                "its parent folder {} does not exist",
                p.display()
            ))),
            _ => Ok(()),
        }
    }
}

/// Prints on stdout the content of an output file that could not be written (`why`);
/// the error to report.
pub(crate) fn instead(content: &str, why: String) -> BadInput {
    match say(content) {
        Ok(()) => BadInput(why),
        Err(BadInput(e)) => BadInput(format!("{why}\n{e}")),
    }
}

/// Writes an output file atomically; on failure the message, which says where its
/// content went instead (`instead`).
pub(crate) fn write_output(path: &Path, bytes: &[u8], instead: &str) -> Result<(), String> {
    io::write_atomic(path, bytes).map_err(|e| {
        let kept = if path.exists() {
            " (the previous file is unchanged)"
        } else {
            ""
        };
        format!(
            "error: cannot write {}: {e}{kept}; {instead}",
            path.display()
        )
    })
}

/// Checks a picture's file name before the run: `.svg` (or none) or `.png`
/// ([`plot::format_of`]); any other extension is refused, exit 2.
pub(crate) fn check_picture(flag: &str, path: &Path) -> Result<(), BadInput> {
    plot::format_of(path)
        .map(|_| ())
        .map_err(|why| BadInput(format!("error: {flag} {}: {why}", path.display())))
}

/// Writes a picture: the SVG as drawn, or rendered to PNG for a `.png` name; on failure
/// the message, which says where the picture went instead (`instead`, as
/// [`write_output`]).
pub(crate) fn write_picture(path: &Path, svg: &str, instead: &str) -> Result<(), String> {
    let bytes = match plot::format_of(path)? {
        plot::ImageFormat::Svg => svg.as_bytes().to_vec(),
        plot::ImageFormat::Png => {
            let (png, fonts) = plot::svg_to_png(svg).map_err(|e| format!("error: {e}"))?;
            if !fonts {
                note("warning: no system font found: the PNG has no text (the SVG has it)");
            }
            png
        }
    };
    write_output(path, &bytes, instead)
}

/// Writes a synthesis certificate (`-o`, `--svg`), prints it or the summary; the exit code.
pub(crate) fn emit_synthesis(
    cert: &certificate::Certificate,
    output: Option<PathBuf>,
    svg: Option<(PathBuf, &Problem)>,
    json: bool,
    summary: &str,
) -> Result<u8, BadInput> {
    emit(cert, output, svg, json, summary)?;
    Ok(match cert.verdict {
        certificate::CertVerdict::NoPlan => 1,
        certificate::CertVerdict::Unknown => 3,
        _ => 0,
    })
}

/// Writes a certificate (`-o`) and its picture (`--svg`), then prints the certificate
/// (`--json`) or the summary. When the certificate cannot be written it is printed on
/// stdout instead (the summary then goes to stderr) and the result is exit 2; when the
/// picture cannot be, the message says how to draw it again from the certificate.
pub(crate) fn emit(
    cert: &certificate::Certificate,
    output: Option<PathBuf>,
    svg: Option<(PathBuf, &Problem)>,
    json: bool,
    summary: &str,
) -> Result<(), BadInput> {
    let text = cert.to_json();
    let mut failures = Vec::new();
    let mut cert_on_stdout = json;
    if let Some(out) = &output {
        if let Err(m) = write_output(
            out,
            text.as_bytes(),
            "the certificate is printed on stdout instead",
        ) {
            failures.push(m);
            cert_on_stdout = true;
        }
    }
    if let Some((path, p)) = svg {
        let again = match &output {
            Some(o) if failures.is_empty() => {
                format!("draw it again with `stackstl plot {} -o FILE`", o.display())
            }
            _ => "draw it again with `stackstl plot CERT -o FILE` from the certificate".into(),
        };
        match render_plot(p, cert, None, false) {
            Ok(picture) => {
                if let Err(m) = write_picture(&path, &picture, &again) {
                    failures.push(m);
                }
            }
            Err(BadInput(m)) => failures.push(m),
        }
    }
    let printed = if cert_on_stdout {
        if !json {
            note(summary);
        }
        say(&text)
    } else {
        say(summary)
    };
    if let Err(BadInput(m)) = printed {
        failures.push(m);
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(BadInput(failures.join("\n")))
    }
}

/// The picture of a certificate (`plot`, `synth --svg`), as SVG text.
pub(crate) fn render_plot(
    p: &Problem,
    cert: &certificate::Certificate,
    axes: Option<&str>,
    timeline: bool,
) -> Result<String, BadInput> {
    let bad = |e: plot::PlotError| BadInput(format!("error: {e}"));
    let opts = plot::PlotOptions {
        axes: axes.map(plot::parse_axes).transpose().map_err(bad)?,
        ..plot::PlotOptions::default()
    };
    if timeline {
        plot::timeline_svg(p, cert, &opts)
    } else {
        plot::trajectories_svg(p, cert, &opts)
    }
    .map_err(bad)
}
