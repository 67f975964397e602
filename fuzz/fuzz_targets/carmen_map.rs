//! The map readers of `scenarios::maps` on arbitrary bytes: the CARMEN
//! `.map` reader (plain or gzip) and the project's text maps; seeds: the
//! shared CARMEN maps resampled to 1 m cells, plain and gzip-compressed,
//! and a small text map, made at run time; dictionary `dict/carmen.dict`.
//! A map that reads has as many cells as width × height, each an occupancy
//! in [0, 1] or unknown, and a text map that reads writes back to the same
//! map.
#![no_main]

use scenarios::maps::{OccupancyMap, parse_carmen_with, parse_text_map, to_text_map};

/// The cap on a gzip stream's inflated size: 1 MiB (the readers' default is
/// 1 GiB). With inputs of at most 8 KiB a gzip stream can inflate to a few
/// MiB, so the cap's refusal is reached, and no execution parses more than
/// a 1 MiB map.
const MAX_INFLATED: u64 = 1 << 20;

fn check(map: &OccupancyMap) {
    assert_eq!(map.cells().len(), map.width() * map.height());
    assert!(map.resolution().is_finite() && map.resolution() > 0.0);
    assert!(map.cells().iter().all(|v| v.is_finite()), "a non-finite cell");
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(map) = parse_carmen_with(data, MAX_INFLATED) {
        check(&map);
    }
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(map) = parse_text_map(text)
    {
        check(&map);
        let back = parse_text_map(&to_text_map(&map)).expect("a written text map reads back");
        assert_eq!(back.cells(), map.cells(), "text map round trip");
    }
});
