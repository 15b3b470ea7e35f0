//! `[class.appearance]`: how a terrain class looks to the cameras — its
//! palette, texture octaves, dark speckle, blade gaps and how it takes on
//! another class's tone under `cameras.appearance.color_overlap`
//! (docs/scenarios.md, "Class appearance"). The renderer reads only this;
//! a new field site's look is described in TOML alone.
//!
//! Noise fields are smooth value noise of a feature size (`scale_m`) and a
//! `seed`; two octaves of one class with the same seed and scale are the
//! same field. A faded octave (`fade = true`, the default) loses contrast
//! as the pixel footprint approaches its scale (far terrain shows no
//! texture finer than a pixel); an unfaded one keeps it (broad patches).

use serde::{Deserialize, Serialize};

use terra_core::TerrainClass;

/// One class's look.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassAppearance {
    /// Linear RGB albedo the texture multiplies, each in [0, 1].
    pub color: [f64; 3],
    /// A second colour mixed into `color` in smooth patches.
    pub mix: Option<ColorMix>,
    /// Brightness texture: the albedo times `1 + Σ strength · noise`.
    pub octaves: Vec<Octave>,
    /// Dark speckle: where a faded noise field exceeds `above`, the albedo
    /// times `factor`.
    pub speckle: Option<Speckle>,
    /// Blades with dark gaps between them (grass).
    pub blades: Option<Blades>,
    /// What this class looks like where colours overlap.
    pub overlap: Option<Overlap>,
}

impl Default for ClassAppearance {
    /// Mid gray with faint texture.
    fn default() -> Self {
        ClassAppearance {
            color: [0.5, 0.5, 0.5],
            mix: None,
            octaves: vec![
                Octave::faded(0.015, 0.12, 41),
                Octave::faded(0.06, 0.08, 42),
            ],
            speckle: None,
            blades: None,
            overlap: None,
        }
    }
}

/// A texture octave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Octave {
    /// Feature size, m (> 0).
    pub scale_m: f64,
    /// Contrast (noise in [-1, 1] times this).
    pub strength: f64,
    /// Which noise field.
    pub seed: u64,
    /// Fade with the pixel footprint (level of detail).
    #[serde(default = "yes")]
    pub fade: bool,
}

fn yes() -> bool {
    true
}

impl Octave {
    /// A faded octave.
    pub fn faded(scale_m: f64, strength: f64, seed: u64) -> Self {
        Octave {
            scale_m,
            strength,
            seed,
            fade: true,
        }
    }
}

/// A second colour mixed in patches: the weight of the class colour is
/// `0.5 + 0.5 n` with `n` unfaded noise of `scale_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColorMix {
    /// The other colour, linear RGB.
    pub color: [f64; 3],
    /// Patch size, m.
    pub scale_m: f64,
    /// Noise field.
    pub seed: u64,
}

/// Dark speckle (lichen, pits, shadowed grains).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Speckle {
    /// Speckle size, m.
    pub scale_m: f64,
    /// Noise field (faded).
    pub seed: u64,
    /// Noise level above which a point is speckle, in [-1, 1].
    pub above: f64,
    /// Albedo factor on speckle, in [0, 1].
    pub factor: f64,
}

/// Blades and the dark gaps between them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blades {
    /// The blade field: `b = Σ strength · noise` (faded octaves).
    pub octaves: Vec<Octave>,
    /// Where `b` is below this, a gap.
    pub below: f64,
    /// A gap's darkening at full resolution, in [0, 1].
    pub gap_darkness: f64,
    /// Blade brightening: albedo times `1 + highlight · b` off the gaps.
    pub highlight: f64,
    /// Footprint at which gaps are no longer resolved, m: gaps fade with
    /// `1 - footprint / gap_scale_m`, and the albedo darkens by
    /// `far_darkening` as they do (the average of blades and gaps).
    pub gap_scale_m: f64,
    /// See `gap_scale_m`, in [0, 1].
    pub far_darkening: f64,
}

