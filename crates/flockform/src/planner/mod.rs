//! The per-agent reactive planner (ALGORITHM §2; the paper builds on its
//! ref. \[14\] without describing it, so every rule here is the spec's choice).
//!
//! Input: the agent's pose, its guidance (a reference point to track, or a
//! desired velocity), and the distances its N_r range rays measured. Output:
//! a unicycle command (v, ω). An obstacle estimate (\[15\]-style) pushes the
//! agent away from what it senses; a tangential gain κ_t with a latched side
//! (held for T_h after contact ends) gets it around concave obstacles.

use crate::math::{PI, Pose, Real, Vec2, angle_of, normalize_or, perp, wrap_angle};
use crate::robot::{RayFan, RobotParams};
use serde::{Deserialize, Serialize};

crate::declare_params! {
    /// Gains of the agent planner. Defaults are ALGORITHM §2's measured values.
    #[serde(deny_unknown_fields, default)]
    pub struct PlannerParams {
        /// Goal gain k_g.
        k_g: Real = 1.0, unit "1/s", gt 0, le 10;
        /// Tangential (wall-following) gain κ_t.
        kappa_t: Real = 1.5, unit "1", ge 0, le 10;
        /// Side-commitment time T_h: the chosen side is kept until nothing
        /// has been sensed for this long. ALGORITHM §2 says 3.0; with 3 s
        /// flank agents stay latched on the wrong side at the corridor's
        /// mouth and the bottleneck's gap (docs/HISTORY.md §17).
        t_h: Real = 1.0, unit "s", ge 0, le 60;
        /// Obstacle blending gain κ_o (λ = min(1, κ_o·I)).
        kappa_o: Real = 2.0, unit "1", gt 0, le 20;
        /// Steer-force gain K_s.
        k_s: Real = 1.0, unit "1", gt 0, le 100;
        /// Heading gain k_ω.
        k_omega: Real = 4.0, unit "1/s", gt 0, le 50;
        /// Speed gain k_v.
        k_v: Real = 1.0, unit "1/s", gt 0, le 10;
        /// Slow-down by intrusion c_I (v scaled by 1 − c_I·I). Below 1: at
        /// c_I = 1 an agent fully intruded upon would stop for good.
        c_i: Real = 0.5, unit "1", ge 0, lt 1;
        /// Half-width of the front sector that can stop the agent.
        front_sector_deg: Real = 30.0, unit "deg", ge 0, le 90;
        /// Stop when a front-sector hit is closer than the body plus this margin.
        stop_margin: Real = 0.01, unit "m", ge 0, le 0.1;
        /// Stop (v = ω = 0) within this distance of a reference point that is not moving.
        settle_radius: Real = 0.005, unit "m", ge 0, le 0.1;
        /// While sensing an obstacle, drop the part of the goal direction that
        /// opposes the latched tangent. Default true (measured in
        /// docs/HISTORY.md: with route guidance in the U-gap, MDRRF-CC arrivals
        /// 0.80 → 0.97; agents caught in the cup's pocket get out).
        drop_opposing_goal: bool = true;
        /// The rule that keeps an agent from driving into what it senses:
        /// `"swept"` (default; our replacement of ALGORITHM §2's stop rule) or
        /// `"sector"` (§2 as written: stop when a hit within ±`front_sector_deg`
        /// is closer than the body plus `stop_margin`).
        safety: Safety = Safety::Swept;
        /// Extra distance the swept rule keeps beyond `v_a·Δt` (0.01 lowered
        /// MDRRF-LS arrivals in the U-gap with a route from 0.93 to 0.87, with
        /// no collision either way).
        swept_margin: Real = 0.0, unit "m", ge 0, le 0.1;
        /// Whether the swept rule limits speed only by what is solid (walls and
        /// other robots), not by the LS boundary sensed as a virtual obstacle.
        /// The virtual boundary still steers the agent through the obstacle
        /// estimate. Default true (measured in docs/HISTORY.md: with `false`,
        /// MDRRF-LS agents pinned between a neighbour and the boundary near the
        /// goal stall for good).
        swept_solid_only: bool = true;
        /// Keep turning the same way while the heading error is beyond ±3π/4,
        /// so a saturated turn cannot chatter across ±π. Default true (our
        /// addition; measured in docs/HISTORY.md).
        turn_hysteresis: bool = true;
        /// Plan for the robot's limits and noise in the swept rule: with an
        /// acceleration limit (`robot.a_max` > 0) keep to the speed from which
        /// the robot can brake to rest within the free advance
        /// (`planner::braking_speed`); with speed noise (`robot.v_sigma_rel`) keep the
        /// cap 3σ_v lower; with range noise (`robot.range_sigma`) take every
        /// hit 3σ_r nearer than read. No effect on the ideal robot. Default true (measured in
        /// docs/HISTORY.md: without it, MDRRF-LS in the U-gap has agent–agent
        /// collisions).
        robot_aware: bool = true;
    }
}

