//! BAS and BRS — DP/W bounds under the Bekker model (4.2.4.2, 4.2.4.3).
//!
//! Minimize and maximize DP/W (eqs. 4-2, 4-3) over the parameter box
//! (Tables 4-3, 4-4) subject to the measured torque(s), load(s) and
//! sinkage as *equality* constraints, with the `basin` crate's SLSQP (the
//! algorithm family of the thesis's `fmincon` SQP). As in the thesis,
//! every random start (at least ten, seeded) is first projected onto the
//! equality constraints (nearest feasible point, also by SLSQP) before the
//! DP/W optimization runs from it.
//!
//! Variables are scaled to [0, 1]: the seven terrain parameters of Table 4-2
//! (friction linear in tan phi, as in Tables 4-3/4-4) and, for the angles,
//! theta1 / (pi/2) and the rear ratio f = -theta2 / theta1 in [0, 1]. The
//! last substitution turns the thesis's coupled bound
//! `-theta1 <= theta2 <= 0` into a plain box.
//!
//! For BAS the forces are linear in (k, c) once the other parameters are
//! fixed, so exactly feasible points can also be sampled directly
//! ("elimination" candidates): they seed extra SLSQP runs and, when no
//! projected start is feasible, decide feasibility before the answer
//! [`BoundsOutcome::NoMatchingTerrain`] is given.
//!
//! Gradients: BAS uses analytic derivatives of the forces with respect to
//! every variable (`crate::tangent` differentiates the stress integrals
//! under the integral sign; checked against central differences in this
//! module's tests), about 2.3x faster than the central differences BRS
//! still uses (BRS also varies theta1, whose derivative is not written yet).
//!
//! The reported bound is the most extreme DP/W over every *feasible* point
//! found (projected starts, SLSQP optima, elimination candidates), so a
//! start that converges badly can only make a bound looser in the sense of
//! not improving it, never report an infeasible value.

use std::cell::RefCell;
use std::convert::Infallible;

use basin::{DenseMatrix, Executor, SelectedFirstOrderState, Slsqp, State};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::bekker::{ContactIntegrals, StressModel, check_slip};
use crate::cras::AbsoluteSinkageMeasurement;
use crate::error::{MechError, Result, check_finite, check_param};
use crate::geometry::WheelGeometry;
use crate::params::{BekkerBox, BekkerParams, TABLE_4_2_BOX};

/// SLSQP's composite accuracy on the scaled problem (objective change and
/// constraint violation). 1e-8 converges the flat maxima in about half the
/// iterations 1e-10 needs, with bounds equal to about 1e-5 in DP/W.
const SLSQP_ACCURACY: f64 = 1e-8;

/// Minimum number of random starts (the thesis used ten).
pub const MIN_STARTS: usize = 10;

/// Settings of the bound optimizations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundsConfig {
    /// Random starts per problem (>= [`MIN_STARTS`]); each is projected onto
    /// the equality constraints, then used for both the min and the max.
    pub starts: usize,
    /// Seed of the start generator (ChaCha8).
    pub seed: u64,
    /// Parameter box searched (Table 4-2 by default).
    pub param_box: BekkerBox,
    /// Largest scaled equality residual accepted as "reproduces the
    /// measurement" (load residual / W, torque residual / (r W), sinkage
    /// residual / r).
    pub feasibility_tolerance: f64,
    /// SLSQP iteration limit per run.
    pub max_iterations: u64,
    /// BAS only: exactly feasible candidates sampled by eliminating (k, c).
    pub elimination_samples: usize,
}

impl Default for BoundsConfig {
    fn default() -> Self {
        Self {
            starts: 12,
            seed: 0x7e44a,
            param_box: TABLE_4_2_BOX,
            feasibility_tolerance: 1e-7,
            max_iterations: 200,
            elimination_samples: 256,
        }
    }
}

/// Torque and load measured at one slip ratio.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlipMeasurement {
    /// Slip ratio i (eq. 4-1).
    pub slip: f64,
    /// Torque T \[N m\].
    pub torque_nm: f64,
    /// Load W \[N\].
    pub load_n: f64,
}

/// BRS input (4.2.4.2, eq. 4-17): torques and loads at two slips and the
/// relative sinkage between them. DP/W is bounded at `second`'s slip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RelativeSinkageMeasurement {
    /// The first slip (the thesis's slip1; the testbed's lower slip).
    pub first: SlipMeasurement,
    /// The second slip (slip2), at which DP/W is bounded.
    pub second: SlipMeasurement,
    /// z_rel = r (cos theta1,slip1 - cos theta1,slip2) = z(second) - z(first) \[m\].
    pub relative_sinkage_m: f64,
}

