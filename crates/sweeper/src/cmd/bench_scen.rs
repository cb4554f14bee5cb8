//! `sweeper bench scen`: every query of a Moving AI scenario file (the
//! `version 1` format or the 2011 `version 1.0` one), checked against the
//! file's optimal lengths and timed; optionally the same queries through the
//! `pathfinding` crate's A* in the same run (builds with the `bench-peers`
//! feature only: `cargo build --release --features bench-peers`).

use super::clock::CpuClock;
use super::plan::{algorithm, AlgoArg, HeuristicArg};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;
use sweeper_map::movingai::read_movingai;
use sweeper_map::OccupancyGrid;
use sweeper_plan::scen::{read_scen, Scenario};
use sweeper_plan::{GridPlanner, PlannerConfig};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Peer {
    /// The `pathfinding` crate's `astar` (octile heuristic, integer costs)
    Pathfinding,
}

#[derive(clap::Args, Debug)]
pub struct BenchScenArgs {
    /// Moving AI scenario file (.map.scen)
    pub scen: PathBuf,
    /// Folder holding the map named in the scenarios (default: beside the
    /// scenario file, then ../maps from it)
    #[arg(long, value_name = "DIR")]
    pub maps: Option<PathBuf>,
    /// Algorithms to run (comma-separated)
    #[arg(long, value_enum, value_delimiter = ',', default_values = ["astar", "jps"])]
    pub algo: Vec<AlgoArg>,
    /// Heuristic for astar
    #[arg(long, value_enum, default_value = "octile")]
    pub heuristic: HeuristicArg,
    /// Also run the same queries through this peer and print the speed ratio
    #[arg(long = "vs", value_enum)]
    pub vs: Option<Peer>,
    /// Repeat every measurement this many times and report the median
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// Print one JSON object instead of a table
    #[arg(long)]
    pub json: bool,
}

struct Row {
    name: String,
    queries: usize,
    total_s: f64,
    expanded: u64,
    mismatches: usize,
}

