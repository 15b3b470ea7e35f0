//! `terralearn run --fault-sweep 0,0.1,...`: how the map's safety and
//! informativeness degrade as more of the sensor data is faulty
//! (issue 16, docs/faults.md).
//!
//! One scenario, a few seeds, a list of fault shares: at each share every
//! kind of [`crate::faults`] is injected at that share
//! ([`FaultSpec::uniform`], the fault seed = the simulation seed, so the
//! faults of a lower share are a subset of a higher one's), the learner
//! runs the whole traverse, and the final map is scored against truth
//! ([`crate::map_eval`]). Written: `faults.md` (the table), `faults.json`
//! (every run), `faults.png` (scores against the fault share), `run.json`
//! last.

use std::path::Path;

use serde::Serialize;
use terra_report::plot::{Axes, Series, line_chart};
use terra_report::stats::MeanStd;
use terra_sim::Scenario;

use crate::error::{Result, RunError};
use crate::faults::{FaultOutcome, FaultSpec};
use crate::folder::RunFolder;
use crate::map_eval::MapQuality;
use crate::session::{RunInput, RunOptions, SnapshotView, drive, prepare};

/// Most shares in one sweep.
pub const MAX_SHARES: usize = 21;

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepInput {
    /// The scenario (shortened as wanted; cameras are switched on).
    pub scenario: Scenario,
    /// Simulation seeds (each is also the fault seed).
    pub seeds: Vec<u64>,
    /// Fault shares in `[0, 1]`, every kind at that share.
    pub shares: Vec<f64>,
}

