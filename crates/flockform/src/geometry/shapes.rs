use crate::math::{Aabb, Real, Vec2, cross, rotate, v2};

/// Tolerance for "on the surface" and parallel tests, m.
pub const EPS: Real = 1e-12;

/// A line segment from `a` to `b` (m). `a == b` is a valid, degenerate point segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// First end.
    pub a: Vec2,
    /// Second end.
    pub b: Vec2,
}

impl Segment {
    /// A segment between two points.
    pub const fn new(a: Vec2, b: Vec2) -> Self {
        Self { a, b }
    }
    /// Length, m.
    pub fn length(&self) -> Real {
        (self.b - self.a).length()
    }
    /// Bounding box.
    pub fn aabb(&self) -> Aabb {
        Aabb::from_corners(self.a, self.b)
    }
}

/// A solid disc: centre `c` (m) and radius `r` (m, > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre.
    pub c: Vec2,
    /// Radius, m.
    pub r: Real,
}

/// A solid ellipse: centre, semi-axes `a` (along `rot`) and `b` (m, > 0), and
/// the direction of the `a` axis `rot` (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    /// Centre.
    pub c: Vec2,
    /// Semi-axis along `rot`, m.
    pub a: Real,
    /// Semi-axis across `rot`, m.
    pub b: Real,
    /// Direction of the `a` axis, rad.
    pub rot: Real,
}

impl Ellipse {
    /// Maps a world point into the ellipse's unit-circle frame.
    #[inline]
    pub fn to_unit(&self, p: Vec2) -> Vec2 {
        let l = rotate(p - self.c, -self.rot);
        v2(l.x / self.a, l.y / self.b)
    }
    /// Maps a world direction into the unit-circle frame (no translation).
    #[inline]
    pub fn dir_to_unit(&self, d: Vec2) -> Vec2 {
        let l = rotate(d, -self.rot);
        v2(l.x / self.a, l.y / self.b)
    }
    /// The point of the ellipse's boundary at body-frame direction `beta` (rad)
    /// seen from the centre.
    pub fn boundary_point(&self, beta: Real) -> Vec2 {
        self.c + crate::math::unit(self.rot + beta) * ellipse_radius(self.a, self.b, beta)
    }
    /// The point at parametric angle `t`: `c + R(rot)[a cos t, b sin t]`.
    pub fn param_point(&self, t: Real) -> Vec2 {
        self.c + rotate(v2(self.a * t.cos(), self.b * t.sin()), self.rot)
    }
    /// Bounding box (exact).
    pub fn aabb(&self) -> Aabb {
        let (s, c) = self.rot.sin_cos();
        let hx = ((self.a * c).powi(2) + (self.b * s).powi(2)).sqrt();
        let hy = ((self.a * s).powi(2) + (self.b * c).powi(2)).sqrt();
        Aabb {
            min: self.c - v2(hx, hy),
            max: self.c + v2(hx, hy),
        }
    }
    /// Whether `p` is inside or on the boundary.
    pub fn contains(&self, p: Vec2) -> bool {
        self.to_unit(p).length_squared() <= 1.0
    }
}

/// A closed polygon given by its vertices in order (either orientation; the
/// closing edge from last to first is implied). At least 3 vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Vertices, m.
    pub pts: Vec<Vec2>,
}

impl Polygon {
    /// The polygon's edges, closing edge included.
    pub fn edges(&self) -> impl Iterator<Item = Segment> + '_ {
        let n = self.pts.len();
        (0..n).map(move |i| Segment::new(self.pts[i], self.pts[(i + 1) % n]))
    }
    /// Bounding box.
    pub fn aabb(&self) -> Aabb {
        self.pts.iter().fold(Aabb::EMPTY, |b, &p| b.include(p))
    }
}

/// An open chain of segments through `pts` (at least 2 points).
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    /// Points, m.
    pub pts: Vec<Vec2>,
}

impl Polyline {
    /// The chain's segments.
    pub fn segments(&self) -> impl Iterator<Item = Segment> + '_ {
        self.pts.windows(2).map(|w| Segment::new(w[0], w[1]))
    }
}

/// Radius of the ellipse with semi-axes `a` (along 0 rad) and `b` in body
/// direction `beta` (rad): `r_E(β) = ab / √((b cos β)² + (a sin β)²)`.
#[inline]
pub fn ellipse_radius(a: Real, b: Real, beta: Real) -> Real {
    let (s, c) = beta.sin_cos();
    a * b / ((b * c).powi(2) + (a * s).powi(2)).sqrt()
}

