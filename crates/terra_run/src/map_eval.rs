//! How right the terrain property map is, against the simulator's truth —
//! what the thesis could not measure ("no ground truth is available to
//! confirm the accuracy of the net traction force predictions", 5.2.5).
//!
//! **Boundary:** this module reads `terra_truth::GroundTruth` (per-patch true
//! class and true DP/W, true poses, true wheel state); the map it scores was
//! built from sensors only.
//!
//! ## Scores
//! The map is scored on its **seen cells**: cells with a prediction (a
//! camera saw them) whose aligned patch has truth. A cell's **claim** is a
//! DP/W value the map promises: the conservative DP/W of 5.2.2.5 (the lower
//! end of a class A..D: 0.5, 0.25, 0.1, 0). *Unknown* and class E (DP/W
//! may be negative: no guarantee) are **no claim**. The *true class* of a
//! cell is the Table 5-3 class of its patch's true DP/W at the slip of the
//! classification stage (67 %, 5.2.2.2; `PatchTruth::dpw_at_slip`). Per map
//! ([`MapQuality`], [`evaluate_map`]):
//! * **safety** — of the claimed cells, the share whose true DP/W is below
//!   the claimed value. The 80 % rule allows at most 20 %; the goal is
//!   10 %. Also per claimed value ([`QualityScore::ours_by_value`]);
//! * **informativeness** — the share of seen cells with a claim, over all
//!   seen cells and over the cells whose true material the wheel had
//!   already driven on (the *touched terrain classes*: a learner can only
//!   know those). An all-*Unknown* map is safe and scores 0 here;
//! * **sharpness** — the mean of (true DP/W − claimed value) over claimed
//!   cells: how much traction the map leaves unclaimed (smaller is
//!   sharper; negative is optimistic on average);
//! * **most-probable-class accuracy** — over cells not labelled *Unknown*,
//!   the share whose most probable class (argmax of P(A..E)) is the true
//!   class;
//! * **novel terrain labelled Unknown** — of the seen cells whose true
//!   material is *novel* (a set the caller gives, e.g.
//!   [`novel_classes_at`]: classes the wheel had not driven over by then),
//!   the share labelled *Unknown*, i.e. until the material's first touch.
//!
//! The same numbers for three **reference maps** on the same cells and
//! truth ([`QualityScore`]): *always E* (safe, says nothing), *proprioception
//! only* (the wheel's measured DP/W lower bound on touched cells, *Unknown*
//! elsewhere) and an *oracle* that knows each patch's true material and
//! claims the worst true DP/W of that material in the world (safe by
//! construction; its informativeness and sharpness are what perfect
//! material recognition would give). Also [`NoveltyScore`] (Unknown on
//! novel and on known terrain) and, where the wheel touched, the measured
//! class against the true class and how often the true DP/W lies outside
//! the measured bounds ([`TouchedScore`]).
//!
//! ## Frames: how map cells meet truth
//! The map is in the frame of the rover's **pose estimate**; truth is in
//! the true world frame; they drift apart as odometry drifts. Two choices
//! ([`Alignment`]):
//! * [`Alignment::AsMapped`] — a cell's index is taken at face value as the
//!   true patch: registration error counts against the map (what a planner
//!   with no better position would suffer);
//! * [`Alignment::PoseCorrected`] — each cell's centre is carried from the
//!   estimate frame to the true frame through the rover pose **at the time
//!   the cell was classified** (for touched cells: labelled):
//!   `point_true = true_world_from_rover(t) · estimated_rover_from_world(t) · point_est`,
//!   with the pose samples nearest in time. This scores the classifier
//!   relative to where the rover was when it looked, removing the drift
//!   accumulated before then.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use nalgebra::Point3;
use serde::Serialize;
use terra_core::grid::PatchIndex;
use terra_core::{TerrainClass, Timestamp, TractionClass};
use terra_log::PoseSample;
use terra_map::map::{Fusion, MapCell, TerrainMap};
use terra_truth::GroundTruth;
use terra_truth::TRUTH_SLIPS;

