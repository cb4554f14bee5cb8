//! ROS map_server maps: a YAML metadata file plus a PGM/PNG image.
//!
//! Reading follows Nav2 `map_io::loadMapFromFile` pixel for pixel:
//! * shade = mean of the R, G, B samples (a gray pixel counts as R = G = B),
//!   in `trinary` mode with the alpha sample averaged in as well; scaled to [0, 1];
//! * occ = 1 − shade, or shade with `negate`;
//! * `trinary`: occ > occupied_thresh → occupied, occ < free_thresh → free,
//!   else unknown;
//! * `scale`: a pixel that is not fully opaque is unknown; otherwise as trinary,
//!   and between the thresholds the occupancy value is
//!   rint((occ − free_thresh) / (occupied_thresh − free_thresh) · 100);
//! * `raw`: value = round(shade · 255) (Nav2 ignores `negate` here), kept when
//!   in 0..=100, else unknown.
//!
//! In `scale` and `raw` mode the grid gets a probability layer holding the
//! published occupancy value / 100 (NaN for unknown); cell states come from the
//! thresholds (`raw`: applied to value / 100), so between the thresholds a cell
//! is unknown.
//!
//! Writing follows map_saver's trinary output: free 254, occupied 0,
//! unknown 205, with the YAML keys map_saver writes and its thresholds
//! (occupied 0.65, free 0.196, which read 205 back as unknown).

use super::raster::{encode_pgm, read_raster, Raster, Samples};
use super::yaml::{metadata_text, read_metadata, MapMetadata, MapMode};
use super::MapError;
use crate::atomic::write_bytes_atomic;
use crate::grid::{CellState, OccupancyGrid};
use std::path::{Path, PathBuf};

/// Pixel value map_saver writes for a free cell.
pub const SAVED_FREE: u8 = 254;
/// Pixel value map_saver writes for an occupied cell.
pub const SAVED_OCCUPIED: u8 = 0;
/// Pixel value map_saver writes for an unknown cell.
pub const SAVED_UNKNOWN: u8 = 205;
/// `occupied_thresh` ROS map_saver writes.
pub const SAVED_OCCUPIED_THRESH: f64 = 0.65;
/// `free_thresh` ROS map_saver writes (Nav2 writes 0.25, which would read the
/// unknown value 205, occ = 0.196, back as free).
pub const SAVED_FREE_THRESH: f64 = 0.196;

/// Reads a map_server map from its YAML file.
pub fn read_map_server(yaml_path: &Path) -> Result<OccupancyGrid, MapError> {
    let meta = read_metadata(yaml_path)?;
    let in_image = |e: MapError| MapError::InImage {
        yaml: yaml_path.to_path_buf(),
        err: Box::new(e),
    };
    let raster = read_raster(&meta.image).map_err(in_image)?;
    grid_from_raster(&meta, &raster).map_err(in_image)
}

/// One pixel's result under map_server's rules.
#[derive(Clone, Copy)]
struct Classified {
    state: CellState,
    /// Published occupancy / 100, NaN for unknown (scale/raw only).
    probability: f32,
}

/// Applies map_server's rules to one pixel; `color_mean` is the mean of the
/// R, G, B samples and `alpha` the alpha sample, both scaled to [0, 1].
fn classify(meta: &MapMetadata, color_mean: f64, alpha: Option<f64>) -> Classified {
    let unknown = Classified {
        state: CellState::Unknown,
        probability: f32::NAN,
    };
    match meta.mode {
        MapMode::Trinary | MapMode::Scale => {
            let shade = match (meta.mode, alpha) {
                (MapMode::Trinary, Some(a)) => (3.0 * color_mean + a) / 4.0,
                _ => color_mean,
            };
            if meta.mode == MapMode::Scale && alpha.is_some_and(|a| a != 1.0) {
                return unknown;
            }
            let occ = if meta.negate { shade } else { 1.0 - shade };
            if meta.occupied_thresh < occ {
                Classified {
                    state: CellState::Occupied,
                    probability: 1.0,
                }
            } else if occ < meta.free_thresh {
                Classified {
                    state: CellState::Free,
                    probability: 0.0,
                }
            } else {
                let value = ((occ - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh)
                    * 100.0)
                    .round_ties_even();
                Classified {
                    state: CellState::Unknown,
                    probability: if meta.mode == MapMode::Scale {
                        (value / 100.0) as f32
                    } else {
                        f32::NAN
                    },
                }
            }
        }
        MapMode::Raw => {
            let value = (color_mean * 255.0).round();
            if !(0.0..=100.0).contains(&value) {
                return unknown;
            }
            let p = value / 100.0;
            let state = if meta.occupied_thresh < p {
                CellState::Occupied
            } else if p < meta.free_thresh {
                CellState::Free
            } else {
                CellState::Unknown
            };
            Classified {
                state,
                probability: p as f32,
            }
        }
    }
}

