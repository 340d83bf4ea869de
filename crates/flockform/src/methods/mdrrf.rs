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
use super::{GroupContext, GroupMethod};
use crate::formation::{
    BoundParams, LsBoundary, MorphParams, PolylineBoundary, SplineExit, SplineParams,
    bounding_force, morph_step, nominal_nodes, pivot_counts, reference_points, sensor_reach,
    spline_exit, spline_points,
};
use crate::geometry::{Polygon, point_in_polygon};
use crate::math::{Pose, Real, Vec2, angle_of, normalize_or, perp, rotate, wrap_angle};
use crate::planner::{Guidance, Shaping};
use crate::sim::record::{BoundaryKind, GroupSample};
use crate::world::Candidates;
use serde::{Deserialize, Serialize};

/// Which boundary the formation fits through its control nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundaryMode {
    /// Closed cardinal cubic spline, eq. (5), with the bounding force, eq. (6).
    Spline,
    /// Two ridge-regression quartics, eqs. (7)–(11), as a virtual obstacle.
    LsFit,
}

/// Every constant of the method (`[method.mdrrf]` in scenario files).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MdrrfParams {
    /// Morphing: k_C, e, margin, floor, sensor reach, caps, relaxation.
    pub morph: MorphParams,
    /// Spline tension τ and points per knot pair.
    pub spline: SplineParams,
    /// Bounding force δL, L_min, K_r (eq. 6).
    pub bound: BoundParams,
    /// Ridge parameter ε of eq. (11) (normalised coordinates). Default 0.01; range (0, 1].
    pub eps: Real,
    /// Obstacle steering gain k_f. Default 1.0; range [0, 10].
    pub k_f: Real,
    /// Slowest fraction of v_f when the front sensor is blocked. Default 0.3; range (0, 1].
    pub front_slow_min: Real,
    /// Speed fraction of v_f while the formation is pinched. Default 0.3; range (0, 1].
    pub pinch_speed: Real,
    /// Concave-obstacle trigger c_lm (fires when ĝ·dir < c_lm). Default 0.5; range [−1, 1].
    pub c_lm: Real,
    /// Side latch hold after the front clears T_hf, s. Default 4.0; range [0, 60].
    pub t_hf: Real,
    /// Tangential gain while latched κ_tf. Default 1.5; range [0, 10].
    pub kappa_tf: Real,
    /// Smoothing time of the front reading τ_f, s. Default 2.0; range (0, 60].
    pub tau_f: Real,
    /// Lateral shift gain k_lat. Default 1.5; range [0, 10].
    pub k_lat: Real,
    /// Latched slow-down gain k_fs. Default 3.0; range [0, 20].
    pub k_fs: Real,
    /// No lateral shift within this distance of the goal, m. Default 0.3.
    pub no_shift_radius: Real,
    /// Optional guide path: waypoints the formation heads for in order
    /// before the goal, m. Default none (the paper's goal-direction mode).
    pub waypoints: Vec<[Real; 2]>,
    /// A waypoint counts as passed within this distance, m. Default 0.5; range (0, 100].
    pub waypoint_radius: Real,
    /// Ground-speed limit of the reference points (ALGORITHM §5, "General
    /// rule"), in units of the agent speed v_a: a reference point moves at
    /// most `ref_speed_cap`·v_a·dt per step, unless the limited point would
    /// lie outside the boundary. 0 switches the limit off. Default 1.0;
    /// range 0 or [0.5, 10].
    pub ref_speed_cap: Real,
}

