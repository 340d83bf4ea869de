//! What a run leaves behind for metrics, pictures and replays: sampled
//! frames of every agent and every group. The step loop only copies state
//! into a [`Recording`]; drawing and analysis read it afterwards.

use crate::guidance::RouteSample;
use crate::math::{Real, Vec2};
use serde::{Deserialize, Serialize};

/// Kind of formation boundary a group draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryKind {
    /// No boundary (boids, Olfati-Saber).
    #[default]
    None,
    /// The fixed nominal ellipse (FRF).
    Ellipse,
    /// Cardinal cubic spline polyline (MDRRF-CC), drawn dotted.
    Spline,
    /// Two least-squares quartics (MDRRF-LS), drawn solid.
    LsFit,
}

/// One agent at one sampled instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentSample {
    /// Position x, m.
    pub x: Real,
    /// Position y, m.
    pub y: Real,
    /// Heading, rad.
    pub theta: Real,
    /// Forward speed, m/s.
    pub v: Real,
    /// Turn rate, rad/s.
    pub omega: Real,
    /// Whether the agent has settled on its goal.
    pub arrived: bool,
    /// Whether the agent is outside its formation's boundary (false without one).
    pub outside: bool,
}

/// One group (formation) at one sampled instant, world coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct GroupSample {
    /// Formation centre p_cm, m.
    pub center: Vec2,
    /// Formation heading ψ, rad.
    pub heading: Real,
    /// Control nodes p_c1..p_c8 (empty for methods without them).
    pub nodes: Vec<Vec2>,
    /// End of each sensor ray (the hit point, or the ray's reach when free).
    pub sensor_ends: Vec<Vec2>,
    /// Whether each sensor is obstructed.
    pub sensor_blocked: Vec<bool>,
    /// Kind of boundary in `boundary`.
    pub boundary_kind: BoundaryKind,
    /// Closed boundary polyline (first point not repeated), m.
    pub boundary: Vec<Vec2>,
    /// Reference point of each of the group's agents, m.
    pub refs: Vec<Vec2>,
    /// Control-polygon area over nominal (1 when not applicable).
    pub area_ratio: Real,
}

/// One sampled instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Simulated time, s.
    pub t: Real,
    /// Step index.
    pub step: u64,
    /// Every agent, by id.
    pub agents: Vec<AgentSample>,
    /// Every group, by id.
    pub groups: Vec<GroupSample>,
}

/// The frames of a run, sampled every `every` steps (and always the last).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Recording {
    /// Step length, s.
    pub dt: Real,
    /// Sampling interval in steps.
    pub every: u64,
    /// Body semi-axes (along, across heading), m.
    pub body: (Real, Real),
    /// Sensing-zone semi-axes (along, across heading), m.
    pub sensing: (Real, Real),
    /// Goal circles (centre, radius), one per agent by id, m.
    pub goals: Vec<(Vec2, Real)>,
    /// Sampled frames in time order.
    pub frames: Vec<Frame>,
    /// Every route a group's guidance planned, with the time it was
    /// planned (empty without route guidance; absent in older recordings).
    #[serde(default)]
    pub routes: Vec<RouteSample>,
}

impl Recording {
    /// The route group `group` followed at time `t` (s): the last one
    /// planned at or before `t`.
    pub fn route_at(&self, group: usize, t: Real) -> Option<&RouteSample> {
        self.routes
            .iter()
            .rev()
            .find(|r| r.group == group && r.t <= t + 1e-9)
    }
}
