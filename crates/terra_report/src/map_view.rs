//! Pictures of the terrain property map (thesis Figs. 5-12 to 5-14): a
//! plan view with class letters and DP/W shading and an oblique 3-D view
//! of the cell heights. (The map as data files is `terra_run::map_file`.)
//!
//! Everything here reads a `terra_map::TerrainMap` (or its dense
//! `MapLayers`) only; no truth. The map is in the frame of the rover's
//! **pose estimate** (inertial `[forward, right, down]` from the start), so
//! the pictures show what the rover believes.
//!
//! * [`plan_view_png`] (Fig. 5-12b..5-14b): each 20 cm cell filled by its
//!   DP/W (the measured lower bound where the wheel touched, else the
//!   conservative prediction of 5.2.2.5), with a colour bar in DP/W; its
//!   class letter drawn in it, `U` for *Unknown*; cells the wheel touched
//!   get a **bold, underlined letter and a black border** (the thesis uses
//!   italics; our font file has no italic face); the rover's estimated
//!   path and position.
//! * [`oblique_view_png`] (Fig. 5-12a): an axonometric view from behind and
//!   left of the start, each cell a column at its mean height (vertical
//!   exaggeration stated in the caption), shaded by DP/W and by a fixed
//!   light, drawn far to near (painter's algorithm).
//!
//! PNG bytes are rendered into memory (`plotters` bitmap backend, text in
//! the DejaVu Sans file under `assets/`) and encoded with `image`, so the
//! `write_*` functions can write them atomically.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use terra_core::grid::{PATCH_SIZE_M, PatchIndex};
use terra_map::map::{MapLayers, NO_CLASS_CODE};

use crate::error::{ReportError, Result};
use crate::output::write_atomic;

use crate::font::{FONT_NAME, register as register_font};

/// Smallest and largest image side accepted, pixels.
pub const IMAGE_SIDE_RANGE_PX: (u32, u32) = (64, 8192);

/// Options of [`plan_view_png`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlanViewOptions {
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Caption (e.g. "t = 129.0 s, distance travelled 3.4 m").
    pub title: String,
    /// The rover's estimated path, `[forward, right]` m in the map frame,
    /// oldest first; the last point is drawn as the rover.
    pub rover_path_m: Vec<[f64; 2]>,
    /// DP/W range of the colour bar.
    pub dpw_range: (f64, f64),
}

impl Default for PlanViewOptions {
    fn default() -> Self {
        PlanViewOptions {
            width_px: 1000,
            height_px: 800,
            title: String::new(),
            rover_path_m: Vec::new(),
            dpw_range: (-0.1, 0.7),
        }
    }
}

/// Options of [`oblique_view_png`].
#[derive(Debug, Clone, PartialEq)]
pub struct ObliqueViewOptions {
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Caption.
    pub title: String,
    /// The rover's estimated path, `[forward, right]` m, oldest first.
    pub rover_path_m: Vec<[f64; 2]>,
    /// Viewing azimuth: rotation of the view direction from the forward
    /// axis towards the left, rad (0.5: from behind and left).
    pub azimuth_rad: f64,
    /// Elevation of the view above the horizon, rad.
    pub elevation_rad: f64,
    /// Vertical exaggeration of heights (stated in the caption).
    pub height_exaggeration: f64,
    /// DP/W range of the colours.
    pub dpw_range: (f64, f64),
}

impl Default for ObliqueViewOptions {
    fn default() -> Self {
        ObliqueViewOptions {
            width_px: 1000,
            height_px: 700,
            title: String::new(),
            rover_path_m: Vec::new(),
            azimuth_rad: 0.5,
            elevation_rad: 0.6,
            height_exaggeration: 3.0,
            dpw_range: (-0.1, 0.7),
        }
    }
}

fn check_size(what: &str, w: u32, h: u32) -> Result<()> {
    let (lo, hi) = IMAGE_SIDE_RANGE_PX;
    if !(lo..=hi).contains(&w) || !(lo..=hi).contains(&h) {
        return Err(ReportError::Input(format!(
            "{what}: image size {w} x {h} px; each side must be in {lo}..={hi}"
        )));
    }
    Ok(())
}

