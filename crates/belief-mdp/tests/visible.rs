//! Planning with a visible part: the plain case (`Visible = ()`) gives the
//! plain planner's values, and a mixed-observability model gives the values
//! of the same problem written as a flat POMDP over the product state space.

mod common;

use belief_filter::{Controller, FilterModel, GenerativeModel, Outcome};
use belief_mdp::support::SupportKind;
use belief_mdp::{
    BeliefMdp, Checked, EvaluationParams, IdentityCompressor, PlanParams, VisibleBeliefMdp,
    VisibleController, VisibleSupport, evaluate, solve, solve_visible, support_averager,
};
use common::{tiger, training};
use fvi::{Averager, KnnAverager, KnnWeighting};
use rand::{Rng, RngCore};

const POSES: usize = 3;
const LEFT: usize = 0;
const RIGHT: usize = 1;
const OPEN: usize = 2;
const GAMMA: f64 = 0.9;

fn next_pose(v: usize, a: usize) -> usize {
    match a {
        LEFT => v.saturating_sub(1),
        RIGHT => (v + 1).min(POSES - 1),
        _ => v,
    }
}

/// P(z | pose, h): at pose 2 the hidden bit shows (z = h + 1) half the
/// time; elsewhere, and the other half, z = 0.
fn reading(pose: usize, h: usize) -> [f64; 3] {
    let mut p = [0.0; 3];
    if pose == POSES - 1 {
        p[0] = 0.5;
        p[h + 1] = 0.5;
    } else {
        p[0] = 1.0;
    }
    p
}

fn reward(pose: usize, h: usize, a: usize) -> f64 {
    match (a, pose) {
        (OPEN, 0) if h == 0 => 1.0,
        (OPEN, 0) => -1.0,
        _ => -0.1,
    }
}

/// The robot's pose (0, 1, 2) is visible; a static hidden bit h decides
/// whether `open` at pose 0 pays +1 or −1, and resets to pose 1 with a
/// uniform belief. Pose 2 shows h half the time.
struct Mixed;

impl FilterModel for Mixed {
    type Visible = usize;
    fn n_hidden(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        3
    }
    fn n_observations(&self) -> usize {
        3
    }
    fn next_visible(&self, v: &usize, a: usize) -> usize {
        next_pose(*v, a)
    }
    fn predict(&self, _: &usize, b: &[f64], _: usize, out: &mut [f64]) {
        out.copy_from_slice(b);
    }
    fn observation_likelihoods(&self, v: &usize, p: &[f64], _: usize, out: &mut [f64]) {
        out.fill(0.0);
        for (h, &q) in p.iter().enumerate() {
            for (z, r) in reading(*v, h).iter().enumerate() {
                out[z] += q * r;
            }
        }
    }
    fn condition(&self, v: &usize, p: &[f64], _: usize, z: usize, out: &mut [f64]) {
        for h in 0..2 {
            out[h] = p[h] * reading(*v, h)[z];
        }
    }
}

impl GenerativeModel for Mixed {
    fn discount(&self) -> f64 {
        GAMMA
    }
    fn initial(&self) -> (usize, Vec<f64>) {
        (1, vec![0.5, 0.5])
    }
    fn sample_initial(&self, rng: &mut dyn RngCore) -> (usize, usize) {
        (1, rng.random_range(0..2))
    }
    fn step(&self, v: &usize, h: usize, a: usize, rng: &mut dyn RngCore) -> Outcome<usize> {
        let next = next_pose(*v, a);
        let u: f64 = rng.random();
        let r = reading(next, h);
        let z = if u < r[0] {
            0
        } else if u < r[0] + r[1] {
            1
        } else {
            2
        };
        Outcome {
            visible: next,
            hidden: h,
            observation: z,
            reward: reward(*v, h, a),
            reset: a == OPEN && *v == 0,
        }
    }
    fn expected_reward(&self, v: &usize, b: &[f64], a: usize) -> f64 {
        (0..2).map(|h| b[h] * reward(*v, h, a)).sum()
    }
    fn reset_probability(&self, v: &usize, _: &[f64], a: usize) -> f64 {
        f64::from(u8::from(a == OPEN && *v == 0))
    }
}

