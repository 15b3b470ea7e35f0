//! The terrain property map (thesis 1.4.2, 5.2.2.5, Figs. 5-12 to 5-14).
//!
//! 20 cm cells fixed in the inertial frame (`PatchIndex` keys of
//! `terra_core::grid`; the frame is `[forward, right, down]` from the rover
//! start, 3.1.2.1.3). A cell exists once anything is known about it, and
//! stores a fixed-size summary, so memory is proportional to the mapped
//! area, never to the number of frames:
//!
//! * topography — mean, min and max height and the number of range points
//!   over every frame that saw the cell (running sums). Heights are
//!   `height_m = -down`, metres, in the inertial frame (up positive);
//! * the geometry features (slope, plane residual, height variance, height
//!   range; Table E-2) of the latest frame that had them;
//! * where the wheel touched it: the proprioceptive class and DP/W bounds
//!   ([`ProprioCell`], the italic letters of Fig. 5-13); the latest
//!   [`TerrainMap::set_proprio`] call wins (label agreement across segments
//!   is [`crate::PatchLabels`]' job, upstream);
//! * the class probabilities `[P(class 0), …, P(class k-1), P(Unknown)]`
//!   from the **latest** classification of it, with its time, and their
//!   fusion ([`Fused`]): for traction classes A..E the conservative DP/W of
//!   5.2.2.5 ([`crate::fusion`]). A classification comes from a stereo frame
//!   ([`TerrainMap::update_from_frame`]: the frame's own view) or from a
//!   re-classification of a remembered view after a retrain
//!   ([`TerrainMap::reclassify`]: classified at `time`, view seen at
//!   [`CellPrediction::seen`]).
//!
//! ## Order of observations
//! A patch's answer does not depend on the order in which its
//! observations are applied: topography is a sum, geometry and prediction
//! are those of the latest time. For predictions "latest" is the largest
//! `(time, seen)` pair: a frame's classification at `t` and a
//! re-classification at `t` of a view seen earlier are ordered by `seen`,
//! so the frame's own, newer view wins. Give one observation per patch
//! per `(time, seen)`; two with the same pair are merged as if applied in
//! call order.
//!
//! The class set is a runtime [`ClassLegend`], so the 5.2 learner (A..E
//! with conservative DP/W) and the 5.1 learner (sand / beach grass / rock,
//! most probable class, no DP/W) use the same map.
//!
//! The map is in the frame of the **pose estimate**: producers compute patch
//! indices from the estimated pose. Rendering and export live in
//! `terra_eval`; [`TerrainMap::layers`] gives dense arrays for them.

use std::collections::BTreeMap;

use terra_core::appearance::{GEOMETRY_DIM, PatchAppearance};
use terra_core::grid::PatchIndex;
use terra_core::learn::argmax;
use terra_core::{TerrainPrediction, Timestamp, TractionClass};

use crate::fusion::{
    ConservativeDpw, conservative_dpw, traction_letter, validate_confidence, validate_probabilities,
};
use crate::{MapError, Result};

/// Class code of "no data" in [`MapLayers`] code layers.
pub const NO_CLASS_CODE: u8 = u8::MAX;
/// Largest number of cells [`TerrainMap::layers`] will allocate (a guard
/// against a stray far patch making a huge bounding box).
pub const MAX_LAYER_CELLS: usize = 1 << 24;

/// How a cell's class probabilities become one class and one number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fusion {
    /// 5.2.2.5: the conservative DP/W at `confidence` from each class's
    /// DP/W lower end; the class is the one whose lower end it is, or
    /// *Unknown*.
    ConservativeDpw {
        /// Thesis 0.8.
        confidence: f64,
    },
    /// The most probable entry (including *Unknown*); no DP/W.
    MostProbable,
}

/// One class of a [`ClassLegend`].
#[derive(Debug, Clone, PartialEq)]
pub struct LegendClass {
    /// Name (`"A"`, `"sand"`).
    pub name: String,
    /// Letter drawn in the plan view.
    pub letter: char,
}

/// The classes a map's probabilities refer to, then *Unknown* (letter
/// `'U'`, always last), and how they are fused.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassLegend {
    classes: Vec<LegendClass>,
    fusion: Fusion,
}

impl ClassLegend {
    /// Traction classes A..E of Table 5-3 with the conservative DP/W at
    /// `confidence` (thesis 0.8): the 5.2 learner.
    ///
    /// # Errors
    /// [`MapError::InvalidConfidence`].
    pub fn traction(confidence: f64) -> Result<Self> {
        validate_confidence(confidence)?;
        Ok(ClassLegend {
            classes: TractionClass::ALL
                .iter()
                .map(|&c| LegendClass {
                    name: traction_letter(c).to_string(),
                    letter: traction_letter(c),
                })
                .collect(),
            fusion: Fusion::ConservativeDpw { confidence },
        })
    }

