//! A tf buffer for planar transforms: the frame tree from `/tf` and
//! `/tf_static`, each edge a time series interpolated at the stamp asked
//! (as tf2's BufferCore does, with its 10 s default cache), static edges
//! valid at every time.

use std::collections::{HashMap, VecDeque};

use sweeper_map::Pose2;
use sweeper_slam::trajectory::interpolate;

/// tf2's default cache length.
pub const DEFAULT_CACHE_S: f64 = 10.0;

/// Why a lookup has no answer (yet).
#[derive(Debug, Clone, PartialEq)]
pub enum TfError {
    /// No path between the frames in the tree received so far.
    Unconnected { target: String, source: String },
    /// An edge on the path has no sample at or after the stamp yet: wait.
    NotYet { edge: String, latest_s: f64 },
    /// The stamp is older than the cache holds.
    TooOld { edge: String, oldest_s: f64 },
}

impl std::fmt::Display for TfError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TfError::Unconnected { target, source } => {
                write!(
                    f,
                    "no transform between {target} and {source} has been received"
                )
            }
            TfError::NotYet { edge, latest_s } => {
                write!(f, "{edge}: latest transform at {latest_s:.3} s")
            }
            TfError::TooOld { edge, oldest_s } => {
                write!(f, "{edge}: oldest transform kept is at {oldest_s:.3} s")
            }
        }
    }
}

struct Edge {
    parent: String,
    is_static: bool,
    /// (stamp, child's pose in parent), in time order.
    samples: VecDeque<(f64, Pose2)>,
}

/// The frame tree.
pub struct TfBuffer {
    edges: HashMap<String, Edge>,
    cache_s: f64,
    /// A stamp still to be looked up (the oldest scan waiting): samples
    /// needed to interpolate at it are kept beyond the cache length.
    hold_s: Option<f64>,
}

impl Default for TfBuffer {
    fn default() -> Self {
        TfBuffer::new(DEFAULT_CACHE_S)
    }
}

fn strip(frame: &str) -> &str {
    frame.trim_start_matches('/')
}

impl TfBuffer {
    pub fn new(cache_s: f64) -> TfBuffer {
        TfBuffer {
            edges: HashMap::new(),
            cache_s,
            hold_s: None,
        }
    }

    /// Keeps what a lookup at `t_s` needs however old it gets (None: the
    /// cache length alone decides), as a queue of sensor data waiting for
    /// its transforms needs.
    pub fn hold(&mut self, t_s: Option<f64>) {
        self.hold_s = t_s;
    }

    /// Adds `child`'s pose in `parent` at `t_s`. A child re-parented
    /// starts a new series; samples older than the newest are dropped (tf
    /// warns about them too).
    pub fn insert(&mut self, parent: &str, child: &str, t_s: f64, pose: Pose2, is_static: bool) {
        let (parent, child) = (strip(parent), strip(child));
        let e = self.edges.entry(child.to_string()).or_insert_with(|| Edge {
            parent: parent.to_string(),
            is_static,
            samples: VecDeque::new(),
        });
        if e.parent != parent || e.is_static != is_static {
            e.parent = parent.to_string();
            e.is_static = is_static;
            e.samples.clear();
        }
        if is_static {
            e.samples.clear();
            e.samples.push_back((t_s, pose));
            return;
        }
        if let Some(&(last, _)) = e.samples.back() {
            if t_s < last {
                return;
            }
            if t_s == last {
                e.samples.pop_back();
            }
        }
        e.samples.push_back((t_s, pose));
        // Drop a sample once the one after it is old enough to go: the
        // newest sample at or before the cut stays for interpolation.
        let cut = self
            .hold_s
            .map_or(t_s - self.cache_s, |h| h.min(t_s - self.cache_s));
        while e.samples.len() > 1 && e.samples[1].0 <= cut {
            e.samples.pop_front();
        }
    }

    /// `frame`, its parent, and so on up to the root.
    fn chain<'a>(&'a self, frame: &'a str) -> Vec<&'a str> {
        let mut out = vec![frame];
        let mut f = frame;
        while let Some(e) = self.edges.get(f) {
            f = &e.parent;
            if out.contains(&f) {
                break;
            }
            out.push(f);
        }
        out
    }