/// The look a class takes on where colours overlap, in decimetre patches
/// (a weight field of two unfaded octaves, `scale_m` and `0.3 scale_m`,
/// seeds `seed` and `seed + 1`), up to `cameras.appearance.color_overlap`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Overlap {
    /// What shows in the patches.
    pub toward: OverlapToward,
    /// Patch size, m.
    pub scale_m: f64,
    /// Patch field.
    pub seed: u64,
}

/// What a class's overlap patches show.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum OverlapToward {
    /// A tint at the class's own brightness: `color · luma(own) / luma_ref`
    /// (damp, shell-strewn tan sand).
    Tint {
        /// Linear RGB.
        color: [f64; 3],
        /// Luma at which `color` applies as given.
        luma_ref: f64,
    },
    /// A neutral gray at the class's own luma, `[1.02, 1, 0.95] · luma`
    /// (weathered faces).
    Gray,
    /// Another class showing through at pixel scale, `amount` of it where
    /// a faded noise field of `scale_m` is high (sand between blades).
    Class {
        /// The class that shows.
        class: TerrainClass,
        /// Its amount, in [0, 1].
        amount: f64,
        /// Grain of the showing-through, m.
        scale_m: f64,
        /// Its noise field.
        seed: u64,
    },
}

impl ClassAppearance {
    /// The first invalid key below `prefix`: `(key, value, expected)`.
    pub(crate) fn check(&self, prefix: &str) -> Result<(), (String, String, String)> {
        let bad = |key: &str, v: f64, expected: &str| {
            Err((
                format!("{prefix}.{key}"),
                v.to_string(),
                expected.to_owned(),
            ))
        };
        let unit = |key: &str, v: f64| {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                bad(key, v, "a number in [0, 1]")
            }
        };
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 100.0 {
                Ok(())
            } else {
                bad(key, v, "a size in (0, 100] m")
            }
        };
        let finite = |key: &str, v: f64| {
            if v.is_finite() && v.abs() <= 100.0 {
                Ok(())
            } else {
                bad(key, v, "a finite number in [-100, 100]")
            }
        };
        let octaves = |key: &str, list: &[Octave]| -> Result<(), (String, String, String)> {
            for (i, o) in list.iter().enumerate() {
                positive(&format!("{key}[{i}].scale_m"), o.scale_m)?;
                finite(&format!("{key}[{i}].strength"), o.strength)?;
            }
            Ok(())
        };
        for (k, &c) in self.color.iter().enumerate() {
            unit(&format!("color[{k}]"), c)?;
        }
        if let Some(m) = &self.mix {
            for (k, &c) in m.color.iter().enumerate() {
                unit(&format!("mix.color[{k}]"), c)?;
            }
            positive("mix.scale_m", m.scale_m)?;
        }
        octaves("octaves", &self.octaves)?;
        if let Some(s) = &self.speckle {
            positive("speckle.scale_m", s.scale_m)?;
            finite("speckle.above", s.above)?;
            unit("speckle.factor", s.factor)?;
        }
        if let Some(b) = &self.blades {
            octaves("blades.octaves", &b.octaves)?;
            finite("blades.below", b.below)?;
            unit("blades.gap_darkness", b.gap_darkness)?;
            finite("blades.highlight", b.highlight)?;
            positive("blades.gap_scale_m", b.gap_scale_m)?;
            unit("blades.far_darkening", b.far_darkening)?;
        }
        if let Some(o) = &self.overlap {
            positive("overlap.scale_m", o.scale_m)?;
            match &o.toward {
                OverlapToward::Tint { color, luma_ref } => {
                    for (k, &c) in color.iter().enumerate() {
                        unit(&format!("overlap.toward.tint.color[{k}]"), c)?;
                    }
                    if !(luma_ref.is_finite() && *luma_ref > 0.0 && *luma_ref <= 1.0) {
                        return bad(
                            "overlap.toward.tint.luma_ref",
                            *luma_ref,
                            "a luma in (0, 1]",
                        );
                    }
                }
                OverlapToward::Gray => {}
                OverlapToward::Class {
                    amount, scale_m, ..
                } => {
                    unit("overlap.toward.class.amount", *amount)?;
                    positive("overlap.toward.class.scale_m", *scale_m)?;
                }
            }
        }
        Ok(())
    }
}
