//! The Stackelberg semantics (docs/DESIGN.md §1–2) decided exactly for one leader plan: the
//! exact checker behind `stackstl check`, and the verification step of every engine.
//!
//! Order of the questions (each answer backed by exact replay or a Z3 UNSAT):
//! 1. the plan lies in `U_L`, and the fallback play is admissible (exact replay);
//! 2. does a successful follower response exist? (Z3; the witness is replayed);
//! 3. if yes: does a successful response break `φL`? (Z3; a counterexample is replayed);
//!    otherwise the worst-case leader robustness over successful responses, certified by
//!    the UNSAT of "some successful response does strictly worse";
//! 4. if no: does the fallback play satisfy `φL`? (exact replay).
//!
//! Every model Z3 returns is replayed in rationals before it is used; a model that
//! fails its replay is an error, never a result.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use num_traits::{Signed, Zero};
use z3::ast::{Bool, Real};
use z3::{Model, Optimize, Params, SatResult, Solver};

use crate::dynamics::{self, Sequence};
use crate::encode::{Encoder, Inputs, Lin, Margin, Play};
use crate::problem::{Norm, Problem};
use crate::rational::{format_rational, Rat};
use crate::stl::{self, Core, Ext, Nnf};

/// Which followers the leader's plan is judged against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FollowerModel {
    /// Rational followers: best responses (docs/DESIGN.md §1).
    Rational,
    /// Every admissible follower sequence (classic robust synthesis).
    Adversarial,
}

/// The answer about one plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Successful responses exist and every one keeps `φL`.
    Cooperative,
    /// No successful response exists and the fallback play keeps `φL`.
    Antagonistic,
    /// Every admissible follower sequence keeps `φL`.
    Adversarial,
    /// The plan fails; see the reason and counterexample.
    Refuted,
    /// A solver gave up (timeout, resource limit).
    Unknown,
}

impl Verdict {
    /// The certificate's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Cooperative => "cooperative",
            Verdict::Antagonistic => "antagonistic",
            Verdict::Adversarial => "adversarial",
            Verdict::Refuted => "refuted",
            Verdict::Unknown => "unknown",
        }
    }
}

/// How a claim is backed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Re-simulated in rationals; no solver involved.
    ExactReplay,
    /// A solver's UNSAT answer (trusted, and labelled as such).
    Z3Unsat,
}

impl Method {
    /// The certificate's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Method::ExactReplay => "exact-replay",
            Method::Z3Unsat => "z3-unsat",
        }
    }
}

/// What a claim states; verifiers re-derive each from the problem and the plan alone.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClaimKind {
    /// Every leader input lies in `U_L`.
    PlanInBounds,
    /// The play (plan, fallback) stays in X.
    FallbackAdmissible,
    /// The follower witness is a successful response.
    WitnessSuccessful,
    /// No successful response violates `φL`.
    NoSuccessfulBreaksLeader,
    /// No successful response has leader robustness `< v`.
    SuccessfulRobustnessAtLeast(Rat),
    /// No successful response has leader robustness `≤ v` (an unattained infimum).
    SuccessfulRobustnessAbove(Rat),
    /// The given successful response has leader robustness exactly `v`.
    ResponseRobustness(Rat),
    /// No successful response exists.
    NoSuccessfulResponse,
    /// The fallback play satisfies `φL`, with robustness `v`.
    FallbackSatisfiesLeader(Rat),
    /// The fallback play violates `φL`.
    FallbackBreaksLeader,
    /// The counterexample is a successful response that violates `φL`.
    CounterexampleBreaksLeader,
    /// No admissible follower sequence violates `φL`.
    NoAdmissibleBreaksLeader,
    /// No admissible follower sequence has leader robustness `< v`.
    AdmissibleRobustnessAtLeast(Rat),
    /// No admissible follower sequence has leader robustness `≤ v`.
    AdmissibleRobustnessAbove(Rat),
    /// The counterexample is admissible and violates `φL`.
    CounterexampleAdmissibleBreaksLeader,
    /// The given admissible follower sequence has leader robustness exactly `v`.
    AdmissibleResponseRobustness(Rat),
}

