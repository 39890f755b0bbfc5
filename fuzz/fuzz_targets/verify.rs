//! The certificate verifier: JSON text → Certificate → `verify` against a small problem
//! (chase_2d), with a short solver timeout. Any panic is a bug, and so is acceptance of
//! a certificate whose verdict the problem contradicts (chase_2d has a cooperative plan
//! and no antagonistic or adversarial one).
#![no_main]

use std::sync::OnceLock;
use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use stackstl::certificate::Certificate;
use stackstl::problem::Problem;
use stackstl::verify::{self, VerifyOptions};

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
    let Ok(cert) = serde_json::from_str::<Certificate>(text) else {
        return;
    };
    let p = problem();
    let opts = VerifyOptions {
        timeout: Some(Duration::from_millis(500)),
        ..VerifyOptions::default()
    };
    let v = verify::verify(p, &cert, &opts);
    if v.accepted() {
        // chase_2d: every follower sequence can succeed, and uF = 0 breaks the leader
        assert!(
            !matches!(v.verdict.as_str(), "antagonistic" | "adversarial"),
            "verify accepted an impossible `{}` certificate",
            v.verdict
        );
        // a no-plan answer is true only of the antagonistic and adversarial kinds
        if v.verdict.as_str() == "no-plan" {
            assert!(
                cert.follower_model == stackstl::game::FollowerModel::Adversarial
                    || cert.solution.as_deref() == Some("antagonistic"),
                "verify accepted a false no-plan certificate"
            );
        }
    }
});
