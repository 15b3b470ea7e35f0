//! Hand-labelled feature windows cut from recorded logs: the training and
//! test data of the Chapter 2 classifiers on a robot's own recordings
//! (terrain annotations from `terra_import`, or any format-v2 log).
//!
//! * [`LabelledWindows::cut`] cuts every log's `vibration_channels` stream
//!   into consecutive non-overlapping windows of `window_s`, never across a
//!   recorder gap (a step longer than `gap_factor` median steps) or a
//!   missing value, and keeps a window only where one annotation covers it
//!   whole (and, if asked, every motor stream has two samples in it). Logs
//!   it cannot use are reported by name, never fatal; all logs must share
//!   one vibration rate (within 1 %).
//! * [`LabelledWindows::features`] gives a window's feature vector for a
//!   [`ChannelSet`]: the log-PSD features of 2.1.2.1 of each chosen
//!   vibration channel, concatenated; with motor channels also the
//!   statistics of 2.2.2.2 (mean, std, max, min, range) of every
//!   `wheel_torque` and `wheel_speed` channel over the same window.
//!
//! Annotations are sensor-side hand labels (as the thesis's hand-labelled
//! training data): nothing here reads truth.
//!
//! ```
//! use terra_core::Timestamp;
//! use terra_log::*;
//! use terra_system::windows::LabelledWindows;
//!
//! let span = TimeSpan { start: Timestamp::ZERO, end: Timestamp::from_secs_f64(4.0) };
//! let manifest = Manifest::new(Platform::Rover, "doc", 7, RoverGeometry::tortoise(), span);
//! let mut log = SensorLog::new(manifest);
//! let mut imu = ChannelStream::new(vec![Channel::new("accel_z", "m/s^2")]);
//! for k in 0..400 {
//!     imu.push(Timestamp::from_secs_f64(k as f64 / 100.0), &[(k as f64 * 0.3).sin()])?;
//! }
//! log.vibration_channels = Some(imu);
//! log.terrain_labels = Some(vec![TerrainAnnotation {
//!     start: Timestamp::ZERO,
//!     end: Timestamp::from_secs_f64(5.0),
//!     terrain: "snow".into(),
//! }]);
//! let cut = LabelledWindows::cut(&[("run_00", &log)], 1.0, 4.0, false)?;
//! assert_eq!((cut.segment_len, cut.windows.len(), cut.classes.len()), (100, 4, 1));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use serde::Serialize;
use terra_core::Timestamp;
use terra_log::{ChannelStream, SensorLog, annotation_covering, samples_between};
use terra_signal::torque::features_from_samples;
use terra_signal::vibration::VibrationFeatures;

/// Which channels feed a classifier.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelSet {
    /// Name in tables and file names.
    pub name: String,
    /// Vibration channels by name; `None` = every channel of the stream.
    pub vibration: Option<Vec<String>>,
    /// Add the statistics of every `wheel_torque` and `wheel_speed` channel.
    pub motor: bool,
}

/// One window: its log, class and time.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledWindow {
    /// Index of the log among [`LabelledWindows::used`].
    pub run: usize,
    /// Index of the terrain in [`LabelledWindows::classes`].
    pub class: usize,
    /// Time of the window's first vibration sample.
    pub start: Timestamp,
    /// Time of its last vibration sample.
    pub end: Timestamp,
    /// Row of its first vibration sample.
    pub first_row: usize,
}

/// What became of one usable log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Log name (`<terrain folder>_<run>` for an import).
    pub name: String,
    /// Terrains annotated in it, in time order (repeats of a terrain in a
    /// row folded).
    pub terrains: Vec<String>,
    /// Duration, s.
    pub duration_s: f64,
    /// Windows kept.
    pub windows: usize,
    /// Windows dropped: across a gap / missing value, not covered by one
    /// annotation, or too few motor samples.
    pub dropped_windows: usize,
}

/// Why no windows could be cut.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WindowError {
    /// No log has a usable vibration stream.
    #[error("no log with a vibration stream ({} skipped: {})", skipped.len(), skipped.join("; "))]
    NoVibration {
        /// Each log skipped, with why.
        skipped: Vec<String>,
    },
    /// The window holds too few samples for the features.
    #[error(
        "window_s {window_s} gives {samples} samples at {rate_hz:.1} Hz; at least 8 are needed"
    )]
    TooShort {
        /// The window asked for, s.
        window_s: f64,
        /// Samples it holds.
        samples: usize,
        /// The vibration rate, Hz.
        rate_hz: f64,
    },
    /// A channel set names channels a log lacks, or a feature failed.
    #[error("{0}")]
    Features(String),
}

