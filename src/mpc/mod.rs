//! Receding-horizon play, `stackstl mpc` (docs/DESIGN.md §9): at every step the leader
//! re-commits from the observed state with the past fixed, each commitment a certified
//! synthesis answer of the step's own game ([`residual`]: a problem file, written out, so
//! that `stackstl verify` re-checks every commitment); the follower plays from a policy;
//! both apply the step. The previous commitment's tail is judged first and handed to the
//! engine as its warm start ([`crate::synth::LoopOptions::warm_start`]), so a commitment
//! is never worse than the tail whenever the tail is certified in the new game.

pub mod json;
pub mod residual;

use std::path::{Path, PathBuf};

use num_traits::Zero;

use crate::certificate::{self, Certificate};
use crate::dynamics::{self, Sequence, Trajectory};
use crate::game::{CheckOptions, Checker, FollowerModel, Verdict};
use crate::problem::Problem;
use crate::rational::{format_rational, Rat};
use crate::stl::{self, Core, Ext};
use crate::synth::{self, SynthOptions, SynthRun};

/// How the follower plays in the closed loop.
#[derive(Debug, Clone)]
pub enum Policy {
    /// The certified worst best response to each commitment (its first input).
    Worst,
    /// A seeded random best response to each commitment: the successful response that
    /// minimizes a random weighting of the follower's inputs (a vertex of one of the
    /// successful responses' polytopes), or the fallback when none succeeds.
    Random(u64),
    /// A recorded follower sequence `uF[0..N)`, played as recorded.
    Replay(Sequence),
    /// Any admissible input: the admissible sequence of the lowest leader robustness
    /// against each commitment (whether or not it meets the follower's spec).
    Adversarial,
}

impl Policy {
    /// The name in the CLI and the JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Policy::Worst => "worst",
            Policy::Random(_) => "random",
            Policy::Replay(_) => "replay",
            Policy::Adversarial => "adversarial",
        }
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct MpcOptions {
    /// The synthesis of every commitment (its `timeout` is per commitment).
    pub synth: SynthOptions,
    /// The follower's policy.
    pub policy: Policy,
    /// Where each step's problem file and certificate are written.
    pub out_dir: PathBuf,
}

/// The previous commitment's tail, judged in the step's game.
#[derive(Debug, Clone)]
pub struct WarmStart {
    /// The exact checker's verdict on the tail.
    pub verdict: Verdict,
    /// Its certified worst-case leader robustness, when certified.
    pub margin: Option<Rat>,
    /// Whether the step's commitment is the tail itself.
    pub kept: bool,
    /// The checker's reason for its verdict.
    pub reason: String,
}

/// One step of the closed loop.
#[derive(Debug, Clone)]
pub struct StepRecord {
    /// The step `k`.
    pub k: usize,
    /// The step's problem file (step 0: the problem as given).
    pub problem: PathBuf,
    /// The commitment's certificate file, when a commitment was made.
    pub certificate_path: Option<PathBuf>,
    /// The commitment's certificate (`None` when the leader's spec was already decided
    /// and the last commitment played on).
    pub certificate: Option<Certificate>,
    /// The commitment `uL[k..N)`.
    pub commitment: Sequence,
    /// Its certified worst-case leader robustness (over the game's best responses).
    pub margin: Option<Rat>,
    /// Its certified worst-case cost in the step's game (the cost to go).
    pub cost: Option<Rat>,
    /// The tail of the previous commitment, judged first (steps after the first).
    pub warm: Option<WarmStart>,
    /// The follower's sequence chosen against the commitment (its policy's answer).
    pub response: Sequence,
    /// Where the follower left its best responses at this step, and how.
    pub deviation: Option<String>,
    /// The inputs played at step `k`.
    pub leader_input: Vec<Rat>,
    /// The follower's input played at step `k`.
    pub follower_input: Vec<Rat>,
}

