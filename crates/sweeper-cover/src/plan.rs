//! The whole coverage planner: one continuous, collision-free path of poses
//! over the reachable floor.

use crate::config::{CoverConfig, Pattern};
use crate::cspace::{build_space, Space};
use crate::decompose::{decompose, Decomposition};
use crate::edge::{edge_loops, edge_visits};
use crate::error::CoverError;
use crate::frame::Frame;
use crate::lanes::{cell_lanes, lane_positions, Lane};
use crate::mask::fill_islands;
use crate::mask::Mask;
use crate::metrics::{evaluate, CoverageMetrics};
use crate::order::OrderProblem;
use crate::orientation::dominant_orientation;
use crate::sweepup::{detours, sweep_up_targets};
use crate::transit::{clip_segment, CoarseFields, Pt, Router};
use serde::Serialize;
use std::time::Instant;
use sweeper_map::{CellState, OccupancyGrid, Pose2};

/// What a stretch of the path is for (the segment arriving at a point).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SegmentKind {
    /// The first point.
    Start,
    /// Cleaning along a lane (or spiral ring).
    Lane,
    /// Moving from one lane to the next inside a cell.
    Link,
    /// Planned transit between cells.
    Transit,
    /// Out-and-back detour of the sweep-up pass.
    SweepUp,
    /// Following a wall in the edge pass (the way to and from the wall is
    /// `Transit`).
    Edge,
}

/// One cell of the decomposition, in world coordinates.
#[derive(Debug, Clone, Serialize)]
pub struct CellInfo {
    /// Outer contour (map frame, metres), closed.
    pub polygon: Vec<[f64; 2]>,
    pub area_m2: f64,
    pub neighbours: Vec<usize>,
    /// Position of this cell in the visiting order.
    pub visit_rank: usize,
}

/// A coverage plan.
#[derive(Debug, Clone)]
pub struct CoveragePlan {
    /// The path in the map frame; yaw = heading of the next segment.
    pub poses: Vec<Pose2>,
    /// Kind of the segment arriving at each pose (`Start` for the first).
    pub kinds: Vec<SegmentKind>,
    pub cells: Vec<CellInfo>,
    /// Cell index + 1 of every map cell (grid order), 0 outside every cell.
    pub cell_of: Vec<u32>,
    /// Dominant orientation found (rad) and the sweep angle used.
    pub orientation_rad: f64,
    pub sweep_angle_rad: f64,
    /// Critical events of the decomposition and cells before merging.
    pub in_events: usize,
    pub out_events: usize,
    pub raw_cells: usize,
    pub metrics: CoverageMetrics,
    pub space: Space,
}

struct Candidate {
    path: Vec<Pt>,
    kinds: Vec<SegmentKind>,
    decomposition: Decomposition,
    frame: Frame,
    visit_rank: Vec<usize>,
}

