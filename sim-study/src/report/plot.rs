//! Small plotting vocabulary over plotters: an x-y panel of series, and a labelled heat map.
//!
//! Every figure of the report is a grid of [`XyPlot`] panels or a [`HeatMap`], so that fonts,
//! margins and colours are the same everywhere. Log axes are drawn by plotting `log10` of the
//! data with the axis named accordingly: it keeps one coordinate type and the label says exactly
//! what is plotted.

use std::path::Path;

use plotters::chart::SeriesAnno;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::error::ReportError;

/// Pixel size of a one-panel figure.
pub const SINGLE: (u32, u32) = (900, 640);

fn plot_err<E: std::fmt::Display>(err: E) -> ReportError {
    ReportError::Plot(err.to_string())
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// Polyline of the given stroke width.
    Line(u32),
    /// Filled dots of the given radius.
    Dot(u32),
    /// Hollow circles of the given radius.
    Ring(u32),
    /// Crosses of the given half-size.
    Cross(u32),
    /// Disjoint line segments of the given width: points taken pairwise (contour pieces).
    Segments(u32),
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text; empty: not in the legend.
    pub name: String,
    /// Colour.
    pub colour: RGBColor,
    /// Mark.
    pub mark: Mark,
    /// Data points.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A line series.
    pub fn line(name: impl Into<String>, colour: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            colour,
            mark: Mark::Line(2),
            points,
        }
    }

    /// A dot series.
    pub fn dots(
        name: impl Into<String>,
        colour: RGBColor,
        radius: u32,
        points: Vec<(f64, f64)>,
    ) -> Self {
        Series {
            name: name.into(),
            colour,
            mark: Mark::Dot(radius),
            points,
        }
    }

    /// Same series with another mark.
    pub fn with_mark(mut self, mark: Mark) -> Self {
        self.mark = mark;
        self
    }
}

/// Free text placed in data coordinates.
#[derive(Clone, Debug)]
pub struct Note {
    /// Anchor, data coordinates (top-left of the text).
    pub at: (f64, f64),
    /// Text.
    pub text: String,
    /// Colour.
    pub colour: RGBColor,
}

/// One x-y panel.
#[derive(Clone, Debug, Default)]
pub struct XyPlot {
    /// Panel caption.
    pub title: String,
    /// x axis name with unit.
    pub x_label: String,
    /// y axis name with unit.
    pub y_label: String,
    /// x range; `None`: fit the data.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None`: fit the data with 5% headroom.
    pub y_range: Option<(f64, f64)>,
    /// Series, drawn in order.
    pub series: Vec<Series>,
    /// Text notes.
    pub notes: Vec<Note>,
    /// Legend position; `None`: no legend.
    pub legend: Option<SeriesLabelPosition>,
}

