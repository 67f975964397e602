//! With l = |S| − 1 bases of the normalised E-PCA link, a compressed plan
//! must be the full-belief plan: the compression then loses nothing, so any
//! gap is a fault of the belief MDP (reward, successors or averaging).

use belief_filter::BeliefSet;
use belief_mdp::support::{self, SupportKind};
use belief_mdp::{
    BeliefKnn, BeliefMdp, IdentityCompressor, PlanParams, SupportAverager, collect_default, solve,
    support_averager,
};
use epca::{Compressor, Distributions, Epca};
use pomdp_model::Pomdp;

/// V(b̃₀) of the plan on the training beliefs with 1-NN between beliefs.
fn planned<C: Compressor + Clone + 'static>(model: &Pomdp, c: &C, beliefs: &BeliefSet) -> f64 {
    let mdp = BeliefMdp::new(model, c).unwrap();
    let training = support::compress_beliefs(c, beliefs).unwrap();
    let settings = PlanParams::new(SupportKind::Training, 500).check().unwrap();
    let points = support_averager(&training, mdp.initial_coordinates(), &settings)
        .unwrap()
        .points();
    let averager = SupportAverager::Belief(BeliefKnn::new(c, points, 1).unwrap());
    let plan = solve(&mdp, averager, &settings).unwrap();
    plan.value_at(mdp.initial_coordinates()).unwrap()
}

fn check(file: &str) {
    let path = format!("../../../shared/data/pomdp/{file}");
    let Ok(model) = pomdp_model::load(&path) else {
        println!("skipped: {path} is not available");
        return;
    };
    let n = model.n_states();
    let beliefs = collect_default(&model, 500, 0.5, 0).unwrap();
    let full = planned(&model, &IdentityCompressor::new(n).unwrap(), &beliefs);
    let data = Distributions::new(beliefs.as_column_major(), n).unwrap();
    let epca = Epca::normalized(n - 1).ridge(1e-8).fit(data).unwrap();
    let compressed = planned(&model, &epca, &beliefs);
    assert!(
        (compressed - full).abs() <= 0.01 * full.abs(),
        "{file}: E-PCA with {} bases plans {compressed}, the full belief {full}",
        n - 1
    );
}

#[test]
fn full_rank_epca_plans_like_the_full_belief_on_tiger() {
    check("tiger.95.POMDP");
}

#[test]
fn full_rank_epca_plans_like_the_full_belief_on_4x3() {
    check("4x3.95.POMDP");
}
