//! Perseus speed: backups per second on Hallway (60 states, 5 actions, 21
//! observations) and the time to a gap of 1% of the fast informed bound at
//! b₀ on 4x3 (11 states). Both read `../shared/data/pomdp` and skip with a
//! message when it is absent.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pbvi::{BoundsParams, PerseusParams, solve, upper_bounds};
use pomdp_model::Pomdp;

fn shared(name: &str) -> Option<Pomdp> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/pomdp")
        .join(name);
    if !path.exists() {
        eprintln!("skipping the {name} bench: {} is absent", path.display());
        return None;
    }
    Some(pomdp_model::load(&path).unwrap())
}

/// 20 iterations on Hallway; the throughput is the lower- and upper-bound
/// backups those iterations perform (the same every run).
fn hallway_backups(c: &mut Criterion) {
    let Some(model) = shared("Hallway.pomdp") else {
        return;
    };
    let params = PerseusParams {
        max_iterations: 20,
        ..Default::default()
    };
    let (_, info) = solve(&model, &params).unwrap();
    let last = info.last();
    let backups = (last.lower_backups + last.upper_backups) as u64;
    let mut group = c.benchmark_group("hallway");
    group.throughput(Throughput::Elements(backups));
    group.bench_function("perseus_20_iterations", |b| {
        b.iter(|| black_box(solve(&model, &params).unwrap()))
    });
    group.finish();
}

/// Iterations until UB(b₀) − LB(b₀) ≤ 1% of the fast informed bound at b₀.
fn gap_one_percent(c: &mut Criterion) {
    let Some(model) = shared("4x3.95.POMDP") else {
        return;
    };
    let fib = upper_bounds(&model, &BoundsParams::default())
        .unwrap()
        .fib_value(model.initial_belief());
    let params = PerseusParams {
        max_iterations: 10_000,
        target_gap: Some(0.01 * fib.abs()),
        ..Default::default()
    };
    c.bench_function("4x3_time_to_gap_1_percent", |b| {
        b.iter(|| black_box(solve(&model, &params).unwrap()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(5));
    targets = hallway_backups, gap_one_percent
}
criterion_main!(benches);
