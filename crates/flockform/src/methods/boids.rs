//! Reynolds boids (C. W. Reynolds, "Flocks, herds and schools: a
//! distributed behavioral model", SIGGRAPH 1987) as a baseline group method
//! (project issue 4): each agent combines separation, alignment and cohesion
//! over the flockmates it perceives with seeking its own goal point, and
//! hands the result to the shared agent planner as a desired velocity
//! ([`Guidance::Velocity`]). Obstacles are left to the planner's range
//! sensing (the same sensing every method uses); boids adds no obstacle rule.
//!
//! # Rules
//!
//! Agent i at p_i with heading θ_i perceives flockmate j when
//! ‖p_j − p_i‖ ≤ r_n (`radius`) and the bearing of p_j relative to θ_i lies
//! within ±FOV/2 (`fov_deg`). Over that neighbourhood N_i (all terms m/s):
//!
//! - separation  v_s = v_a · Σ_{j∈N_i, ‖r_ij‖<d_s} (1 − ‖r_ij‖/d_s) · r̂_ij,
//!   r_ij = p_i − p_j (a linear ramp, full strength at contact);
//! - alignment   v_l = v_a · mean_{j∈N_i} ĥ_j (the mean heading of the
//!   perceived flockmates: Reynolds' "steer towards the average heading");
//! - cohesion    v_c = k_c · (c_i − p_i), c_i the centroid of N_i;
//! - goal        v_g = min(v_a, k_a·‖g_i − p_i‖) · (g_i − p_i)/‖g_i − p_i‖.
//!
//! The desired velocity is
//! v_i = w_g v_g + f_i (w_s v_s + w_l v_l + w_c v_c),
//! f_i = min(1, ‖g_i − p_i‖ / r_f), clipped to ‖v_i‖ ≤ v_a. The fade f_i makes
//! the flocking terms vanish linearly at the goal, so the goal term (also
//! linear there) wins and the desired velocity goes to zero on the goal.
//! Within `stop_radius` of its goal an agent parks: it holds its position
//! (a still reference point at itself, which the planner answers with
//! v = ω = 0) until it leaves its goal circle.

use super::{GroupContext, GroupMethod, GroupSample, OwnGoals};
use crate::math::{Aabb, Pose, Real, Vec2, angle_of, normalize_or, wrap_angle};
use crate::planner::Guidance;
use crate::spatial::{Scratch, for_each_agent, group_neighbours};

crate::declare_params! {
    /// Boids parameters (`[method.boids]`).
    #[serde(deny_unknown_fields, default)]
    pub struct BoidsParams {
        /// Neighbourhood radius r_n.
        radius: Real = 0.5, unit "m", gt 0, le 10;
        /// Field of view (centred on the heading).
        fov_deg: Real = 270.0, unit "deg", gt 0, le 360;
        /// Separation distance d_s: flockmates closer than this push apart.
        separation_distance: Real = 0.2, unit "m", gt 0, le 10;
        /// Separation weight w_s.
        w_separation: Real = 1.0, unit "1", ge 0, le 10;
        /// Alignment weight w_l.
        w_alignment: Real = 0.3, unit "1", ge 0, le 10;
        /// Cohesion weight w_c.
        w_cohesion: Real = 0.3, unit "1", ge 0, le 10;
        /// Cohesion gain k_c.
        k_cohesion: Real = 0.5, unit "1/s", gt 0, le 10;
        /// Goal weight w_g.
        w_goal: Real = 1.0, unit "1", gt 0, le 10;
        /// Goal approach gain k_a (goal speed ≤ k_a · distance).
        approach_gain: Real = 0.5, unit "1/s", gt 0, le 10;
        /// Fade radius r_f: the flocking terms scale by min(1, distance to goal / r_f).
        fade_radius: Real = 0.5, unit "m", gt 0, le 100;
        /// Park within this distance of the goal point.
        stop_radius: Real = 0.02, unit "m", gt 0, le 1;
    }
}

/// The three flocking terms of one agent (m/s, unweighted).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rules {
    /// Separation v_s.
    pub separation: Vec2,
    /// Alignment v_l.
    pub alignment: Vec2,
    /// Cohesion v_c.
    pub cohesion: Vec2,
    /// Number of perceived flockmates.
    pub count: usize,
}

/// Whether agent `me` perceives a flockmate at `other` (radius and field of view).
pub fn perceives(me: &Pose, other: Vec2, p: &BoidsParams) -> bool {
    let r = other - me.p;
    let d = r.length();
    if d > p.radius || d < 1e-12 {
        return false;
    }
    p.fov_deg >= 360.0 || wrap_angle(angle_of(r) - me.theta).abs() <= 0.5 * p.fov_deg.to_radians()
}

