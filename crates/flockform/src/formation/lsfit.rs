//! Least-squares implicit-polynomial boundary (paper §IV-B, eqs. 7–11;
//! ALGORITHM.md §4.2), and a polyline pivot boundary for the CC spline.
//!
//! The 8 control nodes are moved by a Euclidean transform `T` so that the
//! front node (0) and the rear node (4) lie on the x-axis with their
//! midpoint at the origin, and normalised by `L = ‖p_0 − p_4‖/2`:
//! `u = x/L`, `v = y/L` (front at `u = +1`, rear at `u = −1`). The upper
//! subset `{0, 1, 2, 3, 4}` and the lower subset `{4, 5, 6, 7, 0}` are each
//! fitted by an open quartic `v = a0 + a1 u + … + a4 u⁴` (eq. 8) by ridge
//! regression, eq. (11) (the regularised form of eq. (9), with the
//! Vandermonde matrix of eq. (10)): `a = (χᵀχ + εI)⁻¹ χᵀ v`. The two
//! quartics bound the formation; the implicit function
//! `f = L²(v − f_u(u))(v − f_l(u))` (eq. 7's sign convention: `< 0` inside)
//! classifies points in `u_rear ≤ u ≤ u_front` and is positive outside
//! that range.
//!
//! Normalising makes ε mean the same at any formation size and unit
//! (ALGORITHM.md §4.2: un-normalised, in centimetres, ε = 0.01 does not
//! regularise at all).

use super::reference::PivotBoundary;
use crate::math::{Real, Vec2, cross, normalize_or, perp, v2};

/// Default ridge parameter ε of eq. (11) (paper's range 0.001–0.01).
pub const DEFAULT_EPS: Real = 0.01;

/// Ridge-regression quartic through 5 samples, eq. (11):
/// `a = (χᵀχ + εI)⁻¹ χᵀ v` with `χ_jk = u_j^k` (eq. 10), solved by a
/// hand-written 5×5 Cholesky factorisation. Coefficients `a0..a4`, lowest
/// power first.
///
/// - `u`, `v`: the samples (normalised coordinates, dimensionless).
/// - `eps`: ridge parameter ε, dimensionless; default 0.01; valid `> 0`
///   (paper 0.001–0.01). Guarantees `‖a‖ ≤ ‖v‖/(2√ε)`: finite even when
///   samples coincide.
pub fn ridge_quartic(u: &[Real; 5], v: &[Real; 5], eps: Real) -> [Real; 5] {
    let mut m = [[0.0; 5]; 5];
    let mut rhs = [0.0; 5];
    for j in 0..5 {
        let mut pw = [1.0; 5];
        for k in 1..5 {
            pw[k] = pw[k - 1] * u[j];
        }
        for r in 0..5 {
            rhs[r] += pw[r] * v[j];
            for c in 0..5 {
                m[r][c] += pw[r] * pw[c];
            }
        }
    }
    for (r, row) in m.iter_mut().enumerate() {
        row[r] += eps;
    }
    cholesky_solve5(&m, &rhs)
}

