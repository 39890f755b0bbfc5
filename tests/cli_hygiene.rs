//! Command-line hygiene (issues 21.4, 22.4, 22.5, 22.8, 25.1, 25.4), through the built
//! binary: atomic outputs that survive a failed write, output paths checked before the
//! run, a closed pipe that is not a panic, deep formulas that are not a stack overflow,
//! duplicate JSON keys rejected, `--max-iters 0` rejected, exit codes in every `--help`,
//! and input files read with a size limit.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{code, ctx, stderr, stdout, tmp};

const BIN: &str = env!("CARGO_BIN_EXE_stackstl");
/// A tiny problem (x[t+1] = x[t] + uL + uF, horizon 2): synth certifies in well under a
/// second; its certificate (~7 KB), picture (~15 KB) and check certificate (~2.4 KB)
/// are all larger than the 2 KiB of `ulimit -f 2`.
const PROBLEM: &str = "problems/small/cooperative_1d.toml";
const PLAN: &str = "{\"leader\": [[0], [0]]}\n";
const TRACE: &str = "x\n0\n1\n2\n";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn problem() -> String {
    root().join(PROBLEM).display().to_string()
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(root())
        .output()
        .expect("the stackstl binary runs")
}

fn run_env(args: &[&str], key: &str, value: &str) -> Output {
    Command::new(BIN)
        .args(args)
        .env(key, value)
        .current_dir(root())
        .output()
        .expect("the stackstl binary runs")
}

/// `stackstl ARGS` under `ulimit -f 2` (2 KiB): every larger file write fails.
fn run_ulimit(args: &[&str]) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg("ulimit -f 2 && exec \"$0\" \"$@\"")
        .arg(BIN)
        .args(args)
        .current_dir(root())
        .output()
        .expect("bash runs")
}

fn no_panic(o: &Output) {
    assert!(!stderr(o).contains("panicked"), "{}", ctx(o));
    assert!(!stderr(o).contains("overflowed"), "{}", ctx(o));
}

/// The names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    common::write(dir, name, text)
}

