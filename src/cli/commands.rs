//! One function per command: each takes its parsed arguments, calls the library and
//! prints; the exit code is its result.

use stackstl::certificate;
use stackstl::game::{CheckOptions, Checker, FollowerModel, Verdict};
use stackstl::io;
use stackstl::report::{self, Target};
use stackstl::synth;
use stackstl::verify::{self, VerifyOptions};
use std::path::PathBuf;

use crate::args::*;
use crate::output::*;
use crate::{load_certificate, load_problem};

/// `--timeout SECS`: positive and finite.
pub(crate) fn timeout(t: Option<f64>) -> Result<Option<std::time::Duration>, BadInput> {
    match t {
        None => Ok(None),
        Some(s) if s.is_finite() && s > 0.0 && s < 1e9 => {
            Ok(Some(std::time::Duration::from_secs_f64(s)))
        }
        Some(s) => Err(BadInput(format!(
            "error: --timeout must be a positive number of seconds, found {s}"
        ))),
    }
}

/// A positive rational option (`--precision`).
pub(crate) fn positive_rational(
    flag: &str,
    text: &str,
) -> Result<stackstl::rational::Rat, BadInput> {
    stackstl::rational::parse_rational(text)
        .ok()
        .filter(|r| r > &stackstl::rational::int(0))
        .ok_or_else(|| {
            BadInput(format!(
                "error: {flag} must be a positive number, found `{text}`"
            ))
        })
}

/// `--portfolio`: whether Z3 runs and the external solvers, each installed (exit 2 for
/// an unknown name, a repeated one, or a solver that is not installed).
pub(crate) fn portfolio_of(text: &str) -> Result<stackstl::portfolio::Portfolio, BadInput> {
    use stackstl::external::Program;
    let mut z3 = false;
    let mut externals: Vec<Program> = Vec::new();
    let names: Vec<&str> = text.split(',').map(str::trim).collect();
    for name in &names {
        let add: Vec<Option<Program>> = match *name {
            "z3" => vec![None],
            "cvc5" => vec![Some(Program::Cvc5)],
            "yices" => vec![Some(Program::Yices)],
            "all" => vec![None, Some(Program::Cvc5), Some(Program::Yices)],
            other => {
                return Err(BadInput(format!(
                    "error: --portfolio: unknown solver `{other}` (z3, cvc5, yices or all)"
                )))
            }
        };
        for a in add {
            let repeated = match a {
                None => std::mem::replace(&mut z3, true),
                Some(p) if externals.contains(&p) => true,
                Some(p) => {
                    p.available()
                        .map_err(|why| BadInput(format!("error: --portfolio: {why}")))?;
                    externals.push(p);
                    false
                }
            };
            if repeated && names.len() > 1 {
                return Err(BadInput(format!(
                    "error: --portfolio: `{text}` names a solver twice"
                )));
            }
        }
    }
    Ok(stackstl::portfolio::Portfolio { z3, externals })
}

pub(crate) fn milp_options(
    big_m: Option<String>,
    epsilon: &str,
    feasibility_tol: f64,
    mip_gap: f64,
    emit_mps: Option<PathBuf>,
) -> Result<stackstl::milp::MilpOptions, BadInput> {
    let num = |flag: &str, v: &str| {
        stackstl::rational::parse_rational(v)
            .map_err(|e| BadInput(format!("error: {flag} `{v}`: {e}")))
    };
    let positive = |flag: &str, x: f64| {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(BadInput(format!(
                "error: {flag} must be a positive number (got {x})"
            )))
        }
    };
    Ok(stackstl::milp::MilpOptions {
        big_m: big_m.map(|m| num("--big-m", &m)).transpose()?,
        epsilon: num("--epsilon", epsilon)?,
        feasibility_tolerance: positive("--feasibility-tol", feasibility_tol)?,
        mip_rel_gap: positive("--mip-gap", mip_gap)?,
        emit_mps,
        exact_lp: true,
    })
}

