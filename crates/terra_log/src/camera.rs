//! Camera frames: stereo left images + range, belly images, true class images.
//!
//! Layout inside a log folder (docs/log-format.md, "Cameras"):
//!
//! * `stereo/frames.npy` — float64 `(N, 1)`, time `t_s` of stereo frame `k` in row `k`;
//! * `stereo/NNNNNN_left.png` — left image, 8-bit RGB, size of the
//!   `stereo_left` entry of [`Manifest::cameras`];
//! * `stereo/NNNNNN_range.npy` — float32 `(H, W, 3)`: the 3-D point seen by
//!   each left pixel in the **left camera frame** (x right, y down, z forward),
//!   metres; NaN in all three where stereo gave no range;
//! * `belly/frames.npy`, `belly/NNNNNN.png` — belly camera, 8-bit RGB;
//! * `truth/stereo/NNNNNN_class.npy` — uint8 `(H, W)`, the true
//!   [`terra_core::TerrainClass::code`] per stereo pixel (255 = sky / none),
//!   for every 20th stereo frame (3.1.3.3). **Truth**: for `terra_eval` only.
//!
//! `NNNNNN` is the zero-padded frame index `k` (row of `frames.npy`).
//! The images are large, so [`crate::SensorLog`] holds only the frame times
//! ([`crate::SensorLog::stereo_frames`], [`crate::SensorLog::belly_frames`]);
//! read a frame's pixels with [`read_stereo_frame`] / [`read_belly_frame`].

use std::path::{Path, PathBuf};

use ndarray::Array3;

use crate::manifest::{CameraInfo, Manifest};
use crate::npy::{read_array_nd, write_array_nd};
use crate::{LogError, Result};

/// [`CameraInfo::name`] of the stereo pair's left camera (the reference of range).
pub const STEREO_CAMERA: &str = "stereo_left";
/// [`CameraInfo::name`] of the belly camera.
pub const BELLY_CAMERA: &str = "belly";
/// Folder of the stereo frames.
pub const STEREO_DIR: &str = "stereo";
/// Folder of the belly-camera frames.
pub const BELLY_DIR: &str = "belly";
/// Name of the per-camera frame-time file inside its folder.
pub const FRAMES_FILE: &str = "frames.npy";
/// Nominal stereo frame rate of TORTOISE's Videre pair, Hz (5.1.3).
pub const STEREO_RATE_HZ: f64 = 0.66;
/// Every how many stereo frames the truth holds a per-pixel class image (3.1.3.3).
pub const TRUE_CLASS_EVERY: usize = 20;

/// One stereo frame's pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoFrame {
    /// Left image, shape `(height, width, 3)`, 8-bit RGB.
    pub left_rgb: Array3<u8>,
    /// Range as 3-D points in the left camera frame, metres, shape
    /// `(height, width, 3)`; NaN where there is no range.
    pub points_in_camera_m: Array3<f32>,
}

impl StereoFrame {
    /// Whether pixel `(row, col)` has range.
    pub fn has_range(&self, row: usize, col: usize) -> bool {
        self.points_in_camera_m
            .get((row, col, 2))
            .is_some_and(|z| z.is_finite())
    }
}

/// Path of stereo left image `k`.
pub fn stereo_left_path(dir: &Path, k: usize) -> PathBuf {
    dir.join(STEREO_DIR).join(format!("{k:06}_left.png"))
}

/// Path of stereo range `k`.
pub fn stereo_range_path(dir: &Path, k: usize) -> PathBuf {
    dir.join(STEREO_DIR).join(format!("{k:06}_range.npy"))
}

/// Path of stereo right image `k` (format v3, a camera with
/// `stereo_baseline_m`).
pub fn stereo_right_path(dir: &Path, k: usize) -> PathBuf {
    dir.join(STEREO_DIR).join(format!("{k:06}_right.png"))
}