/// Ray `o + t·d` (t ≥ 0) against a segment: the smallest `t` at which the ray
/// touches it. `d` need not be unit length; `t` is in units of `d`.
/// A ray collinear with the segment hits its nearest point ahead (0 if the
/// origin lies on it); a zero-length segment is hit only if the ray passes
/// through that point.
pub fn ray_segment(o: Vec2, d: Vec2, s: &Segment) -> Option<Real> {
    let e = s.b - s.a;
    let denom = cross(d, e);
    let w = s.a - o;
    let dd = d.length_squared();
    if dd <= EPS * EPS {
        return None;
    }
    let e_len = e.length();
    let scale = d.length() * e_len.max(EPS);
    if denom.abs() <= EPS * scale {
        // Parallel (or degenerate segment): hit only if collinear.
        if cross(w, d).abs() > 1e-9 * d.length() * (1.0 + w.length()) {
            return None;
        }
        let ta = w.dot(d) / dd;
        let tb = (s.b - o).dot(d) / dd;
        let (lo, hi) = if ta <= tb { (ta, tb) } else { (tb, ta) };
        if hi < 0.0 {
            return None;
        }
        return Some(lo.max(0.0));
    }
    let cwe = cross(w, e);
    let t = cwe / denom;
    let tol = 1e-12;
    // An origin on the segment (within EPS of it) is a hit at 0 whatever the
    // direction; tested by distance, as `t` is ill-conditioned at grazing angles.
    if cwe.abs() <= EPS * e_len {
        let up = -w.dot(e) / (e_len * e_len);
        let slack = EPS / e_len;
        if (-slack..=1.0 + slack).contains(&up) {
            return Some(0.0);
        }
    }
    let u = cross(w, d) / denom;
    if t >= -tol && (-tol..=1.0 + tol).contains(&u) {
        Some(t.max(0.0))
    } else {
        None
    }
}

/// Ray against a solid disc; 0 if the origin is inside or on it.
pub fn ray_circle(o: Vec2, d: Vec2, c: &Circle) -> Option<Real> {
    // On the surface = within EPS of it: |o|² − r² ≤ 2 r EPS.
    ray_unit_disc(o - c.c, d, c.r, 2.0 * c.r * EPS)
}

/// Ray against a disc of radius `r` centred at the origin (origin-relative
/// `o`); an origin with `|o|² − r² ≤ on_tol` counts as on the disc.
pub fn ray_unit_disc(o: Vec2, d: Vec2, r: Real, on_tol: Real) -> Option<Real> {
    let c0 = o.length_squared() - r * r;
    if c0 <= on_tol {
        return Some(0.0);
    }
    let a = d.length_squared();
    if a <= EPS * EPS {
        return None;
    }
    let b = o.dot(d);
    if b >= 0.0 {
        return None; // moving away and outside
    }
    let disc = b * b - a * c0;
    if disc < 0.0 {
        return None;
    }
    // Numerically stable smaller root.
    let q = -b + disc.sqrt();
    Some(c0 / q)
}

/// Ray against a solid ellipse (exact, by the affine map onto the unit disc,
/// which preserves the ray parameter `t`); 0 if the origin is inside or on it
/// (within [`EPS`] of the boundary).
pub fn ray_ellipse(o: Vec2, d: Vec2, e: &Ellipse) -> Option<Real> {
    // EPS metres is at most EPS / min(a, b) in the unit frame.
    ray_unit_disc(
        e.to_unit(o),
        e.dir_to_unit(d),
        1.0,
        2.0 * EPS / e.a.min(e.b),
    )
}

/// Ray against a solid polygon; 0 if the origin is inside or on it.
pub fn ray_polygon(o: Vec2, d: Vec2, p: &Polygon) -> Option<Real> {
    if point_in_polygon(o, p) {
        return Some(0.0);
    }
    p.edges()
        .filter_map(|s| ray_segment(o, d, &s))
        .reduce(Real::min)
}

/// Ray against a polyline (its segments only).
pub fn ray_polyline(o: Vec2, d: Vec2, l: &Polyline) -> Option<Real> {
    l.segments()
        .filter_map(|s| ray_segment(o, d, &s))
        .reduce(Real::min)
}

/// Closest point of a segment to `p` (the segment's point for a zero-length one).
pub fn closest_point_segment(p: Vec2, s: &Segment) -> Vec2 {
    let e = s.b - s.a;
    let l2 = e.length_squared();
    if l2 <= EPS * EPS {
        return s.a;
    }
    let t = ((p - s.a).dot(e) / l2).clamp(0.0, 1.0);
    s.a + e * t
}

