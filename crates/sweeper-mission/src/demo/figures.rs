//! The mission's pictures, each with a legend and a scale bar: the SLAM
//! map with the odometry, SLAM and true trajectories; the A* leg (as the
//! thesis's figure 4.7); the coverage plan with its cells (figure 4.10);
//! and what the cleaning run really cleaned: the tool's passes per cell of
//! the true world as a heat map, missed coverable floor in red, the hidden
//! obstacles outlined.

use super::DemoRun;
use crate::MissionError;
use sweeper_map::render::{colors, Picture, Rgb};
use sweeper_map::CellState;
use sweeper_sim::worlds::HiddenKind;

/// Longest side of a picture, pixels.
const TARGET_PX: u32 = 1000;
/// Outline of a hidden box or chair, and of a low object.
const HIDDEN_SEEN: Rgb = [200, 0, 200];
const HIDDEN_LOW: Rgb = [255, 140, 0];

/// Draws a legend (a swatch and a label per entry) in the top-left corner.
pub fn legend(pic: &mut Picture, entries: &[(Rgb, &str)]) {
    let dot = (pic.height().min(pic.width()) as f32 / 150.0).clamp(1.0, 3.0);
    let line = 8.0 * dot;
    let widest = entries.iter().map(|e| e.1.len()).max().unwrap_or(0) as f32;
    let (x0, y0) = (6.0 * dot, 6.0 * dot);
    pic.rect_px(
        x0 - 2.0 * dot,
        y0 - 2.0 * dot,
        widest * 4.0 * dot + 12.0 * dot,
        entries.len() as f32 * line + 2.0 * dot,
        [255, 255, 255],
        0.85,
    );
    for (i, (color, label)) in entries.iter().enumerate() {
        let y = y0 + i as f32 * line;
        pic.rect_px(x0, y, 5.0 * dot, 5.0 * dot, *color, 1.0);
        pic.text(x0 + 8.0 * dot, y, label, colors::TEXT, dot);
    }
}

impl DemoRun {
    /// The SLAM map with the odometry, true and estimated trajectories.
    pub fn slam_picture(&self) -> Result<Picture, MissionError> {
        let scale = Picture::fit_scale(&self.map, TARGET_PX);
        let mut pic = Picture::from_grid(&self.map, scale)?;
        let truth_xy: Vec<(f64, f64)> = self.lap.truth.iter().map(|t| (t.1.x, t.1.y)).collect();
        let odom_xy: Vec<(f64, f64)> = self
            .lap
            .recording
            .frames
            .iter()
            .map(|f| (f.odom.x, f.odom.y))
            .collect();
        let est_xy: Vec<(f64, f64)> = self.estimate.iter().map(|p| (p.1.x, p.1.y)).collect();
        pic.polyline(&odom_xy, colors::GOAL, 1.5);
        pic.polyline(&truth_xy, colors::TRUTH, 2.0);
        pic.polyline(&est_xy, colors::ESTIMATE, 1.5);
        legend(
            &mut pic,
            &[
                (colors::GOAL, "odometry"),
                (colors::TRUTH, "true path"),
                (colors::ESTIMATE, "SLAM estimate"),
            ],
        );
        pic.scale_bar();
        Ok(pic)
    }

    /// The A* leg on the saved map: the blocked cells as the thesis reads
    /// the map, the path, its ends and the true path driven.
    pub fn astar_picture(&self) -> Result<Picture, MissionError> {
        let bin = super::point_to_point::binarized(&self.map);
        let scale = Picture::fit_scale(&bin, TARGET_PX);
        let mut pic = Picture::from_grid(&bin, scale)?;
        let leg = &self.astar;
        let driven: Vec<(f64, f64)> = leg.truth.iter().map(|p| (p.1.x, p.1.y)).collect();
        pic.polyline(&driven, colors::TRANSIT, 2.0);
        pic.polyline(&leg.path, colors::PATH, 2.0);
        let m = 4.0f32.max(scale as f32 * 3.0);
        for (cell, color) in [(leg.from, colors::START), (leg.to, colors::GOAL)] {
            let (x, y) = self.map.cell_center(cell);
            pic.disc(x, y, m, color);
        }
        legend(
            &mut pic,
            &[
                (colors::PATH, "A STAR PATH"),
                (colors::TRANSIT, "driven true path"),
                (colors::START, "start"),
                (colors::GOAL, "goal"),
            ],
        );
        pic.scale_bar();
        Ok(pic)
    }

