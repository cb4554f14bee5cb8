//! `sweeper ros planner`: a global planner with move_base's planning
//! interface (wiki.ros.org/move_base, global_planner) on sweeper's grid
//! planners ([`GridPlanner`]) over costmap_2d's inflated costmap
//! ([`Costmap`]), planning exactly as `sweeper plan --robot-radius`.
//!
//! - In: the map on `map` (nav_msgs/OccupancyGrid, latched, as map_server
//!   and slam_gmapping publish it); the robot's pose from tf
//!   (`~global_frame` → `~robot_base_frame`, latest common time); goals on
//!   `move_base_simple/goal` (geometry_msgs/PoseStamped, rviz's "2D Nav
//!   Goal"). A goal or start in another frame (`odom`, …) is brought into
//!   `~global_frame` through the latest transform on tf, as move_base does
//!   with goals ("just get the latest available transform"); without one,
//!   the plan is empty and an `error:` line names the frame.
//! - Out: each plan on `plan` (nav_msgs/Path; the same topic `sweeper plan
//!   --mcap` writes), and the service `~make_plan` (nav_msgs/GetPlan). The
//!   node's default name is `move_base`, so the service is
//!   `/move_base/make_plan`, where move_base serves it. As there, a request
//!   whose start has no frame plans from the robot's pose on tf, the
//!   request's `tolerance` (metres) lets a blocked goal move to the nearest
//!   free cell within it, and a goal that cannot be reached gives an empty
//!   plan (and an `error:` line), never a failed call or a crash.
//!
//! Paths run through cell centres, from the start's cell to the goal's;
//! each pose faces the next and the last takes the goal's heading (as
//! navfn and global_planner end their plans on the goal pose). A start
//! inside the robot's clearance (a robot touching a wall) moves to the
//! nearest free cell within the robot radius, as global_planner clears the
//! robot's own cell.

use std::sync::{Arc, Mutex, MutexGuard};

use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::{GridCell, OccupancyGrid, Pose2};
use sweeper_plan::post::world_path;
use sweeper_plan::{Algorithm, GridPlanner, Heuristic, PlanError, PlannerConfig};

use crate::args::NodeArgs;
use crate::clock::RosClock;
use crate::convert;
use crate::error::RosError;
use crate::lifecycle::{self, fatal, spawn_type_watch, FatalTx, Lifecycle};
use crate::msgs::{geometry_msgs, nav_msgs};
use crate::node;
use crate::params::Params;
use crate::tf::TfBuffer;

/// The node's default name: move_base's, whose `make_plan` it serves.
pub const NODE_NAME: &str = "move_base";

/// The node's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerNodeConfig {
    /// `~algorithm` (`astar`, `dijkstra` or `jps`) and `~heuristic` for A*
    /// (`octile`, `euclidean`, `manhattan`, `thesis`); default A* with the
    /// octile heuristic, `sweeper plan`'s default. JPS needs uniform costs
    /// (`~cost_weight:=0`).
    pub algorithm: Algorithm,
    /// `~cost_weight` (default 1.0, sweeper's; see [`PlannerConfig`]) and
    /// `~allow_unknown` (default false: a cleaning robot does not plan
    /// through unexplored space, where global_planner's default is true).
    pub planner: PlannerConfig,
    /// `~robot_radius` (default 0.177 m, the Kobuki), `~inflation_radius`
    /// (0.55 m) and `~cost_scaling_factor` (10): costmap_2d's names; see
    /// [`CostmapConfig`]. The inflation radius is at least the robot's.
    pub costmap: CostmapConfig,
    /// `~global_frame` (costmap_2d: `map`).
    pub global_frame: String,
    /// `~robot_base_frame` (costmap_2d: `base_link`).
    pub robot_base_frame: String,
    /// `~default_tolerance`: metres a goal from `move_base_simple/goal` may
    /// move to a free cell (global_planner: 0.0).
    pub default_tolerance_m: f64,
    /// `~lethal_cost_threshold`: map values from this up are obstacles,
    /// below free, negative unknown (costmap_2d's static layer: 100).
    pub lethal_cost_threshold: i8,
}

