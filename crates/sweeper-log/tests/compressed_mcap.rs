//! MCAP recordings with compressed chunks, written by third-party code: the
//! Python `rosbags` package records the first Intel scans as a rosbag2
//! folder, and the Python `mcap` package rewrites it with zstd and with lz4
//! chunks (as rosbag2's MCAP plugin and `mcap convert` do). sweeper reads
//! each exactly as the uncompressed file, and a damaged compressed chunk is
//! an error, not a panic. Uses ../shared/data/slam/intel910_odom.clf (the
//! damaged-chunk case a log made in code).

use std::path::{Path, PathBuf};
use std::process::Command;
use sweeper_log::{read_log, ReadConfig};

fn support(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/support")
        .join(name)
}

mod common;

fn have_python_tools() -> bool {
    common::have_python("rosbags, mcap", "rosbags==0.11.9 mcap==1.6.0")
}

/// The rosbag2 recording of the first `n` Intel scans, and its MCAP file.
fn rosbags_recording(dir: &Path, n: usize) -> Option<(PathBuf, PathBuf)> {
    let clf = sweeper_testkit::shared_data("slam/intel910_odom.clf")?;
    Some(rosbags_recording_of(&clf, dir, n))
}

/// The rosbag2 recording of the first `n` scans of the CARMEN log `clf`,
/// and its MCAP file.
fn rosbags_recording_of(clf: &Path, dir: &Path, n: usize) -> (PathBuf, PathBuf) {
    let bag = dir.join("unused.bag");
    let r2 = dir.join("r2");
    let st = Command::new("python3")
        .arg(support("rosbags_from_clf.py"))
        .args([clf.as_os_str(), bag.as_os_str(), r2.as_os_str()])
        .arg(n.to_string())
        .status()
        .unwrap();
    assert!(st.success(), "rosbags could not write the recording");
    let mcap = std::fs::read_dir(&r2)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "mcap"))
        .unwrap();
    (r2, mcap)
}

/// `src` rewritten by the `mcap` package with `kind` chunks; returns the
/// compression of every chunk in the output.
fn recompress(src: &Path, dst: &Path, kind: &str) -> Vec<String> {
    let out = Command::new("python3")
        .arg(support("recompress_mcap.py"))
        .args([src.as_os_str(), dst.as_os_str()])
        .args([kind, "16384"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "mcap could not rewrite the file: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn zstd_and_lz4_chunks_read_exactly_like_uncompressed_ones() {
    if !have_python_tools() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let Some((_, plain)) = rosbags_recording(dir.path(), 150) else {
        return;
    };
    let cfg = ReadConfig::default();
    let (want, ws) = read_log(&plain, &cfg).unwrap();
    assert_eq!((ws.scans, ws.odometry), (150, 150), "{ws}");
    for kind in ["zstd", "lz4"] {
        let p = dir.path().join(format!("{kind}.mcap"));
        let chunks = recompress(&plain, &p, kind);
        assert!(chunks.len() > 3, "{kind}: {chunks:?}");
        assert!(chunks.iter().all(|c| c == kind), "{kind}: {chunks:?}");
        let (got, s) = read_log(&p, &cfg).unwrap();
        assert_eq!(s.messages, ws.messages, "{kind}: {s}");
        assert_eq!(got.frames.len(), want.frames.len());
        for (a, b) in got.frames.iter().zip(&want.frames) {
            assert_eq!(a.time_s, b.time_s);
            assert_eq!(a.odom, b.odom);
            assert_eq!(a.laser_offset, b.laser_offset);
            assert_eq!(a.scan, b.scan);
        }
    }
}

#[test]
fn a_damaged_compressed_chunk_is_a_one_line_error() {
    if !have_python_tools() {
        return;
    }
    // A log made here: error handling needs no ../shared data.
    let dir = tempfile::tempdir().unwrap();
    let clf = dir.path().join("square_room.clf");
    std::fs::write(&clf, sweeper_testkit::carmen::square_room_clf(60)).unwrap();
    let (_, plain) = rosbags_recording_of(&clf, dir.path(), 60);
    for kind in ["zstd", "lz4"] {
        let p = dir.path().join(format!("{kind}.mcap"));
        recompress(&plain, &p, kind);
        let mut bytes = std::fs::read(&p).unwrap();
        // A chunk header ends with its compression string and the
        // compressed size; the compressed records follow.
        let mut tag = (kind.len() as u32).to_le_bytes().to_vec();
        tag.extend_from_slice(kind.as_bytes());
        let at = bytes
            .windows(tag.len())
            .position(|w| w == tag.as_slice())
            .expect("a compressed chunk")
            + tag.len()
            + 8;
        bytes[at + 40] ^= 0x5a;
        let bad = dir.path().join(format!("bad_{kind}.mcap"));
        std::fs::write(&bad, &bytes).unwrap();
        let e = read_log(&bad, &ReadConfig::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad_") && e.contains("chunk"), "{kind}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}
