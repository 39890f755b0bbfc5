//! `stackstl mpc`: the closed loop (docs/DESIGN.md §9), its summary and its files.

use stackstl::mpc::{self, MpcOptions, MpcRun, MpcStop, Policy, Progress};
use stackstl::problem::Problem;
use stackstl::rational::{approx_decimal, format_rational, human_rational, Rat};
use stackstl::synth;

use crate::args::{Engine, MpcArgs};
use crate::commands::{solution_of, timeout};
use crate::inputs::follower_of;
use crate::load_problem;
use crate::output::*;

/// `stackstl mpc`.
pub(crate) fn mpc(args: MpcArgs) -> Result<u8, BadInput> {
    let MpcArgs {
        problem,
        follower_policy,
        solution,
        engine,
        follower,
        timeout: t,
        max_iters,
        patience,
        seed,
        out,
        svg,
        json,
        quiet,
    } = args;
    check_outputs(&[("--svg", svg.as_deref())])?;
    check_output_dir("--out", Some(&out))?;
    let record = out.join("mpc.json");
    if record.exists() {
        check_outputs(&[("--out", Some(&record))])?;
    }
    if let Some(s) = &svg {
        check_picture("--svg", s)?;
    }
    let policy = match follower_policy.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        ["worst"] => Policy::Worst,
        ["random"] => Policy::Random(seed),
        ["adversarial"] => Policy::Adversarial,
        ["replay", file] => Policy::Replay(follower_of(std::path::Path::new(file), None)?.0),
        ["replay"] => {
            return Err(BadInput(
                "error: --follower-policy replay needs the file of the recorded follower sequence: --follower-policy replay FILE".into(),
            ))
        }
        _ => {
            return Err(BadInput(format!(
                "error: unknown --follower-policy `{}` (expected worst, random, replay FILE or adversarial)",
                follower_policy.join(" ")
            )))
        }
    };
    let engine = match engine {
        Engine::Cegis => synth::Engine::Cegis,
        Engine::Milp => synth::Engine::Milp(Default::default()),
        Engine::Qe => synth::Engine::Qe {
            strategy: stackstl::qe::Strategy::Qsat,
            precision: Rat::new(1.into(), 1000.into()),
            portfolio: Default::default(),
        },
    };
    let p = load_problem(&problem)?;
    let opts = MpcOptions {
        synth: synth::SynthOptions {
            solution: solution_of(follower, solution),
            engine,
            timeout: timeout(t)?,
            loop_options: synth::LoopOptions {
                max_iters,
                patience,
                ..Default::default()
            },
        },
        policy,
        out_dir: out.clone(),
    };
    let started = std::time::Instant::now();
    let run = mpc::run(&p, &problem, &opts, |e| {
        if !quiet {
            if let Some(line) = progress_line(&p, &e, started) {
                note(&line);
            }
        }
    })
    .map_err(|e| BadInput(format!("error: {e}")))?;
    let doc = mpc::json::document(&p, &run);
    let text = format!("{}\n", serde_json::to_string_pretty(&doc)?);
    let written = stackstl::io::write_atomic(&record, text.as_bytes());
    if let Some(path) = &svg {
        match stackstl::plot::mpc_svg(&p, &run) {
            Some(Ok(picture)) => {
                if let Err(m) = write_picture(path, &picture, "the summary is printed") {
                    note(&m);
                }
            }
            Some(Err(e)) => note(&format!("no picture: {e}")),
            None => note("no picture: the run stopped before its last step"),
        }
    }
    if let Err(e) = written {
        // the record is not thrown away: it goes to stdout
        say(&text)?;
        return Err(BadInput(format!(
            "error: cannot write {}: {e}\n  = note: the record is on stdout",
            record.display()
        )));
    }
    if json {
        say(&text)?;
    } else {
        say(&summary(&p, &run, &record))?;
    }
    Ok(match &run.stop {
        MpcStop::Completed => match &run.played {
            Some(pl) if pl.leader_satisfied => 0,
            _ => 1,
        },
        MpcStop::NoPlan { .. } | MpcStop::LeftStates { .. } => 1,
        MpcStop::Unknown { .. } => 3,
    })
}

fn vector(v: &[Rat]) -> String {
    format!(
        "({})",
        v.iter().map(format_rational).collect::<Vec<_>>().join(", ")
    )
}

fn progress_line(p: &Problem, e: &Progress<'_>, started: std::time::Instant) -> Option<String> {
    match e {
        Progress::Planning(_) => None,
        Progress::Step(rec, next) => {
            let margin = rec.margin.as_ref().map_or(
                "the leader's spec is decided: the last commitment plays on".to_string(),
                |m| {
                    format!(
                        "commitment certified, worst-case margin {}",
                        human_rational(m)
                    )
                },
            );
            let warm = rec.warm.as_ref().map_or(String::new(), |w| {
                if w.kept {
                    "; the previous tail kept".to_string()
                } else {
                    match &w.margin {
                        Some(m) => format!("; the previous tail: margin {}", approx_decimal(m, 4)),
                        None => format!(
                            "; the previous tail is {}",
                            stackstl::certificate::CertVerdict::from(w.verdict)
                        ),
                    }
                }
            });
            Some(format!(
                "step {} ({} of {}, {:.1} s): {margin}{warm}; uL = {}, uF = {} -> x[{}] = {}{}",
                rec.k,
                rec.k + 1,
                p.horizon,
                started.elapsed().as_secs_f64(),
                vector(&rec.leader_input),
                vector(&rec.follower_input),
                rec.k + 1,
                vector(next),
                rec.deviation
                    .as_ref()
                    .map_or(String::new(), |d| format!("\n  {d}")),
            ))
        }
    }
}

