//! Class/property fusion (thesis 5.2.2.5): one conservative net-traction
//! number per terrain cell from the remote classifier's class probabilities.
//!
//! "Here that conservative estimate of DP/W is defined as the highest value
//! for which there is at least an 80% probability that the true value would
//! be higher. This can be calculated from the ranges of lower DP/W bounds
//! associated with the classes (Table 5-3) and the class probabilities from
//! the remote terrain classifier."
//!
//! With classes ordered from most to least traction (A..E, lower ends 0.5,
//! 0.25, 0.1, 0, −∞), the probability that the true DP/W lower bound is at
//! least the lower end of class k is `P(A) + … + P(k)`. The conservative
//! value is the lower end of the first class where that cumulative sum
//! reaches the confidence (0.8). *Unknown* terrain carries no guarantee:
//! `P(Unknown)` is mass at −∞, so it never counts towards the sum. When the
//! sum reaches the confidence only at class E (lower end −∞), or never
//! (too much unknown mass), there is no finite guarantee:
//! [`ConservativeDpw::NoGuarantee`].

use terra_core::TractionClass;

use crate::{MapError, Result};

/// The thesis's confidence for the conservative estimate (5.2.2.5): "at
/// least an 80% probability that the true value would be higher".
pub const THESIS_CONFIDENCE: f64 = 0.8;

pub use terra_core::prediction::PROBABILITY_SUM_TOLERANCE;

/// Slack for comparing a cumulative sum with the confidence, so that e.g.
/// `0.5 + 0.25 + 0.05 = 0.8` in floating point (0.7999999999999999) counts
/// as reaching 0.8.
const CUMULATIVE_SLACK: f64 = 1e-9;

/// Probabilities `[P(A), P(B), P(C), P(D), P(E), P(Unknown)]` of one cell
/// (eqs. 5-1 and 5-2).
pub type ClassProbabilities6 = [f64; 6];

/// Result of [`conservative_dpw`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConservativeDpw {
    /// With probability at least `confidence` the true DP/W lower bound is
    /// at least `dpw` (dimensionless DP/W), the lower end of `class`'s
    /// Table 5-3 range.
    Value {
        /// Conservative DP/W (drawbar pull over vertical load).
        dpw: f64,
        /// The class whose lower end it is (A..D).
        class: TractionClass,
    },
    /// No finite DP/W is guaranteed with the requested confidence.
    NoGuarantee {
        /// `Some(TractionClass::E)` when the known classes reach the
        /// confidence only with class E (lower end −∞); `None` when even
        /// `P(A..E)` stays below the confidence, i.e. the terrain is
        /// (too probably) *Unknown* — drawn as "U".
        class: Option<TractionClass>,
    },
}

impl ConservativeDpw {
    /// The conservative DP/W, if finite.
    pub fn dpw(&self) -> Option<f64> {
        match *self {
            ConservativeDpw::Value { dpw, .. } => Some(dpw),
            ConservativeDpw::NoGuarantee { .. } => None,
        }
    }

    /// The traction class of the estimate; `None` for *Unknown*.
    pub fn class(&self) -> Option<TractionClass> {
        match *self {
            ConservativeDpw::Value { class, .. } => Some(class),
            ConservativeDpw::NoGuarantee { class } => class,
        }
    }

    /// The letter drawn in the plan view (Figs. 5-12b..5-14b): `'A'`..`'E'`
    /// or `'U'` for *Unknown*.
    pub fn letter(&self) -> char {
        match self.class() {
            Some(c) => traction_letter(c),
            None => 'U',
        }
    }
}

/// The letter of a traction class (`'A'`..`'E'`).
pub fn traction_letter(class: TractionClass) -> char {
    match class {
        TractionClass::A => 'A',
        TractionClass::B => 'B',
        TractionClass::C => 'C',
        TractionClass::D => 'D',
        TractionClass::E => 'E',
    }
}

/// Check that `p` is a probability vector: finite, non-negative, summing
/// to 1 within [`PROBABILITY_SUM_TOLERANCE`].
///
/// # Errors
/// [`MapError::InvalidProbabilities`] naming the problem.
pub fn validate_probabilities(p: &[f64]) -> Result<()> {
    terra_core::prediction::check_probabilities(p)
        .map_err(|e| MapError::InvalidProbabilities(e.to_string()))
}

