//! MDRRF: the Mobile Dynamically Reconfigurable Reference Frame formation
//! (paper §IV; ALGORITHM §3–§5), in two flavours selected by
//! [`BoundaryMode`]: `mdrrf-cc` (cardinal cubic spline boundary, eqs. 5–6)
//! and `mdrrf-ls` (two least-squares quartics, eqs. 7–11).
//!
//! Each step: the 8 range sensors read the world from p_cm; the control
//! nodes morph (eqs. 1–4, [`morph_step`]); the formation — a virtual
//! unicycle (p_cm, ψ) — steers away from what its sensors see, with a
//! latched side for concave obstacles dead ahead; a boundary is fitted
//! through the nodes; and the mobile reference frame (§IV-C) puts each
//! agent's reference point on pivot lines that end on that boundary.

use super::drive::{DriveParams, turn_rate};
use super::meeting::{Avoidance, MeetParams, avoid};
use super::{BoundaryKind, FramePilot, GroupContext, GroupMethod, GroupSample};
use crate::formation::{
    BoundParams, LsBoundary, MorphParams, PolylineBoundary, SplineExit, SplineParams,
    bounding_force, morph_step, nominal_nodes, pivot_counts, reference_points, sensor_reach,
    spline_exit, spline_points,
};
use crate::geometry::{Polygon, point_in_polygon};
use crate::math::{Pose, Real, Vec2, angle_of, normalize_or, perp, rotate, wrap_angle};
use crate::planner::{Guidance, Shaping};
use crate::rng::{gaussian_at, unit_at};
use crate::world::{Candidates, World};

/// Which boundary the formation fits through its control nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundaryMode {
    /// Closed cardinal cubic spline, eq. (5), with the bounding force, eq. (6).
    Spline,
    /// Two ridge-regression quartics, eqs. (7)–(11), as a virtual obstacle.
    LsFit,
}

crate::declare_params! {
    /// Every constant of the method (`[method.mdrrf]` in scenario files).
    #[serde(deny_unknown_fields, default)]
    pub struct MdrrfParams {
        /// Morphing: k_C, e, margin, floor, sensor reach, caps, relaxation.
        @table morph: MorphParams = MorphParams::default();
        /// Spline tension τ and points per knot pair.
        @table spline: SplineParams = SplineParams::default();
        /// Bounding force δL, L_min, K_r (eq. 6).
        @table bound: BoundParams = BoundParams::default();
        /// Ridge parameter ε of eq. (11) (normalised coordinates).
        eps: Real = 0.01, unit "1", gt 0, le 1;
        /// Obstacle steering gain k_f.
        k_f: Real = 1.0, unit "1", ge 0, le 10;
        /// Obstacle steering gain for walls while the formation follows a
        /// route (route guidance; our addition, docs/HISTORY.md §18). The
        /// route is planned on the map and keeps clear of its walls, so their
        /// repulsion only corrects it; at k_f it pulled the frame off the
        /// route's line and into turns that the turning cap pays for in speed.
        /// Other groups' robots, which the route does not know, keep k_f.
        /// Without a route (the paper's mode) walls steer with k_f. Unset, it
        /// is 0.25 for `mdrrf-ls` and k_f for `mdrrf-cc`, whose slower agents
        /// (v_a 0.075 m/s) lose the faster frame at the U-gap's cup with 0.25
        /// (HISTORY §18).
        k_f_route: Option<Real> = None => "0.25 for mdrrf-ls; k_f (1.0) for mdrrf-cc",
            unit "1", ge 0, le 10;
        /// Trail following (route guidance; our addition, docs/HISTORY.md
        /// §19): the frame records its centre every `trail_spacing` m over
        /// the last `trail_length` m of its path, and an agent whose body
        /// cannot drive straight to its reference point without meeting a
        /// wall, if that wall is a pocket (`trail_pocket_angle`; beside a
        /// post it keeps its point), heads instead for the newest point of
        /// that path it can drive
        /// straight to (the frame's centre first; failing every point, the
        /// newest its centre line reaches): a point the frame itself reached
        /// without crossing a wall. Other robots do not count. Without
        /// it such an agent goes round the wall on its own and can enter a
        /// concave pocket (the U-gap's cup) and stay there while the frame
        /// moves on. 0 switches it off. Without a route (the paper's mode)
        /// it is not used.
        trail_length: Real = 6.0, unit "m", ge 0.5, le 100, or 0;
        /// Spacing of the frame's trail points (`trail_length`), m.
        trail_spacing: Real = 0.1, unit "m", gt 0, le 2;
        /// Trail following only out of pockets (docs/HISTORY.md §19.6): a
        /// cut-off agent follows the trail only if two rays turned by
        /// ± this angle from the direction to its reference point both meet
        /// a wall within max(distance to the point, `trail_pocket_reach`),
        /// as in the U-gap's cup; beside a post or a convex corner one ray
        /// passes, and the agent keeps its point (the planner goes round).
        /// 0 switches the test off (every cut-off agent follows the trail).
        trail_pocket_angle: Real = 60.0, unit "deg", gt 0, lt 180, or 0;
        /// Shortest length of the pocket test's rays
        /// (`trail_pocket_angle`), m.
        trail_pocket_reach: Real = 1.0, unit "m", ge 0, le 10;
        /// Slowest fraction of v_f when the front sensor is blocked.
        front_slow_min: Real = 0.3, unit "1", gt 0, le 1;
        /// Speed fraction of v_f while the formation is pinched.
        pinch_speed: Real = 0.3, unit "1", gt 0, le 1;
        /// Concave-obstacle trigger c_lm (fires when ĝ·dir < c_lm).
        c_lm: Real = 0.5, unit "1", ge -1, le 1;
        /// Side latch hold after the front clears T_hf.
        t_hf: Real = 4.0, unit "s", ge 0, le 60;
        /// Tangential gain while latched κ_tf.
        kappa_tf: Real = 1.5, unit "1", ge 0, le 10;
        /// Smoothing time of the front reading τ_f.
        tau_f: Real = 2.0, unit "s", gt 0, le 60;
        /// Lateral shift gain k_lat.
        k_lat: Real = 1.5, unit "1", ge 0, le 10;
        /// Latched slow-down gain k_fs.
        k_fs: Real = 3.0, unit "1", ge 0, le 20;
        /// No lateral shift within this distance of the goal.
        no_shift_radius: Real = 0.3, unit "m", ge 0, le 100;
        /// Deprecated: write the guide path as `[guidance] waypoints`. Still
        /// read, with a warning, when `[guidance] waypoints` is not set
        /// (setting both is an error): waypoints [x, y] (m) the formation
        /// heads for in order before the goal. Default none (the paper's
        /// goal-direction mode).
        waypoints: Vec<[Real; 2]> = Vec::new();
        /// A waypoint counts as passed within this distance.
        waypoint_radius: Real = 0.5, unit "m", gt 0, le 100;
        /// Ground-speed limit of the reference points (ALGORITHM §5, "General
        /// rule"), in units of the agent speed v_a: a reference point moves at
        /// most `ref_speed_cap`·v_a·dt per step, unless the limited point would
        /// lie outside the boundary. 0 switches the limit off.
        ref_speed_cap: Real = 1.0, unit "1", ge 0.5, le 10, or 0;
        /// Hand-over radius R_h of the reference points to the goal layout
        /// (our addition to ALGORITHM §5): once the frame's centre is within
        /// R_h of the goal (and any waypoints are passed), each agent's
        /// reference point is blended from its pivot-line point toward the
        /// agent's own goal point (the same agent-to-point assignment as the
        /// goal layout), with weight w = s²(3 − 2s), s = 1 − d/R_h (d the
        /// frame's distance to the goal; w = 1 once the frame has settled).
        /// While w > 0 the boundary no longer binds (no LS virtual obstacle,
        /// no CC bounding force) and the blended points keep the ground-speed
        /// limit `ref_speed_cap`. 0 switches the hand-over off (the paper:
        /// agents end on the frame's points, which only approximately match
        /// the goal layout).
        handover_radius: Real = 0.5, unit "m", ge 0.05, le 10, or 0;
        /// Whether the 8 formation sensors also see other groups' robots (as
        /// bodies, like the agents' rays do), so that formations meeting each
        /// other morph and steer around each other (our addition: ALGORITHM §3
        /// has one formation and walls only). The formation's own robots are
        /// never sensed. No effect with one group. Default true.
        sense_other_groups: bool = true;
        /// Formations that see formations: the group-level avoidance layer
        /// between formation frames (keep right head-on, priority at
        /// crossings and merges; ALGORITHM §10, `methods::meeting`).
        @table meet: MeetParams = MeetParams::default();
        /// With range dropout (`robot.range_dropout` > 0): a formation sensor
        /// that had a hit and reads nothing keeps its last hit for up to this
        /// long, as a robot that knows its sensor drops out would (our
        /// addition, like `planner.robot_aware`). No effect without dropout
        /// (measured in docs/HISTORY.md §16.3).
        dropout_hold: Real = 0.15, unit "s", ge 0, le 5;
    }
}

