//! `sweeper ros coverage`: the coverage planner of `sweeper cover`
//! ([`sweeper_cover::plan_coverage`]) as a ROS 1 node.
//!
//! The map comes from `map` (nav_msgs/OccupancyGrid, latched by map_server
//! and slam_gmapping); cells ≥ 65 are occupied, 0..65 free, -1 unknown
//! (map_server's `occupied_thresh` 0.65). The service `make_coverage_plan`
//! returns the coverage path of the current map from a start pose. It
//! speaks `nav_msgs/GetPlan` (its `goal` and `tolerance` are ignored: a
//! coverage path ends where the floor is done), so `rosservice call` and any
//! ROS client can call it with the standard message packages, with no
//! sweeper message package to build on the robot. The same path is
//! published latched on `coverage_plan` (nav_msgs/Path); each new map is
//! planned again from the last start asked for (before any request, from
//! the largest free region, as `sweeper cover` without `--start`).
//!
//! The planner's settings are `sweeper cover`'s options as private
//! parameters: `~robot_radius`, `~tool_radius`, `~overlap` (metres),
//! `~pattern` (`boustrophedon` or `spiral`) and `~sweep_up`; the same map,
//! start and settings give `sweeper cover`'s path.

use std::sync::{Arc, Mutex, MutexGuard};

use roslibrust::ros1::Publisher;
use sweeper_cover::{plan_coverage, CoverConfig, Pattern};
use sweeper_map::OccupancyGrid;

use crate::args::NodeArgs;
use crate::convert;
use crate::error::RosError;
use crate::lifecycle::{self, fatal, spawn_type_watch, Lifecycle};
use crate::msgs::nav_msgs;
use crate::node;
use crate::params::{ParamValue, Params};

/// The node's default name.
pub const NODE_NAME: &str = "sweeper_coverage";

/// The smallest `nav_msgs/OccupancyGrid` value read as occupied
/// (map_server's default `occupied_thresh` 0.65, in percent).
pub const OCCUPIED_MIN: i8 = 65;

/// The node's settings: the planner's, from the private parameters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoverageNodeConfig {
    pub cover: CoverConfig,
}

impl CoverageNodeConfig {
    /// The configuration from the node's parameters; returns it with the
    /// warnings about parameters it did not use.
    pub fn from_params(p: &Params) -> Result<(CoverageNodeConfig, Vec<String>), RosError> {
        let d = CoverConfig::default();
        let bad = |name: &str, problem: String| RosError::Param {
            name: format!("~{name}"),
            problem,
        };
        let robot_radius_m = p.f64_or("robot_radius", d.robot_radius_m)?;
        let tool_radius_m = p.f64_or("tool_radius", robot_radius_m)?;
        let overlap_m = p.f64_or("overlap", d.overlap_m)?;
        let pattern = match p.str_or("pattern", "boustrophedon")?.as_str() {
            "boustrophedon" => Pattern::Boustrophedon,
            "spiral" => Pattern::Spiral,
            o => {
                return Err(bad(
                    "pattern",
                    format!("expected boustrophedon or spiral, got {o}"),
                ))
            }
        };
        let sweep_up = match p.private.get("sweep_up") {
            None => d.sweep_up,
            Some(ParamValue::Bool(b)) => *b,
            Some(v) => return Err(bad("sweep_up", format!("expected true or false, got {v}"))),
        };
        let known = [
            "robot_radius",
            "tool_radius",
            "overlap",
            "pattern",
            "sweep_up",
        ];
        let warnings = p
            .private
            .keys()
            .filter(|k| !known.contains(&k.as_str()))
            .map(|k| format!("unknown parameter ~{k}; ignored"))
            .collect();
        let cover = CoverConfig {
            robot_radius_m,
            tool_radius_m,
            overlap_m,
            pattern,
            sweep_up,
            ..d
        };
        // The planner's own checks, before any map arrives.
        for (name, v, ok) in [
            (
                "robot_radius",
                robot_radius_m,
                robot_radius_m.is_finite() && robot_radius_m >= 0.0,
            ),
            (
                "tool_radius",
                tool_radius_m,
                tool_radius_m.is_finite() && tool_radius_m > 0.0,
            ),
            (
                "overlap",
                overlap_m,
                overlap_m.is_finite() && overlap_m >= 0.0 && overlap_m < 2.0 * tool_radius_m,
            ),
        ] {
            if !ok {
                return Err(bad(name, format!("{v} m is out of range")));
            }
        }
        Ok((CoverageNodeConfig { cover }, warnings))
    }
}

