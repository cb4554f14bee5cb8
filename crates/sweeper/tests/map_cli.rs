//! Whole-command tests of `sweeper map info|convert|inflate|render`, run as a
//! user runs them, on the shared maps and on damaged inputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sweeper(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(args)
        .output()
        .expect("run sweeper")
}

fn data() -> Option<PathBuf> {
    sweeper_testkit::shared_data("")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn info_json(map: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["map", "info", s(map), "--json"];
    args.extend_from_slice(extra);
    let out = sweeper(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    serde_json::from_str(&text).unwrap()
}

fn yaml_value(text: &str, key: &str) -> Option<String> {
    text.lines().find_map(|l| {
        let (k, v) = l.split_once(':')?;
        (k.trim() == key).then(|| v.trim().to_string())
    })
}

/// Independent binary-PGM reader: (width, height, pixels).
fn read_p5(path: &Path) -> (usize, usize, Vec<u8>) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..2], b"P5");
    let (mut i, mut nums) = (2, Vec::new());
    while nums.len() < 3 {
        if b[i] == b'#' {
            while b[i] != b'\n' {
                i += 1;
            }
        } else if b[i].is_ascii_whitespace() {
            i += 1;
        } else {
            let st = i;
            while b[i].is_ascii_digit() {
                i += 1;
            }
            nums.push(
                std::str::from_utf8(&b[st..i])
                    .unwrap()
                    .parse::<usize>()
                    .unwrap(),
            );
        }
    }
    (nums[0], nums[1], b[i + 1..].to_vec())
}

