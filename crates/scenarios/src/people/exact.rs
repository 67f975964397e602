//! The compressed controllers' planner with support points that keep the
//! exact belief they were compressed from (docs/people.md, "Planning").
//!
//! Table 2 recovers the belief of a support point from its coordinates
//! (eq. 28) before filtering it. On this problem that recovery is what
//! freezes the plan: the belief the robot has just seen is empty inside
//! the sensor's view, and a 6-basis reconstruction fills the hole back in
//! (measured: the predicted probability of finding the person in the next
//! step is on average 2.6 times the exact belief's), so the belief MDP
//! expects to find the person by staying where it already looked. Here a
//! support point that is a compressed sample belief keeps that belief: its
//! row of T̃* filters the exact belief, and only the successors pass
//! through the compression (to find their nearest support point in the
//! pose reached). A point without an exact belief (a refinement's mean)
//! is recovered as in Table 2. The controller ([`ExactLookahead`]) does
//! the same on the belief it keeps with the Bayes filter.

use std::collections::BTreeMap;

use belief_filter::{Controller, FilterModel, GenerativeModel, filter};
use belief_mdp::{
    Averager, BeliefMdp, BeliefMdpError, VisibleBeliefMdp, VisibleController, VisiblePlan,
    VisibleSupport, trial_rng,
};
use epca::Compressor;
use fvi::{
    ActionModel, BuildParams, ContinuousMdp, KnnAverager, KnnWeighting, ViParams,
    build_tabular_observed, value_iteration,
};
use rand::{Rng, RngCore};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::PeopleFinding;
use crate::ScenarioError;

/// Coordinates and exact belief of a support point within its pose.
type PosePoint = (Vec<f64>, Option<Vec<f64>>);

/// The compressor's reconstruction (eq. 28).
pub type Reconstruct<'a> = dyn Fn(&[f64]) -> Result<Vec<f64>, BeliefMdpError> + Sync + 'a;

/// A pose-grouped 1-NN support whose points may keep their exact belief.
#[derive(Debug, Clone)]
pub struct ExactSupport {
    /// The support (encoded points `[pose, b̃…]`).
    pub support: VisibleSupport<usize, KnnAverager>,
    /// Per support point, the belief it was compressed from (`None`: the
    /// reconstruction stands for it).
    pub beliefs: Vec<Option<Vec<f64>>>,
    /// Per support point, the reconstruction of its coordinates (eq. 28),
    /// when nearest neighbours are measured between reconstructions
    /// ([`ExactSupport::with_reconstructions`]); empty: Euclidean distance
    /// between coordinates.
    recon: Vec<Vec<f32>>,
    /// Per support point, what each move would see ([`view_features`]),
    /// when the nearest neighbour is chosen by it among the
    /// `feature_k` nearest ([`ExactSupport::with_view_features`]).
    features: Vec<Vec<f64>>,
    feature_k: usize,
    /// Choose, among the `feature_k` nearest, the point with the least
    /// total chance of finding the person after a move (pessimistic)
    /// instead of the one whose chances are nearest the belief's.
    least: bool,
    /// The first support point of each group.
    offsets: Vec<usize>,
}

impl ExactSupport {
    /// Groups `(pose, coordinates, exact belief)` points by pose, one group
    /// per pose of the model (`n_poses`); every group also holds b̃₀ with
    /// the initial belief. Points with the same pose and coordinates are
    /// kept once (the first).
    ///
    /// # Errors
    /// fvi refusing the points.
    pub fn new(
        n_poses: usize,
        points: Vec<(usize, Vec<f64>, Option<Vec<f64>>)>,
        initial: (&[f64], &[f64]),
    ) -> Result<Self, ScenarioError> {
        let mut per: Vec<Vec<PosePoint>> = vec![Vec::new(); n_poses];
        for (pose, x, b) in points {
            if !per[pose].iter().any(|(y, _)| *y == x) {
                per[pose].push((x, b));
            }
        }
        let mut beliefs = Vec::new();
        let mut groups = Vec::with_capacity(n_poses);
        for (pose, mut list) in per.into_iter().enumerate() {
            if !list.iter().any(|(y, _)| y == initial.0) {
                list.push((initial.0.to_vec(), Some(initial.1.to_vec())));
            }
            let coords: Vec<&[f64]> = list.iter().map(|(x, _)| x.as_slice()).collect();
            groups.push((pose, KnnAverager::new(&coords, 1, KnnWeighting::Uniform)?));
            beliefs.extend(list.into_iter().map(|(_, b)| b));
        }
        let support = VisibleSupport::new(groups)?;
        let mut offsets = vec![0];
        for g in 0..n_poses {
            offsets.push(offsets[g] + support.averager(g).n_points());
        }
        Ok(Self {
            support,
            beliefs,
            recon: Vec::new(),
            features: Vec::new(),
            feature_k: 0,
            least: false,
            offsets,
        })
    }

    /// Measures nearest neighbours by the L1 distance between
    /// reconstructions (eq. 28) instead of the Euclidean distance between
    /// coordinates: `reconstruct` is the compressor's.
    ///
    /// # Errors
    /// The compressor failing on a support point.
    pub fn with_reconstructions(
        mut self,
        reconstruct: &Reconstruct<'_>,
    ) -> Result<Self, ScenarioError> {
        self.recon = (0..self.support.n_points())
            .into_par_iter()
            .map(|i| {
                let r = reconstruct(self.support.support_point(i).1)?;
                Ok(r.into_iter().map(|v| v as f32).collect())
            })
            .collect::<Result<_, BeliefMdpError>>()?;
        Ok(self)
    }