impl Default for PlannerNodeConfig {
    fn default() -> Self {
        PlannerNodeConfig {
            algorithm: Algorithm::AStar(Heuristic::Octile),
            planner: PlannerConfig::default(),
            costmap: CostmapConfig::default(),
            global_frame: "map".into(),
            robot_base_frame: "base_link".into(),
            default_tolerance_m: 0.0,
            lethal_cost_threshold: 100,
        }
    }
}

const KEYS: &[&str] = &[
    "algorithm",
    "heuristic",
    "cost_weight",
    "allow_unknown",
    "robot_radius",
    "inflation_radius",
    "cost_scaling_factor",
    "global_frame",
    "robot_base_frame",
    "default_tolerance",
    "lethal_cost_threshold",
];

impl PlannerNodeConfig {
    /// The configuration from the node's parameters, with warnings about
    /// parameters it does not know.
    pub fn from_params(p: &Params) -> Result<(Self, Vec<String>), RosError> {
        let d = PlannerNodeConfig::default();
        let bad = |name: &str, problem: String| RosError::Param {
            name: format!("~{name}"),
            problem,
        };
        let heuristic = match p.str_or("heuristic", "octile")?.as_str() {
            "octile" => Heuristic::Octile,
            "euclidean" => Heuristic::Euclidean,
            "manhattan" => Heuristic::Manhattan,
            "thesis" => Heuristic::Thesis,
            h => {
                return Err(bad(
                    "heuristic",
                    format!("expected octile, euclidean, manhattan or thesis, got {h}"),
                ))
            }
        };
        let algorithm = match p.str_or("algorithm", "astar")?.as_str() {
            "astar" => Algorithm::AStar(heuristic),
            "dijkstra" => Algorithm::Dijkstra,
            "jps" => Algorithm::Jps,
            a => {
                return Err(bad(
                    "algorithm",
                    format!("expected astar, dijkstra or jps, got {a}"),
                ))
            }
        };
        let planner = PlannerConfig {
            cost_weight: p.non_negative_or("cost_weight", d.planner.cost_weight)?,
            unknown_passable: p.bool_or("allow_unknown", d.planner.unknown_passable)?,
            ..d.planner
        };
        if algorithm == Algorithm::Jps && planner.cost_weight > 0.0 {
            return Err(bad(
                "algorithm",
                "jps needs uniform costs: set ~cost_weight to 0, or use astar".into(),
            ));
        }
        let robot_radius_m = p.non_negative_or("robot_radius", d.costmap.robot_radius_m)?;
        let costmap = CostmapConfig {
            robot_radius_m,
            inflation_radius_m: p
                .non_negative_or("inflation_radius", d.costmap.inflation_radius_m)?
                .max(robot_radius_m),
            cost_scaling_factor: p
                .non_negative_or("cost_scaling_factor", d.costmap.cost_scaling_factor)?,
        };
        let lethal = p.int_or("lethal_cost_threshold", d.lethal_cost_threshold.into(), 1)?;
        let cfg = PlannerNodeConfig {
            algorithm,
            planner,
            costmap,
            global_frame: p.str_or("global_frame", &d.global_frame)?,
            robot_base_frame: p.str_or("robot_base_frame", &d.robot_base_frame)?,
            default_tolerance_m: p.non_negative_or("default_tolerance", d.default_tolerance_m)?,
            lethal_cost_threshold: i8::try_from(lethal)
                .map_err(|_| bad("lethal_cost_threshold", format!("{lethal} is above 100")))?,
        };
        let warnings = p
            .unknown_keys(KEYS)
            .map(|k| format!("unknown parameter ~{k}; ignored"))
            .collect();
        Ok((cfg, warnings))
    }
}

/// A received map made ready to plan on.
pub struct PlanningMap {
    pub grid: OccupancyGrid,
    planner: GridPlanner,
}

