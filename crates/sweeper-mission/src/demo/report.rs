//! The mission's numbers: `report.json` (every score, for machines and
//! tests) and `report.md` (the same for a person).
//!
//! Scores without a cleaning run (`sweeper demo --no-clean`) are `null`.
//! `cpu_s` holds the CPU seconds the caller measured per stage
//! ([`super::Stage::key`]).

use super::{DemoConfig, DemoRun};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One hidden obstacle, as the report lists it.
#[derive(Debug, Clone, Serialize)]
pub struct HiddenEntry {
    pub kind: &'static str,
    pub x_m: f64,
    pub y_m: f64,
    pub size_x_m: f64,
    pub size_y_m: f64,
    pub height_m: f64,
}

/// Everything `report.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct DemoReport {
    pub world: String,
    pub seed: u64,
    pub disparity_steps: bool,
    pub robot_radius_m: f64,
    /// The cleaning tool's radius: the Kobuki cleans its whole footprint.
    pub tool_radius_m: f64,
    // The mapping lap and SLAM.
    pub scans: usize,
    pub simulated_s: f64,
    pub lap_driven_m: f64,
    pub odometry_final_error_m: f64,
    pub slam_final_error_m: f64,
    pub slam_ate_rmse_m: f64,
    /// Share of the cells both the SLAM map and the true world call known
    /// on which they agree ([`crate::eval::map_agreement`]).
    pub map_cell_agreement: f64,
    /// The same, under its earlier name.
    pub map_agreement: f64,
    pub map_cells_compared: usize,
    pub map_false_occupied: f64,
    pub map_false_free: f64,
    // The A* leg.
    pub astar_from_px: (i64, i64),
    pub astar_to_px: (i64, i64),
    pub astar_length_m: f64,
    pub astar_ms: f64,
    pub astar_status: String,
    pub astar_end_error_m: f64,
    // The plan.
    pub coverage_planned: f64,
    /// The same, under its earlier name.
    pub coverage: f64,
    pub coverage_repeat_fraction: f64,
    pub coverage_path_m: f64,
    pub coverage_turns: usize,
    pub coverage_cells: usize,
    pub coverage_ms: f64,
    pub coverage_samples_colliding_in_true_world: usize,
    pub return_path_m: f64,
    // Hidden obstacles.
    pub hidden_obstacles: Vec<HiddenEntry>,
    // The cleaning run.
    /// The true trajectory's tool discs over all the true world's reachable
    /// coverable floor, mapped or not (issue 15's definition;
    /// [`crate::clean::CleanRun::coverage_executed`]).
    pub coverage_executed: Option<f64>,
    /// Share of the covered mapped floor cleaned twice or more.
    pub repeat_fraction: Option<f64>,
    /// The same over only the coverable floor the saved map knows
    /// ([`crate::eval::executed_coverage`]): what the robot could have
    /// planned for.
    pub coverage_executed_mapped_floor: Option<f64>,
    pub driven_m: Option<f64>,
    pub cleaning_time_s: Option<f64>,
    /// Control steps with an obstacle (on the map or at the scan's height)
    /// within the robot radius of the true centre: must be 0.
    pub collisions: Option<usize>,
    /// Contacts with the low hidden objects (bumper only).
    pub bumps: Option<usize>,
    /// Bumper contacts the navigator counted (any obstacle).
    pub bumper_contacts: Option<usize>,
    /// Times the true robot's disc touched any true obstacle (the
    /// simulator stops it there; [`crate::eval::obstacle_contacts`]).
    pub obstacle_contacts: Option<usize>,
    pub localisation_rmse_m: Option<f64>,
    pub localisation_max_error_m: Option<f64>,
    pub cross_track_rmse_m: Option<f64>,
    pub pieces_done: Option<usize>,
    pub pieces_skipped: Option<usize>,
    /// Skipped stretches cleaned at the revisit, and those the robot's
    /// costmap shows no way to.
    pub pieces_revisited: Option<usize>,
    pub pieces_unreachable: Option<usize>,
    /// Pieces of the plan never started (time budget or stuck), and
    /// whether the run stopped because the robot was stuck.
    pub pieces_not_started: Option<usize>,
    pub stuck: Option<bool>,
    /// Plan length skipped on the first pass, cleaned at the revisit, and
    /// found unreachable, m ([`crate::clean::CleanRun::skipped_m`]).
    pub skipped_m: Option<f64>,
    pub revisited_m: Option<f64>,
    pub unreachable_m: Option<f64>,
    /// The edge pass: planned length, and length driven to the end, m.
    pub edge_pass_planned_m: Option<f64>,
    pub edge_pass_done_m: Option<f64>,
    pub returned_home: Option<bool>,
    /// Simulated cleaning time over the cleaning stage's CPU time.
    pub cleaning_sim_per_cpu: Option<f64>,
    /// Process CPU seconds (user + system, every thread) per stage, each
    /// stage timed once from its start to its end.
    pub cpu_s: BTreeMap<&'static str, f64>,
    /// Process CPU seconds of the whole mission run (the stages and the
    /// scoring between them; not the pictures or writing the files).
    pub cpu_total_s: f64,
    /// "complete", "partly done: why", or "not cleaned".
    pub status: String,
}