impl ClaimKind {
    /// A stable identifier.
    pub fn id(&self) -> &'static str {
        match self {
            ClaimKind::PlanInBounds => "plan-in-bounds",
            ClaimKind::FallbackAdmissible => "fallback-admissible",
            ClaimKind::WitnessSuccessful => "witness-successful",
            ClaimKind::NoSuccessfulBreaksLeader => "no-successful-response-breaks-leader",
            ClaimKind::SuccessfulRobustnessAtLeast(_) => "successful-robustness-at-least",
            ClaimKind::SuccessfulRobustnessAbove(_) => "successful-robustness-above",
            ClaimKind::ResponseRobustness(_) => "worst-response-robustness",
            ClaimKind::NoSuccessfulResponse => "no-successful-response",
            ClaimKind::FallbackSatisfiesLeader(_) => "fallback-satisfies-leader",
            ClaimKind::FallbackBreaksLeader => "fallback-breaks-leader",
            ClaimKind::CounterexampleBreaksLeader => "counterexample-breaks-leader",
            ClaimKind::NoAdmissibleBreaksLeader => "no-admissible-response-breaks-leader",
            ClaimKind::AdmissibleRobustnessAtLeast(_) => "admissible-robustness-at-least",
            ClaimKind::AdmissibleRobustnessAbove(_) => "admissible-robustness-above",
            ClaimKind::CounterexampleAdmissibleBreaksLeader => {
                "counterexample-admissible-breaks-leader"
            }
            ClaimKind::AdmissibleResponseRobustness(_) => "worst-admissible-response-robustness",
        }
    }

    /// The value the claim is about, if any.
    pub fn value(&self) -> Option<&Rat> {
        match self {
            ClaimKind::SuccessfulRobustnessAtLeast(v)
            | ClaimKind::SuccessfulRobustnessAbove(v)
            | ClaimKind::ResponseRobustness(v)
            | ClaimKind::FallbackSatisfiesLeader(v)
            | ClaimKind::AdmissibleRobustnessAtLeast(v)
            | ClaimKind::AdmissibleRobustnessAbove(v)
            | ClaimKind::AdmissibleResponseRobustness(v) => Some(v),
            _ => None,
        }
    }

    /// The human sentence.
    pub fn sentence(&self) -> String {
        let v = |r: &Rat| format_rational(r);
        match self {
            ClaimKind::PlanInBounds => "every leader input lies in U_L".into(),
            ClaimKind::FallbackAdmissible => "the fallback play stays in X".into(),
            ClaimKind::WitnessSuccessful => "the follower witness is a successful response (admissible, satisfies the follower spec)".into(),
            ClaimKind::NoSuccessfulBreaksLeader => "no successful follower response violates the leader spec".into(),
            ClaimKind::SuccessfulRobustnessAtLeast(r) => format!("no successful follower response gives leader robustness < {}", v(r)),
            ClaimKind::SuccessfulRobustnessAbove(r) => format!("no successful follower response gives leader robustness <= {}", v(r)),
            ClaimKind::ResponseRobustness(r) => format!("the worst-case response is successful and gives leader robustness {}", v(r)),
            ClaimKind::NoSuccessfulResponse => "no successful follower response exists".into(),
            ClaimKind::FallbackSatisfiesLeader(r) => format!("the fallback play satisfies the leader spec with robustness {}", v(r)),
            ClaimKind::FallbackBreaksLeader => "the fallback play violates the leader spec".into(),
            ClaimKind::CounterexampleBreaksLeader => "the counterexample is a successful response under which the leader spec fails".into(),
            ClaimKind::NoAdmissibleBreaksLeader => "no admissible follower sequence violates the leader spec".into(),
            ClaimKind::AdmissibleRobustnessAtLeast(r) => format!("no admissible follower sequence gives leader robustness < {}", v(r)),
            ClaimKind::AdmissibleRobustnessAbove(r) => format!("no admissible follower sequence gives leader robustness <= {}", v(r)),
            ClaimKind::CounterexampleAdmissibleBreaksLeader => "the counterexample is an admissible follower sequence under which the leader spec fails".into(),
            ClaimKind::AdmissibleResponseRobustness(r) => format!("the worst-case admissible sequence gives leader robustness {}", v(r)),
        }
    }
}

/// One claim of a check, and how it is backed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Claim {
    /// What is claimed.
    pub kind: ClaimKind,
    /// How it is backed.
    pub method: Method,
    /// Whether it holds.
    pub holds: bool,
}

/// Builds a claim about a value.
type ClaimFn = fn(Rat) -> ClaimKind;

impl Claim {
    /// A claim backed by a solver's UNSAT answer.
    pub fn unsat(kind: ClaimKind) -> Claim {
        Claim {
            kind,
            method: Method::Z3Unsat,
            holds: true,
        }
    }
    /// A claim decided by exact replay.
    pub fn replay(kind: ClaimKind, holds: bool) -> Claim {
        Claim {
            kind,
            method: Method::ExactReplay,
            holds,
        }
    }
}

