//! Parameter sweeps: a plan file ([`SweepPlan`]) names a base scene,
//! methods, seeds and axes; [`Sweep::prepare`] expands and checks it (a
//! value out of range is refused before any run, naming its plan line);
//! [`Sweep::run_in`] runs the missing runs of one shard in parallel into a
//! folder, appending a row per finished run to `runs.jsonl` and
//! `runs.csv` (resumable: killed at any moment, the same command completes
//! it; a changed plan is refused), then writes the aggregates
//! (`summary.csv`, `table.md`, a plot per metric and axis) and the record
//! of what ran (`plan.toml`, `meta.json`). [`merge`] joins shard folders
//! into exactly the files an unsharded sweep writes.
//!
//! No scheduler of our own: shards (`--shard K/N`, or Slurm's job-array
//! variables) split the runs deterministically, and any engine that starts
//! N processes runs a sweep.

mod merge;
pub mod plan;
mod report;

pub use merge::{MergeReport, merge};
pub use plan::{Axis, Base, Cell, PlanError, Setting, SweepPlan};

use super::journal::{Journal, JournalError};
use super::{CompareSpec, Speeds};
use crate::guidance::GuidanceMode;
use crate::math::Fnv1a;
use crate::metrics::RunMetrics;
use crate::robot::RobotPreset;
use crate::run::{RunOptions, Runner};
use crate::scenario::Scenario;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// The journal of a sweep folder (one row per finished run).
pub const ROWS: &str = "runs.jsonl";

/// One deterministic part of a sweep: runs whose index (in plan order:
/// cells, then methods, then seeds) is `index` modulo `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0 to `count − 1`.
    pub index: u64,
    /// Number of shards, ≥ 1.
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// `K/N` (0 ≤ K < N), or `slurm`: the job array's
    /// `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT` (from `env`,
    /// e.g. `std::env::var`), the array's ids being 0 to N − 1.
    pub fn parse(s: &str, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard, String> {
        let s = s.trim();
        if s == "slurm" {
            let get = |k: &str| {
                env(k).ok_or_else(|| format!("--shard slurm: {k} is not set\n  hint: run it inside a Slurm job array (sbatch --array=0-(N-1)), or give --shard K/N"))
            };
            let (id, n) = (get("SLURM_ARRAY_TASK_ID")?, get("SLURM_ARRAY_TASK_COUNT")?);
            return Shard::parse(&format!("{id}/{n}"), &|_| None).map_err(|e| {
                format!("--shard slurm: SLURM_ARRAY_TASK_ID={id}, SLURM_ARRAY_TASK_COUNT={n}: {e}\n  hint: submit the array as --array=0-(N-1)")
            });
        }
        let bad = || {
            format!(
                "`{s}` is not a shard\n  hint: write K/N with 0 ≤ K < N (e.g. --shard 0/4), or `slurm`"
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { index: k, count: n })
    }

    fn holds(&self, i: usize) -> bool {
        i as u64 % self.count == self.index
    }
}

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepJob {
    /// Index of its cell in [`SweepPlan::cells`].
    pub cell: usize,
    /// Method.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// Stable id: a hash of the sweep's key, the cell's values, the method
    /// and the seed.
    pub run_id: String,
}

/// A run's outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// It ran.
    Ok,
    /// Its scene was refused (the reason says why).
    Refused,
}

/// One row of `runs.jsonl` / `runs.csv`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepRow {
    /// [`SweepJob::run_id`].
    pub run_id: String,
    /// The cell's value of every axis.
    pub axes: BTreeMap<String, serde_json::Value>,
    /// Method.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// Ran, or refused.
    pub status: Status,
    /// Why it was refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The generator parameters the scene was made with, when they vary by
    /// seed (`randomize`, `perturb`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: BTreeMap<String, String>,
    /// Hash of the final poses.
    pub state_hash: Option<String>,
    /// What the run measured ([`RunMetrics`]), its step timings moved to
    /// `timings` (so rows of one run are equal on any machine).
    pub metrics: Option<RunMetrics>,
    /// Machine-dependent timings (not reproducible).
    pub timings: RowTimings,
}

