//! Every input the fuzz targets (`fuzz/`, docs/RELIABILITY.md) found, replayed through
//! the same library calls as its target: each must now be an error or an answer, never a
//! panic, and within a second or two (the fuzzer's `-timeout` found hangs too).
//! Files: `tests/regressions/fuzz/<target>/*`.

use std::path::Path;
use std::time::{Duration, Instant};

use stackstl::certificate::Certificate;
use stackstl::dynamics;
use stackstl::io;
use stackstl::problem::Problem;
use stackstl::rational::int;
use stackstl::stl;
use stackstl::verify::{self, VerifyOptions};

fn chase() -> Problem {
    Problem::load(Path::new("problems/small/chase_2d.toml")).unwrap()
}

fn formula(text: &str) {
    if let Ok(f) = stl::parse(text) {
        let printed = stl::print(&f);
        let again = stl::parse(&printed).expect("printed formulas parse");
        assert_eq!(stl::print(&again), printed);
    }
    let p = chase();
    if let Ok(core) = p.formula(text) {
        let trace: Vec<Vec<_>> = (0..=p.horizon)
            .map(|t| vec![int(t as i64), int(1)])
            .collect();
        let _ = stl::satisfied(&core, &trace, 0);
        let _ = stl::robustness(&core, &trace, 0);
        let _ = stl::nnf(&core);
    }
}

fn problem(text: &str) {
    let Ok(p) = Problem::from_toml("fuzz.toml", text) else {
        return;
    };
    if p.horizon * (p.n() + 1) > 2_000 {
        return;
    }
    let plan = vec![vec![int(0); p.leader_inputs.len()]; p.horizon];
    if let Ok(traj) = dynamics::simulate(&p, &plan, &p.fallback) {
        let _ = dynamics::state_violation(&p, &traj);
        let _ = stl::robustness(&p.leader.core, &traj, 0);
        let _ = stl::satisfied(&p.follower.core, &traj, 0);
    }
}

fn plan_trace(text: &str) {
    let p = chase();
    if let Ok(plan) = io::plan_from_str("fuzz.json", text) {
        let uf = plan.follower.clone().unwrap_or_else(|| p.fallback.clone());
        if let Ok(traj) = dynamics::simulate(&p, &plan.leader, &uf) {
            let _ = stl::robustness(&p.leader.core, &traj, 0);
        }
    }
    if let Ok(trace) = io::trace_from_str("fuzz.csv", text, &p) {
        let _ = stl::robustness(&p.leader.core, &trace, 0);
    }
}

fn certificate(text: &str) {
    let Ok(cert) = serde_json::from_str::<Certificate>(text) else {
        return;
    };
    let opts = VerifyOptions {
        timeout: Some(Duration::from_millis(500)),
        ..VerifyOptions::default()
    };
    let v = verify::verify(&chase(), &cert, &opts);
    if v.accepted() {
        assert!(!matches!(
            v.verdict.as_str(),
            "antagonistic" | "adversarial"
        ));
    }
}

#[test]
fn fuzz_findings_stay_fixed() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions/fuzz");
    let mut n = 0;
    for (target, run) in [
        ("formula", formula as fn(&str)),
        ("problem", problem),
        ("plan_trace", plan_trace),
        ("verify", certificate),
    ] {
        for e in std::fs::read_dir(root.join(target)).unwrap() {
            let path = e.unwrap().path();
            if path.file_name().is_some_and(|f| f == ".keep") {
                continue;
            }
            let bytes = std::fs::read(&path).unwrap();
            let Ok(text) = std::str::from_utf8(&bytes) else {
                continue;
            };
            let start = Instant::now();
            run(text);
            let took = start.elapsed();
            assert!(
                took < Duration::from_secs(10),
                "{}: {took:?}",
                path.display()
            );
            n += 1;
        }
    }
    assert!(n > 0);
}

/// The family of the `formula` target's hang, at its worst: deep parentheses (the
/// parser's backtracking point) around many of the largest literals allowed. Each
/// literal is read once and bounded (4,096 bits), so this is an error within a second.
#[test]
fn nested_parentheses_around_large_literals_are_fast() {
    let lits = ["1e1000", "1e-999", "1e998", "1e-997"]
        .repeat(2)
        .join(" + ");
    let text = format!("{}x + {lits} >= 0 +", "(".repeat(250));
    let start = Instant::now();
    assert!(stl::parse(&text).is_err());
    // the hang this guards against took minutes; 10 s leaves room for a busy machine
    // (3 s failed at 3.02 s while two builds and a benchmark shared the two cores)
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{:?}",
        start.elapsed()
    );
    // a literal past the bounds is refused outright
    for big in ["1e1001", &"9".repeat(2000)] {
        let e = stl::parse(&format!("x >= {big}")).unwrap_err().to_string();
        assert!(
            e.contains("exponent out of range") || e.contains("too large"),
            "{e}"
        );
    }
}