/// Solves `M x = b` for a symmetric positive-definite 5×5 `M` by Cholesky
/// factorisation `M = L Lᵀ`. A non-positive pivot (only possible through
/// rounding, or for `ε ≤ 0`) is clamped to a tiny positive value so the
/// result stays finite.
// Index loops mirror the textbook recurrences; iterators would hide them.
#[allow(clippy::needless_range_loop)]
fn cholesky_solve5(m: &[[Real; 5]; 5], b: &[Real; 5]) -> [Real; 5] {
    let mut l = [[0.0; 5]; 5];
    for i in 0..5 {
        for j in 0..=i {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                let floor = 1e-300_f64.max(m[i][i].abs() * 1e-15);
                l[i][i] = if s > floor { s.sqrt() } else { floor.sqrt() };
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // Forward: L y = b; backward: Lᵀ x = y.
    let mut y = [0.0; 5];
    for i in 0..5 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0; 5];
    for i in (0..5).rev() {
        let mut s = y[i];
        for k in i + 1..5 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// Evaluates the quartic `a0 + a1 u + … + a4 u⁴` (eq. 8) by Horner's rule.
#[inline]
pub fn quartic(a: &[Real; 5], u: Real) -> Real {
    (((a[4] * u + a[3]) * u + a[2]) * u + a[1]) * u + a[0]
}

/// The LS-fit formation boundary (ALGORITHM.md §4.2): two ridge-regressed
/// quartics in the normalised front–rear frame `T`. Body frame in, body
/// frame out; all state is `Copy`, no allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsBoundary {
    /// Origin of `T`: midpoint of the front (0) and rear (4) nodes, m.
    pub origin: Vec2,
    /// Unit `u` axis of `T`: from the rear node toward the front node.
    pub x_hat: Vec2,
    /// Normalising half-length `L = ‖p_0 − p_4‖/2`, m (> 0).
    pub l: Real,
    /// Coefficients of the upper quartic `f_u` (subset {0,1,2,3,4}, the
    /// left side), normalised coordinates, lowest power first.
    pub upper: [Real; 5],
    /// Coefficients of the lower quartic `f_l` (subset {4,5,6,7,0}, the
    /// right side).
    pub lower: [Real; 5],
    /// `u` of the front node (`+1`): the classifier's front cut.
    pub u_front: Real,
    /// `u` of the rear node (`−1`): the classifier's rear cut.
    pub u_rear: Real,
}

impl LsBoundary {
    /// Fits the boundary to the 8 control nodes (body frame, m),
    /// eqs. (8)–(11): transform `T`, normalisation by `L`, then ridge
    /// regression of the upper subset {0,1,2,3,4} and the lower subset
    /// {4,5,6,7,0} ([`ridge_quartic`]).
    ///
    /// - `nodes`: control nodes, node 0 the front, counter-clockwise, m.
    /// - `eps`: ridge parameter ε in normalised coordinates; default
    ///   [`DEFAULT_EPS`] = 0.01; valid `> 0`.
    ///
    /// Degenerate input (front and rear nodes within 1 µm): the axis falls
    /// back to +x and `L` to the largest node distance from the origin
    /// (1 m if that is also 0), so the fit stays finite.
    pub fn fit(nodes: &[Vec2; 8], eps: Real) -> LsBoundary {
        let (front, rear) = (nodes[0], nodes[4]);
        let origin = 0.5 * (front + rear);
        let span = (front - rear).length();
        let (x_hat, l) = if span > 2e-6 && span.is_finite() {
            ((front - rear) / span, 0.5 * span)
        } else {
            let r = nodes
                .iter()
                .map(|p| (*p - origin).length())
                .fold(0.0, Real::max);
            (Vec2::X, if r > 1e-9 && r.is_finite() { r } else { 1.0 })
        };
        let mut b = LsBoundary {
            origin,
            x_hat,
            l,
            upper: [0.0; 5],
            lower: [0.0; 5],
            u_front: 1.0,
            u_rear: -1.0,
        };
        let fit_subset = |idx: [usize; 5]| {
            let mut u = [0.0; 5];
            let mut v = [0.0; 5];
            for (k, &i) in idx.iter().enumerate() {
                let t = b.to_t(nodes[i]);
                u[k] = t.x;
                v[k] = t.y;
            }
            ridge_quartic(&u, &v, eps)
        };
        let (upper, lower) = (fit_subset([0, 1, 2, 3, 4]), fit_subset([4, 5, 6, 7, 0]));
        b.upper = upper;
        b.lower = lower;
        b.u_front = b.to_t(front).x;
        b.u_rear = b.to_t(rear).x;
        if span <= 2e-6 || !span.is_finite() {
            b.u_front = 1.0;
            b.u_rear = -1.0;
        }
        b
    }

    /// Unit `v` axis of `T` (the formation's left of the front–rear axis).
    #[inline]
    pub fn y_hat(&self) -> Vec2 {
        perp(self.x_hat)
    }

    /// Body-frame point (m) → normalised `T` coordinates `(u, v)`.
    #[inline]
    pub fn to_t(&self, p: Vec2) -> Vec2 {
        let d = p - self.origin;
        v2(d.dot(self.x_hat), d.dot(self.y_hat())) / self.l
    }

    /// Normalised `T` coordinates `(u, v)` → body-frame point, m.
    #[inline]
    pub fn from_t(&self, t: Vec2) -> Vec2 {
        self.origin + self.l * (t.x * self.x_hat + t.y * self.y_hat())
    }

    /// Upper quartic `f_u(u)` (left side), normalised coordinates.
    #[inline]
    pub fn upper(&self, u: Real) -> Real {
        quartic(&self.upper, u)
    }

    /// Lower quartic `f_l(u)` (right side), normalised coordinates.
    #[inline]
    pub fn lower(&self, u: Real) -> Real {
        quartic(&self.lower, u)
    }

    /// Implicit classifier (eq. 7 convention; ALGORITHM.md §4.2), point `p`
    /// in the body frame (m), result in m²: `< 0` inside, `0` on the
    /// boundary, `> 0` outside. For `u_rear ≤ u ≤ u_front`,
    /// `f = L²(v − f_u(u))(v − f_l(u))`, i.e. the product of the vertical
    /// offsets in metres from the two quartics (no assumption that
    /// `f_u > f_l`); outside that range `f = max(product, 0) + d²`, with
    /// `d > 0` the distance in metres beyond the cut, so it is strictly
    /// positive. Nominal nodes: `f ≈ −1.0 m²` at the centre (measured
    /// −0.998).
    pub fn classify(&self, p: Vec2) -> Real {
        let t = self.to_t(p);
        let l2 = self.l * self.l;
        let prod = l2 * (t.y - self.upper(t.x)) * (t.y - self.lower(t.x));
        if t.x > self.u_front {
            prod.max(0.0) + l2 * (t.x - self.u_front).powi(2)
        } else if t.x < self.u_rear {
            prod.max(0.0) + l2 * (self.u_rear - t.x).powi(2)
        } else {
            prod
        }
    }

    /// Whether every point within `r` m of `p` is strictly inside, with a
    /// margin far above rounding: `classify(q) < 0` for every such `q`.
    /// Conservative (`false` when unsure). Bounds each quartic over the
    /// disc's `u`-range by its value at the centre plus a Lipschitz bound
    /// on its derivative there. Lets range sensing skip marching the rays
    /// of agents that cannot see the boundary.
    pub fn disc_inside(&self, p: Vec2, r: Real) -> bool {
        let t = self.to_t(p);
        let rho = r / self.l * (1.0 + 1e-9) + 1e-9;
        let (u0, v0) = (t.x, t.y);
        if !(u0 - rho > self.u_rear && u0 + rho < self.u_front && rho.is_finite()) {
            return false;
        }
        let w = u0.abs() + rho;
        let lip = |a: &[Real; 5]| {
            a[1].abs() + w * (2.0 * a[2].abs() + w * (3.0 * a[3].abs() + w * 4.0 * a[4].abs()))
        };
        let (fu, fl) = (self.upper(u0), self.lower(u0));
        let (hi, lo, l_hi, l_lo) = if fu >= fl {
            (fu, fl, lip(&self.upper), lip(&self.lower))
        } else {
            (fl, fu, lip(&self.lower), lip(&self.upper))
        };
        let m = 1e-9 * (1.0 + hi.abs() + lo.abs() + v0.abs());
        hi - l_hi * rho - m > v0 + rho && lo + l_lo * rho + m < v0 - rho
    }

    /// Whether `p` (body frame) is strictly inside: `classify(p) < 0`.
    #[inline]
    pub fn contains(&self, p: Vec2) -> bool {
        self.classify(p) < 0.0
    }

    /// Crossing offsets `(front, rear)`, m: how far from the front (rear)
    /// node the two quartics cross. Precisely: let `g(u) = f_u(u) − f_l(u)`;
    /// `u_c` is the real root of `g` nearest to `u_front` within
    /// `[u_front − 1, u_front + 1]` (nearest to `u_rear` within
    /// `[u_rear − 1, u_rear + 1]` for the rear); the offset is the Euclidean
    /// distance in metres between the crossing point `T⁻¹(u_c, f_u(u_c))`
    /// and the node. `Real::INFINITY` when the quartics do not cross in
    /// that window (possible when the front node is pulled in behind its
    /// neighbours, ALGORITHM.md §4.2). Root found to 1e-12 in `u` by an
    /// outward scan (step 1e-3) then bisection.
    pub fn crossing_offsets(&self) -> (Real, Real) {
        let g = |u: Real| self.upper(u) - self.lower(u);
        let offset = |u0: Real, node: Vec2| -> Real {
            match nearest_root(g, u0, 1.0, 1e-3) {
                Some(uc) => (self.from_t(v2(uc, self.upper(uc))) - node).length(),
                None => Real::INFINITY,
            }
        };
        let front = self.from_t(v2(self.u_front, 0.0));
        let rear = self.from_t(v2(self.u_rear, 0.0));
        (offset(self.u_front, front), offset(self.u_rear, rear))
    }

    /// Closed outline for drawing (body frame, m) into `out` (cleared
    /// first): `samples` points of `f_u` from `u_rear` to `u_front`, then
    /// `samples` points of `f_l` back from `u_front` to `u_rear`; the
    /// closing edges are the cuts at `u_rear`/`u_front`. Its even–odd
    /// interior is exactly the classifier's `f < 0` region (up to the
    /// sampling's chord error). `samples` is clamped to ≥ 2.
    pub fn outline(&self, samples: usize, out: &mut Vec<Vec2>) {
        out.clear();
        let n = samples.max(2);
        let u_at =
            |k: usize| self.u_rear + (self.u_front - self.u_rear) * k as Real / (n - 1) as Real;
        for k in 0..n {
            let u = u_at(k);
            out.push(self.from_t(v2(u, self.upper(u))));
        }
        for k in (0..n).rev() {
            let u = u_at(k);
            out.push(self.from_t(v2(u, self.lower(u))));
        }
    }
}

/// Root of `g` nearest to `u0` within `u0 ± span`: scans outward in steps of
/// `h` on both sides at once, then bisects the first bracket found.
fn nearest_root(g: impl Fn(Real) -> Real, u0: Real, span: Real, h: Real) -> Option<Real> {
    let g0 = g(u0);
    if g0 == 0.0 {
        return Some(u0);
    }
    if !g0.is_finite() {
        return None;
    }
    let steps = (span / h).ceil() as usize;
    let (mut ga, mut gb) = (g0, g0);
    for k in 1..=steps {
        let (ua, ub) = (u0 + k as Real * h, u0 - k as Real * h);
        let (na, nb) = (g(ua), g(ub));
        // Check the nearer candidates first; both sides are equally far.
        let cand = [(ua - h, ua, ga, na), (ub + h, ub, gb, nb)];
        let mut best: Option<Real> = None;
        for (p, q, gp, gq) in cand {
            if gp * gq <= 0.0 && gq.is_finite() {
                let r = bisect(&g, p, q, gp);
                if best.is_none_or(|b| (r - u0).abs() < (b - u0).abs()) {
                    best = Some(r);
                }
            }
        }
        if best.is_some() {
            return best;
        }
        (ga, gb) = (na, nb);
    }
    None
}

fn bisect(g: &impl Fn(Real) -> Real, mut p: Real, mut q: Real, mut gp: Real) -> Real {
    for _ in 0..200 {
        if (q - p).abs() < 1e-12 {
            break;
        }
        let m = 0.5 * (p + q);
        let gm = g(m);
        if gm == 0.0 {
            return m;
        }
        if (gp < 0.0) == (gm < 0.0) {
            p = m;
            gp = gm;
        } else {
            q = m;
        }
    }
    0.5 * (p + q)
}

impl PivotBoundary for LsBoundary {
    /// When `across` runs along `T`'s `v` axis (as the reference frame's
    /// pivot lines do, ALGORITHM.md §5), the ends are exactly `f_l(u)` and
    /// `f_u(u)` at the station's `u` (None if `u` is outside
    /// `[u_rear, u_front]`). Otherwise the ends are found by marching the
    /// classifier outward from the station (step `L/500`, up to `4L`) and
    /// bisecting (None if the station is not inside).
    fn pivot_ends(&self, station_point: Vec2, across: Vec2) -> Option<(Real, Real)> {
        let t0 = self.to_t(station_point);
        let d = v2(across.dot(self.x_hat), across.dot(self.y_hat()));
        if !(t0.is_finite() && d.is_finite()) || d.length_squared() == 0.0 {
            return None;
        }
        if d.x.abs() <= 1e-9 * d.length() {
            if t0.x < self.u_rear || t0.x > self.u_front {
                return None;
            }
            // Along the v axis: metres per unit v is L / d.y.
            let ta = (self.upper(t0.x) - t0.y) * self.l / d.y;
            let tb = (self.lower(t0.x) - t0.y) * self.l / d.y;
            return Some((ta.min(tb), ta.max(tb)));
        }
        if self.classify(station_point) >= 0.0 {
            return None;
        }
        let dir = normalize_or(across, Vec2::ZERO);
        let h = self.l / 500.0;
        let march = |sign: Real| -> Option<Real> {
            let f = |t: Real| self.classify(station_point + sign * t * dir);
            let mut prev = 0.0;
            for k in 1..=2000 {
                let t = k as Real * h;
                if f(t) >= 0.0 {
                    return Some(sign * bisect(&f, prev, t, f(prev)));
                }
                prev = t;
            }
            None
        };
        Some((march(-1.0)?, march(1.0)?))
    }
}

/// A closed polyline as a pivot boundary (the CC spline's border points,
/// ALGORITHM.md §5), body frame, m. The closing edge last → first is
/// implied.
#[derive(Clone, Copy, Debug)]
pub struct PolylineBoundary<'a>(pub &'a [Vec2]);

impl PivotBoundary for PolylineBoundary<'_> {
    /// Intersects the line `station_point + t·across` with every edge of
    /// the closed polyline; the ends are the nearest crossings on either
    /// side (`lo ≤ 0 ≤ hi`). None with fewer than 3 points, or when one side
    /// has no crossing (the station is outside).
    fn pivot_ends(&self, o: Vec2, d: Vec2) -> Option<(Real, Real)> {
        let pts = self.0;
        let n = pts.len();
        if n < 3 || d.length_squared() == 0.0 {
            return None;
        }
        let (mut lo, mut hi) = (Real::NEG_INFINITY, Real::INFINITY);
        for i in 0..n {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            let e = b - a;
            let den = cross(d, e);
            if den.abs() <= 1e-15 * d.length() * e.length() || den == 0.0 {
                continue;
            }
            let w = a - o;
            let t = cross(w, e) / den;
            let s = cross(w, d) / den;
            if !(0.0..=1.0).contains(&s) || !t.is_finite() {
                continue;
            }
            if t <= 0.0 {
                lo = lo.max(t);
            }
            if t >= 0.0 {
                hi = hi.min(t);
            }
        }
        (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::morph::nominal_nodes;
    use crate::formation::reference::{NominalEllipse, pivot_counts, reference_points};
    use crate::formation::spline::{SplineParams, spline_points};
    use crate::geometry::{Polygon, Segment, distance_segment, point_in_polygon};
    use proptest::prelude::*;

    #[test]
    fn disc_inside_is_conservative_and_useful() {
        let mut nodes = nominal_nodes(1.1, 1.0);
        nodes[2] *= 0.6;
        nodes[6] *= 0.8;
        let ls = LsBoundary::fit(&nodes, DEFAULT_EPS);
        let (mut yes, mut total) = (0, 0);
        for ix in -30..=30 {
            for iy in -30..=30 {
                let p = v2(ix as Real * 0.04, iy as Real * 0.04);
                total += 1;
                if !ls.disc_inside(p, 0.11) {
                    continue;
                }
                yes += 1;
                for k in 0..64 {
                    for r in [0.0, 0.05, 0.11] {
                        let q = p + crate::math::unit(k as Real * 0.1) * r;
                        assert!(ls.classify(q) < 0.0, "{p:?} claimed inside; {q:?} is not");
                    }
                }
            }
        }
        // The centre of the formation certainly qualifies, and many points do.
        assert!(ls.disc_inside(v2(0.0, 0.0), 0.11));
        assert!(yes * 4 > total / 10, "{yes} of {total}");
    }

    const A_F: Real = 1.10;
    const B_F: Real = 1.00;

    fn ref_points(nodes: &[Vec2; 8], n: usize, b: &impl PivotBoundary) -> Vec<Vec2> {
        let mut out = Vec::new();
        reference_points(
            nodes[0],
            Vec2::ZERO,
            nodes[4],
            &pivot_counts(n, A_F, B_F),
            b,
            &mut out,
        );
        out
    }

    #[test]
    fn nominal_fit_crosses_near_the_nodes_and_classifies() {
        let nom = nominal_nodes(A_F, B_F);
        let b = LsBoundary::fit(&nom, DEFAULT_EPS);
        let (front, rear) = b.crossing_offsets();
        // Measured: 0.0021 m at both ends (ALGORITHM.md §4.2 says 0.1 cm; an
        // independent fit in Python gives 0.20 cm for ε = 0.01 on all five
        // coefficients, 0.02 cm for ε = 0.001).
        println!("nominal crossing offsets: front {front:.4} m, rear {rear:.4} m");
        assert!(front < 0.02 && rear < 0.02, "{front} {rear}");
        let c = b.classify(Vec2::ZERO);
        println!("f at centre {c:.3}");
        // Measured −0.998 m² (ALGORITHM.md §4.2: −0.99).
        assert!((-1.02..-0.97).contains(&c), "{c}");
        for p in ref_points(&nom, 15, &b) {
            assert!(b.classify(p) < 0.0, "{p}");
        }
        let e = NominalEllipse { a_f: A_F, b_f: B_F };
        let mut worst: Real = Real::INFINITY;
        for k in 0..360 {
            let t = (k as Real).to_radians();
            let p = 1.05 * v2(A_F * t.cos(), B_F * t.sin());
            assert!(!e.contains_strictly(p));
            let f = b.classify(p);
            worst = worst.min(f);
            assert!(f > 0.0, "{k}°: {p} f={f}");
        }
        println!("min f at 5 % beyond the ellipse: {worst:.4}");
        // Same reference points against the exact ellipse: inside too.
        for p in ref_points(&nom, 15, &e) {
            assert!(b.classify(p) < 0.0 && e.contains_strictly(p));
        }
    }

    #[test]
    fn pivot_ends_are_the_quartics() {
        let mut nodes = nominal_nodes(A_F, B_F);
        nodes[2] *= 0.6;
        nodes[7] *= 1.3;
        let b = LsBoundary::fit(&nodes, DEFAULT_EPS);
        let sp = v2(0.3, 0.05);
        let (lo, hi) = b.pivot_ends(sp, b.y_hat()).unwrap();
        let (lo_p, hi_p) = (sp + lo * b.y_hat(), sp + hi * b.y_hat());
        let u = b.to_t(sp).x;
        assert!((b.to_t(hi_p).y - b.upper(u)).abs() < 1e-12);
        assert!((b.to_t(lo_p).y - b.lower(u)).abs() < 1e-12);
        assert!(b.classify(lo_p).abs() < 1e-9 && b.classify(hi_p).abs() < 1e-9);
        // Oblique line: marching finds the same boundary, within bisection tolerance.
        let dir = v2(0.3, 1.0).normalize();
        let (lo, hi) = b.pivot_ends(sp, dir).unwrap();
        assert!(lo < 0.0 && hi > 0.0);
        assert!(b.classify(sp + lo * dir).abs() < 1e-6 && b.classify(sp + hi * dir).abs() < 1e-6);
    }

    #[test]
    fn ridge_fit_is_bounded_for_nearly_equal_x() {
        let eps = DEFAULT_EPS;
        // Quartic data: exact fit is recovered closely for well-spread u.
        let u = [-1.0, -0.5, 0.0, 0.5, 1.0];
        let v: [Real; 5] = u.map(|x| 0.2 + 0.1 * x - 0.3 * x * x);
        let a = ridge_quartic(&u, &v, 1e-9);
        for (k, w) in [0.2, 0.1, -0.3, 0.0, 0.0].iter().enumerate() {
            assert!((a[k] - w).abs() < 1e-5, "{a:?}");
        }
        let cases: [([Real; 5], [Real; 5]); 3] = [
            ([0.0, 1e-9, 2e-9, 3e-9, 4e-9], [0.0, 0.7, -0.4, 0.9, 0.1]),
            ([0.3; 5], [0.0, 1.0, -1.0, 0.5, 2.0]),
            (
                [1.0, 1.0 + 1e-12, -1.0, -1.0 - 1e-12, 0.0],
                [0.0, 0.8, 0.0, -0.8, 1.0],
            ),
        ];
        for (u, v) in cases {
            let a = ridge_quartic(&u, &v, eps);
            let na = a.iter().map(|x| x * x).sum::<Real>().sqrt();
            let nv = v.iter().map(|x| x * x).sum::<Real>().sqrt();
            assert!(a.iter().all(|x| x.is_finite()), "{a:?}");
            assert!(
                na <= nv / (2.0 * eps.sqrt()) * (1.0 + 1e-9),
                "‖a‖ {na} bound {}",
                nv / (2.0 * eps.sqrt())
            );
        }
        // Nodes 1, 2, 3 at (nearly) equal x: whole fit finite.
        let mut nodes = nominal_nodes(A_F, B_F);
        nodes[1] = v2(1e-9, 0.3);
        nodes[2] = v2(0.0, 1.0);
        nodes[3] = v2(-1e-9, 0.6);
        let b = LsBoundary::fit(&nodes, eps);
        assert!(b.upper.iter().chain(&b.lower).all(|x| x.is_finite()));
        assert!(b.classify(Vec2::ZERO).is_finite());
        // All nodes coincident: still finite.
        let b = LsBoundary::fit(&[Vec2::ZERO; 8], eps);
        assert!(
            b.upper.iter().chain(&b.lower).all(|x| x.is_finite())
                && b.classify(v2(0.1, 0.1)).is_finite()
        );
    }

    #[test]
    fn polyline_boundary_on_the_spline() {
        let nom = nominal_nodes(A_F, B_F);
        let mut border = Vec::new();
        spline_points(&nom, &SplineParams::default(), &mut border);
        let poly = Polygon {
            pts: border.clone(),
        };
        let pb = PolylineBoundary(&border);
        let (lo, hi) = pb.pivot_ends(Vec2::ZERO, Vec2::Y).unwrap();
        assert!(
            (lo + B_F).abs() < 1e-12 && (hi - B_F).abs() < 1e-12,
            "{lo} {hi}"
        );
        for p in ref_points(&nom, 15, &pb) {
            assert!(point_in_polygon(p, &poly), "{p}");
        }
        assert!(pb.pivot_ends(v2(5.0, 0.0), Vec2::Y).is_none());
        assert!(
            PolylineBoundary(&border[..2])
                .pivot_ends(Vec2::ZERO, Vec2::Y)
                .is_none()
        );
    }

    fn dist_to_outline(p: Vec2, outline: &[Vec2]) -> Real {
        let n = outline.len();
        (0..n)
            .map(|i| distance_segment(p, &Segment::new(outline[i], outline[(i + 1) % n])))
            .fold(Real::INFINITY, Real::min)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Random admissible nodes: radius of node i in [0.2, 1.5]·r_nom
        /// along its own β_i.
        #[test]
        fn classifier_agrees_with_outline_and_nothing_is_nan(
            k in proptest::array::uniform8(0.2f64..1.5),
            seed in 0u64..u64::MAX,
        ) {
            let nom = nominal_nodes(A_F, B_F);
            let nodes: [Vec2; 8] = std::array::from_fn(|i| k[i] * nom[i]);
            let b = LsBoundary::fit(&nodes, DEFAULT_EPS);
            prop_assert!(b.upper.iter().chain(&b.lower).all(|x| x.is_finite()));
            let (cf, cr) = b.crossing_offsets();
            prop_assert!(!cf.is_nan() && !cr.is_nan());

            let mut outline = Vec::new();
            b.outline(400, &mut outline);
            prop_assert!(outline.iter().all(|p| p.is_finite()));
            let poly = Polygon { pts: outline.clone() };
            // Sample the box around the outline (simple LCG: fast and seeded).
            let bb = poly.aabb().inflate(0.2);
            let mut s = seed | 1;
            let mut next = || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as Real / (1u64 << 53) as Real
            };
            let mut checked = 0;
            for _ in 0..300 {
                let p = v2(bb.min.x + next() * (bb.max.x - bb.min.x), bb.min.y + next() * (bb.max.y - bb.min.y));
                let f = b.classify(p);
                prop_assert!(f.is_finite());
                if dist_to_outline(p, &outline) > 0.01 {
                    checked += 1;
                    prop_assert_eq!(f < 0.0, point_in_polygon(p, &poly), "p {} f {}", p, f);
                }
            }
            prop_assert!(checked > 100);

            // Reference points on both boundaries: finite; LS ones inside LS.
            for n in [1usize, 7, 15, 40, 120] {
                let pts = ref_points(&nodes, n, &b);
                prop_assert_eq!(pts.len(), n);
                for p in &pts {
                    prop_assert!(p.is_finite());
                    prop_assert!(b.classify(*p) < 0.0, "LS ref point {} outside: f {}", p, b.classify(*p));
                }
                let mut border = Vec::new();
                spline_points(&nodes, &SplineParams::default(), &mut border);
                let pts = ref_points(&nodes, n, &PolylineBoundary(&border));
                prop_assert_eq!(pts.len(), n);
                prop_assert!(pts.iter().all(|p| p.is_finite()));
            }
        }
    }
}
