//! The demo as a ROS 2 recording (`demo.mcap`), so a whole run can be
//! scrubbed through in Foxglove or replayed with `ros2 bag play`.
//!
//! SLAM runs through the online API ([`slam_with_map_updates`]) so the map
//! can be kept as it grows, every [`MAP_UPDATE_INTERVAL_S`] of log time, as
//! slam_gmapping republishes it. [`write_demo_mcap`] writes, through
//! [`RosWriter`], on the conventional topics and with the simulator's stamps:
//!
//! - the mapping lap: `/odom` for every odometry frame, `/scan` for every
//!   Kinect scan (in `camera_depth_frame`), `/tf` map → odom → base_link at
//!   each scan (map → odom is the SLAM correction at the last scan SLAM was
//!   given), and base_link → camera_depth_frame once on `/tf_static`;
//! - `/map` at each map update, and the final SLAM map (the saved PGM) at
//!   the lap's last scan;
//! - `/plan`: the A* leg's path at the end of the lap, then the A* way home
//!   when the coverage plan is made; `/coverage_plan` then too;
//! - `/trajectory`: the robot's own pose estimate while it drives the A* leg
//!   and the cleaning run, republished every [`TRAJECTORY_INTERVAL_S`]. Each
//!   drive runs in a simulator of its own whose clock starts again, so their
//!   stamps are laid end to end after the lap's.

use crate::demo::DemoRun;
use std::path::Path;
use sweeper_log::write::RosWriter;
use sweeper_log::{LogError, Recording};
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_slam::driver::run_recording_observed;
use sweeper_slam::{SlamConfig, SlamError, SlamResult};

/// slam_gmapping's `map_update_interval` default (5 s): how often the map
/// is republished while it grows.
pub const MAP_UPDATE_INTERVAL_S: f64 = 5.0;

/// The longest the robot's `/trajectory` goes unpublished while it moves
/// (as the map, 5 s of sim time). The path is the whole drive so far, so
/// it is thinned: a pose is kept when the robot has moved
/// [`TRAJECTORY_STEP_M`] or turned [`TRAJECTORY_STEP_RAD`] since the last
/// one kept, and a path that has not changed is not republished; the file
/// then grows with the distance driven, not with the time spent.
pub const TRAJECTORY_INTERVAL_S: f64 = MAP_UPDATE_INTERVAL_S;
/// 0.1 m, two map cells at the SLAM map's 5 cm.
pub const TRAJECTORY_STEP_M: f64 = 0.1;
/// 0.2 rad (about 11°).
pub const TRAJECTORY_STEP_RAD: f64 = 0.2;

/// SLAM on `rec` ([`sweeper_slam::driver::run_recording_observed`]), also
/// keeping the map every `map_update_interval_s` of log time when it is
/// `Some` (never at the last scan: the final map is the result's).
pub fn slam_with_map_updates(
    rec: &Recording,
    cfg: &SlamConfig,
    seed: u64,
    map_update_interval_s: Option<f64>,
    mut progress: impl FnMut(usize, usize),
) -> Result<(SlamResult, Vec<(f64, OccupancyGrid)>), SlamError> {
    let mut updates = Vec::new();
    let mut last_update: Option<f64> = None;
    let result = run_recording_observed(rec, cfg, seed, |step| {
        let t = step.frame.time_s;
        if let Some(every) = map_update_interval_s {
            let due = last_update.is_none_or(|l| t - l >= every);
            if due && step.done < step.total {
                if let Some(m) = step.slam.map() {
                    updates.push((t, m));
                    last_update = Some(t);
                }
            }
        }
        progress(step.done, step.total);
    })?;
    Ok((result, updates))
}

/// Headings along a polyline (each point faces the next; the last keeps the
/// one before).
fn poses_along(points: &[(f64, f64)]) -> Vec<Pose2> {
    let mut yaw = 0.0;
    (0..points.len())
        .map(|i| {
            let (x, y) = points[i];
            if let Some(&(nx, ny)) = points.get(i + 1) {
                if (nx, ny) != (x, y) {
                    yaw = (ny - y).atan2(nx - x);
                }
            }
            Pose2::new(x, y, yaw)
        })
        .collect()
}

/// The robot's estimated path after the lap, republished on `/trajectory`.
#[derive(Default)]
struct DrivenPath {
    kept: Vec<(f64, Pose2)>,
    last_published: Option<f64>,
    /// A pose was kept since the last publication.
    changed: bool,
}

impl DrivenPath {
    /// Appends a drive (`poses` on its own clock) starting at `t0`; returns
    /// when it ended.
    fn drive(
        &mut self,
        w: &mut RosWriter,
        frame: &str,
        poses: &[(f64, Pose2)],
        t0: f64,
    ) -> Result<f64, LogError> {
        let Some(&(first, _)) = poses.first() else {
            return Ok(t0);
        };
        let n = poses.len();
        let mut t_end = t0;
        for (i, &(t, p)) in poses.iter().enumerate() {
            let t = t0 + (t - first);
            let last = i + 1 == n;
            let moved = self.kept.last().is_none_or(|k| {
                (p.x - k.1.x).hypot(p.y - k.1.y) >= TRAJECTORY_STEP_M
                    || sweeper_map::normalize_angle(p.yaw - k.1.yaw).abs() >= TRAJECTORY_STEP_RAD
            });
            if moved || (last && self.kept.last().is_some_and(|k| k.1 != p)) {
                self.kept.push((t, p));
                self.changed = true;
            }
            let due = self
                .last_published
                .is_none_or(|l| t - l >= TRAJECTORY_INTERVAL_S);
            if self.changed && (due || last) {
                self.last_published = Some(t);
                self.changed = false;
                w.path("/trajectory", t, frame, &self.kept)?;
            }
            t_end = t;
        }
        Ok(t_end)
    }
}