/// Path of belly image `k`.
pub fn belly_path(dir: &Path, k: usize) -> PathBuf {
    dir.join(BELLY_DIR).join(format!("{k:06}.png"))
}

fn camera<'a>(dir: &Path, manifest: &'a Manifest, name: &str) -> Result<&'a CameraInfo> {
    manifest
        .cameras
        .iter()
        .find(|c| c.name == name)
        .ok_or_else(|| {
            LogError::invalid(
                dir.join(crate::MANIFEST_FILE),
                format!("cameras: no camera named {name:?}; this log has no such frames"),
            )
        })
}

fn check_size(path: &Path, shape: &[usize], info: &CameraInfo) -> Result<()> {
    let (h, w) = (info.height_px as usize, info.width_px as usize);
    if shape.len() < 2 || shape[0] != h || shape[1] != w {
        return Err(LogError::Shape {
            path: path.to_owned(),
            found: shape.to_vec(),
            expected: format!(
                "({h}, {w}, ...) as camera {:?} in manifest.json says",
                info.name
            ),
        });
    }
    Ok(())
}

/// A size mismatch of a frame is as much the manifest's fault as the
/// frame's: name the manifest the size came from too (found by the issue
/// 16 harness: a corrupt camera height gave an error naming only the PNG).
fn sized_by_manifest<T>(dir: &Path, name: &str, r: Result<T>) -> Result<T> {
    r.map_err(|e| match e {
        LogError::Shape {
            path,
            found,
            expected,
        } => LogError::Shape {
            path,
            found,
            expected: format!(
                "{expected} as camera {name:?} in {} says",
                dir.join(crate::MANIFEST_FILE).display()
            ),
        },
        e => e,
    })
}

/// Create the parent folder of `path`.
pub fn create_parent(path: &Path) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| LogError::io(parent, e))?;
    }
    Ok(())
}

/// Encode an `(H, W, 3)` RGB array as PNG bytes. Deterministic: the same
/// pixels always give the same bytes (fixed compression and filter).
///
/// # Errors
/// [`LogError::Invalid`] if the array is not `(H, W, 3)` or the encoder fails.
pub fn encode_png_rgb(path_for_errors: &Path, rgb: &Array3<u8>) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let (h, w, c) = rgb.dim();
    if c != 3 || h == 0 || w == 0 {
        return Err(LogError::invalid(
            path_for_errors,
            format!(
                "image must be (H, W, 3) RGB with H, W >= 1, got {:?}",
                rgb.dim()
            ),
        ));
    }
    let data = rgb.as_standard_layout();
    let bytes = data.as_slice().unwrap_or(&[]);
    let mut out = Vec::with_capacity(h * w * 2);
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Sub,
    );
    encoder
        .write_image(bytes, w as u32, h as u32, image::ExtendedColorType::Rgb8)
        .map_err(|e| LogError::invalid(path_for_errors, format!("cannot encode PNG: {e}")))?;
    Ok(out)
}

/// Write an RGB PNG.
fn write_png(path: &Path, rgb: &Array3<u8>) -> Result<()> {
    let bytes = encode_png_rgb(path, rgb)?;
    create_parent(path)?;
    std::fs::write(path, bytes).map_err(|e| LogError::io(path, e))
}

/// Most a deflate stream can expand: 1032 output bytes per input byte
/// (RFC 1951's longest match, 258 bytes, from a 2-bit code, bounded in
/// practice by zlib at 1032:1).
pub const MAX_DEFLATE_RATIO: u64 = 1032;

