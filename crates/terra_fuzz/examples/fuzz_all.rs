//! Thousands of mutants per input format, with a count table.
//!
//! ```text
//! cargo run --release -p terra_fuzz --example fuzz_all -- [--per-format N] [--seed S] [--only TEXT]
//! cargo run --release -p terra_fuzz --example fuzz_all -- [--seed S] --write-mutant NAME INDEX FILE
//! ```
//!
//! Each target runs in a child process (this program with `--child`), so
//! an abort (a failed huge allocation, a stack overflow) is counted and the
//! run goes on after the aborting mutant. Exit code 1 when any mutant
//! panicked, aborted, hung, over-allocated or gave an error not naming the
//! file; the first failures of each target are listed with their index.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use terra_fuzz::alloc::CountingAlloc;
use terra_fuzz::runner::{self, Outcome, Tally};
use terra_fuzz::targets::Fixtures;

// Peak allocation per parse (see terra_fuzz::alloc).
#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

type BoxError = Box<dyn std::error::Error + Send + Sync>;

struct Options {
    per_format: usize,
    seed: u64,
    only: Option<String>,
    child: Option<(String, usize, usize)>,
    write: Option<(String, usize, String)>,
}

fn options() -> Result<Options, BoxError> {
    let mut o = Options {
        per_format: 2000,
        seed: 16,
        only: None,
        child: None,
        write: None,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    let value = |i: usize| args.get(i + 1).cloned().ok_or("missing value");
    while i < args.len() {
        match args[i].as_str() {
            "--per-format" => o.per_format = value(i)?.parse()?,
            "--seed" => o.seed = value(i)?.parse()?,
            "--only" => o.only = Some(value(i)?),
            "--child" => {
                let from = args.get(i + 2).ok_or("--child NAME FROM TO")?.parse()?;
                let to = args.get(i + 3).ok_or("--child NAME FROM TO")?.parse()?;
                o.child = Some((value(i)?, from, to));
                i += 2;
            }
            "--write-mutant" => {
                let index = args
                    .get(i + 2)
                    .ok_or("--write-mutant NAME INDEX FILE")?
                    .parse()?;
                let file = args
                    .get(i + 3)
                    .ok_or("--write-mutant NAME INDEX FILE")?
                    .clone();
                o.write = Some((value(i)?, index, file));
                i += 2;
            }
            a => return Err(format!("unknown argument {a}").into()),
        }
        i += 2;
    }
    Ok(o)
}

/// Child: run mutants `from..to` of one target, one line per mutant.
fn child(seed: u64, name: &str, from: usize, to: usize) -> Result<(), BoxError> {
    std::panic::set_hook(Box::new(|_| {}));
    let fixtures = Fixtures::new()?;
    let t = fixtures
        .targets
        .iter()
        .find(|t| t.name == name)
        .ok_or_else(|| format!("no target {name:?}"))?;
    let mut out = std::io::stdout().lock();
    for index in from..to {
        let m = runner::mutant(t, seed, index);
        std::fs::write(&t.file, &m.bytes)?;
        let start = Instant::now();
        let o = runner::parse_once(t, m.bytes.len())?;
        let code = match &o {
            Outcome::CleanRead => "read",
            Outcome::CleanError => "error",
            Outcome::Unnamed(_) => "unnamed",
            Outcome::Panic(_) => "panic",
            Outcome::Hang => "hang",
            Outcome::OverAlloc { .. } => "alloc",
        };
        let detail = match &o {
            Outcome::Unnamed(m) | Outcome::Panic(m) => m.clone(),
            Outcome::OverAlloc { peak, budget } => format!("{peak} > {budget}"),
            _ => String::new(),
        };
        let one_line = |s: &str| s.replace(['\n', '\t'], " ");
        writeln!(
            out,
            "{index}\t{code}\t{:.6}\t{}\t{}",
            start.elapsed().as_secs_f64(),
            one_line(&m.how),
            one_line(&detail)
        )?;
        out.flush()?;
        if o == Outcome::Hang {
            // The hung thread holds the fixture: end here, the parent goes on.
            std::process::exit(0);
        }
    }
    Ok(())
}

fn outcome_of(code: &str, detail: &str) -> Outcome {
    match code {
        "read" => Outcome::CleanRead,
        "error" => Outcome::CleanError,
        "unnamed" => Outcome::Unnamed(detail.to_owned()),
        "panic" => Outcome::Panic(detail.to_owned()),
        "hang" => Outcome::Hang,
        _ => {
            let mut n = detail.split(" > ").map(|v| v.parse().unwrap_or(0));
            Outcome::OverAlloc {
                peak: n.next().unwrap_or(0),
                budget: n.next().unwrap_or(0),
            }
        }
    }
}

/// Parent: run one target in children, restarting after an abort.
fn run_target(seed: u64, name: &str, n: usize) -> Result<Tally, BoxError> {
    let exe = std::env::current_exe()?;
    let mut tally = Tally::default();
    let mut next = 0;
    while next < n {
        let mut proc = Command::new(&exe)
            .args(["--seed", &seed.to_string(), "--child", name])
            .args([next.to_string(), n.to_string()])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()?;
        let stdout = proc.stdout.take().ok_or("no child stdout")?;
        let mut hang = false;
        for line in BufReader::new(stdout).lines() {
            let line = line?;
            let f: Vec<&str> = line.splitn(5, '\t').collect();
            let [i, code, secs, how, detail] = f.as_slice() else {
                continue;
            };
            let index: usize = i.parse()?;
            tally.elapsed += Duration::from_secs_f64(secs.parse()?);
            hang |= *code == "hang";
            tally.add(index, how, outcome_of(code, detail));
            next = index + 1;
        }
        let status = proc.wait()?;
        if !status.success() && next < n {
            // The child died in mutant `next`: an abort.
            tally.mutants += 1;
            tally.aborts += 1;
            if tally.failures.len() < runner::KEPT_FAILURES {
                let m = {
                    let f = Fixtures::new()?;
                    let t = f.targets.iter().find(|t| t.name == name).ok_or("gone")?;
                    runner::mutant(t, seed, next)
                };
                tally.failures.push((
                    next,
                    m.how,
                    Outcome::Panic(format!("process aborted: {status}")),
                ));
            }
            next += 1;
        } else if hang {
            break;
        } else if !status.success() {
            return Err(format!("child for {name} failed: {status}").into());
        }
    }
    Ok(tally)
}

fn main() -> Result<(), BoxError> {
    let o = options()?;
    if let Some((name, index, file)) = &o.write {
        let f = Fixtures::new()?;
        let t = f
            .targets
            .iter()
            .find(|t| t.name == *name)
            .ok_or("no such target")?;
        let m = runner::mutant(t, o.seed, *index);
        std::fs::write(file, &m.bytes)?;
        println!("{}: mutant {index} ({}) written to {file}", t.name, m.how);
        return Ok(());
    }
    if let Some((name, from, to)) = &o.child {
        return child(o.seed, name, *from, *to);
    }
    let names: Vec<String> = Fixtures::new()?
        .targets
        .iter()
        .map(|t| t.name.clone())
        .filter(|n| o.only.as_ref().is_none_or(|s| n.contains(s.as_str())))
        .collect();
    let start = Instant::now();
    let mut rows = Vec::new();
    for name in &names {
        let t = run_target(o.seed, name, o.per_format)?;
        eprintln!(
            "{name}: {} mutants, {} clean, {:.1} s",
            t.mutants,
            t.clean_reads + t.clean_errors,
            t.elapsed.as_secs_f64()
        );
        rows.push((name.clone(), t));
    }
    println!(
        "seed {}, {} mutants per format, wall {:.1} s\n",
        o.seed,
        o.per_format,
        start.elapsed().as_secs_f64()
    );
    println!("{}", runner::table(&rows));
    let mut bad = false;
    for (name, t) in &rows {
        for (i, how, outcome) in &t.failures {
            bad = true;
            println!("{name} mutant {i} ({how}): {outcome}");
        }
    }
    if bad {
        std::process::exit(1);
    }
    Ok(())
}
