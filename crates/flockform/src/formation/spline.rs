//! Cardinal cubic (CC) spline boundary and its bounding force (paper §IV-B,
//! eqs. 5–6; ALGORITHM.md §4.1).
//!
//! A closed cardinal cubic spline through the 8 control nodes (indices
//! mod 8), eq. (5), sampled at `per_pair` equidistant parameter values
//! between each pair of knots, gives the discrete formation border. Agents
//! that come within `δL` of it are pushed toward the formation centre by
//! the bounding force of eq. (6), except toward a wall they sense.

use crate::geometry::{Polygon, point_in_polygon};
use crate::math::{Real, Vec2, normalize_or};

crate::declare_params! {
    /// Cardinal spline parameters (ALGORITHM.md §4.1).
    #[derive(Copy)]
    #[serde(default, deny_unknown_fields)]
    pub struct SplineParams {
        /// Tension `τ` of eq. (5): the tangent at knot `i` is
        /// `τ (p_{i+1} − p_{i−1})` (0 = the control polygon, 0.5 = Catmull–Rom).
        tension: Real = 0.3, unit "1", ge 0, le 1;
        /// Intermediate points per knot pair (the paper's 5 give
        /// `8·(5 + 1) = 48` border points; 0 would leave only the knots).
        per_pair: usize = 5, unit "count", ge 1, le 100;
    }
}

/// One piece of the cardinal cubic spline, eq. (5): the point at parameter
/// `s ∈ [0, 1]` between knots `p1` (`s = 0`) and `p2` (`s = 1`), with
/// neighbours `p0` (before `p1`) and `p3` (after `p2`):
/// `σ(s) = [1 s s² s³] M [p0 p1 p2 p3]ᵀ`,
/// `M = [[0,1,0,0], [−τ,0,τ,0], [2τ,τ−3,3−2τ,−τ], [−τ,2−τ,τ−2,τ]]`.
///
/// - `tau`: tension, dimensionless; default 0.3; valid `[0, 1]`.
/// - `s`: parameter, dimensionless, `[0, 1]`.
#[inline]
pub fn cardinal_point(p0: Vec2, p1: Vec2, p2: Vec2, p3: Vec2, tau: Real, s: Real) -> Vec2 {
    let (s2, s3) = (s * s, s * s * s);
    let c0 = -tau * s + 2.0 * tau * s2 - tau * s3;
    let c1 = 1.0 + (tau - 3.0) * s2 + (2.0 - tau) * s3;
    let c2 = tau * s + (3.0 - 2.0 * tau) * s2 + (tau - 2.0) * s3;
    let c3 = -tau * s2 + tau * s3;
    c0 * p0 + c1 * p1 + c2 * p2 + c3 * p3
}

/// Closed cardinal cubic spline through the 8 control nodes, eq. (5),
/// written into `out` (cleared first; no allocation once it has capacity
/// `8·(per_pair + 1)`). Same frame as `nodes` (normally the body frame).
///
/// Order: knot 0, the `per_pair` points at `s = j/(per_pair + 1)` toward
/// knot 1, knot 1, …, the points between knot 7 and knot 0. Total
/// `8·(per_pair + 1)` points, knots included; the polyline is closed
/// implicitly (last point → first).
///
/// - `nodes`: control nodes (knots), m.
/// - `params`: tension and sampling, see [`SplineParams`].
pub fn spline_points(nodes: &[Vec2; 8], params: &SplineParams, out: &mut Vec<Vec2>) {
    out.clear();
    let k = params.per_pair + 1;
    for i in 0..8 {
        let (p0, p1, p2, p3) = (
            nodes[(i + 7) % 8],
            nodes[i],
            nodes[(i + 1) % 8],
            nodes[(i + 2) % 8],
        );
        out.push(p1);
        for j in 1..k {
            out.push(cardinal_point(
                p0,
                p1,
                p2,
                p3,
                params.tension,
                j as Real / k as Real,
            ));
        }
    }
}

/// How a boundary exit relates to the spline polygon's sampling (for
/// metrics only; see `docs/METRICS.md`, "Boundary exits").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplineExit {
    /// The agent is outside the sampled polygon but inside the same spline
    /// sampled `refine`× finer: it crossed a chord between two sample points
    /// where the curve lies outside the chord (it slipped out between
    /// samples, the paper's mechanism). False: outside the fine curve too,
    /// so polygon and curve agree where it crossed.
    pub between_samples: bool,
    /// No border point lay within `δL` of the agent's previous position:
    /// the bounding force of eq. (6), which sees only the discrete points,
    /// was off on the step that took it out (a gap in the charges).
    pub force_gap: bool,
}

