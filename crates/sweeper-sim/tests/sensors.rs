//! The simulated sensors against independent ray casts: exact with noise
//! off (within one cell), and with the configured statistics with noise on.

mod common;

use common::{exact_cast, obstacle_squares};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sweeper_map::Pose2;
use sweeper_sense::depth::DepthToScan;
use sweeper_sim::kinect::{Kinect, KinectConfig, KinectImage, KinectRender};
use sweeper_sim::lidar::LidarConfig;
use sweeper_sim::noise::{DepthNoise, LidarNoise};
use sweeper_sim::worlds::{conference_room, ConferenceRoomConfig};
use sweeper_sim::World;

fn room() -> World {
    conference_room(&ConferenceRoomConfig::default()).unwrap()
}

/// Random poses where the robot body fits.
fn poses(world: &World, n: usize, seed: u64) -> Vec<Pose2> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let g = world.grid();
    let mut out = Vec::new();
    while out.len() < n {
        let x = rng.random_range(0.0..g.width_m());
        let y = rng.random_range(0.0..g.height_m());
        if world.disc_is_free(x, y, 0.177) {
            out.push(Pose2::new(
                x,
                y,
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            ));
        }
    }
    out
}

#[test]
fn lidar_without_noise_matches_an_independent_cast() {
    let world = room();
    let cfg = LidarConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let cell = world.resolution_m();
    let mut hits = 0;
    let squares = obstacle_squares(&world, cfg.height_m);
    for p in poses(&world, 20, 7) {
        let scan = cfg.scan(&world, &p, &LidarNoise::OFF, &mut rng);
        for (i, &r) in scan.ranges.iter().enumerate() {
            let want = exact_cast(&squares, p.x, p.y, p.yaw + scan.angle(i), cfg.range_max_m);
            match want {
                Some(d) if d >= cfg.range_min_m + cell && d < cfg.range_max_m - cell => {
                    hits += 1;
                    assert!(
                        ((r as f64) - d).abs() <= cell,
                        "beam {i} at {p:?}: {r} vs {d}"
                    );
                }
                None => assert!(r.is_infinite(), "beam {i}: {r} but nothing in range"),
                _ => {}
            }
        }
    }
    assert!(hits > 5_000, "{hits} beams checked");
}

#[test]
fn kinect_without_noise_matches_an_independent_cast() {
    let world = room();
    let cfg = KinectConfig::default();
    let conv = DepthToScan::new(&cfg.camera, &cfg.scan).unwrap();
    let mut kinect = Kinect::new(cfg.clone(), 3).unwrap();
    let cell = world.resolution_m();
    let cam = cfg.camera;
    let mut checked = 0;
    let squares = obstacle_squares(&world, cfg.height_m);
    for (k, p) in poses(&world, 12, 9).into_iter().enumerate() {
        let scan = kinect.scan(&world, &p, &DepthNoise::OFF, k as u64);
        let sensor = p.compose(&cfg.offset);
        // Per beam: the nearest independent cast over the columns that feed it.
        let mut want = vec![f64::INFINITY; scan.ranges.len()];
        for u in 0..cam.width {
            let Some(b) = conv.column_beam(u) else {
                continue;
            };
            let a = sensor.yaw - ((u as f64 - cam.cx) / cam.fx).atan();
            if let Some(d) = exact_cast(&squares, sensor.x, sensor.y, a, 8.0) {
                want[b] = want[b].min(d);
            }
        }
        for (i, (&r, &w)) in scan.ranges.iter().zip(&want).enumerate() {
            // Skip beams whose truth sits within a cell of the range limits.
            let near_limit = (w - cfg.scan.range_min_m).abs() <= cell
                || (w - cfg.scan.range_max_m).abs() <= cell;
            if near_limit {
                continue;
            }
            if w > cfg.scan.range_min_m && w < cfg.scan.range_max_m {
                checked += 1;
                assert!(
                    ((r as f64) - w).abs() <= cell,
                    "pose {k} beam {i}: {r} vs {w}"
                );
            } else {
                assert!(r.is_infinite(), "pose {k} beam {i}: {r} but truth {w}");
            }
        }
    }
    assert!(checked > 2_000, "{checked} beams checked");
}

