//! `stackstl bench`: problems × engines, each run N times as a separate `stackstl synth`
//! process (so every run starts cold and pays what a user pays), each certificate then
//! re-checked by `stackstl verify`. Reports the median and min–max wall time, the
//! iterations, the certified cost and margin, the verdict, the exact check, and each
//! engine's gap to the best lower bound on the cost that any engine *proved*.
//!
//! Wall times on a shared machine are noisy: compare engines within one run of the
//! benchmark (docs/BENCHMARKS.md), not across runs.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use serde::Serialize;

use crate::problem::Problem;
use crate::rational::{approx_decimal, format_rational, parse_rational, Rat};

/// What to run.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Problem files (folders: every `*.toml` inside, sorted).
    pub problems: Vec<PathBuf>,
    /// Engines (`cegis`, `milp`, `qe`).
    pub engines: Vec<String>,
    /// Runs per cell.
    pub runs: usize,
    /// `--solution` values: one row per problem, engine and solution.
    pub solutions: Vec<String>,
    /// `--timeout` per run (seconds).
    pub timeout: Option<f64>,
    /// `--max-iters` per run.
    pub max_iters: Option<usize>,
    /// `--patience` per run (`None`: synth's default).
    pub patience: Option<usize>,
    /// Horizon sweep: each problem re-run with `horizon` set to each value.
    pub horizons: Vec<usize>,
    /// The `stackstl` binary to run.
    pub exe: PathBuf,
}

/// One cell of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Problem name.
    pub problem: String,
    /// Problem file.
    pub path: String,
    /// Horizon (as run).
    pub horizon: usize,
    /// Engine.
    pub engine: String,
    /// `--solution`.
    pub solution: String,
    /// Runs.
    pub runs: usize,
    /// Median wall time (s).
    pub median_s: f64,
    /// Fastest run (s).
    pub min_s: f64,
    /// Slowest run (s).
    pub max_s: f64,
    /// Median, over the runs that certified a plan, of the time until their first
    /// certified plan (s; the certificate's `stats.first_certified_ms`). An anytime
    /// measure: the returned plan may come later.
    pub first_certified_s: Option<f64>,
    /// Verdict of the last run.
    pub verdict: String,
    /// Iterations of the last run.
    pub iterations: u64,
    /// Certified worst-case cost (exact), if any.
    pub cost: Option<String>,
    /// Certified worst-case leader robustness (exact), if any.
    pub margin: Option<String>,
    /// The lower bound on the cost this engine proved, if any.
    pub proven_bound: Option<String>,
    /// Certified cost minus the best proven bound of any engine on this problem.
    pub gap: Option<String>,
    /// `stackstl verify` on the last run's certificate: accepted / rejected.
    pub exact_check: String,
    /// MILP engine: disagreements with the exact checks (last run).
    pub disagreements: Option<u64>,
}

/// The problem files of the arguments.
pub fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| format!("error: cannot read {}: {e}", p.display()))?
                .flatten()
                .map(|e| e.path())
                .filter(|f| f.extension().is_some_and(|x| x == "toml"))
                .collect();
            files.sort();
            out.extend(files);
        } else if p.exists() {
            out.push(p.clone());
        } else {
            return Err(format!("error: {}: no such file or folder", p.display()));
        }
    }
    Ok(out)
}

/// A problem file's text at horizon `n`: its first `horizon = …` line replaced, and (a
/// problem family) every `{N}` replaced by `n`. `None` when it has no `horizon` line.
pub fn at_horizon(text: &str, n: usize) -> Option<String> {
    let mut found = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if !found && l.trim_start().starts_with("horizon") && l.contains('=') {
                found = true;
                format!("horizon = {n}")
            } else {
                l.replace("{N}", &n.to_string())
            }
        })
        .collect();
    found.then(|| out.join("\n") + "\n")
}

