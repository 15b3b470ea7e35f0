//! Issue 7 items 2-3: BAS and BRS bounds, infeasibility, and the guarantee
//! check — for measurements generated inside the Table 4-2 box, every
//! densely sampled terrain that reproduces the measurement must have its
//! DP/W inside the solver's bounds.
//!
//! Dense sampling uses the linearity of eqs. 4-2 to 4-4 in (k, c): for
//! each random draw of the other parameters (n, c1, c2, phi, K, theta2
//! ratio) the two measured equations are solved exactly for (k, c), and
//! the draw is kept if (k, c) lie in the box. Every kept sample reproduces
//! the measured W and T to round-off, so the enclosure tolerance can be
//! tiny. Only the public API is used.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terra_mech::bounds::{
    BoundsConfig, BoundsOutcome, RelativeSinkageMeasurement, SlipMeasurement, bas_bounds,
    brs_bounds,
};
use terra_mech::cras::{AbsoluteSinkageMeasurement, cras_bounds};
use terra_mech::{
    BekkerModel, BekkerParams, MechError, RearAngleRule, TABLE_4_2_BOX, TESTBED_WHEEL,
    TORTOISE_WHEEL, WheelGeometry, bekker::forces_at_angles, wheel_state,
};

fn random_unit7(rng: &mut ChaCha8Rng) -> [f64; 7] {
    std::array::from_fn(|_| rng.random::<f64>())
}

/// A measurement of a random in-box terrain at `slip`.
struct Generated {
    params: BekkerParams,
    rear_ratio: f64,
    load_n: f64,
    true_dpw: f64,
    measurement: AbsoluteSinkageMeasurement,
}

fn generate(
    rng: &mut ChaCha8Rng,
    slip: f64,
    wheel: &WheelGeometry,
) -> Result<Generated, MechError> {
    let params = TABLE_4_2_BOX.lerp(&random_unit7(rng));
    let rear_ratio = rng.random::<f64>();
    let load_n = 15.0 + 60.0 * rng.random::<f64>();
    let model = BekkerModel {
        params,
        rear_angle: RearAngleRule::Ratio(rear_ratio),
    };
    let s = wheel_state(&model, wheel, load_n, slip)?;
    Ok(Generated {
        params,
        rear_ratio,
        load_n,
        true_dpw: s.dp_per_w(),
        measurement: AbsoluteSinkageMeasurement {
            torque_nm: s.torque_nm,
            load_n,
            sinkage_m: s.sinkage_m,
            slip,
        },
    })
}

/// Solve W(k, c) = W_m, T(k, c) = T_m for (k, c) at fixed other
/// parameters and angles; returns (k, c, DP/W) if (k, c) is in the box.
fn eliminate(
    p: BekkerParams,
    wheel: &WheelGeometry,
    slip: f64,
    theta1: f64,
    theta2: f64,
    load_n: f64,
    torque_nm: f64,
) -> Result<Option<(f64, f64, f64)>, MechError> {
    let (lo, hi) = (TABLE_4_2_BOX.lower, TABLE_4_2_BOX.upper);
    Ok(
        eliminate_unboxed(p, wheel, slip, theta1, theta2, load_n, torque_nm)?.filter(
            |&(k, c, _)| {
                (lo.k_pa_per_m_n..=hi.k_pa_per_m_n).contains(&k)
                    && (lo.cohesion_pa..=hi.cohesion_pa).contains(&c)
            },
        ),
    )
}

#[test]
fn bas_bounds_enclose_every_matching_sample() -> Result<(), MechError> {
    bas_guarantee(70, 6, 8000)
}

/// The bigger version: 40 measurements at slips 0.33 / 0.5 / 0.67, 40 000
/// samples each (about a minute in release mode).
#[test]
#[ignore = "slow; run with --ignored --release"]
fn bas_guarantee_large() -> Result<(), MechError> {
    bas_guarantee(700, 40, 40_000)
}

