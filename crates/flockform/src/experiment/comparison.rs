//! [`Comparison`]: every method on every seed of one scenario — the
//! library side of `flockform compare`, and what sweep drivers call.
//!
//! The pipeline: [`Comparison::prepare`] makes each seed's scene (a
//! generator's parameters drawn from the seed under `randomize`, the scene
//! perturbed under `perturb`), checks and plans it once per method (draws
//! the check refuses are recorded, not fatal, when scenes vary by seed),
//! and keys the comparison ([`Comparison::key`]); [`Comparison::run_in`]
//! runs what the folder's journal lacks in parallel (resuming bit-exact),
//! aggregates, tests pairwise against the first method, and writes the
//! folder (`table.md` last: it marks a finished comparison).

use super::journal::{Journal, JournalError};
use super::{
    Job, Paired, RunRecord, Table, aggregate, jobs, paired, paired_csv, paired_markdown,
    run_jobs_with, run_one_planned,
};
use crate::guidance::GuidanceMode;
use crate::methods::method_names;
use crate::robot::RobotPreset;
use crate::scenario::{self, Overrides, Plan, Scenario, ScenarioError, Source, Warning};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// Most seeds one comparison runs.
pub const MAX_SEEDS: u64 = 10_000;

/// The journal's file name in the comparison's folder.
pub const JOURNAL: &str = "journal.jsonl";

/// The speeds every method runs at.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Speeds {
    /// Each method at its own speeds (the scenario's, else the method's
    /// defaults: MDRRF-LS 0.11/0.117 m/s, the others 0.07/0.075 m/s).
    #[default]
    PerMethod,
    /// Every method at the speed pair in force for the first method listed.
    Matched,
    /// Every method at this (v_f, v_a), m/s, both > 0.
    Pair(f64, f64),
}

/// Fastest speed `--speeds` may give, m/s (the range of `[method]
/// formation_speed` and `agent_speed`).
const MAX_SPEED: f64 = 10.0;

impl std::str::FromStr for Speeds {
    type Err = String;
    /// `method`, `matched`, or `VF,VA` in m/s.
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "method" => Ok(Speeds::PerMethod),
            "matched" => Ok(Speeds::Matched),
            t => {
                let parts: Vec<&str> = t.split(',').map(str::trim).collect();
                // The range of `[method] formation_speed`/`agent_speed`.
                let num = |x: &str| {
                    x.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite() && *v > 0.0 && *v <= MAX_SPEED)
                };
                match parts.as_slice() {
                    [a, b] => match (num(a), num(b)) {
                        (Some(vf), Some(va)) => Ok(Speeds::Pair(vf, va)),
                        _ => Err(format!(
                            "`{t}` is not two speeds in (0, {MAX_SPEED}] m/s\n  hint: write VF,VA in m/s, e.g. 0.07,0.075"
                        )),
                    },
                    _ => Err(format!(
                        "`{t}` is not a speed setting\n  hint: use `method` (each method's own speeds), `matched` (the first method's pair for all) or VF,VA in m/s"
                    )),
                }
            }
        }
    }
}

/// Generator parameters (NAME, VALUE).
pub type Params = Vec<(String, String)>;

/// What a comparison runs.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareSpec {
    /// A scenario file, or a built-in or generator name.
    pub scenario: String,
    /// Generator parameters NAME=VALUE (fixed under `randomize`).
    pub params: Vec<(String, String)>,
    /// Draw every other generator parameter uniformly in its range from
    /// each seed (a generator only).
    pub randomize: bool,
    /// Perturb each seed's scene by up to this many metres, in [0, 0.5].
    pub perturb: Option<f64>,
    /// Methods, each once (paired tests are against the first).
    pub methods: Vec<String>,
    /// Number of seeds, 1 to [`MAX_SEEDS`].
    pub seeds: u64,
    /// First seed (seeds `first_seed`, `first_seed + 1`, …).
    pub first_seed: u64,
    /// Route guidance for every run (`None`: the scenario's).
    pub guidance: Option<GuidanceMode>,
    /// Speeds of every method.
    pub speeds: Speeds,
    /// Robot preset for every run (`None`: the scenario's robots).
    pub robot: Option<RobotPreset>,
    /// Agents per group for every run (`None`: the scenario's).
    pub agents: Option<usize>,
    /// Scenario fields set by dotted path before the other overrides
    /// ([`Scenario::set_fields`]), e.g. `("planner.t_h", 3.0)`.
    pub fields: Vec<(String, toml::Value)>,
    /// A scene made in memory (e.g. a ROS map with a start and a goal,
    /// [`Scenario::on_map`]) and its label: when set, it is the base
    /// scene and `scenario` only names it.
    pub base: Option<(Box<Scenario>, String)>,
    /// Start/goal pairs drawn on a map from each seed (`--map M --pairs
    /// N`: the seeds are the pairs, [`super::pairs`]); when set, each
    /// seed's scene is the map from its pair and `scenario` only names it.
    pub pairs: Option<super::pairs::MapPairs>,
}

impl CompareSpec {
    /// Every registered method on `seeds` seeds from 1 of `scenario`, as
    /// the scenario says.
    pub fn new(scenario: &str, seeds: u64) -> Self {
        CompareSpec {
            scenario: scenario.to_string(),
            params: Vec::new(),
            randomize: false,
            perturb: None,
            methods: method_names().iter().map(|m| m.to_string()).collect(),
            seeds,
            first_seed: 1,
            guidance: None,
            speeds: Speeds::PerMethod,
            robot: None,
            agents: None,
            fields: Vec::new(),
            base: None,
            pairs: None,
        }
    }

