//! Writing a model (as `.pomdp` text or as a saved model) and reading it back
//! gives an identical model; broken saved models are errors.

use std::path::PathBuf;

use pomdp_model::{CsrMatrix, ModelError, Pomdp, Space, format, saved};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TIGER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/tiger.pomdp");

/// A random sparse distribution over `n` outcomes (support of 1 to 3 entries).
fn sparse_row(rng: &mut ChaCha8Rng, n: usize) -> Vec<(usize, f64)> {
    let k = rng.random_range(1..=n.min(3));
    let mut cols: Vec<usize> = (0..n).collect();
    for i in 0..k {
        let j = rng.random_range(i..n);
        cols.swap(i, j);
    }
    let weights: Vec<f64> = (0..k).map(|_| rng.random_range(0.05..1.0)).collect();
    let total: f64 = weights.iter().sum();
    cols[..k]
        .iter()
        .zip(&weights)
        .map(|(&c, &w)| (c, w / total))
        .collect()
}

fn space(rng: &mut ChaCha8Rng, prefix: &str, n: usize, named: bool) -> Space {
    if named {
        Space::named(
            (0..n)
                .map(|i| format!("{prefix}{}-x_{i}", rng.random_range(0..9)))
                .collect(),
        )
    } else {
        Space::numbered(n)
    }
}

fn random_model(seed: u64, ns: usize, na: usize, nz: usize, named: bool) -> Pomdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (states, actions, observations) = (
        space(&mut rng, "s", ns, named),
        space(&mut rng, "a", na, named),
        space(&mut rng, "o", nz, named),
    );
    let mut b = Pomdp::builder(states, actions, observations).discount(rng.random::<f64>());
    for a in 0..na {
        let t = CsrMatrix::from_rows(ns, (0..ns).map(|_| sparse_row(&mut rng, ns))).unwrap();
        let o = CsrMatrix::from_rows(nz, (0..ns).map(|_| sparse_row(&mut rng, nz))).unwrap();
        b = b.transition(a, t).observation(a, o);
        for s in 0..ns {
            let r = if rng.random::<f64>() < 0.3 {
                0.0
            } else {
                rng.random_range(-100.0..100.0)
            };
            b = b.reward(s, a, r);
        }
    }
    let mut b0 = vec![0.0; ns];
    for (s, p) in sparse_row(&mut rng, ns) {
        b0[s] = p;
    }
    b.initial_belief(b0).build().expect("a valid random model")
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pomdp-model-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

proptest! {
    #[test]
    fn pomdp_text_round_trip_is_identical(
        seed in any::<u64>(), ns in 1usize..9, na in 1usize..4, nz in 1usize..5, named in any::<bool>()
    ) {
        let model = random_model(seed, ns, na, nz, named);
        let text = format::to_pomdp_string(&model).unwrap();
        let back = format::read_pomdp_str(&text).unwrap();
        prop_assert_eq!(back, model);
    }

    #[test]
    fn saved_model_round_trip_is_identical(seed in any::<u64>(), ns in 1usize..9, named in any::<bool>()) {
        let model = random_model(seed, ns, 2, 3, named);
        let back = saved::from_bytes(&saved::to_bytes(&model), "memory").unwrap();
        prop_assert_eq!(back, model);
    }
}

#[test]
fn files_round_trip_through_load_in_every_format() {
    let model = format::read_pomdp_file(TIGER).unwrap();
    for name in ["tiger.pomdp", "tiger.pomdp.gz", "tiger.bcpomdp"] {
        let path = temp_path(name);
        if name.ends_with(".bcpomdp") {
            saved::save(&model, &path).unwrap();
        } else {
            format::write_pomdp_file(&model, &path).unwrap();
        }
        assert_eq!(pomdp_model::load(&path).unwrap(), model, "{name}");
        let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    }
    let gz = std::fs::read(temp_path("tiger.pomdp.gz")).unwrap();
    assert_eq!(&gz[..2], &[0x1f, 0x8b], "a .gz path is written compressed");
}

