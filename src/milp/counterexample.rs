//! The counterexample query (line 4 of Procedure 1) as an MILP: the follower response
//! most damaging to a fixed plan, or `Valid` when none does damage.

use std::time::Instant;

use num_traits::One;

use super::encoder::{needs_boolean_copy, Encoder, Rob};
use super::solve::eval;
use super::{MilpError, MilpStatus, MilpSynth, Model, Solved};
use crate::cegis::EngineCheck;
use crate::dynamics::Sequence;
use crate::encode::Lin;
use crate::game::Kind;
use crate::rational::Rat;

impl<'p> MilpSynth<'p> {
    /// The follower's side of a verification MILP against a fixed plan: the follower's
    /// input columns and the play, required admissible and (except against adversarial
    /// followers) successful.
    #[allow(clippy::type_complexity)]
    fn response_model(
        &self,
        plan: &Sequence,
    ) -> Result<(Model, Encoder<'p>, Vec<Vec<Lin>>, Vec<Vec<Lin>>), MilpError> {
        let p = self.p;
        let mut m = Model::new(&self.opts);
        let mut enc = Encoder::new(p);
        let uf = enc.inputs(&mut m, &p.follower_set, "follower")?;
        let play = enc.play_sparse(&mut m, &Encoder::known(plan), &uf);
        let a = enc.admissible(&mut m, &play);
        m.require(a, true);
        if self.kind != Kind::Adversarial {
            let f = enc.formula(&mut m, 1, &play, p.follower.nnf.core(), 0, None);
            m.require(f, true);
        }
        Ok((m, enc, uf, play))
    }

    /// The paper's counterexample query (line 4 of Procedure 1) as an MILP: the most
    /// damaging response to the plan (see below); `Valid` when it does no damage.
    pub(super) fn verification(
        &mut self,
        plan: &Sequence,
        margin: &Rat,
        deadline: Option<Instant>,
    ) -> Result<EngineCheck, MilpError> {
        let p = self.p;
        if p.follower_inputs.is_empty() {
            // one follower sequence, the empty one: nothing to search, and HiGHS'
            // rounding would only report the plan's own play as a counterexample
            return Ok(EngineCheck::Exact);
        }
        let (mut m, mut enc, uf, play) = self.response_model(plan)?;
        // The paper's line 4: the most damaging response — the successful one of least
        // leader robustness (cooperative; adversarial: any admissible one), or the
        // successful one of greatest follower robustness (antagonistic). An optimum at or
        // above the margin (resp. no successful response) means "no counterexample".
        let mut objective = Lin::default();
        let mut threshold: Option<Rat> = None;
        match self.kind {
            Kind::Cooperative | Kind::Adversarial => {
                match enc.robustness(&mut m, 1, &play, p.leader.nnf.core(), 0) {
                    Rob::PosInf => return Ok(EngineCheck::Valid),
                    Rob::NegInf => {}
                    Rob::Lin(e, _, _) => {
                        objective = e;
                        threshold = Some(margin.clone());
                    }
                }
            }
            Kind::Antagonistic => {
                if let Rob::Lin(e, _, _) =
                    enc.robustness(&mut m, 1, &play, p.follower.nnf.core(), 0)
                {
                    objective.add_scaled(&e, &-Rat::one());
                }
            }
        }
        let solved = self.run(&m, &objective, deadline, "verification")?;
        if let (Some(r), MilpStatus::Optimal) = (&threshold, &solved.status) {
            // the least leader robustness reaches the margin: HiGHS sees no response
            // below it; with strict atoms in φL, ρ ≥ r ≥ 0 does not imply φL, so ask
            // for a (successful) response that breaks φL itself
            if eval(&objective, &solved.values) >= *r {
                if needs_boolean_copy(p.leader.nnf.core()) {
                    return self.boolean_counterexample(plan, deadline);
                }
                return Ok(EngineCheck::Valid);
            }
        }
        let found = self.response_or_valid(&solved, &uf);
        if let (EngineCheck::Counterexample(c), Some(r)) = (&found, &threshold) {
            if !self.damages(plan, c, r) {
                // below the margin only in HiGHS' arithmetic: the exact checker decides
                return Ok(EngineCheck::Exact);
            }
        }
        Ok(found)
    }

    /// Whether the response `c` to `plan`, replayed exactly, is a counterexample at
    /// `margin`: admissible, successful (except against adversarial followers), and
    /// breaking `φL` or giving it robustness below `margin`.
    fn damages(&self, plan: &Sequence, c: &Sequence, margin: &Rat) -> bool {
        let p = self.p;
        let Ok(traj) = crate::dynamics::simulate(p, plan, c) else {
            return true;
        };
        if crate::dynamics::state_violation(p, &traj).is_some() {
            // not a response at all; HiGHS' tolerance let it in
            return false;
        }
        let holds = |f: &crate::stl::Core| crate::stl::satisfied(f, &traj, 0).unwrap_or(false);
        if self.kind != Kind::Adversarial && !holds(&p.follower.core) {
            return false;
        }
        if !holds(&p.leader.core) {
            return true;
        }
        match crate::stl::robustness(&p.leader.core, &traj, 0) {
            Ok(crate::stl::Ext::Fin(v)) => &v < margin,
            Ok(crate::stl::Ext::NegInf) => true,
            _ => false,
        }
    }

    /// `Valid` when no response exists, the response HiGHS found otherwise.
    fn response_or_valid(&self, solved: &Solved, uf: &[Vec<Lin>]) -> EngineCheck {
        match &solved.status {
            MilpStatus::Infeasible | MilpStatus::EncodingInfeasible => EngineCheck::Valid,
            MilpStatus::Optimal => self.follower_of(uf, &solved.values),
            other => EngineCheck::Unknown(format!("HiGHS: {}", other.as_str())),
        }
    }

    /// A follower sequence from HiGHS' values: exact, clamped into U_F's box (HiGHS may
    /// overshoot a bound by its tolerance; a candidate must be a real follower sequence).
    fn follower_of(&self, uf: &[Vec<Lin>], values: &[f64]) -> EngineCheck {
        let set = &self.p.follower_set;
        let raw: Sequence = uf
            .iter()
            .map(|row| row.iter().map(|u| eval(u, values)).collect())
            .collect();
        let c = crate::cegis::clamp(set, &raw);
        if crate::dynamics::input_violation(set, &c).is_some() {
            EngineCheck::Unknown("the MILP counterexample violates U_F's linear constraints".into())
        } else {
            EngineCheck::Counterexample(c)
        }
    }

    /// A (successful, for the cooperative kind) admissible response under which `φL`
    /// itself fails: a feasibility MILP.
    fn boolean_counterexample(
        &mut self,
        plan: &Sequence,
        deadline: Option<Instant>,
    ) -> Result<EngineCheck, MilpError> {
        let p = self.p;
        let (mut m, mut enc, uf, play) = self.response_model(plan)?;
        let l = enc.formula(&mut m, 1, &play, p.leader.nnf.core(), 0, None);
        m.require(l, false);
        let solved = self.run(&m, &Lin::default(), deadline, "verification")?;
        Ok(self.response_or_valid(&solved, &uf))
    }
}
