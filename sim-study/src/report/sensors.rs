//! The figures of `sim-publisher sensors`: accuracy and localization error against the number
//! and kind of sensors at two sensor floors, and the best placements of 2 and 4 sensors on the
//! body with the candidate grid they were chosen from.

use std::path::Path;

use plotters::prelude::{RGBColor, SeriesLabelPosition};

use super::array::ArrayFigure;
use super::error::{ReportError, pipe};
use super::palette::{HIGHLIGHT, OTHER};
use super::plot::{Mark, Series, XyPlot, write_grid};
use crate::sensors::pool::Pool;
use crate::sensors::score::Score;
use crate::sensors::study::{Row, Study};
use sim_physics::array::{ArrayModel, Geometry};
use sim_physics::signal::SensorConfig;

const POOR: RGBColor = RGBColor(0, 90, 200);
const SECOND: RGBColor = RGBColor(0, 150, 60);

/// Writes both figures into `dir`.
pub fn figures(dir: &Path, study: &Study, pool: &Pool) -> Result<Vec<ArrayFigure>, ReportError> {
    Ok(vec![
        count_figure(dir, study)?,
        placement_figure(dir, study, pool)?,
    ])
}

fn points(rows: &[&Row], floor: usize, value: fn(&Score) -> f64) -> Vec<(f64, f64)> {
    rows.iter()
        .map(|r| (r.config.channels.len() as f64, value(&r.test[floor])))
        .filter(|(_, y)| y.is_finite())
        .collect()
}

fn count_figure(dir: &Path, study: &Study) -> Result<ArrayFigure, ReportError> {
    let group = |g: &str| -> Vec<&Row> { study.rows.iter().filter(|r| r.group == g).collect() };
    let (count, kind, placed) = (group("number"), group("kind"), group("placement"));
    let panel = |title: &str, y_label: &str, value: fn(&Score) -> f64, percent: bool| {
        let mut series = Vec::new();
        for (floor, colour, name) in [(0, HIGHLIGHT, "10-40 dB"), (1, POOR, "0-10 dB")] {
            series.push(
                Series::line(
                    format!("lateral-line subsets, {name}"),
                    colour,
                    points(&count, floor, value),
                )
                .with_mark(Mark::Line(2)),
            );
            series.push(Series::dots("", colour, 4, points(&count, floor, value)));
            series.push(
                Series::dots(
                    format!("best of the grid, {name}"),
                    colour,
                    7,
                    points(&placed, floor, value),
                )
                .with_mark(Mark::Ring(7)),
            );
            series.push(
                Series::dots(
                    format!("velocity only (6) / pressure only (4), {name}"),
                    colour,
                    7,
                    points(&kind, floor, value),
                )
                .with_mark(Mark::Cross(7)),
            );
        }
        XyPlot {
            title: title.into(),
            x_label: "sensors (channels)".into(),
            y_label: y_label.into(),
            x_range: Some((0.5, 10.5)),
            // Percentages on their whole scale, with room below the data for the legend.
            y_range: percent.then_some((0.0, 100.0)),
            series,
            legend: percent.then_some(SeriesLabelPosition::LowerRight),
            ..Default::default()
        }
    };
    let mut panels = [
        panel(
            "Regime right (the vote, no unknown)",
            "right of all test wakes (%)",
            |s| 100.0 * s.accuracy(),
            true,
        ),
        panel(
            "Distance h, wakes labelled right",
            "median |h error| (L)",
            |s| s.h_error.0,
            false,
        ),
        panel(
            "Side, wakes labelled right",
            "side right (%)",
            |s| 100.0 * s.side_accuracy(),
            true,
        ),
        panel(
            "Yaw, wakes labelled right",
            "median |yaw error| (deg)",
            |s| s.yaw_error,
            false,
        ),
    ];
    // One legend for the four panels.
    panels[2].legend = None;
    let file = "sensors_count.png";
    write_grid(
        &dir.join(file),
        "How many sensors, which kind, at which floor",
        2,
        2,
        (700, 560),
        &panels,
    )?;
    let [lib, _, test] = study.sizes;
    Ok((
        file.into(),
        "Sensors: how many and which kind".into(),
        format!(
            "Array libraries built from {lib} library wakes for each configuration and scored \
             on {test} test wakes of the array envelope: the kNN vote's label right, and for \
             the wakes labelled right the h, side and yaw errors. Lines: subsets of the \
             default lateral line (1, 2, 4, 8, 10 channels); rings: the best 2 and 4 of the \
             candidate grid (chosen on validation wakes); crosses: the line's velocity \
             channels only (6) and canals only (4). Red: the envelope's sensor floor (SNR \
             10-40 dB against the reference wake), blue: a poor sensor (0-10 dB)."
        ),
    ))
}

