//! Certificates (docs/DESIGN.md §6): self-contained JSON documents, serialization types kept
//! apart from the internal ones. Rationals are canonical `"p/q"` strings; the field
//! order is fixed by the struct order, so a snapshot changes only when meaning changes.

use serde::{Deserialize, Serialize};

use crate::cegis::Broke;
use crate::dynamics::Sequence;
use crate::game::{CheckResult, FollowerModel, Kind, Verdict};
use crate::problem::Problem;
use crate::rational::{format_rational, parse_rational, Rat};
pub use crate::stop::EngineName;
pub use crate::synth::{combined_claims, combined_margin, KindBound};

mod explanation;
mod plays;
mod synthesis;
pub use explanation::{
    answer_of, conjuncts_on, follower_succeeds, subsets, Answer, ConflictOut, ConjunctOut,
    ExplanationOut, FollowerTaskOut, SubOut, WindowAt, WindowOut,
};
pub use plays::{deciding_play, plays, recorded, PlayName, PlayOut};
pub use synthesis::{from_run, least_violating_out, lowered, milp_record};

/// A certificate's verdict: the exact checker's ([`Verdict`]), or `no-plan` (proven).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CertVerdict {
    /// A cooperative plan (certified).
    Cooperative,
    /// An antagonistic plan (certified).
    Antagonistic,
    /// A plan against every admissible follower input (certified).
    Adversarial,
    /// The plan fails.
    Refuted,
    /// No plan of the asked kinds exists (proven).
    NoPlan,
    /// No answer (a solver gave up, the time ran out).
    Unknown,
}

impl CertVerdict {
    /// The certificate's spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            CertVerdict::Cooperative => "cooperative",
            CertVerdict::Antagonistic => "antagonistic",
            CertVerdict::Adversarial => "adversarial",
            CertVerdict::Refuted => "refuted",
            CertVerdict::NoPlan => "no-plan",
            CertVerdict::Unknown => "unknown",
        }
    }

    /// The kind of a certified plan's verdict.
    pub fn kind(self) -> Option<Kind> {
        match self {
            CertVerdict::Cooperative => Some(Kind::Cooperative),
            CertVerdict::Antagonistic => Some(Kind::Antagonistic),
            CertVerdict::Adversarial => Some(Kind::Adversarial),
            _ => None,
        }
    }

    /// Whether the verdict certifies a plan (cooperative, antagonistic, adversarial).
    pub fn certifies(self) -> bool {
        self.kind().is_some()
    }
}

impl From<Verdict> for CertVerdict {
    fn from(v: Verdict) -> CertVerdict {
        match v {
            Verdict::Cooperative => CertVerdict::Cooperative,
            Verdict::Antagonistic => CertVerdict::Antagonistic,
            Verdict::Adversarial => CertVerdict::Adversarial,
            Verdict::Refuted => CertVerdict::Refuted,
            Verdict::Unknown => CertVerdict::Unknown,
        }
    }
}

impl From<Kind> for CertVerdict {
    fn from(k: Kind) -> CertVerdict {
        match k {
            Kind::Cooperative => CertVerdict::Cooperative,
            Kind::Antagonistic => CertVerdict::Antagonistic,
            Kind::Adversarial => CertVerdict::Adversarial,
        }
    }
}

impl std::fmt::Display for CertVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The format tag every certificate carries.
pub const FORMAT: &str = "stackstl-certificate/1";

/// A certificate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// Always [`FORMAT`].
    pub format: String,
    /// `cooperative | antagonistic | adversarial | refuted | no-plan | unknown`.
    pub verdict: CertVerdict,
    /// One sentence: why.
    pub reason: String,
    /// Which problem.
    pub problem: ProblemRef,
    /// `cegis | qe | milp | check`.
    pub engine: EngineName,
    /// `rational` (Stackelberg best responses) or `adversarial`.
    pub follower_model: FollowerModel,
    /// The problem's `[follower] fallback_admissibility` the certificate was made under:
    /// `always`, or `when-played` (absent in certificates written before the setting:
    /// `always`).
    #[serde(default)]
    pub fallback_admissibility: crate::problem::FallbackAdmissibility,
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
    /// The plan's plays: each recorded follower sequence with the states it gives.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plays: Vec<PlayOut>,
    /// Counterexamples found during synthesis.
    pub counterexamples: Vec<CounterexampleOut>,
    /// What was shown, and how.
    pub claims: Vec<ClaimOut>,
    /// The solver that answered the UNSAT claims.
    pub solver: SolverOut,
    /// Statistics (timings are redacted in snapshots).
    pub stats: StatsOut,
    /// Synthesis only: the kinds of plan asked for (`auto`, `cooperative`,
    /// `antagonistic`, `adversarial`, or `plain`: `auto` on a problem without a follower,
    /// which runs the cooperative kind only); a `no-plan` verdict is about these.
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
    /// Synthesis only: the proven upper bound on the worst-case leader robustness of
    /// every plan of every kind asked for, when each kind's bound was proven through the
    /// margin (`synth::combined_margin`; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_bound: Option<String>,
    /// Synthesis only, with `margin_bound`: whether the plan's worst-case leader
    /// robustness equals it (the margin optimum, proven; the cost may still lie above
    /// `cost_bound` by the effort).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_optimal: Option<bool>,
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
    /// `synth --least-violating` on a problem with no plan: the plan of greatest
    /// worst-case leader robustness though it is negative, certified (`verify` re-checks
    /// it through the certificate it carries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub least_violating: Option<Box<LeastViolatingOut>>,
    /// Why there is no plan (`synth --explain` on a no-plan verdict), or which of the
    /// leader spec's top-level conjuncts the counterexample breaks (`check`, refuted):
    /// docs/DECISIONS.md "Why there is no plan"; `verify` re-checks every stated fact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explanation: Option<Box<ExplanationOut>>,
}

