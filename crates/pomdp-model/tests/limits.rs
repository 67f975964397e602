//! Bounded resources: files that declare or expand to huge sizes are refused
//! with a message saying what they would need, before the memory is
//! allocated (measured by a counting allocator: the peak of live bytes
//! during the call), and large name lists parse in linear time.
//!
//! The cases are the failures listed in issue 16 and those found by the
//! fuzz targets (`fuzz/`, see docs/reliability.md).

// The counting allocator below needs `unsafe impl GlobalAlloc`; it only
// forwards to the system allocator.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use pomdp_model::{ModelError, ReadLimits, format, saved};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged to the system allocator.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Serialises the measuring tests (the counters are process-wide).
static MEASURE: Mutex<()> = Mutex::new(());

/// Runs `f` and returns its result with the peak of live bytes it added.
fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let _guard = MEASURE.lock().unwrap_or_else(|e| e.into_inner());
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

/// 64 MiB: far below what any refused file below would have taken.
const SMALL: usize = 64 << 20;

const TIGER: &str = include_str!("../../../fixtures/tiger.pomdp");

/// Parses `text`; expects a parse error and returns its message, checking
/// that the parse stayed under [`SMALL`] bytes.
fn refused(text: &str) -> (usize, String) {
    let (result, peak) = peak_during(|| format::read_pomdp(text.as_bytes(), "huge.pomdp"));
    assert!(peak < SMALL, "peak {peak} bytes for {text:?}");
    match result {
        Err(ModelError::Parse {
            file,
            line,
            message,
            ..
        }) => {
            assert_eq!(file, "huge.pomdp");
            (line, message)
        }
        Err(other) => panic!("expected a parse error, got {other}"),
        Ok(_) => panic!("expected an error, the file parsed"),
    }
}

fn assert_says_memory(message: &str) {
    assert!(
        message.contains("would need about") && message.contains("limit of 4.0 GiB"),
        "{message}"
    );
}

#[test]
fn a_200_byte_file_declaring_1e8_states_is_refused_before_allocating() {
    let text = "# 10^8 states in a 200-byte file\n\
                discount: 0.95\nvalues: reward\nstates: 100000000\nactions: 2\nobservations: 2\n\
                T: * identity\nO: * uniform\nR: * : * : * : * 1\n";
    assert!(text.len() <= 200, "{} bytes", text.len());
    let (line, message) = refused(text);
    assert_eq!(
        line, 7,
        "reported at the first statement after the preamble"
    );
    assert!(
        message.contains("100000000 states x 2 actions x 2 observations"),
        "{message}"
    );
    assert_says_memory(&message);
    // The same file gzip-compressed takes the same path.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    std::io::Write::write_all(&mut gz, text.as_bytes()).unwrap();
    let gz = gz.finish().unwrap();
    let (result, peak) = peak_during(|| format::read_pomdp(&gz[..], "huge.pomdp.gz"));
    assert!(peak < SMALL, "peak {peak}");
    assert!(
        matches!(result, Err(ModelError::Parse { line: 7, .. })),
        "{result:?}"
    );
}

#[test]
fn a_150_byte_states_line_is_refused_even_without_statements() {
    let (_, message) =
        refused("discount: 0.9\nvalues: reward\nstates: 100000000\nactions: 1\nobservations: 1\n");
    assert_says_memory(&message);
}

#[test]
fn t_star_uniform_on_1e5_states_is_refused_at_its_line() {
    // Issue 16: 97 bytes that needed about 120 GB.
    let text = "discount: 0.9\nvalues: reward\nstates: 100000\nactions: 1\nobservations: 1\nT: * uniform\n";
    let (line, message) = refused(text);
    assert_eq!(line, 6);
    assert!(message.contains("10000000000 transition"), "{message}");
    assert!(message.contains("111.8 GiB"), "{message}");
    assert_says_memory(&message);
}

#[test]
fn o_star_uniform_on_4e9_observations_is_refused() {
    let text = "discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 4000000000\nT: * identity\n";
    let (_, message) = refused(text);
    assert!(message.contains("4000000000 observations"), "{message}");
}

#[test]
fn an_r_matrix_of_1e10_values_is_refused_before_reading_it() {
    // Issue 16: `R: a : s` with 100k states x 100k observations allocated 80 GB.
    let text = "discount: 0.9\nvalues: reward\nstates: 100000\nactions: 1\nobservations: 100000\n\
                R: 0 : 0\n1 2 3\n";
    let (line, message) = refused(text);
    assert_eq!(line, 7, "reported at the first value");
    assert!(message.contains("10000000000 reward values"), "{message}");
    assert_says_memory(&message);
}