/// A certificate of [`PROBLEM`] in `dir/name`.
fn certificate(dir: &Path, name: &str) -> String {
    let out = dir.join(name).display().to_string();
    let o = run(&["synth", &problem(), "-q", "-o", &out]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    out
}

// ---------------------------------------------------------------------------------
// 1. Atomic outputs (25.1): a failed write leaves the old file and nothing else; the
//    content goes to stdout, exit 2.

const OLD: &str = "the previous file\n";

/// After a failed write under `ulimit -f 2`: exit 2, a clear message, the previous
/// file unchanged and no temporary file left in `dir`.
fn assert_kept(o: &Output, dir: &Path, file: &str, before: &[String]) {
    no_panic(o);
    assert_eq!(code(o), 2, "{}", ctx(o));
    assert!(stderr(o).contains("error: cannot write"), "{}", ctx(o));
    assert!(stderr(o).contains("unchanged"), "{}", ctx(o));
    assert_eq!(std::fs::read_to_string(file).unwrap(), OLD, "{}", ctx(o));
    assert_eq!(listing(dir), before, "a temporary file was left behind");
}

#[test]
fn synth_output_under_a_file_size_limit_keeps_the_old_certificate() {
    let dir = tmp();
    let out = write(dir.path(), "cert.json", OLD);
    let before = listing(dir.path());
    let o = run_ulimit(&["synth", &problem(), "-q", "-o", &out]);
    assert_kept(&o, dir.path(), &out, &before);
    assert!(
        stderr(&o).contains("printed on stdout instead"),
        "{}",
        ctx(&o)
    );
    // the whole certificate is on stdout, and it verifies
    let printed: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON on stdout");
    assert_eq!(printed["verdict"], "cooperative");
    let saved = write(dir.path(), "saved.json", &stdout(&o));
    let v = run(&["verify", &saved, "--problem", &problem()]);
    assert_eq!(code(&v), 0, "{}", ctx(&v));
    // and the human summary is not lost either
    assert!(stderr(&o).contains("verdict: cooperative"), "{}", ctx(&o));
}

#[test]
fn check_output_under_a_file_size_limit_keeps_the_old_certificate() {
    let dir = tmp();
    let plan = write(dir.path(), "plan.json", PLAN);
    let out = write(dir.path(), "check.json", OLD);
    let before = listing(dir.path());
    let o = run_ulimit(&["check", &problem(), &plan, "-o", &out]);
    assert_kept(&o, dir.path(), &out, &before);
    let printed: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON on stdout");
    assert_eq!(printed["engine"], "check");
}

#[test]
fn verify_output_under_a_file_size_limit_keeps_the_old_certificate() {
    let dir = tmp();
    let cert = certificate(dir.path(), "cert.json");
    let out = write(dir.path(), "again.json", OLD);
    let before = listing(dir.path());
    let o = run_ulimit(&["verify", &cert, "-o", &out]);
    assert_kept(&o, dir.path(), &out, &before);
    let printed: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON on stdout");
    assert_eq!(printed["verdict"], "cooperative");
    assert!(
        stderr(&o).contains("ACCEPTED"),
        "the report goes to stderr\n{}",
        ctx(&o)
    );
}

#[test]
fn plot_output_under_a_file_size_limit_keeps_the_old_picture() {
    let dir = tmp();
    let cert = certificate(dir.path(), "cert.json");
    let out = write(dir.path(), "pic.svg", OLD);
    let before = listing(dir.path());
    let o = run_ulimit(&["plot", &cert, "-o", &out]);
    assert_kept(&o, dir.path(), &out, &before);
    assert!(stdout(&o).trim_end().ends_with("</svg>"), "{}", ctx(&o));
}

#[test]
fn synth_svg_under_a_file_size_limit_keeps_the_old_picture() {
    let dir = tmp();
    let svg = write(dir.path(), "pic.svg", OLD);
    let before = listing(dir.path());
    let o = run_ulimit(&["synth", &problem(), "-q", "--svg", &svg]);
    assert_kept(&o, dir.path(), &svg, &before);
    assert!(stderr(&o).contains("stackstl plot"), "{}", ctx(&o));
}

#[test]
fn outputs_replace_the_old_file_when_the_write_succeeds() {
    let dir = tmp();
    let out = write(dir.path(), "cert.json", OLD);
    let svg = write(dir.path(), "pic.svg", OLD);
    let o = run(&["synth", &problem(), "-q", "-o", &out, "--svg", &svg]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("\"verdict\""));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("</svg>"));
    assert_eq!(listing(dir.path()), ["cert.json", "pic.svg"]);
}

// ---------------------------------------------------------------------------------
// 2. Output paths checked before the run (22.5).

/// An unwritable output path: exit 2 at once, naming the flag and the path, before any
/// synthesis (no progress line on stderr, nothing on stdout).
fn assert_refused_before(o: &Output, flag: &str, why: &str, took: Duration) {
    no_panic(o);
    assert_eq!(code(o), 2, "{}", ctx(o));
    let e = stderr(o);
    assert!(e.starts_with(&format!("error: {flag} ")), "{}", ctx(o));
    assert!(e.contains(why), "{}", ctx(o));
    assert!(e.contains("nothing was run"), "{}", ctx(o));
    assert!(
        !e.contains("iteration"),
        "a progress line: the run started\n{}",
        ctx(o)
    );
    assert!(stdout(o).is_empty(), "{}", ctx(o));
    assert!(took < Duration::from_secs(5), "took {took:?}");
}

fn timed(args: &[&str]) -> (Output, Duration) {
    let t = Instant::now();
    let o = run(args);
    (o, t.elapsed())
}

#[test]
fn synth_output_into_a_missing_folder_is_refused_before_the_run() {
    let dir = tmp();
    let out = dir
        .path()
        .join("no/such/dir/cert.json")
        .display()
        .to_string();
    let (o, t) = timed(&["synth", &problem(), "-o", &out]);
    assert_refused_before(&o, "-o", "does not exist", t);
}

#[test]
fn synth_svg_into_a_missing_folder_is_refused_before_the_run() {
    let dir = tmp();
    let svg = dir.path().join("missing/pic.svg").display().to_string();
    let (o, t) = timed(&["synth", &problem(), "--svg", &svg]);
    assert_refused_before(&o, "--svg", "does not exist", t);
}

