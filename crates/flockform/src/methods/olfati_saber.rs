//! Olfati-Saber flocking with obstacle avoidance: Algorithm 3 of
//! R. Olfati-Saber, "Flocking for multi-agent dynamic systems: algorithms
//! and theory", IEEE Trans. Automatic Control 51(3):401–420, 2006 (below
//! "\[OS06\]"; equation numbers are that paper's). A baseline group method
//! (project issue 4).
//!
//! # Model
//!
//! Every agent is an α-agent with double-integrator dynamics q̇_i = p_i,
//! ṗ_i = u_i (\[OS06\] eq. 1). Algorithm 3 (\[OS06\] eq. 59) is
//!
//! u_i = u_i^α + u_i^β + u_i^γ, with
//!
//! - u_i^α = c1^α Σ_{j∈N_i} φ_α(‖q_j − q_i‖_σ) n_ij + c2^α Σ_{j∈N_i} a_ij(q) (p_j − p_i),
//!   N_i = {j : ‖q_j − q_i‖ < r} (\[OS06\] eq. 2), n_ij = σ_ε(q_j − q_i)
//!   (\[OS06\] eq. 23), a_ij(q) = ρ_h(‖q_j − q_i‖_σ / r_α) (\[OS06\] eq. 11);
//! - u_i^β = c1^β Σ_{k∈N_i^β} φ_β(‖q̂_{i,k} − q_i‖_σ) n̂_{i,k} +
//!   c2^β Σ_{k∈N_i^β} b_{i,k}(q) (p̂_{i,k} − p_i), n̂_{i,k} = σ_ε(q̂_{i,k} − q_i),
//!   b_{i,k} = ρ_{h_β}(‖q̂_{i,k} − q_i‖_σ / d_β), N_i^β = {k : ‖q̂_{i,k} − q_i‖ < r'};
//! - u_i^γ = −c1^γ σ₁(q_i − q_r) − c2^γ (p_i − p_r) (navigational feedback
//!   to the γ-agent (q_r, p_r)).
//!
//! Primitives (\[OS06\] §II–§VII):
//!
//! - σ-norm ‖z‖_σ = (1/ε)(√(1 + ε‖z‖²) − 1) (eq. 8), its gradient
//!   σ_ε(z) = z / √(1 + ε‖z‖²) = z / (1 + ε‖z‖_σ) (eq. 9);
//! - bump ρ_h(z) = 1 on [0, h), ½(1 + cos(π (z − h)/(1 − h))) on [h, 1], 0
//!   beyond (eq. 10);
//! - action φ_α(z) = ρ_h(z / r_α) φ(z − d_α), φ(z) = ½((a + b) σ₁(z + c) + (a − b)),
//!   σ₁(z) = z / √(1 + z²), c = |a − b| / √(4ab), 0 < a ≤ b (eqs. 15–16),
//!   r_α = ‖r‖_σ, d_α = ‖d‖_σ; φ_α(d_α) = 0 when a = b;
//! - obstacle action φ_β(z) = ρ_{h_β}(z / d_β)(σ₁(z − d_β) − 1) (eq. 56),
//!   d_β = ‖d'‖_σ, r_β = ‖r'‖_σ: repulsive only;
//! - β-agent on a wall (hyperplane with unit normal a_k through y_k):
//!   q̂ = P q_i + (I − P) y_k, p̂ = P p_i, P = I − a_k a_kᵀ (eq. 52); on a
//!   sphere of radius R_k at y_k: μ = R_k/‖q_i − y_k‖, a_k = (q_i − y_k)/‖q_i − y_k‖,
//!   q̂ = μ q_i + (1 − μ) y_k, p̂ = μ P p_i (eq. 51).
//!
//! # Adaptation to this simulator
//!
//! - **Units.** The σ-norm is not scale-invariant, so the paper's constants
//!   (d = 7, r = 1.2d, d' = 0.6d, r' = 1.2d', ε = 0.1, §VIII) only mean the
//!   same thing in the paper's length unit. Lengths are therefore measured in
//!   units of L = d/7 m (d in metres, default 0.25 m, so L ≈ 3.6 cm) inside
//!   every formula; u_i comes out in L/s² and is converted back to m/s².
//! - **β-agents from range sensing.** The agent knows no obstacle list: it
//!   casts `beta_rays` rays (evenly spread, ray 0 along its heading) of
//!   length r' into the world. Each hit point y_k is taken as a point on a
//!   wall whose normal a_k is estimated from the neighbouring rays' hits
//!   (the perpendicular of the chord y_{k+1} − y_{k−1}, or of a one-sided
//!   chord, oriented toward the agent). An isolated hit (no neighbouring
//!   hits) is a zero-radius sphere: μ = 0, q̂ = y_k, p̂ = 0 (eq. 51). β-agents
//!   whose projections q̂ lie within 1 cm of an earlier one are the same wall
//!   seen by several rays and are counted once, as the paper has one
//!   β-agent per obstacle.
//! - **Velocity state.** p_i is the method's own per-agent desired velocity:
//!   each step p_i ← clip(p_i + u_i Δt, v_a) (explicit Euler, all agents from
//!   the same snapshot), and p_i is given to the planner as
//!   [`Guidance::Velocity`]; the unicycle then tracks it, and the planner's
//!   range-sensing avoidance stays as a last resort. Positions q_i are the
//!   agents' real positions.
//! - **γ-agents.** Each agent's γ-agent is its own goal point, at rest
//!   (q_r = g_i, p_r = 0), so the flock migrates to the goal layout. The
//!   paper's γ-agent is one moving point shared by the flock; a static
//!   per-agent one is what lets every agent settle on its goal circle.
//! - **Parking.** Within `stop_radius` of its goal an agent parks (p_i = 0,
//!   holds its position; the planner answers v = ω = 0) until it leaves its
//!   goal circle: without it the double integrator would orbit the goal at
//!   the scale of the unicycle's turning and the run would not end.

