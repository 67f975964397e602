//! Belief collection keeps covering the reachable beliefs when the problem
//! ends in an absorbing state.

use belief_filter::{CollectParams, collect_beliefs};
use belief_mdp::{MdpGreedyExplorer, absorbing_states, collect_covering, default_collect_horizon};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Two hidden states and a zero-reward absorbing third: `listen` (70%
/// accurate, cost 0.1) or `exit`, worth +1 from state 0 and −1 from state 1,
/// which moves to state 2 for good. No transition row equals b₀, so the
/// model never resets.
fn exit_problem() -> Pomdp {
    let stay = CsrMatrix::identity(3);
    let exit = CsrMatrix::from_triplets(3, 3, [(0, 2, 1.0), (1, 2, 1.0), (2, 2, 1.0)]).unwrap();
    let hear = CsrMatrix::from_rows(
        3,
        vec![
            vec![(0, 0.7), (1, 0.3)],
            vec![(0, 0.3), (1, 0.7)],
            vec![(2, 1.0)],
        ],
    )
    .unwrap();
    let done = CsrMatrix::from_rows(3, vec![vec![(2, 1.0)]; 3]).unwrap();
    Pomdp::builder(Space::numbered(3), Space::numbered(2), Space::numbered(3))
        .discount(0.95)
        .transition(0, stay)
        .transition(1, exit)
        .observation(0, hear)
        .observation(1, done)
        .rewards(vec![-0.1, 1.0, -0.1, -1.0, 0.0, 0.0])
        .initial_belief(vec![0.5, 0.5, 0.0])
        .build()
        .unwrap()
}

#[test]
fn the_absorbing_state_is_found_from_the_model() {
    assert_eq!(absorbing_states(&exit_problem()), vec![false, false, true]);
}

#[test]
fn collection_keeps_sampling_from_b0_after_absorption() {
    let model = exit_problem();
    let params = |n| {
        CollectParams::new(n)
            .horizon(default_collect_horizon(0.95))
            .absorbing(absorbing_states(&model))
    };
    let (small, _) = collect_covering(&model, &params(200), 0.5, 3).unwrap();
    let (large, info) = collect_covering(&model, &params(4000), 0.5, 3).unwrap();
    assert!(info.absorbing_restarts > 100, "{info:?}");
    assert_eq!(info.resets, 0);
    // The absorbing state's belief is never sampled: episodes restart first.
    assert!((0..large.len()).all(|j| large.belief(j)[2] == 0.0));
    assert!(
        large.distinct() > small.distinct(),
        "{} distinct of 4000, {} of 200",
        large.distinct(),
        small.distinct()
    );

    // Without restarts the sample is stuck at the absorbing state.
    let stuck = |n| {
        let mut explorer = MdpGreedyExplorer::new(&model, 0.5).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        collect_beliefs(&model, &mut explorer, n, &mut rng).unwrap()
    };
    let (a, b) = (stuck(200), stuck(4000));
    assert_eq!(a.distinct(), b.distinct());
    assert!(b.distinct() < large.distinct());
}

#[test]
fn invalid_collection_parameters_are_refused() {
    let model = exit_problem();
    let bad = [
        CollectParams::new(0),
        CollectParams::new(5).horizon(0),
        CollectParams::new(5).absorbing(vec![true]),
    ];
    for p in bad {
        assert!(collect_covering(&model, &p, 0.5, 0).is_err(), "{p:?}");
    }
}

#[test]
fn mass_entering_the_absorbing_state_ends_the_episode_in_the_belief_mdp() {
    use belief_mdp::{BeliefMdp, IdentityCompressor};
    let model = exit_problem();
    let c = IdentityCompressor::new(3).unwrap();
    let plain = BeliefMdp::new(&model, &c).unwrap();
    let mdp = BeliefMdp::new(&model, &c)
        .unwrap()
        .with_absorbing(absorbing_states(&model))
        .unwrap();
    let b0 = [0.5, 0.5, 0.0];
    let exit = mdp.transition(&(), &b0, None, 1).unwrap();
    assert_eq!(exit.terminal_probability, 1.0);
    assert!(exit.successors.is_empty());
    // Without the flags the absorbing state is a successor like any other.
    let exit = plain.transition(&(), &b0, None, 1).unwrap();
    assert_eq!(exit.terminal_probability, 0.0);
    assert_eq!(exit.successors.len(), 1);
    // A belief half absorbed keeps its other half.
    let t = mdp.transition(&(), &[0.25, 0.25, 0.5], None, 0).unwrap();
    assert!((t.terminal_probability - 0.5).abs() < 1e-12);
    let kept: f64 = t.successors.iter().map(|s| s.probability).sum();
    assert!((kept - 0.5).abs() < 1e-12);
    assert!(
        BeliefMdp::new(&model, &c)
            .unwrap()
            .with_absorbing(vec![true])
            .is_err()
    );
}
