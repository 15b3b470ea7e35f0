//! The Bekker / Wong-Reece wheel-terrain model (4.2.3.2): stresses of
//! eqs. 4-5 to 4-9, net forces of eqs. 4-2 to 4-4, and the equilibrium
//! sinkage for a given load and slip.
//!
//! This is the *estimator's* model: the bounds of [`crate::bounds`] search
//! over it. The simulator's truth ([`crate::TruthWheelModel`]) builds on the
//! same stress integrals but adds physics this model lacks.

use serde::{Deserialize, Serialize};

use crate::error::{MechError, Result, check_finite, check_param};
use crate::geometry::WheelGeometry;
use crate::params::BekkerParams;
use crate::quadrature::for_each_node;
use crate::state::{ContactKind, WheelState, WheelTerrainModel};

/// How the rear contact angle theta2 follows the front angle theta1 in the
/// forward model.
///
/// The thesis fixes theta2 only once, for the contact-region bounds
/// (4.2.4.1): "theta2 is assumed to be equal to -theta1, implying that soil
/// does not build up behind the wheel to a height higher than the
/// undisturbed soil surface". The Bekker bounds (Tables 4-3, 4-4) let
/// theta2 range over `[-theta1, 0]`, so every rule here with a ratio in
/// [0, 1] stays inside the estimator's model set.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RearAngleRule {
    /// theta2 = -theta1 (the thesis's rule, 4.2.4.1). The default.
    #[default]
    Mirror,
    /// theta2 = 0: no rear contact (full loss of contact behind the
    /// lowest point, the common rigid-wheel-on-sand assumption).
    Zero,
    /// theta2 = -ratio * theta1 with `ratio` in [0, 1] (rebound).
    Ratio(f64),
}

impl RearAngleRule {
    /// theta2 / theta1 as a non-positive factor: theta2 = factor * theta1.
    ///
    /// # Errors
    /// [`MechError::InvalidParameter`] for a ratio outside [0, 1].
    pub fn theta2_factor(&self) -> Result<f64> {
        match *self {
            RearAngleRule::Mirror => Ok(-1.0),
            RearAngleRule::Zero => Ok(0.0),
            RearAngleRule::Ratio(r) => {
                check_finite("rear angle ratio", r)?;
                if (0.0..=1.0).contains(&r) {
                    Ok(-r)
                } else {
                    Err(MechError::InvalidParameter {
                        name: "RearAngleRule::Ratio",
                        value: r,
                        expected: "a ratio in [0, 1] (theta2 = -ratio * theta1, Table 4-4)",
                    })
                }
            }
        }
    }
}

/// Net forces on the wheel for given contact angles (eqs. 4-2 to 4-4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactForces {
    /// Vertical load carried by the soil, W \[N\] (eq. 4-2).
    pub load_n: f64,
    /// Drawbar pull DP \[N\] (eq. 4-3).
    pub drawbar_pull_n: f64,
    /// Wheel torque T \[N m\] (eq. 4-4).
    pub torque_nm: f64,
    /// Angle of maximum normal stress theta_m \[rad\] (eq. 4-7).
    pub theta_m_rad: f64,
}

/// Stress model with everything but the angles fixed. Internal: shared by
/// the Bekker model, the truth model and the bound estimators.
///
/// Normal stresses act on the rim (radius `r_normal_m`), shear stresses on
/// the shearing surface (radius `r_shear_m`; equal to the rim for the
/// thesis's model, the grouser-tip circle for the truth model).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StressModel {
    pub k: f64,
    pub n: f64,
    pub cohesion_pa: f64,
    pub tan_phi: f64,
    pub shear_modulus_m: f64,
    /// theta_m / theta1 (eq. 4-7), clamped to [0, 1].
    pub theta_m_ratio: f64,
    pub slip: f64,
    pub r_normal_m: f64,
    pub r_shear_m: f64,
    pub width_m: f64,
}

/// Integrals of the unit stress shapes over the contact. With
/// `sigma = k S`, `tau = (c + k S tan phi) E` every net force is linear in
/// `k` and `c` (see [`ContactIntegrals::forces`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ContactIntegrals {
    pub s_cos: f64,
    pub s_sin: f64,
    pub se: f64,
    pub se_cos: f64,
    pub se_sin: f64,
    pub e: f64,
    pub e_cos: f64,
    pub e_sin: f64,
}

