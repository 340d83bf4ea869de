//! Optimal reciprocal collision avoidance (ORCA): J. van den Berg, S. J.
//! Guy, M. Lin and D. Manocha, "Reciprocal n-body collision avoidance",
//! Robotics Research (ISRR 2009), Springer 2011, the algorithm of the RVO2
//! library. Pure functions over plain values; the `orca` group method
//! (`methods::orca`) feeds them from the simulation's snapshot.
//!
//! For one agent with position p, velocity v, radius r and maximum speed
//! v_max, every neighbour and every nearby obstacle edge contributes one
//! half-plane of permitted velocities (an [`OrcaLine`]: the permitted side
//! lies left of its direction):
//!
//! - a neighbour B at relative position p_B − p with velocity v_B: the
//!   velocity obstacle of the two discs (combined radius r + r_B) over the
//!   time horizon τ is a cone truncated by a disc centred (p_B − p)/τ;
//!   u is the smallest change of the relative velocity v − v_B that leaves
//!   it, and the half-plane passes through v + u/2 (each agent takes half
//!   the responsibility, paper §4) with normal u. When the discs already
//!   overlap, the truncation disc of the step Δt stands in for τ, so the
//!   pair separates within one step ([`agent_line`]);
//! - an obstacle edge: the velocity obstacle of a static segment over τ_obst,
//!   the agent taking the whole responsibility (the line through the
//!   velocity obstacle's boundary nearest to v, paper §5), with the cases of
//!   convex and non-convex vertices and legs that would enter a neighbouring
//!   edge ([`obstacle_lines`]).
//!
//! The new velocity is the one closest to the preferred velocity inside
//! every half-plane and the disc of radius v_max, a 2-D linear program
//! solved incrementally in expected linear time ([`linear_program2`]).
//! When the half-planes have no common point, the obstacle half-planes stay
//! hard and the velocity minimising the largest violation of the agents'
//! half-planes is taken ([`linear_program3`], paper §5.3: a 3-D program
//! solved as a sequence of 2-D ones).
//!
//! The arithmetic follows RVO2 step by step (the same cases, tolerances and
//! order of constraints) so that holonomic runs reproduce RVO2's
//! trajectories up to rounding: RVO2 computes in `float`, this module in
//! `f64` (`tests/orca.rs` measures the difference against recorded RVO2 output).

#[cfg(test)]
mod tests;

use crate::math::{Real, Vec2, cross, v2};

/// Tolerance of the linear programs (RVO2's `RVO_EPSILON`).
pub const EPS: Real = 1e-5;

/// A directed line; the permitted velocities lie on its left
/// (cross(direction, v − point) ≥ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrcaLine {
    /// A point on the line, m/s.
    pub point: Vec2,
    /// Unit direction.
    pub direction: Vec2,
}

impl OrcaLine {
    /// Whether velocity `v` is on the forbidden (right) side.
    pub fn violated_by(&self, v: Vec2) -> bool {
        cross(self.direction, self.point - v) > 0.0
    }
}

/// One agent as ORCA sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentState {
    /// Position, m.
    pub p: Vec2,
    /// Current velocity, m/s.
    pub v: Vec2,
    /// Radius of the disc ORCA keeps clear, m.
    pub r: Real,
}

/// The ORCA parameters of one agent (RVO2's names and meanings).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrcaConfig {
    /// Time horizon τ for other agents, s (> 0): velocities that keep clear
    /// of every neighbour for τ are permitted.
    pub time_horizon: Real,
    /// Time horizon τ_obst for obstacles, s (> 0).
    pub time_horizon_obst: Real,
    /// Maximum speed, m/s (≥ 0).
    pub max_speed: Real,
    /// Step length Δt, s (> 0): used when discs already overlap.
    pub dt: Real,
}