#[test]
fn kinect_rows_render_gives_the_full_image_scan_bit_for_bit() {
    let world = room();
    let noise = DepthNoise {
        axial_scale: 1.0,
        quantize_mm: true,
        dropout: 0.02,
        ..DepthNoise::OFF
    };
    let full_cfg = KinectConfig {
        render: KinectRender::Full,
        ..KinectConfig::default()
    };
    let rows_cfg = KinectConfig {
        render: KinectRender::ScanRows,
        ..KinectConfig::default()
    };
    let mut full = Kinect::new(full_cfg, 11).unwrap();
    let mut rows = Kinect::new(rows_cfg, 11).unwrap();
    // Continuous noise and the kobuki preset's noise with the disparity
    // steps (both drawn pixel by pixel from per-pixel streams).
    let kobuki = sweeper_sim::NoiseConfig::preset("kobuki").unwrap().depth;
    for noise in [noise, kobuki.with_disparity_steps()] {
        for (k, p) in poses(&world, 10, 5).into_iter().enumerate() {
            let a = full.scan(&world, &p, &noise, k as u64);
            let b = rows.scan(&world, &p, &noise, k as u64);
            assert_eq!(a, b);
        }
    }
    // The full image really holds more than the scan rows: the floor and
    // table tops appear in it.
    let valid = full.image().valid_count();
    assert!(valid > 100_000, "{valid} valid pixels in the full image");
}

#[test]
fn kinect_full_noisy_image_is_the_same_for_the_same_seed_only() {
    let world = room();
    let noise = sweeper_sim::NoiseConfig::preset("kobuki").unwrap().depth;
    let cfg = KinectConfig {
        render: KinectRender::Full,
        ..KinectConfig::default()
    };
    let mut a = Kinect::new(cfg.clone(), 3).unwrap();
    let mut b = Kinect::new(cfg.clone(), 3).unwrap();
    let mut c = Kinect::new(cfg, 4).unwrap();
    for (k, p) in poses(&world, 5, 9).into_iter().enumerate() {
        a.render(&world, &p, &noise, k as u64);
        b.render(&world, &p, &noise, k as u64);
        c.render(&world, &p, &noise, k as u64);
        let bits = |x: &Kinect| {
            x.image()
                .to_metres()
                .data()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b), "pose {k}: same seed, same image");
        let differ = bits(&a)
            .iter()
            .zip(bits(&c))
            .filter(|(x, y)| **x != *y)
            .count();
        assert!(
            differ > 100_000,
            "pose {k}: another seed changes the noise ({differ} pixels)"
        );
    }
}

#[test]
fn kinect_noise_follows_nguyen_sigma() {
    let world = room();
    let noise = DepthNoise {
        axial_scale: 1.0,
        quantize_mm: false,
        dropout: 0.03,
        ..DepthNoise::OFF
    };
    let cfg = KinectConfig {
        render: KinectRender::Full,
        ..KinectConfig::default()
    };
    let mut clean = Kinect::new(cfg.clone(), 1).unwrap();
    let mut noisy = Kinect::new(cfg, 1).unwrap();
    let (mut n, mut s1, mut s2, mut dropped, mut total) = (0usize, 0.0, 0.0, 0usize, 0usize);
    for (k, p) in poses(&world, 6, 13).into_iter().enumerate() {
        clean.render(&world, &p, &DepthNoise::OFF, k as u64);
        noisy.render(&world, &p, &noise, k as u64);
        for (&z0, &z1) in clean
            .image()
            .to_metres()
            .data()
            .iter()
            .zip(noisy.image().to_metres().data())
        {
            // Pixels well inside the range, so noise cannot push them out.
            if !(z0 > 1.0 && z0 < 5.0) {
                continue;
            }
            total += 1;
            if z1 == 0.0 {
                dropped += 1;
                continue;
            }
            let e = (z1 as f64 - z0 as f64) / noise.sigma_m(z0 as f64);
            n += 1;
            s1 += e;
            s2 += e * e;
        }
    }
    let mean = s1 / n as f64;
    let sd = (s2 / n as f64 - mean * mean).sqrt();
    let drop = dropped as f64 / total as f64;
    assert!(n > 200_000, "{n} pixels");
    assert!(mean.abs() < 0.01, "normalized residual mean {mean}");
    assert!((sd - 1.0).abs() < 0.02, "normalized residual σ {sd}");
    assert!((drop - 0.03).abs() < 0.003, "dropout {drop}");
}

