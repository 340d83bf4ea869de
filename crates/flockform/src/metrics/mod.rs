//! What a run measured: arrival, collisions, separation and clearance,
//! entrapment, boundary exits, velocity alignment (order parameter),
//! spacing uniformity, formation area, the LS quartics' crossing offsets
//! (ALGORITHM §8 claims 1–7) and compute time per step.
//!
//! A [`MetricsCollector`] is fed from the simulation's observer callback and
//! reads the simulation only (it never changes it):
//!
//! ```no_run
//! use flockform::metrics::MetricsCollector;
//! use flockform::scenario;
//! let (sc, _) = scenario::load("corridor").unwrap();
//! let mut sim = sc.build().unwrap();
//! let mut collector = MetricsCollector::default();
//! sim.run(|s| collector.observe(s));
//! let m = collector.finish(&sim);
//! println!("{}", serde_json::to_string_pretty(&m).unwrap());
//! print!("{}", collector.series().to_csv());
//! ```
//!
//! Every formula is stated on the item that computes it and, with units and
//! edge cases, in `docs/METRICS.md`. The per-observation measures are also
//! free functions ([`order_parameter`], [`coefficient_of_variation`],
//! [`nearest_neighbour_distances`], [`min_clearance`]) and small trackers
//! ([`ArrivalTracker`], [`EntrapmentTracker`]) so they can be tested and
//! reused on recorded data.

pub mod formation;
pub mod meeting;
#[cfg(test)]
mod tests;

pub use crate::math::QuantileSketch;
pub use formation::{Components, radius_of_gyration, shape_error};
use formation::{GroupTrack, GroupView, default_comm_radius};

use crate::math::{Aabb, Pose, Real, Vec2, rotate, unit};
use crate::sim::record::{BoundaryKind, GroupSample};
use crate::sim::{AgentIndex, Group, Simulation};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::fmt::Write as _;

crate::declare_params! {
    /// Settings of the measures. Every field has a default.
    #[serde(deny_unknown_fields, default)]
    pub struct MetricsParams {
        /// An agent is *moving* (counts in the order parameter) when its
        /// forward speed exceeds this.
        moving_speed_mps: Real = 1e-3, unit "m/s", ge 0, inf;
        /// Entrapment window W.
        entrapment_window_s: Real = 30.0, unit "s", gt 0, inf;
        /// Least progress toward its goal an agent must make over the window
        /// not to count as entrapped.
        entrapment_progress_m: Real = 0.05, unit "m", ge 0, inf;
        /// Least spacing of the entrapment tracker's snapshots (the window's
        /// resolution: the effective window is W to W + this + Δt); at most W.
        entrapment_sample_s: Real = 0.5, unit "s", gt 0, inf;
        /// Keep one time-series row every this many observations (the last
        /// observation always gets a row at [`MetricsCollector::finish`]).
        series_every: u64 = 1, unit "count", ge 1, inf;
        /// Loss causes: an obstacle this close along a lost agent's straight
        /// line to its goal (and nearer than the goal) blocks it. Also the
        /// reach of the pocket fan's rays.
        loss_block_range_m: Real = 0.6, unit "m", gt 0, inf;
        /// Loss causes: full width of the fan of rays, centred on the goal
        /// direction, that must all be blocked within `loss_block_range_m` for a
        /// concave pocket. Above 180 so a straight wall can never block it all.
        loss_pocket_fan_deg: Real = 240.0, unit "deg", gt 180, le 360;
        /// Loss causes: number of rays in the pocket fan, evenly spread over
        /// it, both edges included (default: every 15°).
        loss_pocket_rays: usize = 17, unit "count", ge 3, inf;
        /// Loss causes: a lost agent that stayed within `loss_stall_radius_m` of
        /// one point for at least this long at the end is stalled.
        loss_stall_s: Real = 10.0, unit "s", gt 0, inf;
        /// Loss causes: the stall radius ε.
        loss_stall_radius_m: Real = 0.02, unit "m", gt 0, inf;
        /// Boundary exits: the spline is sampled this many times finer than the
        /// MDRRF-CC border to tell an exit between samples (see
        /// [`ExitTracker`]).
        exit_refine: usize = 10, unit "count", ge 1, inf;
        /// Fragmentation: the communication radius r_c joining two agents.
        /// `None` (the default): `comm_radius_factor` × the largest
        /// nearest-neighbour distance of the group's nominal pattern.
        comm_radius_m: Option<Real> = None => "none (from comm_radius_factor)", unit "m", gt 0, inf;
        /// Fragmentation: r_c as a multiple of the nominal pattern's largest
        /// nearest-neighbour distance, when `comm_radius_m` is not set (at 1
        /// or below the nominal pattern itself may count as split).
        comm_radius_factor: Real = 2.0, unit "1", gt 1, inf;
        /// Meetings: another group is *near* a group when one of its agents
        /// is within this distance (centre to centre) of one of the group's
        /// agents; the group's stopped agents then count as waiting
        /// (`metrics::meeting`, docs/METRICS.md "Meetings").
        meeting_distance_m: Real = 1.5, unit "m", gt 0, inf;
    }
}

