//! The compressed controllers, written once ([`PlanController`]) over the
//! rule that values an action ([`ActionRule`]), and the lookahead rule
//! ([`Lookahead`]): exact belief in, compressed lookahead out.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use belief_filter::{Controller, GenerativeModel};
use epca::Compressor;
use fvi::Averager;
use rand::RngCore;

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
        let mut best: Option<(usize, f64)> = None;
        for (a, q) in values.into_iter().enumerate() {
            match q {
                Ok(q) if best.is_none_or(|(_, b)| q > b) => best = Some((a, q)),
                Ok(_) => {}
                Err(_) => self.failed(),
            }
        }
        best.map_or_else(
            || {
                self.fallbacks.fetch_add(1, Ordering::Relaxed);
                0
            },
            |(a, _)| a,
        )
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
    if values.len() != averager.n_points() {
        return Err(BeliefMdpError::SizeMismatch {
            what: "values vs support points",
            expected: averager.n_points(),
            found: values.len(),
        });
    }
    Ok(())
}

/// How a [`PlanController`] values the actions at the current belief: the
/// one thing in which the lookahead controller ([`Lookahead`]) and Table 2's
/// policy ([`CompressedModel`](crate::CompressedModel)) differ.
pub trait ActionRule {
    /// The value of `action` at the exact belief `belief`, whose compression
    /// is `coordinates`, under the plan (`averager` with one value per
    /// support point in `values`).
    ///
    /// # Errors
    /// Whatever the belief MDP reports for this belief and action; the
    /// controller counts the failure and skips the action.
    fn action_value<M, C, A>(
        &self,
        plan: PlanRef<'_, '_, M, C, A>,
        belief: &[f64],
        coordinates: &[f64],
        action: usize,
    ) -> Result<f64, BeliefMdpError>
    where
        M: GenerativeModel<Visible = ()>,
        C: Compressor,
        A: Averager;
}

/// The plan a [`PlanController`] acts on, as its [`ActionRule`] sees it.
pub struct PlanRef<'a, 'm, M: GenerativeModel, C, A> {
    /// The belief MDP the plan was solved on.
    pub mdp: &'a BeliefMdp<'m, M, C>,
    /// The averager over the support points.
    pub averager: &'a A,
    /// V at the support points, one per point of `averager`.
    pub values: &'a [f64],
}

impl<M: GenerativeModel, C, A> Clone for PlanRef<'_, '_, M, C, A> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M: GenerativeModel, C, A> Copy for PlanRef<'_, '_, M, C, A> {}

/// A controller that compresses the exact belief (which the caller keeps
/// with the Bayes filter) every step, warm-started from the previous step's
/// coordinates (eq. 26), and takes the action of highest value under its
/// [`ActionRule`] `R`; ties go to the lowest action index. Use it through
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
    plan: PlanRef<'a, 'm, M, C, A>,
    rule: R,
    coordinates: Option<Vec<f64>>,
    failures: Arc<SharedFailures>,
}

impl<M: GenerativeModel, C, A, R: Clone> Clone for PlanController<'_, '_, M, C, A, R> {
    fn clone(&self) -> Self {
        Self {
            plan: self.plan,
            rule: self.rule.clone(),
            coordinates: self.coordinates.clone(),
            failures: Arc::clone(&self.failures),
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
    /// the rule `R`'s default.
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when the averager's dimension is not the compressor's
    /// number of bases or `values` is not one per support point.
    pub fn new(
        mdp: &'a BeliefMdp<'m, M, C>,
        averager: &'a A,
        values: &'a [f64],
    ) -> Result<Self, BeliefMdpError>
    where
        R: Default,
    {
        Self::with_rule(mdp, averager, values, R::default())
    }

    /// [`PlanController::new`] with the rule given.
    ///
    /// # Errors
    /// As [`PlanController::new`].
    pub fn with_rule(
        mdp: &'a BeliefMdp<'m, M, C>,
        averager: &'a A,
        values: &'a [f64],
        rule: R,
    ) -> Result<Self, BeliefMdpError> {
        check_plan(mdp, averager, values)?;
        Ok(Self {
            plan: PlanRef {
                mdp,
                averager,
                values,
            },
            rule,
            coordinates: None,
            failures: Arc::default(),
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
        (0..self.plan.mdp.model().n_actions())
            .map(|a| self.rule.action_value(self.plan, belief, coordinates, a))
            .collect()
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
        match self.plan.mdp.compress(belief, self.coordinates.as_deref()) {
            Ok(x) => self.coordinates = Some(x),
            Err(_) => self.failures.failed(),
        }
        let coordinates = self
            .coordinates
            .clone()
            .unwrap_or_else(|| self.plan.mdp.initial_coordinates().to_vec());
        self.failures
            .best_action(self.values_of_actions(belief, &coordinates))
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

impl ActionRule for Lookahead {
    fn action_value<M, C, A>(
        &self,
        plan: PlanRef<'_, '_, M, C, A>,
        belief: &[f64],
        coordinates: &[f64],
        action: usize,
    ) -> Result<f64, BeliefMdpError>
    where
        M: GenerativeModel<Visible = ()>,
        C: Compressor,
        A: Averager,
    {
        let t = plan
            .mdp
            .transition(&(), belief, Some(coordinates), action)?;
        let future: f64 = t
            .successors
            .iter()
            .map(|s| s.probability * plan.averager.interpolate(&s.coordinates, plan.values))
            .sum();
        Ok(t.reward + plan.mdp.model().discount() * future)
    }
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
