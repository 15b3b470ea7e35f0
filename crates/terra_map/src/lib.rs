//! # terra_map — what the rover knows about each 20 cm patch
//!
//! Brief overview: the terrain map side of terralearn (thesis 1.4.2,
//! 5.1.2, 5.2.2.5). It holds everything the self-supervised learner
//! (`terra_system`) remembers between seeing a patch and driving over it,
//! and the map it produces:
//!
//! * [`PatchLabels`] — the label agreement rule of 5.1.2.2: a patch gets a
//!   proprioceptive label only if all its 1 s segments agree.
//! * [`memory::AppearanceMemory`] — remote training memory (5.1.2.4.2):
//!   one stored stereo view per patch and range bin (nearest in its bin by
//!   default, pixel cap), recalled when the wheel labels the patch.
//! * [`buffer::TrainingBuffer`] — the training buffer (5.1.2.4.3, footnote
//!   27): at most 400 feature sets per class, the footnote's addition rule,
//!   seeded random discard of older sets; rows + labels for the visual
//!   classifier and known-terrain rows for the novelty detector.
//! * [`fusion::conservative_dpw`] — class/property fusion (5.2.2.5): the
//!   highest DP/W with at least 80 % probability that the true value is
//!   higher, from `[P(A..E), P(Unknown)]`.
//! * [`map::TerrainMap`] — the terrain property map: 20 cm cells in the
//!   inertial frame with topography, geometry, proprioceptive label and
//!   DP/W bounds where the wheel touched, the latest class probabilities
//!   and their fusion; dense [`map::MapLayers`] for output.
//!
//! Place in the data flow (ARCHITECTURE.md, layer 1): `terra_vision`
//! patch appearances and `terra_learn` classifier outputs come in, keyed by
//! `terra_core::grid::PatchIndex` computed from the pose *estimate*;
//! training rows and the map go out. Depends on `terra_core` only (plus
//! `rand`/`rand_chacha` for the seeded buffer discard and `thiserror`); no
//! I/O. The map's pictures live in `terra_report`, its file format in
//! `terra_run`.
//!
//! ## Example
//! One patch seen by the cameras, then labelled by the wheel, then used for
//! training; a classified patch ahead fused into the map:
//! ```
//! use terra_core::{appearance::PatchAppearance, grid::PatchIndex, TerrainPrediction, Timestamp, TractionClass};
//! use terra_map::{
//!     AppearanceMemory, ClassLegend, FrameObservation, MemoryConfig, TerrainMap,
//!     TrainingBuffer, TrainingBufferConfig,
//! };
//!
//! let seen = PatchIndex { forward: 3, right: 0 };
//! let mut memory = AppearanceMemory::new(MemoryConfig::default())?;
//! memory.store(PatchAppearance {
//!     patch: seen,
//!     time: Timestamp::from_secs_f64(1.5),
//!     pixels: vec![[0.1; 13]; 50],
//!     geometry: Some([0.05, 1e-4, 2e-4, 0.03]),
//!     mean_range_m: 2.5,
//! })?;
//!
//! // Later the wheel reaches the patch and the DP/W bounds say class B.
//! let mut buffer = TrainingBuffer::new(TrainingBufferConfig::default())?;
//! if let Some(view) = memory.recall(seen) {
//!     let report = buffer.add_appearance(TractionClass::B, view)?;
//!     assert_eq!(report.added, 50);
//! }
//! let training = buffer.training_set(); // 50 x 17 rows, labels
//! assert_eq!((training.rows.len(), training.labels[0]), (50, TractionClass::B));
//!
//! // A patch ahead classified as [P(A..E), P(Unknown)]: the 5.2.2.5 example.
//! let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
//! let ahead = PatchIndex { forward: 20, right: 1 };
//! map.update_from_frame(
//!     Timestamp::from_secs_f64(3.0),
//!     &[FrameObservation {
//!         patch: ahead,
//!         topography: None,
//!         geometry: None,
//!         probabilities: Some(TerrainPrediction::new(vec![0.50, 0.25, 0.06, 0.10, 0.04, 0.05])?),
//!     }],
//! );
//! assert_eq!(map.cell(ahead).and_then(|c| c.dpw()), Some(0.1));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod buffer;
mod error;
pub mod fusion;
pub mod map;
pub mod memory;
pub mod patch_labels;

pub use buffer::{AddReport, TrainingBuffer, TrainingBufferConfig, TrainingSet};
pub use error::{MapError, Result};
pub use fusion::{ClassProbabilities6, ConservativeDpw, THESIS_CONFIDENCE, conservative_dpw};
pub use map::{
    CellPrediction, ClassLegend, DpwBounds, FrameObservation, FrameUpdate, Fused, MapCell,
    MapLayers, PatchBounds, PatchTopography, ProprioCell, Reclassification, TerrainMap, Topography,
};
pub use memory::{AppearanceMemory, KeepPolicy, MemoryConfig, StoreOutcome, StoreReport};
pub use patch_labels::{PatchLabelStatus, PatchLabels};