/// Default wall gain of `mdrrf-ls` along a route
/// ([`MdrrfParams::k_f_route`] unset; docs/HISTORY.md §18).
pub const K_F_ROUTE_LS: Real = 0.25;

/// The fitted boundary in world coordinates.
#[derive(Clone, Debug)]
enum Fitted {
    Spline { border: Vec<Vec2>, polygon: Polygon },
    Ls(LsBoundary),
}

/// Latched side of the concave-obstacle rule.
#[derive(Clone, Copy, Debug, Default)]
struct Latch {
    active: bool,
    /// ℓ = s·R(90°)ψ̂ fixed at firing.
    ell: Vec2,
    clear_time: Real,
}

/// Longest band (m) [`Mdrrf::band_clear`] tests with one box query; longer
/// ones walk the grid along each line (the same answers, fewer cells).
const BAND_QUERY_MAX: Real = 2.0;

/// An MDRRF formation.
#[derive(Clone, Debug)]
pub struct Mdrrf {
    mode: BoundaryMode,
    p: MdrrfParams,
    drive: DriveParams,
    v_f: Real,
    v_a: Real,
    frame: Pose,
    goal: Pose,
    nominal: [Vec2; 8],
    /// Unit directions of the nominal nodes in the body frame (the sensor
    /// rays' directions before the frame's rotation).
    unit_nominal: [Vec2; 8],
    reach: [Real; 8],
    nodes: [Vec2; 8],
    readings: [Option<Real>; 8],
    /// Last hit of each sensor and how long it has been held, s (dropout hold).
    last_hit: [Option<Real>; 8],
    held_for: [Real; 8],
    obstructed: [bool; 8],
    /// Whether each sensor's ray hit another group's robot before any wall.
    robot_hit: [bool; 8],
    area_ratio: Real,
    pinched: bool,
    front_smooth: Real,
    latch: Latch,
    counts: Vec<usize>,
    fitted: Fitted,
    refs: Vec<Vec2>,
    prev_refs: Vec<Vec2>,
    /// The guide path, m (world; [`Mdrrf::with_waypoints`]).
    waypoints: Vec<Vec2>,
    waypoint: usize,
    settled: bool,
    /// Each agent's goal point, m (world; empty: no hand-over).
    goals: Vec<Vec2>,
    /// Hand-over weight w ∈ [0, 1] of this step (0: the frame's points).
    handover: Real,
    /// The frame's recent centres, oldest first, m (trail following, route
    /// guidance only).
    trail: std::collections::VecDeque<Vec2>,
    /// Scratch of the sensor ray casts.
    cand: crate::spatial::Scratch<Candidates>,
    /// Scratch of the other-robot query.
    near: crate::spatial::Scratch<Vec<u32>>,
    /// Scratch of the avoidance layer: the groups near the frame.
    near_groups: crate::spatial::Scratch<Vec<u32>>,
    /// The external pilot flying the frame, if any ([`FramePilot`]).
    pilot: Option<FramePilot>,
    /// The scenario's nominal nodes (a pilot's `scale` multiplies them).
    base_nominal: [Vec2; 8],
}