fn bas_guarantee(
    seed: u64,
    measurement_count: usize,
    samples_per_measurement: usize,
) -> Result<(), MechError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let config = BoundsConfig::default();
    let (mut kept_total, mut measurements) = (0usize, 0usize);
    for case in 0..measurement_count {
        let slip = [0.5, 0.33, 0.67][case % 3];
        // Odd cases use the testbed's 4.8 cm wheel (4.3.1).
        let wheel = if case % 2 == 0 {
            TORTOISE_WHEEL
        } else {
            TESTBED_WHEEL
        };
        let g = generate(&mut rng, slip, &wheel)?;
        let m = g.measurement;
        let outcome = bas_bounds(&m, &wheel, &config)?;
        let BoundsOutcome::Bounded(b) = outcome else {
            panic!(
                "in-box terrain {:?} (f = {}) reported infeasible: {outcome:?}",
                g.params, g.rear_ratio
            );
        };
        let (lo, hi) = (b.lower.dp_per_w, b.upper.dp_per_w);
        assert!(
            lo <= g.true_dpw + 1e-6 && g.true_dpw <= hi + 1e-6,
            "truth {} outside [{lo}, {hi}]",
            g.true_dpw
        );
        let cras = cras_bounds(&m, &wheel)?;
        assert!(
            cras.lower <= lo + 1e-6 && hi <= cras.upper + 1e-6,
            "BAS must lie inside CRAS"
        );
        let theta1 = wheel.theta1_from_sinkage(m.sinkage_m)?;
        let mut kept = 0;
        let (mut smin, mut smax) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..samples_per_measurement {
            let p = TABLE_4_2_BOX.lerp(&random_unit7(&mut rng));
            let theta2 = -rng.random::<f64>() * theta1;
            if let Some((_, _, dpw)) =
                eliminate(p, &wheel, m.slip, theta1, theta2, g.load_n, m.torque_nm)?
            {
                kept += 1;
                smin = smin.min(dpw);
                smax = smax.max(dpw);
                assert!(
                    dpw >= lo - 1e-6 && dpw <= hi + 1e-6,
                    "sample DP/W {dpw} outside BAS bounds [{lo}, {hi}] for {:?}",
                    g.params
                );
            }
        }
        eprintln!(
            "BAS: truth {:.4} in [{lo:.4}, {hi:.4}]; {kept}/{samples_per_measurement} samples match, \
             their DP/W span [{smin:.4}, {smax:.4}]",
            g.true_dpw
        );
        kept_total += kept;
        measurements += 1;
    }
    eprintln!(
        "BAS guarantee: {kept_total} matching samples over {measurements} measurements, all enclosed"
    );
    assert!(
        kept_total > 100,
        "too few matching samples ({kept_total}) for a meaningful check"
    );
    Ok(())
}

