//! Figures of DP/W bounds (Chapter 4, Figs. 4-12 to 4-16): lower and upper
//! bounds per case beside the measured value, and bounds along a track.

use std::path::Path;

use plotters::prelude::*;

use crate::error::Result;
use crate::plot::{color, draw_legend, plot_err};

use crate::font::{FONT_NAME, register as register_font};

/// DP/W range of the per-case figures; CRAS bounds for deep sinkage
/// reach far beyond it and are drawn at its edge.
pub const Y_CLIP: (f64, f64) = (-1.5, 2.0);

/// One estimator's bounds per case, for [`bounds_by_case`].
pub struct EstimatorBounds {
    /// Legend name (CRAS, BRS, BAS).
    pub name: String,
    /// Palette index ([`color`]).
    pub color: usize,
    /// `(lower, upper)` per case; `None` = no bound (infeasible/rejected).
    pub bounds: Vec<(Option<f64>, Option<f64>)>,
}

fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    crate::plot::padded_range(values, 0.08, 0.05, (-1.0, 1.0))
}

/// Figs. 4-12 to 4-15: per case (x, categorical), the lower bound
/// (square), upper bound (triangle) joined by a line, and the measured
/// DP/W (black circle). Several estimators are offset side by side.
pub fn bounds_by_case(
    path: &Path,
    title: &str,
    labels: &[String],
    estimators: &[EstimatorBounds],
    measured: &[Option<f64>],
) -> Result<()> {
    register_font();
    let n = labels.len();
    let (y0, y1) = y_range(
        estimators
            .iter()
            .flat_map(|e| e.bounds.iter().flat_map(|b| [b.0, b.1]))
            .chain(measured.iter().copied())
            .flatten(),
    );
    // Bounds beyond the clip range are drawn at its edge (the title says so).
    let (y0, y1) = (y0.max(Y_CLIP.0), y1.min(Y_CLIP.1) + 0.6);
    let clip = |v: Option<f64>| v.map(|v| v.clamp(y0, y1));
    let root = BitMapBackend::new(path, (1400, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT_NAME, 22))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(64)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)
        .map_err(|e| plot_err(path, e))?;
    let labels_owned: Vec<String> = labels.to_vec();
    chart
        .configure_mesh()
        .x_labels(n.max(1))
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels_owned.len() {
                labels_owned[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_label_style((FONT_NAME, 13))
        .y_desc("DP/W")
        .x_desc("terrain (bent. = bentonite, clay = modeling clay, sand = orange sand, dry/wet = topsoil), vertical load [N]")
        .label_style((FONT_NAME, 14))
        .disable_x_mesh()
        .draw()
        .map_err(|e| plot_err(path, e))?;
    // Zero line: below it the wheel cannot pull itself (DP < 0).
    chart
        .draw_series(LineSeries::new(
            vec![(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
            BLACK.mix(0.25),
        ))
        .map_err(|e| plot_err(path, e))?;
    let k = estimators.len().max(1) as f64;
    let width = 0.6;
    for (j, est) in estimators.iter().enumerate() {
        let c = color(est.color);
        let dx = if k > 1.0 {
            -width / 2.0 + width * j as f64 / (k - 1.0)
        } else {
            0.0
        };
        let pts: Vec<(f64, Option<f64>, Option<f64>)> = est
            .bounds
            .iter()
            .enumerate()
            .map(|(i, b)| (i as f64 + dx, clip(b.0), clip(b.1)))
            .collect();
        chart
            .draw_series(pts.iter().filter_map(|&(x, lo, hi)| {
                Some(PathElement::new(
                    vec![(x, lo?), (x, hi?)],
                    c.stroke_width(2),
                ))
            }))
            .map_err(|e| plot_err(path, e))?;
        chart
            .draw_series(pts.iter().filter_map(|&(x, lo, _)| {
                Some(Rectangle::new(
                    [
                        (x - 0.06, lo? - 0.012 * (y1 - y0)),
                        (x + 0.06, lo? + 0.012 * (y1 - y0)),
                    ],
                    c.filled(),
                ))
            }))
            .map_err(|e| plot_err(path, e))?
            .label(format!("{} lower bound", est.name))
            .legend(move |(x, y)| Rectangle::new([(x + 4, y - 5), (x + 14, y + 5)], c.filled()));
        chart
            .draw_series(
                pts.iter()
                    .filter_map(|&(x, _, hi)| Some(TriangleMarker::new((x, hi?), 8, c.filled()))),
            )
            .map_err(|e| plot_err(path, e))?
            .label(format!("{} upper bound", est.name))
            .legend(move |(x, y)| TriangleMarker::new((x + 9, y), 7, c.filled()));
        // Cases without bounds: a cross on the zero line.
        if pts.iter().all(|p| p.1.is_some() && p.2.is_some()) {
            continue;
        }
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.1.is_none() || p.2.is_none())
                    .map(|&(x, _, _)| Cross::new((x, 0.0), 7, c.stroke_width(3))),
            )
            .map_err(|e| plot_err(path, e))?
            .label(format!("{}: no matching terrain (x)", est.name))
            .legend(move |(x, y)| Cross::new((x + 9, y), 6, c.stroke_width(3)));
    }
    chart
        .draw_series(
            measured.iter().enumerate().filter_map(|(i, m)| {
                Some(Circle::new((i as f64, (*m)?), 6, BLACK.stroke_width(2)))
            }),
        )
        .map_err(|e| plot_err(path, e))?
        .label("measured DP/W (force sensor)")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, BLACK.stroke_width(2)));
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 13, path)?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// A background band `[x0, x1)` in a class colour, for [`bounds_along_track`].
pub struct Band {
    /// Start along the track, m.
    pub x0: f64,
    /// End along the track, m.
    pub x1: f64,
    /// Class colour.
    pub color: RGBColor,
}

