//! PNG figures with `plotters`, text rendered with the DejaVu Sans file
//! committed in `assets/` (no system fonts needed).

use std::path::Path;

use ndarray::Array3;
use plotters::prelude::*;
use serde::Serialize;

use crate::error::{ReportError, Result};

use crate::font::{FONT_NAME, register as register_font};

/// The colour type of every figure (`plotters`).
pub use plotters::style::RGBColor;

/// Colour of series `i` (a fixed palette, so figures are reproducible).
pub fn color(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 6] = [
        RGBColor(214, 154, 30), // sand: ochre
        RGBColor(40, 140, 60),  // beach grass: green
        RGBColor(70, 90, 200),  // rock: blue
        RGBColor(200, 50, 50),  // red
        RGBColor(120, 60, 160), // purple
        RGBColor(90, 90, 90),   // grey
    ];
    PALETTE[i % PALETTE.len()]
}

/// One named series of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Palette index ([`color`]).
    pub color: usize,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Draw dashed-looking (thin, lighter) instead of solid.
    pub is_secondary: bool,
}

/// Axes of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    /// Chart title.
    pub title: String,
    /// X axis label (with unit).
    pub x_desc: String,
    /// Y axis label (with unit).
    pub y_desc: String,
    /// X range.
    pub x: (f64, f64),
    /// Y range.
    pub y: (f64, f64),
}

pub(crate) fn plot_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Draw the series legend of `chart` at `position` in the figures' one
/// style (white box, black border, the embedded font at `font_px`).
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_px: u32,
    path: &Path,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT_NAME, font_px))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| plot_err(path, e))
}

