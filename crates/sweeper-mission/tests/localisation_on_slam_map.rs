//! Issue 15.3: localisation on the map the demo's SLAM saved, isolated
//! from the controller.
//!
//! The demo's mapping stage runs as the demo runs it (conference room,
//! `kobuki` odometry noise, Kinect pseudo-scan, SLAM at 5 cm); its coverage
//! plan is then driven open-loop on the TRUE pose (sweeper-sim's route
//! follower, at the cleaning speed) through the true world with the demo's
//! hidden obstacles, while [`Amcl`] runs on the SLAM map with nothing but
//! the odometry and the scans. The route is the plan's own points joined
//! by shortest collision-free paths in the true world, so the robot drives
//! the lanes the cleaning run would drive but never has to be steered by
//! the estimate.
//!
//! The error is the estimate (`Amcl::pose` at the odometry of each
//! step, as the navigator reads it) against the true pose, position only,
//! in the world frame. The SLAM map's frame is the world frame — the lap's
//! odometry and SLAM both start at the true start pose, and the demo's
//! `slam_ate_rmse_m` (`sweeper_mission::eval::trajectory_error`) compares
//! them without alignment — so no alignment is done here either.
//!
//! The filter starts where the robot believes it is when mapping ends: the
//! route's true start composed with the SLAM estimate's error at the end
//! of the lap (the demo hands the navigator that estimate).
//!
//! `SWEEPER_LOC_TRACE=FILE` writes the default filter's time series
//! (time, true and estimated pose, error, particles, spread, correction at
//! each update, the scan's returns, whether the map-floor match and the
//! filter's refinement were used);
//! `SWEEPER_LOC_ROUTE_M=M` drives M metres of the plan (default
//! [`ROUTE_M`]; `0` = all of it); `SWEEPER_LOC_SEED=N` maps with seed N;
//! `SWEEPER_LOC_TRUE_MAP=1` localises on the true world's grid instead (a
//! diagnostic: at seed 1 the filter did worse on it, 0.61 m, running
//! ahead along the first lane before it locked on; not yet understood).
//! Diagnostics that override the filter's defaults:
//! `SWEEPER_LOC_INITIAL_STD_M` (initial spread), `SWEEPER_LOC_BEAMS`
//! (`laser_max_beams`), `SWEEPER_LOC_SIGMA_M` (`laser_sigma_hit`),
//! `SWEEPER_LOC_ODOM_ALPHA` (all four `odom_alpha`s).
//! `cargo test --release -p sweeper-mission --test localisation_on_slam_map -- --nocapture`
//! prints the figures (also without the scan-to-map refinement).

use std::io::Write;
use sweeper_map::Pose2;
use sweeper_mission::demo::{run, DemoConfig, DemoRun};
use sweeper_mission::eval::trajectory_error;
use sweeper_nav::localization::{OdometryMotionConfig, ScanToMap, ScanToMapConfig};
use sweeper_nav::{Amcl, AmclConfig};
use sweeper_sim::follower::{Follower, FollowerConfig};
use sweeper_sim::route::{plan_waypoints, Route};
use sweeper_sim::worlds::{conference_room, ConferenceRoomConfig};
use sweeper_sim::{NoiseConfig, SimConfig, Simulator, World};

/// Metres of the coverage plan driven by the test (the plan is a few
/// hundred metres; this much crosses the room's lanes, its edge pass and
/// the hidden obstacles' neighbourhood in a few minutes of CPU).
const ROUTE_M: f64 = 60.0;

