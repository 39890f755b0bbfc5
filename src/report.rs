//! Human and machine (JSON) reports of the exact evaluations: `robustness` and
//! `simulate`. Serialization types are kept apart from the internal ones; rationals
//! are canonical strings.

use serde::Serialize;

use crate::dynamics::{self, Sequence, Trajectory};
use crate::problem::Problem;
use crate::rational::{approx_decimal, format_rational, human_text};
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
    /// The formula's text (a problem's spec with every grouping in parentheses).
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
    /// Where the robustness is decided: the sub-formulas and times from the formula at
    /// `at` down to one atom.
    pub decided_by: Vec<LinkOut>,
    /// `--signal`: the robustness at every time the trace allows, of the formula (and,
    /// `--subformulas`, of each sub-formula, the formula first).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub signals: Vec<SignalOut>,
}

/// One link of a deciding chain (`stl::explain::decide`).
#[derive(Debug, Clone, Serialize)]
pub struct LinkOut {
    /// The sub-formula's operator, or (last) its atom.
    pub what: String,
    /// The time it is evaluated at.
    pub t: usize,
    /// Its robustness there, exact.
    pub robustness: String,
}

/// A formula's robustness signal: `robustness[t]` for every `t` the trace allows.
#[derive(Debug, Clone, Serialize)]
pub struct SignalOut {
    /// The (sub-)formula, fully parenthesized.
    pub formula: String,
    /// `ρ(formula, x, t)` for `t = 0, 1, …`, exact.
    pub robustness: Vec<String>,
}

/// Which robustness signals `stackstl robustness` reports (`--signal`, `--subformulas`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Signals {
    /// Only the value at the requested time.
    #[default]
    None,
    /// The formula's signal.
    Formula,
    /// The signal of every sub-formula.
    Subformulas,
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
    signals: Signals,
) -> Result<RobustnessReport, TraceTooShort> {
    let (spec, text, core) = match target {
        Target::Leader => ("leader", p.leader.grouped(), &p.leader.core),
        Target::Follower => ("follower", p.follower.grouped(), &p.follower.core),
        Target::Formula(t, c) => ("formula", t.clone(), c),
    };
    let satisfied = stl::satisfied(core, trace, at)?;
    let rho = stl::robustness(core, trace, at)?;
    let decided_by = stl::explain::decide(core, trace, at, &p.state)?
        .into_iter()
        .map(|l| LinkOut {
            what: l.what,
            t: l.t,
            robustness: ext_text(&l.robustness),
        })
        .collect();
    let formulas = match signals {
        Signals::None => Vec::new(),
        Signals::Formula => vec![core],
        Signals::Subformulas => stl::explain::subformulas(core),
    };
    let signals = formulas
        .into_iter()
        .map(|f| SignalOut {
            formula: stl::explain::text(f, &p.state),
            robustness: stl::explain::signal(f, trace)
                .iter()
                .map(ext_text)
                .collect(),
        })
        .collect();
    Ok(RobustnessReport {
        spec: spec.to_string(),
        formula: text,
        at,
        horizon: core.horizon(),
        trace_length: trace.len(),
        satisfied,
        robustness: ext_text(&rho),
        decided_by,
        signals,
    })
}

impl RobustnessReport {
    /// The human summary.
    pub fn human(&self) -> String {
        let mut out = format!(
            "{} spec: {}\n  at t = {}: {}\n  robustness: {}\n",
            self.spec,
            self.formula,
            self.at,
            if self.satisfied {
                "satisfied"
            } else {
                "violated"
            },
            human_text(&self.robustness)
        );
        let links: Vec<(&str, usize)> = self
            .decided_by
            .iter()
            .map(|l| (l.what.as_str(), l.t))
            .collect();
        if let Some((head, path)) = deciding_chain(&links) {
            out.push_str(&format!("  {head}\n{path}"));
        }
        out.push_str(&self.signal_table());
        out
    }

