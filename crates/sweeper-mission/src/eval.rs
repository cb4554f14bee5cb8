//! Scoring against the truth: how a map the robot built agrees with the
//! true world, how far an estimated trajectory lies from the true one, and
//! where a planned path would make the real robot touch an obstacle.
//!
//! These are the evaluator's definitions, independent of how the map, the
//! trajectory or the path were made; commands (`sweeper demo`) and tests
//! call them.

use serde::Serialize;
use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_sim::World;

/// How a map agrees with the true world, cell by cell.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct MapAgreement {
    /// Cells that both call known (free or occupied).
    pub both_known: usize,
    /// Of those, the map calls occupied where the world is free.
    pub false_occupied: usize,
    /// Of those, the map calls free where the world is blocked.
    pub false_free: usize,
}

impl MapAgreement {
    /// Share of the cells both call known on which they agree (0 when none
    /// is compared).
    pub fn fraction(&self) -> f64 {
        let bad = self.false_occupied + self.false_free;
        (self.both_known - bad.min(self.both_known)) as f64 / self.both_known.max(1) as f64
    }
    /// Share of the compared cells the map falsely calls occupied.
    pub fn false_occupied_fraction(&self) -> f64 {
        self.false_occupied as f64 / self.both_known.max(1) as f64
    }
    /// Share of the compared cells the map falsely calls free.
    pub fn false_free_fraction(&self) -> f64 {
        self.false_free as f64 / self.both_known.max(1) as f64
    }
}

/// Compares `map` with the true world on every cell `map` calls known, at
/// the map cell's centre. The map must be in the world frame (a SLAM map is
/// when odometry starts at the true start pose).
///
/// The truth is the world's grid as the robot meets it: occupied where an
/// obstacle reaches below the robot's body height. That is also what a
/// scan at the Kinect's height sees for obstacles that stand on the floor
/// (walls, table legs, chairs, cabinets), while a table top above the body
/// neither stops the robot nor shows in the scan, so the floor under it is
/// free in both. Cells outside the world's grid count as blocked, as the
/// simulator treats them (a map cell cleared beyond the walls is an error,
/// not left out); cells the world calls unknown are not compared.
pub fn map_agreement(map: &OccupancyGrid, world: &World) -> MapAgreement {
    let truth = world.grid();
    let mut a = MapAgreement::default();
    for (cell, s) in map.iter() {
        if s == CellState::Unknown {
            continue;
        }
        let (x, y) = map.cell_center(cell);
        let t = truth
            .world_to_cell(x, y)
            .and_then(|tc| truth.get(tc))
            .unwrap_or(CellState::Occupied);
        if t == CellState::Unknown {
            continue;
        }
        a.both_known += 1;
        match (s, t) {
            (CellState::Occupied, CellState::Free) => a.false_occupied += 1,
            (CellState::Free, CellState::Occupied) => a.false_free += 1,
            _ => {}
        }
    }
    a
}

/// Position error of an estimated trajectory against the truth.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TrajectoryError {
    /// Poses compared.
    pub poses: usize,
    /// Root mean square of the position errors, m (absolute trajectory
    /// error without alignment: both are in the same frame).
    pub rmse_m: f64,
    /// Position error of the last compared pose, m.
    pub final_m: f64,
}

/// Compares `estimate[i]` with `truth[i]` (paired by index; the shorter
/// one sets how many are compared) by position. No alignment is done: the
/// estimate must already be in the truth's frame.
pub fn trajectory_error(estimate: &[Pose2], truth: &[Pose2]) -> TrajectoryError {
    let errors: Vec<f64> = estimate
        .iter()
        .zip(truth)
        .map(|(e, t)| e.distance(t))
        .collect();
    let rmse_m = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    TrajectoryError {
        poses: errors.len(),
        rmse_m,
        final_m: errors.last().copied().unwrap_or(0.0),
    }
}