    /// Named classes, most probable class wins, no DP/W (e.g. the 5.1
    /// learner: `[("sand", 'S'), ("beach_grass", 'G'), ("rock", 'R')]`).
    ///
    /// # Errors
    /// [`MapError::InvalidConfig`] if empty, more than 254 classes, or a
    /// letter repeats or is `'U'` (reserved for *Unknown*).
    pub fn named(classes: &[(&str, char)]) -> Result<Self> {
        if classes.is_empty() || classes.len() >= usize::from(NO_CLASS_CODE) {
            return Err(MapError::InvalidConfig(format!(
                "class legend: {} classes given, need 1..=254",
                classes.len()
            )));
        }
        for (i, (name, letter)) in classes.iter().enumerate() {
            if *letter == 'U' || classes[..i].iter().any(|(_, l)| l == letter) {
                return Err(MapError::InvalidConfig(format!(
                    "class legend: letter {letter:?} of {name:?} repeats or is 'U' (reserved for Unknown)"
                )));
            }
        }
        Ok(ClassLegend {
            classes: classes
                .iter()
                .map(|(name, letter)| LegendClass {
                    name: (*name).to_string(),
                    letter: *letter,
                })
                .collect(),
            fusion: Fusion::MostProbable,
        })
    }

    /// The classes, without *Unknown*.
    pub fn classes(&self) -> &[LegendClass] {
        &self.classes
    }

    /// The fusion rule.
    pub fn fusion(&self) -> Fusion {
        self.fusion
    }

    /// Length of a probability vector: classes + 1 (*Unknown* last).
    pub fn probability_len(&self) -> usize {
        self.classes.len() + 1
    }

    /// Code of *Unknown* (= number of classes).
    pub fn unknown_code(&self) -> u8 {
        // Invariant: at most 254 classes (constructors).
        self.classes.len() as u8
    }

    /// Letters by code: every class's letter, then `'U'`.
    pub fn letters(&self) -> Vec<char> {
        self.classes
            .iter()
            .map(|c| c.letter)
            .chain(std::iter::once('U'))
            .collect()
    }

    /// Fuse one probability vector.
    ///
    /// # Errors
    /// [`MapError::InvalidProbabilities`] if it is not a probability vector
    /// of [`Self::probability_len`] entries.
    pub fn fuse(&self, probabilities: &[f64]) -> Result<Fused> {
        if probabilities.len() != self.probability_len() {
            return Err(MapError::InvalidProbabilities(format!(
                "{} probabilities given, the legend needs {}",
                probabilities.len(),
                self.probability_len()
            )));
        }
        validate_probabilities(probabilities)?;
        match self.fusion {
            Fusion::ConservativeDpw { confidence } => {
                let mut p = [0.0; 6];
                p.copy_from_slice(probabilities);
                let c = conservative_dpw(&p, confidence)?;
                Ok(Fused {
                    code: c.class().map_or(self.unknown_code(), |k| k.index() as u8),
                    conservative: Some(c),
                })
            }
            Fusion::MostProbable => {
                let best = argmax(probabilities.iter().copied()).map_or(0, |b| b.0);
                Ok(Fused {
                    // Invariant: best < probability_len() <= 255.
                    code: best as u8,
                    conservative: None,
                })
            }
        }
    }
}

/// A cell's fused prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fused {
    /// Class code (legend index; [`ClassLegend::unknown_code`] for *Unknown*).
    pub code: u8,
    /// The conservative DP/W result (traction legends only).
    pub conservative: Option<ConservativeDpw>,
}

impl Fused {
    /// The conservative DP/W, if the legend has one and it is finite.
    pub fn conservative_dpw(&self) -> Option<f64> {
        self.conservative.and_then(|c| c.dpw())
    }
}

/// One frame's topography of one patch (heights up positive, metres,
/// inertial frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchTopography {
    /// Mean height of the frame's points in the patch, m.
    pub mean_height_m: f64,
    /// Lowest point, m.
    pub min_height_m: f64,
    /// Highest point, m.
    pub max_height_m: f64,
    /// Number of range points, at least 1.
    pub point_count: usize,
}

impl PatchTopography {
    /// Summary of the heights (m, up positive) of one frame's points in one patch.
    ///
    /// # Errors
    /// [`MapError::InvalidTopography`] if `heights_m` is empty or has a
    /// non-finite value.
    pub fn from_heights(patch: PatchIndex, heights_m: &[f64]) -> Result<Self> {
        if heights_m.is_empty() {
            return Err(MapError::InvalidTopography {
                patch,
                reason: "no points".into(),
            });
        }
        if heights_m.iter().any(|h| !h.is_finite()) {
            return Err(MapError::InvalidTopography {
                patch,
                reason: "a height is not finite".into(),
            });
        }
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for &h in heights_m {
            lo = lo.min(h);
            hi = hi.max(h);
            sum += h;
        }
        Ok(PatchTopography {
            mean_height_m: sum / heights_m.len() as f64,
            min_height_m: lo,
            max_height_m: hi,
            point_count: heights_m.len(),
        })
    }

    fn validate(&self, patch: PatchIndex) -> Result<()> {
        let bad = |reason: &str| {
            Err(MapError::InvalidTopography {
                patch,
                reason: reason.into(),
            })
        };
        if ![self.mean_height_m, self.min_height_m, self.max_height_m]
            .iter()
            .all(|v| v.is_finite())
        {
            return bad("a height is not finite");
        }
        if self.point_count == 0 {
            return bad("point_count is 0");
        }
        let slack = 1e-9 * (1.0 + self.max_height_m.abs().max(self.min_height_m.abs()));
        if self.min_height_m > self.max_height_m
            || self.mean_height_m < self.min_height_m - slack
            || self.mean_height_m > self.max_height_m + slack
        {
            return bad("need min_height_m <= mean_height_m <= max_height_m");
        }
        Ok(())
    }
}

