//! Human and machine (JSON) reports of the exact evaluations: `robustness` and
//! `simulate`. Serialization types are kept apart from the internal ones; rationals
//! are canonical strings.

use serde::Serialize;

use crate::dynamics::{self, Sequence, Trajectory};
use crate::problem::Problem;
use crate::rational::{approx_decimal, format_rational};
use crate::stl::{self, Core, Ext, TraceTooShort};

/// Which formula to evaluate.
#[derive(Debug, Clone)]
pub enum Target {
    /// The leader's spec.
    Leader,
    /// The follower's spec.
    Follower,
    /// A formula given on the command line (text, resolved formula).
    Formula(String, Core),
}

/// The result of `stackstl robustness`.
#[derive(Debug, Clone, Serialize)]
pub struct RobustnessReport {
    /// `leader`, `follower` or `formula`.
    pub spec: String,
    /// The formula's text.
    pub formula: String,
    /// The time it was evaluated at.
    pub at: usize,
    /// The formula's horizon (steps it looks ahead).
    pub horizon: usize,
    /// States in the trace.
    pub trace_length: usize,
    /// Boolean satisfaction.
    pub satisfied: bool,
    /// Exact robustness (`"p/q"`, or `"inf"` / `"-inf"`).
    pub robustness: String,
}

fn ext_text(e: &Ext) -> String {
    e.to_string()
}

/// Evaluates a target on a trace at time `at`.
pub fn robustness(
    p: &Problem,
    trace: &Trajectory,
    target: &Target,
    at: usize,
) -> Result<RobustnessReport, TraceTooShort> {
    let (spec, text, core) = match target {
        Target::Leader => ("leader", p.leader.text.clone(), &p.leader.core),
        Target::Follower => ("follower", p.follower.text.clone(), &p.follower.core),
        Target::Formula(t, c) => ("formula", t.clone(), c),
    };
    let satisfied = stl::satisfied(core, trace, at)?;
    let rho = stl::robustness(core, trace, at)?;
    Ok(RobustnessReport {
        spec: spec.to_string(),
        formula: text,
        at,
        horizon: core.horizon(),
        trace_length: trace.len(),
        satisfied,
        robustness: ext_text(&rho),
    })
}

impl RobustnessReport {
    /// The human summary.
    pub fn human(&self) -> String {
        let approx = match crate::rational::parse_rational(&self.robustness) {
            Ok(r) => format!(" (≈ {})", approx_decimal(&r, 6)),
            Err(_) => String::new(),
        };
        format!(
            "{} spec: {}\n  at t = {}: {}\n  robustness: {}{}\n",
            self.spec,
            self.formula,
            self.at,
            if self.satisfied {
                "satisfied"
            } else {
                "violated"
            },
            self.robustness,
            approx
        )
    }
}

/// Spec evaluation inside a simulation report.
#[derive(Debug, Clone, Serialize)]
pub struct SpecResult {
    /// Boolean satisfaction at t = 0.
    pub satisfied: bool,
    /// Exact robustness at t = 0.
    pub robustness: String,
}

/// The result of `stackstl simulate`.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationReport {
    /// State names.
    pub state_names: Vec<String>,
    /// `x[0..=N]`, exact.
    pub states: Vec<Vec<String>>,
    /// `uL[0..N]`.
    pub leader: Vec<Vec<String>>,
    /// `uF[0..N]`.
    pub follower: Vec<Vec<String>>,
    /// Where the follower sequence came from: `plan`, `file` or `fallback`.
    pub follower_source: String,
    /// Whether states `1..=N` stay in X and the inputs in their sets.
    pub admissible: bool,
    /// The first violation, if any.
    pub violation: Option<String>,
    /// The leader's spec on this trajectory.
    pub leader_spec: SpecResult,
    /// The follower's spec on this trajectory.
    pub follower_spec: SpecResult,
}