    /// Chooses the nearest neighbour of a belief, among the `k` nearest in
    /// the pose's group (by the distance in use), as the one whose
    /// probabilities of finding the person after each move
    /// ([`view_features`]) are nearest in L1 (ties: the nearer point).
    /// `k` = 0 or 1 leaves the 1-NN as it is.
    ///
    /// # Errors
    /// The model or compressor failing at a support point.
    pub fn with_view_features<C: Compressor>(
        mut self,
        mdp: &BeliefMdp<'_, PeopleFinding, C>,
        k: usize,
    ) -> Result<Self, ScenarioError> {
        if k <= 1 {
            return Ok(self);
        }
        self.features = (0..self.support.n_points())
            .into_par_iter()
            .map(|i| {
                let (pose, x) = self.support.support_point(i);
                match &self.beliefs[i] {
                    Some(b) => view_features(mdp, *pose, b),
                    None => view_features(mdp, *pose, &mdp.reconstruct(x)?),
                }
            })
            .collect::<Result<_, BeliefMdpError>>()?;
        self.feature_k = k;
        Ok(self)
    }

    /// [`ExactSupport::with_view_features`], but choosing among the `k`
    /// nearest the point whose chances of finding the person after the
    /// moves sum to the least (a pessimistic nearest neighbour).
    ///
    /// # Errors
    /// As [`ExactSupport::with_view_features`].
    pub fn with_least_view<C: Compressor>(
        self,
        mdp: &BeliefMdp<'_, PeopleFinding, C>,
        k: usize,
    ) -> Result<Self, ScenarioError> {
        let mut s = self.with_view_features(mdp, k)?;
        s.least = k > 1;
        Ok(s)
    }

    /// Whether the nearest neighbour is the pessimistic one
    /// ([`ExactSupport::with_least_view`]).
    pub fn least_view(&self) -> bool {
        self.least
    }

    /// The `k` of [`ExactSupport::with_view_features`] (0: off).
    pub fn view_neighbours(&self) -> usize {
        self.feature_k
    }

    /// Whether nearest neighbours are measured between reconstructions.
    pub fn by_reconstruction(&self) -> bool {
        !self.recon.is_empty()
    }

    /// The nearest support point to `x` (encoded) in its group, `rx` the
    /// reconstruction of `x` (used when measuring between reconstructions),
    /// never `exclude` if the group has another point (ties: lowest index).
    fn nearest(
        &self,
        x: &[f64],
        rx: Option<&[f64]>,
        fx: Option<&[f64]>,
        exclude: Option<usize>,
    ) -> usize {
        let g = x[0] as usize;
        let (lo, hi) = (self.offsets[g], self.offsets[g + 1]);
        let d = |k: usize| -> f64 {
            match rx {
                Some(r) if !self.recon.is_empty() => self.recon[k]
                    .iter()
                    .zip(r)
                    .map(|(&p, q)| (f64::from(p) - q).abs())
                    .sum(),
                _ => self
                    .support
                    .point(k)
                    .iter()
                    .zip(x)
                    .skip(1)
                    .map(|(p, q)| (p - q) * (p - q))
                    .sum(),
            }
        };
        if let Some(fx) = fx
            && self.feature_k > 1
            && !self.features.is_empty()
        {
            let mut near: Vec<(f64, usize)> = (lo..hi)
                .filter(|&k| Some(k) != exclude || hi - lo == 1)
                .map(|k| (d(k), k))
                .collect();
            near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            near.truncate(self.feature_k);
            let f = |k: usize| -> f64 {
                if self.least {
                    return self.features[k].iter().sum();
                }
                self.features[k]
                    .iter()
                    .zip(fx)
                    .map(|(p, q)| (p - q).abs())
                    .sum()
            };
            return near
                .iter()
                .map(|&(dk, k)| (f(k), dk, k))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)))
                .map_or(lo, |(_, _, k)| k);
        }
        let mut best: Option<(usize, f64)> = None;
        for k in lo..hi {
            if Some(k) == exclude && hi - lo > 1 {
                continue;
            }
            let dk = d(k);
            if best.is_none_or(|(_, b)| dk < b) {
                best = Some((k, dk));
            }
        }
        best.map_or(lo, |(k, _)| k)
    }

    /// The support point a successor `x` (encoded) stands for, given the
    /// support point `parent` it came from: the nearest point of its
    /// pose's group, except that a successor nearest its own parent goes
    /// to the nearest other point of the group (if any). The belief has
    /// moved (one more step of the filter), and a self-loop would let the
    /// plan collect the parent's probability of finding the person at
    /// every step forever, while the real belief has just lost the mass
    /// in view (docs/people.md, "frozen" beliefs).
    /// `fx`: the belief's [`view_features`], when the support uses them.
    pub fn successor_point(
        &self,
        x: &[f64],
        parent: Option<usize>,
        rx: Option<&[f64]>,
        fx: Option<&[f64]>,
    ) -> usize {
        let nearest = self.nearest(x, rx, fx, None);
        if Some(nearest) != parent {
            return nearest;
        }
        self.nearest(x, rx, fx, parent)
    }

    /// The support point a belief (exact, or `None`: its reconstruction)
    /// with encoded coordinates `x` stands for.
    pub fn nearest_of(&self, x: &[f64], rx: Option<&[f64]>, fx: Option<&[f64]>) -> usize {
        self.nearest(x, rx, fx, None)
    }

    /// The points as `(pose, coordinates, exact belief)`.
    pub fn points(&self) -> Vec<(usize, Vec<f64>, Option<Vec<f64>>)> {
        (0..self.support.n_points())
            .map(|i| {
                let (v, x) = self.support.support_point(i);
                (*v, x.to_vec(), self.beliefs[i].clone())
            })
            .collect()
    }
}

