//! Runs a scenario and writes its files, streaming: trajectory rows,
//! time-series rows and recording frames go to disk as the run produces
//! them, and the pictures are drawn afterwards in one pass over the
//! recording file, so memory stays flat however long the run.

use anyhow::Context;
use flockform::output::recording::{FrameSource, RecordingFile, RecordingWriter};
use flockform::output::trajectory::TrajectoryWriter;
use flockform::render::Pictures;
use flockform::scenario::{self, Scenario};
use flockform::sim::Simulation;
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Simulated time between recorded frames when `--record-every` is not
/// given, s.
pub const RECORD_INTERVAL_S: f64 = 1.0;

/// What `run` writes (`summary.json` and `scenario.toml` always).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outputs {
    /// `trajectory.csv`.
    pub trajectory: bool,
    /// `timeseries.csv`.
    pub timeseries: bool,
    /// `events.json`.
    pub events: bool,
    /// `recording.jsonl`.
    pub recording: bool,
    /// The pictures.
    pub pictures: Pictures,
}

/// Every name `--outputs` takes, in the order the help lists them.
pub const OUTPUT_NAMES: &[&str] = &[
    "trajectory",
    "timeseries",
    "events",
    "recording",
    "sheet",
    "snapshot",
    "plots",
    "gif",
    "replay",
    "summary",
];

/// The names `render --outputs` takes.
pub const PICTURE_NAMES: &[&str] = &["sheet", "snapshot", "plots", "gif", "replay"];

impl Default for Outputs {
    fn default() -> Self {
        Self {
            trajectory: true,
            timeseries: true,
            events: true,
            recording: true,
            pictures: Pictures::default(),
        }
    }
}

impl Outputs {
    /// Nothing but the summary.
    pub const NONE: Outputs = Outputs {
        trajectory: false,
        timeseries: false,
        events: false,
        recording: false,
        pictures: Pictures::NONE,
    };

    /// Parses `--outputs` names (`all` for every one); `allowed` lists the
    /// names this command takes.
    pub fn parse(names: &[String], allowed: &[&str], flag: &str) -> anyhow::Result<Outputs> {
        let mut o = Outputs::NONE;
        for raw in names {
            let name = raw.trim();
            if name == "all" {
                o = Outputs::default();
                continue;
            }
            if !allowed.contains(&name) {
                return Err(anyhow::Error::new(crate::BadInput(format!(
                    "{flag}: `{name}` is not an output\n  hint: give a comma-separated list of {} (or all)",
                    allowed.join(", ")
                ))));
            }
            match name {
                "trajectory" => o.trajectory = true,
                "timeseries" => o.timeseries = true,
                "events" => o.events = true,
                "recording" => o.recording = true,
                "sheet" => o.pictures.sheet = true,
                "snapshot" => o.pictures.snapshot = true,
                "plots" => o.pictures.plots = true,
                "gif" => o.pictures.gif = true,
                "replay" => o.pictures.replay = true,
                _ => {} // summary: always written
            }
        }
        Ok(o)
    }
}

