//! A path: the poses a robot is to pass, in the map frame, and the one file
//! format every command writes and reads for it.
//!
//! # The path CSV
//! ```text
//! x,y,yaw
//! 1.025000,2.475000,0.785398
//! 1.075000,2.525000,0.785398
//! ```
//! A header line `x,y,yaw`, then one pose per line: x and y in metres and
//! yaw in radians (counter-clockwise from the x axis), all in the map frame
//! (REP 103). Written with six decimals by [`Path::write_csv`].
//!
//! Reading ([`Path::parse_csv`]) also takes hand-written waypoint files:
//! the header may be `x,y` or left out, yaw may be left out (it is then the
//! heading toward the next point; the last point keeps the one before),
//! blank lines and lines starting with `#` are skipped. Any other line is
//! an error naming its line number.

use crate::Pose2;
use std::io::{self, Write};

/// Poses in order, map frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Path {
    pub poses: Vec<Pose2>,
}

/// Why a path file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum PathError {
    #[error("{name}: {source}")]
    Io {
        name: String,
        #[source]
        source: io::Error,
    },
    #[error("{name}: line {line}: {message}")]
    Parse {
        name: String,
        line: usize,
        message: String,
    },
    #[error("{name}: no path points")]
    Empty { name: String },
}

/// The header every path CSV starts with.
pub const CSV_HEADER: &str = "x,y,yaw";

impl Path {
    pub fn new(poses: Vec<Pose2>) -> Self {
        Path { poses }
    }

    /// A path through `points`, each pose heading toward the next point
    /// (the last keeps the heading before it; a single point heads along x).
    pub fn from_points(points: &[(f64, f64)]) -> Self {
        let mut poses = Vec::with_capacity(points.len());
        let mut yaw = 0.0;
        for (i, &(x, y)) in points.iter().enumerate() {
            if let Some(&(nx, ny)) = points.get(i + 1) {
                if (nx, ny) != (x, y) {
                    yaw = (ny - y).atan2(nx - x);
                }
            }
            poses.push(Pose2::new(x, y, yaw));
        }
        Path { poses }
    }

    /// The (x, y) of every pose.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.poses.iter().map(|p| (p.x, p.y)).collect()
    }

    /// Length of the polyline through the poses, m.
    pub fn length_m(&self) -> f64 {
        self.poses.windows(2).map(|w| w[0].distance(&w[1])).sum()
    }

    /// Writes the path CSV (header, then one `x,y,yaw` line per pose).
    pub fn write_csv(&self, w: &mut dyn Write) -> io::Result<()> {
        writeln!(w, "{CSV_HEADER}")?;
        for p in &self.poses {
            writeln!(w, "{:.6},{:.6},{:.6}", p.x, p.y, p.yaw)?;
        }
        Ok(())
    }

    /// Writes the path CSV to `path` atomically (a temporary file renamed
    /// into place: never half-written).
    pub fn save_csv(&self, path: &std::path::Path) -> Result<(), PathError> {
        crate::atomic::write_atomic(path, |w| self.write_csv(w)).map_err(|source| PathError::Io {
            name: path.display().to_string(),
            source,
        })
    }

    /// Reads a path CSV from `path`.
    pub fn load_csv(path: &std::path::Path) -> Result<Path, PathError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| PathError::Io {
            name: name.clone(),
            source,
        })?;
        Self::parse_csv(&text, &name)
    }

    /// Parses path CSV text (see the module docs); `name` labels errors.
    pub fn parse_csv(text: &str, name: &str) -> Result<Path, PathError> {
        let err = |line: usize, message: String| PathError::Parse {
            name: name.to_string(),
            line,
            message,
        };
        let mut rows: Vec<(f64, f64, Option<f64>)> = Vec::new();
        let mut seen_content = false;
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let first = !seen_content;
            seen_content = true;
            if first && (fields == ["x", "y", "yaw"] || fields == ["x", "y"]) {
                continue;
            }
            let nums: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
            match nums {
                Some(v) if v.len() == 2 || v.len() == 3 => {
                    if !v.iter().all(|x| x.is_finite()) {
                        return Err(err(n, "coordinates must be finite".into()));
                    }
                    rows.push((v[0], v[1], v.get(2).copied()));
                }
                _ if first => {
                    return Err(err(
                        n,
                        format!(
                            "expected the header {CSV_HEADER:?} or x,y[,yaw] numbers, got {line:?}"
                        ),
                    ))
                }
                _ => {
                    return Err(err(
                        n,
                        format!("expected x,y or x,y,yaw numbers, got {line:?}"),
                    ))
                }
            }
        }
        if rows.is_empty() {
            return Err(PathError::Empty {
                name: name.to_string(),
            });
        }
        let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.1)).collect();
        let mut path = Path::from_points(&points);
        for (p, r) in path.poses.iter_mut().zip(&rows) {
            if let Some(yaw) = r.2 {
                p.yaw = yaw;
            }
        }
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_keeps_every_pose_to_a_micrometre() {
        let p = Path::new(vec![
            Pose2::new(1.025, -2.4751234, 0.8123457),
            Pose2::new(1e3, 0.0, -3.1),
        ]);
        let mut buf = Vec::new();
        p.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.starts_with("x,y,yaw\n"), "{text}");
        let q = Path::parse_csv(&text, "t.csv").unwrap();
        assert_eq!(q.poses.len(), 2);
        for (a, b) in p.poses.iter().zip(&q.poses) {
            assert!((a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6);
            assert!((a.yaw - b.yaw).abs() < 1e-6);
        }
    }

    #[test]
    fn waypoint_files_without_header_or_yaw_head_to_the_next_point() {
        let p = Path::parse_csv("# a route\n0,0\n\n1, 0\n1,2\n", "w.csv").unwrap();
        let yaws: Vec<f64> = p.poses.iter().map(|p| p.yaw).collect();
        assert_eq!(
            yaws,
            [
                0.0,
                std::f64::consts::FRAC_PI_2,
                std::f64::consts::FRAC_PI_2
            ]
        );
        assert_eq!(p.points(), [(0.0, 0.0), (1.0, 0.0), (1.0, 2.0)]);
        assert!((p.length_m() - 3.0).abs() < 1e-12);
        // Header `x,y`, and a given yaw wins over the heading.
        let p = Path::parse_csv("x,y\n0,0\n1,1,2.5\n", "w.csv").unwrap();
        assert_eq!(p.poses[1].yaw, 2.5);
    }

    #[test]
    fn bad_files_name_the_line() {
        for (t, line, want) in [
            ("x,y,yaw\n1,2,3\n1,oops,3\n", 3, "expected x,y"),
            ("lat,lon\n1,2\n", 1, "header"),
            ("1,2\n1,2,3,4\n", 2, "expected x,y"),
            ("x,y,yaw\n1,NaN,0\n", 2, "finite"),
            ("1 2\n", 1, "header"),
        ] {
            match Path::parse_csv(t, "bad.csv") {
                Err(PathError::Parse {
                    line: l, message, ..
                }) => {
                    assert_eq!(l, line, "{t:?}: {message}");
                    assert!(message.contains(want), "{t:?}: {message}");
                }
                other => panic!("{t:?}: {other:?}"),
            }
        }
        assert!(matches!(
            Path::parse_csv("x,y,yaw\n# nothing\n", "e.csv"),
            Err(PathError::Empty { .. })
        ));
        let e = Path::parse_csv("x,y,yaw\n1,2,x\n", "bad.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "bad.csv: line 2: expected x,y or x,y,yaw numbers, got \"1,2,x\""
        );
    }
}