/// Writes `run` as an MCAP file at `path` (see the module docs).
pub fn write_demo_mcap(path: &Path, run: &DemoRun) -> Result<(), LogError> {
    let mut w = RosWriter::create(path)?;
    let fr = w.frames.clone();
    let lap = &run.lap.recording;
    let sensor = &fr.camera;
    if let Some(f) = lap.scans().next() {
        w.tf_static(
            lap.frames.first().map_or(f.time_s, |g| g.time_s),
            &[(&fr.base, sensor, f.laser_offset)],
        )?;
    }
    // The SLAM estimate at the scans it was given, in time order.
    let mut est = run.estimate.iter().peekable();
    let mut map_to_odom: Option<Pose2> = None;
    let mut t_end = lap.frames.last().map_or(0.0, |f| f.time_s);
    for f in &lap.frames {
        w.odometry("/odom", f.time_s, &f.odom)?;
        let Some(scan) = &f.scan else {
            continue;
        };
        while let Some(&&(t, pose)) = est.peek() {
            if t > f.time_s {
                break;
            }
            map_to_odom = Some(pose.compose(&f.odom.inverse()));
            est.next();
        }
        let m2o = map_to_odom.unwrap_or(Pose2::IDENTITY);
        w.tf(
            f.time_s,
            &[(&fr.map, &fr.odom, m2o), (&fr.odom, &fr.base, f.odom)],
        )?;
        w.scan("/scan", f.time_s, sensor, scan)?;
        t_end = f.time_s;
    }
    for (t, grid) in &run.map_updates {
        w.map("/map", *t, grid)?;
    }
    // Map updates are never taken at the last scan: the final map follows.
    let t_lap = t_end;
    w.map("/map", t_lap, &run.map)?;
    let at = |t: f64, poses: Vec<Pose2>| -> Vec<(f64, Pose2)> {
        poses.into_iter().map(|p| (t, p)).collect()
    };
    // After the lap the robot drives: the A* leg, then the cleaning run, each
    // in a simulator of its own whose clock starts again; their stamps are
    // laid end to end after the lap.
    let mut path = DrivenPath::default();
    let mut t = t_lap;
    if !run.astar.path.is_empty() {
        w.path("/plan", t, &fr.map, &at(t, poses_along(&run.astar.path)))?;
    }
    t = path.drive(&mut w, &fr.map, &run.astar.estimate, t)?;
    w.path("/coverage_plan", t, &fr.map, &at(t, run.plan.poses.clone()))?;
    w.path("/plan", t, &fr.map, &at(t, poses_along(&run.home)))?;
    if let Some(clean) = &run.clean {
        path.drive(&mut w, &fr.map, &clean.estimate, t)?;
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sweeper_log::msg::Stamp;
    use sweeper_log::source::{visit, Format, Topic, Visitor};
    use sweeper_log::wire::Flavor;

    /// Messages per topic name.
    #[derive(Default)]
    struct Count(Vec<(String, usize)>);

    impl Visitor for Count {
        fn topic(&mut self, _: usize, t: &Topic) -> Result<(), LogError> {
            self.0.push((t.name.clone(), 0));
            Ok(())
        }
        fn message(&mut self, id: usize, _: Stamp, _: Flavor, _: &[u8]) -> Result<(), LogError> {
            self.0[id].1 += 1;
            Ok(())
        }
    }

    #[test]
    fn a_robot_standing_still_republishes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.mcap");
        let mut w = RosWriter::create(&p).unwrap();
        // 100 s standing, then 10 s driving 1 m, at 10 Hz.
        let mut poses: Vec<(f64, Pose2)> = (0..1000)
            .map(|i| (i as f64 * 0.1, Pose2::new(0.0, 0.0, 0.0)))
            .collect();
        poses.extend((1..=100).map(|i| {
            (
                100.0 + i as f64 * 0.1,
                Pose2::new(0.01 * i as f64, 0.0, 0.0),
            )
        }));
        let mut path = DrivenPath::default();
        let end = path.drive(&mut w, "map", &poses, 50.0).unwrap();
        assert_eq!(end, 50.0 + 110.0);
        // The first pose, then one per 0.1 m.
        assert_eq!(path.kept.len(), 11);
        w.finish().unwrap();
        let mut c = Count::default();
        visit(&p, Format::Mcap, &mut c).unwrap();
        // At the start (50 s), nothing while standing, then on the first
        // 0.1 m (151 s), 5 s later (156 s) and at the end (160 s).
        assert_eq!(c.0, vec![("/trajectory".to_string(), 4)]);
    }

    #[test]
    fn poses_along_a_path_face_the_next_point() {
        let p = poses_along(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (1.0, 1.0)]);
        assert_eq!(p.len(), 4);
        assert_eq!(p[0].yaw, 0.0);
        assert!((p[1].yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(p[3].yaw, p[2].yaw);
    }
}
