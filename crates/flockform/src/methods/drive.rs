//! The formation's virtual unicycle (p_cm, ψ) near its goal (ALGORITHM §7):
//! slow to v ≤ 0.5 s⁻¹·distance, turn to the goal heading within 0.3 m,
//! stop within 2 cm. Shared by every method that moves a frame.

use crate::math::{Pose, Real, Vec2, angle_of, normalize_or, wrap_angle};

crate::declare_params! {
    /// Parameters of the formation's own motion.
    #[serde(deny_unknown_fields, default)]
    pub struct DriveParams {
        /// Heading gain k_ψ.
        k_psi: Real = 1.0, unit "1/s", gt 0, le 10;
        /// Turn-rate limit ψ̇_max.
        psi_rate_max: Real = 0.05, unit "rad/s", gt 0, le 2;
        /// Approach gain near the goal (v ≤ gain·distance).
        approach_gain: Real = 0.5, unit "1/s", gt 0, le 10;
        /// Distance within which the formation turns to the goal heading.
        align_radius: Real = 0.3, unit "m", ge 0, le 10;
        /// Distance within which the formation stops.
        stop_radius: Real = 0.02, unit "m", gt 0, le 1;
    }
}

/// Result of one drive step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveStep {
    /// Turn rate applied, rad/s.
    pub psi_rate: Real,
    /// Speed applied, m/s.
    pub speed: Real,
    /// Whether the frame is at its goal pose and still.
    pub settled: bool,
}

/// Heading change toward `target` (rad) over `dt`, limited: returns ψ̇.
pub fn turn_rate(psi: Real, target: Real, p: &DriveParams) -> Real {
    (p.k_psi * wrap_angle(target - psi)).clamp(-p.psi_rate_max, p.psi_rate_max)
}

/// The goal-approach speed limit at `dist` m from the goal, m/s.
pub fn approach_speed(dist: Real, p: &DriveParams) -> Real {
    p.approach_gain * dist
}

/// Moves a frame straight toward `toward` (FRF: the goal itself, or the
/// look-ahead point of its route), then onto `goal` once within
/// `align_radius` of it. Heading (ALGORITHM §6): the frame keeps its
/// heading and translates, and turns to the goal heading only within
/// `align_radius`; with `turn_to_travel` (route guidance) it turns toward
/// its direction of travel instead, so a rigid frame follows a route's
/// bends. Speed is `v_max`, capped so no point at distance `rho` from the
/// centre moves faster than `v_cap` (m/s).
#[allow(clippy::too_many_arguments)]
pub fn step_straight(
    frame: &mut Pose,
    goal: &Pose,
    toward: Vec2,
    turn_to_travel: bool,
    v_max: Real,
    v_cap: Real,
    rho: Real,
    p: &DriveParams,
    dt: Real,
) -> DriveStep {
    let to_goal = goal.p - frame.p;
    let dist = to_goal.length();
    let near = dist < p.align_radius;
    let to_aim = if near { to_goal } else { toward - frame.p };
    let target = if near {
        goal.theta
    } else if turn_to_travel {
        angle_of(to_aim)
    } else {
        frame.theta
    };
    let psi_rate = turn_rate(frame.theta, target, p);
    let heading_done = wrap_angle(goal.theta - frame.theta).abs() < 1e-3;
    if dist <= p.stop_radius {
        frame.p = goal.p;
        if heading_done {
            frame.theta = goal.theta;
            return DriveStep {
                psi_rate: 0.0,
                speed: 0.0,
                settled: true,
            };
        }
        frame.theta = wrap_angle(frame.theta + psi_rate * dt);
        return DriveStep {
            psi_rate,
            speed: 0.0,
            settled: false,
        };
    }
    let speed = v_max
        .min(approach_speed(dist, p))
        .min((v_cap - psi_rate.abs() * rho).max(0.0))
        .min(dist / dt);
    let dir = normalize_or(to_aim, Vec2::ZERO);
    frame.p += dir * speed * dt;
    frame.theta = wrap_angle(frame.theta + psi_rate * dt);
    DriveStep {
        psi_rate,
        speed,
        settled: false,
    }
}
