//! The point-based baseline (issue 15) on the people problem: Perseus on
//! its flat POMDP, within a budget, and what it reached.
//!
//! The flat model's hidden state is (robot pose, person cell or `found`):
//! 162 poses × 4,190 = 678,780 states on thickwean at the full settings,
//! built sparsely (no |S| × |S| matrix: a transition row is the person's
//! stencil, each cell split in two where the new pose sees it). With γ = 1
//! the initial lower bound (the blind policies: one move repeated, the
//! robot waiting for the person to walk into view) converges too slowly to
//! finish (docs/people.md), so Perseus solves `pbvi::absorbing_form` with
//! γ′ = [`DISCOUNT`]: its bounds are of the **discounted** time to find, not
//! of the report's undiscounted one. The budget ([`Budget`]) caps the
//! sweeps of the fast informed bound and the blind policies (with γ′ < 1 a
//! capped sweep of the blind policies is still certified: its slack
//! γ′/(1−γ′)·residual is subtracted; the fast informed bound must
//! converge) and Perseus's wall-clock seconds; the alpha
//! vectors' memory is planned before any is allocated (`max_memory`).

use std::time::{Duration, Instant};

use anyhow::Result;
use pbvi::{BoundsParams, PerseusParams};
use pomdp_model::{CsrMatrix, Pomdp, Space};
use scenarios::people::{NOT_SEEN, PeopleFinding, SEEN};
use serde::{Deserialize, Serialize};

use crate::files::write_csv;

/// γ′ of the absorbing form Perseus solves.
pub const DISCOUNT: f64 = 0.99;

/// What the stage may spend.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Sweeps of the fast informed bound and of each blind policy at most.
    pub bound_sweeps: usize,
    /// Perseus's wall-clock budget (seconds, the initial bounds included;
    /// a cap checked after each iteration, so the iterations reached depend
    /// on the machine).
    pub seconds: f64,
    /// Random-exploration steps of the belief set.
    pub belief_steps: usize,
    /// Memory budget of the alpha vectors (bytes).
    pub max_memory: usize,
}

impl Budget {
    /// The full run's budget (5 minutes) or `--quick`'s (seconds).
    pub fn for_run(quick: bool) -> Self {
        if quick {
            Self {
                bound_sweeps: 50,
                seconds: 5.0,
                belief_steps: 50,
                max_memory: 1 << 30,
            }
        } else {
            Self {
                bound_sweeps: 300,
                seconds: 300.0,
                belief_steps: 200,
                max_memory: 4 << 30,
            }
        }
    }
}

/// What Perseus reached (`perseus.csv`, the report's Perseus line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reached {
    /// The budget.
    pub budget: Budget,
    /// States of the absorbing flat model (the episode end included).
    pub states: usize,
    /// Transition entries over the four actions.
    pub transition_entries: usize,
    /// Seconds to build the flat model.
    pub build_seconds: f64,
    /// Per iteration (0 first): seconds, backups, #α, LB(b₀), UB(b₀).
    pub history: Vec<(usize, f64, usize, usize, f64, f64)>,
    /// Why it stopped, or the error that ended it before iteration 0.
    pub outcome: String,
}

/// The flat POMDP of `model` (γ = 1, `found` resets to b₀).
fn flat(model: &PeopleFinding) -> Result<Pomdp> {
    let layout = model.layout();
    let (n, poses) = (model.n_cells(), layout.nodes().len());
    let width = n + 1;
    let ns = poses * width;
    let index = |pose: usize, c: usize| pose * width + c;
    let missed = model.config().false_negative;
    let mut b0 = vec![0.0; ns];
    for c in 0..n {
        b0[index(layout.start(), c)] = 1.0 / n as f64;
    }
    let mut builder =
        Pomdp::builder(Space::numbered(ns), Space::numbered(4), Space::numbered(2)).discount(1.0);
    let mut rewards = vec![-1.0; ns * 4];
    for pose in 0..poses {
        for a in 0..4 {
            rewards[index(pose, n) * 4 + a] = 0.0;
        }
    }
    for a in 0..4 {
        let mut t = Vec::new();
        for pose in 0..poses {
            let next = layout.next(pose, a);
            for c in 0..n {
                for &(to, q) in model.motion(c) {
                    if layout.sees(next, to as usize) {
                        t.push((index(pose, c), index(next, to as usize), q * missed));
                        t.push((index(pose, c), index(next, n), q * (1.0 - missed)));
                    } else {
                        t.push((index(pose, c), index(next, to as usize), q));
                    }
                }
            }
            for c in 0..n {
                t.push((index(pose, n), index(layout.start(), c), 1.0 / n as f64));
            }
        }
        // Sum duplicates (several stencil cells move to `found`).
        t.sort_unstable_by_key(|&(s, s2, _)| (s, s2));
        t.dedup_by(|b, a| {
            if (a.0, a.1) == (b.0, b.1) {
                a.2 += b.2;
                true
            } else {
                false
            }
        });
        builder = builder.transition(a, CsrMatrix::from_triplets(ns, ns, t)?);
        let o = (0..ns).map(|s| (s, if s % width == n { SEEN } else { NOT_SEEN }, 1.0));
        builder = builder.observation(a, CsrMatrix::from_triplets(ns, 2, o)?);
    }
    Ok(builder.rewards(rewards).initial_belief(b0).build()?)
}