/// Contact angles at one slip of an optimum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactAngles {
    /// Front angle theta1 \[rad\].
    pub theta1_rad: f64,
    /// Rear angle theta2 \[rad\].
    pub theta2_rad: f64,
}

/// One bound and the terrain that attains it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundOptimum {
    /// DP/W at the optimum.
    pub dp_per_w: f64,
    /// Bekker parameters at the optimum.
    pub params: BekkerParams,
    /// Contact angles at each measured slip (BAS: one; BRS: first, second).
    pub angles: [Option<ContactAngles>; 2],
    /// Largest scaled equality residual there.
    pub max_residual: f64,
}

/// Lower and upper DP/W bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DpwBounds {
    /// Minimum DP/W over the model terrains matching the measurement.
    pub lower: BoundOptimum,
    /// Maximum DP/W over the model terrains matching the measurement.
    pub upper: BoundOptimum,
    /// Random starts whose projection reproduced the measurement.
    pub feasible_starts: usize,
    /// Random starts tried.
    pub starts: usize,
}

/// Why no bound exists.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoMatch {
    /// Smallest largest-scaled-residual reached by any start (how far the
    /// model is from reproducing the measurement).
    pub best_residual: f64,
    /// Starts tried (random projected starts plus, for BAS, elimination
    /// samples).
    pub attempts: usize,
}

/// Result of a bound computation: bounds, or an explicit statement that no
/// terrain in the model matches the measurements (the thesis's bentonite
/// case, 4.4.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
// One outcome per solve (milliseconds of work): its size is irrelevant and a
// Box would only make matching on it clumsier.
#[allow(clippy::large_enum_variant)]
pub enum BoundsOutcome {
    /// Bounds were found.
    Bounded(DpwBounds),
    /// No terrain in the model's parameter box reproduces these
    /// measurements; there is no bound to report.
    NoMatchingTerrain(NoMatch),
}

impl BoundsOutcome {
    /// The bounds, if feasible.
    pub fn bounds(&self) -> Option<&DpwBounds> {
        match self {
            BoundsOutcome::Bounded(b) => Some(b),
            BoundsOutcome::NoMatchingTerrain(_) => None,
        }
    }

    /// True when some terrain in the model matches the measurements.
    pub fn is_feasible(&self) -> bool {
        matches!(self, BoundsOutcome::Bounded(_))
    }

    /// The flat summary other tools read (`feasible`, `lower`, `upper`
    /// DP/W; bounds absent when infeasible).
    pub fn summary(&self) -> BoundsSummary {
        match self {
            BoundsOutcome::Bounded(b) => BoundsSummary {
                feasible: true,
                lower: Some(b.lower.dp_per_w),
                upper: Some(b.upper.dp_per_w),
            },
            BoundsOutcome::NoMatchingTerrain(_) => BoundsSummary {
                feasible: false,
                lower: None,
                upper: None,
            },
        }
    }
}

/// Flat view of a [`BoundsOutcome`] (see [`BoundsOutcome::summary`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundsSummary {
    /// Whether any model terrain matches the measurements.
    pub feasible: bool,
    /// Lower DP/W bound (None when infeasible).
    pub lower: Option<f64>,
    /// Upper DP/W bound (None when infeasible).
    pub upper: Option<f64>,
}

/// One slip's equality constraints.
#[derive(Debug, Clone, Copy)]
struct SlipTarget {
    slip: f64,
    torque_nm: f64,
    load_n: f64,
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    /// theta1 known from absolute sinkage. u = [7 params, f].
    Bas { theta1: f64, target: SlipTarget },
    /// u = [7 params, t1a, t1b, fa, fb].
    Brs {
        first: SlipTarget,
        second: SlipTarget,
        relative_sinkage_m: f64,
    },
}

/// The scaled optimization problem shared by projections and bound runs.
struct Formulation {
    wheel: WheelGeometry,
    param_box: BekkerBox,
    kind: Kind,
}

/// Objective (DP/W) and scaled equality residuals at a point.
#[derive(Debug, Clone)]
struct Eval {
    dp_per_w: f64,
    residuals: Vec<f64>,
}

impl Eval {
    fn max_residual(&self) -> f64 {
        self.residuals.iter().fold(0.0, |m, r| m.max(r.abs()))
    }
}

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

impl Formulation {
    fn dim(&self) -> usize {
        match self.kind {
            Kind::Bas { .. } => 8,
            Kind::Brs { .. } => 11,
        }
    }

    fn n_eq(&self) -> usize {
        match self.kind {
            Kind::Bas { .. } => 2,
            Kind::Brs { .. } => 5,
        }
    }

