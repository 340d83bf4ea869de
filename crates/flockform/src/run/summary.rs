//! [`RunSummary`]: what one run measured, typed. It is the one source of a
//! run folder's `summary.json`, of `compare`'s rows
//! ([`RunRecord`](crate::experiment::RunRecord)) and of what the Python
//! binding returns.

use crate::guidance::GuidanceMode;
use crate::math::Real;
use crate::metrics::{GroupMetrics, LostAgent, RunMetrics};
use crate::scenario::Scenario;
use crate::sim::{Simulation, StopReason};
use serde::{Deserialize, Serialize};

/// One run's results: the run as a whole, per group, per agent, and the
/// machine-dependent timings kept apart ([`RunSummary::timings`]), so two
/// runs of the same scenario and seed compare equal once
/// [`RunSummary::reproducible`] has cleared them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Method label: the groups' method names, `+`-joined in first-use order.
    pub method: String,
    /// The run's seed.
    pub seed: u64,
    /// Number of agents over all groups.
    pub agents: usize,
    /// Agents on their goal circles at the end.
    pub arrived: usize,
    /// Onsets of agent–agent overlap (a contact lasting many steps counts once).
    pub agent_agent_collisions: u64,
    /// Onsets of agent–obstacle overlap.
    pub agent_obstacle_collisions: u64,
    /// Agent-steps spent overlapping another agent.
    pub agent_agent_overlap_steps: u64,
    /// Agent-steps spent overlapping an obstacle.
    pub agent_obstacle_overlap_steps: u64,
    /// Agent-steps outside the formation boundary; only when some group's
    /// method has a boundary (MDRRF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent_steps_outside_boundary: Option<u64>,
    /// Most agents outside the boundary at once; only with a boundary.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_outside_at_once: Option<u64>,
    /// When every agent was first on its goal circle at once, s (`null`:
    /// never).
    pub time_to_goal_s: Option<Real>,
    /// Simulated time at the end, s.
    pub sim_time_s: Real,
    /// Steps taken.
    pub steps: u64,
    /// Why the run stopped.
    pub stop_reason: StopReason,
    /// The time limit in force, s (the scenario's `time_limit`, or the one
    /// derived from its routes, ALGORITHM §7c).
    #[serde(default)]
    pub time_limit_s: Real,
    /// When the run stopped at its time limit with agents not home: how
    /// many of them were still moving (had left a disc of
    /// `loss_stall_radius_m` within the last `loss_stall_s`, docs/METRICS.md),
    /// so a longer limit would have let them go on; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub still_moving_at_limit: Option<usize>,
    /// The first group's formation speed v_f, m/s.
    pub formation_speed: Real,
    /// The first group's agent speed v_a, m/s.
    pub agent_speed: Real,
    /// Hash of the final state (poses, speeds, step), 16 hex digits: equal
    /// for the same scenario and seed at any thread count.
    pub state_hash: String,
    /// Route guidance: the mode and each group's routes.
    pub guidance: GuidanceSummary,
    /// Per group (formation): its name and figures.
    pub groups: Vec<GroupSummary>,
    /// Every measure of docs/METRICS.md over the whole run.
    pub metrics: RunMetrics,
    /// Per agent: when it arrived on its goal circle, s (`null`: not at the end).
    pub arrival_times_s: Vec<Option<Real>>,
    /// The agents that did not arrive: where they ended and why.
    pub lost_agents: Vec<LostAgent>,
    /// Machine-dependent: wall-clock time of the run and of its steps.
    pub timings: Timings,
    /// The files of the run folder (set by
    /// [`RunFolder::commit`](super::RunFolder::commit); empty elsewhere).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<String>,
}

/// Route guidance in a [`RunSummary`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GuidanceSummary {
    /// `route` or `none`.
    pub mode: GuidanceMode,
    /// Per group: its routes (`null`: the group follows no route).
    pub groups: Vec<Option<RouteSummary>>,
}

/// One group's route guidance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RouteSummary {
    /// Length of the first route, m.
    pub route_length_m: Real,
    /// Re-plans in all.
    pub replans: u32,
    /// Re-plans because progress stalled.
    pub replans_stalled: u32,
    /// Re-plans because the group left the route's corridor.
    pub replans_strayed: u32,
}

/// One group (formation) in a [`RunSummary`]: its name and its metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupSummary {
    /// The group's name in the scenario.
    pub name: String,
    /// Its figures (docs/METRICS.md, per group).
    #[serde(flatten)]
    pub metrics: GroupMetrics,
}

/// Wall-clock figures: they differ between machines and runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Wall-clock time from building the simulation to the last output
    /// written (the pictures drawn after it not included), s.
    pub wall_time_s: Real,
    /// Mean wall-clock time of one step, ms.
    pub mean_step_ms: Real,
}

