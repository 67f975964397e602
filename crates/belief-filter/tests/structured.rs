//! A structured model with a visible part (a robot position beside a hidden
//! person on a corridor, motion as a stencil, no tables) implements
//! `FilterModel`, and filtering through it equals filtering the same problem
//! written out as a tabular POMDP.

use belief_filter::{FilterModel, filter};
use pomdp_model::{CsrMatrix, Pomdp, Space};

const CELLS: usize = 12;
const SEEN: f64 = 0.9;

/// The person moves by a stencil (stay 0.5, each side 0.25, reflected at the
/// ends); the robot (visible) stays (action 0) or steps right (action 1); it
/// sees the person (observation 1) with probability 0.9 within one cell.
struct Corridor;

impl Corridor {
    fn stencil(s: usize) -> Vec<(usize, f64)> {
        let left = if s == 0 { 0 } else { s - 1 };
        let right = (s + 1).min(CELLS - 1);
        let mut row = vec![(s, 0.5)];
        for n in [left, right] {
            match row.iter_mut().find(|(c, _)| *c == n) {
                Some(entry) => entry.1 += 0.25,
                None => row.push((n, 0.25)),
            }
        }
        row
    }

    fn p_seen(robot: usize, person: usize) -> f64 {
        if robot.abs_diff(person) <= 1 {
            SEEN
        } else {
            0.0
        }
    }

    fn likelihood(robot: usize, person: usize, z: usize) -> f64 {
        let p = Self::p_seen(robot, person);
        if z == 1 { p } else { 1.0 - p }
    }
}

impl FilterModel for Corridor {
    type Visible = usize;
    fn n_hidden(&self) -> usize {
        CELLS
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn n_observations(&self) -> usize {
        2
    }
    fn next_visible(&self, robot: &usize, action: usize) -> usize {
        (robot + action).min(CELLS - 1)
    }
    fn predict(&self, _: &usize, belief: &[f64], _: usize, out: &mut [f64]) {
        out.fill(0.0);
        for (s, &p) in belief.iter().enumerate() {
            for (n, w) in Self::stencil(s) {
                out[n] += p * w;
            }
        }
    }
    fn observation_likelihoods(&self, robot: &usize, predicted: &[f64], _: usize, out: &mut [f64]) {
        for (z, slot) in out.iter_mut().enumerate() {
            *slot = (0..CELLS)
                .map(|s| predicted[s] * Self::likelihood(*robot, s, z))
                .sum();
        }
    }
    fn condition(&self, robot: &usize, predicted: &[f64], _: usize, z: usize, out: &mut [f64]) {
        for (s, slot) in out.iter_mut().enumerate() {
            *slot = predicted[s] * Self::likelihood(*robot, s, z);
        }
    }
}

/// The same problem as a table, for a robot standing at `robot` after the step.
fn tabular(robot: usize) -> Pomdp {
    let t = CsrMatrix::from_rows(CELLS, (0..CELLS).map(Corridor::stencil)).unwrap();
    let o = CsrMatrix::from_rows(
        2,
        (0..CELLS).map(|s| {
            vec![
                (0, 1.0 - Corridor::p_seen(robot, s)),
                (1, Corridor::p_seen(robot, s)),
            ]
        }),
    )
    .unwrap();
    Pomdp::builder(
        Space::numbered(CELLS),
        Space::numbered(1),
        Space::numbered(2),
    )
    .transition(0, t)
    .observation(0, o)
    .build()
    .unwrap()
}

#[test]
fn the_structured_filter_equals_the_tabular_one() {
    let model = Corridor;
    let mut robot = 0;
    let mut belief = vec![1.0 / CELLS as f64; CELLS];
    let mut reference = belief.clone();
    // Walk right, seeing nothing, then see the person.
    let steps = [(1, 0), (1, 0), (0, 0), (1, 0), (1, 1), (0, 1), (1, 0)];
    for (action, z) in steps {
        let (next, b) = filter::step(&model, &robot, &belief, action, z).unwrap();
        assert_eq!(next, (robot + action).min(CELLS - 1));
        let table = tabular(next);
        reference = filter::step(&table, &(), &reference, 0, z).unwrap().1;
        for (x, y) in b.iter().zip(&reference) {
            assert!((x - y).abs() < 1e-14, "{b:?} vs {reference:?}");
        }
        let lik = filter::observation_likelihoods(
            &model,
            &next,
            &filter::predict(&model, &robot, &belief, action).unwrap(),
            action,
        )
        .unwrap();
        assert!((lik.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        robot = next;
        belief = b;
    }
    // Having seen the person next to the robot, the belief is concentrated there.
    let near: f64 = (robot.saturating_sub(2)..=(robot + 2).min(CELLS - 1))
        .map(|s| belief[s])
        .sum();
    assert!(near > 0.9, "{belief:?}");
}