    /// The signals as a table: a row per time, a column per (sub-)formula, named by
    /// number in a legend above it.
    fn signal_table(&self) -> String {
        if self.signals.is_empty() {
            return String::new();
        }
        let mut out = String::from("robustness signal (~: rounded to 6 decimals):\n");
        for (k, s) in self.signals.iter().enumerate() {
            out.push_str(&format!("  [{}] {}\n", k + 1, s.formula));
        }
        let rows = self
            .signals
            .iter()
            .map(|s| s.robustness.len())
            .max()
            .unwrap_or(0);
        let cells: Vec<Vec<String>> = (0..rows)
            .map(|t| {
                std::iter::once(t.to_string())
                    .chain(
                        self.signals
                            .iter()
                            .map(|s| s.robustness.get(t).map_or(String::new(), |v| cell(v))),
                    )
                    .collect()
            })
            .collect();
        let header: Vec<String> = std::iter::once("t".to_string())
            .chain((1..=self.signals.len()).map(|k| format!("[{k}]")))
            .collect();
        out.push_str(&aligned(&header, &cells));
        out
    }
}

/// A table, right-aligned, two spaces between columns, indented by two.
fn aligned(header: &[String], rows: &[Vec<String>]) -> String {
    let widths: Vec<usize> = (0..header.len())
        .map(|k| {
            rows.iter()
                .map(|r| r[k].chars().count())
                .chain([header[k].chars().count()])
                .max()
                .unwrap_or(1)
        })
        .collect();
    let line = |cells: &[String]| {
        let text: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect();
        format!("  {}\n", text.join("  ").trim_end())
    };
    let mut out = line(header);
    for r in rows {
        out.push_str(&line(r));
    }
    out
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
            out.push_str(&format!(
                "{who} spec: {}, robustness {}\n",
                if r.satisfied { "satisfied" } else { "violated" },
                human_text(&r.robustness)
            ));
        }
        out
    }
}

/// The human summary of a certificate.
pub fn check_summary(p: &Problem, c: &crate::certificate::Certificate, plan: PlanFormat) -> String {
    // plain synthesis keeps the certificate's verdict word (docs/DECISIONS.md "Plain
    // synthesis") and says what it means here
    let plain = p.is_plain() && c.verdict == crate::certificate::CertVerdict::Cooperative;
    let (note, reason) = if plain {
        (
            " (plain synthesis: no follower)",
            "the plan's own play stays in X and meets the leader spec",
        )
    } else {
        ("", c.reason.as_str())
    };
    let mut out = format!(
        "problem: {} ({})\nverdict: {}{note}\n  {reason}\n",
        p.name, p.source.path, c.verdict
    );
    out.insert_str(out.find('\n').map_or(0, |i| i + 1), &p.spec_lines());
    if let Some(w) = &c.worst_case {
        out.push_str(&format!(
            "worst case over best responses:\n  leader robustness {}{}\n  effort {}\n  cost {}\n",
            if w.attained { "" } else { "inf " },
            human_text(&w.leader_robustness),
            human_text(&w.effort),
            human_text(&w.cost)
        ));
    }
    out.push_str(&plan_block(p, c, plan));
    if c.follower_witness.is_some() && plan != PlanFormat::Table {
        out.push_str(
            "follower witness: a successful response (the certificate's `witness` play)\n",
        );
    }
    if c.counterexample.is_some() && plan != PlanFormat::Table {
        out.push_str("counterexample: a successful response that breaks the leader spec (the certificate's `counterexample` play)\n");
    }
    out.push_str(&conditions(c));
    if let Some(ex) = &c.explanation {
        out.push_str(&explanation_lines(ex));
    }
    out.push_str(&solver_line(c));
    out
}

