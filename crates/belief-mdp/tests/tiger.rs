//! Oracle and invariant tests of the belief MDP on Tiger (Kaelbling,
//! Littman & Cassandra 1998), whose optimal value at the uniform belief for
//! γ = 0.95 is about 19.37 (the SARSOP bound).

mod common;

use belief_filter::{Controller, FilterModel, GenerativeModel, Outcome};
use belief_mdp::support::SupportKind;
use belief_mdp::{
    BeliefMdp, BeliefMdpError, CompressedController, EvaluationParams, IdentityCompressor,
    MdpGreedyExplorer, PlanParams, evaluate, solve, support_averager,
};
use common::{tiger, training};
use fvi::{Averager, ContinuousMdp};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

const OPTIMUM: f64 = 19.37;
const LISTEN: usize = 0;

#[test]
fn listening_splits_the_uniform_belief() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let m = mdp.action_model(&[0.5], LISTEN).unwrap();
    assert_eq!(m.reward, -1.0);
    assert_eq!(m.terminal_probability, 0.0);
    assert_eq!(m.successors.len(), 2);
    for ((p, x), expected) in m.successors.iter().zip([0.85, 0.15]) {
        assert!((p - 0.5).abs() < 1e-12);
        assert!((x[0] - expected).abs() < 1e-12);
    }
    // Certain belief: listening keeps it certain, both observations possible.
    let m = mdp.action_model(&[1.0], LISTEN).unwrap();
    assert!((m.successors[0].0 - 0.85).abs() < 1e-12);
    assert!((m.successors[0].1[0] - 1.0).abs() < 1e-12);
}

#[test]
fn opening_resets_to_the_initial_belief_or_ends_the_episode() {
    let discounted = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&discounted, &c).unwrap();
    let m = mdp.action_model(&[0.9], 1).unwrap();
    assert!((m.reward - (0.9 * -100.0 + 0.1 * 10.0)).abs() < 1e-9);
    assert_eq!(m.terminal_probability, 0.0);
    // γ < 1: the door's row leads to b₀ and its (uninformative) observation
    // is filtered like any other, so both observations lead back to b₀.
    assert_eq!(m.successors, vec![(0.5, vec![0.5]), (0.5, vec![0.5])]);

    let episodic = tiger(1.0);
    let mdp = BeliefMdp::new(&episodic, &c).unwrap();
    let m = mdp.action_model(&[0.9], 2).unwrap();
    assert_eq!(m.terminal_probability, 1.0);
    assert!(m.successors.is_empty());
}

#[test]
fn the_observation_floor_drops_unlikely_observations_and_renormalises() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    // Certain of the left: p(hear left) = 0.85, p(hear right) = 0.15.
    let mdp = BeliefMdp::new(&model, &c)
        .unwrap()
        .with_observation_floor(0.2)
        .unwrap();
    let m = mdp.action_model(&[1.0], LISTEN).unwrap();
    assert_eq!(m.successors.len(), 1);
    assert!((m.successors[0].0 - 1.0).abs() < 1e-12);
    // Below the floor nothing is dropped; the most likely is always kept.
    let mdp = BeliefMdp::new(&model, &c)
        .unwrap()
        .with_observation_floor(0.1)
        .unwrap();
    assert_eq!(
        mdp.action_model(&[1.0], LISTEN).unwrap().successors.len(),
        2
    );
    let mdp = BeliefMdp::new(&model, &c)
        .unwrap()
        .with_observation_floor(0.99)
        .unwrap();
    assert_eq!(
        mdp.action_model(&[0.5], LISTEN).unwrap().successors.len(),
        2
    );
    for bad in [-0.1, 1.0, f64::NAN] {
        assert!(matches!(
            BeliefMdp::new(&model, &c)
                .unwrap()
                .with_observation_floor(bad),
            Err(BeliefMdpError::InvalidParameter {
                name: "observation_floor",
                ..
            })
        ));
    }
}

