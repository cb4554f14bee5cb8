#![no_main]
//! The CARMEN text reader on arbitrary bytes.
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use sweeper_log::carmen::{parse_carmen, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let _ = parse_carmen(data, Path::new("fuzz.clf"), &ReadOptions::default());
});
