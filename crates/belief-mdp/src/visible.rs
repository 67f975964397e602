//! Planning with a visible part (mixed observability): support points that
//! carry the fully observed part of the state beside the compressed belief
//! over the hidden part.
//!
//! A point of the low-dimensional belief MDP is `(v, b̃)`: `v` the visible
//! part (the people problem's robot pose), `b̃` the coordinates of the belief
//! over the hidden part. The support points are grouped by `v`; the averager
//! of a group interpolates between the points of that group only, and a
//! transition moves `v` deterministically with the action
//! ([`belief_filter::FilterModel::next_visible`]) before the successor is
//! spread over the points of the group it reaches. So the value of `(v, b̃)`
//! is never mixed with that of another pose.
//!
//! For fvi a point is encoded as `[g, b̃₁, …, b̃_l]`, `g` the group's index
//! (a whole number stored as a double), so fvi's builder, value iteration
//! and averager contract apply unchanged. The plain POMDP is the case
//! `Visible = ()`: one group, and the same values as [`crate::solve`] on the
//! same support points (tested).

use std::time::Instant;

use belief_filter::{Controller, GenerativeModel};
use epca::Compressor;
use fvi::{
    ActionModel, Averager, BuildParams, ContinuousMdp, TabularMdp, ViParams, ViSolution,
    build_tabular_observed, value_iteration,
};
use rand::RngCore;

use crate::controller::SharedFailures;
use crate::params::{Checked, PlanParams};
use crate::{BeliefMdp, BeliefMdpError, ControllerFailures};

/// Support points grouped by visible part, each group with its own averager
/// over compressed coordinates; itself an [`Averager`] over encoded points
/// `[g, b̃…]`.
#[derive(Debug, Clone)]
pub struct VisibleSupport<V, A> {
    visibles: Vec<V>,
    averagers: Vec<A>,
    /// Index of the first support point of each group, and the total last.
    offsets: Vec<usize>,
    /// Encoded points, `dim()` doubles each.
    encoded: Vec<f64>,
    dim: usize,
}

impl<V: Clone + PartialEq + std::fmt::Debug, A: Averager> VisibleSupport<V, A> {
    /// Groups `(visible, averager)`; every averager must work in the same
    /// number of coordinates and no visible part may repeat.
    ///
    /// # Errors
    /// [`BeliefMdpError::NoPoints`] for no group, [`BeliefMdpError::SizeMismatch`]
    /// for averagers of different dimensions, [`BeliefMdpError::InvalidParameter`]
    /// for a repeated visible part.
    pub fn new(groups: Vec<(V, A)>) -> Result<Self, BeliefMdpError> {
        let l = groups.first().ok_or(BeliefMdpError::NoPoints)?.1.dim();
        let mut visibles: Vec<V> = Vec::with_capacity(groups.len());
        let mut averagers = Vec::with_capacity(groups.len());
        let mut offsets = vec![0];
        let mut encoded = Vec::new();
        for (g, (v, a)) in groups.into_iter().enumerate() {
            if a.dim() != l {
                return Err(BeliefMdpError::SizeMismatch {
                    what: "a group's averager dimension vs the first group's",
                    expected: l,
                    found: a.dim(),
                });
            }
            if visibles.contains(&v) {
                return Err(BeliefMdpError::InvalidParameter {
                    name: "groups",
                    reason: format!("the visible part {v:?} has two groups"),
                });
            }
            for i in 0..a.n_points() {
                encoded.push(g as f64);
                encoded.extend_from_slice(a.point(i));
            }
            offsets.push(offsets[g] + a.n_points());
            visibles.push(v);
            averagers.push(a);
        }
        Ok(Self {
            visibles,
            averagers,
            offsets,
            encoded,
            dim: l + 1,
        })
    }

    /// The visible parts, in group order.
    pub fn visibles(&self) -> &[V] {
        &self.visibles
    }

