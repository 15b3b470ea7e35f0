//! The rules of the format (docs/log-format.md, "Validation"), checked on
//! read and before write.

use std::collections::BTreeSet;
use std::path::Path;

use terra_core::Timestamp;

use crate::manifest::{FORMAT_NAME, FORMAT_VERSION, Platform, StreamKind};
use crate::streams::SensorLog;
use crate::{LogError, MANIFEST_FILE, Result};

/// Relative tolerance between a stream's measured rate and the manifest's
/// nominal `rate_hz` (5 %). Checked for streams of at least
/// 3 samples.
pub const RATE_TOLERANCE: f64 = 0.05;

/// Streams shorter than this are too short for a meaningful rate estimate.
const MIN_SAMPLES_FOR_RATE_CHECK: usize = 3;

/// Check every rule of the sensor part; `dir` names the log in errors.
///
/// # Errors
/// [`LogError::Invalid`] (or [`LogError::WrongFormat`] /
/// [`LogError::NewerVersion`]) naming the file and the rule broken.
pub fn validate_sensor_log(dir: &Path, log: &SensorLog) -> Result<()> {
    validate_sensor_log_impl(dir, log)
}

pub(crate) fn validate_sensor_log_impl(dir: &Path, log: &SensorLog) -> Result<()> {
    let m = &log.manifest;
    let mpath = dir.join(MANIFEST_FILE);
    let bad = |msg: String| Err(LogError::invalid(&mpath, msg));
    if m.format != FORMAT_NAME {
        return Err(LogError::WrongFormat {
            path: mpath,
            found: m.format.clone(),
            expected: FORMAT_NAME,
        });
    }
    if m.version > FORMAT_VERSION {
        return Err(LogError::NewerVersion {
            path: mpath,
            found: m.version,
            supported: FORMAT_VERSION,
        });
    }
    let span = m.time_span;
    if span.start > span.end {
        return bad(format!(
            "time_span: start_s {} is after end_s {}",
            span.start, span.end
        ));
    }
    check_rover(&mpath, m)?;
    if m.units != crate::Units::default() {
        return bad(format!(
            "units: v1 logs are SI ({:?}); found {:?}",
            crate::Units::default(),
            m.units
        ));
    }

    // Sensor list: unique, standard files, rates, and exactly the streams present.
    let mut seen = BTreeSet::new();
    for info in &m.sensors {
        if !seen.insert(info.stream) {
            return bad(format!("sensors: stream {} listed twice", info.stream));
        }
        if info.file != info.stream.file_name() {
            return bad(format!(
                "sensors: stream {} must be in file {:?}, not {:?}",
                info.stream,
                info.stream.file_name(),
                info.file
            ));
        }
        if info.stream.is_channel_stream() == info.channels.is_empty() {
            return bad(format!(
                "sensors: stream {}: \"channels\" must be given for (and only for) the channel streams vibration_channels, wheel_torque, wheel_speed",
                info.stream
            ));
        }
        match (info.stream, info.rate_hz) {
            (kind, None) if kind.is_event_stream() => {}
            (kind, Some(_)) if kind.is_event_stream() => {
                return bad(format!(
                    "sensors: {kind} is an event stream; rate_hz must be null"
                ));
            }
            (kind, None) => return bad(format!("sensors: stream {kind} needs rate_hz")),
            (kind, Some(r)) if !(r.is_finite() && r > 0.0) => {
                return bad(format!(
                    "sensors: stream {kind} has rate_hz {r}; must be positive"
                ));
            }
            _ => {}
        }
    }
    for kind in StreamKind::ALL {
        match (m.sensor(kind).is_some(), log.has_stream(kind)) {
            (true, false) => {
                return bad(format!(
                    "sensors: stream {kind} is listed but the log has no data for it"
                ));
            }
            (false, true) => {
                return bad(format!(
                    "sensors: the log has stream {kind} but the manifest does not list it"
                ));
            }
            _ => {}
        }
    }

    // Per-stream content.
    let file = |kind: StreamKind| dir.join(kind.file_name());
    let t = |v: Vec<Timestamp>, kind: StreamKind| {
        check_times(
            &file(kind),
            &mpath,
            &v,
            span,
            m.sensor(kind).and_then(|s| s.rate_hz),
        )
    };
    if let Some(s) = &log.torque {
        t(s.iter().map(|s| s.t).collect(), StreamKind::Torque)?;
        check_finite(
            &file(StreamKind::Torque),
            s.iter().map(|s| s.torque_nm),
            "torque_nm",
        )?;
    }
    if let Some(s) = &log.wheel_encoders {
        t(s.iter().map(|s| s.t).collect(), StreamKind::WheelEncoders)?;
        // NaN marks an absent wheel (testbed); infinity is never valid.
        if let Some((k, _)) = s
            .iter()
            .enumerate()
            .find(|(_, s)| s.angle_rad.iter().any(|a| a.is_infinite()))
        {
            return Err(LogError::invalid(
                file(StreamKind::WheelEncoders),
                format!("row {k}: infinite angle"),
            ));
        }
    }
    if let Some(s) = &log.sinkage_abs {
        t(s.iter().map(|s| s.t).collect(), StreamKind::SinkageAbs)?;
        // Absent measurements are `None`; a present one must be finite.
        check_finite(
            &file(StreamKind::SinkageAbs),
            s.iter().filter_map(|s| s.sinkage_m),
            "sinkage_m",
        )?;
    }
    if let Some(s) = &log.sinkage_rel {
        t(s.iter().map(|s| s.t).collect(), StreamKind::SinkageRel)?;
        check_finite(
            &file(StreamKind::SinkageRel),
            s.iter().map(|s| s.sinkage_m),
            "sinkage_m",
        )?;
    }
    if let Some(s) = &log.tilt {
        t(s.iter().map(|s| s.t).collect(), StreamKind::Tilt)?;
        check_finite(
            &file(StreamKind::Tilt),
            s.iter().flat_map(|s| [s.pitch_rad, s.roll_rad]),
            "angle",
        )?;
    }
    if let Some(s) = &log.odometry {
        t(s.iter().map(|s| s.t).collect(), StreamKind::Odometry)?;
        check_finite(
            &file(StreamKind::Odometry),
            pose_values(s.iter().map(|s| &s.pose)),
            "pose value",
        )?;
    }
    if let Some(s) = &log.drawbar_pull {
        t(s.iter().map(|s| s.t).collect(), StreamKind::DrawbarPull)?;
        check_finite(
            &file(StreamKind::DrawbarPull),
            s.iter().map(|s| s.force_n),
            "force_n",
        )?;
    }
    if let Some(b) = &log.behavior {
        let p = file(StreamKind::Behavior);
        check_intervals(&p, &mpath, b.iter().map(|r| (r.start, r.end)), span)?;
        if let Some((k, r)) = b
            .iter()
            .enumerate()
            .find(|(_, r)| !(0.0..=1.0).contains(&r.commanded_slip))
        {
            return Err(LogError::invalid(
                &p,
                format!(
                    "line {}: commanded_slip {} outside [0, 1]",
                    k + 2,
                    r.commanded_slip
                ),
            ));
        }
    }
    if let Some(v) = &log.vibration {
        let p = file(StreamKind::Vibration);
        // Invariant: listed (checked above), so the entry exists.
        let info = m
            .sensor(StreamKind::Vibration)
            .ok_or_else(|| LogError::invalid(&mpath, "vibration not listed"))?;
        let rate = info.rate_hz.unwrap_or(0.0);
        if rate != f64::from(v.sample_rate_hz) {
            return Err(LogError::invalid(
                &p,
                format!(
                    "sample rate {} Hz differs from rate_hz {rate} in {}",
                    v.sample_rate_hz,
                    mpath.display()
                ),
            ));
        }
        if v.start != span.start {
            return Err(LogError::invalid(
                &p,
                format!(
                    "vibration must start at time_span.start_s of {}",
                    mpath.display()
                ),
            ));
        }
        if info.full_scale != Some(v.full_scale)
            || info.full_scale_unit.as_deref() != Some(v.full_scale_unit.as_str())
        {
            return bad("sensors: vibration full_scale / full_scale_unit must be given and match the stream".into());
        }
        if !(v.full_scale.is_finite() && v.full_scale > 0.0) {
            return bad(format!(
                "sensors: vibration full_scale {} must be positive",
                v.full_scale
            ));
        }
        if let Some(last) = v.samples.len().checked_sub(1)
            && v.time_of(last) > span.end
        {
            return Err(LogError::invalid(
                &p,
                format!(
                    "{} samples run past time_span.end_s {}",
                    v.samples.len(),
                    span.end
                ),
            ));
        }
    }

    for kind in [
        StreamKind::VibrationChannels,
        StreamKind::WheelTorque,
        StreamKind::WheelSpeed,
    ] {
        if let (Some(c), Some(info)) = (log.channel_stream(kind), m.sensor(kind)) {
            check_channel_stream(&mpath, &file(kind), c, info, span)?;
        }
    }
    if let Some(labels) = &log.terrain_labels {
        let p = file(StreamKind::TerrainLabels);
        check_intervals(&p, &mpath, labels.iter().map(|a| (a.start, a.end)), span)?;
        let bad_name = |t: &str| t.is_empty() || t.contains([',', '\n', '\r']) || t.trim() != t;
        if let Some((k, a)) = labels
            .iter()
            .enumerate()
            .find(|(_, a)| bad_name(&a.terrain))
        {
            return Err(LogError::invalid(
                &p,
                format!(
                    "line {}: terrain name {:?} must be non-empty, without commas, line breaks or surrounding spaces",
                    k + 2,
                    a.terrain
                ),
            ));
        }
    }

    // Testbed run table.
    let mut ids = BTreeSet::new();
    let mut prev_end: Option<Timestamp> = None;
    for r in &m.runs {
        if !ids.insert(r.run_id) {
            return bad(format!("runs: run_id {} appears twice", r.run_id));
        }
        if r.start >= r.end
            || r.start < span.start
            || r.end > span.end
            || prev_end.is_some_and(|e| r.start < e)
        {
            return bad(format!(
                "runs: run {} must have start_s < end_s, lie in time_span and follow the previous run",
                r.run_id
            ));
        }
        let load_ok = r.vertical_load_n.is_finite() && r.vertical_load_n >= 0.0;
        if !(load_ok && (0.0..=1.0).contains(&r.commanded_slip)) {
            return bad(format!(
                "runs: run {} needs vertical_load_n >= 0 and commanded_slip in [0, 1]",
                r.run_id
            ));
        }
        prev_end = Some(r.end);
    }
    crate::camera::validate_cameras(dir, log)?;
    Ok(())
}