/// Static polygonal obstacles prepared for ORCA: every edge runs from a
/// vertex to the next one of its polygon, the polygons counter-clockwise
/// (their outside on each edge's right). Built once per world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Obstacles {
    /// Vertex positions, m, polygon after polygon.
    pub point: Vec<Vec2>,
    /// Index of the next vertex of the same polygon.
    pub next: Vec<u32>,
    /// Index of the previous vertex of the same polygon.
    pub prev: Vec<u32>,
    /// Unit direction from each vertex to the next.
    pub unit_dir: Vec<Vec2>,
    /// Whether each vertex is convex (RVO2's rule: left turn or straight).
    pub convex: Vec<bool>,
    /// Per polygon: the range of its vertices and its bounding box (min, max), m.
    pub polygons: Vec<(std::ops::Range<u32>, Vec2, Vec2)>,
}

impl Obstacles {
    /// Adds a polygon (≥ 2 distinct vertices; a 2-vertex obstacle is a
    /// two-sided segment). Clockwise polygons are reversed, repeated
    /// consecutive vertices dropped; fewer than 2 distinct vertices adds
    /// nothing.
    pub fn add_polygon(&mut self, pts: &[Vec2]) {
        let mut v: Vec<Vec2> = Vec::with_capacity(pts.len());
        for &p in pts {
            if v.last() != Some(&p) {
                v.push(p);
            }
        }
        while v.len() > 1 && v.first() == v.last() {
            v.pop();
        }
        if v.len() < 2 {
            return;
        }
        let area: Real = (0..v.len())
            .map(|i| cross(v[i], v[(i + 1) % v.len()]))
            .sum();
        if area < 0.0 {
            v.reverse();
        }
        self.add_ccw(&v);
    }

    /// Adds a polygon whose vertices are already counter-clockwise, as
    /// given (RVO2's `addObstacle`).
    pub fn add_ccw(&mut self, v: &[Vec2]) {
        let n = v.len();
        let base = self.point.len() as u32;
        let (mut lo, mut hi) = (v[0], v[0]);
        for i in 0..n {
            let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
            self.point.push(v[i]);
            self.next.push(base + next as u32);
            self.prev.push(base + prev as u32);
            self.unit_dir.push((v[next] - v[i]).normalize());
            // A two-vertex obstacle is convex at both ends.
            self.convex
                .push(n == 2 || left_of(v[prev], v[i], v[next]) >= 0.0);
            lo = lo.min(v[i]);
            hi = hi.max(v[i]);
        }
        self.polygons.push((base..base + n as u32, lo, hi));
    }

    /// Adds the regular `sides`-gon circumscribing the disc at `c` of radius
    /// `r` (its edges touch the circle, so it covers the disc).
    pub fn add_disc(&mut self, c: Vec2, r: Real, sides: usize) {
        let k = sides.max(3);
        let big = r / (crate::math::PI / k as Real).cos();
        let pts: Vec<Vec2> = (0..k)
            .map(|i| c + crate::math::unit(crate::math::TAU * i as Real / k as Real) * big)
            .collect();
        self.add_ccw(&pts);
    }

    /// Number of obstacle edges (one per vertex).
    pub fn len(&self) -> usize {
        self.point.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.point.is_empty()
    }

    /// The edges that face `p` (`p` strictly on the outer side of the
    /// edge's line) within `range` m of it, nearest first (ties by vertex
    /// index), into `out` as (squared distance, first vertex).
    pub fn near(&self, p: Vec2, range: Real, out: &mut Vec<(Real, u32)>) {
        out.clear();
        let range_sq = range * range;
        for (verts, lo, hi) in &self.polygons {
            let gap = (*lo - p).max(p - *hi).max(Vec2::ZERO);
            if gap.length_squared() >= range_sq {
                continue;
            }
            for i in verts.clone() {
                let a = self.point[i as usize];
                let b = self.point[self.next[i as usize] as usize];
                if left_of(a, b, p) >= 0.0 {
                    continue;
                }
                let d = dist_sq_point_segment(a, b, p);
                if d < range_sq {
                    out.push((d, i));
                }
            }
        }
        out.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    }
}