/// Everything a run measured, flat, with units in the field names
/// (`_s` seconds, `_m` metres, `_ms` milliseconds). `None` (JSON `null`)
/// marks a measure that is undefined for the run (see each field).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Number of agents N.
    pub agents: usize,
    /// Simulated time at the end, s.
    pub sim_time_s: Real,
    /// Steps taken.
    pub steps: u64,
    /// Observations the collector received (normally steps + 1).
    pub observations: u64,

    /// Agents on their goal circle (‖p_i − g_i‖ ≤ r_goal) at the end.
    pub arrived_at_end: usize,
    /// `arrived_at_end / N` (0 for N = 0).
    pub arrival_fraction: Real,
    /// Fraction of agents that were on their goal circle at any observation.
    pub ever_arrived_fraction: Real,
    /// Time to goal: the earliest t from which every agent stayed on its goal
    /// circle to the end, i.e. max_i of agent i's last entry time, s. `None`
    /// unless every agent is on its goal circle at the end (and for N = 0).
    pub time_to_goal_s: Option<Real>,
    /// First time any agent was on its goal circle, s.
    pub first_arrival_s: Option<Real>,
    /// Median of the per-agent arrival times a_i over the agents that
    /// arrived (`arrived_at_end` of them; see
    /// [`ArrivalTracker::arrival_times`]), s. `None` if none arrived.
    pub arrival_time_median_s: Option<Real>,
    /// 90th percentile (nearest rank) of the per-agent arrival times over
    /// the agents that arrived, s. `None` if none arrived.
    pub arrival_time_p90_s: Option<Real>,

    /// Onsets of agent–agent body overlap (from the simulation's counters).
    pub agent_agent_collisions: u64,
    /// Onsets of agent–obstacle body overlap (from the counters).
    pub agent_obstacle_collisions: u64,
    /// Agent-steps spent overlapping another agent (both agents count).
    pub agent_agent_overlap_steps: u64,
    /// Agent-steps spent overlapping an obstacle.
    pub agent_obstacle_overlap_steps: u64,

    /// Minimum separation: smallest centre-to-centre distance between any two
    /// agents at any observation, m. `None` for N < 2.
    pub min_separation_m: Option<Real>,
    /// When the minimum separation was first reached, s.
    pub min_separation_t_s: Option<Real>,
    /// Minimum clearance: smallest (distance from an agent's centre to the
    /// nearest obstacle surface or world side) − body_reach, at any
    /// observation, m. Negative: the body may touch. `None` for N = 0.
    pub min_clearance_m: Option<Real>,
    /// When the minimum clearance was first reached, s.
    pub min_clearance_t_s: Option<Real>,

    /// Entrapment window W used, s.
    pub entrapment_window_s: Real,
    /// Entrapment progress threshold δ used, m.
    pub entrapment_progress_m: Real,
    /// Agents entrapped at the last observation (see [`EntrapmentTracker`]).
    pub entrapped_at_end: usize,
    /// Agents entrapped at any observation.
    pub entrapped_ever: usize,
    /// Onsets of entrapment (an agent can be entrapped, escape, and again;
    /// an agent whose progress hovers near δ flickers, so prefer
    /// `entrapped_ever` and `entrapped_at_end` as headline numbers).
    pub entrapment_onsets: u64,
    /// First time any agent was entrapped, s.
    pub first_entrapment_s: Option<Real>,

    /// Lost agents: N − `arrived_at_end`, every agent not on its goal circle
    /// at the end, whatever the reason. The sum of the `lost_*` counts.
    pub lost: usize,
    /// Lost agents whose cause is [`LossCause::ConcavePocket`].
    pub lost_concave_pocket: usize,
    /// Lost agents whose cause is [`LossCause::BehindWall`].
    pub lost_behind_wall: usize,
    /// Lost agents whose cause is [`LossCause::OutsideBoundary`].
    pub lost_outside_boundary: usize,
    /// Lost agents whose cause is [`LossCause::Stalled`].
    pub lost_stalled: usize,
    /// Lost agents whose cause is [`LossCause::Moving`].
    pub lost_moving: usize,

    /// Whether any group has a formation boundary.
    pub has_boundary: bool,
    /// Agent-steps outside the formation boundary (from the counters).
    pub agent_steps_outside_boundary: u64,
    /// Most agents outside the boundary at once (from the counters).
    pub max_outside_at_once: u64,
    /// Boundary exits: onsets of a *travelling* agent (not on its goal
    /// circle, its formation not settled) outside its formation's boundary
    /// after being inside it at the previous observation (see
    /// [`ExitTracker`]). `exits_boundary_moved + exits_walked_out`.
    pub boundary_exits: u64,
    /// Exits where the boundary moved over the agent: its previous position
    /// is already outside the boundary fitted this step, the one it planned
    /// the step against.
    pub exits_boundary_moved: u64,
    /// Exits where the agent walked out: its previous position is inside the
    /// boundary fitted this step, its new one outside.
    pub exits_walked_out: u64,
    /// MDRRF-CC: exits between samples, outside the spline polygon but
    /// inside the spline sampled `exit_refine`× finer
    /// ([`SplineExit::between_samples`](crate::formation::SplineExit)).
    /// `None` without a spline boundary.
    pub exits_between_samples: Option<u64>,
    /// MDRRF-CC: exits from a position with no border point within δL, so
    /// the bounding force was off
    /// ([`SplineExit::force_gap`](crate::formation::SplineExit)). `None`
    /// without a spline boundary.
    pub exits_force_gap: Option<u64>,
    /// Agent-seconds outside the boundary while travelling: Σ over
    /// observations after the first of (time since the previous one) ×
    /// travelling agents outside, s.
    pub outside_travelling_agent_s: Real,

    /// Travel-phase order parameter: time mean of φ over the *travelling*
    /// agents (moving and not on their goal circle, see
    /// [`travel_order_parameter`]), over observations where some agent
    /// travels. `None` if none ever does. The headline alignment measure.
    pub order_mean: Option<Real>,
    /// Travel-phase spacing CV: time mean of the nearest-neighbour spacing CV
    /// among the travelling agents, over observations with at least two of
    /// them (and mean spacing > 0).
    pub spacing_cv_mean: Option<Real>,
    /// Whole-run order parameter (the definition before the travel phase):
    /// time mean of φ over every moving agent, arrived ones included. Kept
    /// for comparison only; parked agents' headings dominate it after
    /// arrival.
    pub order_all_mean: Option<Real>,
    /// Whole-run spacing CV: time mean of the spacing CV over all agents,
    /// stopped and arrived ones included (N ≥ 2). For comparison only.
    pub spacing_cv_all_mean: Option<Real>,

    /// Smallest formation area ratio (control-polygon area / nominal) of any
    /// group at any observation. `None` without groups.
    pub area_ratio_min: Option<Real>,
    /// Mean area ratio over groups and observations.
    pub area_ratio_mean: Option<Real>,
    /// Largest area ratio of any group at any observation.
    pub area_ratio_max: Option<Real>,

    /// Largest distance between the LS quartics' front crossing and the front
    /// node, over groups and observations where they cross, m. `None`
    /// without LS boundaries (or if they never cross there).
    pub crossing_front_max_m: Option<Real>,
    /// Mean front crossing offset over the same group-observations, m.
    pub crossing_front_mean_m: Option<Real>,
    /// Largest rear crossing offset, m.
    pub crossing_rear_max_m: Option<Real>,
    /// Mean rear crossing offset, m.
    pub crossing_rear_mean_m: Option<Real>,
    /// Group-observations where the quartics did not cross near the front or
    /// the rear node (offset infinite; excluded from the max and mean).
    pub crossing_missing: u64,

    /// Shape error: time mean over the travel window of the RMS distance
    /// of the agents from their group's nominal pattern after a best rigid
    /// fit ([`shape_error`]), the groups' means weighted by agents, m.
    /// `None` if no group has an observation in its travel window.
    pub shape_error_mean_m: Option<Real>,
    /// Largest shape error of any group at any observation of its travel
    /// window, m.
    pub shape_error_max_m: Option<Real>,
    /// Radius of gyration ([`radius_of_gyration`]) of each group's agents,
    /// time mean over the travel window, groups weighted by agents, m.
    pub gyration_mean_m: Option<Real>,
    /// The same mean over the nominal patterns' radii of gyration: 1 when
    /// groups keep their nominal extent, above 1 when they spread.
    pub gyration_ratio_mean: Option<Real>,
    /// Connected components of each group under its communication radius,
    /// time mean over the travel window, groups weighted by agents (1:
    /// never split).
    pub components_mean: Option<Real>,
    /// Most components of any group at any observation of its travel window.
    pub components_max: Option<Real>,
    /// Fraction of the travel window a group spent split (more than one
    /// component), groups weighted by agents.
    pub split_fraction: Option<Real>,
    /// Fraction of agent-steps (after the first observation) in which an
    /// agent not on its goal circle at the step's start stood still
    /// (forward speed ≤ `moving_speed_mps` at the step's end).
    pub stopped_fraction: Option<Real>,
    /// 99th percentile (nearest rank, within 0.5 %: [`QuantileSketch`]) over
    /// the same agent-steps of |v_k − v_{k−1}| / Δt, m/s².
    pub accel_p99_mps2: Option<Real>,
    /// Largest |v_k − v_{k−1}| / Δt over those agent-steps, m/s².
    pub accel_max_mps2: Option<Real>,
    /// 99th percentile of |ω_k − ω_{k−1}| / Δt over those agent-steps, rad/s².
    pub angular_accel_p99_radps2: Option<Real>,
    /// Path length against the route: mean over agents of the distance the
    /// agent travelled over the whole run divided by its group's route
    /// length (the first route planned), or its straight start–goal
    /// distance for a group without route guidance.
    pub path_ratio_mean: Option<Real>,

    /// Mean wall-clock compute time per step, ms (`None` before any step).
    pub step_mean_ms: Option<Real>,
    /// 95th percentile (nearest rank) of the compute time per step, ms,
    /// from a bounded sketch: at or above the exact value and less than
    /// 0.5 % above it.
    pub step_p95_ms: Option<Real>,
    /// Longest step, ms.
    pub step_max_ms: Option<Real>,

    /// Meetings ([`meeting`]; `None` with one group): the fraction of
    /// agent-steps off the goal circle spent waiting — stopped while
    /// another group is within `meeting_distance_m` —, pooled over groups.
    #[serde(default)]
    pub waiting_fraction: Option<Real>,
    /// Meetings: agent-seconds that agents spent inside another group's
    /// footprint (the convex hull of its agents), summed over groups, s.
    #[serde(default)]
    pub interpenetration_agent_s: Real,

    /// The same core figures for each group (formation), by group id.
    pub groups: Vec<GroupMetrics>,
}

/// What one group (formation) of a run measured. Collisions between two
/// groups count in both; the run's totals count them once.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupMetrics {
    /// Group id (its position in the scenario).
    pub group: usize,
    /// The group's method.
    pub method: String,
    /// Agents in the group.
    pub agents: usize,
    /// Agents on their goal circle at the end.
    pub arrived_at_end: usize,
    /// `arrived_at_end / agents`.
    pub arrival_fraction: Real,
    /// Time to goal of the group: max of its agents' arrival times, s
    /// (`None` unless all of them are on their goal circles at the end).
    pub time_to_goal_s: Option<Real>,
    /// Median arrival time over the group's arrived agents, s.
    pub arrival_time_median_s: Option<Real>,
    /// Onsets of agent–agent overlap involving this group's agents.
    pub agent_agent_collisions: u64,
    /// Of those, onsets with an agent of another group.
    pub collisions_with_other_groups: u64,
    /// Onsets of agent–obstacle overlap of this group's agents.
    pub agent_obstacle_collisions: u64,
    /// Travel-phase order parameter within the group: time mean of φ over
    /// its travelling agents (`None` if none ever travels).
    pub order_mean: Option<Real>,
    /// Mean area ratio of the group's formation (1 without a boundary).
    pub area_ratio_mean: Option<Real>,
    /// Smallest area ratio of the group's formation.
    pub area_ratio_min: Option<Real>,
    /// Agent-seconds the group's travelling agents spent outside its
    /// formation's boundary ([`ExitTracker`]), s. `None` for a method
    /// without a boundary (the measure is not defined for it).
    pub outside_travelling_agent_s: Option<Real>,
    /// Shape error after a best rigid fit to the group's nominal pattern,
    /// time mean over the group's travel window, m (see [`RunMetrics`]).
    pub shape_error_mean_m: Option<Real>,
    /// Largest shape error over the travel window, m.
    pub shape_error_max_m: Option<Real>,
    /// Radius of gyration, time mean over the travel window, m.
    pub gyration_mean_m: Option<Real>,
    /// Largest radius of gyration over the travel window, m.
    pub gyration_max_m: Option<Real>,
    /// Radius of gyration of the nominal pattern, m.
    pub gyration_nominal_m: Real,
    /// Communication radius used for the components, m.
    pub comm_radius_m: Real,
    /// Connected components, time mean over the travel window.
    pub components_mean: Option<Real>,
    /// Most connected components at once in the travel window.
    pub components_max: Option<Real>,
    /// Time spent split (more than one component) in the travel window, s.
    pub split_time_s: Real,
    /// `split_time_s` over the travel window's length.
    pub split_fraction: Option<Real>,
    /// Length of the travel window, s: from the first observation to the
    /// first at which every agent of the group is on its goal circle (or
    /// the end).
    pub travel_window_s: Real,
    /// Fraction of the group's agent-steps off the goal circle spent still.
    pub stopped_fraction: Option<Real>,
    /// 99th percentile of the group's linear accelerations, m/s².
    pub accel_p99_mps2: Option<Real>,
    /// 99th percentile of the group's angular accelerations, rad/s².
    pub angular_accel_p99_radps2: Option<Real>,
    /// Mean over the group's agents of path length / route length.
    pub path_ratio_mean: Option<Real>,
    /// Fraction of the group's agent-steps off its goal circle spent
    /// waiting: stopped while another group is near ([`meeting`]; `None`
    /// with one group).
    #[serde(default)]
    pub waiting_fraction: Option<Real>,
    /// Time lost waiting: agent-seconds waiting over the group's agents,
    /// s per agent.
    #[serde(default)]
    pub waiting_s: Real,
    /// Time another group was near, s.
    #[serde(default)]
    pub near_other_group_s: Real,
    /// Agent-seconds of other groups' agents inside this group's footprint
    /// (the convex hull of its agents), s.
    #[serde(default)]
    pub intruders_agent_s: Real,
    /// Time with at least one agent of another group inside the footprint, s.
    #[serde(default)]
    pub interpenetrated_s: Real,
    /// Most agents of other groups inside the footprint at once.
    #[serde(default)]
    pub intruders_max: usize,
}

