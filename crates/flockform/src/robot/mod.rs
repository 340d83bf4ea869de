//! Robots (ALGORITHM §1): unicycle kinematics integrated exactly over a
//! step, speed and turn-rate limits, linear and angular acceleration limits
//! (the commanded v and ω are rate-limited per step, then integrated
//! exactly), an elliptical body and an elliptical sensing zone swept by
//! range rays, and seeded range and actuation noise.
//!
//! Noise is drawn from counter-based random numbers
//! ([`crate::rng::gaussian_at`]) keyed by (seed, step, agent, ray or
//! channel), never from a shared sequential generator, so a run is
//! bit-identical at any thread count. With every noise σ and the dropout at
//! 0 (the defaults) nothing is drawn and the run is the noiseless one.

use crate::geometry::{Ellipse, ellipse_radius};
use crate::math::{Pose, Real, TAU, Vec2, unit, v2};

crate::declare_params! {
    /// Physical robot parameters. Every field has a default; the declared
    /// ranges are checked by the scenario validator.
    #[serde(deny_unknown_fields, default)]
    pub struct RobotParams {
        /// Turn-rate limit ω_max.
        omega_max: Real = 2.0, unit "rad/s", gt 0, le 20;
        /// Body semi-axis along the heading (default: a 5.5 cm body).
        body_a: Real = 0.0275, unit "m", gt 0, le 1;
        /// Body semi-axis across the heading.
        body_b: Real = 0.025, unit "m", gt 0, le 1;
        /// Sensing-zone semi-axis along the heading a; must exceed `body_a`.
        sense_a: Real = 0.11, unit "m", gt 0, le 5;
        /// Sensing-zone semi-axis across the heading b; must exceed `body_b`.
        sense_b: Real = 0.10, unit "m", gt 0, le 5;
        /// Number of range rays N_r over the sensing ellipse.
        rays: usize = 32, unit "count", ge 4, le 1024;
        /// Linear acceleration limit a_max: the executed forward speed
        /// changes by at most a_max·Δt per step. 0 means no limit (the paper's
        /// idealised robot, whose speed may jump from 0 to full in one step).
        a_max: Real = 0.0, unit "m/s²", ge 0, le 100;
        /// Angular acceleration limit α_max: the executed turn rate
        /// changes by at most α_max·Δt per step. 0 means no limit.
        alpha_max: Real = 0.0, unit "rad/s²", ge 0, le 1000;
        /// Range-sensor noise σ_r: every ray that returns a hit (a reading
        /// below its reach) is offset by σ_r·n, n ~ N(0, 1), and clipped to
        /// [0, reach]. Rays that see nothing return their reach, unchanged.
        /// 0: noiseless.
        range_sigma: Real = 0.0, unit "m", ge 0, le 0.05;
        /// Range-sensor dropout: probability that a ray with a hit returns
        /// nothing (its reach) this step. Below 1: at 1 the range sensors
        /// would never see anything.
        range_dropout: Real = 0.0, unit "1", ge 0, lt 1;
        /// Actuation noise on the forward speed, relative (σ_v as a fraction of
        /// the commanded speed): the set-point is v·(1 + σ_v·n), before the
        /// acceleration limit. Relative, as wheel-speed errors are, so a robot
        /// told to creep or stop is not pushed past what its safety rule allows
        /// (an additive 5 mm/s caused agent–agent collisions, docs/HISTORY.md).
        v_sigma_rel: Real = 0.0, unit "1", ge 0, le 0.5;
        /// Actuation noise on the turn rate σ_ω: added to the command
        /// before the acceleration limit (not to a full stop, v = ω = 0, which
        /// the robot executes exactly).
        omega_sigma: Real = 0.0, unit "rad/s", ge 0, le 2;
    }
}

/// Linear acceleration limit of a small differential-drive robot of the
/// paper's size (5.5 cm body, ≈ 0.12 m/s top speed; e-puck class), m/s²:
/// full speed in about 0.23 s, stopping from it within 14 mm.
pub const WHEELED_A_MAX: Real = 0.5;
/// Angular acceleration limit of such a robot, rad/s²: the same wheel
/// acceleration (0.5 m/s², the wheels turning opposite ways) on wheels
/// L = 5 cm apart gives α = 2·a/L = 20 rad/s², the full turn rate
/// ω_max = 2 rad/s in 0.1 s.
pub const WHEELED_ALPHA_MAX: Real = 20.0;

