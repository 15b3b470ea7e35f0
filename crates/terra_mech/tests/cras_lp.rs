//! Issue 7 item 1: the CRAS closed forms (eqs. 4-12, 4-13, 4-15, 4-16)
//! against the linear programs (4-10, 4-11) solved by simplex on a fine
//! theta grid.

mod common;

use common::lp::{LpOutcome, solve};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terra_mech::MechError;
use terra_mech::cras::{
    AbsoluteSinkageMeasurement, cras_bounds, cras_bounds_as_printed, cras_bounds_general,
};

const GRID: usize = 300;

/// (min, max) of DP/W for the discretized 4-10 / 4-11: sigma_k, tau_k >= 0 at
/// trapezoid nodes on [theta2, theta1], constraints eqs. 4-2 and 4-4.
fn lp_bounds(r: f64, b: f64, load: f64, torque: f64, theta1: f64, theta2: f64) -> (f64, f64) {
    let thetas: Vec<f64> = (0..=GRID)
        .map(|k| theta2 + (theta1 - theta2) * k as f64 / GRID as f64)
        .collect();
    let h = (theta1 - theta2) / GRID as f64;
    let w = |k: usize| if k == 0 || k == GRID { 0.5 * h } else { h };
    // Columns: sigma_0..sigma_G, tau_0..tau_G. Rows: W (eq. 4-2), T (eq. 4-4).
    // For conditioning, each column is scaled by 1 / (r b w_k) and each row
    // by 1 / rhs; such scalings leave the optimal value unchanged.
    let mut a = vec![Vec::new(), Vec::new()];
    let mut dp = Vec::new();
    let t_scale = if torque > 0.0 { torque } else { 1.0 };
    for (k, &t) in thetas.iter().enumerate() {
        let s = 1.0 / (r * b * w(k));
        a[0].push(s * r * b * w(k) * t.cos() / load);
        a[1].push(0.0);
        dp.push(-s * r * b * w(k) * t.sin() / load);
    }
    for (k, &t) in thetas.iter().enumerate() {
        let s = 1.0 / (r * b * w(k));
        a[0].push(s * r * b * w(k) * t.sin() / load);
        a[1].push(s * r * r * b * w(k) / t_scale);
        dp.push(s * r * b * w(k) * t.cos() / load);
    }
    let rhs = [1.0, torque / t_scale];
    let neg: Vec<f64> = dp.iter().map(|v| -v).collect();
    let (LpOutcome::Optimal { value: lo, .. }, LpOutcome::Optimal { value: hi_neg, .. }) =
        (solve(&dp, &a, &rhs), solve(&neg, &a, &rhs))
    else {
        panic!("LP not optimal for T={torque} W={load} theta=({theta1},{theta2})");
    };
    (lo, -hi_neg)
}

#[test]
fn mirror_closed_forms_equal_lp_optimum() -> Result<(), MechError> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (r, b) = (0.1, 0.051);
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        let load = 10.0 + 80.0 * rng.random::<f64>();
        let sinkage = 0.001 + 0.09 * rng.random::<f64>();
        let q = 6.0 * rng.random::<f64>(); // includes q sin(theta1) > 1
        let m = AbsoluteSinkageMeasurement {
            torque_nm: q * r * load,
            load_n: load,
            sinkage_m: sinkage,
            slip: 0.5,
        };
        let wheel = terra_mech::WheelGeometry {
            radius_m: r,
            width_m: b,
            grouser_count: 0,
            grouser_height_m: 0.0,
        };
        let t1 = m.theta1_rad(&wheel)?;
        let cf = cras_bounds(&m, &wheel)?;
        let (lo, hi) = lp_bounds(r, b, load, m.torque_nm, t1, -t1);
        worst = worst.max((cf.lower - lo).abs()).max((cf.upper - hi).abs());
    }
    eprintln!("eqs. 4-15/4-16 vs LP: worst |difference| in DP/W = {worst:.2e} (40 cases)");
    assert!(worst < 1e-8, "{worst}");
    Ok(())
}

#[test]
fn general_closed_forms_equal_lp_and_printed_terms_can_be_wrong() -> Result<(), MechError> {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (r, b, load) = (0.1, 0.051, 40.0);
    let mut worst: f64 = 0.0;
    let (mut printed_low_wrong, mut printed_high_wrong, mut regime_cases) = (0, 0, 0);
    for _ in 0..60 {
        let t1 = 0.05 + 1.45 * rng.random::<f64>();
        let t2 = -t1 * rng.random::<f64>();
        let q = 6.0 * rng.random::<f64>();
        let cf = cras_bounds_general(q, t1, t2)?;
        let (lo, hi) = lp_bounds(r, b, load, q * r * load, t1, t2);
        worst = worst.max((cf.lower - lo).abs()).max((cf.upper - hi).abs());
        let printed = cras_bounds_as_printed(q, t1, t2);
        if q * t1.sin() > 1.0 {
            regime_cases += 1;
        } else {
            // In the regime q sin(theta1) <= 1 the printed forms are exact.
            assert!((printed.lower - lo).abs() < 1e-8 && (printed.upper - hi).abs() < 1e-8);
        }
        printed_low_wrong += usize::from((printed.lower - lo).abs() > 1e-6);
        printed_high_wrong += usize::from((printed.upper - hi).abs() > 1e-6);
        // Where the printed forms are off, the lower one errs low (still a
        // valid, looser bound) and the upper one errs high.
        assert!(printed.lower <= lo + 1e-8 && printed.upper >= hi - 1e-8);
    }
    eprintln!(
        "corrected 4-12/4-13 vs LP: worst |difference| = {worst:.2e}; printed forms off in \
         {printed_low_wrong} (lower) / {printed_high_wrong} (upper) of 60 cases, \
         {regime_cases} cases with q sin(theta1) > 1"
    );
    assert!(worst < 1e-8, "{worst}");
    assert!(
        printed_high_wrong > 0,
        "expected the printed 4-13 to fail in some q sin(theta1) > 1 cases"
    );
    Ok(())
}
