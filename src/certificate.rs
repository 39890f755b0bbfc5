//! Certificates (docs/DESIGN.md §6): self-contained JSON documents, serialization types kept
//! apart from the internal ones. Rationals are canonical `"p/q"` strings; the field
//! order is fixed by the struct order, so a snapshot changes only when meaning changes.

use num_traits::Signed;
use serde::{Deserialize, Serialize};

use crate::cegis::{Kind, Outcome, Stop};
use crate::dynamics::Sequence;
use crate::game::Verdict;
use crate::game::{CheckResult, FollowerModel};
use crate::problem::Problem;
use crate::qe::{QeOutcome, QeStop};
use crate::rational::{format_rational, parse_rational, Rat};

/// The format tag every certificate carries.
pub const FORMAT: &str = "stackstl-certificate/1";

/// A certificate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// Always [`FORMAT`].
    pub format: String,
    /// `cooperative | antagonistic | adversarial | refuted | no-plan | unknown`.
    pub verdict: String,
    /// One sentence: why.
    pub reason: String,
    /// Which problem.
    pub problem: ProblemRef,
    /// `cegis | qe | milp | check`.
    pub engine: String,
    /// `rational` (Stackelberg best responses) or `adversarial`.
    pub follower_model: String,
    /// `uL[0..N]`.
    pub leader_plan: Option<Vec<Vec<String>>>,
    /// A successful follower response (cooperative verdicts), else null.
    pub follower_witness: Option<Vec<Vec<String>>>,
    /// The follower's fallback play.
    pub fallback: Vec<Vec<String>>,
    /// The refuting follower sequence (refuted verdicts), else null.
    pub counterexample: Option<Vec<Vec<String>>>,
    /// The certified worst case over best responses (null where there is no plan).
    pub worst_case: Option<WorstCaseOut>,
    /// Counterexamples found during synthesis.
    pub counterexamples: Vec<CounterexampleOut>,
    /// What was shown, and how.
    pub claims: Vec<ClaimOut>,
    /// The solver that answered the UNSAT claims.
    pub solver: SolverOut,
    /// Statistics (timings are redacted in snapshots).
    pub stats: StatsOut,
    /// Synthesis only: the kinds of plan asked for (`auto`, `cooperative`,
    /// `antagonistic`, `adversarial`); a `no-plan` verdict is about these.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solution: Option<String>,
    /// Synthesis only: whether the plan is certified (false: the best plan so far of an
    /// interrupted run, *uncertified*).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified: Option<bool>,
    /// Synthesis only: whether the plan is proven optimal over every kind asked for
    /// (`solution`): its cost equals `cost_bound`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimal: Option<bool>,
    /// Synthesis only: the proven lower bound on the cost of every plan of every kind
    /// asked for (the least of the kinds' bounds; absent unless every kind is decided:
    /// its bound proven, or "no plan" proven). Each kind's proof is in `proofs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_bound: Option<String>,
    /// Synthesis only: the CEGIS history.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub history: Vec<IterationOut>,
    /// `qe` engine: the worst-case margin bracket `[lo, hi)`: `lo` is achieved by the
    /// certified plan, no plan reaches `hi` (proven; absent when not proven).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_bracket: Option<Bracket>,
    /// `qe` engine: every quantified query (kind, margin, answer, certified value).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bisection: Vec<BisectionOut>,
    /// `--solution auto`: each kind's own result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alternatives: Option<Alternatives>,
    /// `milp` engine: its settings, what HiGHS claimed, and the exact cross-check.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub milp: Option<MilpOut>,
    /// Synthesis only: each kind's proven bound or "no plan", with what proves it
    /// (`verify` re-derives each one).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub proofs: Vec<ProofOut>,
}

/// One kind's proven claim about every plan of that kind, with its proof.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProofOut {
    /// `cooperative | antagonistic | adversarial`.
    pub kind: String,
    /// `cost-at-least` (every plan of the kind costs at least `bound`: UNSAT of the
    /// relaxation of `facts` with a lower cost), `no-plan` (the relaxation of `facts`
    /// is infeasible), `margin-at-most-quantified` (`qe`: no plan of the kind has a
    /// worst-case margin `margin`; so every plan costs at least `bound`) or
    /// `no-plan-quantified` (`qe`: the exists-forall formula is unsatisfiable).
    pub claim: String,
    /// The cost bound, for the `cost-at-least` and `margin-at-most-quantified` claims.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<String>,
    /// `margin-at-most-quantified`: the margin no plan reaches, `>=m` or `>m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<String>,
    /// The relaxation's facts (CEGIS and MILP engines), in the order added.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub facts: Vec<FactOut>,
}