    /// The scene of `seed` before the per-method overrides, from the
    /// generator parameters `drawn`: loaded (or the in-memory base),
    /// perturbed, its fields set, then the seed, guidance, robot and agents
    /// applied; with its label.
    fn seed_scene(
        &self,
        drawn: &[(String, String)],
        seed: u64,
    ) -> Result<(Scenario, String), ScenarioError> {
        let (sc, label) = match (&self.pairs, &self.base) {
            (Some(pairs), _) => {
                let sc = pairs
                    .scene(drawn)
                    .map_err(|message| ScenarioError::Overrides {
                        label: format!("--map {}", pairs.map),
                        message,
                    })?;
                (sc, format!("--map {}", pairs.map))
            }
            (None, Some((sc, label))) => {
                let mut sc = (**sc).clone();
                if let Some(p) = self.perturb {
                    sc.perturb = p;
                }
                (sc, label.clone())
            }
            (None, None) => {
                scenario::load_perturbed(&self.scenario, drawn, Some(seed), self.perturb)?
            }
        };
        let folder = Path::new(&self.scenario)
            .is_file()
            .then(|| Path::new(&self.scenario).parent())
            .flatten();
        let sc = sc.set_fields(&self.fields, &label, folder)?;
        let sc = sc.with(&Overrides {
            seed: Some(seed),
            guidance: self.guidance,
            robot: self.robot,
            agents: self.agents,
            ..Overrides::default()
        });
        Ok((sc, label))
    }

    /// The generator parameters `seed`'s scene is drawn with (`randomize`
    /// draws the free ones from the seed) and the ones it is made with
    /// (widths moved when perturbing).
    pub fn seed_params(&self, seed: u64) -> (Params, Params) {
        if let Some(pairs) = &self.pairs {
            let p = pairs.params(seed);
            return (p.clone(), p);
        }
        let generator = self.generator();
        let drawn = match generator {
            Some(g) if self.randomize => g.random_params_fixing(seed, &self.params),
            _ => self.params.clone(),
        };
        let used = match (generator, self.perturb) {
            (Some(g), Some(s)) if s > 0.0 => g.perturbed_params(&drawn, s, seed),
            _ => drawn.clone(),
        };
        (drawn, used)
    }

    /// The comparison as a sweep plan (docs/SWEEPS.md): `flockform sweep`
    /// on it runs the same runs. Written to the comparison's `plan.toml`.
    pub fn plan_toml(&self) -> String {
        let mut t = toml::Table::new();
        match &self.pairs {
            // Absolute: the plan sits in the output folder.
            Some(p) => {
                let map = std::fs::canonicalize(&p.map)
                    .map_or_else(|_| p.map.clone(), |m| m.to_string_lossy().into_owned());
                t.insert("map".into(), map.into());
                t.insert(
                    "pairs".into(),
                    super::sweep::plan::pairs_value(p.min_distance),
                );
            }
            None => {
                t.insert("scenario".into(), self.scenario.clone().into());
            }
        }
        t.insert(
            "methods".into(),
            super::sweep::plan::string_array(&self.methods),
        );
        let mut seeds = toml::Table::new();
        seeds.insert("first".into(), toml::Value::Integer(self.first_seed as i64));
        seeds.insert("count".into(), toml::Value::Integer(self.seeds as i64));
        t.insert("seeds".into(), seeds.into());
        if !self.params.is_empty() {
            let params: toml::Table = self
                .params
                .iter()
                .map(|(k, v)| {
                    let value = v
                        .parse::<f64>()
                        .map_or_else(|_| toml::Value::from(v.as_str()), toml::Value::Float);
                    (k.clone(), value)
                })
                .collect();
            t.insert("params".into(), params.into());
        }
        if !self.fields.is_empty() {
            let set: toml::Table = self.fields.iter().cloned().collect();
            t.insert("set".into(), set.into());
        }
        if let Some(g) = self.guidance {
            let g = match g {
                GuidanceMode::Route => "route",
                GuidanceMode::None => "none",
            };
            t.insert("guidance".into(), g.into());
        }
        if let Some(r) = self.robot
            && let Some((name, _)) = RobotPreset::ALL.iter().find(|p| p.1 == r)
        {
            t.insert("robot".into(), (*name).into());
        }
        if self.randomize {
            t.insert("randomize".into(), true.into());
        }
        if let Some(p) = self.perturb {
            t.insert("perturb".into(), p.into());
        }
        if let Some(n) = self.agents {
            t.insert("agents".into(), toml::Value::Integer(n as i64));
        }
        match self.speeds {
            Speeds::PerMethod => {}
            Speeds::Matched => {
                t.insert("speeds".into(), "matched".into());
            }
            Speeds::Pair(vf, va) => {
                t.insert("speeds".into(), vec![vf, va].into());
            }
        }
        format!(
            "# This comparison as a sweep plan: `flockform sweep plan.toml` runs the same runs.\n{}",
            toml::to_string(&t).unwrap_or_default()
        )
    }

    /// The generator `scenario` names (and no file or in-memory base does).
    pub fn generator(&self) -> Option<&'static scenario::generators::Generator> {
        let arg = self.scenario.as_str();
        scenario::generators::generator(arg)
            .filter(|_| self.base.is_none() && self.pairs.is_none() && !Path::new(arg).exists())
    }

    /// One run's scene, checked and planned: `method` on `seed` (the
    /// comparison's scene of that seed for that method, made alone).
    pub fn prepare_run(
        &self,
        method: &str,
        seed: u64,
    ) -> Result<scenario::Prepared, ScenarioError> {
        let (drawn, _) = self.seed_params(seed);
        let (sc, label) = self.seed_scene(&drawn, seed)?;
        let speeds = pair_of(self.speeds, &sc, &self.methods[0]);
        let source = Source::Scenario {
            scenario: Box::new(sc),
            label,
        };
        prepare_method(&source, method, seed, speeds)
    }
}