/// Positive when `c` is left of the line from `a` to `b`.
pub fn left_of(a: Vec2, b: Vec2, c: Vec2) -> Real {
    cross(a - c, b - a)
}

/// Squared distance from `c` to the segment from `a` to `b`, m².
pub fn dist_sq_point_segment(a: Vec2, b: Vec2, c: Vec2) -> Real {
    let ab = b - a;
    let r = (c - a).dot(ab) / ab.length_squared();
    if r < 0.0 {
        (c - a).length_squared()
    } else if r > 1.0 {
        (c - b).length_squared()
    } else {
        (c - (a + ab * r)).length_squared()
    }
}

/// The two tangent directions from the origin to the disc of radius `r`
/// around `rel` (|rel| > r): (left leg, right leg), unit.
fn legs(rel: Vec2, r: Real) -> (Vec2, Vec2) {
    let d2 = rel.length_squared();
    let leg = (d2 - r * r).sqrt();
    (
        v2(rel.x * leg - rel.y * r, rel.x * r + rel.y * leg) / d2,
        v2(rel.x * leg + rel.y * r, -rel.x * r + rel.y * leg) / d2,
    )
}

/// Appends the half-planes of the obstacle edges `near` (from
/// [`Obstacles::near`], nearest first) for agent `me` to `lines`.
pub fn obstacle_lines(
    me: &AgentState,
    obs: &Obstacles,
    near: &[(Real, u32)],
    cfg: &OrcaConfig,
    lines: &mut Vec<OrcaLine>,
) {
    let inv_t = 1.0 / cfg.time_horizon_obst;
    let r = me.r;
    let r_sq = r * r;
    let (p, vel) = (me.p, me.v);
    let cutoff_offset = |dir: Vec2| v2(-dir.y, dir.x) * (r * inv_t);
    for &(_, first) in near {
        let mut o1 = first as usize;
        let mut o2 = obs.next[o1] as usize;
        let rel1 = obs.point[o1] - p;
        let rel2 = obs.point[o2] - p;
        // An edge whose velocity obstacle already lies behind a half-plane
        // from a nearer edge adds nothing.
        let covered = lines.iter().any(|l| {
            cross(rel1 * inv_t - l.point, l.direction) - inv_t * r >= -EPS
                && cross(rel2 * inv_t - l.point, l.direction) - inv_t * r >= -EPS
        });
        if covered {
            continue;
        }
        let d1 = rel1.length_squared();
        let d2 = rel2.length_squared();
        let edge = obs.point[o2] - obs.point[o1];
        let s = (-rel1).dot(edge) / edge.length_squared();
        let d_line = (-rel1 - edge * s).length_squared();
        // Already touching the obstacle: move straight away within one step
        // of the velocity space's origin.
        if s < 0.0 && d1 <= r_sq {
            if obs.convex[o1] {
                lines.push(OrcaLine {
                    point: Vec2::ZERO,
                    direction: v2(-rel1.y, rel1.x).normalize(),
                });
            }
            continue;
        }
        if s > 1.0 && d2 <= r_sq {
            // The next edge handles this vertex unless the agent sees it
            // from this edge's side only.
            if obs.convex[o2] && cross(rel2, obs.unit_dir[o2]) >= 0.0 {
                lines.push(OrcaLine {
                    point: Vec2::ZERO,
                    direction: v2(-rel2.y, rel2.x).normalize(),
                });
            }
            continue;
        }
        if (0.0..1.0).contains(&s) && d_line <= r_sq {
            lines.push(OrcaLine {
                point: Vec2::ZERO,
                direction: -obs.unit_dir[o1],
            });
            continue;
        }
        // No contact: the legs of the velocity obstacle.
        let (left_leg, right_leg);
        if s < 0.0 && d_line <= r_sq {
            // Seen end-on from beyond the first vertex: that vertex alone
            // bounds the velocity obstacle.
            if !obs.convex[o1] {
                continue;
            }
            o2 = o1;
            (left_leg, right_leg) = legs(rel1, r);
        } else if s > 1.0 && d_line <= r_sq {
            if !obs.convex[o2] {
                continue;
            }
            o1 = o2;
            (left_leg, right_leg) = legs(rel2, r);
        } else {
            left_leg = if obs.convex[o1] {
                legs(rel1, r).0
            } else {
                -obs.unit_dir[o1]
            };
            right_leg = if obs.convex[o2] {
                legs(rel2, r).1
            } else {
                obs.unit_dir[o1]
            };
        }
        // A leg that would point into the neighbouring edge is replaced by
        // that edge's direction (and is then that edge's business).
        let (mut left_leg, mut right_leg) = (left_leg, right_leg);
        let left_neighbour = obs.prev[o1] as usize;
        let mut left_foreign = false;
        let mut right_foreign = false;
        if obs.convex[o1] && cross(left_leg, -obs.unit_dir[left_neighbour]) >= 0.0 {
            left_leg = -obs.unit_dir[left_neighbour];
            left_foreign = true;
        }
        if obs.convex[o2] && cross(right_leg, obs.unit_dir[o2]) <= 0.0 {
            right_leg = obs.unit_dir[o2];
            right_foreign = true;
        }
        let left_cut = (obs.point[o1] - p) * inv_t;
        let right_cut = (obs.point[o2] - p) * inv_t;
        let cut = right_cut - left_cut;
        let single = o1 == o2;
        let t = if single {
            0.5
        } else {
            (vel - left_cut).dot(cut) / cut.length_squared()
        };
        let t_left = (vel - left_cut).dot(left_leg);
        let t_right = (vel - right_cut).dot(right_leg);
        // The current velocity projects onto a cut-off circle.
        if (t < 0.0 && t_left < 0.0) || (single && t_left < 0.0 && t_right < 0.0) {
            let w = (vel - left_cut).normalize();
            lines.push(OrcaLine {
                point: left_cut + w * (r * inv_t),
                direction: v2(w.y, -w.x),
            });
            continue;
        }
        if t > 1.0 && t_right < 0.0 {
            let w = (vel - right_cut).normalize();
            lines.push(OrcaLine {
                point: right_cut + w * (r * inv_t),
                direction: v2(w.y, -w.x),
            });
            continue;
        }
        // Otherwise onto the nearest of the cut-off line and the two legs.
        let d_cut = if !(0.0..=1.0).contains(&t) || single {
            Real::INFINITY
        } else {
            (vel - (left_cut + cut * t)).length_squared()
        };
        let d_left = if t_left < 0.0 {
            Real::INFINITY
        } else {
            (vel - (left_cut + left_leg * t_left)).length_squared()
        };
        let d_right = if t_right < 0.0 {
            Real::INFINITY
        } else {
            (vel - (right_cut + right_leg * t_right)).length_squared()
        };
        if d_cut <= d_left && d_cut <= d_right {
            let direction = -obs.unit_dir[o1];
            lines.push(OrcaLine {
                point: left_cut + cutoff_offset(direction),
                direction,
            });
        } else if d_left <= d_right {
            if !left_foreign {
                lines.push(OrcaLine {
                    point: left_cut + cutoff_offset(left_leg),
                    direction: left_leg,
                });
            }
        } else if !right_foreign {
            let direction = -right_leg;
            lines.push(OrcaLine {
                point: right_cut + cutoff_offset(direction),
                direction,
            });
        }
    }
}

