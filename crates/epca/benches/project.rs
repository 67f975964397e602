//! `project`: one 20,230-state belief onto 6 bases fitted to 500 sparse
//! blobs (cold start from the mean coordinates, and warm-started).

use criterion::{Criterion, criterion_group, criterion_main};
use epca::{Compressor, Distributions, Epca};

mod grid;

fn bench_project(c: &mut Criterion) {
    let data = grid::blobs(500, 1);
    let d = grid::WIDTH * grid::HEIGHT;
    let dist = Distributions::new(&data, d).expect("valid blobs");
    let model = Epca::params(6)
        .max_iterations(30)
        .seed(3)
        .fit(dist)
        .expect("fit");
    let fresh = grid::blobs(1, 99);
    let warm = model.project(&fresh, None).expect("project");
    let mut group = c.benchmark_group("project");
    group.bench_function("cold_20230_states_6_bases", |b| {
        b.iter(|| {
            model
                .project(std::hint::black_box(&fresh), None)
                .expect("project")
        })
    });
    group.bench_function("warm_20230_states_6_bases", |b| {
        b.iter(|| {
            model
                .project(std::hint::black_box(&fresh), Some(&warm))
                .expect("project")
        })
    });
    group.finish();
}

criterion_group!(benches, bench_project);
criterion_main!(benches);
