//! The online controller: exact belief in, compressed lookahead out.

use belief_filter::{Controller, GenerativeModel};
use epca::Compressor;
use fvi::Averager;
use rand::RngCore;

use crate::{BeliefMdp, BeliefMdpError};

/// Acts on the exact belief (which the caller keeps with the Bayes filter)
/// by one-step lookahead on the fitted value function V:
///
/// `a* = argmax_a  R(b,a) + γ Σ_z p(z|b_a) V(b̃'_{a,z})`  (+ the reset term),
///
/// where R is eq. 32 on the exact belief, the successors are eq. 34-36 on
/// the exact belief, each posterior is compressed (warm-started from the
/// current coordinates) and V at b̃' is the averager's interpolation of the
/// values at the support points. The current belief itself is compressed
/// every step, warm-started from the previous step's coordinates.
///
/// It implements the same [`Controller`] trait as the heuristics, so it can
/// collect beliefs and be evaluated interchangeably with them. Ties go to
/// the lowest action index.
///
/// `act` cannot return an error. If the compressor fails on the current
/// belief, the previous coordinates are kept; if an action's lookahead fails,
/// that action is skipped; if all fail, action 0 is taken. Each failure is
/// counted ([`CompressedController::failures`]) so a caller can report it.
pub struct CompressedController<'a, 'm, M: GenerativeModel, C, A> {
    mdp: &'a BeliefMdp<'m, M, C>,
    averager: &'a A,
    values: &'a [f64],
    coordinates: Option<Vec<f64>>,
    failures: usize,
}

impl<M: GenerativeModel, C, A> Clone for CompressedController<'_, '_, M, C, A> {
    fn clone(&self) -> Self {
        Self {
            mdp: self.mdp,
            averager: self.averager,
            values: self.values,
            coordinates: self.coordinates.clone(),
            failures: self.failures,
        }
    }
}

impl<'a, 'm, M, C, A> CompressedController<'a, 'm, M, C, A>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    /// A controller acting greedily on `values` (one per support point of
    /// `averager`, whose points are coordinates of `mdp`'s compressor).
    pub fn new(
        mdp: &'a BeliefMdp<'m, M, C>,
        averager: &'a A,
        values: &'a [f64],
    ) -> Result<Self, BeliefMdpError> {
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
        Ok(Self {
            mdp,
            averager,
            values,
            coordinates: None,
            failures: 0,
        })
    }

    /// The coordinates of the last belief acted on.
    pub fn coordinates(&self) -> Option<&[f64]> {
        self.coordinates.as_deref()
    }

    /// How many compressions or lookaheads failed so far.
    pub fn failures(&self) -> usize {
        self.failures
    }

    /// The lookahead value of every action at `belief`, given the belief's
    /// coordinates (used to warm-start the successors' projections).
    pub fn action_values(
        &self,
        belief: &[f64],
        coordinates: &[f64],
    ) -> Vec<Result<f64, BeliefMdpError>> {
        let gamma = self.mdp.model().discount();
        (0..self.mdp.model().n_actions())
            .map(|a| {
                let t = self.mdp.transition(&(), belief, Some(coordinates), a)?;
                let future: f64 = t
                    .successors
                    .iter()
                    .map(|s| s.probability * self.averager.interpolate(&s.coordinates, self.values))
                    .sum();
                Ok(t.reward + gamma * future)
            })
            .collect()
    }
}

impl<M, C, A> Controller<()> for CompressedController<'_, '_, M, C, A>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    fn act(&mut self, _visible: &(), belief: &[f64], _rng: &mut dyn RngCore) -> usize {
        match self.mdp.compress(belief, self.coordinates.as_deref()) {
            Ok(x) => self.coordinates = Some(x),
            Err(_) => self.failures += 1,
        }
        let coordinates = self
            .coordinates
            .clone()
            .unwrap_or_else(|| self.mdp.initial_coordinates().to_vec());
        let mut best: Option<(usize, f64)> = None;
        for (a, q) in self
            .action_values(belief, &coordinates)
            .into_iter()
            .enumerate()
        {
            match q {
                Ok(q) if best.is_none_or(|(_, b)| q > b) => best = Some((a, q)),
                Ok(_) => {}
                Err(_) => self.failures += 1,
            }
        }
        best.map_or(0, |(a, _)| a)
    }

    fn reset(&mut self) {
        self.coordinates = None;
    }
}