/// The half-plane agent `me` takes against neighbour `other` (half the
/// avoidance each, paper §4).
pub fn agent_line(me: &AgentState, other: &AgentState, cfg: &OrcaConfig) -> OrcaLine {
    let inv_t = 1.0 / cfg.time_horizon;
    let rel_p = other.p - me.p;
    let rel_v = me.v - other.v;
    let d_sq = rel_p.length_squared();
    let r = me.r + other.r;
    let r_sq = r * r;
    let (direction, u);
    if d_sq > r_sq {
        // Apart: the velocity obstacle is the cone truncated at rel_p/τ.
        let w = rel_v - rel_p * inv_t;
        let w_sq = w.length_squared();
        let dot = w.dot(rel_p);
        if dot < 0.0 && dot * dot > r_sq * w_sq {
            // Nearest boundary point on the cut-off circle.
            let w_len = w_sq.sqrt();
            let unit_w = w / w_len;
            direction = v2(unit_w.y, -unit_w.x);
            u = unit_w * (r * inv_t - w_len);
        } else {
            // Nearest boundary point on a leg.
            let (left, right) = legs(rel_p, r);
            direction = if cross(rel_p, w) > 0.0 { left } else { -right };
            u = direction * rel_v.dot(direction) - rel_v;
        }
    } else {
        // Overlapping: leave within one step.
        let inv_dt = 1.0 / cfg.dt;
        let w = rel_v - rel_p * inv_dt;
        let w_len = w.length();
        let unit_w = w / w_len;
        direction = v2(unit_w.y, -unit_w.x);
        u = unit_w * (r * inv_dt - w_len);
    }
    OrcaLine {
        point: me.v + u * 0.5,
        direction,
    }
}

