//! `flockform sweep`: plan files, shards, merge, resume and refusals, run
//! as a user runs them (separate processes).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flockform"))
}

fn run(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("flockform runs")
}

fn ok(dir: &Path, args: &[&str]) -> Output {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A 3 × 2 × 4 plan (gap width × k_C, two methods, four seeds) on a small,
/// short bottleneck, so that 48 runs take seconds.
const PLAN: &str = r#"scenario = "bottleneck"
methods = ["frf", "mdrrf-ls"]
seeds = [1, 2, 3, 4]
agents = 6
set = { time_limit = 30.0 }
[grid]
"param.gap_width" = [1.2, 1.5, 2.0]
"method.mdrrf.morph.k_c" = [0.95, 0.98]
"#;

fn plan_dir(text: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("plan.toml"), text).unwrap();
    d
}

/// runs.csv without its timing columns (the last four), as lines.
fn csv_sans_timings(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &header[header.len() - 4..],
        ["wall_s", "step_mean_ms", "step_p95_ms", "step_max_ms"]
    );
    text.lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            cells[..cells.len() - 4].join(",")
        })
        .collect()
}

fn read(p: impl AsRef<Path>) -> String {
    std::fs::read_to_string(p.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", p.as_ref().display()))
}

#[test]
fn a_3x2x4_plan_whole_equals_its_four_shards_merged() {
    let d = plan_dir(PLAN);
    let p = d.path();
    ok(p, &["sweep", "plan.toml", "--out", "whole"]);
    let children: Vec<_> = (0..4)
        .map(|k| {
            bin()
                .current_dir(p)
                .args(["sweep", "plan.toml", "--shard", &format!("{k}/4")])
                .args(["--out", &format!("shard{k}"), "--threads", "1"])
                .output()
        })
        .collect();
    for c in children {
        assert!(c.unwrap().status.success());
    }
    let shard_rows: usize = (0..4)
        .map(|k| csv_sans_timings(&p.join(format!("shard{k}"))).len() - 1)
        .sum();
    assert_eq!(shard_rows, 48, "the shards split the 48 runs");
    ok(
        p,
        &[
            "sweep", "merge", "shard0", "shard1", "shard2", "shard3", "--out", "merged",
        ],
    );
    let whole = csv_sans_timings(&p.join("whole"));
    assert_eq!(whole.len(), 49);
    assert_eq!(whole, csv_sans_timings(&p.join("merged")));
    for f in ["summary.csv", "table.md", "plan.toml"] {
        assert_eq!(
            read(p.join("whole").join(f)),
            read(p.join("merged").join(f)),
            "{f}"
        );
    }
    // One row per run, every axis value and metric in it.
    let header = &whole[0];
    for col in [
        "run_id",
        "param.gap_width",
        "method.mdrrf.morph.k_c",
        "method",
        "seed",
        "arrival_fraction",
        "time_to_goal_s",
    ] {
        assert!(header.split(',').any(|c| c == col), "{col} in {header}");
    }
    // The axis changes the runs: FRF's time differs between gap widths.
    let table = read(p.join("whole/table.md"));
    assert!(
        table.contains("| 0.95 | 1.2 |") && table.contains("| 0.98 | 2.0 |"),
        "{table}"
    );
    // Merging three shards names the missing runs.
    let o = run(
        p,
        &[
            "sweep", "merge", "shard0", "shard1", "shard2", "--out", "part",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("12 runs of the plan are in none of the folders") && err.contains("shard 3/4"),
        "{err}"
    );
    // Merging a shard twice names the duplicates and keeps them once.
    let o = ok(
        p,
        &[
            "sweep", "merge", "shard0", "shard1", "shard2", "shard3", "shard3", "--out", "dup",
        ],
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("identical, kept once"));
    assert_eq!(csv_sans_timings(&p.join("dup")), whole);
    // A plot per metric and swept axis.
    assert!(
        p.join("whole/plot_arrival_fraction_vs_param_gap_width.png")
            .is_file()
    );
}

#[test]
fn a_killed_shard_rerun_completes_it_bit_identically() {
    let d = plan_dir(PLAN);
    let p = d.path();
    let mut child = bin()
        .current_dir(p)
        .args([
            "sweep",
            "plan.toml",
            "--shard",
            "1/2",
            "--out",
            "s",
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let rows = p.join("s/runs.jsonl");
    let t0 = std::time::Instant::now();
    while read_lines(&rows) < 4 && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = read_lines(&rows) - 1;
    assert!((3..24).contains(&kept), "killed part-way: {kept} rows");
    assert!(!p.join("s/table.md").exists(), "not marked finished");
    let o = ok(p, &["sweep", "plan.toml", "--shard", "1/2", "--out", "s"]);
    let meta: serde_json::Value = serde_json::from_str(&read(p.join("s/meta.json"))).unwrap();
    assert_eq!(meta["runs_in_shard"], 24);
    assert_eq!(
        meta["runs_this_session"].as_u64().unwrap() as usize,
        24 - kept,
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    ok(
        p,
        &["sweep", "plan.toml", "--shard", "1/2", "--out", "fresh"],
    );
    assert_eq!(
        csv_sans_timings(&p.join("s")),
        csv_sans_timings(&p.join("fresh"))
    );
}

fn read_lines(p: &Path) -> usize {
    std::fs::read_to_string(p).map_or(0, |t| t.matches('\n').count())
}

#[test]
fn a_value_out_of_range_is_refused_before_any_run_naming_its_plan_line() {
    let d = plan_dir(&PLAN.replace("[1.2, 1.5, 2.0]", "[0.9, 1.5]"));
    let o = run(d.path(), &["sweep", "plan.toml", "--out", "o"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("plan.toml:7") && err.contains("gap_width") && err.contains("0.9"),
        "{err}"
    );
    assert!(!d.path().join("o").exists(), "nothing ran, nothing written");
    // A scenario field that does not exist, an unknown key, a bad shard.
    for (text, want) in [
        (PLAN.replace("morph.k_c", "morph.k_cc"), "plan.toml:8"),
        (
            format!("colour = 1\n{PLAN}"),
            "plan.toml:1: unknown key `colour`",
        ),
        (
            PLAN.replace("seeds = [1, 2, 3, 4]", "seeds = [1, 1]"),
            "seed 1 is listed twice",
        ),
    ] {
        let d = plan_dir(&text);
        let o = run(d.path(), &["sweep", "plan.toml", "--out", "o"]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{want} in {err}");
    }
    let o = run(d.path(), &["sweep", "plan.toml", "--shard", "4/4"]);
    assert_eq!(o.status.code(), Some(2));
    let o = bin()
        .current_dir(d.path())
        .args(["sweep", "plan.toml", "--shard", "slurm"])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("SLURM_ARRAY_TASK_ID"));
}

#[test]
fn a_longer_seed_list_runs_only_the_new_runs_and_a_changed_plan_is_refused() {
    let small = PLAN
        .replace("seeds = [1, 2, 3, 4]", "seeds = 2")
        .replace("[1.2, 1.5, 2.0]", "[1.5]");
    let d = plan_dir(&small);
    let p = d.path();
    ok(p, &["sweep", "plan.toml", "--out", "o"]);
    let before = csv_sans_timings(&p.join("o"));
    assert_eq!(before.len(), 1 + 2 * 2 * 2);
    std::fs::write(
        p.join("plan.toml"),
        small
            .replace("seeds = 2", "seeds = 3")
            .replace("\"frf\", ", "\"frf\", \"orca\", "),
    )
    .unwrap();
    ok(p, &["sweep", "plan.toml", "--out", "o"]);
    let meta: serde_json::Value = serde_json::from_str(&read(p.join("o/meta.json"))).unwrap();
    assert_eq!(meta["runs_in_plan"], 2 * 3 * 3);
    assert_eq!(
        meta["runs_this_session"],
        2 * 3 * 3 - 8,
        "only the missing runs ran"
    );
    let after = csv_sans_timings(&p.join("o"));
    for line in &before[1..] {
        let id = line.split(',').next().unwrap();
        let again = after.iter().find(|l| l.starts_with(id)).expect("kept");
        assert_eq!(again, line, "kept rows unchanged");
    }
    std::fs::write(
        p.join("plan.toml"),
        small.replace("time_limit = 30.0", "time_limit = 31.0"),
    )
    .unwrap();
    let o = run(p, &["sweep", "plan.toml", "--out", "o"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("give another --out"));
}

#[test]
fn failed_runs_get_their_sheet_and_the_folder_records_what_ran() {
    let text = "scenario = \"u-gap\"\nmethods = [\"frf\"]\nseeds = 1\nagents = 5\nset = { time_limit = 10.0 }\n[grid]\nguidance = [\"route\", \"none\"]\n";
    let d = plan_dir(text);
    let p = d.path();
    ok(
        p,
        &["sweep", "plan.toml", "--out", "o", "--pictures", "failed"],
    );
    let runs: Vec<PathBuf> = std::fs::read_dir(p.join("o/runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(
        runs.len(),
        2,
        "10 s is too short for every agent: both failed"
    );
    for r in &runs {
        assert!(r.join("sheet.png").is_file(), "{}", r.display());
        let id = r.file_name().unwrap().to_string_lossy().into_owned();
        assert!(read(p.join("o/runs.csv")).contains(&id));
    }
    let resolved = read(p.join("o/plan.toml"));
    assert!(
        resolved.contains("seeds = [1]")
            && resolved.contains("guidance = [\"route\", \"none\"]")
            && resolved.contains("[sweep]"),
        "{resolved}"
    );
    let meta: serde_json::Value = serde_json::from_str(&read(p.join("o/meta.json"))).unwrap();
    assert!(
        meta["command"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a == "--pictures")
    );
    assert!(meta["started_utc"].as_str().unwrap().ends_with('Z'));
    // The resolved plan runs again into its own folder: nothing new to run.
    ok(p, &["sweep", "o/plan.toml", "--out", "o"]);
    let meta: serde_json::Value = serde_json::from_str(&read(p.join("o/meta.json"))).unwrap();
    assert_eq!(meta["runs_this_session"], 0);
}

#[test]
fn compare_records_what_it_ran_and_refuses_a_repeated_param() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let o = run(
        p,
        &[
            "compare",
            "u-gap",
            "--seeds",
            "2",
            "--methods",
            "frf",
            "--param",
            "cup_width=1.0",
            "--param",
            "cup_width=1.2",
            "--out",
            "c",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--param cup_width is given twice"));
    ok(
        p,
        &[
            "compare",
            "u-gap",
            "--seeds",
            "2",
            "--methods",
            "frf,mdrrf-ls",
            "--param",
            "cup_width=1.0",
            "--guidance",
            "none",
            "--robot",
            "wheeled",
            "--out",
            "c",
        ],
    );
    let plan = read(p.join("c/plan.toml"));
    for want in [
        "cup_width = 1.0",
        "guidance = \"none\"",
        "robot = \"wheeled\"",
        "count = 2",
    ] {
        assert!(plan.contains(want), "{want} in {plan}");
    }
    let meta: serde_json::Value = serde_json::from_str(&read(p.join("c/meta.json"))).unwrap();
    assert!(
        meta["command"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a == "cup_width=1.0")
    );
    // The record is a plan: the sweep of it gives the comparison's numbers.
    ok(p, &["sweep", "c/plan.toml", "--out", "s"]);
    let sweep_table = read(p.join("s/table.md"));
    let compare_table = read(p.join("c/table.md"));
    let cells = |line: &str| {
        line.split('|')
            .skip(2)
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let row = |t: &str, after: &str| {
        t.lines()
            .skip_while(|l| !l.contains(after))
            .find(|l| l.starts_with("| ") && l.contains('['))
            .map(String::from)
            .unwrap()
    };
    let from_compare = cells(&row(&compare_table, "| metric |"));
    let from_sweep: Vec<String> = row(&sweep_table, "### arrival fraction")
        .split('|')
        .map(str::trim)
        .filter(|c| !c.is_empty())
        .map(String::from)
        .collect();
    assert_eq!(from_compare, from_sweep, "arrival fraction per method");
}

#[test]
fn a_map_plan_resolves_the_map_against_the_plan_from_any_folder() {
    let d = tempfile::tempdir().unwrap();
    let maps = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/maps");
    for f in ["hall.yaml", "hall.pgm"] {
        std::fs::copy(maps.join(f), d.path().join(f)).unwrap();
    }
    let plan = "map = \"hall.yaml\"\nstart = [-6.0, 0.0, 0.0]\ngoal = [6.0, 0.0]\nmethods = [\"mdrrf-ls\"]\nseeds = 1\nagents = 6\n[grid]\n\"planner.t_h\" = [1.0, 2.0]\n";
    std::fs::write(d.path().join("plan.toml"), plan).unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    let plan_path = d.path().join("plan.toml");
    let out = d.path().join("o");
    ok(
        elsewhere.path(),
        &[
            "sweep",
            plan_path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(csv_sans_timings(&out).len(), 3);
    assert!(read(out.join("plan.toml")).contains("map = \"hall.yaml\""));
    // Another goal is another sweep: refused in the same folder.
    std::fs::write(
        &plan_path,
        plan.replace("goal = [6.0, 0.0]", "goal = [5.0, 0.0]"),
    )
    .unwrap();
    let o = run(
        elsewhere.path(),
        &[
            "sweep",
            plan_path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
}
