//! The saved-model (`.bcpomdp`) reader on arbitrary bytes (seeds: the text
//! seeds converted at run time). A model that loads saves back to bytes that
//! load to the same model.
#![no_main]

use pomdp_model::{ReadLimits, saved};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    // The cap of the `.pomdp` targets (`common.rs`): 1 MiB per model.
    let limits = ReadLimits::with_max_bytes(1 << 20);
    if let Ok(model) = saved::from_bytes_with(data, "fuzz.bcpomdp", &limits) {
        let back = saved::from_bytes_with(&saved::to_bytes(&model), "again.bcpomdp", &limits)
            .expect("a loaded model saves and loads again");
        assert_eq!(back, model);
    }
});