/// The windows of a set of logs (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledWindows {
    /// Indices (into the logs given to [`LabelledWindows::cut`]) of the
    /// logs used; [`LabelledWindow::run`] indexes this.
    pub used: Vec<usize>,
    /// Logs not used, as `"<name>: <why>"`.
    pub skipped: Vec<String>,
    /// Every annotated terrain of the used logs, sorted.
    pub classes: Vec<String>,
    /// The windows kept, log by log in time order.
    pub windows: Vec<LabelledWindow>,
    /// Per used log: what was kept and dropped.
    pub summaries: Vec<RunSummary>,
    /// The common vibration rate (the first used log's), Hz.
    pub rate_hz: f64,
    /// Vibration samples per window.
    pub segment_len: usize,
}

impl LabelledWindows {
    /// Cut the windows of `logs` (`(name, log)` pairs) of `window_s`
    /// seconds; `gap_factor` median sample steps make a gap;
    /// `need_motor` keeps only windows with two samples of every motor
    /// stream.
    ///
    /// # Errors
    /// [`WindowError::NoVibration`] when no log is usable,
    /// [`WindowError::TooShort`] below 8 samples a window.
    pub fn cut(
        logs: &[(&str, &SensorLog)],
        window_s: f64,
        gap_factor: f64,
        need_motor: bool,
    ) -> Result<Self, WindowError> {
        let mut skipped = Vec::new();
        let mut used = Vec::new();
        let mut rate_hz: Option<f64> = None;
        for (i, (name, log)) in logs.iter().enumerate() {
            let Some(v) = log.vibration_channels.as_ref() else {
                skipped.push(format!("{name}: no vibration_channels stream"));
                continue;
            };
            let Some(dt) = v.median_interval_s() else {
                skipped.push(format!("{name}: fewer than two vibration samples"));
                continue;
            };
            let r = 1.0 / dt;
            match rate_hz {
                None => rate_hz = Some(r),
                Some(r0) if ((r - r0) / r0).abs() > 0.01 => {
                    skipped.push(format!(
                        "{name}: vibration rate {r:.3} Hz differs from the first run's {r0:.3} Hz (resample to one rate)"
                    ));
                    continue;
                }
                Some(_) => {}
            }
            used.push(i);
        }
        let Some(rate_hz) = rate_hz else {
            return Err(WindowError::NoVibration { skipped });
        };
        let segment_len = (rate_hz * window_s).round() as usize;
        if segment_len < 8 {
            return Err(WindowError::TooShort {
                window_s,
                samples: segment_len,
                rate_hz,
            });
        }
        let mut classes: Vec<String> = used
            .iter()
            .flat_map(|&i| {
                logs[i]
                    .1
                    .terrain_labels
                    .iter()
                    .flatten()
                    .map(|a| a.terrain.clone())
            })
            .collect();
        classes.sort();
        classes.dedup();
        let mut windows = Vec::new();
        let mut summaries = Vec::new();
        for (ri, &i) in used.iter().enumerate() {
            let (name, log) = logs[i];
            // Invariant: logs without a vibration stream were skipped above.
            let Some(v) = log.vibration_channels.as_ref() else {
                continue;
            };
            let labels = log.terrain_labels.as_deref().unwrap_or_default();
            let (mut kept, mut dropped) = (0, 0);
            for rows in v.windows(segment_len, gap_factor / rate_hz) {
                let first_row = rows.start;
                let start = v.times[first_row];
                let end = v.times[rows.end - 1];
                let class = annotation_covering(labels, start, end)
                    .and_then(|a| classes.iter().position(|c| *c == a.terrain));
                let motor_ok = !need_motor || motor_samples_ok(log, start, end);
                match class {
                    Some(class) if motor_ok => {
                        windows.push(LabelledWindow {
                            run: ri,
                            class,
                            start,
                            end,
                            first_row,
                        });
                        kept += 1;
                    }
                    _ => dropped += 1,
                }
            }
            let mut terrains: Vec<String> = labels.iter().map(|a| a.terrain.clone()).collect();
            terrains.dedup();
            summaries.push(RunSummary {
                name: name.to_string(),
                terrains,
                duration_s: log.manifest.time_span.duration_s(),
                windows: kept,
                dropped_windows: dropped,
            });
        }
        Ok(LabelledWindows {
            used,
            skipped,
            classes,
            windows,
            summaries,
            rate_hz,
            segment_len,
        })
    }