/// Issue 15's target: `localisation_rmse_m` ≤ 0.05 on the default demo.
/// Not met on the demo's SLAM map, and not within reach of a filter on it:
/// matched from the TRUE pose, the scans land 0.07–0.10 m from the truth
/// (`map_floor_rmse_m` over 218–291 of the ~330 updates: 0.098 m at seed
/// 1, 0.068 m at seed 2, 0.103 m at seed 3). The test holds what the
/// filter reaches at seed 1 ([`RMSE_BOUND_M`]: measured 0.115 m, × 1.25;
/// seed 2: 0.070 m; seed 3: 0.288 m, most of it a wrong mode in the first
/// 10 s by the door, 0.161 m after) and that the scan-to-map refinement
/// costs little against amcl alone ([`REFINED_VS_AMCL`]): on these maps
/// it gains at seed 2 (0.084 m alone) and loses at seeds 1 and 3 (0.103 m
/// and 0.275 m alone).
const ISSUE_TARGET_RMSE_M: f64 = 0.05;
const RMSE_BOUND_M: f64 = 0.145;
/// The largest error allowed at seed 1: measured 0.265 m, × 1.3. Errors
/// above 0.3 m put a lane of the plan (0.6 m apart at the tool's 0.3 m
/// radius) on the wrong side, so this bound guards a failure of the
/// localisation, not a success; the issue's target needs it well below.
const MAX_ERROR_M: f64 = 0.34;
/// The default filter's RMSE at seed 1 over amcl alone's, at most: measured
/// 0.115 / 0.103 = 1.12.
const REFINED_VS_AMCL: f64 = 1.25;

/// One control step of the harness: the Kinect's 30 Hz.
const DT_S: f64 = 1.0 / 30.0;

/// What one run of the harness measured (printed whole through Debug).
#[derive(Debug)]
#[allow(dead_code)]
struct LocRun {
    slam_ate_rmse_m: f64,
    start_error_m: f64,
    route_m: f64,
    steps: usize,
    updates: usize,
    rmse_m: f64,
    max_m: f64,
    /// RMSE after the first 10 s (the start error is the SLAM's, not AMCL's).
    settled_rmse_m: f64,
    yaw_rmse_rad: f64,
    /// Largest step of the estimate at a filter update, m.
    max_correction_m: f64,
    /// The map's own floor: at each filter update, the scan matched to the
    /// map from the TRUE pose ([`ScanToMap`] with a loose prior): RMS of
    /// that best map pose's distance to the truth, m, and how many matched.
    map_floor_rmse_m: f64,
    map_floor_matches: usize,
    /// The filter's own error, against that best map pose (the map's
    /// distortion taken out), RMS at the same updates, m.
    against_map_rmse_m: f64,
    /// The map floor after the best rigid alignment of the matched map
    /// poses onto the truth (a diagnostic: how much of the map's error is
    /// one rotation and shift of the whole map), m.
    map_floor_aligned_rmse_m: f64,
}

/// RMS distance between `a[i]` and `b[i]` after the rigid motion that
/// best maps `a` onto `b` (least squares, closed form).
fn aligned_rmse(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let n = a.len().max(1) as f64;
    let ca = a
        .iter()
        .fold((0.0, 0.0), |s, p| (s.0 + p.0 / n, s.1 + p.1 / n));
    let cb = b
        .iter()
        .fold((0.0, 0.0), |s, p| (s.0 + p.0 / n, s.1 + p.1 / n));
    let (mut dot, mut cross) = (0.0, 0.0);
    for (p, q) in a.iter().zip(b) {
        let (ax, ay, bx, by) = (p.0 - ca.0, p.1 - ca.1, q.0 - cb.0, q.1 - cb.1);
        dot += ax * bx + ay * by;
        cross += ax * by - ay * bx;
    }
    let (s, c) = cross.atan2(dot).sin_cos();
    let sq: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| {
            let (ax, ay) = (p.0 - ca.0, p.1 - ca.1);
            let (x, y) = (c * ax - s * ay + cb.0, s * ax + c * ay + cb.1);
            (x - q.0).powi(2) + (y - q.1).powi(2)
        })
        .sum();
    (sq / n).sqrt()
}