/// Plans a coverage path on `grid`. `start` is a world point (map frame);
/// `None` starts in the largest free region.
///
/// The work is done on the bounding box of the free cells (plus a margin
/// wider than the closing kernel): map files often carry wide unknown
/// borders, and every raster stage costs in proportion to its area. The
/// plan is returned in the full grid's cells.
pub fn plan_coverage(
    grid: &OccupancyGrid,
    cfg: &CoverConfig,
    start: Option<(f64, f64)>,
) -> Result<CoveragePlan, CoverError> {
    let t0 = Instant::now();
    let (w, h) = (grid.width(), grid.height());
    let (mut c0, mut r0, mut c1, mut r1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for (r, row) in grid.cells().chunks_exact(w).enumerate() {
        if let Some(first) = row.iter().position(|&s| s == CellState::Free) {
            let last = row
                .iter()
                .rposition(|&s| s == CellState::Free)
                .unwrap_or(first);
            c0 = c0.min(first);
            c1 = c1.max(last);
            r0 = r0.min(r);
            r1 = r1.max(r);
        }
    }
    let margin = cfg.closing_kernel_cells + 2;
    // The window starts on a multiple of the coarse transit-cost cell, so
    // coarse cells stay aligned with the map's own grid.
    let f = coarse_factor(cfg.robot_radius_m / grid.resolution_m());
    let align = |x: usize| x.saturating_sub(margin) / f * f;
    let (c0, r0) = (align(c0), align(r0));
    let (c1, r1) = ((c1 + margin).min(w - 1), (r1 + margin).min(h - 1));
    let inside = |(x, y): (f64, f64)| {
        let (gx, gy) = grid.world_to_grid_f(x, y);
        gx >= c0 as f64 && gy >= r0 as f64 && gx < (c1 + 1) as f64 && gy < (r1 + 1) as f64
    };
    // Worth it only for a clearly smaller window; a start outside it keeps
    // the whole grid (snapping and errors see the real map).
    let small = c0 <= c1 && (c1 - c0 + 1) * (r1 - r0 + 1) * 10 < w * h * 9;
    if !small || start.is_some_and(|p| !inside(p)) {
        return plan_on(grid, cfg, start, true);
    }
    let (cw, ch) = (c1 - c0 + 1, r1 - r0 + 1);
    let sub =
        crop(grid, (c0, r0), (c1, r1)).map_err(|_| CoverError::NoFreeSpace(cfg.robot_radius_m))?;
    let crop_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut plan = plan_on(&sub, cfg, start, true)?;
    let t1 = Instant::now();
    // Back to the full grid's cells.
    let pad = |m: &Mask| {
        let mut o = Mask::new(w, h, false);
        for r in 0..ch {
            o.data[(r + r0) * w + c0..(r + r0) * w + c0 + cw]
                .copy_from_slice(&m.data[r * cw..(r + 1) * cw]);
        }
        o
    };
    let sp = &plan.space;
    let space = Space {
        width: w,
        height: h,
        resolution_m: sp.resolution_m,
        free: pad(&sp.free),
        cspace: pad(&sp.cspace),
        reachable: pad(&sp.reachable),
        portals: sp
            .portals
            .iter()
            .map(|p| crate::cspace::Portal {
                from: (p.from.0 + c0, p.from.1 + r0),
                to: (p.to.0 + c0, p.to.1 + r0),
            })
            .collect(),
        smoothed: pad(&sp.smoothed),
        coverable: pad(&sp.coverable),
        start: (sp.start.0 + c0, sp.start.1 + r0),
        robot_radius_cells: sp.robot_radius_cells,
        tool_radius_cells: sp.tool_radius_cells,
    };
    let mut cell_of = vec![0u32; w * h];
    for r in 0..ch {
        cell_of[(r + r0) * w + c0..(r + r0) * w + c0 + cw]
            .copy_from_slice(&plan.cell_of[r * cw..(r + 1) * cw]);
    }
    plan.space = space;
    plan.cell_of = cell_of;
    plan.metrics.compute_ms += crop_ms + t1.elapsed().as_secs_f64() * 1e3;
    Ok(plan)
}

/// The cells `lo ..= hi` (col, row) of `grid` as a grid of their own, in
/// the same world frame.
fn crop(
    grid: &OccupancyGrid,
    lo: (usize, usize),
    hi: (usize, usize),
) -> Result<OccupancyGrid, sweeper_map::GridError> {
    let w = grid.width();
    let (ox, oy) = grid.grid_f_to_world(lo.0 as f64, lo.1 as f64);
    let origin = Pose2::new(ox, oy, grid.origin().yaw);
    let mut cells = Vec::with_capacity((hi.0 - lo.0 + 1) * (hi.1 - lo.1 + 1));
    for r in lo.1..=hi.1 {
        cells.extend_from_slice(&grid.cells()[r * w + lo.0..=r * w + hi.0]);
    }
    OccupancyGrid::from_cells(
        hi.0 - lo.0 + 1,
        hi.1 - lo.1 + 1,
        grid.resolution_m(),
        origin,
        cells,
    )
}

/// Side (fine cells) of the coarse cells of the transit-cost fields: up to
/// the robot diameter (the configuration space on two sides of a wall is at
/// least that far apart, so no field leaks through), at most 12.
fn coarse_factor(robot_radius_cells: f64) -> usize {
    ((2.0 * robot_radius_cells + crate::cspace::EPS_CELLS).floor() as usize).clamp(1, 12)
}

/// Plans on `grid` (already cropped). With `through_portals`, the parts of
/// the reachable space behind portals are planned too (each from its
/// portal) and joined to the path through their portal.
fn plan_on(
    grid: &OccupancyGrid,
    cfg: &CoverConfig,
    start: Option<(f64, f64)>,
    through_portals: bool,
) -> Result<CoveragePlan, CoverError> {
    let t0 = Instant::now();
    let start_g = start.map(|(x, y)| grid.world_to_grid_f(x, y));
    let prof = std::env::var_os("SWEEPER_COVER_PROFILE").is_some();
    let lap = |what: &str| {
        if prof {
            eprintln!("{what}: {:.1} ms", t0.elapsed().as_secs_f64() * 1e3)
        }
    };
    // Independent stages run on two threads: the wall orientation (from the
    // free cells) beside the configuration space, the two sweep directions
    // side by side, the transit planner's set-up beside the cell order.
    let (space, orientation) = std::thread::scope(|sc| {
        let o = sc.spawn(|| dominant_orientation(&crate::cspace::free_mask(grid)));
        let space = build_space(grid, cfg, start_g);
        let o = o.join().unwrap_or(0.0);
        space.map(|s| (s, o))
    })?;
    lap("space + orientation");
    // Decompose and lay lanes for each sweep direction; finish the plan for
    // the one whose lanes and links promise the shorter path.
    let lane_space = lane_space(&space, cfg);
    let prepared = if cfg.try_perpendicular {
        let (p0, p1) = std::thread::scope(|sc| {
            let h = sc.spawn(|| {
                prepare(
                    &space,
                    &lane_space,
                    cfg,
                    orientation + std::f64::consts::FRAC_PI_2,
                )
            });
            let p0 = prepare(&space, &lane_space, cfg, orientation);
            (p0, h.join())
        });
        match p1 {
            Ok(p1) if p1.estimate < p0.estimate => p1,
            _ => p0,
        }
    } else {
        prepare(&space, &lane_space, cfg, orientation)
    };
    lap("prepare");
    let mut cand = finish(&space, cfg, prepared);
    if through_portals && !space.portals.is_empty() {
        (cand.path, cand.kinds) = join_portals(grid, cfg, &space, cand.path, cand.kinds)?;
    }
    let compute_ms = t0.elapsed().as_secs_f64() * 1e3;
    let d = &cand.decomposition;
    let metrics = evaluate(&space, &cand.path, d.cells.len(), compute_ms);
    let res = space.resolution_m;
    let cells = d
        .cells
        .iter()
        .enumerate()
        .map(|(i, c)| CellInfo {
            polygon: c
                .polygon
                .iter()
                .map(|&(u, v)| {
                    let (x, y) = cand.frame.to_map(u, v);
                    let (wx, wy) = grid.grid_f_to_world(x, y);
                    [wx, wy]
                })
                .collect(),
            area_m2: c.area_cells as f64 * res * res,
            neighbours: c.neighbours.clone(),
            visit_rank: cand.visit_rank[i],
        })
        .collect();
    let mut cell_of = vec![0u32; space.width * space.height];
    if cand.frame.is_identity() && d.width == space.width && d.height == space.height {
        for (o, (&l, &c)) in cell_of
            .iter_mut()
            .zip(d.labels.iter().zip(&space.cspace.data))
        {
            *o = if c { l } else { 0 };
        }
    }
    for r in 0..space.height {
        if cand.frame.is_identity() {
            break;
        }
        for c in 0..space.width {
            if !space.cspace.data[r * space.width + c] {
                continue;
            }
            let (u, v) = cand.frame.to_rot(c as f64 + 0.5, r as f64 + 0.5);
            // Truncation is the floor here: both are checked non-negative.
            if u >= 0.0 && v >= 0.0 && (u as usize) < d.width && (v as usize) < d.height {
                cell_of[r * space.width + c] = d.labels[v as usize * d.width + u as usize];
            }
        }
    }
    let mut poses = Vec::with_capacity(cand.path.len());
    for (i, &(x, y)) in cand.path.iter().enumerate() {
        let (wx, wy) = grid.grid_f_to_world(x, y);
        poses.push(Pose2::new(wx, wy, 0.0));
        let _ = i;
    }
    let mut last_yaw = grid.origin().yaw;
    for i in (0..poses.len()).rev() {
        if i + 1 < poses.len() {
            let (dx, dy) = (poses[i + 1].x - poses[i].x, poses[i + 1].y - poses[i].y);
            if dx.hypot(dy) > 1e-12 {
                last_yaw = dy.atan2(dx);
            }
        }
        poses[i].yaw = last_yaw;
    }
    // The final pose keeps the heading it arrived with.
    if poses.len() >= 2 {
        let n = poses.len();
        poses[n - 1].yaw = poses[n - 2].yaw;
    }
    Ok(CoveragePlan {
        poses,
        kinds: cand.kinds,
        cells,
        cell_of,
        orientation_rad: orientation,
        sweep_angle_rad: cand.frame.angle_rad,
        in_events: d.in_events,
        out_events: d.out_events,
        raw_cells: d.raw_cells,
        metrics,
        space,
    })
}

/// A cell's lanes in map coordinates, clipped to the configuration space,
/// with its border links (empty when clipping changed the lanes).
struct MapLanes {
    lanes: Vec<Lane>,
    hi_links: Vec<Vec<Pt>>,
    lo_links: Vec<Vec<Pt>>,
}

/// Lanes of every cell in map coordinates, clipped to the configuration space.
fn map_lanes(
    space: &Space,
    d: &Decomposition,
    frame: &Frame,
    cfg: &CoverConfig,
    spacing: f64,
) -> Vec<MapLanes> {
    d.cells
        .iter()
        .map(|cell| {
            let (raw, hi, lo): (Vec<Lane>, Vec<Vec<Pt>>, Vec<Vec<Pt>>) = match cfg.pattern {
                Pattern::Boustrophedon => {
                    let cl = cell_lanes(d, cell, spacing);
                    (cl.lanes, cl.hi_links, cl.lo_links)
                }
                Pattern::Spiral => (
                    crate::spiral::cell_rings(d, cell, spacing),
                    Vec::new(),
                    Vec::new(),
                ),
            };
            let n_raw = raw.len();
            let lanes: Vec<Lane> = raw
                .into_iter()
                .map(|lane| {
                    let mut out = Vec::new();
                    for (a, b) in lane {
                        let (pa, pb) = (frame.to_map(a.0, a.1), frame.to_map(b.0, b.1));
                        for (t0, t1) in clip_segment(&space.cspace, pa, pb, 0.0) {
                            let at = |t: f64| (pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1));
                            out.push((at(t0), at(t1)));
                        }
                    }
                    out
                })
                .filter(|l: &Lane| !l.is_empty())
                .collect();
            let keep =
                lanes.len() == n_raw && lanes.iter().all(|l| l.len() == 1) && hi.len() + 1 == n_raw;
            let conv = |v: Vec<Vec<Pt>>| -> Vec<Vec<Pt>> {
                v.into_iter()
                    .map(|l| l.into_iter().map(|(u, w)| frame.to_map(u, w)).collect())
                    .collect()
            };
            let (hi_links, lo_links) = if keep {
                (conv(hi), conv(lo))
            } else {
                (Vec::new(), Vec::new())
            };
            MapLanes {
                lanes,
                hi_links,
                lo_links,
            }
        })
        .collect()
}