use crate::error::{Result, RunError};
use terra_report::output::write_atomic_with;
use terra_report::plot::{Axes, Series, line_chart};

/// The true per-patch facts the evaluation needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthCell {
    /// Dominant material class.
    pub class: Option<TerrainClass>,
    /// True DP/W at the evaluation slip.
    pub dpw: f64,
}

impl TruthCell {
    /// Table 5-3 class of the true DP/W.
    pub fn traction_class(&self) -> TractionClass {
        TractionClass::from_dpw_lower_bound(self.dpw)
    }
}

/// Per-patch truth, indexed by true patch.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthIndex {
    slip: f64,
    cells: BTreeMap<PatchIndex, TruthCell>,
}

impl TruthIndex {
    /// From a log's truth, with true DP/W at `slip` (one of
    /// `terra_log::TRUTH_SLIPS`: 0.33, 0.5, 0.67; the 5.2 classes use 0.67).
    ///
    /// # Errors
    /// [`RunError::Missing`] without `truth/patches.json`;
    /// [`RunError::Config`] for a slip not tabulated.
    pub fn from_ground_truth(truth: &GroundTruth, slip: f64) -> Result<Self> {
        let k = TRUTH_SLIPS
            .iter()
            .position(|s| (s - slip).abs() < 1e-9)
            .ok_or_else(|| {
                RunError::Config(format!(
                    "map evaluation: true DP/W is tabulated at slips {TRUTH_SLIPS:?}, not {slip}"
                ))
            })?;
        let patches = truth.patches.as_ref().ok_or(RunError::Missing {
            log: "truth".into(),
            what: "per-patch truth (truth/patches.json)",
        })?;
        Ok(TruthIndex {
            slip,
            cells: patches
                .iter()
                .map(|p| {
                    (
                        p.patch,
                        TruthCell {
                            class: p.class,
                            dpw: p.dpw_at_slip[k],
                        },
                    )
                })
                .collect(),
        })
    }

    /// From hand-made cells (tests, other sources).
    pub fn from_cells(slip: f64, cells: impl IntoIterator<Item = (PatchIndex, TruthCell)>) -> Self {
        TruthIndex {
            slip,
            cells: cells.into_iter().collect(),
        }
    }

    /// Slip of the true DP/W.
    pub fn slip(&self) -> f64 {
        self.slip
    }

    /// Truth of a true patch.
    pub fn get(&self, patch: PatchIndex) -> Option<&TruthCell> {
        self.cells.get(&patch)
    }

    /// Material classes present.
    pub fn classes(&self) -> BTreeSet<TerrainClass> {
        self.cells.values().filter_map(|c| c.class).collect()
    }

    /// The worst (lowest) true DP/W of each material class over the
    /// world: what the oracle reference map claims.
    pub fn worst_dpw_by_class(&self) -> BTreeMap<TerrainClass, f64> {
        let mut worst: BTreeMap<TerrainClass, f64> = BTreeMap::new();
        for c in self.cells.values() {
            if let Some(m) = c.class {
                let w = worst.entry(m).or_insert(f64::INFINITY);
                *w = w.min(c.dpw);
            }
        }
        worst
    }
}

/// How map cells (pose-estimate frame) are matched with true patches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Alignment<'a> {
    /// The cell's index is the true patch.
    AsMapped,
    /// Through the poses at the cell's time (see the module docs).
    PoseCorrected {
        /// The rover's pose estimate (odometry stream of the sensor log), time-ordered.
        estimated: &'a [PoseSample],
        /// True poses (truth), time-ordered.
        truth: &'a [PoseSample],
    },
}

/// Options of [`evaluate_map`].
#[derive(Debug, Clone, PartialEq)]
pub struct MapEvalConfig {
    /// Confidence of the conservative DP/W (thesis 0.8); the allowed share
    /// of truth below the estimate is `1 - confidence`.
    pub confidence: f64,
    /// Only cells classified at or after this time (e.g. the latest frame); `None`: all.
    pub predicted_since: Option<Timestamp>,
    /// True material classes counted as novel.
    pub novel_classes: BTreeSet<TerrainClass>,
}

