//! `BeliefMdp::with_ending_actions`: an ending action's transition is its
//! expected reward and the episode's end, whatever the discount; the other
//! actions are untouched.

mod common;

use belief_mdp::{BeliefMdp, BeliefMdpError, IdentityCompressor};

#[test]
fn an_ending_action_ends_the_episode_with_its_reward_only() {
    // γ < 1: a tabular model's reset (Tiger's doors) goes on from b₀.
    let tiger = common::tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let plain = BeliefMdp::new(&tiger, &c).unwrap();
    let ending = BeliefMdp::new(&tiger, &c)
        .unwrap()
        .with_ending_actions(&[1])
        .unwrap();
    let b = [0.7, 0.3];
    let goes_on = plain.exact_transition(&(), &b, 1).unwrap();
    assert!(
        !goes_on.successors.is_empty(),
        "without it, open-left goes on"
    );
    assert_eq!(goes_on.terminal_probability, 0.0);
    let ends = ending.exact_transition(&(), &b, 1).unwrap();
    assert_eq!(ends.reward, goes_on.reward);
    assert_eq!(ends.terminal_probability, 1.0);
    assert!(ends.successors.is_empty());
    // Listening and the other door are as before, compressed or exact.
    for a in [0, 2] {
        assert_eq!(
            ending.exact_transition(&(), &b, a).unwrap(),
            plain.exact_transition(&(), &b, a).unwrap()
        );
        assert_eq!(
            ending.transition(&(), &b, None, a).unwrap(),
            plain.transition(&(), &b, None, a).unwrap()
        );
    }
}

#[test]
fn an_ending_action_the_model_lacks_is_refused() {
    let tiger = common::tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let err = BeliefMdp::new(&tiger, &c)
        .unwrap()
        .with_ending_actions(&[3])
        .unwrap_err();
    assert!(matches!(
        err,
        BeliefMdpError::ActionOutOfRange {
            action: 3,
            n_actions: 3
        }
    ));
}
