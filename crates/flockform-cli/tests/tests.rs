//! End-to-end tests of the `flockform` binary, run as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flockform"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(args: &[&str]) -> Output {
    bin()
        .args(args)
        .current_dir(repo())
        .output()
        .expect("flockform starts")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every malformed fixture exits 2 with a message naming the file, a line,
/// the problem and a hint; none panics.
#[test]
fn malformed_scenarios_exit_2_with_place_and_hint() {
    // (fixture, text the message must contain, line it must name)
    let cases: &[(&str, &str, Option<usize>)] = &[
        ("syntax-error.toml", "extra `=`", Some(4)),
        (
            "unknown-field.toml",
            "unknown field `speed_of_light`",
            Some(5),
        ),
        (
            "wrong-type.toml",
            "invalid type: string \"fifteen\"",
            Some(4),
        ),
        (
            "negative-radius.toml",
            "world.obstacles[0].radius",
            Some(19),
        ),
        (
            "start-inside-wall.toml",
            "would start inside an obstacle",
            Some(11),
        ),
        (
            "goal-outside-world.toml",
            "the goal lies outside the world",
            Some(14),
        ),
        ("nan-dt.toml", "must be a finite number, got NaN", Some(2)),
        ("nan-start.toml", "is not finite", Some(11)),
        ("missing-world.toml", "missing field `world`", None),
        ("empty.toml", "missing field `world`", None),
        ("unknown-method.toml", "unknown method `teleport`", Some(17)),
        ("polygon-two-points.toml", "at least 3 points", Some(18)),
        (
            "world-inverted.toml",
            "max corner is not above and right",
            Some(8),
        ),
        (
            "agent-slower-than-formation.toml",
            "below the formation speed",
            Some(19),
        ),
        (
            "unknown-obstacle-kind.toml",
            "unknown variant `blob`",
            Some(17),
        ),
        (
            "polygon-bow-tie.toml",
            "the polygon crosses itself",
            Some(18),
        ),
        ("wall-zero-length.toml", "it has no length", Some(18)),
        (
            "three-coordinates.toml",
            "`world.min`: has 3 numbers",
            Some(8),
        ),
        (
            "later-obstacle-three-numbers.toml",
            "invalid length 3, expected 2",
            Some(16),
        ),
        (
            "robot-bad-noise.toml",
            "`robot.a_max`: -0.5 is out of range",
            Some(17),
        ),
        (
            "robot-bad-noise.toml",
            "`robot.range_dropout`: 1 is out of range",
            Some(18),
        ),
    ];
    assert!(cases.len() >= 10);
    for (file, needle, line) in cases {
        let path = format!("scenarios/bad/{file}");
        for cmd in ["validate", "run"] {
            let o = run(&[cmd, &path]);
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(2),
                "{cmd} {file}: exit code; stderr:\n{err}"
            );
            assert!(!err.contains("panicked"), "{cmd} {file} panicked:\n{err}");
            assert!(
                err.contains(&path),
                "{cmd} {file}: message must name the file:\n{err}"
            );
            assert!(
                err.contains(needle),
                "{cmd} {file}: expected `{needle}` in:\n{err}"
            );
            assert!(
                err.contains("hint:"),
                "{cmd} {file}: expected a hint in:\n{err}"
            );
            if let Some(l) = line {
                assert!(
                    err.contains(&format!("{path}:{l}:")),
                    "{cmd} {file}: expected line {l} in:\n{err}"
                );
            }
        }
    }
}

#[test]
fn every_problem_is_reported_at_once() {
    let o = run(&["validate", "scenarios/bad/many-problems.toml"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2));
    for needle in [
        "`time_limit`",
        "`robot.body_a`",
        "`robot.rays`",
        "`planner.k_g`",
        "4 problems found",
    ] {
        assert!(err.contains(needle), "expected `{needle}` in:\n{err}");
    }
}

