//! AMCL on the saved conference-room map, driven by sweeper-sim: the
//! simulator supplies odometry and scans (Kinect pseudo-scan or lidar) with
//! the `kobuki` noise preset; the filter never sees the true pose, which
//! only scores it. Map: `maps/conference_room.yaml` (the repository's saved
//! SLAM map of the built-in room), or that map warped further
//! ([`warped_map`]).

use std::path::PathBuf;
use sweeper_map::io::map_server::read_map_server;
use sweeper_map::{CellState, GridCell, OccupancyGrid, Pose2};
use sweeper_nav::{Amcl, AmclConfig};
use sweeper_sim::follower::{Follower, FollowerConfig};
use sweeper_sim::lidar::LidarConfig;
use sweeper_sim::route::{plan_around, AROUND_OFFSET_M};
use sweeper_sim::worlds::{conference_room, ConferenceRoomConfig};
use sweeper_sim::{NoiseConfig, SensorConfig, SimConfig, Simulator};

fn saved_map() -> OccupancyGrid {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    read_map_server(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

struct Lap {
    /// Position error at every control step, m.
    errors: Vec<f64>,
    yaw_errors: Vec<f64>,
    updates: usize,
    driven_m: f64,
}

/// The saved map with more of the errors a SLAM map has: a smooth warp
/// (each wall moved by up to `amplitude_m`, the shift changing over the
/// room's size, as a trajectory's drift bends a map: at most 1.5° of local
/// turn for 0.1 m) and, on top, every obstacle boundary cell grown or
/// eroded by one cell with probability 0.1 (seeded).
fn warped_map(amplitude_m: f64, seed: u64) -> OccupancyGrid {
    use rand::{Rng, SeedableRng};
    let truth = saved_map();
    let (w, h) = (truth.width(), truth.height());
    let mut warped = truth.clone();
    // Displacement field (m): two waves of 25 m and 19 m.
    let disp = |x: f64, y: f64| {
        (
            amplitude_m * (x / 25.0 * std::f64::consts::TAU + 0.1 * y).sin(),
            amplitude_m * (y / 19.0 * std::f64::consts::TAU + 0.1 * x + 1.0).sin(),
        )
    };
    for row in 0..h {
        for col in 0..w {
            let (x, y) = truth.cell_center(GridCell { col, row });
            let (dx, dy) = disp(x, y);
            let src = truth
                .world_to_cell(x - dx, y - dy)
                .and_then(|c| truth.get(c))
                .unwrap_or(CellState::Unknown);
            warped.set(GridCell { col, row }, src);
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let before = warped.clone();
    for row in 1..h - 1 {
        for col in 1..w - 1 {
            let here = before.get(GridCell { col, row });
            let edge = [(0i64, 1i64), (1, 0), (0, -1), (-1, 0)]
                .iter()
                .any(|&(a, b)| {
                    let n = GridCell {
                        col: (col as i64 + a) as usize,
                        row: (row as i64 + b) as usize,
                    };
                    before.get(n) != here
                });
            if edge && here != Some(CellState::Unknown) && rng.random_bool(0.1) {
                let flip = if here == Some(CellState::Occupied) {
                    CellState::Free
                } else {
                    CellState::Occupied
                };
                warped.set(GridCell { col, row }, flip);
            }
        }
    }
    warped
}

/// Once around the room with the filter started `offset` (robot frame) off
/// the true start pose.
fn lap(sensor: SensorConfig, offset: Pose2, seed: u64) -> Lap {
    lap_on(&saved_map(), AmclConfig::default(), sensor, offset, seed)
}

fn lap_on(
    map: &OccupancyGrid,
    acfg: AmclConfig,
    sensor: SensorConfig,
    offset: Pose2,
    seed: u64,
) -> Lap {
    let world = conference_room(&ConferenceRoomConfig::default()).unwrap();
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    let start = route.start_pose();
    let cfg = SimConfig {
        sensor,
        noise: NoiseConfig::preset("kobuki").unwrap(),
        seed,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(world, cfg, start).unwrap();
    let mut amcl = Amcl::new(
        map,
        AmclConfig { seed, ..acfg },
        start.compose(&offset),
        sim.odom_pose(),
    )
    .unwrap();
    let mut follower = Follower::new(route, FollowerConfig::default());
    let mut lap = Lap {
        errors: Vec::new(),
        yaw_errors: Vec::new(),
        updates: 0,
        driven_m: 0.0,
    };
    let mut last = sim.true_pose();
    while !follower.is_done() && sim.time_s() < 400.0 {
        let cmd = follower.command(&sim.true_pose());
        let obs = sim.step(cmd, 0.05).unwrap();
        amcl.update(&obs.odom_pose, obs.scan.as_ref(), &obs.sensor_offset)
            .unwrap();
        let est = amcl.pose(&obs.odom_pose);
        lap.errors.push(est.distance(&obs.true_pose));
        lap.yaw_errors
            .push(sweeper_map::normalize_angle(est.yaw - obs.true_pose.yaw).abs());
        lap.driven_m += obs.true_pose.distance(&last);
        last = obs.true_pose;
    }
    assert!(follower.is_done(), "the lap did not finish");
    lap.updates = amcl.updates();
    lap
}

fn rmse(e: &[f64]) -> f64 {
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

fn max(e: &[f64]) -> f64 {
    e.iter().copied().fold(0.0, f64::max)
}

#[test]
fn kinect_tracks_a_lap_within_5_cm() {
    let lap = lap(SensorConfig::Kinect(Default::default()), Pose2::IDENTITY, 1);
    let (r, m) = (rmse(&lap.errors), max(&lap.errors));
    eprintln!(
        "kinect lap: {:.1} m, {} updates, rmse {r:.4} m, max {m:.4} m, max yaw {:.4} rad",
        lap.driven_m,
        lap.updates,
        max(&lap.yaw_errors)
    );
    assert!(lap.driven_m > 25.0);
    assert!(r <= 0.05, "rmse {r}");
}

#[test]
fn lidar_tracks_a_lap_within_5_cm() {
    let lap = lap(
        SensorConfig::Lidar(LidarConfig::default()),
        Pose2::IDENTITY,
        2,
    );
    let (r, m) = (rmse(&lap.errors), max(&lap.errors));
    eprintln!(
        "lidar lap: {:.1} m, {} updates, rmse {r:.4} m, max {m:.4} m",
        lap.driven_m, lap.updates
    );
    assert!(r <= 0.05, "rmse {r}");
}

#[test]
fn kinect_recovers_from_half_a_metre_and_20_degrees() {
    let offset = Pose2::new(0.35, -0.35, 20f64.to_radians());
    assert!((offset.x.hypot(offset.y) - 0.495).abs() < 0.01);
    let lap = lap(SensorConfig::Kinect(Default::default()), offset, 3);
    assert!(lap.errors[0] > 0.45);
    // Converged within the first quarter of the lap and stays converged.
    let quarter = lap.errors.len() / 4;
    let after = &lap.errors[quarter..];
    eprintln!(
        "recovery: start error {:.3} m, after a quarter lap rmse {:.4} m, max {:.4} m",
        lap.errors[0],
        rmse(after),
        max(after)
    );
    assert!(rmse(after) <= 0.05, "rmse {}", rmse(after));
}

#[test]
fn lidar_recovers_from_half_a_metre_and_20_degrees() {
    let offset = Pose2::new(-0.35, 0.35, -20f64.to_radians());
    let lap = lap(SensorConfig::Lidar(LidarConfig::default()), offset, 4);
    assert!(lap.errors[0] > 0.45);
    let quarter = lap.errors.len() / 4;
    let after = &lap.errors[quarter..];
    eprintln!(
        "lidar recovery: after a quarter lap rmse {:.4} m, max {:.4} m",
        rmse(after),
        max(after)
    );
    assert!(rmse(after) <= 0.05, "rmse {}", rmse(after));
}

/// The bound [`kinect_tracks_a_lap_on_a_warped_map`] holds: the warp alone
/// puts the map's walls up to 0.1 m from the true ones. Measured 0.116 m
/// (amcl without the scan-to-map refinement: 0.098 m — on this warp the
/// refinement follows the bent walls and costs 2 cm; on the demo's SLAM
/// maps it gains 1.4 cm at one seed and costs 1.2 cm at another, see
/// sweeper-mission's localisation_on_slam_map).
const WARPED_RMSE_BOUND_M: f64 = 0.13;

#[test]
fn kinect_tracks_a_lap_on_a_warped_map() {
    let map = warped_map(0.1, 7);
    let kinect = || SensorConfig::Kinect(Default::default());
    let lap = lap_on(&map, AmclConfig::default(), kinect(), Pose2::IDENTITY, 5);
    let (r, m) = (rmse(&lap.errors), max(&lap.errors));
    // The same lap without the scan-to-map refinement, for the record.
    let mut plain = AmclConfig::default();
    plain.refine.enabled = false;
    let base = lap_on(&map, plain, kinect(), Pose2::IDENTITY, 5);
    eprintln!(
        "warped map: rmse {r:.4} m, max {m:.4} m; without refinement rmse {:.4} m, max {:.4} m",
        rmse(&base.errors),
        max(&base.errors)
    );
    assert!(r <= WARPED_RMSE_BOUND_M, "rmse {r}");
}

/// What spinning in place did to the filter at one spot.
struct Spin {
    max_error_m: f64,
    final_error_m: f64,
    max_yaw_error_rad: f64,
    updates: usize,
}

/// Two full turns in place at `at` (true pose), at the controller's
/// rotate-to-heading rate (Nav2's 1.8 rad/s), with the Kinect and the
/// `kobuki` noise, on `map`. The filter starts there with the spread of a
/// converged filter on a SLAM map (0.1 m, 0.05 rad).
fn spin_in_place(map: &OccupancyGrid, acfg: AmclConfig, at: Pose2, seed: u64) -> Spin {
    let world = conference_room(&ConferenceRoomConfig::default()).unwrap();
    let cfg = SimConfig {
        sensor: SensorConfig::Kinect(Default::default()),
        noise: NoiseConfig::preset("kobuki").unwrap(),
        seed,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(world, cfg, at).unwrap();
    let acfg = AmclConfig {
        seed,
        initial_std_xy_m: 0.1,
        initial_std_yaw_rad: 0.05,
        ..acfg
    };
    let mut amcl = Amcl::new(map, acfg, at, sim.odom_pose()).unwrap();
    let rate = 1.8;
    let mut spin = Spin {
        max_error_m: 0.0,
        final_error_m: 0.0,
        max_yaw_error_rad: 0.0,
        updates: 0,
    };
    let turn_s = 2.0 * std::f64::consts::TAU / rate;
    // The turn, then a second at rest (the filter's pose as the robot
    // sets off again).
    while sim.time_s() < turn_s + 1.0 {
        let cmd = if sim.time_s() < turn_s {
            sweeper_sim::Command::Velocity {
                v_mps: 0.0,
                w_radps: rate,
            }
        } else {
            sweeper_sim::Command::STOP
        };
        let obs = sim.step(cmd, 0.05).unwrap();
        amcl.update(&obs.odom_pose, obs.scan.as_ref(), &obs.sensor_offset)
            .unwrap();
        let est = amcl.pose(&obs.odom_pose);
        let e = est.distance(&obs.true_pose);
        spin.max_error_m = spin.max_error_m.max(e);
        spin.final_error_m = e;
        spin.max_yaw_error_rad = spin
            .max_yaw_error_rad
            .max(sweeper_map::normalize_angle(est.yaw - obs.true_pose.yaw).abs());
    }
    spin.updates = amcl.updates();
    spin
}

/// Spots where a spin sees little: 0.3 m from a wall (inside the Kinect's
/// 0.8 m minimum range for a third of the turn), in a corner, beside the
/// cabinet, and in the 1.5 m corridor, where both walls are closer than
/// 0.8 m and only the view along it returns.
const SPIN_SPOTS: [(f64, f64, f64); 5] = [
    (0.65, 3.0, 0.0),
    (0.65, 2.35, 1.0),
    (9.45, 5.0, 3.0),
    (5.0, 9.65, -1.5),
    (3.0, 1.05, 0.0),
];

/// A spin in place must not move the estimate: the robot does not
/// translate. Measured worst 0.048 m over these spots and seeds; before
/// the turn in place was told apart (amcl's α4 translation noise and the
/// full refinement at each update), 0.214 m (a spin beside a wall moved
/// the estimate 0.7 m in the closed loop, on a SLAM map).
const SPIN_MAX_ERROR_M: f64 = 0.07;

#[test]
fn kinect_holds_through_spins_in_place() {
    let map = saved_map();
    // As before the turn in place was told apart, for the record: amcl's
    // motion model (its translation noise from rotation walks the cloud)
    // and the full scan-to-map refinement at every update of the spin.
    let amcl_model = AmclConfig {
        in_place_max_translation_m: 0.0,
        ..AmclConfig::default()
    };
    let (mut worst, mut worst_amcl): (f64, f64) = (0.0, 0.0);
    for (k, &(x, y, yaw)) in SPIN_SPOTS.iter().enumerate() {
        for seed in [11, 12] {
            let at = Pose2::new(x, y, yaw);
            let s = spin_in_place(&map, AmclConfig::default(), at, seed);
            let a = spin_in_place(&map, amcl_model, at, seed);

            eprintln!(
                "spin at ({x}, {y}) seed {seed}: {} updates, max error {:.3} m, final {:.3} m, \
                 max yaw {:.3} rad; before: max {:.3} m, final {:.3} m",
                s.updates,
                s.max_error_m,
                s.final_error_m,
                s.max_yaw_error_rad,
                a.max_error_m,
                a.final_error_m
            );
            assert!(s.updates >= 20, "spot {k}: {} updates", s.updates);
            worst = worst.max(s.max_error_m);
            worst_amcl = worst_amcl.max(a.max_error_m);
        }
    }
    eprintln!("worst spin error {worst:.3} m (before: {worst_amcl:.3} m)");
    assert!(
        worst <= SPIN_MAX_ERROR_M,
        "a spin moved the estimate {worst:.3} m"
    );
    assert!(worst < worst_amcl, "{worst} vs {worst_amcl} before");
}
