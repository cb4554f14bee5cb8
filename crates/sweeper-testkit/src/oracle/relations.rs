//! Relation error (Kümmerle et al., "On measuring the accuracy of SLAM
//! algorithms", Autonomous Robots 2009), by a direct loop over relations.
//!
//! For a relation (t1, t2, δ_ref) and estimated poses x1, x2 at those times,
//! δ_est = x1⁻¹ ⊕ x2 and the error is ε = δ_ref⁻¹ ⊕ δ_est; the translation
//! error is |ε.xy| (metres), the rotation error |ε.yaw| wrapped to [0, π].
//! Poses are matched by timestamp within a tolerance (nearest stamp); a
//! relation with an end that has no pose is left out and counted.

/// A planar pose (x m, y m, yaw rad).
pub type Pose = (f64, f64, f64);

/// The errors of one trajectory on a relation set.
#[derive(Debug, Clone, PartialEq)]
pub struct RelationErrors {
    /// Per scored relation: (translation m, rotation rad), in input order.
    pub errors: Vec<(f64, f64)>,
    /// Relations with an end that has no pose within the tolerance.
    pub missing: usize,
}

impl RelationErrors {
    /// Mean translation error (metres).
    pub fn mean_trans_m(&self) -> f64 {
        mean(self.errors.iter().map(|e| e.0))
    }

    /// Mean rotation error (radians).
    pub fn mean_rot_rad(&self) -> f64 {
        mean(self.errors.iter().map(|e| e.1))
    }
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in xs {
        s += x;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * std::f64::consts::PI);
    if a > std::f64::consts::PI {
        a -= 2.0 * std::f64::consts::PI;
    } else if a < -std::f64::consts::PI {
        a += 2.0 * std::f64::consts::PI;
    }
    a
}

/// a⁻¹ ⊕ b: the pose of b in the frame of a.
fn between(a: Pose, b: Pose) -> Pose {
    let (s, c) = a.2.sin_cos();
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    (c * dx + s * dy, -s * dx + c * dy, wrap(b.2 - a.2))
}

/// The error of each relation `(t1, t2, (dx, dy, dyaw))` against the
/// trajectory `(t, pose)` (any order), poses matched within `tolerance_s`.
pub fn relation_errors(
    relations: &[(f64, f64, Pose)],
    trajectory: &[(f64, Pose)],
    tolerance_s: f64,
) -> RelationErrors {
    let at = |t: f64| -> Option<Pose> {
        let mut best: Option<(f64, Pose)> = None;
        for &(ts, p) in trajectory {
            let d = (ts - t).abs();
            if d <= tolerance_s && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, p));
            }
        }
        best.map(|(_, p)| p)
    };
    let mut out = RelationErrors {
        errors: Vec::new(),
        missing: 0,
    };
    for &(t1, t2, reference) in relations {
        let (Some(x1), Some(x2)) = (at(t1), at(t2)) else {
            out.missing += 1;
            continue;
        };
        let estimate = between(x1, x2);
        // δ_ref⁻¹ ⊕ δ_est is δ_est seen from δ_ref.
        let e = between(reference, estimate);
        out.errors.push((e.0.hypot(e.1), e.2.abs()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn a_trajectory_that_moves_as_the_relations_say_has_no_error() {
        // Drive 1 m along x, turn left 90°, drive 1 m along the new heading.
        let traj = [
            (0.0, (0.0, 0.0, 0.0)),
            (1.0, (1.0, 0.0, FRAC_PI_2)),
            (2.0, (1.0, 1.0, FRAC_PI_2)),
        ];
        let rels = [
            (0.0, 1.0, (1.0, 0.0, FRAC_PI_2)),
            (1.0, 2.0, (1.0, 0.0, 0.0)),
            (0.0, 2.0, (1.0, 1.0, FRAC_PI_2)),
        ];
        let r = relation_errors(&rels, &traj, 1e-3);
        assert_eq!(r.missing, 0);
        for (t, a) in &r.errors {
            assert!(*t < 1e-12 && *a < 1e-12, "{r:?}");
        }
    }

    #[test]
    fn errors_are_measured_in_the_frame_of_the_first_pose() {
        // The robot faces +y and reports moving 1 m to (1, 1): in its own
        // frame that is 1 m forward and 1 m to the right (dy = -1).
        let traj = [(0.0, (0.0, 0.0, FRAC_PI_2)), (1.0, (1.0, 1.0, FRAC_PI_2))];
        // The reference says it went 1 m forward only: 1 m of error.
        let r = relation_errors(&[(0.0, 1.0, (1.0, 0.0, 0.0))], &traj, 1e-3);
        assert!((r.errors[0].0 - 1.0).abs() < 1e-12, "{r:?}");
        assert!(r.errors[0].1 < 1e-12);
        // The reference's own turn rotates the error: ref = 90° left turn on
        // the spot, estimate = no turn → 90° rotation error, no translation.
        let still = [(0.0, (2.0, 3.0, 0.3)), (1.0, (2.0, 3.0, 0.3))];
        let r = relation_errors(&[(0.0, 1.0, (0.0, 0.0, FRAC_PI_2))], &still, 1e-3);
        assert!(r.errors[0].0 < 1e-12);
        assert!((r.errors[0].1 - FRAC_PI_2).abs() < 1e-12);
        assert!((r.mean_rot_rad() - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn rotation_error_wraps_across_pi() {
        let traj = [(0.0, (0.0, 0.0, 3.1)), (1.0, (0.0, 0.0, -3.1))];
        let r = relation_errors(&[(0.0, 1.0, (0.0, 0.0, 0.0))], &traj, 1e-3);
        assert!((r.errors[0].1 - (2.0 * std::f64::consts::PI - 6.2)).abs() < 1e-9);
    }

    #[test]
    fn relations_without_a_pose_within_the_tolerance_are_counted_missing() {
        let traj = [(0.0, (0.0, 0.0, 0.0)), (1.0005, (1.0, 0.0, 0.0))];
        let rels = [(0.0, 1.0, (1.0, 0.0, 0.0)), (0.0, 1.01, (1.0, 0.0, 0.0))];
        let r = relation_errors(&rels, &traj, 1e-3);
        assert_eq!(r.errors.len(), 1);
        assert_eq!(r.missing, 1);
        assert!((r.mean_trans_m()).abs() < 1e-12);
    }
}
