//! Value iteration (eq. 30): exactness against a linear solve, the
//! contraction property, γ = 1 with terminals, divergence detection,
//! determinism across thread counts, parameter errors.

mod common;

use common::{policy_value, random_mdp};
use fvi::{
    Divergence, FviError, StopReason, TabularMdp, TabularRow, ViParams, value_iteration,
    value_iteration_from,
};
use proptest::prelude::*;

fn sup(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn discounted_values_equal_the_linear_solve_of_the_optimal_policy() {
    for seed in 0..5 {
        let mdp = random_mdp(seed, 12, 3, 0.0);
        let gamma = 0.9;
        let sol = value_iteration(&mdp, &ViParams::new(gamma).tolerance(1e-13)).unwrap();
        assert_eq!(sol.info.stop, StopReason::Converged);
        assert!(sol.info.error_bound.unwrap() < 1e-11);
        let policy = mdp.greedy_actions(gamma, &sol.values).unwrap();
        let exact = policy_value(&mdp, gamma, &policy);
        assert!(
            sup(&sol.values, &exact) < 1e-9,
            "seed {seed}: {}",
            sup(&sol.values, &exact)
        );
        // The exact values satisfy the optimality equation: no action does better.
        let q = mdp.q_values(gamma, &exact).unwrap();
        for i in 0..mdp.n_states() {
            for a in 0..mdp.n_actions() {
                assert!(q[i * 3 + a] <= exact[i] + 1e-9);
            }
        }
    }
}

#[test]
fn undiscounted_values_with_terminals_equal_the_linear_solve() {
    let mdp = random_mdp(7, 10, 2, 0.3);
    let sol = value_iteration(&mdp, &ViParams::new(1.0).tolerance(1e-13)).unwrap();
    assert_eq!(sol.info.stop, StopReason::Converged);
    assert_eq!(sol.info.error_bound, None);
    let policy = mdp.greedy_actions(1.0, &sol.values).unwrap();
    let exact = policy_value(&mdp, 1.0, &policy);
    assert!(sup(&sol.values, &exact) < 1e-9);
}

/// A chain 0 → 1 → … → n−1 → end: action 0 steps right (reward −1, the
/// last state ends the episode), action 1 stays put for −5.
fn chain(n: usize, forward_success: f64) -> TabularMdp {
    let mut rows = Vec::new();
    for i in 0..n {
        let forward = if i + 1 == n {
            TabularRow {
                reward: -1.0,
                transitions: vec![],
                terminal_probability: 1.0,
            }
        } else {
            TabularRow {
                reward: -1.0,
                transitions: vec![(i + 1, forward_success), (i, 1.0 - forward_success)],
                terminal_probability: 0.0,
            }
        };
        rows.push(forward);
        rows.push(TabularRow {
            reward: -5.0,
            transitions: vec![(i, 1.0)],
            terminal_probability: 0.0,
        });
    }
    TabularMdp::new(n, 2, rows).unwrap()
}

#[test]
fn undiscounted_chain_converges_to_expected_steps_to_the_end() {
    let n = 6;
    let q = 0.5;
    let mdp = chain(n, q);
    let sol = value_iteration(&mdp, &ViParams::new(1.0).tolerance(1e-12)).unwrap();
    assert_eq!(sol.info.stop, StopReason::Converged);
    // From state i: n − 1 − i geometric waits of mean 1/q steps, then one step out.
    for (i, v) in sol.values.iter().enumerate() {
        let expected = -((n - 1 - i) as f64 / q + 1.0);
        assert!((v - expected).abs() < 1e-9, "state {i}: {v} vs {expected}");
    }
    assert_eq!(mdp.greedy_actions(1.0, &sol.values).unwrap(), vec![0; n]);
}

#[test]
fn a_positive_cycle_is_reported_unbounded() {
    // State 0 can stay forever for +1 or leave; state 1 ends at once.
    let rows = vec![
        TabularRow {
            reward: 1.0,
            transitions: vec![(0, 1.0)],
            terminal_probability: 0.0,
        },
        TabularRow {
            reward: 0.0,
            transitions: vec![(1, 1.0)],
            terminal_probability: 0.0,
        },
        TabularRow {
            reward: 2.0,
            transitions: vec![],
            terminal_probability: 1.0,
        },
        TabularRow {
            reward: 2.0,
            transitions: vec![],
            terminal_probability: 1.0,
        },
    ];
    let mdp = TabularMdp::new(2, 2, rows).unwrap();
    let sol = value_iteration(&mdp, &ViParams::new(1.0).max_iterations(1_000_000)).unwrap();
    assert_eq!(
        sol.info.stop,
        StopReason::Unbounded {
            direction: Divergence::PlusInfinity,
            states: vec![0]
        }
    );
    assert!(
        sol.info.iterations <= 64,
        "took {} iterations",
        sol.info.iterations
    );
}

#[test]
fn a_periodic_positive_cycle_is_reported_unbounded() {
    // A two-state cycle with rewards +3 and −1 (gain +1), plus an exit.
    let rows = vec![
        TabularRow {
            reward: 3.0,
            transitions: vec![(1, 1.0)],
            terminal_probability: 0.0,
        },
        TabularRow {
            reward: 0.0,
            transitions: vec![],
            terminal_probability: 1.0,
        },
        TabularRow {
            reward: -1.0,
            transitions: vec![(0, 1.0)],
            terminal_probability: 0.0,
        },
        TabularRow {
            reward: 0.0,
            transitions: vec![],
            terminal_probability: 1.0,
        },
    ];
    let mdp = TabularMdp::new(2, 2, rows).unwrap();
    let sol = value_iteration(&mdp, &ViParams::new(1.0)).unwrap();
    assert_eq!(
        sol.info.stop,
        StopReason::Unbounded {
            direction: Divergence::PlusInfinity,
            states: vec![0, 1]
        }
    );
}

#[test]
fn costs_with_no_reachable_terminal_are_reported_unbounded() {
    // The chain whose forward move never succeeds: every state pays forever.
    let mut rows = Vec::new();
    for i in 0..4 {
        rows.push(TabularRow {
            reward: -1.0,
            transitions: vec![((i + 1) % 4, 1.0)],
            terminal_probability: 0.0,
        });
        rows.push(TabularRow {
            reward: -2.0,
            transitions: vec![(i, 1.0)],
            terminal_probability: 0.0,
        });
    }
    let mdp = TabularMdp::new(4, 2, rows).unwrap();
    let sol = value_iteration(&mdp, &ViParams::new(1.0)).unwrap();
    assert_eq!(
        sol.info.stop,
        StopReason::Unbounded {
            direction: Divergence::MinusInfinity,
            states: vec![0, 1, 2, 3]
        }
    );
}

#[test]
fn slow_but_bounded_problems_are_not_called_unbounded() {
    // Termination probability 1e-4 per step: values near −10,000, reached slowly.
    let rows = vec![TabularRow {
        reward: -1.0,
        transitions: vec![(0, 1.0 - 1e-4)],
        terminal_probability: 1e-4,
    }];
    let mdp = TabularMdp::new(1, 1, rows).unwrap();
    let sol = value_iteration(
        &mdp,
        &ViParams::new(1.0).tolerance(1e-8).max_iterations(1_000_000),
    )
    .unwrap();
    assert_eq!(sol.info.stop, StopReason::Converged);
    assert!((sol.values[0] + 1e4).abs() < 1e-3, "{}", sol.values[0]);
    // Zero-reward cycles with no terminal are bounded too.
    let rows = vec![
        TabularRow {
            reward: 0.0,
            transitions: vec![(1, 1.0)],
            terminal_probability: 0.0,
        },
        TabularRow {
            reward: 0.0,
            transitions: vec![(0, 0.5), (1, 0.5)],
            terminal_probability: 0.0,
        },
    ];
    let mdp = TabularMdp::new(2, 1, rows).unwrap();
    let sol = value_iteration_from(&mdp, &ViParams::new(1.0), vec![1.0, 0.0], |_, _| {}).unwrap();
    assert_eq!(sol.info.stop, StopReason::Converged);
}

#[test]
fn an_oscillating_problem_stops_at_the_cap() {
    // Zero-gain period-2 cycle with rewards +1, −1: values oscillate forever.
    let rows = vec![
        TabularRow {
            reward: 1.0,
            transitions: vec![(1, 1.0)],
            terminal_probability: 0.0,
        },
        TabularRow {
            reward: -1.0,
            transitions: vec![(0, 1.0)],
            terminal_probability: 0.0,
        },
    ];
    let mdp = TabularMdp::new(2, 1, rows).unwrap();
    let mut seen = Vec::new();
    let sol = value_iteration_from(
        &mdp,
        &ViParams::new(1.0).max_iterations(500),
        vec![0.0; 2],
        |t, r| seen.push((t, r)),
    )
    .unwrap();
    assert_eq!(sol.info.stop, StopReason::MaxIterations);
    assert_eq!(sol.info.iterations, 500);
    assert_eq!(seen.len(), 500);
    assert_eq!(seen[499], (500, 1.0));
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mdp = random_mdp(3, 300, 4, 0.05);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let sol = value_iteration(&mdp, &ViParams::new(1.0).tolerance(1e-12)).unwrap();
            let q = mdp.q_values(1.0, &sol.values).unwrap();
            (sol, q)
        })
    };
    let (a, qa) = run(1);
    let (b, qb) = run(2);
    assert_eq!(a.info, b.info);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.values), bits(&b.values));
    assert_eq!(bits(&qa), bits(&qb));
}

