//! The heuristic controllers on the toy problem.

use std::sync::Arc;

use belief_filter::{BeliefSet, Controller, collect_beliefs};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use scenarios::heuristics::{
    Amdp, AmdpController, AmdpParams, EntropyController, ExplorationController, MlController,
    QmdpController, entropy,
};
use scenarios::mdp::{MdpSolution, ValueIteration, solve_mdp};
use scenarios::toy::{DECLARE, LEFT, RIGHT, SENSE};
use scenarios::{ScenarioError, Toy, ToyConfig};

fn toy() -> Toy {
    Toy::new(ToyConfig {
        positions: 20,
        step: 1,
        motion_concentration: 40.0,
        observation_concentration: 8.0,
        initial_mean: 10.0,
        initial_concentration: 1.0,
        goals: [5, 15],
        goal_half_width: 2,
        goal_reward: 10.0,
        wrong_goal_reward: -1.0,
        move_reward: -0.1,
        sense_reward: -0.1,
        discount: 1.0,
    })
    .unwrap()
}

fn mdp(toy: &Toy) -> Arc<MdpSolution> {
    Arc::new(solve_mdp(toy.pomdp(), ValueIteration::default()).unwrap())
}

/// 300 beliefs of the toy collected with seed 5, exploring (P = 0.5: left,
/// right, sense) around the MDP policy, and the generator after them.
fn explored(toy: &Toy, sol: &Arc<MdpSolution>) -> (BeliefSet, ChaCha8Rng) {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut collector =
        ExplorationController::new(sol.clone(), 0.5, vec![LEFT, RIGHT, SENSE]).unwrap();
    let samples = collect_beliefs(toy.pomdp(), &mut collector, 300, &mut rng).unwrap();
    (samples, rng)
}

#[test]
fn the_mdp_policy_walks_to_the_goal_and_never_senses() {
    let toy = toy();
    let sol = mdp(&toy);
    for s in 0..40 {
        let a = sol.action(s);
        assert_ne!(a, SENSE, "sensing is worthless when the state is known");
        if toy.in_goal_region(s) {
            assert_eq!(a, DECLARE, "state {s}");
        }
    }
    // Corridor 0's goal is at 5: from position 9 go left, from 1 go right.
    assert_eq!(sol.action(toy.state(0, 9)), LEFT);
    assert_eq!(sol.action(toy.state(0, 1)), RIGHT);
    assert_eq!(sol.action(toy.state(1, 11)), RIGHT);
    // V at the goal is the goal reward; one step away it is one move less
    // than that at most.
    assert_eq!(sol.values()[toy.state(0, 5)], 10.0);
    assert!(sol.values()[toy.state(0, 9)] < 10.0 - 0.1);
}