impl PlanningMap {
    /// The map's inflated costmap and a planner over it.
    pub fn new(m: &nav_msgs::OccupancyGrid, cfg: &PlannerNodeConfig) -> Result<Self, String> {
        let grid = convert::grid_of(m, cfg.lethal_cost_threshold)?;
        let costmap = Costmap::from_grid(&grid, &cfg.costmap).map_err(|e| e.to_string())?;
        let planner =
            GridPlanner::from_costmap(&costmap, cfg.planner).map_err(|e| e.to_string())?;
        Ok(PlanningMap { grid, planner })
    }

    fn cell(&self, what: &str, p: &Pose2) -> Result<GridCell, String> {
        self.grid.world_to_cell(p.x, p.y).ok_or_else(|| {
            let o = self.grid.origin();
            format!(
                "{what} ({:.3}, {:.3}) m is outside the map ({:.2}..{:.2}, {:.2}..{:.2} m)",
                p.x,
                p.y,
                o.x,
                o.x + self.grid.width_m(),
                o.y,
                o.y + self.grid.height_m()
            )
        })
    }

    /// `cell` if passable, else the nearest passable cell within
    /// `radius_m`.
    fn free_near(&self, what: &str, p: &Pose2, radius_m: f64) -> Result<GridCell, String> {
        let c = self.cell(what, p)?;
        let r = radius_m / self.grid.resolution_m();
        self.planner
            .nearest_passable(c.col as i64, c.row as i64, r)
            .ok_or_else(|| {
                format!(
                    "{what} ({:.3}, {:.3}) m is in an obstacle or within the robot radius of one{}",
                    p.x,
                    p.y,
                    if radius_m > 0.0 {
                        format!(", and no free cell lies within {radius_m} m")
                    } else {
                        String::new()
                    }
                )
            })
    }

    /// The plan from `start` to `goal` (map frame); `tolerance_m` lets a
    /// blocked goal move to the nearest free cell within it.
    pub fn plan(
        &mut self,
        cfg: &PlannerNodeConfig,
        start: &Pose2,
        goal: &Pose2,
        tolerance_m: f64,
    ) -> Result<Vec<Pose2>, String> {
        let s = self.free_near("start", start, cfg.costmap.robot_radius_m)?;
        let g = self.free_near("goal", goal, tolerance_m)?;
        let plan = self
            .planner
            .plan(s, g, cfg.algorithm)
            .map_err(|e| match e {
                PlanError::NoPath => format!(
                    "no path from ({:.3}, {:.3}) to ({:.3}, {:.3}) m on the map",
                    start.x, start.y, goal.x, goal.y
                ),
                e => e.to_string(),
            })?;
        let mut poses = world_path(&self.grid, &plan.cells).poses;
        if let Some(last) = poses.last_mut() {
            last.yaw = goal.yaw;
        }
        Ok(poses)
    }
}

struct Shared {
    cfg: PlannerNodeConfig,
    name: String,
    map: Mutex<Option<PlanningMap>>,
    tf: Arc<Mutex<TfBuffer>>,
    clock: RosClock,
    plans: tokio::sync::mpsc::UnboundedSender<nav_msgs::Path>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// `p` in the frame `global`: as given when its frame is `global` (or
/// empty), else through the latest transform between the two on `tf`.
fn to_global(
    tf: &TfBuffer,
    global: &str,
    what: &str,
    p: &geometry_msgs::PoseStamped,
) -> Result<Pose2, String> {
    let frame = p.header.frame_id.trim_start_matches('/');
    let pose = convert::pose_of(&p.pose);
    if frame.is_empty() || frame == global {
        return Ok(pose);
    }
    let (_, t) = tf.lookup_latest(global, frame).map_err(|e| {
        format!("the {what} is in frame {frame:?}, and tf has no transform from it to {global:?} (~global_frame): {e}")
    })?;
    Ok(t.compose(&pose))
}

impl Shared {
    /// A pose in `~global_frame` (see [`to_global`]).
    fn in_global_frame(&self, what: &str, p: &geometry_msgs::PoseStamped) -> Result<Pose2, String> {
        to_global(&lock(&self.tf), &self.cfg.global_frame, what, p)
    }

    fn robot_pose(&self) -> Result<Pose2, String> {
        let c = &self.cfg;
        lock(&self.tf)
            .lookup_latest(&c.global_frame, &c.robot_base_frame)
            .map(|(_, p)| p)
            .map_err(|e| format!("no robot pose on tf ({e})"))
    }

