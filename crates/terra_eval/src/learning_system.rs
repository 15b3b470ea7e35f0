//! `terralearn experiment learning-system`: the 5.2 run of Figs. 5-12 to
//! 5-14 on a simulated 10 m beach traverse with Incremental Slip (5.2.3),
//! at the same moments (t = 5 s, 129 s, 226.5 s, or the nearest frames),
//! plus what the thesis could not show (5.2.5: "no ground truth is
//! available"): how right the predicted classes and the conservative DP/W
//! were against the simulator's truth over the traverse.

use serde::Serialize;
use terra_sim::Scenario;

use terra_report::output::{OutputDir, pct_opt};
use terra_run::job::{
    LEARNER_DESCRIPTION, QUALITY_DEFINITIONS, learner_markdown, quality_table,
    reclassify_description, series_table, snapshot_pngs,
};
use terra_run::map_eval::plot_series;
use terra_run::moments::{THESIS_MOMENTS, ThesisMoment};
use terra_run::session::{
    DriveOutcome, InputInfo, RunInput, RunOptions, SnapshotView, drive, prepare,
};

use crate::error::{EvalError, Result};

/// Experiment name (output folder `results/learning-system/`).
pub const NAME: &str = "learning-system";

crate::experiment::experiment! {
    /// The experiment: Figs. 5-12 to 5-14 (the 5.2 terrain learning system on a simulated 10 m beach traverse) and the accuracy of its DP/W map against truth.
    LearningSystem(LearningSystemConfig => LearningSystemReport), "Figs. 5-12 to 5-14, map accuracy vs. truth",
    |c, o| {
        o.set_distance(&mut c.distance_m);
        o.set_seed(&mut c.seed);
    }
}

/// Settings of the experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct LearningSystemConfig {
    /// Built-in scenario (the thesis ran the beach, 5.2.3).
    pub scenario: String,
    /// Seed of the traverse and the learner.
    pub seed: u64,
    /// Traverse length, m (thesis: a single 10 m traverse).
    pub distance_m: f64,
    /// Stereo image size `(width, height)` px; `None`: the scenario's (640 x 480).
    pub stereo_px: Option<(u32, u32)>,
    /// `cameras.appearance.color_overlap` of the traverse: 1.0 as in the
    /// Chapter 3 data sets (with 0, colour alone names beach materials
    /// almost perfectly; docs/scenarios.md).
    pub color_overlap: f64,
    /// Score the map every this many frames.
    pub eval_every: usize,
    /// Progress bar.
    pub show_progress: bool,
}

impl Default for LearningSystemConfig {
    fn default() -> Self {
        LearningSystemConfig {
            scenario: "beach".into(),
            seed: 1,
            distance_m: 10.0,
            stereo_px: None,
            color_overlap: 1.0,
            eval_every: 5,
            show_progress: false,
        }
    }
}

impl LearningSystemConfig {
    /// A 1.5 m traverse with 160 x 120 stereo frames: seconds, for tests.
    /// Only Fig. 5-12's moment falls inside it.
    pub fn tiny() -> Self {
        LearningSystemConfig {
            distance_m: 1.5,
            stereo_px: Some((160, 120)),
            ..Self::default()
        }
    }

    fn scenario(&self) -> Result<Scenario> {
        if !(self.distance_m.is_finite() && self.distance_m > 0.0) {
            return Err(EvalError::Config(format!(
                "learning-system: distance {} m must be positive",
                self.distance_m
            )));
        }
        let mut s = Scenario::builtin(&self.scenario)
            .map_err(|e| EvalError::Config(format!("learning-system: {e}")))?;
        s.name = format!("{}_learning_system", s.name);
        s.drive.behavior = terra_sim::scenario::BehaviorKind::IncrementalSlip;
        s = s.shortened(self.distance_m);
        s.cameras.enabled = true;
        s.cameras.appearance.color_overlap = self.color_overlap;
        if let Some((w, h)) = self.stereo_px {
            s.cameras.stereo_width_px = w;
            s.cameras.stereo_height_px = h;
        }
        s.validate(&s.name.clone())
            .map_err(|e| EvalError::Config(format!("learning-system: {e}")))?;
        Ok(s)
    }
}

