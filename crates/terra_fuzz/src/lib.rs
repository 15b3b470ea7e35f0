//! # terra_fuzz — every input parser under randomized attack
//!
//! A seeded corruption harness on the stable toolchain (`cargo fuzz` needs
//! nightly). [`targets::Fixtures`] writes valid seed files with the
//! project's own writers — a sample log with cameras (manifest, every
//! `.npy` stream, the WAV, stereo and belly PNGs, range `.npy`), a v2 log
//! with channel streams and terrain labels, the built-in scenario TOMLs,
//! LIBSVM data and model files of a small trained SVM, the CSV import
//! mapping and its data, a map folder (`map.json` and its layers) — and
//! lists one [`targets::Target`] per file. [`mutate::mutate`] corrupts a
//! seed (bit flips, byte runs, truncation at structural boundaries and at
//! random, huge and negative length/shape fields, NaN/inf/−0 numbers, deep
//! nesting, invalid UTF-8), and [`runner::run_target`] parses each mutant
//! on its own thread and classifies it ([`runner::Outcome`]): a clean read
//! or an error naming the file is fine; a panic, a hang beyond
//! [`runner::TIME_LIMIT`], an allocation beyond [`runner::alloc_budget`]
//! (measured by [`alloc::CountingAlloc`] when the binary installs it) or
//! an error not naming the file is a bug.
//!
//! `tests/fuzz_slice.rs` is the fast CI slice; `cargo run --release -p
//! terra_fuzz --example fuzz_all -- --per-format 2000` runs thousands per
//! format, each format in child processes so an abort is counted, not
//! fatal, and prints the table. The CLI side (the real `terralearn`
//! binary on mutants) is `crates/terralearn/tests/fuzz_cli.rs`.
//!
//! **Boundary:** test tooling only; no crate depends on it. **Invariant:**
//! mutant `i` of a target under seed `s` is the same bytes on every run
//! ([`runner::mutant_rng`]).
//!
//! ## Example
//! ```
//! use terra_fuzz::{runner, targets::Fixtures};
//!
//! let fixtures = Fixtures::new()?;
//! let manifest = fixtures
//!     .targets
//!     .iter()
//!     .find(|t| t.name.ends_with("manifest.json"))
//!     .expect("the log's manifest is a target");
//! let tally = runner::run_target(manifest, 7, 0..20)?;
//! assert_eq!(tally.mutants, 20);
//! assert!(tally.all_clean(), "{:?}", tally.failures);
//! # Ok::<(), Box<dyn std::error::Error + Send + Sync>>(())
//! ```
#![deny(missing_docs)]

pub mod alloc;
pub mod mutate;
pub mod runner;
pub mod targets;
