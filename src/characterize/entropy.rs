//! Conditional entropy of a cyclic sequence (paper eq. 11-12), behind one interface:
//! the paper's plug-in `binned` estimator, approximate entropy (Pincus) and sample
//! entropy (Richman and Moorman), after one of three standardizations.
//!
//! All estimators read the sequence cyclically (a contour is closed): there are `n`
//! templates, the one at `i` being `(phi_{i-m}, .., phi_{i-1})` followed by
//! `phi_i`. Natural logarithms throughout. Every function returns a finite value for
//! every input: an empty, one-point or constant sequence has entropy 0, and
//! non-finite values are replaced by 0 before standardization.

use serde::{Deserialize, Serialize};

/// Which conditional-entropy estimator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// The paper's plug-in estimator on bins of width `r` (eq. 12), default.
    #[default]
    Binned,
    /// Approximate entropy (Pincus 1991), tolerance `r`, length `m`, cyclic.
    ApEn,
    /// Sample entropy (Richman and Moorman 2000), tolerance `r`, length `m`, cyclic.
    SampEn,
}

/// How a sequence is standardized before binning or matching.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Standardize {
    /// `(x - mean) / std` (population std), as in the paper; default.
    #[default]
    MeanStd,
    /// `(x - median) / (1.4826 MAD)`; when the MAD is 0 (more than half the values
    /// equal, e.g. torsion 0 on straight runs) the scale is `1.2533` times the mean
    /// absolute deviation from the median instead.
    MedianMad,
    /// Ranks (ties get their average rank), then mean/std: only the order of the
    /// values counts.
    Rank,
}

/// Settings of one entropy estimate. `Default` is the paper's (binned, mean/std,
/// m = 2, r = 0.1); the pipeline's shipped settings come from
/// [`crate::characterize::Params`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntropyConfig {
    /// The estimator.
    pub estimator: Estimator,
    /// The standardization.
    pub standardize: Standardize,
    /// History length `m`.
    pub m: usize,
    /// Bin width (binned) or tolerance (ApEn, SampEn), in standardized units.
    pub r: f64,
}

impl Default for EntropyConfig {
    fn default() -> Self {
        EntropyConfig {
            estimator: Estimator::Binned,
            standardize: Standardize::MeanStd,
            m: 2,
            r: 0.1,
        }
    }
}

/// The median of an ascending slice, 0 when empty.
fn median_sorted(v: &[f64]) -> f64 {
    crate::geom::median_sorted(v).unwrap_or(0.0)
}

/// A sequence whose population standard deviation is at most this fraction of its
/// largest magnitude counts as constant: rounding noise (e.g. the tangent angles
/// of a finely sampled circle, equal up to about 1e-8 relative) must not be standardized into
/// a full-entropy sequence.
pub const CONSTANT_TOLERANCE: f64 = 1e-6;

struct Moments {
    mean: f64,
    sd: f64,
}

fn moments(x: &[f64]) -> Moments {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    Moments {
        mean,
        sd: var.sqrt(),
    }
}

/// Whether `x` is constant up to [`CONSTANT_TOLERANCE`].
pub fn is_constant(x: &[f64]) -> bool {
    let sd = moments(x).sd;
    let mag = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    !(sd > CONSTANT_TOLERANCE * mag && sd.is_finite())
}

fn mean_std(x: &[f64]) -> Option<Vec<f64>> {
    let Moments { mean, sd } = moments(x);
    if !(sd > 0.0 && sd.is_finite()) {
        return None;
    }
    Some(x.iter().map(|v| (v - mean) / sd).collect())
}

/// Average ranks from 0 (ties share the mean of their ranks).
pub(crate) fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]).then(a.cmp(&b)));
    let mut out = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0;
        for &k in &idx[i..=j] {
            out[k] = avg;
        }
        i = j + 1;
    }
    out
}

/// Standardizes `x`; `None` when it is empty or constant (see [`is_constant`]):
/// entropy 0. Non-finite values are replaced by 0 first.
///
/// ```
/// use lacuna::characterize::entropy::{standardize, Standardize};
/// let z = standardize(&[1.0, 2.0, 3.0], Standardize::MeanStd).unwrap();
/// assert!((z.iter().sum::<f64>()).abs() < 1e-12);
/// assert!(standardize(&[5.0; 4], Standardize::Rank).is_none());
/// ```
pub fn standardize(x: &[f64], how: Standardize) -> Option<Vec<f64>> {
    if x.is_empty() {
        return None;
    }
    let x: Vec<f64> = x
        .iter()
        .map(|v| if v.is_finite() { *v } else { 0.0 })
        .collect();
    if is_constant(&x) {
        return None;
    }
    match how {
        Standardize::MeanStd => mean_std(&x),
        Standardize::Rank => mean_std(&ranks(&x)),
        Standardize::MedianMad => {
            let mut s = x.clone();
            s.sort_by(f64::total_cmp);
            let med = median_sorted(&s);
            let mut dev: Vec<f64> = x.iter().map(|v| (v - med).abs()).collect();
            dev.sort_by(f64::total_cmp);
            let mad = median_sorted(&dev);
            let mean_abs = dev.iter().sum::<f64>() / dev.len() as f64;
            let scale = if mad > 0.0 {
                1.4826 * mad
            } else {
                1.2533 * mean_abs
            };
            if !(scale > 0.0 && scale.is_finite()) {
                return None;
            }
            Some(x.iter().map(|v| (v - med) / scale).collect())
        }
    }
}