impl Default for MapEvalConfig {
    fn default() -> Self {
        MapEvalConfig {
            confidence: terra_map::THESIS_CONFIDENCE,
            predicted_since: None,
            novel_classes: BTreeSet::new(),
        }
    }
}

/// One map's claims against truth (see the module docs, "Scores").
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct MapQuality {
    /// Seen cells scored (cells with a prediction and truth).
    pub cells: usize,
    /// Of those, cells with a claim: a DP/W value that is neither
    /// *Unknown* nor class E.
    pub claimed: usize,
    /// `claimed / cells`.
    pub informativeness: Option<f64>,
    /// Seen cells whose true material the wheel had already driven on.
    pub touched_class_cells: usize,
    /// Of those, cells with a claim.
    pub touched_class_claimed: usize,
    /// `touched_class_claimed / touched_class_cells`.
    pub informativeness_touched_classes: Option<f64>,
    /// Claimed cells whose true DP/W is below the claimed value.
    pub claimed_true_below: usize,
    /// Safety: `claimed_true_below / claimed` (the 80 % rule allows 20 %).
    pub share_true_below: Option<f64>,
    /// Sharpness: mean of (true DP/W − claimed value) over claimed cells
    /// (0 is sharpest; negative means optimistic on average).
    pub sharpness_dpw: Option<f64>,
    /// Cells not labelled *Unknown* (they have a most probable class).
    pub classed_cells: usize,
    /// Of those, most probable class = Table 5-3 class of the true DP/W.
    pub most_probable_correct: usize,
    /// `most_probable_correct / classed_cells`.
    pub most_probable_accuracy: Option<f64>,
    /// Seen cells whose true material is novel (not driven on yet).
    pub novel_cells: usize,
    /// Of those, labelled *Unknown*.
    pub novel_unknown: usize,
    /// `novel_unknown / novel_cells`.
    pub share_novel_unknown: Option<f64>,
}

/// What one map says about one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Claim {
    /// Labelled *Unknown*.
    unknown: bool,
    /// Most probable class (A = 0 .. E = 4), when not *Unknown*.
    class: Option<usize>,
    /// The claimed DP/W (not *Unknown*, not class E).
    value: Option<f64>,
}

impl MapQuality {
    fn add(&mut self, claim: Claim, truth: &TruthCell, is_novel: bool, sums: &mut f64) {
        self.cells += 1;
        let claimed = claim.value.is_some() && !claim.unknown;
        self.claimed += usize::from(claimed);
        let is_touched_class = truth.class.is_some() && !is_novel;
        if is_touched_class {
            self.touched_class_cells += 1;
            self.touched_class_claimed += usize::from(claimed);
        }
        if let (true, Some(v)) = (claimed, claim.value) {
            self.claimed_true_below += usize::from(truth.dpw < v);
            *sums += truth.dpw - v;
        }
        if !claim.unknown
            && let Some(c) = claim.class
        {
            self.classed_cells += 1;
            self.most_probable_correct += usize::from(c == truth.traction_class().index());
        }
        if is_novel {
            self.novel_cells += 1;
            self.novel_unknown += usize::from(claim.unknown);
        }
    }

    fn finish(&mut self, sum_margin: f64) {
        self.informativeness = ratio(self.claimed, self.cells);
        self.informativeness_touched_classes =
            ratio(self.touched_class_claimed, self.touched_class_cells);
        self.share_true_below = ratio(self.claimed_true_below, self.claimed);
        self.sharpness_dpw = (self.claimed > 0).then(|| sum_margin / self.claimed as f64);
        self.most_probable_accuracy = ratio(self.most_probable_correct, self.classed_cells);
        self.share_novel_unknown = ratio(self.novel_unknown, self.novel_cells);
    }
}