/// Runs `sc` and writes into `out`, as `outputs` asks: trajectory.csv
/// (every step), timeseries.csv, recording.jsonl (every `every` steps and
/// the last), events.json, and always summary.json and scenario.toml; then
/// prints a short summary. When pictures are asked for but the recording
/// is not, the recording is written to a temporary file in `out` that
/// [`draw`] removes. Returns the recording's path, if one was written.
pub fn run_and_write(
    sc: &Scenario,
    plan: Option<&flockform::scenario::Plan>,
    out: &Path,
    every: u64,
    outputs: &Outputs,
) -> anyhow::Result<Option<PathBuf>> {
    let every = every.max(1);
    let wall = std::time::Instant::now();
    // The check's world and routes when it made them for this scene.
    let built = match plan {
        Some(plan) => sc.build_planned(plan),
        None => sc.build(),
    };
    let mut sim = built.map_err(|e| crate::BadInput(e.to_string()))?;
    let mut collector = flockform::metrics::MetricsCollector::default();
    let total = (sc.time_limit / sc.dt).ceil() as u64;
    let bar = Progress::new(total, "steps");
    let create = |name: &str| -> anyhow::Result<(PathBuf, std::io::BufWriter<std::fs::File>)> {
        let path = out.join(name);
        let f =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok((path, std::io::BufWriter::with_capacity(1 << 16, f)))
    };
    let mut traj = match outputs.trajectory {
        true => {
            let (path, w) = create("trajectory.csv")?;
            let t = TrajectoryWriter::new(w, &sim)
                .with_context(|| format!("writing {}", path.display()))?;
            Some((t, path))
        }
        false => None,
    };
    let groups = sim.groups().len();
    let mut series = match outputs.timeseries {
        true => {
            let (path, mut w) = create("timeseries.csv")?;
            writeln!(w, "{}", flockform::metrics::TimeSeries::csv_header(groups))
                .with_context(|| format!("writing {}", path.display()))?;
            Some((w, path, String::new()))
        }
        false => None,
    };
    let rec_name = if outputs.recording {
        "recording.jsonl"
    } else {
        TEMP_RECORDING
    };
    let mut rec = match outputs.recording || outputs.pictures.any() {
        true => {
            let (path, w) = create(rec_name)?;
            let r = RecordingWriter::new(w, &sim.new_recording(every))
                .with_context(|| format!("writing {}", path.display()))?;
            Some((r, path))
        }
        false => None,
    };
    let mut write_err: Option<anyhow::Error> = None;
    let reason = sim.run(|s: &Simulation| {
        collector.observe(s);
        if write_err.is_some() {
            return;
        }
        let r = (|| -> anyhow::Result<()> {
            if let Some((w, path, line)) = series.as_mut() {
                line.clear();
                for row in collector.drain_series() {
                    flockform::metrics::TimeSeries::push_csv_row(line, &row, groups);
                }
                w.write_all(line.as_bytes())
                    .with_context(|| format!("writing {}", path.display()))?;
            } else {
                collector.drain_series().for_each(drop);
            }
            if let Some((t, path)) = traj.as_mut() {
                t.write_step(s)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            if let Some((r, path)) = rec.as_mut()
                && s.steps() % every == 0
            {
                r.new_routes(s)
                    .and_then(|()| r.frame(&s.frame()))
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            Ok(())
        })();
        if let Err(e) = r {
            write_err = Some(e);
        }
        if s.steps() % 50 == 0 {
            bar.set_position(s.steps());
        }
    });
    bar.finish();
    if let Some(e) = write_err {
        return Err(e);
    }
    if let Some((t, path)) = traj {
        t.finish()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let rec_path = match rec {
        Some((mut r, path)) => {
            let more = || -> std::io::Result<()> {
                // The last state is always a frame; routes planned since the last one first.
                r.new_routes(&sim)?;
                if r.last_step() != Some(sim.steps()) {
                    r.frame(&sim.frame())?;
                }
                r.finish().map(drop)
            };
            more().with_context(|| format!("writing {}", path.display()))?;
            Some(path)
        }
        None => None,
    };
    let wall_s = wall.elapsed().as_secs_f64();

    let c = sim.counters();
    let arrived = sim.arrived().iter().filter(|&&a| a).count();
    let steps = sim.steps();
    let mean_step_ms = sim.step_times().mean_ms().unwrap_or(0.0);
    let (vf, va) = scenario::speeds(sc);
    let mut summary = json!({
        "scenario": sc.name,
        "method": sc.method_label(),
        "seed": sc.seed,
        "agents": sc.total_agents(),
        "arrived": arrived,
        "agent_agent_collisions": c.agent_agent_collisions,
        "agent_obstacle_collisions": c.agent_obstacle_collisions,
        "agent_agent_overlap_steps": c.agent_agent_overlap_steps,
        "agent_obstacle_overlap_steps": c.agent_obstacle_overlap_steps,
        "time_to_goal_s": sim.all_arrived_at(),
        "sim_time_s": sim.time(),
        "steps": steps,
        "stop_reason": reason,
        "wall_time_s": wall_s,
        "mean_step_ms": mean_step_ms,
        "formation_speed": vf,
        "agent_speed": va,
        "state_hash": format!("{:016x}", sim.state_hash()),
    });
    if sim.groups().iter().any(|g| g.method.has_boundary()) {
        summary["agent_steps_outside_boundary"] = json!(c.agent_steps_outside_boundary);
        summary["max_outside_at_once"] = json!(c.max_outside_at_once);
    }
    // Route guidance: the mode, and per group the first route's length and
    // the re-plans (stalled progress, or the group left the corridor).
    summary["guidance"] = json!({
        "mode": sc.guidance.mode,
        "groups": sim.route_stats().iter().map(|r| r.map(|r| json!({
            "route_length_m": r.route_length,
            "replans": r.replans_stalled + r.replans_strayed,
            "replans_stalled": r.replans_stalled,
            "replans_strayed": r.replans_strayed,
        }))).collect::<Vec<_>>(),
    });
    // Every metric of docs/METRICS.md, and its time series.
    let metrics = collector.finish(&sim);
    // Per group (formation): its name and core figures.
    let specs = sc.groups();
    summary["groups"] = json!(
        specs
            .iter()
            .zip(&metrics.groups)
            .map(|(g, m)| {
                let mut v = serde_json::to_value(m).unwrap_or_default();
                v["name"] = json!(g.name);
                v
            })
            .collect::<Vec<_>>()
    );
    if specs.len() > 1 {
        for (g, m) in specs.iter().zip(&metrics.groups) {
            say!(
                "  group {} ({}): {} of {} arrived, {} agent-agent collisions ({} with other groups), {} agent-obstacle",
                g.name,
                m.method,
                m.arrived_at_end,
                m.agents,
                m.agent_agent_collisions,
                m.collisions_with_other_groups,
                m.agent_obstacle_collisions
            );
        }
    }
    summary["metrics"] = serde_json::to_value(metrics)?;
    // Per agent: arrival times (null: not arrived) and the lost agents.
    summary["arrival_times_s"] = serde_json::to_value(collector.arrival_times())?;
    summary["lost_agents"] = serde_json::to_value(collector.lost_agents())?;
    if let Some((mut w, path, mut line)) = series {
        // `finish` may add the last observation's row.
        line.clear();
        for row in collector.drain_series() {
            flockform::metrics::TimeSeries::push_csv_row(&mut line, &row, groups);
        }
        w.write_all(line.as_bytes())
            .and_then(|()| w.flush())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    write_file(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&summary)?,
    )?;
    write_file(&out.join("scenario.toml"), &sc.to_toml())?;
    if outputs.events {
        write_file(
            &out.join("events.json"),
            &serde_json::to_string_pretty(sim.events())?,
        )?;
    }

    say!(
        "{} with {} on seed {}: {} of {} agents arrived",
        sc.name,
        sc.method_label(),
        sc.seed,
        arrived,
        sc.total_agents()
    );
    say!(
        "  collisions: {} agent-agent, {} agent-obstacle; simulated {:.1} s in {} steps ({:.2} s wall, {:.3} ms/step)",
        c.agent_agent_collisions,
        c.agent_obstacle_collisions,
        sim.time(),
        steps,
        wall_s,
        mean_step_ms
    );
    match sim.all_arrived_at() {
        Some(t) => say!("  all agents on their goal circles at t = {t:.1} s"),
        None => say!(
            "  not every agent reached its goal ({})",
            match reason {
                flockform::sim::StopReason::TimeLimit => "stopped at the time limit".to_string(),
                flockform::sim::StopReason::Settled => "settled".to_string(),
                flockform::sim::StopReason::Trapped => format!(
                    "trapped: no agent came nearer its goal for {} s",
                    sc.stall_time
                ),
            }
        ),
    }
    Ok(rec_path)
}

/// Where the recording goes when pictures are drawn but the recording is
/// not kept (removed after drawing).
pub const TEMP_RECORDING: &str = ".recording.jsonl.tmp";

/// Files an earlier flockform (before `summary.json` listed its files) may
/// have left in a run folder; removed only where that run's `summary.json`
/// shows the folder is a flockform run folder.
const LEGACY_RUN_FILES: &[&str] = &[
    "trajectory.csv",
    "timeseries.csv",
    "events.json",
    "recording.json",
    "recording.jsonl",
    TEMP_RECORDING,
    "scenario.toml",
    "snapshot.svg",
    "snapshot.png",
    "sheet.svg",
    "sheet.png",
    "run.gif",
    "replay.html",
];

/// The folder inside `--out` a run writes into before its files are moved
/// into `--out` (on the same file system, so each move is a rename).
pub const STAGE_DIR: &str = ".partial";

/// Begins a run in `out`: creates it, removes the earlier run's files (the
/// ones its `summary.json` lists, `summary.json` first: the folder never
/// mixes two runs, and never looks complete while a run is under way), and
/// returns an empty staging folder to write into. Files this tool did not
/// write are never touched.
pub fn begin_run(out: &Path) -> anyhow::Result<PathBuf> {
    create_out_dir(out)?;
    let summary = out.join("summary.json");
    let earlier: Option<Vec<String>> = if summary.is_file() {
        let listed = std::fs::read_to_string(&summary)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| {
                v.get("files").and_then(|f| f.as_array()).map(|a| {
                    a.iter()
                        .filter_map(|x| x.as_str().map(String::from))
                        .collect::<Vec<_>>()
                })
            });
        Some(listed.unwrap_or_else(|| {
            // An older run folder: its fixed names, and its plots.
            let mut names: Vec<String> = LEGACY_RUN_FILES.iter().map(|s| s.to_string()).collect();
            if let Ok(dir) = std::fs::read_dir(out) {
                names.extend(dir.filter_map(|e| {
                    let n = e.ok()?.file_name().into_string().ok()?;
                    (n.starts_with("plot_") && (n.ends_with(".png") || n.ends_with(".svg")))
                        .then_some(n)
                }));
            }
            names
        }))
    } else {
        None
    };
    let remove = |path: &Path| -> anyhow::Result<()> {
        match std::fs::remove_file(path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(anyhow::Error::new(e)
                .context(format!("removing the earlier run's {}", path.display()))),
            _ => Ok(()),
        }
    };
    if let Some(names) = earlier {
        remove(&summary)?;
        for n in names {
            // Names from the file are plain file names, never paths.
            if !n.contains(['/', '\\']) && n != ".." && n != "." {
                remove(&out.join(n))?;
            }
        }
    }
    let stage = out.join(STAGE_DIR);
    clear_stage(&stage)?;
    std::fs::create_dir(&stage).map_err(|e| {
        anyhow::Error::new(crate::BadInput(format!(
            "{}: cannot create the staging folder: {e}\n  hint: give --out a folder you can write",
            stage.display()
        )))
    })?;
    Ok(stage)
}

/// Removes a staging folder a failed or killed run left (its files, then
/// the folder: it only ever holds this tool's files).
fn clear_stage(stage: &Path) -> anyhow::Result<()> {
    if !stage.exists() {
        return Ok(());
    }
    for entry in std::fs::read_dir(stage).with_context(|| format!("reading {}", stage.display()))? {
        let path = entry?.path();
        std::fs::remove_file(&path).with_context(|| format!("removing {}", path.display()))?;
    }
    std::fs::remove_dir(stage).with_context(|| format!("removing {}", stage.display()))
}

/// Ends a run that succeeded: moves every staged file into `out`, with
/// `summary.json` last and listing them (`files`), so a folder holding
/// `summary.json` holds one whole run; then removes the staging folder.
pub fn commit_run(out: &Path, stage: &Path) -> anyhow::Result<()> {
    let _ = std::fs::remove_file(stage.join(TEMP_RECORDING));
    let mut names: Vec<String> = std::fs::read_dir(stage)
        .with_context(|| format!("reading {}", stage.display()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n != "summary.json")
        .collect();
    names.sort();
    for n in &names {
        let (from, to) = (stage.join(n), out.join(n));
        std::fs::rename(&from, &to)
            .with_context(|| format!("moving {} to {}", from.display(), to.display()))?;
    }
    let staged = stage.join("summary.json");
    let text = std::fs::read_to_string(&staged)
        .with_context(|| format!("reading {}", staged.display()))?;
    let mut summary: serde_json::Value = serde_json::from_str(&text)?;
    names.push("summary.json".into());
    summary["files"] = json!(names);
    write_file(&staged, &serde_json::to_string_pretty(&summary)?)?;
    let to = out.join("summary.json");
    std::fs::rename(&staged, &to)
        .with_context(|| format!("moving {} to {}", staged.display(), to.display()))?;
    std::fs::remove_dir(stage).with_context(|| format!("removing {}", stage.display()))
}

/// Ends a run that failed: removes what it staged (best effort; the error
/// that ended the run is the one to report).
pub fn abandon_run(stage: &Path) {
    let _ = clear_stage(stage);
}

fn write_file(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Progress on stderr: a bar on a terminal; otherwise (a log, a batch
/// job) a plain line at most every [`LOG_EVERY_S`] seconds and at the end.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    unit: String,
    pos: std::sync::atomic::AtomicU64,
    last: std::sync::Mutex<std::time::Instant>,
    start: std::time::Instant,
}

/// Seconds between plain progress lines.
pub const LOG_EVERY_S: f64 = 10.0;

impl Progress {
    /// Progress over `total` `unit`s.
    pub fn new(total: u64, unit: &str) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(total);
            if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {unit} {{elapsed}} (eta {{eta}})"
            )) {
                bar.set_style(style);
            }
            bar
        });
        let now = std::time::Instant::now();
        Self {
            bar,
            total,
            unit: unit.to_string(),
            pos: 0.into(),
            last: std::sync::Mutex::new(now),
            start: now,
        }
    }
    /// Advances by one (from any thread).
    pub fn inc(&self) {
        let p = self.pos.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        self.show(p);
    }
    /// Moves to `pos`.
    pub fn set_position(&self, pos: u64) {
        self.pos.store(pos, std::sync::atomic::Ordering::Relaxed);
        self.show(pos);
    }
    fn show(&self, pos: u64) {
        if let Some(b) = &self.bar {
            b.set_position(pos);
            return;
        }
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        if last.elapsed().as_secs_f64() >= LOG_EVERY_S || pos == self.total {
            *last = std::time::Instant::now();
            eprintln!(
                "progress: {pos}/{} {} ({:.0} s)",
                self.total,
                self.unit,
                self.start.elapsed().as_secs_f64()
            );
        }
    }
    /// Clears the bar (a terminal) or says nothing more (a log).
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Drawing options shared by `run` and `render`.
#[derive(clap::Args, Clone, Debug)]
pub struct DrawArgs {
    /// Times of the time-lapse panels, s, comma-separated (default: six evenly spaced).
    #[arg(long, value_delimiter = ',')]
    pub times: Option<Vec<f64>>,
    /// GIF frame rate, frames per second.
    #[arg(long, default_value_t = 12.0)]
    pub fps: f32,
    /// GIF width, px (16–4096).
    #[arg(long, default_value_t = 640)]
    pub gif_width: u32,
    /// Skip the GIF (the slowest picture).
    #[arg(long)]
    pub no_gif: bool,
}

