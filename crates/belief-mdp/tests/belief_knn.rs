//! The belief-space averager's distances and the lookahead's upper-bound cap.

use belief_filter::mdp::{QParams, Resets, mdp_q};
use belief_mdp::{BeliefDistance, BeliefKnn, BeliefLookahead, BeliefMdp, IdentityCompressor};

/// Support beliefs over 3 states (identity coordinates: the first two
/// entries): a point mass on state 0, and an even mix of states 0 and 1.
fn support() -> Vec<Vec<f64>> {
    vec![vec![1.0, 0.0], vec![0.5, 0.5]]
}

#[test]
fn cross_entropy_sends_a_posterior_to_a_support_belief_that_covers_it() {
    let c = IdentityCompressor::new(3).unwrap();
    let values = [10.0, 1.0];
    // (0.8, 0.2, 0): Euclidean-nearer to the point mass (0.08 against
    // 0.18 squared), which gives state 1 no mass at all.
    let b = [0.8, 0.2, 0.0];
    let euclid = BeliefKnn::new(&c, support(), 1).unwrap();
    assert_eq!(euclid.distance(), BeliefDistance::Euclidean);
    assert_eq!(euclid.value_of_belief(&b, &values), 10.0);
    let kl = euclid.with_distance(BeliefDistance::CrossEntropy);
    assert_eq!(kl.value_of_belief(&b, &values), 1.0);
    // A point mass is nearest to itself under both.
    assert_eq!(kl.value_of_belief(&[1.0, 0.0, 0.0], &values), 10.0);
    // Rebuilding over other points keeps the distance.
    let moved = kl.with_points(support(), 2).unwrap();
    assert_eq!(moved.distance(), BeliefDistance::CrossEntropy);
}

#[test]
fn an_upper_bound_over_other_states_is_refused() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let tiger = pomdp_model::load(format!("{dir}/../../fixtures/tiger.pomdp")).unwrap();
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&tiger, &c).unwrap();
    let knn = BeliefKnn::new(&c, vec![vec![0.5], vec![1.0]], 1).unwrap();
    let values = [0.0, 0.0];
    // The lookahead with the fully observed MDP's Q of `model` as its cap.
    let capped_by = |model: &pomdp_model::Pomdp| {
        let gamma = model.discount();
        let (q, _) = mdp_q(
            model,
            gamma,
            Resets::for_discount(gamma),
            &QParams::default(),
        )
        .unwrap();
        BeliefLookahead::new(&mdp, &knn, &values)
            .unwrap()
            .with_upper_bound(q)
    };
    assert!(capped_by(&tiger).is_ok());
    let three = pomdp_model::load(format!("{dir}/../../../shared/data/pomdp/4x3.95.POMDP"));
    if let Ok(other) = three {
        assert!(capped_by(&other).is_err());
    }
}