/// The learned map and the three reference maps on the same cells.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QualityScore {
    /// Fusion confidence (thesis 0.8).
    pub confidence: f64,
    /// `1 - confidence`: the share of claims the 80 % rule lets be optimistic.
    pub allowed_share_below: f64,
    /// The learned map's predictions (the cameras' claims; touched cells
    /// are scored by their prediction too, see [`TouchedScore`] for the
    /// wheel's own measurements).
    pub ours: MapQuality,
    /// Reference: every cell class E (safe, says nothing).
    pub always_e: MapQuality,
    /// Reference: the wheel's measured lower bound on touched cells,
    /// *Unknown* elsewhere.
    pub proprio_only: MapQuality,
    /// Reference: an oracle that knows each patch's true material and
    /// claims the worst true DP/W of that material in the world.
    pub oracle: MapQuality,
    /// The learned map's safety per claimed value (0.5, 0.25, 0.1, 0 for
    /// classes A..D), so a failure at one class is not hidden by the others.
    pub ours_by_value: Vec<CalibrationBin>,
}

/// Safety of the cells whose conservative DP/W is one value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationBin {
    /// The class whose lower end the value is.
    pub class: String,
    /// Conservative DP/W.
    pub dpw: f64,
    /// Cells with this value.
    pub cells: usize,
    /// Of those, true DP/W below it.
    pub true_below: usize,
    /// `true_below / cells`.
    pub share_below: Option<f64>,
}

/// Novel terrain labelled *Unknown*.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoveltyScore {
    /// The novel classes (names).
    pub novel_classes: Vec<String>,
    /// Predicted cells of a novel true class.
    pub novel_cells: usize,
    /// Of those, labelled *Unknown*.
    pub novel_labelled_unknown: usize,
    /// `novel_labelled_unknown / novel_cells`.
    pub share_novel_unknown: Option<f64>,
    /// Predicted cells of a non-novel true class.
    pub known_cells: usize,
    /// Of those, labelled *Unknown*.
    pub known_labelled_unknown: usize,
    /// `known_labelled_unknown / known_cells`.
    pub share_known_unknown: Option<f64>,
}

/// Where the wheel touched.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TouchedScore {
    /// Touched cells with truth.
    pub cells: usize,
    /// Measured class = true class.
    pub class_correct: usize,
    /// `class_correct / cells`.
    pub accuracy: Option<f64>,
    /// Measured class no better than the true class.
    pub class_not_optimistic: usize,
    /// Touched cells with DP/W bounds.
    pub with_bounds: usize,
    /// True DP/W below the measured lower bound (optimistic).
    pub true_below_lower: usize,
    /// True DP/W above the measured upper bound.
    pub true_above_upper: usize,
}

/// Everything [`evaluate_map`] measures for one map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapScore {
    /// Slip of the true DP/W.
    pub truth_slip: f64,
    /// Alignment used (`as_mapped` or `pose_corrected`).
    pub alignment: String,
    /// Cells with a prediction considered.
    pub cells_predicted: usize,
    /// Of those, no truth at the aligned patch (outside the world).
    pub cells_without_truth: usize,
    /// Cells whose pose lookup failed (no pose sample).
    pub cells_without_pose: usize,
    /// Safety, informativeness, sharpness, most-probable class accuracy
    /// and novelty of the learned map beside the three reference maps.
    pub quality: QualityScore,
    /// Novel terrain.
    pub novelty: NoveltyScore,
    /// Touched cells.
    pub touched: TouchedScore,
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

fn nearest_pose(poses: &[PoseSample], t: Timestamp) -> Option<&PoseSample> {
    let k = poses.partition_point(|p| p.t < t);
    match (k.checked_sub(1).and_then(|i| poses.get(i)), poses.get(k)) {
        (Some(a), Some(b)) => Some(if (t.0 - a.t.0) <= (b.t.0 - t.0) { a } else { b }),
        (a, b) => a.or(b),
    }
}

