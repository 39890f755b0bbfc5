//! Source locations and the rendering of user-facing errors: `file:line:column`, the
//! offending line, and a caret under the offending text.

use std::fmt;

/// A byte range `start..end` in some source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// The span `start..end`.
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }
    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
    /// This span moved by `by` bytes (a formula's span inside its file).
    pub fn shift(self, by: usize) -> Span {
        Span::new(self.start + by, self.end + by)
    }
}

/// A resolved place in a named file, with the text of its line for the caret display.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file's name as the user gave it.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
    /// The whole line the location is on (without its newline).
    pub line_text: String,
    /// How many characters the caret underlines (at least 1).
    pub width: usize,
}

impl Location {
    /// The location of `span` in `text`, a file called `file`. Offsets past the end
    /// point at the end of the text.
    pub fn of(file: &str, text: &str, span: Span) -> Location {
        let start = floor_char_boundary(text, span.start.min(text.len()));
        let end = floor_char_boundary(text, span.end.clamp(start, text.len()));
        let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
        let line = text[..start].matches('\n').count() + 1;
        let column = text[line_start..start].chars().count() + 1;
        let width = text[start..end.min(line_end).max(start)]
            .chars()
            .count()
            .max(1);
        Location {
            file: file.to_string(),
            line,
            column,
            line_text: text[line_start..line_end]
                .trim_end_matches('\r')
                .to_string(),
            width,
        }
    }

    /// A location naming only a file (no line known).
    pub fn file_only(file: &str) -> Location {
        Location {
            file: file.to_string(),
            line: 0,
            column: 0,
            line_text: String::new(),
            width: 0,
        }
    }
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.file)
        } else {
            write!(f, "{}:{}:{}", self.file, self.line, self.column)
        }
    }
}

/// Renders `error: message`, the location, the line with a caret, and `expected`, with
/// `codespan-reporting` (ASCII borders, no colours: the message is built once as text,
/// the same on a terminal, in a file and in the snapshot tests).
pub fn render(message: &str, at: &Location, help: Option<&str>) -> String {
    render_as(Severity::Error, message, at, help)
}

/// Renders `warning: message` like [`render`] does an error: for what is accepted but
/// may not say what was meant (the run goes on; the exit code does not change).
pub fn render_warning(message: &str, at: &Location, help: Option<&str>) -> String {
    render_as(Severity::Warning, message, at, help)
}

#[derive(Clone, Copy)]
enum Severity {
    Error,
    Warning,
}

fn render_as(severity: Severity, message: &str, at: &Location, help: Option<&str>) -> String {
    use codespan_reporting::diagnostic::{Diagnostic, Label};
    use codespan_reporting::files::SimpleFile;
    use codespan_reporting::term::{self, Chars, Config};

    let mut d = match severity {
        Severity::Error => Diagnostic::error(),
        Severity::Warning => Diagnostic::warning(),
    }
    .with_message(message);
    if let Some(h) = help {
        d = d.with_notes(vec![h.to_string()]);
    }
    // Only the location's own line is kept: a source of `line − 1` empty lines and that
    // line gives codespan the right line number, and the caret columns are its bytes.
    let source = if at.line > 0 {
        format!("{}{}\n", "\n".repeat(at.line - 1), at.line_text)
    } else {
        String::new()
    };
    let file = SimpleFile::new(at.file.as_str(), source.as_str());
    if at.line > 0 {
        let base = at.line - 1;
        let byte = |col: usize| {
            base + at
                .line_text
                .char_indices()
                .nth(col)
                .map_or(at.line_text.len(), |(i, _)| i)
        };
        let start = byte(at.column - 1);
        let end = byte(at.column - 1 + at.width).max(start);
        d = d.with_labels(vec![Label::primary((), start..end)]);
    }
    let config = Config {
        chars: Chars::ascii(),
        ..Config::default()
    };
    let mut out = term::emit_into_string(&config, &file, &d)
        .unwrap_or_else(|_| fallback(severity, message, at, help));
    if at.line == 0 {
        // no snippet: name the file as the snippet header would
        let first = out.find('\n').map_or(out.len(), |i| i + 1);
        out.insert_str(first, &format!("  --> {}\n", at.file));
    }
    out
}

/// The plain form (codespan cannot fail on a source built as above; kept for safety).
fn fallback(severity: Severity, message: &str, at: &Location, help: Option<&str>) -> String {
    let word = match severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let mut out = format!("{word}: {message}\n  --> {at}\n");
    if let Some(h) = help {
        out.push_str(&format!("  = {h}\n"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column() {
        let text = "a = 1\nbb = \"F[1,2] z\"\n";
        let at = Location::of("p.toml", text, Span::new(14, 15));
        assert_eq!((at.line, at.column, at.width), (2, 9, 1));
        assert_eq!(at.line_text, "bb = \"F[1,2] z\"");
        let shown = render("unknown variable `z`", &at, Some("expected a state name"));
        assert!(shown.contains("p.toml:2:9"), "{shown}");
        assert!(shown.contains("        ^"), "{shown}");
    }

    #[test]
    fn a_warning_is_rendered_like_an_error() {
        let text = "spec = \"a U[0,2] b & c\"\n";
        let at = Location::of("p.toml", text, Span::new(17, 22));
        let shown = render_warning("mixed", &at, Some("add parentheses"));
        assert!(shown.starts_with("warning: mixed"), "{shown}");
        assert!(shown.contains("p.toml:1:18"), "{shown}");
        assert!(shown.contains("^^^^^"), "{shown}");
    }

    #[test]
    fn past_the_end_is_clamped() {
        let at = Location::of("f", "abc", Span::new(10, 12));
        assert_eq!((at.line, at.column), (1, 4));
    }
}
