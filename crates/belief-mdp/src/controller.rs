//! The compressed controllers, written once ([`PlanController`]) over the
//! rule that values an action ([`ActionRule`]), and the lookahead rule
//! ([`Lookahead`]): exact belief in, compressed lookahead out.

use std::marker::PhantomData;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use belief_filter::{Controller, GenerativeModel};
use epca::Compressor;
use fvi::{Averager, ContinuousMdp};
use rand::RngCore;

use crate::memo::{Decision, DecisionMemo, step_key};
use crate::{BeliefMdp, BeliefMdpError};

/// How often a compressed controller could not do what it documents.
///
/// `failures` counts every failed compression of the current belief (the
/// previous coordinates are kept) and every action whose value could not be
/// computed (it is skipped). `fallbacks` counts the steps at which no action
/// could be valued, so action 0 was taken. Both are zero in a sound run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ControllerFailures {
    /// Failed compressions or action evaluations.
    pub failures: usize,
    /// Steps where every action failed and action 0 was taken.
    pub fallbacks: usize,
}

/// Counters shared by a controller and all its clones (evaluation clones the
/// prototype once per trial, so the prototype reports the total over every
/// trial; the sum does not depend on the thread count).
#[derive(Debug, Default)]
pub(crate) struct SharedFailures {
    failures: AtomicUsize,
    fallbacks: AtomicUsize,
}

