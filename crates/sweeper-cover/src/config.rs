//! Coverage-planning parameters, with documented defaults.

use serde::{Deserialize, Serialize};

/// The lane pattern inside each cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Pattern {
    /// Back-and-forth lanes along the cell's long edge (thesis §3.4; Choset 2000).
    #[default]
    Boustrophedon,
    /// Concentric rings from the cell's wall inwards (the thesis's "回字形" alternative).
    Spiral,
}

/// Parameters of [`crate::plan_coverage`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoverConfig {
    /// Robot radius in metres: the configuration space keeps cells farther
    /// than this from every obstacle. Default 0.3 m (ipa_coverage_planning's
    /// evaluation setting, Bormann et al. ICRA 2018).
    pub robot_radius_m: f64,
    /// Radius of the cleaning tool in metres. Default 0.3 m (same source).
    pub tool_radius_m: f64,
    /// How much neighbouring lanes overlap, in metres: lane spacing is
    /// 2 × tool radius − overlap. Default 0.0 m: the swept discs of adjacent
    /// lanes touch exactly (ipa's boustrophedon explorer spaces lanes by the
    /// full coverage diameter); the sweep-up pass catches the gaps.
    pub overlap_m: f64,
    /// Side of the square kernel (cells) of the morphological closing of the
    /// obstacles before planning. Default 2 (ipa_coverage_planning closes with
    /// a 2-cell kernel). 0 or 1 disables it. Closing only adds obstacle, so the
    /// configuration space can only shrink.
    pub closing_kernel_cells: usize,
    /// Cells smaller than this area (m²) are merged into a neighbour. Default
    /// 0.5 m² (a little over one robot footprint of radius 0.3 m is 0.28 m²;
    /// ipa merges cells below its `min_cell_area` of 10 px² scaled to area).
    pub min_cell_area_m2: f64,
    /// Lane pattern. Default boustrophedon (the thesis's choice).
    pub pattern: Pattern,
    /// Also plan with the sweep direction turned by 90° and keep the shorter
    /// plan. Default true (costs about twice the decomposition time).
    pub try_perpendicular: bool,
    /// Visit coverable pockets the lanes missed in a final sweep-up pass.
    /// Default true (needed for ≥ 99 % coverage near ragged walls).
    pub sweep_up: bool,
    /// Follow every wall the configuration space touches (outer walls and
    /// each piece of furniture) once, as robot vacuums' edge-cleaning mode
    /// does (e.g. iRobot Roomba's wall following, Jones 2006 "Robots at the
    /// tipping point", IEEE RAM 13(1)), so the strip along walls is cleaned
    /// without many short sweep-up detours. Default true.
    pub edge_pass: bool,
    /// Treat small obstacles as islands the lanes go around instead of
    /// critical points that split cells: holes of the configuration space no
    /// wider than 2 × robot radius + the lane spacing (an obstacle up to one
    /// cleaning width, e.g. table and chair legs); boustrophedon pattern only (spiral
    /// rings follow a cell's outer border). Default true (the thesis's
    /// conference room keeps a handful of cells, §3.4).
    pub islands: bool,
    /// Merge cells across critical points while every sweep line still meets
    /// the cell in one segment (boustrophedon merge). Default true.
    pub merge_monotone: bool,
    /// Up to this many cells the cell order is exact (Held–Karp dynamic
    /// programming); beyond, nearest neighbour + 2-opt + Or-opt. Default 11.
    pub exact_order_max_cells: usize,
}

impl Default for CoverConfig {
    fn default() -> Self {
        CoverConfig {
            robot_radius_m: 0.3,
            tool_radius_m: 0.3,
            overlap_m: 0.0,
            closing_kernel_cells: 2,
            min_cell_area_m2: 0.5,
            pattern: Pattern::Boustrophedon,
            try_perpendicular: true,
            sweep_up: true,
            edge_pass: true,
            islands: true,
            merge_monotone: true,
            exact_order_max_cells: 11,
        }
    }
}
