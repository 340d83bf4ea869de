//! A small seeded random-number generator (SplitMix64). Passed in
//! explicitly wherever randomness is needed; there is no global RNG. Its
//! output is fixed by its definition, so seeds reproduce bit for bit on any
//! platform and any version of this crate's dependencies.

use crate::math::Real;

/// SplitMix64 (Steele, Lea, Flood 2014).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// An independent stream for `(seed, stream)`, e.g. one per purpose.
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut r = Self(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        r.next_u64();
        r
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> Real {
        (self.next_u64() >> 11) as Real * (1.0 / (1u64 << 53) as Real)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: Real, hi: Real) -> Real {
        lo + (hi - lo) * self.unit()
    }
}

/// The SplitMix64 output function applied to `x`: a bijective 64-bit mix
/// whose every output bit depends on every input bit.
fn mix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Counter-based random bits: a pure function of `key` (e.g. seed, step,
/// agent, ray, channel), each word folded in through the SplitMix64 mix.
/// Randomness drawn this way does not depend on the order in which it is
/// drawn, so parallel loops get the same numbers at any thread count.
pub fn hash_key(key: &[u64]) -> u64 {
    key.iter()
        .fold(0x6A09_E667_F3BC_C909, |h, &k| mix(h ^ mix(k)))
}

/// Uniform in [0, 1) from [`hash_key`]`(key)`.
pub fn unit_at(key: &[u64]) -> Real {
    (hash_key(key) >> 11) as Real * (1.0 / (1u64 << 53) as Real)
}

/// Standard normal N(0, 1) from `key` (Box–Muller on two counter-based
/// uniforms, the key extended by 0 and 1): a pure function of `key`.
pub fn gaussian_at(key: &[u64; 4]) -> Real {
    let [a, b, c, d] = *key;
    // u1 in (0, 1] so the logarithm is finite.
    let u1 = 1.0 - unit_at(&[a, b, c, d, 0]);
    let u2 = unit_at(&[a, b, c, d, 1]);
    (-2.0 * u1.ln()).sqrt() * (crate::math::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counter_based_normals_are_pure_and_standard() {
        assert_eq!(gaussian_at(&[1, 2, 3, 4]), gaussian_at(&[1, 2, 3, 4]));
        assert_ne!(gaussian_at(&[1, 2, 3, 4]), gaussian_at(&[2, 2, 3, 4]));
        assert_ne!(hash_key(&[1, 2]), hash_key(&[2, 1]));
        let xs: Vec<Real> = (0..20_000).map(|k| gaussian_at(&[9, k, 0, 0])).collect();
        let n = xs.len() as Real;
        let mean = xs.iter().sum::<Real>() / n;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<Real>() / n;
        // Standard errors: 0.007 for the mean, 0.01 for the variance.
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.04, "{var}");
        let tail = xs.iter().filter(|x| x.abs() > 1.96).count() as Real / n;
        assert!((tail - 0.05).abs() < 0.008, "{tail}");
    }

    #[test]
    fn splitmix_reference_values() {
        // First outputs of SplitMix64 seeded with 1234567 (published test vector).
        let mut r = Rng::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
    }

    #[test]
    fn unit_is_in_range_and_spread() {
        let mut r = Rng::new(7);
        let xs: Vec<Real> = (0..10_000).map(|_| r.unit()).collect();
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        let mean = xs.iter().sum::<Real>() / xs.len() as Real;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
    }
}