/// The seen-pose support of the compressed controllers, keeping each
/// point's exact belief: each belief of `seen` (the search paths of
/// [`super::search_beliefs`]) compressed and put at the pose where it was
/// seen, so successive beliefs of a path are points of different groups
/// and a transition of the belief MDP moves to a belief that has been
/// through what the robot saw; 1-nearest-neighbour within the pose; at most
/// `per_pose` distinct points per pose (evenly thinned over their
/// lexicographic order), plus b̃₀ at every pose.
///
/// # Errors
/// Compression failures, or fvi refusing the points.
pub fn exact_seen_support<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    seen: &[(usize, Vec<f64>)],
    per_pose: usize,
) -> Result<ExactSupport, ScenarioError> {
    let n_poses = mdp.model().layout().nodes().len();
    let coordinates: Vec<Vec<f64>> = seen
        .par_iter()
        .map(|(_, b)| mdp.compress(b, None))
        .collect::<Result<_, _>>()?;
    let mut per: Vec<Vec<(Vec<f64>, usize)>> = vec![Vec::new(); n_poses];
    for (k, ((pose, _), x)) in seen.iter().zip(coordinates).enumerate() {
        per[*pose].push((x, k));
    }
    let mut points = Vec::new();
    for (pose, mut list) in per.into_iter().enumerate() {
        list.sort_by(|a, b| {
            a.0.iter()
                .zip(&b.0)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.1.cmp(&b.1))
        });
        list.dedup_by(|a, b| a.0 == b.0);
        let n = list.len();
        let chosen: Vec<usize> = if n <= per_pose {
            (0..n).collect()
        } else {
            (0..per_pose).map(|i| i * n / per_pose).collect()
        };
        for i in chosen {
            let (x, k) = &list[i];
            points.push((pose, x.clone(), Some(seen[*k].1.clone())));
        }
    }
    let b0 = mdp.model().initial().1;
    ExactSupport::new(n_poses, points, (mdp.initial_coordinates(), &b0))
}

/// What each move would see: per action, the probability of finding the
/// person in the step (0 for a move that leaves the pose unchanged), from
/// `(pose, belief)`, exact.
///
/// # Errors
/// The model failing.
pub fn view_features<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    pose: usize,
    belief: &[f64],
) -> Result<Vec<f64>, BeliefMdpError> {
    let model = mdp.model();
    (0..model.n_actions())
        .map(|a| {
            if model.next_visible(&pose, a) == pose {
                Ok(0.0)
            } else {
                Ok(mdp.exact_transition(&pose, belief, a)?.terminal_probability)
            }
        })
        .collect()
}

/// Per successor, its [`view_features`] (`None`: not used).
type Features = Vec<Option<Vec<f64>>>;

/// A transition with compressed successors (warm-started from `warm`) and,
/// when `support` uses them, each successor's [`view_features`].
fn compressed_transition<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: &ExactSupport,
    pose: usize,
    belief: &[f64],
    warm: Option<&[f64]>,
    action: usize,
) -> Result<(belief_mdp::BeliefTransition<usize>, Features), BeliefMdpError> {
    if support.view_neighbours() <= 1 {
        let t = mdp.transition(&pose, belief, warm, action)?;
        let n = t.successors.len();
        return Ok((t, vec![None; n]));
    }
    let mut t = mdp.exact_transition(&pose, belief, action)?;
    let mut features = Vec::with_capacity(t.successors.len());
    for s in &mut t.successors {
        features.push(Some(view_features(mdp, s.visible, &s.coordinates)?));
        s.coordinates = mdp.compress(&s.coordinates, warm)?;
    }
    Ok((t, features))
}

/// The belief MDP over an [`ExactSupport`] (a [`ContinuousMdp`] for fvi).
pub struct ExactMdp<'s, 'm, C> {
    mdp: &'s BeliefMdp<'m, PeopleFinding, C>,
    support: &'s ExactSupport,
}

impl<'s, 'm, C: Compressor> ExactMdp<'s, 'm, C> {
    /// The belief MDP of `mdp` on `support`.
    pub fn new(mdp: &'s BeliefMdp<'m, PeopleFinding, C>, support: &'s ExactSupport) -> Self {
        Self { mdp, support }
    }

    /// The reconstruction of `coordinates` when the support measures
    /// between reconstructions.
    fn reconstruction(&self, coordinates: &[f64]) -> Result<Option<Vec<f64>>, BeliefMdpError> {
        if self.support.by_reconstruction() {
            Ok(Some(self.mdp.reconstruct(coordinates)?))
        } else {
            Ok(None)
        }
    }

    /// fvi's model of one transition from `(pose, belief)`, warm-started
    /// from `coordinates`.
    fn model_of(
        &self,
        pose: usize,
        belief: &[f64],
        coordinates: &[f64],
        parent: Option<usize>,
        action: usize,
    ) -> Result<ActionModel, BeliefMdpError> {
        let (t, features) = compressed_transition(
            self.mdp,
            self.support,
            pose,
            belief,
            Some(coordinates),
            action,
        )?;
        let successors = t
            .successors
            .into_iter()
            .zip(features)
            .map(|(s, fx)| {
                let x = self.support.support.encode(&s.visible, &s.coordinates)?;
                let rx = self.reconstruction(&s.coordinates)?;
                let j = self
                    .support
                    .successor_point(&x, parent, rx.as_deref(), fx.as_deref());
                Ok((s.probability, self.support.support.point(j).to_vec()))
            })
            .collect::<Result<Vec<_>, BeliefMdpError>>()?;
        Ok(ActionModel {
            reward: t.reward,
            successors,
            terminal_probability: t.terminal_probability,
        })
    }
}

impl<C: Compressor> ContinuousMdp for ExactMdp<'_, '_, C> {
    type Error = BeliefMdpError;

    fn dim(&self) -> usize {
        self.support.support.dim()
    }

    fn n_actions(&self) -> usize {
        self.mdp.model().n_actions()
    }

    /// At a support point with an exact belief: that belief filtered; else
    /// the reconstruction of the coordinates (Table 2, step 3b).
    ///
    /// A move that leaves the pose unchanged (into a wall) is modelled as
    /// a step that finds nobody and stays at the point: never better than
    /// moving (see [`ExactLookahead`]).
    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, BeliefMdpError> {
        let i = self.support.support.nearest_point(x);
        let (pose, coordinates) = self.support.support.support_point(i);
        let pose = *pose;
        if self.mdp.model().next_visible(&pose, action) == pose {
            return Ok(ActionModel {
                reward: -1.0,
                successors: vec![(1.0, x.to_vec())],
                terminal_probability: 0.0,
            });
        }
        if self.support.support.point(i) == x
            && let Some(b) = &self.support.beliefs[i]
        {
            return self.model_of(pose, b, coordinates, Some(i), action);
        }
        let parent = (self.support.support.point(i) == x).then_some(i);
        let coordinates = &x[1..];
        let belief = self.mdp.reconstruct(coordinates)?;
        self.model_of(pose, &belief, coordinates, parent, action)
    }
}

