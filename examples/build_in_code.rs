//! A problem built in Rust code (no problem file), synthesized, checked and verified.
//!
//! ```sh
//! cargo run --release --example build_in_code            # prints the result
//! cargo run --release --example build_in_code -- out.svg # and draws it
//! ```
//!
//! The leader moves `x`, the follower moves `y` (steps of at most 1, both start at 0,
//! horizon 4). The follower wants to reach `y ≥ 2` without ever getting more than 1 ahead
//! of the leader (`y ≤ x + 1`), so it can only succeed if the leader goes ahead; the
//! leader wants to end in `Meet = x ∈ [2, 4] ∧ y ≥ 1`, which the fallback (`y` stays 0)
//! misses. So only a cooperative plan exists: the leader walks to `x = 3`, every
//! successful response ends at `y ≥ 2`, and the certified worst-case robustness is 1
//! (effort 3, cost `3/100 − 1`), proven optimal.

use std::process::ExitCode;

use stackstl::certificate;
use stackstl::game::{CheckOptions, Checker};
use stackstl::problem::{Norm, ProblemBuilder};
use stackstl::rational::{format_rational, int, rat};
use stackstl::synth::{self, LoopOptions, SynthOptions};
use stackstl::verify::{self, VerifyOptions};
use stackstl::{plot, report};

fn main() -> ExitCode {
    let problem = ProblemBuilder::new("escort-2d", 4)
        .description("built in code: examples/build_in_code.rs")
        .state(["x", "y"])
        .leader_inputs(["uL"])
        .follower_inputs(["uF"])
        .a(vec![vec![int(1), int(0)], vec![int(0), int(1)]])
        .b_leader(vec![vec![int(1)], vec![int(0)]])
        .b_follower(vec![vec![int(0)], vec![int(1)]])
        .initial(vec![int(0), int(0)])
        .state_bound("x", int(-5), int(5))
        .state_bound("y", int(-5), int(5))
        .leader_bound("uL", int(-1), int(1))
        .follower_bound("uF", int(-1), int(1))
        .region("Meet", "x in [2, 4] & y >= 1")
        .leader_spec("F[4,4] Meet")
        .follower_spec("G[0,4] y <= x + 1 & F[4,4] y >= 2")
        .effort(rat(1, 100), Norm::L1)
        .build();
    let p = match problem {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };

    // Synthesize both kinds (like `stackstl synth --solution auto --max-iters 20`).
    let opts = SynthOptions {
        loop_options: LoopOptions {
            max_iters: 20,
            ..LoopOptions::default()
        },
        ..SynthOptions::default()
    };
    let run = match synth::run(&p, &opts, |_| {}) {
        Ok(run) => run,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let cert = certificate::from_run(&p, &run);
    print!(
        "{}",
        report::synth_summary(&p, &cert, &run, report::PlanFormat::Table)
    );

    // Check the plan again with the exact checker, and re-check the certificate with the
    // independent verifier.
    let Some(plan) = run
        .chosen()
        .and_then(|k| k.best())
        .map(|b| b.leader.clone())
    else {
        println!("no certified plan");
        return ExitCode::from(1);
    };
    let checked = Checker::new(&p)
        .check(&plan, &CheckOptions::default())
        .expect("the plan has the problem's shape");
    let worst = checked.worst_case.as_ref().map(|w| &w.leader_robustness);
    println!(
        "check: {} (worst-case leader robustness {})",
        checked.verdict.as_str(),
        worst.map_or("-".into(), format_rational)
    );
    let v = verify::verify(&p, &cert, &VerifyOptions::default());
    print!("{}", report::verification_summary(&v));

    if let Some(path) = std::env::args().nth(1) {
        match plot::trajectories_svg(&p, &cert, &plot::PlotOptions::default()) {
            Ok(svg) => {
                if let Err(e) = std::fs::write(&path, svg) {
                    eprintln!("error: cannot write {path}: {e}");
                    return ExitCode::from(2);
                }
                println!("plot: {path}");
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    if v.accepted() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