/// A cell's topography over every frame that saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Topography {
    sum_height_m: f64,
    /// Range points seen in the cell over all frames.
    pub point_count: u64,
    /// Lowest point seen, m.
    pub min_height_m: f64,
    /// Highest point seen, m.
    pub max_height_m: f64,
    /// Frames that saw the cell.
    pub frame_count: u64,
}

impl Topography {
    /// Mean height over every point seen, m (up positive).
    pub fn mean_height_m(&self) -> f64 {
        self.sum_height_m / self.point_count as f64
    }

    /// Highest minus lowest point seen, m.
    pub fn height_range_m(&self) -> f64 {
        self.max_height_m - self.min_height_m
    }

    fn merge(&mut self, t: &PatchTopography) {
        self.sum_height_m += t.mean_height_m * t.point_count as f64;
        self.point_count += t.point_count as u64;
        self.min_height_m = self.min_height_m.min(t.min_height_m);
        self.max_height_m = self.max_height_m.max(t.max_height_m);
        self.frame_count += 1;
    }

    fn from_patch(t: &PatchTopography) -> Self {
        Topography {
            sum_height_m: t.mean_height_m * t.point_count as f64,
            point_count: t.point_count as u64,
            min_height_m: t.min_height_m,
            max_height_m: t.max_height_m,
            frame_count: 1,
        }
    }
}

/// DP/W bounds measured where the wheel touched (Ch. 4 estimators),
/// dimensionless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DpwBounds {
    /// Lower bound of DP/W.
    pub lower: f64,
    /// Upper bound of DP/W.
    pub upper: f64,
}

/// What the wheel measured on a cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProprioCell {
    /// Class code (legend index; for traction legends `TractionClass::index`).
    pub class_code: u8,
    /// DP/W bounds, when the label came from the DP/W estimator.
    pub dpw_bounds: Option<DpwBounds>,
    /// Time of the proprioceptive label.
    pub time: Timestamp,
}

impl ProprioCell {
    /// A traction-class label with its DP/W bounds (the 5.2 learner).
    pub fn traction(class: TractionClass, dpw_bounds: Option<DpwBounds>, time: Timestamp) -> Self {
        ProprioCell {
            class_code: class.index() as u8,
            dpw_bounds,
            time,
        }
    }
}

/// The latest classification of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellPrediction {
    /// When the cell was classified: the frame's time, or the time of the
    /// retrain that re-classified its remembered view.
    pub time: Timestamp,
    /// Time of the stereo frame whose view was classified (= `time` for a
    /// frame's own classification; earlier for a re-classification).
    pub seen: Timestamp,
    /// `[P(class 0), …, P(Unknown)]` in legend order.
    pub probabilities: TerrainPrediction,
    /// Their fusion.
    pub fused: Fused,
}

/// One map cell.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MapCell {
    /// Topography over all frames; `None` if no range point fell in it.
    pub topography: Option<Topography>,
    /// Geometry features of the latest frame that had them, with its time.
    pub geometry: Option<(Timestamp, [f64; GEOMETRY_DIM])>,
    /// Where the wheel touched it.
    pub proprio: Option<ProprioCell>,
    /// Latest classification.
    pub prediction: Option<CellPrediction>,
}

impl MapCell {
    /// Whether the wheel touched the cell.
    pub fn is_touched(&self) -> bool {
        self.proprio.is_some()
    }

    /// The class code shown for the cell: the measured class where the
    /// wheel touched, else the predicted one.
    pub fn display_code(&self) -> Option<u8> {
        self.proprio
            .map(|p| p.class_code)
            .or_else(|| self.prediction.as_ref().map(|p| p.fused.code))
    }

    /// The single DP/W number of the cell: the measured lower bound where
    /// the wheel touched (with bounds), else the conservative prediction.
    pub fn dpw(&self) -> Option<f64> {
        match self.proprio.and_then(|p| p.dpw_bounds) {
            Some(b) => Some(b.lower),
            None => self
                .prediction
                .as_ref()
                .and_then(|p| p.fused.conservative_dpw()),
        }
    }
}

/// One patch's contribution from one stereo frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameObservation {
    /// The patch (under the pose estimate at frame time).
    pub patch: PatchIndex,
    /// Its topography in this frame, if it had range points.
    pub topography: Option<PatchTopography>,
    /// Its geometry features in this frame, if computed.
    pub geometry: Option<[f64; GEOMETRY_DIM]>,
    /// Class probabilities in legend order (*Unknown* last), if classified.
    pub probabilities: Option<TerrainPrediction>,
}

impl FrameObservation {
    /// The observation of a patch a frame saw: its patch index and geometry
    /// from the appearance, plus the frame's topography of it and its class
    /// probabilities (if classified).
    pub fn from_appearance(
        appearance: &PatchAppearance,
        topography: Option<PatchTopography>,
        probabilities: Option<TerrainPrediction>,
    ) -> Self {
        FrameObservation {
            patch: appearance.patch,
            topography,
            geometry: appearance.geometry,
            probabilities,
        }
    }
}