    fn params(&self, u: &[f64]) -> BekkerParams {
        let mut t = [0.0; 7];
        for (ti, ui) in t.iter_mut().zip(u) {
            *ti = ui.clamp(0.0, 1.0);
        }
        self.param_box.lerp(&t)
    }

    /// Contact angles at each slip.
    fn angles(&self, u: &[f64]) -> [Option<ContactAngles>; 2] {
        let c = |t1: f64, f: f64| ContactAngles {
            theta1_rad: t1,
            theta2_rad: -f.clamp(0.0, 1.0) * t1,
        };
        match self.kind {
            Kind::Bas { theta1, .. } => [Some(c(theta1, u[7])), None],
            Kind::Brs { .. } => [
                Some(c(u[7].clamp(0.0, 1.0) * HALF_PI, u[9])),
                Some(c(u[8].clamp(0.0, 1.0) * HALF_PI, u[10])),
            ],
        }
    }

    /// One slip's residuals (pushed to `out`) and DP/W, reusing the
    /// unit-shape integrals `ints` when given (they do not depend on k, c
    /// or phi). Returns DP/W and the integrals used.
    fn slip_block(
        &self,
        p: &BekkerParams,
        a: ContactAngles,
        t: SlipTarget,
        ints: Option<&ContactIntegrals>,
        out: &mut Vec<f64>,
    ) -> (f64, ContactIntegrals) {
        let model = StressModel::bekker(p, &self.wheel, t.slip);
        let ints = match ints {
            Some(i) => *i,
            None => model.integrals(a.theta1_rad, a.theta2_rad),
        };
        let f = ints.forces(&model, a.theta1_rad);
        out.push((f.load_n - t.load_n) / t.load_n);
        out.push((f.torque_nm - t.torque_nm) / (self.wheel.radius_m * t.load_n));
        (f.drawbar_pull_n / t.load_n, ints)
    }

    fn evaluate(&self, u: &[f64]) -> Eval {
        self.evaluate_reusing(u, None).0
    }

    /// Evaluate at `u`, optionally reusing per-slip integrals computed at a
    /// point that differs from `u` only in k, c or phi.
    fn evaluate_reusing(
        &self,
        u: &[f64],
        reuse: Option<&[ContactIntegrals; 2]>,
    ) -> (Eval, [ContactIntegrals; 2]) {
        let p = self.params(u);
        let angles = self.angles(u);
        let mut residuals = Vec::with_capacity(self.n_eq());
        let mut used = [ContactIntegrals::default(); 2];
        let dp_per_w = match (self.kind, angles) {
            (Kind::Bas { target, .. }, [Some(a), _]) => {
                let (dpw, i0) =
                    self.slip_block(&p, a, target, reuse.map(|r| &r[0]), &mut residuals);
                used[0] = i0;
                dpw
            }
            (
                Kind::Brs {
                    first,
                    second,
                    relative_sinkage_m,
                },
                [Some(a1), Some(a2)],
            ) => {
                let (_, i0) = self.slip_block(&p, a1, first, reuse.map(|r| &r[0]), &mut residuals);
                let (dpw, i1) =
                    self.slip_block(&p, a2, second, reuse.map(|r| &r[1]), &mut residuals);
                used = [i0, i1];
                let r = self.wheel.radius_m;
                let z = r * (a1.theta1_rad.cos() - a2.theta1_rad.cos());
                residuals.push((z - relative_sinkage_m) / r);
                dpw
            }
            // Invariant: angles() returns Some for every slip of the kind.
            _ => f64::NAN,
        };
        (
            Eval {
                dp_per_w,
                residuals,
            },
            used,
        )
    }

    /// Central-difference gradient of DP/W and Jacobian of the residuals
    /// (one-sided at the box faces). Steps in k, c and phi (u[0], u[4],
    /// u[5]) reuse the base point's integrals.
    fn derivatives(&self, u: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        match self.kind {
            Kind::Bas { theta1, target } => self.bas_derivatives(u, theta1, target),
            Kind::Brs { .. } => self.finite_difference_derivatives(u),
        }
    }

