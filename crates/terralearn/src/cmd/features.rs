//! `terralearn features vibration|torque|color|texture|geometry` — the
//! Chapter 2 and 3.1.2.1 feature extractors on plain files, for scripting and
//! cross-checking against other tools.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ndarray::{Array1, Array2, Array3};
use ndarray_npy::write_npy;
use terra_log::io::read_npy_checked as read_npy;
use terra_signal::torque::{TORQUE_FEATURE_COUNT, features_from_state};
use terra_signal::vibration::{VibrationFeatureConfig, VibrationFeatures};
use terra_vision::color::color_from_rgb;
use terra_vision::geometry::{PatchGeometryTable, geometry_from_points, patch_geometry_table};
use terra_vision::texture::{texture_from_gray, texture_from_rgb};
use terra_vision::{Image, RgbImage};

/// Subcommands of `terralearn features`.
#[derive(Debug, clap::Subcommand)]
pub enum FeaturesCommand {
    /// Log-PSD vibration features (2.1.2.1): one row of 558 features per 1 s segment.
    Vibration {
        /// Input: a 2-D float .npy (one segment per row), a 1-D float .npy
        /// (a continuous signal, cut into segments), or a WAV file.
        #[arg(long = "in", required_unless_present = "log", conflicts_with = "log")]
        input: Option<PathBuf>,
        /// Instead of --in: a sensor log (format v2) whose `vibration_channels`
        /// stream is cut into gap-free windows; each channel's mean removed,
        /// features concatenated per channel, nfft the next power of two of the
        /// window, band up to Nyquist unless --max-freq-hz is given. Window
        /// times go to OUT with `.npy` replaced by `.times.npy` ([t_start_s, t_end_s]).
        #[arg(long)]
        log: Option<PathBuf>,
        /// With --log: comma-separated channel names (default: all).
        #[arg(long, requires = "log")]
        channels: Option<String>,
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
        /// Highest frequency kept, Hz (default 12 000, with --log Nyquist).
        #[arg(long)]
        max_freq_hz: Option<f64>,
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
    /// Color features (3.1.2.1.1): [sin(hue), cos(hue), saturation, value] per pixel.
    Color {
        /// Input image: 8- or 16-bit RGB/RGBA PNG (16-bit scaled by 1/65535,
        /// alpha ignored), or an H x W x 3 float32/float64 .npy with values in [0, 1].
        #[arg(long = "in")]
        input: PathBuf,
        /// Output .npy (float32, H x W x 4).
        #[arg(long)]
        out: PathBuf,
    },
    /// Wavelet texture features (eqs. 3-1 to 3-21): 9 per pixel,
    /// [fh3, fd3, fv3, fh2, fd2, fv2, fh1, fd1, fv1] (mean coefficient magnitudes).
    Texture {
        /// Input image as for `color`; a grayscale PNG is used directly as the
        /// gray image of eq. 3-1.
        #[arg(long = "in")]
        input: PathBuf,
        /// Output .npy (float32, H x W x 9).
        #[arg(long)]
        out: PathBuf,
    },
    /// Geometry features (eqs. 3-22 to 3-27, Table E-2): [slope_rad, plane
    /// residual m^2, height variance m^2, height range m].
    Geometry {
        /// Input: N x 3 float64/float32 .npy of points, world frame
        /// [forward, right, down], metres.
        #[arg(long = "in")]
        input: PathBuf,
        /// Output .npy (float64): the 4 features of all points, or with
        /// --per-patch a table with one row per 20 cm patch: [forward_index,
        /// right_index, point_count, has_geometry (0/1), slope_rad,
        /// residual_m2, height_variance_m2, height_range_m]; patches with
        /// fewer than 3 points have has_geometry = 0 and zero features.
        #[arg(long)]
        out: PathBuf,
        /// Group the points into 20 cm patches first.
        #[arg(long)]
        per_patch: bool,
    },
}

/// `features vibration --log`: multi-channel features of a log's
/// `vibration_channels` over gap-free windows.
fn log_vibration_features(
    log_dir: &Path,
    channels: Option<&str>,
    out: &Path,
    segment_s: f64,
    min_freq_hz: f64,
    max_freq_hz: Option<f64>,
) -> Result<()> {
    // The microphone WAV stays in its file (its header is checked): a log
    // of any length opens in the memory of its other streams.
    let read = terra_log::ReadOptions {
        load_vibration: false,
    };
    let log = terra_log::read_sensor_log_with(log_dir, &read)
        .with_context(|| format!("reading sensor log {}", log_dir.display()))?;
    let Some(v) = log.vibration_channels.as_ref() else {
        bail!(
            "{}: the log has no vibration_channels stream (format v2; import one with terralearn import csv)",
            log_dir.display()
        );
    };
    let Some(dt) = v.median_interval_s().filter(|d| *d > 0.0) else {
        bail!("{}: fewer than two vibration samples", log_dir.display());
    };
    if !(segment_s > 0.0 && segment_s.is_finite()) {
        bail!("--segment-s must be positive, got {segment_s}");
    }
    let indices: Vec<usize> = match channels {
        None => (0..v.channel_count()).collect(),
        Some(list) => {
            let names: Vec<&str> = list.split(',').collect();
            v.channel_indices(&names)
                .map_err(|e| anyhow::anyhow!("{}: vibration_channels: {e}", log_dir.display()))?
        }
    };
    let mut config = VibrationFeatureConfig::for_sensor(1.0 / dt, segment_s);
    config.min_freq_hz = min_freq_hz;
    if let Some(m) = max_freq_hz {
        config.max_freq_hz = m;
    }
    let extractor = VibrationFeatures::new(config).context("vibration feature configuration")?;
    let segment_len = extractor.config().segment_len;
    let windows = v.windows(segment_len, terra_import::GAP_FACTOR * dt);
    let mut rows: Vec<f64> = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    let mut skipped = 0;
    for w in &windows {
        let cols: Vec<Vec<f64>> = indices.iter().map(|&c| v.column(c, w.clone())).collect();
        let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
        match extractor.features_from_channels(&refs) {
            Ok(f) => {
                rows.extend(f);
                times.push(terra_log::secs_f64(v.times[w.start]));
                times.push(terra_log::secs_f64(v.times[w.end - 1]));
            }
            Err(_) => skipped += 1,
        }
    }
    let n = times.len() / 2;
    let d = indices.len() * extractor.feature_count();
    let features = Array2::from_shape_vec((n, d), rows).context("feature rows")?;
    write_npy(out, &features).with_context(|| format!("writing {}", out.display()))?;
    let times_path = out.with_extension("times.npy");
    let times = Array2::from_shape_vec((n, 2), times).context("window times")?;
    write_npy(&times_path, &times).with_context(|| format!("writing {}", times_path.display()))?;
    println!(
        "{n} windows of {segment_len} samples ({:.3} Hz, nfft {}), {d} features each, to {} (times in {}); {skipped} skipped",
        1.0 / dt,
        extractor.config().nfft,
        out.display(),
        times_path.display()
    );
    Ok(())
}

/// Run the subcommand.
pub fn run(command: FeaturesCommand) -> Result<()> {
    match command {
        FeaturesCommand::Vibration {
            log: Some(log),
            channels,
            out,
            segment_s,
            min_freq_hz,
            max_freq_hz,
            ..
        } => log_vibration_features(
            &log,
            channels.as_deref(),
            &out,
            segment_s,
            min_freq_hz,
            max_freq_hz,
        ),
        FeaturesCommand::Vibration {
            input,
            out,
            sample_rate_hz,
            segment_s,
            min_freq_hz,
            max_freq_hz,
            ..
        } => {
            let Some(input) = input else {
                bail!("give --in FILE or --log DIR");
            };
            let max_freq_hz = max_freq_hz.unwrap_or(12_000.0);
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
        FeaturesCommand::Color { input, out } => {
            let rgb = read_rgb(&input, false)?.into_rgb(&input)?;
            let features = color_from_rgb(&rgb);
            write_image_npy(&out, &features)?;
            println!(
                "wrote {} ({} x {} x 4: sin(hue), cos(hue), saturation, value; unitless)",
                out.display(),
                features.height(),
                features.width()
            );
            Ok(())
        }
        FeaturesCommand::Texture { input, out } => {
            let features = match read_rgb(&input, true)? {
                Picture::Rgb(rgb) => texture_from_rgb(&rgb),
                Picture::Gray(gray) => texture_from_gray(&gray),
            };
            write_image_npy(&out, &features)?;
            println!(
                "wrote {} ({} x {} x 9: fh3, fd3, fv3, fh2, fd2, fv2, fh1, fd1, fv1; mean |wavelet coefficient| in gray levels of [0, 1])",
                out.display(),
                features.height(),
                features.width()
            );
            Ok(())
        }
        FeaturesCommand::Geometry {
            input,
            out,
            per_patch,
        } => run_geometry(&input, &out, per_patch),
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
                        "warning: {} line {line}: state [{t0}, {t1}] s skipped: {e} (torque from {})",
                        states.display(),
                        input.display()
                    ),
                }
            }
            let n = rows.len() / TORQUE_FEATURE_COUNT;
            if n == 0 {
                // Name both inputs: the states, or the torque inside them, may be at fault.
                bail!(
                    "{}: no state yielded torque features from {}",
                    states.display(),
                    input.display()
                );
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
    if let Ok(rows) = read_npy::<f64, ndarray::Ix2>(path) {
        return Ok((
            rows.outer_iter()
                .map(|r| Signal::Segment(r.to_vec()))
                .collect(),
            sample_rate_hz,
        ));
    }
    if let Ok(rows) = read_npy::<f32, ndarray::Ix2>(path) {
        return Ok((
            rows.outer_iter()
                .map(|r| Signal::Segment(r.iter().map(|&v| f64::from(v)).collect()))
                .collect(),
            sample_rate_hz,
        ));
    }
    let signal: Array1<f64> = read_npy(path)
        .or_else(|_| read_npy::<f32, ndarray::Ix1>(path).map(|a| a.mapv(f64::from)))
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

/// An input picture: RGB, or (texture only) grayscale.
enum Picture {
    Rgb(RgbImage),
    Gray(Image<1>),
}

impl Picture {
    fn into_rgb(self, path: &Path) -> Result<RgbImage> {
        match self {
            Picture::Rgb(rgb) => Ok(rgb),
            Picture::Gray(_) => bail!(
                "{}: grayscale image has no hue; color features need an RGB PNG",
                path.display()
            ),
        }
    }
}

/// Read a PNG (8/16-bit RGB, RGBA, or with `allow_gray` grayscale) or an H x W x 3 float .npy.
fn read_rgb(path: &Path, allow_gray: bool) -> Result<Picture> {
    let is_npy = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    if is_npy {
        let array: Array3<f32> = read_npy::<f32, ndarray::Ix3>(path)
            .or_else(|_| read_npy::<f64, ndarray::Ix3>(path).map(|a| a.mapv(|v| v as f32)))
            .with_context(|| {
                format!(
                    "reading {} as an H x W x 3 float32/float64 .npy",
                    path.display()
                )
            })?;
        let (height, width, channels) = array.dim();
        if channels != 3 {
            bail!(
                "{}: expected H x W x 3 (RGB), found {height} x {width} x {channels}",
                path.display()
            );
        }
        let mut data = Vec::with_capacity(height * width);
        for ((r, c), px) in (0..height)
            .flat_map(|r| (0..width).map(move |c| (r, c)))
            .map(|(r, c)| {
                (
                    (r, c),
                    [array[[r, c, 0]], array[[r, c, 1]], array[[r, c, 2]]],
                )
            })
        {
            let p = px;
            if !p.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)) {
                bail!(
                    "{}: pixel (row {r}, column {c}) = {p:?}; RGB values must be finite and in [0, 1]",
                    path.display()
                );
            }
            data.push(p);
        }
        let rgb = RgbImage::new(width, height, data)
            .with_context(|| format!("{}: image size", path.display()))?;
        return Ok(Picture::Rgb(rgb));
    }
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    // Pixels the header announces must fit in the data present.
    terra_log::camera::check_png_size(path, &bytes)?;
    let decoded = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .with_context(|| format!("reading {}", path.display()))?
        .decode()
        .with_context(|| format!("decoding {} (expected a PNG or a .npy)", path.display()))?;
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    let picture = match decoded {
        image::DynamicImage::ImageRgb8(img) => {
            Picture::Rgb(RgbImage::from_rgb8(width, height, img.as_raw())?)
        }
        image::DynamicImage::ImageRgba8(img) => {
            let rgb: Vec<u8> = img
                .as_raw()
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            Picture::Rgb(RgbImage::from_rgb8(width, height, &rgb)?)
        }
        image::DynamicImage::ImageRgb16(img) => Picture::Rgb(RgbImage::new(
            width,
            height,
            img.as_raw()
                .chunks_exact(3)
                .map(|p| [0, 1, 2].map(|k| f32::from(p[k]) / 65535.0))
                .collect(),
        )?),
        image::DynamicImage::ImageRgba16(img) => Picture::Rgb(RgbImage::new(
            width,
            height,
            img.as_raw()
                .chunks_exact(4)
                .map(|p| [0, 1, 2].map(|k| f32::from(p[k]) / 65535.0))
                .collect(),
        )?),
        image::DynamicImage::ImageLuma8(img) if allow_gray => Picture::Gray(Image::new(
            width,
            height,
            img.as_raw()
                .iter()
                .map(|&v| [f32::from(v) / 255.0])
                .collect(),
        )?),
        image::DynamicImage::ImageLuma16(img) if allow_gray => Picture::Gray(Image::new(
            width,
            height,
            img.as_raw()
                .iter()
                .map(|&v| [f32::from(v) / 65535.0])
                .collect(),
        )?),
        image::DynamicImage::ImageLuma8(_)
        | image::DynamicImage::ImageLuma16(_)
        | image::DynamicImage::ImageLumaA8(_)
        | image::DynamicImage::ImageLumaA16(_) => bail!(
            "{}: grayscale PNG has no hue; color features need an RGB PNG (8 or 16 bit)",
            path.display()
        ),
        other => bail!(
            "{}: unsupported pixel format {:?}; use an 8- or 16-bit RGB PNG",
            path.display(),
            other.color()
        ),
    };
    Ok(picture)
}

