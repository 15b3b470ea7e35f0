//! `terralearn run`'s output: map images over time, the final map as
//! images and data, `summary.md` + `summary.json`, and `run.json` last.
//!
//! Folder layout (every file through a temp name and a rename):
//!
//! ```text
//! frames/frame_0086_plan.png   plan view after stereo frame 86 (Fig. 5-13b style)
//! frames/frame_0086_3d.png     3-D view after that frame (Fig. 5-13a style)
//! final/plan.png, final/3d.png the final map
//! final/map/                   the final map as data (.npy layers + map.json)
//! map_scores.png               (truth) safety, informativeness, Unknown share over distance
//! map_scores_pose_corrected.png  the same with odometry drift removed
//! summary.md, summary.json     what happened and how right the map was
//! run.json                     written last: the run is complete
//! ```

use std::path::Path;

use serde::Serialize;

use crate::error::{Result, RunError};
use crate::folder::RunFolder;
use crate::map_eval::{MapQuality, MapScore, MapScoreSeries, plot_series};
use crate::map_file::{MapSnapshotInfo, write_map_data};
use crate::session::{DriveOutcome, InputInfo, RunInput, RunOptions, SnapshotView, drive, prepare};
use terra_report::map_view::{
    ObliqueViewOptions, PlanViewOptions, oblique_view_png, plan_view_png,
};
use terra_report::output::{pct, pct_opt};

/// What `terralearn run` did, as written to `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// What it ran on.
    pub input: InputInfo,
    /// The learner.
    pub learner: String,
    /// Everything measured.
    pub outcome: DriveOutcome,
    /// Files in the output folder (besides `run.json`).
    pub files_written: usize,
}

/// The learner's description (5.2).
pub const LEARNER_DESCRIPTION: &str = "thesis 5.2 learner (b): classes A-E from the BAS lower bound of DP/W at the 67 % Incremental Slip stage (Table 5-3), remote training, two-stage visual classifier with novelty (eqs. 5-1, 5-2), conservative DP/W at 80 % (5.2.2.5)";

/// How the map treats patches out of view after a retrain, in words.
pub fn reclassify_description(r: terra_system::learner::Reclassify) -> &'static str {
    match r {
        terra_system::learner::Reclassify::Memory => {
            "after every retrain the remembered view of every mapped patch is classified again (beyond the thesis; `--reclassify latest-frame` is the thesis)"
        }
        terra_system::learner::Reclassify::LatestFrame => {
            "a cell keeps the classification of the latest frame that saw it (the thesis; `--reclassify memory` re-classifies the remembered views after every retrain)"
        }
    }
}

/// Caption of a map image; `short` for the 3-D view, whose renderer
/// appends its own legend to the caption.
pub fn caption(view: &SnapshotView<'_>, short: bool) -> String {
    let what = if view.is_final {
        "final map".to_string()
    } else {
        format!("after stereo frame {}", view.frame)
    };
    let thesis = view
        .moment
        .map(|m| {
            if short {
                format!(" (cf. Fig. {})", m.figure)
            } else {
                format!(
                    " (cf. Fig. {}: t = {} s, {} m)",
                    m.figure, m.time_s, m.distance_m
                )
            }
        })
        .unwrap_or_default();
    if short {
        format!(
            "t = {:.1} s, {:.2} m, {what}{thesis}",
            view.time_s, view.distance_m
        )
    } else {
        format!(
            "t = {:.1} s, distance travelled {:.2} m, {what}{thesis}",
            view.time_s, view.distance_m
        )
    }
}

/// Plan-view and 3-D PNG bytes of a snapshot.
///
/// # Errors
/// From `map_view`.
pub fn snapshot_pngs(view: &SnapshotView<'_>) -> Result<(Vec<u8>, Vec<u8>)> {
    let layers = view
        .map
        .layers()
        .map_err(|e| crate::RunError::Config(format!("map layers: {e}")))?;
    let plan = plan_view_png(
        &layers,
        &PlanViewOptions {
            title: caption(view, false),
            rover_path_m: view.rover_path_m.to_vec(),
            ..PlanViewOptions::default()
        },
    )?;
    let oblique = oblique_view_png(
        &layers,
        &ObliqueViewOptions {
            title: caption(view, true),
            rover_path_m: view.rover_path_m.to_vec(),
            ..ObliqueViewOptions::default()
        },
    )?;
    Ok((plan, oblique))
}