/// Optimum on line `k` within the disc of radius `radius` and the
/// half-planes `lines[..k]`: the point nearest `opt` (or furthest along
/// `opt` with `direction_opt`). `None` when that part of the line is empty.
pub fn linear_program1(
    lines: &[OrcaLine],
    k: usize,
    radius: Real,
    opt: Vec2,
    direction_opt: bool,
) -> Option<Vec2> {
    let l = lines[k];
    let dot = l.point.dot(l.direction);
    let disc = dot * dot + radius * radius - l.point.length_squared();
    if disc < 0.0 {
        return None; // the disc does not reach the line
    }
    let root = disc.sqrt();
    let (mut t_left, mut t_right) = (-dot - root, -dot + root);
    for o in &lines[..k] {
        let den = cross(l.direction, o.direction);
        let num = cross(o.direction, l.point - o.point);
        if den.abs() <= EPS {
            // Parallel: either all of line k is permitted by `o` or none.
            if num < 0.0 {
                return None;
            }
            continue;
        }
        let t = num / den;
        if den >= 0.0 {
            t_right = t_right.min(t);
        } else {
            t_left = t_left.max(t);
        }
        if t_left > t_right {
            return None;
        }
    }
    let t = if direction_opt {
        if opt.dot(l.direction) > 0.0 {
            t_right
        } else {
            t_left
        }
    } else {
        l.direction.dot(opt - l.point).clamp(t_left, t_right)
    };
    Some(l.point + l.direction * t)
}

/// The velocity nearest `opt` (or furthest along the unit `opt` with
/// `direction_opt`) in the disc of radius `radius` and every half-plane,
/// into `result`. Returns `lines.len()` on success, or the index of the
/// first half-plane that made the program infeasible (`result` then holds
/// the optimum of the lines before it).
pub fn linear_program2(
    lines: &[OrcaLine],
    radius: Real,
    opt: Vec2,
    direction_opt: bool,
    result: &mut Vec2,
) -> usize {
    *result = if direction_opt {
        opt * radius
    } else if opt.length_squared() > radius * radius {
        opt.normalize() * radius
    } else {
        opt
    };
    for i in 0..lines.len() {
        if lines[i].violated_by(*result) {
            match linear_program1(lines, i, radius, opt, direction_opt) {
                Some(r) => *result = r,
                None => return i,
            }
        }
    }
    lines.len()
}

