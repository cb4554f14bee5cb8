//! Fuzz-style property tests: random bytes and random mutations of real map
//! files fed to every reader must give a map or an error — never a panic.

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use sweeper_map::io::raster::decode_raster;
use sweeper_map::io::yaml::parse_metadata;
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::movingai::parse_movingai;

fn data() -> Option<PathBuf> {
    sweeper_testkit::shared_data("")
}

/// Real files small enough to mutate many times.
fn seeds() -> Vec<(String, Vec<u8>)> {
    let Some(d) = data() else { return Vec::new() };
    [
        "maps/ros/turtlebot3_world/map.pgm",
        "maps/ros/turtlebot3_world/map.yaml",
        "maps/ros/nav2_depot/depot.yaml",
        "maps/ipa/Freiburg52_scan.png",
        "maps/ipa/office_a.png",
        "movingai/maps/8room_000.map",
    ]
    .iter()
    .map(|rel| (rel.to_string(), std::fs::read(d.join(rel)).unwrap()))
    .collect()
}

/// Applies `edits` (position, kind, byte) to a copy of `bytes`.
fn mutate(bytes: &[u8], edits: &[(usize, u8, u8)]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for &(pos, kind, byte) in edits {
        if b.is_empty() {
            b.push(byte);
            continue;
        }
        // Most edits land in the first 256 bytes: headers are where readers branch.
        let p = if kind & 1 == 0 {
            pos % b.len().min(256)
        } else {
            pos % b.len()
        };
        match kind % 5 {
            0 | 1 => b[p] = byte,
            2 => b.insert(p, byte),
            3 => {
                b.remove(p);
            }
            _ => b.truncate(p),
        }
    }
    b
}

/// Every reader on the same bytes; none may panic.
fn all_readers(bytes: &[u8], dir: &Path) {
    let name = Path::new("fuzz");
    let _ = decode_raster(bytes, name);
    let text = String::from_utf8_lossy(bytes);
    let _ = parse_metadata(&text, &dir.join("fuzz.yaml"));
    let _ = parse_movingai(&text, "fuzz.map");
    for ext in ["yaml", "png", "pgm", "map"] {
        let p = dir.join(format!("fuzz.{ext}"));
        std::fs::write(&p, bytes).unwrap();
        let _ = load_map(&p, &LoadOptions::default());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let dir = tempfile::tempdir().unwrap();
        all_readers(&bytes, dir.path());
    }

    #[test]
    fn random_headers_never_panic(
        magic in prop_oneof![Just("P5"), Just("P2"), Just("P6"), Just("P3")],
        w in 0u64..100_000, h in 0u64..100_000, max in 0u64..70_000,
        body in proptest::collection::vec(any::<u8>(), 0..256),
    ) {
        let mut bytes = format!("{magic}\n{w} {h}\n{max}\n").into_bytes();
        bytes.extend(body);
        let _ = decode_raster(&bytes, Path::new("fuzz.pgm"));
    }

    #[test]
    fn mutated_real_files_never_panic(
        which in 0usize..6,
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..6),
    ) {
        let seeds = seeds();
        if let Some((_, bytes)) = seeds.get(which) {
            let dir = tempfile::tempdir().unwrap();
            // The YAML readers need an image next to them: give them the real one.
            if let Some(d) = data() {
                let img = std::fs::read(d.join("maps/ros/turtlebot3_world/map.pgm")).unwrap();
                std::fs::write(dir.path().join("map.pgm"), &img).unwrap();
                std::fs::write(dir.path().join("depot.pgm"), &img).unwrap();
            }
            all_readers(&mutate(bytes, &edits), dir.path());
        }
    }

    #[test]
    fn mutated_yaml_values_never_panic(
        key in prop_oneof![Just("resolution"), Just("origin"), Just("negate"),
            Just("occupied_thresh"), Just("free_thresh"), Just("mode"), Just("image")],
        value in "[ -~]{0,24}",
    ) {
        let Some(d) = data() else { return Ok(()) };
        let dir = tempfile::tempdir().unwrap();
        let img = std::fs::read(d.join("maps/ros/turtlebot3_world/map.pgm")).unwrap();
        std::fs::write(dir.path().join("map.pgm"), &img).unwrap();
        let text = std::fs::read_to_string(d.join("maps/ros/turtlebot3_world/map.yaml")).unwrap();
        let changed: String = text
            .lines()
            .map(|l| if l.starts_with(key) { format!("{key}: {value}") } else { l.to_string() })
            .collect::<Vec<_>>()
            .join("\n");
        let p = dir.path().join("map.yaml");
        std::fs::write(&p, changed).unwrap();
        if let Err(e) = load_map(&p, &LoadOptions::default()) {
            let msg = e.to_string();
            prop_assert!(!msg.contains('\n'), "one line: {msg}");
            prop_assert!(msg.contains("map.yaml") || msg.contains("map.pgm") || msg.contains(&value), "names the file: {msg}");
        }
    }
}