/// Builds (T̃*, R̃*) over `support` ([`ExactMdp`]; in parallel,
/// `progress(done)` after each support point) and runs at most `backups`
/// backups of value iteration from V = 0.
///
/// # Errors
/// The model or compressor failing at a support point, or fvi refusing
/// the tabular MDP.
pub fn plan_exact<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: &ExactSupport,
    backups: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<VisiblePlan, ScenarioError> {
    let start = std::time::Instant::now();
    let emdp = ExactMdp::new(mdp, support);
    let tabular =
        build_tabular_observed(&emdp, &support.support, &BuildParams::default(), progress)?;
    let build_seconds = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let vi = ViParams::new(mdp.model().discount())
        .tolerance(1e-6)
        .max_iterations(backups);
    let solution = value_iteration(&tabular, &vi)?;
    Ok(VisiblePlan {
        tabular,
        solution,
        build_seconds,
        solve_seconds: start.elapsed().as_secs_f64(),
    })
}

/// The compressed controller on the exact belief: for every action, the
/// exact belief (kept by the caller's Bayes filter) is filtered, each
/// posterior compressed (warm-started from the previous step's choice) and
/// valued by its nearest support point in the pose reached:
/// `argmax_a R(b,a) + γ Σ_z p(z|b,a) V(NN(pose', b̃'_z))` (ties: lowest
/// action). A failing action is skipped and counted; if all fail, action 0.
///
/// Moves that leave the pose unchanged are never taken. In the 1-NN belief
/// MDP a robot that stays sees a belief that changes too little to leave
/// its support point (the mass in view is already gone, and the compressed
/// coordinates hardly move), so the plan values staying as collecting that
/// point's probability of finding the person at every step forever; the
/// real belief has lost the mass in view, and the person is found there
/// only when they walk in.
pub struct ExactLookahead<'p, 'm, C> {
    mdp: &'p BeliefMdp<'m, PeopleFinding, C>,
    support: &'p ExactSupport,
    values: &'p [f64],
    warm: Option<Vec<f64>>,
    /// Steps of exact lookahead (1: the one-step rule).
    depth: usize,
    /// Failed action values in the last step.
    step_failures: usize,
}

impl<C> Clone for ExactLookahead<'_, '_, C> {
    fn clone(&self) -> Self {
        Self {
            mdp: self.mdp,
            support: self.support,
            values: self.values,
            warm: self.warm.clone(),
            depth: self.depth,
            step_failures: self.step_failures,
        }
    }
}

impl<'p, 'm, C: Compressor> ExactLookahead<'p, 'm, C> {
    /// A controller greedy on `values` (one per support point).
    ///
    /// # Errors
    /// [`ScenarioError::Config`] when `values` is not one per support point.
    pub fn new(
        mdp: &'p BeliefMdp<'m, PeopleFinding, C>,
        support: &'p ExactSupport,
        values: &'p [f64],
    ) -> Result<Self, ScenarioError> {
        if values.len() != support.support.n_points() {
            return Err(ScenarioError::Config(format!(
                "{} values for {} support points",
                values.len(),
                support.support.n_points()
            )));
        }
        Ok(Self {
            mdp,
            support,
            values,
            warm: None,
            depth: 1,
            step_failures: 0,
        })
    }

    /// A `depth`-step lookahead (at least 1; 1 is [`ExactLookahead::new`]'s
    /// rule): the exact filter runs `depth` steps along every sequence of
    /// moves that change the pose, the probability of finding the person in
    /// each step is exact, and only the beliefs `depth` steps ahead are
    /// compressed and valued by their nearest support point:
    /// `Q_d(b, a) = R(b, a) + Σ p(not seen) max_a' Q_{d−1}(b', a')`,
    /// `Q_0(b) = V(NN(pose, b̃))`.
    pub fn with_depth(mut self, depth: usize) -> Self {
        self.depth = depth.max(1);
        self
    }

    /// The value of a belief `remaining` steps before the leaves (0: the
    /// leaf, its nearest support point's value).
    fn deep_value(
        &self,
        pose: usize,
        belief: &[f64],
        remaining: usize,
    ) -> Result<f64, BeliefMdpError> {
        if remaining == 0 {
            let x = self.mdp.compress(belief, self.warm.as_deref())?;
            let x = self.support.support.encode(&pose, &x)?;
            let rx = if self.support.by_reconstruction() {
                Some(self.mdp.reconstruct(&x[1..])?)
            } else {
                None
            };
            let fx = if self.support.view_neighbours() > 1 {
                Some(view_features(self.mdp, pose, belief)?)
            } else {
                None
            };
            return Ok(self.values[self.support.nearest_of(&x, rx.as_deref(), fx.as_deref())]);
        }
        let mut best: Option<f64> = None;
        for a in 0..self.mdp.model().n_actions() {
            if self.mdp.model().next_visible(&pose, a) == pose {
                continue;
            }
            let q = self.deep_q(pose, belief, a, remaining)?;
            best = Some(best.map_or(q, |b| b.max(q)));
        }
        Ok(best.unwrap_or(f64::NEG_INFINITY))
    }

    /// `Q_d(b, a)` of [`ExactLookahead::with_depth`].
    fn deep_q(
        &self,
        pose: usize,
        belief: &[f64],
        action: usize,
        depth: usize,
    ) -> Result<f64, BeliefMdpError> {
        let t = self.mdp.exact_transition(&pose, belief, action)?;
        let mut future = 0.0;
        for s in t.successors {
            if s.probability > 0.0 {
                future += s.probability * self.deep_value(s.visible, &s.coordinates, depth - 1)?;
            }
        }
        Ok(t.reward + self.mdp.model().discount() * future)
    }

