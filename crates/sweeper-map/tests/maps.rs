//! Real maps from ../shared/data: every ROS map_server map, the ipa floor
//! plans and the Moving AI benchmark maps load, their cell counts agree with
//! an independent count of the file's pixels / characters, and map_server
//! round trips are exact.

use std::path::{Path, PathBuf};
use sweeper_map::io::{load_map, save_map, save_map_server, LoadOptions};
use sweeper_map::{CellState, GridCell, OccupancyGrid, Pixel};

fn data() -> Option<PathBuf> {
    sweeper_testkit::shared_data("")
}

const ROS_MAPS: [&str; 4] = [
    "maps/ros/nav2_depot/depot.yaml",
    "maps/ros/nav2_warehouse/warehouse.yaml",
    "maps/ros/nav2_tb3_sandbox/tb3_sandbox.yaml",
    "maps/ros/turtlebot3_world/map.yaml",
];

/// Minimal independent reading of a map_server YAML: `key: value` lines.
fn yaml_value(text: &str, key: &str) -> Option<String> {
    text.lines().find_map(|l| {
        let (k, v) = l.split_once(':')?;
        (k.trim() == key).then(|| v.trim().to_string())
    })
}

/// Minimal independent P5 reader: (width, height, pixels).
fn read_p5(path: &Path) -> (usize, usize, Vec<u8>) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..2], b"P5");
    let mut i = 2;
    let mut nums = Vec::new();
    while nums.len() < 3 {
        if b[i] == b'#' {
            while b[i] != b'\n' {
                i += 1;
            }
        } else if b[i].is_ascii_whitespace() {
            i += 1;
        } else {
            let s = i;
            while b[i].is_ascii_digit() {
                i += 1;
            }
            nums.push(
                std::str::from_utf8(&b[s..i])
                    .unwrap()
                    .parse::<usize>()
                    .unwrap(),
            );
        }
    }
    assert_eq!(nums[2], 255);
    (nums[0], nums[1], b[i + 1..].to_vec())
}

/// Counts (free, occupied, unknown) with map_server's trinary rule written
/// out directly: p = (255 − v)/255, p > occupied → occupied, p < free → free.
fn independent_counts(yaml: &Path) -> (usize, usize, usize, usize, usize) {
    let text = std::fs::read_to_string(yaml).unwrap();
    let occ: f64 = yaml_value(&text, "occupied_thresh")
        .unwrap()
        .parse()
        .unwrap();
    let free: f64 = yaml_value(&text, "free_thresh").unwrap().parse().unwrap();
    assert_eq!(yaml_value(&text, "negate").as_deref(), Some("0"));
    let image = yaml
        .parent()
        .unwrap()
        .join(yaml_value(&text, "image").unwrap());
    let (w, h, px) = read_p5(&image);
    assert_eq!(px.len(), w * h);
    let (mut f, mut o, mut u) = (0, 0, 0);
    for &v in &px {
        let p = (255.0 - v as f64) / 255.0;
        if p > occ {
            o += 1;
        } else if p < free {
            f += 1;
        } else {
            u += 1;
        }
    }
    (w, h, f, o, u)
}

#[test]
fn every_ros_map_loads_and_counts_agree() {
    let Some(d) = data() else { return };
    for rel in ROS_MAPS {
        let path = d.join(rel);
        let g = load_map(&path, &LoadOptions::default()).unwrap();
        let (w, h, f, o, u) = independent_counts(&path);
        let c = g.counts();
        assert_eq!((g.width(), g.height()), (w, h), "{rel}");
        assert_eq!((c.free, c.occupied, c.unknown), (f, o, u), "{rel}");
        assert!(c.free > 0 && c.occupied > 0, "{rel}");
    }
}

#[test]
fn ros_map_geometry_as_the_yaml_says() {
    let Some(d) = data() else { return };
    let g = load_map(&d.join(ROS_MAPS[1]), &LoadOptions::default()).unwrap();
    assert_eq!(
        (g.width(), g.height(), g.resolution_m()),
        (1006, 1674, 0.03)
    );
    assert_eq!(
        (g.origin().x, g.origin().y, g.origin().yaw),
        (-15.1, -25.0, 0.0)
    );
    // The top-left image pixel is grid cell (0, height − 1).
    let (_, _, px) = read_p5(&d.join("maps/ros/nav2_warehouse/warehouse.pgm"));
    let top_left = g.pixel_to_cell(Pixel { col: 0, row: 0 }).unwrap();
    assert_eq!(top_left, GridCell { col: 0, row: 1673 });
    let expect = |v: u8| {
        let p = (255.0 - v as f64) / 255.0;
        if p > 0.65 {
            CellState::Occupied
        } else if p < 0.1 {
            CellState::Free
        } else {
            CellState::Unknown
        }
    };
    for (i, &v) in px.iter().enumerate().step_by(997) {
        let cell = g
            .pixel_to_cell(Pixel {
                col: i % 1006,
                row: i / 1006,
            })
            .unwrap();
        assert_eq!(g.get(cell), Some(expect(v)), "pixel {i}");
    }
}