/// One remembered view of a patch, re-classified (see
/// [`TerrainMap::reclassify`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Reclassification {
    /// The patch (under the pose estimate when the view was seen).
    pub patch: PatchIndex,
    /// Time of the stereo frame the view came from.
    pub seen: Timestamp,
    /// Class probabilities in legend order (*Unknown* last).
    pub probabilities: TerrainPrediction,
}

/// Replace `slot` with `new` if `new` is at least as late by `(time,
/// seen)`; returns whether it was replaced.
fn set_if_latest(slot: &mut Option<CellPrediction>, new: CellPrediction) -> bool {
    let is_later = slot
        .as_ref()
        .is_none_or(|old| (old.time, old.seen) <= (new.time, new.seen));
    if is_later {
        *slot = Some(new);
    }
    is_later
}

/// What [`TerrainMap::update_from_frame`] (or [`TerrainMap::reclassify`]) did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameUpdate {
    /// Observations applied.
    pub applied: usize,
    /// Cells created.
    pub new_cells: usize,
    /// Predictions not applied because the cell holds a later one.
    pub stale_predictions: usize,
    /// Observations rejected, with the reason (the rest of the frame is applied).
    pub rejected: Vec<MapError>,
}

/// Inclusive patch bounds of the mapped cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PatchBounds {
    /// Smallest forward and right indices.
    pub min: PatchIndex,
    /// Largest forward and right indices.
    pub max: PatchIndex,
}

impl PatchBounds {
    /// `[forward cells, right cells]`.
    pub fn shape(&self) -> [usize; 2] {
        [
            (i64::from(self.max.forward) - i64::from(self.min.forward) + 1) as usize,
            (i64::from(self.max.right) - i64::from(self.min.right) + 1) as usize,
        ]
    }
}

/// The map as dense row-major arrays over its bounding box, for output.
///
/// Cell `[i, j]` (flat index `i * shape[1] + j`) is patch
/// `{ forward: origin.forward + i, right: origin.right + j }`; `i` runs
/// forward, `j` to the right. Floats are NaN where there is no value; codes
/// are [`NO_CLASS_CODE`] where there is no class.
#[derive(Debug, Clone, PartialEq)]
pub struct MapLayers {
    /// Patch of cell `[0, 0]`.
    pub origin: PatchIndex,
    /// `[forward cells, right cells]`.
    pub shape: [usize; 2],
    /// Cell side, m.
    pub cell_size_m: f64,
    /// Letter of each class code (last: `'U'`, *Unknown*).
    pub letters: Vec<char>,
    /// Shown class: measured where touched, else predicted.
    pub class_code: Vec<u8>,
    /// Predicted class from the latest frame.
    pub predicted_code: Vec<u8>,
    /// Conservative DP/W of the prediction (NaN: none or no guarantee).
    pub conservative_dpw: Vec<f32>,
    /// The cell's single DP/W: measured lower bound where touched, else
    /// the conservative prediction.
    pub dpw: Vec<f32>,
    /// P(Unknown) of the latest prediction.
    pub p_unknown: Vec<f32>,
    /// Time of the latest prediction, s.
    pub prediction_time_s: Vec<f32>,
    /// Mean height over all points, m (up positive).
    pub height_m: Vec<f32>,
    /// Height range over all points, m.
    pub height_range_m: Vec<f32>,
    /// Range points seen.
    pub point_count: Vec<u32>,
    /// 1 where the wheel touched, else 0.
    pub touched: Vec<u8>,
    /// Measured DP/W lower bound.
    pub proprio_dpw_lower: Vec<f32>,
    /// Measured DP/W upper bound.
    pub proprio_dpw_upper: Vec<f32>,
}

impl MapLayers {
    /// Flat index of a patch, if inside the box.
    pub fn index(&self, patch: PatchIndex) -> Option<usize> {
        let i = i64::from(patch.forward) - i64::from(self.origin.forward);
        let j = i64::from(patch.right) - i64::from(self.origin.right);
        if i < 0 || j < 0 || i >= self.shape[0] as i64 || j >= self.shape[1] as i64 {
            return None;
        }
        Some(i as usize * self.shape[1] + j as usize)
    }

    /// Patch of cell `[i, j]`.
    pub fn patch_at(&self, i: usize, j: usize) -> PatchIndex {
        PatchIndex {
            forward: self.origin.forward + i as i32,
            right: self.origin.right + j as i32,
        }
    }

    /// Number of cells (`shape[0] * shape[1]`).
    pub fn len(&self) -> usize {
        self.shape[0] * self.shape[1]
    }