/// The current map as the planner reads it.
struct CurrentMap {
    grid: OccupancyGrid,
    frame_id: String,
    stamp_s: f64,
}

#[derive(Default)]
struct State {
    map: Option<Arc<CurrentMap>>,
    /// The start of the last request, in the map frame.
    start: Option<(f64, f64)>,
    maps: u64,
    plans: u64,
    requests: u64,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

struct Node {
    cfg: CoverageNodeConfig,
    state: Mutex<State>,
    /// One plan at a time: a request and a new map do not plan side by side.
    planning: Mutex<()>,
    out: Publisher<nav_msgs::Path>,
    rt: tokio::runtime::Handle,
}

impl Node {
    /// Plans the coverage path of `map` from `start` (`None`: the largest
    /// free region), publishes it on `coverage_plan` and returns it.
    fn plan(
        &self,
        map: &CurrentMap,
        start: Option<(f64, f64)>,
    ) -> Result<nav_msgs::Path, RosError> {
        let _one = lock(&self.planning);
        let plan = plan_coverage(&map.grid, &self.cfg.cover, start)?;
        let msg = convert::path_msg(&plan.poses, &map.frame_id, map.stamp_s);
        self.rt
            .block_on(self.out.publish(&msg))
            .map_err(|e| RosError::middleware("publishing coverage_plan", e))?;
        lock(&self.state).plans += 1;
        Ok(msg)
    }

    /// The service: the path for the current map from the request's start.
    fn serve(&self, req: &nav_msgs::GetPlanRequest) -> Result<nav_msgs::Path, String> {
        let map = {
            let mut s = lock(&self.state);
            s.requests += 1;
            s.map.clone().ok_or("no map has been received on map yet")?
        };
        let frame = req.start.header.frame_id.trim_start_matches('/');
        if !frame.is_empty() && frame != map.frame_id.trim_start_matches('/') {
            return Err(format!(
                "the start is in frame {frame:?}, but the map is in {:?}: give the start in the map frame",
                map.frame_id
            ));
        }
        let p = &req.start.pose.position;
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(format!(
                "the start ({}, {}) is not a finite point",
                p.x, p.y
            ));
        }
        let start = (p.x, p.y);
        let path = self.plan(&map, Some(start)).map_err(|e| e.to_string())?;
        lock(&self.state).start = Some(start);
        Ok(path)
    }

    /// A new map: kept, and planned from the last start.
    fn on_map(&self, m: &nav_msgs::OccupancyGrid) {
        let grid = match convert::grid_of(m, OCCUPIED_MIN) {
            Ok(g) => g,
            Err(e) => {
                eprintln!("warning: the map received on map is refused: {e}");
                return;
            }
        };
        let map = Arc::new(CurrentMap {
            grid,
            frame_id: m.header.frame_id.clone(),
            stamp_s: convert::stamp_s(&m.header.stamp),
        });
        let start = {
            let mut s = lock(&self.state);
            s.maps += 1;
            s.map = Some(map.clone());
            s.start
        };
        if let Err(e) = self.plan(&map, start) {
            eprintln!("warning: no coverage path for the map received: {e}");
        }
    }

    fn summary(&self) -> String {
        let s = lock(&self.state);
        format!(
            "{} maps received, {} service requests, {} coverage paths published",
            s.maps, s.requests, s.plans
        )
    }
}

/// Runs the node until SIGINT/SIGTERM; returns the final counts.
pub fn run(args: &NodeArgs) -> Result<String, RosError> {
    lifecycle::run(args, run_async(args))
}

