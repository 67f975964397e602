//! Building T̃* over 1,000 support points of the compressed belief MDP of a
//! 200-state, 4-action, 100-observation POMDP (a noisy ring), and value
//! iteration on the result.

use std::hint::black_box;
use std::time::Duration;

use belief_filter::BeliefSet;
use belief_mdp::support::{self, SupportKind};
use belief_mdp::{BeliefMdp, PlanParams, collect_default, support_averager};
use criterion::{Criterion, criterion_group, criterion_main};
use epca::{Compressor, Distributions, Epca, Pca};
use fvi::{BuildParams, ViParams, build_tabular, value_iteration};
use pomdp_model::{CsrMatrix, Pomdp, Space};

const STATES: usize = 200;
const OBSERVATIONS: usize = 100;
const BASES: usize = 3;
const POINTS: usize = 1000;

/// A ring of 200 cells. Actions: step left, step right (0.8 intended, 0.1
/// each neighbour), stay (0.9, 0.05 each side), and declare (stay, reward 10
/// at cell 0, −10 elsewhere). Each observation is one of 100 arcs of two
/// cells: the true arc with 0.6, each neighbouring arc with 0.2. Moves cost
/// 0.1; γ = 0.95.
fn ring() -> Pomdp {
    let n = STATES;
    let band = |stay: f64, left: f64, right: f64| {
        CsrMatrix::from_triplets(
            n,
            n,
            (0..n).flat_map(move |s| {
                [
                    (s, (s + n - 1) % n, left),
                    (s, s, stay),
                    (s, (s + 1) % n, right),
                ]
            }),
        )
        .unwrap()
    };
    let arcs = OBSERVATIONS;
    let observe = CsrMatrix::from_triplets(
        n,
        arcs,
        (0..n).flat_map(|s| {
            let z = s / 2;
            [
                (s, (z + arcs - 1) % arcs, 0.2),
                (s, z, 0.6),
                (s, (z + 1) % arcs, 0.2),
            ]
        }),
    )
    .unwrap();
    let mut rewards = vec![-0.1; n * 4];
    for s in 0..n {
        rewards[s * 4 + 3] = if s == 0 { 10.0 } else { -10.0 };
    }
    Pomdp::builder(
        Space::numbered(n),
        Space::numbered(4),
        Space::numbered(arcs),
    )
    .discount(0.95)
    .transition(0, band(0.1, 0.8, 0.1))
    .transition(1, band(0.1, 0.1, 0.8))
    .transition(2, band(0.9, 0.05, 0.05))
    .transition(3, CsrMatrix::identity(n))
    .observation(0, observe.clone())
    .observation(1, observe.clone())
    .observation(2, observe.clone())
    .observation(3, observe)
    .rewards(rewards)
    .build()
    .unwrap()
}

fn bench_compressor<C: Compressor>(
    c: &mut Criterion,
    name: &str,
    model: &Pomdp,
    beliefs: &BeliefSet,
    compressor: &C,
) {
    let training = support::compress_beliefs(compressor, beliefs).unwrap();
    let mdp = BeliefMdp::new(model, compressor).unwrap();
    let settings = PlanParams::new(SupportKind::Grid, POINTS).check().unwrap();
    let averager = support_averager(&training, mdp.initial_coordinates(), &settings).unwrap();
    assert_eq!(fvi::Averager::n_points(&averager), POINTS);
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("build 1000 points", |b| {
        b.iter(|| black_box(build_tabular(&mdp, &averager, &BuildParams::default()).unwrap()))
    });
    let tabular = build_tabular(&mdp, &averager, &BuildParams::default()).unwrap();
    let params = ViParams::new(model.discount()).tolerance(1e-6);
    group.bench_function("value iteration", |b| {
        b.iter(|| black_box(value_iteration(&tabular, &params).unwrap()))
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    let model = ring();
    let beliefs = collect_default(&model, 500, 0.5, 1).unwrap();
    let data = Distributions::new(beliefs.as_column_major(), STATES).unwrap();
    let pca = Pca::params(BASES).fit(data).unwrap();
    bench_compressor(c, "pca-3", &model, &beliefs, &pca);
    let epca = Epca::params(BASES).seed(1).fit(data).unwrap();
    bench_compressor(c, "epca-3", &model, &beliefs, &epca);
}

criterion_group!(belief_mdp, benches);
criterion_main!(belief_mdp);
