//! Scalar and vector types shared by every module, small angle helpers,
//! boxes, the FNV-1a hash, the coordinate limit ([`MAX_COORD`]) and a
//! streaming quantile sketch ([`QuantileSketch`]).
//!
//! Everything inside the library is SI: metres, seconds, radians. One
//! definition of [`Real`] and [`Vec2`] keeps the precision in one place.

/// The scalar type of the whole library (metres, seconds, radians).
pub type Real = f64;

/// A 2-D vector or point in metres (world frame unless a doc says otherwise).
pub type Vec2 = glam::DVec2;

/// π as a [`Real`].
pub const PI: Real = std::f64::consts::PI;
/// 2π as a [`Real`].
pub const TAU: Real = std::f64::consts::TAU;

/// Shorthand constructor for a [`Vec2`].
#[inline]
pub const fn v2(x: Real, y: Real) -> Vec2 {
    Vec2::new(x, y)
}

/// A planar pose: position in metres and heading in radians (counter-clockwise
/// from +x).
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Position, m.
    pub p: Vec2,
    /// Heading, rad.
    pub theta: Real,
}

impl Pose {
    /// A pose from its parts.
    pub const fn new(p: Vec2, theta: Real) -> Self {
        Self { p, theta }
    }
    /// Unit vector along the heading.
    #[inline]
    pub fn heading(&self) -> Vec2 {
        unit(self.theta)
    }
    /// Maps a point from this pose's body frame to the world frame.
    #[inline]
    pub fn to_world(&self, local: Vec2) -> Vec2 {
        self.p + rotate(local, self.theta)
    }
    /// Maps a world point into this pose's body frame.
    #[inline]
    pub fn to_local(&self, world: Vec2) -> Vec2 {
        rotate(world - self.p, -self.theta)
    }
}

/// Unit vector at angle `a` (rad).
#[inline]
pub fn unit(a: Real) -> Vec2 {
    let (s, c) = a.sin_cos();
    v2(c, s)
}