/// The same problem over the product states `s = 2 v + h`, the pose
/// observed through the observation `3 v' + z`.
struct Flat;

impl FilterModel for Flat {
    type Visible = ();
    fn n_hidden(&self) -> usize {
        2 * POSES
    }
    fn n_actions(&self) -> usize {
        3
    }
    fn n_observations(&self) -> usize {
        3 * POSES
    }
    fn next_visible(&self, _: &(), _: usize) {}
    fn predict(&self, _: &(), b: &[f64], a: usize, out: &mut [f64]) {
        out.fill(0.0);
        for (s, &p) in b.iter().enumerate() {
            out[2 * next_pose(s / 2, a) + s % 2] += p;
        }
    }
    fn observation_likelihoods(&self, _: &(), p: &[f64], _: usize, out: &mut [f64]) {
        out.fill(0.0);
        for (s, &q) in p.iter().enumerate() {
            for (z, r) in reading(s / 2, s % 2).iter().enumerate() {
                out[3 * (s / 2) + z] += q * r;
            }
        }
    }
    fn condition(&self, _: &(), p: &[f64], _: usize, z: usize, out: &mut [f64]) {
        for (s, o) in out.iter_mut().enumerate() {
            *o = if z / 3 == s / 2 {
                p[s] * reading(s / 2, s % 2)[z % 3]
            } else {
                0.0
            };
        }
    }
}

impl GenerativeModel for Flat {
    fn discount(&self) -> f64 {
        GAMMA
    }
    fn initial(&self) -> ((), Vec<f64>) {
        ((), vec![0.0, 0.0, 0.5, 0.5, 0.0, 0.0])
    }
    fn sample_initial(&self, rng: &mut dyn RngCore) -> ((), usize) {
        ((), 2 + rng.random_range(0..2))
    }
    fn step(&self, _: &(), s: usize, a: usize, rng: &mut dyn RngCore) -> Outcome<()> {
        let o = Mixed.step(&(s / 2), s % 2, a, rng);
        Outcome {
            visible: (),
            hidden: 2 * o.visible + o.hidden,
            observation: 3 * o.visible + o.observation,
            reward: o.reward,
            reset: o.reset,
        }
    }
    fn expected_reward(&self, _: &(), b: &[f64], a: usize) -> f64 {
        b.iter()
            .enumerate()
            .map(|(s, p)| p * reward(s / 2, s % 2, a))
            .sum()
    }
    fn reset_probability(&self, _: &(), b: &[f64], a: usize) -> f64 {
        if a == OPEN { b[0] + b[1] } else { 0.0 }
    }
}

/// The beliefs over h that the problem can reach: unknown, h = 0, h = 1.
const BELIEFS: [[f64; 2]; 3] = [[0.5, 0.5], [1.0, 0.0], [0.0, 1.0]];

/// A 1-NN averager over the compressed reachable beliefs.
fn group(mdp: &BeliefMdp<'_, Mixed, IdentityCompressor>) -> KnnAverager {
    let points: Vec<Vec<f64>> = BELIEFS
        .iter()
        .map(|b| mdp.compress(b, None).unwrap())
        .collect();
    KnnAverager::new(&points, 1, KnnWeighting::Uniform).unwrap()
}

/// Planning on the training support to a 1e-12 tolerance, for exact comparisons.
fn tight_params() -> Checked<PlanParams> {
    let params = PlanParams {
        tolerance: 1e-12,
        ..PlanParams::new(SupportKind::Training, 100)
    };
    params.check().unwrap()
}

/// One 1-NN group of the three beliefs per pose.
fn every_pose(
    mdp: &BeliefMdp<'_, Mixed, IdentityCompressor>,
) -> VisibleSupport<usize, KnnAverager> {
    VisibleSupport::new((0..POSES).map(|v| (v, group(mdp))).collect()).unwrap()
}

fn flat_belief(v: usize, b: &[f64; 2]) -> Vec<f64> {
    let mut x = vec![0.0; 2 * POSES];
    x[2 * v] = b[0];
    x[2 * v + 1] = b[1];
    x
}