use super::{GroupContext, GroupMethod, GroupSample, OwnGoals};
use crate::math::{Aabb, Pose, Real, Vec2, perp, unit};
use crate::planner::Guidance;
use crate::spatial::{Scratch, for_each_agent, group_neighbours};
use crate::world::{Candidates, World};

/// The paper's inter-agent distance d in its own length unit (\[OS06\] §VIII).
pub const PAPER_D: Real = 7.0;

crate::declare_params! {
    /// Olfati-Saber parameters (`[method.olfati_saber]`). Lengths in metres.
    #[serde(deny_unknown_fields, default)]
    pub struct OlfatiSaberParams {
        /// Desired inter-agent distance d (the paper's d = 7; sets the unit
        /// L = d/7).
        d: Real = 0.25, unit "m", gt 0, le 10;
        /// Interaction range r (paper: 1.2 d); must exceed `d`.
        r: Real = 0.30, unit "m", gt 0, le 10;
        /// Desired agent–obstacle distance d' (paper: 0.6 d).
        d_beta: Real = 0.15, unit "m", gt 0, le 10;
        /// Obstacle sensing range r' (paper: 1.2 d'); must exceed `d_beta`.
        r_beta: Real = 0.18, unit "m", gt 0, le 10;
        /// σ-norm parameter ε (eq. 8), in the paper's unit.
        epsilon: Real = 0.1, unit "1", gt 0, le 1;
        /// Action-function gain a (eq. 16); a ≤ b.
        a: Real = 5.0, unit "1", gt 0, le 100;
        /// Action-function gain b (eq. 16); b ≥ a.
        b: Real = 5.0, unit "1", gt 0, le 100;
        /// Bump parameter h of φ_α and a_ij (eq. 10); below 1, as the bump
        /// divides by 1 − h.
        h_alpha: Real = 0.2, unit "1", gt 0, lt 1;
        /// Bump parameter h of φ_β and b_ik (eq. 10); below 1.
        h_beta: Real = 0.9, unit "1", gt 0, lt 1;
        /// Gradient gain c1^α of u^α (dimensionless in the paper's unit).
        c1_alpha: Real = 1.0, unit "1/s²", ge 0, le 1000;
        /// Consensus gain c2^α of u^α.
        c2_alpha: Real = 2.0, unit "1/s", ge 0, le 1000;
        /// Gradient gain c1^β of u^β.
        c1_beta: Real = 10.0, unit "1/s²", ge 0, le 1000;
        /// Consensus gain c2^β of u^β (2√c1^β).
        c2_beta: Real = 6.3, unit "1/s", ge 0, le 1000;
        /// Navigation gain c1^γ (σ₁ saturates at 1, so this is the largest
        /// pull toward the goal).
        c1_gamma: Real = 3.0, unit "L/s²", gt 0, le 1000;
        /// Navigation damping c2^γ. The free cruise speed is c1^γ/c2^γ L/s,
        /// which must exceed v_a/L for agents to reach v_a.
        c2_gamma: Real = 1.2, unit "1/s", ge 0, le 1000;
        /// Rays cast for β-agents (evenly spread, length r').
        beta_rays: usize = 32, unit "count", ge 4, le 1024;
        /// Park within this distance of the goal point.
        stop_radius: Real = 0.02, unit "m", gt 0, le 1;
    }
}

