//! The plays of a certificate's plan, written out for its readers: for each follower
//! sequence the certificate names (the worst-case response, the counterexample, the
//! witness, the fallback), the follower's inputs and the exact states they give. They add
//! no claim: `verify` replays each and compares.

use serde::{Deserialize, Serialize};

use super::{seq_in, seq_out, Certificate};
use crate::dynamics;
use crate::problem::Problem;

/// Which of the certificate's follower sequences a play is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlayName {
    /// A successful response that breaks the leader spec (a refuted plan).
    Counterexample,
    /// The best response attaining the worst case.
    WorstCase,
    /// A successful response (the cooperative witness).
    Witness,
    /// The follower's fallback inputs.
    Fallback,
}

impl PlayName {
    /// The name as written in certificates and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            PlayName::Counterexample => "counterexample",
            PlayName::WorstCase => "worst-case",
            PlayName::Witness => "witness",
            PlayName::Fallback => "fallback",
        }
    }
    /// Every name, in the order a certificate lists its plays.
    pub const ALL: [PlayName; 4] = [
        PlayName::Counterexample,
        PlayName::WorstCase,
        PlayName::Witness,
        PlayName::Fallback,
    ];
}

/// One play: the follower's inputs and the states `x[0..=N]`, exact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlayOut {
    /// Which sequence it is.
    pub play: PlayName,
    /// `uF[0..N]`.
    pub follower: Vec<Vec<String>>,
    /// `x[0..=N]`.
    pub states: Vec<Vec<String>>,
}

/// The follower sequence a certificate records under `name`, as written.
pub fn recorded(c: &Certificate, name: PlayName) -> Option<&Vec<Vec<String>>> {
    match name {
        PlayName::Counterexample => c.counterexample.as_ref(),
        PlayName::WorstCase => c.worst_case.as_ref().and_then(|w| w.response.as_ref()),
        PlayName::Witness => c.follower_witness.as_ref(),
        PlayName::Fallback => Some(&c.fallback),
    }
}

/// The play the verdict rests on: an antagonistic plan's fallback (its worst case), else
/// the first (a refuted plan's counterexample, a certified plan's worst response).
pub fn deciding_play(c: &Certificate) -> Option<&PlayOut> {
    let fallback = c.plays.iter().find(|p| p.play == PlayName::Fallback);
    match c.verdict {
        super::CertVerdict::Antagonistic => fallback.or(c.plays.first()),
        _ => c.plays.first(),
    }
}

/// Every play of the certificate's plan (none without a plan).
pub fn plays(p: &Problem, c: &Certificate) -> Vec<PlayOut> {
    let Some(plan) = c.leader_plan.as_deref().and_then(seq_in) else {
        return Vec::new();
    };
    PlayName::ALL
        .iter()
        .filter_map(|&name| {
            let uf = seq_in(recorded(c, name)?)?;
            let states = dynamics::simulate(p, &plan, &uf).ok()?;
            Some(PlayOut {
                play: name,
                follower: seq_out(&uf),
                states: seq_out(&states),
            })
        })
        .collect()
}