/// How the planner keeps an agent off what it senses.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema, Default,
)]
#[serde(rename_all = "kebab-case")]
pub enum Safety {
    /// Speed limit over all rays: the body (a disc of its largest semi-axis)
    /// swept forward over the step must stay `swept_margin + v_a·Δt` from
    /// every sensed point (the extra `v_a·Δt` is how far a neighbour may
    /// come toward it in the same step).
    #[default]
    Swept,
    /// ALGORITHM §2: v = 0 when a front-sector hit is closer than the body
    /// plus `stop_margin`.
    Sector,
}

/// What a group method asks of one agent this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Guidance {
    /// Track a reference point `p` (m) moving at `v` (m/s).
    Reference { p: Vec2, v: Vec2 },
    /// Move with this desired velocity (m/s); used by boids and Olfati-Saber.
    Velocity(Vec2),
}

impl Default for Guidance {
    fn default() -> Self {
        Guidance::Velocity(Vec2::ZERO)
    }
}

/// Extra per-agent influence of a formation boundary (MDRRF).
pub trait Shaping: Sync {
    /// Implicit boundary value at `p` (negative inside) when the boundary acts
    /// as a virtual obstacle for range sensing (LS mode); `None` otherwise.
    fn implicit(&self, _p: Vec2) -> Option<Real> {
        None
    }
    /// Whether every point within `r` m of `p` is certainly inside the
    /// virtual boundary (`implicit` < 0 there), so rays from `p` no longer
    /// than `r` cannot cross it. Conservative: `false` when unsure (the
    /// default).
    fn disc_inside(&self, _p: Vec2, _r: Real) -> bool {
        false
    }
    /// Force added to the steer force (CC bounding force, eq. 6). `escape`
    /// is the agent's obstacle escape normal when it senses something.
    fn extra_force(&self, _agent: Vec2, _steer_point: Vec2, _escape: Option<Vec2>) -> Vec2 {
        Vec2::ZERO
    }
}

/// Per-agent planner memory carried between steps.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AgentMemory {
    /// Latched wall-following side (+1 left, −1 right, 0 none).
    pub side: i8,
    /// Time since the hit set was last non-empty, s.
    pub clear_time: Real,
    /// Direction of the last turn (+1 left, −1 right, 0 none), kept while the
    /// heading error is near ±π so a saturated turn does not flip sides.
    pub turn: i8,
}

/// A unicycle command.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Command {
    /// Forward speed, m/s (≥ 0).
    pub v: Real,
    /// Turn rate, rad/s.
    pub omega: Real,
    /// Largest ray intrusion I this step (0 when nothing sensed).
    pub intrusion: Real,
    /// Holonomic agents only: the heading to take before moving, rad (the
    /// move is then straight along it; `None` for every unicycle).
    pub heading: Option<Real>,
}

/// Plans one agent. `dist[k]` is the distance ray k measured (its reach
/// r_E(β_k) when free), the virtual boundary included; `solid[k]`, when
/// given, the distance to walls and robots only; `v_a` the agent's
/// reference speed (m/s). Tabulates the rays itself: the step loop calls
/// [`plan_rays`] with the robot's [`RayFan`] and the ray directions its
/// sensing already computed (same result).
#[allow(clippy::too_many_arguments)]
pub fn plan(
    pose: &Pose,
    guidance: Guidance,
    dist: &[Real],
    solid: Option<&[Real]>,
    robot: &RobotParams,
    p: &PlannerParams,
    v_a: Real,
    shaping: Option<&dyn Shaping>,
    mem: &mut AgentMemory,
    dt: Real,
) -> Command {
    let fan = RayFan::new(robot);
    let mut dirs = Vec::new();
    fan.directions(pose.theta, &mut dirs);
    let rays = Rays {
        fan: &fan,
        dirs: &dirs,
        dist,
        solid,
        all_free: false,
    };
    plan_rays(pose, guidance, &rays, robot, p, v_a, shaping, mem, dt)
}