impl DrawArgs {
    /// Checks the flags alone (before any simulation runs).
    pub fn check(&self) -> anyhow::Result<()> {
        let args = self;
        let bad = |m: String| anyhow::Error::new(crate::BadInput(m));
        if let Some(t) = args
            .times
            .as_ref()
            .and_then(|ts| ts.iter().find(|t| !t.is_finite() || **t < 0.0))
        {
            return Err(bad(format!(
                "--times: {t} is not a time\n  hint: give times in seconds ≥ 0, e.g. --times 0,30,60"
            )));
        }
        if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 100.0) {
            return Err(bad(format!(
                "--fps {} is out of range\n  hint: give a frame rate in (0, 100]; the default is 12",
                args.fps
            )));
        }
        let (lo, hi) = flockform::render::gif::GIF_SIDE;
        if !(lo..=hi).contains(&args.gif_width) {
            return Err(bad(format!(
                "--gif-width {} is out of range\n  hint: give a width of {lo}–{hi} px; the default is 640",
                args.gif_width
            )));
        }
        if let Some(ts) = &args.times
            && ts.len() > MAX_TIMES
        {
            return Err(bad(format!(
                "--times gives {} times\n  hint: give at most {MAX_TIMES} (one sheet panel each)",
                ts.len()
            )));
        }
        Ok(())
    }
}

