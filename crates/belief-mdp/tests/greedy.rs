//! The paper's controller (Table 2's policy) against the tabular model the
//! planner built: at a support point its action values are exactly the
//! backed-up Q values of eq. 30.

mod common;

use belief_filter::Controller;
use belief_mdp::support::SupportKind;
use belief_mdp::{
    BeliefMdp, CompressedController, CompressedModelController, ControllerFailures,
    EvaluationParams, IdentityCompressor, evaluate,
};
use common::tiger;
use fvi::Averager;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn at_a_support_point_the_action_values_are_the_planners_q() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let (plan, _) = common::plan(&model, &mdp, SupportKind::Grid, 50);
    let v = plan.values();
    let controller = CompressedModelController::new(&mdp, &plan.averager, v).unwrap();
    for i in (0..plan.averager.n_points()).step_by(7) {
        let x = plan.averager.point(i);
        for (a, q) in controller.action_values(x).into_iter().enumerate() {
            let q = q.unwrap();
            let backed_up = plan.tabular.reward(i, a)
                + 0.95
                    * plan
                        .tabular
                        .transitions(i, a)
                        .map(|(j, p)| p * v[j])
                        .sum::<f64>();
            assert!(
                (q - backed_up).abs() < 1e-9,
                "point {i} action {a}: controller {q}, tabular {backed_up}"
            );
        }
    }
}

#[test]
fn the_paper_controller_plays_tiger_well_and_counts_no_failures() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let (plan, _) = common::plan(&model, &mdp, SupportKind::Grid, 200);
    let v = plan.values();
    let prototype = CompressedModelController::new(&mdp, &plan.averager, v).unwrap();
    let mut one = prototype.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(one.act(&(), &[0.5, 0.5], &mut rng), 0, "listen when unsure");
    assert_eq!(
        one.act(&(), &[0.99, 0.01], &mut rng),
        2,
        "open the other door"
    );
    let eval = evaluate(
        &model,
        || prototype.clone(),
        &common::trials(2000, EvaluationParams::default_horizon(0.95), 7),
    )
    .unwrap();
    let v0 = plan.value_at(&[0.5]).unwrap();
    assert!(
        (eval.mean - v0).abs() < 3.0 * (eval.ci95.1 - eval.ci95.0),
        "achieved {} against planned {v0}",
        eval.mean
    );
    assert_eq!(prototype.failures(), ControllerFailures::default());
}

#[test]
fn failure_counts_are_shared_by_clones() {
    // A wrong-length belief makes the compressor fail at every step; the
    // controller keeps b̃₀ and still acts, and the prototype sees the count.
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let (plan, _) = common::plan(&model, &mdp, SupportKind::Grid, 20);
    let v = plan.values();
    let mut rng = ChaCha8Rng::seed_from_u64(1);

    let paper = CompressedModelController::new(&mdp, &plan.averager, v).unwrap();
    let mut clone = paper.clone();
    clone.act(&(), &[0.2, 0.3, 0.5], &mut rng);
    assert_eq!(paper.failures().failures, 1);
    assert_eq!(paper.failures().fallbacks, 0);

    // The lookahead also values actions on the (bad) exact belief: every
    // action fails, so it falls back to action 0 and counts that too.
    let lookahead = CompressedController::new(&mdp, &plan.averager, v).unwrap();
    let mut clone = lookahead.clone();
    assert_eq!(clone.act(&(), &[0.2, 0.3, 0.5], &mut rng), 0);
    let f = lookahead.failures();
    let actions = 3; // listen, open-left, open-right
    assert_eq!(f.failures, 1 + actions);
    assert_eq!(f.fallbacks, 1);
}

#[test]
fn the_memo_shared_by_clones_changes_no_result_and_counts_every_failure() {
    // Tiger's beliefs recur across trials, so the shared prototype answers
    // most steps from its memo; a fresh controller per trial has none to
    // share. Both must give the same trials bit for bit.
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let (plan, _) = common::plan(&model, &mdp, SupportKind::Grid, 50);
    let v = plan.values();
    let params = EvaluationParams {
        trials: 300,
        horizon: 30,
        seed: 3,
    }
    .check()
    .unwrap();
    let paper = CompressedModelController::new(&mdp, &plan.averager, v).unwrap();
    let fresh = || CompressedModelController::new(&mdp, &plan.averager, v).unwrap();
    assert_eq!(
        evaluate(&model, || paper.clone(), &params).unwrap(),
        evaluate(&model, fresh, &params).unwrap()
    );
    let lookahead = CompressedController::new(&mdp, &plan.averager, v).unwrap();
    let fresh = || CompressedController::new(&mdp, &plan.averager, v).unwrap();
    assert_eq!(
        evaluate(&model, || lookahead.clone(), &params).unwrap(),
        evaluate(&model, fresh, &params).unwrap()
    );

    // A step answered from the memo counts its failures again.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let prototype = CompressedController::new(&mdp, &plan.averager, v).unwrap();
    for _ in 0..2 {
        let mut clone = prototype.clone();
        assert_eq!(clone.act(&(), &[0.2, 0.3, 0.5], &mut rng), 0);
    }
    assert_eq!(
        prototype.failures(),
        ControllerFailures {
            failures: 2 * 4,
            fallbacks: 2
        }
    );
}