impl SharedFailures {
    pub(crate) fn failed(&self) {
        self.failures.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn snapshot(&self) -> ControllerFailures {
        ControllerFailures {
            failures: self.failures.load(Ordering::Relaxed),
            fallbacks: self.fallbacks.load(Ordering::Relaxed),
        }
    }

    /// The action of highest value (ties to the lowest index); failed
    /// actions are counted and skipped; if all fail, action 0 (counted).
    pub(crate) fn best_action(
        &self,
        values: impl IntoIterator<Item = Result<f64, BeliefMdpError>>,
    ) -> usize {
        let decision = decide(None, 0, values);
        self.record(&decision);
        decision.action
    }

    /// Adds the failures of one step.
    pub(crate) fn record(&self, decision: &Decision) {
        self.failures
            .fetch_add(decision.failures, Ordering::Relaxed);
        if decision.fallback {
            self.fallbacks.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The step that keeps `coordinates` (after `failures` failed compressions)
/// and takes the action of highest value (ties to the lowest index): failed
/// actions are counted and skipped; if all fail, action 0 (a fallback).
pub(crate) fn decide(
    coordinates: Option<Vec<f64>>,
    failures: usize,
    values: impl IntoIterator<Item = Result<f64, BeliefMdpError>>,
) -> Decision {
    let mut best: Option<(usize, f64)> = None;
    let mut failures = failures;
    for (a, q) in values.into_iter().enumerate() {
        match q {
            Ok(q) if best.is_none_or(|(_, b)| q > b) => best = Some((a, q)),
            Ok(_) => {}
            Err(_) => failures += 1,
        }
    }
    Decision {
        coordinates,
        action: best.map_or(0, |(a, _)| a),
        failures,
        fallback: best.is_none(),
    }
}

/// Checks that `averager` works in the compressor's coordinates and that
/// there is one value per support point.
pub(crate) fn check_plan<M: GenerativeModel, C: Compressor, A: Averager>(
    mdp: &BeliefMdp<'_, M, C>,
    averager: &A,
    values: &[f64],
) -> Result<(), BeliefMdpError> {
    let l = mdp.compressor().n_bases();
    if averager.dim() != l {
        return Err(BeliefMdpError::SizeMismatch {
            what: "the averager's dimension vs the compressor's bases",
            expected: l,
            found: averager.dim(),
        });
    }
    BeliefMdpError::check_values(values, averager.n_points())
}

/// Which rule a [`PlanController`] values the actions by: the one thing in
/// which the lookahead controller ([`Lookahead`]) and Table 2's policy
/// ([`CompressedModel`](crate::CompressedModel)) differ. Sealed: those two
/// are the rules.
pub trait ActionRule: sealed::Sealed + Clone + Default {
    /// Whether this is Table 2's rule (the model at b̃) rather than the
    /// lookahead on the exact belief.
    const TABLE_2: bool;
}

pub(crate) mod sealed {
    /// Keeps [`super::ActionRule`] to this crate's two rules.
    pub trait Sealed {}
}

/// A controller that compresses the exact belief (which the caller keeps
/// with the Bayes filter) every step, warm-started from the previous step's
/// coordinates (eq. 26), and takes the action of highest value under its
/// [`ActionRule`] `R`; ties go to the lowest action index.
///
/// A step depends only on the belief and the coordinates kept from the
/// previous step, so a controller and all its clones share a memo of the
/// steps they took (keyed by the exact bits of both; bounded in size):
/// trials of one set that reach the same belief by the same path reuse
/// the step, with the same action, coordinates and failure counts it had
/// the first time. Results are the same bit for bit with or without the
/// memo, whatever the thread count; [`PlanController::new`] starts an
/// empty one. Use it through
/// [`CompressedController`] (rule [`Lookahead`]) or
/// [`CompressedModelController`](crate::CompressedModelController) (rule
/// [`CompressedModel`](crate::CompressedModel), Table 2's policy).
///
/// It implements the same [`Controller`] trait as the heuristics, so it can
/// collect beliefs and be evaluated interchangeably with them.
///
/// `act` cannot return an error. If the compressor fails on the current
/// belief, the previous coordinates are kept (b̃₀ at the start of an
/// episode); if an action's value cannot be computed, that action is
/// skipped; if all fail, action 0 is taken. Each is counted
/// ([`PlanController::failures`], shared with every clone) so a caller can
/// report it.
pub struct PlanController<'a, 'm, M: GenerativeModel, C, A, R> {
    mdp: &'a BeliefMdp<'m, M, C>,
    averager: &'a A,
    values: &'a [f64],
    rule: PhantomData<R>,
    coordinates: Option<Vec<f64>>,
    failures: Arc<SharedFailures>,
    memo: Arc<DecisionMemo>,
}

impl<M: GenerativeModel, C, A, R> Clone for PlanController<'_, '_, M, C, A, R> {
    fn clone(&self) -> Self {
        Self {
            mdp: self.mdp,
            averager: self.averager,
            values: self.values,
            rule: PhantomData,
            coordinates: self.coordinates.clone(),
            failures: Arc::clone(&self.failures),
            memo: Arc::clone(&self.memo),
        }
    }
}

impl<'a, 'm, M, C, A, R> PlanController<'a, 'm, M, C, A, R>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
    R: ActionRule,
{
    /// A controller acting greedily on `values` (one per support point of
    /// `averager`, whose points are coordinates of `mdp`'s compressor) by
    /// the rule `R`.
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when the averager's dimension is not the compressor's
    /// number of bases or `values` is not one per support point.
    pub fn new(
        mdp: &'a BeliefMdp<'m, M, C>,
        averager: &'a A,
        values: &'a [f64],
    ) -> Result<Self, BeliefMdpError> {
        check_plan(mdp, averager, values)?;
        Ok(Self {
            mdp,
            averager,
            values,
            rule: PhantomData,
            coordinates: None,
            failures: Arc::default(),
            memo: Arc::default(),
        })
    }

    /// The coordinates b̃ of the last belief acted on.
    pub fn coordinates(&self) -> Option<&[f64]> {
        self.coordinates.as_deref()
    }

    /// How many compressions or action values failed, and how many steps
    /// fell back to action 0, so far, over this controller and all its clones.
    pub fn failures(&self) -> ControllerFailures {
        self.failures.snapshot()
    }

    /// The value of every action at `belief` with compression `coordinates`.
    pub(crate) fn values_of_actions(
        &self,
        belief: &[f64],
        coordinates: &[f64],
    ) -> Vec<Result<f64, BeliefMdpError>> {
        (0..self.mdp.model().n_actions())
            .map(|a| match R::TABLE_2 {
                true => self.model_value(coordinates, a),
                false => self.lookahead_value(belief, coordinates, a),
            })
            .collect()
    }

    /// One step computed: compress `belief` (warm-started from the kept
    /// coordinates; on failure they stay), then value every action.
    fn step(&self, belief: &[f64]) -> Decision {
        let (coordinates, failures) = match self.mdp.compress(belief, self.coordinates.as_deref()) {
            Ok(x) => (Some(x), 0),
            Err(_) => (self.coordinates.clone(), 1),
        };
        let at = coordinates
            .as_deref()
            .unwrap_or_else(|| self.mdp.initial_coordinates());
        let values = self.values_of_actions(belief, at);
        decide(coordinates, failures, values)
    }

    /// [`Lookahead`]'s value of action `a` at `b` (compressed to `x`).
    fn lookahead_value(&self, b: &[f64], x: &[f64], a: usize) -> Result<f64, BeliefMdpError> {
        let t = self.mdp.transition(&(), b, Some(x), a)?;
        let future: f64 = t
            .successors
            .iter()
            .map(|s| s.probability * self.averager.interpolate(&s.coordinates, self.values))
            .sum();
        Ok(t.reward + self.mdp.model().discount() * future)
    }

    /// [`CompressedModel`](crate::CompressedModel)'s value of action `a` at
    /// b̃ = `x`: `R̃(b̃,a) + γ Σ_j T̃(b̃,a,b̃*_j) V(b̃*_j)` (eq. 30 at a point
    /// that need not be a support point).
    fn model_value(&self, x: &[f64], a: usize) -> Result<f64, BeliefMdpError> {
        let model = self.mdp.action_model(x, a)?;
        let mut future = 0.0;
        for (p, next) in &model.successors {
            future += p * self.averager.interpolate(next, self.values);
        }
        Ok(model.reward + self.mdp.model().discount() * future)
    }
}

impl<M, C, A, R> Controller<()> for PlanController<'_, '_, M, C, A, R>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
    R: ActionRule,
{
    fn act(&mut self, _visible: &(), belief: &[f64], _rng: &mut dyn RngCore) -> usize {
        let key = step_key(&[], belief, self.coordinates.as_deref());
        let decision = self.memo.get(&key).unwrap_or_else(|| {
            let decision = self.step(belief);
            self.memo.insert(key, &decision);
            decision
        });
        self.failures.record(&decision);
        self.coordinates.clone_from(&decision.coordinates);
        decision.action
    }

    /// Forgets the coordinates at the end of an episode.
    fn reset(&mut self) {
        self.coordinates = None;
    }
}

/// The online lookahead rule on the exact belief, on the fitted value
/// function V:
///
/// `a* = argmax_a  R(b,a) + γ Σ_z p(z|b_a) V(b̃'_{a,z})`  (+ the reset term),
///
/// where R is eq. 32 on the exact belief, the successors are eq. 34-36 on
/// the exact belief, each posterior is compressed (warm-started from the
/// current coordinates) and V at b̃' is the averager's interpolation of the
/// values at the support points. This is not Table 2's policy (see
/// [`CompressedModel`](crate::CompressedModel)): the reward and the
/// successors use the exact belief, so only the successors pass through the
/// compression.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Lookahead;

impl sealed::Sealed for Lookahead {}

impl ActionRule for Lookahead {
    const TABLE_2: bool = false;
}

/// Acts on the exact belief by one-step lookahead on V: [`PlanController`]
/// with the rule [`Lookahead`].
pub type CompressedController<'a, 'm, M, C, A> = PlanController<'a, 'm, M, C, A, Lookahead>;

impl<M, C, A> CompressedController<'_, '_, M, C, A>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    /// The lookahead value of every action at `belief`, given the belief's
    /// coordinates (used to warm-start the successors' projections).
    pub fn action_values(
        &self,
        belief: &[f64],
        coordinates: &[f64],
    ) -> Vec<Result<f64, BeliefMdpError>> {
        self.values_of_actions(belief, coordinates)
    }
}
