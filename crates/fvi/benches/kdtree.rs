//! Our kd-tree against `kiddo`'s `ImmutableKdTree` on the queries the
//! planner makes (issue 14, section 4): 1-NN and k-NN (k = 4, 8) in 3, 6 and
//! 8 dimensions over 10³, 10⁴ and 10⁵ points. The points are uniform in the
//! unit cube; each query is a point of the set moved by up to 0.05 on every
//! axis (a successor lands near a support point). Each sample runs 1,000
//! queries. Before timing, the two trees' answers are compared on every
//! query (indices in order), and the bench stops if they differ.
//!
//! `cargo bench -p fvi --bench kdtree`

use std::hint::black_box;
use std::num::NonZero;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fvi::KdTree;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const QUERIES: usize = 1000;

fn uniform<const K: usize>(rng: &mut ChaCha8Rng, n: usize) -> Vec<[f64; K]> {
    (0..n)
        .map(|_| std::array::from_fn(|_| rng.random::<f64>()))
        .collect()
}

fn bench_dim<const K: usize>(c: &mut Criterion, n: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64((K * 1_000_003 + n) as u64);
    let points = uniform::<K>(&mut rng, n);
    let queries: Vec<[f64; K]> = (0..QUERIES)
        .map(|_| {
            let p = points[rng.random_range(0..n)];
            std::array::from_fn(|i| p[i] + 0.1 * (rng.random::<f64>() - 0.5))
        })
        .collect();
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    let ours = KdTree::new(K, &flat).expect("finite points");
    let theirs: ImmutableKdTree<f64, K> = ImmutableKdTree::new_from_slice(&points);

    let mut group = c.benchmark_group(format!("kdtree_d{K}_n{n}"));
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    group.throughput(Throughput::Elements(QUERIES as u64));
    let mut out = Vec::new();
    for k in [1usize, 4, 8] {
        // Same answers, or no timing.
        for q in &queries {
            ours.k_nearest(q, k, &mut out);
            let mine: Vec<usize> = out.iter().map(|&(i, _)| i).collect();
            let other: Vec<usize> = if k == 1 {
                vec![theirs.nearest_one::<SquaredEuclidean>(q).item as usize]
            } else {
                theirs
                    .nearest_n::<SquaredEuclidean>(q, NonZero::new(k).unwrap())
                    .iter()
                    .map(|nn| nn.item as usize)
                    .collect()
            };
            assert_eq!(mine, other, "d = {K}, n = {n}, k = {k}, query {q:?}");
        }
        group.bench_function(BenchmarkId::new("fvi", k), |b| {
            b.iter(|| {
                for q in &queries {
                    ours.k_nearest(black_box(q), k, &mut out);
                }
                out.len()
            })
        });
        if k == 1 {
            group.bench_function(BenchmarkId::new("kiddo", k), |b| {
                b.iter(|| {
                    queries
                        .iter()
                        .map(|q| theirs.nearest_one::<SquaredEuclidean>(black_box(q)).item)
                        .sum::<u64>()
                })
            });
        } else {
            let k = NonZero::new(k).unwrap();
            group.bench_function(BenchmarkId::new("kiddo", k), |b| {
                b.iter(|| {
                    queries
                        .iter()
                        .map(|q| theirs.nearest_n::<SquaredEuclidean>(black_box(q), k).len())
                        .sum::<usize>()
                })
            });
        }
    }
    group.finish();
}

/// Ties: the points of a 10 × 10 × 10 lattice and queries at the centres
/// of its cells and edges, each equally far from 2 to 8 points. Ours
/// answers with the lowest indices (the determinism the averagers promise);
/// prints how many of kiddo's answers name other points of the same
/// distance.
fn tie_check() {
    let points: Vec<[f64; 3]> = (0..1000)
        .map(|i| [(i / 100) as f64, ((i / 10) % 10) as f64, (i % 10) as f64])
        .collect();
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    let ours = KdTree::new(3, &flat).expect("finite points");
    let theirs: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&points);
    let mut out = Vec::new();
    for k in [1usize, 4, 8] {
        let (mut queries, mut differ) = (0, 0);
        for i in 0..9 {
            for j in 0..9 {
                for (dz, z0) in [(0.5, 0.0), (0.0, 3.0)] {
                    let q = [i as f64 + 0.5, j as f64 + 0.5, z0 + dz];
                    ours.k_nearest(&q, k, &mut out);
                    let mine: Vec<u64> = out.iter().map(|&(i, _)| i as u64).collect();
                    let other: Vec<u64> = theirs
                        .nearest_n::<SquaredEuclidean>(&q, NonZero::new(k).unwrap())
                        .iter()
                        .map(|nn| nn.item)
                        .collect();
                    queries += 1;
                    differ += usize::from(mine != other);
                }
            }
        }
        eprintln!(
            "ties, k = {k}: kiddo's indices differ from the lowest-index answer on {differ} of {queries} queries"
        );
    }
}

fn bench_trees(c: &mut Criterion) {
    tie_check();
    for n in [1_000, 10_000, 100_000] {
        bench_dim::<3>(c, n);
        bench_dim::<6>(c, n);
        bench_dim::<8>(c, n);
    }
}

criterion_group!(benches, bench_trees);
criterion_main!(benches);
