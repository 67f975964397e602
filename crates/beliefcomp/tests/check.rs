//! `beliefcomp check`: exit status, stdout and stderr.

mod common;
use common::{TIGER, beliefcomp, scratch_file};

#[test]
fn a_valid_file_is_summarised() {
    let out = beliefcomp(&["check", TIGER]);
    common::succeeded(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("states        2 (named)"), "{text}");
    assert!(text.contains("actions       3 (named)"), "{text}");
    assert!(text.contains("discount      0.95"), "{text}");
    assert!(text.contains("support of 2 of 2 states"), "{text}");
    assert!(text.contains("0 (listen)"), "{text}");
}

#[test]
fn json_output_has_the_counts_and_discount() {
    let out = beliefcomp(&["check", "--json", TIGER]);
    let v = common::json(&out);
    assert_eq!(v["states"], 2);
    assert_eq!(v["actions"], 3);
    assert_eq!(v["observations"], 2);
    assert_eq!(v["discount"], 0.95);
    assert_eq!(v["start_support"], 2);
    assert_eq!(v["transition_nonzeros"], serde_json::json!([2, 4, 4]));
    assert_eq!(v["observation_nonzeros"], serde_json::json!([4, 4, 4]));
}

#[test]
fn a_malformed_file_exits_1_with_file_line_column_and_what_was_expected() {
    let text = std::fs::read_to_string(TIGER)
        .unwrap()
        .replace("O: listen\n0.85 0.15", "O: listen\n0.85 maybe");
    let line = text.lines().position(|l| l.contains("maybe")).unwrap() + 1;
    let path = scratch_file("malformed.pomdp", text);
    let out = beliefcomp(&["check", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let stderr = String::from_utf8(out.stderr).unwrap();
    let expected = format!(
        "{}:{line}:6: expected a number but found the name 'maybe'",
        path.display()
    );
    assert!(
        stderr.contains(&expected),
        "stderr: {stderr}\nexpected: {expected}"
    );
}

#[test]
fn an_invalid_model_and_a_missing_file_exit_1() {
    let text = std::fs::read_to_string(TIGER)
        .unwrap()
        .replace("0.15 0.85", "0.15 0.80");
    let path = scratch_file("invalid.pomdp", text);
    let out = beliefcomp(&["check", "--json", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains(
            "observation row for action 0 (listen), next state 1 (tiger-right) sums to 0.95"
        ),
        "{stderr}"
    );
    let out = beliefcomp(&["check", "/nonexistent/model.pomdp"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/model.pomdp"));
}
