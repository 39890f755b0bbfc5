//! `stackstl mpc`, the closed loop (docs/DESIGN.md §9): hand-checked runs (the files'
//! descriptions derive every figure), every commitment's certificate re-checked by
//! `verify`, the warm start's claim as a property (the certified margin never falls
//! while the follower plays best responses), deviations named, bad input exit 2.

mod common;

use common::*;
use serde_json::Value;

/// Runs `mpc PROBLEM ARGS --out DIR` and returns the run's `mpc.json` and the output.
fn mpc(problem: &str, args: &[&str]) -> (Value, std::process::Output, tempfile::TempDir) {
    let dir = tmp();
    let out = dir.path().join("run");
    let out = out.to_str().expect("utf-8 path");
    let mut all = vec!["mpc", problem, "--out", out, "-q"];
    all.extend_from_slice(args);
    let o = run(&all);
    let doc = json(&format!("{out}/mpc.json"));
    (doc, o, dir)
}

fn strs(v: &Value) -> Vec<String> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_str().map_or_else(|| x.to_string(), str::to_string))
        .collect()
}

fn margins(doc: &Value) -> Vec<String> {
    doc["steps"]
        .as_array()
        .expect("steps")
        .iter()
        .map(|s| s["margin"].as_str().expect("a margin").to_string())
        .collect()
}

fn rat(s: &str) -> (i128, i128) {
    match s.split_once('/') {
        Some((a, b)) => (a.parse().unwrap(), b.parse().unwrap()),
        None => (s.parse().unwrap(), 1),
    }
}

/// `a <= b` for exact `p/q` strings.
fn le(a: &str, b: &str) -> bool {
    let ((p, q), (r, s)) = (rat(a), rat(b));
    p * s <= r * q
}

/// Every commitment's certificate passes `verify` (its step's problem file found by the
/// recorded path).
fn all_verify(doc: &Value) {
    for s in doc["steps"].as_array().expect("steps") {
        if let Some(c) = s["certificate"].as_str() {
            assert_verifies(c);
        }
    }
}