/// Writes a copy of `path` with `horizon = n` (the sweep).
fn with_horizon(path: &Path, n: usize, dir: &Path) -> Result<PathBuf, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("error: cannot read {}: {e}", path.display()))?;
    let out = at_horizon(&text, n)
        .ok_or_else(|| format!("error: {} has no `horizon` line", path.display()))?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("p");
    let f = dir.join(format!("{stem}_h{n}.toml"));
    std::fs::write(&f, out).map_err(|e| format!("error: {e}"))?;
    Ok(f)
}

struct RunResult {
    seconds: f64,
    cert: serde_json::Value,
    accepted: bool,
}

fn one_run(
    o: &BenchOptions,
    problem: &Path,
    engine: &str,
    solution: &str,
    cert: &Path,
) -> Result<RunResult, String> {
    let mut cmd = Command::new(&o.exe);
    cmd.arg("synth")
        .arg(problem)
        .args(["--engine", engine, "--solution", solution, "-q", "-o"])
        .arg(cert);
    if let Some(t) = o.timeout {
        cmd.args(["--timeout", &t.to_string()]);
    }
    if let Some(n) = o.patience {
        cmd.args(["--patience", &n.to_string()]);
    }
    if let Some(n) = o.max_iters {
        cmd.args(["--max-iters", &n.to_string()]);
    }
    cmd.args(limit_args());
    let t0 = Instant::now();
    let out = cmd
        .output()
        .map_err(|e| format!("error: cannot run {}: {e}", o.exe.display()))?;
    let seconds = t0.elapsed().as_secs_f64();
    if out.status.code() == Some(2) || !cert.exists() {
        return Err(format!(
            "error: synth {} --engine {engine} failed: {}",
            problem.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = std::fs::read_to_string(cert).map_err(|e| format!("error: {e}"))?;
    let cert_json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("error: bad certificate: {e}"))?;
    let v = Command::new(&o.exe)
        .arg("verify")
        .arg(cert)
        .arg("--problem")
        .arg(problem)
        .args(limit_args())
        .output()
        .map_err(|e| format!("error: cannot run verify: {e}"))?;
    let accepted = String::from_utf8_lossy(&v.stdout).contains("ACCEPTED");
    std::fs::remove_file(cert).ok();
    Ok(RunResult {
        seconds,
        cert: cert_json,
        accepted,
    })
}

/// The limits this process was given by option, for each run it starts: `--max-memory`
/// when that option set it (a limit from the environment reaches the runs as it is),
/// `--max-input` when it is not the default.
fn limit_args() -> Vec<String> {
    let mut args = Vec::new();
    if crate::interrupt::memory_limit_set_by() == Some("--max-memory") {
        args.extend([
            "--max-memory".into(),
            crate::interrupt::memory_limit().to_string(),
        ]);
    }
    if crate::io::input_limit() != crate::io::DEFAULT_INPUT_LIMIT {
        args.extend(["--max-input".into(), crate::io::input_limit().to_string()]);
    }
    args
}

fn rat_of(v: &serde_json::Value) -> Option<Rat> {
    v.as_str().and_then(|s| parse_rational(s).ok())
}

/// Runs the benchmark; `progress` gets one line per finished cell.
pub fn run(o: &BenchOptions, mut progress: impl FnMut(&Row)) -> Result<Vec<Row>, String> {
    let dir = tempfile_dir()?;
    let mut files = Vec::new();
    for f in expand(&o.problems)? {
        if o.horizons.is_empty() {
            files.push(f);
        } else {
            for &n in &o.horizons {
                files.push(with_horizon(&f, n, &dir)?);
            }
        }
    }
    let mut rows = Vec::new();
    for f in &files {
        let p = Problem::load(f).map_err(|e| e.to_string())?;
        let mut cells = Vec::new();
        for (solution, engine) in o
            .solutions
            .iter()
            .flat_map(|s| o.engines.iter().map(move |e| (s, e)))
        {
            let mut times = Vec::new();
            let mut firsts = Vec::new();
            let mut last = None;
            for k in 0..o.runs.max(1) {
                let cert = dir.join(format!("{}-{engine}-{solution}-{k}.json", p.name));
                let r = one_run(o, f, engine, solution, &cert)?;
                times.push(r.seconds);
                if let Some(ms) = r.cert["stats"]["first_certified_ms"].as_u64() {
                    firsts.push(ms as f64 / 1000.0);
                }
                last = Some(r);
            }
            let last = last.expect("at least one run");
            times.sort_by(f64::total_cmp);
            firsts.sort_by(f64::total_cmp);
            let first = firsts.get(firsts.len() / 2).copied();
            let c = &last.cert;
            // the certificate's proven bound over every kind asked for (re-derived by
            // `verify`; absent while a kind is open)
            let bound = rat_of(&c["cost_bound"]);
            cells.push(Cell {
                engine: engine.clone(),
                solution: solution.clone(),
                times,
                first,
                accepted: last.accepted,
                cert: c.clone(),
                bound,
            });
        }
        for cell in &cells {
            // the best bound proved by any engine for the same question
            let best: Option<Rat> = cells
                .iter()
                .filter(|x| x.solution == cell.solution)
                .filter_map(|x| x.bound.clone())
                .max();
            let (c, times) = (&cell.cert, &cell.times);
            let cost = rat_of(&c["worst_case"]["cost"]);
            let row = Row {
                problem: p.name.clone(),
                path: f.display().to_string(),
                horizon: p.horizon,
                engine: cell.engine.clone(),
                solution: cell.solution.clone(),
                runs: times.len(),
                median_s: times[times.len() / 2],
                min_s: times[0],
                max_s: times[times.len() - 1],
                first_certified_s: cell.first,
                verdict: c["verdict"].as_str().unwrap_or("?").to_string(),
                iterations: c["stats"]["iterations"].as_u64().unwrap_or(0),
                cost: cost.as_ref().map(format_rational),
                margin: c["worst_case"]["leader_robustness"]
                    .as_str()
                    .map(str::to_string),
                proven_bound: cell.bound.as_ref().map(format_rational),
                gap: cost
                    .as_ref()
                    .zip(best.as_ref())
                    .map(|(c, b)| format_rational(&(c - b))),
                exact_check: if cell.accepted {
                    "accepted"
                } else {
                    "rejected"
                }
                .into(),
                disagreements: c["milp"]["disagreements"]
                    .as_array()
                    .map(|a| a.len() as u64),
            };
            progress(&row);
            rows.push(row);
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(rows)
}

/// One engine × solution of one problem, before the rows compare their bounds.
struct Cell {
    engine: String,
    solution: String,
    /// Wall times of the runs, sorted.
    times: Vec<f64>,
    /// Median time to the first certified plan, over the runs that had one.
    first: Option<f64>,
    /// Whether `verify` accepted the last run's certificate.
    accepted: bool,
    /// The last run's certificate.
    cert: serde_json::Value,
    /// The bound the engine proved, on the cost.
    bound: Option<Rat>,
}

fn tempfile_dir() -> Result<PathBuf, String> {
    let d = std::env::temp_dir().join(format!("stackstl-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d).map_err(|e| format!("error: {e}"))?;
    Ok(d)
}

fn approx(r: &Option<String>, digits: usize) -> String {
    r.as_ref()
        .and_then(|s| parse_rational(s).ok())
        .map_or("–".into(), |v| approx_decimal(&v, digits))
}

/// The Markdown table.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| problem | N | solution | engine | verdict | worst-case margin | certified cost | gap to best proven bound | iterations | time, median (min–max) | first certified plan, median | exact check |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let check = match r.disagreements {
            Some(d) if d > 0 => format!(
                "{} ({d} disagreement{})",
                r.exact_check,
                if d == 1 { "" } else { "s" }
            ),
            _ => r.exact_check.clone(),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} s ({:.2}–{:.2}) | {} | {} |\n",
            r.problem,
            r.horizon,
            r.solution,
            r.engine,
            r.verdict,
            approx(&r.margin, 6),
            approx(&r.cost, 6),
            approx(&r.gap, 6),
            r.iterations,
            r.median_s,
            r.min_s,
            r.max_s,
            r.first_certified_s
                .map_or("–".into(), |t| format!("{t:.2} s")),
            check
        ));
    }
    s
}