fn env_f64(name: &str) -> Option<f64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// The coverage plan's points every ~0.3 m, cut to `limit_m` of plan
/// (0: all), keeping only the points the robot fits at in the true world,
/// joined by shortest collision-free paths there.
fn route_through(world: &World, plan: &[Pose2], radius_m: f64, limit_m: f64) -> Route {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut along = 0.0;
    let mut last: Option<(f64, f64)> = None;
    for p in plan {
        if let Some(l) = last {
            along += (p.x - l.0).hypot(p.y - l.1);
        }
        last = Some((p.x, p.y));
        if limit_m > 0.0 && along > limit_m {
            break;
        }
        let far = pts
            .last()
            .is_none_or(|q: &(f64, f64)| (p.x - q.0).hypot(p.y - q.1) >= 0.3);
        if far && world.disc_is_free(p.x, p.y, radius_m + 0.1) {
            pts.push((p.x, p.y));
        }
    }
    plan_waypoints(world, &pts, radius_m).expect("a route through the plan")
}

/// The demo's mapping stage (and plan) at `seed`.
fn mapping(seed: u64) -> DemoRun {
    let world = conference_room(&ConferenceRoomConfig::default()).expect("the conference room");
    run(
        &world,
        &DemoConfig {
            seed,
            ..DemoConfig::default()
        },
        |_, _, _| {},
    )
    .expect("the demo's mapping stage")
}

