//! The classic SLAM logs in ../shared read as their README describes them.

use std::path::PathBuf;
use sweeper_log::carmen::read_carmen;

fn shared(name: &str) -> Option<PathBuf> {
    sweeper_testkit::shared_data(&format!("slam/{name}"))
}

#[test]
fn intel910_has_910_scans_of_180_beams_and_81_83_m_is_no_hit() {
    let Some(p) = shared("intel910_odom.clf") else {
        return;
    };
    let rec = read_carmen(&p).unwrap();
    assert_eq!(rec.scan_count(), 910);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings.first());
    let s = rec.frames[0].scan.as_ref().unwrap();
    assert_eq!(s.ranges.len(), 180);
    // 81.83 marks "no return" (shared/README.md): such beams exist, and not
    // one of them counts as a hit, while the other beams of the same scans do.
    let (mut maxed, mut hits) = (0, 0);
    for f in rec.scans() {
        let scan = f.scan.as_ref().unwrap();
        for (i, &r) in scan.ranges.iter().enumerate() {
            if (r - 81.83).abs() < 0.01 {
                maxed += 1;
                assert!(!scan.is_hit(i), "81.83 m read as a hit at {} s", f.time_s);
            } else if r > 0.1 && r < 50.0 {
                hits += usize::from(scan.is_hit(i));
            }
        }
    }
    assert!(maxed > 1000, "{maxed} no-return beams");
    assert!(hits > 100_000, "{hits} hits");
}

#[test]
fn full_logs_match_the_readme_counts() {
    for (name, scans, beams, offset) in [
        ("intel.clf.gz", 13_631, 180, 0.0),
        ("fr079.clf.gz", 4_934, 360, 0.04),
        ("mit-csail.clf.gz", 1_988, 361, 0.0),
    ] {
        let Some(p) = shared(name) else { continue };
        let rec = read_carmen(&p).unwrap();
        assert_eq!(rec.scan_count(), scans, "{name}");
        let f = rec.scans().next().unwrap();
        assert_eq!(f.scan.as_ref().unwrap().ranges.len(), beams, "{name}");
        assert!((f.laser_offset.x - offset).abs() < 1e-12, "{name}");
        let times: Vec<f64> = rec.frames.iter().map(|f| f.time_s).collect();
        assert!(times.windows(2).all(|w| w[0] <= w[1]), "{name}: time order");
    }
}
