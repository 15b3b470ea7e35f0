//! The forward model against an independent adaptive-quadrature reference
//! (issue 2 item 3: accurate to 1e-6 relative).

mod common;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terra_mech::{
    BekkerModel, BekkerParams, MechError, RearAngleRule, TABLE_4_2_BOX, TESTBED_WHEEL,
    TORTOISE_WHEEL, bekker::forces_at_angles, wheel_state,
};

fn random_params(rng: &mut ChaCha8Rng) -> BekkerParams {
    let t: [f64; 7] = std::array::from_fn(|_| rng.random::<f64>());
    TABLE_4_2_BOX.lerp(&t)
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

#[test]
fn forces_at_angles_match_adaptive_quadrature() -> Result<(), MechError> {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let p = random_params(&mut rng);
        let slip = rng.random::<f64>();
        let theta1 = 0.02 + 1.4 * rng.random::<f64>();
        let theta2 = -theta1 * rng.random::<f64>();
        let f = forces_at_angles(&p, &TORTOISE_WHEEL, slip, theta1, theta2)?;
        let (w, dp, t) = common::reference_forces(&p, &TORTOISE_WHEEL, slip, theta1, theta2);
        // DP can cross zero: measure it relative to the load scale.
        let e = rel(f.load_n, w, w.abs())
            .max(rel(f.torque_nm, t, t.abs()))
            .max(rel(f.drawbar_pull_n, dp, dp.abs().max(0.01 * w.abs())));
        worst = worst.max(e);
    }
    eprintln!("forces_at_angles worst relative error vs adaptive GK: {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
    Ok(())
}

#[test]
fn equilibrium_matches_reference() -> Result<(), MechError> {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for case in 0..24 {
        let p = random_params(&mut rng);
        let slip = rng.random::<f64>();
        let load = 10.0 + 80.0 * rng.random::<f64>();
        let (rule, factor) = match case % 3 {
            0 => (RearAngleRule::Mirror, -1.0),
            1 => (RearAngleRule::Zero, 0.0),
            _ => (RearAngleRule::Ratio(0.5), -0.5),
        };
        let wheel = if case % 2 == 0 {
            TORTOISE_WHEEL
        } else {
            TESTBED_WHEEL
        };
        let model = BekkerModel {
            params: p,
            rear_angle: rule,
        };
        let s = wheel_state(&model, &wheel, load, slip)?;
        let Some((t1, w, dp, t)) = common::reference_equilibrium(
            &p,
            &wheel,
            load,
            slip,
            factor,
            (0.98 * s.theta1_rad, 1.02 * s.theta1_rad),
        ) else {
            panic!("reference found no equilibrium for {p:?}");
        };
        let z_ref = wheel.radius_m * (1.0 - t1.cos());
        let e = rel(s.torque_nm, t, t.abs())
            .max(rel(s.drawbar_pull_n, dp, dp.abs().max(0.01 * w)))
            .max(rel(s.sinkage_m, z_ref, z_ref))
            .max(rel(s.theta1_rad, t1, t1))
            .max(rel(s.load_n, load, load));
        worst = worst.max(e);
        checked += 1;
    }
    eprintln!(
        "equilibrium worst relative error (T, DP, z, theta1) over {checked} cases: {worst:.2e}"
    );
    assert!(worst < 1e-6, "{worst}");
    Ok(())
}

#[test]
fn overload_is_an_error_not_a_panic() {
    let mut p = TABLE_4_2_BOX.lower;
    p.k_pa_per_m_n = 2.0e3;
    let r = wheel_state(&BekkerModel::new(p), &TORTOISE_WHEEL, 5000.0, 0.5);
    assert!(
        matches!(r, Err(MechError::LoadExceedsBearingCapacity { .. })),
        "{r:?}"
    );
}

#[test]
fn bad_inputs_are_errors() {
    let m = BekkerModel::new(TABLE_4_2_BOX.centre());
    assert!(matches!(
        wheel_state(&m, &TORTOISE_WHEEL, 0.0, 0.5),
        Err(MechError::NonPositiveLoad { .. })
    ));
    assert!(matches!(
        wheel_state(&m, &TORTOISE_WHEEL, -3.0, 0.5),
        Err(MechError::NonPositiveLoad { .. })
    ));
    assert!(matches!(
        wheel_state(&m, &TORTOISE_WHEEL, f64::NAN, 0.5),
        Err(MechError::NonFinite { .. })
    ));
    assert!(matches!(
        wheel_state(&m, &TORTOISE_WHEEL, 30.0, 1.5),
        Err(MechError::SlipOutOfRange { .. })
    ));
    assert!(matches!(
        wheel_state(&m, &TORTOISE_WHEEL, 30.0, f64::NAN),
        Err(MechError::NonFinite { .. })
    ));
    let mut bad = TABLE_4_2_BOX.centre();
    bad.friction_angle_rad = 30.0; // degrees by mistake
    assert!(matches!(
        wheel_state(&BekkerModel::new(bad), &TORTOISE_WHEEL, 30.0, 0.5),
        Err(MechError::InvalidParameter {
            name: "friction_angle_rad",
            ..
        })
    ));
}

#[test]
fn zero_and_negative_slip_are_handled() -> Result<(), MechError> {
    let m = BekkerModel::new(TABLE_4_2_BOX.centre());
    let zero = wheel_state(&m, &TORTOISE_WHEEL, 30.0, 0.0)?;
    let brake = wheel_state(&m, &TORTOISE_WHEEL, 30.0, -0.3)?;
    let drive = wheel_state(&m, &TORTOISE_WHEEL, 30.0, 0.3)?;
    assert!(zero.torque_nm >= 0.0);
    assert!(brake.torque_nm < zero.torque_nm && zero.torque_nm < drive.torque_nm);
    assert!(
        brake.drawbar_pull_n < zero.drawbar_pull_n && zero.drawbar_pull_n < drive.drawbar_pull_n
    );
    Ok(())
}