/// The border link to take after lane `i` (visiting position) of traversal
/// `k`, oriented in travel order, if the cell has links.
fn link_after(ml: &MapLanes, k: usize, i: usize) -> Option<Vec<Pt>> {
    let n = ml.lanes.len();
    if ml.hi_links.len() + 1 != n || i + 1 >= n {
        return None;
    }
    let (a, b) = if k & 1 == 1 {
        (n - 1 - i, n - 2 - i)
    } else {
        (i, i + 1)
    };
    let forward = !(((k >> 1) & 1 == 1) ^ (i % 2 == 1));
    let links = if forward { &ml.hi_links } else { &ml.lo_links };
    let mut l = links[a.min(b)].clone();
    if b < a {
        l.reverse();
    }
    Some(l)
}

/// Pieces of a cell for traversal `k` (see [`crate::lanes::ordered_pieces`]).
fn pieces(lanes: &[Lane], k: usize, spiral: bool) -> Vec<(Pt, Pt)> {
    let n = lanes.len();
    let mut out = Vec::new();
    for i in 0..n {
        let lane = if k & 1 == 1 {
            &lanes[n - 1 - i]
        } else {
            &lanes[i]
        };
        // Spiral rings are closed loops traced one way; lanes alternate.
        let backwards = if spiral {
            (k >> 1) & 1 == 1
        } else {
            ((k >> 1) & 1 == 1) ^ (i % 2 == 1)
        };
        if backwards {
            out.extend(lane.iter().rev().map(|&(a, b)| (b, a)));
        } else {
            out.extend(lane.iter().copied());
        }
    }
    out
}