    /// The feature vector of window `w` for channel set `set`, with the
    /// vibration features `vib` (planned for [`Self::segment_len`]
    /// samples); `logs` as given to [`Self::cut`].
    ///
    /// # Errors
    /// [`WindowError::Features`] naming the log when it lacks a channel of
    /// `set` or a feature fails.
    pub fn features(
        &self,
        logs: &[(&str, &SensorLog)],
        w: &LabelledWindow,
        set: &ChannelSet,
        vib: &VibrationFeatures,
    ) -> Result<Vec<f64>, WindowError> {
        let (name, log) = self
            .used
            .get(w.run)
            .and_then(|&i| logs.get(i))
            .ok_or_else(|| {
                WindowError::Features(format!("window of log {}: no such log", w.run))
            })?;
        let v = log
            .vibration_channels
            .as_ref()
            .ok_or_else(|| WindowError::Features(format!("{name}: no vibration stream")))?;
        let indices: Vec<usize> = match &set.vibration {
            None => (0..v.channel_count()).collect(),
            Some(names) => v.channel_indices(names).map_err(|e| {
                WindowError::Features(format!("channel set {}: run {name}: {e}", set.name))
            })?,
        };
        let rows = w.first_row..w.first_row + self.segment_len;
        let columns: Vec<Vec<f64>> = indices.iter().map(|&c| v.column(c, rows.clone())).collect();
        let refs: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
        let mut f = vib
            .features_from_channels(&refs)
            .map_err(|e| WindowError::Features(format!("vibration features of {name}: {e}")))?;
        if set.motor {
            for s in [log.wheel_torque.as_ref(), log.wheel_speed.as_ref()]
                .into_iter()
                .flatten()
            {
                f.extend(motor_features(s, w.start, w.end).map_err(|e| {
                    WindowError::Features(format!("motor features of {name}: {e}"))
                })?);
            }
        }
        Ok(f)
    }

    /// The feature rows of every window for `set` (see [`Self::features`]).
    ///
    /// # Errors
    /// As [`Self::features`], and when logs give different feature counts.
    pub fn feature_matrix(
        &self,
        logs: &[(&str, &SensorLog)],
        set: &ChannelSet,
        vib: &VibrationFeatures,
    ) -> Result<ndarray::Array2<f64>, WindowError> {
        let rows: Vec<Vec<f64>> = self
            .windows
            .iter()
            .map(|w| self.features(logs, w, set, vib))
            .collect::<Result<_, _>>()?;
        let d = rows.first().map_or(0, Vec::len);
        let mut x = ndarray::Array2::zeros((rows.len(), d));
        for (i, r) in rows.iter().enumerate() {
            if r.len() != d {
                return Err(WindowError::Features(format!(
                    "channel set {}: runs give different feature counts ({d} and {}); do all runs have the same channels?",
                    set.name,
                    r.len()
                )));
            }
            for (j, v) in r.iter().enumerate() {
                x[[i, j]] = *v;
            }
        }
        Ok(x)
    }

    /// How many vibration channels `set` uses (those of the first used log
    /// when it names none).
    pub fn vibration_channel_count(
        &self,
        logs: &[(&str, &SensorLog)],
        set: &ChannelSet,
    ) -> Option<usize> {
        match &set.vibration {
            Some(names) => Some(names.len()),
            None => self
                .used
                .first()
                .and_then(|&i| logs.get(i))
                .and_then(|(_, log)| log.vibration_channels.as_ref())
                .map(ChannelStream::channel_count),
        }
    }
}

/// At least two samples of every motor channel stream in `[start, end]`.
fn motor_samples_ok(log: &SensorLog, start: Timestamp, end: Timestamp) -> bool {
    [log.wheel_torque.as_ref(), log.wheel_speed.as_ref()]
        .into_iter()
        .flatten()
        .all(|s| samples_between(&s.times, start, end).len() >= 2)
}