/// One fact of a relaxation ([`crate::relax::Fact`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "fact", rename_all = "kebab-case")]
pub enum FactOut {
    /// A fixed follower sequence.
    Candidate {
        /// The sequence.
        follower: Vec<Vec<String>>,
    },
    /// A follower sequence that moves with the plan.
    Moving {
        /// The counterexample it started from.
        base: Vec<Vec<String>>,
        /// The rows kept tight, with their values at the plan they were found for.
        rows: Vec<MovingRowOut>,
        /// The moving inputs, with their coefficient per row.
        pivots: Vec<PivotOut>,
    },
    /// The KKT-defined minimizer of a leader atom over a follower path.
    Kkt {
        /// The path's rows (non-strict).
        rows: Vec<RowOut>,
        /// The leader atom minimized.
        objective: RowOut,
    },
    /// No follower sequence in `U_F` meets these rows (antagonistic).
    EmptyPath {
        /// The rows: a path of the follower spec and the admissibility rows.
        rows: Vec<RowOut>,
    },
    /// The `l2sq` effort's tangent cuts at a plan.
    TangentCut {
        /// The plan.
        plan: Vec<Vec<String>>,
    },
}

/// `μ(x[t]) ≥ 0` (`> 0` when strict), `μ = coefs·x + constant`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RowOut {
    /// The time step.
    pub t: usize,
    /// One coefficient per state, in the problem's order.
    pub coefs: Vec<String>,
    /// The constant.
    pub constant: String,
    /// Strict comparison.
    pub strict: bool,
}

/// A row kept tight by a moving follower sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingRowOut {
    /// The row.
    pub row: RowOut,
    /// Its value at the plan it was found for.
    pub nominal: String,
}

/// A moving follower input `uF[t][input]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PivotOut {
    /// The time step.
    pub t: usize,
    /// The follower input's index.
    pub input: usize,
    /// Its coefficient per row.
    pub coefs: Vec<String>,
}

/// A relaxation row for the certificate.
pub fn row_out(r: &crate::relax::Row) -> RowOut {
    RowOut {
        t: r.t,
        coefs: r.mu.coefs.iter().map(format_rational).collect(),
        constant: format_rational(&r.mu.constant),
        strict: r.strict,
    }
}

/// A relaxation fact for the certificate.
pub fn fact_out(f: &crate::relax::Fact) -> FactOut {
    use crate::relax::Fact;
    match f {
        Fact::Candidate(c) => FactOut::Candidate {
            follower: seq_out(c),
        },
        Fact::Moving { base, rows, pivots } => FactOut::Moving {
            base: seq_out(base),
            rows: rows
                .iter()
                .map(|(r, n)| MovingRowOut {
                    row: row_out(r),
                    nominal: format_rational(n),
                })
                .collect(),
            pivots: pivots
                .iter()
                .map(|((t, j), cs)| PivotOut {
                    t: *t,
                    input: *j,
                    coefs: cs.iter().map(format_rational).collect(),
                })
                .collect(),
        },
        Fact::Kkt { rows, objective } => FactOut::Kkt {
            rows: rows.iter().map(row_out).collect(),
            objective: row_out(objective),
        },
        Fact::EmptyPath(rows) => FactOut::EmptyPath {
            rows: rows.iter().map(row_out).collect(),
        },
        Fact::TangentCut(plan) => FactOut::TangentCut {
            plan: seq_out(plan),
        },
    }
}

/// What one kind's run proved about the cost of its plans.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum KindBound {
    /// No plan of the kind exists (proven).
    NoPlan,
    /// Every plan of the kind costs at least this (proven).
    AtLeast(Rat),
    /// Nothing proven: the kind is open.
    Open,
}

