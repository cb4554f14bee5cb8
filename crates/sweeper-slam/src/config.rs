//! Filter parameters. Defaults are GMapping's ROS defaults (slam_gmapping
//! wiki / openslam_gmapping) where GMapping has the parameter; ours are
//! marked. `set` takes GMapping's parameter names, so `--param srr=0.05`
//! means what it means in a GMapping launch file.

use crate::error::SlamError;
use crate::matcher::MatcherConfig;
use crate::motion::MotionModel;
use crate::tiled_map::LogOddsModel;

/// Everything the particle filter can be told.
#[derive(Debug, Clone, PartialEq)]
pub struct SlamConfig {
    /// `particles` (30).
    pub particles: usize,
    /// `delta` (0.05 m): map resolution.
    pub resolution_m: f64,
    /// `linearUpdate` (1.0 m): travel that triggers a filter update.
    pub linear_update_m: f64,
    /// `angularUpdate` (0.5 rad): rotation that triggers a filter update.
    pub angular_update_rad: f64,
    /// `resampleThreshold` (0.5): resample when N_eff < threshold·N.
    pub resample_threshold: f64,
    /// `ogain` (3.0): weights use `exp(l/(ogain·N))`, smoothing the likelihood.
    pub ogain: f64,
    /// `maxUrange` (80 m): beams are cropped to this range.
    pub max_urange_m: f64,
    /// `maxRange` (GMapping: the sensor's maximum). Readings at or beyond the
    /// scan's `range_max` or this are max-range readings.
    pub max_range_m: f64,
    /// Ours (3 m): how far a max-range reading clears space (GMapping drops them).
    pub no_return_free_m: f64,
    /// `minimumScore` (0): matches scoring below this fall back to odometry.
    pub minimum_score: f64,
    /// Motion noise (`srr`, `srt`, `str`, `stt`).
    pub motion: MotionModel,
    /// Scan matcher (`sigma`, `kernelSize`, `lstep`, `astep`, `iterations`, `lsigma`).
    pub matcher: MatcherConfig,
    /// Ray-casting log-odds increments.
    pub log_odds: LogOddsModel,
    /// Ours (false, as GMapping): scan-match every scan against the map
    /// between updates too. Off by default: with scan-matched odometry the
    /// poses between updates are already matched (scan to scan), and
    /// matching every scan with every particle multiplies the filter's cost
    /// by the scans per update (about 12 on the full Intel log).
    pub track_every_scan: bool,
    /// Ours (0 m, 0 rad = every scan): with `track_every_scan`, a scan
    /// between updates is matched only once the robot has moved
    /// `track_linear_m` or turned `track_angular_rad` since the last
    /// match; the scans in between are carried by odometry from it.
    pub track_linear_m: f64,
    pub track_angular_rad: f64,
    /// Ours (true): feed the filter scan-matched odometry
    /// ([`crate::loop_closure::scan_odometry`]) instead of the wheel
    /// odometry, on scans spanning at least the back end's `loopMinFov`
    /// (narrower ones, a Kinect's, keep the wheel odometry). On FR079 with
    /// poses between updates carried by the wheel odometry the filter
    /// bends the building by tens of degrees (4.0 m mean error even with
    /// loop closure); with scan-matched odometry 0.050 m.
    pub scan_odometry: bool,
    /// Output map: occupied above this probability (map_server's
    /// occupied_thresh 0.65).
    pub occupied_thresh: f64,
    /// Output map: free below this probability (map_server's free_thresh 0.196).
    pub free_thresh: f64,
    /// Loop-closure back end (ours; see [`crate::loop_closure`]), set with
    /// the `loop…` names of [`crate::loop_closure::LOOP_PARAM_NAMES`].
    pub loop_closure: crate::loop_closure::LoopClosureConfig,
}

impl Default for SlamConfig {
    fn default() -> Self {
        SlamConfig {
            particles: 30,
            resolution_m: 0.05,
            linear_update_m: 1.0,
            angular_update_rad: 0.5,
            resample_threshold: 0.5,
            ogain: 3.0,
            max_urange_m: 80.0,
            max_range_m: f64::INFINITY,
            no_return_free_m: 3.0,
            minimum_score: 0.0,
            motion: MotionModel::default(),
            matcher: MatcherConfig::default(),
            log_odds: LogOddsModel::default(),
            track_every_scan: false,
            track_linear_m: 0.0,
            track_angular_rad: 0.0,
            scan_odometry: true,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            loop_closure: Default::default(),
        }
    }
}