/// Classifies a boundary exit (for metrics only, on exit events; allocates
/// the fine polygon, `8·(per_pair + 1)·refine` points).
///
/// - `nodes`: the control nodes the border was fitted through, m (the
///   border's frame).
/// - `params`: tension and sampling the border was fitted with.
/// - `border`: the sampled border ([`spline_points`] of `nodes`), m.
/// - `delta_l`: the bounding-force threshold `δL`, m.
/// - `refine`: fine samples per border edge, ≥ 1 (1 gives the border
///   itself, so `between_samples` is false).
/// - `p`: the agent's position, outside `border`, m.
/// - `before`: its position one step earlier, m.
pub fn spline_exit(
    nodes: &[Vec2; 8],
    params: &SplineParams,
    border: &[Vec2],
    delta_l: Real,
    refine: usize,
    p: Vec2,
    before: Vec2,
) -> SplineExit {
    let fine_params = SplineParams {
        per_pair: (params.per_pair + 1) * refine.max(1) - 1,
        ..*params
    };
    let mut fine = Polygon { pts: Vec::new() };
    spline_points(nodes, &fine_params, &mut fine.pts);
    SplineExit {
        between_samples: point_in_polygon(p, &fine),
        force_gap: border_distance(before, border) >= delta_l,
    }
}

crate::declare_params! {
    /// Bounding-force parameters of eq. (6) (ALGORITHM.md §4.1, choice).
    #[derive(Copy)]
    #[serde(default, deny_unknown_fields)]
    pub struct BoundParams {
        /// Threshold `δL`: the force acts only when the agent is closer than
        /// this to the border (default: the agent's sensing semi-axis `b`).
        delta_l: Real = 0.10, unit "m", gt 0, le 10;
        /// Floor `L_min` of the distance in the denominator (caps the force
        /// at `K_r / L_min`).
        l_min: Real = 0.01, unit "m", gt 0, le 1;
        /// Gain `K_r`, in units of the steer force times metres (default
        /// `K_s·δL/2` with `K_s = 1`, so the force peaks at `5·K_s`).
        k_r: Real = 0.05, unit "m", ge 0, le 100;
    }
}

/// Distance from `p` to the nearest of the discrete `border` points, m
/// (`∞` for an empty border). This is `L_a` of eq. (6).
pub fn border_distance(p: Vec2, border: &[Vec2]) -> Real {
    border
        .iter()
        .map(|b| b.distance_squared(p))
        .fold(Real::INFINITY, Real::min)
        .sqrt()
}

