//! End-to-end tests of `beliefcomp solve` on the Tiger fixture.

use std::process::Output;

mod common;
use common::TIGER;

/// Runs `beliefcomp solve TIGER ARGS…`.
fn solve(args: &[&str]) -> Output {
    common::beliefcomp(&[&["solve", TIGER], args].concat())
}

/// No compression, support points on a regular grid.
const NONE_ON_A_GRID: &[&str] = &["--compressor", "none", "--support", "grid"];

/// Runs `solve` and checks that it fails saying `expected`.
fn refused(args: &[&str], expected: &str) {
    let err = common::failed(&solve(args));
    assert!(err.contains(expected), "{args:?}: {err}");
}

#[test]
fn tiger_without_compression_reaches_the_optimal_value() {
    let out = solve(&[NONE_ON_A_GRID, &["--points", "200", "--json"]].concat());
    let json = common::json(&out);
    let number = |key: &str| {
        json[key]
            .as_f64()
            .unwrap_or_else(|| panic!("key {key} missing in {json}"))
    };
    let v0 = number("value_initial");
    assert!((v0 - 19.37).abs() < 0.02 * 19.37, "value_initial {v0}");
    let (lo, mean, hi) = (
        number("ci95_low"),
        number("mean_reward"),
        number("ci95_high"),
    );
    assert!(lo <= mean && mean <= hi);
    assert!(hi > 17.0, "the policy is far from optimal: CI [{lo}, {hi}]");
    assert_eq!(number("trials"), 1000.0);
    assert!(number("build_seconds") >= 0.0 && number("solve_seconds") >= 0.0);
    assert_eq!(number("support_points"), 200.0);
}

#[test]
fn the_text_report_names_the_value_and_the_interval() {
    let out = solve(&["--compressor", "none", "--points", "150", "--trials", "200"]);
    let text = common::succeeded(&out);
    let line = text
        .lines()
        .find(|l| l.starts_with("value"))
        .expect("a value line");
    let v0: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
    assert!((v0 - 19.37).abs() < 0.02 * 19.37, "{line}");
    assert!(text.contains("95% CI"));
}

#[test]
fn settings_too_large_are_refused_before_allocating() {
    refused(
        &["--compressor", "none", "--points", "2000000000"],
        "too large",
    );
}

#[test]
fn a_grid_needs_two_points_per_axis() {
    refused(
        &[
            "--compressor",
            "pca",
            "--bases",
            "1",
            "--support",
            "grid",
            "--points",
            "1",
        ],
        "cannot make a grid",
    );
}

#[test]
fn refinement_adds_support_points_and_reports_each_round() {
    let refine = [
        "--points", "4", "--refine", "3", "--trials", "100", "--json",
    ];
    let out = solve(&[NONE_ON_A_GRID, &refine].concat());
    let json = common::json(&out);
    let rounds = json["refine_rounds"].as_array().expect("refine_rounds");
    assert!(!rounds.is_empty());
    let added: u64 = rounds.iter().map(|r| r["added"].as_u64().unwrap()).sum();
    assert!(added > 0);
    assert_eq!(json["support_points"].as_u64(), Some(4 + added));
    assert_eq!(json["averager"], "knn (coordinates)");
}

#[test]
fn too_many_bases_are_refused_and_the_bounds_are_reported() {
    refused(&["--bases", "2"], "at most 1 bases");
    let out = solve(&["--trials", "100", "--json"]);
    let json = common::json(&out);
    let (v0, fib, mdp) = (
        json["value_initial"].as_f64().unwrap(),
        json["fib_bound"].as_f64().unwrap(),
        json["mdp_bound"].as_f64().unwrap(),
    );
    assert!(v0 <= fib && fib <= mdp, "V(b0) {v0}, FIB {fib}, MDP {mdp}");
    assert_eq!(json["planned_above_bound"], false);
    assert_eq!(json["controller_failures"], 0);
    assert_eq!(json["bases"], 1);
}

#[test]
fn a_saved_plan_evaluates_to_the_same_numbers() {
    let dir = common::scratch("plan");
    let euclid: &[&str] = &["--metric", "belief", "--cap", "false"];
    let min_rule: &[&str] = &["--cap-rule", "min"];
    for (i, (compressor, support, extra)) in [
        ("epca", "training", &[][..]),
        ("epca", "training", euclid),
        ("epca", "training", min_rule),
        ("pca", "grid", &[]),
        ("none", "training", &[]),
    ]
    .into_iter()
    .enumerate()
    {
        let plan = dir.join(format!("{compressor}-{i}.json"));
        let mut args = vec![
            "--compressor",
            compressor,
            "--bases",
            "1",
            "--support",
            support,
            "--trials",
            "100",
            "--json",
            "--save-plan",
            plan.to_str().unwrap(),
        ];
        args.extend(extra);
        let solved = common::json(&solve(&args));
        let plan = plan.to_str().unwrap();
        let out = common::beliefcomp(&[
            "evaluate", TIGER, "--plan", plan, "--trials", "100", "--json",
        ]);
        let again = common::json(&out);
        for key in [
            "mean_reward",
            "std_reward",
            "ci95_low",
            "ci95_high",
            "value_initial",
            "cap",
        ] {
            assert_eq!(solved[key], again[key], "{compressor}: {key}");
        }
        assert_eq!(solved["support_points"], again["support_points"]);
    }
    let out = common::beliefcomp(&["evaluate", TIGER, "--plan", TIGER]);
    assert!(common::failed(&out).contains("not a beliefcomp plan"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `solve` with `args` and returns its JSON and stderr.
fn solve_json(args: &[&str]) -> (serde_json::Value, String) {
    let out = solve(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    (
        serde_json::from_slice(&out.stdout).expect("one JSON object"),
        err,
    )
}

#[test]
fn a_plan_above_the_optimum_but_below_the_bounds_is_reported() {
    // Two support points (b₀ and one more) for the full belief: the plan
    // promises more than Tiger's optimum 19.37, yet less than its loose fast
    // informed bound; only the achieved return shows it. With the min rule:
    // the default residual rule takes b₀'s gap below the bound instead of
    // the certain support belief's value, and its plan here is not
    // optimistic (planned 14.52 against 13.79-24.66).
    let (json, err) = solve_json(&[
        "--compressor",
        "none",
        "--cap-rule",
        "min",
        "--points",
        "2",
        "--trials",
        "100",
        "--json",
    ]);
    let planned = json["value_initial"].as_f64().unwrap();
    assert!(planned > json["ci95_high"].as_f64().unwrap(), "{json}");
    assert_eq!(json["planned_above_bound"], false, "{json}");
    assert_eq!(json["planned_above_achieved"], true);
    assert!(err.contains("optimistic"), "{err}");
    // The Table-1 link with one basis and the old ridge collapses every
    // belief (docs/solve-audit.md, point 1): the plan never opens a door.
    let (json, err) = solve_json(&[
        "--compressor",
        "epca-unnormalised",
        "--bases",
        "1",
        "--ridge",
        "1e-5",
        "--trials",
        "100",
        "--json",
    ]);
    assert_eq!(json["planned_below_achieved"], true, "{json}");
    assert!(err.contains("pessimistic"), "{err}");
}