/// `source` prepared for `method` on `seed` at `speeds`, named
/// `LABEL (method M, seed S)` in messages.
fn prepare_method(
    source: &Source,
    method: &str,
    seed: u64,
    speeds: Option<(f64, f64)>,
) -> Result<scenario::Prepared, ScenarioError> {
    let overrides = Overrides {
        method: Some(method.to_string()),
        seed: Some(seed),
        speeds,
        ..Overrides::default()
    };
    let context = format!("method {method}, seed {seed}");
    Scenario::prepare_as(source, &overrides, Some(&context))
}

/// Why a comparison failed.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// Bad input: the message names it and the fix.
    #[error("{0}")]
    Bad(String),
    /// The folder's journal is another comparison's or unreadable.
    #[error("{source}\n  hint: give another --out, or delete {} to start this comparison over", path.display())]
    Journal {
        /// The journal.
        path: PathBuf,
        /// What is wrong with it.
        #[source]
        source: JournalError,
    },
    /// Reading or writing the journal failed.
    #[error(transparent)]
    JournalIo(JournalError),
    /// Drawing a bar chart failed.
    #[cfg(feature = "render")]
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    /// A file operation failed.
    #[error("{what}")]
    Io {
        /// What was being done, with the path.
        what: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Stopped before every run finished; what finished is in the journal.
    #[error(
        "interrupted: {done} of {total} runs done ({this_session} in this session), kept in {}\n  hint: run the same command again to resume",
        journal.display()
    )]
    Interrupted {
        /// Runs done in all.
        done: usize,
        /// Runs in the comparison.
        total: usize,
        /// Runs finished by this call.
        this_session: usize,
        /// The journal keeping them.
        journal: PathBuf,
    },
}

fn folder_error(e: crate::run::FolderError) -> CompareError {
    match e {
        crate::run::FolderError::Bad(m) => CompareError::Bad(m),
        crate::run::FolderError::Io { what, source } => CompareError::Io { what, source },
    }
}

fn io(what: String) -> impl FnOnce(std::io::Error) -> CompareError {
    move |source| CompareError::Io { what, source }
}

/// A seed whose scene was refused: the parameters used and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Refused {
    /// The seed.
    pub seed: u64,
    /// The generator parameters the scene was made with.
    pub params: Vec<(String, String)>,
    /// Why it was refused (every problem).
    pub reason: String,
}

/// One seed's scene, checked and planned for every method.
struct Scene {
    seed: u64,
    /// The scene that runs, perturbation applied (what the key hashes).
    base: Scenario,
    /// The generator parameters it was made with.
    params: Vec<(String, String)>,
    /// Per method (in the comparison's order): the scene that runs and the
    /// check's plan, taken when the run starts (so memory falls as runs
    /// finish).
    runs: Vec<(Scenario, Mutex<Option<Plan>>)>,
    /// What preparing it warned of (deprecated keys), once per key.
    warnings: Vec<Warning>,
}

/// Calls a comparison makes as it goes (all from any thread; every
/// method does nothing by default).
pub trait CompareProgress: Sync {
    /// Checking `total` scenes begins.
    fn checking(&self, total: u64) {
        let _ = total;
    }
    /// One scene was checked.
    fn checked(&self) {}
    /// Running begins: `todo` runs, `kept` of `total` already in `journal`.
    fn running(&self, todo: u64, kept: usize, total: usize, journal: &Path) {
        let _ = (todo, kept, total, journal);
    }
    /// One run finished.
    fn finished(&self, job: &Job, record: &RunRecord) {
        let _ = (job, record);
    }
    /// Every run finished (or the comparison stopped).
    fn done(&self) {}
}

/// No progress reports.
impl CompareProgress for () {}

/// A prepared comparison: every seed's scene made, checked and planned.
pub struct Comparison {
    spec: CompareSpec,
    all_seeds: Vec<u64>,
    scenes: Vec<Scene>,
    refused: Vec<Refused>,
    speeds: Option<(f64, f64)>,
    generator: Option<&'static scenario::generators::Generator>,
    command: Vec<String>,
}

