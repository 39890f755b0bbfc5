//! The formula parser, printer, resolution against a problem's scope, NNF and the exact
//! semantics on a fixed trace. Any panic is a bug; errors are fine.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use stackstl::problem::Problem;
use stackstl::rational::int;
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
    if let Ok(f) = stl::parse(text) {
        // parse ∘ print is the identity on printed text
        let printed = stl::print(&f);
        let again = stl::parse(&printed).expect("printed formulas parse");
        assert_eq!(stl::print(&again), printed, "print is stable");
    }
    let p = problem();
    if let Ok(core) = p.formula(text) {
        let trace: Vec<Vec<_>> = (0..=p.horizon).map(|t| vec![int(t as i64), int(1)]).collect();
        let sat = stl::satisfied(&core, &trace, 0);
        let rho = stl::robustness(&core, &trace, 0);
        let _ = stl::nnf(&core);
        if let (Ok(s), Ok(stl::Ext::Fin(r))) = (sat, rho) {
            // ρ > 0 ⇒ satisfied, ρ < 0 ⇒ violated
            if r > int(0) {
                assert!(s, "positive robustness but violated");
            }
            if r < int(0) {
                assert!(!s, "negative robustness but satisfied");
            }
        }
    }
});