fn data_range(plot: &XyPlot, pick: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &plot.series {
        for p in &s.points {
            let v = pick(p);
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let pad = if lo.abs() > 1e-12 {
            lo.abs() * 0.1
        } else {
            1.0
        };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The chart of one [`XyPlot`] panel.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws one panel onto `area`.
pub fn draw_xy<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &XyPlot,
) -> Result<(), ReportError> {
    let mut chart = axes(area, plot)?;
    for s in &plot.series {
        let anno = draw_series(&mut chart, s)?;
        if !s.name.is_empty() {
            let (mark, colour) = (s.mark, s.colour);
            anno.label(&s.name)
                .legend(move |at| legend_mark::<DB>(mark, colour, at));
        }
    }
    draw_notes(&mut chart, &plot.notes)?;
    if let Some(pos) = plot.legend.clone() {
        chart
            .configure_series_labels()
            .position(pos)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
    }
    Ok(())
}

/// The panel's caption, ranges (given or fitted to the data) and mesh.
fn axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    plot: &XyPlot,
) -> Result<Chart<'a, DB>, ReportError> {
    let (x0, x1) = plot.x_range.unwrap_or_else(|| {
        let (lo, hi) = data_range(plot, |p| p.0);
        let pad = (hi - lo) / 22.0; // data_range padded 5% on each side; keep lines edge to edge
        (lo + pad, hi - pad)
    });
    let (y0, y1) = plot.y_range.unwrap_or_else(|| data_range(plot, |p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(&plot.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(&plot.x_label)
        .y_desc(&plot.y_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .x_labels(8)
        .y_labels(8)
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

/// Draws the finite points of one series with its mark.
fn draw_series<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut Chart<'a, DB>,
    s: &Series,
) -> Result<&'b mut SeriesAnno<'a, DB>, ReportError> {
    let colour = s.colour;
    let inside = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let points = s.points.iter().filter(inside).copied();
    match s.mark {
        Mark::Line(w) => chart.draw_series(LineSeries::new(points, colour.stroke_width(w))),
        Mark::Dot(r) => chart.draw_series(points.map(|p| Circle::new(p, r, colour.filled()))),
        Mark::Ring(r) => {
            chart.draw_series(points.map(|p| Circle::new(p, r, colour.stroke_width(2))))
        }
        Mark::Cross(r) => {
            chart.draw_series(points.map(|p| Cross::new(p, r, colour.stroke_width(3))))
        }
        Mark::Segments(w) => chart.draw_series(
            s.points
                .chunks_exact(2)
                .filter(|pair| pair.iter().all(|p| p.0.is_finite() && p.1.is_finite()))
                .map(|pair| PathElement::new(vec![pair[0], pair[1]], colour.stroke_width(w))),
        ),
    }
    .map_err(plot_err)
}

/// The legend's sample of a series' mark, drawn at `(x, y)`.
fn legend_mark<DB: DrawingBackend>(
    mark: Mark,
    colour: RGBColor,
    (x, y): (i32, i32),
) -> DynElement<'static, DB, (i32, i32)> {
    match mark {
        Mark::Line(w) | Mark::Segments(w) => {
            PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(w)).into_dyn()
        }
        Mark::Dot(_) => Circle::new((x + 10, y), 5, colour.filled()).into_dyn(),
        Mark::Ring(_) => Circle::new((x + 10, y), 6, colour.stroke_width(2)).into_dyn(),
        Mark::Cross(_) => Cross::new((x + 10, y), 6, colour.stroke_width(3)).into_dyn(),
    }
}

fn draw_notes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    notes: &[Note],
) -> Result<(), ReportError> {
    for note in notes {
        chart
            .draw_series(std::iter::once(Text::new(
                note.text.clone(),
                note.at,
                ("sans-serif", 16).into_font().color(&note.colour),
            )))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// Writes a figure of `rows x cols` panels (row-major) with an optional overall title.
pub fn write_grid(
    path: &Path,
    title: &str,
    rows: usize,
    cols: usize,
    panel_size: (u32, u32),
    panels: &[XyPlot],
) -> Result<(), ReportError> {
    let title_h = if title.is_empty() { 0 } else { 40 };
    let size = (
        panel_size.0 * cols as u32,
        panel_size.1 * rows as u32 + title_h,
    );
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let body = if title.is_empty() {
        root.clone()
    } else {
        root.titled(title, ("sans-serif", 26)).map_err(plot_err)?
    };
    let areas = body.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        draw_xy(area, panel)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Writes a one-panel figure.
pub fn write_single(path: &Path, plot: &XyPlot) -> Result<(), ReportError> {
    write_grid(path, "", 1, 1, SINGLE, std::slice::from_ref(plot))
}

/// A matrix of numbers drawn as coloured cells with their value written in.
#[derive(Clone, Debug)]
pub struct HeatMap {
    /// Caption.
    pub title: String,
    /// Name of the row variable.
    pub row_label: String,
    /// Name of the column variable.
    pub col_label: String,
    /// Row names, top to bottom.
    pub rows: Vec<String>,
    /// Column names, left to right.
    pub cols: Vec<String>,
    /// `values[row][col]`, mapped to colour between `range.0` and `range.1`.
    pub values: Vec<Vec<f64>>,
    /// Text per cell.
    pub text: Vec<Vec<String>>,
    /// Colour scale range.
    pub range: (f64, f64),
}

/// White-to-blue scale for `t` in [0, 1].
fn scale_colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(lerp(247.0, 8.0), lerp(251.0, 69.0), lerp(255.0, 148.0))
}

/// Draws a heat map onto `area`.
pub fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &HeatMap,
) -> Result<(), ReportError> {
    let nr = map.rows.len();
    let nc = map.cols.len();
    let rows = map.rows.clone();
    let cols = map.cols.clone();
    let mut chart = ChartBuilder::on(area)
        .caption(&map.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..nc as f64, 0f64..nr as f64)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&map.col_label)
        .y_desc(&map.row_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .x_labels(nc * 2 + 1)
        .y_labels(nr * 2 + 1)
        .x_label_formatter(&|x| label_at(&cols, *x))
        .y_label_formatter(&|y| label_at_rev(&rows, *y))
        .draw()
        .map_err(plot_err)?;
    let (lo, hi) = map.range;
    for r in 0..nr {
        for c in 0..nc {
            let v = map.values[r][c];
            let t = if hi > lo { (v - lo) / (hi - lo) } else { 1.0 };
            let y_top = (nr - r) as f64;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(c as f64, y_top - 1.0), (c as f64 + 1.0, y_top)],
                    scale_colour(t).filled(),
                )))
                .map_err(plot_err)?;
            let ink = if t > 0.55 { WHITE } else { BLACK };
            let text = map.text[r][c].clone();
            let style = ("sans-serif", 17).into_font().color(&ink).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (c as f64 + 0.5, y_top - 0.5),
                    style,
                )))
                .map_err(plot_err)?;
        }
    }
    Ok(())
}

/// Label for a tick at `x` when cells are centred on `i + 0.5`.
fn label_at(names: &[String], x: f64) -> String {
    let i = x - 0.5;
    if (i - i.round()).abs() < 1e-6 && i >= -1e-6 {
        names.get(i.round() as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

/// Same as [`label_at`] with row 0 at the top.
fn label_at_rev(names: &[String], y: f64) -> String {
    let i = y - 0.5;
    if (i - i.round()).abs() < 1e-6 && i >= -1e-6 {
        let idx = i.round() as usize;
        if idx < names.len() {
            names[names.len() - 1 - idx].clone()
        } else {
            String::new()
        }
    } else {
        String::new()
    }
}

/// Writes several heat maps side by side.
pub fn write_heatmaps(
    path: &Path,
    panel_size: (u32, u32),
    maps: &[HeatMap],
) -> Result<(), ReportError> {
    let size = (panel_size.0 * maps.len() as u32, panel_size.1);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    for (area, map) in root.split_evenly((1, maps.len())).iter().zip(maps) {
        draw_heatmap(area, map)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