    fn edge_at(&self, child: &str, t_s: f64) -> Result<Pose2, TfError> {
        let e = &self.edges[child];
        let name = || format!("{} -> {child}", e.parent);
        if e.is_static {
            return Ok(e.samples[0].1);
        }
        let (Some(&(t0, _)), Some(&(t1, p1))) = (e.samples.front(), e.samples.back()) else {
            return Err(TfError::Unconnected {
                target: e.parent.clone(),
                source: child.to_string(),
            });
        };
        if t_s > t1 {
            return Err(TfError::NotYet {
                edge: name(),
                latest_s: t1,
            });
        }
        if t_s == t1 {
            return Ok(p1);
        }
        if t_s < t0 {
            return Err(TfError::TooOld {
                edge: name(),
                oldest_s: t0,
            });
        }
        let k = e.samples.partition_point(|&(t, _)| t <= t_s);
        let (ta, pa) = e.samples[k - 1];
        if ta == t_s {
            return Ok(pa);
        }
        let (tb, pb) = e.samples[k];
        Ok(interpolate(&pa, &pb, (t_s - ta) / (tb - ta)))
    }

    /// The pose of `chain[0]` in `chain[n]`, composed from the top down.
    fn up(&self, chain: &[&str], n: usize, t_s: f64) -> Result<Pose2, TfError> {
        let mut p = Pose2::IDENTITY;
        for child in chain[..n].iter().rev() {
            p = p.compose(&self.edge_at(child, t_s)?);
        }
        Ok(p)
    }

