//! Runs a built-in scenario through the library's run pipeline with a
//! sink of its own — one that counts frames, steps and events — and prints
//! the typed [`RunSummary`](flockform::run::RunSummary) as JSON. No CLI
//! code is involved.
//!
//! `cargo run --release -p flockform --example count_frames -- [SCENARIO] [RECORD_EVERY]`
//! (default: `tunnel`, a frame every 20 steps).

use flockform::run::{RunOptions, RunSink, RunSummary, Runner, SinkError};
use flockform::sim::record::Frame;
use flockform::sim::{Event, Simulation};
use std::path::PathBuf;

/// Counts what the run streams to it.
#[derive(Default)]
struct Counter {
    steps: u64,
    frames: u64,
    events: u64,
    last_frame_step: Option<u64>,
}

impl RunSink for Counter {
    fn name(&self) -> &str {
        "counter"
    }
    fn wants_frames(&self) -> bool {
        true
    }
    fn step(&mut self, _: &Simulation) -> Result<(), SinkError> {
        self.steps += 1;
        Ok(())
    }
    fn frame(&mut self, sim: &Simulation, frame: &Frame) -> Result<(), SinkError> {
        self.frames += 1;
        self.last_frame_step = Some(sim.steps());
        assert_eq!(frame.agents.len(), sim.poses().len());
        Ok(())
    }
    fn event(&mut self, _: &Event) -> Result<(), SinkError> {
        self.events += 1;
        Ok(())
    }
    fn finish(
        &mut self,
        _: &Simulation,
        summary: &RunSummary,
    ) -> Result<Vec<(Option<&'static str>, PathBuf)>, SinkError> {
        eprintln!(
            "counter: {} states observed, {} frames (the last at step {:?} of {}), {} events",
            self.steps, self.frames, self.last_frame_step, summary.steps, self.events
        );
        Ok(Vec::new())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "tunnel".into());
    let every: u64 = args.next().map_or(Ok(20), |a| a.parse())?;
    let (sc, _label) = flockform::scenario::load(&name)?;
    let mut sinks: Vec<Box<dyn RunSink>> = vec![Box::new(Counter::default())];
    let outcome = Runner::new(&sc)
        .options(RunOptions {
            record_every: Some(every),
            ..RunOptions::default()
        })
        .run(&mut sinks)?;
    println!("{}", outcome.summary.to_json()?);
    Ok(())
}