fn check_rover(mpath: &Path, m: &crate::Manifest) -> Result<()> {
    let g = &m.rover;
    let positive = [
        ("wheel_radius_m", Some(g.wheel_radius_m)),
        ("wheel_width_m", Some(g.wheel_width_m)),
        ("wheelbase_m", g.wheelbase_m),
        ("track_m", g.track_m),
        ("mass_kg", g.mass_kg),
    ];
    for (name, v) in positive {
        if let Some(v) = v
            && !(v.is_finite() && v > 0.0)
        {
            return Err(LogError::invalid(
                mpath,
                format!("rover: {name} = {v} must be positive"),
            ));
        }
    }
    let nonnegative = std::iter::once(("grouser_height_m", g.grouser_height_m)).chain(
        g.static_wheel_load_n
            .iter()
            .flatten()
            .map(|&v| ("static_wheel_load_n", v)),
    );
    for (name, v) in nonnegative {
        if !(v.is_finite() && v >= 0.0) {
            return Err(LogError::invalid(
                mpath,
                format!("rover: {name} = {v} must be >= 0"),
            ));
        }
    }
    if m.platform == Platform::Rover && (g.wheelbase_m.is_none() || g.track_m.is_none()) {
        return Err(LogError::invalid(
            mpath,
            "rover: a rover log needs wheelbase_m and track_m",
        ));
    }
    Ok(())
}