/// Points every `step_m` (or closer) along the polyline `path` where a disc
/// of `radius_m` (the robot body) would overlap an obstacle of the true
/// world. Each segment is sampled from its start, exclusive of its end; the
/// path's last point is not sampled.
pub fn colliding_samples(world: &World, path: &[(f64, f64)], radius_m: f64, step_m: f64) -> usize {
    let mut n = 0;
    for w in path.windows(2) {
        let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        let k = (len / step_m).ceil().max(1.0) as usize;
        for i in 0..k {
            let f = i as f64 / k as f64;
            let (x, y) = (
                w[0].0 + f * (w[1].0 - w[0].0),
                w[0].1 + f * (w[1].1 - w[0].1),
            );
            n += usize::from(!world.disc_is_free(x, y, radius_m));
        }
    }
    n
}

/// Control steps at which some blocked cell centre of `world` lies within
/// `radius_m` of the robot's true centre (issue 15's collision count).
/// Give it the obstacles the robot must never touch: those on its map or
/// at its scan's height.
///
/// In sweeper's simulator this stays 0 by geometry: the simulator stops
/// the body's disc before it overlaps any blocked cell's square, and a
/// cell's centre lies inside its square, so it is strictly farther from the
/// robot's centre than the square is. The count that shows the robot
/// driving into things there is [`obstacle_contacts`].
pub fn collisions(world: &World, truth: &[(f64, Pose2)], radius_m: f64) -> usize {
    truth
        .iter()
        .filter(|(_, p)| collides(world, *p, radius_m))
        .count()
}

/// True when some blocked cell centre of `world` lies within `radius_m` of
/// `p`: one control step of [`collisions`].
pub fn collides(world: &World, p: Pose2, radius_m: f64) -> bool {
    centre_within(world, |c, r| world.is_blocked(c, r), p, radius_m)
}

/// Times the robot's disc (`radius_m`) touched any obstacle of `world`, to
/// within `touch_m` ([`contacts`] with every blocked cell marked): each
/// approach counts once, whether the bumper fired or not.
pub fn obstacle_contacts(
    world: &World,
    truth: &[(f64, Pose2)],
    radius_m: f64,
    touch_m: f64,
) -> usize {
    contacts(world, world.blocked(), truth, radius_m, touch_m)
}

/// Contacts with the cells `marked` (grid order of `world`): the number of
/// times the body (a disc of `radius_m`) comes within `touch_m` of one of
/// their squares after being farther (each approach counts once).
pub fn contacts(
    world: &World,
    marked: &[bool],
    truth: &[(f64, Pose2)],
    radius_m: f64,
    touch_m: f64,
) -> usize {
    let w = world.width() as i64;
    let is_marked = |c: i64, r: i64| {
        world.grid().contains(c, r) && marked.get((r * w + c) as usize).copied().unwrap_or(false)
    };
    let res = world.resolution_m();
    let reach = radius_m + touch_m;
    let mut n = 0;
    let mut was = false;
    for (_, p) in truth {
        let (gx, gy) = world.grid().world_to_grid_f(p.x, p.y);
        let k = (reach / res).ceil() as i64 + 1;
        let (c0, r0) = (gx.floor() as i64, gy.floor() as i64);
        let mut touching = false;
        'cells: for r in r0 - k..=r0 + k {
            for c in c0 - k..=c0 + k {
                if !is_marked(c, r) {
                    continue;
                }
                let dx = (gx - gx.clamp(c as f64, (c + 1) as f64)) * res;
                let dy = (gy - gy.clamp(r as f64, (r + 1) as f64)) * res;
                if dx.hypot(dy) <= reach {
                    touching = true;
                    break 'cells;
                }
            }
        }
        n += usize::from(touching && !was);
        was = touching;
    }
    n
}

/// True when a cell with `hit(col, row)` has its centre within `radius_m`
/// of `p`.
fn centre_within(world: &World, hit: impl Fn(i64, i64) -> bool, p: Pose2, radius_m: f64) -> bool {
    let (c, r) = world.cell_of(p.x, p.y);
    let k = (radius_m / world.resolution_m()).ceil() as i64 + 1;
    for dr in -k..=k {
        for dc in -k..=k {
            let (cc, rr) = (c + dc, r + dr);
            if cc < 0 || rr < 0 || !world.grid().contains(cc, rr) || !hit(cc, rr) {
                continue;
            }
            let (x, y) = world.cell_center(cc as usize, rr as usize);
            if (x - p.x).hypot(y - p.y) <= radius_m {
                return true;
            }
        }
    }
    false
}

