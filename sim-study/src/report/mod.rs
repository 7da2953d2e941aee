//! The paper's figures as PNG (plotters), written by `sim-publisher report --out DIR` with a
//! `README.md` that embeds them.

pub mod array;
pub mod array_estimates;
pub mod contour;
pub mod error;
pub mod palette;
pub mod plot;
pub mod sensors;

pub mod examples;
pub mod field_figures;
pub mod figures;

use std::fmt::Write as _;
use std::path::Path;

use classifier_core::WakeLabel;
use classifier_core::features::{FeatureSet, extract};
use classifier_core::knn::nearest;
use classifier_core::library::Table;

pub use error::ReportError;

use error::pipe;

use crate::evaluation::config::EvaluationConfig;
use crate::evaluation::model::Evaluation;
use crate::evaluation::run::evaluate_simulated;
use crate::evaluation::simulate::{Simulated, simulate};
use crate::library::assembly::assemble;
use crate::library::entries::Entries;
use crate::progress::Progress;
use crate::samples::counts::take_per_regime;
use crate::samples::sample::{Sample, to_window};
use indicatif::ProgressBar;
use sim_physics::signal::{SensorConfig, SensorModel, Signal};
use sim_physics::wake::WakeSpec;
use sim_physics::wake::regime::reduced_hamiltonian;

/// What the report evaluates.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// The paper-mode study (figure 12, library figure 9 at its largest size).
    pub paper: EvaluationConfig,
    /// The enhanced-mode study.
    pub enhanced: EvaluationConfig,
    /// The field study (field library on the field envelope, with the SNR sweep and the
    /// rejection study); `None` to skip it.
    pub field: Option<EvaluationConfig>,
    /// Where the stages and the work inside them show progress.
    pub progress: Progress,
}

/// One written figure.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File name inside the report directory.
    pub file: String,
    /// Heading.
    pub title: String,
    /// What it shows.
    pub caption: String,
}

fn describe(spec: &WakeSpec) -> String {
    match *spec {
        WakeSpec::TwoS { gamma_abs, .. } => format!("|Gamma| = {gamma_abs}"),
        WakeSpec::TwoP {
            gamma,
            impulse_p,
            x0,
            y0,
            ..
        } => {
            format!(
                "P = {impulse_p}, H = {:.3}",
                reduced_hamiltonian(x0, y0, gamma, impulse_p)
            )
        }
    }
}

fn example(label: WakeLabel, impulse_p: f64, paper_levels: bool) -> Result<WakeSpec, ReportError> {
    examples::example_spec(label, impulse_p, paper_levels).ok_or_else(|| ReportError::Pipeline {
        what: format!("the {label} example (no initial separation found at P = {impulse_p})"),
        source: None,
    })
}

/// The figures written so far.
#[derive(Default)]
struct Figures(Vec<Figure>);

impl Figures {
    fn add(&mut self, file: &str, title: &str, caption: String) {
        self.0.push(Figure {
            file: file.into(),
            title: title.into(),
            caption,
        });
    }
}

/// The evaluations of one report, with the simulations the figures draw from.
struct Studies {
    paper_sim: Simulated,
    paper: Evaluation,
    enhanced_sim: Simulated,
    enhanced: Evaluation,
    field: Option<Evaluation>,
}

/// Writes every figure, the evaluations as JSON and `README.md` into the existing folder `dir`.
/// The caller stages: `sim-publisher report` passes a staging folder and moves it into place only
/// when this succeeded (`pipeline::output::AtomicDir`), so a failed run leaves a previous
/// report untouched.
pub fn write_report(dir: &Path, options: &ReportOptions) -> Result<Vec<Figure>, ReportError> {
    write_all(dir, options)
}

/// Stages of a report: the example figures, the paper, enhanced and field studies, their
/// figures.
const STAGES: usize = 5;