#[test]
fn repeated_wildcard_entries_are_counted() {
    // Each statement adds one entry to each of 10^6 rows: the entries held
    // while reading grow with the statements, and are refused in time.
    let mut text = String::from(
        "discount: 0.9\nvalues: reward\nstates: 100000\nactions: 1\nobservations: 1\n",
    );
    for s in 0..300 {
        text.push_str(&format!("T: * : * : {s} 0\nT: * : * : {s} 0.5\n"));
    }
    let limits = ReadLimits::with_max_bytes(64 << 20);
    let (result, peak) =
        peak_during(|| format::read_pomdp_with(text.as_bytes(), "entries.pomdp", &limits));
    // The cap, plus what the last statement added before it was checked
    // (one entry vector per row).
    assert!(peak < 96 << 20, "peak {peak}");
    match result {
        Err(ModelError::Parse { line, message, .. }) => {
            assert!(line < 300, "refused at line {line}");
            assert!(message.contains("limit of 64.0 MiB"), "{message}")
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn a_million_actions_on_tiger_grid_are_refused_at_the_declaration() {
    // Issue 16: `actions: 1000000` on tiger-grid (36 states, 17
    // observations) passed 14 GB.
    let text = "discount: 0.95\nvalues: reward\nstates: 36\nactions: 1000000\nobservations: 17\n";
    let (_, message) = refused(text);
    assert!(
        message.contains("36 states x 1000000 actions x 17 observations"),
        "{message}"
    );
    let grid = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/pomdp/tiger-grid.POMDP");
    match std::fs::read_to_string(&grid) {
        Ok(text) => {
            let line = text
                .lines()
                .find(|l| l.starts_with("actions:"))
                .expect("tiger-grid declares its actions");
            let (_, message) = refused(&text.replacen(line, "actions: 1000000", 1));
            assert_says_memory(&message);
        }
        Err(e) => eprintln!("tiger-grid part skipped: {} ({e})", grid.display()),
    }
}

#[test]
fn the_caller_can_lower_or_raise_the_cap() {
    let text = "discount: 0.9\nvalues: reward\nstates: 1000\nactions: 1\nobservations: 1\nT: * uniform\nO: * uniform\n";
    // 10^6 non-zeros (about 12 MB): accepted by default, refused under 1 MiB.
    let model = format::read_pomdp_str(text).unwrap();
    assert_eq!(model.transition_nnz(0), 1_000_000);
    let tight = ReadLimits::with_max_bytes(1 << 20);
    match format::read_pomdp_with(text.as_bytes(), "t.pomdp", &tight) {
        Err(ModelError::Parse {
            line: 6, message, ..
        }) => {
            assert!(message.contains("limit of 1.0 MiB"), "{message}")
        }
        other => panic!("expected a parse error at line 6, got {other:?}"),
    }
    // A raised cap lets a declaration refused by a 1 MiB cap through to the
    // next check (here the rows, which no statement sets).
    let huge = "discount: 0.9\nvalues: reward\nstates: 300000\nactions: 1\nobservations: 1\n";
    assert!(format::read_pomdp_with(huge.as_bytes(), "h.pomdp", &tight).is_err());
    let raised = ReadLimits::with_max_bytes(u64::MAX);
    match format::read_pomdp_with(huge.as_bytes(), "h.pomdp", &raised) {
        Err(ModelError::Parse { message, .. }) => {
            assert!(
                message.contains("no T: statement sets this row"),
                "{message}"
            )
        }
        other => panic!("expected a row-sum error, got {other:?}"),
    }
}

#[test]
fn overlong_tokens_are_refused() {
    let text = format!(
        "discount: 0.9\nvalues: reward\nstates: {}\n",
        "s".repeat(1 << 17)
    );
    let (line, message) = refused(&text);
    assert_eq!(line, 3);
    assert!(message.contains("longer than 65536 bytes"), "{message}");
}

#[test]
fn eighty_thousand_named_states_parse_and_resolve() {
    // Issue 16: 80,000 names (549 KB) took 24 s with a quadratic lookup.
    // Declaring and resolving n names is now one hash insert and one lookup
    // each; this checks the result at that size (the speed is shown by the
    // `parse` bench, `named_states_80k`).
    let n = 80_000;
    let mut text = String::from("discount: 0.9\nvalues: reward\nstates:");
    for i in 0..n {
        text.push_str(&format!(" state-{i}"));
    }
    text.push_str("\nactions: a\nobservations: z\nT: a identity\nO: a uniform\n");
    text.push_str(&format!("R: a : state-{} : * : * 7\n", n - 1));
    let model = format::read_pomdp_str(&text).unwrap();
    assert_eq!(model.n_states(), n);
    let names = model.states().names().unwrap();
    assert_eq!(names[12_345], "state-12345");
    assert_eq!(model.reward(n - 1, 0), 7.0);
    assert_eq!(model.reward(n - 2, 0), 0.0);
    // A name declared twice is still found, at its second occurrence.
    let twice = text.replacen(" state-79999", " state-5", 1);
    match format::read_pomdp_str(&twice) {
        Err(ModelError::Parse { message, .. }) => {
            assert!(message.contains("'state-5' is declared twice"), "{message}")
        }
        other => panic!("expected a duplicate-name error, got {other:?}"),
    }
}

fn tiger_saved() -> Vec<u8> {
    saved::to_bytes(&format::read_pomdp_str(TIGER).unwrap())
}

#[test]
fn byte_23_of_a_saved_tiger_set_to_0xfd_is_a_clear_error() {
    // Issue 16: this aborted `check` and `solve` on a 7.4e18-byte allocation.
    let mut bytes = tiger_saved();
    bytes[23] = 0xFD;
    let (result, peak) = peak_during(|| saved::from_bytes(&bytes, "tiger.bcpomdp"));
    assert!(peak < SMALL, "peak {peak}");
    match result {
        Err(ModelError::ExceedsReadLimits { file, message }) => {
            assert_eq!(file, "tiger.bcpomdp");
            assert!(
                message.contains("a length inside it is damaged"),
                "{message}"
            );
        }
        other => panic!("expected a too-large error, got {other:?}"),
    }
}

#[test]
fn every_single_byte_of_a_saved_tiger_set_to_any_length_prefix_is_bounded() {
    // The damage of the issue, at every offset and with every varint prefix
    // (0xFB..=0xFE announce 2-, 4-, 8- and 16-byte integers).
    let bytes = tiger_saved();
    let (_, peak) = peak_during(|| {
        for at in 20..bytes.len() {
            for prefix in [0xFB, 0xFC, 0xFD, 0xFE, 0xFF] {
                let mut damaged = bytes.clone();
                damaged[at] = prefix;
                if let Ok(model) = saved::from_bytes(&damaged, "t.bcpomdp") {
                    // A damaged number that still makes a valid model.
                    assert_eq!(model.n_states(), 2);
                }
            }
        }
    });
    assert!(peak < SMALL, "peak {peak}");
}

#[test]
fn a_saved_model_longer_than_the_cap_is_refused_unread() {
    let path = std::env::temp_dir().join(format!("limits-{}.bcpomdp", std::process::id()));
    std::fs::write(&path, tiger_saved()).unwrap();
    let tight = ReadLimits::with_max_bytes(64);
    let result = saved::load_with(&path, &tight);
    std::fs::remove_file(&path).unwrap();
    match result {
        Err(ModelError::ExceedsReadLimits { message, .. }) => {
            assert!(
                message.contains("longer than the reader's limit of 64 B"),
                "{message}"
            )
        }
        other => panic!("expected a too-large error, got {other:?}"),
    }
}

#[test]
fn a_reward_reduction_of_1e9_terms_is_refused_not_run() {
    // 120 bytes that took 20 s: 1000 states x 1000 observations, T and O
    // uniform, and a reward that depends on the observation, so R(s,a)
    // sums 1000 x 1000 terms for each of 1000 states.
    let text = "discount: 0.9\nvalues: reward\nstates: 1000\nactions: 1\nobservations: 1000\n\
                T: * uniform\nO: * uniform\nR: * : * : * : 0 1\n";
    match format::read_pomdp(text.as_bytes(), "slow.pomdp") {
        Err(ModelError::Parse { line, message, .. }) => {
            assert_eq!(line, 9, "reported at the end of the file");
            assert!(message.contains("would take 1000000000 terms"), "{message}");
            assert!(message.contains("limit of 250000000"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    // The same reduction at 10 x 10 x 10 runs, and is exact.
    let small = text.replace("1000", "10");
    let model = format::read_pomdp_str(&small).unwrap();
    assert!((model.reward(3, 0) - 0.1).abs() < 1e-12);
    // A raised cap lets it run (here at 100 states: 10^6 terms).
    let medium = text.replace("1000", "100");
    let low = ReadLimits::default().reward_terms(999_999);
    assert!(format::read_pomdp_with(medium.as_bytes(), "m.pomdp", &low).is_err());
    let enough = ReadLimits::default().reward_terms(1_000_000);
    assert!(format::read_pomdp_with(medium.as_bytes(), "m.pomdp", &enough).is_ok());
}

/// Fuzz regression (`pomdp_text`, 22 Dec 2026): a 433-byte file whose
/// wildcards (`T: open-left : *uniform` on 96 states) read under a 1 MiB
/// cap writes back as one entry per line; that text reads back to the same
/// model (under the default cap: its size estimate is above 1 MiB).
#[test]
fn a_wildcard_model_under_a_small_cap_writes_back_and_reads_back_identical() {
    let data = include_bytes!("data/fuzz-rewritten-over-cap.pomdp");
    let small = ReadLimits::with_max_bytes(1 << 20).reward_terms(1_000_000);
    let model =
        format::read_pomdp_with(&data[..], "fuzz.pomdp", &small).expect("reads under 1 MiB");
    let text = format::to_pomdp_string(&model).expect("writes");
    let back = format::read_pomdp_with(text.as_bytes(), "written.pomdp", &ReadLimits::default())
        .expect("reads back");
    assert_eq!(back, model);
}