#[test]
fn output_into_a_folder_that_refuses_new_files_is_refused_before_the_run() {
    // /proc accepts no new files, even for root (a read-only folder would not stop root)
    let (o, t) = timed(&["synth", &problem(), "-o", "/proc/stackstl-cert.json"]);
    assert_refused_before(&o, "-o", "cannot create a file in /proc", t);
    let (o, t) = timed(&[
        "synth",
        &problem(),
        "--engine",
        "qe",
        "--svg",
        "/proc/x.svg",
    ]);
    assert_refused_before(&o, "--svg", "cannot create a file in /proc", t);
    // a read-only folder, where the permissions apply (not as root)
    let dir = tmp();
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let denied = std::fs::write(ro.join("probe"), "x").is_err();
    let out = ro.join("cert.json").display().to_string();
    let (o, t) = timed(&["synth", &problem(), "-o", &out]);
    if denied {
        assert_refused_before(&o, "-o", "cannot create a file in", t);
    } else {
        assert_eq!(code(&o), 0, "{}", ctx(&o)); // root: the folder is writable
    }
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn output_that_is_a_folder_is_refused_before_the_run() {
    let dir = tmp();
    let d = dir.path().display().to_string();
    let (o, t) = timed(&["synth", &problem(), "-o", &d]);
    assert_refused_before(&o, "-o", "is a directory", t);
}

#[test]
fn check_verify_and_plot_outputs_are_checked_before_the_run() {
    let dir = tmp();
    let plan = write(dir.path(), "plan.json", PLAN);
    let cert = certificate(dir.path(), "cert.json");
    let missing = dir.path().join("missing/out").display().to_string();
    let (o, t) = timed(&["check", &problem(), &plan, "-o", &missing]);
    assert_refused_before(&o, "-o", "does not exist", t);
    let (o, t) = timed(&["verify", &cert, "-o", &missing]);
    assert_refused_before(&o, "-o", "does not exist", t);
    let (o, t) = timed(&["plot", &cert, "-o", &missing]);
    assert_refused_before(&o, "-o", "does not exist", t);
    let (o, t) = timed(&["check", &problem(), &plan, "--emit-smt2", &plan]);
    assert_refused_before(&o, "--emit-smt2", "is a file", t);
}

// ---------------------------------------------------------------------------------
// 3. A closed pipe (22.4): `… --json | head -c 10` must not panic (exit 101).

/// Runs ARGS with stdout (and, with `close_stderr`, stderr) connected to pipes whose
/// reading ends are closed at once, as `| head -c 0` or a reader that quit would.
fn run_into_closed_pipe(args: &[&str], close_stderr: bool) -> (i32, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn stackstl");
    drop(child.stdout.take());
    let mut err = String::new();
    if close_stderr {
        drop(child.stderr.take());
    } else {
        use std::io::Read;
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
    }
    let status = child.wait().unwrap();
    (status.code().unwrap_or(-1), err)
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    // the verdict's exit code is kept (documented in main.rs `say`)
    let (c, err) = run_into_closed_pipe(&["synth", &problem(), "--json", "-q"], false);
    assert_eq!(c, 0, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let (c, err) = run_into_closed_pipe(&["synth", &problem()], false);
    assert_eq!(c, 0, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let dir = tmp();
    let trace = write(dir.path(), "t.csv", TRACE);
    let (c, err) = run_into_closed_pipe(
        &["robustness", &problem(), "--trace", &trace, "--json"],
        false,
    );
    assert_eq!(c, 0, "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn closed_stdout_and_stderr_do_not_stop_the_run() {
    // `2>&1 | head`: the progress lines meet the closed pipe too; the certificate is
    // still written
    let dir = tmp();
    let out = dir.path().join("cert.json").display().to_string();
    let (c, _) = run_into_closed_pipe(&["synth", &problem(), "-o", &out], true);
    assert_eq!(c, 0);
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("\"verdict\""));
}

// ---------------------------------------------------------------------------------
// 4. Deep formulas (22.4): no stack overflow (exit 134).

fn chain(op: &str, n: usize) -> String {
    vec!["x >= 0"; n].join(op)
}

#[test]
fn a_chain_of_ten_thousand_conjuncts_or_disjuncts_is_evaluated() {
    let dir = tmp();
    let trace = write(dir.path(), "t.csv", TRACE);
    for op in [" & ", " | ", " and ", " || "] {
        let f = chain(op, 10_000);
        let o = run(&["robustness", &problem(), "--trace", &trace, "--formula", &f]);
        no_panic(&o);
        assert_eq!(code(&o), 0, "{op}: {}", ctx(&o));
        assert!(stdout(&o).contains("robustness"), "{}", ctx(&o));
    }
}

#[test]
fn deep_nesting_is_a_located_error() {
    let dir = tmp();
    let trace = write(dir.path(), "t.csv", TRACE);
    for f in [
        format!("{}x >= 0{}", "(".repeat(10_000), ")".repeat(10_000)),
        format!("{}x >= 0", "!".repeat(10_000)),
        format!("{}x >= 0", "G[0,0] ".repeat(10_000)),
        format!("{}x >= 0", "x >= 0 -> ".repeat(10_000)),
        format!("{}x >= 0", "x >= 0 U[0,0] ".repeat(5_000)),
    ] {
        let o = run(&["robustness", &problem(), "--trace", &trace, "--formula", &f]);
        no_panic(&o);
        assert_eq!(code(&o), 2, "{}", ctx(&o));
        assert!(stderr(&o).contains("nested too deeply"), "{}", ctx(&o));
        assert!(stderr(&o).contains("<formula>:1:"), "{}", ctx(&o));
    }
}

/// [`PROBLEM`] with its leader spec `F[2,2] x >= 1` extended by `& extra`.
fn with_leader_spec(dir: &Path, extra: &str) -> String {
    let text = std::fs::read_to_string(problem()).unwrap();
    let old = "spec = \"F[2,2] x >= 1\"";
    assert_eq!(text.matches(old).count(), 1);
    write(
        dir,
        "deep.toml",
        &text.replace(old, &format!("spec = \"F[2,2] x >= 1 & {extra}\"")),
    )
}

#[test]
fn check_takes_a_ten_thousand_conjunct_spec() {
    let dir = tmp();
    let p = with_leader_spec(dir.path(), &chain(" & ", 10_000));
    let plan = write(dir.path(), "plan.json", PLAN);
    let o = run(&["check", &p, &plan]);
    no_panic(&o);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(stdout(&o).contains("verdict: cooperative"), "{}", ctx(&o));
}

#[test]
fn synth_takes_a_ten_thousand_disjunct_spec() {
    // (synth on the 10,000-conjunct spec also runs, but for ~85 s: the robustness cap of
    // a conjunction in problem/cap.rs looks at every pair of its atoms)
    let dir = tmp();
    let p = with_leader_spec(dir.path(), &format!("G[0,2] ({})", chain(" | ", 10_000)));
    let o = run(&["synth", &p, "-q", "--solution", "cooperative"]);
    no_panic(&o);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(stdout(&o).contains("verdict: cooperative"), "{}", ctx(&o));
}

#[test]
fn regions_nested_through_each_other_do_not_overflow() {
    // 60 regions, each 200 negations deep around the previous: a formula 12,000 levels
    // deep after resolution, within both the parser's and the regions' limits
    let dir = tmp();
    let text = std::fs::read_to_string(problem()).unwrap();
    let mut regions = String::from("[regions]\nR0 = \"x >= -100\"\n");
    for i in 1..60 {
        regions.push_str(&format!("R{i} = \"{}R{}\"\n", "!!".repeat(100), i - 1));
    }
    let text = text.replace("[leader]", &format!("{regions}\n[leader]"));
    let text = text.replace(
        "spec = \"F[2,2] x >= 1\"",
        "spec = \"F[2,2] x >= 1 & G[0,2] R59\"",
    );
    let p = write(dir.path(), "regions.toml", &text);
    let trace = write(dir.path(), "t.csv", TRACE);
    let o = run(&["robustness", &p, "--trace", &trace]);
    no_panic(&o);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let plan = write(dir.path(), "plan.json", PLAN);
    let o = run(&["check", &p, &plan]);
    no_panic(&o);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
}

// ---------------------------------------------------------------------------------
// 5. Duplicate JSON keys (25.4).

fn assert_duplicate(o: &Output, key: &str) {
    no_panic(o);
    assert_eq!(code(o), 2, "{}", ctx(o));
    assert!(
        stderr(o).contains(&format!("duplicate key `{key}`")),
        "{}",
        ctx(o)
    );
    assert!(stdout(o).is_empty(), "{}", ctx(o));
}

#[test]
fn a_plan_with_two_leader_keys_is_rejected() {
    let dir = tmp();
    let plan = write(
        dir.path(),
        "plan.json",
        "{\"leader\": [[0], [0]],\n \"leader\": [[1], [1]]}\n",
    );
    let o = run(&["check", &problem(), &plan]);
    assert_duplicate(&o, "leader");
    assert!(stderr(&o).contains("plan.json:2:2"), "{}", ctx(&o));
    let o = run(&["simulate", &problem(), &plan]);
    assert_duplicate(&o, "leader");
    // the same key written with an escape is the same key
    let plan = write(
        dir.path(),
        "escaped.json",
        "{\"leader\": [[0], [0]], \"le\\u0061der\": [[1], [1]]}",
    );
    assert_duplicate(&run(&["check", &problem(), &plan]), "leader");
}

#[test]
fn follower_and_trace_files_with_duplicate_keys_are_rejected() {
    let dir = tmp();
    let plan = write(dir.path(), "plan.json", PLAN);
    let follower = write(
        dir.path(),
        "f.json",
        "{\"follower\": [[0], [0]], \"follower\": [[1], [1]]}",
    );
    let o = run(&["simulate", &problem(), &plan, "--follower", &follower]);
    assert_duplicate(&o, "follower");
    let trace = write(
        dir.path(),
        "t.json",
        "{\"states\": [[0], [1], [2]], \"states\": [[5], [5], [5]]}",
    );
    let o = run(&["robustness", &problem(), "--trace", &trace]);
    assert_duplicate(&o, "states");
}

#[test]
fn a_certificate_with_a_duplicate_key_is_rejected() {
    let dir = tmp();
    let cert = certificate(dir.path(), "cert.json");
    let text = std::fs::read_to_string(&cert).unwrap();
    // top level: a second verdict
    let forged = text.replacen(
        "\"verdict\": \"cooperative\",",
        "\"verdict\": \"cooperative\",\n  \"verdict\": \"no-plan\",",
        1,
    );
    assert_ne!(forged, text);
    let f = write(dir.path(), "forged.json", &forged);
    assert_duplicate(&run(&["verify", &f]), "verdict");
    assert_duplicate(
        &run(&[
            "plot",
            &f,
            "-o",
            &dir.path().join("p.svg").display().to_string(),
        ]),
        "verdict",
    );
    // nested: a second name inside "problem"
    let forged = text.replacen(
        "\"name\": \"cooperative-1d\",",
        "\"name\": \"cooperative-1d\", \"name\": \"x\",",
        1,
    );
    assert_ne!(forged, text);
    let f = write(dir.path(), "nested.json", &forged);
    assert_duplicate(&run(&["verify", &f]), "name");
}

// ---------------------------------------------------------------------------------
// 6. `--max-iters 0` (22.8) and the exit codes in every `--help`.

#[test]
fn max_iters_zero_is_rejected() {
    let o = run(&["synth", &problem(), "--max-iters", "0"]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("--max-iters"), "{}", ctx(&o));
    assert!(stderr(&o).contains("at least 1"), "{}", ctx(&o));
    let o = run(&["bench", PROBLEM, "--max-iters", "0"]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("at least 1"), "{}", ctx(&o));
    // 1 is accepted
    let o = run(&["synth", &problem(), "-q", "--max-iters", "1"]);
    assert!(matches!(code(&o), 0 | 3), "{}", ctx(&o));
}

#[test]
fn every_help_lists_the_exit_codes() {
    for cmd in [
        "synth",
        "check",
        "verify",
        "plot",
        "bench",
        "robustness",
        "simulate",
        "parse",
        "sweep",
    ] {
        let o = run(&[cmd, "--help"]);
        assert_eq!(code(&o), 0, "{cmd}: {}", ctx(&o));
        let h = stdout(&o);
        assert!(h.contains("Exit codes:"), "{cmd} --help:\n{h}");
        for c in ["  0  ", "  2  "] {
            assert!(h.contains(c), "{cmd} --help lacks exit code {c:?}:\n{h}");
        }
        assert!(h.contains("STACKSTL_MAX_INPUT"), "{cmd} --help:\n{h}");
    }
    for cmd in ["synth", "check", "verify", "sweep"] {
        let h = stdout(&run(&[cmd, "--help"]));
        for c in ["  1  ", "  3  "] {
            assert!(h.contains(c), "{cmd} --help lacks exit code {c:?}:\n{h}");
        }
    }
    let h = stdout(&run(&["--help"]));
    assert!(h.contains("Exit codes: 0"), "{h}");
}

// ---------------------------------------------------------------------------------
// 7. Input size caps (21.4).

fn assert_too_large(o: &Output, took: Duration, limit: &str) {
    no_panic(o);
    assert_eq!(code(o), 2, "{}", ctx(o));
    assert!(
        stderr(o).contains(&format!("larger than the input limit of {limit}")),
        "{}",
        ctx(o)
    );
    assert!(stderr(o).contains("STACKSTL_MAX_INPUT"), "{}", ctx(o));
    assert!(took < Duration::from_secs(10), "took {took:?}");
}

#[test]
fn dev_zero_is_refused_at_once_in_every_role() {
    let dir = tmp();
    let plan = write(dir.path(), "plan.json", PLAN);
    let trace = write(dir.path(), "t.csv", TRACE);
    for args in [
        vec!["robustness", "/dev/zero", "--trace", &trace],
        vec!["robustness", PROBLEM, "--trace", "/dev/zero"],
        vec!["check", PROBLEM, "/dev/zero"],
        vec!["simulate", PROBLEM, &plan, "--follower", "/dev/zero"],
        vec!["verify", "/dev/zero"],
        vec!["plot", "/dev/zero", "-o", "/dev/null"],
        vec!["synth", "/dev/zero"],
    ] {
        let (o, t) = timed(&args);
        assert_too_large(&o, t, "64 MiB");
    }
}

#[test]
fn the_input_limit_is_set_by_the_environment() {
    let dir = tmp();
    let trace = write(dir.path(), "t.csv", TRACE);
    // the problem file is over 1 KiB
    let t = Instant::now();
    let o = run_env(
        &["robustness", PROBLEM, "--trace", &trace],
        "STACKSTL_MAX_INPUT",
        "1K",
    );
    assert_too_large(&o, t.elapsed(), "1 KiB");
    let o = run_env(
        &["robustness", PROBLEM, "--trace", &trace],
        "STACKSTL_MAX_INPUT",
        "1M",
    );
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let o = run_env(
        &["robustness", PROBLEM, "--trace", &trace],
        "STACKSTL_MAX_INPUT",
        "lots",
    );
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("STACKSTL_MAX_INPUT"), "{}", ctx(&o));
}

/// `--max-input` sets the same limit, before or after the command's name, and wins over
/// the environment; a size it cannot read is bad input that names the option.
#[test]
fn the_input_limit_is_set_by_the_option_over_the_environment() {
    let dir = tmp();
    let trace = write(dir.path(), "t.csv", TRACE);
    let with = |limit: &str, env: &str| {
        let args = [
            "robustness",
            PROBLEM,
            "--trace",
            &trace,
            "--max-input",
            limit,
        ];
        run_env(&args, "STACKSTL_MAX_INPUT", env)
    };
    let t = Instant::now();
    let o = run(&[
        "--max-input",
        "1K",
        "robustness",
        PROBLEM,
        "--trace",
        &trace,
    ]);
    assert_too_large(&o, t.elapsed(), "1 KiB");
    assert!(stderr(&o).contains("--max-input"), "{}", ctx(&o));
    let o = with("1M", "1K");
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let o = with("1K", "1M");
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    let o = with("lots", "1M");
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("--max-input: "), "{}", ctx(&o));
}