/// Decomposition and lanes in one sweep direction, with a length estimate.
struct Prepared {
    frame: Frame,
    d: Decomposition,
    lanes: Vec<MapLanes>,
    estimate: f64,
}

/// Lane spacing in cells: 2 × tool radius − overlap, at least one cell.
fn lane_spacing_cells(space: &Space, cfg: &CoverConfig) -> f64 {
    ((2.0 * cfg.tool_radius_m - cfg.overlap_m) / space.resolution_m).max(1.0)
}

/// Where lanes are laid: the smoothed space, and with the edge pass that
/// space less a border one lane spacing wide. The edge pass's tool disc,
/// centred on the border, cleans one tool radius into the space; lanes one
/// spacing inside clean the next tool radius, so the band along walls is
/// not swept twice.
fn lane_space(space: &Space, cfg: &CoverConfig) -> Mask {
    if !cfg.edge_pass {
        return space.smoothed.clone();
    }
    let outside = Mask {
        width: space.width,
        height: space.height,
        data: space.smoothed.data.iter().map(|&s| !s).collect(),
    };
    crate::cspace::collision_free(&outside, lane_spacing_cells(space, cfg))
}

fn prepare(space: &Space, lane_space: &Mask, cfg: &CoverConfig, angle: f64) -> Prepared {
    let res = space.resolution_m;
    let rem = angle.rem_euclid(std::f64::consts::FRAC_PI_2);
    let frame = if angle.abs() < 1e-4 {
        Frame::identity(lane_space)
    } else {
        let _ = rem;
        Frame::new(lane_space, angle)
    };
    // The decomposition sweeps the lane space (smoothed: fewer ragged
    // critical points); lanes, links and transits stay in the space as given.
    let rot = frame.resample(lane_space);
    let spacing = lane_spacing_cells(space, cfg);
    let min_area = (cfg.min_cell_area_m2 / (res * res)).ceil() as usize;
    let min_width = (spacing / 2.0 + crate::cspace::EPS_CELLS).floor() as usize;
    // Small obstacles are islands, not critical points: the sweep sees them
    // filled, the lanes (clipped to the free space) go around them.
    // (Boustrophedon only: spiral rings trace a cell's outer border.)
    let (swept, islands) = if cfg.islands && cfg.pattern == Pattern::Boustrophedon {
        let side = 2.0 * space.robot_radius_cells + spacing;
        fill_islands(&rot, side.ceil() as usize + 1)
    } else {
        (rot.clone(), Vec::new())
    };
    let mut d = decompose(&swept, min_area, min_width, cfg.merge_monotone);
    d.punch(&islands);
    let lanes = map_lanes(space, &d, &frame, cfg, spacing);
    // Lane length, links between lanes (about one spacing each) and a
    // transit per cell of about the cleaning width.
    let mut estimate = 0.0;
    for cl in &lanes {
        for lane in &cl.lanes {
            for (a, b) in lane {
                estimate += (b.0 - a.0).hypot(b.1 - a.1);
            }
            estimate += spacing;
        }
        estimate += 2.0 * spacing;
    }
    Prepared {
        frame,
        d,
        lanes,
        estimate,
    }
}

