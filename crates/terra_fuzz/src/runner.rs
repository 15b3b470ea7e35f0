//! Run mutants through a parser and classify what happened.

use std::fmt;
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::mutate::{Mutant, mutate};
use crate::targets::Target;

/// Allocation floor of every parse: 64 MiB. A parse may always allocate
/// this much (a log's validator keeps a few arrays beside the file, PNG
/// decoding holds the pixels of a frame, the `csv` and `toml` crates keep
/// their own buffers); beyond it, at most [`ALLOC_PER_INPUT_BYTE`] times
/// the input's size.
pub const ALLOC_FLOOR_BYTES: usize = 64 << 20;

/// Allowed peak allocation per byte of input beyond the floor: 64. A
/// `.npy` is decoded into an array of its own size, once more when made
/// standard layout, then into typed samples (a pose row of 56 bytes
/// becomes a `PoseSample` of about the same size); 64 leaves room for that
/// and catches anything that follows a header's claim instead of the data.
pub const ALLOC_PER_INPUT_BYTE: usize = 64;

/// Time one parse may take before it counts as a hang.
pub const TIME_LIMIT: Duration = Duration::from_secs(10);

/// Stack of the thread a parse runs on: the 8 MiB of a Linux main thread,
/// so deep recursion overflows here exactly when it would in the CLI.
pub const PARSE_STACK_BYTES: usize = 8 << 20;

/// The allocation budget of a parse of an input of `input_len` bytes.
pub fn alloc_budget(input_len: usize) -> usize {
    ALLOC_FLOOR_BYTES.max(ALLOC_PER_INPUT_BYTE.saturating_mul(input_len))
}

/// What one mutant did to the parser.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Parsed without error (the mutation kept the file valid).
    CleanRead,
    /// An error naming the file.
    CleanError,
    /// An error that does not name the file.
    Unnamed(String),
    /// The parser panicked.
    Panic(String),
    /// The parser took longer than [`TIME_LIMIT`].
    Hang,
    /// The parse allocated more than its budget.
    OverAlloc {
        /// Peak bytes live during the parse.
        peak: usize,
        /// The budget, [`alloc_budget`].
        budget: usize,
    },
}

impl Outcome {
    /// A clean read or a clean error: what every mutant must give.
    pub fn is_ok(&self) -> bool {
        matches!(self, Outcome::CleanRead | Outcome::CleanError)
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::CleanRead => write!(f, "clean read"),
            Outcome::CleanError => write!(f, "clean error"),
            Outcome::Unnamed(e) => write!(f, "error not naming the file: {e}"),
            Outcome::Panic(m) => write!(f, "panic: {m}"),
            Outcome::Hang => write!(f, "hang (> {} s)", TIME_LIMIT.as_secs()),
            Outcome::OverAlloc { peak, budget } => {
                write!(f, "allocated {peak} bytes, budget {budget}")
            }
        }
    }
}

/// The RNG of mutant `index` of target `target` under run seed `seed`:
/// any mutant is reproduced from these three alone.
pub fn mutant_rng(seed: u64, target: &str, index: usize) -> ChaCha8Rng {
    // FNV-1a of the target name, mixed with the seed and index.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in target.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    let mut rng_seed = [0u8; 32];
    rng_seed[..8].copy_from_slice(&seed.to_le_bytes());
    rng_seed[8..16].copy_from_slice(&h.to_le_bytes());
    rng_seed[16..24].copy_from_slice(&(index as u64).to_le_bytes());
    ChaCha8Rng::from_seed(rng_seed)
}

/// Mutant `index` of `target` (which seed file it starts from is also
/// chosen by the index).
pub fn mutant(target: &Target, seed: u64, index: usize) -> Mutant {
    let mut rng = mutant_rng(seed, &target.name, index);
    let base = &target.seeds[index % target.seeds.len()];
    mutate(target.kind, base, &mut rng)
}

/// Run `target`'s parser on the bytes now in its file, on a thread with
/// [`PARSE_STACK_BYTES`] of stack, under [`TIME_LIMIT`], measuring the
/// allocation peak when [`crate::alloc::CountingAlloc`] is installed.
/// `Err` only when the thread cannot be started.
pub fn parse_once(target: &Target, input_len: usize) -> std::io::Result<Outcome> {
    let parse = target.parse.clone();
    let (tx, rx) = mpsc::channel();
    let baseline = crate::alloc::start();
    std::thread::Builder::new()
        .name(format!("parse {}", target.name))
        .stack_size(PARSE_STACK_BYTES)
        .spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parse()));
            let _ = tx.send(r);
        })?;
    let result = match rx.recv_timeout(TIME_LIMIT) {
        Ok(r) => r,
        Err(_) => return Ok(Outcome::Hang),
    };
    let peak = crate::alloc::peak_since(baseline);
    let budget = alloc_budget(input_len);
    if crate::alloc::installed() && peak > budget {
        return Ok(Outcome::OverAlloc { peak, budget });
    }
    Ok(match result {
        Ok(Ok(())) => Outcome::CleanRead,
        Ok(Err(message)) => {
            if names_file(&message, &target.file)
                || target.also_named.iter().any(|f| names_file(&message, f))
            {
                Outcome::CleanError
            } else {
                Outcome::Unnamed(message)
            }
        }
        Err(payload) => Outcome::Panic(panic_message(payload.as_ref())),
    })
}

