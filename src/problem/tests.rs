//! Unit tests of the problem model (the robustness cap), and case 1, the problem other
//! modules' unit tests load.

use std::path::Path;

use super::*;
use crate::rational::rat;
use crate::stl::nnf;

/// The paper's case 1 (`problems/paper/double_integrator.toml`), for unit tests.
pub(crate) fn case1() -> Problem {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper/double_integrator.toml"
    );
    Problem::load(Path::new(path)).expect("case 1 loads")
}

#[test]
fn robustness_cap_reads_intervals_as_half_widths() {
    let p = case1();
    // A1..A3 are 2 wide on both axes: ρ ≤ 1 (the atoms' own largest value on the
    // state box [0, 10] would allow 10)
    assert_eq!(p.robustness_cap(p.leader.nnf.core()), Some(rat(1, 1)));
    // B1's y range [6.5, 8] is the narrowest interval: 3/4
    assert_eq!(p.robustness_cap(p.follower.nnf.core()), Some(rat(3, 4)));
    // an atom alone, a disjunction (its widest branch), and an unbounded-above `True`
    let f = |s: &str| nnf(&p.formula(s).expect("parses"));
    assert_eq!(p.robustness_cap(f("x >= 4").core()), Some(rat(6, 1)));
    assert_eq!(
        p.robustness_cap(f("x in [1, 2] | G[0,3] y in [0, 4]").core()),
        Some(rat(2, 1))
    );
    assert_eq!(
        p.robustness_cap(f("x >= 4 & y <= 1").core()),
        Some(rat(1, 1))
    );
    assert_eq!(p.robustness_cap(f("true").core()), None);
    // the floor at 0: no trajectory in the box gets above −1, the cap says 0
    assert_eq!(p.robustness_cap(f("x >= 11").core()), Some(rat(0, 1)));
}

#[test]
fn robustness_cap_of_a_long_conjunction_is_its_least_atoms() {
    // the pairwise bound reads one atom per direction (the least constant): the same cap
    // as the two atoms that decide it, and quickly for thousands of atoms
    // (the core formula, not its NNF, which would already drop the dominated atoms)
    let p = case1();
    let f = |s: &str| p.formula(s).expect("parses");
    let long: Vec<String> = (0..3000).map(|i| format!("x >= {}", 1 + i % 7)).collect();
    let text = format!("{} & x <= 9 & x <= 8", long.join(" & "));
    assert_eq!(
        p.robustness_cap(&f(&text)),
        p.robustness_cap(&f("x >= 7 & x <= 8"))
    );
    assert_eq!(p.robustness_cap(&f(&text)), Some(rat(1, 2)));
}

/// Plain synthesis: no follower inputs and (written or not) a follower spec `true`; the
/// raised problem's leader robustness is the original's plus the shift.
#[test]
fn plain_problems_and_raised_leaders() {
    let text = |follower: &str| {
        format!(
            "name = \"p\"\nhorizon = 2\n[system]\nstate = [\"x\"]\nleader_inputs = [\"u\"]\nA = [[1]]\nB_leader = [[1]]\ninitial = [0]\n[bounds]\nstate = {{ x = [-3, 3] }}\nleader = {{ u = [-1, 1] }}\n[leader]\nspec = \"F[2,2] x >= 1\"\n{follower}"
        )
    };
    let load = |f: &str| Problem::from_toml("p.toml", &text(f)).expect("loads");
    let p = load("");
    assert!(p.is_plain());
    assert!(p.fallback.iter().all(|row| row.is_empty()) && p.fallback.len() == 2);
    assert!(load("[follower]\nspec = \"true\"\n").is_plain());
    assert!(!load("[follower]\nspec = \"F[1,1] x >= 0\"\n").is_plain());
    let up = p.with_leader_raised(&rat(5, 2));
    let trace = vec![vec![rat(0, 1)], vec![rat(1, 1)], vec![rat(2, 1)]];
    let rho = |q: &Problem| crate::stl::robustness(q.leader.nnf.core(), &trace, 0).unwrap();
    assert_eq!(rho(&p), crate::stl::Ext::Fin(rat(1, 1)));
    assert_eq!(rho(&up), crate::stl::Ext::Fin(rat(7, 2)));
    assert_eq!(
        crate::stl::robustness(&up.leader.core, &trace, 0).unwrap(),
        crate::stl::Ext::Fin(rat(7, 2))
    );
}

/// A table written only through its sub-tables (`[bounds.state]` with no `[bounds]`,
/// `[cost.effort]`) reads as its inline form; an error about the table as a whole points
/// at its first header.
#[test]
fn tables_written_as_sub_tables() {
    let head = "name = \"p\"\nhorizon = 2\n[system]\nstate = [\"x\"]\nleader_inputs = [\"u\"]\nA = [[1]]\nB_leader = [[1]]\ninitial = [0]\n[leader]\nspec = \"F[2,2] x >= 1\"\n";
    let inline = format!("{head}[bounds]\nstate = {{ x = [-3, 3] }}\nleader = {{ u = [-1, 1] }}\n[cost]\neffort = {{ weight = \"1/10\", norm = \"linf\" }}\n");
    let split = format!("{head}[bounds.state]\nx = [-3, 3]\n[bounds.leader]\nu = [-1, 1]\n[cost.effort]\nweight = \"1/10\"\nnorm = \"linf\"\n");
    let a = Problem::from_toml("a.toml", &inline).expect("inline tables load");
    let b = Problem::from_toml("b.toml", &split).expect("sub-tables load");
    assert_eq!(a.state_set, b.state_set);
    assert_eq!(a.leader_set, b.leader_set);
    assert_eq!(
        (a.cost.norm, &a.cost.effort_weight),
        (b.cost.norm, &b.cost.effort_weight)
    );
    assert_eq!(b.cost.norm, Norm::Linf);
    // a leader input without bounds: the error points at `bounds` in the first header
    let missing = split.replace("u = [-1, 1]\n", "");
    let e = Problem::from_toml("c.toml", &missing).expect_err("u needs bounds");
    let line = missing
        .lines()
        .position(|l| l.starts_with("[bounds.state]"))
        .unwrap()
        + 1;
    assert_eq!((e.at.line, e.at.column), (line, 2), "{e}");
}
