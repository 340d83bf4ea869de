//! Range sensing: each agent's N_r rays against the world, the other agents'
//! bodies (agents do not communicate; neighbours are just obstacles) and, in
//! LS mode, the formation boundary as a virtual obstacle.

#[cfg(doc)]
use crate::geometry::ray_ellipse;
use crate::geometry::{Ellipse, ray_unit_disc};
use crate::math::{Aabb, Pose, Real, Vec2, cross, v2};
use crate::planner::Shaping;
use crate::robot::RayFan;
use crate::spatial::{AgentIndex, Bodies};
use crate::world::{Candidates, World};

/// Per-thread scratch of [`sense_agent`], reused from agent to agent.
#[derive(Clone, Debug, Default)]
pub struct SenseScratch {
    /// World primitives near the agent.
    pub cand: Candidates,
    /// Ids of agents near the agent.
    pub near: Vec<u32>,
    /// The near agents' bodies, prepared for ray tests.
    bodies: Vec<NearBody>,
    /// World-frame unit direction of each ray.
    pub dirs: Vec<Vec2>,
    /// Distance each ray measured, the LS boundary included, m.
    pub dist: Vec<Real>,
    /// Distance to walls and robots only, m.
    pub solid: Vec<Real>,
    /// Whether every ray measured its full reach (nothing within reach).
    pub all_free: bool,
    /// Overlapping agent pairs found by this chunk (contacts).
    pub pairs: Vec<(u32, u32)>,
    /// Buffers of agent-level methods ([`GroupMethod::command`](crate::methods::GroupMethod::command)).
    pub method: crate::methods::MethodScratch,
}

/// A neighbour's body prepared for many rays from one origin: the origin
/// in the body's unit frame, and what [`ray_ellipse`] computes once per
/// ray-independent part (same arithmetic, so the same bits).
#[derive(Clone, Copy, Debug)]
struct NearBody {
    /// Centre, m.
    c: Vec2,
    /// Radius of a circle that certainly holds the body, m (with margin).
    cull: Real,
    /// (cos, sin) of minus the body's heading.
    rot: Vec2,
    a: Real,
    b: Real,
    /// The ray origin in the body's unit frame.
    ou: Vec2,
    /// `2·EPS / min(a, b)`: the on-surface tolerance of [`ray_ellipse`].
    tol: Real,
}

impl NearBody {
    fn new(e: &Ellipse, rot: Vec2, o: Vec2) -> Self {
        let l = rotate_by(o - e.c, rot);
        Self {
            c: e.c,
            cull: e.a.max(e.b) * (1.0 + 1e-9) + 1e-12,
            rot,
            a: e.a,
            b: e.b,
            ou: v2(l.x / e.a, l.y / e.b),
            tol: 2.0 * crate::geometry::EPS / e.a.min(e.b),
        }
    }
    /// [`ray_ellipse`] from the prepared origin along unit `d`.
    #[inline]
    fn ray(&self, d: Vec2) -> Option<Real> {
        let l = rotate_by(d, self.rot);
        ray_unit_disc(self.ou, v2(l.x / self.a, l.y / self.b), 1.0, self.tol)
    }
}

/// [`crate::math::rotate`] by an angle given as its (cos, sin): the same
/// arithmetic.
#[inline]
fn rotate_by(v: Vec2, cs: Vec2) -> Vec2 {
    let (s, c) = (cs.y, cs.x);
    v2(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// (cos, sin) of minus a heading: what [`Ellipse::to_unit`] rotates by.
#[inline]
pub fn inverse_rotation(theta: Real) -> Vec2 {
    let (s, c) = (-theta).sin_cos();
    v2(c, s)
}

/// Fills `s.dist` with the distance each of agent `i`'s rays measured (its
/// reach r_E(β_k) when nothing is hit), the LS boundary sensed as a virtual
/// obstacle included, `s.solid` with the distance to walls and robots
/// only, and `s.dirs` with the rays' world directions. `rot[j]` is
/// [`inverse_rotation`] of agent j's heading; `index` must hold `poses`.
#[allow(clippy::too_many_arguments)]
pub fn sense_agent(
    world: &World,
    index: &AgentIndex,
    poses: &[Pose],
    rot: &[Vec2],
    bodies: Bodies<'_>,
    fan: &RayFan,
    i: usize,
    shaping: Option<&dyn Shaping>,
    s: &mut SenseScratch,
) {
    let pose = poses[i];
    let reach = fan.reach_max;
    let area = Aabb::around(pose.p, reach);
    world.query(&area, &mut s.cand);
    index.near(area.inflate(bodies.reach), &mut s.near);
    s.bodies.clear();
    let mut inside_body = false;
    for &j in &s.near {
        let j = j as usize;
        if j == i || (poses[j].p - pose.p).length() > reach + bodies.reach {
            continue;
        }
        let nb = NearBody::new(&bodies.body(j, &poses[j]), rot[j], pose.p);
        // The origin inside (or on) a body: every ray measures 0.
        inside_body |= nb.ou.length_squared() - 1.0 <= nb.tol;
        s.bodies.push(nb);
    }
    // The boundary is a virtual obstacle only for agents inside it, and
    // only rays that can reach it need marching.
    let implicit = shaping.filter(|sh| {
        sh.implicit(pose.p).is_some_and(|f| f < 0.0) && !sh.disc_inside(pose.p, reach)
    });
    let blocked = world.origin_blocked(&s.cand, pose.p) || inside_body;
    fan.directions(pose.theta, &mut s.dirs);
    s.dist.clear();
    s.solid.clear();
    s.all_free = !blocked && s.cand.is_empty() && s.bodies.is_empty() && implicit.is_none();
    if s.all_free {
        // Nothing within reach: every ray measures its reach.
        s.dist.extend_from_slice(&fan.reach);
        s.solid.extend_from_slice(&fan.reach);
        return;
    }
    for k in 0..fan.len() {
        let r = fan.reach[k];
        let dir = s.dirs[k];
        let mut d = if blocked {
            0.0
        } else {
            world.ray_cast_free(&s.cand, pose.p, dir, r).unwrap_or(r)
        };
        if d > 0.0 {
            for nb in &s.bodies {
                // Skip bodies the ray's line misses or that lie behind it or
                // beyond `d`: their hit could not lower `d`.
                let w = nb.c - pose.p;
                let along = w.dot(dir);
                if along < -nb.cull || along - nb.cull > d || cross(dir, w).abs() > nb.cull {
                    continue;
                }
                if let Some(t) = nb.ray(dir)
                    && t < d
                {
                    d = t;
                }
            }
        }
        s.solid.push(d);
        if let Some(sh) = implicit {
            // A ray whose whole length lies certainly inside cannot cross.
            let half = 0.5 * d;
            if !sh.disc_inside(pose.p + dir * half, half) {
                d = d.min(boundary_hit(sh, pose.p, dir, d));
            }
        }
        s.dist.push(d);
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
