//! Every input the fuzz targets (`fuzz/`) found to crash, hang or exhaust
//! memory, kept as a regression test: the reader it crashed must now return
//! a clear error. Files in `tests/fuzz_regressions/` are named after their
//! target (`mcap-…`, `bag-…`, `carmen-…`, `cdr-…`).

use std::path::Path;
use sweeper_log::read::{read_bag_bytes, read_mcap_bytes};
use sweeper_log::ReadConfig;

#[test]
fn inputs_the_fuzzers_found_are_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        let bytes = std::fs::read(&p).unwrap();
        let cfg = ReadConfig::default();
        let err = if name.starts_with("mcap-") {
            read_mcap_bytes(&bytes, &cfg).err()
        } else if name.starts_with("bag-") {
            read_bag_bytes(&bytes, &cfg).err()
        } else {
            panic!("{name}: name it after its fuzz target");
        };
        let err = err.unwrap_or_else(|| panic!("{name} reads without an error"));
        assert_eq!(err.to_string().lines().count(), 1, "{name}: {err}");
        n += 1;
    }
    assert!(n >= 1, "no regression inputs in {}", dir.display());
}

/// The first one: a chunk whose compression string claims 2.6 GB, which the
/// `mcap` crate's parser would reserve before reading.
#[test]
fn a_chunk_string_longer_than_its_record_is_refused_before_allocating() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions/mcap-oom-chunk-compression-length");
    let bytes = std::fs::read(p).unwrap();
    let e = read_mcap_bytes(&bytes, &ReadConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("string longer than the record"), "{e}");
}
