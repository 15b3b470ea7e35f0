//! The steady-state wheel state every wheel-terrain model returns, and the
//! trait the simulator calls.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::geometry::WheelGeometry;

/// How the wheel touches the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// Deformable soil: stresses over a contact arc `[theta2, theta1]`.
    Deformable,
    /// Rigid ground (rock): point contact, no sinkage, Coulomb friction.
    Rigid,
}

/// Steady-state wheel-terrain interaction at a given load and slip.
///
/// Sign conventions follow Fig. 4-1: the wheel travels forward, positive
/// torque drives it, positive drawbar pull pulls the rover forward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct WheelState {
    /// Motor torque on the wheel, T \[N m\] (eq. 4-4).
    pub torque_nm: f64,
    /// Drawbar pull, DP \[N\] (eq. 4-3).
    pub drawbar_pull_n: f64,
    /// Sinkage of the rim's lowest point below the undisturbed surface,
    /// z = r (1 - cos theta1) \[m\]; 0 on rigid ground.
    pub sinkage_m: f64,
    /// Vertical load carried, W \[N\] (eq. 4-2; equals the requested load to
    /// solver precision).
    pub load_n: f64,
    /// Slip ratio i (eq. 4-1).
    pub slip: f64,
    /// Front contact angle theta1 \[rad\] (0 on rigid ground).
    pub theta1_rad: f64,
    /// Rear contact angle theta2 \[rad\] (<= 0; 0 on rigid ground).
    pub theta2_rad: f64,
    /// Angle of maximum normal stress theta_m \[rad\] (eq. 4-7).
    pub theta_m_rad: f64,
    /// Deformable or rigid contact.
    pub contact: ContactKind,
}

impl WheelState {
    /// The traversability metric DP/W (4.2.1).
    pub fn dp_per_w(&self) -> f64 {
        self.drawbar_pull_n / self.load_n
    }
}

/// A wheel-terrain model that predicts the steady state for a load and a
/// slip. Implemented by [`crate::BekkerModel`] (the estimator's model) and
/// [`crate::TruthWheelModel`] (the simulator's richer physics).
pub trait WheelTerrainModel {
    /// Steady state of `wheel` carrying `load_n` \[N\] at slip ratio `slip`
    /// (eq. 4-1, in [-1, 1]).
    ///
    /// # Errors
    /// Invalid inputs, or no equilibrium (load beyond what the soil
    /// supports at sinkage up to the axle).
    fn wheel_state(&self, wheel: &WheelGeometry, load_n: f64, slip: f64) -> Result<WheelState>;
}

/// Steady state of `wheel` on `model` at load `load_n` \[N\] and slip `slip`:
/// the call the simulator makes. Same as
/// [`WheelTerrainModel::wheel_state`].
///
/// # Errors
/// See [`WheelTerrainModel::wheel_state`].
///
/// # Example
/// ```
/// use terra_mech::{wheel_state, TruthWheelModel, TORTOISE_WHEEL};
/// let rock = TruthWheelModel::beach_rock();
/// let s = wheel_state(&rock, &TORTOISE_WHEEL, 35.0, 0.5)?;
/// assert_eq!(s.sinkage_m, 0.0);
/// assert!(s.dp_per_w() > 0.5);
/// # Ok::<(), terra_mech::MechError>(())
/// ```
pub fn wheel_state<M: WheelTerrainModel + ?Sized>(
    model: &M,
    wheel: &WheelGeometry,
    load_n: f64,
    slip: f64,
) -> Result<WheelState> {
    model.wheel_state(wheel, load_n, slip)
}