#[test]
fn mixed_planning_equals_planning_on_the_flat_product_pomdp() {
    let params = tight_params();
    // Mixed: one 1-NN group of the three beliefs per pose.
    let c2 = IdentityCompressor::new(2).unwrap();
    let mixed = BeliefMdp::new(&Mixed, &c2).unwrap();
    let support = every_pose(&mixed);
    let vmdp = VisibleBeliefMdp::new(&mixed, &support).unwrap();
    let plan = solve_visible(&vmdp, &params, &|_| {}).unwrap();
    // Flat: the nine product beliefs, 1-NN.
    let c6 = IdentityCompressor::new(2 * POSES).unwrap();
    let flat = BeliefMdp::new(&Flat, &c6).unwrap();
    let points: Vec<Vec<f64>> = (0..POSES)
        .flat_map(|v| BELIEFS.iter().map(move |b| flat_belief(v, b)))
        .map(|b| flat.compress(&b, None).unwrap())
        .collect();
    let knn = KnnAverager::new(&points, 1, KnnWeighting::Uniform).unwrap();
    let tabular = fvi::build_tabular(&flat, &knn, &fvi::BuildParams::default()).unwrap();
    let flat_values = fvi::value_iteration(&tabular, &fvi::ViParams::new(GAMMA).tolerance(1e-12))
        .unwrap()
        .values;
    let mut checked = 0;
    for i in 0..support.n_points() {
        let (&v, x) = support.support_point(i);
        let b = mixed.reconstruct(x).unwrap();
        let b = [b[0], b[1]];
        let y = flat.compress(&flat_belief(v, &b), None).unwrap();
        let j = knn.nearest_point(&y);
        assert_eq!(knn.point(j), y.as_slice());
        let (m, f) = (plan.solution.values[i], flat_values[j]);
        assert!(
            (m - f).abs() < 1e-9,
            "pose {v}, belief {b:?}: mixed {m}, flat {f}"
        );
        checked += 1;
    }
    assert_eq!(checked, 9);
    // Not a trivial problem: knowing h at pose 1 is worth more than not.
    let at = |v: usize, b: usize| plan.solution.values[v * 3 + b];
    assert!(at(1, 1) > at(1, 0) + 0.1, "{} vs {}", at(1, 1), at(1, 0));
}

#[test]
fn the_mixed_controller_plays_the_plan_without_failures() {
    let params = PlanParams::new(SupportKind::Training, 100).check().unwrap();
    let c2 = IdentityCompressor::new(2).unwrap();
    let mixed = BeliefMdp::new(&Mixed, &c2).unwrap();
    let support = every_pose(&mixed);
    let vmdp = VisibleBeliefMdp::new(&mixed, &support).unwrap();
    let plan = solve_visible(&vmdp, &params, &|_| {}).unwrap();
    let controller = VisibleController::new(&vmdp, &plan.solution.values).unwrap();
    // Unknown h at pose 1: go and look (right), not gamble at pose 0.
    let mut probe = controller.clone();
    let mut rng = belief_mdp::trial_rng(0, 0);
    assert_eq!(probe.act(&1, &[0.5, 0.5], &mut rng), RIGHT);
    assert_eq!(probe.act(&0, &[1.0, 0.0], &mut rng), OPEN);
    let eval = EvaluationParams {
        trials: 200,
        horizon: 60,
        seed: 11,
    }
    .check()
    .unwrap();
    let e = evaluate(&Mixed, || controller.clone(), &eval).unwrap();
    assert_eq!(controller.failures().failures, 0);
    assert_eq!(controller.failures().fallbacks, 0);
    // The plan's value at the start is what the controller earns, within the CI.
    let v0 = plan.solution.values[3];
    let half = (e.ci95.1 - e.ci95.0) / 2.0;
    assert!(
        (e.mean - v0).abs() < half + 0.1,
        "{} vs {v0} ± {half}",
        e.mean
    );
    // A pose without support points is a counted failure, never a panic.
    let support1 = VisibleSupport::new(vec![(1usize, group(&mixed))]).unwrap();
    let vmdp1 = VisibleBeliefMdp::new(&mixed, &support1).unwrap();
    let values1 = vec![0.0; 3];
    let mut lost1 = VisibleController::new(&vmdp1, &values1).unwrap();
    assert_eq!(lost1.act(&2, &[0.5, 0.5], &mut rng), 0);
    assert_eq!(lost1.failures().fallbacks, 1);
}