    /// The support point the current belief stands for: the nearest, in
    /// the pose's group, to the kept coordinates (the compressed posterior
    /// the previous step chose; b̃₀ at the start).
    fn parent(&self, pose: usize) -> Option<usize> {
        let x = self
            .warm
            .as_deref()
            .unwrap_or(self.mdp.initial_coordinates());
        let x = self.support.support.encode(&pose, x).ok()?;
        let rx = if self.support.by_reconstruction() {
            Some(self.mdp.reconstruct(&x[1..]).ok()?)
        } else {
            None
        };
        Some(self.support.nearest_of(&x, rx.as_deref(), None))
    }

    /// The value of every action at `(pose, belief)` (the step's lookahead).
    pub fn action_values(&self, pose: usize, belief: &[f64]) -> Vec<Result<f64, BeliefMdpError>> {
        let parent = self.parent(pose);
        (0..self.mdp.model().n_actions())
            .map(|a| self.value(pose, belief, parent, a).map(|(q, _)| q))
            .collect()
    }

    /// The value of `action` at `(pose, belief)` and the compressed
    /// posterior of its most likely observation.
    fn value(
        &self,
        pose: usize,
        belief: &[f64],
        parent: Option<usize>,
        action: usize,
    ) -> Result<(f64, Option<Vec<f64>>), BeliefMdpError> {
        let (t, features) = compressed_transition(
            self.mdp,
            self.support,
            pose,
            belief,
            self.warm.as_deref(),
            action,
        )?;
        let mut future = 0.0;
        let mut best: Option<(f64, Vec<f64>)> = None;
        for (s, fx) in t.successors.into_iter().zip(features) {
            let x = self.support.support.encode(&s.visible, &s.coordinates)?;
            let rx = if self.support.by_reconstruction() {
                Some(self.mdp.reconstruct(&s.coordinates)?)
            } else {
                None
            };
            let j = self
                .support
                .successor_point(&x, parent, rx.as_deref(), fx.as_deref());
            future += s.probability * self.values[j];
            if best.as_ref().is_none_or(|(p, _)| s.probability > *p) {
                best = Some((s.probability, s.coordinates));
            }
        }
        Ok((
            t.reward + self.mdp.model().discount() * future,
            best.map(|(_, x)| x),
        ))
    }
}

impl<C: Compressor> Controller<usize> for ExactLookahead<'_, '_, C> {
    fn act(&mut self, pose: &usize, belief: &[f64], _: &mut dyn RngCore) -> usize {
        let mut best: Option<(usize, f64, Option<Vec<f64>>)> = None;
        let parent = self.parent(*pose);
        self.step_failures = 0;
        for a in 0..self.mdp.model().n_actions() {
            if self.mdp.model().next_visible(pose, a) == *pose {
                continue;
            }
            let v = if self.depth > 1 {
                self.deep_q(*pose, belief, a, self.depth).map(|q| (q, None))
            } else {
                self.value(*pose, belief, parent, a)
            };
            match v {
                Ok((q, x)) if best.as_ref().is_none_or(|(_, b, _)| q > *b) => {
                    best = Some((a, q, x));
                }
                Ok(_) => {}
                Err(_) => self.step_failures += 1,
            }
        }
        if self.depth > 1
            && let Some((a, _, x)) = best.as_mut()
        {
            // The warm start of the next step: the chosen move's posterior.
            match self.value(*pose, belief, parent, *a) {
                Ok((_, next)) => *x = next,
                Err(_) => self.step_failures += 1,
            }
        }
        match best {
            Some((a, _, x)) => {
                if x.is_some() {
                    self.warm = x;
                }
                a
            }
            None => {
                self.step_failures += 1;
                0
            }
        }
    }

    fn reset(&mut self) {
        self.warm = None;
    }
}

impl<C> super::memo::StepFailures for ExactLookahead<'_, '_, C> {
    fn step_failures(&self) -> usize {
        self.step_failures
    }
}

/// The refinement of the Refined E-PCA controller on an [`ExactSupport`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExactRefineSettings {
    /// Rounds at most.
    pub rounds: usize,
    /// Episodes per round.
    pub episodes: usize,
    /// Steps per episode at most.
    pub horizon: usize,
    /// Probability of a uniformly random move in the episodes (so the
    /// policy's episodes also visit pairs the policy itself avoids).
    pub explore_probability: f64,
    /// Total-variation disagreement above which a pair is split.
    pub threshold: f64,
    /// Visits a pair needs to be judged.
    pub min_visits: usize,
    /// New points per round at most.
    pub max_new_points: usize,
    /// Split every judged pair, adding every belief seen in it (not only
    /// where the disagreement passes `threshold`, nor only the beliefs whose
    /// next point T̃* mispredicts).
    #[serde(default)]
    pub every_visit: bool,
    /// Also add, each round, every belief of the current policy's `not
    /// seen` path (the beliefs the controller acts on until the person is
    /// found, [`not_seen_path`]) at its pose, with its exact belief: the
    /// paper's "additional belief samples" taken from the controller itself.
    #[serde(default)]
    pub path_points: bool,
    /// Also split by successor disagreement, at most this many new points
    /// per round (0: off): for every support point with an exact belief
    /// and every move, the exact successor belief is compared with the
    /// support point T̃* sends it to by the probability of finding the
    /// person at the next step, summed over the moves from there
    /// ([`successor_disagreements`]); successors that disagree by more than
    /// `successor_threshold` join their pose, the worst first.
    #[serde(default)]
    pub successor_points: usize,
    /// The successor disagreement above which a successor is added.
    #[serde(default)]
    pub successor_threshold: f64,
}

/// One refinement round: points before, judged pairs, largest
/// disagreement, points added, V(b̃₀) after.
pub type ExactRound = (usize, usize, f64, usize, f64);

/// A recorded step: support point acted at, action, next support point
/// (`None`: the episode ended), the pose and the exact belief (as f32).
type Step = (usize, usize, Option<usize>, usize, Vec<f32>, Vec<f64>);