/// The problem of a certificate: `--problem`, else the recorded file found from here
/// ([`verify::locate_problem`]: the recorded path, its absolute path, the path relative to
/// the certificate's folders); a found file whose SHA-256 differs is warned about.
pub(crate) fn problem_of(
    cert: &std::path::Path,
    given: Option<PathBuf>,
    recorded: &certificate::ProblemRef,
) -> Result<PathBuf, BadInput> {
    if let Some(p) = given {
        return Ok(p);
    }
    let found = verify::locate_problem(cert, recorded).map_err(BadInput)?;
    if !found.matches {
        note(&format!(
            "warning: {} is not the file the certificate was made for (SHA-256 differs); give that file with `--problem FILE`",
            found.path.display()
        ));
    }
    Ok(found.path)
}

pub(crate) fn exit_code(v: Verdict) -> u8 {
    match v {
        Verdict::Cooperative | Verdict::Antagonistic | Verdict::Adversarial => 0,
        Verdict::Refuted => 1,
        Verdict::Unknown => 3,
    }
}

/// The kind of solution the command line asks for: `--follower adversarial` is the robust
/// baseline whatever `--solution` says.
pub(crate) fn solution_of(follower: Follower, solution: Solution) -> synth::Solution {
    match (follower, solution) {
        (Follower::Adversarial, _) => synth::Solution::Adversarial,
        (Follower::Rational, Solution::Auto) => synth::Solution::Auto,
        (Follower::Rational, Solution::Cooperative) => synth::Solution::Cooperative,
        (Follower::Rational, Solution::Antagonistic) => synth::Solution::Antagonistic,
    }
}

/// `stackstl synth`.
pub(crate) fn synth(args: SynthArgs) -> Result<u8, BadInput> {
    // `--timeout` counts from here: reading the problem is part of the run
    let t0 = std::time::Instant::now();
    let SynthArgs {
        problem,
        solution,
        engine,
        follower,
        seed,
        samples,
        max_iters,
        patience,
        timeout: t,
        output,
        svg,
        json,
        quiet,
        plan_format,
        qe_strategy,
        precision,
        portfolio,
        no_incremental,
        no_robust_step,
        no_local_search,
        no_tracking,
        no_eager_kkt,
        encoding,
        big_m,
        epsilon,
        feasibility_tol,
        mip_gap,
        emit_mps,
        repair,
        no_exact_lp,
        least_violating,
        explain,
    } = args;
    check_outputs(&[("-o", output.as_deref()), ("--svg", svg.as_deref())])?;
    if let Some(s) = &svg {
        check_picture("--svg", s)?;
    }
    let engine = match engine {
        Engine::Cegis => synth::Engine::Cegis,
        Engine::Milp => {
            check_output_dir("--emit-mps", emit_mps.as_deref())?;
            let mut opts = milp_options(big_m, &epsilon, feasibility_tol, mip_gap, emit_mps)?;
            opts.exact_lp = !no_exact_lp;
            synth::Engine::Milp(opts)
        }
        Engine::Qe => synth::Engine::Qe {
            strategy: match qe_strategy {
                QeStrategy::Qsat => stackstl::qe::Strategy::Qsat,
                QeStrategy::Qe => stackstl::qe::Strategy::QeSmt,
                QeStrategy::Mbqi => stackstl::qe::Strategy::Mbqi,
            },
            precision: positive_rational("--precision", &precision)?,
            portfolio: portfolio_of(&portfolio)?,
        },
    };
    let p = load_problem(&problem)?;
    let opts = synth::SynthOptions {
        solution: solution_of(follower, solution),
        engine,
        timeout: timeout(t)?.map(|t| t.saturating_sub(t0.elapsed())),
        loop_options: synth::LoopOptions {
            seed,
            samples,
            max_iters,
            patience,
            incremental: !no_incremental,
            robust_step: !no_robust_step,
            local_search: !no_local_search,
            tracking: !no_tracking,
            eager_kkt: !no_eager_kkt,
            states: encoding.map(|e| match e {
                Encoding::Affine => stackstl::game::StateEncoding::Affine,
                Encoding::StateVars => stackstl::game::StateEncoding::Variables,
            }),
            repair,
            warm_start: None,
        },
    };
    let progress = |event: synth::Progress<'_>| {
        if !quiet {
            note(&report::progress_of(&p, event));
        }
    };
    let run = synth::run(&p, &opts, progress).map_err(|e| BadInput(format!("error: {e}")))?;
    let mut cert = certificate::from_run(&p, &run);
    if least_violating && cert.verdict == certificate::CertVerdict::NoPlan {
        if !quiet {
            let by = synth::least_violating_shift(&p).map_or("1, 2, 4, …".to_string(), |c| {
                stackstl::rational::format_rational(&c)
            });
            note(&format!(
                "no plan meets the leader spec: the least-violating plan, with the leader spec's robustness raised by {by} (the margins below are raised)"
            ));
        }
        let lv = synth::least_violating(&p, &opts, progress)
            .map_err(|e| BadInput(format!("error: {e}")))?;
        cert.least_violating = Some(Box::new(certificate::least_violating_out(&p, &lv)));
    }
    if explain && cert.verdict == certificate::CertVerdict::NoPlan {
        if !quiet {
            note("no plan: finding why (a synthesis run per set of the leader spec's conjuncts)");
        }
        let ex = stackstl::why::explain(&p, &cert, &opts)
            .map_err(|e| BadInput(format!("error: {e}")))?;
        cert.explanation = Some(Box::new(ex));
    }
    for d in cert.milp.iter().flat_map(|m| &m.disagreements) {
        note(&format!(
            "SOUNDNESS: MILP and exact check disagree ({}, iteration {}): {}",
            d.kind, d.iteration, d.what
        ));
    }
    let summary = report::synth_summary(&p, &cert, &run, plan_format.into());
    emit_synthesis(&cert, output, svg.map(|s| (s, &p)), json, &summary)
}