/// Every condition of the verdict, holding or failing, with what backs it and, for a
/// failure, where and by how much; a fallback play that leaves X where the setting does
/// not require it says so.
fn conditions(c: &crate::certificate::Certificate) -> String {
    let when_played = c.fallback_admissibility == crate::problem::FallbackAdmissibility::WhenPlayed;
    let played = c
        .claims
        .iter()
        .any(|cl| cl.claim == "successful-response-exists" && !cl.holds);
    let mut out = String::from("conditions:\n");
    for cl in &c.claims {
        let exempt = cl.claim == "fallback-admissible"
            && !cl.holds
            && when_played
            && !played
            && c.follower_model == crate::game::FollowerModel::Rational;
        out.push_str(&format!(
            "  [{}] {} — {}{}\n",
            match (cl.holds, exempt) {
                (true, _) => "ok",
                (false, true) => "not required",
                (false, false) => "fails",
            },
            cl.statement,
            cl.method,
            if cl.confirmed_by.is_empty() {
                String::new()
            } else {
                format!(" [confirmed by {}]", cl.confirmed_by.join(", "))
            }
        ));
        if let Some(d) = &cl.detail {
            out.push_str(&format!("      {d}\n"));
        }
        if exempt {
            out.push_str("      fallback_admissibility = \"when-played\": the fallback is not played (successful responses exist)\n");
        }
    }
    out
}

/// The `solver:` line: the certificate's Z3, and for the MILP engine HiGHS first (it
/// made the synthesis and verification steps; Z3 the exact checks).
fn solver_line(c: &crate::certificate::Certificate) -> String {
    let z3 = format!("{} {}", c.solver.name, c.solver.version);
    if c.engine == crate::certificate::EngineName::Milp {
        format!(
            "solver: HiGHS {} (the MILP synthesis and verification steps), {z3} (the exact checks)\n",
            crate::milp::highs_version()
        )
    } else {
        format!("solver: {z3}\n")
    }
}