/// Refinement by transition disagreement (section 7) on an
/// [`ExactSupport`]: per round, `episodes` seeded episodes of the current
/// [`ExactLookahead`] policy with random moves of probability
/// `explore_probability`, each step's nearest support point `i`, action
/// `a` and the nearest support point of the next step (or the end)
/// recorded; a pair (i, a) with at least `min_visits` visits whose seen
/// next-point distribution (and ending rate) differs from T̃*(i, a, ·) by
/// more than `threshold` in total variation is split: every belief seen in
/// it whose next point is not the one T̃* predicts joins the pose it was
/// seen at, with its exact belief (if only the ending rate disagrees: the
/// belief whose coordinates are nearest the visits' mean); the most
/// disagreeing pairs first, at most `max_new_points`. Then T̃* is rebuilt
/// and solved.
/// Points are only added. Stops early when nothing is split.
///
/// # Errors
/// Planning, compression or filter failures.
#[allow(clippy::too_many_arguments)]
pub fn refine_exact<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: ExactSupport,
    plan: VisiblePlan,
    backups: usize,
    settings: &ExactRefineSettings,
    seed: u64,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(ExactSupport, VisiblePlan, Vec<ExactRound>), ScenarioError> {
    let model = mdp.model();
    let (mut support, mut plan) = (support, plan);
    let mut rounds = Vec::new();
    let n_poses = model.layout().nodes().len();
    let b0 = model.initial().1;
    for round in 0..settings.rounds {
        let round_seed = seed ^ (round as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        // Memoized: episodes share their steps until they part.
        let controller =
            super::Memoized::new(ExactLookahead::new(mdp, &support, &plan.solution.values)?);
        let steps: Vec<Vec<Step>> = (0..settings.episodes)
            .into_par_iter()
            .map(|e| refine_episode(mdp, &support, controller.clone(), settings, round_seed, e))
            .collect::<Result<_, _>>()?;
        let steps: Vec<Step> = steps.into_iter().flatten().collect();
        let mut cells: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
        for (k, s) in steps.iter().enumerate() {
            cells.entry((s.0, s.1)).or_default().push(k);
        }
        let mut judged = 0;
        let mut max_tv: f64 = 0.0;
        let mut split: Vec<(f64, usize)> = Vec::new();
        for (&(i, a), visits) in &cells {
            if visits.len() < settings.min_visits {
                continue;
            }
            judged += 1;
            let n = visits.len() as f64;
            let mut seen: BTreeMap<usize, f64> = BTreeMap::new();
            let mut ended = 0.0;
            for &k in visits {
                match steps[k].2 {
                    Some(j) => *seen.entry(j).or_insert(0.0) += 1.0 / n,
                    None => ended += 1.0 / n,
                }
            }
            let mut predicted: BTreeMap<usize, f64> = plan.tabular.transitions(i, a).collect();
            let likeliest = predicted
                .iter()
                .max_by(|x, y| x.1.total_cmp(y.1).then(y.0.cmp(x.0)))
                .map(|(&j, _)| j);
            let mut tv = (ended - plan.tabular.terminal_probability(i, a)).abs();
            for (j, w) in &seen {
                tv += (w - predicted.remove(j).unwrap_or(0.0)).abs();
            }
            tv += predicted.values().sum::<f64>();
            let tv = 0.5 * tv;
            max_tv = max_tv.max(tv);
            if tv > settings.threshold || settings.every_visit {
                // Every visit whose next point is not the one T̃* predicts
                // (1-NN: one successor besides the end) ...
                let wrong: Vec<usize> = visits
                    .iter()
                    .copied()
                    .filter(|&k| {
                        settings.every_visit || (steps[k].2.is_some() && steps[k].2 != likeliest)
                    })
                    .collect();
                if !wrong.is_empty() {
                    split.extend(wrong.into_iter().map(|k| (tv, k)));
                    continue;
                }
                // ... or, if only the ending rate disagrees, the visit
                // nearest the mean coordinates of the visits.
                let l = steps[visits[0]].5.len();
                let mut mean = vec![0.0; l];
                for &k in visits {
                    mean.iter_mut()
                        .zip(&steps[k].5)
                        .for_each(|(m, x)| *m += x / n);
                }
                let d2 = |k: usize| -> f64 {
                    steps[k]
                        .5
                        .iter()
                        .zip(&mean)
                        .map(|(x, m)| (x - m) * (x - m))
                        .sum()
                };
                let k = *visits
                    .iter()
                    .min_by(|&&p, &&q| d2(p).total_cmp(&d2(q)).then(p.cmp(&q)))
                    .expect("a judged pair has visits");
                split.push((tv, k));
            }
        }
        split.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let points_before = support.support.n_points();
        let mut points = support.points();
        let mut added = 0;
        for &(_, k) in split.iter().take(settings.max_new_points) {
            let s = &steps[k];
            if points.iter().any(|(p, x, _)| *p == s.3 && *x == s.5) {
                continue;
            }
            let total: f64 = s.4.iter().map(|&v| f64::from(v)).sum();
            let belief: Vec<f64> = s.4.iter().map(|&v| f64::from(v) / total).collect();
            points.push((s.3, s.5.clone(), Some(belief)));
            added += 1;
        }
        if settings.successor_points > 0 {
            let mut found =
                successor_disagreements(mdp, &support, &plan, settings.successor_threshold)?;
            found.sort_by(|a, b| b.0.total_cmp(&a.0));
            let mut taken = 0;
            for (_, pose, x, belief) in found {
                if taken == settings.successor_points {
                    break;
                }
                if points.iter().any(|(p, y, _)| *p == pose && *y == x) {
                    continue;
                }
                points.push((pose, x, Some(belief)));
                added += 1;
                taken += 1;
            }
        }
        if settings.path_points {
            let controller = ExactLookahead::new(mdp, &support, &plan.solution.values)?;
            for (pose, x, belief) in not_seen_path(mdp, controller, settings.horizon)? {
                if points.iter().any(|(p, y, _)| *p == pose && *y == x) {
                    continue;
                }
                points.push((pose, x, Some(belief)));
                added += 1;
            }
        }
        if added > 0 {
            let by_reconstruction = support.by_reconstruction();
            let (k, least) = (support.view_neighbours(), support.least_view());
            support = ExactSupport::new(n_poses, points, (mdp.initial_coordinates(), &b0))?;
            if by_reconstruction {
                support = support.with_reconstructions(&|x| mdp.reconstruct(x))?;
            }
            support = if least {
                support.with_least_view(mdp, k)?
            } else {
                support.with_view_features(mdp, k)?
            };
            plan = plan_exact(mdp, &support, backups, progress)?;
        }
        let x0 = support
            .support
            .encode(&model.initial().0, mdp.initial_coordinates())?;
        rounds.push((
            points_before,
            judged,
            max_tv,
            added,
            support.support.interpolate(&x0, &plan.solution.values),
        ));
        if added == 0 {
            break;
        }
    }
    Ok((support, plan, rounds))
}

/// A successor the belief MDP misrepresents: disagreement, pose reached,
/// compressed and exact belief.
pub type Disagreement = (f64, usize, Vec<f64>, Vec<f64>);

/// Successor disagreement (see [`ExactRefineSettings::successor_points`]):
/// for every support point `i` with an exact belief and every move `a` that
/// changes the pose, the exact `not seen` successor b′ and the support
/// point `j` T̃* sends it to; the disagreement is
/// `Σ_a′ |P(find | b′, a′) − P(find | j, a′)|` over the moves `a′` from the
/// pose reached (the reward-relevant statistic of the step after). Returns
/// the successors above `threshold`.
///
/// # Errors
/// Model or compressor failures.
pub fn successor_disagreements<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: &ExactSupport,
    plan: &VisiblePlan,
    threshold: f64,
) -> Result<Vec<Disagreement>, ScenarioError> {
    let model = mdp.model();
    let per: Vec<Vec<Disagreement>> = (0..support.support.n_points())
        .into_par_iter()
        .map(|i| -> Result<Vec<Disagreement>, BeliefMdpError> {
            let mut out = Vec::new();
            let Some(b) = &support.beliefs[i] else {
                return Ok(out);
            };
            let (pose, xi) = support.support.support_point(i);
            let pose = *pose;
            for a in 0..model.n_actions() {
                if model.next_visible(&pose, a) == pose {
                    continue;
                }
                let t = mdp.exact_transition(&pose, b, a)?;
                for s in t.successors {
                    if s.probability <= 0.0 {
                        continue;
                    }
                    let x = mdp.compress(&s.coordinates, Some(xi))?;
                    let e = support.support.encode(&s.visible, &x)?;
                    let fx = if support.view_neighbours() > 1 {
                        Some(view_features(mdp, s.visible, &s.coordinates)?)
                    } else {
                        None
                    };
                    let j = support.successor_point(&e, Some(i), None, fx.as_deref());
                    let mut d = 0.0;
                    for a2 in 0..model.n_actions() {
                        if model.next_visible(&s.visible, a2) == s.visible {
                            continue;
                        }
                        let p = mdp
                            .exact_transition(&s.visible, &s.coordinates, a2)?
                            .terminal_probability;
                        d += (p - plan.tabular.terminal_probability(j, a2)).abs();
                    }
                    if d > threshold {
                        out.push((d, s.visible, x, s.coordinates));
                    }
                }
            }
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    Ok(per.into_iter().flatten().collect())
}

/// A step of a `not seen` path: pose, compressed and exact belief.
pub type PathStep = (usize, Vec<f64>, Vec<f64>);

/// The `not seen` path of `controller` from the initial belief: until the
/// person is found every observation is `not seen`, so a controller that
/// decides from the belief alone drives this one path in every trial.
/// Returns, per step (at most `horizon`, fewer if `not seen` becomes
/// impossible), the pose, the compressed belief (warm-started from the
/// previous step's) and the exact belief.
///
/// # Errors
/// Compression or filter failures other than an impossible `not seen`.
pub fn not_seen_path<C: Compressor, K: Controller<usize>>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    mut controller: K,
    horizon: usize,
) -> Result<Vec<PathStep>, ScenarioError> {
    let model = mdp.model();
    let (mut pose, mut belief) = model.initial();
    let mut rng = trial_rng(0, 0);
    controller.reset();
    let mut warm: Option<Vec<f64>> = None;
    let mut out = Vec::new();
    for _ in 0..horizon {
        let x = mdp.compress(&belief, warm.as_deref())?;
        let action = controller.act(&pose, &belief, &mut rng);
        out.push((pose, x.clone(), belief.clone()));
        match filter::step(model, &pose, &belief, action, super::NOT_SEEN) {
            Ok((p, b)) => (pose, belief) = (p, b),
            Err(belief_filter::FilterError::ImpossibleObservation { .. }) => break,
            Err(e) => return Err(e.into()),
        }
        warm = Some(x);
    }
    Ok(out)
}

/// One refinement episode (see [`refine_exact`]).
fn refine_episode<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: &ExactSupport,
    mut controller: super::Memoized<ExactLookahead<'_, '_, C>>,
    settings: &ExactRefineSettings,
    seed: u64,
    index: usize,
) -> Result<Vec<Step>, ScenarioError> {
    let model = mdp.model();
    let mut rng = trial_rng(seed, index);
    let mut explore = trial_rng(seed ^ 0x5EED, index);
    let (mut pose, mut person) = model.sample_initial(&mut rng);
    let mut belief = model.initial().1;
    controller.reset();
    let mut warm: Option<Vec<f64>> = None;
    let mut steps: Vec<Step> = Vec::new();
    for _ in 0..settings.horizon {
        let x = mdp.compress(&belief, warm.as_deref())?;
        let rx = if support.by_reconstruction() {
            Some(mdp.reconstruct(&x)?)
        } else {
            None
        };
        let fx = if support.view_neighbours() > 1 {
            Some(view_features(mdp, pose, &belief)?)
        } else {
            None
        };
        let i = support.nearest_of(
            &support.support.encode(&pose, &x)?,
            rx.as_deref(),
            fx.as_deref(),
        );
        if let Some(last) = steps.last_mut()
            && last.2.is_none()
        {
            last.2 = Some(i);
        }
        let mut action = controller.act(&pose, &belief, &mut rng);
        if explore.random::<f64>() < settings.explore_probability {
            action = explore.random_range(0..model.n_actions());
        }
        let o = model.step(&pose, person, action, &mut rng);
        steps.push((
            i,
            action,
            None,
            pose,
            belief.iter().map(|&v| v as f32).collect(),
            x.clone(),
        ));
        if o.hidden == model.found() {
            return Ok(steps);
        }
        (pose, belief) = filter::step(model, &pose, &belief, action, o.observation)?;
        person = o.hidden;
        warm = Some(x);
    }
    // The last step's successor was never acted on: not recorded.
    steps.pop();
    Ok(steps)
}