fn localise_on_slam_map(demo: &DemoRun, seed: u64, limit_m: f64, cfg: AmclConfig) -> LocRun {
    // Diagnostic: the true world's map instead of the SLAM map.
    let true_map = conference_room(&ConferenceRoomConfig::default())
        .expect("the conference room")
        .grid()
        .clone();
    let map = if std::env::var_os("SWEEPER_LOC_TRUE_MAP").is_some() {
        &true_map
    } else {
        &demo.map
    };
    let true_world = &demo.hidden.world;
    let radius = demo.robot_radius_m;
    let route = route_through(true_world, &demo.plan.poses, radius, limit_m);
    let start_true = route.start_pose();
    let last_true = demo.lap.truth.last().map(|t| t.1).expect("a lap");
    let last_est = demo
        .estimate
        .last()
        .map(|p| p.1)
        .expect("a SLAM trajectory");
    let start_est = start_true.compose(&last_true.between(&last_est));

    let sim_cfg = SimConfig {
        noise: NoiseConfig::preset("kobuki").expect("the kobuki noise"),
        seed: seed.wrapping_add(1),
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(true_world.clone(), sim_cfg, start_true).expect("simulator");
    let offset = sim.sensor_offset();
    let route_m = route.length_m();
    let mut follower = Follower::new(
        route,
        FollowerConfig {
            speed_mps: 0.3,
            ..FollowerConfig::default()
        },
    );
    let mut cfg = AmclConfig {
        initial_std_xy_m: env_f64("SWEEPER_LOC_INITIAL_STD_M").unwrap_or(cfg.initial_std_xy_m),
        ..cfg
    };
    if let Some(b) = env_f64("SWEEPER_LOC_BEAMS") {
        cfg.sensor.max_beams = b as usize;
    }
    if let Some(s) = env_f64("SWEEPER_LOC_SIGMA_M") {
        cfg.sensor.sigma_hit_m = s;
    }
    if let Some(a) = env_f64("SWEEPER_LOC_ODOM_ALPHA") {
        cfg.motion = OdometryMotionConfig {
            alpha1: a,
            alpha2: a,
            alpha3: a,
            alpha4: a,
        };
    }
    let mut amcl = Amcl::new(map, cfg, start_est, sim.odom_pose()).expect("amcl");
    // The trace is of the default filter's run (the one with the refinement).
    let traced = std::env::var("SWEEPER_LOC_TRACE")
        .ok()
        .filter(|_| cfg.refine.enabled);
    let mut trace = traced.map(|p| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(p).expect("trace file"));
        writeln!(
            f,
            "t,tx,ty,tyaw,ex,ey,eyaw,err_m,particles,std_xy,correction_m,hits,oracle,refined"
        )
        .expect("trace");
        f
    });
    let (mut sq, mut sq_settled, mut n_settled, mut sq_yaw, mut max_m, mut max_corr) =
        (0.0, 0.0, 0usize, 0.0, 0.0f64, 0.0f64);
    let mut steps = 0usize;
    let oracle = ScanToMap::new(
        map,
        ScanToMapConfig {
            max_correction_m: 0.5,
            max_correction_rad: 0.3,
            iterations: 30,
            enabled: true,
            behind_walls_inside: true,
            ..cfg.refine
        },
    )
    .expect("matcher");
    let (mut floor_sq, mut floor_n, mut rel_sq) = (0.0, 0usize, 0.0);
    let (mut matched_at, mut truth_at) = (Vec::new(), Vec::new());
    let t_limit = sim.time_s() + 4.0 * route_m / 0.3 + 60.0;
    let mut pose = start_true;
    while !follower.is_done() && sim.time_s() < t_limit {
        let obs = sim.step(follower.command(&pose), DT_S).expect("sim step");
        pose = obs.true_pose;
        let before = amcl.pose(&obs.odom_pose);
        let updated = amcl
            .update(&obs.odom_pose, obs.scan.as_ref(), &offset)
            .expect("amcl update");
        let est = amcl.pose(&obs.odom_pose);
        let corr = if updated { before.distance(&est) } else { 0.0 };
        let hits = obs
            .scan
            .as_ref()
            .map_or(0, |s| (0..s.ranges.len()).filter(|&i| s.is_hit(i)).count());
        let mut oracle_hit = false;
        if let (true, Some(scan)) = (updated, obs.scan.as_ref()) {
            let pts = oracle.robot_points(scan, &offset);
            if let Some(r) = oracle.refine(&pts, &obs.true_pose, 0.5, 0.3) {
                floor_sq += r.pose.distance(&obs.true_pose).powi(2);
                rel_sq += r.pose.distance(&est).powi(2);
                matched_at.push((r.pose.x, r.pose.y));
                truth_at.push((obs.true_pose.x, obs.true_pose.y));
                floor_n += 1;
                oracle_hit = true;
            }
        }
        max_corr = max_corr.max(corr);
        let e = est.distance(&obs.true_pose);
        let ey = sweeper_map::normalize_angle(est.yaw - obs.true_pose.yaw);
        sq += e * e;
        sq_yaw += ey * ey;
        max_m = max_m.max(e);
        if obs.time_s > 10.0 {
            sq_settled += e * e;
            n_settled += 1;
        }
        steps += 1;
        if let Some(f) = trace.as_mut() {
            let s = amcl.estimate();
            let t = obs.true_pose;
            writeln!(
                f,
                "{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{:.4},{:.4},{},{},{}",
                obs.time_s,
                t.x,
                t.y,
                t.yaw,
                est.x,
                est.y,
                est.yaw,
                e,
                s.particles,
                s.std_xy_m,
                corr,
                hits,
                u8::from(oracle_hit),
                u8::from(updated && amcl.refinement().is_some())
            )
            .expect("trace");
        }
    }
    assert!(follower.is_done(), "the route was not driven to its end");
    let slam_poses: Vec<Pose2> = demo.estimate.iter().map(|p| p.1).collect();
    let truth_at_scans: Vec<Pose2> = demo
        .slam_recording
        .frames
        .iter()
        .filter_map(|f| f.true_pose)
        .collect();
    let n = steps.max(1) as f64;
    LocRun {
        slam_ate_rmse_m: trajectory_error(&slam_poses, &truth_at_scans).rmse_m,
        start_error_m: start_est.distance(&start_true),
        route_m,
        steps,
        updates: amcl.updates(),
        rmse_m: (sq / n).sqrt(),
        max_m,
        settled_rmse_m: (sq_settled / n_settled.max(1) as f64).sqrt(),
        yaw_rmse_rad: (sq_yaw / n).sqrt(),
        max_correction_m: max_corr,
        map_floor_rmse_m: (floor_sq / floor_n.max(1) as f64).sqrt(),
        map_floor_matches: floor_n,
        against_map_rmse_m: (rel_sq / floor_n.max(1) as f64).sqrt(),
        map_floor_aligned_rmse_m: aligned_rmse(&matched_at, &truth_at),
    }
}

