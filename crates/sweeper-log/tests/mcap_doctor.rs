//! sweeper's MCAP files pass a structural check written from the MCAP
//! specification alone (`tests/support/doctor_mcap.py`, in the spirit of
//! the official `mcap doctor`, which is not installable here): magic,
//! record framing, chunk and data/summary CRCs, message and chunk indexes,
//! statistics, summary offsets, and the `ros2` profile's schemas. The
//! check's own power is tested too: a flipped bit or a cut file fails it.
//! Needs only `python3` (SKIP outside CI without it); the recording is made
//! here, so no ../shared data is needed. `sweeper slam --mcap` and
//! `demo.mcap` go through the same check in the `sweeper` crate's tests.

use std::path::Path;
use sweeper_log::carmen::read_carmen;
use sweeper_log::write::RosWriter;

mod common;

/// A sweeper-written MCAP of the testkit's square-room log (scans,
/// odometry, tf, the laser mounting, a map and a path).
fn sweeper_mcap(dir: &Path) -> std::path::PathBuf {
    let clf = dir.join("room.clf");
    std::fs::write(&clf, sweeper_testkit::carmen::square_room_clf(40)).unwrap();
    let rec = read_carmen(&clf).unwrap();
    let out = dir.join("room.mcap");
    let mut w = RosWriter::create(&out).unwrap();
    w.recording(&rec).unwrap();
    w.finish().unwrap();
    out
}

#[test]
fn sweepers_mcap_passes_the_specification_doctor() {
    if !common::have_python("struct, zlib", "(python3's standard library)") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mcap = sweeper_mcap(dir.path());
    let said = common::doctor_mcap(&mcap).unwrap_or_else(|e| panic!("doctor: {e}"));
    // 40 scans: /scan, /odom and /tf each 40 times, /tf_static once.
    assert!(said.starts_with("ok: 121 messages on 4 channels"), "{said}");
}

#[test]
fn the_doctor_rejects_a_flipped_bit_and_a_cut_file() {
    if !common::have_python("struct, zlib", "(python3's standard library)") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(sweeper_mcap(dir.path())).unwrap();
    let bad = dir.path().join("bad.mcap");
    // A bit in the middle (inside a chunk: its CRC), one near the end (the
    // summary: its CRC), and the file cut short.
    for (what, bytes) in [
        ("middle bit", flip(&good, good.len() / 2)),
        ("summary bit", flip(&good, good.len() - 40)),
        ("cut", good[..good.len() - 100].to_vec()),
    ] {
        std::fs::write(&bad, bytes).unwrap();
        let r = common::doctor_mcap(&bad);
        assert!(
            r.is_err(),
            "{what}: the doctor passed a damaged file: {r:?}"
        );
    }
}

fn flip(b: &[u8], i: usize) -> Vec<u8> {
    let mut v = b.to_vec();
    v[i] ^= 0x10;
    v
}