fn check_dpw_range(what: &str, r: (f64, f64)) -> Result<()> {
    if !(r.0.is_finite() && r.1.is_finite() && r.0 < r.1) {
        return Err(ReportError::Input(format!(
            "{what}: DP/W colour range {r:?} must be finite with min < max"
        )));
    }
    Ok(())
}

fn check_layers(layers: &MapLayers) -> Result<()> {
    let n = layers.shape[0] * layers.shape[1];
    let lens = [
        layers.class_code.len(),
        layers.predicted_code.len(),
        layers.dpw.len(),
        layers.height_m.len(),
        layers.touched.len(),
    ];
    if lens.iter().any(|&l| l != n) {
        return Err(ReportError::Input(format!(
            "map layers of shape {:?} have {lens:?} elements; expected {n} each (build them with TerrainMap::layers)",
            layers.shape
        )));
    }
    Ok(())
}

fn plot_err(what: &str, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        path: PathBuf::from(what),
        message: e.to_string(),
    }
}

/// Colour of a DP/W value: red (low) through yellow to green (high).
pub fn dpw_color(dpw: f64, range: (f64, f64)) -> RGBColor {
    let t = ((dpw - range.0) / (range.1 - range.0)).clamp(0.0, 1.0);
    let t = if t.is_nan() { 0.0 } else { t };
    let lerp = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    if t < 0.5 {
        let s = t / 0.5;
        RGBColor(
            lerp(190.0, 240.0, s),
            lerp(40.0, 210.0, s),
            lerp(40.0, 60.0, s),
        )
    } else {
        let s = (t - 0.5) / 0.5;
        RGBColor(
            lerp(240.0, 40.0, s),
            lerp(210.0, 150.0, s),
            lerp(60.0, 60.0, s),
        )
    }
}

/// Fill of *Unknown* cells (no guarantee because the terrain is novel).
const UNKNOWN_FILL: RGBColor = RGBColor(205, 205, 215);
/// Fill of class-E / no-guarantee cells.
const NO_GUARANTEE_FILL: RGBColor = RGBColor(110, 40, 40);
/// Fill of cells with topography only (seen, not classified).
const SEEN_FILL: RGBColor = RGBColor(238, 238, 238);
/// Visual drop of a cell's edge at a gap in the 3-D view, m (before exaggeration).
const SKIRT_M: f64 = 0.03;

/// How cells are coloured: by DP/W for traction legends, by class otherwise.
fn is_traction(layers: &MapLayers) -> bool {
    layers.letters == ['A', 'B', 'C', 'D', 'E', 'U']
}

fn cell_fill(layers: &MapLayers, k: usize, range: (f64, f64)) -> Option<RGBColor> {
    let code = layers.class_code[k];
    let unknown = (layers.letters.len() - 1) as u8;
    let dpw = f64::from(layers.dpw[k]);
    if is_traction(layers) {
        if dpw.is_finite() {
            return Some(dpw_color(dpw, range));
        }
        if code == unknown {
            return Some(UNKNOWN_FILL);
        }
        if code != NO_CLASS_CODE {
            return Some(NO_GUARANTEE_FILL);
        }
    } else if code != NO_CLASS_CODE {
        return Some(if code == unknown {
            UNKNOWN_FILL
        } else {
            crate::plot::color(usize::from(code))
        });
    }
    (layers.point_count[k] > 0).then_some(SEEN_FILL)
}

/// The plan view's colour of cell `k` (flat index) as RGB, with the plan
/// view's default DP/W range; `None` for a cell with nothing to show. Used
/// where the map leaves terralearn (the MCAP grid's colour fields).
pub fn cell_rgb(layers: &MapLayers, k: usize) -> Option<[u8; 3]> {
    cell_fill(layers, k, PlanViewOptions::default().dpw_range).map(|c| [c.0, c.1, c.2])
}

fn text_color(fill: RGBColor) -> &'static RGBColor {
    let lum = 0.299 * f64::from(fill.0) + 0.587 * f64::from(fill.1) + 0.114 * f64::from(fill.2);
    if lum < 110.0 { &WHITE } else { &BLACK }
}

