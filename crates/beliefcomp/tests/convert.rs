//! `beliefcomp convert` between `.pomdp`, `.pomdp.gz` and saved models.

use std::path::PathBuf;
use std::process::{Command, Output};

const TIGER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/tiger.pomdp");

fn beliefcomp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_beliefcomp"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("beliefcomp-convert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn converting_through_every_format_keeps_the_model() {
    let original = pomdp_model::load(TIGER).unwrap();
    let saved = temp_path("tiger.bcpomdp");
    let gz = temp_path("tiger.pomdp.gz");
    let text = temp_path("tiger.pomdp");
    for (from, to) in [
        (PathBuf::from(TIGER), &saved),
        (saved.clone(), &gz),
        (gz.clone(), &text),
    ] {
        let out = beliefcomp(&["convert", from.to_str().unwrap(), to.to_str().unwrap()]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(pomdp_model::load(to).unwrap(), original, "{}", to.display());
    }
    assert!(pomdp_model::saved::is_saved_model(
        &std::fs::read(&saved).unwrap()
    ));
    assert_eq!(&std::fs::read(&gz).unwrap()[..2], &[0x1f, 0x8b]);
}

#[test]
fn an_unknown_output_extension_is_an_error_and_writes_nothing() {
    let out_path = temp_path("tiger.txt");
    let out = beliefcomp(&["convert", TIGER, out_path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains(".bcpomdp"));
    assert!(!out_path.exists());
}