/// Check that the pixels a PNG's header announces fit in the compressed
/// data it holds, so decoding never allocates for pixels that are not
/// there (a 100-byte file claiming 20000 x 20000 pixels is an error, not a
/// 1.2 GB buffer). `bytes` is the whole file; files that are not PNG pass
/// (the decoder reports them).
///
/// # Errors
/// [`LogError::Invalid`] naming `path` when the announced raw image
/// (rows with their filter byte) exceeds [`MAX_DEFLATE_RATIO`] times the
/// `IDAT` bytes present.
///
/// ```
/// let path = std::path::Path::new("frame.png");
/// let rgb = ndarray::Array3::<u8>::zeros((4, 5, 3));
/// let mut png = terra_log::camera::encode_png_rgb(path, &rgb)?;
/// terra_log::camera::check_png_size(path, &png)?;
/// png[16..20].copy_from_slice(&100_000u32.to_be_bytes()); // IHDR width
/// let err = terra_log::camera::check_png_size(path, &png).unwrap_err();
/// assert!(err.to_string().contains("frame.png"), "{err}");
/// # Ok::<(), terra_log::LogError>(())
/// ```
pub fn check_png_size(path: &Path, bytes: &[u8]) -> Result<()> {
    const SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
    if bytes.len() < 33 || &bytes[..8] != SIGNATURE || &bytes[12..16] != b"IHDR" {
        return Ok(());
    }
    let be =
        |at: usize| u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let (w, h) = (u64::from(be(16)), u64::from(be(20)));
    let (depth, colour) = (u64::from(bytes[24]), bytes[25]);
    let channels: u64 = match colour {
        0 | 3 => 1,
        4 => 2,
        2 => 3,
        // 6 (RGBA), and unknown types at the widest.
        _ => 4,
    };
    let raw = h.saturating_mul(
        1 + w
            .saturating_mul(channels)
            .saturating_mul(depth.max(1))
            .div_ceil(8),
    );
    let mut idat = 0u64;
    let mut off = 8usize;
    while off + 8 <= bytes.len() {
        let len = be(off) as usize;
        if &bytes[off + 4..off + 8] == b"IDAT" {
            idat += len.min(bytes.len() - off - 8) as u64;
        }
        off = off.saturating_add(12).saturating_add(len);
    }
    if raw > MAX_DEFLATE_RATIO.saturating_mul(idat) {
        return Err(LogError::invalid(
            path,
            format!(
                "PNG header announces {w} x {h} pixels ({raw} bytes raw), more than the \
                 {idat} compressed bytes present can hold: truncated or corrupt"
            ),
        ));
    }
    Ok(())
}

/// Read an 8-bit RGB PNG of exactly `(height, width)`.
///
/// # Errors
/// [`LogError::Missing`], [`LogError::Invalid`] for a file that is not an
/// 8-bit RGB PNG, [`LogError::Shape`] for the wrong size.
pub fn read_png_rgb(path: &Path, expected_hw: Option<(usize, usize)>) -> Result<Array3<u8>> {
    let bytes = crate::read::read_bytes(path, "camera frame file")?;
    check_png_size(path, &bytes)?;
    let decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(&bytes))
        .map_err(|e| LogError::invalid(path, format!("not a valid PNG: {e}")))?;
    use image::ImageDecoder;
    let color = decoder.color_type();
    if color != image::ColorType::Rgb8 {
        return Err(LogError::invalid(
            path,
            format!("PNG is {color:?}; camera frames must be 8-bit RGB (Rgb8)"),
        ));
    }
    let (w, h) = decoder.dimensions();
    let (w, h) = (w as usize, h as usize);
    if let Some((eh, ew)) = expected_hw
        && (eh, ew) != (h, w)
    {
        return Err(LogError::Shape {
            path: path.to_owned(),
            found: vec![h, w, 3],
            expected: format!("({eh}, {ew}, 3)"),
        });
    }
    let mut buf = vec![0u8; h * w * 3];
    decoder
        .read_image(&mut buf)
        .map_err(|e| LogError::invalid(path, format!("cannot decode PNG: {e}")))?;
    Array3::from_shape_vec((h, w, 3), buf)
        .map_err(|e| LogError::invalid(path, format!("PNG size mismatch: {e}")))
}