/// Run the 5.2 learner on `input` and write everything into `out`.
///
/// # Errors
/// [`crate::RunError`] naming the input or the file that failed; the
/// folder then has no `run.json`.
pub fn run_to_folder(input: &RunInput, options: &RunOptions, out: &Path) -> Result<RunSummary> {
    run_to_folder_with(input, options, out, None)
}

/// [`run_to_folder`], and with `mcap_out` also the learner's output over
/// time as a ROS 2 bag ([`crate::mcap_out`]): written beside as
/// `<name>.partial` and renamed into place when the run is complete.
///
/// # Errors
/// As [`run_to_folder`]; also when the bag cannot be written.
pub fn run_to_folder_with(
    input: &RunInput,
    options: &RunOptions,
    out: &Path,
    mcap_out: Option<&Path>,
) -> Result<RunSummary> {
    // A bad log fails before the output folder is touched; a simulation
    // (its scenario validated by the caller) keeps its scratch WAV inside
    // the folder, where the next run over it clears what a kill left.
    let (prepared, mut folder) = match input {
        RunInput::Log { .. } => {
            let prepared = prepare(input, options)?;
            (prepared, RunFolder::open(out)?)
        }
        RunInput::Simulation { .. } => {
            let folder = RunFolder::open(out)?;
            let inside = RunOptions {
                scratch_dir: Some(folder.path().to_path_buf()),
                ..options.clone()
            };
            (prepare(input, &inside)?, folder)
        }
    };
    let info = prepared.info.clone();
    let partial = mcap_out.map(|p| {
        let mut name = p.file_name().unwrap_or_default().to_os_string();
        name.push(".partial");
        p.with_file_name(name)
    });
    let mut bag = match &partial {
        Some(p) => Some(crate::mcap_out::McapOut::create(p)?),
        None => None,
    };
    let mut on_snapshot = |view: &SnapshotView<'_>| -> Result<Vec<String>> {
        if let Some(b) = bag.as_mut() {
            b.snapshot(view)?;
        }
        let (plan, oblique) = snapshot_pngs(view)?;
        let (plan_name, oblique_name) = if view.is_final {
            ("final/plan.png".to_string(), "final/3d.png".to_string())
        } else {
            (
                format!("frames/frame_{:04}_plan.png", view.frame),
                format!("frames/frame_{:04}_3d.png", view.frame),
            )
        };
        folder.write_bytes(&plan_name, &plan)?;
        folder.write_bytes(&oblique_name, &oblique)?;
        let mut files = vec![plan_name, oblique_name];
        if view.is_final {
            let snap = MapSnapshotInfo {
                time_s: view.time_s,
                distance_m: view.distance_m,
                source: format!(
                    "terralearn run, {} {} seed {}",
                    info.kind, info.scenario, info.seed
                ),
            };
            folder.write_dir_with("final/map", |tmp| {
                write_map_data(tmp, view.map, &snap).map(|_| ())
            })?;
            files.push("final/map/".into());
        }
        Ok(files)
    };
    let outcome = drive(prepared, options, &mut on_snapshot)?;
    if let (Some(b), Some(partial), Some(path)) = (bag, &partial, mcap_out) {
        b.finish()?;
        std::fs::rename(partial, path).map_err(|source| RunError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    }
    if !outcome.series.points.is_empty() {
        folder.write_with("map_scores.png", |p| {
            plot_series(
                p,
                &outcome.series,
                "Map vs. truth over the traverse (cells as mapped)",
            )
        })?;
    }
    if !outcome.series_pose_corrected.points.is_empty() {
        folder.write_with("map_scores_pose_corrected.png", |p| {
            plot_series(
                p,
                &outcome.series_pose_corrected,
                "Map vs. truth over the traverse (odometry drift removed)",
            )
        })?;
    }
    let mut summary = RunSummary {
        input: info,
        learner: LEARNER_DESCRIPTION.into(),
        outcome,
        files_written: 0,
    };
    // summary.md, summary.json, run.json are the last three.
    summary.files_written = folder.written().len() + 2;
    folder.write_bytes("summary.md", summary_markdown(&summary).as_bytes())?;
    folder.write_json("summary.json", &summary)?;
    // run.json: the input, and the faults when there were any.
    #[derive(Serialize)]
    struct About<'a> {
        #[serde(flatten)]
        input: &'a InputInfo,
        #[serde(skip_serializing_if = "Option::is_none")]
        faults: Option<&'a crate::faults::FaultOutcome>,
    }
    folder.finish(&About {
        input: &summary.input,
        faults: summary.outcome.faults.as_ref(),
    })?;
    Ok(summary)
}

