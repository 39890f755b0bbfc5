//! Regions named by regions: `R1 = "R0 & R0"`, …, `R24 = "R23 & R23"` (a file of under
//! a kilobyte that, copied out, is sixteen million atoms) is resolved once per region and
//! a region named twice in one conjunction kept once, so every command takes it in well
//! under a second and a few megabytes; a chain that does multiply is a DAG (each region
//! one shared node), so every command takes it in as little. One test in this file: the
//! memory figure is the largest child's.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{children_max_rss_kib, code, ctx, run, stdout, tmp, write};

/// The tiny cooperative problem (`x[t+1] = x[t] + uL + uF`, horizon 2) with the regions
/// `R0 = "x >= -5"` and `R{i}` = `body(i)` for `i` in `1..=levels`, and `G[0,2] R{levels}`
/// in the leader spec.
fn chained(dir: &Path, levels: usize, body: impl Fn(usize) -> String) -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/small/cooperative_1d.toml"),
    )
    .unwrap();
    let mut regions = String::from("[regions]\nR0 = \"x >= -5\"\n");
    for i in 1..=levels {
        regions.push_str(&format!("R{i} = \"{}\"\n", body(i)));
    }
    let text = text
        .replace("[leader]", &format!("{regions}\n[leader]"))
        .replace(
            "spec = \"F[2,2] x >= 1\"",
            &format!("spec = \"F[2,2] x >= 1 & G[0,2] R{levels}\""),
        );
    write(dir, "chain.toml", &text)
}

fn timed(args: &[&str]) -> (std::process::Output, Duration) {
    let t = Instant::now();
    let o = run(args);
    (o, t.elapsed())
}

#[test]
fn regions_are_resolved_once_not_copied() {
    let dir = tmp();
    // the baseline: the same commands on the problem without regions
    let plan = write(dir.path(), "plan.json", "{\"leader\": [[0], [0]]}\n");
    let trace = write(dir.path(), "t.csv", "x\n0\n1\n2\n");
    let plain = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems/small/cooperative_1d.toml")
        .display()
        .to_string();
    let _ = run(&["synth", &plain, "-q"]);
    let baseline = children_max_rss_kib();

    let p = chained(dir.path(), 24, |i| format!("R{} & R{}", i - 1, i - 1));
    assert!(std::fs::metadata(&p).unwrap().len() < 2_000);
    let svg = dir.path().join("c.svg").display().to_string();
    let runs: [(&str, Vec<&str>, &str); 4] = [
        ("parse", vec!["parse", &p], "R24"),
        ("check", vec!["check", &p, &plan], "verdict: cooperative"),
        (
            "synth",
            vec!["synth", &p, "-q", "--svg", &svg],
            "verdict: cooperative",
        ),
        (
            "robustness",
            vec!["robustness", &p, "--trace", &trace],
            "robustness",
        ),
    ];
    for (name, args, shows) in &runs {
        let (o, took) = timed(args);
        assert_eq!(code(&o), 0, "{name}: {}", ctx(&o));
        assert!(stdout(&o).contains(shows), "{name}: {}", ctx(&o));
        // (a second on an idle machine; the margin is for a loaded one)
        assert!(took < Duration::from_secs(5), "{name} took {took:?}");
    }
    let rss = children_max_rss_kib();
    assert!(
        rss < baseline + 64 * 1024,
        "the largest run used {rss} KiB, the problem without regions {baseline} KiB"
    );

    // a chain that does multiply (each region twice, under different operators: 2^24
    // copies of R0 written out) is a DAG of a node or two per region: every command,
    // each engine, the certificate verified, the closed loop's step files written with
    // regions of their own
    let p = chained(dir.path(), 24, |i| {
        format!("(R{} | x >= {i}) & !!R{}", i - 1, i - 1)
    });
    let cert = dir.path().join("m.json").display().to_string();
    let steps = dir.path().join("mpc").display().to_string();
    let runs: [(&str, Vec<&str>, &str); 9] = [
        ("parse", vec!["parse", &p], "R24"),
        ("check", vec!["check", &p, &plan], "verdict: cooperative"),
        (
            "synth",
            vec!["synth", &p, "-q", "-o", &cert, "--svg", &svg],
            "verdict: cooperative",
        ),
        ("verify", vec!["verify", &cert], "[ok]"),
        (
            "qe",
            vec!["synth", &p, "-q", "--engine", "qe"],
            "verdict: cooperative",
        ),
        (
            "milp",
            vec!["synth", &p, "-q", "--engine", "milp", "--max-iters", "3"],
            "verdict: cooperative",
        ),
        (
            "robustness",
            vec!["robustness", &p, "--trace", &trace, "--subformulas"],
            "robustness",
        ),
        (
            "simulate",
            vec!["simulate", &p, &cert],
            "leader spec: satisfied",
        ),
        ("mpc", vec!["mpc", &p, "--out", &steps], "played trajectory"),
    ];
    for (name, args, shows) in &runs {
        let (o, took) = timed(args);
        assert_eq!(code(&o), 0, "{name}: {}", ctx(&o));
        assert!(stdout(&o).contains(shows), "{name}: {}", ctx(&o));
        assert!(took < Duration::from_secs(5), "{name} took {took:?}");
    }
    // the step file names its shared regions, and is as small as the DAG
    let step = std::fs::read_to_string(dir.path().join("mpc/step-001.toml")).unwrap();
    assert!(step.contains("step1_R23 = "), "{step}");
    assert!(step.len() < 8_000, "{} bytes", step.len());
    let (o, _) = timed(&[
        "verify",
        &dir.path()
            .join("mpc/step-001.cert.json")
            .display()
            .to_string(),
    ]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));

    // `<->` names each operand twice: 30 nested are shared too
    let mut f = String::from("x >= 1");
    for i in 0..30 {
        f = format!("(x >= {i} <-> ({f}))");
    }
    let iff = chained(dir.path(), 1, |_| format!("{f} | x >= -100"));
    let (o, took) = timed(&["synth", &iff, "-q"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(took < Duration::from_secs(5), "nested <-> took {took:?}");
    let rss = children_max_rss_kib();
    assert!(
        rss < baseline + 64 * 1024,
        "the largest run used {rss} KiB, the problem without regions {baseline} KiB"
    );
}
