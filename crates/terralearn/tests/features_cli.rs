//! `terralearn features` on plain files.

mod common;

use ndarray::{Array1, Array2};
use ndarray_npy::{read_npy, write_npy};

#[test]
fn vibration_features_from_npy_rows_and_continuous_signal() -> Result<(), Box<dyn std::error::Error>>
{
    let dir = tempfile::tempdir()?;
    let rows = Array2::from_shape_fn((3, 44_100), |(r, k)| {
        (((k * 7919 + r * 31) % 997) as f64 / 498.5 - 1.0) * 0.1
    });
    let rows_path = dir.path().join("segments.npy");
    write_npy(&rows_path, &rows)?;
    let out_path = dir.path().join("features.npy");
    let status = common::features("vibration", &rows_path, &out_path, &[])?.status;
    assert!(status.success());
    let features: Array2<f64> = read_npy(&out_path)?;
    assert_eq!(features.dim(), (3, 558));
    assert!(features.iter().all(|v| v.is_finite()));

    // The same samples as one continuous 1-D signal give the same features.
    let signal: Array1<f64> = rows.iter().copied().collect();
    let signal_path = dir.path().join("signal.npy");
    write_npy(&signal_path, &signal)?;
    let out2 = dir.path().join("features2.npy");
    let status = common::features("vibration", &signal_path, &out2, &[])?.status;
    assert!(status.success());
    let features2: Array2<f64> = read_npy(&out2)?;
    assert_eq!(features, features2);
    Ok(())
}

#[test]
fn torque_features_and_bad_input() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let series = Array2::from_shape_fn((270, 2), |(i, c)| {
        if c == 0 {
            i as f64 / 26.7
        } else {
            1.0 + (i % 5) as f64 * 0.1
        }
    });
    let series_path = dir.path().join("torque.npy");
    write_npy(&series_path, &series)?;
    let states = dir.path().join("states.csv");
    std::fs::write(
        &states,
        "t_start_s,t_end_s,behavior\n0.0,4.0,incremental_slip\n5.0,9.0,incremental_slip\n",
    )?;
    let out = dir.path().join("tf.npy");
    let status = common::features(
        "torque",
        &series_path,
        &out,
        &["--states".as_ref(), states.as_os_str()],
    )?
    .status;
    assert!(status.success());
    let f: Array2<f64> = read_npy(&out)?;
    assert_eq!(f.dim(), (2, 5));
    assert!(f[[0, 2]] >= f[[0, 0]] && f[[0, 0]] >= f[[0, 3]]);

    std::fs::write(&states, "start,end\n0,1\n")?;
    let output = common::features(
        "torque",
        &series_path,
        &out,
        &["--states".as_ref(), states.as_os_str()],
    )?;
    let stderr = common::failure_stderr(&output);
    assert!(
        stderr.contains("t_start_s") && stderr.contains("states.csv"),
        "{stderr}"
    );
    Ok(())
}
