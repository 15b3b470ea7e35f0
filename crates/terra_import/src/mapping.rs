//! The import mapping: a TOML file that says which CSV file and column is
//! which stream and channel of a terralearn log (docs/import.md).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use terra_log::{RoverGeometry, StreamKind};

use crate::{ImportError, Result};

/// A parsed and checked import mapping.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mapping {
    /// What the recordings are.
    pub dataset: DatasetInfo,
    /// The robot's geometry, written to every log's manifest.
    pub rover: RoverSpec,
    /// Where the terrain annotation of a run comes from.
    #[serde(default)]
    pub label: LabelSource,
    /// Named numbers that channel `scale`s may refer to (e.g. a motor's
    /// torque constant).
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    /// One entry per log stream.
    pub streams: Vec<StreamMapping>,
}

/// `[dataset]`: name and provenance.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetInfo {
    /// Short name (used in log names and manifests), e.g. `"borealtc"`.
    pub name: String,
    /// Citation / licence / where to get it; copied into each manifest's notes.
    #[serde(default)]
    pub source: String,
}

/// `[rover]`: the robot's geometry, in SI units (see `terra_log::RoverGeometry`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoverSpec {
    /// Vehicle name.
    pub name: String,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
    /// Wheel width, m.
    pub wheel_width_m: f64,
    /// Grousers per wheel (0 for a tyre).
    #[serde(default)]
    pub grouser_count: u32,
    /// Grouser height, m.
    #[serde(default)]
    pub grouser_height_m: f64,
    /// Front-to-rear axle distance, m.
    pub wheelbase_m: f64,
    /// Left-to-right wheel-centre distance, m.
    pub track_m: f64,
    /// Total mass, kg.
    #[serde(default)]
    pub mass_kg: Option<f64>,
}

impl RoverSpec {
    /// As the log format's geometry (static wheel loads from an even split
    /// of the weight when the mass is given).
    pub fn geometry(&self) -> RoverGeometry {
        RoverGeometry {
            name: self.name.clone(),
            wheel_radius_m: self.wheel_radius_m,
            wheel_width_m: self.wheel_width_m,
            grouser_count: self.grouser_count,
            grouser_height_m: self.grouser_height_m,
            wheelbase_m: Some(self.wheelbase_m),
            track_m: Some(self.track_m),
            mass_kg: self.mass_kg,
            static_wheel_load_n: self.mass_kg.map(|m| [m * 9.81 / 4.0; 4]),
        }
    }
}

/// `[label]`: the terrain annotation of each run.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
#[serde(tag = "from", rename_all = "snake_case", deny_unknown_fields)]
pub enum LabelSource {
    /// No annotation.
    #[default]
    None,
    /// The name of the folder holding the run's files, lower-cased
    /// (`SANDY_LOAM/imu_03.csv` → `sandy_loam` for the whole run).
    Folder,
    /// A text column of one stream's CSV: consecutive rows with the same
    /// value form one annotated interval.
    Column {
        /// The stream (its `name` in the mapping) whose file has the column.
        stream: String,
        /// The column.
        column: String,
    },
}

/// `[[streams]]`: one log stream from one CSV file per run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StreamMapping {
    /// A name for messages and `label.stream` (e.g. `"imu"`).
    pub name: String,
    /// The log stream: `vibration_channels`, `wheel_torque` or `wheel_speed`.
    pub kind: StreamKind,
    /// File name pattern with `{run}` where the run id stands, e.g.
    /// `"imu_{run}.csv"`.
    pub file: String,
    /// The time column.
    pub time_column: String,
    /// Unit of the time column: `s`, `ms`, `us` or `ns`.
    #[serde(default = "default_time_unit")]
    pub time_unit: String,
    /// Nominal rate, Hz; absent = measured from the median time step.
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// A run without this file is skipped (and reported) when `true`
    /// (default); when `false` the run is imported without the stream.
    #[serde(default = "default_true")]
    pub required: bool,
    /// Sensor description for the manifest (mounting, model, conversions).
    #[serde(default)]
    pub description: String,
    /// The channels, in log column order.
    pub channels: Vec<ChannelMapping>,
}