/// Named robot settings for every group of a scenario (`--robot` on the
/// command line): each keeps the body, sensing and ω_max and sets the
/// acceleration limits and noise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobotPreset {
    /// The paper's idealised robot: no acceleration limit, no noise.
    Ideal,
    /// A small wheeled robot: [`WHEELED_A_MAX`], [`WHEELED_ALPHA_MAX`], no noise.
    Wheeled,
    /// `Wheeled` with the noisy preset's sensing and actuation:
    /// [`NOISY_RANGE_SIGMA`], [`NOISY_RANGE_DROPOUT`], [`NOISY_V_SIGMA_REL`],
    /// [`NOISY_OMEGA_SIGMA`].
    Noisy,
}

/// Range noise of the noisy preset, m: 5 mm, the spread of a small
/// time-of-flight or IR ranger at the 10 cm of the sensing zone.
pub const NOISY_RANGE_SIGMA: Real = 0.005;
/// Range dropout of the noisy preset: 5 % of hits missed.
pub const NOISY_RANGE_DROPOUT: Real = 0.05;
/// Forward-speed actuation noise of the noisy preset, relative: 5 % of
/// the commanded speed (wheel slip and motor spread).
pub const NOISY_V_SIGMA_REL: Real = 0.05;
/// Turn-rate actuation noise of the noisy preset, rad/s (5 % of ω_max).
pub const NOISY_OMEGA_SIGMA: Real = 0.1;

impl RobotPreset {
    /// Every preset with its name.
    pub const ALL: [(&'static str, RobotPreset); 3] = [
        ("ideal", RobotPreset::Ideal),
        ("wheeled", RobotPreset::Wheeled),
        ("noisy", RobotPreset::Noisy),
    ];
    /// The preset called `name`.
    pub fn named(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|p| p.0 == name).map(|p| p.1)
    }
    /// `r` with this preset's limits and noise.
    pub fn apply(self, r: &RobotParams) -> RobotParams {
        match self {
            Self::Ideal => r.ideal(),
            Self::Wheeled => r.ideal().limited(),
            Self::Noisy => RobotParams {
                range_sigma: NOISY_RANGE_SIGMA,
                range_dropout: NOISY_RANGE_DROPOUT,
                v_sigma_rel: NOISY_V_SIGMA_REL,
                omega_sigma: NOISY_OMEGA_SIGMA,
                ..r.ideal().limited()
            },
        }
    }
}