/// One row of the time series: the state at one observation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesRow {
    /// Simulated time, s.
    pub t_s: Real,
    /// Agents on their goal circle.
    pub arrived: usize,
    /// Agents not outside their formation's boundary (agents of groups
    /// without a boundary count as inside).
    pub inside_boundary: usize,
    /// Travel-phase order parameter φ over the travelling agents (`None`:
    /// nobody travelling).
    pub order: Option<Real>,
    /// Nearest-neighbour spacing CV among the travelling agents (`None`:
    /// fewer than two travelling, or mean spacing 0).
    pub spacing_cv: Option<Real>,
    /// Mean forward speed over all agents (stopped ones included), m/s.
    pub mean_speed_mps: Real,
    /// Smallest centre-to-centre distance now, m (`None`: N < 2).
    pub min_separation_m: Option<Real>,
    /// Smallest clearance now, m (`None`: N = 0).
    pub min_clearance_m: Option<Real>,
    /// Travelling agents: moving and not on their goal circle.
    pub travelling: usize,
    /// Order parameter over every moving agent, arrived ones included.
    pub order_all: Option<Real>,
    /// Spacing CV over all agents (`None`: N < 2).
    pub spacing_cv_all: Option<Real>,
    /// Area ratio of each group, by group id.
    pub area_ratio: Vec<Real>,
}

/// The time series of a run, one [`SeriesRow`] per kept observation.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct TimeSeries {
    /// Rows in time order.
    pub rows: Vec<SeriesRow>,
}

impl TimeSeries {
    /// The CSV header: fixed columns, then `area_ratio_g<k>` per group.
    pub fn csv_header(groups: usize) -> String {
        let mut s = String::from(
            "t_s,arrived,inside_boundary,order,spacing_cv,mean_speed_mps,min_separation_m,min_clearance_m,\
             travelling,order_all,spacing_cv_all",
        );
        for g in 0..groups {
            let _ = write!(s, ",area_ratio_g{g}");
        }
        s
    }

    /// The series as CSV text (header and one line per row; see
    /// [`push_csv_row`](Self::push_csv_row)).
    pub fn to_csv(&self) -> String {
        let groups = self
            .rows
            .iter()
            .map(|r| r.area_ratio.len())
            .max()
            .unwrap_or(0);
        let mut s = Self::csv_header(groups);
        s.push('\n');
        for r in &self.rows {
            Self::push_csv_row(&mut s, r, groups);
        }
        s
    }

    /// Appends one CSV line (with its newline) for `r` with `groups` area
    /// columns: an undefined value is an empty cell; numbers at
    /// [`output::PRECISION`](crate::output::PRECISION) (times 1 µs,
    /// distances 0.1 mm, speeds 0.1 mm/s, ratios 1e-4).
    pub fn push_csv_row(s: &mut String, r: &SeriesRow, groups: usize) {
        use crate::output::{PRECISION as P, push_fixed};
        let opt = |s: &mut String, v: Option<Real>, d: usize| {
            s.push(',');
            if let Some(v) = v {
                push_fixed(s, v, d, "");
            }
        };
        push_fixed(s, r.t_s, P.time, "");
        let _ = write!(s, ",{},{}", r.arrived, r.inside_boundary);
        opt(s, r.order, P.ratio);
        opt(s, r.spacing_cv, P.ratio);
        opt(s, Some(r.mean_speed_mps), P.speed);
        opt(s, r.min_separation_m, P.position);
        opt(s, r.min_clearance_m, P.position);
        let _ = write!(s, ",{}", r.travelling);
        opt(s, r.order_all, P.ratio);
        opt(s, r.spacing_cv_all, P.ratio);
        for g in 0..groups {
            opt(s, r.area_ratio.get(g).copied(), P.ratio);
        }
        s.push('\n');
    }
}

/// Order parameter (velocity alignment) over the *moving* agents
/// M = { i : v_i > `moving_speed` }:
/// φ = ‖(1/|M|) Σ_{i∈M} (cos θ_i, sin θ_i)‖ ∈ [0, 1].
/// Robots never reverse, so θ_i is the velocity direction. `None` when no
/// agent moves (all stopped, or N = 0).
pub fn order_parameter(poses: &[Pose], speeds: &[Real], moving_speed: Real) -> Option<Real> {
    order_over(poses, |i| speeds[i] > moving_speed)
}

/// Travel-phase order parameter, the headline alignment measure: φ over
/// the *travelling* agents T = { i : v_i > `moving_speed` and agent i is not
/// on its goal circle (`on_goal[i]` false) }. Agents that have arrived are
/// left out even while they manoeuvre to park, since their headings say
/// nothing about the flock's travel. `None` when nobody travels.
pub fn travel_order_parameter(
    poses: &[Pose],
    speeds: &[Real],
    on_goal: &[bool],
    moving_speed: Real,
) -> Option<Real> {
    order_over(poses, |i| speeds[i] > moving_speed && !on_goal[i])
}

/// ‖mean unit heading‖ over the agents `pick` selects (`None`: none).
fn order_over(poses: &[Pose], pick: impl Fn(usize) -> bool) -> Option<Real> {
    let mut sum = Vec2::ZERO;
    let mut m = 0usize;
    for (i, p) in poses.iter().enumerate() {
        if pick(i) {
            sum += unit(p.theta);
            m += 1;
        }
    }
    (m > 0).then(|| (sum.length() / m as Real).min(1.0))
}

/// Coefficient of variation of `xs`: population standard deviation over
/// mean, σ/μ with σ² = (1/n) Σ (x − μ)². `None` when `xs` is empty or
/// μ ≤ 0.
pub fn coefficient_of_variation(xs: &[Real]) -> Option<Real> {
    if xs.is_empty() {
        return None;
    }
    let n = xs.len() as Real;
    let mean = xs.iter().sum::<Real>() / n;
    if mean <= 0.0 {
        return None;
    }
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<Real>() / n;
    Some(var.sqrt() / mean)
}

/// Nearest-neighbour distance of every agent: `out[i] = min_{j≠i} ‖p_i − p_j‖`
/// (centre to centre, m, all groups together). Empty for N < 2. Brute force,
/// O(N²); the collector uses a grid above 64 agents.
pub fn nearest_neighbour_distances(poses: &[Pose], out: &mut Vec<Real>) {
    out.clear();
    if poses.len() < 2 {
        return;
    }
    for (i, a) in poses.iter().enumerate() {
        let d = poses
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, b)| (a.p - b.p).length())
            .fold(Real::INFINITY, Real::min);
        out.push(d);
    }
}

/// Smallest clearance over agents and the agent reaching it:
/// min_i (`world.distance(p_i)` − `body_reach`), m. `world.distance` is the
/// distance from the centre to the nearest obstacle surface or world side
/// (0 inside an obstacle). Subtracting the body's largest semi-axis makes it
/// a lower bound on the true body-to-obstacle gap (exact for a round body).
/// `None` for N = 0.
pub fn min_clearance(world: &World, poses: &[Pose], body_reach: Real) -> Option<(Real, usize)> {
    min_clearance_with(world, poses, body_reach, &mut Vec::new())
}