/// Builds the grid from decoded image pixels under the metadata's rules.
pub fn grid_from_raster(meta: &MapMetadata, raster: &Raster) -> Result<OccupancyGrid, MapError> {
    let (w, h) = (raster.width, raster.height);
    let n = w * h;
    let ch = raster.channels;
    if raster.samples.len() != n * ch {
        return Err(MapError::image(
            &meta.image,
            "decoded sample count does not match the image size".to_string(),
        ));
    }
    let max = f64::from(raster.max_value);
    let has_alpha = raster.has_alpha();
    let keep_probability = meta.mode != MapMode::Trinary;
    let mut prob = if keep_probability {
        vec![f32::NAN; n]
    } else {
        Vec::new()
    };

    let cells = if let (Samples::U8(data), 1) = (&raster.samples, ch) {
        // Fast path: 8-bit single-channel images through a lookup table,
        // grid rows (bottom image row first) appended in order.
        let lut: Vec<Classified> = (0..=255u16)
            .map(|v| classify(meta, f64::from(v) / max, None))
            .collect();
        let mut states = [CellState::Unknown; 256];
        for (s, c) in states.iter_mut().zip(&lut) {
            *s = c.state;
        }
        let mut cells = Vec::with_capacity(n);
        for src in data.chunks_exact(w).rev() {
            cells.extend(src.iter().map(|&v| states[usize::from(v)]));
        }
        if keep_probability {
            for (img_row, src) in data.chunks_exact(w).enumerate() {
                let start = (h - 1 - img_row) * w;
                for (d, &v) in prob[start..start + w].iter_mut().zip(src) {
                    *d = lut[v as usize].probability;
                }
            }
        }
        cells
    } else {
        let mut cells = vec![CellState::Unknown; n];
        let color = raster.color_channels();
        for img_row in 0..h {
            let start = (h - 1 - img_row) * w;
            for col in 0..w {
                let base = (img_row * w + col) * ch;
                let sum: f64 = (0..color)
                    .map(|k| f64::from(raster.samples.get(base + k)))
                    .sum();
                let color_mean = sum / (color as f64 * max);
                let alpha = has_alpha.then(|| f64::from(raster.samples.get(base + ch - 1)) / max);
                let c = classify(meta, color_mean, alpha);
                cells[start + col] = c.state;
                if keep_probability {
                    prob[start + col] = c.probability;
                }
            }
        }
        cells
    };

    let mut grid =
        OccupancyGrid::from_cells(w, h, meta.resolution_m, meta.origin, cells).map_err(|err| {
            MapError::Grid {
                path: meta.image.clone(),
                err,
            }
        })?;
    if keep_probability {
        grid.set_probability(Some(prob))
            .map_err(|err| MapError::Grid {
                path: meta.image.clone(),
                err,
            })?;
    }
    Ok(grid)
}

/// The image file `save_map_server` writes beside `yaml_path`: same stem, `.pgm`.
pub fn image_path_for(yaml_path: &Path) -> PathBuf {
    yaml_path.with_extension("pgm")
}

