//! The navigator driving sweeper-sim's Kobuki in the conference room, as a
//! mission loop would: 20 Hz steps, odometry, Kinect pseudo-scans and the
//! bumper in, velocity commands out. The saved map is
//! `maps/conference_room.yaml`; obstacles the map does not have are put
//! into the true world only. The true pose scores the run.

use std::path::PathBuf;
use sweeper_map::io::map_server::read_map_server;
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_nav::{AmclConfig, NavStatus, Navigator, NavigatorConfig, StopReason};
use sweeper_sim::kinect::KinectConfig;
use sweeper_sim::worlds::{conference_room, ConferenceRoomConfig};
use sweeper_sim::{Command, Extent, NoiseConfig, SensorConfig, SimConfig, Simulator, World};

const START: Pose2 = Pose2 {
    x: 1.5,
    y: 3.0,
    yaw: 0.0,
};

fn saved_map() -> OccupancyGrid {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    read_map_server(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The room with a box of `height_m` on x0..x1 × y0..y1 that the saved map lacks.
fn room_with_box(x0: f64, y0: f64, x1: f64, y1: f64, height_m: f32) -> World {
    let world = conference_room(&ConferenceRoomConfig::default()).unwrap();
    let mut ext = world.extents().to_vec();
    let g = world.grid();
    for (cell, _) in g.iter() {
        let (x, y) = g.cell_center(cell);
        if x >= x0 && x <= x1 && y >= y0 && y <= y1 {
            ext[g.index(cell)] = Extent::block(height_m);
        }
    }
    World::from_extents(g.clone(), ext, None).unwrap()
}

struct Outcome {
    status: NavStatus,
    end: Pose2,
    /// Steps at which the true body overlapped an obstacle taller than the bumper can find.
    collisions: usize,
    bumps: usize,
    sim_s: f64,
}

fn run(world: World, start: Pose2, goal: impl FnOnce(&mut Navigator), max_s: f64) -> Outcome {
    let kinect = KinectConfig::default();
    let offset = kinect.offset;
    let cfg = SimConfig {
        sensor: SensorConfig::Kinect(kinect),
        noise: NoiseConfig::preset("kobuki").unwrap(),
        seed: 5,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(world, cfg, start).unwrap();
    // The start is known (where mapping ended, as in the mission): a
    // tenth of amcl's default initial spread.
    let nav_cfg = NavigatorConfig {
        sensor_offset: offset,
        localization: AmclConfig {
            initial_std_xy_m: 0.05,
            initial_std_yaw_rad: 0.05,
            ..AmclConfig::default()
        },
        ..NavigatorConfig::default()
    };
    let mut nav = Navigator::new(&saved_map(), nav_cfg, start, sim.odom_pose()).unwrap();
    goal(&mut nav);
    let (mut odom, mut scan, mut bumped) = (sim.odom_pose(), None, false);
    let mut collisions = 0;
    while !nav.status().is_final() && sim.time_s() < max_s {
        let cmd = nav.step(sim.time_s(), &odom, scan.as_ref(), bumped);
        let obs = sim
            .step(
                Command::Velocity {
                    v_mps: cmd.v_mps,
                    w_radps: cmd.w_radps,
                },
                0.05,
            )
            .unwrap();
        let p = obs.true_pose;
        if !sim.world().disc_is_free(p.x, p.y, 0.177) && !obs.bumped {
            collisions += 1;
        }
        odom = obs.odom_pose;
        scan = obs.scan;
        bumped = obs.bumped;
    }
    Outcome {
        status: nav.status(),
        end: sim.true_pose(),
        collisions,
        bumps: nav.bumps(),
        sim_s: sim.time_s(),
    }
}

#[test]
fn reaches_a_goal_across_the_room() {
    let world = conference_room(&ConferenceRoomConfig::default()).unwrap();
    let goal = Pose2::new(8.5, 3.2, 1.0);
    let out = run(world, START, |n| n.navigate_to(goal, 0.5).unwrap(), 120.0);
    eprintln!(
        "across: {:?} in {:.1} s, end {:?}",
        out.status, out.sim_s, out.end
    );
    assert_eq!(out.status, NavStatus::Reached);
    assert!(out.end.distance(&goal) < 0.2, "{:?}", out.end);
    assert_eq!(out.collisions, 0);
    assert_eq!(out.bumps, 0);
}

#[test]
fn replans_around_an_unmapped_box() {
    // A 0.6 m box, 0.5 m high (the Kinect sees it), across the straight way.
    let world = room_with_box(4.2, 2.6, 4.8, 3.4, 0.5);
    let goal = Pose2::new(7.0, 3.0, 0.0);
    let out = run(world, START, |n| n.navigate_to(goal, 0.5).unwrap(), 150.0);
    eprintln!(
        "box: {:?} in {:.1} s, end {:?}",
        out.status, out.sim_s, out.end
    );
    assert_eq!(out.status, NavStatus::Reached);
    // Reached by the estimate within 5 cm; the true end is off by that
    // and the localisation's error (0.11 m here).
    assert!(out.end.distance(&goal) < 0.2, "{:?}", out.end);
    assert_eq!(out.collisions, 0);
}

/// Stop, mark, back off, re-plan: a box below the scan plane is found by
/// the bumper only, and the robot gets round it with a few contacts (each
/// marks three points of the face it touched) and never drives into it.
/// Measured 3 contacts in 49.5 s at this seed (seeds 1, 2 and 6 also
/// reach the goal with 3; seeds 3 and 4 do not: the recoveries run out
/// beside the box).
#[test]
fn bumper_finds_a_low_obstacle_and_the_robot_goes_around() {
    // 0.1 m high: below the Kinect's scan plane (0.287 m), only the bumper finds it.
    let world = room_with_box(4.2, 2.7, 4.6, 3.3, 0.1);
    let goal = Pose2::new(7.0, 3.0, 0.0);
    let out = run(world, START, |n| n.navigate_to(goal, 0.5).unwrap(), 200.0);
    eprintln!(
        "low box: {:?} in {:.1} s, {} bumps, end {:?}",
        out.status, out.sim_s, out.bumps, out.end
    );
    assert!(out.bumps >= 1, "the bumper found nothing");
    assert!(
        out.bumps <= 5,
        "{} contacts: the robot scrapes along the box",
        out.bumps
    );
    assert_eq!(out.collisions, 0);
    assert_eq!(out.status, NavStatus::Reached);
    assert!(out.end.distance(&goal) < 0.2);
}

#[test]
fn a_blocked_lane_ends_partly_done() {
    let world = room_with_box(4.2, 2.6, 4.8, 3.4, 0.5);
    let lane: Vec<Pose2> = (0..=60)
        .map(|i| Pose2::new(1.5 + 0.1 * i as f64, 3.0, 0.0))
        .collect();
    let out = run(world, START, |n| n.follow_path(&lane, 0.3).unwrap(), 100.0);
    eprintln!("lane: {:?} end {:?}", out.status, out.end);
    match out.status {
        NavStatus::PartlyDone { reason, done_m } => {
            assert!(matches!(reason, StopReason::Blocked | StopReason::Bumped));
            // Up to the box (at x 4.2) less the body and the braking distance.
            assert!(done_m > 1.5 && done_m < 2.6, "{done_m}");
        }
        s => panic!("expected partly done, got {s:?}"),
    }
    assert_eq!(out.collisions, 0);
}

#[test]
fn a_goal_inside_a_wall_is_unreachable() {
    let world = conference_room(&ConferenceRoomConfig::default()).unwrap();
    let mut status = None;
    run(
        world,
        START,
        |n| {
            assert!(n.navigate_to(Pose2::new(0.1, 5.0, 0.0), 0.5).is_err());
            status = Some(n.status());
        },
        1.0,
    );
    assert_eq!(
        status,
        Some(NavStatus::Unreachable {
            reason: StopReason::GoalBlocked
        })
    );
}