fn strings(seq: &[Vec<crate::rational::Rat>]) -> Vec<Vec<String>> {
    seq.iter()
        .map(|v| v.iter().map(format_rational).collect())
        .collect()
}

fn spec_result(core: &Core, traj: &Trajectory) -> SpecResult {
    // Problems are validated so that every spec's horizon fits: these cannot fail.
    let satisfied = stl::satisfied(core, traj, 0).unwrap_or(false);
    let robustness =
        stl::robustness(core, traj, 0).map_or_else(|e| e.to_string(), |r| ext_text(&r));
    SpecResult {
        satisfied,
        robustness,
    }
}

/// Simulates a play exactly and evaluates both specs.
pub fn simulate(
    p: &Problem,
    leader: &Sequence,
    follower: &Sequence,
    follower_source: &str,
) -> Result<SimulationReport, dynamics::ShapeError> {
    let traj = dynamics::simulate(p, leader, follower)?;
    let violation = dynamics::input_violation(&p.leader_set, leader)
        .map(|v| format!("leader input {v}"))
        .or_else(|| {
            dynamics::input_violation(&p.follower_set, follower)
                .map(|v| format!("follower input {v}"))
        })
        .or_else(|| dynamics::state_violation(p, &traj).map(|v| format!("state {v}")));
    Ok(SimulationReport {
        state_names: p.state.clone(),
        states: strings(&traj),
        leader: strings(leader),
        follower: strings(follower),
        follower_source: follower_source.to_string(),
        admissible: violation.is_none(),
        violation,
        leader_spec: spec_result(&p.leader.core, &traj),
        follower_spec: spec_result(&p.follower.core, &traj),
    })
}

impl SimulationReport {
    /// The human summary: a table of the trajectory and the verdicts.
    pub fn human(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!("{:>4}  {}\n", "t", self.state_names.join("  ")));
        for (t, x) in self.states.iter().enumerate() {
            out.push_str(&format!("{t:>4}  {}\n", x.join("  ")));
        }
        out.push_str(&format!("follower inputs: {}\n", self.follower_source));
        match &self.violation {
            None => out.push_str("admissible: yes\n"),
            Some(v) => out.push_str(&format!("admissible: no ({v})\n")),
        }
        for (who, r) in [
            ("leader", &self.leader_spec),
            ("follower", &self.follower_spec),
        ] {
            let approx = crate::rational::parse_rational(&r.robustness)
                .map(|v| format!(" (≈ {})", approx_decimal(&v, 6)))
                .unwrap_or_default();
            out.push_str(&format!(
                "{who} spec: {}, robustness {}{approx}\n",
                if r.satisfied { "satisfied" } else { "violated" },
                r.robustness
            ));
        }
        out
    }
}

/// The human summary of a certificate.
pub fn check_summary(p: &Problem, c: &crate::certificate::Certificate) -> String {
    let mut out = format!(
        "problem: {} ({})\nverdict: {}\n  {}\n",
        p.name, p.source.path, c.verdict, c.reason
    );
    if let Some(w) = &c.worst_case {
        let approx = |s: &str| {
            crate::rational::parse_rational(s)
                .map(|v| format!(" (≈ {})", approx_decimal(&v, 6)))
                .unwrap_or_default()
        };
        out.push_str(&format!(
            "worst case over best responses:\n  leader robustness {}{}{}\n  effort {}{}\n  cost {}{}\n",
            if w.attained { "" } else { "inf " },
            w.leader_robustness,
            approx(&w.leader_robustness),
            w.effort,
            approx(&w.effort),
            w.cost,
            approx(&w.cost)
        ));
    }
    if c.follower_witness.is_some() {
        out.push_str("follower witness: a successful response (in the certificate)\n");
    }
    if let Some(cx) = &c.counterexample {
        out.push_str(&format!(
            "counterexample follower sequence: {} steps (in the certificate)\n",
            cx.len()
        ));
    }
    out.push_str("claims:\n");
    for cl in &c.claims {
        out.push_str(&format!(
            "  [{}] {} — {}{}\n",
            if cl.holds { "ok" } else { "fails" },
            cl.statement,
            cl.method,
            if cl.confirmed_by.is_empty() {
                String::new()
            } else {
                format!(" [confirmed by {}]", cl.confirmed_by.join(", "))
            }
        ));
    }
    out.push_str(&format!("solver: {} {}\n", c.solver.name, c.solver.version));
    out
}

