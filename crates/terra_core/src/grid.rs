//! The terrain patch grid (thesis 1.4.2, 5.1.2.4).
//!
//! Terrain is divided into square patches of [`PATCH_SIZE_M`] fixed in the
//! inertial frame; patch `(forward, right)` covers
//! `[forward * 0.2, (forward + 1) * 0.2) x [right * 0.2, (right + 1) * 0.2)` metres.

use serde::{Deserialize, Serialize};

/// Side of one terrain patch / map cell, metres (thesis: 20 cm, about one wheel diameter).
pub const PATCH_SIZE_M: f64 = 0.2;

/// Integer index of a 20 cm patch in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct PatchIndex {
    /// Index along the world x (forward) axis.
    pub forward: i32,
    /// Index along the world y (right) axis.
    pub right: i32,
}

impl PatchIndex {
    /// The patch containing world position `(x_m, y_m)` (forward, right), metres.
    ///
    /// Positions beyond ±400 km saturate at the i32 range rather than wrap.
    ///
    /// ```
    /// # use terra_core::grid::PatchIndex;
    /// assert_eq!(PatchIndex::from_position_m(-0.01, 0.39), PatchIndex { forward: -1, right: 1 });
    /// ```
    pub fn from_position_m(x_m: f64, y_m: f64) -> Self {
        PatchIndex {
            forward: cell_of(x_m),
            right: cell_of(y_m),
        }
    }

    /// Centre of the patch in the world frame, metres `(forward, right)`.
    pub fn center_m(&self) -> (f64, f64) {
        (
            (f64::from(self.forward) + 0.5) * PATCH_SIZE_M,
            (f64::from(self.right) + 0.5) * PATCH_SIZE_M,
        )
    }
}

fn cell_of(v_m: f64) -> i32 {
    // `as` saturates and maps NaN to 0; callers validate positions before this point.
    (v_m / PATCH_SIZE_M).floor() as i32
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn index_position_round_trip(f in -10_000i32..10_000, r in -10_000i32..10_000) {
            let p = PatchIndex { forward: f, right: r };
            let (x, y) = p.center_m();
            prop_assert_eq!(PatchIndex::from_position_m(x, y), p);
        }

        #[test]
        fn position_lies_in_its_patch(x in -1000.0f64..1000.0, y in -1000.0f64..1000.0) {
            let p = PatchIndex::from_position_m(x, y);
            let (cx, cy) = p.center_m();
            prop_assert!((x - cx).abs() <= PATCH_SIZE_M / 2.0 + 1e-9);
            prop_assert!((y - cy).abs() <= PATCH_SIZE_M / 2.0 + 1e-9);
        }
    }
}