/// [`min_clearance`] with a reusable buffer. Agents are searched in order
/// of the grid's lower bound on their distance
/// ([`World::distance_lower_bound`], ties by id), each search capped by
/// the best so far, and agents whose bound cannot beat it are skipped: in
/// an open world the first searched is the one nearest a wall, so no
/// search spans the open area (exact; on equal clearances the lowest id
/// is reported, as in id order).
pub fn min_clearance_with(
    world: &World,
    poses: &[Pose],
    body_reach: Real,
    order: &mut Vec<(Real, u32)>,
) -> Option<(Real, usize)> {
    order.clear();
    order.extend(
        poses
            .iter()
            .enumerate()
            .map(|(i, p)| (world.distance_lower_bound(p.p), i as u32)),
    );
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<(Real, usize)> = None;
    for &(lb, i) in order.iter() {
        let i = i as usize;
        // A cap safely above the best's distance: a search that reaches it
        // is certainly worse (and stops there); one below it is exact.
        let cap = best.map_or(Real::INFINITY, |b| {
            (b.0 + body_reach) * (1.0 + 1e-9) + 1e-12
        });
        if lb >= cap {
            // Sorted: no later agent can beat or tie the best either.
            break;
        }
        let raw = world.distance_capped(poses[i].p, cap);
        if best.is_some() && raw >= cap {
            continue;
        }
        let d = raw - body_reach;
        if best.is_none_or(|b| d < b.0 || (d == b.0 && i < b.1)) {
            best = Some((d, i));
        }
    }
    best
}

/// Nearest-neighbour search: brute force for small N, an agent index
/// ([`AgentIndex`]) with growing search squares above: the simulation's
/// own index of the step ([`Neighbours::distances_in`], what the collector
/// uses) or one built here ([`Neighbours::distances`]).
#[derive(Clone, Debug)]
pub(crate) struct Neighbours {
    index: AgentIndex,
    near: Vec<u32>,
}

/// Agent count above which nearest neighbours use the grid.
const GRID_ABOVE: usize = 64;

impl Neighbours {
    /// A search whose own index (for [`Neighbours::distances`]) has cells
    /// of `cell` m.
    pub(crate) fn new(cell: Real) -> Self {
        Self {
            index: AgentIndex::new(cell),
            near: Vec::new(),
        }
    }

    /// Same result as [`nearest_neighbour_distances`], through an index
    /// built here over `poses`.
    pub(crate) fn distances(&mut self, poses: &[Pose], out: &mut Vec<Real>) {
        if poses.len() <= GRID_ABOVE {
            return nearest_neighbour_distances(poses, out);
        }
        let mut index = std::mem::replace(&mut self.index, AgentIndex::new(1.0));
        index.rebuild(poses);
        self.distances_in(&index, poses, None, out);
        self.index = index;
    }

    /// Nearest-neighbour distance of every picked agent to the nearest
    /// other picked agent (all agents when `pick` is `None`), in id order,
    /// into `out` (empty for fewer than two picked), m; `index` must hold
    /// `poses` (the simulation's index of the step). Exact: an agent within
    /// r of p_i lies in a cell the square of half-side r meets, so the
    /// search doubles r from half a cell until the nearest found is within
    /// r; an agent with nobody within 8 cells is scanned linearly. With
    /// bounded density that is O(N) per call.
    pub(crate) fn distances_in(
        &mut self,
        index: &AgentIndex,
        poses: &[Pose],
        pick: Option<&[bool]>,
        out: &mut Vec<Real>,
    ) {
        out.clear();
        let picked = |j: usize| pick.is_none_or(|p| p[j]);
        let count = pick.map_or(poses.len(), |p| p.iter().filter(|&&b| b).count());
        if count < 2 {
            return;
        }
        let scan = |i: usize| {
            let a = poses[i].p;
            (0..poses.len())
                .filter(|&j| j != i && picked(j))
                .map(|j| (a - poses[j].p).length())
                .fold(Real::INFINITY, Real::min)
        };
        if count <= GRID_ABOVE {
            out.extend((0..poses.len()).filter(|&i| picked(i)).map(scan));
            return;
        }
        let h = index.cell_size();
        for i in (0..poses.len()).filter(|&i| picked(i)) {
            let a = poses[i].p;
            let mut r = 0.5 * h;
            let d = loop {
                if r > 8.0 * h {
                    // Isolated agent: a linear scan beats scanning many cells.
                    break scan(i);
                }
                index.near(Aabb::around(a, r), &mut self.near);
                let d = self
                    .near
                    .iter()
                    .map(|&j| j as usize)
                    .filter(|&j| j != i && picked(j))
                    .map(|j| (a - poses[j].p).length())
                    .fold(Real::INFINITY, Real::min);
                if d <= r {
                    break d;
                }
                r *= 2.0;
            };
            out.push(d);
        }
    }
}

/// Arrival bookkeeping from per-observation "on goal circle" flags.
#[derive(Clone, Debug, Default)]
pub struct ArrivalTracker {
    since: Vec<Option<Real>>,
    ever: Vec<bool>,
    first: Option<Real>,
}

impl ArrivalTracker {
    /// Records one observation at time `t` (s): `on_goal[i]` whether agent i
    /// is on its goal circle. Agent i's entry time is the t at which it was
    /// last seen entering (on goal now, not at the previous observation).
    pub fn observe(&mut self, t: Real, on_goal: &[bool]) {
        self.since.resize(on_goal.len(), None);
        self.ever.resize(on_goal.len(), false);
        for (i, &on) in on_goal.iter().enumerate() {
            if on {
                self.since[i].get_or_insert(t);
                self.ever[i] = true;
                self.first.get_or_insert(t);
            } else {
                self.since[i] = None;
            }
        }
    }
    /// Time to goal: the latest entry time over agents, provided every agent
    /// is on its goal circle now; `None` otherwise (or with no agents), s.
    pub fn time_to_goal(&self) -> Option<Real> {
        if self.since.is_empty() {
            return None;
        }
        self.since
            .iter()
            .try_fold(Real::NEG_INFINITY, |m, s| s.map(|t| m.max(t)))
    }
    /// Per-agent arrival times a_i, s, by agent id: the entry time of the
    /// stay on its goal circle that lasts to the last observation (the time
    /// from which it stayed on its goal circle); `None` for an agent not on
    /// its goal circle at the last observation. Time to goal is their max.
    pub fn arrival_times(&self) -> &[Option<Real>] {
        &self.since
    }
    /// First time any agent was on its goal circle, s.
    pub fn first_arrival(&self) -> Option<Real> {
        self.first
    }
    /// Agents on their goal circle at the last observation.
    pub fn on_goal(&self) -> usize {
        self.since.iter().filter(|s| s.is_some()).count()
    }
    /// Agents that were on their goal circle at any observation.
    pub fn ever(&self) -> usize {
        self.ever.iter().filter(|&&e| e).count()
    }
}

/// Entrapment: agent i is *entrapped* at an observation at time t when
/// (1) it is not on its goal circle at t, (2) a snapshot taken at some
/// t_ref ≤ t − W exists, and (3) d_i(t_ref) − d_i(t) < δ, where d_i is the
/// distance from its centre to its goal point and t_ref is the newest such
/// snapshot. Snapshots are taken at the first observation and then at the
/// first observation at least `sample_s` after the previous one, so
/// t − t_ref ∈ [W, W + sample_s + Δt). No agent is entrapped during the
/// first W seconds.
#[derive(Clone, Debug)]
pub struct EntrapmentTracker {
    window: Real,
    progress: Real,
    sample: Real,
    snaps: VecDeque<(Real, Vec<Real>)>,
    spare: Vec<Vec<Real>>,
    now: Vec<bool>,
    ever: Vec<bool>,
    onsets: u64,
    first: Option<Real>,
}

impl EntrapmentTracker {
    /// A tracker with window W = `window_s` (s), progress threshold
    /// δ = `progress_m` (m) and snapshot spacing `sample_s` (s).
    pub fn new(window_s: Real, progress_m: Real, sample_s: Real) -> Self {
        Self {
            window: window_s,
            progress: progress_m,
            sample: sample_s,
            snaps: VecDeque::new(),
            spare: Vec::new(),
            now: Vec::new(),
            ever: Vec::new(),
            onsets: 0,
            first: None,
        }
    }