/// The claims over every kind asked for: the cost bound (the least of the kinds' bounds,
/// when every kind is decided and some has a plan) and whether the returned plan's cost
/// meets it. A kind left open leaves both unproven, whatever the others proved.
pub fn combined_claims(bounds: &[KindBound], chosen_cost: Option<&Rat>) -> (Option<Rat>, bool) {
    if bounds.contains(&KindBound::Open) {
        return (None, false);
    }
    let least = bounds
        .iter()
        .filter_map(|b| match b {
            KindBound::AtLeast(r) => Some(r),
            _ => None,
        })
        .min()
        .cloned();
    let optimal = matches!((&least, chosen_cost), (Some(b), Some(c)) if b == c);
    (least, optimal)
}

/// The MILP engine's record (docs/DESIGN.md §3: its answers are candidates the exact checker
/// judges). Not part of the verdict: `verify` re-derives the verdict from the claims.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MilpOut {
    /// `per-row` (derived from the bounds) or the global value given.
    pub big_m: String,
    /// The strictness gap ε.
    pub epsilon: String,
    /// HiGHS' primal and MIP feasibility tolerance.
    pub feasibility_tolerance: String,
    /// HiGHS' relative MIP gap.
    pub mip_rel_gap: String,
    /// Whether refuted plans were repaired (`--repair`).
    pub repair: bool,
    /// MILPs solved (synthesis and verification steps).
    pub solves: usize,
    /// The largest number of binaries in one MILP.
    pub max_binaries: usize,
    /// The objective HiGHS reported for the returned plan's synthesis step (its claimed
    /// cost), as printed by the float formatter.
    pub claimed_cost: Option<String>,
    /// The exact checker's verdict on the returned plan.
    pub exact_verdict: String,
    /// Every disagreement between HiGHS and the exact checks.
    pub disagreements: Vec<DisagreementOut>,
}

/// One disagreement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisagreementOut {
    /// The kind being synthesized.
    pub kind: String,
    /// The iteration.
    pub iteration: usize,
    /// What disagreed.
    pub what: String,
}

/// One CEGIS iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IterationOut {
    /// The kind being synthesized.
    pub kind: String,
    /// 1-based.
    pub iteration: usize,
    /// Candidate follower sequences in the synthesis step.
    pub candidates: usize,
    /// The synthesis margin.
    pub margin: Option<String>,
    /// The synthesis objective: a lower bound on the cost of this kind's plans.
    pub bound: Option<String>,
    /// The certified worst-case cost of the iteration's plan, if certified.
    pub certified: Option<String>,
    /// What the counterexample broke, if one was found.
    pub broke: Option<String>,
    /// The certified worst-case cost of the robust step's plan, when it ran in this
    /// iteration and its plan was certified.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<String>,
}

/// A margin bracket.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bracket {
    /// Achieved by the certified plan.
    pub lo: String,
    /// Proven unreachable (absent when not proven).
    pub hi: Option<String>,
}

/// One quantified query of the `qe` engine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BisectionOut {
    /// The kind.
    pub kind: String,
    /// The margin asked for, `>=r` or `>r` (null: Boolean satisfaction).
    pub margin: Option<String>,
    /// `sat | unsat | unknown`.
    pub answer: String,
    /// For `sat`: the certified worst-case robustness of the plan.
    pub certified: Option<String>,
}

/// Both kinds' results under `--solution auto`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alternatives {
    /// The cooperative run.
    pub cooperative: Alternative,
    /// The antagonistic run.
    pub antagonistic: Alternative,
}

/// One kind's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alternative {
    /// `cooperative | antagonistic | no-plan | unknown`.
    pub verdict: String,
    /// Its certified worst case (cost, robustness), if any.
    pub worst_case: Option<WorstCaseOut>,
    /// Whether proven optimal within its kind.
    pub optimal: bool,
    /// The kind's proven cost bound, if any (absent: no plan proven, or the kind is open).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_bound: Option<String>,
    /// Iterations run.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: String,
}

/// The problem a certificate is about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemRef {
    /// The problem's name.
    pub name: String,
    /// The file as given when the certificate was made.
    pub path: String,
    /// SHA-256 of the file.
    pub sha256: String,
}

/// The worst case over best responses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorstCaseOut {
    /// Worst-case (supremum) cost `w_e·effort − w_r·robustness`.
    pub cost: String,
    /// Worst-case (infimum) leader robustness.
    pub leader_robustness: String,
    /// The leader's effort.
    pub effort: String,
    /// Whether a best response attains it; false: an infimum (strict atoms).
    pub attained: bool,
    /// A best response attaining it (or within `upper` of an unattained infimum).
    pub response: Option<Vec<Vec<String>>>,
    /// For an unattained infimum: the robustness of `response`.
    pub upper: Option<String>,
}

