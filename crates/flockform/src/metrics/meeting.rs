//! Measures of formations meeting (issue 30; docs/METRICS.md "Meetings"):
//! per group, the time lost waiting while another group is near, and
//! interpenetration — agents of other groups inside the group's
//! footprint. Both come from poses alone, so they are fair to any method.
//!
//! * Another group is **near** group A at an observation when an agent of
//!   another group is within `meeting_distance_m` (D, default 1.5 m) of an
//!   agent of A, centre to centre.
//! * A's agent is **waiting** when it is off its goal circle, its forward
//!   speed is at most `moving_speed_mps`, and another group is near A.
//! * A's **footprint** is the convex hull of its agents' positions (groups
//!   of at least 3 agents); an agent of another group strictly inside it is
//!   an **intruder**.
//!
//! Cost per observation: a bounding-box query of the step's agent index per
//! group, then distances to the group's own agents (stopping at the first
//! near one) and a point-in-hull test per candidate: O(N) at bounded
//! density. Nothing is measured with a single group.

use crate::geometry::convex_hull;
use crate::math::{Aabb, Real, Vec2};
use crate::sim::Simulation;

/// Running meeting measures of every group ([`super::MetricsCollector`]
/// feeds it every observation).
#[derive(Clone, Debug, Default)]
pub struct MeetingTracker {
    distance: Real,
    t_prev: Option<Real>,
    groups: Vec<GroupMeeting>,
    near: Vec<u32>,
    pts: Vec<Vec2>,
    hull: Vec<Vec2>,
}

/// What the tracker counted for one group.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GroupMeeting {
    /// Agent-observations off the goal circle.
    pub eligible: u64,
    /// Of those, agent-observations waiting (stopped while another group is near).
    pub waiting: u64,
    /// Agent-seconds waiting, s.
    pub waiting_agent_s: Real,
    /// Time another group was near, s.
    pub near_s: Real,
    /// Agent-seconds of other groups' agents inside this group's footprint, s.
    pub intruder_agent_s: Real,
    /// Time with at least one intruder, s.
    pub intruded_s: Real,
    /// Most intruders at one observation.
    pub intruders_max: usize,
}

impl GroupMeeting {
    /// Fraction of the group's agent-observations off its goal spent waiting.
    pub fn waiting_fraction(&self) -> Option<Real> {
        (self.eligible > 0).then(|| self.waiting as Real / self.eligible as Real)
    }
}

impl MeetingTracker {
    /// A tracker with near-distance `distance` m.
    pub fn new(distance: Real) -> Self {
        Self {
            distance,
            ..Self::default()
        }
    }

    /// The groups' counts so far, by group id (empty with fewer than two groups).
    pub fn groups(&self) -> &[GroupMeeting] {
        &self.groups
    }

    /// Records one observation of `sim`; `moving` is the speed above which
    /// an agent moves, m/s. The first observation only sets the clock.
    pub fn observe(&mut self, sim: &Simulation, moving: Real) {
        let groups = sim.groups();
        if groups.len() < 2 {
            return;
        }
        let t = sim.time();
        let dt = self.t_prev.map_or(0.0, |t0| t - t0);
        self.t_prev = Some(t);
        self.groups.resize(groups.len(), GroupMeeting::default());
        let (poses, speeds, arrived) = (sim.poses(), sim.speeds(), sim.arrived());
        let index = sim.agent_index();
        let d = self.distance;
        for (g, m) in groups.iter().zip(self.groups.iter_mut()) {
            let own = g.agents.clone();
            if own.is_empty() {
                continue;
            }
            self.pts.clear();
            self.pts.extend(poses[own.clone()].iter().map(|p| p.p));
            let bb = self.pts.iter().fold(Aabb::EMPTY, |b, &p| b.include(p));
            // Near: an agent of another group within D of one of ours.
            index.near(bb.inflate(d), &mut self.near);
            let near = self.near.iter().any(|&j| {
                let j = j as usize;
                !own.contains(&j) && self.pts.iter().any(|&p| (poses[j].p - p).length() <= d)
            });
            let off_goal = own.clone().filter(|&i| !arrived[i]);
            let stopped = off_goal.clone().filter(|&i| speeds[i] <= moving).count() as u64;
            m.eligible += off_goal.count() as u64;
            if near {
                m.waiting += stopped;
                m.waiting_agent_s += stopped as Real * dt;
                m.near_s += dt;
            }
            // Intruders: other groups' agents strictly inside our hull.
            if self.pts.len() < 3 {
                continue;
            }
            convex_hull(&self.pts, &mut self.hull);
            if self.hull.len() < 3 {
                continue;
            }
            index.near(bb, &mut self.near);
            let hull = &self.hull;
            let intruders = self
                .near
                .iter()
                .filter(|&&j| {
                    let j = j as usize;
                    !own.contains(&j) && strictly_inside(hull, poses[j].p)
                })
                .count();
            m.intruder_agent_s += intruders as Real * dt;
            if intruders > 0 {
                m.intruded_s += dt;
            }
            m.intruders_max = m.intruders_max.max(intruders);
        }
    }
}

/// Whether `p` lies strictly inside the counter-clockwise convex polygon `hull`.
fn strictly_inside(hull: &[Vec2], p: Vec2) -> bool {
    (0..hull.len()).all(|k| {
        let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
        (b - a).perp_dot(p - a) > 0.0
    })
}
