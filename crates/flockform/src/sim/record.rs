//! What a run leaves behind for metrics, pictures and replays: sampled
//! frames of every agent and every group. The step loop only copies state
//! into a [`Frame`]; the CLI streams frames to a file as they are produced
//! ([`crate::output::recording`]) and the pictures read them back in passes,
//! so nothing here needs to hold a whole run. A [`Recording`] holds the
//! run's constant data and, where a caller wants it in memory, frames.

use crate::guidance::RouteSample;
use crate::math::{Real, Vec2};
use serde::{Deserialize, Serialize};
use std::ops::Range;

pub use crate::methods::{BoundaryKind, GroupSample};
pub use crate::world::map::MapStamp;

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

/// One group's constant data: its name, which agents it leads and their robots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct GroupInfo {
    /// The group's name (empty when unnamed, as in recordings written
    /// before names were recorded; the pictures then say `group K`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// Agent ids of the group (contiguous, `start..end`).
    pub agents: Range<usize>,
    /// Body semi-axes of the group's robots (along, across heading), m.
    pub body: (Real, Real),
    /// Sensing-zone semi-axes of the group's robots, m.
    pub sensing: (Real, Real),
}

impl GroupInfo {
    /// The constant data of `groups`, each with its own robot.
    pub fn of(groups: &[super::Group]) -> Vec<GroupInfo> {
        groups
            .iter()
            .map(|g| GroupInfo {
                name: g.name.clone(),
                agents: g.agents.clone(),
                body: (g.robot.body_a, g.robot.body_b),
                sensing: (g.robot.sense_a, g.robot.sense_b),
            })
            .collect()
    }
}

impl Frame {
    /// The state at time `t` between this frame and `next` (a later frame
    /// of the same run), for pictures drawn at their own frame rate:
    /// positions, speeds and headings (the short way round) linearly;
    /// point lists of equal length point by point, otherwise the nearer
    /// frame's points carried along with the interpolated group centre;
    /// flags and kinds from the nearer frame. `t` outside the two frames'
    /// times is clamped to them.
    pub fn interpolate(&self, next: &Frame, t: Real) -> Frame {
        let span = next.t - self.t;
        let u = if span > 0.0 {
            ((t - self.t) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let near = if u < 0.5 { self } else { next };
        let mix = |a: Real, b: Real| a + (b - a) * u;
        let turn = |a: Real, b: Real| a + crate::math::wrap_angle(b - a) * u;
        let agents = self
            .agents
            .iter()
            .zip(&next.agents)
            .zip(&near.agents)
            .map(|((a, b), n)| AgentSample {
                x: mix(a.x, b.x),
                y: mix(a.y, b.y),
                theta: crate::math::wrap_angle(turn(a.theta, b.theta)),
                v: mix(a.v, b.v),
                omega: mix(a.omega, b.omega),
                arrived: n.arrived,
                outside: n.outside,
            })
            .collect();
        let groups = self
            .groups
            .iter()
            .zip(&next.groups)
            .map(|(a, b)| {
                let center = a.center + (b.center - a.center) * u;
                let n = if u < 0.5 { a } else { b };
                let shift = center - n.center;
                let pts = |p: &[Vec2], q: &[Vec2], nearer: &[Vec2]| -> Vec<Vec2> {
                    if p.len() == q.len() {
                        p.iter().zip(q).map(|(x, y)| *x + (*y - *x) * u).collect()
                    } else {
                        nearer.iter().map(|x| *x + shift).collect()
                    }
                };
                GroupSample {
                    center,
                    heading: crate::math::wrap_angle(turn(a.heading, b.heading)),
                    nodes: pts(&a.nodes, &b.nodes, &n.nodes),
                    sensor_ends: pts(&a.sensor_ends, &b.sensor_ends, &n.sensor_ends),
                    sensor_blocked: n.sensor_blocked.clone(),
                    boundary_kind: n.boundary_kind,
                    boundary: pts(&a.boundary, &b.boundary, &n.boundary),
                    refs: pts(&a.refs, &b.refs, &n.refs),
                    area_ratio: mix(a.area_ratio, b.area_ratio),
                }
            })
            .collect();
        Frame {
            t: if span > 0.0 {
                t.clamp(self.t, next.t)
            } else {
                self.t
            },
            step: near.step,
            agents,
            groups,
        }
    }
}

/// The frames of a run, sampled every `every` steps (and always the last).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Recording {
    /// Step length, s.
    pub dt: Real,
    /// Sampling interval in steps.
    pub every: u64,
    /// Body semi-axes (along, across heading), m: the first group's (see
    /// [`groups`](Self::groups) for each group's).
    pub body: (Real, Real),
    /// Sensing-zone semi-axes (along, across heading), m: the first group's.
    pub sensing: (Real, Real),
    /// Goal circles (centre, radius), one per agent by id, m.
    pub goals: Vec<(Vec2, Real)>,
    /// Every group's agent ids and robot size, by group id (empty in
    /// recordings written before groups were recorded: then one group of
    /// every agent with [`body`](Self::body); see [`group_infos`](Self::group_infos)).
    #[serde(default)]
    pub groups: Vec<GroupInfo>,
    /// Sampled frames in time order.
    pub frames: Vec<Frame>,
    /// Every route a group's guidance planned, with the time it was
    /// planned (empty without route guidance; absent in older recordings).
    #[serde(default)]
    pub routes: Vec<RouteSample>,
    /// The ROS map the run's world was built from (its YAML file and the
    /// hash of its files), so that drawing over a map changed since the
    /// run is told; `None` without a map, and in older recordings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<MapStamp>,
}

impl Recording {
    /// The run's constant data without frames (what a recording file's
    /// header holds; routes are kept).
    pub fn header(&self) -> Recording {
        Recording {
            dt: self.dt,
            every: self.every,
            body: self.body,
            sensing: self.sensing,
            goals: self.goals.clone(),
            groups: self.groups.clone(),
            frames: Vec::new(),
            routes: self.routes.clone(),
            map: self.map.clone(),
        }
    }

    /// Number of agents (one goal each).
    pub fn agents(&self) -> usize {
        self.goals.len()
    }

    /// Every group's agents and robot size: [`groups`](Self::groups), or
    /// for an older recording without them one group of every agent.
    pub fn group_infos(&self) -> Vec<GroupInfo> {
        if self.groups.is_empty() {
            vec![GroupInfo {
                name: String::new(),
                agents: 0..self.agents(),
                body: self.body,
                sensing: self.sensing,
            }]
        } else {
            self.groups.clone()
        }
    }

    /// The recorded group names by group id (an empty string for a group
    /// without one; empty for an older recording without groups).
    pub fn names(&self) -> Vec<String> {
        self.groups.iter().map(|g| g.name.clone()).collect()
    }

    /// Body semi-axes of agent `id`'s robot, m (its group's; [`body`](Self::body)
    /// for an agent no group lists).
    pub fn body_of(&self, id: usize) -> (Real, Real) {
        self.groups
            .iter()
            .find(|g| g.agents.contains(&id))
            .map_or(self.body, |g| g.body)
    }

    /// The route group `group` followed at time `t` (s): the last one
    /// planned at or before `t`.
    pub fn route_at(&self, group: usize, t: Real) -> Option<&RouteSample> {
        self.routes
            .iter()
            .rev()
            .find(|r| r.group == group && r.t <= t + 1e-9)
    }
}