/// σ-norm of a scalar distance z ≥ 0 (eq. 8).
pub fn sigma_norm(z: Real, eps: Real) -> Real {
    ((1.0 + eps * z * z).sqrt() - 1.0) / eps
}

/// σ-norm of a vector (eq. 8).
pub fn sigma_norm_v(z: Vec2, eps: Real) -> Real {
    sigma_norm(z.length(), eps)
}

/// Gradient of the σ-norm, σ_ε(z) = z / √(1 + ε‖z‖²) (eq. 9).
pub fn sigma_grad(z: Vec2, eps: Real) -> Vec2 {
    z / (1.0 + eps * z.length_squared()).sqrt()
}

/// Bump function ρ_h (eq. 10).
pub fn bump(z: Real, h: Real) -> Real {
    if z < 0.0 {
        0.0
    } else if z < h {
        1.0
    } else if z <= 1.0 {
        0.5 * (1.0 + (crate::math::PI * (z - h) / (1.0 - h)).cos())
    } else {
        0.0
    }
}

/// σ₁(z) = z / √(1 + z²) (eq. 16), scalar.
pub fn sigma1(z: Real) -> Real {
    z / (1.0 + z * z).sqrt()
}

/// σ₁(z) = z / √(1 + ‖z‖²), vector (Algorithm 3's γ term).
pub fn sigma1_v(z: Vec2) -> Vec2 {
    z / (1.0 + z.length_squared()).sqrt()
}

/// The uneven sigmoid φ(z) = ½((a + b) σ₁(z + c) + (a − b)),
/// c = |a − b| / √(4ab) (eq. 16); φ(0) = 0.
pub fn phi(z: Real, a: Real, b: Real) -> Real {
    let c = (a - b).abs() / (4.0 * a * b).sqrt();
    0.5 * ((a + b) * sigma1(z + c) + (a - b))
}

/// Action function φ_α(z) = ρ_h(z / r_α) φ(z − d_α) (eq. 15); z, r_α, d_α
/// are σ-norms.
pub fn phi_alpha(z: Real, r_alpha: Real, d_alpha: Real, h: Real, a: Real, b: Real) -> Real {
    bump(z / r_alpha, h) * phi(z - d_alpha, a, b)
}

/// Obstacle action φ_β(z) = ρ_h(z / d_β)(σ₁(z − d_β) − 1) (eq. 56); ≤ 0.
pub fn phi_beta(z: Real, d_beta: Real, h: Real) -> Real {
    bump(z / d_beta, h) * (sigma1(z - d_beta) - 1.0)
}