/// The least-violating plan of a no-plan certificate (docs/DECISIONS.md
/// "Least-violating plans"): the certificate of the problem with the leader's
/// robustness raised by `shift`, and its plan's figures read back by subtracting it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeastViolatingOut {
    /// `c`: every atom of the leader spec raised by it (`ρ + c`).
    pub shift: String,
    /// The raised problem's verdict (`cooperative | antagonistic | adversarial`, or
    /// `no-plan` / `unknown` when even the raised problem has no certified plan).
    pub verdict: CertVerdict,
    /// The plan.
    pub leader_plan: Option<Vec<Vec<String>>>,
    /// Its certified worst case over best responses, in the original problem's terms
    /// (robustness `< 0`: it violates the leader spec).
    pub worst_case: Option<WorstCaseOut>,
    /// The proven lower bound on the cost of every plan of the kinds asked for, the
    /// original's terms.
    pub cost_bound: Option<String>,
    /// Whether the plan is proven optimal (its cost equals `cost_bound`).
    pub optimal: Option<bool>,
    /// The raised problem's certificate (what `verify` re-checks).
    pub certificate: Certificate,
}

/// One kind's proven claim about every plan of that kind, with its proof.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProofOut {
    /// `cooperative | antagonistic | adversarial`.
    pub kind: Kind,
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
    /// A follower sequence affine in the plan that does not meet these rows in `U_F`
    /// (antagonistic): `uF[t][input] = offset[t][input] + Σ gain·uL[t'][input']`.
    Response {
        /// The rows: a path of the follower spec and the admissibility rows.
        rows: Vec<RowOut>,
        /// The constant part.
        offset: Vec<Vec<String>>,
        /// The inputs that move with the plan, with their gains.
        moving: Vec<MovingInputOut>,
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

/// A follower input `uF[t][input]` of a [`FactOut::Response`] and its gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingInputOut {
    /// The time step.
    pub t: usize,
    /// The follower input's index.
    pub input: usize,
    /// Its gain per leader input (the others are zero).
    pub gains: Vec<GainOut>,
}

/// The gain of a moving follower input on the leader input `uL[t][input]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainOut {
    /// The time step.
    pub t: usize,
    /// The leader input's index.
    pub input: usize,
    /// The gain.
    pub gain: String,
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
        Fact::Response(map) => FactOut::Response {
            rows: map.rows.iter().map(row_out).collect(),
            offset: seq_out(&map.offset),
            moving: map
                .gains
                .iter()
                .map(|((t, j), g)| MovingInputOut {
                    t: *t,
                    input: *j,
                    gains: g
                        .iter()
                        .map(|((s, i), k)| GainOut {
                            t: *s,
                            input: *i,
                            gain: format_rational(k),
                        })
                        .collect(),
                })
                .collect(),
        },
        Fact::TangentCut(plan) => FactOut::TangentCut {
            plan: seq_out(plan),
        },
    }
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
    pub kind: Kind,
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
    pub kind: Kind,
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
    pub broke: Option<Broke>,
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
    pub kind: Kind,
    /// The margin asked for, `>=r` or `>r` (null: Boolean satisfaction).
    pub margin: Option<String>,
    /// `sat | unsat | unknown`.
    pub answer: String,
    /// For `sat`: the certified worst-case robustness of the plan.
    pub certified: Option<String>,
    /// With `--portfolio`: the solver whose answer was taken (absent: none decided).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<String>,
    /// With `--portfolio`: every solver's answer, in words.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub portfolio: Option<String>,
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
    pub verdict: CertVerdict,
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
    /// The file's absolute path (symlinks resolved) when the certificate was made, so
    /// that `verify` finds it from any folder (docs/DESIGN.md §6); absent for a problem
    /// not read from a file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub canonical: Option<String>,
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
    /// `initial-sample`, or the kind and what it broke: `cooperative:leader-spec`,
    /// `cooperative:cost-bound`, `antagonistic:follower-must-fail`, ….
    pub broke: Origin,
}

/// Where a recorded follower sequence comes from: an initial sample, or a kind's
/// counterexample and what it broke. Written `initial-sample` or `kind:broke`; a bare
/// `broke` (docs/DESIGN.md §6's spelling, without the kind) is read too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Origin {
    /// A random initial candidate.
    InitialSample,
    /// A counterexample of this kind's run, and what it broke.
    Found(Kind, Broke),
    /// A counterexample and what it broke, its kind not recorded.
    Broke(Broke),
}

