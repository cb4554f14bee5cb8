//! The parameter registry: every SLAM parameter declared once, with its
//! name, default, source and doc.
//!
//! [`SlamConfig::default`] is built from this table, [`SlamConfig::set`]
//! (`--param key=value`) looks names up in it, and a ROS node reads its
//! private parameters by the same names. Names are GMapping's where
//! GMapping has the parameter (so `srr=0.05` means what it means in a
//! GMapping launch file), `loop…` for the loop-closure back end.
//! Sources: "GMapping" = slam_gmapping's ROS defaults (openslam_gmapping);
//! "map_server" = its thresholds; "Hess 2016" = Cartographer's global
//! search (Hess et al., ICRA 2016); "ours" = this crate's own, explained in
//! the doc.

use crate::config::{ParamValue, SlamConfig};
use crate::error::SlamError;
use crate::scan_geometry::ScanGeometry;
use sweeper_sense::RangeNoise;

/// One registered parameter.
pub struct Param {
    pub name: &'static str,
    /// The default, as `--param` would write it.
    pub default: &'static str,
    pub source: &'static str,
    pub doc: &'static str,
    apply: fn(&mut SlamConfig, &ParamValue) -> Result<(), SlamError>,
}

impl Param {
    /// Sets this parameter on `cfg` from its text value.
    pub fn apply(&self, cfg: &mut SlamConfig, value: &str) -> Result<(), SlamError> {
        (self.apply)(
            cfg,
            &ParamValue {
                key: self.name,
                value,
            },
        )
    }
}

macro_rules! registry {
    ($( $name:literal = $default:literal, $source:expr, $doc:literal, |$c:ident, $v:ident| $body:expr; )*) => {
        /// Every parameter, in the order `--help` lists them.
        pub static PARAMS: &[Param] = &[
            $( Param {
                name: $name,
                default: $default,
                source: $source,
                doc: $doc,
                apply: |$c, $v| {
                    $body;
                    Ok(())
                },
            }, )*
        ];
    };
}

const GM: &str = "GMapping";
const OURS: &str = "ours";