/// Fig. 4-16: BAS lower/upper bounds per slip cycle along the track, the
/// true DP/W, on a background shaded by the true terrain class.
pub struct TrackFigure<'a> {
    /// Figure title.
    pub title: &'a str,
    /// Background bands by true class.
    pub bands: &'a [Band],
    /// Legend entries for the bands: name and colour.
    pub classes: &'a [(String, RGBColor)],
    /// `(x, lower, upper)` per bounded cycle.
    pub bounds: &'a [(f64, f64, f64)],
    /// `(x, true DP/W)` per cycle.
    pub truth: &'a [(f64, f64)],
    /// x of cycles without bounds (infeasible or no measurement).
    pub unbounded: &'a [f64],
}

/// Draw a [`TrackFigure`] (Fig. 4-16) to the PNG `path`.
///
/// # Errors
/// [`crate::ReportError::Plot`].
pub fn bounds_along_track(path: &Path, fig: &TrackFigure<'_>) -> Result<()> {
    register_font();
    let x0 = fig.bands.iter().map(|b| b.x0).fold(f64::INFINITY, f64::min);
    let x1 = fig
        .bands
        .iter()
        .map(|b| b.x1)
        .fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1) = if x0.is_finite() && x1 > x0 {
        (x0, x1)
    } else {
        (0.0, 1.0)
    };
    let (y0, y1) = y_range(
        fig.bounds
            .iter()
            .flat_map(|b| [b.1, b.2])
            .chain(fig.truth.iter().map(|t| t.1)),
    );
    let root = BitMapBackend::new(path, (1400, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(fig.title, (FONT_NAME, 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .draw_series(
            fig.bands
                .iter()
                .map(|b| Rectangle::new([(b.x0, y0), (b.x1, y1)], b.color.mix(0.28).filled())),
        )
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("right-front wheel position during the slip state (odometry), m")
        .y_desc("DP/W")
        .label_style((FONT_NAME, 14))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for (name, c) in fig.classes {
        let c = *c;
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(|e| plot_err(path, e))?
            .label(format!("true terrain: {name}"))
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 18, y + 6)], c.mix(0.4).filled())
            });
    }
    let bound_color = RGBColor(30, 30, 30);
    chart
        .draw_series(fig.bounds.iter().map(|&(x, lo, hi)| {
            PathElement::new(vec![(x, lo), (x, hi)], bound_color.stroke_width(2))
        }))
        .map_err(|e| plot_err(path, e))?;
    chart
        .draw_series(fig.bounds.iter().map(|&(x, lo, _)| {
            Rectangle::new(
                [
                    (x - 0.03, lo - 0.01 * (y1 - y0)),
                    (x + 0.03, lo + 0.01 * (y1 - y0)),
                ],
                bound_color.filled(),
            )
        }))
        .map_err(|e| plot_err(path, e))?
        .label("BAS lower bound")
        .legend(move |(x, y)| {
            Rectangle::new([(x + 4, y - 5), (x + 14, y + 5)], bound_color.filled())
        });
    chart
        .draw_series(
            fig.bounds
                .iter()
                .map(|&(x, _, hi)| TriangleMarker::new((x, hi), 7, bound_color.filled())),
        )
        .map_err(|e| plot_err(path, e))?
        .label("BAS upper bound")
        .legend(move |(x, y)| TriangleMarker::new((x + 9, y), 6, bound_color.filled()));
    let truth_color = RGBColor(200, 30, 30);
    chart
        .draw_series(
            fig.truth
                .iter()
                .map(|&(x, v)| Circle::new((x, v), 5, truth_color.stroke_width(2))),
        )
        .map_err(|e| plot_err(path, e))?
        .label("true DP/W (simulator)")
        .legend(move |(x, y)| Circle::new((x + 9, y), 5, truth_color.stroke_width(2)));
    chart
        .draw_series(
            fig.unbounded
                .iter()
                .map(|&x| Cross::new((x, y0 + 0.04 * (y1 - y0)), 6, BLACK.stroke_width(2))),
        )
        .map_err(|e| plot_err(path, e))?
        .label("no bound (no matching terrain / no sinkage)")
        .legend(|(x, y)| Cross::new((x + 9, y), 5, BLACK.stroke_width(2)));
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 13, path)?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