/// `check --snap`'s head: the tolerance, the largest change and where, and both
/// verdicts with their reasons (the snapped plan's full summary follows).
pub fn snap_summary(
    p: &Problem,
    tol: &crate::rational::Rat,
    change: &crate::rational::Rat,
    at: Option<(usize, usize)>,
    raw: &crate::certificate::Certificate,
    snapped: &crate::certificate::Certificate,
) -> String {
    let place = at.map_or(String::new(), |(t, k)| {
        format!(
            ", at {} t = {t}",
            p.leader_inputs.get(k).map_or("?", String::as_str)
        )
    });
    format!(
        "--snap {}: each entry replaced by the simplest rational within it (largest change ≈ {:.1e}{place}, exactly {})\n  raw plan:     {} — {}\n  snapped plan: {} — {}\n\nthe snapped plan:\n",
        format_rational(tol),
        crate::rational::to_f64(change),
        format_rational(change),
        raw.verdict,
        raw.reason,
        snapped.verdict,
        snapped.reason
    )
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

/// [`progress`], with a plain problem's one kind named `plain` (docs/DECISIONS.md "Plain
/// synthesis").
pub fn progress_of(p: &Problem, event: crate::synth::Progress<'_>) -> String {
    let line = progress(event);
    match line.strip_prefix("[cooperative]") {
        Some(rest) if p.is_plain() => format!("[plain]{rest}"),
        _ => line,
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
        "[{}] iteration {:>3}: {:>3} candidates, margin {}, bound {}{}, certified {}{}{}  (synth {:.2}s, verify {:.2}s)",
        kind.as_str(),
        it.index,
        it.candidates,
        f(&it.margin),
        f(&it.bound),
        it.bound_fell.map_or(String::new(), |why| format!(
            " (falls: {why}; bounds count from here)"
        )),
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
    plan: PlanFormat,
) -> String {
    let mut out = check_summary(p, c, plan);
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
    if let Some(lv) = &c.least_violating {
        out.push_str(&least_violating_block(lv));
    }
    out
}

/// The least-violating section of a no-plan summary: its plan, worst case and bound.
fn least_violating_block(lv: &crate::certificate::LeastViolatingOut) -> String {
    let text = human_text;
    let mut out = format!(
        "least-violating plan (leader robustness raised by {} to solve it): {}\n",
        lv.shift, lv.verdict
    );
    let Some(w) = &lv.worst_case else {
        out.push_str("  no certified plan even with the leader spec relaxed\n");
        return out;
    };
    out.push_str(&format!(
        "  worst-case leader robustness {}{}\n  effort {}\n  cost {}\n",
        if w.attained { "" } else { "inf " },
        text(&w.leader_robustness),
        text(&w.effort),
        text(&w.cost)
    ));
    out.push_str(&match (lv.optimal, lv.cost_bound.as_deref()) {
        (Some(true), _) => "  optimal: yes (proven)\n".to_string(),
        (_, Some(b)) => format!("  optimal: not proven; cost bound {} (proven)\n", text(b)),
        _ => "  optimal: not proven; no cost bound proven\n".to_string(),
    });
    if let Some(plan) = &lv.leader_plan {
        out.push_str("  plan (t: leader inputs):\n");
        for (t, row) in plan.iter().enumerate() {
            out.push_str(&format!("    {t}: {}\n", row.join(", ")));
        }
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
    let name = if p.is_plain() && k.kind() == crate::cegis::Kind::Cooperative {
        "plain"
    } else {
        k.kind().as_str()
    };
    format!(
        "{:<13} {:>7} {:>6} {:>14} {:>14} {:>14} {:>9} {:>9}  {}\n",
        name,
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
        Some("plain") => "plain synthesis",
        _ => "",
    };
    if optimal {
        return format!(
            "optimal: yes (proven{}{kinds})\n",
            if kinds.is_empty() { "" } else { " " }
        );
    }
    let mut line = cost_line(c, open);
    line.push_str(&margin_claim_line(c));
    line
}

/// The margin's line of a plan not proven optimal: its optimum (proven), or the proven
/// margin bound and the gap; nothing when no bound was proven through the margin.
fn margin_claim_line(c: &crate::certificate::Certificate) -> String {
    // `qe`'s bracket says it already
    let Some(m) = c
        .margin_bound
        .as_deref()
        .filter(|_| c.margin_bracket.is_none())
    else {
        return String::new();
    };
    if c.margin_optimal == Some(true) {
        return format!(
            "margin: optimal, {} (proven: no plan's worst case is higher)\n",
            human_text(m)
        );
    }
    let gap = c.worst_case.as_ref().and_then(|w| {
        let r = crate::certificate::rat_in(&w.leader_robustness)?;
        Some(crate::certificate::rat_in(m)? - r)
    });
    match gap {
        Some(g) => format!(
            "margin: bound {} (proven), gap {}\n",
            human_text(m),
            gap_text(&g)
        ),
        None => format!("margin: bound {} (proven)\n", human_text(m)),
    }
}

/// The cost's part of [`optimality_line`].
fn cost_line(c: &crate::certificate::Certificate, open: &[String]) -> String {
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

/// How the human reports show the plan and its plays (`--plan-format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlanFormat {
    /// The plan beside the play that decides the verdict, one row per step.
    #[default]
    Table,
    /// Every play, exact, as CSV (`play,t,` then inputs and states).
    Csv,
    /// The plan and every play, exact, as JSON.
    Json,
    /// Not shown (the certificate has them).
    None,
}

/// The plan and its plays in the chosen format; empty without a plan.
pub fn plan_block(p: &Problem, c: &crate::certificate::Certificate, format: PlanFormat) -> String {
    let (Some(plan), Some(first)) = (&c.leader_plan, crate::certificate::deciding_play(c)) else {
        return String::new();
    };
    match format {
        PlanFormat::None => String::new(),
        PlanFormat::Table => {
            let mut out = format!(
                "plan and the {} play{}:\n",
                first.play.as_str(),
                play_role(c.verdict)
            );
            out.push_str(&play_table(p, plan, first));
            out.push_str(&deciding_line(p, first));
            let others: Vec<&str> = c
                .plays
                .iter()
                .filter(|q| q.play != first.play)
                .map(|q| q.play.as_str())
                .collect();
            if !others.is_empty() {
                out.push_str(&format!(
                    "  other plays: {} (`stackstl simulate {} CERT --play NAME`, or --plan-format csv)\n",
                    others.join(", "),
                    p.source.path
                ));
            }
            out
        }
        PlanFormat::Csv => plays_csv(p, plan, &c.plays),
        PlanFormat::Json => {
            let v = serde_json::json!({
                "state": p.state,
                "leader_inputs": p.leader_inputs,
                "follower_inputs": p.follower_inputs,
                "plan": plan,
                "plays": c.plays,
            });
            format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
        }
    }
}

/// What the first play is, by verdict.
fn play_role(v: crate::certificate::CertVerdict) -> &'static str {
    use crate::certificate::CertVerdict as V;
    match v {
        V::Cooperative => " (the worst best response)",
        V::Antagonistic => " (no successful response exists: the follower falls back)",
        V::Adversarial => " (the worst admissible sequence)",
        V::Refuted => " (a successful response that breaks the leader spec)",
        _ => "",
    }
}

/// A number as a table cell: exact when it has at most six decimals, else `~` and its
/// rounding to six decimals (the exact value is in the certificate and the CSV).
fn cell(s: &str) -> String {
    let Ok(r) = crate::rational::parse_rational(s) else {
        return s.to_string();
    };
    let d = approx_decimal(&r, 6);
    let exact = crate::rational::parse_rational(&d).is_ok_and(|back| back == r);
    let trimmed = if d.contains('.') {
        d.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        d
    };
    let trimmed = if trimmed == "-0" { "0".into() } else { trimmed };
    if exact {
        trimmed
    } else {
        format!("~{trimmed}")
    }
}

/// The columns of a play's rows: `first`, the leader's inputs, the follower's, the states.
fn play_columns(p: &Problem, first: &[&str]) -> Vec<String> {
    first
        .iter()
        .map(|s| s.to_string())
        .chain(p.leader_inputs.iter().cloned())
        .chain(p.follower_inputs.iter().cloned())
        .chain(p.state.iter().cloned())
        .collect()
}

/// One play beside the plan: `t`, the leader's inputs, the follower's, the states.
fn play_table(p: &Problem, plan: &[Vec<String>], play: &crate::certificate::PlayOut) -> String {
    let header = play_columns(p, &["t"]);
    let rows: Vec<Vec<String>> = (0..play.states.len())
        .map(|t| {
            let inputs = |s: Option<&Vec<String>>, n: usize| -> Vec<String> {
                s.map_or_else(
                    || vec![String::new(); n],
                    |u| u.iter().map(|v| cell(v)).collect(),
                )
            };
            std::iter::once(t.to_string())
                .chain(inputs(plan.get(t), p.leader_inputs.len()))
                .chain(inputs(play.follower.get(t), p.follower_inputs.len()))
                .chain(play.states[t].iter().map(|v| cell(v)))
                .collect()
        })
        .collect();
    let mut out = aligned(&header, &rows);
    if rows.iter().flatten().any(|c| c.starts_with('~')) {
        out.push_str("  (~: rounded to 6 decimals; exact values in the certificate's plays)\n");
    }
    out
}

/// Where the leader's robustness on a play is decided: the chain of sub-formulas and
/// times from the spec at t = 0 down to one atom.
fn deciding_line(p: &Problem, play: &crate::certificate::PlayOut) -> String {
    let Some(states) = crate::certificate::seq_in(&play.states) else {
        return String::new();
    };
    let Ok(chain) = stl::explain::decide(&p.leader.core, &states, 0, &p.state) else {
        return String::new();
    };
    let links: Vec<(&str, usize)> = chain.iter().map(|l| (l.what.as_str(), l.t)).collect();
    let Some((head, path)) = deciding_chain(&links) else {
        return String::new();
    };
    format!(
        "  leader robustness on it: {}{}, {head}\n{path}",
        chain[0].robustness,
        chain[0]
            .robustness
            .finite()
            .map_or(String::new(), |r| format!(" (≈ {})", approx_decimal(r, 6))),
    )
}

/// A deciding chain (`stl::explain::decide`'s links, what and when) in words: "decided by
/// `ATOM` at t = T", and, when there are links between the formula and the atom, the
/// whole chain on a line of its own (else empty).
fn deciding_chain(links: &[(&str, usize)]) -> Option<(String, String)> {
    let (what, t) = links.last()?;
    let path = if links.len() > 2 {
        let steps: Vec<String> = links
            .iter()
            .map(|(w, t)| format!("{w} at t = {t}"))
            .collect();
        format!("    ({})\n", steps.join(" → "))
    } else {
        String::new()
    };
    Some((format!("decided by `{what}` at t = {t}"), path))
}

/// Every play as CSV: `play,t`, the leader's inputs, the follower's, the states, exact.
fn plays_csv(p: &Problem, plan: &[Vec<String>], plays: &[crate::certificate::PlayOut]) -> String {
    let mut out = play_columns(p, &["play", "t"]).join(",");
    out.push('\n');
    for play in plays {
        for (t, x) in play.states.iter().enumerate() {
            let blank = |n: usize| vec![String::new(); n];
            let row: Vec<String> = [play.play.as_str().to_string(), t.to_string()]
                .into_iter()
                .chain(
                    plan.get(t)
                        .cloned()
                        .unwrap_or_else(|| blank(p.leader_inputs.len())),
                )
                .chain(
                    play.follower
                        .get(t)
                        .cloned()
                        .unwrap_or_else(|| blank(p.follower_inputs.len())),
                )
                .chain(x.iter().cloned())
                .collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod plan_tests {
    use super::cell;

    #[test]
    fn cells_are_exact_when_short_and_marked_when_rounded() {
        assert_eq!(cell("1"), "1");
        assert_eq!(cell("-1/2"), "-0.5");
        assert_eq!(cell("47/128"), "~0.367188");
        assert_eq!(cell("1/3"), "~0.333333");
        assert_eq!(cell("-1/3000000000"), "~0");
        assert_eq!(cell("0"), "0");
    }
}

/// Most defeating follower sequences shown (the certificate holds them all).
const EXPLAINED_SHOWN: usize = 3;

/// The explanation, a few lines: the conflict and its size, what dropping each conjunct
/// gives, the least windows, the defeating sequences, the follower's task; or, for a
/// refutation, which conjuncts the counterexample breaks.
pub fn explanation_lines(ex: &crate::certificate::ExplanationOut) -> String {
    let name = |k: usize| {
        ex.conjuncts
            .get(k)
            .cloned()
            .unwrap_or_else(|| format!("#{k}"))
    };
    let mut out = String::new();
    if !ex.under_counterexample.is_empty() {
        let part = |sat: bool| {
            ex.under_counterexample
                .iter()
                .filter(|c| c.satisfied == sat)
                .map(|c| {
                    format!(
                        "{} (robustness {})",
                        name(c.conjunct),
                        human_text(&c.robustness)
                    )
                })
                .collect::<Vec<_>>()
        };
        let (broken, kept) = (part(false), part(true));
        out.push_str("why refuted: on the counterexample's play\n");
        if !broken.is_empty() {
            out.push_str(&format!("  it breaks {}\n", broken.join(", ")));
        }
        if !kept.is_empty() {
            out.push_str(&format!("  it keeps {}\n", kept.join(", ")));
        }
    }
    if let Some(c) = &ex.conflict {
        let m = &c.conflict.conjuncts;
        out.push_str("why no plan:\n");
        if m.is_empty() {
            out.push_str(
                "  no plan even with the leader spec `true`: the leader spec is not the cause\n",
            );
        } else {
            let set = m.iter().map(|&k| name(k)).collect::<Vec<_>>().join(", ");
            let alone = if m.len() == 1 {
                "cannot be guaranteed on its own"
            } else {
                "cannot be guaranteed together"
            };
            let size = match c.size.as_str() {
                "not-shown-minimal" => "not shown minimal",
                s => s,
            };
            out.push_str(&format!(
                "  {{{set}}} {alone} ({size}, of {} conjunct{})\n",
                ex.conjuncts.len(),
                if ex.conjuncts.len() == 1 { "" } else { "s" }
            ));
            let gives = |want: crate::certificate::Answer| {
                c.drops
                    .iter()
                    .filter(|d| crate::certificate::answer_of(&d.certificate) == want)
                    .filter_map(|d| dropped(m, d))
                    .map(name)
                    .collect::<Vec<_>>()
            };
            let plans = gives(crate::certificate::Answer::Plan);
            let open = gives(crate::certificate::Answer::Undecided);
            if !plans.is_empty() {
                out.push_str(&format!(
                    "  dropping {} gives a plan (certified)\n",
                    if plans.len() == 1 && m.len() == 1 {
                        "it".to_string()
                    } else if plans.len() == m.len() {
                        "any one of it".to_string()
                    } else {
                        plans.join(" or ")
                    }
                ));
            }
            if !open.is_empty() {
                out.push_str(&format!("  dropping {}: undecided\n", open.join(" or ")));
            }
        }
        for w in &c.windows {
            let Some(at) = w.conflict.window else {
                continue;
            };
            out.push_str(&format!(
                "  {} needs only [{},{}] of its window{}\n",
                name(at.conjunct),
                at.a,
                at.b,
                if w.tight && at.a == at.b {
                    " (a single step)"
                } else if w.tight {
                    " (minimal: one step shorter at either end gives a plan)"
                } else {
                    " (not shown minimal: a shorter window is undecided)"
                }
            ));
        }
        if c.defeated_by.is_empty() {
            out.push_str(
                "  its proof names no follower sequence (none was needed, or the engine is qe)\n",
            );
        } else {
            let shown: Vec<String> = c
                .defeated_by
                .iter()
                .take(EXPLAINED_SHOWN)
                .enumerate()
                .map(|(i, s)| {
                    let rows: Vec<String> = s
                        .iter()
                        .map(|r| r.iter().map(String::as_str).collect::<Vec<_>>().join(", "))
                        .collect();
                    format!("#{} ({})", i + 1, rows.join("; "))
                })
                .collect();
            let more = c.defeated_by.len().saturating_sub(EXPLAINED_SHOWN);
            out.push_str(&format!(
                "  defeated by follower sequence{} {}{}\n",
                if c.defeated_by.len() == 1 { "" } else { "s" },
                shown.join(", "),
                if more > 0 {
                    format!(" and {more} more (the certificate's `explanation`)")
                } else {
                    String::new()
                }
            ));
        }
    }
    if let Some(t) = &ex.follower_task {
        out.push_str(match t.answer.as_str() {
            "infeasible" => {
                "  the follower's task is infeasible on every leader sequence: a rational follower always plays its fallback\n"
            }
            "feasible" => "  the follower's task can succeed against some leader sequence\n",
            _ => "  whether the follower's task can succeed against some leader sequence: undecided\n",
        });
    }
    out
}

/// The conjunct of the conflict `m` that the drop `d` leaves out.
fn dropped(m: &[usize], d: &crate::certificate::SubOut) -> Option<usize> {
    m.iter().copied().find(|k| !d.conjuncts.contains(k))
}