/// Why a closed-loop run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MpcStop {
    /// Every step was played.
    Completed,
    /// A step's game has no plan (a proven no-plan): the problem itself (step 0), or a
    /// game after the follower left its best responses.
    NoPlan {
        /// The step.
        step: usize,
        /// Why.
        why: String,
    },
    /// The played state left the state set `X` (a replayed or adversarial follower):
    /// the game is not defined from there, so nothing is guaranteed.
    LeftStates {
        /// The time step of the state outside `X`.
        step: usize,
        /// Which bound or constraint it breaks.
        why: String,
    },
    /// A step's synthesis gave up (time limit, solver) with no certified commitment.
    Unknown {
        /// The step.
        step: usize,
        /// Why.
        why: String,
    },
}

/// A closed-loop run.
#[derive(Debug, Clone)]
pub struct MpcRun {
    /// The policy's name.
    pub policy: &'static str,
    /// The steps played.
    pub steps: Vec<StepRecord>,
    /// `x[0..=k]`: the played states (all `N + 1` when completed).
    pub states: Trajectory,
    /// Why it ended.
    pub stop: MpcStop,
    /// The exact robustness of both specs on the played trajectory (completed runs).
    pub played: Option<Played>,
}

/// The specs on the played trajectory.
#[derive(Debug, Clone)]
pub struct Played {
    /// `ρ(φL, x)`.
    pub leader_robustness: Ext,
    /// Whether `φL` holds.
    pub leader_satisfied: bool,
    /// `ρ(φF, x)` (`+∞` without a follower spec).
    pub follower_robustness: Ext,
    /// Whether `φF` holds.
    pub follower_satisfied: bool,
    /// The leader's effort over the played inputs.
    pub leader_effort: Rat,
}

impl MpcRun {
    /// The open-loop guarantee: the first commitment's certified worst-case margin.
    pub fn open_loop_margin(&self) -> Option<&Rat> {
        self.steps.first().and_then(|s| s.margin.as_ref())
    }
    /// The leader's played inputs.
    pub fn leader_inputs(&self) -> Sequence {
        self.steps.iter().map(|s| s.leader_input.clone()).collect()
    }
    /// The follower's played inputs.
    pub fn follower_inputs(&self) -> Sequence {
        self.steps
            .iter()
            .map(|s| s.follower_input.clone())
            .collect()
    }
}

/// What stops a run before it starts or between steps: bad input, a file not written.
#[derive(Debug, thiserror::Error)]
pub enum MpcError {
    /// The replayed follower sequence has the wrong shape.
    #[error("{0}")]
    Replay(String),
    /// A step's problem file could not be built or read back.
    #[error("step {step}: {why}")]
    Step {
        /// The step.
        step: usize,
        /// Why.
        why: String,
    },
    /// Writing a file failed.
    #[error("cannot write {path}: {why}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        why: String,
    },
    /// The synthesis failed (an engine error, not an answer).
    #[error("step {step}: {why}")]
    Synth {
        /// The step.
        step: usize,
        /// Why.
        why: String,
    },
}

/// An event for the progress line.
pub enum Progress<'a> {
    /// A step played.
    Step(&'a StepRecord, &'a [Rat]),
    /// A step's synthesis is starting.
    Planning(usize),
}

