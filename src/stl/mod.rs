//! Signal Temporal Logic: the located surface syntax ([`Formula`]), its parser and
//! printer, the resolution/desugaring pass to the core form ([`Core`]), negation normal
//! form ([`Nnf`]), and the exact Boolean and robustness semantics.
//!
//! Pipeline: text → [`parse`] → [`Formula`] (spans, region names, `in`, `→`, `↔`) →
//! [`resolve`] (regions inlined, variables indexed, sugar removed) → [`Core`] →
//! [`nnf`] → [`Nnf`] (negations only inside atoms, which is where they vanish:
//! `¬(μ ≥ 0) ≡ −μ > 0`).

mod ast;
pub mod blocks;
mod core;
pub mod explain;
mod grouped;
mod parser;
mod printer;
mod semantics;

pub use self::ast::{Cmp, Formula, Interval, Kind, LinExpr};
pub use self::core::{
    nnf, raised, resolve, Affine, Core, Memo, Nnf, ResolveError, ResolveErrorKind, Scope, Shared,
    MAX_EXPANDED,
};
pub use self::grouped::{atom_count, print_grouped, shorten};
pub use self::parser::{
    is_reserved, parse, parse_with, ParseError, ParseErrorKind, ParseWarning, ParseWarningKind,
    Parsed,
};
pub use self::printer::print;
pub use self::semantics::{robustness, robustness_signal, satisfied, Ext, TraceTooShort};
