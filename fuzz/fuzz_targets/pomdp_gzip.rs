//! The `.pomdp` reader on gzip streams (seeds: the text seeds compressed at
//! run time): damaged headers, blocks and checksums, and whatever text a
//! damaged stream inflates to.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::check_pomdp(data));