impl RunSummary {
    /// The summary of `sim`, run from `sc` until it stopped for `reason`;
    /// `metrics` is what the collector finished with, `arrival_times_s`
    /// and `lost_agents` its per-agent figures; the wall-clock time is
    /// counted from `wall`.
    pub(crate) fn new(
        sc: &Scenario,
        sim: &Simulation,
        reason: StopReason,
        metrics: RunMetrics,
        arrival_times_s: Vec<Option<Real>>,
        lost_agents: Vec<LostAgent>,
        wall: std::time::Instant,
    ) -> Self {
        let c = sim.counters();
        let stall_s = crate::metrics::MetricsParams::default().loss_stall_s;
        let still_moving_at_limit = (reason == StopReason::TimeLimit && !lost_agents.is_empty())
            .then(|| {
                lost_agents
                    .iter()
                    .filter(|l| l.still_for_s < stall_s)
                    .count()
            });
        let boundary = sim.groups().iter().any(|g| g.method.has_boundary());
        let (formation_speed, agent_speed) = crate::scenario::speeds(sc);
        let groups = sc
            .groups()
            .iter()
            .zip(&metrics.groups)
            .map(|(g, m)| GroupSummary {
                name: g.name.clone(),
                metrics: m.clone(),
            })
            .collect();
        let routes = sim
            .route_stats()
            .iter()
            .map(|r| {
                r.map(|r| RouteSummary {
                    route_length_m: r.route_length,
                    replans: r.replans_stalled + r.replans_strayed,
                    replans_stalled: r.replans_stalled,
                    replans_strayed: r.replans_strayed,
                })
            })
            .collect();
        RunSummary {
            scenario: sc.name.clone(),
            method: sc.method_label(),
            seed: sc.seed,
            agents: sc.total_agents(),
            arrived: sim.arrived().iter().filter(|&&a| a).count(),
            agent_agent_collisions: c.agent_agent_collisions,
            agent_obstacle_collisions: c.agent_obstacle_collisions,
            agent_agent_overlap_steps: c.agent_agent_overlap_steps,
            agent_obstacle_overlap_steps: c.agent_obstacle_overlap_steps,
            agent_steps_outside_boundary: boundary.then_some(c.agent_steps_outside_boundary),
            max_outside_at_once: boundary.then_some(c.max_outside_at_once),
            time_to_goal_s: sim.all_arrived_at(),
            sim_time_s: sim.time(),
            steps: sim.steps(),
            stop_reason: reason,
            time_limit_s: sc.time_limit_s(),
            still_moving_at_limit,
            formation_speed,
            agent_speed,
            state_hash: format!("{:016x}", sim.state_hash()),
            guidance: GuidanceSummary {
                mode: sc.guidance.mode,
                groups: routes,
            },
            groups,
            metrics,
            arrival_times_s,
            lost_agents,
            timings: Timings {
                wall_time_s: wall.elapsed().as_secs_f64(),
                mean_step_ms: sim.step_times().mean_ms().unwrap_or(0.0),
            },
            files: Vec::new(),
        }
    }

    /// "time limit reached with N agents still moving" when the run
    /// stopped at its time limit while agents not home still moved
    /// ([`RunSummary::still_moving_at_limit`] above 0), for the summary
    /// printed and stderr.
    pub fn time_limit_note(&self) -> Option<String> {
        let n = self.still_moving_at_limit.filter(|&n| n > 0)?;
        let agents = if n == 1 { "agent" } else { "agents" };
        Some(format!(
            "time limit reached with {n} {agents} still moving (at {:.0} s)",
            self.time_limit_s
        ))
    }

    /// The summary without what differs between machines and runs of the
    /// same scenario and seed: [`timings`](Self::timings), the metrics'
    /// per-step compute times and the folder listing cleared. Two runs of
    /// one scenario and seed give equal `reproducible()` summaries at any
    /// thread count.
    pub fn reproducible(&self) -> RunSummary {
        let mut s = self.clone();
        s.timings = Timings::default();
        s.metrics.step_mean_ms = None;
        s.metrics.step_p95_ms = None;
        s.metrics.step_max_ms = None;
        s.files.clear();
        s
    }

    /// Whether every agent ended on its goal circle.
    pub fn all_arrived(&self) -> bool {
        self.arrived == self.agents
    }

    /// The summary as `summary.json` holds it: pretty JSON, every number
    /// at its precision ([`output::numbers`](crate::output::numbers):
    /// times 1 µs, lengths 0.1 mm, …, others 6 significant digits).
    pub fn to_json(&self) -> serde_json::Result<String> {
        crate::output::numbers::to_json_pretty(self)
    }

    /// The summary as `summary.json` reads back: every number rounded as
    /// [`to_json`](Self::to_json) writes it.
    pub fn rounded(&self) -> RunSummary {
        let mut v = serde_json::to_value(self).expect("a RunSummary is JSON");
        crate::output::numbers::round_json(&mut v);
        serde_json::from_value(v).expect("a rounded RunSummary reads back")
    }
}