/// When [`linear_program2`] failed at `begin`: the velocity in the disc
/// that keeps the first `obstacle_lines` half-planes and minimises the
/// largest distance by which it violates the others (paper §5.3), into
/// `result` (which holds the failed program's partial optimum on entry).
/// `scratch` is reused.
pub fn linear_program3(
    lines: &[OrcaLine],
    obstacle_lines: usize,
    begin: usize,
    radius: Real,
    result: &mut Vec2,
    scratch: &mut Vec<OrcaLine>,
) {
    let mut distance = 0.0;
    for i in begin..lines.len() {
        let li = lines[i];
        if cross(li.direction, li.point - *result) <= distance {
            continue; // violated by less than the current worst: fine
        }
        scratch.clear();
        scratch.extend_from_slice(&lines[..obstacle_lines]);
        for lj in &lines[obstacle_lines..i] {
            let det = cross(li.direction, lj.direction);
            let point = if det.abs() <= EPS {
                if li.direction.dot(lj.direction) > 0.0 {
                    continue; // same direction: line j is no tighter
                }
                (li.point + lj.point) * 0.5
            } else {
                li.point + li.direction * (cross(lj.direction, li.point - lj.point) / det)
            };
            scratch.push(OrcaLine {
                point,
                direction: (lj.direction - li.direction).normalize(),
            });
        }
        let before = *result;
        let opt = v2(-li.direction.y, li.direction.x);
        if linear_program2(scratch, radius, opt, true, result) < scratch.len() {
            // Only rounding can make this fail; keep the last answer.
            *result = before;
        }
        distance = cross(li.direction, li.point - *result);
    }
}

/// The largest speed s in [0, `s_max`] at which moving along the unit
/// direction `h` does not cross further into the forbidden side of any of
/// `lines`: for a robot that can only drive along its heading (a unicycle
/// tracking an ORCA velocity it does not point at). Half-planes that
/// moving along `h` leaves or runs parallel to set no limit; one that `h`
/// deepens, already violated at rest, gives 0.
pub fn speed_along(lines: &[OrcaLine], h: Vec2, s_max: Real) -> Real {
    let mut s = s_max;
    for l in lines {
        // Permitted: cross(d, point) − s·cross(d, h) ≤ 0.
        let a = cross(l.direction, h);
        if a < 0.0 {
            s = s.min(cross(l.direction, l.point) / a);
        }
    }
    s.max(0.0)
}

/// Reused buffers of [`new_velocity`].
#[derive(Clone, Debug, Default)]
pub struct OrcaScratch {
    /// The half-planes of the current agent (obstacles first).
    pub lines: Vec<OrcaLine>,
    /// How many of `lines` come from obstacle edges.
    pub obstacle_lines: usize,
    /// Obstacle edges near the agent, (squared distance, vertex).
    pub obstacles: Vec<(Real, u32)>,
    /// Candidate neighbours (ids), then the chosen ones with their squared distances.
    pub candidates: Vec<u32>,
    /// Neighbours chosen, (squared distance, id), nearest first.
    pub neighbours: Vec<(Real, u32)>,
    /// Projected lines of [`linear_program3`].
    pub projected: Vec<OrcaLine>,
}

/// The new velocity of agent `me` with preferred velocity `pref` (RVO2's
/// `computeNewVelocity`): the obstacle half-planes of the edges
/// `scratch.obstacles`, then the agent half-planes of `neighbours` in
/// order, then the linear programs. Fills `scratch.lines`.
pub fn new_velocity(
    me: &AgentState,
    pref: Vec2,
    obs: &Obstacles,
    neighbours: impl IntoIterator<Item = AgentState>,
    cfg: &OrcaConfig,
    scratch: &mut OrcaScratch,
) -> Vec2 {
    scratch.lines.clear();
    obstacle_lines(me, obs, &scratch.obstacles, cfg, &mut scratch.lines);
    let n_obst = scratch.lines.len();
    scratch.obstacle_lines = n_obst;
    for o in neighbours {
        scratch.lines.push(agent_line(me, &o, cfg));
    }
    let mut v = Vec2::ZERO;
    let fail = linear_program2(&scratch.lines, cfg.max_speed, pref, false, &mut v);
    if fail < scratch.lines.len() {
        linear_program3(
            &scratch.lines,
            n_obst,
            fail,
            cfg.max_speed,
            &mut v,
            &mut scratch.projected,
        );
    }
    v
}
