//! One exact filter step on a people-finding-sized model: 238 × 85 cells
//! (20,230 hidden states), a 9-neighbour Brownian stencil for the person's
//! motion, and a sparse sensor: a robot at the map's centre sees the person
//! in a 31 × 31 window with probability 0.99 (observation 1 + cell index);
//! elsewhere, or on a miss, it receives "not seen" (observation 0).
//!
//! `cargo bench -p belief-filter --bench filter`

use belief_filter::filter;
use criterion::{Criterion, criterion_group, criterion_main};
use pomdp_model::{CsrMatrix, Pomdp, Space};

const WIDTH: usize = 238;
const HEIGHT: usize = 85;
const STAY: f64 = 0.2;
const MOVE: f64 = 0.1;
const SEEN: f64 = 0.99;
const WINDOW: usize = 15;

fn cell(x: usize, y: usize) -> usize {
    y * WIDTH + x
}

/// The person stays with 0.2 and steps to each of the 8 neighbours with 0.1;
/// steps off the map stay instead.
fn stencil() -> CsrMatrix {
    let rows = (0..HEIGHT)
        .flat_map(|y| (0..WIDTH).map(move |x| (x, y)))
        .map(|(x, y)| {
            let mut row = Vec::with_capacity(9);
            let mut stay = STAY;
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    if dx == 0 && dy == 0 {
                        continue;
                    }
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if (0..WIDTH as i64).contains(&nx) && (0..HEIGHT as i64).contains(&ny) {
                        row.push((cell(nx as usize, ny as usize), MOVE));
                    } else {
                        stay += MOVE;
                    }
                }
            }
            row.push((cell(x, y), stay));
            row
        });
    CsrMatrix::from_rows(WIDTH * HEIGHT, rows).expect("valid stencil")
}

fn sensor() -> CsrMatrix {
    let (cx, cy) = (WIDTH / 2, HEIGHT / 2);
    let rows = (0..HEIGHT)
        .flat_map(|y| (0..WIDTH).map(move |x| (x, y)))
        .map(|(x, y)| {
            if x.abs_diff(cx) <= WINDOW && y.abs_diff(cy) <= WINDOW {
                vec![(0, 1.0 - SEEN), (1 + cell(x, y), SEEN)]
            } else {
                vec![(0, 1.0)]
            }
        });
    CsrMatrix::from_rows(WIDTH * HEIGHT + 1, rows).expect("valid sensor")
}

fn people_model() -> Pomdp {
    let n = WIDTH * HEIGHT;
    Pomdp::builder(
        Space::numbered(n),
        Space::numbered(1),
        Space::numbered(n + 1),
    )
    .transition(0, stencil())
    .observation(0, sensor())
    .build()
    .expect("valid model")
}

fn bench(c: &mut Criterion) {
    let m = people_model();
    let uniform = m.initial_belief().to_vec();
    // A belief shaped by a few steps of motion and misses, as in collection.
    let mut belief = uniform.clone();
    for _ in 0..5 {
        belief = filter::step(&m, &(), &belief, 0, 0)
            .expect("a miss is possible")
            .1;
    }
    let mut group = c.benchmark_group("people_20230_states");
    group.bench_function("predict", |b| {
        b.iter(|| filter::predict(&m, &(), &belief, 0).unwrap())
    });
    let predicted = filter::predict(&m, &(), &belief, 0).unwrap();
    group.bench_function("likelihoods (20,231 observations)", |b| {
        b.iter(|| filter::observation_likelihoods(&m, &(), &predicted, 0).unwrap())
    });
    group.bench_function("update on 'not seen'", |b| {
        b.iter(|| filter::update(&m, &(), &predicted, 0, 0).unwrap())
    });
    group.bench_function("predict + update ('not seen')", |b| {
        b.iter(|| filter::step(&m, &(), &belief, 0, 0).unwrap())
    });
    let seen = 1 + cell(WIDTH / 2, HEIGHT / 2);
    group.bench_function("predict + update ('seen at the centre')", |b| {
        b.iter(|| filter::step(&m, &(), &belief, 0, seen).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
