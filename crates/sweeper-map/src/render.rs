//! Pictures of grids, paths, scans and coverage, as PNG.
//!
//! A [`Picture`] is an RGB raster with a *view*: a mapping from world
//! coordinates (map frame, metres) to picture pixels, so callers draw in
//! metres and never think about image rows. [`Picture::from_grid`] draws an
//! occupancy grid in map_server's colours (free white, occupied black,
//! unknown gray) with the view aligned to the grid; [`Picture::for_extent`]
//! makes a blank picture for a world rectangle (a scan in top view, say).
//! Everything is written through [`crate::atomic`].

use crate::atomic::write_bytes_atomic;
use crate::grid::{CellState, OccupancyGrid};
use crate::pose::Pose2;
use std::path::Path;
use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Colours used across sweeper's pictures.
pub mod colors {
    use super::Rgb;
    pub const FREE: Rgb = [254, 254, 254];
    pub const OCCUPIED: Rgb = [0, 0, 0];
    pub const UNKNOWN: Rgb = [205, 205, 205];
    pub const PATH: Rgb = [0, 90, 255];
    pub const TRANSIT: Rgb = [255, 140, 0];
    pub const START: Rgb = [0, 170, 0];
    pub const GOAL: Rgb = [220, 0, 0];
    pub const UNCOVERED: Rgb = [235, 30, 30];
    pub const SCAN: Rgb = [230, 0, 120];
    pub const TRUTH: Rgb = [0, 160, 0];
    pub const ESTIMATE: Rgb = [0, 90, 255];
    pub const TEXT: Rgb = [20, 20, 20];

    /// A palette of distinguishable colours for cells, rooms, particles.
    pub fn palette(i: usize) -> Rgb {
        const P: [Rgb; 12] = [
            [141, 211, 199],
            [255, 255, 179],
            [190, 186, 218],
            [251, 128, 114],
            [128, 177, 211],
            [253, 180, 98],
            [179, 222, 105],
            [252, 205, 229],
            [188, 128, 189],
            [204, 235, 197],
            [255, 237, 111],
            [217, 217, 217],
        ];
        P[i % P.len()]
    }
}

/// Why a picture could not be made or saved.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("picture of {0}×{1} pixels is empty or too large (at most 16384 per side)")]
    BadSize(u32, u32),
    #[error("could not encode PNG: {0}")]
    Encode(String),
    #[error("{path}: {source}")]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Largest picture side, pixels.
pub const MAX_SIDE_PX: u32 = 16384;

/// World → pixel mapping: `origin` is the world pose of the picture's
/// lower-left corner, `m_per_px` the size of one pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
struct View {
    origin: Pose2,
    m_per_px: f64,
    height_px: f64,
}

/// An RGB picture with a world view.
#[derive(Clone)]
pub struct Picture {
    pixmap: Pixmap,
    view: View,
}

impl std::fmt::Debug for Picture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Picture({}×{})", self.width(), self.height())
    }
}

fn paint(color: Rgb, alpha: f32) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(
        color[0],
        color[1],
        color[2],
        (alpha.clamp(0.0, 1.0) * 255.0) as u8,
    );
    p.anti_alias = true;
    p
}

impl Picture {
    fn blank(
        width_px: u32,
        height_px: u32,
        background: Rgb,
        view: View,
    ) -> Result<Self, RenderError> {
        if width_px == 0 || height_px == 0 || width_px > MAX_SIDE_PX || height_px > MAX_SIDE_PX {
            return Err(RenderError::BadSize(width_px, height_px));
        }
        let mut pixmap =
            Pixmap::new(width_px, height_px).ok_or(RenderError::BadSize(width_px, height_px))?;
        pixmap.fill(tiny_skia::Color::from_rgba8(
            background[0],
            background[1],
            background[2],
            255,
        ));
        Ok(Picture { pixmap, view })
    }

    /// The grid drawn in map_server colours, `scale_px_per_cell` pixels per
    /// cell (fractional scales shrink big maps; each pixel takes its cell's colour).
    pub fn from_grid(grid: &OccupancyGrid, scale_px_per_cell: f64) -> Result<Self, RenderError> {
        Self::from_grid_colored(grid, scale_px_per_cell, |s| match s {
            CellState::Free => colors::FREE,
            CellState::Occupied => colors::OCCUPIED,
            CellState::Unknown => colors::UNKNOWN,
        })
    }