/// Names accepted by [`SlamConfig::set`].
pub const PARAM_NAMES: &[&str] = &[
    "particles",
    "delta",
    "linearUpdate",
    "angularUpdate",
    "resampleThreshold",
    "ogain",
    "maxUrange",
    "maxRange",
    "noReturnFree",
    "minimumScore",
    "srr",
    "srt",
    "str",
    "stt",
    "sigma",
    "kernelSize",
    "lstep",
    "astep",
    "iterations",
    "lsigma",
    "refineIterations",
    "beamSkip",
    "coarseIterations",
    "coarseKernel",
    "pointToLine",
    "refineSigma",
    "lineMinRatio",
    "lineMinFov",
    "occLogOdds",
    "hitLogOdds",
    "missLogOdds",
    "clampLogOdds",
    "noReturnStop",
    "trackEveryScan",
    "trackLinear",
    "trackAngular",
    "scanOdometry",
    "occupiedThresh",
    "freeThresh",
];

/// One `name=value` parameter, parsed into what its name asks for; every
/// failure is the same one-line error naming the pair (shared by
/// [`SlamConfig::set`] and the loop-closure parameters).
pub(crate) struct ParamValue<'a> {
    pub key: &'a str,
    pub value: &'a str,
}

impl ParamValue<'_> {
    pub fn bad(&self) -> SlamError {
        SlamError::Param(format!("{}={}: not a valid value", self.key, self.value))
    }
    /// A number: finite, or also ±∞ when `allow_inf`.
    pub fn number(&self, allow_inf: bool) -> Result<f64, SlamError> {
        self.value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() || (allow_inf && !v.is_nan()))
            .ok_or_else(|| self.bad())
    }
    /// A number > 0.
    pub fn positive(&self, allow_inf: bool) -> Result<f64, SlamError> {
        self.number(allow_inf)
            .and_then(|v| if v > 0.0 { Ok(v) } else { Err(self.bad()) })
    }
    /// A finite number >= 0.
    pub fn non_negative(&self) -> Result<f64, SlamError> {
        self.number(false)
            .and_then(|v| if v >= 0.0 { Ok(v) } else { Err(self.bad()) })
    }
    /// A whole number >= 0.
    pub fn count(&self) -> Result<usize, SlamError> {
        self.value.trim().parse::<usize>().map_err(|_| self.bad())
    }
    /// 1/true or 0/false.
    pub fn flag(&self) -> Result<bool, SlamError> {
        match self.value.trim() {
            "1" | "true" => Ok(true),
            "0" | "false" => Ok(false),
            _ => Err(self.bad()),
        }
    }
}

impl SlamConfig {
    /// The TurtleBot profile: a Kobuki base with a Kinect v1 whose depth
    /// image is turned into a 640-beam, 57° pseudo-scan (the floor-cleaning
    /// robot `sweeper demo` simulates). GMapping's defaults, changed where a
    /// narrow, short-range depth camera on wheel odometry asks for it:
    ///
    /// - `linearUpdate` 0.5 m, `angularUpdate` 0.436 rad: the values of
    ///   turtlebot_navigation's `gmapping.launch.xml` (GMapping: 1 m /
    ///   0.5 rad); the narrow view needs the denser map.
    /// - `srr` 0.03, `srt` 0.06, `str` 0.03, `stt` 0.06: 0.3× GMapping's
    ///   motion noise (0.1 / 0.2 / 0.1 / 0.2), pinned so the profile does not
    ///   move with the library's default; the Kobuki's wheel odometry drifts
    ///   about 3 % of the distance, well inside GMapping's.
    /// - `trackEveryScan` false: poses between filter updates are carried by
    ///   odometry, as GMapping does; matching every narrow pseudo-scan
    ///   against the map drifts.
    /// - `beamSkip` 3: the matcher climbs on every 4th of the 640 beams (the
    ///   map still takes them all).
    /// - `noReturnStop` true: the Kinect reports no return both for nothing
    ///   within its range and for surfaces nearer than its 0.8 m minimum
    ///   (a wall ahead at a corner), so such beams clear only up to cells
    ///   already mapped occupied, never through a wall.
    pub fn turtlebot_kinect() -> Self {
        let mut c = SlamConfig {
            linear_update_m: 0.5,
            angular_update_rad: 0.436,
            track_every_scan: false,
            ..SlamConfig::default()
        };
        c.motion.srr = 0.03;
        c.motion.srt = 0.06;
        c.motion.str = 0.03;
        c.motion.stt = 0.06;
        c.matcher.beam_skip = 3;
        c.log_odds.stop_free_above = 0.0;
        c
    }