/// Rotates `v` counter-clockwise by `a` (rad).
#[inline]
pub fn rotate(v: Vec2, a: Real) -> Vec2 {
    let (s, c) = a.sin_cos();
    v2(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// Rotates `v` by +90°.
#[inline]
pub fn perp(v: Vec2) -> Vec2 {
    v2(-v.y, v.x)
}

/// 2-D cross product (z component of `a × b`).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> Real {
    a.x * b.y - a.y * b.x
}

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_angle(a: Real) -> Real {
    if a > -PI && a <= PI {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Angle of a vector (rad), 0 for the zero vector.
#[inline]
pub fn angle_of(v: Vec2) -> Real {
    if v == Vec2::ZERO { 0.0 } else { v.y.atan2(v.x) }
}

/// Normalises `v`, or returns `fallback` when `v` is (nearly) zero or not finite.
#[inline]
pub fn normalize_or(v: Vec2, fallback: Vec2) -> Vec2 {
    let n = v.length();
    if n > 1e-12 && n.is_finite() {
        v / n
    } else {
        fallback
    }
}

/// An axis-aligned box, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

impl Aabb {
    /// The empty box (contains nothing; `union` with anything gives that thing).
    pub const EMPTY: Aabb = Aabb {
        min: Vec2::splat(Real::INFINITY),
        max: Vec2::splat(Real::NEG_INFINITY),
    };
    /// Box from two corners in any order.
    pub fn from_corners(a: Vec2, b: Vec2) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }
    /// Box around a circle.
    pub fn around(c: Vec2, r: Real) -> Self {
        Self {
            min: c - Vec2::splat(r),
            max: c + Vec2::splat(r),
        }
    }
    /// Smallest box holding both.
    pub fn union(self, o: Aabb) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }
    /// Grows the box to include `p`.
    pub fn include(self, p: Vec2) -> Self {
        Self {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }
    /// Grows the box by `m` on every side.
    pub fn inflate(self, m: Real) -> Self {
        Self {
            min: self.min - Vec2::splat(m),
            max: self.max + Vec2::splat(m),
        }
    }
    /// Whether `p` is inside or on the edge.
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
    /// Whether the boxes overlap (touching counts).
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x
            && o.min.x <= self.max.x
            && self.min.y <= o.max.y
            && o.min.y <= self.max.y
    }
}

/// FNV-1a 64-bit hash: a small stable hash for golden tests and run ids
/// (unlike `DefaultHasher`, it never changes between Rust versions).
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(pub u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// Feeds the exact bits of a float.
    pub fn write_real(&mut self, x: Real) {
        self.write(&x.to_bits().to_le_bytes());
    }
}

/// Largest coordinate a scenario (its world, poses and map) may use, m
/// (±100 km).
pub const MAX_COORD: Real = 1e5;

/// Nearest-rank quantiles of a stream of non-negative values in O(1)
/// memory per value: a histogram with logarithmic bins of relative width
/// 0.5 % from 1e-6 up (values below 1e-6 share a bin with 0), each bin
/// keeping its count and the largest value it saw. [`quantile`] returns
/// that largest value of the bin holding the nearest-rank sample, so the
/// answer is a value actually observed, at or above the exact quantile and
/// less than 0.5 % above it (exact for values below 1e-6, e.g. 0).
///
/// [`quantile`]: Self::quantile
#[derive(Clone, Debug, Default)]
pub struct QuantileSketch {
    counts: Vec<u64>,
    maxes: Vec<Real>,
    n: u64,
}

/// Smallest value with its own bin.
const SKETCH_FLOOR: Real = 1e-6;
/// Relative width of a bin.
const SKETCH_STEP: Real = 0.005;

impl QuantileSketch {
    fn bin(x: Real) -> usize {
        if x < SKETCH_FLOOR {
            0
        } else {
            1 + ((x / SKETCH_FLOOR).ln() / SKETCH_STEP.ln_1p()) as usize
        }
    }
    /// Makes room for values up to `x` now, so that adding them later does
    /// not allocate (about 16 B per bin: 44 KB up to 1.0).
    pub fn reserve_up_to(&mut self, x: Real) {
        let b = Self::bin(x.max(0.0));
        if b >= self.counts.len() {
            self.counts.resize(b + 1, 0);
            self.maxes.resize(b + 1, 0.0);
        }
    }
    /// Adds a value (negative and NaN values count as 0).
    pub fn add(&mut self, x: Real) {
        let x = if x > 0.0 { x } else { 0.0 };
        let b = Self::bin(x);
        if b >= self.counts.len() {
            self.counts.resize(b + 1, 0);
            self.maxes.resize(b + 1, 0.0);
        }
        self.counts[b] += 1;
        self.maxes[b] = self.maxes[b].max(x);
        self.n += 1;
    }
    /// Values added.
    pub fn len(&self) -> u64 {
        self.n
    }
    /// Whether no value was added.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The nearest-rank q-quantile (the ⌈q·n⌉-th smallest value, q ∈
    /// [0, 1]) to within the bin width; `None` when empty.
    pub fn quantile(&self, q: Real) -> Option<Real> {
        if self.n == 0 {
            return None;
        }
        let qn = (q * self.n as Real * 1e9).round() / 1e9;
        let rank = (qn.ceil() as u64).clamp(1, self.n);
        let mut seen = 0;
        for (c, m) in self.counts.iter().zip(&self.maxes) {
            seen += c;
            if seen >= rank {
                return Some(*m);
            }
        }
        self.maxes.last().copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_half_open_range() {
        for k in -20..=20 {
            let a = k as Real * 0.7;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-9);
        }
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-9);
    }

    #[test]
    fn pose_round_trips_points() {
        let pose = Pose::new(v2(1.0, -2.0), 0.8);
        let q = v2(0.3, 0.4);
        let back = pose.to_local(pose.to_world(q));
        assert!((back - q).length() < 1e-12);
        assert!((pose.to_world(v2(1.0, 0.0)) - pose.p - pose.heading()).length() < 1e-12);
    }

    #[test]
    fn fnv_is_stable() {
        let mut h = Fnv1a::default();
        h.write(b"flockform");
        // Reference value of FNV-1a-64 computed by hand from its definition.
        let mut r: u64 = 0xcbf2_9ce4_8422_2325;
        for b in b"flockform" {
            r ^= *b as u64;
            r = r.wrapping_mul(0x100_0000_01b3);
        }
        assert_eq!(h.0, r);
        let mut h2 = Fnv1a::default();
        h2.write(b"flockforn");
        assert_ne!(h.0, h2.0);
    }

    #[test]
    fn sketch_quantiles_are_within_half_a_percent() {
        let mut s = QuantileSketch::default();
        assert_eq!(s.quantile(0.99), None);
        let xs: Vec<Real> = (1..=1000).map(|k| k as Real * 0.01).collect();
        for &x in xs.iter().rev() {
            s.add(x);
        }
        // Nearest rank: the 990th smallest is 9.90.
        let p = s.quantile(0.99).unwrap();
        assert!((9.90..9.90 * 1.005).contains(&p), "{p}");
        assert!(xs.contains(&p), "an observed value");
        assert_eq!(s.quantile(1.0), Some(10.0));
        // Zeros are exact.
        let mut z = QuantileSketch::default();
        for k in 0..100 {
            z.add(if k < 99 { 0.0 } else { 2.3 });
        }
        assert_eq!(z.quantile(0.99), Some(0.0));
        assert_eq!(z.quantile(1.0), Some(2.3));
    }
}
