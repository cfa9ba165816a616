//! Seed 003 §2.2, eqs. 1–7 and Algorithm 1: the smoothed ℓ0 norm (Mohimani et al.'s SL0).
//! The sparsest W with A·W = x is approached by maximising F_σ(W) = Σᵢ exp(−Wᵢ²/σ²) (the
//! paper's eq. 3 without the ½, as its Algorithm 1 writes it) for a σ that shrinks by
//! `sigma_decrease` until it reaches Σ_min, each σ taking L gradient steps of size μ0
//! projected back onto the constraint with A's pseudo-inverse (nalgebra's SVD).
//!
//! Algorithm 1 prints its loop as `while σ < Σ_min`; the loop as SL0 runs it (and as its
//! line 13 shrinking σ implies) is `while σ > Σ_min`.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Algorithm 1's constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sl0Params {
    /// Σ_min: the smallest σ, in W's unit (0.01).
    pub sigma_min: f64,
    /// μ0: the gradient step (2).
    pub mu0: f64,
    /// L: steps per σ (3).
    pub steps: usize,
    /// σ's factor per round (0.5).
    pub sigma_decrease: f64,
}

impl Default for Sl0Params {
    fn default() -> Self {
        Self {
            sigma_min: 0.01,
            mu0: 2.0,
            steps: 3,
            sigma_decrease: 0.5,
        }
    }
}

/// Algorithm 1: the sparse W with `a`·W = `x`, given `a`'s pseudo-inverse `a_pinv`.
pub fn sl0(
    a: &DMatrix<f64>,
    x: &DVector<f64>,
    a_pinv: &DMatrix<f64>,
    p: &Sl0Params,
) -> DVector<f64> {
    // 1: the minimum-norm solution.
    let mut w = a_pinv * x;
    // 2: σ starts at twice the largest component.
    let mut sigma = 2.0 * w.amax();
    let decrease = p.sigma_decrease.clamp(0.01, 0.99);
    while sigma > p.sigma_min {
        for _ in 0..p.steps {
            // 9–10: a step up the smoothed count of zeros.
            let delta = w.map(|wi| wi * (-(wi * wi) / (sigma * sigma)).exp());
            w -= p.mu0 * delta;
            // 11: back onto A·W = x.
            let residual = a * &w - x;
            w -= a_pinv * residual;
        }
        sigma *= decrease;
    }
    w
}

/// The pseudo-inverse of `a` (SVD; singular values under 1e-12 dropped); `None` if the SVD
/// fails.
pub fn pseudo_inverse(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    a.clone().pseudo_inverse(1e-12).ok()
}

/// The robust mode of `values` by Algorithm 1 on A = [1 | I] (x = μ·1 + e with e sparse):
/// the value most of them share up to Σ_min, and each one's sparse residual eᵢ. `None` for
/// no values.
pub fn sparse_mode(values: &[f64], p: &Sl0Params) -> Option<(f64, Vec<f64>)> {
    let m = values.len();
    if m == 0 {
        return None;
    }
    let a = DMatrix::from_fn(
        m,
        m + 1,
        |r, c| if c == 0 || c == r + 1 { 1.0 } else { 0.0 },
    );
    let pinv = pseudo_inverse(&a)?;
    let x = DVector::from_column_slice(values);
    let w = sl0(&a, &x, &pinv, p);
    let mu = w[0];
    Some((mu, values.iter().map(|v| v - mu).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn algorithm_1_recovers_a_sparse_vector_from_an_underdetermined_system() {
        // Three equations, six unknowns, one non-zero: the minimum-norm solution spreads
        // it over every component; SL0 puts it back.
        let a = DMatrix::from_row_slice(
            3,
            6,
            &[
                1.0, 0.4, -0.3, 0.8, 0.1, 0.5, //
                0.2, 1.0, 0.6, -0.4, 0.9, 0.3, //
                -0.5, 0.3, 1.0, 0.2, -0.6, 0.7,
            ],
        );
        let truth = DVector::from_column_slice(&[0.0, 0.0, 0.0, 1.5, 0.0, 0.0]);
        let x = &a * &truth;
        let pinv = pseudo_inverse(&a).unwrap();
        let min_norm = &pinv * &x;
        assert!(min_norm.iter().filter(|w| w.abs() > 0.05).count() > 1);
        let w = sl0(
            &a,
            &x,
            &pinv,
            &Sl0Params {
                sigma_min: 1e-4,
                ..Sl0Params::default()
            },
        );
        assert!((&w - &truth).amax() < 1e-3, "{w}");
        // The constraint holds throughout.
        assert!((&a * &w - &x).amax() < 1e-9);
    }

    #[test]
    fn the_sparse_mode_ignores_the_outliers_a_mean_would_follow() {
        // Twelve points of one edge at 1.50 m (±3 mm) and three strays.
        let mut values: Vec<f64> = (0..12)
            .map(|i| 1.5 + 0.003 * ((i % 3) as f64 - 1.0))
            .collect();
        values.extend([1.9, 2.3, 1.1]);
        let (mu, e) = sparse_mode(&values, &Sl0Params::default()).unwrap();
        assert!((mu - 1.5).abs() < 0.003, "{mu}");
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        assert!((mean - 1.5).abs() > 0.03);
        assert_eq!(e.iter().filter(|e| e.abs() > 0.02).count(), 3);
        assert!(sparse_mode(&[], &Sl0Params::default()).is_none());
    }
}