/// Every number of a sequence of poses, for [`check_finite`].
pub fn pose_values<'a>(
    poses: impl Iterator<Item = &'a terra_core::frames::Pose>,
) -> impl Iterator<Item = f64> {
    poses.flat_map(|p| {
        [
            p.position_m[0],
            p.position_m[1],
            p.position_m[2],
            p.roll_rad,
            p.pitch_rad,
            p.yaw_rad,
        ]
    })
}

/// Every value finite, else an error naming the first bad `name`.
pub fn check_finite(path: &Path, values: impl Iterator<Item = f64>, name: &str) -> Result<()> {
    for (k, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(LogError::invalid(
                path,
                format!("value {k}: {name} = {v} is not finite"),
            ));
        }
    }
    Ok(())
}

/// The intervals of a CSV event stream (`behavior.csv`,
/// `terrain_labels.csv`; row `k` is file line `k + 2`): each non-empty, in
/// time order without overlap, inside the time span.
fn check_intervals(
    path: &Path,
    manifest: &Path,
    intervals: impl Iterator<Item = (Timestamp, Timestamp)>,
    span: crate::TimeSpan,
) -> Result<()> {
    let mut prev_end: Option<Timestamp> = None;
    for (k, (start, end)) in intervals.enumerate() {
        let row = k + 2; // line number in the CSV (header is line 1)
        let problem = if start >= end {
            "t_start_s must be before t_end_s".to_owned()
        } else if prev_end.is_some_and(|e| start < e) {
            "interval overlaps or precedes the previous one".to_owned()
        } else if start < span.start || end > span.end {
            format!(
                "interval {start} .. {end} outside the time_span {} .. {} of {}",
                span.start,
                span.end,
                manifest.display()
            )
        } else {
            prev_end = Some(end);
            continue;
        };
        return Err(LogError::invalid(path, format!("line {row}: {problem}")));
    }
    Ok(())
}