    /// Sets one parameter by its GMapping name (see [`PARAM_NAMES`]).
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SlamError> {
        let p = ParamValue { key, value };
        let bad = || p.bad();
        // maxRange may be infinite (no limit); every other number is finite.
        let num = || p.number(key == "maxRange");
        let pos = || p.positive(key == "maxRange");
        let nonneg = || p.non_negative();
        let count = || p.count();
        let flag = || p.flag();
        match key {
            "particles" => {
                self.particles = count()?;
                if self.particles == 0 {
                    return Err(bad());
                }
            }
            "delta" => self.resolution_m = pos()?,
            "linearUpdate" => self.linear_update_m = nonneg()?,
            "angularUpdate" => self.angular_update_rad = nonneg()?,
            "resampleThreshold" => self.resample_threshold = nonneg()?,
            "ogain" => self.ogain = pos()?,
            "maxUrange" => self.max_urange_m = pos()?,
            "maxRange" => self.max_range_m = pos()?,
            "noReturnFree" => self.no_return_free_m = nonneg()?,
            "minimumScore" => self.minimum_score = num()?,
            "srr" => self.motion.srr = nonneg()?,
            "srt" => self.motion.srt = nonneg()?,
            "str" => self.motion.str = nonneg()?,
            "stt" => self.motion.stt = nonneg()?,
            "sigma" => self.matcher.sigma = pos()?,
            "kernelSize" => self.matcher.kernel_size = count()?.min(8) as i32,
            "lstep" => self.matcher.lstep_m = pos()?,
            "astep" => self.matcher.astep_rad = pos()?,
            "iterations" => self.matcher.iterations = count()?.min(30) as u32,
            "lsigma" => self.matcher.lsigma = pos()?,
            "refineIterations" => self.matcher.refine_iterations = count()?.min(100) as u32,
            "beamSkip" => self.matcher.beam_skip = count()?,
            "coarseIterations" => self.matcher.coarse_iterations = count()?.min(100) as u32,
            "coarseKernel" => self.matcher.coarse_kernel = count()?.min(8) as i32,
            "occLogOdds" => self.matcher.occupied_log_odds = num()? as f32,
            "hitLogOdds" => self.log_odds.hit = pos()? as f32,
            "missLogOdds" => self.log_odds.miss = -(num()?.abs() as f32),
            "clampLogOdds" => self.log_odds.clamp = pos()? as f32,
            // Beams without a return stop clearing at cells already mapped
            // occupied (for depth cameras: see `LogOddsModel::stop_free_above`).
            "noReturnStop" => {
                self.log_odds.stop_free_above = if flag()? { 0.0 } else { f32::INFINITY }
            }
            "trackEveryScan" => self.track_every_scan = flag()?,
            "trackLinear" => self.track_linear_m = nonneg()?,
            "trackAngular" => self.track_angular_rad = nonneg()?,
            "scanOdometry" => self.scan_odometry = flag()?,
            "pointToLine" => self.matcher.point_to_line = flag()?,
            "refineSigma" => self.matcher.refine_sigma = pos()?,
            "lineMinRatio" => self.matcher.line_min_ratio = nonneg()?,
            "lineMinFov" => self.matcher.line_min_fov_rad = nonneg()?,
            "occupiedThresh" => self.occupied_thresh = nonneg()?,
            "freeThresh" => self.free_thresh = nonneg()?,
            k if crate::loop_closure::LOOP_PARAM_NAMES.contains(&k) => {
                self.loop_closure.set(k, value)?
            }
            _ => {
                return Err(SlamError::Param(format!(
                    "unknown parameter {key:?}; known: {}, {}",
                    PARAM_NAMES.join(", "),
                    crate::loop_closure::LOOP_PARAM_NAMES.join(", ")
                )))
            }
        }
        Ok(())
    }

    /// Sets `key=value`.
    pub fn set_pair(&mut self, pair: &str) -> Result<(), SlamError> {
        let (k, v) = pair
            .split_once('=')
            .ok_or_else(|| SlamError::Param(format!("{pair:?}: expected key=value")))?;
        self.set(k.trim(), v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turtlebot_kinect_is_the_named_parameters() {
        let mut c = SlamConfig::default();
        for (k, v) in [
            ("beamSkip", "3"),
            ("trackEveryScan", "false"),
            ("linearUpdate", "0.5"),
            ("angularUpdate", "0.436"),
            ("srr", "0.03"),
            ("srt", "0.06"),
            ("str", "0.03"),
            ("stt", "0.06"),
            ("noReturnStop", "true"),
        ] {
            c.set(k, v).unwrap();
        }
        assert_eq!(SlamConfig::turtlebot_kinect(), c);
        assert_ne!(SlamConfig::turtlebot_kinect(), SlamConfig::default());
    }

    #[test]
    fn every_listed_name_is_settable_and_garbage_is_refused() {
        let mut c = SlamConfig::default();
        for k in PARAM_NAMES {
            let v = "1";
            c.set(k, v).unwrap_or_else(|e| panic!("{k}: {e}"));
        }
        assert!(c.set_pair("srr=abc").is_err());
        assert!(c.set_pair("nonsense=1").is_err());
        assert!(c.set_pair("delta=-1").is_err());
        assert!(c.set_pair("particles=0").is_err());
        assert!(c.set_pair("noequals").is_err());
        c.set_pair("srr=0.05").unwrap();
        assert_eq!(c.motion.srr, 0.05);
        c.set_pair("noReturnStop=false").unwrap();
        assert_eq!(c.log_odds.stop_free_above, f32::INFINITY);
        c.set_pair("noReturnStop=true").unwrap();
        assert_eq!(c.log_odds.stop_free_above, 0.0);
    }
}
