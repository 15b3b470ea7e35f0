//! `terralearn features vibration|torque` — the Chapter 2 feature extractors
//! on plain files, for scripting and cross-checking against other tools.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ndarray::{Array1, Array2};
use ndarray_npy::{read_npy, write_npy};
use terra_signal::torque::{TORQUE_FEATURE_COUNT, features_from_state};
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};

/// Subcommands of `terralearn features`.
#[derive(Debug, clap::Subcommand)]
pub enum FeaturesCommand {
    /// Log-PSD vibration features (2.1.2.1): one row of 558 features per 1 s segment.
    Vibration {
        /// Input: a 2-D float .npy (one segment per row), a 1-D float .npy
        /// (a continuous signal, cut into segments), or a WAV file.
        #[arg(long = "in")]
        input: PathBuf,
        /// Output .npy (float64, segments x features).
        #[arg(long)]
        out: PathBuf,
        /// Sampling rate, Hz (taken from the file for WAV input).
        #[arg(long, default_value_t = 44_100.0)]
        sample_rate_hz: f64,
        /// Segment length, s.
        #[arg(long, default_value_t = 1.0)]
        segment_s: f64,
        /// Lowest frequency kept, Hz.
        #[arg(long, default_value_t = 0.0)]
        min_freq_hz: f64,
        /// Highest frequency kept, Hz.
        #[arg(long, default_value_t = 12_000.0)]
        max_freq_hz: f64,
    },
    /// Torque features (2.2.2.2): mean, std, max, min, range over the second half of each state.
    Torque {
        /// Torque series: float64 .npy with rows [t_s, torque_nm].
        #[arg(long = "in")]
        input: PathBuf,
        /// High-slip state intervals: CSV with a header and columns t_start_s,t_end_s (more columns are ignored).
        #[arg(long)]
        states: PathBuf,
        /// Output .npy (float64, states x 5).
        #[arg(long)]
        out: PathBuf,
    },
}

/// Run the subcommand.
pub fn run(command: FeaturesCommand) -> Result<()> {
    match command {
        FeaturesCommand::Vibration {
            input,
            out,
            sample_rate_hz,
            segment_s,
            min_freq_hz,
            max_freq_hz,
        } => {
            let (signal_rows, rate_hz) = read_vibration(&input, sample_rate_hz)?;
            if !(segment_s > 0.0 && segment_s.is_finite()) {
                bail!("--segment-s must be positive, got {segment_s}");
            }
            let segment_len = (segment_s * rate_hz).round() as usize;
            let config = VibrationFeatureConfig {
                sample_rate_hz: rate_hz,
                segment_len,
                min_freq_hz,
                max_freq_hz,
                ..Default::default()
            };
            let extractor =
                VibrationFeatures::new(config).context("vibration feature configuration")?;
            let mut rows = Vec::new();
            let mut skipped = Vec::new();
            for (i, result) in signal_rows.into_iter().enumerate() {
                let (results, remainder) = match result {
                    Signal::Segment(s) => (vec![extractor.features_from_segment(&s)], 0),
                    Signal::Continuous(s) => extractor.features_from_signal(&s),
                };
                if remainder > 0 {
                    eprintln!(
                        "warning: {}: dropped a trailing partial segment of {remainder} samples",
                        input.display()
                    );
                }
                for (j, r) in results.into_iter().enumerate() {
                    match r {
                        Ok(f) => rows.push(f),
                        Err(e) => skipped.push(format!("segment {}: {e}", i + j)),
                    }
                }
            }
            for s in &skipped {
                eprintln!("warning: {}: skipped {s}", input.display());
            }
            if rows.is_empty() {
                bail!(
                    "{}: no segment of {segment_len} samples could be turned into features",
                    input.display()
                );
            }
            let n = extractor.feature_count();
            let flat: Vec<f64> = rows.into_iter().flatten().collect();
            let array = Array2::from_shape_vec((flat.len() / n, n), flat)
                .context("assembling feature matrix")?;
            write_npy(&out, &array).with_context(|| format!("writing {}", out.display()))?;
            println!(
                "wrote {} ({} segments x {} features, natural log of PSD per rad/sample, {:.0}-{:.0} Hz){}",
                out.display(),
                array.nrows(),
                n,
                min_freq_hz,
                max_freq_hz,
                if skipped.is_empty() {
                    String::new()
                } else {
                    format!("; {} segments skipped", skipped.len())
                }
            );
            Ok(())
        }
        FeaturesCommand::Torque { input, states, out } => {
            let series: Array2<f64> = read_npy(&input)
                .with_context(|| format!("reading {} as a 2-D float64 .npy", input.display()))?;
            if series.ncols() != 2 {
                bail!(
                    "{}: expected rows [t_s, torque_nm] (2 columns), found {} columns",
                    input.display(),
                    series.ncols()
                );
            }
            let times: Vec<f64> = series.column(0).to_vec();
            let torque: Vec<f64> = series.column(1).to_vec();
            let intervals = read_intervals(&states)?;
            let mut rows = Vec::new();
            for (line, (t0, t1)) in &intervals {
                match features_from_state(&times, &torque, *t0, *t1) {
                    Ok(f) => rows.extend(f.to_array()),
                    Err(e) => eprintln!(
                        "warning: {} line {line}: state [{t0}, {t1}] s skipped: {e}",
                        states.display()
                    ),
                }
            }
            let n = rows.len() / TORQUE_FEATURE_COUNT;
            if n == 0 {
                bail!("{}: no state yielded torque features", states.display());
            }
            let array = Array2::from_shape_vec((n, TORQUE_FEATURE_COUNT), rows)
                .context("assembling feature matrix")?;
            write_npy(&out, &array).with_context(|| format!("writing {}", out.display()))?;
            println!(
                "wrote {} ({n} states x [mean, std, max, min, range] N m)",
                out.display()
            );
            Ok(())
        }
    }
}