#[test]
fn parameter_and_input_errors() {
    let mdp = random_mdp(1, 3, 2, 0.0);
    assert!(matches!(
        value_iteration(&mdp, &ViParams::new(1.5)),
        Err(FviError::Discount(_))
    ));
    assert!(matches!(
        value_iteration(&mdp, &ViParams::new(f64::NAN)),
        Err(FviError::Discount(_))
    ));
    assert!(matches!(
        value_iteration(&mdp, &ViParams::new(0.9).tolerance(-1.0)),
        Err(FviError::InvalidParameter {
            name: "tolerance",
            ..
        })
    ));
    assert!(matches!(
        value_iteration(&mdp, &ViParams::new(0.9).max_iterations(0)),
        Err(FviError::InvalidParameter {
            name: "max_iterations",
            ..
        })
    ));
    assert!(matches!(
        value_iteration_from(&mdp, &ViParams::new(0.9), vec![0.0; 2], |_, _| {}),
        Err(FviError::SizeMismatch { .. })
    ));
    assert!(matches!(
        value_iteration_from(
            &mdp,
            &ViParams::new(0.9),
            vec![0.0, f64::NAN, 0.0],
            |_, _| {}
        ),
        Err(FviError::NonFiniteValue { index: 1, .. })
    ));
    assert!(matches!(
        mdp.backup(0.9, &[0.0; 3], &mut [0.0; 2]),
        Err(FviError::SizeMismatch { .. })
    ));
}