/// One channel: `value = scale · column + offset`, in `unit`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelMapping {
    /// Channel name in the log (e.g. `"accel_z"`, `"left"`).
    pub name: String,
    /// The CSV column.
    pub column: String,
    /// Unit of the value after conversion (`N m` for `wheel_torque`, `m/s`
    /// for `wheel_speed`).
    pub unit: String,
    /// A number or the name of a `[parameters]` entry; default 1.
    #[serde(default)]
    pub scale: Option<Scale>,
    /// Added after scaling; default 0.
    #[serde(default)]
    pub offset: f64,
}

/// A channel's scale: a number, or a named parameter.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Scale {
    /// A literal factor.
    Number(f64),
    /// The name of a `[parameters]` entry.
    Parameter(String),
}

fn default_time_unit() -> String {
    "s".to_owned()
}

fn default_true() -> bool {
    true
}

/// Seconds per unit of a time column.
pub fn seconds_per_time_unit(unit: &str) -> Option<f64> {
    match unit {
        "s" => Some(1.0),
        "ms" => Some(1e-3),
        "us" => Some(1e-6),
        "ns" => Some(1e-9),
        _ => None,
    }
}

/// The file name pattern split around `{run}`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FilePattern {
    /// Before `{run}`.
    pub prefix: String,
    /// After `{run}`.
    pub suffix: String,
}

impl FilePattern {
    /// The run id of a file name matching the pattern.
    pub fn run_of<'a>(&self, file_name: &'a str) -> Option<&'a str> {
        let id = file_name
            .strip_prefix(self.prefix.as_str())?
            .strip_suffix(self.suffix.as_str())?;
        (!id.is_empty()).then_some(id)
    }

    /// The file name of run `id`.
    pub fn file_of(&self, id: &str) -> String {
        format!("{}{id}{}", self.prefix, self.suffix)
    }
}

/// Largest `rover.mass_kg` accepted (1000 t): a larger one is a typo, and
/// 1e308 kg would make the static wheel loads infinite (found by the
/// issue 16 fuzzer: the error then pointed at the written manifest).
pub const MAX_MASS_KG: f64 = 1e6;

impl Mapping {
    /// Read and check a mapping file.
    ///
    /// # Errors
    /// [`ImportError::Mapping`] naming the file: unreadable, bad TOML (with
    /// line and column), or a rule below broken.
    pub fn from_file(path: &Path) -> Result<Mapping> {
        let text = std::fs::read_to_string(path).map_err(|e| ImportError::Io {
            path: path.to_owned(),
            source: e,
        })?;
        Mapping::from_toml(&text, path)
    }