    /// Whether the box is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The terrain property map (see the module docs).
///
/// # Example
/// ```
/// use terra_core::{grid::PatchIndex, TerrainPrediction, Timestamp, TractionClass};
/// use terra_map::map::{ClassLegend, DpwBounds, FrameObservation, PatchTopography, ProprioCell, TerrainMap};
/// let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
/// let p = PatchIndex { forward: 12, right: 2 };
/// let obs = FrameObservation {
///     patch: p,
///     topography: Some(PatchTopography::from_heights(p, &[0.01, 0.03])?),
///     geometry: None,
///     probabilities: Some(TerrainPrediction::new(vec![0.50, 0.25, 0.06, 0.10, 0.04, 0.05])?),
/// };
/// let report = map.update_from_frame(Timestamp::from_secs_f64(5.0), &[obs]);
/// assert!(report.rejected.is_empty());
/// assert_eq!(map.cell(p).and_then(|c| c.dpw()), Some(0.1)); // class C
/// let q = PatchIndex { forward: 0, right: 0 };
/// let bounds = DpwBounds { lower: 0.3, upper: 0.45 };
/// map.set_proprio(q, ProprioCell::traction(TractionClass::B, Some(bounds), Timestamp::ZERO))?;
/// let layers = map.layers()?;
/// assert_eq!(layers.shape, [13, 3]);
/// assert_eq!(layers.touched.iter().filter(|&&t| t == 1).count(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainMap {
    legend: ClassLegend,
    cells: BTreeMap<PatchIndex, MapCell>,
}

impl TerrainMap {
    /// An empty map over `legend`'s classes.
    pub fn new(legend: ClassLegend) -> Self {
        TerrainMap {
            legend,
            cells: BTreeMap::new(),
        }
    }

    /// The class legend.
    pub fn legend(&self) -> &ClassLegend {
        &self.legend
    }

    /// Apply one stereo frame's observations. Invalid observations are
    /// skipped and listed in [`FrameUpdate::rejected`]; a prediction older
    /// than the cell's current one is not applied (counted as stale).
    /// Give one observation per patch per frame: a repeated patch is merged
    /// as if a second frame had seen it.
    pub fn update_from_frame(
        &mut self,
        time: Timestamp,
        observations: &[FrameObservation],
    ) -> FrameUpdate {
        let mut report = FrameUpdate::default();
        for obs in observations {
            match self.check(obs) {
                Ok(fused) => {
                    let is_new = !self.cells.contains_key(&obs.patch);
                    let cell = self.cells.entry(obs.patch).or_default();
                    if let Some(t) = &obs.topography {
                        match &mut cell.topography {
                            Some(topo) => topo.merge(t),
                            None => cell.topography = Some(Topography::from_patch(t)),
                        }
                    }
                    if let Some(g) = obs.geometry
                        && cell.geometry.is_none_or(|(t, _)| t <= time)
                    {
                        cell.geometry = Some((time, g));
                    }
                    if let (Some(p), Some(fused)) = (&obs.probabilities, fused) {
                        let new = CellPrediction {
                            time,
                            seen: time,
                            probabilities: p.clone(),
                            fused,
                        };
                        if !set_if_latest(&mut cell.prediction, new) {
                            report.stale_predictions += 1;
                        }
                    }
                    report.applied += 1;
                    report.new_cells += usize::from(is_new);
                }
                Err(e) => report.rejected.push(e),
            }
        }
        report
    }

    /// Re-classify cells from remembered views (after a retrain at `time`):
    /// only the predictions change (topography and geometry were merged
    /// when the views were seen). A re-classification replaces the cell's
    /// prediction when its `(time, seen)` is later (see the module docs);
    /// patches without a cell are skipped (counted in
    /// [`FrameUpdate::stale_predictions`] with the older ones); invalid
    /// probabilities are rejected and listed.
    pub fn reclassify(&mut self, time: Timestamp, items: &[Reclassification]) -> FrameUpdate {
        let mut report = FrameUpdate::default();
        for item in items {
            let fused = match self.check_probabilities(item.patch, &item.probabilities) {
                Ok(f) => f,
                Err(e) => {
                    report.rejected.push(e);
                    continue;
                }
            };
            let Some(cell) = self.cells.get_mut(&item.patch) else {
                report.stale_predictions += 1;
                continue;
            };
            let new = CellPrediction {
                time,
                seen: item.seen.min(time),
                probabilities: item.probabilities.clone(),
                fused,
            };
            if set_if_latest(&mut cell.prediction, new) {
                report.applied += 1;
            } else {
                report.stale_predictions += 1;
            }
        }
        report
    }

    fn check_probabilities(&self, patch: PatchIndex, p: &TerrainPrediction) -> Result<Fused> {
        if p.len() != self.legend.probability_len() {
            return Err(MapError::ProbabilityLength {
                patch,
                got: p.len(),
                expected: self.legend.probability_len(),
            });
        }
        self.legend.fuse(p).map_err(|e| match e {
            MapError::InvalidProbabilities(m) => {
                MapError::InvalidProbabilities(format!("patch {patch:?}: {m}"))
            }
            other => other,
        })
    }

    fn check(&self, obs: &FrameObservation) -> Result<Option<Fused>> {
        if let Some(t) = &obs.topography {
            t.validate(obs.patch)?;
        }
        if let Some(g) = &obs.geometry
            && g.iter().any(|v| !v.is_finite())
        {
            return Err(MapError::NonFiniteFeatures {
                patch: obs.patch,
                row: 0,
            });
        }
        match &obs.probabilities {
            None => Ok(None),
            Some(p) => self.check_probabilities(obs.patch, p).map(Some),
        }
    }

