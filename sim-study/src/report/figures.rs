//! The individual figures. Each function writes one PNG and returns its caption.

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

use classifier_core::WakeLabel;
use classifier_core::config::{F_MAX, WINDOW_LEN};
use classifier_core::features::{Extraction, FeatureSet};
use classifier_core::spectrum::{Spectrum, Taper};
use plotters::prelude::{RGBColor, SeriesLabelPosition};

use super::contour::level_segments;
use super::error::ReportError;
use super::palette::{CONTOUR, HIGHLIGHT, OTHER, SEPARATRIX, regime_colour};
use super::plot::{HeatMap, Mark, Note, Series, XyPlot, write_grid, write_heatmaps, write_single};
use crate::evaluation::confusion::ConfusionMatrix;
use crate::evaluation::model::Evaluation;
use crate::samples::sample::{Sample, to_window};
use crate::statistics::Pct;
use sim_physics::signal::Signal;
use sim_physics::wake::WakeSpec;
use sim_physics::wake::pair::GAMMA_RATIO;
use sim_physics::wake::regime::{
    CriticalKind, Regime, RegimeClassifier, reduced_hamiltonian, singular_points,
};

/// Colour of a 2P regime (`Other` grey).
pub fn regime_of_colour(regime: Regime) -> RGBColor {
    regime.to_label().map(regime_colour).unwrap_or(OTHER)
}

