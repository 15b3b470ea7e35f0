//! The `[cameras]` scenario table: rates, sizes, mounting, stereo error
//! model and lighting (docs/scenarios.md, "Cameras").

use serde::{Deserialize, Serialize};

/// Cameras of a traverse scenario. Defaults are TORTOISE's (App. A, 5.1.3);
/// `enabled = false` (the default) renders nothing, so proprioceptive-only
/// experiments stay fast.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Render and log the cameras at all.
    pub enabled: bool,
    /// Stereo frame rate, Hz (thesis: 0.66); 0 = no stereo frames.
    pub stereo_rate_hz: f64,
    /// Belly-camera frame rate, Hz (thesis: 2); 0 = no belly frames.
    pub belly_rate_hz: f64,
    /// Stereo image width, px (thesis: 640).
    pub stereo_width_px: u32,
    /// Stereo image height, px (thesis: 480).
    pub stereo_height_px: u32,
    /// Stereo horizontal field of view, degrees.
    pub stereo_hfov_deg: f64,
    /// Stereo pitch below the body's forward axis, degrees.
    pub stereo_pitch_down_deg: f64,
    /// Height of the stereo pair's optical centres above flat terrain under
    /// the rover, m (thesis: 0.9).
    pub mast_height_m: f64,
    /// Stereo pair position ahead of the wheelbase centre, m.
    pub mast_forward_m: f64,
    /// Stereo baseline, m (thesis: 0.19).
    pub baseline_m: f64,
    /// Belly image width, px (thesis: 320).
    pub belly_width_px: u32,
    /// Belly image height, px (thesis: 240).
    pub belly_height_px: u32,
    /// Belly horizontal field of view, degrees (3.5-8 mm varifocal lens).
    pub belly_hfov_deg: f64,
    /// Stereo range beyond this distance (along the ray) is dropped, m
    /// (thesis App. A: 20 cm cells are resolvable to 8 m).
    pub max_range_m: f64,
    /// Where the logged range comes from: `"matched"` renders the right
    /// image too (same light, its own sensor noise) and runs terralearn's
    /// semi-global matcher on the pair, so dropouts, streaks and wrong
    /// matches come out of the images; `"model"` synthesizes range from the
    /// true geometry with the error model of `disparity_noise_px` and
    /// `texture_threshold` (cheaper: one image per frame).
    pub range: RangeSource,
    /// The matcher's parameters when `range = "matched"`
    /// (`[cameras.matcher]`, terra_vision's `StereoParams`).
    pub matcher: terra_vision::stereo::StereoParams,
    /// Standard deviation of the stereo disparity error, px (`range = "model"`).
    pub disparity_noise_px: f64,
    /// Range drops out where the mean absolute image gradient over a 7x7
    /// window of the left image is below this, gray levels per pixel
    /// (`range = "model"`).
    pub texture_threshold: f64,
    /// Image sensor noise, standard deviation in gray levels (0-255).
    pub pixel_noise_dn: f64,
    /// Truth gets a per-pixel class image every this many stereo frames (3.1.3.3).
    pub true_class_every: usize,
    /// Sun, sky and camera response of this data set.
    pub lighting: LightingSpec,
    /// How much the classes' colours overlap.
    pub appearance: AppearanceSpec,
}

impl Default for CameraSpec {
    fn default() -> Self {
        CameraSpec {
            enabled: false,
            stereo_rate_hz: 0.66,
            belly_rate_hz: 2.0,
            stereo_width_px: 640,
            stereo_height_px: 480,
            stereo_hfov_deg: 60.0,
            stereo_pitch_down_deg: 21.0,
            mast_height_m: 0.9,
            mast_forward_m: 0.1,
            baseline_m: 0.19,
            belly_width_px: 320,
            belly_height_px: 240,
            belly_hfov_deg: 70.0,
            max_range_m: 8.0,
            range: RangeSource::Model,
            matcher: terra_vision::stereo::StereoParams::default(),
            disparity_noise_px: 0.25,
            texture_threshold: 0.45,
            pixel_noise_dn: 1.5,
            true_class_every: 20,
            lighting: LightingSpec::default(),
            appearance: AppearanceSpec::default(),
        }
    }
}

/// Where a stereo frame's range comes from (`cameras.range`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RangeSource {
    /// Match the rendered left and right images.
    Matched,
    /// The error model over the true geometry.
    Model,
}

/// Class appearance difficulty (`[cameras.appearance]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AppearanceSpec {
    /// Colour overlap between classes, in [0, 1]: 0 keeps each class's own
    /// palette (gray sand, tan/orange rock, brown grass); larger values add,
    /// in patches of decimetres, damp and shell-strewn tan sand, weathered
    /// gray rock faces and sand showing between grass blades, up to this
    /// fraction of the other palette, so per-pixel colour alone no longer
    /// separates the classes. Texture and geometry are unchanged.
    pub color_overlap: f64,
}

impl Default for AppearanceSpec {
    fn default() -> Self {
        AppearanceSpec { color_overlap: 0.0 }
    }
}