/// The machine form of a verification.
#[derive(Debug, Clone, Serialize)]
pub struct VerificationOut {
    /// Whether the certificate is accepted.
    pub accepted: bool,
    /// Its verdict.
    pub verdict: crate::certificate::CertVerdict,
    /// Per claim: id, agrees, note, confirmations.
    pub claims: Vec<VerifiedClaim>,
    /// Problems with the certificate as a whole.
    pub problems: Vec<String>,
    /// Engine annotations not re-derived.
    pub unchecked: Vec<String>,
}

/// One re-checked claim.
#[derive(Debug, Clone, Serialize)]
pub struct VerifiedClaim {
    /// The claim id.
    pub claim: String,
    /// Whether the re-check agrees with the certificate.
    pub ok: bool,
    /// What the re-check found.
    pub note: String,
    /// Second solvers that confirmed it.
    pub confirmed_by: Vec<String>,
}

/// The machine form of a verification.
pub fn verification_json(v: &crate::verify::Verification) -> VerificationOut {
    VerificationOut {
        accepted: v.accepted(),
        verdict: v.verdict,
        claims: v
            .claims
            .iter()
            .map(|c| VerifiedClaim {
                claim: c.claim.clone(),
                ok: c.ok,
                note: c.note.clone(),
                confirmed_by: c.confirmed_by.clone(),
            })
            .collect(),
        problems: v.problems.clone(),
        unchecked: v.unchecked.clone(),
    }
}

/// The human summary of a verification.
pub fn verification_summary(v: &crate::verify::Verification) -> String {
    let mut out = format!(
        "certificate {} (verdict: {})\n",
        if v.accepted() { "ACCEPTED" } else { "REJECTED" },
        v.verdict
    );
    for c in &v.claims {
        let conf = if c.confirmed_by.is_empty() {
            String::new()
        } else {
            format!(" [confirmed by {}]", c.confirmed_by.join(", "))
        };
        out.push_str(&format!(
            "  [{}] {}: {}{}\n",
            if c.ok { "ok" } else { "REJECTED" },
            c.claim,
            c.note,
            conf
        ));
    }
    for p in &v.problems {
        out.push_str(&format!("  [REJECTED] {p}\n"));
    }
    if !v.unchecked.is_empty() {
        out.push_str(&format!(
            "  not re-checked (engine annotations, not part of the verdict): {}\n",
            v.unchecked.join(", ")
        ));
    }
    out
}

/// One progress line per synthesis step (stderr): a loop's iteration or a `qe` query.
pub fn progress(event: crate::synth::Progress<'_>) -> String {
    match event {
        crate::synth::Progress::Iteration(kind, it) => progress_line(kind, it),
        crate::synth::Progress::Query(kind, q) => query_line(kind, q),
    }
}

/// One progress line per answered `qe` query: the margin asked, the answer, the
/// certified worst-case margin of a `sat` answer's plan.
pub fn query_line(kind: crate::cegis::Kind, q: &crate::qe::Query) -> String {
    format!(
        "[{}] query: {} — {}{}  ({:.2}s)",
        kind.as_str(),
        q.margin
            .as_ref()
            .map_or("any plan?".to_string(), |m| format!(
                "margin {}{}",
                if q.strict { ">" } else { ">=" },
                format_rational(m)
            )),
        q.answer,
        q.certified.as_ref().map_or(String::new(), |c| format!(
            ", its plan certified at margin {}",
            approx_decimal(c, 6)
        )),
        q.time.as_secs_f64()
    )
}

