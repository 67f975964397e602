//! The capped plan (`solve_capped`): its values are the fixed point of the
//! capped backup, recomputed here from the model's exact posteriors, and
//! never above the uncapped plan's.
//! The cap is Tiger's QMDP function at γ = 0.5, below the γ = 0.95 plan's
//! values near certainty, so that it binds (QMDP at the planned discount is
//! far above every value here and would test nothing). It is not an upper
//! bound of the γ = 0.95 problem, so V ≤ cap at the support beliefs (which
//! holds for the fast informed bound) is not asserted.

mod common;

use belief_filter::mdp::{QFunction, QParams, Resets, mdp_q};
use belief_mdp::support::SupportKind;
use belief_mdp::{
    Averager, BeliefKnn, BeliefMdp, CapRule, IdentityCompressor, PlanParams, SupportAverager,
    solve, solve_capped, solve_capped_floored, solve_capped_with, support_averager,
};
use pomdp_model::Pomdp;

/// QMDP's Q(s, a) of `model` at discount `gamma`.
fn qmdp(model: &Pomdp, gamma: f64) -> QFunction {
    mdp_q(
        model,
        gamma,
        Resets::for_discount(gamma),
        &QParams::default(),
    )
    .unwrap()
    .0
}

/// The 1-NN belief-metric averager over `model`'s training beliefs.
fn knn(model: &Pomdp, c: &IdentityCompressor, k: usize) -> BeliefKnn {
    let mdp = BeliefMdp::new(model, c).unwrap();
    let settings = PlanParams::new(SupportKind::Training, 500).check().unwrap();
    let points = support_averager(
        &common::training(model),
        mdp.initial_coordinates(),
        &settings,
    )
    .unwrap()
    .points();
    BeliefKnn::new(c, points, k).unwrap()
}