async fn run_async(args: &NodeArgs) -> Result<String, RosError> {
    let mut life = Lifecycle::new();
    // The coverage plan has no time-dependent state, so the clock goes unused.
    let Some((nh, params, _clock)) = life.start(args).await? else {
        return Ok("stopped before the master was reached".into());
    };
    let (cfg, warnings) = CoverageNodeConfig::from_params(&params)?;
    lifecycle::warn_all(args, &warnings);
    let mw = |what: &str, e: roslibrust::ros1::NodeError| RosError::middleware(what, e);
    let plan_topic = args.resolve("coverage_plan");
    let out = nh
        .advertise::<nav_msgs::Path>(&plan_topic, 1, true)
        .await
        .map_err(|e| mw("advertising coverage_plan", e))?;
    let node = Arc::new(Node {
        cfg,
        state: Mutex::new(State::default()),
        planning: Mutex::new(()),
        out,
        rt: tokio::runtime::Handle::current(),
    });
    let service = args.resolve("make_coverage_plan");
    let served = node.clone();
    // The client runs service calls on blocking threads, so planning there
    // does not hold up the node's I/O.
    let _service = nh
        .advertise_service::<nav_msgs::GetPlan, _>(&service, move |req| {
            served
                .serve(&req)
                .map(|plan| nav_msgs::GetPlanResponse { plan })
                .map_err(roslibrust::ServiceError::msg)
        })
        .await
        .map_err(|e| mw("serving make_coverage_plan", e))?;

    let err_tx = life.fatal_tx();
    let mut tasks = tokio::task::JoinSet::new();
    let map_topic = args.resolve("map");
    let mut maps = nh
        .subscribe::<nav_msgs::OccupancyGrid>(&map_topic, 1)
        .await
        .map_err(|e| mw("subscribing to map", e))?;
    {
        let node = node.clone();
        let tx = err_tx.clone();
        tasks.spawn(async move {
            while let Some(m) = maps.next().await {
                match m {
                    Ok(m) => {
                        let node = node.clone();
                        // Planning is CPU work: off the I/O threads, and
                        // one map at a time (a map arriving meanwhile waits
                        // in the subscriber's queue of one, newest kept).
                        let _ = tokio::task::spawn_blocking(move || node.on_map(&m)).await;
                    }
                    Err(e) if node::lagged_count(&e).is_some() => {}
                    Err(e) => fatal(&tx, RosError::middleware("a map message", e)),
                }
            }
        });
    }
    {
        let (nh, topic) = (nh.clone(), map_topic.clone());
        spawn_type_watch(&mut tasks, err_tx.clone(), move || {
            let (nh, topic) = (nh.clone(), topic.clone());
            async move { node::check_topic_type::<nav_msgs::OccupancyGrid>(&nh, &topic).await }
        });
    }
    eprintln!(
        "note: {} ready: map on {map_topic}, service {service}, coverage path on {plan_topic}",
        args.name
    );
    let result = life.until_stopped().await;
    tasks.abort_all();
    drop(nh);
    result.map(|()| node.summary())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(kv: &[(&str, ParamValue)]) -> Params {
        Params::from_private(kv)
    }

    #[test]
    fn cover_options_are_private_parameters() {
        let (c, w) = CoverageNodeConfig::from_params(&params(&[
            ("robot_radius", ParamValue::Double(0.18)),
            ("pattern", ParamValue::Str("spiral".into())),
            ("sweep_up", ParamValue::Bool(false)),
            ("bogus", ParamValue::Int(1)),
        ]))
        .unwrap();
        assert_eq!(c.cover.robot_radius_m, 0.18);
        // The tool radius follows the robot's unless given, as `sweeper cover`.
        assert_eq!(c.cover.tool_radius_m, 0.18);
        assert_eq!(c.cover.pattern, Pattern::Spiral);
        assert!(!c.cover.sweep_up);
        assert_eq!(w, vec!["unknown parameter ~bogus; ignored".to_string()]);
        let d = CoverageNodeConfig::from_params(&Params::default())
            .unwrap()
            .0;
        assert_eq!(d, CoverageNodeConfig::default());
    }

    #[test]
    fn bad_values_name_the_parameter() {
        for (k, v) in [
            ("robot_radius", ParamValue::Double(-1.0)),
            ("tool_radius", ParamValue::Int(0)),
            ("overlap", ParamValue::Double(5.0)),
            ("pattern", ParamValue::Str("zigzag".into())),
            ("sweep_up", ParamValue::Int(1)),
            ("robot_radius", ParamValue::Str("wide".into())),
        ] {
            let e = CoverageNodeConfig::from_params(&params(&[(k, v)]))
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("~{k}")), "{e}");
        }
    }
}