fn write_all(dir: &Path, options: &ReportOptions) -> Result<Vec<Figure>, ReportError> {
    let model = SensorModel::new(&SensorConfig::default()).map_err(pipe("sensor model"))?;
    let mut figures = Figures::default();
    let stages = options
        .progress
        .stages(STAGES, "example wakes and their figures");
    let caption = figures::phase_portraits(&dir.join("phase_portraits.png"), &[-0.55, -0.803])?;
    figures.add(
        "phase_portraits.png",
        "Phase portraits (paper figure 3a)",
        caption,
    );
    trajectory_figure(dir, &model, &mut figures)?;
    signal_figures(dir, &model, &mut figures)?;
    location_figure(dir, &mut figures)?;
    for (file, title, caption) in array::figures(dir)? {
        figures.add(&file, &title, caption);
    }
    let (file, title, caption) = array_estimates::figure(dir)?;
    figures.add(&file, &title, caption);
    stages.inc(1);
    let studies = run_studies(&model, options, &stages)?;
    if studies.field.is_none() {
        stages.inc(1);
    }
    stages.set_message("figures of the studies");
    write_evaluations(dir, &studies)?;
    library_figures(dir, &studies, options, &mut figures)?;
    knn_figure(dir, &studies, options, &mut figures)?;
    accuracy_figures(dir, &studies, &mut figures)?;
    if let Some(field) = &studies.field {
        field_figures(dir, field, &mut figures)?;
    }
    write_readme(dir, &figures.0, &studies)?;
    stages.finish_and_clear();
    Ok(figures.0)
}

fn trajectory_figure(
    dir: &Path,
    model: &SensorModel,
    figures: &mut Figures,
) -> Result<(), ReportError> {
    let mut runs = Vec::new();
    for label in WakeLabel::ALL {
        let spec = example(label, -0.55, false)?;
        let rec = model
            .simulate_recorded(&spec, 0.0)
            .map_err(pipe("simulating an example"))?;
        let n = rec.trajectory.vortex_count();
        let dt = rec.signal.dt;
        let samples = rec.signal.samples.len();
        let mut paths = vec![Vec::with_capacity(samples); n];
        for i in (0..samples).step_by(2) {
            let at = rec.trajectory.at(i);
            // 2S: the frame of the free stream (the street's drift shows); 2P: the frame of the
            // strip's centroid, so that orbits close and exchanges show as rows sliding past.
            let frame = match spec {
                WakeSpec::TwoS { .. } => i as f64 * dt,
                WakeSpec::TwoP { .. } => at.iter().map(|z| z.re).sum::<f64>() / n.max(1) as f64,
            };
            for (v, z) in at.iter().enumerate() {
                paths[v].push((z.re - frame, z.im));
            }
        }
        runs.push((
            label,
            describe(&spec),
            paths,
            rec.trajectory.strengths.clone(),
        ));
    }
    let caption = figures::trajectories(&dir.join("trajectories.png"), &runs)?;
    figures.add(
        "trajectories.png",
        "Vortex trajectories (paper figure 3b-d)",
        caption,
    );

    Ok(())
}

fn signal_figures(
    dir: &Path,
    model: &SensorModel,
    figures: &mut Figures,
) -> Result<(), ReportError> {
    let mut signal_examples: Vec<(WakeLabel, String, Signal)> = Vec::new();
    for label in WakeLabel::ALL {
        let spec = example(label, examples::SIGNAL_IMPULSE, true)?;
        let sig = model
            .simulate(&spec, 0.0)
            .map_err(pipe("simulating an example"))?;
        signal_examples.push((label, describe(&spec), sig));
    }
    let caption = figures::signals(&dir.join("signals.png"), &signal_examples)?;
    figures.add(
        "signals.png",
        "Sensor signals per regime (paper figure 5)",
        caption,
    );
    let caption = figures::spectra(&dir.join("spectra.png"), &signal_examples)?;
    figures.add(
        "spectra.png",
        "Spectra per regime (paper figure 6)",
        caption,
    );

    let (_, _, e1_signal) = &signal_examples[WakeLabel::E1.to_u8() as usize];
    let window = to_window(&e1_signal.samples).map_err(pipe("window"))?;
    let e1_extraction = extract(&window, FeatureSet::Paper).map_err(pipe("E1 example features"))?;
    let caption = figures::gaussian_fit(
        &dir.join("gaussian_fit.png"),
        WakeLabel::E1,
        e1_signal,
        &e1_extraction,
    )?;
    figures.add("gaussian_fit.png", "Gaussian fit (paper figure 8)", caption);

    Ok(())
}

fn location_figure(dir: &Path, figures: &mut Figures) -> Result<(), ReportError> {
    let mut location_runs = Vec::new();
    for x in [0.0, 0.2, 0.5] {
        let m = SensorModel::new(&SensorConfig {
            sensor_x: x,
            ..SensorConfig::default()
        })
        .map_err(pipe("sensor model"))?;
        for label in [WakeLabel::E1, WakeLabel::O1] {
            let spec = example(label, examples::SIGNAL_IMPULSE, true)?;
            let sig = m
                .simulate(&spec, 0.0)
                .map_err(pipe("simulating an example"))?;
            let w = to_window(&sig.samples).map_err(pipe("window"))?;
            let ex =
                extract(&w, FeatureSet::Paper).map_err(pipe(format!("features at x/c = {x}")))?;
            location_runs.push((label, x, sig, ex));
        }
    }
    let caption = figures::sensor_locations(&dir.join("sensor_locations.png"), &location_runs)?;
    figures.add(
        "sensor_locations.png",
        "Sensor location (paper figure 7)",
        caption,
    );

    Ok(())
}