/// Shear mobilisation `1 - exp(-j/K)` of eq. 4-8, extended antisymmetrically
/// to negative shear displacement (braking, i < 0): `sign(j)(1 - exp(-|j|/K))`.
/// Identical to eq. 4-8 for `j >= 0`, which holds for all `i >= 0`.
#[inline]
pub(crate) fn shear_mobilisation(j: f64, shear_modulus_m: f64) -> f64 {
    let m = -(-j.abs() / shear_modulus_m).exp_m1();
    if j < 0.0 { -m } else { m }
}

impl StressModel {
    /// The thesis's Bekker model on `wheel` at slip `slip`.
    pub(crate) fn bekker(p: &BekkerParams, wheel: &WheelGeometry, slip: f64) -> Self {
        Self {
            k: p.k_pa_per_m_n,
            n: p.n,
            cohesion_pa: p.cohesion_pa,
            tan_phi: p.friction_angle_rad.tan(),
            shear_modulus_m: p.shear_modulus_m,
            theta_m_ratio: (p.c1 + p.c2 * slip).clamp(0.0, 1.0),
            slip,
            r_normal_m: wheel.radius_m,
            r_shear_m: wheel.radius_m,
            width_m: wheel.width_m,
        }
    }

    /// Unit-shape integrals over `[theta2, theta1]`, split at theta_m.
    pub(crate) fn integrals(&self, theta1: f64, theta2: f64) -> ContactIntegrals {
        let mut acc = ContactIntegrals::default();
        if theta1 <= theta2 {
            return acc;
        }
        let theta_m = (self.theta_m_ratio * theta1).clamp(theta2, theta1);
        let r = self.r_normal_m;
        let rs = self.r_shear_m;
        let cos1 = theta1.cos();
        let sin1 = theta1.sin();
        let n = self.n;
        let kk = self.shear_modulus_m;
        let one_minus_i = 1.0 - self.slip;
        let rear_slope = if theta_m > theta2 {
            (theta1 - theta_m) / (theta_m - theta2)
        } else {
            0.0
        };
        let mut visit = |theta: f64, w: f64| {
            let (sin_t, cos_t) = theta.sin_cos();
            // eq. 4-6: theta* = theta ahead of theta_m, mapped linearly behind.
            let cos_star = if theta >= theta_m {
                cos_t
            } else {
                (theta1 - rear_slope * (theta - theta2)).cos()
            };
            // eq. 4-5 shape (without k); max(0) guards round-off at the edges.
            let defl = (r * (cos_star - cos1)).max(0.0);
            let s = if defl > 0.0 { defl.powf(n) } else { 0.0 };
            // eq. 4-9
            let j = rs * (theta1 - theta - one_minus_i * (sin1 - sin_t));
            let e = shear_mobilisation(j, kk);
            let ws = w * s;
            let we = w * e;
            acc.s_cos += ws * cos_t;
            acc.s_sin += ws * sin_t;
            acc.se += ws * e;
            acc.se_cos += ws * e * cos_t;
            acc.se_sin += ws * e * sin_t;
            acc.e += we;
            acc.e_cos += we * cos_t;
            acc.e_sin += we * sin_t;
        };
        for_each_node(theta2, theta_m, &mut visit);
        for_each_node(theta_m, theta1, &mut visit);
        acc
    }

    /// Net forces (eqs. 4-2 to 4-4) at the given angles.
    pub(crate) fn forces(&self, theta1: f64, theta2: f64) -> ContactForces {
        let i = self.integrals(theta1, theta2);
        i.forces(self, theta1)
    }
}

impl ContactIntegrals {
    /// Net forces for the model's `k`, `c` and `tan phi`.
    pub(crate) fn forces(&self, m: &StressModel, theta1: f64) -> ContactForces {
        let (lk, lc, dk, dc, tk, tc) = self.linear_coefficients(m);
        ContactForces {
            load_n: lk * m.k + lc * m.cohesion_pa,
            drawbar_pull_n: dk * m.k + dc * m.cohesion_pa,
            torque_nm: tk * m.k + tc * m.cohesion_pa,
            theta_m_rad: m.theta_m_ratio * theta1,
        }
    }