/// The human summary of a run.
fn summary(p: &Problem, run: &MpcRun, record: &std::path::Path) -> String {
    let mut s = format!(
        "closed loop: {} ({}), {} steps, follower policy {}\n{}",
        p.name,
        p.source.path,
        p.horizon,
        run.policy,
        p.spec_lines()
    );
    s.push_str("step  worst-case margin of the commitment   previous tail    uL[k] ; uF[k]\n");
    for r in &run.steps {
        let m = r
            .margin
            .as_ref()
            .map_or("(decided)".to_string(), |m| approx_decimal(m, 6));
        let w = r.warm.as_ref().map_or("-".to_string(), |w| {
            if w.kept {
                "kept".to_string()
            } else {
                w.margin.as_ref().map_or(
                    stackstl::certificate::CertVerdict::from(w.verdict).to_string(),
                    |m| approx_decimal(m, 6),
                )
            }
        });
        s.push_str(&format!(
            "{:>4}  {:<36}  {:<15}  {} ; {}\n",
            r.k,
            m,
            w,
            vector(&r.leader_input),
            vector(&r.follower_input)
        ));
        if let Some(w) = r.warm.as_ref().filter(|w| w.margin.is_none()) {
            s.push_str(&format!("      the previous tail: {}\n", w.reason));
        }
        if let Some(d) = &r.deviation {
            s.push_str(&format!("      {d}\n"));
        }
    }
    match &run.stop {
        MpcStop::Completed => {}
        MpcStop::NoPlan { step, why } => s.push_str(&format!(
            "stopped at step {step}: the step's game has no plan ({why})\n"
        )),
        MpcStop::LeftStates { step, why } => s.push_str(&format!(
            "stopped at step {step}: {why}; the game is not defined from there, nothing is guaranteed\n"
        )),
        MpcStop::Unknown { step, why } => s.push_str(&format!(
            "stopped at step {step}: no certified commitment ({why})\n"
        )),
    }
    if let Some(pl) = &run.played {
        let show = |e: &stackstl::stl::Ext| match e.finite() {
            Some(r) => human_rational(r),
            None => e.to_string(),
        };
        s.push_str(&format!(
            "played trajectory: leader robustness {} ({}), follower robustness {} ({})\n",
            show(&pl.leader_robustness),
            if pl.leader_satisfied {
                "satisfied"
            } else {
                "VIOLATED"
            },
            show(&pl.follower_robustness),
            if pl.follower_satisfied {
                "satisfied"
            } else {
                "not satisfied"
            },
        ));
        if let (Some(open), Some(r)) = (run.open_loop_margin(), pl.leader_robustness.finite()) {
            s.push_str(&format!(
                "open-loop guarantee (step 0's certified worst case): {}; the closed loop gains {}\n",
                human_rational(open),
                human_rational(&(r - open))
            ));
        }
    }
    s.push_str(&format!(
        "every step's problem and certificate: {}/step-KKK.toml, step-KKK.cert.json (stackstl verify each); the run: {}\n",
        record.parent().map_or(".".into(), |d| d.display().to_string()),
        record.display()
    ));
    s
}

/// `stackstl plot mpc.json -o OUT`: the closed-loop picture of a recorded run (its problem
/// from `--problem`, else the path the run recorded).
pub(crate) fn plot_run(
    path: &std::path::Path,
    problem: Option<std::path::PathBuf>,
    output: &std::path::Path,
) -> Result<u8, BadInput> {
    let text = stackstl::io::read_input(path).map_err(|e| BadInput(format!("error: {e}")))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| located(path, format!("not JSON: {e}")))?;
    let (first, states, commitments, policy) =
        mpc::json::read_back(&v).map_err(|e| located(path, e))?;
    let problem = match problem {
        Some(p) => p,
        None => std::path::PathBuf::from(v["problem"]["path"].as_str().ok_or_else(|| {
            located(
                path,
                "the run records no problem path: give it with --problem",
            )
        })?),
    };
    let p = load_problem(&problem)?;
    let cl = stackstl::plot::ClosedLoop {
        first: &first,
        states: &states,
        commitments: commitments
            .iter()
            .map(|(k, plan, response)| (*k, plan.as_slice(), response.as_slice()))
            .collect(),
        policy: &policy,
    };
    let svg = match stackstl::plot::closed_loop(&p, &cl) {
        Some(Ok(svg)) => svg,
        Some(Err(e)) => return Err(located(path, e)),
        None => return Err(located(
            path,
            "the run stopped before its last step (or does not fit the problem): nothing to draw",
        )),
    };
    if let Err(m) = write_picture(output, &svg, "the picture is printed on stdout instead") {
        return Err(instead(&svg, m));
    }
    Ok(0)
}