/// Writes `grid` as map_saver does: `<stem>.pgm` (254 free, 0 occupied, 205
/// unknown) beside the YAML, both atomically (image first, then YAML).
pub fn save_map_server(yaml_path: &Path, grid: &OccupancyGrid) -> Result<(), MapError> {
    let image_path = image_path_for(yaml_path);
    if image_path == yaml_path {
        return Err(MapError::Unsupported {
            path: yaml_path.to_path_buf(),
            msg: "the YAML file needs a .yaml extension so that the image can sit beside it"
                .to_string(),
        });
    }
    let image_name = image_path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| MapError::Unsupported {
            path: yaml_path.to_path_buf(),
            msg: "file name is not valid UTF-8".to_string(),
        })?
        .to_string();
    let gray = trinary_pixels(grid, SAVED_FREE, SAVED_OCCUPIED, SAVED_UNKNOWN);
    let comment = format!("CREATOR: sweeper {:.3} m/pix", grid.resolution_m());
    let pgm = encode_pgm(grid.width(), grid.height(), &gray, &comment);
    let image_existed = image_path.exists();
    write_bytes_atomic(&image_path, &pgm).map_err(|e| MapError::write(&image_path, e))?;
    let text = metadata_text(
        &image_name,
        grid.resolution_m(),
        grid.origin(),
        SAVED_OCCUPIED_THRESH,
        SAVED_FREE_THRESH,
    );
    if let Err(e) = write_bytes_atomic(yaml_path, text.as_bytes()) {
        // Leave no orphan image behind (one we replaced cannot come back).
        if !image_existed {
            let _ = std::fs::remove_file(&image_path);
        }
        return Err(MapError::write(yaml_path, e));
    }
    Ok(())
}

