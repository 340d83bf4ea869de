//! Robots (ALGORITHM §1): unicycle kinematics integrated exactly over a
//! step, speed and turn-rate limits, an elliptical body and an elliptical
//! sensing zone swept by range rays.

use crate::geometry::{Ellipse, ellipse_radius};
use crate::math::{Pose, Real, TAU, Vec2, unit, v2};
use serde::{Deserialize, Serialize};

/// Physical robot parameters. Every field has a default; valid ranges are
/// checked by the scenario validator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Turn-rate limit ω_max, rad/s. Default 2.0; range (0, 20].
    pub omega_max: Real,
    /// Body semi-axis along the heading, m. Default 0.0275 (5.5 cm body); range (0, 1].
    pub body_a: Real,
    /// Body semi-axis across the heading, m. Default 0.025; range (0, 1].
    pub body_b: Real,
    /// Sensing-zone semi-axis along the heading a, m. Default 0.11; must exceed `body_a`.
    pub sense_a: Real,
    /// Sensing-zone semi-axis across the heading b, m. Default 0.10; must exceed `body_b`.
    pub sense_b: Real,
    /// Number of range rays N_r over the sensing ellipse. Default 32; range 4–1024.
    pub rays: usize,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            omega_max: 2.0,
            body_a: 0.0275,
            body_b: 0.025,
            sense_a: 0.11,
            sense_b: 0.10,
            rays: 32,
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
    fn sensing_radius_spans_semi_axes() {
        let r = RobotParams::default();
        assert!((r.sense_radius(0.0) - 0.11).abs() < 1e-15);
        assert!((r.sense_radius(PI / 2.0) - 0.10).abs() < 1e-15);
        assert!((r.body_radius(PI) - 0.0275).abs() < 1e-15);
    }
}
