//! SIGINT during `synth`: the run stops — the query in flight cut — and writes
//! its certificate — the best certified plan if any, else the last plan, *uncertified*
//! (verdict `unknown`, exit 3) — and exits cleanly; a second SIGINT quits at once (130).

mod common;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{children_max_rss_kib, json, tmp};

fn spawn(cert: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args([
            "synth",
            "problems/paper/double_integrator.toml",
            "--solution",
            "cooperative",
            "-q",
            "-o",
            cert,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs")
}

fn sigint(child: &Child) {
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok);
}

#[test]
fn sigint_stops_synth_cleanly_with_the_plan() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let child = spawn(&cert);
    // the first synthesis step of the paper's cooperative case takes seconds here
    std::thread::sleep(Duration::from_millis(800));
    sigint(&child);
    let t = Instant::now();
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code().expect("exited, not killed by the signal");
    // (the query in flight is cut: within moments)
    assert!(
        t.elapsed() < Duration::from_secs(10),
        "took {:?}",
        t.elapsed()
    );
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(stdout.contains("interrupted"), "{stdout}");
    let c = json(&cert);
    match code {
        3 => {
            assert_eq!(c["verdict"], "unknown");
            assert_eq!(c["certified"], false);
            // the last plan, uncertified, when a step had found one before the signal;
            // none when the signal cut the first step's query
            assert!(
                c["leader_plan"].is_array() || c["leader_plan"].is_null(),
                "{c}"
            );
        }
        // (a fast machine certified a plan before the signal: it is reported, certified)
        0 => {
            assert_eq!(c["verdict"], "cooperative");
            common::assert_verifies(&cert);
        }
        other => panic!("exit {other}: {stdout}{stderr}"),
    }
}

#[test]
fn a_second_sigint_quits_at_once() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let child = spawn(&cert);
    std::thread::sleep(Duration::from_millis(800));
    sigint(&child);
    std::thread::sleep(Duration::from_millis(100));
    sigint(&child);
    let t = Instant::now();
    let out = child.wait_with_output().unwrap();
    // 130 when the second signal landed mid-step; 3 (or 0) when the run had already stopped
    let code = out.status.code().expect("exited, not killed by the signal");
    assert!(matches!(code, 130 | 3 | 0), "exit {code}");
    assert!(t.elapsed() < Duration::from_secs(60));
}

/// `synth ARGS -q -o CERT` on the horizon-50 double integrator with `--engine qe`: its
/// first exists-forall query runs for minutes, longer than any test waits.
fn spawn_long(cert: &str, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args([
            "synth",
            "problems/scaling/double_integrator_h50.toml",
            "--engine",
            "qe",
            "-q",
            "-o",
            cert,
        ])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs")
}

/// What a run cut in its first query reports: exit 3, the certificate `unknown` with no
/// plan, the stop named on stdout.
fn assert_cut(out: &std::process::Output, cert: &str, stop: &str) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stdout}{stderr}");
    assert!(stdout.contains(stop), "{stdout}{stderr}");
    let c = json(cert);
    assert_eq!(c["verdict"], "unknown", "{stdout}");
    assert_eq!(c["certified"], false);
}

#[test]
fn sigint_cuts_the_query_in_flight() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let child = spawn_long(&cert, &[]);
    // well inside the first query (it was not cut: the run went on for minutes)
    std::thread::sleep(Duration::from_millis(1500));
    sigint(&child);
    let t = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(
        t.elapsed() < Duration::from_secs(10),
        "took {:?} after the signal",
        t.elapsed()
    );
    assert_cut(&out, &cert, "interrupted");
}

#[test]
fn the_deadline_cuts_the_query_in_flight() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let t = Instant::now();
    let out = spawn_long(&cert, &["--timeout", "2", "--solution", "cooperative"])
        .wait_with_output()
        .unwrap();
    assert!(
        t.elapsed() < Duration::from_secs(12),
        "took {:?}",
        t.elapsed()
    );
    assert_cut(&out, &cert, "timeout");
}