fn encode_png(buf: Vec<u8>, w: u32, h: u32, what: &str) -> Result<Vec<u8>> {
    let img = image::RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| plot_err(what, "pixel buffer has the wrong size"))?;
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| plot_err(what, e))?;
    Ok(out.into_inner())
}

/// Metric extent of the plan view: `(forward_min, forward_max, right_min, right_max)`, m.
fn plan_extent(layers: &MapLayers, path: &[[f64; 2]]) -> (f64, f64, f64, f64) {
    let mut f0 = f64::from(layers.origin.forward) * PATCH_SIZE_M;
    let mut r0 = f64::from(layers.origin.right) * PATCH_SIZE_M;
    let mut f1 = f0 + layers.shape[0] as f64 * PATCH_SIZE_M;
    let mut r1 = r0 + layers.shape[1] as f64 * PATCH_SIZE_M;
    if layers.is_empty() {
        (f0, f1, r0, r1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
    }
    for p in path.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        f0 = f0.min(p[0] - 0.3);
        f1 = f1.max(p[0] + 0.3);
        r0 = r0.min(p[1] - 0.3);
        r1 = r1.max(p[1] + 0.3);
    }
    if !f0.is_finite() {
        return (-1.0, 1.0, -1.0, 1.0);
    }
    (f0, f1, r0, r1)
}

fn tick_step_m(span_m: f64) -> f64 {
    if span_m > 40.0 {
        5.0
    } else if span_m > 16.0 {
        2.0
    } else if span_m > 3.0 {
        1.0
    } else {
        0.2
    }
}

/// Tick positions `k * step` inside `[lo, hi]`, m.
fn ticks(lo: f64, hi: f64, step: f64) -> impl Iterator<Item = f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(move |k| k as f64 * step)
}

fn tick_label(v: f64) -> String {
    let v = if v.abs() < 1e-9 { 0.0 } else { v };
    format!("{v:.1}")
}

/// Render the plan view (Figs. 5-12b..5-14b) to PNG bytes: forward up,
/// right to the right; see the module docs for the encoding.
///
/// # Errors
/// [`ReportError::Input`] for an image size outside
/// [`IMAGE_SIDE_RANGE_PX`], a bad DP/W range or inconsistent layers;
/// [`ReportError::Plot`] if drawing fails.
pub fn plan_view_png(layers: &MapLayers, opts: &PlanViewOptions) -> Result<Vec<u8>> {
    check_size("plan view", opts.width_px, opts.height_px)?;
    check_dpw_range("plan view", opts.dpw_range)?;
    check_layers(layers)?;
    register_font();
    let (w, h) = (opts.width_px, opts.height_px);
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_plan(&root, layers, opts).map_err(|e| plot_err("plan view", e))?;
        root.present().map_err(|e| plot_err("plan view", e))?;
    }
    encode_png(buf, w, h, "plan view")
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