    /// Record what the wheel measured on `patch` (creates the cell if the
    /// cameras never saw it); replaces an earlier record.
    ///
    /// # Errors
    /// [`MapError::UnknownClass`] for a class code outside the legend (or
    /// *Unknown*); [`MapError::InvalidDpwBounds`] for NaN bounds or
    /// `lower > upper`.
    pub fn set_proprio(&mut self, patch: PatchIndex, proprio: ProprioCell) -> Result<()> {
        let count = self.legend.classes().len();
        if usize::from(proprio.class_code) >= count {
            return Err(MapError::UnknownClass {
                index: usize::from(proprio.class_code),
                count,
            });
        }
        if let Some(b) = proprio.dpw_bounds {
            if b.lower.is_nan() || b.upper.is_nan() {
                return Err(MapError::InvalidDpwBounds {
                    patch,
                    reason: "a bound is NaN".into(),
                });
            }
            if b.lower > b.upper {
                return Err(MapError::InvalidDpwBounds {
                    patch,
                    reason: format!("lower {} > upper {}", b.lower, b.upper),
                });
            }
        }
        self.cells.entry(patch).or_default().proprio = Some(proprio);
        Ok(())
    }

    /// The cell of `patch`, if anything is known about it.
    pub fn cell(&self, patch: PatchIndex) -> Option<&MapCell> {
        self.cells.get(&patch)
    }

    /// Every mapped cell, in patch order.
    pub fn cells(&self) -> impl Iterator<Item = (PatchIndex, &MapCell)> {
        self.cells.iter().map(|(p, c)| (*p, c))
    }

    /// Number of mapped cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether no cell is mapped.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Inclusive bounds of the mapped cells; `None` for an empty map.
    pub fn bounds(&self) -> Option<PatchBounds> {
        let mut it = self.cells.keys();
        let first = *it.next()?;
        let mut b = PatchBounds {
            min: first,
            max: first,
        };
        for p in it {
            b.min.forward = b.min.forward.min(p.forward);
            b.min.right = b.min.right.min(p.right);
            b.max.forward = b.max.forward.max(p.forward);
            b.max.right = b.max.right.max(p.right);
        }
        Some(b)
    }

    /// Dense layers over the bounding box (empty shape for an empty map).
    ///
    /// # Errors
    /// [`MapError::InvalidConfig`] if the box exceeds [`MAX_LAYER_CELLS`]
    /// (a stray far-away patch; use [`Self::layers_in`] with a smaller box).
    pub fn layers(&self) -> Result<MapLayers> {
        match self.bounds() {
            Some(b) => self.layers_in(b),
            None => Ok(self.empty_layers(PatchIndex {
                forward: 0,
                right: 0,
            })),
        }
    }

    /// Dense layers over `bounds` (cells outside are left out).
    ///
    /// # Errors
    /// [`MapError::InvalidConfig`] if `bounds` is inverted or exceeds
    /// [`MAX_LAYER_CELLS`].
    pub fn layers_in(&self, bounds: PatchBounds) -> Result<MapLayers> {
        if bounds.min.forward > bounds.max.forward || bounds.min.right > bounds.max.right {
            return Err(MapError::InvalidConfig(format!(
                "map layers: inverted bounds {bounds:?}"
            )));
        }
        let shape = bounds.shape();
        let n = shape[0].saturating_mul(shape[1]);
        if n > MAX_LAYER_CELLS {
            return Err(MapError::InvalidConfig(format!(
                "map layers: bounding box {shape:?} has more than {MAX_LAYER_CELLS} cells"
            )));
        }
        let mut l = self.empty_layers(bounds.min);
        l.shape = shape;
        let nan = f32::NAN;
        l.class_code = vec![NO_CLASS_CODE; n];
        l.predicted_code = vec![NO_CLASS_CODE; n];
        l.conservative_dpw = vec![nan; n];
        l.dpw = vec![nan; n];
        l.p_unknown = vec![nan; n];
        l.prediction_time_s = vec![nan; n];
        l.height_m = vec![nan; n];
        l.height_range_m = vec![nan; n];
        l.point_count = vec![0; n];
        l.touched = vec![0; n];
        l.proprio_dpw_lower = vec![nan; n];
        l.proprio_dpw_upper = vec![nan; n];
        for (patch, cell) in self.cells.range(bounds.min..=bounds.max) {
            let Some(k) = l.index(*patch) else { continue };
            if let Some(code) = cell.display_code() {
                l.class_code[k] = code;
            }
            if let Some(p) = &cell.prediction {
                l.predicted_code[k] = p.fused.code;
                l.conservative_dpw[k] = p.fused.conservative_dpw().map_or(nan, |v| v as f32);
                l.p_unknown[k] = p.probabilities.last().map_or(nan, |v| *v as f32);
                l.prediction_time_s[k] = p.time.as_secs_f64() as f32;
            }
            l.dpw[k] = cell.dpw().map_or(nan, |v| v as f32);
            if let Some(t) = &cell.topography {
                l.height_m[k] = t.mean_height_m() as f32;
                l.height_range_m[k] = t.height_range_m() as f32;
                l.point_count[k] = u32::try_from(t.point_count).unwrap_or(u32::MAX);
            }
            if let Some(p) = &cell.proprio {
                l.touched[k] = 1;
                if let Some(b) = p.dpw_bounds {
                    l.proprio_dpw_lower[k] = b.lower as f32;
                    l.proprio_dpw_upper[k] = b.upper as f32;
                }
            }
        }
        Ok(l)
    }