/// A few lines for the terminal.
pub fn summary_brief(s: &RunSummary) -> String {
    let o = &s.outcome;
    let mapped = o.frames_by_outcome.get("mapped").copied().unwrap_or(0);
    let used = if o.frames_used == o.frames_total {
        String::new()
    } else {
        format!(" (one pair in {} of {})", o.range_every, o.frames_total)
    };
    let mut text = format!(
        "{} {} seed {}: {:.1} s, {:.2} m by odometry; {} of {}{used} stereo frames mapped; {} proprioceptive labels, {} patches labelled",
        s.input.kind,
        s.input.scenario,
        s.input.seed,
        o.duration_s,
        o.distance_m,
        mapped,
        o.frames_used,
        o.learner.labels,
        o.learner.patches_labelled,
    );
    if let Some(f) = &o.final_score {
        let q = &f.quality.ours;
        let nb = o.series.novel_unknown_before_touch(|q| &q.ours);
        text.push_str(&format!(
            "\nnovel terrain labelled Unknown before its first touch: {} pooled over {} scored frames, {} at the last of them",
            pct_opt(nb.pooled_share),
            nb.frames,
            pct_opt(nb.last_frame_share),
        ));
        text.push_str(&format!(
            "\nfinal map vs. truth: safety {} of claims with the true DP/W below (allowed {}); informativeness {} of seen cells, {} on terrain classes already touched; sharpness {}; most probable class right {}; novel terrain labelled Unknown {}",
            pct_opt(q.share_true_below),
            pct(f.quality.allowed_share_below),
            pct_opt(q.informativeness),
            pct_opt(q.informativeness_touched_classes),
            dpw_opt(q.sharpness_dpw),
            pct_opt(q.most_probable_accuracy),
            pct_opt(q.share_novel_unknown),
        ));
    } else if let Some(n) = &o.evaluation_note {
        text.push_str(&format!("\n{n}"));
    }
    if let Some(f) = &o.faults {
        text.push('\n');
        text.push_str(&f.brief());
    }
    text
}

/// A DP/W difference to 3 decimals, or "—".
pub fn dpw_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.3}"))
}

/// One row of [`QUALITY_HEADER`].
pub fn quality_row(label: &str, q: &MapQuality) -> String {
    format!(
        "| {label} | {} | {} ({}/{}) | {} ({}/{}) | {} ({}/{}) | {} | {} ({}/{}) | {} ({}/{}) |",
        q.cells,
        pct_opt(q.share_true_below),
        q.claimed_true_below,
        q.claimed,
        pct_opt(q.informativeness),
        q.claimed,
        q.cells,
        pct_opt(q.informativeness_touched_classes),
        q.touched_class_claimed,
        q.touched_class_cells,
        dpw_opt(q.sharpness_dpw),
        pct_opt(q.most_probable_accuracy),
        q.most_probable_correct,
        q.classed_cells,
        pct_opt(q.share_novel_unknown),
        q.novel_unknown,
        q.novel_cells,
    )
}

/// Header of the score table: one row per map.
pub const QUALITY_HEADER: &str = "| map | seen cells | safety: claims with true DP/W below (≤ 20 %) | informativeness: cells with a claim | informativeness on touched terrain classes | sharpness: mean true − claimed DP/W | most probable class right | novel terrain labelled U |\n|---|---|---|---|---|---|---|---|\n";