    /// The averager of group `g`.
    pub fn averager(&self, g: usize) -> &A {
        &self.averagers[g]
    }

    /// The group of a visible part.
    ///
    /// # Errors
    /// [`BeliefMdpError::UnknownVisible`] when no group holds it.
    pub fn group_of(&self, visible: &V) -> Result<usize, BeliefMdpError> {
        self.visibles
            .iter()
            .position(|v| v == visible)
            .ok_or_else(|| BeliefMdpError::UnknownVisible {
                visible: format!("{visible:?}"),
            })
    }

    /// The encoded point `[g, coordinates…]` of `(visible, coordinates)`.
    ///
    /// # Errors
    /// As [`VisibleSupport::group_of`].
    pub fn encode(&self, visible: &V, coordinates: &[f64]) -> Result<Vec<f64>, BeliefMdpError> {
        let g = self.group_of(visible)?;
        let mut x = Vec::with_capacity(coordinates.len() + 1);
        x.push(g as f64);
        x.extend_from_slice(coordinates);
        Ok(x)
    }

    /// The visible part and coordinates of support point `i`.
    pub fn support_point(&self, i: usize) -> (&V, &[f64]) {
        let p = &self.encoded[i * self.dim..(i + 1) * self.dim];
        (&self.visibles[p[0] as usize], &p[1..])
    }

    fn split<'x>(&self, x: &'x [f64]) -> (usize, &'x [f64]) {
        assert_eq!(x.len(), self.dim, "query point of the wrong length");
        let g = x[0];
        assert!(
            g >= 0.0 && g.fract() == 0.0 && (g as usize) < self.visibles.len(),
            "group index {g} is not one of the {} groups",
            self.visibles.len()
        );
        (g as usize, &x[1..])
    }
}

impl<V: Clone + PartialEq + std::fmt::Debug + Sync, A: Averager> Averager for VisibleSupport<V, A> {
    fn n_points(&self) -> usize {
        self.offsets[self.visibles.len()]
    }

    fn dim(&self) -> usize {
        self.dim
    }

    fn point(&self, i: usize) -> &[f64] {
        &self.encoded[i * self.dim..(i + 1) * self.dim]
    }

    /// The weights of group `x[0]`'s averager at `x[1..]`, as global indices.
    ///
    /// # Panics
    /// When `x[0]` is not a group index (besides the contract of
    /// [`Averager::weights`]).
    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) {
        let (g, coordinates) = self.split(x);
        self.averagers[g].weights(coordinates, out);
        let offset = self.offsets[g];
        out.iter_mut().for_each(|(i, _)| *i += offset);
    }

    fn nearest_point(&self, x: &[f64]) -> usize {
        let (g, coordinates) = self.split(x);
        self.offsets[g] + self.averagers[g].nearest_point(coordinates)
    }
}

/// The belief MDP over `(visible, b̃)` points encoded as `[g, b̃…]` for the
/// groups of a [`VisibleSupport`] (a [`ContinuousMdp`] for fvi).
pub struct VisibleBeliefMdp<'s, 'm, M: GenerativeModel, C, A> {
    mdp: &'s BeliefMdp<'m, M, C>,
    support: &'s VisibleSupport<M::Visible, A>,
}

impl<'s, 'm, M: GenerativeModel, C: Compressor, A: Averager> VisibleBeliefMdp<'s, 'm, M, C, A> {
    /// The belief MDP of `mdp` on the groups of `support`.
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when the support's coordinates are not
    /// the compressor's; [`BeliefMdpError::UnknownVisible`] when the initial
    /// visible part has no group.
    pub fn new(
        mdp: &'s BeliefMdp<'m, M, C>,
        support: &'s VisibleSupport<M::Visible, A>,
    ) -> Result<Self, BeliefMdpError> {
        let l = mdp.compressor().n_bases();
        if support.dim() != l + 1 {
            return Err(BeliefMdpError::SizeMismatch {
                what: "the support's coordinates (plus the group) vs the compressor's bases",
                expected: l + 1,
                found: support.dim(),
            });
        }
        support.group_of(&mdp.model().initial().0)?;
        Ok(Self { mdp, support })
    }

