//! Whole-map coverage on the ipa_coverage_planning test maps (Bormann et al.
//! ICRA 2018) at ipa's evaluation settings (robot and tool radius 0.3 m):
//! on all 20 plans, coverage 1.000 of the coverable floor as BENCHMARKS.md
//! claims (≥ 0.998; issue 15, item 6: the map as given, no smoothing) and
//! the planner's coverage and coverable-cell count equal to the oracle's,
//! every segment collision-free, paths no longer than ipa's boustrophedon
//! explorer's where ../shared/README.md lists them, and the rows of
//! BENCHMARKS.md's coverage table (cells, length, turns, repeat) kept —
//! coverage and collisions checked by the testkit's brute-force oracles,
//! independently of the planner's own metrics.

mod common;

use common::{check_plan, Claim};
use std::path::{Path, PathBuf};
use sweeper_cover::CoverConfig;
use sweeper_map::io::{load_map, LoadOptions};

/// Oracle coverage every one of the 20 plans must reach: BENCHMARKS.md
/// claims 1.000 (issue 18's margin: claimed − 0.002).
const MIN_COVERAGE: f64 = 0.998;

const MAPS: [&str; 10] = [
    "lab_ipa",
    "lab_a_scan",
    "lab_b_scan",
    "lab_c_scan",
    "Freiburg52_scan",
    "Freiburg79_scan",
    "office_a",
    "office_b",
    "office_c",
    "office_d",
];

/// ipa_coverage_planning's boustrophedon path lengths (m) measured at its
/// default parameters (../shared/README.md).
const PEER_LENGTH_M: [(&str, f64); 3] = [
    ("lab_ipa", 976.0),
    ("lab_c_scan", 1033.0),
    ("Freiburg52_scan", 1042.0),
];

/// BENCHMARKS.md's coverage table, the ipa rows (robot and tool radius
/// 0.3 m); each plan must keep them within [`Claim::broken_by`]'s margins.
const CLAIMS: [Claim; 4] = [
    Claim {
        map: "lab_ipa",
        cells: 10,
        coverage: 1.000,
        repeat: 0.395,
        length_m: 766.7,
        turns: 2357,
    },
    Claim {
        map: "lab_c_scan",
        cells: 20,
        coverage: 1.000,
        repeat: 0.468,
        length_m: 967.4,
        turns: 2101,
    },
    Claim {
        map: "Freiburg52_scan",
        cells: 9,
        coverage: 1.000,
        repeat: 0.298,
        length_m: 777.8,
        turns: 1015,
    },
    Claim {
        map: "lab_ipa_furnitures",
        cells: 16,
        coverage: 1.000,
        repeat: 0.513,
        length_m: 716.5,
        turns: 4271,
    },
];

fn ipa_dir() -> Option<PathBuf> {
    sweeper_testkit::shared_data("maps/ipa")
}

/// Plans on one map and returns what is wrong with the plan (empty: all
/// checks pass).
fn check_map(dir: &Path, name: &str) -> Vec<String> {
    let path = dir.join(format!("{name}.png"));
    let grid = load_map(&path, &LoadOptions::default()).unwrap();
    let (m, oracle, mut bad) = check_plan(name, &grid, &CoverConfig::default(), MIN_COVERAGE);
    if let Some(&(_, peer)) = PEER_LENGTH_M.iter().find(|(n, _)| *n == name) {
        if m.path_length_m > peer {
            bad.push(format!(
                "{name}: {:.1} m, ipa_coverage_planning {peer} m",
                m.path_length_m
            ));
        }
    }
    if let Some(c) = CLAIMS.iter().find(|c| c.map == name) {
        bad.extend(c.broken_by(&m, oracle));
    }
    bad
}

#[test]
fn ipa_floor_plans_are_covered_without_collisions() {
    let Some(dir) = ipa_dir() else { return };
    let bad: Vec<String> = MAPS.iter().flat_map(|name| check_map(&dir, name)).collect();
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn ipa_furnished_maps_are_covered_without_collisions() {
    let Some(dir) = ipa_dir() else { return };
    let bad: Vec<String> = MAPS
        .iter()
        .flat_map(|name| check_map(&dir, &format!("{name}_furnitures")))
        .collect();
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// A claim or peer row is checked only where its map name matches a plan
/// the tests above make: a misspelt or renamed map would skip its row
/// silently, so every row must name one of them.
#[test]
fn every_benchmarks_row_names_a_map_the_tests_plan() {
    let planned: Vec<String> = MAPS
        .iter()
        .flat_map(|m| [m.to_string(), format!("{m}_furnitures")])
        .collect();
    for name in CLAIMS
        .iter()
        .map(|c| c.map)
        .chain(PEER_LENGTH_M.iter().map(|p| p.0))
    {
        assert!(planned.iter().any(|p| p == name), "{name} is never planned");
    }
}