/// What one agent's range sensing measured, ray by ray.
#[derive(Clone, Copy)]
pub struct Rays<'a> {
    /// The robot's ray table.
    pub fan: &'a RayFan,
    /// World-frame unit direction of each ray.
    pub dirs: &'a [Vec2],
    /// Distance each ray measured, virtual boundary included, m.
    pub dist: &'a [Real],
    /// Distance to walls and robots only, m (`None`: same as `dist`).
    pub solid: Option<&'a [Real]>,
    /// Whether every ray measured exactly its reach (nothing sensed): the
    /// planner then skips the ray loop, which would find no hit.
    pub all_free: bool,
}

/// [`plan`] from tabulated rays and precomputed ray directions.
#[allow(clippy::too_many_arguments)]
pub fn plan_rays(
    pose: &Pose,
    guidance: Guidance,
    rays: &Rays<'_>,
    robot: &RobotParams,
    p: &PlannerParams,
    v_a: Real,
    shaping: Option<&dyn Shaping>,
    mem: &mut AgentMemory,
    dt: Real,
) -> Command {
    let (fan, dist, solid) = (rays.fan, rays.dist, rays.solid);
    let heading = pose.heading();
    let (u_g, ref_dist, ref_speed) = match guidance {
        Guidance::Reference { p: r, v } => {
            (p.k_g * (r - pose.p) + v, (r - pose.p).length(), v.length())
        }
        Guidance::Velocity(v) => (v, v.length() / p.k_g.max(1e-9), 0.0),
    };
    if let Guidance::Reference { v, .. } = guidance
        && ref_dist < p.settle_radius
        && v.length() < 1e-9
    {
        mem.clear_time += dt;
        return Command::default();
    }
    let g = normalize_or(u_g, heading);

    // Obstacle estimate over the hit set H = {k : η_k > 0}.
    let n = dist.len();
    let (mut wsum, mut c_o, mut hits, mut intr) = (0.0, Vec2::ZERO, 0usize, 0.0 as Real);
    let mut front_block = false;
    let sector = p.front_sector_deg.to_radians();
    // Swept safety: the farthest the body may advance this step, m.
    let (radius, keep) = (robot.body_reach(), p.swept_margin + v_a * dt);
    let mut advance = Real::INFINITY;
    let dist = if rays.all_free { &[][..] } else { dist };
    for (k, &d) in dist.iter().enumerate() {
        let r = fan.reach[k];
        let eta = 1.0 - d / r;
        if eta > 1e-12 {
            let w = eta * eta;
            let dir = rays.dirs[k];
            c_o += (pose.p + dir * d) * w;
            wsum += w;
            hits += 1;
            intr = intr.max(eta);
            match p.safety {
                Safety::Sector => {
                    if fan.abs_wrapped[k] <= sector && d < fan.body[k] + p.stop_margin {
                        front_block = true;
                    }
                }
                Safety::Swept => {
                    let d = match solid {
                        Some(s) if p.swept_solid_only => s[k],
                        _ => d,
                    };
                    // A noisy ranger may read long: trust 3σ_r less.
                    let d = if p.robot_aware && robot.range_sigma > 0.0 && d < r {
                        (d - 3.0 * robot.range_sigma).max(0.0)
                    } else {
                        d
                    };
                    // The hit point at (d cos β, d sin β) in the body frame
                    // meets the disc swept along +x once it has advanced
                    // d cos β − √(R'² − (d sin β)²), R' = R + keep.
                    let (cb, sb) = (fan.cos_sin[k].x, fan.cos_sin[k].y);
                    let (ahead, lat, r) = (d * cb, (d * sb).abs(), radius + keep);
                    if ahead > 0.0 && lat < r {
                        advance = advance.min(ahead - (r * r - lat * lat).sqrt());
                    }
                }
            }
        }
    }
    let mut escape = None;
    let dir = if hits > 0 {
        c_o /= wsum;
        let nrm = normalize_or(pose.p - c_o, -heading);
        escape = Some(nrm);
        if mem.side == 0 {
            mem.side = if perp(nrm).dot(g) >= 0.0 { 1 } else { -1 };
        }
        mem.clear_time = 0.0;
        let t = perp(nrm) * mem.side as Real;
        let s_o = hits as Real / n as Real;
        let away = normalize_or(nrm + t * (p.kappa_t * (1.0 + s_o)), nrm);
        let lambda = (p.kappa_o * intr).min(1.0);
        // Option (ALGORITHM §3 "looked promising"): while in contact, drop
        // the part of the goal direction that opposes the committed tangent,
        // so a goal straight behind a wall cannot cancel the wall-following.
        let g = if p.drop_opposing_goal {
            normalize_or(g - t * g.dot(t).min(0.0), t)
        } else {
            g
        };
        normalize_or(g * (1.0 - lambda) + away * lambda, away)
    } else {
        mem.clear_time += dt;
        if mem.clear_time >= p.t_h {
            mem.side = 0;
        }
        g
    };

    // Steer point on the sensing ellipse in direction `dir`, and steer force.
    let beta = angle_of(dir) - pose.theta;
    let steer_point = pose.p + dir * robot.sense_radius(beta);
    let mut force = (steer_point - pose.p) * (p.k_s / robot.sense_a);
    if let Some(s) = shaping {
        force += s.extra_force(pose.p, steer_point, escape);
    }
    let mut e = wrap_angle(angle_of(force) - pose.theta);
    // Beyond ±3π/4 the turn is saturated (k_ω·3π/4 > ω_max for the default
    // gains) and one step of it can carry the error across ±π, flipping its
    // sign: the agent then turns left and right on alternate steps and never
    // comes round (measured: MDRRF-CC agents facing away from their goal
    // slots in the U-gap's goal room, still for 100 s). Keep the last turn's
    // direction there; the angle is the same, only the way round.
    if p.turn_hysteresis && e.abs() > 0.75 * PI && mem.turn != 0 && e.signum() as i8 != mem.turn {
        e -= e.signum() * 2.0 * PI;
    }
    let omega = (p.k_omega * e).clamp(-robot.omega_max, robot.omega_max);
    mem.turn = if omega > 0.0 {
        1
    } else if omega < 0.0 {
        -1
    } else {
        0
    };
    let v = if front_block {
        0.0
    } else {
        (v_a.min(p.k_v * ref_dist + ref_speed)).max(0.0) * e.cos().max(0.0) * (1.0 - p.c_i * intr)
    };
    // The swept rule's cap. A robot with an acceleration limit cannot stop
    // within one step: keep to the speed from which it can brake to rest
    // within the free advance. A robot whose speed errs by σ_v (relative)
    // may run up to 3σ_v faster than told: keep that much below the cap.
    let mut cap = advance.max(0.0) / dt;
    if p.robot_aware && robot.a_max > 0.0 && advance.is_finite() {
        cap = cap.min(braking_speed(advance.max(0.0), robot.a_max, dt));
    }
    if p.robot_aware && advance.is_finite() {
        cap /= 1.0 + 3.0 * robot.v_sigma_rel;
    }
    let v = v.min(cap);
    Command {
        v,
        omega,
        intrusion: intr,
        heading: None,
    }
}