/// `stackstl check`.
pub(crate) fn check(args: CheckArgs) -> Result<u8, BadInput> {
    let CheckArgs {
        problem,
        plan,
        follower,
        output,
        timeout: t,
        emit_smt2,
        encoding,
        plan_format,
        snap,
        json,
    } = args;
    check_outputs(&[("-o", output.as_deref())])?;
    check_output_dir("--emit-smt2", emit_smt2.as_deref())?;
    let snap = snap
        .map(|t| {
            stackstl::rational::parse_rational(&t)
                .ok()
                .filter(|r| r >= &stackstl::rational::int(0))
                .ok_or_else(|| {
                    BadInput(format!(
                        "error: --snap must be a tolerance >= 0, found `{t}`"
                    ))
                })
        })
        .transpose()?;
    let p = load_problem(&problem)?;
    let plan_path = plan;
    let (plan, _) = crate::inputs::plan_of(&plan_path, &p)?;
    let model = match follower {
        Follower::Rational => FollowerModel::Rational,
        Follower::Adversarial => FollowerModel::Adversarial,
    };
    let opts = CheckOptions {
        follower: model,
        timeout: timeout(t)?,
        emit_smt2,
        states: match encoding {
            Encoding::Affine => stackstl::game::StateEncoding::Affine,
            Encoding::StateVars => stackstl::game::StateEncoding::Variables,
        },
        diagnose: true,
    };
    let judge = |leader: &stackstl::dynamics::Sequence| {
        let r = Checker::new(&p).check(leader, &opts).map_err(|e| match e {
            stackstl::game::CheckError::Shape(s) => located(&plan_path, s),
            other => BadInput(format!("error: {other}")),
        })?;
        let mut cert = certificate::from_check(&p, &r, model, certificate::EngineName::Check, 0);
        cert.explanation = stackstl::why::refuted(&p, &cert).map(Box::new);
        Ok::<_, BadInput>((r.verdict, cert))
    };
    let (verdict, cert) = judge(&plan.leader)?;
    let (verdict, cert, summary) = match snap {
        None => {
            let summary = report::check_summary(&p, &cert, plan_format.into());
            (verdict, cert, summary)
        }
        Some(tol) => {
            let (snapped, change, at) = stackstl::dynamics::snapped(&plan.leader, &tol);
            let (v2, c2) = judge(&snapped)?;
            let mut summary = report::snap_summary(&p, &tol, &change, at, &cert, &c2);
            summary.push_str(&report::check_summary(&p, &c2, plan_format.into()));
            (v2, c2, summary)
        }
    };
    emit(&cert, output, None, json, &summary)?;
    Ok(exit_code(verdict))
}