impl Mdrrf {
    /// A formation of `n` agents with nominal semi-axes `a_f`, `b_f` (m),
    /// starting at `start`, heading for `goal`, at formation speed `v_f` and
    /// agent speed `v_a` (m/s).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mode: BoundaryMode,
        n: usize,
        a_f: Real,
        b_f: Real,
        start: Pose,
        goal: Pose,
        v_f: Real,
        v_a: Real,
        drive: DriveParams,
        p: MdrrfParams,
    ) -> Self {
        let nominal = nominal_nodes(a_f, b_f);
        let reach = sensor_reach(&nominal, p.morph.reach_frac);
        let mut m = Self {
            mode,
            drive,
            v_f,
            v_a,
            frame: start,
            goal,
            nominal,
            unit_nominal: nominal.map(|q| normalize_or(q, Vec2::X)),
            reach,
            nodes: nominal,
            readings: [None; 8],
            last_hit: [None; 8],
            held_for: [0.0; 8],
            obstructed: [false; 8],
            robot_hit: [false; 8],
            area_ratio: 1.0,
            pinched: false,
            front_smooth: 0.0,
            latch: Latch::default(),
            counts: pivot_counts(n, a_f, b_f),
            fitted: Fitted::Ls(LsBoundary::fit(&nominal, p.eps)),
            refs: Vec::with_capacity(n),
            prev_refs: Vec::with_capacity(n),
            waypoints: p.waypoints.iter().map(|w| Vec2::new(w[0], w[1])).collect(),
            waypoint: 0,
            settled: false,
            goals: Vec::new(),
            handover: 0.0,
            trail: std::collections::VecDeque::new(),
            cand: crate::spatial::Scratch::default(),
            near: crate::spatial::Scratch::default(),
            near_groups: crate::spatial::Scratch::default(),
            pilot: None,
            base_nominal: nominal,
            p,
        };
        m.fit_boundary();
        m.place_refs();
        m.prev_refs.clone_from(&m.refs);
        m
    }

    /// Gives the formation its agents' goal points (m, world; one per
    /// agent, in agent order: the goal layout placed at the goal pose), for
    /// the hand-over of [`MdrrfParams::handover_radius`]. Without them (or
    /// with a different count) there is no hand-over.
    pub fn with_goals(mut self, goals: Vec<Vec2>) -> Self {
        self.goals = goals;
        self
    }

    /// Gives the formation its guide path: waypoints [x, y] (m, world) it
    /// heads for in order before the goal without route guidance (a
    /// scenario's `[guidance] waypoints`), replacing the parameters'
    /// [`MdrrfParams::waypoints`].
    pub fn with_waypoints(mut self, waypoints: &[[Real; 2]]) -> Self {
        self.waypoints = waypoints.iter().map(|w| Vec2::new(w[0], w[1])).collect();
        self
    }

    /// The hand-over weight w of [`MdrrfParams::handover_radius`] for the
    /// frame's current pose.
    fn handover_weight(&self) -> Real {
        let r_h = self.p.handover_radius;
        if r_h <= 0.0 || self.goals.len() != self.refs.len() {
            return 0.0;
        }
        if self.settled {
            return 1.0;
        }
        if self.waypoint < self.waypoints.len() {
            return 0.0;
        }
        let d = (self.goal.p - self.frame.p).length();
        let s = (1.0 - d / r_h).clamp(0.0, 1.0);
        s * s * (3.0 - 2.0 * s)
    }

    /// The hand-over weight of the last step (0: the boundary binds).
    pub fn handover(&self) -> Real {
        self.handover
    }

    fn world_nodes(&self) -> [Vec2; 8] {
        std::array::from_fn(|i| self.frame.to_world(self.nodes[i]))
    }

    /// Refits the boundary through the current nodes (world frame). The
    /// spline's point buffers are reused from step to step.
    fn fit_boundary(&mut self) {
        let nodes = self.world_nodes();
        match (self.mode, &mut self.fitted) {
            (BoundaryMode::LsFit, fitted) => {
                *fitted = Fitted::Ls(LsBoundary::fit(&nodes, self.p.eps))
            }
            (BoundaryMode::Spline, Fitted::Spline { border, polygon }) => {
                spline_points(&nodes, &self.p.spline, border);
                polygon.pts.clone_from(border);
            }
            (BoundaryMode::Spline, fitted) => {
                let mut border = Vec::new();
                spline_points(&nodes, &self.p.spline, &mut border);
                let polygon = Polygon {
                    pts: border.clone(),
                };
                *fitted = Fitted::Spline { border, polygon };
            }
        }
    }

    fn inside(&self, q: Vec2) -> bool {
        match &self.fitted {
            Fitted::Ls(ls) => ls.classify(q) < 0.0,
            Fitted::Spline { polygon, .. } => point_in_polygon(q, polygon),
        }
    }

    /// Reference points on pivot lines ending on the current boundary
    /// (§IV-C), each pulled toward p_cm if it would fall outside (the LS
    /// fit cannot follow a front node pulled in behind its neighbours, §4.2).
    fn place_refs(&mut self) {
        let nodes = self.world_nodes();
        let (front, rear, center) = (nodes[0], nodes[4], self.frame.p);
        let mut out = std::mem::take(&mut self.refs);
        match &self.fitted {
            Fitted::Ls(ls) => reference_points(front, center, rear, &self.counts, ls, &mut out),
            Fitted::Spline { border, .. } => reference_points(
                front,
                center,
                rear,
                &self.counts,
                &PolylineBoundary(border),
                &mut out,
            ),
        }
        for q in out.iter_mut() {
            let mut k = 0;
            while !self.inside(*q) && k < 30 {
                *q = center + (*q - center) * 0.9;
                k += 1;
            }
        }
        self.refs = out;
    }

    /// The 8 sensor readings from p_cm along each node's ray: walls, and
    /// with [`MdrrfParams::sense_other_groups`] other groups' robots (never
    /// the formation's own agents), with the robot's range noise
    /// (`robot.range_sigma`, `robot.range_dropout`) drawn from the step's
    /// counter-based noise key. The frame's rotation is computed once for
    /// all 8 rays. (One world query for the box holding all 8 rays gives the
    /// same readings but tests more edges per ray: slower in the tunnel.)
    #[allow(clippy::needless_range_loop)] // sensors are indexed 0..8 across several arrays
    fn sense(&mut self, ctx: &GroupContext<'_>) {
        let dirs = self.sensor_dirs();
        for i in 0..8 {
            self.readings[i] = ctx
                .world
                .ray_cast_with(&mut self.cand, self.frame.p, dirs[i], self.reach[i])
                .filter(|&d| d < self.reach[i]);
        }
        let walls = self.readings;
        if self.p.sense_other_groups
            && let Some(others) = &ctx.others
        {
            others.lower_hits(
                self.frame.p,
                &dirs,
                &self.reach,
                &mut self.readings,
                &mut self.near,
            );
        }
        // A reading the other robots lowered is a robot, not a wall.
        for i in 0..8 {
            self.robot_hit[i] = self.readings[i] != walls[i];
        }
        // The robot's range noise (σ_r, dropout), as on the agents' rays.
        if ctx.robot.range_noisy() {
            let [seed, step, group] = ctx.noise_key;
            for i in 0..8 {
                if let Some(d) = self.readings[i] {
                    let n = gaussian_at(&[seed, step, group, i as u64]);
                    let u = unit_at(&[seed, step, group, i as u64, 2]);
                    let noisy = ctx.robot.noisy_range(d, self.reach[i], n, u);
                    self.readings[i] = (noisy < self.reach[i]).then_some(noisy);
                }
            }
        }
        // Dropout hold: a lost hit is taken for a dropout for a while.
        let hold = if ctx.robot.range_dropout > 0.0 {
            self.p.dropout_hold
        } else {
            0.0
        };
        for i in 0..8 {
            match (self.readings[i], self.last_hit[i]) {
                (Some(_), _) => {
                    self.last_hit[i] = self.readings[i];
                    self.held_for[i] = 0.0;
                }
                (None, Some(d)) if self.held_for[i] + ctx.dt <= hold + 1e-9 => {
                    self.readings[i] = Some(d);
                    self.held_for[i] += ctx.dt;
                }
                (None, _) => self.last_hit[i] = None,
            }
        }
    }

    /// The sensor rays' world directions: the nominal nodes' directions
    /// rotated by the frame's heading, the same arithmetic as [`rotate`]
    /// with one `sin_cos` for all 8.
    fn sensor_dirs(&self) -> [Vec2; 8] {
        let (s, c) = self.frame.theta.sin_cos();
        self.unit_nominal
            .map(|v| Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y))
    }

    /// Largest reference-point offset from p_cm, m (ρ of the turning cap).
    fn rho(&self) -> Real {
        self.refs
            .iter()
            .map(|r| (*r - self.frame.p).length())
            .fold(0.0, Real::max)
    }

    fn target(&mut self) -> Vec2 {
        while self.waypoint < self.waypoints.len() {
            let w = self.waypoints[self.waypoint];
            if (w - self.frame.p).length() > self.p.waypoint_radius {
                return w;
            }
            self.waypoint += 1;
        }
        self.goal.p
    }

    /// The group-level avoidance layer's request this step (ALGORITHM §10):
    /// the other formations with an agent within `meet.range` of the
    /// frame's centre, against the unit direction to the aim (or the goal).
    /// `None` with one group, in the sensing-only mode, or without a
    /// conflict.
    fn avoidance(&mut self, ctx: &GroupContext<'_>) -> Option<Avoidance> {
        let m = &self.p.meet;
        let others = ctx
            .others
            .as_ref()
            .filter(|o| m.see_formations && !o.formations.is_empty())?;
        let own = others.bodies.group_of[others.own.start] as usize;
        let near: &mut Vec<u32> = &mut self.near;
        others
            .index
            .near(crate::math::Aabb::around(self.frame.p, m.range), near);
        let groups: &mut Vec<u32> = &mut self.near_groups;
        groups.clear();
        groups.extend(
            near.iter()
                .filter(|&&j| (others.poses[j as usize].p - self.frame.p).length() <= m.range)
                .map(|&j| others.bodies.group_of[j as usize])
                .filter(|&g| g as usize != own),
        );
        if groups.is_empty() {
            return None;
        }
        groups.sort_unstable();
        groups.dedup();
        let target = ctx.aim.unwrap_or(self.goal.p);
        let desired = normalize_or(target - self.frame.p, self.frame.heading());
        avoid(own, desired, self.v_f, others.formations, groups, m)
    }

    /// Moves the virtual unicycle one step (ALGORITHM §3 "Formation steering").
    #[allow(clippy::needless_range_loop)] // sensors are indexed 0..8 across several arrays
    fn steer(&mut self, dt: Real, aim: Option<Vec2>, avoidance: Option<Avoidance>) {
        // With route guidance the look-ahead point replaces the goal (and
        // the waypoints, which the route already passes through).
        let (target, waypoints_done) = match aim {
            Some(q) => (q, true),
            None => {
                let t = self.target();
                (t, self.waypoint >= self.waypoints.len())
            }
        };
        let p = &self.p;
        let psi_hat = self.frame.heading();
        let to_goal = self.goal.p - self.frame.p;
        let dist_goal = to_goal.length();
        let rho = self.rho();
        // Final approach: translate straight onto the goal while turning to its heading.
        if dist_goal < self.drive.align_radius && waypoints_done {
            let psi_rate = turn_rate(self.frame.theta, self.goal.theta, &self.drive);
            if dist_goal <= self.drive.stop_radius {
                self.frame.p = self.goal.p;
                if wrap_angle(self.goal.theta - self.frame.theta).abs() < 1e-3 {
                    self.frame.theta = self.goal.theta;
                    self.settled = true;
                    return;
                }
            } else {
                let cap = (0.95 * self.v_a - psi_rate.abs() * rho).max(0.0);
                let v = self
                    .v_f
                    .min(self.drive.approach_gain * dist_goal)
                    .min(cap)
                    .min(dist_goal / dt);
                self.frame.p += to_goal / dist_goal * v * dt;
            }
            self.frame.theta = wrap_angle(self.frame.theta + psi_rate * dt);
            return;
        }
        self.settled = false;
        let g = normalize_or(target - self.frame.p, psi_hat);
        // F_obs = −Σ_{i∈O} k_i δ_i û_i: k_i = k_f, or k_f_route for a wall
        // while following a route (which already keeps clear of the walls).
        let k_wall = match (aim, p.k_f_route) {
            (None, _) => p.k_f,
            (Some(_), Some(k)) => k,
            (Some(_), None) => match self.mode {
                BoundaryMode::LsFit => K_F_ROUTE_LS,
                BoundaryMode::Spline => p.k_f,
            },
        };
        let mut f_obs = Vec2::ZERO;
        let mut delta = [0.0; 8];
        let dirs = self.sensor_dirs();
        for i in 0..8 {
            if let Some(d) = self.readings[i] {
                delta[i] = (self.reach[i] - d) / self.reach[i];
                let u = dirs[i];
                let k = if self.robot_hit[i] { p.k_f } else { k_wall };
                f_obs -= u * (k * delta[i]);
            }
        }
        let front_blocked = self.readings[0].is_some();
        self.front_smooth += dt / p.tau_f * (delta[0] - self.front_smooth);
        // Concave obstacle dead ahead: choose a side once and latch it.
        if front_blocked && !self.latch.active && g.dot(normalize_or(g + f_obs, g)) < p.c_lm {
            let free = |i: usize| self.readings[i].unwrap_or(self.reach[i]);
            let left: Real = (1..=3).map(free).sum();
            let right: Real = (5..=7).map(free).sum();
            let s = if (left - right).abs() <= 0.02 * left.max(right) {
                if crate::math::cross(psi_hat, g) >= 0.0 {
                    1.0
                } else {
                    -1.0
                }
            } else if left > right {
                1.0
            } else {
                -1.0
            };
            self.latch = Latch {
                active: true,
                ell: perp(psi_hat) * s,
                clear_time: 0.0,
            };
        }
        if self.latch.active {
            if front_blocked {
                self.latch.clear_time = 0.0;
            } else {
                self.latch.clear_time += dt;
                if self.latch.clear_time >= p.t_hf {
                    self.latch.active = false;
                }
            }
        }
        let mut tangent = Vec2::ZERO;
        let steer = if self.latch.active {
            let mut t = perp(normalize_or(f_obs, self.latch.ell));
            if t.dot(self.latch.ell) < 0.0 {
                t = -t;
            }
            if f_obs == Vec2::ZERO {
                t = self.latch.ell;
            }
            tangent = t;
            g + f_obs + t * (p.kappa_tf * f_obs.length().max(1.0))
        } else {
            g + f_obs
        };
        // The group-level layer between formations (ALGORITHM §10).
        let steer = match avoidance {
            Some(a) => steer + a.steer,
            None => steer,
        };
        // Turning moves the outer reference points at |ψ̇|·ρ; when the frame
        // has expanded (ρ up to 1.5·r_nom) ψ̇_max·ρ can exceed 0.95·v_a and
        // the speed cap below would freeze the formation for good (measured:
        // MDRRF-CC stalled in the U-gap on 20 of 20 seeds). So the turn rate
        // is limited to leave at least `front_slow_min·v_f` of forward speed
        // (our addition to ALGORITHM §3; see docs/HISTORY.md).
        let v_floor = p.front_slow_min * self.v_f;
        let psi_lim = ((0.95 * self.v_a - v_floor) / rho.max(1e-9)).max(0.0);
        let psi_rate =
            turn_rate(self.frame.theta, angle_of(steer), &self.drive).clamp(-psi_lim, psi_lim);
        // Speed: slow when the front is blocked or pinched; never let the
        // outer reference points outrun the agents while turning.
        let cap = (0.95 * self.v_a - psi_rate.abs() * rho).max(0.0);
        let mut v = self.v_f * p.front_slow_min.max(1.0 - delta[0]);
        if self.pinched {
            v = v.min(p.pinch_speed * self.v_f);
        }
        let mut v_lat = 0.0;
        if self.latch.active {
            v = v.min(self.v_f * (0.5 as Real).max(1.0 - p.k_fs * delta[0].max(self.front_smooth)));
            if dist_goal > p.no_shift_radius {
                v_lat = (p.k_lat * self.v_f * self.front_smooth).min(cap);
            }
            v = v.min((cap * cap - v_lat * v_lat).max(0.0).sqrt());
        }
        v = v.min(cap).min(self.drive.approach_gain * dist_goal);
        if let Some(a) = avoidance {
            v = v.min(a.speed_cap * self.v_f);
        }
        self.frame.p += psi_hat * (v * dt) + tangent * (v_lat * dt);
        self.frame.theta = wrap_angle(self.frame.theta + psi_rate * dt);
    }

    /// Moves the frame one step as its pilot commands, within the limits
    /// of [`FramePilot`].
    fn fly(&mut self, dt: Real, pilot: FramePilot) {
        let lim = self.drive.psi_rate_max;
        let psi_rate = if pilot.omega.is_finite() {
            pilot.omega.clamp(-lim, lim)
        } else {
            0.0
        };
        let cap = (0.95 * self.v_a - psi_rate.abs() * self.rho()).max(0.0);
        let v = if pilot.v.is_finite() {
            pilot.v.clamp(0.0, self.v_f).min(cap)
        } else {
            0.0
        };
        self.frame.p += self.frame.heading() * (v * dt);
        self.frame.theta = wrap_angle(self.frame.theta + psi_rate * dt);
    }

    /// Adds the frame's centre to its trail once it is `trail_spacing` m
    /// from the last trail point, keeping the last `trail_length` m.
    fn record_trail(&mut self) {
        let spacing = self.p.trail_spacing;
        let far = self
            .trail
            .back()
            .is_none_or(|q| (self.frame.p - *q).length() >= spacing);
        if far {
            self.trail.push_back(self.frame.p);
            let keep = (self.p.trail_length / spacing).ceil() as usize + 1;
            while self.trail.len() > keep {
                self.trail.pop_front();
            }
        }
    }

    /// Whether a ray from `a` meets a wall within `len` along unit `u`.
    fn hits(&mut self, world: &World, a: Vec2, u: Vec2, len: Real) -> bool {
        world
            .ray_cast_with(&mut self.cand, a, u, len)
            .is_some_and(|h| h < len - 1e-9)
    }

    /// Whether a body of radius `half` at `a` can drive straight to `b`
    /// without meeting a wall: the centre line and a line along each side
    /// of the swept band are clear (`half` = 0: the centre line only).
    fn band_clear(&mut self, world: &World, a: Vec2, b: Vec2, half: Real) -> bool {
        let d = b - a;
        let len = d.length();
        if len <= 1e-9 {
            return true;
        }
        let u = d / len;
        let side = perp(u) * half;
        let lines: &[Vec2] = if half > 0.0 {
            &[Vec2::ZERO, side, -side]
        } else {
            &[Vec2::ZERO]
        };
        // A short band: one grid query for the whole band (its box holds
        // every line, so the candidates hold every primitive a line can
        // hit: the same answers as a query per line, from one walk of the
        // grid). A long one: a walk along each line, whose cells grow with
        // the length where the box's grow with its square (an agent far
        // behind its formation tests many long bands every step).
        if len > BAND_QUERY_MAX {
            return lines.iter().all(|&o| !self.hits(world, a + o, u, len));
        }
        let area = crate::math::Aabb::around(a, half).union(crate::math::Aabb::around(b, half));
        world.query(&area, &mut self.cand);
        lines.iter().all(|&o| {
            !world
                .ray_cast_in(&self.cand, a + o, u, len)
                .is_some_and(|h| h < len - 1e-9)
        })
    }

    /// The newest point of the frame's path that a body of radius `half`
    /// at `a` can drive straight to ([`Self::band_clear`]): the frame's
    /// centre, else the trail from its newest point back; failing that,
    /// the newest one its centre line reaches (a body in a dead end whose
    /// way out turns a corner); `None`: none.
    fn trail_point(&mut self, world: &World, a: Vec2, half: Real) -> Option<Vec2> {
        for h in [half, 0.0] {
            if self.band_clear(world, a, self.frame.p, h) {
                return Some(self.frame.p);
            }
            for k in (0..self.trail.len()).rev() {
                let q = self.trail[k];
                if self.band_clear(world, a, q, h) {
                    return Some(q);
                }
            }
        }
        None
    }

    /// Whether the wall cutting an agent at `a` off from its point `r` is a
    /// pocket ([`MdrrfParams::trail_pocket_angle`]): a ray turned by
    /// +angle and one turned by -angle from the direction to `r` both meet
    /// a wall within max(|r - a|, `trail_pocket_reach`). Beside a post or
    /// a convex corner one of them passes; in a cup both hit its walls.
    /// Angle 0: every cut-off agent counts (the test is off).
    fn walled_in(&mut self, world: &World, a: Vec2, r: Vec2) -> bool {
        let phi = self.p.trail_pocket_angle.to_radians();
        if phi <= 0.0 {
            return true;
        }
        let d = r - a;
        let dist = d.length();
        if dist <= 1e-9 {
            return false;
        }
        let u = d / dist;
        let len = dist.max(self.p.trail_pocket_reach);
        self.hits(world, a, rotate(u, phi), len) && self.hits(world, a, rotate(u, -phi), len)
    }

    /// Trail following ([`MdrrfParams::trail_length`]): each agent whose
    /// line to its guidance point crosses a wall is sent to the newest
    /// trail point it sees instead, at rest (v = 0), if that wall is a
    /// pocket ([`Self::walled_in`]). "Sees": its body can drive straight
    /// there without meeting a wall ([`Self::band_clear`]).
    fn follow_trail(&mut self, ctx: &GroupContext<'_>, guidance: &mut [Guidance]) {
        self.record_trail();
        let half = ctx.robot.body_reach();
        for (g, pose) in guidance.iter_mut().zip(ctx.poses) {
            let Guidance::Reference { p: r, .. } = *g else {
                continue;
            };
            if !self.band_clear(ctx.world, pose.p, r, half)
                && self.walled_in(ctx.world, pose.p, r)
                && let Some(q) = self.trail_point(ctx.world, pose.p, half)
            {
                *g = Guidance::Reference {
                    p: q,
                    v: Vec2::ZERO,
                };
            }
        }
    }

    /// Current crossing offsets of the LS quartics at the front and rear
    /// nodes, m (`None` in spline mode).
    pub fn crossing_offsets(&self) -> Option<(Real, Real)> {
        match &self.fitted {
            Fitted::Ls(ls) => Some(ls.crossing_offsets()),
            Fitted::Spline { .. } => None,
        }
    }
    /// The frame's pose.
    pub fn frame(&self) -> Pose {
        self.frame
    }
    /// Control nodes, world frame.
    pub fn nodes(&self) -> [Vec2; 8] {
        self.world_nodes()
    }
    /// Control-polygon area over nominal.
    pub fn area_ratio(&self) -> Real {
        self.area_ratio
    }
}