fn check(model: &Pomdp, k: usize) {
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(model, &c).unwrap();
    let settings = PlanParams::new(SupportKind::Training, 500).check().unwrap();
    let upper = qmdp(model, 0.5);
    let averager = knn(model, &c, k);
    let capped = solve_capped(&mdp, averager.clone(), &upper, &settings, &|| {}).unwrap();
    // `solve_capped` is the min rule.
    let min = solve_capped_with(
        &mdp,
        averager.clone(),
        &upper,
        CapRule::Min,
        &settings,
        &|| {},
    )
    .unwrap();
    assert_eq!(capped.values(), min.values());
    let plain = solve(&mdp, SupportAverager::Belief(averager.clone()), &settings).unwrap();
    let (v, u) = (capped.values(), plain.values());
    let gamma = model.discount();
    let mut binding = 0;
    for i in 0..averager.n_points() {
        let b = averager.belief(i);
        assert!(
            v[i] <= u[i] + 1e-9,
            "point {i}: {} above uncapped {}",
            v[i],
            u[i]
        );
        // The capped backup, from the exact posteriors of the support belief.
        let backup = (0..model.n_actions())
            .map(|a| {
                let t = mdp.exact_transition(&(), b, a).unwrap();
                let future: f64 = t
                    .successors
                    .iter()
                    .map(|s| {
                        let bound = upper.value(&s.coordinates);
                        let value = averager.value_of_belief(&s.coordinates, v);
                        if value > bound {
                            binding += 1;
                        }
                        s.probability * value.min(bound)
                    })
                    .sum();
                t.reward + gamma * future
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (backup - v[i]).abs() <= 1e-6,
            "point {i}: V = {}, capped backup {backup}",
            v[i]
        );
    }
    // The cap must bind somewhere, or the test checks nothing.
    assert!(binding > 0, "the cap never binds");
    assert_eq!(capped.tabular.n_states(), averager.n_points());
}

#[test]
fn capped_values_are_the_fixed_point_of_the_capped_backup_with_one_neighbour() {
    check(&common::tiger(0.95), 1);
}

#[test]
fn capped_values_are_the_fixed_point_of_the_capped_backup_with_three_neighbours() {
    check(&common::tiger(0.95), 3);
}

#[test]
fn a_discount_of_one_is_refused() {
    let model = common::tiger(1.0);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let settings = PlanParams::new(SupportKind::Training, 500).check().unwrap();
    let upper = qmdp(&common::tiger(0.95), 0.5);
    let err = solve_capped(&mdp, knn(&model, &c, 1), &upper, &settings, &|| {}).unwrap_err();
    assert!(err.to_string().contains("discount"), "{err}");
}

/// The residual rule's values are the fixed point of its backup,
/// `R + γ Σ_z p_z min(U(b'_z) + mean_nn (V_j − U(r_j)), U(b'_z))`, recomputed
/// from the exact posteriors; with U Tiger's own QMDP bound (which dominates
/// its one-step lookahead) no value is above U at its support belief.
fn check_residual(k: usize) {
    let model = common::tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let settings = PlanParams::new(SupportKind::Training, 500).check().unwrap();
    let upper = qmdp(&model, 0.95);
    let averager = knn(&model, &c, k);
    let plan = solve_capped_with(
        &mdp,
        averager.clone(),
        &upper,
        CapRule::Residual,
        &settings,
        &|| {},
    )
    .unwrap();
    let v = plan.values();
    let residuals: Vec<f64> = (0..averager.n_points())
        .map(|j| v[j] - upper.value(averager.belief(j)))
        .collect();
    let gamma = model.discount();
    let mut below = 0;
    for i in 0..averager.n_points() {
        let b = averager.belief(i);
        assert!(
            residuals[i] <= 1e-9,
            "point {i}: V = {} above the bound by {}",
            v[i],
            residuals[i]
        );
        if residuals[i] < -1e-6 {
            below += 1;
        }
        let backup = (0..model.n_actions())
            .map(|a| {
                let t = mdp.exact_transition(&(), b, a).unwrap();
                let future: f64 = t
                    .successors
                    .iter()
                    .map(|s| {
                        let bound = upper.value(&s.coordinates);
                        let carried = averager.value_of_belief(&s.coordinates, &residuals);
                        s.probability * (bound + carried).min(bound)
                    })
                    .sum();
                t.reward + gamma * future
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (backup - v[i]).abs() <= 1e-6,
            "point {i}: V = {}, residual backup {backup}",
            v[i]
        );
    }
    // QMDP is loose on Tiger (it never listens): the residuals must be
    // negative somewhere, or the rule was the bound itself.
    assert!(below > 0, "every value equals the bound");
}

#[test]
fn residual_values_are_the_fixed_point_of_the_residual_backup_with_one_neighbour() {
    check_residual(1);
}

#[test]
fn residual_values_are_the_fixed_point_of_the_residual_backup_with_three_neighbours() {
    check_residual(3);
}

/// `solve_capped_floored`: no floor is `solve_capped_with`; a floor raises
/// posterior values, so no support value falls and, with the floor at the
/// unfloored plan's median value, some rise; its values are the fixed point
/// of the floored backup `R + γ Σ_z p_z max(rule's value, floor)`; a NaN
/// floor is refused.
#[test]
fn the_floor_raises_posterior_values_to_it() {
    let model = common::tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let settings = PlanParams::new(SupportKind::Training, 500).check().unwrap();
    let upper = qmdp(&model, 0.95);
    let averager = knn(&model, &c, 3);
    let plan = |floor: f64| {
        solve_capped_floored(
            &mdp,
            averager.clone(),
            &upper,
            CapRule::Residual,
            floor,
            &settings,
            &|| {},
        )
    };
    let with = solve_capped_with(
        &mdp,
        averager.clone(),
        &upper,
        CapRule::Residual,
        &settings,
        &|| {},
    )
    .unwrap();
    let none = plan(f64::NEG_INFINITY).unwrap();
    assert_eq!(none.values(), with.values());
    let mut sorted = none.values().to_vec();
    sorted.sort_by(f64::total_cmp);
    let floor = sorted[sorted.len() / 2];
    let floored = plan(floor).unwrap();
    let (v, u) = (floored.values(), none.values());
    assert!(v.iter().zip(u).all(|(a, b)| *a >= b - 1e-9));
    assert!(
        v.iter().zip(u).any(|(a, b)| *a > b + 1e-6),
        "the floor binds"
    );
    let residuals: Vec<f64> = (0..averager.n_points())
        .map(|j| v[j] - upper.value(averager.belief(j)))
        .collect();
    for (i, &vi) in v.iter().enumerate() {
        let backup = (0..model.n_actions())
            .map(|a| {
                let t = mdp.exact_transition(&(), averager.belief(i), a).unwrap();
                let future: f64 = t
                    .successors
                    .iter()
                    .map(|s| {
                        let bound = upper.value(&s.coordinates);
                        let carried = averager.value_of_belief(&s.coordinates, &residuals);
                        s.probability * (bound + carried).min(bound).max(floor)
                    })
                    .sum();
                t.reward + model.discount() * future
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((vi - backup).abs() < 1e-4, "point {i}: {vi} vs {backup}");
    }
    let err = plan(f64::NAN).unwrap_err();
    assert!(err.to_string().contains("floor"), "{err}");
}