/// The 2.2.2.2 statistics of every channel of `s` over `[start, end]`.
fn motor_features(
    s: &ChannelStream,
    start: Timestamp,
    end: Timestamp,
) -> Result<Vec<f64>, terra_signal::SignalError> {
    let rows = samples_between(&s.times, start, end);
    // `samples_between` is half-open; include a sample exactly at `end`.
    let rows = rows.start..(rows.end + usize::from(s.times.get(rows.end) == Some(&end)));
    let mut out = Vec::with_capacity(5 * s.channel_count());
    for c in 0..s.channel_count() {
        out.extend(features_from_samples(&s.column(c, rows.clone()))?.to_array());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use terra_log::{Channel, Manifest, Platform, RoverGeometry, TerrainAnnotation, TimeSpan};

    fn log(rate_hz: f64, samples: usize, labels: &[(f64, f64, &str)]) -> SensorLog {
        let span = TimeSpan {
            start: Timestamp::ZERO,
            end: Timestamp::from_secs_f64(samples as f64 / rate_hz),
        };
        let m = Manifest::new(Platform::Rover, "t", 1, RoverGeometry::tortoise(), span);
        let mut log = SensorLog::new(m);
        let mut v = ChannelStream::new(vec![
            Channel::new("ax", "m/s^2"),
            Channel::new("az", "m/s^2"),
        ]);
        for k in 0..samples {
            let x = k as f64;
            v.push(
                Timestamp::from_secs_f64(x / rate_hz),
                &[(0.3 * x).sin(), (0.7 * x).cos()],
            )
            .expect("two values");
        }
        log.vibration_channels = Some(v);
        log.terrain_labels = Some(
            labels
                .iter()
                .map(|&(a, b, t)| TerrainAnnotation {
                    start: Timestamp::from_secs_f64(a),
                    end: Timestamp::from_secs_f64(b),
                    terrain: t.into(),
                })
                .collect(),
        );
        log
    }

    #[test]
    fn windows_follow_annotations_and_rates() {
        let a = log(100.0, 600, &[(0.0, 2.5, "snow"), (2.5, 6.0, "ice")]);
        let b = log(50.0, 300, &[(0.0, 6.0, "gravel")]);
        let none = SensorLog::new(a.manifest.clone());
        let logs = [("a", &a), ("b", &b), ("c", &none)];
        let cut = LabelledWindows::cut(&logs, 1.0, 4.0, false).expect("a is usable");
        assert_eq!(cut.used, vec![0]);
        assert_eq!(cut.skipped.len(), 2);
        assert!(cut.skipped[0].starts_with("b: vibration rate 50.000 Hz differs"));
        assert_eq!(cut.skipped[1], "c: no vibration_channels stream");
        // Windows [0,1), [1,2) snow; [2,3) straddles the change: dropped;
        // [3,4), [4,5), [5,6) ice. Classes sorted: ice = 0, snow = 1.
        assert_eq!(cut.classes, vec!["ice".to_string(), "snow".to_string()]);
        let classes: Vec<usize> = cut.windows.iter().map(|w| w.class).collect();
        assert_eq!(classes, vec![1, 1, 0, 0, 0]);
        assert_eq!(
            (cut.summaries[0].windows, cut.summaries[0].dropped_windows),
            (5, 1)
        );
        // Motor statistics asked for, no motor stream: only vibration features.
        let vib = VibrationFeatures::new(
            terra_signal::vibration::VibrationFeatureConfig::for_sensor(100.0, 1.0),
        )
        .expect("plan");
        let one = ChannelSet {
            name: "az".into(),
            vibration: Some(vec!["az".into()]),
            motor: true,
        };
        let x = cut.feature_matrix(&logs, &one, &vib).expect("features");
        assert_eq!(x.dim(), (5, vib.feature_count()));
        let missing = ChannelSet {
            vibration: Some(vec!["gyro_z".into()]),
            ..one
        };
        let err = cut
            .feature_matrix(&logs, &missing, &vib)
            .expect_err("no such channel");
        assert!(err.to_string().contains("run a"), "{err}");
        // Nothing usable: the error lists every skipped log.
        let err = LabelledWindows::cut(&[("c", &none)], 1.0, 4.0, false).expect_err("none");
        assert!(
            err.to_string().contains("c: no vibration_channels stream"),
            "{err}"
        );
        let err = LabelledWindows::cut(&logs, 0.05, 4.0, false).expect_err("5 samples");
        assert!(
            matches!(err, WindowError::TooShort { samples: 5, .. }),
            "{err}"
        );
    }
}