fn finish(space: &Space, cfg: &CoverConfig, prepared: Prepared) -> Candidate {
    let prof = std::env::var_os("SWEEPER_COVER_PROFILE").is_some();
    let t0 = Instant::now();
    let lap = |what: &str| {
        if prof {
            eprintln!("  {what}: {:.1} ms", t0.elapsed().as_secs_f64() * 1e3)
        }
    };
    let Prepared {
        frame, d, lanes, ..
    } = prepared;
    let spiral = cfg.pattern == Pattern::Spiral;
    // Cells that kept at least one lane piece take part in the order.
    let active: Vec<usize> = (0..lanes.len())
        .filter(|&i| !lanes[i].lanes.is_empty())
        .collect();
    let start_pt = (space.start.0 as f64 + 0.5, space.start.1 as f64 + 0.5);
    let mut keys = vec![start_pt];
    let mut entry = Vec::with_capacity(active.len());
    let mut exit = Vec::with_capacity(active.len());
    for &c in &active {
        let base = keys.len();
        let mut ex = [0usize; 4];
        let mut firsts = [(0.0, 0.0); 4];
        let mut lasts = [(0.0, 0.0); 4];
        for k in 0..4 {
            let p = pieces(&lanes[c].lanes, k, spiral);
            firsts[k] = p[0].0;
            lasts[k] = p[p.len() - 1].1;
        }
        keys.extend_from_slice(&firsts);
        for k in 0..4 {
            ex[k] = match firsts.iter().position(|&f| f == lasts[k]) {
                Some(j) => base + j,
                None => {
                    keys.push(lasts[k]);
                    keys.len() - 1
                }
            };
        }
        entry.push([base, base + 1, base + 2, base + 3]);
        exit.push(ex);
    }
    // Coarse cells up to the robot diameter: the configuration space on two
    // sides of a wall is at least that far apart, so no field leaks through.
    let factor = coarse_factor(space.robot_radius_cells);
    let mut fields = CoarseFields::new(&space.cspace, factor);
    let mut key_group = vec![0usize; keys.len()];
    for (ci, e) in entry.iter().enumerate() {
        for &k in e.iter().chain(exit[ci].iter()) {
            key_group[k] = ci + 1;
        }
    }
    let near = if active.len() <= cfg.exact_order_max_cells {
        usize::MAX
    } else {
        12
    };
    // The fine-grid planner for the transits is set up meanwhile.
    let (dist, planner) = std::thread::scope(|sc| {
        let h = sc.spawn(|| Router::planner_for(&space.cspace));
        let dist = fields.distances_bounded(&keys, &keys, Some(&key_group), near);
        (dist, h.join().ok().flatten())
    });
    lap("fields");
    // Unreachable pairs (coarse-grid artefacts) get a large finite cost.
    let big = 1e9;
    let dist: Vec<Vec<f64>> = dist
        .into_iter()
        .map(|row| {
            row.into_iter()
                .map(|d| if d.is_finite() { d } else { big })
                .collect()
        })
        .collect();
    let problem = OrderProblem {
        dist: &dist,
        entry: &entry,
        exit: &exit,
        start: 0,
    };
    let tour = if active.len() <= cfg.exact_order_max_cells {
        problem.held_karp()
    } else {
        problem.heuristic()
    };
    let mut visit_rank = vec![usize::MAX; d.cells.len()];
    lap("order");
    // Assemble: transits between cells, links between lanes.
    let mut router = Router::with_planner(&space.cspace, planner);
    let mut path = vec![start_pt];
    let mut kinds = vec![SegmentKind::Start];
    for (rank, &(ci, k)) in tour.visits.iter().enumerate() {
        let c = active[ci];
        visit_rank[c] = rank;
        let mut first = true;
        let mut prev_lane_link: Option<Vec<Pt>> = None;
        for (pi, (a, b)) in pieces(&lanes[c].lanes, k, spiral).into_iter().enumerate() {
            let cur = path[path.len() - 1];
            // Turn along the cell's border when that stays in free space.
            if let Some(link) = prev_lane_link.take() {
                let mut ok = true;
                let mut prev = cur;
                for &q in link.iter().chain(std::iter::once(&a)) {
                    if !crate::transit::line_of_sight(&space.cspace, prev, q) {
                        ok = false;
                        break;
                    }
                    prev = q;
                }
                if ok {
                    for &q in &link {
                        path.push(q);
                        kinds.push(SegmentKind::Link);
                    }
                }
            }
            prev_lane_link = if spiral {
                None
            } else {
                link_after(&lanes[c], k, pi)
            };
            let cur = path[path.len() - 1];
            let kind = if first {
                SegmentKind::Transit
            } else {
                SegmentKind::Link
            };
            first = false;
            if cur != a {
                let Some(conn) = router.connect(cur, a) else {
                    continue;
                };
                for p in conn {
                    path.push(p);
                    kinds.push(kind);
                }
            }
            path.push(b);
            kinds.push(SegmentKind::Lane);
        }
    }
    lap("assemble");
    if cfg.edge_pass {
        let loops = edge_loops(&space.cspace);
        let visits = edge_visits(space, &path, &loops)
            .into_iter()
            .map(|v| {
                let d = v.detour;
                let mut ex: Vec<(Pt, SegmentKind)> = Vec::new();
                ex.extend(d.out.iter().map(|&p| (p, SegmentKind::Transit)));
                ex.extend(v.round.iter().map(|&p| (p, SegmentKind::Edge)));
                ex.extend(
                    d.out
                        .iter()
                        .rev()
                        .skip(1)
                        .map(|&p| (p, SegmentKind::Transit)),
                );
                ex.push((d.at, SegmentKind::Transit));
                (d.seg, d.t, d.at, ex)
            })
            .collect();
        (path, kinds) = splice(path, kinds, visits);
    }
    lap("edge pass");
    if cfg.sweep_up {
        let targets = sweep_up_targets(space, &path);
        let ds = detours(space, &path, &targets)
            .into_iter()
            .map(|d| {
                let mut ex: Vec<(Pt, SegmentKind)> = Vec::new();
                ex.extend(d.out.iter().map(|&p| (p, SegmentKind::SweepUp)));
                ex.extend(
                    d.out
                        .iter()
                        .rev()
                        .skip(1)
                        .map(|&p| (p, SegmentKind::SweepUp)),
                );
                ex.push((d.at, SegmentKind::SweepUp));
                (d.seg, d.t, d.at, ex)
            })
            .collect();
        (path, kinds) = splice(path, kinds, ds);
    }
    lap("sweep-up");
    // Drop repeated points.
    let mut p2 = Vec::with_capacity(path.len());
    let mut k2 = Vec::with_capacity(path.len());
    for (p, k) in path.into_iter().zip(kinds) {
        if p2.last() != Some(&p) {
            p2.push(p);
            k2.push(k);
        }
    }
    let _ = lane_positions;
    Candidate {
        path: p2,
        kinds: k2,
        decomposition: d,
        frame,
        visit_rank,
    }
}