fn saved_error(bytes: &[u8]) -> String {
    match saved::from_bytes(bytes, "model.bcpomdp") {
        Err(ModelError::SavedModel { file, message }) => {
            assert_eq!(file, "model.bcpomdp");
            message
        }
        Err(other) => panic!("expected a saved-model error, got {other}"),
        Ok(_) => panic!("expected a saved-model error, the bytes loaded"),
    }
}

#[test]
fn truncated_foreign_and_wrong_version_saved_models_are_errors() {
    let bytes = saved::to_bytes(&random_model(7, 6, 2, 3, true));
    for cut in [bytes.len() - 1, bytes.len() / 2, 21, 12] {
        let msg = saved_error(&bytes[..cut]);
        assert!(msg.contains("truncated"), "cut at {cut}: {msg}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(saved_error(&longer).contains("trailing data"));
    let text = std::fs::read(TIGER).unwrap();
    assert!(saved_error(&text).contains("not a saved model"));
    let mut other_version = bytes.clone();
    other_version[8..12].copy_from_slice(&(saved::FORMAT_VERSION + 1).to_le_bytes());
    assert!(saved_error(&other_version).contains("format version 2"));
    // A payload of the right length whose content is garbage.
    let mut garbage = bytes.clone();
    for b in &mut garbage[20..] {
        *b = 0xff;
    }
    assert!(saved_error(&garbage).contains("corrupt"));
    let path = temp_path("foreign.bcpomdp");
    std::fs::write(&path, b"not a model at all").unwrap();
    assert!(matches!(
        saved::load(&path),
        Err(ModelError::SavedModel { .. })
    ));
}

#[test]
fn a_saved_model_that_decodes_but_is_invalid_is_rejected() {
    // Corrupt a stored probability (0.85 in O(listen)) so that the payload
    // still decodes but a row no longer sums to 1.
    let model = format::read_pomdp_file(TIGER).unwrap();
    let bytes = saved::to_bytes(&model);
    let needle = 0.85f64.to_le_bytes();
    let at = bytes
        .windows(8)
        .position(|w| w == needle)
        .expect("0.85 is stored");
    let mut bad = bytes.clone();
    bad[at..at + 8].copy_from_slice(&0.5f64.to_le_bytes());
    let msg = saved_error(&bad);
    assert!(
        msg.contains("invalid model") && msg.contains("sums to"),
        "{msg}"
    );
}

#[test]
fn a_name_given_twice_is_a_write_error_naming_it() {
    let o = CsrMatrix::from_rows(1, vec![vec![(0, 1.0)]; 2]).unwrap();
    let m = Pomdp::builder(
        Space::numbered(2),
        Space::named(vec!["go".into(), "go".into()]),
        Space::numbered(1),
    )
    .transition(0, CsrMatrix::identity(2))
    .transition(1, CsrMatrix::identity(2))
    .observation(0, o.clone())
    .observation(1, o)
    .build()
    .unwrap();
    match format::to_pomdp_string(&m) {
        Err(ModelError::DuplicateName { space, name }) => {
            assert_eq!((space, name.as_str()), ("action", "go"));
        }
        other => panic!("expected a duplicate-name error, got {other:?}"),
    }
}

#[test]
fn names_the_format_cannot_express_are_write_errors() {
    let t = CsrMatrix::identity(2);
    let o = CsrMatrix::from_rows(1, vec![vec![(0, 1.0)]; 2]).unwrap();
    for bad in ["two words", "9lives", "reset", ""] {
        let m = Pomdp::builder(
            Space::named(vec!["ok".into(), bad.into()]),
            Space::numbered(1),
            Space::numbered(1),
        )
        .transition(0, t.clone())
        .observation(0, o.clone())
        .build()
        .unwrap();
        match format::to_pomdp_string(&m) {
            Err(ModelError::UnwritableName { space, name }) => {
                assert_eq!((space, name.as_str()), ("state", bad));
                let text = format::to_pomdp_string(&m).unwrap_err().to_string();
                assert!(text.contains(&format!("'{bad}'")), "{text}");
            }
            other => panic!("{bad:?}: expected a write error, got {other:?}"),
        }
    }
}