impl From<Origin> for String {
    fn from(o: Origin) -> String {
        match o {
            Origin::InitialSample => "initial-sample".into(),
            Origin::Found(k, b) => format!("{}:{}", k.as_str(), b.as_str()),
            Origin::Broke(b) => b.as_str().into(),
        }
    }
}

impl TryFrom<String> for Origin {
    type Error = String;
    fn try_from(s: String) -> Result<Origin, String> {
        if s == "initial-sample" {
            return Ok(Origin::InitialSample);
        }
        let bad = || format!("unknown counterexample origin `{s}`");
        let Some((k, b)) = s.split_once(':') else {
            let broke = serde_json::from_value(serde_json::Value::from(s.as_str()));
            return broke.map(Origin::Broke).map_err(|_| bad());
        };
        let kind = serde_json::from_value(serde_json::Value::from(k)).map_err(|_| bad())?;
        let broke = serde_json::from_value(serde_json::Value::from(b)).map_err(|_| bad())?;
        Ok(Origin::Found(kind, broke))
    }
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
    /// Where and by how much a failed condition fails (which variable, at which t, the
    /// exact amount), or where the leader's robustness on a refuting play is decided.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// The follower sequence the claim is about, when no other field names it (the
    /// follower's closest response when none succeeds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follower: Option<Vec<Vec<String>>>,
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

/// The Z3 version in use, `major.minor.build` ([`crate::z3opt::version`]).
pub fn z3_version() -> String {
    crate::z3opt::version()
}

/// The certificate of a check.
pub fn from_check(
    p: &Problem,
    r: &CheckResult,
    follower: FollowerModel,
    engine: EngineName,
    iterations: usize,
) -> Certificate {
    let mut c = Certificate {
        format: FORMAT.to_string(),
        verdict: r.verdict.into(),
        reason: r.reason.clone(),
        problem: ProblemRef {
            name: p.name.clone(),
            path: p.source.path.clone(),
            sha256: p.source.sha256.clone(),
            canonical: std::fs::canonicalize(&p.source.path)
                .ok()
                .map(|c| c.display().to_string()),
        },
        engine,
        follower_model: follower,
        fallback_admissibility: p.fallback_admissibility,
        leader_plan: Some(seq_out(&r.leader)),
        follower_witness: r.witness.as_ref().map(seq_out),
        fallback: seq_out(&p.fallback),
        counterexample: r.counterexample.as_ref().map(seq_out),
        worst_case: r.worst_case.as_ref().map(worst_out),
        plays: Vec::new(),
        counterexamples: Vec::new(),
        claims: r
            .claims
            .iter()
            .map(|c| ClaimOut {
                claim: c.kind.id().to_string(),
                statement: c.kind.sentence(),
                value: c.value().map(format_rational),
                method: c.method.as_str().to_string(),
                holds: c.holds,
                detail: c.detail.clone(),
                follower: c.follower.as_ref().map(seq_out),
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
        margin_bound: None,
        margin_optimal: None,
        history: Vec::new(),
        margin_bracket: None,
        bisection: Vec::new(),
        alternatives: None,
        milp: None,
        proofs: Vec::new(),
        least_violating: None,
        explanation: None,
    };
    c.plays = plays(p, &c);
    c
}

pub(crate) fn worst_out(w: &crate::game::WorstCase) -> WorstCaseOut {
    WorstCaseOut {
        cost: format_rational(&w.cost),
        leader_robustness: format_rational(&w.leader_robustness),
        effort: format_rational(&w.effort),
        attained: w.attained,
        response: w.response.as_ref().map(seq_out),
        upper: w.upper.as_ref().map(format_rational),
    }
}

impl Certificate {
    /// The kind of the returned plan, when one is certified.
    pub fn solution_kind(&self) -> Option<Kind> {
        self.verdict.kind().filter(|_| self.certified == Some(true))
    }

    /// Pretty JSON with a trailing newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod origin_tests {
    use super::*;

    /// Every spelling a certificate's `broke` takes reads back to what writes it again;
    /// anything else is a load error.
    #[test]
    fn origins_round_trip_and_unknown_ones_are_refused() {
        for text in [
            "initial-sample",
            "cooperative:leader-spec",
            "cooperative:cost-bound",
            "antagonistic:follower-must-fail",
            "adversarial:leader-spec",
            "leader-spec",
        ] {
            let o: Origin = serde_json::from_value(serde_json::Value::from(text)).unwrap();
            assert_eq!(String::from(o), text);
        }
        assert_eq!(
            Origin::try_from("antagonistic:follower-must-fail".to_string()),
            Ok(Origin::Found(Kind::Antagonistic, Broke::FollowerMustFail))
        );
        for bad in [
            "",
            "cooperative",
            "cooperative:",
            "x:leader-spec",
            "leader-spec:cooperative",
        ] {
            assert!(Origin::try_from(bad.to_string()).is_err(), "{bad}");
        }
    }
}
