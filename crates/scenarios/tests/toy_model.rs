//! The toy model of section 3: sizes, validation, resets, rewards, and the
//! two-von-Mises shape of its exact beliefs.

use std::f64::consts::TAU;

use belief_filter::{FilterModel, GenerativeModel, filter};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use scenarios::toy::{DECLARE, LEFT, RIGHT, SENSE};
use scenarios::von_mises::{fit_von_mises, kl_divergence, von_mises_pmf};
use scenarios::{ScenarioError, Toy, ToyConfig};

fn config(positions: usize) -> ToyConfig {
    ToyConfig {
        positions,
        step: 2,
        motion_concentration: 25.0,
        observation_concentration: 5.0,
        initial_mean: positions as f64 / 2.0,
        initial_concentration: 1.0,
        goals: [positions / 4, 3 * positions / 4],
        goal_half_width: 1,
        goal_reward: 10.0,
        wrong_goal_reward: -1.0,
        move_reward: -0.1,
        sense_reward: -0.1,
        discount: 1.0,
    }
}

#[test]
fn the_200_state_problem_has_the_papers_sizes_and_resets_on_declare() {
    let toy = Toy::new(config(100)).unwrap();
    let m = toy.pomdp();
    assert_eq!(
        (m.n_states(), m.n_actions(), m.n_observations()),
        (200, 4, 102)
    );
    for s in 0..200 {
        assert!(m.resets(s, DECLARE), "declare_goal resets in state {s}");
        for a in [LEFT, RIGHT, SENSE] {
            assert!(!m.resets(s, a));
        }
    }
    // Initial belief: half per corridor, the same von Mises (κ = 1) in each.
    let b0 = m.initial_belief();
    let [w0, w1] = toy.corridor_probabilities(b0);
    assert!((w0 - 0.5).abs() < 1e-12 && (w1 - 0.5).abs() < 1e-12);
    assert_eq!(b0[..100], b0[100..]);
    let (mean, kappa) = fit_von_mises(&b0[..100]);
    assert!((mean - 50.0).abs() < 1e-9 && (kappa - 1.0).abs() < 1e-6);
}

#[test]
fn declare_goal_pays_only_in_the_current_corridors_goal_region() {
    let toy = Toy::new(config(20)).unwrap();
    let m = toy.pomdp();
    // Goals: position 5 in corridor 0, 15 in corridor 1, half width 1.
    for (c, p, paid) in [
        (0, 5, true),
        (0, 6, true),
        (0, 7, false),
        (0, 15, false),
        (1, 15, true),
        (1, 5, false),
    ] {
        let s = toy.state(c, p);
        assert_eq!(toy.in_goal_region(s), paid, "corridor {c} position {p}");
        assert_eq!(m.reward(s, DECLARE), if paid { 10.0 } else { -1.0 });
    }
    assert_eq!(m.reward(0, LEFT), -0.1);
    assert_eq!(m.reward(0, SENSE), -0.1);
}

#[test]
fn motion_wraps_around_and_sensing_reports_the_corridor() {
    let toy = Toy::new(config(20)).unwrap();
    let m = toy.pomdp();
    // From position 19 of corridor 1, `right` by 2 lands near position 1 of corridor 1.
    let s = toy.state(1, 19);
    let row: Vec<f64> = (0..40).map(|t| m.transition(RIGHT).get(s, t)).collect();
    let best = (0..40).max_by(|&a, &b| row[a].total_cmp(&row[b])).unwrap();
    assert_eq!(best, toy.state(1, 1));
    assert!(
        row[..20].iter().all(|&p| p == 0.0),
        "motion never changes corridor"
    );
    assert_eq!(m.observation(SENSE).get(toy.state(1, 3), 21), 1.0);
    assert_eq!(m.observation(SENSE).get(toy.state(0, 3), 20), 1.0);
}

#[test]
fn the_model_round_trips_through_the_pomdp_format() {
    // The run writes the model as `.pomdp` so other solvers see the same problem.
    let toy = Toy::new(config(20)).unwrap();
    let text = pomdp_model::format::to_pomdp_string(toy.pomdp()).unwrap();
    let back = pomdp_model::format::read_pomdp_str(&text).unwrap();
    assert_eq!(&back, toy.pomdp());
    assert!(back.resets(0, DECLARE));
}

