//! Parsing speed of the largest shared benchmark, `RockSample_7_8.pomdp.gz`
//! (12,545 states, 19 MB of text), when the shared folder is present
//! (`BELIEFCOMP_POMDP_DIR` or `../shared/data/pomdp` beside the workspace);
//! and of the same model written back out and read from memory.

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

criterion_group!(benches, parse);
criterion_main!(benches);
