//! `sweeper slam`: build a map from a recorded log, fed message by message
//! through the online SLAM API.

use super::common::{cpu_seconds, peak_rss_mb};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use sweeper_map::atomic::write_atomic;
use sweeper_map::render::{colors, Picture};
use sweeper_slam::driver::{corrected_recording, run_recording_threads};
use sweeper_slam::{ScanGeometry, SlamConfig};

#[derive(clap::Args)]
pub struct SlamArgs {
    /// Input log: CARMEN (.clf/.log, optionally gzip-compressed), ROS 1
    /// bag, MCAP or rosbag2 folder
    pub log: PathBuf,
    #[command(flatten)]
    pub topics: super::log::TopicArgs,
    /// Also write the run as MCAP (ROS 2): /scan, /tf, /trajectory, /map
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: Option<PathBuf>,
    /// Number of particles (GMapping default 30)
    #[arg(long)]
    pub particles: Option<usize>,
    /// Map resolution in metres per cell (GMapping `delta`, default 0.05)
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Random seed (runs with the same seed and threads give the same result)
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Filter parameter by its GMapping name, e.g. `--param srr=0.1`
    /// (repeatable; see the sweeper-slam config docs for the list)
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Worker threads across particles (default: all cores)
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output prefix: writes PREFIX.yaml/.pgm/.png/.tum/.clf (and
    /// PREFIX.graph.png, the pose graph, when loop closure ran)
    #[arg(short = 'o', long = "output", value_name = "OUT_PREFIX")]
    pub output: PathBuf,
}

fn with_ext(prefix: &Path, ext: &str) -> PathBuf {
    let mut s = prefix.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

pub fn run(args: SlamArgs) -> anyhow::Result<()> {
    // The one default, adapted to the log's sensor once it is read; the
    // options go on top. They are checked here, before the log is read.
    let set = |cfg: &mut SlamConfig| -> anyhow::Result<()> {
        if let Some(n) = args.particles {
            if n == 0 {
                bail!("--particles must be at least 1");
            }
            cfg.particles = n;
        }
        if let Some(r) = args.resolution {
            if !(r.is_finite() && r > 0.0) {
                bail!("--resolution must be a positive number of metres, got {r}");
            }
            cfg.resolution_m = r;
        }
        for p in &args.params {
            cfg.set_pair(p).context("--param")?;
        }
        Ok(())
    };
    set(&mut SlamConfig::default())?;
    if let Some(dir) = args.output.parent() {
        if !dir.as_os_str().is_empty() && !dir.is_dir() {
            bail!("{}: output directory does not exist", dir.display());
        }
    }
    let (rec, summary) = sweeper_log::read_log(&args.log, &args.topics.config())?;
    if summary.format != Some(sweeper_log::Format::Carmen) {
        eprintln!("note: {}: {summary}", args.log.display());
    }
    for w in &rec.warnings {
        eprintln!("warning: {}: {w}", args.log.display());
    }
    if rec.skipped_lines > 0 {
        eprintln!(
            "note: {}: skipped {} lines of unused message types",
            args.log.display(),
            rec.skipped_lines
        );
    }
    let total = rec.scan_count();
    if total == 0 {
        bail!("{}: the log holds no laser scans", args.log.display());
    }
    let mut cfg = SlamConfig::default().adapted_to(
        &ScanGeometry::of_recording(&rec).with_context(|| args.log.display().to_string())?,
    );
    set(&mut cfg)?;

    let bar = super::progress::bar(total as u64, "slam", "scans");
    let cpu0 = cpu_seconds();
    let t0 = Instant::now();
    // CPU per scan (process CPU between progress calls: the scan's odometry,
    // filter and back-end work), for the live node's budget at 10 Hz.
    let mut per_scan_ms: Vec<f64> = Vec::with_capacity(total);
    let mut last_cpu = cpu0;
    let out = run_recording_threads(&rec, &cfg, args.seed, args.threads, |done, _, p| {
        let now = cpu_seconds();
        if let (Some(a), Some(b)) = (last_cpu, now) {
            per_scan_ms.push(1000.0 * (b - a));
        }
        last_cpu = now;
        if let Some(b) = &bar {
            b.set_position(done as u64);
            if done % 10 == 0 {
                b.set_message(format!("N_eff {:.1}", p.n_eff));
            }
        }
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = match (cpu0, cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => wall,
    };

    let Some(map) = out.map else {
        bail!(
            "{}: no scan had a usable beam, no map was built",
            args.log.display()
        );
    };
    let yaml = with_ext(&args.output, "yaml");
    sweeper_map::io::save_map_server(&yaml, &map)?;
    let png = with_ext(&args.output, "png");
    let scale = Picture::fit_scale(&map, 2000).max(0.05);
    let mut pic = Picture::from_grid(&map, scale).context("cannot draw the map")?;
    let pts: Vec<(f64, f64)> = out
        .trajectory
        .poses
        .iter()
        .map(|p| (p.pose.x, p.pose.y))
        .collect();
    pic.polyline(&pts, colors::ESTIMATE, 2.0);
    if let (Some(a), Some(b)) = (pts.first(), pts.last()) {
        pic.disc(a.0, a.1, 5.0, colors::START);
        pic.disc(b.0, b.1, 5.0, colors::GOAL);
    }
    pic.scale_bar();
    pic.save_png(&png)?;
    if !out.graph_nodes.is_empty() {
        // The pose graph beside the map: the optimised trajectory with each
        // kept loop closure drawn between the two nodes it ties.
        let graph_png = with_ext(&args.output, "graph.png");
        let mut g = Picture::from_grid(&map, scale).context("cannot draw the pose graph")?;
        g.polyline(&pts, colors::ESTIMATE, 1.0);
        for &(a, b) in &out.graph_closures {
            if let (Some(p), Some(q)) = (out.graph_nodes.get(a), out.graph_nodes.get(b)) {
                g.polyline(&[*p, *q], colors::SCAN, 1.0);
            }
        }
        for &(x, y) in &out.graph_nodes {
            g.disc(x, y, 1.5, colors::GOAL);
        }
        g.scale_bar();
        g.save_png(&graph_png)?;
    }
    let tum = with_ext(&args.output, "tum");
    write_atomic(&tum, |w| out.trajectory.write_tum(w))
        .with_context(|| format!("{}", tum.display()))?;
    let clf = with_ext(&args.output, "clf");
    let corrected = corrected_recording(&rec, &out.trajectory);
    sweeper_log::carmen::write_carmen(&clf, &corrected, &Default::default())?;
    if let Some(path) = &args.mcap {
        let poses: Vec<_> = out
            .trajectory
            .poses
            .iter()
            .map(|p| (p.time_s, p.pose))
            .collect();
        let mut w = sweeper_log::write::RosWriter::create(path)?;
        w.slam_run(&rec, &poses, Some(&map))?;
        w.finish()?;
    }

    let s = out.stats;
    let rss = peak_rss_mb().map_or(String::new(), |m| format!(", peak RSS {m:.0} MB"));
    println!(
        "slam: {} scans, {} updates, {} resamplings, CPU {:.1} s (wall {:.1} s, {:.0} scans/s, {:.1} ms CPU per update){}; wrote {}.{{yaml,pgm,png,tum,clf}}",
        s.scans,
        s.updates,
        s.resamplings,
        cpu,
        wall,
        s.scans as f64 / wall.max(1e-9),
        1000.0 * cpu / s.updates.max(1) as f64,
        rss,
        args.output.display()
    );
    if !per_scan_ms.is_empty() {
        per_scan_ms.sort_by(f64::total_cmp);
        let q = |f: f64| per_scan_ms[((per_scan_ms.len() - 1) as f64 * f).round() as usize];
        println!(
            "per scan: {:.1} ms CPU median, {:.1} ms 99th percentile, {:.1} ms max",
            q(0.5),
            q(0.99),
            q(1.0)
        );
    }
    if let Some(l) = out.loop_closure {
        println!(
            "loop closure: {} nodes, {} full and {} narrow searches, {} closures accepted, {} kept, {} optimisations, {:.1} s wall",
            l.nodes, l.searches, l.near_searches, l.accepted, l.kept, l.optimizations, l.seconds
        );
    }
    Ok(())
}
