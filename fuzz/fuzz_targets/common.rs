//! What every `.pomdp` target checks: reading never panics, hangs or passes
//! the memory cap, and a model that reads writes back (as text and as a
//! saved model) to an identical model.

use pomdp_model::{ReadLimits, format, saved};

/// The caps the targets read with: 256 MiB, well under libFuzzer's 2 GiB
/// RSS limit, so a file that would need more is refused, not an OOM; and
/// 10⁷ reward terms (a fraction of a second), under the 10 s timeout.
pub fn limits() -> ReadLimits {
    ReadLimits::with_max_bytes(256 << 20).reward_terms(10_000_000)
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
        let back = format::read_pomdp_with(text.as_bytes(), "written.pomdp", &limits())
            .expect("written text reads back");
        assert_eq!(back, model, "text round trip");
    }
}