    /// The belief MDP.
    pub fn belief_mdp(&self) -> &'s BeliefMdp<'m, M, C> {
        self.mdp
    }

    /// The support.
    pub fn support(&self) -> &'s VisibleSupport<M::Visible, A> {
        self.support
    }
}

impl<M: GenerativeModel, C: Compressor, A: Averager> ContinuousMdp
    for VisibleBeliefMdp<'_, '_, M, C, A>
{
    type Error = BeliefMdpError;

    fn dim(&self) -> usize {
        self.support.dim()
    }

    fn n_actions(&self) -> usize {
        self.mdp.model().n_actions()
    }

    /// Table 2, steps 2-3 at `(v, b̃)`: reconstruct b from b̃ (eq. 28),
    /// [`BeliefMdp::transition`] from `v` warm-started from b̃, each successor
    /// encoded in the group of the visible part it reaches.
    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, BeliefMdpError> {
        let g = x[0];
        let visible = self
            .support
            .visibles()
            .get(g as usize)
            .filter(|_| g >= 0.0 && g.fract() == 0.0)
            .ok_or_else(|| BeliefMdpError::InvalidParameter {
                name: "x[0]",
                reason: format!("{g} is not a group index"),
            })?;
        let coordinates = &x[1..];
        let belief = self.mdp.reconstruct(coordinates)?;
        let t = self
            .mdp
            .transition(visible, &belief, Some(coordinates), action)?;
        let successors = t
            .successors
            .into_iter()
            .map(|s| {
                Ok((
                    s.probability,
                    self.support.encode(&s.visible, &s.coordinates)?,
                ))
            })
            .collect::<Result<Vec<_>, BeliefMdpError>>()?;
        Ok(ActionModel {
            reward: t.reward,
            successors,
            terminal_probability: t.terminal_probability,
        })
    }
}

/// A solved belief MDP with a visible part.
#[derive(Debug, Clone)]
pub struct VisiblePlan {
    /// The tabular MDP (T̃*, R̃*) over the support points.
    pub tabular: TabularMdp,
    /// V at the support points and how value iteration went.
    pub solution: ViSolution,
    /// Wall-clock seconds spent building the tabular MDP.
    pub build_seconds: f64,
    /// Wall-clock seconds spent in value iteration.
    pub solve_seconds: f64,
}

/// Table 2 steps 2-4 over a [`VisibleSupport`]: builds (T̃*, R̃*) with fvi's
/// builder (in parallel, deterministic; `progress(done)` after each support
/// point) and runs value iteration (eq. 30) with the model's discount.
///
/// # Errors
/// The model or compressor failing at a support point, a successor whose
/// visible part has no group, or fvi refusing the tabular MDP.
pub fn solve_visible<M, C, A>(
    mdp: &VisibleBeliefMdp<'_, '_, M, C, A>,
    params: &Checked<PlanParams>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<VisiblePlan, BeliefMdpError>
where
    M: GenerativeModel,
    C: Compressor,
    A: Averager,
{
    let start = Instant::now();
    let tabular = build_tabular_observed(mdp, mdp.support, &BuildParams::default(), progress)?;
    let build_seconds = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let vi = ViParams::new(mdp.mdp.model().discount())
        .tolerance(params.tolerance)
        .max_iterations(params.max_iterations);
    let solution = value_iteration(&tabular, &vi)?;
    Ok(VisiblePlan {
        tabular,
        solution,
        build_seconds,
        solve_seconds: start.elapsed().as_secs_f64(),
    })
}

/// Table 2's policy with a visible part: the exact belief is compressed to
/// b̃ (eq. 26, warm-started from the previous step), and the action is
/// greedy on the low-dimensional model at `(v, b̃)`:
/// `argmax_a R̃(b̃,a) + γ Σ_j T̃((v,b̃),a,j) V(j)` (eq. 30 at the point), as
/// [`crate::CompressedModelController`] does for `Visible = ()`.
///
/// Failures (a compression, an action's model, a pose without support
/// points) are counted and never panic: the previous coordinates are kept,
/// a failing action is skipped, and if every action fails action 0 is taken.
pub struct VisibleController<'p, 's, 'm, M: GenerativeModel, C, A> {
    mdp: &'p VisibleBeliefMdp<'s, 'm, M, C, A>,
    values: &'p [f64],
    coordinates: Option<Vec<f64>>,
    failures: std::sync::Arc<SharedFailures>,
}

