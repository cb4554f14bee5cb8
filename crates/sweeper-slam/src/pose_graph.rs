//! A 2D pose graph and its least-squares optimiser.
//!
//! Nodes are robot poses, edges relative-pose measurements between two nodes
//! with a diagonal information matrix. [`PoseGraph::optimize`] runs
//! Gauss–Newton on the sum of squared, information-weighted residuals (Lu &
//! Milios 1997; the "graph mapping" of Kümmerle et al. 2009), with a robust
//! [`Kernel`] on edges marked robust (iteratively reweighted) so that a false
//! loop closure pulls little: Huber's, convex, which pulls a far-off true
//! closure all the way in, or dynamic covariance scaling (Agarwal et al.
//! 2013), which switches a closure the rest of the graph disagrees with off. The normal equations are block sparse (3×3 blocks, one
//! block row per node); they are solved exactly by block Gaussian elimination
//! in minimum-degree order, which keeps the fill small on the chain-plus-loops
//! graphs SLAM produces. Node 0 is held fixed (the gauge).

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use sweeper_map::{normalize_angle, Pose2};

type Mat3 = [[f64; 3]; 3];
type Vec3 = [f64; 3];
/// An eliminated node: its index, D⁻¹, right-hand side and off-diagonal row.
type Eliminated = (usize, Mat3, Vec3, Vec<(usize, Mat3)>);

/// A relative-pose measurement: node `to` seen from node `from`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    /// `pose[from]⁻¹ ⊕ pose[to]` as measured.
    pub measurement: Pose2,
    /// Diagonal of the information matrix (1/σ²) for x, y (in the frame of
    /// the measurement) and yaw.
    pub info: Vec3,
    /// Whether the Huber kernel applies (loop closures).
    pub robust: bool,
}

/// How edges marked robust are weighted by their χ² = eᵀΩe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel {
    /// Huber's kernel of scale `c` (in standard deviations): quadratic up
    /// to χ = c, linear beyond. Convex, so a closure that starts far from
    /// the estimate still pulls it all the way in, while any one edge's
    /// pull is bounded.
    Huber(f64),
    /// Dynamic covariance scaling with parameter Φ (Agarwal et al., ICRA
    /// 2013, "Robust map optimization using dynamic covariance scaling"):
    /// the edge's information is scaled by s² with s = min(1, 2Φ/(Φ+χ²)),
    /// the closed-form optimum of a switchable constraint's switch
    /// (Sünderhauf & Protzel 2012). An edge within √Φ standard deviations
    /// keeps its full weight; one far off is switched off. Not convex: run
    /// it from an estimate the true closures already agree with.
    Dcs(f64),
}

impl Kernel {
    /// IRLS weight and robustified cost of a χ² value.
    fn weigh(self, chi2: f64) -> (f64, f64) {
        match self {
            Kernel::Huber(c) => {
                let chi = chi2.sqrt();
                if chi <= c {
                    (1.0, chi2)
                } else {
                    (c / chi, 2.0 * c * chi - c * c)
                }
            }
            Kernel::Dcs(phi) => {
                let s = (2.0 * phi / (phi + chi2)).min(1.0);
                (s * s, s * s * chi2 + phi * (1.0 - s) * (1.0 - s))
            }
        }
    }

    /// The scale s (√ of the weight) an edge of this χ² gets: 1 for a full
    /// edge, near 0 for one switched off.
    pub fn scale(self, chi2: f64) -> f64 {
        self.weigh(chi2).0.sqrt()
    }
}

/// Poses and the measurements between them.
#[derive(Debug, Clone, Default)]
pub struct PoseGraph {
    pub poses: Vec<Pose2>,
    pub edges: Vec<Edge>,
}

/// What one optimisation did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OptimizeReport {
    pub iterations: u32,
    /// Total (robustified) cost before and after.
    pub initial_cost: f64,
    pub final_cost: f64,
}

