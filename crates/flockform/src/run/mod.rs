//! Running one scenario with outputs: the one run pipeline of the library,
//! used by the CLI's `run`, by [`experiment`](crate::experiment) and by the
//! Python binding.
//!
//! A [`Runner`] builds the simulation (from the check's [`Plan`] when it
//! has one), steps it to its end or to a step budget, measures it with a
//! [`MetricsCollector`], and streams what happens to [`RunSink`]s: one call
//! per observed state ([`RunSink::step`]), per time-series row
//! ([`RunSink::series`]), per recorded frame ([`RunSink::frame`]: every
//! `record_every` steps and always the last state), per event
//! ([`RunSink::event`]) and once at the end ([`RunSink::finish`], with the
//! typed [`RunSummary`]). The files of a run folder are sinks
//! ([`sinks`], chosen by name through the [`outputs`] registry), and
//! [`RunFolder`] keeps a folder whole: files are staged and moved in when
//! the run succeeded, `summary.json` last.
//!
//! ```
//! use flockform::run::{RunOptions, Runner};
//! use flockform::scenario::{Overrides, Scenario, Source};
//!
//! let source = Source::Named { arg: "u-gap".into(), params: vec![], perturb: None };
//! let prepared = Scenario::prepare(&source, &Overrides { seed: Some(7), ..Default::default() })?;
//! let outcome = Runner::new(&prepared.scenario)
//!     .plan(&prepared.plan)
//!     .options(RunOptions { max_steps: Some(200), ..Default::default() })
//!     .run(&mut [])?; // or sinks: trajectory, recording, your own
//! println!("{} of {} home", outcome.summary.arrived, outcome.summary.agents);
//! assert_eq!(outcome.summary.steps, 200);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub(crate) mod folder;
mod lock;
pub mod outputs;
pub mod sinks;
mod stepper;
mod summary;

pub mod draw;

pub use folder::{FolderError, RunFolder, STAGE_DIR, TEMP_RECORDING, create_out_dir};
pub use lock::{FolderLock, LOCK_FILE};
pub use outputs::{OUTPUTS, OutputEntry, Outputs};
pub use stepper::{Stepper, StepperCheckpoint};
pub use summary::{GroupSummary, GuidanceSummary, RouteSummary, RunSummary, Timings};

use crate::metrics::{MetricsCollector, SeriesRow};
use crate::scenario::{Plan, Scenario, ScenarioError};
use crate::sim::record::Frame;
use crate::sim::{Event, Simulation};
use std::path::PathBuf;

/// Simulated time between recorded frames when
/// [`RunOptions::record_every`] is not given, s.
pub const RECORD_INTERVAL_S: f64 = 1.0;

/// How a [`Runner`] runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Most steps to take (`None`: until the scenario's stop rule, at the
    /// latest its time limit). A run stopped by it ends with
    /// [`StopReason::StepBudget`].
    pub max_steps: Option<u64>,
    /// Steps between recorded frames, ≥ 1 (`None`: every
    /// [`RECORD_INTERVAL_S`] of simulated time, at least every step).
    pub record_every: Option<u64>,
    /// Step the agents serially whatever their number (results are
    /// bit-identical either way; many runs at once parallelise over runs).
    pub serial: bool,
}

impl RunOptions {
    /// The steps between recorded frames for `sc`.
    pub fn record_every_for(&self, sc: &Scenario) -> u64 {
        self.record_every
            .unwrap_or_else(|| (RECORD_INTERVAL_S / sc.dt).round() as u64)
            .max(1)
    }
}

/// What a sink reports when it finishes: the files it wrote, each with an
/// optional label (`picture`, `replay`, `animation`: the files a person
/// opens first), and the wall-clock time it took at the end, s.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SinkReport {
    /// Files written, with a label for the ones worth naming.
    pub files: Vec<(Option<&'static str>, PathBuf)>,
    /// Wall-clock seconds spent in [`RunSink::finish`].
    pub finish_s: f64,
}

