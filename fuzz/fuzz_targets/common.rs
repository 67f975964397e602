//! What every `.pomdp` target checks: reading never panics, hangs or passes
//! the memory cap, and a model that reads writes back (as text and as a
//! saved model) to an identical model.

use pomdp_model::{ReadLimits, format, saved};

/// The caps the targets read with: 1 MiB per model (Hallway's 60 states
/// fit, tiger-grid's too) and 10⁶ reward terms. A file that declares more
/// is refused by the same checks that refuse `states: 100000000` under the
/// default 4 GiB, so those checks are fuzzed too; and no execution builds,
/// writes back and rereads a model of many MiB, which with inputs of at
/// most 8 KiB (`cargo xtask fuzz` passes `-max_len`) only wildcards can
/// make and which would cost tens of milliseconds without reaching any
/// code a small model does not.
pub fn limits() -> ReadLimits {
    ReadLimits::with_max_bytes(1 << 20).reward_terms(1_000_000)
}

/// Reads `data` as a `.pomdp` file (plain or gzip) and checks the round trips.
pub fn check_pomdp(data: &[u8]) {
    let Ok(model) = format::read_pomdp_with(data, "fuzz.pomdp", &limits()) else {
        return;
    };
    let bytes = saved::to_bytes(&model);
    let back = saved::from_bytes_with(&bytes, "fuzz.bcpomdp", &limits())
        .expect("a saved model of a valid model loads");
    assert_eq!(back, model, "saved-model round trip");
    // Writing fails only for names the grammar cannot express.
    if let Ok(text) = format::to_pomdp_string(&model) {
        // Read back under the default cap: the written form spells out
        // every entry a wildcard stood for, so the reader's size estimate
        // of it can pass the 1 MiB cap that the compact input stayed under
        // (fuzz regression of 22 Dec; test in pomdp-model/tests/roundtrip.rs).
        let back = format::read_pomdp_with(text.as_bytes(), "written.pomdp", &ReadLimits::default())
            .expect("written text reads back");
        assert_eq!(back, model, "text round trip");
    }
}
