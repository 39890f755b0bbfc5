//! The problem file's TOML shape, as read (with spans), before validation.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(super) enum RawNum {
    Int(i64),
    /// The value is re-read from the source text (exactly), not taken from this f64.
    Float(#[allow(dead_code)] f64),
    Str(String),
}

pub(super) type SNum = Spanned<RawNum>;
pub(super) type SVec = Spanned<Vec<SNum>>;
pub(super) type SMat = Spanned<Vec<SVec>>;
pub(super) type SNames = Spanned<Vec<Spanned<String>>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawProblem {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) description: String,
    pub(super) horizon: Spanned<i64>,
    pub(super) system: RawSystem,
    /// Not `Spanned`: toml's spans fail on a table defined only by its sub-tables
    /// (`[bounds.state]` with no `[bounds]`); its span is found in the text instead.
    pub(super) bounds: RawBounds,
    #[serde(default)]
    pub(super) regions: BTreeMap<String, Spanned<String>>,
    pub(super) leader: RawSpec,
    /// Optional: without it the follower's spec is `true` (plain synthesis, with no
    /// follower inputs; docs/DECISIONS.md "Plain synthesis").
    #[serde(default = "no_follower")]
    pub(super) follower: RawFollower,
    pub(super) cost: Option<RawCost>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub(super) struct RawSystem {
    pub(super) state: SNames,
    pub(super) leader_inputs: SNames,
    #[serde(default = "empty_names")]
    pub(super) follower_inputs: SNames,
    pub(super) A: SMat,
    pub(super) B_leader: SMat,
    pub(super) B_follower: Option<SMat>,
    pub(super) c: Option<SVec>,
    pub(super) initial: SVec,
}

fn empty_names() -> SNames {
    Spanned::new(0..0, Vec::new())
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBounds {
    #[serde(default)]
    pub(super) state: BTreeMap<String, SVec>,
    #[serde(default)]
    pub(super) leader: BTreeMap<String, SVec>,
    #[serde(default)]
    pub(super) follower: BTreeMap<String, SVec>,
    #[serde(default)]
    pub(super) state_constraints: Vec<Spanned<String>>,
    #[serde(default)]
    pub(super) leader_constraints: Vec<Spanned<String>>,
    #[serde(default)]
    pub(super) follower_constraints: Vec<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpec {
    pub(super) spec: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFollower {
    pub(super) spec: Spanned<String>,
    /// `"zero"` or a list of steps; read from a plain TOML value (spans cannot be
    /// kept inside an untagged enum), see
    /// [`Ctx::fallback_num`](super::context::Ctx::fallback_num).
    pub(super) fallback: Option<Spanned<toml::Value>>,
    /// `"always"` (default) or `"when-played"`.
    pub(super) fallback_admissibility: Option<Spanned<String>>,
}

/// The `[follower]` table a problem without one stands for: spec `true`, the zero
/// fallback; its spec's empty span at 0 tells it from a written one
/// ([`RawFollower::is_written`]).
fn no_follower() -> RawFollower {
    RawFollower {
        spec: Spanned::new(0..0, "true".to_string()),
        fallback: None,
        fallback_admissibility: None,
    }
}

impl RawFollower {
    /// Whether the file has a `[follower]` table (a written spec has a non-empty span).
    pub(super) fn is_written(&self) -> bool {
        self.spec.span() != (0..0)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCost {
    pub(super) effort: Option<RawEffort>,
    pub(super) robustness_weight: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEffort {
    pub(super) weight: SNum,
    #[serde(default = "default_norm")]
    pub(super) norm: Spanned<String>,
}

fn default_norm() -> Spanned<String> {
    Spanned::new(0..0, "l1".to_string())
}