fn find_map(args: &BenchScenArgs, s: &Scenario) -> Result<PathBuf> {
    let file = s.map_file_name();
    let scen_dir = args
        .scen
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let candidates: Vec<PathBuf> = match &args.maps {
        Some(d) => vec![d.join(file)],
        None => vec![scen_dir.join(file), scen_dir.join("../maps").join(file)],
    };
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .with_context(|| {
            format!(
                "{}: map {file} not found (looked in {}); give --maps DIR",
                args.scen.display(),
                candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}

#[cfg(feature = "bench-peers")]
fn peer_grid(grid: &OccupancyGrid) -> Result<super::bench_peer::PfGrid> {
    Ok(super::bench_peer::PfGrid::new(grid))
}

/// Never returns a grid: without the feature there is no peer to run.
#[cfg(not(feature = "bench-peers"))]
fn peer_grid(_: &OccupancyGrid) -> Result<Never> {
    bail!(
        "--vs pathfinding: this sweeper was built without its benchmark peers; \
         build it with `cargo build --release --features bench-peers`"
    )
}

/// A peer that cannot exist (builds without `bench-peers`).
#[cfg(not(feature = "bench-peers"))]
enum Never {}

#[cfg(not(feature = "bench-peers"))]
impl Never {
    fn astar(&self, _: sweeper_map::GridCell, _: sweeper_map::GridCell) -> (f64, u64) {
        match *self {}
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[allow(clippy::needless_range_loop)] // solver k indexes several tables
pub fn run(args: BenchScenArgs) -> Result<()> {
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let scen = read_scen(&args.scen)?;
    let Some(first) = scen.first() else {
        bail!("{}: no scenarios", args.scen.display());
    };
    let map_path = find_map(&args, first)?;
    let grid = read_movingai(&map_path)?;
    let mut queries = Vec::with_capacity(scen.len());
    for s in &scen {
        if s.map_file_name() != first.map_file_name() {
            bail!(
                "{}: line {}: all scenarios must use one map ({} vs {})",
                args.scen.display(),
                s.line,
                s.map,
                first.map
            );
        }
        s.check_map(&grid).map_err(|e| {
            anyhow::anyhow!("{}: {e} ({})", args.scen.display(), map_path.display())
        })?;
        let a = grid.pixel_to_cell(s.start);
        let b = grid.pixel_to_cell(s.goal);
        let (Some(a), Some(b)) = (a, b) else {
            bail!(
                "{}: line {}: start or goal outside the map",
                args.scen.display(),
                s.line
            );
        };
        queries.push((a, b, s));
    }

    let t_build = Instant::now();
    let mut planner = GridPlanner::from_grid(&grid, PlannerConfig::default())?;
    let build_ms = t_build.elapsed().as_secs_f64() * 1e3;

    let bar = if args.json {
        None
    } else {
        super::progress::bar(args.runs as u64, "running", "runs")
    };

    // Each solver answers all queries as one block, timed by the thread's
    // own CPU time (wall clock outside Linux), so other load on the machine
    // does not count against it.
    let algos: Vec<_> = args
        .algo
        .iter()
        .map(|&a| algorithm(a, args.heuristic))
        .collect();
    // JPS's jump tables (JPS+ preprocessing) are built once per map, before
    // and outside the timed queries; their build time is reported apart.
    let jps_prep_ms = algos.contains(&sweeper_plan::Algorithm::Jps).then(|| {
        let t = Instant::now();
        planner.prepare_jps();
        t.elapsed().as_secs_f64() * 1e3
    });
    let peer = match args.vs {
        None => None,
        Some(Peer::Pathfinding) => Some(peer_grid(&grid)?),
    };
    let n_solvers = algos.len() + args.vs.is_some() as usize;
    let mut times = vec![vec![0f64; args.runs]; n_solvers];
    let mut expanded = vec![0u64; n_solvers];
    let mut mismatches = vec![0usize; n_solvers];
    let mut report = Vec::new();
    let mut lengths = vec![0f64; queries.len()];
    let clock = CpuClock::thread();
    for run in 0..args.runs {
        for k in 0..n_solvers {
            let mut exp = 0u64;
            let t0 = clock.now();
            if let Some(&algo) = algos.get(k) {
                for (len, &(a, b, _)) in lengths.iter_mut().zip(&queries) {
                    (*len, exp) = match planner.plan(a, b, algo) {
                        Ok(p) => (p.length_cells, exp + p.expanded as u64),
                        Err(_) => (f64::NAN, exp),
                    };
                }
            } else if let Some(pf) = &peer {
                for (len, &(a, b, _)) in lengths.iter_mut().zip(&queries) {
                    let (l, e) = pf.astar(a, b);
                    *len = l;
                    exp += e;
                }
            }
            times[k][run] = clock.now() - t0;
            if run > 0 {
                continue;
            }
            expanded[k] = exp;
            // The peer's integer step costs round √2 to 6 decimals.
            let slack = if k < algos.len() { 1e-9 } else { 1e-5 };
            let name = algos
                .get(k)
                .map_or("pathfinding".to_string(), |a| format!("{a:?}"));
            for (len, &(_, _, s)) in lengths.iter().zip(&queries) {
                // NaN (no path found) is a mismatch too.
                let within = (len - s.optimal_length).abs() <= s.tolerance + slack;
                if !within {
                    mismatches[k] += 1;
                    report.push(format!(
                        "mismatch: {name} line {}: ({},{}) -> ({},{}): got {len} expected {}",
                        s.line, s.start.col, s.start.row, s.goal.col, s.goal.row, s.optimal_length
                    ));
                }
            }
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    let mut names: Vec<String> = algos.iter().map(|a| format!("{a:?}")).collect();
    if args.vs.is_some() {
        names.push("pathfinding::astar".into());
    }
    let rows: Vec<Row> = names
        .into_iter()
        .enumerate()
        .map(|(k, name)| Row {
            name,
            queries: queries.len(),
            total_s: median(times[k].clone()),
            expanded: expanded[k],
            mismatches: mismatches[k],
        })
        .collect();
    let peer_s = args.vs.map(|_| rows[rows.len() - 1].total_s);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    for line in report.iter().take(50) {
        eprintln!("{line}");
    }
    let map_name = map_path
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_default();
    if args.json {
        let v = serde_json::json!({
            "map": map_name,
            "queries": queries.len(),
            "planner_build_ms": build_ms,
            "jps_tables_ms": jps_prep_ms,
            "clock": clock.label(),
            "runs": args.runs,
            "results": rows.iter().map(|r| serde_json::json!({
                "algo": r.name,
                "total_ms": r.total_s * 1e3,
                "us_per_query": r.total_s * 1e6 / r.queries as f64,
                "expanded": r.expanded,
                "expansions_per_s": r.expanded as f64 / r.total_s,
                "mismatches": r.mismatches,
                "speedup_vs_peer": peer_s.map(|p| p / r.total_s).filter(|x| x.is_finite()),
            })).collect::<Vec<_>>(),
        });
        println!("{v}");
    } else {
        let prep = jps_prep_ms.map_or(String::new(), |t| {
            format!(", JPS jump tables built in {t:.2} ms (not in the query times)")
        });
        println!(
            "{map_name}: {} queries, planner built in {build_ms:.2} ms{prep}, {}, median of {} run(s)",
            queries.len(),
            clock.label(),
            args.runs
        );
        println!(
            "{:<22} {:>10} {:>10} {:>12} {:>14} {:>10} {:>9}",
            "algorithm", "CPU ms", "µs/query", "expanded", "expansions/s", "mismatch", "speedup"
        );
        for r in &rows {
            let ratio = peer_s.map_or("-".to_string(), |p| format!("{:.2}×", p / r.total_s));
            println!(
                "{:<22} {:>10.1} {:>10.2} {:>12} {:>14.3e} {:>10} {:>9}",
                r.name,
                r.total_s * 1e3,
                r.total_s * 1e6 / r.queries as f64,
                r.expanded,
                r.expanded as f64 / r.total_s,
                r.mismatches,
                ratio
            );
        }
    }
    let bad: usize = rows.iter().map(|r| r.mismatches).sum();
    if bad > 0 {
        bail!(
            "{}: {bad} length(s) differ from the optimal lengths in the file",
            args.scen.display()
        );
    }
    Ok(())
}