/// A counterexample found by synthesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CounterexampleOut {
    /// The iteration that found it.
    pub iteration: usize,
    /// The follower sequence.
    pub follower: Vec<Vec<String>>,
    /// `leader-spec | cost-bound | follower-must-fail`.
    pub broke: String,
}

/// One claim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimOut {
    /// Stable identifier of the claim kind.
    pub claim: String,
    /// The sentence.
    pub statement: String,
    /// The value the claim is about, if any.
    pub value: Option<String>,
    /// `exact-replay | z3-unsat`.
    pub method: String,
    /// Whether it holds.
    pub holds: bool,
    /// Second solvers that confirmed this UNSAT claim (e.g. `cvc5 1.0.3`).
    #[serde(default)]
    pub confirmed_by: Vec<String>,
}

/// Solver name and version.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverOut {
    /// `z3`.
    pub name: String,
    /// e.g. `5.4.1`.
    pub version: String,
}

/// Statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatsOut {
    /// Synthesis iterations (0 for `check`).
    pub iterations: usize,
    /// Solver queries.
    pub queries: usize,
    /// Wall time in milliseconds.
    pub elapsed_ms: u64,
    /// Synthesis: wall time until the first certified plan, in milliseconds (kinds run
    /// one after the other; an anytime measure, the returned plan may come later).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_certified_ms: Option<u64>,
}

/// A sequence as strings.
pub fn seq_out(s: &Sequence) -> Vec<Vec<String>> {
    s.iter()
        .map(|u| u.iter().map(format_rational).collect())
        .collect()
}

/// A sequence from strings; `None` if any entry is not an exact number.
pub fn seq_in(s: &[Vec<String>]) -> Option<Sequence> {
    s.iter()
        .map(|u| u.iter().map(|x| parse_rational(x).ok()).collect())
        .collect()
}

/// Reads one rational field.
pub fn rat_in(s: &str) -> Option<Rat> {
    parse_rational(s).ok()
}

/// The Z3 version in use, `major.minor.build`.
pub fn z3_version() -> String {
    // `Z3 5.4.1.0` → `5.4.1`
    let full = z3::full_version();
    let digits = full.trim_start_matches(|c: char| !c.is_ascii_digit());
    digits
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .next()
        .unwrap_or(digits)
        .splitn(4, '.')
        .take(3)
        .collect::<Vec<_>>()
        .join(".")
}

/// The certificate of a check.
pub fn from_check(
    p: &Problem,
    r: &CheckResult,
    follower: FollowerModel,
    engine: &str,
    iterations: usize,
) -> Certificate {
    Certificate {
        format: FORMAT.to_string(),
        verdict: r.verdict.as_str().to_string(),
        reason: r.reason.clone(),
        problem: ProblemRef {
            name: p.name.clone(),
            path: p.source.path.clone(),
            sha256: p.source.sha256.clone(),
        },
        engine: engine.to_string(),
        follower_model: match follower {
            FollowerModel::Rational => "rational",
            FollowerModel::Adversarial => "adversarial",
        }
        .to_string(),
        leader_plan: Some(seq_out(&r.leader)),
        follower_witness: r.witness.as_ref().map(seq_out),
        fallback: seq_out(&p.fallback),
        counterexample: r.counterexample.as_ref().map(seq_out),
        worst_case: r.worst_case.as_ref().map(worst_out),
        counterexamples: Vec::new(),
        claims: r
            .claims
            .iter()
            .map(|c| ClaimOut {
                claim: c.kind.id().to_string(),
                statement: c.kind.sentence(),
                value: c.kind.value().map(format_rational),
                method: c.method.as_str().to_string(),
                holds: c.holds,
                confirmed_by: Vec::new(),
            })
            .collect(),
        solver: SolverOut {
            name: "z3".to_string(),
            version: z3_version(),
        },
        stats: StatsOut {
            iterations,
            queries: r.queries,
            elapsed_ms: r.elapsed.as_millis() as u64,
            first_certified_ms: None,
        },
        solution: None,
        certified: None,
        optimal: None,
        cost_bound: None,
        history: Vec::new(),
        margin_bracket: None,
        bisection: Vec::new(),
        alternatives: None,
        milp: None,
        proofs: Vec::new(),
    }
}

