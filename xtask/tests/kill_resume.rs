//! Interrupted and repeated runs of `cargo xtask reproduce toy --quick` on a
//! reduced configuration (`toy-tiny.toml`, a few seconds a run; issue 16):
//!
//! - `kill -9` at several moments, each followed by a rerun into the same
//!   folder, ends with every output file byte-identical to an uninterrupted
//!   run's (wall-clock seconds are in `timings.csv`, left out, and in the
//!   planning-time fields of issue 15's equal-time comparison, which are
//!   results of their rows: those files are compared without them);
//! - damaged, swapped and half-written outputs are recomputed, with a
//!   warning naming the file;
//! - a rerun with another `--seed` into the same folder gives exactly the
//!   files of a fresh run with that seed (nothing stale is mixed in);
//! - an output folder that cannot be written is an error before any stage;
//! - a disk that fills up (a tiny tmpfs) is a clear error naming the file,
//!   losing nothing already written: the folder, moved to a disk with
//!   room, resumes to the files of a clean run, recomputing nothing.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/toy-tiny.toml");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xtask-kill-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    dir
}

fn command(out: &Path, seed: u64) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.args(["reproduce", "toy", "--quick", "--config", CONFIG, "--seed"])
        .arg(seed.to_string())
        .arg("--out")
        .arg(out)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(Stdio::null());
    c
}

/// Runs to the end; returns stderr.
fn run(out: &Path, seed: u64) -> String {
    let o = command(out, seed).output().expect("xtask runs");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "reproduce failed: {err}");
    err
}

/// Every file under `dir` (relative path → bytes), but `timings.csv`.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let key = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                if key != "timings.csv" {
                    out.insert(key, fs::read(&p).unwrap());
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The timing fields of issue 15's equal-planning-time comparison, which
/// are results of their rows (Perseus gets E-PCA's measured planning time
/// as its budget), so they live in `policy/*.json` and `report.md` and no
/// two runs share them; everything else must match byte for byte.
const TIMED_KEYS: [&str; 2] = ["plan_seconds", "time_limit"];

/// A policy JSON without its timing fields.
fn untimed_json(bytes: &[u8]) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                for k in TIMED_KEYS {
                    m.remove(k);
                }
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_slice(bytes).expect("a policy JSON");
    strip(&mut v);
    v
}

/// report.md with the digits masked on the lines about planning time: those
/// naming it or Perseus, and the section at equal planning time.
fn untimed_report(bytes: &[u8]) -> Vec<String> {
    let mut timed_section = false;
    String::from_utf8_lossy(bytes)
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                timed_section = l.contains("equal planning time");
            }
            if timed_section || l.contains("planning") || l.contains("Perseus") {
                l.chars()
                    .map(|c| if c.is_ascii_digit() { '0' } else { c })
                    .collect()
            } else {
                l.to_string()
            }
        })
        .collect()
}

/// The files of `a` and `b` that differ byte for byte.
fn differing(a: &Path, b: &Path) -> Vec<String> {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "the two folders hold other files"
    );
    fa.keys().filter(|k| fa[*k] != fb[*k]).cloned().collect()
}

/// `a` and `b` hold the same files, byte-identical except where the timing
/// fields of `timed` files (found by comparing two clean runs) differ.
fn assert_same(a: &Path, b: &Path, timed: &[String]) {
    let (fa, fb) = (files(a), files(b));
    for k in differing(a, b) {
        // The toy report's planning times are rounded: two clean runs on an
        // idle machine can print the same ones, so report.md is always
        // compared without them.
        assert!(timed.contains(&k) || k == "report.md", "{k} differs");
        if k.starts_with("policy/") {
            assert_eq!(untimed_json(&fa[&k]), untimed_json(&fb[&k]), "{k}");
        } else if k == "report.md" {
            let (ra, rb) = (untimed_report(&fa[&k]), untimed_report(&fb[&k]));
            assert_eq!(ra.len(), rb.len(), "report.md: other line counts");
            for (la, lb) in ra.iter().zip(&rb) {
                assert_eq!(la, lb, "report.md differs beyond its planning times");
            }
        }
        // A stamp differs with the hash of its timed output, checked above.
    }
}