fn centered(size: f64, color: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from((FONT_NAME, size).into_font())
        .color(color)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

fn draw_plan(root: &Area<'_>, layers: &MapLayers, opts: &PlanViewOptions) -> DrawResult {
    let (w, h) = (f64::from(opts.width_px), f64::from(opts.height_px));
    let bar_w = 150.0_f64.min(w * 0.25);
    let (left, top, bottom) = (62.0, 40.0, 52.0);
    let area_w = (w - left - bar_w - 10.0).max(10.0);
    let area_h = (h - top - bottom).max(10.0);
    let (f0, f1, r0, r1) = plan_extent(layers, &opts.rover_path_m);
    let scale = (area_w / (r1 - r0)).min(area_h / (f1 - f0));
    // Centre the map horizontally in its area.
    let left = left + (area_w - (r1 - r0) * scale) / 2.0;
    let to_px = |f_m: f64, r_m: f64| -> (i32, i32) {
        (
            (left + (r_m - r0) * scale).round() as i32,
            (top + (f1 - f_m) * scale).round() as i32,
        )
    };

    root.draw(&Text::new(
        opts.title.clone(),
        ((w / 2.0) as i32, 18),
        centered(20.0, &BLACK),
    ))?;

    // Cells.
    let cell_px = PATCH_SIZE_M * scale;
    let letter_size = (cell_px * 0.72).min(28.0);
    for i in 0..layers.shape[0] {
        for j in 0..layers.shape[1] {
            let k = i * layers.shape[1] + j;
            let Some(fill) = cell_fill(layers, k, opts.dpw_range) else {
                continue;
            };
            let p = layers.patch_at(i, j);
            let fm = f64::from(p.forward) * PATCH_SIZE_M;
            let rm = f64::from(p.right) * PATCH_SIZE_M;
            let a = to_px(fm + PATCH_SIZE_M, rm);
            let b = to_px(fm, rm + PATCH_SIZE_M);
            root.draw(&Rectangle::new([a, b], fill.filled()))?;
            let code = layers.class_code[k];
            let touched = layers.touched[k] == 1;
            if touched {
                root.draw(&Rectangle::new([a, b], BLACK.stroke_width(2)))?;
            }
            if code == NO_CLASS_CODE || letter_size < 7.0 {
                continue;
            }
            let letter = layers
                .letters
                .get(usize::from(code))
                .copied()
                .unwrap_or('?');
            let (cx, cy) = ((a.0 + b.0) / 2, (a.1 + b.1) / 2);
            let tc = text_color(fill);
            root.draw(&Text::new(
                letter.to_string(),
                (cx, cy),
                centered(letter_size, tc),
            ))?;
            if touched {
                // Bold (second strike) and underlined: "characterized through
                // physical interaction" (italic in the thesis).
                root.draw(&Text::new(
                    letter.to_string(),
                    (cx + 1, cy),
                    centered(letter_size, tc),
                ))?;
                let uy = cy + (letter_size * 0.45) as i32;
                let half = (letter_size * 0.3) as i32;
                root.draw(&PathElement::new(
                    vec![(cx - half, uy), (cx + half, uy)],
                    tc.stroke_width(2),
                ))?;
            }
        }
    }

    // Frame, ticks and axis labels.
    let tl = to_px(f1, r0);
    let br = to_px(f0, r1);
    root.draw(&Rectangle::new([tl, br], BLACK.mix(0.6).stroke_width(1)))?;
    let label = TextStyle::from((FONT_NAME, 13.0).into_font()).color(&BLACK);
    let step = tick_step_m(r1 - r0);
    for r in ticks(r0, r1, step) {
        let (x, y) = to_px(f0, r);
        root.draw(&PathElement::new(vec![(x, y), (x, y + 5)], BLACK))?;
        root.draw(&Text::new(
            tick_label(r),
            (x, y + 8),
            label.pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }
    let step = tick_step_m(f1 - f0);
    for f in ticks(f0, f1, step) {
        let (x, y) = to_px(f, r0);
        root.draw(&PathElement::new(vec![(x - 5, y), (x, y)], BLACK))?;
        root.draw(&Text::new(
            tick_label(f),
            (x - 8, y),
            label.pos(Pos::new(HPos::Right, VPos::Center)),
        ))?;
    }
    root.draw(&Text::new(
        "right of start, m (inertial frame, pose estimate)",
        (((tl.0 + br.0) / 2), (h - 12.0) as i32),
        centered(14.0, &BLACK),
    ))?;
    root.draw(&Text::new(
        "forward of start, m",
        ((tl.0 - 48).max(12), ((tl.1 + br.1) / 2)),
        centered(14.0, &BLACK).transform(FontTransform::Rotate270),
    ))?;

    // Rover path and position.
    let path: Vec<(i32, i32)> = opts
        .rover_path_m
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(|p| to_px(p[0], p[1]))
        .collect();
    draw_rover_path(
        root,
        path,
        (10, 0),
        label.pos(Pos::new(HPos::Left, VPos::Center)),
    )?;

    draw_legend(root, layers, opts.dpw_range, w - bar_w, top, h - bottom)
}

fn draw_legend(
    root: &Area<'_>,
    layers: &MapLayers,
    range: (f64, f64),
    x0: f64,
    top: f64,
    bottom: f64,
) -> DrawResult {
    let label = TextStyle::from((FONT_NAME, 13.0).into_font()).color(&BLACK);
    let bx = x0 as i32 + 30;
    let bar_top = top as i32 + 10;
    let bar_bottom = ((top + bottom) / 2.0 + 40.0).min(bottom - 90.0) as i32;
    if is_traction(layers) {
        let n = (bar_bottom - bar_top).max(1);
        for y in 0..n {
            let v = range.1 - (range.1 - range.0) * f64::from(y) / f64::from(n);
            root.draw(&Rectangle::new(
                [(bx, bar_top + y), (bx + 22, bar_top + y + 1)],
                dpw_color(v, range).filled(),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(bx, bar_top), (bx + 22, bar_bottom)],
            BLACK.stroke_width(1),
        ))?;
        let to_y =
            |v: f64| bar_top + ((range.1 - v) / (range.1 - range.0) * f64::from(n)).round() as i32;
        for v in [range.0, 0.0, 0.1, 0.25, 0.5, range.1] {
            if v < range.0 || v > range.1 {
                continue;
            }
            let y = to_y(v);
            root.draw(&PathElement::new(vec![(bx + 22, y), (bx + 27, y)], BLACK))?;
            root.draw(&Text::new(
                format!("{v:.2}"),
                (bx + 30, y),
                label.pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
        }
        root.draw(&Text::new(
            "DP/W (drawbar pull / load)",
            (bx - 14, (bar_top + bar_bottom) / 2),
            centered(13.0, &BLACK).transform(FontTransform::Rotate270),
        ))?;
    }
    let mut y = bar_bottom + 24;
    let swatch = |fill: RGBColor, text: &str, y: i32| -> DrawResult {
        root.draw(&Rectangle::new(
            [(bx, y - 8), (bx + 16, y + 8)],
            fill.filled(),
        ))?;
        root.draw(&Rectangle::new(
            [(bx, y - 8), (bx + 16, y + 8)],
            BLACK.stroke_width(1),
        ))?;
        root.draw(&Text::new(
            text.to_string(),
            (bx + 22, y),
            label.pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        Ok(())
    };
    if is_traction(layers) {
        swatch(UNKNOWN_FILL, "U: unknown", y)?;
        y += 22;
        swatch(NO_GUARANTEE_FILL, "E: no guarantee", y)?;
        y += 22;
    } else {
        for (c, letter) in layers
            .letters
            .iter()
            .enumerate()
            .take(layers.letters.len() - 1)
        {
            swatch(crate::plot::color(c), &format!("{letter}"), y)?;
            y += 22;
        }
        swatch(UNKNOWN_FILL, "U: unknown", y)?;
        y += 22;
    }
    swatch(SEEN_FILL, "seen, unclassified", y)?;
    y += 26;
    root.draw(&Text::new(
        "bold underlined:",
        (bx, y),
        label.pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    root.draw(&Text::new(
        "wheel touched",
        (bx, y + 16),
        label.pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    Ok(())
}

/// Write the plan view PNG to `path` atomically.
///
/// # Errors
/// As [`plan_view_png`]; [`ReportError::Io`].
pub fn write_plan_view(path: &Path, layers: &MapLayers, opts: &PlanViewOptions) -> Result<()> {
    let bytes = plan_view_png(layers, opts)?;
    write_atomic(path, &bytes)
}

/// Render the oblique 3-D view (Fig. 5-12a) to PNG bytes; cells without
/// topography are gaps, as in the thesis.
///
/// # Errors
/// As [`plan_view_png`], plus [`ReportError::Input`] for a non-finite or
/// non-positive exaggeration or an elevation outside (0, π/2).
pub fn oblique_view_png(layers: &MapLayers, opts: &ObliqueViewOptions) -> Result<Vec<u8>> {
    check_size("3-D view", opts.width_px, opts.height_px)?;
    check_dpw_range("3-D view", opts.dpw_range)?;
    check_layers(layers)?;
    if !(opts.height_exaggeration.is_finite() && opts.height_exaggeration > 0.0) {
        return Err(ReportError::Input(format!(
            "3-D view: height exaggeration {} must be positive",
            opts.height_exaggeration
        )));
    }
    if !(opts.elevation_rad > 0.0
        && opts.elevation_rad < std::f64::consts::FRAC_PI_2
        && opts.azimuth_rad.is_finite())
    {
        return Err(ReportError::Input(format!(
            "3-D view: elevation {} rad must be in (0, pi/2) and azimuth {} finite",
            opts.elevation_rad, opts.azimuth_rad
        )));
    }
    register_font();
    let (w, h) = (opts.width_px, opts.height_px);
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_oblique(&root, layers, opts).map_err(|e| plot_err("3-D view", e))?;
        root.present().map_err(|e| plot_err("3-D view", e))?;
    }
    encode_png(buf, w, h, "3-D view")
}

/// Axonometric projection: `(screen right, screen up, depth)` of a point
/// `(forward, right, height)` m.
struct Projection {
    cos_az: f64,
    sin_az: f64,
    sin_el: f64,
    cos_el: f64,
    exaggeration: f64,
}

impl Projection {
    fn project(&self, f_m: f64, r_m: f64, h_m: f64) -> (f64, f64, f64) {
        // Rotate the view direction from forward towards the left by the azimuth.
        let depth = f_m * self.cos_az - r_m * self.sin_az;
        let across = f_m * self.sin_az + r_m * self.cos_az;
        let up = depth * self.sin_el + h_m * self.exaggeration * self.cos_el;
        (across, up, depth)
    }
}

fn draw_oblique(root: &Area<'_>, layers: &MapLayers, opts: &ObliqueViewOptions) -> DrawResult {
    let (w, h) = (f64::from(opts.width_px), f64::from(opts.height_px));
    let proj = Projection {
        cos_az: opts.azimuth_rad.cos(),
        sin_az: opts.azimuth_rad.sin(),
        sin_el: opts.elevation_rad.sin(),
        cos_el: opts.elevation_rad.cos(),
        exaggeration: opts.height_exaggeration,
    };
    let caption = format!(
        "{}{}3-D view, heights x{:.0}, colour: DP/W (grey: unknown / unclassified)",
        opts.title,
        if opts.title.is_empty() { "" } else { " — " },
        opts.height_exaggeration
    );
    root.draw(&Text::new(
        caption,
        ((w / 2.0) as i32, 16),
        centered(16.0, &BLACK),
    ))?;

    // Cells with topography.
    let [rows, cols] = layers.shape;
    let height = |i: usize, j: usize| -> Option<f64> {
        let v = f64::from(layers.height_m[i * cols + j]);
        v.is_finite().then_some(v)
    };
    let mut base = f64::INFINITY;
    let mut cells = Vec::new();
    for i in 0..rows {
        for j in 0..cols {
            if let Some(hm) = height(i, j) {
                base = base.min(hm);
                cells.push((i, j, hm));
            }
        }
    }
    base -= 0.05;
    // Extent from the cells' corners and the rover path.
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for &(i, j, hm) in &cells {
        let p = layers.patch_at(i, j);
        let (f, r) = (
            f64::from(p.forward) * PATCH_SIZE_M,
            f64::from(p.right) * PATCH_SIZE_M,
        );
        for (df, dr) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            for z in [hm, base] {
                let (a, u, _) = proj.project(f + df * PATCH_SIZE_M, r + dr * PATCH_SIZE_M, z);
                pts.push((a, u));
            }
        }
    }
    let path_h = if base.is_finite() { base + 0.05 } else { 0.0 };
    for p in opts
        .rover_path_m
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
    {
        let (a, u, _) = proj.project(p[0], p[1], path_h);
        pts.push((a, u));
        let (a, u, _) = proj.project(p[0], p[1], path_h + 0.3);
        pts.push((a, u));
    }
    if pts.is_empty() {
        root.draw(&Text::new(
            "no topography yet",
            ((w / 2.0) as i32, (h / 2.0) as i32),
            centered(18.0, &BLACK),
        ))?;
        return Ok(());
    }
    let (mut a0, mut a1, mut u0, mut u1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (a, u) in &pts {
        a0 = a0.min(*a);
        a1 = a1.max(*a);
        u0 = u0.min(*u);
        u1 = u1.max(*u);
    }
    let (margin, top) = (20.0, 36.0);
    let scale =
        ((w - 2.0 * margin) / (a1 - a0).max(1e-6)).min((h - top - margin) / (u1 - u0).max(1e-6));
    let to_px = |a: f64, u: f64| -> (i32, i32) {
        (
            (margin + (a - a0) * scale).round() as i32,
            (h - margin - (u - u0) * scale).round() as i32,
        )
    };
    let screen = |f: f64, r: f64, z: f64| {
        let (a, u, _) = proj.project(f, r, z);
        to_px(a, u)
    };

    // Far to near.
    cells.sort_by(|x, y| {
        let px = layers.patch_at(x.0, x.1);
        let py = layers.patch_at(y.0, y.1);
        let (fx, rx) = px.center_m();
        let (fy, ry) = py.center_m();
        let dx = proj.project(fx, rx, 0.0).2;
        let dy = proj.project(fy, ry, 0.0).2;
        dy.total_cmp(&dx)
    });
    // Light from the front-left, above.
    let light = {
        let v = [-0.4_f64, -0.5, 0.75];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    };
    for &(i, j, hm) in &cells {
        let k = i * cols + j;
        let p = layers.patch_at(i, j);
        let (f, r) = (
            f64::from(p.forward) * PATCH_SIZE_M,
            f64::from(p.right) * PATCH_SIZE_M,
        );
        let fill = cell_fill(layers, k, opts.dpw_range).unwrap_or(SEEN_FILL);
        // Surface normal from neighbour heights (exaggerated), for shading.
        let hf = |di: i64, dj: i64| -> f64 {
            let (ii, jj) = (i as i64 + di, j as i64 + dj);
            if ii < 0 || jj < 0 || ii >= rows as i64 || jj >= cols as i64 {
                return hm;
            }
            height(ii as usize, jj as usize).unwrap_or(hm)
        };
        let e = opts.height_exaggeration;
        let dh_df = (hf(1, 0) - hf(-1, 0)) * e / (2.0 * PATCH_SIZE_M);
        let dh_dr = (hf(0, 1) - hf(0, -1)) * e / (2.0 * PATCH_SIZE_M);
        let n = {
            let v = [-dh_df, -dh_dr, 1.0];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            [v[0] / l, v[1] / l, v[2] / l]
        };
        let lambert = (n[0] * light[0] + n[1] * light[1] + n[2] * light[2]).max(0.0);
        let shade = |c: RGBColor, s: f64| {
            RGBColor(
                (f64::from(c.0) * s).min(255.0) as u8,
                (f64::from(c.1) * s).min(255.0) as u8,
                (f64::from(c.2) * s).min(255.0) as u8,
            )
        };
        let top_fill = shade(fill, 0.55 + 0.5 * lambert);
        let side_fill = shade(fill, 0.45);
        let (f1, r1) = (f + PATCH_SIZE_M, r + PATCH_SIZE_M);
        // Near faces: the back edge (f) faces the viewer; the right edge
        // (r1) faces the viewer when the azimuth looks from the left.
        let near_r = if opts.azimuth_rad >= 0.0 { r1 } else { r };
        // Each near face drops to the neighbour in front of it (only if
        // lower), or by SKIRT_M at a gap edge: terraces, not tall walls.
        let drop_to = |di: i64, dj: i64| -> Option<f64> {
            let (ii, jj) = (i as i64 + di, j as i64 + dj);
            let neighbour = if ii < 0 || jj < 0 || ii >= rows as i64 || jj >= cols as i64 {
                None
            } else {
                height(ii as usize, jj as usize)
            };
            match neighbour {
                Some(nh) if nh < hm => Some(nh),
                Some(_) => None,
                None => Some(hm - SKIRT_M),
            }
        };
        if let Some(bottom) = drop_to(-1, 0) {
            root.draw(&Polygon::new(
                vec![
                    screen(f, r, hm),
                    screen(f, r1, hm),
                    screen(f, r1, bottom),
                    screen(f, r, bottom),
                ],
                side_fill.filled(),
            ))?;
        }
        let dj = if opts.azimuth_rad >= 0.0 { 1 } else { -1 };
        if let Some(bottom) = drop_to(0, dj) {
            root.draw(&Polygon::new(
                vec![
                    screen(f, near_r, hm),
                    screen(f1, near_r, hm),
                    screen(f1, near_r, bottom),
                    screen(f, near_r, bottom),
                ],
                shade(side_fill, 0.85).filled(),
            ))?;
        }
        let top_quad = vec![
            screen(f, r, hm),
            screen(f1, r, hm),
            screen(f1, r1, hm),
            screen(f, r1, hm),
        ];
        root.draw(&Polygon::new(top_quad.clone(), top_fill.filled()))?;
        if layers.touched[k] == 1 {
            let mut closed = top_quad;
            closed.push(closed[0]);
            root.draw(&PathElement::new(closed, BLACK.stroke_width(2)))?;
        }
    }
    // Rover path and position on the mapped surface, drawn on top.
    let surface = |f: f64, r: f64| -> f64 {
        layers
            .index(PatchIndex::from_position_m(f, r))
            .map(|k| f64::from(layers.height_m[k]))
            .filter(|v| v.is_finite())
            .unwrap_or(path_h)
    };
    let path: Vec<(i32, i32)> = opts
        .rover_path_m
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(|p| screen(p[0], p[1], surface(p[0], p[1])))
        .collect();
    draw_rover_path(
        root,
        path,
        (10, -16),
        TextStyle::from((FONT_NAME, 13.0).into_font()).color(&BLACK),
    )
}

/// The rover's path in pixels (a blue line) and its last position (a
/// ringed dot, "rover" written at `label_offset_px` from it).
fn draw_rover_path(
    root: &Area<'_>,
    path: Vec<(i32, i32)>,
    label_offset_px: (i32, i32),
    label: TextStyle<'_>,
) -> DrawResult {
    let Some(&last) = path.last() else {
        return Ok(());
    };
    if path.len() >= 2 {
        root.draw(&PathElement::new(
            path,
            RGBColor(30, 60, 200).stroke_width(2),
        ))?;
    }
    root.draw(&Circle::new(last, 7, RGBColor(30, 60, 200).filled()))?;
    root.draw(&Circle::new(last, 7, WHITE.stroke_width(2)))?;
    root.draw(&Text::new(
        "rover",
        (last.0 + label_offset_px.0, last.1 + label_offset_px.1),
        label,
    ))?;
    Ok(())
}

/// Write the 3-D view PNG to `path` atomically.
///
/// # Errors
/// As [`oblique_view_png`]; [`ReportError::Io`].
pub fn write_oblique_view(
    path: &Path,
    layers: &MapLayers,
    opts: &ObliqueViewOptions,
) -> Result<()> {
    let bytes = oblique_view_png(layers, opts)?;
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dpw_colors_run_red_to_green() {
        let r = (-0.1, 0.7);
        let low = dpw_color(-1.0, r);
        let high = dpw_color(2.0, r);
        assert!(low.0 > low.1 && high.1 > high.0);
        assert_eq!(dpw_color(f64::NAN, r), dpw_color(-0.1, r));
    }

    #[test]
    fn projection_puts_far_cells_deeper() {
        let p = Projection {
            cos_az: 0.5f64.cos(),
            sin_az: 0.5f64.sin(),
            sin_el: 0.6f64.sin(),
            cos_el: 0.6f64.cos(),
            exaggeration: 3.0,
        };
        let near = p.project(0.0, 0.0, 0.0);
        let far = p.project(5.0, 0.0, 0.0);
        assert!(far.2 > near.2 && far.1 > near.1);
        let high = p.project(0.0, 0.0, 0.1);
        assert!(high.1 > near.1);
    }
}
