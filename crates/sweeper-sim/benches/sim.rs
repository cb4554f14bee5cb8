//! Simulator speed: one Kinect frame (the full 640×480 image with the
//! `kobuki` preset's noise, noise-free, and with the Kinect's disparity steps
//! added; only the rows the scan reads, the default), one 360-beam lidar scan
//! (target: ≤ 100 µs), and one lap of the conference room with the default
//! rows-only Kinect at 30 FPS (target: ≤ 1/100 of the simulated time on one
//! core). Printed first: the CPU time per frame of each sensor setting, then
//! the lap's CPU time and ratio to the simulated time next to the CPU time
//! of a 360-beam lidar scan measured in the same run (a yardstick of the
//! machine's load); criterion's wall-clock figures follow.
//!
//! `cargo bench -p sweeper-sim --bench sim`

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;
use sweeper_map::Pose2;
use sweeper_sense::depth::depth_to_scan;
use sweeper_sim::kinect::{Kinect, KinectConfig, KinectImage, KinectRender};
use sweeper_sim::lidar::LidarConfig;
use sweeper_sim::noise::DepthNoise;
use sweeper_sim::record::{record, RecordConfig};
use sweeper_sim::route::{plan_around, AROUND_OFFSET_M};
use sweeper_sim::worlds::builtin;
use sweeper_sim::{NoiseConfig, SensorConfig, SimConfig};

fn sensors(c: &mut Criterion) {
    let world = builtin("conference_room").unwrap();
    let noise = NoiseConfig::preset("kobuki").unwrap();
    // Looking along the room past the meeting table.
    let pose = Pose2::new(1.5, 3.0, 0.5);
    let steps = noise.depth.with_disparity_steps();
    // CPU time per frame first (criterion below reports wall time, which a
    // shared machine inflates): the full image noisy, noise-free and with
    // the disparity steps, the rows-only render, a 360-beam lidar scan.
    {
        let per_frame = |render, depth: &DepthNoise| {
            let cfg = KinectConfig {
                render,
                ..KinectConfig::default()
            };
            let mut k = Kinect::new(cfg, 1).unwrap();
            // At least 1 s of CPU: /proc counts in 10 ms ticks.
            let (c0, mut n) = (cpu_seconds(), 0u64);
            // (The clock is read every 50 frames: reading it costs µs.)
            while n < 100 || n % 50 != 0 || cpu_seconds() - c0 < 1.0 {
                black_box(k.scan(&world, &pose, depth, n));
                n += 1;
            }
            (cpu_seconds() - c0) / n as f64 * 1e6
        };
        let full = per_frame(KinectRender::Full, &noise.depth);
        let clean = per_frame(KinectRender::Full, &DepthNoise::OFF);
        let stepped = per_frame(KinectRender::Full, &steps);
        let rows = per_frame(KinectRender::ScanRows, &noise.depth);
        let lidar = LidarConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (c0, mut n) = (cpu_seconds(), 0u64);
        while n < 100 || n % 50 != 0 || cpu_seconds() - c0 < 1.0 {
            black_box(lidar.scan(&world, &pose, &noise.lidar, &mut rng));
            n += 1;
        }
        let lid = (cpu_seconds() - c0) / n as f64 * 1e6;
        eprintln!(
            "CPU per frame: Kinect full 640x480 kobuki {:.2} ms, noise-free {:.2} ms, with disparity steps {:.2} ms; rows only {rows:.0} µs ({:.0} scans/s); lidar 360 beams {lid:.0} µs ({:.0} scans/s)",
            full / 1e3,
            clean / 1e3,
            stepped / 1e3,
            1e6 / rows,
            1e6 / lid
        );
    }
    let mut g = c.benchmark_group("frame");
    for (name, render, depth) in [
        (
            "kinect_full_640x480_disparity_steps",
            KinectRender::Full,
            steps,
        ),
        (
            "kinect_full_640x480_kobuki",
            KinectRender::Full,
            noise.depth,
        ),
        (
            "kinect_scan_rows_kobuki",
            KinectRender::ScanRows,
            noise.depth,
        ),
    ] {
        let cfg = KinectConfig {
            render,
            ..KinectConfig::default()
        };
        let mut k = Kinect::new(cfg, 1).unwrap();
        let mut frame = 0u64;
        g.bench_function(name, |b| {
            b.iter(|| {
                frame += 1;
                black_box(k.scan(&world, &pose, &depth, frame))
            })
        });
    }
    // The full frame's parts: the image without noise (ray casting and
    // filling), with the kobuki noise, and depth→scan of it.
    let full = KinectConfig {
        render: KinectRender::Full,
        ..KinectConfig::default()
    };
    let mut k = Kinect::new(full, 1).unwrap();
    let mut frame = 0u64;
    g.bench_function("kinect_full_render_noise_free", |b| {
        b.iter(|| {
            frame += 1;
            k.render(&world, &pose, &DepthNoise::OFF, frame);
            black_box(matches!(k.image(), KinectImage::Millimetres(_)))
        })
    });
    g.bench_function("kinect_full_render_noisy", |b| {
        b.iter(|| {
            frame += 1;
            k.render(&world, &pose, &noise.depth, frame);
            black_box(matches!(k.image(), KinectImage::Millimetres(_)))
        })
    });
    let cfg = KinectConfig::default();
    let image = k.image().to_metres();
    g.bench_function("depth_to_scan_of_the_full_image", |b| {
        b.iter(|| black_box(depth_to_scan(&image, &cfg.camera, &cfg.scan).unwrap()))
    });
    let lidar = LidarConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    g.bench_function("lidar_360", |b| {
        b.iter(|| black_box(lidar.scan(&world, &pose, &noise.lidar, &mut rng)))
    });
    g.finish();
}