/// Plans each component behind a portal from the portal's far side and
/// joins it to the path: from the nearest point of the path (or of a
/// component joined before) to the portal's near side, through it, the
/// component's own plan, back to the portal and the same way back.
fn join_portals(
    grid: &OccupancyGrid,
    cfg: &CoverConfig,
    space: &Space,
    mut path: Vec<Pt>,
    mut kinds: Vec<SegmentKind>,
) -> Result<(Vec<Pt>, Vec<SegmentKind>), CoverError> {
    let centre = |(c, r): (usize, usize)| (c as f64 + 0.5, r as f64 + 0.5);
    // The space the joins move in: the components planned so far.
    let mut joined = space.clone();
    let (w, h) = (space.width, space.height);
    // Every obstacle centre that matters to a component's cells lies within
    // the robot radius of them; the crop adds the tool radius, the closing
    // kernel and a little more.
    let margin = (space.robot_radius_cells.ceil() + space.tool_radius_cells.ceil()) as usize
        + cfg.closing_kernel_cells
        + 3;
    for portal in &space.portals {
        let (a, b) = (centre(portal.from), centre(portal.to));
        // The component behind the portal and its bounding box.
        let mut comp = vec![portal.to.1 * w + portal.to.0];
        let mut in_comp = Mask::new(w, h, false);
        in_comp.data[comp[0]] = true;
        let mut k = 0;
        while k < comp.len() {
            let (x, y) = ((comp[k] % w) as i64, (comp[k] / w) as i64);
            k += 1;
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (nx, ny) = (x + dx, y + dy);
                if space.reachable.get(nx, ny) && !in_comp.get(nx, ny) {
                    let j = ny as usize * w + nx as usize;
                    in_comp.data[j] = true;
                    comp.push(j);
                }
            }
        }
        let (mut lo, mut hi) = ((usize::MAX, usize::MAX), (0, 0));
        for &i in &comp {
            lo = (lo.0.min(i % w), lo.1.min(i / w));
            hi = (hi.0.max(i % w), hi.1.max(i / w));
        }
        let lo = (lo.0.saturating_sub(margin), lo.1.saturating_sub(margin));
        let hi = ((hi.0 + margin).min(w - 1), (hi.1 + margin).min(h - 1));
        let Ok(sub_grid) = crop(grid, lo, hi) else {
            continue;
        };
        let (wx, wy) = grid.grid_f_to_world(b.0, b.1);
        let Ok(sub) = plan_on(&sub_grid, cfg, Some((wx, wy)), false) else {
            continue;
        };
        let mut inner: Vec<(Pt, SegmentKind)> = sub
            .poses
            .iter()
            .zip(&sub.kinds)
            .map(|(p, &k)| {
                let k = if k == SegmentKind::Start {
                    SegmentKind::Transit
                } else {
                    k
                };
                (grid.world_to_grid_f(p.x, p.y), k)
            })
            .collect();
        // Back to the portal inside the component (in the crop's cells).
        let to_sub = |p: Pt| (p.0 - lo.0 as f64, p.1 - lo.1 as f64);
        let end = inner.last().map_or(b, |e| e.0);
        let mut router = Router::new(&sub.space.cspace);
        if let Some(back) = router.connect(to_sub(end), to_sub(b)) {
            inner.extend(
                back.into_iter()
                    .map(|p| ((p.0 + lo.0 as f64, p.1 + lo.1 as f64), SegmentKind::Transit)),
            );
        }
        let Some(d) = detours(&joined, &path, &[portal.from]).into_iter().next() else {
            continue;
        };
        let mut ex: Vec<(Pt, SegmentKind)> = Vec::new();
        ex.extend(d.out.iter().map(|&p| (p, SegmentKind::Transit)));
        ex.push((a, SegmentKind::Transit));
        ex.push((b, SegmentKind::Transit));
        ex.extend(inner);
        ex.push((a, SegmentKind::Transit));
        ex.extend(
            d.out
                .iter()
                .rev()
                .skip(1)
                .map(|&p| (p, SegmentKind::Transit)),
        );
        ex.push((d.at, SegmentKind::Transit));
        (path, kinds) = splice(path, kinds, vec![(d.seg, d.t, d.at, ex)]);
        for (j, &s) in joined.cspace.data.iter_mut().zip(&in_comp.data) {
            *j |= s;
        }
    }
    let mut p2 = Vec::with_capacity(path.len());
    let mut k2 = Vec::with_capacity(path.len());
    for (p, k) in path.into_iter().zip(kinds) {
        if p2.last() != Some(&p) {
            p2.push(p);
            k2.push(k);
        }
    }
    Ok((p2, k2))
}