/// Most `--times` one sheet draws.
const MAX_TIMES: usize = 48;

/// Largest older-format `recording.json` `render` reads, bytes (2 GiB; it
/// is read whole).
const MAX_RECORDING_BYTES: u64 = 2 << 30;

/// Loads a run folder and draws the pictures `pictures` into it; names the
/// files. `recording` is the recording to draw from (default: the folder's
/// `recording.jsonl`, or an older `recording.json`). Messages name the
/// files as they will be in `shown` (the run folder, when `dir` stages it).
pub fn draw(
    dir: &Path,
    args: &DrawArgs,
    pictures: Pictures,
    recording: Option<&Path>,
    shown: &Path,
) -> anyhow::Result<()> {
    let bad = |m: String| anyhow::Error::new(crate::BadInput(m));
    args.check()?;
    let sc_path = dir.join("scenario.toml");
    let hint =
        "hint: give a folder written by `flockform run` (with the recording among its --outputs)";
    let text = scenario::read_text(&sc_path, scenario::MAX_SCENARIO_BYTES)
        .map_err(|e| bad(format!("{}: cannot read: {e}\n  {hint}", sc_path.display())))?;
    let label = sc_path.display().to_string();
    let sc = scenario::parse(&text, &label).map_err(|e| bad(e.to_string()))?;
    let jsonl = dir.join("recording.jsonl");
    let old = dir.join("recording.json");
    let rec_path = match recording {
        Some(p) => p.to_path_buf(),
        None if !jsonl.exists() && old.exists() => old.clone(),
        None => jsonl,
    };
    let mut older: Option<flockform::sim::record::Recording> = None;
    let mut file: Option<RecordingFile> = None;
    if rec_path == old {
        // The format before recordings streamed: one JSON object, read whole.
        let rec_text = scenario::read_text(&rec_path, MAX_RECORDING_BYTES).map_err(|e| {
            bad(format!(
                "{}: cannot read: {e}\n  {hint}",
                rec_path.display()
            ))
        })?;
        older = Some(serde_json::from_str(&rec_text).map_err(|e| {
            bad(format!(
                "{}:{}:{}: not a flockform recording: {e}\n  {hint}",
                rec_path.display(),
                e.line(),
                e.column()
            ))
        })?);
    } else {
        if !rec_path.is_file() {
            return Err(bad(format!(
                "{}: cannot read: no such file\n  {hint}",
                rec_path.display()
            )));
        }
        file = Some(RecordingFile::open(&rec_path).map_err(|e| bad(format!("{e}\n  {hint}")))?);
    }
    let mut mem;
    let src: &mut dyn FrameSource = match (&mut file, &older) {
        (Some(f), _) => f,
        (None, Some(r)) => {
            mem = flockform::output::recording::MemorySource::new(r);
            &mut mem
        }
        (None, None) => unreachable!("one recording was read"),
    };
    let header = src.header();
    let agents_ok = match &older {
        Some(r) => r.frames.iter().all(|f| f.agents.len() == sc.total_agents()),
        None => true, // every frame was checked against the header
    };
    if src.frame_count() == 0 || header.goals.len() != sc.total_agents() || !agents_ok {
        return Err(bad(format!(
            "{}: the recording does not match {} ({} agents)\n  {hint}",
            rec_path.display(),
            sc_path.display(),
            sc.total_agents()
        )));
    }
    let end = src.span().map_or(0.0, |s| s.1);
    if let Some(t) = args
        .times
        .as_ref()
        .and_then(|ts| ts.iter().find(|t| **t > end + 1e-9))
    {
        return Err(bad(format!(
            "--times: {t} s is after the end of the run ({end:.2} s)\n  hint: give times between 0 and {end:.2}"
        )));
    }
    let world = scenario::build_world(&sc);
    let mut opts = flockform::render::RenderOptions::default();
    opts.sheet.times = args.times.clone();
    if let Some(n) = args.times.as_ref().map(Vec::len) {
        // Panels in a near-square grid: 4 → 2×2, 6 → 3×2, 9 → 3×3.
        opts.sheet.cols = if n <= 3 {
            n.max(1)
        } else {
            (n as f64).sqrt().ceil() as usize
        };
    }
    opts.gif.fps = args.fps;
    opts.gif.width = args.gif_width;
    opts.pictures = pictures;
    opts.pictures.gif &= !args.no_gif;
    opts.html.title = format!("{} — {} — seed {}", sc.name, sc.method_label(), sc.seed);
    opts.sheet.title = Some(format!(
        "{} - {} - seed {} - {} agents",
        sc.name,
        sc.method_label(),
        sc.seed,
        sc.total_agents()
    ));
    let clock = std::time::Instant::now();
    let files = flockform::render::render_source(&world, src, dir, &opts)?;
    let show = |p: &Path| {
        shown
            .join(p.file_name().unwrap_or_default())
            .display()
            .to_string()
    };
    if let Some(p) = &files.sheet_png {
        say!("  picture: {}", show(p));
    }
    if let Some(p) = &files.html {
        say!("  replay:  {}", show(p));
    }
    if let Some(g) = &files.gif {
        say!("  animation: {}", show(g));
    }
    say!(
        "  ({} files drawn in {:.2} s)",
        files.all().len(),
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Creates the output folder `out`. What the user can fix (a file where a
/// folder should be, a folder they cannot write) is bad input, exit 2.
pub fn create_out_dir(out: &Path) -> anyhow::Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(anyhow::Error::new(crate::BadInput(format!(
            "{}: --out names a file, not a folder\n  hint: give a folder (it is created if missing)",
            out.display()
        ))));
    }
    std::fs::create_dir_all(out).map_err(|e| {
        anyhow::Error::new(crate::BadInput(format!(
            "{}: cannot create the output folder: {e}\n  hint: give --out a folder you can write, whose parents are folders, not files",
            out.display()
        )))
    })
}
