//! The scene perturbation: obstacle vertices displaced from the seed.

use super::*;
use crate::rng::Rng;

/// Largest scene perturbation, m.
pub const MAX_PERTURB: f64 = 0.5;

/// RNG stream of the scene perturbation (the start jitter uses 1, the
/// forest 7, parameter randomisation 11).
pub const PERTURB_STREAM: u64 = 13;

/// `p` displaced uniformly in a disc of radius `s`, from `seed` and the
/// point itself: the same point always moves the same way, so corners
/// shared by two obstacles stay shared. Rounded to 0.1 mm.
pub fn displace(p: [f64; 2], s: f64, seed: u64) -> [f64; 2] {
    let mut h = crate::math::Fnv1a::default();
    h.write_real(p[0]);
    h.write_real(p[1]);
    let mut rng = Rng::stream(seed ^ h.0, PERTURB_STREAM);
    let r = s * rng.unit().sqrt();
    let a = rng.range(0.0, crate::math::TAU);
    let q = |x: f64| (x * 1e4).round() / 1e4 + 0.0;
    [q(p[0] + r * a.cos()), q(p[1] + r * a.sin())]
}

/// Every obstacle vertex of `obstacles` displaced by [`displace`].
pub fn displace_obstacles(obstacles: &mut [ObstacleSpec], s: f64, seed: u64) {
    for o in obstacles {
        match o {
            ObstacleSpec::Polygon { points } | ObstacleSpec::Wall { points, .. } => {
                for p in points {
                    *p = displace(*p, s, seed);
                }
            }
            ObstacleSpec::Circle { center, .. } | ObstacleSpec::Rectangle { center, .. } => {
                *center = displace(*center, s, seed)
            }
        }
    }
}

/// A description with the perturbation that made the scene.
pub(crate) fn perturbed_description(d: &str, s: f64, seed: u64) -> String {
    let sep = if d.is_empty() { "" } else { "; " };
    format!("{d}{sep}perturbed by up to {s} m (seed {seed})")
}

impl Scenario {
    /// The scene with its perturbation applied: every obstacle vertex
    /// displaced by up to `perturb` m from `seed` ([`displace`]), `perturb`
    /// reset to 0 and the description saying so. Without a perturbation, a
    /// copy. Deterministic: the same seed gives the same scene bit for bit.
    pub fn perturbed(&self) -> Scenario {
        let mut sc = self.clone();
        if self.perturb > 0.0 {
            displace_obstacles(&mut sc.world.obstacles, self.perturb, self.seed);
            sc.perturb = 0.0;
            sc.description = perturbed_description(&self.description, self.perturb, self.seed);
        }
        sc
    }
}