fn aligned_patch(
    alignment: &Alignment<'_>,
    patch: PatchIndex,
    cell: &MapCell,
    t: Timestamp,
) -> Option<PatchIndex> {
    match alignment {
        Alignment::AsMapped => Some(patch),
        Alignment::PoseCorrected { estimated, truth } => {
            let e = nearest_pose(estimated, t)?;
            let g = nearest_pose(truth, t)?;
            let (f, r) = patch.center_m();
            let down = cell.topography.map_or(0.0, |tp| -tp.mean_height_m());
            let p =
                g.pose.world_from_rover() * (e.pose.rover_from_world() * Point3::new(f, r, down));
            Some(PatchIndex::from_position_m(p.x, p.y))
        }
    }
}

fn check_sorted(what: &str, poses: &[PoseSample]) -> Result<()> {
    if poses.is_empty() {
        return Err(RunError::Config(format!(
            "map evaluation: no {what} poses for pose-corrected alignment"
        )));
    }
    if poses.windows(2).any(|w| w[1].t < w[0].t) {
        return Err(RunError::Config(format!(
            "map evaluation: {what} poses are not in time order"
        )));
    }
    Ok(())
}

/// Score `map` against `truth` (see the module docs).
///
/// # Errors
/// [`RunError::Config`] if the map's legend is not the traction classes
/// A..E with conservative fusion, the confidence is outside (0, 1], or the
/// pose series for [`Alignment::PoseCorrected`] are empty or unordered.
pub fn evaluate_map(
    map: &TerrainMap,
    truth: &TruthIndex,
    alignment: Alignment<'_>,
    config: &MapEvalConfig,
) -> Result<MapScore> {
    if !matches!(map.legend().fusion(), Fusion::ConservativeDpw { .. })
        || map.legend().probability_len() != 6
    {
        return Err(RunError::Config(
            "map evaluation needs a traction-class map (ClassLegend::traction)".into(),
        ));
    }
    if !(config.confidence > 0.0 && config.confidence <= 1.0) {
        return Err(RunError::Config(format!(
            "map evaluation: confidence {} must be in (0, 1]",
            config.confidence
        )));
    }
    if let Alignment::PoseCorrected { estimated, truth } = alignment {
        check_sorted("estimated", estimated)?;
        check_sorted("true", truth)?;
    }
    let unknown_code = map.legend().unknown_code();
    let worst = truth.worst_dpw_by_class();
    let (mut ours, mut always_e, mut proprio_only, mut oracle) = (
        MapQuality::default(),
        MapQuality::default(),
        MapQuality::default(),
        MapQuality::default(),
    );
    let mut margins = [0.0_f64; 4];
    let mut by_value: Vec<CalibrationBin> = TractionClass::ALL[..4]
        .iter()
        .map(|c| CalibrationBin {
            class: format!("{c:?}"),
            dpw: c.dpw_lower_bound_range().0,
            cells: 0,
            true_below: 0,
            share_below: None,
        })
        .collect();
    let mut nov = NoveltyScore {
        novel_classes: config
            .novel_classes
            .iter()
            .map(|c| c.name().to_string())
            .collect(),
        novel_cells: 0,
        novel_labelled_unknown: 0,
        share_novel_unknown: None,
        known_cells: 0,
        known_labelled_unknown: 0,
        share_known_unknown: None,
    };
    let mut touched = TouchedScore {
        cells: 0,
        class_correct: 0,
        accuracy: None,
        class_not_optimistic: 0,
        with_bounds: 0,
        true_below_lower: 0,
        true_above_upper: 0,
    };
    let (mut predicted, mut without_truth, mut without_pose) = (0, 0, 0);
    for (patch, cell) in map.cells() {
        if let Some(pc) = &cell.proprio
            && let Some(tp) = aligned_patch(&alignment, patch, cell, pc.time)
            && let Some(tc) = truth.get(tp)
        {
            touched.cells += 1;
            touched.class_correct +=
                usize::from(usize::from(pc.class_code) == tc.traction_class().index());
            touched.class_not_optimistic +=
                usize::from(usize::from(pc.class_code) >= tc.traction_class().index());
            if let Some(b) = pc.dpw_bounds {
                touched.with_bounds += 1;
                touched.true_below_lower += usize::from(tc.dpw < b.lower);
                touched.true_above_upper += usize::from(tc.dpw > b.upper);
            }
        }
        let Some(pred) = &cell.prediction else {
            continue;
        };
        if config.predicted_since.is_some_and(|t| pred.time < t) {
            continue;
        }
        predicted += 1;
        // The cell's index came from the pose when its view was seen.
        let Some(tp) = aligned_patch(&alignment, patch, cell, pred.seen) else {
            without_pose += 1;
            continue;
        };
        let Some(tc) = truth.get(tp) else {
            without_truth += 1;
            continue;
        };
        let is_novel = tc.class.is_some_and(|m| config.novel_classes.contains(&m));
        // The learned map.
        let is_unknown = pred.fused.code == unknown_code;
        let most_probable = (0..5)
            .reduce(|best, k| {
                if pred.probabilities[k] > pred.probabilities[best] {
                    k
                } else {
                    best
                }
            })
            .filter(|_| !is_unknown);
        let value = pred.fused.conservative_dpw();
        if let Some(v) = value
            && let Some(bin) = by_value.iter_mut().find(|b| b.dpw == v)
        {
            bin.cells += 1;
            bin.true_below += usize::from(tc.dpw < v);
        }
        let claim = Claim {
            unknown: is_unknown,
            class: most_probable,
            value,
        };
        ours.add(claim, tc, is_novel, &mut margins[0]);
        // Always E.
        let e = Claim {
            unknown: false,
            class: Some(TractionClass::E.index()),
            value: None,
        };
        always_e.add(e, tc, is_novel, &mut margins[1]);
        // Proprioception only.
        let wheel = match &cell.proprio {
            Some(pc) => {
                let v = pc.dpw_bounds.map_or_else(
                    || {
                        TractionClass::ALL
                            .get(usize::from(pc.class_code))
                            .map(|c| c.dpw_lower_bound_range().0)
                    },
                    |b| Some(b.lower),
                );
                Claim {
                    unknown: false,
                    class: Some(usize::from(pc.class_code)),
                    value: v
                        .filter(|&v| TractionClass::from_dpw_lower_bound(v) != TractionClass::E),
                }
            }
            None => Claim {
                unknown: true,
                class: None,
                value: None,
            },
        };
        proprio_only.add(wheel, tc, is_novel, &mut margins[2]);
        // The oracle.
        let w = tc.class.and_then(|m| worst.get(&m).copied());
        let o = Claim {
            unknown: false,
            class: Some(
                w.map_or(TractionClass::E, TractionClass::from_dpw_lower_bound)
                    .index(),
            ),
            value: w.filter(|&v| TractionClass::from_dpw_lower_bound(v) != TractionClass::E),
        };
        oracle.add(o, tc, is_novel, &mut margins[3]);
        if let Some(material) = tc.class {
            if config.novel_classes.contains(&material) {
                nov.novel_cells += 1;
                nov.novel_labelled_unknown += usize::from(is_unknown);
            } else {
                nov.known_cells += 1;
                nov.known_labelled_unknown += usize::from(is_unknown);
            }
        }
    }
    for (q, m) in [&mut ours, &mut always_e, &mut proprio_only, &mut oracle]
        .into_iter()
        .zip(margins)
    {
        q.finish(m);
    }
    for bin in &mut by_value {
        bin.share_below = ratio(bin.true_below, bin.cells);
    }
    nov.share_novel_unknown = ratio(nov.novel_labelled_unknown, nov.novel_cells);
    nov.share_known_unknown = ratio(nov.known_labelled_unknown, nov.known_cells);
    touched.accuracy = ratio(touched.class_correct, touched.cells);
    Ok(MapScore {
        truth_slip: truth.slip(),
        alignment: match alignment {
            Alignment::AsMapped => "as_mapped".into(),
            Alignment::PoseCorrected { .. } => "pose_corrected".into(),
        },
        cells_predicted: predicted,
        cells_without_truth: without_truth,
        cells_without_pose: without_pose,
        quality: QualityScore {
            confidence: config.confidence,
            allowed_share_below: 1.0 - config.confidence,
            ours,
            always_e,
            proprio_only,
            oracle,
            ours_by_value: by_value,
        },
        novelty: nov,
        touched,
    })
}

