//! The `.pomdp` text reader on arbitrary bytes (seeds: the shared benchmark
//! files and `fixtures/tiger.pomdp`; dictionary: `dict/pomdp.dict`).
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::check_pomdp(data));