#[test]
fn kobuki_kinect_image_is_millimetres_with_nguyen_sigma() {
    // The kobuki preset renders a 16-bit millimetre image (ROS 16UC1):
    // every returned pixel is a millimetre value in the camera's
    // 0.8-6.0 m, even next to the range limits (where the renderer must
    // test after rounding), and the residuals against the noise-free render
    // have Nguyen's sigma(z) with the rounding, at 1 % dropout.
    let world = room();
    let noise = sweeper_sim::NoiseConfig::preset("kobuki").unwrap().depth;
    let cfg = KinectConfig {
        render: KinectRender::Full,
        ..KinectConfig::default()
    };
    let mut clean = Kinect::new(cfg.clone(), 2).unwrap();
    let mut noisy = Kinect::new(cfg, 2).unwrap();
    let (mut n, mut s1, mut s2, mut dropped, mut total) = (0usize, 0.0, 0.0, 0usize, 0usize);
    let (mut near_far, mut near_close) = (0usize, 0usize);
    for (k, p) in poses(&world, 6, 19).into_iter().enumerate() {
        clean.render(&world, &p, &DepthNoise::OFF, k as u64);
        noisy.render(&world, &p, &noise, k as u64);
        let KinectImage::Millimetres(mm) = noisy.image() else {
            panic!("the kobuki preset renders millimetres");
        };
        let clean_m = clean.image().to_metres();
        for (&z0, &k1) in clean_m.data().iter().zip(mm.data()) {
            assert!(k1 == 0 || (800..=6000).contains(&k1), "{k1} mm");
            let z = z0 as f64;
            near_far += (z > 5.8 && z <= 6.0) as usize;
            near_close += (0.8..0.81).contains(&z) as usize;
            if !(z > 1.0 && z < 5.0) {
                continue;
            }
            total += 1;
            if k1 == 0 {
                dropped += 1;
                continue;
            }
            let e = (k1 as f64 / 1000.0 - z) / noise.sigma_m(z);
            n += 1;
            s1 += e;
            s2 += e * e;
        }
    }
    let mean = s1 / n as f64;
    let sd = (s2 / n as f64 - mean * mean).sqrt();
    let drop = dropped as f64 / total as f64;
    assert!(n > 200_000, "{n} pixels");
    assert!(
        near_far > 1_000 && near_close > 100,
        "{near_far} {near_close}"
    );
    assert!(mean.abs() < 0.01, "normalized residual mean {mean}");
    assert!((sd - 1.0).abs() < 0.02, "normalized residual sigma {sd}");
    assert!((drop - 0.01).abs() < 0.002, "dropout {drop}");
}

#[test]
fn full_kinect_image_with_disparity_steps_has_nguyen_sigma_per_pixel() {
    // The full 640×480 image with the kobuki preset plus the Kinect's
    // disparity steps: Gaussian, steps, millimetres,
    // 1 % dropout. Every pixel's residual against the noise-free render,
    // over depth bands, against the configured σ(z) of Nguyen et al. 2012.
    let world = room();
    let noise = sweeper_sim::NoiseConfig::preset("kobuki")
        .unwrap()
        .depth
        .with_disparity_steps();
    let cfg = KinectConfig {
        render: KinectRender::Full,
        ..KinectConfig::default()
    };
    let mut clean = Kinect::new(cfg.clone(), 4).unwrap();
    let mut noisy = Kinect::new(cfg, 4).unwrap();
    let bands = [(0.9, 1.5), (1.5, 2.5), (2.5, 3.5), (3.5, 5.0)];
    // Per band: pixels, Σe, Σe², with e = residual / σ(z).
    let mut acc = [(0usize, 0.0f64, 0.0f64); 4];
    let (mut dropped, mut total) = (0usize, 0usize);
    for (k, p) in poses(&world, 6, 17).into_iter().enumerate() {
        clean.render(&world, &p, &DepthNoise::OFF, k as u64);
        noisy.render(&world, &p, &noise, k as u64);
        for (&z0, &z1) in clean
            .image()
            .to_metres()
            .data()
            .iter()
            .zip(noisy.image().to_metres().data())
        {
            let z = z0 as f64;
            let Some(b) = bands.iter().position(|&(lo, hi)| z >= lo && z < hi) else {
                continue;
            };
            total += 1;
            if z1 == 0.0 {
                dropped += 1;
                continue;
            }
            let e = (z1 as f64 - z) / noise.sigma_m(z);
            acc[b].0 += 1;
            acc[b].1 += e;
            acc[b].2 += e * e;
        }
    }
    for (b, &(n, s1, s2)) in acc.iter().enumerate() {
        assert!(n > 10_000, "band {:?}: {n} pixels", bands[b]);
        let mean = s1 / n as f64;
        let rms = (s2 / n as f64).sqrt();
        assert!(
            mean.abs() < 0.1,
            "band {:?}: normalized mean {mean}",
            bands[b]
        );
        eprintln!(
            "band {:?}: {n} pixels, normalized mean {mean:.3}, rms {rms:.3}",
            bands[b]
        );
        assert!(
            (rms - 1.0).abs() < 0.06,
            "band {:?}: normalized rms {rms}",
            bands[b]
        );
    }
    let drop = dropped as f64 / total as f64;
    assert!((drop - 0.01).abs() < 0.002, "dropout {drop}");
    // Every returned depth lies on a disparity step (1/z = 3.3309 − 0.00307·D,
    // D integer) up to the millimetre rounding, which beyond 2.5 m moves D by
    // less than 0.03.
    let (q, w0) = (noise.disparity_step_per_m, noise.disparity_offset_per_m);
    let mut on_step = 0;
    for &z1 in noisy.image().to_metres().data() {
        let z = z1 as f64;
        if z > 2.5 && z < 5.0 {
            let d = (w0 - 1.0 / z) / q;
            assert!(
                (d - d.round()).abs() < 0.03,
                "depth {z} is off the disparity steps ({d})"
            );
            on_step += 1;
        }
    }
    assert!(on_step > 10_000, "{on_step}");
}

