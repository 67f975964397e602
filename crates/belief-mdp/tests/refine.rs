//! Refinement of the support points by transition disagreement, on Tiger.

mod common;

use belief_mdp::refine::refine;
use belief_mdp::support::SupportKind;
use belief_mdp::{
    BeliefMdp, CompressedController, EvaluationParams, IdentityCompressor, PlanParams,
    RefineParams, evaluate, solve, support_averager,
};
use common::{tiger, training};
use fvi::Averager;

#[test]
fn refinement_adds_points_where_transitions_disagree_and_helps() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    // A deliberately coarse support: 4 grid nodes, refined as a 1-NN set.
    let (coarse, settings) = common::plan(&model, &mdp, SupportKind::Grid, 4);
    let eval_settings = EvaluationParams {
        trials: 2000,
        horizon: 100,
        seed: 5,
    }
    .check()
    .unwrap();
    let score = |plan: &belief_mdp::Plan| {
        evaluate(
            &model,
            || CompressedController::new(&mdp, &plan.averager, plan.values()).unwrap(),
            &eval_settings,
        )
        .unwrap()
    };
    let before = score(&coarse);
    let n_before = coarse.averager.n_points();
    let v_before = coarse.value_at(mdp.initial_coordinates()).unwrap();
    let (refined, rounds) = refine(
        &mdp,
        coarse,
        &settings,
        &RefineParams::new(5, 100, 9).check().unwrap(),
    )
    .unwrap();
    let after = score(&refined);
    let v_after = refined.value_at(mdp.initial_coordinates()).unwrap();
    assert!(rounds[0].added > 0);
    assert_eq!(
        refined.averager.n_points(),
        n_before + rounds.iter().map(|r| r.added).sum::<usize>()
    );
    assert!(
        rounds
            .iter()
            .all(|r| r.max_disagreement <= 1.0 && r.judged > 0)
    );
    // The split cells bring V(b̃₀) towards the optimum ≈ 19.37 ...
    assert!(
        (v_after - 19.37).abs() < (v_before - 19.37).abs(),
        "V(b0) {v_before} -> {v_after}, rounds {rounds:?}"
    );
    // ... and the policy does not get worse beyond the noise of the evaluation.
    assert!(
        after.ci95.1 >= before.ci95.0,
        "{:?} -> {:?}",
        before.ci95,
        after.ci95
    );
}

#[test]
fn refinement_keeps_the_belief_metric() {
    use belief_mdp::{BeliefKnn, SupportAverager};
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    // The coarse support of the test above (4 grid nodes), as a 1-NN set
    // between beliefs.
    let settings = PlanParams::new(SupportKind::Grid, 4).check().unwrap();
    let grid = support_averager(&training(&model), mdp.initial_coordinates(), &settings).unwrap();
    let averager = SupportAverager::Belief(BeliefKnn::new(&c, grid.points(), 1).unwrap());
    let coarse = solve(&mdp, averager, &settings).unwrap();
    let (refined, rounds) = refine(
        &mdp,
        coarse,
        &settings,
        &RefineParams::new(2, 100, 9).check().unwrap(),
    )
    .unwrap();
    assert!(rounds[0].added > 0, "{rounds:?}");
    match &refined.averager {
        SupportAverager::Belief(b) => {
            assert_eq!(b.n_points(), refined.values().len());
            // Every support point's belief is its reconstruction.
            for i in 0..b.n_points() {
                let x = b.point(i)[0];
                assert!(
                    (b.belief(i)[0] - x).abs() < 1e-12
                        && (b.belief(i)[1] - (1.0 - x)).abs() < 1e-12
                );
            }
        }
        other => panic!("refinement changed the metric: {other:?}"),
    }
}
