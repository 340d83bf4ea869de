//! ORCA as a group method (`orca`): every agent avoids every other agent
//! (its own group's and other groups') and the world's obstacles by
//! optimal reciprocal collision avoidance ([`crate::orca`]; van den Berg
//! et al., 2011), steering for its own goal point or, with route guidance,
//! for its look-ahead point on the group's route (as RVO2's "Roadmap"
//! example steers for the next roadmap vertex). No formation, no boundary.
//!
//! # Choices (docs/ORCA.md has the measurements behind them)
//!
//! - **Preferred velocity**: toward the aim at `max_speed` (the agent speed
//!   v_a), and toward the agent's own goal at min(v_a, k_a·distance) once
//!   the route's end is near; zero once parked (within `stop_radius` of the
//!   goal, left again only when pushed off the goal circle).
//! - **Neighbours**: the `max_neighbors` nearest agents within
//!   `neighbor_dist` (ties by id), from the step's agent index, with their
//!   actual velocities (speed along the heading). Agents of other groups
//!   count with their body reach as radius; they do not reciprocate unless
//!   they run ORCA too.
//! - **Obstacles**: the world's polygons, made counter-clockwise, and its
//!   discs as circumscribed regular polygons of `disc_sides` sides (so the
//!   polygon covers the disc). The world's outer boundary is not an ORCA
//!   obstacle (routes keep agents inside it).
//! - **Holonomic mode** (`holonomic = true`): the agent moves with ORCA's
//!   velocity exactly, p ← p + v·Δt, its heading set to the velocity's
//!   direction, as RVO2 moves its agents; for checks against RVO2.
//! - **Unicycle mode** (the default): the robot turns toward ORCA's velocity
//!   at ω = clamp(e/τ_h, ±ω_max), e the heading error and τ_h
//!   `heading_time`, and drives at |v_orca|·max(cos e, 0), capped so that
//!   its own velocity along the heading stays inside ORCA's obstacle
//!   half-planes (without the cap a robot turning in the U-gap's cup crept
//!   into the wall on 4 of 20 seeds without a route). The robot's
//!   velocity then differs from ORCA's while it turns; the ORCA radius
//!   (`radius`, default 0.04 m against a 0.0275 m body reach) covers that
//!   tracking error, as NH-ORCA (Alonso-Mora et al., 2010) enlarges the
//!   radius by the largest tracking error.

use super::{AgentView, GroupContext, GroupMethod, GroupSample, MethodScratch, OwnGoals};
use crate::math::{Pose, Real, Vec2, angle_of, normalize_or, wrap_angle};
use crate::orca::{AgentState, Obstacles, OrcaConfig, OrcaScratch, new_velocity, speed_along};
use crate::planner::{Command, Guidance};
use crate::world::World;

crate::declare_params! {
    /// ORCA parameters (`[method.orca]`; RVO2's names where RVO2 has them).
    /// The maximum speed is the method's agent speed v_a (default 0.117 m/s).
    #[serde(deny_unknown_fields, default)]
    pub struct OrcaParams {
        /// Neighbour distance: agents whose centres are nearer than this are
        /// considered. Larger costs more per step.
        neighbor_dist: Real = 0.5, unit "m", gt 0, le 10;
        /// Most neighbours considered (the nearest).
        max_neighbors: usize = 10, unit "count", ge 0, le 100;
        /// Time horizon τ for other agents: velocities that stay clear of
        /// every neighbour for τ are permitted. Larger: earlier, gentler
        /// avoidance, but less freedom in crowds.
        time_horizon: Real = 2.0, unit "s", gt 0, le 100;
        /// Time horizon τ_obst for obstacles. Obstacle edges within
        /// τ_obst·v_max + radius are considered.
        time_horizon_obst: Real = 1.0, unit "s", gt 0, le 100;
        /// Radius of the disc ORCA keeps clear around each agent (default:
        /// body reach 0.0275 plus a margin for the unicycle's tracking
        /// error). Spacing between agents is at least 2·radius where ORCA
        /// can keep it.
        radius: Real = 0.04, unit "m", gt 0, le 1;
        /// Holonomic agents: move with ORCA's velocity exactly (RVO2's update)
        /// instead of tracking it with the unicycle. Default false.
        holonomic: bool = false;
        /// Heading time constant τ_h of the unicycle tracking: ω = e/τ_h,
        /// clipped to ω_max.
        heading_time: Real = 0.25, unit "s", gt 0, le 10;
        /// Goal approach gain k_a: the preferred speed toward the agent's
        /// own goal is min(v_a, k_a·distance).
        approach_gain: Real = 1.0, unit "1/s", gt 0, le 100;
        /// Park within this distance of the goal point.
        stop_radius: Real = 0.02, unit "m", gt 0, le 1;
        /// Sides of the polygon that stands in for each disc obstacle.
        disc_sides: usize = 12, unit "count", ge 3, le 256;
    }
}