impl GroupMethod for Mdrrf {
    fn clone_box(&self) -> Box<dyn GroupMethod> {
        Box::new(self.clone())
    }
    fn name(&self) -> &'static str {
        match self.mode {
            BoundaryMode::Spline => "mdrrf-cc",
            BoundaryMode::LsFit => "mdrrf-ls",
        }
    }
    fn agent_speed(&self) -> Real {
        self.v_a
    }
    fn update(&mut self, ctx: &GroupContext<'_>, guidance: &mut [Guidance]) {
        self.sense(ctx);
        let status = morph_step(
            &mut self.nodes,
            &self.nominal,
            &self.readings,
            &self.p.morph,
            ctx.dt,
        );
        self.obstructed = status.obstructed;
        self.pinched = status.pinched;
        self.area_ratio = status.area_ratio;
        if !self.settled {
            match self.pilot {
                Some(pilot) if (self.goal.p - self.frame.p).length() >= self.drive.align_radius => {
                    self.fly(ctx.dt, pilot)
                }
                _ => {
                    let avoidance = self.avoidance(ctx);
                    self.steer(ctx.dt, ctx.aim, avoidance);
                }
            }
        }
        self.fit_boundary();
        self.prev_refs.clone_from(&self.refs);
        self.place_refs();
        // Hand-over: blend each point toward its agent's goal point.
        self.handover = self.handover_weight();
        let w = self.handover;
        if w > 0.0 {
            for (r, g) in self.refs.iter_mut().zip(&self.goals) {
                *r += (*g - *r) * w;
            }
        }
        // Reference points never move faster than ref_speed_cap·v_a over the
        // ground (ALGORITHM §5), unless that would leave them outside the
        // boundary; a cap of 0 switches the limit off.
        let max_step = self.p.ref_speed_cap * self.v_a * ctx.dt;
        for (i, g) in guidance.iter_mut().enumerate() {
            let prev = self.prev_refs[i];
            let mut r = self.refs[i];
            let step = r - prev;
            if max_step > 0.0 && step.length() > max_step {
                // Staying inside the boundary has priority over the speed
                // limit, unless the boundary no longer binds (hand-over).
                let limited = prev + step * (max_step / step.length());
                if w > 0.0 || self.inside(limited) {
                    r = limited;
                    self.refs[i] = r;
                }
            }
            *g = Guidance::Reference {
                p: r,
                v: (r - prev) / ctx.dt,
            };
        }
        if ctx.aim.is_some() && self.p.trail_length > 0.0 {
            self.follow_trail(ctx, guidance);
        }
    }
    fn shaping(&self) -> Option<&dyn Shaping> {
        // During the hand-over the agents head for their goal points, which
        // may lie outside the boundary: it no longer shapes them.
        (self.handover == 0.0).then_some(self as &dyn Shaping)
    }
    fn has_boundary(&self) -> bool {
        true
    }
    fn pilot_limits(&self) -> Option<(Real, Real)> {
        Some((self.v_f, self.drive.psi_rate_max))
    }
    fn set_pilot(&mut self, pilot: Option<FramePilot>) -> bool {
        let scale = pilot.map_or(1.0, |p| {
            if p.scale.is_finite() {
                p.scale.clamp(0.5, 1.5)
            } else {
                1.0
            }
        });
        self.nominal = self.base_nominal.map(|q| q * scale);
        self.pilot = pilot;
        true
    }
    fn outside(&self, p: Vec2) -> Option<bool> {
        // During the hand-over the boundary no longer binds: no agent is
        // counted outside it (the group still has a boundary).
        Some(self.handover == 0.0 && !self.inside(p))
    }
    fn settled(&self) -> bool {
        self.settled
    }
    fn guide_point(&self, _poses: &[Pose]) -> Vec2 {
        self.frame.p
    }
    fn crossing_offsets(&self) -> Option<(Real, Real)> {
        Mdrrf::crossing_offsets(self)
    }
    fn spline_exit(&self, p: Vec2, before: Vec2, refine: usize) -> Option<SplineExit> {
        match &self.fitted {
            Fitted::Spline { border, .. } => Some(spline_exit(
                &self.world_nodes(),
                &self.p.spline,
                border,
                self.p.bound.delta_l,
                refine,
                p,
                before,
            )),
            Fitted::Ls(_) => None,
        }
    }
    fn sample(&self, out: &mut GroupSample) {
        out.center = self.frame.p;
        out.heading = self.frame.theta;
        out.nodes.clear();
        out.nodes.extend_from_slice(&self.world_nodes());
        out.sensor_ends.clear();
        out.sensor_blocked.clear();
        for i in 0..8 {
            let dir = rotate(normalize_or(self.nominal[i], Vec2::X), self.frame.theta);
            out.sensor_ends
                .push(self.frame.p + dir * self.readings[i].unwrap_or(self.reach[i]));
            out.sensor_blocked.push(self.obstructed[i]);
        }
        out.boundary.clear();
        match &self.fitted {
            Fitted::Ls(ls) => {
                out.boundary_kind = BoundaryKind::LsFit;
                ls.outline(96, &mut out.boundary);
            }
            Fitted::Spline { border, .. } => {
                out.boundary_kind = BoundaryKind::Spline;
                out.boundary.extend_from_slice(border);
            }
        }
        out.refs.clear();
        out.refs.extend_from_slice(&self.refs);
        out.area_ratio = self.area_ratio;
    }
}

