//! The default number of bases: chosen by held-out reconstruction error
//! (section 8, "Model Selection"), capped at |S| − 1.

use belief_filter::BeliefSet;
use epca::{Distributions, Epca, FittedModel, Pca, reconstruction_errors};

/// Largest number of bases the selection tries (the fits grow with l²).
pub const MAX_CANDIDATE: usize = 8;

/// A choice is good enough once its held-out KL is within this many nats (0.001) of
/// the best candidate's.
pub const KL_SLACK: f64 = 0.001;

/// Every fifth belief (j mod 5 = 4) is held out.
const HOLD_OUT_EVERY: usize = 5;

/// Which family the selection fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Family {
    /// E-PCA, normalised link (footnote 5) or not, with this ridge.
    Epca {
        /// Whether the normalised link is used.
        normalised: bool,
        /// The ridge λ.
        ridge: f64,
    },
    /// Plain PCA.
    Pca,
}

/// The outcome of [`choose_bases`].
#[derive(Debug, Clone, PartialEq)]
pub struct BasesChoice {
    /// The chosen l.
    pub bases: usize,
    /// Mean held-out KL(b ‖ r) of every candidate l, in increasing l.
    pub held_out_kl: Vec<(usize, f64)>,
}

/// Fits l = 1..=min(|S| − 1, [`MAX_CANDIDATE`]) bases on four fifths of the
/// beliefs, measures the mean KL divergence of the held-out fifth's
/// reconstructions, and returns the smallest l within [`KL_SLACK`] nats of
/// the best.
pub fn choose_bases(beliefs: &BeliefSet, family: Family, seed: u64) -> anyhow::Result<BasesChoice> {
    let n = beliefs.n_states();
    let max = (n - 1).clamp(1, MAX_CANDIDATE);
    let (train, held) = split(beliefs);
    if held.is_empty() || train.is_empty() {
        return Ok(BasesChoice {
            bases: max.min(3),
            held_out_kl: Vec::new(),
        });
    }
    let train = Distributions::new(&train, n)?;
    let held = Distributions::new(&held, n)?;
    let mut held_out_kl = Vec::new();
    for l in 1..=max {
        let kl = match family {
            Family::Epca { normalised, ridge } => {
                let m = Epca::params(l)
                    .normalized(normalised)
                    .ridge(ridge)
                    .seed(seed)
                    .fit(train)?;
                held_out(&m, held)?
            }
            Family::Pca => held_out(&Pca::params(l).fit(train)?, held)?,
        };
        held_out_kl.push((l, kl));
    }
    let best = held_out_kl
        .iter()
        .map(|&(_, kl)| kl)
        .fold(f64::INFINITY, f64::min);
    let bases = held_out_kl
        .iter()
        .find(|&&(_, kl)| kl <= best + KL_SLACK)
        .map_or(max, |&(l, _)| l);
    Ok(BasesChoice { bases, held_out_kl })
}

fn held_out<M: FittedModel>(model: &M, held: Distributions<'_>) -> anyhow::Result<f64> {
    let kl = reconstruction_errors(model, held, None)?.kl.mean;
    Ok(if kl.is_finite() { kl } else { f64::INFINITY })
}

/// The training and held-out beliefs, column-major.
fn split(beliefs: &BeliefSet) -> (Vec<f64>, Vec<f64>) {
    let (mut train, mut held) = (Vec::new(), Vec::new());
    for j in 0..beliefs.len() {
        let target = if j % HOLD_OUT_EVERY == HOLD_OUT_EVERY - 1 {
            &mut held
        } else {
            &mut train
        };
        target.extend_from_slice(beliefs.belief(j));
    }
    (train, held)
}
