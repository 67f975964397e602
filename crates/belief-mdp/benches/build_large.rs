//! Issue 14, section 3: building T̃* (Table 2, steps 2-3) for 2,000 support
//! points of a 20,230-state model (the people scenario's 238 × 85 grid at
//! 0.2 m) with 6 E-PCA bases and 8 actions.
//!
//! The model is generated, not read from the map: a cell of the 238 × 85
//! grid (a torus) is the hidden state; the 8 actions are the compass moves
//! (0.8 to the cell aimed at, 0.1 stay, 0.05 to each of the two moves 45°
//! off); the observation is the third of the grid (by column) the cell lies
//! in, correct with 0.8 and 0.1 for each other third. Every transition and
//! observation matrix is sparse (4 and 3 entries a row); no |S| × |S|
//! matrix exists. The support is the 500 compressed training beliefs plus
//! 1,500 midpoints of pairs of them (1-nearest-neighbour weights, as the
//! people controllers use), so 2,000 points.

use std::hint::black_box;
use std::time::Duration;

use belief_mdp::BeliefMdp;
use criterion::{Criterion, criterion_group, criterion_main};
use fvi::{BuildParams, build_tabular};

#[path = "support/build_large.rs"]
mod setup;

fn benches(c: &mut Criterion) {
    let model = setup::grid_model();
    let (epca, averager) = setup::fit_and_support(&model);
    let mdp = BeliefMdp::new(&model, &epca).unwrap();
    let mut group = c.benchmark_group("grid-20230 epca-6");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(120));
    group.bench_function("build T* (2000 points, 8 actions)", |b| {
        b.iter(|| black_box(build_tabular(&mdp, &averager, &BuildParams::default()).unwrap()))
    });
    group.finish();
}

criterion_group!(build_large, benches);
criterion_main!(build_large);
