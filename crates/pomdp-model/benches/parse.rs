//! Parsing speed of the largest shared benchmark, `RockSample_7_8.pomdp.gz`
//! (12,545 states, 19 MB of text), when the shared folder is present
//! (`BELIEFCOMP_POMDP_DIR` or `../shared/data/pomdp` beside the workspace);
//! and of the same model written back out and read from memory; and of a
//! file declaring 80,000 named states (issue 16: the former quadratic name
//! check took 24 s on it).

use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use pomdp_model::format;

fn rocksample() -> Option<PathBuf> {
    let dir = match std::env::var_os("BELIEFCOMP_POMDP_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/pomdp"),
    };
    let path = dir.join("RockSample_7_8.pomdp.gz");
    path.is_file().then_some(path)
}

fn parse(c: &mut Criterion) {
    let Some(path) = rocksample() else {
        eprintln!("parse bench skipped: RockSample_7_8.pomdp.gz not found");
        return;
    };
    let mut group = c.benchmark_group("rocksample_7_8");
    group.sample_size(10);
    group.bench_function("read .pomdp.gz", |b| {
        b.iter(|| format::read_pomdp_file(&path).expect("valid file"))
    });
    let model = format::read_pomdp_file(&path).expect("valid file");
    let text = format::to_pomdp_string(&model).expect("writable");
    group.bench_function("read text from memory", |b| {
        b.iter(|| format::read_pomdp_str(&text).expect("valid text"))
    });
    group.bench_function("write text", |b| {
        b.iter(|| format::to_pomdp_string(&model).expect("writable"))
    });
    group.finish();
}

/// 80,000 named states, one action, one observation, and a statement naming
/// the last state (about 0.9 MB of text).
fn named_states(c: &mut Criterion) {
    let n = 80_000;
    let mut text = String::from("discount: 0.9\nvalues: reward\nstates:");
    for i in 0..n {
        text.push_str(&format!(" state-{i}"));
    }
    text.push_str("\nactions: a\nobservations: z\nT: a identity\nO: a uniform\n");
    text.push_str(&format!("R: a : state-{} : * : * 1\n", n - 1));
    let mut group = c.benchmark_group("named_states_80k");
    group.sample_size(10);
    group.bench_function("read", |b| {
        b.iter(|| format::read_pomdp_str(&text).expect("valid text"))
    });
    group.finish();
}

criterion_group!(benches, parse, named_states);
criterion_main!(benches);
