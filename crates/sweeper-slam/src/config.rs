//! Filter parameters. Defaults are GMapping's ROS defaults (slam_gmapping
//! wiki / openslam_gmapping) where GMapping has the parameter; ours are
//! marked. `set` takes GMapping's parameter names, so `--param srr=0.05`
//! means what it means in a GMapping launch file.

use crate::error::SlamError;
use crate::loop_closure::LoopClosureConfig;
use crate::matcher::MatcherConfig;
use crate::motion::MotionModel;
use crate::tiled_map::LogOddsModel;
use sweeper_sense::RangeNoise;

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
    /// Ours (none): the sensor's range noise σ(r) = a + b·r² (`rangeSigma`,
    /// `rangeSigmaGrowth`), set from what the scans show
    /// ([`crate::params::ADAPTATIONS`]). Where it exceeds what a cell
    /// resolves (`delta`/√12) a reading marks its cell less and clears
    /// less of its beam ([`crate::tiled_map::TiledMap::integrate`]).
    pub range_noise: RangeNoise,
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
    /// Ours (true): each particle is matched from two starts, its motion
    /// sample and the noise-free odometry prediction (its last matched
    /// pose carried by the odometry since); the start that climbs higher
    /// at the first step size is finished
    /// ([`crate::matcher::match_scan_from`]; `odomStart`).
    pub odometry_start: bool,
    /// Ours (true): the filter's scan match maximises the scan likelihood
    /// times the motion prior (GMapping's proposal) rather than the
    /// likelihood alone ([`crate::matcher::PosePrior`]), when fed wheel
    /// odometry (not scan-matched odometry, which is a match of the same
    /// scans: [`crate::filter::ParticleFilter::odometry_is_scan_matched`]).
    pub motion_prior: bool,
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
    /// The defaults of the parameter registry ([`crate::params::PARAMS`]).
    fn default() -> Self {
        let mut c = SlamConfig::ZERO;
        for p in crate::params::PARAMS {
            // Every registered default parses (tested in `params`).
            if let Err(e) = p.apply(&mut c, p.default) {
                panic!("parameter registry: {e}");
            }
        }
        c
    }
}

impl SlamConfig {
    /// Every field zero: the blank the registry's defaults are written on.
    const ZERO: SlamConfig = SlamConfig {
        particles: 0,
        resolution_m: 0.0,
        linear_update_m: 0.0,
        angular_update_rad: 0.0,
        resample_threshold: 0.0,
        ogain: 0.0,
        max_urange_m: 0.0,
        max_range_m: 0.0,
        no_return_free_m: 0.0,
        minimum_score: 0.0,
        motion: MotionModel::ZERO,
        matcher: MatcherConfig::ZERO,
        log_odds: LogOddsModel::ZERO,
        range_noise: RangeNoise::NONE,
        track_every_scan: false,
        track_linear_m: 0.0,
        track_angular_rad: 0.0,
        scan_odometry: false,
        odometry_start: false,
        motion_prior: false,
        occupied_thresh: 0.0,
        free_thresh: 0.0,
        loop_closure: LoopClosureConfig::ZERO,
    };
}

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
    /// Sets one parameter by its registered name (see
    /// [`crate::params::PARAMS`]: GMapping's names where GMapping has the
    /// parameter).
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SlamError> {
        match crate::params::find(key) {
            Some(p) => p.apply(self, value),
            None => Err(SlamError::Param(format!(
                "unknown parameter {key:?}; known: {}",
                crate::params::PARAMS
                    .iter()
                    .map(|p| p.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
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
    fn set_pair_takes_registered_names_and_refuses_the_rest() {
        let mut c = SlamConfig::default();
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
        c.set_pair("loopClosure=false").unwrap();
        assert!(!c.loop_closure.enabled);
        c.set_pair("loopMinScore=0.7").unwrap();
        assert_eq!(c.loop_closure.min_score, 0.7);
        assert!(c.set_pair("loopWindowXY=-2").is_err());
        assert!(c.set_pair("loopClosure=maybe").is_err());
    }
}
