//! The plan and trace readers (JSON plans, CSV/JSON traces) against a fixed problem, then
//! the exact simulation / robustness of what they read. Any panic is a bug.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use stackstl::dynamics;
use stackstl::io;
use stackstl::problem::Problem;
use stackstl::stl;

fn problem() -> &'static Problem {
    static P: OnceLock<Problem> = OnceLock::new();
    P.get_or_init(|| {
        Problem::from_toml(
            "chase_2d.toml",
            include_str!("../../problems/small/chase_2d.toml"),
        )
        .expect("the fixture loads")
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = problem();
    if let Ok(plan) = io::plan_from_str("fuzz.json", text) {
        let uf = plan.follower.clone().unwrap_or_else(|| p.fallback.clone());
        if let Ok(traj) = dynamics::simulate(p, &plan.leader, &uf) {
            let _ = stl::robustness(&p.leader.core, &traj, 0);
        }
    }
    if let Ok(trace) = io::trace_from_str("fuzz.csv", text, p) {
        let _ = stl::robustness(&p.leader.core, &trace, 0);
        let _ = stl::satisfied(&p.follower.core, &trace, 0);
    }
});