#[test]
fn worst_follower_closed_loop_gains_exactly_one() {
    let (doc, o, _d) = mpc("problems/tiny/mpc_1d.toml", &[]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert_eq!(doc["format"], "stackstl-mpc/1");
    assert_eq!(doc["policy"], "worst");
    assert_eq!(margins(&doc), ["1", "2"]);
    assert_eq!(doc["open_loop_margin"], "1");
    assert_eq!(doc["played"]["leader_robustness"], "2");
    assert_eq!(doc["played"]["leader_satisfied"], true);
    assert_eq!(doc["stop"]["status"], "completed");
    // the first commitment is (0, 0); the worst answer's push s is cancelled at step 1
    assert_eq!(
        doc["steps"][0]["commitment"],
        serde_json::json!([["0"], ["0"]])
    );
    let s = rat(&strs(&doc["follower_inputs"][0])[0]).0;
    assert!(s == 1 || s == -1);
    assert_eq!(strs(&doc["leader_inputs"][1]), [(-s).to_string()]);
    // the tail (0) judged in step 1's game: certified, margin 1, not kept
    let w = &doc["steps"][1]["warm_start"];
    assert_eq!(
        (
            w["verdict"].as_str(),
            w["margin"].as_str(),
            w["kept"].as_bool()
        ),
        (Some("cooperative"), Some("1"), Some(false))
    );
    assert_eq!(doc["commitments"].as_array().map(Vec::len), Some(2));
    all_verify(&doc);
    // the step's problem: horizon 1, x[1] as the initial state, the specs shifted
    let step1 = doc["steps"][1]["problem"].as_str().expect("a path");
    let text = std::fs::read_to_string(step1).expect("the step's problem file");
    assert!(text.contains("horizon = 1"), "{text}");
    assert!(text.contains(&format!("initial = [\"{s}\"]")), "{text}");
    assert!(
        text.contains("spec = \"G[1,1] (x >= -3 & -x >= -3)\""),
        "{text}"
    );
    let human = stdout(&run(&[
        "mpc",
        "problems/tiny/mpc_1d.toml",
        "--out",
        &format!("{}/h", _d.path().display()),
    ]));
    assert!(
        human.contains("the closed loop gains 1 (≈ 1.000000)"),
        "{human}"
    );
}

/// The warm start's claim (§9), on random best responses: the certified margin never
/// falls, the played leader robustness is at least the last certified margin, the
/// follower meets its task, no deviation is reported, every certificate verifies.
#[test]
fn random_best_responses_never_lower_the_certified_margin() {
    for seed in ["0", "1", "2", "3"] {
        let (doc, o, _d) = mpc(
            "problems/tiny/mpc_follow_1d.toml",
            &[
                "--solution",
                "cooperative",
                "--follower-policy",
                "random",
                "--seed",
                seed,
            ],
        );
        assert_eq!(code(&o), 0, "seed {seed}: {}", ctx(&o));
        let m = margins(&doc);
        assert_eq!(m.len(), 3);
        for w in m.windows(2) {
            assert!(le(&w[0], &w[1]), "seed {seed}: the margin fell: {m:?}");
        }
        let played = doc["played"]["leader_robustness"].as_str().expect("finite");
        assert!(
            le(m.last().unwrap(), played),
            "seed {seed}: played {played} < {m:?}"
        );
        assert_eq!(doc["played"]["follower_satisfied"], true, "seed {seed}");
        for s in doc["steps"].as_array().unwrap() {
            assert!(s["deviation"].is_null(), "seed {seed}: {s}");
        }
        all_verify(&doc);
    }
}

#[test]
fn a_replayed_follower_that_deviates_is_named() {
    let (doc, o, _d) = mpc(
        "problems/tiny/mpc_deviation_1d.toml",
        &[
            "--follower-policy",
            "replay",
            "problems/tiny/mpc_deviation_1d.follower.json",
        ],
    );
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert_eq!(margins(&doc), ["4", "3"]);
    assert_eq!(doc["played"]["leader_robustness"], "2");
    assert_eq!(doc["states"], serde_json::json!([["0"], ["0"], ["0"]]));
    let d0 = doc["steps"][0]["deviation"]
        .as_str()
        .expect("a deviation at step 0");
    assert!(
        d0.contains("best response is the fallback uF[0] = (0), but it played (1)"),
        "{d0}"
    );
    assert!(doc["steps"][1]["deviation"].is_string());
    assert_eq!(doc["steps"][1]["warm_start"]["kept"], true);
    all_verify(&doc);
}

#[test]
fn adversarial_policy_and_picture() {
    let dir = tmp();
    let svg = dir.path().join("loop.svg");
    let (doc, o, _d) = mpc(
        "problems/tiny/mpc_1d.toml",
        &[
            "--follower-policy",
            "adversarial",
            "--svg",
            svg.to_str().unwrap(),
        ],
    );
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert_eq!(doc["policy"], "adversarial");
    // every follower sequence is a best response here: the same figures as `worst`
    assert_eq!(margins(&doc), ["1", "2"]);
    let picture = std::fs::read_to_string(&svg).expect("the picture");
    assert!(
        picture.contains("class=\"trajectory played\""),
        "no played line"
    );
    assert!(
        picture.contains("class=\"trajectory commitment\""),
        "no commitment line"
    );
    assert!(picture.contains("closed loop, follower policy adversarial"));
    // `plot` draws the recorded run the same way
    let again = dir.path().join("again.svg");
    let run_json = format!("{}/run/mpc.json", _d.path().display());
    let o = run(&["plot", &run_json, "-o", again.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let drawn = std::fs::read_to_string(&again).expect("the picture");
    assert!(drawn.contains("class=\"trajectory played\""));
    let broken = write(
        dir.path(),
        "broken.json",
        "{\"format\": \"stackstl-mpc/1\"}",
    );
    let o = run(&["plot", &broken, "-o", again.to_str().unwrap()]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("no commitment"), "{}", ctx(&o));
}

#[test]
fn bad_policies_are_usage_errors() {
    let dir = tmp();
    let out = dir.path().join("o");
    let out = out.to_str().unwrap();
    for (args, says) in [
        (
            vec!["--follower-policy", "sometimes"],
            "unknown --follower-policy `sometimes`",
        ),
        (vec!["--follower-policy", "replay"], "needs the file"),
        (
            vec!["--follower-policy", "replay", "no/such/file.json"],
            "no/such/file.json",
        ),
    ] {
        let mut all = vec!["mpc", "problems/tiny/mpc_1d.toml", "--out", out];
        all.extend(args);
        let o = run(&all);
        assert_eq!(code(&o), 2, "{}", ctx(&o));
        assert!(stderr(&o).contains(says), "{}", ctx(&o));
    }
    // a recorded sequence of the wrong length
    let f = write(dir.path(), "short.json", "{\"follower\": [[1]]}");
    let o = run(&[
        "mpc",
        "problems/tiny/mpc_1d.toml",
        "--out",
        out,
        "--follower-policy",
        "replay",
        &f,
    ]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("must have 2 steps"), "{}", ctx(&o));
}

/// Every engine commits to the same certified margins on the hand-checked run.
#[test]
fn every_engine_gives_the_hand_checked_margins() {
    for engine in ["qe", "milp"] {
        let (doc, o, _d) = mpc("problems/tiny/mpc_1d.toml", &["--engine", engine]);
        assert_eq!(code(&o), 0, "{engine}: {}", ctx(&o));
        assert_eq!(margins(&doc), ["1", "2"], "{engine}");
        assert_eq!(doc["played"]["leader_robustness"], "2", "{engine}");
        all_verify(&doc);
    }
}

/// Once every window of the leader's spec has closed, the last commitment plays on (no
/// step game is made); a problem without a follower runs as plain synthesis.
#[test]
fn decided_leader_and_plain_problems() {
    let dir = tmp();
    let text = std::fs::read_to_string("problems/tiny/mpc_1d.toml")
        .unwrap()
        .replace("horizon = 2", "horizon = 3")
        .replace(
            "spec = \"G[2,2] x in [-3, 3]\"",
            "spec = \"G[1,1] x in [-3, 3]\"",
        );
    let f = write(dir.path(), "decided.toml", &text);
    let (doc, o, _d) = mpc(&f, &[]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let steps = doc["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 3);
    assert!(steps[2]["certificate"].is_null() && steps[2]["margin"].is_null());
    assert_eq!(doc["states"].as_array().map(Vec::len), Some(4));
    all_verify(&doc);
    let (doc, o, _d) = mpc("problems/plain/bound_1d.toml", &[]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert_eq!(doc["played"]["follower_robustness"], "inf");
    all_verify(&doc);
}

/// Once the leader's spec is decided, the last commitment plays on with the rest of the
/// response to it, step by step (two decided steps here: the response's third and
/// fourth inputs, not its second again); hand-checked in the file's description.
#[test]
fn a_decided_leader_plays_the_rest_of_its_last_response() {
    for policy in ["worst", "random"] {
        let (doc, o, _d) = mpc(
            "problems/tiny/mpc_decided_1d.toml",
            &["--follower-policy", policy],
        );
        assert_eq!(code(&o), 0, "{policy}: {}", ctx(&o));
        let steps = doc["steps"].as_array().unwrap();
        assert_eq!(
            (steps[0]["margin"].as_str(), steps[1]["margin"].as_str()),
            (Some("4"), Some("4"))
        );
        assert!(steps[2]["margin"].is_null() && steps[3]["margin"].is_null());
        let played: Vec<String> = (0..4)
            .map(|t| strs(&doc["follower_inputs"][t])[0].clone())
            .collect();
        assert_eq!(played, ["1", "0", "-1", "1"], "{policy}");
        let states: Vec<String> = (0..5).map(|t| strs(&doc["states"][t])[0].clone()).collect();
        assert_eq!(states, ["0", "1", "1", "0", "1"], "{policy}");
        assert_eq!(doc["played"]["leader_robustness"], "4");
        assert_eq!(doc["played"]["follower_robustness"], "0");
        assert_eq!(doc["played"]["follower_satisfied"], true);
        for s in doc["steps"].as_array().unwrap() {
            assert!(s["deviation"].is_null(), "{policy}: {s}");
        }
        all_verify(&doc);
    }
}

/// A step's problem file keeps every number as written: a TOML float with more digits
/// than a double holds is read exactly in every step's game, and the played states are
/// stepped with the exact dynamics.
#[test]
fn step_games_keep_the_numbers_as_written() {
    let dir = tmp();
    let text = std::fs::read_to_string("problems/tiny/mpc_1d.toml")
        .unwrap()
        .replace("B_leader = [[1]]", "B_leader = [[1.00000000000000000001]]");
    let f = write(dir.path(), "long_float.toml", &text);
    let (doc, o, _d) = mpc(&f, &[]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    let step1 = doc["steps"][1]["problem"].as_str().unwrap();
    let game = std::fs::read_to_string(step1).unwrap();
    assert!(
        game.contains("B_leader = [[1.00000000000000000001]]"),
        "{game}"
    );
    // the leader cancels the follower's push exactly: uL[1] = -s / (1 + 10^-20)
    let s = strs(&doc["follower_inputs"][0])[0].clone();
    let u = strs(&doc["leader_inputs"][1])[0].clone();
    let want = format!(
        "{}100000000000000000000/100000000000000000001",
        if s == "1" { "-" } else { "" }
    );
    assert_eq!(u, want);
    assert_eq!(doc["played"]["leader_robustness"], "2");
    all_verify(&doc);
}

/// A replayed follower input outside U_F is bad input; a replay that drives the state
/// out of X ends the run there (exit 1, stop `left-states`, the record written); the
/// record's file is checked before the run; files of an earlier run are removed.
#[test]
fn replays_outside_the_game_and_the_output_folder() {
    let dir = tmp();
    let out = dir.path().join("o");
    let out_s = out.to_str().unwrap();
    let big = write(dir.path(), "big.json", "{\"follower\": [[5], [1]]}");
    let o = run(&[
        "mpc",
        "problems/tiny/mpc_1d.toml",
        "--out",
        out_s,
        "--follower-policy",
        "replay",
        &big,
    ]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(
        stderr(&o).contains("uF[0] = (5), is outside the follower's input set U_F"),
        "{}",
        ctx(&o)
    );
    // X = [-1/2, 10]: the replayed uF[0] = -1 leaves it at t = 1
    let text = std::fs::read_to_string("problems/tiny/mpc_1d.toml")
        .unwrap()
        .replace("x = [-10, 10]", "x = [\"-1/2\", 10]");
    let f = write(dir.path(), "narrow.toml", &text);
    let away = write(dir.path(), "away.json", "{\"follower\": [[-1], [0]]}");
    let (doc, o, _d) = mpc(&f, &["--follower-policy", "replay", &away]);
    assert_eq!(code(&o), 1, "{}", ctx(&o));
    assert_eq!(doc["stop"]["status"], "left-states");
    assert_eq!(doc["stop"]["step"], 1);
    assert!(doc["played"].is_null());
    assert!(
        stdout(&o).contains("x[1] = (-1) is outside the state set X"),
        "{}",
        ctx(&o)
    );
    // an earlier run's step files are removed; the record's path checked first
    std::fs::create_dir_all(&out).unwrap();
    let stale = write(&out, "step-009.toml", "stale");
    let o = run(&["mpc", "problems/tiny/mpc_1d.toml", "--out", out_s, "-q"]);
    assert_eq!(code(&o), 0, "{}", ctx(&o));
    assert!(!std::path::Path::new(&stale).exists());
    assert!(out.join("step-001.toml").exists());
    std::fs::remove_file(out.join("mpc.json")).unwrap();
    std::fs::create_dir(out.join("mpc.json")).unwrap();
    let o = run(&["mpc", "problems/tiny/mpc_1d.toml", "--out", out_s, "-q"]);
    assert_eq!(code(&o), 2, "{}", ctx(&o));
    assert!(stderr(&o).contains("nothing was run"), "{}", ctx(&o));
}