/// A run's timings: what differs between two runs of the same job.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RowTimings {
    /// Wall-clock time of the run (making the scene included), s.
    pub wall_s: f64,
    /// Mean compute time per step, ms.
    pub step_mean_ms: Option<f64>,
    /// 95th percentile of the compute time per step, ms.
    pub step_p95_ms: Option<f64>,
    /// Longest step, ms.
    pub step_max_ms: Option<f64>,
}

impl crate::experiment::journal::Row for SweepRow {
    fn id(&self) -> String {
        format!("run {}", self.run_id)
    }
}

/// Rows are equal when they differ only in their timings (a run made
/// twice, on two machines).
impl PartialEq for SweepRow {
    fn eq(&self, other: &Self) -> bool {
        let same = |r: &SweepRow| SweepRow {
            timings: RowTimings::default(),
            ..r.clone()
        };
        serde_json::to_value(same(self)).ok() == serde_json::to_value(same(other)).ok()
    }
}

impl RowTimings {
    /// The timings' CSV columns, in order.
    pub const COLUMNS: [&'static str; 4] = ["wall_s", "step_mean_ms", "step_p95_ms", "step_max_ms"];
}

/// Why a sweep failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A problem in the plan, placed at its line.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// Other bad input: the message names it and the fix.
    #[error("{0}")]
    Bad(String),
    /// The folder holds another sweep's runs, or an unreadable journal.
    #[error("{source}\n  hint: give another --out, or delete {} to start this sweep over", path.display())]
    Journal {
        /// The journal.
        path: PathBuf,
        /// What is wrong with it.
        #[source]
        source: JournalError,
    },
    /// Reading or writing a file failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done, with the path.
        what: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Stopped before every run finished; what finished is kept.
    #[error("interrupted: {done} of {total} runs of this shard done, kept in {}\n  hint: run the same command again to resume", journal.display())]
    Interrupted {
        /// Runs done.
        done: usize,
        /// Runs in the shard.
        total: usize,
        /// The journal.
        journal: PathBuf,
    },
}

fn io_err(what: String) -> impl FnOnce(std::io::Error) -> SweepError {
    move |source| SweepError::Io { what, source }
}

/// Calls a sweep makes as it goes (from any thread; nothing by default).
pub trait SweepProgress: Sync {
    /// Checking `cells` cells begins.
    fn checking(&self, cells: u64) {
        let _ = cells;
    }
    /// One cell was checked.
    fn checked(&self) {}
    /// Running begins: `todo` runs, `kept` of this shard's `total` done.
    fn running(&self, todo: u64, kept: usize, total: usize) {
        let _ = (todo, kept, total);
    }
    /// One run finished.
    fn finished(&self, row: &SweepRow) {
        let _ = row;
    }
    /// Every run finished (or the sweep stopped).
    fn done(&self) {}
}

impl SweepProgress for () {}

/// Which failed runs get pictures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Pictures {
    /// None.
    #[default]
    None,
    /// Each run that did not bring every agent home, collided or was
    /// refused to run: its sheet in `runs/RUN_ID/` (the run made again,
    /// bit-identical).
    Failed,
}

/// A prepared sweep: the plan expanded into cells and runs, each cell
/// checked.
pub struct Sweep {
    plan: SweepPlan,
    cells: Vec<Cell>,
    specs: Vec<CompareSpec>,
    jobs: Vec<SweepJob>,
    key: String,
}