/// Bounding force of eq. (6) on one agent (ALGORITHM.md §4.1):
/// `F_b = K_r (p_cm − p_ae) / (‖p_cm − p_ae‖ · max(L_a, L_min))` when
/// `L_a < δL`, else 0, where `L_a` is the agent's distance to the nearest
/// border point ([`border_distance`]). All points in one common frame.
///
/// The boundary may never push an agent into a sensed wall: with an
/// `escape_normal` `n̂` (the §2 escape normal, unit, pointing away from the
/// obstacle), the part toward the obstacle is removed,
/// `F_b ← F_b − min(0, F_b·n̂)·n̂`.
///
/// - `p_agent`: agent position, m (for `L_a`).
/// - `p_ae`: the agent's steer point, m (for the direction).
/// - `p_cm`: formation centre, m.
/// - `border`: discrete border points (from [`spline_points`]), m.
/// - `params`: `δL`, `L_min`, `K_r`, see [`BoundParams`].
/// - `escape_normal`: `Some(n̂)` when the agent senses an obstacle.
///
/// Returns zero when `p_ae` coincides with `p_cm` or the border is empty.
pub fn bounding_force(
    p_agent: Vec2,
    p_ae: Vec2,
    p_cm: Vec2,
    border: &[Vec2],
    params: BoundParams,
    escape_normal: Option<Vec2>,
) -> Vec2 {
    let l_a = border_distance(p_agent, border);
    if l_a.is_nan() || l_a >= params.delta_l {
        return Vec2::ZERO;
    }
    let dir = normalize_or(p_cm - p_ae, Vec2::ZERO);
    let mut f = dir * (params.k_r / l_a.max(params.l_min));
    if let Some(n) = escape_normal {
        let n = normalize_or(n, Vec2::ZERO);
        f -= f.dot(n).min(0.0) * n;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::morph::nominal_nodes;
    use crate::math::v2;

    fn nodes() -> [Vec2; 8] {
        let mut n = nominal_nodes(1.10, 1.00);
        // Not symmetric, to exercise every term.
        n[1] *= 0.7;
        n[6] *= 1.3;
        n[3] *= 0.5;
        n
    }

    #[test]
    fn passes_through_knots_and_counts() {
        let n = nodes();
        let p = SplineParams::default();
        let mut out = Vec::new();
        spline_points(&n, &p, &mut out);
        assert_eq!(out.len(), 48);
        for i in 0..8 {
            assert_eq!(out[6 * i], n[i]);
            // The piece evaluated at s = 1 lands on the next knot.
            let q = cardinal_point(
                n[(i + 7) % 8],
                n[i],
                n[(i + 1) % 8],
                n[(i + 2) % 8],
                0.3,
                1.0,
            );
            assert!((q - n[(i + 1) % 8]).length() < 1e-14);
        }
        let cap = out.capacity();
        spline_points(
            &n,
            &SplineParams {
                tension: 0.3,
                per_pair: 2,
            },
            &mut out,
        );
        assert_eq!(out.len(), 24);
        assert_eq!(out.capacity(), cap);
    }

    #[test]
    fn c1_continuous_with_cardinal_tangents() {
        let n = nodes();
        let h = 1e-6;
        for tau in [0.0, 0.3, 0.5, 1.0] {
            for i in 0..8 {
                // Piece ending at knot i (from i−1) and piece starting at knot i.
                let before = |s| {
                    cardinal_point(n[(i + 6) % 8], n[(i + 7) % 8], n[i], n[(i + 1) % 8], tau, s)
                };
                let after = |s| {
                    cardinal_point(n[(i + 7) % 8], n[i], n[(i + 1) % 8], n[(i + 2) % 8], tau, s)
                };
                let t_in = (before(1.0) - before(1.0 - h)) / h;
                let t_out = (after(h) - after(0.0)) / h;
                let want = tau * (n[(i + 1) % 8] - n[(i + 7) % 8]);
                assert!(
                    (t_in - t_out).length() < 1e-5,
                    "tau {tau} knot {i}: {t_in} vs {t_out}"
                );
                assert!(
                    (t_out - want).length() < 1e-5,
                    "tau {tau} knot {i}: {t_out} vs {want}"
                );
            }
        }
    }

    #[test]
    fn zero_tension_is_the_control_polygon() {
        let n = nodes();
        let mut out = Vec::new();
        spline_points(
            &n,
            &SplineParams {
                tension: 0.0,
                per_pair: 5,
            },
            &mut out,
        );
        for i in 0..8 {
            let (a, b) = (n[i], n[(i + 1) % 8]);
            let e = (b - a).normalize();
            for j in 1..6 {
                let q = out[6 * i + j];
                // On the chord a–b (zero perpendicular offset), between the ends.
                assert!((q - a).perp_dot(e).abs() < 1e-12, "pair {i} point {j}");
                let t = (q - a).dot(e) / (b - a).length();
                assert!(t > 0.0 && t < 1.0);
            }
        }
        // τ = 0.3 bulges outward off the polygon on the nominal ellipse.
        let nom = nominal_nodes(1.10, 1.00);
        spline_points(&nom, &SplineParams::default(), &mut out);
        let mid = out[3];
        let chord_mid = 0.5 * (nom[0] + nom[1]);
        assert!(
            mid.length() > chord_mid.length() + 0.01,
            "{mid} {chord_mid}"
        );
    }

    /// Chord k of the default border (points k, k+1 of piece 0), its
    /// midpoint and the spline's point at the middle of that parameter span.
    fn chord_and_curve(nodes: &[Vec2; 8], p: &SplineParams, k: usize) -> (Vec2, Vec2) {
        let mut border = Vec::new();
        spline_points(nodes, p, &mut border);
        let mid = 0.5 * (border[k] + border[k + 1]);
        let s = (k as Real + 0.5) / (p.per_pair + 1) as Real;
        let curve = cardinal_point(nodes[7], nodes[0], nodes[1], nodes[2], p.tension, s);
        (mid, curve)
    }

    #[test]
    fn spline_exit_tells_chords_from_curve() {
        let n = nominal_nodes(1.10, 1.00);
        let p = SplineParams::default();
        let mut border = Vec::new();
        spline_points(&n, &p, &mut border);
        let poly = Polygon {
            pts: border.clone(),
        };
        let (mid, curve) = chord_and_curve(&n, &p, 2);
        let bulge = curve - mid;
        // On the nominal ellipse the spline bulges past its chords (by ~2 mm).
        assert!(bulge.length() > 5e-4 && bulge.dot(mid) > 0.0, "{bulge}");
        let delta_l = BoundParams::default().delta_l;
        let exit = |q: Vec2, refine: usize| spline_exit(&n, &p, &border, delta_l, refine, q, mid);
        // Halfway into the lens between chord and curve: outside the
        // polygon, between samples.
        let lens = mid + 0.5 * bulge;
        assert!(!point_in_polygon(lens, &poly));
        assert!(exit(lens, 10).between_samples);
        // Twice the bulge out: outside the curve too.
        let beyond = mid + 2.0 * bulge;
        assert!(!exit(beyond, 10).between_samples);
        // Refining once is the border itself: never between samples.
        assert!(!exit(lens, 1).between_samples);
        // The chord's midpoint is 7 cm from its ends, within δL = 10 cm.
        assert!(!exit(lens, 10).force_gap);
        // One point per knot pair: chords of ~40 cm, midpoints 20 cm from
        // the nearest point, so the bounding force is off there.
        let sparse = SplineParams {
            per_pair: 1,
            ..SplineParams::default()
        };
        spline_points(&n, &sparse, &mut border);
        let (mid, curve) = chord_and_curve(&n, &sparse, 0);
        let lens = mid + 0.5 * (curve - mid);
        let e = spline_exit(&n, &sparse, &border, delta_l, 10, lens, mid);
        assert!(e.force_gap && e.between_samples, "{e:?}");
    }

    #[test]
    fn bounding_force_behaviour() {
        let p = BoundParams::default();
        let border = [v2(1.0, 0.0), v2(0.0, 1.0), v2(-1.0, 0.0), v2(0.0, -1.0)];
        let p_cm = v2(0.0, 0.0);
        let force_at =
            |x: Real| bounding_force(v2(x, 0.0), v2(x + 0.05, 0.02), p_cm, &border, p, None);
        // Beyond δL: zero.
        assert_eq!(force_at(0.85), Vec2::ZERO);
        assert_eq!(force_at(0.89), Vec2::ZERO);
        // Inside δL: toward p_cm from the steer point, growing as L_a shrinks.
        let mut prev = 0.0;
        for x in [0.91, 0.95, 0.98, 0.995] {
            let f = force_at(x);
            let want_dir = (p_cm - v2(x + 0.05, 0.02)).normalize();
            assert!((f.normalize() - want_dir).length() < 1e-12);
            let l_a = 1.0 - x;
            assert!((f.length() - p.k_r / l_a.max(p.l_min)).abs() < 1e-9, "{x}");
            assert!(f.length() > prev);
            prev = f.length();
        }
        // Capped by L_min at the border.
        assert!((force_at(1.0).length() - p.k_r / p.l_min).abs() < 1e-9);
        // Escape normal n̂ = +x: the sensed obstacle lies on the −x side, and
        // F_b (pointing −x, to p_cm) would push into it: that part goes.
        let f = force_at(0.95);
        let kept = bounding_force(
            v2(0.95, 0.0),
            v2(1.0, 0.02),
            p_cm,
            &border,
            p,
            Some(v2(1.0, 0.0)),
        );
        assert!(f.x < 0.0 && kept.x.abs() < 1e-12, "{kept}");
        assert!((kept.y - f.y).abs() < 1e-12);
        // n̂ = −x: obstacle on the +x side, F_b points away from it: unchanged.
        let same = bounding_force(
            v2(0.95, 0.0),
            v2(1.0, 0.02),
            p_cm,
            &border,
            p,
            Some(v2(-1.0, 0.0)),
        );
        assert_eq!(same, f);
        // Degenerate inputs give zero, never NaN.
        assert_eq!(
            bounding_force(v2(0.95, 0.0), p_cm, p_cm, &border, p, None),
            Vec2::ZERO
        );
        assert_eq!(
            bounding_force(v2(0.95, 0.0), v2(1.0, 0.0), p_cm, &[], p, None),
            Vec2::ZERO
        );
    }
}
