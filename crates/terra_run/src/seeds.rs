//! `terralearn run --seeds N`: the map's quality over several seeds of
//! several scenarios, so one lucky seed decides nothing.
//!
//! Every (scenario, seed) pair is one full run of the learner
//! ([`crate::session::drive`], no map images); its final map is scored
//! against truth ([`crate::map_eval`], cells as mapped) beside the three
//! reference maps. Per scenario and map, each score is summarised over the
//! seeds by its mean with a 95 % Student-t confidence interval
//! (`terra_report::stats::MeanStd`; a seed where a score is undefined, e.g.
//! no novel terrain seen, is left out of that score's mean and counted).
//!
//! Output folder (a [`RunFolder`], `run.json` last):
//! ```text
//! seeds.md     the table (markdown)
//! seeds.json   every run's final score and the summaries
//! seeds.png    the learned map's scores with 95 % CIs, per scenario
//! ```

use std::path::Path;

use serde::Serialize;
use terra_report::plot::{IntervalGroup, IntervalPoint, interval_chart};
use terra_report::stats::MeanStd;
use terra_sim::Scenario;

use crate::error::{Result, RunError};
use crate::folder::RunFolder;
use crate::job::reclassify_description;
use crate::map_eval::{MapQuality, MapScore, NovelBeforeTouch};
use crate::session::{RunInput, RunOptions, SnapshotView, drive, prepare};

/// Largest number of seeds of one `--seeds` run (each is a full traverse).
pub const MAX_SEEDS: usize = 1000;

/// What to run: every scenario with every seed.
#[derive(Debug, Clone)]
pub struct SeedsInput {
    /// The scenarios (cameras are switched on).
    pub scenarios: Vec<Scenario>,
    /// The seeds (simulation and learner).
    pub seeds: Vec<u64>,
}

impl SeedsInput {
    /// `count` consecutive seeds from `first` for every scenario.
    ///
    /// # Errors
    /// [`RunError::Config`] for no scenario, `count` below 2 (a confidence
    /// interval needs two values) or above [`MAX_SEEDS`], or seeds that
    /// would overflow `u64`.
    pub fn new(scenarios: Vec<Scenario>, first: u64, count: usize) -> Result<Self> {
        if scenarios.is_empty() {
            return Err(RunError::Config("--seeds: no scenario given".into()));
        }
        if !(2..=MAX_SEEDS).contains(&count) {
            return Err(RunError::Config(format!(
                "--seeds {count}: give 2 to {MAX_SEEDS} seeds (a 95 % confidence interval needs at least two)"
            )));
        }
        let last = first.checked_add(count as u64 - 1).ok_or_else(|| {
            RunError::Config(format!(
                "--seeds {count} from --seed {first}: the seeds overflow a 64-bit integer"
            ))
        })?;
        Ok(SeedsInput {
            scenarios,
            seeds: (first..=last).collect(),
        })
    }
}

/// One (scenario, seed) run.
#[derive(Debug, Clone, Serialize)]
pub struct SeedRun {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Distance travelled by odometry, m.
    pub distance_m: f64,
    /// Retrains of the visual classifiers.
    pub retrains: usize,
    /// The final map's score (cells as mapped), if it could be scored.
    pub score: Option<MapScore>,
    /// The learned map's novel terrain labelled Unknown before its first
    /// touch, over the traverse's scored frames.
    pub novel_before_touch: NovelBeforeTouch,
    /// Why not, if it could not.
    pub note: Option<String>,
}

/// One map's scores over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct QualityStats {
    /// Safety: share of claims with the true DP/W below.
    pub share_true_below: MeanStd,
    /// Informativeness over all seen cells.
    pub informativeness: MeanStd,
    /// Informativeness on terrain classes already touched.
    pub informativeness_touched_classes: MeanStd,
    /// Sharpness, mean (true − claimed) DP/W.
    pub sharpness_dpw: MeanStd,
    /// Most probable class accuracy.
    pub most_probable_accuracy: MeanStd,
    /// Novel terrain labelled Unknown (final map: only materials not yet
    /// touched at the end).
    pub share_novel_unknown: MeanStd,
}

impl QualityStats {
    fn of(qs: &[&MapQuality]) -> Self {
        let f = |g: &dyn Fn(&MapQuality) -> Option<f64>| {
            MeanStd::of(&qs.iter().filter_map(|q| g(q)).collect::<Vec<f64>>())
        };
        QualityStats {
            share_true_below: f(&|q| q.share_true_below),
            informativeness: f(&|q| q.informativeness),
            informativeness_touched_classes: f(&|q| q.informativeness_touched_classes),
            sharpness_dpw: f(&|q| q.sharpness_dpw),
            most_probable_accuracy: f(&|q| q.most_probable_accuracy),
            share_novel_unknown: f(&|q| q.share_novel_unknown),
        }
    }
}

