//! Perseus speed: backups per second on Hallway (60 states, 5 actions, 21
//! observations, from `../shared/data/pomdp`, skipped with a message when
//! absent) and on the paper's 200-state toy (4 actions, 102 observations);
//! the time to a gap of 1% of the fast informed bound at b₀ on 4x3 (11
//! states, shared) and on the 40-state toy. The toy
//! models are built from `fixtures/toy.toml` as `cargo xtask reproduce toy`
//! builds them.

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

/// The toy instance `[compression.model]` (200 states) or `[policy.model]`
/// (40 states) of `fixtures/toy.toml`.
fn toy(large: bool) -> Pomdp {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/toy.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let settings = scenarios::ToyExperiment::from_toml(&text).unwrap();
    let config = if large {
        settings.compression.model
    } else {
        settings.policy.model
    };
    scenarios::Toy::new(config).unwrap().pomdp().clone()
}

/// One iteration on the 200-state toy (γ = 1, resets end the episode); the
/// throughput is its lower- and upper-bound backups.
fn toy200_backups(c: &mut Criterion) {
    let model = toy(true);
    let params = PerseusParams {
        max_iterations: 1,
        belief_steps: 500,
        ..Default::default()
    };
    let (_, info) = solve(&model, &params).unwrap();
    let last = info.last();
    let backups = (last.lower_backups + last.upper_backups) as u64;
    let mut group = c.benchmark_group("toy200");
    group.throughput(Throughput::Elements(backups));
    group.bench_function("perseus_1_iteration", |b| {
        b.iter(|| black_box(solve(&model, &params).unwrap()))
    });
    group.finish();
}

/// Iterations until UB(b₀) − LB(b₀) ≤ 1% of the fast informed bound at b₀
/// on the 40-state toy (as on 4x3).
fn toy40_gap_one_percent(c: &mut Criterion) {
    let model = toy(false);
    let fib = upper_bounds(&model, &BoundsParams::default())
        .unwrap()
        .fib_value(model.initial_belief());
    let params = PerseusParams {
        belief_steps: 500,
        max_iterations: 10_000,
        target_gap: Some(0.01 * fib.abs()),
        ..Default::default()
    };
    let (_, info) = solve(&model, &params).unwrap();
    eprintln!(
        "toy40: FIB(b0) {fib:.4}; gap {:.4} after {} iterations ({})",
        info.last().gap(),
        info.last().iteration,
        info.stop
    );
    c.bench_function("toy40_time_to_gap_1_percent", |b| {
        b.iter(|| black_box(solve(&model, &params).unwrap()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(5));
    targets = hallway_backups, gap_one_percent, toy200_backups, toy40_gap_one_percent
}
criterion_main!(benches);