/// The paper, enhanced and (if asked for) field studies; the simulation is the expensive part,
/// each runs once. Each is a stage of `stages`.
fn run_studies(
    model: &SensorModel,
    options: &ReportOptions,
    stages: &ProgressBar,
) -> Result<Studies, ReportError> {
    let progress = &options.progress;
    let study = |config: &EvaluationConfig, what: &str| {
        stages.set_message(format!("{what}: {} test wakes", config.tests));
        let sim = simulate(model, config, progress).map_err(pipe(what))?;
        let eval = evaluate_simulated(&sim, config, progress).map_err(pipe(what))?;
        stages.inc(1);
        Ok::<_, ReportError>((sim, eval))
    };
    let (paper_sim, paper) = study(&options.paper, "paper-mode study")?;
    let (enhanced_sim, enhanced) = study(&options.enhanced, "enhanced study")?;
    let field = match &options.field {
        Some(config) => Some(study(config, "field study")?.1),
        None => None,
    };
    Ok(Studies {
        paper_sim,
        paper,
        enhanced_sim,
        enhanced,
        field,
    })
}

fn write_evaluations(dir: &Path, studies: &Studies) -> Result<(), ReportError> {
    let mut all = vec![("paper", &studies.paper), ("enhanced", &studies.enhanced)];
    if let Some(f) = &studies.field {
        all.push(("field", f));
    }
    for (name, e) in all {
        let json = serde_json::to_string_pretty(e).map_err(pipe("JSON"))?;
        std::fs::write(dir.join(format!("evaluation_{name}.json")), json)?;
    }
    Ok(())
}

fn library_figures(
    dir: &Path,
    studies: &Studies,
    options: &ReportOptions,
    figures: &mut Figures,
) -> Result<(), ReportError> {
    let enhanced_sim = &studies.enhanced_sim;
    let paper_sim = &studies.paper_sim;
    let enhanced_lib = take_per_regime(&enhanced_sim.library, options.enhanced.default_size / 5);
    let caption = figures::enhanced_library(&dir.join("enhanced_library.png"), &enhanced_lib)?;
    figures.add("enhanced_library.png", "The enhanced-mode library", caption);

    let per_regime = options.paper.default_size / 5;
    let lib_samples = take_per_regime(&paper_sim.library, per_regime);
    let caption = figures::library(&dir.join("library.png"), &lib_samples)?;
    figures.add(
        "library.png",
        "The paper-mode library (paper figure 9)",
        caption,
    );

    Ok(())
}

/// A typical O1 test wake (mu nearest the O1 library median) against the default paper library.
fn knn_figure(
    dir: &Path,
    studies: &Studies,
    options: &ReportOptions,
    figures: &mut Figures,
) -> Result<(), ReportError> {
    let paper_sim = &studies.paper_sim;
    let per_regime = options.paper.default_size / 5;
    let lib_samples = take_per_regime(&paper_sim.library, per_regime);
    let lib = assemble(&lib_samples, FeatureSet::Paper, 0.5, Entries::Drawn);
    let table = Table::from_slices(&lib.header, &lib.features, &lib.labels)
        .map_err(pipe("the kNN example's library"))?;
    let mu_of = |s: &Sample| {
        s.extraction
            .as_ref()
            .ok()
            .map(|e| e.features.as_slice()[0] as f64)
    };
    let mut o1_mu: Vec<f64> = lib_samples
        .iter()
        .filter(|s| s.label == WakeLabel::O1)
        .filter_map(mu_of)
        .collect();
    o1_mu.sort_by(f64::total_cmp);
    let median = o1_mu.get(o1_mu.len() / 2).copied().unwrap_or(1.0);
    let typical = paper_sim
        .tests
        .iter()
        .filter(|t| t.label == WakeLabel::O1)
        .filter_map(|t| mu_of(t).map(|mu| (t, (mu - median).abs())))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(t, _)| t);
    if let Some(test) = typical {
        let ex = test
            .extraction
            .as_ref()
            .map_err(|e| pipe("the kNN example's features")(e.clone()))?;
        let k = options.paper.default_k;
        let nn = nearest(&table, ex.features.as_slice(), k)
            .map_err(pipe("the kNN example's neighbours"))?;
        let point = |v: &[f32]| (v[0] as f64, v[2] as f64);
        let neighbours: Vec<(f64, f64)> = nn
            .iter()
            .filter_map(|n| lib_samples.get(n.index as usize))
            .filter_map(|s| {
                s.extraction
                    .as_ref()
                    .ok()
                    .map(|e| point(e.features.as_slice()))
            })
            .collect();
        let verdict = classifier_core::classify::classify(&table, ex, k)
            .map(|c| c.label.name())
            .unwrap_or("unclassified");
        let labels: Vec<&str> = nn.iter().map(|n| n.label.name()).collect();
        let title = format!(
            "k = {k} nearest neighbours of an O1 test wake ({}): classified {verdict}",
            labels.join(", ")
        );
        let caption = figures::knn_example(
            &dir.join("knn_example.png"),
            &lib_samples,
            point(ex.features.as_slice()),
            &neighbours,
            &title,
        )?;
        figures.add(
            "knn_example.png",
            "A kNN classification (paper figure 10)",
            caption,
        );
    }

    Ok(())
}