/// The world's obstacles as ORCA polygons (see the module docs).
pub fn world_obstacles(world: &World, disc_sides: usize) -> Obstacles {
    let mut o = Obstacles::default();
    for p in world.polygons() {
        o.add_polygon(&p.pts);
    }
    for c in world.circles() {
        o.add_disc(c.c, c.r, disc_sides);
    }
    o
}

/// ORCA over a group of agents, each seeking its own goal point.
#[derive(Clone, Debug)]
pub struct Orca {
    params: OrcaParams,
    own: OwnGoals,
    v_a: Real,
    obstacles: Option<Obstacles>,
}

impl Orca {
    /// ORCA for agents with goal points `goals` (m), goal circles of
    /// `goal_radius` m and maximum speed `v_a` m/s.
    pub fn new(params: OrcaParams, goals: Vec<Vec2>, goal_radius: Real, v_a: Real) -> Self {
        Self {
            own: OwnGoals::new(goals, goal_radius, params.stop_radius),
            params,
            v_a,
            obstacles: None,
        }
    }

    /// The ORCA settings of this method at step `dt` s.
    pub fn config(&self, dt: Real) -> OrcaConfig {
        OrcaConfig {
            time_horizon: self.params.time_horizon,
            time_horizon_obst: self.params.time_horizon_obst,
            max_speed: self.v_a,
            dt,
        }
    }

    /// The preferred velocity of an agent at `p` heading for `seek`, whose
    /// own goal is `goal` (m/s): full speed toward a route point, slowing
    /// as min(v_a, k_a·d) toward the goal itself.
    pub fn preferred(&self, p: Vec2, seek: Vec2, goal: Vec2) -> Vec2 {
        let to = seek - p;
        let d = to.length();
        let speed = if seek == goal {
            self.v_a.min(self.params.approach_gain * d)
        } else {
            self.v_a
        };
        normalize_or(to, Vec2::ZERO) * speed
    }

    /// The new velocity of agent `id` (ORCA over the snapshot), m/s.
    pub fn velocity(
        &self,
        view: &AgentView<'_>,
        id: usize,
        pref: Vec2,
        scratch: &mut OrcaScratch,
    ) -> Vec2 {
        let empty = Obstacles::default();
        let obs = self.obstacles.as_ref().unwrap_or(&empty);
        let cfg = self.config(view.dt);
        let state = |j: usize| AgentState {
            p: view.poses[j].p,
            v: view.poses[j].heading() * view.speeds[j],
            r: view.radius[j],
        };
        let me = state(id);
        // Obstacle edges within reach of one horizon at full speed.
        obs.near(
            me.p,
            cfg.time_horizon_obst * cfg.max_speed + me.r,
            &mut scratch.obstacles,
        );
        // The nearest agents within the neighbour distance.
        let range = self.params.neighbor_dist;
        let range_sq = range * range;
        scratch.neighbours.clear();
        if self.params.max_neighbors > 0 {
            view.index.near(
                crate::math::Aabb::around(me.p, range),
                &mut scratch.candidates,
            );
            for &j in &scratch.candidates {
                if j as usize == id {
                    continue;
                }
                let d = (view.poses[j as usize].p - me.p).length_squared();
                if d < range_sq {
                    scratch.neighbours.push((d, j));
                }
            }
            scratch
                .neighbours
                .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            scratch.neighbours.truncate(self.params.max_neighbors);
        }
        let neighbours = std::mem::take(&mut scratch.neighbours);
        let v = new_velocity(
            &me,
            pref,
            obs,
            neighbours.iter().map(|&(_, j)| state(j as usize)),
            &cfg,
            scratch,
        );
        scratch.neighbours = neighbours;
        // Degenerate geometry (an agent exactly on another's centre) can
        // give NaN; stand still rather than propagate it.
        if v.is_finite() { v } else { Vec2::ZERO }
    }

