//! The array physics drawn (conventions §10): the body with the default lateral line and yawed
//! wakes' vortex paths, one wake's channels as stacked traces, and channel amplitude against the
//! wake's distance h for velocity and pressure, with the sensor noise floor.

use std::path::Path;

use classifier_core::WakeLabel;
use plotters::prelude::{RGBColor, SeriesLabelPosition};

use super::error::{ReportError, pipe};
use super::examples::example_spec;
use super::palette::{HIGHLIGHT, OTHER, regime_colour};
use super::plot::{Mark, Series, XyPlot, write_grid};
use sim_physics::array::model::std_dev;
use sim_physics::array::{ArrayModel, Channel, ChannelList, Geometry, WakeSide};
use sim_physics::body::Side;
use sim_physics::signal::{SensorConfig, walk_wake};
use sim_physics::wake::WakeSpec;
use sim_physics::wake::street::StreetKind;

/// A figure: file, title, caption.
pub type ArrayFigure = (String, String, String);

/// Writes the three array figures into `dir`.
pub fn figures(dir: &Path) -> Result<Vec<ArrayFigure>, ReportError> {
    let o1 = example_spec(WakeLabel::O1, -0.803, true).ok_or_else(|| ReportError::Pipeline {
        what: "the O1 example of the array figures".into(),
        source: None,
    })?;
    let vk = WakeSpec::two_s(StreetKind::Vk, 0.4, 0.0);
    let cases = [
        (
            "vK above, yaw 15 deg, h = 0.4 L",
            vk,
            Geometry {
                side: WakeSide::Above,
                yaw_deg: 15.0,
            },
            0.4,
            regime_colour(WakeLabel::Vk),
        ),
        (
            "O1 below, yaw -10 deg, h = 0.3 L",
            o1,
            Geometry {
                side: WakeSide::Below,
                yaw_deg: -10.0,
            },
            0.3,
            regime_colour(WakeLabel::O1),
        ),
    ];
    Ok(vec![
        geometry_figure(dir, &cases)?,
        traces_figure(dir, &cases[1])?,
        decay_figure(dir, &o1)?,
    ])
}

type Case<'a> = (&'a str, WakeSpec, Geometry, f64, RGBColor);

/// Body outline, the lateral line's stations and canals.
fn body_series() -> Result<Vec<Series>, ReportError> {
    let config = SensorConfig::default();
    let model = ArrayModel::new(&config, Geometry::paper(), &ChannelList::lateral_line())
        .map_err(pipe("the lateral line"))?;
    let panels = &model.body().geometry().panels;
    let outline: Vec<(f64, f64)> = model
        .body()
        .geometry()
        .nodes
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    let mut series = vec![Series::line("NACA 0020", RGBColor(0, 0, 0), outline)];
    let (mut stations, mut canals) = (Vec::new(), Vec::new());
    for c in 0..model.channels().len() {
        match model.channel_panels(c) {
            (p, None) => stations.push((panels[p].collocation.re, panels[p].collocation.im)),
            (i, Some(j)) => {
                for p in [i, j] {
                    canals.push((panels[p].collocation.re, panels[p].collocation.im));
                }
            }
        }
    }
    series.push(Series::dots("velocity stations", HIGHLIGHT, 5, stations));
    series.push(
        Series::line("canals (pore to pore)", RGBColor(120, 0, 160), canals)
            .with_mark(Mark::Segments(3)),
    );
    Ok(series)
}

/// Body-frame vortex paths of a case over `span` time units, with the strip's images that fall
/// in the drawn box.
fn paths(case: &Case, span: f64) -> Result<Vec<(f64, f64)>, ReportError> {
    let (_, spec, g, h, _) = *case;
    let config = SensorConfig {
        samples: (span / 0.01) as usize,
        ..SensorConfig::default()
    };
    let mut points = Vec::new();
    let step = g.rotation();
    walk_wake(&config, &spec, 0.0, h, false, &mut |v, _| {
        for vortex in v {
            for n in -6..6 {
                let z = g.to_body(vortex.z) - step * (n as f64);
                if (-1.0..2.5).contains(&z.re) && (-1.6..1.6).contains(&z.im) {
                    points.push((z.re, z.im));
                }
            }
        }
    })
    .map_err(pipe("the vortex paths"))?;
    Ok(points)
}

