//! The Wean experiments at reduced size on the project's fixture map (so a
//! fresh clone runs them): Figure 12's compression claim and Figure 17's
//! E-PCA-beats-ML claim.

mod common;

use common::root;

use scenarios::maps::read_map;
use scenarios::nav::{CorridorNavigation, GridNavigation};
use scenarios::toy::{error_row, fit_epca, fit_pca};
use scenarios::wean::{WeanExperiment, collect_grid_beliefs};

#[test]
fn epca_with_5_bases_reconstructs_799_state_beliefs_within_kl_0_1_and_beats_pca() {
    let settings = WeanExperiment::from_toml(
        &std::fs::read_to_string(root().join("fixtures/wean.toml")).unwrap(),
    )
    .unwrap()
    .quick();
    let map = read_map(root().join("fixtures/wean-like.map")).unwrap();
    let nav = GridNavigation::new(&map, settings.grid.clone()).unwrap();
    assert_eq!(nav.pomdp().n_states(), 799);
    let beliefs = collect_grid_beliefs(&nav, &settings.compression, 7).unwrap();
    assert_eq!(beliefs.len(), settings.compression.beliefs);
    // Beliefs never put mass outside the free cells.
    for j in 0..beliefs.len() {
        let outside: f64 = (0..799)
            .filter(|&s| !nav.is_free_state(s))
            .map(|s| beliefs.belief(j)[s])
            .sum();
        assert_eq!(outside, 0.0);
    }
    let epca = fit_epca(&beliefs, 5, &settings.compression.epca, 8, None).unwrap();
    let epca_kl = error_row("epca", &epca, &beliefs).unwrap().mean_kl;
    let pca_kl = error_row("pca", &fit_pca(&beliefs, 5).unwrap(), &beliefs)
        .unwrap()
        .mean_kl;
    assert!(epca_kl < 0.1, "E-PCA 5 bases: mean KL {epca_kl}");
    assert!(pca_kl > 5.0 * epca_kl, "PCA {pca_kl} vs E-PCA {epca_kl}");
}

/// Issue 11's test of Figure 17: on the corridor (the fixture map, the
/// paper's rewards and 5 bases, a reduced support of 300 points, horizon
/// 150), E-PCA's mean reward over 1,000 seeded trials lies above the
/// maximum-likelihood heuristic's with disjoint 95% confidence intervals.
#[test]
fn on_the_corridor_epca_beats_ml_with_disjoint_95_percent_intervals_over_1000_trials() {
    let mut settings = WeanExperiment::from_toml(
        &std::fs::read_to_string(root().join("fixtures/wean.toml")).unwrap(),
    )
    .unwrap();
    let p = &mut settings.policy;
    p.beliefs = 500;
    p.grid_points = 300;
    p.trials = 1000;
    p.horizon = 150;
    let map = read_map(root().join("fixtures/wean-like.map")).unwrap();
    let nav = CorridorNavigation::new(&map, settings.model.clone()).unwrap();
    let (e, ml) = common::epca_and_ml(&nav, &settings.policy, 5);
    assert_eq!((e.trials.len(), ml.trials.len()), (1000, 1000));
    assert!(
        e.ci95.0 > ml.ci95.1,
        "E-PCA {:.1} {:?} vs ML {:.1} {:?}",
        e.mean_reward,
        e.ci95,
        ml.mean_reward,
        ml.ci95
    );
}