/// Residual of `e` at poses `a` (from) and `b` (to), in the measurement frame.
fn residual(a: &Pose2, b: &Pose2, z: &Pose2) -> Vec3 {
    let (sa, ca) = a.yaw.sin_cos();
    let (sz, cz) = z.yaw.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    // Predicted relative translation in a's frame.
    let (px, py) = (ca * dx + sa * dy, -sa * dx + ca * dy);
    let (rx, ry) = (px - z.x, py - z.y);
    [
        cz * rx + sz * ry,
        -sz * rx + cz * ry,
        normalize_angle(b.yaw - a.yaw - z.yaw),
    ]
}

/// Jacobians of [`residual`] with respect to `a` and `b` (x, y, yaw).
fn jacobians(a: &Pose2, b: &Pose2, z: &Pose2) -> (Mat3, Mat3) {
    let (sa, ca) = a.yaw.sin_cos();
    let (sz, cz) = z.yaw.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    // Rzᵀ·Raᵀ: rotation by −(a.yaw + z.yaw).
    let (s, c) = (a.yaw + z.yaw).sin_cos();
    let r = [[c, s], [-s, c]];
    // d(Raᵀ)/dθ · (dx, dy) = (−sa dx + ca dy, −ca dx − sa dy), then Rzᵀ.
    let (gx, gy) = (-sa * dx + ca * dy, -ca * dx - sa * dy);
    let (tx, ty) = (cz * gx + sz * gy, -sz * gx + cz * gy);
    let ja = [
        [-r[0][0], -r[0][1], tx],
        [-r[1][0], -r[1][1], ty],
        [0.0, 0.0, -1.0],
    ];
    let jb = [
        [r[0][0], r[0][1], 0.0],
        [r[1][0], r[1][1], 0.0],
        [0.0, 0.0, 1.0],
    ];
    (ja, jb)
}

/// `aᵀ · diag(w) · b`.
fn at_w_b(a: &Mat3, w: &Vec3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[k][i] * w[k] * b[k][j]).sum();
        }
    }
    m
}

fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn mul_v(a: &Mat3, v: &Vec3) -> Vec3 {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

fn transpose(a: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[j][i];
        }
    }
    m
}

fn add_to(a: &mut Mat3, b: &Mat3, sign: f64) {
    for i in 0..3 {
        for j in 0..3 {
            a[i][j] += sign * b[i][j];
        }
    }
}

/// Inverse of a 3×3 matrix; `None` if (numerically) singular.
fn inverse3(m: &Mat3) -> Option<Mat3> {
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    if !det.is_finite() || det.abs() <= 1e-14 * scale.powi(3) {
        return None;
    }
    let inv = 1.0 / det;
    Some([
        [
            c00 * inv,
            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv,
            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv,
        ],
        [
            c01 * inv,
            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv,
            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv,
        ],
        [
            c02 * inv,
            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv,
            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv,
        ],
    ])
}

/// Solves the block-sparse symmetric positive definite system `H x = b`
/// (`diag[i]` the diagonal blocks, `off[i][j]` = H_ij for i ≠ j, both
/// triangles present) by block elimination in minimum-degree order.
/// `None` if a pivot block is singular.
fn solve_block_sparse(
    mut diag: Vec<Mat3>,
    mut off: Vec<HashMap<usize, Mat3>>,
    mut b: Vec<Vec3>,
) -> Option<Vec<Vec3>> {
    let n = diag.len();
    let mut heap: BinaryHeap<Reverse<(usize, usize)>> =
        (0..n).map(|i| Reverse((off[i].len(), i))).collect();
    let mut done = vec![false; n];
    // (node, D⁻¹, its right-hand side, its remaining off-diagonal row).
    let mut records: Vec<Eliminated> = Vec::with_capacity(n);
    while let Some(Reverse((deg, k))) = heap.pop() {
        if done[k] || deg != off[k].len() {
            continue;
        }
        done[k] = true;
        // In index order: a hash map's order differs from run to run, and
        // the sums below must not (same input, same bits: runs are
        // reproducible for a seed).
        let mut row: Vec<(usize, Mat3)> = off[k].drain().collect();
        row.sort_unstable_by_key(|(a, _)| *a);
        for (a, _) in &row {
            off[*a].remove(&k);
        }
        let dinv = inverse3(&diag[k])?;
        let bk = b[k];
        // For each neighbour a: H_ak·D⁻¹ (H_ak = H_kaᵀ).
        let l: Vec<Mat3> = row
            .iter()
            .map(|(_, hka)| mul(&transpose(hka), &dinv))
            .collect();
        for (ia, (a, _)) in row.iter().enumerate() {
            let la = &l[ia];
            let db = mul_v(la, &bk);
            for t in 0..3 {
                b[*a][t] -= db[t];
            }
            for (c, hkc) in &row {
                let upd = mul(la, hkc);
                if a == c {
                    add_to(&mut diag[*a], &upd, -1.0);
                } else {
                    add_to(off[*a].entry(*c).or_insert([[0.0; 3]; 3]), &upd, -1.0);
                }
            }
        }
        for (a, _) in &row {
            heap.push(Reverse((off[*a].len(), *a)));
        }
        records.push((k, dinv, bk, row));
    }
    let mut x = vec![[0.0; 3]; n];
    for (k, dinv, bk, row) in records.iter().rev() {
        let mut r = *bk;
        for (a, hka) in row {
            let v = mul_v(hka, &x[*a]);
            for t in 0..3 {
                r[t] -= v[t];
            }
        }
        x[*k] = mul_v(dinv, &r);
    }
    Some(x)
}

