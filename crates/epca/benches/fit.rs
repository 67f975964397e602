//! `fit`: 500 distributions of 20,230 states (sparse blobs on a 238 × 85
//! grid), l = 6, a fixed number of sweeps; batched path for 50 sweeps and
//! both paths for 5 sweeps, so the ratio per sweep can be read off.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use epca::{Distributions, Epca};

mod grid;

fn bench_fit(c: &mut Criterion) {
    let data = grid::blobs(500, 1);
    let d = grid::WIDTH * grid::HEIGHT;
    let dist = Distributions::new(&data, d).expect("valid blobs");
    let params = |sweeps| {
        Epca::params(6)
            .max_iterations(sweeps)
            .tolerance(0.0)
            .refine_steps(0)
            .seed(3)
            .check()
            .expect("valid parameters")
    };
    let mut group = c.benchmark_group("fit");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    let p50 = params(50);
    group.measurement_time(Duration::from_secs(40));
    group.bench_function("batched_50_sweeps", |b| {
        b.iter(|| p50.fit(dist).expect("fit"))
    });
    let p5 = params(5);
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("batched_5_sweeps", |b| {
        b.iter(|| p5.fit(dist).expect("fit"))
    });
    group.measurement_time(Duration::from_secs(60));
    group.bench_function("straightforward_5_sweeps", |b| {
        b.iter(|| p5.fit_unbatched(dist, |_| {}).expect("fit"))
    });
    group.finish();
}

criterion_group!(benches, bench_fit);
criterion_main!(benches);