/// The flocking terms of agent `me` over the candidate flockmates `others`
/// (poses; those it does not perceive are skipped), for agent speed `v_a`.
pub fn rules(
    me: &Pose,
    others: impl IntoIterator<Item = Pose>,
    p: &BoidsParams,
    v_a: Real,
) -> Rules {
    let mut out = Rules::default();
    let (mut centroid, mut heading) = (Vec2::ZERO, Vec2::ZERO);
    for o in others {
        if !perceives(me, o.p, p) {
            continue;
        }
        out.count += 1;
        let r = me.p - o.p;
        let d = r.length();
        if d < p.separation_distance {
            out.separation += r / d * (v_a * (1.0 - d / p.separation_distance));
        }
        heading += o.heading();
        centroid += o.p;
    }
    if out.count > 0 {
        let n = out.count as Real;
        out.alignment = heading / n * v_a;
        out.cohesion = (centroid / n - me.p) * p.k_cohesion;
    }
    out
}

/// Boids over a group of agents, each seeking its own goal point.
#[derive(Clone, Debug)]
pub struct Boids {
    params: BoidsParams,
    own: OwnGoals,
    v_a: Real,
    /// Neighbour lists, one per chunk of agents (scratch).
    near: Scratch<Vec<Vec<u32>>>,
}

impl Boids {
    /// Boids for agents with goal points `goals` (m), goal circles of
    /// `goal_radius` m, and agent speed `v_a` m/s.
    pub fn new(params: BoidsParams, goals: Vec<Vec2>, goal_radius: Real, v_a: Real) -> Self {
        Self {
            own: OwnGoals::new(goals, goal_radius, params.stop_radius),
            params,
            v_a,
            near: Scratch::default(),
        }
    }
    /// The desired velocity of an agent `dist_goal` m from its goal in
    /// direction `to_goal` (unit), with flocking terms `r` (m/s).
    pub fn desired(&self, to_goal: Vec2, dist_goal: Real, r: &Rules) -> Vec2 {
        let p = &self.params;
        let v_g = to_goal * self.v_a.min(p.approach_gain * dist_goal);
        let fade = (dist_goal / p.fade_radius).min(1.0);
        let flock =
            r.separation * p.w_separation + r.alignment * p.w_alignment + r.cohesion * p.w_cohesion;
        let v = v_g * p.w_goal + flock * fade;
        let s = v.length();
        if s > self.v_a { v * (self.v_a / s) } else { v }
    }
}