/// A lighter (t > 0) or darker (t < 0) shade of a colour.
pub fn shade(c: RGBColor, t: f64) -> RGBColor {
    let f = |v: u8| {
        let v = v as f64;
        (if t >= 0.0 {
            v + (255.0 - v) * t
        } else {
            v * (1.0 + t)
        })
        .round()
        .clamp(0.0, 255.0) as u8
    };
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// Phase-portrait panel of H(X, Y) at impulse `p`: level curves, separatrices (black), singular
/// points, and `dots` coloured by regime. `highlight` is drawn on top as crosses.
pub fn phase_panel(
    p: f64,
    dots: &[(f64, f64, RGBColor)],
    highlight: &[(f64, f64, RGBColor)],
    title: String,
    legend: bool,
) -> Result<XyPlot, ReportError> {
    let grid = HamiltonianGrid::new(GAMMA_RATIO, p);
    let classifier =
        RegimeClassifier::new(GAMMA_RATIO, p).map_err(super::error::pipe("critical points"))?;
    let critical = CriticalMarks::new(&grid, &classifier);
    let mut series = vec![
        Series {
            name: "level curves of H".into(),
            colour: CONTOUR,
            mark: Mark::Segments(1),
            points: grid.quantile_contours(),
        },
        Series {
            name: "separatrices".into(),
            colour: SEPARATRIX,
            mark: Mark::Segments(2),
            points: critical.separatrices,
        },
    ];
    series.extend(regime_dots(dots));
    series.push(Series {
        name: "saddles".into(),
        colour: SEPARATRIX,
        mark: Mark::Ring(5),
        points: critical.saddles,
    });
    if !critical.centres.is_empty() {
        series.push(Series {
            name: "centre".into(),
            colour: SEPARATRIX,
            mark: Mark::Dot(5),
            points: critical.centres,
        });
    }
    series.push(Series {
        name: "singular points".into(),
        colour: SEPARATRIX,
        mark: Mark::Cross(4),
        points: visible_singular_points(GAMMA_RATIO, p),
    });
    series.extend(highlight.iter().map(|&(x, y, c)| Series {
        name: String::new(),
        colour: c,
        mark: Mark::Cross(9),
        points: vec![(x, y)],
    }));
    Ok(XyPlot {
        title,
        x_label: "X = pi Re(z1 - z2)/L (rad)".into(),
        y_label: "Y = pi Im(z1 - z2)/L".into(),
        x_range: Some((-FRAC_PI_2, FRAC_PI_2)),
        y_range: Some((-6.0, 6.0)),
        series,
        notes: vec![],
        legend: legend.then_some(SeriesLabelPosition::LowerRight),
    })
}

/// The reduced Hamiltonian sampled on the panel's (X, Y) grid.
struct HamiltonianGrid {
    xs: Vec<f64>,
    ys: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl HamiltonianGrid {
    fn new(gamma: f64, p: f64) -> Self {
        let n = 241;
        let xs: Vec<f64> = (0..n)
            .map(|i| -FRAC_PI_2 + PI * i as f64 / (n - 1) as f64)
            .collect();
        let ys: Vec<f64> = (0..n)
            .map(|j| -6.0 + 12.0 * j as f64 / (n - 1) as f64)
            .collect();
        let values = ys
            .iter()
            .map(|&y| {
                xs.iter()
                    .map(|&x| reduced_hamiltonian(x, y, gamma, p))
                    .collect()
            })
            .collect();
        HamiltonianGrid { xs, ys, values }
    }

    fn level(&self, h: f64) -> Vec<(f64, f64)> {
        level_segments(&self.xs, &self.ys, &self.values, h)
    }

    /// Level curves at evenly spaced quantiles of H: H is logarithmic near the singular points,
    /// so equal steps in H would crowd there and leave the rest of the plane empty.
    fn quantile_contours(&self) -> Vec<(f64, f64)> {
        let mut sorted: Vec<f64> = self
            .values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        sorted.sort_by(f64::total_cmp);
        let mut contour = Vec::new();
        for q in 1..28 {
            contour.extend(self.level(sorted[(sorted.len() - 1) * q / 28]));
        }
        contour
    }
}

/// Separatrices (the level curves through the saddles), saddles and centres inside the panel.
struct CriticalMarks {
    separatrices: Vec<(f64, f64)>,
    saddles: Vec<(f64, f64)>,
    centres: Vec<(f64, f64)>,
}

impl CriticalMarks {
    fn new(grid: &HamiltonianGrid, classifier: &RegimeClassifier) -> Self {
        let mut marks = CriticalMarks {
            separatrices: Vec::new(),
            saddles: Vec::new(),
            centres: Vec::new(),
        };
        for c in classifier.critical_points() {
            if c.y.abs() > 6.5 {
                continue;
            }
            match c.kind {
                CriticalKind::Saddle => {
                    marks.separatrices.extend(grid.level(c.h));
                    marks.saddles.push((c.x, c.y));
                    if c.x > 1.0 {
                        marks.saddles.push((-c.x, c.y)); // the same point seen at X = -pi/2
                    }
                }
                CriticalKind::Centre => marks.centres.push((c.x, c.y)),
            }
        }
        marks
    }
}

/// The singular points inside the panel, the (1,4) point also at its image X -> -X.
fn visible_singular_points(gamma: f64, p: f64) -> Vec<(f64, f64)> {
    let sing = singular_points(gamma, p);
    let mut singular: Vec<(f64, f64)> = sing.iter().copied().filter(|s| s.1.abs() <= 6.0).collect();
    if sing[1].1.abs() <= 6.0 {
        singular.push((-sing[1].0, sing[1].1));
    }
    singular
}

/// One dot series per regime present in `dots` (told apart by their colour).
fn regime_dots(dots: &[(f64, f64, RGBColor)]) -> Vec<Series> {
    let mut series = Vec::new();
    for regime in [Regime::E1, Regime::O1, Regime::O2, Regime::Other] {
        let colour = regime_of_colour(regime);
        let pts: Vec<(f64, f64)> = dots
            .iter()
            .filter(|d| d.2 == colour)
            .map(|d| (d.0, d.1))
            .collect();
        if !pts.is_empty() {
            series.push(Series::dots(regime.name(), colour, 3, pts));
        }
    }
    series
}

/// Random initial separations at impulse `p`, labelled (figure 3's sample dots).
pub fn sample_initial_conditions(
    p: f64,
    count: usize,
    seed: u64,
) -> Result<Vec<(f64, f64, RGBColor)>, ReportError> {
    use rand::{Rng, SeedableRng};
    let classifier =
        RegimeClassifier::new(GAMMA_RATIO, p).map_err(super::error::pipe("critical points"))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let points: Vec<(f64, f64)> = (0..count)
        .map(|_| {
            (
                rng.random_range(-FRAC_PI_2..FRAC_PI_2),
                rng.random_range(-6.0..6.0),
            )
        })
        .collect();
    use rayon::prelude::*;
    Ok(points
        .par_iter()
        .map(|&(x, y)| (x, y, regime_of_colour(classifier.classify(x, y).regime)))
        .collect())
}

/// Figure 3(a): phase portraits at the given impulses.
pub fn phase_portraits(path: &Path, impulses: &[f64]) -> Result<String, ReportError> {
    let mut panels = Vec::new();
    for (i, &p) in impulses.iter().enumerate() {
        let dots = sample_initial_conditions(p, 400, 11 + i as u64)?;
        panels.push(phase_panel(
            p,
            &dots,
            &[],
            format!("gamma = 3/7, P = {p}"),
            true,
        )?);
    }
    write_grid(
        path,
        "Level curves of H(X, Y) and the regimes of sample initial separations",
        1,
        panels.len(),
        (820, 760),
        &panels,
    )?;
    Ok("Phase portraits of the reduced Hamiltonian H(X, Y) (conventions §6, gamma = 3/7) at P = -0.55 and -0.803 \
        (paper figure 3a): grey level curves, black separatrices (level sets through the saddles, rings), \
        small black crosses at the singular points where vortices 1-2 (X = 0) and 1-4 (X = +-pi/2) meet; \
        400 random initial separations coloured by their regime (grey: other)."
        .into())
}

/// One regime's example for [`trajectories`]: label, description, one path per vortex, and the
/// vortices' circulations.
pub type TrajectoryRun = (WakeLabel, String, Vec<Vec<(f64, f64)>>, Vec<f64>);

/// Figure 3(b-d): physical-space paths of the vortices, one panel per regime, in the frame
/// moving with the free stream (x - U t), so orbits and exchanges show as in the paper.
pub fn trajectories(path: &Path, runs: &[TrajectoryRun]) -> Result<String, ReportError> {
    let mut panels = Vec::new();
    for (label, desc, paths, strengths) in runs {
        let colour = regime_colour(*label);
        let mut series = Vec::new();
        for (v, pts) in paths.iter().enumerate() {
            let c = if strengths.get(v).copied().unwrap_or(0.0) >= 0.0 {
                colour
            } else {
                shade(colour, -0.45)
            };
            series.push(Series::line(String::new(), c, pts.clone()).with_mark(Mark::Line(2)));
            if let Some(&start) = pts.first() {
                series.push(Series::dots(String::new(), SEPARATRIX, 4, vec![start]));
            }
        }
        panels.push(XyPlot {
            title: format!("{label}: {desc}"),
            x_label: if matches!(label, WakeLabel::Vk | WakeLabel::Rvk) {
                "x - U t (chords; frame of the free stream)".into()
            } else {
                "x - x_centroid (chords; frame of the strip's centroid)".into()
            },
            y_label: "y (chords)".into(),
            series,
            ..Default::default()
        });
    }
    let cols = 3;
    let rows = panels.len().div_ceil(cols);
    write_grid(
        path,
        "Vortex trajectories per regime (light: positive circulation, dark: negative; dot: start)",
        rows,
        cols,
        (620, 460),
        &panels,
    )?;
    Ok("Physical-space paths of the strip's vortices over one observation window (paper figure 3b-d; 2P at P = -0.55). \
        2S streets, in the frame of the free stream, translate rigidly: vK drifts upstream, rvK downstream. \
        2P wakes, in the frame of the strip's centroid: in E1 the two rows slide past each other and partners change; \
        in O1 each vortex orbits an opposite-signed partner of the other row; in O2 the like-signed pair (1, 2) orbits itself."
        .into())
}

/// Spectrum amplitudes in the fit band as `(f, A)`.
pub fn band_points(window: &[f32; WINDOW_LEN]) -> Result<Vec<(f64, f64)>, ReportError> {
    let spectrum =
        Spectrum::compute(window, Taper::Rectangular).map_err(super::error::pipe("spectrum"))?;
    let amps = spectrum.amplitudes();
    Ok((1..amps.len())
        .map(|k| (spectrum.frequency(k) as f64, amps[k] as f64))
        .take_while(|p| p.0 <= F_MAX as f64 + 1e-6)
        .collect())
}

/// Figure 5: U'(t) per regime.
pub fn signals(
    path: &Path,
    examples: &[(WakeLabel, String, Signal)],
) -> Result<String, ReportError> {
    let panels: Vec<XyPlot> = examples
        .iter()
        .map(|(label, desc, sig)| XyPlot {
            title: format!("{label}: {desc}"),
            x_label: "t (c / U)".into(),
            y_label: "U' (U)".into(),
            series: vec![Series::line(
                String::new(),
                regime_colour(*label),
                sig.samples
                    .iter()
                    .enumerate()
                    .take(1500)
                    .map(|(i, &u)| (i as f64 * sig.dt, u))
                    .collect(),
            )],
            ..Default::default()
        })
        .collect();
    write_grid(
        path,
        "Sensor signal U'(t) at x/c = 0.5, wake side (first 15 of the 40.96 time units of a window)",
        2,
        3,
        (620, 420),
        &panels,
    )?;
    Ok("Sensor signals U'(t) (paper figure 5): vK and rvK with |Gamma| = 0.4; E1, O1, O2 at gamma = 3/7, \
        P = -0.803, on the paper's level H = 0.13 for O2; the paper's E1 (H = -0.2) and O1 (H = 0.4) levels carry no curve \
        of that regime in conventions §6's normalisation of H, so typical members are shown (their H in the titles). \
        U' is the wake-induced tangential velocity on the skin at mid-chord, in units of the free stream. \
        vK has sharp positive peaks, rvK sharp negative ones: the skewness sign rule."
        .into())
}

/// Figure 6: single-sided amplitude spectra per regime.
pub fn spectra(
    path: &Path,
    examples: &[(WakeLabel, String, Signal)],
) -> Result<String, ReportError> {
    let mut panels = Vec::new();
    for (label, desc, sig) in examples {
        let window = to_window(&sig.samples).map_err(super::error::pipe("window"))?;
        panels.push(XyPlot {
            title: format!("{label}: {desc}"),
            x_label: "f (U / c)".into(),
            y_label: "amplitude 2|X_k|/N (U)".into(),
            x_range: Some((0.0, F_MAX as f64)),
            series: vec![Series::line(
                String::new(),
                regime_colour(*label),
                band_points(&window)?,
            )],
            ..Default::default()
        });
    }
    write_grid(
        path,
        "Amplitude spectra of the signals of figure 5, 0 < f <= 5",
        2,
        3,
        (620, 420),
        &panels,
    )?;
    Ok("Single-sided amplitude spectra (paper figure 6) of the signals above, over the fit band 0 < f <= 5. \
        Every wake shows a dominant line near the passing frequency with harmonics; 2S lines are clean, 2P lines \
        carry sidebands from the relative motion of the pairs. vK and rvK differ in frequency here \
        (the street drifts up- or downstream, so it passes the body at U -+ drift)."
        .into())
}

/// Figure 8: a spectrum with its Gaussian fit.
pub fn gaussian_fit(
    path: &Path,
    label: WakeLabel,
    signal: &Signal,
    extraction: &Extraction,
) -> Result<String, ReportError> {
    let window = to_window(&signal.samples).map_err(super::error::pipe("window"))?;
    let points = band_points(&window)?;
    let fit = extraction.fit;
    let curve: Vec<(f64, f64)> = (0..=500)
        .map(|i| {
            let f = F_MAX as f64 * i as f64 / 500.0;
            (f, fit.eval(f as f32) as f64)
        })
        .collect();
    let ymax = points.iter().map(|p| p.1).fold(0.0, f64::max) * 1.1;
    let plot = XyPlot {
        title: format!("{label} spectrum and its Gaussian fit"),
        x_label: "f (U / c)".into(),
        y_label: "amplitude (U)".into(),
        x_range: Some((0.0, F_MAX as f64)),
        y_range: Some((0.0, ymax)),
        series: vec![
            Series::line(format!("{label} spectrum"), regime_colour(label), points),
            Series::line("fit a exp(-(f - mu)^2 / (2 sigma^2))", HIGHLIGHT, curve)
                .with_mark(Mark::Line(3)),
        ],
        notes: vec![Note {
            at: (0.55 * F_MAX as f64, 0.6 * ymax),
            text: format!(
                "mu = {:.3}, a = {:.4}, sigma = {:.3}",
                fit.mu, fit.a, fit.sigma
            ),
            colour: HIGHLIGHT,
        }],
        legend: Some(SeriesLabelPosition::UpperRight),
    };
    write_single(path, &plot)?;
    Ok(format!(
        "Gaussian fit to the {label} spectrum (paper figure 8): V = (mu, a, sigma) = ({:.3}, {:.4}, {:.3}) is the \
         paper-mode feature vector.",
        fit.mu, fit.a, fit.sigma
    ))
}

fn paper_point(s: &Sample, x: usize, y: usize) -> Option<(f64, f64)> {
    let ex = s.extraction.as_ref().ok()?;
    let v = ex.features.as_slice();
    let get = |j: usize| {
        if j == 1 {
            (v[1] as f64).log10()
        } else {
            v[j] as f64
        }
    };
    Some((get(x), get(y)))
}

const AXIS: [&str; 3] = ["mu (U / c)", "log10 a (a in U)", "sigma (U / c)"];

fn library_panel(
    library: &[Sample],
    x: usize,
    y: usize,
    labels: &[WakeLabel],
    title: &str,
) -> XyPlot {
    let series = labels
        .iter()
        .map(|&l| {
            Series::dots(
                l.name(),
                regime_colour(l),
                4,
                library
                    .iter()
                    .filter(|s| s.label == l)
                    .filter_map(|s| paper_point(s, x, y))
                    .collect(),
            )
        })
        .collect();
    XyPlot {
        title: title.into(),
        x_label: AXIS[x].into(),
        y_label: AXIS[y].into(),
        series,
        legend: Some(SeriesLabelPosition::UpperRight),
        ..Default::default()
    }
}

/// Figure 9: the paper-mode library in feature projections.
pub fn library(path: &Path, library: &[Sample]) -> Result<String, ReportError> {
    let all = WakeLabel::ALL;
    let two_p = [WakeLabel::E1, WakeLabel::O1, WakeLabel::O2];
    let two_s = [WakeLabel::Vk, WakeLabel::Rvk];
    let panels = vec![
        library_panel(library, 0, 1, &all, "full library: mu vs log10 a"),
        library_panel(library, 0, 2, &all, "full library: mu vs sigma"),
        library_panel(library, 0, 1, &two_p, "2P cluster: mu vs log10 a"),
        library_panel(library, 1, 2, &two_s, "2S cluster: log10 a vs sigma"),
    ];
    write_grid(
        path,
        &format!(
            "Paper-mode library, {} entries (equal per regime)",
            library.len()
        ),
        2,
        2,
        (720, 540),
        &panels,
    )?;
    Ok(format!(
        "The paper-mode library ({} entries, paper figure 9) in projections of V = (mu, a, sigma); a on a log scale as in the paper. \
         2S entries are narrow lines (small sigma) at mu = U -+ drift: vK and rvK form two tight clusters. \
         O1 has small amplitudes and a wide spread of mu; E1 and O2 overlap each other (and the vK cluster) \
         in (mu, a, sigma): that overlap is most of paper mode's error.",
        library.len()
    ))
}

/// The enhanced library in two projections of its most informative features.
pub fn enhanced_library(path: &Path, library: &[Sample]) -> Result<String, ReportError> {
    use classifier_core::features::enhanced::NAMES;
    let index = |name: &str| NAMES.iter().position(|n| *n == name);
    let (Some(skew), Some(crest), Some(ln_std), Some(bw)) = (
        index("abs_skewness"),
        index("crest_neg"),
        index("ln_std"),
        index("bandwidth"),
    ) else {
        return Err(ReportError::Pipeline {
            what: "the enhanced feature plot (the set no longer has its features)".into(),
            source: None,
        });
    };
    let panel = |x: usize, y: usize, x_label: &str, y_label: &str| XyPlot {
        title: format!("{} vs {}", NAMES[x], NAMES[y]),
        x_label: x_label.into(),
        y_label: y_label.into(),
        series: WakeLabel::ALL
            .iter()
            .map(|&l| {
                Series::dots(
                    l.name(),
                    regime_colour(l),
                    3,
                    library
                        .iter()
                        .filter(|s| s.label == l)
                        .filter_map(|s| s.extraction.as_ref().ok())
                        .map(|e| {
                            let v = e.features.as_slice();
                            (v[x] as f64, v[y] as f64)
                        })
                        .collect(),
                )
            })
            .collect(),
        legend: Some(SeriesLabelPosition::UpperRight),
        ..Default::default()
    };
    let panels = vec![
        panel(
            skew,
            crest,
            "|skewness of U'| (-)",
            "(mean - min U') / std (-)",
        ),
        panel(
            bw,
            ln_std,
            "spectral bandwidth (U / c)",
            "ln std U' (U' in U)",
        ),
    ];
    write_grid(
        path,
        &format!(
            "Enhanced library, {} entries: raw features before standardization",
            library.len()
        ),
        1,
        2,
        (760, 600),
        &panels,
    )?;
    Ok(format!(
        "The enhanced-mode library ({} entries) in two projections of its features. The shape of U' \
         (skewness and the depth of its troughs) separates the 2P regimes that overlap in (mu, a, sigma).",
        library.len()
    ))
}

/// Figure 10: one kNN query with its k nearest neighbours.
pub fn knn_example(
    path: &Path,
    library: &[Sample],
    query: (f64, f64),
    neighbours: &[(f64, f64)],
    title: &str,
) -> Result<String, ReportError> {
    let two_p = [WakeLabel::E1, WakeLabel::O1, WakeLabel::O2];
    let mut plot = library_panel(library, 0, 2, &two_p, title);
    plot.series.push(Series {
        name: format!("{} nearest", neighbours.len()),
        colour: HIGHLIGHT,
        mark: Mark::Ring(9),
        points: neighbours.to_vec(),
    });
    plot.series.push(Series {
        name: "test wake".into(),
        colour: SEPARATRIX,
        mark: Mark::Cross(9),
        points: vec![query],
    });
    write_single(path, &plot)?;
    Ok(format!(
        "{title} (paper figure 10), shown in the (mu, sigma) projection of the 2P part of the library; \
        the distance is Euclidean in raw (mu, a, sigma) and the plot shows two of the three coordinates, \
        so a circled neighbour can look farther than an uncircled entry."
    ))
}

fn table_map(eval: &Evaluation, title: &str) -> HeatMap {
    let t = &eval.table;
    let ns = t.sizes.len();
    let values: Vec<Vec<f64>> = (0..t.ks.len())
        .map(|i| (0..ns).map(|j| t.cells[i * ns + j].accuracy).collect())
        .collect();
    let text = (0..t.ks.len())
        .map(|i| {
            (0..ns)
                .map(|j| {
                    let c = &t.cells[i * ns + j];
                    format!(
                        "{:.1} [{:.0},{:.0}]",
                        Pct(c.accuracy),
                        Pct(c.ci95.lo),
                        Pct(c.ci95.hi)
                    )
                })
                .collect()
        })
        .collect();
    HeatMap {
        title: title.into(),
        row_label: "k (nearest neighbours)".into(),
        col_label: "library size (entries, all regimes)".into(),
        rows: t.ks.iter().map(|k| k.to_string()).collect(),
        cols: t.sizes.iter().map(|s| s.to_string()).collect(),
        values,
        text,
        range: (0.6, 1.0),
    }
}

/// Figure 12: accuracy heat maps of both modes.
pub fn accuracy(path: &Path, evals: &[(&str, &Evaluation)]) -> Result<String, ReportError> {
    let maps: Vec<HeatMap> = evals
        .iter()
        .map(|(name, e)| {
            table_map(
                e,
                &format!("{name}: accuracy % [95% CI], {} test wakes", e.config.tests),
            )
        })
        .collect();
    write_heatmaps(path, (900, 560), &maps)?;
    Ok(format!(
        "Accuracy over k and library size (paper figure 12) with Wilson 95% intervals: {}; each on test wakes of \
         its own library's envelope, from a different seed than every library.",
        describe_evaluations(evals)
    ))
}

fn confusion_map(m: &ConfusionMatrix, title: &str) -> HeatMap {
    let labels: Vec<String> = WakeLabel::ALL
        .iter()
        .map(|l| l.name().to_string())
        .collect();
    let values = WakeLabel::ALL
        .iter()
        .map(|&t| {
            WakeLabel::ALL
                .iter()
                .map(|&p| m.get(t, p) as f64 / m.row_total(t).max(1) as f64)
                .collect()
        })
        .collect();
    let text = WakeLabel::ALL
        .iter()
        .map(|&t| {
            WakeLabel::ALL
                .iter()
                .map(|&p| m.get(t, p).to_string())
                .collect()
        })
        .collect();
    HeatMap {
        title: title.into(),
        row_label: "true regime".into(),
        col_label: "predicted regime".into(),
        rows: labels.clone(),
        cols: labels,
        values,
        text,
        range: (0.0, 1.0),
    }
}

/// Confusion matrices at the default setting.
pub fn confusion(path: &Path, evals: &[(&str, &Evaluation)]) -> Result<String, ReportError> {
    let maps: Vec<HeatMap> = evals
        .iter()
        .map(|(name, e)| {
            confusion_map(
                &e.confusion,
                &format!(
                    "{name}: k = {}, {} entries",
                    e.config.default_k, e.config.default_size
                ),
            )
        })
        .collect();
    write_heatmaps(path, (700, 600), &maps)?;
    Ok(format!(
        "Confusion matrices at the default setting, {} (counts; colour = fraction of the true regime's test wakes).",
        describe_evaluations(evals)
    ))
}

/// "paper mode (protocol test wakes), field library (field test wakes)".
fn describe_evaluations(evals: &[(&str, &Evaluation)]) -> String {
    evals
        .iter()
        .map(|(name, e)| format!("{name} ({} test wakes)", e.config.test_envelope.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Figure 7: E1 and O1 at three sensor locations.
pub fn sensor_locations(
    path: &Path,
    runs: &[(WakeLabel, f64, Signal, Extraction)],
) -> Result<String, ReportError> {
    let mut panels = Vec::new();
    for label in [WakeLabel::E1, WakeLabel::O1] {
        let mine: Vec<_> = runs.iter().filter(|r| r.0 == label).collect();
        let n = mine.len().max(1) as f64;
        let colour_of = |i: usize| shade(regime_colour(label), -0.55 + 0.9 * i as f64 / n);
        let time = mine
            .iter()
            .enumerate()
            .map(|(i, (_, x, sig, _))| {
                Series::line(
                    format!("x/c = {x}"),
                    colour_of(i),
                    sig.samples
                        .iter()
                        .enumerate()
                        .take(1500)
                        .map(|(k, &u)| (k as f64 * sig.dt, u))
                        .collect(),
                )
            })
            .collect();
        panels.push(XyPlot {
            title: format!("{label}: U'(t) at three sensor locations (first 15 time units)"),
            x_label: "t (c / U)".into(),
            y_label: "U' (U)".into(),
            series: time,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        });
        let mut spec_series = Vec::new();
        for (i, (_, x, sig, ex)) in mine.iter().enumerate() {
            let window = to_window(&sig.samples).map_err(super::error::pipe("window"))?;
            let f = ex.fit;
            spec_series.push(Series::line(
                format!(
                    "x/c = {x}: mu {:.2}, a {:.4}, sigma {:.2}",
                    f.mu, f.a, f.sigma
                ),
                colour_of(i),
                band_points(&window)?,
            ));
        }
        panels.push(XyPlot {
            title: format!("{label}: spectra and features (mu, a, sigma)"),
            x_label: "f (U / c)".into(),
            y_label: "amplitude (U)".into(),
            x_range: Some((0.0, F_MAX as f64)),
            series: spec_series,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        });
    }
    write_grid(
        path,
        "Sensor location: leading edge (x/c = 0), maximum thickness (0.2), mid-chord (0.5)",
        2,
        2,
        (760, 480),
        &panels,
    )?;
    Ok("E1 and O1 signals and spectra at x/c = 0, 0.2 and 0.5 on the wake side (paper figure 7), same wakes as figure 5. \
        The shapes, mu and sigma agree; the amplitude a differs by up to ~40% between locations."
        .into())
}

/// Limits of the enhanced classifier: accuracy vs distance from the separatrix, and the
/// misclassified test wakes on the phase portraits of their impulse.
pub fn separatrix_study(
    path_bins: &Path,
    path_phase: &Path,
    evals: &[(&str, &Evaluation)],
    tests: &[Sample],
) -> Result<(String, String), ReportError> {
    separatrix_bins(path_bins, evals)?;
    // Misclassified 2P tests of the last evaluation (enhanced), on their own phase portrait.
    let Some((name, e)) = evals.last() else {
        return Err(ReportError::Pipeline {
            what: "the accuracy figure (no evaluation)".into(),
            source: None,
        });
    };
    misclassified_portraits(path_phase, name, e, tests)?;
    Ok((
        "Accuracy on 2P test wakes against the distance of their H from the nearest saddle level (log scale): \
         wakes whose level curve runs close to a separatrix are the ones the classifier gets wrong."
            .into(),
        format!(
            "Where the {name} classifier fails: every 2P test wake on the phase portrait of its impulse P (dots coloured by the true regime), \
             misclassified ones as crosses in the colour of the predicted regime. Most sit on or next to the separatrices (black)."
        ),
    ))
}

/// Accuracy per |H - H_saddle| bin, one line with Wilson bars per evaluation.
fn separatrix_bins(path: &Path, evals: &[(&str, &Evaluation)]) -> Result<(), ReportError> {
    let mut series = Vec::new();
    for (i, (name, e)) in evals.iter().enumerate() {
        let colour = if i == 0 { SEPARATRIX } else { HIGHLIGHT };
        series.extend(separatrix_series(name, e, colour));
    }
    let plot = XyPlot {
        title: "2P test wakes: accuracy vs distance of H from the nearest separatrix level".into(),
        x_label: "log10 |H - H_saddle| (H of conventions §6, S = L = 1)".into(),
        y_label: "accuracy (%), Wilson 95% bars".into(),
        y_range: Some((0.0, 102.0)),
        series,
        legend: Some(SeriesLabelPosition::LowerRight),
        ..Default::default()
    };
    write_single(path, &plot)
}

/// One evaluation's separatrix bins as a line, its dots and its interval bars.
fn separatrix_series(name: &str, e: &Evaluation, colour: RGBColor) -> [Series; 3] {
    let mut pts = Vec::new();
    let mut bars = Vec::new();
    for b in e.separatrix.iter().filter(|b| b.total > 0) {
        // Plot at the bin's geometric centre (the first bin starts at 0: use half its top).
        let x = if b.from == 0.0 {
            (b.to / 2.0).log10()
        } else if b.to.is_finite() {
            (b.from * b.to).sqrt().log10()
        } else {
            (b.from * 3.0).log10()
        };
        let acc = 100.0 * b.correct as f64 / b.total as f64;
        pts.push((x, acc));
        bars.push((x, 100.0 * b.ci95.lo));
        bars.push((x, 100.0 * b.ci95.hi));
    }
    [
        Series::line(
            format!(
                "{name} (k = {}, {} entries)",
                e.config.default_k, e.config.default_size
            ),
            colour,
            pts.clone(),
        ),
        Series {
            name: String::new(),
            colour,
            mark: Mark::Dot(5),
            points: pts,
        },
        Series {
            name: String::new(),
            colour,
            mark: Mark::Segments(2),
            points: bars,
        },
    ]
}

/// Every 2P test wake on the phase portrait of its impulse, the misclassified ones as crosses.
fn misclassified_portraits(
    path: &Path,
    name: &str,
    e: &Evaluation,
    tests: &[Sample],
) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    for &p in sim_physics::wake::pair::IMPULSE_SET.iter() {
        let dots: Vec<(f64, f64, RGBColor)> = tests
            .iter()
            .filter_map(|t| match t.spec {
                WakeSpec::TwoP {
                    impulse_p, x0, y0, ..
                } if impulse_p == p => Some((x0, y0, regime_colour(t.label))),
                _ => None,
            })
            .collect();
        let wrong: Vec<(f64, f64, RGBColor)> = e
            .misclassified
            .iter()
            .filter_map(|m| match m.spec {
                WakeSpec::TwoP {
                    impulse_p, x0, y0, ..
                } if impulse_p == p => {
                    Some((x0, y0, m.predicted.map(regime_colour).unwrap_or(SEPARATRIX)))
                }
                _ => None,
            })
            .collect();
        let n_wrong = wrong.len();
        panels.push(phase_panel(
            p,
            &dots,
            &wrong,
            format!("P = {p}: {n_wrong} wrong of {}", dots.len()),
            false,
        )?);
    }
    write_grid(
        path,
        &format!(
            "{name}: 2P test wakes (dots, true regime) and the misclassified ones (crosses, coloured by the predicted regime)"
        ),
        2,
        4,
        (560, 520),
        &panels,
    )
}

/// A library feature set name for captions.
pub fn mode_name(set: FeatureSet) -> &'static str {
    match set {
        FeatureSet::Paper => "paper mode",
        FeatureSet::Enhanced => "enhanced mode",
        FeatureSet::Field => "field mode",
    }
}