/// Whether an error message names `file` (its full path as given).
pub fn names_file(message: &str, file: &Path) -> bool {
    message.contains(&file.display().to_string())
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(non-string panic payload)".to_owned())
}

/// Counts of outcomes for one target.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Tally {
    /// Mutants run.
    pub mutants: usize,
    /// Clean reads.
    pub clean_reads: usize,
    /// Clean errors (naming the file).
    pub clean_errors: usize,
    /// Errors that did not name the file.
    pub unnamed: usize,
    /// Panics.
    pub panics: usize,
    /// Aborts (only a harness that runs parses in child processes sees them).
    pub aborts: usize,
    /// Hangs.
    pub hangs: usize,
    /// Over-allocations.
    pub over_allocs: usize,
    /// Wall time of all parses of this target.
    pub elapsed: Duration,
    /// The first few failures: mutant index, what was done, the outcome.
    pub failures: Vec<(usize, String, Outcome)>,
}

/// Failures kept per target in [`Tally::failures`].
pub const KEPT_FAILURES: usize = 5;

impl Tally {
    /// Count one outcome.
    pub fn add(&mut self, index: usize, how: &str, outcome: Outcome) {
        self.mutants += 1;
        match &outcome {
            Outcome::CleanRead => self.clean_reads += 1,
            Outcome::CleanError => self.clean_errors += 1,
            Outcome::Unnamed(_) => self.unnamed += 1,
            Outcome::Panic(_) => self.panics += 1,
            Outcome::Hang => self.hangs += 1,
            Outcome::OverAlloc { .. } => self.over_allocs += 1,
        }
        if !outcome.is_ok() && self.failures.len() < KEPT_FAILURES {
            self.failures.push((index, how.to_owned(), outcome));
        }
    }

    /// Every mutant gave a clean read or a clean error.
    pub fn all_clean(&self) -> bool {
        self.unnamed + self.panics + self.aborts + self.hangs + self.over_allocs == 0
    }
}

/// Run mutants `range` of `target` with run seed `seed`: write each to the
/// target's file, parse, classify; the valid seed file is put back after.
/// Stops early after a hang (the hung thread still holds the fixture).
///
/// # Errors
/// When a file cannot be written or the parse thread cannot start.
pub fn run_target(
    target: &Target,
    seed: u64,
    range: std::ops::Range<usize>,
) -> std::io::Result<Tally> {
    let mut tally = Tally::default();
    let start = Instant::now();
    for index in range {
        let m = mutant(target, seed, index);
        std::fs::write(&target.file, &m.bytes)?;
        let outcome = parse_once(target, m.bytes.len())?;
        let hang = outcome == Outcome::Hang;
        tally.add(index, &m.how, outcome);
        if hang {
            break;
        }
    }
    std::fs::write(&target.file, &target.seeds[0])?;
    tally.elapsed = start.elapsed();
    Ok(tally)
}

/// A table of tallies, one row per target, plus a total row.
pub fn table(rows: &[(String, Tally)]) -> String {
    let mut out = format!(
        "{:<34} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>6} {:>6} {:>8}\n",
        "format",
        "mutants",
        "reads",
        "errors",
        "unnamed",
        "panics",
        "aborts",
        "hangs",
        "alloc",
        "time_s"
    );
    let mut total = Tally::default();
    let mut line = |name: &str, t: &Tally| {
        out.push_str(&format!(
            "{:<34} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>6} {:>6} {:>8.2}\n",
            name,
            t.mutants,
            t.clean_reads,
            t.clean_errors,
            t.unnamed,
            t.panics,
            t.aborts,
            t.hangs,
            t.over_allocs,
            t.elapsed.as_secs_f64()
        ));
    };
    for (name, t) in rows {
        line(name, t);
        total.mutants += t.mutants;
        total.clean_reads += t.clean_reads;
        total.clean_errors += t.clean_errors;
        total.unnamed += t.unnamed;
        total.panics += t.panics;
        total.aborts += t.aborts;
        total.hangs += t.hangs;
        total.over_allocs += t.over_allocs;
        total.elapsed += t.elapsed;
    }
    line("TOTAL", &total);
    out
}