#[test]
fn the_ml_heuristic_guesses_corridor_zero_on_the_symmetric_start() {
    let toy = toy();
    let sol = mdp(&toy);
    let mut ml = MlController::new(sol.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let b0 = toy.pomdp().initial_belief().to_vec();
    // The most likely state of b0 is position 10 of corridor 0 (a tie with
    // corridor 1, broken towards the lower index): head for goal 5.
    assert_eq!(ml.act(&(), &b0, &mut rng), LEFT);
    // QMDP weighs both corridors; with goals symmetric about the start,
    // neither move helps in expectation.
    let q = sol.belief_q(&b0);
    assert!((q[LEFT] - q[RIGHT]).abs() < 1e-9);
    let mut qmdp = QmdpController::new(sol);
    assert_ne!(qmdp.act(&(), &b0, &mut rng), DECLARE);
}

#[test]
fn the_collection_controller_mixes_exploration_with_the_mdp_action() {
    let toy = toy();
    let sol = mdp(&toy);
    let m = toy.pomdp();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut only_explore = ExplorationController::new(sol.clone(), 1.0, vec![SENSE]).unwrap();
    assert_eq!(only_explore.act(&(), m.initial_belief(), &mut rng), SENSE);
    let mut never = ExplorationController::new(sol.clone(), 0.0, vec![]).unwrap();
    let mut ml = MlController::new(sol.clone());
    assert_eq!(
        never.act(&(), m.initial_belief(), &mut rng),
        ml.act(&(), m.initial_belief(), &mut rng)
    );
    assert!(matches!(
        ExplorationController::new(sol.clone(), 1.5, vec![LEFT]),
        Err(ScenarioError::Config(_))
    ));

    let mut collector = ExplorationController::new(sol, 0.5, vec![LEFT, RIGHT, SENSE]).unwrap();
    let set = collect_beliefs(m, &mut collector, 500, &mut rng).unwrap();
    assert_eq!(set.len(), 500);
    assert_eq!(set.belief(0), m.initial_belief());
    let sensed = (0..500)
        .filter(|&j| toy.corridor_probabilities(set.belief(j))[0] < 0.25)
        .count();
    let unsensed = (0..500)
        .filter(|&j| (toy.corridor_probabilities(set.belief(j))[0] - 0.5).abs() < 1e-9)
        .count();
    assert!(
        sensed > 50 && unsensed > 50,
        "{sensed} sensed, {unsensed} not"
    );
}

#[test]
fn the_amdp_is_built_from_sampled_beliefs_and_acts() {
    let toy = toy();
    let sol = mdp(&toy);
    let m = toy.pomdp();
    let (samples, mut rng) = explored(&toy, &sol);
    let params = AmdpParams {
        entropy_bins: 8,
        entropy_weight: 1.0,
        value_iteration: ValueIteration::default(),
    };
    let amdp = Arc::new(Amdp::build(m, &samples, sol.clone(), params).unwrap());
    // Every sample's augmented state is covered, and successors are closed over.
    assert!(amdp.n_covered() >= 10 && amdp.n_covered() <= 40 * 8);
    let b0 = m.initial_belief();
    assert!(entropy(b0) > (20f64).ln(), "b0 spreads over both corridors");
    let mut c = AmdpController::new(amdp.clone());
    assert!(c.act(&(), b0, &mut rng) < 4);
    // A certain belief at a goal is the fully observed case: declare.
    let mut certain = vec![0.0; 40];
    certain[toy.state(1, 15)] = 1.0;
    assert_eq!(amdp.entropy_bin(&certain), 0);
    assert_eq!(c.act(&(), &certain, &mut rng), DECLARE);
    assert!(matches!(
        Amdp::build(
            m,
            &samples,
            sol,
            AmdpParams {
                entropy_bins: 0,
                ..params
            }
        ),
        Err(ScenarioError::Config(_))
    ));
}

#[test]
fn entropy_of_uniform_is_log_n() {
    assert!((entropy(&[0.25; 4]) - 4f64.ln()).abs() < 1e-12);
    assert_eq!(entropy(&[1.0, 0.0]), 0.0);
}

#[test]
fn the_entropy_heuristic_gathers_information_when_uncertain_and_follows_the_mdp_otherwise() {
    let toy = toy();
    let sol = mdp(&toy);
    let m = toy.pomdp();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut c = EntropyController::new(m, sol.clone(), 0.5).unwrap();
    let b0 = m.initial_belief();
    let expected: Vec<f64> = (0..m.n_actions())
        .map(|a| c.expected_entropy(b0, a).unwrap())
        .collect();
    let chosen = c.act(&(), b0, &mut rng);
    assert!(
        expected.iter().all(|&h| expected[chosen] <= h),
        "chose {chosen} with expected entropies {expected:?}"
    );
    // Sensing the corridor is informative at b0: it beats declaring (which
    // restarts from b0 and so keeps its entropy).
    assert!(expected[SENSE] < expected[DECLARE] - 0.1, "{expected:?}");
    assert!((expected[DECLARE] - entropy(b0)).abs() < 1e-12);
    // A certain belief is below any threshold: the MDP's action (declare at a goal).
    let mut certain = vec![0.0; 40];
    certain[toy.state(1, 15)] = 1.0;
    assert_eq!(c.act(&(), &certain, &mut rng), DECLARE);
    assert!(EntropyController::new(m, sol, 1.5).is_err());
}

#[test]
fn the_amdp_entropy_term_is_checked_and_penalises_declaring_when_uncertain() {
    let toy = toy();
    let sol = mdp(&toy);
    let m = toy.pomdp();
    let (samples, _) = explored(&toy, &sol);
    let with = |w: f64| {
        Amdp::build(
            m,
            &samples,
            sol.clone(),
            AmdpParams {
                entropy_bins: 8,
                entropy_weight: w,
                value_iteration: ValueIteration::default(),
            },
        )
    };
    assert!(with(-1.0).is_err() && with(f64::NAN).is_err());
    // A certain belief has zero entropy; its augmented state (lowest bin)
    // averages beliefs of little entropy, so a moderate weight still declares.
    let mut certain = vec![0.0; 40];
    certain[toy.state(1, 15)] = 1.0;
    for w in [0.0, 1.0] {
        assert_eq!(with(w).unwrap().action(&certain), DECLARE, "weight {w}");
    }
    // A large weight (10 per nat: declaring at b0 would cost > 30) makes
    // declaring from the uncertain b0 worse than gathering information first.
    assert_ne!(with(10.0).unwrap().action(m.initial_belief()), DECLARE);
}
