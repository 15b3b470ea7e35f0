//! A small mapping and CSV recordings that follow it, for tests (this
//! crate's and the corruption harness's, crates/terra_fuzz).

/// A mapping of two streams: IMU accelerations (`imu_{run}.csv`, time in
/// s) and a motor current scaled to torque by `k_t` (`pro_{run}.csv`, time
/// in ms); terrain from the folder name.
///
/// ```
/// let m = terra_import::Mapping::from_toml(terra_import::sample::MAPPING, "m.toml".as_ref())?;
/// assert_eq!(m.streams.len(), 2);
/// # Ok::<(), terra_import::ImportError>(())
/// ```
pub const MAPPING: &str = r#"label = { from = "folder" }
[dataset]
name = "test"
[rover]
name = "test robot"
wheel_radius_m = 0.165
wheel_width_m = 0.1
wheelbase_m = 0.5
track_m = 0.55
mass_kg = 40.0
[parameters]
k_t = 2.0
[[streams]]
name = "imu"
kind = "vibration_channels"
file = "imu_{run}.csv"
time_column = "time"
channels = [
  { name = "accel_x", column = "ax", unit = "m/s^2" },
  { name = "accel_z", column = "az", unit = "m/s^2" },
]
[[streams]]
name = "motor"
kind = "wheel_torque"
file = "pro_{run}.csv"
time_column = "t_ms"
time_unit = "ms"
channels = [{ name = "left", column = "curL", unit = "N m", scale = "k_t" }]
"#;

/// An IMU file of [`MAPPING`]: `rows` samples `dt` s apart.
pub fn imu_csv(rows: usize, dt: f64) -> String {
    let mut s = String::from("time,ax,az\n");
    for k in 0..rows {
        s += &format!("{},{},{}\n", k as f64 * dt, (k as f64).sin(), 9.8);
    }
    s
}

/// A motor file of [`MAPPING`]: `rows` samples 100 ms apart, 1.5 A.
pub fn pro_csv(rows: usize) -> String {
    let mut s = String::from("t_ms,curL\n");
    for k in 0..rows {
        s += &format!("{},{}\n", k as f64 * 100.0, 1.5);
    }
    s
}
