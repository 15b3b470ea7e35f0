//! Property tests of the forward models (STYLE.md 2.6: "drawbar pull is
//! monotone in cohesion").

use proptest::prelude::*;
use terra_mech::{
    BekkerModel, BekkerParams, MechError, RearAngleRule, TABLE_4_2_BOX, TORTOISE_WHEEL,
    TruthWheelModel, bekker::forces_at_angles, wheel_state,
};

fn params_in_box() -> impl Strategy<Value = BekkerParams> {
    proptest::array::uniform7(0.0..=1.0f64).prop_map(|t| TABLE_4_2_BOX.lerp(&t))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// At fixed contact angles, DP (eq. 4-3) increases with cohesion for
    /// every driving slip: dDP/dc = r b int (1 - exp(-j/K)) cos(theta) >= 0.
    #[test]
    fn drawbar_pull_monotone_in_cohesion_at_fixed_angles(
        p in params_in_box(), slip in 0.0..=1.0f64, theta1 in 0.01..1.4f64, f in 0.0..=1.0f64,
        dc in 1.0..20e3f64,
    ) {
        let lo = forces_at_angles(&p, &TORTOISE_WHEEL, slip, theta1, -f * theta1).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mut q = p;
        q.cohesion_pa += dc;
        let hi = forces_at_angles(&q, &TORTOISE_WHEEL, slip, theta1, -f * theta1).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(hi.drawbar_pull_n >= lo.drawbar_pull_n - 1e-12 * lo.drawbar_pull_n.abs());
        prop_assert!(hi.torque_nm >= lo.torque_nm);
    }

    /// At equilibrium under a fixed load, a more cohesive soil gives a
    /// larger drawbar pull (the wheel sinks no deeper and shears more).
    #[test]
    fn drawbar_pull_monotone_in_cohesion_at_equilibrium(
        p in params_in_box(), slip in 0.05..=1.0f64, load in 10.0..80.0f64, f in 0.0..=1.0f64,
        dc in 100.0..20e3f64,
    ) {
        let m = |c: f64| BekkerModel { params: BekkerParams { cohesion_pa: c, ..p }, rear_angle: RearAngleRule::Ratio(f) };
        let lo = wheel_state(&m(p.cohesion_pa), &TORTOISE_WHEEL, load, slip);
        let hi = wheel_state(&m(p.cohesion_pa + dc), &TORTOISE_WHEEL, load, slip);
        if let (Ok(lo), Ok(hi)) = (lo, hi) {
            prop_assert!(hi.drawbar_pull_n >= lo.drawbar_pull_n, "DP {} -> {}", lo.drawbar_pull_n, hi.drawbar_pull_n);
        }
    }

    /// The equilibrium solver never panics, for parameters far outside the
    /// box too, and when it succeeds the load balance holds.
    #[test]
    fn equilibrium_never_panics_and_balances_load(
        k in 1e2..1e8f64, n in 0.1..2.5f64, c1 in 0.0..1.0f64, c2 in 0.0..1.0f64,
        c in 0.0..1e5f64, phi in 0.0..1.5f64, kk in 1e-4..0.2f64,
        load in 1e-3..1e4f64, slip in -1.0..=1.0f64,
    ) {
        let p = BekkerParams { k_pa_per_m_n: k, n, c1, c2, cohesion_pa: c, friction_angle_rad: phi, shear_modulus_m: kk };
        for model in [&BekkerModel::new(p) as &dyn terra_mech::WheelTerrainModel, &TruthWheelModel::soil(p)] {
            match model.wheel_state(&TORTOISE_WHEEL, load, slip) {
                Ok(s) => {
                    prop_assert!((s.load_n - load).abs() <= 1e-8 * load, "{} vs {load}", s.load_n);
                    prop_assert!(s.sinkage_m >= 0.0 && s.sinkage_m <= TORTOISE_WHEEL.radius_m);
                    prop_assert!(s.torque_nm.is_finite() && s.drawbar_pull_n.is_finite());
                }
                Err(MechError::LoadExceedsBearingCapacity { .. }) => {}
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
        }
    }
}

/// Public types can cross threads (the learner may compute bounds on a
/// worker thread).
#[test]
fn public_types_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<terra_mech::WheelGeometry>();
    check::<terra_mech::BekkerParams>();
    check::<terra_mech::BekkerModel>();
    check::<terra_mech::TruthWheelModel>();
    check::<terra_mech::WheelState>();
    check::<terra_mech::MechError>();
    check::<terra_mech::BoundsConfig>();
    check::<terra_mech::BoundsOutcome>();
    check::<terra_mech::AbsoluteSinkageMeasurement>();
    check::<terra_mech::RelativeSinkageMeasurement>();
}