    /// A scale that keeps the picture's longer side near `target_px`
    /// (at most 8 pixels per cell).
    pub fn fit_scale(grid: &OccupancyGrid, target_px: u32) -> f64 {
        let side = grid.width().max(grid.height()) as f64;
        (target_px as f64 / side).min(8.0)
    }

    /// The grid with a colour per cell state chosen by the caller.
    pub fn from_grid_colored(
        grid: &OccupancyGrid,
        scale_px_per_cell: f64,
        color: impl Fn(CellState) -> Rgb,
    ) -> Result<Self, RenderError> {
        let lut = [
            color(CellState::Free),
            color(CellState::Occupied),
            color(CellState::Unknown),
        ];
        let cells = grid.cells();
        Self::from_grid_cells(grid, scale_px_per_cell, |i| lut[cells[i] as usize])
    }

    /// The grid with a colour per cell index (grid order) chosen by the
    /// caller: costmaps, cell decompositions, coverage counts in one pass.
    pub fn from_grid_cells(
        grid: &OccupancyGrid,
        scale_px_per_cell: f64,
        color: impl Fn(usize) -> Rgb,
    ) -> Result<Self, RenderError> {
        let s = if scale_px_per_cell.is_finite() && scale_px_per_cell > 0.0 {
            scale_px_per_cell
        } else {
            1.0
        };
        let w = (grid.width() as f64 * s).round().max(1.0);
        let h = (grid.height() as f64 * s).round().max(1.0);
        if w > MAX_SIDE_PX as f64 || h > MAX_SIDE_PX as f64 {
            return Err(RenderError::BadSize(w as u32, h as u32));
        }
        let (w, h) = (w as u32, h as u32);
        let view = View {
            origin: grid.origin(),
            m_per_px: grid.resolution_m() / s,
            height_px: h as f64,
        };
        let mut pic = Self::blank(w, h, colors::FREE, view)?;
        let cols: Vec<usize> = (0..w as usize)
            .map(|px| (((px as f64 + 0.5) / s) as usize).min(grid.width() - 1))
            .collect();
        let data = pic.pixmap.data_mut();
        for py in 0..h as usize {
            let row = grid.height() - 1 - (((py as f64 + 0.5) / s) as usize).min(grid.height() - 1);
            for (px, &col) in cols.iter().enumerate() {
                let c = color(row * grid.width() + col);
                let o = (py * w as usize + px) * 4;
                data[o..o + 4].copy_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
        Ok(pic)
    }

    /// A blank picture showing the world rectangle [min_x, max_x] × [min_y, max_y]
    /// at `px_per_m` pixels per metre.
    pub fn for_extent(
        min_x: f64,
        min_y: f64,
        max_x: f64,
        max_y: f64,
        px_per_m: f64,
        background: Rgb,
    ) -> Result<Self, RenderError> {
        let w = ((max_x - min_x) * px_per_m).ceil();
        let h = ((max_y - min_y) * px_per_m).ceil();
        if !(w.is_finite() && h.is_finite())
            || w < 1.0
            || h < 1.0
            || w > MAX_SIDE_PX as f64
            || h > MAX_SIDE_PX as f64
        {
            return Err(RenderError::BadSize(w.max(0.0) as u32, h.max(0.0) as u32));
        }
        let view = View {
            origin: Pose2::new(min_x, min_y, 0.0),
            m_per_px: 1.0 / px_per_m,
            height_px: h,
        };
        Self::blank(w as u32, h as u32, background, view)
    }

    /// A picture from raw RGB rows (row 0 at the top), e.g. a depth image;
    /// its view maps one metre to one pixel.
    pub fn from_rgb(width_px: u32, height_px: u32, rgb: &[u8]) -> Result<Self, RenderError> {
        if rgb.len() != width_px as usize * height_px as usize * 3 {
            return Err(RenderError::BadSize(width_px, height_px));
        }
        let view = View {
            origin: Pose2::IDENTITY,
            m_per_px: 1.0,
            height_px: height_px as f64,
        };
        let mut pic = Self::blank(width_px, height_px, [0, 0, 0], view)?;
        for (dst, src) in pic
            .pixmap
            .data_mut()
            .chunks_exact_mut(4)
            .zip(rgb.chunks_exact(3))
        {
            dst.copy_from_slice(&[src[0], src[1], src[2], 255]);
        }
        Ok(pic)
    }

    /// Pictures side by side (top-aligned, `gap_px` apart); the result keeps
    /// the first picture's view.
    pub fn hstack(parts: &[&Picture], gap_px: u32, background: Rgb) -> Result<Self, RenderError> {
        let Some(first) = parts.first() else {
            return Err(RenderError::BadSize(0, 0));
        };
        let w: u32 =
            parts.iter().map(|p| p.width()).sum::<u32>() + gap_px * (parts.len() as u32 - 1);
        let h = parts.iter().map(|p| p.height()).max().unwrap_or(1);
        let mut view = first.view;
        view.height_px = h as f64;
        view.origin = view.origin.compose(&Pose2::new(
            0.0,
            -((h - first.height()) as f64) * view.m_per_px,
            0.0,
        ));
        let mut out = Self::blank(w, h, background, view)?;
        let mut x = 0i32;
        for p in parts {
            out.pixmap.draw_pixmap(
                x,
                0,
                p.pixmap.as_ref(),
                &tiny_skia::PixmapPaint::default(),
                Transform::identity(),
                None,
            );
            x += (p.width() + gap_px) as i32;
        }
        Ok(out)
    }

    pub fn width(&self) -> u32 {
        self.pixmap.width()
    }
    pub fn height(&self) -> u32 {
        self.pixmap.height()
    }
    /// Metres per pixel of the view.
    pub fn m_per_px(&self) -> f64 {
        self.view.m_per_px
    }

    /// World point → picture pixel coordinates (x right, y down; fractional).
    pub fn world_to_px(&self, x: f64, y: f64) -> (f32, f32) {
        let (lx, ly) = self.view.origin.inverse().transform_point(x, y);
        (
            (lx / self.view.m_per_px) as f32,
            (self.view.height_px - ly / self.view.m_per_px) as f32,
        )
    }

    /// Colour of a pixel (x right, y down), if inside.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        self.pixmap.pixel(x, y).map(|c| {
            let c = c.demultiply();
            [c.red(), c.green(), c.blue()]
        })
    }

    /// Tints every cell of `grid` for which `mask(index)` holds with `color` at
    /// opacity `alpha` (any grid; each pixel takes the cell under its centre).
    pub fn tint_cells(
        &mut self,
        grid: &OccupancyGrid,
        mask: impl Fn(usize) -> bool,
        color: Rgb,
        alpha: f32,
    ) {
        let a = alpha.clamp(0.0, 1.0);
        let (w, h) = (self.width() as usize, self.height() as usize);
        let view = self.view;
        let data = self.pixmap.data_mut();
        for py in 0..h {
            for px in 0..w {
                let (x, y) = view_px_to_world(&view, px as f64 + 0.5, py as f64 + 0.5);
                let Some(cell) = grid.world_to_cell(x, y) else {
                    continue;
                };
                if !mask(grid.index(cell)) {
                    continue;
                }
                let o = (py * w + px) * 4;
                for k in 0..3 {
                    data[o + k] =
                        (data[o + k] as f32 * (1.0 - a) + color[k] as f32 * a).round() as u8;
                }
            }
        }
    }

    /// Picture pixel coordinates (x right, y down) → world point.
    pub fn px_to_world(&self, px: f64, py: f64) -> (f64, f64) {
        view_px_to_world(&self.view, px, py)
    }

    /// A polyline through world points, `width_px` wide.
    pub fn polyline(&mut self, points: &[(f64, f64)], color: Rgb, width_px: f32) {
        if points.len() < 2 {
            if let Some(&(x, y)) = points.first() {
                self.disc(x, y, width_px.max(1.0), color);
            }
            return;
        }
        let mut pb = PathBuilder::new();
        for (i, &(x, y)) in points.iter().enumerate() {
            let (px, py) = self.world_to_px(x, y);
            if i == 0 {
                pb.move_to(px, py);
            } else {
                pb.line_to(px, py);
            }
        }
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width: width_px.max(0.1),
                line_join: tiny_skia::LineJoin::Round,
                line_cap: tiny_skia::LineCap::Round,
                ..Stroke::default()
            };
            self.pixmap.stroke_path(
                &path,
                &paint(color, 1.0),
                &stroke,
                Transform::identity(),
                None,
            );
        }
    }

    /// A filled disc at a world point, radius in pixels.
    pub fn disc(&mut self, x: f64, y: f64, radius_px: f32, color: Rgb) {
        let (px, py) = self.world_to_px(x, y);
        if let Some(path) = PathBuilder::from_circle(px, py, radius_px.max(0.5)) {
            self.pixmap.fill_path(
                &path,
                &paint(color, 1.0),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }

    /// A filled disc with a radius in metres, at opacity `alpha` (robot footprints, tool discs).
    pub fn disc_m(&mut self, x: f64, y: f64, radius_m: f64, color: Rgb, alpha: f32) {
        let (px, py) = self.world_to_px(x, y);
        let r = (radius_m / self.view.m_per_px) as f32;
        if let Some(path) = PathBuilder::from_circle(px, py, r.max(0.5)) {
            self.pixmap.fill_path(
                &path,
                &paint(color, alpha),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }

    /// A pose: a disc with a heading tick `length_m` long.
    pub fn pose(&mut self, pose: Pose2, length_m: f64, color: Rgb) {
        let (hx, hy) = pose.transform_point(length_m, 0.0);
        self.polyline(&[(pose.x, pose.y), (hx, hy)], color, 2.0);
        self.disc(pose.x, pose.y, 3.0, color);
    }

    /// A line between two picture pixels (x right, y down), e.g. to mark image rows.
    pub fn line_px(&mut self, x0: f32, y0: f32, x1: f32, y1: f32, color: Rgb, width_px: f32) {
        let mut pb = PathBuilder::new();
        pb.move_to(x0, y0);
        pb.line_to(x1, y1);
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width: width_px.max(0.1),
                ..Stroke::default()
            };
            self.pixmap.stroke_path(
                &path,
                &paint(color, 1.0),
                &stroke,
                Transform::identity(),
                None,
            );
        }
    }

    /// A filled rectangle in picture pixels.
    pub fn rect_px(&mut self, x: f32, y: f32, w: f32, h: f32, color: Rgb, alpha: f32) {
        if let Some(r) = tiny_skia::Rect::from_xywh(x, y, w.max(0.1), h.max(0.1)) {
            self.pixmap
                .fill_rect(r, &paint(color, alpha), Transform::identity(), None);
        }
    }

    /// Text in a small built-in pixel font (digits, `.`, `-`, `:`, `%`, `m`,
    /// space and upper-case letters), top-left at picture pixel (x, y),
    /// `size` pixels per font dot.
    pub fn text(&mut self, x: f32, y: f32, text: &str, color: Rgb, size: f32) {
        let mut cx = x;
        for ch in text.chars() {
            let glyph = font::glyph(ch.to_ascii_uppercase());
            for (r, bits) in glyph.iter().enumerate() {
                for c in 0..3 {
                    if bits & (0b100 >> c) != 0 {
                        self.rect_px(
                            cx + c as f32 * size,
                            y + r as f32 * size,
                            size,
                            size,
                            color,
                            1.0,
                        );
                    }
                }
            }
            cx += 4.0 * size;
        }
    }

    /// A scale bar (a round number of metres, about a fifth of the width)
    /// with its length written beside it, in the lower-left corner.
    pub fn scale_bar(&mut self) {
        let width_m = self.width() as f64 * self.view.m_per_px;
        let target = width_m / 5.0;
        let mut bar_m = 0.01;
        for step in [1.0, 2.0, 5.0].iter().cycle().scan(0.01, |base, &k| {
            let v = *base * k;
            if k == 5.0 {
                *base *= 10.0;
            }
            Some(v)
        }) {
            if step > target || step > 1e5 {
                break;
            }
            bar_m = step;
        }
        let len_px = (bar_m / self.view.m_per_px) as f32;
        let dot = (self.height().min(self.width()) as f32 / 150.0).clamp(1.0, 3.0);
        let x0 = 8.0 * dot;
        let y0 = self.height() as f32 - 8.0 * dot;
        self.rect_px(
            x0 - 2.0 * dot,
            y0 - 9.0 * dot,
            len_px + 24.0 * dot,
            11.0 * dot,
            [255, 255, 255],
            0.85,
        );
        self.rect_px(x0, y0 - dot, len_px, 2.0 * dot, colors::TEXT, 1.0);
        self.rect_px(x0, y0 - 4.0 * dot, dot, 5.0 * dot, colors::TEXT, 1.0);
        self.rect_px(
            x0 + len_px - dot,
            y0 - 4.0 * dot,
            dot,
            5.0 * dot,
            colors::TEXT,
            1.0,
        );
        let label = if bar_m >= 1.0 {
            format!("{} m", bar_m as i64)
        } else {
            format!("{bar_m:.2} m")
        };
        self.text(
            x0 + len_px + 3.0 * dot,
            y0 - 7.0 * dot,
            &label,
            colors::TEXT,
            dot,
        );
    }

    /// The picture as PNG bytes.
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        self.pixmap
            .encode_png()
            .map_err(|e| RenderError::Encode(e.to_string()))
    }

    /// Saves as PNG, atomically.
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        let bytes = self.encode_png()?;
        write_bytes_atomic(path, &bytes).map_err(|source| RenderError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

fn view_px_to_world(view: &View, px: f64, py: f64) -> (f64, f64) {
    view.origin
        .transform_point(px * view.m_per_px, (view.height_px - py) * view.m_per_px)
}

/// A 3×5 pixel font: each glyph is five rows of three bits.
mod font {
    pub fn glyph(c: char) -> [u8; 5] {
        match c {
            '0' => [7, 5, 5, 5, 7],
            '1' => [2, 6, 2, 2, 7],
            '2' => [7, 1, 7, 4, 7],
            '3' => [7, 1, 7, 1, 7],
            '4' => [5, 5, 7, 1, 1],
            '5' => [7, 4, 7, 1, 7],
            '6' => [7, 4, 7, 5, 7],
            '7' => [7, 1, 1, 1, 1],
            '8' => [7, 5, 7, 5, 7],
            '9' => [7, 5, 7, 1, 7],
            '.' => [0, 0, 0, 0, 2],
            ',' => [0, 0, 0, 2, 4],
            '-' => [0, 0, 7, 0, 0],
            ':' => [0, 2, 0, 2, 0],
            '%' => [5, 1, 2, 4, 5],
            '/' => [1, 1, 2, 4, 4],
            '=' => [0, 7, 0, 7, 0],
            'A' => [2, 5, 7, 5, 5],
            'B' => [6, 5, 6, 5, 6],
            'C' => [7, 4, 4, 4, 7],
            'D' => [6, 5, 5, 5, 6],
            'E' => [7, 4, 6, 4, 7],
            'F' => [7, 4, 6, 4, 4],
            'G' => [7, 4, 5, 5, 7],
            'H' => [5, 5, 7, 5, 5],
            'I' => [7, 2, 2, 2, 7],
            'J' => [1, 1, 1, 5, 7],
            'K' => [5, 5, 6, 5, 5],
            'L' => [4, 4, 4, 4, 7],
            'M' => [5, 7, 7, 5, 5],
            'N' => [6, 5, 5, 5, 5],
            'O' => [7, 5, 5, 5, 7],
            'P' => [7, 5, 7, 4, 4],
            'Q' => [7, 5, 5, 7, 1],
            'R' => [6, 5, 6, 5, 5],
            'S' => [7, 4, 7, 1, 7],
            'T' => [7, 2, 2, 2, 2],
            'U' => [5, 5, 5, 5, 7],
            'V' => [5, 5, 5, 5, 2],
            'W' => [5, 5, 7, 7, 5],
            'X' => [5, 5, 2, 5, 5],
            'Y' => [5, 5, 2, 2, 2],
            'Z' => [7, 1, 2, 4, 7],
            _ => [0, 0, 0, 0, 0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridCell;

    fn grid() -> OccupancyGrid {
        let mut g =
            OccupancyGrid::new(20, 10, 0.1, Pose2::new(1.0, 2.0, 0.0), CellState::Free).unwrap();
        g.set(GridCell { col: 0, row: 0 }, CellState::Occupied);
        g.set(GridCell { col: 19, row: 9 }, CellState::Unknown);
        g
    }

    #[test]
    fn grid_rows_are_drawn_bottom_up() {
        let p = Picture::from_grid(&grid(), 2.0).unwrap();
        assert_eq!((p.width(), p.height()), (40, 20));
        // Cell (0, 0) is at the bottom-left of the picture.
        assert_eq!(p.pixel(0, 19), Some(colors::OCCUPIED));
        assert_eq!(p.pixel(39, 0), Some(colors::UNKNOWN));
        assert_eq!(p.pixel(20, 10), Some(colors::FREE));
    }

    #[test]
    fn world_points_land_on_their_cells() {
        let g = grid();
        let p = Picture::from_grid(&g, 2.0).unwrap();
        let (x, y) = g.cell_center(GridCell { col: 0, row: 0 });
        let (px, py) = p.world_to_px(x, y);
        assert!(
            (px - 1.0).abs() < 1e-4 && (py - 19.0).abs() < 1e-4,
            "{px} {py}"
        );
    }

    #[test]
    fn per_cell_colours_follow_grid_order() {
        let g = grid();
        let target = g.index(GridCell { col: 3, row: 1 });
        let p =
            Picture::from_grid_cells(&g, 1.0, |i| if i == target { [1, 2, 3] } else { [9, 9, 9] })
                .unwrap();
        assert_eq!(p.pixel(3, 8), Some([1, 2, 3]));
        assert_eq!(p.pixel(3, 7), Some([9, 9, 9]));
    }

    #[test]
    fn tint_marks_only_masked_cells() {
        let g = grid();
        let mut p = Picture::from_grid(&g, 1.0).unwrap();
        let target = g.index(GridCell { col: 5, row: 3 });
        p.tint_cells(&g, |i| i == target, [255, 0, 0], 1.0);
        assert_eq!(p.pixel(5, 6), Some([255, 0, 0]));
        assert_eq!(p.pixel(6, 6), Some(colors::FREE));
    }

    #[test]
    fn saved_png_holds_the_drawn_path_pose_and_map_pixel_for_pixel() {
        let g = grid();
        let mut p = Picture::from_grid(&g, 4.0).unwrap();
        p.polyline(&[(1.05, 2.05), (2.9, 2.95)], colors::PATH, 2.0);
        p.pose(Pose2::new(1.5, 2.5, 0.3), 0.2, colors::START);
        p.scale_bar();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.png");
        p.save_png(&out).unwrap();
        // Decode the file with the png crate, not with this module.
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (80, 40));
        assert_eq!(info.color_type, png::ColorType::Rgba);
        let at = |x: u32, y: u32| {
            let i = 4 * (y * info.width + x) as usize;
            assert_eq!(buf[i + 3], 255, "opaque");
            [buf[i], buf[i + 1], buf[i + 2]]
        };
        for y in 0..info.height {
            for x in 0..info.width {
                assert_eq!(Some(at(x, y)), p.pixel(x, y), "pixel ({x}, {y})");
            }
        }
        let near = |wx: f64, wy: f64, c: Rgb| {
            let (px, py) = p.world_to_px(wx, wy);
            (-1..=1).any(|dy: i32| {
                (-1..=1).any(|dx: i32| at((px as i32 + dx) as u32, (py as i32 + dy) as u32) == c)
            })
        };
        // The path's middle, the pose's position, the unknown corner cell
        // (the scale bar covers the occupied one at the bottom left).
        assert!(near(1.975, 2.5, colors::PATH), "no path pixel mid-path");
        assert!(near(1.5, 2.5, colors::START), "no pose pixel at the pose");
        assert!(
            !near(2.5, 2.2, colors::PATH),
            "path pixel far from the path"
        );
        assert_eq!(at(78, 1), colors::UNKNOWN);
    }

    #[test]
    fn oversized_pictures_are_refused() {
        assert!(Picture::for_extent(0.0, 0.0, 1e6, 1.0, 100.0, colors::FREE).is_err());
        assert!(Picture::for_extent(0.0, 0.0, f64::NAN, 1.0, 100.0, colors::FREE).is_err());
    }
}