/// A line chart (ROC curves, classified-vs-confidence), optionally with
/// the chance diagonal `y = x`.
///
/// # Errors
/// [`ReportError::Plot`].
pub fn line_chart(
    path: &Path,
    axes: &Axes,
    series: &[Series],
    chance_diagonal: bool,
) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (800, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&axes.title, (FONT_NAME, 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(axes.x.0..axes.x.1, axes.y.0..axes.y.1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(axes.x_desc.as_str())
        .y_desc(axes.y_desc.as_str())
        .label_style((FONT_NAME, 15))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    if chance_diagonal {
        let lo = axes.x.0.max(axes.y.0);
        let hi = axes.x.1.min(axes.y.1);
        chart
            .draw_series(LineSeries::new(vec![(lo, lo), (hi, hi)], BLACK.mix(0.3)))
            .map_err(|e| plot_err(path, e))?
            .label("chance")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.3)));
    }
    for s in series {
        let c = color(s.color);
        let style = if s.is_secondary {
            c.mix(0.55).stroke_width(2)
        } else {
            c.stroke_width(3)
        };
        chart
            .draw_series(LineSeries::new(s.points.clone(), style))
            .map_err(|e| plot_err(path, e))?
            .label(s.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    draw_legend(&mut chart, SeriesLabelPosition::LowerRight, 15, path)?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// One estimate with its confidence interval in an [`interval_chart`].
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalPoint {
    /// Which series (legend entry) it belongs to: index into the names.
    pub series: usize,
    /// The point estimate.
    pub estimate: f64,
    /// The interval `[lower, upper]`, if there is one.
    pub interval: Option<[f64; 2]>,
}

/// One category on the x axis of an [`interval_chart`].
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalGroup {
    /// Category label under the axis.
    pub label: String,
    /// Its points, at most one per series.
    pub points: Vec<IntervalPoint>,
}

/// Estimates with confidence intervals by category ("forest plot" turned
/// upright): one x position per group, the series side by side within it,
/// a dot at the estimate and a bar over the interval. Series `i` is
/// drawn in [`color`]`(i)` and named `series_names[i]` in the legend.
///
/// # Errors
/// [`ReportError::Plot`].
pub fn interval_chart(
    path: &Path,
    title: &str,
    y_desc: &str,
    y: (f64, f64),
    series_names: &[String],
    groups: &[IntervalGroup],
) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (1000, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let n = groups.len().max(1);
    let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT_NAME, 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y.0..y.1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x: &f64| {
            let k = x.round();
            if (x - k).abs() < 1e-6 && k >= 0.0 {
                labels.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc(y_desc)
        .label_style((FONT_NAME, 15))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let k = series_names.len().max(1) as f64;
    let offset = |s: usize| -0.3 + 0.6 * (s as f64 + 0.5) / k;
    for (si, name) in series_names.iter().enumerate() {
        let c = color(si);
        let mut dots = Vec::new();
        for (gi, g) in groups.iter().enumerate() {
            for p in g.points.iter().filter(|p| p.series == si) {
                let x = gi as f64 + offset(si);
                if let Some([lo, hi]) = p.interval {
                    let lo = lo.clamp(y.0, y.1);
                    let hi = hi.clamp(y.0, y.1);
                    let w = 0.15 / k;
                    for seg in [
                        vec![(x, lo), (x, hi)],
                        vec![(x - w, lo), (x + w, lo)],
                        vec![(x - w, hi), (x + w, hi)],
                    ] {
                        chart
                            .draw_series(LineSeries::new(seg, c.stroke_width(2)))
                            .map_err(|e| plot_err(path, e))?;
                    }
                }
                if p.estimate.is_finite() {
                    dots.push((x, p.estimate.clamp(y.0, y.1)));
                }
            }
        }
        chart
            .draw_series(dots.into_iter().map(|q| Circle::new(q, 5, c.filled())))
            .map_err(|e| plot_err(path, e))?
            .label(name.as_str())
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 15, path)?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// One group of a scatter panel: legend name, palette index ([`color`]), points.
pub type ScatterGroup = (String, usize, Vec<(f64, f64)>);

/// One scatter panel: groups of points (one colour each).
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterPanel {
    /// Axes (ranges are recomputed from the data when `x.0 >= x.1`).
    pub axes: Axes,
    /// Groups: legend name, palette index, points.
    pub groups: Vec<ScatterGroup>,
}

/// The range of the finite `values`, widened on each side by `fraction`
/// of its width (at least `min_pad`); `if_empty` when none is finite.
pub(crate) fn padded_range(
    values: impl Iterator<Item = f64>,
    fraction: f64,
    min_pad: f64,
    if_empty: (f64, f64),
) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if_empty;
    }
    let pad = ((hi - lo) * fraction).max(min_pad);
    (lo - pad, hi + pad)
}

fn data_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    padded_range(values, 0.05, 1e-6, (0.0, 1.0))
}

/// Scatter panels side by side in one PNG.
///
/// # Errors
/// [`ReportError::Plot`].
pub fn scatter_panels(path: &Path, title: &str, panels: &[ScatterPanel]) -> Result<()> {
    register_font();
    let n = panels.len().max(1);
    let root = BitMapBackend::new(path, (560 * n as u32, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let root = root
        .titled(title, (FONT_NAME, 24))
        .map_err(|e| plot_err(path, e))?;
    let areas = root.split_evenly((1, n));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let mut x = panel.axes.x;
        let mut y = panel.axes.y;
        if x.0 >= x.1 {
            x = data_range(panel.groups.iter().flat_map(|g| g.2.iter().map(|p| p.0)));
        }
        if y.0 >= y.1 {
            y = data_range(panel.groups.iter().flat_map(|g| g.2.iter().map(|p| p.1)));
        }
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.axes.title, (FONT_NAME, 18))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(|e| plot_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc(panel.axes.x_desc.as_str())
            .y_desc(panel.axes.y_desc.as_str())
            .label_style((FONT_NAME, 13))
            .draw()
            .map_err(|e| plot_err(path, e))?;
        for (name, ci, points) in &panel.groups {
            let c = color(*ci);
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .map(move |&p| Circle::new(p, 3, c.mix(0.6).filled())),
                )
                .map_err(|e| plot_err(path, e))?
                .label(format!("{name} ({})", points.len()))
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 14, path)?;
    }
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// `(x, y)` fractions as percentages, for rate charts whose axes read in %.
pub fn percent(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points.iter().map(|p| (100.0 * p.0, 100.0 * p.1)).collect()
}

/// One class's ROC curve (Fig. 3-5, Figs. 5-8 to 5-10).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RocSeries {
    /// Class.
    pub class: String,
    /// `(%FP, %TP)` as fractions, origin first.
    pub points: Vec<(f64, f64)>,
}

/// Per-class ROC curves with `%FP` magnified on the x axis; a curve's
/// colour is the palette index of its class in `classes` (grey when not
/// there). Fig. 3-5 and Figs. 5-8 to 5-10.
///
/// # Errors
/// [`ReportError::Plot`].
pub fn draw_class_roc(
    path: &Path,
    title: &str,
    roc: &[RocSeries],
    classes: &[&str],
    chance_diagonal: bool,
) -> Result<()> {
    let max_fp = roc
        .iter()
        .filter_map(|s| s.points.last().map(|p| p.0))
        .fold(0.0f64, f64::max);
    let x_max = (max_fp * 100.0 * 1.15).clamp(2.0, 100.0);
    let series: Vec<Series> = roc
        .iter()
        .map(|s| Series {
            name: s.class.clone(),
            color: classes.iter().position(|c| *c == s.class).unwrap_or(5),
            points: percent(&s.points),
            is_secondary: false,
        })
        .collect();
    line_chart(
        path,
        &Axes {
            title: title.to_string(),
            x_desc: "% false positive (x axis magnified)".into(),
            y_desc: "% true positive".into(),
            x: (0.0, x_max),
            y: (0.0, 100.0),
        },
        &series,
        chance_diagonal,
    )
}

/// One image panel of a picture: caption and `(h, w, 3)` pixels.
pub type ImagePanel = (String, Array3<u8>);

/// Images side by side with captions and a colour legend, as one PNG
/// (text in the bundled font).
///
/// # Errors
/// [`ReportError::Plot`].
pub fn image_panels(
    path: &std::path::Path,
    title: &str,
    panels: &[ImagePanel],
    legend: &[(String, [u8; 3])],
) -> Result<()> {
    register_font();
    let err = |e: &dyn std::fmt::Display| plot_err(path, e);
    let gap = 12u32;
    let top = 64u32;
    let bottom = 40u32;
    let widths: Vec<u32> = panels.iter().map(|p| p.1.dim().1 as u32).collect();
    let height = panels.iter().map(|p| p.1.dim().0 as u32).max().unwrap_or(1);
    let total_w = widths.iter().sum::<u32>() + gap * (panels.len() as u32 + 1);
    let root =
        BitMapBackend::new(path, (total_w.max(400), height + top + bottom)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    root.draw(&Text::new(
        title.to_string(),
        (gap as i32, 6),
        (FONT_NAME, 20),
    ))
    .map_err(|e| err(&e))?;
    let mut x0 = gap;
    for (caption, img) in panels {
        let (h, w, _) = img.dim();
        root.draw(&Text::new(
            caption.clone(),
            (x0 as i32, (top - 26) as i32),
            (FONT_NAME, 16),
        ))
        .map_err(|e| err(&e))?;
        for r in 0..h {
            for c in 0..w {
                let p = RGBColor(img[[r, c, 0]], img[[r, c, 1]], img[[r, c, 2]]);
                root.draw_pixel((x0 as i32 + c as i32, (top as usize + r) as i32), &p)
                    .map_err(|e| err(&e))?;
            }
        }
        x0 += w as u32 + gap;
    }
    let mut lx = gap as i32;
    let ly = (top + height + 12) as i32;
    for (name, c) in legend {
        let col = RGBColor(c[0], c[1], c[2]);
        root.draw(&Rectangle::new(
            [(lx, ly), (lx + 18, ly + 18)],
            col.filled(),
        ))
        .map_err(|e| err(&e))?;
        root.draw(&Text::new(name.clone(), (lx + 24, ly + 1), (FONT_NAME, 15)))
            .map_err(|e| err(&e))?;
        lx += 34 + 9 * name.chars().count() as i32;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// A confusion matrix as a heat map: row `i` is the true class
/// `classes[i]`, column `j` the predicted one; each cell shows its count and
/// its share of the row (%TP on the diagonal), shaded by that share.
///
/// # Errors
/// [`ReportError::Plot`]; a `counts` that is not `classes.len()` square.
pub fn confusion_matrix(
    path: &Path,
    title: &str,
    classes: &[&str],
    counts: &[Vec<usize>],
) -> Result<()> {
    let k = classes.len();
    if counts.len() != k || counts.iter().any(|r| r.len() != k) || k == 0 {
        return Err(plot_err(
            path,
            format!("confusion matrix must be {k} x {k} and non-empty"),
        ));
    }
    register_font();
    let (label_w, top, cell) = (150i32, 70i32, 90i32);
    let size = (
        (label_w + cell * k as i32 + 30) as u32,
        (top + cell * k as i32 + 90) as u32,
    );
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let text = |s: &str, (x, y): (i32, i32), px: u32, color: RGBColor| {
        Text::new(
            s.to_string(),
            (x, y),
            (FONT_NAME, px).into_font().color(&color),
        )
    };
    root.draw(&text(title, (12, 14), 20, BLACK))
        .map_err(|e| plot_err(path, e))?;
    for (i, row) in counts.iter().enumerate() {
        let n: usize = row.iter().sum();
        for (j, &c) in row.iter().enumerate() {
            let share = if n == 0 { 0.0 } else { c as f64 / n as f64 };
            let (x0, y0) = (label_w + cell * j as i32, top + cell * i as i32);
            let shade = (255.0 * (1.0 - 0.85 * share)) as u8;
            let fill = if i == j {
                RGBColor(
                    shade,
                    255u8.saturating_sub((0.25 * (255 - shade) as f64) as u8),
                    shade,
                )
            } else {
                RGBColor(255, shade, shade)
            };
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + cell, y0 + cell)],
                fill.filled(),
            ))
            .map_err(|e| plot_err(path, e))?;
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + cell, y0 + cell)],
                BLACK.mix(0.3).stroke_width(1),
            ))
            .map_err(|e| plot_err(path, e))?;
            let ink = if share > 0.6 { WHITE } else { BLACK };
            root.draw(&text(&c.to_string(), (x0 + 10, y0 + 22), 18, ink))
                .map_err(|e| plot_err(path, e))?;
            root.draw(&text(
                &format!("{:.0} %", 100.0 * share),
                (x0 + 10, y0 + 52),
                15,
                ink,
            ))
            .map_err(|e| plot_err(path, e))?;
        }
        root.draw(&text(
            classes[i],
            (8, top + cell * i as i32 + cell / 2 - 8),
            15,
            BLACK,
        ))
        .map_err(|e| plot_err(path, e))?;
    }
    for (j, name) in classes.iter().enumerate() {
        root.draw(&text(
            name,
            (label_w + cell * j as i32 + 4, top + cell * k as i32 + 10),
            14,
            BLACK,
        ))
        .map_err(|e| plot_err(path, e))?;
    }
    root.draw(&text(
        "rows: annotated terrain; columns: predicted",
        (label_w, top + cell * k as i32 + 45),
        15,
        BLACK,
    ))
    .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