#[test]
fn bad_constants_are_errors_that_name_the_value() {
    type Edit = fn(&mut ToyConfig);
    let cases: [(Edit, &str); 5] = [
        (|c| c.positions = 2, "positions"),
        (
            |c| c.motion_concentration = f64::NAN,
            "motion_concentration",
        ),
        (|c| c.goals = [3, 99], "goal 99"),
        (|c| c.goal_half_width = 10, "goal_half_width"),
        (|c| c.move_reward = 0.0, "move and sense rewards"),
    ];
    for (edit, needle) in cases {
        let mut c = config(20);
        edit(&mut c);
        match Toy::new(c) {
            Err(ScenarioError::Config(msg)) => assert!(msg.contains(needle), "{msg}"),
            other => panic!("expected a config error about {needle}, got {other:?}"),
        }
    }
}

#[test]
fn config_round_trips_through_toml() {
    let c = config(20);
    let text = toml::to_string(&c).unwrap();
    assert_eq!(ToyConfig::from_toml(&text).unwrap(), c);
    assert!(matches!(
        ToyConfig::from_toml("positions = 20\nsurprise = 1"),
        Err(ScenarioError::Parse(_))
    ));
}

/// The update (eq. 35) of a von Mises belief on a von Mises reading is the
/// von Mises whose natural parameters add: κ' e^{iμ'} = κ e^{iμ} + κ_o e^{iz}.
#[test]
fn a_position_reading_multiplies_von_mises_exactly() {
    let toy = Toy::new(config(40)).unwrap();
    let m = toy.pomdp();
    let prior = m.initial_belief().to_vec();
    let z = 7;
    let post = filter::update(m, &(), &prior, LEFT, z).unwrap();
    let angle = |p: f64| TAU * p / 40.0;
    let (re, im) = (
        1.0 * angle(20.0).cos() + 5.0 * angle(z as f64).cos(),
        1.0 * angle(20.0).sin() + 5.0 * angle(z as f64).sin(),
    );
    let expected = von_mises_pmf(
        40,
        (im.atan2(re) / TAU * 40.0).rem_euclid(40.0),
        re.hypot(im),
    );
    for c in 0..2 {
        let half: Vec<f64> = post[c * 40..(c + 1) * 40].iter().map(|p| 2.0 * p).collect();
        for (a, b) in half.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-13, "{a} vs {b}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Along any run of left/right/sense with sampled observations, the exact
    /// belief is w ⊗ f: corridor weights in {0, ½, 1} (only sensing moves
    /// them, and it is exact), the same position distribution f in both
    /// corridors, and f within KL 0.01 of a von Mises (a reading keeps the
    /// shape exactly; a noisy move convolves two von Mises, which is a von
    /// Mises only approximately).
    #[test]
    fn exact_beliefs_keep_the_two_von_mises_shape(
        actions in proptest::collection::vec(prop_oneof![Just(LEFT), Just(RIGHT), Just(SENSE)], 1..40),
        seed in any::<u64>(),
    ) {
        let toy = Toy::new(config(40)).unwrap();
        let m = toy.pomdp();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ((), mut s) = m.sample_initial(&mut rng);
        let mut b = m.initial_belief().to_vec();
        for a in actions {
            let out = m.step(&(), s, a, &mut rng);
            b = filter::step(m, &(), &b, a, out.observation).unwrap().1;
            s = out.hidden;
            let w = toy.corridor_probabilities(&b);
            prop_assert!(w.iter().all(|&x| [0.0, 0.5, 1.0].iter().any(|v| (x - v).abs() < 1e-12)), "weights {w:?}");
            let c = if w[0] > 0.0 { 0 } else { 1 };
            let f: Vec<f64> = b[c * 40..(c + 1) * 40].iter().map(|p| p / w[c]).collect();
            if w[0] > 0.0 && w[1] > 0.0 {
                let g: Vec<f64> = b[40..].iter().map(|p| p / w[1]).collect();
                prop_assert!(f.iter().zip(&g).all(|(x, y)| (x - y).abs() <= 1e-12 * x.max(*y)));
            }
            let (mean, kappa) = fit_von_mises(&f);
            let kl = kl_divergence(&f, &von_mises_pmf(40, mean, kappa));
            prop_assert!(kl < 0.01, "KL to the fitted von Mises {kl}");
        }
        prop_assert_eq!(m.n_hidden(), 80);
    }
}
