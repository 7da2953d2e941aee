//! `sim-publisher evaluate`: the accuracy study over k and library size (conventions §7).
//!
//! ```text
//! sim-publisher evaluate --mode paper|enhanced --tests M --k 1,3,5,7,9,11 \
//!     --sizes 25,50,75,100,130 --seed S [--json]
//! ```
//! Progress bars go to stderr; the table (or the one JSON document with `--json`) to stdout.

use anyhow::Context as _;
use classifier_core::features::FeatureSet;
use sim_physics::dataset::Envelope;
use sim_physics::signal::{SensorConfig, SensorModel};
use sim_study::evaluation::config::EvaluationConfig;
use sim_study::evaluation::run;
use sim_study::library::entries::Entries;
use sim_study::progress::Progress;
use sim_study::seeds;

use super::limits;
use pipeline::cli::BadArgument;

/// Feature set and classifier variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// The paper's method exactly (conventions §9): raw (mu, a, sigma), Euclidean kNN.
    Paper,
    /// classifier-core's enhanced feature set, standardized over the library.
    Enhanced,
    /// classifier-core's field feature set: weighted, quantized, with rejection.
    Field,
    /// The lateral-line array classifier (classifier-core's `array`: the lead channel's field
    /// features and cross-channel amplitudes and phases); `build-library` with the array
    /// envelope's draws and --channels (default lateral-line).
    Array,
}

impl Mode {
    /// The classifier-core feature set.
    pub fn feature_set(self) -> FeatureSet {
        match self {
            Mode::Paper => FeatureSet::Paper,
            Mode::Enhanced => FeatureSet::Enhanced,
            Mode::Field | Mode::Array => FeatureSet::Field,
        }
    }

    /// Default library sizes: the paper's figure 12 for paper mode; larger libraries for enhanced.
    pub fn default_sizes(self) -> Vec<usize> {
        match self {
            Mode::Paper => vec![25, 50, 75, 100, 130],
            Mode::Enhanced => vec![50, 130, 250, 500, 1000],
            Mode::Field | Mode::Array => vec![250, 500, 1000, 2000],
        }
    }
}

/// Wake population of `--envelope`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EnvelopeArg {
    /// The benchmark protocol (h = 0.2 L, the paper's strengths, no noise).
    Paper,
    /// The field envelope (h in [0.1, 0.5] L, wider strengths, 15-30 dB sensor noise).
    Field,
    /// The array envelope (either side, yaw in [-20, 20] degrees, h in [0.1, 1] L, a 10-40 dB
    /// noise floor; with --channels).
    Array,
}

