//! Options that do nothing for the chosen engine (issue 22 item 8): when given on the
//! command line (not defaulted: clap's `value_source`), each is named in a warning on
//! stderr and the run goes on (docs/GUIDE.md "Options and engines"). A warning, not an
//! error: the run is what was asked for, the option just has no effect on it.

use clap::parser::ValueSource;
use clap::ArgMatches;

use crate::args::{Engine, Follower};

/// `synth` options of `--engine qe` only.
const QE_ONLY: &[&str] = &["qe_strategy", "precision", "portfolio"];
/// `synth` options of `--engine milp` only.
const MILP_ONLY: &[&str] = &[
    "big_m",
    "epsilon",
    "feasibility_tol",
    "mip_gap",
    "emit_mps",
    "repair",
];
/// `synth` options of the counterexample-guided loop (`cegis`, `milp`), not of `qe`.
const LOOP_ONLY: &[&str] = &[
    "seed",
    "samples",
    "max_iters",
    "patience",
    "no_incremental",
    "no_robust_step",
    "no_local_search",
    "no_tracking",
    "no_eager_kkt",
];

/// The warnings for `synth`'s matches: one per option given that the engine ignores.
pub(crate) fn synth_warnings(m: &ArgMatches) -> Vec<String> {
    let engine = m
        .get_one::<Engine>("engine")
        .copied()
        .unwrap_or(Engine::Cegis);
    let (name, ignored): (&str, Vec<(&str, &str)>) = match engine {
        Engine::Cegis => (
            "cegis",
            tagged(QE_ONLY, "--engine qe")
                .chain(tagged(MILP_ONLY, "--engine milp"))
                .collect(),
        ),
        Engine::Milp => ("milp", tagged(QE_ONLY, "--engine qe").collect()),
        Engine::Qe => (
            "qe",
            tagged(MILP_ONLY, "--engine milp")
                .chain(tagged(LOOP_ONLY, "--engine cegis and milp"))
                .collect(),
        ),
    };
    let given = |id: &str| m.value_source(id) == Some(ValueSource::CommandLine);
    let mut out: Vec<String> = ignored
        .into_iter()
        .filter(|(id, _)| given(id))
        .map(|(id, of)| {
            format!(
                "warning: --{} does nothing with --engine {name} (an option of {of}); ignored",
                id.replace('_', "-")
            )
        })
        .collect();
    // adversarial synthesis has one kind of plan: --solution picks among the rational kinds
    if given("solution")
        && matches!(
            m.get_one::<Follower>("follower"),
            Some(Follower::Adversarial)
        )
    {
        out.push(
            "warning: --solution does nothing with --follower adversarial (one kind of plan: robust against every follower); ignored"
                .into(),
        );
    }
    out
}

fn tagged<'a>(ids: &'a [&'a str], of: &'a str) -> impl Iterator<Item = (&'a str, &'a str)> {
    ids.iter().map(move |id| (*id, of))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::args::Cli;
    use clap::CommandFactory;

    fn warnings(args: &[&str]) -> Vec<String> {
        let m = Cli::command().try_get_matches_from(args).unwrap();
        match m.subcommand() {
            Some(("synth", s)) => synth_warnings(s),
            _ => unreachable!(),
        }
    }

    #[test]
    fn given_options_the_engine_ignores_are_named() {
        let w = warnings(&["stackstl", "synth", "p.toml", "--precision", "1/10"]);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("--precision does nothing with --engine cegis"));
        let w = warnings(&[
            "stackstl",
            "synth",
            "p.toml",
            "--engine",
            "qe",
            "--big-m",
            "9",
            "--no-robust-step",
            "--precision",
            "1/10",
        ]);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].contains("--big-m") && w[1].contains("--no-robust-step"),
            "{w:?}"
        );
        // defaults are not "given"; the engine's own options are not warned about
        assert!(warnings(&[
            "stackstl",
            "synth",
            "p.toml",
            "--engine",
            "milp",
            "--epsilon",
            "1e-5",
            "--max-iters",
            "3"
        ])
        .is_empty());
    }
}
