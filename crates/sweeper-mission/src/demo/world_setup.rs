//! The true world of a mission: a built-in world by name, or any map file
//! sweeper reads (a map_server YAML, a floor-plan PNG/PGM) taken as the
//! truth; and the obstacles hidden in it after mapping, on the floor the
//! robot is about to clean.
//!
//! A map file's occupied and unknown cells become floor-to-ceiling walls
//! (a simulator must know what is there). The robot starts in the largest
//! region it fits in: the mapping lap goes around the largest room
//! ([`sweeper_sim::route::plan_around`]).

use crate::MissionError;
use std::path::Path;
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::{CellState, OccupancyGrid};
use sweeper_sim::route::clearance_mask;
use sweeper_sim::worlds::{builtin, place_hidden, HiddenConfig, HiddenWorld};
use sweeper_sim::World;

/// True when `spec` names a map file rather than a built-in world: it has
/// a path separator or a map file's extension.
pub fn is_map_file(spec: &str) -> bool {
    let p = Path::new(spec);
    spec.contains(std::path::MAIN_SEPARATOR)
        || spec.contains('/')
        || p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
            matches!(
                e.to_ascii_lowercase().as_str(),
                "yaml" | "yml" | "png" | "pgm"
            )
        })
}

/// The true world `spec` names (a built-in name or a map file), checked to
/// have room for a robot of `robot_radius_m`.
pub fn true_world(spec: &str, robot_radius_m: f64) -> Result<World, MissionError> {
    let world = if is_map_file(spec) {
        let grid = load_map(Path::new(spec), &LoadOptions::default())?;
        World::from_grid(&grid, None).map_err(|e| MissionError::World {
            what: spec.to_string(),
            err: e,
        })?
    } else {
        builtin(spec).map_err(|e| MissionError::World {
            what: spec.to_string(),
            err: e,
        })?
    };
    check_room(&world, spec, robot_radius_m)?;
    Ok(world)
}

/// An error unless a disc of `robot_radius_m` fits somewhere in `world`.
pub fn check_room(world: &World, what: &str, robot_radius_m: f64) -> Result<(), MissionError> {
    if clearance_mask(world, robot_radius_m).iter().any(|&f| f) {
        Ok(())
    } else {
        Err(MissionError::NoRoom {
            what: what.to_string(),
            radius_m: robot_radius_m,
        })
    }
}

/// Hides `cfg`'s obstacles in `world` on the floor the saved `map` calls
/// free (what the robot will clean), clear of `keep_clear` (the cleaning
/// run's start first, then e.g. the way home's end).
pub fn hide_obstacles(
    world: &World,
    map: &OccupancyGrid,
    cfg: &HiddenConfig,
    seed: u64,
    keep_clear: &[(f64, f64)],
) -> Result<HiddenWorld, MissionError> {
    let (w, h) = (world.width(), world.height());
    let allowed: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = world.cell_center(i % w, i / w);
            map.world_to_cell(x, y)
                .and_then(|c| map.get(c))
                .is_some_and(|s| s == CellState::Free)
        })
        .collect();
    place_hidden(world, cfg, seed, keep_clear, Some(&allowed)).map_err(|e| MissionError::World {
        what: "hiding obstacles".into(),
        err: e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sweeper_map::{GridCell, Pose2};

    #[test]
    fn map_files_and_names_are_told_apart() {
        assert!(is_map_file("maps/room.yaml"));
        assert!(is_map_file("lab_ipa.png"));
        assert!(is_map_file("./x"));
        assert!(!is_map_file("conference_room"));
        assert!(!is_map_file("random-7"));
    }

    #[test]
    fn a_world_too_narrow_for_the_robot_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        // A 0.25 m wide corridor: narrower than the Kobuki (0.354 m).
        let mut g =
            OccupancyGrid::new(40, 20, 0.05, Pose2::default(), CellState::Occupied).unwrap();
        for c in 1..39 {
            for r in 8..13 {
                g.set(GridCell { col: c, row: r }, CellState::Free);
            }
        }
        let yaml = dir.path().join("narrow.yaml");
        sweeper_map::io::save_map_server(&yaml, &g).unwrap();
        let err = true_world(yaml.to_str().unwrap(), 0.177).unwrap_err();
        assert!(matches!(err, MissionError::NoRoom { .. }), "{err}");
        assert!(true_world(yaml.to_str().unwrap(), 0.1).is_ok());
    }

    #[test]
    fn an_unreadable_world_file_is_an_error_naming_it() {
        let err = true_world("/nonexistent/room.yaml", 0.177).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/room.yaml"), "{err}");
    }
}