/// A β-agent: position q̂ and velocity p̂ (same units as the agent's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BetaAgent {
    /// Projected position q̂.
    pub q: Vec2,
    /// Projected velocity p̂.
    pub p: Vec2,
}

/// β-agent of an agent at `q` with velocity `p` on a wall through `y` with
/// unit normal `a` (eq. 52): q̂ = P q + (I − P) y, p̂ = P p, P = I − a aᵀ.
pub fn beta_on_wall(q: Vec2, p: Vec2, y: Vec2, a: Vec2) -> BetaAgent {
    BetaAgent {
        q: q - a * a.dot(q - y),
        p: p - a * a.dot(p),
    }
}

/// β-agent on a sphere of radius `radius` centred at `y` (eq. 51).
pub fn beta_on_sphere(q: Vec2, p: Vec2, y: Vec2, radius: Real) -> BetaAgent {
    let d = (q - y).length();
    let mu = radius / d;
    let a = (q - y) / d;
    BetaAgent {
        q: q * mu + y * (1.0 - mu),
        p: (p - a * a.dot(p)) * mu,
    }
}

/// The constants of Algorithm 3 in the paper's unit L = d/7.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    /// Metres per paper unit.
    unit: Real,
    r: Real,
    r_alpha: Real,
    d_alpha: Real,
    r_beta: Real,
    d_beta: Real,
}

impl Derived {
    fn of(p: &OlfatiSaberParams) -> Self {
        let unit = p.d / PAPER_D;
        let e = p.epsilon;
        Self {
            unit,
            r: p.r / unit,
            r_alpha: sigma_norm(p.r / unit, e),
            d_alpha: sigma_norm(PAPER_D, e),
            r_beta: p.r_beta / unit,
            d_beta: sigma_norm(p.d_beta / unit, e),
        }
    }
}

/// Olfati-Saber Algorithm 3 over a group, each agent's γ-agent its goal.
#[derive(Clone, Debug)]
pub struct OlfatiSaber {
    params: OlfatiSaberParams,
    k: Derived,
    own: OwnGoals,
    v_a: Real,
    /// Desired velocity p_i of every agent, m/s.
    vel: Vec<Vec2>,
    /// The next velocities (scratch, swapped with `vel`).
    next: Scratch<Vec<Vec2>>,
    /// Per chunk of agents (scratch).
    scratch: Scratch<Vec<OsScratch>>,
}

/// One chunk's buffers for [`OlfatiSaber`]'s per-agent pass.
#[derive(Clone, Debug, Default)]
struct OsScratch {
    near: Vec<u32>,
    cand: Candidates,
    hits: Vec<Option<Vec2>>,
    betas: Vec<BetaAgent>,
}

impl OlfatiSaber {
    /// The method for agents with goal points `goals` (m), goal circles of
    /// `goal_radius` m and agent speed `v_a` m/s.
    pub fn new(params: OlfatiSaberParams, goals: Vec<Vec2>, goal_radius: Real, v_a: Real) -> Self {
        let n = goals.len();
        Self {
            k: Derived::of(&params),
            own: OwnGoals::new(goals, goal_radius, params.stop_radius),
            params,
            v_a,
            vel: vec![Vec2::ZERO; n],
            next: Scratch(vec![Vec2::ZERO; n]),
            scratch: Scratch::default(),
        }
    }

    /// The agents' desired velocities p_i, m/s.
    pub fn velocities(&self) -> &[Vec2] {
        &self.vel
    }

