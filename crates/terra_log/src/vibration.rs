//! `vibration.wav`: the contact-microphone recording, read whole or in chunks.
//!
//! A 333 s traverse at 44.1 kHz is ~15 M samples (~29 MB as `i16`);
//! [`crate::read_sensor_log`] loads it whole. A replay that wants to stream
//! it opens a [`VibrationReader`] instead (with
//! [`crate::ReadOptions::load_vibration`] off).

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use terra_core::Timestamp;

use crate::manifest::{Manifest, StreamKind};
use crate::streams::{VibrationSamples, VibrationStream};
use crate::{LogError, MANIFEST_FILE, Result};

/// A streaming reader of `vibration.wav`, checked against the manifest.
///
/// # Example
/// ```
/// let dir = tempfile::tempdir()?;
/// let log = terra_log::sample::rover_log(2.0);
/// terra_log::write_sensor_log(dir.path(), &log)?;
/// let manifest = terra_log::read_manifest(dir.path())?;
/// let mut reader = terra_log::VibrationReader::open(dir.path(), &manifest)?;
/// let mut total = 0;
/// loop {
///     let chunk = reader.read_chunk(4096)?;
///     if chunk.is_empty() { break; }
///     total += chunk.len();
/// }
/// assert_eq!(total, log.vibration.map_or(0, |v| v.samples.len()));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct VibrationReader {
    path: PathBuf,
    samples: hound::WavIntoSamples<BufReader<File>, i16>,
    sample_rate_hz: u32,
    start: Timestamp,
    full_scale: f64,
    full_scale_unit: String,
    len: usize,
    position: usize,
}

impl std::fmt::Debug for VibrationReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VibrationReader")
            .field("path", &self.path)
            .field("sample_rate_hz", &self.sample_rate_hz)
            .field("len", &self.len)
            .field("position", &self.position)
            .finish_non_exhaustive()
    }
}

impl VibrationReader {
    /// Open `dir/vibration.wav`, check it is 16-bit mono PCM, and take
    /// start time and scale from `manifest`.
    ///
    /// # Errors
    /// [`LogError::Missing`], [`LogError::Wav`] (malformed, truncated, not
    /// 16-bit mono) or [`LogError::Invalid`] (manifest entry lacks the scale).
    pub fn open(dir: &Path, manifest: &Manifest) -> Result<Self> {
        let path = dir.join(StreamKind::Vibration.file_name());
        let mpath = dir.join(MANIFEST_FILE);
        let info = manifest.sensor(StreamKind::Vibration).ok_or_else(|| {
            LogError::invalid(
                &mpath,
                "sensors: no vibration entry, so the log has no vibration.wav",
            )
        })?;
        let missing_key = |key: &str| {
            LogError::invalid(
                &mpath,
                format!("sensors: vibration entry needs key {key:?}"),
            )
        };
        let full_scale = info.full_scale.ok_or_else(|| missing_key("full_scale"))?;
        let full_scale_unit = info
            .full_scale_unit
            .clone()
            .ok_or_else(|| missing_key("full_scale_unit"))?;
        let mut reader = Self::open_wav(&path)?;
        reader.start = manifest.time_span.start;
        reader.full_scale = full_scale;
        reader.full_scale_unit = full_scale_unit;
        Ok(reader)
    }

    /// Open a 16-bit mono PCM WAV file alone (start time 0, full scale 1):
    /// check the format and that the header's sample count fits the file.
    ///
    /// # Errors
    /// [`LogError::Missing`], [`LogError::Wav`].
    pub fn open_wav(path: &Path) -> Result<Self> {
        let path = path.to_owned();
        let file_len = match std::fs::metadata(&path) {
            Ok(m) => m.len(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(LogError::Missing {
                    path,
                    what: "stream vibration listed in manifest.json".to_owned(),
                });
            }
            Err(e) => return Err(LogError::io(&path, e)),
        };
        precheck_wav_fmt(&path)?;
        let reader = hound::WavReader::open(&path).map_err(|e| wav_error(&path, e))?;
        let spec = reader.spec();
        if spec.channels != 1
            || spec.bits_per_sample != 16
            || spec.sample_format != hound::SampleFormat::Int
        {
            return Err(LogError::Wav {
                path,
                message: format!(
                    "{} channel(s), {}-bit {:?}; expected 16-bit integer PCM mono",
                    spec.channels, spec.bits_per_sample, spec.sample_format
                ),
            });
        }
        let announced = u64::from(reader.len());
        if announced * 2 > file_len {
            return Err(LogError::Wav {
                path,
                message: format!(
                    "truncated: header announces {announced} samples ({} bytes), file has {file_len} bytes",
                    announced * 2
                ),
            });
        }
        Ok(VibrationReader {
            path,
            samples: reader.into_samples(),
            sample_rate_hz: spec.sample_rate,
            start: Timestamp::ZERO,
            full_scale: 1.0,
            full_scale_unit: String::new(),
            // Bounded by the file size (checked above), so it fits in memory terms.
            len: usize::try_from(announced).unwrap_or(usize::MAX),
            position: 0,
        })
    }

