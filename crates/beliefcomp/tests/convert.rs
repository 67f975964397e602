//! `beliefcomp convert` between `.pomdp`, `.pomdp.gz` and saved models.

use std::path::PathBuf;

mod common;
use common::{TIGER, beliefcomp, scratch};

#[test]
fn converting_through_every_format_keeps_the_model() {
    let original = pomdp_model::load(TIGER).unwrap();
    let dir = scratch("convert-formats");
    let saved = dir.join("tiger.bcpomdp");
    let gz = dir.join("tiger.pomdp.gz");
    let text = dir.join("tiger.pomdp");
    for (from, to) in [
        (PathBuf::from(TIGER), &saved),
        (saved.clone(), &gz),
        (gz.clone(), &text),
    ] {
        let out = beliefcomp(&["convert", from.to_str().unwrap(), to.to_str().unwrap()]);
        common::succeeded(&out);
        assert_eq!(pomdp_model::load(to).unwrap(), original, "{}", to.display());
    }
    assert!(pomdp_model::saved::is_saved_model(
        &std::fs::read(&saved).unwrap()
    ));
    assert_eq!(&std::fs::read(&gz).unwrap()[..2], &[0x1f, 0x8b]);
}

#[test]
fn an_unknown_output_extension_is_an_error_and_writes_nothing() {
    let out_path = scratch("convert-extension").join("tiger.txt");
    let out = beliefcomp(&["convert", TIGER, out_path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains(".bcpomdp"));
    assert!(!out_path.exists());
}