impl Shaping for Mdrrf {
    fn implicit(&self, p: Vec2) -> Option<Real> {
        match &self.fitted {
            Fitted::Ls(ls) => Some(ls.classify(p)),
            Fitted::Spline { .. } => None,
        }
    }
    fn disc_inside(&self, p: Vec2, r: Real) -> bool {
        match &self.fitted {
            Fitted::Ls(ls) => ls.disc_inside(p, r),
            Fitted::Spline { .. } => false,
        }
    }
    fn extra_force(&self, agent: Vec2, steer_point: Vec2, escape: Option<Vec2>) -> Vec2 {
        match &self.fitted {
            Fitted::Spline { border, .. } => bounding_force(
                agent,
                steer_point,
                self.frame.p,
                border,
                self.p.bound,
                escape,
            ),
            Fitted::Ls(_) => Vec2::ZERO,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Aabb, v2};
    use crate::robot::RobotParams;
    use crate::spatial::{AgentIndex, Bodies};
    use crate::world::World;

    fn open_world() -> World {
        World::new(Aabb::from_corners(v2(-10.0, -10.0), v2(10.0, 10.0)), &[])
    }

    /// An agent index over `poses` (agent 0 the formation's, agent 1
    /// another group's) and both agents' robots.
    fn two_groups(poses: &[Pose], robot: &RobotParams) -> (AgentIndex, [RobotParams; 2]) {
        let mut index = AgentIndex::new(0.3);
        index.rebuild(poses);
        (index, [robot.clone(), robot.clone()])
    }

    /// The bodies of [`two_groups`]' agents, each in its own group.
    fn two_bodies(robots: &[RobotParams; 2]) -> Bodies<'_> {
        Bodies {
            robots,
            group_of: &[0, 1],
            reach: robots[0].body_reach(),
        }
    }