impl Sweep {
    /// Expands `plan` and checks every cell before any run: each setting's
    /// value (a generator parameter out of its range, a run option that is
    /// not one, a scenario field that does not validate) is refused naming
    /// its plan line. When scenes do not vary by seed, each cell's scene is
    /// also made and planned for its first method and seed.
    pub fn prepare(plan: SweepPlan, progress: &dyn SweepProgress) -> Result<Sweep, SweepError> {
        let cells = plan.cells();
        let mut specs = Vec::with_capacity(cells.len());
        let mut fixed = base_spec(&plan);
        for s in &plan.fixed {
            apply(&plan, &mut fixed, s).map_err(|m| at(&plan, s.line, m))?;
        }
        check_params(&plan, &fixed, &plan.fixed)?;
        for cell in &cells {
            let mut spec = fixed.clone();
            for s in cell {
                apply(&plan, &mut spec, s).map_err(|m| at(&plan, s.line, m))?;
            }
            check_params(&plan, &spec, cell)?;
            specs.push(spec);
        }
        progress.checking(cells.len() as u64);
        let (m0, s0) = (plan.methods[0].clone(), plan.seeds[0]);
        let checks: Vec<Result<(), SweepError>> = specs
            .par_iter()
            .zip(&cells)
            .map(|(spec, cell)| {
                let tolerant = spec.randomize || spec.perturb.is_some_and(|p| p > 0.0);
                let r = if tolerant {
                    Ok(())
                } else {
                    spec.prepare_run(&m0, s0).map(|_| ()).map_err(|e| {
                        let line = cell.first().map_or(0, |s| s.line);
                        at(
                            &plan,
                            line,
                            format!("the cell {} is refused:\n{e}", describe(cell)),
                        )
                    })
                };
                progress.checked();
                r
            })
            .collect();
        checks.into_iter().collect::<Result<Vec<()>, _>>()?;
        let key = sweep_key(&plan)?;
        let mut jobs = Vec::new();
        for (c, cell) in cells.iter().enumerate() {
            for m in &plan.methods {
                for &seed in &plan.seeds {
                    jobs.push(SweepJob {
                        cell: c,
                        method: m.clone(),
                        seed,
                        run_id: run_id(&key, cell, m, seed),
                    });
                }
            }
        }
        Ok(Sweep {
            plan,
            cells,
            specs,
            jobs,
            key,
        })
    }

    /// The plan.
    pub fn plan(&self) -> &SweepPlan {
        &self.plan
    }

    /// Every run, in plan order.
    pub fn jobs(&self) -> &[SweepJob] {
        &self.jobs
    }

    /// The runs of `shard`.
    pub fn shard_jobs(&self, shard: Shard) -> Vec<&SweepJob> {
        self.jobs
            .iter()
            .enumerate()
            .filter(|(i, _)| shard.holds(*i))
            .map(|(_, j)| j)
            .collect()
    }

    /// A hash of what every run depends on and a plan may not change: the
    /// version, the base scene (a file's text, a map's YAML), the fixed
    /// settings and the axis names. Seeds, methods and axis values may
    /// grow: only the missing runs run.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Runs `job` (its scene made, checked and planned): its row.
    pub fn run_job(&self, job: &SweepJob) -> SweepRow {
        let spec = &self.specs[job.cell];
        let clock = std::time::Instant::now();
        let mut row = SweepRow {
            run_id: job.run_id.clone(),
            axes: axes_of(&self.cells[job.cell]),
            method: job.method.clone(),
            seed: job.seed,
            status: Status::Refused,
            reason: None,
            params: BTreeMap::new(),
            state_hash: None,
            metrics: None,
            timings: RowTimings::default(),
        };
        if spec.randomize || spec.perturb.is_some_and(|p| p > 0.0) || spec.pairs.is_some() {
            row.params = spec.seed_params(job.seed).1.into_iter().collect();
        }
        let outcome = spec.prepare_run(&job.method, job.seed).and_then(|p| {
            let runner = Runner::new(&p.scenario).plan(&p.plan).options(RunOptions {
                serial: true,
                ..RunOptions::default()
            });
            runner.run(&mut []).map_err(|e| match e {
                crate::run::RunError::Scenario(e) => e,
                crate::run::RunError::Sink(e) => unreachable!("no sinks: {e}"),
            })
        });
        match outcome {
            Ok(o) => {
                row.status = Status::Ok;
                row.state_hash = Some(o.summary.state_hash.clone());
                let mut m = o.summary.metrics.clone();
                row.timings.step_mean_ms = m.step_mean_ms.take();
                row.timings.step_p95_ms = m.step_p95_ms.take();
                row.timings.step_max_ms = m.step_max_ms.take();
                row.metrics = Some(m);
            }
            Err(e) => row.reason = Some(e.to_string()),
        }
        row.timings.wall_s = clock.elapsed().as_secs_f64();
        row
    }