    /// The SLAM map with the coverage cells tinted, the coverage path, the
    /// way home and the start pose.
    pub fn cover_picture(&self) -> Result<Picture, MissionError> {
        let scale = Picture::fit_scale(&self.map, TARGET_PX);
        let mut pic = Picture::from_grid(&self.map, scale)?;
        let cell_of = &self.plan.cell_of;
        for (i, _) in self.plan.cells.iter().enumerate() {
            pic.tint_cells(
                &self.map,
                |k| cell_of[k] == i as u32 + 1,
                colors::palette(i),
                0.55,
            );
        }
        let path: Vec<(f64, f64)> = self.plan.poses.iter().map(|p| (p.x, p.y)).collect();
        pic.polyline(&path, colors::PATH, 1.5);
        pic.polyline(&self.home, colors::TRANSIT, 2.5);
        pic.pose(self.plan_start, 0.3, colors::START);
        legend(
            &mut pic,
            &[
                (colors::palette(0), "cells (tinted)"),
                (colors::PATH, "coverage path"),
                (colors::TRANSIT, "way home"),
                (colors::START, "start"),
            ],
        );
        pic.scale_bar();
        Ok(pic)
    }

    /// What was cleaned, on the true world with the hidden obstacles: the
    /// tool's passes per cell (light to dark blue: 1, 2, 3+), scored floor
    /// never passed in red ([`crate::eval::executed_coverage`]), hidden
    /// obstacles outlined. None without a
    /// cleaning run.
    pub fn cleaned_picture(&self) -> Result<Option<Picture>, MissionError> {
        let Some(executed) = &self.executed else {
            return Ok(None);
        };
        let grid = self.hidden.world.grid();
        let passes = &executed.passes;
        let scale = Picture::fit_scale(grid, TARGET_PX);
        let mut pic = Picture::from_grid(grid, scale)?;
        let shades: [Rgb; 3] = [[170, 210, 255], [80, 150, 235], [20, 70, 170]];
        for (k, shade) in shades.iter().enumerate() {
            let n = k as u16 + 1;
            pic.tint_cells(
                grid,
                |i| {
                    grid.cells()[i] == CellState::Free
                        && if n == 3 {
                            passes[i] >= 3
                        } else {
                            passes[i] == n
                        }
                },
                *shade,
                1.0,
            );
        }
        pic.tint_cells(
            grid,
            |i| executed.scored[i] && passes[i] == 0,
            colors::UNCOVERED,
            1.0,
        );
        for ob in &self.hidden.obstacles {
            let color = if ob.kind == HiddenKind::Low {
                HIDDEN_LOW
            } else {
                HIDDEN_SEEN
            };
            let (hx, hy) = (ob.size_x_m / 2.0 + 0.05, ob.size_y_m / 2.0 + 0.05);
            let corners = [
                (ob.x_m - hx, ob.y_m - hy),
                (ob.x_m + hx, ob.y_m - hy),
                (ob.x_m + hx, ob.y_m + hy),
                (ob.x_m - hx, ob.y_m + hy),
                (ob.x_m - hx, ob.y_m - hy),
            ];
            pic.polyline(&corners, color, 3.0);
        }
        legend(
            &mut pic,
            &[
                (shades[0], "cleaned once"),
                (shades[1], "twice"),
                (shades[2], "3 or more"),
                (colors::UNCOVERED, "missed floor"),
                (HIDDEN_SEEN, "hidden box or chair"),
                (HIDDEN_LOW, "hidden low object"),
            ],
        );
        pic.scale_bar();
        Ok(Some(pic))
    }
}