    /// The unicycle command that tracks velocity `v` from `pose` (module
    /// docs), or the holonomic move. `obstacle_lines` are the obstacle
    /// half-planes ORCA chose `v` within: the forward speed is also capped
    /// so that the robot's own velocity, along its heading, stays inside
    /// them ([`crate::orca::speed_along`]; walls do not reciprocate).
    pub fn track(
        &self,
        pose: &Pose,
        v: Vec2,
        omega_max: Real,
        obstacle_lines: &[crate::orca::OrcaLine],
    ) -> Command {
        let speed = v.length();
        if self.params.holonomic {
            return Command {
                v: speed,
                omega: 0.0,
                intrusion: 0.0,
                heading: (speed > 0.0).then(|| angle_of(v)),
            };
        }
        // Below 0.1 mm/s the robot stands still (so a settled run ends).
        if speed < 1e-4 {
            return Command::default();
        }
        let e = wrap_angle(angle_of(v) - pose.theta);
        let omega = (e / self.params.heading_time).clamp(-omega_max, omega_max);
        let forward = speed_along(obstacle_lines, pose.heading(), speed * e.cos().max(0.0));
        Command {
            v: forward,
            omega,
            intrusion: 0.0,
            heading: None,
        }
    }
}

impl GroupMethod for Orca {
    fn clone_box(&self) -> Box<dyn GroupMethod> {
        Box::new(self.clone())
    }
    fn name(&self) -> &'static str {
        "orca"
    }
    fn agent_speed(&self) -> Real {
        self.v_a
    }
    fn update(&mut self, ctx: &GroupContext<'_>, guidance: &mut [Guidance]) {
        if self.obstacles.is_none() {
            self.obstacles = Some(world_obstacles(ctx.world, self.params.disc_sides));
        }
        self.own.update(ctx.poses);
        for (i, g) in guidance.iter_mut().enumerate() {
            let p = ctx.poses[i].p;
            let goal = self.own.goals[i];
            *g = Guidance::Velocity(if self.own.parked[i] {
                Vec2::ZERO
            } else {
                let seek = ctx.guide.map_or(goal, |guide| guide.aim_for(p, goal));
                self.preferred(p, seek, goal)
            });
        }
    }
    fn avoidance_radius(&self) -> Option<Real> {
        Some(self.params.radius)
    }
    fn command(
        &self,
        view: &AgentView<'_>,
        id: usize,
        guidance: Guidance,
        scratch: &mut MethodScratch,
    ) -> Option<Command> {
        // ORCA's buffers live in the engine's per-chunk scratch.
        let scratch: &mut OrcaScratch = scratch.get();
        let pref = match guidance {
            Guidance::Velocity(v) => v,
            Guidance::Reference { .. } => Vec2::ZERO,
        };
        let v = self.velocity(view, id, pref, scratch);
        let walls = &scratch.lines[..scratch.obstacle_lines];
        Some(self.track(&view.poses[id], v, view.omega_max, walls))
    }
    fn settled(&self) -> bool {
        self.own.settled()
    }
    fn sample(&self, out: &mut GroupSample) {
        self.own.sample(out);
    }
}