    /// Records one observation: time `t` (s), each agent's distance to its
    /// goal point `dist` (m) and whether it is on its goal circle.
    pub fn observe(&mut self, t: Real, dist: &[Real], on_goal: &[bool]) {
        let n = dist.len();
        self.now.resize(n, false);
        self.ever.resize(n, false);
        let cut = t - self.window + 1e-9;
        // Keep exactly one snapshot at or before t − W (the newest).
        while self.snaps.len() >= 2 && self.snaps[1].0 <= cut {
            if let Some((_, buf)) = self.snaps.pop_front() {
                self.spare.push(buf);
            }
        }
        let reference = self.snaps.front().filter(|s| s.0 <= cut);
        for i in 0..n {
            let trapped = match reference {
                Some((_, d0)) if d0.len() == n => !on_goal[i] && d0[i] - dist[i] < self.progress,
                _ => false,
            };
            if trapped && !self.now[i] {
                self.onsets += 1;
                self.first.get_or_insert(t);
            }
            self.now[i] = trapped;
            self.ever[i] |= trapped;
        }
        let due = self
            .snaps
            .back()
            .is_none_or(|s| t >= s.0 + self.sample - 1e-9);
        if due {
            let mut buf = self.spare.pop().unwrap_or_default();
            buf.clear();
            buf.extend_from_slice(dist);
            self.snaps.push_back((t, buf));
        }
    }
    /// Whether each agent is entrapped at the last observation.
    pub fn entrapped(&self) -> &[bool] {
        &self.now
    }
    /// Agents entrapped at the last observation.
    pub fn count_now(&self) -> usize {
        self.now.iter().filter(|&&e| e).count()
    }
    /// Agents entrapped at any observation.
    pub fn count_ever(&self) -> usize {
        self.ever.iter().filter(|&&e| e).count()
    }
    /// Onsets of entrapment over all agents.
    pub fn onsets(&self) -> u64 {
        self.onsets
    }
    /// First time any agent was entrapped, s.
    pub fn first(&self) -> Option<Real> {
        self.first
    }
}

/// Boundary exits, counted per run. At each observation (after the first)
/// an agent is *travelling* when it is not on its goal circle and its
/// formation is not settled. A travelling agent at p_k outside its
/// formation's boundary B_k ([`GroupMethod::outside`]) that was inside the
/// boundary at the previous observation makes one *exit*, classified with
/// its previous position p_{k−1} (B_k is fitted from the step's starting
/// poses, before the agents plan against it):
/// - *boundary moved* when p_{k−1} is already outside B_k (the refit put
///   the agent outside before it moved), else *walked out* (its own step
///   crossed B_k);
/// - for a spline boundary, [`GroupMethod::spline_exit`]: *between samples*
///   (outside the sampled polygon, inside the spline sampled `refine`×
///   finer) and *force gap* (no border point within δL of p_{k−1}).
///
/// Costs two `outside` calls per agent and observation; the spline is
/// refined on exit events only.
///
/// [`GroupMethod::outside`]: crate::methods::GroupMethod::outside
/// [`GroupMethod::spline_exit`]: crate::methods::GroupMethod::spline_exit
#[derive(Clone, Debug, Default)]
pub struct ExitTracker {
    refine: usize,
    prev: Vec<Vec2>,
    inside: Vec<bool>,
    t_prev: Option<Real>,
    counts: ExitCounts,
    /// Agent-seconds outside while travelling, per group, s.
    group_outside: Vec<Real>,
}

/// What an [`ExitTracker`] counted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExitCounts {
    /// Exits.
    pub exits: u64,
    /// Exits where the boundary moved over the agent.
    pub boundary_moved: u64,
    /// Exits where the agent walked out.
    pub walked_out: u64,
    /// Spline exits between samples.
    pub between_samples: u64,
    /// Spline exits in a force gap.
    pub force_gap: u64,
    /// Agent-seconds outside while travelling, s.
    pub outside_agent_s: Real,
}

impl ExitTracker {
    /// A tracker refining spline borders `refine`× (≥ 1) to classify exits.
    pub fn new(refine: usize) -> Self {
        Self {
            refine: refine.max(1),
            ..Self::default()
        }
    }

    /// Records one observation at time `t` (s): the groups with their
    /// current boundaries, every agent's pose by id and whether it is on its
    /// goal circle. Returns how many of the groups' agents are inside their
    /// boundary (agents of groups without one count as inside).
    pub fn observe(
        &mut self,
        t: Real,
        groups: &[Group],
        poses: &[Pose],
        on_goal: &[bool],
    ) -> usize {
        let n = poses.len();
        let dt = match self.t_prev {
            Some(t0) if self.prev.len() == n => Some(t - t0),
            _ => None,
        };
        self.prev.resize(n, Vec2::ZERO);
        self.inside.resize(n, true);
        let c = &mut self.counts;
        self.group_outside.resize(groups.len(), 0.0);
        let mut inside = 0;
        for (gi, g) in groups.iter().enumerate() {
            let travelling_group = !g.method.settled();
            for a in g.agents.clone() {
                let p = poses[a].p;
                let out = g.method.outside(p) == Some(true);
                inside += usize::from(!out);
                if let Some(dt) = dt
                    && out
                    && travelling_group
                    && !on_goal[a]
                {
                    c.outside_agent_s += dt;
                    self.group_outside[gi] += dt;
                    if self.inside[a] {
                        let before = self.prev[a];
                        c.exits += 1;
                        if g.method.outside(before) == Some(true) {
                            c.boundary_moved += 1;
                        } else {
                            c.walked_out += 1;
                        }
                        if let Some(e) = g.method.spline_exit(p, before, self.refine) {
                            c.between_samples += u64::from(e.between_samples);
                            c.force_gap += u64::from(e.force_gap);
                        }
                    }
                }
                self.inside[a] = !out;
                self.prev[a] = p;
            }
        }
        self.t_prev = Some(t);
        inside
    }

    /// The counts so far.
    pub fn counts(&self) -> ExitCounts {
        self.counts
    }
    /// Agent-seconds group `g`'s travelling agents spent outside its
    /// boundary so far, s.
    pub fn group_outside_s(&self, g: usize) -> Real {
        self.group_outside.get(g).copied().unwrap_or(0.0)
    }
}

/// Why an agent did not arrive: the first of these that holds at the end,
/// in this order (see [`loss_cause`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LossCause {
    /// Behind a wall *and* every ray of a fan wider than a half-plane
    /// around the goal direction is blocked nearby: in a cup, a dead end or
    /// an inside corner.
    ConcavePocket,
    /// The straight line to its goal is blocked by an obstacle nearby.
    BehindWall,
    /// Outside its formation's boundary (methods with a boundary only).
    OutsideBoundary,
    /// Has not moved more than the stall radius for the stall time.
    Stalled,
    /// Still on its way at the end (none of the above).
    Moving,
}

/// An agent that did not arrive, where it ended and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LostAgent {
    /// Agent id.
    pub agent: usize,
    /// Final position, m.
    pub x: Real,
    /// Final position, m.
    pub y: Real,
    /// Distance from its centre to its goal point, m.
    pub distance_to_goal_m: Real,
    /// The cause.
    pub cause: LossCause,
    /// Distance to the first obstacle along the straight line to its goal,
    /// if one is within `loss_block_range_m` and nearer than the goal, m.
    pub blocked_at_m: Option<Real>,
    /// Whether it is outside its formation's boundary (`None`: no boundary).
    pub outside_boundary: Option<bool>,
    /// How long it has stayed within the stall radius of one point, s.
    pub still_for_s: Real,
    /// Final forward speed, m/s.
    pub speed_mps: Real,
}

/// Classifies one lost agent at `p` with goal `goal`; `outside` is
/// [`GroupMethod::outside`](crate::methods::GroupMethod::outside) at `p`,
/// `still_for_s` how long it has stayed within the stall radius. With
/// L = `loss_block_range_m`, u the unit direction to the goal and d the
/// distance to it, the causes are tried in order:
/// 1. *concave pocket*: behind a wall (2.) and every one of the
///    `loss_pocket_rays` rays spread over ±`loss_pocket_fan_deg`/2 around u
///    hits an obstacle within L. A straight wall cannot block a fan wider
///    than 180°, so only a concave obstacle (cup, dead end, inside corner)
///    does;
/// 2. *behind wall*: the ray from p along u hits an obstacle at
///    s < min(d, L) (a centre inside an obstacle or outside the world hits
///    at s = 0 and is never in a pocket);
/// 3. *outside boundary*: `outside == Some(true)`;
/// 4. *stalled*: `still_for_s ≥ loss_stall_s`;
/// 5. *moving*: otherwise.
///
/// Returns the cause and the blocking distance s, if any.
pub fn loss_cause(
    world: &World,
    p: Vec2,
    goal: Vec2,
    outside: Option<bool>,
    still_for_s: Real,
    params: &MetricsParams,
) -> (LossCause, Option<Real>) {
    let to_goal = goal - p;
    let d = to_goal.length();
    let range = params.loss_block_range_m;
    let u = if d > 0.0 { to_goal / d } else { Vec2::X };
    let blocked_at = world.ray_cast(p, u, range).filter(|&s| s < d);
    if let Some(s) = blocked_at {
        let rays = params.loss_pocket_rays.max(3);
        let fan = params.loss_pocket_fan_deg.to_radians();
        // A centre inside an obstacle blocks every ray at 0: no pocket.
        let pocket = s > 0.0
            && (0..rays).all(|k| {
                let a = -0.5 * fan + fan * k as Real / (rays - 1) as Real;
                world.ray_cast(p, rotate(u, a), range).is_some()
            });
        let cause = if pocket {
            LossCause::ConcavePocket
        } else {
            LossCause::BehindWall
        };
        return (cause, blocked_at);
    }
    let cause = if outside == Some(true) {
        LossCause::OutsideBoundary
    } else if still_for_s >= params.loss_stall_s {
        LossCause::Stalled
    } else {
        LossCause::Moving
    };
    (cause, None)
}