    /// The β-agents agent `pose` (velocity `p`, m/s) senses in `world`, in
    /// metres and m/s, into `s.betas`.
    fn sense_betas(&self, world: &World, pose: &Pose, p: Vec2, s: &mut OsScratch) {
        let pr = &self.params;
        let n = pr.beta_rays;
        let reach = pr.r_beta;
        world.query(&Aabb::around(pose.p, reach), &mut s.cand);
        s.hits.clear();
        for k in 0..n {
            let dir = unit(pose.theta + crate::math::TAU * k as Real / n as Real);
            let hit = world
                .ray_cast_in(&s.cand, pose.p, dir, reach)
                .filter(|&t| t > 1e-9)
                .map(|t| pose.p + dir * t);
            s.hits.push(hit);
        }
        s.betas.clear();
        for k in 0..n {
            let Some(y) = s.hits[k] else { continue };
            let prev = s.hits[(k + n - 1) % n];
            let next = s.hits[(k + 1) % n];
            let chord = match (prev, next) {
                (Some(a), Some(b)) => Some(b - a),
                (Some(a), None) => Some(y - a),
                (None, Some(b)) => Some(b - y),
                (None, None) => None,
            };
            let away = pose.p - y;
            let beta = match chord.filter(|c| c.length() > 1e-9) {
                Some(c) => {
                    let mut a = perp(c).normalize();
                    if a.dot(away) < 0.0 {
                        a = -a;
                    }
                    beta_on_wall(pose.p, p, y, a)
                }
                None => beta_on_sphere(pose.p, p, y, 0.0),
            };
            if (beta.q - pose.p).length() >= reach
                || s.betas.iter().any(|b| (b.q - beta.q).length() < 0.01)
            {
                continue;
            }
            s.betas.push(beta);
        }
    }

    /// u_i (m/s²) of agent `i` from the snapshot (α-agents: the group's
    /// agents from the step's shared index, in ascending id order).
    fn accel(&self, ctx: &GroupContext<'_>, i: usize, s: &mut OsScratch) -> Vec2 {
        let pr = &self.params;
        let k = self.k;
        let l = k.unit;
        let eps = pr.epsilon;
        let me = ctx.poses[i];
        let q = me.p / l;
        let p = self.vel[i] / l;
        // α-agents (eqs. 11, 15, 23).
        let mut u_alpha = Vec2::ZERO;
        let area = Aabb::around(me.p, pr.r);
        group_neighbours(ctx.index, area, ctx.first, ctx.poses.len(), i, &mut s.near);
        for &j in &s.near {
            let j = j as usize;
            let z = ctx.poses[j].p / l - q;
            if z.length() >= k.r {
                continue;
            }
            let s = sigma_norm_v(z, eps);
            u_alpha += sigma_grad(z, eps)
                * (pr.c1_alpha * phi_alpha(s, k.r_alpha, k.d_alpha, pr.h_alpha, pr.a, pr.b));
            u_alpha += (self.vel[j] / l - p) * (pr.c2_alpha * bump(s / k.r_alpha, pr.h_alpha));
        }
        // β-agents (eqs. 51, 52, 56).
        self.sense_betas(ctx.world, &me, self.vel[i], s);
        let mut u_beta = Vec2::ZERO;
        for b in &s.betas {
            let z = b.q / l - q;
            if z.length() >= k.r_beta {
                continue;
            }
            let s = sigma_norm_v(z, eps);
            u_beta += sigma_grad(z, eps) * (pr.c1_beta * phi_beta(s, k.d_beta, pr.h_beta));
            u_beta += (b.p / l - p) * (pr.c2_beta * bump(s / k.d_beta, pr.h_beta));
        }
        // γ-agent: the goal point, at rest; with route guidance the agent's
        // look-ahead point on the group's route until the route's end is near.
        let gamma = ctx.guide.map_or(self.own.goals[i], |guide| {
            guide.aim_for(me.p, self.own.goals[i])
        });
        let u_gamma = -sigma1_v(q - gamma / l) * pr.c1_gamma - p * pr.c2_gamma;
        (u_alpha + u_beta + u_gamma) * l
    }
}