/// Cell states as image rows (row 0 at the top), one gray byte per pixel.
pub(crate) fn trinary_pixels(grid: &OccupancyGrid, free: u8, occupied: u8, unknown: u8) -> Vec<u8> {
    let (w, h) = (grid.width(), grid.height());
    let mut out = Vec::with_capacity(w * h);
    for img_row in 0..h {
        let row = h - 1 - img_row;
        out.extend(
            grid.cells()[row * w..(row + 1) * w]
                .iter()
                .map(|s| match s {
                    CellState::Free => free,
                    CellState::Occupied => occupied,
                    CellState::Unknown => unknown,
                }),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridCell;
    use crate::pose::Pose2;

    fn meta(mode: MapMode, negate: bool) -> MapMetadata {
        MapMetadata {
            image: PathBuf::from("x.pgm"),
            resolution_m: 0.05,
            origin: Pose2::new(1.0, 2.0, 0.0),
            negate,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode,
        }
    }

    fn gray(values: &[u8], w: usize) -> Raster {
        Raster {
            width: w,
            height: values.len() / w,
            channels: 1,
            max_value: 255,
            samples: Samples::U8(values.to_vec()),
        }
    }

    #[test]
    fn trinary_thresholds_and_row_flip() {
        // Top image row: 0 (occ), 254 (free); bottom row: 205 (unknown), 89 / 90.
        let g =
            grid_from_raster(&meta(MapMode::Trinary, false), &gray(&[0, 254, 205, 90], 2)).unwrap();
        // Grid row 0 is the bottom image row.
        assert_eq!(g.get(GridCell { col: 0, row: 0 }), Some(CellState::Unknown));
        // 90: occ = 165/255 = 0.647 < 0.65 → unknown.
        assert_eq!(g.get(GridCell { col: 1, row: 0 }), Some(CellState::Unknown));
        assert_eq!(
            g.get(GridCell { col: 0, row: 1 }),
            Some(CellState::Occupied)
        );
        assert_eq!(g.get(GridCell { col: 1, row: 1 }), Some(CellState::Free));
        assert!(g.probability().is_none());
        // 89: occ = 166/255 = 0.651 > 0.65 → occupied.
        let g = grid_from_raster(&meta(MapMode::Trinary, false), &gray(&[89], 1)).unwrap();
        assert_eq!(g.cells()[0], CellState::Occupied);
        // negate swaps black and white.
        let g = grid_from_raster(&meta(MapMode::Trinary, true), &gray(&[0, 254], 2)).unwrap();
        assert_eq!(g.cells(), &[CellState::Free, CellState::Occupied]);
    }

    /// Colour and 16-bit images take the general path (not the 8-bit grey
    /// lookup table): their grid rows must be flipped the same way, grid row
    /// 0 being the bottom image row.
    #[test]
    fn colour_and_16_bit_images_flip_rows_like_grey_ones() {
        // Top image row black (occupied), bottom row white (free).
        let rgb = Raster {
            width: 1,
            height: 2,
            channels: 3,
            max_value: 255,
            samples: Samples::U8(vec![0, 0, 0, 255, 255, 255]),
        };
        let wide = Raster {
            width: 1,
            height: 2,
            channels: 1,
            max_value: 65535,
            samples: Samples::U16(vec![0, 65535]),
        };
        for r in [rgb, wide] {
            let g = grid_from_raster(&meta(MapMode::Trinary, false), &r).unwrap();
            assert_eq!(g.get(GridCell { col: 0, row: 0 }), Some(CellState::Free));
            assert_eq!(
                g.get(GridCell { col: 0, row: 1 }),
                Some(CellState::Occupied)
            );
        }
    }

    #[test]
    fn alpha_and_colour_as_map_server() {
        // RGBA: trinary averages alpha in; a fully transparent white pixel has
        // shade (3·1 + 0)/4 = 0.75, occ 0.25 → unknown.
        let r = Raster {
            width: 2,
            height: 1,
            channels: 4,
            max_value: 255,
            samples: Samples::U8(vec![255, 255, 255, 0, 255, 255, 255, 255]),
        };
        let g = grid_from_raster(&meta(MapMode::Trinary, false), &r).unwrap();
        assert_eq!(g.cells(), &[CellState::Unknown, CellState::Free]);
        // Scale: not opaque → unknown, opaque white → free.
        let g = grid_from_raster(&meta(MapMode::Scale, false), &r).unwrap();
        assert_eq!(g.cells(), &[CellState::Unknown, CellState::Free]);
        let p = g.probability().unwrap();
        assert!(p[0].is_nan() && p[1] == 0.0);
        // RGB mean: (255 + 0 + 0)/3 = 85 → occ 0.667 → occupied.
        let rgb = Raster {
            width: 1,
            height: 1,
            channels: 3,
            max_value: 255,
            samples: Samples::U8(vec![255, 0, 0]),
        };
        let g = grid_from_raster(&meta(MapMode::Trinary, false), &rgb).unwrap();
        assert_eq!(g.cells(), &[CellState::Occupied]);
    }

    #[test]
    fn scale_and_raw_values() {
        // Scale: occ = 0.423 (v = 147) → rint((0.4235 − 0.196)/0.454·100) = 50.
        let g = grid_from_raster(&meta(MapMode::Scale, false), &gray(&[147, 0], 2)).unwrap();
        let p = g.probability().unwrap();
        assert_eq!(g.cells()[0], CellState::Unknown);
        assert!((p[0] - 0.50).abs() < 1e-6, "{}", p[0]);
        assert_eq!((g.cells()[1], p[1]), (CellState::Occupied, 1.0));
        // Raw: the value is the occupancy percent; > 100 is unknown.
        let g = grid_from_raster(&meta(MapMode::Raw, false), &gray(&[0, 100, 50, 101], 4)).unwrap();
        assert_eq!(
            g.cells(),
            &[
                CellState::Free,
                CellState::Occupied,
                CellState::Unknown,
                CellState::Unknown
            ]
        );
        let p = g.probability().unwrap();
        assert_eq!((p[0], p[1], p[2]), (0.0, 1.0, 0.5));
        assert!(p[3].is_nan());
    }

    #[test]
    fn saved_values_read_back_as_written() {
        let m = meta(MapMode::Trinary, false);
        let m = MapMetadata {
            occupied_thresh: SAVED_OCCUPIED_THRESH,
            free_thresh: SAVED_FREE_THRESH,
            ..m
        };
        let g =
            grid_from_raster(&m, &gray(&[SAVED_FREE, SAVED_OCCUPIED, SAVED_UNKNOWN], 3)).unwrap();
        assert_eq!(
            g.cells(),
            &[CellState::Free, CellState::Occupied, CellState::Unknown]
        );
    }
}