/// One progress line per CEGIS iteration (stderr).
pub fn progress_line(kind: crate::cegis::Kind, it: &crate::cegis::Iteration) -> String {
    let f = |v: &Option<crate::rational::Rat>| {
        v.as_ref().map_or("-".to_string(), |r| approx_decimal(r, 6))
    };
    format!(
        "[{}] iteration {:>3}: {:>3} candidates, margin {}, bound {}, certified {}{}{}  (synth {:.2}s, verify {:.2}s)",
        kind.as_str(),
        it.index,
        it.candidates,
        f(&it.margin),
        f(&it.bound),
        f(&it.certified),
        it.counterexample
            .as_ref()
            .map_or(String::new(), |(_, b)| format!(", counterexample ({})", b.as_str())),
        it.robust
            .as_ref()
            .map_or(String::new(), |r| format!(", robust step certified {}", approx_decimal(r, 6))),
        it.synth_time.as_secs_f64(),
        it.verify_time.as_secs_f64()
    )
}

/// The human summary of a synthesis run, whichever engine ran it: the check of the
/// returned plan, the margin bracket (`qe`), the optimality claim, and one row per kind.
pub fn synth_summary(
    p: &Problem,
    c: &crate::certificate::Certificate,
    run: &crate::synth::SynthRun,
) -> String {
    let mut out = check_summary(p, c);
    if let Some(b) = &c.margin_bracket {
        out.push_str(&margin_line(b));
    }
    let kinds: Vec<_> = run.kinds.iter().map(|k| k.kind()).collect();
    out.push_str(&optimality_line(c, &open_kinds(c, &kinds)));
    out.push_str(&format!(
        "{:<13} {:>7} {:>6} {:>14} {:>14} {:>14} {:>9} {:>9}  {}\n",
        "kind", "verdict", "iters", "robustness", "cost", "bound", "synth s", "verify s", "stop"
    ));
    for k in &run.kinds {
        out.push_str(&kind_row(p, k));
    }
    out
}

/// A kind's row of the summary table: its steps (the loop's iterations, the bisection's
/// queries), its certified plan, its proven bound, the time in the synthesis and the
/// verification steps (`qe`: in the quantified queries, and the rest), and its stop.
fn kind_row(p: &Problem, k: &crate::synth::KindRun) -> String {
    use crate::synth::{EngineRun, KindBound, Stop};
    let w = k.best().and_then(|b| b.worst_case.as_ref());
    let (steps, synth, verify) = match &k.0 {
        EngineRun::Loop(o, _) => (
            o.history.len(),
            Some(o.history.iter().map(|i| i.synth_time.as_secs_f64()).sum()),
            Some(o.history.iter().map(|i| i.verify_time.as_secs_f64()).sum()),
        ),
        EngineRun::Qe(o) => {
            let queries: f64 = o.queries.iter().map(|q| q.time.as_secs_f64()).sum();
            let rest = (o.elapsed.as_secs_f64() - queries).max(0.0);
            (o.queries.len(), Some(queries), Some(rest))
        }
    };
    let (synth, verify) = if steps == 0 {
        (None, None)
    } else {
        (synth, verify)
    };
    let bound = match k.bound(p).0 {
        KindBound::AtLeast(b) => approx_decimal(&b, 8),
        _ => "-".into(),
    };
    format!(
        "{:<13} {:>7} {:>6} {:>14} {:>14} {:>14} {:>9} {:>9}  {}\n",
        k.kind().as_str(),
        match (k.best(), k.stop()) {
            (Some(_), _) => "found",
            (None, Stop::NoPlan) => "no-plan",
            (None, _) => "none",
        },
        steps,
        w.map_or("-".into(), |w| approx_decimal(&w.leader_robustness, 6)),
        w.map_or("-".into(), |w| approx_decimal(&w.cost, 8)),
        bound,
        seconds(synth),
        seconds(verify),
        k.stop().text()
    )
}