impl Comparison {
    /// Checks the spec and makes, checks and plans every seed's scene for
    /// every method, so bad input fails before any run. When scenes vary by
    /// seed (`randomize`, `perturb` > 0), refused draws are recorded
    /// ([`Comparison::refused`]); otherwise, and when every draw is
    /// refused, a refusal is [`CompareError::Bad`].
    pub fn prepare(
        spec: CompareSpec,
        progress: &dyn CompareProgress,
    ) -> Result<Comparison, CompareError> {
        check_spec(&spec)?;
        let bad = CompareError::Bad;
        if spec.seeds > 0 && spec.first_seed.checked_add(spec.seeds - 1).is_none() {
            return Err(bad(format!(
                "--first-seed {} with --seeds {}: the last seed would pass {} and wrap to 0\n  hint: give a first seed of at most {}",
                spec.first_seed,
                spec.seeds,
                u64::MAX,
                u64::MAX - (spec.seeds - 1)
            )));
        }
        let arg = spec.scenario.as_str();
        let all_seeds: Vec<u64> = (0..spec.seeds)
            .map(|k| spec.first_seed.wrapping_add(k))
            .collect();
        let generator = spec.generator();
        if spec.randomize && generator.is_none() {
            return Err(bad(format!(
                "--randomize draws a generator's parameters, and `{arg}` is not a generator\n  hint: use one of: {}; to vary a scenario file, use --perturb",
                scenario::generators::GENERATORS
                    .iter()
                    .map(|g| g.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        if let Some(g) = generator {
            // The parameters given are checked alone, so a typo is bad
            // input rather than a refused draw.
            g.check_params(&spec.params)
                .map_err(|e| bad(e.to_string()))?;
        }
        if let Some(p) = &spec.pairs {
            p.check().map_err(bad)?;
        }
        let tolerant =
            spec.randomize || spec.perturb.is_some_and(|s| s > 0.0) || spec.pairs.is_some();
        let mut scenes = Vec::with_capacity(all_seeds.len());
        let mut refused = Vec::new();
        progress.checking(all_seeds.len() as u64);
        for &seed in &all_seeds {
            progress.checked();
            let (drawn, used) = spec.seed_params(seed);
            match scene(&spec, &drawn, seed) {
                Ok((base, runs, warnings)) => scenes.push(Scene {
                    seed,
                    base,
                    params: used,
                    runs,
                    warnings,
                }),
                Err(e) if tolerant => refused.push(Refused {
                    seed,
                    params: used,
                    reason: e.to_string(),
                }),
                Err(e) => return Err(bad(e.to_string())),
            }
        }
        let Some(first) = scenes.first() else {
            return Err(bad(format!(
                "every one of the {} scenes was refused; the first: {}\n  hint: see `flockform scenarios` for the ranges and rules",
                all_seeds.len(),
                refused.first().map_or("", |r| r.reason.as_str())
            )));
        };
        let speeds = pair_of(spec.speeds, &first.base, &spec.methods[0]);
        Ok(Comparison {
            spec,
            all_seeds,
            scenes,
            refused,
            speeds,
            generator,
            command: Vec::new(),
        })
    }

    /// The command line recorded in the folder's `meta.json`.
    pub fn with_command(mut self, command: Vec<String>) -> Self {
        self.command = command;
        self
    }

    /// The spec.
    pub fn spec(&self) -> &CompareSpec {
        &self.spec
    }

    /// The seeds whose scenes run, in order.
    pub fn seeds(&self) -> Vec<u64> {
        self.scenes.iter().map(|s| s.seed).collect()
    }

    /// The draws refused.
    pub fn refused(&self) -> &[Refused] {
        &self.refused
    }

    /// What preparing the first scene warned of (deprecated keys: every
    /// seed's scene comes from the same source).
    pub fn warnings(&self) -> &[Warning] {
        &self.scenes[0].warnings
    }

    /// The speed pair every method runs at, if one is imposed.
    pub fn speeds(&self) -> Option<(f64, f64)> {
        self.speeds
    }

    /// Every (method, seed) run, method-major.
    pub fn jobs(&self) -> Vec<Job> {
        jobs(&self.spec.methods, &self.seeds())
    }

    /// A hash of everything the runs depend on: the program's version,
    /// each seed's scene (as TOML), the methods, seeds, speeds and
    /// guidance. A journal with another key is another comparison's.
    pub fn key(&self) -> String {
        let mut h = crate::math::Fnv1a::default();
        h.write(env!("CARGO_PKG_VERSION").as_bytes());
        for s in &self.scenes {
            h.write(s.base.to_toml().as_bytes());
        }
        for m in &self.spec.methods {
            h.write(m.as_bytes());
            h.write(b"\0");
        }
        for s in &self.scenes {
            h.write(&s.seed.to_le_bytes());
        }
        h.write(format!("{:?}/{:?}", self.speeds, self.spec.guidance).as_bytes());
        format!("{:016x}", h.0)
    }

    /// The scene `job` runs and its plan (once: a second call has no plan
    /// and builds the scene afresh).
    fn job_scene(&self, job: &Job) -> Option<(&Scenario, Option<Plan>)> {
        let scene = self.scenes.iter().find(|s| s.seed == job.seed)?;
        let m = self.spec.methods.iter().position(|m| *m == job.method)?;
        let (sc, plan) = &scene.runs[m];
        let plan = plan.lock().unwrap_or_else(|p| p.into_inner()).take();
        Some((sc, plan))
    }

    /// Runs `todo` in parallel from the checked scenes and their plans
    /// (results in its order whatever the thread count); `done` sees each
    /// record as it finishes, from worker threads. Once `stop` is set, runs
    /// not yet started are skipped (`None` in their place); runs under way
    /// finish.
    pub fn run_jobs(
        &self,
        todo: &[Job],
        stop: &AtomicBool,
        done: &(dyn Fn(&Job, &RunRecord) + Sync),
    ) -> Result<Vec<Option<RunRecord>>, CompareError> {
        let run = |job: &Job| match self.job_scene(job) {
            Some((sc, plan)) => run_one_planned(sc, plan.as_ref()),
            None => Err(ScenarioError::Invalid {
                file: self.spec.scenario.clone(),
                problems: Vec::new(),
            }),
        };
        run_jobs_with(todo, run, stop, done).map_err(|e| CompareError::Bad(e.to_string()))
    }

    /// Runs the comparison in the folder `out`: opens (or resumes) its
    /// journal, runs what it lacks, and writes the tables and files
    /// ([`ComparisonResult::write`]). A set `stop` ends it with
    /// [`CompareError::Interrupted`] once the runs under way finish.
    pub fn run_in(
        &self,
        out: &Path,
        stop: &AtomicBool,
        progress: &dyn CompareProgress,
    ) -> Result<ComparisonResult, CompareError> {
        crate::run::create_out_dir(out).map_err(folder_error)?;
        // One command at a time in the folder (released on return).
        let _lock = crate::run::FolderLock::acquire(out).map_err(folder_error)?;
        if crate::run::folder::is_run_summary(&out.join("summary.json")) {
            return Err(CompareError::Bad(format!(
                "{}: the folder holds a run (its summary.json); a comparison would overwrite it\n  hint: give --out another folder",
                out.display()
            )));
        }
        let journal_path = out.join(JOURNAL);
        let accept = |r: &RunRecord| self.accepts(r);
        let opened = Journal::open_checked(&journal_path, &self.key(), &accept);
        let (journal, kept) = opened.map_err(|e| match e {
            JournalError::Io { .. } => CompareError::JournalIo(e),
            source => CompareError::Journal {
                path: journal_path.clone(),
                source,
            },
        })?;
        // table.md, written last, marks a finished comparison.
        remove_if_present(&out.join("table.md"))?;
        let started = super::sweep::now_utc();
        write_whole(&out.join("plan.toml"), &self.spec.plan_toml())?;
        let jobs = self.jobs();
        let mut have: std::collections::HashMap<Job, RunRecord> = kept
            .into_iter()
            .map(|r| {
                let job = Job {
                    method: r.method.clone(),
                    seed: r.seed,
                };
                (job, r)
            })
            .collect();
        let todo: Vec<Job> = jobs
            .iter()
            .filter(|j| !have.contains_key(*j))
            .cloned()
            .collect();
        progress.running(
            todo.len() as u64,
            jobs.len() - todo.len(),
            jobs.len(),
            &journal_path,
        );
        let append_err: Mutex<Option<JournalError>> = Mutex::new(None);
        let clock = std::time::Instant::now();
        let fresh = self.run_jobs(&todo, stop, &|job, r| {
            if let Err(e) = journal.append(r) {
                *append_err.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                stop.store(true, Ordering::Relaxed);
            }
            progress.finished(job, r);
        });
        progress.done();
        let fresh = fresh?;
        let wall_s = clock.elapsed().as_secs_f64();
        if let Some(e) = append_err.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(CompareError::JournalIo(e));
        }
        let this_session = fresh.iter().flatten().count();
        for (job, r) in todo.iter().zip(fresh) {
            if let Some(r) = r {
                have.insert(job.clone(), r);
            }
        }
        if have.len() < jobs.len() {
            return Err(CompareError::Interrupted {
                done: have.len(),
                total: jobs.len(),
                this_session,
                journal: journal_path,
            });
        }
        let runs: Vec<RunRecord> = jobs.iter().filter_map(|j| have.remove(j)).collect();
        let meta = serde_json::json!({
            "flockform_version": env!("CARGO_PKG_VERSION"),
            "command": self.command,
            "started_utc": started,
            "finished_utc": super::sweep::now_utc(),
            "key": self.key(),
            "runs": jobs.len(),
            "runs_this_session": this_session,
            "threads": rayon::current_num_threads(),
        });
        write_whole(
            &out.join("meta.json"),
            &serde_json::to_string_pretty(&meta).unwrap_or_default(),
        )?;
        let result = self.result(runs, wall_s);
        result.write(out)?;
        Ok(result)
    }

    /// Why `r` (a journal's record) is not a run of this comparison: a
    /// method or seed it does not have, or another scene's agent count or
    /// length.
    fn accepts(&self, r: &RunRecord) -> Result<(), String> {
        if !self.spec.methods.contains(&r.method) {
            return Err(format!(
                "a run of method `{}`, which this comparison does not have (another comparison's line?)",
                r.method
            ));
        }
        let Some(scene) = self.scenes.iter().find(|s| s.seed == r.seed) else {
            return Err(format!(
                "a run on seed {}, which this comparison does not run (another comparison's line?)",
                r.seed
            ));
        };
        let m = self.spec.methods.iter().position(|m| *m == r.method);
        let sc = &scene.runs[m.unwrap_or(0)].0;
        let most_steps = (sc.time_limit_s() / sc.dt).ceil() + 1.0;
        if r.metrics.agents != sc.total_agents() || r.metrics.steps as f64 > most_steps {
            return Err(format!(
                "a run of {} agents over {} steps, not this comparison's scene ({} agents, at most {most_steps} steps): another comparison's line?",
                r.metrics.agents,
                r.metrics.steps,
                sc.total_agents()
            ));
        }
        Ok(())
    }

    /// The tables of finished `runs` (every job's record, in job order).
    pub fn result(&self, runs: Vec<RunRecord>, wall_s: f64) -> ComparisonResult {
        let methods = &self.spec.methods;
        let mut table = aggregate(methods, &runs);
        let names: Vec<String> = self.scenes[0]
            .base
            .groups()
            .into_iter()
            .map(|g| g.name)
            .collect();
        table.name_groups(&names);
        let paired = paired(methods, &runs);
        let markdown = self.markdown(&runs, &table, &paired, wall_s);
        let tolerant = self.spec.randomize || self.perturbing() || self.spec.pairs.is_some();
        let param_names: Vec<String> = match &self.spec.pairs {
            Some(_) => super::pairs::PAIR_PARAMS
                .iter()
                .map(|n| n.to_string())
                .collect(),
            None => self.generator.map_or_else(Vec::new, |g| {
                g.params.iter().map(|d| d.name.to_string()).collect()
            }),
        };
        let scene_params = tolerant.then(|| {
            self.scenes
                .iter()
                .map(|s| (s.seed, s.params.clone()))
                .collect()
        });
        ComparisonResult {
            name: self.scenes[0].base.name.clone(),
            methods: methods.clone(),
            runs,
            table,
            paired,
            markdown,
            refused: self.refused.clone(),
            param_names,
            scene_params,
        }
    }

    fn perturbing(&self) -> bool {
        self.spec.perturb.is_some_and(|s| s > 0.0)
    }

    /// table.md's text.
    fn markdown(&self, runs: &[RunRecord], table: &Table, paired: &[Paired], wall: f64) -> String {
        let spec = &self.spec;
        let base = &self.scenes[0].base;
        let mut note = String::new();
        if spec.randomize {
            note.push_str(&format!(
                "Scenes: every {} parameter drawn uniformly within its range from each seed (--randomize{}). ",
                base.name,
                if spec.params.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; fixed: {}",
                        spec.params
                            .iter()
                            .map(|(k, v)| format!("{k}={v}"))
                            .collect::<Vec<_>>()
                            .join(" ")
                    )
                }
            ));
        }
        if let Some((vf, va)) = self.speeds {
            note.push_str(&format!(
                "Speeds: every method at v_f = {vf} m/s, v_a = {va} m/s (--speeds). "
            ));
        }
        if self.perturbing() {
            note.push_str(&format!(
                "Scenes perturbed by up to {} m from each seed (--perturb). ",
                spec.perturb.unwrap_or(0.0)
            ));
        }
        if let Some(p) = &spec.pairs {
            note.push_str(&format!(
                "Scenes: {} start/goal pairs drawn on the map {} from the seeds, each at least {} m apart with room for the formation at both ends (--pairs; runs.csv has each pair). ",
                self.all_seeds.len(),
                p.map,
                p.min_distance
            ));
        }
        if spec.randomize || self.perturbing() || spec.pairs.is_some() {
            note.push_str(&format!(
                "{} of {} draws refused{}.\n\n",
                self.refused.len(),
                self.all_seeds.len(),
                if self.refused.is_empty() {
                    ""
                } else {
                    " (runs.csv lists them with the reason); the table is over the others"
                }
            ));
        }
        if !note.is_empty() && !note.ends_with('\n') {
            note.push_str("\n\n");
        }
        let mut md = format!(
            "{} — {} seeds ({}–{}), {} runs in {:.1} s\n\n{note}{}",
            base.name,
            spec.seeds,
            self.all_seeds[0],
            self.all_seeds[self.all_seeds.len() - 1],
            runs.len(),
            wall,
            table.to_markdown()
        );
        md.push_str("\nCells: mean [95 % bootstrap CI of the mean] (runs where defined).\n");
        if spec.methods.len() > 1 {
            md.push_str(&format!(
                "\nPaired over seeds against {} (difference = method − {0}; two-sided p):\n\n{}",
                spec.methods[0],
                paired_markdown(paired)
            ));
        }
        md
    }
}

/// Checks the spec's own values.
fn check_spec(spec: &CompareSpec) -> Result<(), CompareError> {
    let bad = CompareError::Bad;
    let methods = &spec.methods;
    if methods.is_empty() {
        return Err(bad(format!(
            "--methods is empty\n  hint: use some of: {}",
            method_names().join(",")
        )));
    }
    for m in methods {
        if crate::methods::method(m).is_none() {
            return Err(bad(format!(
                "unknown method `{m}` in --methods\n  hint: use some of: {}",
                method_names().join(",")
            )));
        }
    }
    if let Some(d) = methods
        .iter()
        .enumerate()
        .find_map(|(i, m)| methods[..i].contains(m).then_some(m))
    {
        return Err(bad(format!(
            "--methods names `{d}` twice\n  hint: list each method once"
        )));
    }
    let key = |k: &str| k.trim().replace('-', "_");
    for (i, (k, v)) in spec.params.iter().enumerate() {
        if let Some((_, first)) = spec.params[..i].iter().find(|(j, _)| key(j) == key(k)) {
            return Err(bad(format!(
                "--param {k} is given twice ({k}={first} and {k}={v})\n  hint: give each parameter once; to run several values, write a sweep plan (`flockform sweep`, docs/SWEEPS.md)"
            )));
        }
    }
    if spec.seeds == 0 || spec.seeds > MAX_SEEDS {
        return Err(bad(format!(
            "--seeds {} is out of range\n  hint: give 1 to {MAX_SEEDS} seeds (split larger sweeps over several --first-seed)",
            spec.seeds
        )));
    }
    if let Some(s) = spec.perturb
        && !(s.is_finite() && (0.0..=scenario::MAX_PERTURB).contains(&s))
    {
        return Err(bad(format!(
            "--perturb {s} is out of range\n  hint: valid range is [0, {}] m",
            scenario::MAX_PERTURB
        )));
    }
    Ok(())
}

/// One seed's scene from generator parameters `drawn`: the scene that runs
/// (perturbation applied) and, per method, the scene prepared for it
/// ([`Scenario::prepare_as`]: checked and planned once) and its plan.
#[allow(clippy::type_complexity)]
fn scene(
    spec: &CompareSpec,
    drawn: &[(String, String)],
    seed: u64,
) -> Result<(Scenario, Vec<(Scenario, Mutex<Option<Plan>>)>, Vec<Warning>), ScenarioError> {
    let (sc, label) = spec.seed_scene(drawn, seed)?;
    let speeds = pair_of(spec.speeds, &sc, &spec.methods[0]);
    let source = Source::Scenario {
        scenario: Box::new(sc.clone()),
        label,
    };
    let mut runs = Vec::with_capacity(spec.methods.len());
    let mut warnings: Vec<Warning> = Vec::new();
    for m in &spec.methods {
        let p = prepare_method(&source, m, seed, speeds)?;
        for w in p.warnings {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        runs.push((p.scenario, Mutex::new(Some(p.plan))));
    }
    Ok((sc.perturbed(), runs, warnings))
}

/// The speed pair every method runs at, if one is imposed: `Matched` takes
/// the pair in force for `first` on `sc` (the scenario's, else its defaults).
fn pair_of(speeds: Speeds, sc: &Scenario, first: &str) -> Option<(f64, f64)> {
    match speeds {
        Speeds::PerMethod => None,
        Speeds::Pair(vf, va) => Some((vf, va)),
        Speeds::Matched => Some(scenario::speeds(&sc.clone().with(&Overrides {
            method: Some(first.into()),
            ..Overrides::default()
        }))),
    }
}

/// A seed and the generator parameters of its scene.
type SceneParams = (u64, Vec<(String, String)>);

/// A finished comparison's tables.
#[derive(Clone, Debug)]
pub struct ComparisonResult {
    /// The scenario's name.
    pub name: String,
    /// The methods, in order.
    pub methods: Vec<String>,
    /// Every run, method-major then seed.
    pub runs: Vec<RunRecord>,
    /// Per metric and method: mean, sd, 95 % bootstrap CI, n.
    pub table: Table,
    /// Paired tests over seeds against the first method.
    pub paired: Vec<Paired>,
    /// table.md's text.
    pub markdown: String,
    /// The draws refused.
    pub refused: Vec<Refused>,
    /// The generator's parameter names (the `param.NAME` columns).
    param_names: Vec<String>,
    /// Per seed, the parameters of its scene, when scenes vary by seed.
    scene_params: Option<Vec<SceneParams>>,
}

impl ComparisonResult {
    fn params_of(&self, seed: u64) -> Vec<(String, String)> {
        self.scene_params
            .iter()
            .flatten()
            .find(|(s, _)| *s == seed)
            .map(|(_, p)| p.clone())
            .unwrap_or_default()
    }

    /// runs.csv: one row per run (method, seed, hash, every numeric
    /// metric, per group as `g<i>.<key>`); when scenes vary by seed, also
    /// a status, the scene's parameters and the refused draws.
    pub fn runs_csv(&self) -> String {
        match &self.scene_params {
            None => runs_csv(&self.runs),
            Some(_) => runs_csv_scenes(&self.runs, &self.refused, &self.param_names, |s| {
                self.params_of(s)
            }),
        }
    }

    /// runs.json (see [`runs_csv`](Self::runs_csv)).
    pub fn runs_json(&self) -> serde_json::Value {
        match &self.scene_params {
            None => serde_json::to_value(&self.runs).unwrap_or_default(),
            Some(_) => runs_json(&self.runs, &self.refused, |s| self.params_of(s)),
        }
    }

    /// Writes the folder's files, each whole or not at all: summary.csv
    /// and .json (the table), runs.csv and .json, paired.csv and .json,
    /// bar charts per metric (`bar_<key>.svg/png`, with the `render`
    /// feature), and table.md last. Returns their names.
    pub fn write(&self, out: &Path) -> Result<Vec<String>, CompareError> {
        let mut files: Vec<(String, String)> = vec![
            ("summary.csv".into(), self.table.to_csv()),
            ("summary.json".into(), pretty(&self.table)),
            ("runs.json".into(), pretty(&self.runs_json())),
            ("runs.csv".into(), self.runs_csv()),
            ("paired.csv".into(), paired_csv(&self.paired)),
            ("paired.json".into(), pretty(&self.paired)),
        ];
        for (name, text) in &files {
            write_whole(&out.join(name), text)?;
        }
        #[cfg(feature = "render")]
        files.extend(self.write_charts(out)?);
        write_whole(&out.join("table.md"), &self.markdown)?;
        files.push(("table.md".into(), String::new()));
        Ok(files.into_iter().map(|(n, _)| n).collect())
    }

    /// The bar charts, one per metric with values.
    #[cfg(feature = "render")]
    fn write_charts(&self, out: &Path) -> Result<Vec<(String, String)>, CompareError> {
        let mut names = Vec::new();
        for (key, label, stats) in &self.table.rows {
            if stats.iter().all(|s| s.n == 0) {
                continue;
            }
            let chart =
                crate::render::bar_chart_of(&bar_chart(&self.name, label, &self.methods, stats));
            for ext in ["svg", "png"] {
                let name = format!("bar_{key}.{ext}");
                let bytes = match ext {
                    "svg" => chart.to_svg().into_bytes(),
                    _ => chart
                        .to_png()
                        .map_err(|e| crate::render::RenderError::Png {
                            path: out.join(&name),
                            message: e.to_string(),
                        })?,
                };
                write_whole_bytes(&out.join(&name), &bytes)?;
                names.push((name, String::new()));
            }
        }
        Ok(names)
    }
}

/// The bar chart of one metric of the table: each method's mean with its
/// 95 % bootstrap interval as the error bar, "n/a" where no run defines
/// it, the metric's label (with its unit) on the y axis.
#[cfg(feature = "render")]
fn bar_chart(
    scene: &str,
    label: &str,
    methods: &[String],
    stats: &[super::Stat],
) -> crate::render::BarChart {
    let ns: Vec<usize> = stats.iter().map(|s| s.n).collect();
    let n = match (ns.iter().min(), ns.iter().max()) {
        (Some(a), Some(b)) if a == b => format!("n = {a} runs per method"),
        _ => "n per method under its name".to_string(),
    };
    crate::render::BarChart {
        title: format!("{label} \u{2014} {scene}"),
        y_label: label.to_string(),
        x_label: "method".into(),
        note: format!("bars: mean over seeds; error bars: 95 % bootstrap CI; {n}"),
        categories: methods.to_vec(),
        bars: stats
            .iter()
            .map(|s| crate::render::Bar {
                value: s.mean,
                lo: s.ci_lo,
                hi: s.ci_hi,
                n: s.n,
            })
            .collect(),
    }
}

/// Pretty JSON of `v`, numbers at their precision.
fn pretty<T: serde::Serialize + ?Sized>(v: &T) -> String {
    crate::output::numbers::to_json_pretty(v).unwrap_or_default()
}

/// One row per run: method, seed, hash, then every metric (numbers at
/// their precision, strings bare: [`csv_cell`]).
fn runs_csv(runs: &[RunRecord]) -> String {
    use crate::output::numbers::csv_cell;
    let mut keys: Vec<String> = Vec::new();
    let mut rows = Vec::new();
    for r in runs {
        let obj: serde_json::Map<String, serde_json::Value> =
            super::flat_metrics(&r.metrics).into_iter().collect();
        if keys.is_empty() {
            keys = obj.keys().cloned().collect();
        }
        rows.push((r, obj));
    }
    let mut s = format!("method,seed,state_hash,{}\n", keys.join(","));
    for (r, obj) in rows {
        s.push_str(&format!("{},{},{}", r.method, r.seed, r.state_hash));
        for k in &keys {
            let cell = obj.get(k).map_or_else(String::new, |v| csv_cell(k, v));
            s.push(',');
            s.push_str(&cell);
        }
        s.push('\n');
    }
    s
}

/// The value of `name` in (NAME, VALUE) pairs (the last wins).
fn value_of<'a>(params: &'a [(String, String)], name: &str) -> &'a str {
    params
        .iter()
        .rev()
        .find(|(k, _)| k.trim().replace('-', "_") == name)
        .map_or("", |(_, v)| v.as_str())
}

/// Runs and refused draws as JSON: each run with `status = "ok"` and the
/// parameters of its scene, each refused draw with its reason.
fn runs_json<P: Fn(u64) -> Vec<(String, String)>>(
    runs: &[RunRecord],
    refused: &[Refused],
    params_of: P,
) -> serde_json::Value {
    let obj = |params: &[(String, String)]| {
        serde_json::Value::Object(
            params
                .iter()
                .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
                .collect(),
        )
    };
    let mut v = Vec::new();
    for r in runs {
        let mut j = serde_json::to_value(r).unwrap_or_default();
        j["status"] = "ok".into();
        j["params"] = obj(&params_of(r.seed));
        v.push(j);
    }
    for r in refused {
        v.push(serde_json::json!({
            "seed": r.seed,
            "status": "refused",
            "reason": r.reason,
            "params": obj(&r.params),
        }));
    }
    serde_json::Value::Array(v)
}

/// [`runs_csv`] with a `status` column, one `param.NAME` column per
/// generator parameter and a `reason` column; refused draws are rows with
/// status `refused`, no method and no metrics.
fn runs_csv_scenes<P: Fn(u64) -> Vec<(String, String)>>(
    runs: &[RunRecord],
    refused: &[Refused],
    names: &[String],
    params_of: P,
) -> String {
    use crate::output::numbers::csv_text;
    let plain = runs_csv(runs);
    let mut lines = plain.lines();
    let header = lines.next().unwrap_or_default();
    let metric_keys: Vec<&str> = header.split(',').skip(3).collect();
    let param_cols: String = names.iter().map(|n| format!(",param.{n}")).collect();
    let mut s = format!(
        "method,seed,status,state_hash{param_cols},{},reason\n",
        metric_keys.join(",")
    );
    for (r, line) in runs.iter().zip(lines) {
        let rest = line.splitn(4, ',').nth(3).unwrap_or_default();
        let p = params_of(r.seed);
        let vals: String = names
            .iter()
            .map(|n| format!(",{}", value_of(&p, n)))
            .collect();
        s.push_str(&format!(
            "{},{},ok,{}{vals},{rest},\n",
            r.method, r.seed, r.state_hash
        ));
    }
    let empty = ",".repeat(metric_keys.len());
    for r in refused {
        let vals: String = names
            .iter()
            .map(|n| format!(",{}", value_of(&r.params, n)))
            .collect();
        let reason = csv_text(&r.reason.replace('\n', " | "));
        s.push_str(&format!(",{},refused,{vals}{empty},{reason}\n", r.seed));
    }
    s
}

/// Writes a file whole or not at all: into `NAME.tmp`, then renamed.
fn write_whole(path: &Path, text: &str) -> Result<(), CompareError> {
    write_whole_bytes(path, text.as_bytes())
}

/// Writes `path` whole: to a temporary name, then renamed.
fn write_whole_bytes(path: &Path, text: &[u8]) -> Result<(), CompareError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    // A failed write (a full disk) leaves no temporary file behind.
    let written = std::fs::write(&tmp, text)
        .map_err(io(format!("writing {}", tmp.display())))
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(io(format!("writing {}", path.display())))
        });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

fn remove_if_present(path: &Path) -> Result<(), CompareError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(CompareError::Io {
            what: format!("removing {}", path.display()),
            source: e,
        }),
        _ => Ok(()),
    }
}