impl RobotParams {
    /// The body ellipse of a robot at `pose`.
    pub fn body(&self, pose: &Pose) -> Ellipse {
        Ellipse {
            c: pose.p,
            a: self.body_a,
            b: self.body_b,
            rot: pose.theta,
        }
    }
    /// Sensing radius r_E(β) in body direction β (rad), m.
    pub fn sense_radius(&self, beta: Real) -> Real {
        ellipse_radius(self.sense_a, self.sense_b, beta)
    }
    /// Body radius in body direction β (rad), m.
    pub fn body_radius(&self, beta: Real) -> Real {
        ellipse_radius(self.body_a, self.body_b, beta)
    }
    /// Body-frame angle of ray k, rad: rays are spread evenly, ray 0 dead ahead.
    pub fn ray_angle(&self, k: usize) -> Real {
        TAU * k as Real / self.rays as Real
    }
    /// Largest extent of the body from its centre, m.
    pub fn body_reach(&self) -> Real {
        self.body_a.max(self.body_b)
    }
    /// These parameters with the small wheeled robot's acceleration limits
    /// ([`WHEELED_A_MAX`], [`WHEELED_ALPHA_MAX`]).
    pub fn limited(&self) -> Self {
        Self {
            a_max: WHEELED_A_MAX,
            alpha_max: WHEELED_ALPHA_MAX,
            ..self.clone()
        }
    }
    /// The paper's idealised robot: these parameters without acceleration
    /// limits and without noise.
    pub fn ideal(&self) -> Self {
        Self {
            a_max: 0.0,
            alpha_max: 0.0,
            range_sigma: 0.0,
            range_dropout: 0.0,
            v_sigma_rel: 0.0,
            omega_sigma: 0.0,
            ..self.clone()
        }
    }
    /// Whether the range sensors are noisy (σ_r or the dropout above 0).
    pub fn range_noisy(&self) -> bool {
        self.range_sigma > 0.0 || self.range_dropout > 0.0
    }
    /// Whether actuation is noisy (σ_v or σ_ω above 0).
    pub fn actuation_noisy(&self) -> bool {
        self.v_sigma_rel > 0.0 || self.omega_sigma > 0.0
    }
    /// The (v, ω) the robot executes over the next step of `dt` s, from the
    /// last step's executed `prev` and the planner's command `cmd` (m/s,
    /// rad/s). `noise` are two standard normals (used only when the command
    /// is not a full stop): the set-point is (v·(1 + σ_v·n₀), ω + σ_ω·n₁), then
    /// each component moves toward it by at most a_max·Δt and α_max·Δt
    /// ([`rate_limit`]), then v ≥ 0 (no reversing) and |ω| ≤ ω_max.
    /// A command component that is not finite (NaN or ±∞, which no method
    /// should produce) is taken as 0, so it can never reach a pose.
    pub fn actuate(
        &self,
        prev: (Real, Real),
        cmd: (Real, Real),
        noise: (Real, Real),
        dt: Real,
    ) -> (Real, Real) {
        let finite = |x: Real| if x.is_finite() { x } else { 0.0 };
        let cmd = (finite(cmd.0), finite(cmd.1));
        let stop = cmd.0 == 0.0 && cmd.1 == 0.0;
        let (tv, tw) = if stop || !self.actuation_noisy() {
            cmd
        } else {
            (
                cmd.0 * (1.0 + self.v_sigma_rel * noise.0),
                cmd.1 + self.omega_sigma * noise.1,
            )
        };
        let v = rate_limit(prev.0, tv, self.a_max * dt).max(0.0);
        let w = rate_limit(prev.1, tw, self.alpha_max * dt).clamp(-self.omega_max, self.omega_max);
        (v, w)
    }
    /// One range reading `d` (m) of a ray of reach `reach` (m) as the noisy
    /// sensor returns it, from a standard normal `n` and a uniform `u` in
    /// [0, 1): a ray that sees nothing (d ≥ reach) returns its reach; a hit
    /// drops out (returns the reach) when u < `range_dropout`, else returns
    /// clamp(d + σ_r·n, 0, reach).
    pub fn noisy_range(&self, d: Real, reach: Real, n: Real, u: Real) -> Real {
        if d >= reach {
            d
        } else if u < self.range_dropout {
            reach
        } else {
            (d + self.range_sigma * n).clamp(0.0, reach)
        }
    }
}

/// `target` approached from `prev` by at most `max_step` (its absolute
/// change per step); `max_step` ≤ 0 means no limit. Exact: the target is
/// returned bit for bit when it is within reach.
pub fn rate_limit(prev: Real, target: Real, max_step: Real) -> Real {
    if max_step <= 0.0 || (target - prev).abs() <= max_step {
        target
    } else if target > prev {
        prev + max_step
    } else {
        prev - max_step
    }
}

/// A robot's ray layout, tabulated once: per ray k its body-frame angle
/// β_k, its reach r_E(β_k), (cos β_k, sin β_k), the body radius in that
/// direction and |wrap(β_k)|. Every entry is computed by the same function
/// the per-ray code used, so using the table changes no result.
#[derive(Clone, Debug, PartialEq)]
pub struct RayFan {
    /// Body-frame angle β_k, rad.
    pub beta: Vec<Real>,
    /// Sensing reach r_E(β_k), m.
    pub reach: Vec<Real>,
    /// (cos β_k, sin β_k).
    pub cos_sin: Vec<Vec2>,
    /// Body radius in direction β_k, m.
    pub body: Vec<Real>,
    /// |wrap_angle(β_k)|, rad.
    pub abs_wrapped: Vec<Real>,
    /// Largest sensing semi-axis, m.
    pub reach_max: Real,
}

