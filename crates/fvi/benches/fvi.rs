//! Building T̃* and running value iteration on a synthetic continuous MDP
//! whose cost per action model mimics the compressed belief MDP of
//! section 6 (reconstruct, predict, one Bayes update and a projection per
//! observation), plus raw averager lookups at tens of thousands of points.

use std::collections::HashMap;
use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fvi::{
    ActionModel, Averager, BuildParams, ContinuousMdp, GridAverager, KnnAverager, KnnWeighting,
    ViParams, build_tabular, value_iteration,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const STATES: usize = 200;
const DIM: usize = 5;
const ACTIONS: usize = 4;
const OBSERVATIONS: usize = 100;
/// Projection sweeps per successor (a real E-PCA projection iterates eq. 26).
const SWEEPS: usize = 3;

/// A belief-MDP look-alike: a point `x ∈ [-1, 1]^5` is "reconstructed" to
/// `b = softmax(U x)` over 200 hidden states; action `a` shifts `b` (a
/// sparse three-band transition), each of 100 observations has likelihood
/// `p(z|b_a) = Σ_s O(z|s) b_a(s)`, and the successor is `b_a` updated by `z`
/// and projected back with a few sweeps of `x' += Uᵀ(b' − softmax(U x'))/4`.
struct SyntheticBeliefMdp {
    basis: Vec<f64>,
    /// `obs[z * STATES + s] = O(z | s)`, each column summing to one.
    obs: Vec<f64>,
    rewards: Vec<f64>,
    terminal: f64,
}

impl SyntheticBeliefMdp {
    fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let basis = (0..STATES * DIM)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let mut obs: Vec<f64> = (0..OBSERVATIONS * STATES)
            .map(|_| rng.random::<f64>().powi(8))
            .collect();
        for s in 0..STATES {
            let total: f64 = (0..OBSERVATIONS).map(|z| obs[z * STATES + s]).sum();
            (0..OBSERVATIONS).for_each(|z| obs[z * STATES + s] /= total);
        }
        let rewards = (0..STATES * ACTIONS)
            .map(|_| rng.random_range(-1.0..0.0))
            .collect();
        Self {
            basis,
            obs,
            rewards,
            terminal: 0.05,
        }
    }

    fn reconstruct(&self, x: &[f64], b: &mut [f64]) {
        for (s, bs) in b.iter_mut().enumerate() {
            let row = &self.basis[s * DIM..(s + 1) * DIM];
            *bs = row.iter().zip(x).map(|(u, v)| u * v).sum::<f64>().exp();
        }
        let total: f64 = b.iter().sum();
        b.iter_mut().for_each(|v| *v /= total);
    }
}

impl ContinuousMdp for SyntheticBeliefMdp {
    type Error = std::convert::Infallible;

    fn dim(&self) -> usize {
        DIM
    }

    fn n_actions(&self) -> usize {
        ACTIONS
    }

    fn action_model(&self, x: &[f64], a: usize) -> Result<ActionModel, Self::Error> {
        let mut b = vec![0.0; STATES];
        self.reconstruct(x, &mut b);
        let reward = (0..STATES)
            .map(|s| self.rewards[s * ACTIONS + a] * b[s])
            .sum();
        let shift = a + 1;
        let b_a: Vec<f64> = (0..STATES)
            .map(|s| {
                0.6 * b[(s + STATES - shift) % STATES]
                    + 0.2 * b[(s + STATES - shift + 1) % STATES]
                    + 0.2 * b[(s + STATES - shift - 1) % STATES]
            })
            .collect();
        let mut successors = Vec::with_capacity(OBSERVATIONS);
        let (mut post, mut recon) = (vec![0.0; STATES], vec![0.0; STATES]);
        for z in 0..OBSERVATIONS {
            let o = &self.obs[z * STATES..(z + 1) * STATES];
            let p: f64 = o.iter().zip(&b_a).map(|(l, v)| l * v).sum();
            post.iter_mut()
                .zip(o.iter().zip(&b_a))
                .for_each(|(q, (l, v))| *q = l * v / p);
            let mut next = x.to_vec();
            for _ in 0..SWEEPS {
                self.reconstruct(&next, &mut recon);
                for (d, nd) in next.iter_mut().enumerate() {
                    let g: f64 = (0..STATES)
                        .map(|s| self.basis[s * DIM + d] * (post[s] - recon[s]))
                        .sum();
                    *nd = (*nd + 0.25 * g).clamp(-1.0, 1.0);
                }
            }
            successors.push((p * (1.0 - self.terminal), next));
        }
        Ok(ActionModel {
            reward,
            successors,
            terminal_probability: self.terminal,
        })
    }
}