impl PoseGraph {
    pub fn new() -> PoseGraph {
        PoseGraph::default()
    }

    /// Adds a node; returns its index.
    pub fn add_node(&mut self, pose: Pose2) -> usize {
        self.poses.push(pose);
        self.poses.len() - 1
    }

    pub fn add_edge(&mut self, e: Edge) {
        self.edges.push(e);
    }

    /// Residual of an edge at the current poses.
    pub fn residual(&self, e: &Edge) -> [f64; 3] {
        residual(&self.poses[e.from], &self.poses[e.to], &e.measurement)
    }

    /// `eᵀ Ω e` of an edge at the current poses.
    pub fn chi2(&self, e: &Edge) -> f64 {
        let r = self.residual(e);
        (0..3).map(|k| r[k] * r[k] * e.info[k]).sum()
    }

    /// Total cost with robust edges under `kernel`.
    pub fn cost(&self, kernel: Kernel) -> f64 {
        self.edges
            .iter()
            .map(|e| {
                let x = self.chi2(e);
                if e.robust {
                    kernel.weigh(x).1
                } else {
                    x
                }
            })
            .sum()
    }

    /// Gauss–Newton (reweighted each iteration for the robust edges) for at
    /// most `iterations` steps, stopping when a step moves no pose by more
    /// than 0.1 mm / 0.01 mrad or the cost stops falling.
    pub fn optimize(&mut self, iterations: u32, kernel: Kernel) -> OptimizeReport {
        let n = self.poses.len();
        let mut rep = OptimizeReport {
            initial_cost: self.cost(kernel),
            ..Default::default()
        };
        rep.final_cost = rep.initial_cost;
        if n < 2 || self.edges.is_empty() {
            return rep;
        }
        for _ in 0..iterations {
            let mut diag = vec![[[0.0; 3]; 3]; n];
            let mut off: Vec<HashMap<usize, Mat3>> = vec![HashMap::new(); n];
            let mut b = vec![[0.0; 3]; n];
            for e in &self.edges {
                if e.from == e.to || e.from >= n || e.to >= n {
                    continue;
                }
                let (pa, pb) = (&self.poses[e.from], &self.poses[e.to]);
                let r = residual(pa, pb, &e.measurement);
                let (ja, jb) = jacobians(pa, pb, &e.measurement);
                let mut w = e.info;
                if e.robust {
                    let chi2: f64 = (0..3).map(|k| r[k] * r[k] * e.info[k]).sum();
                    let (rw, _) = kernel.weigh(chi2);
                    w = [w[0] * rw, w[1] * rw, w[2] * rw];
                }
                add_to(&mut diag[e.from], &at_w_b(&ja, &w, &ja), 1.0);
                add_to(&mut diag[e.to], &at_w_b(&jb, &w, &jb), 1.0);
                let hab = at_w_b(&ja, &w, &jb);
                add_to(off[e.from].entry(e.to).or_insert([[0.0; 3]; 3]), &hab, 1.0);
                add_to(
                    off[e.to].entry(e.from).or_insert([[0.0; 3]; 3]),
                    &transpose(&hab),
                    1.0,
                );
                let wr = [w[0] * r[0], w[1] * r[1], w[2] * r[2]];
                for t in 0..3 {
                    b[e.from][t] -= (0..3).map(|k| ja[k][t] * wr[k]).sum::<f64>();
                    b[e.to][t] -= (0..3).map(|k| jb[k][t] * wr[k]).sum::<f64>();
                }
            }
            // Gauge: hold node 0.
            for (t, row) in diag[0].iter_mut().enumerate() {
                row[t] += 1e9;
            }
            // A tiny damping keeps nodes that only rotation constrains solvable.
            for d in diag.iter_mut() {
                for (t, row) in d.iter_mut().enumerate() {
                    row[t] += 1e-9;
                }
            }
            let Some(dx) = solve_block_sparse(diag, off, b) else {
                break;
            };
            let old = self.poses.clone();
            let mut biggest = 0.0f64;
            for (p, d) in self.poses.iter_mut().zip(&dx) {
                p.x += d[0];
                p.y += d[1];
                p.yaw = normalize_angle(p.yaw + d[2]);
                biggest = biggest.max(d[0].abs()).max(d[1].abs()).max(d[2].abs());
            }
            rep.iterations += 1;
            let cost = self.cost(kernel);
            if cost > rep.final_cost * (1.0 + 1e-9) && rep.iterations > 1 {
                // Diverging step: keep the previous poses.
                self.poses = old;
                break;
            }
            rep.final_cost = cost;
            if biggest < 1e-4 {
                break;
            }
        }
        rep
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge(from: usize, to: usize, z: Pose2, robust: bool) -> Edge {
        Edge {
            from,
            to,
            measurement: z,
            info: [100.0, 100.0, 400.0],
            robust,
        }
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let a = Pose2::new(0.3, -1.2, 0.7);
        let b = Pose2::new(2.1, 0.4, -2.5);
        let z = Pose2::new(1.0, 0.5, 3.0);
        let (ja, jb) = jacobians(&a, &b, &z);
        let h = 1e-6;
        for k in 0..3 {
            for (which, j) in [(0, &ja), (1, &jb)] {
                let mut p = [a, b];
                let bump = |q: &mut Pose2, s: f64| match k {
                    0 => q.x += s,
                    1 => q.y += s,
                    _ => q.yaw += s,
                };
                bump(&mut p[which], h);
                let rp = residual(&p[0], &p[1], &z);
                bump(&mut p[which], -2.0 * h);
                let rm = residual(&p[0], &p[1], &z);
                for r in 0..3 {
                    let fd = normalize_angle(rp[r] - rm[r]) / (2.0 * h);
                    assert!(
                        (fd - j[r][k]).abs() < 1e-5,
                        "d r{r}/d p{which}.{k}: {fd} vs {}",
                        j[r][k]
                    );
                }
            }
        }
    }

    /// A square loop driven with a rotational bias: the loop closure pulls
    /// the drifted poses back although it starts far off, and a wrong
    /// closure under the robust kernel disturbs the result little.
    #[test]
    fn closes_a_drifted_square_and_shrugs_off_a_false_closure() {
        let step = Pose2::new(1.0, 0.0, 0.0);
        let turn = Pose2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2);
        let mut truth = vec![Pose2::IDENTITY];
        for i in 0..16 {
            let m = if i % 4 == 3 { turn } else { step };
            let last = *truth.last().unwrap();
            truth.push(last.compose(&m));
        }
        let mut g = PoseGraph::new();
        g.add_node(truth[0]);
        for i in 0..16 {
            let z = truth[i].between(&truth[i + 1]);
            // Biased odometry: 2° too little on every step.
            let zb = Pose2::new(z.x, z.y, z.yaw - 0.035);
            let last = *g.poses.last().unwrap();
            g.add_node(last.compose(&zb));
            g.add_edge(edge(i, i + 1, zb, false));
        }
        let drift = g.poses[16].distance(&truth[16]);
        assert!(drift > 0.5, "{drift}");
        // True closure: node 16 coincides with node 0.
        g.add_edge(edge(0, 16, truth[0].between(&truth[16]), true));
        let mut clean = g.clone();
        clean.optimize(50, Kernel::Huber(1.0));
        // False closure claiming node 8 is 3 m off where it is.
        g.add_edge(edge(
            2,
            8,
            truth[2]
                .between(&truth[8])
                .compose(&Pose2::new(3.0, 0.0, 1.0)),
            true,
        ));
        let r = g.optimize(50, Kernel::Huber(1.0));
        assert!(r.final_cost < r.initial_cost);
        let err = g.poses[16].distance(&truth[16]);
        assert!(err < 0.1, "end error {err} (drift was {drift})");
        let moved = |a: &PoseGraph| {
            a.poses
                .iter()
                .zip(&clean.poses)
                .map(|(p, q)| p.distance(q))
                .fold(0.0, f64::max)
        };
        // Bounded pull, and the false closure stands out by its χ².
        assert!(moved(&g) < 1.0, "{}", moved(&g));
        let false_chi2 = g.chi2(g.edges.last().unwrap());
        let true_chi2 = g.chi2(&g.edges[16]);
        assert!(
            false_chi2 > 100.0 * true_chi2.max(1e-3),
            "{false_chi2} {true_chi2}"
        );
        // Dynamic covariance scaling from the Huber optimum switches the
        // false closure off and keeps the true one: the result is the clean
        // graph's, without removing anything.
        let mut dcs = g.clone();
        dcs.optimize(50, Kernel::Dcs(1.0));
        let off = Kernel::Dcs(1.0).scale(dcs.chi2(dcs.edges.last().unwrap()));
        let on = Kernel::Dcs(1.0).scale(dcs.chi2(&dcs.edges[16]));
        assert!(off < 0.05 && on > 0.99, "false s = {off}, true s = {on}");
        assert!(moved(&dcs) < 0.02, "{}", moved(&dcs));
        g.edges.pop();
        g.optimize(50, Kernel::Huber(1.0));
        assert!(moved(&g) < 1e-3, "{}", moved(&g));
    }

