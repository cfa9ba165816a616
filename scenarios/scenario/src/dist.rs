//! Distributions in scenario files: a fixed number, `{ uniform = [lo, hi] }`,
//! `{ normal = [mean, std] }` or `{ choice = [a, b, ...] }`.

use crate::error::InputError;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// A scalar distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Dist {
    /// Always this value.
    Fixed(f64),
    /// Uniform on a closed interval.
    Uniform {
        /// `[lo, hi]`.
        uniform: [f64; 2],
    },
    /// Gaussian.
    Normal {
        /// `[mean, standard deviation]`.
        normal: [f64; 2],
    },
    /// One of the listed values, equally likely.
    Choice {
        /// The values.
        choice: Vec<f64>,
    },
}

impl Default for Dist {
    fn default() -> Self {
        Dist::Fixed(0.0)
    }
}

impl Dist {
    /// Checks the parameters; `path` names the field in errors.
    pub fn validate(&self, origin: &str, path: &str) -> Result<(), InputError> {
        let finite = |values: &[f64]| values.iter().all(|v| v.is_finite());
        let err = |message: String| Err(InputError::field(origin, path, message));
        match self {
            Dist::Fixed(v) if !v.is_finite() => err(format!("must be finite, got {v}")),
            Dist::Uniform { uniform: [lo, hi] } if !finite(&[*lo, *hi]) => {
                err("uniform bounds must be finite".into())
            }
            Dist::Uniform { uniform: [lo, hi] } if lo > hi => err(format!(
                "empty distribution: uniform lower bound {lo} is above upper bound {hi}"
            )),
            Dist::Normal { normal: [m, s] } if !finite(&[*m, *s]) || *s < 0.0 => err(format!(
                "normal needs a finite mean and a finite standard deviation ≥ 0, got [{m}, {s}]"
            )),
            Dist::Choice { choice } if choice.is_empty() => {
                err("empty distribution: choice has no values".into())
            }
            Dist::Choice { choice } if !finite(choice) => {
                err("choice values must be finite".into())
            }
            _ => Ok(()),
        }
    }

    /// Draws one value.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match self {
            Dist::Fixed(v) => *v,
            Dist::Uniform { uniform: [lo, hi] } => {
                if lo == hi {
                    *lo
                } else {
                    rng.random_range(*lo..=*hi)
                }
            }
            Dist::Normal { normal: [m, s] } => Normal::new(*m, *s).map_or(*m, |n| n.sample(rng)),
            Dist::Choice { choice } => choice[rng.random_range(0..choice.len())],
        }
    }

    /// Values that bracket the distribution's support, for static checks
    /// (bounds and middle; mean ± 2σ for a normal; every choice).
    pub fn support_points(&self) -> Vec<f64> {
        match self {
            Dist::Fixed(v) => vec![*v],
            Dist::Uniform { uniform: [lo, hi] } => vec![*lo, 0.5 * (lo + hi), *hi],
            Dist::Normal { normal: [m, s] } => vec![m - 2.0 * s, *m, m + 2.0 * s],
            Dist::Choice { choice } => choice.clone(),
        }
    }

    /// Largest absolute value over the support points.
    pub fn max_abs(&self) -> f64 {
        self.support_points()
            .into_iter()
            .map(f64::abs)
            .fold(0.0, f64::max)
    }
}

/// One value or a uniform choice among several (for names and enums).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum OneOf<T> {
    /// Always this value.
    One(T),
    /// One of these, equally likely.
    Choice {
        /// The values.
        choice: Vec<T>,
    },
}

impl<T: Clone> OneOf<T> {
    /// The possible values.
    pub fn values(&self) -> Vec<T> {
        match self {
            OneOf::One(v) => vec![v.clone()],
            OneOf::Choice { choice } => choice.clone(),
        }
    }

    /// Draws one value; `None` for an empty choice.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<T> {
        match self {
            OneOf::One(v) => Some(v.clone()),
            OneOf::Choice { choice } if choice.is_empty() => None,
            OneOf::Choice { choice } => Some(choice[rng.random_range(0..choice.len())].clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn uniform_samples_stay_in_bounds() {
        let d = Dist::Uniform {
            uniform: [-1.0, 2.0],
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        assert!(
            (0..1000)
                .map(|_| d.sample(&mut rng))
                .all(|v| (-1.0..=2.0).contains(&v))
        );
    }

    #[test]
    fn empty_distributions_are_rejected() {
        assert!(
            Dist::Uniform {
                uniform: [2.0, 1.0]
            }
            .validate("f", "x")
            .is_err()
        );
        assert!(Dist::Choice { choice: vec![] }.validate("f", "x").is_err());
        assert!(Dist::Fixed(f64::NAN).validate("f", "x").is_err());
        assert!(
            Dist::Normal { normal: [0.0, 0.1] }
                .validate("f", "x")
                .is_ok()
        );
    }
}