/// When each true material class first came under the right-front wheel
/// (`truth/wheel_state.npy`): [`driven_classes_until`] at any time from
/// one entry per class instead of the whole wheel state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FirstTouches(BTreeMap<TerrainClass, Timestamp>);

impl FirstTouches {
    /// What the first touches are made from (for the error without it).
    pub const NEEDS: &'static str = "true wheel state (truth/wheel_state.npy)";

    /// From the true wheel state. A class counts as driven over by `t` when
    /// one of its samples comes before the first sample later than `t` (as
    /// reading the state in order up to `t` would find it), so each class
    /// keeps the latest sample time up to its first sample.
    ///
    /// # Errors
    /// [`RunError::Missing`] without the true wheel state.
    pub fn from_ground_truth(truth: &GroundTruth) -> Result<Self> {
        let wheel = truth.wheel_state.as_ref().ok_or(RunError::Missing {
            log: "truth".into(),
            what: Self::NEEDS,
        })?;
        let mut first = BTreeMap::new();
        let mut reached: Option<Timestamp> = None;
        for s in wheel {
            let by = reached.map_or(s.t, |r| r.max(s.t));
            reached = Some(by);
            if let Some(c) = s.class {
                first.entry(c).or_insert(by);
            }
        }
        Ok(FirstTouches(first))
    }