impl DemoReport {
    /// The report of `run`.
    pub fn new(
        run: &DemoRun,
        world: &str,
        cfg: &DemoConfig,
        cpu_s: BTreeMap<&'static str, f64>,
        cpu_total_s: f64,
    ) -> DemoReport {
        let m = &run.plan.metrics;
        let c = run.clean.as_ref();
        let cleaning_cpu = cpu_s.get("cleaning").copied();
        DemoReport {
            world: world.to_string(),
            seed: cfg.seed,
            disparity_steps: cfg.disparity_steps,
            robot_radius_m: cfg.robot.body_radius_m,
            tool_radius_m: cfg.robot.body_radius_m,
            scans: run.lap.recording.scan_count(),
            simulated_s: run.simulated_s(),
            lap_driven_m: run.lap.distance_m,
            odometry_final_error_m: run.lap.final_position_error_m(),
            slam_final_error_m: run.trajectory.final_m,
            slam_ate_rmse_m: run.trajectory.rmse_m,
            map_cell_agreement: run.agreement.fraction(),
            map_agreement: run.agreement.fraction(),
            map_cells_compared: run.agreement.both_known,
            map_false_occupied: run.agreement.false_occupied_fraction(),
            map_false_free: run.agreement.false_free_fraction(),
            astar_from_px: run.astar.from_px,
            astar_to_px: run.astar.to_px,
            astar_length_m: run.astar.length_m,
            astar_ms: run.astar.astar_ms,
            astar_status: run.astar.status.clone(),
            astar_end_error_m: run.astar.end_error_m,
            coverage_planned: m.coverage,
            coverage: m.coverage,
            coverage_repeat_fraction: m.repeat_fraction,
            coverage_path_m: m.path_length_m,
            coverage_turns: m.turns,
            coverage_cells: m.cells,
            coverage_ms: m.compute_ms,
            coverage_samples_colliding_in_true_world: run.colliding_samples,
            return_path_m: run.home_length_m(),
            hidden_obstacles: run
                .hidden
                .obstacles
                .iter()
                .map(|o| HiddenEntry {
                    kind: o.kind.label(),
                    x_m: o.x_m,
                    y_m: o.y_m,
                    size_x_m: o.size_x_m,
                    size_y_m: o.size_y_m,
                    height_m: o.height_m,
                })
                .collect(),
            coverage_executed: c.map(|c| c.coverage_executed),
            coverage_executed_mapped_floor: run.executed.as_ref().map(|e| e.coverage),
            repeat_fraction: run.executed.as_ref().map(|e| e.repeat_fraction),
            driven_m: c.map(|c| c.driven_m),
            cleaning_time_s: c.map(|c| c.cleaning_time_s),
            collisions: c.map(|_| run.collisions),
            bumps: c.map(|_| run.bumps),
            bumper_contacts: c.map(|c| c.bumps),
            obstacle_contacts: c.map(|_| run.obstacle_contacts),
            localisation_rmse_m: c.map(|c| c.localisation_rmse_m),
            localisation_max_error_m: c.map(|c| c.localisation_max_error_m),
            cross_track_rmse_m: c.map(|c| c.cross_track_rmse_m),
            pieces_done: c.map(|c| c.pieces_done),
            pieces_skipped: c.map(|c| c.pieces_skipped),
            pieces_revisited: c.map(|c| c.pieces_revisited),
            pieces_unreachable: c.map(|c| c.pieces_unreachable),
            pieces_not_started: c.map(|c| c.pieces_not_started),
            stuck: c.map(|c| c.stuck),
            skipped_m: c.map(|c| c.skipped_m),
            revisited_m: c.map(|c| c.revisited_m),
            unreachable_m: c.map(|c| c.unreachable_m),
            edge_pass_planned_m: c.map(|c| c.edge_pass_planned_m),
            edge_pass_done_m: c.map(|c| c.edge_pass_done_m),
            returned_home: c.map(|c| c.returned_home),
            cleaning_sim_per_cpu: c
                .zip(cleaning_cpu)
                .filter(|(_, cpu)| *cpu > 0.0)
                .map(|(c, cpu)| c.cleaning_time_s / cpu),
            cpu_s,
            cpu_total_s,
            status: c.map_or_else(|| "not cleaned".to_string(), |c| c.status.clone()),
        }
    }