registry! {
    // The filter.
    "particles" = "30", GM, "particles of the filter", |c, v| {
        c.particles = v.count()?;
        if c.particles == 0 {
            return Err(v.bad());
        }
    };
    "delta" = "0.05", GM, "map resolution (m per cell)", |c, v| c.resolution_m = v.positive(false)?;
    "linearUpdate" = "1.0", GM, "travel that triggers a filter update (m)", |c, v| c.linear_update_m = v.non_negative()?;
    "angularUpdate" = "0.5", GM, "rotation that triggers a filter update (rad)", |c, v| c.angular_update_rad = v.non_negative()?;
    "resampleThreshold" = "0.5", GM, "resample when N_eff < threshold·N", |c, v| c.resample_threshold = v.non_negative()?;
    "ogain" = "3.0", GM, "weights use exp(l/(ogain·N)), smoothing the likelihood", |c, v| c.ogain = v.positive(false)?;
    "maxUrange" = "80", GM, "beams are cropped to this range (m)", |c, v| c.max_urange_m = v.positive(false)?;
    "maxRange" = "inf", GM, "readings at or beyond this (or the scan's range_max) are max-range readings (m; GMapping: the sensor's maximum)", |c, v| c.max_range_m = v.positive(true)?;
    "noReturnFree" = "3.0", OURS, "how far a max-range reading clears space (m; GMapping drops them)", |c, v| c.no_return_free_m = v.non_negative()?;
    "minimumScore" = "0", GM, "matches scoring below this fall back to odometry", |c, v| c.minimum_score = v.number(false)?;
    "trackEveryScan" = "false", OURS, "scan-match every scan with every particle between updates too (GMapping does not)", |c, v| c.track_every_scan = v.flag()?;
    "trackLinear" = "0", OURS, "with trackEveryScan: match once moved this far since the last match (m)", |c, v| c.track_linear_m = v.non_negative()?;
    "trackAngular" = "0", OURS, "with trackEveryScan: match once turned this far since the last match (rad)", |c, v| c.track_angular_rad = v.non_negative()?;
    "scanOdometry" = "true", OURS, "feed the filter scan-matched odometry on views wide enough to match alone (loopMinFov); FR079 bends by tens of degrees on its wheel odometry", |c, v| c.scan_odometry = v.flag()?;
    "odomStart" = "true", OURS, "match each particle from its motion sample and from the noise-free odometry prediction; the start that climbs higher at the first step size is finished", |c, v| c.odometry_start = v.flag()?;
    "motionPrior" = "true", "Grisetti 2007", "the filter's scan match maximises the likelihood times the motion prior (the proposal of Grisetti et al. 2007, eq. 9: the motion model's spread since the last match, about the particle's sample) instead of the likelihood alone, so a narrow view cannot slide along the one wall it sees; on wheel odometry only (scan-matched odometry is a match of the same scans, and a prior on it would count them twice)", |c, v| c.motion_prior = v.flag()?;
    "occupiedThresh" = "0.65", "map_server", "output map: occupied above this probability", |c, v| c.occupied_thresh = v.non_negative()?;
    "freeThresh" = "0.196", "map_server", "output map: free below this probability", |c, v| c.free_thresh = v.non_negative()?;
    // Motion noise.
    "srr" = "0.1", GM, "translation error from translation", |c, v| c.motion.srr = v.non_negative()?;
    "srt" = "0.2", GM, "rotation error from translation", |c, v| c.motion.srt = v.non_negative()?;
    "str" = "0.1", GM, "translation error from rotation", |c, v| c.motion.str = v.non_negative()?;
    "stt" = "0.2", GM, "rotation error from rotation", |c, v| c.motion.stt = v.non_negative()?;
    // The filter's matcher.
    "sigma" = "0.05", GM, "endpoint-match Gaussian exp(−d²/sigma)", |c, v| c.matcher.sigma = v.positive(false)?;
    "kernelSize" = "1", GM, "cells searched around each endpoint (at most 8)", |c, v| c.matcher.kernel_size = v.count()?.min(8) as i32;
    "lstep" = "0.05", GM, "initial translational climb step (m)", |c, v| c.matcher.lstep_m = v.positive(false)?;
    "astep" = "0.05", GM, "initial rotational climb step (rad)", |c, v| c.matcher.astep_rad = v.positive(false)?;
    "iterations" = "2", OURS, "step halvings of the climb (GMapping 5; ours stops at 1.25 cm / 0.7° where Gauss–Newton takes over)", |c, v| c.matcher.iterations = v.count()?.min(30) as u32;
    "lsigma" = "0.075", GM, "likelihood Gaussian for the weights", |c, v| c.matcher.lsigma = v.positive(false)?;
    "nullLikelihood" = "-0.5", GM, "log-likelihood of an endpoint with no match, before the 1/lsigma scaling", |c, v| c.matcher.null_likelihood = v.number(false)?;
    "occLogOdds" = "0", OURS, "a cell counts as occupied to the matcher above this log-odds", |c, v| c.matcher.occupied_log_odds = v.number(false)? as f32;
    "refineIterations" = "4", OURS, "Gauss–Newton refinement iterations after the climb (0 = GMapping's pure climb)", |c, v| c.matcher.refine_iterations = v.count()?.min(100) as u32;
    "beamSkip" = "1", OURS, "climb on every (beamSkip+1)-th beam (GMapping lskip 0); intel910 seeds 1–5: 0.0324 m against 0.0347 m with every beam, at half the cost", |c, v| c.matcher.beam_skip = v.count()?;
    "coarseIterations" = "0", OURS, "Gauss–Newton iterations with the wide coarseKernel before the climb (0 = off)", |c, v| c.matcher.coarse_iterations = v.count()?.min(100) as u32;
    "coarseKernel" = "2", OURS, "kernel of the coarse iterations (cells, at most 8)", |c, v| c.matcher.coarse_kernel = v.count()?.min(8) as i32;
    "pointToLine" = "true", OURS, "refinement minimises each endpoint's distance to the wall line through its matched mean endpoint", |c, v| c.matcher.point_to_line = v.flag()?;
    "refineSigma" = "0.05", OURS, "Gaussian exp(−d²/refineSigma) weighing endpoint pairs in the refinement", |c, v| c.matcher.refine_sigma = v.positive(false)?;
    "lineMinRatio" = "0.1", OURS, "point to line falls back to point to point when the lines constrain one direction this much less than the other", |c, v| c.matcher.line_min_ratio = v.non_negative()?;
    "lineMinFov" = "1.7453292519943295", OURS, "point to line only for scans spanning this bearing range (rad, 100°); a Kinect's 57° mapped the simulated room better point to point", |c, v| c.matcher.line_min_fov_rad = v.non_negative()?;
    // Ray casting.
    "hitLogOdds" = "0.85", OURS, "log-odds added where a beam ends (ln(0.7/0.3), a common inverse sensor model; GMapping counts hits/visits)", |c, v| c.log_odds.hit = v.positive(false)? as f32;
    "missLogOdds" = "-0.41", OURS, "log-odds added along a beam (ln(0.4/0.6)); the sign is taken as negative", |c, v| c.log_odds.miss = -(v.number(false)?.abs() as f32);
    "clampLogOdds" = "4.6", OURS, "log-odds clamp (ln(0.99/0.01)) so cells can change", |c, v| c.log_odds.clamp = v.positive(false)? as f32;
    "noReturnStop" = "false", OURS, "beams without a return stop clearing at cells already mapped occupied (for depth cameras, whose no-return also means nearer than the minimum range)", |c, v| c.log_odds.stop_free_above = if v.flag()? { 0.0 } else { f32::INFINITY };
    // The sensor's range noise.
    "rangeSigma" = "0", OURS, "range noise at zero range, a of σ(r) = a + b·r² (m); set from the scans' own noise (sweeper_sense::RangeNoise) when it exceeds delta/√12", |c, v| c.range_noise.sigma_m = v.non_negative()?;
    "rangeSigmaGrowth" = "0", OURS, "growth of the range noise with the square of the range, b of σ(r) = a + b·r² (1/m; a Kinect v1's ≈ 0.002)", |c, v| c.range_noise.growth_per_m = v.non_negative()?;
    // The loop-closure back end.
    "loopClosure" = "true", OURS, "run the loop-closure back end (only on views spanning loopMinFov)", |c, v| c.loop_closure.enabled = v.flag()?;
    "loopResolution" = "0.05", OURS, "likelihood-grid resolution of the correlative matchers (m; the map's)", |c, v| c.loop_closure.resolution_m = v.positive(false)?;
    "loopSigma" = "0.05", OURS, "endpoint likelihood exp(−d²/2σ²) width of the correlative matchers (m; the matcher's sigma)", |c, v| c.loop_closure.sigma_m = v.positive(false)?;
    "loopVoxel" = "0.1", OURS, "scan endpoints are thinned to one per cell of this size (m)", |c, v| c.loop_closure.voxel_m = v.positive(false)?;
    "loopMaxRange" = "15", OURS, "endpoints farther than this are not used by the correlative matchers (m)", |c, v| c.loop_closure.max_range_m = v.positive(false)?;
    "loopMinTravel" = "8", OURS, "a closure's older node must lie this much travel before the query (m)", |c, v| c.loop_closure.min_travel_m = v.positive(false)?;
    "loopSearchRadius" = "5", OURS, "candidate nodes must be estimated within this distance of the query (m)", |c, v| c.loop_closure.search_radius_m = v.positive(false)?;
    "loopWindowXY" = "3", "Hess 2016", "half-width of the closure search in position (m; Cartographer's global search scaled to this drift)", |c, v| c.loop_closure.window_xy_m = v.positive(false)?;
    "loopWindowGrowth" = "0.03", OURS, "the closure window and candidate radius grow by this much per metre of travel since the last closure (m/m; a 1.7° heading error; 0 = fixed window)", |c, v| c.loop_closure.window_growth = v.non_negative()?;
    "loopWindowMax" = "15", OURS, "the grown closure window's half-width is at most this (m; loopMaxRange: a scan matches only what it sees)", |c, v| c.loop_closure.window_max_xy_m = v.positive(false)?;
    "loopWindowYaw" = "0.35", "Hess 2016", "half-width of the closure search in heading (rad, ≈ 20°)", |c, v| c.loop_closure.window_yaw_rad = v.positive(false)?;
    "loopYawStep" = "0.01", OURS, "heading step of the correlative searches (rad)", |c, v| c.loop_closure.yaw_step_rad = v.positive(false)?;
    "loopNearWindow" = "0.5", OURS, "after a closure the next node searches ±this (m) and ±this/5 (rad) first, the full window only when that finds nothing (0 = always the full window)", |c, v| {
        let w = v.non_negative()?;
        c.loop_closure.near_window_xy_m = w;
        c.loop_closure.near_window_yaw_rad = w / 5.0;
    };
    "loopMinScore" = "0.6", "Hess 2016", "a closure is accepted at this mean endpoint likelihood or more (Cartographer's min_score)", |c, v| c.loop_closure.min_score = v.positive(false)?;
    "loopSubmapNodes" = "5", OURS, "nodes on each side of a closure submap's centre (about ±5 m of travel)", |c, v| c.loop_closure.submap_half_nodes = v.count()?;
    "loopCandidates" = "2", OURS, "candidate submaps tried per query node, nearest first", |c, v| c.loop_closure.max_candidates = v.count()?;
    "loopLocalNodes" = "3", OURS, "a node is re-matched against the previous this many nodes for its consecutive edge (0 = the filter's motion)", |c, v| c.loop_closure.local_nodes = v.count()?;
    "loopLocalWindowXY" = "0.3", OURS, "half-width of that local match in position (m)", |c, v| c.loop_closure.local_window_xy_m = v.positive(false)?;
    "loopLocalWindowYaw" = "0.1", OURS, "half-width of that local match in heading (rad)", |c, v| c.loop_closure.local_window_yaw_rad = v.positive(false)?;
    "loopLocalMinScore" = "0.3", OURS, "a local (and scan-odometry) match replaces the motion at this score or more", |c, v| c.loop_closure.local_min_score = v.positive(false)?;
    "loopLocalAgree" = "0.1", OURS, "the local match is taken only within this of the filter's or the odometry's motion (m; MIT CSAIL's chain errors over 0.3 m all came from matches both disagreed with)", |c, v| c.loop_closure.local_agree_m = v.non_negative()?;
    "loopScanWindow" = "0.2", OURS, "scans between nodes are re-matched against the neighbouring nodes within ±this (m) and ±this/4 (rad) (0 = keep the filter's relative pose)", |c, v| {
        let w = v.non_negative()?;
        c.loop_closure.scan_window_xy_m = w;
        c.loop_closure.scan_window_yaw_rad = w / 4.0;
    };
    "loopScanAgree" = "0.1", OURS, "a scan's re-matched pose is taken only within this of its pose re-anchored to its node (m; a corridor match slides along it; 0 = take every match)", |c, v| c.loop_closure.scan_agree_m = v.non_negative()?;
    "loopOdomSigmaXY" = "0.1", OURS, "standard deviation of a consecutive edge in position (m; looser than a closure so closures win; FR079 0.0708 m against 0.0769 m at 0.05)", |c, v| c.loop_closure.odom_sigma_xy_m = v.positive(false)?;
    "loopOdomSigmaYaw" = "0.05", OURS, "standard deviation of a consecutive edge in heading (rad)", |c, v| c.loop_closure.odom_sigma_yaw_rad = v.positive(false)?;
    "loopClosureSigmaXY" = "0.05", OURS, "standard deviation of a closure edge in position (m)", |c, v| c.loop_closure.loop_sigma_xy_m = v.positive(false)?;
    "loopClosureSigmaYaw" = "0.02", OURS, "standard deviation of a closure edge in heading (rad)", |c, v| c.loop_closure.loop_sigma_yaw_rad = v.positive(false)?;
    "loopHuber" = "1", OURS, "Huber kernel scale on closures, in standard deviations", |c, v| c.loop_closure.huber_c = v.positive(false)?;
    "loopDcsPhi" = "1", "Agarwal 2013", "dynamic covariance scaling's Φ: the settled graph is re-optimised with each closure's information scaled by min(1, 2Φ/(Φ+χ²))², switching off closures the loops disagree with (0 = Huber only)", |c, v| c.loop_closure.dcs_phi = v.non_negative()?;
    "loopSecondPass" = "false", OURS, "nodes without a closure search again after the first optimisation (full Intel: twice the searches, same score)", |c, v| c.loop_closure.second_pass = v.flag()?;
    "loopOutlierChi" = "3", OURS, "closures with χ above this at the optimum are dropped", |c, v| c.loop_closure.outlier_chi = v.positive(false)?;
    "loopMinFov" = "1.7453292519943295", OURS, "scan odometry and the back end run on views spanning this much (rad, 100°); a Kinect's 57° sees one or two walls, ambiguous along them", |c, v| c.loop_closure.min_fov_rad = v.non_negative()?;
    "loopLag" = "20", OURS, "filter updates a scan waits before it reaches the back end, its pose then read from the best particle's settled history", |c, v| c.loop_closure.lag_updates = v.count()?;
}