#[test]
fn map_server_round_trip_is_exact() {
    let Some(d) = data() else { return };
    let dir = tempfile::tempdir().unwrap();
    for rel in ROS_MAPS {
        let g = load_map(&d.join(rel), &LoadOptions::default()).unwrap();
        let out = dir.path().join("out.yaml");
        save_map_server(&out, &g).unwrap();
        let back = load_map(&out, &LoadOptions::default()).unwrap();
        assert_eq!(back, g, "{rel}");
        // map_saver's trinary values only, and its keys.
        let (w, h, px) = read_p5(&dir.path().join("out.pgm"));
        assert_eq!((w, h), (g.width(), g.height()));
        assert!(px.iter().all(|v| matches!(v, 254 | 0 | 205)));
        let text = std::fs::read_to_string(&out).unwrap();
        for key in [
            "image",
            "mode",
            "resolution",
            "origin",
            "negate",
            "occupied_thresh",
            "free_thresh",
        ] {
            assert!(yaml_value(&text, key).is_some(), "{key} missing in\n{text}");
        }
        assert_eq!(yaml_value(&text, "image").as_deref(), Some("out.pgm"));
    }
    // Only the two outputs: no temporary files left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn unknown_cells_survive_a_round_trip() {
    let Some(d) = data() else { return };
    let g = load_map(&d.join(ROS_MAPS[3]), &LoadOptions::default()).unwrap();
    assert!(g.counts().unknown > 100_000);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tb3 world.yaml");
    save_map(&out, &g).unwrap();
    assert_eq!(load_map(&out, &LoadOptions::default()).unwrap(), g);
}

/// Independent gray conversion of a PNG with the `png` crate: BT.601 luma
/// for colour, alpha ignored (OpenCV IMREAD_GRAYSCALE).
fn png_free_count(path: &Path, free_above: u8) -> (usize, usize, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let ch = info.color_type.samples();
    let (w, h) = (info.width as usize, info.height as usize);
    let mut free = 0;
    for y in 0..h {
        for x in 0..w {
            let p = &buf[y * info.line_size + x * ch..][..ch];
            let g = if ch >= 3 {
                (299 * p[0] as u32 + 587 * p[1] as u32 + 114 * p[2] as u32 + 500) / 1000
            } else {
                p[0] as u32
            };
            if g > free_above as u32 {
                free += 1;
            }
        }
    }
    (w, h, free)
}

#[test]
fn ipa_floor_plans_binarize_as_ipa_does() {
    let Some(d) = data() else { return };
    let dir = d.join("maps/ipa");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("png") {
            continue;
        }
        let g = load_map(&path, &LoadOptions::default()).unwrap();
        let (w, h, free) = png_free_count(&path, 250);
        let c = g.counts();
        assert_eq!((g.width(), g.height()), (w, h), "{}", path.display());
        assert_eq!(c.free, free, "{}", path.display());
        assert_eq!(c.free + c.occupied, w * h);
        assert_eq!(c.unknown, 0);
        assert_eq!(g.resolution_m(), 0.05);
        // A floor plan is mostly floor and walls, not all one colour.
        assert!(c.free > w * h / 10 && c.occupied > 0, "{}", path.display());
        n += 1;
    }
    assert_eq!(n, 30, "all 30 ipa PNGs");
    // Threshold and resolution are options.
    let p = dir.join("lab_ipa_furnitures.png");
    let g = load_map(
        &p,
        &LoadOptions {
            resolution_m: Some(0.1),
            free_above: 200,
        },
    )
    .unwrap();
    assert_eq!(g.resolution_m(), 0.1);
    assert_eq!(g.counts().free, png_free_count(&p, 200).2);
}

#[test]
fn plain_image_round_trip() {
    let Some(d) = data() else { return };
    let g = load_map(&d.join("maps/ipa/office_a.png"), &LoadOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for name in ["o.png", "o.pgm", "o.yaml"] {
        let out = dir.path().join(name);
        save_map(&out, &g).unwrap();
        assert_eq!(
            load_map(&out, &LoadOptions::default()).unwrap(),
            g,
            "{name}"
        );
    }
}

#[test]
fn moving_ai_maps_load_through_load_map() {
    let Some(d) = data() else { return };
    let dir = d.join("movingai/maps");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let g: OccupancyGrid = load_map(&path, &LoadOptions::default()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let body: String = text
            .lines()
            .skip_while(|l| l.trim() != "map")
            .skip(1)
            .collect();
        let passable = body
            .chars()
            .filter(|c| matches!(c, '.' | 'G' | 'S'))
            .count();
        assert_eq!(g.counts().free, passable, "{}", path.display());
        assert_eq!(
            g.len(),
            body.trim_end_matches('\r')
                .chars()
                .filter(|c| *c != '\r')
                .count()
        );
    }
}

#[test]
fn failed_writes_name_the_file_and_leave_nothing() {
    let g = OccupancyGrid::new(3, 2, 0.05, sweeper_map::Pose2::IDENTITY, CellState::Free).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "missing/m.yaml",
        "missing/m.png",
        "missing/m.pgm",
        "missing/m.map",
    ] {
        let p = dir.path().join(name);
        let e = save_map(&p, &g).unwrap_err().to_string();
        assert!(e.contains("missing"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
    let e = save_map(&dir.path().join("m.txt"), &g)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.txt") && e.contains("unknown map format"),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