/// The learned map's scores beside the three reference maps (markdown).
pub fn quality_table(s: &MapScore, ours_label: &str, pose_corrected: Option<&MapScore>) -> String {
    let q = &s.quality;
    let mut t = String::from(QUALITY_HEADER);
    for (label, m) in [
        (ours_label, &q.ours),
        ("reference: always E", &q.always_e),
        (
            "reference: proprioception only (touched cells)",
            &q.proprio_only,
        ),
        (
            "reference: oracle (true material, its worst true DP/W)",
            &q.oracle,
        ),
    ] {
        t.push_str(&quality_row(label, m));
        t.push('\n');
    }
    if let Some(pc) = pose_corrected {
        t.push_str(&quality_row(
            &format!("{ours_label}, pose-corrected (drift removed)"),
            &pc.quality.ours,
        ));
        t.push('\n');
    }
    t
}

/// What the scores mean (shared with the experiments).
pub const QUALITY_DEFINITIONS: &str = "Scores (module `terra_run::map_eval`, docs/map-scores.md): a seen cell is a map cell with a prediction whose patch has truth; its *claim* is the conservative DP/W of 5.2.2.5 unless it is Unknown or class E (no claim). **Safety**: of the claimed cells, the share whose true DP/W (at 67 % slip) is below the claim — at most 20 % by the 80 % rule, goal 10 %. **Informativeness**: the share of seen cells with a claim, over all and over cells of terrain classes the wheel had already driven on. **Sharpness**: mean (true − claimed) DP/W over claimed cells (smaller is sharper). **Most probable class**: over cells not Unknown, argmax P(A..E) against the Table 5-3 class of the true DP/W. **Novel terrain labelled U**: of the seen cells of materials not yet driven on, the share labelled Unknown. Reference maps on the same cells: *always E*; *proprioception only* (the wheel's measured DP/W lower bound where it touched, Unknown elsewhere); *oracle* (knows each patch's true material and claims the worst true DP/W of that material).";

/// The score series as a markdown table (at most `max_rows` rows, evenly
/// thinned, always with the last point).
pub fn series_table(series: &MapScoreSeries, max_rows: usize) -> String {
    let n = series.points.len();
    let step = n.div_ceil(max_rows.max(1)).max(1);
    let mut t = String::from(
        "| distance (m) | t (s) | seen cells | safety | informativeness | informativeness, touched classes | sharpness | most probable class | novel classes | novel labelled U | known labelled U |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (i, p) in series.points.iter().enumerate() {
        if i % step != 0 && i + 1 != n {
            continue;
        }
        let s = &p.score;
        let q = &s.quality.ours;
        t.push_str(&format!(
            "| {:.2} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            p.distance_m,
            p.time_s,
            q.cells,
            pct_opt(q.share_true_below),
            pct_opt(q.informativeness),
            pct_opt(q.informativeness_touched_classes),
            dpw_opt(q.sharpness_dpw),
            pct_opt(q.most_probable_accuracy),
            if s.novelty.novel_classes.is_empty() {
                "—".to_string()
            } else {
                s.novelty.novel_classes.join(", ")
            },
            pct_opt(s.novelty.share_novel_unknown),
            pct_opt(s.novelty.share_known_unknown),
        ));
    }
    t
}