/// What a run really cleaned, per cell of the true world.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutedCoverage {
    /// Share of the scored floor the tool passed over at least once.
    pub coverage: f64,
    /// Share of the covered scored floor passed over twice or more.
    pub repeat_fraction: f64,
    /// Cells scored: the true world's coverable floor (issue 15 item 6:
    /// free cells within the tool radius of a reachable, collision-free
    /// robot centre) that the robot's map knows.
    pub scored: Vec<bool>,
    /// Tool passes per cell (grid order of the true world).
    pub passes: Vec<u16>,
}

/// Scores the true trajectory `truth` (its first pose is where the run
/// started) on the true world: the tool discs over the world's coverable
/// floor, counted only where the robot's `map` is known (free or
/// occupied). Floor the robot never mapped (a corridor behind a door, say)
/// was not its job; everything it mapped, or should have, is scored —
/// including the floor the hidden obstacles' surroundings leave coverable.
pub fn executed_coverage(
    world: &World,
    map: &OccupancyGrid,
    truth: &[(f64, Pose2)],
    robot_radius_m: f64,
    tool_radius_m: f64,
) -> Result<ExecutedCoverage, sweeper_cover::CoverError> {
    let grid = world.grid();
    let cfg = sweeper_cover::CoverConfig {
        robot_radius_m,
        tool_radius_m,
        ..sweeper_cover::CoverConfig::default()
    };
    let start = truth.first().map(|p| p.1).unwrap_or_default();
    let space = sweeper_cover::cspace::build_space(
        grid,
        &cfg,
        Some(grid.world_to_grid_f(start.x, start.y)),
    )?;
    let pts: Vec<(f64, f64)> = truth
        .iter()
        .map(|(_, p)| grid.world_to_grid_f(p.x, p.y))
        .collect();
    let (w, h) = (grid.width(), grid.height());
    let passes = sweeper_cover::metrics::sweep_passes(&pts, space.tool_radius_cells, w, h);
    let scored: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = world.cell_center(i % w, i / w);
            space.coverable.data[i]
                && map
                    .world_to_cell(x, y)
                    .and_then(|c| map.get(c))
                    .is_some_and(|s| s != CellState::Unknown)
        })
        .collect();
    let (mut n, mut covered, mut repeated) = (0usize, 0usize, 0usize);
    for (i, &s) in scored.iter().enumerate() {
        if s {
            n += 1;
            covered += usize::from(passes[i] > 0);
            repeated += usize::from(passes[i] > 1);
        }
    }
    Ok(ExecutedCoverage {
        coverage: covered as f64 / n.max(1) as f64,
        repeat_fraction: repeated as f64 / covered.max(1) as f64,
        scored,
        passes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 m × 4 m room at 0.1 m, walls one cell thick, a 0.4 m pillar in
    /// the middle.
    fn room() -> World {
        let n = 40;
        let mut g = OccupancyGrid::new(n, n, 0.1, Pose2::default(), CellState::Free).unwrap();
        for r in 0..n {
            for c in 0..n {
                let wall = r == 0 || c == 0 || r == n - 1 || c == n - 1;
                let pillar = (18..22).contains(&r) && (18..22).contains(&c);
                if wall || pillar {
                    g.set(
                        sweeper_map::GridCell { col: c, row: r },
                        CellState::Occupied,
                    );
                }
            }
        }
        World::from_grid(&g, None).unwrap()
    }

    #[test]
    fn the_true_grid_agrees_fully_and_errors_are_counted_by_kind() {
        let w = room();
        let a = map_agreement(w.grid(), &w);
        assert_eq!(a.both_known, 40 * 40);
        assert_eq!(a.fraction(), 1.0);

        let mut m = w.grid().clone();
        // Two free cells called occupied, one pillar cell called free, one
        // wall cell unknown (not compared).
        m.set(
            sweeper_map::GridCell { col: 5, row: 5 },
            CellState::Occupied,
        );
        m.set(
            sweeper_map::GridCell { col: 6, row: 5 },
            CellState::Occupied,
        );
        m.set(sweeper_map::GridCell { col: 19, row: 19 }, CellState::Free);
        m.set(sweeper_map::GridCell { col: 0, row: 0 }, CellState::Unknown);
        let a = map_agreement(&m, &w);
        assert_eq!(
            a,
            MapAgreement {
                both_known: 1599,
                false_occupied: 2,
                false_free: 1
            }
        );
        assert!((a.fraction() - 1596.0 / 1599.0).abs() < 1e-12);
    }

    #[test]
    fn map_cells_outside_the_world_count_as_blocked() {
        let w = room();
        // The same grid shifted 1 m left: its left 10 columns lie outside.
        let shifted =
            OccupancyGrid::new(40, 40, 0.1, Pose2::new(-1.0, 0.0, 0.0), CellState::Free).unwrap();
        let a = map_agreement(&shifted, &w);
        assert_eq!(a.both_known, 1600);
        // All called free: 10 columns outside (400), and inside the left
        // wall column (40), the top and bottom wall rows of the 29 columns
        // after it (58) and the pillar (16).
        assert_eq!(a.false_free, 400 + 40 + 58 + 16, "{a:?}");
        assert_eq!(a.false_occupied, 0);
    }

    #[test]
    fn trajectory_error_is_the_root_mean_square_of_position_errors() {
        let truth = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0)];
        let est = [Pose2::new(0.3, 0.4, 1.0), Pose2::new(1.0, 0.0, 0.0)];
        let e = trajectory_error(&est, &truth);
        assert_eq!(e.poses, 2);
        assert!((e.rmse_m - (0.25f64 / 2.0).sqrt()).abs() < 1e-12);
        assert_eq!(e.final_m, 0.0);
        assert_eq!(trajectory_error(&[], &truth).rmse_m, 0.0);
    }

    #[test]
    fn collisions_are_counted_only_where_the_body_touches_an_obstacle() {
        let w = room();
        // Along y = 1.0 (well clear of walls and pillar).
        assert_eq!(
            colliding_samples(&w, &[(1.0, 1.0), (3.0, 1.0)], 0.2, 0.05),
            0
        );
        // Through the pillar (x, y in [1.8, 2.2]): samples every 0.05 m from
        // x = 1.0 to 2.95; the body (0.2 m) touches it for x in (1.6, 2.4).
        let n = colliding_samples(&w, &[(1.0, 2.0), (3.0, 2.0)], 0.2, 0.05);
        assert!((15..=17).contains(&n), "{n}");
    }

    #[test]
    fn collisions_count_steps_with_a_cell_centre_inside_the_body() {
        let w = room();
        // Pillar cell centres span x, y in [1.85, 2.15].
        let at = |x: f64| (0.0, Pose2::new(x, 2.0, 0.0));
        let truth = [at(1.0), at(1.6), at(1.66), at(1.7), at(1.0)];
        // Within 0.2 m of the centre (1.85, 1.95) from x ≈ 1.656 on.
        assert_eq!(collisions(&w, &truth, 0.2), 2);
    }

    #[test]
    fn executed_coverage_scores_only_the_mapped_coverable_floor() {
        let w = room();
        // The robot knows only the left half of the room.
        let mut map = w.grid().clone();
        for r in 0..40 {
            for c in 20..40 {
                map.set(sweeper_map::GridCell { col: c, row: r }, CellState::Unknown);
            }
        }
        // Lanes 0.4 m apart through the left half (x in [0.3, 1.7]).
        let mut truth = Vec::new();
        for (k, y) in [0.3, 0.7, 1.1, 1.5, 1.9, 2.3, 2.7, 3.1, 3.5, 3.7]
            .iter()
            .enumerate()
        {
            let xs = [0.3, 1.7];
            let (a, b) = if k % 2 == 0 {
                (xs[0], xs[1])
            } else {
                (xs[1], xs[0])
            };
            for i in 0..=28 {
                let x = a + (b - a) * i as f64 / 28.0;
                truth.push((0.0, Pose2::new(x, *y, 0.0)));
            }
        }
        let e = executed_coverage(&w, &map, &truth, 0.2, 0.2).unwrap();
        // Nothing in the unknown half is scored.
        for (i, &s) in e.scored.iter().enumerate() {
            if i % 40 >= 20 {
                assert!(!s);
            }
        }
        // The known half's coverable floor is swept except the strip at
        // x in [1.7 + 0.2, 2.0), next to the unknown half: 1 or 2 columns.
        assert!(e.coverage > 0.85 && e.coverage < 1.0, "{}", e.coverage);
        assert!(e.repeat_fraction > 0.0);
        // The same run on a fully known map scores lower.
        let all = executed_coverage(&w, w.grid(), &truth, 0.2, 0.2).unwrap();
        assert!(all.coverage < 0.6, "{}", all.coverage);
    }

    #[test]
    fn a_disc_the_simulator_allows_never_has_a_cell_centre_inside() {
        let w = room();
        // Every pose on a 1 cm lattice over the room: where the body's disc
        // overlaps no blocked square (the simulator's rule), no blocked
        // cell centre is within the radius; where a centre is within it,
        // the disc is not free.
        let (mut free, mut hit) = (0, 0);
        for i in 0..400 {
            for j in 0..400 {
                let p = Pose2::new(i as f64 * 0.01, j as f64 * 0.01, 0.0);
                let c = collides(&w, p, 0.2);
                if w.disc_is_free(p.x, p.y, 0.2) {
                    free += 1;
                    assert!(!c, "{p:?}");
                }
                hit += usize::from(c);
            }
        }
        assert!(free > 10_000 && hit > 10_000, "{free} {hit}");
    }

    #[test]
    fn driving_into_the_pillar_is_a_contact_not_a_collision() {
        let w = room();
        let cfg = sweeper_sim::SimConfig::default();
        let r = cfg.robot.body_radius_m;
        let mut sim =
            sweeper_sim::Simulator::new(w.clone(), cfg, Pose2::new(1.0, 2.0, 0.0)).unwrap();
        let mut truth = vec![(0.0, Pose2::new(1.0, 2.0, 0.0))];
        // 6 s at 0.3 m/s towards the pillar's face at x = 1.8: the body
        // reaches it and is held there.
        for _ in 0..120 {
            let cmd = sweeper_sim::Command::Velocity {
                v_mps: 0.3,
                w_radps: 0.0,
            };
            let o = sim.step(cmd, 0.05).unwrap();
            truth.push((o.time_s, o.true_pose));
        }
        let end = truth.last().unwrap().1;
        assert!((end.x + r - 1.8).abs() < 0.005, "{end:?}");
        assert_eq!(collisions(&w, &truth, r), 0);
        assert_eq!(obstacle_contacts(&w, &truth, r, 0.01), 1);
        // The pillar's cell centres lie half a cell (5 cm) inside its face:
        // the same drive scored with a body 7 cm larger than the one the
        // simulator stopped does collide, so the count can fail.
        assert!(collisions(&w, &truth, r + 0.07) > 0);
    }

    #[test]
    fn contacts_count_each_approach_once() {
        let w = room();
        let pillar: Vec<bool> = (0..w.width() * w.height())
            .map(|i| {
                let (c, r) = (i % 40, i / 40);
                (18..22).contains(&c) && (18..22).contains(&r)
            })
            .collect();
        // The pillar's square starts at x = 1.8; body 0.2 m, touch 0.01 m.
        let at = |x: f64| (0.0, Pose2::new(x, 2.0, 0.0));
        let truth = [at(1.0), at(1.595), at(1.596), at(1.3), at(1.599), at(1.0)];
        assert_eq!(contacts(&w, &pillar, &truth, 0.2, 0.01), 2);
        // The walls are not marked: driving along one is no contact.
        let along = [at(0.31), at(0.305)];
        assert_eq!(contacts(&w, &pillar, &along, 0.2, 0.01), 0);
    }
}
