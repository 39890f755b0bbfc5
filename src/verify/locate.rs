//! Finding a certificate's problem file from wherever `verify` or `plot` runs
//! (docs/DESIGN.md §6 "Where the problem is"): a certificate records the path as given
//! to `synth`/`check` (relative to the folder they ran in) and, since issue 22, the
//! file's absolute path too.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::certificate::ProblemRef;

/// The problem file found for a certificate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Located {
    /// The file to load.
    pub path: PathBuf,
    /// Whether its SHA-256 is the certificate's (false: the file exists but differs; the
    /// verification will reject it).
    pub matches: bool,
}

/// The places a certificate's problem may be, in the order tried: the recorded path
/// (relative to the current folder), the recorded absolute path, the recorded path
/// relative to the certificate's folder and to each folder above it (a certificate kept
/// inside the checkout it was made in, moved with it), and the file's name beside the
/// certificate.
pub fn problem_candidates(cert: &Path, r: &ProblemRef) -> Vec<PathBuf> {
    let recorded = PathBuf::from(&r.path);
    let mut out = vec![recorded.clone()];
    out.extend(r.canonical.as_ref().map(PathBuf::from));
    let dir = match cert.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
    if recorded.is_relative() {
        out.extend(dir.ancestors().map(|a| a.join(&recorded)));
    }
    out.extend(recorded.file_name().map(|n| dir.join(n)));
    let mut seen = Vec::new();
    out.retain(|p| {
        let key = std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
        if seen.contains(&key) {
            false
        } else {
            seen.push(key);
            true
        }
    });
    out
}

/// Finds the problem of the certificate at `cert`: the first candidate
/// ([`problem_candidates`]) whose SHA-256 is the certificate's, else the first that
/// exists. `Err`: none exists; the message names the places tried and `--problem`.
pub fn locate_problem(cert: &Path, r: &ProblemRef) -> Result<Located, String> {
    let candidates = problem_candidates(cert, r);
    let existing: Vec<&PathBuf> = candidates.iter().filter(|p| p.is_file()).collect();
    if let Some(p) = existing
        .iter()
        .find(|p| sha256_of(p).as_deref() == Some(&r.sha256))
    {
        return Ok(Located {
            path: (*p).clone(),
            matches: true,
        });
    }
    match existing.first() {
        Some(p) => Ok(Located {
            path: (*p).clone(),
            matches: false,
        }),
        None => Err(format!(
            "error: cannot find the problem file of {}: `{}` is not at any of\n{}\n  = help: give the problem file with `--problem FILE`",
            cert.display(),
            r.path,
            candidates
                .iter()
                .enumerate()
                .map(|(i, p)| if i == 0 && p.is_relative() {
                    format!("    {} (from the current folder)", p.display())
                } else {
                    format!("    {}", p.display())
                })
                .collect::<Vec<_>>()
                .join("\n")
        )),
    }
}

/// SHA-256 of a file (lowercase hex), as `Problem::from_toml` computes it; `None` when
/// it cannot be read within the input size limit.
fn sha256_of(path: &Path) -> Option<String> {
    let text = crate::io::read_input(path).ok()?;
    Some(
        Sha256::digest(text.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(path: &str, sha256: String, canonical: Option<String>) -> ProblemRef {
        ProblemRef {
            name: "p".into(),
            path: path.into(),
            sha256,
            canonical,
        }
    }

    #[test]
    fn the_recorded_path_relative_to_the_certificate_and_the_absolute_path() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("checkout");
        std::fs::create_dir_all(root.join("problems")).unwrap();
        std::fs::create_dir_all(root.join("out")).unwrap();
        let text = "name = \"p\"\n";
        std::fs::write(root.join("problems/p.toml"), text).unwrap();
        let sha = sha256_of(&root.join("problems/p.toml")).unwrap();
        let cert = root.join("out/c.json");
        // made in `checkout/`, the certificate in `checkout/out/`: found from the
        // certificate's parent folder
        let r = reference("problems/p.toml", sha.clone(), None);
        let found = locate_problem(&cert, &r).unwrap();
        assert!(found.matches);
        assert!(found.path.ends_with("checkout/problems/p.toml"));
        // the absolute path, from a certificate far away
        let abs = std::fs::canonicalize(root.join("problems/p.toml")).unwrap();
        let r = reference(
            "elsewhere/p2.toml",
            sha.clone(),
            Some(abs.display().to_string()),
        );
        let far = dir.path().join("c.json");
        assert_eq!(locate_problem(&far, &r).unwrap().path, abs);
        // a file of the same name with other content: found, but not a match
        let r = reference("problems/p.toml", "00".into(), None);
        assert!(!locate_problem(&cert, &r).unwrap().matches);
        // nowhere: the message names `--problem`
        let r = reference("nowhere/q.toml", sha, None);
        let e = locate_problem(&cert, &r).unwrap_err();
        assert!(e.contains("--problem"), "{e}");
        assert!(e.contains("nowhere/q.toml"), "{e}");
    }
}
