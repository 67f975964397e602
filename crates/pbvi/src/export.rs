//! The episodic (γ = 1, resets) model in the γ < 1 absorbing form that
//! other solvers accept.
//!
//! Solvers such as pomdp-solve, SARSOP or APPL need γ < 1 and know nothing
//! of episodes. [`absorbing_form`] adds one state, `episode-end`, with zero
//! reward that every action keeps, and one observation of the same name that
//! only it emits; every transition that resets the problem
//! ([`Pomdp::resets`]) goes there instead of back to b₀. Rewards, the other
//! transitions and observations, and b₀ are unchanged. With discount γ′ the
//! new model's value is the γ′-discounted reward of one episode; as γ′ → 1
//! it tends to the episodic value this crate computes with γ = 1
//! ([`crate::ends_episode`]), so a γ′ such as 0.9999 lets another tool
//! check our numbers.

use pomdp_model::{CsrMatrix, Pomdp, Space};

use crate::PbviError;

/// The name of the added state and observation.
pub const EPISODE_END: &str = "episode-end";

/// `pomdp` with resets turned into moves to an absorbing zero-reward state
/// and discount `discount` ∈ (0, 1).
///
/// # Errors
/// [`PbviError::InvalidParameter`] for `discount` outside (0, 1);
/// [`PbviError::Model`] if the extended model fails pomdp-model's checks.
pub fn absorbing_form(pomdp: &Pomdp, discount: f64) -> Result<Pomdp, PbviError> {
    if !(discount > 0.0 && discount < 1.0) {
        return Err(PbviError::InvalidParameter {
            name: "discount",
            reason: format!("the absorbing form needs 0 < γ < 1 (got {discount})"),
        });
    }
    let (ns, na, nz) = (pomdp.n_states(), pomdp.n_actions(), pomdp.n_observations());
    let (end, end_z) = (ns, nz);
    let mut transitions = Vec::with_capacity(na);
    let mut observations = Vec::with_capacity(na);
    for a in 0..na {
        let t = pomdp.transition(a);
        let mut triplets = Vec::with_capacity(t.nnz() + ns + 1);
        for (s, cols, vals) in t.rows() {
            if pomdp.resets(s, a) {
                triplets.push((s, end, 1.0));
            } else {
                triplets.extend(cols.iter().zip(vals).map(|(&c, &v)| (s, c as usize, v)));
            }
        }
        triplets.push((end, end, 1.0));
        transitions.push(model_matrix(ns + 1, ns + 1, triplets)?);
        let o = pomdp.observation(a);
        let mut triplets: Vec<(usize, usize, f64)> = o
            .rows()
            .flat_map(|(s, cols, vals)| {
                cols.iter()
                    .zip(vals)
                    .map(move |(&z, &v)| (s, z as usize, v))
            })
            .collect();
        triplets.push((end, end_z, 1.0));
        observations.push(model_matrix(ns + 1, nz + 1, triplets)?);
    }
    let mut rewards = Vec::with_capacity((ns + 1) * na);
    for s in 0..ns {
        rewards.extend((0..na).map(|a| pomdp.reward(s, a)));
    }
    rewards.extend(std::iter::repeat_n(0.0, na));
    let mut initial = pomdp.initial_belief().to_vec();
    initial.push(0.0);
    let mut builder = Pomdp::builder(
        extended(pomdp.states()),
        pomdp.actions().clone(),
        extended(pomdp.observations()),
    )
    .discount(discount)
    .rewards(rewards)
    .initial_belief(initial);
    for (a, (t, o)) in transitions.into_iter().zip(observations).enumerate() {
        builder = builder.transition(a, t).observation(a, o);
    }
    Ok(builder.build()?)
}

/// The space with [`EPISODE_END`] appended (numbered spaces stay numbered).
fn extended(space: &Space) -> Space {
    match space.names() {
        Some(names) => {
            let mut names = names.to_vec();
            let mut name = EPISODE_END.to_string();
            while names.contains(&name) {
                name.push('_');
            }
            names.push(name);
            Space::named(names)
        }
        None => Space::numbered(space.len() + 1),
    }
}

fn model_matrix(
    rows: usize,
    cols: usize,
    triplets: Vec<(usize, usize, f64)>,
) -> Result<CsrMatrix, PbviError> {
    Ok(CsrMatrix::from_triplets(rows, cols, triplets)?)
}
