//! The CI slice of the corruption harness: a few dozen mutants of every
//! input file, each parsed under the counting allocator, a time limit and
//! `catch_unwind`; any panic, hang, over-allocation or error that does not
//! name the file fails the test with the mutant's index and mutation.
//!
//! Reproduce a failure with `cargo run --release -p terra_fuzz --example
//! fuzz_all -- --seed 16 --only '<target name>'`.

use std::sync::Arc;

use terra_fuzz::alloc::{self, CountingAlloc};
use terra_fuzz::mutate::Kind;
use terra_fuzz::runner::{self, Outcome, Tally};
use terra_fuzz::targets::{Fixtures, ParseFn, Target};

// The counting allocator (the crate's one scoped `unsafe impl`, see
// `terra_fuzz::alloc`) measures each parse's peak.
#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// The run seed of the slice (issue 16).
const SEED: u64 = 16;
/// Mutants per target in the slice: about 1500 parses in all.
const PER_TARGET: usize = 32;

/// The allocation counters are process-wide: one test measures at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

type TestResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

#[test]
fn every_parser_survives_a_slice_of_mutants() -> TestResult {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let fixtures = Fixtures::new()?;
    assert!(alloc::installed(), "the counting allocator is installed");
    let mut rows: Vec<(String, Tally)> = Vec::new();
    for t in &fixtures.targets {
        rows.push((t.name.clone(), runner::run_target(t, SEED, 0..PER_TARGET)?));
    }
    eprintln!("{}", runner::table(&rows));
    let failures: Vec<String> = rows
        .iter()
        .flat_map(|(name, t)| {
            t.failures
                .iter()
                .map(move |(i, how, o)| format!("{name} mutant {i} ({how}): {o}"))
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Every format is covered, and the mutants do reach the error paths.
    for needle in [
        "manifest",
        " npy ",
        "range npy",
        " wav ",
        " png ",
        " csv ",
        "scenario",
        "svm libsvm",
        "svm model",
        "import mapping",
        "import csv",
        "map map.json",
        "map dpw.npy",
    ] {
        let hit: Vec<&Tally> = rows
            .iter()
            .filter(|(n, _)| n.contains(needle))
            .map(|(_, t)| t)
            .collect();
        assert!(!hit.is_empty(), "no target for {needle:?}");
        assert!(
            hit.iter().all(|t| t.clean_errors > 0),
            "{needle:?}: no mutant reached an error"
        );
    }
    Ok(())
}

fn fake(name: &str, file: std::path::PathBuf, parse: ParseFn) -> Target {
    Target {
        name: name.to_owned(),
        kind: Kind::Text,
        file,
        seeds: vec![b"1 2 3\n".to_vec()],
        parse,
        also_named: Vec::new(),
    }
}

#[test]
fn the_runner_catches_panics_big_allocations_and_unnamed_errors() -> TestResult {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir()?;
    let file = dir.path().join("input.txt");
    let shown = file.display().to_string();
    type Expect = fn(&Outcome) -> bool;
    let cases: Vec<(Target, Expect)> = vec![
        (
            fake("panics", file.clone(), Arc::new(|| panic!("boom"))),
            |o| matches!(o, Outcome::Panic(m) if m == "boom"),
        ),
        (
            fake(
                "allocates",
                file.clone(),
                Arc::new(|| {
                    let v = std::hint::black_box(vec![1u8; 2 * runner::ALLOC_FLOOR_BYTES]);
                    Err(format!("{}", v.len()))
                }),
            ),
            |o| matches!(o, Outcome::OverAlloc { .. }),
        ),
        (
            fake("unnamed", file.clone(), Arc::new(|| Err("bad".to_owned()))),
            |o| matches!(o, Outcome::Unnamed(_)),
        ),
        (
            fake(
                "named",
                file.clone(),
                Arc::new(move || Err(format!("{shown}: bad"))),
            ),
            |o| *o == Outcome::CleanError,
        ),
    ];
    for (t, expected) in &cases {
        let tally = runner::run_target(t, SEED, 0..3)?;
        assert_eq!(tally.mutants, 3);
        let o = runner::parse_once(t, 6)?;
        assert!(expected(&o), "{}: {o}", t.name);
        assert_eq!(tally.all_clean(), t.name == "named", "{}", t.name);
    }
    Ok(())
}