#[test]
fn zero_probability_observations_are_skipped() {
    // A sensor that is certain: from a certain belief only one observation can occur.
    let certain = CsrMatrix::identity(2);
    let model = Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(2))
        .discount(0.9)
        .observation(0, certain)
        .build()
        .unwrap();
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let m = mdp.action_model(&[1.0], 0).unwrap();
    assert_eq!(m.successors, vec![(1.0, vec![1.0])]);
}

#[test]
fn subnormal_likelihoods_count_as_zero() {
    // Normalising by a subnormal p(z|b_a) overflows; such observations are skipped.
    let model = Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(2))
        .discount(0.9)
        .observation(0, CsrMatrix::identity(2))
        .build()
        .unwrap();
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let t = mdp.transition(&(), &[1.0, 3e-309], None, 0).unwrap();
    assert_eq!(t.successors.len(), 1);
    assert_eq!(t.successors[0].observation, Some(0));
    assert_eq!(t.successors[0].probability, 1.0);
    assert!(t.successors[0].coordinates[0].is_finite());
}

#[test]
fn compressor_for_another_model_is_refused() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(3).unwrap();
    assert!(matches!(
        BeliefMdp::new(&model, &c),
        Err(BeliefMdpError::SizeMismatch {
            expected: 2,
            found: 3,
            ..
        })
    ));
}

#[test]
fn tiger_oracle_value_policy_and_simulation() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let (plan, _) = common::plan(&model, &mdp, SupportKind::Grid, 200);
    assert!(plan.averager.n_points() >= 100);

    // Every row of T̃* is a distribution (with the terminal probability).
    for i in 0..plan.tabular.n_states() {
        for a in 0..plan.tabular.n_actions() {
            let total: f64 = plan.tabular.transitions(i, a).map(|(_, p)| p).sum::<f64>()
                + plan.tabular.terminal_probability(i, a);
            assert!((total - 1.0).abs() < 1e-9, "row ({i}, {a}) sums to {total}");
        }
    }

    let v0 = plan.value_at(&[0.5]).unwrap();
    assert!(
        (v0 - OPTIMUM).abs() <= 0.02 * OPTIMUM,
        "value at the uniform belief {v0}, optimum {OPTIMUM}"
    );

    let values = plan.values();
    let mut controller = CompressedController::new(&mdp, &plan.averager, values).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(controller.act(&(), &[0.5, 0.5], &mut rng), LISTEN);
    // Confident enough: open the other door.
    assert_eq!(controller.act(&(), &[0.99, 0.01], &mut rng), 2);

    let eval = evaluate(
        &model,
        || CompressedController::new(&mdp, &plan.averager, values).unwrap(),
        &common::trials(10_000, EvaluationParams::default_horizon(0.95), 2026),
    )
    .unwrap();
    let (lo, hi) = eval.ci95;
    assert!(
        (lo <= OPTIMUM && OPTIMUM <= hi) || lo > 17.0,
        "mean {} CI [{lo}, {hi}]",
        eval.mean
    );
    assert_eq!(eval.trials.len(), 10_000);
}

