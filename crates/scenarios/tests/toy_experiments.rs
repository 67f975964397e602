//! The toy experiments at reduced size, on the shipped settings
//! (`fixtures/toy.toml`). Run in release mode: the policy test plans and
//! simulates a thousand trials.

use scenarios::toy::{
    Heuristic, Support, collect_toy_beliefs, compression_table, error_row, evaluate_compressed,
    evaluate_heuristic, fit_epca,
};
use scenarios::{ScenarioError, Toy, ToyExperiment};

fn shipped() -> ToyExperiment {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/toy.toml");
    let text = std::fs::read_to_string(path).expect("fixtures/toy.toml is part of the repository");
    ToyExperiment::from_toml(&text).unwrap()
}

#[test]
fn the_shipped_settings_are_the_papers_sizes_and_quick_shrinks_them() {
    let s = shipped();
    assert_eq!(2 * s.compression.model.positions, 200);
    assert_eq!(2 * s.policy.model.positions, 40);
    assert_eq!(s.compression.collection.beliefs, 500);
    assert_eq!(s.compression.max_bases, 15);
    assert_eq!(s.policy.trials, 10_000);
    let q = s.quick();
    assert!(q.policy.trials < s.policy.trials);
    assert!(q.compression.max_bases < s.compression.max_bases);
    assert_eq!(
        q.compression.model, s.compression.model,
        "quick keeps the problem"
    );
    q.check().unwrap();
    let mut bad = s.clone();
    bad.policy.bases = vec![0];
    assert!(matches!(bad.check(), Err(ScenarioError::Config(m)) if m.contains("bases")));
    assert!(matches!(
        ToyExperiment::from_toml("[compression]\nmax_bases = 3"),
        Err(ScenarioError::Parse(_))
    ));
}

#[test]
fn epca_with_four_bases_reconstructs_the_collected_beliefs() {
    let mut s = shipped().compression;
    s.collection.beliefs = 250;
    s.epca.max_iterations = 120;
    let toy = Toy::new(s.model.clone()).unwrap();
    let beliefs = collect_toy_beliefs(&toy, &s.collection, 11).unwrap();
    assert_eq!(beliefs.belief(0), toy.pomdp().initial_belief());
    let model = fit_epca(&beliefs, 4, &s.epca, 12, None).unwrap();
    let row = error_row("epca", &model, &beliefs).unwrap();
    assert!(
        row.mean_kl < 0.05,
        "E-PCA mean KL at 4 bases {}",
        row.mean_kl
    );
    // And PCA with the same number of bases is far worse (Figure 9 vs 11a).
    let table = compression_table(&beliefs, 4, &s.epca, 12).unwrap();
    let pca4 = table
        .iter()
        .find(|r| r.method == "pca" && r.bases == 4)
        .unwrap();
    assert!(
        pca4.mean_kl > 10.0 * row.mean_kl,
        "PCA {} vs E-PCA {}",
        pca4.mean_kl,
        row.mean_kl
    );
    assert_eq!(table.len(), 8);
}

#[test]
fn the_epca_policy_beats_the_ml_heuristic_beyond_the_trial_noise() {
    let mut s = shipped().policy;
    s.trials = 1000;
    let toy = Toy::new(s.model.clone()).unwrap();
    let training = collect_toy_beliefs(&toy, &s.collection, 21).unwrap();
    let model = fit_epca(&training, 4, &s.epca, 22, None).unwrap();
    let epca = evaluate_compressed(
        &toy,
        "epca",
        &model,
        &training,
        Support::Training,
        &s,
        23,
        Some(24),
    )
    .unwrap();
    let ml = evaluate_heuristic(&toy, Heuristic::Ml, &s, 23).unwrap();
    assert_eq!(
        (epca.paper.trials, epca.lookahead.trials, ml.trials),
        (1000, 1000, 1000)
    );
    assert_eq!(epca.paper.controller, "epca");
    assert_eq!(epca.lookahead.controller, "epca-lookahead");
    for row in [&epca.paper, &epca.lookahead] {
        assert_eq!((row.failures, row.fallbacks), (0, 0), "{row:?}");
    }
    assert!(
        epca.lookahead.ci95_low > ml.ci95_high,
        "E-PCA {:?} vs ML {:?}",
        epca.lookahead,
        ml
    );
    // ML guesses the corridor: right about half the time at best.
    assert!(ml.success_rate < 0.6, "ML success rate {}", ml.success_rate);
    assert!(
        epca.lookahead.success_rate > 0.75,
        "E-PCA success rate {}",
        epca.lookahead.success_rate
    );
}
