//! Small statistics for comparing methods over seeds: mean and sample
//! standard deviation, a percentile-bootstrap confidence interval of the
//! mean, and two paired tests (Wilcoxon signed-rank, sign test). Everything
//! is deterministic: the bootstrap takes its [`Rng`] from the caller.
//!
//! Formulas and choices are in `docs/METRICS.md` ("Statistics in
//! `compare`").

use crate::math::Real;
use crate::metrics::median_sorted;
use crate::rng::Rng;
use serde::Serialize;

/// Mean and sample standard deviation (divisor n − 1; 0 for n = 1).
/// `None` for no values.
pub fn mean_sd(xs: &[Real]) -> Option<(Real, Real)> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    let mean = xs.iter().sum::<Real>() / n as Real;
    let var = if n > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (n - 1) as Real
    } else {
        0.0
    };
    Some((mean, var.sqrt()))
}

/// Median of `xs` in any order (mean of the two middle values for an even
/// count). `None` for no values.
pub fn median(xs: &[Real]) -> Option<Real> {
    let mut s = xs.to_vec();
    s.sort_unstable_by(Real::total_cmp);
    median_sorted(&s)
}

/// A uniform index in 0..n (n ≥ 1) from 64 random bits, by the
/// multiply-high map (bias below n / 2⁶⁴).
fn index(rng: &mut Rng, n: usize) -> usize {
    ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize
}

/// Percentile-bootstrap confidence interval of the mean at `level` (e.g.
/// 0.95): draw `resamples` (B) samples of size n with replacement from `xs`,
/// take each one's mean, sort them into m₀ ≤ … ≤ m_{B−1} and return
/// (m_k, m_{B−1−k}) with k = ⌊B·(1 − level)/2⌋. For B = 2000 at 95 %: the
/// 51st and the 1950th of 2000. `None` for no values or B = 0.
pub fn bootstrap_mean_ci(
    xs: &[Real],
    resamples: usize,
    level: Real,
    rng: &mut Rng,
) -> Option<(Real, Real)> {
    let n = xs.len();
    if n == 0 || resamples == 0 {
        return None;
    }
    let mut means: Vec<Real> = (0..resamples)
        .map(|_| (0..n).map(|_| xs[index(rng, n)]).sum::<Real>() / n as Real)
        .collect();
    means.sort_unstable_by(Real::total_cmp);
    let k = ((resamples as Real * (1.0 - level) / 2.0).floor() as usize).min(resamples - 1);
    Some((means[k], means[resamples - 1 - k]))
}

/// Complementary error function, erfc(x) = 1 − erf(x), by the Chebyshev
/// fit of Press et al., *Numerical Recipes* §6.2 (fractional error below
/// 1.2·10⁻⁷ everywhere).
pub fn erfc(x: Real) -> Real {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// Standard normal distribution function Φ(z).
pub fn normal_cdf(z: Real) -> Real {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// Largest number of non-zero differences for which the Wilcoxon p-value
/// is exact; above it, the normal approximation.
pub const WILCOXON_EXACT_MAX: usize = 25;

/// Result of a Wilcoxon signed-rank test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Wilcoxon {
    /// Non-zero differences (zeros are dropped).
    pub n: usize,
    /// W⁺: sum of the ranks of the positive differences (ties get the mean
    /// of the ranks they span).
    pub w_plus: Real,
    /// Two-sided p-value.
    pub p: Real,
    /// Whether `p` is exact (n ≤ [`WILCOXON_EXACT_MAX`]) or the normal
    /// approximation.
    pub exact: bool,
}

/// Ranks 1..n of `|d|` in ascending order, ties given their mean rank,
/// doubled so they are integers; and Σ(t³ − t) over tie groups.
fn doubled_ranks(d: &[Real]) -> (Vec<u64>, Real) {
    let n = d.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()).then(a.cmp(&b)));
    let mut r2 = vec![0u64; n];
    let mut ties = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && d[order[j]].abs() == d[order[i]].abs() {
            j += 1;
        }
        // Positions i..j (0-based) hold ranks i+1..=j: mean (i+1+j)/2, doubled.
        for &k in &order[i..j] {
            r2[k] = (i + 1 + j) as u64;
        }
        let t = (j - i) as Real;
        ties += t * t * t - t;
        i = j;
    }
    (r2, ties)
}

