//! The robot moves exactly as thesis eqs. 3.11–3.14 say: straight lines,
//! spins in place and arcs against their closed forms, to 1e-9 m.

use sweeper_map::{normalize_angle, Pose2};
use sweeper_map::{CellState, OccupancyGrid};
use sweeper_sim::kinematics::{turning_radius, twist_from_wheels};
use sweeper_sim::{Command, RobotParams, SensorConfig, SimConfig, Simulator, World};

/// An empty 40 m × 40 m hall and a robot with unlimited acceleration.
fn sim(start: Pose2) -> Simulator {
    let g = OccupancyGrid::new(
        800,
        800,
        0.05,
        Pose2::new(-20.0, -20.0, 0.0),
        CellState::Free,
    )
    .unwrap();
    let world = World::from_grid(&g, None).unwrap();
    let robot = RobotParams {
        accel_mps2: 1e12,
        decel_mps2: 1e12,
        yaw_accel_radps2: 1e12,
        yaw_decel_radps2: 1e12,
        ..RobotParams::KOBUKI
    };
    let cfg = SimConfig {
        robot,
        sensor: SensorConfig::None,
        ..SimConfig::default()
    };
    Simulator::new(world, cfg, start).unwrap()
}

/// Closed form of eqs. 3.11–3.14: the pose after `t` seconds at wheel speeds (vl, vr).
fn closed_form(p: Pose2, vl: f64, vr: f64, l: f64, t: f64) -> Pose2 {
    let (v, w) = twist_from_wheels(vl, vr, l);
    if vl == vr {
        return Pose2::new(p.x + v * t * p.yaw.cos(), p.y + v * t * p.yaw.sin(), p.yaw);
    }
    let r = turning_radius(vl, vr, l);
    // Instantaneous centre of curvature.
    let (icx, icy) = (p.x - r * p.yaw.sin(), p.y + r * p.yaw.cos());
    let th = p.yaw + w * t;
    Pose2::new(icx + r * th.sin(), icy - r * th.cos(), normalize_angle(th))
}

fn check(start: Pose2, vl: f64, vr: f64, seconds: f64) {
    let mut s = sim(start);
    let steps = (seconds * 30.0) as usize;
    for _ in 0..steps {
        s.step(
            Command::Wheels {
                left_mps: vl,
                right_mps: vr,
            },
            1.0 / 30.0,
        )
        .unwrap();
    }
    let got = s.true_pose();
    let want = closed_form(start, vl, vr, 0.230, steps as f64 / 30.0);
    assert!(
        (got.x - want.x).abs() < 1e-9 && (got.y - want.y).abs() < 1e-9,
        "wheels ({vl}, {vr}): got ({}, {}), want ({}, {})",
        got.x,
        got.y,
        want.x,
        want.y
    );
    assert!(normalize_angle(got.yaw - want.yaw).abs() < 1e-9);
}

#[test]
fn straight_lines_follow_the_closed_form() {
    check(Pose2::new(0.0, 0.0, 0.0), 0.5, 0.5, 10.0);
    check(Pose2::new(-3.0, 2.0, 2.3), 0.3, 0.3, 20.0);
    check(Pose2::new(1.0, 1.0, -1.0), -0.2, -0.2, 15.0);
}

#[test]
fn spins_in_place_follow_the_closed_form() {
    check(Pose2::new(1.0, -2.0, 0.4), -0.2, 0.2, 12.0);
    check(Pose2::new(0.0, 0.0, 0.0), 0.3, -0.3, 5.0);
}

#[test]
fn arcs_follow_the_closed_form() {
    check(Pose2::new(0.0, 0.0, 0.0), 0.2, 0.4, 20.0);
    check(Pose2::new(2.0, -1.0, 1.0), 0.5, 0.1, 30.0);
    check(Pose2::new(-1.0, 0.5, -2.0), -0.3, -0.1, 25.0);
    check(Pose2::new(-15.0, 0.0, 0.0), 0.35, 0.3501, 60.0); // nearly straight
}

#[test]
fn limits_are_respected() {
    // Kobuki limits: 0.7 m/s, 180°/s, 0.5 m/s² up.
    let g = OccupancyGrid::new(
        800,
        800,
        0.05,
        Pose2::new(-20.0, -20.0, 0.0),
        CellState::Free,
    )
    .unwrap();
    let world = World::from_grid(&g, None).unwrap();
    let cfg = SimConfig {
        sensor: SensorConfig::None,
        ..SimConfig::default()
    };
    let mut s = Simulator::new(world, cfg, Pose2::IDENTITY).unwrap();
    let o = s
        .step(
            Command::Velocity {
                v_mps: 5.0,
                w_radps: 0.0,
            },
            0.5,
        )
        .unwrap();
    assert!(
        (o.velocity.0 - 0.25).abs() < 1e-9,
        "0.5 s at 0.5 m/s² gives 0.25 m/s, got {}",
        o.velocity.0
    );
    for _ in 0..10 {
        s.step(
            Command::Velocity {
                v_mps: 5.0,
                w_radps: 0.0,
            },
            0.5,
        )
        .unwrap();
    }
    let o = s
        .step(
            Command::Velocity {
                v_mps: 5.0,
                w_radps: 0.0,
            },
            0.5,
        )
        .unwrap();
    assert!((o.velocity.0 - 0.7).abs() < 1e-12);
    for _ in 0..10 {
        s.step(
            Command::Velocity {
                v_mps: 0.0,
                w_radps: 100.0,
            },
            0.5,
        )
        .unwrap();
    }
    let o = s
        .step(
            Command::Velocity {
                v_mps: 0.0,
                w_radps: 100.0,
            },
            0.5,
        )
        .unwrap();
    assert!((o.velocity.1 - std::f64::consts::PI).abs() < 1e-12);
}