/// A kind's seconds in a step, or `-` for a kind that ran no iteration (an empty sum of
/// `f64` is −0, which printed `-0.00`).
fn seconds(s: Option<f64>) -> String {
    s.map_or("-".into(), |s| format!("{:.2}", s + 0.0))
}

/// The `qe` run's margin bracket, in words.
fn margin_line(b: &crate::certificate::Bracket) -> String {
    format!(
        "worst-case margin: {}\n",
        match b.hi.as_deref() {
            Some(hi) if hi == b.lo => format!(
                "{} (proven optimal for its kind: no plan of the kind exceeds it)",
                b.lo
            ),
            Some(hi) => format!(
                "in [{}, {hi}) — lo achieved by the certified plan, hi proven unreachable",
                b.lo
            ),
            None => format!(">= {} (achieved); no upper bound proven", b.lo),
        }
    )
}

/// The kinds the certificate proves nothing about: those of `kinds` without an entry in
/// its `proofs` (a proven bound or "no plan"; `certificate::combined_claims` decides the
/// claims from the same classification).
fn open_kinds(c: &crate::certificate::Certificate, kinds: &[crate::cegis::Kind]) -> Vec<String> {
    kinds
        .iter()
        .filter(|k| !c.proofs.iter().any(|p| p.kind == **k))
        .map(|k| k.to_string())
        .collect()
}

/// A gap as the summary prints it: eight decimals, or (a gap that would print as zero, a
/// stop within the loop's tolerance) its size in scientific notation, so that a gap is
/// never shown as `0.00000000`.
fn gap_text(gap: &crate::rational::Rat) -> String {
    let text = approx_decimal(gap, 8);
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
        && *gap != crate::rational::int(0)
    {
        format!("{:.2e}", crate::rational::to_f64(gap))
    } else {
        text
    }
}

/// The summary's optimality line: proven, or the proven bound and the gap, or which
/// kinds are open (then no bound holds over every kind).
fn optimality_line(c: &crate::certificate::Certificate, open: &[String]) -> String {
    let Some(optimal) = c.optimal else {
        return String::new();
    };
    let kinds = match c.solution.as_deref() {
        Some("auto") => "over both kinds",
        _ => "",
    };
    if optimal {
        return format!(
            "optimal: yes (proven{}{kinds})\n",
            if kinds.is_empty() { "" } else { " " }
        );
    }
    let bound = c.cost_bound.as_deref().and_then(crate::certificate::rat_in);
    let cost = c
        .worst_case
        .as_ref()
        .and_then(|w| crate::certificate::rat_in(&w.cost));
    match (bound, cost) {
        (Some(b), Some(cost)) => format!(
            "optimal: not proven; cost bound {} (proven), gap {}\n",
            approx_decimal(&b, 8),
            gap_text(&(cost - &b))
        ),
        _ if !open.is_empty() => format!(
            "optimal: not proven; no cost bound: {} open (neither its optimum nor \"no plan\" proven)\n",
            open.join(" and ")
        ),
        _ => "optimal: not proven; no cost bound proven\n".to_string(),
    }
}

#[cfg(test)]
mod gap_tests {
    use super::gap_text;
    use crate::rational::{int, parse_rational};

    /// A gap within the loop's tolerance is shown by its size, never as zero.
    #[test]
    fn a_tiny_gap_is_never_printed_as_zero() {
        let q = |s: &str| parse_rational(s).unwrap();
        assert_eq!(gap_text(&q("1/100")), "0.01000000");
        assert_eq!(gap_text(&int(0)), "0.00000000");
        assert_eq!(gap_text(&q("1/1677721600")), "5.96e-10");
        assert_eq!(gap_text(&q("-1/1677721600")), "-5.96e-10");
    }
}