impl RayFan {
    /// The table of `robot`'s rays.
    pub fn new(robot: &RobotParams) -> Self {
        let beta: Vec<Real> = (0..robot.rays).map(|k| robot.ray_angle(k)).collect();
        Self {
            reach: beta.iter().map(|&b| robot.sense_radius(b)).collect(),
            cos_sin: beta
                .iter()
                .map(|&b| {
                    let (s, c) = b.sin_cos();
                    v2(c, s)
                })
                .collect(),
            body: beta.iter().map(|&b| robot.body_radius(b)).collect(),
            abs_wrapped: beta
                .iter()
                .map(|&b| crate::math::wrap_angle(b).abs())
                .collect(),
            reach_max: robot.sense_a.max(robot.sense_b),
            beta,
        }
    }
    /// Number of rays.
    pub fn len(&self) -> usize {
        self.beta.len()
    }
    /// Whether there are no rays.
    pub fn is_empty(&self) -> bool {
        self.beta.is_empty()
    }
    /// World-frame unit direction of every ray of a robot heading `theta`
    /// (rad), into `out` (cleared first): the fixed fan (cos β_k, sin β_k)
    /// rotated by the heading, one `sin_cos` per agent instead of one per
    /// ray (the directions differ from `unit(θ + β_k)` by rounding only).
    pub fn directions(&self, theta: Real, out: &mut Vec<Vec2>) {
        out.clear();
        let (s, c) = theta.sin_cos();
        out.extend(
            self.cos_sin
                .iter()
                .map(|f| v2(c * f.x - s * f.y, s * f.x + c * f.y)),
        );
    }
}

