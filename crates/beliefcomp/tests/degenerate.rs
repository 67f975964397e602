//! `beliefcomp solve` and `evaluate` on degenerate models (issue 16): one
//! state, one action, all-zero rewards, discount 1 without terminal
//! states. Each gives a result with finite numbers or a clear error; never
//! NaN, a panic or a hang.

use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::scratch_file;

/// Runs `solve` with small settings; returns (success, stdout, stderr).
fn solve(file: &Path, extra: &[&str]) -> (bool, String, String) {
    let start = Instant::now();
    let file_arg = file.to_str().unwrap();
    let small = [
        "solve",
        file_arg,
        "--samples",
        "50",
        "--trials",
        "20",
        "--points",
        "50",
        "--json",
    ];
    let out = common::beliefcomp(&[&small[..], extra].concat());
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{file:?} {extra:?} hung"
    );
    let (ok, o, e) = common::outcome(&out);
    assert!(!e.contains("panicked"), "{e}");
    (ok, o, e)
}

/// A success prints finite numbers only; a failure says why in a sentence.
fn result_or_clear_error(name: &str, (ok, stdout, stderr): (bool, String, String)) {
    if ok {
        assert!(
            !stdout.contains("NaN") && !stdout.contains("inf"),
            "{name}: {stdout}"
        );
        let json: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON object");
        let value = json["planned_value"]
            .as_f64()
            .or(json["mean_reward"].as_f64());
        assert!(value.is_some_and(f64::is_finite), "{name}: {json}");
    } else {
        assert!(
            stderr.starts_with("error: ") && stderr.len() > 30,
            "{name}: {stderr}"
        );
        assert!(!stderr.contains("NaN"), "{name}: {stderr}");
    }
}

const ONE_STATE: &str = "discount: 0.95\nvalues: reward\nstates: 1\nactions: 2\nobservations: 1\n\
    T: * identity\nO: * uniform\nR: 0 : * : * : * 1\n";

const ONE_ACTION_ZERO_REWARD_UNDISCOUNTED: &str = "discount: 1\nvalues: reward\nstates: 3\n\
    actions: 1\nobservations: 2\nT: 0\n0 1 0\n0 0 1\n1 0 0\nO: 0 uniform\n";

#[test]
fn one_state_is_a_clear_error_for_every_compressor() {
    let file = scratch_file("one-state.pomdp", ONE_STATE);
    for compressor in ["none", "epca", "pca"] {
        let (ok, _, err) = solve(&file, &["--compressor", compressor]);
        assert!(!ok, "{compressor}");
        assert!(
            err.contains("has one state: every belief is the same point mass"),
            "{compressor}: {err}"
        );
    }
}

#[test]
fn one_action_zero_rewards_and_discount_1_without_terminals_give_a_result() {
    // No reset, no terminal state, γ = 1: every value is 0 (all rewards
    // zero), so value iteration converges at once; the evaluation runs to
    // the horizon with return 0.
    let file = scratch_file("cycle.pomdp", ONE_ACTION_ZERO_REWARD_UNDISCOUNTED);
    for compressor in ["none", "epca", "pca"] {
        let run = solve(&file, &["--compressor", compressor, "--horizon", "50"]);
        result_or_clear_error(compressor, run.clone());
        if run.0 {
            let json: serde_json::Value = serde_json::from_str(&run.1).unwrap();
            assert_eq!(
                json["mean_reward"].as_f64(),
                Some(0.0),
                "{compressor}: {json}"
            );
        }
    }
}

#[test]
fn discount_1_with_a_reward_cycle_is_reported_unbounded_not_looped() {
    // The same cycle paying +1 a step: values grow without bound.
    let text = format!("{ONE_ACTION_ZERO_REWARD_UNDISCOUNTED}R: 0 : * : * : * 1\n");
    let file = scratch_file("paying-cycle.pomdp", &text);
    let (ok, _, err) = solve(&file, &["--compressor", "none", "--horizon", "50"]);
    assert!(!ok);
    assert!(
        err.contains("grow without bound") || err.contains("unbounded"),
        "{err}"
    );
    assert!(err.len() < 2000, "{err}");
}

#[test]
fn tiger_with_all_rewards_zero_gives_zero() {
    let tiger = std::fs::read_to_string(common::TIGER).unwrap();
    let zero: String = tiger
        .lines()
        .filter(|l| !l.starts_with("R:"))
        .map(|l| format!("{l}\n"))
        .collect();
    let file = scratch_file("zero-tiger.pomdp", &zero);
    for compressor in ["none", "epca"] {
        let run = solve(&file, &["--compressor", compressor]);
        assert!(run.0, "{compressor}: {}", run.2);
        result_or_clear_error(compressor, run.clone());
        let json: serde_json::Value = serde_json::from_str(&run.1).unwrap();
        assert_eq!(json["mean_reward"].as_f64(), Some(0.0), "{json}");
    }
}
