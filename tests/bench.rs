//! `stackstl bench`: the JSON schema (snapshot, timings redacted), the Markdown table,
//! and bad arguments.

mod common;
use common::*;

#[test]
fn bench_json_schema_and_values() {
    let o = run(&[
        "bench",
        "problems/tiny/reach_1d.toml",
        "--engines",
        "cegis,milp,qe",
        "--runs",
        "1",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let rows: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        assert_eq!(r["verdict"], "antagonistic", "{r}");
        assert_eq!(r["margin"], "1");
        assert_eq!(r["exact_check"], "accepted");
        // cegis and qe prove the optimum: every engine's gap to the best proven bound is 0
        assert_eq!(r["gap"], "0", "{r}");
        assert!(r["min_s"].as_f64().unwrap() <= r["median_s"].as_f64().unwrap());
        // the CEGIS loop's engines record when their first plan was certified, which is
        // before their process ended; qe records none
        match r["engine"].as_str() {
            Some("qe") => assert!(r["first_certified_s"].is_null(), "{r}"),
            _ => assert!(
                r["first_certified_s"].as_f64().unwrap() <= r["median_s"].as_f64().unwrap(),
                "{r}"
            ),
        }
    }
    // the schema with the timings redacted (serde_json's arbitrary precision would show
    // through insta's JSON serializer, so the text is snapshotted)
    let mut shown = serde_json::Value::Array(rows.clone());
    for r in shown.as_array_mut().unwrap() {
        for k in ["median_s", "min_s", "max_s", "first_certified_s"] {
            if r[k].is_number() {
                r[k] = "[seconds]".into();
            }
        }
    }
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => true}, {
        insta::assert_snapshot!("bench_json", serde_json::to_string_pretty(&shown).unwrap());
    });
}

#[test]
fn bench_markdown_and_horizon_sweep() {
    let o = run(&[
        "bench",
        "problems/small/cooperative_1d.toml",
        "--engines",
        "cegis",
        "--runs",
        "1",
        "--horizon",
        "2,3",
        "--solution",
        "cooperative",
        "--max-iters",
        "5",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.starts_with("| problem | N | solution | engine |"),
        "{out}"
    );
    assert!(
        out.contains("| cooperative-1d | 2 | cooperative | cegis |"),
        "{out}"
    );
    assert!(
        out.contains("| cooperative-1d | 3 | cooperative | cegis |"),
        "{out}"
    );
}

#[test]
fn horizon_sweep_substitutes_n_in_a_family() {
    let o = run(&[
        "bench",
        "problems/scaling/pursuit_1d.toml",
        "--engines",
        "cegis,qe",
        "--runs",
        "1",
        "--horizon",
        "2,5",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let rows: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for (r, n) in rows.iter().zip([2, 2, 5, 5]) {
        assert_eq!(r["horizon"], n, "{r}");
        // the follower ends level with the leader, at most 1/2 ahead on the way: the
        // leader's worst case is 1/4 whatever the horizon (hand: x = 5/4, y >= x)
        assert_eq!(r["verdict"], "cooperative", "{r}");
        assert_eq!(r["margin"], "1/4", "{r}");
        assert_eq!(r["gap"], "0", "{r}");
    }
}

#[test]
fn bench_bad_arguments_are_exit_2() {
    for args in [
        &[
            "bench",
            "problems/tiny/reach_1d.toml",
            "--engines",
            "gurobi",
        ][..],
        &["bench", "no/such/file.toml"][..],
        &["bench", "problems/tiny/reach_1d.toml", "--solution", "both"][..],
    ] {
        let o = run(args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("error"), "{}", stderr(&o));
    }
}

/// A limit given to `bench` by option reaches every run it starts: far below what a
/// process holds, `--max-memory` stops case 1's run at once (`unknown`, no iteration),
/// where without it the run certifies its first plan.
#[test]
fn the_options_limits_reach_the_runs() {
    let args = |limit: Option<&'static str>| {
        let mut a: Vec<&'static str> = vec![];
        if let Some(l) = limit {
            a.extend(["--max-memory", l]);
        }
        a.extend([
            "bench",
            "problems/paper/double_integrator.toml",
            "--engines",
            "cegis",
            "--solution",
            "antagonistic",
            "--runs",
            "1",
            "--max-iters",
            "1",
            "--json",
        ]);
        a
    };
    let row = |o: &std::process::Output| {
        assert_eq!(code(o), 0, "{}", stderr(o));
        let rows: serde_json::Value = serde_json::from_str(&stdout(o)).unwrap();
        rows[0].clone()
    };
    // stopped as at a timeout (a row of no iteration), or ended at once in a phase that
    // cannot be interrupted (no certificate: bench names the run's note)
    let o = run(&args(Some("1K")));
    if code(&o) == 0 {
        let stopped = row(&o);
        assert_eq!(stopped["verdict"], "unknown", "{stopped}");
        assert_eq!(stopped["iterations"], 0, "{stopped}");
    } else {
        assert_eq!(code(&o), 2, "{}", stderr(&o));
        assert!(
            stderr(&o).contains("over its limit of 1 KiB (--max-memory)"),
            "{}",
            stderr(&o)
        );
    }
    let free = row(&run(&args(None)));
    assert_eq!(free["verdict"], "antagonistic", "{free}");
}