#[test]
fn kills_resumes_and_reseeds_give_the_files_of_clean_runs() {
    let clean = scratch("clean");
    let start = Instant::now();
    run(&clean, 3);
    let whole = start.elapsed();
    // Two clean runs with one seed write identical files.
    let again = scratch("again");
    run(&again, 3);
    let timed = differing(&clean, &again);
    for k in &timed {
        let policy_stamp = k.starts_with(".stages/policy-") || k.starts_with("policy/");
        assert!(
            (policy_stamp && k.ends_with(".json")) || k == "report.md",
            "{k} differs between two clean runs with one seed"
        );
    }
    assert_same(&clean, &again, &timed);
    assert!(
        fs::read_to_string(clean.join("timings.csv"))
            .unwrap()
            .starts_with("stage,seconds")
    );

    // kill -9 at 10%, 30%, ..., 90% of a clean run's time, each into the
    // folder the previous killed run left; then run to the end.
    let killed = scratch("killed");
    for k in [1u32, 3, 5, 7, 9] {
        let mut child = command(&killed, 3).stderr(Stdio::null()).spawn().unwrap();
        std::thread::sleep(whole * k / 10);
        let _ = child.kill(); // SIGKILL
        child.wait().unwrap();
    }
    let log = run(&killed, 3);
    assert_same(&clean, &killed, &timed);
    let leftovers: Vec<String> = files(&killed)
        .into_keys()
        .filter(|k| k.contains(".xtask-tmp-") || k.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?} ({log})");

    // Damaged, swapped and truncated outputs are recomputed, named.
    let model = |l: u32| killed.join(format!("models/epca-{l:02}.bin"));
    let mut bytes = fs::read(model(2)).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x5a;
    fs::write(model(2), &bytes).unwrap();
    fs::copy(model(1), model(3)).unwrap();
    let policy = killed.join("policy/qmdp.json");
    let text = fs::read(&policy).unwrap();
    fs::write(&policy, &text[..text.len() / 2]).unwrap();
    let log = run(&killed, 3);
    for damaged in ["epca-02.bin", "epca-03.bin", "qmdp.json"] {
        assert!(
            log.lines()
                .any(|l| l.contains("warning") && l.contains(damaged)),
            "no warning names {damaged}: {log}"
        );
    }
    assert_same(&clean, &killed, &timed);

    // Another seed into the same folder: the files of a fresh run with it.
    let reseeded = scratch("seed4");
    run(&reseeded, 4);
    run(&killed, 4);
    assert_same(&reseeded, &killed, &timed);
    for dir in [clean, again, killed, reseeded] {
        fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn an_output_folder_that_cannot_be_written_fails_before_any_stage() {
    // Under a regular file (root may write into a read-only folder, so a
    // chmod alone does not test this when the tests run as root).
    let dir = scratch("unwritable");
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("file"), b"x").unwrap();
    let mut targets = vec![dir.join("file/out")];
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("read-only");
        fs::create_dir_all(&ro).unwrap();
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
        // Only a real test when the permission holds (not as root).
        if fs::write(ro.join("probe"), b"x").is_err() {
            targets.push(ro);
        }
    }
    for out in targets {
        let start = Instant::now();
        let o = command(&out, 0).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{}: {err}", out.display());
        assert!(err.contains("cannot create"), "{}: {err}", out.display());
        assert!(start.elapsed() < Duration::from_secs(20));
        assert!(!out.join("beliefs.csv").exists());
    }
    let _ = fs::remove_dir_all(&dir);
}

/// Runs the tiny toy reproduction into `out` on a tmpfs of `bytes` (in a
/// private mount namespace), first filled with `filler` bytes; copies what
/// it left to `kept`; returns the exit status's success and stderr.
fn run_on_tmpfs(out: &Path, bytes: u64, filler: u64, kept: &Path) -> (bool, String) {
    fs::create_dir_all(out).unwrap();
    fs::create_dir_all(kept).unwrap();
    let script = r#"mount -t tmpfs -o size="$1" tmpfs "$2" || exit 97
if [ "$3" -gt 0 ]; then head -c "$3" /dev/zero > "$2/filler"; fi
out="$2"; kept="$4"; shift 4
"$@"; rc=$?
rm -f "$out/filler"; cp -a "$out/." "$kept/"; exit $rc"#;
    let o = Command::new("unshare")
        .args(["-m", "sh", "-c", script, "sh"])
        .arg(bytes.to_string())
        .arg(out)
        .arg(filler.to_string())
        .arg(kept)
        .arg(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "reproduce",
            "toy",
            "--quick",
            "--config",
            CONFIG,
            "--seed",
            "3",
        ])
        .arg("--out")
        .arg(out)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(Stdio::null())
        .output()
        .unwrap();
    assert_ne!(o.status.code(), Some(97), "mounting the tmpfs failed");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_full_disk_is_a_clear_error_and_loses_nothing_already_written() {
    // A tiny tmpfs needs a private mount namespace: root and unshare.
    let can = Command::new("unshare")
        .args(["-m", "sh", "-c", "mount -t tmpfs -o size=4k tmpfs /mnt"])
        .stderr(Stdio::null())
        .status();
    if !can.is_ok_and(|s| s.success()) {
        eprintln!("skipped: cannot mount a tmpfs in a mount namespace here (needs root)");
        return;
    }
    let clean = scratch("disk-clean");
    run(&clean, 3);
    let total: u64 = files(&clean).values().map(|b| b.len() as u64).sum();

    // Full from the start: the first file written (before any stage) fails.
    let (full, full_kept) = (scratch("disk-full"), scratch("disk-full-kept"));
    let start = Instant::now();
    let (ok, err) = run_on_tmpfs(&full, 64 << 10, 64 << 10, &full_kept);
    assert!(!ok, "a run on a full disk succeeded: {err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert!(
        err.contains("toy.pomdp"),
        "the error does not name the file: {err}"
    );
    assert!(start.elapsed() < Duration::from_secs(20));
    let left = files(&full_kept);
    assert!(left.is_empty(), "{:?}", left.keys());

    // Room for about half the run: it stops with the error mid-run.
    let (half, kept) = (scratch("disk-half"), scratch("disk-half-kept"));
    let (ok, err) = run_on_tmpfs(&half, (total / 2).next_multiple_of(4096), 0, &kept);
    assert!(!ok, "the run fitted in half its size: {err}");
    assert!(err.contains("No space left on device"), "{err}");
    let left = files(&kept);
    assert!(
        left.keys().any(|k| k.starts_with(".stages/")),
        "no stage finished before the disk was full: the test tests nothing"
    );
    let temporaries: Vec<&String> = left.keys().filter(|k| k.contains(".xtask-tmp-")).collect();
    assert!(temporaries.is_empty(), "{temporaries:?}");
    // Every stamped output is intact: the rerun warns about none of them.
    let log = run(&kept, 3);
    assert!(!log.contains("warning"), "{log}");
    let timed = differing(&clean, &kept);
    for k in &timed {
        assert!(
            k.starts_with(".stages/policy-") || k.starts_with("policy/") || k == "report.md",
            "{k} differs from the clean run"
        );
    }
    assert_same(&clean, &kept, &timed);
    for dir in [clean, full, full_kept, half, kept] {
        let _ = fs::remove_dir_all(dir);
    }
}