/// map_server's trinary rule applied to the image pixels, counted by hand.
fn independent_counts(yaml: &Path) -> (usize, usize, usize, usize, usize) {
    let text = std::fs::read_to_string(yaml).unwrap();
    let occ: f64 = yaml_value(&text, "occupied_thresh")
        .unwrap()
        .parse()
        .unwrap();
    let free: f64 = yaml_value(&text, "free_thresh").unwrap().parse().unwrap();
    let image = yaml
        .parent()
        .unwrap()
        .join(yaml_value(&text, "image").unwrap());
    let (w, h, px) = read_p5(&image);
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

const ROS_MAPS: [&str; 4] = [
    "maps/ros/nav2_depot/depot.yaml",
    "maps/ros/nav2_warehouse/warehouse.yaml",
    "maps/ros/nav2_tb3_sandbox/tb3_sandbox.yaml",
    "maps/ros/turtlebot3_world/map.yaml",
];

#[test]
fn info_json_agrees_with_an_independent_pixel_count() {
    let Some(d) = data() else { return };
    for rel in ROS_MAPS {
        let path = d.join(rel);
        let v = info_json(&path, &[]);
        let (w, h, f, o, u) = independent_counts(&path);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(v["width"], w, "{rel}");
        assert_eq!(v["height"], h, "{rel}");
        assert_eq!(v["free_cells"], f, "{rel}");
        assert_eq!(v["occupied_cells"], o, "{rel}");
        assert_eq!(v["unknown_cells"], u, "{rel}");
        let res: f64 = yaml_value(&text, "resolution").unwrap().parse().unwrap();
        assert_eq!(v["resolution"].as_f64(), Some(res));
        let origin: Vec<f64> = yaml_value(&text, "origin")
            .unwrap()
            .trim_matches(|c| c == '[' || c == ']')
            .split(',')
            .map(|x| x.trim().parse().unwrap())
            .collect();
        let got: Vec<f64> = v["origin"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(got, origin, "{rel}");
        let area = v["free_area_m2"].as_f64().unwrap();
        assert!((area - f as f64 * res * res).abs() < 1e-6);
    }
}

#[test]
fn info_text_names_the_counts() {
    let Some(d) = data() else { return };
    let out = sweeper(&["map", "info", s(&d.join(ROS_MAPS[0]))]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("604 × 307 cells"), "{text}");
    assert!(text.contains("5947 cells"), "{text}");
}

#[test]
fn convert_round_trips_and_between_formats() {
    let Some(d) = data() else { return };
    let dir = tempfile::tempdir().unwrap();
    for rel in ROS_MAPS {
        let src = d.join(rel);
        let out = dir.path().join("copy.yaml");
        let r = sweeper(&["map", "convert", s(&src), s(&out)]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        assert!(dir.path().join("copy.pgm").is_file());
        let (a, b) = (info_json(&src, &[]), info_json(&out, &[]));
        for k in [
            "width",
            "height",
            "resolution",
            "origin",
            "free_cells",
            "occupied_cells",
            "unknown_cells",
        ] {
            assert_eq!(a[k], b[k], "{rel} {k}");
        }
        // The written image holds map_saver's three values, counted by hand.
        let (_, _, px) = read_p5(&dir.path().join("copy.pgm"));
        let n = |v: u8| px.iter().filter(|&&p| p == v).count();
        assert_eq!(a["free_cells"], n(254));
        assert_eq!(a["occupied_cells"], n(0));
        assert_eq!(a["unknown_cells"], n(205));
        // Moving AI keeps the free cells (unknown becomes blocked).
        let map = dir.path().join("copy.map");
        assert!(sweeper(&["map", "convert", s(&src), s(&map)])
            .status
            .success());
        let m = info_json(&map, &[]);
        assert_eq!(m["free_cells"], a["free_cells"], "{rel}");
    }
    // A plain floor plan to map_server YAML and PGM.
    let png = d.join("maps/ipa/lab_ipa_furnitures.png");
    let pgm = dir.path().join("lab.pgm");
    assert!(sweeper(&["map", "convert", s(&png), s(&pgm)])
        .status
        .success());
    let v = info_json(&png, &[]);
    let (w, h, px) = read_p5(&pgm);
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(w as u64), Some(h as u64))
    );
    let free = px.iter().filter(|&&p| p == 255).count();
    assert_eq!(v["free_cells"], free);
    assert_eq!(v["occupied_cells"], w * h - free);
    // --resolution sets a plain image's cell size; --free-above its threshold.
    let v2 = info_json(&png, &["--resolution", "0.1", "--free-above", "100"]);
    assert_eq!(v2["resolution"].as_f64(), Some(0.1));
    assert!(v2["free_cells"].as_u64() > v["free_cells"].as_u64());
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert!(b.starts_with(b"\x89PNG\r\n\x1a\n"), "a PNG");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn render_and_inflate_write_pictures() {
    let Some(d) = data() else { return };
    let dir = tempfile::tempdir().unwrap();
    let map = d.join(ROS_MAPS[3]);
    let out = dir.path().join("map.png");
    let r = sweeper(&["map", "render", s(&map), "-o", s(&out), "--scale", "2"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&out), (768, 768));
    let inf = dir.path().join("inflated.png");
    let r = sweeper(&[
        "map",
        "inflate",
        s(&map),
        "--robot-radius",
        "0.177",
        "--inflation-radius",
        "0.55",
        "-o",
        s(&inf),
        "--scale",
        "1",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(png_size(&inf), (384, 384));
    let text = String::from_utf8(r.stdout).unwrap();
    assert!(text.contains("lethal 795 cells"), "{text}");
    // A plain image and a Moving AI map render too.
    for src in [
        d.join("maps/ipa/office_b.png"),
        d.join("movingai/maps/arena.map"),
    ] {
        let o = dir.path().join("x.png");
        let r = sweeper(&["map", "render", s(&src), "-o", s(&o)]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        png_size(&o);
    }
}

const GOOD_YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

fn good_pgm() -> Vec<u8> {
    let mut b = b"P5\n4 3\n255\n".to_vec();
    b.extend_from_slice(&[254, 0, 205, 254, 254, 254, 0, 0, 205, 205, 254, 0]);
    b
}

/// Runs every command on a bad input: exit 2, one line naming the file and
/// containing `want`, nothing written.
fn assert_refused(dir: &Path, input: &Path, want: &str, extra: &[&str]) {
    let out_yaml = dir.join("out.yaml");
    let out_png = dir.join("out.png");
    let runs: Vec<Vec<&str>> = vec![
        vec!["map", "info", s(input)],
        vec!["map", "info", s(input), "--json"],
        vec!["map", "convert", s(input), s(&out_yaml)],
        vec!["map", "render", s(input), "-o", s(&out_png)],
        vec![
            "map",
            "inflate",
            s(input),
            "--robot-radius",
            "0.2",
            "-o",
            s(&out_png),
        ],
    ];
    for mut args in runs {
        args.extend_from_slice(extra);
        let out = sweeper(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
        assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
        assert!(err.starts_with("error: "), "{err}");
        assert!(!err.contains("panicked"), "{err}");
        let name = input.file_name().unwrap().to_str().unwrap();
        assert!(err.contains(name), "names {name}: {err}");
        assert!(err.contains(want), "{args:?}: wanted {want:?} in {err}");
        for f in ["out.yaml", "out.pgm", "out.png"] {
            assert!(!dir.join(f).exists(), "{f} left behind by {args:?}");
        }
        let stray = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(".sweeper-"))
            .count();
        assert_eq!(stray, 0, "temporary files left behind");
    }
}

#[test]
fn bad_inputs_fail_cleanly_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("m.pgm"), good_pgm()).unwrap();
    // Sanity: the good pair loads.
    std::fs::write(d.join("good.yaml"), GOOD_YAML).unwrap();
    let v = info_json(&d.join("good.yaml"), &[]);
    assert_eq!(
        (
            v["free_cells"].as_u64(),
            v["occupied_cells"].as_u64(),
            v["unknown_cells"].as_u64()
        ),
        (Some(5), Some(4), Some(3))
    );

    let yaml_cases: Vec<(&str, String, &str)> = vec![
        (
            "missing_key.yaml",
            GOOD_YAML.replace("resolution: 0.05\n", ""),
            "'resolution' missing",
        ),
        (
            "ill_typed.yaml",
            GOOD_YAML.replace("0.05", "fine"),
            "'resolution' expected a number",
        ),
        (
            "zero_res.yaml",
            GOOD_YAML.replace("0.05", "0"),
            "'resolution' must be a positive",
        ),
        (
            "neg_res.yaml",
            GOOD_YAML.replace("0.05", "-0.05"),
            "'resolution' must be a positive",
        ),
        (
            "origin2.yaml",
            GOOD_YAML.replace("[-1.0, -2.0, 0.0]", "[1, 2]"),
            "'origin'",
        ),
        (
            "occ_big.yaml",
            GOOD_YAML.replace("0.65", "1.2"),
            "'occupied_thresh' must lie in [0, 1]",
        ),
        (
            "free_neg.yaml",
            GOOD_YAML.replace("0.196", "-0.5"),
            "'free_thresh' must lie in [0, 1]",
        ),
        (
            "free_ge.yaml",
            GOOD_YAML.replace("0.196", "0.65"),
            "'free_thresh' must be below",
        ),
        (
            "bad_mode.yaml",
            format!("{GOOD_YAML}mode: fancy\n"),
            "'mode'",
        ),
        (
            "broken.yaml",
            "image: [m.pgm\nresolution: 0.05\n".to_string(),
            "invalid YAML",
        ),
        (
            "no_image.yaml",
            GOOD_YAML.replace("m.pgm", "nothere.pgm"),
            "nothere.pgm",
        ),
    ];
    for (name, text, want) in yaml_cases {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        assert_refused(d, &p, want, &[]);
    }

    let mut truncated = good_pgm();
    truncated.truncate(truncated.len() - 3);
    let mut oversized = good_pgm();
    oversized.extend_from_slice(&[1, 2, 3]);
    let image_cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.pgm", truncated, "truncated"),
        ("oversized.pgm", oversized, "unexpected bytes"),
        (
            "huge.pgm",
            b"P5\n90000 90000\n255\n\x00".to_vec(),
            "too large",
        ),
        ("deep.pgm", b"P5\n1 1\n65535\n\x00\x00".to_vec(), "16-bit"),
        (
            "garbage.png",
            b"\x89PNG\r\n\x1a\nnot really a png".to_vec(),
            "cannot decode PNG",
        ),
        ("text.png", b"hello".to_vec(), "not a PNG"),
        ("empty.pgm", Vec::new(), "empty"),
    ];
    for (name, bytes, want) in image_cases {
        let p = d.join(name);
        std::fs::write(&p, &bytes).unwrap();
        assert_refused(d, &p, want, &[]);
        // The same image behind a YAML file.
        let y = d.join(format!("{name}.yaml"));
        std::fs::write(&y, GOOD_YAML.replace("m.pgm", name)).unwrap();
        assert_refused(d, &y, want, &[]);
    }

    let map_cases: Vec<(&str, &str, &str)> = vec![
        (
            "short.map",
            "type octile\nheight 3\nwidth 4\nmap\n....\n....\n",
            "line 6: header says height 3 but the file has only 2 map rows",
        ),
        (
            "wide.map",
            "type octile\nheight 2\nwidth 4\nmap\n....\n.....\n",
            "line 6: map row 1 has 5 characters but the header says width 4",
        ),
        (
            "nohdr.map",
            "height 2\nmap\n....\n",
            "line 2: header has no `type` line",
        ),
    ];
    for (name, text, want) in map_cases {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        assert_refused(d, &p, want, &[]);
    }

    // Missing file, unknown extension, bad options.
    assert_refused(d, &d.join("absent.yaml"), "No such file", &[]);
    let p = d.join("plan.bmp");
    std::fs::write(&p, b"BM").unwrap();
    assert_refused(d, &p, "unknown map format", &[]);
    let p = d.join("plain.pgm");
    std::fs::write(&p, good_pgm()).unwrap();
    let out = sweeper(&["map", "info", s(&p), "--resolution", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resolution"));
    let out = sweeper(&[
        "map",
        "inflate",
        s(&p),
        "--robot-radius",
        "-1",
        "-o",
        s(&d.join("o.png")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.join("o.png").exists());
    // Converting onto the input is refused (a YAML output writes <stem>.pgm).
    let before = std::fs::read(&p).unwrap();
    let out = sweeper(&["map", "convert", s(&p), s(&d.join("plain.yaml"))]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("overwrite the input"));
    assert_eq!(std::fs::read(&p).unwrap(), before);
    assert!(!d.join("plain.yaml").exists());
    let out = sweeper(&["map", "convert", s(&p), s(&d.join("o.txt"))]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.join("o.txt").exists());
}