#[test]
fn tabular_rows_are_checked_and_merged() {
    let row = |transitions: Vec<(usize, f64)>, t: f64| TabularRow {
        reward: 0.0,
        transitions,
        terminal_probability: t,
    };
    let mdp = TabularMdp::new(
        2,
        1,
        vec![
            row(vec![(1, 0.25), (0, 0.5), (1, 0.25)], 0.0),
            row(vec![], 1.0),
        ],
    )
    .unwrap();
    assert_eq!(
        mdp.transitions(0, 0).collect::<Vec<_>>(),
        vec![(0, 0.5), (1, 0.5)]
    );
    assert_eq!(mdp.nnz(), 2);
    let bad = |rows| TabularMdp::new(2, 1, rows).unwrap_err();
    assert!(matches!(
        bad(vec![row(vec![(2, 1.0)], 0.0), row(vec![], 1.0)]),
        FviError::InvalidTransition { .. }
    ));
    assert!(matches!(
        bad(vec![row(vec![(0, 0.9)], 0.0), row(vec![], 1.0)]),
        FviError::InvalidTransition { .. }
    ));
    assert!(matches!(
        bad(vec![row(vec![(0, -0.5), (1, 1.5)], 0.0), row(vec![], 1.0)]),
        FviError::InvalidTransition { .. }
    ));
    assert!(matches!(
        bad(vec![row(vec![], 1.5), row(vec![], 1.0)]),
        FviError::InvalidTransition { .. }
    ));
    assert!(matches!(
        bad(vec![row(vec![], 1.0)]),
        FviError::SizeMismatch { .. }
    ));
    let mut nan_reward = row(vec![], 1.0);
    nan_reward.reward = f64::NAN;
    let err = bad(vec![row(vec![], 1.0), nan_reward]);
    assert!(err.to_string().contains("state 1, action 0"), "{err}");
    assert!(matches!(
        TabularMdp::new(0, 1, vec![]),
        Err(FviError::EmptyPointSet)
    ));
    assert!(matches!(
        TabularMdp::new(1, 0, vec![]),
        Err(FviError::NoActions)
    ));
}

