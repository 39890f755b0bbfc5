//! The problem loader (TOML → validated Problem), then the exact simulation of the zero
//! plan against the fallback. Any panic is a bug; errors are fine.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stackstl::dynamics;
use stackstl::problem::Problem;
use stackstl::rational::int;
use stackstl::stl;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(p) = Problem::from_toml("fuzz.toml", text) else {
        return;
    };
    // keep each input cheap: the simulation is O(N·n²)
    if p.horizon * (p.n() + 1) > 2_000 {
        return;
    }
    let plan = vec![vec![int(0); p.leader_inputs.len()]; p.horizon];
    if let Ok(traj) = dynamics::simulate(&p, &plan, &p.fallback) {
        let _ = dynamics::state_violation(&p, &traj);
        let _ = stl::robustness(&p.leader.core, &traj, 0);
        let _ = stl::satisfied(&p.follower.core, &traj, 0);
    }
});
