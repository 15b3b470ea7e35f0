//! # terra_mech — terramechanics for terralearn (Brooks 2009, Ch. 4)
//!
//! Brief overview: how a rigid wheel and the terrain push on each other,
//! and what that tells us about the net traction DP/W a terrain offers.
//! The crate sits at layer 1 of the workspace (see ARCHITECTURE.md): it
//! depends on third-party crates only, does no I/O and prints nothing.
//!
//! Place in the data flow: `terra_sim` asks [`TruthWheelModel`] for the
//! torque, drawbar pull and sinkage of each wheel at its load and slip;
//! the learner (`terra_system`) turns measured torque and sinkage into
//! DP/W bounds with the estimators of Ch. 4.
//!
//! Main types:
//! * [`WheelGeometry`] with [`TORTOISE_WHEEL`] (App. A) and
//!   [`TESTBED_WHEEL`] (4.3.1).
//! * [`BekkerParams`] (Table 4-1, SI units) and the parameter box
//!   [`TABLE_4_2_BOX`] (Table 4-2).
//! * [`BekkerModel`] — the estimator's Bekker/Wong-Reece model: stresses of
//!   eqs. 4-5 to 4-9 integrated by graded Gauss-Legendre quadrature into W,
//!   DP and T (eqs. 4-2 to 4-4), equilibrium sinkage by bracketing + Brent.
//! * [`TruthWheelModel`] — the simulator's richer physics: slip-sinkage,
//!   grousers, and rigid Coulomb contact for rock.
//! * [`wheel_state`] / [`WheelTerrainModel`] — one call, returning a
//!   [`WheelState`] (torque_nm, drawbar_pull_n, sinkage_m, angles, DP/W).
//! * [`cras`] — contact-region bounds on DP/W from torque and absolute
//!   sinkage (eqs. 4-12 to 4-16, with a documented correction of the
//!   general-theta2 forms, checked against linear programming).
//! * [`bounds`] — BAS and BRS bounds (4.2.4.2-3, Tables 4-3, 4-4) by
//!   seeded multistart SLSQP (`basin`), returning [`BoundsOutcome`]: bounds,
//!   or explicitly "no terrain in the model matches these measurements".
//! * [`MechError`] — what went wrong and what to change.
//!
//! Accuracy and guarantees (measured by this crate's tests): forces agree
//! with an independent adaptive Gauss-Kronrod quadrature to 1.4e-10
//! relative and equilibrium torque, drawbar pull and sinkage to 2e-11
//! (`tests/forward_accuracy.rs`); the CRAS closed forms equal a simplex
//! solution of the discretized LPs to 1e-13 (`tests/cras_lp.rs`); BAS and
//! BRS bounds enclose every densely sampled in-box terrain that reproduces
//! the measurement (`tests/bounds_guarantee.rs`). The simulator's truth
//! lies partly outside the estimator's model, so on simulated data the
//! bounds can miss, as they did for the thesis in 4.4.1.
//!
//! Slip is eq. 4-1, `i = 1 - v_x / (omega r)`, accepted in [-1, 1]: i = 1
//! is Stop-and-Spin; i < 0 (braking, a towed wheel) uses an antisymmetric
//! extension of eq. 4-8 documented in [`bekker::forces_at_angles`].
//!
//! ## Example
//! ```
//! use terra_mech::{
//!     bas_bounds, cras_bounds, wheel_state, AbsoluteSinkageMeasurement, BekkerModel,
//!     BekkerParams, BoundsConfig, BoundsOutcome, MechError, TruthWheelModel,
//!     TABLE_4_2_BOX, TORTOISE_WHEEL,
//! };
//! // The estimator's model on a mid-box soil, TORTOISE's right-front wheel
//! // carrying 35 N at 50 % slip.
//! let soil = BekkerParams::table_4_2_centre();
//! assert!(TABLE_4_2_BOX.contains(&soil));
//! let s = wheel_state(&BekkerModel::new(soil), &TORTOISE_WHEEL, 35.0, 0.5)?;
//! assert!(s.torque_nm > 0.0 && s.sinkage_m > 0.0);
//! assert!((s.load_n - 35.0).abs() < 1e-9);
//! println!("T = {:.3} N m, DP/W = {:.3}, z = {:.4} m", s.torque_nm, s.dp_per_w(), s.sinkage_m);
//!
//! // The simulator's truth on the same soil digs deeper (slip-sinkage) and
//! // pulls harder (grousers).
//! let t = wheel_state(&TruthWheelModel::soil(soil), &TORTOISE_WHEEL, 35.0, 0.5)?;
//! assert!(t.sinkage_m > s.sinkage_m);
//!
//! // A load the soil cannot carry is an error, not a number.
//! let mut mush = soil;
//! mush.k_pa_per_m_n = 1.0e3;
//! mush.cohesion_pa = 0.0;
//! let err = wheel_state(&BekkerModel::new(mush), &TORTOISE_WHEEL, 500.0, 0.5);
//! assert!(matches!(err, Err(MechError::LoadExceedsBearingCapacity { .. })));
//!
//! // From measured torque and absolute sinkage back to DP/W bounds.
//! let m = AbsoluteSinkageMeasurement {
//!     torque_nm: s.torque_nm, load_n: 35.0, sinkage_m: s.sinkage_m, slip: 0.5,
//! };
//! let loose = cras_bounds(&m, &TORTOISE_WHEEL)?;
//! let outcome = bas_bounds(&m, &TORTOISE_WHEEL, &BoundsConfig::default())?;
//! assert!(outcome.is_feasible()); // the soil is inside the Table 4-2 box
//! if let BoundsOutcome::Bounded(b) = outcome {
//!     assert!(loose.lower <= b.lower.dp_per_w && b.lower.dp_per_w <= s.dp_per_w() + 1e-6);
//!     assert!(s.dp_per_w() - 1e-6 <= b.upper.dp_per_w && b.upper.dp_per_w <= loose.upper);
//! }
//! # Ok::<(), MechError>(())
//! ```
#![deny(missing_docs)]

pub mod bekker;
pub mod bounds;
pub mod cras;
mod error;
mod geometry;
mod params;
mod quadrature;
mod state;
mod tangent;
mod truth;

pub use bekker::{BekkerModel, ContactForces, RearAngleRule};
pub use bounds::{
    BoundOptimum, BoundsConfig, BoundsOutcome, BoundsSummary, DpwBounds, NoMatch,
    RelativeSinkageMeasurement, SlipMeasurement, bas_bounds, brs_bounds,
};
pub use cras::{AbsoluteSinkageMeasurement, DpwInterval, cras_bounds};
pub use error::{MechError, Result};
pub use geometry::{TESTBED_WHEEL, TORTOISE_WHEEL, WheelGeometry};
pub use params::{BekkerBox, BekkerParams, TABLE_4_2_BOX};
pub use state::{ContactKind, WheelState, WheelTerrainModel, wheel_state};
pub use truth::{RockContact, SoilContact, StickSlip, TruthWheelModel};
