//! Reading a certificate file: the size limit, duplicate keys refused, JSON errors
//! located.

use std::path::Path;

use crate::certificate::Certificate;

/// Reads a certificate file (within [`crate::io::read_input`]'s size limit, duplicate keys
/// refused). A JSON or shape error is located (line, column, caret).
pub fn load_certificate(path: &Path) -> Result<Certificate, String> {
    // the size limit and the duplicate-key check of every JSON input
    let text = crate::io::read_input(path).map_err(|e| e.to_string())?;
    crate::io::check_unique_keys(&path.display().to_string(), &text).map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| {
        let name = path.display().to_string();
        let at = if e.line() == 0 {
            crate::diag::Location::file_only(&name)
        } else {
            let line_text = text.lines().nth(e.line() - 1).unwrap_or("").to_string();
            let column = e.column().clamp(1, line_text.chars().count() + 1);
            crate::diag::Location {
                file: name.clone(),
                line: e.line(),
                column,
                line_text,
                width: 1,
            }
        };
        crate::diag::render(
            &format!("{name} is not a stackstl certificate: {e}"),
            &at,
            Some("expected a certificate written by `stackstl synth` or `stackstl check` (README \"Certificates\")"),
        )
    })
}