/// Write stereo frame `k` (left PNG and range `.npy`). The caller also lists
/// the frame's time in [`crate::SensorLog::stereo_frames`] and the camera in
/// the manifest; sizes are checked against that entry.
///
/// # Errors
/// [`LogError::Invalid`] if the manifest lacks the stereo camera,
/// [`LogError::Shape`] for a frame of the wrong size, [`LogError::Io`].
pub fn write_stereo_frame(
    dir: &Path,
    manifest: &Manifest,
    k: usize,
    frame: &StereoFrame,
) -> Result<()> {
    let info = camera(dir, manifest, STEREO_CAMERA)?;
    let lpath = stereo_left_path(dir, k);
    let rpath = stereo_range_path(dir, k);
    check_size(&lpath, frame.left_rgb.shape(), info)?;
    check_size(&rpath, frame.points_in_camera_m.shape(), info)?;
    if frame.points_in_camera_m.dim().2 != 3 {
        return Err(LogError::Shape {
            path: rpath,
            found: frame.points_in_camera_m.shape().to_vec(),
            expected: "(H, W, 3)".to_owned(),
        });
    }
    write_png(&lpath, &frame.left_rgb)?;
    write_array_nd(&rpath, &frame.points_in_camera_m)
}

/// Read stereo frame `k`, checking sizes against the manifest.
///
/// # Errors
/// [`LogError`] naming the file: missing, not an 8-bit RGB PNG, wrong size,
/// bad `.npy`.
pub fn read_stereo_frame(dir: &Path, manifest: &Manifest, k: usize) -> Result<StereoFrame> {
    let info = camera(dir, manifest, STEREO_CAMERA)?;
    let (h, w) = (info.height_px as usize, info.width_px as usize);
    let left_rgb = sized_by_manifest(
        dir,
        STEREO_CAMERA,
        read_png_rgb(&stereo_left_path(dir, k), Some((h, w))),
    )?;
    let points_in_camera_m = sized_by_manifest(
        dir,
        STEREO_CAMERA,
        read_array_nd::<f32, ndarray::Ix3>(
            &stereo_range_path(dir, k),
            &[Some(h), Some(w), Some(3)],
        ),
    )?;
    Ok(StereoFrame {
        left_rgb,
        points_in_camera_m,
    })
}

/// One stereo frame as a stereo rig logs it (format v3): the left image,
/// the right image when the camera has a baseline and the file exists, and
/// the range when its file exists (a rig may log only the pair and leave
/// matching to the reader; at least one of the two is present).
#[derive(Debug, Clone, PartialEq)]
pub struct StereoPairFrame {
    /// Left image, `(height, width, 3)`.
    pub left_rgb: Array3<u8>,
    /// Right image of the rectified pair, `(height, width, 3)`.
    pub right_rgb: Option<Array3<u8>>,
    /// Range in the left camera frame, `(height, width, 3)`, NaN = none.
    pub points_in_camera_m: Option<Array3<f32>>,
}

/// Write the right image of stereo frame `k` (format v3).
///
/// # Errors
/// [`LogError::Invalid`] when the stereo camera has no `stereo_baseline_m`
/// (the log could not say where the right camera is), [`LogError::Shape`]
/// for an image of the wrong size, [`LogError::Io`].
pub fn write_stereo_right(
    dir: &Path,
    manifest: &Manifest,
    k: usize,
    rgb: &Array3<u8>,
) -> Result<()> {
    let info = camera(dir, manifest, STEREO_CAMERA)?;
    let path = stereo_right_path(dir, k);
    if info.stereo_baseline_m.is_none() {
        return Err(LogError::invalid(
            &path,
            format!(
                "the {STEREO_CAMERA:?} camera has no stereo_baseline_m: a right image needs one"
            ),
        ));
    }
    check_size(&path, rgb.shape(), info)?;
    write_png(&path, rgb)
}

