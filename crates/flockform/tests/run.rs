//! The run pipeline (`flockform::run`) and the comparison pipeline
//! (`experiment::Comparison`) through the library API alone.

use flockform::experiment::{self, CompareSpec, Comparison, Job, RunRecord};
use flockform::run::draw::DrawOptions;
use flockform::run::{
    Outputs, RunError, RunFolder, RunOptions, RunSink, RunSummary, Runner, SinkError,
};
use flockform::scenario::{self, Overrides};
use flockform::sim::record::Frame;
use flockform::sim::{Event, Simulation, StopReason};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn scene(name: &str, agents: Option<usize>) -> scenario::Scenario {
    let (sc, _) = scenario::load(name).expect("built-in loads");
    sc.with(&Overrides {
        agents,
        ..Overrides::default()
    })
}

/// Counts what a run streams; fails at `fail_at` steps if set.
#[derive(Default)]
struct Counter {
    steps: u64,
    frame_steps: Vec<u64>,
    events: Vec<Event>,
    rows: u64,
    finished: Option<RunSummary>,
    fail_at: Option<u64>,
}

impl RunSink for Counter {
    fn name(&self) -> &str {
        "counter"
    }
    fn wants_frames(&self) -> bool {
        true
    }
    fn step(&mut self, sim: &Simulation) -> Result<(), SinkError> {
        self.steps += 1;
        if self.fail_at == Some(sim.steps()) {
            return Err(SinkError::Bad("stop here".into()));
        }
        Ok(())
    }
    fn series(&mut self, _: &flockform::metrics::SeriesRow, _: usize) -> Result<(), SinkError> {
        self.rows += 1;
        Ok(())
    }
    fn frame(&mut self, sim: &Simulation, frame: &Frame) -> Result<(), SinkError> {
        assert_eq!(frame.step, sim.steps());
        self.frame_steps.push(sim.steps());
        Ok(())
    }
    fn event(&mut self, e: &Event) -> Result<(), SinkError> {
        self.events.push(*e);
        Ok(())
    }
    fn finish(
        &mut self,
        _: &Simulation,
        summary: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        self.finished = Some(summary.clone());
        Ok(Vec::new())
    }
}

/// Runs `sc` with one counter; returns the summary and the counter.
fn counted(sc: &scenario::Scenario, options: RunOptions) -> (RunSummary, Counter) {
    let mut counter = Counter::default();
    let mut sinks: Vec<Box<dyn RunSink + '_>> = vec![Box::new(&mut counter)];
    let outcome = Runner::new(sc).options(options).run(&mut sinks).unwrap();
    drop(sinks);
    assert_eq!(outcome.reports.len(), 1);
    assert_eq!(outcome.reports[0].0, "counter");
    (outcome.summary, counter)
}

#[test]
fn sinks_see_every_state_every_frame_and_every_event() {
    let sc = scene("tunnel", None);
    let every = 37;
    let (summary, c) = counted(
        &sc,
        RunOptions {
            record_every: Some(every),
            ..RunOptions::default()
        },
    );
    assert!(summary.steps > 1000, "the tunnel runs to its end");
    assert_eq!(
        c.steps,
        summary.steps + 1,
        "the initial state and every step"
    );
    // Frames every `every` steps from 0, and always the last state.
    let mut want: Vec<u64> = (0..=summary.steps).step_by(every as usize).collect();
    if want.last() != Some(&summary.steps) {
        want.push(summary.steps);
    }
    assert_eq!(c.frame_steps, want);
    // Every arrival is an event, once per agent.
    let arrivals = c
        .events
        .iter()
        .filter(|e| matches!(e, Event::Arrived { .. }))
        .count();
    assert_eq!(arrivals, summary.agents);
    assert_eq!(summary.arrived, summary.agents);
    assert!(c.rows > 0, "time-series rows are streamed");
    assert_eq!(
        c.finished.as_ref(),
        Some(&summary),
        "finish sees the summary"
    );
}

#[test]
fn the_summary_equals_the_record_run_one_gives_and_is_reproducible() {
    let sc = scene("open-field", None);
    let (summary, _) = counted(&sc, RunOptions::default());
    let record = experiment::run_one(&sc).unwrap();
    assert_eq!(
        RunRecord::from(&summary.reproducible()).state_hash,
        record.state_hash
    );
    let mut a = RunRecord::from(&summary.reproducible());
    let mut b = record;
    for r in [&mut a, &mut b] {
        r.metrics.step_mean_ms = None;
        r.metrics.step_p95_ms = None;
        r.metrics.step_max_ms = None;
    }
    assert_eq!(a, b);
    // Serial and parallel runs give the same summary.
    let (serial, _) = counted(
        &sc,
        RunOptions {
            serial: true,
            ..RunOptions::default()
        },
    );
    assert_eq!(serial.reproducible(), summary.reproducible());
    assert_ne!(summary.timings.wall_time_s, 0.0);
    assert_eq!(summary.reproducible().timings.wall_time_s, 0.0);
    // The summary reads back from its JSON, numbers at their precision
    // (output::numbers), and writes the same JSON again.
    let back: RunSummary = serde_json::from_str(&summary.to_json().unwrap()).unwrap();
    assert_eq!(back, summary.rounded());
    assert_eq!(back.rounded(), back);
    assert_eq!(back.to_json().unwrap(), summary.to_json().unwrap());
    assert_eq!(back.state_hash, summary.state_hash);
}