    /// Sample rate from the WAV header, Hz.
    pub fn sample_rate_hz(&self) -> u32 {
        self.sample_rate_hz
    }

    /// Time of sample 0 (the manifest's `time_span.start_s`).
    pub fn start(&self) -> Timestamp {
        self.start
    }

    /// Physical value of full scale, in [`VibrationReader::full_scale_unit`].
    pub fn full_scale(&self) -> f64 {
        self.full_scale
    }

    /// Unit of [`VibrationReader::full_scale`].
    pub fn full_scale_unit(&self) -> &str {
        &self.full_scale_unit
    }

    /// Total number of samples in the file.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the file holds no samples.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Index of the next sample to be read.
    pub fn position(&self) -> usize {
        self.position
    }

    /// Read up to `max_samples` further samples; an empty vector at the end.
    ///
    /// # Errors
    /// [`LogError::Wav`] if the file ends early or cannot be read.
    pub fn read_chunk(&mut self, max_samples: usize) -> Result<Vec<i16>> {
        let n = max_samples.min(self.len - self.position);
        let mut out = Vec::with_capacity(n);
        for s in self.samples.by_ref().take(n) {
            out.push(s.map_err(|e| wav_error(&self.path, e))?);
        }
        if out.len() < n {
            return Err(LogError::Wav {
                path: self.path.clone(),
                message: format!("truncated after {} samples", self.position + out.len()),
            });
        }
        self.position += n;
        Ok(out)
    }

    /// Read all remaining samples into a [`VibrationStream`] (whose
    /// `samples` start at [`VibrationReader::position`]'s sample when part
    /// was read already, with `start` adjusted accordingly).
    ///
    /// # Errors
    /// As [`VibrationReader::read_chunk`].
    pub fn read_all(mut self) -> Result<VibrationStream> {
        let first = self.position;
        let samples = self.read_chunk(usize::MAX)?;
        let offset_ns = (first as i128 * 1_000_000_000) / i128::from(self.sample_rate_hz.max(1));
        let start = Timestamp(
            self.start
                .0
                .saturating_add(offset_ns.min(i128::from(i64::MAX)) as i64),
        );
        Ok(VibrationStream {
            sample_rate_hz: self.sample_rate_hz,
            start,
            full_scale: self.full_scale,
            full_scale_unit: self.full_scale_unit,
            samples: VibrationSamples::Memory(samples),
        })
    }
}

impl VibrationReader {
    /// The stream this reader describes, its samples left in the file
    /// ([`VibrationSamples::Wav`]), for logs too long to hold in memory.
    pub fn into_file_backed(self) -> VibrationStream {
        VibrationStream {
            sample_rate_hz: self.sample_rate_hz,
            start: self.start,
            full_scale: self.full_scale,
            full_scale_unit: self.full_scale_unit,
            samples: VibrationSamples::Wav {
                path: self.path,
                len: self.len,
            },
        }
    }
}

/// Most samples one 16-bit mono WAV file holds (its data chunk length is a
/// `u32` of bytes): 13.5 h at 44.1 kHz.
pub const MAX_WAV_SAMPLES: u64 = (u32::MAX as u64 - 64) / 2;

/// Writes `vibration.wav` piece by piece (16-bit mono PCM), so a recording
/// of any length is never held in memory.
///
/// # Example
/// ```
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("vibration.wav");
/// let mut w = terra_log::VibrationWriter::create(&path, 8000)?;
/// w.write(&[1, -2, 3])?;
/// w.write(&[4])?;
/// let samples = w.finish()?;
/// assert_eq!(samples.len(), 4);
/// let mut r = terra_log::VibrationReader::open_wav(&path)?;
/// assert_eq!(r.read_chunk(10)?, vec![1, -2, 3, 4]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct VibrationWriter {
    path: PathBuf,
    writer: hound::WavWriter<std::io::BufWriter<File>>,
    written: u64,
}

