//! Command-line hygiene, part 2 (issue 22 item 8), through the built binary: options the
//! chosen engine ignores are warned about, pictures are SVG or PNG or refused, no Rust
//! `Debug` text in human output, long rationals shown by their decimal first, HiGHS named
//! for the MILP engine, every option's default in `--help`, a trace's leading time
//! column, and the default cost without `[cost]`.

mod common;

use std::path::Path;
use std::process::Output;

use common::{code, ctx, json, run, stderr, stdout, tmp, write};

const PROBLEM: &str = "problems/small/cooperative_1d.toml";

#[test]
fn options_the_engine_ignores_are_warned_about() {
    let o = run(&[
        "synth",
        PROBLEM,
        "-q",
        "--precision",
        "1/10",
        "--big-m",
        "50",
    ]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning: --precision does nothing with --engine cegis"),
        "{}",
        ctx(&o)
    );
    assert!(
        e.contains("warning: --big-m does nothing with --engine cegis"),
        "{}",
        ctx(&o)
    );
    let o = run(&[
        "synth",
        PROBLEM,
        "-q",
        "--engine",
        "qe",
        "--no-robust-step",
        "--epsilon",
        "1e-5",
    ]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(
        stderr(&o).contains("warning: --no-robust-step does nothing with --engine qe"),
        "{}",
        ctx(&o)
    );
    assert!(
        stderr(&o).contains("warning: --epsilon does nothing with --engine qe"),
        "{}",
        ctx(&o)
    );
    // the engine's own options, and defaults, are not warned about
    let o = run(&[
        "synth",
        PROBLEM,
        "-q",
        "--engine",
        "milp",
        "--epsilon",
        "1e-5",
        "--max-iters",
        "20",
    ]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(!stderr(&o).contains("warning"), "{}", ctx(&o));
}

#[test]
fn pictures_are_svg_or_png_or_refused() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let png = dir.path().join("c.png").display().to_string();
    let o = run(&["synth", PROBLEM, "-q", "-o", &cert, "--svg", &png]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "synth --svg x.png is a PNG"
    );
    let png2 = dir.path().join("p.PNG").display().to_string();
    let o = run(&["plot", &cert, "-o", &png2]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let bytes = std::fs::read(&png2).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "plot -o x.PNG is a PNG"
    );
    assert!(bytes.len() > 10_000, "not blank: {} bytes", bytes.len());
    // an SVG is still an SVG
    let svg = dir.path().join("p.svg").display().to_string();
    let o = run(&["plot", &cert, "-o", &svg]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // anything else is refused before anything is drawn or run
    for (args, name) in [
        (vec!["plot", &cert, "-o"], "p.pdf"),
        (vec!["synth", PROBLEM, "-q", "--svg"], "s.jpg"),
    ] {
        let out = dir.path().join(name).display().to_string();
        let mut a = args.clone();
        a.push(&out);
        let o = run(&a);
        assert_eq!(code(&o), 2, "{}", ctx(&o));
        assert!(
            stderr(&o).contains("SVG (`.svg`) or PNG (`.png`)"),
            "{}",
            ctx(&o)
        );
        assert!(!Path::new(&out).exists());
    }
}

/// Rust `Debug` renderings that must never reach a human report.
const DEBUG_TEXT: &[&str] = &["Some(", "None", "Ratio {", "Unknown(", "\\\"", "BigInt"];

fn no_debug_text(o: &Output, what: &str) {
    for d in DEBUG_TEXT {
        assert!(
            !stdout(o).contains(d) && !stderr(o).contains(d),
            "{what}: `{d}` in the output\n{}",
            ctx(o)
        );
    }
}

#[test]
fn no_debug_text_in_human_output() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("synth", vec!["synth", PROBLEM, "-o", &cert]),
        ("verify", vec!["verify", &cert]),
        ("synth milp", vec!["synth", PROBLEM, "--engine", "milp"]),
        ("synth qe", vec!["synth", PROBLEM, "--engine", "qe", "-q"]),
        (
            "synth timeout",
            vec![
                "synth",
                "problems/paper/double_integrator.toml",
                "-q",
                "--timeout",
                "0.2",
            ],
        ),
        (
            "check timeout",
            vec![
                "check",
                "problems/paper/double_integrator.toml",
                "problems/paper/plans/refuted.json",
                "--timeout",
                "0.01",
            ],
        ),
    ];
    for (what, args) in cases {
        let o = run(&args);
        assert!(code(&o) != 2, "{what}: {}", ctx(&o));
        no_debug_text(&o, what);
    }
}

