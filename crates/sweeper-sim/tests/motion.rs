//! Bumper, determinism, odometry drift and routes.

mod common;

use common::body_overlaps;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_sim::kinect::KinectConfig;
use sweeper_sim::lidar::LidarConfig;
use sweeper_sim::record::{record, RecordConfig};
use sweeper_sim::route::{
    parse_waypoints, plan_around, plan_waypoints, RouteError, AROUND_OFFSET_M,
};
use sweeper_sim::worlds::{builtin, random_indoor, RandomWorldConfig};
use sweeper_sim::{Command, NoiseConfig, SensorConfig, SimConfig, Simulator, World};

#[test]
fn body_never_overlaps_an_obstacle_under_random_commands() {
    let mut steps = 0;
    let mut bumps = 0;
    for seed in 0..6u64 {
        let world = random_indoor(&RandomWorldConfig::default(), seed).unwrap();
        let start = world.start().unwrap();
        let cfg = SimConfig {
            sensor: SensorConfig::None,
            noise: NoiseConfig::preset("high").unwrap(),
            seed,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(world.clone(), cfg, start).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
        for _ in 0..600 {
            let cmd = if rng.random_bool(0.5) {
                Command::Velocity {
                    v_mps: rng.random_range(-0.8..0.8),
                    w_radps: rng.random_range(-4.0..4.0),
                }
            } else {
                Command::Wheels {
                    left_mps: rng.random_range(-0.8..0.8),
                    right_mps: rng.random_range(-0.8..0.8),
                }
            };
            let dt = rng.random_range(0.01..0.5);
            let o = sim.step(cmd, dt).unwrap();
            steps += 1;
            bumps += o.bumped as usize;
            assert!(
                !body_overlaps(&world, &o.true_pose, 0.177),
                "world {seed}: body overlaps an obstacle at {:?}",
                o.true_pose
            );
        }
    }
    assert!(steps >= 3600);
    assert!(
        bumps > 50,
        "random driving should hit walls often, hit {bumps}"
    );
}

#[test]
fn same_seed_same_run_bit_for_bit() {
    let run = |seed: u64| {
        let world = builtin("conference_room").unwrap();
        let cfg = SimConfig {
            noise: NoiseConfig::preset("kobuki").unwrap(),
            sensor: SensorConfig::Kinect(KinectConfig::default()),
            seed,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(world, cfg, Pose2::new(2.0, 4.0, 0.3)).unwrap();
        let mut out = Vec::new();
        for k in 0..200 {
            let w = if k % 60 < 30 { 0.4 } else { -0.3 };
            out.push(
                sim.step(
                    Command::Velocity {
                        v_mps: 0.3,
                        w_radps: w,
                    },
                    1.0 / 30.0,
                )
                .unwrap(),
            );
        }
        out
    };
    let (a, b, c) = (run(5), run(5), run(6));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.iter().filter(|o| o.scan.is_some()).count() >= 199);
}

/// Position error after one lap of the conference room, per metre driven.
fn lap_drift(noise: NoiseConfig, seed: u64) -> f64 {
    let world = builtin("conference_room").unwrap();
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    let cfg = SimConfig {
        noise,
        sensor: SensorConfig::None,
        seed,
        ..SimConfig::default()
    };
    let run = record(world, route, cfg, &RecordConfig::default(), |_| {}).unwrap();
    assert_eq!(run.bumps, 0);
    assert!(run.distance_m > 25.0, "lap of {} m", run.distance_m);
    run.final_position_error_m() / run.distance_m
}

/// One lap of the conference room with the `kobuki` preset.
///
/// The drift's size is checked against real robots' wheel odometry in
/// `tests/real_drift.rs` (Kümmerle et al. 2009's relations on the Intel,
/// FR079 and MIT CSAIL logs). Here: the calibration effect Borenstein & Feng
/// 1996 ("Measurement and correction of systematic odometry errors in
/// mobile robots", IEEE T-RA 12(6):869–880) report in their abstract —
/// calibrating the two dominant systematic errors (unequal wheel diameters,
/// the uncertain effective wheelbase) improves odometric accuracy with
/// respect to systematic errors by at least one order of magnitude. With
/// slip off, the preset's systematic drift must be ≥ 10× (we allow 8× for
/// the lap's turning pattern) that of the same robot with a tenth of the
/// systematic errors, as after a UMBmark calibration.
#[test]
fn kobuki_systematic_drift_drops_at_least_8x_with_a_tenth_of_the_errors() {
    let kobuki = NoiseConfig::preset("kobuki").unwrap();
    let mut systematic = kobuki;
    systematic.odometry.slip_per_sqrt_m = 0.0;
    let mut calibrated = systematic;
    calibrated.odometry.left_radius_error /= 10.0;
    calibrated.odometry.right_radius_error /= 10.0;
    calibrated.odometry.wheel_base_error /= 10.0;
    let (before, after) = (lap_drift(systematic, 0), lap_drift(calibrated, 0));
    eprintln!("systematic drift per lap: {before:.5} uncalibrated, {after:.5} calibrated");
    assert!(
        before >= 8.0 * after,
        "calibration improves the systematic drift only {:.1}×",
        before / after
    );
}

#[test]
fn noise_off_odometry_is_exact_to_encoder_resolution() {
    let world = builtin("conference_room").unwrap();
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    let cfg = SimConfig {
        sensor: SensorConfig::None,
        ..SimConfig::default()
    };
    let run = record(world, route, cfg, &RecordConfig::default(), |_| {}).unwrap();
    // Ticks are 0.085 mm of wheel travel; quantization alone leaves mm.
    assert!(
        run.final_position_error_m() < 0.01,
        "{}",
        run.final_position_error_m()
    );
}

#[test]
fn around_route_keeps_its_offset_and_closes() {
    for name in ["conference_room", "conference_room_solid", "random-3"] {
        let world = builtin(name).unwrap();
        let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
        assert!(route.closed);
        assert!(route.length_m() > 15.0, "{name}: {}", route.length_m());
        for &(x, y) in &route.points {
            assert!(
                world.disc_is_free(x, y, AROUND_OFFSET_M - 0.05),
                "{name}: ({x}, {y}) too close to a wall"
            );
        }
        let cfg = SimConfig {
            sensor: SensorConfig::Lidar(LidarConfig::default()),
            noise: NoiseConfig::preset("kobuki").unwrap(),
            ..SimConfig::default()
        };
        let run = record(world, route, cfg, &RecordConfig::default(), |_| {}).unwrap();
        assert_eq!(run.bumps, 0, "{name}");
        let (first, last) = (run.truth[0].1, run.truth.last().unwrap().1);
        assert!(
            first.distance(&last) < 0.1,
            "{name}: lap ends {} m from its start",
            first.distance(&last)
        );
    }
}

fn two_rooms() -> World {
    // Two closed 3 m rooms side by side.
    let mut g = OccupancyGrid::new(130, 70, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
    for (i, c) in g.cells_mut().iter_mut().enumerate() {
        let (col, row) = (i % 130, i / 130);
        if col < 2 || row < 2 || col >= 128 || row >= 68 || (63..67).contains(&col) {
            *c = CellState::Occupied;
        }
    }
    World::from_grid(&g, None).unwrap()
}

#[test]
fn bad_waypoints_are_refused() {
    let world = two_rooms();
    let ok = plan_waypoints(&world, &[(1.0, 1.0), (2.0, 2.5)], 0.177).unwrap();
    assert!(ok.length_m() > 1.5);
    assert!(matches!(
        plan_waypoints(&world, &[(1.0, 1.0), (3.2, 1.0)], 0.177),
        Err(RouteError::InObstacle { index: 1, .. })
    ));
    assert!(matches!(
        plan_waypoints(&world, &[(1.0, 1.0), (3.0, 1.0)], 0.177),
        Err(RouteError::TooClose { index: 1, .. })
    ));
    assert!(matches!(
        plan_waypoints(&world, &[(1.0, 1.0), (5.0, 1.0)], 0.177),
        Err(RouteError::Unreachable {
            index: 1,
            from: 0,
            ..
        })
    ));
    assert!(matches!(
        plan_waypoints(&world, &[(1.0, 1.0), (50.0, 1.0)], 0.177),
        Err(RouteError::Outside { index: 1, .. })
    ));
    assert!(matches!(
        parse_waypoints("1 2\n3 x\n"),
        Err(RouteError::Parse { line: 2, .. })
    ));
    assert!(matches!(
        parse_waypoints("1 2 3\n"),
        Err(RouteError::Parse { line: 1, .. })
    ));
    assert_eq!(
        parse_waypoints("# route\n1, 2\n\n3 4\n").unwrap(),
        vec![(1.0, 2.0), (3.0, 4.0)]
    );
    // A world without room to drive around in.
    let mut g = OccupancyGrid::new(20, 20, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
    g.cells_mut()[0] = CellState::Occupied;
    let tiny = World::from_grid(&g, None).unwrap();
    assert!(matches!(
        plan_around(&tiny, 0.6),
        Err(RouteError::NoLoop { .. })
    ));
    // A world with no free space at all.
    let full = OccupancyGrid::new(20, 20, 0.05, Pose2::IDENTITY, CellState::Occupied).unwrap();
    assert!(World::from_grid(&full, None).is_err());
}

#[test]
fn waypoint_route_is_driven_without_bumps() {
    let world = builtin("conference_room").unwrap();
    // Through the door from the corridor, under-table side of the room and back.
    let pts = [
        (1.0, 1.0),
        (4.5, 1.0),
        (1.45, 3.0),
        (8.5, 4.0),
        (8.5, 8.0),
        (2.0, 8.5),
    ];
    let route = plan_waypoints(&world, &pts, 0.177).unwrap();
    let cfg = SimConfig {
        sensor: SensorConfig::Lidar(LidarConfig::default()),
        noise: NoiseConfig::preset("low").unwrap(),
        ..SimConfig::default()
    };
    let run = record(world, route, cfg, &RecordConfig::default(), |_| {}).unwrap();
    assert_eq!(run.bumps, 0);
    let end = run.truth.last().unwrap().1;
    assert!((end.x - 2.0).hypot(end.y - 8.5) < 0.1, "ended at {end:?}");
}

#[test]
fn gyro_heading_beats_wheel_heading() {
    let world = builtin("conference_room").unwrap();
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    let heading_error = |gyro: bool| {
        let mut noise = NoiseConfig::preset("high").unwrap();
        if gyro {
            noise.odometry.gyro = Some(sweeper_sim::noise::GyroNoise {
                bias_radps: 1.7e-5,
                noise_density: 0.0017,
            });
        }
        let cfg = SimConfig {
            noise,
            sensor: SensorConfig::None,
            seed: 9,
            ..SimConfig::default()
        };
        let run = record(
            world.clone(),
            route.clone(),
            cfg,
            &RecordConfig::default(),
            |_| {},
        )
        .unwrap();
        let (odom, truth) = (
            run.recording.frames.last().unwrap().odom,
            run.truth.last().unwrap().1,
        );
        sweeper_map::normalize_angle(odom.yaw - truth.yaw).abs()
    };
    let (wheels, gyro) = (heading_error(false), heading_error(true));
    assert!(
        gyro < 0.08 && gyro < wheels / 3.0,
        "heading error: wheels {wheels} rad, gyro {gyro} rad"
    );
}
