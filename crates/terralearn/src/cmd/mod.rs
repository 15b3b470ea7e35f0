//! One module per subcommand.

pub mod experiment;
pub mod features;
pub mod import;
pub mod log;
pub mod mech;
pub mod run;
pub mod simulate;
pub mod stereo;
pub mod svm;
pub mod view;

/// `--distance-m D`: a positive, finite number of metres.
pub(crate) fn check_distance(distance_m: Option<f64>) -> anyhow::Result<()> {
    if let Some(d) = distance_m
        && !(d.is_finite() && d > 0.0)
    {
        anyhow::bail!("--distance-m {d}: must be a positive number of metres");
    }
    Ok(())
}