/// Running min / sum / max of a quantity.
#[derive(Clone, Copy, Debug)]
struct Stat {
    min: Real,
    max: Real,
    sum: Real,
    n: u64,
}

impl Default for Stat {
    fn default() -> Self {
        Self {
            min: Real::INFINITY,
            max: Real::NEG_INFINITY,
            sum: 0.0,
            n: 0,
        }
    }
}

impl Stat {
    fn add(&mut self, x: Real) {
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        self.sum += x;
        self.n += 1;
    }
    fn mean(&self) -> Option<Real> {
        (self.n > 0).then(|| self.sum / self.n as Real)
    }
    fn min(&self) -> Option<Real> {
        (self.n > 0).then_some(self.min)
    }
    fn max(&self) -> Option<Real> {
        (self.n > 0).then_some(self.max)
    }
}

/// Collects [`RunMetrics`] and a [`TimeSeries`] from a running simulation.
/// Call [`observe`](Self::observe) after the initial state and after every
/// step (as [`Simulation::run`]'s callback does), then
/// [`finish`](Self::finish). Per observation it costs O(N) plus the nearest
/// neighbours (O(N²) up to 64 agents, the simulation's agent index of the
/// step above: O(N) at bounded density) and one bounded distance query
/// per agent ([`min_clearance`]), plus each group's `sample` (MDRRF-LS: a 96-point outline)
/// and `crossing_offsets` (a root scan); besides its growing buffers it
/// allocates only the kept [`SeriesRow`]s.
#[derive(Clone, Debug)]
pub struct MetricsCollector {
    params: MetricsParams,
    arrivals: ArrivalTracker,
    entrapment: EntrapmentTracker,
    neighbours: Neighbours,
    nn: Vec<Real>,
    /// Whether each agent is travelling (moving, not on its goal), by id.
    travel: Vec<bool>,
    /// Scratch of [`min_clearance_with`].
    clear_order: Vec<(Real, u32)>,
    nn_travel: Vec<Real>,
    dist_goal: Vec<Real>,
    anchors: Vec<(Vec2, Real)>,
    exits: ExitTracker,
    lost: Vec<LostAgent>,
    samples: Vec<GroupSample>,
    observations: u64,
    series: TimeSeries,
    last_row: Option<SeriesRow>,
    last_row_kept: bool,
    min_sep: Option<(Real, Real)>,
    min_clear: Option<(Real, Real)>,
    order: Stat,
    spacing: Stat,
    order_all: Stat,
    spacing_all: Stat,
    area: Stat,
    front: Stat,
    rear: Stat,
    crossing_missing: u64,
    group_order: Vec<Stat>,
    group_area: Vec<Stat>,
    tracks: Vec<GroupTrack>,
    meetings: meeting::MeetingTracker,
    run_accel: QuantileSketch,
    run_alpha: QuantileSketch,
}

impl Default for MetricsCollector {
    fn default() -> Self {
        Self::new(MetricsParams::default())
    }
}

impl MetricsCollector {
    /// A collector with the given settings.
    pub fn new(params: MetricsParams) -> Self {
        Self {
            entrapment: EntrapmentTracker::new(
                params.entrapment_window_s,
                params.entrapment_progress_m,
                params.entrapment_sample_s,
            ),
            exits: ExitTracker::new(params.exit_refine),
            meetings: meeting::MeetingTracker::new(params.meeting_distance_m),
            params,
            arrivals: ArrivalTracker::default(),
            neighbours: Neighbours::new(1.0),
            nn: Vec::new(),
            travel: Vec::new(),
            clear_order: Vec::new(),
            nn_travel: Vec::new(),
            dist_goal: Vec::new(),
            anchors: Vec::new(),
            lost: Vec::new(),
            samples: Vec::new(),
            observations: 0,
            series: TimeSeries::default(),
            last_row: None,
            last_row_kept: false,
            min_sep: None,
            min_clear: None,
            order: Stat::default(),
            spacing: Stat::default(),
            order_all: Stat::default(),
            spacing_all: Stat::default(),
            area: Stat::default(),
            front: Stat::default(),
            rear: Stat::default(),
            crossing_missing: 0,
            group_order: Vec::new(),
            group_area: Vec::new(),
            tracks: Vec::new(),
            run_accel: QuantileSketch::default(),
            run_alpha: QuantileSketch::default(),
        }
    }

    /// The settings.
    pub fn params(&self) -> &MetricsParams {
        &self.params
    }

    /// Reads the simulation's current state (call after every step).
    pub fn observe(&mut self, sim: &Simulation) {
        let t = sim.time();
        let poses = sim.poses();
        let speeds = sim.speeds();
        let arrived = sim.arrived();
        let n = poses.len();
        self.arrivals.observe(t, arrived);
        let (goals, _) = sim.goals();
        self.dist_goal.clear();
        self.dist_goal
            .extend(poses.iter().zip(goals).map(|(p, g)| (p.p - *g).length()));
        self.entrapment.observe(t, &self.dist_goal, arrived);
        // Stall anchors: an agent that moves more than ε from its anchor
        // gets a new one there, so since the anchor's time it stayed within ε.
        let eps = self.params.loss_stall_radius_m;
        if self.anchors.len() != n {
            self.anchors.clear();
            self.anchors.extend(poses.iter().map(|p| (p.p, t)));
        }
        for (a, p) in self.anchors.iter_mut().zip(poses) {
            if (p.p - a.0).length() > eps {
                *a = (p.p, t);
            }
        }

        // Nearest neighbours through the step's own agent index.
        let index = sim.agent_index();
        self.neighbours
            .distances_in(index, poses, None, &mut self.nn);
        let sep = self.nn.iter().copied().reduce(Real::min);
        if let Some(s) = sep
            && self.min_sep.is_none_or(|m| s < m.0)
        {
            self.min_sep = Some((s, t));
        }
        let clear = min_clearance_with(
            sim.world(),
            poses,
            sim.bodies().reach,
            &mut self.clear_order,
        )
        .map(|c| c.0);
        if let Some(c) = clear
            && self.min_clear.is_none_or(|m| c < m.0)
        {
            self.min_clear = Some((c, t));
        }

        // Travel phase: moving agents not on their goal circle. With
        // several groups, φ is taken within each group and the run's φ is
        // their mean weighted by travelling agents (one φ over opposing
        // flows would measure nothing).
        let moving = self.params.moving_speed_mps;
        let groups = sim.groups();
        self.group_order.resize_with(groups.len(), Stat::default);
        self.group_area.resize_with(groups.len(), Stat::default);
        let order = if groups.len() <= 1 {
            travel_order_parameter(poses, speeds, arrived, moving)
        } else {
            let (mut sum, mut m) = (0.0, 0usize);
            for (g, st) in groups.iter().zip(self.group_order.iter_mut()) {
                let r = g.agents.clone();
                let travelling = r
                    .clone()
                    .filter(|&i| speeds[i] > moving && !arrived[i])
                    .count();
                if let Some(o) = travel_order_parameter(
                    &poses[r.clone()],
                    &speeds[r.clone()],
                    &arrived[r],
                    moving,
                ) {
                    st.add(o);
                    sum += o * travelling as Real;
                    m += travelling;
                }
            }
            (m > 0).then(|| sum / m as Real)
        };
        if let Some(o) = order {
            self.order.add(o);
            if groups.len() == 1 {
                self.group_order[0].add(o);
            }
        }
        self.travel.clear();
        self.travel
            .extend((0..n).map(|i| speeds[i] > moving && !arrived[i]));
        let travelling = self.travel.iter().filter(|&&b| b).count();
        self.neighbours
            .distances_in(index, poses, Some(&self.travel), &mut self.nn_travel);
        let spacing_cv = coefficient_of_variation(&self.nn_travel);
        if let Some(c) = spacing_cv {
            self.spacing.add(c);
        }
        // Whole-run figures, for comparison.
        let order_all = order_parameter(poses, speeds, moving);
        if let Some(o) = order_all {
            self.order_all.add(o);
        }
        let spacing_cv_all = coefficient_of_variation(&self.nn);
        if let Some(c) = spacing_cv_all {
            self.spacing_all.add(c);
        }

        self.observe_formations(sim);
        self.meetings.observe(sim, moving);
        self.samples.resize_with(groups.len(), GroupSample::default);
        let inside = self.exits.observe(t, groups, poses, arrived);
        let mut area_ratio = Vec::with_capacity(groups.len());
        for ((g, s), st) in groups
            .iter()
            .zip(self.samples.iter_mut())
            .zip(self.group_area.iter_mut())
        {
            g.method.sample(s);
            self.area.add(s.area_ratio);
            st.add(s.area_ratio);
            area_ratio.push(s.area_ratio);
            if let Some((f, r)) = g.method.crossing_offsets() {
                if f.is_finite() {
                    self.front.add(f);
                }
                if r.is_finite() {
                    self.rear.add(r);
                }
                if !f.is_finite() || !r.is_finite() {
                    self.crossing_missing += 1;
                }
            }
        }

        let mean_speed = if n == 0 {
            0.0
        } else {
            speeds.iter().sum::<Real>() / n as Real
        };
        let row = SeriesRow {
            t_s: t,
            arrived: arrived.iter().filter(|&&a| a).count(),
            inside_boundary: inside,
            order,
            spacing_cv,
            mean_speed_mps: mean_speed,
            min_separation_m: sep,
            min_clearance_m: clear,
            travelling,
            order_all,
            spacing_cv_all,
            area_ratio,
        };
        self.last_row_kept = self.observations % self.params.series_every.max(1) == 0;
        if self.last_row_kept {
            self.series.rows.push(row.clone());
        }
        self.last_row = Some(row);
        self.observations += 1;
    }

