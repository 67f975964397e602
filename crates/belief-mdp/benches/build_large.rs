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

use belief_mdp::support::compress_beliefs;
use belief_mdp::{BeliefMdp, collect_default};
use criterion::{Criterion, criterion_group, criterion_main};
use epca::{Distributions, Epca};
use fvi::{BuildParams, KnnAverager, KnnWeighting, build_tabular};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const WIDTH: usize = 238;
const HEIGHT: usize = 85;
const BASES: usize = 6;
const BELIEFS: usize = 500;
const POINTS: usize = 2000;
/// The compass moves (dx, dy), counter-clockwise from east.
const MOVES: [(isize, isize); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

fn cell(x: isize, y: isize) -> usize {
    let x = x.rem_euclid(WIDTH as isize) as usize;
    let y = y.rem_euclid(HEIGHT as isize) as usize;
    y * WIDTH + x
}

/// The generated 20,230-state, 8-action, 3-observation model.
fn grid_model() -> Pomdp {
    let n = WIDTH * HEIGHT;
    let moves = |a: usize| {
        CsrMatrix::from_triplets(
            n,
            n,
            (0..n).flat_map(move |s| {
                let (x, y) = ((s % WIDTH) as isize, (s / WIDTH) as isize);
                let to = |m: usize| cell(x + MOVES[m % 8].0, y + MOVES[m % 8].1);
                [
                    (s, to(a), 0.8),
                    (s, s, 0.1),
                    (s, to(a + 1), 0.05),
                    (s, to(a + 7), 0.05),
                ]
            }),
        )
        .unwrap()
    };
    let third = |s: usize| 3 * (s % WIDTH) / WIDTH;
    let observe = CsrMatrix::from_triplets(
        n,
        3,
        (0..n).flat_map(|s| (0..3).map(move |z| (s, z, if z == third(s) { 0.8 } else { 0.1 }))),
    )
    .unwrap();
    let mut rewards = vec![-1.0; n * 8];
    rewards[..8].iter_mut().for_each(|r| *r = 10.0);
    let mut builder = Pomdp::builder(Space::numbered(n), Space::numbered(8), Space::numbered(3))
        .discount(0.95)
        .rewards(rewards)
        .initial_belief(vec![1.0 / n as f64; n]);
    for a in 0..8 {
        builder = builder
            .transition(a, moves(a))
            .observation(a, observe.clone());
    }
    builder.build().unwrap()
}

fn benches(c: &mut Criterion) {
    let model = grid_model();
    let beliefs = collect_default(&model, BELIEFS, 0.5, 1).unwrap();
    let data = Distributions::new(beliefs.as_column_major(), model.n_states()).unwrap();
    let epca = Epca::params(BASES)
        .max_iterations(50)
        .seed(1)
        .fit(data)
        .unwrap();
    let mut points = compress_beliefs(&epca, &beliefs).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    while points.len() < POINTS {
        let (i, j) = (rng.random_range(0..BELIEFS), rng.random_range(0..BELIEFS));
        let mid = points[i]
            .iter()
            .zip(&points[j])
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        points.push(mid);
    }
    let averager = KnnAverager::new(&points, 1, KnnWeighting::Uniform).unwrap();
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