impl From<EnvelopeArg> for Envelope {
    /// The single-sensor envelopes. `Array` has no single-sensor population: the commands that
    /// take it branch before converting, and `evaluate` refuses it.
    fn from(e: EnvelopeArg) -> Self {
        match e {
            EnvelopeArg::Paper => Envelope::Paper,
            EnvelopeArg::Field | EnvelopeArg::Array => Envelope::Field,
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// Feature set and classifier.
    #[arg(long, value_enum, default_value = "paper")]
    mode: Mode,
    /// Wake population of the library (and of the test wakes unless --test-envelope is given).
    #[arg(long, value_enum, default_value = "paper")]
    envelope: EnvelopeArg,
    /// Wake population of the test wakes (default: --envelope), e.g. `--envelope field
    /// --test-envelope paper` for the field library on protocol wakes.
    #[arg(long = "test-envelope", value_enum)]
    test_envelope: Option<EnvelopeArg>,
    /// Test wakes, 5..=10^5 (multiple of 5; equal split over vK, rvK, E1, O1, O2).
    #[arg(long, default_value_t = 1000, value_parser = pipeline::cli::range::int_in(limits::TESTS.0, limits::TESTS.1))]
    tests: usize,
    /// Values of k (table rows), each 1..=15.
    #[arg(long, value_delimiter = ',', default_value = "1,3,5,7,9,11", value_parser = pipeline::cli::range::int_in(1, classifier_core::config::K_MAX))]
    k: Vec<usize>,
    /// Library sizes, all regimes together (multiples of 5; table columns).
    /// Default: 25,50,75,100,130 (paper) or 50,130,250,500,1000 (enhanced).
    #[arg(long, value_delimiter = ',', value_parser = pipeline::cli::range::int_in(limits::LIBRARY_SIZE.0, limits::LIBRARY_SIZE.1))]
    sizes: Option<Vec<usize>>,
    /// Library seed.
    #[arg(long, default_value_t = seeds::LIBRARY)]
    seed: u64,
    /// Test-wake seed (default: derived from --seed, never equal to it).
    #[arg(long)]
    test_seed: Option<u64>,
    /// k of the default setting (confusion matrix, sign rule, separatrix study), 1..=15.
    /// Default: the library's k (1 for field mode, 3 for field mode with --envelope paper, else
    /// 5).
    #[arg(long, value_parser = pipeline::cli::range::int_in(1, classifier_core::config::K_MAX))]
    default_k: Option<usize>,
    /// Library size of the default setting, 5..=5 x 10^4 (default: the largest size).
    #[arg(long, value_parser = pipeline::cli::range::int_in(limits::LIBRARY_SIZE.0, limits::LIBRARY_SIZE.1))]
    default_size: Option<usize>,
    /// Sensor position x/c of library and test wakes, [0, 1].
    #[arg(long = "sensor-x", default_value_t = 0.5, value_parser = pipeline::cli::range::f64_in(0.0, 1.0))]
    sensor_x: f64,
    /// Fixed SNRs (dB), each in [-40, 120], at which the test wakes are classified again
    /// (default: 30,20,10,5,0 for the field envelope, none for the paper's).
    #[arg(long = "snr-sweep", allow_hyphen_values = true, value_delimiter = ',', value_parser = pipeline::cli::range::f64_in(limits::SNR_DB.0, limits::SNR_DB.1))]
    snr_sweep: Option<Vec<f64>>,
    /// Non-wake inputs per kind for the rejection study, 0..=10^4 (default: 50 in field mode,
    /// else 0).
    #[arg(long = "non-wakes", value_parser = pipeline::cli::range::int_in(limits::NON_WAKES.0, limits::NON_WAKES.1))]
    non_wakes: Option<usize>,
    /// With --envelope array: the library to evaluate (default: the committed array library),
    /// an array library or a single-sensor library (evaluated on the one channel of
    /// --channels: the baseline).
    #[arg(long)]
    library: Option<std::path::PathBuf>,
    /// With --envelope array and a single-sensor --library: its channel u:X:SIDE.
    #[arg(long)]
    channels: Option<String>,
    /// Print one JSON document instead of the text tables.
    #[arg(long)]
    json: bool,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

/// The study for `mode` with every table setting at its default.
pub fn default_config(mode: Mode, envelope: Envelope, tests: usize, seed: u64) -> EvaluationConfig {
    with_test_envelope(mode, envelope, envelope, tests, seed)
}

/// [`default_config`] with test wakes drawn from `test_envelope` (its SNR sweep by default).
pub fn with_test_envelope(
    mode: Mode,
    envelope: Envelope,
    test_envelope: Envelope,
    tests: usize,
    seed: u64,
) -> EvaluationConfig {
    let sizes = mode.default_sizes();
    EvaluationConfig {
        set: mode.feature_set(),
        envelope,
        test_envelope,
        sensor_x: 0.5,
        snr_sweep: match test_envelope {
            Envelope::Field => vec![30.0, 20.0, 10.0, 5.0, 0.0],
            Envelope::Paper => Vec::new(),
        },
        non_wakes_per_kind: if mode == Mode::Field { 50 } else { 0 },
        tests,
        ks: vec![1, 3, 5, 7, 9, 11],
        default_size: sizes.iter().copied().max().unwrap_or(0),
        sizes,
        seed,
        test_seed: seeds::test_seed(seed),
        default_k: if mode == Mode::Field {
            Entries::of(mode.feature_set(), envelope).k()
        } else {
            classifier_core::config::DEFAULT_K
        },
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.envelope == EnvelopeArg::Array {
        return super::array_library::evaluate(&super::array_library::EvaluateArgs {
            library: args.library.as_deref(),
            channels: args.channels.as_deref(),
            tests: args.tests,
            test_seed: args.test_seed,
            json: args.json,
            quiet: args.quiet,
        });
    }
    pipeline::cli::require(
        args.test_envelope != Some(EnvelopeArg::Array)
            && args.mode != Mode::Array
            && args.library.is_none()
            && args.channels.is_none(),
        || {
            "--test-envelope array, --mode array, --library and --channels need --envelope array"
                .into()
        },
    )?;
    let envelope = args.envelope.into();
    let test_envelope = args.test_envelope.map_or(envelope, Envelope::from);
    let mut config = with_test_envelope(args.mode, envelope, test_envelope, args.tests, args.seed);
    config.ks = args.k;
    if let Some(sizes) = args.sizes {
        config.default_size = sizes.iter().copied().max().unwrap_or(0);
        config.sizes = sizes;
    }
    if let Some(size) = args.default_size {
        config.default_size = size;
    }
    if let Some(seed) = args.test_seed {
        config.test_seed = seed;
    }
    if let Some(k) = args.default_k {
        config.default_k = k;
    }
    config.sensor_x = args.sensor_x;
    if let Some(sweep) = args.snr_sweep {
        config.snr_sweep = sweep;
    }
    if let Some(n) = args.non_wakes {
        config.non_wakes_per_kind = n;
    }
    config
        .validate()
        .context(BadArgument("invalid evaluation settings".into()))?;
    let model = SensorModel::new(&SensorConfig {
        sensor_x: args.sensor_x,
        ..SensorConfig::default()
    })
    .context("building the sensor model")?;
    let result = run::run(&model, &config, &Progress::shown(!args.quiet))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print!("{result}");
    }
    Ok(())
}