    /// Formation and motion measures of every group at this observation
    /// (the tracks are set up at the first one: nominal pattern = the
    /// group's goal layout, reference lengths from its route or the agents'
    /// start–goal distances).
    fn observe_formations(&mut self, sim: &Simulation) {
        let (goals, _) = sim.goals();
        let poses = sim.poses();
        let groups = sim.groups();
        if self.tracks.len() != groups.len() {
            self.tracks = groups
                .iter()
                .map(|g| {
                    let r = g.agents.clone();
                    let pattern = &goals[r.clone()];
                    let rc = self.params.comm_radius_m.unwrap_or_else(|| {
                        default_comm_radius(pattern, self.params.comm_radius_factor)
                    });
                    let route = g.guide.as_ref().map(|guide| guide.stats().route_length);
                    let lengths = r
                        .map(|i| route.unwrap_or_else(|| (goals[i] - poses[i].p).length()))
                        .collect();
                    GroupTrack::new(pattern, rc.max(1e-6), lengths)
                })
                .collect();
        }
        for (g, tr) in groups.iter().zip(self.tracks.iter_mut()) {
            let r = g.agents.clone();
            let view = GroupView {
                t: sim.time(),
                poses: &poses[r.clone()],
                speeds: &sim.speeds()[r.clone()],
                omegas: &sim.turn_rates()[r.clone()],
                on_goal: &sim.arrived()[r.clone()],
                goals: &goals[r],
                moving_speed: self.params.moving_speed_mps,
                index: Some((sim.agent_index(), g.agents.start)),
            };
            tr.observe(&view, &mut self.run_accel, &mut self.run_alpha);
        }
    }

    /// Run-level formation and motion figures from the groups' tracks:
    /// agent-weighted means of the groups' means, maxima of their maxima,
    /// pooled counts and quantiles.
    fn formation_totals(&self) -> FormationTotals {
        let weighted = |f: &dyn Fn(&GroupTrack) -> Option<Real>| {
            let (mut s, mut w) = (0.0, 0.0);
            for t in &self.tracks {
                if let Some(x) = f(t) {
                    let n = t.path.len() as Real;
                    s += x * n;
                    w += n;
                }
            }
            (w > 0.0).then(|| s / w)
        };
        let max = |f: &dyn Fn(&GroupTrack) -> Option<Real>| {
            self.tracks.iter().filter_map(f).reduce(Real::max)
        };
        let (stopped, eligible) = self
            .tracks
            .iter()
            .fold((0, 0), |(s, e), t| (s + t.stopped, e + t.moving_eligible));
        let (mut path, mut paths) = (0.0, 0usize);
        for t in &self.tracks {
            for (p, l) in t.path.iter().zip(&t.reference_length) {
                if *l > 0.0 {
                    path += p / l;
                    paths += 1;
                }
            }
        }
        FormationTotals {
            shape_mean: weighted(&|t| t.shape.mean()),
            shape_max: max(&|t| t.shape.max()),
            gyration_mean: weighted(&|t| t.gyration.mean()),
            gyration_ratio: weighted(&|t| {
                t.gyration
                    .mean()
                    .filter(|_| t.gyration_nominal > 0.0)
                    .map(|g| g / t.gyration_nominal)
            }),
            components_mean: weighted(&|t| t.comps.mean()),
            components_max: max(&|t| t.comps.max()),
            split_fraction: weighted(&|t| (t.window_s > 0.0).then(|| t.split_s / t.window_s)),
            stopped_fraction: (eligible > 0).then(|| stopped as Real / eligible as Real),
            path_ratio: (paths > 0).then(|| path / paths as Real),
        }
    }

    /// Per-agent arrival times so far, s, by agent id (`None`: not on its
    /// goal circle at the last observation); see
    /// [`ArrivalTracker::arrival_times`].
    pub fn arrival_times(&self) -> &[Option<Real>] {
        self.arrivals.arrival_times()
    }

    /// The agents that did not arrive, by id, as classified at
    /// [`finish`](Self::finish) (empty before it).
    pub fn lost_agents(&self) -> &[LostAgent] {
        &self.lost
    }

    /// Every agent not on its goal circle now, with its [`loss_cause`].
    fn classify_lost(&self, sim: &Simulation) -> Vec<LostAgent> {
        let poses = sim.poses();
        let (goals, _) = sim.goals();
        let t = sim.time();
        let mut out = Vec::new();
        for i in (0..poses.len()).filter(|&i| !sim.arrived()[i]) {
            let p = poses[i].p;
            let outside = sim
                .groups()
                .iter()
                .find(|g| g.agents.contains(&i))
                .and_then(|g| g.method.outside(p));
            let still = self.anchors.get(i).map_or(0.0, |a| t - a.1);
            let (cause, blocked_at_m) =
                loss_cause(sim.world(), p, goals[i], outside, still, &self.params);
            out.push(LostAgent {
                agent: i,
                x: p.x,
                y: p.y,
                distance_to_goal_m: (p - goals[i]).length(),
                cause,
                blocked_at_m,
                outside_boundary: outside,
                still_for_s: still,
                speed_mps: sim.speeds()[i],
            });
        }
        out
    }

    /// The time series so far (the rows not yet taken by
    /// [`drain_series`](Self::drain_series)).
    pub fn series(&self) -> &TimeSeries {
        &self.series
    }

