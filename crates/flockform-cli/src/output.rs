//! `run` and `render`: argument types, the progress bar, printing and
//! error mapping around the library's run pipeline
//! ([`flockform::run`]): a [`Runner`] streaming to the sinks the
//! `--outputs` registry makes, inside a [`RunFolder`].

use crate::BadInput;
use flockform::run::draw::DrawOptions;
use flockform::run::{
    FolderError, Outputs, RunError, RunFolder, RunOptions, RunOutcome, Runner, SinkError,
    outputs::{output_names, picture_names},
};
use flockform::scenario::{Plan, Scenario};
use flockform::sim::StopReason;
use std::path::Path;

/// Maps a library run error to the CLI's: bad input (exit 2) or an I/O
/// failure whose chain `main` inspects.
pub fn run_error(e: RunError) -> anyhow::Error {
    match e {
        RunError::Scenario(e) => BadInput(e.to_string()).into(),
        RunError::Sink(e) => sink_error(e),
    }
}

/// Maps a sink error (see [`run_error`]).
pub fn sink_error(e: SinkError) -> anyhow::Error {
    match e {
        SinkError::Bad(m) => BadInput(m).into(),
        other => anyhow::Error::new(other),
    }
}

/// Maps a run-folder error (see [`run_error`]).
pub fn folder_error(e: FolderError) -> anyhow::Error {
    match e {
        FolderError::Bad(m) => BadInput(m).into(),
        other => anyhow::Error::new(other),
    }
}

/// Parses `run --outputs`.
pub fn run_outputs(names: &[String]) -> anyhow::Result<Outputs> {
    Outputs::parse(names, &output_names(), "--outputs").map_err(|m| BadInput(m).into())
}

/// Runs `sc` into the folder `out` with `outputs`, frames every `every`
/// steps, pictures drawn as `draw` says; prints what happened. Nothing of
/// a failed run is left in `out`, and an earlier run there stays as it
/// was; `inputs` (the scenario file) are never overwritten.
pub fn run(
    sc: &Scenario,
    plan: &Plan,
    out: &Path,
    every: u64,
    outputs: &Outputs,
    draw: &DrawOptions,
    inputs: &[&Path],
) -> anyhow::Result<()> {
    let folder = RunFolder::begin_guarded(out, inputs).map_err(folder_error)?;
    let made = (|| -> anyhow::Result<RunOutcome> {
        folder
            .write("scenario.toml", &sc.to_toml())
            .map_err(folder_error)?;
        let mut sinks = outputs.sinks(folder.stage(), every, draw);
        let runner = Runner::new(sc).plan(plan).options(RunOptions {
            record_every: Some(every),
            ..RunOptions::default()
        });
        let bar = Progress::new(runner.max_steps(), "steps");
        let outcome = runner
            .on_progress(50, |done, _| bar.set_position(done))
            .run(&mut sinks);
        bar.finish();
        outcome.map_err(run_error)
    })();
    let outcome = match made {
        Ok(o) => o,
        Err(e) => {
            folder.abandon();
            return Err(e);
        }
    };
    print_summary(sc, &outcome)?;
    print_pictures(&outcome, out)?;
    folder.commit(&outcome.summary).map_err(folder_error)?;
    say!("  wrote {}", out.display());
    Ok(())
}

