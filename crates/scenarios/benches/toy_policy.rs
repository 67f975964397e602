//! Issue 14, section 3: 10,000 trials of the toy-40 E-PCA controllers
//! (the `fixtures/toy.toml` policy instance, 4 bases, 2,000 training
//! beliefs as the support, as `cargo xtask reproduce toy` plans it), and
//! building T̃* on that support.
//!
//! Each evaluation starts from a fresh controller, so its memo of
//! projections starts empty: what is measured is one trial set as the
//! reproduction runs it.

use std::hint::black_box;
use std::time::Duration;

use belief_mdp::support::{SupportKind, compress_beliefs};
use belief_mdp::{
    BeliefMdp, CompressedController, CompressedModelController, EvaluationParams, PlanParams,
    evaluate, solve, support_averager,
};
use criterion::{Criterion, criterion_group, criterion_main};
use fvi::{BuildParams, build_tabular};
use scenarios::toy::{collect_toy_beliefs, fit_epca};
use scenarios::{Toy, ToyExperiment};

const BASES: usize = 4;
const TRIALS: usize = 10_000;
const SEED: u64 = 2005;

fn benches(c: &mut Criterion) {
    let settings = ToyExperiment::from_toml(include_str!("../../../fixtures/toy.toml")).unwrap();
    let p = &settings.policy;
    let toy = Toy::new(p.model.clone()).unwrap();
    let training = collect_toy_beliefs(&toy, &p.collection, SEED).unwrap();
    let model = fit_epca(&training, BASES, &p.epca, SEED + 1, None).unwrap();
    let mdp = BeliefMdp::new(toy.pomdp(), &model).unwrap();
    let coordinates = compress_beliefs(&model, &training).unwrap();
    let plan_params = PlanParams::new(SupportKind::Training, p.grid_points)
        .check()
        .unwrap();
    let averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_params).unwrap();
    let plan = solve(&mdp, averager.clone(), &plan_params).unwrap();
    let trials = EvaluationParams {
        trials: TRIALS,
        horizon: p.horizon,
        seed: SEED + 4,
    }
    .check()
    .unwrap();

    let mut group = c.benchmark_group("toy-40 epca-4");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(60));
    group.bench_function("build T* (2000 support points)", |b| {
        b.iter(|| black_box(build_tabular(&mdp, &averager, &BuildParams::default()).unwrap()))
    });
    group.bench_function("10000 trials, lookahead controller", |b| {
        b.iter(|| {
            let controller =
                CompressedController::new(&mdp, &plan.averager, plan.values()).unwrap();
            black_box(evaluate(toy.pomdp(), || controller.clone(), &trials).unwrap())
        })
    });
    group.bench_function("10000 trials, paper's controller", |b| {
        b.iter(|| {
            let controller =
                CompressedModelController::new(&mdp, &plan.averager, plan.values()).unwrap();
            black_box(evaluate(toy.pomdp(), || controller.clone(), &trials).unwrap())
        })
    });
    group.finish();
}

criterion_group!(toy_policy, benches);
criterion_main!(toy_policy);