/// Distance from `p` to a segment, m.
pub fn distance_segment(p: Vec2, s: &Segment) -> Real {
    (p - closest_point_segment(p, s)).length()
}

/// Closest point of a circle's boundary to `p` (any boundary point if `p` is the centre).
pub fn closest_point_circle(p: Vec2, c: &Circle) -> Vec2 {
    c.c + crate::math::normalize_or(p - c.c, Vec2::X) * c.r
}

/// Distance from `p` to a solid disc (0 inside), m.
pub fn distance_circle(p: Vec2, c: &Circle) -> Real {
    ((p - c.c).length() - c.r).max(0.0)
}

/// Closest point of a polygon's boundary to `p`.
pub fn closest_point_polygon(p: Vec2, poly: &Polygon) -> Vec2 {
    let mut best = poly.pts[0];
    let mut bd = Real::INFINITY;
    for s in poly.edges() {
        let q = closest_point_segment(p, &s);
        let d = (q - p).length_squared();
        if d < bd {
            bd = d;
            best = q;
        }
    }
    best
}

/// Distance from `p` to a solid polygon (0 inside or on it), m.
pub fn distance_polygon(p: Vec2, poly: &Polygon) -> Real {
    if point_in_polygon(p, poly) {
        0.0
    } else {
        (closest_point_polygon(p, poly) - p).length()
    }
}

/// Signed distance to a polygon's boundary: negative inside, m.
pub fn signed_distance_polygon(p: Vec2, poly: &Polygon) -> Real {
    let d = (closest_point_polygon(p, poly) - p).length();
    if point_in_polygon(p, poly) { -d } else { d }
}

/// Distance from `p` to a polyline, m.
pub fn distance_polyline(p: Vec2, l: &Polyline) -> Real {
    l.segments()
        .map(|s| distance_segment(p, &s))
        .fold(Real::INFINITY, Real::min)
}

/// Whether `p` is inside a polygon or on its boundary (even–odd rule).
pub fn point_in_polygon(p: Vec2, poly: &Polygon) -> bool {
    let n = poly.pts.len();
    if n < 3 {
        return false;
    }
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly.pts[i], poly.pts[j]);
        if distance_segment(p, &Segment::new(a, b)) <= 1e-12 {
            return true;
        }
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Signed area of a polygon through `pts` (positive when counter-clockwise), m².
pub fn polygon_area(pts: &[Vec2]) -> Real {
    let n = pts.len();
    let mut s = 0.0;
    for i in 0..n {
        s += cross(pts[i], pts[(i + 1) % n]);
    }
    0.5 * s
}

/// Closest point of an ellipse's boundary to `p` (Eberly's robust bisection on
/// the ellipse's normal-line equation; exact to ~1e-12 relative).
pub fn closest_point_ellipse(p: Vec2, e: &Ellipse) -> Vec2 {
    let l = rotate(p - e.c, -e.rot);
    // Work in the first quadrant with e0 >= e1.
    let (swap, e0, e1, y0, y1) = if e.a >= e.b {
        (false, e.a, e.b, l.x.abs(), l.y.abs())
    } else {
        (true, e.b, e.a, l.y.abs(), l.x.abs())
    };
    let (x0, x1) = closest_first_quadrant(e0, e1, y0, y1);
    let (mut qx, mut qy) = if swap { (x1, x0) } else { (x0, x1) };
    qx = qx.copysign(l.x);
    qy = qy.copysign(l.y);
    e.c + rotate(v2(qx, qy), e.rot)
}

fn closest_first_quadrant(e0: Real, e1: Real, y0: Real, y1: Real) -> (Real, Real) {
    if y1 > 0.0 {
        if y0 > 0.0 {
            let z0 = y0 / e0;
            let z1 = y1 / e1;
            let g = z0 * z0 + z1 * z1 - 1.0;
            if g != 0.0 {
                let r0 = (e0 / e1).powi(2);
                let sbar = bisect_root(r0, z0, z1, g);
                return (r0 * y0 / (sbar + r0), y1 / (sbar + 1.0));
            }
            return (y0, y1);
        }
        return (0.0, e1);
    }
    let numer0 = e0 * y0;
    let denom0 = e0 * e0 - e1 * e1;
    if numer0 < denom0 {
        let xde0 = numer0 / denom0;
        (e0 * xde0, e1 * (1.0 - xde0 * xde0).max(0.0).sqrt())
    } else {
        (e0, 0.0)
    }
}