#[test]
fn a_step_budget_stops_the_run_there() {
    let sc = scene("tunnel", None);
    let (summary, c) = counted(
        &sc,
        RunOptions {
            max_steps: Some(120),
            record_every: Some(50),
            ..RunOptions::default()
        },
    );
    assert_eq!(summary.steps, 120);
    assert_eq!(summary.stop_reason, StopReason::StepBudget);
    assert_eq!(c.frame_steps, [0, 50, 100, 120]);
    assert!(summary.arrived < summary.agents);
}

#[test]
fn a_failing_sink_stops_the_run_with_its_error() {
    let sc = scene("tunnel", None);
    let mut counter = Counter {
        fail_at: Some(10),
        ..Counter::default()
    };
    let mut sinks: Vec<Box<dyn RunSink + '_>> = vec![Box::new(&mut counter)];
    let err = Runner::new(&sc).run(&mut sinks).unwrap_err();
    drop(sinks);
    assert!(
        matches!(err, RunError::Sink(SinkError::Bad(ref m)) if m == "stop here"),
        "{err}"
    );
    assert_eq!(counter.steps, 11, "no step after the failure");
    assert!(counter.finished.is_none());
}

#[test]
fn an_invalid_scenario_is_refused_before_any_sink_is_called() {
    let mut sc = scene("tunnel", None);
    sc.dt = -1.0;
    let mut counter = Counter::default();
    let mut sinks: Vec<Box<dyn RunSink + '_>> = vec![Box::new(&mut counter)];
    let err = Runner::new(&sc).run(&mut sinks).unwrap_err();
    drop(sinks);
    assert!(matches!(err, RunError::Scenario(_)), "{err}");
    assert_eq!(counter.steps, 0);
}

#[test]
fn the_outputs_registry_makes_the_files_it_names_into_a_whole_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let sc = scene("open-field", None);
    let names: Vec<String> = ["trajectory", "events", "summary"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let outputs = Outputs::parse(
        &names,
        &flockform::run::outputs::output_names(),
        "--outputs",
    )
    .unwrap();
    let folder = RunFolder::begin(&out).unwrap();
    folder.write("scenario.toml", &sc.to_toml()).unwrap();
    let mut sinks = outputs.sinks(folder.stage(), 20, &DrawOptions::default());
    assert_eq!(sinks.len(), 2);
    let outcome = Runner::new(&sc).run(&mut sinks).unwrap();
    drop(sinks);
    let written = folder.commit(&outcome.summary).unwrap();
    assert_eq!(
        written.files,
        [
            "events.json",
            "scenario.toml",
            "trajectory.csv",
            "summary.json"
        ]
    );
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert_eq!(
        text,
        written.to_json().unwrap(),
        "summary.json is the typed summary"
    );
    assert!(!out.join(flockform::run::STAGE_DIR).exists());
    let rows = std::fs::read_to_string(out.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(
        rows,
        1 + (outcome.summary.steps as usize + 1) * outcome.summary.agents
    );
    // A name the registry lacks is refused, naming the choices.
    let bad = Outputs::parse(
        &["movie".to_string()],
        &flockform::run::outputs::output_names(),
        "--outputs",
    )
    .unwrap_err();
    assert!(
        bad.contains("`movie` is not an output") && bad.contains("trajectory"),
        "{bad}"
    );
    // A new run in the folder keeps the earlier run until it is moved in:
    // an abandoned one leaves the earlier run as it was.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let folder = RunFolder::begin(&out).unwrap();
    assert!(out.join("trajectory.csv").exists());
    folder.abandon();
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    assert!(out.join("trajectory.csv").exists() && out.join("events.json").exists());
    assert!(!out.join(flockform::run::STAGE_DIR).exists());
    // A committed one replaces it, removing only the earlier run's files.
    let folder = RunFolder::begin(&out).unwrap();
    folder.write("scenario.toml", &sc.to_toml()).unwrap();
    let written = folder.commit(&outcome.summary).unwrap();
    assert_eq!(written.files, ["scenario.toml", "summary.json"]);
    assert!(!out.join("trajectory.csv").exists() && !out.join("events.json").exists());
    assert!(
        out.join("notes.txt").exists(),
        "files we did not write stay"
    );
}

/// A re-run that fails (here: refused at the start because another command
/// holds the folder, then abandoned) never destroys the finished run in the
/// folder, and a folder another command wrote is refused, not overwritten.
#[test]
fn a_failed_rerun_keeps_the_finished_run_and_foreign_folders_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let sc = scene("open-field", None);
    let folder = RunFolder::begin(&out).unwrap();
    folder.write("scenario.toml", &sc.to_toml()).unwrap();
    let outcome = Runner::new(&sc)
        .options(RunOptions {
            max_steps: Some(20),
            ..Default::default()
        })
        .run(&mut [])
        .unwrap();
    // While it is being written, a second writer is refused by the lock.
    let held = RunFolder::begin(&out).unwrap_err().to_string();
    assert!(held.contains("another flockform command"), "{held}");
    folder.commit(&outcome.summary).unwrap();
    let before = std::fs::read(out.join("summary.json")).unwrap();
    // An input file the run would overwrite is refused.
    let input = out.join("scenario.toml");
    let err = RunFolder::begin_guarded(&out, &[input.as_path()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("would overwrite this input file"), "{err}");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    // A comparison's folder, and a summary.json that is not a run's.
    let cmp = dir.path().join("cmp");
    std::fs::create_dir(&cmp).unwrap();
    std::fs::write(cmp.join("journal.jsonl"), "{}\n").unwrap();
    let err = RunFolder::begin(&cmp).unwrap_err().to_string();
    assert!(err.contains("holds a comparison"), "{err}");
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("summary.json"), "{\"rows\": []}").unwrap();
    let err = RunFolder::begin(&other).unwrap_err().to_string();
    assert!(
        err.contains("not the summary.json of a flockform run"),
        "{err}"
    );
    // An earlier summary listing a folder, "", "." or a path: those are
    // skipped, never removed or followed.
    std::fs::create_dir(out.join("keep")).unwrap();
    let mut v: serde_json::Value = serde_json::from_slice(&before).unwrap();
    v["files"] = serde_json::json!(["keep", "", ".", "../x", "summary.json"]);
    std::fs::write(out.join("summary.json"), v.to_string()).unwrap();
    let folder = RunFolder::begin(&out).unwrap();
    folder.write("scenario.toml", &sc.to_toml()).unwrap();
    folder.commit(&outcome.summary).unwrap();
    assert!(out.join("keep").is_dir());
}