/// `stackstl verify`.
pub(crate) fn verify(args: VerifyArgs) -> Result<u8, BadInput> {
    let VerifyArgs {
        cert,
        problem,
        second_opinion,
        smt2_dir,
        output,
        timeout: t,
        json,
    } = args;
    check_outputs(&[("-o", output.as_deref())])?;
    check_output_dir("--smt2-dir", smt2_dir.as_deref())?;
    let mut c = load_certificate(&cert)?;
    let path = problem_of(&cert, problem, &c.problem)?;
    let p = load_problem(&path)?;
    let opts = VerifyOptions {
        second_opinion,
        smt2_dir,
        timeout: timeout(t)?,
    };
    let v = verify::verify(&p, &c, &opts);
    let report = if json {
        format!(
            "{}\n",
            serde_json::to_string_pretty(&report::verification_json(&v))?
        )
    } else {
        let summary = report::verification_summary(&v);
        let (first, rest) = summary.split_at(summary.find('\n').map_or(0, |i| i + 1));
        format!("{first}{}{rest}", p.spec_lines())
    };
    if let Some(out) = output {
        for (claim, check) in c.claims.iter_mut().zip(&v.claims) {
            claim.confirmed_by.clone_from(&check.confirmed_by);
        }
        let text = c.to_json();
        if let Err(m) = write_output(
            &out,
            text.as_bytes(),
            "the certificate is printed on stdout instead (the report on stderr)",
        ) {
            note(&report);
            return Err(instead(&text, m));
        }
    }
    say(&report)?;
    Ok(if !v.accepted() {
        1
    } else if v.verdict == certificate::CertVerdict::Unknown {
        3
    } else {
        0
    })
}

/// `stackstl bench`.
pub(crate) fn bench(args: BenchArgs) -> Result<u8, BadInput> {
    let BenchArgs {
        problems,
        engines,
        runs,
        solution,
        timeout,
        max_iters,
        patience,
        horizon,
        json,
        markdown: _,
    } = args;
    for e in &engines {
        if !matches!(e.as_str(), "cegis" | "milp" | "qe") {
            return Err(BadInput(format!(
                "error: unknown engine `{e}` (expected cegis, milp or qe)"
            )));
        }
    }
    for s in &solution {
        if !matches!(s.as_str(), "auto" | "cooperative" | "antagonistic") {
            return Err(BadInput(format!(
                "error: --solution `{s}` (expected auto, cooperative or antagonistic)"
            )));
        }
    }
    let opts = stackstl::bench::BenchOptions {
        problems,
        engines,
        runs,
        solutions: solution,
        timeout: Some(timeout),
        max_iters,
        patience,
        horizons: horizon,
        exe: std::env::current_exe().map_err(|e| format!("error: {e}"))?,
    };
    let rows = stackstl::bench::run(&opts, |r| {
        note(&format!(
            "{} / {} / {}: {} in {:.2} s (median of {})",
            r.problem, r.solution, r.engine, r.verdict, r.median_s, r.runs
        ))
    })
    .map_err(BadInput)?;
    if json {
        print_json(&rows)?;
    } else {
        say(&stackstl::bench::markdown(&rows))?;
    }
    Ok(0)
}