/// BRS sample: given all parameters but (k, c), theta1 at slip 1 and the
/// rear ratio at slip 2, find those three so that all five equalities of
/// eq. 4-17 hold: (k, c) by elimination on slip 1, (theta1_a, f_b) by a 2-D
/// Newton iteration on the slip-2 load and torque residuals; theta1_b
/// follows from z_rel. Returns DP/W at slip 2 if it converged inside the box.
#[allow(clippy::too_many_arguments)]
fn brs_sample(
    p: BekkerParams,
    fa: f64,
    mut t1a: f64,
    mut fb: f64,
    m: &RelativeSinkageMeasurement,
    wheel: &WheelGeometry,
) -> Result<Option<f64>, MechError> {
    let r = wheel.radius_m;
    let load = m.second.load_n;
    // Residuals (scaled) and DP/W at slip 2; None if the point is outside the domain.
    // (scaled slip-2 residuals, DP/W at slip 2, k, c)
    type Point = ([f64; 2], f64, f64, f64);
    let eval = |t1a: f64, fb: f64| -> Result<Option<Point>, MechError> {
        if !(1e-4..1.5).contains(&t1a) || !(0.0..=1.0).contains(&fb) {
            return Ok(None);
        }
        let cos_b = t1a.cos() - m.relative_sinkage_m / r;
        if !(0.0..=1.0).contains(&cos_b) {
            return Ok(None);
        }
        let t1b = cos_b.acos();
        let Some((k, c, _)) = eliminate_unboxed(
            p,
            wheel,
            m.first.slip,
            t1a,
            -fa * t1a,
            m.first.load_n,
            m.first.torque_nm,
        )?
        else {
            return Ok(None);
        };
        if k <= 0.0 || c < -1e9 {
            return Ok(None);
        }
        let mut q = p;
        q.k_pa_per_m_n = k;
        q.cohesion_pa = c.max(0.0);
        let f2 = forces_at_angles(&q, wheel, m.second.slip, t1b, -fb * t1b)?;
        let res = [
            (f2.load_n - load) / load,
            (f2.torque_nm - m.second.torque_nm) / (r * load),
        ];
        Ok(Some((res, f2.drawbar_pull_n / load, k, c)))
    };
    for _ in 0..25 {
        let Some((res, dpw, k, c)) = eval(t1a, fb)? else {
            return Ok(None);
        };
        if res[0].abs() < 1e-11 && res[1].abs() < 1e-11 {
            let (lo, hi) = (TABLE_4_2_BOX.lower, TABLE_4_2_BOX.upper);
            let inside = (lo.k_pa_per_m_n..=hi.k_pa_per_m_n).contains(&k)
                && (lo.cohesion_pa..=hi.cohesion_pa).contains(&c);
            return Ok(inside.then_some(dpw));
        }
        let h = 1e-7;
        let (Some((ra, ..)), Some((rb, ..))) = (eval(t1a + h, fb)?, eval(t1a, (fb + h).min(1.0))?)
        else {
            return Ok(None);
        };
        let hb = (fb + h).min(1.0) - fb;
        if hb == 0.0 {
            return Ok(None);
        }
        let j = [
            [(ra[0] - res[0]) / h, (rb[0] - res[0]) / hb],
            [(ra[1] - res[1]) / h, (rb[1] - res[1]) / hb],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det == 0.0 || !det.is_finite() {
            return Ok(None);
        }
        t1a -= (j[1][1] * res[0] - j[0][1] * res[1]) / det;
        fb -= (j[0][0] * res[1] - j[1][0] * res[0]) / det;
    }
    Ok(None)
}

/// [`eliminate`] without the box check (for Newton iterates).
fn eliminate_unboxed(
    mut p: BekkerParams,
    wheel: &WheelGeometry,
    slip: f64,
    theta1: f64,
    theta2: f64,
    load_n: f64,
    torque_nm: f64,
) -> Result<Option<(f64, f64, f64)>, MechError> {
    p.k_pa_per_m_n = 1.0;
    p.cohesion_pa = 0.0;
    let a = forces_at_angles(&p, wheel, slip, theta1, theta2)?;
    p.cohesion_pa = 1.0e3;
    let ac = forces_at_angles(&p, wheel, slip, theta1, theta2)?;
    let (lk, tk, dk) = (a.load_n, a.torque_nm, a.drawbar_pull_n);
    let (lc, tc, dc) = (
        (ac.load_n - a.load_n) / 1.0e3,
        (ac.torque_nm - a.torque_nm) / 1.0e3,
        (ac.drawbar_pull_n - a.drawbar_pull_n) / 1.0e3,
    );
    let det = lk * tc - lc * tk;
    if det == 0.0 || !det.is_finite() {
        return Ok(None);
    }
    let k = (load_n * tc - lc * torque_nm) / det;
    let c = (lk * torque_nm - tk * load_n) / det;
    Ok(Some((k, c, (dk * k + dc * c) / load_n)))
}

#[test]
fn brs_bounds_enclose_every_matching_sample() -> Result<(), MechError> {
    brs_guarantee(71, 3, 1500)
}

/// The bigger version: 20 measurements, 6000 Newton-polished samples each.
#[test]
#[ignore = "slow; run with --ignored --release"]
fn brs_guarantee_large() -> Result<(), MechError> {
    brs_guarantee(710, 20, 6000)
}

fn brs_guarantee(seed: u64, measurement_count: usize, samples: usize) -> Result<(), MechError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let config = BoundsConfig::default();
    let wheel = TORTOISE_WHEEL;
    let mut kept_total = 0usize;
    for _ in 0..measurement_count {
        let params = TABLE_4_2_BOX.lerp(&random_unit7(&mut rng));
        let rear_ratio = rng.random::<f64>();
        let load_n = 15.0 + 60.0 * rng.random::<f64>();
        let model = BekkerModel {
            params,
            rear_angle: RearAngleRule::Ratio(rear_ratio),
        };
        let (i1, i2) = (0.2, 0.5);
        let s1 = wheel_state(&model, &wheel, load_n, i1)?;
        let s2 = wheel_state(&model, &wheel, load_n, i2)?;
        let m = RelativeSinkageMeasurement {
            first: SlipMeasurement {
                slip: i1,
                torque_nm: s1.torque_nm,
                load_n,
            },
            second: SlipMeasurement {
                slip: i2,
                torque_nm: s2.torque_nm,
                load_n,
            },
            relative_sinkage_m: s2.sinkage_m - s1.sinkage_m,
        };
        let BoundsOutcome::Bounded(b) = brs_bounds(&m, &wheel, &config)? else {
            panic!("in-box terrain reported infeasible by BRS");
        };
        let (lo, hi) = (b.lower.dp_per_w, b.upper.dp_per_w);
        assert!(lo <= s2.dp_per_w() + 1e-6 && s2.dp_per_w() <= hi + 1e-6);
        let mut kept = 0;
        let (mut smin, mut smax) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..samples {
            let p = TABLE_4_2_BOX.lerp(&random_unit7(&mut rng));
            let t1a = s1.theta1_rad * (0.5 + rng.random::<f64>());
            let (fa, fb) = (rng.random::<f64>(), rng.random::<f64>());
            if let Some(dpw) = brs_sample(p, fa, t1a, fb, &m, &wheel)? {
                kept += 1;
                smin = smin.min(dpw);
                smax = smax.max(dpw);
                assert!(
                    dpw >= lo - 1e-6 && dpw <= hi + 1e-6,
                    "BRS sample {dpw} outside [{lo}, {hi}]"
                );
            }
        }
        eprintln!(
            "BRS: truth {:.4} in [{lo:.4}, {hi:.4}]; {kept}/{samples} samples match exactly, \
             their DP/W span [{smin:.4}, {smax:.4}]",
            s2.dp_per_w()
        );
        kept_total += kept;
    }
    eprintln!("BRS guarantee: {kept_total} matching samples, all enclosed");
    assert!(kept_total > 50, "too few matching samples ({kept_total})");
    Ok(())
}