/// The certified worst case over the best responses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WorstCase {
    /// Worst-case leader robustness: attained by `response`, or (`attained: false`) a
    /// proven strict lower bound `l` — every best response has robustness `> l` — with
    /// `response` a best response of robustness `upper < l + 10⁻⁶·(1 + |l|)`.
    pub leader_robustness: Rat,
    /// Whether `response` attains it.
    pub attained: bool,
    /// A best response attaining it, or the bracketing one.
    pub response: Option<Sequence>,
    /// `attained: false`: the robustness of `response`.
    pub upper: Option<Rat>,
    /// The leader's effort (exact).
    pub effort: Rat,
    /// `w_e·effort − w_r·robustness`: the worst-case cost (`attained: false`: a proven
    /// upper bound on it, within the bracket).
    pub cost: Rat,
}

/// Why a check stopped without an answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StopReason {
    /// The solver's reason (e.g. `timeout`, `canceled`).
    pub reason: String,
    /// Which question was being asked.
    pub during: String,
}

/// The full answer about one plan.
#[derive(Debug, Clone)]
pub struct CheckResult {
    /// The verdict.
    pub verdict: Verdict,
    /// One sentence saying why.
    pub reason: String,
    /// The plan checked.
    pub leader: Sequence,
    /// A successful response (cooperative).
    pub witness: Option<Sequence>,
    /// The refuting follower sequence (refuted).
    pub counterexample: Option<Sequence>,
    /// The certified worst case.
    pub worst_case: Option<WorstCase>,
    /// What was shown, and how.
    pub claims: Vec<Claim>,
    /// Set when the verdict is unknown.
    pub stop: Option<StopReason>,
    /// Z3 queries made.
    pub queries: usize,
    /// Wall time.
    pub elapsed: Duration,
}

/// Options of a check.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// Judge against rational or adversarial followers.
    pub follower: FollowerModel,
    /// Wall-clock limit for the whole check (default: none).
    pub timeout: Option<Duration>,
    /// Write every Z3 query as an SMT-LIB2 file into this folder.
    pub emit_smt2: Option<PathBuf>,
    /// How states are encoded (default: state variables, measured faster for checking).
    pub states: crate::encode::StateEncoding,
}

impl Default for CheckOptions {
    fn default() -> CheckOptions {
        CheckOptions {
            follower: FollowerModel::Rational,
            timeout: None,
            emit_smt2: None,
            states: crate::encode::StateEncoding::Variables,
        }
    }
}

/// A failure that is not an outcome: a model that failed its exact replay, an I/O error.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckError {
    /// Z3 returned a model that does not replay exactly (a solver or encoder bug).
    #[error("internal error: a Z3 model failed its exact replay ({0}); no result is reported")]
    ModelReplay(String),
    /// The plan has the wrong shape.
    #[error("{0}")]
    Shape(#[from] dynamics::ShapeError),
    /// Writing an SMT-LIB2 file failed.
    #[error("cannot write SMT-LIB2 file: {0}")]
    Io(String),
}

/// The effort of a leader plan (docs/DESIGN.md §1), exactly.
pub fn effort(norm: Norm, plan: &Sequence) -> Rat {
    plan.iter()
        .map(|u| match norm {
            Norm::L1 => u.iter().map(Signed::abs).fold(Rat::zero(), |a, b| a + b),
            Norm::Linf => u.iter().map(Signed::abs).max().unwrap_or_else(Rat::zero),
            Norm::L2sq => u.iter().map(|x| x * x).fold(Rat::zero(), |a, b| a + b),
        })
        .fold(Rat::zero(), |a, b| a + b)
}

/// `w_e·effort − w_r·ρ`.
pub fn cost(p: &Problem, plan: &Sequence, rho: &Rat) -> Rat {
    &p.cost.effort_weight * effort(p.cost.norm, plan) - &p.cost.robustness_weight * rho
}

enum Answer {
    Sat(Model),
    Unsat,
    Unknown(String),
}

/// A Z3 session for one check: deadline, query count, optional SMT-LIB2 dumps.
struct Session {
    deadline: Option<Instant>,
    queries: usize,
    emit: Option<PathBuf>,
}

impl Session {
    fn params(&self) -> Option<Params> {
        let mut p = Params::new();
        if let Some(ms) = crate::deadline::Deadline(self.deadline).z3_ms() {
            p.set_u32("timeout", ms);
        }
        Some(p)
    }

    fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d) || crate::interrupt::requested()
    }

    fn why_stopped(&self) -> String {
        if crate::interrupt::requested() {
            "interrupted".into()
        } else {
            "timeout".into()
        }
    }

    fn solve(&mut self, name: &str, facts: &[Bool]) -> Result<Answer, CheckError> {
        if self.expired() {
            return Ok(Answer::Unknown(self.why_stopped()));
        }
        let s = Solver::new();
        if let Some(p) = self.params() {
            s.set_params(&p);
        }
        for f in facts {
            s.assert(f);
        }
        self.queries += 1;
        self.dump(name, &s)?;
        Ok(match s.check() {
            SatResult::Sat => match s.get_model() {
                Some(m) => Answer::Sat(m),
                None => Answer::Unknown("no model".into()),
            },
            SatResult::Unsat => Answer::Unsat,
            SatResult::Unknown => {
                Answer::Unknown(s.get_reason_unknown().unwrap_or_else(|| "unknown".into()))
            }
        })
    }

    fn minimize(&mut self, facts: &[Bool], objective: &Real) -> Result<Answer, CheckError> {
        if self.expired() {
            return Ok(Answer::Unknown(self.why_stopped()));
        }
        let o = Optimize::new();
        if let Some(p) = self.params() {
            o.set_params(&p);
        }
        for f in facts {
            o.assert(f);
        }
        o.minimize(objective);
        self.queries += 1;
        Ok(match o.check(&[]) {
            SatResult::Sat => match o.get_model() {
                Some(m) => Answer::Sat(m),
                None => Answer::Unknown("no model".into()),
            },
            SatResult::Unsat => Answer::Unsat,
            SatResult::Unknown => {
                Answer::Unknown(o.get_reason_unknown().unwrap_or_else(|| "unknown".into()))
            }
        })
    }

    fn dump(&self, name: &str, s: &Solver) -> Result<(), CheckError> {
        if let Some(dir) = &self.emit {
            std::fs::create_dir_all(dir).map_err(|e| CheckError::Io(e.to_string()))?;
            let path = dir.join(format!("{:02}-{name}.smt2", self.queries));
            std::fs::write(&path, format!("(set-logic QF_LRA)\n{}", s.to_smt2()))
                .map_err(|e| CheckError::Io(format!("{}: {e}", path.display())))?;
        }
        Ok(())
    }
}

/// The exact checker for one problem (reusable across plans).
#[derive(Debug)]
pub struct Checker<'p> {
    p: &'p Problem,
    /// `nnf(¬φL)`: its margin form gives "leader robustness ≤ r".
    leader_neg: Nnf,
}

struct Ctx<'e, 'p> {
    enc: Encoder<'p>,
    uf: Inputs,
    play: Play,
    base: Vec<Bool>,
    session: &'e mut Session,
}