    /// Runs what `out`'s journal lacks of `shard`, appending each row as
    /// it finishes, then writes the folder's files (aggregates over the
    /// shard's rows). `command` is recorded in `meta.json`. A set `stop`
    /// ends it with [`SweepError::Interrupted`] once runs under way finish.
    /// The same as [`Sweep::open`], each of [`SweepFolder::todo`] run with
    /// [`Sweep::run_job`] in parallel and [`SweepFolder::record`]ed, then
    /// [`SweepFolder::finish`].
    pub fn run_in(
        &self,
        out: &Path,
        shard: Shard,
        pictures: Pictures,
        command: &[String],
        stop: &AtomicBool,
        progress: &dyn SweepProgress,
    ) -> Result<Vec<SweepRow>, SweepError> {
        let folder = self.open(out, shard)?;
        let todo = folder.todo();
        progress.running(todo.len() as u64, folder.kept(), folder.mine.len());
        let failure: Mutex<Option<SweepError>> = Mutex::new(None);
        todo.par_iter().for_each(|job| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let row = self.run_job(job);
            progress.finished(&row);
            if let Err(e) = folder.record(row) {
                let mut f = failure.lock().unwrap_or_else(|p| p.into_inner());
                f.get_or_insert(e);
                stop.store(true, Ordering::Relaxed);
            }
        });
        progress.done();
        if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e);
        }
        folder.finish(pictures, command)
    }

    /// Opens `out` for `shard`'s runs: the folder made and locked (one
    /// sweep at a time; another process is refused, named), its journal
    /// read (a journal of another plan is refused) and `plan.toml` written.
    /// The caller runs [`SweepFolder::todo`] anywhere (here, in worker
    /// processes, on a cluster: [`Sweep::run_job`] of the same plan gives
    /// the same row), hands each row to [`SweepFolder::record`] as it
    /// comes, and ends with [`SweepFolder::finish`].
    pub fn open(&self, out: &Path, shard: Shard) -> Result<SweepFolder<'_>, SweepError> {
        self.open_as(SweepRef::Borrowed(self), out, shard)
    }

    /// [`Sweep::open`] for a caller that keeps the sweep in an [`Arc`]
    /// (the folder holds it: no borrow to outlive).
    pub fn open_shared(
        self: &Arc<Self>,
        out: &Path,
        shard: Shard,
    ) -> Result<SweepFolder<'static>, SweepError> {
        self.open_as(SweepRef::Shared(Arc::clone(self)), out, shard)
    }

    fn open_as<'s>(
        &self,
        sweep: SweepRef<'s>,
        out: &Path,
        shard: Shard,
    ) -> Result<SweepFolder<'s>, SweepError> {
        let started = now_utc();
        crate::run::create_out_dir(out).map_err(|e| match e {
            crate::run::FolderError::Bad(m) => SweepError::Bad(m),
            crate::run::FolderError::Io { what, source } => SweepError::Io { what, source },
        })?;
        let lock = crate::run::FolderLock::acquire(out).map_err(folder_err)?;
        let path = out.join(ROWS);
        let (journal, kept) =
            Journal::open_rows::<SweepRow>(&path, &self.key).map_err(|e| SweepError::Journal {
                path: path.clone(),
                source: e,
            })?;
        report::remove(&out.join("table.md"))?;
        write_whole(&out.join("plan.toml"), &self.plan.resolved_toml(&self.key))?;
        let mine: Vec<SweepJob> = self.shard_jobs(shard).into_iter().cloned().collect();
        let have: BTreeMap<String, SweepRow> =
            kept.into_iter().map(|r| (r.run_id.clone(), r)).collect();
        let todo: Vec<SweepJob> = mine
            .iter()
            .filter(|j| !have.contains_key(&j.run_id))
            .cloned()
            .collect();
        let csv = report::LiveCsv::start(
            &out.join("runs.csv"),
            &self.plan.axis_names(),
            have.values(),
        )?;
        Ok(SweepFolder {
            sweep,
            out: out.to_path_buf(),
            shard,
            started,
            _lock: lock,
            journal,
            path,
            mine,
            todo,
            live: Mutex::new((have, csv)),
        })
    }
    /// Each failed run of `rows` made again (bit-identical) with its sheet
    /// into `out/runs/RUN_ID/`.
    #[cfg(feature = "render")]
    fn draw_failed(&self, out: &Path, rows: &[SweepRow]) -> Result<(), SweepError> {
        let failed: Vec<&SweepJob> = self
            .jobs
            .iter()
            .filter(|j| {
                rows.iter()
                    .any(|r| r.run_id == j.run_id && report::failed(r))
            })
            .collect();
        failed
            .par_iter()
            .map(|job| {
                let dir = out.join("runs").join(&job.run_id);
                let spec = &self.specs[job.cell];
                let folder = crate::run::RunFolder::begin(&dir).map_err(folder_err)?;
                let Ok(p) = spec.prepare_run(&job.method, job.seed) else {
                    folder.abandon();
                    return Ok(());
                };
                folder
                    .write("scenario.toml", &p.scenario.to_toml())
                    .map_err(folder_err)?;
                let outputs =
                    crate::run::Outputs::parse(&["sheet".into()], &["sheet"], "--pictures")
                        .map_err(SweepError::Bad)?;
                let every = RunOptions::default().record_every_for(&p.scenario);
                let mut sinks = outputs.sinks(
                    folder.stage(),
                    every,
                    &crate::run::draw::DrawOptions::default(),
                );
                let outcome = Runner::new(&p.scenario)
                    .plan(&p.plan)
                    .options(RunOptions {
                        serial: true,
                        record_every: Some(every),
                        ..RunOptions::default()
                    })
                    .run(&mut sinks)
                    .map_err(|e| SweepError::Bad(e.to_string()))?;
                folder.commit(&outcome.summary).map_err(folder_err)?;
                Ok(())
            })
            .collect::<Result<Vec<()>, SweepError>>()?;
        Ok(())
    }

    #[cfg(not(feature = "render"))]
    fn draw_failed(&self, _: &Path, _: &[SweepRow]) -> Result<(), SweepError> {
        Err(SweepError::Bad(
            "--pictures needs pictures, and this build has none\n  hint: build with the `render` feature".into(),
        ))
    }
}