/// The time to find of an [`ExactLookahead`] controller of `depth` steps
/// ([`ExactLookahead::with_depth`]) over seeded trials
/// ([`super::Memoized`]: the trials share one path until each finds its
/// person), with its failures counted once per distinct step.
///
/// # Errors
/// Evaluation errors.
pub fn exact_time_to_find<C: Compressor>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    support: &ExactSupport,
    values: &[f64],
    depth: usize,
    name: &str,
    params: &belief_mdp::Checked<belief_mdp::EvaluationParams>,
) -> Result<super::TimeToFind, ScenarioError> {
    let controller = ExactLookahead::new(mdp, support, values)?.with_depth(depth);
    memoized_time_to_find(mdp, controller, name, params)
}

/// The time to find of `controller` behind one [`super::Memoized`] shared
/// by every trial, with the memo's failure count.
fn memoized_time_to_find<C: Compressor, K>(
    mdp: &BeliefMdp<'_, PeopleFinding, C>,
    controller: K,
    name: &str,
    params: &belief_mdp::Checked<belief_mdp::EvaluationParams>,
) -> Result<super::TimeToFind, ScenarioError>
where
    K: Controller<usize> + Clone + super::StepFailures + Sync + Send,
{
    let controller = super::Memoized::new(controller);
    let mut row = super::time_to_find(
        mdp.model(),
        name,
        mdp.compressor().n_bases(),
        || controller.clone(),
        params,
    )?;
    row.failures = controller.failures();
    Ok(row)
}

