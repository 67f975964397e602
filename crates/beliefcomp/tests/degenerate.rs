//! `beliefcomp solve` and `evaluate` on degenerate models (issue 16): one
//! state, one action, all-zero rewards, discount 1 without terminal
//! states. Each gives a result with finite numbers or a clear error; never
//! NaN, a panic or a hang.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

fn model(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("beliefcomp-degenerate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `solve` with small settings; returns (success, stdout, stderr).
fn solve(file: &PathBuf, extra: &[&str]) -> (bool, String, String) {
    let start = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_beliefcomp"))
        .arg("solve")
        .arg(file)
        .args([
            "--samples",
            "50",
            "--trials",
            "20",
            "--points",
            "50",
            "--json",
        ])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{file:?} {extra:?} hung"
    );
    let (o, e) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(!e.contains("panicked"), "{e}");
    (out.status.success(), o, e)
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
    let file = model("one-state.pomdp", ONE_STATE);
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
    let file = model("cycle.pomdp", ONE_ACTION_ZERO_REWARD_UNDISCOUNTED);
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
    let file = model("paying-cycle.pomdp", &text);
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
    let tiger = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/tiger.pomdp"
    ))
    .unwrap();
    let zero: String = tiger
        .lines()
        .filter(|l| !l.starts_with("R:"))
        .map(|l| format!("{l}\n"))
        .collect();
    let file = model("zero-tiger.pomdp", &zero);
    for compressor in ["none", "epca"] {
        let run = solve(&file, &["--compressor", compressor]);
        assert!(run.0, "{compressor}: {}", run.2);
        result_or_clear_error(compressor, run.clone());
        let json: serde_json::Value = serde_json::from_str(&run.1).unwrap();
        assert_eq!(json["mean_reward"].as_f64(), Some(0.0), "{json}");
    }
}