    fn empty_layers(&self, origin: PatchIndex) -> MapLayers {
        MapLayers {
            origin,
            shape: [0, 0],
            cell_size_m: terra_core::grid::PATCH_SIZE_M,
            letters: self.legend.letters(),
            class_code: Vec::new(),
            predicted_code: Vec::new(),
            conservative_dpw: Vec::new(),
            dpw: Vec::new(),
            p_unknown: Vec::new(),
            prediction_time_s: Vec::new(),
            height_m: Vec::new(),
            height_range_m: Vec::new(),
            point_count: Vec::new(),
            touched: Vec::new(),
            proprio_dpw_lower: Vec::new(),
            proprio_dpw_upper: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn patch(f: i32, r: i32) -> PatchIndex {
        PatchIndex {
            forward: f,
            right: r,
        }
    }

    fn obs(p: PatchIndex, h: &[f64], probs: Option<Vec<f64>>) -> Result<FrameObservation> {
        Ok(FrameObservation {
            patch: p,
            topography: Some(PatchTopography::from_heights(p, h)?),
            geometry: Some([0.1, 0.0, 0.0, 0.02]),
            probabilities: probs.map(TerrainPrediction::new).transpose()?,
        })
    }

    #[test]
    fn topography_merges_over_frames() -> Result<()> {
        let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
        let p = patch(3, -2);
        map.update_from_frame(Timestamp(1), &[obs(p, &[0.0, 0.1], None)?]);
        map.update_from_frame(Timestamp(2), &[obs(p, &[0.4], None)?]);
        let t = map.cell(p).and_then(|c| c.topography);
        let t = t.ok_or_else(|| MapError::InvalidConfig("no topography".into()))?;
        assert!((t.mean_height_m() - 0.5 / 3.0).abs() < 1e-12);
        assert!((t.height_range_m() - 0.4).abs() < 1e-12);
        assert_eq!((t.point_count, t.frame_count), (3, 2));
        Ok(())
    }

    #[test]
    fn latest_prediction_wins_and_stale_is_reported() -> Result<()> {
        let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
        let p = patch(0, 0);
        let a = vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let u = vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        map.update_from_frame(Timestamp(10), &[obs(p, &[0.0], Some(a.clone()))?]);
        let r = map.update_from_frame(Timestamp(5), &[obs(p, &[0.0], Some(u.clone()))?]);
        assert_eq!(r.stale_predictions, 1);
        assert_eq!(map.cell(p).and_then(|c| c.dpw()), Some(0.5));
        map.update_from_frame(Timestamp(20), &[obs(p, &[0.0], Some(u))?]);
        let c = map.cell(p);
        assert_eq!(c.and_then(|c| c.dpw()), None);
        assert_eq!(c.and_then(|c| c.display_code()), Some(5));
        Ok(())
    }

    /// A re-classification changes the prediction only, and the answer is
    /// the same whichever order the frame and the re-classification of the
    /// same time are applied in: the frame's own (newer) view wins.
    #[test]
    fn reclassify_is_order_independent_and_leaves_topography() -> Result<()> {
        let a = vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let c = vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let u = vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let (p, q) = (patch(0, 0), patch(1, 0));
        let build = |frame_first: bool| -> Result<TerrainMap> {
            let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
            map.update_from_frame(
                Timestamp(1),
                &[
                    obs(p, &[0.0], Some(u.clone()))?,
                    obs(q, &[0.2], Some(u.clone()))?,
                ],
            );
            let frame = [obs(p, &[0.0], Some(a.clone()))?];
            let class_c = TerrainPrediction::new(c.clone())?;
            let redo = [p, q].map(|patch| Reclassification {
                patch,
                seen: Timestamp(1),
                probabilities: class_c.clone(),
            });
            if frame_first {
                map.update_from_frame(Timestamp(9), &frame);
                map.reclassify(Timestamp(9), &redo);
            } else {
                let r = map.reclassify(Timestamp(9), &redo);
                assert_eq!(r.applied, 2);
                map.update_from_frame(Timestamp(9), &frame);
            }
            Ok(map)
        };
        let (m1, m2) = (build(true)?, build(false)?);
        assert_eq!(m1, m2);
        // p: the frame at t = 9 saw it (class A); q: re-classified (class C).
        assert_eq!(m1.cell(p).and_then(|c| c.dpw()), Some(0.5));
        assert_eq!(m1.cell(q).and_then(|c| c.dpw()), Some(0.1));
        let pq = m1.cell(q).and_then(|c| c.prediction.clone());
        assert_eq!(
            pq.map(|p| (p.time, p.seen)),
            Some((Timestamp(9), Timestamp(1)))
        );
        // Topography counts q's one frame only.
        assert_eq!(
            m1.cell(q).and_then(|c| c.topography).map(|t| t.frame_count),
            Some(1)
        );
        // An older re-classification, an unmapped patch and bad input.
        let mut m = m1.clone();
        let r = m.reclassify(
            Timestamp(5),
            &[
                Reclassification {
                    patch: q,
                    seen: Timestamp(1),
                    probabilities: TerrainPrediction::new(u.clone())?,
                },
                Reclassification {
                    patch: patch(7, 7),
                    seen: Timestamp(1),
                    probabilities: TerrainPrediction::new(u.clone())?,
                },
                Reclassification {
                    patch: q,
                    seen: Timestamp(1),
                    probabilities: TerrainPrediction::new(vec![0.5; 2])?,
                },
            ],
        );
        assert_eq!(
            (r.applied, r.stale_predictions, r.rejected.len()),
            (0, 2, 1)
        );
        assert_eq!(m, m1);
        Ok(())
    }

    #[test]
    fn memory_proportional_to_area_not_frames() -> Result<()> {
        let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
        let probs = vec![0.2, 0.2, 0.2, 0.2, 0.1, 0.1];
        for frame in 0..200i32 {
            let observations: Vec<_> = (0..5)
                .flat_map(|f| (0..4).map(move |r| patch(f, r)))
                .map(|p| obs(p, &[0.01 * f64::from(frame)], Some(probs.clone())))
                .collect::<Result<_>>()?;
            let r = map.update_from_frame(Timestamp(i64::from(frame)), &observations);
            assert!(r.rejected.is_empty());
            assert_eq!(r.new_cells, if frame == 0 { 20 } else { 0 });
        }
        assert_eq!(map.len(), 20);
        let layers = map.layers()?;
        assert_eq!(layers.shape, [5, 4]);
        assert_eq!(layers.height_m.len(), 20);
        Ok(())
    }

    #[test]
    fn layers_place_cells_and_touched_cells_show_measurement() -> Result<()> {
        let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
        let probs = vec![0.50, 0.25, 0.06, 0.10, 0.04, 0.05];
        map.update_from_frame(
            Timestamp(1),
            &[
                obs(patch(2, -1), &[0.0], Some(probs.clone()))?,
                obs(patch(4, 1), &[0.2], Some(probs))?,
            ],
        );
        let b = DpwBounds {
            lower: 0.3,
            upper: 0.4,
        };
        map.set_proprio(
            patch(2, -1),
            ProprioCell::traction(TractionClass::B, Some(b), Timestamp(2)),
        )?;
        let l = map.layers()?;
        assert_eq!(l.origin, patch(2, -1));
        assert_eq!(l.shape, [3, 3]);
        let k = l.index(patch(2, -1)).unwrap_or(usize::MAX);
        assert_eq!(k, 0);
        assert_eq!(
            (l.class_code[k], l.predicted_code[k], l.touched[k]),
            (1, 2, 1)
        );
        assert_eq!((l.dpw[k], l.conservative_dpw[k]), (0.3, 0.1));
        let k = l.index(patch(4, 1)).unwrap_or(usize::MAX);
        assert_eq!(k, 8);
        assert_eq!(l.dpw[k], 0.1);
        assert_eq!(l.letters, vec!['A', 'B', 'C', 'D', 'E', 'U']);
        assert_eq!(l.class_code[4], NO_CLASS_CODE);
        assert!(l.height_m[4].is_nan());
        assert_eq!(l.patch_at(2, 2), patch(4, 1));
        assert!(l.index(patch(5, 0)).is_none());
        Ok(())
    }

    #[test]
    fn bad_observations_are_rejected_not_applied() -> Result<()> {
        let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
        let p = patch(0, 0);
        let mut bad_topo = obs(p, &[0.0], None)?;
        if let Some(t) = &mut bad_topo.topography {
            t.mean_height_m = f64::NAN;
        }
        let bad = [
            bad_topo,
            // A prediction over another legend.
            obs(p, &[0.0], Some(vec![0.5, 0.5]))?,
        ];
        let r = map.update_from_frame(Timestamp(0), &bad);
        assert_eq!(r.rejected.len(), 2);
        // Vectors that are not probabilities never become an observation.
        assert!(obs(p, &[0.0], Some(vec![0.5, 0.5, 0.5, 0.0, 0.0, 0.0])).is_err());
        assert!(obs(p, &[0.0], Some(vec![f64::NAN, 0.0, 0.0, 0.0, 0.0, 1.0])).is_err());
        assert!(map.is_empty());
        assert!(PatchTopography::from_heights(p, &[]).is_err());
        assert!(PatchTopography::from_heights(p, &[f64::INFINITY]).is_err());
        let bounds = DpwBounds {
            lower: 0.5,
            upper: 0.1,
        };
        assert!(
            map.set_proprio(
                p,
                ProprioCell::traction(TractionClass::A, Some(bounds), Timestamp(0))
            )
            .is_err()
        );
        let unknown = ProprioCell {
            class_code: 5,
            dpw_bounds: None,
            time: Timestamp(0),
        };
        assert!(map.set_proprio(p, unknown).is_err());
        assert!(map.is_empty());
        let empty = map.layers()?;
        assert!(empty.is_empty());
        Ok(())
    }

    #[test]
    fn named_legend_most_probable() -> Result<()> {
        let legend = ClassLegend::named(&[("sand", 'S'), ("beach_grass", 'G'), ("rock", 'R')])?;
        let f = legend.fuse(&[0.2, 0.7, 0.1, 0.0])?;
        assert_eq!((f.code, f.conservative_dpw()), (1, None));
        assert_eq!(legend.letters(), vec!['S', 'G', 'R', 'U']);
        assert!(ClassLegend::named(&[("a", 'U')]).is_err());
        assert!(ClassLegend::named(&[("a", 'S'), ("b", 'S')]).is_err());
        assert!(ClassLegend::named(&[]).is_err());
        Ok(())
    }
}
