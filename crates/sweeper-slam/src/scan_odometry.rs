//! Scan-matched odometry, one scan at a time: the local SLAM in front of
//! the particle filter (Cartographer's local trajectory builder plays this
//! part), kept apart from loop closure.
//!
//! Each scan is matched against a submap of the `ODOM_SCANS` scans before
//! its keyframe, at their matched poses, from the wheel odometry's
//! increment; the matched pose replaces the odometry where the match scores
//! `loopLocalMinScore` or more, and the wheel increment carries it
//! otherwise. Poses are in the odometry's frame (the first scan keeps its
//! odometry pose). The filter then samples its motion model around these
//! increments, as GMapping is often run on a laser scan matcher's odometry:
//! wheel odometry that slips in a turn otherwise leaves the filter's
//! matcher at the next update to recover a heading error it may not capture
//! (FR079).

use std::collections::VecDeque;

use sweeper_map::{normalize_angle, Pose2};
use sweeper_sense::LaserScan;

use crate::config::SlamConfig;
use crate::loop_closure::LoopClosureConfig;
use crate::scan_matching::branch_and_bound::{best_match, Window};
use crate::scan_matching::likelihood_grid::{submap_grid, Pyramid};
use crate::scan_matching::point_cloud::NodeCloud;

/// Scans in the submap each scan is matched against.
const ODOM_SCANS: usize = 3;

/// The incremental scan matcher; [`ScanOdometry::push`] takes scans in time
/// order and returns each one's matched pose.
pub struct ScanOdometry {
    /// `loopLocalMinScore`, `loopSigma`, the grid resolution and the
    /// endpoint range and thinning: shared with the back end.
    lc: LoopClosureConfig,
    /// Motion noise (`srr`…`stt`): sizes the search window.
    motion: crate::motion::MotionModel,
    max_range_m: f64,
    /// The last `ODOM_SCANS` scans: matched pose and cloud.
    recent: VecDeque<(Pose2, NodeCloud)>,
    /// The previous scan's wheel odometry pose.
    last_odom: Option<Pose2>,
    /// The submap and the pose it was built at (rebuilt once the robot left
    /// that pose by 0.25 m or 0.15 rad: a keyframe, not every scan).
    key: Option<(Pose2, Option<Pyramid>)>,
}

// The search window: ±3σ of the motion model for the increment, at least
// ±0.2 m / ±0.1 rad; an increment whose 3σ exceeds ±0.5 m / ±0.3 rad (scans
// a metre apart, as in the 910-scan Intel log) keeps the wheel increment,
// since three scans cannot vouch for a match that far off.
const MIN_XY_M: f64 = 0.2;
const MIN_YAW_RAD: f64 = 0.1;
const MAX_XY_M: f64 = 0.5;
const MAX_YAW_RAD: f64 = 0.3;

impl ScanOdometry {
    pub fn new(slam: &SlamConfig) -> ScanOdometry {
        ScanOdometry {
            lc: slam.loop_closure.clone(),
            motion: slam.motion,
            max_range_m: slam.loop_closure.max_range_m.min(slam.max_urange_m),
            recent: VecDeque::with_capacity(ODOM_SCANS + 1),
            last_odom: None,
            key: None,
        }
    }

    fn window(&self, inc: &Pose2) -> Option<Window> {
        let m = &self.motion;
        let (d, t) = (inc.x.hypot(inc.y), inc.yaw.abs());
        let xy = (3.0 * (m.srr * d + m.str * t)).max(MIN_XY_M);
        let yaw = (3.0 * (m.stt * t + m.srt * d)).max(MIN_YAW_RAD);
        (xy <= MAX_XY_M && yaw <= MAX_YAW_RAD).then_some(Window {
            xy_m: xy,
            yaw_rad: yaw,
            yaw_step_rad: 0.01,
            min_score: self.lc.local_min_score,
        })
    }

    /// The matched pose of the next scan, taken from `laser_offset` on the
    /// robot with wheel odometry `odom`.
    pub fn push(&mut self, scan: &LaserScan, laser_offset: &Pose2, odom: Pose2) -> Pose2 {
        let cloud = NodeCloud::from_scan(scan, laser_offset, self.max_range_m, self.lc.voxel_m);
        let pose = match (self.last_odom, self.recent.back()) {
            (Some(last_odom), Some(&(prev, _))) => {
                let inc = last_odom.between(&odom);
                let guess = prev.compose(&inc);
                // Standing still: nothing to correct (and no jitter added).
                let still = inc.x.hypot(inc.y) < 0.005 && inc.yaw.abs() < 0.005;
                let stale = self.key.as_ref().is_none_or(|(k, _)| {
                    k.distance(&guess) >= 0.25 || normalize_angle(k.yaw - guess.yaw).abs() >= 0.15
                });
                if stale {
                    let grid = submap_grid(
                        self.recent.iter().map(|(p, c)| (*p, c)),
                        self.lc.resolution_m,
                        self.lc.sigma_m,
                        0.5 + MAX_XY_M,
                        MIN_XY_M,
                    );
                    self.key = Some((prev, grid));
                }
                let matched = match (&self.key, self.window(&inc)) {
                    (Some((_, Some(g))), Some(w)) if cloud.pts.len() >= 20 && !still => {
                        best_match(g, &cloud.pts, &[guess], &w)
                    }
                    _ => None,
                };
                matched.map_or(guess, |(p, _)| p)
            }
            _ => odom,
        };
        self.last_odom = Some(odom);
        if self.recent.len() == ODOM_SCANS {
            self.recent.pop_front();
        }
        self.recent.push_back((pose, cloud));
        pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_world::{cast, heading_biased, ring_lap, ring_world};

    #[test]
    fn scan_odometry_removes_a_heading_bias() {
        let world = ring_world();
        let truth = ring_lap(0.1);
        let scans: Vec<LaserScan> = truth.iter().map(|p| cast(&world, p)).collect();
        // Wheel odometry turning 0.02 rad too much per metre.
        let odom = heading_biased(&truth, 0.02);
        let mut so = ScanOdometry::new(&SlamConfig::default());
        let matched: Vec<Pose2> = scans
            .iter()
            .zip(&odom)
            .map(|(s, o)| so.push(s, &Pose2::IDENTITY, *o))
            .collect();
        assert_eq!(matched.len(), truth.len());
        let end = truth.len() - 1;
        let yaw_err = |p: &Pose2| normalize_angle(p.yaw - truth[end].yaw).abs();
        // About 0.6 rad of bias over the 30 m lap; the matched chain keeps
        // a small fraction of it.
        assert!(yaw_err(&odom[end]) > 0.5, "{}", yaw_err(&odom[end]));
        assert!(yaw_err(&matched[end]) < 0.05, "{}", yaw_err(&matched[end]));
        assert!(
            matched[end].distance(&truth[end]) < 0.3,
            "{:?}",
            matched[end]
        );
    }
}