    /// Analytic gradient of DP/W and Jacobian of the BAS residuals
    /// (`crate::tangent`: the stress integrals differentiated under the
    /// integral sign in panel coordinates; k, c and tan phi enter the
    /// forces linearly or through closed-form coefficients).
    fn bas_derivatives(&self, u: &[f64], theta1: f64, t: SlipTarget) -> (Vec<f64>, Vec<Vec<f64>>) {
        let p = self.params(u);
        let lo = BekkerBox::to_array(&self.param_box.lower);
        let hi = BekkerBox::to_array(&self.param_box.upper);
        let span = |i: usize| hi[i] - lo[i];
        let f = u[7].clamp(0.0, 1.0);
        let theta2 = -f * theta1;
        let model = StressModel::bekker(&p, &self.wheel, t.slip);
        let (ints, tan) = model.integrals_with_tangents(theta1, theta2);
        let (k, c) = (model.k, model.cohesion_pa);
        // Forces (W, DP, T) along an integral tangent at fixed k, c, tan phi.
        let along = |d: &ContactIntegrals| {
            let (lk, lc, dk, dc, tk, tc) = d.linear_coefficients(&model);
            [lk * k + lc * c, dk * k + dc * c, tk * k + tc * c]
        };
        let (lk, lc, dk, dc, tk, tc) = ints.linear_coefficients(&model);
        let b = self.wheel.width_m;
        let rs = model.r_shear_m;
        // d(W, DP, T)/d tan(phi) at fixed k, c.
        let d_tan = [
            b * rs * ints.se_sin * k,
            b * rs * ints.se_cos * k,
            rs * rs * b * ints.se * k,
        ];
        // theta_m = clamp(clamp(c1 + c2 i, 0, 1) theta1, theta2, theta1).
        let ratio = p.c1 + p.c2 * t.slip;
        let theta_m_free = ratio > 0.0 && ratio < 1.0 && ratio * theta1 > theta2;
        let d_theta_m = along(&tan.theta_m);
        let dm = |scale: f64| {
            if theta_m_free {
                d_theta_m.map(|v| v * scale * theta1)
            } else {
                [0.0; 3]
            }
        };
        let (tl, th) = (
            self.param_box.lower.friction_angle_rad.tan(),
            self.param_box.upper.friction_angle_rad.tan(),
        );
        let dn = along(&tan.n);
        let dkk = along(&tan.shear_modulus);
        let dt2 = along(&tan.theta2);
        // d(W, DP, T)/du_j.
        let per_u: [[f64; 3]; 8] = [
            [lk * span(0), dk * span(0), tk * span(0)],
            dn.map(|v| v * span(1)),
            dm(span(2)),
            dm(t.slip * span(3)),
            [lc * span(4), dc * span(4), tc * span(4)],
            d_tan.map(|v| v * (th - tl)),
            dkk.map(|v| v * span(6)),
            dt2.map(|v| -v * theta1),
        ];
        let r = self.wheel.radius_m;
        let mut grad = vec![0.0; 8];
        let mut jac = vec![vec![0.0; 8]; 2];
        for (j, d) in per_u.iter().enumerate() {
            grad[j] = d[1] / t.load_n;
            jac[0][j] = d[0] / t.load_n;
            jac[1][j] = d[2] / (r * t.load_n);
        }
        (grad, jac)
    }

    fn finite_difference_derivatives(&self, u: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        const H: f64 = 1e-6;
        const INTEGRAL_FREE: [usize; 3] = [0, 4, 5];
        let n = self.dim();
        let m = self.n_eq();
        let mut grad = vec![0.0; n];
        let mut jac = vec![vec![0.0; n]; m];
        let (_, base) = self.evaluate_reusing(u, None);
        let mut up = u.to_vec();
        for j in 0..n {
            let reuse = INTEGRAL_FREE.contains(&j).then_some(&base);
            let hi = (u[j] + H).min(1.0);
            let lo = (u[j] - H).max(0.0);
            up[j] = hi;
            let (eh, _) = self.evaluate_reusing(&up, reuse);
            up[j] = lo;
            let (el, _) = self.evaluate_reusing(&up, reuse);
            up[j] = u[j];
            let d = hi - lo;
            grad[j] = (eh.dp_per_w - el.dp_per_w) / d;
            for (row, (rh, rl)) in jac.iter_mut().zip(eh.residuals.iter().zip(&el.residuals)) {
                row[j] = (rh - rl) / d;
            }
        }
        (grad, jac)
    }

    fn optimum(&self, u: &[f64], e: &Eval) -> BoundOptimum {
        BoundOptimum {
            dp_per_w: e.dp_per_w,
            params: self.params(u),
            angles: self.angles(u),
            max_residual: e.max_residual(),
        }
    }
}

/// What an SLSQP run minimizes.
#[derive(Debug, Clone)]
enum Goal {
    /// Nearest point to `target` (projection onto the equality constraints).
    Project(Vec<f64>),
    /// `sign * DP/W`.
    Bound(f64),
}

/// Last point with its DP/W gradient and residual Jacobian.
type DerivativeCache = (Vec<f64>, Vec<f64>, Vec<Vec<f64>>);