#[test]
fn lidar_noise_has_the_configured_sigma() {
    let world = room();
    let cfg = LidarConfig::default();
    let noise = LidarNoise {
        sigma_m: 0.02,
        dropout: 0.05,
    };
    let mut rng_a = ChaCha8Rng::seed_from_u64(2);
    let mut rng_b = ChaCha8Rng::seed_from_u64(2);
    let (mut n, mut s1, mut s2, mut dropped, mut total) = (0usize, 0.0, 0.0, 0usize, 0usize);
    for p in poses(&world, 200, 21) {
        let clean = cfg.scan(&world, &p, &LidarNoise::OFF, &mut rng_a);
        let noisy = cfg.scan(&world, &p, &noise, &mut rng_b);
        for (&a, &b) in clean.ranges.iter().zip(&noisy.ranges) {
            if !(a > 0.5 && a < 11.0) {
                continue;
            }
            total += 1;
            if b.is_infinite() {
                dropped += 1;
                continue;
            }
            let e = (b - a) as f64;
            n += 1;
            s1 += e;
            s2 += e * e;
        }
    }
    let mean = s1 / n as f64;
    let sd = (s2 / n as f64 - mean * mean).sqrt();
    let drop = dropped as f64 / total as f64;
    assert!(mean.abs() < 0.0005, "mean residual {mean}");
    assert!((sd - 0.02).abs() < 0.0006, "σ {sd}");
    assert!((drop - 0.05).abs() < 0.005, "dropout {drop}");
}

#[test]
fn full_kinect_image_matches_marching_each_pixel_ray() {
    let world = room();
    let cfg = KinectConfig {
        render: KinectRender::Full,
        ..KinectConfig::default()
    };
    let cam = cfg.camera;
    let mut kinect = Kinect::new(cfg.clone(), 1).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let (mut checked, mut bad) = (0, 0);
    for (k, p) in poses(&world, 8, 31).into_iter().enumerate() {
        kinect.render(&world, &p, &DepthNoise::OFF, k as u64);
        let img = kinect.image().to_metres();
        let sensor = p.compose(&cfg.offset);
        for _ in 0..400 {
            let u = rng.random_range(0..cam.width);
            let v = rng.random_range(0..cam.height);
            let (xo, s) = ((u as f64 - cam.cx) / cam.fx, (v as f64 - cam.cy) / cam.fy);
            let kf = (1.0 + xo * xo).sqrt();
            let a = sensor.yaw - xo.atan();
            // March the pixel's ray in 2 mm steps of depth.
            let mut want = 0.0;
            let mut z = 0.0;
            while z < 6.0 {
                let h = cfg.height_m - s * z;
                let (x, y) = (sensor.x + a.cos() * z * kf, sensor.y + a.sin() * z * kf);
                let hit = h < 0.0
                    || world.grid().world_to_cell(x, y).is_some_and(|c| {
                        let e = world.extents()[world.grid().index(c)];
                        !e.is_empty() && e.bottom_m as f64 <= h && h <= e.top_m as f64
                    });
                if hit {
                    want = if z >= 0.8 { z } else { 0.0 };
                    break;
                }
                z += 0.002;
            }
            let got = img.get(u, v).unwrap() as f64;
            checked += 1;
            // Within a cell along the ray (grazing corners aside).
            if (got - want).abs() > 0.05 {
                bad += 1;
            }
        }
    }
    assert!(
        bad * 100 <= checked,
        "{bad} of {checked} pixels off by more than 5 cm"
    );
}