    /// The report for a person (Markdown).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let opt = |v: Option<f64>, digits: usize| {
            v.map_or_else(|| "–".to_string(), |v| format!("{v:.digits$}"))
        };
        let pct =
            |v: Option<f64>| v.map_or_else(|| "–".to_string(), |v| format!("{:.1} %", 100.0 * v));
        let _ = writeln!(s, "# sweeper demo: {} (seed {})\n", self.world, self.seed);
        let _ = writeln!(s, "**Status:** {}\n", self.status);
        let _ = writeln!(
            s,
            "Robot radius {:.3} m, cleaning tool radius {:.3} m.\n",
            self.robot_radius_m, self.tool_radius_m
        );
        let _ = writeln!(s, "| stage | result |\n|---|---|");
        let _ = writeln!(
            s,
            "| mapping lap | {} Kinect scans, {:.1} s simulated, {:.1} m; odometry ends {:.2} m off |",
            self.scans, self.simulated_s, self.lap_driven_m, self.odometry_final_error_m
        );
        let _ = writeln!(
            s,
            "| SLAM | trajectory RMSE {:.3} m; map agrees with the true world on {:.1} % of {} cells ({:.1} % falsely occupied, {:.1} % falsely free) |",
            self.slam_ate_rmse_m,
            100.0 * self.map_cell_agreement,
            self.map_cells_compared,
            100.0 * self.map_false_occupied,
            100.0 * self.map_false_free
        );
        let _ = writeln!(
            s,
            "| A* leg | pixel {:?} → {:?}: {:.2} m in {:.2} ms; driven: {} (ends {:.2} m from the goal) |",
            self.astar_from_px,
            self.astar_to_px,
            self.astar_length_m,
            self.astar_ms,
            self.astar_status,
            self.astar_end_error_m
        );
        let _ = writeln!(
            s,
            "| coverage plan | {} cells, {:.1} % of the SLAM map's coverable floor, {:.1} m, {} turns, {:.0} ms; {} path samples touch the true world's obstacles |",
            self.coverage_cells,
            100.0 * self.coverage_planned,
            self.coverage_path_m,
            self.coverage_turns,
            self.coverage_ms,
            self.coverage_samples_colliding_in_true_world
        );
        let hidden: Vec<String> = self
            .hidden_obstacles
            .iter()
            .map(|o| {
                format!(
                    "{} {:.2}×{:.2}×{:.2} m at ({:.2}, {:.2})",
                    o.kind, o.size_x_m, o.size_y_m, o.height_m, o.x_m, o.y_m
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "| hidden obstacles | {} |",
            if hidden.is_empty() {
                "none".to_string()
            } else {
                hidden.join("; ")
            }
        );
        let _ = writeln!(
            s,
            "| cleaning | {} of the true reachable coverable floor ({} of the part the map knows), repeat {}, {} m driven in {} s simulated; {} collisions (a true obstacle cell centre inside the body), {} bumps (low objects), {} bumper contacts |",
            pct(self.coverage_executed),
            pct(self.coverage_executed_mapped_floor),
            pct(self.repeat_fraction),
            opt(self.driven_m, 1),
            opt(self.cleaning_time_s, 0),
            self.collisions.map_or("–".into(), |v| v.to_string()),
            self.bumps.map_or("–".into(), |v| v.to_string()),
            self.bumper_contacts.map_or("–".into(), |v| v.to_string()),
        );
        if let Some(n) = self.obstacle_contacts {
            let _ = writeln!(
                s,
                "| contacts | the robot's disc touched an obstacle: {n} contacts (the simulator stops the disc at an obstacle's edge, so collisions stay 0 by geometry and this is the count to watch) |"
            );
        }
        let _ = writeln!(
            s,
            "| localisation and control | RMSE {} m (max {} m), cross-track RMSE {} m |",
            opt(self.localisation_rmse_m, 3),
            opt(self.localisation_max_error_m, 2),
            opt(self.cross_track_rmse_m, 3)
        );
        if let (Some(sk), Some(rv), Some(un), Some(left)) = (
            self.skipped_m,
            self.revisited_m,
            self.unreachable_m,
            self.pieces_skipped,
        ) {
            let _ = writeln!(
                s,
                "| skipped and revisited | the lanes skipped {sk:.1} m of the plan at blockages; the revisit cleaned {rv:.1} m ({} stretches), {un:.1} m has no way in on the robot's costmap ({} stretches), {left} stretches left |",
                self.pieces_revisited.unwrap_or(0),
                self.pieces_unreachable.unwrap_or(0),
            );
        }
        if let (Some(p), Some(d)) = (self.edge_pass_planned_m, self.edge_pass_done_m) {
            let _ = writeln!(
                s,
                "| edge pass | {d:.1} m of its {p:.1} m driven to the end of their pieces |"
            );
        }
        let cpu: Vec<String> = self
            .cpu_s
            .iter()
            .map(|(k, v)| format!("{k} {v:.1} s"))
            .collect();
        let _ = writeln!(
            s,
            "| CPU (process, every thread) | {}; the mission {:.1} s |",
            cpu.join(", "),
            self.cpu_total_s
        );
        let _ = writeln!(
            s,
            "\nPictures: `slam.png` (map, odometry/SLAM/true trajectories), `astar.png` (the A* leg), `cover.png` (plan and cells), `cleaned.png` (passes per cell; missed floor red; hidden obstacles outlined). The true world with the hidden obstacles is `world.yaml`; `sweeper eval coverage` can re-score any run against it."
        );
        s
    }
}