/// The sweep a [`SweepFolder`] belongs to: borrowed, or shared.
enum SweepRef<'s> {
    Borrowed(&'s Sweep),
    Shared(Arc<Sweep>),
}

impl std::ops::Deref for SweepRef<'_> {
    type Target = Sweep;
    fn deref(&self) -> &Sweep {
        match self {
            SweepRef::Borrowed(s) => s,
            SweepRef::Shared(s) => s,
        }
    }
}

/// A sweep folder open for one shard's runs ([`Sweep::open`]): locked
/// until it is finished or dropped.
pub struct SweepFolder<'s> {
    sweep: SweepRef<'s>,
    out: PathBuf,
    shard: Shard,
    started: String,
    _lock: crate::run::FolderLock,
    journal: Journal,
    path: PathBuf,
    mine: Vec<SweepJob>,
    todo: Vec<SweepJob>,
    /// The rows so far by run id, and the live `runs.csv`.
    live: Mutex<(BTreeMap<String, SweepRow>, report::LiveCsv)>,
}

impl SweepFolder<'_> {
    /// The shard's runs the folder does not hold yet, in plan order.
    pub fn todo(&self) -> &[SweepJob] {
        &self.todo
    }

    /// How many of the shard's runs the folder already held.
    pub fn kept(&self) -> usize {
        self.mine.len() - self.todo.len()
    }

    /// Appends a finished run's row to `runs.jsonl` and `runs.csv`. A row
    /// that is not one of the shard's runs, or one already recorded, is
    /// refused ([`SweepError::Bad`]).
    pub fn record(&self, row: SweepRow) -> Result<(), SweepError> {
        if !self.mine.iter().any(|j| j.run_id == row.run_id) {
            return Err(SweepError::Bad(format!(
                "run {} is not a run of this sweep's shard {}\n  hint: rows come from Sweep::run_job of the same plan",
                row.run_id, self.shard
            )));
        }
        let mut live = self.live.lock().unwrap_or_else(|p| p.into_inner());
        if live.0.contains_key(&row.run_id) {
            return Err(SweepError::Bad(format!(
                "run {} was recorded already",
                row.run_id
            )));
        }
        self.journal
            .append_row(&row)
            .map_err(|e| SweepError::Journal {
                path: self.path.clone(),
                source: e,
            })?;
        live.1.append(&row)?;
        live.0.insert(row.run_id.clone(), row);
        Ok(())
    }

    /// Writes the folder's files once every run of the shard is recorded
    /// (aggregates over the shard's rows; `meta.json` with `command`), and
    /// draws the failed runs' pictures when asked; the shard's rows in
    /// plan order. Runs missing: [`SweepError::Interrupted`] (the journal
    /// keeps what was recorded).
    pub fn finish(
        self,
        pictures: Pictures,
        command: &[String],
    ) -> Result<Vec<SweepRow>, SweepError> {
        let sweep = self.sweep;
        let (have, _) = self.live.into_inner().unwrap_or_else(|p| p.into_inner());
        let mine = self.mine;
        let rows: Vec<SweepRow> = mine
            .iter()
            .filter_map(|j| have.get(&j.run_id).cloned())
            .collect();
        if rows.len() < mine.len() {
            return Err(SweepError::Interrupted {
                done: rows.len(),
                total: mine.len(),
                journal: self.path,
            });
        }
        drop(self.journal);
        let extra: Vec<SweepRow> = have
            .values()
            .filter(|r| !mine.iter().any(|j| j.run_id == r.run_id))
            .cloned()
            .collect();
        let out = &self.out;
        if pictures == Pictures::Failed {
            sweep.draw_failed(out, &rows)?;
        }
        let meta = serde_json::json!({
            "flockform_version": env!("CARGO_PKG_VERSION"),
            "command": command,
            "started_utc": self.started,
            "finished_utc": now_utc(),
            "shard": self.shard.to_string(),
            "key": sweep.key,
            "runs_in_plan": sweep.jobs.len(),
            "runs_in_shard": mine.len(),
            "runs_this_session": self.todo.len(),
            "threads": rayon::current_num_threads(),
        });
        report::write_folder(out, &sweep.plan, &sweep.key, &rows, &extra, &meta)?;
        Ok(rows)
    }
}