    /// Coefficients of `W = lk k + lc c`, `DP = dk k + dc c`,
    /// `T = tk k + tc c` for the model's `tan phi`, radii and width.
    pub(crate) fn linear_coefficients(&self, m: &StressModel) -> (f64, f64, f64, f64, f64, f64) {
        let b = m.width_m;
        let r = m.r_normal_m;
        let rs = m.r_shear_m;
        let t = m.tan_phi;
        let lk = b * (r * self.s_cos + rs * t * self.se_sin);
        let lc = b * rs * self.e_sin;
        let dk = b * (rs * t * self.se_cos - r * self.s_sin);
        let dc = b * rs * self.e_cos;
        let tk = rs * rs * b * t * self.se;
        let tc = rs * rs * b * self.e;
        (lk, lc, dk, dc, tk, tc)
    }
}

/// Check the load (finite, positive) and slip every wheel–terrain model takes.
pub(crate) fn check_load_and_slip(load_n: f64, slip: f64) -> Result<()> {
    check_finite("load_n", load_n)?;
    if load_n <= 0.0 {
        return Err(MechError::NonPositiveLoad { load_n });
    }
    check_slip(slip).map(|_| ())
}

/// Check a slip ratio: finite and in [-1, 1].
pub(crate) fn check_slip(slip: f64) -> Result<f64> {
    check_finite("slip", slip)?;
    if (-1.0..=1.0).contains(&slip) {
        Ok(slip)
    } else {
        Err(MechError::SlipOutOfRange { slip })
    }
}

/// Net forces of the Bekker model for given contact angles: eqs. 4-2
/// to 4-4 with the stresses of eqs. 4-5 to 4-9.
///
/// Requires `theta2 <= 0 <= theta1 <= pi/2` (Table 4-3). For negative slip
/// (braking) eq. 4-8 is extended antisymmetrically in the shear
/// displacement and eq. 4-7's factor `c1 + c2 i` is clamped to [0, 1].
///
/// # Errors
/// Invalid parameters, geometry, slip or angles.
///
/// # Example
/// ```
/// use terra_mech::{bekker::forces_at_angles, BekkerParams, TORTOISE_WHEEL};
/// let soil = BekkerParams::table_4_2_centre();
/// let f = forces_at_angles(&soil, &TORTOISE_WHEEL, 0.5, 0.3, -0.3)?;
/// assert!(f.load_n > 0.0 && f.torque_nm > 0.0);
/// # Ok::<(), terra_mech::MechError>(())
/// ```
pub fn forces_at_angles(
    params: &BekkerParams,
    wheel: &WheelGeometry,
    slip: f64,
    theta1_rad: f64,
    theta2_rad: f64,
) -> Result<ContactForces> {
    params.validate()?;
    wheel.validate()?;
    check_slip(slip)?;
    check_angles(theta1_rad, theta2_rad)?;
    Ok(StressModel::bekker(params, wheel, slip).forces(theta1_rad, theta2_rad))
}

pub(crate) fn check_angles(theta1: f64, theta2: f64) -> Result<()> {
    check_param(
        "theta1_rad",
        theta1,
        |x| (0.0..=std::f64::consts::FRAC_PI_2).contains(&x),
        "a front contact angle in [0, pi/2] (Table 4-3)",
    )?;
    check_param(
        "theta2_rad",
        theta2,
        |x| (-theta1..=0.0).contains(&x),
        "a rear contact angle in [-theta1, 0] (Tables 4-3, 4-4)",
    )?;
    Ok(())
}

/// Front angles at which the equilibrium search first looks for a sign
/// change of `W(theta1) - load`, as fractions of pi/2. Dense near zero where
/// light loads settle.
const BRACKET_FRACTIONS: [f64; 12] = [
    1.0 / 256.0,
    1.0 / 64.0,
    1.0 / 32.0,
    1.0 / 16.0,
    1.0 / 8.0,
    0.1875,
    0.25,
    0.375,
    0.5,
    0.625,
    0.8,
    1.0,
];

/// Equilibrium solution of `W(theta1) = load_n` with `theta2 = factor * theta1`.
pub(crate) struct Equilibrium {
    pub theta1: f64,
    pub theta2: f64,
    pub forces: ContactForces,
}