#[test]
fn amcl_tracks_the_cleaning_route_on_the_slam_map() {
    let seed = env_f64("SWEEPER_LOC_SEED").map_or(1, |s| s as u64);
    let limit = env_f64("SWEEPER_LOC_ROUTE_M").unwrap_or(ROUTE_M);
    let demo = mapping(seed);
    eprintln!("hidden obstacles: {:?}", demo.hidden.obstacles);
    let r = localise_on_slam_map(&demo, seed, limit, AmclConfig::default());
    eprintln!("seed {seed} (issue target {ISSUE_TARGET_RMSE_M} m): {r:#?}");
    let mut plain = AmclConfig::default();
    plain.refine.enabled = false;
    let p = localise_on_slam_map(&demo, seed, limit, plain);
    eprintln!(
        "seed {seed}, without the scan-to-map refinement: rmse {:.4} m, max {:.4} m",
        p.rmse_m, p.max_m
    );
    assert!(r.steps > 1000 && r.updates > 50, "{r:?}");
    assert!(
        r.rmse_m <= RMSE_BOUND_M,
        "localisation RMSE {:.3} m over the bound {RMSE_BOUND_M} m",
        r.rmse_m
    );
    assert!(
        r.max_m <= MAX_ERROR_M,
        "localisation max error {:.3} m over {MAX_ERROR_M} m",
        r.max_m
    );
    assert!(
        r.rmse_m <= REFINED_VS_AMCL * p.rmse_m,
        "the refinement ({:.3} m) costs too much against amcl alone ({:.3} m)",
        r.rmse_m,
        p.rmse_m
    );
}

/// The closed loop, for diagnosis: the default demo with cleaning at
/// `SWEEPER_LOC_SEED` (default 1), the localisation error over the run
/// (the navigator's estimate against the truth at each control step) in
/// 60 s windows, and the first moments it exceeds 0.3 m and 1 m;
/// `SWEEPER_LOC_TRACE=FILE` writes `t,tx,ty,tyaw,ex,ey,eyaw,err_m`.
/// `cargo test --release -p sweeper-mission --test localisation_on_slam_map -- --ignored --nocapture`
#[test]
#[ignore = "diagnostic: minutes of CPU"]
fn diagnostic_closed_loop_localisation() {
    let seed = env_f64("SWEEPER_LOC_SEED").map_or(1, |s| s as u64);
    let world = conference_room(&ConferenceRoomConfig::default()).expect("the conference room");
    let demo = run(
        &world,
        &DemoConfig {
            seed,
            clean: true,
            ..DemoConfig::default()
        },
        |_, _, _| {},
    )
    .expect("the demo");
    let clean = demo.clean.as_ref().expect("the demo cleans");
    let mut trace = std::env::var("SWEEPER_LOC_TRACE").ok().map(|p| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(p).expect("trace file"));
        writeln!(f, "t,tx,ty,tyaw,ex,ey,eyaw,err_m").expect("trace");
        f
    });
    let (mut window, mut sq, mut n) = (0usize, 0.0, 0usize);
    let (mut first_03, mut first_1) = (None, None);
    for ((t, truth), (_, est)) in clean.truth.iter().zip(&clean.estimate) {
        let e = est.distance(truth);
        if e > 0.3 && first_03.is_none() {
            first_03 = Some((*t, *truth, *est));
        }
        if e > 1.0 && first_1.is_none() {
            first_1 = Some((*t, *truth, *est));
        }
        let w = (*t / 60.0) as usize;
        if w != window && n > 0 {
            eprintln!(
                "{:5.0} s: rmse {:.3} m",
                window as f64 * 60.0,
                (sq / n as f64).sqrt()
            );
            (sq, n) = (0.0, 0);
        }
        window = w;
        sq += e * e;
        n += 1;
        if let Some(f) = trace.as_mut() {
            writeln!(
                f,
                "{t:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{e:.4}",
                truth.x, truth.y, truth.yaw, est.x, est.y, est.yaw
            )
            .expect("trace");
        }
    }
    eprintln!(
        "seed {seed}: rmse {:.3} m, max {:.3} m, coverage {:.3}; first > 0.3 m: {first_03:?}; first > 1 m: {first_1:?}",
        clean.localisation_rmse_m, clean.localisation_max_error_m, clean.coverage_executed
    );
}