/// Per scenario: every map's scores over the seeds.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioStats {
    /// Scenario name.
    pub scenario: String,
    /// Seeds whose final map was scored.
    pub scored_seeds: usize,
    /// The learned map.
    pub ours: QualityStats,
    /// Reference: always E.
    pub always_e: QualityStats,
    /// Reference: proprioception only.
    pub proprio_only: QualityStats,
    /// Reference: the material oracle.
    pub oracle: QualityStats,
    /// The learned map's novel terrain labelled Unknown before its first
    /// touch, pooled over each traverse's scored frames.
    pub ours_novel_before_touch: MeanStd,
}

/// What `--seeds` measured (`seeds.json`).
#[derive(Debug, Clone, Serialize)]
pub struct SeedsSummary {
    /// How the map treats patches out of view after a retrain.
    pub reclassify: terra_system::learner::Reclassify,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Every run.
    pub runs: Vec<SeedRun>,
    /// Per scenario.
    pub stats: Vec<ScenarioStats>,
    /// Files written (besides `run.json`).
    pub files_written: usize,
}

/// Run every scenario with every seed and write `seeds.md`, `seeds.json`
/// and `seeds.png` into `out`. `options.show_progress` draws one bar over
/// all runs.
///
/// # Errors
/// [`RunError`] from a simulation, the learner or the folder; bad input
/// fails before the folder is touched.
pub fn run_seeds(input: &SeedsInput, options: &RunOptions, out: &Path) -> Result<SeedsSummary> {
    for s in &input.scenarios {
        s.validate(&s.name)
            .map_err(|e| RunError::Config(format!("scenario {}: {e}", s.name)))?;
    }
    let mut folder = RunFolder::open(out)?;
    let total = input.scenarios.len() * input.seeds.len();
    let bar = terra_report::progress::bar(
        total as u64,
        "map quality over seeds (full runs)",
        options.show_progress,
    );
    let inner = RunOptions {
        every: 0,
        moments_s: Vec::new(),
        show_progress: false,
        scratch_dir: Some(folder.path().to_path_buf()),
        ..options.clone()
    };
    let mut runs = Vec::new();
    for scenario in &input.scenarios {
        for &seed in &input.seeds {
            let run = RunInput::Simulation {
                scenario: Box::new(scenario.clone()),
                seed,
            };
            let prepared = prepare(&run, &inner)?;
            let mut no_images = |_: &SnapshotView<'_>| -> Result<Vec<String>> { Ok(Vec::new()) };
            let o = drive(prepared, &inner, &mut no_images)?;
            runs.push(SeedRun {
                scenario: scenario.name.clone(),
                seed,
                distance_m: o.distance_m,
                retrains: o.learner.retrains,
                novel_before_touch: o.series.novel_unknown_before_touch(|q| &q.ours),
                score: o.final_score,
                note: o.evaluation_note,
            });
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let stats: Vec<ScenarioStats> = input
        .scenarios
        .iter()
        .map(|s| {
            let scored: Vec<&MapScore> = runs
                .iter()
                .filter(|r| r.scenario == s.name)
                .filter_map(|r| r.score.as_ref())
                .collect();
            let of = |f: &dyn Fn(&MapScore) -> &MapQuality| {
                QualityStats::of(&scored.iter().map(|s| f(s)).collect::<Vec<_>>())
            };
            ScenarioStats {
                scenario: s.name.clone(),
                scored_seeds: scored.len(),
                ours: of(&|s| &s.quality.ours),
                always_e: of(&|s| &s.quality.always_e),
                proprio_only: of(&|s| &s.quality.proprio_only),
                oracle: of(&|s| &s.quality.oracle),
                ours_novel_before_touch: MeanStd::of(
                    &runs
                        .iter()
                        .filter(|r| r.scenario == s.name)
                        .filter_map(|r| r.novel_before_touch.pooled_share)
                        .collect::<Vec<f64>>(),
                ),
            }
        })
        .collect();
    let mut summary = SeedsSummary {
        reclassify: options.reclassify,
        seeds: input.seeds.clone(),
        runs,
        stats,
        files_written: 0,
    };
    folder.write_with("seeds.png", |p| seeds_figure(p, &summary))?;
    summary.files_written = folder.written().len() + 2;
    folder.write_bytes("seeds.md", seeds_markdown(&summary).as_bytes())?;
    folder.write_json("seeds.json", &summary)?;
    folder.finish(&serde_json::json!({
        "kind": "seeds",
        "scenarios": input.scenarios.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
        "seeds": input.seeds,
    }))?;
    Ok(summary)
}

fn stat_row(label: &str, q: &QualityStats) -> String {
    format!(
        "| {label} | {} | {} | {} | {} | {} | {} |\n",
        q.share_true_below.mean_text(100.0),
        q.informativeness.mean_text(100.0),
        q.informativeness_touched_classes.mean_text(100.0),
        q.sharpness_dpw.mean_text(1.0),
        q.most_probable_accuracy.mean_text(100.0),
        q.share_novel_unknown.mean_text(100.0),
    )
}

/// `seeds.md`: one table per scenario, the learned map beside the three
/// reference maps, mean [95 % CI] over the seeds.
pub fn seeds_markdown(s: &SeedsSummary) -> String {
    let mut t = String::from("# Map quality over seeds\n\n");
    t.push_str(&format!(
        "Seeds {}..={} ({} per scenario); {}. Each value is the mean over the seeds' final maps (cells as mapped) with its 95 % Student-t confidence interval in brackets; a seed where a score is undefined is left out of that score.\n\n",
        s.seeds.first().copied().unwrap_or(0),
        s.seeds.last().copied().unwrap_or(0),
        s.seeds.len(),
        reclassify_description(s.reclassify),
    ));
    t.push_str(crate::job::QUALITY_DEFINITIONS);
    t.push_str("\n\n");
    for st in &s.stats {
        t.push_str(&format!(
            "## {} ({} of {} seeds scored)\n\n| map | safety: claims with true DP/W below (≤ 20 %) | informativeness | informativeness on touched terrain classes | sharpness (DP/W) | most probable class right | novel terrain labelled U (final map) |\n|---|---|---|---|---|---|---|\n",
            st.scenario,
            st.scored_seeds,
            s.seeds.len()
        ));
        t.push_str(&stat_row("**learned map**", &st.ours));
        t.push_str(&stat_row("always E", &st.always_e));
        t.push_str(&stat_row("proprioception only", &st.proprio_only));
        t.push_str(&stat_row("oracle (true material)", &st.oracle));
        t.push_str(&format!(
            "\nLearned map, novel terrain labelled Unknown before its first touch (pooled over each traverse's scored frames): {} over {} seeds.\n\n",
            st.ours_novel_before_touch.mean_text(100.0),
            st.ours_novel_before_touch.n
        ));
        t.push_str("Per seed (learned map): ");
        let per: Vec<String> = s
            .runs
            .iter()
            .filter(|r| r.scenario == st.scenario)
            .map(|r| match &r.score {
                Some(sc) => format!(
                    "seed {}: safety {}, informativeness on touched classes {}, novel U {}",
                    r.seed,
                    terra_report::output::pct_opt(sc.quality.ours.share_true_below),
                    terra_report::output::pct_opt(sc.quality.ours.informativeness_touched_classes),
                    terra_report::output::pct_opt(sc.quality.ours.share_novel_unknown),
                ),
                None => format!(
                    "seed {}: not scored ({})",
                    r.seed,
                    r.note.as_deref().unwrap_or("no truth")
                ),
            })
            .collect();
        t.push_str(&per.join("; "));
        t.push_str(".\n\n");
    }
    t.push_str("![learned map's scores over seeds](seeds.png)\n");
    t
}

/// `seeds.png`: the learned map's shares (safety, informativeness overall
/// and on touched classes, novel terrain Unknown before its first touch,
/// most probable class) with 95 % CIs, one colour per scenario.
///
/// # Errors
/// [`RunError::Report`].
pub fn seeds_figure(path: &Path, s: &SeedsSummary) -> Result<()> {
    type Pick = fn(&ScenarioStats) -> &MeanStd;
    let metrics: [(&str, Pick); 5] = [
        ("safety: true below claim", |st| &st.ours.share_true_below),
        ("informativeness", |st| &st.ours.informativeness),
        ("informative, touched classes", |st| {
            &st.ours.informativeness_touched_classes
        }),
        ("novel U before first touch", |st| {
            &st.ours_novel_before_touch
        }),
        ("most probable class right", |st| {
            &st.ours.most_probable_accuracy
        }),
    ];
    let names: Vec<String> = s.stats.iter().map(|st| st.scenario.clone()).collect();
    let groups: Vec<IntervalGroup> = metrics
        .iter()
        .map(|(label, pick)| IntervalGroup {
            label: (*label).to_string(),
            points: s
                .stats
                .iter()
                .enumerate()
                .filter_map(|(i, st)| {
                    let m = pick(st);
                    m.mean.map(|estimate| IntervalPoint {
                        series: i,
                        estimate,
                        interval: m.mean_ci,
                    })
                })
                .collect(),
        })
        .collect();
    Ok(interval_chart(
        path,
        &format!(
            "Learned map, final scores over {} seeds: mean and 95 % CI",
            s.seeds.len()
        ),
        "share of map cells",
        (0.0, 1.02),
        &names,
        &groups,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_lists_are_checked() {
        let mars = || Scenario::load("mars").map(|s| vec![s]).unwrap_or_default();
        assert!(SeedsInput::new(Vec::new(), 1, 5).is_err());
        assert!(SeedsInput::new(mars(), 1, 1).is_err());
        assert!(SeedsInput::new(mars(), 1, MAX_SEEDS + 1).is_err());
        assert!(SeedsInput::new(mars(), u64::MAX, 2).is_err());
        let ok = SeedsInput::new(mars(), 7, 3).map(|s| s.seeds);
        assert_eq!(ok.ok(), Some(vec![7, 8, 9]));
    }
}