impl Default for MdrrfParams {
    fn default() -> Self {
        Self {
            morph: MorphParams::default(),
            spline: SplineParams::default(),
            bound: BoundParams::default(),
            eps: 0.01,
            k_f: 1.0,
            front_slow_min: 0.3,
            pinch_speed: 0.3,
            c_lm: 0.5,
            t_hf: 4.0,
            kappa_tf: 1.5,
            tau_f: 2.0,
            k_lat: 1.5,
            k_fs: 3.0,
            no_shift_radius: 0.3,
            waypoints: Vec::new(),
            waypoint_radius: 0.5,
            ref_speed_cap: 1.0,
        }
    }
}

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
    obstructed: [bool; 8],
    area_ratio: Real,
    pinched: bool,
    front_smooth: Real,
    latch: Latch,
    counts: Vec<usize>,
    fitted: Fitted,
    refs: Vec<Vec2>,
    prev_refs: Vec<Vec2>,
    waypoint: usize,
    settled: bool,
    /// Scratch of the sensor ray casts.
    cand: crate::sim::Scratch<Candidates>,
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
            obstructed: [false; 8],
            area_ratio: 1.0,
            pinched: false,
            front_smooth: 0.0,
            latch: Latch::default(),
            counts: pivot_counts(n, a_f, b_f),
            fitted: Fitted::Ls(LsBoundary::fit(&nominal, p.eps)),
            refs: Vec::with_capacity(n),
            prev_refs: Vec::with_capacity(n),
            waypoint: 0,
            settled: false,
            cand: crate::sim::Scratch::default(),
            p,
        };
        m.fit_boundary();
        m.place_refs();
        m.prev_refs.clone_from(&m.refs);
        m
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

    /// The 8 sensor readings from p_cm along each node's ray (world hits
    /// only: the sensors look for walls, not for the formation's own agents).
    /// The frame's rotation is computed once for all 8 rays. (One world
    /// query for the box holding all 8 rays gives the same readings but
    /// tests more edges per ray: slower in the tunnel.)
    fn sense(&mut self, ctx: &GroupContext<'_>) {
        let dirs = self.sensor_dirs();
        for (i, dir) in dirs.into_iter().enumerate() {
            self.readings[i] = ctx
                .world
                .ray_cast_with(&mut self.cand, self.frame.p, dir, self.reach[i])
                .filter(|&d| d < self.reach[i]);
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
        while self.waypoint < self.p.waypoints.len() {
            let w = self.p.waypoints[self.waypoint];
            let w = Vec2::new(w[0], w[1]);
            if (w - self.frame.p).length() > self.p.waypoint_radius {
                return w;
            }
            self.waypoint += 1;
        }
        self.goal.p
    }

    /// Moves the virtual unicycle one step (ALGORITHM §3 "Formation steering").
    #[allow(clippy::needless_range_loop)] // sensors are indexed 0..8 across several arrays
    fn steer(&mut self, dt: Real, aim: Option<Vec2>) {
        // With route guidance the look-ahead point replaces the goal (and
        // the waypoints, which the route already passes through).
        let (target, waypoints_done) = match aim {
            Some(q) => (q, true),
            None => {
                let t = self.target();
                (t, self.waypoint >= self.p.waypoints.len())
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
        // F_obs = −k_f Σ_{i∈O} δ_i û_i.
        let mut f_obs = Vec2::ZERO;
        let mut delta = [0.0; 8];
        let dirs = self.sensor_dirs();
        for i in 0..8 {
            if let Some(d) = self.readings[i] {
                delta[i] = (self.reach[i] - d) / self.reach[i];
                let u = dirs[i];
                f_obs -= u * (p.k_f * delta[i]);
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
        // Turning moves the outer reference points at |ψ̇|·ρ; when the frame
        // has expanded (ρ up to 1.5·r_nom) ψ̇_max·ρ can exceed 0.95·v_a and
        // the speed cap below would freeze the formation for good (measured:
        // MDRRF-CC stalled in the U-gap on 20 of 20 seeds). So the turn rate
        // is limited to leave at least `front_slow_min·v_f` of forward speed
        // (our addition to ALGORITHM §3; see docs/RESULTS.md).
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
        self.frame.p += psi_hat * (v * dt) + tangent * (v_lat * dt);
        self.frame.theta = wrap_angle(self.frame.theta + psi_rate * dt);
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
            self.steer(ctx.dt, ctx.aim);
        }
        self.fit_boundary();
        self.prev_refs.clone_from(&self.refs);
        self.place_refs();
        // Reference points never move faster than ref_speed_cap·v_a over the
        // ground (ALGORITHM §5), unless that would leave them outside the
        // boundary; a cap of 0 switches the limit off.
        let max_step = self.p.ref_speed_cap * self.v_a * ctx.dt;
        for (i, g) in guidance.iter_mut().enumerate() {
            let prev = self.prev_refs[i];
            let mut r = self.refs[i];
            let step = r - prev;
            if max_step > 0.0 && step.length() > max_step {
                // Staying inside the boundary has priority over the speed limit.
                let limited = prev + step * (max_step / step.length());
                if self.inside(limited) {
                    r = limited;
                    self.refs[i] = r;
                }
            }
            *g = Guidance::Reference {
                p: r,
                v: (r - prev) / ctx.dt,
            };
        }
    }
    fn shaping(&self) -> Option<&dyn Shaping> {
        Some(self)
    }
    fn outside(&self, p: Vec2) -> Option<bool> {
        Some(!self.inside(p))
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