/// The `milp` record of a synthesis certificate: `runs` pairs each kind's outcome with
/// the MILPs it solved.
pub fn milp_record(
    cert: &Certificate,
    opts: &crate::milp::MilpOptions,
    repair: bool,
    runs: &[(&Outcome, &[crate::milp::Solve])],
) -> MilpOut {
    let chosen = cert.solution_kind();
    let claimed = runs
        .iter()
        .find(|(o, _)| Some(o.kind.as_str()) == chosen.as_deref())
        .and_then(|(o, solves)| {
            // the synthesis step of the iteration whose plan is returned
            let index = o.best_iteration?;
            let synth: Vec<&crate::milp::Solve> =
                solves.iter().filter(|s| s.step == "synthesis").collect();
            synth.get(index - 1).and_then(|s| s.objective)
        });
    MilpOut {
        big_m: opts
            .big_m
            .as_ref()
            .map_or("per-row".to_string(), format_rational),
        epsilon: format_rational(&opts.epsilon),
        feasibility_tolerance: format!("{:e}", opts.feasibility_tolerance),
        mip_rel_gap: format!("{:e}", opts.mip_rel_gap),
        repair,
        solves: runs.iter().map(|(_, s)| s.len()).sum(),
        max_binaries: runs
            .iter()
            .flat_map(|(_, s)| s.iter().map(|x| x.binaries))
            .max()
            .unwrap_or(0),
        claimed_cost: claimed.map(|c| format!("{c}")),
        exact_verdict: match cert.certified {
            Some(true) => format!("certified {}", cert.verdict),
            _ => cert.verdict.clone(),
        },
        disagreements: runs
            .iter()
            .flat_map(|(o, _)| {
                o.disagreements.iter().map(|(i, w)| DisagreementOut {
                    kind: o.kind.as_str().to_string(),
                    iteration: *i,
                    what: w.clone(),
                })
            })
            .collect(),
    }
}