/// A consumer of a run as it goes: a file writer, a live view, a counter.
/// Every method has a default that does nothing, so a sink implements only
/// what it uses. An error stops the run (no further calls but none), and
/// the run reports it.
pub trait RunSink {
    /// The sink's name, for error messages.
    fn name(&self) -> &str;
    /// Whether [`frame`](Self::frame) is wanted (frames cost a copy of the
    /// state; none is made when no sink wants them).
    fn wants_frames(&self) -> bool {
        false
    }
    /// Called once before the first step, with the built simulation.
    fn begin(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let _ = sim;
        Ok(())
    }
    /// Called for the initial state and after every step.
    fn step(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        let _ = sim;
        Ok(())
    }
    /// Called per time-series row, as the collector emits them.
    fn series(&mut self, row: &SeriesRow, groups: usize) -> Result<(), SinkError> {
        let _ = (row, groups);
        Ok(())
    }
    /// Called per recorded frame (every `record_every` steps from step 0,
    /// and always the last state), after [`step`](Self::step) for that state.
    fn frame(&mut self, sim: &Simulation, frame: &Frame) -> Result<(), SinkError> {
        let _ = (sim, frame);
        Ok(())
    }
    /// Called per event, in the order the simulation logged them.
    fn event(&mut self, event: &Event) -> Result<(), SinkError> {
        let _ = event;
        Ok(())
    }
    /// Called once at the end, in the order the sinks were given (so a
    /// sink that reads another's file comes after it).
    fn finish(
        &mut self,
        sim: &Simulation,
        summary: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        let _ = (sim, summary);
        Ok(Vec::new())
    }
}

/// A borrowed sink is a sink, so a caller keeps its own and reads it after
/// the run (`vec![Box::new(&mut mine)]`).
impl<S: RunSink + ?Sized> RunSink for &mut S {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn wants_frames(&self) -> bool {
        (**self).wants_frames()
    }
    fn begin(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        (**self).begin(sim)
    }
    fn step(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        (**self).step(sim)
    }
    fn series(&mut self, row: &SeriesRow, groups: usize) -> Result<(), SinkError> {
        (**self).series(row, groups)
    }
    fn frame(&mut self, sim: &Simulation, frame: &Frame) -> Result<(), SinkError> {
        (**self).frame(sim, frame)
    }
    fn event(&mut self, event: &Event) -> Result<(), SinkError> {
        (**self).event(event)
    }
    fn finish(
        &mut self,
        sim: &Simulation,
        summary: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        (**self).finish(sim, summary)
    }
}

/// A sink's failure.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// Writing or reading a file failed.
    #[error("{what} {}", path.display())]
    Io {
        /// What was being done (`writing`, `creating`, …).
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Something the user can fix (bad drawing options, a mismatched
    /// recording), with the fix.
    #[error("{0}")]
    Bad(String),
    /// Drawing a picture failed.
    #[cfg(feature = "render")]
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
}

impl SinkError {
    /// An I/O failure `what`-ing `path`.
    pub fn io(what: &'static str, path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| SinkError::Io { what, path, source }
    }
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario is not valid (every problem, with file, line and fix).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A sink failed; the run stopped there.
    #[error("{0}")]
    Sink(#[from] SinkError),
}

/// The result of [`Runner::run`].
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// What the run measured.
    pub summary: RunSummary,
    /// Per sink, in order: its name and what it reported at the end.
    pub reports: Vec<(String, SinkReport)>,
}

/// Progress callback: (steps taken, steps the run may take at most).
pub type ProgressFn<'a> = Box<dyn FnMut(u64, u64) + 'a>;

/// Runs one scenario to its end, streaming to sinks.
pub struct Runner<'a> {
    sc: &'a Scenario,
    plan: Option<&'a Plan>,
    options: RunOptions,
    progress: Option<ProgressFn<'a>>,
    progress_every: u64,
}

impl<'a> Runner<'a> {
    /// A runner for `sc` (validated when it builds: an invalid scenario is
    /// a [`RunError::Scenario`]).
    pub fn new(sc: &'a Scenario) -> Self {
        Runner {
            sc,
            plan: None,
            options: RunOptions::default(),
            progress: None,
            progress_every: 50,
        }
    }

    /// Builds from the check's plan (its world and routes, not made again)
    /// when the plan is this scenario's.
    pub fn plan(mut self, plan: &'a Plan) -> Self {
        self.plan = Some(plan);
        self
    }

    /// Sets the options.
    pub fn options(mut self, options: RunOptions) -> Self {
        self.options = options;
        self
    }