    fn formation(n: usize, start: Pose, goal: Pose, p: MdrrfParams) -> Mdrrf {
        formation_in(BoundaryMode::LsFit, n, start, goal, p)
    }

    fn formation_in(
        mode: BoundaryMode,
        n: usize,
        start: Pose,
        goal: Pose,
        p: MdrrfParams,
    ) -> Mdrrf {
        let goals = crate::methods::frf::nominal_layout(n, 1.1, 1.0)
            .iter()
            .map(|&q| goal.to_world(q))
            .collect();
        Mdrrf::new(
            mode,
            n,
            1.1,
            1.0,
            start,
            goal,
            0.11,
            0.117,
            DriveParams::default(),
            p,
        )
        .with_goals(goals)
    }

    fn ctx<'a>(
        world: &'a World,
        robot: &'a RobotParams,
        others: Option<OtherRobotsArgs<'a>>,
        key: [u64; 3],
    ) -> GroupContext<'a> {
        GroupContext {
            world,
            t: 0.0,
            dt: 0.05,
            poses: &[],
            speeds: &[],
            robot,
            aim: None,
            guide: None,
            // The others' index, or an empty one (leaked: tests only).
            index: others
                .as_ref()
                .map(|o| o.1)
                .unwrap_or_else(|| Box::leak(Box::new(AgentIndex::new(1.0)))),
            first: 0,
            parallel: false,
            others: others.map(|o| crate::methods::OtherRobots {
                poses: o.0,
                index: o.1,
                bodies: o.2,
                own: o.3,
                formations: &[],
            }),
            noise_key: key,
        }
    }

    type OtherRobotsArgs<'a> = (
        &'a [Pose],
        &'a AgentIndex,
        Bodies<'a>,
        std::ops::Range<usize>,
    );

    fn points(g: &[Guidance]) -> Vec<Vec2> {
        g.iter()
            .map(|g| match g {
                Guidance::Reference { p, .. } => *p,
                Guidance::Velocity(_) => panic!("MDRRF guides by reference points"),
            })
            .collect()
    }

    /// At its goal pose the frame hands each agent its own goal point; far
    /// from it (or with the hand-over off) the points are the frame's own,
    /// which at 100 agents miss the goal layout by more than a goal circle.
    #[test]
    fn hand_over_puts_the_points_on_the_goal_layout_at_the_goal() {
        let (world, robot) = (open_world(), RobotParams::default());
        let goal = Pose::new(v2(3.0, 1.0), 0.4);
        let n = 100;
        let layout: Vec<Vec2> = crate::methods::frf::nominal_layout(n, 1.1, 1.0)
            .iter()
            .map(|&q| goal.to_world(q))
            .collect();
        let worst = |m: &mut Mdrrf| {
            // 10 s: the points move at most v_a·Δt a step.
            let mut g = vec![Guidance::default(); n];
            for _ in 0..200 {
                m.update(&ctx(&world, &robot, None, [0; 3]), &mut g);
            }
            points(&g)
                .iter()
                .zip(&layout)
                .map(|(p, q)| (*p - *q).length())
                .fold(0.0, Real::max)
        };
        let mut on = formation(n, goal, goal, MdrrfParams::default());
        assert_eq!(worst(&mut on), 0.0);
        assert_eq!(on.handover(), 1.0);
        let off_p = MdrrfParams {
            handover_radius: 0.0,
            ..MdrrfParams::default()
        };
        let mut off = formation(n, goal, goal, off_p);
        let miss = worst(&mut off);
        assert!(miss > 0.05, "frame points within {miss} m of the layout");
        assert_eq!(off.handover(), 0.0);
        // Far from the goal: no hand-over, the same points either way.
        let start = Pose::new(v2(-3.0, 0.0), 0.0);
        let mut far_on = formation(n, start, goal, MdrrfParams::default());
        let mut far_off = formation(n, start, goal, off.p.clone());
        let (mut a, mut b) = (vec![Guidance::default(); n], vec![Guidance::default(); n]);
        far_on.update(&ctx(&world, &robot, None, [0; 3]), &mut a);
        far_off.update(&ctx(&world, &robot, None, [0; 3]), &mut b);
        assert_eq!(a, b);
        assert_eq!(far_on.handover(), 0.0);
        assert!(far_on.shaping().is_some() && on.shaping().is_none());
    }

    /// The weight rises smoothly from 0 at R_h to 1 at the goal.
    #[test]
    fn hand_over_weight_is_a_smooth_step_in_the_frame_distance() {
        let goal = Pose::new(v2(0.0, 0.0), 0.0);
        let r_h = MdrrfParams::default().handover_radius;
        let mut last = -1.0;
        for k in 0..=20 {
            let d = r_h * (1.0 - k as Real / 20.0);
            let m = formation(
                15,
                Pose::new(v2(-d, 0.0), 0.0),
                goal,
                MdrrfParams::default(),
            );
            let w = m.handover_weight();
            assert!(
                (0.0..=1.0).contains(&w) && w >= last,
                "d {d}: {w} after {last}"
            );
            last = w;
        }
        assert_eq!(last, 1.0);
        let m = formation(
            15,
            Pose::new(v2(-r_h, 0.0), 0.0),
            goal,
            MdrrfParams::default(),
        );
        assert_eq!(m.handover_weight(), 0.0);
    }

    /// The formation sensors see another group's robot, not their own.
    #[test]
    fn formation_sensors_see_other_groups_robots_only() {
        let (world, robot) = (open_world(), RobotParams::default());
        let start = Pose::new(v2(0.0, 0.0), 0.0);
        let goal = Pose::new(v2(8.0, 0.0), 0.0);
        // Agent 0 is the formation's own, dead ahead at 0.8 m; agent 1
        // another group's, 1.0 m to the left (sensor 2 looks along +y).
        let poses = [Pose::new(v2(0.8, 0.0), 0.0), Pose::new(v2(0.0, 1.0), 0.0)];
        let (index, robots) = two_groups(&poses, &robot);
        let bodies = two_bodies(&robots);
        let run = |p: MdrrfParams| {
            let mut m = formation(1, start, goal, p);
            let mut g = vec![Guidance::default(); 1];
            let c = ctx(&world, &robot, Some((&poses, &index, bodies, 0..1)), [0; 3]);
            m.update(&c, &mut g);
            m.readings
        };
        let seen = run(MdrrfParams::default());
        assert_eq!(seen[0], None, "own robot sensed: {seen:?}");
        let d = seen[2].expect("the other group's robot");
        assert!((d - (1.0 - robot.body_b)).abs() < 1e-9, "{d}");
        assert!(seen.iter().enumerate().all(|(i, r)| i == 2 || r.is_none()));
        let blind = run(MdrrfParams {
            sense_other_groups: false,
            ..MdrrfParams::default()
        });
        assert_eq!(blind, [None; 8]);
    }

    /// With a route, a wall steers the frame with k_f_route (the route
    /// already keeps clear of it); another group's robot, which the route
    /// does not know, with k_f either way; without a route a wall with k_f.
    #[test]
    fn walls_steer_with_k_f_route_on_a_route_and_robots_with_k_f() {
        let robot = RobotParams::default();
        let start = Pose::new(v2(0.0, 0.0), 0.0);
        let goal = Pose::new(v2(8.0, 0.0), 0.0);
        // The left sensor (reach 1.5 m) alone sees something 1.4 m away: a
        // wall's face, or another group's robot.
        let wall = World::new(
            Aabb::from_corners(v2(-10.0, -10.0), v2(10.0, 10.0)),
            &[crate::world::Obstacle::Rectangle {
                center: v2(0.0, 1.9),
                size: v2(20.0, 1.0),
                angle: 0.0,
            }],
        );
        let open = open_world();
        let poses = [
            Pose::new(v2(0.0, 0.0), 0.0),
            Pose::new(v2(0.0, 1.4 + robot.body_b), 0.0),
        ];
        let (index, robots) = two_groups(&poses, &robot);
        let bodies = two_bodies(&robots);
        // The heading after one step, the reading of sensor 2 and its source.
        let turn_in =
            |mode: BoundaryMode, p: MdrrfParams, world: &World, other: bool, route: bool| {
                let mut m = formation_in(mode, 1, start, goal, p);
                let mut g = vec![Guidance::default(); 1];
                let others = other.then_some((&poses[..], &index, bodies, 0..1));
                let mut c = ctx(world, &robot, others, [0; 3]);
                c.aim = route.then_some(goal.p);
                m.update(&c, &mut g);
                assert!(m.readings[2].is_some_and(|d| (d - 1.4).abs() < 1e-9));
                assert_eq!(m.robot_hit[2], other);
                m.frame.theta
            };
        let turn = |world: &World, other: bool, route: bool| {
            turn_in(
                BoundaryMode::LsFit,
                MdrrfParams::default(),
                world,
                other,
                route,
            )
        };
        let (wall_none, wall_route) = (turn(&wall, false, false), turn(&wall, false, true));
        // δ = (1.5 − 1.4)/1.5: k_f turns at the 0.05 rad/s limit, k_f_route
        // (0.25) at a quarter of k_ψ·atan(δ).
        assert!(
            wall_none < 0.0 && wall_route < 0.0,
            "{wall_none} {wall_route}"
        );
        assert!((wall_none + 0.05 * 0.05).abs() < 1e-12, "{wall_none}");
        let delta: Real = 0.1 / 1.5;
        let expect = -(0.25 * delta).atan() * 0.05;
        assert!(
            (wall_route - expect).abs() < 1e-9,
            "{wall_route} vs {expect}"
        );
        let (robot_none, robot_route) = (turn(&open, true, false), turn(&open, true, true));
        assert_eq!(robot_none, wall_none);
        assert_eq!(robot_route, robot_none);
        // mdrrf-cc keeps k_f for walls along a route unless k_f_route is set.
        let cc = |p: MdrrfParams| turn_in(BoundaryMode::Spline, p, &wall, false, true);
        assert_eq!(cc(MdrrfParams::default()), wall_none);
        let set = MdrrfParams {
            k_f_route: Some(0.25),
            ..MdrrfParams::default()
        };
        assert!((cc(set) - expect).abs() < 1e-9);
    }

    /// Trail following: the newest point of the frame's path (centre
    /// first, then the trail back) that the agent's body can drive straight
    /// to; a point only the centre line reaches when nothing else is.
    #[test]
    fn trail_point_is_the_newest_the_body_can_drive_straight_to() {
        // A short wall across the way from the agent at a to the centre.
        let world = World::new(
            Aabb::from_corners(v2(-10.0, -10.0), v2(10.0, 10.0)),
            &[crate::world::Obstacle::Rectangle {
                center: v2(-0.05, 0.5),
                size: v2(0.3, 0.05),
                angle: 0.0,
            }],
        );
        let half = RobotParams::default().body_reach();
        let a = v2(-0.25, 1.0);
        // q1's line passes 6–10 mm left of the wall (the body would touch
        // it); q2's well clear.
        let (q1, q2) = (v2(-0.1658, 0.0), v2(-0.5, 0.0));
        let mut m = formation(
            15,
            Pose::new(v2(0.0, 0.0), 0.0),
            Pose::new(v2(8.0, 0.0), 0.0),
            MdrrfParams::default(),
        );
        assert!(
            !m.band_clear(&world, a, m.frame.p, 0.0),
            "the centre is behind the wall"
        );
        assert!(m.band_clear(&world, a, q1, 0.0) && !m.band_clear(&world, a, q1, half));
        assert!(m.band_clear(&world, a, q2, half));
        m.trail = [v2(-2.0, 0.0), q2, q1].into();
        assert_eq!(m.trail_point(&world, a, half), Some(q2));
        m.trail = [q1].into();
        assert_eq!(m.trail_point(&world, a, half), Some(q1));
        m.trail.clear();
        assert_eq!(m.trail_point(&world, a, half), None);
        // In the open the centre itself.
        assert_eq!(m.trail_point(&open_world(), a, half), Some(m.frame.p));
    }

    /// With a route, an agent whose straight way to its reference point is
    /// blocked by the back wall of a cup it is in is sent to the frame's
    /// centre (at rest), out through the cup's mouth; the others keep their
    /// points. An agent cut off by a short free-standing wall (a post)
    /// keeps its point (the planner goes round), unless the pocket test is
    /// off (`trail_pocket_angle` 0). Without a route, or with
    /// `trail_length` 0, every agent keeps its point.
    #[test]
    fn agents_in_a_pocket_follow_the_frame_trail_on_a_route() {
        let robot = RobotParams::default();
        let start = Pose::new(v2(0.0, 0.0), 0.0);
        let goal = Pose::new(v2(8.0, 0.0), 0.0);
        let n = 15;
        let m0 = formation(n, start, goal, MdrrfParams::default());
        let refs = m0.refs.clone();
        let out = normalize_or(refs[0] - start.p, Vec2::Y);
        assert!((refs[0] - start.p).length() > 0.5, "{:?}", refs[0]);
        let side = perp(out);
        let bounds = Aabb::from_corners(v2(-10.0, -10.0), v2(10.0, 10.0));
        let wall = |center: Vec2, len: Real, along: Vec2| crate::world::Obstacle::Rectangle {
            center,
            size: v2(len, 0.04),
            angle: angle_of(along),
        };
        let run = |world: &World, poses: &[Pose], p: MdrrfParams, route: bool| {
            let mut m = formation(n, start, goal, p);
            let mut g = vec![Guidance::default(); n];
            let mut c = ctx(world, &robot, None, [0; 3]);
            c.poses = poses;
            c.aim = route.then_some(goal.p);
            m.update(&c, &mut g);
            (m, g)
        };
        let at_rest = |q: Vec2| Guidance::Reference {
            p: q,
            v: Vec2::ZERO,
        };
        let off = MdrrfParams {
            trail_length: 0.0,
            ..MdrrfParams::default()
        };
        let no_pocket_test = MdrrfParams {
            trail_pocket_angle: 0.0,
            ..MdrrfParams::default()
        };
        let mut poses: Vec<Pose> = refs.iter().map(|&r| Pose::new(r, 0.0)).collect();

        // A cup: agent 0 0.3 m inside its point, the cup's back wall 0.1 m
        // beyond the agent (across its way to its point), its mouth 0.2 m
        // behind it, towards the centre.
        let a = refs[0] - out * 0.3;
        poses[0].p = a;
        let cup = World::new(
            bounds,
            &[
                wall(a + out * 0.1, 0.56, side),
                wall(a + side * 0.26 - out * 0.05, 0.3, out),
                wall(a - side * 0.26 - out * 0.05, 0.3, out),
            ],
        );
        let (m, g) = run(&cup, &poses, MdrrfParams::default(), true);
        assert_eq!(g[0], at_rest(m.frame.p));
        assert!(points(&g)[1..] == m.refs[1..], "only agent 0 is cut off");
        for (p, route) in [(MdrrfParams::default(), false), (off.clone(), true)] {
            let (m, g) = run(&cup, &poses, p, route);
            assert_eq!(points(&g), m.refs, "cup, route {route}");
        }

        // A post: agent 0 moved 0.2 m further out and 0.3 m to the side, a
        // 0.1 m wall across its way back to its point but not across its
        // way to the centre.
        poses[0].p = refs[0] + out * 0.2 + side * 0.3;
        let post = World::new(
            bounds,
            &[wall(refs[0] + out * 0.1 + side * 0.15, 0.1, side)],
        );
        let (m, g) = run(&post, &poses, MdrrfParams::default(), true);
        assert_eq!(points(&g), m.refs, "agent 0 keeps its point by the post");
        let (m, g) = run(&post, &poses, no_pocket_test, true);
        assert_eq!(g[0], at_rest(m.frame.p), "without the pocket test");
        assert!(points(&g)[1..] == m.refs[1..]);
        let (m, g) = run(&post, &poses, off, true);
        assert_eq!(points(&g), m.refs);
    }

    /// With range noise the formation sensors read noisily, as a pure
    /// function of the noise key; full dropout blinds them.
    #[test]
    fn formation_sensors_get_the_robots_range_noise() {
        // A wall 1.0 m ahead.
        let world = World::new(
            Aabb::from_corners(v2(-10.0, -10.0), v2(10.0, 10.0)),
            &[crate::world::Obstacle::Rectangle {
                center: v2(1.5, 0.0),
                size: v2(1.0, 6.0),
                angle: 0.0,
            }],
        );
        let start = Pose::new(v2(0.0, 0.0), 0.0);
        let goal = Pose::new(v2(-8.0, 0.0), 0.0);
        let read = |robot: &RobotParams, key: [u64; 3]| {
            let mut m = formation(1, start, goal, MdrrfParams::default());
            m.sense(&ctx(&world, robot, None, key));
            m.readings[0]
        };
        let clean = read(&RobotParams::default(), [1, 2, 3]).expect("wall");
        assert!((clean - 1.0).abs() < 1e-9, "{clean}");
        let noisy = RobotParams {
            range_sigma: 0.005,
            ..RobotParams::default()
        };
        let draws: Vec<Real> = (0..200)
            .map(|s| read(&noisy, [7, s, 0]).expect("no dropout"))
            .collect();
        assert_eq!(read(&noisy, [7, 3, 0]), Some(draws[3]), "pure in the key");
        let mean = draws.iter().sum::<Real>() / 200.0;
        let var = draws.iter().map(|d| (d - mean).powi(2)).sum::<Real>() / 200.0;
        assert!((mean - 1.0).abs() < 0.002, "{mean}");
        assert!((var.sqrt() - 0.005).abs() < 0.0015, "{}", var.sqrt());
        let deaf = RobotParams {
            range_dropout: 1.0,
            ..RobotParams::default()
        };
        assert_eq!(read(&deaf, [1, 2, 3]), None);
        // A hit lost to dropout is held for `dropout_hold` (0.15 s: three
        // steps), then let go; with the hold at 0 it is let go at once.
        for (hold, kept) in [(0.15, 3), (0.0, 0)] {
            let p = MdrrfParams {
                dropout_hold: hold,
                ..MdrrfParams::default()
            };
            let mut m = formation(1, start, goal, p);
            let lossy = RobotParams {
                range_dropout: 0.05,
                ..RobotParams::default()
            };
            m.sense(&ctx(&world, &lossy, None, [1, 0, 0]));
            let first = m.readings[0].expect("the wall");
            // Move the wall out of sight: every later reading is free.
            let far = World::new(Aabb::from_corners(v2(-10.0, -10.0), v2(10.0, 10.0)), &[]);
            let seen: Vec<Option<Real>> = (1..=5)
                .map(|s| {
                    m.sense(&ctx(&far, &lossy, None, [1, s, 0]));
                    m.readings[0]
                })
                .collect();
            for (k, r) in seen.iter().enumerate() {
                assert_eq!(*r, (k < kept).then_some(first), "hold {hold}, step {k}");
            }
        }
    }
}
