//! Range sensing: each agent's N_r rays against the world, the other agents'
//! bodies (agents do not communicate; neighbours are just obstacles) and, in
//! LS mode, the formation boundary as a virtual obstacle.

use crate::geometry::{Ellipse, ray_ellipse};
use crate::math::{Aabb, Pose, Real, unit};
use crate::planner::Shaping;
use crate::robot::RobotParams;
use crate::world::{Candidates, Grid, World};

/// A uniform grid over agent positions, rebuilt every step by counting sort
/// (flat arrays, ids ascending within a cell: deterministic).
#[derive(Clone, Debug)]
pub struct AgentIndex {
    cell: Real,
    grid: Option<Grid>,
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<usize>,
}

impl AgentIndex {
    /// An empty index with cells of `cell` m (the sensing reach).
    pub fn new(cell: Real) -> Self {
        Self {
            cell: cell.max(1e-3),
            grid: None,
            start: Vec::new(),
            items: Vec::new(),
            cell_of: Vec::new(),
        }
    }
    /// Rebuilds the index over `poses`.
    pub fn rebuild(&mut self, poses: &[Pose]) {
        let area = poses.iter().fold(Aabb::EMPTY, |b, p| b.include(p.p));
        let area = if poses.is_empty() {
            Aabb::around(Default::default(), 1.0)
        } else {
            area.inflate(self.cell)
        };
        let grid = Grid::new(area, self.cell);
        self.start.clear();
        self.start.resize(grid.len() + 1, 0);
        self.cell_of.clear();
        for p in poses {
            let c = grid.cell_of(p.p.x, p.p.y);
            self.cell_of.push(c);
            self.start[c + 1] += 1;
        }
        for i in 1..self.start.len() {
            self.start[i] += self.start[i - 1];
        }
        self.items.clear();
        self.items.resize(poses.len(), 0);
        // Fill using the prefix sums as cursors, then restore them.
        for (id, &c) in self.cell_of.iter().enumerate() {
            self.items[self.start[c] as usize] = id as u32;
            self.start[c] += 1;
        }
        for c in (1..self.start.len()).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
        self.grid = Some(grid);
    }
    /// Ids of agents whose centres lie in cells meeting `area`.
    pub fn near(&self, area: Aabb, out: &mut Vec<u32>) {
        out.clear();
        if let Some(g) = &self.grid {
            g.for_cells(&area, |c| {
                out.extend_from_slice(
                    &self.items[self.start[c] as usize..self.start[c + 1] as usize],
                )
            });
        }
    }
}

/// Every agent's body, from its group's robot (groups may differ).
#[derive(Clone, Copy)]
pub struct Bodies<'a> {
    /// Robot parameters by group.
    pub robots: &'a [RobotParams],
    /// Group of each agent, by id.
    pub group_of: &'a [u32],
    /// Largest body reach of any robot, m.
    pub reach: Real,
}

impl Bodies<'_> {
    /// Body of agent `j` at `pose`.
    #[inline]
    pub fn body(&self, j: usize, pose: &Pose) -> Ellipse {
        self.robots[self.group_of[j] as usize].body(pose)
    }
}

/// Fills `dist` with the distance each of agent `i`'s rays measured (its
/// reach r_E(β_k) when nothing is hit), the LS boundary sensed as a virtual
/// obstacle included, and `solid` with the distance to walls and robots
/// only.
pub fn sense_agent(
    world: &World,
    index: &AgentIndex,
    poses: &[Pose],
    bodies: Bodies<'_>,
    i: usize,
    shaping: Option<&dyn Shaping>,
    (cand, dist, solid, near): (
        &mut Candidates,
        &mut Vec<Real>,
        &mut Vec<Real>,
        &mut Vec<u32>,
    ),
) {
    let pose = poses[i];
    let robot = &bodies.robots[bodies.group_of[i] as usize];
    let reach = robot.sense_a.max(robot.sense_b);
    let area = Aabb::around(pose.p, reach);
    world.query(&area, cand);
    index.near(area.inflate(bodies.reach), near);
    near.retain(|&j| {
        j as usize != i && (poses[j as usize].p - pose.p).length() <= reach + bodies.reach
    });
    // The boundary is a virtual obstacle only for agents inside it.
    let implicit = shaping.filter(|s| s.implicit(pose.p).is_some_and(|f| f < 0.0));
    let blocked = world.origin_blocked(cand, pose.p);
    dist.clear();
    solid.clear();
    for k in 0..robot.rays {
        let beta = robot.ray_angle(k);
        let r = robot.sense_radius(beta);
        let dir = unit(pose.theta + beta);
        let mut d = if blocked {
            0.0
        } else {
            world.ray_cast_free(cand, pose.p, dir, r).unwrap_or(r)
        };
        for &j in near.iter() {
            if let Some(t) = ray_ellipse(pose.p, dir, &bodies.body(j as usize, &poses[j as usize]))
                && t < d
            {
                d = t;
            }
        }
        solid.push(d);
        if let Some(s) = implicit {
            d = d.min(boundary_hit(s, pose.p, dir, d));
        }
        dist.push(d);
    }
}

/// Distance along a ray (from a point inside the boundary) to its first
/// crossing to the outside, or `max` if it stays inside: 12 samples, then
/// bisection.
fn boundary_hit(s: &dyn Shaping, o: crate::math::Vec2, dir: crate::math::Vec2, max: Real) -> Real {
    let n = 12;
    let mut prev = 0.0;
    for k in 1..=n {
        let t = max * k as Real / n as Real;
        if s.implicit(o + dir * t).is_some_and(|f| f > 0.0) {
            let (mut lo, mut hi) = (prev, t);
            for _ in 0..10 {
                let m = 0.5 * (lo + hi);
                if s.implicit(o + dir * m).is_some_and(|f| f > 0.0) {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            return hi;
        }
        prev = t;
    }
    max
}
