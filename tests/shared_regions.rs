//! Regions named by regions: `R1 = "R0 & R0"`, …, `R24 = "R23 & R23"` (a file of under
//! a kilobyte that, copied out, is sixteen million atoms) is resolved once per region and
//! a region named twice in one conjunction kept once, so every command takes it in well
//! under a second and a few megabytes; a chain that does multiply stops with exit 2 and
//! the regions named. One test in this file: the memory figure is the largest child's.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{code, ctx, run, stderr, stdout, tmp, write};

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

/// The largest resident set of any child process waited for so far, in KiB.
#[allow(unsafe_code)]
fn children_max_rss_kib() -> i64 {
    // SAFETY: getrusage fills the zeroed struct it is handed and reads nothing else.
    unsafe {
        let mut u: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::getrusage(libc::RUSAGE_CHILDREN, &mut u), 0);
        u.ru_maxrss
    }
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

    // a chain that does multiply (each region twice, under different operators): exit 2
    // within the limit, the regions named, located in the file
    let p = chained(dir.path(), 24, |i| {
        format!("(R{} | x >= {i}) & R{}", i - 1, i - 1)
    });
    for args in [
        vec!["parse", p.as_str()],
        vec!["check", &p, &plan],
        vec!["synth", &p, "-q"],
    ] {
        let (o, took) = timed(&args);
        assert_eq!(code(&o), 2, "{}", ctx(&o));
        assert!(took < Duration::from_secs(5), "{args:?} took {took:?}");
        let e = stderr(&o);
        assert!(e.contains("grows past 200000 nodes"), "{}", ctx(&o));
        // (regions are checked in name order: R16 is the first past the limit)
        assert!(e.contains("regions R15 -> R14 -> R13"), "{}", ctx(&o));
        assert!(e.contains("-> R1 -> R0:"), "{}", ctx(&o));
        assert!(e.contains("chain.toml:"), "{}", ctx(&o));
        assert!(!e.contains("panicked"), "{}", ctx(&o));
    }
    assert!(children_max_rss_kib() < baseline + 256 * 1024);
}