/// Exact unicycle integration over `dt` s at constant `v` (m/s) and `omega`
/// (rad/s): a straight line for ω = 0, a circular arc otherwise.
pub fn integrate(pose: Pose, v: Real, omega: Real, dt: Real) -> Pose {
    let dth = omega * dt;
    let p = if dth.abs() < 1e-9 {
        // Second-order series of the arc: exact to rounding for tiny turns.
        let mid = pose.theta + 0.5 * dth;
        pose.p + unit(mid) * (v * dt)
    } else {
        let r = v / omega;
        let (s0, c0) = pose.theta.sin_cos();
        let (s1, c1) = (pose.theta + dth).sin_cos();
        pose.p + v2(r * (s1 - s0), -r * (c1 - c0))
    };
    Pose::new(p, crate::math::wrap_angle(pose.theta + dth))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::PI;

    #[test]
    fn straight_line_moves_v_dt() {
        let p = integrate(Pose::new(Vec2::ZERO, 0.0), 0.1, 0.0, 2.0);
        assert!((p.p - v2(0.2, 0.0)).length() < 1e-15);
        assert_eq!(p.theta, 0.0);
    }

    #[test]
    fn quarter_circle_is_exact() {
        // v = 1, ω = π/2 for 1 s: quarter circle of radius 2/π.
        let p = integrate(Pose::new(Vec2::ZERO, 0.0), 1.0, PI / 2.0, 1.0);
        let r = 2.0 / PI;
        assert!((p.p - v2(r, r)).length() < 1e-12, "{:?}", p.p);
        assert!((p.theta - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn many_small_arcs_equal_one_big_arc() {
        let mut p = Pose::new(v2(1.0, 2.0), 0.3);
        for _ in 0..1000 {
            p = integrate(p, 0.07, 0.4, 0.01);
        }
        let q = integrate(Pose::new(v2(1.0, 2.0), 0.3), 0.07, 0.4, 10.0);
        assert!((p.p - q.p).length() < 1e-10);
        assert!((p.theta - q.theta).abs() < 1e-10);
    }

    #[test]
    fn tiny_turn_matches_arc_formula() {
        let a = integrate(Pose::new(Vec2::ZERO, 0.1), 0.1, 1e-7, 0.05);
        let b = integrate(Pose::new(Vec2::ZERO, 0.1), 0.1, 1e-5, 0.05);
        assert!((a.p - b.p).length() < 1e-8);
    }

    #[test]
    fn rate_limited_commands_change_by_at_most_a_max_dt() {
        let r = RobotParams::default().limited();
        let dt = 0.05;
        let (mut v, mut w) = (0.0, 0.0);
        // A bang-bang command series: full speed, stop, hard turns.
        let cmds = [
            (0.117, 2.0),
            (0.117, -2.0),
            (0.0, 0.0),
            (0.2, 2.0),
            (0.0, -2.0),
        ];
        for k in 0..200 {
            let c = cmds[k % cmds.len()];
            let (v1, w1) = r.actuate((v, w), c, (0.0, 0.0), dt);
            assert!((v1 - v).abs() <= r.a_max * dt * (1.0 + 1e-12), "{k}");
            assert!((w1 - w).abs() <= r.alpha_max * dt * (1.0 + 1e-12), "{k}");
            assert!(v1 >= 0.0 && w1.abs() <= r.omega_max);
            (v, w) = (v1, w1);
        }
        // Reachable targets are hit exactly; 0 means no limit.
        assert_eq!(rate_limit(0.1, 0.11, 0.025), 0.11);
        assert_eq!(rate_limit(0.0, 0.117, 0.025), 0.025);
        assert_eq!(rate_limit(0.117, 0.0, 0.025), 0.117 - 0.025);
        assert_eq!(rate_limit(0.0, 0.117, 0.0), 0.117);
        let ideal = r.ideal();
        assert_eq!(
            ideal.actuate((0.0, 0.0), (0.117, -2.0), (1.0, 1.0), dt),
            (0.117, -2.0)
        );
    }

    #[test]
    fn limited_speed_ramps_then_integrates_exactly() {
        // From rest to 0.1 m/s at 0.5 m/s²: 0.025 m/s more per 0.05 s step,
        // so the speeds are 0.025, 0.05, 0.075, 0.1, 0.1, … and the path is
        // the sum of v·dt of the executed speeds.
        let r = RobotParams::default().limited();
        let (mut v, mut p) = (0.0, Pose::new(Vec2::ZERO, 0.0));
        let mut seen = Vec::new();
        for _ in 0..6 {
            v = r.actuate((v, 0.0), (0.1, 0.0), (0.0, 0.0), 0.05).0;
            p = integrate(p, v, 0.0, 0.05);
            seen.push(v);
        }
        let want = [0.025, 0.05, 0.075, 0.1, 0.1, 0.1];
        for (a, b) in seen.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{seen:?}");
        }
        let path: Real = want.iter().map(|v| v * 0.05).sum();
        assert!((p.p.x - path).abs() < 1e-15 && p.p.y == 0.0);
    }

    #[test]
    fn actuation_noise_moves_the_set_point_but_not_a_stop() {
        let r = RobotParams {
            v_sigma_rel: 0.1,
            omega_sigma: 0.1,
            a_max: 0.0,
            alpha_max: 0.0,
            ..RobotParams::default()
        };
        let (v, w) = r.actuate((0.1, 0.0), (0.1, 0.5), (1.0, -2.0), 0.05);
        assert!((v - 0.11).abs() < 1e-15 && (w - 0.3).abs() < 1e-15);
        // Relative on v: a creeping robot's speed error is as small.
        let (v, _) = r.actuate((0.001, 0.0), (0.001, 0.5), (1.0, 0.0), 0.05);
        assert!((v - 0.0011).abs() < 1e-15, "{v}");
        assert_eq!(
            r.actuate((0.1, 0.5), (0.0, 0.0), (1.0, -2.0), 0.05),
            (0.0, 0.0)
        );
        // No reversing, |ω| ≤ ω_max whatever the noise.
        let (v, w) = r.actuate((0.0, 0.0), (0.001, 1.99), (-15.0, 5.0), 0.05);
        assert_eq!((v, w), (0.0, r.omega_max));
    }

    #[test]
    fn noisy_range_clips_and_drops_out() {
        let r = RobotParams {
            range_sigma: 0.01,
            range_dropout: 0.25,
            ..RobotParams::default()
        };
        assert_eq!(
            r.noisy_range(0.11, 0.11, 3.0, 0.9),
            0.11,
            "a free ray stays free"
        );
        assert_eq!(r.noisy_range(0.05, 0.11, 3.0, 0.1), 0.11, "dropout");
        assert!((r.noisy_range(0.05, 0.11, 1.0, 0.5) - 0.06).abs() < 1e-15);
        assert_eq!(r.noisy_range(0.005, 0.11, -1.0, 0.5), 0.0);
        assert_eq!(r.noisy_range(0.105, 0.11, 1.0, 0.5), 0.11);
        let quiet = RobotParams::default();
        assert_eq!(quiet.noisy_range(0.05, 0.11, 3.0, 0.0), 0.05);
    }

    #[test]
    fn sensing_radius_spans_semi_axes() {
        let r = RobotParams::default();
        assert!((r.sense_radius(0.0) - 0.11).abs() < 1e-15);
        assert!((r.sense_radius(PI / 2.0) - 0.10).abs() < 1e-15);
        assert!((r.body_radius(PI) - 0.0275).abs() < 1e-15);
    }
}