/// A channel stream: channel list, shape, times (rate from the median
/// interval, so recorder gaps are allowed), no infinite value (NaN = none).
fn check_channel_stream(
    mpath: &Path,
    path: &Path,
    c: &crate::ChannelStream,
    info: &crate::SensorInfo,
    span: crate::TimeSpan,
) -> Result<()> {
    let kind = info.stream;
    if c.channels != info.channels {
        return Err(LogError::invalid(
            mpath,
            format!("sensors: {kind} channels differ from the stream's"),
        ));
    }
    let mut names = BTreeSet::new();
    for ch in &c.channels {
        if ch.name.is_empty() || ch.unit.is_empty() || !names.insert(ch.name.as_str()) {
            return Err(LogError::invalid(
                mpath,
                format!(
                    "sensors: {kind} channel {:?}: names must be non-empty and unique, units non-empty",
                    ch.name
                ),
            ));
        }
    }
    if c.values.len() != c.times.len() * c.channels.len() {
        return Err(LogError::invalid(
            path,
            format!(
                "{} values for {} rows of {} channels",
                c.values.len(),
                c.times.len(),
                c.channels.len()
            ),
        ));
    }
    check_times(path, mpath, &c.times, span, None)?;
    if let (Some(nominal), Some(median), true) = (
        info.rate_hz,
        c.median_interval_s(),
        c.len() >= MIN_SAMPLES_FOR_RATE_CHECK,
    ) {
        let measured = 1.0 / median;
        if ((measured - nominal) / nominal).abs() > RATE_TOLERANCE {
            return Err(LogError::invalid(
                path,
                format!(
                    "rate from the median sample interval {measured:.3} Hz differs from rate_hz {nominal} in {} by more than {:.0} %",
                    mpath.display(),
                    RATE_TOLERANCE * 100.0
                ),
            ));
        }
    }
    if let Some(k) = c.values.iter().position(|v| v.is_infinite()) {
        return Err(LogError::invalid(
            path,
            format!(
                "row {}: channel {:?} is infinite (NaN marks a missing value)",
                k / c.channels.len().max(1),
                c.channels[k % c.channels.len().max(1)].name
            ),
        ));
    }
    Ok(())
}

/// Strictly increasing, inside the span, measured rate near the nominal one;
/// `manifest` is the file the span and rate come from (errors name both).
pub fn check_times(
    path: &Path,
    manifest: &Path,
    times: &[Timestamp],
    span: crate::TimeSpan,
    rate_hz: Option<f64>,
) -> Result<()> {
    for (k, w) in times.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(LogError::invalid(
                path,
                format!(
                    "row {}: time stamp {} is not after the previous one ({})",
                    k + 1,
                    w[1],
                    w[0]
                ),
            ));
        }
    }
    if let (Some(first), Some(last)) = (times.first(), times.last())
        && (*first < span.start || *last > span.end)
    {
        return Err(LogError::invalid(
            path,
            format!(
                "samples span {first} .. {last}, outside the time_span {} .. {} of {}",
                span.start,
                span.end,
                manifest.display()
            ),
        ));
    }
    if let (Some(nominal), true) = (rate_hz, times.len() >= MIN_SAMPLES_FOR_RATE_CHECK) {
        // Invariant: len >= 3 and strictly increasing, so duration > 0.
        let duration_s = crate::seconds_between(times[0], times[times.len() - 1]);
        let measured = (times.len() - 1) as f64 / duration_s;
        if ((measured - nominal) / nominal).abs() > RATE_TOLERANCE {
            return Err(LogError::invalid(
                path,
                format!(
                    "measured rate {measured:.3} Hz differs from rate_hz {nominal} in {} by more than {:.0} %",
                    manifest.display(),
                    RATE_TOLERANCE * 100.0
                ),
            ));
        }
    }
    Ok(())
}