/// `stackstl plot`.
pub(crate) fn plot(args: PlotArgs) -> Result<u8, BadInput> {
    let PlotArgs {
        cert,
        output,
        problem,
        axes,
        timeline,
    } = args;
    check_outputs(&[("-o", Some(&output))])?;
    check_picture("-o", &output)?;
    if crate::inputs::holds(&cert) == crate::inputs::Holds::ClosedLoop {
        return crate::mpc::plot_run(&cert, problem, &output);
    }
    let (c, p) = if crate::inputs::holds(&cert) != crate::inputs::Holds::Plan {
        let c = load_certificate(&cert)?;
        let p = load_problem(&problem_of(&cert, problem, &c.problem)?)?;
        (c, p)
    } else {
        // a plan file: drawn as its check's certificate
        let Some(path) = problem else {
            return Err(BadInput(format!(
                "error: {} is a plan, not a certificate: give its problem with --problem\n  --> {}",
                cert.display(),
                cert.display()
            )));
        };
        let p = load_problem(&path)?;
        let (plan, _) = crate::inputs::plan_of(&cert, &p)?;
        let r = Checker::new(&p)
            .check(&plan.leader, &CheckOptions::default())
            .map_err(|e| match e {
                stackstl::game::CheckError::Shape(s) => located(&cert, s),
                other => BadInput(format!("error: {other}")),
            })?;
        let c = certificate::from_check(
            &p,
            &r,
            FollowerModel::Rational,
            certificate::EngineName::Check,
            0,
        );
        (c, p)
    };
    let svg = render_plot(&p, &c, axes.as_deref(), timeline)
        .map_err(|BadInput(m)| BadInput(format!("{m}\n  --> {}", cert.display())))?;
    // a figure of a certificate that does not re-check says so (issue 22 item 6)
    let v = verify::verify(&p, &c, &VerifyOptions::default());
    let svg = if v.accepted() {
        svg
    } else {
        let reasons = rejection_reasons(&v);
        note(&format!(
            "warning: {} is REJECTED by `stackstl verify` ({}); the figure says so",
            cert.display(),
            reasons.join("; ")
        ));
        let mut lines =
            vec!["REJECTED by stackstl verify: this certificate does not re-check".to_string()];
        lines.extend(
            reasons
                .iter()
                .take(3)
                .map(|r| match r.char_indices().nth(117) {
                    Some((i, _)) => format!("{}…", &r[..i]),
                    None => r.clone(),
                }),
        );
        stackstl::plot::with_banner(&svg, &lines)
    };
    if let Err(m) = write_picture(&output, &svg, "the picture is printed on stdout instead") {
        return Err(instead(&svg, m));
    }
    Ok(0)
}

/// What a rejected verification found: its problems, then each claim that failed.
fn rejection_reasons(v: &verify::Verification) -> Vec<String> {
    v.problems
        .iter()
        .cloned()
        .chain(
            v.claims
                .iter()
                .filter(|c| !c.ok)
                .map(|c| format!("{}: {}", c.claim, c.note)),
        )
        .collect()
}

/// `stackstl robustness`.
pub(crate) fn robustness(args: RobustnessArgs) -> Result<u8, BadInput> {
    let RobustnessArgs {
        problem,
        trace,
        formula,
        spec,
        at,
        signal,
        subformulas,
        json,
    } = args;
    let p = load_problem(&problem)?;
    let trace_path = trace;
    let trace = io::load_trace(&trace_path, &p)?;
    let target = match (formula, spec) {
        (Some(text), _) => {
            let (core, warnings) = p.formula_with_warnings(&text)?;
            for w in &warnings {
                note(&w.to_string());
            }
            Target::Formula(text, core)
        }
        (None, Some(Which::Follower)) => Target::Follower,
        (None, _) => Target::Leader,
    };
    let signals = match (signal, subformulas) {
        (_, true) => report::Signals::Subformulas,
        (true, false) => report::Signals::Formula,
        (false, false) => report::Signals::None,
    };
    let r = report::robustness(&p, &trace, &target, at, signals)
        .map_err(|e| located(&trace_path, e))?;
    if json {
        print_json(&r)?;
    } else {
        say(&r.human())?;
    }
    Ok(if r.satisfied { 0 } else { 1 })
}

/// `stackstl simulate`.
pub(crate) fn simulate(args: SimulateArgs) -> Result<u8, BadInput> {
    let SimulateArgs {
        problem,
        plan,
        follower,
        play,
        json,
    } = args;
    let p = load_problem(&problem)?;
    let plan_path = plan;
    let (plan, cert) = crate::inputs::plan_of(&plan_path, &p)?;
    if play.is_some()
        && cert.is_none()
        && !follower
            .as_deref()
            .is_some_and(|f| crate::inputs::holds(f) == crate::inputs::Holds::Certificate)
    {
        return Err(BadInput(
            "error: --play names a certificate's follower sequence, but neither the plan nor --follower is a certificate".into(),
        ));
    }
    let (uf, source) = match (follower, plan.follower, &cert) {
        (Some(f), _, _) => crate::inputs::follower_of(&f, play.as_deref())?,
        (None, Some(f), _) => (f, "plan".to_string()),
        (None, None, Some(c)) => crate::inputs::play_of(c, play.as_deref(), &plan_path)?,
        (None, None, None) => (p.fallback.clone(), "fallback".to_string()),
    };
    let r = report::simulate(&p, &plan.leader, &uf, &source).map_err(|e| located(&plan_path, e))?;
    if json {
        print_json(&r)?;
    } else {
        say(&r.human())?;
    }
    Ok(if r.admissible { 0 } else { 1 })
}