fn write_image_npy<const C: usize>(path: &Path, image: &Image<C>) -> Result<()> {
    let array = Array3::from_shape_vec(
        (image.height(), image.width(), C),
        image.as_flat().collect(),
    )
    .context("assembling feature array")?;
    write_npy(path, &array).with_context(|| format!("writing {}", path.display()))
}

fn run_geometry(input: &Path, out: &Path, per_patch: bool) -> Result<()> {
    let array: Array2<f64> = read_npy::<f64, ndarray::Ix2>(input)
        .or_else(|_| read_npy::<f32, ndarray::Ix2>(input).map(|a| a.mapv(f64::from)))
        .with_context(|| {
            format!(
                "reading {} as an N x 3 float64/float32 .npy",
                input.display()
            )
        })?;
    if array.ncols() != 3 {
        bail!(
            "{}: expected N x 3 points [forward, right, down] m, found {} columns",
            input.display(),
            array.ncols()
        );
    }
    let points: Vec<[f64; 3]> = array.outer_iter().map(|r| [r[0], r[1], r[2]]).collect();
    if !per_patch {
        let g = geometry_from_points(&points)
            .with_context(|| format!("{}: geometry features", input.display()))?;
        write_npy(out, &Array1::from(g.to_array().to_vec()))
            .with_context(|| format!("writing {}", out.display()))?;
        println!(
            "wrote {} (4: slope {:.4} rad, plane residual {:.3e} m^2, height variance {:.3e} m^2, height range {:.4} m; points {:?})",
            out.display(),
            g.slope_rad,
            g.plane_residual_m2,
            g.height_variance_m2,
            g.height_range_m,
            g.spread
        );
        return Ok(());
    }
    let PatchGeometryTable {
        rows,
        without_geometry: without,
        dropped_non_finite: dropped,
    } = patch_geometry_table(&points);
    if dropped > 0 {
        eprintln!(
            "warning: {}: dropped {dropped} points with NaN or infinite coordinates",
            input.display()
        );
    }
    let table = Array2::from(rows);
    write_npy(out, &table).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "wrote {} ({} patches x [forward_index, right_index, point_count, has_geometry, slope_rad, residual_m2, height_variance_m2, height_range_m]; {without} patches with fewer than 3 points{})",
        out.display(),
        table.nrows(),
        if table.nrows() == 0 {
            "; no valid points: empty table"
        } else {
            ""
        }
    );
    Ok(())
}