/// Adapter between a [`Formulation`] and `basin`'s problem traits, caching
/// the derivatives of the last point.
struct SlsqpProblem<'a> {
    form: &'a Formulation,
    goal: Goal,
    lower: Vec<f64>,
    upper: Vec<f64>,
    cache: RefCell<Option<DerivativeCache>>,
    eval_cache: RefCell<Option<(Vec<f64>, Eval)>>,
}

impl<'a> SlsqpProblem<'a> {
    fn new(form: &'a Formulation, goal: Goal) -> Self {
        let n = form.dim();
        Self {
            form,
            goal,
            lower: vec![0.0; n],
            upper: vec![1.0; n],
            cache: RefCell::new(None),
            eval_cache: RefCell::new(None),
        }
    }

    /// Evaluation at `u`, cached: SLSQP asks for the cost and the
    /// constraints at the same point separately.
    fn evaluate(&self, u: &[f64]) -> Eval {
        if let Some((x, e)) = self.eval_cache.borrow().as_ref()
            && x.as_slice() == u
        {
            return e.clone();
        }
        let e = self.form.evaluate(u);
        *self.eval_cache.borrow_mut() = Some((u.to_vec(), e.clone()));
        e
    }

    fn derivatives(&self, u: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        if let Some((x, g, j)) = self.cache.borrow().as_ref()
            && x.as_slice() == u
        {
            return (g.clone(), j.clone());
        }
        let (g, j) = self.form.derivatives(u);
        *self.cache.borrow_mut() = Some((u.to_vec(), g.clone(), j.clone()));
        (g, j)
    }
}

impl basin::Constraints for SlsqpProblem<'_> {
    type Set = basin::ConstraintSet<
        basin::BoxBounds<Vec<f64>>,
        basin::NoLinearConstraints,
        basin::NonlinearBlocks<basin::NonlinearBlock, basin::NoNonlinearBlock>,
    >;
    fn constraints(&self) -> <Self::Set as basin::ConstraintDescription>::Borrowed<'_> {
        basin::ConstraintSet::new()
            .with_bounds(basin::BoxBounds::new(Some(&self.lower), Some(&self.upper)))
            .with_nonlinear_equalities(self.form.n_eq())
    }
}

impl basin::CostFunction for SlsqpProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    type Error = Infallible;
    fn cost(&self, u: &Vec<f64>) -> std::result::Result<f64, Infallible> {
        Ok(match &self.goal {
            Goal::Project(t) => u.iter().zip(t).map(|(a, b)| (a - b) * (a - b)).sum(),
            Goal::Bound(sign) => sign * self.evaluate(u).dp_per_w,
        })
    }
}

impl basin::Gradient for SlsqpProblem<'_> {
    type Gradient = Vec<f64>;
    fn gradient(&self, u: &Vec<f64>) -> std::result::Result<Vec<f64>, Infallible> {
        Ok(match &self.goal {
            Goal::Project(t) => u.iter().zip(t).map(|(a, b)| 2.0 * (a - b)).collect(),
            Goal::Bound(sign) => self.derivatives(u).0.iter().map(|g| sign * g).collect(),
        })
    }
}

impl basin::NonlinearEqualityValues for SlsqpProblem<'_> {
    type Param = Vec<f64>;
    type Values = Vec<f64>;
    type Error = Infallible;
    fn nonlinear_equalities(
        &self,
        u: &Self::Param,
    ) -> std::result::Result<Self::Values, basin::ConstraintSolveError<Self::Error>> {
        Ok(self.evaluate(u).residuals)
    }
}

impl basin::ConstraintJacobian for SlsqpProblem<'_> {
    type Param = Vec<f64>;
    type Jacobian = DenseMatrix;
    type Error = Infallible;
    fn constraint_jacobian(
        &self,
        u: &Self::Param,
    ) -> std::result::Result<Self::Jacobian, basin::ConstraintSolveError<Self::Error>> {
        let (_, jac) = self.derivatives(u);
        let n = self.form.dim();
        let flat: Vec<f64> = jac.iter().flatten().copied().collect();
        Ok(DenseMatrix::from_row_slice(jac.len(), n, &flat))
    }
}

/// Run SLSQP for `goal` from `u0`; the final point (clipped to the box),
/// or `None` if the solver errored.
fn run_slsqp(form: &Formulation, goal: Goal, u0: &[f64], max_iter: u64) -> Option<Vec<f64>> {
    let problem = SlsqpProblem::new(form, goal);
    let start: Vec<f64> = u0.iter().map(|v| v.clamp(0.0, 1.0)).collect();
    let result = Executor::new(
        problem,
        Slsqp::new().with_absolute_accuracy_tolerance(SLSQP_ACCURACY),
        SelectedFirstOrderState::new(start),
    )
    .max_iter(max_iter)
    .run_with_solver()
    .ok()?;
    let u: Vec<f64> = result
        .state
        .param()
        .iter()
        .map(|v| v.clamp(0.0, 1.0))
        .collect();
    u.iter().all(|v| v.is_finite()).then_some(u)
}