/// `stackstl parse`.
pub(crate) fn parse(args: ParseArgs) -> Result<u8, BadInput> {
    let ParseArgs { problem, json } = args;
    let p = load_problem(&problem)?;
    let shown = p.parsed();
    if json {
        print_json(&shown)?;
    } else {
        say(&shown.human())?;
    }
    Ok(0)
}

/// `stackstl sweep`.
pub(crate) fn sweep(args: SweepArgs) -> Result<u8, BadInput> {
    use stackstl::sweep::{self, Status};
    let SweepArgs {
        problem,
        param,
        integer,
        precision,
        margin,
        solution,
        engine,
        follower,
        seed,
        samples,
        max_iters,
        patience,
        timeout: t,
        max_undecided,
        qe_precision,
        out,
        svg,
        json,
        quiet,
    } = args;
    let param = sweep::parse_param(&param).map_err(|e| BadInput(format!("error: {e}")))?;
    let precision = positive_rational("--precision", &precision)?;
    let margin = margin
        .map(|m| {
            stackstl::rational::parse_rational(&m)
                .map_err(|e| BadInput(format!("error: --margin `{m}`: {e}")))
        })
        .transpose()?;
    check_outputs(&[("--svg", svg.as_deref())])?;
    if let Some(s) = &svg {
        check_picture("--svg", s)?;
    }
    let engine = match engine {
        Engine::Cegis => synth::Engine::Cegis,
        Engine::Milp => synth::Engine::Milp(stackstl::milp::MilpOptions::default()),
        Engine::Qe => synth::Engine::Qe {
            strategy: stackstl::qe::Strategy::Qsat,
            precision: positive_rational("--qe-precision", &qe_precision)?,
            portfolio: Default::default(),
        },
    };
    let text = io::read_input(&problem).map_err(|e| BadInput(e.to_string()))?;
    let stem = problem
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("problem")
        .to_string();
    let template = sweep::Template::new(&text, &param.name)
        .map_err(|e| BadInput(format!("error: {e}\n  --> {}", problem.display())))?;
    let out_dir = out.unwrap_or_else(|| PathBuf::from(format!("sweep-{stem}-{}", param.name)));
    let opts = sweep::SweepOptions {
        integer: integer || template.integer_place,
        param,
        precision,
        margin,
        synth: synth::SynthOptions {
            solution: solution_of(follower, solution),
            engine,
            timeout: timeout(t)?,
            loop_options: synth::LoopOptions {
                seed,
                samples,
                max_iters,
                patience,
                ..synth::LoopOptions::default()
            },
        },
        out_dir,
        stem,
        source: problem.display().to_string(),
        max_undecided,
    };
    let name = opts.param.name.clone();
    let s = sweep::run(&text, &opts, |p| {
        if !quiet {
            let mark = match p.status {
                Status::Plan => "plan   ",
                Status::NoPlan => "no plan",
                Status::Undecided => "?      ",
            };
            note(&format!(
                "[sweep] {name} = {:<20} {mark}  {:.2} s  {}",
                sweep::show(&p.value),
                p.elapsed.as_secs_f64(),
                p.why
            ));
        }
    })
    .map_err(|e| BadInput(e.0))?;
    if let Some(path) = &svg {
        if let Err(m) = write_picture(path, &s.svg(), "the picture is printed on stdout instead") {
            return Err(instead(&s.svg(), m));
        }
    }
    if json {
        print_json(&s.json())?;
    } else {
        say(&s.human())?;
    }
    Ok(s.exit_code())
}