    /// Parse and check mapping text; `path` names it in errors.
    ///
    /// # Errors
    /// As [`Mapping::from_file`].
    pub fn from_toml(text: &str, path: &Path) -> Result<Mapping> {
        let mapping: Mapping = toml::from_str(text).map_err(|e| ImportError::Mapping {
            path: path.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        mapping.check(path)?;
        Ok(mapping)
    }

    /// The resolved scale of a channel.
    pub fn scale_of(&self, c: &ChannelMapping) -> Option<f64> {
        match &c.scale {
            None => Some(1.0),
            Some(Scale::Number(v)) => Some(*v),
            Some(Scale::Parameter(name)) => self.parameters.get(name).copied(),
        }
    }

    /// The `{run}` pattern of a stream.
    pub fn pattern(&self, s: &StreamMapping) -> FilePattern {
        let (prefix, suffix) = s.file.split_once("{run}").unwrap_or((s.file.as_str(), ""));
        FilePattern {
            prefix: prefix.to_owned(),
            suffix: suffix.to_owned(),
        }
    }

    fn check(&self, path: &Path) -> Result<()> {
        let bad = |message: String| {
            Err(ImportError::Mapping {
                path: path.to_owned(),
                message,
            })
        };
        if self.dataset.name.is_empty() || self.dataset.name.contains(['/', '\\']) {
            return bad("dataset.name must be non-empty, without path separators".into());
        }
        let r = &self.rover;
        for (v, name) in [
            (r.wheel_radius_m, "wheel_radius_m"),
            (r.wheel_width_m, "wheel_width_m"),
            (r.wheelbase_m, "wheelbase_m"),
            (r.track_m, "track_m"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!(
                    "rover.{name} must be a positive length in m, got {v}"
                ));
            }
        }
        if !(r.grouser_height_m.is_finite() && r.grouser_height_m >= 0.0) {
            return bad("rover.grouser_height_m must be >= 0".into());
        }
        if r.mass_kg
            .is_some_and(|m| !(m.is_finite() && m > 0.0 && m <= MAX_MASS_KG))
        {
            return bad(format!(
                "rover.mass_kg must be positive and at most {MAX_MASS_KG} kg, got {}",
                r.mass_kg.unwrap_or_default()
            ));
        }
        for (name, v) in &self.parameters {
            if !v.is_finite() {
                return bad(format!("parameters.{name} must be finite, got {v}"));
            }
        }
        if self.streams.is_empty() {
            return bad("at least one [[streams]] entry is needed".into());
        }
        let mut names = std::collections::BTreeSet::new();
        let mut kinds = std::collections::BTreeSet::new();
        for s in &self.streams {
            let at = format!("streams {:?}", s.name);
            if !names.insert(s.name.as_str()) {
                return bad(format!("{at}: stream name used twice"));
            }
            if !s.kind.is_channel_stream() {
                return bad(format!(
                    "{at}: kind {} cannot be imported from CSV (vibration_channels, wheel_torque, wheel_speed)",
                    s.kind
                ));
            }
            if !kinds.insert(s.kind) {
                return bad(format!("{at}: a second stream of kind {}", s.kind));
            }
            let parts: Vec<&str> = s.file.split("{run}").collect();
            if parts.len() != 2 || s.file.contains(['/', '\\']) {
                return bad(format!(
                    "{at}: file {:?} must be a file name with exactly one {{run}}",
                    s.file
                ));
            }
            if seconds_per_time_unit(&s.time_unit).is_none() {
                return bad(format!(
                    "{at}: time_unit {:?} is not one of s, ms, us, ns",
                    s.time_unit
                ));
            }
            if s.rate_hz.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
                return bad(format!("{at}: rate_hz must be positive"));
            }
            if s.channels.is_empty() {
                return bad(format!("{at}: needs at least one channel"));
            }
            let mut cnames = std::collections::BTreeSet::new();
            for c in &s.channels {
                let cat = format!("{at}, channel {:?}", c.name);
                if c.name.is_empty() || !cnames.insert(c.name.as_str()) {
                    return bad(format!("{cat}: names must be non-empty and unique"));
                }
                let unit_ok = match s.kind {
                    StreamKind::WheelTorque => c.unit == "N m",
                    StreamKind::WheelSpeed => c.unit == "m/s",
                    _ => !c.unit.is_empty(),
                };
                if !unit_ok {
                    return bad(format!(
                        "{cat}: unit {:?} does not parse for {} (wheel_torque is in \"N m\", wheel_speed in \"m/s\"; convert with scale)",
                        c.unit, s.kind
                    ));
                }
                match (&c.scale, self.scale_of(c)) {
                    (Some(Scale::Parameter(p)), None) => {
                        return bad(format!(
                            "{cat}: scale names parameter {p:?}, which [parameters] does not define"
                        ));
                    }
                    (_, Some(v)) if !(v.is_finite() && v != 0.0) => {
                        return bad(format!("{cat}: scale must be finite and non-zero"));
                    }
                    _ => {}
                }
                if !c.offset.is_finite() {
                    return bad(format!("{cat}: offset must be finite"));
                }
            }
        }
        if let LabelSource::Column { stream, .. } = &self.label
            && !names.contains(stream.as_str())
        {
            return bad(format!(
                "label.stream {stream:?} is not a stream of this mapping"
            ));
        }
        Ok(())
    }
}
