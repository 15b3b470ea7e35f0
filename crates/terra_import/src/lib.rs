//! # terra_import — real robot recordings into the terralearn log format
//!
//! Brief overview: reads a robot's recordings — CSV files, one per sensor
//! and run — as a TOML [`Mapping`] describes them (which file pattern, time
//! column and unit, value columns, unit conversions such as
//! `torque_nm = k_t · current_a`, and where the terrain annotation comes
//! from), and builds `terra_log` [`SensorLog`](terra_log::SensorLog)s of
//! format v2 (multi-channel vibration, per-wheel torque and speed, terrain
//! annotations). Everything downstream (`terralearn log info`, features,
//! experiments) then works on real data as on simulated logs. The format of
//! mappings is `docs/import.md`; `examples/mappings/borealtc.toml` maps the
//! BorealTC data set (LaRocque et al., IROS 2024).
//!
//! Entry points: [`Mapping::from_file`], [`discover_runs`], [`import_runs`]
//! (partial failures are reported per run, never fatal), [`import_run`].
//! **Invariant:** nothing here panics on any input file; errors name the
//! file and, for CSV content, the line. **Boundary:** writes logs only
//! through `terra_log`; knows no data set (data-set knowledge lives in
//! mapping files).
//!
//! ## Example
//! ```
//! use std::path::{Path, PathBuf};
//! use terra_import::{Mapping, import_runs};
//!
//! let dir = tempfile::tempdir()?;
//! let snow = dir.path().join("SNOW");
//! std::fs::create_dir(&snow)?;
//! let mut csv = String::from("time,az\n");
//! for k in 0..300 { csv += &format!("{},{}\n", k as f64 * 0.01, 9.81 + (k as f64).sin()); }
//! std::fs::write(snow.join("imu_00.csv"), csv)?;
//! let mapping = Mapping::from_toml(r#"
//!     label = { from = "folder" }
//!     [dataset]
//!     name = "demo"
//!     [rover]
//!     name = "demo robot"
//!     wheel_radius_m = 0.165
//!     wheel_width_m = 0.1
//!     wheelbase_m = 0.5
//!     track_m = 0.55
//!     [[streams]]
//!     name = "imu"
//!     kind = "vibration_channels"
//!     file = "imu_{run}.csv"
//!     time_column = "time"
//!     channels = [{ name = "accel_z", column = "az", unit = "m/s^2" }]
//! "#, Path::new("demo.toml"))?;
//! let outcome = import_runs(&mapping, &[dir.path().to_owned()])?;
//! assert_eq!(outcome.runs.len(), 1);
//! let run = &outcome.runs[0];
//! assert_eq!(run.files.name, "snow_00");
//! assert_eq!(run.streams[0].rate_hz, 100.0);
//! assert_eq!(run.log.terrain_labels.as_ref().map(|l| l[0].terrain.as_str()), Some("snow"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod import;
mod mapping;
pub mod sample;

use std::path::PathBuf;

pub use import::{
    GAP_FACTOR, ImportOutcome, ImportedRun, RunFiles, SkippedRun, StreamReport, discover_runs,
    import_run, import_runs,
};
pub use mapping::{
    ChannelMapping, DatasetInfo, FilePattern, LabelSource, Mapping, RoverSpec, Scale,
    StreamMapping, seconds_per_time_unit,
};

/// What can go wrong importing recordings. Every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The mapping file is not valid TOML or breaks a rule.
    #[error("{}: {message}", path.display())]
    Mapping {
        /// The mapping file.
        path: PathBuf,
        /// The problem.
        message: String,
    },
    /// A CSV file's content is malformed.
    #[error("{}:{line}: {message}", path.display())]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line (0 when unknown).
        line: u64,
        /// The problem.
        message: String,
    },
    /// An input file or folder is missing or unusable.
    #[error("{}: {message}", path.display())]
    Input {
        /// The file or folder.
        path: PathBuf,
        /// The problem.
        message: String,
    },
    /// Reading a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The imported log breaks a rule of the log format.
    #[error(transparent)]
    Log(#[from] terra_log::LogError),
}

impl ImportError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        ImportError::Io {
            path: path.to_owned(),
            source,
        }
    }

    /// The file the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            ImportError::Mapping { path, .. }
            | ImportError::Csv { path, .. }
            | ImportError::Input { path, .. }
            | ImportError::Io { path, .. } => path,
            ImportError::Log(e) => e.path(),
        }
    }
}

/// Result with [`ImportError`].
pub type Result<T, E = ImportError> = std::result::Result<T, E>;