/// One rule by which a sensor's geometry ([`ScanGeometry`]) changes a
/// registered parameter's default, with why it follows from the sensor.
pub struct Adaptation {
    /// The registered parameter it sets.
    pub param: &'static str,
    /// The rule and its reason.
    pub rule: &'static str,
    /// Applies the rule (idempotent: adapting twice is adapting once).
    pub apply: fn(&mut SlamConfig, &ScanGeometry),
}

/// Every rule [`SlamConfig::adapted_to`] applies. On the 180°–360° lasers
/// of the logs in `../shared` none of them changes anything.
pub static ADAPTATIONS: &[Adaptation] = &[
    Adaptation {
        param: "angularUpdate",
        rule: "a turn between filter updates spans at most half the field of view, so each update's view overlaps the map it is matched against by half or more (a Kinect's 57°: 0.50 rad → 0.497 rad)",
        apply: |c, g| {
            if g.fov_rad > 0.0 {
                c.angular_update_rad = c.angular_update_rad.min(0.5 * g.fov_rad);
            }
        },
    },
    Adaptation {
        param: "noReturnStop",
        rule: "a sensor blind nearer than a robot's length (range_min ≥ 0.3 m: a depth camera's 0.45–0.8 m) reports a wall in that blind zone as no return, so its no-return beams stop clearing at mapped walls",
        apply: |c, g| {
            if g.range_min_m >= 0.3 {
                c.log_odds.stop_free_above = 0.0;
            }
        },
    },
    Adaptation {
        param: "rangeSigma",
        rule: "the range noise the scans show (σ(r) = a + b·r², read from neighbouring beams: sweeper_sense::RangeNoise) sets rangeSigma and rangeSigmaGrowth when, at the farthest range observed, it exceeds what a cell resolves (delta/√12: 1.4 cm at 5 cm); below that no reading leaves its cell and every endpoint counts fully (the lasers of ../shared: nothing changes; a Kinect's σ grows with r²: 6 cm at 6 m)",
        apply: |c, g| {
            let n = g.range_noise;
            let far = n.observed_to_m.min(g.range_max_m);
            if n.sigma_at(far) > crate::filter::cell_sigma_m(c.resolution_m) {
                c.range_noise = RangeNoise {
                    observed_to_m: 0.0,
                    ..n
                };
            }
        },
    },
];

