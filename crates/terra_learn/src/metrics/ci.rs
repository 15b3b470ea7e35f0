//! Confidence intervals of a mean (Student t) and of a standard deviation
//! (chi-square), as in every thesis table ("numbers in brackets").

use statrs::distribution::{ChiSquared, ContinuousCDF, StudentsT};

use super::MetricsError;

/// A two-sided confidence interval around an estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfidenceInterval {
    /// The point estimate (sample mean or sample standard deviation).
    pub estimate: f64,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Confidence level, e.g. 0.95.
    pub level: f64,
}

fn check(samples: &[f64], level: f64) -> Result<(f64, f64, f64), MetricsError> {
    if !(level > 0.0 && level < 1.0) {
        return Err(MetricsError::BadLevel(level));
    }
    if samples.len() < 2 {
        return Err(MetricsError::TooFewSamples {
            needed: 2,
            got: samples.len(),
        });
    }
    for (index, &value) in samples.iter().enumerate() {
        if !value.is_finite() {
            return Err(MetricsError::BadValue {
                index,
                value,
                reason: "samples must be finite",
            });
        }
    }
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    Ok((n, mean, var.sqrt()))
}

/// `mean ± t_{(1+level)/2, n-1} s / sqrt(n)`.
///
/// # Errors
/// Fewer than 2 samples, non-finite samples, or a level outside (0, 1).
pub fn mean_confidence_interval(
    samples: &[f64],
    level: f64,
) -> Result<ConfidenceInterval, MetricsError> {
    let (n, mean, sd) = check(samples, level)?;
    // Invariant: n >= 2, so the degrees of freedom are >= 1 (valid).
    let t = StudentsT::new(0.0, 1.0, n - 1.0).map_err(|_| MetricsError::TooFewSamples {
        needed: 2,
        got: samples.len(),
    })?;
    let q = t.inverse_cdf(0.5 + level / 2.0);
    let half = q * sd / n.sqrt();
    Ok(ConfidenceInterval {
        estimate: mean,
        lower: mean - half,
        upper: mean + half,
        level,
    })
}

/// `[s sqrt((n-1)/chi2_{(1+level)/2}), s sqrt((n-1)/chi2_{(1-level)/2})]`
/// with `n - 1` degrees of freedom (normal samples).
///
/// # Errors
/// Fewer than 2 samples, non-finite samples, or a level outside (0, 1).
pub fn std_dev_confidence_interval(
    samples: &[f64],
    level: f64,
) -> Result<ConfidenceInterval, MetricsError> {
    let (n, _, sd) = check(samples, level)?;
    let chi = ChiSquared::new(n - 1.0).map_err(|_| MetricsError::TooFewSamples {
        needed: 2,
        got: samples.len(),
    })?;
    let hi_q = chi.inverse_cdf(0.5 + level / 2.0);
    let lo_q = chi.inverse_cdf(0.5 - level / 2.0);
    Ok(ConfidenceInterval {
        estimate: sd,
        lower: sd * ((n - 1.0) / hi_q).sqrt(),
        upper: sd * ((n - 1.0) / lo_q).sqrt(),
        level,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // in tests a panic is the failure report
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input() {
        assert!(mean_confidence_interval(&[1.0], 0.95).is_err());
        assert!(mean_confidence_interval(&[1.0, f64::NAN], 0.95).is_err());
        assert!(std_dev_confidence_interval(&[1.0, 2.0], 1.0).is_err());
    }

    #[test]
    fn interval_contains_estimate_and_narrows_with_n() -> Result<(), MetricsError> {
        let small: Vec<f64> = (0..5).map(|i| f64::from(i).sin()).collect();
        let big: Vec<f64> = (0..500).map(|i| f64::from(i).sin()).collect();
        let a = mean_confidence_interval(&small, 0.95)?;
        let b = mean_confidence_interval(&big, 0.95)?;
        assert!(a.lower < a.estimate && a.estimate < a.upper);
        assert!(b.upper - b.lower < a.upper - a.lower);
        let s = std_dev_confidence_interval(&small, 0.95)?;
        assert!(s.lower < s.estimate && s.estimate < s.upper);
        Ok(())
    }
}