#[test]
fn impossible_measurements_are_reported_infeasible() -> Result<(), MechError> {
    let config = BoundsConfig::default();
    // Torque far beyond what any in-box terrain can produce at this sinkage.
    let m = AbsoluteSinkageMeasurement {
        torque_nm: 500.0,
        load_n: 30.0,
        sinkage_m: 0.005,
        slip: 0.5,
    };
    let out = bas_bounds(&m, &TORTOISE_WHEEL, &config)?;
    assert!(
        matches!(out, BoundsOutcome::NoMatchingTerrain(_)),
        "{out:?}"
    );
    // Zero sinkage (rigid rock): no contact arc, so no Bekker terrain carries the load.
    let m = AbsoluteSinkageMeasurement {
        torque_nm: 2.0,
        load_n: 30.0,
        sinkage_m: 0.0,
        slip: 0.5,
    };
    assert!(!bas_bounds(&m, &TORTOISE_WHEEL, &config)?.is_feasible());
    // BRS: torques that would need a soil far outside the box.
    let rm = RelativeSinkageMeasurement {
        first: SlipMeasurement {
            slip: 0.2,
            torque_nm: 300.0,
            load_n: 30.0,
        },
        second: SlipMeasurement {
            slip: 0.5,
            torque_nm: 0.01,
            load_n: 30.0,
        },
        relative_sinkage_m: 0.002,
    };
    assert!(!brs_bounds(&rm, &TORTOISE_WHEEL, &config)?.is_feasible());
    Ok(())
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let config = BoundsConfig::default();
    let ok = AbsoluteSinkageMeasurement {
        torque_nm: 1.0,
        load_n: 30.0,
        sinkage_m: 0.01,
        slip: 0.5,
    };
    for bad in [
        AbsoluteSinkageMeasurement { load_n: -1.0, ..ok },
        AbsoluteSinkageMeasurement { load_n: 0.0, ..ok },
        AbsoluteSinkageMeasurement {
            sinkage_m: 0.2,
            ..ok
        },
        AbsoluteSinkageMeasurement {
            torque_nm: f64::NAN,
            ..ok
        },
        AbsoluteSinkageMeasurement { slip: 2.0, ..ok },
    ] {
        assert!(
            bas_bounds(&bad, &TORTOISE_WHEEL, &config).is_err(),
            "{bad:?}"
        );
    }
    let few = BoundsConfig {
        starts: 3,
        ..config
    };
    assert!(matches!(
        bas_bounds(&ok, &TORTOISE_WHEEL, &few),
        Err(MechError::InvalidParameter { .. })
    ));
}