proptest! {
    #[test]
    fn the_backup_is_a_gamma_contraction(
        seed in 0u64..1000,
        gamma in 0.0f64..=1.0,
        v in prop::collection::vec(-50.0f64..50.0, 8),
        w in prop::collection::vec(-50.0f64..50.0, 8),
        terminal in prop_oneof![Just(0.0), 0.0f64..0.5],
    ) {
        let mdp = random_mdp(seed, 8, 3, terminal);
        let (mut tv, mut tw) = (vec![0.0; 8], vec![0.0; 8]);
        mdp.backup(gamma, &v, &mut tv).unwrap();
        mdp.backup(gamma, &w, &mut tw).unwrap();
        prop_assert!(sup(&tv, &tw) <= gamma * sup(&v, &w) * (1.0 + 1e-12) + 1e-12);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever the run reports is borne out by running on: converged
    /// values are a fixed point, certified states keep moving the
    /// certified way, and a −∞ set is closed under every action.
    #[test]
    fn undiscounted_stop_reasons_are_sound(
        seed in 0u64..10_000,
        terminal in prop_oneof![Just(0.0), 0.0f64..0.2],
        reward_shift in -0.6f64..0.6,
    ) {
        let base = random_mdp(seed, 6, 2, terminal);
        // Shift rewards so that positive, negative and mixed cycles all occur.
        let rows = (0..6)
            .flat_map(|i| (0..2).map(move |a| (i, a)))
            .map(|(i, a)| TabularRow {
                reward: base.reward(i, a) + reward_shift,
                transitions: base.transitions(i, a).collect(),
                terminal_probability: base.terminal_probability(i, a),
            })
            .collect();
        let mdp = TabularMdp::new(6, 2, rows).unwrap();
        let params = ViParams::new(1.0).tolerance(1e-9).max_iterations(20_000);
        let sol = value_iteration(&mdp, &params).unwrap();
        let mut later = sol.values.clone();
        let mut tmp = vec![0.0; 6];
        for _ in 0..2_000 {
            mdp.backup(1.0, &later, &mut tmp).unwrap();
            std::mem::swap(&mut later, &mut tmp);
        }
        match &sol.info.stop {
            StopReason::Converged => prop_assert!(sup(&later, &sol.values) < 1e-4),
            StopReason::MaxIterations => {}
            StopReason::Unbounded { direction, states } => {
                prop_assert!(!states.is_empty());
                for &i in states {
                    let moved = later[i] - sol.values[i];
                    match direction {
                        Divergence::PlusInfinity => prop_assert!(moved > 2_000.0 * 1e-9),
                        Divergence::MinusInfinity => {
                            prop_assert!(moved < -2_000.0 * 1e-9);
                            for a in 0..2 {
                                prop_assert_eq!(mdp.terminal_probability(i, a), 0.0);
                                prop_assert!(mdp.transitions(i, a).all(|(j, _)| states.contains(&j)));
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn the_unbounded_stop_prints_a_short_line_on_many_states() {
    // 10,000 states that each pay −1 forever (issue 16: the message printed
    // every state, 23 KB): the text counts them and names the first few.
    let n = 10_000;
    let rows = (0..n)
        .map(|i| TabularRow {
            reward: -1.0,
            transitions: vec![((i + 1) % n, 1.0)],
            terminal_probability: 0.0,
        })
        .collect();
    let mdp = TabularMdp::new(n, 1, rows).unwrap();
    let sol = value_iteration(&mdp, &ViParams::new(1.0).max_iterations(1_000_000)).unwrap();
    let StopReason::Unbounded { states, .. } = &sol.info.stop else {
        panic!("expected a certified divergence, got {:?}", sol.info.stop);
    };
    assert_eq!(states.len(), n);
    let text = sol.info.stop.to_string();
    assert!(text.len() < 120, "{text}");
    assert!(text.contains("-∞ on 10000 states (0, 1, 2"), "{text}");
}