/// Wilcoxon signed-rank test of "the differences are symmetric about 0",
/// two-sided. Zero differences are dropped (Wilcoxon's convention), the rest
/// ranked by |d| with mean ranks for ties. For n ≤ [`WILCOXON_EXACT_MAX`]
/// non-zero differences the p-value is exact: the null distribution of W⁺
/// over all 2ⁿ sign assignments of the observed ranks (so exact given ties
/// too), p = min(1, 2·min(P(W⁺ ≤ w), P(W⁺ ≥ w))). Above, the normal
/// approximation with tie correction and continuity correction:
/// z = (|w − n(n+1)/4| − ½) / σ, σ² = n(n+1)(2n+1)/24 − Σ(t³ − t)/48,
/// p = 2(1 − Φ(z)). `None` when every difference is zero (or none is
/// given); non-finite differences must be filtered out first.
pub fn wilcoxon_signed_rank(diffs: &[Real]) -> Option<Wilcoxon> {
    let d: Vec<Real> = diffs.iter().copied().filter(|&x| x != 0.0).collect();
    let n = d.len();
    if n == 0 {
        return None;
    }
    let (r2, ties) = doubled_ranks(&d);
    let w2: u64 = d
        .iter()
        .zip(&r2)
        .filter(|(x, _)| **x > 0.0)
        .map(|(_, r)| r)
        .sum();
    let w_plus = w2 as Real / 2.0;
    if n <= WILCOXON_EXACT_MAX {
        // counts[s] = number of sign assignments with doubled W⁺ = s.
        let total: u64 = r2.iter().sum();
        let mut counts = vec![0.0 as Real; total as usize + 1];
        counts[0] = 1.0;
        let mut reach = 0usize;
        for &r in &r2 {
            let r = r as usize;
            for s in (0..=reach).rev() {
                counts[s + r] += counts[s];
            }
            reach += r;
        }
        let all = (2.0 as Real).powi(n as i32);
        let lower: Real = counts[..=w2 as usize].iter().sum::<Real>() / all;
        let upper: Real = counts[w2 as usize..].iter().sum::<Real>() / all;
        let p = (2.0 * lower.min(upper)).min(1.0);
        return Some(Wilcoxon {
            n,
            w_plus,
            p,
            exact: true,
        });
    }
    let nf = n as Real;
    let mean = nf * (nf + 1.0) / 4.0;
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - ties / 48.0;
    let p = if var <= 0.0 {
        1.0
    } else {
        let z = ((w_plus - mean).abs() - 0.5).max(0.0) / var.sqrt();
        (2.0 * (1.0 - normal_cdf(z))).min(1.0)
    };
    Some(Wilcoxon {
        n,
        w_plus,
        p,
        exact: false,
    })
}

/// Result of a sign test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SignTest {
    /// Positive differences.
    pub plus: usize,
    /// Negative differences (zeros are dropped).
    pub minus: usize,
    /// Two-sided exact binomial p-value.
    pub p: Real,
}

