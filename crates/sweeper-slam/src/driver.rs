//! Running SLAM over a whole recording (through the online API), and
//! writing the corrected log.

use sweeper_log::{Frame, Recording};
use sweeper_map::Pose2;

use crate::config::SlamConfig;
use crate::error::SlamError;
use crate::online::{OnlineSlam, SlamResult};
use crate::trajectory::Trajectory;

/// Where a run stands after a scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanProgress {
    /// The scan's pose as [`OnlineSlam::push_scan`] returned it.
    pub pose: Pose2,
    /// N_eff after the last filter update.
    pub n_eff: f64,
}

/// Runs SLAM over every scan frame of a recording through the online API
/// ([`OnlineSlam`]: each frame's odometry, then its scan); `progress` is
/// called after each scan with (scans done, scans total, the scan's
/// [`ScanProgress`]). The result is what feeding the same messages to an
/// [`OnlineSlam`] by hand gives.
pub fn run_recording(
    rec: &Recording,
    cfg: &SlamConfig,
    seed: u64,
    mut progress: impl FnMut(usize, usize, &ScanProgress),
) -> Result<SlamResult, SlamError> {
    run_recording_observed(rec, cfg, seed, |step| {
        progress(step.done, step.total, &step.progress)
    })
}

/// One scan of [`run_recording_observed`], just pushed.
pub struct ScanStep<'a> {
    /// Scans done (this one included) and scans in the recording.
    pub done: usize,
    pub total: usize,
    /// The frame the scan came from.
    pub frame: &'a Frame,
    /// The filter after the scan (for its map as it grows, say).
    pub slam: &'a OnlineSlam,
    /// The scan's pose and N_eff.
    pub progress: ScanProgress,
}

/// [`run_recording`], with `observe` given the filter itself after each
/// scan ([`ScanStep`]), for callers that keep more than the progress (the
/// map as it grows, as slam_gmapping republishes it).
pub fn run_recording_observed(
    rec: &Recording,
    cfg: &SlamConfig,
    seed: u64,
    mut observe: impl FnMut(&ScanStep<'_>),
) -> Result<SlamResult, SlamError> {
    let total = rec.scan_count();
    let mut slam = OnlineSlam::new(cfg.clone(), seed);
    let mut done = 0;
    for f in rec.scans() {
        let Some(scan) = f.scan.as_ref() else {
            continue;
        };
        slam.set_laser_offset(f.laser_offset);
        slam.push_odometry(f.time_s, f.odom)?;
        let pose = slam.push_scan(f.time_s, scan)?;
        done += 1;
        let progress = ScanProgress {
            pose,
            n_eff: slam.n_eff(),
        };
        observe(&ScanStep {
            done,
            total,
            frame: f,
            slam: &slam,
            progress,
        });
    }
    Ok(slam.finish())
}

/// [`run_recording`] on a pool of `threads` workers (None: all cores).
pub fn run_recording_threads(
    rec: &Recording,
    cfg: &SlamConfig,
    seed: u64,
    threads: Option<usize>,
    progress: impl FnMut(usize, usize, &ScanProgress) + Send,
) -> Result<SlamResult, SlamError> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(t.max(1));
    }
    let pool = b
        .build()
        .map_err(|e| SlamError::Input(format!("cannot start worker threads: {e}")))?;
    pool.install(|| run_recording(rec, cfg, seed, progress))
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