/// Conditional entropy of the cyclic sequence `phi` with the configured estimator.
///
/// ```
/// use lacuna::characterize::entropy::{conditional_entropy, EntropyConfig};
/// let cfg = EntropyConfig::default();
/// assert_eq!(conditional_entropy(&[2.0; 50], &cfg), 0.0);
/// // A period-3 sequence is fully predicted by a history of 2.
/// let p: Vec<f64> = (0..300).map(|i| (i % 3) as f64).collect();
/// assert!(conditional_entropy(&p, &cfg).abs() < 1e-12);
/// ```
pub fn conditional_entropy(phi: &[f64], cfg: &EntropyConfig) -> f64 {
    let Some(z) = standardize(phi, cfg.standardize) else {
        return 0.0;
    };
    let v = match cfg.estimator {
        Estimator::Binned => binned_entropy(&z, cfg.m, cfg.r),
        Estimator::ApEn => apen(&z, cfg.m, cfg.r),
        Estimator::SampEn => sampen(&z, cfg.m, cfg.r),
    };
    if v.is_finite() { v } else { 0.0 }
}

/// The paper's plug-in estimator (eq. 12) on an already standardized cyclic
/// sequence `z`: symbols `b_i = floor(z_i / r)`, the `n` cyclic (m+1)-tuples
/// `(psi_i, x_i) = ((b_{i-m}, .., b_{i-1}), b_i)`, and
/// `S = - sum over distinct (psi, x) of N(psi, x)/n ln(N(psi, x)/N(psi))`.
/// Returns 0 when `r` is not a positive finite number.
pub fn binned_entropy(z: &[f64], m: usize, r: f64) -> f64 {
    let n = z.len();
    if n == 0 || !(r > 0.0 && r.is_finite()) {
        return 0.0;
    }
    let sym: Vec<i64> = z
        .iter()
        .map(|v| {
            let b = (v / r).floor();
            if b.is_finite() { b as i64 } else { 0 }
        })
        .collect();
    let tuple = |i: usize, k: usize| sym[(i + n * (m + 1) - m + k) % n];
    // Sort the tuples lexicographically (history first, then the value): equal
    // histories and equal tuples become runs; summation order is deterministic.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        (0..=m)
            .map(|k| tuple(a, k).cmp(&tuple(b, k)))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let same = |a: usize, b: usize, len: usize| (0..len).all(|k| tuple(a, k) == tuple(b, k));
    let nf = n as f64;
    let mut s = 0.0;
    let mut i = 0;
    while i < n {
        // One history run [i, j).
        let mut j = i;
        while j < n && same(order[i], order[j], m) {
            j += 1;
        }
        let n_psi = (j - i) as f64;
        let mut a = i;
        while a < j {
            let mut b = a;
            while b < j && same(order[a], order[b], m + 1) {
                b += 1;
            }
            let n_joint = (b - a) as f64;
            s -= n_joint / nf * (n_joint / n_psi).ln();
            a = b;
        }
        i = j;
    }
    s.max(0.0)
}

/// Match counts of cyclic templates: per template, how many templates (itself
/// included) match it over `m` and over `m + 1` points within tolerance `r`
/// (Chebyshev distance).
struct MatchCounts {
    short: Vec<u64>,
    long: Vec<u64>,
}

fn match_counts(z: &[f64], m: usize, r: f64) -> MatchCounts {
    let n = z.len();
    let at = |i: usize, k: usize| z[(i + n * (m + 1) - m + k) % n];
    let mut short = vec![1u64; n];
    let mut long = vec![1u64; n];
    for i in 0..n {
        for j in (i + 1)..n {
            if (0..m).all(|k| (at(i, k) - at(j, k)).abs() <= r) {
                short[i] += 1;
                short[j] += 1;
                if (at(i, m) - at(j, m)).abs() <= r {
                    long[i] += 1;
                    long[j] += 1;
                }
            }
        }
    }
    MatchCounts { short, long }
}

/// Approximate entropy (Pincus), cyclic: `ApEn = -(1/n) sum_i ln(C_i^{m+1} / C_i^m)`
/// where `C_i^k` counts the templates within `r` of template `i` over `k` points
/// (self-matches included, so every logarithm is defined). `O(n^2)`.
pub fn apen(z: &[f64], m: usize, r: f64) -> f64 {
    let n = z.len();
    if n == 0 || !(r >= 0.0 && r.is_finite()) {
        return 0.0;
    }
    let c = match_counts(z, m, r);
    let s: f64 = c
        .short
        .iter()
        .zip(&c.long)
        .map(|(&a, &b)| (b as f64 / a as f64).ln())
        .sum();
    (-s / n as f64).max(0.0)
}

/// Sample entropy (Richman and Moorman), cyclic: `SampEn = -ln(A / B)` with `B`
/// the pairs of distinct templates matching over `m` points and `A` those also
/// matching over `m + 1`. When no pair matches over `m` (`B = 0`) the value is 0;
/// when `B > 0` but `A = 0` it is `ln B` (the value one match would give): both
/// finite stand-ins for the undefined case. `O(n^2)`.
pub fn sampen(z: &[f64], m: usize, r: f64) -> f64 {
    let n = z.len();
    if n == 0 || !(r >= 0.0 && r.is_finite()) {
        return 0.0;
    }
    let c = match_counts(z, m, r);
    // Each pair was counted twice, once per member; self-matches are removed.
    let b: u64 = c.short.iter().map(|v| v - 1).sum::<u64>() / 2;
    let a: u64 = c.long.iter().map(|v| v - 1).sum::<u64>() / 2;
    if b == 0 {
        0.0
    } else if a == 0 {
        (b as f64).ln()
    } else {
        (b as f64 / a as f64).ln()
    }
}
