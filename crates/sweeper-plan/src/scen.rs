//! Moving AI scenario files (`.scen`, Sturtevant 2012): `version 1`, then one
//! query per line, tab-separated: `bucket map width height start_x start_y
//! goal_x goal_y optimal_length`. Coordinates are (column, row) with row 0 at
//! the top of the map, i.e. image pixels. LF or CRLF line endings.
//!
//! The 2011 release's files (`version 1.0`) hold the same nine fields
//! separated by spaces, with optimal lengths printed to two decimals; they
//! are read too, and compared at that precision.

use std::path::Path;
use sweeper_map::{OccupancyGrid, Pixel};

/// One query of a scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub bucket: u32,
    /// The map path as written in the file (often `maps/<set>/<name>.map`).
    pub map: String,
    pub width: usize,
    pub height: usize,
    pub start: Pixel,
    pub goal: Pixel,
    pub optimal_length: f64,
    /// How far the true length may be from `optimal_length` given how it is
    /// printed: one unit of its last printed digit, never coarser than the
    /// 6th significant digit (the benchmark prints with C's `%g`, which drops
    /// trailing zeros), plus 1e-9 relative because the files' own sums carry
    /// rounding error (Berlin's 8-decimal lengths are off by up to ~2e-10
    /// relative). Any suboptimal path differs by far more.
    pub tolerance: f64,
    /// 1-based line number in the file.
    pub line: usize,
}

/// Why a scenario file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenError {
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
}

/// Reads a scenario file.
pub fn read_scen(path: &Path) -> Result<Vec<Scenario>, ScenError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| ScenError::Io {
        name: name.clone(),
        source,
    })?;
    parse_scen(&String::from_utf8_lossy(&bytes), &name)
}

/// Parses scenario text; `name` labels errors.
pub fn parse_scen(text: &str, name: &str) -> Result<Vec<Scenario>, ScenError> {
    let err = |line: usize, message: String| ScenError::Parse {
        name: name.to_string(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    // `version 1`: tab-separated, lengths to 6 significant digits or more;
    // `version 1.0` (2011): space-separated, lengths to two decimals.
    let v2011 = match lines.next() {
        Some((_, l)) if l.split_whitespace().collect::<Vec<_>>() == ["version", "1"] => false,
        Some((_, l)) if l.split_whitespace().collect::<Vec<_>>() == ["version", "1.0"] => true,
        Some((_, l)) if l.trim_start().starts_with("version") => {
            return Err(err(
                1,
                format!("unsupported {:?} (only version 1 and 1.0)", l.trim()),
            ))
        }
        _ => return Err(err(1, "first line must be `version 1`".into())),
    };
    let mut out = Vec::new();
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = if v2011 {
            line.split_whitespace().collect()
        } else {
            line.split('\t').collect()
        };
        if f.len() != 9 {
            let sep = if v2011 { "space" } else { "tab" };
            return Err(err(
                n,
                format!("expected 9 {sep}-separated fields, got {}", f.len()),
            ));
        }
        let int = |i: usize, what: &str| -> Result<usize, ScenError> {
            f[i].trim()
                .parse::<usize>()
                .map_err(|_| err(n, format!("{what} {:?} is not a whole number", f[i])))
        };
        let len_text = f[8].trim();
        let optimal_length: f64 = len_text
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                err(
                    n,
                    format!("optimal length {len_text:?} is not a number ≥ 0"),
                )
            })?;
        let s = Scenario {
            bucket: int(0, "bucket")? as u32,
            map: f[1].to_string(),
            width: int(2, "map width")?,
            height: int(3, "map height")?,
            start: Pixel {
                col: int(4, "start x")?,
                row: int(5, "start y")?,
            },
            goal: Pixel {
                col: int(6, "goal x")?,
                row: int(7, "goal y")?,
            },
            optimal_length,
            tolerance: printed_precision(len_text, optimal_length, !v2011) + 1e-9 * optimal_length,
            line: n,
        };
        if s.start.col >= s.width
            || s.start.row >= s.height
            || s.goal.col >= s.width
            || s.goal.row >= s.height
        {
            return Err(err(
                n,
                format!(
                    "start or goal lies outside the stated {}×{} map",
                    s.width, s.height
                ),
            ));
        }
        out.push(s);
    }
    Ok(out)
}