/// An excursion from the path: leave segment `seg` at parameter `t` (point
/// `at`), then the points with the kind of the segment arriving at each.
type Excursion = (usize, f64, Pt, Vec<(Pt, SegmentKind)>);

/// Inserts excursions into the path, in path order; the stretch up to each
/// departure point keeps the kind of the segment it is part of.
fn splice(
    path: Vec<Pt>,
    kinds: Vec<SegmentKind>,
    mut items: Vec<Excursion>,
) -> (Vec<Pt>, Vec<SegmentKind>) {
    items.sort_by(|x, y| {
        (x.0, x.1)
            .partial_cmp(&(y.0, y.1))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let extra: usize = items.iter().map(|e| e.3.len() + 1).sum();
    let mut np = Vec::with_capacity(path.len() + extra);
    let mut nk = Vec::with_capacity(path.len() + extra);
    let mut it = items.into_iter().peekable();
    for i in 0..path.len() {
        np.push(path[i]);
        nk.push(kinds[i]);
        while let Some((_, _, at, ex)) = it.next_if(|e| e.0 == i) {
            let resume = kinds.get(i + 1).copied().unwrap_or(SegmentKind::SweepUp);
            np.push(at);
            nk.push(resume);
            for (p, k) in ex {
                np.push(p);
                nk.push(k);
            }
        }
    }
    (np, nk)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sweeper_map::CellState;

    /// An L-shaped room (walls around, a block cut out), placed at `(dc, dr)`
    /// in a `w × h` grid of unknown cells.
    fn l_room(w: usize, h: usize, dc: usize, dr: usize) -> OccupancyGrid {
        let mut g = OccupancyGrid::new(w, h, 0.05, Pose2::IDENTITY, CellState::Unknown).unwrap();
        for r in 0..60 {
            for c in 0..80 {
                let wall = r == 0 || c == 0 || r == 59 || c == 79 || (r > 30 && c > 40);
                g.cells_mut()[(r + dr) * w + c + dc] = if wall {
                    CellState::Occupied
                } else {
                    CellState::Free
                };
            }
        }
        g
    }

    #[test]
    fn a_wide_unknown_border_changes_nothing() {
        let cfg = CoverConfig {
            robot_radius_m: 0.15,
            tool_radius_m: 0.15,
            ..Default::default()
        };
        let tight = plan_coverage(&l_room(80, 60, 0, 0), &cfg, None).unwrap();
        let (dc, dr) = (37, 21);
        let wide_grid = l_room(200, 150, dc, dr);
        let wide = plan_coverage(&wide_grid, &cfg, None).unwrap();
        assert!(tight.metrics.coverage >= 0.99);
        assert_eq!(wide.metrics.segments_in_collision, 0);
        assert!((wide.metrics.coverage - tight.metrics.coverage).abs() < 1e-9);
        assert!((wide.metrics.path_length_m - tight.metrics.path_length_m).abs() < 1e-6);
        // The plan is in the wide grid's cells and world frame.
        assert_eq!(wide.cell_of.len(), 200 * 150);
        assert_eq!(wide.space.width, 200);
        let (x0, y0) = (dc as f64 * 0.05, dr as f64 * 0.05);
        for (a, b) in tight.poses.iter().zip(&wide.poses) {
            assert!((a.x + x0 - b.x).abs() < 1e-9 && (a.y + y0 - b.y).abs() < 1e-9);
        }
        let covered = |p: &CoveragePlan| p.cell_of.iter().filter(|&&l| l != 0).count();
        assert_eq!(covered(&tight), covered(&wide));
        assert!(wide.space.cspace.get(dc as i64 + 20, dr as i64 + 20));
    }
}