/// The lines `run` prints about a finished run.
fn print_summary(sc: &Scenario, outcome: &RunOutcome) -> anyhow::Result<()> {
    let s = &outcome.summary;
    if let Some(note) = s.time_limit_note() {
        eprintln!(
            "warning: {note}; the run ended before they could arrive\n  hint: raise `time_limit` in the scenario (left out, it follows the route: docs/ALGORITHM.md §7c)"
        );
    }
    if s.groups.len() > 1 {
        for g in &s.groups {
            let m = &g.metrics;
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
    say!(
        "{} with {} on seed {}: {} of {} agents arrived",
        s.scenario,
        s.method,
        s.seed,
        s.arrived,
        s.agents
    );
    say!(
        "  collisions: {} agent-agent, {} agent-obstacle; simulated {:.1} s in {} steps ({:.2} s wall, {:.3} ms/step)",
        s.agent_agent_collisions,
        s.agent_obstacle_collisions,
        s.sim_time_s,
        s.steps,
        s.timings.wall_time_s,
        s.timings.mean_step_ms
    );
    match s.time_to_goal_s {
        Some(t) => say!("  all agents on their goal circles at t = {t:.1} s"),
        None => say!(
            "  not every agent reached its goal ({})",
            match s.stop_reason {
                StopReason::TimeLimit => match s.time_limit_note() {
                    Some(note) => format!("{note}: raise `time_limit` to let them arrive"),
                    None => format!("stopped at the time limit, {:.0} s", s.time_limit_s),
                },
                StopReason::Settled => "settled".to_string(),
                StopReason::StepBudget => "stopped at the step budget".to_string(),
                StopReason::Trapped => format!(
                    "trapped: no agent came nearer its goal for {} s",
                    sc.stall_time
                ),
            }
        ),
    }
    Ok(())
}

/// Names the pictures a run drew, as they are in `shown` (the run folder).
fn print_pictures(outcome: &RunOutcome, shown: &Path) -> anyhow::Result<()> {
    for (name, report) in &outcome.reports {
        if name == "pictures" {
            print_drawn(&report.files, report.finish_s, shown)?;
        }
    }
    Ok(())
}

/// Prints the labelled files of a drawing (`picture:`, `replay:`,
/// `animation:`) named as they are in `shown`, and the count.
fn print_drawn(
    files: &[(Option<&'static str>, std::path::PathBuf)],
    seconds: f64,
    shown: &Path,
) -> anyhow::Result<()> {
    let show = |p: &Path| {
        shown
            .join(p.file_name().unwrap_or_default())
            .display()
            .to_string()
    };
    for (label, p) in files {
        match label {
            Some("picture") => say!("  picture: {}", show(p)),
            Some("replay") => say!("  replay:  {}", show(p)),
            Some(l) => say!("  {l}: {}", show(p)),
            None => {}
        }
    }
    say!("  ({} files drawn in {seconds:.2} s)", files.len());
    Ok(())
}

/// Parses `render --outputs` (pictures only).
pub fn picture_outputs(names: &[String]) -> anyhow::Result<Outputs> {
    Outputs::parse(names, &picture_names(), "--outputs").map_err(|m| BadInput(m).into())
}

/// `render DIR`: draws the pictures `outputs` names from a run folder.
pub fn render(dir: &Path, outputs: &Outputs, draw: &DrawOptions) -> anyhow::Result<()> {
    let clock = std::time::Instant::now();
    let files =
        flockform::run::draw::render_folder(dir, draw, outputs.pictures()).map_err(sink_error)?;
    for w in &files.warnings {
        eprintln!("{w}");
    }
    print_drawn(
        &flockform::run::draw::labelled(&files),
        clock.elapsed().as_secs_f64(),
        dir,
    )
}

/// Progress on stderr: a bar on a terminal; otherwise (a log, a batch
/// job) a plain line at least every [`log_every_s`] seconds — a ticker
/// thread prints one when nothing advanced, so a long run, a comparison's
/// first runs or a long route planning are never silent — and at the end.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    shared: std::sync::Arc<Shared>,
    ticker: std::sync::Mutex<Option<std::thread::JoinHandle<()>>>,
}

/// What the caller and the ticker thread share.
struct Shared {
    total: u64,
    unit: String,
    pos: std::sync::atomic::AtomicU64,
    /// When the last line was printed (the start before the first).
    last: std::sync::Mutex<std::time::Instant>,
    start: std::time::Instant,
    /// Shown only once it lasts: the bar after [`QUIET_BAR_S`], the first
    /// line after [`log_every_s`], the last line only after one before.
    quiet: bool,
    printed: std::sync::atomic::AtomicBool,
    stop: std::sync::Mutex<bool>,
    wake: std::sync::Condvar,
}

/// Seconds between plain progress lines, unless `FLOCKFORM_PROGRESS_S`
/// says otherwise ([`log_every_s`]).
pub const LOG_EVERY_S: f64 = 10.0;

/// The environment variable that sets the seconds between plain progress
/// lines (a positive number; default [`LOG_EVERY_S`]).
pub const PROGRESS_ENV: &str = "FLOCKFORM_PROGRESS_S";

/// Seconds between plain progress lines: `FLOCKFORM_PROGRESS_S` when it
/// is a positive number of seconds (at most a day), else
/// [`LOG_EVERY_S`] (with a warning once when it is set but unusable).
pub fn log_every_s() -> f64 {
    static EVERY: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *EVERY.get_or_init(|| {
        let Some(v) = std::env::var_os(PROGRESS_ENV) else {
            return LOG_EVERY_S;
        };
        match v.to_str().and_then(|t| t.trim().parse::<f64>().ok()) {
            Some(s) if s > 0.0 && s <= 86_400.0 => s,
            _ => {
                eprintln!(
                    "warning: {PROGRESS_ENV}={} is not a number of seconds in (0, 86400]; progress lines come every {LOG_EVERY_S} s",
                    v.to_string_lossy()
                );
                LOG_EVERY_S
            }
        }
    })
}

/// Seconds before a quiet progress ([`Progress::quiet`]) shows its bar.
const QUIET_BAR_S: f64 = 1.0;

impl Shared {
    /// Prints the line for `pos` when one is due (`end`: the last one).
    fn line(&self, pos: u64, end: bool) {
        use std::sync::atomic::Ordering::Relaxed;
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        let due = last.elapsed().as_secs_f64() >= log_every_s();
        let last_line = end && (!self.quiet || self.printed.load(Relaxed));
        if due || last_line {
            *last = std::time::Instant::now();
            self.printed.store(true, Relaxed);
            eprintln!(
                "progress: {pos}/{} {} ({:.0} s)",
                self.total,
                self.unit,
                self.start.elapsed().as_secs_f64()
            );
        }
    }
}

impl Progress {
    /// Progress over `total` `unit`s.
    pub fn new(total: u64, unit: &str) -> Self {
        Self::with(total, unit, false)
    }

    /// [`Progress::new`] for work that is usually short (route planning):
    /// nothing is shown unless it lasts — a bar after a second, the first
    /// line after [`log_every_s`].
    pub fn quiet(total: u64, unit: &str) -> Self {
        Self::with(total, unit, true)
    }

    fn with(total: u64, unit: &str, quiet: bool) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let target = match quiet {
                true => indicatif::ProgressDrawTarget::hidden(),
                false => indicatif::ProgressDrawTarget::stderr(),
            };
            let bar = indicatif::ProgressBar::with_draw_target(Some(total), target);
            if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {unit} {{elapsed}} (eta {{eta}})"
            )) {
                bar.set_style(style);
            }
            bar
        });
        let now = std::time::Instant::now();
        let shared = std::sync::Arc::new(Shared {
            total,
            unit: unit.to_string(),
            pos: 0.into(),
            last: std::sync::Mutex::new(now),
            start: now,
            quiet,
            printed: false.into(),
            stop: std::sync::Mutex::new(false),
            wake: std::sync::Condvar::new(),
        });
        let ticker = {
            let (shared, bar) = (shared.clone(), bar.clone());
            std::thread::Builder::new()
                .name("progress".into())
                .spawn(move || tick(&shared, bar))
                .ok()
        };
        Self {
            bar,
            shared,
            ticker: std::sync::Mutex::new(ticker),
        }
    }
    /// Advances by one (from any thread).
    pub fn inc(&self) {
        let p = self
            .shared
            .pos
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            + 1;
        self.show(p);
    }
    /// Moves to `pos` (from any thread; never back).
    pub fn set_position(&self, pos: u64) {
        let p = self
            .shared
            .pos
            .fetch_max(pos, std::sync::atomic::Ordering::Relaxed)
            .max(pos);
        self.show(p);
    }
    fn show(&self, pos: u64) {
        match &self.bar {
            Some(b) => b.set_position(pos),
            None => self.shared.line(pos, pos == self.shared.total),
        }
    }
    /// Stops the ticker and clears the bar (a terminal), or says nothing
    /// more (a log).
    pub fn finish(&self) {
        *self.shared.stop.lock().unwrap_or_else(|p| p.into_inner()) = true;
        self.shared.wake.notify_all();
        let ticker = self.ticker.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(t) = ticker {
            let _ = t.join();
        }
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The ticker thread: every [`QUIET_BAR_S`] (or [`log_every_s`] when
/// shorter) until stopped, redraws the bar (shown once a quiet one has
/// lasted) or prints a line when one is due.
fn tick(shared: &Shared, bar: Option<indicatif::ProgressBar>) {
    let every = std::time::Duration::from_secs_f64(QUIET_BAR_S.min(log_every_s()));
    let mut stop = shared.stop.lock().unwrap_or_else(|p| p.into_inner());
    while !*stop {
        stop = match shared.wake.wait_timeout(stop, every) {
            Ok((g, _)) => g,
            Err(p) => p.into_inner().0,
        };
        if *stop {
            break;
        }
        let pos = shared.pos.load(std::sync::atomic::Ordering::Relaxed);
        match &bar {
            Some(b) => {
                if b.is_hidden() && shared.start.elapsed().as_secs_f64() >= QUIET_BAR_S {
                    b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                }
                b.tick();
            }
            None => shared.line(pos, false),
        }
    }
}

/// Route planning's progress for `Scenario::prepare_observed`: a quiet
/// [`Progress`] over the searches, made when they start (shown only when
/// the planning lasts: thousands of groups on a large map).
#[derive(Default)]
pub struct RoutesProgress(std::sync::OnceLock<Progress>);

impl RoutesProgress {
    /// Reports `done` of `total` searches (the library's
    /// `scenario::OnRoutes`).
    pub fn report(&self, done: usize, total: usize) {
        if total > 0 {
            self.0
                .get_or_init(|| Progress::quiet(total as u64, "routes planned"))
                .set_position(done as u64);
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
    /// The library's drawing options, checked (bad flags are bad input).
    pub fn options(&self) -> anyhow::Result<DrawOptions> {
        let o = DrawOptions {
            times: self.times.clone(),
            fps: self.fps,
            gif_width: self.gif_width,
        };
        o.check().map_err(BadInput)?;
        Ok(o)
    }
}
