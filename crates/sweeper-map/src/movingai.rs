//! Moving AI grid benchmark maps (`.map`, Sturtevant, "Benchmarks for
//! Grid-Based Pathfinding", IEEE TCIAIG 2012).
//!
//! The format is a four-line header — `type octile`, `height H`, `width W`,
//! `map` — followed by `H` rows of `W` characters. `.` `G` `S` are passable,
//! `@` `O` `T` `W` are blocked. The file's (0, 0) is the top-left corner, with
//! x = column and y = row, so a file row is exactly an image [`Pixel`] row
//! (`grid row = H − 1 − file row`). Line endings may be LF or CRLF.
//!
//! Cells are [`CellState::Free`] or [`CellState::Occupied`]; the format has no
//! unknown state, so [`write_movingai`] writes unknown cells as `O` ("out of
//! bounds"), which reads back as occupied.
//!
//! [`Pixel`]: crate::grid::Pixel

use crate::atomic::write_atomic;
use crate::grid::{CellState, GridError, OccupancyGrid};
use crate::pose::Pose2;
use std::path::Path;

/// Metres per cell when the caller gives none: one benchmark cell is one unit.
pub const DEFAULT_RESOLUTION_M: f64 = 1.0;

/// Why a Moving AI map could not be read or written. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum MovingAiError {
    #[error("{name}: {source}")]
    Io {
        name: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{name}: line {line}: {message}")]
    Parse {
        name: String,
        line: usize,
        message: String,
    },
    #[error("{name}: {source}")]
    Grid {
        name: String,
        #[source]
        source: GridError,
    },
}

/// Reads a Moving AI `.map` file at [`DEFAULT_RESOLUTION_M`] (1 m per cell).
pub fn read_movingai(path: &Path) -> Result<OccupancyGrid, MovingAiError> {
    read_movingai_with_resolution(path, DEFAULT_RESOLUTION_M)
}

/// Reads a Moving AI `.map` file with `resolution_m` metres per cell.
pub fn read_movingai_with_resolution(
    path: &Path,
    resolution_m: f64,
) -> Result<OccupancyGrid, MovingAiError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| MovingAiError::Io {
        name: name.clone(),
        source,
    })?;
    let text = String::from_utf8_lossy(&bytes);
    parse_movingai_with_resolution(&text, &name, resolution_m)
}

/// Parses the text of a `.map` file at 1 m per cell; `name` labels errors.
pub fn parse_movingai(text: &str, name: &str) -> Result<OccupancyGrid, MovingAiError> {
    parse_movingai_with_resolution(text, name, DEFAULT_RESOLUTION_M)
}

/// Parses the text of a `.map` file with `resolution_m` metres per cell.
pub fn parse_movingai_with_resolution(
    text: &str,
    name: &str,
    resolution_m: f64,
) -> Result<OccupancyGrid, MovingAiError> {
    let err = |line: usize, message: String| MovingAiError::Parse {
        name: name.to_string(),
        line,
        message,
    };
    // `lines` strips `\n` and `\r\n` and yields no empty last line.
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));

    let mut height: Option<usize> = None;
    let mut width: Option<usize> = None;
    let mut saw_type = false;
    let mut last_line = 0;
    // Header: keyword lines until `map`.
    loop {
        let Some((n, line)) = lines.next() else {
            return Err(err(
                last_line,
                "file ends before the `map` line of the header".into(),
            ));
        };
        last_line = n;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let mut parts = line.split_whitespace();
        let key = parts.next().unwrap_or("");
        let value = parts.next();
        match key {
            "type" => {
                if value.is_none() {
                    return Err(err(n, "`type` has no value".into()));
                }
                saw_type = true;
            }
            "height" | "width" => {
                let v = value
                    .and_then(|v| v.parse::<usize>().ok())
                    .filter(|&v| v > 0)
                    .ok_or_else(|| {
                        err(
                            n,
                            format!("`{key}` needs a positive whole number, got {line:?}"),
                        )
                    })?;
                if key == "height" {
                    height = Some(v);
                } else {
                    width = Some(v);
                }
            }
            "map" => break,
            _ => {
                return Err(err(
                    n,
                    format!(
                        "unexpected header line {line:?} (expected type, height, width or map)"
                    ),
                ))
            }
        }
    }
    if !saw_type {
        return Err(err(last_line, "header has no `type` line".into()));
    }
    let (Some(h), Some(w)) = (height, width) else {
        return Err(err(
            last_line,
            "header needs both `height` and `width` before `map`".into(),
        ));
    };
    if w.checked_mul(h).is_none_or(|n| n > crate::grid::MAX_CELLS) {
        return Err(MovingAiError::Grid {
            name: name.to_string(),
            source: GridError::BadSize {
                width: w,
                height: h,
            },
        });
    }

    let mut cells = vec![CellState::Occupied; w * h];
    for file_row in 0..h {
        let Some((n, line)) = lines.next() else {
            return Err(err(
                last_line,
                format!("header says height {h} but the file has only {file_row} map rows"),
            ));
        };
        last_line = n;
        let bytes = line.as_bytes();
        if bytes.len() != w {
            return Err(err(
                n,
                format!(
                    "map row {file_row} has {} characters but the header says width {w}",
                    bytes.len()
                ),
            ));
        }
        let grid_row = h - 1 - file_row;
        let dst = &mut cells[grid_row * w..(grid_row + 1) * w];
        for (col, (&b, d)) in bytes.iter().zip(dst.iter_mut()).enumerate() {
            *d = match b {
                b'.' | b'G' | b'S' => CellState::Free,
                b'@' | b'O' | b'T' | b'W' => CellState::Occupied,
                other => {
                    return Err(err(
                        n,
                        format!(
                            "unknown map character {:?} at column {col} (passable: . G S, blocked: @ O T W)",
                            other as char
                        ),
                    ))
                }
            };
        }
    }
    // Only blank lines may follow.
    for (n, line) in lines {
        if !line.trim().is_empty() {
            return Err(err(
                n,
                format!("more map rows than the header's height {h}"),
            ));
        }
    }
    OccupancyGrid::from_cells(w, h, resolution_m, Pose2::IDENTITY, cells).map_err(|source| {
        MovingAiError::Grid {
            name: name.to_string(),
            source,
        }
    })
}