/// The conservative DP/W of 5.2.2.5: the highest Table 5-3 lower end with
/// at least `confidence` probability that the true DP/W lower bound is
/// higher, from `p = [P(A), P(B), P(C), P(D), P(E), P(Unknown)]`.
///
/// *Unknown* mass never buys an optimistic value (it counts as −∞).
///
/// # Errors
/// [`MapError::InvalidProbabilities`] if `p` has NaN, negative entries or
/// does not sum to 1; [`MapError::InvalidConfidence`] unless
/// `0 < confidence <= 1`.
///
/// # Example
/// The worked example of 5.2.2.5:
/// ```
/// use terra_core::TractionClass;
/// use terra_map::fusion::{conservative_dpw, ConservativeDpw, THESIS_CONFIDENCE};
/// let p = [0.50, 0.25, 0.06, 0.10, 0.04, 0.05];
/// let c = conservative_dpw(&p, THESIS_CONFIDENCE)?;
/// assert_eq!(c, ConservativeDpw::Value { dpw: 0.1, class: TractionClass::C });
/// assert_eq!(c.letter(), 'C');
/// # Ok::<(), terra_map::MapError>(())
/// ```
pub fn conservative_dpw(p: &ClassProbabilities6, confidence: f64) -> Result<ConservativeDpw> {
    validate_confidence(confidence)?;
    validate_probabilities(p)?;
    let mut cumulative = 0.0;
    for class in TractionClass::ALL {
        cumulative += p[class.index()];
        if cumulative + CUMULATIVE_SLACK >= confidence {
            let (lower_end, _) = class.dpw_lower_bound_range();
            return Ok(if lower_end.is_finite() {
                ConservativeDpw::Value {
                    dpw: lower_end,
                    class,
                }
            } else {
                ConservativeDpw::NoGuarantee { class: Some(class) }
            });
        }
    }
    Ok(ConservativeDpw::NoGuarantee { class: None })
}

/// Check a fusion confidence: `0 < confidence <= 1`.
///
/// # Errors
/// [`MapError::InvalidConfidence`].
pub fn validate_confidence(confidence: f64) -> Result<()> {
    if confidence.is_finite() && confidence > 0.0 && confidence <= 1.0 {
        Ok(())
    } else {
        Err(MapError::InvalidConfidence(confidence))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_example_of_5_2_2_5() -> Result<()> {
        // P(A)=50 %, P(B)=25 %, P(C)=6 %, P(D)=10 %, P(E)=4 %, P(U)=5 % -> 0.1 (class C).
        let p = [0.50, 0.25, 0.06, 0.10, 0.04, 0.05];
        let c = conservative_dpw(&p, THESIS_CONFIDENCE)?;
        assert_eq!(c.dpw(), Some(0.1));
        assert_eq!(c.class(), Some(TractionClass::C));
        assert_eq!(c.letter(), 'C');
        Ok(())
    }

    #[test]
    fn each_class_lower_end() -> Result<()> {
        let cases = [
            (
                [0.9, 0.0, 0.0, 0.0, 0.0, 0.1],
                Some(0.5),
                Some(TractionClass::A),
            ),
            (
                [0.5, 0.3, 0.0, 0.0, 0.2, 0.0],
                Some(0.25),
                Some(TractionClass::B),
            ),
            (
                [0.0, 0.0, 0.0, 0.8, 0.2, 0.0],
                Some(0.0),
                Some(TractionClass::D),
            ),
            ([0.0, 0.0, 0.0, 0.0, 1.0, 0.0], None, Some(TractionClass::E)),
            ([0.7, 0.0, 0.0, 0.0, 0.0, 0.3], None, None),
            ([0.0, 0.0, 0.0, 0.0, 0.0, 1.0], None, None),
        ];
        for (p, dpw, class) in cases {
            let c = conservative_dpw(&p, THESIS_CONFIDENCE)?;
            assert_eq!(c.dpw(), dpw, "{p:?}");
            assert_eq!(c.class(), class, "{p:?}");
        }
        Ok(())
    }

    #[test]
    fn boundary_sum_exactly_confidence_counts() -> Result<()> {
        // 0.5 + 0.25 + 0.05 is 0.7999999999999999 in f64.
        let p = [0.5, 0.25, 0.05, 0.0, 0.0, 0.2];
        assert_eq!(conservative_dpw(&p, 0.8)?.dpw(), Some(0.1));
        Ok(())
    }

    #[test]
    fn unknown_mass_never_raises_the_estimate() -> Result<()> {
        // Moving mass from E to Unknown can only lower (or keep) the value.
        let with_e = conservative_dpw(&[0.6, 0.0, 0.0, 0.0, 0.4, 0.0], 0.8)?;
        let with_u = conservative_dpw(&[0.6, 0.0, 0.0, 0.0, 0.0, 0.4], 0.8)?;
        assert_eq!(with_e.class(), Some(TractionClass::E));
        assert_eq!(with_u.class(), None);
        assert_eq!(with_u.letter(), 'U');
        Ok(())
    }

    #[test]
    fn bad_inputs_are_errors() {
        let bad = [
            [f64::NAN, 0.0, 0.0, 0.0, 0.0, 1.0],
            [-0.1, 0.1, 0.0, 0.0, 0.0, 1.0],
            [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
            [f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        for p in bad {
            assert!(
                matches!(
                    conservative_dpw(&p, 0.8),
                    Err(MapError::InvalidProbabilities(_))
                ),
                "{p:?}"
            );
        }
        let ok = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        for conf in [0.0, -0.5, 1.5, f64::NAN] {
            assert!(matches!(
                conservative_dpw(&ok, conf),
                Err(MapError::InvalidConfidence(_))
            ));
        }
    }
}
