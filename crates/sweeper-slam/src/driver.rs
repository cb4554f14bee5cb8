//! Running the filter over a whole recording, and writing the corrected log.

use sweeper_log::{Frame, Recording};
use sweeper_map::OccupancyGrid;

use crate::config::SlamConfig;
use crate::error::SlamError;
use crate::filter::{ParticleFilter, SlamFrame, SlamStats, StepInfo};
use crate::loop_closure::{close_loops, scan_odometry, wide_enough, LoopClosureStats, ScanRef};
use crate::trajectory::Trajectory;

/// What a run produces.
pub struct SlamOutput {
    /// The best particle's trajectory, one pose per input scan (optimised by
    /// the loop-closure back end when `cfg.loop_closure.enabled`).
    pub trajectory: Trajectory,
    /// The best particle's map (rebuilt from the optimised poses when the
    /// back end ran).
    pub map: Option<OccupancyGrid>,
    pub stats: SlamStats,
    /// What the loop-closure back end did, when it ran.
    pub loop_closure: Option<LoopClosureStats>,
    /// Distinct map tiles at the end and their bytes.
    pub map_tiles: (usize, usize),
    /// Wall-clock seconds spent on scan-matched odometry, when it ran.
    pub scan_odometry_s: Option<f64>,
}

/// Runs the filter over every frame with a scan; `progress` is called after
/// each scan with (scans done, scans total, step info).
pub fn run_recording(
    rec: &Recording,
    cfg: &SlamConfig,
    seed: u64,
    mut progress: impl FnMut(usize, usize, &StepInfo),
) -> SlamOutput {
    let total = rec.scan_count();
    let mut pf = ParticleFilter::new(cfg.clone(), seed);
    let mut done = 0;
    let mut updates = Vec::new();
    let refs = || -> Vec<ScanRef> {
        rec.scans()
            .filter_map(|f| {
                f.scan.as_ref().map(|scan| ScanRef {
                    scan,
                    laser_offset: f.laser_offset,
                    odom: f.odom,
                })
            })
            .collect()
    };
    // Scan-matched odometry, on wide scans only (as the back end).
    let t0 = std::time::Instant::now();
    let odom: Option<Vec<sweeper_map::Pose2>> = if cfg.scan_odometry {
        let scans = refs();
        wide_enough(&scans, &cfg.loop_closure)
            .then(|| scan_odometry(&scans, cfg, &cfg.loop_closure))
    } else {
        None
    };
    let scan_odometry_s = odom.as_ref().map(|_| t0.elapsed().as_secs_f64());
    for f in rec.frames.iter() {
        let Some(scan) = f.scan.as_ref() else {
            continue;
        };
        let info = pf.process(&SlamFrame {
            time_s: f.time_s,
            odom: odom
                .as_ref()
                .and_then(|o| o.get(done).copied())
                .unwrap_or(f.odom),
            scan,
            laser_offset: f.laser_offset,
        });
        if info.updated {
            updates.push(done);
        }
        done += 1;
        progress(done, total, &info);
    }
    let trajectory = pf.best_trajectory();
    if cfg.loop_closure.enabled {
        let mut scans = refs();
        if let Some(o) = &odom {
            for (s, p) in scans.iter_mut().zip(o) {
                s.odom = *p;
            }
        }
        // Narrow views (depth-camera pseudo-scans) keep the filter's result.
        if wide_enough(&scans, &cfg.loop_closure) {
            let r = close_loops(&scans, &trajectory, &updates, cfg, &cfg.loop_closure);
            return SlamOutput {
                trajectory: r.trajectory,
                map: r.map,
                stats: pf.stats(),
                loop_closure: Some(r.stats),
                map_tiles: pf.map_memory(),
                scan_odometry_s,
            };
        }
    }
    SlamOutput {
        trajectory,
        map: pf.best_map(),
        stats: pf.stats(),
        loop_closure: None,
        map_tiles: pf.map_memory(),
        scan_odometry_s,
    }
}

/// [`run_recording`] on a pool of `threads` workers (None: all cores).
pub fn run_recording_threads(
    rec: &Recording,
    cfg: &SlamConfig,
    seed: u64,
    threads: Option<usize>,
    progress: impl FnMut(usize, usize, &StepInfo) + Send,
) -> Result<SlamOutput, SlamError> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(t.max(1));
    }
    let pool = b
        .build()
        .map_err(|e| SlamError::Input(format!("cannot start worker threads: {e}")))?;
    Ok(pool.install(|| run_recording(rec, cfg, seed, progress)))
}

/// The input recording with every scan frame's pose replaced by the corrected
/// one, in both pose triples (as GMapping's gfs2log writes); frames without a
/// scan are dropped. `trajectory` must be the output of [`run_recording`] on
/// `rec` (one pose per scan, in order).
pub fn corrected_recording(rec: &Recording, trajectory: &Trajectory) -> Recording {
    let mut out = Recording {
        params: rec.params.clone(),
        ..Recording::default()
    };
    for (f, p) in rec.scans().zip(&trajectory.poses) {
        out.frames.push(Frame {
            odom: p.pose,
            laser_offset: sweeper_map::Pose2::IDENTITY,
            ..f.clone()
        });
    }
    out
}

/// The laser's trajectory: each scan's corrected robot pose composed with
/// its laser offset (`robot_frontlaser_offset`). This is the pose CARMEN logs
/// keep in the first FLASER triple and the one Kümmerle's relation files
/// describe (on FR079, whose laser sits 0.04 m ahead, scoring the robot
/// centre instead adds about 0.02 m of error; on logs without an offset the
/// two are the same). `trajectory` must be the output of [`run_recording`].
pub fn laser_trajectory(rec: &Recording, trajectory: &Trajectory) -> Trajectory {
    let mut out = Trajectory::new();
    for (f, p) in rec.scans().zip(&trajectory.poses) {
        out.push(p.time_s, p.pose.compose(&f.laser_offset));
    }
    out
}