fn geometry_figure(dir: &Path, cases: &[Case]) -> Result<ArrayFigure, ReportError> {
    let mut panels = Vec::new();
    for case in cases {
        let mut series = body_series()?;
        series.push(Series::dots(
            "vortex paths, 3 time units",
            case.4,
            1,
            paths(case, 3.0)?,
        ));
        series
            .push(Series::dots("at t = 0", case.4, 5, paths(case, 0.01)?).with_mark(Mark::Ring(6)));
        panels.push(XyPlot {
            title: case.0.to_string(),
            x_label: "x (c)".into(),
            y_label: "y (c)".into(),
            x_range: Some((-1.0, 2.5)),
            y_range: Some((-1.6, 1.6)),
            series,
            legend: Some(SeriesLabelPosition::LowerRight),
            ..Default::default()
        });
    }
    let file = "array_geometry.png";
    write_grid(
        &dir.join(file),
        "The lateral line and wakes at an angle, on either side",
        1,
        2,
        (700, 640),
        &panels,
    )?;
    Ok((
        file.into(),
        "Body, lateral line and yawed wakes".into(),
        "The NACA 0020 with the default lateral line (velocity stations at x/c = 0.2, 0.5, 0.8 \
         on both flanks, canals between neighbouring stations) and the vortex paths of two wakes \
         over their first 3 time units, periodic images included: a vK street mirrored above \
         and yawed by 15 degrees, an O1 wake below yawed by -10 degrees. The strip, its travel \
         and the freestream rotate together about the mid-chord point."
            .into(),
    ))
}

fn traces_figure(dir: &Path, case: &Case) -> Result<ArrayFigure, ReportError> {
    let (name, spec, g, h, _) = *case;
    let list = ChannelList::lateral_line();
    let model = ArrayModel::new(&SensorConfig::default(), g, &list)
        .map_err(pipe("the lateral line model"))?;
    let signal = model
        .simulate(&spec, 0.0, None, h)
        .map_err(pipe("the lateral line traces"))?;
    let mut series = Vec::new();
    let mut velocity = Vec::new();
    for (c, ch) in signal.channels.iter().enumerate() {
        let scale = ch.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-12);
        let offset = -(c as f64) * 2.2;
        let colour = if list.channels[c].is_pressure() {
            if list.channels[c].side() == Side::Lower {
                RGBColor(120, 0, 160)
            } else {
                RGBColor(190, 140, 220)
            }
        } else if list.channels[c].side() == Side::Lower {
            regime_colour(WakeLabel::Vk)
        } else {
            OTHER
        };
        let pts = ch
            .iter()
            .enumerate()
            .take(2000)
            .map(|(i, x)| (i as f64 * signal.dt, offset + x / scale))
            .collect();
        series.push(Series::line(
            format!("{} (max {scale:.3})", list.names[c]),
            colour,
            pts,
        ));
        if !list.channels[c].is_pressure() {
            velocity.push(scale);
        }
    }
    let panel = XyPlot {
        title: format!("{name}: the 10 channels, each scaled to its maximum"),
        x_label: "t (c / U)".into(),
        y_label: "channel / max, stacked".into(),
        series,
        legend: Some(SeriesLabelPosition::UpperRight),
        ..Default::default()
    };
    let file = "array_traces.png";
    write_grid(&dir.join(file), "", 1, 1, (1200, 900), &[panel])?;
    Ok((
        file.into(),
        "One wake on the lateral line".into(),
        format!(
            "The {name} wake of the geometry figure on the default lateral line, first 20 time \
             units, every channel scaled to its own maximum (legend: the maximum; velocity in U, \
             canal pressure as Cp'). Lower-flank velocity blue, upper-flank grey, canals purple (upper \
             light): \
             the near flank is the strongest, the far flank still sees the wake through the \
             body, and the canals carry the travelling pressure gradient."
        ),
    ))
}