    /// The chains of `source` and `target` up to the root, and how many
    /// edges of each lead to their nearest common frame.
    #[allow(clippy::type_complexity)]
    fn paths<'a>(
        &'a self,
        target: &'a str,
        source: &'a str,
    ) -> Result<(Vec<&'a str>, usize, Vec<&'a str>, usize), TfError> {
        let (target, source) = (strip(target), strip(source));
        let cs = self.chain(source);
        let ct = self.chain(target);
        let Some((i, j)) = cs
            .iter()
            .enumerate()
            .find_map(|(i, f)| ct.iter().position(|g| g == f).map(|j| (i, j)))
        else {
            return Err(TfError::Unconnected {
                target: target.to_string(),
                source: source.to_string(),
            });
        };
        Ok((cs, i, ct, j))
    }

    /// The pose of `source` in `target` at `t_s` (so a point in `source`
    /// maps into `target` through it).
    pub fn lookup(&self, target: &str, source: &str, t_s: f64) -> Result<Pose2, TfError> {
        let (cs, i, ct, j) = self.paths(target, source)?;
        let source_in_common = self.up(&cs, i, t_s)?;
        let target_in_common = self.up(&ct, j, t_s)?;
        Ok(target_in_common.inverse().compose(&source_in_common))
    }

    /// The pose of `source` in `target` at the latest time every edge
    /// between them has a sample for (tf2's lookup at time 0), with that
    /// time (0 when only static edges join them).
    pub fn lookup_latest(&self, target: &str, source: &str) -> Result<(f64, Pose2), TfError> {
        let (cs, i, ct, j) = self.paths(target, source)?;
        let t = cs[..i]
            .iter()
            .chain(&ct[..j])
            .filter_map(|c| self.edges.get(*c))
            .filter(|e| !e.is_static)
            .filter_map(|e| e.samples.back().map(|&(t, _)| t))
            .fold(f64::INFINITY, f64::min);
        let t = if t.is_finite() { t } else { 0.0 };
        Ok((t, self.lookup(target, source, t)?))
    }

    /// Adds every transform of a `/tf` (or, `is_static`, `/tf_static`)
    /// message.
    pub fn insert_message(&mut self, m: &crate::msgs::tf2_msgs::TFMessage, is_static: bool) {
        for t in &m.transforms {
            self.insert(
                &t.header.frame_id,
                &t.child_frame_id,
                crate::convert::stamp_s(&t.header.stamp),
                crate::convert::transform_of(&t.transform),
                is_static,
            );
        }
    }

    /// Whether `frame` has been seen (as a child or a parent).
    pub fn knows(&self, frame: &str) -> bool {
        let f = strip(frame);
        self.edges.contains_key(f) || self.edges.values().any(|e| e.parent == f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Pose2, b: Pose2) -> bool {
        (a.x - b.x).abs() < 1e-12 && (a.y - b.y).abs() < 1e-12 && (a.yaw - b.yaw).abs() < 1e-12
    }

    #[test]
    fn chains_compose_and_interpolate() {
        let mut tf = TfBuffer::default();
        tf.insert("odom", "base_link", 1.0, Pose2::new(0.0, 0.0, 0.0), false);
        tf.insert("odom", "base_link", 2.0, Pose2::new(2.0, 0.0, 1.0), false);
        tf.insert("/base_link", "laser", 0.0, Pose2::new(0.1, 0.0, 0.0), true);
        tf.insert("map", "odom", 1.5, Pose2::new(0.0, 1.0, 0.0), false);
        assert!(close(
            tf.lookup("odom", "base_link", 1.5).unwrap(),
            Pose2::new(1.0, 0.0, 0.5)
        ));
        let l = tf.lookup("odom", "laser", 2.0).unwrap();
        assert!(close(
            l,
            Pose2::new(2.0, 0.0, 1.0).compose(&Pose2::new(0.1, 0.0, 0.0))
        ));
        // Going down the tree: the inverse.
        let inv = tf.lookup("laser", "odom", 2.0).unwrap();
        assert!(close(inv, l.inverse()));
        // Siblings through the common parent, and the map above odom.
        let m = tf.lookup("map", "base_link", 1.5).unwrap();
        assert!(close(m, Pose2::new(1.0, 1.0, 0.5)));
    }

    #[test]
    fn future_stamps_wait_and_unknown_frames_say_so() {
        let mut tf = TfBuffer::default();
        tf.insert("odom", "base_link", 1.0, Pose2::IDENTITY, false);
        assert!(matches!(
            tf.lookup("odom", "base_link", 1.1),
            Err(TfError::NotYet { latest_s, .. }) if latest_s == 1.0
        ));
        assert!(matches!(
            tf.lookup("odom", "laser", 1.0),
            Err(TfError::Unconnected { .. })
        ));
        tf.hold(Some(1.0));
        tf.insert("odom", "base_link", 20.0, Pose2::IDENTITY, false);
        assert!(
            tf.lookup("odom", "base_link", 1.0).is_ok(),
            "held for a waiting lookup"
        );
        tf.hold(None);
        tf.insert("odom", "base_link", 40.0, Pose2::IDENTITY, false);
        assert!(matches!(
            tf.lookup("odom", "base_link", 1.0),
            Err(TfError::TooOld { .. })
        ));
        assert!(tf.knows("odom") && tf.knows("base_link") && !tf.knows("laser"));
    }

    #[test]
    fn latest_lookups_use_the_newest_time_all_edges_share() {
        let mut tf = TfBuffer::default();
        assert!(matches!(
            tf.lookup_latest("map", "base_link"),
            Err(TfError::Unconnected { .. })
        ));
        tf.insert("map", "odom", 5.0, Pose2::new(1.0, 0.0, 0.0), false);
        tf.insert("odom", "base_link", 4.0, Pose2::new(0.0, 0.0, 0.0), false);
        tf.insert("odom", "base_link", 6.0, Pose2::new(2.0, 0.0, 0.0), false);
        let (t, p) = tf.lookup_latest("map", "base_link").unwrap();
        assert_eq!(t, 5.0);
        assert!(close(p, Pose2::new(2.0, 0.0, 0.0)));
        tf.insert("base_link", "laser", 0.0, Pose2::new(0.1, 0.0, 0.0), true);
        let (t, p) = tf.lookup_latest("base_link", "laser").unwrap();
        assert_eq!(t, 0.0);
        assert!(close(p, Pose2::new(0.1, 0.0, 0.0)));
    }
}