#[test]
fn bounds_are_deterministic_for_a_seed() -> Result<(), MechError> {
    let m = AbsoluteSinkageMeasurement {
        torque_nm: 1.2,
        load_n: 30.0,
        sinkage_m: 0.008,
        slip: 0.5,
    };
    let a = bas_bounds(&m, &TORTOISE_WHEEL, &BoundsConfig::default())?;
    let b = bas_bounds(&m, &TORTOISE_WHEEL, &BoundsConfig::default())?;
    assert_eq!(a, b);
    Ok(())
}

/// The guarantee check in its literal form: sample the whole 8-D BAS box
/// (seven terrain parameters and the rear angle) uniformly, keep samples
/// whose load and torque are within `tol` of the measurement, and require
/// their DP/W to lie within the bounds widened by what a `tol` mismatch
/// can shift DP/W (about tol times T/(rW) + DP/W + 1).
#[test]
fn bas_bounds_enclose_tolerance_matched_box_samples() -> Result<(), MechError> {
    let mut rng = ChaCha8Rng::seed_from_u64(72);
    let config = BoundsConfig::default();
    let wheel = TORTOISE_WHEEL;
    let tol = 0.02;
    let samples = 150_000;
    let (mut kept_total, mut beyond_exact) = (0usize, 0usize);
    for _ in 0..3 {
        let g = generate(&mut rng, 0.5, &wheel)?;
        let m = g.measurement;
        let BoundsOutcome::Bounded(b) = bas_bounds(&m, &wheel, &config)? else {
            panic!("in-box terrain reported infeasible");
        };
        let (lo, hi) = (b.lower.dp_per_w, b.upper.dp_per_w);
        let theta1 = wheel.theta1_from_sinkage(m.sinkage_m)?;
        let q = m.torque_nm / (wheel.radius_m * m.load_n);
        let mut kept = 0;
        for _ in 0..samples {
            let p = TABLE_4_2_BOX.lerp(&random_unit7(&mut rng));
            let theta2 = -rng.random::<f64>() * theta1;
            let f = forces_at_angles(&p, &wheel, m.slip, theta1, theta2)?;
            if (f.load_n - m.load_n).abs() > tol * m.load_n
                || (f.torque_nm - m.torque_nm).abs() > tol * m.torque_nm
            {
                continue;
            }
            kept += 1;
            let dpw = f.drawbar_pull_n / m.load_n;
            let slack = 2.0 * tol * (1.0 + q + dpw.abs());
            assert!(
                dpw >= lo - slack && dpw <= hi + slack,
                "sample {dpw} outside [{lo}, {hi}] +- {slack}"
            );
            beyond_exact += usize::from(dpw < lo || dpw > hi);
        }
        eprintln!(
            "BAS (tolerance {tol}): truth {:.4} in [{lo:.4}, {hi:.4}]; {kept}/{samples} box samples match",
            g.true_dpw
        );
        kept_total += kept;
    }
    eprintln!(
        "BAS tolerance-matched box samples: {kept_total} kept, {beyond_exact} beyond the exact bounds (within slack)"
    );
    assert!(kept_total > 50, "too few matching samples ({kept_total})");
    Ok(())
}