fn decay_figure(dir: &Path, o1: &WakeSpec) -> Result<ArrayFigure, ReportError> {
    let list = ChannelList::of(&[
        Channel::Velocity {
            x: 0.5,
            side: Side::Lower,
        },
        Channel::Pressure {
            x1: 0.2,
            x2: 0.5,
            side: Side::Lower,
        },
    ]);
    let config = SensorConfig::default();
    let model =
        ArrayModel::new(&config, Geometry::paper(), &list).map_err(pipe("the decay model"))?;
    let reference = model.reference_std().map_err(pipe("the noise floor"))?;
    let hs: Vec<f64> = (0..=14).map(|i| 0.1 + 0.1 * i as f64).collect();
    let vk = WakeSpec::two_s(StreetKind::Vk, 0.4, 0.0);
    let mut panels = Vec::new();
    for (c, what) in [
        (0usize, "velocity u:0.5:lower"),
        (1, "canal p:0.2:0.5:lower"),
    ] {
        let mut series = Vec::new();
        for (label, spec, warmup) in [(WakeLabel::Vk, vk, 0.0), (WakeLabel::O1, *o1, 0.0)] {
            let mut pts = Vec::new();
            for &h in &hs {
                let s = model
                    .simulate(&spec, warmup, None, h)
                    .map_err(pipe("the decay study"))?;
                pts.push((h, std_dev(&s.channels[c]).log10()));
            }
            // exp(-2 pi h / L) through the point at h = 1 L (the far field).
            let anchor = pts[9];
            let slope_ref: Vec<(f64, f64)> = hs
                .iter()
                .map(|&h| {
                    let decay = 2.0 * std::f64::consts::PI * (h - anchor.0);
                    (h, anchor.1 - decay / std::f64::consts::LN_10)
                })
                .collect();
            series.push(Series::line(
                format!("{label}"),
                regime_colour(label),
                pts.clone(),
            ));
            series.push(Series::line("", regime_colour(label), slope_ref).with_mark(Mark::Line(1)));
        }
        for snr in [10.0, 40.0] {
            let floor = (reference[c] / 10f64.powf(snr / 20.0)).log10();
            series.push(Series::line(
                format!("noise floor at {snr} dB"),
                OTHER,
                vec![(hs[0], floor), (hs[hs.len() - 1], floor)],
            ));
        }
        panels.push(XyPlot {
            title: format!("{what}: log10 std against h (thin: exp(-2 pi h / L) through h = 1 L)"),
            x_label: "h (L)".into(),
            y_label: "log10 std".into(),
            series,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        });
    }
    let file = "array_decay.png";
    write_grid(
        &dir.join(file),
        "What a far wake leaves above the noise floor",
        1,
        2,
        (700, 520),
        &panels,
    )?;
    Ok((
        file.into(),
        "Channel amplitude against distance".into(),
        "Standard deviation of a velocity channel and a canal channel for the vK street \
         (|Gamma| = 0.4) and the O1 example, below the body without yaw, against the closest-vortex \
         distance h; thin lines: the exp(-2 pi h / L) decay of a street's fundamental through \
         the point at h = 1 L (the near field falls faster); grey: the array envelope's noise \
         floor at 10 and 40 dB. Where a curve crosses the floor is how far a single channel \
         feels that wake."
            .into(),
    ))
}

#[cfg(test)]
mod tests {
    #[test]
    fn array_figures_are_written() {
        let dir = tempfile::tempdir().unwrap();
        let out = std::env::var("ARRAY_FIGURES_DIR")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|_| dir.path().to_path_buf());
        let figures = super::figures(&out).unwrap();
        assert_eq!(figures.len(), 3);
        for (file, _, caption) in figures {
            let meta = std::fs::metadata(out.join(&file)).unwrap();
            assert!(meta.len() > 10_000, "{file}");
            assert!(!caption.is_empty());
        }
    }
}
