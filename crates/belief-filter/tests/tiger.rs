//! The filter on Tiger (`fixtures/tiger.pomdp`) against beliefs computed by
//! hand, and the behaviour of the filter at the edges (impossible
//! observations, resets during collection).

use belief_filter::{BeliefSet, Controller, FilterError, collect_beliefs, filter};
use pomdp_model::{CsrMatrix, Pomdp, Space, format};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TIGER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/tiger.pomdp");
const LISTEN: usize = 0;
const OPEN_LEFT: usize = 1;
const HEAR_LEFT: usize = 0;
const HEAR_RIGHT: usize = 1;

fn tiger() -> Pomdp {
    format::read_pomdp_file(TIGER).expect("the fixture parses")
}

/// Runs listen/observe steps from the uniform belief.
fn listen(model: &Pomdp, heard: &[usize]) -> Vec<f64> {
    let mut b = model.initial_belief().to_vec();
    for &z in heard {
        b = filter::step(model, &(), &b, LISTEN, z).unwrap().1;
    }
    b
}

fn assert_close(got: &[f64], want: &[f64]) {
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= 1e-12, "got {got:?}, want {want:?}");
    }
}

#[test]
fn listening_matches_hand_computed_beliefs() {
    let m = tiger();
    // b(tiger-left) after k "left" and j "right" answers is
    // 0.85^k 0.15^j / (0.85^k 0.15^j + 0.15^k 0.85^j); with 0.85 = 17/20, 0.15 = 3/20:
    let cases: [(&[usize], f64); 7] = [
        (&[], 0.5),
        (&[HEAR_LEFT], 17.0 / 20.0),
        (&[HEAR_LEFT, HEAR_LEFT], 289.0 / 298.0),
        (&[HEAR_LEFT, HEAR_LEFT, HEAR_LEFT], 4913.0 / 4940.0),
        (&[HEAR_RIGHT], 3.0 / 20.0),
        (&[HEAR_RIGHT, HEAR_RIGHT], 9.0 / 298.0),
        (&[HEAR_LEFT, HEAR_RIGHT], 0.5),
    ];
    for (heard, left) in cases {
        assert_close(&listen(&m, heard), &[left, 1.0 - left]);
    }
    assert_close(
        &listen(&m, &[HEAR_LEFT, HEAR_RIGHT, HEAR_LEFT, HEAR_LEFT]),
        &[289.0 / 298.0, 9.0 / 298.0],
    );
}

#[test]
fn likelihoods_of_what_is_heard_match_hand_computed_values() {
    let m = tiger();
    let b = listen(&m, &[HEAR_LEFT]);
    let predicted = filter::predict(&m, &(), &b, LISTEN).unwrap();
    assert_close(&predicted, &[0.85, 0.15]);
    let p = filter::observation_likelihoods(&m, &(), &predicted, LISTEN).unwrap();
    // 0.85 * 0.85 + 0.15 * 0.15 and 0.85 * 0.15 + 0.15 * 0.85.
    assert_close(&p, &[0.745, 0.255]);
}

#[test]
fn opening_a_door_forgets_everything() {
    let m = tiger();
    let b = listen(&m, &[HEAR_LEFT, HEAR_LEFT]);
    let (_, after) = filter::step(&m, &(), &b, OPEN_LEFT, HEAR_RIGHT).unwrap();
    assert_close(&after, &[0.5, 0.5]);
    assert!(m.resets(0, OPEN_LEFT) && m.resets(1, OPEN_LEFT));
}

#[test]
fn an_impossible_observation_is_an_error_naming_action_and_observation() {
    // Two states, a perfect sensor: in state 0 the observation is always 0.
    let exact = CsrMatrix::identity(2);
    let m = Pomdp::builder(Space::numbered(2), Space::numbered(2), Space::numbered(2))
        .transition(0, exact.clone())
        .transition(1, exact.clone())
        .observation(0, exact.clone())
        .observation(1, exact)
        .build()
        .unwrap();
    let err = filter::step(&m, &(), &[1.0, 0.0], 1, 1).unwrap_err();
    assert!(matches!(
        err,
        FilterError::ImpossibleObservation {
            action: 1,
            observation: 1
        }
    ));
    let text = err.to_string();
    assert!(
        text.contains("observation 1") && text.contains("action 1"),
        "{text}"
    );
    assert!(filter::step(&m, &(), &[1.0, 0.0], 1, 0).is_ok());
}

#[test]
fn bad_sizes_are_errors_not_panics() {
    let m = tiger();
    assert!(matches!(
        filter::predict(&m, &(), &[1.0], 0),
        Err(FilterError::BeliefLength {
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        filter::predict(&m, &(), &[0.5, 0.5], 3),
        Err(FilterError::OutOfRange {
            what: "action",
            index: 3,
            count: 3
        })
    ));
    assert!(matches!(
        filter::update(&m, &(), &[0.5, 0.5], 0, 2),
        Err(FilterError::OutOfRange {
            what: "observation",
            index: 2,
            count: 2
        })
    ));
}

/// Listens `n` times, then opens the left door.
struct ListenThenOpen {
    n: usize,
    count: usize,
}

impl Controller<()> for ListenThenOpen {
    fn act(&mut self, _: &(), _: &[f64], _: &mut dyn RngCore) -> usize {
        self.count += 1;
        if self.count > self.n {
            OPEN_LEFT
        } else {
            LISTEN
        }
    }
    fn reset(&mut self) {
        self.count = 0;
    }
}

/// Tiger with γ = 1, where opening a door ends the episode.
fn episodic_tiger() -> Pomdp {
    let text = std::fs::read_to_string(TIGER).expect("the fixture reads");
    assert!(text.contains("discount: 0.95"));
    format::read_pomdp_str(&text.replace("discount: 0.95", "discount: 1.0"))
        .expect("the fixture parses")
}

fn collect(seed: u64) -> BeliefSet {
    let m = episodic_tiger();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut controller = ListenThenOpen { n: 2, count: 0 };
    collect_beliefs(&m, &mut controller, 12, &mut rng).unwrap()
}

#[test]
fn collection_restarts_after_every_reset_and_is_reproducible() {
    let set = collect(3);
    assert_eq!((set.n_states(), set.len()), (2, 12));
    assert_eq!(set.as_column_major().len(), 24);
    // Episodes are listen, listen, open: beliefs 0, 3, 6, 9 are the start belief.
    for j in [0, 3, 6, 9] {
        assert_eq!(set.belief(j), &[0.5, 0.5], "belief {j}");
    }
    // After one listen the belief is 0.85 or 0.15 on the left.
    for j in [1, 4, 7, 10] {
        let left = set.belief(j)[0];
        assert!(
            (left - 0.85).abs() < 1e-12 || (left - 0.15).abs() < 1e-12,
            "belief {j}: {left}"
        );
    }
    assert_eq!(collect(3), set);
}

#[test]
fn with_discount_below_one_a_reset_is_filtered_like_any_step() {
    // γ = 0.95: the episode goes on through the door, so the controller is
    // never told to restart and keeps opening after its two listens.
    let m = tiger();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut controller = ListenThenOpen { n: 2, count: 0 };
    let (set, info) = belief_filter::collect_episodes(
        &m,
        &mut controller,
        &belief_filter::CollectParams::new(6),
        &mut rng,
    )
    .unwrap();
    assert_eq!((info.resets, info.episodes), (0, 1));
    assert_eq!(controller.count, 6);
    // After a door the belief is b₀ filtered by the uninformative observation.
    for j in 3..6 {
        assert_close(set.belief(j), &[0.5, 0.5]);
    }
}