/// Frames and labels sections shared by the run summary and the experiment.
pub fn learner_markdown(o: &DriveOutcome) -> String {
    let r = &o.learner;
    let mut t = String::new();
    t.push_str("### Stereo frames\n\n| outcome | frames |\n|---|---|\n");
    for (k, v) in &o.frames_by_outcome {
        t.push_str(&format!("| {k} | {v} |\n"));
    }
    t.push_str(&format!("| **total** | {} |\n\n", o.frames_used));
    if o.frames_used != o.frames_total {
        t.push_str(&format!(
            "The learner used one stereo pair in {} of the log's {} (`--range-every`; the thesis: one in five).\n\n",
            o.range_every, o.frames_total
        ));
    }
    t.push_str("### Proprioceptive labels (BAS lower bound at 67 % slip → Table 5-3 class)\n\n| class | labels | map cells touched |\n|---|---|---|\n");
    let mut classes: Vec<String> = o.labels_by_class.keys().cloned().collect();
    for k in o.touched_by_class.keys() {
        if !classes.contains(k) {
            classes.push(k.clone());
        }
    }
    classes.sort();
    for c in &classes {
        t.push_str(&format!(
            "| {c} | {} | {} |\n",
            o.labels_by_class.get(c).copied().unwrap_or(0),
            o.touched_by_class.get(c).copied().unwrap_or(0)
        ));
    }
    t.push('\n');
    t.push_str("Slip cycles without a label, by reason: ");
    if r.proprio_skipped.is_empty() {
        t.push_str("none.\n\n");
    } else {
        let v: Vec<String> = r
            .proprio_skipped
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        t.push_str(&format!("{}.\n\n", v.join(", ")));
    }
    t.push_str(&format!(
        "What the learner reported: {} poses ({} rejected, {} odometry jumps); {} labels → {} patches labelled, {} disagreed, {} labels for patches the cameras never saw, {} without geometry, {} without a pose, {} across a jump; {} feature sets added to the training buffer; {} retrains ({} failed, {} without geometry); {} memory re-classification passes ({} remembered views classified again into the map); {} world pixels for the novelty detector; {} map observations rejected.\n\n",
        r.poses,
        r.poses_rejected,
        r.odometry_jumps.len(),
        r.labels,
        r.patches_labelled,
        r.patches_disagreed,
        r.labels_for_unseen_patches,
        r.labels_without_geometry,
        r.labels_without_pose,
        r.labels_across_jump,
        r.training_sets_added,
        r.retrains,
        r.retrain_failures,
        r.retrains_without_geometry,
        r.reclassify_passes,
        r.patches_reclassified,
        r.world_pixels,
        r.map_rejected,
    ));
    if !r.notes.is_empty() {
        t.push_str(&format!(
            "First learner notes ({} kept in summary.json):\n\n",
            r.notes.len()
        ));
        for n in r.notes.iter().take(8) {
            t.push_str(&format!("- {n}\n"));
        }
        t.push('\n');
    }
    t
}