/// The synthetic model's answers precomputed at every support point: the
/// build then costs only the averager, the row merge and the clone the
/// trait's `ActionModel` return implies.
struct Replay {
    index: HashMap<Vec<u64>, usize>,
    models: Vec<Vec<ActionModel>>,
}

impl Replay {
    fn new(mdp: &SyntheticBeliefMdp, avg: &dyn Averager) -> Self {
        let key = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let index = (0..avg.n_points())
            .map(|i| (key(avg.point(i)), i))
            .collect();
        let models = (0..avg.n_points())
            .map(|i| {
                (0..ACTIONS)
                    .map(|a| mdp.action_model(avg.point(i), a).unwrap())
                    .collect()
            })
            .collect();
        Self { index, models }
    }
}

impl ContinuousMdp for Replay {
    type Error = std::convert::Infallible;

    fn dim(&self) -> usize {
        DIM
    }

    fn n_actions(&self) -> usize {
        ACTIONS
    }

    fn action_model(&self, x: &[f64], a: usize) -> Result<ActionModel, Self::Error> {
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        Ok(self.models[self.index[&key]][a].clone())
    }
}

fn random_points(seed: u64, n: usize, dim: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| (0..dim).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect()
}

fn bench_model(c: &mut Criterion) {
    let mdp = SyntheticBeliefMdp::new(1);
    let x = random_points(2, 1, DIM).remove(0);
    let mut group = c.benchmark_group("synthetic_model");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3));
    group.bench_function("action_model_100_successors", |bench| {
        bench.iter(|| mdp.action_model(black_box(&x), 1).unwrap())
    });
    group.finish();
}

fn bench_build_and_solve(c: &mut Criterion) {
    let mdp = SyntheticBeliefMdp::new(1);
    let knn = KnnAverager::nearest_neighbour(&random_points(3, 1000, DIM)).unwrap();
    let knn4 = KnnAverager::new(
        &random_points(3, 1000, DIM),
        4,
        KnnWeighting::InverseDistance,
    )
    .unwrap();
    let grid = GridAverager::multilinear(&[-1.0; DIM], &[1.0; DIM], &[4; DIM]).unwrap();
    let averagers: [(&str, &dyn Averager); 3] = [
        ("knn1_1000", &knn),
        ("knn4_idw_1000", &knn4),
        ("multilinear_4^5", &grid),
    ];
    let mut group = c.benchmark_group("build_tabular");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("belief_like_model/knn1_1000", |bench| {
        bench.iter(|| build_tabular(&mdp, &knn, &BuildParams::default()).unwrap())
    });
    for (name, avg) in averagers {
        let replay = Replay::new(&mdp, avg);
        group.bench_function(BenchmarkId::new("replayed_model", name), |bench| {
            bench.iter(|| build_tabular(&replay, avg, &BuildParams::default()).unwrap())
        });
    }
    group.finish();

    let mut group = c.benchmark_group("value_iteration");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    for (name, avg) in averagers {
        let tab = build_tabular(&mdp, avg, &BuildParams::default()).unwrap();
        for gamma in [1.0, 0.95] {
            let params = ViParams::new(gamma).tolerance(1e-9);
            let id = BenchmarkId::new(format!("{name}_nnz{}", tab.nnz()), format!("gamma{gamma}"));
            group.bench_function(id, |bench| {
                bench.iter(|| value_iteration(&tab, &params).unwrap())
            });
        }
    }
    group.finish();
}

fn bench_lookups(c: &mut Criterion) {
    let mut group = c.benchmark_group("knn_1000_queries");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3));
    group.throughput(Throughput::Elements(1000));
    for (dim, n) in [(5, 10_000), (5, 50_000), (10, 50_000)] {
        let points = random_points(4, n, dim);
        let queries = random_points(5, 1000, dim);
        for k in [1, 4] {
            let knn = KnnAverager::new(&points, k, KnnWeighting::Uniform).unwrap();
            let mut w = Vec::new();
            group.bench_function(
                BenchmarkId::new(format!("kdtree_d{dim}_n{n}"), k),
                |bench| {
                    bench.iter(|| {
                        for q in &queries {
                            knn.weights(black_box(q), &mut w);
                        }
                    })
                },
            );
        }
        // Brute force for scale: what a linear scan of all points costs.
        group.bench_function(BenchmarkId::new(format!("scan_d{dim}_n{n}"), 1), |bench| {
            bench.iter(|| {
                queries
                    .iter()
                    .map(|q| {
                        points
                            .iter()
                            .map(|p| p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum::<f64>())
                            .fold(f64::INFINITY, f64::min)
                    })
                    .sum::<f64>()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_model, bench_build_and_solve, bench_lookups);
criterion_main!(benches);
