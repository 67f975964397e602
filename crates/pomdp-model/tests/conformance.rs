//! Conformance against the shared benchmark POMDPs.
//!
//! For every `.pomdp`, `.POMDP` or `.pomdp.gz` file in the folder given by
//! `BELIEFCOMP_POMDP_DIR` (default: `../shared/data/pomdp` beside the
//! workspace): the file parses and validates, the state/action/observation
//! counts equal what its `states:`/`actions:`/`observations:` lines declare
//! (read here independently of the parser), and writing then reading the
//! model, as text and as a saved model, gives back an identical model.
//! Without the folder the test prints why and passes.
//!
//! Run: `cargo test --release -p pomdp-model --test conformance -- --nocapture`.

use std::io::Read;
use std::path::{Path, PathBuf};

use pomdp_model::{format, saved};

fn folder() -> PathBuf {
    match std::env::var_os("BELIEFCOMP_POMDP_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/pomdp"),
    }
}

fn is_pomdp_file(path: &Path) -> bool {
    let name = path
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .to_ascii_lowercase();
    name.ends_with(".pomdp") || name.ends_with(".pomdp.gz")
}

fn text_of(path: &Path) -> String {
    let mut bytes = std::fs::read(path).expect("readable file");
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .read_to_end(&mut out)
            .expect("valid gzip");
        bytes = out;
    }
    String::from_utf8(bytes).expect("ASCII text")
}

/// The size a `keyword:` line declares: a count, or the number of names.
/// Assumes (as every benchmark file does) that a declaration fits on one line.
fn declared(text: &str, keyword: &str) -> Option<usize> {
    text.lines().find_map(|line| {
        let line = line.split('#').next().unwrap_or("").trim();
        let rest = line.strip_prefix(keyword)?.trim_start().strip_prefix(':')?;
        let words: Vec<&str> = rest.split_whitespace().collect();
        match words.as_slice() {
            [one] if one.chars().all(|c| c.is_ascii_digit()) => one.parse().ok(),
            names => Some(names.len()),
        }
    })
}

#[test]
fn every_shared_benchmark_parses_validates_and_round_trips() {
    let dir = folder();
    let Ok(entries) = std::fs::read_dir(&dir) else {
        println!(
            "conformance skipped: {} is not a readable folder (set BELIEFCOMP_POMDP_DIR to run it)",
            dir.display()
        );
        return;
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("directory entry").path())
        .filter(|p| is_pomdp_file(p))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no .pomdp files in {}", dir.display());
    for path in &files {
        let name = path.display();
        let model = pomdp_model::load(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let text = text_of(path);
        let counts = (model.n_states(), model.n_actions(), model.n_observations());
        let expected = (
            declared(&text, "states").expect("states: line"),
            declared(&text, "actions").expect("actions: line"),
            declared(&text, "observations").unwrap_or(1),
        );
        assert_eq!(counts, expected, "{name}: counts");
        let written = format::to_pomdp_string(&model).unwrap_or_else(|e| panic!("{name}: {e}"));
        let back =
            format::read_pomdp_str(&written).unwrap_or_else(|e| panic!("{name} (rewritten): {e}"));
        assert!(back == model, "{name}: write-read round trip differs");
        let restored = saved::from_bytes(&saved::to_bytes(&model), "memory").unwrap();
        assert!(restored == model, "{name}: saved-model round trip differs");
        println!(
            "{name}: {} states, {} actions, {} observations: ok",
            counts.0, counts.1, counts.2
        );
    }
}
