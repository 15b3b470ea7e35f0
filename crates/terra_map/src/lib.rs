//! # terra_map — what the rover knows about each 20 cm patch
//!
//! Brief overview: the terrain map side of terralearn (thesis 1.4.2,
//! 5.1.2). Today it holds the **patch-label agreement** rule of 5.1.2.2:
//! the rover drives slowly, so several 1 s proprioceptive segments fall on
//! one 20 cm patch; each is classified on its own, and the patch gets a
//! label only if all of them agree. This is the call the self-supervised
//! learner (`terra_system`) makes before it recalls a patch's stored
//! appearance for training: "label for patch P, or none". The appearance
//! memory and the class/property fusion map (5.1.2.4, 5.2.2.5) will live
//! here as well.
//!
//! Place in the data flow (ARCHITECTURE.md, layer 1): proprioceptive
//! labels from `terra_learn` classifiers on `terra_signal` features come
//! in, keyed by the `terra_core::grid::PatchIndex` under the right-front
//! wheel; patch labels go out. Depends on `terra_core` only; no I/O.
//!
//! Main types:
//! * [`PatchLabels`] — accumulates `(PatchIndex, label)` observations.
//! * [`PatchLabelStatus`] — unobserved, agreed (with the segment count)
//!   or disagreed, for one patch.
//!
//! ## Example
//! ```
//! use terra_core::{grid::PatchIndex, TerrainClass};
//! use terra_map::PatchLabels;
//!
//! let p = PatchIndex { forward: 3, right: 0 };
//! let q = PatchIndex { forward: 4, right: 0 };
//! let mut labels = PatchLabels::new();
//! labels.observe(p, TerrainClass::Sand);
//! labels.observe(p, TerrainClass::Sand);
//! labels.observe(q, TerrainClass::Sand);
//! labels.observe(q, TerrainClass::Rock); // the segments on q disagree
//! assert_eq!(labels.label(p), Some(TerrainClass::Sand));
//! assert_eq!(labels.label(q), None);
//! assert_eq!(labels.labelled().collect::<Vec<_>>(), vec![(p, TerrainClass::Sand)]);
//! ```
#![deny(missing_docs)]

pub mod patch_labels;

pub use patch_labels::{PatchLabelStatus, PatchLabels};