fn placement_figure(dir: &Path, study: &Study, pool: &Pool) -> Result<ArrayFigure, ReportError> {
    let model = ArrayModel::new(&SensorConfig::default(), Geometry::paper(), &pool.list)
        .map_err(pipe("the candidate channels"))?;
    let panels = &model.body().geometry().panels;
    let outline: Vec<(f64, f64)> = model
        .body()
        .geometry()
        .nodes
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    let spot = |c: usize| -> Vec<(f64, f64)> {
        let (i, j) = model.channel_panels(c);
        [Some(i), j]
            .into_iter()
            .flatten()
            .filter_map(|p| panels.get(p))
            .map(|p| (p.collocation.re, p.collocation.im))
            .collect()
    };
    let mut plots = Vec::new();
    for (size, colour) in [(2usize, HIGHLIGHT), (4, SECOND)] {
        let Some(step) = study.steps.iter().find(|s| s.subset.len() == size) else {
            continue;
        };
        let mut series = vec![Series::line(
            "NACA 0020",
            RGBColor(0, 0, 0),
            outline.clone(),
        )];
        let (mut stations, mut canals) = (Vec::new(), Vec::new());
        for c in 0..pool.channels.len() {
            let pts = spot(c);
            if pts.len() == 1 {
                stations.extend(pts);
            }
        }
        series.push(Series::dots("candidate stations", OTHER, 3, stations));
        let (mut chosen_u, mut names) = (Vec::new(), Vec::new());
        for &c in &step.subset {
            let pts = spot(c);
            names.push(pool.list.names[c].clone());
            if pts.len() == 2 {
                canals.extend(pts);
            } else {
                chosen_u.extend(pts);
            }
        }
        series.push(Series::dots("chosen velocity sensors", colour, 8, chosen_u));
        series.push(
            Series::line("chosen canals (pore to pore)", colour, canals)
                .with_mark(Mark::Segments(4)),
        );
        plots.push(XyPlot {
            title: format!(
                "best {size}: {} (validation: {:.1}% right)",
                names.join(", "),
                100.0 * step.validation.accuracy()
            ),
            x_label: "x / c".into(),
            y_label: "y / c".into(),
            x_range: Some((-0.05, 1.05)),
            y_range: Some((-0.3, 0.3)),
            series,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        });
    }
    let file = "sensors_placement.png";
    write_grid(
        &dir.join(file),
        "Where: the best 2 and 4 sensors of the candidate grid",
        plots.len().max(1),
        1,
        (1100, 420),
        &plots,
    )?;
    Ok((
        file.into(),
        "Sensors: where".into(),
        format!(
            "The candidates: velocity stations at x/c = 0.1 ... 0.9 and canals 0.3 c long on \
             both flanks ({} channels; grey dots: the stations). The best pair is the best of \
             every pair, the best 4 adds two more greedily; each is scored by the vote's \
             accuracy on validation wakes (ties: the smaller h error).",
            pool.channels.len()
        ),
    ))
}