#[test]
fn with_no_visible_part_the_values_are_the_plain_planners() {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let params = PlanParams::new(SupportKind::Training, 60).check().unwrap();
    let averager = support_averager(&training(&model), mdp.initial_coordinates(), &params).unwrap();
    let plain = solve(&mdp, averager.clone(), &params).unwrap();
    let support = VisibleSupport::new(vec![((), averager)]).unwrap();
    let vmdp = VisibleBeliefMdp::new(&mdp, &support).unwrap();
    let visible = solve_visible(&vmdp, &params, &|_| {}).unwrap();
    assert_eq!(plain.values().len(), visible.solution.values.len());
    for (i, (p, v)) in plain
        .values()
        .iter()
        .zip(&visible.solution.values)
        .enumerate()
    {
        assert_eq!(p.to_bits(), v.to_bits(), "point {i}: {p} vs {v}");
    }
}

#[test]
fn refinement_with_a_visible_part_only_adds_points_and_moves_v_to_the_exact_value() {
    use belief_mdp::RefineParams;
    use belief_mdp::refine::refine_visible;
    let params = tight_params();
    let c2 = IdentityCompressor::new(2).unwrap();
    let mixed = BeliefMdp::new(&Mixed, &c2).unwrap();
    // A coarse support: "h unknown" and "h = 0" at every pose, no "h = 1":
    // the posterior "h = 1" that pose 2 shows half the time falls into the
    // cell of "h unknown", so the model expects to see h = 0 there again
    // and again and overvalues the start. (The opposite support, without
    // "h = 0", undervalues looking: its policy never looks, so its
    // episodes never disagree with it and nothing is split.)
    let coarse: Vec<Vec<f64>> = BELIEFS[..2]
        .iter()
        .map(|b| mixed.compress(b, None).unwrap())
        .collect();
    let groups = (0..POSES)
        .map(|v| {
            let knn = KnnAverager::new(&coarse, 1, KnnWeighting::Uniform).unwrap();
            (v, knn)
        })
        .collect();
    let support = VisibleSupport::new(groups).unwrap();
    let vmdp = VisibleBeliefMdp::new(&mixed, &support).unwrap();
    let plan = solve_visible(&vmdp, &params, &|_| {}).unwrap();
    let x0 = support.encode(&1, mixed.initial_coordinates()).unwrap();
    let v_before = support.interpolate(&x0, &plan.solution.values);
    let before: Vec<Vec<f64>> = (0..support.n_points())
        .map(|i| support.point(i).to_vec())
        .collect();
    let refine = RefineParams::new(4, 60, 3).check().unwrap();
    let (refined, refined_plan, rounds) =
        refine_visible(&mixed, support, plan, &params, &refine, &|_| {}).unwrap();
    assert!(rounds[0].added > 0, "{rounds:?}");
    assert_eq!(
        refined.n_points(),
        before.len() + rounds.iter().map(|r| r.added).sum::<usize>()
    );
    // Never removed: every old point is still a support point.
    let after: Vec<Vec<f64>> = (0..refined.n_points())
        .map(|i| refined.point(i).to_vec())
        .collect();
    assert!(before.iter().all(|p| after.contains(p)));
    assert_eq!(refined_plan.solution.values.len(), refined.n_points());
    // V at the start moves towards its value on the support of every
    // reachable belief (exact here: the first test).
    let v_after = refined.interpolate(&x0, &refined_plan.solution.values);
    let full = VisibleSupport::new((0..POSES).map(|v| (v, group(&mixed))).collect()).unwrap();
    let exact_plan = solve_visible(
        &VisibleBeliefMdp::new(&mixed, &full).unwrap(),
        &params,
        &|_| {},
    )
    .unwrap();
    let exact = full.interpolate(&x0, &exact_plan.solution.values);
    assert!(
        (v_after - exact).abs() < (v_before - exact).abs(),
        "{v_before} -> {v_after} (exact {exact}): {rounds:?}"
    );
    assert_eq!(rounds.last().unwrap().value_initial, v_after);
}
