//! The setup of the `build_large` bench (issue 14, section 3), shared with
//! the `build_large_profile` example: a generated 20,230-state, 8-action,
//! 3-observation model on a 238 × 85 torus, its 6-basis E-PCA fit and
//! 2,000 support points (the 500 compressed training beliefs plus 1,500
//! midpoints of pairs of them) with 1-nearest-neighbour weights.

use belief_mdp::collect_default;
use belief_mdp::support::compress_beliefs;
use epca::{Distributions, Epca, EpcaModel, Exponential};
use fvi::{KnnAverager, KnnWeighting};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub const WIDTH: usize = 238;
pub const HEIGHT: usize = 85;
pub const BASES: usize = 6;
pub const BELIEFS: usize = 500;
pub const POINTS: usize = 2000;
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
pub fn grid_model() -> Pomdp {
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

/// The bench's E-PCA fit (500 collected beliefs, 50 sweeps, seed 1) and
/// support averager (2,000 points, 1-NN) for `model`.
pub fn fit_and_support(model: &Pomdp) -> (EpcaModel<Exponential>, KnnAverager) {
    let beliefs = collect_default(model, BELIEFS, 0.5, 1).unwrap();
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
    (epca, averager)
}