fn folder_err(e: crate::run::FolderError) -> SweepError {
    match e {
        crate::run::FolderError::Bad(m) => SweepError::Bad(m),
        crate::run::FolderError::Io { what, source } => SweepError::Io { what, source },
    }
}

/// The plan's error at `line`.
fn at(plan: &SweepPlan, line: usize, message: String) -> SweepError {
    SweepError::Plan(PlanError {
        file: plan.path.clone(),
        line: (line > 0).then_some(line),
        message,
        hint: String::new(),
    })
}

/// `name = value, …` of a cell.
fn describe(cell: &Cell) -> String {
    if cell.is_empty() {
        return "(no axes)".into();
    }
    cell.iter()
        .map(|s| format!("{} = {}", s.name, s.value))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The comparison spec every cell starts from: the base scene, methods
/// and first seed.
fn base_spec(plan: &SweepPlan) -> CompareSpec {
    let mut spec = CompareSpec::new("", 1);
    spec.methods = plan.methods.clone();
    match &plan.base {
        Base::Named { arg, .. } => spec.scenario = arg.clone(),
        Base::Map {
            map, start, goal, ..
        } => {
            spec.scenario = map.clone();
            spec.base = Some((
                Box::new(Scenario::on_map(map, *start, *goal)),
                format!("map {map}"),
            ));
        }
        Base::MapPairs {
            map, min_distance, ..
        } => {
            spec.scenario = map.clone();
            let agents = Scenario::default().agents;
            spec.pairs = Some(crate::experiment::pairs::MapPairs::new(
                map,
                *min_distance,
                agents,
            ));
        }
    }
    spec
}

/// A setting's value as generator-parameter text.
fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Applies one setting to a cell's spec.
fn apply(plan: &SweepPlan, spec: &mut CompareSpec, s: &Setting) -> Result<(), String> {
    let name = s.name.as_str();
    let text = || {
        s.value
            .as_str()
            .ok_or_else(|| format!("`{name}` takes a string, not {}", s.value))
    };
    let number = || {
        s.value
            .as_float()
            .or_else(|| s.value.as_integer().map(|i| i as f64))
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{name}` takes a number, not {}", s.value))
    };
    if let Some(p) = name.strip_prefix("param.") {
        spec.params.retain(|(k, _)| k != p);
        spec.params.push((p.to_string(), value_text(&s.value)));
        return Ok(());
    }
    match name {
        "scenario" => {
            spec.scenario = plan.resolve_scene(text()?);
            spec.base = None;
        }
        "guidance" => {
            spec.guidance = Some(match text()? {
                "route" => GuidanceMode::Route,
                "none" => GuidanceMode::None,
                g => {
                    return Err(format!(
                        "`{g}` is not a guidance mode: use `route` or `none`"
                    ));
                }
            })
        }
        "robot" => {
            let r = text()?;
            spec.robot = Some(RobotPreset::named(r).ok_or_else(|| {
                format!("`{r}` is not a robot preset: use `ideal`, `wheeled` or `noisy`")
            })?)
        }
        "perturb" => {
            let p = number()?;
            if !(0.0..=crate::scenario::MAX_PERTURB).contains(&p) {
                return Err(format!(
                    "perturb = {p} is out of range: valid range is [0, {}] m",
                    crate::scenario::MAX_PERTURB
                ));
            }
            spec.perturb = Some(p)
        }
        "randomize" => {
            spec.randomize = s
                .value
                .as_bool()
                .ok_or_else(|| format!("`randomize` takes true or false, not {}", s.value))?
        }
        "speeds" => {
            spec.speeds = match &s.value {
                toml::Value::Array(_) => {
                    let v: Vec<f64> = s
                        .value
                        .as_array()
                        .into_iter()
                        .flatten()
                        .filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                        .collect();
                    v.iter()
                        .map(|x| x.to_string())
                        .collect::<Vec<_>>()
                        .join(",")
                        .parse::<Speeds>()?
                }
                _ => text()?.parse::<Speeds>()?,
            }
        }
        "agents" => {
            spec.agents = Some(
                s.value
                    .as_integer()
                    .filter(|&n| (1..=1_000_000).contains(&n))
                    .ok_or_else(|| format!("`agents` takes a whole number ≥ 1, not {}", s.value))?
                    as usize,
            );
            if let (Some(p), Some(n)) = (&mut spec.pairs, spec.agents) {
                *p = crate::experiment::pairs::MapPairs::new(&p.map, p.min_distance, n);
            }
        }
        _ => {
            spec.fields.retain(|(k, _)| k != name);
            spec.fields.push((name.to_string(), s.value.clone()));
        }
    }
    Ok(())
}

/// Each generator parameter among `settings` checked alone against its
/// range (placed at its line); a parameter for a scene that is not a
/// generator is refused.
fn check_params(
    plan: &SweepPlan,
    spec: &CompareSpec,
    settings: &[Setting],
) -> Result<(), SweepError> {
    for s in settings {
        let Some(p) = s.name.strip_prefix("param.") else {
            continue;
        };
        let Some(g) = spec.generator() else {
            return Err(at(
                plan,
                s.line,
                format!(
                    "`{}` is a generator parameter, and the scene `{}` is not a generator\n  hint: set a scenario field by its dotted path instead, or use one of: {}",
                    s.name,
                    spec.scenario,
                    crate::scenario::generators::GENERATORS
                        .iter()
                        .map(|g| g.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        };
        g.check_params(&[(p.to_string(), value_text(&s.value))])
            .map_err(|e| at(plan, s.line, e.to_string()))?;
    }
    Ok(())
}

/// The sweep's key ([`Sweep::key`]).
fn sweep_key(plan: &SweepPlan) -> Result<String, SweepError> {
    let mut h = Fnv1a::default();
    h.write(env!("CARGO_PKG_VERSION").as_bytes());
    h.write(b"\0sweep\0");
    let read = |p: &str| std::fs::read(p).map_err(io_err(format!("reading {p}")));
    match &plan.base {
        Base::Named { arg, .. } if Path::new(arg).is_file() => h.write(&read(arg)?),
        Base::Named { arg, .. } => h.write(arg.as_bytes()),
        Base::Map {
            map, start, goal, ..
        } => {
            h.write(&read(map)?);
            h.write(format!("{start:?}{goal:?}").as_bytes());
        }
        Base::MapPairs {
            map, min_distance, ..
        } => {
            h.write(&read(map)?);
            h.write(format!("pairs {min_distance:?}").as_bytes());
        }
    }
    let mut fixed: Vec<String> = plan
        .fixed
        .iter()
        .map(|s| format!("{}={}", s.name, s.value))
        .collect();
    fixed.sort();
    for f in fixed {
        h.write(f.as_bytes());
        h.write(b"\0");
    }
    h.write(b"\0axes\0");
    for a in plan.axis_names() {
        h.write(a.as_bytes());
        h.write(b"\0");
    }
    Ok(format!("{:016x}", h.0))
}

/// [`SweepJob::run_id`].
pub fn run_id(key: &str, cell: &Cell, method: &str, seed: u64) -> String {
    let mut h = Fnv1a::default();
    h.write(key.as_bytes());
    for s in cell {
        h.write(format!("\0{}={}", s.name, s.value).as_bytes());
    }
    h.write(format!("\0{method}\0{seed}").as_bytes());
    format!("{:016x}", h.0)
}

/// A cell's values as JSON, by axis name.
fn axes_of(cell: &Cell) -> BTreeMap<String, serde_json::Value> {
    cell.iter()
        .map(|s| {
            (
                s.name.clone(),
                serde_json::to_value(&s.value).unwrap_or_default(),
            )
        })
        .collect()
}

/// Writes a file whole or not at all: `NAME.tmp`, then renamed.
pub(crate) fn write_whole(path: &Path, text: &str) -> Result<(), SweepError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text).map_err(io_err(format!("writing {}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(io_err(format!("writing {}", path.display())))
}

/// The time now, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}