/// The closed loop on `p`, read from `path` (whose text the step games are built from).
pub fn run(
    p: &Problem,
    path: &Path,
    opts: &MpcOptions,
    mut progress: impl FnMut(Progress<'_>),
) -> Result<MpcRun, MpcError> {
    let n = p.horizon;
    if let Policy::Replay(seq) = &opts.policy {
        let m = p.follower_inputs.len();
        if seq.len() != n || seq.iter().any(|u| u.len() != m) {
            return Err(MpcError::Replay(format!(
                "the replayed follower sequence must have {n} steps of {m} inputs each, found {} steps",
                seq.len()
            )));
        }
        if let Some(t) = seq.iter().position(|u| !p.follower_set.contains(u)) {
            return Err(MpcError::Replay(format!(
                "the replayed follower input at step {t}, uF[{t}] = {}, is outside the follower's input set U_F",
                shown(&seq[t])
            )));
        }
    }
    let text = std::fs::read_to_string(path).map_err(|e| MpcError::Step {
        step: 0,
        why: e.to_string(),
    })?;
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| MpcError::Write {
        path: opts.out_dir.display().to_string(),
        why: e.to_string(),
    })?;
    remove_earlier_steps(&opts.out_dir);
    let mut states: Trajectory = vec![p.initial.iter().cloned().collect()];
    let mut steps: Vec<StepRecord> = Vec::new();
    // the last commitment made: its step, the commitment and the response to it (played
    // on once the leader's spec is decided), whether a successful response existed
    let mut last: Option<(usize, Sequence, Sequence, bool)> = None;
    let rational = !matches!(opts.synth.solution, synth::Solution::Adversarial);
    for k in 0..n {
        let leader_rest = residual::residual(&p.leader.core, &states, k);
        if k > 0 && !leader_rest.mentions_state() {
            // every window of the leader's spec has closed: nothing left to commit to
            let (at, commit, response, _) = last.clone().expect("a step before this one");
            let shift = k - at;
            let rec = StepRecord {
                k,
                problem: steps[at].problem.clone(),
                certificate_path: None,
                certificate: None,
                commitment: commit[shift..].to_vec(),
                margin: None,
                cost: None,
                warm: None,
                response: response[shift..].to_vec(),
                deviation: None,
                leader_input: commit[shift].clone(),
                follower_input: match &opts.policy {
                    Policy::Replay(seq) => seq[k].clone(),
                    _ => response[shift].clone(),
                },
            };
            let next = dynamics::step(p, &states[k], &rec.leader_input, &rec.follower_input);
            progress(Progress::Step(&rec, &next));
            steps.push(rec);
            states.push(next);
            if let Some(stop) = left_states(p, &states) {
                return Ok(stopped(opts, steps, states, stop));
            }
            continue;
        }
        progress(Progress::Planning(k));
        let (game_path, game) = if k == 0 {
            (path.to_path_buf(), p.clone())
        } else {
            let file = opts.out_dir.join(format!("step-{k:03}.toml"));
            let body = step_problem(p, &text, &states, k)
                .map_err(|why| MpcError::Step { step: k, why })?;
            write(&file, body.as_bytes())?;
            let g = Problem::load(&file).map_err(|e| MpcError::Step {
                step: k,
                why: e.to_string(),
            })?;
            (file, g)
        };
        // the previous commitment's tail, judged in this game
        let warm = match steps.last() {
            Some(prev) => {
                let tail = prev.commitment[1..].to_vec();
                let r = Checker::new(&game)
                    .check(&tail, &check_options(opts))
                    .map_err(|e| MpcError::Synth {
                        step: k,
                        why: e.to_string(),
                    })?;
                let prev_success = last.as_ref().is_some_and(|l| l.3);
                // (a tail the checker could not judge in time says nothing of the follower)
                let judged = r.verdict != Verdict::Unknown;
                let now_success = r.witness.is_some()
                    || r.claims.iter().any(|c| {
                        c.kind == crate::game::ClaimKind::SuccessfulResponseExists && c.holds
                    });
                // a best response played leaves a successful continuation (§9)
                if prev_success && judged && !now_success && rational {
                    let prev = steps.last_mut().expect("a step before this one");
                    prev.deviation.get_or_insert_with(|| {
                        format!(
                            "the follower left its best responses at step {}: no successful response to that step's commitment continues uF[{}] = {}",
                            k - 1,
                            k - 1,
                            shown(&prev.follower_input)
                        )
                    });
                }
                let margin = matches!(
                    r.verdict,
                    Verdict::Cooperative | Verdict::Antagonistic | Verdict::Adversarial
                )
                .then(|| r.worst_case.as_ref().map(|w| w.leader_robustness.clone()))
                .flatten();
                Some((
                    tail,
                    WarmStart {
                        verdict: r.verdict,
                        margin,
                        kept: false,
                        reason: r.reason.clone(),
                    },
                    r,
                ))
            }
            None => None,
        };
        let mut sopts = opts.synth.clone();
        sopts.loop_options.warm_start = warm.as_ref().map(|(t, ..)| t.clone());
        let sr: SynthRun = synth::run(&game, &sopts, |_| {}).map_err(|e| MpcError::Synth {
            step: k,
            why: e.to_string(),
        })?;
        let tail_certified = warm
            .as_ref()
            .map(|(_, _, r)| r)
            .filter(|r| certified_for(r.verdict, &opts.synth.solution));
        let (best, cert) = match (sr.chosen(), tail_certified) {
            (Some(chosen), _) => {
                let best = chosen
                    .best()
                    .expect("a chosen run has a certified plan")
                    .clone();
                let cert = certificate::from_run(&game, &sr);
                (best, cert)
            }
            // the engine certified nothing within its limit (or does not take a warm
            // start): the tail, certified by the exact checker, is the commitment (§9)
            (None, Some(r)) if !sr.no_plan() => {
                let model = check_options(opts).follower;
                let cert =
                    certificate::from_check(&game, r, model, certificate::EngineName::Check, 0);
                (r.clone(), cert)
            }
            (None, _) => {
                let cert = certificate::from_run(&game, &sr);
                let why = format!("{}: {}", cert.verdict, cert.reason);
                let stop = if sr.no_plan() {
                    MpcStop::NoPlan { step: k, why }
                } else {
                    MpcStop::Unknown { step: k, why }
                };
                return Ok(stopped(opts, steps, states, stop));
            }
        };
        let cert_path = opts.out_dir.join(format!("step-{k:03}.cert.json"));
        write(&cert_path, cert.to_json().as_bytes())?;
        let commitment = best.leader.clone();
        let warm = warm.map(|(tail, mut w, _)| {
            w.kept = tail == commitment;
            w
        });
        let success = best.witness.is_some();
        let response = respond(&game, &best, &opts.policy, k, opts)
            .map_err(|why| MpcError::Synth { step: k, why })?;
        // with no successful response the fallback is the best response
        let deviation = (rational && !success && response[0] != game.fallback[0]).then(|| {
            format!(
                "the follower left its best responses at step {k}: no successful response exists, so its best response is the fallback uF[{k}] = {}, but it played {}",
                shown(&game.fallback[0]),
                shown(&response[0])
            )
        });
        let rec = StepRecord {
            k,
            problem: game_path,
            certificate_path: Some(cert_path),
            commitment: commitment.clone(),
            margin: best
                .worst_case
                .as_ref()
                .map(|w| w.leader_robustness.clone()),
            cost: best.worst_case.as_ref().map(|w| w.cost.clone()),
            warm,
            response: response.clone(),
            deviation,
            leader_input: commitment[0].clone(),
            follower_input: response[0].clone(),
            certificate: Some(cert),
        };
        let next = dynamics::step(p, &states[k], &rec.leader_input, &rec.follower_input);
        progress(Progress::Step(&rec, &next));
        steps.push(rec);
        states.push(next);
        last = Some((k, commitment, response, success));
        if let Some(stop) = left_states(p, &states) {
            return Ok(stopped(opts, steps, states, stop));
        }
    }
    // the last step's input: the whole played follower sequence must meet φF when a
    // successful response was its best response
    if rational
        && last.as_ref().is_some_and(|l| l.3)
        && !stl::satisfied(&p.follower.core, &states, 0).unwrap_or(false)
    {
        if let Some(prev) = steps.iter_mut().rev().find(|s| s.certificate.is_some()) {
            let at = prev.k;
            prev.deviation.get_or_insert_with(|| {
                format!("the follower left its best responses at step {at}: the played follower sequence does not meet its spec")
            });
        }
    }
    let leader_effort = crate::game::effort(
        p.cost.norm,
        &steps.iter().map(|s| s.leader_input.clone()).collect(),
    );
    let rob = |c: &Core| stl::robustness(c, &states, 0).unwrap_or(Ext::NegInf);
    let sat = |c: &Core| stl::satisfied(c, &states, 0).unwrap_or(false);
    let played = Played {
        leader_robustness: rob(&p.leader.core),
        leader_satisfied: sat(&p.leader.core),
        follower_robustness: rob(&p.follower.core),
        follower_satisfied: sat(&p.follower.core),
        leader_effort,
    };
    Ok(MpcRun {
        policy: opts.policy.name(),
        steps,
        states,
        stop: MpcStop::Completed,
        played: Some(played),
    })
}