impl Equilibrium {
    /// The state of `wheel` at this equilibrium on deformable terrain.
    pub(crate) fn wheel_state(&self, wheel: &WheelGeometry, slip: f64) -> WheelState {
        WheelState {
            torque_nm: self.forces.torque_nm,
            drawbar_pull_n: self.forces.drawbar_pull_n,
            sinkage_m: wheel.sinkage_from_theta1(self.theta1),
            load_n: self.forces.load_n,
            slip,
            theta1_rad: self.theta1,
            theta2_rad: self.theta2,
            theta_m_rad: self.forces.theta_m_rad,
            contact: ContactKind::Deformable,
        }
    }
}

/// Solve the equilibrium sinkage: the smallest theta1 in (0, pi/2] whose
/// load (eq. 4-2) equals `load_n`, by bracketing on a fixed grid then
/// Brent's method. `model_at(theta1)` may change the stress model with the
/// sinkage (the truth model does); it must return a model whose load is
/// continuous in theta1.
pub(crate) fn solve_equilibrium(
    load_n: f64,
    theta2_factor: f64,
    model_at: impl Fn(f64) -> StressModel,
) -> Result<Equilibrium> {
    let load_at = |t1: f64| model_at(t1).forces(t1, theta2_factor * t1).load_n;
    let mut lo = 0.0;
    let mut f_lo = -load_n;
    let mut hi = None;
    let mut max_load: f64 = 0.0;
    for frac in BRACKET_FRACTIONS {
        let t1 = frac * std::f64::consts::FRAC_PI_2;
        let w = load_at(t1);
        if !w.is_finite() {
            return Err(MechError::NonFinite {
                name: "computed wheel load",
                value: w,
            });
        }
        max_load = max_load.max(w);
        if w >= load_n {
            hi = Some((t1, w - load_n));
            break;
        }
        lo = t1;
        f_lo = w - load_n;
    }
    let Some((hi, f_hi)) = hi else {
        return Err(MechError::LoadExceedsBearingCapacity {
            load_n,
            max_load_n: max_load,
        });
    };
    let theta1 = brent(|t| load_at(t) - load_n, lo, f_lo, hi, f_hi, 1e-15, 200);
    let model = model_at(theta1);
    let theta2 = theta2_factor * theta1;
    Ok(Equilibrium {
        theta1,
        theta2,
        forces: model.forces(theta1, theta2),
    })
}

/// Brent's root finder on a bracket `[a, b]` with `f(a) f(b) <= 0`.
/// Returns the best estimate after convergence to `xtol` (relative to
/// `|b|`, plus 1e-300 absolute) or `max_iter` iterations.
pub(crate) fn brent(
    f: impl Fn(f64) -> f64,
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    xtol: f64,
    max_iter: usize,
) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..max_iter {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol * b.abs().max(1e-12);
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
    }
    b
}

/// The thesis's Bekker wheel-terrain model as a forward model: soil
/// parameters plus the rear-angle rule.
///
/// # Example
/// ```
/// use terra_mech::{wheel_state, BekkerModel, BekkerParams, TORTOISE_WHEEL};
/// let model = BekkerModel::new(BekkerParams::table_4_2_centre());
/// let s = wheel_state(&model, &TORTOISE_WHEEL, 30.0, 0.5)?;
/// assert!(s.sinkage_m > 0.0 && s.sinkage_m < 0.1);
/// assert!((s.theta2_rad + s.theta1_rad).abs() < 1e-12); // theta2 = -theta1
/// # Ok::<(), terra_mech::MechError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BekkerModel {
    /// Soil parameters (Table 4-1).
    pub params: BekkerParams,
    /// Rear contact angle rule.
    #[serde(default)]
    pub rear_angle: RearAngleRule,
}

impl BekkerModel {
    /// The model with the thesis's rear-angle rule theta2 = -theta1.
    pub fn new(params: BekkerParams) -> Self {
        Self {
            params,
            rear_angle: RearAngleRule::Mirror,
        }
    }
}

impl WheelTerrainModel for BekkerModel {
    fn wheel_state(&self, wheel: &WheelGeometry, load_n: f64, slip: f64) -> Result<WheelState> {
        self.params.validate()?;
        wheel.validate()?;
        check_load_and_slip(load_n, slip)?;
        let factor = self.rear_angle.theta2_factor()?;
        let model = StressModel::bekker(&self.params, wheel, slip);
        Ok(solve_equilibrium(load_n, factor, |_| model)?.wheel_state(wheel, slip))
    }
}