/// Running extremes over feasible points.
struct Extremes<'a> {
    form: &'a Formulation,
    tol: f64,
    lower: Option<BoundOptimum>,
    upper: Option<BoundOptimum>,
    best_residual: f64,
}

impl<'a> Extremes<'a> {
    fn new(form: &'a Formulation, tol: f64) -> Self {
        Self {
            form,
            tol,
            lower: None,
            upper: None,
            best_residual: f64::INFINITY,
        }
    }

    /// Offer a point; returns its evaluation if feasible.
    fn offer(&mut self, u: &[f64]) -> Option<Eval> {
        let e = self.form.evaluate(u);
        let r = e.max_residual();
        if !r.is_finite() || !e.dp_per_w.is_finite() {
            return None;
        }
        self.best_residual = self.best_residual.min(r);
        if r > self.tol {
            return None;
        }
        if self.lower.is_none_or(|l| e.dp_per_w < l.dp_per_w) {
            self.lower = Some(self.form.optimum(u, &e));
        }
        if self.upper.is_none_or(|h| e.dp_per_w > h.dp_per_w) {
            self.upper = Some(self.form.optimum(u, &e));
        }
        Some(e)
    }
}

fn check_config(c: &BoundsConfig) -> Result<()> {
    if c.starts < MIN_STARTS {
        return Err(MechError::InvalidParameter {
            name: "BoundsConfig::starts",
            value: c.starts as f64,
            expected: "at least 10 random starts (MIN_STARTS, as in the thesis)",
        });
    }
    check_param(
        "feasibility_tolerance",
        c.feasibility_tolerance,
        |x| x > 0.0,
        "a positive scaled residual, e.g. 1e-7",
    )?;
    c.param_box.lower.validate()?;
    c.param_box.upper.validate()?;
    Ok(())
}

fn check_target(t: &SlipMeasurement) -> Result<SlipTarget> {
    check_slip(t.slip)?;
    check_finite("torque_nm", t.torque_nm)?;
    check_finite("load_n", t.load_n)?;
    if t.load_n <= 0.0 {
        return Err(MechError::NonPositiveLoad { load_n: t.load_n });
    }
    if t.torque_nm < 0.0 {
        return Err(MechError::NegativeTorque {
            torque_nm: t.torque_nm,
        });
    }
    Ok(SlipTarget {
        slip: t.slip,
        torque_nm: t.torque_nm,
        load_n: t.load_n,
    })
}

/// Which bound(s) an extra start is run for: `[min, max]`.
type Directions = [bool; 2];

/// Where one multistart job begins.
enum Start {
    /// A random point, first projected onto the equality constraints.
    Random(Vec<f64>),
    /// A point already known to be feasible, run for the marked bounds.
    Feasible(Vec<f64>, Directions),
}

/// Points one start visits, in order, for [`Extremes::offer`]; plus
/// whether its projection was feasible. Depends only on the start, so
/// starts can run in parallel and be combined in a fixed order.
fn explore(form: &Formulation, config: &BoundsConfig, start: &Start) -> (Vec<Vec<f64>>, bool) {
    let tol = config.feasibility_tolerance;
    let feasible = |u: &[f64]| {
        let e = form.evaluate(u);
        let r = e.max_residual();
        r.is_finite() && e.dp_per_w.is_finite() && r <= tol
    };
    let mut visited = Vec::new();
    let (from, directions, projected_ok) = match start {
        Start::Random(u0) => {
            let Some(projected) =
                run_slsqp(form, Goal::Project(u0.clone()), u0, config.max_iterations)
            else {
                return (visited, false);
            };
            visited.push(projected.clone());
            if !feasible(&projected) {
                return (visited, false);
            }
            (projected, [true, true], true)
        }
        Start::Feasible(u, directions) => {
            visited.push(u.clone());
            if !feasible(u) {
                return (visited, false);
            }
            (u.clone(), *directions, false)
        }
    };
    for (sign, wanted) in [1.0, -1.0].into_iter().zip(directions) {
        if !wanted {
            continue;
        }
        let mut from = from.clone();
        // A bound run that stops short of feasibility (iteration limit on a
        // flat or degenerate optimum) is projected back onto the equality
        // constraints and resumed once from there.
        for _ in 0..2 {
            let Some(opt) = run_slsqp(form, Goal::Bound(sign), &from, config.max_iterations) else {
                break;
            };
            visited.push(opt.clone());
            if feasible(&opt) {
                break;
            }
            let Some(back) = run_slsqp(
                form,
                Goal::Project(opt.clone()),
                &opt,
                config.max_iterations,
            ) else {
                break;
            };
            visited.push(back.clone());
            if !feasible(&back) {
                break;
            }
            from = back;
        }
    }
    (visited, projected_ok)
}