/// Read stereo frame `k` with whatever of the pair and range it has.
///
/// # Errors
/// [`LogError`] naming the file: the left image missing or bad, a right
/// image or range file that is there but bad, or neither a range nor
/// (for a camera with a baseline) a right image.
pub fn read_stereo_pair(dir: &Path, manifest: &Manifest, k: usize) -> Result<StereoPairFrame> {
    let info = camera(dir, manifest, STEREO_CAMERA)?;
    let (h, w) = (info.height_px as usize, info.width_px as usize);
    let sized = |r| sized_by_manifest(dir, STEREO_CAMERA, r);
    let left_rgb = sized(read_png_rgb(&stereo_left_path(dir, k), Some((h, w))))?;
    let rpath = stereo_right_path(dir, k);
    let right_rgb = if info.stereo_baseline_m.is_some() && rpath.exists() {
        Some(sized(read_png_rgb(&rpath, Some((h, w))))?)
    } else {
        None
    };
    let range_path = stereo_range_path(dir, k);
    let points_in_camera_m = if range_path.exists() || right_rgb.is_none() {
        // Without a right image the range is required: reading it names
        // the missing file.
        Some(sized_by_manifest(
            dir,
            STEREO_CAMERA,
            read_array_nd::<f32, ndarray::Ix3>(&range_path, &[Some(h), Some(w), Some(3)]),
        )?)
    } else {
        None
    };
    Ok(StereoPairFrame {
        left_rgb,
        right_rgb,
        points_in_camera_m,
    })
}

/// Write belly frame `k` (RGB PNG).
///
/// # Errors
/// As [`write_stereo_frame`].
pub fn write_belly_frame(
    dir: &Path,
    manifest: &Manifest,
    k: usize,
    rgb: &Array3<u8>,
) -> Result<()> {
    let info = camera(dir, manifest, BELLY_CAMERA)?;
    let path = belly_path(dir, k);
    check_size(&path, rgb.shape(), info)?;
    write_png(&path, rgb)
}

/// Read belly frame `k`.
///
/// # Errors
/// As [`read_stereo_frame`].
pub fn read_belly_frame(dir: &Path, manifest: &Manifest, k: usize) -> Result<Array3<u8>> {
    let info = camera(dir, manifest, BELLY_CAMERA)?;
    sized_by_manifest(
        dir,
        BELLY_CAMERA,
        read_png_rgb(
            &belly_path(dir, k),
            Some((info.height_px as usize, info.width_px as usize)),
        ),
    )
}

/// Write `folder/frames.npy`.
pub(crate) fn write_frame_times(
    dir: &Path,
    folder: &str,
    times: &[terra_core::Timestamp],
) -> Result<()> {
    let path = dir.join(folder).join(FRAMES_FILE);
    create_parent(&path)?;
    let rows = times.iter().map(|&t| vec![crate::secs::secs_f64(t)]);
    crate::npy::write_array2(&path, &crate::npy::rows_to_array(rows, 1))
}

/// Read `folder/frames.npy`.
pub(crate) fn read_frame_times(dir: &Path, folder: &str) -> Result<Vec<terra_core::Timestamp>> {
    let path = dir.join(folder).join(FRAMES_FILE);
    let a = crate::npy::read_array2::<f64>(&path, Some(1))?;
    let mut out = Vec::with_capacity(a.nrows());
    for (k, &t) in a.column(0).iter().enumerate() {
        if !t.is_finite() {
            return Err(LogError::invalid(&path, format!("row {k}: t_s is {t}")));
        }
        out.push(terra_core::Timestamp::from_secs_f64(t));
    }
    Ok(out)
}