/// An 8 × 6 m room of 5 cm cells whose walls are the grid's border, with a
/// wall across it from x = 5.0 m.
fn wall_room() -> World {
    let (w, h) = (160, 120);
    let grid =
        sweeper_map::OccupancyGrid::new(w, h, 0.05, Pose2::IDENTITY, sweeper_map::CellState::Free)
            .unwrap();
    let mut e = vec![sweeper_sim::Extent::EMPTY; w * h];
    for r in 0..h {
        for c in 0..w {
            if c == 0 || r == 0 || r + 1 == h || c >= 100 {
                e[r * w + c] = sweeper_sim::Extent::WALL;
            }
        }
    }
    World::from_extents(grid, e, None).unwrap()
}

#[test]
fn scans_of_a_wall_at_a_known_distance_have_its_geometry() {
    // The camera 4.0 m in front of the wall, looking at it: depth→scan of
    // the rendered image gives r = 4.0 / cos(bearing) on every beam, and so
    // does the lidar in front of it; with the kobuki noise the ranges keep
    // that geometry within Nguyen's σ(4 m) ≈ 2.4 cm.
    let world = wall_room();
    let cfg = KinectConfig::default();
    // The camera sits 0.087 m behind the robot centre.
    let robot = Pose2::new(1.0 - cfg.offset.x, 3.0, 0.0);
    let mut kinect = Kinect::new(cfg.clone(), 5).unwrap();
    let clean = kinect.scan(&world, &robot, &DepthNoise::OFF, 0);
    // Per beam, the range of the nearest column feeding it: depth 4 m, so
    // range 4·√(1 + x²) with x = (u − cx)/fx.
    let conv = DepthToScan::new(&cfg.camera, &cfg.scan).unwrap();
    let cam = cfg.camera;
    let mut want = vec![f64::INFINITY; clean.ranges.len()];
    let mut feeding = vec![0usize; clean.ranges.len()];
    for u in 0..cam.width {
        if let Some(b) = conv.column_beam(u) {
            let x = (u as f64 - cam.cx) / cam.fx;
            want[b] = want[b].min(4.0 * (1.0 + x * x).sqrt());
            feeding[b] += 1;
        }
    }
    let mut beams = 0;
    for (i, (&r, &w)) in clean.ranges.iter().zip(&want).enumerate() {
        if w.is_finite() {
            assert!((r as f64 - w).abs() < 1e-3, "beam {i}: {r} vs {w}");
            beams += 1;
        } else {
            assert!(r.is_infinite(), "beam {i}: {r}, fed by no column");
        }
    }
    assert!(beams > 500, "{beams} beams");
    let noise = sweeper_sim::NoiseConfig::preset("kobuki").unwrap().depth;
    let (mut n, mut s1, mut s2, mut dropped) = (0usize, 0.0, 0.0, 0usize);
    for frame in 0..50 {
        let scan = kinect.scan(&world, &robot, &noise, frame);
        for (i, &r) in scan.ranges.iter().enumerate() {
            // Beams fed by one column: one pixel's noise each.
            if feeding[i] != 1 {
                continue;
            }
            if !r.is_finite() {
                dropped += 1;
                continue;
            }
            // Depth error: range / (range per metre of depth) − 4 m.
            let e = r as f64 * 4.0 / want[i] - 4.0;
            n += 1;
            s1 += e;
            s2 += e * e;
        }
    }
    assert!(n > 10_000, "{n} single-column beams");
    let mean = s1 / n as f64;
    let sd = (s2 / n as f64 - mean * mean).sqrt();
    let sigma = noise.sigma_m(4.0);
    assert!(mean.abs() < 0.1 * sigma, "mean depth error {mean}");
    assert!((sd / sigma - 1.0).abs() < 0.05, "σ {sd} vs {sigma}");
    let drop = dropped as f64 / (n + dropped) as f64;
    assert!((drop - 0.01).abs() < 0.003, "dropout {drop}");

    let lidar = LidarConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let scan = lidar.scan(
        &world,
        &Pose2::new(1.0, 3.0, 0.0),
        &LidarNoise::OFF,
        &mut rng,
    );
    let mut front = 0;
    for (i, &r) in scan.ranges.iter().enumerate() {
        let a = scan.angle(i);
        if a.abs() < 0.5 {
            let want = 4.0 / a.cos();
            assert!(
                (r as f64 - want).abs() < 1e-6,
                "lidar beam {i}: {r} vs {want}"
            );
            front += 1;
        }
    }
    assert!(front > 50, "{front}");
}