#[test]
fn a_comparison_prepares_each_scene_once_runs_and_resumes_from_its_journal() {
    let dir = tempfile::tempdir().unwrap();
    let mut spec = CompareSpec::new("open-field", 2);
    spec.methods = vec!["mdrrf-ls".into(), "boids".into()];
    let cmp = Comparison::prepare(spec.clone(), &()).unwrap();
    assert_eq!(cmp.seeds(), [1, 2]);
    assert_eq!(cmp.jobs().len(), 4);
    let stop = AtomicBool::new(false);
    let result = cmp.run_in(dir.path(), &stop, &()).unwrap();
    assert_eq!(result.runs.len(), 4);
    assert_eq!(
        (result.runs[0].method.as_str(), result.runs[0].seed),
        ("mdrrf-ls", 1)
    );
    for f in [
        "table.md",
        "runs.csv",
        "summary.json",
        "paired.csv",
        "journal.jsonl",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // Each row equals a run of the same scene through run_one.
    let (sc, _) = scenario::load("open-field").unwrap();
    let sc = sc.with(&Overrides {
        method: Some("boids".into()),
        seed: Some(2),
        ..Overrides::default()
    });
    assert_eq!(
        experiment::run_one(&sc).unwrap().state_hash,
        result.runs[3].state_hash
    );
    // Started again with the same spec, nothing runs again.
    struct Count(AtomicUsize);
    impl experiment::CompareProgress for Count {
        fn finished(&self, _: &Job, _: &RunRecord) {
            self.0.fetch_add(1, Ordering::Relaxed);
        }
    }
    let count = Count(AtomicUsize::new(0));
    let again = Comparison::prepare(spec, &()).unwrap();
    assert_eq!(again.key(), cmp.key());
    let resumed = again.run_in(dir.path(), &stop, &count).unwrap();
    assert_eq!(count.0.load(Ordering::Relaxed), 0);
    assert_eq!(resumed.runs, result.runs);
}

#[test]
fn a_comparison_refuses_bad_specs_before_running() {
    let mut spec = CompareSpec::new("open-field", 2);
    spec.methods = vec!["mdrrf-ls".into(), "nope".into()];
    let e = Comparison::prepare(spec.clone(), &()).err().unwrap();
    assert!(e.to_string().contains("unknown method `nope`"), "{e}");
    spec.methods = vec!["orca".into(), "orca".into()];
    let e = Comparison::prepare(spec.clone(), &()).err().unwrap();
    assert!(e.to_string().contains("names `orca` twice"), "{e}");
    spec.methods = vec!["orca".into()];
    spec.seeds = 0;
    let e = Comparison::prepare(spec.clone(), &()).err().unwrap();
    assert!(e.to_string().contains("--seeds 0 is out of range"), "{e}");
    spec.seeds = 1;
    spec.randomize = true;
    let e = Comparison::prepare(spec, &()).err().unwrap();
    assert!(e.to_string().contains("not a generator"), "{e}");
}