impl<'p> Checker<'p> {
    /// A checker for `p`.
    pub fn new(p: &'p Problem) -> Checker<'p> {
        Checker {
            p,
            leader_neg: stl::nnf(&Core::Not(Box::new(p.leader.core.clone()))),
        }
    }

    /// Decides the Stackelberg semantics (or the adversarial one) for `plan`.
    pub fn check(&self, plan: &Sequence, opts: &CheckOptions) -> Result<CheckResult, CheckError> {
        let start = Instant::now();
        let p = self.p;
        dynamics::check_shape(p, plan, "leader", &p.leader_inputs)?;
        let mut session = Session {
            deadline: opts.timeout.map(|d| start + d),
            queries: 0,
            emit: opts.emit_smt2.clone(),
        };
        let mut r = CheckResult {
            verdict: Verdict::Refuted,
            reason: String::new(),
            leader: plan.clone(),
            witness: None,
            counterexample: None,
            worst_case: None,
            claims: Vec::new(),
            stop: None,
            queries: 0,
            elapsed: Duration::ZERO,
        };
        self.decide(plan, opts.follower, opts.states, &mut session, &mut r)?;
        r.queries = session.queries;
        r.elapsed = start.elapsed();
        Ok(r)
    }

    fn decide(
        &self,
        plan: &Sequence,
        mode: FollowerModel,
        states: crate::encode::StateEncoding,
        session: &mut Session,
        r: &mut CheckResult,
    ) -> Result<(), CheckError> {
        let p = self.p;
        // 1. The plan and the fallback play, exactly.
        if let Some(v) = dynamics::input_violation(&p.leader_set, plan) {
            r.claims.push(Claim::replay(ClaimKind::PlanInBounds, false));
            r.reason = format!("the leader plan leaves U_L {v}");
            return Ok(());
        }
        r.claims.push(Claim::replay(ClaimKind::PlanInBounds, true));
        let fallback_traj = dynamics::simulate(p, plan, &p.fallback)?;
        if let Some(v) = dynamics::state_violation(p, &fallback_traj) {
            r.claims
                .push(Claim::replay(ClaimKind::FallbackAdmissible, false));
            r.reason = format!("the fallback play leaves X {v}");
            return Ok(());
        }
        r.claims
            .push(Claim::replay(ClaimKind::FallbackAdmissible, true));

        // The follower's choices as Z3 variables; the plan folds into constants.
        let mut enc = Encoder::new(p).with_states(states);
        let uf = enc.fresh_follower("uF");
        let play = enc.play(Encoder::known(plan), uf.clone());
        let mut base = play.facts.clone();
        base.extend([enc.inputs_in(&p.follower_set, &uf), enc.admissible(&play)]);
        if mode == FollowerModel::Rational {
            base.push(enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
        }
        let mut cx = Ctx {
            enc,
            uf,
            play,
            base,
            session,
        };

        if mode == FollowerModel::Adversarial {
            return self.adversarial(plan, &mut cx, r);
        }

        // 2. Does a successful response exist?
        match cx.session.solve("successful-response", &cx.base)? {
            Answer::Unknown(why) => return unknown(r, why, "does a successful response exist?"),
            Answer::Sat(m) => {
                let w = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                self.replay_successful(plan, &w)?;
                r.claims
                    .push(Claim::replay(ClaimKind::WitnessSuccessful, true));
                r.witness = Some(w);
            }
            Answer::Unsat => {
                r.claims.push(Claim::unsat(ClaimKind::NoSuccessfulResponse));
                // 4. The fallback play decides.
                let ok = stl::satisfied(&p.leader.core, &fallback_traj, 0).unwrap_or(false);
                let rho = leader_rho(p, &fallback_traj)?;
                if !ok {
                    r.claims
                        .push(Claim::replay(ClaimKind::FallbackBreaksLeader, true));
                    r.counterexample = Some(p.fallback.clone());
                    r.reason = "no successful response exists, and the fallback play violates the leader spec".into();
                    return Ok(());
                }
                r.claims.push(Claim::replay(
                    ClaimKind::FallbackSatisfiesLeader(rho.clone()),
                    true,
                ));
                r.verdict = Verdict::Antagonistic;
                r.reason = "no successful follower response exists, and the fallback play satisfies the leader spec".into();
                r.worst_case = Some(WorstCase {
                    cost: cost(p, plan, &rho),
                    effort: effort(p.cost.norm, plan),
                    leader_robustness: rho,
                    attained: true,
                    response: Some(p.fallback.clone()),
                    upper: None,
                });
                return Ok(());
            }
        }

        // 3. Does a successful response break φL?
        let breaks = cx.enc.formula(&cx.play, &self.leader_neg, 0, &Margin::None);
        let mut q = cx.base.clone();
        q.push(breaks);
        match cx.session.solve("successful-breaks-leader", &q)? {
            Answer::Unknown(why) => {
                return unknown(r, why, "does a successful response break the leader spec?")
            }
            Answer::Sat(m) => {
                let c = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                let traj = self.replay_successful(plan, &c)?;
                if stl::satisfied(&p.leader.core, &traj, 0).unwrap_or(true) {
                    return Err(CheckError::ModelReplay(
                        "the counterexample does not violate the leader spec".into(),
                    ));
                }
                r.claims
                    .push(Claim::replay(ClaimKind::CounterexampleBreaksLeader, true));
                r.counterexample = Some(c);
                r.reason = "a successful follower response violates the leader spec".into();
                return Ok(());
            }
            Answer::Unsat => r
                .claims
                .push(Claim::unsat(ClaimKind::NoSuccessfulBreaksLeader)),
        }
        r.verdict = Verdict::Cooperative;
        r.reason =
            "successful follower responses exist, and every one keeps the leader spec".into();
        self.worst_case(plan, &mut cx, r, true)
    }

    fn adversarial(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
    ) -> Result<(), CheckError> {
        let p = self.p;
        let breaks = cx.enc.formula(&cx.play, &self.leader_neg, 0, &Margin::None);
        let mut q = cx.base.clone();
        q.push(breaks);
        match cx.session.solve("admissible-breaks-leader", &q)? {
            Answer::Unknown(why) => unknown(
                r,
                why,
                "does an admissible follower sequence break the leader spec?",
            ),
            Answer::Sat(m) => {
                let c = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                let traj = self.replay_admissible(plan, &c)?;
                if stl::satisfied(&p.leader.core, &traj, 0).unwrap_or(true) {
                    return Err(CheckError::ModelReplay(
                        "the counterexample does not violate the leader spec".into(),
                    ));
                }
                r.claims.push(Claim::replay(
                    ClaimKind::CounterexampleAdmissibleBreaksLeader,
                    true,
                ));
                r.counterexample = Some(c);
                r.reason = "an admissible follower sequence violates the leader spec".into();
                Ok(())
            }
            Answer::Unsat => {
                r.claims
                    .push(Claim::unsat(ClaimKind::NoAdmissibleBreaksLeader));
                r.verdict = Verdict::Adversarial;
                r.reason = "every admissible follower sequence keeps the leader spec".into();
                self.worst_case(plan, cx, r, false)
            }
        }
    }

    /// The certified worst-case leader robustness over `cx.base` (successful responses, or
    /// all admissible sequences): candidate from optimizing over the closure (strict atoms
    /// made non-strict), then certified by UNSAT of "strictly worse"; an unattained
    /// infimum is bracketed.
    fn worst_case(
        &self,
        plan: &Sequence,
        cx: &mut Ctx,
        r: &mut CheckResult,
        rational: bool,
    ) -> Result<(), CheckError> {
        let p = self.p;
        let (at_least, above, attained_kind): (ClaimFn, ClaimFn, ClaimFn) = if rational {
            (
                ClaimKind::SuccessfulRobustnessAtLeast,
                ClaimKind::SuccessfulRobustnessAbove,
                ClaimKind::ResponseRobustness,
            )
        } else {
            (
                ClaimKind::AdmissibleRobustnessAtLeast,
                ClaimKind::AdmissibleRobustnessAbove,
                ClaimKind::AdmissibleResponseRobustness,
            )
        };
        // "leader robustness ≤ r": ρ(¬φL) ≥ −r, i.e. atoms of nnf(¬φL) shifted by −r.
        let rv = cx.enc.fresh("rho".into());
        let below_var = |cx: &Ctx, strict: bool, k: Lin| {
            cx.enc
                .formula(&cx.play, &self.leader_neg, 0, &Margin::Shift(k, strict))
        };
        let neg_r = {
            let mut l = Lin::var(rv);
            l.constant = Rat::zero();
            let mut n = Lin::default();
            n.add_scaled(&l, &-Rat::from_integer(1.into()));
            n
        };
        let closure: Vec<Bool> = {
            // Optimize over the closure: the same base, with every strict atom made non-strict.
            let closed = self.closure_base(cx, rational);
            let mut c = closed;
            c.push(below_var(cx, false, neg_r));
            c
        };
        let r_term = cx.enc.var_term(rv).clone();
        let candidate = match cx.session.minimize(&closure, &r_term)? {
            Answer::Unknown(why) => return worst_unknown(r, why),
            Answer::Unsat => return Err(CheckError::ModelReplay(
                "the worst-case query over the closure is unsatisfiable although a response exists"
                    .into(),
            )),
            Answer::Sat(m) => cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?,
        };
        let (mut best, mut value) = {
            let traj = dynamics::simulate(p, plan, &candidate)?;
            let rho = leader_rho(p, &traj)?;
            (candidate, rho)
        };
        let below = |cx: &Ctx, v: &Rat, strict: bool| -> Bool {
            // robustness < v  ⟺  ρ(¬φL) > −v ;  robustness ≤ v  ⟺  ρ(¬φL) ≥ −v
            cx.enc.formula(
                &cx.play,
                &self.leader_neg,
                0,
                &Margin::Shift(Lin::constant(-v.clone()), strict),
            )
        };
        let member = |s: &Sequence| -> bool {
            if rational {
                self.replay_successful(plan, s).is_ok()
            } else {
                self.replay_admissible(plan, s).is_ok()
            }
        };
        if !member(&best) {
            // The closure's optimum is not attained by a member: an infimum candidate `l`.
            let l = value.clone();
            let mut q = cx.base.clone();
            q.push(below(cx, &l, true));
            match cx.session.solve("infimum-lower-bound", &q)? {
                Answer::Unknown(why) => return worst_unknown(r, why),
                Answer::Sat(_) => {
                    return worst_unknown(r, "the closure bound is not a lower bound".into())
                }
                Answer::Unsat => {}
            }
            let mut q = cx.base.clone();
            q.push(below(cx, &l, false));
            match cx.session.solve("infimum-attained", &q)? {
                Answer::Unknown(why) => return worst_unknown(r, why),
                Answer::Sat(m) => {
                    // attained at l after all: certify it below like any member
                    let s = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                    if !member(&s) {
                        return Err(CheckError::ModelReplay(
                            "a worst-case response is not a member".into(),
                        ));
                    }
                    let traj = dynamics::simulate(p, plan, &s)?;
                    value = leader_rho(p, &traj)?;
                    best = s;
                }
                Answer::Unsat => {
                    // Not attained at l. Report it only with a replayed member strictly
                    // inside (l, l + δ): then every best response has robustness > l and
                    // some has robustness `upper` < l + δ.
                    let delta = Rat::new(1.into(), 1_000_000.into())
                        * (Rat::from_integer(1.into()) + l.abs());
                    let mut q = cx.base.clone();
                    q.push(below(cx, &(&l + &delta), true));
                    if let Answer::Sat(m) = cx.session.solve("infimum-bracket", &q)? {
                        let s = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                        if member(&s) {
                            let traj = dynamics::simulate(p, plan, &s)?;
                            let rho = leader_rho(p, &traj)?;
                            r.claims.push(Claim::unsat(at_least(l.clone())));
                            r.claims.push(Claim::unsat(above(l.clone())));
                            r.claims
                                .push(Claim::replay(attained_kind(rho.clone()), true));
                            r.worst_case = Some(WorstCase {
                                cost: cost(p, plan, &l),
                                effort: effort(p.cost.norm, plan),
                                leader_robustness: l,
                                attained: false,
                                response: Some(s),
                                upper: Some(rho),
                            });
                            return Ok(());
                        }
                    }
                    // The closure point is no limit of best responses: descend from a
                    // real one (the witness, or the admissible fallback).
                    let start = if rational {
                        r.witness.clone()
                    } else {
                        Some(p.fallback.clone())
                    };
                    let Some(s) = start else {
                        return worst_unknown(
                            r,
                            "no best response to start the worst-case search from".into(),
                        );
                    };
                    let traj = dynamics::simulate(p, plan, &s)?;
                    value = leader_rho(p, &traj)?;
                    best = s;
                }
            }
        }
        // Certify: nothing strictly worse. Descend if the optimizer stopped short.
        for _ in 0..16 {
            let mut q = cx.base.clone();
            q.push(below(cx, &value, true));
            match cx.session.solve("worst-case-lower-bound", &q)? {
                Answer::Unknown(why) => return worst_unknown(r, why),
                Answer::Unsat => {
                    r.claims.push(Claim::unsat(at_least(value.clone())));
                    r.claims
                        .push(Claim::replay(attained_kind(value.clone()), true));
                    r.worst_case = Some(WorstCase {
                        cost: cost(p, plan, &value),
                        effort: effort(p.cost.norm, plan),
                        leader_robustness: value,
                        attained: true,
                        response: Some(best),
                        upper: None,
                    });
                    return Ok(());
                }
                Answer::Sat(m) => {
                    let s = cx.enc.values(&m, &cx.uf).map_err(CheckError::ModelReplay)?;
                    if !member(&s) {
                        return Err(CheckError::ModelReplay(
                            "a response below the candidate worst case is not a member".into(),
                        ));
                    }
                    let traj = dynamics::simulate(p, plan, &s)?;
                    let rho = leader_rho(p, &traj)?;
                    if rho >= value {
                        return Err(CheckError::ModelReplay(
                            "a response said to be worse is not worse".into(),
                        ));
                    }
                    best = s;
                    value = rho;
                }
            }
        }
        worst_unknown(
            r,
            "the worst-case search did not converge (an unattained infimum?)".into(),
        )
    }

    /// `cx.base` with the follower spec's strict atoms made non-strict (rational mode).
    fn closure_base(&self, cx: &Ctx, rational: bool) -> Vec<Bool> {
        let p = self.p;
        let closed = |f: &Nnf| close(f);
        let mut out = cx.play.facts.clone();
        out.extend([
            cx.enc.inputs_in(&p.follower_set, &cx.uf),
            cx.enc.admissible(&cx.play),
        ]);
        if rational {
            out.push(
                cx.enc
                    .formula(&cx.play, &closed(&p.follower.nnf), 0, &Margin::None),
            );
        }
        out
    }

    /// The successful response with the largest follower robustness, if any (`None` also
    /// when the solver gives up). CEGIS uses it as the antagonistic counterexample: the
    /// most robust success stays successful for the most plans, so excluding it cuts the
    /// most. Replayed exactly before it is returned.
    pub fn strongest_success(
        &self,
        plan: &Sequence,
        timeout: Option<Duration>,
    ) -> Result<Option<Sequence>, CheckError> {
        let p = self.p;
        let mut session = Session {
            deadline: timeout.map(|d| Instant::now() + d),
            queries: 0,
            emit: None,
        };
        let mut enc = Encoder::new(p);
        let uf = enc.fresh_follower("uF");
        let play = enc.play(Encoder::known(plan), uf.clone());
        let r = enc.fresh("rhoF".into());
        let mut facts = play.facts.clone();
        facts.extend([enc.inputs_in(&p.follower_set, &uf), enc.admissible(&play)]);
        facts.push(enc.formula(&play, &p.follower.nnf, 0, &Margin::None));
        facts.push(enc.formula(
            &play,
            &p.follower.nnf,
            0,
            &Margin::Shift(Lin::var(r), false),
        ));
        if let Some(cap) = p.robustness_cap(p.follower.nnf.core()) {
            let mut e = Lin::constant(cap);
            e.add_scaled(&Lin::var(r), &-Rat::from_integer(1.into()));
            facts.push(enc.compare(&e, false));
        }
        let mut neg = Lin::default();
        neg.add_scaled(&Lin::var(r), &-Rat::from_integer(1.into()));
        let objective = enc.term(&neg);
        match session.minimize(&facts, &objective)? {
            Answer::Sat(m) => {
                let s = enc.values(&m, &uf).map_err(CheckError::ModelReplay)?;
                self.replay_successful(plan, &s)?;
                Ok(Some(s))
            }
            _ => Ok(None),
        }
    }

    /// Replays a follower sequence exactly: in `U_F`, admissible; returns the trajectory.
    fn replay_admissible(
        &self,
        plan: &Sequence,
        uf: &Sequence,
    ) -> Result<dynamics::Trajectory, CheckError> {
        let p = self.p;
        if let Some(v) = dynamics::input_violation(&p.follower_set, uf) {
            return Err(CheckError::ModelReplay(format!(
                "follower input leaves U_F {v}"
            )));
        }
        let traj = dynamics::simulate(p, plan, uf)?;
        if let Some(v) = dynamics::state_violation(p, &traj) {
            return Err(CheckError::ModelReplay(format!("the play leaves X {v}")));
        }
        Ok(traj)
    }

    /// Replays a follower sequence exactly as a successful response.
    fn replay_successful(
        &self,
        plan: &Sequence,
        uf: &Sequence,
    ) -> Result<dynamics::Trajectory, CheckError> {
        let traj = self.replay_admissible(plan, uf)?;
        if !stl::satisfied(&self.p.follower.core, &traj, 0).unwrap_or(false) {
            return Err(CheckError::ModelReplay(
                "the follower spec does not hold".into(),
            ));
        }
        Ok(traj)
    }
}

/// The closure of an NNF formula: every strict atom made non-strict.
fn close(f: &Nnf) -> Nnf {
    // with_margin(0) turns every atom into `μ ≥ 0`.
    f.with_margin(&Rat::zero())
}

/// The exact leader robustness of a trajectory. Finite: problem validation rejects a
/// leader spec equivalent to a constant, and no other formula has infinite robustness
/// (see [`stl::nnf`]).
fn leader_rho(p: &Problem, traj: &dynamics::Trajectory) -> Result<Rat, CheckError> {
    match stl::robustness(&p.leader.core, traj, 0) {
        Ok(Ext::Fin(r)) => Ok(r),
        Ok(e) => Err(CheckError::ModelReplay(format!(
            "leader robustness {e} is not finite"
        ))),
        Err(e) => Err(CheckError::ModelReplay(e.to_string())),
    }
}

fn unknown(r: &mut CheckResult, why: String, during: &str) -> Result<(), CheckError> {
    r.verdict = Verdict::Unknown;
    r.reason = format!("the solver gave up ({why}) on: {during}");
    r.stop = Some(StopReason {
        reason: why,
        during: during.to_string(),
    });
    Ok(())
}

fn worst_unknown(r: &mut CheckResult, why: String) -> Result<(), CheckError> {
    unknown(r, why, "the worst-case leader robustness")
}

/// Which kind of solution to synthesize.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `SR(uL) ≠ ∅` and every successful response keeps `φL`.
    Cooperative,
    /// `SR(uL) = ∅` and the fallback play keeps `φL`.
    Antagonistic,
    /// Every admissible follower sequence keeps `φL` (the robust baseline).
    Adversarial,
}

impl Kind {
    /// The certificate's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Kind::Cooperative => "cooperative",
            Kind::Antagonistic => "antagonistic",
            Kind::Adversarial => "adversarial",
        }
    }
}