/// `summary.md`.
pub fn summary_markdown(s: &RunSummary) -> String {
    let o = &s.outcome;
    let mut t = format!(
        "# terralearn run: {} `{}`, seed {}\n\n",
        s.input.kind, s.input.scenario, s.input.seed
    );
    if let Some(d) = &s.input.log_dir {
        t.push_str(&format!("Log folder: `{d}`.\n\n"));
    }
    t.push_str(&format!(
        "Learner: {}; {}.\n\nStereo frames: {}. Truth: {}.\n\n",
        s.learner,
        reclassify_description(o.reclassify),
        s.input.frames,
        s.input
            .truth
            .as_deref()
            .unwrap_or("none (the map is not scored)")
    ));
    t.push_str(&format!(
        "Traverse: {:.1} s, {:.2} m travelled by odometry{}.\n\n",
        o.duration_s,
        o.distance_m,
        o.true_distance_m
            .map(|d| format!(" ({d:.2} m true)"))
            .unwrap_or_default()
    ));
    t.push_str("## What the learner did\n\n");
    if let Some(f) = &o.faults {
        t.push_str(&f.markdown());
        t.push('\n');
    }
    t.push_str(&learner_markdown(o));
    t.push_str("## Map snapshots\n\n| frame | t (s) | distance (m) | thesis | cells | predicted | Unknown | touched | plan view | 3-D view |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &o.snapshots {
        let thesis = r
            .thesis
            .map(|m| format!("Fig. {} (t = {} s, {} m)", m.figure, m.time_s, m.distance_m))
            .unwrap_or_default();
        let link = |i: usize| {
            r.files
                .get(i)
                .map(|f| format!("[{}]({f})", if i == 0 { "plan" } else { "3-D" }))
                .unwrap_or_default()
        };
        t.push_str(&format!(
            "| {} | {:.1} | {:.2} | {thesis} | {} | {} | {} | {} | {} | {} |\n",
            r.frame,
            r.time_s,
            r.distance_m,
            r.map_cells,
            r.predicted_cells,
            r.unknown_cells,
            r.touched_cells,
            link(0),
            link(1)
        ));
    }
    t.push_str("\nFinal map: ![final plan view](final/plan.png)\n\n![final 3-D view](final/3d.png)\n\nAs data: `final/map/` (`map.json` describes the `.npy` layers).\n\n");
    t.push_str("## How right the map was (against the simulator's truth)\n\n");
    match (&o.final_score, &o.evaluation_note) {
        (Some(f), note) => {
            t.push_str(QUALITY_DEFINITIONS);
            t.push_str("\n\nFinal map (cells as mapped, odometry frame), the learned map beside the three reference maps:\n\n");
            t.push_str(&quality_table(
                f,
                "**learned map**",
                o.final_score_pose_corrected.as_ref(),
            ));
            let nb = |pick: fn(&crate::map_eval::QualityScore) -> &MapQuality| {
                let n = o.series.novel_unknown_before_touch(pick);
                format!(
                    "{} pooled over {} scored frames ({} of {} cells), {} at the last of them ({})",
                    pct_opt(n.pooled_share),
                    n.frames,
                    n.unknown,
                    n.cells,
                    pct_opt(n.last_frame_share),
                    n.last_frame_distance_m
                        .map_or_else(|| "—".to_string(), |d| format!("{d:.2} m")),
                )
            };
            t.push_str(&format!(
                "\nNovel terrain labelled Unknown before its first touch (the final map has none left when the wheel has touched every material): learned map {}; proprioception only {}.\n",
                nb(|q| &q.ours),
                nb(|q| &q.proprio_only),
            ));
            t.push_str("\nThe learned map's safety per claimed value: ");
            let bins: Vec<String> = f
                .quality
                .ours_by_value
                .iter()
                .map(|b| {
                    format!(
                        "{} ({}): {} of {}",
                        b.class,
                        b.dpw,
                        pct_opt(b.share_below),
                        b.cells
                    )
                })
                .collect();
            t.push_str(&bins.join("; "));
            t.push_str(&format!(
                ".\n\nCells the wheel touched: {} with truth, measured class correct {}; true DP/W below the measured lower bound in {} of {} with bounds.\n\n",
                f.touched.cells,
                pct_opt(f.touched.accuracy),
                f.touched.true_below_lower,
                f.touched.with_bounds,
            ));
            t.push_str("Over distance travelled (cells as mapped; every scored frame in summary.json):\n\n");
            t.push_str(&series_table(&o.series, 25));
            t.push_str("\n![map scores over distance](map_scores.png)\n\n");
            if !o.series_pose_corrected.points.is_empty() {
                t.push_str("![map scores, drift removed](map_scores_pose_corrected.png)\n\n");
            }
            if let Some(n) = note {
                t.push_str(&format!("Note: {n}\n\n"));
            }
        }
        (None, Some(n)) => t.push_str(&format!("Not scored: {n}.\n\n")),
        (None, None) => t.push_str("Not scored.\n\n"),
    }
    t
}

/// Where the wall time went (printed, not written: outputs stay
/// byte-identical between runs).
pub fn timing_brief(t: &crate::session::Timing) -> String {
    let per_frame_ms = |s: f64| 1e3 * s / t.frames.max(1) as f64;
    format!(
        "wall time: simulate {:.1} s; learner {:.1} s ({:.0} ms per stereo frame, retraining included, sharing the cores with the frames rendered ahead; re-classifying the memory after retrains {:.1} s of it); waiting for frames {:.1} s ({:.0} ms per frame: rendering not hidden behind the learner); scoring vs. truth {:.1} s; map images {:.1} s",
        t.simulate_s,
        t.learner_s,
        per_frame_ms(t.learner_s),
        t.reclassify_s,
        t.frame_wait_s,
        per_frame_ms(t.frame_wait_s),
        t.scoring_s,
        t.snapshots_s
    )
}
