//! Local training (5.1.4.1): the belly pixels next to the right-front
//! wheel ([`BellyRegion::mask`](terra_system::frames::BellyRegion::mask),
//! from the camera model and the manifest's wheel geometry) and their
//! colour rows per labelled segment.

use super::*;

/// Local training data and a picture of where it came from.
pub(super) struct LocalTraining {
    /// 17-element rows, colour columns filled.
    pub(super) x: Array2<f64>,
    /// Class index per row.
    pub(super) y: Vec<i32>,
    pub(super) summary: LocalSummary,
    /// One belly frame with the training pixels tinted.
    pub(super) picture: Option<Array3<u8>>,
}

/// One belly frame's label, colour features and (for the picture) image.
pub(super) type BellyFrame = (usize, Vec<[f32; 4]>, Option<Array3<u8>>);

/// Colour rows (17-element, colour columns filled) of the belly pixels next
/// to the wheel at every belly frame inside a labelled segment.
pub(super) fn local_training_set(
    t: &Traverse,
    labels: &[SelfLabel],
    config: &SelfSupervisedConfig,
) -> Result<LocalTraining> {
    let name = &t.spec.name;
    let mask = config.belly_region.mask(&t.sim.log.manifest).map_err(|e| {
        EvalError::learn(format!("the belly pixels next to the wheel in {name}"), e)
    })?;
    let cameras = t.sim.cameras.clone().ok_or_else(|| RunError::Simulation {
        scenario: name.clone(),
        seed: t.spec.seed,
        message: "the scenario rendered no cameras".into(),
    })?;
    // Belly frames inside a labelled segment (labels are sorted by time).
    let jobs: Vec<(usize, usize)> = cameras
        .belly
        .iter()
        .enumerate()
        .filter(|(k, _)| k % config.belly_every == 0)
        .filter_map(|(k, (time, _, _))| {
            let i = labels.partition_point(|l| l.end <= *time);
            labels
                .get(i)
                .filter(|l| l.start <= *time)
                .map(|l| (k, l.class))
        })
        .collect();
    let step = (mask.len() / config.belly_pixels_per_frame).max(1);
    let picked: Vec<u32> = mask
        .iter()
        .step_by(step)
        .take(config.belly_pixels_per_frame)
        .copied()
        .collect();
    let progress = bar(
        jobs.len() as u64,
        &format!("belly frames {name}"),
        config.show_progress,
    );
    let picture_job = jobs.get(jobs.len() / 2).map(|j| j.0);
    let frames: Vec<BellyFrame> = jobs
        .par_iter()
        .map(|&(k, class)| {
            let img = cameras.render_belly(k);
            let (h, w, _) = img.dim();
            let colors = picked
                .iter()
                .filter_map(|&p| {
                    let (r, c) = (p as usize / w.max(1), p as usize % w.max(1));
                    (r < h).then(|| {
                        terra_vision::color::color_from_rgb_pixel(
                            [0, 1, 2].map(|q| f32::from(img[[r, c, q]]) / 255.0),
                        )
                    })
                })
                .collect();
            progress.inc(1);
            (class, colors, (Some(k) == picture_job).then_some(img))
        })
        .collect();
    progress.finish_and_clear();
    let k = CLASSES.len();
    let mut frames_per_class = vec![0; k];
    let mut rows_per_class = vec![0; k];
    let n: usize = frames.iter().map(|f| f.1.len()).sum();
    let mut x = Array2::zeros((n, FULL_DIM));
    let mut y = Vec::with_capacity(n);
    let mut picture = None;
    let mut i = 0;
    for (class, colors, img) in frames {
        frames_per_class[class] += 1;
        rows_per_class[class] += colors.len();
        for c in colors {
            for (j, col) in columns::COLOR.enumerate() {
                x[[i, col]] = f64::from(c[j]);
            }
            y.push(class as i32);
            i += 1;
        }
        if img.is_some() {
            picture = img;
        }
    }
    let summary = LocalSummary {
        mask_pixels: mask.len(),
        frames_used: frames_per_class.iter().sum(),
        frames_per_class,
        rows_per_class,
    };
    let picture = picture.map(|img| terra_report::tint::highlight_pixels(&img, &mask));
    Ok(LocalTraining {
        x,
        y,
        summary,
        picture,
    })
}
