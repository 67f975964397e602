//! Shared test fixtures: random tabular MDPs, a dense linear solver, and a
//! small continuous MDP.

#![allow(dead_code)]

use fvi::{ActionModel, ContinuousMdp, TabularMdp, TabularRow};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random tabular MDP: each row has a few random columns, rewards in
/// [-1, 1], and a terminal probability of `terminal` (when positive).
pub fn random_mdp(seed: u64, n: usize, n_actions: usize, terminal: f64) -> TabularMdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut rows = Vec::new();
    for _ in 0..n * n_actions {
        let k = rng.random_range(1..=n.min(4));
        let raw: Vec<(usize, f64)> = (0..k)
            .map(|_| (rng.random_range(0..n), rng.random::<f64>() + 0.05))
            .collect();
        let total: f64 = raw.iter().map(|e| e.1).sum();
        let t = if terminal > 0.0 {
            terminal * rng.random::<f64>() + 1e-3
        } else {
            0.0
        };
        rows.push(TabularRow {
            reward: rng.random_range(-1.0..1.0),
            transitions: raw
                .iter()
                .map(|&(j, p)| (j, p / total * (1.0 - t)))
                .collect(),
            terminal_probability: t,
        });
    }
    TabularMdp::new(n, n_actions, rows).unwrap()
}

/// Solves `a x = b` (dense, row-major `n × n`) by Gaussian elimination with
/// partial pivoting.
pub fn solve_dense(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))
            .unwrap();
        assert!(a[p * n + c].abs() > 1e-12, "singular system");
        for k in 0..n {
            a.swap(c * n + k, p * n + k);
        }
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r * n + c] / a[c * n + c];
            for k in c..n {
                a[r * n + k] -= f * a[c * n + k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r * n + k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r * n + r];
    }
    x
}

/// The exact value of a stationary policy: `(I − γ P_π) V = R_π`.
pub fn policy_value(mdp: &TabularMdp, gamma: f64, policy: &[usize]) -> Vec<f64> {
    let n = mdp.n_states();
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    for i in 0..n {
        a[i * n + i] += 1.0;
        for (j, p) in mdp.transitions(i, policy[i]) {
            a[i * n + j] -= gamma * p;
        }
        b[i] = mdp.reward(i, policy[i]);
    }
    solve_dense(a, b)
}

/// A noisy walk on `[0, 1]²`: four actions move by 0.1 along ±x, ±y; the
/// intended move succeeds with probability 0.8, each perpendicular slip has
/// 0.1. Each step costs 1 (plus a small position-dependent term); inside the
/// goal corner `x, y > 0.85` every action ends the episode with reward 10.
#[derive(Debug, Clone)]
pub struct Walk {
    /// When set, `action_model` fails at points whose first coordinate is
    /// above this value for action 2.
    pub fail_above: Option<f64>,
}

/// The error of [`Walk`].
#[derive(Debug, thiserror::Error)]
#[error("walk model refused the point")]
pub struct WalkError;

impl ContinuousMdp for Walk {
    type Error = WalkError;

    fn dim(&self) -> usize {
        2
    }

    fn n_actions(&self) -> usize {
        4
    }

    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, WalkError> {
        if let Some(limit) = self.fail_above
            && action == 2
            && x[0] > limit
        {
            return Err(WalkError);
        }
        if x[0] > 0.85 && x[1] > 0.85 {
            return Ok(ActionModel {
                reward: 10.0,
                successors: vec![],
                terminal_probability: 1.0,
            });
        }
        let dirs = [[0.1, 0.0], [-0.1, 0.0], [0.0, 0.1], [0.0, -0.1]];
        let step = |d: [f64; 2]| vec![(x[0] + d[0]).clamp(0.0, 1.0), (x[1] + d[1]).clamp(0.0, 1.0)];
        let d = dirs[action];
        let perp = [d[1], d[0]];
        Ok(ActionModel {
            reward: -1.0 - 0.1 * x[0] * x[1],
            successors: vec![
                (0.8, step(d)),
                (0.1, step(perp)),
                (0.1, step([-perp[0], -perp[1]])),
            ],
            terminal_probability: 0.0,
        })
    }
}