impl std::fmt::Debug for VibrationWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VibrationWriter")
            .field("path", &self.path)
            .field("written", &self.written)
            .finish_non_exhaustive()
    }
}

impl VibrationWriter {
    /// Create (or replace) `path` for samples at `sample_rate_hz`.
    ///
    /// # Errors
    /// [`LogError`] naming the file.
    pub fn create(path: &Path, sample_rate_hz: u32) -> Result<Self> {
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: sample_rate_hz,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let writer = hound::WavWriter::create(path, spec).map_err(|e| wav_error(path, e))?;
        Ok(VibrationWriter {
            path: path.to_owned(),
            writer,
            written: 0,
        })
    }

    /// Append samples.
    ///
    /// # Errors
    /// [`LogError::Invalid`] past [`MAX_WAV_SAMPLES`]; [`LogError`] when the
    /// file cannot be written.
    pub fn write(&mut self, samples: &[i16]) -> Result<()> {
        let total = self.written + samples.len() as u64;
        if total > MAX_WAV_SAMPLES {
            return Err(LogError::invalid(
                &self.path,
                format!(
                    "more than {MAX_WAV_SAMPLES} samples do not fit one WAV file \
                     ({:.1} h at this rate); shorten the recording",
                    MAX_WAV_SAMPLES as f64
                        / f64::from(self.writer.spec().sample_rate.max(1))
                        / 3600.0
                ),
            ));
        }
        // Invariant: the count was checked above, so the u32 fits.
        let mut iw = self.writer.get_i16_writer(samples.len() as u32);
        for &s in samples {
            iw.write_sample(s);
        }
        iw.flush().map_err(|e| wav_error(&self.path, e))?;
        self.written = total;
        Ok(())
    }

    /// Samples written so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// Finish the header and close the file.
    ///
    /// # Errors
    /// [`LogError`] naming the file.
    pub fn finish(self) -> Result<VibrationSamples> {
        let path = self.path;
        self.writer.finalize().map_err(|e| wav_error(&path, e))?;
        Ok(VibrationSamples::Wav {
            len: self.written as usize,
            path,
        })
    }
}

fn wav_error(path: &Path, e: hound::Error) -> LogError {
    match e {
        // hound reports short reads as `Other` ("Failed to read enough bytes").
        hound::Error::IoError(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::UnexpectedEof | std::io::ErrorKind::Other
            ) =>
        {
            LogError::Wav {
                path: path.to_owned(),
                message: format!("truncated: {e}"),
            }
        }
        hound::Error::IoError(e) => LogError::io(path, e),
        e => LogError::Wav {
            path: path.to_owned(),
            message: e.to_string(),
        },
    }
}

/// Walk the RIFF chunks up to `fmt ` and reject a format chunk that would
/// make hound divide by zero (`block_align < channels`); hound checks the rest.
fn precheck_wav_fmt(path: &Path) -> Result<()> {
    use std::io::{Read, Seek, SeekFrom};
    const MAX_CHUNKS: usize = 64;
    let bad = |message: &str| LogError::Wav {
        path: path.to_owned(),
        message: message.to_owned(),
    };
    let mut f = File::open(path).map_err(|e| LogError::io(path, e))?;
    let mut riff = [0u8; 12];
    f.read_exact(&mut riff)
        .map_err(|_| bad("truncated RIFF header"))?;
    if &riff[..4] != b"RIFF" || &riff[8..] != b"WAVE" {
        return Err(bad("not a RIFF WAVE file"));
    }
    for _ in 0..MAX_CHUNKS {
        let mut head = [0u8; 8];
        f.read_exact(&mut head)
            .map_err(|_| bad("no fmt chunk before end of file"))?;
        let len = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
        if &head[..4] == b"fmt " {
            let mut fmt = [0u8; 16];
            f.read_exact(&mut fmt)
                .map_err(|_| bad("truncated fmt chunk"))?;
            let channels = u16::from_le_bytes([fmt[2], fmt[3]]);
            let block_align = u16::from_le_bytes([fmt[12], fmt[13]]);
            if channels == 0 || block_align < channels {
                return Err(bad("inconsistent fmt chunk (channels / block_align)"));
            }
            return Ok(());
        }
        // Chunks are padded to an even length.
        let skip = i64::from(len) + i64::from(len % 2);
        f.seek(SeekFrom::Current(skip))
            .map_err(|e| LogError::io(path, e))?;
    }
    Err(bad("no fmt chunk among the first chunks"))
}