fn lap(c: &mut Criterion) {
    let world = builtin("conference_room").unwrap();
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    // The default sensor: the rows-only Kinect render, kobuki noise.
    let cfg = || SimConfig {
        noise: NoiseConfig::preset("kobuki").unwrap(),
        sensor: SensorConfig::Kinect(KinectConfig::default()),
        seed: 1,
        ..SimConfig::default()
    };
    // The load yardstick: CPU time of one 360-beam lidar scan, now.
    let lidar = LidarConfig::default();
    let noise = NoiseConfig::preset("kobuki").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let pose = Pose2::new(1.5, 3.0, 0.5);
    let c0 = cpu_seconds();
    let n = 3000;
    for _ in 0..n {
        black_box(lidar.scan(&world, &pose, &noise.lidar, &mut rng));
    }
    eprintln!(
        "lidar_360 yardstick: {:.0} µs CPU per scan",
        (cpu_seconds() - c0) / n as f64 * 1e6
    );
    // The lap's CPU and wall time against the simulated time.
    {
        let name = "scan rows only, kobuki preset (the default)";
        let (t, c0) = (Instant::now(), cpu_seconds());
        let run = record(
            world.clone(),
            route.clone(),
            cfg(),
            &RecordConfig::default(),
            |_| {},
        )
        .unwrap();
        let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c0);
        let sim_s = run.recording.frames.last().unwrap().time_s;
        let frames = run.recording.scan_count();
        eprintln!(
            "lap, {name}: {frames} Kinect frames, {sim_s:.1} s simulated in {cpu:.3} s CPU ({wall:.3} s wall) = 1/{:.0} of simulated time; {:.0} µs CPU per frame",
            sim_s / cpu.max(1e-9),
            cpu / frames.max(1) as f64 * 1e6
        );
    }
    let mut g = c.benchmark_group("lap");
    g.sample_size(10);
    g.bench_function("conference_room_kinect_30fps_scan_rows_kobuki", |b| {
        b.iter(|| {
            black_box(
                record(
                    world.clone(),
                    route.clone(),
                    cfg(),
                    &RecordConfig::default(),
                    |_| {},
                )
                .unwrap(),
            )
        })
    });
    g.finish();
}

/// CPU time of this process (user + system), s, from /proc (Linux; NaN elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // After the command name come the state (field 3), ..., utime (14) and
    // stime (15), in clock ticks of 1/100 s.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (
        f.get(11).and_then(|x| x.parse::<f64>().ok()),
        f.get(12).and_then(|x| x.parse::<f64>().ok()),
    ) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

criterion_group!(benches, sensors, lap);
criterion_main!(benches);
