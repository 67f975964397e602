//! `beliefcomp solve --solver perseus` and `convert --absorbing-discount`.

mod common;
use common::{TIGER, beliefcomp};

#[test]
fn perseus_brackets_tiger_and_prints_its_bounds_as_json() {
    let out = beliefcomp(&[
        "solve",
        TIGER,
        "--solver",
        "perseus",
        "--gap",
        "0.01",
        "--iterations",
        "1000",
        "--trials",
        "50",
        "--json",
    ]);
    let json = common::json(&out);
    let (lb, ub) = (
        json["lower_bound"].as_f64().unwrap(),
        json["upper_bound"].as_f64().unwrap(),
    );
    // Tiger's optimal value at b0 with γ = 0.95 is 19.37 (to 0.005).
    assert!(lb <= 19.375 && ub >= 19.365 && ub - lb <= 0.01, "{json}");
    assert_eq!(json["vi_stop"], "gap target reached");
    assert!(json["mean_reward"].as_f64().is_some() && json["trials"] == 50);
}

#[test]
fn perseus_prints_an_anytime_table() {
    let out = beliefcomp(&[
        "solve",
        TIGER,
        "--solver",
        "perseus",
        "--iterations",
        "8",
        "--trials",
        "10",
    ]);
    let text = common::succeeded(&out);
    assert!(text.contains("#alpha") && text.contains("UB(b0)"), "{text}");
    // Rows for iterations 0, 1, 2, 4 and 8.
    let rows = text
        .lines()
        .filter(|l| {
            l.split_whitespace()
                .next()
                .is_some_and(|w| w.parse::<usize>().is_ok())
        })
        .count();
    assert_eq!(rows, 5, "{text}");
    assert!(
        text.contains("iteration limit after 8 iterations"),
        "{text}"
    );
}

#[test]
fn a_bad_time_limit_is_a_clear_error() {
    let out = beliefcomp(&["solve", TIGER, "--solver", "perseus", "--time-limit=-1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--time-limit"));
}

#[test]
fn a_bad_trial_cutoff_is_a_clear_error_naming_it() {
    let out = beliefcomp(&["solve", TIGER, "--solver", "perseus", "--trial-cutoff=-0.5"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("trial_cutoff"));
}

#[test]
fn a_trial_cutoff_still_brackets_tiger() {
    let out = beliefcomp(&[
        "solve",
        TIGER,
        "--solver",
        "perseus",
        "--trial-cutoff",
        "0.001",
        "--iterations",
        "300",
        "--trials",
        "10",
        "--json",
    ]);
    let json = common::json(&out);
    let (lb, ub) = (
        json["lower_bound"].as_f64().unwrap(),
        json["upper_bound"].as_f64().unwrap(),
    );
    // Both stay bounds on Tiger's 19.37 (γ = 0.95), whatever the trials do.
    assert!(lb <= 19.375 && ub >= 19.365 && lb <= ub, "{json}");
}

#[test]
fn the_absorbing_form_adds_an_episode_end_state() {
    let path =
        std::env::temp_dir().join(format!("beliefcomp-absorbing-{}.pomdp", std::process::id()));
    let out = beliefcomp(&[
        "convert",
        TIGER,
        path.to_str().unwrap(),
        "--absorbing-discount",
        "0.99",
    ]);
    common::succeeded(&out);
    let model = pomdp_model::load(&path).unwrap();
    assert_eq!(
        (model.n_states(), model.n_observations(), model.discount()),
        (3, 3, 0.99)
    );
    assert_eq!(model.states().names().unwrap()[2], "episode-end");
    // Opening a door now ends the episode in the absorbing state.
    assert_eq!(model.transition(1).get(0, 2), 1.0);
    std::fs::remove_file(&path).ok();
}