fn accuracy_figures(
    dir: &Path,
    studies: &Studies,
    figures: &mut Figures,
) -> Result<(), ReportError> {
    let (paper, enhanced, enhanced_sim) =
        (&studies.paper, &studies.enhanced, &studies.enhanced_sim);
    let evals = [("paper mode", paper), ("enhanced mode", enhanced)];
    // The field library every binary embeds, beside the paper's method.
    let mut shipped = evals.to_vec();
    if let Some(field) = &studies.field {
        shipped.push(("field library", field));
    }
    let caption = figures::accuracy(&dir.join("accuracy.png"), &shipped)?;
    figures.add(
        "accuracy.png",
        "Accuracy over k and library size (paper figure 12)",
        caption,
    );
    let caption = figures::confusion(&dir.join("confusion.png"), &shipped)?;
    figures.add("confusion.png", "Confusion matrices", caption);
    let (c1, c2) = figures::separatrix_study(
        &dir.join("separatrix_accuracy.png"),
        &dir.join("misclassified_phase.png"),
        &evals,
        &enhanced_sim.tests,
    )?;
    figures.add(
        "separatrix_accuracy.png",
        "What limits the accuracy: closeness to a separatrix",
        c1,
    );
    figures.add(
        "misclassified_phase.png",
        "Misclassified test wakes on the phase portraits",
        c2,
    );

    Ok(())
}

fn field_figures(dir: &Path, field: &Evaluation, figures: &mut Figures) -> Result<(), ReportError> {
    if let Some(e) = &field.envelope {
        let (c1, c2) = field_figures::envelope_accuracy(
            &dir.join("field_accuracy.png"),
            &dir.join("field_snr_sweep.png"),
            e,
        )?;
        figures.add(
            "field_accuracy.png",
            "Field envelope: accuracy against distance, strength and SNR",
            c1,
        );
        figures.add(
            "field_snr_sweep.png",
            "Field envelope: accuracy at fixed SNR",
            c2,
        );
    }
    if let Some(r) = &field.rejection {
        let c = field_figures::roc(&dir.join("unknown_roc.png"), r)?;
        figures.add(
            "unknown_roc.png",
            "Answering unknown: the ROC of the rejection rule",
            c,
        );
    }
    Ok(())
}

fn write_readme(out: &Path, figures: &[Figure], studies: &Studies) -> Result<(), ReportError> {
    let mut s = String::new();
    let _ = writeln!(s, "# Lateral-line wake classifier: figures\n");
    let _ = writeln!(
        s,
        "Generated by `sim-publisher report`. Protocol: conventions §7 (equal counts per regime, test wakes from a \
         different seed than every library). Evaluations: `evaluation_paper.json`, `evaluation_enhanced.json`.\n"
    );
    let mut all = vec![
        ("Paper mode", &studies.paper),
        ("Enhanced mode", &studies.enhanced),
    ];
    if let Some(f) = &studies.field {
        all.push(("Field mode, field envelope", f));
    }
    for (name, e) in all {
        let _ = writeln!(s, "## {name}\n\n```text\n{}```\n", e.render_text());
    }
    for f in figures {
        let _ = writeln!(
            s,
            "## {}\n\n![{}]({})\n\n{}\n",
            f.title, f.title, f.file, f.caption
        );
    }
    std::fs::write(out.join("README.md"), s)?;
    Ok(())
}