    #[test]
    fn dcs_keeps_edges_within_phi_and_switches_far_ones_off() {
        let k = Kernel::Dcs(1.0);
        assert_eq!(k.scale(0.5), 1.0);
        assert_eq!(k.scale(1.0), 1.0);
        assert!((k.scale(3.0) - 0.5).abs() < 1e-12);
        assert!(k.scale(400.0) < 0.005);
        // The cost is the switchable constraint's at its optimal switch,
        // s²χ² + Φ(1 − s)²: χ² up to Φ, and Φ beyond (a switched-off
        // closure costs its switch's prior, whatever its error).
        for (chi2, cost) in [(0.25, 0.25), (1.0, 1.0), (3.0, 1.0), (1e6, 1.0)] {
            let (_, c) = k.weigh(chi2);
            assert!((c - cost).abs() < 1e-9, "cost at χ² {chi2}: {c}");
        }
    }

    #[test]
    fn block_solver_matches_a_dense_solution() {
        // A 3-node chain plus a consistent closure: the exact solution.
        let mut g = PoseGraph::new();
        for p in [
            Pose2::IDENTITY,
            Pose2::new(1.0, 0.1, 0.1),
            Pose2::new(2.0, 0.3, 0.2),
        ] {
            g.add_node(p);
        }
        g.add_edge(edge(0, 1, Pose2::new(1.0, 0.0, 0.0), false));
        g.add_edge(edge(1, 2, Pose2::new(1.0, 0.0, 0.0), false));
        g.add_edge(edge(0, 2, Pose2::new(2.0, 0.0, 0.0), false));
        g.optimize(10, Kernel::Huber(1.0));
        assert!(
            g.poses[2].distance(&Pose2::new(2.0, 0.0, 0.0)) < 1e-6,
            "{:?}",
            g.poses[2]
        );
        assert!(g.poses[2].yaw.abs() < 1e-6);
    }
}