/// SIGINT during one HiGHS solve: `problems/plain/market_split_milp.toml`'s first
/// MILP runs for minutes (branch and bound cannot decide a market-split instance), and
/// HiGHS' interrupt callback ends it at the signal (before, the signal waited for the
/// solve: a `--timeout` bounded it, nothing else).
#[test]
fn sigint_cuts_a_highs_solve_in_flight() {
    let dir = tmp();
    let cert = dir.path().join("c.json").display().to_string();
    let child = Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args([
            "synth",
            "problems/plain/market_split_milp.toml",
            "--engine",
            "milp",
            "-q",
            "-o",
            &cert,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    std::thread::sleep(Duration::from_millis(1500));
    sigint(&child);
    let t = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?} after the signal",
        t.elapsed()
    );
    assert_cut(&out, &cert, "interrupted");
}

/// The memory limit (`STACKSTL_MAX_MEMORY`): a horizon-1,000 problem, whose encoding
/// grows past 300 MiB within seconds (its states substituted as affine functions of
/// every earlier input), ends with exit 3 and says why, instead of growing for a minute
/// to gigabytes (docs/BENCHMARKS.md "Long horizons").
/// A 1-D problem of horizon 1,000 with a one-atom leader spec: its CEGIS encoding takes
/// gigabytes and tens of seconds to build.
fn long_problem(dir: &std::path::Path) -> String {
    common::long_1d(dir, "long.toml", 1000, "G[1000,1000] x >= -10")
}

/// `--timeout` holds within its documented slack even where a phase cannot be
/// interrupted: the long problem's first iteration (41–44 s under `--timeout 20` before)
/// ends within the limit plus `HARD_SLACK` (10 s), exit 3.
#[test]
fn the_timeout_holds_through_a_long_build() {
    let dir = tmp();
    let problem = long_problem(dir.path());
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args([
            "synth",
            &problem,
            "--timeout",
            "2",
            "--solution",
            "cooperative",
            "--max-iters",
            "1",
            "-q",
        ])
        .output()
        .expect("the binary runs");
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 2 s + 10 s of slack, and the machine's noise
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
}

/// The MILP variant's loop runs on a worker as the exact loop's does: building its model
/// of 1,500 steps of nested windows (`G[0,500] F[0,500] G[0,500]`, hundreds of thousands
/// of rows) and handing it to HiGHS see no interrupt, and that took 8.9 s under
/// `--timeout 3` (13.1 s at 3,000 steps, no certificate). Now the run ends a second past
/// its limit (`interrupt::DETACHED_SLACK`) with its certificate.
#[test]
fn the_milp_variant_ends_within_its_timeout_through_a_long_build() {
    let dir = tmp();
    let problem = common::long_1d(
        dir.path(),
        "nested.toml",
        1500,
        "G[0,500] F[0,500] G[0,500] x >= -10",
    );
    let cert = dir.path().join("nested.json");
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args([
            "synth",
            &problem,
            "--engine",
            "milp",
            "--timeout",
            "2",
            "-q",
            "-o",
        ])
        .arg(&cert)
        .output()
        .expect("the binary runs");
    let took = t.elapsed();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 2 s, the second the run waits for its worker, and the machine's noise
    assert!(took < Duration::from_secs(6), "{took:?}");
    let text = std::fs::read_to_string(&cert).expect("the run writes its certificate");
    assert!(text.contains("\"verdict\": \"unknown\""), "{text}");
    assert!(text.contains("\"engine\": \"milp\""), "{text}");
}

#[test]
fn the_memory_limit_stops_a_run() {
    let dir = tmp();
    let problem = long_problem(dir.path());
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args(["synth", &problem, "--timeout", "120", "-q"])
        .env("STACKSTL_MAX_MEMORY", "300M")
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stdout}{stderr}");
    assert!(
        stderr.contains("over its limit of 300 MiB (STACKSTL_MAX_MEMORY)"),
        "{stderr}"
    );
    // stopped as at a timeout (the summary names the stop), or at once in a build
    assert!(
        stdout.contains("memory-limit") || stderr.contains("exiting (unknown, exit 3"),
        "{stdout}{stderr}"
    );
    assert!(t.elapsed() < Duration::from_secs(60), "{:?}", t.elapsed());
    // a bad limit is bad input
    let o = Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args(["synth", &problem, "-q"])
        .env("STACKSTL_MAX_MEMORY", "lots")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("STACKSTL_MAX_MEMORY"));
}