enum Signal {
    Segment(Vec<f64>),
    Continuous(Vec<f64>),
}

fn read_vibration(path: &Path, sample_rate_hz: f64) -> Result<(Vec<Signal>, f64)> {
    let is_wav = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("wav"));
    if is_wav {
        let mut reader = hound::WavReader::open(path)
            .with_context(|| format!("opening {} as WAV", path.display()))?;
        let spec = reader.spec();
        if spec.channels != 1 {
            bail!(
                "{}: expected a mono WAV, found {} channels",
                path.display(),
                spec.channels
            );
        }
        let samples: Vec<f64> = match spec.sample_format {
            hound::SampleFormat::Int => {
                let full_scale = f64::from(1u32 << (spec.bits_per_sample.clamp(1, 32) - 1));
                reader
                    .samples::<i32>()
                    .map(|s| s.map(|v| f64::from(v) / full_scale))
                    .collect::<Result<_, _>>()
                    .with_context(|| format!("reading samples of {}", path.display()))?
            }
            hound::SampleFormat::Float => reader
                .samples::<f32>()
                .map(|s| s.map(f64::from))
                .collect::<Result<_, _>>()
                .with_context(|| format!("reading samples of {}", path.display()))?,
        };
        return Ok((
            vec![Signal::Continuous(samples)],
            f64::from(spec.sample_rate),
        ));
    }
    if let Ok(rows) = read_npy::<_, Array2<f64>>(path) {
        return Ok((
            rows.outer_iter()
                .map(|r| Signal::Segment(r.to_vec()))
                .collect(),
            sample_rate_hz,
        ));
    }
    if let Ok(rows) = read_npy::<_, Array2<f32>>(path) {
        return Ok((
            rows.outer_iter()
                .map(|r| Signal::Segment(r.iter().map(|&v| f64::from(v)).collect()))
                .collect(),
            sample_rate_hz,
        ));
    }
    let signal: Array1<f64> = read_npy(path)
        .or_else(|_| read_npy::<_, Array1<f32>>(path).map(|a| a.mapv(f64::from)))
        .with_context(|| {
            format!(
                "reading {}: expected a WAV file or a 1-D/2-D float32/float64 .npy",
                path.display()
            )
        })?;
    Ok((vec![Signal::Continuous(signal.to_vec())], sample_rate_hz))
}

/// `(line number, (t_start_s, t_end_s))` rows of a CSV with a header naming `t_start_s` and `t_end_s`.
fn read_intervals(path: &Path) -> Result<Vec<(usize, (f64, f64))>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines().enumerate();
    let Some((_, header)) = lines.next() else {
        bail!("{}: empty file, expected a header line", path.display())
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| {
        columns.iter().position(|c| *c == name).with_context(|| {
            format!(
                "{}: header has no column `{name}` (found {columns:?})",
                path.display()
            )
        })
    };
    let (i0, i1) = (find("t_start_s")?, find("t_end_s")?);
    let mut out = Vec::new();
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let parse = |i: usize| -> Result<f64> {
            let cell = cells.get(i).with_context(|| {
                format!(
                    "{} line {}: missing column {}",
                    path.display(),
                    k + 1,
                    i + 1
                )
            })?;
            cell.parse::<f64>().with_context(|| {
                format!(
                    "{} line {}: `{cell}` is not a number",
                    path.display(),
                    k + 1
                )
            })
        };
        out.push((k + 1, (parse(i0)?, parse(i1)?)));
    }
    Ok(out)
}