fn check_options(opts: &MpcOptions) -> CheckOptions {
    CheckOptions {
        follower: if matches!(opts.synth.solution, synth::Solution::Adversarial) {
            FollowerModel::Adversarial
        } else {
            FollowerModel::Rational
        },
        timeout: opts.synth.timeout,
        diagnose: true,
        ..CheckOptions::default()
    }
}

/// The follower's answer to the commitment `best` in `game`, by its policy (a sequence
/// over the game's horizon; only its first input is played).
fn respond(
    game: &Problem,
    best: &crate::game::CheckResult,
    policy: &Policy,
    k: usize,
    opts: &MpcOptions,
) -> Result<Sequence, String> {
    let plan = &best.leader;
    let fallback = || game.fallback.clone();
    let worst = || {
        best.worst_case
            .as_ref()
            .and_then(|w| w.response.clone())
            .unwrap_or_else(fallback)
    };
    Ok(match policy {
        Policy::Worst => worst(),
        Policy::Replay(seq) => seq[k..].to_vec(),
        Policy::Random(seed) => {
            if best.witness.is_none() {
                // no successful response: the fallback is the best response
                fallback()
            } else {
                let mut rng = crate::cegis::SplitMix::new(
                    seed.wrapping_add(k as u64).wrapping_mul(0x9E37_79B9),
                );
                let weights: Vec<Vec<Rat>> = (0..game.horizon)
                    .map(|_| {
                        (0..game.follower_inputs.len())
                            .map(|_| Rat::from_integer(((rng.next() % 17) as i64 - 8).into()))
                            .collect()
                    })
                    .collect();
                Checker::new(game)
                    .sample_success(plan, &weights, opts.synth.timeout)
                    .map_err(|e| e.to_string())?
                    .or_else(|| best.witness.clone())
                    .unwrap_or_else(worst)
            }
        }
        Policy::Adversarial => {
            let r = Checker::new(game)
                .check(
                    plan,
                    &CheckOptions {
                        follower: FollowerModel::Adversarial,
                        timeout: opts.synth.timeout,
                        diagnose: true,
                        ..CheckOptions::default()
                    },
                )
                .map_err(|e| e.to_string())?;
            r.counterexample
                .or_else(|| r.worst_case.and_then(|w| w.response))
                .unwrap_or_else(worst)
        }
    })
}