/// Lighting of a data set, from overcast diffuse light (`direct_fraction`
/// near 0) to low direct sun (`direct_fraction` near 1, low
/// `sun_elevation_deg`, long cast shadows), plus the camera's exposure and
/// white balance, which change between data sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightingSpec {
    /// Sun elevation above the horizon, degrees.
    pub sun_elevation_deg: f64,
    /// Sun azimuth, degrees clockwise from the world x axis (rover start
    /// heading) seen from above: 0 = sun ahead, 90 = to the right, 180 = behind.
    pub sun_azimuth_deg: f64,
    /// Fraction of the light on flat ground that comes straight from the sun
    /// (the rest is diffuse sky light), in [0, 1].
    pub direct_fraction: f64,
    /// Exposure multiplier over the camera's auto-exposure for flat sand.
    pub exposure: f64,
    /// White-balance gains `[r, g, b]`.
    pub white_balance: [f64; 3],
    /// Log-normal per-data-set exposure scatter (standard deviation of ln).
    pub exposure_jitter: f64,
    /// Per-data-set white-balance gain scatter (standard deviation per channel).
    pub white_balance_jitter: f64,
}

impl Default for LightingSpec {
    fn default() -> Self {
        LightingSpec {
            sun_elevation_deg: 35.0,
            sun_azimuth_deg: 150.0,
            direct_fraction: 0.6,
            exposure: 1.0,
            white_balance: [1.0, 1.0, 1.0],
            exposure_jitter: 0.12,
            white_balance_jitter: 0.04,
        }
    }
}

impl CameraSpec {
    /// The first invalid key: `(key, value, expected)`.
    pub(crate) fn check(&self) -> Result<(), (String, String, String)> {
        let range = |key: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err((
                    format!("cameras.{key}"),
                    v.to_string(),
                    format!("a number in [{lo}, {hi}]"),
                ))
            }
        };
        range("stereo_rate_hz", self.stereo_rate_hz, 0.0, 30.0)?;
        range("belly_rate_hz", self.belly_rate_hz, 0.0, 30.0)?;
        range(
            "stereo_width_px",
            f64::from(self.stereo_width_px),
            8.0,
            4096.0,
        )?;
        range(
            "stereo_height_px",
            f64::from(self.stereo_height_px),
            8.0,
            4096.0,
        )?;
        range(
            "belly_width_px",
            f64::from(self.belly_width_px),
            8.0,
            4096.0,
        )?;
        range(
            "belly_height_px",
            f64::from(self.belly_height_px),
            8.0,
            4096.0,
        )?;
        range("stereo_hfov_deg", self.stereo_hfov_deg, 10.0, 150.0)?;
        range("belly_hfov_deg", self.belly_hfov_deg, 10.0, 150.0)?;
        range(
            "stereo_pitch_down_deg",
            self.stereo_pitch_down_deg,
            -10.0,
            80.0,
        )?;
        range("mast_height_m", self.mast_height_m, 0.2, 5.0)?;
        range("mast_forward_m", self.mast_forward_m, -1.0, 1.0)?;
        range("baseline_m", self.baseline_m, 0.01, 2.0)?;
        range("max_range_m", self.max_range_m, 0.5, 100.0)?;
        range("disparity_noise_px", self.disparity_noise_px, 0.0, 5.0)?;
        range("texture_threshold", self.texture_threshold, 0.0, 100.0)?;
        range("pixel_noise_dn", self.pixel_noise_dn, 0.0, 50.0)?;
        range("true_class_every", self.true_class_every as f64, 1.0, 1e6)?;
        range(
            "appearance.color_overlap",
            self.appearance.color_overlap,
            0.0,
            1.0,
        )?;
        let l = &self.lighting;
        range("lighting.sun_elevation_deg", l.sun_elevation_deg, 1.0, 90.0)?;
        range("lighting.sun_azimuth_deg", l.sun_azimuth_deg, -360.0, 360.0)?;
        range("lighting.direct_fraction", l.direct_fraction, 0.0, 1.0)?;
        range("lighting.exposure", l.exposure, 0.05, 20.0)?;
        range("lighting.exposure_jitter", l.exposure_jitter, 0.0, 1.0)?;
        range(
            "lighting.white_balance_jitter",
            l.white_balance_jitter,
            0.0,
            0.5,
        )?;
        for (k, &g) in l.white_balance.iter().enumerate() {
            range(&format!("lighting.white_balance[{k}]"), g, 0.1, 10.0)?;
        }
        if self.range == RangeSource::Matched {
            self.matcher.validate().map_err(|e| {
                (
                    "cameras.matcher".to_owned(),
                    format!("{:?}", self.matcher),
                    e.to_string(),
                )
            })?;
            if self.matcher.max_disparity >= self.stereo_width_px as usize {
                return Err((
                    "cameras.matcher.max_disparity".to_owned(),
                    self.matcher.max_disparity.to_string(),
                    format!(
                        "less than cameras.stereo_width_px ({})",
                        self.stereo_width_px
                    ),
                ));
            }
        }
        Ok(())
    }
}