/// The source holds no `{…:?}` outside tests, except where a line says why
/// (`debug-ok`): every user-facing string is written with `Display`.
#[test]
fn no_debug_formatting_in_the_sources() {
    fn walk(dir: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with("tests.rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                // the unit tests at the end of a file are not user-facing
                let body = text.split("#[cfg(test)]").next().unwrap_or("");
                for (i, line) in body.lines().enumerate() {
                    let t = line.trim_start();
                    if t.starts_with("//") || line.contains("debug-ok") {
                        continue;
                    }
                    if line.contains(":?}") || line.contains(":#?}") {
                        out.push(format!("{}:{}: {}", p.display(), i + 1, t));
                    }
                }
            }
        }
    }
    let mut found = Vec::new();
    walk(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut found,
    );
    assert!(found.is_empty(), "Debug formatting:\n{}", found.join("\n"));
}

#[test]
fn long_rationals_print_their_decimal_first() {
    let dir = tmp();
    // x[2] = 1 + 10^-200: robustness of F[2,2] x >= 1 is 10^-200 (a 202-character text)
    let big = format!("1{}", "0".repeat(200));
    let plus_one = format!("1{}1", "0".repeat(199));
    let trace = write(dir.path(), "t.csv", &format!("x\n0\n1\n{plus_one}/{big}\n"));
    let o = run(&["robustness", PROBLEM, "--trace", &trace]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let out = stdout(&o);
    assert!(
        out.contains("robustness: ≈ 1.000000e-200 (exact: 1/100000…000000, 202 digits)"),
        "{out}"
    );
    assert!(!out.contains(&big), "the 201 digits are not printed: {out}");
    // the machine form keeps every digit
    let o = run(&["robustness", PROBLEM, "--trace", &trace, "--json"]);
    assert!(stdout(&o).contains(&format!("1/{big}")), "{}", ctx(&o));
    // short ones as before
    let short = write(dir.path(), "s.csv", "x\n0\n1\n3/2\n");
    let o = run(&["robustness", PROBLEM, "--trace", &short]);
    assert!(
        stdout(&o).contains("robustness: 1/2 (≈ 0.500000)"),
        "{}",
        ctx(&o)
    );
}

#[test]
fn the_milp_engine_names_highs() {
    let o = run(&["synth", PROBLEM, "-q", "--engine", "milp"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let line = stdout(&o)
        .lines()
        .find(|l| l.starts_with("solver:"))
        .map(str::to_string)
        .unwrap_or_default();
    assert!(line.starts_with("solver: HiGHS "), "{line}");
    assert!(line.contains("z3 "), "Z3 made the exact checks: {line}");
    let o = run(&["synth", PROBLEM, "-q"]);
    assert!(stdout(&o).contains("solver: z3 "), "{}", ctx(&o));
}

/// Every option that takes a value states its default in `--help` (clap's `[default: …]`
/// or the help text's own "default"), apart from output files, required arguments and
/// `--formula` (the alternative to `--spec`).
#[test]
fn every_help_states_its_defaults() {
    const EXEMPT: &[&str] = &[
        "--output",
        "--svg",
        "--emit-mps",
        "--emit-smt2",
        "--trace",
        "--param",
        "--help",
        "--version",
    ];
    for cmd in [
        "synth",
        "check",
        "verify",
        "plot",
        "bench",
        "robustness",
        "simulate",
        "sweep",
    ] {
        let o = run(&[cmd, "--help"]);
        assert_eq!(code(&o), 0, "{}", ctx(&o));
        let help = stdout(&o);
        let options = help.split("\nOptions:\n").nth(1).unwrap_or("");
        let options = options.split("\nExit codes").next().unwrap_or("");
        // blocks: an option line starts with `  -x, --long` or `      --long`
        let mut blocks: Vec<(String, String)> = Vec::new();
        for line in options.lines() {
            let t = line.trim_start();
            let indent = line.len() - t.len();
            if t.starts_with('-') && indent <= 6 {
                let long = t
                    .split_whitespace()
                    .find(|w| w.starts_with("--"))
                    .unwrap_or(t)
                    .trim_end_matches(',')
                    .to_string();
                blocks.push((long, t.to_string()));
            } else if let Some(b) = blocks.last_mut() {
                b.1.push('\n');
                b.1.push_str(t);
            }
        }
        assert!(!blocks.is_empty(), "{cmd}: no options parsed from\n{help}");
        for (long, text) in &blocks {
            let takes_value = text.lines().next().unwrap_or("").contains('<');
            if !takes_value || EXEMPT.contains(&long.as_str()) {
                continue;
            }
            if cmd == "robustness" && long == "--formula" {
                continue;
            }
            if cmd == "plot" && long == "--output" {
                continue;
            }
            assert!(
                text.to_lowercase().contains("default"),
                "{cmd} {long}: no default stated:\n{text}"
            );
        }
    }
}

#[test]
fn a_trace_with_a_leading_time_column_is_read() {
    let dir = tmp();
    for (name, text) in [
        ("t.csv", "t,x\n0,0\n1,1\n2,2\n"),
        ("time.csv", "Time,x\n0,0\n1,1\n2,2\n"),
        ("ts.csv", "timestamp,x\n0,0\n0.5,1\n1,2\n"),
    ] {
        let trace = write(dir.path(), name, text);
        let o = run(&["robustness", PROBLEM, "--trace", &trace]);
        assert_eq!(code(&o), 0, "{name}: {}", ctx(&o));
        assert!(stdout(&o).contains("robustness: 1 "), "{name}: {}", ctx(&o));
    }
    let bad = write(dir.path(), "bad.csv", "t,x\n0,0\n2,1\n3,2\n");
    let o = run(&["robustness", PROBLEM, "--trace", &bad]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("not uniform"), "{}", ctx(&o));
    assert!(stderr(&o).contains("bad.csv:4:1"), "located: {}", ctx(&o));
}

/// Without `[cost]` the cost is −ρ(φL) (effort weight 0, robustness weight 1), as the
/// README and docs/DESIGN.md §1 say.
#[test]
fn the_default_cost_is_minus_the_robustness_and_documented() {
    let dir = tmp();
    let problem = "problems/small/chase_2d.toml";
    let text = std::fs::read_to_string(problem).unwrap();
    assert!(!text.contains("[cost]"), "chase_2d has no [cost]");
    let cert = dir.path().join("c.json").display().to_string();
    let o = run(&["synth", problem, "-q", "-o", &cert]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let c = json(&cert);
    let w = &c["worst_case"];
    assert_ne!(w["effort"], "0", "the plan has effort, which costs nothing");
    let rho = stackstl::rational::parse_rational(w["leader_robustness"].as_str().unwrap()).unwrap();
    let cost = stackstl::rational::parse_rational(w["cost"].as_str().unwrap()).unwrap();
    assert_eq!(cost, -rho);
    let readme = std::fs::read_to_string("README.md").unwrap();
    assert!(readme.contains("Without `[cost]` the cost is `J = −ρ(φL)`"));
    let design = std::fs::read_to_string("docs/DESIGN.md").unwrap();
    assert!(design.contains("Without a `[cost]` table"));
}