fn bisect_root(r0: Real, z0: Real, z1: Real, g: Real) -> Real {
    let n0 = r0 * z0;
    let mut s0 = z1 - 1.0;
    let mut s1 = if g < 0.0 {
        0.0
    } else {
        (n0 * n0 + z1 * z1).sqrt() - 1.0
    };
    let mut s = 0.0;
    for _ in 0..200 {
        s = 0.5 * (s0 + s1);
        if s == s0 || s == s1 {
            break;
        }
        let ratio0 = n0 / (s + r0);
        let ratio1 = z1 / (s + 1.0);
        let gv = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
        if gv > 0.0 {
            s0 = s;
        } else if gv < 0.0 {
            s1 = s;
        } else {
            break;
        }
    }
    s
}

/// Distance from `p` to a solid ellipse (0 inside), m.
pub fn distance_ellipse(p: Vec2, e: &Ellipse) -> Real {
    if e.contains(p) {
        0.0
    } else {
        (closest_point_ellipse(p, e) - p).length()
    }
}

/// Whether a solid ellipse and a segment overlap by more than touching (exact:
/// the affine map onto the unit disc keeps the segment a segment).
pub fn ellipse_overlaps_segment(e: &Ellipse, s: &Segment) -> bool {
    let us = Segment::new(e.to_unit(s.a), e.to_unit(s.b));
    closest_point_segment(Vec2::ZERO, &us).length_squared() < 1.0
}

/// Whether a solid ellipse and a solid disc overlap (by more than touching).
pub fn ellipse_overlaps_circle(e: &Ellipse, c: &Circle) -> bool {
    e.contains(c.c) || (closest_point_ellipse(c.c, e) - c.c).length() < c.r
}

/// Whether two solid ellipses overlap (by more than touching). Exact up to
/// rounding: in B's unit-disc frame A is again an ellipse, and they overlap iff
/// that ellipse comes closer than 1 to the origin ([`closest_point_ellipse`]).
pub fn ellipses_overlap(ea: &Ellipse, eb: &Ellipse) -> bool {
    if ea.contains(eb.c) || eb.contains(ea.c) {
        return true;
    }
    if !ea.aabb().overlaps(&eb.aabb()) {
        return false;
    }
    let image = ellipse_in_unit_frame(ea, eb);
    (closest_point_ellipse(Vec2::ZERO, &image)).length_squared() < 1.0
}

/// The image of ellipse `e` in the unit-disc frame of `frame`
/// (see [`Ellipse::to_unit`]), itself an ellipse.
pub fn ellipse_in_unit_frame(e: &Ellipse, frame: &Ellipse) -> Ellipse {
    // M = diag(1/a_f, 1/b_f) · R(rot_e − rot_f) · diag(a_e, b_e) maps the unit
    // disc onto the image; its semi-axes are the singular values of M, along
    // the eigenvectors of M Mᵀ.
    let (s, c) = (e.rot - frame.rot).sin_cos();
    let (p, q) = (e.a * c / frame.a, -e.b * s / frame.a);
    let (r, t) = (e.a * s / frame.b, e.b * c / frame.b);
    let (m11, m12, m22) = (p * p + q * q, p * r + q * t, r * r + t * t);
    let half_diff = 0.5 * (m11 - m22);
    let l1 = 0.5 * (m11 + m22) + (half_diff * half_diff + m12 * m12).sqrt();
    let det = p * t - q * r;
    let l2 = det * det / l1;
    Ellipse {
        c: frame.to_unit(e.c),
        a: l1.sqrt(),
        b: l2.sqrt(),
        rot: 0.5 * (2.0 * m12).atan2(m11 - m22),
    }
}

/// Convex hull of `pts` into `out`, counter-clockwise, without collinear
/// points (Andrew's monotone chain, O(n log n); `out` is reused). Fewer
/// than 3 distinct points, or all on one line, give an empty `out`.
pub fn convex_hull(pts: &[Vec2], out: &mut Vec<Vec2>) {
    let mut sorted = std::mem::take(out);
    sorted.clear();
    sorted.extend_from_slice(pts);
    sorted.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    sorted.dedup();
    let mut hull: Vec<Vec2> = Vec::with_capacity(sorted.len() + 1);
    if sorted.len() >= 3 {
        let turn = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
        // Lower chain left to right, then upper chain right to left; each
        // chain's last point is the next one's first.
        let chain = |hull: &mut Vec<Vec2>, p: Vec2, start: usize| {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        };
        for &p in &sorted {
            chain(&mut hull, p, 0);
        }
        let lower = hull.len();
        for &p in sorted.iter().rev().skip(1) {
            chain(&mut hull, p, lower - 1);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        hull.clear();
    }
    *out = hull;
}
