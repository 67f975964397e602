//! Validation through the builder: every error names what is wrong and where.

use pomdp_model::{CsrMatrix, ModelError, Pomdp, PomdpBuilder, Space};

fn names(list: &[&str]) -> Space {
    Space::named(list.iter().map(|s| s.to_string()).collect())
}

fn builder() -> PomdpBuilder {
    let o = CsrMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)]; 2]).unwrap();
    Pomdp::builder(
        names(&["left", "right"]),
        names(&["stay", "move"]),
        Space::numbered(2),
    )
    .observation(0, o.clone())
    .observation(1, o)
}

#[test]
fn a_transition_row_off_one_names_action_row_and_sum() {
    let t = CsrMatrix::from_rows(2, vec![vec![(0, 1.0)], vec![(0, 0.25), (1, 0.65)]]).unwrap();
    let err = builder().transition(1, t).build().unwrap_err();
    match &err {
        ModelError::RowSum {
            kind,
            action,
            row,
            sum,
            ..
        } => {
            assert_eq!(
                (*kind, action.as_str(), row.as_str()),
                ("transition", "1 (move)", "1 (right)")
            );
            assert!((sum - 0.9).abs() < 1e-12);
        }
        other => panic!("expected a row-sum error, got {other}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("action 1 (move)")
            && text.contains("state 1 (right)")
            && text.contains("sums to 0.9"),
        "{text}"
    );
}

#[test]
fn an_observation_row_off_one_is_reported_for_its_next_state() {
    let o = CsrMatrix::from_rows(2, vec![vec![(0, 1.0)], vec![(1, 1.5)]]).unwrap();
    let err = builder().observation(0, o).build().unwrap_err().to_string();
    assert!(
        err.contains("observation row for action 0 (stay), next state 1 (right) sums to 1.5"),
        "{err}"
    );
}

#[test]
fn negative_or_non_finite_values_and_bad_beliefs_are_errors() {
    let t = CsrMatrix::from_rows(2, vec![vec![(0, 1.5), (1, -0.5)], vec![(1, 1.0)]]).unwrap();
    let err = builder().transition(0, t).build().unwrap_err();
    assert!(
        matches!(err, ModelError::InvalidValue { value, .. } if value == -0.5),
        "{err}"
    );
    let err = builder()
        .reward(1, 0, f64::NAN)
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("reward of state 1 (right), action 0 (stay)"),
        "{err}"
    );
    let err = builder()
        .initial_belief(vec![0.7, 0.7])
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("initial belief") && err.contains("sums to 1.4"),
        "{err}"
    );
    // The initial belief's faults are typed: its sum, a bad entry, its length.
    let err = builder()
        .initial_belief(vec![0.7, 0.7])
        .build()
        .unwrap_err();
    assert!(
        matches!(err, ModelError::InitialBeliefSum { sum, .. } if (sum - 1.4).abs() < 1e-12),
        "{err}"
    );
    let err = builder()
        .initial_belief(vec![1.5, -0.5])
        .build()
        .unwrap_err();
    assert!(
        matches!(&err, ModelError::InvalidValue { location, value }
            if *value == -0.5 && location.contains("initial belief")),
        "{err}"
    );
    let err = builder().initial_belief(vec![1.0]).build().unwrap_err();
    assert!(
        matches!(
            err,
            ModelError::SizeMismatch {
                expected: 2,
                found: 1,
                ..
            }
        ),
        "{err}"
    );
    let err = builder().discount(1.5).build().unwrap_err();
    assert!(matches!(err, ModelError::Discount(d) if d == 1.5));
    let wrong = CsrMatrix::identity(3);
    let err = builder().transition(0, wrong).build().unwrap_err();
    assert!(
        matches!(&err, ModelError::SizeMismatch { what, expected: 2, found: 3 }
            if what.starts_with("transition matrix rows")),
        "{err}"
    );
}