    /// Plans and publishes; an empty plan (and an `error:` line) when it
    /// cannot.
    fn answer(
        &self,
        what: &str,
        start: Option<&geometry_msgs::PoseStamped>,
        goal: &geometry_msgs::PoseStamped,
        tolerance_m: f64,
    ) -> nav_msgs::Path {
        let poses = (|| {
            let start = match start {
                Some(s) if !s.header.frame_id.is_empty() => self.in_global_frame("start", s)?,
                _ => self.robot_pose()?,
            };
            let goal = self.in_global_frame("goal", goal)?;
            let mut map = lock(&self.map);
            let map = map
                .as_mut()
                .ok_or("no map has been received on the map topic yet")?;
            map.plan(&self.cfg, &start, &goal, tolerance_m)
        })()
        .unwrap_or_else(|e| {
            eprintln!("error: {}: {what}: {e}; the plan is empty", self.name);
            Vec::new()
        });
        let path = convert::path_msg(
            &poses,
            &self.cfg.global_frame,
            self.clock.now_s().unwrap_or(0.0),
        );
        let _ = self.plans.send(path.clone());
        path
    }
}

/// Runs the node until SIGINT/SIGTERM; returns the final counts.
pub fn run(args: &NodeArgs) -> Result<String, RosError> {
    lifecycle::run(args, run_async(args))
}

async fn run_async(args: &NodeArgs) -> Result<String, RosError> {
    let mut life = Lifecycle::new();
    let Some((nh, params, clock)) = life.start(args).await? else {
        return Ok("stopped before the master was reached".into());
    };
    let (cfg, warnings) = PlannerNodeConfig::from_params(&params)?;
    lifecycle::warn_all(args, &warnings);
    let mw = |what: &str, e: roslibrust::ros1::NodeError| RosError::middleware(what, e);
    let (plans_tx, mut plans_rx) = tokio::sync::mpsc::unbounded_channel();
    let shared = Arc::new(Shared {
        cfg,
        name: args.name.clone(),
        map: Mutex::new(None),
        tf: Arc::new(Mutex::new(TfBuffer::default())),
        clock: clock.clone(),
        plans: plans_tx,
    });
    let plan_topic = args.resolve("plan");
    let plan_pub = nh
        .advertise::<nav_msgs::Path>(&plan_topic, 10, false)
        .await
        .map_err(|e| mw("advertising plan", e))?;
    let mut tasks = tokio::task::JoinSet::new();
    {
        let tx: FatalTx = life.fatal_tx();
        tasks.spawn(async move {
            while let Some(p) = plans_rx.recv().await {
                if let Err(e) = plan_pub.publish(&p).await {
                    fatal(&tx, RosError::middleware("publishing plan", e));
                    return;
                }
            }
        });
    }
    lifecycle::feed_tf(&nh, args, &mut tasks, &shared.tf, || {}).await?;
    lifecycle::follow_clock(&nh, args, &mut tasks, &clock).await?;
    let map_topic = args.resolve("map");
    {
        let mut sub = nh
            .subscribe::<nav_msgs::OccupancyGrid>(&map_topic, 1)
            .await
            .map_err(|e| mw("subscribing to map", e))?;
        let sh = shared.clone();
        tasks.spawn(async move {
            while let Some(m) = sub.next().await {
                let Ok(m) = m else { continue };
                let sh2 = sh.clone();
                let built = tokio::task::spawn_blocking(move || {
                    let r = PlanningMap::new(&m, &sh2.cfg);
                    (r, m.info, m.header.frame_id)
                })
                .await;
                let Ok((r, info, frame)) = built else { continue };
                match r {
                    Ok(pm) => {
                        eprintln!(
                            "note: {}: map {}x{} at {} m received",
                            sh.name, info.width, info.height, info.resolution
                        );
                        let f = frame.trim_start_matches('/');
                        if !f.is_empty() && f != sh.cfg.global_frame {
                            eprintln!(
                                "warning: {}: the map is in frame {f:?}, plans are made in {:?} (~global_frame)",
                                sh.name, sh.cfg.global_frame
                            );
                        }
                        *lock(&sh.map) = Some(pm);
                    }
                    Err(e) => eprintln!("error: {}: the map is unusable: {e}", sh.name),
                }
            }
        });
    }
    let goal_topic = args.resolve("move_base_simple/goal");
    {
        let mut sub = nh
            .subscribe::<geometry_msgs::PoseStamped>(&goal_topic, 10)
            .await
            .map_err(|e| mw("subscribing to move_base_simple/goal", e))?;
        let sh = shared.clone();
        tasks.spawn(async move {
            while let Some(m) = sub.next().await {
                let Ok(goal) = m else { continue };
                let sh2 = sh.clone();
                let _ = tokio::task::spawn_blocking(move || {
                    sh2.answer("goal", None, &goal, sh2.cfg.default_tolerance_m)
                })
                .await;
            }
        });
    }
    // A publisher of another type on the topics read is an error, not a wait.
    {
        let (nh, mt, gt) = (nh.clone(), map_topic.clone(), goal_topic.clone());
        spawn_type_watch(&mut tasks, life.fatal_tx(), move || {
            let (nh, mt, gt) = (nh.clone(), mt.clone(), gt.clone());
            async move {
                node::check_topic_type::<nav_msgs::OccupancyGrid>(&nh, &mt).await?;
                node::check_topic_type::<geometry_msgs::PoseStamped>(&nh, &gt).await
            }
        });
    }
    let service = args.resolve("~make_plan");
    let served = shared.clone();
    let _service = nh
        .advertise_service::<nav_msgs::GetPlan, _>(&service, move |req| {
            Ok(nav_msgs::GetPlanResponse {
                plan: served.answer(
                    "make_plan",
                    Some(&req.start),
                    &req.goal,
                    f64::from(req.tolerance).max(0.0),
                ),
            })
        })
        .await
        .map_err(|e| mw("serving make_plan", e))?;
    eprintln!(
        "note: {} ready: map on {map_topic}, goals on {goal_topic}, plans on {plan_topic}, service {service}",
        args.name
    );
    let result = life.until_stopped().await;
    tasks.abort_all();
    while tasks.join_next().await.is_some() {}
    drop(nh);
    result.map(|()| "stopped".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;
    use sweeper_map::CellState;

    #[test]
    fn poses_in_another_frame_come_through_tf_or_are_refused() {
        let stamped = |frame: &str, x: f64, y: f64, yaw: f64| geometry_msgs::PoseStamped {
            header: convert::header(frame, 0.0),
            pose: convert::pose_msg(&Pose2::new(x, y, yaw)),
        };
        let mut tf = TfBuffer::default();
        // odom sits at (1, 2) in map, turned a quarter turn.
        let half = std::f64::consts::FRAC_PI_2;
        tf.insert("map", "odom", 5.0, Pose2::new(1.0, 2.0, half), false);
        let p = to_global(&tf, "map", "goal", &stamped("odom", 1.0, 0.0, 0.0)).unwrap();
        assert!(
            (p.x - 1.0).abs() < 1e-9 && (p.y - 3.0).abs() < 1e-9 && (p.yaw - half).abs() < 1e-9,
            "{p:?}"
        );
        for frame in ["map", "/map", ""] {
            let p = to_global(&tf, "map", "goal", &stamped(frame, 4.0, 5.0, 0.5)).unwrap();
            assert!(
                (p.x - 4.0).abs() < 1e-9 && (p.y - 5.0).abs() < 1e-9 && (p.yaw - 0.5).abs() < 1e-9
            );
        }
        let e = to_global(&tf, "map", "goal", &stamped("camera", 0.0, 0.0, 0.0)).unwrap_err();
        assert!(
            e.contains("\"camera\"") && e.contains("no transform"),
            "{e}"
        );
    }

    #[test]
    fn parameters_choose_the_algorithm_and_the_costmap() {
        let (d, w) = PlannerNodeConfig::from_params(&Params::default()).unwrap();
        assert_eq!(d, PlannerNodeConfig::default());
        assert!(w.is_empty());
        let (c, w) = PlannerNodeConfig::from_params(&Params::from_pairs(&[
            ("algorithm", ParamValue::Str("jps".into())),
            ("cost_weight", ParamValue::Int(0)),
            ("robot_radius", ParamValue::Double(0.7)),
            ("planner_frequency", ParamValue::Double(1.0)),
        ]))
        .unwrap();
        assert_eq!(c.algorithm, Algorithm::Jps);
        assert_eq!(c.costmap.robot_radius_m, 0.7);
        assert_eq!(c.costmap.inflation_radius_m, 0.7, "at least the robot's");
        assert!(w.len() == 1 && w[0].contains("~planner_frequency"), "{w:?}");
        for (kv, key) in [
            (
                vec![("algorithm", ParamValue::Str("rrt".into()))],
                "~algorithm",
            ),
            (
                vec![("algorithm", ParamValue::Str("jps".into()))],
                "~algorithm",
            ),
            (
                vec![("heuristic", ParamValue::Str("zero".into()))],
                "~heuristic",
            ),
            (
                vec![("robot_radius", ParamValue::Double(-0.1))],
                "~robot_radius",
            ),
            (
                vec![("allow_unknown", ParamValue::Int(1))],
                "~allow_unknown",
            ),
        ] {
            let e = PlannerNodeConfig::from_params(&Params::from_pairs(&kv))
                .unwrap_err()
                .to_string();
            assert!(e.contains(key), "{e}");
        }
    }

    /// A 40×20 room at 0.1 m with a wall at column 20 open in rows 2..5.
    fn room() -> nav_msgs::OccupancyGrid {
        let (w, h) = (40usize, 20usize);
        let cells = (0..w * h)
            .map(|i| {
                let (c, r) = (i % w, i / w);
                if c == 0 || r == 0 || c == w - 1 || r == h - 1 || (c == 20 && !(2..5).contains(&r))
                {
                    CellState::Occupied
                } else {
                    CellState::Free
                }
            })
            .collect();
        let g = OccupancyGrid::from_cells(w, h, 0.1, Pose2::new(0.0, 0.0, 0.0), cells).unwrap();
        convert::grid_msg(&g, "map", 0.0)
    }

    #[test]
    fn plans_go_through_the_gap_and_blocked_goals_are_refused() {
        let cfg = PlannerNodeConfig {
            costmap: CostmapConfig {
                robot_radius_m: 0.15,
                inflation_radius_m: 0.15,
                ..CostmapConfig::default()
            },
            ..PlannerNodeConfig::default()
        };
        let mut m = PlanningMap::new(&room(), &cfg).unwrap();
        let (s, g) = (Pose2::new(0.55, 1.55, 0.0), Pose2::new(3.55, 1.55, 1.0));
        let p = m.plan(&cfg, &s, &g, 0.0).unwrap();
        let first = p.first().unwrap();
        let last = p.last().unwrap();
        assert!(
            (first.x - 0.55).abs() < 1e-6 && (last.x - 3.55).abs() < 1e-6,
            "{first:?} .. {last:?}"
        );
        assert_eq!(last.yaw, 1.0, "the goal's heading");
        // Through the gap (rows 2..5), in its one row clear of the robot
        // radius (row 3, y 0.35 m).
        let gap: Vec<&Pose2> = p.iter().filter(|q| (q.x - 2.05).abs() < 1e-6).collect();
        assert!(gap.len() == 1 && (gap[0].y - 0.35).abs() < 1e-6, "{gap:?}");
        // A goal in the wall: refused without tolerance, moved with it.
        let wall = Pose2::new(2.05, 1.55, 0.0);
        let e = m.plan(&cfg, &s, &wall, 0.0).unwrap_err();
        assert!(e.contains("goal") && e.contains("obstacle"), "{e}");
        assert!(m.plan(&cfg, &s, &wall, 0.25).is_ok());
        let e = m
            .plan(&cfg, &s, &Pose2::new(9.0, 1.0, 0.0), 0.0)
            .unwrap_err();
        assert!(e.contains("outside the map"), "{e}");
    }
}