/// `--max-memory` sets the same limit and wins over the environment: far below what the
/// process holds, a run of case 1 is stopped at once (exit 3) by a note that names the
/// option; a size it cannot read is bad input.
#[test]
fn the_memory_limit_is_set_by_the_option_over_the_environment() {
    let problem = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper/double_integrator.toml"
    );
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args([
            "synth",
            problem,
            "--timeout",
            "60",
            "-q",
            "--max-memory",
            "1K",
        ])
        .env("STACKSTL_MAX_MEMORY", "lots")
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("over its limit of 1 KiB (--max-memory)"),
        "{stderr}"
    );
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    let o = Command::new(env!("CARGO_BIN_EXE_stackstl"))
        .args(["--max-memory", "lots", "synth", problem, "-q"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--max-memory"));
}

/// The large rows of the long-horizon table (docs/BENCHMARKS.md "Long horizons"), for
/// `make soak`: horizon 10,000 with `G[0,10000]`, `G[0,3000] F[0,3000] G[0,3000]` over
/// 9,000 steps and `x >= -10 U[0,2000] x >= 5` over 2,000, by `cegis`, `qe` and `milp`,
/// each under `--timeout 30`. The loop and each `qe` kind run on a worker that the run leaves
/// behind a second past its time (`interrupt::detached`: an encoding's construction and
/// Z3's quantifier projection do not see the interrupt), so every row ends within 34 s
/// with a certificate (`unknown`); `qe`'s 10,000 and 2,000 rows took 38.6 and 40.3 s
/// before, inside that projection, and the loop's 30.6–33.2 s. All in under 5 GB (at
/// most 3.9 GB measured, `qe` at 10,000, its first kind's worker still holding its memory
/// beside the second's; with affine states 4–7 GB each: the engines encode states as
/// variables at these horizons). The MILP variant's rows ended at 40.4 s without a
/// certificate (the overrun bound, in the model's construction), 35.3 s at 2,000, before
/// its loop ran on a worker too; 31.3–31.4 s and at most 3.8 GB after.
#[test]
#[ignore = "minutes and gigabytes: make soak"]
fn large_horizons_end_within_the_timeout() {
    let dir = tmp();
    for (n, spec, engine) in [
        (10_000, "G[0,10000] x >= -10", "cegis"),
        (9_000, "G[0,3000] F[0,3000] G[0,3000] x >= -10", "cegis"),
        (2_000, "x >= -10 U[0,2000] x >= 5", "cegis"),
        (10_000, "G[0,10000] x >= -10", "qe"),
        (9_000, "G[0,3000] F[0,3000] G[0,3000] x >= -10", "qe"),
        (2_000, "x >= -10 U[0,2000] x >= 5", "qe"),
        (10_000, "G[0,10000] x >= -10", "milp"),
        (9_000, "G[0,3000] F[0,3000] G[0,3000] x >= -10", "milp"),
        (2_000, "x >= -10 U[0,2000] x >= 5", "milp"),
    ] {
        let problem = common::long_1d(dir.path(), &format!("large_{n}.toml"), n, spec);
        let cert = dir.path().join(format!("large_{n}_{engine}.json"));
        let _ = std::fs::remove_file(&cert);
        let t = Instant::now();
        let out = Command::new(env!("CARGO_BIN_EXE_stackstl"))
            .args([
                "synth",
                &problem,
                "--engine",
                engine,
                "--timeout",
                "30",
                "-q",
                "-o",
            ])
            .arg(&cert)
            .output()
            .expect("the binary runs");
        let took = t.elapsed();
        assert_eq!(out.status.code(), Some(3), "{spec} ({engine})");
        assert!(
            took < Duration::from_secs(34),
            "{spec} ({engine}): {took:?}"
        );
        let text = std::fs::read_to_string(&cert).expect("the run writes its certificate");
        assert!(text.contains("\"verdict\": \"unknown\""), "{spec}: {text}");
    }
    let rss = children_max_rss_kib();
    assert!(rss < 5 * 1024 * 1024, "the largest run used {rss} KiB");
}
