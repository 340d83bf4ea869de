//! Issue 26: real maps as a new user meets them — `flockform map`,
//! `validate MAP.yaml`, a map's YAML given as a scenario, and a run that
//! ends at its time limit saying so.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flockform"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("flockform starts")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn map_describes_a_real_map_suggests_a_routed_pair_and_draws_it() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("pics/bookstore.png");
    let o = run(&[
        "map",
        "scenarios/maps/bookstore.yaml",
        "--out",
        png.to_str().unwrap(),
    ]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}{out}", text(&o.stderr));
    for want in [
        "384 x 384 cells of 0.05 m",
        "extent: x [-10.00, 9.20] m, y [-10.00, 9.20] m",
        "cells: free ",
        "unknown cells are obstacles",
        "free regions: ",
        "its most open point",
        "the formation's route from A to B: ",
        "try: flockform run --map scenarios/maps/bookstore.yaml --start ",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
    // The shares add up to 100 %.
    let line = out.lines().find(|l| l.contains("cells: free")).unwrap();
    let shares: f64 = line
        .split('%')
        .filter_map(|p| p.split_whitespace().last()?.parse::<f64>().ok())
        .sum();
    assert!((shares - 100.0).abs() < 0.2, "{line}");
    let bytes = std::fs::read(&png).expect("the PNG is written");
    assert_eq!(&bytes[1..4], b"PNG");
    let svg = std::fs::read_to_string(png.with_extension("svg")).unwrap();
    assert!(svg.contains("id=\"grid\"") && svg.contains(">A<") && svg.contains(">B<"));
}

/// The TurtleBot3 arena is 5 m across with pillars 0.7 m apart: no point
/// has room for the default 15-agent formation (2.2 × 2.0 m) to start.
#[test]
fn map_with_no_room_for_the_formation_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("tb3.png");
    let o = run(&[
        "map",
        "scenarios/maps/tb3_sandbox.yaml",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("no point of the largest region has the 1.18 m from every wall"),
        "{out}"
    );
    assert!(png.exists());
    // `--out` must name a PNG.
    let o = run(&["map", "scenarios/maps/tb3_sandbox.yaml", "--out", "x.jpg"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains(".png"));
}

#[test]
fn validate_describes_a_map_yaml_instead_of_a_toml_error() {
    let o = run(&["validate", "scenarios/maps/small_house.yaml"]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(out.contains("500 x 500 cells of 0.05 m"), "{out}");
    assert!(out.contains("ok, a ROS map (not a scenario)"), "{out}");
    assert!(!text(&o.stderr).contains("TOML"));
    // A broken map is bad input naming the file and the fix.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    std::fs::write(
        &bad,
        "image: none.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    let o = run(&["validate", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("none.pgm") && err.contains("hint:"), "{err}");
}

#[test]
fn a_map_yaml_given_as_a_scenario_points_to_map() {
    let o = run(&["run", "scenarios/maps/hall.yaml"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("a map's YAML file") && err.contains("--map scenarios/maps/hall.yaml"),
        "{err}"
    );
}

#[test]
fn a_run_cut_by_its_time_limit_says_how_many_still_moved() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(repo().join("scenarios/open-field.toml")).unwrap();
    assert!(src.contains("time_limit = 400.0"));
    let file = dir.path().join("short.toml");
    std::fs::write(&file, src.replace("time_limit = 400.0", "time_limit = 5.0")).unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "run",
        file.to_str().unwrap(),
        "--outputs",
        "summary",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("time limit reached with 15 agents still moving"),
        "{err}"
    );
    assert!(text(&o.stdout).contains("time limit reached with 15 agents still moving"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["stop_reason"], "time-limit");
    assert_eq!(s["still_moving_at_limit"], 15);
    assert_eq!(s["time_limit_s"], 5.0);
}

/// `compare --map M --pairs N`: N pairs drawn from the seeds, every
/// method on each, each pair recorded; the same command draws the same
/// pairs, and `plan.toml` is a sweep plan drawing them again.
#[test]
fn compare_on_a_map_draws_pairs_from_the_seeds_and_runs_every_method() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let args = [
        "compare",
        "--map",
        "scenarios/maps/hall.yaml",
        "--pairs",
        "2",
        "--pair-distance",
        "6",
        "--methods",
        "orca,mdrrf-ls",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = run(&args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("runs.json")).unwrap()).unwrap();
    let rows = runs.as_array().expect("runs.json is a list");
    assert_eq!(rows.len(), 4, "2 pairs × 2 methods: {runs}");
    let pair = |r: &serde_json::Value| -> Vec<f64> {
        ["start_x", "start_y", "goal_x", "goal_y"]
            .iter()
            .map(|k| {
                let v = &r["params"][k];
                v.as_f64()
                    .or_else(|| v.as_str().and_then(|s| s.parse().ok()))
                    .unwrap_or_else(|| panic!("params.{k} in {r}"))
            })
            .collect()
    };
    let (a, b) = (pair(&rows[0]), pair(&rows[1]));
    assert_ne!(a, b, "two seeds, two pairs");
    for p in [&a, &b] {
        assert!((p[0] - p[2]).hypot(p[1] - p[3]) >= 6.0 - 1e-3, "{p:?}");
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(
        table.contains("start/goal pairs drawn on the map"),
        "{table}"
    );
    let plan = std::fs::read_to_string(out.join("plan.toml")).unwrap();
    assert!(
        plan.contains("pairs") && plan.contains("hall.yaml"),
        "{plan}"
    );
    // A sweep of that plan draws the same pairs.
    let swept = dir.path().join("sweep");
    let o = run(&[
        "sweep",
        out.join("plan.toml").to_str().unwrap(),
        "--out",
        swept.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(swept.join("runs.csv")).unwrap();
    let cell = format!("{:.3}", a[0]);
    assert!(csv.contains(&cell), "{cell} not in\n{csv}");
}