#[test]
fn bad_command_line_input_exits_2() {
    for args in [
        &["run", "no-such-builtin"][..],
        &["run", "missing/file.toml"],
        &["run", "--agents", "0"],
        &["run", "--agents", "5000"],
        &["run", "--method", "warp-drive"],
        &["run", "--seed", "-3"],
        &["scenarios", "show", "atlantis"],
        &["frobnicate"],
    ] {
        let o = run(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // Counts a user gives have documented upper bounds, checked before any
    // work starts.
    let many: String = (0..49).map(|t| t.to_string()).collect::<Vec<_>>().join(",");
    for (args, needle) in [
        (
            &["run", "corridor", "--threads", "1000000", "--no-render"][..],
            "1–1024",
        ),
        (
            &["run", "corridor", "--threads", "0", "--no-render"],
            "1–1024",
        ),
        (&["run", "corridor", "--gif-width", "8192"], "16–4096"),
        (
            &["compare", "corridor", "--robot", "hovercraft"],
            "use `ideal`, `wheeled` or `noisy`",
        ),
        (
            &["render", "out/none", "--times", many.as_str()],
            "at most 48",
        ),
        (
            &["bench", "corridor", "--steps", "1000000000000"],
            "1–1000000",
        ),
    ] {
        let o = run(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in {err}"
        );
    }
}

#[test]
fn builtins_are_listed_and_shown_as_valid_toml() {
    let o = run(&["scenarios"]);
    assert!(o.status.success());
    let list = String::from_utf8_lossy(&o.stdout);
    assert!(
        list.contains("open-field") && list.contains("corridor"),
        "{list}"
    );
    let dir = tempfile::tempdir().unwrap();
    for name in ["open-field", "corridor"] {
        let o = run(&["scenarios", "show", name]);
        assert!(o.status.success());
        let f = dir.path().join(format!("{name}.toml"));
        std::fs::write(&f, &o.stdout).unwrap();
        let v = run(&["validate", f.to_str().unwrap()]);
        assert!(v.status.success(), "{}", stderr(&v));
    }
}

/// An open-field run brings all 15 agents home without collisions and
/// writes the promised files; a second run writes a byte-identical
/// trajectory. (The default scenario is the tunnel; see below.)
#[test]
fn open_field_run_arrives_and_is_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    let o = run(&["run", "open-field", "--out", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "method",
        "seed",
        "agents",
        "arrived",
        "agent_agent_collisions",
        "agent_obstacle_collisions",
        "time_to_goal_s",
        "sim_time_s",
        "steps",
        "timings",
    ] {
        assert!(
            summary.get(key).is_some(),
            "summary.json lacks {key}: {summary}"
        );
    }
    assert!(summary["timings"]["wall_time_s"].as_f64().unwrap() > 0.0);
    assert_eq!(summary["agents"], 15);
    // Per agent: arrival times (null: lost) and the lost agents' causes.
    let times = summary["arrival_times_s"].as_array().unwrap();
    assert_eq!(times.len(), 15);
    let lost = summary["lost_agents"].as_array().unwrap();
    assert_eq!(lost.len(), times.iter().filter(|t| t.is_null()).count());
    assert_eq!(summary["metrics"]["lost"], lost.len());
    assert_eq!(
        summary["method"], "mdrrf-ls",
        "the default method is the paper's LS-fit MDRRF"
    );
    assert!(
        summary["agent_steps_outside_boundary"].as_u64().is_some(),
        "{summary}"
    );
    assert!(
        summary["max_outside_at_once"].as_u64().is_some(),
        "{summary}"
    );
    // Boundary exits (docs/METRICS.md); LS has no samples to slip between.
    assert!(summary["metrics"]["boundary_exits"].as_u64().is_some());
    assert!(summary["metrics"]["exits_between_samples"].is_null());
    assert_eq!(summary["arrived"], 15, "{summary}");
    assert_eq!(summary["agent_agent_collisions"], 0, "{summary}");
    assert_eq!(summary["agent_obstacle_collisions"], 0, "{summary}");
    assert!(summary["time_to_goal_s"].as_f64().is_some());
    let traj = std::fs::read(a.join("trajectory.csv")).unwrap();
    let header = traj.split(|&c| c == b'\n').next().unwrap();
    assert_eq!(header, b"t,agent,group,x,y,heading,v,omega");
    let rows = traj.iter().filter(|&&c| c == b'\n').count() - 1;
    assert_eq!(rows as u64, 15 * (summary["steps"].as_u64().unwrap() + 1));

    let o = run(&[
        "run",
        "open-field",
        "--out",
        b.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    assert!(o.status.success());
    assert!(
        traj == std::fs::read(b.join("trajectory.csv")).unwrap(),
        "trajectory.csv differs between two runs"
    );
}

#[test]
fn overrides_change_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "run",
        "open-field",
        "--agents",
        "4",
        "--seed",
        "9",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["agents"], 4);
    assert_eq!(s["seed"], 9);
    assert_eq!(s["arrived"], 4, "{s}");
}

/// `run` draws by default and names the picture and the replay; `render`
/// redraws a run folder; a folder that is not a run is bad input.
#[test]
fn run_draws_pictures_and_render_redraws_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = run(&[
        "run",
        "open-field",
        "--agents",
        "5",
        "--out",
        out.to_str().unwrap(),
        "--no-gif",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("sheet.png") && text.contains("replay.html"),
        "{text}"
    );
    let png = std::fs::read(out.join("sheet.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::remove_file(out.join("sheet.png")).unwrap();
    let o = run(&[
        "render",
        out.to_str().unwrap(),
        "--times",
        "0,10,20",
        "--no-gif",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("sheet.png").exists());
    let svg = std::fs::read_to_string(out.join("sheet.svg")).unwrap();
    assert!(svg.contains("t = 10.0 s"), "panel captions follow --times");

    // A time after the run's end is bad input, not a mislabelled panel.
    let o = run(&[
        "render",
        out.to_str().unwrap(),
        "--times",
        "0,9999",
        "--no-gif",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("after the end of the run"),
        "{}",
        stderr(&o)
    );
    // Re-running into the folder without drawing leaves no stale pictures.
    let o = run(&[
        "run",
        "open-field",
        "--agents",
        "4",
        "--no-render",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(!out.join("sheet.png").exists() && !out.join("replay.html").exists());
    assert!(out.join("summary.json").exists());
    // --out naming a file is bad input.
    let o = run(&[
        "run",
        "open-field",
        "--agents",
        "2",
        "--out",
        out.join("summary.json").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));

    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = run(&["render", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("scenario.toml"));
    std::fs::write(
        empty.join("scenario.toml"),
        std::fs::read(out.join("scenario.toml")).unwrap(),
    )
    .unwrap();
    std::fs::write(empty.join("recording.jsonl"), "{ not json").unwrap();
    let o = run(&["render", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("recording.jsonl:1:"), "{}", stderr(&o));
    // A recording cut short (an interrupted run) says so.
    let text = std::fs::read_to_string(out.join("recording.jsonl")).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    std::fs::write(
        empty.join("recording.jsonl"),
        cut[..cut.len() - 1].join("\n"),
    )
    .unwrap();
    let o = run(&["render", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("closing line"), "{}", stderr(&o));
    // An older run folder (one recording.json object) still renders.
    let rec =
        flockform::output::recording::RecordingFile::load(&out.join("recording.jsonl")).unwrap();
    std::fs::remove_file(empty.join("recording.jsonl")).unwrap();
    std::fs::write(
        empty.join("recording.json"),
        serde_json::to_string(&rec).unwrap(),
    )
    .unwrap();
    let o = run(&["render", empty.to_str().unwrap(), "--outputs", "sheet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(empty.join("sheet.png").exists() && !empty.join("run.gif").exists());
    std::fs::write(empty.join("recording.json"), "{ not json").unwrap();
    let o = run(&["render", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("recording.json:1:"), "{}", stderr(&o));
}

/// The default run is the tunnel (15 agents, about 3,600 steps); it writes
/// at most 5 MB in all, and every file it promises.
#[test]
fn default_run_is_the_tunnel_and_writes_at_most_5_mb() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&["run", "--out", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(dir.path());
    assert_eq!(s["scenario"], "tunnel", "{s}");
    assert_eq!(s["agents"], 15, "{s}");
    let toml = std::fs::read_to_string(dir.path().join("scenario.toml")).unwrap();
    assert!(toml.contains("kind = \"polygon\""), "{toml}");
    let mut total = 0;
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let e = e.unwrap();
        total += e.metadata().unwrap().len();
        names.push(e.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    assert!(total <= 5_000_000, "{total} bytes: {names:?}");
    for f in [
        "trajectory.csv",
        "timeseries.csv",
        "recording.jsonl",
        "summary.json",
        "events.json",
        "scenario.toml",
        "sheet.png",
        "sheet.svg",
        "snapshot.png",
        "run.gif",
        "replay.html",
        "plot_order.svg",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing: {names:?}");
    }
    assert_eq!(names.len(), 20, "{names:?}");
    // Numbers at their precision: no position with more than 4 decimals.
    let traj = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let row = traj.lines().nth(500).unwrap();
    let x = row.split(',').nth(3).unwrap();
    assert!(x.split_once('.').is_none_or(|(_, d)| d.len() <= 4), "{row}");
}

/// `--outputs` writes what it names (and summary.json and scenario.toml
/// always); pictures without the recording leave no recording behind; a
/// name it does not know is bad input; `render --outputs` redraws a subset.
#[test]
fn outputs_choose_what_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let files = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let out = dir.path().join("a");
    let args = |list: &str| {
        [
            "run",
            "open-field",
            "--agents",
            "3",
            "--outputs",
            list,
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect::<Vec<_>>()
    };
    let go = |list: &str| {
        let a = args(list);
        run(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = go("summary");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files(&out), ["scenario.toml", "summary.json"]);
    let o = go("trajectory,sheet");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files(&out),
        [
            "scenario.toml",
            "sheet.png",
            "sheet.svg",
            "summary.json",
            "trajectory.csv"
        ]
    );
    let o = go("recording,replay,gif");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files(&out),
        [
            "recording.jsonl",
            "replay.html",
            "run.gif",
            "scenario.toml",
            "summary.json"
        ]
    );
    // Redraw a subset from the folder.
    let o = run(&[
        "render",
        out.to_str().unwrap(),
        "--outputs",
        "snapshot,plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f = files(&out);
    assert!(f.contains(&"snapshot.png".to_string()) && f.contains(&"plot_order.svg".to_string()));
    assert!(!f.contains(&"sheet.png".to_string()), "{f:?}");
    for (cmd, list) in [("run", "trajectory,movie"), ("render", "trajectory")] {
        let o = if cmd == "run" {
            go(list)
        } else {
            run(&["render", out.to_str().unwrap(), "--outputs", list])
        };
        assert_eq!(o.status.code(), Some(2), "{cmd} {list}: {}", stderr(&o));
        assert!(stderr(&o).contains("is not an output") && stderr(&o).contains("hint:"));
    }
}

/// Runs `compare corridor ARGS --out OUT`, asserts it succeeded, and returns
/// its printed table and `runs.json`.
fn compare_corridor(out: &Path, args: &[&str]) -> (String, serde_json::Value) {
    let out_s = out.to_str().unwrap();
    let o = run(&[&["compare", "corridor"], args, &["--out", out_s]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let runs =
        serde_json::from_str(&std::fs::read_to_string(out.join("runs.json")).unwrap()).unwrap();
    (String::from_utf8_lossy(&o.stdout).into_owned(), runs)
}

/// `compare` runs every method on every seed, prints a Markdown table and
/// writes CSV/JSON and bar charts; its numbers match single runs.
#[test]
fn compare_tabulates_methods_over_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let (md, runs) = compare_corridor(&out, &["--methods", "frf,mdrrf-ls", "--seeds", "2"]);
    assert!(md.contains("| metric | frf | mdrrf-ls |"), "{md}");
    assert!(md.contains("| arrival fraction |"), "{md}");
    let runs = runs.as_array().unwrap();
    assert_eq!(runs.len(), 4);
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(out.join("bar_arrival_fraction.png").exists());
    // Cells carry a bootstrap CI; paired tests against the first method.
    assert!(md.contains("| lost (not arrived) |"), "{md}");
    assert!(md.contains("| arrival fraction | "), "{md}");
    assert!(md.contains("Wilcoxon p"), "{md}");
    assert!(
        md.contains("| arrival fraction | mdrrf-ls − frf | 2 |"),
        "{md}"
    );
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("Wilcoxon p"));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.starts_with("metric,method,mean,std,n,of,ci_lo,ci_hi\n"));
    let paired = std::fs::read_to_string(out.join("paired.csv")).unwrap();
    assert!(
        paired.starts_with("metric,method,reference,pairs,"),
        "{paired}"
    );
    assert_eq!(
        paired.lines().count(),
        1 + flockform::experiment::PAIRED_METRICS.len()
    );
    assert!(out.join("paired.json").exists());
    // The same (method, seed) run alone gives the same final poses.
    let single = dir.path().join("single");
    let o = run(&[
        "run",
        "corridor",
        "--method",
        "mdrrf-ls",
        "--seed",
        "2",
        "--no-render",
        "--out",
        single.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(single.join("summary.json")).unwrap())
            .unwrap();
    let r = runs
        .iter()
        .find(|r| r["method"] == "mdrrf-ls" && r["seed"] == 2)
        .unwrap();
    assert_eq!(r["state_hash"], s["state_hash"]);
    assert_eq!(r["metrics"]["arrived_at_end"], s["arrived"]);

    let o = run(&["compare", "corridor", "--methods", "frf,teleport"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown method `teleport`"));
}

/// `compare --speeds matched` runs every method at the first method's
/// speeds: FRF's run is the run of a scenario that sets FRF to those speeds.
#[test]
fn compare_speeds_matched_runs_every_method_at_one_pair() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let (md, runs) = compare_corridor(
        &out,
        &[
            "--methods",
            "mdrrf-ls,frf",
            "--seeds",
            "1",
            "--speeds",
            "matched",
        ],
    );
    assert!(md.contains("v_f = 0.11 m/s, v_a = 0.117 m/s"), "{md}");
    let frf = runs
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["method"] == "frf")
        .unwrap()
        .clone();
    let o = run(&["scenarios", "show", "corridor"]);
    let text = String::from_utf8_lossy(&o.stdout).replace(
        "[method]\nname = \"mdrrf-ls\"",
        "[method]\nname = \"frf\"\nformation_speed = 0.11\nagent_speed = 0.117",
    );
    assert!(text.contains("formation_speed = 0.11"));
    let file = dir.path().join("frf-fast.toml");
    std::fs::write(&file, text).unwrap();
    let single = dir.path().join("single");
    let o = run(&[
        "run",
        file.to_str().unwrap(),
        "--seed",
        "1",
        "--no-render",
        "--out",
        single.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(frf["state_hash"], summary(&single)["state_hash"]);
    // Each method's own speeds differ from that run.
    let (_, own) = compare_corridor(
        &dir.path().join("cmp2"),
        &["--methods", "frf", "--seeds", "1"],
    );
    assert_ne!(own[0]["state_hash"], frf["state_hash"]);
    let o = run(&["compare", "corridor", "--speeds", "fast"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("VF,VA"), "{}", stderr(&o));
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// open-field (4 agents) with `extra` appended, written to `dir/name`.
fn open_field_file(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/open-field.toml")).unwrap();
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!("{}{extra}", text.replace("agents = 15\n", "agents = 4\n")),
    )
    .unwrap();
    path
}

/// A run's own scenario.toml validates without a warning: the empty
/// deprecated `method.mdrrf.waypoints = []` it holds guides nothing.
#[test]
fn a_runs_scenario_toml_validates_without_deprecation_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = run(&[
        "run",
        "u-gap",
        "--outputs",
        "summary",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let file = out.join("scenario.toml");
    let o = run(&["validate", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("deprecated"), "{}", stderr(&o));
}

/// The deprecated `method.mdrrf.waypoints` still runs (exit 0) with a
/// warning on stderr naming the file, the line and the new key, and gives
/// the run of `[guidance] waypoints`; both keys are bad input naming both.
#[test]
fn old_waypoints_key_warns_and_runs_like_guidance_waypoints() {
    let dir = tempfile::tempdir().unwrap();
    let old = open_field_file(
        dir.path(),
        "old.toml",
        "\n[method.mdrrf]\nwaypoints = [[4.5, 1.5]]\n",
    );
    let new = open_field_file(
        dir.path(),
        "new.toml",
        "\n[guidance]\nwaypoints = [[4.5, 1.5]]\n",
    );
    let line = std::fs::read_to_string(&old)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("waypoints"))
        .unwrap()
        + 1;
    let warning = format!("{}:{line}:1: warning: ", old.display());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = run(&[
        "run",
        old.to_str().unwrap(),
        "--outputs",
        "summary",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(&warning), "{e}");
    assert!(e.contains("`method.mdrrf.waypoints` is deprecated"), "{e}");
    assert!(e.contains("`[guidance] waypoints`"), "{e}");
    let o = run(&[
        "run",
        new.to_str().unwrap(),
        "--outputs",
        "summary",
        "--out",
        b.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let (sa, sb) = (summary(&a), summary(&b));
    assert!(sa["state_hash"].is_string(), "{sa}");
    assert_eq!(sa["state_hash"], sb["state_hash"]);
    assert_eq!(sa["arrived"], 4, "{sa}");

    // `validate` warns too.
    let o = run(&["validate", old.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains(&warning), "{}", stderr(&o));

    let both = open_field_file(
        dir.path(),
        "both.toml",
        "\n[method.mdrrf]\nwaypoints = [[4.5, 1.5]]\n\n[guidance]\nwaypoints = [[4.5, 1.5]]\n",
    );
    let c = dir.path().join("c");
    let c = c.to_str().unwrap();
    for args in [
        vec![
            "run",
            both.to_str().unwrap(),
            "--outputs",
            "summary",
            "--out",
            c,
        ],
        vec!["validate", both.to_str().unwrap()],
    ] {
        let cmd = args[0];
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(&format!("{}:{line}:1: ", both.display())),
            "{cmd}: {e}"
        );
        assert!(
            e.contains("guidance.waypoints") && e.contains("method.mdrrf.waypoints"),
            "{cmd}: {e}"
        );
        assert!(e.contains("hint: keep one list"), "{cmd}: {e}");
    }
    // `compare` warns too (once, however many seeds and methods).
    let c = dir.path().join("c");
    let o = run(&[
        "compare",
        old.to_str().unwrap(),
        "--methods",
        "mdrrf-ls,frf",
        "--seeds",
        "2",
        "--out",
        c.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.matches("warning: ").count(), 1, "{e}");
    assert!(e.contains("[guidance] waypoints"), "{e}");
}

/// `flockform run` without a scenario runs the tunnel generator.
#[test]
fn scenarios_lists_every_builtin_with_parameters() {
    let o = run(&["scenarios"]);
    assert!(o.status.success());
    let list = String::from_utf8_lossy(&o.stdout);
    let first = list.lines().next().unwrap();
    assert!(
        first.starts_with("tunnel") && first.ends_with("(default)"),
        "{list}"
    );
    for name in [
        "tunnel",
        "u-gap",
        "zigzag",
        "forest",
        "bottleneck",
        "open-field",
        "corridor",
    ] {
        assert!(
            list.lines().any(|l| l.starts_with(name)),
            "{name} missing:\n{list}"
        );
    }
    for param in [
        "narrow_width",
        "cup_width",
        "bend_deg",
        "density",
        "gap_width",
        "bends",
    ] {
        assert!(list.contains(param), "{param} missing:\n{list}");
    }
}

/// `scenarios show` prints generated scenarios as TOML that validates and
/// runs as a file; parameters and the seed are applied.
#[test]
fn generated_scenarios_show_as_valid_toml() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["scenarios", "show", "tunnel"][..],
        &["scenarios", "show", "u-gap"],
        &["scenarios", "show", "zigzag", "--param", "bends=2"],
        &["scenarios", "show", "forest", "--seed", "5"],
        &[
            "scenarios",
            "show",
            "bottleneck",
            "--param",
            "gap_width=1.1",
        ],
    ] {
        let o = run(args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let f = dir.path().join(format!("{}.toml", args[2]));
        std::fs::write(&f, &o.stdout).unwrap();
        let v = run(&["validate", f.to_str().unwrap()]);
        assert!(v.status.success(), "{args:?}: {}", stderr(&v));
    }
    let show = |args: &[&str]| String::from_utf8(run(args).stdout).unwrap();
    let narrow = show(&[
        "scenarios",
        "show",
        "bottleneck",
        "--param",
        "gap_width=1.1",
    ]);
    assert!(narrow.contains("1.1 m gap"), "{narrow}");
    assert_ne!(
        show(&["scenarios", "show", "forest", "--seed", "5"]),
        show(&["scenarios", "show", "forest"])
    );
    assert_eq!(
        show(&["scenarios", "show", "forest", "--seed", "5"]),
        show(&["scenarios", "show", "forest", "--seed", "5"])
    );
}

#[test]
fn bad_parameters_exit_2_naming_them() {
    for (args, needles) in [
        (
            &["run", "u-gap", "--param", "nope=1"][..],
            &["nope", "cup_width", "side_depth"][..],
        ),
        (
            &["run", "bottleneck", "--param", "gap_width=abc"],
            &["gap_width", "abc", "number"],
        ),
        (
            &["run", "bottleneck", "--param", "gap_width=40"],
            &["gap_width", "range"],
        ),
        (
            &["run", "bottleneck", "--param", "gap_width"],
            &["NAME=VALUE"],
        ),
        (
            &["run", "open-field", "--param", "width=3"],
            &["width", "no parameters"],
        ),
        (
            &["run", "scenarios/corridor.toml", "--param", "width=3"],
            &["width"],
        ),
        (
            &["scenarios", "show", "tunnel", "--param", "bend=30"],
            &["bend", "bend_deg"],
        ),
    ] {
        let o = run(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: expected `{n}` in:\n{err}");
        }
    }
}

/// A parameter given on the command line changes the run's scenario.
#[test]
fn run_applies_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "run",
        "bottleneck",
        "--param",
        "gap_width=2.5",
        "--param",
        "wall-distance=3",
        "--agents",
        "2",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let toml = std::fs::read_to_string(dir.path().join("scenario.toml")).unwrap();
    assert!(
        toml.contains("2.5 m gap") && toml.contains("center = [3.0,"),
        "{toml}"
    );
}

/// The scenario file shown in the README is valid as printed.
#[test]
fn readme_scenario_example_validates() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let start = readme
        .find("name = \"pillar\"")
        .expect("README has the example");
    let end = start + readme[start..].find("```").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("pillar.toml");
    std::fs::write(&f, &readme[start..end]).unwrap();
    let o = run(&["validate", f.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// The replay page of a real run, opened in headless Chromium at t = 10 s,
/// draws every agent where `trajectory.csv` has it at that time, and the page
/// logs no errors.
#[test]
fn replay_of_a_real_run_matches_its_trajectory_in_chromium() {
    let bin = std::env::var("FLOCKFORM_CHROMIUM")
        .ok()
        .filter(|p| !p.is_empty() && p != "1")
        .or_else(|| {
            Path::new("/usr/bin/chromium")
                .exists()
                .then(|| "/usr/bin/chromium".into())
        });
    let Some(bin) = bin else {
        assert!(
            std::env::var_os("FLOCKFORM_REQUIRE_CHROMIUM").is_none(),
            "Chromium required but missing"
        );
        println!("note: skipping (no Chromium)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = run(&[
        "run",
        "corridor",
        "--agents",
        "6",
        "--no-gif",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let url = format!("file://{}?t=10&test=1", out.join("replay.html").display());
    let page = Command::new(&bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--no-first-run",
            "--virtual-time-budget=4000",
            "--dump-dom",
        ])
        .arg(format!(
            "--user-data-dir={}",
            dir.path().join("profile").display()
        ))
        .arg(&url)
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&page.stdout);
    let tag = "<pre id=\"test-output\">";
    let body = &dom[dom.find(tag).expect("test output in the page") + tag.len()..];
    let body = body[..body.find("</pre>").unwrap()]
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    let v: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(v["errors"].as_array().unwrap().len(), 0, "{}", v["errors"]);
    let t = v["t"].as_f64().unwrap();
    assert!((t - 10.0).abs() < 1e-6, "page time {t}");
    // The trajectory rows at t = 10 s.
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .filter(|r| (r[0] - 10.0).abs() < 1e-9)
        .collect();
    assert_eq!(rows.len(), 6);
    let drawn = v["agents"].as_array().unwrap();
    assert_eq!(drawn.len(), 6);
    for d in drawn {
        let id = d["id"].as_u64().unwrap() as usize;
        let r = rows.iter().find(|r| r[1] as usize == id).unwrap();
        let (x, y) = (d["x"].as_f64().unwrap(), d["y"].as_f64().unwrap());
        assert!(
            (x - r[3]).abs() < 1e-3 && (y - r[4]).abs() < 1e-3,
            "agent {id}: drawn ({x}, {y}), csv ({}, {})",
            r[3],
            r[4]
        );
    }
}

/// `compare --randomize` draws the generator's parameters from each seed
/// (fixing those given with --param), records them per run, and records a
/// draw the generator refuses instead of aborting; on a file it is bad input.
#[test]
fn compare_randomize_records_draws_and_refusals() {
    use flockform::scenario::generators;
    // Refused exactly when the drawn cup_width is not above 2 * cup_wall.
    let fixed: Vec<(String, String)> = [
        ("cup_wall", "0.3"),
        ("cup_depth", "2"),
        ("width", "8"),
        ("side_width", "0"),
        ("cup_distance", "2"),
        ("exit_length", "1"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let g = generators::generator("u-gap").unwrap();
    let refused = |seed: u64| {
        g.generate(&g.random_params_fixing(seed, &fixed), seed)
            .is_err()
    };
    let first = (1..200u64)
        .find(|&s| refused(s) && !refused(s + 1))
        .expect("a refused draw followed by an accepted one");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rnd");
    let mut args: Vec<String> = [
        "compare",
        "u-gap",
        "--randomize",
        "--methods",
        "frf",
        "--seeds",
        "2",
        "--first-seed",
        &first.to_string(),
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (k, v) in &fixed {
        args.push("--param".into());
        args.push(format!("{k}={v}"));
    }
    let o = bin().args(&args).current_dir(repo()).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(md.contains("1 of 2 draws refused"), "{md}");
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..4], ["method", "seed", "status", "state_hash"]);
    assert!(header.contains(&"param.cup_width") && header.contains(&"param.side"));
    assert_eq!(header.last(), Some(&"reason"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert!(
        rows[0].starts_with(&format!("frf,{},ok,", first + 1)),
        "{csv}"
    );
    assert!(rows[1].starts_with(&format!(",{first},refused,")), "{csv}");
    assert!(rows[1].contains("`cup_wall` and `cup_width`"), "{csv}");
    let col = header.iter().position(|h| *h == "param.cup_wall").unwrap();
    assert_eq!(rows[0].split(',').nth(col), Some("0.3"));
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("runs.json")).unwrap()).unwrap();
    let runs = runs.as_array().unwrap();
    assert_eq!(runs[0]["status"], "ok");
    assert_eq!(runs[0]["params"]["width"], "8");
    assert_eq!(runs[1]["status"], "refused");

    // A scenario file has no parameters to draw.
    let o = run(&["compare", "corridor", "--randomize", "--seeds", "1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a generator"), "{}", stderr(&o));
    // A bad fixed parameter is bad input, not a refused draw.
    let o = run(&["compare", "u-gap", "--randomize", "--param", "width=99"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("out of range"), "{}", stderr(&o));
}

/// `run --perturb` writes the perturbed scene it ran; out of range is bad input.
#[test]
fn run_perturb_writes_the_perturbed_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = |args: &[&str], name: &str| {
        let out = dir.path().join(name);
        let mut a = vec!["run", "corridor", "--seed", "3", "--no-render", "--out"];
        a.push(out.to_str().unwrap());
        a.extend_from_slice(args);
        let o = run(&a);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(out.join("scenario.toml")).unwrap()
    };
    let plain = scene(&[], "plain");
    let p = scene(&["--perturb", "0.1"], "p");
    assert_ne!(plain, p);
    assert!(p.contains("perturbed by up to 0.1 m (seed 3)"), "{p}");
    assert!(
        !p.contains("\nperturb ="),
        "the written scene is already perturbed"
    );
    for bad in ["0.9", "-0.1"] {
        for sc in ["corridor", "tunnel"] {
            let o = run(&["run", sc, &format!("--perturb={bad}"), "--no-render"]);
            assert_eq!(o.status.code(), Some(2), "{sc} {bad}");
            assert!(stderr(&o).contains("perturb"), "{}", stderr(&o));
        }
    }
}

/// What is not a regular scenario file is refused at once with exit 2 and
/// the reason: a device that never ends, a FIFO nobody writes, a symlink
/// loop, a folder, a file over the size limit.
#[test]
fn non_regular_and_oversized_inputs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(flockform::scenario::MAX_SCENARIO_BYTES + 1)
        .unwrap();
    let (a, b) = (dir.path().join("a.toml"), dir.path().join("b.toml"));
    std::os::unix::fs::symlink(&b, &a).unwrap();
    std::os::unix::fs::symlink(&a, &b).unwrap();
    let fifo = dir.path().join("pipe.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let mut cases = vec![
        ("/dev/zero".to_string(), "not a regular file"),
        (big.display().to_string(), "limit"),
        (a.display().to_string(), "symbolic links"),
        (dir.path().display().to_string(), "folder"),
    ];
    if made {
        cases.push((fifo.display().to_string(), "not a regular file"));
    }
    for (path, needle) in cases {
        for cmd in ["validate", "run"] {
            let o = run(&[cmd, &path, "--no-render"][..if cmd == "run" { 3 } else { 2 }]);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{cmd} {path}: {err}");
            assert!(
                err.contains(needle),
                "{cmd} {path}: expected `{needle}` in {err}"
            );
            assert!(err.contains(&path), "{cmd} {path}: {err}");
        }
    }
}

/// Output folders the user can fix are exit 2 with the path and a hint, and
/// a scenario's name cannot lead its run folder out of `out/`.
#[test]
fn unusable_output_folders_and_escaping_names_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("afile");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("sub");
    let (under, file) = (under.to_str().unwrap(), file.to_str().unwrap());
    let compare = |out| {
        let base = ["compare", "corridor", "--methods", "frf", "--seeds", "1"];
        [&base[..], &["--out", out]].concat()
    };
    for (args, needle) in [
        (
            vec!["run", "corridor", "--no-render", "--out", under],
            "cannot create the output folder",
        ),
        (compare(under), "cannot create the output folder"),
        (compare(file), "names a file, not a folder"),
    ] {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle) && err.contains("hint:"),
            "{args:?}: {err}"
        );
    }
    let text = String::from_utf8(run(&["scenarios", "show", "corridor"]).stdout).unwrap();
    for bad in ["../../escape", "a/b", ".hidden", "", "back\\\\slash"] {
        let f = dir.path().join("named.toml");
        std::fs::write(
            &f,
            text.replacen("name = \"corridor\"", &format!("name = \"{bad}\""), 1),
        )
        .unwrap();
        let o = run(&["validate", f.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "name {bad:?}: {err}");
        assert!(
            err.contains("`name`") && err.contains("output folder"),
            "name {bad:?}: {err}"
        );
    }
    assert!(!dir.path().join("escape").exists());
}

/// A run writes into `OUT/.partial` and moves its files into `OUT` only
/// when everything succeeded, `summary.json` last and listing them: a
/// killed run leaves no `summary.json` (the folder does not look complete),
/// the next run clears what it left, and files the user put in `OUT` are
/// never touched, `plot_*` names included.
#[test]
fn run_folders_are_complete_or_visibly_not_and_keep_the_users_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    std::fs::create_dir(&out).unwrap();
    for mine in ["plot_mine.png", "notes.txt"] {
        std::fs::write(out.join(mine), "mine").unwrap();
    }
    let o = out.to_str().unwrap();
    // Killed part-way (a 32-agent open field runs for seconds).
    let mut child = bin()
        .args(["run", "open-field", "--agents", "32", "--out", o])
        .current_dir(repo())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let staged = out.join(".partial").join("trajectory.csv");
    let t0 = std::time::Instant::now();
    while !staged.exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(staged.exists(), "the run staged its files");
    assert!(
        !out.join("summary.json").exists(),
        "a killed run looks unfinished"
    );
    assert!(!out.join("trajectory.csv").exists());
    // The next run clears the staging folder and completes.
    let r = run(&[
        "run",
        "corridor",
        "--outputs",
        "summary,trajectory",
        "--out",
        o,
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    assert!(!out.join(".partial").exists());
    let s = summary(&out);
    let files: Vec<&str> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(files, ["scenario.toml", "trajectory.csv", "summary.json"]);
    // A run that writes less removes only the earlier run's files.
    let r = run(&["run", "corridor", "--outputs", "summary", "--out", o]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    assert!(!out.join("trajectory.csv").exists());
    for mine in ["plot_mine.png", "notes.txt"] {
        assert_eq!(std::fs::read_to_string(out.join(mine)).unwrap(), "mine");
    }
}

/// Records of runs.json without the compute-time fields (wall-clock
/// measurements, different in every process).
fn runs_without_timing(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("runs.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for r in v.as_array_mut().unwrap() {
        let m = r["metrics"].as_object_mut().unwrap();
        for k in ["step_mean_ms", "step_max_ms", "step_p95_ms"] {
            assert!(m.remove(k).is_some(), "{k} present");
        }
    }
    v
}

fn journal_lines(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .map(|t| t.matches('\n').count())
        .unwrap_or(0)
}

/// `compare` killed (SIGKILL) part-way, then stopped by Ctrl-C (SIGINT),
/// then started again, ends with the same records as an uninterrupted run,
/// and recomputes nothing it had finished.
#[test]
fn compare_killed_and_interrupted_resumes_to_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let args = |out: &Path| {
        vec![
            "compare".to_string(),
            "corridor".into(),
            "--methods".into(),
            "frf,mdrrf-ls".into(),
            "--seeds".into(),
            "6".into(),
            "--threads".into(),
            "1".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let o = bin().args(args(&a)).current_dir(repo()).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // 1 header + 12 records.
    assert_eq!(journal_lines(&a), 13);

    let spawn = || {
        bin()
            .args(args(&b))
            .current_dir(repo())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let wait_for = |lines: usize, child: &mut std::process::Child| {
        let t0 = std::time::Instant::now();
        while journal_lines(&b) < lines && t0.elapsed().as_secs() < 120 {
            assert!(child.try_wait().unwrap().is_none(), "still running");
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    };
    // Killed after two runs.
    let mut child = spawn();
    wait_for(3, &mut child);
    child.kill().unwrap();
    child.wait().unwrap();
    let after_kill = journal_lines(&b);
    assert!((3..13).contains(&after_kill), "{after_kill}");
    assert!(
        !b.join("table.md").exists(),
        "a killed comparison looks unfinished"
    );
    // Resumed, then Ctrl-C after one more run.
    let mut child = spawn();
    wait_for(after_kill + 1, &mut child);
    let int = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(int.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("resuming:") && err.contains("interrupted:"),
        "{err}"
    );
    assert!(err.contains("run the same command again"), "{err}");
    let after_int = journal_lines(&b);
    assert!(after_int > after_kill && after_int < 13, "{after_int}");
    // Finished.
    let o = bin().args(args(&b)).current_dir(repo()).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains(&format!(
            "resuming: {} of 12 runs already done",
            after_int - 1
        )),
        "{err}"
    );
    assert_eq!(journal_lines(&b), 13, "nothing recomputed");
    assert!(b.join("table.md").exists());
    assert_eq!(runs_without_timing(&a), runs_without_timing(&b));
    for f in ["runs.csv", "paired.csv"] {
        let strip = |d: &Path| {
            let t = std::fs::read_to_string(d.join(f)).unwrap();
            let head: Vec<&str> = t.lines().next().unwrap().split(',').collect();
            let keep: Vec<usize> = (0..head.len())
                .filter(|&i| !head[i].starts_with("step_"))
                .collect();
            t.lines()
                .map(|l| {
                    let c: Vec<&str> = l.split(',').collect();
                    keep.iter()
                        .map(|&i| c.get(i).copied().unwrap_or(""))
                        .collect::<Vec<_>>()
                        .join(",")
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(strip(&a), strip(&b), "{f}");
    }
    // Another comparison in the same folder is refused, not mixed in.
    let mut other = args(&b);
    other[3] = "frf".into();
    let o = bin().args(&other).current_dir(repo()).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("another comparison") && err.contains("hint:"),
        "{err}"
    );
}

/// Issue 12: a bad ROS map is bad input — exit 2, a message naming the
/// file at fault (the YAML file or its image), the place in it and a
/// hint, never a panic — for every way the issue lists.
#[test]
fn bad_maps_exit_2_naming_the_file_place_and_fix() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pgm = |w: usize, h: usize, px: &[u8]| {
        let mut b = format!("P5\n{w} {h}\n255\n").into_bytes();
        b.extend_from_slice(px);
        b
    };
    // 20 × 10 cells of 0.5 m, free but for a black wall column at x = 10.
    let mut walled = vec![255u8; 200];
    for y in 0..10 {
        walled[y * 20 + 10] = 0;
    }
    std::fs::write(d.join("free.pgm"), pgm(20, 10, &[255; 200])).unwrap();
    std::fs::write(d.join("walled.pgm"), pgm(20, 10, &walled)).unwrap();
    std::fs::write(d.join("short.pgm"), pgm(20, 10, &[255; 150])).unwrap();
    std::fs::write(d.join("huge.pgm"), b"P5\n60000 60000\n255\n").unwrap();
    std::fs::write(d.join("token.pgm"), b"P2\n2 1\n255\n255 white\n").unwrap();
    std::fs::write(d.join("photo.pgm"), b"\xff\xd8\xff\xe0 a JPEG").unwrap();
    std::fs::create_dir(d.join("folder.pgm")).unwrap();
    let ok = "resolution: 0.5\norigin: [0.0, 0.0, 0.0]\n";
    // (name, YAML text, start, goal, the file the message names, words it must hold)
    let cases: &[(&str, String, &str, &str, &str, &str)] = &[
        (
            "missing-image",
            format!("image: gone.pgm\n{ok}"),
            "2,2",
            "8,2",
            "gone.pgm",
            "no such map image",
        ),
        (
            "folder-image",
            format!("image: folder.pgm\n{ok}"),
            "2,2",
            "8,2",
            "folder.pgm",
            "is a folder",
        ),
        (
            "not-an-image",
            format!("image: photo.pgm\n{ok}"),
            "2,2",
            "8,2",
            "photo.pgm",
            "neither a PGM",
        ),
        (
            "truncated",
            format!("image: short.pgm\n{ok}"),
            "2,2",
            "8,2",
            "short.pgm",
            "truncated",
        ),
        (
            "oversized",
            format!("image: huge.pgm\n{ok}"),
            "2,2",
            "8,2",
            "huge.pgm",
            "over the limit",
        ),
        (
            "bad-token",
            format!("image: token.pgm\n{ok}"),
            "2,2",
            "8,2",
            "token.pgm",
            "line 4): bad token `white`",
        ),
        (
            "zero-res",
            "image: free.pgm\nresolution: 0\norigin: [0, 0, 0]\n".into(),
            "2,2",
            "8,2",
            "zero-res.yaml",
            "(line 2, key `resolution`)",
        ),
        (
            "neg-res",
            "image: free.pgm\nresolution: -1\norigin: [0, 0, 0]\n".into(),
            "2,2",
            "8,2",
            "neg-res.yaml",
            "out of range",
        ),
        (
            "thresh",
            format!("image: free.pgm\n{ok}occupied_thresh: 1.2\n"),
            "2,2",
            "8,2",
            "thresh.yaml",
            "outside [0, 1]",
        ),
        (
            "free-above",
            format!("image: free.pgm\n{ok}occupied_thresh: 0.3\nfree_thresh: 0.4\n"),
            "2,2",
            "8,2",
            "free-above.yaml",
            "is not below `occupied_thresh`",
        ),
        (
            "no-origin",
            "image: free.pgm\nresolution: 0.5\n".into(),
            "2,2",
            "8,2",
            "no-origin.yaml",
            "has no `origin`",
        ),
        (
            "not-yaml",
            "image: [free.pgm\n  resolution: : 0.5\n".into(),
            "2,2",
            "8,2",
            "not-yaml.yaml",
            "is not valid YAML",
        ),
        (
            "start-in-wall",
            format!("image: walled.pgm\n{ok}"),
            "5.2,2",
            "8,2",
            "start.position",
            "lies in an occupied cell of the map (cell 10, 4",
        ),
        (
            "goal-outside",
            format!("image: free.pgm\n{ok}"),
            "2,2",
            "12,2",
            "goal.position",
            "the goal lies outside the map",
        ),
        (
            "not-connected",
            format!("image: walled.pgm\n{ok}"),
            "2.5,2.5",
            "8,2.5",
            "goal.position",
            "the way is blocked near [4.",
        ),
    ];
    for (name, text, start, goal, file, needle) in cases {
        let y = d.join(format!("{name}.yaml"));
        std::fs::write(&y, text).unwrap();
        let o = run(&[
            "run",
            "--map",
            y.to_str().unwrap(),
            "--start",
            start,
            "--goal",
            goal,
            "--outputs",
            "summary",
            "--out",
            d.join("out").to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(err.contains(file), "{name}: must name {file}: {err}");
        assert!(
            err.contains(needle),
            "{name}: expected `{needle}` in: {err}"
        );
        assert!(err.contains("hint:"), "{name}: {err}");
    }
    assert!(!d.join("out").exists(), "nothing ran");
    // The same through a scenario file: the map's problem at its `map` line.
    let f = d.join("s.toml");
    std::fs::write(&f, "name = \"s\"\n\n[world]\nmap = \"zero-res.yaml\"\n\n[start]\nposition = [2.0, 2.0]\n\n[goal]\nposition = [8.0, 2.0]\n").unwrap();
    let o = run(&["validate", f.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("s.toml:4:")
            && err.contains("`world.map`")
            && err.contains("zero-res.yaml (line 2, key `resolution`)"),
        "{err}"
    );
    // --start/--goal on a scenario with [[groups]], or --map without --goal.
    let o = run(&["run", "scenarios/crossing.toml", "--start", "1,1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("[[groups]]"), "{}", stderr(&o));
    let free = d.join("free.yaml");
    std::fs::write(&free, format!("image: free.pgm\n{ok}")).unwrap();
    let o = run(&["run", "--map", free.to_str().unwrap(), "--start", "2,2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("needs both --start"), "{}", stderr(&o));
}

/// Issue 12: `run --map MAP.yaml --start --goal`, everything else
/// defaulted, runs the shipped rooms map through its doors, and the replay
/// page draws the map's cells.
#[test]
fn a_map_runs_from_a_start_and_a_goal_alone() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rooms");
    let o = run(&[
        "run",
        "--map",
        "scenarios/maps/rooms.yaml",
        "--start",
        "2.5,2.5",
        "--goal",
        "14.2,5.0",
        "--out",
        out.to_str().unwrap(),
        "--outputs",
        "summary,recording,replay",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["arrived"].as_u64().unwrap() >= 14, "{s}");
    assert_eq!(s["agent_obstacle_collisions"], 0);
    assert_eq!(s["scenario"], "rooms");
    let html = std::fs::read_to_string(out.join("replay.html")).unwrap();
    let grid: usize = html
        .split("\"grid\":")
        .nth(1)
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .expect("the replay says how many polygons are map cells");
    assert!(grid > 5, "{grid}");
    // The scenario written beside the run finds the map again (absolute path).
    let toml = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(toml.contains("map = \"/"), "{toml}");
    let o = run(&["render", out.to_str().unwrap(), "--outputs", "snapshot"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `compare` without `--methods` runs every registered method (the default
/// comes from the registry, so a new method needs no CLI change).
#[test]
fn compare_defaults_to_every_registered_method() {
    let o = run(&["compare", "--help"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let help = String::from_utf8_lossy(&o.stdout);
    let all = flockform::methods::method_names().join(",");
    assert!(help.contains(&format!("[default: {all}]")), "{help}");
}

/// `summary.json` is the library's typed `RunSummary`, serialised as
/// `serde_json::to_string_pretty` writes it, and the same run through the
/// library's `Runner` (no CLI code) gives the same summary, rounded as the
/// file writes numbers, but for the machine-dependent timings and the
/// folder listing.
#[test]
fn summary_json_is_the_typed_run_summary_of_the_library_run() {
    use flockform::run::{RunSummary, Runner};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = run(&[
        "run",
        "corridor",
        "--seed",
        "3",
        "--outputs",
        "summary",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let typed: RunSummary = serde_json::from_str(&text).expect("summary.json is a RunSummary");
    assert_eq!(text, serde_json::to_string_pretty(&typed).unwrap());
    assert_eq!(typed.files, ["scenario.toml", "summary.json"]);
    let (sc, _) = flockform::scenario::load("corridor").unwrap();
    let sc = sc.with(&flockform::scenario::Overrides {
        seed: Some(3),
        ..Default::default()
    });
    let lib = Runner::new(&sc).run(&mut []).unwrap().summary;
    // The file holds the numbers at their precision (output::numbers).
    assert_eq!(typed.reproducible(), lib.rounded().reproducible());
    assert_ne!(lib, lib.rounded(), "the run has float noise to round");
}

/// `count` one-agent groups crossing a 40 m field past a post at its
/// centre, each from the left edge to the right one (routes of ~36 m).
fn many_groups(count: usize) -> String {
    let mut s = String::from(
        "name = \"many\"\nagents = 1\n[world]\nmin = [-20.0, -20.0]\nmax = [20.0, 20.0]\n\
         [[world.obstacles]]\nkind = \"circle\"\ncenter = [0.0, 0.0]\nradius = 2.0\n\
         [guidance]\nresolution = 0.1\n",
    );
    for i in 0..count {
        let y = -18.0 + 36.0 * (i as f64 + 0.5) / count as f64;
        s.push_str(&format!(
            "[[groups]]\nstart = {{ position = [-18.0, {y:.3}] }}\ngoal = {{ position = [18.0, {:.3}] }}\n",
            -y
        ));
    }
    s
}

/// The `progress: …` lines of a command's stderr.
fn progress_lines(o: &Output) -> Vec<String> {
    stderr(o)
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .map(String::from)
        .collect()
}

/// In a log (stderr not a terminal) long work is never silent: a line
/// comes every FLOCKFORM_PROGRESS_S seconds even while nothing finishes
/// (a comparison's first run), route planning for many groups reports its
/// searches to the last one, and a short planning says nothing of routes.
#[test]
fn progress_lines_come_while_nothing_finishes_and_route_planning_reports_its_searches() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("many.toml");
    std::fs::write(&file, many_groups(16)).unwrap();
    let every = |args: &[&str]| {
        bin()
            .args(args)
            .current_dir(repo())
            .env("FLOCKFORM_PROGRESS_S", "0.02")
            .output()
            .unwrap()
    };
    let o = every(&["validate", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let lines = progress_lines(&o);
    assert!(
        lines.len() >= 2 && lines.iter().all(|l| l.contains("routes planned")),
        "{lines:?}"
    );
    assert!(
        lines
            .last()
            .unwrap()
            .starts_with("progress: 16/16 routes planned"),
        "{lines:?}"
    );
    // The one run of a comparison: lines while it runs, then the end.
    let out = dir.path().join("cmp");
    let args = format!(
        "compare corridor --methods frf --seeds 1 --out {}",
        out.display()
    );
    let o = every(&args.split_whitespace().collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let lines = progress_lines(&o);
    assert!(
        lines.iter().any(|l| l.starts_with("progress: 0/1 runs")),
        "{lines:?}"
    );
    assert!(
        lines.last().unwrap().starts_with("progress: 1/1 runs"),
        "{lines:?}"
    );
    // A bad interval is said once and the default (10 s) used, under
    // which the corridor's one route says nothing.
    let o = bin()
        .args(["validate", "corridor"])
        .current_dir(repo())
        .env("FLOCKFORM_PROGRESS_S", "soon")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("FLOCKFORM_PROGRESS_S=soon is not a number of seconds"),
        "{}",
        stderr(&o)
    );
    assert!(progress_lines(&o).is_empty(), "{}", stderr(&o));
}

/// Issue 29: `render` of a run whose ROS map changed since the run draws
/// and exits 0 but warns on stderr, naming the map's file; unchanged, it
/// says nothing of the map.
#[test]
fn render_warns_on_stderr_when_the_runs_map_changed() {
    let dir = tempfile::tempdir().unwrap();
    let maps = repo().join("scenarios/maps");
    for f in ["hall.yaml", "hall.pgm"] {
        std::fs::copy(maps.join(f), dir.path().join(f)).unwrap();
    }
    let toml = std::fs::read_to_string(maps.join("hall.toml"))
        .unwrap()
        .replace("time_limit = 600.0", "time_limit = 2.0");
    let sc = dir.path().join("hall.toml");
    std::fs::write(&sc, toml).unwrap();
    let out = dir.path().join("run");
    let o = run(&[
        "run",
        sc.to_str().unwrap(),
        "--outputs",
        "summary,recording",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let render = || run(&["render", out.to_str().unwrap(), "--outputs", "snapshot"]);
    let o = render();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let pgm = dir.path().join("hall.pgm");
    let mut bytes = std::fs::read(&pgm).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    std::fs::write(&pgm, &bytes).unwrap();
    let o = render();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let yaml = dir.path().join("hall.yaml");
    assert!(
        err.contains(&format!(
            "warning: {}: the map changed since the run",
            yaml.display()
        )),
        "{err}"
    );
    assert!(err.contains("hint:"), "{err}");
}