impl GroupMethod for Boids {
    fn clone_box(&self) -> Box<dyn GroupMethod> {
        Box::new(self.clone())
    }
    fn name(&self) -> &'static str {
        "boids"
    }
    fn agent_speed(&self) -> Real {
        self.v_a
    }
    fn update(&mut self, ctx: &GroupContext<'_>, guidance: &mut [Guidance]) {
        let poses = ctx.poses;
        self.own.update(poses);
        // Per agent (in parallel above the threshold): flockmates from the
        // step's shared agent index, in ascending id order.
        let mut near = std::mem::take(&mut self.near.0);
        let this = &*self;
        for_each_agent(guidance, &mut near, ctx.parallel, |i, g, near| {
            let me = poses[i];
            if this.own.parked[i] {
                *g = Guidance::Reference {
                    p: me.p,
                    v: Vec2::ZERO,
                };
                return;
            }
            let area = Aabb::around(me.p, this.params.radius);
            group_neighbours(ctx.index, area, ctx.first, poses.len(), i, near);
            let others = near.iter().map(|&j| poses[j as usize]);
            let r = rules(&me, others, &this.params, this.v_a);
            // With route guidance the goal term seeks the agent's look-ahead
            // point on the group's route until the route's end is near.
            let goal = this.own.goals[i];
            let seek = ctx.guide.map_or(goal, |guide| guide.aim_for(me.p, goal));
            let to_seek = seek - me.p;
            *g = Guidance::Velocity(this.desired(
                normalize_or(to_seek, Vec2::ZERO),
                to_seek.length(),
                &r,
            ));
        });
        self.near.0 = near;
    }
    fn settled(&self) -> bool {
        self.own.settled()
    }
    fn sample(&self, out: &mut GroupSample) {
        self.own.sample(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{PI, v2};

    const VA: Real = 0.075;

    fn only(sep: Real, ali: Real, coh: Real) -> BoidsParams {
        BoidsParams {
            w_separation: sep,
            w_alignment: ali,
            w_cohesion: coh,
            ..BoidsParams::default()
        }
    }

    #[test]
    fn separation_pushes_apart() {
        let p = BoidsParams::default();
        let me = Pose::new(Vec2::ZERO, 0.0);
        // A flockmate 0.1 m ahead-left: the push points away from it.
        let o = Pose::new(v2(0.08, 0.06), 0.0);
        let r = rules(&me, [o], &p, VA);
        assert_eq!(r.count, 1);
        assert!(r.separation.dot(o.p) < 0.0, "{:?}", r.separation);
        assert!(r.separation.perp_dot(-o.p).abs() < 1e-12, "along the line");
        // Half the separation distance: half strength.
        assert!((r.separation.length() - 0.5 * VA).abs() < 1e-12);
        // Beyond the separation distance: no push.
        let far = Pose::new(v2(0.3, 0.0), 0.0);
        assert_eq!(rules(&me, [far], &p, VA).separation, Vec2::ZERO);
        // Two agents push each other equally and oppositely.
        let o_facing = Pose::new(o.p, angle_of(-o.p)); // me is in o's view
        let a = rules(&o_facing, [me], &p, VA).separation;
        let b = rules(&me, [o], &p, VA).separation;
        assert!((a + b).length() < 1e-12);
    }

    #[test]
    fn alignment_matches_a_neighbours_heading() {
        let p = only(0.0, 1.0, 0.0);
        let b = Boids::new(p.clone(), vec![v2(100.0, 0.0)], 0.05, VA);
        let me = Pose::new(Vec2::ZERO, 0.0);
        let o = Pose::new(v2(0.3, 0.1), 0.7);
        let r = rules(&me, [o], &p, VA);
        assert!((angle_of(r.alignment) - 0.7).abs() < 1e-12);
        assert!((r.alignment.length() - VA).abs() < 1e-12);
        // Without the goal term the desired velocity is the neighbour's heading.
        let mut b0 = b.clone();
        b0.params.w_goal = 0.0;
        let v = b0.desired(v2(1.0, 0.0), 100.0, &r);
        assert!((angle_of(v) - 0.7).abs() < 1e-12);
        // Two neighbours: the mean heading.
        let o2 = Pose::new(v2(0.3, -0.1), -0.3);
        let r = rules(&me, [o, o2], &p, VA);
        assert!((angle_of(r.alignment) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn cohesion_points_to_the_centroid() {
        let p = only(0.0, 0.0, 1.0);
        let me = Pose::new(v2(0.0, 0.0), 0.0);
        let others = [
            Pose::new(v2(0.3, 0.3), 0.0),
            Pose::new(v2(0.3, -0.1), 0.0),
            Pose::new(v2(0.0, 0.4), 0.0),
        ];
        let r = rules(&me, others, &p, VA);
        assert_eq!(r.count, 3);
        let c = v2(0.2, 0.2);
        assert!((r.cohesion - c * p.k_cohesion).length() < 1e-12);
    }

    #[test]
    fn perception_respects_radius_and_field_of_view() {
        let p = BoidsParams::default(); // 0.5 m, 270°
        let me = Pose::new(Vec2::ZERO, 0.0);
        assert!(perceives(&me, v2(0.4, 0.0), &p));
        assert!(!perceives(&me, v2(0.6, 0.0), &p), "beyond the radius");
        assert!(perceives(&me, v2(0.0, 0.3), &p), "beside: in view");
        assert!(
            !perceives(&me, v2(-0.3, 0.0), &p),
            "straight behind: blind spot"
        );
        let behind = Pose::new(v2(-0.1, 0.0), 0.0);
        assert_eq!(rules(&me, [behind], &p, VA).count, 0);
        let all_round = BoidsParams {
            fov_deg: 360.0,
            ..p
        };
        assert!(perceives(&me, v2(-0.3, 0.0), &all_round));
        let _ = PI;
    }

    #[test]
    fn desired_velocity_is_limited_and_vanishes_at_the_goal() {
        let b = Boids::new(BoidsParams::default(), vec![Vec2::ZERO], 0.05, VA);
        let crowd = Rules {
            separation: v2(0.2, 0.0),
            alignment: v2(0.0, 0.075),
            cohesion: v2(0.1, 0.1),
            count: 3,
        };
        let v = b.desired(v2(1.0, 0.0), 5.0, &crowd);
        assert!((v.length() - VA).abs() < 1e-12, "clipped to v_a");
        // Shrinking distance: speed shrinks linearly to zero.
        let v1 = b.desired(v2(1.0, 0.0), 0.01, &crowd).length();
        let v2_ = b.desired(v2(1.0, 0.0), 0.005, &crowd).length();
        assert!(v1 < 0.01 && (v1 / v2_ - 2.0).abs() < 1e-9);
        assert_eq!(b.desired(v2(1.0, 0.0), 0.0, &crowd), Vec2::ZERO);
    }
}