/// Whether a checker's verdict is a plan of a kind `solution` asks for.
fn certified_for(v: Verdict, solution: &synth::Solution) -> bool {
    use synth::Solution as S;
    matches!(
        (solution, v),
        (S::Auto, Verdict::Cooperative | Verdict::Antagonistic)
            | (S::Cooperative, Verdict::Cooperative)
            | (S::Antagonistic, Verdict::Antagonistic)
            | (S::Adversarial, Verdict::Adversarial)
    )
}

fn shown(u: &[Rat]) -> String {
    format!(
        "({})",
        u.iter().map(format_rational).collect::<Vec<_>>().join(", ")
    )
}

/// A run that ended before its last step (no played robustness: the trajectory is cut).
fn stopped(opts: &MpcOptions, steps: Vec<StepRecord>, states: Trajectory, stop: MpcStop) -> MpcRun {
    MpcRun {
        policy: opts.policy.name(),
        steps,
        states,
        stop,
        played: None,
    }
}

/// The stop when the last played state is outside `X`.
fn left_states(p: &Problem, states: &Trajectory) -> Option<MpcStop> {
    let t = states.len() - 1;
    let x = &states[t];
    (!p.state_set.contains(x)).then(|| MpcStop::LeftStates {
        step: t,
        why: format!(
            "the played state x[{t}] = {} is outside the state set X",
            shown(x)
        ),
    })
}