/// Sign test, two-sided and exact: with k = min(n⁺, n⁻) of n = n⁺ + n⁻
/// non-zero differences, p = min(1, 2·P(X ≤ k)) for X ~ Binomial(n, ½).
/// `None` when every difference is zero (or none is given).
pub fn sign_test(diffs: &[Real]) -> Option<SignTest> {
    let plus = diffs.iter().filter(|&&x| x > 0.0).count();
    let minus = diffs.iter().filter(|&&x| x < 0.0).count();
    let n = plus + minus;
    if n == 0 {
        return None;
    }
    let k = plus.min(minus);
    let cdf = if n <= 62 {
        // Exact: Σ_{j ≤ k} C(n, j) in integers, over 2ⁿ.
        let (mut c, mut sum) = (1u128, 1u128);
        for j in 0..k {
            c = c * (n - j) as u128 / (j + 1) as u128;
            sum += c;
        }
        sum as Real / (2.0 as Real).powi(n as i32)
    } else {
        // Binomial(n, ½) probabilities in log space (no underflow).
        let mut log_pmf = -(n as Real) * std::f64::consts::LN_2;
        let mut cdf = log_pmf.exp();
        for j in 0..k {
            log_pmf += ((n - j) as Real).ln() - ((j + 1) as Real).ln();
            cdf += log_pmf.exp();
        }
        cdf
    };
    Some(SignTest {
        plus,
        minus,
        p: (2.0 * cdf).min(1.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[track_caller]
    fn close(got: Real, want: Real, tol: Real) {
        assert!((got - want).abs() <= tol, "got {got}, want {want}");
    }

    #[test]
    fn mean_sd_and_median() {
        let (m, sd) = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        close(m, 5.0, 1e-12);
        close(sd, (32.0 / 7.0 as Real).sqrt(), 1e-12);
        assert_eq!(mean_sd(&[3.0]), Some((3.0, 0.0)));
        assert_eq!(mean_sd(&[]), None);
        assert_eq!(median(&[5.0, 1.0, 3.0, 2.0]), Some(2.5));
    }

    #[test]
    fn normal_distribution_function() {
        close(normal_cdf(0.0), 0.5, 1e-7);
        close(normal_cdf(1.959_963_985), 0.975, 1e-7);
        close(normal_cdf(-1.0), 0.158_655_254, 1e-7);
        close(erfc(0.5), 0.479_500_122, 1e-7);
    }

    /// P(W⁺ ≤ w) for untied ranks 1..=n by enumerating all 2ⁿ sign patterns.
    fn brute_lower(n: usize, w: u64) -> Real {
        let hits = (0u64..1 << n)
            .filter(|mask| {
                let s: u64 = (0..n)
                    .filter(|i| mask >> i & 1 == 1)
                    .map(|i| i as u64 + 1)
                    .sum();
                s <= w
            })
            .count();
        hits as Real / (1u64 << n) as Real
    }

    #[test]
    fn wilcoxon_exact_small_cases_by_hand() {
        // All five positive: W⁺ = 15, P(W⁺ ≥ 15) = 1/32, two-sided 1/16.
        let w = wilcoxon_signed_rank(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert_eq!((w.n, w.w_plus, w.exact), (5, 15.0, true));
        close(w.p, 0.0625, 1e-15);
        // One negative of rank 1: W⁺ = 14; P(W⁺ ≥ 14) = P(W⁻ ≤ 1) = 2/32.
        let w = wilcoxon_signed_rank(&[-1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert_eq!(w.w_plus, 14.0);
        close(w.p, 0.125, 1e-15);
        // Zeros are dropped; signs flip symmetrically.
        let w0 = wilcoxon_signed_rank(&[0.0, 1.0, -2.0, -3.0, -4.0, -5.0, 0.0]).unwrap();
        assert_eq!((w0.n, w0.w_plus), (5, 1.0));
        close(w0.p, 0.125, 1e-15);
        assert_eq!(wilcoxon_signed_rank(&[0.0, 0.0]), None);
        // n = 1: p = 1.
        close(wilcoxon_signed_rank(&[3.0]).unwrap().p, 1.0, 0.0);
    }

    #[test]
    fn wilcoxon_exact_on_darwins_maize_data() {
        // Darwin's Zea mays height differences (Fisher 1935), n = 15: the
        // negatives have ranks 10 and 14, so W⁻ = 24, W⁺ = 96. Exact
        // two-sided p = 2·P(W⁺ ≤ 24) = 0.041259765625 (1352/32768), as
        // SciPy's `wilcoxon` reports; checked here by brute force too.
        let d = [
            6.0, 8.0, 14.0, 16.0, 23.0, 24.0, 28.0, 29.0, 41.0, -48.0, 49.0, 56.0, 60.0, -67.0,
            75.0,
        ];
        let w = wilcoxon_signed_rank(&d).unwrap();
        assert_eq!((w.n, w.w_plus, w.exact), (15, 96.0, true));
        close(w.p, 2.0 * brute_lower(15, 24), 1e-15);
        close(w.p, 0.041_259_765_625, 1e-15);
    }

    #[test]
    fn wilcoxon_ties_use_mean_ranks() {
        // |d| = 1, 1, 2 → ranks 1.5, 1.5, 3; W⁺ = 1.5 + 3 = 4.5.
        // Doubled ranks 3, 3, 6: sums over the 8 sign patterns are
        // 0, 3, 3, 6, 6, 9, 9, 12; doubled W⁺ = 9, P(≥ 9) = 3/8, P(≤ 9) = 7/8.
        let w = wilcoxon_signed_rank(&[1.0, -1.0, 2.0]).unwrap();
        assert_eq!(w.w_plus, 4.5);
        close(w.p, 0.75, 1e-15);
    }

    #[test]
    fn wilcoxon_normal_approximation_above_25() {
        // 30 differences 1..=30, all positive but 1..=5: W⁻ = 15, W⁺ = 450.
        let d: Vec<Real> = (1..=30)
            .map(|k| if k <= 5 { -(k as Real) } else { k as Real })
            .collect();
        let w = wilcoxon_signed_rank(&d).unwrap();
        assert!(!w.exact);
        assert_eq!(w.w_plus, 450.0);
        // Mean 232.5, σ² = 30·31·61/24 = 2363.75.
        let z = (450.0 - 232.5 - 0.5) / 2363.75_f64.sqrt();
        close(w.p, 2.0 * (1.0 - normal_cdf(z)), 1e-12);
        assert!(w.p < 1e-5, "{}", w.p);
        // Symmetric differences: p near 1.
        let sym: Vec<Real> = (1..=40)
            .map(|k| if k % 2 == 0 { k as Real } else { -(k as Real) })
            .collect();
        assert!(wilcoxon_signed_rank(&sym).unwrap().p > 0.8);
    }

    #[test]
    fn sign_test_on_known_values() {
        // 9 of 10 positive: p = 2·(1 + 10)/1024.
        let mut d = vec![1.0; 9];
        d.push(-1.0);
        let s = sign_test(&d).unwrap();
        assert_eq!((s.plus, s.minus), (9, 1));
        close(s.p, 22.0 / 1024.0, 1e-15);
        // Balanced: p = 1; zeros dropped.
        close(sign_test(&[1.0, -1.0, 0.0]).unwrap().p, 1.0, 0.0);
        assert_eq!(sign_test(&[0.0]), None);
        // Both branches against 2·Σ_{j≤k} C(n, j)/2ⁿ computed exactly
        // elsewhere (Python `math.comb`): 23 of 62 (integers), 40 of 100
        // (log space).
        let split = |n: usize, k: usize| -> Vec<Real> {
            (0..n).map(|i| if i < k { -1.0 } else { 1.0 }).collect()
        };
        close(
            sign_test(&split(62, 23)).unwrap().p,
            0.055_897_226_699_711_13,
            1e-15,
        );
        close(
            sign_test(&split(100, 40)).unwrap().p,
            0.056_887_933_640_980_79,
            1e-12,
        );
        // Large n does not underflow: 600 vs 400 is far from even.
        let big: Vec<Real> = (0..1000)
            .map(|i| if i < 600 { 1.0 } else { -1.0 })
            .collect();
        let p = sign_test(&big).unwrap().p;
        assert!(p > 0.0 && p < 1e-9, "{p}");
    }

    #[test]
    fn bootstrap_ci_contains_the_mean_and_narrows_with_n() {
        let draw = |n: usize, seed: u64| -> Vec<Real> {
            let mut r = Rng::new(seed);
            (0..n).map(|_| r.range(0.0, 10.0)).collect()
        };
        let mut widths = Vec::new();
        for n in [5, 20, 80, 320] {
            let xs = draw(n, 3);
            let (mean, _) = mean_sd(&xs).unwrap();
            let (lo, hi) = bootstrap_mean_ci(&xs, 2000, 0.95, &mut Rng::new(11)).unwrap();
            assert!(lo <= mean && mean <= hi, "n {n}: {lo} {mean} {hi}");
            widths.push(hi - lo);
        }
        assert!(widths.windows(2).all(|w| w[1] < w[0]), "{widths:?}");
        // Quadrupling n roughly halves the width (∝ 1/√n).
        let ratio = widths[1] / widths[3];
        assert!((1.5..6.0).contains(&ratio), "{ratio}");
        // Deterministic for a given RNG seed; a constant sample is a point.
        let xs = draw(12, 5);
        assert_eq!(
            bootstrap_mean_ci(&xs, 500, 0.95, &mut Rng::new(1)),
            bootstrap_mean_ci(&xs, 500, 0.95, &mut Rng::new(1))
        );
        assert_eq!(
            bootstrap_mean_ci(&[2.5; 4], 100, 0.95, &mut Rng::new(1)),
            Some((2.5, 2.5))
        );
        assert_eq!(bootstrap_mean_ci(&[], 100, 0.95, &mut Rng::new(1)), None);
    }
}