/// The certificate of a `qe` run over one or two kinds (`auto`: the cheaper certified).
pub fn from_qe(p: &Problem, all: &[&QeOutcome], auto: bool, elapsed_ms: u64) -> Certificate {
    let follower = if all.iter().any(|o| o.kind == Kind::Adversarial) {
        FollowerModel::Adversarial
    } else {
        FollowerModel::Rational
    };
    let cost = |o: &QeOutcome| {
        o.best
            .as_ref()
            .and_then(|r| r.worst_case.as_ref())
            .map(|w| w.cost.clone())
    };
    let chosen = all
        .iter()
        .filter(|o| o.best.is_some())
        .min_by(|a, b| cost(a).cmp(&cost(b)))
        .copied();
    let queries: usize = all.iter().map(|o| o.queries.len()).sum();
    let mut cert = match chosen {
        Some(o) => {
            let r = o.best.as_ref().expect("chosen outcomes have a plan");
            let mut c = from_check(p, r, follower, "qe", queries);
            c.certified = Some(true);
            // The engine optimizes the margin; its cost bound `−w_r·m` meets a plan's
            // cost only when effort does not count.
            let bounds: Vec<KindBound> = all.iter().map(|o| qe_bound(p, o).0).collect();
            let cost = r.worst_case.as_ref().map(|w| w.cost.clone());
            let (bound, optimal) = combined_claims(&bounds, cost.as_ref());
            c.optimal = Some(optimal);
            c.cost_bound = bound.as_ref().map(format_rational);
            c.margin_bracket = o.lo.as_ref().map(|lo| Bracket {
                lo: format_rational(lo),
                hi: o.hi.as_ref().map(format_rational),
            });
            c
        }
        None => {
            let proven = all.iter().all(|o| o.stop == QeStop::NoPlan);
            let kinds: Vec<&str> = all.iter().map(|o| o.kind.as_str()).collect();
            let mut c = from_check(
                p,
                &CheckResult {
                    verdict: Verdict::Unknown,
                    reason: String::new(),
                    leader: Vec::new(),
                    witness: None,
                    counterexample: None,
                    worst_case: None,
                    claims: Vec::new(),
                    stop: None,
                    queries,
                    elapsed: std::time::Duration::ZERO,
                },
                follower,
                "qe",
                queries,
            );
            c.leader_plan = None;
            c.certified = Some(false);
            if proven {
                c.verdict = "no-plan".into();
                c.reason = format!(
                    "no {} plan exists: the exists-forall formula is unsatisfiable",
                    kinds.join(" or ")
                );
                c.claims = all
                    .iter()
                    .map(|o| {
                        // qe::cross_check: every route's answer; confirmed only by cvc5
                        let (routes, confirmed_by) = o.cross_check.as_ref().map_or_else(
                            || ("not cross-checked".to_string(), Vec::new()),
                            |cc| (cc.summary(), cc.confirmed_by()),
                        );
                        ClaimOut {
                            claim: format!("no-{}-plan-quantified", o.kind.as_str()),
                            statement: format!(
                                "no {} plan exists: the exists-forall formula (without margin) is unsatisfiable ({routes}){}",
                                o.kind.as_str(),
                                if confirmed_by.is_empty() {
                                    "; UNCONFIRMED: no second solver answered unsat"
                                } else {
                                    ""
                                }
                            ),
                            value: None,
                            method: "z3-unsat".into(),
                            holds: true,
                            confirmed_by,
                        }
                    })
                    .collect();
            } else {
                c.verdict = "unknown".into();
                c.reason = format!(
                    "no plan was certified ({})",
                    all.iter()
                        .map(|o| format!("{}: {:?}", o.kind.as_str(), o.stop))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            c
        }
    };
    cert.solution = Some(if auto {
        "auto".into()
    } else {
        all.iter()
            .map(|o| o.kind.as_str())
            .collect::<Vec<_>>()
            .join(",")
    });
    cert.proofs = all
        .iter()
        .filter_map(|o| {
            let (b, query) = qe_bound(p, o);
            let (claim, bound) = match b {
                KindBound::NoPlan => ("no-plan-quantified", None),
                KindBound::AtLeast(b) => ("margin-at-most-quantified", Some(format_rational(&b))),
                KindBound::Open => return None,
            };
            Some(ProofOut {
                kind: o.kind.as_str().into(),
                claim: claim.into(),
                bound,
                margin: query.map(|(m, strict)| {
                    format!("{}{}", if strict { ">" } else { ">=" }, format_rational(&m))
                }),
                facts: Vec::new(),
            })
        })
        .collect();
    cert.bisection = all
        .iter()
        .flat_map(|o| {
            o.queries.iter().map(|q| BisectionOut {
                kind: o.kind.as_str().into(),
                margin: q.margin.as_ref().map(|m| {
                    format!(
                        "{}{}",
                        if q.strict { ">" } else { ">=" },
                        format_rational(m)
                    )
                }),
                answer: q.answer.clone(),
                certified: q.certified.as_ref().map(format_rational),
            })
        })
        .collect();
    cert.stats.elapsed_ms = elapsed_ms;
    cert
}

fn worst_out(w: &crate::game::WorstCase) -> WorstCaseOut {
    WorstCaseOut {
        cost: format_rational(&w.cost),
        leader_robustness: format_rational(&w.leader_robustness),
        effort: format_rational(&w.effort),
        attained: w.attained,
        response: w.response.as_ref().map(seq_out),
        upper: w.upper.as_ref().map(format_rational),
    }
}

/// What a CEGIS or MILP run proved about its kind.
fn kind_bound(o: &Outcome) -> KindBound {
    match (&o.stop, &o.proven_bound) {
        (Stop::NoPlan, _) => KindBound::NoPlan,
        (_, Some(b)) => KindBound::AtLeast(b.clone()),
        _ => KindBound::Open,
    }
}

/// What a `qe` run proved about its kind: "no plan", or the cost bound of its last
/// unsat margin query (no plan reaches the margin `m`, so with effort ≥ 0 every plan
/// costs at least `−w_r·m`), with that query.
fn qe_bound(p: &Problem, o: &QeOutcome) -> (KindBound, Option<(Rat, bool)>) {
    if o.stop == QeStop::NoPlan {
        return (KindBound::NoPlan, None);
    }
    let last = o
        .queries
        .iter()
        .rev()
        .find(|q| q.answer == "unsat" && q.margin.is_some());
    match last {
        Some(q)
            if p.cost.robustness_weight.is_positive() && !p.cost.effort_weight.is_negative() =>
        {
            let m = q.margin.clone().expect("a margin query");
            (
                KindBound::AtLeast(-(&p.cost.robustness_weight * &m)),
                Some((m, q.strict)),
            )
        }
        _ => (KindBound::Open, None),
    }
}

fn stop_text(s: &Stop) -> String {
    match s {
        Stop::Optimal => "optimal".into(),
        Stop::NoPlan => "no-plan".into(),
        Stop::Gap => "gap".into(),
        Stop::IterationLimit => "iteration-limit".into(),
        Stop::Stalled(k) => format!("stalled: no better cost or bound in {k} iteration(s)"),
        Stop::Timeout => "timeout".into(),
        Stop::Interrupted => "interrupted".into(),
        Stop::SolverUnknown(w) => format!("solver-unknown: {w}"),
        Stop::Refuted(w) => format!("refuted-by-exact-check: {w}"),
        Stop::Disputed(w) => format!("infeasibility-disputed: {w}"),
    }
}

fn alternative(o: &Outcome) -> Alternative {
    Alternative {
        verdict: match (&o.best, &o.stop) {
            (Some(_), _) => o.kind.as_str().to_string(),
            (None, Stop::NoPlan) => "no-plan".into(),
            (None, _) => "unknown".into(),
        },
        worst_case: o
            .best
            .as_ref()
            .and_then(|b| b.worst_case.as_ref())
            .map(worst_out),
        optimal: o.optimal(),
        cost_bound: o.proven_bound.as_ref().map(format_rational),
        iterations: o.history.len(),
        stop: stop_text(&o.stop),
    }
}

fn history(outcomes: &[&Outcome]) -> Vec<IterationOut> {
    outcomes
        .iter()
        .flat_map(|o| {
            o.history.iter().map(|it| IterationOut {
                kind: o.kind.as_str().to_string(),
                iteration: it.index,
                candidates: it.candidates,
                margin: it.margin.as_ref().map(format_rational),
                bound: it.bound.as_ref().map(format_rational),
                certified: it.certified.as_ref().map(format_rational),
                broke: it
                    .counterexample
                    .as_ref()
                    .map(|(_, b)| b.as_str().to_string()),
                robust: it.robust.as_ref().map(format_rational),
            })
        })
        .collect()
}

/// The certificate of a synthesis run: `chosen` is the outcome whose plan is returned
/// (the cheaper certified one under `auto`); `all` are every kind's outcomes (in order).
pub fn from_synthesis(
    p: &Problem,
    all: &[&Outcome],
    samples: &[Sequence],
    auto: bool,
    elapsed_ms: u64,
) -> Certificate {
    let certified: Vec<&&Outcome> = all.iter().filter(|o| o.best.is_some()).collect();
    let chosen = certified
        .iter()
        .min_by(|a, b| {
            let cost = |o: &Outcome| {
                o.best
                    .as_ref()
                    .and_then(|r| r.worst_case.as_ref())
                    .map(|w| w.cost.clone())
            };
            cost(a).cmp(&cost(b))
        })
        .copied()
        .copied();
    let follower = if all.iter().any(|o| o.kind == Kind::Adversarial) {
        FollowerModel::Adversarial
    } else {
        FollowerModel::Rational
    };
    let iterations: usize = all.iter().map(|o| o.history.len()).sum();
    let mut counterexamples: Vec<CounterexampleOut> = samples
        .iter()
        .map(|s| CounterexampleOut {
            iteration: 0,
            follower: seq_out(s),
            broke: "initial-sample".into(),
        })
        .collect();
    for o in all {
        for (i, c, b) in &o.counterexamples {
            counterexamples.push(CounterexampleOut {
                iteration: *i,
                follower: seq_out(c),
                broke: format!("{}:{}", o.kind.as_str(), b.as_str()),
            });
        }
    }
    let mut cert = match chosen {
        Some(o) => {
            let r = o
                .best
                .as_ref()
                .expect("chosen outcomes have a certified plan");
            let mut c = from_check(p, r, follower, "cegis", iterations);
            c.certified = Some(true);
            let bounds: Vec<KindBound> = all.iter().map(|o| kind_bound(o)).collect();
            let cost = r.worst_case.as_ref().map(|w| w.cost.clone());
            let (bound, optimal) = combined_claims(&bounds, cost.as_ref());
            c.optimal = Some(optimal);
            c.cost_bound = bound.as_ref().map(format_rational);
            c
        }
        None => {
            let proven_none = all.iter().all(|o| o.stop == Stop::NoPlan);
            let last = all.iter().rev().find_map(|o| o.last_plan.clone());
            let kinds: Vec<&str> = all.iter().map(|o| o.kind.as_str()).collect();
            Certificate {
                format: FORMAT.to_string(),
                verdict: if proven_none { "no-plan" } else { "unknown" }.to_string(),
                reason: if proven_none {
                    format!(
                        "no {} plan exists: each synthesis relaxation is infeasible",
                        kinds.join(" or ")
                    )
                } else {
                    format!(
                        "no plan was certified ({}); the last plan synthesized is uncertified",
                        all.iter()
                            .map(|o| format!("{}: {}", o.kind.as_str(), stop_text(&o.stop)))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                },
                problem: ProblemRef {
                    name: p.name.clone(),
                    path: p.source.path.clone(),
                    sha256: p.source.sha256.clone(),
                },
                engine: String::new(),
                follower_model: if follower == FollowerModel::Adversarial {
                    "adversarial"
                } else {
                    "rational"
                }
                .into(),
                leader_plan: if proven_none {
                    None
                } else {
                    last.as_ref().map(seq_out)
                },
                follower_witness: None,
                fallback: seq_out(&p.fallback),
                counterexample: None,
                worst_case: None,
                counterexamples: Vec::new(),
                claims: if proven_none {
                    all.iter()
                        .map(|o| ClaimOut {
                            claim: format!("no-{}-plan", o.kind.as_str()),
                            statement: format!(
                                "no {} plan exists: the synthesis relaxation over the recorded candidate follower sequences is infeasible",
                                o.kind.as_str()
                            ),
                            value: None,
                            method: "z3-unsat".into(),
                            holds: true,
                            confirmed_by: Vec::new(),
                        })
                        .collect()
                } else {
                    Vec::new()
                },
                solver: SolverOut {
                    name: "z3".into(),
                    version: z3_version(),
                },
                stats: StatsOut {
                    iterations,
                    queries: 0,
                    elapsed_ms,
                    first_certified_ms: None,
                },
                solution: None,
                certified: Some(false),
                optimal: None,
                cost_bound: None,
                history: Vec::new(),
                margin_bracket: None,
                bisection: Vec::new(),
                alternatives: None,
                milp: None,
                proofs: Vec::new(),
            }
        }
    };
    cert.engine = all.first().map_or("cegis", |o| o.engine).into();
    cert.solution = Some(if auto {
        "auto".to_string()
    } else {
        all.iter()
            .map(|o| o.kind.as_str())
            .collect::<Vec<_>>()
            .join(",")
    });
    cert.counterexamples = counterexamples;
    cert.history = history(all);
    cert.proofs = all
        .iter()
        .filter_map(|o| {
            let (claim, bound) = match kind_bound(o) {
                KindBound::NoPlan => ("no-plan", None),
                KindBound::AtLeast(b) => ("cost-at-least", Some(format_rational(&b))),
                KindBound::Open => return None,
            };
            Some(ProofOut {
                kind: o.kind.as_str().into(),
                claim: claim.into(),
                bound,
                margin: None,
                facts: o.facts.iter().map(fact_out).collect(),
            })
        })
        .collect();
    cert.stats.iterations = iterations;
    cert.stats.elapsed_ms = elapsed_ms;
    // the kinds ran in this order, each from the end of the one before
    let mut offset = std::time::Duration::ZERO;
    let mut first: Option<std::time::Duration> = None;
    for o in all {
        if let Some(f) = o.first_certified {
            first = Some(first.map_or(offset + f, |b| b.min(offset + f)));
        }
        offset += o.elapsed;
    }
    cert.stats.first_certified_ms = first.map(|d| d.as_millis() as u64);
    if auto && all.len() == 2 {
        cert.alternatives = Some(Alternatives {
            cooperative: alternative(all[0]),
            antagonistic: alternative(all[1]),
        });
    }
    cert
}

impl Certificate {
    /// The kind of the returned plan, when one is certified.
    pub fn solution_kind(&self) -> Option<String> {
        (self.certified == Some(true)).then(|| self.verdict.clone())
    }

    /// Pretty JSON with a trailing newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        s.push('\n');
        s
    }
}
