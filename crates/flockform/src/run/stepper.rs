//! A run taken step by step by its caller (the Python binding's
//! `Simulation`, a live view, a learning environment): the simulation and
//! the [`MetricsCollector`] that measures it, observed exactly as
//! [`Runner`](super::Runner) observes a run, so a run stepped to its end
//! here has the same [`RunSummary`] (and state hash) as the CLI's.

use super::RunSummary;
use crate::metrics::MetricsCollector;
use crate::scenario::{Plan, Scenario, ScenarioError};
use crate::sim::{SimState, Simulation, StopReason};

/// A scenario's simulation with its measurements, stepped by the caller.
///
/// The initial state is observed when it is made and every state after a
/// step, the way [`Runner::run`](super::Runner::run) does; no step is
/// taken once the scenario's stop rule holds (every agent home, trapped,
/// or the time limit), so stepping past the end is harmless.
pub struct Stepper {
    sc: Scenario,
    pub(super) sim: Simulation,
    pub(super) collector: MetricsCollector,
    /// Keep the collector's time-series rows (`false`: they are dropped
    /// after every step, so memory stays flat over a long run).
    keep_series: bool,
    /// Measure every state (`false`: [`Stepper::unmeasured`]).
    measured: bool,
    wall: std::time::Instant,
}

/// A [`Stepper`]'s state at one instant: the simulation's [`SimState`]
/// and the measurements so far. Restoring it continues bit for bit.
#[derive(Clone)]
pub struct StepperCheckpoint {
    /// The simulation's state.
    pub state: SimState,
    collector: MetricsCollector,
}

impl StepperCheckpoint {
    /// Steps taken when the checkpoint was made.
    pub fn steps(&self) -> u64 {
        self.state.step
    }
}

impl Stepper {
    /// Builds `sc` (from the check's `plan` when given: its world and
    /// routes are not made again) and observes the initial state.
    pub fn new(sc: &Scenario, plan: Option<&Plan>) -> Result<Stepper, ScenarioError> {
        let sim = match plan {
            Some(plan) => sc.build_planned(plan)?,
            None => sc.build()?,
        };
        Ok(Self::from_sim(sc.clone(), sim, false))
    }

    /// A stepper around a built `sim` of `sc`; `keep_series`: keep the
    /// time-series rows for [`Stepper::take_series`].
    pub(super) fn from_sim(sc: Scenario, sim: Simulation, keep_series: bool) -> Stepper {
        let mut collector = MetricsCollector::default();
        collector.observe(&sim);
        let mut st = Stepper {
            sc,
            sim,
            collector,
            keep_series,
            measured: true,
            wall: std::time::Instant::now(),
        };
        st.drop_series();
        st
    }

    fn drop_series(&mut self) {
        if !self.keep_series {
            self.collector.drain_series();
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.sc
    }

    /// The simulation (read-only: stepping goes through the stepper so
    /// that every state is measured).
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// Sets the agent count at which a step runs its agents in parallel
    /// (`usize::MAX`: always serial; the results are bit-identical either
    /// way). Default 64.
    pub fn set_parallel_threshold(&mut self, agents: usize) {
        self.sim.set_parallel_threshold(agents);
    }

    /// Why the run is over (`None`: it goes on).
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.sim.stop_reason()
    }

    /// Whether the scenario's stop rule holds: no further step is taken.
    pub fn done(&self) -> bool {
        self.stop_reason().is_some()
    }

    /// One step and its observation, unless the run is over; whether a
    /// step was taken.
    pub(super) fn advance(&mut self) -> bool {
        if self.done() {
            return false;
        }
        self.sim.step();
        if self.measured {
            self.collector.observe(&self.sim);
        }
        true
    }

    /// Every agent's command for the coming step, decided now
    /// ([`Simulation::decide_now`]).
    pub fn decide_now(&mut self) -> &[crate::planner::Command] {
        self.sim.decide_now()
    }

    /// One step whose decided commands `f` may replace
    /// ([`Simulation::step_with`]), observed like any step, unless the run
    /// is over; whether a step was taken.
    pub fn step_with(&mut self, f: impl FnOnce(&mut [crate::planner::Command])) -> bool {
        if self.done() {
            return false;
        }
        self.sim.step_with(f);
        if self.measured {
            self.collector.observe(&self.sim);
        }
        self.drop_series();
        true
    }

    /// Copies the range readings while deciding ([`Simulation::set_capture`]).
    pub fn set_capture(&mut self, on: bool) {
        self.sim.set_capture(on);
    }

    /// Makes walls solid, or not ([`Simulation::set_blocking`]).
    pub fn set_blocking(&mut self, on: bool) {
        self.sim.set_blocking(on);
    }

    /// Hands group `g`'s frame to a pilot, or back ([`Simulation::set_pilot`]).
    pub fn set_pilot(&mut self, g: usize, pilot: Option<crate::methods::FramePilot>) -> bool {
        self.sim.set_pilot(g, pilot)
    }

    /// Takes up to `n` steps, stopping early when the run is over; the
    /// steps taken.
    pub fn step(&mut self, n: u64) -> u64 {
        let mut taken = 0;
        while taken < n && self.advance() {
            taken += 1;
            self.drop_series();
        }
        taken
    }

    /// The summary of the run so far, as [`Runner::run`](super::Runner::run)
    /// would give it had it stopped here: the scenario's stop reason, or
    /// [`StopReason::StepBudget`] while the run goes on. `None` for an
    /// [`unmeasured`](Self::unmeasured) stepper.
    pub fn summary(&self) -> Option<RunSummary> {
        if !self.measured {
            return None;
        }
        let mut collector = self.collector.clone();
        Some(self.summary_with(&mut collector))
    }

    /// The summary from `collector` (the stepper's, or a copy of it).
    pub(super) fn summary_with(&self, collector: &mut MetricsCollector) -> RunSummary {
        let reason = self.stop_reason().unwrap_or(StopReason::StepBudget);
        let metrics = collector.finish(&self.sim);
        RunSummary::new(
            &self.sc,
            &self.sim,
            reason,
            metrics,
            collector.arrival_times().to_vec(),
            collector.lost_agents().to_vec(),
            self.wall,
        )
    }

    /// A copy of the state and measurements now.
    pub fn checkpoint(&self) -> StepperCheckpoint {
        StepperCheckpoint {
            state: self.sim.checkpoint(),
            collector: self.collector.clone(),
        }
    }

    /// Stops measuring: later steps cost only the simulation's own step
    /// (what `flockform bench` times), and [`summary`](Self::summary)
    /// can no longer be given (`None`). For callers that read the state
    /// and measure it themselves (learning environments, benchmarks).
    pub fn unmeasured(mut self) -> Stepper {
        self.measured = false;
        self
    }

    /// Whether every state is measured (a summary can be given).
    pub fn measured(&self) -> bool {
        self.measured
    }

    /// Puts a checkpoint of this stepper (or of one made from the same
    /// scenario) back: the run continues bit for bit from it.
    pub fn restore(&mut self, cp: &StepperCheckpoint) -> Result<(), crate::sim::RestoreError> {
        self.sim.restore(cp.state.clone())?;
        self.collector = cp.collector.clone();
        Ok(())
    }
}