/// One unit of the last printed digit, with `significant`: at most one unit
/// of the 6th significant digit (C's `%g`, which drops trailing zeros).
fn printed_precision(text: &str, value: f64, significant: bool) -> f64 {
    let decimals = text.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let by_decimals = 10f64.powi(-decimals);
    let by_sig = if significant && value > 0.0 {
        10f64.powi(value.log10().floor() as i32 - 5)
    } else {
        by_decimals
    };
    by_decimals.min(by_sig)
}

impl Scenario {
    /// Checks that this query fits `grid` (same size); the error is one line.
    pub fn check_map(&self, grid: &OccupancyGrid) -> Result<(), String> {
        if (grid.width(), grid.height()) != (self.width, self.height) {
            return Err(format!(
                "line {}: scenario says the map is {}×{} but it is {}×{}",
                self.line,
                self.width,
                self.height,
                grid.width(),
                grid.height()
            ));
        }
        Ok(())
    }

    /// The map's file name (last path component).
    pub fn map_file_name(&self) -> &str {
        self.map.rsplit(['/', '\\']).next().unwrap_or(&self.map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lines_and_precision() {
        let t = "version 1\r\n0\tmaps/dao/a.map\t49\t49\t1\t11\t1\t12\t1\r\n\
                 0\tB.map\t256\t256\t248\t165\t249\t164\t2.00000000\r\n\
                 1\tr.map\t512\t512\t500\t366\t497\t371\t6.24264\r\n";
        let s = parse_scen(t, "x.scen").unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s[0].start, Pixel { col: 1, row: 11 });
        assert_eq!(s[0].map_file_name(), "a.map");
        assert!((s[0].tolerance - 1e-5).abs() < 1e-8);
        assert!((s[1].tolerance - 1e-8).abs() < 1e-8);
        assert!((s[2].tolerance - 1e-5).abs() < 1e-8);
        assert!((printed_precision("1234.56", 1234.56, true) - 1e-2).abs() < 1e-15);
    }

    #[test]
    fn reads_the_2011_format_at_two_decimals() {
        let t = "version 1.0\n0 maps/dao/a.map 49 49 1 11 1 12 1.00\n\
                 3 a.map 49 49 2 3 7 9 8.07\n";
        let s = parse_scen(t, "x.scen").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].bucket, 3);
        assert_eq!(s[1].start, Pixel { col: 2, row: 3 });
        assert_eq!(s[1].goal, Pixel { col: 7, row: 9 });
        assert_eq!(s[1].map_file_name(), "a.map");
        // 5 diagonal + 1 straight = 8.0711: within one unit of 8.07.
        assert!((s[1].tolerance - 1e-2).abs() < 1e-8);
        assert!((5.0 * 2f64.sqrt() + 1.0 - s[1].optimal_length).abs() <= s[1].tolerance);
        assert!((8.09f64 - s[1].optimal_length).abs() > s[1].tolerance);
        // Tabs are not what the 2011 files use, but whitespace is whitespace.
        assert_eq!(
            parse_scen("version 1.0\n0\ta.map 4 4 1 1 2 2 1.41\n", "t")
                .unwrap()
                .len(),
            1
        );
    }

    #[test]
    fn malformed_files_are_refused_with_the_line() {
        for (t, want) in [
            ("", "version 1"),
            ("version 2\n", "only version 1"),
            ("version 1.0\n0 a.map 4 4 1 1 2\n", "9 space-separated"),
            ("version 1\n0\ta.map\t4\t4\t1\t1\t2\n", "9 tab-separated"),
            ("version 1\n0\ta.map\t4\t4\t1\tx\t2\t2\t1\n", "start y"),
            ("version 1\n0\ta.map\t4\t4\t1\t1\t2\t9\t1\n", "outside"),
            (
                "version 1\n0\ta.map\t4\t4\t1\t1\t2\t2\tNaN\n",
                "optimal length",
            ),
        ] {
            let e = parse_scen(t, "bad.scen").unwrap_err().to_string();
            assert!(e.starts_with("bad.scen: line "), "{e}");
            assert!(e.contains(want), "{e:?} lacks {want:?}");
        }
    }
}
