//! Bad input is an error, never a panic: random token soups, damaged `.pomdp`
//! text and damaged saved models.

use pomdp_model::{format, saved};
use proptest::prelude::*;

const TIGER: &str = include_str!("../../../fixtures/tiger.pomdp");

const TOKENS: &[&str] = &[
    "discount:",
    "values:",
    "reward",
    "cost",
    "states:",
    "actions:",
    "observations:",
    "start:",
    "start include:",
    "start exclude:",
    "T:",
    "O:",
    "R:",
    ":",
    "*",
    "-",
    "+",
    "uniform",
    "identity",
    "reset",
    "0",
    "1",
    "2",
    "3",
    "0.5",
    "1.0",
    "0.25",
    "1e-1",
    "5.",
    ".5",
    "s0",
    "s1",
    "a",
    "b",
    "x",
    "\n",
    "# note\n",
    "E:",
    "1e999",
    "0.5.5",
    ";",
];

const PREAMBLE: &str =
    "discount: 0.9\nvalues: reward\nstates: s0 s1\nactions: a b\nobservations: 2\n";

proptest! {
    #[test]
    fn token_soup_never_panics(picks in prop::collection::vec(0..TOKENS.len(), 0..80), with_preamble in any::<bool>()) {
        let mut text = if with_preamble { PREAMBLE.to_string() } else { String::new() };
        for i in picks {
            text.push_str(TOKENS[i]);
            text.push(' ');
        }
        if let Err(e) = format::read_pomdp_str(&text) {
            prop_assert!(!e.to_string().is_empty());
        }
    }

    #[test]
    fn damaged_text_never_panics(start in 0..TIGER.len(), len in 0usize..40, byte in any::<u8>()) {
        let mut bytes = TIGER.as_bytes().to_vec();
        let end = (start + len).min(bytes.len());
        bytes.splice(start..end, [byte]);
        let _ = format::read_pomdp(&bytes[..], "damaged.pomdp");
    }

    #[test]
    fn damaged_saved_models_never_panic(flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let model = format::read_pomdp_str(TIGER).unwrap();
        let mut bytes = saved::to_bytes(&model);
        for (at, value) in flips {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        if let Ok(back) = saved::from_bytes(&bytes, "damaged.bcpomdp") {
            // Whatever decodes has passed validation again.
            prop_assert_eq!(back.n_states(), back.initial_belief().len());
        }
    }
}