    /// Takes the rows kept since the last call, in time order, so a caller
    /// that streams them (`timeseries.csv`) keeps memory flat over a run.
    /// Call it after [`finish`](Self::finish) too, for the last row.
    pub fn drain_series(&mut self) -> std::vec::Drain<'_, SeriesRow> {
        self.series.rows.drain(..)
    }

    /// The run's metrics: per-observation measures from what was observed,
    /// collisions and boundary counts from the simulation's counters, and
    /// step timings from its [`Simulation::step_times`]. Also appends the last
    /// observation to the series if `series_every` skipped it.
    pub fn finish(&mut self, sim: &Simulation) -> RunMetrics {
        if !self.last_row_kept
            && let Some(r) = self.last_row.take()
        {
            self.series.rows.push(r);
            self.last_row_kept = true;
        }
        let n = sim.poses().len();
        let frac = |k: usize| if n == 0 { 0.0 } else { k as Real / n as Real };
        let c = sim.counters();
        let st = sim.step_times();
        let (step_mean_ms, step_p95_ms, step_max_ms) = (st.mean_ms(), st.p95_ms(), st.max_ms());
        let (arrival_time_median_s, arrival_time_p90_s) =
            arrival_time_stats(self.arrivals.arrival_times());
        self.lost = self.classify_lost(sim);
        let count = |c: LossCause| self.lost.iter().filter(|l| l.cause == c).count();
        let exits = self.exits.counts();
        let spline = self
            .samples
            .iter()
            .any(|s| s.boundary_kind == BoundaryKind::Spline);
        let ft = self.formation_totals();
        RunMetrics {
            agents: n,
            sim_time_s: sim.time(),
            steps: sim.steps(),
            observations: self.observations,
            arrived_at_end: self.arrivals.on_goal(),
            arrival_fraction: frac(self.arrivals.on_goal()),
            ever_arrived_fraction: frac(self.arrivals.ever()),
            time_to_goal_s: self.arrivals.time_to_goal(),
            first_arrival_s: self.arrivals.first_arrival(),
            arrival_time_median_s,
            arrival_time_p90_s,
            agent_agent_collisions: c.agent_agent_collisions,
            agent_obstacle_collisions: c.agent_obstacle_collisions,
            agent_agent_overlap_steps: c.agent_agent_overlap_steps,
            agent_obstacle_overlap_steps: c.agent_obstacle_overlap_steps,
            min_separation_m: self.min_sep.map(|m| m.0),
            min_separation_t_s: self.min_sep.map(|m| m.1),
            min_clearance_m: self.min_clear.map(|m| m.0),
            min_clearance_t_s: self.min_clear.map(|m| m.1),
            entrapment_window_s: self.params.entrapment_window_s,
            entrapment_progress_m: self.params.entrapment_progress_m,
            entrapped_at_end: self.entrapment.count_now(),
            entrapped_ever: self.entrapment.count_ever(),
            entrapment_onsets: self.entrapment.onsets(),
            first_entrapment_s: self.entrapment.first(),
            lost: self.lost.len(),
            lost_concave_pocket: count(LossCause::ConcavePocket),
            lost_behind_wall: count(LossCause::BehindWall),
            lost_outside_boundary: count(LossCause::OutsideBoundary),
            lost_stalled: count(LossCause::Stalled),
            lost_moving: count(LossCause::Moving),
            has_boundary: sim.groups().iter().any(|g| g.method.has_boundary()),
            agent_steps_outside_boundary: c.agent_steps_outside_boundary,
            max_outside_at_once: c.max_outside_at_once,
            boundary_exits: exits.exits,
            exits_boundary_moved: exits.boundary_moved,
            exits_walked_out: exits.walked_out,
            exits_between_samples: spline.then_some(exits.between_samples),
            exits_force_gap: spline.then_some(exits.force_gap),
            outside_travelling_agent_s: exits.outside_agent_s,
            order_mean: self.order.mean(),
            spacing_cv_mean: self.spacing.mean(),
            order_all_mean: self.order_all.mean(),
            spacing_cv_all_mean: self.spacing_all.mean(),
            area_ratio_min: self.area.min(),
            area_ratio_mean: self.area.mean(),
            area_ratio_max: self.area.max(),
            crossing_front_max_m: self.front.max(),
            crossing_front_mean_m: self.front.mean(),
            crossing_rear_max_m: self.rear.max(),
            crossing_rear_mean_m: self.rear.mean(),
            crossing_missing: self.crossing_missing,
            shape_error_mean_m: ft.shape_mean,
            shape_error_max_m: ft.shape_max,
            gyration_mean_m: ft.gyration_mean,
            gyration_ratio_mean: ft.gyration_ratio,
            components_mean: ft.components_mean,
            components_max: ft.components_max,
            split_fraction: ft.split_fraction,
            stopped_fraction: ft.stopped_fraction,
            accel_p99_mps2: self.run_accel.quantile(0.99),
            accel_max_mps2: self.run_accel.quantile(1.0),
            angular_accel_p99_radps2: self.run_alpha.quantile(0.99),
            path_ratio_mean: ft.path_ratio,
            step_mean_ms,
            step_p95_ms,
            step_max_ms,
            waiting_fraction: {
                let m = self.meetings.groups();
                let (w, e) = m
                    .iter()
                    .fold((0, 0), |(w, e), g| (w + g.waiting, e + g.eligible));
                (e > 0).then(|| w as Real / e as Real)
            },
            interpenetration_agent_s: self
                .meetings
                .groups()
                .iter()
                .map(|g| g.intruder_agent_s)
                .sum(),
            groups: self.group_metrics(sim),
        }
    }

    /// Per-group figures at the end of a run.
    fn group_metrics(&self, sim: &Simulation) -> Vec<GroupMetrics> {
        let group_of = sim.group_of();
        let times = self.arrivals.arrival_times();
        let mut aa = vec![0u64; sim.groups().len()];
        let mut other = vec![0u64; sim.groups().len()];
        let mut ao = vec![0u64; sim.groups().len()];
        for e in sim.events() {
            match *e {
                crate::sim::Event::AgentAgentOverlap { a, b, .. } => {
                    let (ga, gb) = (group_of[a] as usize, group_of[b] as usize);
                    aa[ga] += 1;
                    if ga != gb {
                        aa[gb] += 1;
                        other[ga] += 1;
                        other[gb] += 1;
                    }
                }
                crate::sim::Event::AgentObstacleOverlap { agent, .. } => {
                    ao[group_of[agent] as usize] += 1;
                }
                crate::sim::Event::Arrived { .. } => {}
            }
        }
        sim.groups()
            .iter()
            .enumerate()
            .map(|(gi, g)| {
                let r = g.agents.clone();
                let n = r.len();
                let arrived = sim.arrived()[r.clone()].iter().filter(|&&a| a).count();
                let ts = &times[r];
                let tr = self.tracks.get(gi);
                let meet = self.meetings.groups().get(gi);
                let time_to_goal_s = if n > 0 && ts.iter().all(|t| t.is_some()) {
                    ts.iter().flatten().copied().reduce(Real::max)
                } else {
                    None
                };
                GroupMetrics {
                    group: gi,
                    method: g.method.name().to_string(),
                    agents: n,
                    arrived_at_end: arrived,
                    arrival_fraction: if n == 0 {
                        0.0
                    } else {
                        arrived as Real / n as Real
                    },
                    time_to_goal_s,
                    arrival_time_median_s: arrival_time_stats(ts).0,
                    agent_agent_collisions: aa[gi],
                    collisions_with_other_groups: other[gi],
                    agent_obstacle_collisions: ao[gi],
                    order_mean: self.group_order.get(gi).and_then(Stat::mean),
                    area_ratio_mean: self.group_area.get(gi).and_then(Stat::mean),
                    area_ratio_min: self.group_area.get(gi).and_then(Stat::min),
                    outside_travelling_agent_s: g
                        .method
                        .has_boundary()
                        .then(|| self.exits.group_outside_s(gi)),
                    shape_error_mean_m: tr.and_then(|t| t.shape.mean()),
                    shape_error_max_m: tr.and_then(|t| t.shape.max()),
                    gyration_mean_m: tr.and_then(|t| t.gyration.mean()),
                    gyration_max_m: tr.and_then(|t| t.gyration.max()),
                    gyration_nominal_m: tr.map_or(0.0, |t| t.gyration_nominal),
                    comm_radius_m: tr.map_or(0.0, |t| t.comm_radius),
                    components_mean: tr.and_then(|t| t.comps.mean()),
                    components_max: tr.and_then(|t| t.comps.max()),
                    split_time_s: tr.map_or(0.0, |t| t.split_s),
                    split_fraction: tr
                        .filter(|t| t.window_s > 0.0)
                        .map(|t| t.split_s / t.window_s),
                    travel_window_s: tr.map_or(0.0, |t| t.window_s),
                    stopped_fraction: tr
                        .filter(|t| t.moving_eligible > 0)
                        .map(|t| t.stopped as Real / t.moving_eligible as Real),
                    accel_p99_mps2: tr.and_then(|t| t.accel.quantile(0.99)),
                    angular_accel_p99_radps2: tr.and_then(|t| t.alpha.quantile(0.99)),
                    path_ratio_mean: tr.and_then(GroupTrack::path_ratio_mean),
                    waiting_fraction: meet.and_then(|m| m.waiting_fraction()),
                    waiting_s: meet.map_or(0.0, |m| {
                        if n == 0 {
                            0.0
                        } else {
                            m.waiting_agent_s / n as Real
                        }
                    }),
                    near_other_group_s: meet.map_or(0.0, |m| m.near_s),
                    intruders_agent_s: meet.map_or(0.0, |m| m.intruder_agent_s),
                    interpenetrated_s: meet.map_or(0.0, |m| m.intruded_s),
                    intruders_max: meet.map_or(0, |m| m.intruders_max),
                }
            })
            .collect()
    }
}

/// Run-level formation and motion figures (see [`RunMetrics`]).
struct FormationTotals {
    shape_mean: Option<Real>,
    shape_max: Option<Real>,
    gyration_mean: Option<Real>,
    gyration_ratio: Option<Real>,
    components_mean: Option<Real>,
    components_max: Option<Real>,
    split_fraction: Option<Real>,
    stopped_fraction: Option<Real>,
    path_ratio: Option<Real>,
}

/// Median of ascending-sorted `xs`: the middle value, or the mean of the two
/// middle values for an even count. `None` when empty.
pub fn median_sorted(xs: &[Real]) -> Option<Real> {
    let n = xs.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(xs[n / 2]),
        _ => Some(0.5 * (xs[n / 2 - 1] + xs[n / 2])),
    }
}

/// Nearest-rank percentile of ascending-sorted `xs`: the ⌈q·n⌉-th smallest
/// (the smallest for q·n ≤ 1), q ∈ [0, 1]. `None` when empty.
pub fn percentile_sorted(xs: &[Real], q: Real) -> Option<Real> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    // Round away float noise in q·n before the ceiling (0.9 · 10 = 9.000…01).
    let qn = (q * n as Real * 1e9).round() / 1e9;
    let rank = (qn.ceil() as usize).clamp(1, n);
    Some(xs[rank - 1])
}

/// Median and 90th percentile (nearest rank) of per-agent arrival times,
/// over the agents that arrived (`Some`), s.
pub fn arrival_time_stats(times: &[Option<Real>]) -> (Option<Real>, Option<Real>) {
    let mut t: Vec<Real> = times.iter().flatten().copied().collect();
    t.sort_unstable_by(Real::total_cmp);
    (median_sorted(&t), percentile_sorted(&t, 0.9))
}

/// Mean, 95th percentile (nearest rank: the ⌈0.95·n⌉-th smallest) and
/// maximum of per-step wall-clock times given in seconds, in ms.
pub fn step_times_ms(seconds: &[f64]) -> (Option<Real>, Option<Real>, Option<Real>) {
    if seconds.is_empty() {
        return (None, None, None);
    }
    let mut s: Vec<f64> = seconds.to_vec();
    s.sort_unstable_by(f64::total_cmp);
    let n = s.len();
    let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
    let mean = s.iter().sum::<f64>() / n as f64;
    (
        Some(1e3 * mean),
        Some(1e3 * s[rank - 1]),
        Some(1e3 * s[n - 1]),
    )
}