/// The multistart driver. `extra_starts` are feasible points (BAS
/// elimination candidates) offered as candidates and used as SLSQP starts
/// for the bounds they are marked for. Starts run in parallel (rayon); the
/// result does not depend on the thread count because every start's points
/// are offered in start order.
fn solve(
    form: &Formulation,
    config: &BoundsConfig,
    extra_starts: &[(Vec<f64>, Directions)],
    extra_attempts: usize,
) -> BoundsOutcome {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let n = form.dim();
    let mut starts: Vec<Start> = (0..config.starts)
        .map(|_| Start::Random((0..n).map(|_| rng.random::<f64>()).collect()))
        .collect();
    starts.extend(
        extra_starts
            .iter()
            .map(|(u, directions)| Start::Feasible(u.clone(), *directions)),
    );
    let results: Vec<(Vec<Vec<f64>>, bool)> = starts
        .par_iter()
        .map(|s| explore(form, config, s))
        .collect();
    let mut ext = Extremes::new(form, config.feasibility_tolerance);
    let mut feasible_starts = 0;
    for (visited, projected_ok) in &results {
        feasible_starts += usize::from(*projected_ok);
        for u in visited {
            ext.offer(u);
        }
    }
    match (ext.lower, ext.upper) {
        (Some(lower), Some(upper)) => BoundsOutcome::Bounded(DpwBounds {
            lower,
            upper,
            feasible_starts,
            starts: config.starts,
        }),
        _ => BoundsOutcome::NoMatchingTerrain(NoMatch {
            best_residual: ext.best_residual,
            attempts: config.starts + extra_attempts,
        }),
    }
}

/// BAS elimination candidates: for random (n, c1, c2, phi, K, f), solve the
/// two linear equations for (k, c) and keep solutions inside the box.
/// Returns every feasible point (scaled); the two lowest-DP/W ones are
/// marked as starts for the min, the two highest for the max.
fn elimination_candidates(
    form: &Formulation,
    theta1: f64,
    t: SlipTarget,
    config: &BoundsConfig,
) -> Vec<(Vec<f64>, Directions)> {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0xe11a_11a7);
    let lo = BekkerBox::to_array(&config.param_box.lower);
    let hi = BekkerBox::to_array(&config.param_box.upper);
    let mut found: Vec<(f64, Vec<f64>)> = Vec::new();
    for _ in 0..config.elimination_samples {
        let mut u: Vec<f64> = (0..8).map(|_| rng.random::<f64>()).collect();
        let p = form.params(&u);
        let theta2 = -u[7] * theta1;
        let model = StressModel::bekker(&p, &form.wheel, t.slip);
        let ints = model.integrals(theta1, theta2);
        let (lk, lc, dk, dc, tk, tc) = ints.linear_coefficients(&model);
        let det = lk * tc - lc * tk;
        if det.abs() < 1e-300 || !det.is_finite() {
            continue;
        }
        let k = (t.load_n * tc - lc * t.torque_nm) / det;
        let c = (lk * t.torque_nm - tk * t.load_n) / det;
        if !(lo[0]..=hi[0]).contains(&k) || !(lo[4]..=hi[4]).contains(&c) {
            continue;
        }
        u[0] = (k - lo[0]) / (hi[0] - lo[0]);
        u[4] = if hi[4] > lo[4] {
            (c - lo[4]) / (hi[4] - lo[4])
        } else {
            0.0
        };
        found.push(((dk * k + dc * c) / t.load_n, u));
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    let len = found.len();
    found
        .into_iter()
        .enumerate()
        .map(|(i, (_, u))| (u, [i < 2, i + 2 >= len]))
        .collect()
}