impl GroupMethod for OlfatiSaber {
    fn clone_box(&self) -> Box<dyn GroupMethod> {
        Box::new(self.clone())
    }
    fn name(&self) -> &'static str {
        "olfati-saber"
    }
    fn agent_speed(&self) -> Real {
        self.v_a
    }
    fn update(&mut self, ctx: &GroupContext<'_>, guidance: &mut [Guidance]) {
        let poses = ctx.poses;
        self.own.update(poses);
        // Per agent (in parallel above the threshold), all from the same
        // snapshot of velocities: each writes only its own next velocity.
        let mut next = std::mem::take(&mut self.next.0);
        // Empty after a checkpoint's clone: every slot is written below.
        next.resize(poses.len(), Vec2::ZERO);
        let mut scratch = std::mem::take(&mut self.scratch.0);
        let this = &*self;
        for_each_agent(&mut next[..], &mut scratch, ctx.parallel, |i, out, s| {
            *out = if this.own.parked[i] {
                Vec2::ZERO
            } else {
                let v = this.vel[i] + this.accel(ctx, i, s) * ctx.dt;
                let len = v.length();
                if len > this.v_a {
                    v * (this.v_a / len)
                } else {
                    v
                }
            };
        });
        self.scratch.0 = scratch;
        self.next.0 = std::mem::replace(&mut self.vel, next);
        for (i, g) in guidance.iter_mut().enumerate() {
            *g = if self.own.parked[i] {
                Guidance::Reference {
                    p: poses[i].p,
                    v: Vec2::ZERO,
                }
            } else {
                Guidance::Velocity(self.vel[i])
            };
        }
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
    use crate::math::{Aabb, v2};
    use crate::world::Obstacle;

    const EPS: Real = 0.1;

    #[test]
    fn sigma_norm_and_its_gradient() {
        // ‖z‖_σ = (√(1 + ε‖z‖²) − 1)/ε: 0 at 0, ≈ ‖z‖²/2 near 0, ≈ ‖z‖/√ε far.
        assert_eq!(sigma_norm(0.0, EPS), 0.0);
        assert!((sigma_norm(7.0, EPS) - (5.9f64.sqrt() - 1.0) / 0.1).abs() < 1e-12);
        assert!((sigma_norm(1e-3, EPS) - 0.5e-6).abs() < 1e-12);
        // The gradient matches central differences of the σ-norm, and equals
        // z/(1 + ε‖z‖_σ).
        for z in [v2(0.3, -0.2), v2(7.0, 0.0), v2(-4.0, 9.0)] {
            let g = sigma_grad(z, EPS);
            let h = 1e-6;
            let fd = v2(
                (sigma_norm_v(z + v2(h, 0.0), EPS) - sigma_norm_v(z - v2(h, 0.0), EPS)) / (2.0 * h),
                (sigma_norm_v(z + v2(0.0, h), EPS) - sigma_norm_v(z - v2(0.0, h), EPS)) / (2.0 * h),
            );
            assert!((g - fd).length() < 1e-7, "{g:?} vs {fd:?}");
            let alt = z / (1.0 + EPS * sigma_norm_v(z, EPS));
            assert!((g - alt).length() < 1e-12);
        }
        // Bounded by 1/√ε.
        assert!(sigma_grad(v2(1e6, 0.0), EPS).length() < 1.0 / EPS.sqrt());
    }

    #[test]
    fn bump_function_values() {
        for h in [0.2, 0.9] {
            assert_eq!(bump(0.0, h), 1.0);
            assert_eq!(bump(0.5 * h, h), 1.0);
            assert_eq!(bump(h, h), 1.0, "continuous at h");
            assert!(bump(1.0, h).abs() < 1e-15, "0 at 1");
            assert_eq!(bump(1.01, h), 0.0);
            let mid = 0.5 * (1.0 + h);
            assert!((bump(mid, h) - 0.5).abs() < 1e-12, "½ halfway from h to 1");
            // Monotone on [h, 1].
            let mut prev = 1.0;
            for k in 0..=100 {
                let z = h + (1.0 - h) * k as Real / 100.0;
                let b = bump(z, h);
                assert!(b <= prev + 1e-15);
                prev = b;
            }
        }
    }

    #[test]
    fn phi_alpha_vanishes_at_d_and_changes_sign() {
        let p = OlfatiSaberParams::default();
        let k = Derived::of(&p);
        let f = |dist: Real| {
            phi_alpha(
                sigma_norm(dist, EPS),
                k.r_alpha,
                k.d_alpha,
                p.h_alpha,
                p.a,
                p.b,
            )
        };
        assert!(f(PAPER_D).abs() < 1e-12, "φ_α(d_α) = 0 for a = b");
        assert!(f(0.9 * PAPER_D) < 0.0, "closer than d: repulsive");
        assert!(f(0.5 * PAPER_D) < f(0.9 * PAPER_D), "more so when closer");
        assert!(f(1.1 * PAPER_D) > 0.0, "between d and r: attractive");
        assert_eq!(f(1.2 * PAPER_D + 0.01), 0.0, "beyond r: no interaction");
        // Uneven sigmoid (a < b): φ(0) = 0 still, so φ_α(d_α) = 0.
        assert!(phi(0.0, 2.0, 5.0).abs() < 1e-12);
        assert!(phi(1.0, 2.0, 5.0) > 0.0 && phi(-1.0, 2.0, 5.0) < 0.0);
        // φ_β is repulsive within d_β and zero beyond.
        assert!(phi_beta(0.5 * k.d_beta, k.d_beta, p.h_beta) < 0.0);
        assert_eq!(phi_beta(1.01 * k.d_beta, k.d_beta, p.h_beta), 0.0);
    }

    #[test]
    fn beta_agents_project_onto_walls_and_spheres() {
        // Wall y = 0 (normal +y), agent at (1, 2) moving (3, −4).
        let b = beta_on_wall(v2(1.0, 2.0), v2(3.0, -4.0), v2(7.0, 0.0), v2(0.0, 1.0));
        assert!((b.q - v2(1.0, 0.0)).length() < 1e-12);
        assert!((b.p - v2(3.0, 0.0)).length() < 1e-12);
        // Sphere radius 1 at the origin, agent at (3, 0) moving (1, 1).
        let b = beta_on_sphere(v2(3.0, 0.0), v2(1.0, 1.0), Vec2::ZERO, 1.0);
        assert!((b.q - v2(1.0, 0.0)).length() < 1e-12);
        assert!((b.p - v2(0.0, 1.0 / 3.0)).length() < 1e-12);
    }

    #[test]
    fn senses_one_beta_agent_per_straight_wall() {
        // A wall 0.1 m to the agent's left.
        let world = World::new(
            Aabb::from_corners(v2(-5.0, -5.0), v2(5.0, 5.0)),
            &[Obstacle::Rectangle {
                center: v2(0.0, 0.6),
                size: v2(4.0, 1.0),
                angle: 0.0,
            }],
        );
        let m = OlfatiSaber::new(
            OlfatiSaberParams::default(),
            vec![v2(3.0, 0.0)],
            0.05,
            0.075,
        );
        let pose = Pose::new(Vec2::ZERO, 0.0);
        let mut s = OsScratch::default();
        m.sense_betas(&world, &pose, v2(0.05, 0.02), &mut s);
        assert_eq!(s.betas.len(), 1, "{:?}", s.betas);
        assert!((s.betas[0].q - v2(0.0, 0.1)).length() < 1e-9);
        assert!((s.betas[0].p - v2(0.05, 0.0)).length() < 1e-12);
        // The resulting acceleration pushes away from the wall (−y).
        let poses = [pose];
        let speeds = [0.0];
        let robot = crate::robot::RobotParams::default();
        let mut index = crate::spatial::AgentIndex::new(0.3);
        index.rebuild(&poses);
        let ctx = GroupContext {
            world: &world,
            t: 0.0,
            dt: 0.05,
            poses: &poses,
            speeds: &speeds,
            robot: &robot,
            aim: None,
            guide: None,
            index: &index,
            first: 0,
            parallel: false,
            others: None,
            noise_key: [0; 3],
        };
        let u = m.accel(&ctx, 0, &mut s);
        assert!(u.y < 0.0, "{u:?}");
    }
}