/// Table 2's policy with the pose as the visible part
/// ([`belief_mdp::VisibleController`]'s rule): the exact belief is
/// compressed (warm-started from the previous step), and each action is
/// valued on the low-dimensional model at `(pose, b̃)`, whose belief is
/// recovered from b̃ (eq. 28). Kept beside [`ExactLookahead`] as the
/// paper's variant; failures are counted per step ([`super::StepFailures`]).
pub struct PaperController<'p, 's, 'm, C> {
    vmdp: &'p VisibleBeliefMdp<'s, 'm, PeopleFinding, C, KnnAverager>,
    values: &'p [f64],
    coordinates: Option<Vec<f64>>,
    step_failures: usize,
}

impl<C> Clone for PaperController<'_, '_, '_, C> {
    fn clone(&self) -> Self {
        Self {
            vmdp: self.vmdp,
            values: self.values,
            coordinates: self.coordinates.clone(),
            step_failures: self.step_failures,
        }
    }
}

impl<'p, 's, 'm, C: Compressor> PaperController<'p, 's, 'm, C> {
    /// A controller greedy on `values` (one per support point).
    ///
    /// # Errors
    /// [`ScenarioError::Config`] when `values` is not one per support point.
    pub fn new(
        vmdp: &'p VisibleBeliefMdp<'s, 'm, PeopleFinding, C, KnnAverager>,
        values: &'p [f64],
    ) -> Result<Self, ScenarioError> {
        if values.len() != vmdp.support().n_points() {
            return Err(ScenarioError::Config(format!(
                "{} values for {} support points",
                values.len(),
                vmdp.support().n_points()
            )));
        }
        Ok(Self {
            vmdp,
            values,
            coordinates: None,
            step_failures: 0,
        })
    }
}

impl<C: Compressor> Controller<usize> for PaperController<'_, '_, '_, C> {
    fn act(&mut self, pose: &usize, belief: &[f64], _: &mut dyn RngCore) -> usize {
        let mdp = self.vmdp.belief_mdp();
        self.step_failures = 0;
        match mdp.compress(belief, self.coordinates.as_deref()) {
            Ok(x) => self.coordinates = Some(x),
            Err(_) => self.step_failures += 1,
        }
        let x = self
            .coordinates
            .clone()
            .unwrap_or_else(|| mdp.initial_coordinates().to_vec());
        let controller = match VisibleController::new(self.vmdp, self.values) {
            Ok(c) => c,
            Err(_) => {
                self.step_failures += 1;
                return 0;
            }
        };
        let mut best: Option<(usize, f64)> = None;
        for (a, q) in controller.action_values(pose, &x).into_iter().enumerate() {
            match q {
                Ok(q) if best.is_none_or(|(_, b)| q > b) => best = Some((a, q)),
                Ok(_) => {}
                Err(_) => self.step_failures += 1,
            }
        }
        best.map_or_else(
            || {
                self.step_failures += 1;
                0
            },
            |(a, _)| a,
        )
    }

    fn reset(&mut self) {
        self.coordinates = None;
    }
}

impl<C> super::memo::StepFailures for PaperController<'_, '_, '_, C> {
    fn step_failures(&self) -> usize {
        self.step_failures
    }
}

/// The time to find of Table 2's policy ([`PaperController`]) over seeded
/// trials, memoized as [`exact_time_to_find`].
///
/// # Errors
/// Evaluation errors.
pub fn paper_time_to_find<C: Compressor>(
    vmdp: &VisibleBeliefMdp<'_, '_, PeopleFinding, C, KnnAverager>,
    values: &[f64],
    name: &str,
    params: &belief_mdp::Checked<belief_mdp::EvaluationParams>,
) -> Result<super::TimeToFind, ScenarioError> {
    let controller = PaperController::new(vmdp, values)?;
    memoized_time_to_find(vmdp.belief_mdp(), controller, name, params)
}
