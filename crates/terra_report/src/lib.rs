//! # terra_report — figures, tables and output folders of terralearn
//!
//! Brief overview: everything that turns results into files a person
//! reads, shared by the experiments (`terra_eval`) and the main job
//! (`terra_run`):
//! * [`font`] — the one embedded font (DejaVu Sans under `assets/`), so
//!   figures need no system fonts;
//! * [`plot`] — line charts, scatter panels, per-class ROC figures
//!   ([`plot::draw_class_roc`]), image panels with a class legend, the
//!   fixed colour palette;
//! * [`map_view`] — pictures of a `terra_map::TerrainMap`: plan view with
//!   class letters and DP/W shading (Figs. 5-12b..5-14b), oblique 3-D view
//!   (Fig. 5-12a);
//! * [`table`] — the "thesis beside ours" markdown tables;
//! * [`stats`] — mean and standard deviation with 95 % intervals and their
//!   text; [`pca`] — principal components (Fig. 2-5);
//! * [`output`] — [`output::write_atomic`] (temporary file + rename), the
//!   one way every crate above writes a file, and [`output::OutputDir`];
//! * [`bounds`] — DP/W bound figures (Figs. 4-12 to 4-16);
//! * [`index`] — one `index.md` over several report folders;
//! * [`progress`] — progress bars for long loops;
//! * [`tint`] — camera images tinted by class for figures.
//!
//! Place in the data flow (ARCHITECTURE.md, layer 3, bottom): reads results
//! and maps, never logs or truth. **Invariant:** same input ⇒ same bytes
//! (fixed palette, embedded font, JSON fields in declaration order).
//!
//! ## Example
//! ```
//! use terra_report::output::OutputDir;
//! use terra_report::stats::MeanStd;
//! use terra_report::table::ThesisTable;
//!
//! let tp = MeanStd::of(&[0.93, 0.95, 0.97]);
//! let mut table = ThesisTable::new(&["", "%TP"]);
//! table.row(["thesis", "95.1 %"]);
//! table.row(["ours".to_string(), tp.mean_text(100.0)]);
//! let md = table.markdown();
//! assert!(md.starts_with("| | %TP |\n|---|---|\n| thesis | 95.1 % |\n| ours | 95.0 % ["));
//!
//! let dir = tempfile::tempdir()?;
//! let mut out = OutputDir::create(dir.path())?;
//! out.write_text("table.md", &md)?; // temporary file + rename
//! assert_eq!(std::fs::read_to_string(dir.path().join("table.md"))?, md);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod bounds;
mod error;
pub mod font;
pub mod index;
pub mod map_view;
pub mod output;
pub mod pca;
pub mod plot;
pub mod progress;
pub mod stats;
pub mod table;
pub mod tint;

pub use error::{ReportError, Result};