/// Check the camera entries of a manifest against the frame lists.
pub(crate) fn validate_cameras(dir: &Path, log: &crate::SensorLog) -> Result<()> {
    let m = &log.manifest;
    let mpath = dir.join(crate::MANIFEST_FILE);
    for (i, c) in m.cameras.iter().enumerate() {
        let bad = |msg: String| {
            Err(LogError::invalid(
                &mpath,
                format!("cameras[{i}] ({:?}): {msg}", c.name),
            ))
        };
        if m.cameras[..i].iter().any(|o| o.name == c.name) {
            return bad("camera listed twice".into());
        }
        let expected_folder = match c.name.as_str() {
            STEREO_CAMERA => STEREO_DIR,
            BELLY_CAMERA => BELLY_DIR,
            other => {
                return bad(format!(
                    "unknown camera name {other:?}; expected {STEREO_CAMERA:?} or {BELLY_CAMERA:?}"
                ));
            }
        };
        if c.folder != expected_folder {
            return bad(format!(
                "folder must be {expected_folder:?}, not {:?}",
                c.folder
            ));
        }
        if c.width_px == 0 || c.height_px == 0 {
            return bad(format!("image size {}x{} px", c.width_px, c.height_px));
        }
        for (name, v) in [("fx_px", c.fx_px), ("fy_px", c.fy_px)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} = {v} must be finite and > 0"));
            }
        }
        if !(c.cx_px.is_finite() && c.cy_px.is_finite()) {
            return bad("principal point must be finite".into());
        }
        if !(c.rate_hz.is_finite() && c.rate_hz > 0.0) {
            return bad(format!("rate_hz = {} must be > 0", c.rate_hz));
        }
        if let Some(b) = c.stereo_baseline_m {
            if c.name != STEREO_CAMERA {
                return bad(format!(
                    "stereo_baseline_m belongs to the {STEREO_CAMERA:?} camera only"
                ));
            }
            if !(b.is_finite() && b > 0.0) {
                return bad(format!("stereo_baseline_m = {b} must be finite and > 0"));
            }
        }
        let q = c.body_from_camera.rotation_wxyz;
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        let is_unit = (norm - 1.0).abs() < 1e-6;
        if !is_unit
            || c.body_from_camera
                .translation_m
                .iter()
                .any(|x| !x.is_finite())
        {
            return bad(format!(
                "body_from_camera must be a finite translation and a unit quaternion (|q| = {norm})"
            ));
        }
    }
    let span = m.time_span;
    for (name, frames) in [
        (STEREO_CAMERA, &log.stereo_frames),
        (BELLY_CAMERA, &log.belly_frames),
    ] {
        let listed = m.cameras.iter().any(|c| c.name == name);
        match frames {
            Some(times) => {
                if !listed {
                    return Err(LogError::invalid(
                        &mpath,
                        format!("the log has {name} frames but cameras lists no {name:?} entry"),
                    ));
                }
                let folder = if name == STEREO_CAMERA {
                    STEREO_DIR
                } else {
                    BELLY_DIR
                };
                let path = dir.join(folder).join(FRAMES_FILE);
                crate::validate::check_times(&path, &mpath, times, span, None)?;
            }
            None if listed => {
                return Err(LogError::invalid(
                    &mpath,
                    format!("cameras lists {name:?} but the log has no frame list for it"),
                ));
            }
            None => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_encoding_is_deterministic_and_round_trips() -> Result<()> {
        let dir = tempfile::tempdir().map_err(|e| LogError::io("tempdir", e))?;
        let rgb = Array3::from_shape_fn((5, 7, 3), |(r, c, k)| (r * 31 + c * 7 + k * 90) as u8);
        let p = dir.path().join("a.png");
        let a = encode_png_rgb(&p, &rgb)?;
        let b = encode_png_rgb(&p, &rgb)?;
        assert_eq!(a, b);
        write_png(&p, &rgb)?;
        assert_eq!(read_png_rgb(&p, Some((5, 7)))?, rgb);
        assert!(matches!(
            read_png_rgb(&p, Some((7, 5))),
            Err(LogError::Shape { .. })
        ));
        Ok(())
    }
}