    /// The classes driven over by `t`.
    pub fn driven_until(&self, t: Timestamp) -> BTreeSet<TerrainClass> {
        self.0
            .iter()
            .filter(|&(_, &first)| first <= t)
            .map(|(&c, _)| c)
            .collect()
    }
}

/// True material classes under the right-front wheel up to time `t`
/// (`truth/wheel_state.npy`): the terrain "driven over" by then.
///
/// # Errors
/// [`RunError::Missing`] without the true wheel state.
pub fn driven_classes_until(truth: &GroundTruth, t: Timestamp) -> Result<BTreeSet<TerrainClass>> {
    Ok(FirstTouches::from_ground_truth(truth)?.driven_until(t))
}

/// Material classes of the world not driven over by time `t`: the truly
/// novel terrain at that moment.
///
/// # Errors
/// As [`driven_classes_until`] and [`TruthIndex::from_ground_truth`].
pub fn novel_classes_at(truth: &GroundTruth, t: Timestamp) -> Result<BTreeSet<TerrainClass>> {
    let driven = driven_classes_until(truth, t)?;
    let all = TruthIndex::from_ground_truth(truth, TRUTH_SLIPS[2])?.classes();
    Ok(all.difference(&driven).copied().collect())
}

/// One point of a score series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapScorePoint {
    /// Frame time, s.
    pub time_s: f64,
    /// Distance travelled by then, m.
    pub distance_m: f64,
    /// The score of the map at that frame.
    pub score: MapScore,
}

/// Novel terrain labelled Unknown before its first touch, over a series
/// ([`MapScoreSeries::novel_unknown_before_touch`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct NovelBeforeTouch {
    /// Scored frames with novel terrain among the seen cells.
    pub frames: usize,
    /// Novel cells summed over those frames.
    pub cells: usize,
    /// Of those, labelled Unknown.
    pub unknown: usize,
    /// `unknown / cells`.
    pub pooled_share: Option<f64>,
    /// The share at the last of those frames.
    pub last_frame_share: Option<f64>,
    /// Distance travelled at that frame, m.
    pub last_frame_distance_m: Option<f64>,
}