/// The `.map` text of a grid: free → `.`, occupied → `@`, unknown → `O`.
pub fn format_movingai(grid: &OccupancyGrid) -> String {
    let (w, h) = (grid.width(), grid.height());
    let mut s = String::with_capacity((w + 1) * h + 48);
    s.push_str(&format!("type octile\nheight {h}\nwidth {w}\nmap\n"));
    let cells = grid.cells();
    for file_row in 0..h {
        let grid_row = h - 1 - file_row;
        for c in &cells[grid_row * w..(grid_row + 1) * w] {
            s.push(match c {
                CellState::Free => '.',
                CellState::Occupied => '@',
                CellState::Unknown => 'O',
            });
        }
        s.push('\n');
    }
    s
}

/// Writes a grid as a Moving AI `.map` file, atomically.
pub fn write_movingai(path: &Path, grid: &OccupancyGrid) -> Result<(), MovingAiError> {
    let text = format_movingai(grid);
    write_atomic(path, |w| w.write_all(text.as_bytes())).map_err(|source| MovingAiError::Io {
        name: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{GridCell, Pixel};

    const SMALL: &str = "type octile\nheight 3\nwidth 4\nmap\n.@..\nGSTW\n...O\n";

    #[test]
    fn parses_rows_top_down() {
        let g = parse_movingai(SMALL, "small.map").unwrap();
        assert_eq!((g.width(), g.height()), (4, 3));
        assert_eq!(g.resolution_m(), 1.0);
        // File row 0 is the top of the image = grid row 2.
        let at = |c, r| g.get(g.pixel_to_cell(Pixel { col: c, row: r }).unwrap());
        assert_eq!(at(0, 0), Some(CellState::Free));
        assert_eq!(at(1, 0), Some(CellState::Occupied));
        assert_eq!(at(0, 1), Some(CellState::Free)); // G
        assert_eq!(at(1, 1), Some(CellState::Free)); // S
        assert_eq!(at(2, 1), Some(CellState::Occupied)); // T
        assert_eq!(at(3, 1), Some(CellState::Occupied)); // W
        assert_eq!(at(3, 2), Some(CellState::Occupied)); // O
        assert_eq!(
            g.get(GridCell { col: 1, row: 2 }),
            Some(CellState::Occupied)
        );
    }

    #[test]
    fn crlf_and_trailing_blank_lines_are_fine() {
        let text = SMALL.replace('\n', "\r\n") + "\r\n\r\n";
        let a = parse_movingai(&text, "crlf.map").unwrap();
        let b = parse_movingai(SMALL, "lf.map").unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn bad_files_give_one_line_errors_naming_the_file() {
        let cases = [
            (
                "type octile\nheight 3\nwidth 4\nmap\n.@..\nGSTW\n",
                "only 2 map rows",
            ),
            (
                "type octile\nheight 3\nwidth 4\nmap\n.@..\nGST\n...O\n",
                "3 characters",
            ),
            (
                "type octile\nheight 2\nwidth 4\nmap\n.@..\nGSTW\n...O\n",
                "more map rows",
            ),
            (
                "type octile\nheight x\nwidth 4\nmap\n",
                "positive whole number",
            ),
            (
                "type octile\nheight 1\nwidth 2\nmap\n.x\n",
                "unknown map character",
            ),
            (
                "type octile\nwidth 2\nmap\n..\n",
                "both `height` and `width`",
            ),
            ("type octile\nheight 1\nwidth 1\n", "before the `map` line"),
            ("hello\n", "unexpected header line"),
        ];
        for (text, want) in cases {
            let e = parse_movingai(text, "bad.map").unwrap_err().to_string();
            assert!(e.starts_with("bad.map: "), "{e}");
            assert!(e.contains(want), "{e:?} should mention {want:?}");
            assert!(!e.contains('\n'), "{e:?}");
        }
        let e = read_movingai(Path::new("/nonexistent/x.map")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/x.map"));
    }

    #[test]
    fn write_then_read_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.map");
        let g = parse_movingai(SMALL, "small.map").unwrap();
        write_movingai(&p, &g).unwrap();
        let back = read_movingai(&p).unwrap();
        assert_eq!(back, g);
        let half = read_movingai_with_resolution(&p, 0.5).unwrap();
        assert_eq!(half.resolution_m(), 0.5);
        assert_eq!(half.cells(), g.cells());
    }

    #[test]
    fn reads_the_shared_benchmark_maps() {
        let Some(dir) = sweeper_testkit::shared_data("movingai/maps") else {
            return;
        };
        for (file, w, h) in [
            ("lak303d.map", 194, 194),
            ("Berlin_0_256.map", 256, 256),
            ("brc202d.map", 530, 481),
        ] {
            let g = read_movingai(&dir.join(file)).unwrap();
            assert_eq!((g.width(), g.height()), (w, h), "{file}");
            let c = g.counts();
            assert!(c.free > 0 && c.occupied > 0 && c.unknown == 0, "{file}");
        }
    }
}