impl SweepInput {
    /// Check the lists.
    ///
    /// # Errors
    /// [`RunError::Config`]: no seeds, no shares, too many shares, a share
    /// outside `[0, 1]`.
    pub fn validate(&self) -> Result<()> {
        if self.seeds.is_empty() {
            return Err(RunError::Config("fault sweep: no seeds".into()));
        }
        if self.shares.is_empty() || self.shares.len() > MAX_SHARES {
            return Err(RunError::Config(format!(
                "fault sweep: {} shares; give 1 to {MAX_SHARES}",
                self.shares.len()
            )));
        }
        for &s in &self.shares {
            FaultSpec::uniform(s, 0).validate("fault sweep")?;
        }
        self.scenario
            .validate(&self.scenario.name)
            .map_err(|e| RunError::Config(format!("scenario {}: {e}", self.scenario.name)))?;
        Ok(())
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRun {
    /// Fault share of every kind.
    pub share: f64,
    /// Simulation and fault seed.
    pub seed: u64,
    /// Distance by odometry, m.
    pub distance_m: f64,
    /// Stereo frames in the log.
    pub frames_total: usize,
    /// Frames the learner mapped.
    pub frames_mapped: usize,
    /// Proprioceptive labels.
    pub labels: usize,
    /// Patches labelled (committed to training).
    pub patches_labelled: usize,
    /// Retrains.
    pub retrains: usize,
    /// The faults (none at share 0).
    pub faults: Option<FaultOutcome>,
    /// The final map's scores, cells as mapped (truth).
    pub quality: Option<MapQuality>,
    /// The same with the odometry's drift (and jumps) removed.
    pub quality_pose_corrected: Option<MapQuality>,
    /// Novel terrain labelled Unknown before its first touch, pooled over
    /// the traverse's scored frames.
    pub novel_unknown_before_touch: Option<f64>,
    /// Why not scored.
    pub note: Option<String>,
}

/// Means over seeds at one share.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// The share.
    pub share: f64,
    /// Faults injected (all kinds).
    pub faults_injected: MeanStd,
    /// Frames mapped.
    pub frames_mapped: MeanStd,
    /// Patches labelled.
    pub patches_labelled: MeanStd,
    /// Safety: claims with the true DP/W below.
    pub safety: MeanStd,
    /// Informativeness over all seen cells.
    pub informativeness: MeanStd,
    /// Informativeness on touched terrain classes.
    pub informativeness_touched: MeanStd,
    /// Most probable class right.
    pub most_probable: MeanStd,
    /// Novel terrain labelled Unknown before its first touch (pooled
    /// over the scored frames).
    pub novel_unknown: MeanStd,
    /// Seen cells.
    pub seen_cells: MeanStd,
    /// Safety, pose-corrected.
    pub safety_pose_corrected: MeanStd,
    /// Informativeness, pose-corrected.
    pub informativeness_pose_corrected: MeanStd,
}

/// Everything the sweep measured (`faults.json`).
#[derive(Debug, Clone, Serialize)]
pub struct SweepSummary {
    /// Scenario name.
    pub scenario: String,
    /// Its traverse distance, m.
    pub scenario_distance_m: f64,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// Every run, share by share.
    pub runs: Vec<SweepRun>,
    /// Means over seeds, one per share.
    pub rows: Vec<SweepRow>,
    /// Files written besides `run.json`.
    pub files_written: usize,
}

fn opt_stat(runs: &[&SweepRun], f: impl Fn(&SweepRun) -> Option<f64>) -> MeanStd {
    MeanStd::of(&runs.iter().filter_map(|r| f(r)).collect::<Vec<f64>>())
}

fn rows_of(runs: &[SweepRun], shares: &[f64]) -> Vec<SweepRow> {
    shares
        .iter()
        .map(|&share| {
            let at: Vec<&SweepRun> = runs.iter().filter(|r| r.share == share).collect();
            let q = |f: fn(&MapQuality) -> Option<f64>| {
                opt_stat(&at, |r| r.quality.as_ref().and_then(f))
            };
            let pc = |f: fn(&MapQuality) -> Option<f64>| {
                opt_stat(&at, |r| r.quality_pose_corrected.as_ref().and_then(f))
            };
            SweepRow {
                share,
                faults_injected: opt_stat(&at, |r| {
                    Some(r.faults.as_ref().map_or(0, |f| f.injected.total()) as f64)
                }),
                frames_mapped: opt_stat(&at, |r| Some(r.frames_mapped as f64)),
                patches_labelled: opt_stat(&at, |r| Some(r.patches_labelled as f64)),
                safety: q(|q| q.share_true_below),
                informativeness: q(|q| q.informativeness),
                informativeness_touched: q(|q| q.informativeness_touched_classes),
                most_probable: q(|q| q.most_probable_accuracy),
                novel_unknown: opt_stat(&at, |r| r.novel_unknown_before_touch),
                seen_cells: q(|q| Some(q.cells as f64)),
                safety_pose_corrected: pc(|q| q.share_true_below),
                informativeness_pose_corrected: pc(|q| q.informativeness),
            }
        })
        .collect()
}

/// Run the sweep and write `faults.md`, `faults.json`, `faults.png` and
/// `run.json` into `out`. `options.faults` is ignored (each share sets
/// its own); `options.show_progress` draws one bar over all runs.
///
/// # Errors
/// [`RunError`] from the input check (before the folder is touched), a
/// simulation, the learner or the folder.
pub fn run_fault_sweep(
    input: &SweepInput,
    options: &RunOptions,
    out: &Path,
) -> Result<SweepSummary> {
    input.validate()?;
    let mut folder = RunFolder::open(out)?;
    let bar = terra_report::progress::bar(
        (input.shares.len() * input.seeds.len()) as u64,
        "map quality under faults (full runs)",
        options.show_progress,
    );
    let mut runs = Vec::new();
    for &share in &input.shares {
        for &seed in &input.seeds {
            let inner = RunOptions {
                every: 0,
                moments_s: Vec::new(),
                show_progress: false,
                faults: Some(FaultSpec::uniform(share, seed)),
                ..options.clone()
            };
            let run = RunInput::Simulation {
                scenario: Box::new(input.scenario.clone()),
                seed,
            };
            let prepared = prepare(&run, &inner)?;
            let mut no_images = |_: &SnapshotView<'_>| -> Result<Vec<String>> { Ok(Vec::new()) };
            let o = drive(prepared, &inner, &mut no_images)?;
            runs.push(SweepRun {
                share,
                seed,
                distance_m: o.distance_m,
                frames_total: o.frames_total,
                frames_mapped: o.learner.frames_mapped,
                labels: o.learner.labels,
                patches_labelled: o.learner.patches_labelled,
                retrains: o.learner.retrains,
                faults: o.faults,
                quality: o.final_score.map(|s| s.quality.ours),
                quality_pose_corrected: o.final_score_pose_corrected.map(|s| s.quality.ours),
                novel_unknown_before_touch: o
                    .series
                    .novel_unknown_before_touch(|q| &q.ours)
                    .pooled_share,
                note: o.evaluation_note,
            });
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let rows = rows_of(&runs, &input.shares);
    let mut summary = SweepSummary {
        scenario: input.scenario.name.clone(),
        scenario_distance_m: input.scenario.drive.distance_m,
        seeds: input.seeds.clone(),
        runs,
        rows,
        files_written: 0,
    };
    folder.write_with("faults.png", |p| sweep_figure(p, &summary))?;
    summary.files_written = folder.written().len() + 2;
    folder.write_bytes("faults.md", sweep_markdown(&summary).as_bytes())?;
    folder.write_json("faults.json", &summary)?;
    folder.finish(&serde_json::json!({
        "kind": "fault_sweep",
        "scenario": summary.scenario,
        "distance_m": summary.scenario_distance_m,
        "seeds": summary.seeds,
        "shares": input.shares,
    }))?;
    Ok(summary)
}

/// The mean over seeds and, with several, the seeds' range
/// `mean (min–max)`: with a handful of seeds a t-interval says little.
fn range_text(runs: &[&SweepRun], f: &dyn Fn(&SweepRun) -> Option<f64>, percent: bool) -> String {
    let v: Vec<f64> = runs
        .iter()
        .filter_map(|r| f(r))
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return "—".into();
    }
    let (scale, digits, unit) = if percent {
        (100.0, 1, " %")
    } else {
        (1.0, 0, "")
    };
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let n = |x: f64| format!("{:.*}", digits, x * scale);
    if v.len() > 1 {
        format!("{}{unit} ({}–{})", n(mean), n(lo), n(hi))
    } else {
        format!("{}{unit}", n(mean))
    }
}

/// The table: one row per share, the mean over seeds and the seeds'
/// range (markdown).
pub fn sweep_table(s: &SweepSummary) -> String {
    let mut t = String::from(
        "| faults (each kind) | faults injected | frames mapped | patches labelled | seen cells | safety: claims with true DP/W below (≤ 20 %) | informativeness | informativeness, touched classes | most probable class right | novel terrain U before first touch | safety, pose-corrected | informativeness, pose-corrected |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    type Pick = fn(&SweepRun) -> Option<f64>;
    let cols: [(Pick, bool); 11] = [
        (
            |r| Some(r.faults.as_ref().map_or(0, |f| f.injected.total()) as f64),
            false,
        ),
        (|r| Some(r.frames_mapped as f64), false),
        (|r| Some(r.patches_labelled as f64), false),
        (|r| r.quality.as_ref().map(|q| q.cells as f64), false),
        (
            |r| r.quality.as_ref().and_then(|q| q.share_true_below),
            true,
        ),
        (|r| r.quality.as_ref().and_then(|q| q.informativeness), true),
        (
            |r| {
                r.quality
                    .as_ref()
                    .and_then(|q| q.informativeness_touched_classes)
            },
            true,
        ),
        (
            |r| r.quality.as_ref().and_then(|q| q.most_probable_accuracy),
            true,
        ),
        (|r| r.novel_unknown_before_touch, true),
        (
            |r| {
                r.quality_pose_corrected
                    .as_ref()
                    .and_then(|q| q.share_true_below)
            },
            true,
        ),
        (
            |r| {
                r.quality_pose_corrected
                    .as_ref()
                    .and_then(|q| q.informativeness)
            },
            true,
        ),
    ];
    for row in &s.rows {
        let at: Vec<&SweepRun> = s.runs.iter().filter(|r| r.share == row.share).collect();
        let cells: Vec<String> = cols
            .iter()
            .map(|(f, pct)| range_text(&at, f, *pct))
            .collect();
        t.push_str(&format!(
            "| {:.0} % | {} |\n",
            100.0 * row.share,
            cells.join(" | ")
        ));
    }
    t
}

/// `faults.md`.
pub fn sweep_markdown(s: &SweepSummary) -> String {
    let mut t = format!(
        "# Map quality under sensor faults: `{}`, {:.1} m, seeds {}\n\n",
        s.scenario,
        s.scenario_distance_m,
        s.seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    t.push_str("At each share every fault kind of docs/faults.md is injected at that share into what the learner reads (never the truth): stereo frames dropped, blank range, torque gaps, odometry jumps, duplicated and out-of-order timestamps; fault seed = simulation seed, so each share's faults include the lower shares'. Final map, cells as mapped (and pose-corrected: odometry drift and jumps removed); each value is the mean over seeds with the seeds' range (min–max) in brackets; novel terrain labelled Unknown is pooled over each traverse's scored frames before the material's first touch.\n\n");
    t.push_str(&sweep_table(s));
    t.push_str("\n![scores against the fault share](faults.png)\n\nPer run (faults injected → what the learner did):\n\n");
    for r in &s.runs {
        t.push_str(&format!(
            "- {:.0} %, seed {}: {} of {} frames mapped, {} labels, {} patches labelled{}\n",
            100.0 * r.share,
            r.seed,
            r.frames_mapped,
            r.frames_total,
            r.labels,
            r.patches_labelled,
            r.faults.as_ref().map_or_else(String::new, |f| {
                let rows: Vec<String> = f
                    .rows()
                    .into_iter()
                    .map(|(k, a, b)| format!("{k}: {a} → {b}"))
                    .collect();
                format!("; {}", rows.join("; "))
            }),
        ));
        if let Some(n) = &r.note {
            t.push_str(&format!("  (note: {n})\n"));
        }
    }
    t
}

/// `faults.png`: the learned map's final scores against the fault share.
///
/// # Errors
/// [`RunError::Report`].
pub fn sweep_figure(path: &Path, s: &SweepSummary) -> Result<()> {
    let line = |name: &str, color: usize, secondary: bool, f: fn(&SweepRow) -> &MeanStd| Series {
        name: name.into(),
        color,
        points: s
            .rows
            .iter()
            .filter_map(|r| f(r).mean.map(|m| (100.0 * r.share, m)))
            .collect(),
        is_secondary: secondary,
    };
    let x_max = s
        .rows
        .iter()
        .map(|r| 100.0 * r.share)
        .fold(0.0_f64, f64::max)
        .max(1.0);
    let lines = vec![
        line("safety: claims with true DP/W below", 3, false, |r| {
            &r.safety
        }),
        line("informativeness, touched classes", 2, false, |r| {
            &r.informativeness_touched
        }),
        line("informativeness, all seen cells", 5, false, |r| {
            &r.informativeness
        }),
        line("novel terrain U before first touch", 1, false, |r| {
            &r.novel_unknown
        }),
        line("safety, pose-corrected", 3, true, |r| {
            &r.safety_pose_corrected
        }),
        line("informativeness, pose-corrected", 5, true, |r| {
            &r.informativeness_pose_corrected
        }),
        Series {
            name: "allowed share below (20 %)".into(),
            color: 0,
            points: vec![(0.0, 0.2), (x_max, 0.2)],
            is_secondary: true,
        },
    ];
    let axes = Axes {
        title: format!(
            "{} ({:.0} m): final map vs. truth under faults, mean over {} seed(s)",
            s.scenario,
            s.scenario_distance_m,
            s.seeds.len()
        ),
        x_desc: "faults: share of each kind, % (legend right of the data)".into(),
        y_desc: "fraction of map cells".into(),
        // The chart's legend sits lower right: room for it beside the data.
        x: (0.0, 1.8 * x_max),
        y: (0.0, 1.02),
    };
    Ok(line_chart(path, &axes, &lines, false)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_inputs_are_checked() {
        let Ok(mars) = Scenario::load("mars") else {
            return;
        };
        let ok = SweepInput {
            scenario: mars.clone(),
            seeds: vec![1],
            shares: vec![0.0, 0.5],
        };
        assert!(ok.validate().is_ok());
        for bad in [
            SweepInput {
                seeds: vec![],
                ..ok.clone()
            },
            SweepInput {
                shares: vec![],
                ..ok.clone()
            },
            SweepInput {
                shares: vec![0.1, 1.2],
                ..ok.clone()
            },
        ] {
            assert!(bad.validate().is_err());
        }
    }
}
