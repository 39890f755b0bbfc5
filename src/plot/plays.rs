//! The plays a certificate's pictures draw: the leader's plan against each follower
//! sequence the certificate records, replayed exactly (and in `f64` for drawing).

use super::{f, PlotError};
use crate::certificate::{seq_in, CertVerdict, Certificate, Origin};
use crate::dynamics::{self, Sequence, Trajectory};
use crate::problem::Problem;

/// Which play of the certificate a trajectory is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    Witness,
    Refuting,
    Fallback,
    Worst,
    Counterexample,
    /// The closed loop's played trajectory (`stackstl mpc --svg`).
    Played,
    /// A closed-loop commitment's plan: the played past, then the commitment against
    /// the follower's chosen response (faded).
    Commitment,
}

impl Role {
    pub(super) fn class(self) -> &'static str {
        match self {
            Role::Witness => "witness",
            Role::Refuting => "refuting",
            Role::Fallback => "fallback",
            Role::Worst => "worst-case",
            Role::Counterexample => "counterexample",
            Role::Played => "played",
            Role::Commitment => "commitment",
        }
    }
    /// The legend's words; a cooperative plan's fallback play under `"when-played"` is
    /// marked as not played (it may leave X).
    pub(super) fn label(
        self,
        verdict: CertVerdict,
        when: crate::problem::FallbackAdmissibility,
    ) -> &'static str {
        match self {
            Role::Fallback
                if verdict == CertVerdict::Cooperative
                    && when == crate::problem::FallbackAdmissibility::WhenPlayed =>
            {
                "plan + follower fallback (not played: may leave X, fallback_admissibility = when-played)"
            }
            Role::Witness => "plan + follower witness (successful response)",
            Role::Refuting => "plan + refuting follower response",
            Role::Fallback if verdict == CertVerdict::Antagonistic => {
                "the play: plan + follower fallback (the follower cannot succeed)"
            }
            Role::Fallback => "plan + follower fallback",
            Role::Worst => "plan + worst-case best response",
            Role::Counterexample => "counterexamples (by iteration) vs the final plan",
            Role::Played => "the played trajectory (closed loop)",
            Role::Commitment => "each step's commitment against the follower's answer (by step)",
        }
    }
}

/// A play of given trajectory, drawn as `role` (tagged by `tag`).
pub(super) fn drawn(role: Role, tag: Option<String>, exact: Trajectory) -> Play {
    let traj = exact.iter().map(|x| x.iter().map(f).collect()).collect();
    Play {
        role,
        tag,
        follower: Sequence::new(),
        exact,
        traj,
    }
}

pub(super) struct Play {
    pub(super) role: Role,
    /// The iteration tag of a counterexample (`3`, or `c3` / `a3` under `auto`).
    pub(super) tag: Option<String>,
    pub(super) follower: Sequence,
    pub(super) exact: Trajectory,
    pub(super) traj: Vec<Vec<f64>>,
}

fn seq(s: &[Vec<String>], what: &str) -> Result<Sequence, PlotError> {
    seq_in(s).ok_or_else(|| PlotError::Certificate(format!("the {what} has a malformed number")))
}

/// The plan and every play of the certificate, most important first (the main play is
/// the refuting response, else the witness, else the fallback play).
pub(super) fn plays(p: &Problem, c: &Certificate) -> Result<Vec<Play>, PlotError> {
    let Some(plan) = &c.leader_plan else {
        return Ok(Vec::new());
    };
    let plan = seq(plan, "leader plan")?;
    let mut out: Vec<Play> = Vec::new();
    let mut add = |role: Role, tag: Option<String>, follower: Sequence| -> Result<(), PlotError> {
        if role != Role::Counterexample && out.iter().any(|q| q.follower == follower) {
            return Ok(());
        }
        let exact = dynamics::simulate(p, &plan, &follower)
            .map_err(|e| PlotError::Certificate(e.to_string()))?;
        let traj = exact.iter().map(|x| x.iter().map(f).collect()).collect();
        out.push(Play {
            role,
            tag,
            follower,
            exact,
            traj,
        });
        Ok(())
    };
    // A refuted certificate's witness, if any, is its refuting response: drawn as that.
    if let Some(w) = &c.counterexample {
        add(Role::Refuting, None, seq(w, "counterexample")?)?;
    }
    if let Some(w) = &c.follower_witness {
        add(Role::Witness, None, seq(w, "follower witness")?)?;
    }
    add(Role::Fallback, None, seq(&c.fallback, "fallback")?)?;
    if let Some(w) = c.worst_case.as_ref().and_then(|w| w.response.as_ref()) {
        add(Role::Worst, None, seq(w, "worst-case response")?)?;
    }
    let kind_of = |x: &crate::certificate::CounterexampleOut| match x.broke {
        Origin::Found(k, _) => Some(k.as_str()),
        Origin::InitialSample | Origin::Broke(_) => None,
    };
    let kinds: std::collections::BTreeSet<&str> =
        c.counterexamples.iter().filter_map(kind_of).collect();
    for x in &c.counterexamples {
        let tag = match kind_of(x) {
            Some(k) if kinds.len() > 1 => format!("{}{}", &k[..1], x.iteration),
            _ => x.iteration.to_string(),
        };
        add(
            Role::Counterexample,
            Some(tag),
            seq(&x.follower, "counterexample")?,
        )?;
    }
    Ok(out)
}