/// One of Figs. 5-12 to 5-14 beside ours.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MomentRow {
    /// The thesis's moment.
    pub thesis: ThesisMoment,
    /// Our frame nearest to it (`None` when the traverse is shorter).
    pub frame: Option<usize>,
    /// Our frame time, s.
    pub time_s: Option<f64>,
    /// Our distance travelled by odometry, m.
    pub distance_m: Option<f64>,
    /// Our true distance travelled, m.
    pub true_distance_m: Option<f64>,
    /// Cells with a prediction / of them Unknown / touched by the wheel.
    pub predicted_cells: Option<usize>,
    /// Predicted cells labelled Unknown.
    pub unknown_cells: Option<usize>,
    /// Cells the wheel touched.
    pub touched_cells: Option<usize>,
    /// Safety: share of claimed cells whose true DP/W is below the claim, truth.
    pub share_true_below: Option<f64>,
    /// Informativeness on terrain classes already touched, truth.
    pub informativeness_touched_classes: Option<f64>,
    /// Share of truly novel terrain labelled Unknown, truth.
    pub novel_unknown: Option<f64>,
    /// Image files (3-D view, plan view).
    pub files: Vec<String>,
}

/// Results of the experiment (`learning-system.json`).
#[derive(Debug, Clone, Serialize)]
pub struct LearningSystemReport {
    /// Scenario, seed.
    pub input: InputInfo,
    /// Traverse length asked for, m.
    pub distance_m: f64,
    /// `cameras.appearance.color_overlap` of the traverse.
    pub color_overlap: f64,
    /// The learner.
    pub learner: String,
    /// Figs. 5-12 to 5-14, ours beside the thesis's.
    pub moments: Vec<MomentRow>,
    /// Everything the run measured (scores over the traverse included).
    pub outcome: DriveOutcome,
}

/// Run the experiment, writing figures, JSON and markdown into `out`.
///
/// # Errors
/// [`EvalError`] from the simulation, the learner, the scoring or writing.
pub fn run(cfg: &LearningSystemConfig, out: &mut OutputDir) -> Result<LearningSystemReport> {
    let scenario = cfg.scenario()?;
    let options = RunOptions {
        every: 0,
        eval_every: cfg.eval_every.max(1),
        show_progress: cfg.show_progress,
        ..RunOptions::default()
    };
    let prepared = prepare(
        &RunInput::Simulation {
            scenario: Box::new(scenario),
            seed: cfg.seed,
        },
        &options,
    )?;
    let info = prepared.info.clone();
    let mut on_snapshot = |view: &SnapshotView<'_>| -> terra_run::Result<Vec<String>> {
        let stem = match (view.is_final, view.moment) {
            (true, _) => "final".to_string(),
            (false, Some(m)) => format!("fig{}", m.figure),
            (false, None) => format!("frame{:04}", view.frame),
        };
        let (plan, oblique) = snapshot_pngs(view)?;
        let names = if view.is_final {
            [format!("{stem}_3d.png"), format!("{stem}_plan.png")]
        } else {
            [format!("{stem}a_3d.png"), format!("{stem}b_plan.png")]
        };
        for (name, bytes) in names.iter().zip([&oblique, &plan]) {
            let path = out.file(name);
            terra_report::output::write_atomic(&path, bytes)?;
        }
        Ok(names.to_vec())
    };
    let outcome = drive(prepared, &options, &mut on_snapshot)?;
    if !outcome.series.points.is_empty() {
        let p = out.file("map_scores.png");
        plot_series(
            &p,
            &outcome.series,
            "Beach 5.2 run: map vs. truth over the traverse (as mapped)",
        )?;
    }
    if !outcome.series_pose_corrected.points.is_empty() {
        let p = out.file("map_scores_pose_corrected.png");
        plot_series(
            &p,
            &outcome.series_pose_corrected,
            "Beach 5.2 run: map vs. truth (odometry drift removed)",
        )?;
    }
    let moments = THESIS_MOMENTS
        .iter()
        .map(|m| {
            let r = outcome
                .snapshots
                .iter()
                .find(|s| s.thesis.is_some_and(|t| t.figure == m.figure));
            MomentRow {
                thesis: *m,
                frame: r.map(|r| r.frame),
                time_s: r.map(|r| r.time_s),
                distance_m: r.map(|r| r.distance_m),
                true_distance_m: r.and_then(|r| r.true_distance_m),
                predicted_cells: r.map(|r| r.predicted_cells),
                unknown_cells: r.map(|r| r.unknown_cells),
                touched_cells: r.map(|r| r.touched_cells),
                share_true_below: r.and_then(|r| r.score.as_ref()?.quality.ours.share_true_below),
                informativeness_touched_classes: r.and_then(|r| {
                    r.score
                        .as_ref()?
                        .quality
                        .ours
                        .informativeness_touched_classes
                }),
                novel_unknown: r.and_then(|r| r.score.as_ref()?.novelty.share_novel_unknown),
                files: r.map(|r| r.files.clone()).unwrap_or_default(),
            }
        })
        .collect();
    let report = LearningSystemReport {
        input: info,
        distance_m: cfg.distance_m,
        color_overlap: cfg.color_overlap,
        learner: LEARNER_DESCRIPTION.into(),
        moments,
        outcome,
    };
    out.write_json(&format!("{NAME}.json"), &report)?;
    out.write_text(&format!("{NAME}.md"), &markdown(&report))?;
    Ok(report)
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or_else(|| "—".into(), |v| v.to_string())
}

