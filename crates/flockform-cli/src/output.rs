//! Runs a scenario and writes its files.

use anyhow::Context;
use flockform::scenario::{self, Scenario};
use flockform::sim::Simulation;
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// Runs `sc` and writes trajectory.csv (every step), recording.json (every
/// `every` steps and the last), summary.json, events.json and scenario.toml
/// into `out`, then prints a short summary.
pub fn run_and_write(sc: &Scenario, out: &Path, every: u64) -> anyhow::Result<()> {
    let every = every.max(1);
    prepare_out_dir(out)?;
    let wall = std::time::Instant::now();
    let mut sim = sc.build();
    let mut rec = sim.new_recording(every);
    let mut collector = flockform::metrics::MetricsCollector::default();
    let total = (sc.time_limit / sc.dt).ceil() as u64;
    let bar = progress(total, "steps");
    let traj = out.join("trajectory.csv");
    let file =
        std::fs::File::create(&traj).with_context(|| format!("creating {}", traj.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "t,agent,x,y,heading,v,omega")?;
    let mut write_err = None;
    let reason = sim.run(|s: &Simulation| {
        collector.observe(s);
        let t = s.time();
        for (i, ((p, v), om)) in s
            .poses()
            .iter()
            .zip(s.speeds())
            .zip(s.turn_rates())
            .enumerate()
        {
            if let Err(e) = writeln!(w, "{t},{i},{},{},{},{v},{om}", p.p.x, p.p.y, p.theta) {
                write_err.get_or_insert(e);
            }
        }
        if s.steps() % every == 0 {
            rec.frames.push(s.frame());
        }
        if s.steps() % 50 == 0 {
            bar.set_position(s.steps());
        }
    });
    bar.finish_and_clear();
    if let Some(e) = write_err {
        return Err(anyhow::Error::new(e).context(format!("writing {}", traj.display())));
    }
    w.flush()
        .with_context(|| format!("writing {}", traj.display()))?;
    if rec.frames.last().is_none_or(|f| f.step != sim.steps()) {
        rec.frames.push(sim.frame());
    }
    // Routes re-planned during the run join the first one.
    rec.routes = sim.routes();
    let wall_s = wall.elapsed().as_secs_f64();

    let c = sim.counters();
    let arrived = sim.arrived().iter().filter(|&&a| a).count();
    let steps = sim.steps();
    let step_s = sim.step_seconds();
    let mean_step_ms = if step_s.is_empty() {
        0.0
    } else {
        1e3 * step_s.iter().sum::<f64>() / step_s.len() as f64
    };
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
    if sim
        .groups()
        .iter()
        .any(|g| g.method.outside(Default::default()).is_some())
    {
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
    write_file(&out.join("timeseries.csv"), &collector.series().to_csv())?;
    write_file(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&summary)?,
    )?;
    write_file(&out.join("recording.json"), &serde_json::to_string(&rec)?)?;
    write_file(&out.join("scenario.toml"), &sc.to_toml())?;
    let events: Vec<_> = sim.events().to_vec();
    write_file(
        &out.join("events.json"),
        &serde_json::to_string_pretty(&events)?,
    )?;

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
                flockform::sim::StopReason::TimeLimit => "stopped at the time limit",
                flockform::sim::StopReason::Settled => "settled",
            }
        ),
    }
    say!("  wrote {}", out.display());
    Ok(())
}

/// Files a run folder may hold from an earlier run: removed before a new
/// run writes, so a folder never mixes two runs.
const RUN_FILES: &[&str] = &[
    "trajectory.csv",
    "timeseries.csv",
    "summary.json",
    "events.json",
    "recording.json",
    "scenario.toml",
    "snapshot.svg",
    "snapshot.png",
    "sheet.svg",
    "sheet.png",
    "run.gif",
    "replay.html",
];

/// Creates the output folder, or empties it of an earlier run's files.
fn prepare_out_dir(out: &Path) -> anyhow::Result<()> {
    create_out_dir(out)?;
    for entry in std::fs::read_dir(out).with_context(|| format!("reading {}", out.display()))? {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let stale = RUN_FILES.contains(&name)
            || (name.starts_with("plot_") && (name.ends_with(".png") || name.ends_with(".svg")));
        if stale {
            std::fs::remove_file(&path)
                .with_context(|| format!("removing the earlier run's {}", path.display()))?;
        }
    }
    Ok(())
}

fn write_file(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
pub fn progress(total: u64, unit: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
        "{{bar:40}} {{pos}}/{{len}} {unit} {{elapsed}} (eta {{eta}})"
    )) {
        bar.set_style(style);
    }
    bar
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

/// Largest `recording.json` `render` reads, bytes (2 GiB).
const MAX_RECORDING_BYTES: u64 = 2 << 30;

/// Loads a run folder and draws everything into it; names the files.
pub fn draw(dir: &Path, args: &DrawArgs) -> anyhow::Result<()> {
    let bad = |m: String| anyhow::Error::new(crate::BadInput(m));
    args.check()?;
    let sc_path = dir.join("scenario.toml");
    let rec_path = dir.join("recording.json");
    let hint = "hint: give a folder written by `flockform run`";
    let text = scenario::read_text(&sc_path, scenario::MAX_SCENARIO_BYTES)
        .map_err(|e| bad(format!("{}: cannot read: {e}\n  {hint}", sc_path.display())))?;
    let label = sc_path.display().to_string();
    let sc = scenario::parse(&text, &label).map_err(|e| bad(e.to_string()))?;
    let rec_text = scenario::read_text(&rec_path, MAX_RECORDING_BYTES).map_err(|e| {
        bad(format!(
            "{}: cannot read: {e}\n  {hint}",
            rec_path.display()
        ))
    })?;
    let rec: flockform::sim::record::Recording = serde_json::from_str(&rec_text).map_err(|e| {
        bad(format!(
            "{}:{}:{}: not a flockform recording: {e}\n  {hint}",
            rec_path.display(),
            e.line(),
            e.column()
        ))
    })?;
    if rec.frames.is_empty()
        || rec.goals.len() != sc.total_agents()
        || rec
            .frames
            .iter()
            .any(|f| f.agents.len() != sc.total_agents())
    {
        return Err(bad(format!(
            "{}: the recording does not match {} ({} agents)\n  {hint}",
            rec_path.display(),
            sc_path.display(),
            sc.total_agents()
        )));
    }
    let end = rec.frames.last().map_or(0.0, |f| f.t);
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
    opts.skip_gif = args.no_gif;
    opts.html.title = format!("{} — {} — seed {}", sc.name, sc.method_label(), sc.seed);
    opts.sheet.title = Some(format!(
        "{} - {} - seed {} - {} agents",
        sc.name,
        sc.method_label(),
        sc.seed,
        sc.total_agents()
    ));
    let clock = std::time::Instant::now();
    let files = flockform::render::render_run(&world, &rec, dir, &opts)?;
    say!("  picture: {}", files.sheet_png.display());
    say!("  replay:  {}", files.html.display());
    if let Some(g) = &files.gif {
        say!("  animation: {}", g.display());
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