/// The highest speed (m/s) from which a robot decelerating at `a_max`
/// (m/s², > 0), its speed changing once per step of `dt` s, comes to rest
/// within `distance` (m): braking from v covers about v·Δt/2 + v²/(2a), so
/// v = a·(√(Δt²/4 + 2·distance/a) − Δt/2).
pub fn braking_speed(distance: Real, a_max: Real, dt: Real) -> Real {
    a_max * ((0.25 * dt * dt + 2.0 * distance / a_max).sqrt() - 0.5 * dt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{PI, v2};

    #[test]
    fn braking_speed_stops_within_the_distance() {
        // Brake step by step from braking_speed(d): the distance covered
        // (v·Δt per step, v falling by a·Δt) stays within d + one step's
        // worth of rounding of the continuous bound.
        for (d, a, dt) in [(0.02, 0.5, 0.05), (0.005, 1.0, 0.05), (0.3, 0.2, 0.1)] {
            let mut v = braking_speed(d, a, dt);
            let mut run = 0.0;
            while v > 0.0 {
                run += v * dt;
                v = (v - a * dt).max(0.0);
            }
            assert!(run <= d * 1.0 + a * dt * dt, "{d} {a} {dt}: {run}");
            assert!(run >= 0.5 * d, "{d} {a} {dt}: {run}");
        }
        assert_eq!(braking_speed(0.0, 0.5, 0.05), 0.0);
    }

    fn free(robot: &RobotParams) -> Vec<Real> {
        (0..robot.rays)
            .map(|k| robot.sense_radius(robot.ray_angle(k)))
            .collect()
    }

    #[test]
    fn drives_toward_reference_without_obstacles() {
        let robot = RobotParams::default();
        let mut mem = AgentMemory::default();
        let pose = Pose::new(Vec2::ZERO, 0.0);
        let g = Guidance::Reference {
            p: v2(1.0, 0.0),
            v: Vec2::ZERO,
        };
        let c = plan(
            &pose,
            g,
            &free(&robot),
            None,
            &robot,
            &PlannerParams::default(),
            0.075,
            None,
            &mut mem,
            0.05,
        );
        assert!((c.v - 0.075).abs() < 1e-12);
        assert!(c.omega.abs() < 1e-12);
        // Reference to the left: turn left at the rate limit, move slower.
        let g = Guidance::Reference {
            p: v2(0.0, 1.0),
            v: Vec2::ZERO,
        };
        let c = plan(
            &pose,
            g,
            &free(&robot),
            None,
            &robot,
            &PlannerParams::default(),
            0.075,
            None,
            &mut mem,
            0.05,
        );
        assert_eq!(c.omega, robot.omega_max);
        assert!(c.v < 1e-9, "90° off: cos e = 0, got {}", c.v);
    }

    #[test]
    fn settles_on_a_still_reference_point() {
        let robot = RobotParams::default();
        let mut mem = AgentMemory::default();
        let pose = Pose::new(Vec2::ZERO, 0.0);
        let g = Guidance::Reference {
            p: v2(0.003, 0.0),
            v: Vec2::ZERO,
        };
        let c = plan(
            &pose,
            g,
            &free(&robot),
            None,
            &robot,
            &PlannerParams::default(),
            0.075,
            None,
            &mut mem,
            0.05,
        );
        assert_eq!((c.v, c.omega), (0.0, 0.0));
    }

    #[test]
    fn wall_ahead_turns_away_and_latches_side() {
        let robot = RobotParams::default();
        let pp = PlannerParams::default();
        let mut mem = AgentMemory::default();
        let pose = Pose::new(Vec2::ZERO, 0.0);
        // A wall at x = 0.06 across the front: rays within ±80° hit it.
        let dist: Vec<Real> = (0..robot.rays)
            .map(|k| {
                let b = robot.ray_angle(k);
                let r = robot.sense_radius(b);
                let c = b.cos();
                if c > 0.0 { (0.06 / c).min(r) } else { r }
            })
            .collect();
        // Goal slightly to the left beyond the wall.
        let g = Guidance::Reference {
            p: v2(2.0, 0.1),
            v: Vec2::ZERO,
        };
        let c = plan(
            &pose, g, &dist, None, &robot, &pp, 0.075, None, &mut mem, 0.05,
        );
        assert!(c.intrusion > 0.4);
        // Escape normal n = −x; t = s·R(90°)n must point to the goal's side (+y), so s = −1.
        assert_eq!(
            mem.side, -1,
            "goal on the left: follow the wall to the left"
        );
        assert!(c.omega > 0.0, "turns left, got {}", c.omega);
        // Clear for less than T_h keeps the side; longer releases it.
        let fd = free(&robot);
        for _ in 0..((pp.t_h / 0.05) as usize - 2) {
            plan(
                &pose, g, &fd, None, &robot, &pp, 0.075, None, &mut mem, 0.05,
            );
        }
        assert_eq!(mem.side, -1);
        for _ in 0..4 {
            plan(
                &pose, g, &fd, None, &robot, &pp, 0.075, None, &mut mem, 0.05,
            );
        }
        assert_eq!(mem.side, 0);
    }

    #[test]
    fn dropping_the_opposing_goal_part_keeps_following_the_wall() {
        let robot = RobotParams::default();
        let pose = Pose::new(Vec2::ZERO, 0.0);
        let dist: Vec<Real> = (0..robot.rays)
            .map(|k| {
                let b = robot.ray_angle(k);
                let c = b.cos();
                if c > 0.0 {
                    (0.10 / c).min(robot.sense_radius(b))
                } else {
                    robot.sense_radius(b)
                }
            })
            .collect();
        // The side was latched to the left (t = +y) at first contact; the goal
        // now lies behind the wall slightly to the right, opposing t.
        let g = Guidance::Reference {
            p: v2(2.0, -0.6),
            v: Vec2::ZERO,
        };
        let turn = |drop: bool| {
            let pp = PlannerParams {
                drop_opposing_goal: drop,
                ..PlannerParams::default()
            };
            let mut mem = AgentMemory {
                side: -1,
                ..AgentMemory::default()
            };
            plan(
                &pose, g, &dist, None, &robot, &pp, 0.075, None, &mut mem, 0.05,
            )
            .omega
        };
        let (plain, dropped) = (turn(false), turn(true));
        assert!(
            dropped > plain,
            "dropping the opposing part turns harder toward the latched side: {dropped} vs {plain}"
        );
    }

    #[test]
    fn close_front_hit_stops_forward_motion() {
        let robot = RobotParams::default();
        let mut mem = AgentMemory::default();
        let pose = Pose::new(Vec2::ZERO, 0.0);
        let mut dist = free(&robot);
        dist[0] = 0.03; // 3 cm ahead: closer than body (2.75 cm) + 1 cm
        let g = Guidance::Reference {
            p: v2(1.0, 0.0),
            v: Vec2::ZERO,
        };
        let c = plan(
            &pose,
            g,
            &dist,
            None,
            &robot,
            &PlannerParams::default(),
            0.075,
            None,
            &mut mem,
            0.05,
        );
        assert_eq!(c.v, 0.0);
        let mut dist = free(&robot);
        dist[robot.rays / 2] = 0.03; // same hit behind: keeps moving
        let c = plan(
            &pose,
            g,
            &dist,
            None,
            &robot,
            &PlannerParams::default(),
            0.075,
            None,
            &mut mem,
            0.05,
        );
        assert!(c.v > 0.0);
        let _ = PI;
    }

    /// Near ±π the last turn's direction is kept (no chatter across ±π);
    /// elsewhere, and with the option off, the shorter way is taken.
    #[test]
    fn saturated_turn_keeps_its_direction_near_pi() {
        let robot = RobotParams::default();
        let free = free(&robot);
        let omega = |target: Real, hysteresis: bool| {
            let pp = PlannerParams {
                turn_hysteresis: hysteresis,
                ..PlannerParams::default()
            };
            let mut mem = AgentMemory {
                turn: 1,
                ..AgentMemory::default()
            };
            let pose = Pose::new(Vec2::ZERO, 0.0);
            let g = Guidance::Reference {
                p: crate::math::unit(target),
                v: Vec2::ZERO,
            };
            let c = plan(
                &pose, g, &free, None, &robot, &pp, 0.075, None, &mut mem, 0.05,
            );
            (c.omega, mem.turn)
        };
        // Target 3.0 rad to the right (just past ±π from the left turn).
        assert_eq!(omega(-3.0, true), (robot.omega_max, 1));
        assert_eq!(omega(-3.0, false), (-robot.omega_max, -1));
        // 2.0 rad to the right is well inside ±3π/4: turn right.
        assert!(omega(-2.0, true).0 < 0.0);
    }

    /// A virtual-boundary hit ahead (in `dist`, not in `solid`) does not stop
    /// the agent under `swept_solid_only`; with it off, it does; a solid hit
    /// stops it either way.
    #[test]
    fn swept_rule_stops_for_solid_hits_only_when_asked() {
        let robot = RobotParams::default();
        let g = Guidance::Reference {
            p: v2(1.0, 0.0),
            v: Vec2::ZERO,
        };
        let mut dist = free(&robot);
        dist[0] = 0.03;
        let solid = free(&robot);
        let speed = |dist: &[Real], solid: &[Real], only: bool| {
            // Obstacle steering and slow-down off: only the safety rule acts.
            let pp = PlannerParams {
                swept_solid_only: only,
                kappa_o: 1e-9,
                c_i: 0.0,
                ..PlannerParams::default()
            };
            let mut mem = AgentMemory::default();
            let pose = Pose::new(Vec2::ZERO, 0.0);
            plan(
                &pose,
                g,
                dist,
                Some(solid),
                &robot,
                &pp,
                0.075,
                None,
                &mut mem,
                0.05,
            )
            .v
        };
        assert!(speed(&dist, &solid, true) > 0.0);
        assert_eq!(speed(&dist, &solid, false), 0.0);
        assert_eq!(speed(&dist, &dist, true), 0.0);
    }
}