    /// Calls `f(steps, max_steps)` every `every` steps (≥ 1) and at the end.
    pub fn on_progress(mut self, every: u64, f: impl FnMut(u64, u64) + 'a) -> Self {
        self.progress = Some(Box::new(f));
        self.progress_every = every.max(1);
        self
    }

    /// The most steps the run may take: the scenario's time limit, or the
    /// step budget if lower.
    pub fn max_steps(&self) -> u64 {
        let limit = (self.sc.time_limit_s() / self.sc.dt).ceil() as u64;
        self.options.max_steps.map_or(limit, |b| b.min(limit))
    }

    /// Runs, streaming to `sinks` in order; returns the summary and the
    /// sinks' reports. The first sink error stops the run and is returned.
    pub fn run(mut self, sinks: &mut [Box<dyn RunSink + '_>]) -> Result<RunOutcome, RunError> {
        let mut sim = match self.plan {
            Some(plan) => self.sc.build_planned(plan)?,
            None => self.sc.build()?,
        };
        if self.options.serial {
            sim.set_parallel_threshold(usize::MAX);
        }
        let every = self.options.record_every_for(self.sc);
        let total = self.max_steps();
        let budget = self.options.max_steps;
        let frames = sinks.iter().any(|s| s.wants_frames());
        let mut stream = Stream {
            sinks,
            frames,
            every,
            events: 0,
            last_frame: None,
        };
        for s in stream.sinks.iter_mut() {
            s.begin(&sim)?;
        }
        // The stepper observes the initial state and every state after a
        // step; the sinks get each observed state.
        let mut st = Stepper::from_sim(self.sc.clone(), sim, true);
        loop {
            stream.observed(&st.sim, &mut st.collector)?;
            if let Some(f) = self.progress.as_mut()
                && st.sim.steps() % self.progress_every == 0
            {
                f(st.sim.steps(), total);
            }
            if budget.is_some_and(|b| st.sim.steps() >= b) && !st.done() {
                break;
            }
            if !st.advance() {
                break;
            }
        }
        if let Some(f) = self.progress.as_mut() {
            f(st.sim.steps(), total);
        }
        // The last state is always a frame.
        if stream.frames && stream.last_frame != Some(st.sim.steps()) {
            let frame = st.sim.frame();
            for s in stream.sinks.iter_mut() {
                s.frame(&st.sim, &frame)?;
            }
        }
        let mut collector = std::mem::take(&mut st.collector);
        let summary = st.summary_with(&mut collector);
        // `finish` may add the last observation's row.
        stream.rows(&mut collector, st.sim.groups().len())?;
        let sim = st.sim;
        let mut reports = Vec::with_capacity(stream.sinks.len());
        for s in stream.sinks.iter_mut() {
            let clock = std::time::Instant::now();
            let files = s.finish(&sim, &summary)?;
            reports.push((
                s.name().to_string(),
                SinkReport {
                    files,
                    finish_s: clock.elapsed().as_secs_f64(),
                },
            ));
        }
        Ok(RunOutcome { summary, reports })
    }
}

/// The sinks and what has been delivered to them.
struct Stream<'s, 'b> {
    sinks: &'s mut [Box<dyn RunSink + 'b>],
    frames: bool,
    every: u64,
    events: usize,
    last_frame: Option<u64>,
}

impl Stream<'_, '_> {
    /// Delivers one observed state: the step, the new series rows, the
    /// frame when one is due, the new events.
    fn observed(
        &mut self,
        sim: &Simulation,
        collector: &mut MetricsCollector,
    ) -> Result<(), SinkError> {
        for s in self.sinks.iter_mut() {
            s.step(sim)?;
        }
        self.rows(collector, sim.groups().len())?;
        if self.frames && sim.steps() % self.every == 0 {
            let frame = sim.frame();
            for s in self.sinks.iter_mut() {
                s.frame(sim, &frame)?;
            }
            self.last_frame = Some(sim.steps());
        }
        let new = &sim.events()[self.events..];
        for e in new {
            for s in self.sinks.iter_mut() {
                s.event(e)?;
            }
        }
        self.events += new.len();
        Ok(())
    }

    /// Delivers the collector's pending time-series rows (and drops them).
    fn rows(&mut self, collector: &mut MetricsCollector, groups: usize) -> Result<(), SinkError> {
        for row in collector.drain_series() {
            for s in self.sinks.iter_mut() {
                s.series(&row, groups)?;
            }
        }
        Ok(())
    }
}
