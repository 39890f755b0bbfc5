//! Certificates that travel (issue 22 item 6), through the built binary: `verify` and
//! `plot` find the problem from any folder (the recorded absolute path, the recorded
//! path relative to the certificate's folders), name `--problem` when they cannot, and a
//! figure of a certificate that does not re-check says so.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{code, ctx, stderr, stdout, tmp};

const BIN: &str = env!("CARGO_BIN_EXE_stackstl");
const PROBLEM: &str = "problems/small/cooperative_1d.toml";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `stackstl ARGS` run in `cwd`.
fn run_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the stackstl binary runs")
}

/// A certificate of `PROBLEM` made in the crate root (the path recorded relative to it).
fn certificate(dir: &Path) -> String {
    let cert = dir.join("c.json").display().to_string();
    let o = run_in(root(), &["synth", PROBLEM, "-q", "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    cert
}

#[test]
fn verify_from_another_folder_finds_the_problem() {
    let dir = tmp();
    let cert = certificate(dir.path());
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    assert_eq!(c["problem"]["path"], PROBLEM, "the path as given is kept");
    let canonical = std::fs::canonicalize(root().join(PROBLEM)).unwrap();
    assert_eq!(
        c["problem"]["canonical"].as_str(),
        Some(canonical.display().to_string().as_str()),
        "the absolute path is recorded too"
    );
    // from the certificate's folder, where `problems/…` does not exist
    let o = run_in(dir.path(), &["verify", &cert]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(stdout(&o).contains("ACCEPTED"), "{}", ctx(&o));
    // plot too
    let svg = dir.path().join("c.svg").display().to_string();
    let o = run_in(dir.path(), &["plot", &cert, "-o", &svg]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(!std::fs::read_to_string(&svg)
        .unwrap()
        .contains("id=\"verification\""));
}

/// A checkout moved (the absolute path gone): a certificate kept inside it still finds
/// its problem through the recorded relative path, from the certificate's folders up.
#[test]
fn a_certificate_moved_with_its_checkout_finds_the_problem() {
    let dir = tmp();
    let checkout = dir.path().join("moved");
    std::fs::create_dir_all(checkout.join("problems/small")).unwrap();
    std::fs::create_dir_all(checkout.join("results")).unwrap();
    std::fs::copy(root().join(PROBLEM), checkout.join(PROBLEM)).unwrap();
    let made = tmp();
    let cert = certificate(made.path());
    let mut c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    c["problem"]["canonical"] = "/nonexistent/stackstl/problems/small/cooperative_1d.toml".into();
    let moved = checkout.join("results/c.json");
    std::fs::write(&moved, serde_json::to_string_pretty(&c).unwrap()).unwrap();
    let moved = moved.display().to_string();
    let o = run_in(made.path(), &["verify", &moved]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(stdout(&o).contains("ACCEPTED"), "{}", ctx(&o));
}

#[test]
fn a_problem_that_cannot_be_found_names_problem_option() {
    let dir = tmp();
    let cert = certificate(dir.path());
    let mut c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    c["problem"]["path"] = "gone/p.toml".into();
    c["problem"]["canonical"] = "/nonexistent/gone/p.toml".into();
    std::fs::write(&cert, serde_json::to_string_pretty(&c).unwrap()).unwrap();
    for cmd in ["verify", "plot"] {
        let svg = dir.path().join("p.svg").display().to_string();
        let args: Vec<&str> = match cmd {
            "verify" => vec!["verify", &cert],
            _ => vec!["plot", &cert, "-o", &svg],
        };
        let o = run_in(dir.path(), &args);
        assert_eq!(code(&o), 2, "{cmd}: {}", ctx(&o));
        assert!(stderr(&o).contains("--problem"), "{cmd}: {}", ctx(&o));
        assert!(stderr(&o).contains("gone/p.toml"), "{cmd}: {}", ctx(&o));
        // `--problem` given: accepted again
        let mut with: Vec<&str> = args.clone();
        let p = root().join(PROBLEM).display().to_string();
        with.extend(["--problem", &p]);
        let o = run_in(dir.path(), &with);
        assert_eq!(code(&o), 0, "{cmd} --problem: {}", ctx(&o));
    }
}

/// A forged `optimal`/`cost_bound` is rejected by `verify` (the bound's UNSAT claim is
/// re-derived from `proofs`), and `plot` writes the rejection on the figure.
#[test]
fn a_forged_optimal_is_rejected_and_the_plot_says_so() {
    let dir = tmp();
    let cert = certificate(dir.path());
    let mut c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    // the proofs dropped: `optimal` and `cost_bound` now rest on nothing
    c.as_object_mut().unwrap().remove("proofs");
    assert_eq!(c["optimal"], true);
    let forged = dir.path().join("forged.json");
    std::fs::write(&forged, serde_json::to_string_pretty(&c).unwrap()).unwrap();
    let forged = forged.display().to_string();
    let o = run_in(root(), &["verify", &forged]);
    assert_eq!(code(&o), 1, "{}", ctx(&o));
    assert!(stdout(&o).contains("REJECTED"), "{}", ctx(&o));
    assert!(
        stdout(&o).contains("`optimal` is not backed"),
        "{}",
        ctx(&o)
    );
    assert!(stdout(&o).contains("cost_bound"), "{}", ctx(&o));

    let svg = dir.path().join("forged.svg").display().to_string();
    let o = run_in(root(), &["plot", &forged, "-o", &svg]);
    assert_eq!(code(&o), 0, "the picture is written: {}", ctx(&o));
    assert!(stderr(&o).contains("REJECTED"), "{}", ctx(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the plot is valid XML");
    let banner = doc
        .descendants()
        .find(|n| n.attribute("id") == Some("verification"))
        .expect("a verification banner");
    assert_eq!(banner.attribute("class"), Some("rejected"));
    let words: String = banner
        .descendants()
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join(" ");
    assert!(words.contains("REJECTED by stackstl verify"), "{words}");
    assert!(words.contains("optimal"), "{words}");
}