/// Removes the step files an earlier run left in `dir` (`step-KKK.toml`,
/// `step-KKK.cert.json`, for any `KKK`), so that the folder holds this run's only.
fn remove_earlier_steps(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let stem = name
            .strip_suffix(".cert.json")
            .or_else(|| name.strip_suffix(".toml"));
        let ours = stem
            .and_then(|s| s.strip_prefix("step-"))
            .is_some_and(|d| d.len() >= 3 && d.bytes().all(|b| b.is_ascii_digit()));
        if ours && e.path().is_file() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The problem file of step `k`: the original's text edited in place — the name, the
/// description, the horizon, the initial state, both specs (their past parts evaluated
/// on `states[..k]`) and the fallback's tail replaced; everything else (dynamics, bounds,
/// regions, cost, comments) exactly as written, so that its numbers read as the
/// original's (a TOML float is read from its text, DESIGN §4).
fn step_problem(p: &Problem, text: &str, states: &Trajectory, k: usize) -> Result<String, String> {
    use toml_edit::{value, Array, DocumentMut, Item};
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| e.to_string())?;
    let exact = |v: &[Rat]| -> Array { v.iter().map(format_rational).collect() };
    let names = &p.state;
    // a shared region of the residual specs: written once, as a region of the step's own
    let mut regions =
        residual::Regions::new(p.regions.keys().chain(names).cloned(), &format!("step{k}_"));
    let mut spec_text = |c: &Core| {
        stl::print(&residual::surface(
            &residual::residual(c, states, k),
            names,
            &mut regions,
        ))
    };
    doc["name"] = value(format!("{}-step{k}", p.name));
    doc["description"] = value(format!(
        "Step {k} of the closed loop on `{}` (docs/DESIGN.md §9): the state x[{k}] observed and the past fixed; both specs are the original ones read over the whole trajectory, their parts before t = {k} evaluated exactly on the played states {}.",
        p.name,
        states[..k].iter().map(|x| shown(x)).collect::<Vec<_>>().join(" ")
    ));
    doc["horizon"] = value((p.horizon - k) as i64);
    let table = |doc: &DocumentMut, name: &str| match doc.get(name) {
        Some(i) if i.is_table_like() => Ok(()),
        _ => Err(format!("the problem has no [{name}] table")),
    };
    table(&doc, "system")?;
    doc["system"]["initial"] = value(exact(&states[k]));
    table(&doc, "leader")?;
    doc["leader"]["spec"] = value(spec_text(&p.leader.core));
    if doc.get("follower").is_some_and(Item::is_table_like) {
        doc["follower"]["spec"] = value(spec_text(&p.follower.core));
        let tail = &p.fallback[k..];
        doc["follower"]["fallback"] = if tail.iter().flatten().all(Zero::is_zero) {
            value("zero")
        } else {
            value(tail.iter().map(|u| exact(u)).collect::<Array>())
        };
    }
    if !regions.written.is_empty() {
        if !doc.get("regions").is_some_and(Item::is_table_like) {
            doc["regions"] = toml_edit::table();
        }
        for (name, body) in &regions.written {
            doc["regions"][name.as_str()] = value(stl::print(body));
        }
    }
    Ok(doc.to_string())
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), MpcError> {
    crate::io::write_atomic(path, bytes).map_err(|e| MpcError::Write {
        path: path.display().to_string(),
        why: e.to_string(),
    })
}

/// Simulates the played inputs (a cross-check of the step-by-step states in the tests).
pub fn replayed(p: &Problem, run: &MpcRun) -> Option<Trajectory> {
    dynamics::simulate(p, &run.leader_inputs(), &run.follower_inputs()).ok()
}