/// Scores over a traverse, for "all over distance travelled".
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct MapScoreSeries {
    /// Points in time order.
    pub points: Vec<MapScorePoint>,
}

impl MapScoreSeries {
    /// Append a point.
    pub fn push(&mut self, time_s: f64, distance_m: f64, score: MapScore) {
        self.points.push(MapScorePoint {
            time_s,
            distance_m,
            score,
        });
    }

    /// Novel terrain labelled Unknown before its first touch, for `pick`'s
    /// map: the novel cells and those labelled Unknown pooled over every
    /// scored frame that had novel terrain in view (each frame counts its
    /// cells once), and the share at the last such frame (just before the
    /// last novel material was first touched, the hardest moment).
    pub fn novel_unknown_before_touch(
        &self,
        pick: impl Fn(&QualityScore) -> &MapQuality,
    ) -> NovelBeforeTouch {
        let mut r = NovelBeforeTouch::default();
        for p in &self.points {
            let q = pick(&p.score.quality);
            if q.novel_cells > 0 {
                r.frames += 1;
                r.cells += q.novel_cells;
                r.unknown += q.novel_unknown;
                r.last_frame_share = q.share_novel_unknown;
                r.last_frame_distance_m = Some(p.distance_m);
            }
        }
        r.pooled_share = ratio(r.unknown, r.cells);
        r
    }

    /// The series as `(distance_m, value)` lines of the learned map:
    /// safety (share of claims with the true DP/W below), informativeness
    /// on terrain classes already touched and over all seen cells, share
    /// of novel terrain labelled Unknown, most-probable-class accuracy.
    pub fn lines(&self) -> Vec<Series> {
        let line = |name: &str,
                    color: usize,
                    secondary: bool,
                    f: &dyn Fn(&MapQuality) -> Option<f64>| Series {
            name: name.into(),
            color,
            points: self
                .points
                .iter()
                .filter_map(|p| f(&p.score.quality.ours).map(|v| (p.distance_m, v)))
                .collect(),
            is_secondary: secondary,
        };
        vec![
            line("safety: claims with true DP/W below", 3, false, &|q| {
                q.share_true_below
            }),
            line("informativeness, touched classes", 2, false, &|q| {
                q.informativeness_touched_classes
            }),
            line("novel terrain labelled U", 1, false, &|q| {
                q.share_novel_unknown
            }),
            line("informativeness, all seen cells", 5, true, &|q| {
                q.informativeness
            }),
            line("most probable class accuracy", 4, true, &|q| {
                q.most_probable_accuracy
            }),
        ]
    }
}

/// Plot a series against distance travelled to `path` (PNG, written
/// through a temporary file and a rename), with the 20 % allowance line.
///
/// # Errors
/// [`RunError::Report`], [`RunError::Io`].
pub fn plot_series(path: &Path, series: &MapScoreSeries, title: &str) -> Result<()> {
    let mut lines = series.lines();
    let x_max = series
        .points
        .iter()
        .map(|p| p.distance_m)
        .filter(|d| d.is_finite())
        .fold(0.0_f64, f64::max)
        .max(0.1);
    let allowed = series
        .points
        .first()
        .map_or(0.2, |p| p.score.quality.allowed_share_below);
    lines.push(Series {
        name: format!("allowed share below ({:.0} %)", 100.0 * allowed),
        color: 3,
        points: vec![(0.0, allowed), (x_max, allowed)],
        is_secondary: true,
    });
    let axes = Axes {
        title: title.into(),
        x_desc: "distance travelled, m (pose estimate)".into(),
        y_desc: "fraction of map cells".into(),
        x: (0.0, x_max),
        y: (0.0, 1.02),
    };
    Ok(write_atomic_with(path, |tmp| {
        line_chart(tmp, &axes, &lines, false)
    })?)
}