/// Builds the flat model and runs Perseus within `budget` (seed `seed`).
/// A failure before iteration 0 (a bound that does not converge, the
/// memory plan over budget) is what it reached, not an error of the run.
pub fn run(model: &PeopleFinding, budget: Budget, seed: u64) -> Result<Reached> {
    let start = Instant::now();
    let pomdp = pbvi::absorbing_form(&flat(model)?, DISCOUNT)?;
    let build_seconds = start.elapsed().as_secs_f64();
    let transition_entries = (0..4).map(|a| pomdp.transition_nnz(a)).sum();
    let params = PerseusParams {
        belief_steps: budget.belief_steps,
        seed,
        max_iterations: 100_000,
        time_limit: Some(Duration::from_secs_f64(budget.seconds)),
        trial_cutoff: 1e-3,
        max_memory: Some(budget.max_memory),
        bounds: BoundsParams {
            max_iterations: budget.bound_sweeps,
            ..BoundsParams::default()
        },
        ..Default::default()
    };
    let mut history = Vec::new();
    let result = pbvi::solve_with_progress(&pomdp, &params, |r| {
        history.push((
            r.iteration,
            r.seconds,
            r.lower_backups + r.upper_backups,
            r.n_alpha,
            r.lower,
            r.upper,
        ));
    });
    let outcome = match result {
        Ok((_, info)) => info.stop.to_string(),
        Err(e) => format!("stopped before iteration 0: {e}"),
    };
    Ok(Reached {
        budget,
        states: pomdp.n_states(),
        transition_entries,
        build_seconds,
        history,
        outcome,
    })
}

/// `perseus.csv`: one row per iteration.
pub fn write(out: &std::path::Path, r: &Reached) -> Result<()> {
    write_csv(
        &out.join("perseus.csv"),
        "iteration,seconds,backups,alpha_vectors,lower_b0,upper_b0",
        r.history
            .iter()
            .map(|(i, t, b, k, lb, ub)| format!("{i},{t},{b},{k},{lb},{ub}")),
    )
}

/// The report's Perseus paragraph (no wall-clock seconds: they are in
/// `timings.csv` and `perseus.csv`, so that two runs write the same report;
/// under the time limit the iterations reached do depend on the machine).
pub fn report(w: &mut String, r: &Reached) {
    use std::fmt::Write as _;
    let b = &r.budget;
    let _ = write!(
        w,
        "\nPoint-based baseline (Perseus, issue 15) on the flat POMDP ({} states with the \
         episode end, {} transition entries, built sparsely), in the absorbing form with \
         γ′ = {DISCOUNT} (its bounds are of the discounted time to find, not the undiscounted \
         one above); budget: {} sweeps of each initial bound, {:.0} s in all, the initial \
         bounds included (a wall-clock cap checked after each iteration: the iterations \
         reached depend on the machine), {} random belief \
         steps, {} MB of alpha vectors. ",
        r.states,
        r.transition_entries,
        b.bound_sweeps,
        b.seconds,
        b.belief_steps,
        b.max_memory >> 20
    );
    match r.history.last() {
        Some(&(i, _, backups, k, lb, ub)) => {
            let _ = writeln!(
                w,
                "Reached: {i} iterations ({}), {backups} backups, {k} alpha vectors; \
                 {lb:.3} ≤ V*(b₀) ≤ {ub:.3} in discounted reward (−1 a step), gap {:.3}. Not a \
                 row of the table: its policy was not run over the trials. Per iteration, with \
                 seconds: `perseus.csv`.",
                r.outcome,
                ub - lb
            );
        }
        None => {
            let _ = writeln!(w, "Reached: no iteration; {}.", r.outcome);
        }
    }
}