impl<M: GenerativeModel, C, A> Clone for VisibleController<'_, '_, '_, M, C, A> {
    fn clone(&self) -> Self {
        Self {
            mdp: self.mdp,
            values: self.values,
            coordinates: self.coordinates.clone(),
            failures: std::sync::Arc::clone(&self.failures),
        }
    }
}

impl<'p, 's, 'm, M, C, A> VisibleController<'p, 's, 'm, M, C, A>
where
    M: GenerativeModel,
    C: Compressor,
    A: Averager,
{
    /// A controller greedy on `values`, one per support point.
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when `values` is not one per support point.
    pub fn new(
        mdp: &'p VisibleBeliefMdp<'s, 'm, M, C, A>,
        values: &'p [f64],
    ) -> Result<Self, BeliefMdpError> {
        BeliefMdpError::check_values(values, mdp.support.n_points())?;
        Ok(Self {
            mdp,
            values,
            coordinates: None,
            failures: std::sync::Arc::default(),
        })
    }

    /// Failures so far, over this controller and all its clones.
    pub fn failures(&self) -> ControllerFailures {
        self.failures.snapshot()
    }

    /// The coordinates of the last belief acted on.
    pub fn coordinates(&self) -> Option<&[f64]> {
        self.coordinates.as_deref()
    }

    /// eq. 30 at `(visible, coordinates)` for every action.
    ///
    /// # Errors
    /// Per action, its model's error; all actions fail with
    /// [`BeliefMdpError::UnknownVisible`] for a visible part without a group.
    pub fn action_values(
        &self,
        visible: &M::Visible,
        coordinates: &[f64],
    ) -> Vec<Result<f64, BeliefMdpError>> {
        let n = self.mdp.n_actions();
        let x = match self.mdp.support.encode(visible, coordinates) {
            Ok(x) => x,
            Err(e) => {
                let text = e.to_string();
                return (0..n)
                    .map(|_| {
                        Err(BeliefMdpError::UnknownVisible {
                            visible: text.clone(),
                        })
                    })
                    .collect();
            }
        };
        let gamma = self.mdp.mdp.model().discount();
        (0..n)
            .map(|a| {
                let model = self.mdp.action_model(&x, a)?;
                let future: f64 = model
                    .successors
                    .iter()
                    .map(|(p, next)| p * self.mdp.support.interpolate(next, self.values))
                    .sum();
                Ok(model.reward + gamma * future)
            })
            .collect()
    }
}

impl<M, C, A> Controller<M::Visible> for VisibleController<'_, '_, '_, M, C, A>
where
    M: GenerativeModel,
    C: Compressor,
    A: Averager,
{
    fn act(&mut self, visible: &M::Visible, belief: &[f64], _: &mut dyn RngCore) -> usize {
        match self.mdp.mdp.compress(belief, self.coordinates.as_deref()) {
            Ok(x) => self.coordinates = Some(x),
            Err(_) => self.failures.failed(),
        }
        let coordinates = self
            .coordinates
            .clone()
            .unwrap_or_else(|| self.mdp.mdp.initial_coordinates().to_vec());
        self.failures
            .best_action(self.action_values(visible, &coordinates))
    }

    fn reset(&mut self) {
        self.coordinates = None;
    }
}