#[test]
fn evaluation_does_not_depend_on_the_thread_count() {
    let model = tiger(0.95);
    let run = |threads| {
        common::on_threads(threads, || {
            evaluate(
                &model,
                || MdpGreedyExplorer::new(&model, 0.3).unwrap(),
                &common::trials(300, 50, 11),
            )
            .unwrap()
        })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
    // Different seeds give different trials (the seed is really used).
    let other = evaluate(
        &model,
        || MdpGreedyExplorer::new(&model, 0.3).unwrap(),
        &common::trials(300, 50, 12),
    )
    .unwrap();
    assert_ne!(one.trials, other.trials);
}

#[test]
fn episodic_trials_end_at_the_reset() {
    let model = tiger(1.0);
    // Always opens a door at once: every trial is one step, reward +10 or -100.
    let eval = evaluate(
        &model,
        || MdpGreedyExplorer::new(&model, 0.0).unwrap(),
        &common::trials(2000, 10, 3),
    )
    .unwrap();
    assert!(eval.trials.iter().all(|t| t.steps == 1 && t.ended));
    assert!(
        eval.trials
            .iter()
            .all(|t| t.reward == 10.0 || t.reward == -100.0)
    );
    // Half the time right: mean -45, well inside a wide CI.
    assert!(
        eval.ci95.0 < -45.0 && -45.0 < eval.ci95.1,
        "{:?}",
        eval.ci95
    );
}

/// Tiger whose simulator reports an observation the filter deems impossible.
struct LyingSensor(Pomdp);

impl FilterModel for LyingSensor {
    type Visible = ();
    fn n_hidden(&self) -> usize {
        self.0.n_hidden()
    }
    fn n_actions(&self) -> usize {
        FilterModel::n_actions(&self.0)
    }
    fn n_observations(&self) -> usize {
        FilterModel::n_observations(&self.0)
    }
    fn next_visible(&self, _: &(), _: usize) {}
    fn predict(&self, v: &(), b: &[f64], a: usize, out: &mut [f64]) {
        self.0.predict(v, b, a, out)
    }
    fn observation_likelihoods(&self, v: &(), p: &[f64], a: usize, out: &mut [f64]) {
        self.0.observation_likelihoods(v, p, a, out)
    }
    fn condition(&self, v: &(), p: &[f64], a: usize, z: usize, out: &mut [f64]) {
        self.0.condition(v, p, a, z, out)
    }
}

impl GenerativeModel for LyingSensor {
    fn discount(&self) -> f64 {
        0.9
    }
    fn initial(&self) -> ((), Vec<f64>) {
        self.0.initial()
    }
    fn sample_initial(&self, rng: &mut dyn RngCore) -> ((), usize) {
        self.0.sample_initial(rng)
    }
    fn step(&self, v: &(), s: usize, a: usize, rng: &mut dyn RngCore) -> Outcome<()> {
        let mut o = self.0.step(v, s, a, rng);
        o.observation = 1; // the model below can only emit observation 0
        o
    }
    fn expected_reward(&self, v: &(), b: &[f64], a: usize) -> f64 {
        self.0.expected_reward(v, b, a)
    }
    fn reset_probability(&self, v: &(), b: &[f64], a: usize) -> f64 {
        self.0.reset_probability(v, b, a)
    }
}

struct Always(usize);
impl Controller<()> for Always {
    fn act(&mut self, _: &(), _: &[f64], _: &mut dyn RngCore) -> usize {
        self.0
    }
}

#[test]
fn an_impossible_observation_is_an_error() {
    let only_zero = CsrMatrix::from_rows(2, vec![vec![(0, 1.0)]; 2]).unwrap();
    let inner = Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(2))
        .discount(0.9)
        .observation(0, only_zero)
        .build()
        .unwrap();
    let model = LyingSensor(inner);
    let result = evaluate(&model, || Always(0), &common::trials(4, 5, 0));
    assert!(matches!(
        result,
        Err(BeliefMdpError::ImpossibleObservation {
            step: 0,
            observation: 1,
            ..
        })
    ));
}

#[test]
fn the_built_mdp_and_values_do_not_depend_on_the_thread_count() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let settings = PlanParams::new(SupportKind::Both, 120).check().unwrap();
    let points = training(&model);
    let run = |threads| {
        common::on_threads(threads, || {
            let averager = support_averager(&points, mdp.initial_coordinates(), &settings).unwrap();
            let plan = solve(&mdp, averager, &settings).unwrap();
            (plan.tabular, plan.solution.values)
        })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.0, two.0);
    assert_eq!(one.1, two.1);
    assert!(one.0.n_states() > 120, "grid nodes plus training beliefs");
}