/// BAS — Bekker model with absolute sinkage (4.2.4.3, eq. 4-18, Table 4-4).
///
/// theta1 comes from the sinkage (eq. 4-19); the search runs over the seven
/// terrain parameters and theta2 in [-theta1, 0].
///
/// # Errors
/// Invalid measurement (NaN, load <= 0, torque < 0, sinkage outside
/// [0, r)) or configuration. "No terrain matches" is *not* an error: it
/// is [`BoundsOutcome::NoMatchingTerrain`].
///
/// # Example
/// ```
/// use terra_mech::bounds::{bas_bounds, BoundsConfig, BoundsOutcome};
/// use terra_mech::cras::AbsoluteSinkageMeasurement;
/// use terra_mech::{wheel_state, BekkerModel, BekkerParams, TORTOISE_WHEEL};
/// // Measure a mid-box soil with the forward model, then bound DP/W.
/// let truth = wheel_state(&BekkerModel::new(BekkerParams::table_4_2_centre()), &TORTOISE_WHEEL, 35.0, 0.5)?;
/// let m = AbsoluteSinkageMeasurement { torque_nm: truth.torque_nm, load_n: 35.0, sinkage_m: truth.sinkage_m, slip: 0.5 };
/// match bas_bounds(&m, &TORTOISE_WHEEL, &BoundsConfig::default())? {
///     BoundsOutcome::Bounded(b) => {
///         assert!(b.lower.dp_per_w <= truth.dp_per_w() + 1e-6);
///         assert!(b.upper.dp_per_w >= truth.dp_per_w() - 1e-6);
///     }
///     BoundsOutcome::NoMatchingTerrain(_) => unreachable!("the truth is in the box"),
/// }
/// # Ok::<(), terra_mech::MechError>(())
/// ```
pub fn bas_bounds(
    m: &AbsoluteSinkageMeasurement,
    wheel: &WheelGeometry,
    config: &BoundsConfig,
) -> Result<BoundsOutcome> {
    check_config(config)?;
    let theta1 = m.theta1_rad(wheel)?;
    let target = check_target(&SlipMeasurement {
        slip: m.slip,
        torque_nm: m.torque_nm,
        load_n: m.load_n,
    })?;
    let form = Formulation {
        wheel: *wheel,
        param_box: config.param_box,
        kind: Kind::Bas { theta1, target },
    };
    let extra = elimination_candidates(&form, theta1, target, config);
    Ok(solve(&form, config, &extra, config.elimination_samples))
}

/// BRS — Bekker model with relative sinkage (4.2.4.2, eq. 4-17, Table 4-3).
///
/// The search runs over the seven terrain parameters and both slips'
/// contact angles; DP/W is that of the `second` slip.
///
/// # Errors
/// Invalid measurements or configuration; infeasibility is
/// [`BoundsOutcome::NoMatchingTerrain`].
pub fn brs_bounds(
    m: &RelativeSinkageMeasurement,
    wheel: &WheelGeometry,
    config: &BoundsConfig,
) -> Result<BoundsOutcome> {
    check_config(config)?;
    wheel.validate()?;
    let first = check_target(&m.first)?;
    let second = check_target(&m.second)?;
    check_finite("relative_sinkage_m", m.relative_sinkage_m)?;
    if m.relative_sinkage_m.abs() >= wheel.radius_m {
        return Err(MechError::SinkageOutOfRange {
            sinkage_m: m.relative_sinkage_m,
            radius_m: wheel.radius_m,
        });
    }
    let form = Formulation {
        wheel: *wheel,
        param_box: config.param_box,
        kind: Kind::Brs {
            first,
            second,
            relative_sinkage_m: m.relative_sinkage_m,
        },
    };
    Ok(solve(&form, config, &[], 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::TORTOISE_WHEEL;

    #[test]
    fn bas_analytic_derivatives_match_finite_differences() {
        let form = Formulation {
            wheel: TORTOISE_WHEEL,
            param_box: TABLE_4_2_BOX,
            kind: Kind::Bas {
                theta1: 0.45,
                target: SlipTarget {
                    slip: 0.5,
                    torque_nm: 1.5,
                    load_n: 35.0,
                },
            },
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            // Interior points: the finite differences are central there.
            let u: Vec<f64> = (0..8).map(|_| 0.05 + 0.9 * rng.random::<f64>()).collect();
            let (ga, ja) = form.derivatives(&u);
            let (gf, jf) = form.finite_difference_derivatives(&u);
            let scale_g = gf.iter().fold(1e-3, |m: f64, v| m.max(v.abs()));
            for (a, b) in ga.iter().zip(&gf) {
                assert!((a - b).abs() < 1e-5 * scale_g, "grad {a} vs {b} at {u:?}");
            }
            for (ra, rf) in ja.iter().zip(&jf) {
                let scale = rf.iter().fold(1e-3, |m: f64, v| m.max(v.abs()));
                for (a, b) in ra.iter().zip(rf) {
                    assert!((a - b).abs() < 1e-5 * scale, "jac {a} vs {b} at {u:?}");
                }
            }
        }
    }
}