/// The markdown report: Figs. 5-12 to 5-14 beside ours, then the scores.
pub fn markdown(r: &LearningSystemReport) -> String {
    let o = &r.outcome;
    let mut t = format!(
        "## Figs. 5-12 to 5-14: the terrain learning system on a simulated {:.0} m {} traverse (seed {}, Incremental Slip)\n\n",
        r.distance_m, r.input.scenario, r.input.seed
    );
    t.push_str(&format!(
        "Learner: {}. Stereo frames {} (`cameras.appearance.color_overlap` = {}); traverse {:.1} s, {:.2} m by odometry{}.\n\n",
        r.learner,
        r.input.frames,
        r.color_overlap,
        o.duration_s,
        o.distance_m,
        o.true_distance_m
            .map(|d| format!(" ({d:.2} m true)"))
            .unwrap_or_default()
    ));
    t.push_str("| figure | thesis t (s) | thesis distance (m) | our frame | our t (s) | our distance, odometry (m) | true distance (m) | cells predicted | Unknown | touched | safety: claims with true DP/W below | informativeness, touched classes | novel terrain labelled U | images |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for m in &r.moments {
        let images: Vec<String> = m.files.iter().map(|f| format!("[{f}]({f})")).collect();
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            m.thesis.figure,
            m.thesis.time_s,
            m.thesis.distance_m,
            opt(m.frame),
            m.time_s.map_or_else(|| "—".into(), |v| format!("{v:.1}")),
            m.distance_m
                .map_or_else(|| "— (traverse too short)".into(), |v| format!("{v:.2}")),
            m.true_distance_m
                .map_or_else(|| "—".into(), |v| format!("{v:.2}")),
            opt(m.predicted_cells),
            opt(m.unknown_cells),
            opt(m.touched_cells),
            pct_opt(m.share_true_below),
            pct_opt(m.informativeness_touched_classes),
            pct_opt(m.novel_unknown),
            images.join(", ")
        ));
    }
    t.push_str("\nThesis (5.2.4): at 5 s every patch is *U* (nothing driven yet); at 129 s three patches driven (all class *B*) and recognized terrain ahead predicted *B*, the rest *U*; at 226.5 s a range of classes (*B*, *C*, *D*) ahead and novel terrain still in the distance. The thesis had no ground truth for the predictions (5.2.5); the scores below are what the simulator adds.\n\n");
    for m in &r.moments {
        for f in &m.files {
            t.push_str(&format!("![{f}]({f}) "));
        }
        if !m.files.is_empty() {
            t.push_str(&format!("\n\n*Fig. {} (ours)*\n\n", m.thesis.figure));
        }
    }
    t.push_str("### The learner\n\n");
    t.push_str(&learner_markdown(o));
    t.push_str("### Predicted classes and DP/W against truth over the traverse\n\n");
    match &o.final_score {
        Some(f) => {
            t.push_str(QUALITY_DEFINITIONS);
            t.push_str(&format!(
                "\n\nFinal map ({} cells predicted; {}):\n\n",
                f.cells_predicted,
                reclassify_description(o.reclassify)
            ));
            t.push_str(&quality_table(
                f,
                "**learned map**",
                o.final_score_pose_corrected.as_ref(),
            ));
            t.push_str(&format!(
                "\nKnown terrain labelled Unknown: {}.",
                pct_opt(f.novelty.share_known_unknown)
            ));
            t.push_str("\n\n");
            t.push_str(&series_table(&o.series, 25));
            t.push_str("\n![map scores over distance](map_scores.png)\n\n");
        }
        None => t.push_str(&format!(
            "Not scored: {}.\n\n",
            o.evaluation_note.as_deref().unwrap_or("no truth")
        )),
    }
    t.push_str(&format!(
        "Figures: {}; data: `{NAME}.json`.\n",
        "`fig5-12a_3d.png`, `fig5-12b_plan.png`, ... `final_plan.png`, `map_scores.png`"
    ));
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_run_writes_figures_moments_and_scores() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let mut out = OutputDir::create(tmp.path()).expect("out");
        let report = run(&LearningSystemConfig::tiny(), &mut out).expect("tiny run");
        // 1.5 m: only Fig. 5-12 (t = 5 s) lies inside the traverse.
        let m0 = &report.moments[0];
        assert!(m0.frame.is_some(), "{m0:?}");
        // The pair used nearest to 5 s: within half the period of the pairs
        // used (one in `THESIS_RANGE_EVERY` of the 1.5 s stream).
        let half_period_s = 0.5 * 1.5 * terra_run::THESIS_RANGE_EVERY as f64;
        assert!(
            m0.time_s
                .is_some_and(|t| (t - 5.0).abs() <= half_period_s + 0.01),
            "{m0:?}"
        );
        assert!(report.moments[2].frame.is_none());
        assert_eq!(m0.files.len(), 2);
        for f in &m0.files {
            assert!(tmp.path().join(f).is_file(), "{f}");
        }
        assert!(tmp.path().join("final_plan.png").is_file());
        assert!(tmp.path().join("learning-system.md").is_file());
        // Before any label everything predicted is Unknown (5.2.4).
        assert_eq!(m0.unknown_cells, m0.predicted_cells);
        assert!(m0.predicted_cells.is_some_and(|n| n > 0));
        assert!(!report.outcome.series.points.is_empty());
        let md = markdown(&report);
        assert!(md.contains("| 5-12 | 5 | 0.13 |"), "{md}");
    }

    #[test]
    fn bad_configuration_is_an_error() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let mut out = OutputDir::create(tmp.path()).expect("out");
        let cfg = LearningSystemConfig {
            distance_m: -1.0,
            ..LearningSystemConfig::tiny()
        };
        assert!(run(&cfg, &mut out).is_err());
        let cfg = LearningSystemConfig {
            scenario: "moon".into(),
            ..LearningSystemConfig::tiny()
        };
        let err = run(&cfg, &mut out).expect_err("unknown scenario");
        assert!(err.to_string().contains("moon"), "{err}");
    }
}