/// The parameter called `name`.
pub fn find(name: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_default_parses_and_round_trips() {
        let mut names: Vec<&str> = PARAMS.iter().map(|p| p.name).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "a name is declared twice");
        let d = SlamConfig::default();
        for p in PARAMS {
            let mut c = d.clone();
            p.apply(&mut c, p.default)
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert_eq!(c, d, "{}'s default is not what the defaults hold", p.name);
            assert!(!p.doc.is_empty() && !p.source.is_empty());
        }
    }

    #[test]
    fn every_adaptation_sets_a_registered_parameter() {
        for a in ADAPTATIONS {
            assert!(find(a.param).is_some(), "{} is not registered", a.param);
            assert!(!a.rule.is_empty());
        }
    }

    #[test]
    fn every_parameter_changes_the_configuration_and_garbage_is_refused() {
        let d = SlamConfig::default();
        for p in PARAMS {
            let mut c = d.clone();
            // A value unlike every default: a flag flips, a number moves.
            let other = match p.default {
                "true" => "false",
                "false" => "true",
                "7" => "9",
                _ => "7",
            };
            p.apply(&mut c, other)
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert_ne!(c, d, "{} changed nothing", p.name);
            assert!(p.apply(&mut c, "abc").is_err(), "{} took abc", p.name);
        }
    }
}
