//! The robot software's per-step costs (issue 15's targets):
//! - one localisation update (motion + sensor + resampling + the
//!   scan-to-map refinement of its estimate) with 500 particles on a
//!   640-beam Kinect pseudo-scan: ≤ 2 ms — with amcl's 30 beams of the scan
//!   (`laser_max_beams`, the default) and with all of them; and the default
//!   without the refinement, for its cost;
//! - one Regulated Pure Pursuit step with the local costmap: ≤ 50 µs.
//!
//! Scan and map: sweeper-sim's conference room and `maps/conference_room.yaml`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::PathBuf;
use sweeper_map::io::map_server::read_map_server;
use sweeper_map::Pose2;
use sweeper_nav::costmap::{LocalCostmap, LocalCostmapConfig, ObstacleObservation};
use sweeper_nav::localization::LikelihoodFieldConfig;
use sweeper_nav::{
    Amcl, AmclConfig, GlobalCostmap, GlobalCostmapConfig, RegulatedPurePursuit, RppConfig,
};
use sweeper_sim::worlds::{conference_room, ConferenceRoomConfig};
use sweeper_sim::{SensorConfig, SimConfig, Simulator};

fn localisation(c: &mut Criterion) {
    let map_path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let map = read_map_server(&map_path).expect("maps/conference_room.yaml");
    let world = conference_room(&ConferenceRoomConfig::default()).expect("world");
    let start = Pose2::new(1.5, 3.0, 0.3);
    let cfg = SimConfig {
        sensor: SensorConfig::Kinect(Default::default()),
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(world, cfg, start).expect("sim");
    let scan = sim.scan_now().expect("a Kinect scan");
    assert_eq!(scan.ranges.len(), 640);
    let offset = sim.sensor_offset();
    let mut g = c.benchmark_group("amcl_update_500_particles_640_beam_scan");
    g.sample_size(30);
    g.measurement_time(std::time::Duration::from_secs(3));
    for (name, beams, refine) in [
        ("amcl_30_beams", 30, true),
        ("amcl_30_beams_no_refinement", 30, false),
        ("all_640_beams", 640, true),
    ] {
        let mut acfg = AmclConfig {
            min_particles: 500,
            max_particles: 500,
            sensor: LikelihoodFieldConfig {
                max_beams: beams,
                ..LikelihoodFieldConfig::default()
            },
            // Each iteration moves 1 cm: costed as a regular update, not
            // as a turn in place (which refines the heading only).
            in_place_max_translation_m: 0.0,
            ..AmclConfig::default()
        };
        acfg.refine.enabled = refine;
        let mut amcl = Amcl::new(&map, acfg, start, start).expect("amcl");
        let mut odom = start;
        g.bench_function(name, |b| {
            b.iter(|| {
                odom = odom.compose(&Pose2::new(0.01, 0.0, 0.002));
                amcl.force_update(black_box(&odom), black_box(&scan), &offset);
            })
        });
        assert_eq!(amcl.particles().len(), 500);
        // The refinement ran on the last update (the filter had converged).
        assert_eq!(amcl.refinement().is_some(), refine, "{name}");
    }
    g.finish();
}

fn controller(c: &mut Criterion) {
    let path: Vec<Pose2> = (0..=100)
        .map(|i| Pose2::new(0.05 * i as f64, 1.0, 0.0))
        .collect();
    let mut rpp = RegulatedPurePursuit::new(RppConfig::default()).expect("rpp");
    rpp.set_path(&path, RppConfig::CLEANING_SPEED_MPS)
        .expect("path");
    let mut local = LocalCostmap::new(LocalCostmapConfig::default(), &Pose2::new(1.0, 1.0, 0.0))
        .expect("local costmap");
    // A wall 0.4 m beside the lane, so cost regulation and the collision
    // projection have something to read.
    let obs = ObstacleObservation {
        sensor_x: 1.0,
        sensor_y: 1.0,
        marks: (0..40).map(|i| (0.2 + 0.05 * i as f64, 1.4)).collect(),
        clear_to: Vec::new(),
    };
    local
        .update(&Pose2::new(1.0, 1.0, 0.0), Some(&obs), &[])
        .expect("update");
    let pose = Pose2::new(1.0, 1.02, 0.05);
    let mut g = c.benchmark_group("controller");
    g.sample_size(30);
    g.measurement_time(std::time::Duration::from_secs(2));
    g.bench_function("rpp_step_with_local_costmap", |b| {
        b.iter(|| {
            rpp.set_current_velocity(sweeper_nav::VelocityCommand::new(0.3, 0.0));
            black_box(rpp.step(black_box(&pose), Some(local.costmap())))
        })
    });
    // As the navigator steps it: a lane (corner stops) in the conference
    // room, checked against the local costmap (odometry frame) and the
    // global one (the saved map, map frame).
    let map_path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let map = read_map_server(&map_path).expect("maps/conference_room.yaml");
    let global = GlobalCostmap::new(&map, GlobalCostmapConfig::default()).expect("global");
    let lane: Vec<Pose2> = (0..=100)
        .map(|i| Pose2::new(1.5 + 0.05 * i as f64, 3.0, 0.0))
        .collect();
    rpp.set_lane(&lane, RppConfig::CLEANING_SPEED_MPS)
        .expect("lane");
    let map_pose = Pose2::new(2.0, 3.02, 0.05);
    g.bench_function("rpp_step_with_local_and_global_costmaps", |b| {
        b.iter(|| {
            rpp.set_current_velocity(sweeper_nav::VelocityCommand::new(0.3, 0.0));
            black_box(rpp.step_in(
                black_box(&map_pose),
                &[(local.costmap(), pose), (global.costmap(), map_pose)],
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, localisation, controller);
criterion_main!(benches);
